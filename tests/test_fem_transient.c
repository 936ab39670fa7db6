/* fem transient (IDA + CHOLMOD): analytic, steady-limit and conservation checks.
 *  (a) lumped body: a 20 mm copper-like cube with k = 1e5 W/mK (Biot h L / k = 2e-6)
 *      cooled by a film h = 10 W/m2K on all faces follows
 *        T = T_inf + (T0 - T_inf) exp(-h A t / (rho c V))
 *      (the uniform field is exact in the FE space: 1'C 1 = rho c V, 1'K 1 = 0); checked
 *      at t = tau/2, tau, 2 tau, 4 tau within 1e-4 relative to T - T_inf (IDA rtol 1e-8);
 *  (g) on that smooth problem IDA must reuse its factorisations: factorisations <=
 *      steps / 2 (counts printed);
 *  (d) a steel bar with a flux in, a film out, radiation and k(T), run for 40 film time
 *      constants at constant data, ends at the steady solution (fem_solve_steady) within
 *      0.01 K at every node;
 *  (e) energy: int (in - out) dt over the run (2-point Gauss per step on IDA's
 *      interpolant) equals the stored energy change sum_a C_a (T_a - T_a0) within 1e-4
 *      relative, with constant data and with a profile-like film h(t), T_sink(t) and a
 *      flux switched by a callback (consistent and lumped capacity);
 *  checkpoint: a run stopped half way, its state copied into a second transient
 *      (fem_transient_set_state) and resumed ends within 1e-6 K of the uninterrupted run
 *      (both restart IDA at order 1 only in the second: the difference is bounded by the
 *      tolerances, 1e-6 K is 100 x the atol used);
 *  errors: zero heat capacity names the part; a bad output time. */
#include <math.h>
#include <stdlib.h>

#include "fem_testutil.h"

static fem_transient *start(fem_problem *p, const fem_transient_opts *o, const double *T0) {
  hb_error err;
  fem_transient *tr = NULL;
  CHECK_OK(fem_transient_create(p, o, 0.0, T0, &tr, &err), &err);
  return tr;
}

static void print_stats(const char *what, const fem_transient *tr) {
  fem_transient_stats st;
  fem_transient_get_stats(tr, &st);
  printf("     %s: t %.6g s, %ld steps, order %d, %ld residuals, %ld factorisations, %ld "
         "solves, %ld error-test and %ld convergence failures; E_in %.6g J, E_out %.6g J, "
         "stored %.6g J\n",
         what, st.t_s, st.steps, st.last_order, st.residuals, st.factorizations, st.solves,
         st.err_test_fails, st.nonlin_conv_fails, st.energy_in_j, st.energy_out_j,
         st.stored_j);
}

/* ---- (a), (g) ------------------------------------------------------------------------ */

static void lumped_body(void) {
  hb_error err;
  const double L = 0.02, h = 10, rho = 8900, cp = 385, T0 = 400, Tinf = 300;
  mesh *m = NULL;
  CHECK_OK(mesh_block(2, 2, 2, L, L, L, &m, &err), &err);
  fem_problem *p = NULL;
  CHECK_OK(fem_problem_create(m, &p, &err), &err);
  fem_material mat = {1e5, 0, NULL, NULL, rho, cp};
  CHECK_OK(fem_set_material(p, 0, &mat, &err), &err);
  for (int s = 0; s < mesh_num_surfaces(m); s++)
    CHECK_OK(fem_add_film(p, s, h, Tinf, NULL, NULL, &err), &err);
  hb_int n = fem_num_dofs(p);
  double *T = calloc((size_t)n, sizeof *T);
  for (hb_int i = 0; i < n; i++) T[i] = T0;
  fem_transient_opts o = {.rtol = 1e-8, .atol_k = 1e-8};
  fem_transient *tr = start(p, &o, T);
  const double tau = rho * cp * L / (6 * h), ts[4] = {0.5 * tau, tau, 2 * tau, 4 * tau};
  double worst = 0;
  for (int k = 0; k < 4; k++) {
    CHECK_OK(fem_transient_advance(tr, ts[k], &err), &err);
    const double *Tt = fem_transient_temp(tr);
    double want = Tinf + (T0 - Tinf) * exp(-ts[k] / tau);
    for (hb_int i = 0; i < n; i++) worst = fmax(worst, fabs(Tt[i] - want) / (want - Tinf));
    printf("     t = %.4g tau: T %.9f K, analytic %.9f K\n", ts[k] / tau, Tt[0], want);
  }
  CHECK_NEAR(worst, 0, 1e-4, "(a) lumped body: max |T - T_exact| / (T_exact - T_inf)");
  print_stats("(a) lumped body", tr);
  fem_transient_stats st;
  fem_transient_get_stats(tr, &st);
  int ok = st.factorizations <= st.steps / 2;
  printf("%s (g) factorisations %ld <= steps / 2 = %ld (solves %ld)\n", ok ? "ok  " : "FAIL",
         st.factorizations, st.steps / 2, st.solves);
  CHECK(ok, "(g) factorisations <= steps / 2");
  CHECK_NEAR(st.imbalance_rel, 0, 1e-4, "(e) lumped body: energy imbalance (relative)");
  fem_transient_destroy(&tr);
  free(T);
  fem_problem_destroy(&p);
  mesh_destroy(&m);
}

/* ---- (d), (e), checkpoint ------------------------------------------------------------ */

static const double KT_T[3] = {300.0, 500.0, 800.0}, KT_K[3] = {45.0, 38.0, 30.0};

typedef struct bar {
  mesh *m;
  fem_problem *p;
  int film, flux;  /* load indices */
} bar;

static bar make_bar(void) {
  hb_error err;
  bar b = {0};
  CHECK_OK(mesh_block(16, 3, 3, 0.16, 0.03, 0.03, &b.m, &err), &err);
  CHECK_OK(fem_problem_create(b.m, &b.p, &err), &err);
  fem_material mat = {0, 3, KT_T, KT_K, 7800, 460};
  CHECK_OK(fem_set_material(b.p, 0, &mat, &err), &err);
  CHECK_OK(fem_add_flux(b.p, mesh_find_surface(b.m, "xmin"), 2e4, NULL, NULL, &err), &err);
  b.flux = fem_num_loads(b.p) - 1;
  CHECK_OK(fem_add_film(b.p, mesh_find_surface(b.m, "xmax"), 400, 300, NULL, NULL, &err), &err);
  b.film = fem_num_loads(b.p) - 1;
  CHECK_OK(fem_add_radiation(b.p, mesh_find_surface(b.m, "ymax"), 0.8, 290, &err), &err);
  return b;
}

static void bar_free(bar *b) {
  fem_problem_destroy(&b->p);
  mesh_destroy(&b->m);
}

static void steady_limit(void) {
  hb_error err;
  bar b = make_bar();
  hb_int n = fem_num_dofs(b.p);
  double *T = calloc((size_t)n, sizeof *T), *Ts = calloc((size_t)n, sizeof *Ts);
  for (hb_int i = 0; i < n; i++) T[i] = 300;
  fem_transient_opts o = {.rtol = 1e-7, .atol_k = 1e-6};
  fem_transient *tr = start(b.p, &o, T);
  /* film time constant rho c V / (h A) = 7800 * 460 * 0.16 / 400 = 1435 s */
  const double t_end = 40 * 1435.2;
  CHECK_OK(fem_transient_advance(tr, t_end, &err), &err);
  print_stats("(d) bar to steady", tr);
  fem_test_solve(b.p, b.m, 300, Ts, "(d) bar, steady");
  const double *Tt = fem_transient_temp(tr);
  double d = 0, tmax = 0;
  for (hb_int i = 0; i < n; i++) {
    d = fmax(d, fabs(Tt[i] - Ts[i]));
    tmax = fmax(tmax, Ts[i]);
  }
  printf("     steady max T %.4f K\n", tmax);
  CHECK_NEAR(d, 0, 0.01, "(d) max |T(40 tau) - T_steady| (K)");
  fem_transient_stats st;
  fem_transient_get_stats(tr, &st);
  CHECK_NEAR(st.imbalance_rel, 0, 1e-4, "(e) bar, constant data: energy imbalance (rel)");
  fem_transient_destroy(&tr);
  free(T);
  free(Ts);
  bar_free(&b);
}

/* A service-profile-like schedule: h and T_sink ramp with "speed", the flux switches off
 * during a stop (continuous in t, with kinks: what an operating profile gives). */
static int profile(double t, const double *temp_k, fem_problem *p, void *user) {
  (void)temp_k;
  const bar *b = user;
  double s = t < 600 ? t / 600 : (t < 1800 ? 1 : (t < 2400 ? (2400 - t) / 600 : 0.2));
  hb_error err;
  HB_CALL(fem_set_film(p, b->film, 20 + 380 * s, 290 + 15 * s, &err));
  return fem_set_flux(p, b->flux, 2e4 * s, &err);
}

static void energy_profile(int lumped) {
  hb_error err;
  bar b = make_bar();
  hb_int n = fem_num_dofs(b.p);
  double *T = calloc((size_t)n, sizeof *T);
  for (hb_int i = 0; i < n; i++) T[i] = 300;
  fem_transient_opts o = {.rtol = 1e-6, .atol_k = 1e-5, .tdep = profile, .tdep_user = &b,
                          .lumped_capacity = lumped};
  fem_transient *tr = start(b.p, &o, T);
  double touts[6] = {300, 900, 1500, 2100, 2700, 3600};
  CHECK_OK(fem_transient_run(tr, touts, 6, NULL, NULL, &err), &err);
  char what[128];
  snprintf(what, sizeof what, "(e) profile, %s capacity", lumped ? "lumped" : "consistent");
  print_stats(what, tr);
  fem_transient_stats st;
  fem_transient_get_stats(tr, &st);
  snprintf(what, sizeof what, "(e) profile, %s C: energy imbalance (rel)",
           lumped ? "lumped" : "consistent");
  CHECK_NEAR(st.imbalance_rel, 0, 1e-4, what);
  fem_transient_destroy(&tr);
  free(T);
  bar_free(&b);
}

/* Dense output (fem_transient_run_dense): outputs every 30 s over the hour of the profile,
 * the integrator stopping only at its kinks (600, 1800, 2400 s), against stopping at every
 * output. Both within 2e-3 K of a reference at rtol 1e-10 at every output (rtol 1e-6, a 71 K
 * rise; measured 1.3e-3 K dense with its longer steps, 0.6e-3 K stopping), the dense run in
 * fewer steps (235 against 379); an interrupt at an interpolated output still delivers every
 * output up to the integrator's time. */
typedef struct dense_rec {
  hb_int n;
  int k, stop_at;
  double *T; /* 120 x n */
} dense_rec;

static int record(double t_s, const double *temp_k, const fem_transient_stats *st, void *user,
                  hb_error *err) {
  (void)t_s, (void)st;
  dense_rec *r = user;
  memcpy(r->T + (size_t)r->k++ * r->n, temp_k, (size_t)r->n * sizeof *temp_k);
  if (r->stop_at && r->k == r->stop_at) return hb_fail(err, HB_ERR_INTERRUPT, "interrupted");
  return HB_OK;
}

static void dense_output(void) {
  hb_error err;
  bar b = make_bar();
  hb_int n = fem_num_dofs(b.p);
  enum { NO = 120 };
  double *T = calloc((size_t)n, sizeof *T), touts[NO];
  unsigned char stop[NO];
  for (hb_int i = 0; i < n; i++) T[i] = 300;
  for (int i = 0; i < NO; i++) {
    touts[i] = 30.0 * (i + 1);
    stop[i] = touts[i] == 600 || touts[i] == 1800 || touts[i] == 2400;
  }
  fem_transient_opts o = {.rtol = 1e-6, .atol_k = 1e-5, .tdep = profile, .tdep_user = &b};
  dense_rec ra = {n, 0, 0, calloc((size_t)NO * n, sizeof(double))};
  dense_rec rb = {n, 0, 0, calloc((size_t)NO * n, sizeof(double))};
  fem_transient *a = start(b.p, &o, T), *c = start(b.p, &o, T);
  CHECK_OK(fem_transient_run(a, touts, NO, record, &ra, &err), &err);
  CHECK_OK(fem_transient_run_dense(c, touts, stop, NO, record, &rb, &err), &err);
  /* the reference: tight tolerances, stopping at every output */
  fem_transient_opts ot = o;
  ot.rtol = 1e-10, ot.atol_k = 1e-9;
  dense_rec rr = {n, 0, 0, calloc((size_t)NO * n, sizeof(double))};
  fem_transient *ref = start(b.p, &ot, T);
  CHECK_OK(fem_transient_run(ref, touts, NO, record, &rr, &err), &err);
  fem_transient_destroy(&ref);
  double ea = 0, ec = 0, rise = 0;
  for (size_t i = 0; i < (size_t)NO * n; i++) {
    ea = fmax(ea, fabs(ra.T[i] - rr.T[i]));
    ec = fmax(ec, fabs(rb.T[i] - rr.T[i]));
    rise = fmax(rise, rr.T[i] - 300);
  }
  free(rr.T);
  fem_transient_stats sa, sc;
  fem_transient_get_stats(a, &sa);
  fem_transient_get_stats(c, &sc);
  printf("     dense output: %ld steps against %ld stopping at every output; rise %.1f K; "
         "error against rtol 1e-10: %.2g K dense, %.2g K stopping\n", sc.steps, sa.steps, rise,
         ec, ea);
  CHECK(ra.k == NO && rb.k == NO, "dense output: every output delivered (%d, %d)", ra.k, rb.k);
  CHECK(rise > 20, "dense output: the bar heats (%.1f K)", rise);
  CHECK_NEAR(ec, 0, 2e-3, "dense output: max |T_dense - T_ref| over 120 outputs (K)");
  CHECK_NEAR(ea, 0, 2e-3, "stopping at every output: max |T - T_ref| (K)");
  CHECK(sc.steps < 0.8 * sa.steps, "dense output: fewer steps (%ld against %ld)", sc.steps,
        sa.steps);
  fem_transient_destroy(&c);
  /* interrupted at output 50 (1500 s, interpolated) */
  c = start(b.p, &o, T);
  rb.k = 0, rb.stop_at = 50;
  int rc = fem_transient_run_dense(c, touts, stop, NO, record, &rb, &err);
  double tc = fem_transient_time(c);
  int upto = 0;
  while (upto < NO && touts[upto] <= tc) upto++;
  CHECK(rc == HB_ERR_INTERRUPT, "dense output: the interrupt is returned (%d)", rc);
  CHECK(rb.k == upto && rb.k >= 50, "dense output: %d outputs delivered up to t = %.0f s (%d "
        "there)", rb.k, tc, upto);
  fem_transient_destroy(&a), fem_transient_destroy(&c);
  free(T), free(ra.T), free(rb.T);
  bar_free(&b);
}

static void checkpoint(void) {
  hb_error err;
  bar b = make_bar();
  hb_int n = fem_num_dofs(b.p);
  double *T = calloc((size_t)n, sizeof *T), *Tp = calloc((size_t)n, sizeof *Tp);
  for (hb_int i = 0; i < n; i++) T[i] = 300;
  fem_transient_opts o = {.rtol = 1e-8, .atol_k = 1e-8, .tdep = profile, .tdep_user = &b};
  fem_transient *a = start(b.p, &o, T), *c = start(b.p, &o, T);
  CHECK_OK(fem_transient_advance(a, 1000, &err), &err);
  fem_transient_state s;
  fem_transient_get_state(a, &s, T, Tp);
  CHECK_OK(fem_transient_set_state(c, &s, T, Tp, &err), &err);
  CHECK_OK(fem_transient_advance(a, 3000, &err), &err);
  CHECK_OK(fem_transient_advance(c, 3000, &err), &err);
  const double *Ta = fem_transient_temp(a), *Tc = fem_transient_temp(c);
  double d = 0;
  for (hb_int i = 0; i < n; i++) d = fmax(d, fabs(Ta[i] - Tc[i]));
  CHECK_NEAR(d, 0, 1e-6, "checkpoint: max |T_resumed - T_straight| at 3000 s (K)");
  fem_transient_stats sa, sc;
  fem_transient_get_stats(a, &sa);
  fem_transient_get_stats(c, &sc);
  CHECK_NEAR(sc.energy_in_j, sa.energy_in_j, 1e-6 * fabs(sa.energy_in_j),
             "checkpoint: E_in resumed vs straight (J)");
  CHECK_NEAR(sc.imbalance_rel, 0, 1e-4, "checkpoint: resumed energy imbalance (rel)");
  fem_transient_destroy(&a);
  fem_transient_destroy(&c);
  free(T);
  free(Tp);
  bar_free(&b);
}

static void errors(void) {
  hb_error err;
  mesh *m = NULL;
  CHECK_OK(mesh_block(2, 2, 2, 1, 1, 1, &m, &err), &err);
  fem_problem *p = NULL;
  CHECK_OK(fem_problem_create(m, &p, &err), &err);
  fem_material mat = {10, 0, NULL, NULL, 0, 500};
  CHECK_OK(fem_set_material(p, 0, &mat, &err), &err);
  double T[27];
  for (int i = 0; i < 27; i++) T[i] = 300;
  fem_transient *tr = NULL;
  fem_test_error(fem_transient_create(p, NULL, 0, T, &tr, &err), &err, "part 'block'");
  mat.rho_kg_m3 = 1000;
  CHECK_OK(fem_set_material(p, 0, &mat, &err), &err);
  fem_transient_opts o = {.rtol = 2};
  fem_test_error(fem_transient_create(p, &o, 0, T, &tr, &err), &err, "rtol");
  CHECK_OK(fem_transient_create(p, NULL, 0, T, &tr, &err), &err);
  fem_test_error(fem_transient_advance(tr, -1, &err), &err, "output time");
  fem_test_error(fem_set_film(p, 0, 1, 300, &err), &err, "is not a film");
  fem_transient_destroy(&tr);
  fem_transient_destroy(&tr); /* NULL-safe */
  fem_problem_destroy(&p);
  mesh_destroy(&m);
}

int main(void) {
  lumped_body();
  steady_limit();
  energy_profile(0);
  energy_profile(1);
  dense_output();
  checkpoint();
  errors();
  return test_summary();
}
