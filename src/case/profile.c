/* case/profile — operating profiles: CSV time_s,speed_kmh,ambient_c, linear in between. */
#include <gsl/gsl_errno.h>
#include <math.h>
#include <gsl/gsl_interp.h>
#include <stdlib.h>
#include <string.h>

#include "case/case.h"

enum { COL_T, COL_V, COL_A, NCOL };
static const char *const COLUMNS[NCOL] = {"time_s", "speed_kmh", "ambient_c"};

struct case_profile {
  int n, cap;
  double *t_s, *speed_m_s, *ambient_k;
  int col[NCOL]; /* file column of each quantity */
  int ncols;
  const char *path;
  gsl_interp *iv, *ia;
  gsl_interp_accel *acc;
};

static int read_header(case_profile *p, int ncols, const char *const *f, hb_error *err) {
  p->ncols = ncols;
  for (int i = 1; i < ncols; i++)
    for (int j = 0; j < i; j++)
      if (!strcmp(f[i], f[j]))
        return hb_fail(err, HB_ERR_PARSE, "%s:1: column '%s' given twice (columns %d and %d)",
                       p->path, f[i], j + 1, i + 1);
  for (int k = 0; k < NCOL; k++) {
    p->col[k] = -1;
    for (int i = 0; i < ncols; i++)
      if (!strcmp(f[i], COLUMNS[k])) p->col[k] = i;
    if (p->col[k] < 0)
      return hb_fail(err, HB_ERR_PARSE,
                     "%s:1: no column '%s' (expected the header time_s,speed_kmh,ambient_c)",
                     p->path, COLUMNS[k]);
  }
  return HB_OK;
}

static int read_value(const case_profile *p, int line, const char *const *f, int k, double lo,
                      double hi, double *v, hb_error *err) {
  const char *s = f[p->col[k]];
  if (hb_parse_double(s, v) < 0 || *v < lo || *v > hi)
    return hb_fail(err, HB_ERR_PARSE, "%s:%d: column %s: expected a number in [%g, %g], got '%s'",
                   p->path, line, COLUMNS[k], lo, hi, s);
  return HB_OK;
}

static int on_row(int line, int ncols, const char *const *f, void *user, hb_error *err) {
  case_profile *p = user;
  if (line == 1) return read_header(p, ncols, f, err);
  if (ncols != p->ncols)
    return hb_fail(err, HB_ERR_PARSE, "%s:%d: %d columns, the header has %d", p->path, line,
                   ncols, p->ncols);
  double t, v, a;
  HB_CALL(read_value(p, line, f, COL_T, 0, 1e9, &t, err));
  HB_CALL(read_value(p, line, f, COL_V, 0, 600, &v, err));
  HB_CALL(read_value(p, line, f, COL_A, -60, 60, &a, err));
  if (p->n > 0 && !(t > p->t_s[p->n - 1]))
    return hb_fail(err, HB_ERR_PARSE, "%s:%d: time_s = %g must be greater than the row before (%g)",
                   p->path, line, t, p->t_s[p->n - 1]);
  if (p->n == p->cap) {
    int cap = p->cap ? 2 * p->cap : 64;
    double *q[3] = {hb_realloc(p->t_s, (size_t)cap, sizeof(double), err), NULL, NULL};
    if (!q[0]) return HB_ERR_MEM;
    p->t_s = q[0];
    if (!(q[1] = hb_realloc(p->speed_m_s, (size_t)cap, sizeof(double), err))) return HB_ERR_MEM;
    p->speed_m_s = q[1];
    if (!(q[2] = hb_realloc(p->ambient_k, (size_t)cap, sizeof(double), err))) return HB_ERR_MEM;
    p->ambient_k = q[2];
    p->cap = cap;
  }
  p->t_s[p->n] = t;
  p->speed_m_s[p->n] = v / 3.6;
  p->ambient_k[p->n] = a + HB_KELVIN_OFFSET;
  p->n++;
  return HB_OK;
}

static int build_interp(case_profile *p, hb_error *err) {
  p->acc = gsl_interp_accel_alloc();
  p->iv = gsl_interp_alloc(gsl_interp_linear, (size_t)p->n);
  p->ia = gsl_interp_alloc(gsl_interp_linear, (size_t)p->n);
  if (!p->acc || !p->iv || !p->ia) return hb_fail(err, HB_ERR_MEM, "%s: out of memory", p->path);
  if (gsl_interp_init(p->iv, p->t_s, p->speed_m_s, (size_t)p->n) ||
      gsl_interp_init(p->ia, p->t_s, p->ambient_k, (size_t)p->n))
    return hb_fail(err, HB_ERR_NUMERIC, "%s: cannot interpolate the profile", p->path);
  return HB_OK;
}

int case_profile_read(const char *path, case_profile **out, hb_error *err) {
  *out = NULL;
  case_profile *p = hb_calloc(1, sizeof *p, err);
  if (!p) return HB_ERR_MEM;
  p->path = path;
  int rc = hb_csv_read(path, 16, on_row, p, err);
  if (rc == HB_OK && p->n < 2)
    rc = hb_fail(err, HB_ERR_PARSE, "%s: %d data rows, at least 2 needed", path, p->n);
  if (rc == HB_OK && p->t_s[0] != 0)
    rc = hb_fail(err, HB_ERR_PARSE, "%s:2: the first time_s must be 0, got %g", path, p->t_s[0]);
  if (rc == HB_OK) rc = build_interp(p, err);
  p->path = NULL; /* not kept beyond the read */
  if (rc < 0) {
    case_profile_destroy(&p);
    return rc;
  }
  *out = p;
  return HB_OK;
}

int case_profile_create(int n, const double *t_s, const double *speed_m_s,
                        const double *ambient_k, case_profile **out, hb_error *err) {
  *out = NULL;
  if (n < 2) return hb_fail(err, HB_ERR_VALUE, "profile: %d points, at least 2 needed", n);
  for (int i = 0; i < n; i++)
    if (!isfinite(t_s[i]) || !(speed_m_s[i] >= 0) || !(ambient_k[i] > 0) ||
        (i == 0 ? t_s[0] != 0 : !(t_s[i] > t_s[i - 1])))
      return hb_fail(err, HB_ERR_VALUE, "profile: point %d (t %g s, speed %g m/s, ambient %g K): "
                     "times from 0 strictly increasing, speed >= 0, ambient > 0 K expected",
                     i, t_s[i], speed_m_s[i], ambient_k[i]);
  case_profile *p = hb_calloc(1, sizeof *p, err);
  if (!p) return HB_ERR_MEM;
  p->n = p->cap = n;
  p->t_s = hb_calloc((size_t)n, sizeof *p->t_s, err);
  p->speed_m_s = hb_calloc((size_t)n, sizeof *p->speed_m_s, err);
  p->ambient_k = hb_calloc((size_t)n, sizeof *p->ambient_k, err);
  int rc = p->t_s && p->speed_m_s && p->ambient_k ? HB_OK : HB_ERR_MEM;
  if (rc == HB_OK) {
    memcpy(p->t_s, t_s, (size_t)n * sizeof *t_s);
    memcpy(p->speed_m_s, speed_m_s, (size_t)n * sizeof *t_s);
    memcpy(p->ambient_k, ambient_k, (size_t)n * sizeof *t_s);
    p->path = "profile";
    rc = build_interp(p, err);
    p->path = NULL;
  }
  if (rc < 0) {
    case_profile_destroy(&p);
    return rc;
  }
  *out = p;
  return HB_OK;
}

void case_profile_destroy(case_profile **p) {
  if (!p || !*p) return;
  case_profile *q = *p;
  if (q->iv) gsl_interp_free(q->iv);
  if (q->ia) gsl_interp_free(q->ia);
  if (q->acc) gsl_interp_accel_free(q->acc);
  free(q->t_s), free(q->speed_m_s), free(q->ambient_k);
  free(q);
  *p = NULL;
}

double case_profile_duration_s(const case_profile *p) { return p->t_s[p->n - 1]; }

int case_profile_num_points(const case_profile *p) { return p->n; }

void case_profile_point(const case_profile *p, int i, double *t_s, double *speed_m_s,
                        double *ambient_k) {
  *t_s = p->t_s[i], *speed_m_s = p->speed_m_s[i], *ambient_k = p->ambient_k[i];
}

void case_profile_at(const case_profile *p, double t_s, double *speed_m_s, double *ambient_k) {
  double t = t_s < 0 ? 0 : (t_s > p->t_s[p->n - 1] ? p->t_s[p->n - 1] : t_s);
  *speed_m_s = gsl_interp_eval(p->iv, p->t_s, p->speed_m_s, t, p->acc);
  *ambient_k = gsl_interp_eval(p->ia, p->t_s, p->ambient_k, t, p->acc);
}
