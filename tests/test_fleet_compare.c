/* hotbox compare's calibration and mismatch localisation on synthetic recordings (coarse
 * mesh of cases/default.ini, the ROM in $HOTBOX_BUILD/fleet-test-cache shared with
 * test_fleet_synth). A two-car train (M01 motor, T01 trailer, 2 wheelsets each: 8 sensors),
 * a short service day (three morning trips at 250-310 km/h; 6 days for seed 1, which also
 * carries the planted effects, 3 days for seeds 2-5), the car types' truth away from the
 * case's start (motor: installation factor 1.2, friction scale 1.1;
 * trailer: 0.9, 0.95), each bearing's own friction factor (sd 3 %) and offset (sd 0.5 K),
 * noise 0.3 K, 0.1 K rounding and dropouts (fleet_synth defaults). Fitted on the first 2
 * days, the rest held out. synth runs on the ROM, compare on the sensor model (fleet.h
 * FLEET_MODEL_SENSOR, [train] rom_tol_k 0.05 K): each fit is 15-35 simulations of the training
 * part per car type, a simulated day ~0.1 s; the synth's days on the ROM cost most.
 *  - null data, 5 seeds: no mismatch at adjusted p < 0.01, and both types' installation
 *    factor and friction scale within 5 % of the truth; the friction scale within 0.3 % of
 *    the truth times the drawn bearings' geometric mean factor (what the data identify); on
 *    seed 1 each sensor's fitted series within 0.075 K of its type simulated at the bearing's
 *    own factor (the factor's second-order term);
 *  - +2 K added by hand to T01:2:1 from day 5: the top mismatch is that sensor alone, scope
 *    bearing, its start within 3 h of day 5, its magnitude within 0.3 K of 2 K;
 *  - every sensor of axle M01:1 raised by 0.01 K per km/h above 100 km/h from day 4: the
 *    top mismatch has scope axle (group M01:1), correlates with speed, starts within 6 h of
 *    day 4;
 *  - on 2 cores and more: the trailer simulated at a calibration on the train's second worker
 *    (the calibration's side-by-side Jacobian columns) equals worker 0's bit for bit. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/core.h"
#include "diagnose/diagnose.h"
#include "fleet/fleet.h"
#include "testutil.h"

#define NSET 4
#define DAYS_NULL 3   /* the null seeds: 2 days fitted, 1 held out */
#define DAYS_EFFECT 6 /* the planted effects (from day 4 and day 5) */
#define NSEED 5
#define DAY_S 86400.0

static char cache_set[4300];
static const char *SETS[NSET] = {"case.mesh_level=coarse", "run.distance_m=30", "run.run_in_m=10",
                                 cache_set};
static const char *CASE = "../cases/default.ini";
static const double TRUTH_INST[2] = {1.2, 0.9}, TRUTH_FS[2] = {1.1, 0.95}; /* motor, trailer */

/* test_fleet_synth's short service day: three trips at 300 km/h (varied per day by synth) */
static const char *PROFILE =
    "time_s,speed_kmh,ambient_c\n"
    "0,0,15\n1800,0,15\n2220,300,15\n4020,300,15\n4320,0,15\n"
    "4620,0,15\n5040,300,15\n6840,300,15\n7140,0,15\n"
    "7440,0,15\n7860,300,15\n9660,300,15\n9960,0,15\n14400,0,15\n";

static void make_recording(const char *dir, unsigned long seed, long days, const char *profile,
                           char *out, size_t n) {
  snprintf(out, n, "%s/rec_%lu.csv", dir, seed);
  static const fleet_synth_car cars[2] = {{"M01", FLEET_MOTOR, 2}, {"T01", FLEET_TRAILER, 2}};
  fleet_synth_opts o = {
      .days = days, .seed = seed, .n_cars = 2, .cars = cars, .service_day = profile, .log = NULL};
  for (int ty = 0; ty < 2; ty++)
    o.installation_factor[ty] = TRUTH_INST[ty], o.friction_scale[ty] = TRUTH_FS[ty];
  hb_error err = {0};
  double t0 = hb_time_s();
  CHECK_OK(fleet_synth_write(CASE, NSET, SETS, &o, out, NULL, &err), &err);
  printf("synth seed %lu, %ld days: %.1f s\n", seed, days, hb_time_s() - t0);
  fflush(stdout);
}

typedef struct result {
  fleet_train *t;
  fleet_calib *cal;
  diag_compare *cmp;
} result;

static void result_free(result *r) {
  diag_compare_destroy(&r->cmp);
  fleet_calib_destroy(&r->cal);
  fleet_train_destroy(&r->t);
}

/* Calibration and analysis of rec (fitted on the first 2 days). */
/* A type simulated at a calibration on the second worker (fleet_train_simulate_type_at, the
 * calibration's side-by-side Jacobian columns) gives the train's own simulation at that
 * calibration bit for bit. */
static void check_workers(fleet_train *t, long n) {
  if (fleet_train_num_workers(t) < 2) return; /* one core: no second worker */
  hb_error err = {0};
  double inst, fs, *a = calloc((size_t)n, sizeof *a), *b = calloc((size_t)n, sizeof *b);
  fleet_train_get_type_calibration(t, FLEET_TRAILER, &inst, &fs);
  CHECK_OK(fleet_train_simulate_class_at(t, 1, FLEET_CLASS_TRAILER, 1.05 * inst, fs, n, a, &err),
           &err);
  CHECK_OK(fleet_train_set_type_calibration(t, FLEET_TRAILER, 1.05 * inst, fs, &err), &err);
  CHECK_OK(fleet_train_simulate_class(t, FLEET_CLASS_TRAILER, 1, n, b, &err), &err);
  CHECK_OK(fleet_train_set_type_calibration(t, FLEET_TRAILER, inst, fs, &err), &err);
  long differ = 0;
  for (long i = 0; i < n; i++) differ += memcmp(&a[i], &b[i], sizeof a[i]) != 0;
  CHECK(differ == 0, "worker 1 at a calibration and worker 0 set to it: %ld of %ld samples differ",
        differ, n);
  free(a), free(b);
}

static void compare(const fleet_rec *rec, result *r) {
  hb_error err = {0};
  double t0 = hb_time_s();
  CHECK_OK(fleet_train_create(CASE, NSET, SETS, rec, FLEET_MODEL_SENSOR, NULL, &r->t, &err), &err);
  fleet_calib_opts co = fleet_calib_opts_default();
  co.train_days = 2;
  CHECK_OK(fleet_calibrate(r->t, &co, &r->cal, &err), &err);
  static int workers_checked;
  if (!workers_checked++) check_workers(r->t, fleet_calib_num_train_samples(r->cal));
  int ns = fleet_rec_num_sensors(rec);
  const double *sim[64];
  for (int s = 0; s < ns; s++) sim[s] = fleet_calib_sim_k(r->cal, s);
  diag_compare_input in = {.rec = rec,
                           .sim_k = sim,
                           .speed_m_s = fleet_train_speed_m_s(r->t),
                           .ambient_k = fleet_train_ambient_k(r->t),
                           .n_train = fleet_calib_num_train_samples(r->cal)};
  CHECK_OK(diag_compare_run(&in, NULL, &r->cmp, &err), &err);
  long calls;
  double sim_s;
  fleet_train_sim_stats(r->t, &calls, &sim_s, NULL);
  printf("compare: %.1f s (%ld simulations, %.1f s)\n", hb_time_s() - t0, calls, sim_s);
  fflush(stdout);
}

static void print_mismatches(const fleet_rec *rec, const diag_compare *c) {
  for (int k = 0; k < diag_compare_num_mismatches(c); k++) {
    const diag_mismatch *m = diag_compare_mismatch(c, k);
    printf(
        "  mismatch %d: %s %s (%d sensors, first %s) %+.2f K %s from %.2f d (%.2f..%.2f), "
        "p %.2g, %d correlates%s%s\n",
        k + 1, diag_scope_name(m->scope), m->group, m->n_sensors,
        fleet_rec_sensor(rec, m->sensor[0])->id, m->magnitude_k, m->signature, m->start_s / DAY_S,
        m->start_min_s / DAY_S, m->start_max_s / DAY_S, m->p_value, m->n_corr,
        m->n_corr ? ", first " : "", m->n_corr ? diag_regressor_name(m->corr[0]) : "");
  }
}

/* The geometric mean of the type's bearings' friction factors drawn by synth (its meta line
 * truth_friction_mult: id=value,...). */
static double drawn_friction_mean(const fleet_rec *rec, fleet_car_type ty) {
  const char *m = fleet_rec_meta(rec, "truth_friction_mult");
  CHECK(m != NULL, "recording has truth_friction_mult");
  double sl = 0;
  int n = 0;
  for (const char *p = m; p && *p;) {
    const char *eq = strchr(p, '='), *end = strchr(p, ',');
    if (!eq) break;
    char id[64];
    snprintf(id, sizeof id, "%.*s", (int)(eq - p), p);
    int s = fleet_rec_find_sensor(rec, id);
    if (s >= 0 && fleet_rec_sensor(rec, s)->type == ty) sl += log(strtod(eq + 1, NULL)), n++;
    p = end ? end + 1 : NULL;
  }
  CHECK(n > 0, "truth_friction_mult lists the type's bearings");
  return n ? exp(sl / n) : NAN;
}

/* Each sensor's fitted series (the type's simulation with the bearing's factor to second
 * order, plus its offset) against the type simulated at that bearing's own factor: within
 * 0.075 K at every sample, a quarter of the sensors' noise (0.3 K). Measured 0.051 K, on the
 * bearing of factor 0.965 during the cold run-up near minute 3300, where the sensor rises 3-5
 * K/min and the friction's response to its factor is most convex (0.025 K at every other
 * sample); 0.026 K before the ROM matched the full model's run-ups (results/validation/rom.md
 * §2f: the rollers' run-up error there was 0.25-0.31 K). The linear term alone was 0.091 K
 * then, 0.5-0.8 K at +-4 % on a hot day. */
static void check_bearing_terms(const fleet_rec *rec, result *r) {
  hb_error err = {0};
  long n = fleet_rec_num_samples(rec);
  double *x = calloc((size_t)n, sizeof *x), worst = 0;
  for (int s = 0; s < fleet_rec_num_sensors(rec); s++) {
    const fleet_calib_sensor *R = fleet_calib_sensor_result(r->cal, s);
    const double *y = fleet_calib_sim_k(r->cal, s);
    CHECK_OK(fleet_train_simulate_class(r->t, fleet_train_sensor_class(r->t, s), R->friction_mult,
                                        n, x, &err),
             &err);
    for (long i = 0; i < n; i++)
      if (isfinite(x[i]) && isfinite(y[i])) worst = fmax(worst, fabs(x[i] + R->offset_k - y[i]));
  }
  printf("bearing factors to second order: max |exact - fitted series| %.4f K\n", worst);
  CHECK_NEAR(worst, 0, 0.075, "bearing factor's second-order series against its own simulation");
  free(x);
}

static void check_null(const char *path, unsigned long seed) {
  hb_error err = {0};
  fleet_rec *rec = NULL;
  CHECK_OK(fleet_rec_read_for_case(path, CASE, NSET, SETS, NULL, &rec, &err), &err);
  result r = {0};
  compare(rec, &r);
  char what[160];
  for (int ty = 0; ty < 2; ty++) {
    const fleet_calib_type *T = fleet_calib_type_result(r.cal, (fleet_car_type)ty);
    CHECK(T != NULL, "seed %lu: type %d calibrated", seed, ty);
    if (!T) continue;
    printf("seed %lu %s: installation %.4f +- %.4f, friction %.4f +- %.4f, corr %+.2f\n", seed,
           fleet_car_type_name((fleet_car_type)ty), T->installation_factor,
           T->se_installation_factor, T->friction_scale, T->se_friction_scale, T->corr_inst_fscale);
    snprintf(what, sizeof what, "seed %lu %s installation factor / truth", seed,
             fleet_car_type_name((fleet_car_type)ty));
    CHECK_NEAR(T->installation_factor / TRUTH_INST[ty], 1, 0.05, what);
    snprintf(what, sizeof what, "seed %lu %s friction scale / truth", seed,
             fleet_car_type_name((fleet_car_type)ty));
    CHECK_NEAR(T->friction_scale / TRUTH_FS[ty], 1, 0.05, what);
    /* the data see the product of the type's scale and a bearing's factor: the scale is the
     * drawn bearings' mean (the calibration's sum-to-zero row), within 0.3 %, a tenth of the
     * bearings' scatter (without the row: off by up to 0.8 % on these seeds, 1.3 % on others) */
    double gm = drawn_friction_mean(rec, (fleet_car_type)ty);
    printf("seed %lu %s: drawn bearings' mean factor %.4f: scale / (truth x mean) %.4f\n", seed,
           fleet_car_type_name((fleet_car_type)ty), gm, T->friction_scale / (TRUTH_FS[ty] * gm));
    snprintf(what, sizeof what, "seed %lu %s friction scale / (truth x drawn bearings' mean)", seed,
             fleet_car_type_name((fleet_car_type)ty));
    CHECK_NEAR(T->friction_scale / (TRUTH_FS[ty] * gm), 1, 0.003, what);
  }
  if (seed == 1) check_bearing_terms(rec, &r);
  print_mismatches(rec, r.cmp);
  snprintf(what, sizeof what, "seed %lu: mismatches on null data", seed);
  CHECK_NEAR(diag_compare_num_mismatches(r.cmp), 0, 0, what);
  result_free(&r);
  fleet_rec_destroy(&rec);
}

static int sensor_of(const fleet_rec *rec, const char *id) {
  int s = fleet_rec_find_sensor(rec, id);
  if (s < 0) {
    fprintf(stderr, "FAIL: no sensor %s\n", id);
    exit(1);
  }
  return s;
}

static void check_step(const char *path) {
  hb_error err = {0};
  fleet_rec *rec = NULL;
  CHECK_OK(fleet_rec_read_for_case(path, CASE, NSET, SETS, NULL, &rec, &err), &err);
  int s = sensor_of(rec, "T01:2:1");
  const double *t = fleet_rec_time_s(rec);
  double *y = fleet_rec_temp_k_rw(rec, s);
  for (long i = 0; i < fleet_rec_num_samples(rec); i++)
    if (t[i] >= 5 * DAY_S) y[i] += 2.0;
  result r = {0};
  compare(rec, &r);
  print_mismatches(rec, r.cmp);
  CHECK(diag_compare_num_mismatches(r.cmp) >= 1, "step: a mismatch found");
  const diag_mismatch *m = diag_compare_mismatch(r.cmp, 0);
  if (m) {
    CHECK(m->scope == DIAG_SCOPE_BEARING, "step: scope %s, expected bearing",
          diag_scope_name(m->scope));
    CHECK(m->n_sensors == 1 && m->sensor[0] == s, "step: top mismatch names %s only",
          fleet_rec_sensor(rec, s)->id);
    CHECK_NEAR(m->start_s / 3600, 5 * 24, 3, "step: start (h), truth day 5");
    CHECK_NEAR(m->magnitude_k, 2.0, 0.3, "step: magnitude (K)");
    CHECK(m->p_value < 0.01, "step: p %.3g < 0.01", m->p_value);
  }
  result_free(&r);
  fleet_rec_destroy(&rec);
}

static void check_axle(const char *path) {
  hb_error err = {0};
  fleet_rec *rec = NULL;
  CHECK_OK(fleet_rec_read_for_case(path, CASE, NSET, SETS, NULL, &rec, &err), &err);
  const double *t = fleet_rec_time_s(rec), *v = fleet_rec_speed_m_s(rec);
  for (int b = 1; b <= 2; b++) {
    char id[16];
    snprintf(id, sizeof id, "M01:1:%d", b);
    double *y = fleet_rec_temp_k_rw(rec, sensor_of(rec, id));
    for (long i = 0; i < fleet_rec_num_samples(rec); i++)
      if (t[i] >= 4 * DAY_S && isfinite(v[i]) && v[i] * 3.6 > 100)
        y[i] += 0.01 * (v[i] * 3.6 - 100);
  }
  result r = {0};
  compare(rec, &r);
  print_mismatches(rec, r.cmp);
  CHECK(diag_compare_num_mismatches(r.cmp) >= 1, "axle: a mismatch found");
  const diag_mismatch *m = diag_compare_mismatch(r.cmp, 0);
  if (m) {
    CHECK(m->scope == DIAG_SCOPE_AXLE && !strcmp(m->group, "M01:1"),
          "axle: scope %s group %s, expected axle M01:1", diag_scope_name(m->scope), m->group);
    int speed = 0;
    for (int k = 0; k < m->n_corr; k++) speed |= m->corr[k] == 0; /* speed_kmh */
    CHECK(speed, "axle: the mismatch correlates with speed");
    CHECK_NEAR(m->start_s / 3600, 4 * 24, 6, "axle: start (h), truth day 4");
    CHECK(m->p_value < 0.01, "axle: p %.3g < 0.01", m->p_value);
  }
  result_free(&r);
  fleet_rec_destroy(&rec);
}

int main(void) {
  const char *build = getenv("HOTBOX_BUILD");
  snprintf(cache_set, sizeof cache_set, "heat.cache_dir=%s/fleet-test-cache",
           build ? build : "/tmp");
  char dir[] = "/tmp/hb_fleet_compare_XXXXXX", prof[64], path[NSEED][4400];
  if (!mkdtemp(dir)) return 1;
  snprintf(prof, sizeof prof, "%s/day.csv", dir);
  FILE *f = fopen(prof, "w");
  if (!f) return 1;
  fputs(PROFILE, f);
  fclose(f);
  double t0 = hb_time_s();
  /* seed 1 carries the planted effects: DAYS_EFFECT days; the others are null seeds */
  for (int k = 0; k < NSEED; k++)
    make_recording(dir, (unsigned long)k + 1, k ? DAYS_NULL : DAYS_EFFECT, prof, path[k],
                   sizeof path[k]);
  for (int k = 0; k < NSEED; k++) check_null(path[k], (unsigned long)k + 1);
  check_step(path[0]);
  check_axle(path[0]);
  for (int k = 0; k < NSEED; k++) remove(path[k]);
  remove(prof);
  rmdir(dir);
  printf("wall time %.1f s\n", hb_time_s() - t0);
  return test_summary();
}
