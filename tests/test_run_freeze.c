/* run_freeze_problem on the default case (coarse mesh): the coupled steady run, then its FE
 * problem frozen at the converged field.
 * Checks (a lumped node at its own steady temperature is a fixed sink for the body):
 *  - the frozen problem has no lumped nodes, the same loads and pairs;
 *  - with gap pairs kept, its steady solution is the coupled field: max |dT| <= 1e-6 K
 *    (both solved to utol 1e-8 K; the coupling's own tolerance does not enter, since the
 *    loads are those of the last coupled solve);
 *  - energy: its flux loads carry the run's friction power (1e-9 relative), and the films to
 *    the fixed cavity sink carry zero net power (the cavity node's steady balance, no power
 *    of its own: <= 1e-6 of the friction power), power in = power out (1e-8);
 *  - with bond_gaps every pair is bonded and the CalculiX export, refused for the coupled
 *    problem (lumped nodes, gap pairs), succeeds;
 *  - bad input: a NaN cavity temperature is an error naming the node; NULL arguments too. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "run/run.h"
#include "testutil.h"

static double max_diff(const double *a, const double *b, hb_int n) {
  double d = 0;
  for (hb_int i = 0; i < n; i++) d = fmax(d, fabs(a[i] - b[i]));
  return d;
}

/* Sum of the powers of the loads of kind on surfaces whose names start with prefix. */
static double power_of(const fem_problem *p, const double *t, const char *kind,
                       const char *prefix) {
  double sum = 0;
  for (int i = 0; i < fem_num_loads(p); i++) {
    const char *name, *k;
    double w = fem_load_power(p, i, t, &name, &k);
    if (!strcmp(k, kind) && !strncmp(name, prefix, strlen(prefix))) sum += w;
  }
  return sum;
}

static void check_bonded(run_case *rc, const double *t_conv) {
  hb_error err;
  fem_problem *coupled = case_problem((case_def *)run_case_thermal(rc)), *pb = NULL;
  const char *tmp = "/tmp/hotbox_test_run_freeze.inp";
  CHECK(fem_write_ccx(coupled, tmp, &err) < 0, "the coupled problem is refused by the export");
  CHECK_OK(run_freeze_problem(rc, t_conv, 1, &pb, &err), &err);
  int all = 1;
  for (int i = 0; i < fem_num_pairs(pb); i++) {
    fem_pair_stats st;
    CHECK_OK(fem_get_pair_stats(pb, i, &st, &err), &err);
    all &= st.bonded;
  }
  CHECK(all && fem_num_pairs(pb) == fem_num_pairs(coupled), "bond_gaps: every pair bonded");
  int rc_ = fem_write_ccx(pb, tmp, &err);
  CHECK(rc_ == HB_OK, "bonded frozen problem exports to CalculiX (%s)", rc_ < 0 ? err.msg : "");
  remove(tmp);
  fem_problem_destroy(&pb);
}

static void check_bad_input(run_case *rc, const double *t_conv, hb_int n) {
  hb_error err;
  fem_problem *p = NULL;
  double *t = malloc((size_t)n * sizeof *t);
  memcpy(t, t_conv, (size_t)n * sizeof *t);
  const fem_problem *coupled = case_problem((case_def *)run_case_thermal(rc));
  t[mesh_num_nodes(case_mesh(run_case_thermal(rc))) + fem_find_lumped(coupled, "cavity")] = NAN;
  int r = run_freeze_problem(rc, t, 0, &p, &err);
  CHECK(r < 0 && p == NULL && strstr(err.msg, "cavity"), "NaN cavity temperature: error naming "
        "the node (%s)", r < 0 ? err.msg : "accepted");
  CHECK(run_freeze_problem(rc, NULL, 0, &p, &err) < 0 && p == NULL, "NULL temp_k is an error");
  CHECK(run_freeze_problem(rc, t_conv, 0, NULL, &err) < 0, "NULL out is an error");
  free(t);
}

int main(void) {
  const char *src = getenv("HOTBOX_SRC");
  char path[4096];
  snprintf(path, sizeof path, "%s/cases/default.ini", src ? src : "..");
  const char *sets[] = {"case.mesh_level=coarse", "heat.cache_dir=none", "heat.tol_k=0.1"};
  hb_error err;
  run_case *rc = NULL;
  CHECK_OK(run_case_load(path, 3, sets, &rc, &err), &err);
  hb_int n = run_num_dofs(rc);
  double *t_conv = malloc((size_t)n * sizeof *t_conv);
  run_steady_result res;
  CHECK_OK(run_steady(rc, NULL, t_conv, &res, &err), &err);
  const case_def *cd = run_case_thermal(rc);
  const fem_problem *coupled = case_problem((case_def *)cd);
  hb_int nn = mesh_num_nodes(case_mesh(cd));

  fem_problem *p = NULL;
  CHECK_OK(run_freeze_problem(rc, t_conv, 0, &p, &err), &err);
  CHECK(fem_num_lumped(p) == 0 && fem_num_dofs(p) == nn, "frozen: no lumped nodes");
  CHECK(fem_num_loads(p) == fem_num_loads(coupled), "frozen: the same %d loads (got %d)",
        fem_num_loads(coupled), fem_num_loads(p));
  CHECK(fem_num_pairs(p) == fem_num_pairs(coupled), "frozen: the same pairs");
  double *t = malloc((size_t)nn * sizeof *t);
  for (hb_int i = 0; i < nn; i++) t[i] = case_initial_temp_k(cd);
  fem_stats st;
  CHECK_OK(fem_solve_steady(p, case_steady_opts(cd), t, &st, &err), &err);
  CHECK(st.converged, "frozen steady solve converged");
  CHECK_NEAR(max_diff(t, t_conv, nn), 0, 1e-6, "max |T_frozen - T_coupled| K");
  double p_flux = power_of(p, t, "flux", "");
  CHECK_NEAR(p_flux / res.power_w, 1, 1e-9, "frozen flux power / friction power");
  CHECK_NEAR(power_of(p, t, "film", "cavity_") / res.power_w, 0, 1e-6,
             "net cavity-film power / friction power");
  CHECK_NEAR(st.imbalance_rel, 0, 1e-8, "frozen energy imbalance (relative)");
  printf("friction %.2f W, cavity %.2f C, %d coupling iterations\n", res.power_w,
         res.cavity_temp_k - HB_KELVIN_OFFSET, res.iterations);
  fem_problem_destroy(&p);

  check_bonded(rc, t_conv);
  check_bad_input(rc, t_conv, n);
  free(t), free(t_conv);
  run_case_destroy(&rc);
  return test_summary();
}
