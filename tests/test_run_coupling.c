/* The coupled steady iteration's shortcuts against its reference (coarse default case, short
 * dynamics window), on each linear-solver path ([solver] method = direct and amg): by
 * default run_steady reuses the last CHOLMOD factor (or AMG hierarchy) as PCG
 * preconditioner and stops the FE solves of the early coupling iterations at 1 % of the
 * field's last change (run_steady.c, inner_tolerances); with run_opts.exact_inner every
 * iteration factors (or sets up) anew and solves to the [solver] tolerances. All converge,
 * all balance energy to 1e-8, and their fields agree within the coupling tolerance tol_k
 * (0.01 K) at every node: the fixed point is the same, only the path to it differs. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "run/run.h"
#include "testutil.h"

static run_case *load(const char *cache, const char *method) {
  char m[64];
  snprintf(m, sizeof m, "solver.method=%s", method);
  const char *sets[5] = {"case.mesh_level=coarse", "run.distance_m=30", "run.run_in_m=10", cache,
                         m};
  run_case *rc = NULL;
  hb_error err;
  const char *src = getenv("HOTBOX_SRC");
  char path[4200];
  snprintf(path, sizeof path, "%s/cases/default.ini", src ? src : "..");
  CHECK_OK(run_case_load(path, 5, sets, &rc, &err), &err);
  return rc;
}

static double max_diff(hb_int n, const double *a, const double *b) {
  double d = 0;
  for (hb_int i = 0; i < n; i++) d = fmax(d, fabs(a[i] - b[i]));
  return d;
}

static double *solve(run_case *rc, const run_opts *o, run_steady_result *res, double *wall_s) {
  hb_error err;
  double *t = calloc((size_t)run_num_dofs(rc), sizeof *t), t0 = hb_time_s();
  CHECK_OK(run_steady(rc, o, t, res, &err), &err);
  *wall_s = hb_time_s() - t0;
  CHECK(res->converged, "coupling converged");
  CHECK_NEAR(res->fem.imbalance_rel, 0, 1e-8, "energy imbalance at the solution");
  return t;
}

/* exact against default on one path; returns the default field (the caller frees it). */
static double *path(const char *cache, const char *method, hb_int *n) {
  run_case *ref_case = load(cache, method), *fast_case = load(cache, method);
  run_opts exact = {.exact_inner = 1}, fast = {0};
  run_steady_result r_ref, r_fast;
  double w_ref, w_fast;
  double *t_ref = solve(ref_case, &exact, &r_ref, &w_ref);
  double *t_fast = solve(fast_case, &fast, &r_fast, &w_fast);
  printf("%s: exact: %d coupling iterations, %.2f s FE; default: %d, %.2f s FE\n", method,
         r_ref.iterations, r_ref.t_solve_s, r_fast.iterations, r_fast.t_solve_s);
  *n = run_num_dofs(ref_case);
  double d = max_diff(*n, t_fast, t_ref);
  printf("%s: max |T_default - T_exact| = %.3g K; friction %.4f / %.4f W\n", method, d,
         r_fast.power_w, r_ref.power_w);
  CHECK(d <= 0.01, "%s: the two fields agree within tol_k = 0.01 K at every node (%.3g K)",
        method, d);
  CHECK_NEAR((r_fast.power_w - r_ref.power_w) / r_ref.power_w, 0, 1e-4,
             "friction power, default against exact (relative)");
  CHECK(r_fast.fem.method_used == (strcmp(method, "amg") ? FEM_METHOD_DIRECT : FEM_METHOD_AMG),
        "%s: the FE solves used that path", method);
  free(t_ref);
  run_case_destroy(&ref_case), run_case_destroy(&fast_case);
  return t_fast;
}

int main(void) {
  char cache[256], cmd[400];
  snprintf(cache, sizeof cache, "heat.cache_dir=/tmp/hotbox_test_run_coupling_%ld",
           (long)getpid());
  hb_int n = 0;
  double *t_direct = path(cache, "direct", &n);
  if (fem_amg_available()) {
    double *t_amg = path(cache, "amg", &n);
    double d = max_diff(n, t_amg, t_direct);
    printf("max |T_amg - T_direct| (default paths) = %.3g K\n", d);
    CHECK(d <= 0.01, "AMG and direct coupled fields within tol_k = 0.01 K (%.3g K)", d);
    free(t_amg);
  }
  free(t_direct);
  snprintf(cmd, sizeof cmd, "rm -rf /tmp/hotbox_test_run_coupling_%ld", (long)getpid());
  if (system(cmd) != 0) fprintf(stderr, "could not remove the test cache\n");
  return test_summary();
}
