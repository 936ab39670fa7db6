/* Helpers shared by the dynamics validation tests (tests/test_dyn_flat.c,
 * tests/test_dyn_convergence.c) and tests/bench/validate_dyn.c: run statistics collected
 * through the dyn_model output callback, wheel flats on every wheel of one wheelset, and
 * the Jenkins P2 estimate of a flat's wheel–rail force on an equivalent track.
 *
 * Written against the public API only and for both model layouts: the one-side vertical
 * model (DYN_MODEL_NWHEEL = 4, wheel = box = wheelset j) and the full model (8 wheels,
 * k = 2 j + side, DYN_MODEL_NBOX = 8 boxes). */
#ifndef HOTBOX_DYN_TESTUTIL_H
#define HOTBOX_DYN_TESTUTIL_H
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dynamics/dynamics.h"

#ifndef DYN_MODEL_NBOX
#define DYN_MODEL_NBOX DYN_MODEL_NWHEEL
#endif
/* wheels (and axle boxes) per wheelset in the model: 1 one side, 2 full */
#define DYN_AXLE_WHEELS (DYN_MODEL_NWHEEL / 4)

/* The free-decay model of test_dyn_lateral's tests 3 and 3b and test_dyn_flexws' test 7: creep and every damper but the bearing's off, no
 * irregularity or defect, a short track, dt 1e-5 s. */
static inline void dyn_test_free_decay_params(dyn_model_params *p) {
  dyn_model_params_default(p);
  dyn_vehicle_params *v = &p->vehicle;
  p->use_creep = 0;
  v->primary_cx_n_s_m = v->primary_cy_n_s_m = v->primary_cz_n_s_m = 0;
  v->secondary_cx_n_s_m = v->secondary_cy_n_s_m = v->secondary_cz_n_s_m = 0;
  v->yaw_damper_c_n_s_m = 0;
  p->track.fastener_c_n_s_m = p->track.fastener_lateral_c_n_s_m = 0;
  p->track.fastener_torsion_c_n_m_s_rad = p->track.ca_c_n_s_m = 0;
  p->track.margin_m = 2;
  p->dt_s = 1e-5;
}

/* Box 0's vertical acceleration at every output sample of a run, with its times:
 * dyn_model_opts.output = dyn_series_add, .user = a zeroed dyn_series. */
typedef struct dyn_series {
  long n, cap;
  double *t_s, *a_m_s2;
} dyn_series;

static inline int dyn_series_add(const dyn_model_sample *x, void *user) {
  dyn_series *s = user;
  if (s->n == s->cap) {
    long cap = 2 * s->cap + 4096;
    double *t = realloc(s->t_s, (size_t)cap * sizeof *t);
    if (t) s->t_s = t;
    double *a = realloc(s->a_m_s2, (size_t)cap * sizeof *a);
    if (a) s->a_m_s2 = a;
    if (!t || !a) return 1;
    s->cap = cap;
  }
  s->t_s[s->n] = x->t_s;
  s->a_m_s2[s->n++] = x->box_accel_xyz_m_s2[0][2];
  return 0;
}

static inline void dyn_series_free(dyn_series *s) {
  free(s->t_s), free(s->a_m_s2);
  s->t_s = s->a_m_s2 = NULL, s->n = s->cap = 0;
}

/* Statistics of one run over its output samples. P = wheel–rail force, F = bearing force,
 * Q = largest roller load, a = axle-box vertical acceleration. */
typedef struct dyn_stats {
  long n;
  double p_max[DYN_MODEL_NWHEEL], p_min[DYN_MODEL_NWHEEL], p_sum[DYN_MODEL_NWHEEL];
  long p_zero[DYN_MODEL_NWHEEL]; /* samples with P = 0 (wheel off the rail) */
  double f_sum[DYN_MODEL_NBOX], f_sq[DYN_MODEL_NBOX], f_max[DYN_MODEL_NBOX];
  double q_max[DYN_MODEL_NBOX];
  double a_sum[DYN_MODEL_NBOX], a_sq[DYN_MODEL_NBOX];
  int finite; /* 0 once any sampled value was NaN or infinite */
} dyn_stats;

static inline void dyn_stats_init(dyn_stats *s) {
  memset(s, 0, sizeof *s);
  s->finite = 1;
  for (int k = 0; k < DYN_MODEL_NWHEEL; k++) s->p_max[k] = -INFINITY, s->p_min[k] = INFINITY;
  for (int b = 0; b < DYN_MODEL_NBOX; b++) s->f_max[b] = s->q_max[b] = -INFINITY;
}

static inline int dyn_stats_sample(const dyn_model_sample *x, void *user) {
  dyn_stats *s = user;
  s->n++;
  for (int k = 0; k < DYN_MODEL_NWHEEL; k++) {
    double p = x->wheel_rail_n[k];
    if (!isfinite(p)) s->finite = 0;
    s->p_max[k] = fmax(s->p_max[k], p), s->p_min[k] = fmin(s->p_min[k], p);
    s->p_sum[k] += p;
    s->p_zero[k] += p <= 0;
  }
  for (int b = 0; b < DYN_MODEL_NBOX; b++) {
    double f = x->bearing_force_n[b], q = x->roller_max_n[b], a = x->box_accel_m_s2[b];
    if (!isfinite(f) || !isfinite(q) || !isfinite(a)) s->finite = 0;
    s->f_sum[b] += f, s->f_sq[b] += f * f, s->f_max[b] = fmax(s->f_max[b], f);
    s->q_max[b] = fmax(s->q_max[b], q);
    s->a_sum[b] += a, s->a_sq[b] += a * a;
  }
  return 0;
}

static inline double dyn_stats_f_rms(const dyn_stats *s, int b) { return sqrt(s->f_sq[b] / s->n); }
/* RMS of F about its mean (the dynamic part) */
static inline double dyn_stats_f_std(const dyn_stats *s, int b) {
  double m = s->f_sum[b] / s->n;
  return sqrt(fmax(0, s->f_sq[b] / s->n - m * m));
}
static inline double dyn_stats_a_rms(const dyn_stats *s, int b) { return sqrt(s->a_sq[b] / s->n); }

/* One run of p at speed_m_s over run_in_m + distance_m, output at output_hz (<= 0: every
 * step) into *s; *info as dyn_model_get_info. */
static inline int dyn_test_run(const dyn_model_params *p, double speed_m_s, double run_in_m,
                               double distance_m, double output_hz, dyn_stats *s,
                               dyn_model_info *info, hb_error *err) {
  dyn_model *m = NULL;
  int rc = dyn_model_create(p, &m, err);
  if (rc < 0) return rc;
  dyn_stats_init(s);
  dyn_model_opts o = {.speed_m_s = speed_m_s,
                      .distance_m = distance_m,
                      .run_in_m = run_in_m,
                      .output_hz = output_hz,
                      .output = dyn_stats_sample,
                      .user = s};
  rc = dyn_model_run(m, &o, err);
  if (rc == HB_OK && info) dyn_model_get_info(m, info);
  dyn_model_destroy(&m);
  return rc;
}

/* The same flat, centred at rolling angle pi (half a turn from the start, so the static
 * start is on the round tread), on every wheel of wheelset 0: in the full model the
 * wheelset then bounces without rolling, so both models give the flat the same unsprung
 * mass (half a wheelset and one axle box per wheel). */
static inline void dyn_test_flat(dyn_model_params *p, dyn_flat_type type, double length_m,
                                 double depth_m) {
  p->use_defects = 1;
  for (int side = 0; side < DYN_AXLE_WHEELS; side++) {
    dyn_wheel_defects *w = &p->wheel[side];
    w->flat = type;
    w->flat_length_m = length_m, w->flat_depth_m = depth_m;
    w->flat_angle_rad = HB_PI;
    w->flat_wear = 0.5;
  }
}

/* ---- Jenkins P2 ---------------------------------------------------------------------
 * Jenkins, Stephenson, Clayton, Morland, Lyon, "The effect of track and vehicle parameters
 * on wheel/rail vertical dynamic forces", Railway Engineering Journal 3(1), 1974, 2-16, in
 * the form restated by Mandal, Dhanasekar, Sun, "Impact forces at dipped rail joints",
 * Proc. IMechE F 230 (2016), doi:10.1177/0954409714537816:
 *   P2 = P0 + 2 alpha V sqrt(M_u/(M_u + M_t)) [1 - C_t pi / (4 sqrt(K_t (M_u + M_t)))]
 *        sqrt(K_t M_u)
 * with 2 alpha the TOTAL dip angle (rad), V (m/s), M_u the unsprung mass per wheel and M_t,
 * K_t, C_t the equivalent track mass, stiffness and damping per wheel. It is the first
 * peak of unsprung + track mass on the track spring after a sudden change 2 alpha V of the
 * wheel's vertical velocity, with first-order damping (zeta pi/2); it assumes the wheel
 * stays on the rail. */

typedef struct dyn_equiv_track {
  double stiffness_n_m, mass_kg, damping_n_s_m;
  double beta_1_m; /* wavenumber of the beam on elastic foundation */
} dyn_equiv_track;

/* Equivalent track of a rail (EI, m_r) on fasteners k_f, c_f at spacing a, in series with
 * the CA-mortar k_ca below the slab, smeared to a continuous (Winkler) support:
 * k = (1/k_f + 1/k_ca)^-1 / a, c = c_f / a (the CA damper is in series with a spring 18
 * times stiffer and is dropped), beta = (k/(4 EI))^(1/4). The point receptance of the
 * infinite beam, K(omega) = 8 EI beta^3 (1 + i omega c/k - m_r omega^2/k)^(3/4), expanded to
 * first order in omega gives K_t = 2 k / beta, C_t = 3 c / (2 beta) and M_t = 3 m_r /
 * (2 beta) (our mapping; the slab mass moves by k_f/(k_f + k_ca) ~ 5 % of the rail and is
 * dropped). */
static inline void dyn_equiv_track_of(const dyn_track_params *t, dyn_equiv_track *e) {
  double kseat = 1 / (1 / t->fastener_k_n_m + 1 / t->ca_k_n_m);
  double k = kseat / t->fastener_spacing_m, c = t->fastener_c_n_s_m / t->fastener_spacing_m;
  e->beta_1_m = pow(k / (4 * t->rail_ei_n_m2), 0.25);
  e->stiffness_n_m = 2 * k / e->beta_1_m;
  e->damping_n_s_m = 1.5 * c / e->beta_1_m;
  e->mass_kg = 1.5 * t->rail_mass_kg_m / e->beta_1_m;
}

static inline double dyn_jenkins_p2(double p0_n, double dip_rad, double speed_m_s,
                                    double unsprung_kg, const dyn_equiv_track *e) {
  double mu = unsprung_kg, mt = e->mass_kg, kt = e->stiffness_n_m, ct = e->damping_n_s_m;
  return p0_n + dip_rad * speed_m_s * sqrt(mu / (mu + mt)) *
                    (1 - ct * HB_PI / (4 * sqrt(kt * (mu + mt)))) * sqrt(kt * mu);
}

/* Total dip angle 2 alpha of a flat as the model applies it (a radius irregularity under
 * the contact point, dynamics.h): the wheel centre follows z = -dr(x) while in contact,
 * so its path turns from the steepest descent into the steepest climb through the flat's
 * bottom: 2 alpha = (max - min of d(dr)/dtheta) / R over the flat (NEW: L/R, the angle the
 * chord subtends, as a pivoting wheel would also see; ROUNDED: 2 pi d/L1 = sqrt(2 d/R)).
 * Sampled at 20001 points across the flat's span. */
static inline double dyn_flat_dip_angle(const dyn_wheel_defects *w) {
  double d, span, lo = INFINITY, hi = -INFINITY;
  dyn_flat_size(w, &d, &span);
  double half = 0.5 * span / w->radius_m;
  for (int i = 0; i <= 20000; i++) {
    double dr, slope, th = w->flat_angle_rad - half + 2 * half * i / 20000.0;
    dyn_wheel_radius_dev(w, th, &dr, &slope);
    lo = fmin(lo, slope), hi = fmax(hi, slope);
  }
  return (hi - lo) / w->radius_m;
}

/* Jenkins' two-mass model itself, integrated directly with the flat's profile instead of
 * the dip-angle idealisation: unsprung mass M_u (carrying the constant static load P0) on the
 * Hertz contact (dyn_hertz_force, G of the model's tread) on the equivalent track mass M_t,
 * spring K_t and damper C_t; dZ = z_w - z_t + dr(x), z down. Starts in static equilibrium
 * 0.1 m before the flat, runs until 0.2 m past it plus 30 ms (the P2 half-period is ~10 ms);
 * symplectic Euler at 2e-7 s (over 1e3 steps per Hertz-on-track-mass period). Returns the
 * peak contact force; *loss_s (may be NULL) = time out of contact. */
static inline double dyn_jenkins_two_mass(const dyn_wheel_defects *w, double speed_m_s,
                                          double p0_n, double unsprung_kg,
                                          const dyn_equiv_track *e, double hertz_g,
                                          double *loss_s) {
  const double dt = 2e-7;
  double kt = e->stiffness_n_m, mt = e->mass_kg, ct = e->damping_n_s_m;
  double zt = p0_n / kt, zw = zt + dyn_hertz_compression(p0_n, hertz_g), vw = 0, vt = 0;
  double th0 = w->flat_angle_rad - 0.1 / w->radius_m, peak = 0, loss = 0;
  long n = (long)ceil((0.3 / speed_m_s + 0.03) / dt);
  for (long i = 0; i < n; i++) {
    double dr, x = speed_m_s * i * dt;
    dyn_wheel_radius_dev(w, th0 + x / w->radius_m, &dr, NULL);
    double p = dyn_hertz_force(zw - zt + dr, hertz_g, NULL);
    vw += (p0_n - p) / unsprung_kg * dt, vt += (p - kt * zt - ct * vt) / mt * dt;
    zw += vw * dt, zt += vt * dt;
    peak = fmax(peak, p);
    if (p <= 0) loss += dt;
  }
  if (loss_s) *loss_s = loss;
  return peak;
}

/* Static load of one wheel (N): an eighth of the car body, a quarter of a bogie frame,
 * half a wheelset and one axle box. */
static inline double dyn_static_wheel_load(const dyn_vehicle_params *v) {
  return (v->car_mass_kg / 8 + v->bogie_mass_kg / 4 + v->wheelset_mass_kg / 2 +
          v->axle_box_mass_kg) *
         v->gravity_m_s2;
}
/* Unsprung mass per wheel (kg): half a wheelset and the axle box riding on its bearing. */
static inline double dyn_unsprung_mass(const dyn_vehicle_params *v) {
  return v->wheelset_mass_kg / 2 + v->axle_box_mass_kg;
}

#endif
