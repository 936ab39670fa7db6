/* dynamics: a wheel flat seen at its axle box (issue 16, seed 004 §4). One flat on wheel 0
 * (the wheel under axle box 0), centred half a turn from the start, smooth rail, 100 km/h,
 * output every step over FLAT_PASSES whole flat periods after a 5 m run-in; the box's
 * vertical acceleration (dyn_model_sample.box_accel_xyz_m_s2[0][2]).
 *   1. shape: at the same depth 0.1 mm the newly formed flat (a chord, edge kinks of its dip
 *      angle) gives a larger vertical RMS than the rounded one (C1, seed 004 eq. (10)):
 *      new / rounded > 1.2 (seed 004 Fig. 13: 5.47; ours ~1.4, see
 *      results/validation/flats.md for why);
 *   2. period: the impacts repeat with the flat period T = 2 pi R / V: each pass's largest
 *      |a| (events above half the run's peak, apart by more than T/2) are T apart within 1 %,
 *      one per pass;
 *   3. length: at equal depth 0.1 mm a rounded flat of 80 mm gives a smaller vertical peak
 *      than one of 40 mm (the dip's curvature ~ d/L^2 falls 4x): peak(80) / peak(40) < 0.7
 *      (seed 004 Fig. 15's trend);
 *   4. zero size: wheel defects on with no flat reproduce the run without defects exactly,
 *      and a rounded flat of 60 mm and depth d perturbs the round wheel's acceleration
 *      linearly in d (max |a_d - a_0| for d = 1e-7 m over that for 1e-8 m = 10 within 1 %;
 *      the Hertz contact's second order is d / delta_static ~ 1e-3), so it vanishes with d.
 * Not duplicated here: test_dyn_flat.c (wheel–rail force peaks, contact loss, Jenkins). */
#include "dyn_testutil.h"
#include "testutil.h"

#define FLAT_PASSES 5
#define RUN_IN_M 5.0
#define SPEED_M_S (100 / 3.6)

static double circumference_m(void) {
  dyn_vehicle_params v;
  dyn_vehicle_params_default(&v);
  return 2 * HB_PI * v.wheel_radius_m;
}

/* One run with flat `type` (DYN_FLAT_NONE: none; defects on unless use_defects = 0). */
static dyn_series run_flat(dyn_flat_type type, double length_m, double depth_m, int use_defects) {
  dyn_model_params p;
  dyn_model_params_default(&p);
  p.use_defects = use_defects;
  dyn_wheel_defects *w = &p.wheel[0];
  w->flat = type;
  w->flat_length_m = length_m, w->flat_depth_m = depth_m;
  w->flat_angle_rad = HB_PI;
  dyn_series s = {0};
  hb_error err;
  dyn_model *m = NULL;
  CHECK_OK(dyn_model_create(&p, &m, &err), &err);
  dyn_model_opts o = {.speed_m_s = SPEED_M_S,
                      .distance_m = FLAT_PASSES * circumference_m(),
                      .run_in_m = RUN_IN_M,
                      .output = dyn_series_add,
                      .user = &s};
  CHECK_OK(dyn_model_run(m, &o, &err), &err);
  dyn_model_destroy(&m);
  CHECK(s.n > 100, "run recorded %ld samples", s.n);
  return s;
}

static double rms(const dyn_series *s) {
  double q = 0;
  for (long i = 0; i < s->n; i++) q += s->a_m_s2[i] * s->a_m_s2[i];
  return sqrt(q / s->n);
}

static double abs_peak(const dyn_series *s) {
  double p = 0;
  for (long i = 0; i < s->n; i++) p = fmax(p, fabs(s->a_m_s2[i]));
  return p;
}

static double max_diff(const dyn_series *a, const dyn_series *b) {
  double d = 0;
  for (long i = 0; i < a->n && i < b->n; i++) d = fmax(d, fabs(a->a_m_s2[i] - b->a_m_s2[i]));
  return d;
}

static void test_shape_and_period(void) {
  printf("-- 1. new vs rounded flat at 0.1 mm depth, 100 km/h; 2. the flat period\n");
  dyn_series nw = run_flat(DYN_FLAT_NEW, 0, 0.1e-3, 1),
             rd = run_flat(DYN_FLAT_ROUNDED, 0, 0.1e-3, 1);
  printf("  vertical RMS: new %.3f, rounded %.3f m/s^2\n", rms(&nw), rms(&rd));
  CHECK(rms(&nw) > 1.2 * rms(&rd), "new / rounded RMS %.3f > 1.2", rms(&nw) / rms(&rd));
  printf("%s new / rounded vertical RMS %.3f > 1.2\n", rms(&nw) > 1.2 * rms(&rd) ? "ok  " : "FAIL",
         rms(&nw) / rms(&rd));
  /* events: |a| above half the peak; a new event starts more than T/2 after the last one */
  double period = circumference_m() / SPEED_M_S, half = 0.5 * abs_peak(&nw);
  double t_ev[4 * FLAT_PASSES], a_ev[4 * FLAT_PASSES];
  int n_ev = 0;
  for (long i = 0; i < nw.n; i++) {
    double a = fabs(nw.a_m_s2[i]), t = nw.t_s[i];
    if (a < half) continue;
    if (n_ev == 0 || t - t_ev[n_ev - 1] > 0.5 * period) {
      if (n_ev == 4 * FLAT_PASSES) break;
      t_ev[n_ev] = t, a_ev[n_ev++] = a;
    } else if (a > a_ev[n_ev - 1]) {
      t_ev[n_ev - 1] = t, a_ev[n_ev - 1] = a;
    }
  }
  CHECK(n_ev == FLAT_PASSES, "%d impacts in %d passes", n_ev, FLAT_PASSES);
  printf("%s %d impacts in %d flat periods\n", n_ev == FLAT_PASSES ? "ok  " : "FAIL", n_ev,
         FLAT_PASSES);
  for (int i = 1; i < n_ev; i++) {
    char label[96];
    snprintf(label, sizeof label, "impact %d - impact %d / T (T = %.2f ms), tol 1 %%", i, i - 1,
             period * 1e3);
    CHECK_NEAR((t_ev[i] - t_ev[i - 1]) / period, 1, 0.01, label);
  }
  dyn_series_free(&nw), dyn_series_free(&rd);
}

static void test_length(void) {
  printf("-- 3. rounded flats of 0.1 mm depth, 40 and 80 mm long, 100 km/h\n");
  dyn_series s40 = run_flat(DYN_FLAT_ROUNDED, 0.040, 0.1e-3, 1);
  dyn_series s80 = run_flat(DYN_FLAT_ROUNDED, 0.080, 0.1e-3, 1);
  double r = abs_peak(&s80) / abs_peak(&s40);
  printf("%s vertical peak 80 mm %.2f / 40 mm %.2f m/s^2 = %.3f < 0.7\n", r < 0.7 ? "ok  " : "FAIL",
         abs_peak(&s80), abs_peak(&s40), r);
  CHECK(r < 0.7, "peak(80 mm) / peak(40 mm) = %.3f < 0.7", r);
  dyn_series_free(&s40), dyn_series_free(&s80);
}

static void test_zero_size(void) {
  printf("-- 4. a vanishing flat is the round wheel\n");
  dyn_series off = run_flat(DYN_FLAT_NONE, 0, 0, 0), on = run_flat(DYN_FLAT_NONE, 0, 0, 1);
  CHECK(off.n == on.n, "same samples");
  CHECK_NEAR(max_diff(&on, &off), 0, 0, "defects on, no flat = defects off (exact)");
  dyn_series d7 = run_flat(DYN_FLAT_ROUNDED, 0.060, 1e-7, 1);
  dyn_series d8 = run_flat(DYN_FLAT_ROUNDED, 0.060, 1e-8, 1);
  double e7 = max_diff(&d7, &off), e8 = max_diff(&d8, &off);
  printf("  max |a_d - a_0|: d = 1e-7 m %.4g, 1e-8 m %.4g m/s^2 (round wheel peak %.4g)\n", e7, e8,
         abs_peak(&off));
  CHECK(e8 > 0, "a 1e-8 m flat changes the series");
  CHECK_NEAR(e7 / e8, 10, 0.1, "linear in depth: diff(1e-7) / diff(1e-8), tol 1 %");
  dyn_series_free(&off), dyn_series_free(&on), dyn_series_free(&d7), dyn_series_free(&d8);
}

int main(void) {
  test_shape_and_period();
  test_length();
  test_zero_size();
  return test_summary();
}
