/* diag_changepoint — mean-shift change points of a residual series on block means: PELT
 * (Killick, Fearnhead & Eckley 2012) and a single-change CUSUM (diag_stats.h for the model).
 *
 * PELT recursion on the kept block means b_1..b_m (cumulative sums S1, S2 of the centred b):
 *   F(0) = -pen,  F(t) = min_{tau in R_t, t - tau >= L} F(tau) + C(tau, t) + pen,
 *   C(a, b) = sum_{a<=j<b} b_j^2 - (sum b_j)^2 / (b - a)  (Gaussian mean-change cost),
 * pen = beta log(m) sigma2, L = min_seg_blocks. Pruning (their eq. (4), K = 0 for this cost):
 * tau leaves R for good once F(tau) + C(tau, r) > F(r) for some r; with a minimum segment
 * length this is only safe for times s >= r + L, so at time s the reference is r = s - L.
 *
 * Symbols -> variables: m blocks kept (m), b_j (bk->b), first sample of block j (bk->start),
 * block index in the full grid (bk->full, for the long-run variance with skipped blocks as
 * gaps), F (f), argmin tau (last), R (cand). */
#include <gsl/gsl_poly.h>
#include <gsl/gsl_sort.h>
#include <gsl/gsl_statistics_double.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "diagnose/diagnose.h"

#define MAD_TO_SD 1.482602218505602 /* 1 / Phi^-1(3/4): MAD of a Gaussian -> sd */
#define RHO_BLOCK_MAX 0.9           /* cap of the robust lag-1 correlation of block means */

void diag_cp_opts_default(diag_cp_opts *o) {
  o->block = 60;
  o->min_valid_frac = 0.5;
  o->beta = 3.0;
  o->min_seg_blocks = 3;
}

typedef struct blocks {
  hb_int m;      /* blocks kept */
  hb_int n_full; /* blocks in the grid */
  double *b;     /* [m] means */
  hb_int *start; /* [m] first sample */
  hb_int *full;  /* [m] grid index */
} blocks;

static void blocks_free(blocks *bk) { free(bk->b), free(bk->start), free(bk->full); }

static int blocks_build(const double *y, hb_int n, const diag_cp_opts *o, blocks *bk,
                        hb_error *err) {
  memset(bk, 0, sizeof *bk);
  bk->n_full = (n + o->block - 1) / o->block;
  bk->b = hb_calloc((size_t)bk->n_full, sizeof *bk->b, err);
  bk->start = hb_calloc((size_t)bk->n_full, sizeof *bk->start, err);
  bk->full = hb_calloc((size_t)bk->n_full, sizeof *bk->full, err);
  if (!bk->b || !bk->start || !bk->full) return blocks_free(bk), HB_ERR_MEM;
  for (hb_int j = 0; j < bk->n_full; j++) {
    hb_int a = j * o->block, e = a + o->block < n ? a + o->block : n, cnt = 0;
    double s = 0;
    for (hb_int t = a; t < e; t++)
      if (isfinite(y[t])) s += y[t], cnt++;
    if (cnt == 0 || (double)cnt < o->min_valid_frac * (double)(e - a)) continue;
    bk->b[bk->m] = s / (double)cnt;
    bk->start[bk->m] = a;
    bk->full[bk->m++] = j;
  }
  if (bk->m < 1) {
    blocks_free(bk);
    return hb_fail(err, HB_ERR_VALUE, "change points: no block of %ld samples is valid enough",
                   (long)o->block);
  }
  return HB_OK;
}

/* The kept blocks minus their segment's mean (segments start at blocks seg[0..ns-1]) on
 * the full grid, skipped blocks NaN; its Andrews-Monahan long-run variance. */
static int block_residual_lrv(const blocks *bk, const hb_int *seg, hb_int ns, double *lrv,
                              hb_error *err) {
  double *r = hb_calloc((size_t)bk->n_full, sizeof *r, err);
  if (!r) return HB_ERR_MEM;
  for (hb_int j = 0; j < bk->n_full; j++) r[j] = NAN;
  for (hb_int s = 0; s <= ns; s++) {
    hb_int a = s == 0 ? 0 : seg[s - 1], e = s == ns ? bk->m : seg[s];
    double mean = 0;
    for (hb_int j = a; j < e; j++) mean += bk->b[j];
    mean /= (double)(e - a);
    for (hb_int j = a; j < e; j++) r[bk->full[j]] = bk->b[j] - mean;
  }
  diag_summary sm;
  int rc = diag_summary_compute(r, bk->n_full, &sm, err);
  if (rc == HB_OK) *lrv = sm.lrv;
  free(r);
  return rc;
}

/* Gaussian-consistent variance (1.4826 MAD)^2 of the lag-h second differences
 * b_j - 2 b_{j-h} + b_{j-2h} of the block grid (at: grid index -> kept block or -1). */
static int diff2_mad_var(const blocks *bk, const hb_int *at, hb_int h, double *v, hb_error *err) {
  double *d = hb_calloc((size_t)bk->m, sizeof *d, err);
  if (!d) return HB_ERR_MEM;
  size_t nd = 0;
  for (hb_int j = 0; j < bk->m; j++) {
    hb_int g = bk->full[j];
    if (g < 2 * h || at[g - h] < 0 || at[g - 2 * h] < 0) continue;
    d[nd++] = bk->b[j] - 2 * bk->b[at[g - h]] + bk->b[at[g - 2 * h]];
  }
  *v = NAN;
  if (nd >= 5) {
    gsl_sort(d, 1, nd);
    double med = gsl_stats_median_from_sorted_data(d, 1, nd);
    for (size_t i = 0; i < nd; i++) d[i] = fabs(d[i] - med);
    gsl_sort(d, 1, nd);
    double s = MAD_TO_SD * gsl_stats_median_from_sorted_data(d, 1, nd);
    *v = s * s;
  }
  free(d);
  return HB_OK;
}

/* rho of an AR(1) from R = v2 / v1 = (1 + rho)(3 - rho^2) / (3 - rho), i.e. the root in
 * [0, 1) of rho^3 + rho^2 - (3 + R) rho + 3 (R - 1) = 0 (R in [1, 2)); capped. */
static double rho_from_ratio(double ratio) {
  if (!(ratio > 1)) return 0.0;
  double r[3], best = RHO_BLOCK_MAX;
  int nr = gsl_poly_solve_cubic(1.0, -(3 + ratio), 3 * (ratio - 1), &r[0], &r[1], &r[2]);
  for (int i = 0; i < nr; i++)
    if (r[i] >= 0 && r[i] < best) best = r[i];
  return best;
}

static void plain_variance(const blocks *bk, double *var) {
  double mean = 0, ss = 0;
  for (hb_int j = 0; j < bk->m; j++) mean += bk->b[j];
  mean /= (double)bk->m;
  for (hb_int j = 0; j < bk->m; j++) ss += (bk->b[j] - mean) * (bk->b[j] - mean);
  *var = bk->m > 1 ? ss / (double)(bk->m - 1) : 0;
}

/* Pass 1: Var(b_j - 2 b_{j-h} + b_{j-2h}) = gamma_0 (6 - 8 rho_h + 2 rho_2h), rho_h = rho^h
 * (AR(1)) for h = 1, 2 give rho and gamma_0, lrv = gamma_0 (1 + rho) / (1 - rho). Second
 * differences ignore a ramp, the MAD a few shifts. */
static int robust_lrv(const blocks *bk, double *lrv, hb_error *err) {
  hb_int *at = hb_calloc((size_t)bk->n_full, sizeof *at, err);
  if (!at) return HB_ERR_MEM;
  for (hb_int j = 0; j < bk->n_full; j++) at[j] = -1;
  for (hb_int j = 0; j < bk->m; j++) at[bk->full[j]] = j;
  double v1 = NAN, v2 = NAN;
  int rc = diff2_mad_var(bk, at, 1, &v1, err);
  if (rc == HB_OK) rc = diff2_mad_var(bk, at, 2, &v2, err);
  free(at);
  if (rc < 0) return rc;
  if (!isfinite(v1) || !isfinite(v2) || !(v1 > 0)) { /* too few triples: plain variance */
    plain_variance(bk, lrv);
    return HB_OK;
  }
  double rho = rho_from_ratio(v2 / v1);
  double g0 = v1 / (6 - 8 * rho + 2 * rho * rho);
  *lrv = g0 * (1 + rho) / (1 - rho);
  return HB_OK;
}

/* ---- PELT ---------------------------------------------------------------------------- */

typedef struct pelt_work {
  hb_int m;
  double *s1, *s2, *f; /* [m + 1] */
  hb_int *last, *cand; /* [m + 1] */
} pelt_work;

static double seg_cost(const pelt_work *p, hb_int a, hb_int b) {
  double s = p->s1[b] - p->s1[a];
  return p->s2[b] - p->s2[a] - s * s / (double)(b - a);
}

static void pelt_free(pelt_work *p) {
  free(p->s1), free(p->s2), free(p->f), free(p->last), free(p->cand);
}

static int pelt_alloc(pelt_work *p, const double *b, hb_int m, hb_error *err) {
  memset(p, 0, sizeof *p);
  p->m = m;
  size_t sz = (size_t)m + 1;
  p->s1 = hb_calloc(sz, sizeof *p->s1, err), p->s2 = hb_calloc(sz, sizeof *p->s2, err);
  p->f = hb_calloc(sz, sizeof *p->f, err);
  p->last = hb_calloc(sz, sizeof *p->last, err), p->cand = hb_calloc(sz, sizeof *p->cand, err);
  if (!p->s1 || !p->s2 || !p->f || !p->last || !p->cand) return pelt_free(p), HB_ERR_MEM;
  double mean = 0;
  for (hb_int j = 0; j < m; j++) mean += b[j];
  mean /= (double)m;
  for (hb_int j = 0; j < m; j++) {
    double c = b[j] - mean;
    p->s1[j + 1] = p->s1[j] + c, p->s2[j + 1] = p->s2[j] + c * c;
  }
  return HB_OK;
}

/* Candidates tau < r with F(tau) + C(tau, r) > F(r) can never be optimal again. */
static hb_int pelt_prune(pelt_work *p, hb_int nc, hb_int r) {
  hb_int keep = 0;
  for (hb_int i = 0; i < nc; i++) {
    hb_int tau = p->cand[i];
    if (tau >= r || p->f[tau] + seg_cost(p, tau, r) <= p->f[r]) p->cand[keep++] = tau;
  }
  return keep;
}

/* Segment starts (block indices, ascending) of the optimal segmentation into cp; *ncp. */
static void pelt_run(pelt_work *p, double pen, hb_int len, hb_int *cp, hb_int *ncp) {
  hb_int m = p->m, nc = 0;
  p->f[0] = -pen;
  for (hb_int t = 1; t <= m; t++) p->f[t] = INFINITY, p->last[t] = 0;
  for (hb_int t = len; t <= m; t++) {
    hb_int r = t - len;
    if (r == 0 || r >= len) p->cand[nc++] = r; /* F(r) is finite */
    if (r >= len) nc = pelt_prune(p, nc, r);
    double best = INFINITY;
    for (hb_int i = 0; i < nc; i++) {
      hb_int tau = p->cand[i];
      double v = p->f[tau] + seg_cost(p, tau, t) + pen;
      if (v < best) best = v, p->last[t] = tau;
    }
    p->f[t] = best;
  }
  hb_int n = 0;
  for (hb_int t = m; t > 0; t = p->last[t])
    if (p->last[t] > 0) cp[n++] = p->last[t];
  for (hb_int i = 0; i < n / 2; i++) {
    hb_int tmp = cp[i];
    cp[i] = cp[n - 1 - i], cp[n - 1 - i] = tmp;
  }
  *ncp = n;
}

static int pelt_segment(const blocks *bk, double sigma2, const diag_cp_opts *o, hb_int *cp,
                        hb_int *ncp, hb_error *err) {
  *ncp = 0;
  if (bk->m < 2 * o->min_seg_blocks) return HB_OK;
  pelt_work p;
  HB_CALL(pelt_alloc(&p, bk->b, bk->m, err));
  double pen = o->beta * log((double)bk->m) * fmax(sigma2, 1e-300);
  pelt_run(&p, pen, o->min_seg_blocks, cp, ncp);
  pelt_free(&p);
  return HB_OK;
}

/* ---- refinement to the sample and segment statistics ---------------------------------- */

/* Least-squares split of [a, c) over s in [lo, hi): max n1 n2 / (n1 + n2) (m1 - m2)^2. */
static hb_int refine_split(const double *y, hb_int a, hb_int c, hb_int lo, hb_int hi) {
  double tot = 0, left = 0;
  hb_int ntot = 0, nl = 0, best_s = lo;
  for (hb_int t = a; t < c; t++)
    if (isfinite(y[t])) tot += y[t], ntot++;
  for (hb_int t = a; t < lo; t++)
    if (isfinite(y[t])) left += y[t], nl++;
  double best = -1;
  for (hb_int s = lo; s < hi; s++) {
    hb_int nr = ntot - nl;
    if (nl > 0 && nr > 0) {
      double d = left / (double)nl - (tot - left) / (double)nr;
      double g = (double)nl * (double)nr / (double)ntot * d * d;
      if (g > best) best = g, best_s = s;
    }
    if (isfinite(y[s])) left += y[s], nl++;
  }
  return best_s;
}

/* Block starts of the changes -> first samples, each refined between the previous change
 * and the next one, within the kept block before the change and the block of the change. */
static void refine_all(const double *y, hb_int n, const blocks *bk, const hb_int *cpb, hb_int ncp,
                       hb_int block, hb_int *pos) {
  for (hb_int i = 0; i < ncp; i++) {
    hb_int a = i == 0 ? 0 : pos[i - 1];
    hb_int c = i + 1 < ncp ? bk->start[cpb[i + 1]] : n;
    hb_int lo = bk->start[cpb[i] - 1], hi = bk->start[cpb[i]] + block;
    if (lo <= a) lo = a + 1;
    if (hi > c) hi = c;
    pos[i] = lo < hi ? refine_split(y, a, c, lo, hi) : bk->start[cpb[i]];
  }
}

static double mean_range(const double *y, hb_int a, hb_int c) {
  double s = 0;
  hb_int k = 0;
  for (hb_int t = a; t < c; t++)
    if (isfinite(y[t])) s += y[t], k++;
  return k ? s / (double)k : NAN;
}

/* Segment means and the regime test (FGLS + HAC) of the largest shift. */
static int cp_segments(const double *y, hb_int n, diag_changepoints *cp, hb_error *err) {
  double big = -1;
  cp->largest = -1;
  for (hb_int s = 0; s <= cp->n_cp; s++) {
    hb_int a = s == 0 ? 0 : cp->pos[s - 1], c = s == cp->n_cp ? n : cp->pos[s];
    cp->seg_mean[s] = mean_range(y, a, c);
    double d = s > 0 ? fabs(cp->seg_mean[s] - cp->seg_mean[s - 1]) : -1;
    if (d > big) big = d, cp->largest = s - 1;
  }
  if (cp->largest < 0) return HB_OK;
  hb_int i = cp->largest, a = i == 0 ? 0 : cp->pos[i - 1];
  hb_int c = i + 1 < cp->n_cp ? cp->pos[i + 1] : n;
  unsigned char *mask = hb_calloc((size_t)(c - a), 1, err);
  if (!mask) return HB_ERR_MEM;
  for (hb_int t = a; t < c; t++) mask[t - a] = t >= cp->pos[i];
  int rc = diag_regime_test(y + a, mask, c - a, &cp->shift, err);
  free(mask);
  if (rc < 0) hb_error_prefix(err, "change points: shift at sample %ld", (long)cp->pos[i]);
  return rc;
}

/* ---- public -------------------------------------------------------------------------- */

static int cp_check(const double *y, hb_int n, const diag_cp_opts *o, hb_error *err) {
  if (!y || n < 1) return hb_fail(err, HB_ERR_VALUE, "change points: no series");
  if (o->block < 1 || !(o->min_valid_frac >= 0 && o->min_valid_frac <= 1) || !(o->beta > 0) ||
      o->min_seg_blocks < 1)
    return hb_fail(err, HB_ERR_VALUE,
                   "change points: block %ld >= 1, min_valid_frac %g in [0, 1], beta %g > 0, "
                   "min_seg_blocks %ld >= 1 expected",
                   (long)o->block, o->min_valid_frac, o->beta, (long)o->min_seg_blocks);
  return HB_OK;
}

void diag_cp_destroy(diag_changepoints **cp) {
  if (!cp || !*cp) return;
  free((*cp)->pos), free((*cp)->seg_mean), free(*cp);
  *cp = NULL;
}

/* Pass 1 with the robust variance, pass 2 with the residual long-run variance. */
static int cp_two_pass(const blocks *bk, const diag_cp_opts *o, hb_int *cpb, hb_int *ncp,
                       double *sigma2, hb_error *err) {
  HB_CALL(robust_lrv(bk, sigma2, err));
  HB_CALL(pelt_segment(bk, *sigma2, o, cpb, ncp, err));
  if (bk->m < 2 * o->min_seg_blocks || bk->m < 4) return HB_OK;
  hb_error e2;
  double lrv;
  if (block_residual_lrv(bk, cpb, *ncp, &lrv, &e2) == HB_OK && lrv > 0) *sigma2 = lrv;
  return pelt_segment(bk, *sigma2, o, cpb, ncp, err);
}

int diag_cp_pelt(const double *y, hb_int n, const diag_cp_opts *o, diag_changepoints **out,
                 hb_error *err) {
  diag_cp_opts def;
  diag_cp_opts_default(&def);
  if (!o) o = &def;
  if (!out) return hb_fail(err, HB_ERR_VALUE, "change points: no result");
  *out = NULL;
  HB_CALL(cp_check(y, n, o, err));
  blocks bk;
  HB_CALL(blocks_build(y, n, o, &bk, err));
  int rc = HB_OK;
  hb_int *cpb = NULL;
  diag_changepoints *cp = hb_calloc(1, sizeof *cp, err);
  if (cp) cp->pos = hb_calloc((size_t)bk.m, sizeof *cp->pos, err);
  if (cp && cp->pos) cp->seg_mean = hb_calloc((size_t)bk.m + 1, sizeof *cp->seg_mean, err);
  if (cp && cp->seg_mean) cpb = hb_calloc((size_t)bk.m, sizeof *cpb, err);
  if (!cpb) {
    rc = HB_ERR_MEM;
    goto done;
  }
  cp->n_blocks = bk.m;
  HB_TRY(cp_two_pass(&bk, o, cpb, &cp->n_cp, &cp->sigma2_block, err));
  cp->penalty = o->beta * log((double)bk.m) * cp->sigma2_block;
  refine_all(y, n, &bk, cpb, cp->n_cp, o->block, cp->pos);
  HB_TRY(cp_segments(y, n, cp, err));
done:
  if (rc < 0) diag_cp_destroy(&cp);
  *out = cp;
  free(cpb);
  blocks_free(&bk);
  return rc;
}

/* CUSUM of the centred block means: argmax k of |S_k|, S_k = sum_{j<k} (b_j - mean b). */
static hb_int cusum_argmax(const blocks *bk, double *smax) {
  double mean = 0, s = 0;
  for (hb_int j = 0; j < bk->m; j++) mean += bk->b[j];
  mean /= (double)bk->m;
  hb_int arg = 1;
  *smax = -1;
  for (hb_int k = 1; k < bk->m; k++) {
    s += bk->b[k - 1] - mean;
    if (fabs(s) > *smax) *smax = fabs(s), arg = k;
  }
  return arg;
}

int diag_cp_cusum(const double *y, hb_int n, const diag_cp_opts *o, diag_cusum *c, hb_error *err) {
  diag_cp_opts def;
  diag_cp_opts_default(&def);
  if (!o) o = &def;
  if (!c) return hb_fail(err, HB_ERR_VALUE, "cusum: no result");
  HB_CALL(cp_check(y, n, o, err));
  blocks bk;
  HB_CALL(blocks_build(y, n, o, &bk, err));
  int rc = HB_OK;
  if (bk.m < 4) {
    rc = hb_fail(err, HB_ERR_VALUE, "cusum: %ld valid blocks (need 4)", (long)bk.m);
    goto done;
  }
  double smax, lrv = 0;
  hb_int k = cusum_argmax(&bk, &smax);
  HB_TRY(block_residual_lrv(&bk, &k, 1, &lrv, err));
  diag_cusum out;
  out.pos = bk.start[k];
  out.shift = 0;
  for (hb_int j = k; j < bk.m; j++) out.shift += bk.b[j] / (double)(bk.m - k);
  for (hb_int j = 0; j < k; j++) out.shift -= bk.b[j] / (double)k;
  out.sigma2_block = lrv;
  out.stat = lrv > 0 ? smax / sqrt((double)bk.m * lrv) : (smax > 0 ? INFINITY : 0);
  out.p = diag_kolmogorov_q(out.stat); /* sup |Brownian bridge| */
  out.n_blocks = bk.m;
  *c = out;
done:
  blocks_free(&bk);
  return rc;
}
