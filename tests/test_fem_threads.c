/* The parallel assembly (fem_assemble.c: element kernels under OpenMP, scattered in cell
 * order) gives the same bits for any number of threads: the residual and the tangent of a
 * 30 x 12 x 12 steel block with a temperature-dependent conductivity, a flux, a film and
 * radiation, at a non-uniform field, with 1, 2 and 3 threads; and the steady solution of
 * the same problem with 1 and 2 threads, to the bit. Without OpenMP the build is serial and
 * the test is skipped (77). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fem_testutil.h"
#ifdef _OPENMP
#include <omp.h>
#endif

static fem_problem *block(const mesh *m, hb_error *err) {
  fem_problem *p = NULL;
  CHECK_OK(fem_problem_create(m, &p, err), err);
  static double tab_t[] = {273.15, 373.15, 573.15}, tab_k[] = {52.0, 48.0, 41.0};
  fem_material mat = {0, 3, tab_t, tab_k, 7800, 460};
  CHECK_OK(fem_set_material(p, 0, &mat, err), err);
  CHECK_OK(fem_add_flux(p, mesh_find_surface(m, "xmin"), 3e4, NULL, NULL, err), err);
  CHECK_OK(fem_add_film(p, mesh_find_surface(m, "xmax"), 40, 293.15, NULL, NULL, err), err);
  CHECK_OK(fem_add_radiation(p, mesh_find_surface(m, "ymax"), 0.8, 293.15, err), err);
  return p;
}

int main(void) {
#ifndef _OPENMP
  printf("built without OpenMP: the assembly is serial, nothing to compare\n");
  return 77;
#else
  hb_error err;
  mesh *m = NULL;
  CHECK_OK(mesh_block(30, 12, 12, 0.3, 0.12, 0.12, &m, &err), &err);
  fem_problem *p = block(m, &err);
  hb_int n = mesh_num_nodes(m);
  double *T = calloc((size_t)n, sizeof *T);
  const double *x = mesh_coords(m);
  for (hb_int i = 0; i < n; i++)
    T[i] = 320 + 150 * x[3 * i] + 40 * sin(20 * x[3 * i + 1]) * x[3 * i + 2];
  double *R[3];
  double *val[3];
  hb_int *cp = NULL, *ri = NULL, nnz = 0;
  for (int k = 0; k < 3; k++) {
    omp_set_num_threads(k + 1);
    R[k] = calloc((size_t)n, sizeof *R[k]);
    hb_int *c2, *r2;
    CHECK_OK(fem_tangent(p, T, R[k], &c2, &r2, &val[k], &err), &err);
    nnz = c2[n];
    if (k == 0) cp = c2, ri = r2;
    else free(c2), free(r2);
  }
  for (int k = 1; k < 3; k++) {
    CHECK(!memcmp(R[0], R[k], (size_t)n * sizeof *R[0]), "residual: %d threads = 1 thread, bit for bit",
          k + 1);
    CHECK(!memcmp(val[0], val[k], (size_t)nnz * sizeof *val[0]),
          "tangent: %d threads = 1 thread, bit for bit", k + 1);
  }
  double *S[2];
  for (int k = 0; k < 2; k++) {
    omp_set_num_threads(k + 1);
    fem_problem *q = block(m, &err);
    S[k] = calloc((size_t)n, sizeof *S[k]);
    char what[64];
    snprintf(what, sizeof what, "steady, %d thread(s)", k + 1);
    fem_test_solve(q, m, 300, S[k], what);
    fem_problem_destroy(&q);
  }
  CHECK(!memcmp(S[0], S[1], (size_t)n * sizeof *S[0]), "steady field: 2 threads = 1, bit for bit");
  for (int k = 0; k < 3; k++) free(R[k]), free(val[k]);
  free(S[0]), free(S[1]), free(cp), free(ri), free(T);
  fem_problem_destroy(&p);
  mesh_destroy(&m);
  return test_summary();
#endif
}
