/* fem_rom — the reduced-order model of fem.h: multi-point block moment matching on CHOLMOD,
 * M-orthonormal basis compressed by POD, size by an error estimate, CVODE integration.
 *
 * The simulation's cost is the right-hand side -K_r(theta) y + B_r u at every CVODE
 * evaluation and the Newton matrix I + gamma K_r(theta) at every setup. The terms K_i are
 * factored once at the build, K_i = Q diag(lambda) Q' (symmetric: K_i = V' K_i^FE V), the
 * eigenpairs with |lambda| <= TERMS_RTOL max |lambda| dropped, so that K_i y costs 2 r k_i
 * instead of r^2 for a term of rank k_i (films and contacts act on a few surfaces: many of
 * their eigenvalues are negligible); the leading block of K_i (a sub-basis) is the same
 * product with the leading rows of U_i. K_r(theta) itself is formed only for the Jacobian.
 * The Newton matrix is symmetric positive definite (K_r(theta) is: theta >= 0, V full rank):
 * LAPACK's Cholesky. */
#include <gsl/gsl_cblas.h> /* the cblas_* of OpenBLAS, linked first */
#include <cholmod.h>
#include <cvode/cvode.h>
#include <gsl/gsl_eigen.h>
#include <gsl/gsl_linalg.h>
#include <math.h>
#include <nvector/nvector_serial.h>
#include <stdlib.h>
#include <string.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "fem/fem.h"

#define ROM_MAGIC "HBROM002"
/* Relative eigenvalue tolerance of the factored terms (||K_i - U_i L_i U_i'||_2 <= TERMS_RTOL
 * ||K_i||_2). Measured on the coarse default's service day (results/validation/rom.md): the
 * right-hand side's relative error <= 2e-7, the outputs' quasi-static error K_r^-1 times it
 * <= 4e-5 K; each decade costs ~12 % of the factored ranks. */
#define TERMS_RTOL 1e-7

/* LAPACK (the BLAS library's: OpenBLAS carries it), the Fortran symbol with the hidden length
 * of the character argument last. */
void dpotrf_(const char *uplo, const int *n, double *a, const int *lda, int *info, size_t len);
/* OpenBLAS's thread count: weak, absent with another BLAS (fem.h: one thread inside the
 * simulation). */
int openblas_get_num_threads(void) __attribute__((weak));
void openblas_set_num_threads(int n) __attribute__((weak));

struct fem_rom {
  int r, nk, nb, nc;
  double *k0;  /* r x r, row-major */
  double *k;   /* nk blocks of r x r */
  double *b;   /* r x nb */
  double *c;   /* nc x r */
  double *e;   /* r: coordinates of the uniform field 1 */
  double *ce;  /* nc: c_k . 1 */
  int *off;    /* nk + 1: term i's factored form is columns off[i]..off[i+1]-1 of u and s */
  double *u;   /* term i: an r x (off[i+1] - off[i]) row-major block at u + r off[i] */
  double *s;   /* off[nk] eigenvalues */
  int n_oc;    /* the estimate per output against the size (fem_rom_output_curve) */
  int *oc_dim;
  double *oc_err; /* n_oc x nc */
  fem_rom_info info;
};

/* ---- small helpers ---------------------------------------------------------------------- */

/* y = A x, A symmetric stored as its lower triangle (CSC). */
static void sym_matvec(hb_int n, const hb_int *cp, const hb_int *ri, const double *v,
                       const double *x, double *y) {
  memset(y, 0, (size_t)n * sizeof *y);
  for (hb_int j = 0; j < n; j++)
    for (hb_int p = cp[j]; p < cp[j + 1]; p++) {
      hb_int i = ri[p];
      y[i] += v[p] * x[j];
      if (i != j) y[j] += v[p] * x[i];
    }
}

static double dot(hb_int n, const double *a, const double *b) {
  double s = 0;
  for (hb_int i = 0; i < n; i++) s += a[i] * b[i];
  return s;
}

/* Room for the factored terms (off set) and for n_oc sizes of the output curve, replacing
 * what was there. */
static int alloc_extra(fem_rom *m, int n_oc, hb_error *err) {
  size_t kt = (size_t)m->off[m->nk];
  free(m->u), free(m->s), free(m->oc_dim), free(m->oc_err);
  m->u = hb_calloc((size_t)m->r * (kt ? kt : 1), sizeof(double), err);
  m->s = hb_calloc(kt ? kt : 1, sizeof(double), err);
  m->n_oc = n_oc;
  m->oc_dim = hb_calloc((size_t)(n_oc ? n_oc : 1), sizeof(int), err);
  m->oc_err = hb_calloc((size_t)(n_oc ? n_oc : 1) * m->nc, sizeof(double), err);
  return m->u && m->s && m->oc_dim && m->oc_err ? HB_OK : HB_ERR_MEM;
}

static fem_rom *rom_alloc(int r, int nk, int nb, int nc, hb_error *err) {
  fem_rom *m = hb_calloc(1, sizeof *m, err);
  if (!m) return NULL;
  m->r = r, m->nk = nk, m->nb = nb, m->nc = nc;
  size_t rr = (size_t)r * r;
  m->k0 = hb_calloc(rr, sizeof(double), err);
  m->k = hb_calloc(rr * (nk ? nk : 1), sizeof(double), err);
  m->b = hb_calloc((size_t)r * (nb ? nb : 1), sizeof(double), err);
  m->c = hb_calloc((size_t)r * (nc ? nc : 1), sizeof(double), err);
  m->e = hb_calloc((size_t)r, sizeof(double), err);
  m->ce = hb_calloc((size_t)(nc ? nc : 1), sizeof(double), err);
  m->off = hb_calloc((size_t)nk + 1, sizeof(int), err);
  if (!m->k0 || !m->k || !m->b || !m->c || !m->e || !m->ce || !m->off ||
      alloc_extra(m, 0, err) < 0) {
    fem_rom_destroy(&m);
    return NULL;
  }
  return m;
}

void fem_rom_destroy(fem_rom **rom) {
  if (!rom || !*rom) return;
  fem_rom *m = *rom;
  free(m->k0), free(m->k), free(m->b), free(m->c), free(m->e), free(m->ce);
  free(m->off), free(m->u), free(m->s), free(m->oc_dim), free(m->oc_err);
  free(m);
  *rom = NULL;
}

/* K_r(theta) = K0 + sum theta_i K_i (r x r) of a ROM whose leading block size is r. */
static void reduced_k(const fem_rom *m, int r, const double *theta, double *out) {
  int R = m->r;
  for (int i = 0; i < r; i++) memcpy(out + (size_t)i * r, m->k0 + (size_t)i * R, r * sizeof *out);
  for (int t = 0; t < m->nk; t++) {
    if (theta[t] == 0) continue;
    const double *kt = m->k + (size_t)t * R * R;
    if (r == R)
      cblas_daxpy(r * r, theta[t], kt, 1, out, 1);
    else
      for (int i = 0; i < r; i++)
        cblas_daxpy(r, theta[t], kt + (size_t)i * R, 1, out + (size_t)i * r, 1);
  }
}

/* ---- building --------------------------------------------------------------------------- */

typedef struct builder {
  const fem_rom_spec *s;
  cholmod_common cc;
  cholmod_sparse *A;
  cholmod_factor *L;
  double *V;     /* n x cap columns (column-major), M-orthonormal */
  double *MV;    /* M V */
  int nv, cap;
  double *coef;  /* cap x nsnap: coordinates of each snapshot in V */
  int nsnap, snap_cap;
} builder;

static int check_spec(const fem_rom_spec *s, hb_error *err) {
  if (s->n <= 0 || !s->colptr || !s->rowidx || !s->m_val || !s->k0_val || s->nk < 0 ||
      s->nb <= 0 || s->nc <= 0 || s->ns <= 0 || !s->theta_train || !s->u_ref)
    return hb_fail(err, HB_ERR_VALUE, "fem_rom_build: incomplete specification");
  for (int j = 0; j < s->nb; j++)
    if (!(s->u_ref[j] > 0)) return hb_fail(err, HB_ERR_VALUE, "fem_rom_build: u_ref[%d] <= 0", j);
  for (int i = 0; i < (s->ns + s->nv) * s->nk; i++) {
    double t = i < s->ns * s->nk ? s->theta_train[i] : s->theta_check[i - s->ns * s->nk];
    if (!isfinite(t) || t < 0)
      return hb_fail(err, HB_ERR_VALUE, "fem_rom_build: coefficient %g of a training or check "
                     "point is not finite and >= 0", t);
  }
  if (s->n_extra < 0 || (s->n_extra > 0 && !s->extra))
    return hb_fail(err, HB_ERR_VALUE, "fem_rom_build: %ld extra states without their values",
                   s->n_extra);
  for (int t = 0; s->k_pos && t < s->nk; t++)
    for (hb_int q = 0; s->k_pos[t] && q < s->k_len[t]; q++)
      if (s->k_pos[t][q] < 0 || s->k_pos[t][q] >= s->colptr[s->n] ||
          (q > 0 && s->k_pos[t][q] <= s->k_pos[t][q - 1]))
        return hb_fail(err, HB_ERR_VALUE, "fem_rom_build: term %d's position %ld is not in the "
                       "pattern or not increasing", t, (long)s->k_pos[t][q]);
  return HB_OK;
}

static int is_sparse(const fem_rom_spec *s, int t) { return s->k_pos && s->k_pos[t]; }

/* a += alpha K_t over the pattern's values. */
static void term_axpy(const fem_rom_spec *s, int t, double alpha, double *a) {
  const double *v = s->k_val[t];
  if (is_sparse(s, t)) {
    const hb_int *pos = s->k_pos[t];
    for (hb_int q = 0; q < s->k_len[t]; q++) a[pos[q]] += alpha * v[q];
  } else {
    for (hb_int q = 0; q < s->colptr[s->n]; q++) a[q] += alpha * v[q];
  }
}

/* Factors K(theta) + sigma M. */
static int factor_at(builder *bd, const double *theta, double sigma, hb_error *err) {
  const fem_rom_spec *s = bd->s;
  hb_int nnz = s->colptr[s->n];
  double *a = bd->A->x;
  for (hb_int p = 0; p < nnz; p++) a[p] = s->k0_val[p] + sigma * s->m_val[p];
  for (int t = 0; t < s->nk; t++)
    if (theta[t] != 0) term_axpy(s, t, theta[t], a);
  if (!bd->L) {
    bd->L = cholmod_l_analyze(bd->A, &bd->cc);
    if (!bd->L) return hb_fail(err, HB_ERR_LIB, "fem_rom: CHOLMOD analysis failed");
  }
  if (!cholmod_l_factorize(bd->A, bd->L, &bd->cc) || bd->cc.status != CHOLMOD_OK)
    return hb_fail(err, HB_ERR_NUMERIC, "fem_rom: K(theta) is not positive definite at a "
                   "training or check point (a region without a film?)");
  return HB_OK;
}

/* x <- A^-1 x (n x ncol, column-major) with the current factor. */
static int solve_cols(builder *bd, double *x, int ncol, hb_error *err) {
  hb_int n = bd->s->n;
  cholmod_dense *B = cholmod_l_allocate_dense((size_t)n, (size_t)ncol, (size_t)n, CHOLMOD_REAL,
                                              &bd->cc);
  if (!B) return hb_fail(err, HB_ERR_MEM, "fem_rom: cannot allocate %d right-hand sides", ncol);
  memcpy(B->x, x, (size_t)n * ncol * sizeof *x);
  cholmod_dense *X = cholmod_l_solve(CHOLMOD_A, bd->L, B, &bd->cc);
  cholmod_l_free_dense(&B, &bd->cc);
  if (!X) return hb_fail(err, HB_ERR_LIB, "fem_rom: CHOLMOD solve failed");
  memcpy(x, X->x, (size_t)n * ncol * sizeof *x);
  cholmod_l_free_dense(&X, &bd->cc);
  return HB_OK;
}

static int grow_basis(builder *bd, hb_error *err) {
  if (bd->nv < bd->cap) return HB_OK;
  hb_int n = bd->s->n;
  int cap = bd->cap ? 2 * bd->cap : 64;
  double *v = hb_realloc(bd->V, (size_t)n * cap, sizeof *v, err);
  if (!v) return HB_ERR_MEM;
  bd->V = v;
  double *mv = hb_realloc(bd->MV, (size_t)n * cap, sizeof *mv, err);
  if (!mv) return HB_ERR_MEM;
  bd->MV = mv;
  double *c = hb_calloc((size_t)cap * (bd->snap_cap ? bd->snap_cap : 1), sizeof *c, err);
  if (!c) return HB_ERR_MEM;
  for (int i = 0; i < bd->nv; i++)
    memcpy(c + (size_t)i * bd->snap_cap, bd->coef + (size_t)i * bd->snap_cap,
           (size_t)bd->snap_cap * sizeof *c);
  free(bd->coef);
  bd->coef = c;
  bd->cap = cap;
  return HB_OK;
}

/* Adds snapshot x (destroyed): its coordinates on V by modified Gram-Schmidt in the M inner
 * product (twice), and its remainder as a new basis vector unless it is dependent. */
static int add_snapshot(builder *bd, double *x, double *mx, hb_error *err) {
  const fem_rom_spec *s = bd->s;
  hb_int n = s->n;
  int k = bd->nsnap++;
  sym_matvec(n, s->colptr, s->rowidx, s->m_val, x, mx);
  double norm0 = sqrt(fmax(dot(n, x, mx), 0));
  for (int pass = 0; pass < 2; pass++)
    for (int j = 0; j < bd->nv; j++) {
      double a = dot(n, bd->MV + (size_t)j * n, x);
      bd->coef[(size_t)j * bd->snap_cap + k] += a;
      double *vj = bd->V + (size_t)j * n, *mvj = bd->MV + (size_t)j * n;
      for (hb_int i = 0; i < n; i++) x[i] -= a * vj[i], mx[i] -= a * mvj[i];
    }
  double norm = sqrt(fmax(dot(n, x, mx), 0));
  if (!(norm > 1e-10 * norm0) || bd->nv >= s->max_dim) return HB_OK;
  HB_CALL(grow_basis(bd, err));
  int j = bd->nv++;
  for (hb_int i = 0; i < n; i++)
    bd->V[(size_t)j * n + i] = x[i] / norm, bd->MV[(size_t)j * n + i] = mx[i] / norm;
  bd->coef[(size_t)j * bd->snap_cap + k] = norm;
  return HB_OK;
}

/* Real shifts (1/s) of the rational Krylov space: the steady response and time scales of an
 * hour, ten minutes, two minutes and half a minute. */
static const double SHIFTS[] = {0, 1.0 / 1800, 1.0 / 300, 1.0 / 60, 1.0 / 15};
#define MAX_SHIFTS ((int)(sizeof SHIFTS / sizeof *SHIFTS))

/* The steady fields K(theta^p)^-1 B u^p of the training points (u_train), each less its
 * M-mean (the uniform field is the basis's first vector; the rises remain): n x ns. w:
 * scratch, n. */
static int train_fields(builder *bd, double *xs, double *w, hb_error *err) {
  const fem_rom_spec *s = bd->s;
  hb_int n = s->n;
  for (hb_int i = 0; i < n; i++) w[i] = 1;
  double *one = xs; /* M 1 in the first column until it is overwritten */
  sym_matvec(n, s->colptr, s->rowidx, s->m_val, w, one);
  double mass = 0;
  for (hb_int i = 0; i < n; i++) mass += one[i];
  for (int p = 0; p < s->ns; p++) {
    HB_CALL(factor_at(bd, s->theta_train + (size_t)p * s->nk, 0, err));
    double *x = xs + (size_t)p * n;
    memset(x, 0, (size_t)n * sizeof *x);
    for (int j = 0; j < s->nb; j++) {
      double u = s->u_train[(size_t)p * s->nb + j];
      if (u != 0)
        for (hb_int i = 0; i < n; i++) x[i] += u * s->b[j][i];
    }
    HB_CALL(solve_cols(bd, x, 1, err));
    sym_matvec(n, s->colptr, s->rowidx, s->m_val, x, w);
    double mean = 0;
    for (hb_int i = 0; i < n; i++) mean += w[i];
    mean /= mass;
    for (hb_int i = 0; i < n; i++) x[i] -= mean;
  }
  return HB_OK;
}

/* x <- (K(theta^t) - K(theta^p)) x_p: what training point p's steady field puts out of
 * balance under point t's coefficients (a: scratch, nnz). */
static void coeff_jump(const fem_rom_spec *s, int t, int p, const double *xp, double *a,
                       double *x) {
  hb_int nnz = s->colptr[s->n];
  memset(a, 0, (size_t)nnz * sizeof *a);
  for (int i = 0; i < s->nk; i++) {
    double d = s->theta_train[(size_t)t * s->nk + i] - s->theta_train[(size_t)p * s->nk + i];
    if (d != 0) term_axpy(s, i, d, a);
  }
  sym_matvec(s->n, s->colptr, s->rowidx, a, xp, x);
}

/* The uniform field, then (K(theta^s) + sigma M)^-1 B at every training point and shift;
 * with u_train, also the state moments (K(theta^t) + sigma M)^-1 (K(theta^t) - K(theta^p))
 * x_p for every other training point p: how p's steady field relaxes when the coefficients
 * jump to t's (a stop from speed), directions no input moment spans. */
static int krylov(builder *bd, hb_error *err) {
  const fem_rom_spec *s = bd->s;
  hb_int n = s->n;
  int nb = s->nb, npair = s->u_train ? s->ns - 1 : 0;
  bd->snap_cap = 1 + (int)s->n_extra + s->ns * s->moments * (nb + npair);
  double *X = hb_calloc((size_t)n * nb, sizeof *X, err), *x = hb_calloc((size_t)n, sizeof *x, err),
         *mx = hb_calloc((size_t)n, sizeof *mx, err);
  double *xs = npair ? hb_calloc((size_t)n * s->ns, sizeof *xs, err) : NULL;
  double *a = npair ? hb_calloc((size_t)s->colptr[n], sizeof *a, err) : NULL;
  double *jump = npair ? hb_calloc((size_t)n * npair, sizeof *jump, err) : NULL; /* t's, by p */
  int rc = X && x && mx && (!npair || (xs && a && jump)) ? HB_OK : HB_ERR_MEM;
  if (rc == HB_OK && npair) rc = train_fields(bd, xs, x, err);
  if (rc == HB_OK) rc = grow_basis(bd, err);
  for (hb_int i = 0; i < n && rc == HB_OK; i++) x[i] = 1;
  if (rc == HB_OK) rc = add_snapshot(bd, x, mx, err);
  for (long e = 0; e < s->n_extra && rc == HB_OK; e++) {
    memcpy(x, s->extra + (size_t)e * n, (size_t)n * sizeof *x);
    rc = add_snapshot(bd, x, mx, err);
  }
  for (int t = 0; t < s->ns && rc == HB_OK; t++) {
    for (int p = 0, q = 0; p < s->ns && npair; p++) /* the same at every shift */
      if (p != t) coeff_jump(s, t, p, xs + (size_t)p * n, a, jump + (size_t)q++ * n);
    for (int m = 0; m < s->moments && rc == HB_OK; m++) {
      rc = factor_at(bd, s->theta_train + (size_t)t * s->nk, SHIFTS[m], err);
      for (int j = 0; j < nb && rc == HB_OK; j++)
        for (hb_int i = 0; i < n; i++) X[(size_t)j * n + i] = s->b[j][i] * s->u_ref[j];
      if (rc == HB_OK) rc = solve_cols(bd, X, nb, err);
      for (int j = 0; j < nb && rc == HB_OK; j++) {
        memcpy(x, X + (size_t)j * n, (size_t)n * sizeof *x);
        rc = add_snapshot(bd, x, mx, err);
      }
      for (int q = 0; q < npair && rc == HB_OK; q++) {
        memcpy(x, jump + (size_t)q * n, (size_t)n * sizeof *x);
        rc = solve_cols(bd, x, 1, err);
        if (rc == HB_OK) rc = add_snapshot(bd, x, mx, err);
      }
    }
  }
  free(X), free(x), free(mx), free(xs), free(a), free(jump);
  return rc;
}

/* POD: the left singular vectors of the snapshot coordinates (the uniform field kept first)
 * rotate V into directions ordered by how much of the snapshots they carry. */
static int pod(builder *bd, hb_error *err) {
  int q = bd->nv - 1, ns = bd->nsnap - 1;
  if (q <= 1) return HB_OK;
  int rows = ns > q ? ns : q;
  gsl_matrix *A = gsl_matrix_calloc((size_t)rows, (size_t)q), *W = gsl_matrix_alloc((size_t)q, (size_t)q);
  gsl_vector *S = gsl_vector_alloc((size_t)q), *work = gsl_vector_alloc((size_t)q);
  hb_int n = bd->s->n;
  double *Vn = hb_calloc((size_t)n * q, sizeof *Vn, err);
  int rc = A && W && S && work && Vn ? HB_OK : HB_ERR_MEM;
  if (rc == HB_OK) {
    for (int i = 0; i < q; i++) /* A = coef' without the uniform row and snapshot */
      for (int k = 0; k < ns; k++)
        gsl_matrix_set(A, (size_t)k, (size_t)i, bd->coef[(size_t)(i + 1) * bd->snap_cap + k + 1]);
    if (gsl_linalg_SV_decomp(A, W, S, work))
      rc = hb_fail(err, HB_ERR_NUMERIC, "fem_rom: SVD of the snapshots failed");
  }
  if (rc == HB_OK) { /* V_new = V W, and M V likewise */
    for (int pass = 0; pass < 2; pass++) {
      double *src = pass ? bd->MV : bd->V;
      cblas_dgemm(CblasColMajor, CblasNoTrans, CblasTrans, (int)n, q, q, 1, src + n, (int)n,
                  W->data, (int)W->tda, 0, Vn, (int)n);
      memcpy(src + n, Vn, (size_t)n * q * sizeof *Vn);
    }
  }
  gsl_matrix_free(A), gsl_matrix_free(W), gsl_vector_free(S), gsl_vector_free(work);
  free(Vn);
  return rc;
}

/* out = V' K_t V for a sparse term, over the rows it touches only: X (r x nr) the basis at
 * those rows, Y = (K_t X')' there, out = X Y'. loc: n entries of -1 (left so). */
static int project_sparse(const fem_rom_spec *s, const hb_int *colof, const double *V, int r,
                          int t, hb_int *loc, double *out, hb_error *err) {
  hb_int n = s->n, len = s->k_len[t], nr = 0;
  const hb_int *pos = s->k_pos[t];
  hb_int *rows = hb_calloc((size_t)(2 * len + 1), sizeof *rows, err);
  for (hb_int q = 0; rows && q < len; q++) {
    hb_int ij[2] = {s->rowidx[pos[q]], colof[pos[q]]};
    for (int e = 0; e < 2; e++)
      if (loc[ij[e]] < 0) loc[ij[e]] = nr, rows[nr++] = ij[e];
  }
  double *X = rows ? hb_calloc((size_t)r * (nr + 1), sizeof *X, err) : NULL;
  double *Y = X ? hb_calloc((size_t)r * (nr + 1), sizeof *Y, err) : NULL;
  if (Y) {
    for (hb_int a = 0; a < nr; a++)
      for (int k = 0; k < r; k++) X[(size_t)a * r + k] = V[(size_t)k * n + rows[a]];
    for (hb_int q = 0; q < len; q++) {
      hb_int a = loc[s->rowidx[pos[q]]], b = loc[colof[pos[q]]];
      double v = s->k_val[t][q], *ya = Y + (size_t)a * r, *yb = Y + (size_t)b * r;
      const double *xa = X + (size_t)a * r, *xb = X + (size_t)b * r;
      for (int k = 0; k < r; k++) ya[k] += v * xb[k];
      if (a != b)
        for (int k = 0; k < r; k++) yb[k] += v * xa[k];
    }
    cblas_dgemm(CblasColMajor, CblasNoTrans, CblasTrans, r, r, (int)nr, 1, X, r, Y, r, 0, out, r);
  }
  for (hb_int a = 0; rows && a < nr; a++) loc[rows[a]] = -1;
  int rc = Y ? HB_OK : HB_ERR_MEM;
  free(rows), free(X), free(Y);
  return rc;
}

/* Reduced matrices of the whole candidate basis. */
static int project(builder *bd, fem_rom *m, hb_error *err) {
  const fem_rom_spec *s = bd->s;
  hb_int n = s->n;
  int r = m->r;
  double *AV = hb_calloc((size_t)n * r, sizeof *AV, err);
  hb_int *colof = hb_calloc((size_t)s->colptr[n] + 1, sizeof *colof, err);
  hb_int *loc = hb_calloc((size_t)n, sizeof *loc, err);
  if (!AV || !colof || !loc) {
    free(AV), free(colof), free(loc);
    return HB_ERR_MEM;
  }
  for (hb_int j = 0; j < n; j++) {
    loc[j] = -1;
    for (hb_int p = s->colptr[j]; p < s->colptr[j + 1]; p++) colof[p] = j;
  }
  for (int t = -1; t < s->nk; t++) {
    double *out = t < 0 ? m->k0 : m->k + (size_t)t * r * r; /* symmetric: row = column major */
    if (t >= 0 && is_sparse(s, t)) {
      int rc = project_sparse(s, colof, bd->V, r, t, loc, out, err);
      if (rc != HB_OK) {
        free(AV), free(colof), free(loc);
        return rc;
      }
    } else {
      const double *val = t < 0 ? s->k0_val : s->k_val[t];
      for (int j = 0; j < r; j++)
        sym_matvec(n, s->colptr, s->rowidx, val, bd->V + (size_t)j * n, AV + (size_t)j * n);
      cblas_dgemm(CblasColMajor, CblasTrans, CblasNoTrans, r, r, (int)n, 1, bd->V, (int)n, AV,
                  (int)n, 0, out, r);
    }
    for (int i = 0; i < r; i++) /* symmetrise the rounding */
      for (int j = 0; j < i; j++) {
        double a = 0.5 * (out[(size_t)i * r + j] + out[(size_t)j * r + i]);
        out[(size_t)i * r + j] = out[(size_t)j * r + i] = a;
      }
  }
  free(AV), free(colof), free(loc);
  for (int i = 0; i < r; i++) {
    const double *v = bd->V + (size_t)i * n, *mv = bd->MV + (size_t)i * n;
    for (int j = 0; j < s->nb; j++) m->b[(size_t)i * s->nb + j] = dot(n, v, s->b[j]);
    for (int k = 0; k < s->nc; k++) m->c[(size_t)k * r + i] = dot(n, s->c[k], v);
    double e = 0;
    for (hb_int a = 0; a < n; a++) e += mv[a];
    m->e[i] = e;
  }
  for (int k = 0; k < s->nc; k++) {
    double ce = 0;
    for (hb_int a = 0; a < n; a++) ce += s->c[k][a];
    m->ce[k] = ce;
  }
  return HB_OK;
}

/* Transfer function of the leading r vectors at theta, for frequencies w (rad/s): H (nw x nc
 * x nb complex, as re/im pairs), inputs scaled by u_ref. K_r symmetric: H = C Q diag(1 /
 * (lambda + i w)) Q' B. */
static int transfer(const fem_rom *m, int r, const double *theta, const double *u_ref, int nw,
                    const double *w, double *H, hb_error *err) {
  gsl_matrix *K = gsl_matrix_alloc((size_t)r, (size_t)r), *Q = gsl_matrix_alloc((size_t)r, (size_t)r);
  gsl_vector *lam = gsl_vector_alloc((size_t)r);
  gsl_eigen_symmv_workspace *ws = gsl_eigen_symmv_alloc((size_t)r);
  double *cq = hb_calloc((size_t)m->nc * r, sizeof *cq, err), *qb = hb_calloc((size_t)r * m->nb, sizeof *qb, err);
  int rc = K && Q && lam && ws && cq && qb ? HB_OK : HB_ERR_MEM;
  if (rc == HB_OK) {
    reduced_k(m, r, theta, K->data);
    if (gsl_eigen_symmv(K, lam, Q, ws)) rc = hb_fail(err, HB_ERR_NUMERIC, "fem_rom: eigen failed");
  }
  if (rc == HB_OK) {
    for (int k = 0; k < m->nc; k++)
      for (int a = 0; a < r; a++) {
        double sum = 0;
        for (int i = 0; i < r; i++) sum += m->c[(size_t)k * m->r + i] * gsl_matrix_get(Q, i, a);
        cq[(size_t)k * r + a] = sum;
      }
    for (int a = 0; a < r; a++)
      for (int j = 0; j < m->nb; j++) {
        double sum = 0;
        for (int i = 0; i < r; i++) sum += gsl_matrix_get(Q, i, a) * m->b[(size_t)i * m->nb + j];
        qb[(size_t)a * m->nb + j] = sum * u_ref[j];
      }
    for (int f = 0; f < nw; f++)
      for (int k = 0; k < m->nc; k++)
        for (int j = 0; j < m->nb; j++) {
          double re = 0, im = 0;
          for (int a = 0; a < r; a++) {
            double l = gsl_vector_get(lam, a), d = l * l + w[f] * w[f],
                   g = cq[(size_t)k * r + a] * qb[(size_t)a * m->nb + j];
            re += g * l / d, im -= g * w[f] / d;
          }
          double *h = H + 2 * (((size_t)f * m->nc + k) * m->nb + j);
          h[0] = re, h[1] = im;
        }
  }
  gsl_matrix_free(K), gsl_matrix_free(Q), gsl_vector_free(lam);
  if (ws) gsl_eigen_symmv_free(ws);
  free(cq), free(qb);
  return rc;
}

#define N_FREQ 4
static const double FREQ_RAD_S[N_FREQ] = {0, 2 * HB_PI / 14400, 2 * HB_PI / 1800, 2 * HB_PI / 300};

static const double *point_theta(const fem_rom_spec *s, int p) {
  return p < s->ns ? s->theta_train + (size_t)p * s->nk : s->theta_check + (size_t)(p - s->ns) * s->nk;
}

/* The estimate at size r: max |H_r - H_full| over the points, frequencies, outputs, inputs,
 * and per output into est_out (nc, may be NULL); Hf holds H_full at every point (sz values
 * each, ordered frequency, output, input). */
static int estimate(const fem_rom *m, const fem_rom_spec *s, int r, const double *Hf, size_t sz,
                    double *est, double *est_out, hb_error *err) {
  double *Hr = hb_calloc(sz, sizeof *Hr, err);
  int rc = Hr ? HB_OK : HB_ERR_MEM;
  *est = 0;
  if (est_out) memset(est_out, 0, (size_t)m->nc * sizeof *est_out);
  for (int p = 0; p < s->ns + s->nv && rc == HB_OK; p++) {
    rc = transfer(m, r, point_theta(s, p), s->u_ref, N_FREQ, FREQ_RAD_S, Hr, err);
    const double *hf = Hf + (size_t)p * sz;
    for (size_t i = 0; rc == HB_OK && i < sz; i += 2) {
      double d = hypot(Hr[i] - hf[i], Hr[i + 1] - hf[i + 1]);
      *est = fmax(*est, d);
      if (est_out) {
        size_t k = (i / 2 / (size_t)m->nb) % (size_t)m->nc;
        est_out[k] = fmax(est_out[k], d);
      }
    }
  }
  free(Hr);
  return rc;
}

/* Sizes of the output curve: 1, 2, ..., growing by ~1/8, then dim. */
static int output_sizes(int dim, int *dims) {
  int n = 0;
  for (int r = 1; r < dim; r += 1 + r / 8) {
    if (dims) dims[n] = r;
    n++;
  }
  if (dims) dims[n] = dim;
  return n + 1;
}

/* The estimate per output at the output curve's sizes up to dim (m the candidate set). */
static int output_curve(fem_rom *m, const fem_rom_spec *s, int dim, const double *Hf, size_t sz,
                        hb_error *err) {
  int n = output_sizes(dim, NULL);
  free(m->oc_dim), free(m->oc_err);
  m->n_oc = n;
  m->oc_dim = hb_calloc((size_t)n, sizeof *m->oc_dim, err);
  m->oc_err = hb_calloc((size_t)n * m->nc, sizeof *m->oc_err, err);
  if (!m->oc_dim || !m->oc_err) return HB_ERR_MEM;
  output_sizes(dim, m->oc_dim);
  int rc = HB_OK;
  double e;
  for (int i = 0; i < n && rc == HB_OK; i++)
    rc = estimate(m, s, m->oc_dim[i], Hf, sz, &e, m->oc_err + (size_t)i * m->nc, err);
  return rc;
}

/* Smallest r with estimate <= tol: the curve at sizes growing by ~1.3x, then bisection. The
 * full candidate set's transfer functions are computed once. */
static int choose_dim(fem_rom *m, const fem_rom_spec *s, hb_error *err) {
  fem_rom_info *in = &m->info;
  size_t sz = (size_t)N_FREQ * m->nc * m->nb * 2;
  int np = s->ns + s->nv;
  double *Hf = hb_calloc(sz * np, sizeof *Hf, err);
  if (!Hf) return HB_ERR_MEM;
  int rc = HB_OK;
  for (int p = 0; p < np && rc == HB_OK; p++)
    rc = transfer(m, m->r, point_theta(s, p), s->u_ref, N_FREQ, FREQ_RAD_S, Hf + (size_t)p * sz, err);
  int lo = 1, hi = m->r;
  double e, e_hi = 0; /* the full set against itself */
  in->n_curve = 0;
  for (int r = 2; rc == HB_OK && r < m->r && in->n_curve < FEM_ROM_MAX_CURVE - 8; r = r + 1 + r / 3) {
    rc = estimate(m, s, r, Hf, sz, &e, NULL, err);
    if (rc < 0) break;
    in->curve_dim[in->n_curve] = r, in->curve_err[in->n_curve++] = e;
    if (e <= s->tol_k) {
      hi = r, e_hi = e;
      break;
    }
    lo = r;
  }
  while (rc == HB_OK && hi - lo > 1) {
    int mid = (lo + hi) / 2;
    rc = estimate(m, s, mid, Hf, sz, &e, NULL, err);
    if (rc == HB_OK && e <= s->tol_k) hi = mid, e_hi = e;
    else lo = mid;
  }
  in->dim = hi, in->est_err = e_hi;
  if (rc == HB_OK) rc = output_curve(m, s, hi, Hf, sz, err);
  free(Hf);
  return rc;
}

static void sub_copy(const fem_rom *src, int r, fem_rom *dst) {
  int R = src->r;
  for (int t = -1; t < src->nk; t++) {
    const double *a = t < 0 ? src->k0 : src->k + (size_t)t * R * R;
    double *b = t < 0 ? dst->k0 : dst->k + (size_t)t * r * r;
    for (int i = 0; i < r; i++) memcpy(b + (size_t)i * r, a + (size_t)i * R, r * sizeof *b);
  }
  memcpy(dst->b, src->b, (size_t)r * src->nb * sizeof *dst->b);
  for (int k = 0; k < src->nc; k++)
    memcpy(dst->c + (size_t)k * r, src->c + (size_t)k * R, r * sizeof *dst->c);
  memcpy(dst->e, src->e, r * sizeof *dst->e);
  memcpy(dst->ce, src->ce, src->nc * sizeof *dst->ce);
  /* the factored terms' leading rows: the leading blocks' factored form */
  for (int t = 0; t < src->nk; t++) {
    size_t k = (size_t)(src->off[t + 1] - src->off[t]);
    memcpy(dst->u + (size_t)r * src->off[t], src->u + (size_t)R * src->off[t],
           (size_t)r * k * sizeof *dst->u);
  }
  memcpy(dst->s, src->s, (size_t)src->off[src->nk] * sizeof *dst->s);
  memcpy(dst->oc_dim, src->oc_dim, (size_t)dst->n_oc * sizeof *dst->oc_dim);
  memcpy(dst->oc_err, src->oc_err, (size_t)dst->n_oc * src->nc * sizeof *dst->oc_err);
  dst->info = src->info;
}

int fem_rom_truncated(const fem_rom *rom, int r, fem_rom **out, hb_error *err) {
  *out = NULL;
  if (r < 1 || r > rom->r)
    return hb_fail(err, HB_ERR_VALUE, "fem_rom_truncated: size %d not in [1, %d]", r, rom->r);
  fem_rom *m = rom_alloc(r, rom->nk, rom->nb, rom->nc, err);
  if (!m) return HB_ERR_MEM;
  memcpy(m->off, rom->off, ((size_t)rom->nk + 1) * sizeof *m->off);
  int n_oc = 0;
  while (n_oc < rom->n_oc && rom->oc_dim[n_oc] <= r) n_oc++;
  if (alloc_extra(m, n_oc, err) < 0) {
    fem_rom_destroy(&m);
    return HB_ERR_MEM;
  }
  sub_copy(rom, r, m);
  m->info.dim = r;
  *out = m;
  return HB_OK;
}

/* Each term's eigendecomposition, the pairs with |lambda| > TERMS_RTOL max |lambda| kept
 * (ordered by |lambda|, decreasing). */
static int factor_terms(fem_rom *m, hb_error *err) {
  int r = m->r;
  gsl_matrix *A = gsl_matrix_alloc((size_t)r, (size_t)r),
             *Q = gsl_matrix_alloc((size_t)r, (size_t)r);
  gsl_vector *lam = gsl_vector_alloc((size_t)r);
  gsl_eigen_symmv_workspace *ws = gsl_eigen_symmv_alloc((size_t)r);
  int rc = A && Q && lam && ws ? HB_OK : hb_fail(err, HB_ERR_MEM, "fem_rom: out of memory");
  double worst = 0;
  m->off[0] = 0;
  for (int t = 0; t < m->nk && rc == HB_OK; t++) {
    memcpy(A->data, m->k + (size_t)t * r * r, (size_t)r * r * sizeof *A->data);
    if (gsl_eigen_symmv(A, lam, Q, ws)) {
      rc = hb_fail(err, HB_ERR_NUMERIC, "fem_rom: eigendecomposition of term %d failed", t);
      break;
    }
    gsl_eigen_symmv_sort(lam, Q, GSL_EIGEN_SORT_ABS_DESC);
    double top = fabs(gsl_vector_get(lam, 0));
    int k = 0;
    while (k < r && fabs(gsl_vector_get(lam, (size_t)k)) > TERMS_RTOL * top) k++;
    if (k < r && top > 0) worst = fmax(worst, fabs(gsl_vector_get(lam, (size_t)k)) / top);
    int o = m->off[t];
    double *u = hb_realloc(m->u, (size_t)r * (o + k ? o + k : 1), sizeof *u, err);
    if (u) m->u = u;
    double *sv = u ? hb_realloc(m->s, (size_t)(o + k ? o + k : 1), sizeof *sv, err) : NULL;
    if (!sv) {
      rc = HB_ERR_MEM;
      break;
    }
    m->s = sv;
    for (int i = 0; i < r; i++)
      for (int j = 0; j < k; j++) m->u[(size_t)r * o + (size_t)i * k + j] = gsl_matrix_get(Q, i, j);
    for (int j = 0; j < k; j++) m->s[o + j] = gsl_vector_get(lam, (size_t)j);
    m->off[t + 1] = o + k;
  }
  m->info.terms_rank = m->off[m->nk];
  m->info.terms_rtol = TERMS_RTOL, m->info.terms_err = worst;
  gsl_matrix_free(A), gsl_matrix_free(Q), gsl_vector_free(lam);
  if (ws) gsl_eigen_symmv_free(ws);
  return rc;
}

/* ---- a sub-space of the basis: POD of trajectories ------------------------------------- */

/* In the model's coordinates (M-orthonormal: the Euclidean norm of y is the M-norm of the
 * field) the first vector is the uniform field e/|e|, the others the eigenvectors of the
 * snapshots' Gram matrix with e projected out, by decreasing eigenvalue. */
int fem_rom_pod_basis(const fem_rom *rom, long n_snap, const double *snap, double *v, double *sv,
                      hb_error *err) {
  int r = rom->r;
  if (n_snap < 1) return hb_fail(err, HB_ERR_VALUE, "fem_rom_pod_basis: no snapshots");
  double en = sqrt(dot(r, rom->e, rom->e));
  if (!(en > 0)) return hb_fail(err, HB_ERR_VALUE, "fem_rom_pod_basis: no uniform field");
  gsl_matrix *G = gsl_matrix_calloc((size_t)r, (size_t)r), *Q = gsl_matrix_alloc((size_t)r, (size_t)r);
  gsl_vector *lam = gsl_vector_alloc((size_t)r);
  gsl_eigen_symmv_workspace *ws = gsl_eigen_symmv_alloc((size_t)r);
  double *y = hb_calloc((size_t)r, sizeof *y, err);
  int rc = G && Q && lam && ws && y ? HB_OK : hb_fail(err, HB_ERR_MEM, "fem_rom_pod_basis: out of memory");
  double along = 0;
  for (long k = 0; rc == HB_OK && k < n_snap; k++) {
    const double *x = snap + (size_t)k * r;
    double a = dot(r, x, rom->e) / (en * en);
    for (int i = 0; i < r; i++) y[i] = x[i] - a * rom->e[i];
    along += a * a * en * en;
    cblas_dsyr(CblasRowMajor, CblasLower, r, 1, y, 1, G->data, r);
  }
  if (rc == HB_OK) {
    for (int i = 0; i < r; i++)
      for (int j = i + 1; j < r; j++) gsl_matrix_set(G, i, j, gsl_matrix_get(G, j, i));
    if (gsl_eigen_symmv(G, lam, Q, ws))
      rc = hb_fail(err, HB_ERR_NUMERIC, "fem_rom_pod_basis: eigendecomposition failed");
  }
  if (rc == HB_OK) {
    gsl_eigen_symmv_sort(lam, Q, GSL_EIGEN_SORT_VAL_DESC);
    for (int i = 0; i < r; i++) v[i] = rom->e[i] / en;
    sv[0] = sqrt(along);
    /* e's own direction is the Gram's null vector, last: the first r - 1 others, kept
     * orthogonal to e against rounding */
    for (int j = 1; j < r; j++) {
      double *vj = v + (size_t)j * r;
      for (int i = 0; i < r; i++) vj[i] = gsl_matrix_get(Q, i, j - 1);
      double a = dot(r, vj, v);
      for (int i = 0; i < r; i++) vj[i] -= a * v[i];
      double nv = sqrt(dot(r, vj, vj));
      for (int i = 0; i < r; i++) vj[i] /= nv > 0 ? nv : 1;
      sv[j] = sqrt(fmax(gsl_vector_get(lam, (size_t)j - 1), 0));
    }
  }
  gsl_matrix_free(G), gsl_matrix_free(Q), gsl_vector_free(lam);
  if (ws) gsl_eigen_symmv_free(ws);
  free(y);
  return rc;
}

/* W' A W of an r x r row-major A (symmetric), W r x q column-major, into q x q row-major. */
static int congruence(int r, int q, const double *a, const double *w, double *out, hb_error *err) {
  double *t = hb_calloc((size_t)r * q, sizeof *t, err);
  if (!t) return HB_ERR_MEM;
  /* T = A W (column-major r x q: A symmetric, so row- and column-major agree) */
  cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, r, q, r, 1, a, r, w, r, 0, t, r);
  cblas_dgemm(CblasColMajor, CblasTrans, CblasNoTrans, q, q, r, 1, w, r, t, r, 0, out, q);
  for (int i = 0; i < q; i++) /* exactly symmetric */
    for (int j = i + 1; j < q; j++) out[(size_t)i * q + j] = out[(size_t)j * q + i] =
        0.5 * (out[(size_t)i * q + j] + out[(size_t)j * q + i]);
  free(t);
  return HB_OK;
}

int fem_rom_project(const fem_rom *rom, const double *v, int q, fem_rom **out, hb_error *err) {
  *out = NULL;
  int r = rom->r;
  if (q < 1 || q > r)
    return hb_fail(err, HB_ERR_VALUE, "fem_rom_project: size %d not in [1, %d]", q, r);
  fem_rom *m = rom_alloc(q, rom->nk, rom->nb, rom->nc, err);
  if (!m) return HB_ERR_MEM;
  int rc = congruence(r, q, rom->k0, v, m->k0, err);
  for (int t = 0; rc == HB_OK && t < rom->nk; t++)
    rc = congruence(r, q, rom->k + (size_t)t * r * r, v, m->k + (size_t)t * q * q, err);
  if (rc == HB_OK) {
    /* B' = W' B (q x nb), C' = C W (nc x q), e' = W' e */
    /* (the vectors as rows: W' is q x r row-major) */
    cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, q, rom->nb, r, 1, v, r, rom->b, rom->nb,
                0, m->b, rom->nb);
    for (int j = 0; j < q; j++) {
      const double *wj = v + (size_t)j * r;
      for (int k = 0; k < rom->nc; k++) m->c[(size_t)k * q + j] = dot(r, rom->c + (size_t)k * r, wj);
      m->e[j] = dot(r, rom->e, wj);
    }
    memcpy(m->ce, rom->ce, (size_t)rom->nc * sizeof *m->ce);
    m->info = rom->info;
    m->info.dim = q, m->info.n_curve = 0;
    rc = factor_terms(m, err);
  }
  if (rc < 0) {
    fem_rom_destroy(&m);
    return rc;
  }
  *out = m;
  return HB_OK;
}

/* Exact steady outputs at the check points (full solves) against the ROM's. */
static int steady_check(builder *bd, const fem_rom *m, double *worst, hb_error *err) {
  const fem_rom_spec *s = bd->s;
  hb_int n = s->n;
  double *X = hb_calloc((size_t)n * s->nb, sizeof *X, err), *z = hb_calloc((size_t)s->nc, sizeof *z, err),
         *u = hb_calloc((size_t)s->nb, sizeof *u, err);
  int rc = X && z && u ? HB_OK : HB_ERR_MEM;
  *worst = 0;
  for (int p = 0; p < s->nv && rc == HB_OK; p++) {
    const double *th = s->theta_check + (size_t)p * s->nk;
    rc = factor_at(bd, th, 0, err);
    for (int j = 0; j < s->nb && rc == HB_OK; j++)
      for (hb_int i = 0; i < n; i++) X[(size_t)j * n + i] = s->b[j][i] * s->u_ref[j];
    if (rc == HB_OK) rc = solve_cols(bd, X, s->nb, err);
    for (int j = 0; j < s->nb && rc == HB_OK; j++) {
      memset(u, 0, (size_t)s->nb * sizeof *u);
      u[j] = s->u_ref[j];
      rc = fem_rom_steady(m, th, u, z, err);
      for (int k = 0; k < s->nc && rc == HB_OK; k++)
        *worst = fmax(*worst, fabs(z[k] - dot(n, s->c[k], X + (size_t)j * n)));
    }
  }
  free(X), free(z), free(u);
  return rc;
}

int fem_rom_build(const fem_rom_spec *spec, fem_rom **rom, hb_error *err) {
  double t0 = hb_time_s();
  *rom = NULL;
  HB_CALL(check_spec(spec, err));
  fem_rom_spec s = *spec;
  if (s.moments <= 0) s.moments = 4;
  if (s.moments > MAX_SHIFTS) s.moments = MAX_SHIFTS;
  if (!(s.tol_k > 0)) s.tol_k = 0.01;
  if (s.max_dim <= 0) s.max_dim = 400;
  builder bd = {.s = &s};
  cholmod_l_start(&bd.cc);
  bd.cc.print = 0;
  bd.A = cholmod_l_allocate_sparse((size_t)s.n, (size_t)s.n, (size_t)s.colptr[s.n], 1, 1, -1,
                                   CHOLMOD_REAL, &bd.cc);
  int rc = bd.A ? HB_OK : hb_fail(err, HB_ERR_MEM, "fem_rom: cannot allocate the matrix");
  fem_rom *full = NULL, *m = NULL;
  if (rc == HB_OK) {
    memcpy(bd.A->p, s.colptr, ((size_t)s.n + 1) * sizeof(hb_int));
    memcpy(bd.A->i, s.rowidx, (size_t)s.colptr[s.n] * sizeof(hb_int));
    rc = krylov(&bd, err);
  }
  double t1 = hb_time_s();
  if (rc == HB_OK) rc = pod(&bd, err);
  if (rc == HB_OK && !(full = rom_alloc(bd.nv, s.nk, s.nb, s.nc, err))) rc = HB_ERR_MEM;
  if (rc == HB_OK) rc = project(&bd, full, err);
  double t2 = hb_time_s();
  if (rc == HB_OK) rc = choose_dim(full, &s, err);
  if (rc == HB_OK) rc = fem_rom_truncated(full, full->info.dim, &m, err);
  if (rc == HB_OK) rc = factor_terms(m, err);
  if (rc == HB_OK) {
    m->info.candidates = bd.nv;
    rc = steady_check(&bd, m, &m->info.steady_err, err);
  }
  if (rc == HB_OK) {
    m->info.t_krylov_s = t1 - t0, m->info.t_project_s = t2 - t1;
    m->info.t_build_s = hb_time_s() - t0;
    *rom = m;
    m = NULL;
  }
  fem_rom_destroy(&full), fem_rom_destroy(&m);
  if (bd.L) cholmod_l_free_factor(&bd.L, &bd.cc);
  if (bd.A) cholmod_l_free_sparse(&bd.A, &bd.cc);
  cholmod_l_finish(&bd.cc);
  free(bd.V), free(bd.MV), free(bd.coef);
  return rc;
}

void fem_rom_get_info(const fem_rom *rom, fem_rom_info *info) { *info = rom->info; }
int fem_rom_dim(const fem_rom *rom) { return rom->r; }
int fem_rom_num_terms(const fem_rom *rom) { return rom->nk; }
int fem_rom_num_inputs(const fem_rom *rom) { return rom->nb; }
int fem_rom_num_outputs(const fem_rom *rom) { return rom->nc; }

void fem_rom_output_curve(const fem_rom *rom, int *n, const int **dims, const double **err) {
  *n = rom->n_oc, *dims = rom->oc_dim, *err = rom->oc_err;
}

int fem_rom_dim_for(const fem_rom *rom, int n_out, const int *out_idx, double tol_k, int *dim,
                    double *est_k, hb_error *err) {
  if (n_out < 1) return hb_fail(err, HB_ERR_VALUE, "fem_rom_dim_for: no outputs");
  for (int j = 0; j < n_out; j++)
    if (out_idx[j] < 0 || out_idx[j] >= rom->nc)
      return hb_fail(err, HB_ERR_VALUE, "fem_rom_dim_for: output %d not in [0, %d)", out_idx[j],
                     rom->nc);
  *dim = rom->r;
  double e = NAN;
  for (int i = 0; i < rom->n_oc; i++) {
    e = 0;
    for (int j = 0; j < n_out; j++) e = fmax(e, rom->oc_err[(size_t)i * rom->nc + out_idx[j]]);
    if (e <= tol_k) {
      *dim = rom->oc_dim[i];
      break;
    }
  }
  if (est_k) *est_k = e;
  return HB_OK;
}

void fem_rom_uniform_outputs(const fem_rom *rom, double temp_k, double *z) {
  for (int k = 0; k < rom->nc; k++) z[k] = rom->ce[k] * temp_k;
}

int fem_rom_steady(const fem_rom *m, const double *theta, const double *u, double *z,
                   hb_error *err) {
  int r = m->r;
  gsl_matrix *K = gsl_matrix_alloc((size_t)r, (size_t)r);
  gsl_vector *y = gsl_vector_alloc((size_t)r);
  if (!K || !y) {
    gsl_matrix_free(K), gsl_vector_free(y);
    return hb_fail(err, HB_ERR_MEM, "fem_rom_steady: out of memory");
  }
  reduced_k(m, r, theta, K->data);
  for (int i = 0; i < r; i++) {
    double s = 0;
    for (int j = 0; j < m->nb; j++) s += m->b[(size_t)i * m->nb + j] * u[j];
    gsl_vector_set(y, i, s);
  }
  int rc = gsl_linalg_cholesky_decomp1(K) || gsl_linalg_cholesky_svx(K, y)
               ? hb_fail(err, HB_ERR_NUMERIC, "fem_rom_steady: K_r(theta) not positive definite")
               : HB_OK;
  for (int k = 0; rc == HB_OK && k < m->nc; k++) {
    double s = 0;
    for (int i = 0; i < r; i++) s += m->c[(size_t)k * r + i] * gsl_vector_get(y, i);
    z[k] = s;
  }
  gsl_matrix_free(K), gsl_vector_free(y);
  return rc;
}

/* ---- file ------------------------------------------------------------------------------- */
/* ROM_MAGIC, key, r nk nb nc (int32), fem_rom_info, K0, K_1..K_nk, B, C, e, c.1, then the
 * factored terms (off: nk + 1 int32, eigenvalues, the r x off[nk] vectors by term) and the
 * output curve (n_oc int32, its sizes int32, n_oc x nc estimates); doubles and ints native. */

static int write_ints(FILE *f, const int *v, int n) {
  for (int i = 0; i < n; i++) {
    int32_t x = v[i];
    if (fwrite(&x, sizeof x, 1, f) != 1) return 0;
  }
  return 1;
}

static int read_ints(FILE *f, int *v, int n) {
  for (int i = 0; i < n; i++) {
    int32_t x;
    if (fread(&x, sizeof x, 1, f) != 1) return 0;
    v[i] = x;
  }
  return 1;
}

/* The factored terms' offsets and the output curve's size (read before their arrays). */
static int extra_header_ok(const fem_rom *m, int n_oc) {
  if (m->off[0] != 0) return 0;
  for (int t = 0; t < m->nk; t++)
    if (m->off[t + 1] < m->off[t] || m->off[t + 1] - m->off[t] > m->r) return 0;
  return n_oc >= 0 && n_oc <= 100000;
}

static int curve_ok(const fem_rom *m) {
  for (int i = 0; i < m->n_oc; i++)
    if (m->oc_dim[i] < 1 || m->oc_dim[i] > m->r || (i > 0 && m->oc_dim[i] <= m->oc_dim[i - 1]))
      return 0;
  return 1;
}

/* After the offsets: the factored terms and the output curve. HB_ERR_PARSE when short. */
static int read_extra(FILE *f, fem_rom *m, hb_error *err) {
  size_t kt = (size_t)m->off[m->nk];
  int n_oc = 0;
  if (alloc_extra(m, 0, err) < 0) return HB_ERR_MEM;
  if (fread(m->s, sizeof(double), kt, f) != kt ||
      fread(m->u, sizeof(double), (size_t)m->r * kt, f) != (size_t)m->r * kt ||
      !read_ints(f, &n_oc, 1) || !extra_header_ok(m, n_oc))
    return HB_ERR_PARSE;
  free(m->oc_dim), free(m->oc_err);
  m->n_oc = n_oc;
  m->oc_dim = hb_calloc((size_t)(n_oc ? n_oc : 1), sizeof *m->oc_dim, err);
  m->oc_err = hb_calloc((size_t)(n_oc ? n_oc : 1) * m->nc, sizeof *m->oc_err, err);
  if (!m->oc_dim || !m->oc_err) return HB_ERR_MEM;
  size_t noc = (size_t)n_oc * m->nc;
  return read_ints(f, m->oc_dim, n_oc) && fread(m->oc_err, sizeof(double), noc, f) == noc &&
                 curve_ok(m)
             ? HB_OK
             : HB_ERR_PARSE;
}

int fem_rom_write(const fem_rom *m, const char *path, uint64_t key, hb_error *err) {
  hb_out o;
  HB_CALL(hb_out_open(&o, path, err));
  int32_t hdr[4] = {m->r, m->nk, m->nb, m->nc};
  size_t rr = (size_t)m->r * m->r, kt = (size_t)m->off[m->nk], noc = (size_t)m->n_oc * m->nc;
  int ok = fwrite(ROM_MAGIC, 8, 1, o.f) == 1 && fwrite(&key, sizeof key, 1, o.f) == 1 &&
           fwrite(hdr, sizeof hdr, 1, o.f) == 1 && fwrite(&m->info, sizeof m->info, 1, o.f) == 1 &&
           fwrite(m->k0, sizeof(double), rr, o.f) == rr &&
           fwrite(m->k, sizeof(double), rr * m->nk, o.f) == rr * m->nk &&
           fwrite(m->b, sizeof(double), (size_t)m->r * m->nb, o.f) == (size_t)m->r * m->nb &&
           fwrite(m->c, sizeof(double), (size_t)m->r * m->nc, o.f) == (size_t)m->r * m->nc &&
           fwrite(m->e, sizeof(double), (size_t)m->r, o.f) == (size_t)m->r &&
           fwrite(m->ce, sizeof(double), (size_t)m->nc, o.f) == (size_t)m->nc &&
           write_ints(o.f, m->off, m->nk + 1) && fwrite(m->s, sizeof(double), kt, o.f) == kt &&
           fwrite(m->u, sizeof(double), (size_t)m->r * kt, o.f) == (size_t)m->r * kt &&
           write_ints(o.f, &m->n_oc, 1) && write_ints(o.f, m->oc_dim, m->n_oc) &&
           fwrite(m->oc_err, sizeof(double), noc, o.f) == noc;
  if (!ok) {
    hb_out_abort(&o);
    return hb_fail(err, HB_ERR_IO, "%s: write failed", path);
  }
  return hb_out_commit(&o, err);
}

int fem_rom_read(const char *path, uint64_t key, fem_rom **rom, hb_error *err) {
  *rom = NULL;
  HB_CALL(hb_check_regular_file(path, err));
  FILE *f = fopen(path, "rb");
  if (!f) return hb_fail(err, HB_ERR_IO, "%s: cannot open", path);
  char magic[8];
  uint64_t k = 0;
  int32_t h[4] = {0, 0, 0, 0};
  int ok = fread(magic, 8, 1, f) == 1 && !memcmp(magic, ROM_MAGIC, 8) &&
           fread(&k, sizeof k, 1, f) == 1 && fread(h, sizeof h, 1, f) == 1 && h[0] > 0 &&
           h[0] <= 100000 && h[1] >= 0 && h[1] < 10000 && h[2] > 0 && h[2] < 10000 && h[3] > 0 &&
           h[3] < 100000;
  if (!ok) {
    fclose(f);
    return hb_fail(err, HB_ERR_PARSE, "%s: not a hotbox reduced-order model", path);
  }
  if (k != key) {
    fclose(f);
    return hb_fail(err, HB_ERR_VALUE, "%s: built for another model (key %016llx, expected "
                   "%016llx)", path, (unsigned long long)k, (unsigned long long)key);
  }
  fem_rom *m = rom_alloc(h[0], h[1], h[2], h[3], err);
  if (!m) {
    fclose(f);
    return HB_ERR_MEM;
  }
  size_t rr = (size_t)m->r * m->r;
  ok = fread(&m->info, sizeof m->info, 1, f) == 1 && fread(m->k0, sizeof(double), rr, f) == rr &&
       fread(m->k, sizeof(double), rr * m->nk, f) == rr * m->nk &&
       fread(m->b, sizeof(double), (size_t)m->r * m->nb, f) == (size_t)m->r * m->nb &&
       fread(m->c, sizeof(double), (size_t)m->r * m->nc, f) == (size_t)m->r * m->nc &&
       fread(m->e, sizeof(double), (size_t)m->r, f) == (size_t)m->r &&
       fread(m->ce, sizeof(double), (size_t)m->nc, f) == (size_t)m->nc &&
       read_ints(f, m->off, m->nk + 1) && extra_header_ok(m, 0);
  int rc = ok ? read_extra(f, m, err) : HB_ERR_PARSE;
  fclose(f);
  if (rc < 0) {
    fem_rom_destroy(&m);
    return rc == HB_ERR_MEM ? rc
                            : hb_fail(err, HB_ERR_PARSE, "%s: truncated reduced-order model", path);
  }
  *rom = m;
  return HB_OK;
}

/* ---- simulation (CVODE) ------------------------------------------------------------------ */

/* K_r(theta) y of the leading r vectors: K_0 and the dense terms stacked, one product for
 * all of them; the factored terms' columns side by side, two products. */
typedef struct rom_op {
  int r, nd, kf;
  int *dterm;        /* nd: the term of each dense block */
  double *stack;     /* (1 + nd) r x r, row-major: K_0, then the dense terms' leading blocks */
  double *p;         /* (1 + nd) r: their products with y */
  int nf;            /* factored terms */
  int *fterm, *foff; /* nf, nf + 1: term and columns of each factored term */
  double *u;         /* r x kf, row-major */
  double *s, *w;     /* kf: eigenvalues; U' y, then theta lambda .* U' y */
} rom_op;

struct fem_rom_sim {
  const fem_rom *m;
  int r; /* basis vectors integrated */
  void *cv;
  SUNContext ctx;
  N_Vector y;
  SUNMatrix J;
  SUNLinearSolver ls;
  double rtol;
  fem_rom_coef_fn coef;
  void *user;
  rom_op op;
  double *theta, *u, *z, *f;
  long coef_calls;
  int started, failed;
  hb_error cb_err;
  char cv_msg[512]; /* CVODE's last error message */
};

static void op_free(rom_op *op) {
  free(op->dterm), free(op->stack), free(op->p), free(op->fterm), free(op->foff);
  free(op->u), free(op->s), free(op->w);
}

static int term_rank(const fem_rom *m, int t) { return m->off[t + 1] - m->off[t]; }

/* Term t factored at size r: when asked, or (auto) when it costs less, 2 r k_t < r^2. */
static int factored_at(const fem_rom *m, int t, int r, int rhs) {
  int k = term_rank(m, t);
  return rhs == FEM_ROM_RHS_FACTORED || (rhs == FEM_ROM_RHS_AUTO && 2 * k < r);
}

static int op_build(const fem_rom *m, int r, int rhs, rom_op *op, hb_error *err) {
  int R = m->r;
  op->r = r;
  for (int t = 0; t < m->nk; t++)
    if (factored_at(m, t, r, rhs))
      op->nf++, op->kf += term_rank(m, t);
    else
      op->nd++;
  op->dterm = hb_calloc((size_t)op->nd + 1, sizeof *op->dterm, err);
  op->stack = hb_calloc(((size_t)op->nd + 1) * r * r, sizeof *op->stack, err);
  op->p = hb_calloc(((size_t)op->nd + 1) * r, sizeof *op->p, err);
  op->fterm = hb_calloc((size_t)op->nf + 1, sizeof *op->fterm, err);
  op->foff = hb_calloc((size_t)op->nf + 1, sizeof *op->foff, err);
  op->u = hb_calloc((size_t)r * (op->kf ? op->kf : 1), sizeof *op->u, err);
  op->s = hb_calloc((size_t)(op->kf ? op->kf : 1), sizeof *op->s, err);
  op->w = hb_calloc((size_t)(op->kf ? op->kf : 1), sizeof *op->w, err);
  if (!op->dterm || !op->stack || !op->p || !op->fterm || !op->foff || !op->u || !op->s || !op->w)
    return HB_ERR_MEM;
  int d = 0, f = 0;
  for (int t = -1; t < m->nk; t++) {
    if (t >= 0 && factored_at(m, t, r, rhs)) {
      int k = term_rank(m, t), o = op->foff[f];
      const double *src = m->u + (size_t)R * m->off[t];
      for (int i = 0; i < r; i++)
        memcpy(op->u + (size_t)i * op->kf + o, src + (size_t)i * k, (size_t)k * sizeof *op->u);
      memcpy(op->s + o, m->s + m->off[t], (size_t)k * sizeof *op->s);
      op->fterm[f] = t, op->foff[++f] = o + k;
      continue;
    }
    const double *src = t < 0 ? m->k0 : m->k + (size_t)t * R * R;
    double *dst = op->stack + (size_t)(t < 0 ? 0 : 1 + d) * r * r;
    for (int i = 0; i < r; i++) memcpy(dst + (size_t)i * r, src + (size_t)i * R, r * sizeof *dst);
    if (t >= 0) op->dterm[d++] = t;
  }
  return HB_OK;
}

/* ky = K_r(theta) y. */
static void op_apply(rom_op *op, const double *theta, const double *y, double *ky) {
  int r = op->r;
  cblas_dgemv(CblasRowMajor, CblasNoTrans, (1 + op->nd) * r, r, 1, op->stack, r, y, 1, 0, op->p, 1);
  memcpy(ky, op->p, (size_t)r * sizeof *ky);
  for (int d = 0; d < op->nd; d++) {
    double th = theta[op->dterm[d]];
    const double *pd = op->p + (size_t)(1 + d) * r;
    if (th != 0)
      for (int i = 0; i < r; i++) ky[i] += th * pd[i];
  }
  if (!op->kf) return;
  cblas_dgemv(CblasRowMajor, CblasTrans, r, op->kf, 1, op->u, op->kf, y, 1, 0, op->w, 1);
  for (int f = 0; f < op->nf; f++) {
    double th = theta[op->fterm[f]];
    for (int j = op->foff[f]; j < op->foff[f + 1]; j++) op->w[j] *= th * op->s[j];
  }
  cblas_dgemv(CblasRowMajor, CblasNoTrans, r, op->kf, 1, op->u, op->kf, op->w, 1, 1, ky, 1);
}

/* Outputs and coefficients at (t, y), and B_r u into f. */
static int eval_at(fem_rom_sim *s, double t, const double *y) {
  const fem_rom *m = s->m;
  int r = s->r;
  cblas_dgemv(CblasRowMajor, CblasNoTrans, m->nc, r, 1, m->c, m->r, y, 1, 0, s->z, 1);
  s->coef_calls++;
  if (s->coef(t, s->z, s->theta, s->u, s->user, &s->cb_err) < 0) return -1;
  for (int i = 0; i < m->nk; i++)
    if (!isfinite(s->theta[i]) || s->theta[i] < 0) {
      hb_fail(&s->cb_err, HB_ERR_NUMERIC, "fem_rom_sim: coefficient %d = %g at t = %.0f s", i,
              s->theta[i], t);
      return -1;
    }
  for (int j = 0; j < m->nb; j++)
    if (!isfinite(s->u[j])) {
      hb_fail(&s->cb_err, HB_ERR_NUMERIC, "fem_rom_sim: input %d = %g at t = %.0f s", j, s->u[j], t);
      return -1;
    }
  cblas_dgemv(CblasRowMajor, CblasNoTrans, r, m->nb, 1, m->b, m->nb, s->u, 1, 0, s->f, 1);
  return 0;
}

/* y' = -K_r(theta(t, z)) y + B_r u(t, z), z = C_r y. */
static int rom_rhs(sunrealtype t, N_Vector yv, N_Vector ydot, void *user) {
  fem_rom_sim *s = user;
  int r = s->r;
  const double *y = N_VGetArrayPointer(yv);
  double *d = N_VGetArrayPointer(ydot);
  if (eval_at(s, t, y) < 0) {
    s->failed = 1;
    return -1; /* unrecoverable: CVODE stops, the message is in cb_err */
  }
  op_apply(&s->op, s->theta, y, d);
  for (int i = 0; i < r; i++) d[i] = s->f[i] - d[i];
  return 0;
}

/* ---- the Newton matrix and its Cholesky SUNLinearSolver --------------------------------------
 * A custom SUNMatrix: n x n column-major, with the operations CVODE's matrix-based interface
 * uses at a setup (copy of the saved J, A = c A + I) as single passes (SUNDIALS' dense matrix
 * does them element by element: at r = 316 they cost as much as the factorisation). CVODE
 * hands setup A = I - gamma J, refilled from its saved J at every setup, so the factor
 * overwrites it, as SUNDIALS' own dense LU does. */

typedef struct rom_mat {
  int n;
  double *a;
} rom_mat;

static double *mat_data(SUNMatrix A) {
  return SUNMatGetID(A) == SUNMATRIX_DENSE ? SUNDenseMatrix_Data(A) : ((rom_mat *)A->content)->a;
}
static int mat_n(SUNMatrix A) {
  return SUNMatGetID(A) == SUNMATRIX_DENSE ? (int)SUNDenseMatrix_Rows(A)
                                           : ((rom_mat *)A->content)->n;
}
static SUNMatrix_ID mat_id(SUNMatrix A) {
  (void)A;
  return SUNMATRIX_CUSTOM;
}
static void mat_destroy(SUNMatrix A) {
  if (!A) return;
  rom_mat *c = A->content;
  if (c) free(c->a), free(c);
  A->content = NULL;
  SUNMatFreeEmpty(A);
}
static int mat_zero(SUNMatrix A) {
  rom_mat *c = A->content;
  memset(c->a, 0, (size_t)c->n * c->n * sizeof *c->a);
  return 0;
}
static int mat_copy(SUNMatrix A, SUNMatrix B) {
  const rom_mat *a = A->content;
  rom_mat *b = B->content;
  memcpy(b->a, a->a, (size_t)a->n * a->n * sizeof *a->a);
  return 0;
}
static int mat_scale_add_i(sunrealtype cst, SUNMatrix A) {
  rom_mat *c = A->content;
  size_t nn = (size_t)c->n * c->n;
  for (size_t i = 0; i < nn; i++) c->a[i] *= cst;
  for (int j = 0; j < c->n; j++) c->a[(size_t)j * c->n + j] += 1;
  return 0;
}

static SUNMatrix mat_create(int n, SUNContext ctx);
static SUNMatrix mat_clone(SUNMatrix A) {
  return mat_create(((rom_mat *)A->content)->n, A->sunctx);
}

static SUNMatrix mat_create(int n, SUNContext ctx) {
  SUNMatrix A = SUNMatNewEmpty(ctx);
  if (!A) return NULL;
  rom_mat *c = calloc(1, sizeof *c);
  if (c) c->n = n, c->a = calloc((size_t)n * n, sizeof *c->a);
  A->content = c;
  A->ops->getid = mat_id;
  A->ops->clone = mat_clone;
  A->ops->destroy = mat_destroy;
  A->ops->zero = mat_zero;
  A->ops->copy = mat_copy;
  A->ops->scaleaddi = mat_scale_add_i;
  if (!c || !c->a) {
    mat_destroy(A);
    return NULL;
  }
  return A;
}

static SUNLinearSolver_Type chol_type(SUNLinearSolver S) {
  (void)S;
  return SUNLINEARSOLVER_DIRECT;
}
static SUNLinearSolver_ID chol_id(SUNLinearSolver S) {
  (void)S;
  return SUNLINEARSOLVER_CUSTOM;
}

/* Not positive definite is recoverable (CVODE retries with a smaller step). */
static int chol_setup(SUNLinearSolver S, SUNMatrix A) {
  (void)S;
  int n = mat_n(A), info = 0;
  dpotrf_("L", &n, mat_data(A), &n, &info, 1);
  return info > 0 ? SUNLS_LUFACT_FAIL : info < 0 ? SUNLS_PACKAGE_FAIL_UNREC : SUNLS_SUCCESS;
}

static int chol_solve(SUNLinearSolver S, SUNMatrix A, N_Vector x, N_Vector b, sunrealtype tol) {
  (void)S, (void)tol;
  int n = mat_n(A);
  const double *l = mat_data(A);
  double *xd = N_VGetArrayPointer(x);
  N_VScale(1, b, x);
  /* dpotrs for one right-hand side: L L' x = b (OpenBLAS's dpotrs packs as for a block) */
  cblas_dtrsv(CblasColMajor, CblasLower, CblasNoTrans, CblasNonUnit, n, l, n, xd, 1);
  cblas_dtrsv(CblasColMajor, CblasLower, CblasTrans, CblasNonUnit, n, l, n, xd, 1);
  return SUNLS_SUCCESS;
}

static int chol_free(SUNLinearSolver S) {
  SUNLinSolFreeEmpty(S);
  return 0;
}

static SUNLinearSolver chol_create(SUNContext ctx) {
  SUNLinearSolver S = SUNLinSolNewEmpty(ctx);
  if (!S) return NULL;
  S->ops->gettype = chol_type;
  S->ops->getid = chol_id;
  S->ops->setup = chol_setup;
  S->ops->solve = chol_solve;
  S->ops->free = chol_free;
  return S;
}

/* -K_r(theta) at the last right-hand side's coefficients (CVODE evaluates the right-hand side
 * at the predicted state just before; the coefficients' own dependence on y dropped: a
 * modified Newton iteration). */
static int rom_jac(sunrealtype t, N_Vector y, N_Vector fy, SUNMatrix J, void *user,
                   N_Vector t1, N_Vector t2, N_Vector t3) {
  (void)t, (void)y, (void)fy, (void)t1, (void)t2, (void)t3;
  const fem_rom_sim *s = user;
  int r = s->r;
  double *jd = mat_data(J); /* column-major; K symmetric */
  reduced_k(s->m, r, s->theta, jd);
  for (size_t i = 0; i < (size_t)r * r; i++) jd[i] = -jd[i];
  return 0;
}

/* ---- the simulation ------------------------------------------------------------------------ */

/* OpenBLAS on one thread until blas_restore (fem.h); the count before, 0 if not OpenBLAS. */
static int blas_one_thread(void) {
  if (!openblas_get_num_threads || !openblas_set_num_threads) return 0;
  int n = openblas_get_num_threads();
  if (n > 1) openblas_set_num_threads(1);
  return n;
}
static void blas_restore(int n) {
  if (n > 1) openblas_set_num_threads(n);
}

int fem_blas_threads(int n) {
  if (!openblas_get_num_threads || !openblas_set_num_threads || n < 1) return 0;
  int before = openblas_get_num_threads();
  openblas_set_num_threads(n);
  return before;
}

static void cv_messages(int code, const char *module, const char *function, char *msg, void *user) {
  fem_rom_sim *s = user;
  if (code < 0)
    snprintf(s->cv_msg, sizeof s->cv_msg, "%s (%s, %s, flag %d)", msg, module, function, code);
}

void fem_rom_sim_destroy(fem_rom_sim **sim) {
  if (!sim || !*sim) return;
  fem_rom_sim *s = *sim;
  if (s->cv) CVodeFree(&s->cv);
  if (s->ls) SUNLinSolFree(s->ls);
  if (s->J) SUNMatDestroy(s->J);
  if (s->y) N_VDestroy(s->y);
  if (s->ctx) SUNContext_Free(&s->ctx);
  op_free(&s->op);
  free(s->theta), free(s->u), free(s->z), free(s->f);
  free(s);
  *sim = NULL;
}

int fem_rom_sim_create(const fem_rom *m, const fem_rom_sim_opts *opts, fem_rom_coef_fn coef,
                       void *user, fem_rom_sim **sim, hb_error *err) {
  *sim = NULL;
  fem_rom_sim_opts o = opts ? *opts : (fem_rom_sim_opts){0};
  if (o.dim < 0 || o.dim > m->r)
    return hb_fail(err, HB_ERR_VALUE, "fem_rom_sim: dimension %d not in [0, %d]", o.dim, m->r);
  if (o.rhs < FEM_ROM_RHS_AUTO || o.rhs > FEM_ROM_RHS_FACTORED || o.linsol < FEM_ROM_LS_CHOLESKY ||
      o.linsol > FEM_ROM_LS_DENSE_LU)
    return hb_fail(err, HB_ERR_VALUE,
                   "fem_rom_sim: right-hand side %d or linear solver %d "
                   "unknown",
                   o.rhs, o.linsol);
  fem_rom_sim *s = hb_calloc(1, sizeof *s, err);
  if (!s) return HB_ERR_MEM;
  int r = o.dim ? o.dim : m->r;
  s->m = m, s->r = r, s->rtol = o.rtol > 0 ? o.rtol : 1e-6, s->coef = coef, s->user = user;
  s->theta = hb_calloc((size_t)(m->nk ? m->nk : 1), sizeof(double), err);
  s->u = hb_calloc((size_t)m->nb, sizeof(double), err);
  s->z = hb_calloc((size_t)m->nc, sizeof(double), err);
  s->f = hb_calloc((size_t)r, sizeof(double), err);
  if (!s->theta || !s->u || !s->z || !s->f || op_build(m, r, o.rhs, &s->op, err) < 0) {
    fem_rom_sim_destroy(&s);
    return HB_ERR_MEM;
  }
  int lu = o.linsol == FEM_ROM_LS_DENSE_LU;
  int ok = SUNContext_Create(NULL, &s->ctx) == 0 && (s->y = N_VNew_Serial(r, s->ctx)) &&
           (s->J = lu ? SUNDenseMatrix(r, r, s->ctx) : mat_create(r, s->ctx)) &&
           (s->ls = lu ? SUNLinSol_Dense(s->y, s->J, s->ctx) : chol_create(s->ctx)) &&
           (s->cv = CVodeCreate(CV_BDF, s->ctx)) &&
           CVodeSetErrHandlerFn(s->cv, cv_messages, s) == 0;
  if (!ok) {
    fem_rom_sim_destroy(&s);
    return hb_fail(err, HB_ERR_MEM, "fem_rom_sim: cannot create the CVODE solver");
  }
  *sim = s;
  return HB_OK;
}

static int callback_error(fem_rom_sim *s, hb_error *err) {
  if (err) *err = s->cb_err;
  return s->cb_err.code < 0 ? s->cb_err.code : HB_ERR_NUMERIC;
}

static int sim_start(fem_rom_sim *s, double t0, double temp0_k, hb_error *err) {
  const fem_rom *m = s->m;
  double *y = N_VGetArrayPointer(s->y), ymax = 0;
  for (int i = 0; i < s->r; i++) y[i] = m->e[i] * temp0_k, ymax = fmax(ymax, fabs(y[i]));
  s->failed = 0;
  memset(&s->cb_err, 0, sizeof s->cb_err);
  if (eval_at(s, t0, y) < 0) return callback_error(s, err);
  /* y in M-orthonormal coordinates: |y| ~ sqrt(total capacity) x T */
  double atol = s->rtol * (ymax > 1 ? ymax : 1) * 1e-2;
  int bad = s->started ? CVodeReInit(s->cv, t0, s->y)
                       : (CVodeInit(s->cv, rom_rhs, t0, s->y) || CVodeSetUserData(s->cv, s) ||
                          CVodeSetLinearSolver(s->cv, s->ls, s->J) ||
                          CVodeSetJacFn(s->cv, rom_jac) || CVodeSetMaxNumSteps(s->cv, 200000));
  if (!bad) bad = CVodeSStolerances(s->cv, s->rtol, atol);
  if (bad) return hb_fail(err, HB_ERR_LIB, "fem_rom_sim: CVODE initialisation failed");
  s->started = 1;
  s->coef_calls = 0;
  return HB_OK;
}

int fem_rom_sim_start(fem_rom_sim *s, double t0, double temp0_k, hb_error *err) {
  int nt = blas_one_thread();
  int rc = sim_start(s, t0, temp0_k, err);
  blas_restore(nt);
  return rc;
}

int fem_rom_sim_stop_at(fem_rom_sim *s, double t_s, hb_error *err) {
  if (CVodeSetStopTime(s->cv, t_s))
    return hb_fail(err, HB_ERR_VALUE, "fem_rom_sim: stop time %.0f s behind the integration: %s",
                   t_s, s->cv_msg);
  return HB_OK;
}

int fem_rom_sim_advance(fem_rom_sim *s, double t1, hb_error *err) {
  double tret = 0;
  int nt = blas_one_thread(), flag;
  /* CVODE returns a stop time reached at an earlier tout at the next call, with no step */
  do flag = CVode(s->cv, t1, s->y, &tret, CV_NORMAL);
  while (flag == CV_TSTOP_RETURN && tret < t1 && !s->failed);
  blas_restore(nt);

  if (s->failed) return callback_error(s, err);
  if (flag < 0)
    return hb_fail(err, HB_ERR_NUMERIC, "fem_rom_sim: CVODE failed at t = %.0f s (flag %d): %s",
                   tret, flag, s->cv_msg);
  return HB_OK;
}

void fem_rom_sim_outputs(const fem_rom_sim *s, double *z) {
  const fem_rom *m = s->m;
  int nt = blas_one_thread();
  cblas_dgemv(CblasRowMajor, CblasNoTrans, m->nc, s->r, 1, m->c, m->r, N_VGetArrayPointer(s->y), 1,
              0, z, 1);
  blas_restore(nt);
}

void fem_rom_sim_state(const fem_rom_sim *s, double *y) {
  memcpy(y, N_VGetArrayPointer(s->y), (size_t)s->r * sizeof *y);
}

int fem_rom_sim_dim(const fem_rom_sim *s) { return s->r; }

void fem_rom_sim_get_stats(const fem_rom_sim *s, fem_rom_sim_stats *st) {
  long v = 0;
  memset(st, 0, sizeof *st);
  if (CVodeGetNumSteps(s->cv, &v) == 0) st->steps = v;
  if (CVodeGetNumRhsEvals(s->cv, &v) == 0) st->rhs = v;
  if (CVodeGetNumJacEvals(s->cv, &v) == 0) st->jacobians = v;
  if (CVodeGetNumLinSolvSetups(s->cv, &v) == 0) st->setups = v;
  if (CVodeGetNumErrTestFails(s->cv, &v) == 0) st->err_test_fails = v;
  if (CVodeGetNumNonlinSolvConvFails(s->cv, &v) == 0) st->conv_fails = v;
  st->coef_calls = s->coef_calls;
  st->dim = s->r;
  st->dense_terms = s->op.nd, st->factored_terms = s->op.nf, st->factored_rank = s->op.kf;
}
