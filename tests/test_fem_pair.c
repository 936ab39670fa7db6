/* fem: surface pairs (fem_add_pair). Two blocks, parts a and b with their own nodes, side by
 * side along x, a gap g between a's xmax face and b's xmin face; flux q into a at x = 0, a
 * film h_f (T - T_s) on b's far end, the other faces adiabatic. 1-D series resistances:
 *   T_b(x) = T_s + q/h_f + q (x_b1 - x)/k_b,                 x_b0 = L_a + g, x_b1 = x_b0 + L_b
 *   T_a(x) = T_b(x_b0) + q R_if + q (L_a - x)/k_a,            R_if = 1 / h(g)
 * linear in each block and uniform across the interface, so trilinear cells and the mortar
 * pair (segment-based, exact for planar rectangular faces: fem.h) reproduce it to rounding,
 * on matching and on non-matching interfaces (other ny, nz, graded spacing).
 *   (a) nodal error <= 1e-6 K
 *   (b) power leaving a = power entering b (relative 1e-10) = q A; global balance 1e-8
 *   (c) the coupling operator R_pair(T) - R_nopair(T) is symmetric, zero for uniform T, and
 *       the tangent matches the residual
 *   (d) nothing couples beyond g_max; a bonded pair has the jump q / h_bond
 *   (e) AMG's tie block (fem_tie.c) on a bonded non-matching interface: its nodes are the
 *       two interface faces' nodes, the field is the direct solve's within 1e-6 K with the
 *       block on, off and automatic, and the block at least halves PCG's iterations; a
 *       contact pair at 5000 W/m2K gets none
 * plus option errors, the case file's [pair:NAME] and the CalculiX export (*TIE for bonded
 * pairs, checked against ccx when it is installed; gap pairs refused). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "case/case.h"
#include "fem_testutil.h"

static const double LA = 0.1, LB = 0.15, LY = 0.05, LZ = 0.04;
static const double KA = 45.0, KB = 20.0, Q = 2e4, HF = 200.0, TS = 300.0;
static const double KM = 0.15; /* grease */

typedef struct blk {
  int nx, ny, nz;
  double grade; /* y, z spacing u + grade u (1 - u) (0: uniform) */
} blk;

static double graded(double u, double grade) { return u + grade * u * (1 - u); }

typedef struct {
  const blk *b;
  double x0, lx;
} block_grid;

static void block_point(int i, int j, int k, void *ctx, double x[3]) {
  const block_grid *g = ctx;
  x[0] = g->x0 + g->lx * i / g->b->nx;
  x[1] = LY * graded((double)j / g->b->ny, g->b->grade);
  x[2] = LZ * graded((double)k / g->b->nz, -g->b->grade);
}

/* Part `part` of nx*ny*nz cells over [x0, x0 + lx] x [0, LY] x [0, LZ] with its own nodes;
 * surfaces <part>_xmin, <part>_xmax. */
static void add_block(mesh *m, const char *part, const blk *b, double x0, double lx) {
  hb_error err;
  int pid = mesh_add_part(m, part, &err);
  CHECK_OK(pid, &err);
  char smin[64], smax[64];
  snprintf(smin, sizeof smin, "%s_xmin", part);
  snprintf(smax, sizeof smax, "%s_xmax", part);
  const char *const faces[6] = {smin, smax, NULL, NULL, NULL, NULL};
  block_grid g = {b, x0, lx};
  fem_test_grid(m, b->nx, b->ny, b->nz, block_point, NULL, pid, faces, &g);
}

static mesh *two_blocks(const blk *a, const blk *b, double gap) {
  hb_error err;
  mesh *m = NULL;
  CHECK_OK(mesh_create(&m, &err), &err);
  add_block(m, "a", a, 0, LA);
  add_block(m, "b", b, LA + gap, LB);
  CHECK_OK(mesh_check(m, &err), &err);
  return m;
}

static hb_int nodes_of_a(const blk *a) { return (hb_int)(a->nx + 1) * (a->ny + 1) * (a->nz + 1); }

static double exact(const double x[3], int in_b, double gap, double r_if) {
  double xb0 = LA + gap, xb1 = xb0 + LB, tb0 = TS + Q / HF + Q * LB / KB;
  if (in_b) return TS + Q / HF + Q * (xb1 - x[0]) / KB;
  return tb0 + Q * r_if + Q * (LA - x[0]) / KA;
}

static int surf(const mesh *m, const char *name) {
  int s = mesh_find_surface(m, name);
  CHECK(s >= 0, "surface %s exists", name);
  return s;
}

/* Flux into a_xmin, film on b_xmax; the pair (a_xmax -> b_xmin, or swapped) unless o NULL. */
static fem_problem *make_problem(const mesh *m, const fem_pair_opts *o, int swap) {
  hb_error err;
  fem_problem *p = NULL;
  CHECK_OK(fem_problem_create(m, &p, &err), &err);
  fem_material ma = {KA, 0, NULL, NULL, 7800, 460}, mb = {KB, 0, NULL, NULL, 7200, 500};
  CHECK_OK(fem_set_material(p, mesh_find_part(m, "a"), &ma, &err), &err);
  CHECK_OK(fem_set_material(p, mesh_find_part(m, "b"), &mb, &err), &err);
  CHECK_OK(fem_add_flux(p, surf(m, "a_xmin"), Q, NULL, NULL, &err), &err);
  CHECK_OK(fem_add_film(p, surf(m, "b_xmax"), HF, TS, NULL, NULL, &err), &err);
  if (!o) return p;
  int sa = surf(m, "a_xmax"), sb = surf(m, "b_xmin");
  CHECK_OK(fem_add_pair(p, swap ? sb : sa, swap ? sa : sb, o, &err), &err);
  return p;
}

static void print_pair(const fem_problem *p) {
  hb_error err;
  fem_pair_stats s;
  CHECK_OK(fem_get_pair_stats(p, 0, &s, &err), &err);
  printf(
      "     pair %s: %lld A faces, %lld points (%lld coupled, %lld contact), coupled area "
      "%.9g m2 of %.9g, gap %.6g..%.6g m, conductance %.6g W/K, setup %.3g s\n",
      s.name, (long long)s.faces_a, (long long)s.points, (long long)s.points_coupled,
      (long long)s.points_contact, s.area_coupled_m2, s.area_a_m2, s.gap_min_m, s.gap_max_m,
      s.conductance_w_k, s.t_setup_s);
}

typedef struct series_case {
  const char *what;
  blk a, b;
  double gap, r_if;
  fem_pair_opts o;
  int swap;
} series_case;

static double max_error(const mesh *m, hb_int na, const double *T, double gap, double r_if) {
  const double *x = mesh_coords(m);
  double e = 0;
  for (hb_int i = 0; i < mesh_num_nodes(m); i++)
    e = fmax(e, fabs(T[i] - exact(x + 3 * i, i >= na, gap, r_if)));
  return e;
}

/* Mean temperature of a's interface nodes minus b's (the jump across the pair). */
static double interface_jump(const mesh *m, hb_int na, const double *T, double gap) {
  const double *x = mesh_coords(m);
  double sa = 0, sb = 0;
  int ca = 0, cb = 0;
  for (hb_int i = 0; i < mesh_num_nodes(m); i++) {
    if (i < na && fabs(x[3 * i] - LA) < 1e-12) sa += T[i], ca++;
    if (i >= na && fabs(x[3 * i] - LA - gap) < 1e-12) sb += T[i], cb++;
  }
  return sa / ca - sb / cb;
}

static void check_power(const fem_problem *p, const double *T, const fem_stats *st,
                        const char *what, int swapped) {
  char label[200];
  double into_b, out_a = fem_pair_power(p, 0, T, &into_b), qa = Q * LY * LZ;
  printf("     %s: pair power leaving a %.15g W, entering b %.15g W\n", what, out_a, into_b);
  snprintf(label, sizeof label, "%s: (b) |out of a - into b| / out of a", what);
  CHECK_NEAR(fabs(out_a - into_b) / fabs(out_a), 0, 1e-10, label);
  snprintf(label, sizeof label, "%s: (b) pair power = q A (relative; -q A: b is side A)", what);
  CHECK_NEAR(fabs(out_a) / qa - 1, 0, 1e-8, label);
  snprintf(label, sizeof label, "%s: (b) stats pair_w = pair power (W)", what);
  CHECK_NEAR(st->pair_w, out_a, 1e-12 * qa, label);
  CHECK(swapped ? out_a < 0 : out_a > 0, "%s: pair power from a to b is positive", what);
  snprintf(label, sizeof label, "%s: (b) stats pair_mismatch_w / q A", what);
  CHECK_NEAR(st->pair_mismatch_w / qa, 0, 1e-10, label);
}

static void check_stats(const fem_problem *p, const series_case *sc) {
  hb_error err;
  fem_pair_stats s;
  char label[200];
  CHECK_OK(fem_get_pair_stats(p, 0, &s, &err), &err);
  snprintf(label, sizeof label, "%s: coupled area = interface area (m2)", sc->what);
  CHECK_NEAR(s.area_coupled_m2, LY * LZ, 1e-12 * LY * LZ, label);
  snprintf(label, sizeof label, "%s: min and max gap = g (m)", sc->what);
  CHECK_NEAR(fmax(fabs(s.gap_min_m - sc->gap), fabs(s.gap_max_m - sc->gap)), 0, 1e-15, label);
  snprintf(label, sizeof label, "%s: conductance = A / R_if (W/K)", sc->what);
  CHECK_NEAR(s.conductance_w_k * sc->r_if / (LY * LZ), 1, 1e-12, label);
}

static void run_series(const series_case *sc) {
  mesh *m = two_blocks(&sc->a, &sc->b, sc->gap);
  fem_problem *p = make_problem(m, &sc->o, sc->swap);
  print_pair(p);
  check_stats(p, sc);
  hb_int n = mesh_num_nodes(m), na = nodes_of_a(&sc->a);
  double *T = calloc((size_t)n, sizeof *T);
  fem_stats st = fem_test_solve(p, m, 293.15, T, sc->what);
  char label[200];
  snprintf(label, sizeof label, "%s: (a) max nodal error vs 1-D (K)", sc->what);
  CHECK_NEAR(max_error(m, na, T, sc->gap, sc->r_if), 0, 1e-6, label);
  snprintf(label, sizeof label, "%s: interface jump (K) = q R_if", sc->what);
  CHECK_NEAR(interface_jump(m, na, T, sc->gap), Q * sc->r_if, 1e-7, label);
  snprintf(label, sizeof label, "%s: one pattern build, factorisations", sc->what);
  CHECK(st.patterns == 1 && fem_test_fresh(&st) == 1, "%s (%d, %d)", label, st.patterns,
        fem_test_fresh(&st));
  check_power(p, T, &st, sc->what, sc->swap);
  free(T);
  fem_problem_destroy(&p);
  mesh_destroy(&m);
}

static void test_series(void) {
  const double g = 2e-4;
  const blk a = {5, 3, 2, 0}, b_match = {4, 3, 2, 0}, b_other = {3, 4, 3, 0.6};
  const fem_pair_opts gap = {.k_medium_w_mk = KM, .g_max_m = 1e-3};
  const fem_pair_opts contact = {.h_contact_w_m2k = 5000};
  const fem_pair_opts bonded = {.bonded = 1};
  const series_case cases[] = {
      {"gap, matching", a, b_match, g, g / KM, gap, 0},
      {"gap, non-matching graded", a, b_other, g, g / KM, gap, 0},
      {"gap, non-matching, A/B swapped", a, b_other, g, g / KM, gap, 1},
      {"contact h_contact, non-matching", a, b_other, 0, 1 / 5000.0, contact, 0},
      {"bonded, matching", a, b_match, 0, 1e-8, bonded, 0},
      {"bonded, non-matching", a, b_other, 0, 1e-8, bonded, 0},
  };
  for (size_t i = 0; i < sizeof cases / sizeof *cases; i++) run_series(&cases[i]);
}

/* Field pairs (h per overlap, fem_pair_set_h): a constant field reproduces the 1-D series
 * solution of a contact of that h (non-matching graded interface); the centroid rule of
 * fem_pair_field_integral is exact for a linear field; copy_h; bad h and wrong pair named. */
static double h_const(const double x[3], void *ctx) {
  (void)x;
  return *(const double *)ctx;
}
static double h_linear(const double x[3], void *ctx) {
  (void)ctx;
  return 1.0 + 10.0 * x[1];
}
static double h_negative(const double x[3], void *ctx) {
  (void)ctx;
  return x[1] > 0.5 * LY ? -1.0 : 1.0;
}

static void test_field_pair(void) {
  hb_error err;
  const blk a = {5, 3, 2, 0}, b = {3, 4, 3, 0.6};
  mesh *m = two_blocks(&a, &b, 0);
  const fem_pair_opts fo = {.field = 1, .g_max_m = 1e-4};
  fem_problem *p = make_problem(m, &fo, 0);
  double area = fem_pair_field_integral(p, 0, NULL, NULL);
  CHECK_NEAR(area / (LY * LZ), 1, 1e-12, "field pair: coupled area = interface area");
  double lin = fem_pair_field_integral(p, 0, h_linear, NULL);
  CHECK_NEAR(lin / (LZ * (LY + 5.0 * LY * LY)), 1, 1e-12,
             "field integral of 1 + 10 y (centroid rule exact for a linear field)");
  double h = 2500.0;
  CHECK_OK(fem_pair_set_h(p, 0, h_const, &h, &err), &err);
  fem_pair_stats st;
  CHECK_OK(fem_get_pair_stats(p, 0, &st, &err), &err);
  CHECK_NEAR(st.conductance_w_k / (h * LY * LZ), 1, 1e-12, "field pair conductance = h A");
  hb_int n = mesh_num_nodes(m), na = nodes_of_a(&a);
  double *T = calloc((size_t)n, sizeof *T);
  fem_stats fs = fem_test_solve(p, m, 293.15, T, "field pair h = 2500");
  CHECK_NEAR(max_error(m, na, T, 0, 1 / h), 0, 1e-6, "field pair: max nodal error vs 1-D (K)");
  check_power(p, T, &fs, "field pair", 0);
  /* a copy of the problem takes the same h */
  fem_problem *q = make_problem(m, &fo, 0);
  CHECK_OK(fem_pair_copy_h(q, 0, p, 0, &err), &err);
  double *T2 = calloc((size_t)n, sizeof *T2);
  fem_test_solve(q, m, 293.15, T2, "copied field pair");
  double d = 0;
  for (hb_int i = 0; i < n; i++) d = fmax(d, fabs(T2[i] - T[i]));
  CHECK_NEAR(d, 0, 1e-9, "copy_h: the same solution (K)");
  /* errors */
  int rc = fem_pair_set_h(p, 0, h_negative, NULL, &err);
  printf("     negative h -> %d: %s\n", rc, err.msg);
  CHECK(rc == HB_ERR_VALUE && strstr(err.msg, "a_xmax:b_xmin"), "negative h names the pair");
  fem_problem *g = make_problem(m, &(fem_pair_opts){.h_contact_w_m2k = 10}, 0);
  CHECK(fem_pair_set_h(g, 0, h_const, &h, &err) == HB_ERR_VALUE && strstr(err.msg, "field"),
        "set_h on a gap pair refused: %s", err.msg);
  CHECK(isnan(fem_pair_field_integral(g, 0, NULL, NULL)), "field integral of a gap pair: NaN");
  fem_problem *bad = NULL;
  CHECK_OK(fem_problem_create(m, &bad, &err), &err);
  rc = fem_add_pair(bad, surf(m, "a_xmax"), surf(m, "b_xmin"),
                    &(fem_pair_opts){.field = 1, .bonded = 1, .g_max_m = 1e-4}, &err);
  CHECK(rc == HB_ERR_VALUE && strstr(err.msg, "field pair"), "field + bonded refused: %s",
        err.msg);
  rc = fem_add_pair(bad, surf(m, "a_xmax"), surf(m, "b_xmin"), &(fem_pair_opts){.field = 1},
                    &err);
  CHECK(rc == HB_ERR_VALUE && strstr(err.msg, "g_max_m"), "field pair without reach: %s",
        err.msg);
  fem_problem_destroy(&bad);
  fem_problem_destroy(&g);
  fem_problem_destroy(&q);
  fem_problem_destroy(&p);
  free(T), free(T2);
  mesh_destroy(&m);
}

/* A pair added after a solve: the next solve rebuilds the pattern and the analysis. */
static void test_add_after_solve(void) {
  hb_error err;
  const blk a = {5, 3, 2, 0}, b = {3, 4, 3, 0.6};
  mesh *m = two_blocks(&a, &b, 2e-4);
  fem_problem *p = make_problem(m, NULL, 0);
  CHECK_OK(fem_add_film(p, surf(m, "a_xmin"), HF, TS, NULL, NULL, &err), &err);
  hb_int n = mesh_num_nodes(m);
  double *T = calloc((size_t)n, sizeof *T);
  fem_stats st = fem_test_solve(p, m, 293.15, T, "two blocks, no pair yet");
  CHECK(st.patterns == 1 && st.analyses == fem_test_analyses_per_pattern(),
        "first solve: pattern and analysis built");
  double tb = T[n - 1];
  st = fem_test_solve(p, m, 293.15, T, "two blocks, no pair, again");
  CHECK(st.patterns == 0 && st.analyses == 0, "second solve: pattern and analysis reused");
  const fem_pair_opts o = {.k_medium_w_mk = KM, .g_max_m = 1e-3};
  CHECK_OK(fem_add_pair(p, surf(m, "a_xmax"), surf(m, "b_xmin"), &o, &err), &err);
  st = fem_test_solve(p, m, 293.15, T, "two blocks, pair added after a solve");
  CHECK(st.patterns == 1 && st.analyses == fem_test_analyses_per_pattern(),
        "after fem_add_pair: pattern and analysis rebuilt");
  CHECK(st.pair_w > 0 && T[n - 1] > tb + 1,
        "the pair carries heat to b (%g W, b end %.3f K, "
        "was %.3f K)",
        st.pair_w, T[n - 1], tb);
  free(T);
  fem_problem_destroy(&p);
  mesh_destroy(&m);
}

/* ---- (c) symmetry ---------------------------------------------------------------------- */

static void fill_random(hb_int n, double *v, unsigned seed) {
  for (hb_int i = 0; i < n; i++) {
    seed = seed * 1103515245u + 12345u;
    v[i] = 300 + 100 * (((seed >> 8) & 0xffff) / 65535.0);
  }
}

static double dot(hb_int n, const double *a, const double *b) {
  double s = 0;
  for (hb_int i = 0; i < n; i++) s += a[i] * b[i];
  return s;
}

static double norm_inf(hb_int n, const double *a) {
  double s = 0;
  for (hb_int i = 0; i < n; i++) s = fmax(s, fabs(a[i]));
  return s;
}

/* Rc = R_pair(T) - R_nopair(T): the coupling's residual alone. */
static void coupling(fem_problem *pp, fem_problem *p0, hb_int n, const double *T, double *Rc) {
  hb_error err;
  double *R0 = calloc((size_t)n, sizeof *R0);
  CHECK_OK(fem_tangent(pp, T, Rc, NULL, NULL, NULL, &err), &err);
  CHECK_OK(fem_tangent(p0, T, R0, NULL, NULL, NULL, &err), &err);
  for (hb_int i = 0; i < n; i++) Rc[i] -= R0[i];
  free(R0);
}

/* y = K x for the symmetric matrix stored as its lower triangle. */
static void symv(hb_int n, const hb_int *cp, const hb_int *ri, const double *v, const double *x,
                 double *y) {
  memset(y, 0, (size_t)n * sizeof *y);
  for (hb_int j = 0; j < n; j++)
    for (hb_int q = cp[j]; q < cp[j + 1]; q++) {
      y[ri[q]] += v[q] * x[j];
      if (ri[q] != j) y[j] += v[q] * x[ri[q]];
    }
}

/* The coupling matrix C = K_pair - K_nopair entry by entry (K_nopair's pattern lies in
 * K_pair's), as a symmetric lower triangle: C 1 = 0 (no flux at uniform T). */
static void check_coupling_matrix(fem_problem *pp, fem_problem *p0, hb_int n) {
  hb_error err;
  hb_int *cp, *ri, *cp0, *ri0;
  double *v, *v0, *T = calloc((size_t)n, sizeof *T);
  CHECK_OK(fem_tangent(pp, T, NULL, &cp, &ri, &v, &err), &err);
  CHECK_OK(fem_tangent(p0, T, NULL, &cp0, &ri0, &v0, &err), &err);
  int subset = 1;
  for (hb_int j = 0; j < n; j++)
    for (hb_int q0 = cp0[j], q = cp[j]; q0 < cp0[j + 1]; q0++) {
      while (q < cp[j + 1] && ri[q] < ri0[q0]) q++;
      if (q == cp[j + 1] || ri[q] != ri0[q0])
        subset = 0;
      else
        v[q] -= v0[q0];
    }
  CHECK(subset, "(c) the cell pattern is inside the pattern with the pair");
  double *ones = calloc((size_t)n, sizeof *ones), *y = calloc((size_t)n, sizeof *y);
  double *av = calloc((size_t)cp[n], sizeof *av);
  for (hb_int i = 0; i < n; i++) ones[i] = 1;
  for (hb_int q = 0; q < cp[n]; q++) av[q] = fabs(v[q]);
  symv(n, cp, ri, v, ones, y);
  double defect = norm_inf(n, y);
  symv(n, cp, ri, av, ones, y);
  CHECK_NEAR(defect / norm_inf(n, y), 0, 1e-14, "(c) max|C 1| / max row sum |C|");
  free(cp), free(ri), free(v), free(cp0), free(ri0), free(v0), free(T), free(ones), free(y);
  free(av);
}

static void check_tangent(fem_problem *p, hb_int n, const double *x, hb_int nnz0) {
  hb_error err;
  hb_int *cp, *ri;
  double *v, *Rx = calloc((size_t)n, sizeof *Rx), *R0 = calloc((size_t)n, sizeof *R0);
  double *Kx = calloc((size_t)n, sizeof *Kx), *zero = calloc((size_t)n, sizeof *zero);
  CHECK_OK(fem_tangent(p, x, Rx, &cp, &ri, &v, &err), &err);
  CHECK_OK(fem_tangent(p, zero, R0, NULL, NULL, NULL, &err), &err);
  symv(n, cp, ri, v, x, Kx);
  for (hb_int i = 0; i < n; i++) Rx[i] -= R0[i]; /* linear problem: R(x) - R(0) = K x */
  double d = 0;
  for (hb_int i = 0; i < n; i++) d = fmax(d, fabs(Kx[i] - Rx[i]));
  printf("     tangent: %lld stored nonzeros with the pair, %lld without\n", (long long)cp[n],
         (long long)nnz0);
  CHECK(cp[n] > nnz0, "the pair adds couplings to the pattern");
  CHECK_NEAR(d / norm_inf(n, Rx), 0, 1e-13, "(c) max|K x - (R(x) - R(0))| / max|R(x) - R(0)|");
  free(cp), free(ri), free(v), free(Rx), free(R0), free(Kx), free(zero);
}

static hb_int pattern_nnz(fem_problem *p, hb_int n) {
  hb_error err;
  hb_int *cp, *ri, nnz;
  double *v, *T = calloc((size_t)n, sizeof *T);
  CHECK_OK(fem_tangent(p, T, NULL, &cp, &ri, &v, &err), &err);
  nnz = cp[n];
  free(cp), free(ri), free(v), free(T);
  return nnz;
}

static void test_symmetry(void) {
  const blk a = {5, 3, 2, 0}, b = {3, 4, 3, 0.6};
  const fem_pair_opts o = {.k_medium_w_mk = KM, .g_max_m = 1e-3};
  mesh *m = two_blocks(&a, &b, 2e-4);
  fem_problem *pp = make_problem(m, &o, 0), *p0 = make_problem(m, NULL, 0);
  hb_int n = mesh_num_nodes(m);
  double *x = calloc((size_t)n, sizeof *x), *y = calloc((size_t)n, sizeof *y);
  double *Rx = calloc((size_t)n, sizeof *Rx), *Ry = calloc((size_t)n, sizeof *Ry);
  fill_random(n, x, 1), fill_random(n, y, 2);
  coupling(pp, p0, n, x, Rx);
  coupling(pp, p0, n, y, Ry);
  double yx = dot(n, y, Rx), xy = dot(n, x, Ry);
  printf("     coupling: y.C x = %.17g, x.C y = %.17g\n", yx, xy);
  CHECK_NEAR(fabs(yx - xy) / sqrt(dot(n, y, y) * dot(n, Rx, Rx)), 0, 1e-14,
             "(c) |y.Cx - x.Cy| / (|y| |Cx|) (symmetric coupling)");
  CHECK(dot(n, x, Rx) > 0, "(c) x.C x = %g > 0 (the coupling dissipates)", dot(n, x, Rx));
  check_coupling_matrix(pp, p0, n);
  fill_random(n, x, 3);
  check_tangent(pp, n, x, pattern_nnz(p0, n));
  free(x), free(y), free(Rx), free(Ry);
  fem_problem_destroy(&pp);
  fem_problem_destroy(&p0);
  mesh_destroy(&m);
}

/* ---- (d) beyond g_max ------------------------------------------------------------------ */

static void test_beyond_gmax(void) {
  hb_error err;
  const blk a = {5, 3, 2, 0}, b = {3, 4, 3, 0.6};
  const fem_pair_opts o = {.k_medium_w_mk = KM, .g_max_m = 1e-3};
  mesh *m = two_blocks(&a, &b, 1.5e-3); /* found by the search (0.1 face size = 1.8 mm) */
  fem_problem *pp = make_problem(m, &o, 0), *p0 = make_problem(m, NULL, 0);
  print_pair(pp);
  fem_pair_stats s;
  CHECK_OK(fem_get_pair_stats(pp, 0, &s, &err), &err);
  hb_int n = mesh_num_nodes(m);
  CHECK(s.points > 0 && s.points_coupled == 0 && s.conductance_w_k == 0 && isnan(s.gap_min_m),
        "(d) gap 1.5 mm > g_max 1 mm: %lld points seen, %lld coupled", (long long)s.points,
        (long long)s.points_coupled);
  CHECK(pattern_nnz(pp, n) == pattern_nnz(p0, n), "(d) no coupling in the pattern");
  double *T = calloc((size_t)n, sizeof *T);
  fill_random(n, T, 4);
  CHECK_NEAR(fem_pair_power(pp, 0, T, NULL), 0, 0, "(d) pair power (W)");
  fem_stats st;
  fem_test_error(fem_solve_steady(pp, NULL, T, &st, &err), &err, "undetermined");
  free(T);
  fem_problem_destroy(&pp);
  fem_problem_destroy(&p0);
  mesh_destroy(&m);
}

/* ---- curved: concentric faceted cylinders ------------------------------------------------ */

/* Part `part`: nr x nt x nz cells of r0..r1 (full turn), height H; surfaces <part>_in (r0),
 * <part>_out (r1). */
static void add_annulus(mesh *m, const char *part, int nr, int nt, int nz, double r0, double r1,
                        double h) {
  hb_error err;
  int pid = mesh_add_part(m, part, &err);
  CHECK_OK(pid, &err);
  hb_int base = mesh_num_nodes(m);
  for (int k = 0; k <= nz; k++)
    for (int j = 0; j < nt; j++)
      for (int i = 0; i <= nr; i++) {
        double r = r0 + (r1 - r0) * i / nr, t = 2 * HB_PI * j / nt;
        double x[3] = {r * cos(t), r * sin(t), h * k / nz};
        CHECK_OK(mesh_add_node(m, x, NULL, &err), &err);
      }
#define ID(i, j, k) (base + (hb_int)(((k)*nt + (j) % nt) * (nr + 1) + (i)))
  char sin_[64], sout[64];
  snprintf(sin_, sizeof sin_, "%s_in", part);
  snprintf(sout, sizeof sout, "%s_out", part);
  for (int k = 0; k < nz; k++)
    for (int j = 0; j < nt; j++)
      for (int i = 0; i < nr; i++) {
        hb_int n[8] = {
            ID(i, j, k),     ID(i + 1, j, k),     ID(i + 1, j + 1, k),     ID(i, j + 1, k),
            ID(i, j, k + 1), ID(i + 1, j, k + 1), ID(i + 1, j + 1, k + 1), ID(i, j + 1, k + 1)};
        hb_int c;
        CHECK_OK(mesh_add_cell(m, pid, n, &c, &err), &err);
        if (i == 0) CHECK_OK(mesh_add_surface_face(m, sin_, c, 0, &err), &err);
        if (i == nr - 1) CHECK_OK(mesh_add_surface_face(m, sout, c, 1, &err), &err);
      }
#undef ID
}

/* Shaft a (r1..r2) in sleeve b (r3..r4), gap g = r3 - r2 of grease: flux q into a's bore,
 * film on b's outside. Radial 1-D: T(r2) - T(r3) = P / (2 pi r2 H km / g), logs in the
 * parts. The facets (48 on a, 64 on b, not matching) lie inside their circles by
 * r (pi/n)^2 / 2 at mid-facet, r (pi/n)^2 / 3 on average, so the mean gap of the discrete
 * geometry is g_eff = g + r2 (pi/48)^2 / 3 - r3 (pi/64)^2 / 3 = g + 18 um: 1.8 % more gap
 * resistance, 1.6 K of the 142 K rise. Against the analytic solution with g_eff the
 * remaining error (facet areas ~0.07 %, gap variation +-6 % around the mean, the
 * discretisation of the logs) is checked below 0.3 % of the rise; conservation is exact. */
static void test_cylinders(void) {
  hb_error err;
  const double r1 = 0.02, r2 = 0.03, g = 1e-3, r3 = r2 + g, r4 = 0.05, h = 0.02;
  const double q = 2e4, km = KM;
  mesh *m = NULL;
  CHECK_OK(mesh_create(&m, &err), &err);
  add_annulus(m, "a", 3, 48, 2, r1, r2, h);
  add_annulus(m, "b", 4, 64, 3, r3, r4, h);
  CHECK_OK(mesh_check(m, &err), &err);
  fem_problem *p = NULL;
  CHECK_OK(fem_problem_create(m, &p, &err), &err);
  fem_material ma = {KA, 0, NULL, NULL, 7800, 460}, mb = {KB, 0, NULL, NULL, 7200, 500};
  CHECK_OK(fem_set_material(p, 0, &ma, &err), &err);
  CHECK_OK(fem_set_material(p, 1, &mb, &err), &err);
  CHECK_OK(fem_add_flux(p, surf(m, "a_in"), q, NULL, NULL, &err), &err);
  CHECK_OK(fem_add_film(p, surf(m, "b_out"), HF, TS, NULL, NULL, &err), &err);
  const fem_pair_opts o = {.k_medium_w_mk = km, .g_max_m = 2 * g};
  CHECK_OK(fem_add_pair(p, surf(m, "a_out"), surf(m, "b_in"), &o, &err), &err);
  print_pair(p);
  fem_pair_stats s;
  CHECK_OK(fem_get_pair_stats(p, 0, &s, &err), &err);
  CHECK_NEAR(s.area_coupled_m2 / s.area_a_m2 - 1, 0, 1e-12,
             "cylinders: all of A coupled (coupled area / area - 1)");
  double da = r2 * (1 - cos(HB_PI / 48)), db = r3 * (1 - cos(HB_PI / 64));
  CHECK(s.gap_min_m > g - 1.01 * db && s.gap_max_m < g + 1.01 * da,
        "cylinders: faceted gap %.6g..%.6g m within g - %.3g .. g + %.3g", s.gap_min_m, s.gap_max_m,
        db, da);
  double g_eff = g + r2 * pow(HB_PI / 48, 2) / 3 - r3 * pow(HB_PI / 64, 2) / 3;
  hb_int n = mesh_num_nodes(m);
  double *T = calloc((size_t)n, sizeof *T);
  fem_stats st = fem_test_solve(p, m, 293.15, T, "cylinders, 48 vs 64 facets");
  double pw = st.flux_w, into_b, out_a = fem_pair_power(p, 0, T, &into_b);
  CHECK_NEAR(fabs(out_a - into_b) / out_a, 0, 1e-10, "cylinders: (b) |out of a - into b| / out");
  CHECK_NEAR(out_a / pw - 1, 0, 1e-8, "cylinders: (b) pair power = flux in (relative)");
  double c = pw / (2 * HB_PI * h), t4 = TS + c / (HF * r4), t3 = t4 + c * log(r4 / r3) / KB;
  double t2 = t3 + c * g_eff / (km * r2), t1 = t2 + c * log(r2 / r1) / KA;
  const double *x = mesh_coords(m);
  double emax = 0;
  for (hb_int i = 0; i < n; i++) {
    double r = hypot(x[3 * i], x[3 * i + 1]);
    double te = r <= r2 + 1e-12 ? t2 + c * log(r2 / r) / KA : t4 + c * log(r4 / r) / KB;
    emax = fmax(emax, fabs(T[i] - te));
  }
  printf(
      "     cylinders: analytic (g_eff = %.6g m) T(r1) %.6g K, T(r2) %.6g, T(r3) %.6g, "
      "T(r4) %.6g\n",
      g_eff, t1, t2, t3, t4);
  CHECK_NEAR(emax / (t1 - TS), 0, 3e-3, "cylinders: max nodal error / temperature rise");
  free(T);
  fem_problem_destroy(&p);
  mesh_destroy(&m);
}

/* ---- option errors --------------------------------------------------------------------- */

static void test_errors(void) {
  hb_error err;
  const blk a = {2, 2, 2, 0};
  mesh *m = two_blocks(&a, &a, 1e-4);
  fem_problem *p = make_problem(m, NULL, 0);
  int sa = surf(m, "a_xmax"), sb = surf(m, "b_xmin");
  const fem_pair_opts k_no_gmax = {.k_medium_w_mk = 0.1};
  const fem_pair_opts bonded_k = {.bonded = 1, .k_medium_w_mk = 0.1};
  const fem_pair_opts negative = {.h_contact_w_m2k = -1};
  const fem_pair_opts gmax_small = {.h_contact_w_m2k = 1e3, .g_min_m = 1e-3, .g_max_m = 1e-4};
  fem_test_error(fem_add_pair(p, sa, sa, NULL, &err), &err, "both 'a_xmax'");
  fem_test_error(fem_add_pair(p, sa, 99, NULL, &err), &err, "does not exist");
  fem_test_error(fem_add_pair(p, sa, sb, NULL, &err), &err, "needs h_contact_w_m2k > 0");
  fem_test_error(fem_add_pair(p, sa, sb, &k_no_gmax, &err), &err, "would never conduct");
  fem_test_error(fem_add_pair(p, sa, sb, &bonded_k, &err), &err, "no meaning for a bonded");
  fem_test_error(fem_add_pair(p, sa, sb, &negative, &err), &err, "must be >= 0");
  fem_test_error(fem_add_pair(p, sa, sb, &gmax_small, &err), &err, "must be >= g_min_m");
  CHECK(fem_num_pairs(p) == 0, "failed fem_add_pair adds nothing");
  fem_pair_stats s;
  fem_test_error(fem_get_pair_stats(p, 0, &s, &err), &err, "pair 0 does not exist");
  double T[1] = {0}, into;
  CHECK(isnan(fem_pair_power(p, 3, T, &into)) && isnan(into), "fem_pair_power(bad i) = NaN");
  fem_problem_destroy(&p);
  mesh_destroy(&m);
}

/* ---- case file --------------------------------------------------------------------------- */

static const char *CASE_TEXT =
    "[case]\nname = pair\nmesh = blocks.obj\n"
    "[part:a]\nmaterial = ma\n[part:b]\nmaterial = mb\n"
    "[material:ma]\nk_w_mk = 45\nrho_kg_m3 = 7800\ncp_j_kgk = 460\n"
    "[material:mb]\nk_w_mk = 20\nrho_kg_m3 = 7200\ncp_j_kgk = 500\n"
    "[material:grease]\nk_w_mk = 0.15\nrho_kg_m3 = 900\ncp_j_kgk = 2000\n"
    "[patch:a_xmin]\nflux_w_m2 = 20000\n"
    "[patch:b_xmax]\nh_w_m2k = 200\nt_sink_c = 26.85\n"
    "[pair:film]\n";
static const char *AB = "a = a_xmax\nb = b_xmin\n"; /* lines 26, 27 */

static void write_text(const char *path, const char *a, const char *b) {
  FILE *f = fopen(path, "w");
  CHECK(f != NULL, "open %s", path);
  if (!f) exit(1);
  fputs(a, f);
  fputs(b, f);
  fclose(f);
}

/* CASE_TEXT, then extra (with a, b unless it sets a itself). */
static int load_case(const char *dir, const char *extra, case_def **cd, hb_error *err) {
  char path[512], pair[512];
  snprintf(path, sizeof path, "%s/pair.ini", dir);
  snprintf(pair, sizeof pair, "%s%s", strncmp(extra, "a =", 3) ? AB : "", extra);
  write_text(path, CASE_TEXT, pair);
  return case_load(path, 0, NULL, cd, err);
}

static void case_error(const char *dir, const char *extra, const char *needle) {
  hb_error err;
  case_def *cd = NULL;
  fem_test_error(load_case(dir, extra, &cd, &err), &err, needle);
  case_destroy(&cd);
}

static void test_case_file(const char *dir) {
  hb_error err;
  const blk a = {5, 3, 2, 0}, b = {3, 4, 3, 0.6};
  const double g = 2e-4;
  mesh *m = two_blocks(&a, &b, g);
  char path[512];
  snprintf(path, sizeof path, "%s/blocks.obj", dir);
  CHECK_OK(mesh_write_obj(m, path, &err), &err);
  case_def *cd = NULL;
  CHECK_OK(load_case(dir, "medium = grease\ng_max_m = 1e-3\n", &cd, &err), &err);
  const mesh *cm = case_mesh(cd);
  hb_int n = mesh_num_nodes(cm);
  double *T = calloc((size_t)n, sizeof *T);
  fem_test_solve(case_problem(cd), cm, 293.15, T, "case file [pair:film]");
  CHECK_NEAR(max_error(cm, nodes_of_a(&a), T, g, g / KM), 0, 1e-6,
             "case file: max nodal error vs 1-D (K)");
  free(T);
  case_destroy(&cd);
  case_error(dir, "a = nosuch\nb = b_xmin\n", "pair.ini:26: [pair:film] a: the mesh");
  case_error(dir, "a = nosuch\nb = b_xmin\n", "has no surface 'nosuch'");
  case_error(dir, "kind = glue\n", "pair.ini:28: [pair:film] kind: expected gap, bonded or contact");
  case_error(dir, "medium = grease\nk_medium_w_mk = 0.2\n", "not both");
  case_error(dir, "medium = nosuchmat\ng_max_m = 1e-3\n", "material 'nosuchmat'");
  case_error(dir, "medium = grease\ng_max_m = -1\n", "g_max_m = -1 is out of range");
  case_error(dir, "medium = grease\ng_max_m = 1e-4\n", "nothing coupled");
  case_error(dir, "medium = grease\ng_min_m = 2e-3\ng_max_m = 1e-3\n",
             "pair.ini:30: [pair:film] g_max_m: pair 'film': g_max_m = 0.001 must be >= g_min_m");
  case_error(dir, "kind = bonded\nmedium = grease\n", "no meaning for a bonded pair");
  case_error(dir, "medium = grease\ng_max_m = 1e-3\nh_contact = 5\n", "h_contact");
  mesh_destroy(&m);
}

/* ---- CalculiX ------------------------------------------------------------------------------ */

/* Temperatures of the .dat file's "temperatures for set NALL" block into T (n nodes). */
static int read_ccx_dat(const char *path, hb_int n, double *T) {
  FILE *f = fopen(path, "r");
  if (!f) return 0;
  char line[256];
  int in = 0;
  hb_int got = 0;
  while (fgets(line, sizeof line, f)) {
    long long id;
    double t;
    if (strstr(line, "temperatures for set NALL"))
      in = 1;
    else if (in && sscanf(line, "%lld %lf", &id, &t) == 2 && id >= 1 && id <= n) {
      T[id - 1] = t;
      got++;
    }
  }
  fclose(f);
  return got == n;
}

/* Matching interface: ccx's *TIE is a node-to-face constraint (slave nodes interpolate the
 * master face), exact there; on non-matching meshes it passes no patch test (the master side
 * gets the flux at the slave nodes only: 3.3 K error measured on the graded 3x4x3 block). */
static void test_ccx(const char *dir) {
  hb_error err;
  const blk a = {5, 3, 2, 0}, b = {4, 3, 2, 0};
  mesh *m = two_blocks(&a, &b, 0);
  const fem_pair_opts bonded = {.bonded = 1}, gap = {.h_contact_w_m2k = 5000};
  fem_problem *pg = make_problem(m, &gap, 0), *pb = make_problem(m, &bonded, 0);
  char path[512];
  snprintf(path, sizeof path, "%s/tie.inp", dir);
  fem_test_error(fem_write_ccx(pg, path, &err), &err,
                 "gap pair 'a_xmax:b_xmin' cannot be exported");
  CHECK_OK(fem_write_ccx(pb, path, &err), &err);
  FILE *f = fopen(path, "r");
  char line[256];
  int tie = 0;
  while (f && fgets(line, sizeof line, f)) tie |= strncmp(line, "*TIE, NAME=T0_", 14) == 0;
  if (f) fclose(f);
  CHECK(tie, "bonded pair exported as *TIE");
  char cmd[1200];
  snprintf(cmd, sizeof cmd, "cd '%s' && ccx -i tie > tie.log 2>&1", dir);
  if (system("command -v ccx > /dev/null 2>&1") != 0) {
    printf("skip ccx not installed: no CalculiX cross-check of the *TIE export\n");
  } else {
    hb_int n = mesh_num_nodes(m);
    double *T = calloc((size_t)n, sizeof *T);
    snprintf(path, sizeof path, "%s/tie.dat", dir);
    int ok = system(cmd) == 0 && read_ccx_dat(path, n, T);
    CHECK(ok, "ccx ran the *TIE deck (%s/tie.log)", dir);
    /* ccx ties exactly (R_if = 0); its .dat has 7 significant digits (~6e-5 K at 600 K) */
    if (ok)
      CHECK_NEAR(max_error(m, nodes_of_a(&a), T, 0, 0), 0, 2e-4,
                 "ccx *TIE, matching: max nodal error vs 1-D (K)");
    free(T);
  }
  fem_problem_destroy(&pg);
  fem_problem_destroy(&pb);
  mesh_destroy(&m);
}

/* One AMG solve of p with the tie block in `mode`, compared with the direct field Td. */
static fem_stats amg_tie_solve(fem_problem *p, const mesh *m, int mode, const double *Td,
                               const char *what) {
  hb_error err;
  fem_stats st;
  hb_int n = mesh_num_nodes(m);
  double *T = malloc((size_t)n * sizeof *T), dmax = 0;
  for (hb_int i = 0; i < n; i++) T[i] = 293.15;
  fem_steady_opts o = {.method = FEM_METHOD_AMG, .amg_tie_block = mode, .reuse_factor = 0};
  CHECK_OK(fem_solve_steady(p, &o, T, &st, &err), &err);
  CHECK(st.converged, "%s: converged", what);
  for (hb_int i = 0; i < n; i++) dmax = fmax(dmax, fabs(T[i] - Td[i]));
  char label[200];
  snprintf(label, sizeof label, "(e) %s: AMG field - direct field (K)", what);
  CHECK_NEAR(dmax, 0, 1e-6, label);
  printf("     %s: %d Newton, %d pcg, tie block %ld nodes\n", what, st.iterations,
         st.pcg_iterations, st.amg_tie_nodes);
  free(T);
  return st;
}

static void test_tie_block(void) {
  if (!fem_amg_available()) {
    printf("     (e) skipped: built without hypre\n");
    return;
  }
  const blk a = {16, 12, 9, 0}, b = {12, 17, 13, 0.6};
  mesh *m = two_blocks(&a, &b, 0);
  fem_problem *p = make_problem(m, &(fem_pair_opts){.bonded = 1}, 0);
  hb_error err;
  hb_int n = mesh_num_nodes(m), na = nodes_of_a(&a);
  double *Td = malloc((size_t)n * sizeof *Td);
  for (hb_int i = 0; i < n; i++) Td[i] = 293.15;
  fem_stats sd;
  CHECK_OK(fem_solve_steady(p, &(fem_steady_opts){.method = FEM_METHOD_DIRECT}, Td, &sd, &err),
           &err);
  CHECK_NEAR(max_error(m, na, Td, 0, 1e-8), 0, 1e-6, "(e) direct: max nodal error vs 1-D (K)");
  fem_stats off = amg_tie_solve(p, m, FEM_TIE_OFF, Td, "bonded, block off");
  fem_stats on = amg_tie_solve(p, m, FEM_TIE_EXACT, Td, "bonded, block exact");
  fem_stats au = amg_tie_solve(p, m, FEM_TIE_AUTO, Td, "bonded, block auto");
  long faces = (long)(a.ny + 1) * (a.nz + 1) + (long)(b.ny + 1) * (b.nz + 1);
  CHECK(off.amg_tie_nodes == 0 && on.amg_tie_nodes == faces,
        "(e) the block is the two interface faces' %ld nodes (%ld; off %ld)", faces,
        on.amg_tie_nodes, off.amg_tie_nodes);
  CHECK(2 * on.pcg_iterations <= off.pcg_iterations,
        "(e) the block at least halves PCG's iterations (%d against %d)", on.pcg_iterations,
        off.pcg_iterations);
  CHECK(au.amg_tie_nodes == faces && au.pcg_iterations < off.pcg_iterations,
        "(e) auto adds the block (%ld nodes) and saves iterations (%d against %d)",
        au.amg_tie_nodes, au.pcg_iterations, off.pcg_iterations);
  fem_problem_destroy(&p);
  p = make_problem(m, &(fem_pair_opts){.h_contact_w_m2k = 5000}, 0);
  CHECK_OK(fem_solve_steady(p, &(fem_steady_opts){.method = FEM_METHOD_DIRECT}, Td, &sd, &err),
           &err);
  fem_stats soft = amg_tie_solve(p, m, FEM_TIE_EXACT, Td, "contact 5000 W/m2K, block exact");
  CHECK(soft.amg_tie_nodes == 0, "(e) a contact pair at 5000 W/m2K has no tie block (%ld)",
        soft.amg_tie_nodes);
  free(Td);
  fem_problem_destroy(&p);
  mesh_destroy(&m);
}

int main(void) {
  char dir[] = "/tmp/hotbox_test_pair_XXXXXX";
  if (!mkdtemp(dir)) {
    perror("mkdtemp");
    return 1;
  }
  test_series();
  test_field_pair();
  test_add_after_solve();
  test_symmetry();
  test_beyond_gmax();
  test_cylinders();
  test_tie_block();
  test_errors();
  test_case_file(dir);
  test_ccx(dir);
  char cmd[600];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
  if (getenv("KEEP"))
    printf("kept %s\n", dir);
  else if (test_failures_ == 0 && system(cmd) != 0)
    printf("could not remove %s\n", dir);
  return test_summary();
}
