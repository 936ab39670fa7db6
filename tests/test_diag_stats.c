/* diagnose residual statistics: exact values (Ljung-Box Q of a five-point series by hand,
 * with and without a gap; the Kolmogorov tail against its series to 1e-12; regression
 * coefficients of an exact linear relation with gaps to 1e-10; the summary's moments), and
 * the calibration that matters for minute-sampled residuals: false-rejection rates at
 * p < 0.01 under the null over many replicates (Ljung-Box and the cumulated periodogram on
 * white noise; the bias test and the regression slope on AR(1) noise with phi = 0.98 and a
 * regressor that is itself AR(1) with phi = 0.99 or a daily cycle, with and without 5 %
 * missing samples; the regime test), the naive OLS rate printed beside it, the power
 * against a stated slope, and PELT / CUSUM on ten days of AR(1) minute noise with and
 * without a +2 step. Rates are checked against [0.2 %, 3 %] (whiteness tests [0.2 %,
 * 2.5 %]); with DIAG_TEST_QUICK=1 (valgrind) the replicate counts drop 20-fold and only
 * the exact checks and the code paths run. Seeds are fixed: the rates are reproducible. */
#include <gsl/gsl_cdf.h>
#include <gsl/gsl_fit.h>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "diagnose/diagnose.h"
#include "testutil.h"

void openblas_set_num_threads(int n); /* OpenBLAS: the BLAS hotbox links (CMakeLists.txt) */

static int quick = 0; /* DIAG_TEST_QUICK: fewer replicates, no rate checks */

static int reps(int full) { return quick ? (full / 20 > 2 ? full / 20 : 2) : full; }

/* A rate check that only applies with the full replicate count. */
static void check_rate(const char *what, int hits, int nrep, double lo, double hi) {
  double rate = (double)hits / nrep;
  int ok = quick || (rate >= lo && rate <= hi);
  printf("%s %-58s %5.2f %% (%d / %d), want [%.1f, %.1f] %%%s\n", ok ? "ok  " : "FAIL", what,
         100 * rate, hits, nrep, 100 * lo, 100 * hi, quick ? " (not checked: quick)" : "");
  CHECK(ok, "%s: rate %.4f outside [%g, %g]", what, rate, lo, hi);
}

/* Stationary AR(1): x_0 ~ N(0, sd^2 / (1 - phi^2)), x_t = phi x_{t-1} + N(0, sd^2). */
static void ar1(gsl_rng *r, double phi, double sd, hb_int n, double *x) {
  x[0] = gsl_ran_gaussian(r, sd / sqrt(1 - phi * phi));
  for (hb_int t = 1; t < n; t++) x[t] = phi * x[t - 1] + gsl_ran_gaussian(r, sd);
}

static void white(gsl_rng *r, hb_int n, double *x) {
  for (hb_int t = 0; t < n; t++) x[t] = gsl_ran_gaussian(r, 1.0);
}

static void knock_out(gsl_rng *r, double frac, hb_int n, double *x) {
  for (hb_int t = 0; t < n; t++)
    if (gsl_rng_uniform(r) < frac) x[t] = NAN;
}

/* ---- exact values -------------------------------------------------------------------- */

static void test_ljung_box_exact(void) {
  hb_error err;
  diag_whiteness w;
  /* x = 1..5: mean 3, d = -2 -1 0 1 2, sum d^2 = 10, r1 = (2 + 0 + 0 + 2) / 10 = 0.4,
   * r2 = (0 - 1 + 0) / 10 = -0.1; Q = 5 * 7 * (0.16 / 4 + 0.01 / 3) = 1.5166666... */
  const double x[5] = {1, 2, 3, 4, 5};
  CHECK_OK(diag_ljung_box(x, 5, 2, 0, &w, &err), &err);
  CHECK_NEAR(w.stat, 35.0 * (0.16 / 4 + 0.01 / 3), 1e-13, "Ljung-Box Q of 1..5, h = 2");
  CHECK_NEAR(w.p, exp(-w.stat / 2), 1e-13, "Ljung-Box p = chi2_2 tail = exp(-Q/2)");
  CHECK(w.df == 2 && w.n_used == 5 && w.lags_used == 2, "Ljung-Box df 2, 5 samples");
  /* x = 1 2 NaN 4 5 3: valid 1 2 4 5 3, mean 3, d = -2 -1 . 1 2 0, sum d^2 = 10;
   * lag 1 pairs (0,1) (3,4) (4,5): 2 + 2 + 0 = 4, n_1 = 3; lag 2 pairs (1,3) (3,5): -1 + 0,
   * n_2 = 2; Q = 5 * 7 * (0.4^2 / 3 + 0.1^2 / 2) = 2.0416666... */
  const double g[6] = {1, 2, NAN, 4, 5, 3};
  CHECK_OK(diag_ljung_box(g, 6, 2, 0, &w, &err), &err);
  CHECK_NEAR(w.stat, 35.0 * (0.16 / 3 + 0.01 / 2), 1e-13, "Ljung-Box Q with a gap");
  CHECK_OK(diag_ljung_box(g, 6, 2, 1, &w, &err), &err);
  CHECK_NEAR(w.p, gsl_cdf_chisq_Q(w.stat, 1), 1e-15, "Ljung-Box: one fitted parameter, 1 dof");
  CHECK(diag_ljung_box(g, 6, 2, 2, &w, &err) == HB_ERR_VALUE, "Ljung-Box: no dof left");
  CHECK(diag_ljung_box(g, 6, 0, 0, &w, &err) == HB_ERR_VALUE, "Ljung-Box: lags 0");
}

static void test_kolmogorov(void) {
  /* 2 sum (-1)^(k-1) exp(-2 k^2 l^2), 200 terms (python, math.exp) */
  CHECK_NEAR(diag_kolmogorov_q(0.5), 0.9639452436648751, 1e-12, "Kolmogorov Q(0.5)");
  CHECK_NEAR(diag_kolmogorov_q(1.0), 0.26999967167735456, 1e-12, "Kolmogorov Q(1.0)");
  CHECK_NEAR(diag_kolmogorov_q(1.1799), 0.12351204971188676, 1e-12, "Kolmogorov Q(1.1799)");
  CHECK_NEAR(diag_kolmogorov_q(1.36), 0.049485876755377876, 1e-12, "Kolmogorov Q(1.36)");
  CHECK_NEAR(diag_kolmogorov_q(2.0), 0.0006709252557796953, 1e-14, "Kolmogorov Q(2.0)");
  CHECK(diag_kolmogorov_q(0) == 1 && diag_kolmogorov_q(0.1) == 1, "Kolmogorov Q near 0 is 1");
}

static void test_summary_exact(void) {
  hb_error err;
  diag_summary s;
  const double r[8] = {1, NAN, 3, 2, NAN, 4, 0, 2};
  CHECK_OK(diag_summary_compute(r, 8, &s, &err), &err);
  CHECK(s.n == 8 && s.n_valid == 6, "summary counts 6 valid of 8");
  CHECK_NEAR(s.bias, 2.0, 1e-15, "summary bias = mean of the valid samples");
  CHECK_NEAR(s.rmse, sqrt(34.0 / 6), 1e-15, "summary rmse");
  CHECK_NEAR(s.sd, sqrt(10.0 / 5), 1e-15, "summary sd");
  const double few[4] = {1, NAN, NAN, 2};
  CHECK(diag_summary_compute(few, 4, &s, &err) == HB_ERR_VALUE, "summary: 2 valid samples");
  const double apart[5] = {1, NAN, 2, NAN, 3};
  CHECK(diag_summary_compute(apart, 5, &s, &err) == HB_ERR_VALUE,
        "summary: no two neighbours valid");
}

static void test_regress_exact(void) {
  enum { N = 300 };
  double y[N], x[2 * N];
  for (int t = 0; t < N; t++) {
    x[2 * t] = 0.01 * t + sin(0.3 * t);
    x[2 * t + 1] = cos(t / 7.0) * 50;
    y[t] = 1.5 + 2.0 * x[2 * t] - 0.5 * x[2 * t + 1];
  }
  y[17] = NAN, x[2 * 40] = NAN, x[2 * 41 + 1] = INFINITY;
  hb_error err;
  diag_regression r;
  CHECK_OK(diag_regress(y, x, N, 2, NULL, &r, &err), &err);
  CHECK(r.n_coef == 3 && r.n_valid == N - 3, "regress: 3 coefficients, 3 rows dropped");
  CHECK_NEAR(r.coef[0], 1.5, 1e-10, "exact relation: intercept");
  CHECK_NEAR(r.coef[1], 2.0, 1e-10, "exact relation: x1");
  CHECK_NEAR(r.coef[2], -0.5, 1e-10, "exact relation: x2");
  /* collinear: x2 = 3 x1 */
  for (int t = 0; t < N; t++) x[2 * t + 1] = 3 * x[2 * t], y[t] = x[2 * t] + sin(t * 1.3);
  CHECK(diag_regress(y, x, N, 2, NULL, &r, &err) == HB_ERR_NUMERIC,
        "regress: collinear regressors -> HB_ERR_NUMERIC (%s)", err.msg);
  CHECK(diag_regress(y, x, 5, 1, NULL, &r, &err) == HB_ERR_VALUE, "regress: 5 rows");
  CHECK(diag_regress(y, NULL, N, 1, NULL, &r, &err) == HB_ERR_VALUE, "regress: x NULL");
  diag_regress_opts o;
  diag_regress_opts_default(&o);
  o.ar_max = DIAG_AR_MAX + 1;
  CHECK(diag_regress(y, x, N, 1, &o, &r, &err) == HB_ERR_VALUE, "regress: ar_max too big");
}

static void test_ar_fit(gsl_rng *rng) {
  enum { N = 20000 };
  double *x = malloc(N * sizeof *x);
  /* AR(2): x_t = 0.6 x_{t-1} + 0.3 x_{t-2} + a_t, mean 5 */
  x[0] = x[1] = 0;
  for (int t = 2; t < N; t++) x[t] = 0.6 * x[t - 1] + 0.3 * x[t - 2] + gsl_ran_gaussian(rng, 1);
  for (int t = 0; t < N; t++) x[t] += 5;
  knock_out(rng, 0.02, N, x);
  hb_error err;
  diag_ar ar;
  CHECK_OK(diag_ar_fit(x, N, 5, &ar, &err), &err);
  printf("AR fit: p %d phi %.4f %.4f sigma2 %.4f mean %.3f rows %ld\n", ar.p, ar.phi[0], ar.phi[1],
         ar.sigma2, ar.mean, (long)ar.n_used);
  CHECK(ar.p == 2, "AR(2) order chosen by BIC (got %d)", ar.p);
  CHECK_NEAR(ar.phi[0], 0.6, 0.03, "AR(2) phi_1 (sd ~0.007)");
  CHECK_NEAR(ar.phi[1], 0.3, 0.03, "AR(2) phi_2");
  CHECK_NEAR(ar.sigma2, 1.0, 0.05, "AR(2) innovation variance");
  CHECK_NEAR(ar.mean, 5.0, 0.3, "AR(2) mean (sd of the mean ~0.07)");
  CHECK(diag_ar_fit(x, 12, 5, &ar, &err) == HB_ERR_VALUE, "AR fit: too few rows");
  free(x);
}

/* ---- whiteness calibration ------------------------------------------------------------ */

static void test_whiteness(gsl_rng *rng) {
  enum { N = 2000, H = 20 };
  double *x = malloc(N * sizeof *x);
  hb_error err;
  diag_whiteness lb, cp;
  int nrep = reps(1000), lb_hits = 0, cp_hits = 0;
  for (int i = 0; i < nrep; i++) {
    white(rng, N, x);
    CHECK_OK(diag_ljung_box(x, N, H, 0, &lb, &err), &err);
    CHECK_OK(diag_cumper_test(x, N, &cp, &err), &err);
    lb_hits += lb.p < 0.01, cp_hits += cp.p < 0.01;
  }
  check_rate("Ljung-Box h=20, iid N(0,1) n=2000, p<0.01", lb_hits, nrep, 0.002, 0.025);
  check_rate("cumulated periodogram, iid N(0,1) n=2000, p<0.01", cp_hits, nrep, 0.002, 0.025);
  lb_hits = cp_hits = 0;
  for (int i = 0; i < nrep; i++) {
    white(rng, N, x);
    knock_out(rng, 0.05, N, x);
    CHECK_OK(diag_ljung_box(x, N, H, 0, &lb, &err), &err);
    CHECK_OK(diag_cumper_test(x, N, &cp, &err), &err);
    lb_hits += lb.p < 0.01, cp_hits += cp.p < 0.01;
  }
  check_rate("Ljung-Box, iid with 5 % NaN, p<0.01", lb_hits, nrep, 0.002, 0.025);
  check_rate("cumulated periodogram, iid with 5 % NaN (mean-filled)", cp_hits, nrep, 0.002, 0.025);
  double worst_lb = 0, worst_cp = 0;
  for (int i = 0; i < 20; i++) {
    ar1(rng, 0.5, 1.0, N, x);
    CHECK_OK(diag_ljung_box(x, N, H, 0, &lb, &err), &err);
    CHECK_OK(diag_cumper_test(x, N, &cp, &err), &err);
    worst_lb = fmax(worst_lb, lb.p), worst_cp = fmax(worst_cp, cp.p);
  }
  printf("AR(1) phi=0.5, n=2000, 20 replicates: largest p Ljung-Box %.3g, periodogram %.3g\n",
         worst_lb, worst_cp);
  CHECK(worst_lb < 1e-6, "Ljung-Box rejects AR(1) phi = 0.5: p %.3g < 1e-6", worst_lb);
  CHECK(worst_cp < 1e-6, "periodogram rejects AR(1) phi = 0.5: p %.3g < 1e-6", worst_cp);
  CHECK(diag_cumper_test(x, 10, &cp, &err) == HB_ERR_VALUE, "periodogram: 10 samples");
  free(x);
}

/* ---- regression calibration ----------------------------------------------------------- */

/* Naive OLS p-value of the slope (iid errors): what autocorrelation does to it. */
static double naive_p(const double *y, const double *x, hb_int n) {
  double *a = malloc(2 * n * sizeof *a), c0, c1, v00, v01, v11, ss;
  hb_int m = 0;
  for (hb_int t = 0; t < n; t++)
    if (isfinite(y[t]) && isfinite(x[t])) a[m] = x[t], a[n + m] = y[t], m++;
  gsl_fit_linear(a, 1, a + n, 1, (size_t)m, &c0, &c1, &v00, &v01, &v11, &ss);
  free(a);
  return 2 * gsl_cdf_tdist_Q(fabs(c1) / sqrt(v11), (double)(m - 2));
}

typedef enum { X_AR1, X_DAILY } x_kind;

/* Speed-like regressor: a daily cycle with a random phase and an AR(1) wobble. */
static void regressor(gsl_rng *rng, x_kind kind, hb_int n, double *x) {
  if (kind == X_AR1) {
    ar1(rng, 0.99, 1.0, n, x);
    return;
  }
  double ph = 2 * HB_PI * gsl_rng_uniform(rng);
  ar1(rng, 0.9, 0.3, n, x);
  for (hb_int t = 0; t < n; t++) x[t] += 5 * sin(2 * HB_PI * t / 1440.0 + ph);
}

static void slope_null(gsl_rng *rng, x_kind kind, double nan_frac, const char *what) {
  enum { N = 4000 };
  double *y = malloc(N * sizeof *y), *x = malloc(N * sizeof *x);
  hb_error err;
  diag_test t;
  int nrep = reps(1000), hits = 0, naive = 0;
  double df = 0;
  for (int i = 0; i < nrep; i++) {
    ar1(rng, 0.98, 1.0, N, y);
    regressor(rng, kind, N, x);
    knock_out(rng, nan_frac, N, y);
    CHECK_OK(diag_slope_test(y, x, N, &t, &err), &err);
    hits += t.p < 0.01, naive += naive_p(y, x, N) < 0.01, df += t.df;
  }
  char buf[160];
  snprintf(buf, sizeof buf, "slope null, %s", what);
  check_rate(buf, hits, nrep, 0.002, 0.03);
  printf("     naive OLS rate on the same data: %.1f %% (FGLS df %.0f)\n", 100.0 * naive / nrep,
         df / nrep);
  CHECK(quick || naive > 5 * hits, "naive OLS rejects far more often (%d vs %d)", naive, hits);
  free(y), free(x);
}

static void slope_power(gsl_rng *rng, double beta) {
  enum { N = 4000 };
  double *y = malloc(N * sizeof *y), *x = malloc(N * sizeof *x);
  hb_error err;
  diag_test t;
  int nrep = reps(200), hits = 0;
  double se = 0, est = 0;
  for (int i = 0; i < nrep; i++) {
    ar1(rng, 0.98, 1.0, N, y);
    ar1(rng, 0.99, 1.0, N, x);
    for (int s = 0; s < N; s++) y[s] += beta * x[s];
    knock_out(rng, 0.05, N, y);
    CHECK_OK(diag_slope_test(y, x, N, &t, &err), &err);
    hits += t.p < 0.01, se += t.se, est += t.estimate;
  }
  printf(
      "power: y = %.3g x + AR(1) 0.98 (innovations sd 1; x AR(1) 0.99, sd 7.1), 5 %% NaN: "
      "mean estimate %.4f, mean SE %.4f (effect %.1f SE)\n",
      beta, est / nrep, se / nrep, beta / (se / nrep));
  int ok = quick || hits > 0.9 * nrep;
  printf("%s power at p<0.01: %.1f %% (%d / %d), want > 90 %%\n", ok ? "ok  " : "FAIL",
         100.0 * hits / nrep, hits, nrep);
  CHECK(ok, "power %d / %d", hits, nrep);
  CHECK_NEAR(est / nrep, beta, 0.01, "slope estimate unbiased (mean over replicates)");
  free(y), free(x);
}

static void bias_null(gsl_rng *rng, double nan_frac, const char *what) {
  enum { N = 4000 };
  double *y = malloc(N * sizeof *y);
  hb_error err;
  diag_summary s;
  diag_regression g;
  int nrep = reps(1000), hits = 0, hits_reg = 0;
  double df = 0, neff = 0;
  for (int i = 0; i < nrep; i++) {
    ar1(rng, 0.98, 1.0, N, y);
    knock_out(rng, nan_frac, N, y);
    CHECK_OK(diag_summary_compute(y, N, &s, &err), &err);
    hits += s.p_bias < 0.01, df += s.df, neff += s.n_eff;
    CHECK_OK(diag_regress(y, NULL, N, 0, NULL, &g, &err), &err);
    hits_reg += g.p[0] < 0.01;
  }
  char buf[160];
  snprintf(buf, sizeof buf, "bias null, %s", what);
  check_rate(buf, hits, nrep, 0.002, 0.03);
  snprintf(buf, sizeof buf, "  the same by diag_regress, intercept only");
  check_rate(buf, hits_reg, nrep, 0.002, 0.03);
  printf("     mean df %.1f, mean n_eff %.1f (theory n (1-phi)/(1+phi) = 40.4)\n", df / nrep,
         neff / nrep);
  free(y);
}

/* Mean in a mask (6 h on, 6 h off) against the rest on AR(1) noise. */
static void regime_null(gsl_rng *rng) {
  enum { N = 4000 };
  double *y = malloc(N * sizeof *y);
  unsigned char *mask = malloc(N);
  for (int t = 0; t < N; t++) mask[t] = (t / 360) % 2;
  hb_error err;
  diag_test t;
  int nrep = reps(1000), hits = 0;
  for (int i = 0; i < nrep; i++) {
    ar1(rng, 0.98, 1.0, N, y);
    knock_out(rng, 0.05, N, y);
    CHECK_OK(diag_regime_test(y, mask, N, &t, &err), &err);
    hits += t.p < 0.01;
  }
  check_rate("regime null (6 h on / off mask), AR(1) 0.98, 5 % NaN", hits, nrep, 0.002, 0.03);
  for (int s = 0; s < N; s++) mask[s] = 1;
  CHECK(diag_regime_test(y, mask, N, &t, &err) == HB_ERR_VALUE, "regime: empty complement");
  free(y), free(mask);
}

/* ---- change points -------------------------------------------------------------------- */

static void gen_cp(gsl_rng *rng, hb_int n, hb_int at, double step, double ramp, double *y) {
  ar1(rng, 0.95, 0.1, n, y);
  for (hb_int t = at; t < n; t++) y[t] += step + ramp * (double)(t - at);
}

static hb_int nearest(const diag_changepoints *cp, hb_int at) {
  hb_int best = -1;
  for (hb_int i = 0; i < cp->n_cp; i++)
    if (best < 0 || labs((long)(cp->pos[i] - at)) < labs((long)(best - at))) best = cp->pos[i];
  return best;
}

static void test_pelt(gsl_rng *rng) {
  enum { N = 14400, AT = 7777 };
  double *y = malloc(N * sizeof *y);
  hb_error err;
  diag_changepoints *cp = NULL;
  int nrep = reps(100), found = 0, extra = 0, null_hits = 0, cusum_ok = 0, cusum_null = 0;
  double max_err = 0;
  diag_cusum cs;
  for (int i = 0; i < nrep; i++) {
    gen_cp(rng, N, AT, 2.0, 0, y);
    knock_out(rng, 0.05, N, y);
    CHECK_OK(diag_cp_pelt(y, N, NULL, &cp, &err), &err);
    hb_int near = nearest(cp, AT);
    found += near >= 0 && labs((long)(near - AT)) <= 180;
    extra += cp->n_cp > 1;
    if (near >= 0) max_err = fmax(max_err, fabs((double)(near - AT)));
    if (i == 0)
      printf(
          "step: %ld changes, first at %ld (true %d), shift %.3f (true 2) p %.3g, sigma2 "
          "%.4g, penalty %.4g\n",
          (long)cp->n_cp, (long)(cp->n_cp ? cp->pos[0] : -1), AT, cp->shift.estimate_ols,
          cp->shift.p, cp->sigma2_block, cp->penalty);
    if (i == 0) CHECK(cp->n_cp >= 1 && cp->shift.p < 1e-6, "step: shift significant");
    diag_cp_destroy(&cp);
    CHECK_OK(diag_cp_cusum(y, N, NULL, &cs, &err), &err);
    cusum_ok += labs((long)(cs.pos - AT)) <= 180 && cs.p < 0.01;
  }
  check_rate("PELT +2 step found within 3 h (5 % NaN)", found, nrep, 0.95, 1.0);
  printf("     largest location error %.0f samples; replicates with extra changes: %d\n", max_err,
         extra);
  check_rate("CUSUM: the step within 3 h at p < 0.01", cusum_ok, nrep, 0.95, 1.0);
  for (int i = 0; i < nrep; i++) {
    gen_cp(rng, N, AT, 0.0, 0, y);
    CHECK_OK(diag_cp_pelt(y, N, NULL, &cp, &err), &err);
    null_hits += cp->n_cp > 0;
    diag_cp_destroy(&cp);
    CHECK_OK(diag_cp_cusum(y, N, NULL, &cs, &err), &err);
    cusum_null += cs.p < 0.05;
  }
  check_rate("PELT null (10 days AR(1) 0.95): any change reported", null_hits, nrep, 0.0, 0.05);
  check_rate("CUSUM null, p < 0.05", cusum_null, nrep, 0.0, 0.10);
  int ramp_ok = 0;
  /* 0 before, +6 K per day after: a staircase whose first step comes about half a step
   * width after the ramp's start, (6 pen / s^2)^(1/3) / 2 = 2.4 h for s = 0.25 K per hour */
  for (int i = 0; i < nrep; i++) {
    gen_cp(rng, N, AT, 0.0, 6.0 / 1440, y);
    CHECK_OK(diag_cp_pelt(y, N, NULL, &cp, &err), &err);
    ramp_ok += cp->n_cp > 0 && labs((long)(cp->pos[0] - AT)) <= 360;
    diag_cp_destroy(&cp);
  }
  check_rate("PELT: ramp of 6 K/day, first change within 6 h of its start", ramp_ok, nrep, 0.85,
             1.0);
  CHECK(diag_cp_pelt(y, 0, NULL, &cp, &err) == HB_ERR_VALUE && !cp, "PELT: empty series");
  diag_cp_destroy(&cp);
  free(y);
}

/* A day without data (blocks skipped, not filled) and a half-empty hour before the step. */
static void test_pelt_gaps(gsl_rng *rng) {
  enum { N = 14400, AT = 9000 };
  double *y = malloc(N * sizeof *y);
  hb_error err;
  diag_changepoints *cp = NULL;
  gen_cp(rng, N, AT, 1.0, 0, y);
  for (int t = 2000; t < 2000 + 1440; t++) y[t] = NAN;
  for (int t = 8880; t < 8940; t += 2) y[t] = NAN; /* 30 of 60 valid: kept at 0.5 */
  CHECK_OK(diag_cp_pelt(y, N, NULL, &cp, &err), &err);
  printf(
      "gaps: %ld blocks kept, %ld changes, first at %ld (true %d), segment means %.3f "
      "%.3f\n",
      (long)cp->n_blocks, (long)cp->n_cp, (long)(cp->n_cp ? cp->pos[0] : -1), AT, cp->seg_mean[0],
      cp->n_cp ? cp->seg_mean[1] : NAN);
  CHECK(cp->n_blocks == 240 - 24, "gaps: the empty day's 24 blocks are skipped");
  CHECK(cp->n_cp == 1 && labs((long)(cp->pos[0] - AT)) <= 60, "gaps: the step within 1 h");
  CHECK(cp->n_cp == 1 && fabs(cp->seg_mean[1] - cp->seg_mean[0] - 1) < 0.1 && cp->largest == 0 &&
            cp->shift.p < 1e-6,
        "gaps: shift 1 +- 0.1 and significant");
  diag_cp_destroy(&cp);
  diag_cp_destroy(&cp); /* NULL is fine */
  diag_cp_opts o;
  diag_cp_opts_default(&o);
  o.block = 0;
  CHECK(diag_cp_pelt(y, N, &o, &cp, &err) == HB_ERR_VALUE, "PELT: block 0");
  diag_cp_opts_default(&o);
  o.beta = -1;
  CHECK(diag_cp_pelt(y, N, &o, &cp, &err) == HB_ERR_VALUE, "PELT: beta < 0");
  diag_cusum cs;
  CHECK(diag_cp_cusum(y, 100, NULL, &cs, &err) == HB_ERR_VALUE, "CUSUM: 2 blocks");
  for (int t = 0; t < N; t++) y[t] = t < 20 ? 1.0 : NAN; /* 20 of 60: below half */
  CHECK(diag_cp_pelt(y, N, NULL, &cp, &err) == HB_ERR_VALUE, "PELT: no valid block");
  free(y);
}

int main(void) {
  quick = getenv("DIAG_TEST_QUICK") != NULL;
  /* thousands of 4000 x 6 QR factorisations: threads only spin on problems this small */
  openblas_set_num_threads(1);
  gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(rng, 20261217);
  double t0 = hb_time_s();
  test_ljung_box_exact();
  test_kolmogorov();
  test_summary_exact();
  test_regress_exact();
  test_ar_fit(rng);
  test_whiteness(rng);
  slope_null(rng, X_AR1, 0, "y AR(1) 0.98, x AR(1) 0.99, n=4000");
  slope_null(rng, X_AR1, 0.05, "same, 5 % of y NaN");
  slope_null(rng, X_DAILY, 0.05, "x daily cycle + AR(1), 5 % NaN");
  slope_power(rng, 0.08);
  bias_null(rng, 0, "AR(1) 0.98, n=4000");
  bias_null(rng, 0.05, "AR(1) 0.98, n=4000, 5 % NaN");
  regime_null(rng);
  test_pelt(rng);
  test_pelt_gaps(rng);
  printf("%.1f s\n", hb_time_s() - t0);
  gsl_rng_free(rng);
  return test_summary();
}
