/* fem: manufactured smooth 3-D solution on a smoothly distorted block (Lx x Ly x Lz, the
 * interior mapped by x = X + d(X) with d_i = 0.05 L_i sin(pi X_i / L_i) cos cos, so the
 * six boundary faces stay planar and the cells are non-affine):
 *   T(x) = T0 + A sin(a x + phi) cos(b y) exp(c z)
 * with the volumetric source q_v = -div(k(T) grad T) (fem_add_source with fn) and a film
 * on all six faces whose sink is chosen so that T satisfies the Robin condition exactly:
 *   -k(T) dT/dn = h (T - T_sink(x))   <=>   T_sink = T + (k(T)/h) dT/dn.
 *   constant k:  q_v = -k lap T = k A (a^2 + b^2 - c^2) sin cos exp
 *   k(T) = k0 + k1 (T - T_a) (a 2-row k table spanning beyond the solution's range):
 *                q_v = -k(T) lap T - k1 |grad T|^2
 * The L2 error ||T_h - T|| is integrated by 3x3x3 Gauss over the cells (mesh_hex8_shape,
 * mesh_cell_jacobian). Tolerances: three meshes (n = 4, 8, 16 times (5, 4, 3) / 4), L2
 * order 2 +- 0.2 between successive meshes for both variants; L2 error on the finest
 * < 1.2e-3 of A sqrt(V) (measured 8.4e-4 and 8.7e-4); energy balance < 1e-8
 * (fem_test_solve); the constant-k variant is linear: 1 factorisation, <= 2 iterations. */
#include <math.h>
#include <stdlib.h>

#include "fem_testutil.h"

static const double LX = 0.1, LY = 0.08, LZ = 0.06;
static const double T0 = 350.0, AMP = 40.0, WA = 20.0, WB = 25.0, WC = 10.0, PHI = 0.3;
static const double K0 = 15.0, HF = 200.0;
/* k(T) variant: k = 10 W/mK at 250 K to 30 W/mK at 500 K (T stays in 277..423 K) */
static const double KT_T[2] = {250.0, 500.0}, KT_K[2] = {10.0, 30.0};

typedef struct mms {
  int ktab;           /* 0: constant K0; 1: the k(T) table */
  double n[3];        /* outward normal of the surface (films) */
} mms;

static double k_of(const mms *c, double t) {
  if (!c->ktab) return K0;
  return KT_K[0] + (KT_K[1] - KT_K[0]) * (t - KT_T[0]) / (KT_T[1] - KT_T[0]);
}
static double dk_of(const mms *c) {
  return c->ktab ? (KT_K[1] - KT_K[0]) / (KT_T[1] - KT_T[0]) : 0.0;
}

static double exact(const double x[3], double g[3], double *lap) {
  double s = sin(WA * x[0] + PHI), co = cos(WA * x[0] + PHI), sb = sin(WB * x[1]),
         cb = cos(WB * x[1]), e = exp(WC * x[2]);
  if (g) {
    g[0] = AMP * WA * co * cb * e;
    g[1] = -AMP * WB * s * sb * e;
    g[2] = AMP * WC * s * cb * e;
  }
  if (lap) *lap = AMP * (WC * WC - WA * WA - WB * WB) * s * cb * e;
  return T0 + AMP * s * cb * e;
}

static double source_fn(const double x[3], void *ctx) {
  const mms *c = ctx;
  double g[3], lap, t = exact(x, g, &lap);
  return -k_of(c, t) * lap - dk_of(c) * (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
}

static double sink_fn(const double x[3], void *ctx) {
  const mms *c = ctx;
  double g[3], t = exact(x, g, NULL);
  return t + k_of(c, t) / HF * (g[0] * c->n[0] + g[1] * c->n[1] + g[2] * c->n[2]);
}

static void map_point(const double X[3], double x[3]) {
  const double L[3] = {LX, LY, LZ};
  double s[3], c[3];
  for (int i = 0; i < 3; i++) {
    s[i] = sin(HB_PI * X[i] / L[i]);
    c[i] = cos(HB_PI * X[i] / L[i]);
  }
  x[0] = X[0] + 0.05 * LX * s[0] * c[1] * c[2];
  x[1] = X[1] + 0.05 * LY * s[1] * c[2] * c[0];
  x[2] = X[2] + 0.05 * LZ * s[2] * c[0] * c[1];
}

static const char *const FACE_NAMES[6] = {"xmin", "xmax", "ymin", "ymax", "zmin", "zmax"};

static void mapped_point(int i, int j, int k, void *ctx, double x[3]) {
  const int *n = ctx;
  double X[3] = {LX * i / n[0], LY * j / n[1], LZ * k / n[2]};
  map_point(X, x);
}

static mesh *mapped_block(int nx, int ny, int nz) {
  hb_error err;
  mesh *m = NULL;
  CHECK_OK(mesh_create(&m, &err), &err);
  int part = mesh_add_part(m, "block", &err);
  CHECK_OK(part, &err);
  int n[3] = {nx, ny, nz};
  fem_test_grid(m, nx, ny, nz, mapped_point, NULL, part, FACE_NAMES, n);
  CHECK_OK(mesh_check(m, &err), &err);
  return m;
}

/* L2 norm of T_h - T by 3x3x3 Gauss. */
static double l2_error(const mesh *m, const double *T) {
  const double gp[3] = {-sqrt(0.6), 0, sqrt(0.6)}, gw[3] = {5.0 / 9, 8.0 / 9, 5.0 / 9};
  const double *xyz = mesh_coords(m);
  const hb_int *cells = mesh_cells(m);
  double sum = 0;
  for (hb_int c = 0; c < mesh_num_cells(m); c++)
    for (int a = 0; a < 3; a++)
      for (int b = 0; b < 3; b++)
        for (int d = 0; d < 3; d++) {
          double xi[3] = {gp[a], gp[b], gp[d]}, N[8], J[3][3], x[3] = {0, 0, 0}, th = 0;
          mesh_hex8_shape(xi, N, NULL);
          double det = mesh_cell_jacobian(m, c, xi, J);
          for (int q = 0; q < 8; q++) {
            hb_int nd = cells[8 * c + q];
            for (int i = 0; i < 3; i++) x[i] += N[q] * xyz[3 * nd + i];
            th += N[q] * T[nd];
          }
          double e = th - exact(x, NULL, NULL);
          sum += gw[a] * gw[b] * gw[d] * det * e * e;
        }
  return sqrt(sum);
}

static double run(int scale, int ktab) {
  hb_error err;
  int nx = 5 * scale / 4, ny = scale, nz = 3 * scale / 4;
  mesh *m = mapped_block(nx, ny, nz);
  fem_problem *p = NULL;
  CHECK_OK(fem_problem_create(m, &p, &err), &err);
  fem_material mat = {K0, 0, NULL, NULL, 7800, 460};
  if (ktab) {
    mat.k_table_n = 2;
    mat.k_table_temp_k = KT_T;
    mat.k_table_w_mk = KT_K;
  }
  CHECK_OK(fem_set_material(p, 0, &mat, &err), &err);
  mms src = {ktab, {0, 0, 0}}, face[6];
  CHECK_OK(fem_add_source(p, 0, 0, source_fn, &src, &err), &err);
  for (int f = 0; f < 6; f++) {
    face[f] = (mms){ktab, {0, 0, 0}};
    face[f].n[f / 2] = f % 2 ? 1 : -1;
    int s = mesh_find_surface(m, FACE_NAMES[f]);
    CHECK(s >= 0, "surface %s exists", FACE_NAMES[f]);
    CHECK_OK(fem_add_film(p, s, HF, 0, sink_fn, &face[f], &err), &err);
  }
  hb_int n = mesh_num_nodes(m);
  double *T = calloc((size_t)n, sizeof *T);
  char what[96];
  snprintf(what, sizeof what, "%s k, %dx%dx%d mapped block", ktab ? "k(T)" : "constant", nx,
           ny, nz);
  fem_stats st = fem_test_solve(p, m, T0, T, what);
  if (!ktab)
    CHECK(fem_test_fresh(&st) == 1 && st.iterations <= fem_test_linear_iterations(),
          "%s: linear: 1 factorisation or AMG hierarchy (%d), <= %d iterations (%d)", what,
          fem_test_fresh(&st), fem_test_linear_iterations(), st.iterations);
  double tlo = INFINITY, thi = -INFINITY;
  for (hb_int i = 0; i < n; i++) {
    tlo = fmin(tlo, T[i]);
    thi = fmax(thi, T[i]);
  }
  CHECK(tlo > KT_T[0] && thi < KT_T[1], "%s: T in %.2f..%.2f K, inside the k table", what, tlo,
        thi);
  double e = l2_error(m, T);
  double vol = mesh_part_volume(m, -1);
  printf("     %s: L2 error %.6e K m^1.5 (relative to A sqrt(V): %.3e)\n", what, e,
         e / (AMP * sqrt(vol)));
  free(T);
  fem_problem_destroy(&p);
  mesh_destroy(&m);
  return e / (AMP * sqrt(vol));
}

int main(void) {
  const int scale[3] = {4, 8, 16};
  for (int ktab = 0; ktab <= 1; ktab++) {
    double e[3];
    for (int l = 0; l < 3; l++) e[l] = run(scale[l], ktab);
    for (int l = 0; l < 2; l++) {
      char label[96];
      snprintf(label, sizeof label, "%s k: L2 order, mesh %d -> %d",
               ktab ? "k(T)" : "constant", l + 1, l + 2);
      CHECK_NEAR(fem_test_order(e[l], e[l + 1], 1.0 / scale[l], 1.0 / scale[l + 1]), 2.0, 0.2,
                 label);
    }
    char label[96];
    snprintf(label, sizeof label, "%s k: finest relative L2 error",
             ktab ? "k(T)" : "constant");
    CHECK_NEAR(e[2], 0, 1.2e-3, label);
  }
  return test_summary();
}
