/* dyn_track — the slab track under both rails (dyn_track_impl.h): parameters, modal
 * rails on discrete fasteners over slab masses.
 *
 * Families (REFERENCE §5), per rail s = 0, 1, each simply supported on [0, L] with unit
 * modal masses: f = 0 vertical bending, mass per length mu = m_r, lambda_k = (EI_y/m_r)
 * (k pi/L)^4; f = 1 lateral bending, mu = m_r, (EI_z/m_r)(k pi/L)^4; f = 2 torsion,
 * mu = rho I0, (GK/rho I0)(k pi/L)^2. Mode shapes Z_k(x) = c_f sin(k pi x/L), c_f =
 * sqrt(2/(mu_f L)), k = 1..N_f. Rail displacement at x: w_f(x) = sum_k Z_k(x) q_fk (z down,
 * y right, phi about +x). Fastener i at x_i = (i + 1/2) s, s = L/n, with stiffness k_f and
 * damping c_f of its family: F_fi = k_f w_f(x_i) + c_f w_f'(x_i) (- k_v z_si - c_v z_si' for
 * the vertical one, whose other end is the slab mass z_si on CA mortar); lateral and
 * torsional fasteners hold against the slab taken rigid. Modal equations:
 *   q_fk'' + lambda_fk q_fk = -sum_i F_fi Z_fk(x_i) + sum_p L_fp Z_fk(x_p),
 *   m_s z_si'' = F_0i - k_ca z_si - c_ca z_si',
 * L_fp the point loads (fz, fy, mx) at the contact points.
 *
 * Aliasing: with u_i = pi (i + 1/2)/n, sin(k u_i) = s_k sin(r u_i) for k = 2n p + m,
 * s_k = (-1)^p, r = m (m <= n) or 2n - m (m > n); zero for m = 0 (dyn_model.c had it). So
 * w_f(x_i) = c_f (S U)_i with S_ir = sin(r u_i) (r = 1..n) and the folded U_r = sum_{k -> r}
 * s_k q_k (runs of n modes: forward, then backward; fold_raw), and sum_i F_i Z_k(x_i) =
 * c_f s_k (S^T F)_r(k).
 * DST identity: FFTW's unnormalised RODFT01 (DST-III) is Y_i = (-1)^i X_{n-1}
 * + 2 sum_{j<n-1} X_j sin(pi (j+1)(i+1/2)/n) and RODFT10 (DST-II) is Y_r = 2 sum_i X_i
 * sin(pi (i+1/2)(r+1)/n); since S_i,n = (-1)^i, S U = DST-III(X) with X_j = U_j/2 (j < n-1),
 * X_{n-1} = U_{n-1}, and S^T F = DST-II(F)/2.
 * Orthogonality: S^T S = D = diag(d_r), d_r = n/2 (r < n), d_n = n (DST-II rows), so the
 * fastener products need no transform in the time loop at all: the lateral and torsional
 * modal fastener force is -c^2 s_k d_r (k U + c U')_r(k), and the slab is stored in the
 * orthonormal basis T = S D^-1/2 of the fasteners, z_s = T eta (eta: the state's slab
 * coordinates, same mass m_s each, since T^T T = I), where the vertical fastener force is
 * F = S Psi, Psi_r = c (k U + c U')_r - (k eta_r + c eta_r')/sqrt(d_r): rail modal force
 * -c s_k d_r Psi_r(k), slab force sqrt(d_r) Psi_r - k_ca eta_r - c_ca eta_r'. Each step is
 * O(N) (tests/bench/bench_dyn_track.c: dense n^2 products, FFTW DSTs and this compared).
 * The DSTs (batched FFTW plans, FFTW_ESTIMATE) serve the static solve and
 * dyn_track_slab_displacement.
 *
 * Static solve (once per run): per family, with b = Phi_p^T L the modal loads, Lambda
 * diagonal and Phi the fastener table, (Lambda + k_e Phi^T Phi) q = b is solved on the n
 * fastener forces instead of the N modes (Woodbury): F = k_e Phi q satisfies
 * (C + I/k_e) F = Phi Lambda^-1 b, C = Phi Lambda^-1 Phi^T = c^2 S D' S^T, D'_r =
 * sum_{k->r} 1/lambda_k, then q = Lambda^-1 (b - Phi^T F): an n x n dense Cholesky shared by
 * both rails, then iterative refinement (k_e: the vertical fastener and CA mortar in series;
 * the slab z_s = k_v w / (k_v + k_ca)).
 * Sources: docs/references.md. */
#include <fftw3.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "dynamics/dyn_track_impl.h"

#define NFAM 3  /* vertical, lateral, torsion */
#define NSIDE 2 /* left, right rail */
#define NBATCH (NFAM * NSIDE)
#define MAXP DYN_TRACK_MAX_POINTS

struct dyn_track {
  dyn_track_params p;
  double length_m;
  int n;                /* fasteners per rail */
  int nm[NFAM], nmax;   /* modes per family, their maximum */
  int off[NSIDE][NFAM]; /* first modal coordinate of (side, family) in the state */
  int off_slab[NSIDE];  /* first slab coordinate of a side */
  int ndof;
  double c[NFAM];            /* sqrt(2 / (mu_f L)) */
  double kf[NFAM], cf[NFAM]; /* fastener stiffness and damping of each family */
  double *lambda[NFAM];      /* nm[f]: modal stiffness omega_k^2 */
  int *alias;                /* nmax: r(k) - 1, or -1 (node at every fastener) */
  double *alias_sign;        /* nmax: s_k */
  double *d, *sd, *isd;      /* n: d_r of S^T S = D, sqrt(d_r), 1/sqrt(d_r) */
  double *buf_a, *buf_b;     /* NBATCH x n, fftw_malloc'ed; batch b = side * NFAM + family */
  fftw_plan dst3, dst2;      /* buf_a -> buf_b (S), buf_b -> buf_a (2 S^T) */
  int np[NSIDE];             /* contact points set on each side */
  int perm[NSIDE][MAXP];     /* point j of side s -> the caller's index */
  int col[NSIDE][MAXP];      /* point j of side s -> its column (distinct x) */
  int ncol, ldc, ldk;        /* columns, padded to 4; nmax padded to 4 */
  double *snk, *snc;         /* sin((k + 1) pi x_c / L), k-major (nmax x ldc) and
                                column-major (MAXP x ldk); see "contact points" */
};

/* ---- parameters -------------------------------------------------------------------- */

void dyn_track_params_default(dyn_track_params *t) {
  memset(t, 0, sizeof *t);
#define SET_DEFAULT(name, def, lo, hi, doc) t->name = def;
  DYN_TRACK_PARAMS(SET_DEFAULT)
#undef SET_DEFAULT
}

int dyn_track_params_check(const dyn_track_params *t, hb_error *err) {
#define CHECK_RANGE(name, def, lo, hi, doc)                                                  \
  if (!(isfinite(t->name) && t->name >= (lo) && t->name <= (hi)))                            \
    return hb_fail(err, HB_ERR_VALUE, "track.%s = %g must be in [%g, %g]", #name, t->name, \
                   (double)(lo), (double)(hi));
  DYN_TRACK_PARAMS(CHECK_RANGE)
#undef CHECK_RANGE
  return HB_OK;
}

/* Whole vectors of 4. */
static int padded(int np) { return (np + 3) & ~3; }

/* ---- create / destroy -------------------------------------------------------------- */

void dyn_track_destroy(dyn_track **tp) {
  if (!tp || !*tp) return;
  dyn_track *t = *tp;
  if (t->dst3) fftw_destroy_plan(t->dst3);
  if (t->dst2) fftw_destroy_plan(t->dst2);
  fftw_free(t->buf_a), fftw_free(t->buf_b);
  for (int f = 0; f < NFAM; f++) free(t->lambda[f]);
  free(t->alias), free(t->alias_sign), free(t->snk), free(t->snc);
  free(t->d), free(t->sd), free(t->isd);
  free(t);
  *tp = NULL;
}

/* Mode counts and the state layout: per side the three families, then the slabs. */
static void layout(dyn_track *t, double need_m) {
  const dyn_track_params *p = &t->p;
  t->n = (int)ceil(need_m / p->fastener_spacing_m - 1e-9);
  if (t->n < 4) t->n = 4;
  t->length_m = t->n * p->fastener_spacing_m;
  t->nmax = 0;
  for (int f = 0; f < NFAM; f++) {
    t->nm[f] = (int)ceil(p->modes_per_spacing * t->n - 1e-9);
    if (t->nm[f] > t->nmax) t->nmax = t->nm[f];
  }
  int o = 0;
  for (int s = 0; s < NSIDE; s++)
    for (int f = 0; f < NFAM; f++) t->off[s][f] = o, o += t->nm[f];
  for (int s = 0; s < NSIDE; s++) t->off_slab[s] = o, o += t->n;
  t->ndof = o;
}

static void family_constants(dyn_track *t) {
  const dyn_track_params *p = &t->p;
  double mu[NFAM] = {p->rail_mass_kg_m, p->rail_mass_kg_m, p->rail_polar_inertia_kg_m};
  double stiff[NFAM] = {p->rail_ei_n_m2, p->rail_ei_lateral_n_m2, p->rail_gk_n_m2};
  t->kf[0] = p->fastener_k_n_m, t->cf[0] = p->fastener_c_n_s_m;
  t->kf[1] = p->fastener_lateral_k_n_m, t->cf[1] = p->fastener_lateral_c_n_s_m;
  t->kf[2] = p->fastener_torsion_k_n_m_rad, t->cf[2] = p->fastener_torsion_c_n_m_s_rad;
  for (int f = 0; f < NFAM; f++) {
    t->c[f] = sqrt(2 / (mu[f] * t->length_m));
    for (int k = 0; k < t->nm[f]; k++) {
      double kn = (k + 1) * HB_PI / t->length_m, kn2 = kn * kn;
      /* REFERENCE §5: bending (k pi/L)^4, torsion (k pi/L)^2 */
      t->lambda[f][k] = stiff[f] / mu[f] * (f == 2 ? kn2 : kn2 * kn2);
    }
  }
  for (int k = 0; k < t->nmax; k++) { /* aliasing (file opening) */
    int n = t->n, m = (k + 1) % (2 * n), per = (k + 1) / (2 * n);
    t->alias[k] = m == 0 ? -1 : (m <= n ? m : 2 * n - m) - 1;
    t->alias_sign[k] = per % 2 ? -1 : 1;
  }
  for (int r = 0; r < t->n; r++) {
    t->d[r] = r < t->n - 1 ? 0.5 * t->n : t->n; /* S^T S (file opening) */
    t->sd[r] = sqrt(t->d[r]);
    t->isd[r] = 1 / t->sd[r];
  }
}

static int make_plans(dyn_track *t, hb_error *err) {
  int n = t->n;
  fftw_r2r_kind k3 = FFTW_RODFT01, k2 = FFTW_RODFT10;
  t->dst3 = fftw_plan_many_r2r(1, &n, NBATCH, t->buf_a, NULL, 1, n, t->buf_b, NULL, 1, n, &k3,
                               FFTW_ESTIMATE);
  t->dst2 = fftw_plan_many_r2r(1, &n, NBATCH, t->buf_b, NULL, 1, n, t->buf_a, NULL, 1, n, &k2,
                               FFTW_ESTIMATE);
  if (!t->dst3 || !t->dst2)
    return hb_fail(err, HB_ERR_LIB, "track: FFTW could not plan DSTs of size %d", n);
  return HB_OK;
}

int dyn_track_create(const dyn_track_params *p, double need_m, dyn_track **out, hb_error *err) {
  *out = NULL;
  HB_CALL(dyn_track_params_check(p, err));
  if (!(isfinite(need_m) && need_m > 0))
    return hb_fail(err, HB_ERR_VALUE, "track: length needed = %g m must be > 0", need_m);
  if (need_m / p->fastener_spacing_m > 1e6)
    return hb_fail(err, HB_ERR_VALUE, "track: %g m is more than 1e6 fastener bays", need_m);
  dyn_track *t = hb_calloc(1, sizeof *t, err);
  if (!t) return HB_ERR_MEM;
  t->p = *p;
  layout(t, need_m);
  size_t nb = (size_t)NBATCH * (size_t)t->n;
  int ok = 1;
  for (int f = 0; f < NFAM; f++)
    ok = ok && (t->lambda[f] = hb_calloc((size_t)t->nm[f], sizeof(double), err));
  ok = ok && (t->alias = hb_calloc((size_t)t->nmax, sizeof(int), err));
  ok = ok && (t->alias_sign = hb_calloc((size_t)t->nmax, sizeof(double), err));
  t->ldk = padded(t->nmax);
  ok = ok && (t->snk = hb_calloc((size_t)MAXP * t->nmax, sizeof(double), err));
  ok = ok && (t->snc = hb_calloc((size_t)MAXP * t->ldk, sizeof(double), err));
  ok = ok && (t->d = hb_calloc((size_t)t->n, sizeof(double), err));
  ok = ok && (t->sd = hb_calloc((size_t)t->n, sizeof(double), err));
  ok = ok && (t->isd = hb_calloc((size_t)t->n, sizeof(double), err));
  ok = ok && (t->buf_a = fftw_malloc(nb * sizeof(double)));
  ok = ok && (t->buf_b = fftw_malloc(nb * sizeof(double)));
  int rc = ok ? HB_OK : hb_fail(err, HB_ERR_MEM, "track: out of memory (%d fasteners)", t->n);
  if (rc == HB_OK) {
    memset(t->buf_a, 0, nb * sizeof(double)), memset(t->buf_b, 0, nb * sizeof(double));
    family_constants(t);
    rc = make_plans(t, err);
  }
  if (rc < 0) {
    dyn_track_destroy(&t);
    return rc;
  }
  *out = t;
  return HB_OK;
}

void dyn_track_get_sizes(const dyn_track *t, dyn_track_sizes *s) {
  s->length_m = t->length_m;
  s->n_fast = t->n;
  s->n_modes_v = t->nm[0], s->n_modes_l = t->nm[1], s->n_modes_t = t->nm[2];
  s->ndof = t->ndof;
}

void dyn_track_inverse_mass(const dyn_track *t, double *minv) {
  int nq = t->off_slab[0];
  for (int i = 0; i < nq; i++) minv[i] = 1;
  for (int i = nq; i < t->ndof; i++) minv[i] = 1 / t->p.slab_mass_kg;
}

/* ---- contact points ----------------------------------------------------------------
 * The contact points are grouped into columns of distinct x (the left and right wheel of a
 * wheelset share one), ncol of them padded to whole vectors of 4 (padding columns hold
 * zeros, u = 0): the mode shapes sin(k pi x/L) are evaluated once per column and shared by
 * both rails and all three families. Two copies: k-major snk[k ldc + col] for the point
 * values (4 columns per vector, the modal amplitude broadcast) and column-major
 * snc[col ldk + k] for the point loads (vectorised over the modes). */

/* 4 doubles as one vector (GCC/Clang vector extension; unaligned loads and stores through
 * memcpy): keeps the recurrences and accumulators below in registers. */
typedef double v4d __attribute__((vector_size(32)));

/* sin(k u_c), k = 1..nmax, for the columns at u_c = pi x_c / L, 4 columns per vector, by
 * the recurrence sin((k+4)u) = 2 cos(4u) sin(ku) - sin((k-4)u) in four interleaved chains
 * (k = 1, 2, 3, 4 mod 4: independent, so their latencies overlap), started from
 * e^{iku}, k = 1..4, by complex multiplication. */
HB_HOT_CLONES static void sines(dyn_track *t, const double *u) {
  double *snk = t->snk, *snc = t->snc;
  int nc = t->ldc, ldk = t->ldk, nmax = t->nmax;
  for (int c0 = 0; c0 < nc; c0 += 4) {
    v4d c1, s1, sk[5], ck = {1, 1, 1, 1};
    for (int j = 0; j < 4; j++) {
      int in = c0 + j < t->ncol;
      c1[j] = in ? cos(u[c0 + j]) : 1, s1[j] = in ? sin(u[c0 + j]) : 0;
    }
    sk[0] = (v4d){0, 0, 0, 0};
    for (int k = 1; k <= 4; k++) { /* e^{iku} = e^{i(k-1)u} e^{iu} */
      v4d cn = ck * c1 - sk[k - 1] * s1;
      sk[k] = sk[k - 1] * c1 + ck * s1, ck = cn;
    }
    v4d c4x2 = 2 * ck, cur[4], prev[4]; /* chain m holds k = m + 1 + 4 i */
    for (int m = 0; m < 4; m++) cur[m] = sk[m + 1], prev[m] = -sk[3 - m];
    double *r0 = snc + (size_t)c0 * ldk, *r1 = r0 + ldk, *r2 = r1 + ldk, *r3 = r2 + ldk;
    for (int k0 = 0; k0 < nmax; k0 += 4)
      for (int m = 0; m < 4; m++) {
        int k = k0 + m;
        if (k < nmax) {
          memcpy(snk + (size_t)k * nc + c0, &cur[m], sizeof cur[m]);
          r0[k] = cur[m][0], r1[k] = cur[m][1], r2[k] = cur[m][2], r3[k] = cur[m][3];
        }
        v4d nx = c4x2 * cur[m] - prev[m];
        prev[m] = cur[m], cur[m] = nx;
      }
  }
}

void dyn_track_set_points(dyn_track *t, int n, const double *x_m, const int *side) {
  int np = n < 0 ? 0 : n > MAXP ? MAXP : n;
  double u[MAXP], xc[MAXP];
  t->np[0] = t->np[1] = 0;
  t->ncol = 0;
  for (int p = 0; p < np; p++) {
    int s = side[p] ? 1 : 0, j = t->np[s]++, c = 0;
    while (c < t->ncol && xc[c] != x_m[p]) c++;
    if (c == t->ncol) xc[c] = x_m[p], u[c] = HB_PI * x_m[p] / t->length_m, t->ncol++;
    t->perm[s][j] = p, t->col[s][j] = c;
  }
  t->ldc = padded(t->ncol);
  sines(t, u);
}

/* w_b[c] = sum_k sin(k u_c) x_b[k] (x = q, qd) for the six (side, family) batches b and the
 * 4 columns from c0, one pass over the modes they share, then each batch's own tail. */
HB_HOT_CLONES static void column_values(const dyn_track *t, int c0, const double *q,
                                        const double *qd, double a[NBATCH][4],
                                        double v[NBATCH][4]) {
  const double *x[NBATCH], *xd[NBATCH], *snk = t->snk + c0;
  int nm[NBATCH], nmin = t->nmax, nc = t->ldc;
  v4d acc[NBATCH], accd[NBATCH];
  for (int b = 0; b < NBATCH; b++) {
    int o = t->off[b / NFAM][b % NFAM];
    x[b] = q + o, xd[b] = qd ? qd + o : q + o, nm[b] = t->nm[b % NFAM];
    if (nm[b] < nmin) nmin = nm[b];
    acc[b] = accd[b] = (v4d){0, 0, 0, 0};
  }
  for (int k = 0; k < nmin; k++) {
    v4d sk;
    memcpy(&sk, snk + (size_t)k * nc, sizeof sk);
    for (int b = 0; b < NBATCH; b++) acc[b] += sk * x[b][k], accd[b] += sk * xd[b][k];
  }
  for (int b = 0; b < NBATCH; b++) {
    for (int k = nmin; k < nm[b]; k++) {
      v4d sk;
      memcpy(&sk, snk + (size_t)k * nc, sizeof sk);
      acc[b] += sk * x[b][k], accd[b] += sk * xd[b][k];
    }
    memcpy(a[b], &acc[b], sizeof acc[b]), memcpy(v[b], &accd[b], sizeof accd[b]);
  }
}

void dyn_track_point_state(const dyn_track *t, const double *q, const double *qd, double *z,
                           double *y, double *phi, double *zd, double *yd, double *phid) {
  double *w[NFAM] = {z, y, phi}, *wd[NFAM] = {zd, yd, phid};
  for (int c0 = 0; c0 < t->ldc; c0 += 4) {
    double a[NBATCH][4], v[NBATCH][4];
    column_values(t, c0, q, qd, a, v);
    for (int s = 0; s < NSIDE; s++)
      for (int j = 0; j < t->np[s]; j++) {
        int c = t->col[s][j] - c0, p = t->perm[s][j];
        if (c < 0 || c >= 4) continue;
        for (int f = 0; f < NFAM; f++) {
          int b = s * NFAM + f;
          if (w[f]) w[f][p] = t->c[f] * a[b][c];
          if (wd[f]) wd[f][p] = qd ? t->c[f] * v[b][c] : 0;
        }
      }
  }
}

/* lc[c] = c_f sum of the loads ld of side s's points in column c (ld may be NULL: 0). */
static void column_loads(const dyn_track *t, int s, int fam, const double *ld, double lc[MAXP]) {
  memset(lc, 0, MAXP * sizeof *lc);
  for (int j = 0; ld && j < t->np[s]; j++) lc[t->col[s][j]] += t->c[fam] * ld[t->perm[s][j]];
}

/* g[k] += sum_c lc[c] sin(k u_c), k < nm, for the columns from c0 on, 4 at a time
 * (vectorised over the modes). */
static void add_column_loads(const dyn_track *t, int c0, int nm, const double *lc, double *g) {
  int ldk = t->ldk;
  for (; c0 < t->ldc; c0 += 4) {
    const double *s0 = t->snc + (size_t)c0 * ldk, *s1 = s0 + ldk, *s2 = s1 + ldk, *s3 = s2 + ldk;
    double l0 = lc[c0], l1 = lc[c0 + 1], l2 = lc[c0 + 2], l3 = lc[c0 + 3];
    for (int k = 0; k < nm; k++) g[k] += (l0 * s0[k] + l1 * s1[k]) + (l2 * s2[k] + l3 * s3[k]);
  }
}

/* f += sum_p L_p Z_fk(x_p) for the points of each side (REFERENCE §5). */
static void point_loads(const dyn_track *t, const double *fz, const double *fy, const double *mx,
                        double *f) {
  const double *ld[NFAM] = {fz, fy, mx};
  for (int s = 0; s < NSIDE; s++)
    for (int fam = 0; fam < NFAM; fam++) {
      if (!t->np[s] || !ld[fam]) continue;
      double lc[MAXP];
      column_loads(t, s, fam, ld[fam], lc);
      add_column_loads(t, 0, t->nm[fam], lc, f + t->off[s][fam]);
    }
}

/* ---- fastener products ------------------------------------------------------------- */

/* u = the folded wq q + wd qd of family f (file opening; qd may be NULL): modes in runs of
 * n, run b: r = j (b even) or n - 2 - j (b odd; its last mode, k = 2n(p+1), has a node at
 * every fastener), sign (-1)^(b/2). */
static void fold_raw(const dyn_track *t, int f, const double *q, double wq, const double *qd,
                     double wd, double *u) {
  int n = t->n, nm = t->nm[f];
  memset(u, 0, (size_t)n * sizeof *u);
  for (int b = 0, k0 = 0; k0 < nm; b++, k0 += n) {
    int len = nm - k0 < n ? nm - k0 : n;
    double a = (b / 2) % 2 ? -wq : wq, c = (b / 2) % 2 ? -wd : wd;
    const double *qb = q + k0, *vb = qd ? qd + k0 : NULL;
    if (b % 2 == 0) {
      if (vb)
        for (int j = 0; j < len; j++) u[j] += a * qb[j] + c * vb[j];
      else
        for (int j = 0; j < len; j++) u[j] += a * qb[j];
    } else {
      if (len > n - 1) len = n - 1;
      if (vb)
        for (int j = 0; j < len; j++) u[n - 2 - j] += a * qb[j] + c * vb[j];
      else
        for (int j = 0; j < len; j++) u[n - 2 - j] += a * qb[j];
    }
  }
}

/* g_k += -s_k G_r(k) (the transpose of fold_raw, the fastener forces) - lambda_k q_k (modal
 * stiffness) + sum_c lc[c] sin(k u_c) (point loads of the first 4 columns), one pass over
 * the modes of family f; further columns after it. */
static void modal_forces(const dyn_track *t, int f, const double *gr, const double *q,
                         const double *lc, double *g) {
  int n = t->n, nm = t->nm[f], ldk = t->ldk;
  const double *lam = t->lambda[f], *s0 = t->snc, *s1 = s0 + ldk, *s2 = s1 + ldk, *s3 = s2 + ldk;
  double l0 = lc[0], l1 = lc[1], l2 = lc[2], l3 = lc[3];
  for (int b = 0, k0 = 0; k0 < nm; b++, k0 += n) {
    int len = nm - k0 < n ? nm - k0 : n, lf = len;
    double a = (b / 2) % 2 ? 1.0 : -1.0;
    if (b % 2 == 0)
      for (int j = 0, k = k0; j < len; j++, k++)
        g[k] += a * gr[j] - lam[k] * q[k] + ((l0 * s0[k] + l1 * s1[k]) + (l2 * s2[k] + l3 * s3[k]));
    else {
      if (lf > n - 1) lf = n - 1;
      for (int j = 0, k = k0; j < lf; j++, k++)
        g[k] += a * gr[n - 2 - j] - lam[k] * q[k] +
                ((l0 * s0[k] + l1 * s1[k]) + (l2 * s2[k] + l3 * s3[k]));
      for (int k = k0 + lf; k < k0 + len; k++) /* node at every fastener */
        g[k] += -lam[k] * q[k] + ((l0 * s0[k] + l1 * s1[k]) + (l2 * s2[k] + l3 * s3[k]));
    }
  }
  if (t->ldc > 4) add_column_loads(t, 4, nm, lc, g);
}

static double *batch(const dyn_track *t, double *buf, int s, int f) {
  return buf + (size_t)(s * NFAM + f) * t->n;
}

/* The vertical fasteners of side s in the slab basis (file opening): u = folded k q + c q'
 * in, G_r = c d_r Psi_r out (in u); slab forces into gs. */
static void vertical_fasteners(const dyn_track *t, double *u, const double *eta, const double *etad,
                               double *gs) {
  const dyn_track_params *p = &t->p;
  double c = t->c[0], kf = p->fastener_k_n_m, cf = p->fastener_c_n_s_m;
  for (int r = 0; r < t->n; r++) {
    double ed = etad ? etad[r] : 0;
    double psi = c * u[r] - (kf * eta[r] + cf * ed) * t->isd[r];
    u[r] = c * t->d[r] * psi;
    gs[r] += t->sd[r] * psi - p->ca_k_n_m * eta[r] - p->ca_c_n_s_m * ed;
  }
}

void dyn_track_forces(dyn_track *t, const double *q, const double *qd, const double *fz,
                      const double *fy, const double *mx, double *f) {
  const double *ld[NFAM] = {fz, fy, mx};
  int n = t->n;
  for (int s = 0; s < NSIDE; s++)
    for (int fam = 0; fam < NFAM; fam++) {
      int o = t->off[s][fam];
      double *u = batch(t, t->buf_a, s, fam), lc[MAXP];
      fold_raw(t, fam, q + o, t->kf[fam], qd ? qd + o : NULL, t->cf[fam], u);
      if (fam == 0) {
        const double *eta = q + t->off_slab[s], *etad = qd ? qd + t->off_slab[s] : NULL;
        vertical_fasteners(t, u, eta, etad, f + t->off_slab[s]);
      } else {
        double c2 = t->c[fam] * t->c[fam];
        for (int r = 0; r < n; r++) u[r] *= c2 * t->d[r];
      }
      column_loads(t, s, fam, ld[fam], lc);
      modal_forces(t, fam, u, q + o, lc, f + o);
    }
}

/* ---- energy and time-step bound ---------------------------------------------------- */

/* Modal strain energy plus the fasteners and CA mortar in the folded basis, where
 * sum_i (S v)_i^2 = sum_r d_r v_r^2 (file opening). */
double dyn_track_potential(const dyn_track *t, const double *q) {
  const dyn_track_params *p = &t->p;
  double e = 0;
  for (int s = 0; s < NSIDE; s++)
    for (int f = 0; f < NFAM; f++) {
      const double *qq = q + t->off[s][f], *eta = q + t->off_slab[s];
      double *u = batch(t, t->buf_a, s, f), c = t->c[f];
      for (int k = 0; k < t->nm[f]; k++) e += 0.5 * t->lambda[f][k] * qq[k] * qq[k];
      fold_raw(t, f, qq, 1.0, NULL, 0.0, u);
      for (int r = 0; r < t->n; r++) {
        double v = f == 0 ? c * u[r] - eta[r] / t->sd[r] : c * u[r];
        e += 0.5 * t->kf[f] * t->d[r] * v * v;
        if (f == 0) e += 0.5 * p->ca_k_n_m * eta[r] * eta[r];
      }
    }
  return e;
}

/* As dyn_model.c's time_step(): the highest mode plus a point spring of the fastener and the
 * contact, sum_k Z_k(x)^2 <= 2N/(mu L) (neighbouring fasteners ignored), per family; the
 * slab on fastener and CA mortar. */
double dyn_track_omega2_max(const dyn_track *t, double k_contact_v, double k_contact_l) {
  const dyn_track_params *p = &t->p;
  double kc[NFAM] = {k_contact_v, k_contact_l, 0},
         w2 = (p->fastener_k_n_m + p->ca_k_n_m) / p->slab_mass_kg;
  for (int f = 0; f < NFAM; f++) {
    int nm = t->nm[f];
    double o = t->lambda[f][nm - 1] + (t->kf[f] + kc[f]) * nm * t->c[f] * t->c[f];
    if (o > w2) w2 = o;
  }
  return w2;
}

/* ---- static solution --------------------------------------------------------------- */

static double dot(const double *a, const double *b, int n) {
  double s = 0;
  for (int i = 0; i < n; i++) s += a[i] * b[i];
  return s;
}

/* In-place Cholesky of the SPD n x n matrix a (lower, row-major), as in dyn_model.c. */
static int cholesky(double *a, int n, int fam, hb_error *err) {
  for (int j = 0; j < n; j++) {
    double *aj = a + (size_t)j * n;
    double d = aj[j] - dot(aj, aj, j);
    if (!(d > 0))
      return hb_fail(err, HB_ERR_NUMERIC, "track: static %s matrix not SPD (column %d)",
                     fam == 0   ? "vertical"
                     : fam == 1 ? "lateral"
                                : "torsion",
                     j);
    aj[j] = sqrt(d);
    for (int i = j + 1; i < n; i++) {
      double *ai = a + (size_t)i * n;
      ai[j] = (ai[j] - dot(ai, aj, j)) / aj[j];
    }
  }
  return HB_OK;
}

static void cholesky_solve(const double *a, int n, double *b) {
  for (int i = 0; i < n; i++) b[i] = (b[i] - dot(a + (size_t)i * n, b, i)) / a[(size_t)i * n + i];
  for (int i = n - 1; i >= 0; i--) {
    double s = b[i];
    for (int k = i + 1; k < n; k++) s -= a[(size_t)k * n + i] * b[k];
    b[i] = s / a[(size_t)i * n + i];
  }
}

/* a = C + I/k_e (file opening), C = c^2 S D S^T, six columns per DST-III batch: column j
 * is c^2 S v with v_r = D_r S_jr. d: n scratch values. */
static void static_matrix(const dyn_track *t, int f, double ke, double *d, double *a) {
  int n = t->n;
  memset(d, 0, (size_t)n * sizeof *d);
  for (int k = 0; k < t->nm[f]; k++)
    if (t->alias[k] >= 0) d[t->alias[k]] += 1 / t->lambda[f][k];
  double c2 = t->c[f] * t->c[f];
  for (int j0 = 0; j0 < n; j0 += NBATCH) {
    int nb = n - j0 < NBATCH ? n - j0 : NBATCH;
    for (int b = 0; b < nb; b++) {
      double *u = t->buf_a + (size_t)b * n;
      for (int r = 0; r < n; r++)
        u[r] = d[r] * sin(HB_PI * (r + 1) * (j0 + b + 0.5) / n) * (r < n - 1 ? 0.5 : 1);
    }
    fftw_execute_r2r(t->dst3, t->buf_a, t->buf_b);
    for (int b = 0; b < nb; b++)
      for (int i = 0; i < n; i++) a[(size_t)i * n + j0 + b] = c2 * t->buf_b[(size_t)b * n + i];
  }
  for (int i = 0; i < n; i++) a[(size_t)i * n + i] += 1 / ke;
}

/* u (a folded vector of family f) -> the DST-III input whose transform is c_f S u. */
static void dst3_input(const dyn_track *t, int f, double *u) {
  double h = 0.5 * t->c[f];
  for (int r = 0; r < t->n - 1; r++) u[r] *= h;
  u[t->n - 1] *= t->c[f];
}

/* x -= w Lambda^-1 Phi^T F of family f, given v = 2 S^T F (the DST-II output). */
static void sub_modal_force(const dyn_track *t, int f, const double *v, double w, double *x,
                            int divide) {
  const double *lam = t->lambda[f];
  double a = 0.5 * w * t->c[f];
  for (int k = 0; k < t->nm[f]; k++)
    if (t->alias[k] >= 0) x[k] -= a * t->alias_sign[k] * v[t->alias[k]] / (divide ? lam[k] : 1.0);
}

/* q = K^-1 b for K = Lambda + k_e Phi^T Phi of family f, side s (Woodbury, file opening),
 * a the factored C + I/k_e. */
static void static_solve(const dyn_track *t, int s, int f, const double *a, const double *b,
                         double *q) {
  const double *lam = t->lambda[f];
  double *u = batch(t, t->buf_a, s, f);
  for (int k = 0; k < t->nm[f]; k++) q[k] = b[k] / lam[k]; /* y = Lambda^-1 b */
  fold_raw(t, f, q, 1.0, NULL, 0.0, u);
  dst3_input(t, f, u);
  fftw_execute_r2r(t->dst3, t->buf_a, t->buf_b);
  cholesky_solve(a, t->n, batch(t, t->buf_b, s, f)); /* F */
  fftw_execute_r2r(t->dst2, t->buf_b, t->buf_a);
  sub_modal_force(t, f, u, 1.0, q, 1); /* q = y - Lambda^-1 Phi^T F */
}

/* r = b - K q (K as static_solve) and the rail displacement w at the fasteners. */
static void static_residual(const dyn_track *t, int s, int f, double ke, const double *b,
                            const double *q, double *r, double *w) {
  int n = t->n;
  double *u = batch(t, t->buf_a, s, f), *v = batch(t, t->buf_b, s, f);
  fold_raw(t, f, q, 1.0, NULL, 0.0, u);
  dst3_input(t, f, u);
  fftw_execute_r2r(t->dst3, t->buf_a, t->buf_b);
  memcpy(w, v, (size_t)n * sizeof *w);
  for (int i = 0; i < n; i++) v[i] *= ke;
  fftw_execute_r2r(t->dst2, t->buf_b, t->buf_a);
  for (int k = 0; k < t->nm[f]; k++) r[k] = b[k] - t->lambda[f][k] * q[k];
  sub_modal_force(t, f, u, 1.0, r, 0);
}

/* eta = T^T z = D^-1/2 S^T z of side s's slab displacements z (file opening). */
static void slab_coordinates(const dyn_track *t, int s, const double *z, double *eta) {
  int n = t->n;
  memcpy(batch(t, t->buf_b, s, 0), z, (size_t)n * sizeof *z);
  fftw_execute_r2r(t->dst2, t->buf_b, t->buf_a);
  const double *v = batch(t, t->buf_a, s, 0);
  for (int r = 0; r < n; r++) eta[r] = 0.5 * v[r] / t->sd[r];
}

void dyn_track_slab_displacement(const dyn_track *t, const double *q, double *z_m) {
  int n = t->n;
  for (int s = 0; s < NSIDE; s++) {
    const double *eta = q + t->off_slab[s];
    double *u = batch(t, t->buf_a, s, 0);
    for (int r = 0; r < n; r++) u[r] = eta[r] / t->sd[r] * (r < n - 1 ? 0.5 : 1.0);
  }
  fftw_execute_r2r(t->dst3, t->buf_a, t->buf_b);
  for (int s = 0; s < NSIDE; s++)
    memcpy(z_m + (size_t)s * n, batch(t, t->buf_b, s, 0), (size_t)n * sizeof *z_m);
}

/* Family f of side s under its modal loads (in q, replaced by the solution): the Woodbury
 * solve loses about log10(k_e max C) digits to cancellation in the lowest modes, so two
 * steps of iterative refinement on the residual (same factor) restore equilibrium to
 * rounding. w: the rail displacement at the fasteners (n); r, dq: nm[f] scratch. */
static void static_family(const dyn_track *t, int s, int f, double ke, const double *a, double *q,
                          double *w, double *b, double *r, double *dq) {
  int nm = t->nm[f];
  memcpy(b, q, (size_t)nm * sizeof *b);
  static_solve(t, s, f, a, b, q);
  for (int it = 0; it < 2; it++) {
    static_residual(t, s, f, ke, b, q, r, w);
    static_solve(t, s, f, a, r, dq);
    for (int k = 0; k < nm; k++) q[k] += dq[k];
  }
  static_residual(t, s, f, ke, b, q, r, w);
}

int dyn_track_static(dyn_track *t, const double *fz, const double *fy, const double *mx, double *q,
                     hb_error *err) {
  const dyn_track_params *p = &t->p;
  int n = t->n, rc = HB_OK;
  double *a = hb_calloc((size_t)n * n, sizeof(double), err);
  double *d = hb_calloc((size_t)n, sizeof(double), err);
  double *ff = hb_calloc((size_t)n, sizeof(double), err);
  double *sc = hb_calloc(3 * (size_t)t->nmax, sizeof(double), err);
  if (!a || !d || !ff || !sc) {
    rc = HB_ERR_MEM;
    goto done;
  }
  memset(q, 0, (size_t)t->ndof * sizeof *q);
  point_loads(t, fz, fy, mx, q); /* b = Phi_p^T L */
  const double *ld[NFAM] = {fz, fy, mx};
  double ke[NFAM] = {p->fastener_k_n_m * p->ca_k_n_m / (p->fastener_k_n_m + p->ca_k_n_m), t->kf[1],
                     t->kf[2]};
  for (int f = 0; f < NFAM; f++) {
    if (!ld[f]) continue; /* no load: q stays 0 */
    static_matrix(t, f, ke[f], d, a);
    HB_TRY(cholesky(a, n, f, err));
    for (int s = 0; s < NSIDE; s++) {
      static_family(t, s, f, ke[f], a, q + t->off[s][f], ff, sc, sc + t->nmax, sc + 2 * t->nmax);
      if (f == 0) { /* fastener and CA mortar in series: z_s = k_f w / (k_f + k_ca) */
        for (int i = 0; i < n; i++) ff[i] *= p->fastener_k_n_m / (p->fastener_k_n_m + p->ca_k_n_m);
        slab_coordinates(t, s, ff, q + t->off_slab[s]);
      }
    }
  }
done:
  free(a), free(d), free(ff), free(sc);
  return rc;
}
