/* Coupled benchmark of issue 5 (not a test): writes one markdown fragment per part, which
 * tests/bench/coupled.sh joins into results/bench/coupled.md.
 *
 *   --part steady     the coupled steady run of the case through the API (run_case_load +
 *                     run_steady; run 1 on an empty dynamics cache, the others hit it),
 *                     then the FE problem frozen at convergence (run_freeze_problem) with
 *                     its gap pairs bonded, solved by hotbox (fem_solve_steady) and by
 *                     CalculiX 2.20 (SPOOLES, ITERATIVE CHOLESKY) from the same initial
 *                     temperature; and, as a check of the freeze, the frozen problem with
 *                     its gap pairs kept, whose solution must be the coupled field.
 *   --part frozen-tr  the frozen bonded problem from a cold start (ambient) to --tr-end:
 *                     hotbox's fem_transient at --hb-tol RTOL,ATOL and CalculiX (fixed
 *                     increments --ccx-dt) against a hotbox reference at rtol 1e-8.
 *   --part service    the coupled service-day transient (run_transient over --profile),
 *                     interrupted after --sd-budget wall seconds when given.
 *
 * usage: bench_coupled --part P [--case F.ini] [--level L] [--runs N] [--work DIR]
 *        [--profile F.csv] [--tr-end S] [--hb-tol R,A] [--ccx-dt D1,D2,..] [--ccx-tr-solver spooles|itchol]
 *        [--spooles-runs N] [--sd-budget S] --out F.md */
#define _DEFAULT_SOURCE /* wait4, mkdtemp */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench_util.h"
#include "run/run.h"

typedef struct args {
  const char *part, *casefile, *level, *work, *profile, *out, *ccx_dt;
  int runs, spooles_runs, ccx_tr_solver;
  double tr_end_s, hb_rtol, hb_atol, sd_budget_s;
} args;

/* ---- timing of the coupling iterations through the progress callback ----------------- */
typedef struct clock_ctx {
  double t_start, t_first_thermal, t_last;
  double iter_s[64];
  int n_thermal;
} clock_ctx;

static int on_progress(const char *stage, double fraction, void *user) {
  clock_ctx *c = user;
  double now = hb_time_s();
  (void)fraction;
  if (!strcmp(stage, "thermal")) {
    if (c->n_thermal == 0) c->t_first_thermal = now;
    else if (c->n_thermal <= 64) c->iter_s[c->n_thermal - 1] = now - c->t_last;
    c->t_last = now;
    c->n_thermal++;
  }
  return 0;
}

static void load_case(const args *a, const char *cache, run_case **rc) {
  char s_level[64], s_cache[800];
  snprintf(s_level, sizeof s_level, "case.mesh_level=%s", a->level);
  snprintf(s_cache, sizeof s_cache, "heat.cache_dir=%s", cache);
  const char *sets[2] = {s_level, s_cache};
  hb_error e;
  if (run_case_load(a->casefile, 2, sets, rc, &e) < 0) die(&e);
}

static void load_avg(char *buf, size_t n) {
  FILE *la = fopen("/proc/loadavg", "r");
  snprintf(buf, n, "?");
  if (la && fgets(buf, (int)n, la)) buf[strcspn(buf, "\n")] = 0;
  if (la) fclose(la);
}

static void header(FILE *f, const args *a, const char *what) {
  char la[128];
  load_avg(la, sizeof la);
  fprintf(f, "\n## %s\n\n", what);
  fprintf(f, "- command: `bench_coupled --part %s --case %s --level %s --runs %d", a->part,
          a->casefile, a->level, a->runs);
  if (!strcmp(a->part, "frozen-tr"))
    fprintf(f, " --tr-end %g --hb-tol %g,%g --ccx-dt %s --ccx-tr-solver %s", a->tr_end_s,
            a->hb_rtol, a->hb_atol, a->ccx_dt,
            a->ccx_tr_solver == FEM_CCX_SPOOLES ? "spooles" : "itchol");
  fprintf(f, "` (tests/bench/coupled.sh)\n");
  fprintf(f, "- load average at the end of this part (/proc/loadavg): %s\n", la);
  if (!strcmp(a->part, "steady")) machine(f);
}

static double max_diff(const double *x, const double *y, hb_int n) {
  double d = 0;
  for (hb_int i = 0; i < n; i++) d = fmax(d, fabs(x[i] - y[i]));
  return d;
}

/* Max |T_ccx - T| per part (a node counts for every part whose cells use it) from job.dat,
 * as "part x.xx K" list into buf. */
static void ccx_part_diffs(const char *dir, const char *job, const mesh *m, const double *t,
                           char *buf, size_t n) {
  char path[900];
  snprintf(path, sizeof path, "%s/%s.dat", dir, job);
  hb_int nn = mesh_num_nodes(m), nc = mesh_num_cells(m);
  int np = mesh_num_parts(m);
  double *tc = malloc((size_t)nn * sizeof *tc), *worst = calloc((size_t)np, sizeof *worst);
  buf[0] = 0;
  if (ccx_read_dat(path, tc, nn) == nn) {
    const hb_int *cells = mesh_cells(m);
    const int *parts = mesh_cell_parts(m);
    for (hb_int c = 0; c < nc; c++)
      for (int k = 0; k < 8; k++) {
        hb_int v = cells[8 * c + k];
        worst[parts[c]] = fmax(worst[parts[c]], fabs(tc[v] - t[v]));
      }
    for (int q = 0; q < np; q++)
      snprintf(buf + strlen(buf), n - strlen(buf), "%s%s %.2f", q ? ", " : "",
               mesh_part_name(m, q), worst[q]);
  }
  free(tc), free(worst);
}

/* ---- part steady --------------------------------------------------------------------- */
typedef struct steady_run {
  double t_load, t_dyn, t_total, t_fe, t_heat, t_first_iter, t_later_iter;
  int iterations, cache_hit;
  fem_stats fem; /* last coupling iteration's FE solve */
} steady_run;

static void coupled_once(const args *a, const char *cache, steady_run *r, run_case **keep,
                         double **temp_keep, run_steady_result *res_keep) {
  double t0 = hb_time_s();
  run_case *rc = NULL;
  load_case(a, cache, &rc);
  r->t_load = hb_time_s() - t0;
  hb_int n = run_num_dofs(rc);
  double *t = malloc((size_t)n * sizeof *t);
  clock_ctx cl = {.t_start = hb_time_s()};
  run_opts o = {.progress = on_progress, .user = &cl};
  run_steady_result res;
  hb_error e;
  if (run_steady(rc, &o, t, &res, &e) < 0) die(&e);
  double t_end = hb_time_s();
  r->t_total = res.t_total_s;
  r->t_dyn = res.t_dynamics_s;
  r->t_fe = res.t_solve_s;
  r->t_heat = res.t_total_s - res.t_dynamics_s - res.t_solve_s;
  r->iterations = res.iterations;
  r->cache_hit = res.cache == DYN_CACHE_HIT;
  r->fem = res.fem;
  /* iteration wall times: between "thermal" progress calls, the last to the end */
  if (cl.n_thermal >= 1 && cl.n_thermal <= 64) cl.iter_s[cl.n_thermal - 1] = t_end - cl.t_last;
  r->t_first_iter = cl.iter_s[0];
  double later = 0;
  for (int i = 1; i < cl.n_thermal && i < 64; i++) later += cl.iter_s[i];
  r->t_later_iter = cl.n_thermal > 1 ? later / (cl.n_thermal - 1) : NAN;
  if (keep) {
    *keep = rc;
    *temp_keep = t;
    *res_keep = res;
  } else {
    free(t);
    run_case_destroy(&rc);
  }
}

typedef struct frozen_run {
  double t_build, t_solve;
  fem_stats st;
} frozen_run;

/* Builds the frozen problem and solves it from t_init_k (timed separately). */
static void frozen_once(run_case *rc, const double *t_conv, int bond, double t_init_k,
                        double *t_out, frozen_run *fr, fem_problem **keep) {
  hb_error e;
  fem_problem *p = NULL;
  double t0 = hb_time_s();
  if (run_freeze_problem(rc, t_conv, bond, &p, &e) < 0) die(&e);
  fr->t_build = hb_time_s() - t0;
  hb_int n = fem_num_dofs(p);
  for (hb_int i = 0; i < n; i++) t_out[i] = t_init_k;
  fem_steady_opts so = *case_steady_opts(run_case_thermal(rc));
  t0 = hb_time_s();
  if (fem_solve_steady(p, &so, t_out, &fr->st, &e) < 0) die(&e);
  fr->t_solve = hb_time_s() - t0;
  if (!fr->st.converged) fprintf(stderr, "bench: frozen solve did not converge\n"), exit(1);
  if (keep)
    *keep = p;
  else
    fem_problem_destroy(&p);
}

#define MED_OF(arr, n, expr, out)                      \
  do {                                                 \
    double v_[64];                                     \
    for (int i_ = 0; i_ < (n); i_++) v_[i_] = (expr);  \
    (out) = median(v_, (n));                           \
  } while (0)

static void part_steady(const args *a, FILE *f) {
  char cache[700], cmd[800];
  snprintf(cache, sizeof cache, "%s/cache", a->work);
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", cache);
  if (system(cmd) != 0) exit(1);
  steady_run runs[64];
  run_case *rc = NULL;
  double *t_conv = NULL;
  run_steady_result res = {0};
  for (int i = 0; i < a->runs; i++) {
    int last = i == a->runs - 1;
    coupled_once(a, cache, &runs[i], last ? &rc : NULL, last ? &t_conv : NULL, &res);
    fprintf(stderr, "coupled steady run %d: %.2f s (%s)\n", i + 1, runs[i].t_total,
            runs[i].cache_hit ? "cache hit" : "cache miss");
  }
  int nr = a->runs, nh = nr - 1;
  const mesh *m = case_mesh(run_case_thermal(rc));
  hb_int nn = mesh_num_nodes(m);
  double t_init = case_initial_temp_k(run_case_thermal(rc));

  /* the check of the freeze: gap pairs kept, the solution is the coupled field */
  double *t_gap = malloc((size_t)nn * sizeof *t_gap), *t_hb = malloc((size_t)nn * sizeof *t_hb);
  frozen_run fg;
  frozen_once(rc, t_conv, 0, t_init, t_gap, &fg, NULL);
  double d_gap = max_diff(t_gap, t_conv, nn);
  fprintf(stderr, "frozen (gap pairs kept) vs coupled: max |dT| %.3g K\n", d_gap);

  /* the frozen bonded problem: hotbox */
  frozen_run fr[64];
  fem_problem *pb = NULL;
  for (int i = 0; i < nr; i++) {
    frozen_once(rc, t_conv, 1, t_init, t_hb, &fr[i], i == nr - 1 ? &pb : NULL);
    fprintf(stderr, "frozen bonded hotbox run %d: build %.2f s, solve %.2f s\n", i + 1,
            fr[i].t_build, fr[i].t_solve);
  }
  double d_bond = max_diff(t_hb, t_conv, nn);
  /* ... and CalculiX */
  static const char *const jobs[2] = {"frozen_spooles", "frozen_itchol"};
  double ccx_t[2][64], ccx_mb[2][64], ccx_d[2], ccx_med[2];
  char part_d[2048];
  int ccx_n[2] = {a->spooles_runs, nr};
  for (int s = 0; s < 2; s++) {
    char inp[800];
    hb_error e;
    snprintf(inp, sizeof inp, "%s/%s.inp", a->work, jobs[s]);
    fem_ccx_opts co = {.solver = s ? FEM_CCX_ITERATIVE_CHOLESKY : FEM_CCX_SPOOLES,
                       .t_init_k = t_init};
    if (fem_write_ccx_opts(pb, inp, &co, &e) < 0) die(&e);
    for (int i = 0; i < ccx_n[s]; i++) {
      ccx_t[s][i] = run_ccx(a->work, jobs[s], &ccx_mb[s][i]);
      fprintf(stderr, "ccx %s run %d: %.2f s\n", jobs[s], i + 1, ccx_t[s][i]);
    }
    ccx_d[s] = ccx_max_diff(a->work, jobs[s], t_hb, nn);
    if (s == 1) ccx_part_diffs(a->work, jobs[s], m, t_hb, part_d, sizeof part_d);
    ccx_med[s] = median(ccx_t[s], ccx_n[s]);
    ccx_mb[s][0] = median(ccx_mb[s], ccx_n[s]);
  }
  int best = ccx_med[1] < ccx_med[0];

  header(f, a, "1. Steady default case: the coupled run through the API");
  fprintf(f, "- mesh: ABB generator, level `%s`: %lld hexahedra, %lld nodes, %d lumped nodes "
             "(cavity, box interior), %d surface pairs\n", a->level,
          (long long)mesh_num_cells(m), (long long)nn, fem_num_lumped(case_problem((case_def *)run_case_thermal(rc))),
          fem_num_pairs(case_problem((case_def *)run_case_thermal(rc))));
  fprintf(f, "- result: friction %.1f W, cavity %.2f °C, %d coupling iterations to %.3g K\n\n",
          res.power_w, res.cavity_temp_k - HB_KELVIN_OFFSET, res.iterations, res.change_k);
  double v;
  fprintf(f, "| phase | median s (%d runs) |\n|---|---|\n", nr);
  MED_OF(runs, nr, runs[i_].t_load, v);
  fprintf(f, "| case load (mesh generation, problem, surface-pair setup) | %.2f |\n", v);
  fprintf(f, "| dynamics, first run (cache miss, run 1) | %.2f |\n", runs[0].t_dyn);
  if (nh > 0) {
    MED_OF(runs + 1, nh, runs[1 + i_].t_dyn, v);
    fprintf(f, "| dynamics, cache hit (runs 2..%d) | %.3f |\n", nr, v);
  }
  MED_OF(runs, nr, runs[i_].t_heat, v);
  fprintf(f, "| heat updates (SKF moments, split, maps, films; all iterations) | %.3f |\n", v);
  MED_OF(runs, nr, runs[i_].t_fe, v);
  fprintf(f, "| FE solves, all coupling iterations | %.2f |\n", v);
  MED_OF(runs, nr, runs[i_].t_first_iter, v);
  fprintf(f, "| - first coupling iteration (incl. pattern, symbolic analysis) | %.2f |\n", v);
  MED_OF(runs, nr, runs[i_].t_later_iter, v);
  fprintf(f, "| - each later coupling iteration (mean) | %.2f |\n", v);
  MED_OF(runs, nr, runs[i_].t_total, v);
  fprintf(f, "| **run_steady total** | **%.2f** |\n\n", v);
  fprintf(f, "Last coupling iteration's FE solve (the API reports the split of the last solve "
             "only; median of %d):\n\n| FE phase | s |\n|---|---|\n", nr);
  MED_OF(runs, nr, runs[i_].fem.t_assembly_s, v);
  fprintf(f, "| assembly | %.3f |\n", v);
  MED_OF(runs, nr, runs[i_].fem.t_factor_s, v);
  fprintf(f, "| numeric factorisations (%d) | %.3f |\n", runs[0].fem.factorizations, v);
  MED_OF(runs, nr, runs[i_].fem.t_solve_s, v);
  fprintf(f, "| solves (%d Newton iterations, %d PCG) | %.3f |\n", runs[0].fem.iterations,
          runs[0].fem.pcg_iterations, v);
  MED_OF(runs, nr, runs[i_].fem.t_total_s, v);
  fprintf(f, "| total | %.3f |\n\n", v);
  fprintf(f, "Iterations of the runs: %d", runs[0].iterations);
  for (int i = 1; i < nr; i++) fprintf(f, ", %d", runs[i].iterations);
  fprintf(f, "; nnz(L) %.3g, %.3g flop per factorisation.\n", runs[0].fem.nnz_factor,
          runs[0].fem.factor_flops);

  header(f, a, "2. The steady FE problem frozen at convergence, gap pairs bonded: hotbox vs "
               "CalculiX 2.20");
  fprintf(f, "- `run_freeze_problem(rc, T_converged, bond_gaps = 1)`: loads at their converged "
             "coefficients, films to the cavity and box-interior nodes as films to fixed sinks at "
             "%.2f / %.2f °C, gap pairs bonded over their g_max (h 1e8 W/m²K; ccx *TIE)\n",
          fem_lumped_temp(case_problem((case_def *)run_case_thermal(rc)), t_conv, 0) - HB_KELVIN_OFFSET,
          fem_lumped_temp(case_problem((case_def *)run_case_thermal(rc)), t_conv, 1) - HB_KELVIN_OFFSET);
  fprintf(f, "- both from a uniform %.2f °C; hotbox: the case's [solver] (rtol %.0e, utol %.0e "
             "K); ccx: *CONTROLS field tolerance 1e-8\n", t_init - HB_KELVIN_OFFSET,
          case_steady_opts(run_case_thermal(rc))->rtol, case_steady_opts(run_case_thermal(rc))->utol_k);
  fprintf(f, "- check of the freeze (gap pairs kept, bond_gaps = 0): max |T_frozen - "
             "T_coupled| = %.2e K over the mesh nodes\n", d_gap);
  fprintf(f, "- bonding the gap pairs moves the field by up to %.1f K (it is another problem; "
             "the comparison below is on it)\n\n", d_bond);
  double hb_build, hb_solve, hb_pat, hb_ana, hb_fac, hb_sol, hb_asm;
  MED_OF(fr, nr, fr[i_].t_build, hb_build);
  MED_OF(fr, nr, fr[i_].t_solve, hb_solve);
  MED_OF(fr, nr, fr[i_].st.t_pattern_s, hb_pat);
  MED_OF(fr, nr, fr[i_].st.t_assembly_s, hb_asm);
  MED_OF(fr, nr, fr[i_].st.t_analysis_s, hb_ana);
  MED_OF(fr, nr, fr[i_].st.t_factor_s, hb_fac);
  MED_OF(fr, nr, fr[i_].st.t_solve_s, hb_sol);
  fprintf(f, "| hotbox phase | median s (%d runs) |\n|---|---|\n", nr);
  fprintf(f, "| problem build (run_freeze_problem: loads, pair clipping) | %.2f |\n", hb_build);
  fprintf(f, "| sparsity pattern | %.3f |\n| assembly | %.3f |\n| symbolic analysis | %.3f |\n",
          hb_pat, hb_asm, hb_ana);
  fprintf(f, "| numeric factorisations (%d) | %.3f |\n| solves (%d iterations, %d PCG) | %.3f |\n",
          fr[0].st.factorizations, hb_fac, fr[0].st.iterations, fr[0].st.pcg_iterations, hb_sol);
  fprintf(f, "| **fem_solve_steady** | **%.2f** |\n| build + solve | %.2f |\n\n", hb_solve,
          hb_build + hb_solve);
  fprintf(f, "| CalculiX solver | runs | median wall s | peak RSS MB | max |T_ccx - T_hotbox| K |\n"
             "|---|---|---|---|---|\n");
  for (int s = 0; s < 2; s++)
    fprintf(f, "| %s | %d | %.2f | %.0f | %.3g |\n", s ? "ITERATIVE CHOLESKY" : "SPOOLES",
            ccx_n[s], ccx_med[s], ccx_mb[s][0], ccx_d[s]);
  fprintf(f, "\nmax |T_ccx - T_hotbox| per part (ITERATIVE CHOLESKY), K: %s.\n", part_d);
  fprintf(f, "\n**Ratio hotbox / ccx-fastest (%s): solve %.3f, build + solve %.3f** (goal <= 0.5). "
             "ccx's wall time includes reading the deck and setting up the ties.\n",
          best ? "ITERATIVE CHOLESKY" : "SPOOLES", hb_solve / ccx_med[best],
          (hb_build + hb_solve) / ccx_med[best]);
  fprintf(f, "\nnnz(L) %.3g, %.3g flop per factorisation -> %.1f GFlop/s; energy imbalance "
             "%.1e.\n", fr[0].st.nnz_factor, fr[0].st.factor_flops,
          fr[0].st.factor_flops * fr[0].st.factorizations / hb_fac / 1e9, fr[0].st.imbalance_rel);
  fem_problem_destroy(&pb);
  free(t_gap), free(t_hb), free(t_conv);
  run_case_destroy(&rc);
}

/* ---- part frozen-tr ------------------------------------------------------------------ */
static void transient_hb(fem_problem *p, double rtol, double atol, double t0_k, double t_end,
                         double *T, fem_transient_stats *st, double *wall) {
  hb_error e;
  hb_int n = fem_num_dofs(p);
  for (hb_int i = 0; i < n; i++) T[i] = t0_k;
  fem_transient_opts o = {.rtol = rtol, .atol_k = atol};
  fem_transient *tr = NULL;
  double t0 = hb_time_s();
  if (fem_transient_create(p, &o, 0, T, &tr, &e) < 0) die(&e);
  if (fem_transient_advance(tr, t_end, &e) < 0) die(&e);
  fem_transient_get_stats(tr, st);
  *wall = hb_time_s() - t0;
  memcpy(T, fem_transient_temp(tr), (size_t)n * sizeof *T);
  fem_transient_destroy(&tr);
}

static void part_frozen_tr(const args *a, FILE *f) {
  char cache[700];
  snprintf(cache, sizeof cache, "%s/cache", a->work);
  run_case *rc = NULL;
  load_case(a, cache, &rc);
  hb_int nd = run_num_dofs(rc);
  double *t_conv = malloc((size_t)nd * sizeof *t_conv);
  run_steady_result res;
  hb_error e;
  if (run_steady(rc, NULL, t_conv, &res, &e) < 0) die(&e);
  fem_problem *p = NULL;
  if (run_freeze_problem(rc, t_conv, 1, &p, &e) < 0) die(&e);
  hb_int n = fem_num_dofs(p);
  double ta = run_case_ambient_k(rc), *tref = malloc((size_t)n * sizeof *tref),
         *T = malloc((size_t)n * sizeof *T), w_ref, walls[64], err_hb;
  fem_transient_stats sref, st[64];
  transient_hb(p, 1e-8, 1e-6, ta, a->tr_end_s, tref, &sref, &w_ref);
  fprintf(stderr, "reference: %ld steps, %.1f s\n", sref.steps, w_ref);
  for (int i = 0; i < a->runs; i++) {
    transient_hb(p, a->hb_rtol, a->hb_atol, ta, a->tr_end_s, T, &st[i], &walls[i]);
    fprintf(stderr, "hotbox run %d: %.2f s, %ld steps\n", i + 1, walls[i], st[i].steps);
  }
  err_hb = max_diff(T, tref, n);
  double dts[16], ccx_t[16], ccx_mb[16], ccx_err[16], ccx_rich[16];
  double *tc[16];
  int ndt = 0;
  for (const char *c = a->ccx_dt; *c && ndt < 16; ndt++) {
    dts[ndt] = strtod(c, (char **)&c);
    if (*c == ',') c++;
  }
  for (int k = 0; k < ndt; k++) {
    char job[32], path[800];
    snprintf(job, sizeof job, "frozen_tr%d", k);
    snprintf(path, sizeof path, "%s/%s.inp", a->work, job);
    fem_ccx_opts o = {.solver = a->ccx_tr_solver, .t_init_k = ta, .time_end_s = a->tr_end_s,
                      .time_step_s = dts[k]};
    if (fem_write_ccx_opts(p, path, &o, &e) < 0) die(&e);
    ccx_t[k] = run_ccx(a->work, job, &ccx_mb[k]);
    tc[k] = malloc((size_t)n * sizeof *tc[k]);
    snprintf(path, sizeof path, "%s/%s.dat", a->work, job);
    if (ccx_read_dat(path, tc[k], n) != n) fprintf(stderr, "bench: %s incomplete\n", path), exit(1);
    ccx_err[k] = max_diff(tc[k], tref, n);
    /* implicit Euler is first order: e(dt) = C dt, so T(dt_prev) - T(dt) = C (dt_prev - dt) */
    ccx_rich[k] = k ? max_diff(tc[k - 1], tc[k], n) * dts[k] / (dts[k - 1] - dts[k]) : NAN;
    fprintf(stderr, "ccx dt %g s: %.2f s, vs hotbox ref %.4f K, time error %.4f K\n", dts[k],
            ccx_t[k], ccx_err[k], ccx_rich[k]);
  }
  header(f, a, "3b. The frozen problem as a transient: hotbox vs CalculiX at equal accuracy");
  fprintf(f, "- the steady problem of part 2 on the `%s` mesh (frozen at the converged field of "
             "this level, gap pairs bonded), %lld nodes, from a uniform %.2f °C (ambient) to "
             "%.0f s with the loads applied at t = 0 (friction %.1f W)\n", a->level,
          (long long)n, ta - HB_KELVIN_OFFSET, a->tr_end_s, res.power_w);
  fprintf(f, "- hotbox's error: max over the nodes of |T - T_ref| at %.0f s, T_ref hotbox at "
             "rtol 1e-8, atol 1e-6 K (%ld steps, %.1f s)\n", a->tr_end_s, sref.steps, w_ref);
  fprintf(f, "- ccx's error in time: ccx and hotbox differ in space (ccx's node-to-face *TIE "
             "against hotbox's mortar bonded pairs on the roller, rib, cage and seal contacts: "
             "part 2), which dwarfs either's time error, so ccx's time error is measured against "
             "its own increments: implicit Euler is first order, e(dt) = C dt, and the max over "
             "the nodes of |T(dt_prev) - T(dt)| dt / (dt_prev - dt) estimates e(dt) "
             "(Richardson)\n\n");
  double v[6][64];
  for (int i = 0; i < a->runs; i++) {
    double x[6] = {walls[i], st[i].t_residual_s, st[i].t_jacobian_s, st[i].t_factor_s,
                   st[i].t_solve_s, st[i].t_energy_s};
    for (int k = 0; k < 6; k++) v[k][i] = x[k];
  }
  const char *names[6] = {"total (create + integrate)", "residuals", "Jacobian assembly",
                          "factorisations", "solves", "energy quadrature"};
  fprintf(f, "hotbox fem_transient, rtol %.0e, atol %.0e K (median of %d):\n\n| phase | s |\n"
             "|---|---|\n", a->hb_rtol, a->hb_atol, a->runs);
  double med[6];
  for (int k = 0; k < 6; k++) {
    med[k] = median(v[k], a->runs);
    fprintf(f, "| %s | %.2f |\n", names[k], med[k]);
  }
  fprintf(f, "\nsteps %ld, residuals %ld, factorisations %ld, solves %ld, error-test failures "
             "%ld; **max error %.4f K**\n\n", st[0].steps, st[0].residuals,
          st[0].factorizations, st[0].solves, st[0].err_test_fails, err_hb);
  fprintf(f, "CalculiX 2.20 (*HEAT TRANSFER, DIRECT, %s, fixed increments, implicit Euler):"
             "\n\n| increment s | increments | wall s | peak RSS MB | time error K (Richardson) "
             "| max |T - T_ref,hotbox| K |\n|---|---|---|---|---|---|\n",
          a->ccx_tr_solver == FEM_CCX_SPOOLES ? "SPOOLES" : "ITERATIVE CHOLESKY");
  int pick = -1;
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (int k = 0; k < ndt; k++) {
    double incs = ceil(a->tr_end_s / dts[k] - 1e-9);
    fprintf(f, "| %g | %.0f | %.2f | %.0f | %.4f | %.4f |\n", dts[k], incs, ccx_t[k], ccx_mb[k],
            ccx_rich[k], ccx_err[k]);
    if (k && ccx_rich[k] <= 1.5 * err_hb && (pick < 0 || dts[k] > dts[pick])) pick = k;
    sx += incs, sy += ccx_t[k], sxx += incs * incs, sxy += incs * ccx_t[k];
  }
  if (pick >= 0) {
    fprintf(f, "\nAt equal accuracy (the largest ccx increment whose time error is at most 1.5x "
               "hotbox's: %g s, %.4f K vs %.4f K): **ratio hotbox / ccx = %.3f** (goal <= 0.2)."
               "\n", dts[pick], ccx_rich[pick], err_hb, med[0] / ccx_t[pick]);
  } else if (ndt >= 2) {
    /* wall = w0 + w1 increments (least squares over the runs); dt for hotbox's error from C */
    double w1 = (ndt * sxy - sx * sy) / (ndt * sxx - sx * sx), w0 = (sy - w1 * sx) / ndt;
    double c = ccx_rich[ndt - 1] / dts[ndt - 1], dt_eq = err_hb / c,
           n_eq = ceil(a->tr_end_s / dt_eq), t_eq = w0 + w1 * n_eq;
    fprintf(f, "\nNo ccx increment tried reaches hotbox's error %.4f K. Extrapolated: C = %.3g "
               "K/s from the smallest increment, so equal accuracy needs dt = %.3g s (%.0f "
               "increments); ccx's wall time fits %.2f s + %.3f s per increment over the runs "
               "above, i.e. about %.0f s. **Ratio hotbox / ccx at equal accuracy = %.3f "
               "(extrapolated)** (goal <= 0.2); against the most accurate increment measured "
               "(%g s, %.4f K, %.1fx hotbox's error) it is %.3f.\n", err_hb, c, dt_eq, n_eq, w0,
            w1, t_eq, med[0] / t_eq, dts[ndt - 1], ccx_rich[ndt - 1],
            ccx_rich[ndt - 1] / err_hb, med[0] / ccx_t[ndt - 1]);
  }
  for (int k = 0; k < ndt; k++) free(tc[k]);
  free(T), free(tref), free(t_conv);
  fem_problem_destroy(&p);
  run_case_destroy(&rc);
}

/* ---- part service -------------------------------------------------------------------- */
typedef struct sd_clock {
  double t0, budget_s; /* start; wall-time budget (0: none), then the run is interrupted */
} sd_clock;
static int sd_progress(const char *stage, double fraction, void *user) {
  const sd_clock *c = user;
  (void)fraction;
  return !strcmp(stage, "transient") && c->budget_s > 0 && hb_time_s() - c->t0 > c->budget_s;
}

static void part_service(const args *a, FILE *f) {
  char cache[700], dir[800], cmd[900];
  snprintf(cache, sizeof cache, "%s/cache_service", a->work);
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", cache);
  if (system(cmd) != 0) exit(1);
  hb_error e;
  case_profile *prof = NULL;
  if (case_profile_read(a->profile, &prof, &e) < 0) die(&e);
  double wall[64], pre[64], v[6][64];
  fem_transient_stats st[64];
  long nrun = a->runs;
  for (int i = 0; i < nrun; i++) {
    run_case *rc = NULL;
    double t0 = hb_time_s();
    load_case(a, cache, &rc);
    double t_load = hb_time_s() - t0;
    snprintf(dir, sizeof dir, "%s/service_%d", a->work, i);
    sd_clock c = {hb_time_s(), a->sd_budget_s};
    run_opts ro = {.progress = sd_progress, .user = &c};
    run_transient_opts to = {.run = &ro, .dir = dir};
    int r = run_transient(rc, prof, &to, &st[i], &e);
    if (r < 0 && r != HB_ERR_INTERRUPT) die(&e);
    wall[i] = hb_time_s() - c.t0;
    pre[i] = wall[i] - st[i].t_total_s; /* dynamics table, create, outputs */
    double x[6] = {t_load, pre[i], st[i].t_residual_s, st[i].t_jacobian_s, st[i].t_factor_s,
                   st[i].t_solve_s};
    for (int k = 0; k < 6; k++) v[k][i] = x[k];
    fprintf(stderr, "service day run %d: %.1f s (integration %.1f s, %ld steps)\n", i + 1,
            wall[i], st[i].t_total_s, st[i].steps);
    run_case_destroy(&rc);
  }
  header(f, a, "3a. The service-day transient (coupled, run_transient)");
  fprintf(f, "- profile `%s` (%.1f h), cold start at its first ambient; dynamics table of the "
             "case's [transient] speeds; run 1 on an empty dynamics cache\n", a->profile,
          case_profile_duration_s(prof) / 3600);
  fprintf(f, "- IDA tolerances: the case's [transient] rtol / atol_k; outputs (history rows) "
             "every [transient] history_every_s, read off IDA's interpolating polynomial (dense output: IDA stops at the profile's points and the snapshots only)\n");
  double dur = case_profile_duration_s(prof);
  if (st[0].t_s < dur - 1e-6)
    fprintf(f, "- **not run to the end**: stopped by the wall-time budget of %.0f s "
               "(--sd-budget) at t = %.0f s = %.2f h of %.1f h; the numbers below are for that "
               "part of the day. At the same rate the whole day would take about %.0f s "
               "(%.1f h; a linear extrapolation in simulated time)\n",
            a->sd_budget_s, st[0].t_s, st[0].t_s / 3600, dur / 3600,
            (wall[0] - pre[0]) * dur / st[0].t_s + pre[0],
            ((wall[0] - pre[0]) * dur / st[0].t_s + pre[0]) / 3600);
  fprintf(f, "\n");
  fprintf(f, "| phase | run 1 s |%s\n|---|---|%s\n", nrun > 1 ? " median of runs 2.. s |" : "",
          nrun > 1 ? "---|" : "");
  const char *names[6] = {"case load", "dynamics table + setup (wall before/after integration)",
                          "residuals (incl. load updates)", "Jacobian assembly",
                          "factorisations", "solves"};
  for (int k = 0; k < 6; k++) {
    fprintf(f, "| %s | %.2f |", names[k], v[k][0]);
    if (nrun > 1) fprintf(f, " %.2f |", median(v[k] + 1, (int)nrun - 1));
    fprintf(f, "\n");
  }
  double w1 = nrun > 1 ? median(wall + 1, (int)nrun - 1) : 0;
  fprintf(f, "| **run_transient wall** | **%.2f** |", wall[0]);
  if (nrun > 1) fprintf(f, " **%.2f** |", w1);
  fprintf(f, "\n\nIDA to t = %.0f s: steps %ld, residuals %ld, Jacobians %ld, factorisations %ld, solves %ld, "
             "nonlinear iterations %ld, error-test failures %ld, last order %d; energy imbalance "
             "%.2e.\n", st[0].t_s, st[0].steps, st[0].residuals, st[0].jacobians, st[0].factorizations,
          st[0].solves, st[0].nonlin_iters, st[0].err_test_fails, st[0].last_order,
          st[0].imbalance_rel);
  case_profile_destroy(&prof);
}

int main(int argc, char **argv) {
  args a = {.part = "steady", .casefile = "cases/default.ini", .level = "medium",
            .work = "/tmp/hotbox_bench_coupled", .profile = "loads/profiles/service_day.csv",
            .out = NULL, .ccx_dt = "600,300,120", .runs = 3, .spooles_runs = 1,
            .ccx_tr_solver = FEM_CCX_ITERATIVE_CHOLESKY,
            .tr_end_s = 7200, .hb_rtol = 1e-4, .hb_atol = 1e-3};
  for (int i = 1; i + 1 < argc; i += 2) {
    const char *k = argv[i], *v = argv[i + 1];
    if (!strcmp(k, "--part")) a.part = v;
    else if (!strcmp(k, "--case")) a.casefile = v;
    else if (!strcmp(k, "--level")) a.level = v;
    else if (!strcmp(k, "--work")) a.work = v;
    else if (!strcmp(k, "--profile")) a.profile = v;
    else if (!strcmp(k, "--out")) a.out = v;
    else if (!strcmp(k, "--ccx-dt")) a.ccx_dt = v;
    else if (!strcmp(k, "--runs")) a.runs = atoi(v);
    else if (!strcmp(k, "--spooles-runs")) a.spooles_runs = atoi(v);
    else if (!strcmp(k, "--ccx-tr-solver"))
      a.ccx_tr_solver = strcmp(v, "spooles") ? FEM_CCX_ITERATIVE_CHOLESKY : FEM_CCX_SPOOLES;
    else if (!strcmp(k, "--tr-end")) a.tr_end_s = atof(v);
    else if (!strcmp(k, "--sd-budget")) a.sd_budget_s = atof(v);
    else if (!strcmp(k, "--hb-tol")) sscanf(v, "%lf,%lf", &a.hb_rtol, &a.hb_atol);
    else {
      fprintf(stderr, "bench_coupled: unknown option %s\n", k);
      return 2;
    }
  }
  if (!a.out) {
    fprintf(stderr, "bench_coupled: --out is required\n");
    return 2;
  }
  if (a.runs < 1 || a.runs > 64) a.runs = 3;
  if (a.spooles_runs < 1 || a.spooles_runs > 64) a.spooles_runs = 1;
  hb_error e;
  if (hb_mkdir_p(a.work, &e) < 0) die(&e);
  hb_out o;
  if (hb_out_open(&o, a.out, &e) < 0) die(&e);
  if (!strcmp(a.part, "steady")) part_steady(&a, o.f);
  else if (!strcmp(a.part, "frozen-tr")) part_frozen_tr(&a, o.f);
  else if (!strcmp(a.part, "service")) part_service(&a, o.f);
  else {
    fprintf(stderr, "bench_coupled: unknown part '%s'\n", a.part);
    return 2;
  }
  if (hb_out_commit(&o, &e) < 0) die(&e);
  printf("wrote %s\n", a.out);
  return 0;
}
