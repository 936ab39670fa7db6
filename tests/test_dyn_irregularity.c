/* dynamics: track irregularity spectra and synthesis (REFERENCE.md §6).
 * (a) Chinese TB/T 3352 RMS over 2-200 m from the integral of S(n) (GSL QAGP) against the
 *     values REFERENCE §6 gives (to their digits); German S(n) = 2 pi S(Omega) checked
 *     against the closed-form integral of the vertical S(Omega).
 * (b) the piecewise Chinese fit is continuous at its break points (relative jump < 2 %).
 * (c) the mean square of a synthesised series over a track of whole periods equals
 *     sum_k S(n_k) dn (orthogonality of the cosines on the grid: exact to rounding, 1e-9
 *     asserted), and the line sum is the band integral within 1 % (midpoint rule).
 * (d) Welch periodogram (Hann, 50 % overlap, GSL radix-2 FFT, several seeds) against S(n),
 *     band means within 15 % (statistical).
 * (e) same seed -> identical series, different seed -> different; NULL outputs do not change
 *     the others.
 * (f) bad inputs return HB_ERR_VALUE with a message naming the problem. */
#include <fftw3.h>
#include <gsl/gsl_integration.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "dynamics/dynamics.h"
#include "testutil.h"

static const char *COMP[DYN_IRR_NCOMP] = {"vertical", "alignment", "cross-level", "gauge"};

typedef struct psd_ctx {
  dyn_irr_spectrum sp;
  dyn_irr_component c;
} psd_ctx;

static double psd_fn(double n, void *p) {
  const psd_ctx *q = p;
  hb_error err;
  double s;
  CHECK_OK(dyn_irr_psd(q->sp, q->c, n, &s, &err), &err);
  return s;
}

/* integral of S over [n1, n2] (m^2), break points passed to QAGP */
static double band_integral(dyn_irr_spectrum sp, dyn_irr_component c, double n1, double n2,
                            const double *brk, int nbrk) {
  double pts[8];
  int np = 0;
  pts[np++] = n1;
  for (int i = 0; i < nbrk; i++)
    if (brk[i] > n1 && brk[i] < n2) pts[np++] = brk[i];
  pts[np++] = n2;
  psd_ctx q = {sp, c};
  gsl_function f = {psd_fn, &q};
  gsl_integration_workspace *w = gsl_integration_workspace_alloc(1000);
  double v, abserr;
  int st = gsl_integration_qagp(&f, pts, (size_t)np, 0.0, 1e-10, 1000, w, &v, &abserr);
  CHECK(st == 0, "QAGP status %d", st);
  gsl_integration_workspace_free(w);
  return v;
}

/* Break points of the Chinese fit (REFERENCE §6 table), independent of the code's table. */
static const double BRK[DYN_IRR_NCOMP][3] = {
    {0.0187, 0.0474, 0.1533}, {0.0450, 0.1234}, {0.0258, 0.1163}, {0.1090, 0.2938}};
static const int NBRK[DYN_IRR_NCOMP] = {3, 2, 2, 2};

static void test_china_rms(void) {
  /* REFERENCE §6: "Implied RMS over 2-200 m: vertical 1.22 mm, alignment 0.67, cross-level
   * 0.52, gauge 0.34 mm" -> asserted to the given digits (half a unit of the last one). */
  const double want[DYN_IRR_NCOMP] = {1.22, 0.67, 0.52, 0.34};
  for (int c = 0; c < DYN_IRR_NCOMP; c++) {
    double v = band_integral(DYN_IRR_CHINA_BALLASTLESS, c, 1.0 / 200, 1.0 / 2, BRK[c], NBRK[c]);
    char what[96];
    snprintf(what, sizeof what, "(a) China %s RMS 2-200 m (mm)", COMP[c]);
    CHECK_NEAR(1e3 * sqrt(v), want[c], 0.005, what);
  }
}

/* Closed form of int A Oc^2 / ((O^2 + Or^2)(O^2 + Oc^2)) dO from O1 to O2 (partial fractions). */
static double german_v_exact(double a, double o1, double o2) {
  const double oc = 0.8246, orr = 0.0206;
  double f = a * oc * oc / (oc * oc - orr * orr);
  return f * ((atan(o2 / orr) - atan(o1 / orr)) / orr - (atan(o2 / oc) - atan(o1 / oc)) / oc);
}

static void test_german_conversion(void) {
  /* S(n) dn = S(Omega) dOmega: the integral of our S(n) over [1/120, 1] cycles/m equals the
   * closed-form integral of Zhai's S_v(Omega) over [2 pi / 120, 2 pi] rad/m (A_v from
   * REFERENCE §6); QAGP tolerance 1e-10 relative, asserted 1e-8. */
  const double av[2] = {4.032e-7, 1.080e-6};
  for (int h = 0; h < 2; h++) {
    dyn_irr_spectrum sp = h ? DYN_IRR_GERMAN_HIGH : DYN_IRR_GERMAN_LOW;
    double v = band_integral(sp, DYN_IRR_VERTICAL, 1.0 / 120, 1.0, NULL, 0);
    double w = german_v_exact(av[h], 2 * HB_PI / 120, 2 * HB_PI);
    CHECK_NEAR(v / w, 1.0, 1e-8,
               h ? "(a) German high vertical: int S(n)dn / int S(Om)dOm"
                 : "(a) German low vertical: int S(n)dn / int S(Om)dOm");
    for (int c = 0; c < DYN_IRR_NCOMP; c++) /* recorded, no published value to assert */
      printf("     German %s %s RMS 1-120 m: %.3f mm\n", h ? "high" : "low", COMP[c],
             1e3 * sqrt(band_integral(sp, c, 1.0 / 120, 1.0, NULL, 0)));
  }
}

static void test_china_continuity(void) {
  hb_error err;
  for (int c = 0; c < DYN_IRR_NCOMP; c++)
    for (int j = 0; j < NBRK[c]; j++) {
      double f = BRK[c][j], lo, hi;
      CHECK_OK(dyn_irr_psd(DYN_IRR_CHINA_BALLASTLESS, c, f * (1 - 1e-9), &lo, &err), &err);
      CHECK_OK(dyn_irr_psd(DYN_IRR_CHINA_BALLASTLESS, c, f * (1 + 1e-9), &hi, &err), &err);
      double jump = (hi - lo) / lo;
      printf("     China %s break %.4f 1/m: relative jump %+.5f\n", COMP[c], f, jump);
      CHECK(fabs(jump) < 0.02, "(b) China %s jump %.4f at %g >= 2 %%", COMP[c], jump, f);
    }
}

/* mean of x^2 over n points */
static double mean_square(const double *x, hb_int n) {
  double s = 0;
  for (hb_int i = 0; i < n; i++) s += x[i] * x[i];
  return s / (double)n;
}

/* sum_k S(n_k) dn with the midpoint lines of dyn_irr_synthesize */
static double line_sum(dyn_irr_spectrum sp, dyn_irr_component c, double n1, double n2, int nl) {
  hb_error err;
  double dn = (n2 - n1) / nl, sum = 0, s;
  for (int k = 0; k < nl; k++) {
    CHECK_OK(dyn_irr_psd(sp, c, n1 + (k + 0.5) * dn, &s, &err), &err);
    sum += s * dn;
  }
  return sum;
}

/* (c) for one spectrum: the lines n_k = n1 + (k + 1/2) dn all make whole periods over L. */
static void variance_case(const char *name, dyn_irr_opts o, double ds, hb_int npts, double n1,
                          double n2, double tol_int) {
  hb_error err;
  double *x[DYN_IRR_NCOMP];
  for (int c = 0; c < DYN_IRR_NCOMP; c++) x[c] = malloc((size_t)npts * sizeof(double));
  CHECK_OK(dyn_irr_synthesize(&o, ds, npts, x, &err), &err);
  for (int c = 0; c < DYN_IRR_NCOMP; c++) {
    double ms = mean_square(x[c], npts), ls = line_sum(o.spectrum, c, n1, n2, o.n_lines);
    double in = band_integral(o.spectrum, c, n1, n2,
                              o.spectrum == DYN_IRR_CHINA_BALLASTLESS ? BRK[c] : NULL,
                              o.spectrum == DYN_IRR_CHINA_BALLASTLESS ? NBRK[c] : 0);
    char what[128];
    snprintf(what, sizeof what, "(c) %s %s: mean square / sum S dn", name, COMP[c]);
    CHECK_NEAR(ms / ls, 1.0, 1e-9, what); /* orthogonality on whole periods: rounding only */
    snprintf(what, sizeof what, "(c) %s %s: sum S dn / int S dn", name, COMP[c]);
    CHECK_NEAR(ls / in, 1.0, tol_int, what); /* midpoint rule: -0.31 % China vertical, -0.45 %
                                              * German vertical/alignment (steep low end) */
  }
  for (int c = 0; c < DYN_IRR_NCOMP; c++) free(x[c]);
}

static void test_variance(void) {
  /* China 2-200 m: n in [0.005, 0.5], 990 lines, dn = 5e-4, n_k L = 21 + 2k for L = 4000 m. */
  dyn_irr_opts oc = {DYN_IRR_CHINA_BALLASTLESS, 2.0, 200.0, 990, 11};
  variance_case("China", oc, 0.5, 8000, 0.005, 0.5, 1e-2);
  /* German 1-120 m: n in [1/120, 1], 476 lines, dn = 1/480, n_k L = 9 + 2k for L = 960 m. */
  dyn_irr_opts og = {DYN_IRR_GERMAN_LOW, 1.0, 120.0, 476, 12};
  variance_case("German low", og, 0.5, 1920, 1.0 / 120, 1.0, 1e-2);
}

/* Welch estimate of the one-sided PSD (m^2/(cycle/m)) of x, segments of m points (power of
 * 2), Hann window, 50 % overlap, accumulated into p[0 .. m/2]; returns segments used. */
static int welch_add(const double *x, hb_int n, int m, double ds, double *p) {
  double *seg = fftw_alloc_real((size_t)m), u = 0;
  fftw_complex *X = fftw_alloc_complex((size_t)m / 2 + 1);
  fftw_plan plan = fftw_plan_dft_r2c_1d(m, seg, X, FFTW_ESTIMATE);
  for (int i = 0; i < m; i++) {
    double w = 0.5 - 0.5 * cos(2 * HB_PI * i / m);
    u += w * w;
  }
  int nseg = 0;
  for (hb_int s0 = 0; s0 + m <= n; s0 += m / 2, nseg++) {
    for (int i = 0; i < m; i++) seg[i] = x[s0 + i] * (0.5 - 0.5 * cos(2 * HB_PI * i / m));
    fftw_execute(plan);
    for (int j = 1; j < m / 2; j++) p[j] += 2.0 * ds / u * (X[j][0] * X[j][0] + X[j][1] * X[j][1]);
  }
  fftw_destroy_plan(plan);
  fftw_free(seg);
  fftw_free(X);
  return nseg;
}

static void welch_case(const char *name, dyn_irr_spectrum sp, dyn_irr_component c, int nl,
                       double lmin, double lmax, const double bands[][2], int nb) {
  enum { M = 1024, NSEED = 4 };
  const double ds = 0.5 * lmin;
  const hb_int npts = 8000;
  hb_error err;
  double *p = calloc(M / 2 + 1, sizeof *p), *buf = malloc((size_t)npts * sizeof *buf);
  int nseg = 0;
  for (int seed = 0; seed < NSEED; seed++) {
    dyn_irr_opts o = {sp, lmin, lmax, nl, 100 + (unsigned long)seed};
    double *x[DYN_IRR_NCOMP] = {NULL, NULL, NULL, NULL};
    x[c] = buf;
    CHECK_OK(dyn_irr_synthesize(&o, ds, npts, x, &err), &err);
    nseg += welch_add(buf, npts, M, ds, p);
  }
  for (int b = 0; b < nb; b++) {
    double est = 0, ref = 0, s;
    int cnt = 0;
    for (int j = 1; j < M / 2; j++) {
      double n = j / (M * ds);
      if (n < bands[b][0] || n >= bands[b][1]) continue;
      CHECK_OK(dyn_irr_psd(sp, c, n, &s, &err), &err);
      est += p[j] / nseg;
      ref += s;
      cnt++;
    }
    char what[128];
    snprintf(what, sizeof what, "(d) %s %s Welch/S, n in [%.3g, %.3g) (%d bins)", name, COMP[c],
             bands[b][0], bands[b][1], cnt);
    CHECK_NEAR(est / ref, 1.0, 0.15, what); /* statistical: 4 seeds x 14 segments */
  }
  free(p);
  free(buf);
}

static void test_periodogram(void) {
  const double bc[3][2] = {{0.01, 0.02}, {0.05, 0.1}, {0.2, 0.45}};
  welch_case("China", DYN_IRR_CHINA_BALLASTLESS, DYN_IRR_VERTICAL, 990, 2.0, 200.0, bc, 3);
  welch_case("China", DYN_IRR_CHINA_BALLASTLESS, DYN_IRR_GAUGE, 990, 2.0, 200.0, bc, 3);
  const double bg[3][2] = {{0.02, 0.04}, {0.1, 0.2}, {0.4, 0.9}};
  welch_case("German high", DYN_IRR_GERMAN_HIGH, DYN_IRR_CROSS_LEVEL, 600, 1.0, 120.0, bg, 3);
}

static void test_seeds(void) {
  enum { N = 2000 };
  hb_error err;
  static double a[DYN_IRR_NCOMP][N], b[DYN_IRR_NCOMP][N], v[N];
  double *xa[DYN_IRR_NCOMP], *xb[DYN_IRR_NCOMP];
  for (int c = 0; c < DYN_IRR_NCOMP; c++) xa[c] = a[c], xb[c] = b[c];
  dyn_irr_opts o = {DYN_IRR_CHINA_BALLASTLESS, 0.0, 0.0, 200, 42};
  CHECK_OK(dyn_irr_synthesize(&o, 0.25, N, xa, &err), &err);
  CHECK_OK(dyn_irr_synthesize(&o, 0.25, N, xb, &err), &err);
  CHECK(memcmp(a, b, sizeof a) == 0, "(e) same seed gives different series");
  printf("ok?  (e) same seed 42 twice: series bitwise %s\n",
         memcmp(a, b, sizeof a) == 0 ? "identical" : "DIFFERENT");
  o.seed = 43;
  CHECK_OK(dyn_irr_synthesize(&o, 0.25, N, xb, &err), &err);
  for (int c = 0; c < DYN_IRR_NCOMP; c++) {
    double d = 0;
    for (int i = 0; i < N; i++) d = fmax(d, fabs(a[c][i] - b[c][i]));
    printf("     (e) %s seed 42 vs 43: max |dx| = %.3g mm\n", COMP[c], 1e3 * d);
    CHECK(d > 1e-5, "(e) %s: seeds 42 and 43 differ by only %g m", COMP[c], d);
  }
  double *only[DYN_IRR_NCOMP] = {NULL, NULL, NULL, v}; /* gauge alone, seed 42 */
  o.seed = 42;
  CHECK_OK(dyn_irr_synthesize(&o, 0.25, N, only, &err), &err);
  CHECK(memcmp(v, a[DYN_IRR_GAUGE], sizeof v) == 0, "(e) NULL outputs changed the gauge");
}

static void expect_error(int rc, const hb_error *err, const char *needle, const char *what) {
  int ok = rc == HB_ERR_VALUE && strstr(err->msg, needle) != NULL;
  printf("%s (f) %-40s rc %d: %s\n", ok ? "ok  " : "FAIL", what, rc, err->msg);
  CHECK(ok, "(f) %s", what);
}

static void test_errors(void) {
  hb_error err;
  double x0[16], *x[DYN_IRR_NCOMP] = {x0, NULL, NULL, NULL}, s;
  dyn_irr_opts o = {DYN_IRR_CHINA_BALLASTLESS, 200.0, 2.0, 100, 1};
  expect_error(dyn_irr_synthesize(&o, 0.25, 16, x, &err), &err, "lambda_min < lambda_max",
               "lambda_min >= lambda_max");
  o.lambda_min_m = o.lambda_max_m = 5.0;
  expect_error(dyn_irr_synthesize(&o, 0.25, 16, x, &err), &err, "lambda_min < lambda_max",
               "lambda_min == lambda_max");
  o = (dyn_irr_opts){DYN_IRR_CHINA_BALLASTLESS, 2.0, 200.0, 100, 1};
  expect_error(dyn_irr_synthesize(&o, 1.5, 16, x, &err), &err, "Nyquist", "ds > lambda_min/2");
  o.n_lines = 1;
  expect_error(dyn_irr_synthesize(&o, 0.25, 16, x, &err), &err, "n_lines = 1", "N < 2");
  o.n_lines = 100;
  o.spectrum = (dyn_irr_spectrum)7;
  expect_error(dyn_irr_synthesize(&o, 0.25, 16, x, &err), &err, "unknown spectrum",
               "unknown spectrum");
  expect_error(dyn_irr_psd(DYN_IRR_GERMAN_LOW, DYN_IRR_VERTICAL, 0.0, &s, &err), &err,
               "must be finite and > 0", "psd at n = 0");
  expect_error(dyn_irr_psd(DYN_IRR_GERMAN_LOW, (dyn_irr_component)4, 0.1, &s, &err), &err,
               "unknown component", "unknown component");
}

int main(void) {
  test_china_rms();
  test_german_conversion();
  test_china_continuity();
  test_variance();
  test_periodogram();
  test_seeds();
  test_errors();
  return test_summary();
}
