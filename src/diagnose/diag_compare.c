/* diagnose/compare — where recorded and simulated bearing temperatures of a train differ
 * (diagnose.h): per-sensor statistics, the residual by operating regime and against the
 * operating regressors, the peer contrasts, and the mismatches located in the train and in
 * time.
 *
 * Mismatch search (a greedy matching pursuit over groups of sensors). For every group g of
 * the train (a bearing, an axle, a bogie, a car, a car type, a side, the train) the member
 * mean of the residuals m_g(t) is fitted with an intercept and one effect beta z(t),
 * z(t) = x_k(t) 1[t >= tau], for each signature x_k (a step: 1; speed; speed squared) and
 * every onset tau. The least-squares reduction of the sum of squares, times the number of
 * members, ranks the (g, k, tau): an effect common to the members of G scores |G| E, E its
 * sum of squares; within one member alone it scores E, in a larger group K
 * |G|^2 / |K| E, so the group that holds exactly the affected sensors wins. Its p-value is
 * the effect's HAC p-value (diag_regress: AR prewhitening, Newey-West) times the number of
 * (group, signature) pairs searched (Bonferroni), conditional on the onset found. A mismatch
 * is reported when that p < alpha and its largest fitted effect is at least min_magnitude_k;
 * its effect is then taken out of its members' residuals and the search repeats. The onset
 * is known only to within its profile-likelihood 95 % set (sum of squares within 3.84 lrv of
 * the best, lrv the long-run variance of the fit's residual): wide where the effect would have
 * been zero (a speed effect during a night at standstill), start_min_s..start_max_s, start_s
 * their midpoint. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "diagnose/diagnose.h"

#define DAY_S 86400.0
#define ACC_RUN_M_S2 0.02   /* |dv/dt| below this is cruising (1-minute samples) */
#define STAND_M_S (0.5 / 3.6)
#define NSIG 3

static const char *const SCOPE_NAME[DIAG_NSCOPE] = {"bearing", "axle",  "bogie", "car",
                                                    "car_type", "side", "train"};
static const char *const REGIME_NAME[DIAG_NREGIME] = {
    "standstill",     "run-up",          "braking",         "cruise <100 km/h",
    "cruise 100-200 km/h", "cruise 200-250 km/h", "cruise 250-300 km/h", "cruise >=300 km/h",
    "night 22-06 h"};
static const char *const REGRESSOR_NAME[DIAG_NREGRESSOR] = {
    "speed_kmh", "speed_sq", "ambient_c", "accel_m_s2", "braking_w_per_kg", "time_of_day",
    "elapsed_days"};
static const char *const PEER_NAME[DIAG_NPEER] = {"axle partner", "bogie", "car",
                                                  "same position", "side"};
static const char *const SIG_NAME[NSIG] = {"step", "speed", "speed_sq"};

const char *diag_scope_name(diag_scope s) {
  return s >= 0 && s < DIAG_NSCOPE ? SCOPE_NAME[s] : NULL;
}
const char *diag_regime_name(int i) { return i >= 0 && i < DIAG_NREGIME ? REGIME_NAME[i] : NULL; }
const char *diag_regressor_name(int i) {
  return i >= 0 && i < DIAG_NREGRESSOR ? REGRESSOR_NAME[i] : NULL;
}
const char *diag_peer_name(int i) { return i >= 0 && i < DIAG_NPEER ? PEER_NAME[i] : NULL; }

void diag_compare_opts_default(diag_compare_opts *o) {
  *o = (diag_compare_opts){.alpha = 0.01,
                           .min_magnitude_k = 0.25,
                           .min_post_samples = 180,
                           .max_mismatches = DIAG_MAX_MISMATCH};
}

typedef struct group {
  diag_scope scope;
  char name[48];
  char same_as[160]; /* the other scopes with the same members */
  int n;
  int *mem; /* sensor indices */
} group;

struct diag_compare {
  long n, n_train;
  int nsens;
  diag_sensor_report *sens;
  int n_mis;
  diag_mismatch mis[DIAG_MAX_MISMATCH];
  double *resid; /* nsens x n, recorded - simulated */
  unsigned char *regime; /* DIAG_NREGIME x n masks */
  double *reg;           /* DIAG_NREGRESSOR x n */
  int ngroups;
  long tests;
};

/* ---- operating conditions -------------------------------------------------------------- */

static void conditions(diag_compare *c, const double *t, const double *v, const double *ta) {
  long n = c->n;
  for (long i = 0; i < n; i++) {
    long a = i > 0 ? i - 1 : i, b = i + 1 < n ? i + 1 : i;
    double acc = b > a ? (v[b] - v[a]) / (t[b] - t[a]) : 0;
    double kmh = v[i] * 3.6, h = fmod(t[i], DAY_S) / 3600;
    double *x = c->reg;
    x[0 * n + i] = kmh;
    x[1 * n + i] = (kmh / 100) * (kmh / 100);
    x[2 * n + i] = ta[i] - 273.15;
    x[3 * n + i] = acc;
    x[4 * n + i] = acc < 0 ? -acc * v[i] : 0;
    x[5 * n + i] = cos(2 * HB_PI * (h - 14) / 24); /* +1 at 14:00: sunshine, warmest air */
    x[6 * n + i] = (t[i] - t[0]) / DAY_S;
    unsigned char *m = c->regime;
    int stand = v[i] < STAND_M_S, cruise = !stand && fabs(acc) <= ACC_RUN_M_S2;
    m[0 * n + i] = (unsigned char)stand;
    m[1 * n + i] = (unsigned char)(!stand && acc > ACC_RUN_M_S2);
    m[2 * n + i] = (unsigned char)(!stand && acc < -ACC_RUN_M_S2);
    m[3 * n + i] = (unsigned char)(cruise && kmh < 100);
    m[4 * n + i] = (unsigned char)(cruise && kmh >= 100 && kmh < 200);
    m[5 * n + i] = (unsigned char)(cruise && kmh >= 200 && kmh < 250);
    m[6 * n + i] = (unsigned char)(cruise && kmh >= 250 && kmh < 300);
    m[7 * n + i] = (unsigned char)(cruise && kmh >= 300);
    m[8 * n + i] = (unsigned char)(h >= 22 || h < 6);
  }
}

/* ---- groups of the train ---------------------------------------------------------------- */

static int same_members(const group *a, const group *b) {
  if (a->n != b->n) return 0;
  for (int k = 0; k < a->n; k++)
    if (a->mem[k] != b->mem[k]) return 0;
  return 1;
}

/* Key of sensor s in scope sc (sensors with equal keys form a group). */
static void scope_key(const fleet_sensor *s, diag_scope sc, char *k, size_t n) {
  switch (sc) {
  case DIAG_SCOPE_BEARING: snprintf(k, n, "%s", s->id); break;
  case DIAG_SCOPE_AXLE: snprintf(k, n, "%s:%d", s->car, s->wheelset); break;
  case DIAG_SCOPE_BOGIE: snprintf(k, n, "%s bogie %d", s->car, (s->wheelset + 1) / 2); break;
  case DIAG_SCOPE_CAR: snprintf(k, n, "%s", s->car); break;
  case DIAG_SCOPE_CAR_TYPE: snprintf(k, n, "%s cars", fleet_car_type_name(s->type)); break;
  case DIAG_SCOPE_SIDE: snprintf(k, n, "bearing-%d side", s->bearing); break;
  default: snprintf(k, n, "train"); break;
  }
}

static void free_groups(group *g, int n) {
  for (int i = 0; i < n; i++) free(g[i].mem);
  free(g);
}

/* Every group of every scope, a member set kept once (at its most local scope). */
static int make_groups(const fleet_rec *rec, group **out, int *nout, hb_error *err) {
  int ns = fleet_rec_num_sensors(rec), cap = ns * DIAG_NSCOPE, ng = 0;
  group *g = hb_calloc((size_t)cap, sizeof *g, err);
  if (!g) return HB_ERR_MEM;
  for (int sc = 0; sc < DIAG_NSCOPE; sc++)
    for (int s = 0; s < ns; s++) {
      char key[48], k2[48];
      scope_key(fleet_rec_sensor(rec, s), (diag_scope)sc, key, sizeof key);
      int seen = 0;
      for (int q = 0; q < s && !seen; q++) {
        scope_key(fleet_rec_sensor(rec, q), (diag_scope)sc, k2, sizeof k2);
        seen = !strcmp(key, k2);
      }
      if (seen) continue;
      group *G = &g[ng];
      memset(G, 0, sizeof *G); /* the slot of a dropped duplicate is reused */
      G->scope = (diag_scope)sc;
      snprintf(G->name, sizeof G->name, "%s", key);
      if (!(G->mem = hb_calloc((size_t)ns, sizeof *G->mem, err))) {
        free_groups(g, ng);
        return HB_ERR_MEM;
      }
      for (int q = 0; q < ns; q++) {
        scope_key(fleet_rec_sensor(rec, q), (diag_scope)sc, k2, sizeof k2);
        if (!strcmp(key, k2)) G->mem[G->n++] = q;
      }
      int dup = -1;
      for (int q = 0; q < ng && dup < 0; q++)
        if (same_members(&g[q], G)) dup = q;
      if (dup >= 0) { /* kept at its most local scope, the others named */
        size_t l = strlen(g[dup].same_as);
        snprintf(g[dup].same_as + l, sizeof g[dup].same_as - l, "%s%s %s", l ? ", " : "",
                 SCOPE_NAME[sc], key);
        free(G->mem), G->mem = NULL;
      } else
        ng++;
    }
  *out = g, *nout = ng;
  return HB_OK;
}

/* ---- per-sensor statistics --------------------------------------------------------------- */

static void masked(const double *y, long n, long a, long b, double *out) {
  for (long i = 0; i < n; i++) out[i] = i >= a && i < b ? y[i] : NAN;
}

static int sensor_stats(diag_compare *c, int s, double *tmp, hb_error *err) {
  diag_sensor_report *R = &c->sens[s];
  const double *r = c->resid + (size_t)s * (size_t)c->n;
  long n = c->n;
  hb_error e2;
  R->ok_all = diag_summary_compute(r, n, &R->all, &e2) == HB_OK;
  masked(r, n, c->n_train, n, tmp);
  R->ok_held = c->n_train < n && diag_summary_compute(tmp, n, &R->held, &e2) == HB_OK;
  R->ok_lb = diag_ljung_box(r, n, 60, 0, &R->ljung_box, &e2) == HB_OK;
  R->ok_cp = diag_cumper_test(r, n, &R->cumper, &e2) == HB_OK;
  for (int k = 0; k < DIAG_NREGIME; k++)
    R->regime_ok[k] =
        diag_regime_test(r, c->regime + (size_t)k * (size_t)n, n, &R->regime[k], &e2) == HB_OK;
  for (int k = 0; k < DIAG_NREGRESSOR; k++)
    R->regressor_ok[k] =
        diag_slope_test(r, c->reg + (size_t)k * (size_t)n, n, &R->regressor[k], &e2) == HB_OK;
  (void)err;
  return HB_OK;
}

/* Mean over the members present at each sample (NaN when none is). */
static void member_mean(const diag_compare *c, const int *mem, int nm, const double *res,
                        double *out) {
  for (long i = 0; i < c->n; i++) {
    double sum = 0;
    int k = 0;
    for (int q = 0; q < nm; q++) {
      double v = res[(size_t)mem[q] * (size_t)c->n + i];
      if (isfinite(v)) sum += v, k++;
    }
    out[i] = k ? sum / k : NAN;
  }
}

/* Sensor s against its peers of kind `kind`: mean and bias test of r_s - peer mean. */
static int peer_contrast(diag_compare *c, const fleet_rec *rec, int s, int kind, double *pm,
                         double *d) {
  const fleet_sensor *a = fleet_rec_sensor(rec, s);
  int mem[FLEET_MAX_SENSORS], nm = 0;
  for (int q = 0; q < c->nsens; q++) {
    const fleet_sensor *b = fleet_rec_sensor(rec, q);
    if (q == s) continue;
    int same_car = !strcmp(a->car, b->car), in = 0;
    switch (kind) {
    case 0: in = same_car && a->wheelset == b->wheelset; break;
    case 1: in = same_car && (a->wheelset + 1) / 2 == (b->wheelset + 1) / 2; break;
    case 2: in = same_car; break;
    case 3: in = !same_car && a->wheelset == b->wheelset && a->bearing == b->bearing; break;
    default: in = a->bearing == b->bearing; break;
    }
    if (in) mem[nm++] = q;
  }
  diag_sensor_report *R = &c->sens[s];
  R->peer_n[kind] = nm;
  R->peer_diff_k[kind] = R->peer_p[kind] = NAN;
  if (!nm) return HB_OK;
  member_mean(c, mem, nm, c->resid, pm);
  const double *r = c->resid + (size_t)s * (size_t)c->n;
  for (long i = 0; i < c->n; i++) d[i] = r[i] - pm[i];
  diag_summary sm;
  hb_error e2;
  if (diag_summary_compute(d, c->n, &sm, &e2) == HB_OK)
    R->peer_diff_k[kind] = sm.bias, R->peer_p[kind] = sm.p_bias;
  return HB_OK;
}

/* ---- mismatch search ----------------------------------------------------------------------- */

typedef struct best {
  double score, red; /* score = red (the reduction of the sum of squares) x members */
  int g, sig;
  long tau, tau_lo, tau_hi; /* the best onset and the span of equally good ones */
} best;

static double sig_x(const diag_compare *c, int sig, long i) {
  double kmh = c->reg[i];
  return sig == 0 ? 1.0 : sig == 1 ? kmh / 300 : (kmh / 300) * (kmh / 300);
}

/* Reduction of the sum of squares of m by beta x 1[t >= tau] (with an intercept) at every
 * onset tau, from the last sample backwards; fn(tau, reduction) for each admissible tau
 * (>= min_post valid samples on either side). Sums over the valid samples only. */
typedef void (*onset_fn)(long tau, double red, void *user);
static void each_onset(const diag_compare *c, const double *m, int sig, long min_post, onset_fn fn,
                       void *user) {
  long n = c->n, N = 0;
  double M = 0;
  for (long i = 0; i < n; i++)
    if (isfinite(m[i])) N++, M += m[i];
  if (N < 2 * min_post) return;
  double sx = 0, sxx = 0, sxm = 0;
  long cnt = 0;
  for (long i = n - 1; i >= 0; i--) {
    if (!isfinite(m[i])) continue;
    double x = sig_x(c, sig, i);
    sx += x, sxx += x * x, sxm += x * m[i], cnt++;
    if (cnt < min_post || N - cnt < min_post) continue;
    double den = sxx - sx * sx / (double)N, num = sxm - sx * M / (double)N;
    if (den > 1e-12 * (double)N) fn(i, num * num / den, user);
  }
}

typedef struct onset_best {
  double top;
  long tau;
} onset_best;
static void keep_best(long tau, double red, void *user) {
  onset_best *b = user;
  if (red > b->top) b->top = red, b->tau = tau; /* scanning backwards: ties keep the later */
}

/* The best onset of signature sig for group g's series m, into b when it scores more. */
static void scan_onsets(const diag_compare *c, const double *m, int sig, long min_post,
                        double weight, int g, best *b) {
  onset_best o = {.top = -1, .tau = -1};
  each_onset(c, m, sig, min_post, keep_best, &o);
  if (o.tau >= 0 && weight * o.top > b->score)
    *b = (best){.score = weight * o.top, .red = o.top, .g = g, .sig = sig, .tau = o.tau,
                .tau_lo = o.tau, .tau_hi = o.tau};
}

/* The onsets whose fit is within `band` of the best: a profile-likelihood confidence set,
 * its first and last onset. */
typedef struct onset_span {
  double floor;
  long lo, hi;
} onset_span;
static void keep_span(long tau, double red, void *user) {
  onset_span *s = user;
  if (red < s->floor) return;
  if (s->hi < 0) s->hi = tau;
  s->lo = tau;
}

/* The regime where the mean residual after the onset is largest in size ("all" when every
 * regime with samples is within 25 % of the overall mean). */
static void mismatch_regime(const diag_compare *c, const double *m, long tau, diag_mismatch *mm) {
  double all = 0, bestv = 0;
  long na = 0;
  int bk = -1, spread = 0;
  double mean[DIAG_NREGIME];
  for (int k = 0; k < DIAG_NREGIME; k++) {
    double s = 0;
    long cnt = 0;
    for (long i = tau; i < c->n; i++)
      if (isfinite(m[i]) && c->regime[(size_t)k * (size_t)c->n + i]) s += m[i], cnt++;
    mean[k] = cnt >= 30 ? s / (double)cnt : NAN;
  }
  for (long i = tau; i < c->n; i++)
    if (isfinite(m[i])) all += m[i], na++;
  all = na ? all / (double)na : 0;
  for (int k = 0; k < DIAG_NREGIME; k++) {
    if (!isfinite(mean[k])) continue;
    if (fabs(mean[k] - all) > 0.25 * fabs(all)) spread = 1;
    if (bk < 0 || fabs(mean[k]) > fabs(bestv)) bk = k, bestv = mean[k];
  }
  snprintf(mm->regime, sizeof mm->regime, "%s", spread && bk >= 0 ? REGIME_NAME[bk] : "all");
}

/* The regressors the residual after the onset moves with (one at a time, p < alpha), in
 * order of p. */
static void mismatch_correlates(const diag_compare *c, const double *m, long tau, double alpha,
                                double *tmp, diag_mismatch *mm) {
  mm->n_corr = 0;
  masked(m, c->n, tau, c->n, tmp);
  for (int k = 0; k < DIAG_NREGRESSOR; k++) {
    diag_test t;
    hb_error e2;
    if (diag_slope_test(tmp, c->reg + (size_t)k * (size_t)c->n, c->n, &t, &e2) < 0) continue;
    if (!(t.p < alpha)) continue;
    int j = mm->n_corr++;
    while (j > 0 && mm->corr_p[j - 1] > t.p) {
      mm->corr[j] = mm->corr[j - 1], mm->corr_slope[j] = mm->corr_slope[j - 1];
      mm->corr_p[j] = mm->corr_p[j - 1], j--;
    }
    mm->corr[j] = k, mm->corr_slope[j] = t.estimate, mm->corr_p[j] = t.p;
  }
}

/* Fits the chosen effect, fills mm; 0 when it is not a mismatch. */
static int fit_effect(diag_compare *c, const group *G, const best *b, const double *t_s,
                      const diag_compare_opts *o, double *m, double *z, double *tmp,
                      diag_mismatch *mm) {
  long n = c->n;
  double xmax = 0;
  for (long i = 0; i < n; i++) {
    z[i] = i >= b->tau ? sig_x(c, b->sig, i) : 0;
    if (isfinite(m[i]) && i >= b->tau) xmax = fmax(xmax, z[i]);
  }
  diag_regression r;
  hb_error e2;
  if (diag_regress(m, z, n, 1, NULL, &r, &e2) < 0) return 0;
  memset(mm, 0, sizeof *mm);
  mm->scope = G->scope;
  snprintf(mm->group, sizeof mm->group, "%s", G->name);
  snprintf(mm->same_as, sizeof mm->same_as, "%s", G->same_as);
  mm->n_sensors = G->n < DIAG_MISMATCH_MAX_SENSORS ? G->n : DIAG_MISMATCH_MAX_SENSORS;
  for (int q = 0; q < mm->n_sensors; q++) mm->sensor[q] = G->mem[q];
  snprintf(mm->signature, sizeof mm->signature, "%s", SIG_NAME[b->sig]);
  mm->effect_coef_k = r.coef[1];
  mm->magnitude_k = r.coef[1] * xmax;
  mm->p_raw = r.p[1];
  mm->p_value = fmin(1, r.p[1] * (double)c->tests);
  mm->score = b->score;
  mm->start_min_s = t_s[b->tau_lo], mm->start_max_s = t_s[b->tau_hi];
  mm->start_s = 0.5 * (mm->start_min_s + mm->start_max_s);
  mm->end_s = t_s[n - 1];
  if (!(mm->p_value < o->alpha) || !(fabs(mm->magnitude_k) >= o->min_magnitude_k)) return 0;
  mismatch_regime(c, m, b->tau, mm);
  mismatch_correlates(c, m, b->tau, o->alpha, tmp, mm);
  /* the evidence: -log10 p of the unadjusted test (ties broken by the score) */
  mm->evidence = -log10(fmax(mm->p_raw, 1e-300));
  return 1;
}

/* The 95 % confidence set of the onset: every tau whose sum of squares exceeds the best's by
 * less than 3.84 lrv (chi-square, 1 dof), lrv the long-run variance of m about the best fit
 * (the noise's variance, scaled for its autocorrelation). z: scratch. */
static void onset_interval(const diag_compare *c, const double *m, best *b, long min_post,
                           double *z) {
  long n = c->n;
  double sz = 0, szz = 0, szm = 0, sm = 0;
  long N = 0;
  for (long i = 0; i < n; i++) {
    z[i] = i >= b->tau ? sig_x(c, b->sig, i) : 0;
    if (isfinite(m[i])) N++, sz += z[i], szz += z[i] * z[i], szm += z[i] * m[i], sm += m[i];
  }
  double beta = (szm - sz * sm / N) / (szz - sz * sz / N), alpha = (sm - beta * sz) / N;
  for (long i = 0; i < n; i++) z[i] = isfinite(m[i]) ? m[i] - alpha - beta * z[i] : NAN;
  diag_summary su;
  hb_error e2;
  double lrv = diag_summary_compute(z, n, &su, &e2) == HB_OK ? su.lrv : 0;
  onset_span sp = {.floor = b->red - 3.84 * lrv, .lo = -1, .hi = -1};
  each_onset(c, m, b->sig, min_post, keep_span, &sp);
  if (sp.lo >= 0) b->tau_lo = sp.lo, b->tau_hi = sp.hi;
}

static int search_mismatches(diag_compare *c, const fleet_rec *rec, const double *t_s,
                             const diag_compare_opts *o, hb_error *err) {
  group *g = NULL;
  int ng = 0;
  HB_CALL(make_groups(rec, &g, &ng, err));
  long n = c->n;
  size_t nn = (size_t)n;
  double *work = hb_calloc((size_t)c->nsens * nn, sizeof *work, err);
  double *m = hb_calloc(nn, sizeof *m, err), *z = hb_calloc(nn, sizeof *z, err);
  double *tmp = hb_calloc(nn, sizeof *tmp, err);
  int rc = work && m && z && tmp ? HB_OK : HB_ERR_MEM;
  c->ngroups = ng, c->tests = (long)ng * NSIG;
  if (rc == HB_OK) memcpy(work, c->resid, (size_t)c->nsens * nn * sizeof *work);
  while (rc == HB_OK && c->n_mis < o->max_mismatches) {
    best b = {.score = 0, .g = -1};
    for (int q = 0; q < ng; q++) {
      member_mean(c, g[q].mem, g[q].n, work, m);
      for (int k = 0; k < NSIG; k++) scan_onsets(c, m, k, o->min_post_samples, g[q].n, q, &b);
    }
    if (b.g < 0) break;
    member_mean(c, g[b.g].mem, g[b.g].n, work, m);
    onset_interval(c, m, &b, o->min_post_samples, z);
    diag_mismatch *mm = &c->mis[c->n_mis];
    if (!fit_effect(c, &g[b.g], &b, t_s, o, m, z, tmp, mm)) break;
    c->n_mis++;
    for (int q = 0; q < g[b.g].n; q++) {
      double *w = work + (size_t)g[b.g].mem[q] * nn;
      for (long i = 0; i < n; i++) w[i] -= mm->effect_coef_k * z[i];
    }
  }
  /* ranked by evidence */
  for (int a = 1; a < c->n_mis; a++)
    for (int j = a; j > 0 && c->mis[j].evidence > c->mis[j - 1].evidence; j--) {
      diag_mismatch t = c->mis[j];
      c->mis[j] = c->mis[j - 1], c->mis[j - 1] = t;
    }
  free(work), free(m), free(z), free(tmp);
  free_groups(g, ng);
  return rc;
}

/* ---- the whole analysis ------------------------------------------------------------------- */

void diag_compare_destroy(diag_compare **c) {
  if (!c || !*c) return;
  free((*c)->sens), free((*c)->resid), free((*c)->regime), free((*c)->reg), free(*c);
  *c = NULL;
}

int diag_compare_run(const diag_compare_input *in, const diag_compare_opts *opts,
                     diag_compare **out, hb_error *err) {
  *out = NULL;
  diag_compare_opts o;
  if (opts)
    o = *opts;
  else
    diag_compare_opts_default(&o);
  if (o.max_mismatches > DIAG_MAX_MISMATCH) o.max_mismatches = DIAG_MAX_MISMATCH;
  const fleet_rec *rec = in->rec;
  long n = fleet_rec_num_samples(rec);
  if (n < 2 * o.min_post_samples || !in->sim_k || !in->speed_m_s || !in->ambient_k)
    return hb_fail(err, HB_ERR_VALUE,
                   "compare: %ld samples, expected at least %ld (twice the shortest effect)", n,
                   (long)(2 * o.min_post_samples));
  diag_compare *c = hb_calloc(1, sizeof *c, err);
  if (!c) return HB_ERR_MEM;
  c->n = n, c->n_train = in->n_train, c->nsens = fleet_rec_num_sensors(rec);
  size_t nn = (size_t)n;
  c->sens = hb_calloc((size_t)c->nsens, sizeof *c->sens, err);
  c->resid = hb_calloc((size_t)c->nsens * nn, sizeof *c->resid, err);
  c->regime = hb_calloc(DIAG_NREGIME * nn, 1, err);
  c->reg = hb_calloc(DIAG_NREGRESSOR * nn, sizeof *c->reg, err);
  double *tmp = hb_calloc(nn, sizeof *tmp, err), *tmp2 = hb_calloc(nn, sizeof *tmp2, err);
  int rc = c->sens && c->resid && c->regime && c->reg && tmp && tmp2 ? HB_OK : HB_ERR_MEM;
  const double *t_s = fleet_rec_time_s(rec);
  if (rc == HB_OK) {
    conditions(c, t_s, in->speed_m_s, in->ambient_k);
    for (int s = 0; s < c->nsens; s++) {
      const double *r = fleet_rec_temp_k(rec, s), *y = in->sim_k[s];
      double *e = c->resid + (size_t)s * nn;
      for (long i = 0; i < n; i++) e[i] = isfinite(r[i]) && isfinite(y[i]) ? r[i] - y[i] : NAN;
    }
  }
  for (int s = 0; rc == HB_OK && s < c->nsens; s++) {
    rc = sensor_stats(c, s, tmp, err);
    for (int k = 0; rc == HB_OK && k < DIAG_NPEER; k++) rc = peer_contrast(c, rec, s, k, tmp, tmp2);
  }
  if (rc == HB_OK) rc = search_mismatches(c, rec, t_s, &o, err);
  free(tmp), free(tmp2);
  if (rc < 0) {
    diag_compare_destroy(&c);
    return rc;
  }
  *out = c;
  return HB_OK;
}

int diag_compare_num_mismatches(const diag_compare *c) { return c->n_mis; }
const diag_mismatch *diag_compare_mismatch(const diag_compare *c, int i) {
  return i >= 0 && i < c->n_mis ? &c->mis[i] : NULL;
}
const diag_sensor_report *diag_compare_sensor(const diag_compare *c, int s) {
  return s >= 0 && s < c->nsens ? &c->sens[s] : NULL;
}
const double *diag_compare_residual_k(const diag_compare *c, int s) {
  return s >= 0 && s < c->nsens ? c->resid + (size_t)s * (size_t)c->n : NULL;
}
const unsigned char *diag_compare_regime_mask(const diag_compare *c, int k) {
  return k >= 0 && k < DIAG_NREGIME ? c->regime + (size_t)k * (size_t)c->n : NULL;
}
long diag_compare_num_tests(const diag_compare *c) { return c->tests; }
int diag_compare_num_groups(const diag_compare *c) { return c->ngroups; }
