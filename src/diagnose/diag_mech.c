/* diagnose/mech — the candidate mechanisms: physics the base model leaves out (diagnose.h).
 *
 * Each acts on a sensor's simulation through fleet_perturb (fleet.h). Those whose route
 * exists today:
 *  - lubricant_degradation: the bearing's friction factor 1 + r (t - t0) / 1 day for t >= t0
 *    (grease ageing or starvation; r in %/day);
 *  - solar_load: heat absorbed on the upper half of the box exterior (RUN_ROM_EXTRA_UPPER),
 *    q(t) = q_peak max(0, sin(pi (h - 6) / 12)), h the clock hour (time_s modulo a day): a
 *    clear-sky day from 06:00 to 18:00 peaking at noon (our choice: no seed gives a profile);
 *  - sensor_lag: a first-order sensor, tau y' = T - y (fleet_sensor_lag);
 *  - airflow_shielding: a factor on the outside films (the type's installation factor times
 *    it) for a bogie or a car in the wake of another;
 *  - brake_heat: a fraction of the axle's braking power m_axle max(0, -dv/dt) v into the axle
 *    at the wheel side (RUN_ROM_EXTRA_AXLE), m_axle the car's mass per axle (body, bogies,
 *    wheelsets, boxes); the running resistance's share of the deceleration is not removed,
 *    so this is what brakes would dissipate without it (an upper bound; our choice).
 *  - seal_friction: an extra seal moment M(v) = M_300 (v / 300 km/h)^n, its heat M(v) v / r
 *    (r the wheels' rolling radius: the axle's angular speed) at the seals (run_rom_series
 *    seal_w: half per row, lip and counterface as the model's own seal heat).
 *  - wheel_flat: extra heat at the rolling contacts of both bearings of the axle (spread as
 *    the friction, run_rom_series bearing_w), Q(v) = Q_300 s(v), s the shape over speed of
 *    the dynamics' flat response: the bearing damping dissipation with a 30 mm flat in
 *    results/validation/studies.md §2 (0, 0.69, 0.80, 0.78 W at 50, 150, 300, 350 km/h),
 *    normalised at 300 km/h. diag_flat_length_mm gives the flat length the chain implies;
 *  - gear_side_load: bearing 1 of a motor car, its friction factor 1 + k |F(t)| / 1 kN with
 *    F the car's traction effort as the motor car's drive (dynamics.h, loads/vehicles/
 *    motor.ini) computes it: its four driven wheelsets' share of the train's Davis
 *    resistance plus the train's inertia, F = 4 M (g (a + b v + c v^2 + gradient) + dv/dt) /
 *    n_driven (braking, regenerative on a motor car, loads the gears too; the Davis part only
 *    while moving). The base model already carries the drive's gear reactions at the steady
 *    traction of each speed (bearing 1 on the gear-side box, fleet.h's model classes); this
 *    candidate is bearing 1's friction rising with the traction more than that model gives
 *    (a stiffer drive train, a misaligned gear, the seed's "structural stiffness"), k its
 *    size. A case without a drive takes the drive's defaults (the CRH3 curve).
 * Sources: docs/references.md. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "diagnose/diagnose.h"

#define SC(x) (1u << DIAG_SCOPE_##x)
#define DAY_S 86400.0
#define V300 (300 / 3.6) /* m/s */

static const diag_mech MECH[] = {
    {"wheel_flat",
     "a flat on a wheel: impacts on both bearings of the axle (damping dissipation, load "
     "change), growing with speed as the dynamics' flat response",
     SC(AXLE),
     1,
     {{"heat_w_300", "W", "extra heat per bearing at 300 km/h", 0, 500, 40}},
     1,
     "heat at the rolling contacts, shaped over speed by the dynamics' flat response",
     1},
    {"gear_side_load",
     "the traction transmission loading the gearbox-side bearing (bearing 1) of a motor car, "
     "rising with the traction effort",
     SC(CAR),
     1,
     {{"friction_per_kn", "1/kN",
       "bearing-1 friction increase per kN of the "
       "car's traction effort",
       0, 0.05, 0.002}},
     0,
     "bearing 1's friction factor, by the traction effort",
     1},
    {"lubricant_degradation",
     "grease ageing or starvation: one bearing's friction rising over days",
     SC(BEARING),
     1,
     {{"rate_pct_day", "%/day", "friction growth", 0, 50, 2}},
     1,
     "the bearing's friction factor",
     1},
    {"brake_heat",
     "heat from axle-mounted brake discs conducted through the axle during braking",
     SC(CAR) | SC(AXLE),
     1,
     {{"fraction", "1",
       "fraction of the axle's braking power reaching a "
       "bearing",
       0, 0.01, 5e-4}},
     0,
     "heat into the axle at the wheel side",
     1},
    {"solar_load",
     "solar radiation absorbed by the axle-box exterior on the sunny side",
     SC(SIDE) | SC(CAR),
     1,
     {{"peak_w", "W", "absorbed power at noon", 0, 300, 60}},
     0,
     "heat on the upper half of the box exterior",
     1},
    {"sensor_lag",
     "the sensor's thermal mass or mounting resistance delaying the reading",
     SC(BEARING) | SC(CAR),
     1,
     {{"tau_s", "s", "time constant", 10, 3600, 300}},
     0,
     "the sensor model",
     1},
    {"seal_friction",
     "a seal moment larger than modelled, rising with speed",
     SC(BEARING) | SC(CAR_TYPE),
     2,
     {{"moment_nm_300", "N m", "extra moment at 300 km/h", 0, 5, 0.5},
      {"exponent", "1", "moment ~ (speed / 300 km/h)^exponent", 0, 2, 1}},
     0,
     "heat at the seals",
     1},
    {"airflow_shielding",
     "exterior convection differing by position (leading against trailing bogie, end against "
     "middle car)",
     SC(BOGIE) | SC(CAR),
     1,
     {{"film_factor", "1", "factor on the outside films", 0.5, 2, 0.8}},
     0,
     "the outside films' coefficient",
     1},
};
#define NMECH ((int)(sizeof MECH / sizeof *MECH))

int diag_mech_count(void) { return NMECH; }
const diag_mech *diag_mech_get(int i) { return i >= 0 && i < NMECH ? &MECH[i] : NULL; }
const diag_mech *diag_mech_find(const char *id) {
  for (int i = 0; i < NMECH; i++)
    if (!strcmp(MECH[i].id, id)) return &MECH[i];
  return NULL;
}

/* ---- an effect: a mechanism at a target ------------------------------------------------ */

/* The scope of a target written as in diag_effect_parse, its fields into e; 0 if malformed. */
static int target_scope(const char *at, diag_effect *e) {
  char car[FLEET_CAR_MAX];
  int w, b, n = 0;
  if (!strcmp(at, "train")) return e->scope = DIAG_SCOPE_TRAIN, 1;
  if (!strcmp(at, "motor") || !strcmp(at, "trailer")) {
    e->scope = DIAG_SCOPE_CAR_TYPE;
    e->type = at[0] == 'm' ? FLEET_MOTOR : FLEET_TRAILER;
    return 1;
  }
  if (!strncmp(at, "bearing", 7)) /* a side, not a car of that name */
    return sscanf(at, "bearing%d%n", &b, &n) == 1 && !at[n] && (b == 1 || b == 2)
               ? (e->scope = DIAG_SCOPE_SIDE, e->bearing = b, 1)
               : 0;
  if (fleet_parse_sensor_id(at, NULL) == HB_OK) {
    fleet_sensor s;
    fleet_parse_sensor_id(at, &s);
    e->scope = DIAG_SCOPE_BEARING;
    snprintf(e->car, sizeof e->car, "%s", s.car);
    e->wheelset = s.wheelset, e->bearing = s.bearing;
    return 1;
  }
  const char *c = strchr(at, ':');
  size_t lc = c ? (size_t)(c - at) : strlen(at);
  if (lc == 0 || lc >= sizeof car) return 0;
  memcpy(car, at, lc), car[lc] = 0;
  char probe[64];
  snprintf(probe, sizeof probe, "%s:1:1", car);
  if (fleet_parse_sensor_id(probe, NULL) < 0) return 0;
  snprintf(e->car, sizeof e->car, "%s", car);
  if (!c) return e->scope = DIAG_SCOPE_CAR, 1;
  if (sscanf(c + 1, "bogie%d%n", &b, &n) == 1 && !c[1 + n] && b >= 1 && b <= 4)
    return e->scope = DIAG_SCOPE_BOGIE, e->bogie = b, 1;
  if (sscanf(c + 1, "%d%n", &w, &n) == 1 && !c[1 + n] && w >= 1 && w <= 8)
    return e->scope = DIAG_SCOPE_AXLE, e->wheelset = w, 1;
  return 0;
}

static int param_index(const diag_mech *m, const char *key) {
  for (int k = 0; k < m->n_param; k++)
    if (!strcmp(m->param[k].key, key)) return k;
  return -1;
}

static void scopes_list(const diag_mech *m, char *buf, size_t n) {
  buf[0] = 0;
  for (int s = 0; s < DIAG_NSCOPE; s++)
    if (m->scopes & (1u << s))
      snprintf(buf + strlen(buf), n - strlen(buf), "%s%s", buf[0] ? ", " : "",
               diag_scope_name((diag_scope)s));
}

/* key=value of one item into e. */
static int parse_item(const char *spec, const char *item, diag_effect *e, int *have_at,
                      hb_error *err) {
  const diag_mech *m = e->mech;
  const char *eq = strchr(item, '=');
  if (!eq || eq == item || !eq[1])
    return hb_fail(err, HB_ERR_PARSE, "--effect '%s': '%s': expected key=value", spec, item);
  char key[64];
  size_t lk = (size_t)(eq - item);
  if (lk >= sizeof key)
    return hb_fail(err, HB_ERR_PARSE, "--effect '%s': key too long in '%s'", spec, item);
  memcpy(key, item, lk), key[lk] = 0;
  const char *val = eq + 1;
  if (!strcmp(key, "at")) {
    if (!target_scope(val, e))
      return hb_fail(err, HB_ERR_PARSE,
                     "--effect '%s': at=%s: expected a bearing (T01:2:1), an axle (T01:2), a "
                     "bogie (T01:bogie1), a car (T01), a car type (motor, trailer), a side "
                     "(bearing1, bearing2) or train",
                     spec, val);
    *have_at = 1;
    return HB_OK;
  }
  char *end;
  double x = strtod(val, &end);
  if (*end || !isfinite(x))
    return hb_fail(err, HB_ERR_PARSE, "--effect '%s': %s=%s: expected a number", spec, key, val);
  if (!strcmp(key, "onset_day")) {
    if (!m->onset)
      return hb_fail(err, HB_ERR_VALUE, "--effect '%s': %s has no onset (it acts from the start)",
                     spec, m->id);
    if (!(x >= 0))
      return hb_fail(err, HB_ERR_VALUE, "--effect '%s': onset_day=%g: expected >= 0", spec, x);
    e->onset_s = x * DAY_S;
    return HB_OK;
  }
  int k = param_index(m, key);
  if (k < 0) {
    char keys[256] = "at";
    for (int j = 0; j < m->n_param; j++)
      snprintf(keys + strlen(keys), sizeof keys - strlen(keys), ", %s", m->param[j].key);
    if (m->onset) snprintf(keys + strlen(keys), sizeof keys - strlen(keys), ", onset_day");
    return hb_fail(err, HB_ERR_PARSE, "--effect '%s': %s has no key '%s' (keys: %s)", spec, m->id,
                   key, keys);
  }
  const diag_mech_param *p = &m->param[k];
  if (x < p->lo || x > p->hi)
    return hb_fail(err, HB_ERR_VALUE, "--effect '%s': %s=%g %s: expected %g..%g", spec, key, x,
                   p->unit, p->lo, p->hi);
  e->value[k] = x;
  return HB_OK;
}

int diag_effect_parse(const char *spec, diag_effect *e, hb_error *err) {
  memset(e, 0, sizeof *e);
  const char *colon = strchr(spec, ':');
  char id[64];
  size_t li = colon ? (size_t)(colon - spec) : strlen(spec);
  if (li == 0 || li >= sizeof id)
    return hb_fail(err, HB_ERR_PARSE, "--effect '%s': expected ID:key=value,...", spec);
  memcpy(id, spec, li), id[li] = 0;
  if (!(e->mech = diag_mech_find(id))) {
    char ids[512] = "";
    for (int i = 0; i < NMECH; i++)
      snprintf(ids + strlen(ids), sizeof ids - strlen(ids), "%s%s", i ? ", " : "", MECH[i].id);
    return hb_fail(err, HB_ERR_PARSE, "--effect '%s': unknown mechanism '%s' (known: %s)", spec, id,
                   ids);
  }
  for (int k = 0; k < e->mech->n_param; k++) e->value[k] = e->mech->param[k].def;
  int have_at = 0;
  for (const char *p = colon ? colon + 1 : ""; *p;) {
    size_t n = strcspn(p, ",");
    char item[256];
    if (n >= sizeof item)
      return hb_fail(err, HB_ERR_PARSE, "--effect '%s': an item is too long", spec);
    memcpy(item, p, n), item[n] = 0;
    HB_CALL(parse_item(spec, item, e, &have_at, err));
    p += n + (p[n] == ',');
  }
  char sc[160];
  scopes_list(e->mech, sc, sizeof sc);
  if (!have_at)
    return hb_fail(err, HB_ERR_PARSE, "--effect '%s': at=... missing (%s acts on a %s)", spec,
                   e->mech->id, sc);
  if (!(e->mech->scopes & (1u << e->scope)))
    return hb_fail(err, HB_ERR_VALUE, "--effect '%s': %s acts on a %s, not on a %s", spec,
                   e->mech->id, sc, diag_scope_name(e->scope));
  return HB_OK;
}

/* HB_ERR_VALUE: what (the effect) acts through m's route, not built; the ones that are. */
static int refuse_unbuilt(const diag_mech *m, const char *what, hb_error *err) {
  char built[512] = "";
  for (int i = 0; i < NMECH; i++)
    if (MECH[i].implemented)
      snprintf(built + strlen(built), sizeof built - strlen(built), "%s%s", built[0] ? ", " : "",
               MECH[i].id);
  return hb_fail(err, HB_ERR_VALUE, "%s: its route (%s) is not built yet; can be planted: %s", what,
                 m->route, built);
}

int diag_effect_applies(const diag_effect *e, const fleet_sensor *s) {
  if (!strcmp(e->mech->id, "gear_side_load") && (s->type != FLEET_MOTOR || s->bearing != 1))
    return 0; /* the gearbox side of a motor car only */
  switch (e->scope) {
    case DIAG_SCOPE_BEARING:
      return !strcmp(e->car, s->car) && e->wheelset == s->wheelset && e->bearing == s->bearing;
    case DIAG_SCOPE_AXLE:
      return !strcmp(e->car, s->car) && e->wheelset == s->wheelset;
    case DIAG_SCOPE_BOGIE:
      return !strcmp(e->car, s->car) && e->bogie == (s->wheelset + 1) / 2;
    case DIAG_SCOPE_CAR:
      return !strcmp(e->car, s->car);
    case DIAG_SCOPE_CAR_TYPE:
      return e->type == s->type;
    case DIAG_SCOPE_SIDE:
      return e->bearing == s->bearing;
    default:
      return 1;
  }
}

/* The dynamics' flat response over speed (results/validation/studies.md §2, 30 mm flat,
 * `instant`: bearing damping 0.00, 0.69, 0.80, 0.78 W at 50, 150, 300, 350 km/h), per unit at
 * 300 km/h, linear between and held beyond. */
static double flat_shape(double v_m_s) {
  static const double kmh[] = {0, 50, 150, 300, 350}, s[] = {0, 0, 0.69 / 0.8, 1, 0.78 / 0.8};
  double x = v_m_s * 3.6;
  if (x <= 0) return 0;
  for (int i = 1; i < 5; i++)
    if (x <= kmh[i]) return s[i - 1] + (s[i] - s[i - 1]) * (x - kmh[i - 1]) / (kmh[i] - kmh[i - 1]);
  return s[4];
}

/* The flat length whose extra heat per bearing at 300 km/h is q_w: the friction and damping
 * increase over the flat-free bearing in results/validation/studies.md §1 (`instant`, 300
 * km/h), linear between; beyond the largest flat studied (60 mm, 3.9 W) it returns NaN. */
double diag_flat_length_mm(double q_w) {
  static const double mm[] = {0, 20, 30, 40, 50, 60}, w[] = {0, 0.15, 0.74, 2.55, 3.29, 3.93};
  if (!(q_w >= 0)) return NAN;
  for (int i = 1; i < 6; i++)
    if (q_w <= w[i]) return mm[i - 1] + (mm[i] - mm[i - 1]) * (q_w - w[i - 1]) / (w[i] - w[i - 1]);
  return NAN;
}
double diag_flat_max_heat_w(void) { return 3.93; }

/* The traction effort of a motor car's four driven wheelsets at speed v and acceleration
 * a, N (see the head of this file): the drive's Davis curve while moving. */
static double car_traction_n(const fleet_perturb_in *in, double v_m_s, double a_m_s2) {
  dyn_drive_params d;
  double g = 9.81;
  if (in->dyn && in->dyn->use_drive)
    d = in->dyn->drive, g = in->dyn->vehicle.gravity_m_s2;
  else
    dyn_drive_params_default(&d);
  d.acceleration_m_s2 = a_m_s2;
  if (!(v_m_s > 0)) d.davis_a = d.davis_b_s_m = d.davis_c_s2_m2 = d.gradient = 0;
  return 4 * dyn_drive_resistance_n(&d, v_m_s, g) / d.driven_wheelsets;
}

/* Clear-sky sun on the box: 0 at night, sin(pi (h - 6) / 12) from 06:00 to 18:00. */
static double sun(double t_s) {
  double h = fmod(t_s, DAY_S) / 3600;
  if (h < 0) h += 24;
  return h > 6 && h < 18 ? sin(HB_PI * (h - 6) / 12) : 0;
}

/* Braking power of an axle at sample i, W: m max(0, -dv/dt) v, dv/dt by central differences
 * (one-sided at the ends; as diag_compare's braking regressor). */
static double accel(const fleet_perturb_in *in, long i) {
  long a = i > 0 ? i - 1 : i, b = i + 1 < in->n ? i + 1 : i;
  if (a == b) return 0;
  return (in->speed_m_s[b] - in->speed_m_s[a]) / (in->t_s[b] - in->t_s[a]);
}
static double braking_w(const fleet_perturb_in *in, long i) {
  return in->axle_mass_kg * fmax(0, -accel(in, i)) * in->speed_m_s[i];
}

int diag_effects_perturb(const diag_effect *e, int ne, const fleet_perturb_in *in,
                         fleet_perturb_buf *buf, fleet_perturb *p, hb_error *err) {
  memset(p, 0, sizeof *p);
  const fleet_sensor *s = in->sensor;
  long n = in->n;
  const double *t_s = in->t_s;
  int friction = 0, upper = 0, axle = 0, seal = 0, bearing = 0;
  for (int k = 0; k < ne; k++) {
    const diag_effect *x = &e[k];
    if (!diag_effect_applies(x, s)) continue;
    const char *id = x->mech->id;
    if (!x->mech->implemented) {
      char what[128];
      snprintf(what, sizeof what, "%s on %s", id, s->id);
      return refuse_unbuilt(x->mech, what, err);
    }
    if (!strcmp(id, "lubricant_degradation")) {
      if (!friction) {
        for (long i = 0; i < n; i++) buf->friction_mult_t[i] = 1;
        p->friction_mult_t = buf->friction_mult_t, friction = 1;
      }
      for (long i = 0; i < n; i++)
        buf->friction_mult_t[i] *= 1 + x->value[0] / 100 * fmax(0, t_s[i] - x->onset_s) / DAY_S;
    } else if (!strcmp(id, "gear_side_load")) {
      if (!friction) {
        for (long i = 0; i < n; i++) buf->friction_mult_t[i] = 1;
        p->friction_mult_t = buf->friction_mult_t, friction = 1;
      }
      for (long i = 0; i < n; i++) {
        double f_kn = car_traction_n(in, in->speed_m_s[i], accel(in, i)) / 1e3;
        buf->friction_mult_t[i] *= 1 + x->value[0] * fabs(f_kn);
      }
    } else if (!strcmp(id, "wheel_flat")) {
      if (!bearing) {
        memset(buf->bearing_w, 0, (size_t)n * sizeof *buf->bearing_w);
        p->bearing_w = buf->bearing_w, bearing = 1;
      }
      for (long i = 0; i < n; i++)
        if (t_s[i] >= x->onset_s) buf->bearing_w[i] += x->value[0] * flat_shape(in->speed_m_s[i]);
    } else if (!strcmp(id, "solar_load")) {
      double *q = buf->extra_w[RUN_ROM_EXTRA_UPPER];
      if (!upper) {
        memset(q, 0, (size_t)n * sizeof *q);
        p->extra_w[RUN_ROM_EXTRA_UPPER] = q, upper = 1;
      }
      for (long i = 0; i < n; i++) q[i] += x->value[0] * sun(t_s[i]);
    } else if (!strcmp(id, "brake_heat")) {
      double *q = buf->extra_w[RUN_ROM_EXTRA_AXLE];
      if (!axle) {
        memset(q, 0, (size_t)n * sizeof *q);
        p->extra_w[RUN_ROM_EXTRA_AXLE] = q, axle = 1;
      }
      for (long i = 0; i < n; i++) q[i] += x->value[0] * braking_w(in, i);
    } else if (!strcmp(id, "seal_friction")) {
      if (!seal) {
        memset(buf->seal_w, 0, (size_t)n * sizeof *buf->seal_w);
        p->seal_w = buf->seal_w, seal = 1;
      }
      for (long i = 0; i < n; i++) {
        double v = fmax(in->speed_m_s[i], 0);
        buf->seal_w[i] += x->value[0] * pow(v / V300, x->value[1]) * v / in->wheel_radius_m;
      }
    } else if (!strcmp(id, "sensor_lag")) {
      if (p->sensor_tau_s > 0)
        return hb_fail(err, HB_ERR_VALUE, "%s: two sensor_lag effects on one sensor", s->id);
      p->sensor_tau_s = x->value[0];
    } else if (!strcmp(id, "airflow_shielding")) {
      p->film_factor = (p->film_factor > 0 ? p->film_factor : 1) * x->value[0];
    }
  }
  return HB_OK;
}

int diag_effects_perturb_cb(void *user, const fleet_perturb_in *in, fleet_perturb_buf *buf,
                            fleet_perturb *p, hb_error *err) {
  const diag_effect_list *l = user;
  return diag_effects_perturb(l->e, l->n, in, buf, p, err);
}

int diag_effect_list_parse(const char *specs, diag_effect_list *l, hb_error *err) {
  l->n = 0;
  for (const char *p = specs; *p;) {
    size_t n = strcspn(p, ";");
    char one[512];
    if (n >= sizeof one) return hb_fail(err, HB_ERR_PARSE, "--effect: an effect is too long");
    memcpy(one, p, n), one[n] = 0;
    p += n + (p[n] == ';');
    if (!one[0]) continue;
    if (l->n == DIAG_MAX_EFFECTS)
      return hb_fail(err, HB_ERR_PARSE, "--effect: more than %d effects", DIAG_MAX_EFFECTS);
    HB_CALL(diag_effect_parse(one, &l->e[l->n++], err));
  }
  if (!l->n) return hb_fail(err, HB_ERR_PARSE, "--effect: no effect given");
  return HB_OK;
}

int diag_effect_list_check(const diag_effect_list *l, int n, const fleet_sensor *s, hb_error *err) {
  for (int k = 0; k < l->n; k++) {
    if (!l->e[k].mech->implemented) {
      char what[128];
      snprintf(what, sizeof what, "--effect %s", l->e[k].mech->id);
      return refuse_unbuilt(l->e[k].mech, what, err);
    }
    int hit = 0;
    for (int j = 0; j < n && !hit; j++) hit = diag_effect_applies(&l->e[k], &s[j]);
    if (!hit)
      return hb_fail(err, HB_ERR_VALUE, "effect %d (%s, %s scope): no sensor of the train in it",
                     k + 1, l->e[k].mech->id, diag_scope_name(l->e[k].scope));
  }
  return HB_OK;
}

/* ---- concealment -------------------------------------------------------------------------- */

/* The standard deviation of the daily maxima of x (days from time 0), NaN with < 2 days. */
static double daily_max_sd(long n, const double *t_s, const double *x) {
  double sum = 0, sum2 = 0, mx = -INFINITY;
  long day = -1, nd = 0;
  for (long i = 0; i <= n; i++) {
    long d = i < n ? (long)floor(t_s[i] / DAY_S) : -2;
    if (d != day) {
      if (day >= 0 && isfinite(mx)) sum += mx, sum2 += mx * mx, nd++;
      day = d, mx = -INFINITY;
    }
    if (i < n && !isnan(x[i])) mx = fmax(mx, x[i]);
  }
  if (nd < 2) return NAN;
  double m = sum / (double)nd;
  return sqrt(fmax(sum2 / (double)nd - m * m, 0) * (double)nd / (double)(nd - 1));
}

/* |mean motor - mean trailer| over the samples where both types have one, 0 with one type. */
static double type_gap(const fleet_rec *r) {
  long n = fleet_rec_num_samples(r), k = 0;
  double sum = 0;
  for (long i = 0; i < n; i++) {
    double s[2] = {0, 0};
    int c[2] = {0, 0};
    for (int j = 0; j < fleet_rec_num_sensors(r); j++) {
      double x = fleet_rec_temp_k(r, j)[i];
      int ty = fleet_rec_sensor(r, j)->type == FLEET_MOTOR;
      if (!isnan(x)) s[ty] += x, c[ty]++;
    }
    if (c[0] && c[1]) sum += s[1] / c[1] - s[0] / c[0], k++;
  }
  return k ? fabs(sum / (double)k) : 0;
}

int diag_concealment_of(const fleet_rec *without, const fleet_rec *with, diag_concealment *c,
                        hb_error *err) {
  memset(c, 0, sizeof *c);
  c->sensor = -1;
  long n = fleet_rec_num_samples(without);
  int ns = fleet_rec_num_sensors(without);
  if (fleet_rec_num_samples(with) != n || fleet_rec_num_sensors(with) != ns)
    return hb_fail(err, HB_ERR_VALUE, "concealment: recordings of %ld x %d and %ld x %d samples", n,
                   ns, fleet_rec_num_samples(with), fleet_rec_num_sensors(with));
  const double *t = fleet_rec_time_s(without);
  for (long i = 0; i < n; i++)
    if (t[i] != fleet_rec_time_s(with)[i])
      return hb_fail(err, HB_ERR_VALUE, "concealment: the recordings' times differ at sample %ld",
                     i + 1);
  c->type_gap_k = type_gap(without);
  int both = 0, ty0 = fleet_rec_sensor(without, 0)->type;
  for (int j = 1; j < ns; j++) both |= (int)fleet_rec_sensor(without, j)->type != ty0;
  double worst = -1;
  c->concealed = 1;
  for (int j = 0; j < ns; j++) {
    if (strcmp(fleet_rec_sensor(without, j)->id, fleet_rec_sensor(with, j)->id))
      return hb_fail(err, HB_ERR_VALUE, "concealment: sensor %d is %s in one and %s in the other",
                     j + 1, fleet_rec_sensor(without, j)->id, fleet_rec_sensor(with, j)->id);
    const double *a = fleet_rec_temp_k(without, j), *b = fleet_rec_temp_k(with, j);
    double peak = 0;
    for (long i = 0; i < n; i++)
      if (!isnan(a[i]) && !isnan(b[i])) peak = fmax(peak, fabs(b[i] - a[i]));
    if (peak == 0) continue;
    double spread = daily_max_sd(n, t, a), ratio = peak / spread;
    c->touched++;
    if (!(peak < spread) || (both && !(peak < c->type_gap_k))) c->concealed = 0;
    if (!(ratio <= worst)) worst = ratio, c->sensor = j, c->peak_k = peak, c->spread_k = spread;
  }
  if (!c->touched) c->concealed = 0;
  return HB_OK;
}
