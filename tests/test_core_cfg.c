/* core/cfg: INI reading, --set overrides, typed getters and their error messages; and
 * hb_run_pair: both halves run, each once, the second on its own thread. */
#include <pthread.h>
#include <string.h>

#include "core/core.h"
#include "testutil.h"

static void expect_error(int rc, const hb_error *err, const char *needle) {
  int ok = rc < 0 && strstr(err->msg, needle) != NULL;
  printf("%s error contains '%s': %s\n", ok ? "ok  " : "FAIL", needle, rc < 0 ? err->msg : "(no error)");
  CHECK(ok, "expected an error containing '%s'", needle);
}

typedef struct half {
  int runs;
  pthread_t who;
} half;

static void *mark(void *arg) {
  half *h = arg;
  h->runs++, h->who = pthread_self();
  return NULL;
}

static void check_run_pair(void) {
  half a = {0}, b = {0};
  hb_run_pair(mark, &a, &b);
  CHECK(a.runs == 1 && b.runs == 1, "hb_run_pair: each half once (%d, %d)", a.runs, b.runs);
  CHECK(pthread_equal(a.who, pthread_self()) && !pthread_equal(b.who, pthread_self()),
        "hb_run_pair: the first here, the second on another thread");
}

/* Bad input the catalogue (tests/bad_inputs) also runs end to end: hex numbers, a fraction
 * for an integer, an indented line, non-regular files, names that leave their directory. */
static void check_bad_values(void) {
  hb_error err;
  hb_cfg *c = NULL;
  double v;
  long n;
  CHECK_OK(hb_cfg_load_string("[run]\nspeed = 0x12C\nbox = 1.5\nok = 1e3\n", "b.ini", &c, &err),
           &err);
  expect_error(hb_cfg_double(c, "run", "speed", 1, 0, 0, 1e9, &v, &err), &err,
               "b.ini:2: [run] speed: expected a number, got '0x12C' (numbers are decimal)");
  expect_error(hb_cfg_int(c, "run", "box", 1, 0, 0, 7, &n, &err), &err,
               "b.ini:3: [run] box: expected an integer, got '1.5'");
  CHECK_OK(hb_cfg_double(c, "run", "ok", 1, 0, 0, 1e9, &v, &err), &err);
  CHECK_NEAR(v, 1e3, 0, "a decimal exponent still reads");
  hb_cfg_destroy(&c);
  CHECK(hb_parse_double("0x12C", &v) < 0 && hb_parse_double("inf", &v) < 0 &&
            hb_parse_double("1e5000", &v) < 0 && hb_parse_double(" -2.5e1", &v) == HB_OK && v == -25,
        "hb_parse_double: decimal only");
  expect_error(hb_cfg_load_string("[heat]\nbox = 1\n  gearbox = 0\n", "ind.ini", &c, &err), &err,
               "ind.ini:3: an indented line (read as a continuation of [heat] box, line 2)");
  expect_error(hb_check_regular_file("/dev/zero", &err), &err, "/dev/zero: is a device");
  expect_error(hb_check_regular_file("/tmp", &err), &err, "/tmp: is a directory");
  expect_error(hb_cfg_load("/tmp", &c, &err), &err, "/tmp: is a directory");
  CHECK_OK(hb_check_name("abb_300", "x", &err), &err);
  expect_error(hb_check_name("../../escape", "c.ini:2: [case] name", &err), &err,
               "c.ini:2: [case] name: name '../../escape' starts with '.'");
  expect_error(hb_check_name("a/b", "n", &err), &err, "contains '/'");
  expect_error(hb_check_name("a\tb", "n", &err), &err, "control character");
  expect_error(hb_check_name("", "n", &err), &err, "is empty");
}

int main(void) {
  check_run_pair();
  check_bad_values();
  hb_error err;
  hb_cfg *c = NULL;
  const char *text = "top = 1\n[case]\nname = demo ; comment\n\n[patch:x]\nh_w_m2k = 12.5\n"
                     "t_sink_c = abc\nn = 7\n[solver]\nrtol = 1e-9\n";
  CHECK_OK(hb_cfg_load_string(text, "demo.ini", &c, &err), &err);
  double v;
  long n;
  const char *s;
  CHECK_OK(hb_cfg_double(c, "patch:x", "h_w_m2k", 1, 0, 0, 1e9, &v, &err), &err);
  CHECK_NEAR(v, 12.5, 0, "double value");
  CHECK_OK(hb_cfg_string(c, "case", "name", 1, NULL, &s, &err), &err);
  CHECK(strcmp(s, "demo") == 0, "inline comment stripped: '%s'", s);
  CHECK_OK(hb_cfg_double(c, "case", "top", 1, 0, 0, 9, &v, &err), &err);
  CHECK_NEAR(v, 1, 0, "key before any section belongs to [case]");
  expect_error(hb_cfg_double(c, "patch:x", "t_sink_c", 1, 0, -300, 300, &v, &err), &err,
               "demo.ini:7: [patch:x] t_sink_c: expected a number, got 'abc'");
  expect_error(hb_cfg_int(c, "patch:x", "n", 1, 0, 0, 5, &n, &err), &err,
               "demo.ini:8: [patch:x] n = 7 is out of range [0, 5]");
  expect_error(hb_cfg_double(c, "patch:x", "missing", 1, 0, 0, 1, &v, &err), &err,
               "[patch:x] missing is required");
  CHECK_OK(hb_cfg_double(c, "patch:x", "missing", 0, 3.5, 0, 9, &v, &err), &err);
  CHECK_NEAR(v, 3.5, 0, "default for an absent key");
  expect_error(hb_cfg_check_unused(c, &err), &err, "demo.ini:10: [solver] rtol: unknown key");
  CHECK_OK(hb_cfg_set(c, "solver.rtol=1e-6", &err), &err);
  CHECK_OK(hb_cfg_set(c, "patch:x.h_w_m2k = 99", &err), &err);
  CHECK_OK(hb_cfg_double(c, "solver", "rtol", 1, 0, 0, 1, &v, &err), &err);
  CHECK_NEAR(v, 1e-6, 0, "--set overrides a file value");
  CHECK_OK(hb_cfg_double(c, "patch:x", "h_w_m2k", 1, 0, 0, 1e9, &v, &err), &err);
  CHECK_NEAR(v, 99, 0, "--set with a section containing ':'");
  CHECK_OK(hb_cfg_set(c, "speed_kmh=300", &err), &err);
  CHECK_OK(hb_cfg_double(c, "case", "speed_kmh", 1, 0, 0, 500, &v, &err), &err);
  CHECK_NEAR(v, 300, 0, "--set without a dot means [case]");
  expect_error(hb_cfg_set(c, "novalue", &err), &err, "expected section.key=value");
  CHECK(hb_cfg_num_sections(c) == 3, "three sections (case, patch:x, solver): %d",
        hb_cfg_num_sections(c));
  hb_cfg_destroy(&c);
  CHECK(c == NULL, "destroy nulls");

  expect_error(hb_cfg_load_string("[case]\nname = a\nname = b\n", "dup.ini", &c, &err), &err,
               "dup.ini:3: [case] name given twice (first at line 2)");
  expect_error(hb_cfg_load_string("[case\nx=1\n", "bad.ini", &c, &err), &err, "bad.ini:1:");
  expect_error(hb_cfg_load_string("[case]\njunk line\n", "bad2.ini", &c, &err), &err,
               "bad2.ini:2: cannot parse");
  char longline[400];
  memset(longline, 'a', sizeof longline);
  memcpy(longline, "[case]\nk = ", 11);
  longline[sizeof longline - 2] = '\n';
  longline[sizeof longline - 1] = 0;
  expect_error(hb_cfg_load_string(longline, "long.ini", &c, &err), &err, "long.ini:2: line longer");
  expect_error(hb_cfg_load("/nonexistent/x.ini", &c, &err), &err, "/nonexistent/x.ini: cannot open");
  CHECK(c == NULL, "failed load leaves NULL");
  return test_summary();
}
