/* fem_rom against the full FE transient (IDA + CHOLMOD) on a steel bar 0.16 x 0.04 x 0.04 m:
 * a heat flux q(t) into xmin (a minute-scale run-up and stop), a film on xmax to an ambient
 * T_a(t) with h depending on time and, nonlinearly, on the xmax mean temperature (a natural
 * convection floor, h = h0(t) + c |T_xmax - T_a|^(1/3)): the reduced model evaluates its
 * coefficients from its own outputs, the full transient from its field. Checks:
 *  - the steady outputs at a training point equal the full steady solution (1e-6 K);
 *  - the transient outputs agree with the full transient within 0.05 K over 2 h (the bar
 *    heats by ~60 K);
 *  - the model's file round trip and a stale key rejected;
 *  - the simulation's pieces against their references over the same 2 h (outputs every
 *    minute): the Cholesky linear solver against SUNDIALS' dense LU, the factored terms'
 *    right-hand side against the dense one, a long run at constant coefficients against the
 *    steady solution; a sub-basis of fem_rom_dim_for's rule (the smallest tabulated size
 *    within tol for the outputs asked) against the full basis, and against the truncated
 *    model of that size (the same system);
 *  - the model on a POD basis of its own trajectory (fem_rom_pod_basis, fem_rom_project):
 *    the basis orthonormal, the singular values decreasing, the snapshots' squared distance
 *    from the first q vectors the sum of the squared singular values beyond (the SVD's
 *    identity, 1e-8); on all of it the same outputs as the model (a rotation: CVODE's
 *    difference at rtol 1e-7, 1e-4 K); one vector fewer within the dim rule's 0.1 K; a uniform
 *    field exact (steady at no flux = ambient, 1e-8 K). */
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
  HB_CALL(fem_set_flux(p, 0, q_of_t(t), &err));
  return fem_set_film(p, 1, h_of(t, wdot(mesh_num_nodes(b->m), b->w_out, T)), ta_of_t(t), &err);
}

/* The reduced model's: theta = h, u = (q, h T_a). */
static int rom_coef(double t, const double *z, double *theta, double *u, void *user, hb_error *err) {
  (void)user, (void)err;
  theta[0] = h_of(t, z[1]);
  u[0] = q_of_t(t), u[1] = theta[0] * ta_of_t(t);
  return HB_OK;
}

/* Operators by differences of tangents and residuals (as run_rom does). */
/* flags: ROM_STATE_MOMENTS (u_train given), ROM_SPARSE (the film's term as its nonzeros) */
enum { ROM_STATE_MOMENTS = 1, ROM_SPARSE = 2 };
static fem_rom *build_rom(bar *b, int flags) {
  int state_moments = flags & ROM_STATE_MOMENTS;
  hb_error err;
  hb_int n = mesh_num_nodes(b->m), *cp, *ri, *cp2, *ri2;
  double *mval, *k0, *k1, *T = calloc((size_t)n, sizeof *T), *zero = calloc((size_t)n, sizeof *zero);
  double *bq = calloc((size_t)n, sizeof *bq), *bs = calloc((size_t)n, sizeof *bs);
  for (hb_int i = 0; i < n; i++) T[i] = TA0;
  CHECK_OK(fem_capacity(b->p, 0, &cp, &ri, &mval, &err), &err);
  CHECK_OK(fem_set_flux(b->p, 0, 0, &err), &err);
  CHECK_OK(fem_set_film(b->p, 1, 0, TA0, &err), &err);
  CHECK_OK(fem_tangent(b->p, T, NULL, &cp2, &ri2, &k0, &err), &err);
  free(cp2), free(ri2);
  CHECK_OK(fem_set_film(b->p, 1, 1, 1, &err), &err);
  CHECK_OK(fem_tangent(b->p, T, NULL, &cp2, &ri2, &k1, &err), &err);
  CHECK_OK(fem_tangent(b->p, zero, bs, NULL, NULL, NULL, &err), &err);
  free(cp2), free(ri2);
  CHECK_OK(fem_set_film(b->p, 1, 0, TA0, &err), &err);
  CHECK_OK(fem_set_flux(b->p, 0, 1, &err), &err);
  CHECK_OK(fem_tangent(b->p, zero, bq, NULL, NULL, NULL, &err), &err);
  for (hb_int p = 0; p < cp[n]; p++) k1[p] -= k0[p];
  for (hb_int i = 0; i < n; i++) bq[i] = -bq[i], bs[i] = -bs[i];
  hb_int *pos = calloc((size_t)cp[n] + 1, sizeof *pos), len = 0;
  double *ks = calloc((size_t)cp[n] + 1, sizeof *ks);
  for (hb_int p = 0; p < cp[n]; p++)
    if (k1[p] != 0) pos[len] = p, ks[len++] = k1[p];
  const hb_int *kp[1] = {pos};
  const double *kv[1] = {flags & ROM_SPARSE ? ks : k1}, *bv[2] = {bq, bs},
               *cv[2] = {b->w_in, b->w_out};
  double u_ref[2] = {2e4, 60 * 10}, train[3] = {15, 60, 90}, check[2] = {30, 75};
  /* the inputs at the training points: the running flux and each film's sink */
  double u_train[6] = {2e4, 15 * TA0, 2e4, 60 * TA0, 2e4, 90 * TA0};
  fem_rom_spec s = {.n = n, .colptr = cp, .rowidx = ri, .m_val = mval, .k0_val = k0, .nk = 1,
                    .k_val = kv, .nb = 2, .b = bv, .u_ref = u_ref, .nc = 2, .c = cv, .ns = 3,
                    .theta_train = train, .u_train = state_moments ? u_train : NULL, .nv = 2,
                    .theta_check = check, .tol_k = 0.01,
                    .k_pos = flags & ROM_SPARSE ? kp : NULL, .k_len = &len};
  fem_rom *rom = NULL;
  CHECK_OK(fem_rom_build(&s, &rom, &err), &err);
  free(cp), free(ri), free(mval), free(k0), free(k1), free(T), free(zero), free(bq), free(bs);
  free(pos), free(ks);
  return rom;
}

/* The film's term given as its nonzeros only (fem_rom_spec.k_pos) gives the model of the
 * dense term: the same steady outputs at three film coefficients to 1e-9 K (rounding of a
 * different summation order in the projection), and only the film's surface rows touched. */
static void check_sparse_terms(bar *b, const fem_rom *dense) {
  hb_error err = {0};
  fem_rom *sp = build_rom(b, ROM_SPARSE);
  CHECK(fem_rom_dim(sp) == fem_rom_dim(dense), "sparse term: basis size %d (dense %d)",
        fem_rom_dim(sp), fem_rom_dim(dense));
  double worst = 0;
  for (int k = 0; k < 3; k++) {
    double th = 20.0 + 30 * k, u[2] = {1.5e4, th * TA0}, z0[2], z1[2];
    CHECK_OK(fem_rom_steady(dense, &th, u, z0, &err), &err);
    CHECK_OK(fem_rom_steady(sp, &th, u, z1, &err), &err);
    for (int i = 0; i < 2; i++) worst = fmax(worst, fabs(z1[i] - z0[i]));
  }
  CHECK_NEAR(worst, 0, 1e-9, "sparse term: steady outputs as the dense term's (K)");
  fem_rom_destroy(&sp);
}

/* The full transient and nr reduced models from the same cold start, compared at t0, t0 + dt,
 * ..., t1: the max |ROM - full| over both outputs of each model into worst[r], the full
 * model's largest xmin rise into *rise, the first model's CVODE counts into *st. */
#define MAX_ROMS 2
static void against_full(bar *b, const fem_rom *const *rom, int nr, double t0, double t1,
                         double dt, double *worst, double *rise, fem_rom_sim_stats *st) {
  hb_error err;
  hb_int n = mesh_num_nodes(b->m);
  double *T0 = calloc((size_t)n, sizeof *T0), z[2];
  for (hb_int i = 0; i < n; i++) T0[i] = ta_of_t(0);
  fem_transient_opts o = {.rtol = 1e-7, .atol_k = 1e-5, .tdep = full_tdep, .tdep_user = b};
  fem_transient *tr = NULL;
  CHECK_OK(full_tdep(0, T0, b->p, b), &err);
  CHECK_OK(fem_transient_create(b->p, &o, 0, T0, &tr, &err), &err);
  fem_rom_sim *sim[MAX_ROMS] = {NULL};
  for (int r = 0; r < nr && r < MAX_ROMS; r++) {
    CHECK_OK(fem_rom_sim_create(rom[r], &(fem_rom_sim_opts){.rtol = 1e-7}, rom_coef, b, &sim[r],
                                &err), &err);
    CHECK_OK(fem_rom_sim_start(sim[r], 0, ta_of_t(0), &err), &err);
    worst[r] = 0;
  }
  *rise = 0;
  for (int k = 0; t0 + k * dt <= t1 + 1e-9; k++) {
    double t = t0 + k * dt;
    CHECK_OK(fem_transient_advance(tr, t, &err), &err);
    const double *T = fem_transient_temp(tr);
    double zin = wdot(n, b->w_in, T), zout = wdot(n, b->w_out, T);
    *rise = fmax(*rise, zin - TA0);
    for (int r = 0; r < nr && r < MAX_ROMS; r++) {
      CHECK_OK(fem_rom_sim_advance(sim[r], t, &err), &err);
      fem_rom_sim_outputs(sim[r], z);
      worst[r] = fmax(worst[r], fmax(fabs(z[0] - zin), fabs(z[1] - zout)));
    }
  }
  if (st) fem_rom_sim_get_stats(sim[0], st);
  for (int r = 0; r < nr && r < MAX_ROMS; r++) fem_rom_sim_destroy(&sim[r]);
  fem_transient_destroy(&tr);
  free(T0);
}

/* The state moments (fem_rom_spec.u_train) on the bar. Its field is one-dimensional
 * (uniform flux in, uniform film out), so a training field's film imbalance (K(theta^t) -
 * K(theta^p)) x_p = (theta^t - theta^p) T_p(xmax) K_1 1 is the film's sink vector, an input:
 * the state moments lie in the input moments' span and add no candidate (deflation), and
 * the model's error at the stop at 1 h (the flux off, the film from ~75 to 15 W/m2K), every
 * 5 s for 10 min, is the input moments' (measured 0.109 and 0.112 K: the same span, POD
 * ordered by other snapshots). Where the state moments matter (a contact collapsing under
 * a hot roller) is tests/test_run_rom.c's. */
static void check_state_moments(bar *b, const fem_rom *plain) {
  fem_rom *rom = build_rom(b, ROM_STATE_MOMENTS);
  fem_rom_info a, c;
  fem_rom_get_info(plain, &a), fem_rom_get_info(rom, &c);
  const fem_rom *both[MAX_ROMS] = {plain, rom};
  double e[MAX_ROMS], rise;
  against_full(b, both, 2, 3600, 4200, 5, e, &rise, NULL);
  double e0 = e[0], e1 = e[1];
  printf("     stop, every 5 s: input moments %.4f K (%d of %d), + state moments %.4f K (%d of %d)\n",
         e0, a.dim, a.candidates, e1, c.dim, c.candidates);
  CHECK(c.candidates == a.candidates, "the state moments of a 1-D field add no candidate (%d, %d)",
        c.candidates, a.candidates);
  CHECK_NEAR(e1, e0, 0.1 * e0, "stop, every 5 s: max |ROM - full| with the state moments (K)");
  fem_rom_destroy(&rom);
}

/* Steady at h = 60, q = 2e4, T_a = TA0 against the full steady solve. */
static void check_steady(bar *b, const fem_rom *rom) {
  hb_error err;
  hb_int n = mesh_num_nodes(b->m);
  double *T = calloc((size_t)n, sizeof *T), th = 60, u[2] = {2e4, 60 * TA0}, z[2];
  CHECK_OK(fem_set_flux(b->p, 0, 2e4, &err), &err);
  CHECK_OK(fem_set_film(b->p, 1, 60, TA0, &err), &err);
  fem_test_solve(b->p, b->m, TA0, T, "full steady");
  CHECK_OK(fem_rom_steady(rom, &th, u, z, &err), &err);
  CHECK_NEAR(z[0], wdot(n, b->w_in, T), 1e-6, "steady: xmin mean, ROM = full (K)");
  CHECK_NEAR(z[1], wdot(n, b->w_out, T), 1e-6, "steady: xmax mean, ROM = full (K)");
  free(T);
}

static void check_transient(bar *b, const fem_rom *rom) {
  double worst, rise;
  fem_rom_sim_stats st;
  against_full(b, &rom, 1, 60, 7200, 60, &worst, &rise, &st);
  printf("     transient: rise %.1f K, %ld CVODE steps, %ld right-hand sides\n", rise, st.steps, st.rhs);
  CHECK(rise > 30, "the bar heats (%.1f K)", rise);
  CHECK_NEAR(worst, 0, 0.05, "transient: max |ROM - full| over 2 h of minutes (K)");
}

#define NMIN 120

/* The bar's 2 h at opts, the outputs at every minute into z (NMIN x 2). */
static void sim_run(bar *b, const fem_rom *rom, const fem_rom_sim_opts *o, double z[NMIN][2],
                    fem_rom_sim_stats *st) {
  hb_error err;
  fem_rom_sim *sim = NULL;
  CHECK_OK(fem_rom_sim_create(rom, o, rom_coef, b, &sim, &err), &err);
  CHECK_OK(fem_rom_sim_start(sim, 0, ta_of_t(0), &err), &err);
  CHECK_OK(fem_rom_sim_stop_at(sim, 600, &err), &err); /* q's kink, then q's and h0's steps */
  for (int k = 0; k < NMIN; k++) {
    double t = 60.0 * (k + 1);
    CHECK_OK(fem_rom_sim_advance(sim, t, &err), &err);
    if (t == 600) CHECK_OK(fem_rom_sim_stop_at(sim, 3600, &err), &err);
    fem_rom_sim_outputs(sim, z[k]);
  }
  fem_rom_sim_get_stats(sim, st);
  fem_rom_sim_destroy(&sim);
}

static double max_diff(double a[NMIN][2], double b[NMIN][2]) {
  double d = 0;
  for (int k = 0; k < NMIN; k++)
    d = fmax(d, fmax(fabs(a[k][0] - b[k][0]), fabs(a[k][1] - b[k][1])));
  return d;
}

/* Cholesky (default) against SUNDIALS' dense LU, factored terms against dense ones: the same
 * system, so the difference is CVODE's own (steps chosen on slightly different roundoff),
 * far below rtol x the rise; and the count of setups. */
static void check_solver_parts(bar *b, const fem_rom *rom) {
  static double z_ref[NMIN][2], z[NMIN][2];
  fem_rom_sim_stats st_ref, st;
  fem_rom_info in;
  fem_rom_get_info(rom, &in);
  printf("     factored terms: rank %d of %d (relative tolerance %.1g, largest dropped %.2g)\n",
         in.terms_rank, in.dim * fem_rom_num_terms(rom), in.terms_rtol, in.terms_err);
  CHECK(in.terms_err <= in.terms_rtol, "dropped eigenvalues below the tolerance");
  fem_rom_sim_opts ref = {.rtol = 1e-7, .rhs = FEM_ROM_RHS_DENSE, .linsol = FEM_ROM_LS_DENSE_LU};
  sim_run(b, rom, &ref, z_ref, &st_ref);
  fem_rom_sim_opts o = ref;
  o.linsol = FEM_ROM_LS_CHOLESKY;
  sim_run(b, rom, &o, z, &st);
  printf("     Cholesky: %ld steps, %ld setups; dense LU: %ld steps, %ld setups\n", st.steps,
         st.setups, st_ref.steps, st_ref.setups);
  CHECK(st.setups > 0 && st.setups <= st.steps, "setups counted (%ld)", st.setups);
  CHECK_NEAR(max_diff(z, z_ref), 0, 1e-5, "Cholesky vs dense LU: max |dz| over 2 h (K)");
  o = ref;
  o.rhs = FEM_ROM_RHS_FACTORED;
  sim_run(b, rom, &o, z, &st);
  CHECK(st.factored_terms == fem_rom_num_terms(rom) && st.dense_terms == 0, "every term factored");
  CHECK_NEAR(max_diff(z, z_ref), 0, 1e-5, "factored vs dense right-hand side: max |dz| (K)");
}

/* Constant coefficients for long: the transient's end is the steady solution. */
static int const_coef(double t, const double *z, double *theta, double *u, void *user,
                      hb_error *err) {
  (void)t, (void)z, (void)user, (void)err;
  theta[0] = 60, u[0] = 2e4, u[1] = 60 * TA0;
  return HB_OK;
}

static void check_steady_limit(const fem_rom *rom) {
  hb_error err;
  fem_rom_sim *sim = NULL;
  double th = 60, u[2] = {2e4, 60 * TA0}, zs[2], z[2];
  CHECK_OK(fem_rom_steady(rom, &th, u, zs, &err), &err);
  CHECK_OK(fem_rom_sim_create(rom, &(fem_rom_sim_opts){.rtol = 1e-8}, const_coef, NULL, &sim, &err),
           &err);
  CHECK_OK(fem_rom_sim_start(sim, 0, TA0, &err), &err);
  CHECK_OK(fem_rom_sim_advance(sim, 2e5, &err), &err); /* ~50 of the slowest time constant */
  fem_rom_sim_outputs(sim, z);
  CHECK_NEAR(z[0], zs[0], 1e-4, "long run at constant coefficients = steady, xmin (K)");
  CHECK_NEAR(z[1], zs[1], 1e-4, "long run at constant coefficients = steady, xmax (K)");
  fem_test_error(fem_rom_sim_stop_at(sim, 1e5, &err), &err, "behind the integration");
  fem_rom_sim_destroy(&sim);
}

/* fem_rom_dim_for: the smallest tabulated size whose estimate for every output asked is <=
 * tol; a sub-basis simulation against the full one and against the truncated model. */
static void check_dim_rule(bar *b, const fem_rom *rom) {
  hb_error err;
  int n, dim, full = fem_rom_dim(rom), nc = fem_rom_num_outputs(rom);
  const int *dims;
  const double *est;
  double e;
  fem_rom_output_curve(rom, &n, &dims, &est);
  CHECK(n >= 2 && dims[0] == 1 && dims[n - 1] == full, "output curve 1..%d (%d sizes)", full, n);
  for (int i = 1; i < n; i++) CHECK(dims[i] > dims[i - 1], "output curve sizes increase");
  for (int i = 0; i < n; i++)
    printf("       dim %3d: estimate xmin %.3g K, xmax %.3g K\n", dims[i], est[i * nc],
           est[i * nc + 1]);
  const int out1[1] = {1}, both[2] = {0, 1};
  for (int i = 0; i < n; i++) { /* each tabulated estimate as tol: that size or a smaller one */
    CHECK_OK(fem_rom_dim_for(rom, 1, out1, est[i * nc + 1], &dim, &e, &err), &err);
    int j = 0;
    while (est[j * nc + 1] > est[i * nc + 1]) j++;
    CHECK(dim == dims[j] && e == est[j * nc + 1], "xmax within %.3g K: size %d (want %d)",
          est[i * nc + 1], dim, dims[j]);
  }
  CHECK_OK(fem_rom_dim_for(rom, 2, both, 1e30, &dim, &e, &err), &err);
  CHECK(dim == 1, "any tolerance met at once: size 1 (%d)", dim);
  CHECK_OK(fem_rom_dim_for(rom, 2, both, 0, &dim, &e, &err), &err);
  CHECK(dim == full, "tolerance 0: the full basis (%d)", dim);
  const int bad[1] = {nc};
  fem_test_error(fem_rom_dim_for(rom, 1, bad, 1, &dim, &e, &err), &err, "not in [0, 2)");
  fem_rom_sim *sim = NULL;
  fem_test_error(
      fem_rom_sim_create(rom, &(fem_rom_sim_opts){.dim = full + 1}, rom_coef, b, &sim, &err), &err,
      "dimension");

  /* the size for 0.1 K at both outputs: the bar's nonlinear film follows the outputs, so
   * the transient's error may exceed the (fixed-coefficient) estimate somewhat */
  CHECK_OK(fem_rom_dim_for(rom, 2, both, 0.1, &dim, &e, &err), &err);
  static double z_full[NMIN][2], z_sub[NMIN][2], z_trunc[NMIN][2];
  fem_rom_sim_stats st;
  sim_run(b, rom, &(fem_rom_sim_opts){.rtol = 1e-7}, z_full, &st);
  sim_run(b, rom, &(fem_rom_sim_opts){.rtol = 1e-7, .dim = dim}, z_sub, &st);
  CHECK(st.dim == dim, "simulated with %d vectors", st.dim);
  double d = max_diff(z_sub, z_full);
  printf("     size %d for 0.1 K (estimate %.3g K): max |z_sub - z_full| over 2 h %.3g K\n", dim, e,
         d);
  CHECK(d <= 2 * 0.1, "sub-basis transient within twice the tolerance (%.3g K)", d);
  fem_rom *tr = NULL;
  CHECK_OK(fem_rom_truncated(rom, dim, &tr, &err), &err);
  sim_run(b, tr, &(fem_rom_sim_opts){.rtol = 1e-7}, z_trunc, &st);
  /* the same system; only BLAS's blocking differs (leading dimension r instead of dim) */
  CHECK_NEAR(max_diff(z_trunc, z_sub), 0, 1e-6, "truncated model = sub-basis simulation (K)");
  fem_rom_destroy(&tr);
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
  int n1, n2;
  const int *d1, *d2;
  const double *e1, *e2;
  fem_rom_output_curve(rom, &n1, &d1, &e1);
  fem_rom_output_curve(back, &n2, &d2, &e2);
  int same = n1 == n2;
  for (int i = 0; same && i < n1; i++)
    same = d1[i] == d2[i] && !memcmp(e1 + 2 * i, e2 + 2 * i, 2 * sizeof *e1);
  CHECK(same, "file round trip: the output curve");
  fem_rom_info a, c;
  fem_rom_get_info(rom, &a), fem_rom_get_info(back, &c);
  CHECK(a.terms_rank == c.terms_rank, "file round trip: the factored terms (rank %d)",
        c.terms_rank);
  fem_rom_destroy(&back);
  fem_test_error(fem_rom_read(path, 43, &back, &err), &err, "built for another model");
  remove(path);
}

/* The bar's 2 h with the state recorded every minute (NMIN x dim). */
static void sim_states(bar *b, const fem_rom *rom, double *states, double z[NMIN][2]) {
  hb_error err;
  fem_rom_sim *sim = NULL;
  CHECK_OK(fem_rom_sim_create(rom, &(fem_rom_sim_opts){.rtol = 1e-7}, rom_coef, b, &sim, &err),
           &err);
  CHECK_OK(fem_rom_sim_start(sim, 0, ta_of_t(0), &err), &err);
  CHECK_OK(fem_rom_sim_stop_at(sim, 600, &err), &err);
  CHECK(fem_rom_sim_dim(sim) == fem_rom_dim(rom), "the whole basis integrated");
  for (int k = 0; k < NMIN; k++) {
    double t = 60.0 * (k + 1);
    CHECK_OK(fem_rom_sim_advance(sim, t, &err), &err);
    if (t == 600) CHECK_OK(fem_rom_sim_stop_at(sim, 3600, &err), &err);
    fem_rom_sim_outputs(sim, z[k]);
    if (states) fem_rom_sim_state(sim, states + (size_t)k * fem_rom_dim(rom));
  }
  fem_rom_sim_destroy(&sim);
}

static void check_pod(bar *b, const fem_rom *rom) {
  hb_error err;
  int r = fem_rom_dim(rom);
  static double z_ref[NMIN][2], z[NMIN][2];
  double *st = calloc((size_t)NMIN * r, sizeof *st), *v = calloc((size_t)r * r, sizeof *v);
  double *sv = calloc((size_t)r, sizeof *sv);
  sim_states(b, rom, st, z_ref);
  CHECK_OK(fem_rom_pod_basis(rom, NMIN, st, v, sv, &err), &err);
  double orth = 0;
  for (int i = 0; i < r; i++)
    for (int j = 0; j < r; j++) {
      double d = 0;
      for (int k = 0; k < r; k++) d += v[(size_t)i * r + k] * v[(size_t)j * r + k];
      orth = fmax(orth, fabs(d - (i == j)));
    }
  CHECK_NEAR(orth, 0, 1e-10, "POD basis orthonormal: max |V'V - I|");
  for (int j = 2; j < r; j++) CHECK(sv[j] <= sv[j - 1] * (1 + 1e-12), "singular values decrease");
  /* all of it: the same model rotated */
  fem_rom *all = NULL, *few = NULL;
  CHECK_OK(fem_rom_project(rom, v, r, &all, &err), &err);
  sim_states(b, all, NULL, z);
  CHECK_NEAR(max_diff(z, z_ref), 0, 1e-4, "POD basis, every vector: max |dz| over 2 h (K)");
  /* the snapshots' distance from the span of the first q vectors: the singular values beyond */
  for (int q = 1; q < r; q++) {
    double res = 0, tail = 0;
    for (int k = 0; k < NMIN; k++) {
      const double *y = st + (size_t)k * r;
      double n2 = 0, p2 = 0;
      for (int i = 0; i < r; i++) n2 += y[i] * y[i];
      for (int j = 0; j < q; j++) {
        double d = 0;
        for (int i = 0; i < r; i++) d += v[(size_t)j * r + i] * y[i];
        p2 += d * d;
      }
      res += n2 - p2;
    }
    for (int j = q; j < r; j++) tail += sv[j] * sv[j];
    CHECK(fabs(res - tail) <= 1e-8 * sv[0] * sv[0], "snapshots off %d vectors: sum %.6g = tail of "
          "sv^2 %.6g", q, res, tail);
  }
  /* one vector fewer: the 2 h within the 0.1 K of the dim rule's check */
  int q = r - 1;
  CHECK_OK(fem_rom_project(rom, v, q, &few, &err), &err);
  sim_states(b, few, NULL, z);
  printf("     POD of the 2 h: %d of %d vectors (dropped singular value %.3g of %.3g): max |dz| "
         "%.3g K\n", q, r, sv[q], sv[1], max_diff(z, z_ref));
  CHECK_NEAR(max_diff(z, z_ref), 0, 0.1, "POD basis, its leading vectors: max |dz| over 2 h (K)");
  double th = 60, u[2] = {0, 60 * TA0}, zs[2];
  CHECK_OK(fem_rom_steady(few, &th, u, zs, &err), &err);
  CHECK_NEAR(zs[0], TA0, 1e-8, "POD model: steady at no flux = ambient, xmin (K)");
  CHECK_NEAR(zs[1], TA0, 1e-8, "POD model: steady at no flux = ambient, xmax (K)");
  fem_rom_destroy(&all), fem_rom_destroy(&few);
  fem_test_error(fem_rom_project(rom, v, r + 1, &few, &err), &err, "not in [1,");
  CHECK(few == NULL, "no model on a bad size");
  free(st), free(v), free(sv);
}

int main(void) {
  bar b = {0};
  bar_create(&b);
  fem_rom *rom = build_rom(&b, 0);
  fem_rom_info in;
  fem_rom_get_info(rom, &in);
  printf("     basis: %d of %d candidates, estimate %.3g K, steady check %.3g K, %.2f s\n", in.dim,
         in.candidates, in.est_err, in.steady_err, in.t_build_s);
  for (int i = 0; i < in.n_curve; i++) printf("       dim %3d: estimate %.3g K\n", in.curve_dim[i], in.curve_err[i]);
  CHECK(in.dim <= in.candidates && in.dim >= 2, "basis size %d of %d", in.dim, in.candidates);
  CHECK(in.est_err <= 0.01, "estimate %.3g K <= tol 0.01 K", in.est_err);
  CHECK_NEAR(in.steady_err, 0, 0.01, "exact steady error at the check points (K)");
  check_steady(&b, rom);
  check_sparse_terms(&b, rom);
  check_transient(&b, rom);
  check_state_moments(&b, rom);
  check_solver_parts(&b, rom);
  check_steady_limit(rom);
  check_dim_rule(&b, rom);
  check_pod(&b, rom);
  check_file(rom);
  fem_rom_destroy(&rom);
  bar_destroy(&b);
  return test_summary();
}
