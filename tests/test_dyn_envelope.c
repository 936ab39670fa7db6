/* dynamics: the envelope analysis of dyn_envelope.c (issue 16) against analytic signals.
 *   1. Hilbert of cos is sin: x = cos(2 pi f t) over whole periods, full band: Im a = sin,
 *      |a| = 1 (to 1e-12);
 *   2. an amplitude-modulated carrier x = (1 + m cos 2 pi f_m t) cos 2 pi f_c t plus a strong
 *      low-frequency tone outside the band: band-passed around f_c, the envelope is
 *      1 + m cos 2 pi f_m t (to 1e-9; every tone on a line of the record), its spectrum
 *      has the line f_m of amplitude m (Hann scaling, to 1e-9) and nothing above 1e-9 at
 *      2 f_m; without the band pass the tone spoils it (|error| > 0.1);
 *   3. the amplitude spectrum of a sine of amplitude A on a line reads A; off the lines
 *      (k + 0.3 of a line) dyn_spectrum_peak_near finds its frequency within 1e-6 lines
 *      and its amplitude within 1e-6 (the Hann two-line ratio); no peak in a
 *      window without one; dyn_spectrum_median of a flat spectrum is its level;
 *   4. errors: fewer than 8 samples, an empty band. */
#include <string.h>

#include "dynamics/dynamics.h"
#include "testutil.h"

#define N 8192
#define FS 8192.0 /* 1 Hz lines */

static void test_hilbert_cos(void) {
  static double x[N], env[N], h[N];
  hb_error err;
  double f = 37, worst_h = 0, worst_e = 0;
  for (int i = 0; i < N; i++) x[i] = cos(2 * HB_PI * f * i / FS);
  CHECK_OK(dyn_envelope(x, N, FS, 0, FS, env, h, &err), &err);
  for (int i = 0; i < N; i++) {
    worst_h = fmax(worst_h, fabs(h[i] - sin(2 * HB_PI * f * i / FS)));
    worst_e = fmax(worst_e, fabs(env[i] - 1));
  }
  CHECK_NEAR(worst_h, 0, 1e-12, "1. max |H[cos] - sin|");
  CHECK_NEAR(worst_e, 0, 1e-12, "1. max ||a| - 1| (cos)");
}

static void test_am(void) {
  static double x[N], env[N], amp[N / 2 + 1];
  hb_error err;
  double fc = 1500, fm = 61, m = 0.4, ftone = 120, worst = 0;
  for (int i = 0; i < N; i++) {
    double t = i / FS;
    x[i] = (1 + m * cos(2 * HB_PI * fm * t)) * cos(2 * HB_PI * fc * t) +
           20 * cos(2 * HB_PI * ftone * t);
  }
  CHECK_OK(dyn_envelope(x, N, FS, 1000, 2000, env, NULL, &err), &err);
  for (int i = 0; i < N; i++)
    worst = fmax(worst, fabs(env[i] - (1 + m * cos(2 * HB_PI * fm * i / FS))));
  CHECK_NEAR(worst, 0, 1e-9, "2. max |envelope - (1 + m cos)| (band 1-2 kHz)");
  CHECK_OK(dyn_amplitude_spectrum(env, N, amp, &err), &err);
  CHECK_NEAR(amp[61], m, 1e-9, "2. envelope spectrum at f_m = m");
  CHECK_NEAR(amp[122], 0, 1e-9, "2. envelope spectrum at 2 f_m");
  dyn_peak pk;
  CHECK(dyn_spectrum_peak_near(amp, N / 2 + 1, 1.0, fm, 0.01, &pk) == 1, "peak at f_m found");
  CHECK_NEAR(pk.f_hz, fm, 1e-6, "2. peak frequency (on a line)");
  /* the full band keeps the 20x tone: the envelope is not the modulation */
  CHECK_OK(dyn_envelope(x, N, FS, 0, FS, env, NULL, &err), &err);
  worst = 0;
  for (int i = 0; i < N; i++)
    worst = fmax(worst, fabs(env[i] - (1 + m * cos(2 * HB_PI * fm * i / FS))));
  printf("  without the band pass: max |envelope - (1 + m cos)| = %.3g\n", worst);
  CHECK(worst > 0.1, "the band pass matters (%g)", worst);
}

static void test_peaks(void) {
  static double x[N], amp[N / 2 + 1];
  hb_error err;
  double a = 2.5;
  for (int i = 0; i < N; i++) x[i] = a * sin(2 * HB_PI * 200 * i / FS);
  CHECK_OK(dyn_amplitude_spectrum(x, N, amp, &err), &err);
  CHECK_NEAR(amp[200], a, 1e-9, "3. sine on a line reads A");
  double f = 283.3;
  for (int i = 0; i < N; i++) x[i] = a * sin(2 * HB_PI * f * i / FS + 0.7);
  CHECK_OK(dyn_amplitude_spectrum(x, N, amp, &err), &err);
  dyn_peak pk;
  CHECK(dyn_spectrum_peak_near(amp, N / 2 + 1, 1.0, 283.0, 0.01, &pk) == 1, "off-line peak");
  CHECK_NEAR(pk.f_hz, f, 1e-6, "3. interpolated frequency, off a line (Hz = lines)");
  CHECK_NEAR(pk.amp / a, 1, 1e-6, "3. interpolated amplitude / A");
  printf("  raw line amplitude %.4f of %.4f (Hann scalloping)\n", amp[283], a);
  CHECK(dyn_spectrum_peak_near(amp, N / 2 + 1, 1.0, 1000.0, 0.01, &pk) == 0,
        "no peak near 1000 Hz");
  for (int k = 0; k <= N / 2; k++) amp[k] = 0.5;
  CHECK_NEAR(dyn_spectrum_median(amp, N / 2 + 1, 1.0, 10, 500), 0.5, 0, "3. median of flat");
}

static void test_errors(void) {
  double x[8] = {0}, env[8];
  hb_error err;
  CHECK(dyn_envelope(x, 7, 100, 0, 50, env, NULL, &err) == HB_ERR_VALUE, "7 samples");
  printf("  %s\n", err.msg);
  CHECK(strstr(err.msg, "7 samples") != NULL, "message names the count");
  CHECK(dyn_envelope(x, 8, 100, 50, 50, env, NULL, &err) == HB_ERR_VALUE, "empty band");
  printf("  %s\n", err.msg);
  CHECK(dyn_amplitude_spectrum(x, 4, env, &err) == HB_ERR_VALUE, "spectrum of 4 samples");
}

int main(void) {
  test_hilbert_cos();
  test_am();
  test_peaks();
  test_errors();
  return test_summary();
}
