/* Element integrals of the 8-node hexahedron (2x2x2 Gauss) and of its bilinear faces
 * (2x2 Gauss); symbols as in fem_impl.h.
 *
 *   conduction  Ke_ab = sum_g w_g detJ_g k(T_g) G_a.G_b           (Zienkiewicz & Taylor,
 *                                                                   The FEM vol. 1, ch. 7)
 *   source      fe_a  = -sum_g w_g detJ_g q_v(x_g) N_a
 *   face loads  fe_i  = sum_g w_g dA_g N_i q_out(T_g, x_g),  dA = |x_s x x_t| ds dt
 *     flux      q_out = -q_s
 *     film      q_out = h (T_g - T_s),                 ke_ij = h N_i N_j dA
 *     radiation q_out = eps sigma (T_g^4 - T_amb^4),   ke_ij = 4 eps sigma T_g^3 N_i N_j dA
 * Gauss weights are 1 for both rules. */
#include <math.h>
#include <string.h>

#include "fem/fem_impl.h"

static const double FACE_CORNER[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};

void fem_face_shape(double s, double t, double N[4], double dN[4][2]) {
  for (int i = 0; i < 4; i++) {
    double si = FACE_CORNER[i][0], ti = FACE_CORNER[i][1];
    N[i] = 0.25 * (1 + s * si) * (1 + t * ti);
    dN[i][0] = 0.25 * si * (1 + t * ti);
    dN[i][1] = 0.25 * ti * (1 + s * si);
  }
}

void fem_ref_init(fem_ref *ref) {
  memset(ref, 0, sizeof *ref);
  for (int g = 0; g < 8; g++) mesh_hex8_shape(MESH_GAUSS2[g], ref->N[g], ref->dN[g]);
  const double zero[3] = {0, 0, 0};
  mesh_hex8_shape(zero, ref->N0, ref->dN0);
  const double a = 1.0 / sqrt(3.0);
  for (int g = 0; g < 4; g++)
    fem_face_shape(a * FACE_CORNER[g][0], a * FACE_CORNER[g][1], ref->fN[g], ref->fdN[g]);
}

double fem_material_k(const fem_material *mat, double t) {
  int n = mat->k_table_n;
  if (n <= 0) return mat->k_w_mk;
  const double *tt = mat->k_table_temp_k, *kk = mat->k_table_w_mk;
  if (t <= tt[0]) return kk[0];
  if (t >= tt[n - 1]) return kk[n - 1];
  int lo = 0, hi = n - 1; /* tt[lo] < t < tt[hi] */
  while (hi - lo > 1) {
    int mid = (lo + hi) / 2;
    if (tt[mid] <= t)
      lo = mid;
    else
      hi = mid;
  }
  double w = (t - tt[lo]) / (tt[hi] - tt[lo]);
  return kk[lo] + w * (kk[hi] - kk[lo]);
}

void fem_cell_gather(const fem_problem *p, hb_int c, const double *T, double X[8][3],
                     double Te[8]) {
  const hb_int *n = mesh_cells(p->m) + 8 * c;
  const double *xyz = mesh_coords(p->m);
  for (int a = 0; a < 8; a++) {
    const double *x = xyz + 3 * n[a];
    X[a][0] = x[0];
    X[a][1] = x[1];
    X[a][2] = x[2];
    if (Te) Te[a] = T[n[a]];
  }
}

double fem_cell_gradients(const double X[8][3], const double dN[8][3], double G[8][3]) {
  double J[3][3] = {{0}};
  for (int a = 0; a < 8; a++)
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++) J[i][j] += X[a][i] * dN[a][j];
  double c00 = J[1][1] * J[2][2] - J[1][2] * J[2][1];
  double c01 = J[1][2] * J[2][0] - J[1][0] * J[2][2];
  double c02 = J[1][0] * J[2][1] - J[1][1] * J[2][0];
  double det = J[0][0] * c00 + J[0][1] * c01 + J[0][2] * c02;
  double r = 1.0 / det;
  /* inv[j][i] = d xi_j / d x_i (adjugate / det) */
  double inv[3][3] = {
      {c00 * r, (J[0][2] * J[2][1] - J[0][1] * J[2][2]) * r,
       (J[0][1] * J[1][2] - J[0][2] * J[1][1]) * r},
      {c01 * r, (J[0][0] * J[2][2] - J[0][2] * J[2][0]) * r,
       (J[0][2] * J[1][0] - J[0][0] * J[1][2]) * r},
      {c02 * r, (J[0][1] * J[2][0] - J[0][0] * J[2][1]) * r,
       (J[0][0] * J[1][1] - J[0][1] * J[1][0]) * r}};
  for (int a = 0; a < 8; a++)
    for (int i = 0; i < 3; i++)
      G[a][i] = dN[a][0] * inv[0][i] + dN[a][1] * inv[1][i] + dN[a][2] * inv[2][i];
  return det;
}

static double dot8(const double *N, const double *v) {
  double s = 0;
  for (int a = 0; a < 8; a++) s += N[a] * v[a];
  return s;
}

static int bad_jacobian(const fem_problem *p, hb_int c, int g, double det, hb_error *err) {
  int part = mesh_cell_parts(p->m)[c];
  return hb_fail(err, HB_ERR_MESH,
                 "part '%s' cell %lld: det J = %g <= 0 at Gauss point %d (inverted or "
                 "degenerate cell)",
                 mesh_part_name(p->m, part), (long long)c, det, g + 1);
}

int fem_cell_conduction(const fem_problem *p, hb_int c, const double X[8][3],
                        const double Te[8], double *Ke, double re[8], double se[8],
                        hb_error *err) {
  const fem_material *mat = &p->mat[mesh_cell_parts(p->m)[c]].m;
  double K[FEM_NPAIR] = {0}, G[8][3];
  for (int g = 0; g < 8; g++) {
    double det = fem_cell_gradients(X, p->ref.dN[g], G);
    if (!(det > 0)) return bad_jacobian(p, c, g, det, err);
    double w = det * fem_material_k(mat, dot8(p->ref.N[g], Te));
    for (int b = 0; b < 8; b++)
      for (int a = 0; a <= b; a++)
        K[fem_sym_index(a, b)] += w * (G[a][0] * G[b][0] + G[a][1] * G[b][1] + G[a][2] * G[b][2]);
  }
  for (int a = 0; a < 8; a++) {
    double r = 0, s = 0;
    for (int b = 0; b < 8; b++) {
      double t = K[fem_sym_index(a, b)] * Te[b];
      r += t;
      s += fabs(t);
    }
    re[a] = r;
    if (se) se[a] = s;
  }
  if (Ke) memcpy(Ke, K, sizeof K);
  return HB_OK;
}

static int bad_value(const fem_problem *p, const fem_load *ld, const double x[3], double v,
                     hb_error *err) {
  static const char *what[] = {"source", "flux", "film sink", "radiation"};
  return hb_fail(err, HB_ERR_VALUE, "%s on %s '%s': value %g at (%g, %g, %g) is not finite",
                 what[ld->kind], ld->kind == FEM_LOAD_SOURCE ? "part" : "surface",
                 fem_load_name(p, ld), v, x[0], x[1], x[2]);
}

int fem_load_cell(const fem_problem *p, const fem_load *ld, hb_int c, const double X[8][3],
                  double fe[8], double *power_w, hb_error *err) {
  (void)c;
  double G[8][3], pw = 0;
  memset(fe, 0, 8 * sizeof *fe);
  for (int g = 0; g < 8; g++) {
    const double *N = p->ref.N[g];
    double det = fem_cell_gradients(X, p->ref.dN[g], G);
    double q = ld->value;
    if (ld->fn) {
      double x[3] = {0, 0, 0};
      for (int a = 0; a < 8; a++)
        for (int i = 0; i < 3; i++) x[i] += N[a] * X[a][i];
      q = ld->fn(x, ld->ctx);
      if (!isfinite(q)) return bad_value(p, ld, x, q, err);
    }
    for (int a = 0; a < 8; a++) fe[a] -= q * N[a] * det;
    pw += q * det;
  }
  *power_w = pw;
  return HB_OK;
}

/* Point, and area element |x_s x x_t|, of face corners P at Gauss point g. */
static double face_point(const fem_ref *ref, const double P[4][3], int g, double x[3]) {
  double xs[3] = {0, 0, 0}, xt[3] = {0, 0, 0};
  for (int i = 0; i < 3; i++) x[i] = 0;
  for (int k = 0; k < 4; k++)
    for (int i = 0; i < 3; i++) {
      x[i] += ref->fN[g][k] * P[k][i];
      xs[i] += ref->fdN[g][k][0] * P[k][i];
      xt[i] += ref->fdN[g][k][1] * P[k][i];
    }
  double n0 = xs[1] * xt[2] - xs[2] * xt[1], n1 = xs[2] * xt[0] - xs[0] * xt[2],
         n2 = xs[0] * xt[1] - xs[1] * xt[0];
  return sqrt(n0 * n0 + n1 * n1 + n2 * n2);
}

static void face_corners(const double X[8][3], int f, double P[4][3]) {
  for (int k = 0; k < 4; k++)
    for (int i = 0; i < 3; i++) P[k][i] = X[MESH_HEX_FACE[f][k]][i];
}

void fem_face_centre(const fem_ref *ref, const double X[8][3], int f, double xc[3],
                     double *area) {
  double P[4][3], x[3];
  face_corners(X, f, P);
  double a = 0;
  for (int g = 0; g < 4; g++) a += face_point(ref, P, g, x);
  for (int i = 0; i < 3; i++) xc[i] = 0.25 * (P[0][i] + P[1][i] + P[2][i] + P[3][i]);
  *area = a;
}

/* Outflow q_out at a face Gauss point and its derivative d q_out / dT. */
static int face_outflow(const fem_problem *p, const fem_load *ld, const double x[3], double T,
                        double *q, double *dq, hb_error *err) {
  double v;
  switch (ld->kind) {
  case FEM_LOAD_FLUX:
    v = ld->fn ? ld->fn(x, ld->ctx) : ld->value;
    if (!isfinite(v)) return bad_value(p, ld, x, v, err);
    *q = -v;
    *dq = 0;
    return HB_OK;
  case FEM_LOAD_FILM:
    v = ld->fn ? ld->fn(x, ld->ctx) : ld->t_ref_k;
    if (!isfinite(v)) return bad_value(p, ld, x, v, err);
    *q = ld->value * (T - v);
    *dq = ld->value;
    return HB_OK;
  default: { /* FEM_LOAD_RADIATION */
    double es = ld->value * HB_STEFAN_BOLTZMANN, ta2 = ld->t_ref_k * ld->t_ref_k, t2 = T * T;
    *q = es * (t2 * t2 - ta2 * ta2);
    *dq = 4 * es * t2 * T;
    return HB_OK;
  }
  }
}

int fem_load_face(const fem_problem *p, const fem_load *ld, hb_int c, int f,
                  const double X[8][3], const double Te[8], double fe[4], double ke[4][4],
                  double *power_w, int *bad, hb_error *err) {
  (void)c;
  double P[4][3], pw = 0;
  face_corners(X, f, P);
  memset(fe, 0, 4 * sizeof *fe);
  if (ke) memset(ke, 0, 16 * sizeof **ke);
  for (int g = 0; g < 4; g++) {
    const double *N = p->ref.fN[g];
    double x[3], q = 0, dq = 0;
    double dA = face_point(&p->ref, P, g, x);
    double T = 0;
    for (int k = 0; k < 4; k++) T += N[k] * Te[MESH_HEX_FACE[f][k]];
    HB_CALL(face_outflow(p, ld, x, T, &q, &dq, err));
    if (ld->kind == FEM_LOAD_RADIATION && !(T > 0)) *bad = 1;
    for (int i = 0; i < 4; i++) fe[i] += q * N[i] * dA;
    pw -= q * dA;
    if (ke && dq != 0)
      for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) ke[i][j] += dq * N[i] * N[j] * dA;
  }
  *power_w = pw;
  return HB_OK;
}

void fem_face_mass(const fem_ref *ref, const double X[8][3], int f, double mm[4][4],
                   double ni[4]) {
  double P[4][3], x[3];
  face_corners(X, f, P);
  memset(mm, 0, 16 * sizeof **mm);
  memset(ni, 0, 4 * sizeof *ni);
  for (int g = 0; g < 4; g++) {
    const double *N = ref->fN[g];
    double dA = face_point(ref, P, g, x);
    for (int i = 0; i < 4; i++) {
      ni[i] += N[i] * dA;
      for (int j = 0; j < 4; j++) mm[i][j] += N[i] * N[j] * dA;
    }
  }
}
