/* Track irregularity: PSDs and random-phase synthesis (REFERENCE.md §6).
 *
 * China, TB/T 3352-2014 ballastless track (coefficients as in REFERENCE §6):
 *   S(f) = A_j / f^k_j  mm^2/(1/m), piece j chosen by the break points f_1 < f_2 < ...
 *   SI: S(n) = 1e-6 S(f = n)  m^2/(cycle/m).
 * Germany, high-speed track, low / high interference (Zhai, Vehicle-Track Coupled Dynamics,
 * 2020, §2 "track irregularity"; REFERENCE §6), Omega in rad/m:
 *   vertical     S_v = A_v Om_c^2 / ((Om^2 + Om_r^2)(Om^2 + Om_c^2))          m^2/(rad/m)
 *   alignment    S_a = A_a Om_c^2 / ((Om^2 + Om_r^2)(Om^2 + Om_c^2))          m^2/(rad/m)
 *   cross-level  S_c = (A_v / b^2) Om_c^2 Om^2 / ((Om^2+Om_r^2)(Om^2+Om_c^2)(Om^2+Om_s^2))
 *                                                                     rad^2/(rad/m), angle
 *   gauge        S_g = A_g Om_c^2 Om^2 / ((Om^2+Om_r^2)(Om^2+Om_c^2)(Om^2+Om_s^2))
 *                                                                       m^2/(rad/m)
 *   b = 0.75 m half the distance between the rail contact points. One-sided in Omega, so
 *   S(n) dn = S(Omega) dOmega with Omega = 2 pi n: S(n) = 2 pi S(Omega). The cross-level angle
 *   theta = dh / (2b) becomes the rail height difference: S_dh = (2b)^2 S_c.
 * Synthesis: x(s) = sum_k sqrt(2 S(n_k) dn) cos(2 pi n_k s + phi_k) (REFERENCE §6), each
 * cosine of amplitude a carrying variance a^2 / 2 = S(n_k) dn.
 * Sources: docs/references.md. */
#include <gsl/gsl_rng.h>
#include <math.h>
#include <stdlib.h>

#include "dynamics/dynamics.h"

/* ---- China: piecewise power law, up to 4 pieces (REFERENCE §6 table) ---- */
typedef struct china_fit {
  int npiece;
  double brk[3]; /* break frequencies (1/m), npiece - 1 of them */
  double a[4];   /* mm^2/(1/m) * (1/m)^k */
  double k[4];
} china_fit;

static const china_fit CHINA[DYN_IRR_NCOMP] = {
    {4,
     {0.0187, 0.0474, 0.1533},
     {1.0544e-5, 3.5588e-3, 1.9784e-2, 3.9488e-4},
     {3.3891, 1.9271, 1.3643, 3.4516}},                                                 /* v */
    {3, {0.0450, 0.1234}, {3.9513e-3, 1.1047e-2, 7.5633e-4}, {1.8670, 1.5354, 2.8171}}, /* a */
    {3, {0.0258, 0.1163}, {3.6148e-3, 4.3685e-2, 4.5867e-3}, {1.7278, 1.0461, 2.0939}}, /* c */
    {3, {0.1090, 0.2938}, {5.4978e-2, 5.0701e-3, 1.8778e-4}, {0.8282, 1.9037, 4.5948}}, /* g */
};

/* ---- Germany: Zhai (2020) table of the German high-speed spectra ----
 * Omega_c, Omega_r, Omega_s, A_v, A_a: REFERENCE §6. A_g (gauge) is not in REFERENCE: the
 * values 0.532e-7 / 1.032e-7 m rad are those of the table as commonly reproduced after Zhai;
 * the form of the cross-level and gauge PSDs (extra Omega^2 / (Omega^2 + Omega_s^2), b the
 * half contact-point distance) was confirmed against a secondary source only. */
typedef struct german_fit {
  double a_v, a_a, a_g; /* m rad (A_v, A_a, A_g) */
} german_fit;

static const double GERMAN_OMC = 0.8246, GERMAN_OMR = 0.0206, GERMAN_OMS = 0.4380; /* rad/m */
static const double GERMAN_B_M = 0.75; /* half the contact-point distance */
static const german_fit GERMAN[2] = {
    {4.032e-7, 2.119e-7, 0.532e-7}, /* low interference */
    {1.080e-6, 6.125e-7, 1.032e-7}, /* high interference */
};

static double china_psd_si(dyn_irr_component c, double f) {
  const china_fit *p = &CHINA[c];
  int j = 0;
  while (j < p->npiece - 1 && f >= p->brk[j]) j++;
  return 1e-6 * p->a[j] * pow(f, -p->k[j]);
}

static double german_psd_si(const german_fit *g, dyn_irr_component c, double n) {
  double om = 2.0 * HB_PI * n, o2 = om * om;
  double oc2 = GERMAN_OMC * GERMAN_OMC, base = oc2 / ((o2 + GERMAN_OMR * GERMAN_OMR) * (o2 + oc2));
  double hp = o2 / (o2 + GERMAN_OMS * GERMAN_OMS); /* the extra factor of cross-level, gauge */
  double s_om;
  switch (c) {
    case DYN_IRR_VERTICAL:
      s_om = g->a_v * base;
      break;
    case DYN_IRR_ALIGNMENT:
      s_om = g->a_a * base;
      break;
    case DYN_IRR_CROSS_LEVEL: /* angle (A_v / b^2) -> height difference: times (2b)^2 */
      s_om = 4.0 * GERMAN_B_M * GERMAN_B_M * (g->a_v / (GERMAN_B_M * GERMAN_B_M)) * base * hp;
      break;
    default:
      s_om = g->a_g * base * hp;
      break;
  }
  return 2.0 * HB_PI * s_om; /* per rad/m -> per cycle/m */
}

static int check_kind(dyn_irr_spectrum sp, dyn_irr_component c, hb_error *err) {
  if ((int)sp < DYN_IRR_CHINA_BALLASTLESS || (int)sp > DYN_IRR_GERMAN_HIGH)
    return hb_fail(err, HB_ERR_VALUE,
                   "dyn_irr: unknown spectrum %d (0 China, 1 German low, "
                   "2 German high)",
                   (int)sp);
  if ((int)c < 0 || (int)c >= DYN_IRR_NCOMP)
    return hb_fail(err, HB_ERR_VALUE,
                   "dyn_irr: unknown component %d (0 vertical, "
                   "1 alignment, 2 cross-level, 3 gauge)",
                   (int)c);
  return HB_OK;
}

int dyn_irr_band_default(dyn_irr_spectrum sp, double *lambda_min_m, double *lambda_max_m,
                         hb_error *err) {
  HB_CALL(check_kind(sp, DYN_IRR_VERTICAL, err));
  int china = sp == DYN_IRR_CHINA_BALLASTLESS;
  *lambda_min_m = china ? 2.0 : 1.0;
  *lambda_max_m = china ? 200.0 : 120.0;
  return HB_OK;
}

int dyn_irr_psd(dyn_irr_spectrum sp, dyn_irr_component c, double n_cyc_m, double *s_m2_cyc,
                hb_error *err) {
  HB_CALL(check_kind(sp, c, err));
  if (!(n_cyc_m > 0.0) || !isfinite(n_cyc_m))
    return hb_fail(err, HB_ERR_VALUE,
                   "dyn_irr_psd: spatial frequency %g cycles/m must be "
                   "finite and > 0",
                   n_cyc_m);
  *s_m2_cyc = sp == DYN_IRR_CHINA_BALLASTLESS ? china_psd_si(c, n_cyc_m)
                                              : german_psd_si(&GERMAN[sp - 1], c, n_cyc_m);
  return HB_OK;
}

/* Band and sampling checks; fills the band edges in cycles/m. */
static int check_opts(const dyn_irr_opts *o, double ds_m, hb_int n_points, double *n_min,
                      double *n_max, hb_error *err) {
  HB_CALL(check_kind(o->spectrum, DYN_IRR_VERTICAL, err));
  double lmin = o->lambda_min_m, lmax = o->lambda_max_m;
  if (lmin == 0.0 && lmax == 0.0) HB_CALL(dyn_irr_band_default(o->spectrum, &lmin, &lmax, err));
  if (!(lmin > 0.0) || !(lmin < lmax) || !isfinite(lmax))
    return hb_fail(err, HB_ERR_VALUE,
                   "dyn_irr_synthesize: wavelength band [%g, %g] m needs "
                   "0 < lambda_min < lambda_max",
                   lmin, lmax);
  if (o->n_lines < 2)
    return hb_fail(err, HB_ERR_VALUE, "dyn_irr_synthesize: n_lines = %d, need >= 2", o->n_lines);
  if (!(ds_m > 0.0) || !isfinite(ds_m))
    return hb_fail(err, HB_ERR_VALUE, "dyn_irr_synthesize: step ds = %g m must be > 0", ds_m);
  if (ds_m > 0.5 * lmin)
    return hb_fail(err, HB_ERR_VALUE,
                   "dyn_irr_synthesize: step ds = %g m too coarse for "
                   "lambda_min = %g m (Nyquist: ds <= lambda_min / 2 = %g m)",
                   ds_m, lmin, 0.5 * lmin);
  if (n_points < 1)
    return hb_fail(err, HB_ERR_VALUE, "dyn_irr_synthesize: n_points = %lld, need >= 1",
                   (long long)n_points);
  *n_min = 1.0 / lmax;
  *n_max = 1.0 / lmin;
  return HB_OK;
}

#define IRR_RESEED 128 /* points between exact re-evaluations of the rotated phasors */

/* x_i = sum_k amp_k cos(2 pi n_k s_i + phi_k) for one component. Each line's phasor
 * amp_k e^{i(w_k i + phi_k)} is advanced by the rotation e^{i w_k} (one complex multiply,
 * vectorised over the lines) instead of a cos per point and line, and re-evaluated exactly
 * every IRR_RESEED points, so the rounding of the rotations stays below ~1e-14 relative.
 * ws: 4 nl scratch values. */
HB_HOT_CLONES static void add_cosines(const double *amp, const double *nk, const double *phi,
                                      int nl, double ds_m, hb_int n_points, double *ws, double *x) {
  double *re = ws, *im = ws + nl, *cw = ws + 2 * nl, *sw = ws + 3 * nl;
  for (int k = 0; k < nl; k++) {
    double w = 2.0 * HB_PI * nk[k] * ds_m;
    cw[k] = cos(w), sw[k] = sin(w);
  }
  for (hb_int i0 = 0; i0 < n_points; i0 += IRR_RESEED) {
    hb_int i1 = n_points - i0 < IRR_RESEED ? n_points : i0 + IRR_RESEED;
    for (int k = 0; k < nl; k++) {
      double a = 2.0 * HB_PI * nk[k] * ds_m * (double)i0 + phi[k];
      re[k] = amp[k] * cos(a), im[k] = amp[k] * sin(a);
    }
    for (hb_int i = i0; i < i1; i++) {
      double sum[4] = {0.0, 0.0, 0.0, 0.0};
      int k = 0;
      for (; k + 4 <= nl; k += 4)
        for (int l = 0; l < 4; l++) sum[l] += re[k + l];
      for (; k < nl; k++) sum[0] += re[k];
      x[i] = (sum[0] + sum[1]) + (sum[2] + sum[3]);
      for (k = 0; k < nl; k++) {
        double r = re[k] * cw[k] - im[k] * sw[k];
        im[k] = re[k] * sw[k] + im[k] * cw[k], re[k] = r;
      }
    }
  }
}

int dyn_irr_synthesize(const dyn_irr_opts *o, double ds_m, hb_int n_points,
                       double *x[DYN_IRR_NCOMP], hb_error *err) {
  double n_min = 0.0, n_max = 0.0;
  HB_CALL(check_opts(o, ds_m, n_points, &n_min, &n_max, err));
  int nl = o->n_lines, rc = HB_OK;
  double dn = (n_max - n_min) / nl;
  double *buf = hb_calloc((size_t)nl * 7, sizeof *buf, err);
  gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
  if (!buf || !r) {
    rc = buf ? hb_fail(err, HB_ERR_MEM, "dyn_irr_synthesize: gsl_rng_alloc failed") : HB_ERR_MEM;
    goto done;
  }
  gsl_rng_set(r, o->seed);
  double *amp = buf, *nk = buf + nl, *phi = buf + 2 * nl;
  for (int c = 0; c < DYN_IRR_NCOMP; c++) {
    for (int k = 0; k < nl; k++) { /* draw every phase, so outputs do not depend on NULLs */
      nk[k] = n_min + (k + 0.5) * dn;
      phi[k] = 2.0 * HB_PI * gsl_rng_uniform(r);
      double s;
      HB_TRY(dyn_irr_psd(o->spectrum, (dyn_irr_component)c, nk[k], &s, err));
      amp[k] = sqrt(2.0 * s * dn);
    }
    if (x[c]) add_cosines(amp, nk, phi, nl, ds_m, n_points, buf + 3 * nl, x[c]);
  }
done:
  gsl_rng_free(r);
  free(buf);
  return rc;
}
