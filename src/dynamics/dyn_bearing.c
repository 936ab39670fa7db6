/* dyn_bearing — roller-by-roller contact of a double-row tapered roller bearing.
 *
 * Compression of roller j of row r (seed 002 eqs. (2)-(3), frame and signs in dynamics.h):
 *   delta_rj = cos a0 (u . e_j - g_h/2) + s_r sin a0 dx,  u = (dy, dz), e_j = (sin psi_j,
 *   cos psi_j), s_0 = +1 (inside row), s_1 = -1 (outside row).
 * Seed 002 prints cos a0 [|u'| cos psi - g_h/2 (1 - cos psi)] with psi measured from the
 * direction of u'; that is the same compression for |u| = |u'| + g_h/2 along u' (it counts
 * the displacement from the position where the loaded roller just touches), but is undefined
 * at u' = 0 and jumps with the direction of u'. The form above is continuous and smooth in
 * disp, which the Newton solver and the time integrator need; the loads are identical.
 *
 * Contact law (seed 002 eq. (4), seed 003 eq. (3)): Q = K delta^n, n = 10/9, delta > 0.
 * Force on the inner ring F = -sum Q n_rj (seed 002 eq. (5), seed 003 eq. (4) without the
 * damping term), n_rj = d delta_rj / d disp = (s_r sin a0, cos a0 sin psi, cos a0 cos psi).
 * Jacobian dF/ddisp = -sum k_rj n_rj n_rj^T, k = dQ/ddelta = n Q / delta.
 *
 * Stiffness (seed 004 eq. (5)): Palmgren's line-contact approach of one contact,
 * delta[mm] = 3.84e-5 Q[N]^0.9 / l[mm]^0.8; the outer and the inner contact in series, the
 * inner one projected on the outer normal, with Q_i = c_i Q_o (seed 004 eq. (2)):
 *   delta_n = 3.84e-5 / l^0.8 Q_o^0.9 (1 + c_i^0.9 cos(a_o - a_i)),
 *   K = [3.84e-5 / l^0.8 (1 + c_i^0.9 cos(a_o - a_i))]^(-1/0.9)   (N/mm^(10/9)).
 * (The seed prints the exponent -1.11 on the second factor only; inverting the Palmgren
 * relation needs it on both.) c_i = sin(a_o + a_f) / sin(a_i + a_f) (seed 004 eq. (2);
 * Harris) with the rib contact angle a_f = 90 deg - (a_i + a_o)/2 of the roller end face
 * normal to the roller axis (on-apex design, mesh.h); then c_i = 1 exactly. SI:
 * K[N/m^(10/9)] = K[N/mm^(10/9)] * 1000^(10/9).
 * Sources: docs/references.md. */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "dynamics/dynamics.h"

#define EXP_N (10.0 / 9.0) /* line contact exponent, seed 002 eq. (1) */
#define PALMGREN_C 3.84e-5 /* mm N^-0.9 mm^0.8, seed 004 eq. (5) / Palmgren */
#define DEG (HB_PI / 180.0)
#define TOL_CONVERGED 1e-10 /* relative residual reported as converged */
#define TOL_TARGET 1e-13    /* relative residual at which Newton stops early */
#define MAX_NEWTON 200

double dyn_bearing_palmgren_stiffness(double roller_length_m, double alpha_inner_rad,
                                      double alpha_outer_rad) {
  double a_f = 0.5 * HB_PI - 0.5 * (alpha_inner_rad + alpha_outer_rad); /* rib angle */
  double c_i = sin(alpha_outer_rad + a_f) / sin(alpha_inner_rad + a_f); /* seed 004 eq. (2) */
  double l_mm = roller_length_m * 1e3;
  double compliance =
      PALMGREN_C / pow(l_mm, 0.8) * (1.0 + pow(c_i, 0.9) * cos(alpha_outer_rad - alpha_inner_rad));
  double k_mm = pow(compliance, -1.0 / 0.9); /* seed 004 eq. (5), N/mm^(10/9) */
  return k_mm * pow(1e3, EXP_N);
}

void dyn_bearing_params_default(dyn_bearing_params *p) {
  memset(p, 0, sizeof *p);
  p->rows = 2;
  p->rollers_per_row = 21;      /* seed 002 Table 3 */
  p->roller_diameter_m = 23e-3; /* seed 000 Table 2 / seed 002 Table 3 */
  p->pitch_diameter_m = 180.5e-3;
  p->alpha_inner_rad = 7.75 * DEG;
  p->alpha_outer_rad = 10.0 * DEG;
  p->alpha0_rad = p->alpha_outer_rad; /* outer contact line normal: seed 002, 003 eq. (4) */
  p->roller_length_m = 45e-3;
  /* FAG, The Design of Rolling Bearing Mountings (WL 00 200/5 EA), Example 46: TAROL
   * 150/250 axle-box unit of an ICE driving unit, axial clearance 0.2-0.5 mm after
   * mounting; axial play s_a = g_h cot(alpha0) (both rows touching, dyn_bearing.c), so the
   * midpoint 0.35 mm is g_h = 0.35 tan(10 deg) = 61.7 um. Operation reduces it further
   * (inner ring hotter than the outer ring), which is not modelled. */
  p->clearance_m = 0.35e-3 * tan(p->alpha0_rad);
  p->stiffness =
      dyn_bearing_palmgren_stiffness(p->roller_length_m, p->alpha_inner_rad, p->alpha_outer_rad);
  /* Friswell, Penny, Garvey & Lees, Dynamics of Rotating Machines (CUP 2010), pp. 182-185:
   * rolling bearing damping c = (0.25 ... 2.5) 1e-5 s x the bearing stiffness; the middle
   * 1.25e-5 s (the ROSS rotordynamics code's default) x 5.86e9 N/m, this bearing's vertical
   * stiffness at the static load of 51.5 kN with the clearance above
   * (dyn_bearing_solve_static), is 7.3e4 N s/m per bearing, half per row (seed 003 eq. (4)
   * puts C_a in each row's force). */
  p->damping_n_s_m = 3.7e4;
}

static int check_positive(double v, const char *name, hb_error *err) {
  if (!(isfinite(v) && v > 0))
    return hb_fail(err, HB_ERR_VALUE, "bearing: %s = %g must be finite and > 0", name, v);
  return HB_OK;
}

static int check_angle(double v, const char *name, hb_error *err) {
  if (!(isfinite(v) && v >= 0 && v < 0.5 * HB_PI))
    return hb_fail(err, HB_ERR_VALUE, "bearing: %s = %g rad must be in [0, pi/2)", name, v);
  return HB_OK;
}

int dyn_bearing_params_check(const dyn_bearing_params *p, hb_error *err) {
  if (p->rows != 1 && p->rows != 2)
    return hb_fail(err, HB_ERR_VALUE, "bearing: rows = %d must be 1 or 2", p->rows);
  if (p->rollers_per_row < 3 || p->rollers_per_row > 1000)
    return hb_fail(err, HB_ERR_VALUE, "bearing: rollers_per_row = %d must be in 3..1000",
                   p->rollers_per_row);
  HB_CALL(check_positive(p->roller_diameter_m, "roller_diameter_m", err));
  HB_CALL(check_positive(p->pitch_diameter_m, "pitch_diameter_m", err));
  HB_CALL(check_positive(p->roller_length_m, "roller_length_m", err));
  HB_CALL(check_positive(p->stiffness, "stiffness", err));
  HB_CALL(check_angle(p->alpha0_rad, "alpha0_rad", err));
  HB_CALL(check_angle(p->alpha_inner_rad, "alpha_inner_rad", err));
  HB_CALL(check_angle(p->alpha_outer_rad, "alpha_outer_rad", err));
  if (p->roller_diameter_m >= p->pitch_diameter_m)
    return hb_fail(err, HB_ERR_VALUE,
                   "bearing: roller_diameter_m = %g must be < pitch_diameter_m = %g",
                   p->roller_diameter_m, p->pitch_diameter_m);
  if (!(isfinite(p->damping_n_s_m) && p->damping_n_s_m >= 0))
    return hb_fail(err, HB_ERR_VALUE, "bearing: damping_n_s_m = %g must be finite and >= 0",
                   p->damping_n_s_m);
  if (!(isfinite(p->clearance_m) && p->clearance_m >= 0))
    return hb_fail(err, HB_ERR_VALUE, "bearing: clearance_m = %g must be finite and >= 0",
                   p->clearance_m);
  return HB_OK;
}

/* ---- kinematics ------------------------------------------------------------------------ */

double dyn_bearing_cage_speed(const dyn_bearing_params *p, double omega_inner_rad_s) {
  double dm = p->pitch_diameter_m;
  double a_m = 0.5 * (p->alpha_inner_rad + p->alpha_outer_rad);
  return omega_inner_rad_s / (2.0 * dm) * (dm - p->roller_diameter_m * cos(a_m)); /* 002 (6) */
}

void dyn_bearing_azimuths(const dyn_bearing_params *p, double omega_inner_rad_s, double t_s,
                          double psi0_rad, double *psi) {
  int z = p->rollers_per_row;
  double shift = fmod(dyn_bearing_cage_speed(p, omega_inner_rad_s) * t_s + psi0_rad, 2.0 * HB_PI);
  for (int j = 0; j < z; j++) {
    double a = 2.0 * HB_PI * j / z + shift; /* seed 002 eq. (6) */
    a = fmod(a, 2.0 * HB_PI);
    psi[j] = a < 0 ? a + 2.0 * HB_PI : a;
  }
}

void dyn_bearing_frequencies(const dyn_bearing_params *p, double speed_m_s, double radius_m,
                             dyn_bearing_freqs *f) {
  double fs = speed_m_s / (2.0 * HB_PI * radius_m); /* seed 004 eq. (9) */
  double g = p->roller_diameter_m / p->pitch_diameter_m * cos(p->alpha0_rad);
  int z = p->rollers_per_row;
  f->shaft_hz = fs;
  f->ftf_hz = 0.5 * fs * (1.0 - g);      /* REFERENCE §1 */
  f->bpfo_hz = 0.5 * z * fs * (1.0 - g); /* seed 004 eq. (8) */
  f->bpfi_hz = 0.5 * z * fs * (1.0 + g); /* seed 004 eq. (8) */
  f->bsf_hz = p->pitch_diameter_m / (2.0 * p->roller_diameter_m) * fs * (1.0 - g * g);
}

/* ---- contact --------------------------------------------------------------------------- */

/* Outer contact normal of roller (row sign s, azimuth psi): d delta / d disp. */
static void roller_normal(double s, double sa, double ca, double psi, double n[3]) {
  n[0] = s * sa;
  n[1] = ca * sin(psi);
  n[2] = ca * cos(psi);
}

/* Adds roller (Q, k, n) to the row force and the Jacobian. */
static void accumulate(double q, double k, const double n[3], double row_f[3], double jac[3][3]) {
  for (int a = 0; a < 3; a++) {
    row_f[a] -= q * n[a];
    for (int b = 0; b < 3; b++) jac[a][b] -= k * n[a] * n[b];
  }
}

/* x^(1/9) for x > 0, to about 1 ulp (the time loop's hot spot: glibc's cbrt goes through
 * frexp/ldexp, two of them cost 3x this). x = m 2^(9q + r), m in [1, 2), r in 0..8:
 * x^(1/9) = m^(1/9) 2^(r/9) 2^q; m^(1/9) from a degree-5 Chebyshev interpolant in m - 1.5
 * (relative error 1.0e-6), then one Halley step for y^9 = x, y (8 y^9 + 10 x)/(10 y^9 + 8 x)
 * (error 80/12 e^3 ~ 7e-18, rounding of y^9 damped by 1/9). Outside 2^+-1000: cbrt twice. */
static double root9(double x) {
  static const double two_r9[9] = {1.0,
                                   1.080059738892306,
                                   1.1665290395761165,
                                   1.2599210498948732,
                                   1.360790000174377,
                                   1.4697344922755988,
                                   1.5874010519681994,
                                   1.7144879657061456,
                                   1.8517494245745807}; /* 2^(r/9) */
  if (!(x >= 0x1p-1000 && x <= 0x1p1000)) return cbrt(cbrt(x));
  uint64_t b, bq;
  memcpy(&b, &x, sizeof b);
  int e = (int)(b >> 52) - 1023, q = (e + 9 * 200) / 9 - 200, r = e - 9 * q;
  b = (b & 0x000fffffffffffffULL) | 0x3ff0000000000000ULL;
  double m, p2q, d;
  memcpy(&m, &b, sizeof m);
  bq = (uint64_t)(q + 1023) << 52;
  memcpy(&p2q, &bq, sizeof p2q);
  d = m - 1.5;
  double y = 1.0460811951599571 +
             d * (0.077487957430679336 +
                  d * (-0.022907418297106887 +
                       d * (0.0096079950787976518 +
                            d * (-0.0051789316817784457 + d * 0.0027093907920440565))));
  y *= two_r9[r] * p2q;
  double y2 = y * y, y4 = y2 * y2, y9 = y4 * y4 * y;
  return y * ((8.0 * y9 + 10.0 * x) / (10.0 * y9 + 8.0 * x)); /* Halley */
}

/* seed 002 eq. (4): K delta^(10/9) = K delta delta^(1/9) */
static double roller_load(double k, double delta) { return k * delta * root9(delta); }

static void row_contact(const dyn_bearing_params *p, int row, const double *psi,
                        const double disp[3], double *q, dyn_bearing_load *out) {
  double sa = sin(p->alpha0_rad), ca = cos(p->alpha0_rad);
  double s = row == 0 ? 1.0 : -1.0, gap = 0.5 * ca * p->clearance_m;
  for (int j = 0; j < p->rollers_per_row; j++) {
    double n[3];
    roller_normal(s, sa, ca, psi[j], n);
    double delta = n[0] * disp[0] + n[1] * disp[1] + n[2] * disp[2] - gap; /* 002 (2)-(3) */
    double qj = 0.0;
    if (delta > 0) {
      qj = roller_load(p->stiffness, delta);
      double k = EXP_N * qj / delta;
      accumulate(qj, k, n, out->row_force[row], out->jac);
      out->n_contact[row]++;
      out->energy_j += qj * delta / (EXP_N + 1.0);
      if (qj > out->q_max) out->q_max = qj;
      if (k > out->k_max) out->k_max = k;
    }
    if (q) q[row * p->rollers_per_row + j] = qj;
  }
}

void dyn_bearing_contact(const dyn_bearing_params *p, const double *psi, const double disp[3],
                         double *q, dyn_bearing_load *out) {
  memset(out, 0, sizeof *out);
  for (int r = 0; r < p->rows; r++) row_contact(p, r, psi, disp, q, out);
  for (int a = 0; a < 3; a++) out->force[a] = out->row_force[0][a] + out->row_force[1][a];
}

/* Fast path: roller j's (sin, cos) psi_j by rotating (sin, cos) psi_0 through 2 pi / Z, one
 * sincos per call, so rounding does not accumulate over time steps. Per roller both rows:
 * delta_rj = u_j + s_r sin(a0) dx - gap with u_j = cos(a0) (dy sin psi_j + dz cos psi_j),
 * less h of roller (hit_row, hit_j) (seed 004 eq. (7); hit_j = -1: none). */
static void cage_contact(const dyn_bearing_params *p, double shift_rad, const double disp[3],
                         int hit_row, int hit_j, double h, double *q, double *psi,
                         dyn_bearing_load *out) {
  memset(out, 0, sizeof *out);
  int z = p->rollers_per_row;
  double two_pi = 2.0 * HB_PI, step = two_pi / z;
  double base = fmod(shift_rad, two_pi);
  if (base < 0) base += two_pi;
  double sa = sin(p->alpha0_rad), ca = cos(p->alpha0_rad), gap = 0.5 * ca * p->clearance_m;
  double sj = sin(base), cj = cos(base), sd = sin(step), cd = cos(step);
  double ax = sa * disp[0];
  for (int j = 0; j < z; j++) {
    if (psi) {
      double a = base + j * step;
      psi[j] = a >= two_pi ? a - two_pi : a;
    }
    double u = ca * (disp[1] * sj + disp[2] * cj) - gap;
    for (int r = 0; r < p->rows; r++) {
      double s = r == 0 ? 1.0 : -1.0, delta = u + s * ax, qj = 0.0;
      if (j == hit_j && r == hit_row) delta -= h;
      if (delta > 0) {
        qj = roller_load(p->stiffness, delta);
        out->row_force[r][0] -= qj * s * sa; /* F = -sum Q n_rj, seed 002 eq. (5) */
        out->row_force[r][1] -= qj * ca * sj;
        out->row_force[r][2] -= qj * ca * cj;
        out->n_contact[r]++;
        out->energy_j += qj * delta / (EXP_N + 1.0);
        if (qj > out->q_max) out->q_max = qj;
      }
      if (q) q[r * z + j] = qj;
    }
    double t = sj * cd + cj * sd; /* rotate by 2 pi / Z */
    cj = cj * cd - sj * sd, sj = t;
  }
  for (int a = 0; a < 3; a++) out->force[a] = out->row_force[0][a] + out->row_force[1][a];
}

void dyn_bearing_contact_cage(const dyn_bearing_params *p, double shift_rad, const double disp[3],
                              double *q, double *psi, dyn_bearing_load *out) {
  cage_contact(p, shift_rad, disp, -1, -1, 0.0, q, psi, out);
}

/* ---- local faults (seed 004 eq. (7)) ---------------------------------------------------- */

static double cos_am(const dyn_bearing_params *p) {
  return cos(0.5 * (p->alpha_inner_rad + p->alpha_outer_rad));
}

/* Contact radius of the outer (race 0) or inner (race 1) raceway, as the cage speed's. */
static double race_radius(const dyn_bearing_params *p, int race) {
  double dc = p->roller_diameter_m * cos_am(p);
  return 0.5 * (race ? p->pitch_diameter_m - dc : p->pitch_diameter_m + dc);
}

/* a - b wrapped to [-pi, pi) */
static double wrap_pi(double a) {
  a = fmod(a + HB_PI, 2.0 * HB_PI);
  return (a < 0 ? a + 2.0 * HB_PI : a) - HB_PI;
}

int dyn_bearing_fault_check(const dyn_bearing_params *p, const dyn_bearing_fault *f,
                            hb_error *err) {
  if (f->type == DYN_FAULT_NONE) return HB_OK;
  if (f->type != DYN_FAULT_OUTER && f->type != DYN_FAULT_INNER && f->type != DYN_FAULT_ROLLER)
    return hb_fail(err, HB_ERR_VALUE, "bearing: fault.type = %d is not a fault", (int)f->type);
  if (f->row < 0 || f->row >= p->rows)
    return hb_fail(err, HB_ERR_VALUE, "bearing: fault.row = %d must be in 0..%d", f->row,
                   p->rows - 1);
  if (!(isfinite(f->depth_m) && f->depth_m > 0))
    return hb_fail(err, HB_ERR_VALUE, "bearing: fault.depth_m = %g must be finite and > 0",
                   f->depth_m);
  if (!isfinite(f->angle_rad))
    return hb_fail(err, HB_ERR_VALUE, "bearing: fault.angle_rad = %g must be finite",
                   f->angle_rad);
  double lmax = p->roller_diameter_m; /* a longer gap swallows the roller */
  const char *why = "the roller diameter";
  if (f->type != DYN_FAULT_ROLLER) {
    double spacing = 2.0 * HB_PI * race_radius(p, f->type == DYN_FAULT_INNER) / p->rollers_per_row;
    if (spacing < lmax) lmax = spacing, why = "the roller spacing on the race";
  }
  if (!(isfinite(f->length_m) && f->length_m > 0 && f->length_m < lmax))
    return hb_fail(err, HB_ERR_VALUE, "bearing: fault.length_m = %g must be in (0, %g) (%s)",
                   f->length_m, lmax, why);
  return HB_OK;
}

double dyn_bearing_fault_release(const dyn_bearing_params *p, const dyn_bearing_fault *f,
                                 int race) {
  double rho = 0.5 * p->roller_diameter_m, r = race_radius(p, race), L = f->length_m, pen;
  double sg = race ? 1.0 : -1.0; /* inner race convex, outer race concave */
  if (f->type == DYN_FAULT_ROLLER) { /* race edge points at +-gamma on the roller */
    double g = 0.5 * L / rho, c = rho * sin(g);
    pen = rho * (1.0 - cos(g)) - sg * (sqrt(r * r - c * c) - r);
  } else { /* roller resting on the gap's edges at +-beta on the race */
    double b = 0.5 * L / r, c = r * sin(b);
    pen = rho - sqrt(rho * rho - c * c) + sg * r * (1.0 - cos(b));
  }
  return pen < f->depth_m ? pen : f->depth_m;
}

double dyn_bearing_fault_passage_s(const dyn_bearing_params *p, const dyn_bearing_fault *f,
                                   double omega_inner_rad_s) {
  double v = fabs(dyn_bearing_cage_speed(p, omega_inner_rad_s)) * race_radius(p, 0);
  return v > 0 ? f->length_m / v : INFINITY;
}

/* The roller of the cage (psi_j = base + 2 pi j / Z) whose azimuth is within half_rad of
 * a; -1 when none. */
static int roller_at(int z, double base, double a, double half_rad) {
  double step = 2.0 * HB_PI / z, d = wrap_pi(a - base);
  long j = lround(d / step);
  if (fabs(d - j * step) >= half_rad) return -1;
  return (int)((j % z + z) % z);
}

void dyn_bearing_contact_fault(const dyn_bearing_params *p, const dyn_bearing_fault *f,
                               double shift_rad, double shaft_rad, const double disp[3],
                               double *q, double *psi, dyn_bearing_load *out) {
  int hit = -1, z = p->rollers_per_row;
  double h = 0.0;
  if (f && f->type == DYN_FAULT_OUTER) {
    hit = roller_at(z, shift_rad, f->angle_rad, 0.5 * f->length_m / race_radius(p, 0));
    h = dyn_bearing_fault_release(p, f, 0);
  } else if (f && f->type == DYN_FAULT_INNER) {
    hit = roller_at(z, shift_rad, f->angle_rad + shaft_rad, 0.5 * f->length_m / race_radius(p, 1));
    h = dyn_bearing_fault_release(p, f, 1);
  } else if (f && f->type == DYN_FAULT_ROLLER) {
    /* pure rolling on the inner race: spin relative to the cage (shaft - cage) r_i / rho */
    double rho = 0.5 * p->roller_diameter_m, half = 0.5 * f->length_m / rho;
    double spin = (shaft_rad - shift_rad) * race_radius(p, 1) / rho;
    double phi = wrap_pi(f->angle_rad + spin);
    if (fabs(phi) < half) hit = 0, h = dyn_bearing_fault_release(p, f, 0);
    else if (fabs(wrap_pi(phi - HB_PI)) < half) hit = 0, h = dyn_bearing_fault_release(p, f, 1);
  }
  cage_contact(p, shift_rad, disp, hit >= 0 ? f->row : -1, hit, h, q, psi, out);
}

/* ---- static equilibrium ----------------------------------------------------------------
 * Minimise Phi(d) = sum K/(n+1) delta_+^(n+1) - f . d (convex; grad Phi = -(F + f)).
 * Newton step H s = r with H = -jac, r = F + f, regularised H + lambda I when H is singular
 * (no or too few rollers in contact); backtracking until Phi decreases (Armijo) or, close
 * to the solution where Phi differences drown in rounding, |r| decreases. */

static double potential(const dyn_bearing_params *p, const double *psi, const double d[3],
                        const double f[3]) {
  double sa = sin(p->alpha0_rad), ca = cos(p->alpha0_rad), gap = 0.5 * ca * p->clearance_m;
  double e = 0.0;
  for (int r = 0; r < p->rows; r++) {
    for (int j = 0; j < p->rollers_per_row; j++) {
      double n[3];
      roller_normal(r == 0 ? 1.0 : -1.0, sa, ca, psi[j], n);
      double delta = n[0] * d[0] + n[1] * d[1] + n[2] * d[2] - gap;
      if (delta > 0) e += p->stiffness / (EXP_N + 1.0) * pow(delta, EXP_N + 1.0);
    }
  }
  return e - (f[0] * d[0] + f[1] * d[1] + f[2] * d[2]);
}

static double norm3(const double v[3]) { return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

/* Solves (H + lambda I) x = b by Cholesky; fails (returns -1) when a pivot is <= tiny. */
static int solve_spd3(const double h[3][3], double lambda, double tiny, const double b[3],
                      double x[3]) {
  double l[3][3] = {{0}};
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j <= i; j++) {
      double s = h[i][j] + (i == j ? lambda : 0.0);
      for (int k = 0; k < j; k++) s -= l[i][k] * l[j][k];
      if (i == j) {
        if (!(s > tiny)) return -1;
        l[i][i] = sqrt(s);
      } else {
        l[i][j] = s / l[j][j];
      }
    }
  }
  double y[3];
  for (int i = 0; i < 3; i++) {
    y[i] = b[i];
    for (int k = 0; k < i; k++) y[i] -= l[i][k] * y[k];
    y[i] /= l[i][i];
  }
  for (int i = 2; i >= 0; i--) {
    x[i] = y[i];
    for (int k = i + 1; k < 3; k++) x[i] -= l[k][i] * x[k];
    x[i] /= l[i][i];
  }
  return 0;
}

/* Newton direction, Levenberg-regularised when -jac is (near) singular (too few rollers in
 * contact to hold every direction): lambda grows relative to the contact stiffness present,
 * or to k_ref (the whole bearing's stiffness at the expected load) when nothing touches. */
static void newton_step(const dyn_bearing_load *ld, const double r[3], double k_ref, double s[3]) {
  static const double lambdas[] = {0.0, 1e-10, 1e-6, 1e-2, 1.0};
  double h[3][3];
  for (int a = 0; a < 3; a++)
    for (int b = 0; b < 3; b++) h[a][b] = -ld->jac[a][b];
  double scale = h[0][0] + h[1][1] + h[2][2];
  if (!(scale > 1e-8 * k_ref)) scale = k_ref;
  for (int i = 0; i < 5; i++)
    if (solve_spd3(h, lambdas[i] * scale, 1e-12 * scale, r, s) == 0) return;
  for (int a = 0; a < 3; a++) s[a] = r[a] / scale; /* unreachable: lambda = scale passes */
}

/* Residual r = F(d) + f and its load. */
static double residual(const dyn_bearing_params *p, const double *psi, const double d[3],
                       const double f[3], dyn_bearing_load *ld, double r[3]) {
  dyn_bearing_contact(p, psi, d, NULL, ld);
  for (int a = 0; a < 3; a++) r[a] = ld->force[a] + f[a];
  return norm3(r);
}

/* Backtracking along s from d; updates d, ld, r; returns the new |r| (or -1: no progress). */
static double line_search(const dyn_bearing_params *p, const double *psi, const double f[3],
                          const double s[3], double d[3], dyn_bearing_load *ld, double r[3],
                          double rnorm) {
  double phi0 = potential(p, psi, d, f), slope = r[0] * s[0] + r[1] * s[1] + r[2] * s[2];
  double t = 1.0;
  for (int it = 0; it < 60; it++, t *= 0.5) {
    double dn[3] = {d[0] + t * s[0], d[1] + t * s[1], d[2] + t * s[2]}, rn[3];
    dyn_bearing_load ln;
    double rnew = residual(p, psi, dn, f, &ln, rn);
    int armijo = potential(p, psi, dn, f) <= phi0 - 1e-4 * t * slope;
    if (armijo || rnew <= (1.0 - 1e-4 * t) * rnorm) {
      memcpy(d, dn, sizeof dn);
      memcpy(r, rn, sizeof rn);
      *ld = ln;
      return rnew;
    }
  }
  return -1.0;
}

/* Start: move along f until the compression a uniform load would need is reached. */
static void initial_guess(const dyn_bearing_params *p, const double f[3], double fnorm, double d[3],
                          double *k_ref) {
  int nr = p->rows * p->rollers_per_row;
  double q_est = 4.0 * fnorm / nr; /* Stribeck-like peak share */
  double delta_est = pow(q_est / p->stiffness, 1.0 / EXP_N);
  double reach = delta_est + 0.5 * p->clearance_m;
  for (int a = 0; a < 3; a++) d[a] = f[a] / fnorm * reach;
  *k_ref = nr * EXP_N * q_est / delta_est;
}

int dyn_bearing_solve_static(const dyn_bearing_params *p, const double *psi, const double f_ext[3],
                             double *q, dyn_bearing_static *res, hb_error *err) {
  HB_CALL(dyn_bearing_params_check(p, err));
  double fnorm = norm3(f_ext);
  if (!isfinite(fnorm)) return hb_fail(err, HB_ERR_VALUE, "bearing: external load is not finite");
  double psi0[1000];
  if (!psi) {
    dyn_bearing_azimuths(p, 0.0, 0.0, 0.0, psi0);
    psi = psi0;
  }
  memset(res, 0, sizeof *res);
  double k_ref, r[3];
  if (fnorm == 0.0) { /* disp = 0 is inside the clearance: no roller loaded */
    dyn_bearing_contact(p, psi, res->disp, q, &res->load);
    res->converged = 1;
    return HB_OK;
  }
  initial_guess(p, f_ext, fnorm, res->disp, &k_ref);
  double rnorm = residual(p, psi, res->disp, f_ext, &res->load, r);
  while (rnorm > TOL_TARGET * fnorm && res->iterations < MAX_NEWTON) {
    double s[3];
    newton_step(&res->load, r, k_ref, s);
    double rnew = line_search(p, psi, f_ext, s, res->disp, &res->load, r, rnorm);
    res->iterations++;
    if (rnew < 0 || norm3(res->disp) > 1.0) break; /* stalled, or the load is unbalanceable */
    int floor = rnorm <= TOL_CONVERGED * fnorm && rnew > 0.5 * rnorm; /* rounding floor */
    rnorm = rnew;
    if (floor) break;
  }
  res->residual = rnorm / fnorm;
  res->converged = res->residual <= TOL_CONVERGED;
  dyn_bearing_contact(p, psi, res->disp, q, &res->load);
  return HB_OK;
}

void dyn_bearing_fault_frequencies(const dyn_bearing_params *p, double omega_inner_rad_s,
                                   dyn_bearing_freqs *f) {
  double fs = omega_inner_rad_s / (2.0 * HB_PI);
  double fc = dyn_bearing_cage_speed(p, omega_inner_rad_s) / (2.0 * HB_PI); /* seed 002 (6) */
  int z = p->rollers_per_row;
  f->shaft_hz = fs;
  f->ftf_hz = fc;
  f->bpfo_hz = z * fc;
  f->bpfi_hz = z * (fs - fc);
  f->bsf_hz = 2.0 * (fs - fc) * race_radius(p, 1) / p->roller_diameter_m; /* spin, rel. cage */
}
