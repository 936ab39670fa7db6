/* The mismatch search of hotbox compare (diag_compare_run) on residuals made here, without
 * the heat model: a two-car train (M01 motor, T01 trailer, 4 wheelsets each: 16 sensors), 7
 * days of one-minute samples, three trips a day (06:30-09:45, run-up 0.2 m/s^2 to 250-300
 * km/h), the simulation a constant 320 K and the recording the simulation plus AR(1) noise
 * (lag-1 0.8, marginal sd 0.3 K: an assumed sensor noise (seed 000 prints no accuracy) with some memory).
 *  - null: in 20 seeds at most 1 run with a mismatch (adjusted p < 0.01; expected 0);
 *  - +2 K step on T01:2:1 from day 5: scope bearing, that sensor alone, start within 3 h,
 *    magnitude within 0.2 K;
 *  - 0.01 K per km/h above 100 km/h on axle M01:1 from day 4: scope axle, group M01:1, speed
 *    among the correlates, start within 6 h of day 4 (the effect is invisible at night);
 *  - +1 K on every sensor from day 3: scope train; +1 K on every bearing 2 from day 2: scope
 *    side; +1.5 K on car T01 from day 3.5: scope car (also all trailer cars:
 *    reported at the most local scope);
 *  - two effects at once (the step and the axle): both found, each at its scope. */
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "core/core.h"
#include "diagnose/diagnose.h"
#include "fleet/fleet.h"
#include "testutil.h"

#define DAYS 7
#define N (DAYS * 1440)
#define NS 16
#define DAY_S 86400.0

typedef struct data {
  fleet_rec *rec;
  double *sim[NS];
  double sim_buf[NS][N];
} data;

/* Speed of day-time t_h (hours) on a day with cruise speed v (km/h): three trips. */
static double speed_kmh(double h, double v) {
  static const double start[3] = {6.5, 7.6, 8.7}; /* each: 7 min run-up, 45 min cruise, 7 down */
  for (int k = 0; k < 3; k++) {
    double m = (h - start[k]) * 60;
    if (m < 0 || m > 59) continue;
    if (m < 7) return v * m / 7;
    if (m < 52) return v;
    return v * (59 - m) / 7;
  }
  return 0;
}

static void make(data *d, unsigned long seed) {
  fleet_sensor s[NS];
  memset(s, 0, sizeof s);
  for (int k = 0; k < NS; k++) {
    snprintf(s[k].id, sizeof s[k].id, "%s:%d:%d", k < 8 ? "M01" : "T01", (k % 8) / 2 + 1, k % 2 + 1);
    s[k].type = k < 8 ? FLEET_MOTOR : FLEET_TRAILER;
  }
  hb_error err = {0};
  CHECK_OK(fleet_rec_create(N, NS, s, &d->rec, &err), &err);
  gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(r, seed);
  double *t = fleet_rec_time_s_rw(d->rec), *v = fleet_rec_speed_m_s_rw(d->rec);
  double *a = fleet_rec_ambient_k_rw(d->rec);
  double vday[DAYS];
  for (int k = 0; k < DAYS; k++) vday[k] = 250 + 50 * gsl_rng_uniform(r);
  for (long i = 0; i < N; i++) {
    t[i] = 60.0 * (double)i;
    int day = (int)(t[i] / DAY_S);
    v[i] = speed_kmh(fmod(t[i], DAY_S) / 3600, vday[day]) / 3.6;
    a[i] = 288.15;
  }
  const double phi = 0.8, sd = 0.3;
  for (int k = 0; k < NS; k++) {
    double *y = fleet_rec_temp_k_rw(d->rec, k), e = gsl_ran_gaussian(r, sd);
    d->sim[k] = d->sim_buf[k];
    for (long i = 0; i < N; i++) {
      e = phi * e + gsl_ran_gaussian(r, sd * sqrt(1 - phi * phi));
      d->sim_buf[k][i] = 320;
      y[i] = 320 + e;
      if (gsl_rng_uniform(r) < 0.01) y[i] = NAN; /* dropouts */
    }
  }
  gsl_rng_free(r);
}

static void add_step(data *d, const char *id, double from_day, double k) {
  int s = fleet_rec_find_sensor(d->rec, id);
  const double *t = fleet_rec_time_s(d->rec);
  double *y = fleet_rec_temp_k_rw(d->rec, s);
  for (long i = 0; i < N; i++)
    if (t[i] >= from_day * DAY_S) y[i] += k;
}

static void add_speed(data *d, const char *id, double from_day) {
  int s = fleet_rec_find_sensor(d->rec, id);
  const double *t = fleet_rec_time_s(d->rec), *v = fleet_rec_speed_m_s(d->rec);
  double *y = fleet_rec_temp_k_rw(d->rec, s);
  for (long i = 0; i < N; i++)
    if (t[i] >= from_day * DAY_S && v[i] * 3.6 > 100) y[i] += 0.01 * (v[i] * 3.6 - 100);
}

static diag_compare *run(data *d) {
  diag_compare_input in = {.rec = d->rec,
                           .sim_k = (const double *const *)d->sim,
                           .speed_m_s = fleet_rec_speed_m_s(d->rec),
                           .ambient_k = fleet_rec_ambient_k(d->rec),
                           .n_train = 3 * 1440};
  diag_compare *c = NULL;
  hb_error err = {0};
  CHECK_OK(diag_compare_run(&in, NULL, &c, &err), &err);
  for (int k = 0; k < diag_compare_num_mismatches(c); k++) {
    const diag_mismatch *m = diag_compare_mismatch(c, k);
    printf("    %d: %s %s %+.2f K %s from %.3f d (%.3f..%.3f) p %.2g regime %s%s%s\n", k + 1,
           diag_scope_name(m->scope), m->group, m->magnitude_k, m->signature, m->start_s / DAY_S,
           m->start_min_s / DAY_S, m->start_max_s / DAY_S, m->p_value, m->regime,
           m->n_corr ? ", with " : "", m->n_corr ? diag_regressor_name(m->corr[0]) : "");
  }
  return c;
}

static void done(data *d, diag_compare **c) {
  diag_compare_destroy(c);
  fleet_rec_destroy(&d->rec);
}

/* The mismatch of scope sc and group g among the found ones, NULL if none. */
static const diag_mismatch *find(const diag_compare *c, diag_scope sc, const char *g) {
  for (int k = 0; k < diag_compare_num_mismatches(c); k++) {
    const diag_mismatch *m = diag_compare_mismatch(c, k);
    if (m->scope == sc && !strcmp(m->group, g)) return m;
  }
  return NULL;
}

static void check_null(void) {
  int runs_with = 0;
  for (unsigned long seed = 1; seed <= 20; seed++) {
    static data d;
    make(&d, seed);
    diag_compare *c = run(&d);
    runs_with += diag_compare_num_mismatches(c) > 0;
    done(&d, &c);
  }
  printf("null: %d of 20 runs with a mismatch\n", runs_with);
  CHECK(runs_with <= 1, "null: %d of 20 runs report a mismatch (at most 1 expected)", runs_with);
}

static void check_one(const char *what, void (*plant)(data *), diag_scope sc, const char *group,
                      double start_day, double tol_h, double magnitude, int speed) {
  static data d;
  make(&d, 99);
  plant(&d);
  printf("%s:\n", what);
  diag_compare *c = run(&d);
  const diag_mismatch *m = diag_compare_mismatch(c, 0);
  CHECK(m && m->scope == sc && !strcmp(m->group, group), "%s: top mismatch %s %s, expected %s %s",
        what, m ? diag_scope_name(m->scope) : "none", m ? m->group : "", diag_scope_name(sc),
        group);
  if (m) {
    char w[160];
    snprintf(w, sizeof w, "%s: start (h)", what);
    CHECK_NEAR(m->start_s / 3600, start_day * 24, tol_h, w);
    if (magnitude > 0) {
      snprintf(w, sizeof w, "%s: magnitude (K)", what);
      CHECK_NEAR(m->magnitude_k, magnitude, 0.2, w);
    }
    if (speed) {
      int has = 0;
      for (int k = 0; k < m->n_corr; k++) has |= m->corr[k] == 0;
      CHECK(has, "%s: speed among the correlates", what);
    }
    CHECK(m->p_value < 0.01, "%s: p %.3g", what, m->p_value);
  }
  done(&d, &c);
}

static void plant_step(data *d) { add_step(d, "T01:2:1", 5, 2.0); }
static void plant_axle(data *d) {
  add_speed(d, "M01:1:1", 4);
  add_speed(d, "M01:1:2", 4);
}
static void plant_train(data *d) {
  for (int k = 0; k < NS; k++) add_step(d, fleet_rec_sensor(d->rec, k)->id, 3, 1.0);
}
static void plant_side(data *d) {
  for (int k = 0; k < NS; k++)
    if (fleet_rec_sensor(d->rec, k)->bearing == 2) add_step(d, fleet_rec_sensor(d->rec, k)->id, 2, 1.0);
}
static void plant_car(data *d) {
  for (int k = 0; k < NS; k++)
    if (!strcmp(fleet_rec_sensor(d->rec, k)->car, "T01"))
      add_step(d, fleet_rec_sensor(d->rec, k)->id, 3.5, 1.5);
}

static void check_two(void) {
  static data d;
  make(&d, 7);
  plant_step(&d);
  plant_axle(&d);
  printf("step and axle together:\n");
  diag_compare *c = run(&d);
  CHECK(find(c, DIAG_SCOPE_BEARING, "T01:2:1") != NULL, "two effects: the bearing step found");
  CHECK(find(c, DIAG_SCOPE_AXLE, "M01:1") != NULL, "two effects: the axle effect found");
  done(&d, &c);
}

int main(void) {
  double t0 = hb_time_s();
  check_null();
  check_one("step", plant_step, DIAG_SCOPE_BEARING, "T01:2:1", 5, 3, 2.0, 0);
  check_one("axle", plant_axle, DIAG_SCOPE_AXLE, "M01:1", 4, 6, 0, 1);
  check_one("train", plant_train, DIAG_SCOPE_TRAIN, "train", 3, 3, 1.0, 0);
  check_one("side", plant_side, DIAG_SCOPE_SIDE, "bearing-2 side", 2, 3, 1.0, 0);
  check_one("car", plant_car, DIAG_SCOPE_CAR, "T01", 3.5, 3, 1.5, 0);
  check_two();
  printf("wall time %.1f s\n", hb_time_s() - t0);
  return test_summary();
}
