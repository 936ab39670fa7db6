/* dyn_envelope — resonance demodulation of a vibration signal (dynamics.h §vibration):
 * amplitude spectrum, band-passed Hilbert envelope, peak search.
 *
 * Envelope (seed 004 §3.1, "resonance demodulation"): with X_k the DFT of x (k = 0..n-1),
 * the analytic signal of x band-passed to [f_lo, f_hi] is a = IDFT(A), A_k = 2 X_k for
 * the positive lines 0 < k < n/2 inside the band, A_0 = X_0 and A_{n/2} = X_{n/2} when the
 * band holds them, 0 elsewhere (negative lines, outside the band). Re a = x_b, Im a = H[x_b]
 * (the Hilbert transform), envelope |a|. The band pass is an ideal (brick-wall) filter of
 * the periodic record.
 * Spectrum: Hann window w_i = (1 - cos(2 pi i / n))/2, amp_k = 2 |X_k| / sum w.
 * Sources: docs/references.md. */
#include <fftw3.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "dynamics/dynamics.h"

static int check_n(long n, const char *what, hb_error *err) {
  if (n < 8 || n > 2147483647L)
    return hb_fail(err, HB_ERR_VALUE, "%s: %ld samples (need 8 .. 2^31 - 1)", what, n);
  return HB_OK;
}

int dyn_amplitude_spectrum(const double *x, long n, double *amp, hb_error *err) {
  HB_CALL(check_n(n, "spectrum", err));
  double *d = fftw_alloc_real((size_t)n);
  fftw_complex *X = fftw_alloc_complex((size_t)n / 2 + 1);
  fftw_plan plan = d && X ? fftw_plan_dft_r2c_1d((int)n, d, X, FFTW_ESTIMATE) : NULL;
  if (!plan) {
    fftw_free(d), fftw_free(X);
    return hb_fail(err, HB_ERR_MEM, "spectrum: no FFTW plan for %ld samples", n);
  }
  double mean = 0, wsum = 0;
  for (long i = 0; i < n; i++) mean += x[i] / n;
  for (long i = 0; i < n; i++) {
    double w = 0.5 * (1 - cos(2 * HB_PI * i / n));
    d[i] = w * (x[i] - mean);
    wsum += w;
  }
  fftw_execute(plan);
  for (long k = 0; k <= n / 2; k++) amp[k] = 2 * hypot(X[k][0], X[k][1]) / wsum;
  fftw_destroy_plan(plan);
  fftw_free(d);
  fftw_free(X);
  return HB_OK;
}

int dyn_envelope(const double *x, long n, double fs_hz, double lo_hz, double hi_hz, double *env,
                 double *hilbert, hb_error *err) {
  HB_CALL(check_n(n, "envelope", err));
  if (!(fs_hz > 0 && lo_hz < hi_hz))
    return hb_fail(err, HB_ERR_VALUE, "envelope: fs = %g Hz, band [%g, %g] Hz (need fs > 0, "
                   "lo < hi)", fs_hz, lo_hz, hi_hz);
  double *d = fftw_alloc_real((size_t)n);
  fftw_complex *X = fftw_alloc_complex((size_t)n / 2 + 1), *a = fftw_alloc_complex((size_t)n);
  fftw_plan fwd = NULL, inv = NULL;
  if (d && X && a) {
    fwd = fftw_plan_dft_r2c_1d((int)n, d, X, FFTW_ESTIMATE);
    inv = fftw_plan_dft_1d((int)n, a, a, FFTW_BACKWARD, FFTW_ESTIMATE);
  }
  int rc = HB_OK;
  if (!fwd || !inv) {
    rc = hb_fail(err, HB_ERR_MEM, "envelope: no FFTW plan for %ld samples", n);
    goto done;
  }
  memcpy(d, x, (size_t)n * sizeof *d);
  fftw_execute(fwd);
  memset(a, 0, (size_t)n * sizeof *a);
  double df = fs_hz / n;
  for (long k = 0; k <= n / 2; k++) {
    double f = k * df;
    if (f < lo_hz || f > hi_hz) continue;
    double g = k == 0 || 2 * k == n ? 1.0 : 2.0; /* DC and Nyquist are their own mirror */
    a[k][0] = g * X[k][0] / n, a[k][1] = g * X[k][1] / n;
  }
  fftw_execute(inv);
  for (long i = 0; i < n; i++) env[i] = hypot(a[i][0], a[i][1]);
  for (long i = 0; hilbert && i < n; i++) hilbert[i] = a[i][1];
done:
  if (fwd) fftw_destroy_plan(fwd);
  if (inv) fftw_destroy_plan(inv);
  fftw_free(d), fftw_free(X), fftw_free(a);
  return rc;
}

int dyn_spectrum_peak_near(const double *amp, long nlines, double df_hz, double f_hz,
                           double tol_rel, dyn_peak *pk) {
  memset(pk, 0, sizeof *pk);
  if (!(df_hz > 0 && f_hz > 0)) return 0;
  double half = fmax(tol_rel * f_hz, df_hz); /* at least one line each side */
  long k0 = (long)ceil((f_hz - half) / df_hz), k1 = (long)floor((f_hz + half) / df_hz);
  if (k0 < 1) k0 = 1;
  if (k1 > nlines - 2) k1 = nlines - 2;
  long best = -1;
  for (long k = k0; k <= k1; k++)
    if (amp[k] > amp[k - 1] && amp[k] >= amp[k + 1] && (best < 0 || amp[k] > amp[best])) best = k;
  if (best < 0) return 0;
  /* Hann window, one tone at k + d: |X_{k+1}| / |X_k| = (1 + d) / (2 - d) (d >= 0, towards
   * the larger neighbour), and the line reads A W(d), W(d) = sinc(d) / (1 - d^2) */
  int right = amp[best + 1] >= amp[best - 1];
  double r = (right ? amp[best + 1] : amp[best - 1]) / amp[best];
  double d = (2 * r - 1) / (1 + r), w = 1;
  if (d < 0) d = 0;
  if (d > 0.5) d = 0.5;
  if (d > 0) w = sin(HB_PI * d) / (HB_PI * d) / (1 - d * d);
  pk->f_hz = (best + (right ? d : -d)) * df_hz;
  pk->amp = amp[best] / w;
  return 1;
}

static int cmp_double(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

double dyn_spectrum_median(const double *amp, long nlines, double df_hz, double f_lo_hz,
                           double f_hi_hz) {
  long k0 = (long)ceil(f_lo_hz / df_hz), k1 = (long)floor(f_hi_hz / df_hz);
  if (k0 < 0) k0 = 0;
  if (k1 > nlines - 1) k1 = nlines - 1;
  if (k1 < k0) return NAN;
  long m = k1 - k0 + 1;
  double *v = malloc((size_t)m * sizeof *v);
  if (!v) return NAN;
  memcpy(v, amp + k0, (size_t)m * sizeof *v);
  qsort(v, (size_t)m, sizeof *v, cmp_double);
  double med = m % 2 ? v[m / 2] : 0.5 * (v[m / 2 - 1] + v[m / 2]);
  free(v);
  return med;
}
