/* Steady nonlinear solve: Newton on R(T) = 0 (fem_impl.h) with the symmetric tangent K.
 *
 *   K(T_i) dT = -R(T_i),   T_{i+1} = T_i + alpha dT
 *
 * The first step factors K (CHOLMOD supernodal LL', symbolic analysis once per problem,
 * reused by every numeric factorisation). Later steps solve with PCG on the current K,
 * preconditioned by the last factor, to the inner tolerance
 *   ||K dT + R|| <= max(ETA ||R||, 0.1 r_target)   (0.1 of the rounding floor once ||R|| <= r_target)
 * and refactor when PCG needs more than pcg_fast_iter iterations (at the next step) or
 * fails within pcg_max_iter (now). Linear problems: one factorisation, the second step
 * confirms the update is below utol. With method = amg the factor's place is taken by a
 * BoomerAMG hierarchy: the first step sets it up and solves by PCG with one V-cycle as the
 * preconditioner to the inner tolerance; later steps reuse it while PCG needs no more than
 * twice the iterations of the fresh hierarchy (plus AMG_SLACK) and the matrix's diagonal has
 * not moved by more than AMG_DRIFT_MAX since the setup. alpha halves (backtracking)
 * while ||R|| grows or a radiating Gauss point has T <= 0.
 *
 * Converged when ||R||_2 <= r_target = max(rtol P, 64 eps ||S||_2) and max|dT| <= utol,
 * P = sum of |nodal load terms| (a power scale, W), S_a = sum of |terms| of R_a (the
 * rounding floor of R). */
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_eigen.h>
#include <gsl/gsl_matrix.h>

#include "fem/fem_impl.h"

#define ETA_INNER 1e-4
#define MAX_CUTS 8
#define AMG_MAX_ITER 500 /* PCG iterations on a fresh hierarchy before giving up */
#define AMG_SLACK 5
/* A hierarchy whose matrix diagonal has since moved by more than this (max relative change
 * over the nodes, fem_amg_drift) is rebuilt without trying it. In the default case's
 * coupling the second solve's drift is 1.04 (cold start to hot: PCG failed at 23
 * iterations, then rebuilt), the later ones' 0.04-0.16 (reused, 1-11 iterations). */
#define AMG_DRIFT_MAX 0.5
/* BoomerAMG's strength threshold: not hypre's default 0.25 nor the 0.5 it advises for 3-D
 * Laplacians. On the coarse ABB smoke case (gap pairs, thin rings) PCG took 693 iterations
 * at 0.25, 306 at 0.5, 19 at 0.6, 17 at 0.7 and 19 at 0.8; the block's are the same at 0.5
 * and 0.7 (results/bench/fem-amg.md). */
#define AMG_THRESHOLD 0.7
/* [solver] amg_tie_block = auto: when PCG on a fresh hierarchy alone has not converged
 * after AMG_TIE_PROBE iterations and the condition number its coefficients reveal (a lower
 * bound: the Lanczos matrix's extreme eigenvalues) predicts more than AMG_TIE_SLOW
 * iterations, the tie block (fem_tie.c) is added and PCG goes on from its iterate. The
 * bonded medium ABB's first solve: kappa >= 49, 35 predicted, 68 taken alone, 9 with the
 * block; a bonded non-matching pair of test_fem_pair: kappa >= 23, 24 predicted, 44 taken.
 * The gap-pair cases' fresh solves converge within 10 (default run: 9 and 9; the block
 * costs time there and saves no iteration: 8.0 s without it, 10.2 s with it). The residual's
 * own reduction over 10 iterations is no guide: CG's rate falls later. */
#define AMG_TIE_PROBE 10
#define AMG_TIE_SLOW 20

typedef struct steady_ws {
  double *R, *Rt, *S, *St, *dT, *Tt, *r, *z, *pv, *q;
  cholmod_dense *X, *Y, *E;
  int amg;        /* precondition with the AMG hierarchy instead of the factor */
  int amg_failed; /* AMG-PCG missed the inner tolerance on a fresh hierarchy */
} steady_ws;

typedef struct newton_state {
  double rnorm, scale, floor; /* ||R||, P, rounding floor at the current T */
  double update;              /* max |alpha dT| of the last step */
  int have_factor, refactor; /* the factor, or the AMG hierarchy */
  int fresh_its;              /* PCG iterations on the last fresh AMG hierarchy */
} newton_state;

static fem_steady_opts opts_defaults(const fem_steady_opts *o) {
  fem_steady_opts d = {0};
  if (o) d = *o;
  if (!(d.rtol > 0)) d.rtol = 1e-10;
  if (!(d.utol_k > 0)) d.utol_k = 1e-8;
  if (d.max_iter <= 0) d.max_iter = 50;
  if (d.pcg_max_iter <= 0) d.pcg_max_iter = 25;
  if (d.pcg_fast_iter <= 0) d.pcg_fast_iter = 10;
  if (d.ordering == FEM_ORDER_DEFAULT) d.ordering = FEM_ORDER_METIS;
  if (d.solves_expected <= 0) d.solves_expected = 1;
  if (!(d.amg_threshold > 0 && d.amg_threshold < 1)) d.amg_threshold = AMG_THRESHOLD;
  return d;
}

static double norm2(hb_int n, const double *v) {
  double s = 0;
  for (hb_int i = 0; i < n; i++) s += v[i] * v[i];
  return sqrt(s);
}

static double dotv(hb_int n, const double *a, const double *b) {
  double s = 0;
  for (hb_int i = 0; i < n; i++) s += a[i] * b[i];
  return s;
}

static double max_abs(hb_int n, const double *v) {
  double m = 0;
  for (hb_int i = 0; i < n; i++)
    if (!(fabs(v[i]) <= m)) m = fabs(v[i]); /* NaN propagates */
  return m;
}

static hb_int first_nonfinite(hb_int n, const double *v) {
  for (hb_int i = 0; i < n; i++)
    if (!isfinite(v[i])) return i;
  return -1;
}

/* ---- inner PCG ---------------------------------------------------------------------- */

static int precondition(fem_problem *p, steady_ws *w, const double *r, double *z,
                        hb_error *err) {
  if (w->amg) return fem_amg_apply(p, r, z, err);
  return fem_chol_solve(p, &w->X, &w->Y, &w->E, r, z, err);
}

/* PCG's inputs: start from x (warm) or from 0; with slow > 0, give up after AMG_TIE_PROBE
 * iterations when the condition number those iterations reveal predicts more than slow. */
typedef struct pcg_opts {
  double tol;
  int maxit, warm, slow;
} pcg_opts;

/* Condition number of the preconditioned matrix estimated from CG's first k coefficients
 * (alpha_j, beta_j): the extreme eigenvalues of the Lanczos tridiagonal matrix. */
static double lanczos_kappa(int k, const double *al, const double *be) {
  gsl_matrix *T = gsl_matrix_calloc((size_t)k, (size_t)k);
  gsl_vector *ev = gsl_vector_alloc((size_t)k);
  gsl_eigen_symm_workspace *ws = gsl_eigen_symm_alloc((size_t)k);
  double kappa = INFINITY;
  if (T && ev && ws) {
    for (int j = 0; j < k; j++) {
      gsl_matrix_set(T, j, j, 1 / al[j] + (j ? be[j - 1] / al[j - 1] : 0));
      if (j + 1 < k) {
        double o = sqrt(be[j]) / al[j];
        gsl_matrix_set(T, j, j + 1, o), gsl_matrix_set(T, j + 1, j, o);
      }
    }
    if (!gsl_eigen_symm(T, ev, ws)) {
      double lo = gsl_vector_min(ev), hi = gsl_vector_max(ev);
      if (lo > 0) kappa = hi / lo;
    }
  }
  gsl_eigen_symm_free(ws), gsl_vector_free(ev), gsl_matrix_free(T);
  return kappa;
}

/* CG's iterations to reduce the error by eps at condition number kappa (the classical
 * bound 2 ((sqrt(kappa) - 1) / (sqrt(kappa) + 1))^k <= eps, for large kappa). */
static double predicted_its(double kappa, double eps) {
  return 0.5 * sqrt(kappa) * log(2 / eps);
}

/* K x = b by conjugate gradients preconditioned with the factor or AMG; at least one
 * iteration. Returns 1 when ||b - K x|| <= tol, 0 when not within maxit (or on breakdown),
 * 2 when predicted slow (pcg_opts), < 0 on error. */
static int pcg(fem_problem *p, steady_ws *w, const double *b, double *x, const pcg_opts *po,
               int *its, hb_error *err) {
  hb_int n = p->ndof;
  const double *Ax = p->A->x;
  double *r = w->r, *z = w->z, *pv = w->pv, *q = w->q, tol = po->tol;
  *its = 0;
  if (po->warm) {
    fem_symv(n, p->colptr, p->rowidx, Ax, x, q);
    for (hb_int i = 0; i < n; i++) r[i] = b[i] - q[i];
  } else {
    memset(x, 0, (size_t)n * sizeof *x);
    memcpy(r, b, (size_t)n * sizeof *r);
  }
  double r0 = norm2(n, r);
  if (r0 == 0 || (po->warm && r0 <= tol)) return 1;
  HB_CALL(precondition(p, w, r, z, err));
  memcpy(pv, z, (size_t)n * sizeof *pv);
  double rz = dotv(n, r, z), al[AMG_TIE_PROBE], be[AMG_TIE_PROBE];
  for (int k = 1; k <= po->maxit; k++) {
    fem_symv(n, p->colptr, p->rowidx, Ax, pv, q);
    double pq = dotv(n, pv, q);
    if (!(pq > 0) || !(rz > 0)) return 0;
    double alpha = rz / pq;
    if (k <= AMG_TIE_PROBE) al[k - 1] = alpha;
    for (hb_int i = 0; i < n; i++) {
      x[i] += alpha * pv[i];
      r[i] -= alpha * q[i];
    }
    *its = k;
    if (norm2(n, r) <= tol) return 1;
    HB_CALL(precondition(p, w, r, z, err));
    double rz1 = dotv(n, r, z);
    double beta = rz1 / rz;
    if (k <= AMG_TIE_PROBE) be[k - 1] = beta;
    if (po->slow > 0 && k == AMG_TIE_PROBE &&
        predicted_its(lanczos_kappa(k, al, be), tol / r0) > po->slow)
      return 2;
    rz = rz1;
    for (hb_int i = 0; i < n; i++) pv[i] = z[i] + beta * pv[i];
  }
  return 0;
}

/* ---- Newton ------------------------------------------------------------------------- */

static int evaluate(fem_problem *p, const double *T, double *R, double *S, fem_eval *ev,
                    fem_stats *st, hb_error *err) {
  double t0 = hb_time_s();
  int rc = fem_assemble(p, T, R, S, p->A->x, ev, err);
  st->t_assembly_s += hb_time_s() - t0;
  return rc;
}

static double rounding_floor(hb_int n, const double *S) {
  return 64 * DBL_EPSILON * norm2(n, S);
}

static double target(const fem_steady_opts *o, const newton_state *ns) {
  double t = o->rtol * ns->scale;
  return t > ns->floor ? t : ns->floor;
}

/* Below the target only the update test is left, and it needs the Newton correction itself:
 * stopping at 0.1 r_target there would end PCG after one iteration, whose step says nothing
 * of the error, and Newton would creep to max_iter (loose rtol with the default utol). */
static double inner_tol(const fem_steady_opts *o, const newton_state *ns) {
  double tol = ETA_INNER * ns->rnorm, r_target = target(o, ns);
  double tmin = ns->rnorm <= r_target ? 0.1 * ns->floor : 0.1 * r_target;
  return tol > tmin ? tol : tmin;
}

static int timed_pcg(fem_problem *p, const fem_steady_opts *o, steady_ws *w, newton_state *ns,
                     pcg_opts po, int *its, fem_stats *st, hb_error *err) {
  double t0 = hb_time_s();
  po.tol = inner_tol(o, ns);
  int ok = pcg(p, w, w->Rt, w->dT, &po, its, err);
  st->t_solve_s += hb_time_s() - t0;
  HB_CALL(ok);
  st->pcg_iterations += *its;
  if (o->verbose)
    fprintf(stderr, "fem:   pcg %d iterations%s\n", *its,
            ok == 2 ? " (slow: the tie block is added)" : ok ? "" : " (slow)");
  return ok;
}

/* PCG on a fresh hierarchy, with its tie block per o->amg_tie_block: added when auto finds
 * the hierarchy alone slow, PCG going on from its iterate. */
static int fresh_amg_pcg(fem_problem *p, const fem_steady_opts *o, steady_ws *w,
                         newton_state *ns, int *its, fem_stats *st, hb_error *err) {
  int mode = o->amg_tie_block;
  int tie = mode == FEM_TIE_EXACT || (mode == FEM_TIE_AUTO && p->amg_tie_on);
  HB_CALL(fem_amg_setup(p, o->amg_threshold, tie, st, err));
  int probe = mode == FEM_TIE_AUTO && !tie && p->npairs > 0;
  pcg_opts po = {.maxit = AMG_MAX_ITER, .slow = probe ? AMG_TIE_SLOW : 0};
  int ok = timed_pcg(p, o, w, ns, po, its, st, err);
  HB_CALL(ok);
  if (ok != 2) return ok;
  int added = fem_amg_add_tie(p, st, err);
  HB_CALL(added);
  p->amg_tie_on = added;
  int more = 0;
  po = (pcg_opts){.maxit = AMG_MAX_ITER - *its, .warm = 1};
  ok = timed_pcg(p, o, w, ns, po, &more, st, err);
  *its = more; /* the block's rate sets the reuse test */
  return ok;
}

/* Newton direction by AMG-PCG: a fresh hierarchy when the last one has become slow. */
static int direction_amg(fem_problem *p, const fem_steady_opts *o, steady_ws *w,
                         newton_state *ns, fem_stats *st, hb_error *err) {
  int its = 0;
  if (ns->have_factor && !ns->refactor && fem_amg_drift(p) <= AMG_DRIFT_MAX) {
    pcg_opts po = {.maxit = 2 * ns->fresh_its + AMG_SLACK};
    int ok = timed_pcg(p, o, w, ns, po, &its, st, err);
    HB_CALL(ok);
    if (ok) return HB_OK;
  }
  int ok = fresh_amg_pcg(p, o, w, ns, &its, st, err);
  HB_CALL(ok);
  w->amg_failed = !ok;
  if (!ok)
    return hb_fail(err, HB_ERR_NUMERIC,
                   "fem: AMG-PCG did not reach the inner tolerance in %d iterations "
                   "([solver] method = direct solves this problem)", AMG_MAX_ITER);
  ns->have_factor = 1, ns->refactor = 0, ns->fresh_its = its;
  return HB_OK;
}

/* Newton direction dT: PCG with the old factor when it is still fast, else refactor. */
static int direction(fem_problem *p, const fem_steady_opts *o, steady_ws *w, newton_state *ns,
                     fem_stats *st, hb_error *err) {
  hb_int n = p->ndof;
  for (hb_int i = 0; i < n; i++) w->Rt[i] = -w->R[i]; /* Rt as the right-hand side */
  if (w->amg) return direction_amg(p, o, w, ns, st, err);
  if (ns->have_factor && !ns->refactor) {
    int its = 0;
    pcg_opts po = {.maxit = o->pcg_max_iter};
    int ok = timed_pcg(p, o, w, ns, po, &its, st, err);
    HB_CALL(ok);
    if (ok) {
      ns->refactor = its > o->pcg_fast_iter;
      return HB_OK;
    }
  }
  HB_CALL(fem_chol_factorize(p, st, err));
  double t0 = hb_time_s();
  HB_CALL(fem_chol_solve(p, &w->X, &w->Y, &w->E, w->Rt, w->dT, err));
  st->t_solve_s += hb_time_s() - t0;
  ns->have_factor = 1;
  ns->refactor = 0;
  hb_int bad = first_nonfinite(n, w->dT);
  if (bad >= 0) return fem_node_error(p, bad, HB_ERR_NUMERIC, "Newton update is not finite", err);
  return HB_OK;
}

/* Accepts T + alpha dT with the largest alpha = 2^-k that lowers ||R|| (or reaches the
 * target) and keeps radiating surfaces above 0 K; without one, the best valid trial. */
static int line_search(fem_problem *p, const fem_steady_opts *o, steady_ws *w, double *T,
                       newton_state *ns, fem_stats *st, hb_error *err) {
  hb_int n = p->ndof;
  double alpha = 1, best_alpha = 0, best_r = INFINITY;
  for (int cut = 0; cut <= MAX_CUTS; cut++, alpha *= 0.5) {
    for (hb_int i = 0; i < n; i++) w->Tt[i] = T[i] + alpha * w->dT[i];
    fem_eval ev;
    HB_CALL(evaluate(p, w->Tt, w->Rt, w->St, &ev, st, err));
    double rn = norm2(n, w->Rt);
    int valid = isfinite(rn) && !ev.bad_radiation;
    if (valid && rn < best_r) {
      best_r = rn;
      best_alpha = alpha;
    }
    double tgt = target(o, ns);
    if (valid && (rn < ns->rnorm || rn <= tgt)) {
      if (cut) st->line_search_cuts += cut;
      memcpy(T, w->Tt, (size_t)n * sizeof *T);
      double *t = w->R;
      w->R = w->Rt;
      w->Rt = t;
      t = w->S;
      w->S = w->St;
      w->St = t;
      ns->rnorm = rn;
      ns->scale = ev.power_scale;
      ns->floor = rounding_floor(n, w->S);
      ns->update = alpha * max_abs(n, w->dT);
      return HB_OK;
    }
  }
  st->line_search_cuts += MAX_CUTS;
  if (best_alpha == 0) return 1; /* no valid trial: stop, not converged */
  for (hb_int i = 0; i < n; i++) T[i] += best_alpha * w->dT[i];
  fem_eval ev;
  HB_CALL(evaluate(p, T, w->R, w->S, &ev, st, err));
  ns->rnorm = norm2(n, w->R);
  ns->scale = ev.power_scale;
  ns->floor = rounding_floor(n, w->S);
  ns->update = best_alpha * max_abs(n, w->dT);
  return HB_OK;
}

static int ws_alloc(steady_ws *w, hb_int n, hb_error *err) {
  double **v[] = {&w->R, &w->Rt, &w->S, &w->St, &w->dT, &w->Tt, &w->r, &w->z, &w->pv, &w->q};
  for (size_t i = 0; i < sizeof v / sizeof *v; i++)
    if (!(*v[i] = hb_calloc((size_t)n, sizeof(double), err))) return HB_ERR_MEM;
  return HB_OK;
}

static void ws_free(steady_ws *w, cholmod_common *cc) {
  double *v[] = {w->R, w->Rt, w->S, w->St, w->dT, w->Tt, w->r, w->z, w->pv, w->q};
  for (size_t i = 0; i < sizeof v / sizeof *v; i++) free(v[i]);
  cholmod_l_free_dense(&w->X, cc);
  cholmod_l_free_dense(&w->Y, cc);
  cholmod_l_free_dense(&w->E, cc);
}

static int check_start(fem_problem *p, const double *T, hb_error *err) {
  HB_CALL(fem_check_materials(p, err));
  HB_CALL(fem_check_cooled(p, err));
  hb_int bad = first_nonfinite(p->ndof, T);
  if (bad >= 0) return fem_node_error(p, bad, HB_ERR_VALUE, "initial temperature is not finite", err);
  return HB_OK;
}

static int first_residual(fem_problem *p, steady_ws *w, const double *T, newton_state *ns,
                          fem_stats *st, hb_error *err) {
  fem_eval ev;
  HB_CALL(evaluate(p, T, w->R, w->S, &ev, st, err));
  if (ev.bad_radiation)
    return hb_fail(err, HB_ERR_VALUE,
                   "initial temperature <= 0 K on a radiating surface (kelvin expected)");
  hb_int bad = first_nonfinite(p->ndof, w->R);
  if (bad >= 0) return fem_node_error(p, bad, HB_ERR_NUMERIC, "residual is not finite", err);
  ns->rnorm = norm2(p->ndof, w->R);
  ns->scale = ev.power_scale;
  ns->floor = rounding_floor(p->ndof, w->S);
  ns->update = INFINITY;
  return HB_OK;
}

static void report_iteration(const fem_steady_opts *o, int it, const newton_state *ns) {
  if (!o->verbose) return;
  fprintf(stderr, "fem: iteration %2d  |R|/P %.3e (target %.3e)  max|dT| %.3e K\n", it,
          ns->scale > 0 ? ns->rnorm / ns->scale : ns->rnorm,
          ns->scale > 0 ? target(o, ns) / ns->scale : target(o, ns), ns->update);
}

static int newton(fem_problem *p, const fem_steady_opts *o, steady_ws *w, double *T,
                  fem_stats *st, hb_error *err) {
  newton_state ns = {0};
  HB_CALL(first_residual(p, w, T, &ns, st, err));
  if (w->amg) {
    ns.have_factor = o->reuse_factor && p->amg && p->amg_fresh_its > 0;
    ns.fresh_its = p->amg_fresh_its;
  } else {
    HB_CALL(fem_chol_analyze(p, o->ordering, o->factor, st, err));
    ns.have_factor = o->reuse_factor && p->L_numeric;
  }
  for (int it = 0;; it++) {
    report_iteration(o, it, &ns);
    if (ns.rnorm <= target(o, &ns) && ns.update <= o->utol_k) {
      st->converged = 1;
      break;
    }
    if (it == o->max_iter) break;
    HB_CALL(direction(p, o, w, &ns, st, err));
    int rc = line_search(p, o, w, T, &ns, st, err);
    HB_CALL(rc);
    st->iterations++;
    if (rc == 1) break;
  }
  if (w->amg) p->amg_fresh_its = ns.have_factor ? ns.fresh_its : 0;
  st->residual_rel = ns.scale > 0 ? ns.rnorm / ns.scale : ns.rnorm;
  st->update_k = ns.update;
  st->power_scale_w = ns.scale;
  return HB_OK;
}

/* ---- the choice of the linear solver ------------------------------------------------ */

/* Wall-time model of the two paths (s), n unknowns, nnz stored lower-triangle entries,
 * `solves` steady solves of the problem, fitted by tests/bench/fem_amg.sh on the 2-core
 * machine (results/bench/fem-amg.md, commit fe86f4e):
 *   first solve, the block series 3k-170k nodes (least squares, GSL): direct C n^E (pattern,
 *   assembly, METIS analysis, factorisation, solves), AMG A0 + A1 nnz (A0: MPI's singleton
 *   start and hypre's, once per process);
 *   each further solve of a coupled run (the default case, iterations 5-7): X nnz, PCG with
 *   the factor or with the hierarchy.
 * The direct path's first solve costs more and its further ones less: on the default case
 * (2.6e6 entries) it breaks even after about 200 solves. Left out: the ordering cache (a
 * repeated case's analysis is free) and the geometry (the ABB's thin rings fill less than
 * the block: both of its paths ran about 2x under the model, the pick the same). */
#define DIRECT_C 6.3e-6
#define DIRECT_E 1.162
#define DIRECT_X 1.18e-7
#define AMG_A0 0.319
#define AMG_A1 8.32e-7
#define AMG_X 1.31e-7

fem_cost fem_method_cost(double n, double nnz, int solves) {
  fem_cost c;
  if (solves < 1) solves = 1;
  c.direct_s = DIRECT_C * pow(n, DIRECT_E) + (solves - 1) * DIRECT_X * nnz;
  c.amg_s = AMG_A0 + AMG_A1 * nnz + (solves - 1) * AMG_X * nnz;
  c.method = fem_amg_available() && c.amg_s < c.direct_s ? FEM_METHOD_AMG : FEM_METHOD_DIRECT;
  return c;
}

static int resolve_method(const fem_problem *p, const fem_steady_opts *o, hb_error *err) {
  if (o->method < FEM_METHOD_DIRECT || o->method > FEM_METHOD_AUTO)
    return hb_fail(err, HB_ERR_VALUE, "fem: unknown solver method %d", o->method);
  if (o->method != FEM_METHOD_AUTO) return o->method;
  return fem_method_cost((double)p->ndof, (double)p->nnz, o->solves_expected).method;
}

static void stats_fill(const fem_problem *p, fem_stats *st) {
  st->t_pattern_s = p->t_pattern_s;
  st->factor_flops = p->L_flops;
  st->nnz_factor = p->L_lnz;
  st->nnz_matrix = (double)p->nnz;
  st->ordering_used = p->L_ordering_name;
  st->supernodal = p->L ? p->L->is_super : 0;
}

int fem_solve_steady(fem_problem *p, const fem_steady_opts *opts, double *temp_k,
                     fem_stats *st_out, hb_error *err) {
  fem_stats st_local, *st = st_out ? st_out : &st_local;
  memset(st, 0, sizeof *st);
  double t0 = hb_time_s();
  fem_steady_opts o = opts_defaults(opts);
  if (o.ordering < 0 || o.ordering > FEM_ORDER_CHOLMOD)
    return hb_fail(err, HB_ERR_VALUE, "fem: unknown ordering %d", o.ordering);
  HB_CALL(check_start(p, temp_k, err));
  int builds = p->pattern_builds;
  HB_CALL(fem_pattern_ensure(p, err));
  st->patterns = p->pattern_builds - builds;
  HB_CALL(fem_chol_matrix(p, err));
  int method = resolve_method(p, &o, err);
  HB_CALL(method);
  st->method_used = method;
  steady_ws w = {.amg = method == FEM_METHOD_AMG};
  int rc = ws_alloc(&w, p->ndof, err);
  if (rc == HB_OK) rc = newton(p, &o, &w, temp_k, st, err);
  if (rc < 0 && w.amg_failed && o.method == FEM_METHOD_AUTO) {
    /* auto's pick failed: the direct path, from where AMG's Newton steps got to */
    fprintf(stderr, "hotbox: warning: %s; [solver] method = auto solves by the direct path\n",
            err ? err->msg : "AMG-PCG failed");
    w.amg = w.amg_failed = 0;
    st->method_used = method = FEM_METHOD_DIRECT;
    st->converged = 0;
    rc = newton(p, &o, &w, temp_k, st, err);
  }
  ws_free(&w, &p->cc);
  HB_CALL(rc);
  st->amg_tie_nodes = w.amg ? fem_amg_tie_nodes(p) : 0;
  stats_fill(p, st);
  fem_energy_balance(p, temp_k, st);
  st->t_total_s = hb_time_s() - t0;
  if (!(fabs(st->imbalance_rel) <= fmax(1e-8, 10 * o.rtol))) /* a loose solve balances less */
    fprintf(stderr,
            "hotbox: warning: steady energy imbalance %.3e (in %.9g W, out %.9g W)%s\n",
            st->imbalance_rel, st->power_in_w, st->power_out_w,
            st->converged ? "" : " - not converged");
  if (o.verbose)
    fprintf(stderr,
            "fem: %s (%s) after %d iterations, %d factorisations, %d amg setups (tie block "
            "%ld nodes), %d pcg iterations; assembly %.3f s, analysis %.3f s, factor %.3f s, "
            "amg setup %.3f s, solve %.3f s\n",
            st->converged ? "converged" : "NOT converged",
            method == FEM_METHOD_AMG ? "amg" : "direct", st->iterations, st->factorizations,
            st->amg_setups, st->amg_tie_nodes, st->pcg_iterations, st->t_assembly_s,
            st->t_analysis_s, st->t_factor_s, st->t_amg_setup_s, st->t_solve_s);
  return HB_OK;
}

int fem_steady_prepare(fem_problem *p, const fem_steady_opts *opts, hb_error *err) {
  fem_steady_opts o = opts_defaults(opts);
  if (o.ordering < 0 || o.ordering > FEM_ORDER_CHOLMOD)
    return hb_fail(err, HB_ERR_VALUE, "fem: unknown ordering %d", o.ordering);
  fem_stats st;
  memset(&st, 0, sizeof st);
  HB_CALL(fem_pattern_ensure(p, err));
  HB_CALL(fem_chol_matrix(p, err));
  int method = resolve_method(p, &o, err);
  HB_CALL(method);
  if (method == FEM_METHOD_AMG) return HB_OK; /* the hierarchy needs the tangent's values */
  return fem_chol_analyze(p, o.ordering, o.factor, &st, err);
}
