/* The steady solver's two linear paths (issue 14): AMG-PCG (hypre's BoomerAMG) and the
 * CHOLMOD factor.
 *   (a) [solver] method = auto picks the path fem_method_cost says, checked on two sizes
 *       of a block whose picks differ (direct on the small one, AMG on the large one), and
 *       on the large one with 5000 solves expected (direct);
 *   (b) the AMG field equals the direct field within 1e-6 K, and the block with flux in
 *       and film out at the two ends is the linear 1-D solution within the Newton
 *       tolerance (1e-8 K);
 *   (c) a second solve of a changed problem with reuse_factor reuses the hierarchy (no
 *       setup) and still agrees within 1e-6 K; a film 100 times stronger (the diagonal
 *       moved by more than AMG_DRIFT_MAX) and a new pattern (a pair added) set up again;
 *   (d) method = amg in a hotbox built without hypre is an error that says so;
 *   (e) a loose rtol (1e-6) with the default utol converges in a few Newton steps: once
 *       ||R|| is below the target, the inner solve must still make the update small.
 * The slab, MMS, pair, radiation, cylinder and lumped tests run through AMG as well
 * (their *_amg variants, tests/fem_testutil.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "fem_testutil.h"

static const double LX = 0.5, LY = 0.1, LZ = 0.1, K = 40.0, Q = 2e4, H = 500, TS = 300;

static fem_problem *block(int nx, int ny, int nz, mesh **m) {
  hb_error err;
  fem_problem *p = NULL;
  CHECK_OK(mesh_block(nx, ny, nz, LX, LY, LZ, m, &err), &err);
  CHECK_OK(fem_problem_create(*m, &p, &err), &err);
  fem_material steel = {K, 0, NULL, NULL, 7800, 460};
  CHECK_OK(fem_set_material(p, 0, &steel, &err), &err);
  CHECK_OK(fem_add_flux(p, mesh_find_surface(*m, "xmin"), Q, NULL, NULL, &err), &err);
  CHECK_OK(fem_add_film(p, mesh_find_surface(*m, "xmax"), H, TS, NULL, NULL, &err), &err);
  return p;
}

/* T(x) of the 1-D bar: q in at x = 0, film h to TS at x = LX (trilinear elements are exact). */
static double exact(double x) { return TS + Q / H + Q * (LX - x) / K; }

static double solve(fem_problem *p, const mesh *m, int method, int reuse, double *T,
                    fem_stats *st) {
  hb_error err;
  for (hb_int i = 0; i < mesh_num_nodes(m); i++) T[i] = 293.15;
  fem_steady_opts o = {.method = method, .reuse_factor = reuse};
  CHECK_OK(fem_solve_steady(p, &o, T, st, &err), &err);
  CHECK(st->converged, "converged");
  double emax = 0;
  const double *x = mesh_coords(m);
  for (hb_int i = 0; i < mesh_num_nodes(m); i++) emax = fmax(emax, fabs(T[i] - exact(x[3 * i])));
  return emax;
}

static double max_diff(hb_int n, const double *a, const double *b) {
  double d = 0;
  for (hb_int i = 0; i < n; i++) d = fmax(d, fabs(a[i] - b[i]));
  return d;
}

/* (a): many solves expected turn the large block's pick to direct (its further solves are
 * cheaper: the model breaks even after a few thousand on this block). */
static void many_solves(int nx, int ny, int nz, int solves) {
  hb_error err;
  mesh *m = NULL;
  fem_problem *p = block(nx, ny, nz, &m);
  double *T = malloc((size_t)mesh_num_nodes(m) * sizeof *T);
  for (hb_int i = 0; i < mesh_num_nodes(m); i++) T[i] = 293.15;
  fem_steady_opts o = {.method = FEM_METHOD_AUTO, .solves_expected = solves};
  fem_stats st;
  CHECK_OK(fem_solve_steady(p, &o, T, &st, &err), &err);
  fem_cost c = fem_method_cost((double)mesh_num_nodes(m), st.nnz_matrix, solves);
  printf("     %dx%dx%d block, %d solves expected: model direct %.3g s, amg %.3g s\n", nx, ny, nz,
         solves, c.direct_s, c.amg_s);
  CHECK(c.method == FEM_METHOD_DIRECT && st.method_used == FEM_METHOD_DIRECT,
        "%d solves expected: the model and auto pick direct", solves);
  free(T);
  fem_problem_destroy(&p);
  mesh_destroy(&m);
}

/* (a), (b): returns the method auto picked. */
static int auto_picks(int nx, int ny, int nz) {
  mesh *m = NULL;
  fem_problem *p = block(nx, ny, nz, &m);
  hb_int n = mesh_num_nodes(m);
  double *T = malloc((size_t)n * sizeof *T), *Td = malloc((size_t)n * sizeof *Td);
  fem_stats st, sd;
  double e_auto = solve(p, m, FEM_METHOD_AUTO, 0, T, &st);
  fem_cost c = fem_method_cost((double)n, st.nnz_matrix, 1);
  printf("     %dx%dx%d block, %lld unknowns: model direct %.3g s, amg %.3g s; auto used %s "
         "(%d factorisations, %d AMG setups, %d PCG)\n",
         nx, ny, nz, (long long)n, c.direct_s, c.amg_s,
         st.method_used == FEM_METHOD_AMG ? "amg" : "direct", st.factorizations, st.amg_setups,
         st.pcg_iterations);
  CHECK(st.method_used == c.method, "%dx%dx%d: auto used the cost model's pick", nx, ny, nz);
  double e_dir = solve(p, m, FEM_METHOD_DIRECT, 0, Td, &sd);
  double e_amg = solve(p, m, FEM_METHOD_AMG, 0, T, &st);
  CHECK_NEAR(e_dir, 0, 1e-9, "direct: max error vs the 1-D solution (K)");
  CHECK_NEAR(e_amg, 0, 1e-8, "amg: max error vs the 1-D solution (K)");
  CHECK_NEAR(max_diff(n, T, Td), 0, 1e-6, "amg field - direct field (K)");
  CHECK(st.amg_setups == 1 && st.factorizations == 0, "amg: one hierarchy, no factorisation");
  (void)e_auto;
  free(T), free(Td);
  fem_problem_destroy(&p);
  mesh_destroy(&m);
  return c.method;
}

/* (c) */
static void reuse(void) {
  hb_error err;
  mesh *m = NULL;
  fem_problem *p = block(30, 8, 8, &m);
  hb_int n = mesh_num_nodes(m);
  double *T = malloc((size_t)n * sizeof *T), *Td = malloc((size_t)n * sizeof *Td);
  fem_stats st, sd;
  solve(p, m, FEM_METHOD_AMG, 1, T, &st);
  CHECK(st.amg_setups == 1, "first solve sets the hierarchy up (%d)", st.amg_setups);
  /* radiation on the cooled end: a nonlinear problem on the same pattern */
  CHECK_OK(fem_add_radiation(p, mesh_find_surface(m, "xmax"), 0.8, TS, &err), &err);
  solve(p, m, FEM_METHOD_AMG, 1, T, &st);
  printf("     reused hierarchy: %d setups, %d Newton steps, %d PCG\n", st.amg_setups,
         st.iterations, st.pcg_iterations);
  CHECK(st.amg_setups == 0 && st.patterns == 0, "same pattern: the hierarchy is reused");
  solve(p, m, FEM_METHOD_DIRECT, 0, Td, &sd);
  CHECK_NEAR(max_diff(n, T, Td), 0, 1e-6, "with radiation, reused hierarchy: amg - direct (K)");
  /* the film 100 times stronger: the diagonal at xmax moves far beyond AMG_DRIFT_MAX (0.5),
   * so the stale hierarchy is not tried */
  CHECK_OK(fem_set_film(p, 1, 100 * H, TS, &err), &err);
  solve(p, m, FEM_METHOD_AMG, 1, T, &st);
  fem_stats sf;
  solve(p, m, FEM_METHOD_AMG, 0, Td, &sf); /* a fresh hierarchy from the start */
  CHECK(st.amg_setups == 1 && st.patterns == 0,
        "diagonal moved: a new hierarchy on the same pattern (%d setups, %d patterns)",
        st.amg_setups, st.patterns);
  CHECK(st.pcg_iterations == sf.pcg_iterations,
        "diagonal moved: no PCG on the stale hierarchy (%d iterations, fresh %d)",
        st.pcg_iterations, sf.pcg_iterations);
  solve(p, m, FEM_METHOD_DIRECT, 0, Td, &sd);
  CHECK_NEAR(max_diff(n, T, Td), 0, 1e-6, "film x100, new hierarchy: amg - direct (K)");
  /* a surface pair makes a new pattern: a new hierarchy */
  CHECK_OK(fem_add_pair(p, mesh_find_surface(m, "ymin"), mesh_find_surface(m, "ymax"),
                        &(fem_pair_opts){.h_contact_w_m2k = 50, .g_max_m = 1.0}, &err),
           &err);
  solve(p, m, FEM_METHOD_AMG, 1, T, &st);
  CHECK(st.patterns == 1 && st.amg_setups == 1, "new pattern: a new hierarchy (%d, %d)",
        st.patterns, st.amg_setups);
  solve(p, m, FEM_METHOD_DIRECT, 0, Td, &sd);
  CHECK_NEAR(max_diff(n, T, Td), 0, 1e-6, "with a pair: amg - direct (K)");
  free(T), free(Td);
  fem_problem_destroy(&p);
  mesh_destroy(&m);
}

/* (e): before the fix, PCG stopped at 0.1 r_target after one iteration once ||R|| was below
 * r_target, so max|dT| never fell under utol and Newton ran to max_iter unconverged. */
static void loose_rtol(void) {
  hb_error err;
  mesh *m = NULL;
  fem_problem *p = block(60, 12, 12, &m);
  hb_int n = mesh_num_nodes(m);
  double *T = malloc((size_t)n * sizeof *T);
  for (hb_int i = 0; i < n; i++) T[i] = 293.15;
  fem_steady_opts o = {.method = FEM_METHOD_AMG, .rtol = 1e-6};
  fem_stats st = {0};
  CHECK_OK(fem_solve_steady(p, &o, T, &st, &err), &err);
  printf("loose rtol: %d Newton steps, %d PCG iterations, converged %d\n", st.iterations,
         st.pcg_iterations, st.converged);
  CHECK(st.converged && st.iterations <= 6, "rtol 1e-6: converged within 6 Newton steps");
  double emax = 0;
  const double *x = mesh_coords(m);
  for (hb_int i = 0; i < n; i++) emax = fmax(emax, fabs(T[i] - exact(x[3 * i])));
  CHECK(emax <= 1e-6, "rtol 1e-6: the 1-D solution within 1e-6 K (%.2e)", emax);
  free(T);
  fem_problem_destroy(&p);
  mesh_destroy(&m);
}

int main(void) {
  if (!fem_amg_available()) {
    hb_error err;
    mesh *m = NULL;
    fem_problem *p = block(4, 2, 2, &m);
    double T[45];
    fem_steady_opts o = {.method = FEM_METHOD_AMG};
    for (int i = 0; i < 45; i++) T[i] = 293.15;
    fem_test_error(fem_solve_steady(p, &o, T, NULL, &err), &err, "built without hypre");
    fem_problem_destroy(&p);
    mesh_destroy(&m);
    return test_summary();
  }
  int small = auto_picks(6, 3, 3), large = auto_picks(120, 24, 24);
  CHECK(small == FEM_METHOD_DIRECT && large == FEM_METHOD_AMG,
        "the two sizes exercise both picks (small: direct, large: amg)");
  many_solves(120, 24, 24, 5000);
  reuse();
  loose_rtol();
  return test_summary();
}
