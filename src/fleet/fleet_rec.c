/* fleet/rec — train recordings (format in fleet.h): a CSV with a '# key: value' preamble,
 * read through hb_csv_read_commented (the preamble is handed over unparsed, with its line
 * numbers), checked cell by cell, kept column-wise in SI units; written back atomically.
 *
 * Columns: 0 time_s, 1 speed_kmh, 2 ambient_c, 3.. sensors. A quantity converts a file value
 * v into SI as (v + offset) / per_si and back as x * per_si - offset; its [lo, hi] (in file
 * units) is the physically possible range, checked on reading and on writing. */
#include "fleet/fleet.h"

#include <ctype.h>
#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#define META_KEY_MAX 64
#define FIRST_SENSOR_COL 3

enum { COL_TIME, COL_SPEED, COL_AMBIENT };
static const char *const COLUMNS[FIRST_SENSOR_COL] = {"time_s", "speed_kmh", "ambient_c"};

typedef struct quantity {
  const char *unit;
  double lo, hi;         /* possible range, file units */
  double offset, per_si; /* si = (v + offset) / per_si */
} quantity;

static const quantity TIME = {"s", -DBL_MAX, DBL_MAX, 0, 1};
static const quantity SPEED = {"km/h", 0, FLEET_SPEED_MAX_KMH, 0, 3.6};
static const quantity TEMP = {"°C", FLEET_TEMP_MIN_C, FLEET_TEMP_MAX_C, HB_KELVIN_OFFSET, 1};

typedef struct meta {
  char key[META_KEY_MAX];
  char *value;
} meta;

struct fleet_rec {
  long n, cap; /* samples, capacity of every column */
  int ns;
  fleet_sensor *sensors;
  double *t_s, *speed_m_s, *ambient_k;
  double **temp_k; /* ns columns */
  int ncar;
  char (*car)[FLEET_CAR_MAX];
  fleet_car_type *car_type;
  int nmeta;
  hb_int meta_cap;
  meta *meta;
  int nwarn;
};

/* ---- names and ids ------------------------------------------------------------------- */

const char *fleet_car_type_name(fleet_car_type t) {
  return t == FLEET_MOTOR ? "motor" : t == FLEET_TRAILER ? "trailer" : NULL;
}

int fleet_car_type_parse(const char *s, fleet_car_type *out) {
  if (!strcmp(s, "motor")) return *out = FLEET_MOTOR, HB_OK;
  if (!strcmp(s, "trailer")) return *out = FLEET_TRAILER, HB_OK;
  return HB_ERR_VALUE;
}

static int valid_type(fleet_car_type t) { return t == FLEET_MOTOR || t == FLEET_TRAILER; }

/* NULL if s[0..len) is a car id, else what is wrong with it. */
static const char *car_problem(const char *s, size_t len) {
  if (len == 0) return "the car id is empty";
  if (len >= FLEET_CAR_MAX) return "the car id is longer than 15 characters";
  if (!isalnum((unsigned char)s[0])) return "the car id must start with a letter or digit";
  for (size_t i = 0; i < len; i++)
    if (!isalnum((unsigned char)s[i]) && s[i] != '_' && s[i] != '-')
      return "the car id may hold only letters, digits, '_' and '-'";
  return NULL;
}

/* NULL if s is a sensor id (then out, if not NULL, is filled but for its type), else why not. */
static const char *sensor_problem(const char *s, fleet_sensor *out) {
  const char *c1 = strchr(s, ':'), *c2 = c1 ? strchr(c1 + 1, ':') : NULL;
  if (!c1 || !c2 || strchr(c2 + 1, ':')) return "expected three parts separated by ':'";
  const char *why = car_problem(s, (size_t)(c1 - s));
  if (why) return why;
  if (c2 - c1 != 2 || c1[1] < '1' || c1[1] > '8') return "the wheelset must be 1..8";
  if (strlen(c2) != 2 || (c2[1] != '1' && c2[1] != '2'))
    return "the bearing must be 1 or 2 (1 = gearbox side on motor cars, left on trailers)";
  if (out) {
    snprintf(out->id, sizeof out->id, "%s", s);
    memcpy(out->car, s, (size_t)(c1 - s));
    out->car[c1 - s] = 0;
    out->wheelset = c1[1] - '0';
    out->bearing = c2[1] - '0';
  }
  return NULL;
}

int fleet_parse_sensor_id(const char *s, fleet_sensor *out) {
  return s && !sensor_problem(s, out) ? HB_OK : HB_ERR_PARSE;
}

/* Trims spaces and tabs of s[0..*len) in place: returns the new start, updates *len. */
static char *trim(char *s, size_t *len) {
  while (*len > 0 && (*s == ' ' || *s == '\t')) s++, --*len;
  while (*len > 0 && (s[*len - 1] == ' ' || s[*len - 1] == '\t')) --*len;
  s[*len] = 0;
  return s;
}

/* ---- the recording ------------------------------------------------------------------- */

/* Makes room for need samples in every column (exactly need when empty, else doubling). */
static int rec_reserve(fleet_rec *r, long need, hb_error *err) {
  if (need <= r->cap) return HB_OK;
  long cap = r->cap ? r->cap : need;
  while (cap < need) cap *= 2;
  for (int j = -3; j < r->ns; j++) {
    double **p = j == -3   ? &r->t_s
                 : j == -2 ? &r->speed_m_s
                 : j == -1 ? &r->ambient_k
                           : &r->temp_k[j];
    double *q = hb_realloc(*p, (size_t)cap, sizeof(double), err);
    if (!q) return HB_ERR_MEM;
    *p = q;
  }
  r->cap = cap;
  return HB_OK;
}

/* Room for ns sensors (ids filled by the caller), no samples. */
static int rec_sensors_alloc(fleet_rec *r, int ns, hb_error *err) {
  r->sensors = hb_calloc((size_t)ns, sizeof *r->sensors, err);
  r->temp_k = r->sensors ? hb_calloc((size_t)ns, sizeof *r->temp_k, err) : NULL;
  if (!r->temp_k) return HB_ERR_MEM;
  r->ns = ns;
  return HB_OK;
}

static int find_sensor(const fleet_sensor *s, int n, const char *id) {
  for (int i = 0; i < n; i++)
    if (!strcmp(s[i].id, id)) return i;
  return -1;
}

/* The distinct cars of the sensors in order of appearance; a car's sensors share a type. */
static int rec_build_cars(fleet_rec *r, hb_error *err) {
  r->car = hb_calloc((size_t)r->ns, sizeof *r->car, err);
  r->car_type = r->car ? hb_calloc((size_t)r->ns, sizeof *r->car_type, err) : NULL;
  if (!r->car_type) return HB_ERR_MEM;
  for (int j = 0; j < r->ns; j++) {
    const fleet_sensor *s = &r->sensors[j];
    int k = 0;
    while (k < r->ncar && strcmp(r->car[k], s->car)) k++;
    if (k == r->ncar) {
      memcpy(r->car[k], s->car, sizeof r->car[k]);
      r->car_type[r->ncar++] = s->type;
    } else if (r->car_type[k] != s->type) {
      return hb_fail(err, HB_ERR_VALUE,
                     "sensor %s: car %s is a %s car, an earlier sensor made it %s", s->id, s->car,
                     fleet_car_type_name(s->type), fleet_car_type_name(r->car_type[k]));
    }
  }
  return HB_OK;
}

void fleet_rec_destroy(fleet_rec **r) {
  if (!r || !*r) return;
  fleet_rec *q = *r;
  free(q->t_s), free(q->speed_m_s), free(q->ambient_k);
  for (int j = 0; q->temp_k && j < q->ns; j++) free(q->temp_k[j]);
  free(q->temp_k);
  free(q->sensors);
  free(q->car), free(q->car_type);
  for (int i = 0; i < q->nmeta; i++) free(q->meta[i].value);
  free(q->meta);
  free(q);
  *r = NULL;
}

int fleet_rec_create(long n_samples, int n_sensors, const fleet_sensor *sensors, fleet_rec **out,
                     hb_error *err) {
  *out = NULL;
  if (n_samples < 1 || n_sensors < 1 || n_sensors > FLEET_MAX_SENSORS || !sensors)
    return hb_fail(err, HB_ERR_VALUE,
                   "fleet_rec_create: %ld samples of %d sensors, expected at least 1 sample and "
                   "1..%d sensors",
                   n_samples, n_sensors, FLEET_MAX_SENSORS);
  fleet_rec *r = hb_calloc(1, sizeof *r, err);
  if (!r) return HB_ERR_MEM;
  int rc = HB_OK;
  HB_TRY(rec_sensors_alloc(r, n_sensors, err));
  for (int j = 0; j < n_sensors; j++) {
    const char *why = sensor_problem(sensors[j].id, &r->sensors[j]);
    if (why) {
      rc = hb_fail(err, HB_ERR_VALUE, "fleet_rec_create: sensor %d '%.40s': %s", j + 1,
                   sensors[j].id, why);
      goto done;
    }
    if (!valid_type(sensors[j].type)) {
      rc = hb_fail(err, HB_ERR_VALUE,
                   "fleet_rec_create: sensor %s: car type %d, expected "
                   "FLEET_MOTOR or FLEET_TRAILER",
                   sensors[j].id, (int)sensors[j].type);
      goto done;
    }
    r->sensors[j].type = sensors[j].type;
    int k = find_sensor(r->sensors, j, sensors[j].id);
    if (k >= 0) {
      rc = hb_fail(err, HB_ERR_VALUE, "fleet_rec_create: sensors %d and %d are both %s", k + 1,
                   j + 1, sensors[j].id);
      goto done;
    }
  }
  if ((rc = rec_build_cars(r, err)) < 0) {
    hb_error_prefix(err, "fleet_rec_create");
    goto done;
  }
  HB_TRY(rec_reserve(r, n_samples, err));
  r->n = n_samples;
  for (long i = 0; i < n_samples; i++) r->t_s[i] = r->speed_m_s[i] = r->ambient_k[i] = NAN;
  for (int j = 0; j < r->ns; j++)
    for (long i = 0; i < n_samples; i++) r->temp_k[j][i] = NAN;
done:
  if (rc < 0) {
    fleet_rec_destroy(&r);
    return rc;
  }
  *out = r;
  return HB_OK;
}

/* ---- meta ---------------------------------------------------------------------------- */

/* HB_OK if key = value may be kept, else the code and *why. */
static int meta_check(const char *key, const char *value, const char **why) {
  size_t n = strlen(key);
  if (n == 0 || n >= META_KEY_MAX ||
      strspn(key,
             "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnop"
             "qrstuvwxyz0123456789_-") != n) {
    *why = "a key is 1..63 characters A-Z a-z 0-9 _ -";
    return HB_ERR_PARSE;
  }
  if (!strcmp(key, "cars")) {
    *why = "'cars' is written from the sensors' car types, not kept as meta data";
    return HB_ERR_VALUE;
  }
  if (strpbrk(value, "\r\n")) {
    *why = "a value holds no line break";
    return HB_ERR_VALUE;
  }
  double d;
  if (!strcmp(key, "sampling_s") && (hb_parse_double(value, &d) < 0 || !(d > 0))) {
    *why = "sampling_s must be a positive number of seconds";
    return HB_ERR_VALUE;
  }
  return HB_OK;
}

static int meta_find(const fleet_rec *r, const char *key) {
  for (int i = 0; i < r->nmeta; i++)
    if (!strcmp(r->meta[i].key, key)) return i;
  return -1;
}

/* Sets a checked key (replacing its value if present). */
static int meta_put(fleet_rec *r, const char *key, const char *value, hb_error *err) {
  size_t n = strlen(value);
  char *v = hb_calloc(n + 1, 1, err);
  if (!v) return HB_ERR_MEM;
  memcpy(v, value, n);
  int i = meta_find(r, key);
  if (i < 0) {
    if (hb_grow((void **)&r->meta, &r->meta_cap, r->nmeta + 1, sizeof *r->meta, err) < 0) {
      free(v);
      return HB_ERR_MEM;
    }
    i = r->nmeta++;
    snprintf(r->meta[i].key, sizeof r->meta[i].key, "%s", key);
    r->meta[i].value = NULL;
  }
  free(r->meta[i].value);
  r->meta[i].value = v;
  return HB_OK;
}

int fleet_rec_set_meta(fleet_rec *r, const char *key, const char *value, hb_error *err) {
  size_t n = strlen(value);
  char *v = hb_calloc(n + 1, 1, err);
  if (!v) return HB_ERR_MEM;
  memcpy(v, value, n);
  const char *why, *t = trim(v, &n);
  int rc = meta_check(key, t, &why);
  if (rc < 0)
    rc = hb_fail(err, HB_ERR_VALUE, "meta %.63s = '%.80s': %s", key, t, why);
  else
    rc = meta_put(r, key, t, err);
  free(v);
  return rc;
}

const char *fleet_rec_meta(const fleet_rec *r, const char *key) {
  int i = meta_find(r, key);
  return i < 0 ? NULL : r->meta[i].value;
}

int fleet_rec_num_meta(const fleet_rec *r) { return r->nmeta; }

const char *fleet_rec_meta_key(const fleet_rec *r, int i, const char **value) {
  if (value) *value = r->meta[i].value;
  return r->meta[i].key;
}

/* ---- reading ------------------------------------------------------------------------- */

typedef struct reader {
  const char *path;
  fleet_rec_opts o;
  fleet_rec *r;
  int header_line, ncols, prev_line; /* prev_line: of the last sample */
  /* the `cars` line */
  int cars_line, ncars;
  hb_int cars_cap;
  struct car_entry {
    char id[FLEET_CAR_MAX];
    fleet_car_type type;
  } * cars;
  int sampling_line;
} reader;

static void warn(reader *x, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void warn(reader *x, const char *fmt, ...) {
  x->r->nwarn++;
  if (!x->o.log) return;
  va_list ap;
  va_start(ap, fmt);
  fprintf(x->o.log, "hotbox: warning: %s: ", x->path);
  vfprintf(x->o.log, fmt, ap);
  fputc('\n', x->o.log);
  va_end(ap);
}

/* `# cars: M01=motor,T02=trailer` (value is modified). */
static int read_cars(reader *x, int line, char *value, hb_error *err) {
  if (x->cars_line)
    return hb_fail(err, HB_ERR_PARSE, "%s:%d: a second 'cars' line (the first is line %d)", x->path,
                   line, x->cars_line);
  x->cars_line = line;
  for (char *item = value, *next; item; item = next) {
    next = strchr(item, ',');
    if (next) *next++ = 0;
    size_t len = strlen(item);
    item = trim(item, &len);
    char *eq = strchr(item, '=');
    if (!eq)
      return hb_fail(err, HB_ERR_PARSE,
                     "%s:%d: cars: expected <car>=motor or <car>=trailer, "
                     "got '%.80s'",
                     x->path, line, item);
    size_t nid = (size_t)(eq - item), ntype = strlen(eq + 1);
    char *id = trim(item, &nid), *type = trim(eq + 1, &ntype);
    const char *why = car_problem(id, nid);
    if (why) return hb_fail(err, HB_ERR_PARSE, "%s:%d: cars: '%.40s': %s", x->path, line, id, why);
    fleet_car_type t;
    if (fleet_car_type_parse(type, &t) < 0)
      return hb_fail(err, HB_ERR_VALUE,
                     "%s:%d: cars: car %s: type '%.40s', expected motor or "
                     "trailer",
                     x->path, line, id, type);
    for (int k = 0; k < x->ncars; k++)
      if (!strcmp(x->cars[k].id, id))
        return hb_fail(err, HB_ERR_PARSE, "%s:%d: cars: car %s named twice", x->path, line, id);
    HB_CALL(hb_grow((void **)&x->cars, &x->cars_cap, x->ncars + 1, sizeof *x->cars, err));
    memcpy(x->cars[x->ncars].id, id, nid + 1);
    x->cars[x->ncars++].type = t;
  }
  return HB_OK;
}

static int on_comment(int line, const char *text, void *user, hb_error *err) {
  reader *x = user;
  const char *colon = strchr(text, ':');
  if (!colon)
    return hb_fail(err, HB_ERR_PARSE,
                   "%s:%d: a header line reads '# key: value', got '%.80s' "
                   "(no ':')",
                   x->path, line, text);
  char buf[HB_CSV_FIELD_MAX * 16];
  size_t n = strlen(text);
  if (n >= sizeof buf)
    return hb_fail(err, HB_ERR_PARSE, "%s:%d: header line longer than %zu characters", x->path,
                   line, sizeof buf - 1);
  memcpy(buf, text, n + 1);
  size_t nkey = (size_t)(colon - text) - 1, nval = n - (size_t)(colon - text) - 1;
  char *key = trim(buf + 1, &nkey), *value = trim(buf + (colon - text) + 1, &nval);
  if (!strcmp(key, "cars")) return read_cars(x, line, value, err);
  const char *why;
  int rc = meta_check(key, value, &why);
  if (rc < 0) return hb_fail(err, rc, "%s:%d: '%.63s: %.80s': %s", x->path, line, key, value, why);
  if (meta_find(x->r, key) >= 0)
    return hb_fail(err, HB_ERR_PARSE, "%s:%d: key '%s' given twice", x->path, line, key);
  if (!strcmp(key, "sampling_s")) x->sampling_line = line;
  return meta_put(x->r, key, value, err);
}

static const char *col_name(const reader *x, int c) {
  return c < FIRST_SENSOR_COL ? COLUMNS[c] : x->r->sensors[c - FIRST_SENSOR_COL].id;
}

/* The type of a sensor's car: the file's cars line, the caller's map, the first letter. */
static int resolve_type(reader *x, int line, int c, fleet_sensor *s, hb_error *err) {
  int in_file = -1, in_opts = -1;
  for (int k = 0; k < x->ncars && in_file < 0; k++)
    if (!strcmp(x->cars[k].id, s->car)) in_file = k;
  for (int k = 0; k < x->o.n_car_types && in_opts < 0; k++)
    if (!strcmp(x->o.car_ids[k], s->car)) in_opts = k;
  if (in_file >= 0 && in_opts >= 0 && x->cars[in_file].type != x->o.car_types[in_opts])
    return hb_fail(err, HB_ERR_VALUE,
                   "%s:%d: car %s is a %s car here but a %s car in the "
                   "case's [train] section",
                   x->path, x->cars_line, s->car, fleet_car_type_name(x->cars[in_file].type),
                   fleet_car_type_name(x->o.car_types[in_opts]));
  if (in_file >= 0)
    s->type = x->cars[in_file].type;
  else if (in_opts >= 0)
    s->type = x->o.car_types[in_opts];
  else if (s->car[0] == 'M')
    s->type = FLEET_MOTOR;
  else if (s->car[0] == 'T')
    s->type = FLEET_TRAILER;
  else
    return hb_fail(err, HB_ERR_VALUE,
                   "%s:%d: column %d (%s): car %s has no type: it starts "
                   "with neither M (motor) nor T (trailer), and neither a '# cars:' line nor "
                   "the case's [train] section names it",
                   x->path, line, c + 1, s->id, s->car);
  return HB_OK;
}

static int read_header(reader *x, int line, int ncols, const char *const *f, hb_error *err) {
  x->header_line = line;
  x->ncols = ncols;
  for (int c = 0; c < FIRST_SENSOR_COL; c++)
    if (c >= ncols || strcmp(f[c], COLUMNS[c]))
      return hb_fail(err, HB_ERR_PARSE,
                     "%s:%d: column %d is '%.40s', expected '%s' (a "
                     "recording starts time_s,speed_kmh,ambient_c)",
                     x->path, line, c + 1, c < ncols ? f[c] : "", COLUMNS[c]);
  if (ncols == FIRST_SENSOR_COL)
    return hb_fail(err, HB_ERR_PARSE, "%s:%d: no sensor columns after ambient_c", x->path, line);
  fleet_rec *r = x->r;
  HB_CALL(rec_sensors_alloc(r, ncols - FIRST_SENSOR_COL, err));
  for (int c = FIRST_SENSOR_COL; c < ncols; c++) {
    fleet_sensor *s = &r->sensors[c - FIRST_SENSOR_COL];
    const char *why = sensor_problem(f[c], s);
    if (why)
      return hb_fail(err, HB_ERR_PARSE,
                     "%s:%d: column %d '%.40s': not a sensor id "
                     "<car>:<wheelset>:<bearing> (e.g. M01:2:1): %s",
                     x->path, line, c + 1, f[c], why);
    int k = find_sensor(r->sensors, c - FIRST_SENSOR_COL, s->id);
    if (k >= 0)
      return hb_fail(err, HB_ERR_PARSE, "%s:%d: column %d (%s): the same sensor as column %d",
                     x->path, line, c + 1, s->id, k + 1 + FIRST_SENSOR_COL);
    HB_CALL(resolve_type(x, line, c, s, err));
  }
  HB_CALL(rec_build_cars(r, err));
  return rec_reserve(r, 1024, err);
}

/* One cell into SI: empty = NaN (an error for the time), else a number within q's range. */
static int read_cell(const reader *x, int line, int c, const char *s, const quantity *q, double *si,
                     hb_error *err) {
  double v;
  if (!*s) {
    if (c == COL_TIME)
      return hb_fail(err, HB_ERR_PARSE,
                     "%s:%d: column 1 (time_s): empty; every sample needs "
                     "a time",
                     x->path, line);
    *si = NAN;
    return HB_OK;
  }
  if (hb_parse_double(s, &v) < 0)
    return hb_fail(err, HB_ERR_PARSE, "%s:%d: column %d (%s): expected a number%s, got '%.40s'",
                   x->path, line, c + 1, col_name(x, c), c == COL_TIME ? "" : " or an empty cell",
                   s);
  if (v < q->lo || v > q->hi)
    return hb_fail(err, HB_ERR_VALUE,
                   "%s:%d: column %d (%s): %g %s is outside the possible "
                   "range [%g, %g] %s",
                   x->path, line, c + 1, col_name(x, c), v, q->unit, q->lo, q->hi, q->unit);
  *si = (v + q->offset) / q->per_si;
  return HB_OK;
}

/* Time after the sample before: strictly later, not by more than max_gap_s. */
static int check_time(const reader *x, int line, hb_error *err) {
  const fleet_rec *r = x->r;
  if (r->n == 0) return HB_OK;
  double t = r->t_s[r->n], t0 = r->t_s[r->n - 1];
  if (t == t0)
    return hb_fail(err, HB_ERR_PARSE,
                   "%s:%d: column 1 (time_s): time %g s repeats that of "
                   "line %d",
                   x->path, line, t, x->prev_line);
  if (t < t0)
    return hb_fail(err, HB_ERR_PARSE,
                   "%s:%d: column 1 (time_s): time %g s is before %g s of "
                   "line %d; times must increase",
                   x->path, line, t, t0, x->prev_line);
  if (x->o.max_gap_s > 0 && t - t0 > x->o.max_gap_s)
    return hb_fail(err, HB_ERR_VALUE,
                   "%s:%d: column 1 (time_s): a gap of %g s after line %d "
                   "(%g s to %g s), longer than max_gap_s = %g s",
                   x->path, line, t - t0, x->prev_line, t0, t, x->o.max_gap_s);
  return HB_OK;
}

static int read_sample(reader *x, int line, int ncols, const char *const *f, hb_error *err) {
  fleet_rec *r = x->r;
  if (ncols != x->ncols)
    return hb_fail(err, HB_ERR_PARSE, "%s:%d: %d columns, the header (line %d) has %d", x->path,
                   line, ncols, x->header_line, x->ncols);
  HB_CALL(rec_reserve(r, r->n + 1, err));
  long i = r->n;
  HB_CALL(read_cell(x, line, COL_TIME, f[COL_TIME], &TIME, &r->t_s[i], err));
  HB_CALL(check_time(x, line, err));
  HB_CALL(read_cell(x, line, COL_SPEED, f[COL_SPEED], &SPEED, &r->speed_m_s[i], err));
  HB_CALL(read_cell(x, line, COL_AMBIENT, f[COL_AMBIENT], &TEMP, &r->ambient_k[i], err));
  for (int j = 0; j < r->ns; j++)
    HB_CALL(read_cell(x, line, FIRST_SENSOR_COL + j, f[FIRST_SENSOR_COL + j], &TEMP,
                      &r->temp_k[j][i], err));
  r->n++;
  x->prev_line = line;
  return HB_OK;
}

static int on_row(int line, int ncols, const char *const *f, void *user, hb_error *err) {
  reader *x = user;
  return x->header_line ? read_sample(x, line, ncols, f, err) : read_header(x, line, ncols, f, err);
}

static int cmp_double(const void *a, const void *b) {
  double u = *(const double *)a, v = *(const double *)b;
  return (u > v) - (u < v);
}

/* The median time step against sampling_s (a warning beyond 1 %). */
static int check_sampling(reader *x, hb_error *err) {
  const fleet_rec *r = x->r;
  const char *s = fleet_rec_meta(r, "sampling_s");
  double dt;
  if (!s || r->n < 2 || hb_parse_double(s, &dt) < 0) return HB_OK;
  double *step = hb_calloc((size_t)(r->n - 1), sizeof *step, err);
  if (!step) return HB_ERR_MEM;
  for (long i = 1; i < r->n; i++) step[i - 1] = r->t_s[i] - r->t_s[i - 1];
  long m = r->n - 1;
  qsort(step, (size_t)m, sizeof *step, cmp_double);
  double med = m % 2 ? step[m / 2] : 0.5 * (step[m / 2 - 1] + step[m / 2]);
  free(step);
  if (fabs(med - dt) > 0.01 * dt)
    warn(x, "the median time step %g s differs from sampling_s = %g s (line %d) by more than 1 %%",
         med, dt, x->sampling_line);
  return HB_OK;
}

static int check_opts(const char *path, const fleet_rec_opts *o, hb_error *err) {
  if (!(o->max_gap_s >= 0))
    return hb_fail(err, HB_ERR_VALUE,
                   "%s: reading with max_gap_s = %g, expected >= 0 (0: no "
                   "limit)",
                   path, o->max_gap_s);
  if (o->n_car_types > 0 && (!o->car_ids || !o->car_types))
    return hb_fail(err, HB_ERR_VALUE, "%s: reading with %d car types but no car_ids/car_types",
                   path, o->n_car_types);
  for (int k = 0; k < o->n_car_types; k++)
    if (!o->car_ids[k] || car_problem(o->car_ids[k], strlen(o->car_ids[k])) ||
        !valid_type(o->car_types[k]))
      return hb_fail(err, HB_ERR_VALUE,
                     "%s: reading with car type %d: '%.40s' -> %d, expected "
                     "a car id -> FLEET_MOTOR or FLEET_TRAILER",
                     path, k + 1, o->car_ids[k] ? o->car_ids[k] : "(null)", (int)o->car_types[k]);
  return HB_OK;
}

fleet_rec_opts fleet_rec_opts_default(void) {
  return (fleet_rec_opts){.max_gap_s = FLEET_MAX_GAP_S_DEFAULT};
}

int fleet_rec_read(const char *path, const fleet_rec_opts *o, fleet_rec **out, hb_error *err) {
  *out = NULL;
  reader x = {.path = path, .o = o ? *o : fleet_rec_opts_default()};
  HB_CALL(check_opts(path, &x.o, err));
  if (!(x.r = hb_calloc(1, sizeof *x.r, err))) return HB_ERR_MEM;
  fleet_rec *r = x.r;
  int rc = HB_OK;
  HB_TRY(hb_csv_read_commented(path, FIRST_SENSOR_COL + FLEET_MAX_SENSORS, on_comment, on_row, &x,
                               err));
  if (!x.header_line) {
    rc =
        hb_fail(err, HB_ERR_PARSE, "%s: no header line time_s,speed_kmh,ambient_c,<sensors>", path);
    goto done;
  }
  if (r->n == 0) {
    rc = hb_fail(err, HB_ERR_PARSE, "%s:%d: no samples after the header", path, x.header_line);
    goto done;
  }
  for (int j = 0; j < r->ns; j++)
    if (fleet_rec_num_missing(r, j) == r->n)
      warn(&x, "column %d (%s) has no sample in %ld rows; kept, all missing",
           FIRST_SENSOR_COL + j + 1, r->sensors[j].id, r->n);
  HB_TRY(check_sampling(&x, err));
done:
  free(x.cars);
  if (rc < 0) {
    fleet_rec_destroy(&r);
    return rc;
  }
  *out = r;
  return HB_OK;
}

/* ---- writing ------------------------------------------------------------------------- */

/* One value as the file holds it ("%.2f" of the file-unit value, NaN: empty), checked against
 * the range the reader accepts. */
static int write_cell(FILE *f, const char *path, long i, const char *name, const quantity *q,
                      double si, hb_error *err) {
  if (isnan(si)) {
    fputc(',', f); /* write errors: hb_out_commit */
    return HB_OK;
  }
  double v = si * q->per_si - q->offset, shown = rint(v * 100) / 100;
  if (!(shown >= q->lo && shown <= q->hi))
    return hb_fail(err, HB_ERR_VALUE,
                   "%s: sample %ld, %s: %g %s is outside the possible range "
                   "[%g, %g] %s",
                   path, i + 1, name, v, q->unit, q->lo, q->hi, q->unit);
  fprintf(f, ",%.2f", v);
  return HB_OK;
}

/* Time "%.0f" when integral, else "%.3f"; as written, after the time before. */
static int write_time(FILE *f, const char *path, long i, double t, double *prev, hb_error *err) {
  char buf[64];
  if (!isfinite(t))
    return hb_fail(err, HB_ERR_VALUE, "%s: sample %ld: time_s is %g, expected a finite number",
                   path, i + 1, t);
  snprintf(buf, sizeof buf, t == floor(t) ? "%.0f" : "%.3f", t);
  double shown = strtod(buf, NULL);
  if (i > 0 && !(shown > *prev))
    return hb_fail(err, HB_ERR_VALUE,
                   "%s: sample %ld: time_s %s is not after %.17g of the "
                   "sample before",
                   path, i + 1, buf, *prev);
  *prev = shown;
  fputs(buf, f);
  return HB_OK;
}

static void write_preamble(FILE *f, const fleet_rec *r) {
  for (int i = 0; i < r->nmeta; i++) fprintf(f, "# %s: %s\n", r->meta[i].key, r->meta[i].value);
  fputs("# cars: ", f);
  for (int k = 0; k < r->ncar; k++)
    fprintf(f, "%s%s=%s", k ? "," : "", r->car[k], fleet_car_type_name(r->car_type[k]));
  fputs("\ntime_s,speed_kmh,ambient_c", f);
  for (int j = 0; j < r->ns; j++) fprintf(f, ",%s", r->sensors[j].id);
  fputc('\n', f);
}

int fleet_rec_write(const char *path, const fleet_rec *r, hb_error *err) {
  hb_out o;
  HB_CALL(hb_out_open(&o, path, err));
  write_preamble(o.f, r);
  int rc = HB_OK;
  double prev = 0;
  for (long i = 0; i < r->n; i++) {
    HB_TRY(write_time(o.f, path, i, r->t_s[i], &prev, err));
    HB_TRY(write_cell(o.f, path, i, COLUMNS[COL_SPEED], &SPEED, r->speed_m_s[i], err));
    HB_TRY(write_cell(o.f, path, i, COLUMNS[COL_AMBIENT], &TEMP, r->ambient_k[i], err));
    for (int j = 0; j < r->ns; j++)
      HB_TRY(write_cell(o.f, path, i, r->sensors[j].id, &TEMP, r->temp_k[j][i], err));
    fputc('\n', o.f);
  }
done:
  if (rc < 0) {
    hb_out_abort(&o);
    return rc;
  }
  return hb_out_commit(&o, err);
}

/* ---- accessors ----------------------------------------------------------------------- */

long fleet_rec_num_samples(const fleet_rec *r) { return r->n; }
int fleet_rec_num_sensors(const fleet_rec *r) { return r->ns; }
const fleet_sensor *fleet_rec_sensor(const fleet_rec *r, int i) { return &r->sensors[i]; }
int fleet_rec_find_sensor(const fleet_rec *r, const char *id) {
  return find_sensor(r->sensors, r->ns, id);
}
int fleet_rec_num_cars(const fleet_rec *r) { return r->ncar; }
const char *fleet_rec_car(const fleet_rec *r, int i, fleet_car_type *type) {
  if (type) *type = r->car_type[i];
  return r->car[i];
}

const double *fleet_rec_time_s(const fleet_rec *r) { return r->t_s; }
const double *fleet_rec_speed_m_s(const fleet_rec *r) { return r->speed_m_s; }
const double *fleet_rec_ambient_k(const fleet_rec *r) { return r->ambient_k; }
const double *fleet_rec_temp_k(const fleet_rec *r, int sensor) { return r->temp_k[sensor]; }
double *fleet_rec_time_s_rw(fleet_rec *r) { return r->t_s; }
double *fleet_rec_speed_m_s_rw(fleet_rec *r) { return r->speed_m_s; }
double *fleet_rec_ambient_k_rw(fleet_rec *r) { return r->ambient_k; }
double *fleet_rec_temp_k_rw(fleet_rec *r, int sensor) { return r->temp_k[sensor]; }

long fleet_rec_num_missing(const fleet_rec *r, int sensor) {
  long m = 0;
  for (long i = 0; i < r->n; i++) m += isnan(r->temp_k[sensor][i]) != 0;
  return m;
}

int fleet_rec_num_empty_sensors(const fleet_rec *r) {
  int e = 0;
  for (int j = 0; j < r->ns; j++) e += fleet_rec_num_missing(r, j) == r->n;
  return e;
}

int fleet_rec_num_warnings(const fleet_rec *r) { return r->nwarn; }
