/* The ordering cache (fem_set_ordering_cache): the fill-reducing permutation of the
 * symbolic analysis stored on disk, keyed by the sparsity pattern, and given to CHOLMOD by a
 * later problem of the same pattern. On a steel slab (block 24 x 6 x 6, flux q into xmin,
 * film h at xmax; exact T(x) = T_s + q/h + q (L - x)/k):
 *  (1) the first solve computes the ordering and writes it; a second problem of the same mesh
 *      reads it: the same factor size (nnz(L)), the same ordering name, the same field to
 *      1e-9 K, both the exact slab to 1e-9 K;
 *  (2) a file that does not match is detected, never used, and rewritten: bytes of the
 *      permutation changed, the file truncated, the file of another mesh under this mesh's
 *      name, and a well-formed file (right key and checksum) whose "permutation" repeats an
 *      index; after each the next problem reads the rewritten file again. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fem_testutil.h"

#define K 45.0
#define Q 2.0e4
#define H 50.0
#define TS 293.15
#define L 0.24

static char dir[256];

static double exact(double x) { return TS + Q / H + Q * (L - x) / K; }

static mesh *slab(int nx, hb_error *err) {
  mesh *m = NULL;
  CHECK_OK(mesh_block(nx, 6, 6, L, 0.06, 0.06, &m, err), err);
  return m;
}

/* One solve of the slab with the cache; returns its stats, the field in T. */
static fem_stats solve(const mesh *m, double *T, const char *what) {
  hb_error err;
  fem_problem *p = NULL;
  CHECK_OK(fem_problem_create(m, &p, &err), &err);
  CHECK_OK(fem_set_ordering_cache(p, dir, &err), &err);
  fem_material mat = {K, 0, NULL, NULL, 7800, 460};
  CHECK_OK(fem_set_material(p, 0, &mat, &err), &err);
  CHECK_OK(fem_add_flux(p, mesh_find_surface(m, "xmin"), Q, NULL, NULL, &err), &err);
  CHECK_OK(fem_add_film(p, mesh_find_surface(m, "xmax"), H, TS, NULL, NULL, &err), &err);
  fem_stats st = fem_test_solve(p, m, TS, T, what);
  const double *x = mesh_coords(m);
  double e = 0;
  for (hb_int i = 0; i < mesh_num_nodes(m); i++) e = fmax(e, fabs(T[i] - exact(x[3 * i])));
  char label[160];
  snprintf(label, sizeof label, "%s: the exact slab (K)", what);
  CHECK_NEAR(e, 0, 1e-9, label);
  printf("     %s: ordering %s%s, nnz(L) %.0f, analysis %.4f s\n", what, st.ordering_used,
         st.ordering_cached ? " (cached)" : "", st.nnz_factor, st.t_analysis_s);
  fem_problem_destroy(&p);
  return st;
}

/* The one order_*.bin in dir (path into out); the number of them. */
static int cache_file(char *out, size_t size) {
  char cmd[400];
  snprintf(cmd, sizeof cmd, "ls %s/order_*.bin 2>/dev/null", dir);
  FILE *f = popen(cmd, "r");
  int n = 0;
  char line[1024];
  while (f && fgets(line, sizeof line, f)) {
    line[strcspn(line, "\n")] = 0;
    if (n++ == 0) snprintf(out, size, "%s", line);
  }
  if (f) pclose(f);
  return n;
}

static long file_size(const char *path) {
  FILE *f = fopen(path, "rb");
  if (!f) return -1;
  fseek(f, 0, SEEK_END);
  long n = ftell(f);
  fclose(f);
  return n;
}

static void poke(const char *path, long at, const void *bytes, size_t n) {
  FILE *f = fopen(path, "r+b");
  CHECK(f != NULL, "open %s", path);
  if (!f) return;
  fseek(f, at, SEEK_SET);
  CHECK(fwrite(bytes, 1, n, f) == n, "write %s", path);
  fclose(f);
}

/* Layout: magic 8, key 8, n 8, method 4, perm 8 n, hash 8. */
#define PERM_AT 28

static void expect_rebuilt(const mesh *m, const double *t_ref, double *T, const char *what) {
  fem_stats st = solve(m, T, what);
  CHECK(!st.ordering_cached, "%s: the file is not used", what);
  fem_stats again = solve(m, T, "the next problem");
  CHECK(again.ordering_cached, "%s: rewritten, then read again", what);
  double d = 0;
  for (hb_int i = 0; i < mesh_num_nodes(m); i++) d = fmax(d, fabs(T[i] - t_ref[i]));
  CHECK_NEAR(d, 0, 1e-9, "the field after the rebuild (K)");
}

int main(void) {
  hb_error err;
  snprintf(dir, sizeof dir, "/tmp/hotbox_test_order_cache_%ld", (long)getpid());
  mesh *m = slab(24, &err), *other = slab(20, &err);
  hb_int n = mesh_num_nodes(m);
  double *t1 = calloc((size_t)n, sizeof *t1), *t2 = calloc((size_t)n, sizeof *t2);

  printf("-- 1. computed, written, read\n");
  fem_stats first = solve(m, t1, "first problem");
  CHECK(!first.ordering_cached, "the first analysis computes its ordering");
  char path[1024];
  CHECK(cache_file(path, sizeof path) == 1, "one ordering file written");
  fem_stats second = solve(m, t2, "second problem");
  CHECK(second.ordering_cached, "the second problem reads the ordering");
  CHECK_NEAR(second.nnz_factor, first.nnz_factor, 0, "the same fill, nnz(L)");
  CHECK(!strcmp(first.ordering_used, second.ordering_used), "the same ordering name (%s, %s)",
        first.ordering_used, second.ordering_used);
  double d = 0;
  for (hb_int i = 0; i < n; i++) d = fmax(d, fabs(t1[i] - t2[i]));
  CHECK_NEAR(d, 0, 1e-9, "the same field (K)");
  long size = file_size(path);
  CHECK_NEAR((double)size, PERM_AT + 8.0 * n + 8, 0, "file size: header, permutation, hash");

  printf("-- 2. files that do not match\n");
  int64_t junk[2] = {3, 3};
  poke(path, PERM_AT + 8 * (n / 2), junk, sizeof junk);
  expect_rebuilt(m, t1, t2, "permutation bytes changed");
  CHECK(truncate(path, size - 100) == 0, "truncate");
  expect_rebuilt(m, t1, t2, "truncated file");
  /* the other mesh's file under this mesh's name */
  char cmd[2400];
  snprintf(cmd, sizeof cmd, "mkdir -p %s/o && mv %s %s/o/", dir, path, dir);
  CHECK(system(cmd) == 0, "set the file aside");
  double *t_o = calloc((size_t)mesh_num_nodes(other), sizeof *t_o);
  solve(other, t_o, "another mesh");
  char other_path[1024];
  CHECK(cache_file(other_path, sizeof other_path) == 1, "the other mesh's file");
  snprintf(cmd, sizeof cmd, "mv %s %s", other_path, path);
  CHECK(system(cmd) == 0, "the other mesh's file under this name");
  expect_rebuilt(m, t1, t2, "another mesh's file");
  /* a well-formed file (key, n, hash right) that is not a permutation */
  FILE *f = fopen(path, "rb");
  unsigned char head[PERM_AT];
  int64_t *perm = calloc((size_t)n, sizeof *perm);
  CHECK(f && fread(head, 1, PERM_AT, f) == PERM_AT &&
            fread(perm, sizeof *perm, (size_t)n, f) == (size_t)n,
        "read the file");
  if (f) fclose(f);
  uint64_t key;
  memcpy(&key, head + 8, sizeof key);
  perm[1] = perm[0];
  uint64_t h = hb_fnv1a(key, perm, (size_t)n * sizeof *perm);
  f = fopen(path, "wb");
  CHECK(f && fwrite(head, 1, PERM_AT, f) == PERM_AT &&
            fwrite(perm, sizeof *perm, (size_t)n, f) == (size_t)n && fwrite(&h, sizeof h, 1, f) == 1,
        "write the repeated index");
  if (f) fclose(f);
  expect_rebuilt(m, t1, t2, "an index repeated");

  snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
  if (system(cmd) != 0) fprintf(stderr, "could not remove %s\n", dir);
  free(t1), free(t2), free(t_o), free(perm);
  mesh_destroy(&m), mesh_destroy(&other);
  return test_summary();
}
