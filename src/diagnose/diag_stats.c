/* diag_stats — summary, whiteness tests, AR fit and autocorrelation-robust regression of a
 * residual series with gaps (diag_stats.h gives each method and its source).
 *
 * Symbols -> variables: n samples, NaN = missing; d_t = x_t - mean (d); phi AR coefficients;
 * e_t prewhitened series / FGLS residuals (e); S Bartlett bandwidth (bw), weights
 * w_l = 1 - l / S for lags l < S; N rows of a least-squares fit (rows), k + 1 its columns
 * (kt). Least squares: QR of the unit-norm-scaled design (gsl_linalg_QR_decomp), the
 * unscaled (X'X)^-1 from R^-1 R^-T. Lags always count samples of the original index, so a
 * pair (t, t - l) exists only when both samples are present. */
#include "diagnose/diagnose.h"

#include <fftw3.h>
#include <gsl/gsl_cdf.h>
#include <gsl/gsl_linalg.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define PHI_MAX 0.9999     /* |phi| cap of the summary's AR(1) prewhitening */
#define RHO_PLUGIN 0.97    /* |rho| cap inside Andrews' bandwidth plug-in (Andrews 1991) */
#define COLLINEAR_TOL 1e-9 /* |R_jj| of a unit-norm column below this: dependent */

static int ok(double v) { return isfinite(v); }

/* ---- least squares ------------------------------------------------------------------ */

typedef struct ols_fit {
  int kt;
  double beta[DIAG_REG_MAX];
  double inv[DIAG_REG_MAX * DIAG_REG_MAX]; /* (X'X)^-1, kt x kt row-major */
  double rss;
} ols_fit;

/* (X'X)^-1 = R^-1 R^-T from the R of a QR of the scaled design, unscaled by the norms. */
static void ols_inverse(const gsl_matrix *qr, const double *scale, ols_fit *o) {
  int kt = o->kt;
  double rbuf[DIAG_REG_MAX * DIAG_REG_MAX] = {0};
  gsl_matrix_view rv = gsl_matrix_view_array(rbuf, (size_t)kt, (size_t)kt);
  for (int i = 0; i < kt; i++)
    for (int j = i; j < kt; j++) rbuf[i * kt + j] = gsl_matrix_get(qr, (size_t)i, (size_t)j);
  gsl_linalg_tri_invert(CblasUpper, CblasNonUnit, &rv.matrix);
  for (int i = 0; i < kt; i++)
    for (int j = 0; j < kt; j++) {
      double s = 0;
      for (int l = (i > j ? i : j); l < kt; l++) s += rbuf[i * kt + l] * rbuf[j * kt + l];
      o->inv[i * kt + j] = s / (scale[i] * scale[j]);
    }
}

/* Workspace of ols_solve for up to rows x kt. */
static size_t ols_work_size(hb_int rows, int kt) { return (size_t)rows * (size_t)(kt + 2); }

/* QR (gsl_linalg_QR_decomp) of the first kt columns of X (rows x ld), each scaled to unit
 * norm, into a = work (rows x kt); b = work + rows kt gets y. */
static int ols_qr(const double *X, int ld, const double *y, hb_int rows, int kt, double *work,
                  double *scale, double *tau, hb_error *err) {
  if (rows <= kt)
    return hb_fail(err, HB_ERR_VALUE, "least squares: %ld rows for %d coefficients", (long)rows,
                   kt);
  double *a = work;
  for (int j = 0; j < kt; j++) {
    double s = 0;
    for (hb_int i = 0; i < rows; i++) s += X[i * ld + j] * X[i * ld + j];
    scale[j] = sqrt(s);
    if (!(scale[j] > 0)) return hb_fail(err, HB_ERR_NUMERIC, "least squares: column %d is zero", j);
    for (hb_int i = 0; i < rows; i++) a[i * kt + j] = X[i * ld + j] / scale[j];
  }
  memcpy(a + (size_t)rows * (size_t)kt, y, (size_t)rows * sizeof *y);
  gsl_matrix_view av = gsl_matrix_view_array(a, (size_t)rows, (size_t)kt);
  gsl_vector_view tv = gsl_vector_view_array(tau, (size_t)kt);
  gsl_linalg_QR_decomp(&av.matrix, &tv.vector);
  for (int j = 0; j < kt; j++)
    if (!(fabs(a[j * kt + j]) > COLLINEAR_TOL))
      return hb_fail(err, HB_ERR_NUMERIC, "least squares: column %d depends linearly on the others",
                     j);
  return HB_OK;
}

/* OLS of y (rows) on the first kt columns of X (rows x ld, row-major); work holds
 * ols_work_size(rows, kt) doubles; resid (rows) may be NULL. */
static int ols_solve(const double *X, int ld, const double *y, hb_int rows, int kt, double *work,
                     double *resid, ols_fit *o, hb_error *err) {
  double scale[DIAG_REG_MAX], tau[DIAG_REG_MAX], beta[DIAG_REG_MAX];
  HB_CALL(ols_qr(X, ld, y, rows, kt, work, scale, tau, err));
  double *b = work + (size_t)rows * (size_t)kt, *res = b + rows;
  gsl_matrix_view av = gsl_matrix_view_array(work, (size_t)rows, (size_t)kt);
  gsl_vector_view tv = gsl_vector_view_array(tau, (size_t)kt);
  gsl_vector_view bv = gsl_vector_view_array(b, (size_t)rows);
  gsl_vector_view xv = gsl_vector_view_array(beta, (size_t)kt);
  gsl_vector_view rv = gsl_vector_view_array(res, (size_t)rows);
  gsl_linalg_QR_lssolve(&av.matrix, &tv.vector, &bv.vector, &xv.vector, &rv.vector);
  o->kt = kt;
  o->rss = 0;
  for (int j = 0; j < kt; j++) o->beta[j] = beta[j] / scale[j];
  for (hb_int i = 0; i < rows; i++) o->rss += res[i] * res[i];
  if (resid) memcpy(resid, res, (size_t)rows * sizeof *res);
  ols_inverse(&av.matrix, scale, o);
  return HB_OK;
}

/* RSS of the nested fits on the first 1, 2, ..., kt columns from one QR: with
 * z = Q'y, RSS_j = sum_{i >= j} z_i^2 (j columns). */
static int ols_nested_rss(const double *X, int ld, const double *y, hb_int rows, int kt,
                          double *work, double *rss, hb_error *err) {
  double scale[DIAG_REG_MAX], tau[DIAG_REG_MAX];
  HB_CALL(ols_qr(X, ld, y, rows, kt, work, scale, tau, err));
  double *z = work + (size_t)rows * (size_t)kt, tail = 0;
  gsl_matrix_view av = gsl_matrix_view_array(work, (size_t)rows, (size_t)kt);
  gsl_vector_view tv = gsl_vector_view_array(tau, (size_t)kt);
  gsl_vector_view zv = gsl_vector_view_array(z, (size_t)rows);
  gsl_linalg_QR_QTvec(&av.matrix, &tv.vector, &zv.vector);
  for (hb_int i = kt; i < rows; i++) tail += z[i] * z[i];
  for (int j = kt; j >= 1; j--) {
    rss[j - 1] = tail; /* j columns */
    tail += z[j - 1] * z[j - 1];
  }
  return HB_OK;
}

/* ---- long-run variance pieces ------------------------------------------------------- */

/* AR(1) of v over pairs of valid neighbours: rho and innovation variance (Andrews 1991
 * eq. 6.4 ingredients); returns the number of pairs. */
static hb_int ar1_pairs(const double *v, hb_int n, hb_int stride, double *rho, double *s2) {
  double sxy = 0, sxx = 0;
  hb_int np = 0;
  for (hb_int t = 1; t < n; t++) {
    double a = v[t * stride], b = v[(t - 1) * stride];
    if (!ok(a) || !ok(b)) continue;
    sxy += a * b, sxx += b * b, np++;
  }
  *rho = sxx > 0 ? sxy / sxx : 0.0;
  double ss = 0;
  for (hb_int t = 1; t < n; t++) {
    double a = v[t * stride], b = v[(t - 1) * stride];
    if (ok(a) && ok(b)) ss += (a - *rho * b) * (a - *rho * b);
  }
  *s2 = np ? ss / (double)np : 0.0;
  return np;
}

/* Andrews (1991) AR(1) plug-in for the Bartlett kernel: numerator and denominator of
 * alpha(1) for one series, S = 1.1447 (alpha(1) N)^(1/3). */
static void andrews_terms(const double *v, hb_int n, hb_int stride, double *num, double *den) {
  double rho, s2;
  ar1_pairs(v, n, stride, &rho, &s2);
  if (rho > RHO_PLUGIN) rho = RHO_PLUGIN;
  if (rho < -RHO_PLUGIN) rho = -RHO_PLUGIN;
  double s4 = s2 * s2, om = 1 - rho, op = 1 + rho;
  *num += 4 * rho * rho * s4 / (om * om * om * om * om * om * op * op);
  *den += s4 / (om * om * om * om);
}

static double andrews_bandwidth(double num, double den, hb_int rows) {
  if (!(den > 0)) return 1.0;
  double bw = 1.1447 * cbrt(num / den * (double)rows);
  double cap = 0.5 * (double)rows;
  return bw < 1 ? 1.0 : (bw > cap ? cap : bw);
}

/* Newey & West (1987) Bartlett long-run variance of a series with gaps (mean taken as 0):
 * gamma_l = sum over valid pairs e_t e_{t-l} / n_valid. */
static double nw_scalar(const double *e, hb_int n, double bw) {
  hb_int nv = 0;
  double lrv = 0;
  for (hb_int t = 0; t < n; t++)
    if (ok(e[t])) nv++, lrv += e[t] * e[t];
  for (hb_int l = 1; l < bw && l < n; l++) {
    double g = 0;
    for (hb_int t = l; t < n; t++)
      if (ok(e[t]) && ok(e[t - l])) g += e[t] * e[t - l];
    lrv += 2 * (1 - (double)l / bw) * g;
  }
  return nv ? lrv / (double)nv : 0.0;
}

/* ---- summary ------------------------------------------------------------------------- */

static void summary_moments(const double *r, hb_int n, diag_summary *s) {
  double sum = 0, sq = 0;
  hb_int nv = 0;
  for (hb_int t = 0; t < n; t++)
    if (ok(r[t])) nv++, sum += r[t], sq += r[t] * r[t];
  s->n = n;
  s->n_valid = nv;
  s->bias = nv ? sum / (double)nv : NAN;
  s->rmse = nv ? sqrt(sq / (double)nv) : NAN;
  double ss = 0;
  for (hb_int t = 0; t < n; t++)
    if (ok(r[t])) ss += (r[t] - s->bias) * (r[t] - s->bias);
  s->sd = nv > 1 ? sqrt(ss / (double)(nv - 1)) : NAN;
}

/* Andrews & Monahan (1992) AR(1)-prewhitened long-run variance of d (demeaned, NaN gaps);
 * d is overwritten by the prewhitened e. Sets phi, bandwidth, lrv, df (Satterthwaite). */
static int summary_lrv(double *d, hb_int n, diag_summary *s, hb_error *err) {
  double phi, s2;
  hb_int np = ar1_pairs(d, n, 1, &phi, &s2);
  if (np < 1) return hb_fail(err, HB_ERR_VALUE, "summary: no two consecutive valid samples");
  if (phi > PHI_MAX) phi = PHI_MAX;
  if (phi < -PHI_MAX) phi = -PHI_MAX;
  for (hb_int t = n - 1; t >= 0; t--)
    d[t] = (t > 0 && ok(d[t]) && ok(d[t - 1])) ? d[t] - phi * d[t - 1] : NAN;
  double num = 0, den = 0;
  andrews_terms(d, n, 1, &num, &den);
  double bw = andrews_bandwidth(num, den, np);
  double om = 1 - phi;
  s->phi = phi;
  s->bandwidth = bw;
  s->lrv = nw_scalar(d, n, bw) / (om * om);
  /* delta method: Var(log lrv) = 4 Var(phi) / (1 - phi)^2 + Var(log lrv_e) */
  double var_log = 4 * (1 - phi * phi) / ((double)np * om * om) + fmax(2.0, 4 * bw / 3) / np;
  s->df = fmax(1.0, 2 / var_log);
  return HB_OK;
}

int diag_summary_compute(const double *r, hb_int n, diag_summary *s, hb_error *err) {
  if (!r || !s || n < 0) return hb_fail(err, HB_ERR_VALUE, "summary: no series");
  diag_summary o;
  memset(&o, 0, sizeof o);
  summary_moments(r, n, &o);
  if (o.n_valid < 3)
    return hb_fail(err, HB_ERR_VALUE, "summary: %ld valid samples (need 3)", (long)o.n_valid);
  double *d = hb_calloc((size_t)n, sizeof *d, err);
  if (!d) return HB_ERR_MEM;
  for (hb_int t = 0; t < n; t++) d[t] = ok(r[t]) ? r[t] - o.bias : NAN;
  int rc = summary_lrv(d, n, &o, err);
  free(d);
  if (rc < 0) return rc;
  o.se_bias = sqrt(o.lrv / (double)o.n_valid);
  o.n_eff = o.lrv > 0 ? (double)o.n_valid * o.sd * o.sd / o.lrv : (double)o.n_valid;
  if (o.se_bias > 0) {
    o.t = o.bias / o.se_bias;
    o.p_bias = 2 * gsl_cdf_tdist_Q(fabs(o.t), o.df);
  } else { /* a constant series: the bias is exact */
    o.t = o.bias == 0 ? 0 : copysign(INFINITY, o.bias);
    o.p_bias = o.bias == 0 ? 1 : 0;
  }
  *s = o;
  return HB_OK;
}

/* ---- Ljung-Box ----------------------------------------------------------------------- */

int diag_ljung_box(const double *x, hb_int n, int lags, int n_fitted, diag_whiteness *w,
                   hb_error *err) {
  if (!x || !w || lags < 1 || n_fitted < 0)
    return hb_fail(err, HB_ERR_VALUE, "ljung-box: need a series and lags >= 1 (got %d)", lags);
  double mean = 0, c0 = 0;
  hb_int nv = 0;
  for (hb_int t = 0; t < n; t++)
    if (ok(x[t])) nv++, mean += x[t];
  if (nv < 3) return hb_fail(err, HB_ERR_VALUE, "ljung-box: %ld valid samples", (long)nv);
  mean /= (double)nv;
  for (hb_int t = 0; t < n; t++)
    if (ok(x[t])) c0 += (x[t] - mean) * (x[t] - mean);
  if (!(c0 > 0)) return hb_fail(err, HB_ERR_VALUE, "ljung-box: constant series");
  double q = 0;
  int used = 0;
  for (int k = 1; k <= lags && k < n; k++) {
    double ck = 0;
    hb_int nk = 0;
    for (hb_int t = k; t < n; t++)
      if (ok(x[t]) && ok(x[t - k])) ck += (x[t] - mean) * (x[t - k] - mean), nk++;
    if (nk == 0) continue;
    double rk = ck / c0;
    q += rk * rk / (double)nk;
    used++;
  }
  int df = used - n_fitted;
  if (df < 1)
    return hb_fail(err, HB_ERR_VALUE, "ljung-box: %d lags with pairs, %d fitted parameters", used,
                   n_fitted);
  q *= (double)nv * (double)(nv + 2);
  w->stat = q;
  w->df = df;
  w->p = gsl_cdf_chisq_Q(q, df);
  w->n_used = nv;
  w->lags_used = used;
  return HB_OK;
}

/* ---- cumulated periodogram ----------------------------------------------------------- */

double diag_kolmogorov_q(double lambda) {
  if (!(lambda > 0)) return 1.0;
  double s = 0;
  if (lambda < 1.18) { /* P(K <= lambda) = sqrt(2 pi) / lambda sum exp(-(2k-1)^2 pi^2/(8 l^2)) */
    double c = -HB_PI * HB_PI / (8 * lambda * lambda);
    for (int k = 1; k <= 20; k++) {
      double term = exp((2 * k - 1) * (2 * k - 1) * c);
      s += term;
      if (term <= 1e-17 * s) break;
    }
    double q = 1 - sqrt(2 * HB_PI) / lambda * s;
    return q < 0 ? 0 : q;
  }
  for (int k = 1; k <= 100; k++) {
    double term = exp(-2.0 * k * k * lambda * lambda);
    s += (k % 2) ? term : -term;
    if (term <= 1e-17 * s) break;
  }
  s *= 2;
  return s < 0 ? 0 : (s > 1 ? 1 : s);
}

/* |FFT_j|^2, j = 1..m, of the mean-filled deviations over [first, first + len). */
static int periodogram(const double *x, hb_int first, hb_int len, double mean, double *pg, hb_int m,
                       hb_error *err) {
  double *in = fftw_alloc_real((size_t)len);
  fftw_complex *out = fftw_alloc_complex((size_t)len / 2 + 1);
  fftw_plan plan = in && out ? fftw_plan_dft_r2c_1d((int)len, in, out, FFTW_ESTIMATE) : NULL;
  int rc = HB_OK;
  if (!plan) {
    rc = hb_fail(err, HB_ERR_MEM, "cumulated periodogram: FFTW plan of %ld points", (long)len);
  } else {
    for (hb_int t = 0; t < len; t++) in[t] = ok(x[first + t]) ? x[first + t] - mean : 0.0;
    fftw_execute(plan);
    for (hb_int j = 1; j <= m; j++) pg[j - 1] = out[j][0] * out[j][0] + out[j][1] * out[j][1];
    fftw_destroy_plan(plan);
  }
  fftw_free(in);
  fftw_free(out);
  return rc;
}

/* Kolmogorov-Smirnov distance of S_1..S_M (the cumulated, normalised periodogram) from the
 * uniform order statistics j / M (Durbin 1969). */
static double cumper_distance(const double *pg, hb_int m) {
  double tot = 0, cum = 0, d = 0;
  for (hb_int j = 0; j < m; j++) tot += pg[j];
  hb_int mm = m - 1;
  for (hb_int j = 1; j <= mm; j++) {
    cum += pg[j - 1];
    double sj = cum / tot;
    d = fmax(d, fmax((double)j / (double)mm - sj, sj - (double)(j - 1) / (double)mm));
  }
  return d;
}

int diag_cumper_test(const double *x, hb_int n, diag_whiteness *w, hb_error *err) {
  if (!x || !w) return hb_fail(err, HB_ERR_VALUE, "cumulated periodogram: no series");
  hb_int first = -1, last = -1, nv = 0;
  double mean = 0;
  for (hb_int t = 0; t < n; t++)
    if (ok(x[t])) {
      if (first < 0) first = t;
      last = t, nv++, mean += x[t];
    }
  hb_int len = first < 0 ? 0 : last - first + 1;
  if (len < 16 || nv < 4)
    return hb_fail(err, HB_ERR_VALUE,
                   "cumulated periodogram: %ld samples in the span, %ld valid (need 16, 4)",
                   (long)len, (long)nv);
  if (len > 2147483647) return hb_fail(err, HB_ERR_VALUE, "cumulated periodogram: too long");
  mean /= (double)nv;
  hb_int m = (len - 1) / 2;
  double *pg = hb_calloc((size_t)m, sizeof *pg, err);
  if (!pg) return HB_ERR_MEM;
  int rc = periodogram(x, first, len, mean, pg, m, err);
  double tot = 0;
  for (hb_int j = 0; rc == HB_OK && j < m; j++) tot += pg[j];
  if (rc == HB_OK && !(tot > 0))
    rc = hb_fail(err, HB_ERR_VALUE, "cumulated periodogram: constant series");
  if (rc == HB_OK) {
    double d = cumper_distance(pg, m), sm = sqrt((double)(m - 1));
    w->stat = d;
    w->df = (double)(m - 1);
    w->p = diag_kolmogorov_q((sm + 0.12 + 0.11 / sm) * d); /* Stephens (1970) */
    w->n_used = len;
    w->lags_used = 0;
  }
  free(pg);
  return rc;
}

/* ---- AR(p) --------------------------------------------------------------------------- */

/* t is a row of an order-q fit when x_t and x_{t-1..t-q} are valid. */
static int ar_row_ok(const double *x, hb_int t, int q) {
  if (t < q) return 0;
  for (int i = 0; i <= q; i++)
    if (!ok(x[t - i])) return 0;
  return 1;
}

/* Design [1, x_{t-1}, ..., x_{t-p}] (row stride p + 1) and response x_t on the rows valid
 * for order q >= p. */
static hb_int ar_design(const double *x, hb_int n, int p, int q, double *X, double *y) {
  hb_int rows = 0;
  for (hb_int t = 0; t < n; t++) {
    if (!ar_row_ok(x, t, q)) continue;
    X[rows * (p + 1)] = 1.0;
    for (int i = 1; i <= p; i++) X[rows * (p + 1) + i] = x[t - i];
    y[rows++] = x[t];
  }
  return rows;
}

/* BIC order (Schwarz 1978) on the rows common to every order: order p is the first p + 1
 * columns of the p_max design, so one QR gives every RSS. */
static int ar_select(const double *x, hb_int n, int p_max, double *X, double *y, double *work,
                     int *p_best, hb_error *err) {
  hb_int rows = ar_design(x, n, p_max, p_max, X, y);
  double best = INFINITY, rss[DIAG_AR_MAX + 1];
  HB_CALL(ols_nested_rss(X, p_max + 1, y, rows, p_max + 1, work, rss, err));
  *p_best = 0;
  for (int p = 0; p <= p_max; p++) {
    double bic = (double)rows * log(fmax(rss[p], 1e-300) / (double)rows) +
                 (double)(p + 1) * log((double)rows);
    if (bic < best) best = bic, *p_best = p;
  }
  return HB_OK;
}

static int ar_refit(const double *x, hb_int n, int p, double *X, double *y, double *work,
                    diag_ar *ar, hb_error *err) {
  hb_int rows = ar_design(x, n, p, p, X, y);
  ols_fit o;
  HB_CALL(ols_solve(X, p + 1, y, rows, p + 1, work, NULL, &o, err));
  memset(ar, 0, sizeof *ar);
  ar->p = p;
  double sum = 0, var = 0, s2 = o.rss / (double)(rows - p - 1);
  for (int i = 1; i <= p; i++) {
    ar->phi[i - 1] = o.beta[i];
    sum += o.beta[i];
    for (int j = 1; j <= p; j++) var += o.inv[i * (p + 1) + j];
  }
  ar->phi_sum_var = s2 * var;
  ar->mean = sum != 1 ? o.beta[0] / (1 - sum) : NAN;
  ar->sigma2 = s2;
  ar->n_used = rows;
  return HB_OK;
}

int diag_ar_fit(const double *x, hb_int n, int p_max, diag_ar *ar, hb_error *err) {
  if (!x || !ar || p_max < 0 || p_max > DIAG_AR_MAX)
    return hb_fail(err, HB_ERR_VALUE, "ar fit: order %d outside 0..%d", p_max, DIAG_AR_MAX);
  hb_int rows = 0;
  for (hb_int t = 0; t < n; t++) rows += ar_row_ok(x, t, p_max);
  if (rows < p_max + 10)
    return hb_fail(err, HB_ERR_VALUE, "ar fit: %ld rows with %d valid lags (need %d)", (long)rows,
                   p_max, p_max + 10);
  size_t nx = (size_t)n * (size_t)(p_max + 1);
  double *X = hb_calloc(nx + (size_t)n + ols_work_size(n, p_max + 1), sizeof *X, err);
  if (!X) return HB_ERR_MEM;
  double *y = X + nx, *work = y + n;
  int p = 0, rc;
  HB_TRY(ar_select(x, n, p_max, X, y, work, &p, err));
  HB_TRY(ar_refit(x, n, p, X, y, work, ar, err));
done:
  free(X);
  return rc;
}

/* ---- regression ---------------------------------------------------------------------- */

void diag_regress_opts_default(diag_regress_opts *o) {
  o->ar_max = 5;
  o->bandwidth = 0;
}

/* Working arrays of one regression (n samples, kt = k + 1 columns). */
typedef struct reg_work {
  hb_int n;
  int kt;
  unsigned char *valid; /* [n] y and every x finite */
  hb_int *row_of;       /* [n] design row of each sample, -1 if none */
  double *X, *y, *e;    /* [n kt], [n], [n] design, response, residuals */
  double *u;            /* [n] OLS residuals by sample (NaN off the design) */
  double *work;         /* ols_solve workspace */
} reg_work;

static void reg_work_free(reg_work *w) {
  free(w->valid), free(w->row_of);
  free(w->X), free(w->y), free(w->e), free(w->u), free(w->work);
}

static int reg_work_alloc(reg_work *w, hb_int n, int kt, hb_error *err) {
  memset(w, 0, sizeof *w);
  w->n = n, w->kt = kt;
  size_t un = (size_t)(n > 0 ? n : 1);
  w->valid = hb_calloc(un, 1, err);
  w->row_of = hb_calloc(un, sizeof *w->row_of, err);
  w->X = hb_calloc(un * (size_t)kt, sizeof *w->X, err);
  w->y = hb_calloc(un, sizeof *w->y, err);
  w->e = hb_calloc(un, sizeof *w->e, err);
  w->u = hb_calloc(un, sizeof *w->u, err);
  w->work = hb_calloc(ols_work_size((hb_int)un, kt), sizeof *w->work, err);
  if (w->valid && w->row_of && w->X && w->y && w->e && w->u && w->work) return HB_OK;
  reg_work_free(w);
  return HB_ERR_MEM;
}

/* valid[t] = y_t and every x_tj finite; returns their number. */
static hb_int reg_mark_valid(reg_work *w, const double *y, const double *x) {
  int k = w->kt - 1;
  hb_int nv = 0;
  for (hb_int t = 0; t < w->n; t++) {
    int v = ok(y[t]);
    for (int j = 0; j < k && v; j++) v = ok(x[t * k + j]);
    w->valid[t] = (unsigned char)v;
    nv += v;
  }
  return nv;
}

/* Rows valid for order p: the sample and its p predecessors all valid. */
static int reg_row_ok(const reg_work *w, hb_int t, int p) {
  if (t < p) return 0;
  for (int i = 0; i <= p; i++)
    if (!w->valid[t - i]) return 0;
  return 1;
}

/* Design of the prewhitened regression (Cochrane & Orcutt 1949): z~_t = z_t - sum phi_i
 * z_{t-i} for y and every x, the intercept column 1 - sum phi_i. p = 0: plain OLS design. */
static hb_int reg_design(reg_work *w, const double *y, const double *x, const diag_ar *ar) {
  int kt = w->kt, p = ar ? ar->p : 0;
  double one = 1;
  for (int i = 0; i < p; i++) one -= ar->phi[i];
  hb_int rows = 0;
  for (hb_int t = 0; t < w->n; t++) {
    w->row_of[t] = -1;
    if (!reg_row_ok(w, t, p)) continue;
    double *row = w->X + rows * kt;
    row[0] = one;
    w->y[rows] = y[t];
    for (int j = 1; j < kt; j++) row[j] = x[t * (kt - 1) + j - 1];
    for (int i = 1; i <= p; i++) {
      w->y[rows] -= ar->phi[i - 1] * y[t - i];
      for (int j = 1; j < kt; j++) row[j] -= ar->phi[i - 1] * x[(t - i) * (kt - 1) + j - 1];
    }
    w->row_of[t] = rows++;
  }
  return rows;
}

/* Bartlett bandwidth by Andrews' (1991) plug-in over the score series X~_tj e_t, by sample
 * (NaN off the design); the intercept's score is left out when there are slopes. */
static double reg_bandwidth(const reg_work *w, hb_int rows, const double *score) {
  double num = 0, den = 0;
  for (int j = (w->kt > 1 ? 1 : 0); j < w->kt; j++)
    andrews_terms(score + j, w->n, w->kt, &num, &den);
  return andrews_bandwidth(num, den, rows);
}

/* Newey & West (1987) meat S = G_0 + sum_{l < bw} (1 - l/bw) (G_l + G_l'),
 * G_l = sum_t s_t s_{t-l}' over sample pairs both in the design. */
static void reg_meat(const reg_work *w, const double *score, double bw, double *meat) {
  int kt = w->kt;
  memset(meat, 0, (size_t)(kt * kt) * sizeof *meat);
  for (hb_int l = 0; l < bw && l < w->n; l++) {
    double wl = l == 0 ? 1.0 : 1 - (double)l / bw;
    for (hb_int t = l; t < w->n; t++) {
      const double *a = score + t * kt, *b = score + (t - l) * kt;
      if (w->row_of[t] < 0 || w->row_of[t - l] < 0) continue;
      for (int i = 0; i < kt; i++)
        for (int j = 0; j < kt; j++)
          meat[i * kt + j] += l == 0 ? a[i] * b[j] : wl * (a[i] * b[j] + b[i] * a[j]);
    }
  }
}

/* Satterthwaite dof of the HAC variance of coefficient j: V_j = sum_{t,s} w_|t-s| a_t a_s
 * e_t e_s with a_t = [(X~'X~)^-1 x~_t]_j is a quadratic form in e; for white e of variance
 * s2, E V_j = s2 sum a_t^2 and Var V_j = 2 s2^2 sum_{t,s} w_|t-s|^2 a_t^2 a_s^2, so
 * dof = 2 E^2 / Var = (sum a^2)^2 / sum w^2 a_t^2 a_s^2 (cf. Bell & McCaffrey 2002 for the
 * clustered case): few effective points (a regressor that moves at a handful of edges) give
 * few degrees of freedom. */
static double reg_satterthwaite(const reg_work *w, const ols_fit *o, double bw, int j, double *a2) {
  int kt = w->kt;
  double tr = 0, tr2 = 0;
  for (hb_int t = 0; t < w->n; t++) {
    hb_int r = w->row_of[t];
    double a = 0;
    for (int l = 0; r >= 0 && l < kt; l++) a += o->inv[j * kt + l] * w->X[r * kt + l];
    a2[t] = r < 0 ? 0.0 : a * a;
    tr += a2[t];
  }
  for (hb_int l = 0; l < bw && l < w->n; l++) {
    double wl = 1 - (double)l / bw, s = 0;
    for (hb_int t = l; t < w->n; t++) s += a2[t] * a2[t - l];
    tr2 += (l == 0 ? 1.0 : 2 * wl * wl) * s;
  }
  return tr2 > 0 ? tr * tr / tr2 : 1.0;
}

/* Degrees of freedom of every coefficient: min(N - kt - p, Satterthwaite); the intercept's
 * also carries the uncertainty of its column 1 - sum phi: Var(log V_0) = 2 / dof_0 +
 * 4 Var(sum phi) / (1 - sum phi)^2 (delta method). */
static int reg_dof(const reg_work *w, const ols_fit *o, const diag_ar *ar, double bw, hb_int rows,
                   double *df, hb_error *err) {
  double *a2 = hb_calloc((size_t)w->n, sizeof *a2, err);
  if (!a2) return HB_ERR_MEM;
  double resid_dof = (double)(rows - w->kt - ar->p), sum = 0;
  for (int i = 0; i < ar->p; i++) sum += ar->phi[i];
  for (int j = 0; j < w->kt; j++) {
    double d = reg_satterthwaite(w, o, bw, j, a2);
    if (j == 0 && ar->p > 0) d = 2 / (2 / d + 4 * ar->phi_sum_var / ((1 - sum) * (1 - sum)));
    df[j] = fmax(1.0, fmin(resid_dof, d));
  }
  free(a2);
  return HB_OK;
}

/* HAC covariance (X~'X~)^-1 S (X~'X~)^-1 N / (N - kt) into cov (kt x kt). */
static int reg_hac(const reg_work *w, hb_int rows, const ols_fit *o, double bw_fixed, double *cov,
                   double *bw_used, hb_error *err) {
  int kt = w->kt;
  double *score = hb_calloc((size_t)w->n * (size_t)kt, sizeof *score, err);
  if (!score) return HB_ERR_MEM;
  for (hb_int t = 0; t < w->n; t++) {
    hb_int r = w->row_of[t];
    for (int j = 0; j < kt; j++) score[t * kt + j] = r < 0 ? NAN : w->X[r * kt + j] * w->e[r];
  }
  double bw = bw_fixed > 0 ? bw_fixed : reg_bandwidth(w, rows, score);
  double meat[DIAG_REG_MAX * DIAG_REG_MAX], tmp[DIAG_REG_MAX * DIAG_REG_MAX];
  reg_meat(w, score, bw, meat);
  free(score);
  for (int i = 0; i < kt; i++)
    for (int j = 0; j < kt; j++) {
      double s = 0;
      for (int l = 0; l < kt; l++) s += o->inv[i * kt + l] * meat[l * kt + j];
      tmp[i * kt + j] = s;
    }
  double dof = (double)rows / (double)(rows - kt);
  for (int i = 0; i < kt; i++)
    for (int j = 0; j < kt; j++) {
      double s = 0;
      for (int l = 0; l < kt; l++) s += tmp[i * kt + l] * o->inv[l * kt + j];
      cov[i * kt + j] = s * dof;
    }
  *bw_used = bw;
  return HB_OK;
}

/* Step 1: OLS on the valid rows, residuals by sample into w->u. */
static int reg_ols(reg_work *w, const double *y, const double *x, ols_fit *o, hb_int *rows,
                   hb_error *err) {
  *rows = reg_design(w, y, x, NULL);
  HB_CALL(ols_solve(w->X, w->kt, w->y, *rows, w->kt, w->work, w->e, o, err));
  for (hb_int t = 0; t < w->n; t++) w->u[t] = w->row_of[t] < 0 ? NAN : w->e[w->row_of[t]];
  return HB_OK;
}

/* RSS <= 1e-24 of the total sum of squares (or of sum y^2 for a constant y). */
static int reg_exact(const reg_work *w, hb_int rows, double rss) {
  double mean = 0, tss = 0, ss = 0;
  for (hb_int i = 0; i < rows; i++) mean += w->y[i];
  mean /= (double)rows;
  for (hb_int i = 0; i < rows; i++)
    tss += (w->y[i] - mean) * (w->y[i] - mean), ss += w->y[i] * w->y[i];
  return rss <= 1e-24 * (tss > 0 ? tss : ss);
}

static void reg_fill(diag_regression *r, const ols_fit *o, const double *cov) {
  int kt = o->kt;
  r->n_coef = kt;
  for (int j = 0; j < kt; j++) {
    double df = r->df[j];
    r->coef[j] = o->beta[j];
    r->se[j] = sqrt(fmax(cov[j * kt + j], 0.0));
    r->t[j] = r->se[j] > 0 ? o->beta[j] / r->se[j]
                           : (o->beta[j] == 0 ? 0 : copysign(INFINITY, o->beta[j]));
    r->p[j] = r->se[j] > 0 ? 2 * gsl_cdf_tdist_Q(fabs(r->t[j]), df) : (o->beta[j] == 0);
  }
}

static int reg_check(const double *y, const double *x, hb_int n, int k, const diag_regress_opts *o,
                     diag_regression *r, hb_error *err) {
  if (!y || !r || n < 1 || k < 0 || k + 1 > DIAG_REG_MAX || (k > 0 && !x))
    return hb_fail(err, HB_ERR_VALUE, "regress: bad arguments (n %ld, k %d, at most %d)", (long)n,
                   k, DIAG_REG_MAX - 1);
  if (o->ar_max < 0 || o->ar_max > DIAG_AR_MAX)
    return hb_fail(err, HB_ERR_VALUE, "regress: ar_max %d outside 0..%d", o->ar_max, DIAG_AR_MAX);
  return HB_OK;
}

int diag_regress(const double *y, const double *x, hb_int n, int k, const diag_regress_opts *o,
                 diag_regression *r, hb_error *err) {
  diag_regress_opts def;
  diag_regress_opts_default(&def);
  if (!o) o = &def;
  HB_CALL(reg_check(y, x, n, k, o, r, err));
  int kt = k + 1, rc = HB_OK;
  reg_work w;
  if (reg_work_alloc(&w, n, kt, err) < 0) return HB_ERR_MEM;
  diag_regression out;
  memset(&out, 0, sizeof out);
  out.n_valid = reg_mark_valid(&w, y, x);
  ols_fit fit;
  hb_int rows;
  double cov[DIAG_REG_MAX * DIAG_REG_MAX];
  HB_TRY(reg_ols(&w, y, x, &fit, &rows, err));
  memcpy(out.coef_ols, fit.beta, sizeof fit.beta);
  if (reg_exact(&w, rows, fit.rss)) /* nothing to whiten: a perfect fit */
    memset(&out.ar, 0, sizeof out.ar);
  else
    HB_TRY(diag_ar_fit(w.u, n, o->ar_max, &out.ar, err));
  rows = reg_design(&w, y, x, &out.ar);
  if (rows < kt + 3) {
    rc = hb_fail(err, HB_ERR_VALUE, "%ld prewhitened rows for %d coefficients", (long)rows, kt);
    goto done;
  }
  HB_TRY(ols_solve(w.X, kt, w.y, rows, kt, w.work, w.e, &fit, err));
  HB_TRY(reg_hac(&w, rows, &fit, o->bandwidth, cov, &out.bandwidth, err));
  HB_TRY(reg_dof(&w, &fit, &out.ar, out.bandwidth, rows, out.df, err));
  out.n_used = rows;
  reg_fill(&out, &fit, cov);
  *r = out;
done:
  if (rc < 0) hb_error_prefix(err, "regress");
  reg_work_free(&w);
  return rc;
}

static void test_from(const diag_regression *r, diag_test *t) {
  t->estimate = r->coef[1];
  t->estimate_ols = r->coef_ols[1];
  t->se = r->se[1], t->t = r->t[1], t->df = r->df[1], t->p = r->p[1];
  t->n_used = r->n_used;
}

int diag_slope_test(const double *y, const double *x, hb_int n, diag_test *t, hb_error *err) {
  if (!t || !x) return hb_fail(err, HB_ERR_VALUE, "slope test: no regressor");
  diag_regression r;
  HB_CALL(diag_regress(y, x, n, 1, NULL, &r, err));
  test_from(&r, t);
  return HB_OK;
}

int diag_regime_test(const double *y, const unsigned char *mask, hb_int n, diag_test *t,
                     hb_error *err) {
  if (!y || !mask || !t || n < 1) return hb_fail(err, HB_ERR_VALUE, "regime test: no series");
  double *x = hb_calloc((size_t)n, sizeof *x, err);
  if (!x) return HB_ERR_MEM;
  hb_int in = 0, out = 0;
  for (hb_int s = 0; s < n; s++) {
    x[s] = mask[s] ? 1.0 : 0.0;
    if (ok(y[s]) && mask[s]) in++;
    if (ok(y[s]) && !mask[s]) out++;
  }
  int rc = HB_OK;
  if (in == 0 || out == 0)
    rc = hb_fail(err, HB_ERR_VALUE, "regime test: %ld valid samples in the mask, %ld outside",
                 (long)in, (long)out);
  diag_regression r;
  if (rc == HB_OK) rc = diag_regress(y, x, n, 1, NULL, &r, err);
  if (rc == HB_OK) test_from(&r, t);
  free(x);
  return rc;
}
