/* heat_film — film coefficients: inside the bearing seed 003 eqs. (20), (23), (24); outside,
 * in air, standard correlations (Churchill & Bernstein, Churchill & Chu, Kays & Bjorklund,
 * rotating discs, annular fins) in place of seed 003 eq. (25); radiation, eq. (26).
 *
 * What the seed prints and what is used inside (constants and exponents are films.ini keys):
 * - eq. (20) h_i = 0.19 (k/2R)(Re^2 + Gr) has no exponent; read literally Nu ~ Re^2 ~ 1e10
 *   for the axle speed. We use (Re^2 + Gr)^(1/3): Nu ~ Re^(2/3), the law of a cylinder
 *   rotating in a quiescent fluid (Becker; Incropera's rotating-cylinder correlation
 *   Nu = 0.133 Re^(2/3) Pr^(1/3)), with Gr added as the natural-convection limit. Exponent
 *   1/3 is our reading, not the seed's text.
 * - eq. (21) Re = omega (2R)^2 / nu: used as printed.
 * - eq. (22) Gr = B g dT (2R)^2 / nu^2 is not dimensionless; Gr = g beta dT D^3 / nu^2.
 * - eq. (23) h_r = 0.33 (k/D_r)(omega_r D_r / nu)^0.57: the group has units 1/m; we use
 *   omega_r D_r^2 / nu as in eq. (21). Constant 0.33 and exponent 0.57 as printed.
 * - eq. (24) h_o = 0.53 (k/2R)(Gr Pr)^0.25: as printed (the classical laminar natural
 *   convection law of a horizontal cylinder, Nu = C Ra^(1/4)).
 * - eq. (25) h_a = 0.03 (k/2R_a)(2 u R_a / nu)^0.57 gives 5-6 W/m^2K at 200-300 km/h for the
 *   box (D = 0.28 m), less than natural convection plus radiation at rest: a constant lost in
 *   print (a cylinder in cross-flow at Re ~ 1e6 has Nu ~ 1000, eq. (25) gives 82). Kept as
 *   heat_film_seed003_box for the comparison; the model uses Churchill & Bernstein.
 * - eq. (26) Q = 5.73 sigma A [((T1 + 273)/100)^4 - ...]: "5.73 sigma" mixes the constant
 *   sigma 1e8 = 5.67 (used with (T/100)^4) with sigma itself; we use eps sigma (T1^4 - T2^4)
 *   with sigma = 5.670374419e-8 (CODATA) and T in K (+273.15). The emissivity the seed
 *   leaves out is the surface's.
 * The constants of the standard correlations are the correlations' own (cited at each
 * function in heat.h), not parameters. Temperature differences enter Gr by magnitude.
 * Sources: docs/references.md. */
#include <gsl/gsl_sf_bessel.h>
#include <math.h>
#include <string.h>

#include "heat/heat_impl.h"

void heat_film_params_default(heat_film_params *p) {
  memset(p, 0, sizeof *p);
  p->inner_c = 0.19;
  p->inner_exp = 1.0 / 3.0;
  p->roller_c = 0.33;
  p->roller_exp = 0.57;
  p->outer_c = 0.53;
  p->outer_exp = 0.25;
  p->air_speed_fraction = 0.5;
  p->installation_factor = 1.0;
  p->mixed_exponent = 4.0;
  p->gravity_m_s2 = 9.81;
}

int heat_film_params_check(const heat_film_params *p, hb_error *err) {
  HB_CALL(heat_need("films", p->inner_c, p->inner_c >= 0, "inner_c", ">= 0", err));
  HB_CALL(heat_need("films", p->inner_exp, p->inner_exp >= 0 && p->inner_exp <= 2, "inner_exp",
                    "in [0, 2]", err));
  HB_CALL(heat_need("films", p->roller_c, p->roller_c >= 0, "roller_c", ">= 0", err));
  HB_CALL(heat_need("films", p->roller_exp, p->roller_exp >= 0 && p->roller_exp <= 2, "roller_exp",
                    "in [0, 2]", err));
  HB_CALL(heat_need("films", p->outer_c, p->outer_c >= 0, "outer_c", ">= 0", err));
  HB_CALL(heat_need("films", p->outer_exp, p->outer_exp >= 0 && p->outer_exp <= 2, "outer_exp",
                    "in [0, 2]", err));
  HB_CALL(heat_need("films", p->air_speed_fraction,
                    p->air_speed_fraction >= 0 && p->air_speed_fraction <= 2, "air_speed_fraction",
                    "in [0, 2]", err));
  HB_CALL(heat_need("films", p->installation_factor,
                    p->installation_factor >= HEAT_INSTALLATION_MIN &&
                        p->installation_factor <= HEAT_INSTALLATION_MAX,
                    "installation_factor", "in [0.5, 2.5]", err));
  HB_CALL(heat_need("films", p->mixed_exponent, p->mixed_exponent >= 1 && p->mixed_exponent <= 10,
                    "mixed_exponent", "in [1, 10]", err));
  HB_CALL(heat_need("films", p->gravity_m_s2, p->gravity_m_s2 >= 0, "gravity_m_s2", ">= 0", err));
  return HB_OK;
}

static double grashof(const heat_film_params *p, const heat_fluid *f, double d_m, double dtemp_k) {
  return p->gravity_m_s2 * f->beta_1_k * fabs(dtemp_k) * d_m * d_m * d_m /
         (f->nu_m2_s * f->nu_m2_s);
}

double heat_film_inner_ring(const heat_film_params *p, const heat_fluid *f, double omega_rad_s,
                            double radius_m, double dtemp_k) {
  double d = 2.0 * radius_m;
  double re = fabs(omega_rad_s) * d * d / f->nu_m2_s;                  /* seed 003 eq. (21) */
  double gr = grashof(p, f, d, dtemp_k);                               /* eq. (22), D^3 */
  return p->inner_c * f->k_w_mk / d * pow(re * re + gr, p->inner_exp); /* eq. (20) */
}

double heat_film_roller(const heat_film_params *p, const heat_fluid *f, double omega_roller_rad_s,
                        double roller_diameter_m) {
  double d = roller_diameter_m;
  double re = fabs(omega_roller_rad_s) * d * d / f->nu_m2_s;
  return p->roller_c * f->k_w_mk / d * pow(re, p->roller_exp); /* seed 003 eq. (23) */
}

double heat_film_outer_ring(const heat_film_params *p, const heat_fluid *f, double radius_m,
                            double dtemp_k) {
  double d = 2.0 * radius_m;
  double ra = grashof(p, f, d, dtemp_k) * f->pr;
  return p->outer_c * f->k_w_mk / d * pow(ra, p->outer_exp); /* seed 003 eq. (24) */
}

/* ---- outside, in air ---------------------------------------------------------------- */

double heat_nu_churchill_bernstein(double re, double pr) {
  if (!(re > 0)) return 0.3;
  double lam = 0.62 * sqrt(re) * cbrt(pr) / pow(1.0 + pow(0.4 / pr, 2.0 / 3.0), 0.25);
  return 0.3 + lam * pow(1.0 + pow(re / 282000.0, 5.0 / 8.0), 4.0 / 5.0);
}

static double churchill_chu(double c0, double pr_ref, double ra, double pr) {
  double s = c0 + 0.387 * pow(fmax(ra, 0), 1.0 / 6.0) /
                      pow(1.0 + pow(pr_ref / pr, 9.0 / 16.0), 8.0 / 27.0);
  return s * s;
}

double heat_nu_churchill_chu_cylinder(double ra, double pr) {
  return churchill_chu(0.60, 0.559, ra, pr);
}

double heat_nu_churchill_chu_plate(double ra, double pr) {
  return churchill_chu(0.825, 0.492, ra, pr);
}

double heat_nu_kays_bjorklund(double re_w, double re_d, double gr, double pr) {
  return 0.135 * cbrt((0.5 * re_w * re_w + re_d * re_d + fmax(gr, 0)) * pr);
}

double heat_nu_rotating_disc(double re) {
  double lam = 0.36 * sqrt(fmax(re, 0)), turb = re > 2.4e5 ? 0.015 * pow(re, 0.8) : 0;
  return fmax(lam, turb);
}

double heat_nu_mixed(double nu_forced, double nu_natural, double n) {
  return pow(pow(nu_forced, n) + pow(nu_natural, n), 1.0 / n);
}

double heat_film_exterior(const heat_film_params *p, const heat_fluid *air, double train_speed_m_s,
                          double radius_m, double dtemp_k) {
  double d = 2.0 * radius_m, u = p->air_speed_fraction * fabs(train_speed_m_s);
  double nu_f = heat_nu_churchill_bernstein(u * d / air->nu_m2_s, air->pr);
  double nu_n = heat_nu_churchill_chu_cylinder(grashof(p, air, d, dtemp_k) * air->pr, air->pr);
  return p->installation_factor * air->k_w_mk / d * heat_nu_mixed(nu_f, nu_n, p->mixed_exponent);
}

double heat_film_shaft(const heat_film_params *p, const heat_fluid *air, double train_speed_m_s,
                       double omega_rad_s, double radius_m, double dtemp_k) {
  double d = 2.0 * radius_m, u = p->air_speed_fraction * fabs(train_speed_m_s);
  double re_w = fabs(omega_rad_s) * d * d / air->nu_m2_s, re_d = u * d / air->nu_m2_s;
  double nu = heat_nu_kays_bjorklund(re_w, re_d, grashof(p, air, d, dtemp_k), air->pr);
  return p->installation_factor * air->k_w_mk / d * nu;
}

double heat_film_seed003_box(const heat_film_params *p, const heat_fluid *air,
                             double train_speed_m_s, double radius_m) {
  double d = 2.0 * radius_m, u = p->air_speed_fraction * fabs(train_speed_m_s);
  return 0.03 * air->k_w_mk / d * pow(u * d / air->nu_m2_s, 0.57); /* seed 003 eq. (25) */
}

/* ---- the wheelset beyond the cut --------------------------------------------------------- */

void heat_wheelset_default(heat_wheelset *w) {
  memset(w, 0, sizeof *w);
  w->wheel_radius_m = 0.43;
  w->web_thickness_m = 0.03;
  w->hub_radius_m = 0.14;
  w->body_diameter_m = 0.19;
  w->bore_diameter_m = 0.06;
  w->half_length_m = 0.75;
  w->k_w_mk = 45.0;
}

int heat_wheelset_check(const heat_wheelset *w, hb_error *err) {
  HB_CALL(heat_need("wheelset", w->web_thickness_m, w->web_thickness_m > 0, "web_thickness", "> 0",
                    err));
  HB_CALL(heat_need("wheelset", w->hub_radius_m, w->hub_radius_m > 0, "hub_radius", "> 0", err));
  HB_CALL(heat_need("wheelset", w->wheel_radius_m, w->wheel_radius_m > w->hub_radius_m,
                    "wheel_radius", "> the hub radius", err));
  HB_CALL(heat_need("wheelset", w->body_diameter_m, w->body_diameter_m > w->bore_diameter_m,
                    "body_diameter", "> the bore diameter", err));
  HB_CALL(heat_need("wheelset", w->bore_diameter_m, w->bore_diameter_m >= 0, "bore_diameter",
                    ">= 0", err));
  HB_CALL(heat_need("wheelset", w->half_length_m, w->half_length_m > 0, "half_length", "> 0", err));
  HB_CALL(heat_need("wheelset", w->k_w_mk, w->k_w_mk > 0, "k", "> 0", err));
  return HB_OK;
}

double heat_annular_fin_efficiency(double m, double r1, double r2c) {
  if (!(m > 0)) return 1.0;
  double x1 = m * r1, x2 = m * r2c, e = exp(-2.0 * (x2 - x1));
  /* eq. 3.96 divided through by exp(x2 - x1) (scaled Bessel functions) */
  double num = gsl_sf_bessel_K1_scaled(x1) * gsl_sf_bessel_I1_scaled(x2) -
               e * gsl_sf_bessel_I1_scaled(x1) * gsl_sf_bessel_K1_scaled(x2);
  double den = gsl_sf_bessel_K0_scaled(x1) * gsl_sf_bessel_I1_scaled(x2) +
               e * gsl_sf_bessel_I0_scaled(x1) * gsl_sf_bessel_K1_scaled(x2);
  return 2.0 * r1 / (m * (r2c * r2c - r1 * r1)) * num / den;
}

void heat_axle_continuation_eval(const heat_film_params *p, const heat_wheelset *w,
                                 const heat_fluid *air, double train_speed_m_s, double omega_rad_s,
                                 double dtemp_k, heat_axle_continuation *out) {
  memset(out, 0, sizeof *out);
  double r = w->wheel_radius_m, t = w->web_thickness_m, r1 = w->hub_radius_m, k = w->k_w_mk;
  /* web faces: rotating disc, natural convection of a vertical plate 2R high at rest */
  double nu_rot = heat_nu_rotating_disc(fabs(omega_rad_s) * r * r / air->nu_m2_s);
  double nu_nat = 0.5 * heat_nu_churchill_chu_plate(grashof(p, air, 2 * r, dtemp_k) * air->pr,
                                                    air->pr); /* Nu on 2R, re-based on R */
  out->h_wheel_w_m2k =
      p->installation_factor * air->k_w_mk / r * heat_nu_mixed(nu_rot, nu_nat, p->mixed_exponent);
  double r2c = r + 0.5 * t, m = sqrt(2.0 * out->h_wheel_w_m2k / (k * t));
  out->wheel_efficiency = heat_annular_fin_efficiency(m, r1, r2c);
  out->g_wheel_w_k =
      out->wheel_efficiency * out->h_wheel_w_m2k * 2.0 * HB_PI * (r2c * r2c - r1 * r1);
  /* axle body: a pin fin with an adiabatic tip at the axle's centre */
  double d = w->body_diameter_m, di = w->bore_diameter_m;
  out->h_body_w_m2k = heat_film_shaft(p, air, train_speed_m_s, omega_rad_s, 0.5 * d, dtemp_k);
  double perim = HB_PI * d, area = 0.25 * HB_PI * (d * d - di * di);
  double mb = sqrt(out->h_body_w_m2k * perim / (k * area));
  out->g_body_w_k = sqrt(out->h_body_w_m2k * perim * k * area) * tanh(mb * w->half_length_m);
  out->g_cut_w_k = out->g_wheel_w_k + out->g_body_w_k;
}

double heat_roller_spin(double omega_inner_rad_s, double pitch_diameter_m, double roller_diameter_m,
                        double alpha_rad) {
  double g = roller_diameter_m * cos(alpha_rad) / pitch_diameter_m;
  return omega_inner_rad_s * pitch_diameter_m / (2.0 * roller_diameter_m) * (1.0 - g * g);
}

double heat_radiation_power(double emissivity, double area_m2, double t1_k, double t2_k) {
  double t1 = t1_k * t1_k, t2 = t2_k * t2_k;
  return emissivity * HB_STEFAN_BOLTZMANN * area_m2 * (t1 * t1 - t2 * t2);
}

double heat_radiation_h(double emissivity, double t1_k, double t2_k) {
  return emissivity * HB_STEFAN_BOLTZMANN * (t1_k * t1_k + t2_k * t2_k) * (t1_k + t2_k);
}
