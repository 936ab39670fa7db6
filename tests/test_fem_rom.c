/* fem_rom against the full FE transient (IDA + CHOLMOD) on a steel bar 0.16 x 0.04 x 0.04 m:
 * a heat flux q(t) into xmin (a minute-scale run-up and stop), a film on xmax to an ambient
 * T_a(t) with h depending on time and, nonlinearly, on the xmax mean temperature (a natural
 * convection floor, h = h0(t) + c |T_xmax - T_a|^(1/3)): the reduced model evaluates its
 * coefficients from its own outputs, the full transient from its field. Checks:
 *  - the steady outputs at a training point equal the full steady solution (1e-6 K);
 *  - the transient outputs agree with the full transient within 0.05 K over 2 h (the bar
 *    heats by ~60 K);
 *  - the model's file round trip and a stale key rejected. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fem_testutil.h"

#define TA0 293.15

typedef struct bar {
  mesh *m;
  fem_problem *p;
  fem_material mat;
  int s_in, s_out;
  double *w_in, *w_out; /* surface-mean weights */
} bar;

static double q_of_t(double t) { /* W/m2: run-up over 10 min, cruise, stop at 1 h */
  if (t < 600) return 2e4 * t / 600;
  if (t < 3600) return 2e4;
  return 0;
}
static double h0_of_t(double t) { return t < 3600 ? 60 + 20 * sin(t / 900) : 15; }
static double ta_of_t(double t) { return TA0 + 3 * sin(t / 3000); }
static double h_of(double t, double t_out) { return h0_of_t(t) + 2.0 * cbrt(fabs(t_out - ta_of_t(t))); }

static void surface_weights(const mesh *m, int s, double *w) {
  hb_int nf;
  const hb_int *fc;
  const int *ff;
  mesh_surface_faces(m, s, &nf, &fc, &ff);
  for (hb_int i = 0; i < nf; i++)
    for (int a = 0; a < 4; a++) w[mesh_cells(m)[8 * fc[i] + MESH_HEX_FACE[ff[i]][a]]] += 0.25 / nf;
}

static double wdot(hb_int n, const double *w, const double *t) {
  double s = 0;
  for (hb_int i = 0; i < n; i++) s += w[i] * t[i];
  return s;
}

static void bar_create(bar *b) {
  hb_error err;
  CHECK_OK(mesh_block(16, 4, 4, 0.16, 0.04, 0.04, &b->m, &err), &err);
  CHECK_OK(fem_problem_create(b->m, &b->p, &err), &err);
  b->mat = (fem_material){.k_w_mk = 46.6, .rho_kg_m3 = 7850, .cp_j_kgk = 470};
  CHECK_OK(fem_set_material(b->p, 0, &b->mat, &err), &err);
  b->s_in = mesh_find_surface(b->m, "xmin"), b->s_out = mesh_find_surface(b->m, "xmax");
  CHECK_OK(fem_add_flux(b->p, b->s_in, 0, NULL, NULL, &err), &err); /* load 0 */
  CHECK_OK(fem_add_film(b->p, b->s_out, 0, TA0, NULL, NULL, &err), &err); /* load 1 */
  hb_int n = mesh_num_nodes(b->m);
  b->w_in = calloc((size_t)n, sizeof(double)), b->w_out = calloc((size_t)n, sizeof(double));
  surface_weights(b->m, b->s_in, b->w_in);
  surface_weights(b->m, b->s_out, b->w_out);
}

static void bar_destroy(bar *b) {
  fem_problem_destroy(&b->p);
  mesh_destroy(&b->m);
  free(b->w_in), free(b->w_out);
}

/* The full model's loads at (t, T). */
static int full_tdep(double t, const double *T, fem_problem *p, void *user) {
  bar *b = user;
  hb_error err;
  HB_CALL(fem_problem_set_flux(p, 0, q_of_t(t), &err));
  return fem_problem_set_film(p, 1, h_of(t, wdot(mesh_num_nodes(b->m), b->w_out, T)), ta_of_t(t), &err);
}

/* The reduced model's: theta = h, u = (q, h T_a). */
static int rom_coef(double t, const double *z, double *theta, double *u, void *user, hb_error *err) {
  (void)user, (void)err;
  theta[0] = h_of(t, z[1]);
  u[0] = q_of_t(t), u[1] = theta[0] * ta_of_t(t);
  return HB_OK;
}

/* Operators by differences of tangents and residuals (as run_rom does). */
static fem_rom *build_rom(bar *b) {
  hb_error err;
  hb_int n = mesh_num_nodes(b->m), *cp, *ri, *cp2, *ri2;
  double *mval, *k0, *k1, *T = calloc((size_t)n, sizeof *T), *zero = calloc((size_t)n, sizeof *zero);
  double *bq = calloc((size_t)n, sizeof *bq), *bs = calloc((size_t)n, sizeof *bs);
  for (hb_int i = 0; i < n; i++) T[i] = TA0;
  CHECK_OK(fem_capacity(b->p, 0, &cp, &ri, &mval, &err), &err);
  CHECK_OK(fem_problem_set_flux(b->p, 0, 0, &err), &err);
  CHECK_OK(fem_problem_set_film(b->p, 1, 0, TA0, &err), &err);
  CHECK_OK(fem_tangent(b->p, T, NULL, &cp2, &ri2, &k0, &err), &err);
  free(cp2), free(ri2);
  CHECK_OK(fem_problem_set_film(b->p, 1, 1, 1, &err), &err);
  CHECK_OK(fem_tangent(b->p, T, NULL, &cp2, &ri2, &k1, &err), &err);
  CHECK_OK(fem_tangent(b->p, zero, bs, NULL, NULL, NULL, &err), &err);
  free(cp2), free(ri2);
  CHECK_OK(fem_problem_set_film(b->p, 1, 0, TA0, &err), &err);
  CHECK_OK(fem_problem_set_flux(b->p, 0, 1, &err), &err);
  CHECK_OK(fem_tangent(b->p, zero, bq, NULL, NULL, NULL, &err), &err);
  for (hb_int p = 0; p < cp[n]; p++) k1[p] -= k0[p];
  for (hb_int i = 0; i < n; i++) bq[i] = -bq[i], bs[i] = -bs[i];
  const double *kv[1] = {k1}, *bv[2] = {bq, bs}, *cv[2] = {b->w_in, b->w_out};
  double u_ref[2] = {2e4, 60 * 10}, train[3] = {15, 60, 90}, check[2] = {30, 75};
  fem_rom_spec s = {.n = n, .colptr = cp, .rowidx = ri, .m_val = mval, .k0_val = k0, .nk = 1,
                    .k_val = kv, .nb = 2, .b = bv, .u_ref = u_ref, .nc = 2, .c = cv, .ns = 3,
                    .theta_train = train, .nv = 2, .theta_check = check, .tol_k = 0.01};
  fem_rom *rom = NULL;
  CHECK_OK(fem_rom_build(&s, &rom, &err), &err);
  free(cp), free(ri), free(mval), free(k0), free(k1), free(T), free(zero), free(bq), free(bs);
  return rom;
}

/* Steady at h = 60, q = 2e4, T_a = TA0 against the full steady solve. */
static void check_steady(bar *b, const fem_rom *rom) {
  hb_error err;
  hb_int n = mesh_num_nodes(b->m);
  double *T = calloc((size_t)n, sizeof *T), th = 60, u[2] = {2e4, 60 * TA0}, z[2];
  CHECK_OK(fem_problem_set_flux(b->p, 0, 2e4, &err), &err);
  CHECK_OK(fem_problem_set_film(b->p, 1, 60, TA0, &err), &err);
  fem_test_solve(b->p, b->m, TA0, T, "full steady");
  CHECK_OK(fem_rom_steady(rom, &th, u, z, &err), &err);
  CHECK_NEAR(z[0], wdot(n, b->w_in, T), 1e-6, "steady: xmin mean, ROM = full (K)");
  CHECK_NEAR(z[1], wdot(n, b->w_out, T), 1e-6, "steady: xmax mean, ROM = full (K)");
  free(T);
}

static void check_transient(bar *b, const fem_rom *rom) {
  hb_error err;
  hb_int n = mesh_num_nodes(b->m);
  double *T0 = calloc((size_t)n, sizeof *T0), z[2], worst = 0, rise = 0;
  for (hb_int i = 0; i < n; i++) T0[i] = ta_of_t(0);
  fem_transient_opts o = {.rtol = 1e-7, .atol_k = 1e-5, .tdep = full_tdep, .tdep_user = b};
  fem_transient *tr = NULL;
  CHECK_OK(full_tdep(0, T0, b->p, b), &err);
  CHECK_OK(fem_transient_create(b->p, &o, 0, T0, &tr, &err), &err);
  fem_rom_sim *sim = NULL;
  CHECK_OK(fem_rom_sim_create(rom, 1e-7, rom_coef, b, &sim, &err), &err);
  CHECK_OK(fem_rom_sim_start(sim, 0, ta_of_t(0), &err), &err);
  for (int k = 1; k <= 120; k++) {
    double t = 60.0 * k;
    CHECK_OK(fem_transient_advance(tr, t, &err), &err);
    CHECK_OK(fem_rom_sim_advance(sim, t, &err), &err);
    fem_rom_sim_outputs(sim, z);
    const double *T = fem_transient_temp(tr);
    double e0 = fabs(z[0] - wdot(n, b->w_in, T)), e1 = fabs(z[1] - wdot(n, b->w_out, T));
    worst = fmax(worst, fmax(e0, e1));
    rise = fmax(rise, wdot(n, b->w_in, T) - TA0);
  }
  fem_rom_sim_stats st;
  fem_rom_sim_get_stats(sim, &st);
  printf("     transient: rise %.1f K, %ld CVODE steps, %ld right-hand sides\n", rise, st.steps, st.rhs);
  CHECK(rise > 30, "the bar heats (%.1f K)", rise);
  CHECK_NEAR(worst, 0, 0.05, "transient: max |ROM - full| over 2 h of minutes (K)");
  fem_rom_sim_destroy(&sim);
  fem_transient_destroy(&tr);
  free(T0);
}

static void check_file(const fem_rom *rom) {
  hb_error err;
  char path[] = "/tmp/hotbox_test_rom_XXXXXX";
  int fd = mkstemp(path);
  CHECK(fd >= 0, "temporary file");
  fem_rom *back = NULL;
  CHECK_OK(fem_rom_write(rom, path, 42, &err), &err);
  CHECK_OK(fem_rom_read(path, 42, &back, &err), &err);
  double th = 50, u[2] = {1e4, 50 * TA0}, z1[2], z2[2];
  CHECK_OK(fem_rom_steady(rom, &th, u, z1, &err), &err);
  CHECK_OK(fem_rom_steady(back, &th, u, z2, &err), &err);
  CHECK_NEAR(z2[1] - z1[1], 0, 0, "file round trip: same outputs");
  fem_rom_destroy(&back);
  fem_test_error(fem_rom_read(path, 43, &back, &err), &err, "built for another model");
  remove(path);
}

int main(void) {
  bar b = {0};
  bar_create(&b);
  fem_rom *rom = build_rom(&b);
  fem_rom_info in;
  fem_rom_get_info(rom, &in);
  printf("     basis: %d of %d candidates, estimate %.3g K, steady check %.3g K, %.2f s\n", in.dim,
         in.candidates, in.est_err, in.steady_err, in.t_build_s);
  for (int i = 0; i < in.n_curve; i++) printf("       dim %3d: estimate %.3g K\n", in.curve_dim[i], in.curve_err[i]);
  CHECK(in.dim <= in.candidates && in.dim >= 2, "basis size %d of %d", in.dim, in.candidates);
  CHECK(in.est_err <= 0.01, "estimate %.3g K <= tol 0.01 K", in.est_err);
  CHECK_NEAR(in.steady_err, 0, 0.01, "exact steady error at the check points (K)");
  check_steady(&b, rom);
  check_transient(&b, rom);
  check_file(rom);
  fem_rom_destroy(&rom);
  bar_destroy(&b);
  return test_summary();
}
