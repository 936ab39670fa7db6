/* heat_friction — SKF frictional moment of one tapered roller row (SKF Rolling bearings
 * catalogue 2016, pp. 100-106; REFERENCE §8; seed 003 eqs. (5)-(16)) and Palmgren's older
 * model in REFERENCE §8's form (M0 as seed 000 eq. (9); M1 = f1 P1 d_m, P1 = max(2 Y F_a, F_r)).
 * Seed 000 eqs. (10)-(11) print M1 = 2 f1 Y F_r D_m and a separate M2 = f2 F_a D_m with no
 * value of f2: the axial factor Y multiplies the radial load there, which is not Palmgren's
 * equivalent load, so hotbox follows REFERENCE §8 and has no M2.
 *
 * Symbols -> variables: n (r/min) n_rpm, nu (mm^2/s) nu, d, D, d_m, d_s (mm) from
 * heat_row_geometry, F_r, F_a (N) fr, fa, M (N mm) internally, N m at the interface. All
 * unit conversion is in to_catalogue() and MM_TO_M_MOMENT.
 *
 * Seed 003 against the catalogue:
 * - eq. (8) writes (2 n R_m)^1.28 = (n d_m)^1.28 and eq. (14) 5.2e-8 (n nu)^1.4 R_m =
 *   2.6e-8 (n nu)^1.4 d_m: the same factors as the catalogue. We use d_m and k_bl = 2.6e-8.
 * - eq. (9) uses the raceway radii R_iex, R_oin where the catalogue uses the bore d and the
 *   outside diameter D; the geometry takes whichever the caller passes (default d, D).
 * - eq. (11): where the catalogue's G_rr, G_sl use the single-row bearing's constant axial
 *   load factor Y (0.4 cot alpha for tapered rollers), seed 003 uses gamma_b = 1.6 or 2.3
 *   chosen by F_am/F_rm <= e = 0.43 on the mean loads. Those are the Y1 / Y2 factors of the
 *   catalogue's equivalent dynamic load of paired / double-row tapered roller bearings
 *   (Y1 = 0.45 cot alpha, Y2 = 0.67 cot alpha, e = 1.5 tan alpha: 1.57, 2.34 and 0.43 for
 *   alpha = 16 deg), not the friction model's Y; for the 10 deg cup of the mesh's bearing the
 *   catalogue would give Y = 2.27 and e = 0.26. Each tapered row carries its induced thrust
 *   (~0.22 F_r for the 10 deg cup: the rollers' contact angle turns part of every roller load
 *   axial, reacted by the other row), so F_a != 0 and the rules differ: seed003's 1.6 against
 *   the catalogue's 2.27 is x0.7 on the axial term, about x0.87 on G_rr. The default is the
 *   catalogue's (HEAT_AXIAL_INDUCED): F_a of each row as the dynamics gives it, Y = 0.4 cot
 *   alpha; seed003 and none (F_a = 0) are alternatives (friction.ini).
 * - eq. (13): mu_EHL = 0.05 is the catalogue's general value for mineral oils; for tapered
 *   roller bearings the catalogue gives 0.002, our default (REFERENCE §8).
 * - eq. (5): P = M V/(3.6 R) is M omega with omega the axle speed.
 * Sources: docs/references.md. */
#include <math.h>
#include <string.h>

#include "heat/heat_impl.h"

#define DEG (HB_PI / 180.0)
#define MM_TO_M_MOMENT 1e-3 /* N mm -> N m */

void heat_friction_params_default(heat_friction_params *p) {
  memset(p, 0, sizeof *p);
  p->r1 = 2.31e-6; /* SKF 2016, tapered roller bearings, all series but 330 */
  p->r2 = 10.9;
  p->s1 = 0.019;
  p->s2 = 2.0;
  p->k_ish = 1.84e-9;
  p->k_rs = 6e-8; /* grease and low-level oil */
  p->k_z = 6.0;   /* tapered roller bearings */
  p->k_bl = 2.6e-8;
  p->mu_bl = 0.15;
  p->mu_ehl = 0.002;
  p->axial_rule = HEAT_AXIAL_INDUCED;
  p->axial_e = 0.43;
  p->axial_y1 = 1.6;
  p->axial_y2 = 2.3;
  p->axial_y = 0.0;
  p->viscosity_at = HEAT_NU_OUTER_RING;
  p->friction_scale = 1.0;
  p->band_r1_low = 1.76e-6;  /* SKF 2016, tapered roller series 302 */
  p->band_r1_high = 2.71e-6; /* series 330 */
  p->band_r2_low = 10.9;
  p->band_r2_high = 11.3;  /* series 330 */
  p->band_s1_low = 0.010;  /* series 330 */
  p->band_s1_high = 0.019; /* all other series */
  p->seal_ks1 = 0.0;
  p->seal_beta = 2.0;
  p->seal_ks2 = 0.0;
  p->flange_fraction = 0.8;
  p->azimuth_exponent = 0.31;
  p->palmgren_f0 = 6.0;
  p->palmgren_f1 = 0.0004;
}

void heat_friction_band_params(const heat_friction_params *p, int high, heat_axial_rule rule,
                               heat_friction_params *out) {
  *out = *p;
  out->r1 = high ? p->band_r1_high : p->band_r1_low;
  out->r2 = high ? p->band_r2_high : p->band_r2_low;
  out->s1 = high ? p->band_s1_high : p->band_s1_low;
  out->axial_rule = rule;
}

void heat_row_geometry_default(heat_row_geometry *g) {
  memset(g, 0, sizeof *g);
  g->bore_m = 130e-3;
  g->outer_diameter_m = 230e-3;
  g->pitch_diameter_m = 180.5e-3;
  g->seal_diameter_m = 150e-3;
  g->alpha_inner_rad = 7.75 * DEG;
  g->alpha_outer_rad = 10.0 * DEG;
  g->alpha_rib_rad = 0.0;
}

#define POS(field) \
  heat_need("friction", p->field, isfinite(p->field) && p->field > 0, #field, "finite and > 0", err)
#define NONNEG(field)                                                                             \
  heat_need("friction", p->field, isfinite(p->field) && p->field >= 0, #field, "finite and >= 0", \
            err)

int heat_friction_params_check(const heat_friction_params *p, hb_error *err) {
  HB_CALL(POS(r1));
  HB_CALL(NONNEG(r2));
  HB_CALL(POS(s1));
  HB_CALL(NONNEG(s2));
  HB_CALL(NONNEG(k_ish));
  HB_CALL(NONNEG(k_rs));
  HB_CALL(POS(k_z));
  HB_CALL(NONNEG(k_bl));
  HB_CALL(NONNEG(mu_bl));
  HB_CALL(NONNEG(mu_ehl));
  if (p->axial_rule != HEAT_AXIAL_INDUCED && p->axial_rule != HEAT_AXIAL_NONE &&
      p->axial_rule != HEAT_AXIAL_SEED003)
    return hb_fail(err, HB_ERR_VALUE, "friction: axial_rule = %d must be induced, none or seed003",
                   (int)p->axial_rule);
  if (p->viscosity_at != HEAT_NU_OUTER_RING && p->viscosity_at != HEAT_NU_BEARING_MEAN &&
      p->viscosity_at != HEAT_NU_CONTACT)
    return hb_fail(err, HB_ERR_VALUE,
                   "friction: viscosity_at = %d must be outer_ring, bearing_mean or contact",
                   (int)p->viscosity_at);
  HB_CALL(
      heat_need("friction", p->friction_scale,
                isfinite(p->friction_scale) && p->friction_scale >= HEAT_FRICTION_SCALE_MIN &&
                    p->friction_scale <= HEAT_FRICTION_SCALE_MAX,
                "friction_scale", "in [0.5, 2]", err));
  HB_CALL(heat_need("friction", p->band_r1_low,
                    p->band_r1_low > 0 && p->band_r1_low <= p->band_r1_high, "band_r1_low",
                    "> 0 and <= band_r1_high", err));
  HB_CALL(heat_need("friction", p->band_r2_low,
                    p->band_r2_low >= 0 && p->band_r2_low <= p->band_r2_high, "band_r2_low",
                    ">= 0 and <= band_r2_high", err));
  HB_CALL(heat_need("friction", p->band_s1_low,
                    p->band_s1_low > 0 && p->band_s1_low <= p->band_s1_high, "band_s1_low",
                    "> 0 and <= band_s1_high", err));
  HB_CALL(POS(axial_e));
  HB_CALL(NONNEG(axial_y1));
  HB_CALL(NONNEG(axial_y2));
  HB_CALL(heat_need("friction", p->axial_y, isfinite(p->axial_y), "axial_y", "finite", err));
  HB_CALL(NONNEG(seal_ks1));
  HB_CALL(NONNEG(seal_beta));
  HB_CALL(NONNEG(seal_ks2));
  HB_CALL(
      heat_need("friction", p->flange_fraction,
                isfinite(p->flange_fraction) && p->flange_fraction >= 0 && p->flange_fraction <= 1,
                "flange_fraction", "in [0, 1]", err));
  HB_CALL(NONNEG(azimuth_exponent));
  HB_CALL(NONNEG(palmgren_f0));
  HB_CALL(NONNEG(palmgren_f1));
  return HB_OK;
}

static int geo_need(int ok, const char *key, double v, const char *what, hb_error *err) {
  if (ok) return HB_OK;
  return hb_fail(err, HB_ERR_VALUE, "bearing row: %s = %g %s", key, v, what);
}

int heat_row_geometry_check(const heat_row_geometry *g, hb_error *err) {
  HB_CALL(geo_need(isfinite(g->bore_m) && g->bore_m > 0, "bore_m", g->bore_m,
                   "must be finite and > 0", err));
  HB_CALL(geo_need(isfinite(g->outer_diameter_m) && g->outer_diameter_m > g->bore_m,
                   "outer_diameter_m", g->outer_diameter_m, "must be > bore_m", err));
  HB_CALL(geo_need(isfinite(g->pitch_diameter_m) && g->pitch_diameter_m > g->bore_m &&
                       g->pitch_diameter_m < g->outer_diameter_m,
                   "pitch_diameter_m", g->pitch_diameter_m,
                   "must lie between bore_m and outer_diameter_m", err));
  HB_CALL(geo_need(isfinite(g->seal_diameter_m) && g->seal_diameter_m >= 0, "seal_diameter_m",
                   g->seal_diameter_m, "must be finite and >= 0", err));
  HB_CALL(geo_need(
      isfinite(g->alpha_inner_rad) && g->alpha_inner_rad >= 0 && g->alpha_inner_rad < 0.5 * HB_PI,
      "alpha_inner_rad", g->alpha_inner_rad, "must be in [0, pi/2)", err));
  HB_CALL(geo_need(
      isfinite(g->alpha_outer_rad) && g->alpha_outer_rad > 0 && g->alpha_outer_rad < 0.5 * HB_PI,
      "alpha_outer_rad", g->alpha_outer_rad, "must be in (0, pi/2)", err));
  HB_CALL(geo_need(isfinite(g->alpha_rib_rad) && g->alpha_rib_rad < 0.5 * HB_PI, "alpha_rib_rad",
                   g->alpha_rib_rad, "must be finite and < pi/2 (<= 0: on-apex)", err));
  return HB_OK;
}

/* ---- catalogue units ------------------------------------------------------------------ */

typedef struct catalogue {
  double n_rpm, nu_mm2_s, d_mm, big_d_mm, dm_mm, ds_mm;
} catalogue;

static catalogue to_catalogue(const heat_row_geometry *g, double omega_rad_s, double nu_m2_s) {
  catalogue c;
  c.n_rpm = omega_rad_s * 60.0 / (2.0 * HB_PI);
  c.nu_mm2_s = nu_m2_s * 1e6;
  c.d_mm = g->bore_m * 1e3;
  c.big_d_mm = g->outer_diameter_m * 1e3;
  c.dm_mm = g->pitch_diameter_m * 1e3;
  c.ds_mm = g->seal_diameter_m * 1e3;
  return c;
}

static double phi_ish(const heat_friction_params *p, const catalogue *c) {
  return 1.0 / (1.0 + p->k_ish * pow(c->n_rpm * c->dm_mm, 1.28) * pow(c->nu_mm2_s, 0.64));
}

static double phi_rs(const heat_friction_params *p, const catalogue *c) {
  double geo = (c->d_mm + c->big_d_mm) * sqrt(p->k_z / (2.0 * (c->big_d_mm - c->d_mm)));
  return exp(-p->k_rs * c->nu_mm2_s * c->n_rpm * geo);
}

static double phi_bl(const heat_friction_params *p, const catalogue *c) {
  return exp(-p->k_bl * pow(c->n_rpm * c->nu_mm2_s, 1.4) * c->dm_mm);
}

static double g_rr(const heat_friction_params *p, double dm_mm, double fr, double fa, double y) {
  return p->r1 * pow(dm_mm, 2.38) * pow(fr + p->r2 * y * fa, 0.31);
}

static double g_sl(const heat_friction_params *p, double dm_mm, double fr, double fa, double y) {
  return p->s1 * pow(dm_mm, 0.82) * (fr + p->s2 * y * fa);
}

static double seal_moment_nmm(const heat_friction_params *p, const catalogue *c) {
  return p->seal_ks1 * pow(c->ds_mm, p->seal_beta) + p->seal_ks2; /* seed 003 eq. (16) */
}

double heat_axial_factor(const heat_friction_params *p, const heat_row_geometry *g,
                         double fr_mean_n, double fa_mean_n) {
  if (p->axial_rule == HEAT_AXIAL_NONE) return 0.0; /* F_a enters with weight 0 */
  if (p->axial_rule == HEAT_AXIAL_INDUCED)
    return p->axial_y > 0 ? p->axial_y : 0.4 / tan(g->alpha_outer_rad); /* SKF: single row */
  double fr = fabs(fr_mean_n), fa = fabs(fa_mean_n);
  return fa <= p->axial_e * fr ? p->axial_y1 : p->axial_y2; /* seed 003 eq. (11) */
}

static int check_state(double omega_rad_s, double nu_m2_s, hb_error *err) {
  if (!(isfinite(omega_rad_s) && omega_rad_s >= 0))
    return hb_fail(err, HB_ERR_VALUE, "friction: speed omega = %g rad/s must be finite and >= 0",
                   omega_rad_s);
  if (!(isfinite(nu_m2_s) && nu_m2_s > 0))
    return hb_fail(err, HB_ERR_VALUE, "friction: viscosity nu = %g m^2/s must be finite and > 0",
                   nu_m2_s);
  return HB_OK;
}

static int check_inputs(const heat_friction_params *p, const heat_row_geometry *g,
                        double omega_rad_s, double nu_m2_s, hb_error *err) {
  HB_CALL(heat_friction_params_check(p, err));
  HB_CALL(heat_row_geometry_check(g, err));
  return check_state(omega_rad_s, nu_m2_s, err);
}

/* The load-free factors and the moment from (G_rr, G_sl), seed 003 eqs. (6)-(16). */
static void assemble(const heat_friction_params *p, const catalogue *c, double grr, double gsl,
                     double y, heat_moment_terms *out) {
  memset(out, 0, sizeof *out);
  out->n_rpm = c->n_rpm;
  out->nu_mm2_s = c->nu_mm2_s;
  out->axial_factor = y;
  out->phi_ish = phi_ish(p, c);
  out->phi_rs = phi_rs(p, c);
  out->phi_bl = phi_bl(p, c);
  out->mu_sl = out->phi_bl * p->mu_bl + (1.0 - out->phi_bl) * p->mu_ehl; /* eq. (13) */
  out->g_rr = grr;
  out->g_sl = gsl;
  double m_rr = out->phi_ish * out->phi_rs * grr * pow(c->nu_mm2_s * c->n_rpm, 0.6); /* (7) */
  double m_sl = out->mu_sl * gsl;                                                    /* (12) */
  double scale = p->friction_scale * MM_TO_M_MOMENT; /* calibration (1 unless fitted) */
  out->m_rr_nm = m_rr * scale;
  out->m_sl_nm = m_sl * scale;
  out->m_seal_nm = seal_moment_nmm(p, c) * scale;
  out->m_drag_nm = 0.0; /* grease: seed 003 §2.2.1 */
  out->m_nm = out->m_rr_nm + out->m_sl_nm + out->m_seal_nm + out->m_drag_nm;
}

/* check_inputs and one load state (F_r, F_a finite). */
static int check_load_inputs(const heat_friction_params *p, const heat_row_geometry *g, double fr_n,
                             double fa_n, double omega_rad_s, double nu_m2_s, hb_error *err) {
  HB_CALL(check_inputs(p, g, omega_rad_s, nu_m2_s, err));
  if (!isfinite(fr_n) || !isfinite(fa_n))
    return hb_fail(err, HB_ERR_VALUE, "friction: loads F_r = %g N, F_a = %g N must be finite", fr_n,
                   fa_n);
  return HB_OK;
}

int heat_row_moment(const heat_friction_params *p, const heat_row_geometry *g, double fr_n,
                    double fa_n, double omega_rad_s, double nu_m2_s, heat_moment_terms *out,
                    hb_error *err) {
  HB_CALL(check_load_inputs(p, g, fr_n, fa_n, omega_rad_s, nu_m2_s, err));
  catalogue c = to_catalogue(g, omega_rad_s, nu_m2_s);
  double fr = fabs(fr_n), fa = fabs(fa_n), y = heat_axial_factor(p, g, fr, fa);
  assemble(p, &c, g_rr(p, c.dm_mm, fr, fa, y), g_sl(p, c.dm_mm, fr, fa, y), y, out);
  return HB_OK;
}

/* ---- load histories ------------------------------------------------------------------- */

static int sample(const double *f, long i, double *v, const char *name, hb_error *err) {
  *v = f ? f[i] : 0.0;
  if (!isfinite(*v))
    return hb_fail(err, HB_ERR_VALUE, "friction: load sample %s[%ld] = %g is not finite", name, i,
                   *v);
  *v = fabs(*v);
  return HB_OK;
}

static int load_statistics(long n, const double *fr_n, const double *fa_n, heat_row_loads *out,
                           hb_error *err) {
  double sr = 0, sa = 0, qr = 0, qa = 0, pr = 0, pa = 0;
  for (long i = 0; i < n; i++) {
    double fr, fa;
    HB_CALL(sample(fr_n, i, &fr, "fr", err));
    HB_CALL(sample(fa_n, i, &fa, "fa", err));
    sr += fr;
    sa += fa;
    qr += fr * fr;
    qa += fa * fa;
    pr = fmax(pr, fr);
    pa = fmax(pa, fa);
  }
  out->fr_peak_n = pr;
  out->fa_peak_n = pa;
  out->fr_mean_n = sr / n;
  out->fa_mean_n = sa / n;
  out->fr_rms_n = sqrt(qr / n);
  out->fa_rms_n = sqrt(qa / n);
  return HB_OK;
}

int heat_row_load_moments(const heat_friction_params *p, const heat_row_geometry *g, long n_samples,
                          const double *fr_n, const double *fa_n, heat_avg_mode mode,
                          heat_row_loads *out, hb_error *err) {
  memset(out, 0, sizeof *out);
  HB_CALL(heat_friction_params_check(p, err));
  HB_CALL(heat_row_geometry_check(g, err));
  if (n_samples < 1 || !fr_n)
    return hb_fail(err, HB_ERR_VALUE,
                   "friction: a load history needs at least one sample (got %ld)", n_samples);
  if (mode != HEAT_AVG_INSTANT && mode != HEAT_AVG_MEAN && mode != HEAT_AVG_RMS &&
      mode != HEAT_AVG_PEAK)
    return hb_fail(err, HB_ERR_VALUE,
                   "friction: averaging mode %d must be instant, mean, rms or peak", (int)mode);
  out->mode = mode;
  out->n_samples = n_samples;
  HB_CALL(load_statistics(n_samples, fr_n, fa_n, out, err));
  double y = heat_axial_factor(p, g, out->fr_mean_n, out->fa_mean_n); /* eq. (11): means */
  double dm_mm = g->pitch_diameter_m * 1e3;
  out->axial_factor = y;
  if (mode != HEAT_AVG_INSTANT) { /* one equivalent load state */
    double fr = mode == HEAT_AVG_MEAN  ? out->fr_mean_n
                : mode == HEAT_AVG_RMS ? out->fr_rms_n
                                       : out->fr_peak_n;
    double fa = mode == HEAT_AVG_MEAN  ? out->fa_mean_n
                : mode == HEAT_AVG_RMS ? out->fa_rms_n
                                       : out->fa_peak_n;
    out->g_rr_mean = g_rr(p, dm_mm, fr, fa, y);
    out->g_sl_mean = g_sl(p, dm_mm, fr, fa, y);
    return HB_OK;
  }
  double srr = 0, ssl = 0;
  for (long i = 0; i < n_samples; i++) {
    double fr = fabs(fr_n[i]), fa = fa_n ? fabs(fa_n[i]) : 0.0;
    srr += g_rr(p, dm_mm, fr, fa, y);
    ssl += g_sl(p, dm_mm, fr, fa, y);
  }
  out->g_rr_mean = srr / n_samples;
  out->g_sl_mean = ssl / n_samples;
  return HB_OK;
}

int heat_row_moment_from_loads(const heat_friction_params *p, const heat_row_geometry *g,
                               const heat_row_loads *loads, double omega_rad_s, double nu_m2_s,
                               heat_moment_terms *out, hb_error *err) {
  HB_CALL(check_inputs(p, g, omega_rad_s, nu_m2_s, err));
  if (loads->n_samples < 1)
    return hb_fail(err, HB_ERR_VALUE, "friction: load moments of an empty history");
  catalogue c = to_catalogue(g, omega_rad_s, nu_m2_s);
  assemble(p, &c, loads->g_rr_mean, loads->g_sl_mean, loads->axial_factor, out);
  return HB_OK;
}

int heat_row_moment_avg(const heat_friction_params *p, const heat_row_geometry *g, long n_samples,
                        const double *fr_n, const double *fa_n, double omega_rad_s, double nu_m2_s,
                        heat_avg_mode mode, heat_moment_terms *out, hb_error *err) {
  heat_row_loads loads;
  HB_CALL(heat_row_load_moments(p, g, n_samples, fr_n, fa_n, mode, &loads, err));
  return heat_row_moment_from_loads(p, g, &loads, omega_rad_s, nu_m2_s, out, err);
}

/* ---- Palmgren (REFERENCE §8; M0 seed 000 eq. (9), M1 not seed 000's eq. (10): banner) -- */

int heat_palmgren_moment(const heat_friction_params *p, const heat_row_geometry *g, double fr_n,
                         double fa_n, double omega_rad_s, double nu_m2_s, heat_palmgren *out,
                         hb_error *err) {
  memset(out, 0, sizeof *out);
  HB_CALL(check_load_inputs(p, g, fr_n, fa_n, omega_rad_s, nu_m2_s, err));
  catalogue c = to_catalogue(g, omega_rad_s, nu_m2_s);
  double fr = fabs(fr_n), fa = fabs(fa_n), y = heat_axial_factor(p, g, fr, fa);
  double vn = c.nu_mm2_s * c.n_rpm, dm3 = pow(c.dm_mm, 3.0);
  double m0 = vn >= 2000.0 ? 1e-7 * p->palmgren_f0 * pow(vn, 2.0 / 3.0) * dm3
                           : 160e-7 * p->palmgren_f0 * dm3; /* seed 000 eq. (9) */
  double p1 = fmax(2.0 * y * fa, fr);
  double m1 = p->palmgren_f1 * p1 * c.dm_mm;
  out->m0_nm = m0 * MM_TO_M_MOMENT;
  out->m1_nm = m1 * MM_TO_M_MOMENT;
  out->m_nm = out->m0_nm + out->m1_nm;
  return HB_OK;
}
