/* Wheel–rail contact and wheel defects (dynamics.h): Hertz normal force, wheel flats and
 * polygons as a radius irregularity, Kalker linear creep with Shen–Hedrick–Elkins saturation,
 * defect excitation frequencies.
 *
 * Symbols: R nominal rolling radius, theta rolling angle, phi = theta - theta_flat reduced to
 * (-pi, pi], x = R phi arc from the flat's centre, d flat depth, G Hertz constant.
 *
 * Flat profiles Z(x) >= 0 (radius loss; dr = -Z):
 *   NEW       chord of depth d: the circle point at angle phi lies at radius R, the chord at
 *             (R - d)/cos(phi), so Z = R - (R - d)/cos(phi) for |phi| <= acos(1 - d/R).
 *             Its exact length 2 sqrt(2Rd - d^2) differs from seed 004's L0 = sqrt(8Rd - d^2)
 *             by a factor 1 - 3d/(16R) (3e-4 at d = 0.6 mm): the seed formula is kept for
 *             length <-> depth conversions, the exact chord for the profile, so the profile
 *             ends exactly at the circle (Z = 0, continuous).
 *   ROUNDED   Z = d/2 (1 + cos(2 pi x/L1)), |x| <= L1/2, L1 = pi L0/2 (seed 004 eq. (10)):
 *             C1 at the ends (Z' = 0). With L0^2 ~ 8Rd, d = L1^2/(2 pi^2 R): the centre
 *             curvature of Z, 2 pi^2 d/L1^2, equals 1/R, i.e. the tread there is just flat,
 *             the "minimum length that ensures the wheel's convex shape" of seed 004.
 *             Given both a depth d and a length L >= L1(d), the same cosine of depth d over
 *             L: the worn flat of seed 004 §4.4, whose depth "remains constant" while its
 *             length grows (convex: the centre curvature 2 pi^2 d/L^2 <= 1/R).
 *   TRANS.    (1 - w) Z_new + w Z_rounded at the same depth d. Seed 004 §4.1/4.4 describe the
 *             transitional flat only in words: the chord's margins smooth off while the
 *             depth stays and the length grows from L0 to L1. The blend keeps the depth d at
 *             the centre, spans L1, is continuous, has edge kinks of (1 - w) times the new
 *             flat's and reproduces both end types exactly at w = 0 and w = 1.
 *   NEW_PIVOT the same chord, but as a rigid wheel stands on a flat rail: its lowest point,
 *             R cos(alpha - |phi|) below the centre (alpha the chord's half-angle), i.e. the
 *             wheel pivots about the chord's edges and drops onto the far edge at phi = 0.
 *             NEW (Z at the contact point below the centre) instead splits the dip angle
 *             2 alpha into two kinks of alpha at the edges, L0/V apart, with the chord's
 *             parabola between; NEW_PIVOT puts it in one kink at the middle (Jenkins'
 *             velocity change 2 alpha V). Z_pivot <= Z_new, equal at the centre and edges.
 *   SEED003   r = D_f/2 [1 - cos(2 pi x'/L_f)], x' in [0, L_f] (seed 003 eq. (2)) is the
 *             ROUNDED shape with x = x' - L_f/2; it differs in the depth tied to a length:
 *             D_f = L_f^2/(16R), 2 pi^2/16 = 1.23 times the rounded flat's (centre slightly
 *             concave) and half the chord depth L^2/(8R).
 * Sources: docs/references.md. */
#include <math.h>

#include "dynamics/dynamics.h"

/* seed 002 eq. (10) (worn tread) and REFERENCE §3 (conical tread, public code):
 * G = c R^e x 1e-8 m/N^(2/3). */
#define HERTZ_WORN_C 3.86e-8
#define HERTZ_WORN_E (-0.115)
#define HERTZ_CONICAL_C 4.57e-8
#define HERTZ_CONICAL_E (-0.149)

/* Kalker's coefficients at b/a = 1 (REFERENCE §3, public code). */
#define KALKER_C11 4.336
#define KALKER_C22 3.732
#define KALKER_C23 1.502
#define KALKER_C33 1.184

/* A flat's profile may span at most this fraction of the circumference. */
#define FLAT_SPAN_MAX_REL 0.5

/* ---- Hertz normal contact ------------------------------------------------------------ */

double dyn_hertz_g(dyn_tread tread, double radius_m) {
  if (tread == DYN_TREAD_CONICAL) return HERTZ_CONICAL_C * pow(radius_m, HERTZ_CONICAL_E);
  return HERTZ_WORN_C * pow(radius_m, HERTZ_WORN_E); /* seed 002 eq. (10) */
}

double dyn_hertz_force(double dz_m, double g, double *dp_ddz) {
  if (!(dz_m > 0)) { /* loss of contact: seed 000 eq. (1) */
    if (dp_ddz) *dp_ddz = 0;
    return 0;
  }
  double r = dz_m / g, p = r * sqrt(r); /* seed 000 eq. (1): (dZ/G)^(3/2) */
  if (dp_ddz) *dp_ddz = 1.5 * p / dz_m;
  return p;
}

double dyn_hertz_compression(double p_n, double g) { return p_n > 0 ? g * pow(p_n, 2.0 / 3.0) : 0; }

/* ---- flat sizes ---------------------------------------------------------------------- */

double dyn_flat_new_length(double radius_m, double depth_m) {
  return sqrt(8 * radius_m * depth_m - depth_m * depth_m); /* seed 004 eq. (10) */
}

double dyn_flat_seed003_depth(double radius_m, double length_m) {
  return length_m * length_m / (16 * radius_m); /* seed 003 eq. (2) */
}

/* Inverse of seed 004 eq. (10): d^2 - 8Rd + L0^2 = 0, the small root. */
static double new_depth_from_length(double r, double l0) {
  return l0 * l0 / (4 * r + sqrt(16 * r * r - l0 * l0));
}

/* Half-angle of the chord of depth d. */
static double chord_half_angle(double r, double d) { return acos(1 - d / r); }

/* seed 004 eq. (10): L1 = pi L0 / 2. */
static double rounded_length(double r, double d) { return 0.5 * HB_PI * dyn_flat_new_length(r, d); }

/* Depth from the given length for each flat type (the length is the type's own L). */
static double depth_from_length(dyn_flat_type t, double r, double l) {
  if (t == DYN_FLAT_SEED003) return dyn_flat_seed003_depth(r, l);
  if (t == DYN_FLAT_NEW || t == DYN_FLAT_NEW_PIVOT) return new_depth_from_length(r, l);
  return new_depth_from_length(r, 2 * l / HB_PI); /* rounded, transitional: l = L1 */
}

/* Arc spanned by the profile of depth d. */
static double span_from_depth(dyn_flat_type t, double r, double d) {
  if (t == DYN_FLAT_SEED003) return 4 * sqrt(r * d); /* D_f = L_f^2/(16R) */
  if (t == DYN_FLAT_NEW || t == DYN_FLAT_NEW_PIVOT) return 2 * r * chord_half_angle(r, d);
  return rounded_length(r, d);
}

/* A rounded flat given both its depth and its (longer than L1) length: seed 004 §4.4. */
static int worn_rounded(const dyn_wheel_defects *w) {
  return w->flat == DYN_FLAT_ROUNDED && w->flat_length_m > 0 && w->flat_depth_m > 0;
}

void dyn_flat_size(const dyn_wheel_defects *w, double *depth_m, double *span_m) {
  double r = w->radius_m, d = w->flat_depth_m;
  if (w->flat == DYN_FLAT_NONE) {
    *depth_m = *span_m = 0;
    return;
  }
  if (!(d > 0)) d = depth_from_length(w->flat, r, w->flat_length_m);
  *depth_m = d;
  *span_m = worn_rounded(w) ? w->flat_length_m : span_from_depth(w->flat, r, d);
}

/* ---- validation ---------------------------------------------------------------------- */

static int check_flat_given(const dyn_wheel_defects *w, hb_error *err) {
  double l = w->flat_length_m, d = w->flat_depth_m;
  if (!(l >= 0 && d >= 0 && isfinite(l) && isfinite(d)) || (l > 0) == (d > 0)) {
    if (!(worn_rounded(w) && isfinite(l) && isfinite(d)))
      return hb_fail(err, HB_ERR_VALUE,
                     "dyn wheel: give exactly one of flat_length_m = %g and flat_depth_m = %g "
                     "(> 0, the other 0; both only for a rounded flat)",
                     l, d);
    /* relative 1e-9: L1 itself, computed by the caller, passes */
    if (d < w->radius_m && l < rounded_length(w->radius_m, d) * (1 - 1e-9))
      return hb_fail(err, HB_ERR_VALUE,
                     "dyn wheel: a rounded flat of depth %g m is at least L1 = %g m long (seed "
                     "004 eq. (10): a convex tread), not flat_length_m = %g",
                     d, rounded_length(w->radius_m, d), l);
  }
  if (l >= 2 * w->radius_m) /* no flat is longer than the wheel's diameter */
    return hb_fail(err, HB_ERR_VALUE, "dyn wheel: flat_length_m = %g must be < 2 R = %g", l,
                   2 * w->radius_m);
  if (d >= w->radius_m)
    return hb_fail(err, HB_ERR_VALUE, "dyn wheel: flat_depth_m = %g must be < R = %g", d,
                   w->radius_m);
  if (w->flat == DYN_FLAT_TRANSITIONAL && !(w->flat_wear >= 0 && w->flat_wear <= 1))
    return hb_fail(err, HB_ERR_VALUE, "dyn wheel: flat_wear = %g must be in [0, 1]", w->flat_wear);
  return HB_OK;
}

static int check_flat(const dyn_wheel_defects *w, hb_error *err) {
  if (w->flat == DYN_FLAT_NONE) return HB_OK;
  if (w->flat < DYN_FLAT_NONE || w->flat > DYN_FLAT_NEW_PIVOT)
    return hb_fail(err, HB_ERR_VALUE, "dyn wheel: unknown flat type %d", (int)w->flat);
  if (!isfinite(w->flat_angle_rad))
    return hb_fail(err, HB_ERR_VALUE, "dyn wheel: flat_angle_rad = %g", w->flat_angle_rad);
  HB_CALL(check_flat_given(w, err));
  double d, span, circ = 2 * HB_PI * w->radius_m;
  dyn_flat_size(w, &d, &span);
  if (!(d < w->radius_m && span <= FLAT_SPAN_MAX_REL * circ))
    return hb_fail(err, HB_ERR_VALUE,
                   "dyn wheel: flat (length %g m, depth %g m) spans %g m, more than half the "
                   "circumference %g m allows",
                   w->flat_length_m, w->flat_depth_m, span, circ);
  return HB_OK;
}

static int check_polygons(const dyn_wheel_defects *w, hb_error *err) {
  if (w->num_polygons < 0 || w->num_polygons > DYN_MAX_POLYGONS)
    return hb_fail(err, HB_ERR_VALUE, "dyn wheel: num_polygons = %d not in [0, %d]",
                   w->num_polygons, DYN_MAX_POLYGONS);
  for (int i = 0; i < w->num_polygons; i++) {
    const dyn_polygon *p = &w->polygons[i];
    if (p->order < 1 || !(p->amplitude_m >= 0 && isfinite(p->amplitude_m)) ||
        !isfinite(p->phase_rad))
      return hb_fail(err, HB_ERR_VALUE,
                     "dyn wheel: polygon %d: order = %d (>= 1), amplitude_m = %g (>= 0), "
                     "phase_rad = %g",
                     i, p->order, p->amplitude_m, p->phase_rad);
  }
  return HB_OK;
}

int dyn_wheel_defects_check(const dyn_wheel_defects *w, hb_error *err) {
  if (!(w->radius_m > 0 && isfinite(w->radius_m)))
    return hb_fail(err, HB_ERR_VALUE, "dyn wheel: radius_m = %g must be > 0", w->radius_m);
  HB_CALL(check_flat(w, err));
  return check_polygons(w, err);
}

/* ---- radius deviation ---------------------------------------------------------------- */

/* Chord of depth d at angle phi: Z and dZ/dphi. */
static double chord_dip(double r, double d, double phi, double *dz) {
  *dz = 0;
  if (fabs(phi) > chord_half_angle(r, d)) return 0;
  double c = cos(phi);
  *dz = -(r - d) * sin(phi) / (c * c);
  return r - (r - d) / c;
}

/* The chord's lowest point pivoting about its edges: Z = R - R cos(alpha - |phi|) and
 * dZ/dphi (one-sided at phi = 0: the kink). */
static double pivot_dip(double r, double d, double phi, double *dz) {
  double a = chord_half_angle(r, d), p = fabs(phi);
  *dz = 0;
  if (p > a) return 0;
  *dz = -r * sin(a - p) * (phi < 0 ? -1 : 1);
  return r - r * cos(a - p);
}

/* Cosine dip of depth d over arc l at arc x (seed 004 eq. (10) / seed 003 eq. (2)):
 * Z and dZ/dx. */
static double cosine_dip(double d, double l, double x, double *dz) {
  *dz = 0;
  if (fabs(x) > 0.5 * l) return 0;
  double k = 2 * HB_PI / l;
  *dz = -0.5 * d * k * sin(k * x);
  return 0.5 * d * (1 + cos(k * x));
}

/* Radius loss Z >= 0 of the flat and dZ/dphi at phi from its centre. */
static double flat_dip(const dyn_wheel_defects *w, double phi, double *dz_dphi) {
  double r = w->radius_m, d, span, dzn, dzr;
  dyn_flat_size(w, &d, &span);
  if (w->flat == DYN_FLAT_NEW) return chord_dip(r, d, phi, dz_dphi);
  if (w->flat == DYN_FLAT_NEW_PIVOT) return pivot_dip(r, d, phi, dz_dphi);
  double zr = cosine_dip(d, span, r * phi, &dzr);
  dzr *= r; /* dZ/dx -> dZ/dphi */
  if (w->flat != DYN_FLAT_TRANSITIONAL) {
    *dz_dphi = dzr;
    return zr;
  }
  double s = w->flat_wear, zn = chord_dip(r, d, phi, &dzn);
  *dz_dphi = (1 - s) * dzn + s * dzr;
  return (1 - s) * zn + s * zr;
}

/* seed 002 eq. (13): r = R - sum A sin(N theta + theta_0). */
static double polygon_dev(const dyn_wheel_defects *w, double theta, double *ddr) {
  double dr = 0;
  *ddr = 0;
  for (int i = 0; i < w->num_polygons; i++) {
    const dyn_polygon *p = &w->polygons[i];
    double arg = p->order * theta + p->phase_rad;
    dr -= p->amplitude_m * sin(arg);
    *ddr -= p->amplitude_m * p->order * cos(arg);
  }
  return dr;
}

void dyn_wheel_radius_dev(const dyn_wheel_defects *w, double theta_rad, double *dr_m,
                          double *ddr_dtheta) {
  double ddr, dr = polygon_dev(w, theta_rad, &ddr);
  if (w->flat != DYN_FLAT_NONE) {
    double dz, phi = remainder(theta_rad - w->flat_angle_rad, 2 * HB_PI); /* periodic */
    dr -= flat_dip(w, phi, &dz);
    ddr -= dz;
  }
  *dr_m = dr;
  if (ddr_dtheta) *ddr_dtheta = ddr;
}

/* ---- creep forces -------------------------------------------------------------------- */

void dyn_contact_circular(double normal_force_n, double radius_eq_m, double young_pa,
                          double poisson, double mu, dyn_contact *c) {
  double e_star = young_pa / (2 * (1 - poisson * poisson)); /* two equal steel bodies */
  double p = normal_force_n > 0 ? normal_force_n : 0;
  double a = cbrt(3 * p * radius_eq_m / (4 * e_star)); /* Hertz, circular contact */
  c->normal_force_n = p;
  c->mu = mu;
  c->a_m = c->b_m = a;
  c->shear_modulus_pa = young_pa / (2 * (1 + poisson));
}

double dyn_she_saturate(double f_n, double mu_n) {
  if (!(mu_n > 0)) return 0;
  double u = f_n / mu_n;
  if (u >= 3) return mu_n;
  return mu_n * (u - u * u / 3 + u * u * u / 27); /* Shen-Hedrick-Elkins */
}

void dyn_creep_forces(const dyn_contact *c, double xi_x, double xi_y, double xi_sp, double *fx,
                      double *fy, double *mz) {
  double ab = c->a_m * c->b_m, g = c->shear_modulus_pa;
  double f11 = g * ab * KALKER_C11, f22 = g * ab * KALKER_C22; /* seed 002 eq. (12) */
  double f23 = g * ab * sqrt(ab) * KALKER_C23, f33 = g * ab * ab * KALKER_C33;
  double x = -f11 * xi_x, y = -f22 * xi_y - f23 * xi_sp; /* seed 002 eq. (11) */
  double m = f23 * xi_y - f33 * xi_sp;
  double f = hypot(x, y), scale = 1;
  if (f > 0) scale = dyn_she_saturate(f, c->mu * c->normal_force_n) / f;
  *fx = scale * x;
  *fy = scale * y;
  *mz = scale * m;
}

/* ---- excitation frequencies ---------------------------------------------------------- */

double dyn_polygon_frequency_hz(int order, double speed_m_s, double radius_m) {
  return order * speed_m_s / (2 * HB_PI * radius_m);
}

double dyn_flat_period_s(double speed_m_s, double radius_m) {
  return 2 * HB_PI * radius_m / speed_m_s;
}
