/* dynamics: time-step convergence (issue 4, test 5). 300 km/h with the default random
 * irregularity (China ballastless, seed 1), run-in 10 m, 25 m with output at every step,
 * once at the automatic step dt and once at dt/2. For every axle box, asserted: the RMS about
 * the mean of the bearing force (the dynamic part, which the static load, 98 % of the RMS,
 * cannot hide) changes by less than 0.5 %, and is at least 300 N (a real excitation, so the
 * check can fail); the peak bearing force changes by less than 1 %; the RMS itself by less
 * than 0.5 % (the tolerance). Printed: the change of the peak roller load. The output samples differ between the
 * two runs (every step of each), so the statistics compare two quadratures of the same
 * time integral, not sample by sample. */
#include "dyn_testutil.h"
#include "testutil.h"

#define SPEED_M_S (300 / 3.6)
#define RUN_IN_M 10.0
#define DISTANCE_M 25.0

static void run(const dyn_model_params *p, dyn_stats *s, dyn_model_info *info) {
  hb_error err;
  CHECK_OK(dyn_test_run(p, SPEED_M_S, RUN_IN_M, DISTANCE_M, 0, s, info, &err), &err);
  CHECK(s->finite, "finite samples");
  printf("  dt %.4g s (%s): %ld steps, %ld samples, wall %.2f s\n", info->dt_s, info->dt_limit,
         info->steps, s->n, info->wall_s);
}

static double rel(double a, double b) { return a / b - 1; }

int main(void) {
  dyn_model_params p;
  dyn_model_params_default(&p);
  p.use_irregularity = 1;
  dyn_stats s1, s2;
  dyn_model_info i1, i2;
  run(&p, &s1, &i1);
  p.dt_s = 0.5 * i1.dt_s;
  run(&p, &s2, &i2);
  CHECK_NEAR(i2.dt_s / i1.dt_s, 0.5, 1e-12, "second run at dt/2");
  double worst = 0, worst_std = 0, worst_peak = 0, worst_q = 0;
  for (int b = 0; b < DYN_MODEL_NBOX; b++) {
    double r = rel(dyn_stats_f_rms(&s2, b), dyn_stats_f_rms(&s1, b));
    double d = rel(dyn_stats_f_std(&s2, b), dyn_stats_f_std(&s1, b));
    double pk = rel(s2.f_max[b], s1.f_max[b]), q = rel(s2.q_max[b], s1.q_max[b]);
    printf("  box %d: RMS F %.1f -> %.1f N (%+.4f %%), RMS(F - mean) %.1f -> %.1f N (%+.3f %%), "
           "peak F %+.3f %%, peak roller %+.3f %%\n",
           b, dyn_stats_f_rms(&s1, b), dyn_stats_f_rms(&s2, b), 100 * r, dyn_stats_f_std(&s1, b),
           dyn_stats_f_std(&s2, b), 100 * d, 100 * pk, 100 * q);
    char label[120];
    snprintf(label, sizeof label, "box %d: RMS bearing force change dt -> dt/2, tol 0.5 %%", b);
    CHECK_NEAR(r, 0, 5e-3, label);
    snprintf(label, sizeof label, "box %d: RMS(F - mean) change dt -> dt/2, tol 0.5 %%", b);
    CHECK_NEAR(d, 0, 5e-3, label);
    snprintf(label, sizeof label, "box %d: RMS(F - mean) >= 300 N (a dynamic load to compare)", b);
    CHECK(dyn_stats_f_std(&s1, b) >= 300, "%s: %.1f N", label, dyn_stats_f_std(&s1, b));
    snprintf(label, sizeof label, "box %d: peak bearing force change dt -> dt/2, tol 1 %%", b);
    CHECK_NEAR(pk, 0, 1e-2, label);
    if (fabs(r) > fabs(worst)) worst = r;
    if (fabs(d) > fabs(worst_std)) worst_std = d;
    if (fabs(pk) > fabs(worst_peak)) worst_peak = pk;
    if (fabs(q) > fabs(worst_q)) worst_q = q;
  }
  printf("  largest changes over the boxes: RMS %+.4f %%, RMS(F - mean) %+.3f %%, peak F %+.3f %%, "
         "peak roller %+.3f %%\n",
         100 * worst, 100 * worst_std, 100 * worst_peak, 100 * worst_q);
  return test_summary();
}
