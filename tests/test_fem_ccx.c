/* fem: CalculiX cross-check. A 0.12 x 0.05 x 0.04 m block (mesh_block) with a flux into
 * xmin, a film on xmax, radiation on ymax and zmax and a uniform volumetric source, solved
 * by hotbox and, from the deck fem_write_ccx_opts writes (default *CONTROLS tolerance
 * 1e-8), by `ccx -i job` (CalculiX 2.20, DC3D8: the same trilinear elements with 2x2x2 /
 * 2x2 Gauss). There is no analytic answer: the reference is ccx's converged solution, read
 * from the *NODE PRINT NT table of job.dat (7 significant digits, ~5e-5 K here).
 *  - constant k, 12x5x4 cells: both solve the same discrete equations. Tolerance:
 *    max |T_hotbox - T_ccx| < 1e-3 K at every node.
 *  - k(T) table: ccx 2.20 evaluates k at the Gauss-point temperature in its tangent
 *    (e_c3d_th.f) but at the cell-mean temperature (mean of the 8 nodes, C3D8) in the
 *    internal heat flow that defines its converged solution (resultstherm.f); hotbox uses the
 *    Gauss-point temperature in both. The two discretisations differ by O(h^2) and agree in
 *    the limit: measured 3.5e-3 K on 12x5x4, 1.2e-3 K on 24x10x8 (3.6e-4 K on 48x20x16,
 *    not run); a scratch build of hotbox with k at the cell-mean temperature matched ccx
 *    to 5e-5 K on both meshes, which confirms the cause. Tolerances: < 5e-3 K on 12x5x4,
 *    < 2e-3 K on 24x10x8, and the difference must fall by a factor > 2.5 between them.
 * Also hotbox's own energy balance < 1e-8 (fem_test_solve). When ccx is not on PATH the
 * test prints SKIP and exits 77, reported by ctest as skipped (CI installs ccx). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ccx_dat.h"
#include "fem_testutil.h"

static const double LX = 0.12, LY = 0.05, LZ = 0.04;
static const double QS = 2e4, QV = 2e5, HF = 50.0, TSINK = 300.0, EPS = 0.7, TAMB = 290.0;
static const double KT_T[3] = {300.0, 500.0, 800.0}, KT_K[3] = {45.0, 38.0, 30.0};

/* Longest comma-separated field on a data line of the deck: ccx 2.20 reads a real from
 * the first 20 characters of its field only (e.g. "-5.51091059616309e-18" would be read
 * as -0.551...), so every field the exporter writes must fit in 20. */
static size_t widest_field(const char *path) {
  FILE *f = fopen(path, "r");
  if (!f) return (size_t)-1;
  char line[512];
  size_t widest = 0;
  while (fgets(line, sizeof line, f)) {
    if (line[0] == '*') continue;
    for (char *tok = strtok(line, ",\r\n"); tok; tok = strtok(NULL, ",\r\n")) {
      while (*tok == ' ') tok++;
      size_t w = strlen(tok);
      while (w > 0 && tok[w - 1] == ' ') w--;
      if (w > widest) widest = w;
    }
  }
  fclose(f);
  return widest;
}

static double run(const char *dir, int ktab, int refine, double tol) {
  hb_error err;
  mesh *m = NULL;
  CHECK_OK(mesh_block(12 * refine, 5 * refine, 4 * refine, LX, LY, LZ, &m, &err), &err);
  fem_problem *p = NULL;
  CHECK_OK(fem_problem_create(m, &p, &err), &err);
  fem_material mat = {45.0, 0, NULL, NULL, 7800, 460};
  if (ktab) {
    mat.k_table_n = 3;
    mat.k_table_temp_k = KT_T;
    mat.k_table_w_mk = KT_K;
  }
  CHECK_OK(fem_set_material(p, 0, &mat, &err), &err);
  CHECK_OK(fem_add_flux(p, mesh_find_surface(m, "xmin"), QS, NULL, NULL, &err), &err);
  CHECK_OK(fem_add_film(p, mesh_find_surface(m, "xmax"), HF, TSINK, NULL, NULL, &err), &err);
  CHECK_OK(fem_add_radiation(p, mesh_find_surface(m, "ymax"), EPS, TAMB, &err), &err);
  CHECK_OK(fem_add_radiation(p, mesh_find_surface(m, "zmax"), EPS, TAMB, &err), &err);
  CHECK_OK(fem_add_source(p, 0, QV, NULL, NULL, &err), &err);
  hb_int n = mesh_num_nodes(m);
  double *T = calloc((size_t)n, sizeof *T), *Tc = calloc((size_t)n, sizeof *Tc);
  char what[64];
  snprintf(what, sizeof what, "%dx%dx%d block, %s", 12 * refine, 5 * refine, 4 * refine,
           ktab ? "k(T) table" : "constant k");
  fem_test_solve(p, m, 300.0, T, what);

  char job[512], dat[600];
  char name[32];
  snprintf(name, sizeof name, "job%s%d", ktab ? "k" : "", refine);
  snprintf(job, sizeof job, "%s/%s.inp", dir, name);
  CHECK_OK(fem_write_ccx_opts(p, job, NULL, &err), &err);
  char wlabel[160];
  snprintf(wlabel, sizeof wlabel, "%s: widest data field of %s.inp (characters)", what, name);
  size_t widest = widest_field(job);
  printf("%s %s: %zu\n", widest <= 20 ? "ok  " : "FAIL", wlabel, widest);
  CHECK(widest <= 20, "%s: %zu > 20\n", wlabel, widest);
  int rc = ccx_run_job(dir, name);
  printf("%s %s: `ccx -i %s` exit status %d (log %s/%s.log)\n", rc == 0 ? "ok  " : "FAIL",
         what, name, rc, dir, name);
  CHECK(rc == 0, "%s: ccx ran", what);
  snprintf(dat, sizeof dat, "%s/%s.dat", dir, name);
  hb_int got = ccx_read_dat(dat, Tc, n);
  char label[160];
  snprintf(label, sizeof label, "%s: nodes read from %s.dat", what, name);
  CHECK_NEAR((double)got, (double)n, 0, label);
  double dmax = 0, tmin = INFINITY, tmax = -INFINITY;
  for (hb_int i = 0; i < n; i++) {
    double d = fabs(T[i] - Tc[i]);
    if (!(d <= dmax)) dmax = d; /* NaN (node missing) propagates */
    tmin = fmin(tmin, T[i]);
    tmax = fmax(tmax, T[i]);
  }
  printf("     %s: hotbox T in %.4f..%.4f K\n", what, tmin, tmax);
  snprintf(label, sizeof label, "%s: max |T_hotbox - T_ccx| (K)", what);
  CHECK_NEAR(dmax, 0, tol, label);
  free(T);
  free(Tc);
  fem_problem_destroy(&p);
  mesh_destroy(&m);
  return dmax;
}

int main(void) {
  char dir[] = "/tmp/hotbox_test_ccx_XXXXXX";
  int begun = ccx_test_begin(dir);
  if (begun <= 0) return begun < 0 ? 1 : CCX_SKIP;
  printf("     ccx work directory %s\n", dir);
  run(dir, 0, 1, 1e-3);
  double d1 = run(dir, 1, 1, 5e-3), d2 = run(dir, 1, 2, 2e-3);
  int falls = d1 / d2 > 2.5;
  printf("%s k(T): hotbox - ccx difference falls by %.3f (> 2.5) from 12x5x4 to 24x10x8\n",
         falls ? "ok  " : "FAIL", d1 / d2);
  CHECK(falls, "k(T) difference falls with refinement");
  return ccx_test_end(dir, test_summary());
}
