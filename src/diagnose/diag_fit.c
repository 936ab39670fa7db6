/* diagnose/fit — naming the physics the model left out (diagnose.h, hotbox diagnose).
 *
 * Forward selection, one effect per step:
 *  1. the residuals recorded - simulated of every sensor go through diag_compare_run, which
 *     locates the mismatches (groups of sensors whose residual changed at an onset);
 *  2. candidates: for each of the first max_mismatches mismatches, every implemented
 *     mechanism at every scope it allows that covers the mismatch's sensors (the target: the
 *     smallest group of that scope holding them all); the same for each sensor standing out
 *     from its type's peers that no mismatch holds (suspects()); and a scan of the mechanisms
 *     acting from the start at every target of the train (candidates_scan). Each is ranked
 *     by a linearised fit on the training days: the residuals of the target's sensors
 *     regressed on the mechanism's response at its start values (one amplitude for the
 *     target, an offset per sensor; onsets at the mismatch's start and every whole training
 *     day). The score is the share of their sum of squares it explains; a candidate whose
 *     response has the wrong sign (a bounded amplitude fitted below its bound) scores 0;
 *  3. the best max_fits candidates of each mismatch are fitted by GSL non-linear least
 *     squares (trust region, Levenberg-Marquardt) on the training days: the mechanism's
 *     parameters and onset, refitted with each affected sensor's own base parameters (a
 *     mounting offset and a friction factor, with the calibration's priors as penalties). A
 *     film factor on part of a car type (airflow_shielding on a bogie, or on a car of a type
 *     with several) is fitted on all the type's sensors with the type's installation factor
 *     refitted alongside (joint): the calibration fitted one factor to the target and the
 *     rest alike and so holds part of the effect, which would otherwise stay on the rest as
 *     an opposite misfit. Its factor is then the target's relative to the rest (on one car
 *     of a type, a bogie's relative to the other bogie: the only part the data identify);
 *     its ranking counts what the target's response explains beyond the type's;
 *  4. each fitted candidate is then simulated over the whole record and tested: ΔBIC <=
 *     dbic_max, held-out RMSE of the affected sensors lower by >= held_gain_min (over the
 *     samples where the mechanism's response exceeds a tenth of its peak, of the residual's
 *     means over blocks of held_block_s, an hour: the sensor's white noise, 0.3 K in
 *     synth's recordings, and its rounding are no model's to predict and would bound any
 *     fall from below, a concealed effect's to a few per cent; an hour's mean keeps the
 *     thermal response, whose time constants are an hour and more; the model without the
 *     effect with the same refit of the sensors' offset and friction factor as for ΔBIC,
 *     so that the candidate's refit is not counted as its gain), every new
 *     parameter identifiable (standard error < se_rel_max of its value, a film factor's of
 *     its departure from 1, onset's < one day; no
 *     correlation above corr_max with another parameter without a prior: the effect's
 *     others, its onset, a joint type factor; not at a bound), residual whiteness
 *     (Ljung-Box Q, 60 lags, summed over the affected sensors) no worse than whiteness_tol
 *     above the model without it. Of the candidates that pass all four, the one with the
 *     lowest ΔBIC is accepted; its sensors' simulations take it in, and the next step starts.
 *
 * A sensor's simulation with an effect is its simulation without it plus the effect's
 * response: the difference it makes to its car type's sensor at the type's calibration (every
 * sensor of a type shares loads and model; the bearing's own friction factor changes the
 * response only at second order). sensor_lag filters the sensor's own simulation instead.
 * The friction factor's column is the type's sensitivity d sim / d friction_mult, as in the
 * calibration (fleet_calib.c).
 *
 * A car type whose sensors all misfit alike by more than peer_reference_k (RMS of their
 * median residual) is referenced to its peers first (common_mode()).
 *
 * BIC with the effective sample size: the residuals of minute data are strongly
 * autocorrelated, so n_eff = sum over the affected sensors of n_s (1 - phi_s) / (1 + phi_s),
 * phi_s the lag-1 autocorrelation of the candidate's training residuals, and
 *   ΔBIC = n_eff ln(SSR_with / SSR_without) + k ln(n_eff),
 * k the mechanism's fitted parameters (onset included; a joint fit's type factor too), both
 * sums of squares over the same training samples, the model without the effect refitted on
 * the same base parameters. The
 * standard errors come from the Jacobian with rows weighted by sqrt((1 - phi) / (1 + phi)) /
 * sigma (the same effective count). */
#include <gsl/gsl_blas.h>
#include <gsl/gsl_multifit_nlinear.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "diagnose/diagnose.h"
#include "fem/fem.h"

#define DAY_S 86400.0
#define NTY 2
#define NCL FLEET_NCLASS /* model classes: the responses' and base series' index */
#define MAXP (DIAG_MECH_MAX_PARAMS + 2 + 2 * DIAG_MISMATCH_MAX_SENSORS)
#define KEYN (DIAG_MECH_MAX_PARAMS + 2) /* a response's shape: values, onset, the type's film */
#define TYPE_FILM_LO 0.8  /* the bounds of a car type's installation factor refitted */
#define TYPE_FILM_HI 1.25 /* with a film candidate, on the calibration's */
#define LB_LAGS 60
#define PHI_MAX 0.999
#define FRICTION_PRIOR_SD 0.03 /* as fleet_calib_opts_default */
#define OFFSET_PRIOR_SD_K 0.5
#define FIT_MAX_ITER 25
#define DIAG_MAX_SUSPECTS 4

void diag_fit_opts_default(diag_fit_opts *o) {
  memset(o, 0, sizeof *o);
  o->dbic_max = -10;
  o->held_gain_min = 0.20;
  o->held_block_s = 3600;
  o->se_rel_max = 0.5;
  o->corr_max = 0.95;
  o->onset_se_max_s = DAY_S;
  o->whiteness_tol = 0.05;
  o->max_steps = 4;
  o->max_mismatches = 2;
  o->max_fits = 3;
  o->peer_reference_k = 1.0;
  diag_compare_opts_default(&o->compare);
}

/* Responses already simulated: every sensor of a car type shares one (response()). A step
 * ranks up to ~60 candidates at up to 7 onsets each; the next step asks for the same ones. */
#define RCACHE 192
/* What a response depends on: the mechanism, its values and onset, the car type, the
 * samples. */
typedef struct rkey {
  const diag_mech *m;
  double v[DIAG_MECH_MAX_PARAMS], onset_s;
  int ty;
  long n;
} rkey;
typedef struct rcache {
  rkey k;
  long used;
  double *r;
} rcache;

struct diag_diagnosis {
  rcache rc[RCACHE];
  long rc_tick;
  diag_candidate *cand; /* MAX_CAND x MAX_BATCH, one step's */
  fleet_train *t;
  const fleet_rec *rec;
  long n, n_train;
  int ns;
  double **sim0, **sim; /* per sensor: the calibration's, the current model's */
  diag_compare *cmp0, *cmp;
  diag_candidate *tried;
  hb_int ntried, cap;
  diag_candidate eff[DIAG_MAX_EFFECTS];
  int neff;
  double *base[NCL], *sens[NCL]; /* class sensor at the calibration; d / d friction_mult */
  fleet_perturb_buf buf[FLEET_MAX_WORKERS]; /* a perturbation's series, per worker */
  int nworker;                              /* threads ranking and fitting candidates */
  double held_block_s;                      /* o->held_block_s, for the report's wording */
  pthread_mutex_t lock;                     /* the response cache and the counters */
  pthread_cond_t done;                      /* a response being simulated was cached */
  rkey flight[FLEET_MAX_WORKERS];           /* responses being simulated, per worker */
  int busy[FLEET_MAX_WORKERS];              /* flight[w] holds one */
  int locked;                               /* lock initialised */
  long sims;
  double sim_s;
  double cm_rms_k[NTY]; /* RMS of the type's common-mode residual over the training part */
  int peer_ref[NTY];    /* 1: the type's sensors are referenced to their peers */
  int *changed;         /* per sensor: the last step whose accepted effect changed its
                           simulation (-1: none) */
  const diag_fit_opts *o;
};

/* ---- the effect's response ------------------------------------------------------------ */

typedef enum { KIND_LIN = 0, KIND_FILM, KIND_LAG } mech_kind;

static mech_kind kind_of(const diag_mech *m) {
  if (!strcmp(m->id, "sensor_lag")) return KIND_LAG;
  if (!strcmp(m->id, "airflow_shielding")) return KIND_FILM;
  return KIND_LIN; /* the first parameter an amplitude the response is proportional to */
}

static int first_of_class(const diag_diagnosis *d, const diag_effect *e, int cls) {
  for (int s = 0; s < d->ns; s++) {
    const fleet_sensor *se = fleet_rec_sensor(d->rec, s);
    if (fleet_train_sensor_class(d->t, s) == cls && diag_effect_applies(e, se)) return s;
  }
  return -1;
}

/* The model class of sensor s: the index of its base, sensitivity and response series. */
static int cls_of(const diag_diagnosis *d, int s) { return fleet_train_sensor_class(d->t, s); }

static rkey key_for(const diag_effect *e, int ty, long n) {
  rkey k = {.m = e->mech, .onset_s = e->onset_s, .ty = ty, .n = n};
  memcpy(k.v, e->value, sizeof k.v);
  return k;
}

static int same_key(const rkey *a, const rkey *b) {
  return a->m == b->m && a->ty == b->ty && a->n == b->n && a->onset_s == b->onset_s &&
         !memcmp(a->v, b->v, sizeof a->v);
}

/* Is a worker other than w simulating k? Under d->lock. */
static int in_flight(const diag_diagnosis *d, int w, const rkey *k) {
  for (int j = 0; j < FLEET_MAX_WORKERS; j++)
    if (j != w && d->busy[j] && same_key(&d->flight[j], k)) return 1;
  return 0;
}

/* The cached response k into r: 1 when there was one. When worker w must simulate it, it is
 * marked as in flight (cache_put or cache_abandon clears that); when the other worker is
 * simulating it, this waits for its result. */
static int cache_get(diag_diagnosis *d, int w, const rkey *k, double *r) {
  pthread_mutex_lock(&d->lock);
  rcache *hit = NULL;
  for (;;) {
    for (int j = 0; j < RCACHE && !hit; j++)
      if (d->rc[j].r && same_key(&d->rc[j].k, k)) hit = &d->rc[j];
    if (hit || !in_flight(d, w, k)) break;
    pthread_cond_wait(&d->done, &d->lock);
  }
  if (hit) {
    memcpy(r, hit->r, (size_t)k->n * sizeof(double));
    hit->used = ++d->rc_tick;
  } else
    d->flight[w] = *k, d->busy[w] = 1;
  pthread_mutex_unlock(&d->lock);
  return hit != NULL;
}

/* Worker w's simulation failed: nothing in flight any more. */
static void cache_abandon(diag_diagnosis *d, int w) {
  pthread_mutex_lock(&d->lock);
  d->busy[w] = 0;
  pthread_cond_broadcast(&d->done);
  pthread_mutex_unlock(&d->lock);
}

/* r, the response k simulated by worker w in seconds s, into the least recently used entry. */
static int cache_put(diag_diagnosis *d, int w, const rkey *k, const double *r, double s,
                     hb_error *err) {
  pthread_mutex_lock(&d->lock);
  d->busy[w] = 0;
  pthread_cond_broadcast(&d->done);
  rcache *old = &d->rc[0];
  for (int j = 1; j < RCACHE; j++)
    if (d->rc[j].used < old->used) old = &d->rc[j];
  if (old->k.n != k->n) {
    free(old->r);
    old->r = NULL;
  }
  int rc = HB_OK;
  if (!old->r && !(old->r = hb_calloc((size_t)k->n, sizeof(double), err))) rc = HB_ERR_MEM;
  if (rc == HB_OK) {
    memcpy(old->r, r, (size_t)k->n * sizeof(double));
    old->k = *k;
    old->used = ++d->rc_tick;
  } else
    old->k.n = 0;
  d->sims++;
  d->sim_s += s;
  pthread_mutex_unlock(&d->lock);
  return rc;
}

/* resp[c] over samples 0..n-1: class c's sensor with effect e minus without, for the model
 * classes with a sensor in e (the others untouched), simulated on worker w. */
static int response(diag_diagnosis *d, int w, const diag_effect *e, long n, double *const resp[NCL],
                    hb_error *err) {
  for (int ty = 0; ty < NCL; ty++) {
    int s = first_of_class(d, e, ty);
    if (s < 0 || !resp[ty]) continue;
    rkey k = key_for(e, ty, n);
    if (cache_get(d, w, &k, resp[ty])) continue;
    double t0 = hb_time_s();
    const fleet_sensor *se = fleet_rec_sensor(d->rec, s);
    run_case *rc = fleet_train_case(d->t, se->type);
    fleet_perturb_in in = {.sensor = se,
                           .n = d->n,
                           .t_s = fleet_rec_time_s(d->rec),
                           .speed_m_s = fleet_train_speed_m_s(d->t),
                           .axle_mass_kg = run_case_axle_mass_kg(rc),
                           .wheel_radius_m = run_case_wheel_radius_m(rc),
                           .dyn = run_case_dyn_params(rc)};
    fleet_perturb p;
    int st = diag_effects_perturb(e, 1, &in, &d->buf[w], &p, err);
    if (st == HB_OK)
      st = fleet_train_simulate_class_on(d->t, w, (fleet_class)ty, 1, &p, n, resp[ty], err);
    if (st < 0) {
      cache_abandon(d, w);
      return st;
    }
    for (long i = 0; i < n; i++) resp[ty][i] -= d->base[ty][i];
    HB_CALL(cache_put(d, w, &k, resp[ty], hb_time_s() - t0, err));
  }
  return HB_OK;
}

/* ---- one candidate's fit ---------------------------------------------------------------- */

/* Responses at two shapes (the point and a finite-difference neighbour): no re-simulation
 * when the fit returns to a shape it has. */
typedef struct slot {
  double *R[NCL];  /* the target's sensors, per model class */
  double *Rc[NCL]; /* joint: the type's other sensors */
  double key[KEYN];
  int valid;
  long used;
} slot;

typedef struct fitc {
  diag_diagnosis *d;
  int wk;        /* the worker simulating for this fit */
  diag_effect e; /* the template: mechanism, target */
  mech_kind kind;
  int nA, A[DIAG_MISMATCH_MAX_SENSORS]; /* affected sensors: the target's first, */
  int nT;                               /* nT of them, then (joint) the type's others */
  int nm, has_onset, np;                /* mechanism parameters, onset, all parameters */
  int joint; /* a film factor on part of a car type: the type's installation factor is
                refitted with it (x[nm + has_onset], on the calibration's), so that the
                calibration's share of the effect (it fitted one factor for the whole type,
                the target included) is not left on the type's other sensors */
  int nx;    /* the effect's parameters, first in x: mechanism, onset, joint */
  double g0; /* joint: the type factor's start (the ranking's) */
  long nt;   /* samples fitted (the training part) */
  slot sl[2];
  long tick;
  double amp_ref; /* KIND_LIN: the amplitude the responses are computed at */
  double *pred;   /* nt */
  long nrow;
  int *row_q;
  long *row_i;
  double w[DIAG_MISMATCH_MAX_SENSORS]; /* row weight per affected sensor */
  int failed;
  hb_error *err;
} fitc;

static double clampd(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

/* x -> the effect's values (clamped to the bounds) and onset (x in days). */
static void x_to_effect(const fitc *c, const double *x, diag_effect *e) {
  *e = c->e;
  for (int k = 0; k < c->nm; k++)
    e->value[k] = clampd(x[k], e->mech->param[k].lo, e->mech->param[k].hi);
  if (c->has_onset) {
    const double *ts = fleet_rec_time_s(c->d->rec);
    e->onset_s = clampd(x[c->nm] * DAY_S, ts[0], ts[c->nt - 1]);
  }
}

/* Joint: the type's installation factor's place in x, after the mechanism's and the onset. */
static int type_film_ix(const fitc *c) { return c->nm + c->has_onset; }

/* The type's installation factor at x, on the calibration's (1 unless joint). */
static double type_film(const fitc *c, const double *x) {
  return c->joint ? clampd(x[type_film_ix(c)], TYPE_FILM_LO, TYPE_FILM_HI) : 1;
}

/* The values the response depends on (a LIN amplitude scales it and is not among them). */
static void key_of(const fitc *c, const diag_effect *e, double g, double *key) {
  memset(key, 0, sizeof(double) * KEYN);
  for (int k = 0; k < c->nm; k++) key[k] = (k == 0 && c->kind == KIND_LIN) ? 0 : e->value[k];
  key[DIAG_MECH_MAX_PARAMS] = c->has_onset ? e->onset_s : 0;
  key[DIAG_MECH_MAX_PARAMS + 1] = c->joint ? g : 0;
}

/* The responses over samples 0..n-1 of the effect e into R; joint: at the target's film
 * factor e times the type's g into R, at the type's g alone (its other sensors) into Rc. */
static int shape_responses(fitc *c, const diag_effect *e, double g, long n, double *const R[NCL],
                           double *const Rc[NCL]) {
  if (!c->joint) return response(c->d, c->wk, e, n, R, c->err);
  diag_effect er = *e;
  er.value[0] = e->value[0] * g;
  HB_CALL(response(c->d, c->wk, &er, n, R, c->err));
  if (g == 1) { /* the calibration's: no change */
    for (int ty = 0; ty < NCL; ty++)
      if (Rc[ty]) memset(Rc[ty], 0, (size_t)n * sizeof(double));
    return HB_OK;
  }
  er.value[0] = g;
  return response(c->d, c->wk, &er, n, Rc, c->err);
}

/* The response at e's shape (and the type's film g), from a slot or simulated into the least
 * recently used one. */
static int response_at(fitc *c, const diag_effect *e, double g, slot **out) {
  double key[KEYN];
  key_of(c, e, g, key);
  c->tick++;
  for (int k = 0; k < 2; k++)
    if (c->sl[k].valid && !memcmp(key, c->sl[k].key, sizeof key)) {
      c->sl[k].used = c->tick;
      *out = &c->sl[k];
      return HB_OK;
    }
  slot *s = c->sl[0].used <= c->sl[1].used ? &c->sl[0] : &c->sl[1];
  diag_effect er = *e;
  if (c->kind == KIND_LIN) er.value[0] = c->amp_ref;
  s->valid = 0;
  if (c->kind != KIND_LAG) HB_CALL(shape_responses(c, &er, g, c->nt, s->R, s->Rc));
  memcpy(s->key, key, sizeof key);
  s->valid = 1, s->used = c->tick;
  *out = s;
  return HB_OK;
}

static double base_param(const fitc *c, const double *x, int q, int which) {
  return x[c->nx + 2 * q + which];
}

/* Sensor q's prediction at its first nt samples with values e (response R), base x. */
static void predict(const fitc *c, const diag_effect *e, const slot *R, const double *x, int q,
                    double *pred) {
  const diag_diagnosis *d = c->d;
  int s = c->A[q], ty = cls_of(d, s);
  double doff = base_param(c, x, q, 0), dfr = base_param(c, x, q, 1);
  const double *sim = d->sim[s], *sens = d->sens[ty];
  if (c->kind == KIND_LAG) {
    for (long i = 0; i < c->nt; i++) pred[i] = sim[i] + dfr * sens[i];
    fleet_sensor_lag(c->nt, fleet_rec_time_s(d->rec), e->value[0], pred);
    for (long i = 0; i < c->nt; i++) pred[i] += doff;
    return;
  }
  double a = c->kind == KIND_LIN ? e->value[0] / c->amp_ref : 1;
  const double *r = (q < c->nT ? R->R : R->Rc)[ty];
  for (long i = 0; i < c->nt; i++) pred[i] = sim[i] + a * r[i] + doff + dfr * sens[i];
}

/* The weighted residuals of every row at x into f (with the priors' rows after them). */
static int residuals_at(fitc *c, const double *x, gsl_vector *f) {
  diag_effect e;
  x_to_effect(c, x, &e);
  slot *R;
  if (response_at(c, &e, type_film(c, x), &R) < 0) return c->failed = 1, GSL_EFAILED;
  int qprev = -1;
  const double *y = NULL;
  for (long r = 0; r < c->nrow; r++) {
    int q = c->row_q[r];
    if (q != qprev) {
      predict(c, &e, R, x, q, c->pred), qprev = q;
      y = fleet_rec_temp_k(c->d->rec, c->A[q]);
    }
    long i = c->row_i[r];
    gsl_vector_set(f, (size_t)r, c->w[q] * (y[i] - c->pred[i]));
  }
  size_t b = (size_t)c->nrow;
  for (int q = 0; q < c->nA; q++) {
    gsl_vector_set(f, b + 2 * (size_t)q, base_param(c, x, q, 0) / OFFSET_PRIOR_SD_K);
    gsl_vector_set(f, b + 2 * (size_t)q + 1, base_param(c, x, q, 1) / FRICTION_PRIOR_SD);
  }
  return GSL_SUCCESS;
}

static int fit_f(const gsl_vector *xv, void *user, gsl_vector *f) {
  return residuals_at(user, xv->data, f);
}

/* Finite-difference step of effect parameter k (a mechanism's, the onset in days, the type's
 * film factor). */
static double fd_step(const fitc *c, int k, double x) {
  if (c->has_onset && k == c->nm) return 1.0 / 24; /* an hour */
  double lo = TYPE_FILM_LO, hi = TYPE_FILM_HI;
  if (k < c->nm) lo = c->e.mech->param[k].lo, hi = c->e.mech->param[k].hi;
  /* 2 %, but 0.2 % of a film factor: one that the data can tell from 1 is a percent or two
   * off it, and a 2 % step would span the whole effect */
  double h = (c->kind == KIND_FILM ? 0.002 : 0.02) * fmax(fabs(x), 0.05 * (hi - lo));
  return x + h > hi ? -h : h;
}

static int fit_df(const gsl_vector *xv, void *user, gsl_matrix *J) {
  fitc *c = user;
  gsl_matrix_set_zero(J);
  diag_effect e;
  x_to_effect(c, xv->data, &e);
  slot *R;
  if (response_at(c, &e, type_film(c, xv->data), &R) < 0) return c->failed = 1, GSL_EFAILED;
  /* base parameters: offset (1) and friction factor (the type's sensitivity); a LIN
   * amplitude: its response per unit */
  for (long r = 0; r < c->nrow; r++) {
    int q = c->row_q[r], ty = cls_of(c->d, c->A[q]);
    long i = c->row_i[r];
    size_t jb = (size_t)(c->nx + 2 * q);
    gsl_matrix_set(J, (size_t)r, jb, -c->w[q]);
    gsl_matrix_set(J, (size_t)r, jb + 1, -c->w[q] * c->d->sens[ty][i]);
    if (c->kind == KIND_LIN) gsl_matrix_set(J, (size_t)r, 0, -c->w[q] * R->R[ty][i] / c->amp_ref);
  }
  size_t b = (size_t)c->nrow;
  for (int q = 0; q < c->nA; q++) {
    size_t jb = (size_t)(c->nx + 2 * q);
    gsl_matrix_set(J, b + 2 * (size_t)q, jb, 1 / OFFSET_PRIOR_SD_K);
    gsl_matrix_set(J, b + 2 * (size_t)q + 1, jb + 1, 1 / FRICTION_PRIOR_SD);
  }
  /* the other effect parameters (the onset, the type's film): forward differences */
  gsl_vector *f0 = gsl_vector_alloc(J->size1), *f1 = gsl_vector_alloc(J->size1);
  double xh[MAXP];
  int rc = f0 && f1 ? residuals_at(c, xv->data, f0) : GSL_ENOMEM;
  for (int k = c->kind == KIND_LIN ? 1 : 0; rc == GSL_SUCCESS && k < c->nx; k++) {
    memcpy(xh, xv->data, (size_t)c->np * sizeof *xh);
    double h = fd_step(c, k, xh[k]);
    xh[k] += h;
    rc = residuals_at(c, xh, f1);
    for (long r = 0; rc == GSL_SUCCESS && r < c->nrow; r++)
      gsl_matrix_set(J, (size_t)r, (size_t)k,
                     (gsl_vector_get(f1, (size_t)r) - gsl_vector_get(f0, (size_t)r)) / h);
  }
  if (f0) gsl_vector_free(f0);
  if (f1) gsl_vector_free(f1);
  if (rc == GSL_ENOMEM) c->failed = 1;
  return rc;
}

static void fitc_free(fitc *c) {
  for (int k = 0; k < 2; k++)
    for (int ty = 0; ty < NCL; ty++) free(c->sl[k].R[ty]), free(c->sl[k].Rc[ty]);
  free(c->pred), free(c->row_q), free(c->row_i);
  memset(c, 0, sizeof *c);
}

/* The candidate e (values and onset its start) on the diagnosis's current model, simulated on
 * worker w. */
static int fitc_init(fitc *c, diag_diagnosis *d, int w, const diag_effect *e, hb_error *err) {
  memset(c, 0, sizeof *c);
  c->d = d, c->wk = w, c->e = *e, c->err = err;
  c->kind = kind_of(e->mech);
  c->nm = e->mech->n_param, c->has_onset = e->mech->onset;
  c->nt = d->n_train;
  for (int s = 0; s < d->ns && c->nA < DIAG_MISMATCH_MAX_SENSORS; s++)
    if (diag_effect_applies(e, fleet_rec_sensor(d->rec, s))) c->A[c->nA++] = s;
  c->nT = c->nA;
  if (c->kind == KIND_FILM && c->nA) { /* the target's type's other sensors */
    fleet_car_type ty = fleet_rec_sensor(d->rec, c->A[0])->type;
    for (int s = 0; s < d->ns && c->nA < DIAG_MISMATCH_MAX_SENSORS; s++) {
      const fleet_sensor *se = fleet_rec_sensor(d->rec, s);
      if (se->type == ty && !diag_effect_applies(e, se)) c->A[c->nA++] = s, c->joint = 1;
    }
  }
  c->nx = c->nm + c->has_onset + c->joint;
  c->np = c->nx + 2 * c->nA;
  c->g0 = 1;
  c->amp_ref = e->value[0] > 0 ? e->value[0] : e->mech->param[0].def;
  int need[NCL] = {0};
  for (int q = 0; q < c->nA; q++) need[cls_of(d, c->A[q])] = 1;
  for (int k = 0; k < 2; k++)
    for (int ty = 0; ty < NCL; ty++)
      if (need[ty] && c->kind != KIND_LAG &&
          (!(c->sl[k].R[ty] = hb_calloc((size_t)c->nt, sizeof(double), err)) ||
           (c->joint && !(c->sl[k].Rc[ty] = hb_calloc((size_t)c->nt, sizeof(double), err)))))
        return HB_ERR_MEM;
  c->pred = hb_calloc((size_t)c->nt, sizeof *c->pred, err);
  c->row_q = hb_calloc((size_t)c->nt * (size_t)(c->nA ? c->nA : 1), sizeof *c->row_q, err);
  c->row_i = hb_calloc((size_t)c->nt * (size_t)(c->nA ? c->nA : 1), sizeof *c->row_i, err);
  if (!c->pred || !c->row_q || !c->row_i) return HB_ERR_MEM;
  for (int q = 0; q < c->nA; q++) {
    const double *y = fleet_rec_temp_k(d->rec, c->A[q]), *sim = d->sim[c->A[q]];
    for (long i = 0; i < c->nt; i++)
      if (isfinite(y[i]) && isfinite(sim[i])) c->row_q[c->nrow] = q, c->row_i[c->nrow++] = i;
    c->w[q] = 1;
  }
  return HB_OK;
}

/* sd and lag-1 autocorrelation of the demeaned y - pred (pred NULL: 0) over the valid
 * samples 0..n-1. */
static void resid_stats(long n, const double *y, const double *pred, double *sd, double *phi,
                        long *nv) {
  double s = 0, s2 = 0, sp = 0, sq = 0;
  long k = 0;
  for (long i = 0; i < n; i++) {
    double r = y[i] - (pred ? pred[i] : 0);
    if (isfinite(r)) s += r, k++;
  }
  double m = k ? s / (double)k : 0, prev = NAN;
  for (long i = 0; i < n; i++) {
    double r = y[i] - (pred ? pred[i] : 0) - m;
    if (!isfinite(r)) {
      prev = NAN;
      continue;
    }
    s2 += r * r;
    if (isfinite(prev)) sp += r * prev, sq += prev * prev;
    prev = r;
  }
  *sd = k > 1 ? sqrt(s2 / (double)(k - 1)) : NAN;
  *phi = sq > 0 ? clampd(sp / sq, 0, PHI_MAX) : 0;
  *nv = k;
}

/* (1 - phi) / (1 + phi): samples per effective sample. */
static double eff_frac(double phi) { return (1 - phi) / (1 + phi); }

/* Least squares of y on a shared coefficient of x plus an offset per sensor (rows grouped by
 * sensor q): the coefficient, and the explained and total (demeaned) sums of squares. With a
 * second shared regressor z (joint: the type's film response on every sensor; NULL: none)
 * its coefficient into *bz, the sum of squares x explains beyond z, the total over the
 * target's sensors. */
static double shared_slope(const fitc *c, const double *const *y, const double *const *x,
                           const double *const *z, double *bz, double *explained, double *total) {
  double sxy = 0, sxx = 0, syy = 0, sxz = 0, szz = 0, szy = 0;
  for (int q = 0; q < c->nA; q++) {
    double my = 0, mx = 0, mz = 0;
    long k = 0;
    for (long r = 0; r < c->nrow; r++)
      if (c->row_q[r] == q) {
        long i = c->row_i[r];
        my += y[q][i], mx += x[q][i], k++;
        if (z) mz += z[q][i];
      }
    if (!k) continue;
    my /= (double)k, mx /= (double)k, mz /= (double)k;
    for (long r = 0; r < c->nrow; r++)
      if (c->row_q[r] == q) {
        long i = c->row_i[r];
        double dy = y[q][i] - my, dx = x[q][i] - mx;
        sxy += dx * dy, sxx += dx * dx;
        if (q < c->nT) syy += dy * dy;
        if (!z) continue;
        double dz = z[q][i] - mz;
        sxz += dx * dz, szz += dz * dz, szy += dz * dy;
      }
  }
  *total = syy, *bz = 0;
  if (!z) {
    double b = sxx > 0 ? sxy / sxx : 0;
    *explained = sxx > 0 ? b * sxy : 0;
    return b;
  }
  double det = sxx * szz - sxz * sxz;
  if (!(det > 1e-12 * sxx * szz) || !(szz > 0)) return *explained = 0, 0;
  double b = (szz * sxy - sxz * szy) / det;
  *bz = (sxx * szy - sxz * sxy) / det;
  *explained = b * (sxy - sxz * szy / szz);
  return b;
}

/* Each affected sensor's response to e (its prediction at zero base changes minus its
 * simulation) over the training part into xr (nA x nt). */
static int response_columns(fitc *c, const diag_effect *e, double *xr) {
  slot *R = NULL;
  if (response_at(c, e, 1, &R) < 0) return c->err->code < 0 ? c->err->code : HB_ERR_NUMERIC;
  double x0[MAXP] = {0};
  if (c->joint) x0[type_film_ix(c)] = 1;
  for (int q = 0; q < c->nA; q++) {
    double *xq = xr + (size_t)q * (size_t)c->nt;
    predict(c, e, R, x0, q, xq);
    const double *sim = c->d->sim[c->A[q]];
    for (long i = 0; i < c->nt; i++) xq[i] -= sim[i];
  }
  return HB_OK;
}

/* The linearised ranking fit (head of this file): the start values into c->e, the score, and
 * the row weights from its residuals. 0 when the response has the wrong sign. */
static int screen(fitc *c, double *score, int *responds, hb_error *err) {
  *responds = 0;
  diag_diagnosis *d = c->d;
  const double *y[DIAG_MISMATCH_MAX_SENSORS], *x[DIAG_MISMATCH_MAX_SENSORS];
  double *buf = hb_calloc((size_t)c->nt * (size_t)(2 * c->nA + 1), sizeof *buf, err);
  if (!buf) return HB_ERR_MEM;
  double *yr = buf, *xr = buf + (size_t)c->nt * (size_t)c->nA;
  /* joint: the type's response (the target's first sensor's), the second regressor of every
   * sensor */
  double *zr = xr + (size_t)c->nt * (size_t)c->nA;
  const double *z[DIAG_MISMATCH_MAX_SENSORS];
  for (int q = 0; q < c->nA; q++) {
    z[q] = zr;
    const double *rec = fleet_rec_temp_k(d->rec, c->A[q]), *sim = d->sim[c->A[q]];
    for (long i = 0; i < c->nt; i++) yr[(size_t)q * (size_t)c->nt + (size_t)i] = rec[i] - sim[i];
    y[q] = yr + (size_t)q * (size_t)c->nt;
    x[q] = xr + (size_t)q * (size_t)c->nt;
  }
  /* trial values: a LIN amplitude at its start, a film factor and a time constant on a
   * grid; an onset at the mismatch's start when inside the training part, and at every
   * whole day of it (a change the calibration partly absorbed is located late) */
  static const double films[] = {0.8, 1.25}, taus[] = {120, 600, 1800};
  const double *grid = c->kind == KIND_FILM ? films : (c->kind == KIND_LAG ? taus : NULL);
  int ng = c->kind == KIND_FILM ? 2 : (c->kind == KIND_LAG ? 3 : 1);
  const double *ts = fleet_rec_time_s(d->rec);
  double onsets[16];
  int no = 0;
  if (c->has_onset) {
    if (c->e.onset_s < ts[c->nt - 1] - 6 * 3600) onsets[no++] = c->e.onset_s;
    for (double t = ts[0] + DAY_S; t < ts[c->nt - 1] - 6 * 3600 && no < 16; t += DAY_S)
      onsets[no++] = t;
  }
  if (!no) onsets[no++] = c->has_onset ? ts[0] : c->e.onset_s;
  double best = -1, best_b = 0, best_bz = 0, best_v = c->e.value[0], best_on = onsets[0], tot = 0;
  int rc = HB_OK;
  for (int g = 0; g < ng * no && rc == HB_OK; g++) {
    diag_effect e = c->e;
    if (grid) e.value[0] = grid[g % ng];
    e.onset_s = onsets[g / ng];
    rc = response_columns(c, &e, xr);
    if (rc < 0) break;
    if (c->joint) memcpy(zr, xr, (size_t)c->nt * sizeof *zr);
    double ex, bz, b = shared_slope(c, y, x, c->joint ? z : NULL, &bz, &ex, &tot);
    for (int q = 0; q < c->nA && !*responds; q++)
      for (long i = 0; i < c->nt && !*responds; i++) *responds = fabs(x[q][i]) > 1e-3;
    if (b > 0 && ex > best)
      best = ex, best_b = b, best_bz = bz, best_v = e.value[0], best_on = e.onset_s;
  }
  c->e.onset_s = best_on;
  if (rc == HB_OK && best > 0 && (c->kind != KIND_LIN || no > 1)) {
    /* the best trial's fitted response again, for the row weights below */
    diag_effect e = c->e;
    e.value[0] = best_v;
    rc = response_columns(c, &e, xr);
    if (rc == HB_OK && c->joint) memcpy(zr, xr, (size_t)c->nt * sizeof *zr);
  }
  if (rc == HB_OK) {
    const diag_mech_param *p = &c->e.mech->param[0];
    /* the value the ranking fit implies: a LIN amplitude and a short lag (tau T' for tau
     * small against the heating's time scale) scale with the slope */
    double v = c->kind == KIND_FILM ? 1 + best_b * (best_v - 1) : best_b * best_v;
    double span = p->hi - p->lo;
    /* joint, linearised: the target's films (b + bz)(v - 1), the type's bz (v - 1) */
    if (c->joint)
      c->g0 = clampd(1 + best_bz * (best_v - 1), TYPE_FILM_LO + 0.01, TYPE_FILM_HI - 0.01);
    if (best > 0 && !(v >= p->lo)) best = -3; /* below the mechanism's smallest value */
    c->e.value[0] = clampd(v, p->lo + 0.01 * span, p->hi - 0.01 * span);
    if (c->kind == KIND_LIN) { /* the reference amplitude moves: the responses scale with it */
      double f = c->e.value[0] / c->amp_ref;
      for (int k = 0; k < 2; k++)
        for (int ty = 0; ty < NCL && c->sl[k].valid; ty++)
          for (long i = 0; c->sl[k].R[ty] && i < c->nt; i++) c->sl[k].R[ty][i] *= f;
      c->amp_ref = c->e.value[0];
    }
    *score = best == -3 ? -3 : (best > 0 && tot > 0 ? best / tot : 0);
    /* row weights from the residuals of the ranking fit: sqrt((1 - phi) / (1 + phi)) / sd */
    for (int q = 0; q < c->nA; q++) {
      double *fit = xr + (size_t)q * (size_t)c->nt, sd, phi;
      long nv;
      for (long i = 0; i < c->nt; i++) fit[i] = best > 0 ? best_b * fit[i] + best_bz * z[q][i] : 0;
      resid_stats(c->nt, y[q], fit, &sd, &phi, &nv);
      c->w[q] = sd > 0 ? sqrt(eff_frac(phi)) / sd : 1;
    }
  }
  free(buf);
  return rc;
}

/* ---- the fit and the tests ---------------------------------------------------------------- */

static int run_nls(fitc *c, double *x, gsl_matrix *cov, int *iters) {
  size_t N = (size_t)c->nrow + 2 * (size_t)c->nA, p = (size_t)c->np;
  gsl_multifit_nlinear_fdf fdf = {.f = fit_f, .df = fit_df, .n = N, .p = p, .params = c};
  gsl_multifit_nlinear_parameters par = gsl_multifit_nlinear_default_parameters();
  gsl_multifit_nlinear_workspace *w =
      gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &par, N, p);
  if (!w) return hb_fail(c->err, HB_ERR_MEM, "diagnose: no memory for a %zu x %zu fit", N, p);
  gsl_vector_view xv = gsl_vector_view_array(x, p);
  int st = gsl_multifit_nlinear_init(&xv.vector, &fdf, w), it = 0, info;
  for (; st == GSL_SUCCESS && it < FIT_MAX_ITER; it++) {
    st = gsl_multifit_nlinear_iterate(w);
    if (st == GSL_ENOPROG) {
      st = GSL_SUCCESS;
      break;
    }
    if (st == GSL_SUCCESS && gsl_multifit_nlinear_test(1e-5, 1e-8, 0, &info, w) == GSL_SUCCESS) {
      it++;
      break;
    }
  }
  int rc = HB_OK;
  if (c->failed)
    rc = c->err->code < 0 ? c->err->code : HB_ERR_NUMERIC;
  else if (st != GSL_SUCCESS)
    rc =
        hb_fail(c->err, HB_ERR_NUMERIC, "diagnose: fit of %s: %s", c->e.mech->id, gsl_strerror(st));
  if (rc == HB_OK) {
    memcpy(x, gsl_multifit_nlinear_position(w)->data, p * sizeof *x);
    gsl_multifit_nlinear_covar(gsl_multifit_nlinear_jac(w), 1e-12, cov);
    *iters = it;
  }
  gsl_multifit_nlinear_free(w);
  return rc;
}

/* The base model refitted on the affected sensors (offset and friction factor each, with the
 * priors: two linear equations per sensor): its training residuals into res (nA x nt), the
 * refitted offset and friction factor change of sensor q into off[q], fr[q]. */
static void base_refit(const fitc *c, double *res, double *off_k, double *fr_d) {
  const diag_diagnosis *d = c->d;
  for (int q = 0; q < c->nA; q++) {
    int s = c->A[q], ty = cls_of(d, s);
    const double *y = fleet_rec_temp_k(d->rec, s), *sim = d->sim[s], *g = d->sens[ty];
    double a11 = 1 / (OFFSET_PRIOR_SD_K * OFFSET_PRIOR_SD_K), a12 = 0,
           a22 = 1 / (FRICTION_PRIOR_SD * FRICTION_PRIOR_SD), b1 = 0, b2 = 0;
    double w2 = c->w[q] * c->w[q];
    for (long i = 0; i < c->nt; i++) {
      double r = y[i] - sim[i];
      if (!isfinite(r)) continue;
      a11 += w2, a12 += w2 * g[i], a22 += w2 * g[i] * g[i], b1 += w2 * r, b2 += w2 * g[i] * r;
    }
    double det = a11 * a22 - a12 * a12, off = (a22 * b1 - a12 * b2) / det,
           fr = (a11 * b2 - a12 * b1) / det;
    for (long i = 0; i < c->nt; i++)
      res[(size_t)q * (size_t)c->nt + (size_t)i] = y[i] - sim[i] - off - fr * g[i];
    off_k[q] = off, fr_d[q] = fr;
  }
}

static double sumsq(long n, const double *r, long *k) {
  double s = 0;
  for (long i = 0; i < n; i++)
    if (isfinite(r[i])) s += r[i] * r[i], (*k)++;
  return s;
}

static double ljung_box_q(long n, const double *r) {
  diag_whiteness w;
  hb_error e = {0};
  return diag_ljung_box(r, n, LB_LAGS, 0, &w, &e) == HB_OK ? w.stat : NAN;
}

/* Full-record predictions of the affected sensors at x into full (nA x n). */
static int predict_full(fitc *c, const double *x, double *full, hb_error *err) {
  diag_diagnosis *d = c->d;
  diag_effect e;
  x_to_effect(c, x, &e);
  double *R[NCL] = {NULL}, *Rc[NCL] = {NULL};
  int rc = HB_OK;
  if (c->kind != KIND_LAG) {
    for (int ty = 0; ty < NCL && rc == HB_OK; ty++)
      if ((c->sl[0].R[ty] && !(R[ty] = hb_calloc((size_t)d->n, sizeof(double), err))) ||
          (c->sl[0].Rc[ty] && !(Rc[ty] = hb_calloc((size_t)d->n, sizeof(double), err))))
        rc = HB_ERR_MEM;
    if (rc == HB_OK) rc = shape_responses(c, &e, type_film(c, x), d->n, R, Rc);
  }
  for (int q = 0; rc == HB_OK && q < c->nA; q++) {
    int s = c->A[q], ty = cls_of(d, s);
    double *p = full + (size_t)q * (size_t)d->n, doff = base_param(c, x, q, 0),
           dfr = base_param(c, x, q, 1);
    for (long i = 0; i < d->n; i++) p[i] = d->sim[s][i] + dfr * d->sens[ty][i];
    if (c->kind == KIND_LAG) fleet_sensor_lag(d->n, fleet_rec_time_s(d->rec), e.value[0], p);
    const double *r = (q < c->nT ? R : Rc)[ty];
    for (long i = 0; i < d->n; i++) p[i] += doff + (r ? r[i] : 0);
  }
  for (int ty = 0; ty < NCL; ty++) free(R[ty]), free(Rc[ty]);
  return rc;
}

static void param_name(const fitc *c, int k, char *buf, size_t n) {
  if (k < c->nm)
    snprintf(buf, n, "%s", c->e.mech->param[k].key);
  else if (k == c->nm && c->has_onset)
    snprintf(buf, n, "onset");
  else if (k < c->nx)
    snprintf(buf, n, "%s installation factor",
             fleet_car_type_name(fleet_rec_sensor(c->d->rec, c->A[0])->type));
  else {
    int j = k - c->nx;
    snprintf(buf, n, "%s %s", fleet_rec_sensor(c->d->rec, c->A[j / 2])->id,
             j % 2 ? "friction" : "offset");
  }
}

/* Sums for the RMSE of y - p over samples a..b-1 where both are finite and the effect acts:
 * |eff| above a tenth of its largest value on the sensor (the held-out error is measured
 * where the mechanism acts: a sun at noon, brakes while braking, a flat after its onset;
 * nights at standstill would dilute any effect into the sensor noise). With block_s > 0 the
 * sums are of the residual's means over blocks of block_s from ts[a] (a block with fewer than
 * half the samples of a full one left out): ss / k the mean square of the block means. The
 * raw sums over the same samples into *ss_raw, *k_raw. */
static void rmse_where(const double *y, const double *p, const double *eff, const double *ts,
                       long a, long b, double block_s, double *ss, long *k, double *ss_raw,
                       long *k_raw) {
  double mx = 0, dt = b - a > 1 ? (ts[b - 1] - ts[a]) / (double)(b - a - 1) : 60;
  for (long i = a; i < b; i++)
    if (isfinite(eff[i])) mx = fmax(mx, fabs(eff[i]));
  long need = block_s > 0 ? (long)ceil(0.5 * block_s / dt) : 1, m = 0;
  double sum = 0, blk = -1;
  for (long i = a; i <= b; i++) {
    double bi = i < b && block_s > 0 ? floor((ts[i] - ts[a]) / block_s) : (double)i;
    if (i == b || bi != blk) { /* close the block */
      if (m >= need) *ss += (sum / (double)m) * (sum / (double)m), (*k)++;
      sum = 0, m = 0, blk = bi;
    }
    if (i == b) break;
    double r = y[i] - p[i];
    if (isfinite(r) && fabs(eff[i]) > 0.1 * mx) sum += r, m++, *ss_raw += r * r, (*k_raw)++;
  }
}

/* The identifiability test: standard errors, correlations, bounds. "" when it passes. */
static void identifiable(const fitc *c, const double *x, const gsl_matrix *cov, double scale,
                         diag_candidate *out, char *why, size_t nw) {
  const diag_fit_opts *o = c->d->o;
  why[0] = 0;
  out->max_corr = out->max_corr_tested = 0, out->max_corr_with[0] = 0;
  char tested_with[48] = "";
  for (int k = 0; k < c->nm + c->has_onset; k++) {
    double se = sqrt(fmax(gsl_matrix_get(cov, (size_t)k, (size_t)k), 0) * scale);
    for (int j = 0; j < c->np; j++) {
      if (j == k) continue;
      double cj = gsl_matrix_get(cov, (size_t)j, (size_t)j),
             ck = gsl_matrix_get(cov, (size_t)k, (size_t)k);
      double r = cj > 0 && ck > 0 ? gsl_matrix_get(cov, (size_t)k, (size_t)j) / sqrt(cj * ck) : 0;
      if (fabs(r) > out->max_corr) {
        out->max_corr = fabs(r);
        param_name(c, j, out->max_corr_with, sizeof out->max_corr_with);
      }
      /* the sensors' offsets and friction factors (j >= nx) are random effects with the
       * calibration's priors, not new parameters: the covariance, and so se above, already
       * carries the trade-off with them (the data's information and the prior's), so a
       * correlation with one is reported, not tested */
      if (j < c->nx && fabs(r) > out->max_corr_tested) {
        out->max_corr_tested = fabs(r);
        param_name(c, j, tested_with, sizeof tested_with);
      }
    }
    char name[64];
    param_name(c, k, name, sizeof name);
    if (k < c->nm) {
      const diag_mech_param *p = &c->e.mech->param[k];
      double v = out->effect.value[k];
      out->se[k] = se;
      double tol = 1e-3 * (p->hi - p->lo);
      if (!why[0] && (x[k] <= p->lo + tol || x[k] >= p->hi - tol))
        snprintf(why, nw, "identifiability: %s = %.4g %s at its bound", name, v, p->unit),
            out->at_bound = 1;
      /* a film factor's effect is its departure from 1, the others' their value */
      int film = kind_of(c->e.mech) == KIND_FILM && k == 0;
      double size = film ? fabs(v - 1) : fabs(v);
      if (!why[0] && !(se < o->se_rel_max * size))
        snprintf(why, nw,
                 "identifiability: %s = %.4g +- %.2g %s (standard error %.0f %% of the %s, "
                 "limit %.0f %%)",
                 name, v, se, p->unit, 100 * se / size, film ? "departure from 1" : "value",
                 100 * o->se_rel_max);
    } else {
      out->onset_se_s = se * DAY_S;
      if (!why[0] && !(out->onset_se_s < o->onset_se_max_s))
        snprintf(why, nw, "identifiability: onset +- %.2g days (limit %.2g)", se,
                 o->onset_se_max_s / DAY_S);
    }
  }
  if (!why[0] && out->max_corr_tested > o->corr_max)
    snprintf(why, nw, "identifiability: correlation %.3f with %s (limit %.2f)",
             out->max_corr_tested, tested_with, o->corr_max);
}

/* The tests of the head of this file on the fit x (covariance cov of the weighted problem),
 * the full-record predictions into full (nA x n); the outcome into out. */
static int evaluate(fitc *c, const double *x, const gsl_matrix *cov, double *full,
                    diag_candidate *out, hb_error *err) {
  diag_diagnosis *d = c->d;
  const diag_fit_opts *o = d->o;
  x_to_effect(c, x, &out->effect);
  HB_CALL(predict_full(c, x, full, err));
  size_t nt = (size_t)c->nt;
  double *res0 = hb_calloc(nt * (size_t)c->nA * 2 + (size_t)d->n, sizeof *res0, err);
  if (!res0) return HB_ERR_MEM;
  double *res1 = res0 + nt * (size_t)c->nA, *eff = res1 + nt * (size_t)c->nA;
  double *p0 = hb_calloc((size_t)d->n, sizeof *p0, err);
  if (!p0) {
    free(res0);
    return HB_ERR_MEM;
  }
  double off0[DIAG_MISMATCH_MAX_SENSORS], fr0[DIAG_MISMATCH_MAX_SENSORS];
  base_refit(c, res0, off0, fr0);
  double ss0 = 0, ss1 = 0, neff = 0, sh0 = 0, sh1 = 0, chi2 = 0, sr0 = 0, sr1 = 0;
  long kt = 0, kh = 0, kr = 0;
  out->lb_before = out->lb_after = 0;
  for (int q = 0; q < c->nA; q++) {
    int s = c->A[q];
    const double *y = fleet_rec_temp_k(d->rec, s), *p = full + (size_t)q * (size_t)d->n;
    double *r1 = res1 + (size_t)q * nt, *r0 = res0 + (size_t)q * nt;
    for (size_t i = 0; i < nt; i++) {
      r1[i] = y[i] - p[i];
      if (!isfinite(r1[i]) || !isfinite(r0[i])) r0[i] = r1[i] = NAN;
    }
    long k = 0, k1 = 0;
    ss0 += sumsq(c->nt, r0, &k), ss1 += sumsq(c->nt, r1, &k1);
    kt += k;
    double sd, phi;
    long nv;
    resid_stats(c->nt, r1, NULL, &sd, &phi, &nv);
    neff += (double)nv * eff_frac(phi);
    chi2 += c->w[q] * c->w[q] * sumsq(c->nt, r1, &k1);
    out->lb_before += ljung_box_q(c->nt, r0);
    out->lb_after += ljung_box_q(c->nt, r1);
    /* the mechanism's own part of the prediction: without the refitted base parameters */
    int ty = cls_of(d, s);
    double doff = base_param(c, x, q, 0), dfr = base_param(c, x, q, 1);
    for (long i = 0; i < d->n; i++) eff[i] = p[i] - d->sim[s][i] - doff - dfr * d->sens[ty][i];
    /* held out, the model without the effect is the same refit as in ΔBIC: the candidate's
     * fit refits the sensor's offset and friction factor, and so must its rival */
    for (long i = 0; i < d->n; i++) p0[i] = d->sim[s][i] + off0[q] + fr0[q] * d->sens[ty][i];
    long kb = 0, ka = 0, krb = 0, kra = 0;
    const double *ts = fleet_rec_time_s(d->rec);
    rmse_where(y, p0, eff, ts, c->nt, d->n, o->held_block_s, &sh0, &kb, &sr0, &krb);
    rmse_where(y, p, eff, ts, c->nt, d->n, o->held_block_s, &sh1, &ka, &sr1, &kra);
    kh += kb, kr += krb;
  }
  free(res0), free(p0);
  int kpar = c->nx; /* the type's film factor too: the model without refits no such factor */
  out->n_obs = kt;
  out->n_eff = neff;
  out->rmse_train_before_k = kt ? sqrt(ss0 / (double)kt) : NAN;
  out->rmse_train_after_k = kt ? sqrt(ss1 / (double)kt) : NAN;
  out->rmse_held_before_k = kh ? sqrt(sh0 / (double)kh) : NAN;
  out->rmse_held_after_k = kh ? sqrt(sh1 / (double)kh) : NAN; /* the same samples */
  out->rmse_held_sample_before_k = kr ? sqrt(sr0 / (double)kr) : NAN;
  out->rmse_held_sample_after_k = kr ? sqrt(sr1 / (double)kr) : NAN;
  out->delta_bic = neff > 1 && ss0 > 0 && ss1 > 0 ? neff * log(ss1 / ss0) + kpar * log(neff) : NAN;
  if (c->e.mech->id[0] == 'w') out->flat_mm = diag_flat_length_mm(out->effect.value[0]);
  /* the covariance of the weighted problem, scaled by chi2 / (n_eff - p) */
  double dof = neff - c->np, scale = dof > 1 ? chi2 / dof : 1;
  char why[200] = "";
  if (!(out->delta_bic <= o->dbic_max))
    snprintf(why, sizeof why, "model selection: ΔBIC %+.1f (needs <= %g; n_eff %.0f)",
             out->delta_bic, o->dbic_max, neff);
  else if (kh == 0)
    snprintf(why, sizeof why, "held-out data: none for these sensors");
  else if (!(out->rmse_held_after_k <= (1 - o->held_gain_min) * out->rmse_held_before_k))
    snprintf(why, sizeof why, "held-out RMSE%s %.3f -> %.3f K (needs a %.0f %% fall)",
             o->held_block_s > 0 ? " of block means" : "", out->rmse_held_before_k,
             out->rmse_held_after_k, 100 * o->held_gain_min);
  char idw[200];
  identifiable(c, x, cov, scale, out, idw, sizeof idw);
  out->type_film_factor = out->type_film_factor_se = NAN;
  if (c->joint) {
    size_t ig = (size_t)type_film_ix(c);
    out->type_film_factor = type_film(c, x);
    out->type_film_factor_se = sqrt(fmax(gsl_matrix_get(cov, ig, ig), 0) * scale);
  }
  if (!why[0] && idw[0]) snprintf(why, sizeof why, "%s", idw);
  if (!why[0] && !(out->lb_after <= (1 + o->whiteness_tol) * out->lb_before))
    snprintf(why, sizeof why, "whiteness: Ljung-Box Q %.0f -> %.0f (may rise by %.0f %%)",
             out->lb_before, out->lb_after, 100 * o->whiteness_tol);
  snprintf(out->failed, sizeof out->failed, "%s", why);
  out->accepted = !why[0];
  return HB_OK;
}

/* ---- candidates ------------------------------------------------------------------------- */

/* The target of scope sc holding every sensor of m into e (and its at= name); 0 when none. */
static int target_for(diag_scope sc, const diag_mismatch *m, const fleet_rec *rec, diag_effect *e,
                      char *name, size_t nn) {
  const fleet_sensor *a = fleet_rec_sensor(rec, m->sensor[0]);
  int same_car = 1, same_ws = 1, same_bogie = 1, same_type = 1, same_side = 1;
  for (int q = 1; q < m->n_sensors; q++) {
    const fleet_sensor *b = fleet_rec_sensor(rec, m->sensor[q]);
    int car = !strcmp(a->car, b->car);
    same_car &= car, same_ws &= car && a->wheelset == b->wheelset;
    same_bogie &= car && (a->wheelset + 1) / 2 == (b->wheelset + 1) / 2;
    same_type &= a->type == b->type, same_side &= a->bearing == b->bearing;
  }
  e->scope = sc;
  snprintf(e->car, sizeof e->car, "%s", a->car);
  e->wheelset = a->wheelset, e->bearing = a->bearing, e->bogie = (a->wheelset + 1) / 2;
  e->type = a->type;
  switch (sc) {
    case DIAG_SCOPE_BEARING:
      return m->n_sensors == 1 ? (snprintf(name, nn, "%s", a->id), 1) : 0;
    case DIAG_SCOPE_AXLE:
      return same_ws ? (snprintf(name, nn, "%s:%d", a->car, a->wheelset), 1) : 0;
    case DIAG_SCOPE_BOGIE:
      return same_bogie ? (snprintf(name, nn, "%s:bogie%d", a->car, e->bogie), 1) : 0;
    case DIAG_SCOPE_CAR:
      return same_car ? (snprintf(name, nn, "%s", a->car), 1) : 0;
    case DIAG_SCOPE_CAR_TYPE:
      return same_type ? (snprintf(name, nn, "%s", fleet_car_type_name(a->type)), 1) : 0;
    case DIAG_SCOPE_SIDE:
      return same_side ? (snprintf(name, nn, "bearing%d", a->bearing), 1) : 0;
    default:
      return snprintf(name, nn, "train"), 1;
  }
}

static int same_candidate(const diag_candidate *a, const diag_effect *e, const char *target) {
  return a->effect.mech == e->mech && !strcmp(a->target, target);
}

static int push_tried(diag_diagnosis *d, const diag_candidate *c, hb_error *err) {
  HB_CALL(hb_grow((void **)&d->tried, &d->cap, d->ntried + 1, sizeof *d->tried, err));
  d->tried[d->ntried++] = *c;
  return HB_OK;
}

/* Fits candidate c (ranked, its start in f->e) and tests it; full (nA x n) the predictions. */
static int fit_candidate(fitc *f, diag_candidate *c, double *full, hb_error *err) {
  double x[MAXP] = {0};
  for (int k = 0; k < f->nm; k++) x[k] = f->e.value[k];
  if (f->has_onset) x[f->nm] = f->e.onset_s / DAY_S;
  if (f->joint) x[type_film_ix(f)] = f->g0;
  gsl_matrix *cov = gsl_matrix_alloc((size_t)f->np, (size_t)f->np);
  if (!cov) return hb_fail(err, HB_ERR_MEM, "diagnose: no memory");
  int rc = run_nls(f, x, cov, &c->iterations);
  if (rc == HB_ERR_NUMERIC) { /* a fit that fails is a rejection, not an error */
    snprintf(c->failed, sizeof c->failed, "fit: %.190s", err->msg);
    err->code = 0, err->msg[0] = 0;
    gsl_matrix_free(cov);
    return HB_OK;
  }
  if (rc == HB_OK) {
    c->fitted = 1;
    rc = evaluate(f, x, cov, full, c, err);
  }
  gsl_matrix_free(cov);
  return rc;
}

static void log_candidate(const diag_diagnosis *d, const diag_candidate *c) {
  if (!d->o->log) return;
  char where[32] = "scan";
  if (c->mismatch >= 0) snprintf(where, sizeof where, "mismatch %d", c->mismatch + 1);
  fprintf(d->o->log, "diagnose: step %d, %s: %s at %s: score %.3f", c->step + 1, where,
          c->effect.mech->id, c->target, c->score);
  if (c->fitted) {
    fprintf(d->o->log, ", %s = %.4g +- %.2g %s", c->effect.mech->param[0].key, c->effect.value[0],
            c->se[0], c->effect.mech->param[0].unit);
    if (c->effect.mech->onset) fprintf(d->o->log, ", onset day %.2f", c->effect.onset_s / DAY_S);
    fprintf(d->o->log, ", ΔBIC %+.1f, held-out RMSE %.3f -> %.3f K", c->delta_bic,
            c->rmse_held_before_k, c->rmse_held_after_k);
  }
  fprintf(d->o->log, ": %s", c->accepted ? "ACCEPTED" : c->failed);
  if (c->same_as_step >= 0) fprintf(d->o->log, " (the fit of step %d)", c->same_as_step + 1);
  fputc('\n', d->o->log);
}

static int by_score(const void *a, const void *b) {
  double x = ((const diag_candidate *)a)->score, y = ((const diag_candidate *)b)->score;
  return x < y ? 1 : (x > y ? -1 : 0);
}

/* Is (mechanism, target) new in this step (not among its nc candidates so far: a step's are
 * all collected before any is tried) and not accepted before? */
static int fresh(const diag_diagnosis *d, const diag_candidate *cand, int nc,
                 const diag_candidate *c) {
  for (int j = 0; j < d->neff; j++)
    if (same_candidate(&d->eff[j], &c->effect, c->target)) return 0;
  for (int j = 0; j < nc; j++)
    if (same_candidate(&cand[j], &c->effect, c->target)) return 0;
  return 1;
}

static diag_candidate new_candidate(const diag_mech *me, int step, int mi) {
  diag_candidate c = {
      .step = step, .mismatch = mi, .onset_se_s = NAN, .flat_mm = NAN, .same_as_step = -1};
  c.effect.mech = me;
  for (int j = 0; j < me->n_param; j++) c.effect.value[j] = me->param[j].def;
  return c;
}

/* A film factor on every sensor of a car type (airflow_shielding on the only car of its
 * type) is the type's installation factor, a base parameter the calibration fits: not a
 * candidate. Offered, it took up what the calibration, fitted before the accepted effects,
 * had left on the type (1.005 on the trailer after a flat and the sun were accepted). */
static int film_on_whole_type(const diag_diagnosis *d, const diag_candidate *c) {
  if (kind_of(c->effect.mech) != KIND_FILM) return 0;
  int in = 0, ty = -1;
  for (int s = 0; s < d->ns; s++)
    if (diag_effect_applies(&c->effect, fleet_rec_sensor(d->rec, s)))
      in++, ty = (int)fleet_rec_sensor(d->rec, s)->type;
  for (int s = 0; in && s < d->ns; s++) {
    const fleet_sensor *se = fleet_rec_sensor(d->rec, s);
    if ((int)se->type == ty && !diag_effect_applies(&c->effect, se)) return 0;
  }
  return in > 0;
}

#define MAX_CAND 160                                          /* per batch */
#define MAX_BATCH (DIAG_MAX_MISMATCH + DIAG_MAX_SUSPECTS + 1) /* mismatches, suspects, scan */
/* The candidates for mismatch m (index mi): every implemented mechanism at every scope it
 * allows whose target holds all of m's sensors, its onset at m's start; written after the
 * step's off candidates so far (all), new against them. */
static int candidates_for(const diag_diagnosis *d, int step, int mi, const diag_mismatch *m,
                          diag_candidate *all, int off) {
  int nc = 0;
  diag_candidate *cand = all + off;
  for (int k = 0; k < diag_mech_count(); k++) {
    const diag_mech *me = diag_mech_get(k);
    if (!me->implemented) continue;
    for (int sc = 0; sc < DIAG_NSCOPE && nc < MAX_CAND; sc++) {
      if (!(me->scopes & (1u << sc))) continue;
      diag_candidate c = new_candidate(me, step, mi);
      if (!target_for((diag_scope)sc, m, d->rec, &c.effect, c.target, sizeof c.target)) continue;
      c.effect.onset_s = me->onset ? fmax(m->start_s, fleet_rec_time_s(d->rec)[0]) : 0;
      if (!film_on_whole_type(d, &c) && fresh(d, all, off + nc, &c)) cand[nc++] = c;
    }
  }
  return nc;
}

/* The scan (mi = -1): every mechanism acting from the start at every target of the train
 * (a target per sensor and scope: its bearing, axle, bogie, car, type, side). Such effects
 * have no onset for compare's localisation to find; every sensor of a type shares the
 * response, so the scan costs a few simulations per mechanism. */
static int candidates_scan(const diag_diagnosis *d, int step, diag_candidate *all, int off) {
  int nc = 0;
  diag_candidate *cand = all + off;
  for (int k = 0; k < diag_mech_count(); k++) {
    const diag_mech *me = diag_mech_get(k);
    if (!me->implemented || me->onset) continue;
    for (int sc = 0; sc < DIAG_NSCOPE; sc++) {
      if (!(me->scopes & (1u << sc))) continue;
      for (int s = 0; s < d->ns && nc < MAX_CAND; s++) {
        diag_mismatch one = {.n_sensors = 1};
        one.sensor[0] = s;
        diag_candidate c = new_candidate(me, step, -1);
        if (!target_for((diag_scope)sc, &one, d->rec, &c.effect, c.target, sizeof c.target))
          continue;
        if (!film_on_whole_type(d, &c) && fresh(d, all, off + nc, &c)) cand[nc++] = c;
      }
    }
  }
  return nc;
}

/* ---- candidates on the workers ----------------------------------------------------------
 * Ranking and fitting candidates are independent of each other: d->nworker threads take
 * them in turn, each simulating on its own worker of the train (fleet_train_add_worker). The
 * responses are deterministic, so the outcome does not depend on which thread took which. */

typedef struct pool {
  diag_diagnosis *d;
  diag_candidate *cand;
  const int *idx; /* the candidates to do: cand[idx[k]], k < n */
  int n, next;
  double *const *full; /* per k: nA x n predictions (fits only) */
  int fit;             /* 0: rank, 1: fit and test */
} pool;

typedef struct pool_worker {
  pool *p;
  int w, rc;
  hb_error err;
} pool_worker;

/* Rank candidate c on worker w: its score, sensors and start values. */
static int rank_one(diag_diagnosis *d, int w, diag_candidate *c, hb_error *err) {
  int responds = 1;
  fitc f;
  int rc = fitc_init(&f, d, w, &c->effect, err);
  if (rc == HB_OK && f.nA == 0)
    c->score = -1;
  else if (rc == HB_OK)
    rc = screen(&f, &c->score, &responds, err);
  c->n_sensors = f.nA, c->n_target = f.nT;
  memcpy(c->sensor, f.A, sizeof f.A);
  c->type_film_factor = c->type_film_factor_se = NAN;
  if (rc == HB_OK) c->effect = f.e;
  if (rc == HB_OK && !responds) c->score = -2;
  fitc_free(&f);
  return rc;
}

/* Fit and test ranked candidate c on worker w (the ranking's start values and row weights
 * again), its predictions into full (nA x n). */
static int fit_one(diag_diagnosis *d, int w, diag_candidate *c, double *full, hb_error *err) {
  fitc f;
  int rc = fitc_init(&f, d, w, &c->effect, err);
  if (rc == HB_OK) {
    double sc;
    int rs;
    rc = screen(&f, &sc, &rs, err);
  }
  if (rc == HB_OK) rc = fit_candidate(&f, c, full, err);
  fitc_free(&f);
  return rc;
}

static void *pool_thread(void *arg) {
  pool_worker *pw = arg;
  pool *p = pw->p;
  for (;;) {
    pthread_mutex_lock(&p->d->lock);
    int k = p->next < p->n ? p->next++ : -1;
    pthread_mutex_unlock(&p->d->lock);
    if (k < 0) break;
    diag_candidate *c = &p->cand[p->idx[k]];
    pw->rc =
        p->fit ? fit_one(p->d, pw->w, c, p->full[k], &pw->err) : rank_one(p->d, pw->w, c, &pw->err);
    if (pw->rc < 0) {
      pthread_mutex_lock(&p->d->lock);
      p->next = p->n; /* the other thread stops at its next candidate */
      pthread_mutex_unlock(&p->d->lock);
      break;
    }
  }
  return NULL;
}

/* Ranks (fit 0) or fits (fit 1) the candidates cand[idx[0..n-1]] on d->nworker threads. */
static int pool_run(diag_diagnosis *d, diag_candidate *cand, const int *idx, int n,
                    double *const *full, int fit, hb_error *err) {
  pool p = {.d = d, .cand = cand, .idx = idx, .n = n, .full = full, .fit = fit};
  pool_worker w[FLEET_MAX_WORKERS];
  for (int k = 0; k < FLEET_MAX_WORKERS; k++) w[k] = (pool_worker){.p = &p, .w = k};
  if (d->nworker > 1 && n > 1)
    hb_run_pair(pool_thread, &w[0], &w[1]);
  else
    pool_thread(&w[0]);
  for (int k = 0; k < FLEET_MAX_WORKERS; k++)
    if (w[k].rc < 0) {
      *err = w[k].err;
      return w[k].rc;
    }
  return HB_OK;
}

/* Why ranked candidate c (at place i) is not fitted, into c->failed; 0 when it is fitted. */
static int not_fitted(const diag_diagnosis *d, diag_candidate *c, int i) {
  const diag_mech_param *p0 = &c->effect.mech->param[0];
  if (c->score == -1)
    snprintf(c->failed, sizeof c->failed, "signature: acts on none of the recording's sensors");
  else if (c->score == -3)
    snprintf(c->failed, sizeof c->failed,
             "signature: the residual asks for less than %s's "
             "smallest %s (%g %s)",
             c->effect.mech->id, p0->key, p0->lo, p0->unit);
  else if (c->score < 0)
    snprintf(c->failed, sizeof c->failed,
             "signature: no response in the training part (the "
             "first %.1f days; a later onset needs a longer --train-days)",
             (fleet_rec_time_s(d->rec)[d->n_train - 1] - fleet_rec_time_s(d->rec)[0]) / DAY_S);
  else if (c->score == 0)
    snprintf(c->failed, sizeof c->failed,
             "signature: the residual moves against this effect's sign");
  else if (i >= d->o->max_fits)
    snprintf(c->failed, sizeof c->failed,
             "ranking: %d. by the share of the residual it explains "
             "(%.3f); only the best %d are fitted",
             i + 1, c->score, d->o->max_fits);
  else
    return 0;
  return 1;
}

/* An earlier step's fit of the same candidate from the same start on sensors whose
 * simulations have not changed since: the same fit, outcome and all (a deterministic fit of
 * the same data). Only rejected ones are reused (an accepted one needs its predictions).
 * 1 when c now holds its outcome. */
static int reuse_fit(const diag_diagnosis *d, diag_candidate *c) {
  for (hb_int j = d->ntried - 1; j >= 0; j--) {
    const diag_candidate *t = &d->tried[j];
    if (t->step >= c->step || !t->fitted || t->accepted || t->same_as_step >= 0 ||
        !same_candidate(t, &c->effect, c->target) || t->n_sensors != c->n_sensors ||
        memcmp(&t->start, &c->start, sizeof t->start))
      continue;
    int same = 1;
    for (int q = 0; q < c->n_sensors && same; q++)
      same = t->sensor[q] == c->sensor[q] && d->changed[c->sensor[q]] < t->step;
    if (!same) continue;
    diag_candidate keep = *c;
    *c = *t;
    c->step = keep.step, c->mismatch = keep.mismatch, c->score = keep.score;
    c->same_as_step = t->step;
    return 1;
  }
  return 0;
}

/* One step's candidates, in batches (the mismatches', the suspects', the scan's: batch b is
 * all[start[b]..start[b + 1] - 1]): all ranked side by side, each batch sorted by score and
 * its best max_fits fitted and tested, those of every batch side by side; every one appended
 * to d->tried in batch order; the best accepted (lowest ΔBIC) in *best with its predictions
 * in best_full (nA x n). */
static int try_step(diag_diagnosis *d, diag_candidate *all, const int *start, int nb,
                    diag_candidate *best, double *best_full, hb_error *err) {
  long sims0 = d->sims;
  double t0 = hb_time_s();
  int nc = start[nb];
  int *idx = hb_calloc((size_t)nc + 1, sizeof *idx, err);
  if (!idx) return HB_ERR_MEM;
  for (int i = 0; i < nc; i++) idx[i] = i;
  int rc = pool_run(d, all, idx, nc, NULL, 0, err);
  if (rc < 0) {
    free(idx);
    return rc;
  }
  long sims1 = d->sims;
  double t1 = hb_time_s();
  int nfit = 0, nreused = 0;
  size_t room = 0;
  for (int b = 0; b < nb; b++) {
    diag_candidate *cand = all + start[b];
    int n = start[b + 1] - start[b];
    qsort(cand, (size_t)n, sizeof *cand, by_score);
    for (int i = 0; i < n; i++) {
      if (not_fitted(d, &cand[i], i)) continue;
      cand[i].start = cand[i].effect;
      if (reuse_fit(d, &cand[i]))
        nreused++;
      else
        idx[nfit++] = start[b] + i, room += (size_t)cand[i].n_sensors;
    }
  }
  double **full = hb_calloc((size_t)nfit + 1, sizeof *full, err);
  double *buf = hb_calloc(room * (size_t)d->n + 1, sizeof *buf, err);
  rc = full && buf ? HB_OK : HB_ERR_MEM;
  for (int k = 0, o = 0; rc == HB_OK && k < nfit; o += all[idx[k]].n_sensors, k++)
    full[k] = buf + (size_t)o * (size_t)d->n;
  if (rc == HB_OK) rc = pool_run(d, all, idx, nfit, full, 1, err);
  for (int i = 0, k = 0; rc == HB_OK && i < nc; i++) {
    diag_candidate *c = &all[i];
    if (k < nfit && idx[k] == i) {
      if (c->accepted && (!best->accepted || c->delta_bic < best->delta_bic)) {
        *best = *c;
        memcpy(best_full, full[k], (size_t)c->n_sensors * (size_t)d->n * sizeof *best_full);
      }
      k++;
    }
    log_candidate(d, c);
    rc = push_tried(d, c, err);
  }
  free(idx), free(full), free(buf);
  if (rc == HB_OK && d->o->log)
    fprintf(d->o->log,
            "diagnose: %d candidates ranked (%ld simulations, %.1f s), %d fitted "
            "(%ld simulations, %.1f s)%s\n",
            nc, sims1 - sims0, t1 - t0, nfit, d->sims - sims1, hb_time_s() - t1,
            nreused ? ", the same fits as an earlier step reused" : "");
  return rc;
}

static int cmp_double(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return x < y ? -1 : (x > y);
}

/* Is sensor s in one of the first max_mismatches mismatches of cmp? */
static int in_mismatch(const diag_diagnosis *d, const diag_compare *cmp, int s) {
  for (int k = 0; k < diag_compare_num_mismatches(cmp) && k < d->o->max_mismatches; k++) {
    const diag_mismatch *m = diag_compare_mismatch(cmp, k);
    for (int q = 0; q < m->n_sensors; q++)
      if (m->sensor[q] == s) return 1;
  }
  return 0;
}

/* Sensors whose residual stands out from their car type's: RMSE over the whole record more
 * than SUSPECT_Z robust standard deviations (1.4826 MAD) above the type's median and more than
 * SUSPECT_RATIO times it, not in an examined mismatch. Two of an axle make an axle group, the
 * others stay single; the onset of each group is the CUSUM change point of its mean residual
 * (diag_cp_cusum). Compare's localisation searches changes at an onset with p-values that
 * stay valid under the residuals' autocorrelation; this catches what stands out across the
 * train without a clear onset (a bearing warm from the start, or a change the calibration
 * partly absorbed). Candidates for them face the same four tests. */
#define SUSPECT_Z 3.0
#define SUSPECT_RATIO 1.5
static int suspects(diag_diagnosis *d, const diag_compare *cmp, diag_mismatch *out, int *nout,
                    hb_error *err) {
  *nout = 0;
  double rm[FLEET_MAX_SENSORS], v[FLEET_MAX_SENSORS];
  int flag[FLEET_MAX_SENSORS] = {0};
  for (int s = 0; s < d->ns && s < FLEET_MAX_SENSORS; s++) {
    const diag_sensor_report *R = diag_compare_sensor(cmp, s);
    rm[s] = R->ok_all ? R->all.rmse : NAN;
  }
  for (int ty = 0; ty < NTY; ty++) {
    int m = 0;
    for (int s = 0; s < d->ns; s++)
      if ((int)fleet_rec_sensor(d->rec, s)->type == ty && isfinite(rm[s])) v[m++] = rm[s];
    if (m < 4) continue;
    qsort(v, (size_t)m, sizeof *v, cmp_double);
    double med = m % 2 ? v[m / 2] : 0.5 * (v[m / 2 - 1] + v[m / 2]);
    for (int k = 0; k < m; k++) v[k] = fabs(v[k] - med);
    qsort(v, (size_t)m, sizeof *v, cmp_double);
    double mad = 1.4826 * (m % 2 ? v[m / 2] : 0.5 * (v[m / 2 - 1] + v[m / 2]));
    for (int s = 0; s < d->ns; s++)
      if ((int)fleet_rec_sensor(d->rec, s)->type == ty && isfinite(rm[s]) &&
          rm[s] > med + SUSPECT_Z * mad && rm[s] > SUSPECT_RATIO * med && !in_mismatch(d, cmp, s))
        flag[s] = 1;
  }
  double *mean = hb_calloc((size_t)d->n, sizeof *mean, err);
  if (!mean) return HB_ERR_MEM;
  for (int s = 0; s < d->ns && *nout < DIAG_MAX_SUSPECTS; s++) {
    if (!flag[s]) continue;
    const fleet_sensor *a = fleet_rec_sensor(d->rec, s);
    diag_mismatch *m = &out[*nout];
    memset(m, 0, sizeof *m);
    m->sensor[m->n_sensors++] = s;
    flag[s] = 0;
    for (int j = s + 1; j < d->ns; j++) {
      const fleet_sensor *b = fleet_rec_sensor(d->rec, j);
      if (flag[j] && !strcmp(a->car, b->car) && a->wheelset == b->wheelset)
        m->sensor[m->n_sensors++] = j, flag[j] = 0;
    }
    m->scope = m->n_sensors > 1 ? DIAG_SCOPE_AXLE : DIAG_SCOPE_BEARING;
    if (m->n_sensors > 1)
      snprintf(m->group, sizeof m->group, "%s:%d", a->car, a->wheelset);
    else
      snprintf(m->group, sizeof m->group, "%s", a->id);
    snprintf(m->signature, sizeof m->signature, "peer");
    snprintf(m->regime, sizeof m->regime, "all");
    for (long i = 0; i < d->n; i++) {
      double sum = 0;
      int k = 0;
      for (int q = 0; q < m->n_sensors; q++) {
        double r = diag_compare_residual_k(cmp, m->sensor[q])[i];
        if (isfinite(r)) sum += r, k++;
      }
      mean[i] = k ? sum / k : NAN;
    }
    diag_cusum cu;
    hb_error e2 = {0};
    const double *ts = fleet_rec_time_s(d->rec);
    m->start_s = diag_cp_cusum(mean, d->n, NULL, &cu, &e2) == HB_OK && cu.pos > 0 && cu.pos < d->n
                     ? ts[cu.pos]
                     : ts[0];
    m->start_min_s = m->start_max_s = m->start_s, m->end_s = ts[d->n - 1];
    if (d->o->log)
      fprintf(d->o->log, "diagnose: %s stands out from its peers (RMSE %.2f K), from day %.2f\n",
              m->group, rm[s], m->start_s / DAY_S);
    (*nout)++;
  }
  free(mean);
  return HB_OK;
}

static int run_compare(diag_diagnosis *d, diag_compare **out, hb_error *err) {
  diag_compare_input in = {.rec = d->rec,
                           .sim_k = (const double *const *)d->sim,
                           .speed_m_s = fleet_train_speed_m_s(d->t),
                           .ambient_k = fleet_train_ambient_k(d->t),
                           .n_train = d->n_train};
  return diag_compare_run(&in, &d->o->compare, out, err);
}

typedef struct base_job {
  diag_diagnosis *d;
  int w;
  fleet_class ty;
  double fm, *out;
  int rc;
  hb_error err;
} base_job;

static void *base_thread(void *arg) {
  base_job *j = arg;
  j->rc =
      fleet_train_simulate_class_on(j->d->t, j->w, j->ty, j->fm, NULL, j->d->n, j->out, &j->err);
  return NULL;
}

/* The type sensors at the calibration and their friction sensitivity: the two simulations of
 * a type side by side when there are two workers (each on its own run_case). */
static int type_bases(diag_diagnosis *d, hb_error *err) {
  double t0 = hb_time_s();
  for (int ty = 0; ty < NCL; ty++) {
    if (!fleet_train_has_class(d->t, (fleet_class)ty)) continue;
    d->base[ty] = hb_calloc((size_t)d->n, sizeof(double), err);
    d->sens[ty] = hb_calloc((size_t)d->n, sizeof(double), err);
    if (!d->base[ty] || !d->sens[ty]) return HB_ERR_MEM;
    base_job jb[2] = {
        {.d = d, .w = 0, .ty = (fleet_class)ty, .fm = 1, .out = d->base[ty]},
        {.d = d, .w = d->nworker > 1, .ty = (fleet_class)ty, .fm = 1.01, .out = d->sens[ty]}};
    if (d->nworker > 1)
      hb_run_pair(base_thread, &jb[0], &jb[1]);
    else
      base_thread(&jb[0]), base_thread(&jb[1]);
    for (int k = 0; k < 2; k++)
      if (jb[k].rc < 0) {
        *err = jb[k].err;
        return jb[k].rc;
      }
    for (long i = 0; i < d->n; i++) d->sens[ty][i] = (d->sens[ty][i] - d->base[ty][i]) / 0.01;
    d->sims += 2;
  }
  d->sim_s += hb_time_s() - t0;
  return HB_OK;
}

static int setup(diag_diagnosis *d, fleet_train *t, const fleet_calib *cal, hb_error *err) {
  d->t = t, d->rec = fleet_train_rec(t);
  d->n = fleet_rec_num_samples(d->rec), d->ns = fleet_rec_num_sensors(d->rec);
  d->n_train = fleet_calib_num_train_samples(cal);
  d->sim0 = hb_calloc((size_t)d->ns, sizeof *d->sim0, err);
  d->sim = hb_calloc((size_t)d->ns, sizeof *d->sim, err);
  d->changed = hb_calloc((size_t)d->ns, sizeof *d->changed, err);
  if (!d->sim0 || !d->sim || !d->changed) return HB_ERR_MEM;
  for (int s = 0; s < d->ns; s++) {
    d->changed[s] = -1;
    d->sim0[s] = hb_calloc((size_t)d->n, sizeof(double), err);
    d->sim[s] = hb_calloc((size_t)d->n, sizeof(double), err);
    if (!d->sim0[s] || !d->sim[s]) return HB_ERR_MEM;
    memcpy(d->sim0[s], fleet_calib_sim_k(cal, s), (size_t)d->n * sizeof(double));
    memcpy(d->sim[s], d->sim0[s], (size_t)d->n * sizeof(double));
  }
  d->nworker = d->o->threads > 0 ? d->o->threads : (hb_num_cpus() > 1 ? 2 : 1);
  if (d->nworker > FLEET_MAX_WORKERS) d->nworker = FLEET_MAX_WORKERS;
  if (d->nworker > 1) HB_CALL(fleet_train_add_worker(t, err));
  if (fleet_train_num_workers(t) < d->nworker) d->nworker = fleet_train_num_workers(t);
  for (int w = 0; w < d->nworker; w++) HB_CALL(fleet_perturb_buf_alloc(d->n, &d->buf[w], err));
  if (!(d->cand = hb_calloc(MAX_CAND * MAX_BATCH, sizeof *d->cand, err))) return HB_ERR_MEM;
  return type_bases(d, err);
}

/* The common mode of each car type: at every sample the median over the type's sensors of
 * recorded - simulated (>= 3 sensors with a sample). When its RMS over the training part is
 * above o->peer_reference_k the base model misfits every sensor of the type alike (its
 * structure, not a bearing): the sensors are then referenced to their peers, the common mode
 * added to each simulation, and only effects local to a part of the type stay visible. */
static int common_mode(diag_diagnosis *d, hb_error *err) {
  double *v = hb_calloc((size_t)d->ns, sizeof *v, err),
         *cm = hb_calloc((size_t)d->n, sizeof *cm, err);
  int rc = v && cm ? HB_OK : HB_ERR_MEM;
  for (int ty = 0; rc == HB_OK && ty < NTY; ty++) {
    double ss = 0;
    long k = 0;
    for (long i = 0; i < d->n; i++) {
      int m = 0;
      for (int s = 0; s < d->ns; s++) {
        if ((int)fleet_rec_sensor(d->rec, s)->type != ty) continue;
        double r = fleet_rec_temp_k(d->rec, s)[i] - d->sim[s][i];
        if (isfinite(r)) v[m++] = r;
      }
      cm[i] = NAN;
      if (m < 3) continue;
      qsort(v, (size_t)m, sizeof *v, cmp_double);
      cm[i] = m % 2 ? v[m / 2] : 0.5 * (v[m / 2 - 1] + v[m / 2]);
      if (i < d->n_train) ss += cm[i] * cm[i], k++;
    }
    d->cm_rms_k[ty] = k ? sqrt(ss / (double)k) : 0;
    if (!(k && d->cm_rms_k[ty] > d->o->peer_reference_k)) continue;
    d->peer_ref[ty] = 1;
    for (int s = 0; s < d->ns; s++)
      if ((int)fleet_rec_sensor(d->rec, s)->type == ty)
        for (long i = 0; i < d->n; i++)
          if (isfinite(cm[i])) d->sim[s][i] += cm[i];
    if (d->o->log)
      fprintf(d->o->log,
              "diagnose: the %s cars' sensors share a misfit of %.2f K RMS (more than "
              "%.2g K): the base model does not fit them; referenced to their peers, only effects "
              "on part of them can be named\n",
              fleet_car_type_name((fleet_car_type)ty), d->cm_rms_k[ty], d->o->peer_reference_k);
  }
  free(v), free(cm);
  return rc;
}

static int diagnose_steps(diag_diagnosis *d, hb_error *err) {
  size_t big = (size_t)DIAG_MISMATCH_MAX_SENSORS * (size_t)d->n;
  double *best_full = hb_calloc(big, sizeof *best_full, err);
  if (!best_full) return HB_ERR_MEM;
  int rc = run_compare(d, &d->cmp0, err), steps = d->o->max_steps;
  if (steps > DIAG_MAX_EFFECTS) steps = DIAG_MAX_EFFECTS;
  const diag_compare *cur = d->cmp0;
  for (int step = 0; rc == HB_OK && step < steps; step++) {
    int nm = diag_compare_num_mismatches(cur);
    if (d->o->log)
      fprintf(d->o->log, "diagnose: step %d: %d mismatch%s\n", step + 1, nm, nm == 1 ? "" : "es");
    diag_candidate best = {0};
    d->cmp = (diag_compare *)cur;
    diag_candidate *all = d->cand;
    int start[MAX_BATCH + 1] = {0}, nb = 0;
    for (int mi = 0; mi < nm && mi < d->o->max_mismatches && mi < DIAG_MAX_MISMATCH; mi++, nb++)
      start[nb + 1] =
          start[nb] + candidates_for(d, step, mi, diag_compare_mismatch(cur, mi), all, start[nb]);
    /* sensors standing out from their peers that no examined mismatch holds */
    diag_mismatch sus[DIAG_MAX_SUSPECTS];
    int nsus = 0;
    if (rc == HB_OK) rc = suspects(d, cur, sus, &nsus, err);
    for (int k = 0; rc == HB_OK && k < nsus; k++, nb++)
      start[nb + 1] = start[nb] + candidates_for(d, step, nm + k, &sus[k], all, start[nb]);
    if (rc == HB_OK) {
      start[nb + 1] = start[nb] + candidates_scan(d, step, all, start[nb]);
      nb++;
      rc = try_step(d, all, start, nb, &best, best_full, err);
    }
    if (rc < 0 || !best.accepted) break;
    d->eff[d->neff++] = best;
    for (int q = 0; q < best.n_sensors; q++) {
      memcpy(d->sim[best.sensor[q]], best_full + (size_t)q * (size_t)d->n,
             (size_t)d->n * sizeof(double));
      d->changed[best.sensor[q]] = step;
    }
    diag_compare *next = NULL;
    rc = run_compare(d, &next, err);
    if (rc == HB_OK) {
      if (cur != d->cmp0) diag_compare_destroy((diag_compare **)&cur);
      cur = next;
    }
  }
  d->cmp = (diag_compare *)cur;
  free(best_full);
  return rc;
}

int diag_diagnose(fleet_train *t, const fleet_calib *cal, const diag_fit_opts *o,
                  diag_diagnosis **out, hb_error *err) {
  *out = NULL;
  diag_diagnosis *d = hb_calloc(1, sizeof *d, err);
  if (!d) return HB_ERR_MEM;
  if (pthread_mutex_init(&d->lock, NULL) != 0) {
    free(d);
    return hb_fail(err, HB_ERR_LIB, "diagnose: cannot create a mutex");
  }
  if (pthread_cond_init(&d->done, NULL) != 0) {
    pthread_mutex_destroy(&d->lock);
    free(d);
    return hb_fail(err, HB_ERR_LIB, "diagnose: cannot create a condition variable");
  }
  d->locked = 1;
  diag_fit_opts local;
  if (!o) diag_fit_opts_default(&local), o = &local;
  d->o = o;
  d->held_block_s = o->held_block_s;
  /* hundreds of small simulations: BLAS on one thread for all of them, not switched at each
   * sample (fem_rom_sim_advance) */
  int nb = fem_blas_threads(1);
  int rc = setup(d, t, cal, err);
  if (rc == HB_OK) rc = common_mode(d, err);
  if (rc == HB_OK) rc = diagnose_steps(d, err);
  if (nb > 1) fem_blas_threads(nb);
  d->o = NULL;
  if (rc < 0) {
    diag_diagnosis_destroy(&d);
    return rc;
  }
  *out = d;
  return HB_OK;
}

void diag_diagnosis_destroy(diag_diagnosis **dp) {
  if (!dp || !*dp) return;
  diag_diagnosis *d = *dp;
  for (int s = 0; s < d->ns; s++) {
    if (d->sim0) free(d->sim0[s]);
    if (d->sim) free(d->sim[s]);
  }
  free(d->sim0), free(d->sim), free(d->changed);
  if (d->cmp != d->cmp0) diag_compare_destroy(&d->cmp);
  diag_compare_destroy(&d->cmp0);
  for (int ty = 0; ty < NCL; ty++) free(d->base[ty]), free(d->sens[ty]);
  for (int w = 0; w < FLEET_MAX_WORKERS; w++) fleet_perturb_buf_free(&d->buf[w]);
  if (d->locked) pthread_mutex_destroy(&d->lock), pthread_cond_destroy(&d->done);
  for (int k = 0; k < RCACHE; k++) free(d->rc[k].r);
  free(d->cand);
  free(d->tried);
  free(d);
  *dp = NULL;
}

int diag_diagnosis_num_effects(const diag_diagnosis *d) { return d->neff; }
const diag_candidate *diag_diagnosis_effect(const diag_diagnosis *d, int i) {
  return i >= 0 && i < d->neff ? &d->eff[i] : NULL;
}
int diag_diagnosis_num_tried(const diag_diagnosis *d) { return (int)d->ntried; }
const diag_candidate *diag_diagnosis_tried(const diag_diagnosis *d, int i) {
  return i >= 0 && i < d->ntried ? &d->tried[i] : NULL;
}
const diag_compare *diag_diagnosis_compare(const diag_diagnosis *d, int final) {
  return final && d->cmp ? d->cmp : d->cmp0;
}
const double *diag_diagnosis_sim_k(const diag_diagnosis *d, int sensor, int final) {
  return sensor >= 0 && sensor < d->ns ? (final ? d->sim[sensor] : d->sim0[sensor]) : NULL;
}
long diag_diagnosis_num_train(const diag_diagnosis *d) { return d->n_train; }
double diag_diagnosis_held_block_s(const diag_diagnosis *d) { return d->held_block_s; }
int diag_diagnosis_peer_reference(const diag_diagnosis *d, fleet_car_type ty, double *rms_k) {
  if (rms_k) *rms_k = d->cm_rms_k[ty];
  return d->peer_ref[ty];
}
void diag_diagnosis_sim_stats(const diag_diagnosis *d, long *sims, double *seconds) {
  if (sims) *sims = d->sims;
  if (seconds) *seconds = d->sim_s;
}
