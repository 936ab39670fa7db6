/* fleet/synth — synthetic recordings from hotbox's own model (fleet.h, `hotbox synth`).
 *
 * Service. The service-day profile (loads/profiles/service_day.csv: a day of trips at 300 and
 * 200 km/h with run-ups, braking and station stops) is cut into trips (from a standstill to
 * the next one) and the stops between them. Day d runs its first N - U{0..trips_dropped_max}
 * trips, departing at the profile's first departure (clock profile_start_h + its time) plus
 * N(0, departure_jitter_s); each trip's speeds are scaled by F ~ U(cruise_factor_lo, hi), its
 * constant-speed (cruise) segments lengthened by exp(N(0, cruise_time_sd)), its run-up and
 * braking segments by F (the same acceleration); each stop by exp(N(0, stop_time_sd)). The
 * night between days is spent standing (speed 0, still sampled), at least min_depot_s.
 *
 * Ambient. T_a(t) = T_mean + D(t) + A(t) s(h): T_mean the case's [heat] ambient_c, D the
 * daily mean's anomaly, an AR(1) D_d = phi D_{d-1} + sd z (stationary start), A the day's
 * half range diurnal_amp_k (1 + diurnal_amp_sd z), both linear between noons; s(h) = -cos
 * rising from -1 at t_min_h to +1 at t_max_h, cos falling back over the other 24 - (t_max -
 * t_min) hours (a day's minimum near sunrise, its maximum in the afternoon). Clipped to
 * [-60, 60] °C.
 *
 * Sensors. Bearing s draws friction_mult = 1 + friction_sd z and a mounting offset
 * N(0, offset_sd_k) clipped to +-offset_clip_k; its temperature is fleet_train_simulate's
 * (the ROM), plus N(0, noise_sd_k) noise, rounded to quantum_k; then isolated dropouts
 * (probability dropout_p per sample) and Poisson(dropout_runs_per_day x days) runs of
 * U{dropout_run_min..max} missing samples.
 *
 * Draws: GSL MT19937, one generator per stream seeded with FNV-1a(seed, stream name):
 * "service", "ambient", "bearing:<id>", "sensor:<id>".
 * Sources: docs/references.md. */
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "fleet/fleet.h"

#define DAY_S 86400.0

fleet_synth_params fleet_synth_params_default(void) {
  return (fleet_synth_params){
      .profile_start_h = 6, /* loads/profiles/README.md: service_day.csv's t = 0 is 06:00 */
      .departure_jitter_s = 900,
      .trips_dropped_max = 4,
      .cruise_factor_lo = 250.0 / 300, /* 300 km/h trips cruise at 250..310 km/h */
      .cruise_factor_hi = 310.0 / 300,
      .cruise_time_sd = 0.15,
      .stop_time_sd = 0.35,
      .min_depot_s = 4 * 3600,
      .diurnal_amp_k = 4,
      .diurnal_amp_sd = 0.3,
      .t_min_h = 5,
      .t_max_h = 15,
      .drift_phi = 0.7,
      .drift_sd_k = 2,
      .friction_sd = 0.03,
      .offset_sd_k = 0.5,
      .offset_clip_k = 1,
      .noise_sd_k = 0.3,
      .quantum_k = 0.1,
      .dropout_p = 0.005,
      .dropout_runs_per_day = 0.5,
      .dropout_run_min = 3,
      .dropout_run_max = 30,
      .sampling_s = 60, /* seed 000 §4: every axle box's temperature once a minute */
  };
}

/* ---- the train's layout ------------------------------------------------------------------ */

static int car_id_ok(const char *id) {
  char s[FLEET_CAR_MAX + 8];
  if (strlen(id) >= FLEET_CAR_MAX) return 0;
  snprintf(s, sizeof s, "%.*s:1:1", FLEET_CAR_MAX - 1, id);
  return fleet_parse_sensor_id(s, NULL) == HB_OK;
}

int fleet_synth_parse_train(const char *spec, fleet_synth_car *cars, int max, int *n,
                            hb_error *err) {
  *n = 0;
  for (const char *p = spec;;) {
    size_t len = strcspn(p, ",");
    char item[96], id[64], type[32], extra;
    int ws = 4;
    fleet_car_type ty;
    int k = 0;
    if (len < sizeof item) {
      memcpy(item, p, len);
      item[len] = 0;
      k = sscanf(item, " %63[^: ] : %31[^: ] : %d %c", id, type, &ws, &extra);
      if (k == 2) ws = 4;
    }
    if ((k != 2 && k != 3) || !car_id_ok(id) || fleet_car_type_parse(type, &ty) < 0 || ws < 1 ||
        ws > 8)
      return hb_fail(err, HB_ERR_PARSE,
                     "--train: entry %d '%.*s': expected <car>:motor or <car>:trailer, optionally "
                     ":<wheelsets 1..8> (e.g. M01:motor,T02:trailer:4), car ids 1..15 characters "
                     "[A-Za-z0-9_-]",
                     *n + 1, (int)len, p);
    for (int j = 0; j < *n; j++)
      if (!strcmp(cars[j].id, id))
        return hb_fail(err, HB_ERR_PARSE, "--train: car %s given twice", id);
    if (*n == max) return hb_fail(err, HB_ERR_PARSE, "--train: more than %d cars", max);
    snprintf(cars[*n].id, sizeof cars[*n].id, "%s", id);
    cars[*n].type = ty;
    cars[(*n)++].wheelsets = ws;
    if (!p[len]) break;
    p += len + 1;
  }
  return HB_OK;
}

/* ---- random streams ---------------------------------------------------------------------- */

static gsl_rng *stream(unsigned long seed, const char *name, hb_error *err) {
  gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
  if (!r) {
    hb_fail(err, HB_ERR_MEM, "out of memory (random number generator)");
    return NULL;
  }
  uint64_t h = hb_fnv1a(HB_FNV_OFFSET, &seed, sizeof seed);
  h = hb_fnv1a(h, name, strlen(name));
  gsl_rng_set(r, (unsigned long)h);
  return r;
}

static double clip(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

/* ---- the service ------------------------------------------------------------------------- */

typedef struct profile_shape {
  int np;
  double *t, *v; /* the profile's points */
  int ntrip;
  int *a, *b; /* trip k: points a[k] (standstill or the first point) .. b[k] */
} profile_shape;

static void shape_free(profile_shape *s) {
  free(s->t), free(s->v), free(s->a), free(s->b);
  memset(s, 0, sizeof *s);
}

static int shape_read(const char *path, profile_shape *s, hb_error *err) {
  case_profile *p = NULL;
  HB_CALL(case_profile_read(path, &p, err));
  int np = case_profile_num_points(p), r = HB_OK;
  s->np = np;
  s->t = hb_calloc((size_t)np, sizeof *s->t, err);
  s->v = hb_calloc((size_t)np, sizeof *s->v, err);
  s->a = hb_calloc((size_t)np, sizeof *s->a, err);
  s->b = hb_calloc((size_t)np, sizeof *s->b, err);
  if (!s->t || !s->v || !s->a || !s->b) r = HB_ERR_MEM;
  for (int i = 0; r == HB_OK && i < np; i++) {
    double ta;
    case_profile_point(p, i, &s->t[i], &s->v[i], &ta);
  }
  case_profile_destroy(&p);
  for (int i = 0; r == HB_OK && i + 1 < np;) {
    if (!(s->v[i + 1] > 0) && !(s->v[i] > 0)) {
      i++;
      continue;
    }
    int b = i + 1;
    while (b + 1 < np && s->v[b] > 0) b++;
    s->a[s->ntrip] = i, s->b[s->ntrip++] = b;
    i = b;
  }
  if (r == HB_OK && s->ntrip == 0)
    r = hb_fail(err, HB_ERR_VALUE, "%s: no trip (no speed above 0): nothing to vary", path);
  if (r < 0) shape_free(s);
  return r;
}

typedef struct plan {
  long n;
  hb_int cap;
  double *pt; /* (time, speed) points, piecewise linear; 0 before the first and after the last */
  int trips;
} plan;

static int plan_add(plan *p, double t, double v, hb_error *err) {
  HB_CALL(hb_grow((void **)&p->pt, &p->cap, 2 * (p->n + 1), sizeof *p->pt, err));
  p->pt[2 * p->n] = t, p->pt[2 * p->n + 1] = v;
  p->n++;
  return HB_OK;
}

/* Trip k of the profile from time *t on with speed factor f and cruise factor c. */
static int plan_trip(plan *p, const profile_shape *s, int k, double f, double c, double *t,
                     hb_error *err) {
  HB_CALL(plan_add(p, *t, s->v[s->a[k]] * f, err));
  for (int i = s->a[k] + 1; i <= s->b[k]; i++) {
    double dt = s->t[i] - s->t[i - 1], dv = s->v[i] - s->v[i - 1];
    *t += dt * (fabs(dv) < 1e-9 ? c : f);
    HB_CALL(plan_add(p, *t, s->v[i] * f, err));
  }
  p->trips++;
  return HB_OK;
}

static int plan_days(plan *p, const profile_shape *s, const fleet_synth_params *q, long days,
                     gsl_rng *r, hb_error *err) {
  double end = -INFINITY, horizon = days * DAY_S;
  HB_CALL(plan_add(p, 0, 0, err));
  for (long d = 0; d < days; d++) {
    double jit = clip(gsl_ran_gaussian(r, q->departure_jitter_s), -3 * q->departure_jitter_s,
                      3 * q->departure_jitter_s);
    double t = d * DAY_S + q->profile_start_h * 3600 + s->t[s->a[0]] + jit;
    t = fmax(t, end + q->min_depot_s);
    int drop = (int)gsl_rng_uniform_int(r, (unsigned long)q->trips_dropped_max + 1);
    int ntrip = s->ntrip - drop < 1 ? 1 : s->ntrip - drop;
    for (int k = 0; k < ntrip && t < horizon; k++) {
      double f = gsl_ran_flat(r, q->cruise_factor_lo, q->cruise_factor_hi);
      double c = exp(gsl_ran_gaussian(r, q->cruise_time_sd));
      HB_CALL(plan_trip(p, s, k, f, c, &t, err));
      if (k + 1 < ntrip) {
        double stop = s->t[s->a[k + 1]] - s->t[s->b[k]];
        t += fmax(stop * exp(gsl_ran_gaussian(r, q->stop_time_sd)), q->sampling_s);
      }
    }
    end = t;
  }
  return HB_OK;
}

/* Speed at the sample times (m/s), from the plan's points. */
static void plan_sample(const plan *p, long n, const double *ts, double *v) {
  long k = 0;
  for (long i = 0; i < n; i++) {
    while (k + 1 < p->n && p->pt[2 * (k + 1)] <= ts[i]) k++;
    if (k + 1 >= p->n) {
      v[i] = ts[i] == p->pt[2 * k] ? p->pt[2 * k + 1] : 0;
      continue;
    }
    double t0 = p->pt[2 * k], t1 = p->pt[2 * k + 2], v0 = p->pt[2 * k + 1], v1 = p->pt[2 * k + 3];
    v[i] = t1 > t0 ? v0 + (v1 - v0) * (ts[i] - t0) / (t1 - t0) : v1;
    v[i] = clip(v[i], 0, FLEET_SPEED_MAX_KMH / 3.6);
  }
}

/* ---- the ambient ------------------------------------------------------------------------- */

/* -1 at t_min_h, +1 at t_max_h, half-cosines between (clock hours). */
static double diurnal(double h, double t_min_h, double t_max_h) {
  double rise = fmod(t_max_h - t_min_h + 24, 24), x = fmod(fmod(h - t_min_h, 24) + 24, 24);
  if (rise <= 0 || rise >= 24) return 0;
  return x < rise ? -cos(HB_PI * x / rise) : cos(HB_PI * (x - rise) / (24 - rise));
}

static int ambient_series(const fleet_synth_params *q, double mean_c, long days, long n,
                          const double *ts, gsl_rng *r, double *ta_k, hb_error *err) {
  double *drift = hb_calloc((size_t)days, sizeof *drift, err),
         *amp = hb_calloc((size_t)days, sizeof *amp, err);
  if (!drift || !amp) {
    free(drift), free(amp);
    return HB_ERR_MEM;
  }
  double phi = clip(q->drift_phi, -0.999, 0.999);
  for (long d = 0; d < days; d++) {
    double z = gsl_ran_gaussian(r, 1);
    drift[d] =
        d == 0 ? q->drift_sd_k / sqrt(1 - phi * phi) * z : phi * drift[d - 1] + q->drift_sd_k * z;
    amp[d] = q->diurnal_amp_k * clip(1 + q->diurnal_amp_sd * gsl_ran_gaussian(r, 1), 0.2, 2);
  }
  for (long i = 0; i < n; i++) {
    double u = ts[i] / DAY_S - 0.5, w = u - floor(u);
    long d0 = (long)floor(u), d1 = d0 + 1;
    d0 = d0 < 0 ? 0 : (d0 >= days ? days - 1 : d0);
    d1 = d1 < 0 ? 0 : (d1 >= days ? days - 1 : d1);
    double dr = drift[d0] + w * (drift[d1] - drift[d0]), a = amp[d0] + w * (amp[d1] - amp[d0]);
    double h = fmod(ts[i] / 3600, 24);
    ta_k[i] =
        clip(mean_c + dr + a * diurnal(h, q->t_min_h, q->t_max_h), -60, 60) + HB_KELVIN_OFFSET;
  }
  free(drift), free(amp);
  return HB_OK;
}

/* The case's [heat] ambient_c with the overrides (the ambient's mean). */
static int case_ambient_c(const char *case_path, int nset, const char *const *sets, double *out,
                          hb_error *err) {
  hb_cfg *c = NULL;
  int rc = hb_cfg_load(case_path, &c, err);
  for (int i = 0; rc == HB_OK && i < nset; i++) rc = hb_cfg_set(c, sets[i], err);
  if (rc == HB_OK) rc = hb_cfg_double(c, "heat", "ambient_c", 0, 20, -60, 60, out, err);
  hb_cfg_destroy(&c);
  return rc;
}

/* ---- the sensors ------------------------------------------------------------------------- */

static void bearing_truth(const fleet_synth_params *q, gsl_rng *r, fleet_bearing_params *bp) {
  bp->friction_mult = fmax(1 + q->friction_sd * gsl_ran_gaussian(r, 1), 0.05);
  bp->offset_k = clip(gsl_ran_gaussian(r, q->offset_sd_k), -q->offset_clip_k, q->offset_clip_k);
}

/* Noise, quantisation and dropouts on a simulated series (in place); missing samples counted. */
static long sensor_effects(const fleet_synth_params *q, long days, long n, gsl_rng *r, double *x) {
  for (long i = 0; i < n; i++) {
    if (isnan(x[i])) continue;
    double c = x[i] - HB_KELVIN_OFFSET + gsl_ran_gaussian(r, q->noise_sd_k);
    if (q->quantum_k > 0) c = rint(c / q->quantum_k) * q->quantum_k;
    x[i] = c + HB_KELVIN_OFFSET;
  }
  for (long i = 0; i < n; i++)
    if (gsl_rng_uniform(r) < q->dropout_p) x[i] = NAN;
  unsigned int runs = gsl_ran_poisson(r, q->dropout_runs_per_day * days);
  int lo = q->dropout_run_min < 1 ? 1 : q->dropout_run_min;
  int hi = q->dropout_run_max < lo ? lo : q->dropout_run_max;
  for (unsigned int k = 0; k < runs; k++) {
    long a = (long)gsl_rng_uniform_int(r, (unsigned long)n);
    long len = lo + (long)gsl_rng_uniform_int(r, (unsigned long)(hi - lo + 1));
    for (long i = a; i < a + len && i < n; i++) x[i] = NAN;
  }
  long m = 0;
  for (long i = 0; i < n; i++) m += isnan(x[i]) != 0;
  return m;
}

/* ---- the recording ----------------------------------------------------------------------- */

typedef struct synth {
  const fleet_synth_opts *o;
  fleet_synth_params q;
  int ncar;
  const fleet_synth_car *cars;
  int ns;
  fleet_sensor *sensors;
  fleet_bearing_params *truth;
  long n;
  fleet_rec *rec;
  fleet_train *train;
  profile_shape shape;
  plan plan;
} synth;

static const fleet_synth_car DEFAULT_CARS[2] = {{"M01", FLEET_MOTOR, 4}, {"T01", FLEET_TRAILER, 4}};

int fleet_synth_sensors(int n_cars, const fleet_synth_car *cars, fleet_sensor *out, int max, int *n,
                        hb_error *err) {
  if (n_cars <= 0) n_cars = 2, cars = DEFAULT_CARS;
  int ns = 0;
  for (int c = 0; c < n_cars; c++) {
    if (!car_id_ok(cars[c].id) || cars[c].wheelsets < 1 || cars[c].wheelsets > 8)
      return hb_fail(err, HB_ERR_VALUE,
                     "car %d '%s': %d wheelsets, expected an id as in a sensor "
                     "id and 1..8 wheelsets",
                     c + 1, cars[c].id, cars[c].wheelsets);
    ns += 2 * cars[c].wheelsets;
  }
  if (ns > max) return hb_fail(err, HB_ERR_VALUE, "%d sensors, at most %d", ns, max);
  *n = 0;
  for (int c = 0; c < n_cars; c++)
    for (int w = 1; w <= cars[c].wheelsets; w++)
      for (int b = 1; b <= 2; b++) {
        fleet_sensor *s = &out[(*n)++];
        snprintf(s->id, sizeof s->id, "%.15s:%d:%d", cars[c].id, w, b);
        snprintf(s->car, sizeof s->car, "%.15s", cars[c].id);
        s->wheelset = w, s->bearing = b, s->type = cars[c].type;
      }
  return HB_OK;
}

static int layout(synth *y, hb_error *err) {
  y->ncar = y->o->n_cars > 0 ? y->o->n_cars : 2;
  y->cars = y->o->n_cars > 0 ? y->o->cars : DEFAULT_CARS;
  y->sensors = hb_calloc(FLEET_MAX_SENSORS, sizeof *y->sensors, err);
  if (!y->sensors) return HB_ERR_MEM;
  HB_CALL(fleet_synth_sensors(y->ncar, y->cars, y->sensors, FLEET_MAX_SENSORS, &y->ns, err));
  y->truth = hb_calloc((size_t)y->ns, sizeof *y->truth, err);
  return y->truth ? HB_OK : HB_ERR_MEM;
}

/* Time, speed and ambient of the recording. */
static int inputs(synth *y, const char *case_path, int nset, const char *const *sets,
                  const char *service_day, hb_error *err) {
  const fleet_synth_opts *o = y->o;
  double mean_c;
  HB_CALL(case_ambient_c(case_path, nset, sets, &mean_c, err));
  HB_CALL(shape_read(service_day, &y->shape, err));
  y->n = (long)floor(o->days * DAY_S / y->q.sampling_s + 1e-9);
  HB_CALL(fleet_rec_create(y->n, y->ns, y->sensors, &y->rec, err));
  double *ts = fleet_rec_time_s_rw(y->rec);
  for (long i = 0; i < y->n; i++) ts[i] = i * y->q.sampling_s;
  gsl_rng *rs = stream(o->seed, "service", err), *ra = stream(o->seed, "ambient", err);
  int rc = rs && ra ? HB_OK : HB_ERR_MEM;
  if (rc == HB_OK) rc = plan_days(&y->plan, &y->shape, &y->q, o->days, rs, err);
  if (rc == HB_OK) plan_sample(&y->plan, y->n, ts, fleet_rec_speed_m_s_rw(y->rec));
  if (rc == HB_OK)
    rc = ambient_series(&y->q, mean_c, o->days, y->n, ts, ra, fleet_rec_ambient_k_rw(y->rec), err);
  if (rs) gsl_rng_free(rs);
  if (ra) gsl_rng_free(ra);
  return rc;
}

static int set_meta(fleet_rec *r, const char *key, hb_error *err, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
static int set_meta(fleet_rec *r, const char *key, hb_error *err, const char *fmt, ...) {
  char buf[4000];
  va_list ap;
  va_start(ap, fmt);
  int k = vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  if (k < 0 || (size_t)k >= sizeof buf)
    return hb_fail(err, HB_ERR_VALUE,
                   "meta %s: longer than %zu characters (too many sensors for "
                   "one header line)",
                   key, sizeof buf - 1);
  return fleet_rec_set_meta(r, key, buf, err);
}

static int header_meta(synth *y, const char *case_path, hb_error *err) {
  const fleet_synth_opts *o = y->o;
  char cars[2048] = "", probes[1024];
  for (int c = 0; c < y->ncar; c++)
    snprintf(cars + strlen(cars), sizeof cars - strlen(cars), "%s%s %s", c ? ", " : "",
             y->cars[c].id, fleet_car_type_name(y->cars[c].type));
  fleet_train_cfg_probe_list(fleet_train_config(y->train), probes, sizeof probes);
  HB_CALL(set_meta(y->rec, "train", err, "synthetic (hotbox synth): %s", cars));
  HB_CALL(set_meta(y->rec, "sampling_s", err, "%g", y->q.sampling_s));
  HB_CALL(set_meta(y->rec, "sensor_location", err, "axle box top (mean of %s)", probes));
  HB_CALL(set_meta(y->rec, "synth_seed", err, "%lu", o->seed));
  HB_CALL(set_meta(y->rec, "synth_days", err, "%ld", o->days));
  HB_CALL(set_meta(y->rec, "synth_case", err, "%s", case_path));
  const char *rp = run_rom_path(fleet_train_rom(y->train));
  if (o->truth_effects) HB_CALL(set_meta(y->rec, "truth_effects", err, "%s", o->truth_effects));
  return set_meta(y->rec, "synth_model", err, "%s", rp[0] ? rp : "(not stored)");
}

/* truth_friction_mult, truth_offset_k, truth_calibration (installation factor / friction
 * scale per car type). */
static int truth_meta(synth *y, hb_error *err) {
  char fm[4000], off[4000];
  size_t a = 0, b = 0;
  for (int j = 0; j < y->ns; j++) {
    a += (size_t)snprintf(fm + a, a < sizeof fm ? sizeof fm - a : 0, "%s%s=%.4f", j ? "," : "",
                          y->sensors[j].id, y->truth[j].friction_mult);
    b += (size_t)snprintf(off + b, b < sizeof off ? sizeof off - b : 0, "%s%s=%+.3f", j ? "," : "",
                          y->sensors[j].id, y->truth[j].offset_k);
  }
  if (a >= sizeof fm || b >= sizeof off)
    return hb_fail(err, HB_ERR_VALUE,
                   "%d sensors: the truth lines would be longer than %zu "
                   "characters (a recording's header line holds at most 4095)",
                   y->ns, sizeof fm - 1);
  HB_CALL(fleet_rec_set_meta(y->rec, "truth_friction_mult", fm, err));
  HB_CALL(fleet_rec_set_meta(y->rec, "truth_offset_k", off, err));
  char cal[256] = "";
  for (int ty = 0; ty < 2; ty++) {
    double inst, fs;
    if (fleet_train_get_type_calibration(y->train, (fleet_car_type)ty, &inst, &fs) < 0) continue;
    snprintf(cal + strlen(cal), sizeof cal - strlen(cal), "%s%s=%.4f/%.4f", cal[0] ? "," : "",
             fleet_car_type_name((fleet_car_type)ty), inst, fs);
  }
  return fleet_rec_set_meta(y->rec, "truth_calibration", cal, err);
}

static void synth_free(synth *y) {
  fleet_train_destroy(&y->train);
  fleet_rec_destroy(&y->rec);
  shape_free(&y->shape);
  free(y->plan.pt), free(y->sensors), free(y->truth);
}

/* Sensor j through the model (with its planted effects, y->o->perturb, series in buf) into
 * sim, then its noise, quantisation and dropouts, into the recording's column; *missing
 * counts its dropped samples. */
static int simulate_sensor(synth *y, int j, double *sim, fleet_perturb_buf *buf, long *missing,
                           hb_error *err) {
  FILE *log = y->o->log;
  const char *id = y->sensors[j].id;
  char name[64];
  snprintf(name, sizeof name, "bearing:%s", id);
  gsl_rng *rb = stream(y->o->seed, name, err);
  snprintf(name, sizeof name, "sensor:%s", id);
  gsl_rng *rn = rb ? stream(y->o->seed, name, err) : NULL;
  int rc = rb && rn ? HB_OK : HB_ERR_MEM;
  if (rc == HB_OK) {
    bearing_truth(&y->q, rb, &y->truth[j]);
    double ts = hb_time_s();
    fleet_perturb p = {0};
    if (y->o->perturb) {
      const fleet_sensor *s = fleet_rec_sensor(y->rec, j);
      run_case *cs = fleet_train_case(y->train, s->type);
      fleet_perturb_in in = {.sensor = s,
                             .n = y->n,
                             .t_s = fleet_rec_time_s(y->rec),
                             .speed_m_s = fleet_train_speed_m_s(y->train),
                             .axle_mass_kg = run_case_axle_mass_kg(cs),
                             .wheel_radius_m = run_case_wheel_radius_m(cs),
                             .dyn = run_case_dyn_params(cs)};
      rc = y->o->perturb(y->o->perturb_user, &in, buf, &p, err);
    }
    if (rc == HB_OK) rc = fleet_train_simulate_perturbed(y->train, j, &y->truth[j], &p, sim, err);
    if (rc == HB_OK) {
      *missing += sensor_effects(&y->q, y->o->days, y->n, rn, sim);
      memcpy(fleet_rec_temp_k_rw(y->rec, j), sim, (size_t)y->n * sizeof *sim);
      if (log)
        fprintf(log, "synth: sensor %d/%d %s: friction x%.4f, offset %+.2f K (%.1f s)\n", j + 1,
                y->ns, id, y->truth[j].friction_mult, y->truth[j].offset_k, hb_time_s() - ts);
    }
  }
  if (rb) gsl_rng_free(rb);
  if (rn) gsl_rng_free(rn);
  return rc;
}

typedef struct type_job {
  synth *y;
  fleet_car_type ty;
  double *sim; /* n, then the perturbation's series: n each */
  fleet_perturb_buf buf;
  long missing;
  hb_error err;
  int rc;
} type_job;

/* The sensors of one car type, in order. */
static void *simulate_type_sensors(void *arg) {
  type_job *jb = arg;
  jb->rc = HB_OK;
  for (int j = 0; jb->rc == HB_OK && j < jb->y->ns; j++)
    if (jb->y->sensors[j].type == jb->ty)
      jb->rc = simulate_sensor(jb->y, j, jb->sim, &jb->buf, &jb->missing, &jb->err);
  return NULL;
}

/* Every sensor: the two car types on a thread each (a motor car's two model classes on one; each
 * sensor's draws are its own, so the recording does not depend on the order), BLAS on one thread.
 */
static int simulate_sensors(synth *y, fleet_synth_stats *st, hb_error *err) {
  double t0 = hb_time_s();
  type_job jb[2] = {{.y = y, .ty = FLEET_MOTOR}, {.y = y, .ty = FLEET_TRAILER}};
  size_t n = (size_t)y->n;
  for (int k = 0; k < 2; k++)
    if (!(jb[k].sim = hb_calloc(n, sizeof(double), err)) ||
        fleet_perturb_buf_alloc((long)n, &jb[k].buf, err) < 0) {
      for (int j = 0; j <= k; j++) free(jb[j].sim), fleet_perturb_buf_free(&jb[j].buf);
      return HB_ERR_MEM;
    }
  int nb = fem_blas_threads(1);
  hb_run_pair(simulate_type_sensors, &jb[0], &jb[1]);
  if (nb > 1) fem_blas_threads(nb);
  for (int k = 0; k < 2; k++) free(jb[k].sim), fleet_perturb_buf_free(&jb[k].buf);
  for (int k = 0; k < 2; k++)
    if (jb[k].rc < 0) {
      *err = jb[k].err;
      return jb[k].rc;
    }
  st->missing = jb[0].missing + jb[1].missing;
  st->t_simulate_s = hb_time_s() - t0;
  return HB_OK;
}

static int run_synth(synth *y, const char *case_path, int nset, const char *const *sets,
                     const char *out_path, fleet_synth_stats *st, hb_error *err) {
  const fleet_synth_opts *o = y->o;
  if (o->days < 1 || o->days > FLEET_SYNTH_MAX_DAYS)
    return hb_fail(err, HB_ERR_VALUE, "%ld days: expected 1..%d", o->days, FLEET_SYNTH_MAX_DAYS);
  if (!(y->q.sampling_s > 0) || y->q.sampling_s > DAY_S)
    return hb_fail(err, HB_ERR_VALUE, "sampling_s = %g: expected (0, 86400] s", y->q.sampling_s);
  HB_CALL(layout(y, err));
  fleet_train_cfg *cfg = NULL;
  HB_CALL(fleet_train_cfg_load(case_path, nset, sets, &cfg, err));
  char service_day[4200];
  snprintf(service_day, sizeof service_day, "%s",
           o->service_day ? o->service_day : fleet_train_cfg_service_day(cfg));
  fleet_train_cfg_destroy(&cfg);
  if (o->log)
    fprintf(o->log, "synth: %ld days of %s, %d sensors, seed %lu\n", o->days, service_day, y->ns,
            o->seed);
  HB_CALL(inputs(y, case_path, nset, sets, service_day, err));
  double t0 = hb_time_s();
  HB_CALL(
      fleet_train_create(case_path, nset, sets, y->rec, FLEET_MODEL_ROM, o->log, &y->train, err));
  st->t_train_s = hb_time_s() - t0;
  st->rom_from_cache = run_rom_from_cache(fleet_train_rom(y->train));
  for (int ty = 0; ty < 2; ty++) {
    double inst, fs;
    if (!fleet_train_has_type(y->train, (fleet_car_type)ty)) continue;
    fleet_train_get_type_calibration(y->train, (fleet_car_type)ty, &inst, &fs);
    if (o->installation_factor[ty] > 0) inst = o->installation_factor[ty];
    if (o->friction_scale[ty] > 0) fs = o->friction_scale[ty];
    HB_CALL(fleet_train_set_type_calibration(y->train, (fleet_car_type)ty, inst, fs, err));
  }
  HB_CALL(header_meta(y, case_path, err));
  HB_CALL(simulate_sensors(y, st, err));
  HB_CALL(truth_meta(y, err));
  st->samples = y->n, st->sensors = y->ns, st->trips = y->plan.trips;
  return fleet_rec_write(out_path, y->rec, err);
}

int fleet_synth_write(const char *case_path, int nset, const char *const *sets,
                      const fleet_synth_opts *o, const char *out_path, fleet_synth_stats *st,
                      hb_error *err) {
  fleet_synth_stats local;
  if (!st) st = &local;
  memset(st, 0, sizeof *st);
  synth y = {.o = o, .q = o->params ? *o->params : fleet_synth_params_default()};
  int rc = run_synth(&y, case_path, nset, sets, out_path, st, err);
  synth_free(&y);
  return rc;
}
