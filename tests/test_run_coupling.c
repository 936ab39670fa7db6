/* The coupled steady iteration's shortcuts against its reference (coarse default case, short
 * dynamics window): by default run_steady reuses the last CHOLMOD factor as PCG
 * preconditioner and stops the FE solves of the early coupling iterations at 1 % of the
 * field's last change (run_steady.c, inner_tolerances); with run_opts.exact_inner every
 * iteration factors anew and solves to the [solver] tolerances. Both converge, both balance
 * energy to 1e-8, and their fields agree within the coupling tolerance tol_k (0.01 K) at
 * every node: the fixed point is the same, only the path to it differs. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

#include "run/run.h"
#include "testutil.h"

static run_case *load(const char *cache) {
  const char *sets[4] = {"case.mesh_level=coarse", "run.distance_m=30", "run.run_in_m=10", cache};
  run_case *rc = NULL;
  hb_error err;
  const char *src = getenv("HOTBOX_SRC");
  char path[4200];
  snprintf(path, sizeof path, "%s/cases/default.ini", src ? src : "..");
  CHECK_OK(run_case_load(path, 4, sets, &rc, &err), &err);
  return rc;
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

int main(void) {
  char cache[256], cmd[400];
  snprintf(cache, sizeof cache, "heat.cache_dir=/tmp/hotbox_test_run_coupling_%ld",
           (long)getpid());
  run_case *ref_case = load(cache), *fast_case = load(cache);
  run_opts exact = {.exact_inner = 1}, fast = {0};
  run_steady_result r_ref, r_fast;
  double w_ref, w_fast;
  double *t_ref = solve(ref_case, &exact, &r_ref, &w_ref);
  double *t_fast = solve(fast_case, &fast, &r_fast, &w_fast);
  printf("exact: %d coupling iterations, %.2f s FE; default: %d, %.2f s FE\n", r_ref.iterations,
         r_ref.t_solve_s, r_fast.iterations, r_fast.t_solve_s);
  double d = 0;
  hb_int n = run_num_dofs(ref_case), worst = 0;
  for (hb_int i = 0; i < n; i++)
    if (fabs(t_fast[i] - t_ref[i]) > d) d = fabs(t_fast[i] - t_ref[i]), worst = i;
  printf("max |T_default - T_exact| = %.3g K at dof %lld; friction %.4f / %.4f W\n", d,
         (long long)worst, r_fast.power_w, r_ref.power_w);
  CHECK(d <= 0.01, "the two fields agree within tol_k = 0.01 K at every node (%.3g K)", d);
  CHECK_NEAR((r_fast.power_w - r_ref.power_w) / r_ref.power_w, 0, 1e-4,
             "friction power, default against exact (relative)");
  free(t_ref), free(t_fast);
  run_case_destroy(&ref_case), run_case_destroy(&fast_case);
  snprintf(cmd, sizeof cmd, "rm -rf /tmp/hotbox_test_run_coupling_%ld", (long)getpid());
  if (system(cmd) != 0) fprintf(stderr, "could not remove the test cache\n");
  return test_summary();
}
