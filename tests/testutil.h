/* Minimal assertion helpers for hotbox's ctest executables: each check prints what it
 * compared and the tolerance; main returns test_summary() (non-zero when any check failed). */
#ifndef HOTBOX_TESTUTIL_H
#define HOTBOX_TESTUTIL_H
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

static int test_failures_ = 0, test_checks_ = 0;

#define CHECK(cond, ...)                                   \
  do {                                                     \
    test_checks_++;                                        \
    if (!(cond)) {                                         \
      test_failures_++;                                    \
      fprintf(stderr, "FAIL %s:%d: ", __FILE__, __LINE__); \
      fprintf(stderr, __VA_ARGS__);                        \
      fprintf(stderr, "\n");                               \
    }                                                      \
  } while (0)

/* |got - want| <= tol, printed either way. */
#define CHECK_NEAR(got, want, tol, what)                                                         \
  do {                                                                                           \
    double g_ = (got), w_ = (want), t_ = (tol);                                                  \
    int ok_ = isfinite(g_) && fabs(g_ - w_) <= t_;                                               \
    printf("%s %-50s got %.12g want %.12g tol %.3g\n", ok_ ? "ok  " : "FAIL", what, g_, w_, t_); \
    CHECK(ok_, "%s", what);                                                                      \
  } while (0)

/* Abort the test when an hotbox call fails. */
#define CHECK_OK(call, errp)                                                                      \
  do {                                                                                            \
    int rc_ = (call);                                                                             \
    if (rc_ < 0) {                                                                                \
      fprintf(stderr, "FAIL %s:%d: %s -> %d: %s\n", __FILE__, __LINE__, #call, rc_, (errp)->msg); \
      exit(1);                                                                                    \
    }                                                                                             \
  } while (0)

/* A new temporary file /tmp/hb_<tag>_XXXXXX holding text; its path into buf (n bytes). */
static inline const char *test_write_tmp(char *buf, size_t n, const char *tag, const char *text) {
  snprintf(buf, n, "/tmp/hb_%s_XXXXXX", tag);
  int fd = mkstemp(buf);
  FILE *f = fd < 0 ? NULL : fdopen(fd, "w");
  if (!f) {
    perror("test_write_tmp");
    exit(1);
  }
  fputs(text, f);
  fclose(f);
  return buf;
}

static int test_summary(void) {
  printf("%d checks, %d failed\n", test_checks_, test_failures_);
  return test_failures_ ? 1 : 0;
}
#endif
