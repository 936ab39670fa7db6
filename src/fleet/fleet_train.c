/* fleet/train — a recording's train on the case's reduced-order model (fleet.h).
 *
 * A sensor s of model class c, bearing parameters (f_s, o_s), is simulated as
 *
 *   T_s(t_i) = (1/|P|) sum_{p in P} z_p(t_i; u, v, T_a, c) + o_s,
 *
 * z the ROM's observation nodes (run_rom_simulate) from a uniform field at T_a(t_0), P the
 * [train] sensor nodes (seed 000 Fig. 3: the sensor on top of the axle box; r3, r13), u the
 * friction power of c's case at the sample's speed v and ambient T_a, scaled by f_s and by c's
 * friction scale, the outside films by c's type's installation factor. v and T_a come from the
 * recording with their gaps bridged (fleet_bridge); where a gap was too long to bridge T_s is
 * NaN. c is the sensor's model class (fleet.h: its car type, and on a motor car with a drive
 * its bearing: the gear-side box or the other). Symbols: f_s = bp->friction_mult, o_s =
 * bp->offset_k, P = cfg->probe, z = the class's t->type_probe_k. z comes from the ROM
 * (FLEET_MODEL_ROM) or from the sensor model below (FLEET_MODEL_SENSOR).
 * Sources: docs/references.md. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fleet/fleet.h"

#define NTYPE 2
#define NCLASS FLEET_NCLASS
#define PROBE_NAME_MAX 64
#define SET_MAX 256

/* ---- [train] ----------------------------------------------------------------------------- */

struct fleet_train_cfg {
  int n_probe;
  char probe[FLEET_MAX_SENSOR_PROBES][PROBE_NAME_MAX];
  char probe_where[1200];
  int n_set[NTYPE];
  char set_buf[NTYPE][FLEET_MAX_TYPE_SETS][SET_MAX];
  const char *set[NTYPE][FLEET_MAX_TYPE_SETS];
  int n_car;
  char car_id[FLEET_MAX_CAR_TYPES][FLEET_CAR_MAX];
  const char *car_ptr[FLEET_MAX_CAR_TYPES];
  fleet_car_type car_type[FLEET_MAX_CAR_TYPES];
  double max_bridge_s;
  double rom_tol_k;
  char service_day[4200];
};

static int train_section(const char *s) { return !strcmp(s, "train"); }

/* s[0..n) without leading and trailing blanks into out (size m): 0 if it does not fit. */
static int trimmed(const char *s, size_t n, char *out, size_t m) {
  while (n > 0 && (*s == ' ' || *s == '\t')) s++, n--;
  while (n > 0 && (s[n - 1] == ' ' || s[n - 1] == '\t')) n--;
  if (n >= m) return 0;
  memcpy(out, s, n);
  out[n] = 0;
  return 1;
}

/* sensor = r3, r13 */
static int read_probes(hb_cfg *c, fleet_train_cfg *t, hb_error *err) {
  const char *v;
  if (hb_cfg_get(c, "train", "sensor"))
    hb_cfg_origin(c, "train", "sensor", t->probe_where, sizeof t->probe_where);
  else
    snprintf(t->probe_where, sizeof t->probe_where, "%s: [train] sensor (default r3, r13)",
             hb_cfg_name(c));
  HB_CALL(hb_cfg_string(c, "train", "sensor", 0, "r3, r13", &v, err));
  for (const char *p = v;;) {
    size_t n = strcspn(p, ",");
    char name[PROBE_NAME_MAX];
    if (!trimmed(p, n, name, sizeof name) || !name[0] || t->n_probe == FLEET_MAX_SENSOR_PROBES)
      return hb_fail(err, HB_ERR_VALUE,
                     "%s: expected 1..%d observation node names separated by commas (e.g. "
                     "r3, r13), got '%s'",
                     t->probe_where, FLEET_MAX_SENSOR_PROBES, v);
    snprintf(t->probe[t->n_probe++], PROBE_NAME_MAX, "%s", name);
    if (!p[n]) break;
    p += n + 1;
  }
  return HB_OK;
}

/* trailer_sets / motor_sets = "section.key=value; ...": each an override of the dynamics,
 * [heat] or parameter-file keys (not of the thermal model, which the car types share); an
 * empty value: none. */
static int read_type_sets(hb_cfg *c, fleet_car_type type, hb_error *err, fleet_train_cfg *t) {
  const char *key = type == FLEET_MOTOR ? "motor_sets" : "trailer_sets";
  const char *def = type == FLEET_MOTOR ? FLEET_MOTOR_SETS_DEFAULT : "";
  const char *v = hb_cfg_get(c, "train", key); /* raw: empty means no overrides */
  char where[1200];
  if (!v) v = def;
  hb_cfg_origin(c, "train", key, where, sizeof where);
  for (const char *p = v; *p;) {
    size_t n = strcspn(p, ";");
    char *a = t->set_buf[type][t->n_set[type]];
    if (t->n_set[type] == FLEET_MAX_TYPE_SETS || !trimmed(p, n, a, SET_MAX))
      return hb_fail(err, HB_ERR_VALUE, "%s: at most %d overrides of at most %d characters", where,
                     FLEET_MAX_TYPE_SETS, SET_MAX - 1);
    p += n + (p[n] == ';');
    if (!a[0]) continue;
    const char *eq = strchr(a, '='), *dot = strchr(a, '.');
    if (!eq || !dot || dot > eq || dot == a || dot + 1 == eq)
      return hb_fail(err, HB_ERR_VALUE,
                     "%s: '%s': expected section.key=value overrides separated by ';'", where, a);
    if (!strncmp(a, "train.", 6))
      return hb_fail(err, HB_ERR_VALUE, "%s: '%s': [train] keys cannot be set per car type", where,
                     a);
    if (run_case_key_fixes_model(a))
      return hb_fail(err, HB_ERR_VALUE,
                     "%s: '%s' changes the thermal model, which motor and trailer cars share "
                     "(one reduced-order model): only dynamics, [heat] and parameter-file keys "
                     "may differ by car type",
                     where, a);
    t->set[type][t->n_set[type]++] = a;
  }
  return HB_OK;
}

/* cars = A03=trailer, B07=motor */
static int read_cars(hb_cfg *c, fleet_train_cfg *t, hb_error *err) {
  const char *v = hb_cfg_get(c, "train", "cars");
  if (!v) return HB_OK;
  char where[1200];
  hb_cfg_origin(c, "train", "cars", where, sizeof where);
  for (const char *p = v; *p;) {
    size_t n = strcspn(p, ",");
    char item[128], id[FLEET_CAR_MAX], type[32], probe[64];
    const char *eq = memchr(p, '=', n);
    fleet_car_type ty;
    int ok = trimmed(p, n, item, sizeof item) && eq && t->n_car < FLEET_MAX_CAR_TYPES &&
             trimmed(p, (size_t)(eq - p), id, sizeof id) &&
             trimmed(eq + 1, n - (size_t)(eq - p) - 1, type, sizeof type);
    if (ok) snprintf(probe, sizeof probe, "%s:1:1", id);
    if (!ok || fleet_parse_sensor_id(probe, NULL) < 0 || fleet_car_type_parse(type, &ty) < 0)
      return hb_fail(err, HB_ERR_VALUE,
                     "%s: expected <car>=motor or <car>=trailer separated by commas (car ids as "
                     "in sensor ids, at most %d), got '%.*s'",
                     where, FLEET_MAX_CAR_TYPES, (int)n, p);
    for (int k = 0; k < t->n_car; k++)
      if (!strcmp(t->car_id[k], id))
        return hb_fail(err, HB_ERR_VALUE, "%s: car %s named twice", where, id);
    snprintf(t->car_id[t->n_car], FLEET_CAR_MAX, "%s", id);
    t->car_ptr[t->n_car] = t->car_id[t->n_car];
    t->car_type[t->n_car++] = ty;
    p += n + (p[n] == ',');
  }
  return HB_OK;
}

static int read_train(hb_cfg *c, fleet_train_cfg *t, hb_error *err) {
  HB_CALL(read_probes(c, t, err));
  HB_CALL(read_type_sets(c, FLEET_TRAILER, err, t));
  HB_CALL(read_type_sets(c, FLEET_MOTOR, err, t));
  HB_CALL(read_cars(c, t, err));
  HB_CALL(hb_cfg_double(c, "train", "max_bridge_s", 0, 600, 0, 1e7, &t->max_bridge_s, err));
  HB_CALL(hb_cfg_double(c, "train", "rom_tol_k", 0, 0.05, 0, 10, &t->rom_tol_k, err));
  const char *sd;
  HB_CALL(
      hb_cfg_string(c, "train", "service_day", 0, "../loads/profiles/service_day.csv", &sd, err));
  HB_CALL(hb_path_join(hb_cfg_dir(c), sd, t->service_day, sizeof t->service_day, err));
  return hb_cfg_check_unused_if(c, train_section, err);
}

int fleet_train_cfg_load(const char *case_path, int nset, const char *const *sets,
                         fleet_train_cfg **out, hb_error *err) {
  *out = NULL;
  fleet_train_cfg *t = hb_calloc(1, sizeof *t, err);
  if (!t) return HB_ERR_MEM;
  hb_cfg *c = NULL;
  int rc = hb_cfg_load(case_path, &c, err);
  for (int i = 0; rc == HB_OK && i < nset; i++) rc = hb_cfg_set(c, sets[i], err);
  if (rc == HB_OK) rc = read_train(c, t, err);
  hb_cfg_destroy(&c);
  if (rc < 0) {
    free(t);
    return rc;
  }
  *out = t;
  return HB_OK;
}

void fleet_train_cfg_destroy(fleet_train_cfg **c) {
  if (!c) return;
  free(*c);
  *c = NULL;
}

fleet_rec_opts fleet_train_cfg_rec_opts(const fleet_train_cfg *c, FILE *log) {
  fleet_rec_opts o = fleet_rec_opts_default();
  o.n_car_types = c->n_car;
  o.car_ids = c->car_ptr;
  o.car_types = c->car_type;
  o.log = log;
  return o;
}

int fleet_train_cfg_num_probes(const fleet_train_cfg *c) { return c->n_probe; }
const char *fleet_train_cfg_probe(const fleet_train_cfg *c, int i) { return c->probe[i]; }
int fleet_train_cfg_num_sets(const fleet_train_cfg *c, fleet_car_type type) {
  return c->n_set[type];
}
const char *const *fleet_train_cfg_sets(const fleet_train_cfg *c, fleet_car_type type) {
  return c->set[type];
}
double fleet_train_cfg_max_bridge_s(const fleet_train_cfg *c) { return c->max_bridge_s; }
double fleet_train_cfg_rom_tol_k(const fleet_train_cfg *c) { return c->rom_tol_k; }
const char *fleet_train_cfg_service_day(const fleet_train_cfg *c) { return c->service_day; }

void fleet_train_cfg_probe_list(const fleet_train_cfg *c, char *buf, size_t n) {
  if (n) buf[0] = 0;
  for (int i = 0; i < c->n_probe; i++) {
    size_t k = strlen(buf);
    snprintf(buf + k, n - k, "%s%s", i ? ", " : "", c->probe[i]);
  }
}

int fleet_rec_read_for_case(const char *rec_path, const char *case_path, int nset,
                            const char *const *sets, FILE *log, fleet_rec **out, hb_error *err) {
  fleet_train_cfg *c = NULL;
  *out = NULL;
  HB_CALL(fleet_train_cfg_load(case_path, nset, sets, &c, err));
  fleet_rec_opts o = fleet_train_cfg_rec_opts(c, log);
  int rc = fleet_rec_read(rec_path, &o, out, err);
  fleet_train_cfg_destroy(&c);
  return rc;
}

/* ---- bridging ---------------------------------------------------------------------------- */

int fleet_bridge(long n, const double *t_s, double *x, double max_bridge_s, int channel,
                 fleet_gap **gaps, int *ngaps, hb_int *cap, hb_error *err) {
  static const char *const names[FLEET_NCH] = {"speed_kmh", "ambient_c"};
  long first = 0;
  while (first < n && isnan(x[first])) first++;
  if (first == n)
    return hb_fail(err, HB_ERR_VALUE, "%s has no sample in %ld: the model needs it",
                   channel >= 0 && channel < FLEET_NCH ? names[channel] : "a channel", n);
  for (long i = 0; i < n;) {
    if (!isnan(x[i])) {
      i++;
      continue;
    }
    long a = i, b = i;
    while (b + 1 < n && isnan(x[b + 1])) b++;
    double t0 = a > 0 ? t_s[a - 1] : t_s[0], t1 = b + 1 < n ? t_s[b + 1] : t_s[n - 1];
    for (long k = a; k <= b; k++) {
      if (a == 0)
        x[k] = x[b + 1];
      else if (b + 1 == n)
        x[k] = x[a - 1];
      else
        x[k] = x[a - 1] + (x[b + 1] - x[a - 1]) * (t_s[k] - t0) / (t1 - t0);
    }
    HB_CALL(hb_grow((void **)gaps, cap, *ngaps + 1, sizeof **gaps, err));
    (*gaps)[(*ngaps)++] = (fleet_gap){.channel = channel,
                                      .first = a,
                                      .last = b,
                                      .span_s = t1 - t0,
                                      .bridged = t1 - t0 <= max_bridge_s};
    i = b + 1;
  }
  return HB_OK;
}

/* ---- the train --------------------------------------------------------------------------- */

struct fleet_train {
  const fleet_rec *rec;
  fleet_train_cfg *cfg;
  run_case *rc[NCLASS]; /* NULL: class absent from the recording */
  int box[NCLASS];      /* the axle box whose loads the class's case carries */
  double inst[NTYPE], fscale[NTYPE];
  run_rom *rom;
  run_rom *sensor_rom; /* the sensor model (NULL: the ROM itself) */
  double sensor_build_s, sensor_gap_k;
  int nprobe; /* the ROM's observation nodes */
  int probe_idx[FLEET_MAX_SENSOR_PROBES];
  int dim; /* the sensor model's directions integrated (0: all of the ROM's) */
  long n;
  double *speed_m_s, *ambient_k;               /* bridged */
  double speed_quantum_m_s, ambient_quantum_k; /* their recorded resolution */
  unsigned char *usable;
  double *probe_k;              /* n x nprobe, for the checks */
  double *type_probe_k[NCLASS]; /* n x nprobe per class: classes simulate on their own threads */
  /* worker 1 (fleet_train_add_worker): a second run_case and buffer per class */
  run_case *wrc[NCLASS];
  double *wprobe_k[NCLASS];
  int nworker;
  char *case_path; /* what the run_cases were loaded from, for a worker's */
  int nset;
  char **sets;
  fleet_gap *gaps;
  int ngaps;
  hb_int gap_cap;
  long calls[FLEET_MAX_WORKERS][NCLASS];
  double sim_s[FLEET_MAX_WORKERS][NCLASS], sim_days[FLEET_MAX_WORKERS][NCLASS];
};

static const char *type_name(fleet_car_type ty) { return fleet_car_type_name(ty); }

fleet_car_type fleet_class_type(fleet_class c) {
  return c == FLEET_CLASS_TRAILER ? FLEET_TRAILER : FLEET_MOTOR;
}

const char *fleet_train_class_name(const fleet_train *t, fleet_class c) {
  if (c == FLEET_CLASS_TRAILER) return "trailer";
  if (c == FLEET_CLASS_MOTOR_FAR) return "motor bearing 2";
  return t->rc[FLEET_CLASS_MOTOR_FAR] ? "motor bearing 1" : "motor";
}

int fleet_train_has_class(const fleet_train *t, fleet_class c) {
  return c >= 0 && c < NCLASS && t->rc[c] != NULL;
}

fleet_class fleet_sensor_class(const fleet_train *t, const fleet_sensor *s) {
  if (s->type == FLEET_TRAILER) return FLEET_CLASS_TRAILER;
  return s->bearing == 2 && t->rc[FLEET_CLASS_MOTOR_FAR] ? FLEET_CLASS_MOTOR_FAR
                                                         : FLEET_CLASS_MOTOR;
}

int fleet_train_sensor_class(const fleet_train *t, int sensor) {
  return fleet_sensor_class(t, fleet_rec_sensor(t->rec, sensor));
}

/* The user's overrides without train.* ones (they do not concern a run_case and would change
 * the ROM's key), then the type's. */
static int type_sets(const fleet_train_cfg *c, fleet_car_type ty, int nset, const char *const *sets,
                     const char ***out, int *nout, hb_error *err) {
  const char **s = hb_calloc((size_t)nset + FLEET_MAX_TYPE_SETS + 1, sizeof *s, err);
  if (!s) return HB_ERR_MEM;
  int k = 0;
  for (int i = 0; i < nset; i++)
    if (strncmp(sets[i], "train.", 6)) s[k++] = sets[i];
  for (int i = 0; i < c->n_set[ty]; i++) s[k++] = c->set[ty][i];
  *out = s;
  *nout = k;
  return HB_OK;
}

/* The case of car type ty with the user's and the type's overrides, its bearing on axle box
 * `box` (-1: the case's own [heat] box). */
static int load_case(fleet_train *t, const char *case_path, int nset, const char *const *sets,
                     fleet_car_type ty, int box, FILE *log, run_case **out, hb_error *err) {
  const char **s = NULL;
  int ns = 0;
  char box_set[32];
  HB_CALL(type_sets(t->cfg, ty, nset, sets, &s, &ns, err));
  if (box >= 0) snprintf(box_set, sizeof box_set, "heat.box=%d", box), s[ns++] = box_set;
  if (log) {
    fprintf(log, "train: %s cars: the case", type_name(ty));
    for (int i = 0; i < t->cfg->n_set[ty]; i++)
      fprintf(log, "%s %s", i ? ";" : " with", t->cfg->set[ty][i]);
    if (box >= 0) fprintf(log, ", its bearing on box %d", box);
    fputc('\n', log);
  }
  int rc = run_case_load(case_path, ns, s, out, err);
  free(s);
  if (rc < 0) return hb_error_prefix(err, "%s cars", type_name(ty));
  return HB_OK;
}

/* The case of class c into out (its box t->box[c], set by load_classes). */
static int load_class(fleet_train *t, fleet_class c, FILE *log, run_case **out, hb_error *err) {
  return load_case(t, t->case_path, t->nset, (const char *const *)t->sets, fleet_class_type(c),
                   c == FLEET_CLASS_TRAILER ? -1 : t->box[c], log, out, err);
}

/* The classes of the present types (the trailer first: the ROM's case). A motor car whose
 * case has a drive gets two: bearing 1 on the gear-side box of the case's wheelset, bearing 2
 * on the other box (run_case_gear_side). */
static int load_classes(fleet_train *t, const int present[NTYPE], FILE *log, hb_error *err) {
  for (int c = 0; c < NCLASS; c++) t->box[c] = -1;
  if (present[FLEET_TRAILER])
    HB_CALL(load_class(t, FLEET_CLASS_TRAILER, log, &t->rc[FLEET_CLASS_TRAILER], err));
  if (!present[FLEET_MOTOR]) return HB_OK;
  run_case **m = &t->rc[FLEET_CLASS_MOTOR];
  HB_CALL(load_class(t, FLEET_CLASS_MOTOR, log, m, err));
  int g = run_case_gear_side(*m), b = run_case_box(*m), ws = b / 2;
  if (g < 0) return HB_OK;
  t->box[FLEET_CLASS_MOTOR] = 2 * ws + g, t->box[FLEET_CLASS_MOTOR_FAR] = 2 * ws + 1 - g;
  if (b != t->box[FLEET_CLASS_MOTOR]) {
    run_case_destroy(m);
    HB_CALL(load_class(t, FLEET_CLASS_MOTOR, log, m, err));
  }
  return load_class(t, FLEET_CLASS_MOTOR_FAR, log, &t->rc[FLEET_CLASS_MOTOR_FAR], err);
}

/* The [train] sensor nodes among the case's probes (the ROM's outputs, in the same order). */
static int find_probes(fleet_train *t, hb_error *err) {
  const case_def *cd =
      run_case_thermal(t->rc[FLEET_TRAILER] ? t->rc[FLEET_TRAILER] : t->rc[FLEET_MOTOR]);
  const mesh_probe *p = case_probes(cd);
  for (int j = 0; j < t->cfg->n_probe; j++) {
    int k = 0;
    while (k < case_num_probes(cd) && strcmp(p[k].name, t->cfg->probe[j])) k++;
    if (k == case_num_probes(cd))
      return hb_fail(err, HB_ERR_VALUE, "%s: the case has no observation node '%s'",
                     t->cfg->probe_where, t->cfg->probe[j]);
    t->probe_idx[j] = k;
  }
  return HB_OK;
}

/* The resolution a channel was recorded at: the smallest nonzero step between neighbouring
 * samples (0.01 km/h and 0.01 K as fleet_rec_write writes; about 0 for unrounded values). */
static double quantum(long n, const double *x) {
  double q = INFINITY;
  for (long i = 1; i < n; i++) {
    double d = fabs(x[i] - x[i - 1]);
    if (d > 0 && d < q) q = d;
  }
  return isfinite(q) ? q : 0;
}

static int bridge_inputs(fleet_train *t, FILE *log, hb_error *err) {
  long n = t->n;
  const double *ts = fleet_rec_time_s(t->rec);
  t->speed_m_s = hb_calloc((size_t)n, sizeof *t->speed_m_s, err);
  t->ambient_k = hb_calloc((size_t)n, sizeof *t->ambient_k, err);
  t->usable = hb_calloc((size_t)n, sizeof *t->usable, err);
  if (!t->speed_m_s || !t->ambient_k || !t->usable) return HB_ERR_MEM;
  memcpy(t->speed_m_s, fleet_rec_speed_m_s(t->rec), (size_t)n * sizeof(double));
  memcpy(t->ambient_k, fleet_rec_ambient_k(t->rec), (size_t)n * sizeof(double));
  t->speed_quantum_m_s = quantum(n, t->speed_m_s);
  t->ambient_quantum_k = quantum(n, t->ambient_k);
  double mb = t->cfg->max_bridge_s;
  HB_CALL(
      fleet_bridge(n, ts, t->speed_m_s, mb, FLEET_CH_SPEED, &t->gaps, &t->ngaps, &t->gap_cap, err));
  HB_CALL(fleet_bridge(n, ts, t->ambient_k, mb, FLEET_CH_AMBIENT, &t->gaps, &t->ngaps, &t->gap_cap,
                       err));
  memset(t->usable, 1, (size_t)n);
  for (int g = 0; g < t->ngaps; g++)
    if (!t->gaps[g].bridged)
      memset(t->usable + t->gaps[g].first, 0, (size_t)(t->gaps[g].last - t->gaps[g].first + 1));
  if (log && t->ngaps) fleet_train_bridge_print(t, log, 20);
  return HB_OK;
}

/* A short simulation per type: builds its loads over speed (dynamics table, cached) now, and
 * checks that the shared ROM fits its case. */
static int prepare_type(fleet_train *t, fleet_class ty, FILE *log, hb_error *err) {
  const char *name = fleet_train_class_name(t, ty);
  if (run_rom_num_probes(t->rom) != case_num_probes(run_case_thermal(t->rc[ty])))
    return hb_fail(err, HB_ERR_VALUE, "%s cars: the case has %d observation nodes, the model %d",
                   name, case_num_probes(run_case_thermal(t->rc[ty])), run_rom_num_probes(t->rom));
  if (log) fprintf(log, "train: %s: loads over speed ([transient] speeds_kmh)\n", name);
  const double ts[2] = {0, 60}, v[2] = {0, 0};
  const double ta[2] = {t->ambient_k[0], t->ambient_k[0]};
  run_rom_series s = {.n = 2, .t_s = ts, .speed_m_s = v, .ambient_k = ta};
  int rc = run_rom_simulate(t->rc[ty], t->rom, &s, NULL, NULL, NULL, err);
  return rc < 0 ? hb_error_prefix(err, "%s", name) : HB_OK;
}

/* ---- the sensor model: the ROM on a basis of its own trajectories --------------------------
 * The ROM's basis serves every input, output and film value (hundreds of vectors); a
 * recording's sensors see few of its directions. The sensor model is the ROM projected on the
 * principal directions of its own states (fem_rom_pod_basis) over the [train] service day,
 * for each model class of the recording (a car type weighing alike however many it has) at its
 * type's calibration and at the four corners (installation factor, friction scale) x {0.7,
 * 1.4} (bounded): POD_MAX vectors, stored next to the ROM. The size used is the smallest of POD_SIZES whose sensor, simulated over the
 * recording's first POD_CHECK_S, is within [train] rom_tol_k of the ROM's at every usable
 * sample for every class (the ROM itself when none is): checked on the recording, not on
 * the service day it was built from. */

#define POD_MAX 96
#define NCORNER 5 /* the calibration and the four corners */
#define POD_VERSION 2
#define POD_CHECK_S 86400.0
/* CVODE's tolerance on the sensor model: its error is in the check against the ROM (at the
 * ROM's 1e-6); on the coarse default's first day 1e-5 adds ~0.003 K and halves the steps. */
#define SENSOR_RTOL 1e-5
static const int POD_SIZES[] = {8, 12, 16, 24, 32, 48, 64, 96};

/* The mean of the sensor probes over n samples of z (n x nprobe), NaN where unusable (usable
 * may be NULL: all). */
static void sensor_mean(const fleet_train *t, long n, const double *z, const unsigned char *usable,
                        double *out) {
  const int np = t->cfg->n_probe;
  for (long i = 0; i < n; i++) {
    double sum = 0;
    for (int j = 0; j < np; j++) sum += z[(size_t)i * (size_t)t->nprobe + t->probe_idx[j]];
    out[i] = !usable || usable[i] ? sum / np : NAN;
  }
}

static void pod_corner(const fleet_train *t, fleet_class c, int p, double *inst, double *fs) {
  fleet_car_type ty = fleet_class_type(c);
  static const double mul[NCORNER][2] = {{1, 1}, {0.7, 0.7}, {0.7, 1.4}, {1.4, 0.7}, {1.4, 1.4}};
  *inst = fmin(fmax(t->inst[ty] * mul[p][0], HEAT_INSTALLATION_MIN), HEAT_INSTALLATION_MAX);
  *fs = fmin(fmax(t->fscale[ty] * mul[p][1], HEAT_FRICTION_SCALE_MIN), HEAT_FRICTION_SCALE_MAX);
}

static uint64_t pod_key(const fleet_train *t, uint64_t day_hash) {
  int v = POD_VERSION;
  uint64_t h = hb_fnv1a(day_hash, &v, sizeof v);
  /* the ROM's file name (its key), not the directory: the models move with their cache */
  const char *rp = run_rom_path(t->rom), *base = strrchr(rp, '/');
  base = base ? base + 1 : rp;
  h = hb_fnv1a(h, base, strlen(base));
  for (int c = 0; c < NCLASS; c++) {
    int here = t->rc[c] != NULL, ty = fleet_class_type((fleet_class)c);
    h = hb_fnv1a(h, &here, sizeof here);
    if (!here) continue;
    uint64_t k = run_rom_case_key(t->rc[c]);
    h = hb_fnv1a(h, &k, sizeof k);
    h = hb_fnv1a(h, &t->inst[ty], sizeof t->inst[ty]);
    h = hb_fnv1a(h, &t->fscale[ty], sizeof t->fscale[ty]);
  }
  return h;
}

/* The service day at 1-minute samples. */
static int service_day(const fleet_train *t, run_rom_series *ser, double **buf, hb_error *err) {
  case_profile *p = NULL;
  HB_CALL(case_profile_read(t->cfg->service_day, &p, err));
  long n = (long)floor(case_profile_duration_s(p) / 60) + 1;
  *buf = n >= 2 ? hb_calloc((size_t)n * 3, sizeof **buf, err) : NULL;
  if (!*buf) {
    case_profile_destroy(&p);
    return n >= 2 ? HB_ERR_MEM
                  : hb_fail(err, HB_ERR_VALUE, "%s: shorter than two minutes", t->cfg->service_day);
  }
  double *ts = *buf, *v = ts + n, *ta = v + n;
  for (long i = 0; i < n; i++) ts[i] = 60.0 * i, case_profile_at(p, ts[i], &v[i], &ta[i]);
  case_profile_destroy(&p);
  *ser = (run_rom_series){.n = n, .t_s = ts, .speed_m_s = v, .ambient_k = ta};
  return HB_OK;
}

/* The model classes of car type ty present. */
static int classes_of_type(const fleet_train *t, fleet_car_type ty) {
  int k = 0;
  for (int c = 0; c < NCLASS; c++) k += t->rc[c] && fleet_class_type((fleet_class)c) == ty;
  return k;
}

static int pod_build(fleet_train *t, fem_rom **out, FILE *log, hb_error *err) {
  const fem_rom *rom = run_rom_model(t->rom);
  int r = fem_rom_dim(rom), q = r < POD_MAX ? r : POD_MAX, ntype = 0;
  for (int c = 0; c < NCLASS; c++) ntype += t->rc[c] != NULL;
  run_rom_series ser;
  double *day = NULL, *snap = NULL, *v = NULL, *sv = NULL;
  HB_CALL(service_day(t, &ser, &day, err));
  size_t per = (size_t)ser.n * r;
  snap = hb_calloc(per * NCORNER * ntype, sizeof *snap, err);
  v = hb_calloc((size_t)r * r, sizeof *v, err);
  sv = hb_calloc((size_t)r, sizeof *sv, err);
  int rc = snap && v && sv ? HB_OK : HB_ERR_MEM;
  long k = 0;
  for (int c = 0; rc == HB_OK && c < NCLASS; c++) {
    if (!t->rc[c]) continue;
    int ty = fleet_class_type((fleet_class)c);
    for (int p = 0; rc == HB_OK && p < NCORNER; p++, k++) {
      double inst, fs;
      pod_corner(t, (fleet_class)c, p, &inst, &fs);
      if (log)
        fprintf(log,
                "train: sensor model: %s service day at installation %.2f, friction "
                "%.2f\n",
                fleet_train_class_name(t, (fleet_class)c), inst, fs);
      ser.state = snap + per * k;
      rc = run_case_set_calibration(t->rc[c], inst, fs, err);
      if (rc == HB_OK) rc = run_rom_simulate(t->rc[c], t->rom, &ser, NULL, NULL, NULL, err);
      /* each car type weighs alike in the POD: a motor car's two classes (trajectories a
       * fraction of a kelvin apart) at 1 / sqrt(2) each, so that they do not push the
       * trailer's own directions down the ranking */
      double wgt = 1 / sqrt((double)classes_of_type(t, (fleet_car_type)ty));
      for (size_t i = 0; rc == HB_OK && wgt != 1 && i < per; i++) ser.state[i] *= wgt;
    }
    if (rc == HB_OK) rc = run_case_set_calibration(t->rc[c], t->inst[ty], t->fscale[ty], err);
  }
  if (rc == HB_OK) rc = fem_rom_pod_basis(rom, (long)ser.n * k, snap, v, sv, err);
  if (rc == HB_OK) rc = fem_rom_project(rom, v, q, out, err);
  if (rc == HB_OK && log)
    fprintf(log, "train: sensor model: %d of %d directions, singular values %.3g .. %.3g\n", q, r,
            sv[1], sv[q - 1]);
  free(day), free(snap), free(v), free(sv);
  return rc;
}

/* The sensor of type ty over the first n samples on model (dim directions, CVODE rtol; 0:
 * all, 1e-6) at the type's calibration, with the bearing friction factor fm and the
 * perturbation p (NULL: none; its film factor applied for this run only), the observation
 * nodes into z (n x nprobe). */
static int run_sensor_at(fleet_train *t, run_case *rc, double inst, double fscale,
                         const run_rom *model, int dim, double rtol, double fm,
                         const fleet_perturb *p, long n, double *z, double *out, hb_error *err) {
  double film = p && p->film_factor > 0 ? p->film_factor : 1;
  HB_CALL(run_case_set_calibration(rc, inst * film, fscale, err));
  run_rom_series ser = {.n = n,
                        .t_s = fleet_rec_time_s(t->rec),
                        .speed_m_s = t->speed_m_s,
                        .ambient_k = t->ambient_k,
                        .friction_mult = fm,
                        .friction_mult_t = p ? p->friction_mult_t : NULL,
                        .seal_w = p ? p->seal_w : NULL,
                        .bearing_w = p ? p->bearing_w : NULL,
                        .dim = dim,
                        .rtol = rtol,
                        .speed_quantum_m_s = t->speed_quantum_m_s,
                        .ambient_quantum_k = t->ambient_quantum_k};
  for (int j = 0; p && j < RUN_ROM_NEXTRA; j++) ser.extra_w[j] = p->extra_w[j];
  int rc2 = run_rom_simulate(rc, model, &ser, z, NULL, NULL, err);
  if (film != 1) run_case_set_calibration(rc, inst, fscale, NULL);
  HB_CALL(rc2);
  sensor_mean(t, n, z, t->usable, out);
  if (p && p->sensor_tau_s > 0) fleet_sensor_lag(n, ser.t_s, p->sensor_tau_s, out);
  return HB_OK;
}

/* run_sensor_at at class c's calibration (its type's). */
static int run_sensor(fleet_train *t, run_case *rc, fleet_class c, const run_rom *model, int dim,
                      double rtol, double fm, const fleet_perturb *p, long n, double *z,
                      double *out, hb_error *err) {
  fleet_car_type ty = fleet_class_type(c);
  return run_sensor_at(t, rc, t->inst[ty], t->fscale[ty], model, dim, rtol, fm, p, n, z, out, err);
}

/* The largest |sensor(model, dim) - ref| of type ty over n samples. */
static int sensor_gap(fleet_train *t, fleet_class ty, const run_rom *model, int dim, long n,
                      const double *ref, double *sim, double *gap_k, hb_error *err) {
  HB_CALL(run_sensor(t, t->rc[ty], ty, model, dim, SENSOR_RTOL, 1, NULL, n, t->probe_k, sim, err));
  *gap_k = 0;
  for (long i = 0; i < n; i++)
    if (!isnan(ref[i])) *gap_k = fmax(*gap_k, fabs(sim[i] - ref[i]));
  return HB_OK;
}

/* Samples in the recording's first POD_CHECK_S. */
static long check_samples(const fleet_train *t) {
  const double *ts = fleet_rec_time_s(t->rec);
  long n = 1;
  while (n < t->n && ts[n] - ts[0] <= POD_CHECK_S) n++;
  return n < 2 && t->n >= 2 ? 2 : n;
}

/* The largest sensor_gap over the present classes at size dim, refs n x NCLASS. */
static int types_gap(fleet_train *t, int dim, long n, const double *ref, double *sim, double *gap_k,
                     hb_error *err) {
  *gap_k = 0;
  for (int ty = 0; ty < NCLASS; ty++) {
    double g = 0;
    if (t->rc[ty])
      HB_CALL(sensor_gap(t, (fleet_class)ty, t->sensor_rom, dim, n, ref + (size_t)n * ty, sim, &g,
                         err));
    *gap_k = fmax(*gap_k, g);
  }
  return HB_OK;
}

typedef struct ref_job {
  fleet_train *t;
  fleet_class ty;
  long n;
  double *ref, *z;
  int rc;
  hb_error err;
} ref_job;

/* The ROM's sensor of type j->ty over the first j->n samples at the type's calibration. */
static void *ref_thread(void *arg) {
  ref_job *j = arg;
  j->rc = run_sensor(j->t, j->t->rc[j->ty], j->ty, j->t->rom, 0, 0, 1, NULL, j->n, j->z, j->ref,
                     &j->err);
  return NULL;
}

/* The ROM's sensors of the present classes over n samples into ref (n x NCLASS), sim room
 * for n. Each class simulates on its own run_case and state buffer: with two cores, two at a
 * time on a thread each, BLAS on one thread meanwhile (the full ROM over a day is the slow
 * part of the sensor model's checks). */
static int check_buffers(fleet_train *t, long n, double **ref, double **sim, hb_error *err) {
  *ref = hb_calloc((size_t)n * NCLASS, sizeof **ref, err);
  *sim = hb_calloc((size_t)n, sizeof **sim, err);
  if (!*ref || !*sim) return HB_ERR_MEM;
  ref_job job[NCLASS];
  int nj = 0;
  for (int ty = 0; ty < NCLASS; ty++)
    if (t->rc[ty])
      job[nj++] = (ref_job){.t = t,
                            .ty = (fleet_class)ty,
                            .n = n,
                            .ref = *ref + (size_t)n * ty,
                            .z = t->type_probe_k[ty]};
  int k0 = 0;
  if (nj >= 2 && hb_num_cpus() > 1) {
    int nb = fem_blas_threads(1);
    hb_run_pair(ref_thread, &job[0], &job[1]);
    if (nb > 1) fem_blas_threads(nb);
    k0 = 2;
  }
  for (int k = k0; k < nj; k++) ref_thread(&job[k]);
  for (int k = 0; k < nj; k++)
    if (job[k].rc < 0) {
      *err = job[k].err;
      return job[k].rc;
    }
  return HB_OK;
}

/* The size of the sensor model on the recording's first POD_CHECK_S (t->dim, 0: the ROM). */
static int pod_size(fleet_train *t, FILE *log, hb_error *err) {
  long n = check_samples(t);
  const double *ts = fleet_rec_time_s(t->rec);
  int q = fem_rom_dim(run_rom_model(t->sensor_rom)), ok = 0;
  double *ref = NULL, *sim = NULL, g = 0;
  int rc = check_buffers(t, n, &ref, &sim, err);
  for (size_t i = 0; rc == HB_OK && !ok && i < sizeof POD_SIZES / sizeof *POD_SIZES; i++) {
    int d = POD_SIZES[i] < q ? POD_SIZES[i] : q;
    rc = types_gap(t, d, n, ref, sim, &g, err);
    if (rc == HB_OK && log)
      fprintf(log,
              "train: sensor model: %d directions: within %.3f K of the ROM over the first "
              "%.1f h\n",
              d, g, (ts[n - 1] - ts[0]) / 3600);
    if (rc == HB_OK && g <= t->cfg->rom_tol_k) ok = 1, t->dim = d, t->sensor_gap_k = g;
    if (d == q) break;
  }
  free(ref), free(sim);
  if (rc == HB_OK && !ok) {
    if (log)
      fprintf(log, "train: sensor model: not within [train] rom_tol_k = %.3g K: the ROM itself\n",
              t->cfg->rom_tol_k);
    run_rom_destroy(&t->sensor_rom);
    t->dim = 0;
  }
  return rc;
}

int fleet_train_check_sensor_model(fleet_train *t, double *gap_k, hb_error *err) {
  *gap_k = 0;
  if (!t->sensor_rom) return HB_OK;
  long n = check_samples(t);
  double *ref = NULL, *sim = NULL;
  int rc = check_buffers(t, n, &ref, &sim, err);
  if (rc == HB_OK) rc = types_gap(t, t->dim, n, ref, sim, gap_k, err);
  free(ref), free(sim);
  return rc;
}

/* The smallest leading sub-basis whose error estimate on every sensor node is within
 * [train] rom_tol_k (0: the whole basis): a sensor far from the contacts needs fewer vectors
 * than the model's worst node. */
static int sensor_dim(fleet_train *t, const run_case *rc, FILE *log, hb_error *err) {
  t->dim = 0;
  if (!(t->cfg->rom_tol_k > 0)) return HB_OK;
  const char *names[FLEET_MAX_SENSOR_PROBES];
  for (int j = 0; j < t->cfg->n_probe; j++) names[j] = t->cfg->probe[j];
  double est = 0;
  HB_CALL(run_rom_dim_for_probes(t->rom, rc, t->cfg->n_probe, names, t->cfg->rom_tol_k, &t->dim,
                                 &est, err));
  if (log)
    fprintf(log,
            "train: the sensor on %d of %d basis vectors (estimate %.3f K, [train] "
            "rom_tol_k %.3g K)\n",
            t->dim, fem_rom_dim(run_rom_model(t->rom)), est, t->cfg->rom_tol_k);
  return HB_OK;
}

/* The sensor model, loaded or built, and its size ([train] rom_tol_k 0: the ROM itself). */
static int sensor_model(fleet_train *t, FILE *log, hb_error *err) {
  t->dim = 0;
  if (!(t->cfg->rom_tol_k > 0)) return HB_OK;
  uint64_t day = 0;
  HB_CALL(hb_fnv1a_file(&day, t->cfg->service_day, err));
  uint64_t key = pod_key(t, day);
  char path[4300] = "";
  const char *rp = run_rom_path(t->rom);
  if (rp[0])
    snprintf(path, sizeof path, "%.*s_sensor_%016llx.bin", (int)strlen(rp) - 4, rp,
             (unsigned long long)key);
  fem_rom *m = NULL;
  hb_error e2 = {0};
  double t0 = hb_time_s();
  int cached = path[0] && fem_rom_read(path, key, &m, &e2) == HB_OK;
  if (!cached) {
    HB_CALL(pod_build(t, &m, log, err));
    if (path[0] && fem_rom_write(m, path, key, err) < 0) {
      fem_rom_destroy(&m);
      return HB_ERR_IO;
    }
  }
  t->sensor_build_s = hb_time_s() - t0;
  int rc = run_rom_derived(t->rom, &m, path, cached, &t->sensor_rom, err);
  fem_rom_destroy(&m);
  if (rc < 0) return rc;
  if (log)
    fprintf(log, "train: sensor model %s %s in %.1f s\n", path[0] ? path : "(not stored)",
            cached ? "loaded" : "built", t->sensor_build_s);
  return pod_size(t, log, err);
}

static int build(fleet_train *t, const char *case_path, int nset, const char *const *sets,
                 fleet_model model, FILE *log, hb_error *err) {
  HB_CALL(fleet_train_cfg_load(case_path, nset, sets, &t->cfg, err));
  int present[NTYPE] = {0, 0};
  for (int i = 0; i < fleet_rec_num_cars(t->rec); i++) {
    fleet_car_type ty;
    fleet_rec_car(t->rec, i, &ty);
    present[ty] = 1;
  }
  HB_CALL(bridge_inputs(t, log, err));
  HB_CALL(load_classes(t, present, log, err));
  for (int ty = 0; ty < NTYPE; ty++)
    if (present[ty]) run_case_get_calibration(t->rc[ty], &t->inst[ty], &t->fscale[ty]);
  HB_CALL(find_probes(t, err));
  fleet_car_type rom_type = present[FLEET_TRAILER] ? FLEET_TRAILER : FLEET_MOTOR;
  run_opts o = {.log = log};
  if (log) fprintf(log, "train: the reduced-order model (%s cars' case)\n", type_name(rom_type));
  HB_CALL(run_rom_get(t->rc[rom_type], &o, NULL, &t->rom, err));
  if (log)
    fprintf(log, "train: model %s %s in %.1f s\n",
            run_rom_path(t->rom)[0] ? run_rom_path(t->rom) : "(not stored)",
            run_rom_from_cache(t->rom) ? "loaded" : "built", run_rom_time_s(t->rom));
  t->nprobe = run_rom_num_probes(t->rom);
  for (int c = 0; c < NCLASS; c++)
    if (t->rc[c]) HB_CALL(prepare_type(t, (fleet_class)c, log, err));
  size_t nz = (size_t)t->n * (size_t)t->nprobe;
  t->probe_k = hb_calloc(nz, sizeof *t->probe_k, err);
  if (!t->probe_k) return HB_ERR_MEM;
  for (int c = 0; c < NCLASS; c++)
    if (t->rc[c] && !(t->type_probe_k[c] = hb_calloc(nz, sizeof(double), err))) return HB_ERR_MEM;
  if (model == FLEET_MODEL_ROM) return sensor_dim(t, t->rc[rom_type], log, err);
  HB_CALL(sensor_model(t, log, err));
  return t->sensor_rom ? HB_OK : sensor_dim(t, t->rc[rom_type], log, err);
}

/* The case path and overrides, kept for a worker's run_cases. */
static int copy_args(fleet_train *t, const char *case_path, int nset, const char *const *sets,
                     hb_error *err) {
  t->case_path = hb_strdup(case_path, err);
  t->sets = hb_calloc((size_t)nset + 1, sizeof *t->sets, err);
  if (!t->case_path || !t->sets) return HB_ERR_MEM;
  for (; t->nset < nset; t->nset++)
    if (!(t->sets[t->nset] = hb_strdup(sets[t->nset], err))) return HB_ERR_MEM;
  return HB_OK;
}

int fleet_train_create(const char *case_path, int nset, const char *const *sets,
                       const fleet_rec *rec, fleet_model model, FILE *log, fleet_train **out,
                       hb_error *err) {
  *out = NULL;
  fleet_train *t = hb_calloc(1, sizeof *t, err);
  if (!t) return HB_ERR_MEM;
  t->rec = rec;
  t->n = fleet_rec_num_samples(rec);
  t->nworker = 1;
  int rc = copy_args(t, case_path, nset, sets, err);
  if (rc == HB_OK)
    rc = model == FLEET_MODEL_ROM || model == FLEET_MODEL_SENSOR
             ? build(t, case_path, nset, sets, model, log, err)
             : hb_fail(err, HB_ERR_VALUE, "fleet_train_create: model %d unknown", (int)model);
  if (rc < 0) {
    fleet_train_destroy(&t);
    return rc;
  }
  *out = t;
  return HB_OK;
}

void fleet_train_destroy(fleet_train **t) {
  if (!t || !*t) return;
  fleet_train *q = *t;
  run_rom_destroy(&q->sensor_rom);
  run_rom_destroy(&q->rom);
  for (int c = 0; c < NCLASS; c++) run_case_destroy(&q->rc[c]), run_case_destroy(&q->wrc[c]);
  for (int c = 0; c < NCLASS; c++) free(q->wprobe_k[c]);
  for (int i = 0; i < q->nset; i++) free(q->sets[i]);
  free(q->sets), free(q->case_path);
  fleet_train_cfg_destroy(&q->cfg);
  free(q->speed_m_s), free(q->ambient_k), free(q->usable), free(q->probe_k), free(q->gaps);
  for (int c = 0; c < NCLASS; c++) free(q->type_probe_k[c]);
  free(q);
  *t = NULL;
}

static int check_type(const fleet_train *t, fleet_car_type ty, hb_error *err) {
  if ((ty == FLEET_MOTOR || ty == FLEET_TRAILER) && t->rc[ty]) return HB_OK;
  return hb_fail(err, HB_ERR_VALUE, "the recording has no %s cars",
                 type_name(ty) ? type_name(ty) : "such");
}

static int check_class(const fleet_train *t, fleet_class c, hb_error *err) {
  if (fleet_train_has_class(t, c)) return HB_OK;
  return hb_fail(err, HB_ERR_VALUE, "the recording has no sensors of model class %d", (int)c);
}

/* The [train] sensor of class ty over samples 0..n-1 with friction factor fm, no offset, on
 * worker w's run_case and buffer, at the calibration (inst, fscale). */
static int simulate_type_at(fleet_train *t, int w, fleet_class ty, double inst, double fscale,
                            double fm, const fleet_perturb *p, long n, double *sim_k,
                            hb_error *err) {
  double t0 = hb_time_s();
  const run_rom *model = t->sensor_rom ? t->sensor_rom : t->rom;
  HB_CALL(run_sensor_at(t, w ? t->wrc[ty] : t->rc[ty], inst, fscale, model, t->dim,
                        t->sensor_rom ? SENSOR_RTOL : 0, fm, p, n,
                        w ? t->wprobe_k[ty] : t->type_probe_k[ty], sim_k, err));
  const double *ts = fleet_rec_time_s(t->rec);
  t->calls[w][ty]++;
  t->sim_s[w][ty] += hb_time_s() - t0;
  t->sim_days[w][ty] += (ts[n - 1] - ts[0]) / 86400;
  return HB_OK;
}

/* simulate_type_at at the class's calibration (its type's). */
static int simulate_type(fleet_train *t, int w, fleet_class c, double fm, const fleet_perturb *p,
                         long n, double *sim_k, hb_error *err) {
  fleet_car_type ty = fleet_class_type(c);
  return simulate_type_at(t, w, c, t->inst[ty], t->fscale[ty], fm, p, n, sim_k, err);
}

int fleet_train_add_worker(fleet_train *t, hb_error *err) {
  if (t->nworker >= FLEET_MAX_WORKERS) return HB_OK;
  size_t nz = (size_t)t->n * (size_t)t->nprobe;
  for (int c = 0; c < NCLASS; c++) {
    if (!t->rc[c]) continue;
    HB_CALL(load_class(t, (fleet_class)c, NULL, &t->wrc[c], err));
    if (!(t->wprobe_k[c] = hb_calloc(nz, sizeof(double), err))) return HB_ERR_MEM;
  }
  t->nworker = FLEET_MAX_WORKERS;
  return HB_OK;
}

int fleet_train_num_workers(const fleet_train *t) { return t->nworker; }

enum { PERTURB_SERIES = 3 + RUN_ROM_NEXTRA };
int fleet_perturb_buf_alloc(long n, fleet_perturb_buf *buf, hb_error *err) {
  memset(buf, 0, sizeof *buf);
  double *b = hb_calloc((size_t)n * PERTURB_SERIES, sizeof *b, err);
  if (!b) return HB_ERR_MEM;
  buf->friction_mult_t = b;
  buf->seal_w = b + n;
  buf->bearing_w = b + 2 * n;
  for (int e = 0; e < RUN_ROM_NEXTRA; e++) buf->extra_w[e] = b + n * (3 + e);
  return HB_OK;
}
void fleet_perturb_buf_free(fleet_perturb_buf *buf) {
  free(buf->friction_mult_t);
  memset(buf, 0, sizeof *buf);
}

/* tau y' = x - y with x linear between samples, exactly: with e = y - x and s the interval's
 * slope, e(h) = -tau s + (e(0) + tau s) exp(-h / tau). From y = x at the first sample and
 * after every NaN. */
void fleet_sensor_lag(long n, const double *t_s, double tau_s, double *x) {
  double y = NAN, xp = NAN;
  for (long i = 0; i < n; i++) {
    double xi = x[i];
    if (isnan(xi)) {
      y = NAN;
      continue;
    }
    if (isnan(y) || i == 0) {
      y = xi;
    } else {
      double h = t_s[i] - t_s[i - 1], sl = (xi - xp) / h, a = exp(-h / tau_s);
      y = xi - tau_s * sl + (y - xp + tau_s * sl) * a;
    }
    xp = xi;
    x[i] = y;
  }
}

static int check_sensor_params(const fleet_train *t, int sensor, const fleet_bearing_params *bp,
                               const fleet_perturb *p, fleet_bearing_params *b, hb_error *err) {
  if (sensor < 0 || sensor >= fleet_rec_num_sensors(t->rec))
    return hb_fail(err, HB_ERR_VALUE, "fleet_train_simulate: sensor %d of %d", sensor,
                   fleet_rec_num_sensors(t->rec));
  const fleet_sensor *s = fleet_rec_sensor(t->rec, sensor);
  *b = bp ? *bp : (fleet_bearing_params){1, 0};
  if (!(b->friction_mult >= 0) || !isfinite(b->friction_mult) || !isfinite(b->offset_k))
    return hb_fail(err, HB_ERR_VALUE,
                   "sensor %s: friction factor %g, offset %g K: expected a "
                   "factor >= 0 and a finite offset",
                   s->id, b->friction_mult, b->offset_k);
  if (p && (!(p->film_factor >= 0) || !isfinite(p->film_factor) || !(p->sensor_tau_s >= 0) ||
            !isfinite(p->sensor_tau_s)))
    return hb_fail(err, HB_ERR_VALUE,
                   "sensor %s: film factor %g, sensor time constant %g s: expected >= 0", s->id,
                   p->film_factor, p->sensor_tau_s);
  for (long i = 0; p && i < t->n; i++) {
    int bad =
        p->friction_mult_t && !(p->friction_mult_t[i] >= 0 && isfinite(p->friction_mult_t[i]));
    for (int j = 0; j < RUN_ROM_NEXTRA; j++) bad |= p->extra_w[j] && !isfinite(p->extra_w[j][i]);
    bad |= p->seal_w && !isfinite(p->seal_w[i]);
    bad |= p->bearing_w && !isfinite(p->bearing_w[i]);
    if (bad)
      return hb_fail(err, HB_ERR_VALUE,
                     "sensor %s: perturbation at sample %ld: expected a finite heat and a "
                     "friction factor >= 0",
                     s->id, i + 1);
  }
  return HB_OK;
}

int fleet_train_simulate_perturbed(fleet_train *t, int sensor, const fleet_bearing_params *bp,
                                   const fleet_perturb *p, double *sim_k, hb_error *err) {
  fleet_bearing_params b = {1, 0};
  HB_CALL(check_sensor_params(t, sensor, bp, p, &b, err));
  const fleet_sensor *s = fleet_rec_sensor(t->rec, sensor);
  if (simulate_type(t, 0, fleet_sensor_class(t, s), b.friction_mult, p, t->n, sim_k, err) < 0)
    return hb_error_prefix(err, "sensor %s", s->id);
  for (long i = 0; i < t->n; i++) sim_k[i] += b.offset_k;
  return HB_OK;
}

int fleet_train_simulate(fleet_train *t, int sensor, const fleet_bearing_params *bp, double *sim_k,
                         hb_error *err) {
  return fleet_train_simulate_perturbed(t, sensor, bp, NULL, sim_k, err);
}

/* The public class simulations: worker, class, samples and friction factor checked, then
 * simulate_type_at at (inst, fscale). */
static int checked_type_at(fleet_train *t, int worker, fleet_class c, double inst, double fscale,
                           double friction_mult, const fleet_perturb *p, long n_samples,
                           double *sim_k, hb_error *err) {
  HB_CALL(check_class(t, c, err));
  if (worker < 0 || worker >= t->nworker || n_samples < 2 || n_samples > t->n ||
      !(friction_mult >= 0) || !isfinite(friction_mult))
    return hb_fail(err, HB_ERR_VALUE,
                   "fleet_train_simulate_class: worker %d of %d, %ld samples of %ld, friction "
                   "factor %g",
                   worker, t->nworker, n_samples, t->n, friction_mult);
  if (simulate_type_at(t, worker, c, inst, fscale, friction_mult, p, n_samples, sim_k, err) < 0)
    return hb_error_prefix(err, "%s", fleet_train_class_name(t, c));
  return HB_OK;
}

int fleet_train_simulate_class_perturbed(fleet_train *t, fleet_class c, double friction_mult,
                                         const fleet_perturb *p, long n_samples, double *sim_k,
                                         hb_error *err) {
  return fleet_train_simulate_class_on(t, 0, c, friction_mult, p, n_samples, sim_k, err);
}

int fleet_train_simulate_class_on(fleet_train *t, int worker, fleet_class c, double friction_mult,
                                  const fleet_perturb *p, long n_samples, double *sim_k,
                                  hb_error *err) {
  fleet_car_type ty = fleet_class_type(c); /* checked_type_at checks c */
  return checked_type_at(t, worker, c, t->inst[ty], t->fscale[ty], friction_mult, p, n_samples,
                         sim_k, err);
}

int fleet_train_simulate_class_at(fleet_train *t, int worker, fleet_class c,
                                  double installation_factor, double friction_scale, long n_samples,
                                  double *sim_k, hb_error *err) {
  return checked_type_at(t, worker, c, installation_factor, friction_scale, 1, NULL, n_samples,
                         sim_k, err);
}

int fleet_train_simulate_class(fleet_train *t, fleet_class c, double friction_mult, long n_samples,
                               double *sim_k, hb_error *err) {
  return fleet_train_simulate_class_perturbed(t, c, friction_mult, NULL, n_samples, sim_k, err);
}

int fleet_train_set_type_calibration(fleet_train *t, fleet_car_type ty, double installation_factor,
                                     double friction_scale, hb_error *err) {
  HB_CALL(check_type(t, ty, err));
  /* checked against the bounds now, applied at each simulation */
  HB_CALL(run_case_set_calibration(t->rc[ty], installation_factor, friction_scale, err));
  t->inst[ty] = installation_factor, t->fscale[ty] = friction_scale;
  return HB_OK;
}

int fleet_train_get_type_calibration(const fleet_train *t, fleet_car_type ty,
                                     double *installation_factor, double *friction_scale) {
  HB_CALL(check_type(t, ty, NULL));
  *installation_factor = t->inst[ty], *friction_scale = t->fscale[ty];
  return HB_OK;
}

int fleet_train_has_type(const fleet_train *t, fleet_car_type ty) {
  return (ty == FLEET_MOTOR || ty == FLEET_TRAILER) && t->rc[ty] != NULL;
}

const fleet_rec *fleet_train_rec(const fleet_train *t) { return t->rec; }
const fleet_train_cfg *fleet_train_config(const fleet_train *t) { return t->cfg; }
const run_rom *fleet_train_rom(const fleet_train *t) { return t->rom; }
int fleet_train_dim(const fleet_train *t) {
  return t->dim ? t->dim : fem_rom_dim(run_rom_model(t->rom));
}
void fleet_train_sensor_model(const fleet_train *t, int *reduced, double *build_s, double *gap_k) {
  *reduced = t->sensor_rom != NULL, *build_s = t->sensor_build_s, *gap_k = t->sensor_gap_k;
}
run_case *fleet_train_case(fleet_train *t, fleet_car_type ty) {
  return fleet_train_has_type(t, ty) ? t->rc[ty] : NULL;
}
const double *fleet_train_speed_m_s(const fleet_train *t) { return t->speed_m_s; }
const double *fleet_train_ambient_k(const fleet_train *t) { return t->ambient_k; }
const unsigned char *fleet_train_usable(const fleet_train *t) { return t->usable; }
void fleet_train_sim_stats(const fleet_train *t, long *calls, double *seconds, double *days) {
  long c = 0;
  double s = 0, d = 0;
  for (int w = 0; w < FLEET_MAX_WORKERS; w++)
    for (int k = 0; k < NCLASS; k++)
      c += t->calls[w][k], s += t->sim_s[w][k], d += t->sim_days[w][k];
  if (calls) *calls = c;
  if (seconds) *seconds = s;
  if (days) *days = d;
}

/* ---- the bridging report ----------------------------------------------------------------- */

void fleet_train_bridge_report(const fleet_train *t, fleet_bridge_report *r) {
  memset(r, 0, sizeof *r);
  r->n_gaps = t->ngaps;
  for (int g = 0; g < t->ngaps; g++) {
    const fleet_gap *q = &t->gaps[g];
    if (q->bridged)
      r->bridged[q->channel] += q->last - q->first + 1;
    else
      r->n_long++;
  }
  for (long i = 0; i < t->n; i++) r->unusable += !t->usable[i];
}

const fleet_gap *fleet_train_gap(const fleet_train *t, int i) { return &t->gaps[i]; }

void fleet_train_bridge_print(const fleet_train *t, FILE *f, int max_lines) {
  static const char *const names[FLEET_NCH] = {"speed", "ambient"};
  fleet_bridge_report r;
  fleet_train_bridge_report(t, &r);
  const double *ts = fleet_rec_time_s(t->rec);
  for (int ch = 0; ch < FLEET_NCH; ch++) {
    int ng = 0, nl = 0;
    for (int g = 0; g < t->ngaps; g++)
      if (t->gaps[g].channel == ch) ng++, nl += !t->gaps[g].bridged;
    if (ng)
      fprintf(f,
              "train: %s: %d gaps, %ld samples bridged linearly (gaps up to %g s), %d gaps "
              "longer\n",
              names[ch], ng, r.bridged[ch], t->cfg->max_bridge_s, nl);
  }
  int shown = 0;
  for (int g = 0; g < t->ngaps; g++) {
    const fleet_gap *q = &t->gaps[g];
    if (q->bridged) continue;
    if (max_lines > 0 && shown == max_lines) {
      fprintf(f, "train:   ... %d more\n", r.n_long - shown);
      break;
    }
    fprintf(f,
            "train:   %s missing from %.0f s to %.0f s (samples %ld..%ld, span %.0f s > %g s): "
            "the sensors' samples there are unusable\n",
            names[q->channel], ts[q->first], ts[q->last], q->first + 1, q->last + 1, q->span_s,
            t->cfg->max_bridge_s);
    shown++;
  }
  if (r.unusable)
    fprintf(f, "train: %ld of %ld samples unusable (inside gaps too long to bridge)\n", r.unusable,
            t->n);
}
