/* run_steady — the steady coupled run: dynamics loads (cached) -> load moments per row ->
 * fixed point of (viscosity at the contact temperature, films at the surface and cavity
 * temperatures) -> FE steady solve, until the contact and cavity temperatures change by
 * less than tol_k between two solves. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "run/run_impl.h"

typedef struct progress_ctx {
  const run_opts *o;
} progress_ctx;

static int dyn_progress(double fraction, void *user) {
  const progress_ctx *pc = user;
  return pc->o && pc->o->progress ? pc->o->progress("dynamics", fraction, pc->o->user) : 0;
}

/* Loads at speed: the dynamics run (or its cache file) and the per-row load moments. */
int run_rows_from_summary(const run_case *rc, const dyn_load_summary *s,
                          run_row_state rows[RUN_ROWS], hb_error *err) {
  int box = rc->heat.box;
  static const heat_axial_rule rules[2] = {HEAT_AXIAL_INDUCED, HEAT_AXIAL_SEED003};
  for (int r = 0; r < RUN_ROWS; r++) {
    const double *fr = s->series_radial_n[box][r], *fa = s->series_axial_n[box][r];
    HB_CALL(heat_row_load_moments(&rc->friction, &rc->geometry, s->series_n, fr, fa,
                                  rc->heat.moment, &rows[r].loads, err));
    for (int e = 0; e < 2; e++)
      for (int k = 0; k < 2; k++) {
        heat_friction_params q;
        heat_friction_band_params(&rc->friction, e, rules[k], &q);
        HB_CALL(heat_row_load_moments(&q, &rc->geometry, s->series_n, fr, fa, rc->heat.moment,
                                      &rows[r].band[e][k], err));
      }
    _Static_assert(sizeof rows[r].bins == sizeof s->bin_mean_n[box][r],
                   "the dynamics' azimuth bins and the heat rows' are arrays of one length");
    memcpy(rows[r].bins, s->bin_mean_n[box][r], sizeof rows[r].bins);
    rows[r].damping_w = s->damping_power_w[box][r];
  }
  return HB_OK;
}

int run_loads_at(run_case *rc, double speed, dyn_load_summary *out, run_row_state rows[RUN_ROWS],
                 const run_opts *o, dyn_cache_status *status, hb_error *err) {
  progress_ctx pc = {o};
  dyn_run_opts ro = {.speed_m_s = speed,
                     .distance_m = rc->dyn.distance_m,
                     .run_in_m = rc->dyn.run_in_m,
                     .output_hz = rc->dyn.output_hz,
                     .cache_dir = rc->heat.cache_dir[0] ? rc->heat.cache_dir : NULL,
                     .progress = dyn_progress,
                     .user = &pc,
                     .status = status};
  HB_CALL(dyn_run(&rc->dyn.model, &ro, out, err));
  return run_rows_from_summary(rc, out, rows, err);
}

/* Largest change of the row contact and cavity temperatures between the field the loads
 * were set from (res) and the field temp_k the solve gave. */
static double field_change(const run_case *rc, const run_steady_result *res, const double *temp_k) {
  double d = fabs(fem_lumped_temp(case_problem(rc->thermal), temp_k, rc->model.cav_node) -
                  res->cavity_temp_k);
  for (int r = 0; r < RUN_ROWS; r++)
    d = fmax(d, fabs(run_model_contact_temp(rc, r, temp_k) - res->row[r].contact_temp_k));
  return d;
}

/* Aitken's relaxation factor from the residuals r = t_solved - t_loads and r_prev, kept in
 * [0.05, AITKEN_MAX]: above 1 it extrapolates a creeping iteration (near thermal runaway the
 * map's contraction factor q approaches 1 and the ideal factor is 1 / (1 - q)). */
#define AITKEN_MAX 4.0
static double aitken(hb_int n, const double *t_solved, const double *t_loads, const double *r_prev,
                     double w_prev) {
  double num = 0, den = 0;
  for (hb_int i = 0; i < n; i++) {
    double d = (t_solved[i] - t_loads[i]) - r_prev[i];
    num += r_prev[i] * d, den += d * d;
  }
  double w = den > 0 ? -w_prev * num / den : w_prev;
  /* w < 0: the residual grew along itself (the friction rises with temperature faster than
   * the conductance removes it there, e.g. mixed lubrication): the steady state lies further
   * on, so follow the map */
  if (w < 0) return 1;
  return w < 0.05 ? 0.05 : (w > AITKEN_MAX ? AITKEN_MAX : w);
}

/* The FE solves a coupled run expects, for [solver] method = auto: the default case
 * converges in 6-7 coupling iterations (results/bench/coupled-run-inner.md). */
#define RUN_COUPLING_SOLVES 7

static int steady(run_case *rc, const run_opts *o, double *temp_k, run_steady_result *res,
                  hb_error *err);

/* Sources without a heat capacity of their own (a motor car's gearbox) are quasi-steady:
 * they apply in the steady runs only. */
int run_steady(run_case *rc, const run_opts *o, double *temp_k, run_steady_result *res,
               hb_error *err) {
  int keep = rc->quasi_steady;
  rc->quasi_steady = 1;
  int r = steady(rc, o, temp_k, res, err);
  rc->quasi_steady = keep;
  return r;
}

/* The FE solve of coupling iteration it. While the last iteration moved the field by more
 * than 100 tol_k, its own Newton error need not be below 1e-10: it stops at |R|/P <= 1e-7
 * and max|dT| <= 1 % of that change (1 K at the cold start), an inexact fixed point whose
 * inner error is two orders below the outer step (results/bench/coupled-run-inner.md: 32 -> 22
 * Newton steps on the default case). The last iterations solve at the [solver] tolerances,
 * so the converged field is the exact one's within tol_k (test_run_coupling); a loose solve
 * never ends the coupling. Returns 1 when loose. */
static int inner_tolerances(const run_case *rc, const run_opts *o, int it, double change_k,
                            fem_steady_opts *so) {
  double prev = it > 0 ? change_k : INFINITY;
  *so = *case_steady_opts(rc->thermal);
  if ((o && o->exact_inner) || !(prev > 100 * rc->heat.tol_k)) return 0;
  so->rtol = fmax(so->rtol, 1e-7);
  so->utol_k = fmax(so->utol_k, 0.01 * (it > 0 ? prev : 100));
  return 1;
}

static int steady(run_case *rc, const run_opts *o, double *temp_k, run_steady_result *res,
                  hb_error *err) {
  double t0 = hb_time_s(), speed = rc->dyn.speed_m_s, ta = rc->heat.ambient_k;
  fem_problem *p = case_problem(rc->thermal);
  memset(res, 0, sizeof *res);
  res->speed_m_s = speed, res->ambient_k = ta;
  if (!rc->loads) {
    rc->loads = hb_calloc(1, sizeof *rc->loads, err);
    if (!rc->loads) return HB_ERR_MEM;
  }
  HB_CALL(run_loads_at(rc, speed, rc->loads, rc->rows, o, &res->cache, err));
  rc->have_bins = 1;
  res->t_dynamics_s = hb_time_s() - t0;
  hb_int n = fem_num_dofs(p);
  if (!(o && o->warm_start))
    for (hb_int i = 0; i < n; i++) temp_k[i] = case_initial_temp_k(rc->thermal);
  /* Fixed point T -> loads(T) -> solve, the loads set from a relaxed field T_loads += w r,
   * r = T_solved - T_loads, with Aitken's dynamic relaxation (Irons & Tuck 1969; Kuettler &
   * Wall 2008): w_k = -w_(k-1) r_(k-1).(r_k - r_(k-1)) / |r_k - r_(k-1)|^2, kept in
   * [0.05, AITKEN_MAX] (1 when negative: aitken()); the first step w = 1/2 (a cold start overshoots: the
   * friction at the initial viscosity is high). */
  double *t_loads = hb_calloc((size_t)n, sizeof *t_loads, err), w = 0.5;
  double *r_prev = hb_calloc((size_t)n, sizeof *r_prev, err);
  if (!t_loads || !r_prev) {
    free(t_loads), free(r_prev);
    return HB_ERR_MEM;
  }
  memcpy(t_loads, temp_k, (size_t)n * sizeof *temp_k);
  /* each coupling iteration changes films and contacts a little: the last factor
   * preconditions the next solve (fem refactors when that is slow) */
  fem_steady_opts so; /* set per iteration: inner_tolerances */
  int rc_ = HB_OK;
  for (int it = 0; it < rc->heat.max_iter && !res->converged && rc_ == HB_OK; it++) {
    if (o && o->progress && o->progress("thermal", (double)it / rc->heat.max_iter, o->user)) {
      rc_ = hb_fail(err, HB_ERR_INTERRUPT, "interrupted");
      break;
    }
    rc_ = run_model_update(rc, speed, ta, t_loads, res, err);
    double ts = hb_time_s();
    int loose = inner_tolerances(rc, o, it, res->change_k, &so);
    so.reuse_factor = !(o && (o->exact_inner || (it == 0 && o->fresh_factor)));
    so.solves_expected = RUN_COUPLING_SOLVES;
    if (rc_ == HB_OK) rc_ = fem_solve_steady(p, &so, temp_k, &res->fem, err);
    res->t_solve_s += hb_time_s() - ts;
    if (rc_ == HB_OK && !res->fem.converged)
      rc_ = hb_fail(err, HB_ERR_NUMERIC,
                    "run: the FE solve did not converge (coupling iteration %d, residual %.3g)",
                    it + 1, res->fem.residual_rel);
    if (rc_ < 0) break;
    res->iterations = it + 1;
    res->change_k = field_change(rc, res, temp_k);
    res->converged = res->change_k < rc->heat.tol_k && !loose;
    if (it > 0) w = aitken(n, temp_k, t_loads, r_prev, w);
    for (hb_int i = 0; i < n; i++) {
      r_prev[i] = temp_k[i] - t_loads[i];
      t_loads[i] += w * r_prev[i];
    }
    if (o && o->log)
      fprintf(o->log,
              "  coupling %2d: P = %7.1f W (rows %.1f + %.1f), T contact %.2f / %.2f C, "
              "cavity %.2f C -> change %.3g K%s\n",
              it + 1, res->power_w, res->row[0].power.total_w, res->row[1].power.total_w,
              res->row[0].contact_temp_k - HB_KELVIN_OFFSET,
              res->row[1].contact_temp_k - HB_KELVIN_OFFSET, res->cavity_temp_k - HB_KELVIN_OFFSET,
              res->change_k, w < 1 ? " (relaxed)" : "");
  }
  free(t_loads), free(r_prev);
  HB_CALL(rc_);
  fem_energy_balance(p, temp_k, &res->fem);
  run_model_heat_paths(rc, temp_k, &res->paths);
  res->t_total_s = hb_time_s() - t0;
  if (!res->converged)
    return hb_fail(err, HB_ERR_NUMERIC,
                   "run: the coupling did not settle to %g K in %d iterations "
                   "(last change %.3g K)",
                   rc->heat.tol_k, rc->heat.max_iter, res->change_k);
  return HB_OK;
}

int run_steady_band(run_case *rc, const run_opts *o, run_band_result *b, hb_error *err) {
  hb_int n = run_num_dofs(rc);
  run_opts warm = o ? *o : (run_opts){0};
  run_band keep = rc->band;
  int r = HB_OK;
  rc->band = RUN_BAND_NOMINAL;
  r = run_steady(rc, o, b->temp_k[0], &b->res[0], err);
  for (int e = RUN_BAND_LOW; r == HB_OK && e <= RUN_BAND_HIGH; e++) {
    if (o && o->log) fprintf(o->log, "  band: %s friction\n", e == RUN_BAND_LOW ? "low" : "high");
    memcpy(b->temp_k[e], b->temp_k[0], (size_t)n * sizeof *b->temp_k[e]);
    warm.warm_start = 1;
    rc->band = (run_band)e;
    r = run_steady(rc, &warm, b->temp_k[e], &b->res[e], err);
  }
  rc->band = keep;
  HB_CALL(r);
  /* the loads as at the nominal solution (the outputs map them) */
  run_steady_result scratch;
  HB_CALL(run_model_update(rc, rc->dyn.speed_m_s, rc->heat.ambient_k, b->temp_k[0], &scratch, err));
  return HB_OK;
}
