/* diagnose/mech without the model: the candidate mechanisms of issue 12's table (the eight
 * identifiers, each with the scopes the table gives, parameters with a unit and lo <= typical
 * <= hi); effect specs (targets of every scope, defaults, onset; unknown ids and keys, bounds,
 * scopes not allowed, malformed targets rejected with the reason); which sensors an effect
 * applies to; the perturbations against their definitions: lubricant degradation's friction
 * factor 1 + r (t - t0) / day exactly, solar load 0 at night, the peak at noon and half of it
 * at 08:00 (sin(pi/6)), the sensor lag's time constant, airflow factors multiplying, brake
 * heat only while braking and its energy over a stop the fraction of the axle's kinetic
 * energy, seal friction's heat M (v / 300 km/h)^n omega, two lags on one sensor and an
 * unbuilt route refused; the concealment measure on recordings made here. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "diagnose/diagnose.h"
#include "testutil.h"

#define DAY 86400.0

static void check_table(void) {
  static const struct {
    const char *id;
    unsigned scopes;
  } want[] = {
      {"wheel_flat", 1u << DIAG_SCOPE_AXLE},
      {"gear_side_load", 1u << DIAG_SCOPE_CAR},
      {"lubricant_degradation", 1u << DIAG_SCOPE_BEARING},
      {"brake_heat", (1u << DIAG_SCOPE_CAR) | (1u << DIAG_SCOPE_AXLE)},
      {"solar_load", (1u << DIAG_SCOPE_SIDE) | (1u << DIAG_SCOPE_CAR)},
      {"sensor_lag", (1u << DIAG_SCOPE_BEARING) | (1u << DIAG_SCOPE_CAR)},
      {"seal_friction", (1u << DIAG_SCOPE_BEARING) | (1u << DIAG_SCOPE_CAR_TYPE)},
      {"airflow_shielding", (1u << DIAG_SCOPE_BOGIE) | (1u << DIAG_SCOPE_CAR)},
  };
  CHECK(diag_mech_count() >= 8, "at least the 8 mechanisms (%d)", diag_mech_count());
  for (size_t i = 0; i < sizeof want / sizeof *want; i++) {
    const diag_mech *m = diag_mech_find(want[i].id);
    CHECK(m && m->scopes == want[i].scopes, "%s with the issue's scopes", want[i].id);
  }
  for (int i = 0; i < diag_mech_count(); i++) {
    const diag_mech *m = diag_mech_get(i);
    CHECK(m->description[0] && m->route[0] && m->n_param >= 1, "%s described", m->id);
    for (int k = 0; k < m->n_param; k++) {
      const diag_mech_param *p = &m->param[k];
      CHECK(p->unit[0] && p->lo <= p->def && p->def <= p->hi && p->lo < p->hi,
            "%s.%s: %s, %g <= %g <= %g", m->id, p->key, p->unit, p->lo, p->def, p->hi);
    }
  }
  CHECK(diag_mech_find("nope") == NULL && diag_mech_get(-1) == NULL, "unknown: NULL");
}

static fleet_sensor sensor(const char *id, fleet_car_type ty) {
  fleet_sensor s = {0};
  fleet_parse_sensor_id(id, &s);
  s.type = ty;
  return s;
}

static void check_parse(void) {
  hb_error err = {0};
  diag_effect e;
  static const struct {
    const char *spec;
    diag_scope scope;
  } good[] = {
      {"lubricant_degradation:at=T01:2:1,rate_pct_day=3,onset_day=5", DIAG_SCOPE_BEARING},
      {"wheel_flat:at=T02:3", DIAG_SCOPE_AXLE},
      {"airflow_shielding:at=M01:bogie2,film_factor=0.7", DIAG_SCOPE_BOGIE},
      {"sensor_lag:at=M01", DIAG_SCOPE_CAR},
      {"seal_friction:at=trailer", DIAG_SCOPE_CAR_TYPE},
      {"solar_load:at=bearing2,peak_w=80", DIAG_SCOPE_SIDE},
  };
  for (size_t i = 0; i < sizeof good / sizeof *good; i++) {
    CHECK_OK(diag_effect_parse(good[i].spec, &e, &err), &err);
    CHECK(e.scope == good[i].scope, "%s: scope %s", good[i].spec, diag_scope_name(e.scope));
  }
  CHECK_OK(diag_effect_parse(good[0].spec, &e, &err), &err);
  CHECK(e.value[0] == 3 && e.onset_s == 5 * DAY && e.wheelset == 2 && e.bearing == 1 &&
            !strcmp(e.car, "T01"),
        "lubricant: rate 3, onset day 5, T01:2:1");
  CHECK_OK(diag_effect_parse("sensor_lag:at=M01", &e, &err), &err);
  CHECK(e.value[0] == diag_mech_find("sensor_lag")->param[0].def, "a default parameter");
  static const struct {
    const char *spec, *frag;
  } bad[] = {
      {"bogus:at=T01", "unknown mechanism 'bogus'"},
      {"sensor_lag", "at=... missing"},
      {"sensor_lag:at=T01,tau_s=5", "tau_s=5 s: expected 10..3600"},
      {"sensor_lag:at=T01,tau=5", "has no key 'tau'"},
      {"sensor_lag:at=T01,tau_s=abc", "expected a number"},
      {"sensor_lag:at=T01,onset_day=1", "has no onset"},
      {"lubricant_degradation:at=T01:2:1,onset_day=-1", "onset_day=-1: expected >= 0"},
      {"lubricant_degradation:at=T01", "acts on a bearing, not on a car"},
      {"wheel_flat:at=T01:9", "at=T01:9: expected a bearing"},
      {"wheel_flat:at=T01:bogie7", "expected a bearing"},
      {"solar_load:at=bearing3", "expected a bearing"},
      {"solar_load:at=T01,peak_w", "expected key=value"},
  };
  for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
    int rc = diag_effect_parse(bad[i].spec, &e, &err);
    CHECK(rc < 0 && strstr(err.msg, bad[i].frag), "'%s' rejected: %s", bad[i].spec, err.msg);
  }
  diag_effect_list l;
  CHECK_OK(diag_effect_list_parse("sensor_lag:at=M01;solar_load:at=bearing1", &l, &err), &err);
  CHECK(l.n == 2, "two effects ';'-separated");
  CHECK(diag_effect_list_parse(";", &l, &err) < 0, "no effect: %s", err.msg);
  fleet_sensor s[2] = {sensor("M01:1:1", FLEET_MOTOR), sensor("T01:1:2", FLEET_TRAILER)};
  CHECK_OK(diag_effect_list_check(&l, 2, s, &err), &err);
  CHECK_OK(diag_effect_list_parse("sensor_lag:at=T07", &l, &err), &err);
  CHECK(diag_effect_list_check(&l, 2, s, &err) < 0 && strstr(err.msg, "no sensor of the train"),
        "an effect off the train: %s", err.msg);
}

static void check_applies(void) {
  hb_error err = {0};
  diag_effect e;
  fleet_sensor a = sensor("T01:3:2", FLEET_TRAILER), b = sensor("M02:1:1", FLEET_MOTOR);
  static const struct {
    const char *spec;
    int on_a, on_b;
  } c[] = {
      {"lubricant_degradation:at=T01:3:2", 1, 0},
      {"lubricant_degradation:at=T01:3:1", 0, 0},
      {"wheel_flat:at=T01:3", 1, 0},
      {"airflow_shielding:at=T01:bogie2", 1, 0},
      {"airflow_shielding:at=T01:bogie1", 0, 0},
      {"sensor_lag:at=M02", 0, 1},
      {"seal_friction:at=motor", 0, 1},
      {"solar_load:at=bearing2", 1, 0},
      {"solar_load:at=bearing1", 0, 1},
      {"gear_side_load:at=M02", 0, 1},
      {"gear_side_load:at=T01", 0, 0}, /* a trailer has no gearbox */
  };
  for (size_t i = 0; i < sizeof c / sizeof *c; i++) {
    CHECK_OK(diag_effect_parse(c[i].spec, &e, &err), &err);
    CHECK(diag_effect_applies(&e, &a) == c[i].on_a && diag_effect_applies(&e, &b) == c[i].on_b,
          "%s applies to T01:3:2 %d, M02:1:1 %d", c[i].spec, c[i].on_a, c[i].on_b);
  }
}

static void check_perturb(void) {
  enum { N = 4 * 1440 };
  static double t[N], v[N], fm[N], sw[N], bw[N], ex[RUN_ROM_NEXTRA][N];
  /* 300 km/h until 10:00, braking at 0.5 m/s^2 to rest (about 167 s), then standing */
  for (int i = 0; i < N; i++)
    t[i] = 60.0 * i, v[i] = fmax(0, fmin(300 / 3.6, 300 / 3.6 - 0.5 * (t[i] - 36000)));
  fleet_perturb_buf buf = {.friction_mult_t = fm, .seal_w = sw, .bearing_w = bw};
  for (int j = 0; j < RUN_ROM_NEXTRA; j++) buf.extra_w[j] = ex[j];
  hb_error err = {0};
  diag_effect_list l;
  fleet_perturb p;
  fleet_sensor s = sensor("T01:2:1", FLEET_TRAILER), other = sensor("T01:2:2", FLEET_TRAILER);
  CHECK_OK(diag_effect_list_parse("lubricant_degradation:at=T01:2:1,rate_pct_day=4,onset_day=1;"
                                  "solar_load:at=bearing1,peak_w=100;"
                                  "sensor_lag:at=T01,tau_s=600;"
                                  "airflow_shielding:at=T01,film_factor=0.8;"
                                  "airflow_shielding:at=T01:bogie1,film_factor=0.9",
                                  &l, &err),
           &err);
  fleet_perturb_in in = {.sensor = &s,
                         .n = N,
                         .t_s = t,
                         .speed_m_s = v,
                         .axle_mass_kg = 12000,
                         .wheel_radius_m = 0.43};
  CHECK_OK(diag_effects_perturb(l.e, l.n, &in, &buf, &p, &err), &err);
  double worst = 0;
  for (int i = 0; i < N; i++)
    worst = fmax(worst, fabs(fm[i] - (1 + 0.04 * fmax(0, t[i] - DAY) / DAY)));
  CHECK(p.friction_mult_t == fm, "lubricant: the friction series set");
  CHECK_NEAR(worst, 0, 1e-12, "lubricant: 1 + 4 %/day from day 1, max deviation");
  CHECK_NEAR(fm[N - 1], 1 + 0.04 * (t[N - 1] - DAY) / DAY, 1e-12, "lubricant at the end");
  const double *q = p.extra_w[RUN_ROM_EXTRA_UPPER];
  CHECK(q == ex[RUN_ROM_EXTRA_UPPER] && !p.extra_w[RUN_ROM_EXTRA_AXLE], "solar on the upper half");
  CHECK_NEAR(q[3 * 60], 0, 0, "solar at 03:00 (W)");
  CHECK_NEAR(q[12 * 60], 100, 1e-9, "solar at noon = peak (W)");
  CHECK_NEAR(q[8 * 60], 50, 1e-9, "solar at 08:00 = peak sin(pi/6) (W)");
  CHECK_NEAR(q[1440 + 12 * 60], 100, 1e-9, "solar at noon of day 2 (W)");
  CHECK_NEAR(p.sensor_tau_s, 600, 0, "sensor lag (s)");
  CHECK_NEAR(p.film_factor, 0.72, 1e-12, "airflow: car 0.8 x bogie 0.9");
  in.sensor = &other;
  CHECK_OK(diag_effects_perturb(l.e, l.n, &in, &buf, &p, &err), &err);
  in.sensor = &s;
  CHECK(!p.friction_mult_t && !p.extra_w[RUN_ROM_EXTRA_UPPER] && p.sensor_tau_s == 600,
        "T01:2:2: no lubricant, not the sunny side, the car's lag");
  CHECK_OK(diag_effect_list_parse("sensor_lag:at=T01;sensor_lag:at=T01:2:1", &l, &err), &err);
  CHECK(
      diag_effects_perturb(l.e, l.n, &in, &buf, &p, &err) < 0 && strstr(err.msg, "two sensor_lag"),
      "two lags on one sensor: %s", err.msg);
  /* brake heat: fraction x m a v while braking; its energy over the stop is fraction x the
   * axle's kinetic energy m v^2 / 2 (the trapezoid of the minute samples of m a v, a by central
   * differences, over the 167 s stop: within 2 %), nothing while cruising or standing */
  CHECK_OK(diag_effect_list_parse("brake_heat:at=T01,fraction=0.001", &l, &err), &err);
  CHECK_OK(diag_effects_perturb(l.e, l.n, &in, &buf, &p, &err), &err);
  const double *qa = p.extra_w[RUN_ROM_EXTRA_AXLE];
  double energy = 0;
  for (int i = 1; i < N; i++) energy += 0.5 * (qa[i] + qa[i - 1]) * (t[i] - t[i - 1]);
  double ke = 0.001 * 0.5 * 12000 * (300 / 3.6) * (300 / 3.6);
  CHECK(qa && qa[500] == 0 && qa[1000] == 0 && qa[601] > 0, "brake heat only while braking");
  CHECK_NEAR(energy / ke, 1, 0.02, "brake heat over the stop / (fraction x m v^2 / 2)");
  /* seal friction: M (v / 300 km/h)^n v / r at the seals */
  CHECK_OK(
      diag_effect_list_parse("seal_friction:at=trailer,moment_nm_300=0.5,exponent=2", &l, &err),
      &err);
  CHECK_OK(diag_effects_perturb(l.e, l.n, &in, &buf, &p, &err), &err);
  CHECK(p.seal_w == sw, "seal friction: the seal series set");
  CHECK_NEAR(sw[100], 0.5 * (300 / 3.6) / 0.43, 1e-9, "seal heat at 300 km/h = M omega (W)");
  double v6 = v[601]; /* braking, below 300 km/h */
  CHECK_NEAR(sw[601], 0.5 * pow(v6 / (300 / 3.6), 2) * v6 / 0.43, 1e-9,
             "seal heat while braking = M (v/300)^2 omega (W)");
  CHECK_NEAR(sw[1000], 0, 0, "no seal heat standing (W)");
  /* wheel flat: Q_300 s(v) from the onset, s the study's damping over speed per unit at
   * 300 km/h (0.69 / 0.80 at 150 km/h) */
  CHECK_OK(diag_effect_list_parse("wheel_flat:at=T01:2,heat_w_300=40,onset_day=0.1", &l, &err),
           &err);
  CHECK_OK(diag_effects_perturb(l.e, l.n, &in, &buf, &p, &err), &err);
  CHECK(p.bearing_w == bw && !p.friction_mult_t, "wheel flat: the bearing heat series set");
  CHECK_NEAR(bw[100], 0, 0, "no flat heat before the onset (W)");
  CHECK_NEAR(bw[500], 40, 1e-9, "flat heat at 300 km/h after the onset (W)");
  int i150 = -1;
  for (int i = 600; i < 800 && i150 < 0; i++)
    if (v[i] < 150 / 3.6) i150 = i;
  double sh = 0.69 / 0.8 * v[i150] * 3.6 / 150; /* between 50 and 150 km/h: linear from 0 at 50 */
  if (v[i150] * 3.6 > 50) sh = 0.69 / 0.8 * (v[i150] * 3.6 - 50) / 100;
  CHECK_NEAR(bw[i150], 40 * sh, 1e-9, "flat heat below 150 km/h: the shape (W)");
  CHECK_NEAR(bw[1000], 0, 0, "no flat heat standing (W)");
  CHECK_NEAR(diag_flat_length_mm(0.74), 30, 1e-12, "flat length of 0.74 W: 30 mm (study §1)");
  CHECK_NEAR(diag_flat_length_mm(0.445), 25, 1e-12, "0.445 W: 25 mm (linear between)");
  CHECK(isnan(diag_flat_length_mm(40)), "40 W per bearing: beyond any flat studied");
  /* gear-side load: bearing 1 of a motor car, 1 + k |F| / 1 kN, F the car's four driven
   * wheelsets' share of the train's Davis resistance and inertia. Without a drive in the
   * case: the drive's defaults, CRH3's 0.66 + 0.00245 V + 0.000132 V^2 N/kN (V in km/h) on
   * 447 t with 16 driven wheelsets: at 300 km/h 13.275 N/kN */
  fleet_sensor m1 = sensor("M02:1:1", FLEET_MOTOR), m2 = sensor("M02:1:2", FLEET_MOTOR);
  CHECK_OK(diag_effect_list_parse("gear_side_load:at=M02,friction_per_kn=0.002", &l, &err), &err);
  in.sensor = &m1;
  CHECK_OK(diag_effects_perturb(l.e, l.n, &in, &buf, &p, &err), &err);
  CHECK(p.friction_mult_t == fm, "gear side: bearing 1's friction series set");
  double f300_kn = 4.0 / 16 * 447e3 * 9.81 * 13.275e-3 / 1e3;
  CHECK_NEAR(fm[100], 1 + 0.002 * f300_kn, 1e-6, "gear side at 300 km/h cruising");
  CHECK_NEAR(fm[1000], 1, 0, "gear side standing: no traction");
  double a = (v[602] - v[600]) / 120, vk = v[601] * 3.6;
  double f = 4.0 / 16 * 447e3 * (9.81 * (0.66 + 0.00245 * vk + 0.000132 * vk * vk) / 1e3 + a) / 1e3;
  CHECK(f < 0, "braking: the effort is negative (%g kN)", f);
  CHECK_NEAR(fm[601], 1 + 0.002 * fabs(f), 1e-6, "gear side braking: |effort|");
  /* the case's own drive: half the train mass halves the effort */
  dyn_model_params dp;
  dyn_model_params_default(&dp);
  dp.use_drive = 1, dp.drive.train_mass_kg = 447e3 / 2;
  in.dyn = &dp;
  CHECK_OK(diag_effects_perturb(l.e, l.n, &in, &buf, &p, &err), &err);
  CHECK_NEAR(fm[100], 1 + 0.002 * f300_kn / 2, 1e-6, "gear side on the case's drive");
  in.dyn = NULL;
  in.sensor = &m2;
  CHECK_OK(diag_effects_perturb(l.e, l.n, &in, &buf, &p, &err), &err);
  CHECK(!p.friction_mult_t, "gear side: not on bearing 2");
  in.sensor = &s;
}

/* Concealment on recordings made here: 4 sensors (M01 motor 5 K warmer than T01 trailer), 5
 * days of hourly samples, each day's maximum offset by 0, +2, -2, +1, -1 K (the daily maxima's
 * sd is sqrt(10 / 4) = 1.581 K exactly); an effect of 0.5 K on T01:1:1 from day 3 is concealed
 * (below 1.581 K and the 5 K type difference), one of 3 K is not; the worst sensor named; a
 * recording of another length refused. */
static fleet_rec *make_rec(double step_k, int steps_sensor) {
  static const char *ids[4] = {"M01:1:1", "M01:1:2", "T01:1:1", "T01:1:2"};
  fleet_sensor s[4];
  for (int j = 0; j < 4; j++) s[j] = sensor(ids[j], j < 2 ? FLEET_MOTOR : FLEET_TRAILER);
  hb_error err = {0};
  fleet_rec *r = NULL;
  CHECK_OK(fleet_rec_create(5 * 24, 4, s, &r, &err), &err);
  static const double day_off[5] = {0, 2, -2, 1, -1};
  for (long i = 0; i < 5 * 24; i++) {
    double t = 3600.0 * i, h = fmod(t, DAY) / 3600, shape = sin(HB_PI * h / 24);
    fleet_rec_time_s_rw(r)[i] = t;
    fleet_rec_speed_m_s_rw(r)[i] = 0, fleet_rec_ambient_k_rw(r)[i] = 288;
    for (int j = 0; j < 4; j++) {
      double x = 300 + (j < 2 ? 5 : 0) + (30 + day_off[i / 24]) * shape;
      if (j == steps_sensor && t >= 3 * DAY) x += step_k;
      fleet_rec_temp_k_rw(r, j)[i] = x;
    }
  }
  return r;
}

static void check_concealment(void) {
  hb_error err = {0};
  fleet_rec *a = make_rec(0, -1), *b = make_rec(0.5, 2), *c = make_rec(3, 2);
  diag_concealment k;
  CHECK_OK(diag_concealment_of(a, b, &k, &err), &err);
  CHECK(k.touched == 1 && k.sensor == 2 && k.concealed, "0.5 K on T01:1:1: concealed (%d)",
        k.concealed);
  CHECK_NEAR(k.peak_k, 0.5, 1e-9, "concealment: the effect's peak (K)");
  CHECK_NEAR(k.spread_k, sqrt(10.0 / 4), 1e-9, "concealment: sd of the daily maxima (K)");
  CHECK_NEAR(k.type_gap_k, 5, 1e-9, "concealment: motor - trailer (K)");
  CHECK_OK(diag_concealment_of(a, c, &k, &err), &err);
  CHECK(!k.concealed && k.sensor == 2 && fabs(k.peak_k - 3) < 1e-9, "3 K: seen (peak %.2f K)",
        k.peak_k);
  CHECK_OK(diag_concealment_of(a, a, &k, &err), &err);
  CHECK(k.touched == 0 && !k.concealed && k.sensor == -1, "no effect: nothing touched");
  fleet_rec_destroy(&c);
  fleet_sensor one = sensor("M01:1:1", FLEET_MOTOR);
  CHECK_OK(fleet_rec_create(10, 1, &one, &c, &err), &err);
  CHECK(diag_concealment_of(a, c, &k, &err) < 0 && strstr(err.msg, "recordings of"),
        "another layout refused: %s", err.msg);
  fleet_rec_destroy(&a), fleet_rec_destroy(&b), fleet_rec_destroy(&c);
}

int main(void) {
  check_table();
  check_concealment();
  check_parse();
  check_applies();
  check_perturb();
  return test_summary();
}
