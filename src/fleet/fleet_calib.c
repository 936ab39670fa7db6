/* fleet/calib — the base model's uncertain parameters fitted to a recording (fleet.h).
 *
 * Per car type c, with its sensors s = 1..n on the recording's training part (its first days):
 *
 *   T_s(t) = F_c(t; eta_c, f_c) + d_s S_c(t) + d_s^2 / 2 S2_c(t) + o_s,
 *
 * F_c the type's simulated sensor (fleet_train_simulate_class: per model class, so that on a
 * motor car with a drive bearing 1 and bearing 2 each have their own F_c, S_c, S2_c) with the
 * outside films' installation factor eta_c and the friction scale f_c, d_s = ln of bearing s's own
 * friction factor, S_c and S2_c = dF_c / d ln f and d2F_c / d(ln f)^2 at the pass's reference point
 * (three-point differences, steps 0.02 in ln f), o_s the sensor's mounting offset. The
 * second-order term is needed: the friction rises with temperature where the films thin
 * (SKF's boundary share phi_bl grows as the viscosity falls), so the response is convex. On
 * the coarse default case's service day (sensor up to 130 C), a bearing 3.5 % below its type
 * is 0.76 K off the linear term and 0.04 K off the quadratic (+4.7 %: 0.60 and 0.14 K).
 * Parameters x = (ln eta_c, ln f_c, d_1..d_n, o_1..o_n) minimise
 *
 *   sum_s,t w^2 (T_s(t) - R_s(t))^2 + sum_s (d_s / sd_f)^2 + (o_s / sd_o)^2
 *
 * (GSL multifit_nlinear, Levenberg-Marquardt trust region): a penalised fit, the bearings'
 * parameters as random effects with the normal priors N(0, sd_f^2), N(0, sd_o^2) of a fleet's
 * scatter, so that normal scatter is absorbed while the type's parameters are fitted to the
 * data. The data see a bearing's friction only as the product f e^(d_s): f and the mean of
 * the d_s are one direction (correlation -0.999), on which only the prior acts, and its
 * minimum there is at mean d_s = 0 (ln f the mean of the bearings' ln products). The
 * finite-difference column of f and the fixed S are not exactly that direction's, and the
 * fit stopped up to 2 % along it (f 1.018 and every d_s -0.02 for bearings of mean 1.005),
 * moving the film factor with it. A row SUM_ROW_WEIGHT sum_s d_s therefore holds the
 * bearings' mean at 0, and f's variance is that of the bearings' mean product from the data
 * plus sd_f^2 / n (the type's scale as the mean of its population, of which n bearings were
 * drawn). The data weight w = 1 / (sigma sqrt((1 + phi) / (1 - phi))) counts minute samples
 * at their effective number: sigma and the lag-1 correlation phi of the residuals come from a
 * first pass at w = 1 / 0.3 K (then the prior barely acts), the second pass refits with them
 * and gives the covariance (J'J)^-1 of x, its standard errors and correlations. The
 * Jacobian's columns for eta and f are forward differences of simulations (step 0.02 in the
 * logarithm); the model's value at each x is one simulation of the training part.
 * Sources: docs/references.md. */
#include <gsl/gsl_blas.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_multifit_nlinear.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fleet/fleet.h"
#include "heat/heat.h"

#define NTYPE 2
#define FD_STEP 0.02   /* step in ln eta, ln f for the Jacobian's simulated columns */
#define SIGMA0_K 0.3   /* first-pass residual scale, K: assumed (seed 000 §4 samples once a minute but prints no sensor accuracy) */
#define PHI_MAX 0.99   /* cap of the residual lag-1 correlation in the weight */
#define CONV_STEP 1e-3 /* convergence: a step in ln eta and ln f below this */
#define NCACHE 8       /* simulations kept per type (the fit revisits points) */
#define DAY_S 86400.0
#define SUM_ROW_WEIGHT 1e3 /* the sum-to-zero row of the bearings' d_s, times 1 / sd_f */

struct fleet_calib {
  int nsens;
  long n, n_train;
  double t_split_s;
  fleet_calib_type type[NTYPE];
  fleet_calib_sensor *sens;
  double *sim_k; /* nsens x n, fitted, every sample */
  int np[NTYPE];
  double *corr[NTYPE]; /* np x np */
  char (*pname[NTYPE])[48];
};

fleet_calib_opts fleet_calib_opts_default(void) {
  return (fleet_calib_opts){.train_days = 0,
                            .friction_prior_sd = 0.03,
                            .offset_prior_sd_k = 0.5,
                            .max_iter = 25,
                            .log = NULL};
}

/* ---- one type's fit -------------------------------------------------------------------- */

typedef struct sim_entry {
  double leta, lf; /* ln eta, ln f */
  double *F;       /* n_train per class, class k at k n_train */
  int used;
} sim_entry;

typedef struct fit_ctx {
  fleet_train *t;
  fleet_car_type ty;
  long n;          /* training samples */
  int ns;          /* sensors of the type */
  const int *sidx; /* their indices in the recording */
  int ncls;        /* the type's model classes (fleet_class) */
  fleet_class cls[FLEET_NCLASS];
  int *scls;          /* each sensor's class, 0..ncls-1 */
  const double **rec; /* recorded K, per sensor */
  long nrow;          /* data rows: valid (sensor, sample) pairs */
  int *row_s;         /* sensor (0..ns-1) of each row */
  long *row_t;        /* sample of each row */
  double w;           /* data weight, 1/K */
  double sd_f, sd_o;  /* priors */
  double *S, *S2;     /* dF/d ln f, d2F/d(ln f)^2 at the pass's reference, n per class */
  sim_entry cache[NCACHE];
  int clock;
  long sims;
  int failed;
  hb_error *err;
} fit_ctx;

/* A bearing's friction factor d = ln f_s on its type's series: d S + d^2 / 2 S2. */
static double bearing_term(double d, double S, double S2) { return d * S + 0.5 * d * d * S2; }

/* Residual rows: the data rows, a prior row per bearing factor and offset, the sum row. */
static size_t n_residuals(long nrow, int ns) { return (size_t)(nrow + 2 * ns + 1); }

static double clampd(double x, double lo, double hi) { return x < lo ? lo : x > hi ? hi : x; }

/* eta and f within the bounds of run_case_set_calibration (heat.h). */
static void bounded(double leta, double lf, double *eta, double *f) {
  *eta = clampd(exp(leta), HEAT_INSTALLATION_MIN, HEAT_INSTALLATION_MAX);
  *f = clampd(exp(lf), HEAT_FRICTION_SCALE_MIN, HEAT_FRICTION_SCALE_MAX);
}

/* The difference steps in ln eta and ln f at (eta, f): forward, backward at an upper bound
 * (he may be NULL). */
static void fd_steps(double eta, double f, double *he, double *hf) {
  if (he) *he = exp(log(eta) + FD_STEP) <= HEAT_INSTALLATION_MAX ? FD_STEP : -FD_STEP;
  *hf = exp(log(f) + FD_STEP) <= HEAT_FRICTION_SCALE_MAX ? FD_STEP : -FD_STEP;
}

/* The cache entry holding F at (ln eta, ln f) after bounding, NULL if none. */
static sim_entry *cached(fit_ctx *c, double leta, double lf) {
  double eta, f;
  bounded(leta, lf, &eta, &f);
  for (int k = 0; k < NCACHE; k++)
    if (c->cache[k].F && c->cache[k].leta == log(eta) && c->cache[k].lf == log(f))
      return &c->cache[k];
  return NULL;
}

/* The least recently used entry other than keep (may be NULL), invalidated for a new F. */
static sim_entry *claim(fit_ctx *c, const sim_entry *keep) {
  sim_entry *e = NULL;
  for (int k = 0; k < NCACHE; k++)
    if (&c->cache[k] != keep && (!e || c->cache[k].used < e->used)) e = &c->cache[k];
  if (!e->F && !(e->F = hb_calloc((size_t)(c->n * c->ncls), sizeof(double), c->err))) return NULL;
  e->used = 0, e->leta = e->lf = NAN;
  return e;
}

/* F of every class of the type over the first n samples at a calibration, on worker w: class
 * k's at F + k n. */
static int simulate_classes(const fit_ctx *c, int w, double eta, double f, long n, double *F,
                            hb_error *err) {
  for (int k = 0; k < c->ncls; k++)
    HB_CALL(fleet_train_simulate_class_at(c->t, w, c->cls[k], eta, f, n, F + k * n, err));
  return HB_OK;
}

/* F at (ln eta, ln f), from the cache or simulated. */
static const double *sim_at(fit_ctx *c, double leta, double lf) {
  sim_entry *e = cached(c, leta, lf);
  if (e) {
    e->used = ++c->clock;
    return e->F;
  }
  double eta, f;
  bounded(leta, lf, &eta, &f);
  if (!(e = claim(c, NULL)) || fleet_train_set_type_calibration(c->t, c->ty, eta, f, c->err) < 0 ||
      simulate_classes(c, 0, eta, f, c->n, e->F, c->err) < 0)
    return NULL;
  e->leta = log(eta), e->lf = log(f), e->used = ++c->clock;
  c->sims++;
  return e->F;
}

typedef struct pair_job {
  fit_ctx *c;
  int w;
  sim_entry *e;
  double eta, f;
  int rc;
  hb_error err;
} pair_job;

static void *pair_thread(void *arg) {
  pair_job *j = arg;
  j->rc = simulate_classes(j->c, j->w, j->eta, j->f, j->c->n, j->e->F, &j->err);
  return NULL;
}

/* The Jacobian's two simulated columns, F at (le1, lf1) and (le2, lf2): when neither is
 * cached and the train has a second worker, the two side by side (the same simulations as
 * one after the other: each at its own calibration on its own run_case). */
static int sim_pair(fit_ctx *c, const sim_entry *keep, double le1, double lf1, double le2,
                    double lf2, const double **F1, const double **F2) {
  if (fleet_train_num_workers(c->t) < 2 || cached(c, le1, lf1) || cached(c, le2, lf2)) {
    *F1 = sim_at(c, le1, lf1);
    *F2 = *F1 ? sim_at(c, le2, lf2) : NULL;
    return *F1 && *F2 ? HB_OK : HB_ERR_NUMERIC;
  }
  sim_entry *a = claim(c, keep);
  sim_entry *b = a ? claim(c, a) : NULL;
  if (!a || !b) return HB_ERR_MEM;
  pair_job ja = {.c = c, .w = 0, .e = a}, jb = {.c = c, .w = 1, .e = b};
  bounded(le1, lf1, &ja.eta, &ja.f);
  bounded(le2, lf2, &jb.eta, &jb.f);
  hb_run_pair(pair_thread, &ja, &jb);
  if (ja.rc < 0 || jb.rc < 0) {
    *c->err = ja.rc < 0 ? ja.err : jb.err;
    return ja.rc < 0 ? ja.rc : jb.rc;
  }
  a->leta = log(ja.eta), a->lf = log(ja.f), a->used = ++c->clock;
  b->leta = log(jb.eta), b->lf = log(jb.f), b->used = ++c->clock;
  c->sims += 2;
  *F1 = a->F, *F2 = b->F;
  return HB_OK;
}

/* x = (ln eta, ln f, d_1..d_ns, o_1..o_ns) */
static int fit_f(const gsl_vector *x, void *user, gsl_vector *fv) {
  fit_ctx *c = user;
  const double *F = sim_at(c, gsl_vector_get(x, 0), gsl_vector_get(x, 1));
  if (!F) {
    c->failed = 1;
    return GSL_EBADFUNC;
  }
  for (long r = 0; r < c->nrow; r++) {
    int s = c->row_s[r];
    long i = c->row_t[r];
    long j = c->scls[s] * c->n + i;
    double d = gsl_vector_get(x, 2 + s);
    double m = F[j] + bearing_term(d, c->S[j], c->S2[j]) + gsl_vector_get(x, 2 + c->ns + s);
    double v = c->w * (m - c->rec[s][i]);
    gsl_vector_set(fv, (size_t)r, isfinite(v) ? v : 0);
  }
  double dsum = 0;
  for (int s = 0; s < c->ns; s++) {
    gsl_vector_set(fv, (size_t)(c->nrow + s), gsl_vector_get(x, 2 + s) / c->sd_f);
    gsl_vector_set(fv, (size_t)(c->nrow + c->ns + s), gsl_vector_get(x, 2 + c->ns + s) / c->sd_o);
    dsum += gsl_vector_get(x, 2 + s);
  }
  gsl_vector_set(fv, (size_t)(c->nrow + 2 * c->ns), dsum * SUM_ROW_WEIGHT / c->sd_f);
  return GSL_SUCCESS;
}

static int fit_df(const gsl_vector *x, void *user, gsl_matrix *J) {
  fit_ctx *c = user;
  double le = gsl_vector_get(x, 0), lf = gsl_vector_get(x, 1);
  const double *F = sim_at(c, le, lf);
  double eta, f, he, hf;
  bounded(le, lf, &eta, &f);
  fd_steps(eta, f, &he, &hf);
  /* LRU cache of NCACHE > 3 entries: the three stay valid while fetched in turn */
  const double *Fe = NULL, *Ff = NULL;
  if (F) sim_pair(c, cached(c, le, lf), log(eta) + he, log(f), log(eta), log(f) + hf, &Fe, &Ff);
  if (!F || !Fe || !Ff) {
    c->failed = 1;
    return GSL_EBADFUNC;
  }
  gsl_matrix_set_zero(J);
  for (long r = 0; r < c->nrow; r++) {
    int s = c->row_s[r];
    long i = c->scls[s] * c->n + c->row_t[r];
    gsl_matrix_set(J, (size_t)r, 0, c->w * (Fe[i] - F[i]) / he);
    gsl_matrix_set(J, (size_t)r, 1, c->w * (Ff[i] - F[i]) / hf);
    gsl_matrix_set(J, (size_t)r, (size_t)(2 + s),
                   c->w * (c->S[i] + gsl_vector_get(x, 2 + s) * c->S2[i]));
    gsl_matrix_set(J, (size_t)r, (size_t)(2 + c->ns + s), c->w);
  }
  for (int s = 0; s < c->ns; s++) {
    gsl_matrix_set(J, (size_t)(c->nrow + s), (size_t)(2 + s), 1 / c->sd_f);
    gsl_matrix_set(J, (size_t)(c->nrow + c->ns + s), (size_t)(2 + c->ns + s), 1 / c->sd_o);
    gsl_matrix_set(J, (size_t)(c->nrow + 2 * c->ns), (size_t)(2 + s), SUM_ROW_WEIGHT / c->sd_f);
  }
  return GSL_SUCCESS;
}

/* The two further points in ln f for the three-point differences at f: -h and +h, or one
 * side at a bound. */
static void sens_steps(double f, double *a, double *b) {
  int up = exp(log(f) + FD_STEP) <= HEAT_FRICTION_SCALE_MAX;
  int down = exp(log(f) - FD_STEP) >= HEAT_FRICTION_SCALE_MIN;
  *a = up ? FD_STEP : -FD_STEP;
  *b = up && down ? -FD_STEP : 2 * *a;
}

/* S and S2, F's first and second derivatives at 0 from its values at 0, a and b (Lagrange's
 * three-point formulas; a = -b: the central differences). */
static void derivs3(const double *F0, const double *Fa, const double *Fb, double a, double b,
                    long n, double *S, double *S2) {
  for (long i = 0; i < n; i++) {
    S[i] = -(a + b) / (a * b) * F0[i] + b / (a * (b - a)) * Fa[i] - a / (b * (b - a)) * Fb[i];
    S2[i] = 2 * (F0[i] / (a * b) + Fa[i] / (a * (a - b)) + Fb[i] / (b * (b - a)));
  }
}

/* S and S2 at x's (eta, f). */
static int set_sensitivity(fit_ctx *c, const gsl_vector *x) {
  double eta, f, a, b;
  bounded(gsl_vector_get(x, 0), gsl_vector_get(x, 1), &eta, &f);
  sens_steps(f, &a, &b);
  const double *F = sim_at(c, log(eta), log(f)); /* all three stay valid (LRU, NCACHE > 3) */
  const double *Fa = F ? sim_at(c, log(eta), log(f) + a) : NULL;
  const double *Fb = Fa ? sim_at(c, log(eta), log(f) + b) : NULL;
  if (!Fb) return c->err->code;
  derivs3(F, Fa, Fb, a, b, c->n * c->ncls, c->S, c->S2);
  return HB_OK;
}

/* Residual scale and lag-1 correlation of the data rows at x (pooled over sensors). */
static void residual_stats(fit_ctx *c, const gsl_vector *fv, double *sigma, double *phi) {
  double ss = 0, sp = 0, sq = 0;
  long n = 0;
  for (long r = 0; r < c->nrow; r++) {
    double e = gsl_vector_get(fv, (size_t)r) / c->w;
    ss += e * e, n++;
    if (r > 0 && c->row_s[r - 1] == c->row_s[r] && c->row_t[r - 1] == c->row_t[r] - 1) {
      double e0 = gsl_vector_get(fv, (size_t)(r - 1)) / c->w;
      sp += e * e0, sq += e0 * e0;
    }
  }
  *sigma = n > 1 ? sqrt(ss / (double)(n - 1)) : SIGMA0_K;
  *phi = sq > 0 ? clampd(sp / sq, 0, PHI_MAX) : 0;
}

static int run_pass(fit_ctx *c, gsl_vector *x, int max_iter, int *iters, int *status,
                    gsl_matrix *covar, gsl_vector *fres) {
  size_t p = x->size, N = n_residuals(c->nrow, c->ns);
  gsl_multifit_nlinear_fdf fdf = {
      .f = fit_f, .df = fit_df, .fvv = NULL, .n = N, .p = p, .params = c};
  gsl_multifit_nlinear_parameters par = gsl_multifit_nlinear_default_parameters();
  gsl_multifit_nlinear_workspace *w =
      gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &par, N, p);
  if (!w) return hb_fail(c->err, HB_ERR_MEM, "calibration: no memory for %zu x %zu", N, p);
  int st = gsl_multifit_nlinear_init(x, &fdf, w), it = 0;
  for (; st == GSL_SUCCESS && it < max_iter; it++) {
    double le = gsl_vector_get(w->x, 0), lf = gsl_vector_get(w->x, 1);
    st = gsl_multifit_nlinear_iterate(w);
    if (st == GSL_ENOPROG) { /* no step lowers the cost: at a minimum (or a bound) */
      st = GSL_SUCCESS;
      break;
    }
    int info = 0;
    if (st != GSL_SUCCESS) break;
    /* converged when the type's parameters move by less than CONV_STEP in the logarithm
     * (far below their standard errors: the bearings' parameters, linear at a fixed eta and
     * f, follow in the same step), or by GSL's tests */
    if ((fabs(gsl_vector_get(w->x, 0) - le) < CONV_STEP &&
         fabs(gsl_vector_get(w->x, 1) - lf) < CONV_STEP && it > 0) ||
        gsl_multifit_nlinear_test(1e-8, 1e-10, 1e-10, &info, w) == GSL_SUCCESS) {
      it++;
      break;
    }
  }
  if (st == GSL_SUCCESS && it >= max_iter) st = GSL_EMAXITER;
  int rc = HB_OK;
  if (c->failed)
    rc = c->err->code < 0 ? c->err->code : HB_ERR_NUMERIC;
  else if (st != GSL_SUCCESS && st != GSL_EMAXITER)
    rc = hb_fail(c->err, HB_ERR_NUMERIC, "calibration of the %s cars: %s",
                 fleet_car_type_name(c->ty), gsl_strerror(st));
  if (rc == HB_OK) {
    gsl_vector_memcpy(x, gsl_multifit_nlinear_position(w));
    gsl_vector_memcpy(fres, gsl_multifit_nlinear_residual(w));
    gsl_multifit_nlinear_covar(gsl_multifit_nlinear_jac(w), 1e-12, covar);
    *iters = it, *status = st;
  }
  gsl_multifit_nlinear_free(w);
  return rc;
}

static int mkrows(fit_ctx *c, hb_error *err) {
  long cap = (long)c->ns * c->n;
  c->row_s = hb_calloc((size_t)cap, sizeof *c->row_s, err);
  c->row_t = hb_calloc((size_t)cap, sizeof *c->row_t, err);
  if (!c->row_s || !c->row_t) return HB_ERR_MEM;
  c->nrow = 0;
  const unsigned char *usable = fleet_train_usable(c->t); /* simulated there */
  for (int s = 0; s < c->ns; s++)
    for (long i = 0; i < c->n; i++)
      if (isfinite(c->rec[s][i]) && usable[i]) c->row_s[c->nrow] = s, c->row_t[c->nrow++] = i;
  return HB_OK;
}

static void free_ctx(fit_ctx *c) {
  for (int k = 0; k < NCACHE; k++) free(c->cache[k].F);
  free(c->row_s), free(c->row_t), free(c->S), free(c->S2), free(c->rec), free(c->scls);
}

/* The type's and its bearings' estimates, standard errors and correlations at x. */
static void fill_type_result(fleet_calib *cal, fit_ctx *c, const gsl_vector *x,
                             const gsl_matrix *cov, double sigma, double phi, int iters, int st) {
  fleet_calib_type *T = &cal->type[c->ty];
  int ns = c->ns;
  double eta, f;
  bounded(gsl_vector_get(x, 0), gsl_vector_get(x, 1), &eta, &f);
  T->present = 1;
  T->installation_factor = eta, T->friction_scale = f;
  T->se_installation_factor = eta * sqrt(gsl_matrix_get(cov, 0, 0));
  T->se_friction_scale = f * sqrt(gsl_matrix_get(cov, 1, 1));
  T->corr_inst_fscale =
      gsl_matrix_get(cov, 0, 1) / sqrt(gsl_matrix_get(cov, 0, 0) * gsl_matrix_get(cov, 1, 1));
  T->at_bound = eta <= HEAT_INSTALLATION_MIN || eta >= HEAT_INSTALLATION_MAX ||
                f <= HEAT_FRICTION_SCALE_MIN || f >= HEAT_FRICTION_SCALE_MAX;
  T->residual_sd_k = sigma, T->residual_phi = phi;
  T->n_sensors = ns, T->iterations = iters, T->simulations = c->sims;
  T->converged = st == GSL_SUCCESS;
  int p = 2 + 2 * ns;
  cal->np[c->ty] = p;
  for (int a = 0; a < p; a++)
    for (int b = 0; b < p; b++)
      cal->corr[c->ty][a * p + b] =
          gsl_matrix_get(cov, a, b) / sqrt(gsl_matrix_get(cov, a, a) * gsl_matrix_get(cov, b, b));
  snprintf(cal->pname[c->ty][0], 48, "installation_factor");
  snprintf(cal->pname[c->ty][1], 48, "friction_scale");
  for (int s = 0; s < ns; s++) {
    const fleet_sensor *se = fleet_rec_sensor(fleet_train_rec(c->t), c->sidx[s]);
    snprintf(cal->pname[c->ty][2 + s], 48, "%s friction", se->id);
    snprintf(cal->pname[c->ty][2 + ns + s], 48, "%s offset", se->id);
    fleet_calib_sensor *R = &cal->sens[c->sidx[s]];
    double d = gsl_vector_get(x, 2 + s), o = gsl_vector_get(x, 2 + ns + s);
    R->friction_mult = exp(d);
    R->se_friction_mult = exp(d) * sqrt(gsl_matrix_get(cov, 2 + s, 2 + s));
    R->offset_k = o;
    R->se_offset_k = sqrt(gsl_matrix_get(cov, 2 + ns + s, 2 + ns + s));
    R->offset_supported = fabs(o) > 2.576 * R->se_offset_k; /* p < 0.01, two-sided */
  }
}

/* Final series over every sample: F, S and S2 at the fitted (eta, f), then each sensor's. */
static int fill_series(fleet_calib *cal, fit_ctx *c, const gsl_vector *x, hb_error *err) {
  long n = cal->n;
  size_t m = (size_t)(n * c->ncls);
  double eta, f, a, b;
  bounded(gsl_vector_get(x, 0), gsl_vector_get(x, 1), &eta, &f);
  sens_steps(f, &a, &b);
  double *F = hb_calloc(m, sizeof *F, err), *Fa = hb_calloc(m, sizeof *Fa, err);
  double *Fb = hb_calloc(m, sizeof *Fb, err), *S = hb_calloc(m, sizeof *S, err);
  double *S2 = hb_calloc(m, sizeof *S2, err);
  int rc = F && Fa && Fb && S && S2 ? HB_OK : HB_ERR_MEM;
  if (rc == HB_OK) rc = simulate_classes(c, 0, eta, f * exp(a), n, Fa, err);
  if (rc == HB_OK) rc = simulate_classes(c, 0, eta, f * exp(b), n, Fb, err);
  if (rc == HB_OK) rc = simulate_classes(c, 0, eta, f, n, F, err);
  if (rc == HB_OK) rc = fleet_train_set_type_calibration(c->t, c->ty, eta, f, err); /* last */
  if (rc == HB_OK) {
    c->sims += 3;
    derivs3(F, Fa, Fb, a, b, (long)m, S, S2);
    for (int s = 0; s < c->ns; s++) {
      const fleet_calib_sensor *R = &cal->sens[c->sidx[s]];
      double d = log(R->friction_mult), *y = cal->sim_k + (size_t)c->sidx[s] * (size_t)n;
      long o = c->scls[s] * n;
      for (long i = 0; i < n; i++)
        y[i] = F[o + i] + bearing_term(d, S[o + i], S2[o + i]) + R->offset_k;
    }
  }
  free(F), free(Fa), free(Fb), free(S), free(S2);
  return rc;
}

static int fit_type(fleet_calib *cal, fleet_train *t, fleet_car_type ty, const fleet_calib_opts *o,
                    hb_error *err) {
  const fleet_rec *rec = fleet_train_rec(t);
  int nsens = fleet_rec_num_sensors(rec), idx[FLEET_MAX_SENSORS], ns = 0;
  for (int s = 0; s < nsens; s++)
    if (fleet_rec_sensor(rec, s)->type == ty) idx[ns++] = s;
  if (ns == 0) return HB_OK;
  fit_ctx c = {.t = t,
               .ty = ty,
               .n = cal->n_train,
               .ns = ns,
               .sidx = idx,
               .sd_f = o->friction_prior_sd,
               .sd_o = o->offset_prior_sd_k,
               .err = err};
  for (int k = 0; k < FLEET_NCLASS; k++)
    if (fleet_class_type((fleet_class)k) == ty && fleet_train_has_class(t, (fleet_class)k))
      c.cls[c.ncls++] = (fleet_class)k;
  c.rec = hb_calloc((size_t)ns, sizeof *c.rec, err);
  c.scls = hb_calloc((size_t)ns, sizeof *c.scls, err);
  c.S = hb_calloc((size_t)(c.n * c.ncls), sizeof *c.S, err);
  c.S2 = hb_calloc((size_t)(c.n * c.ncls), sizeof *c.S2, err);
  int rc = c.rec && c.scls && c.S && c.S2 ? HB_OK : HB_ERR_MEM;
  for (int s = 0; rc == HB_OK && s < ns; s++) {
    fleet_class cl = (fleet_class)fleet_train_sensor_class(t, idx[s]);
    while (c.scls[s] < c.ncls - 1 && c.cls[c.scls[s]] != cl) c.scls[s]++;
  }
  size_t p = (size_t)(2 + 2 * ns);
  gsl_vector *x = gsl_vector_calloc(p), *fres = NULL;
  gsl_matrix *cov = gsl_matrix_calloc(p, p);
  if (rc == HB_OK && (!x || !cov)) rc = hb_fail(err, HB_ERR_MEM, "calibration: no memory");
  for (int s = 0; rc == HB_OK && s < ns; s++) c.rec[s] = fleet_rec_temp_k(rec, idx[s]);
  if (rc == HB_OK) rc = mkrows(&c, err);
  if (rc == HB_OK && c.nrow < (long)p + 10)
    rc = hb_fail(err, HB_ERR_VALUE,
                 "calibration of the %s cars: %ld recorded samples in the training part, "
                 "expected at least %zu",
                 fleet_car_type_name(ty), c.nrow, p + 10);
  if (rc == HB_OK && !(fres = gsl_vector_alloc(n_residuals(c.nrow, ns))))
    rc = hb_fail(err, HB_ERR_MEM, "calibration: no memory");
  double eta0, f0, sigma = SIGMA0_K, phi = 0;
  int iters = 0, st = 0, it2 = 0;
  if (rc == HB_OK) {
    fleet_train_get_type_calibration(t, ty, &eta0, &f0);
    cal->type[ty].installation_factor0 = eta0, cal->type[ty].friction_scale0 = f0;
    gsl_vector_set(x, 0, log(eta0)), gsl_vector_set(x, 1, log(f0));
    c.w = 1 / SIGMA0_K;
    if (o->log)
      fprintf(o->log, "calibrate: %s cars, %d sensors, %ld samples of %ld (training part)\n",
              fleet_car_type_name(ty), ns, c.nrow, (long)ns * c.n);
    rc = set_sensitivity(&c, x);
  }
  if (rc == HB_OK) rc = run_pass(&c, x, o->max_iter, &iters, &st, cov, fres);
  if (rc == HB_OK) {
    /* the second pass: the data weight from the residuals, and S, S2 at pass 1's estimate
     * (F and F(+h) from its last Jacobian, one new simulation; a bearing's factor fitted with
     * S of the starting point would be off by the change of S, e.g. 20 % of its 3 %) */
    residual_stats(&c, fres, &sigma, &phi);
    c.w = 1 / (sigma * sqrt((1 + phi) / (1 - phi)));
    rc = set_sensitivity(&c, x);
  }
  if (rc == HB_OK) rc = run_pass(&c, x, o->max_iter, &it2, &st, cov, fres);
  if (rc == HB_OK) {
    residual_stats(&c, fres, &sigma, &phi);
    /* the type's scale as its population's mean: + the n bearings' sampling variance */
    gsl_matrix_set(cov, 1, 1, gsl_matrix_get(cov, 1, 1) + c.sd_f * c.sd_f / ns);
    fill_type_result(cal, &c, x, cov, sigma, phi, iters + it2, st);
    rc = fill_series(cal, &c, x, err);
  }
  if (rc == HB_OK) {
    cal->type[ty].simulations = c.sims;
    fleet_calib_type *T = &cal->type[ty];
    if (o->log)
      fprintf(o->log,
              "calibrate: %s cars: installation factor %.3f +- %.3f, friction scale %.3f +- "
              "%.3f (correlation %+.2f), residual sd %.3f K (lag-1 %.2f), %d iterations, %ld "
              "simulations\n",
              fleet_car_type_name(ty), T->installation_factor, T->se_installation_factor,
              T->friction_scale, T->se_friction_scale, T->corr_inst_fscale, T->residual_sd_k,
              T->residual_phi, T->iterations, c.sims);
  }
  gsl_vector_free(x), gsl_vector_free(fres), gsl_matrix_free(cov);
  free_ctx(&c);
  return rc;
}

/* RMSE and bias of recorded - fitted over [a, b). */
static void split_stats(const double *rec, const double *sim, long a, long b, double *rmse,
                        double *bias) {
  double ss = 0, sum = 0;
  long n = 0;
  for (long i = a; i < b; i++)
    if (isfinite(rec[i]) && isfinite(sim[i])) {
      double e = rec[i] - sim[i];
      ss += e * e, sum += e, n++;
    }
  *rmse = n ? sqrt(ss / (double)n) : NAN, *bias = n ? sum / (double)n : NAN;
}

typedef struct type_job {
  fleet_calib *cal;
  fleet_train *t;
  fleet_car_type ty;
  const fleet_calib_opts *o;
  hb_error err;
  int rc;
} type_job;

static void *type_thread(void *arg) {
  type_job *j = arg;
  j->rc = fit_type(j->cal, j->t, j->ty, j->o, &j->err);
  return NULL;
}

/* The types' fits, independent of each other (own parameters, bearings and simulations): on
 * a thread each when there are two, BLAS on one thread meanwhile (fleet_train_simulate_class);
 * each type's Jacobian columns on two workers (sim_pair). */
static int fit_types(fleet_calib *cal, fleet_train *t, const fleet_calib_opts *o, hb_error *err) {
  type_job job[NTYPE];
  int nj = 0;
  for (int k = 0; k < NTYPE; k++)
    if (fleet_train_has_type(t, (fleet_car_type)k))
      job[nj++] = (type_job){.cal = cal, .t = t, .ty = (fleet_car_type)k, .o = o};
  if (nj == 0) return HB_OK;
  /* a second worker: the Jacobian's two simulated columns side by side (sim_pair), which
   * keeps both cores busy when one type converges in fewer iterations than the other */
  if (hb_num_cpus() > 1) HB_CALL(fleet_train_add_worker(t, err));
  int nb = fem_blas_threads(1);
  if (nj == 2)
    hb_run_pair(type_thread, &job[0], &job[1]);
  else
    type_thread(&job[0]);
  if (nb > 1) fem_blas_threads(nb);
  for (int k = 0; k < nj; k++)
    if (job[k].rc < 0) {
      *err = job[k].err;
      return job[k].rc;
    }
  return HB_OK;
}

void fleet_calib_destroy(fleet_calib **c) {
  if (!c || !*c) return;
  for (int k = 0; k < NTYPE; k++) free((*c)->corr[k]), free((*c)->pname[k]);
  free((*c)->sens), free((*c)->sim_k), free(*c);
  *c = NULL;
}

int fleet_calibrate(fleet_train *t, const fleet_calib_opts *opts, fleet_calib **out,
                    hb_error *err) {
  *out = NULL;
  fleet_calib_opts o = opts ? *opts : fleet_calib_opts_default();
  if (!(o.friction_prior_sd > 0) || !(o.offset_prior_sd_k > 0) || o.max_iter < 1 ||
      !(o.train_days >= 0))
    return hb_fail(err, HB_ERR_VALUE,
                   "calibration: priors %g, %g K, %d iterations, %g training days: expected "
                   "positive priors, >= 1 iteration and >= 0 days",
                   o.friction_prior_sd, o.offset_prior_sd_k, o.max_iter, o.train_days);
  const fleet_rec *rec = fleet_train_rec(t);
  const double *ts = fleet_rec_time_s(rec);
  long n = fleet_rec_num_samples(rec);
  int nsens = fleet_rec_num_sensors(rec);
  double days = (ts[n - 1] - ts[0]) / DAY_S;
  double td = o.train_days > 0 ? o.train_days : fmin(7.0, fmax(1.0, floor(days / 2)));
  fleet_calib *c = hb_calloc(1, sizeof *c, err);
  if (!c) return HB_ERR_MEM;
  c->nsens = nsens, c->n = n, c->t_split_s = ts[0] + td * DAY_S;
  c->n_train = 0;
  while (c->n_train < n && ts[c->n_train] < c->t_split_s) c->n_train++;
  if (c->n_train < 2) c->n_train = n < 2 ? n : 2;
  c->sens = hb_calloc((size_t)nsens, sizeof *c->sens, err);
  c->sim_k = hb_calloc((size_t)nsens * (size_t)n, sizeof *c->sim_k, err);
  int rc = c->sens && c->sim_k ? HB_OK : HB_ERR_MEM;
  for (int k = 0; rc == HB_OK && k < NTYPE; k++) {
    int p = 2 + 2 * nsens;
    c->corr[k] = hb_calloc((size_t)p * (size_t)p, sizeof(double), err);
    c->pname[k] = hb_calloc((size_t)p, sizeof *c->pname[k], err);
    if (!c->corr[k] || !c->pname[k]) rc = HB_ERR_MEM;
  }
  for (long i = 0; rc == HB_OK && i < (long)nsens * n; i++) c->sim_k[i] = NAN;
  if (rc == HB_OK) rc = fit_types(c, t, &o, err);
  for (int s = 0; rc == HB_OK && s < nsens; s++) {
    fleet_calib_sensor *R = &c->sens[s];
    const double *r = fleet_rec_temp_k(rec, s), *y = c->sim_k + (size_t)s * (size_t)n;
    split_stats(r, y, 0, c->n_train, &R->rmse_train_k, &R->bias_train_k);
    split_stats(r, y, c->n_train, n, &R->rmse_held_k, &R->bias_held_k);
  }
  if (rc < 0) {
    fleet_calib_destroy(&c);
    return rc;
  }
  *out = c;
  return HB_OK;
}

long fleet_calib_num_train_samples(const fleet_calib *c) { return c->n_train; }
double fleet_calib_split_s(const fleet_calib *c) { return c->t_split_s; }
const fleet_calib_type *fleet_calib_type_result(const fleet_calib *c, fleet_car_type ty) {
  return (ty == FLEET_MOTOR || ty == FLEET_TRAILER) && c->type[ty].present ? &c->type[ty] : NULL;
}
const fleet_calib_sensor *fleet_calib_sensor_result(const fleet_calib *c, int s) {
  return s >= 0 && s < c->nsens ? &c->sens[s] : NULL;
}
const double *fleet_calib_sim_k(const fleet_calib *c, int s) {
  return s >= 0 && s < c->nsens ? c->sim_k + (size_t)s * (size_t)c->n : NULL;
}
int fleet_calib_correlation(const fleet_calib *c, fleet_car_type ty, const double **corr) {
  if (!fleet_calib_type_result(c, ty)) return 0;
  *corr = c->corr[ty];
  return c->np[ty];
}
const char *fleet_calib_param_name(const fleet_calib *c, fleet_car_type ty, int i) {
  return fleet_calib_type_result(c, ty) && i >= 0 && i < c->np[ty] ? c->pname[ty][i] : NULL;
}
