/* dynamics — the vehicle–track–bearing model of the "Zhai model" family (seeds 000, 001,
 * 002, 004; ../shared/REFERENCE.md §§1–7): double-row tapered roller bearings roller by
 * roller, wheel–rail contact (Hertz, Kalker creep with Shen–Hedrick–Elkins saturation),
 * wheel defects (flats, polygons), random track irregularity. Knows nothing of meshes or
 * temperatures. SI units throughout (m, N, s, rad).
 * Sources: docs/references.md. */
#ifndef HOTBOX_DYNAMICS_H
#define HOTBOX_DYNAMICS_H

#include "core/core.h"

/* ---- bearing: double-row TRB contact, roller by roller (dyn_bearing.c) -------------- */
/* Roller-by-roller contact of a (double-row) tapered roller bearing between the inner ring
 * (on the wheelset journal) and the outer ring (in the axle box), rings rigid, rollers
 * massless (seed 002 eqs. (1)-(6), seed 003 eqs. (3)-(4), seed 004 eqs. (1)-(5)).
 *
 * Frame, as the ABB mesh (mesh.h): x = axle axis, positive outboard; z vertical up; y
 * longitudinal. Row 0 is the inside row (x < 0), row 1 the outside row (x > 0). Roller j of
 * a row sits at azimuth psi_j, its radial direction e_j = (0, sin psi_j, cos psi_j):
 * psi = 0 is the top. disp = (dx, dy, dz) is the displacement of the inner ring relative
 * to the outer ring. Compression of roller j of row r along the outer contact normal
 * n_rj = (s_r sin a0, cos a0 sin psi_j, cos a0 cos psi_j), s_0 = +1, s_1 = -1:
 *   delta_rj = n_rj . disp - cos(a0) g_h / 2
 * (seed 002 eqs. (2)-(3), written with a uniform radial clearance g_h; see dyn_bearing.c for
 * how this relates to the printed form). In the back-to-back (O) arrangement of the mesh
 * an outboard push (dx > 0) loads the inside row. Q_rj = K delta^(10/9) for delta > 0,
 * else 0 (seed 002 eq. (4)). The bearing force on the inner ring is F = -sum Q_rj n_rj;
 * the outer ring (axle box) receives -F. */
typedef struct dyn_bearing_params {
  int rows;                  /* 1 (row 0 only) or 2 */
  int rollers_per_row;       /* Z >= 3 */
  double roller_diameter_m;  /* mean roller diameter D_b */
  double pitch_diameter_m;   /* d_m > D_b */
  double alpha0_rad;         /* contact angle of the compression projection (outer) */
  double alpha_inner_rad;    /* roller-inner raceway angle alpha_i (cage speed, K) */
  double alpha_outer_rad;    /* roller-outer raceway angle alpha_e */
  double roller_length_m;    /* effective contact length l_e */
  double clearance_m;        /* radial clearance g_h >= 0 */
  double stiffness;          /* K, N/m^(10/9): outer + inner contact in series */
  double damping_n_s_m;      /* C_a, bearing damping per row (seed 003 eq. (4)), >= 0 */
} dyn_bearing_params;

/* Seed 000 Table 2 / seed 002 Table 3 bearing: Z = 21, 2 rows, D_b = 23 mm, d_m = 180.5 mm,
 * alpha_i = 7.75 deg, alpha_e = alpha0 = 10 deg, l_e = 45 mm, g_h = 0 (a parameter: no
 * seed gives it), K = dyn_bearing_palmgren_stiffness(...) = 2.3706e9 N/m^(10/9). */
void dyn_bearing_params_default(dyn_bearing_params *p);
/* Ranges; the message names the field. The contact functions assume checked params. */
int dyn_bearing_params_check(const dyn_bearing_params *p, hb_error *err);
/* Palmgren line contact, seed 004 eq. (5), in SI: K (N/m^(10/9)) of one roller's outer plus
 * inner contact, projected on the outer normal, for effective length l_e (m). */
double dyn_bearing_palmgren_stiffness(double roller_length_m, double alpha_inner_rad,
                                      double alpha_outer_rad);

/* Cage (roller set) angular speed for inner-ring speed omega (rad/s), outer ring fixed:
 * omega/(2 d_m) (d_m - D_b cos((alpha_i + alpha_e)/2)) (seed 002 eq. (6)). */
double dyn_bearing_cage_speed(const dyn_bearing_params *p, double omega_inner_rad_s);
/* psi_j(t) = 2 pi j / Z + omega_cage t + psi0, j = 0..Z-1, wrapped to [0, 2 pi); both rows
 * share them. psi: caller array of Z doubles. */
void dyn_bearing_azimuths(const dyn_bearing_params *p, double omega_inner_rad_s, double t_s,
                          double psi0_rad, double *psi);

typedef struct dyn_bearing_load {
  double force[3];       /* resultant on the inner ring, N */
  double row_force[2][3]; /* per row (row 1 zero for a single row) */
  double jac[3][3];      /* d force[a] / d disp[b], N/m (symmetric, negative semi-definite) */
  double q_max;          /* largest roller load, N */
  double k_max;          /* largest roller contact stiffness dQ/ddelta = 10/9 Q/delta, N/m */
  int n_contact[2];      /* rollers with delta > 0, per row */
  double energy_j;       /* elastic energy sum K/(n+1) delta^(n+1) = sum Q delta/(n+1), J */
} dyn_bearing_load;

/* Roller loads and resultant for disp (m) at azimuths psi (Z values). q: caller array of
 * rows*Z roller loads (N), row-major (row 0 first), or NULL. */
void dyn_bearing_contact(const dyn_bearing_params *p, const double *psi, const double disp[3],
                         double *q, dyn_bearing_load *out);
/* The same for the rollers of an evenly spaced cage, psi_j = shift + 2 pi j / Z, the time
 * integrator's fast path: cos/sin of every roller from one sincos by the rotation recurrence
 * (error ~1e-15 per roller), delta^(10/9) = delta times a fast ninth root (~2 ulp, both
 * contact functions, dyn_bearing.c); jac and k_max are not computed (zero). psi (Z values, may be NULL) receives the azimuths wrapped to [0, 2 pi). */
void dyn_bearing_contact_cage(const dyn_bearing_params *p, double shift_rad, const double disp[3],
                              double *q, double *psi, dyn_bearing_load *out);

typedef struct dyn_bearing_static {
  double disp[3];        /* ring displacement found, m */
  dyn_bearing_load load; /* at disp */
  double residual;       /* |F + f_ext| / |f_ext| (0 for f_ext = 0) */
  int iterations;
  int converged;         /* 1: residual <= 1e-10; 0: not (e.g. a load one row cannot carry) */
} dyn_bearing_static;

/* Static equilibrium: the disp at which the bearing force balances the external load f_ext
 * (N) applied to the inner ring, F(disp) + f_ext = 0 (a vertical wheel load lifting the
 * journal against the box is f_ext = (F_a, 0, +F_r)). Damped Newton on the convex
 * potential sum K/(19/9) delta_+^(19/9) - f_ext . disp with a backtracking line search
 * (robust to rollers leaving contact and to no contact at the start). psi: Z azimuths, NULL
 * for t = 0 (roller 0 on top). q as in dyn_bearing_contact. Non-convergence is reported in
 * res (converged = 0), not as an error; errors are only invalid params. */
int dyn_bearing_solve_static(const dyn_bearing_params *p, const double *psi,
                             const double f_ext[3], double *q, dyn_bearing_static *res,
                             hb_error *err);

/* Characteristic frequencies (REFERENCE §1), outer ring fixed, for vehicle speed V (m/s) on
 * a wheel of radius R (m): shaft f_s = V/(2 pi R); with g = (D_b/d_m) cos alpha0:
 * FTF = f_s (1 - g)/2, BPFO = Z FTF, BPFI = Z f_s (1 + g)/2, BSF = f_s d_m/(2 D_b) (1 - g^2). */
typedef struct dyn_bearing_freqs {
  double shaft_hz, ftf_hz, bpfo_hz, bpfi_hz, bsf_hz;
} dyn_bearing_freqs;
void dyn_bearing_frequencies(const dyn_bearing_params *p, double speed_m_s, double radius_m,
                             dyn_bearing_freqs *f);

/* Local fault of one raceway or roller (seed 004 eq. (7)): a defect of circumferential
 * length L and depth H; the roller whose contact line lies within it loses lambda H_0 of
 * its compression, delta = n . disp - cos(a0) g_h/2 - lambda H_0, lambda = 1 inside, 0
 * outside (a step, as the seed's lambda). H_0 = min(H, the geometric penetration of the two
 * surfaces into a gap of length L, dyn_bearing_fault_release): seed 004 gives no formula
 * for H_0; the roller cannot sink deeper than its curvature against the ring's lets it.
 * The defect moves with its part: an outer-race defect stays at azimuth theta (psi, 0 on
 * top, the load zone's centre in every box); an inner-race defect turns with the shaft,
 * at theta + shaft angle; a roller defect sits on roller 0 of the row at angle theta from
 * its outward normal (t = 0) and turns with the roller's spin relative to the cage,
 * touching the outer race when outward, the inner race when inward. Pitch radii of the
 * contacts r_i, r_o = (d_m -+ D_b cos a_m)/2, a_m = (alpha_i + alpha_e)/2, the same
 * kinematics as dyn_bearing_cage_speed (pure rolling). */
typedef enum dyn_fault_type {
  DYN_FAULT_NONE = 0,
  DYN_FAULT_OUTER = 1,
  DYN_FAULT_INNER = 2,
  DYN_FAULT_ROLLER = 3
} dyn_fault_type;

typedef struct dyn_bearing_fault {
  dyn_fault_type type;
  int row;          /* 0 (inside) or 1 (outside, two rows only) */
  double length_m;  /* L, circumferential, 0 < L < D_b and below the roller spacing */
  double depth_m;   /* H > 0 */
  double angle_rad; /* theta (above) */
} dyn_bearing_fault;

/* The fault's sizes against the bearing: L in (0, D_b) and shorter than the roller
 * spacing on its race (so at most one roller is in the defect at a time), H > 0, row
 * within rows, theta finite; the message names the field ("fault.length_m"). NONE: OK. */
int dyn_bearing_fault_check(const dyn_bearing_params *p, const dyn_bearing_fault *f,
                            hb_error *err);
/* H_0 (m) of the defect against the race it touches (race 0: outer, 1: inner; a race
 * defect touches its own race): min(H, geometric penetration). Geometric penetration of a
 * roller of radius rho into a gap of arc length L on a race of radius r, and of a race
 * into a gap of length L on the roller, exact for circles (second order: L^2/8 (1/rho -+
 * 1/r), - for the concave outer race). */
double dyn_bearing_fault_release(const dyn_bearing_params *p, const dyn_bearing_fault *f,
                                 int race);
/* Time a roller's contact line takes to cross the defect at inner-ring speed omega:
 * L / (omega_cage r_o), the rolling speed of the contact (the same on both races). */
double dyn_bearing_fault_passage_s(const dyn_bearing_params *p, const dyn_bearing_fault *f,
                                   double omega_inner_rad_s);
/* dyn_bearing_contact_cage with the fault: the roller in the defect at cage angle
 * shift_rad and shaft angle shaft_rad (the same sign convention: both turn towards +psi
 * for a positive angle) loses H_0. f NULL or NONE: dyn_bearing_contact_cage. */
void dyn_bearing_contact_fault(const dyn_bearing_params *p, const dyn_bearing_fault *f,
                               double shift_rad, double shaft_rad, const double disp[3],
                               double *q, double *psi, dyn_bearing_load *out);

/* The fault frequencies the model's kinematics produces at inner-ring speed omega (rad/s):
 * cage f_c = dyn_bearing_cage_speed / 2 pi (a_m, not alpha0), shaft f_s = omega / 2 pi,
 * FTF = f_c, BPFO = Z f_c, BPFI = Z (f_s - f_c), BSF (the roller's spin relative to the
 * cage, 2 (f_s - f_c) r_i / D_b: a roller defect strikes at 2 BSF). They differ from
 * dyn_bearing_frequencies (REFERENCE §1, cos alpha0) by the angle in g: cos a_m vs cos a0. */
void dyn_bearing_fault_frequencies(const dyn_bearing_params *p, double omega_inner_rad_s,
                                   dyn_bearing_freqs *f);

/* ---- wheel–rail contact and wheel defects (dyn_wheel.c) ----------------------------- */
/* Sign conventions. Radius deviation dr(theta) of a wheel at rolling angle theta (rad; the
 * point of the tread at the contact is at arc x = R theta): dr < 0 where material is missing
 * (flats are <= 0 everywhere; a polygon of seed 002 eq. (13), r = R - A sin(N theta + th0),
 * gives dr = -A sin(N theta + th0)). In the compression of seed 003 eq. (1),
 *   dZ = Z_w - Z_r - Z_irr - r(t)   with r(t) = -dr(theta(t)), i.e. dZ = ... + dr,
 * Z positive downwards (Zhai). Defects are applied as a radius irregularity at the contact
 * point, as the seeds do (seed 003 eq. (2), seed 004 eq. (10)): a wheel actually rolling
 * over a newly formed flat pivots about the flat's edges and its centre path is smoother
 * than the profile; that kinematic correction is not modelled. */

/* Hertz constant G (m/N^(2/3)) for nominal rolling radius R (m). */
typedef enum { DYN_TREAD_WORN = 0, DYN_TREAD_CONICAL = 1 } dyn_tread;
double dyn_hertz_g(dyn_tread tread, double radius_m);
/* Normal force P = (dZ/G)^(3/2) for dZ > 0, else 0 (seed 000 eq. (1)); *dp_ddz (may be NULL)
 * = 3/2 P/dZ, the contact stiffness for the time step (0 out of contact). */
double dyn_hertz_force(double dz_m, double g, double *dp_ddz);
/* Compression under force P >= 0: dZ = G P^(2/3) (inverse of dyn_hertz_force). */
double dyn_hertz_compression(double p_n, double g);

/* Wheel flats. "depth" is the maximum radius loss d (at the centre), "length" the arc the
 * profile spans. NEW: chord of depth d (seed 004 eq. (10), its length L0 = sqrt(8Rd - d^2));
 * ROUNDED: Z = d/2 (1 + cos(2 pi x/L1)), L1 = pi L0 / 2 (seed 004 eq. (10)); TRANSITIONAL:
 * (1 - w) NEW + w ROUNDED at equal depth, w = flat_wear in [0, 1] (dyn_wheel.c explains);
 * SEED003: r = D_f/2 (1 - cos(2 pi x/L_f)), D_f = L_f^2/(16 R) (seed 003 eq. (2)): the
 * ROUNDED shape with a deeper depth for a given length (L^2/(16R) instead of
 * L^2/(2 pi^2 R)); NEW_PIVOT: the NEW chord as the rigid wheel meets a flat rail, its lowest
 * point (the support function): pivoting about the chord's edges, Z = R - R cos(alpha - |phi|)
 * with cos alpha = 1 - d/R, the whole dip angle 2 alpha in one kink at the flat's middle. */
typedef enum {
  DYN_FLAT_NONE = 0,
  DYN_FLAT_NEW,
  DYN_FLAT_TRANSITIONAL,
  DYN_FLAT_ROUNDED,
  DYN_FLAT_SEED003,
  DYN_FLAT_NEW_PIVOT
} dyn_flat_type;

typedef struct dyn_polygon {
  int order;          /* N >= 1 (harmonics per revolution) */
  double amplitude_m; /* A >= 0 */
  double phase_rad;   /* theta_0 */
} dyn_polygon;

#define DYN_MAX_POLYGONS 8

typedef struct dyn_wheel_defects {
  double radius_m;        /* nominal rolling radius R > 0 */
  dyn_flat_type flat;     /* DYN_FLAT_NONE: no flat */
  double flat_length_m;   /* give exactly one of length and depth (> 0), the other 0; */
  double flat_depth_m;    /* ROUNDED may take both: its cosine over a length >= L1(depth) */
  double flat_angle_rad;  /* rolling angle of the flat's centre */
  double flat_wear;       /* TRANSITIONAL only: 0 = newly formed ... 1 = rounded */
  int num_polygons;       /* 0..DYN_MAX_POLYGONS, orders summed */
  dyn_polygon polygons[DYN_MAX_POLYGONS];
} dyn_wheel_defects;

/* Validate w (ranges; a flat whose profile spans more than half the circumference is an
 * error). dyn_wheel_radius_dev assumes a checked w. */
int dyn_wheel_defects_check(const dyn_wheel_defects *w, hb_error *err);
/* Flat depth and the arc its profile spans (m), from whichever of length/depth w gives (a
 * ROUNDED flat given both: that depth over that length). */
void dyn_flat_size(const dyn_wheel_defects *w, double *depth_m, double *span_m);
/* Radius deviation dr (m, sign above) and d(dr)/dtheta (m/rad, may be NULL) at rolling angle
 * theta (any real: periodic in 2 pi). d/dt = d/dtheta * V/R. */
void dyn_wheel_radius_dev(const dyn_wheel_defects *w, double theta_rad, double *dr_m,
                          double *ddr_dtheta);
/* seed 004 eq. (10): newly formed flat length L0 = sqrt(8 R d - d^2). */
double dyn_flat_new_length(double radius_m, double depth_m);
/* seed 003 eq. (2): D_f = L_f^2 / (16 R). */
double dyn_flat_seed003_depth(double radius_m, double length_m);

/* Kalker linear creep (seed 002 eqs. (11)-(12)) on a circular Hertz contact
 * a = b = (3 P R_e / (4 E*))^(1/3), 1/E* = 2 (1 - nu^2)/E (both bodies steel), with Kalker's
 * coefficients at b/a = 1 (REFERENCE §3), saturated by Shen-Hedrick-Elkins. R_e is the
 * caller's equivalent radius (sqrt(R_x R_y) of the principal radii of relative curvature).
 * Creepages: xi_x, xi_y (-), spin xi_sp (1/m). Out: fx, fy (N), mz (N m), by eq. (11):
 * Fx = -f11 xi_x, Fy = -f22 xi_y - f23 xi_sp, Mz = f23 xi_y - f33 xi_sp, then all scaled by
 * F'/F with F = |(Fx, Fy)|. */
typedef struct dyn_contact {
  double normal_force_n; /* N >= 0 */
  double mu;             /* friction coefficient */
  double a_m, b_m;       /* contact semi-axes */
  double shear_modulus_pa;
} dyn_contact;
void dyn_contact_circular(double normal_force_n, double radius_eq_m, double young_pa,
                          double poisson, double mu, dyn_contact *c);
void dyn_creep_forces(const dyn_contact *c, double xi_x, double xi_y, double xi_sp,
                      double *fx, double *fy, double *mz);
/* Shen-Hedrick-Elkins: F' = muN [u - u^2/3 + u^3/27], u = F/muN, for u <= 3, else muN. */
double dyn_she_saturate(double f_n, double mu_n);

/* Excitation: polygon order N at speed V: N V / (2 pi R) Hz; a flat passes once per
 * revolution, period 2 pi R / V. */
double dyn_polygon_frequency_hz(int order, double speed_m_s, double radius_m);
double dyn_flat_period_s(double speed_m_s, double radius_m);

/* ---- track irregularity spectra and synthesis (dyn_irregularity.c) ------------------ */
/* Random track irregularity: one-sided power spectral densities and their synthesis as a
 * sum of cosines with seeded random phases (REFERENCE.md §6). Every PSD is returned in SI:
 * S(n) in m^2/(cycle/m) with n the spatial frequency in cycles/m, one-sided, so that the
 * variance over a band is the integral of S(n) dn over it. Cross-level is the height
 * difference between the two rails (m), gauge the deviation from nominal gauge (m).
 *   China   TB/T 3352-2014 ballastless: S = A / f^k in mm^2/(1/m); S_SI = 1e-6 S.
 *   Germany low/high interference, Omega in rad/m, S(Omega) in m^2/(rad/m) (one-sided in
 *           Omega, as Zhai uses it); S(n) = 2 pi S(Omega = 2 pi n). Their cross-level is an
 *           angle (rad^2/(rad/m)); the height difference over 2b = 1.5 m is (2b)^2 times it.
 * The four components are synthesised independently (no cross-correlation). */
typedef enum dyn_irr_spectrum {
  DYN_IRR_CHINA_BALLASTLESS = 0, /* TB/T 3352-2014, fitted for wavelengths 2-200 m */
  DYN_IRR_GERMAN_LOW = 1,        /* German high-speed, low interference */
  DYN_IRR_GERMAN_HIGH = 2        /* German high-speed, high interference */
} dyn_irr_spectrum;

typedef enum dyn_irr_component {
  DYN_IRR_VERTICAL = 0,    /* vertical profile (m) */
  DYN_IRR_ALIGNMENT = 1,   /* lateral alignment (m) */
  DYN_IRR_CROSS_LEVEL = 2, /* rail height difference (m) */
  DYN_IRR_GAUGE = 3,       /* gauge deviation (m) */
  DYN_IRR_NCOMP = 4
} dyn_irr_component;

/* Default wavelength band of a spectrum (m): China 2-200 (the range of the fit), Germany
 * 1-120 (our choice: 1 m is 83 Hz at 300 km/h, 120 m covers car-body modes). */
int dyn_irr_band_default(dyn_irr_spectrum sp, double *lambda_min_m, double *lambda_max_m,
                         hb_error *err);

/* One-sided PSD of component c at spatial frequency n_cyc_m > 0 (cycles/m), in
 * m^2/(cycle/m). The formulas are evaluated at any n > 0 (also outside the fitted band). */
int dyn_irr_psd(dyn_irr_spectrum sp, dyn_irr_component c, double n_cyc_m, double *s_m2_cyc,
                hb_error *err);

typedef struct dyn_irr_opts {
  dyn_irr_spectrum spectrum;
  double lambda_min_m; /* band [lambda_min, lambda_max]; both 0: dyn_irr_band_default */
  double lambda_max_m;
  int n_lines;        /* >= 2 frequency lines per component, equally spaced in n */
  unsigned long seed; /* gsl_rng_mt19937 seed (GSL maps 0 to its default 4357) */
} dyn_irr_opts;

/* x_c(s_i) = sum_k sqrt(2 S_c(n_k) dn) cos(2 pi n_k s_i + phi_ck), s_i = i ds_m, i < n_points,
 * dn = (n_max - n_min) / n_lines, n_k = n_min + (k + 1/2) dn (midpoints), n_min = 1/lambda_max,
 * n_max = 1/lambda_min, phi uniform on [0, 2 pi) drawn component by component, line by line,
 * from one mt19937 stream: the same seed gives the same series on every platform (up to libm
 * rounding). x[c] are caller arrays of n_points doubles (m); any may be NULL (not computed,
 * the other components unchanged). Needs ds_m <= lambda_min / 2 (Nyquist). The mean square
 * over the track equals sum_k S(n_k) dn exactly when n_points ds_m n_k are all integers. */
int dyn_irr_synthesize(const dyn_irr_opts *o, double ds_m, hb_int n_points,
                       double *x[DYN_IRR_NCOMP], hb_error *err);

/* ---- 3-D vehicle–track–bearing model (dyn_model.c) --------------------------------- */
/* One trailer car on straight slab track at constant speed V (issue 4). Rigid bodies: car
 * body and two bogie frames (lateral y, vertical z, roll phi, yaw psi, pitch beta each),
 * four wheelsets (y, z, phi, psi; spin fixed at V/R0, no gyroscopic terms; rigid, or with
 * wheelset_modes bending modes per plane added, dyn_flexws.c), eight axle boxes
 * (longitudinal x, y, z; no rotation). Primary suspension box–bogie and secondary bogie–car
 * body as parallel spring–dampers in x, y, z. Each box rides on its journal through the
 * double-row TRB, roller by roller (dyn_bearing_contact_cage on the 3-D ring displacement).
 * Track: both rails of dyn_track (vertical, lateral, torsion modes, fasteners, slab).
 * Wheel–rail: equivalent conicity lambda (rolling radius r0 +- lambda y, contact angle
 * tan(delta) = lambda + eps y / b0, the wheelset's roll follows from the two Hertz contacts),
 * Hertz normal force with loss of contact, Kalker linear creep saturated by
 * Shen–Hedrick–Elkins, a linear flange spring beyond the flangeway clearance (a robustness
 * measure, not a flange-contact model). Irregularity: vertical, alignment, cross-level and
 * gauge (dyn_irr_synthesize). Integration: Zhai's explicit two-step method (REFERENCE §7).
 *
 * Frame (Zhai's, as dyn_track_impl.h): x forward, y to the RIGHT, z DOWN; roll phi about +x
 * (the right side goes down for phi > 0), yaw psi about +z (the front turns right), pitch
 * beta such that a point at longitudinal offset a moves down by a beta. A body point at
 * offset (a, s, h) from the centre of mass moves by dx = -s psi - h beta, dy = y + a psi -
 * h phi, dz = z + s phi + a beta (small angles). Displacements are measured from the
 * unstretched suspension and the unloaded track (track self-weight is not modelled).
 *
 * Indexing: wheelset j = 0 (leading, front bogie) .. 3; wheel and axle box k = 2 j + side,
 * side 0 = left (y = -b), 1 = right. Bearing frame of box k (dynamics.h §bearing): x_b =
 * axle axis, positive outboard, z_b up, y_b = z_b x x_b: right box x_b = +y, y_b = +x,
 * z_b = -z; left box x_b = -y, y_b = -x, z_b = -z. So psi = 0 is the top of every box and the
 * cage turns towards +psi on the right and towards -psi on the left (rolling forward).
 * Start: static equilibrium at t = 0 (exact without irregularity: wheel loads from the
 * masses, both rails from dyn_track_static, bearings from dyn_bearing_solve_static), zero
 * velocity, plus the wheelsets' initial lateral offsets wheelset_y0_m. */
#define DYN_MODEL_NWHEELSET 4
#define DYN_MODEL_NWHEEL 8 /* k = 2 j + side */
#define DYN_MODEL_NBOX 8   /* k = 2 j + side */

/* Parameter set A of REFERENCE §4 (Huo & Dai, Shock Vib 2019, 2015465, Tab. 1), full-car
 * values, per axle box (primary) and per bogie side (secondary); the geometry that set A
 * does not give is from B = Hindawi Math. Probl. Eng. 2019, 7163732, Tab. 2 (a CRH-type car
 * with set A's l_c, l_t), or marked "ours" (loads/vehicles/trailer.ini).
 *
 * One table, DYN_VEHICLE_PARAMS, generates every list of these parameters: the struct
 * fields, the built-in defaults (dyn_vehicle_params_default), the range check (model), the
 * [vehicle] INI keys (the field names, which carry the SI unit: case/dyncase.c) and the
 * dyn_run cache key. X(field, default, lo, hi, description); the check requires lo <= v <= hi.
 * The tread (an enum) is the one field outside the table. */
#define DYN_VEHICLE_PARAMS(X)                                                                   \
  X(car_mass_kg, 34500, 1, 1e6, "car body mass (set A)")                                        \
  X(car_roll_inertia_kg_m2, 124304, 1, 1e9, "car body roll inertia I_x (set A)")               \
  X(car_pitch_inertia_kg_m2, 1560400, 1, 1e9, "car body pitch inertia I_y (set A)")            \
  X(car_yaw_inertia_kg_m2, 1521000, 1, 1e9, "car body yaw inertia I_z (set A)")                \
  X(bogie_mass_kg, 3500, 1, 1e5, "bogie frame mass (set A)")                                    \
  X(bogie_roll_inertia_kg_m2, 2522, 1, 1e7, "bogie roll inertia (set A)")                       \
  X(bogie_pitch_inertia_kg_m2, 1722, 1, 1e7, "bogie pitch inertia (set A)")                     \
  X(bogie_yaw_inertia_kg_m2, 3100, 1, 1e7, "bogie yaw inertia (set A)")                         \
  X(wheelset_mass_kg, 2200, 1, 1e5, "wheelset mass (set A)")                                    \
  X(wheelset_roll_inertia_kg_m2, 730, 1, 1e6, "wheelset roll inertia (set A)")                  \
  X(wheelset_yaw_inertia_kg_m2, 990, 1, 1e6, "wheelset yaw inertia (set A)")                    \
  X(axle_box_mass_kg, 66.5, 0.1, 1e4, "axle box mass (seed 002 Tab. 2; set A has none)")       \
  X(primary_kx_n_m, 11.68e6, 1, 1e10, "primary stiffness x, per axle box (set A)")              \
  X(primary_ky_n_m, 7.40e6, 1, 1e10, "primary stiffness y, per axle box (set A)")               \
  X(primary_kz_n_m, 1.173e6, 1e3, 1e10, "primary stiffness z, per axle box (set A)")            \
  X(primary_cx_n_s_m, 0, 0, 1e8, "primary damping x (set A gives none)")                        \
  X(primary_cy_n_s_m, 0, 0, 1e8, "primary damping y (set A gives none)")                        \
  X(primary_cz_n_s_m, 19.6e3, 0, 1e8, "primary damping z, per axle box (set A)")                \
  X(secondary_kx_n_m, 0.179e6, 1, 1e10, "secondary stiffness x, per bogie side (set A)")        \
  X(secondary_ky_n_m, 0.179e6, 1, 1e10, "secondary stiffness y, per bogie side (set A)")        \
  X(secondary_kz_n_m, 0.61e6, 1e3, 1e10, "secondary stiffness z, per bogie side (set A)")       \
  X(secondary_cx_n_s_m, 0, 0, 1e8, "secondary damping x (the yaw dampers act longitudinally)") \
  X(secondary_cy_n_s_m, 54.8e3, 0, 1e8, "secondary damping y, per bogie side (set A)")          \
  X(secondary_cz_n_s_m, 9.8e3, 0, 1e8, "secondary damping z, per bogie side (set A)")           \
  X(yaw_damper_c_n_s_m, 300e3, 0, 1e8, "yaw damper first stage, up to the blow-off force (B)")  \
  X(yaw_damper_c2_n_s_m, 20e3, 0, 1e8, "yaw damper second stage (B)")                           \
  X(yaw_damper_blowoff_n, 3000, 0, 1e6, "yaw damper blow-off force; 0: linear (B)")             \
  X(half_yaw_damper_span_m, 1.35, 0.1, 5, "half lateral arm of the yaw dampers (B)")            \
  X(half_bogie_spacing_m, 8.75, 0.5, 50, "l_c, half distance of the bogie centres (set A)")     \
  X(half_wheelbase_m, 1.25, 0.1, 10, "l_t, half wheelbase (set A)")                             \
  X(half_primary_span_m, 1.0, 0.1, 5, "d_w: boxes and primary springs at y = +-d_w (B)")        \
  X(half_secondary_span_m, 1.23, 0.1, 5, "secondary springs at y = +-this (B)")                 \
  X(car_cg_above_secondary_m, 0.852, 0, 5, "car centre of mass above the secondary (B)")        \
  X(secondary_above_bogie_cg_m, 0.162, 0, 5, "secondary above the bogie centre of mass (B)")    \
  X(bogie_cg_above_axle_m, 0.148, 0, 5, "bogie centre of mass above the axle (B)")              \
  X(wheel_radius_m, 0.43, 0.1, 1.5, "r0, nominal rolling radius (set A)")                       \
  X(conicity, 0.05, 0, 1, "equivalent conicity lambda (ours: a new profile)")                   \
  X(contact_angle_param, 0, 0, 100, "Wickens' epsilon (ours: 0, a pure cone)")                  \
  X(flange_clearance_m, 8e-3, 1e-4, 0.05, "lateral play before the flange spring (ours)")       \
  X(flange_k_n_m, 50e6, 0, 1e10, "flange spring (ours: robustness, not a flange model)")        \
  X(friction_coefficient, 0.3, 0, 2, "wheel-rail friction mu (ours)")                           \
  X(rail_head_radius_m, 0.3, 0.01, 10, "CHN60 crown radius (contact R_e = sqrt(r0 R_rail))")    \
  X(gravity_m_s2, 9.81, 0, 100, "gravity")

typedef struct dyn_vehicle_params {
#define DYN_PARAM_FIELD(name, def, lo, hi, doc) double name;
  DYN_VEHICLE_PARAMS(DYN_PARAM_FIELD)
  dyn_tread tread; /* DYN_TREAD_WORN (seed 002 G) */
} dyn_vehicle_params;
void dyn_vehicle_params_default(dyn_vehicle_params *v);
/* Every field in its table range; the message names the field ("vehicle.car_mass_kg"). */
int dyn_vehicle_params_check(const dyn_vehicle_params *v, hb_error *err);

/* Slab track, per rail (REFERENCE §5): CHN60 rail, fasteners, CRTS II slab on CA mortar.
 * Each rail bends vertically (EI_y) and laterally (EI_z) and twists (GK, polar mass rho I0)
 * about its shear centre; the fastener is a vertical spring-damper to the slab mass of its
 * rail seat, and a lateral and a torsional spring-damper against the slab taken rigid. The
 * torsional fastener values are derived, not published: Zhai's two vertical pad fulcrums at
 * +-b under the rail (seed 001 Fig. 2(d)), each k_v/2, resist a twist phi with k_v b^2 phi;
 * b = 0.075 m, half the 150 mm CHN60 foot. The same modes_per_spacing sets the mode count of
 * all three families (their deflection shapes have similar length scales, dyn_track.c).
 * DYN_TRACK_PARAMS is the one table of these (as DYN_VEHICLE_PARAMS: fields, defaults,
 * check, [track] keys, cache key). */
#define DYN_TRACK_PARAMS(X)                                                                     \
  X(rail_mass_kg_m, 60.64, 1, 1e3, "CHN60 rail mass per length")                                \
  X(rail_ei_n_m2, 2.059e11 * 3.217e-5, 1e3, 1e10, "vertical EI_y = 2.059e11 * 3.217e-5")        \
  X(rail_ei_lateral_n_m2, 2.059e11 * 5.24e-6, 1e3, 1e10, "lateral EI_z = 2.059e11 * 5.24e-6")   \
  X(rail_gk_n_m2, 1.9587e5, 1e2, 1e9, "torsion GK, N m^2/rad")                                 \
  X(rail_polar_inertia_kg_m, 7850 * (3.217e-5 + 5.24e-6), 1e-3, 1e2,                            \
    "rho I0 = 7850 (I_y + I_z), kg m^2/m")                                                      \
  X(fastener_spacing_m, 0.63, 0.1, 5, "fastener spacing (REFERENCE §5: 0.63-0.65)")             \
  X(fastener_k_n_m, 50e6, 1e4, 1e11, "vertical fastener stiffness per rail seat (40-60 MN/m)")  \
  X(fastener_c_n_s_m, 50e3, 0, 1e8, "vertical fastener damping (47.7-52 kN s/m)")               \
  X(fastener_lateral_k_n_m, 15e6, 1e4, 1e11, "lateral fastener stiffness per rail seat")        \
  X(fastener_lateral_c_n_s_m, 50e3, 0, 1e8, "lateral fastener damping")                         \
  X(fastener_torsion_k_n_m_rad, 50e6 * 0.075 * 0.075, 1, 1e10, "k_v b^2 (derived, above)")     \
  X(fastener_torsion_c_n_m_s_rad, 50e3 * 0.075 * 0.075, 0, 1e7, "c_v b^2 (derived, above)")    \
  X(slab_mass_kg, 6.45 * 2.55 * 0.20 * 2500 / 20, 1, 1e5,                                       \
    "CRTS II slab 6.45 x 2.55 x 0.2 m over 2 x 10 rail seats")                                  \
  X(ca_k_n_m, 900e6, 1e4, 1e12, "CA mortar per rail seat (Shock Vib 2019, 1212069)")            \
  X(ca_c_n_s_m, 83e3, 0, 1e8, "CA mortar damping per rail seat")                                \
  X(contact_half_distance_m, 0.7465, 0.3, 1.5, "b0: rails at y = -+b0 (Zhai: 1.493 / 2)")      \
  X(margin_m, 10, 0, 1e3, "free beam beyond the vehicle at each end")                           \
  X(modes_per_spacing, 2, 0.5, 8, "modes per fastener bay in each family")

typedef struct dyn_track_params {
  DYN_TRACK_PARAMS(DYN_PARAM_FIELD)
} dyn_track_params;
void dyn_track_params_default(dyn_track_params *t);
/* Every field finite and in range (stiffnesses and masses > 0, dampings >= 0,
 * modes_per_spacing in [0.5, 8]); the message names the field ("track.fastener_k_n_m"). */
int dyn_track_params_check(const dyn_track_params *t, hb_error *err);

/* Traction transmission of a motor car (seed 000 §2, Table 1; issue 13), one per wheelset,
 * all four wheelsets driven. Per driven wheelset j the model adds 8 DOFs: the wheelset's
 * longitudinal displacement x_w and its spin beyond rolling beta_w (so the longitudinal creep
 * carries the traction to the rail, and the boxes carry it to the bogie), the traction motor
 * (lateral y_m, vertical z_m on rubber mounts to the bogie frame, and its rotor's rotation
 * theta_m: seed 000's "pitch" of the motor, a motor mounted parallel to the axle turns about
 * the lateral axis), the pinion's rotation theta_p (an elastic coupling from the rotor), the
 * gearbox housing (vertical z_g, pitch beta_g) borne on the axle at the gear seat by its
 * bearings and hung from the bogie frame by a link at the far end. Angles are in the pitch
 * sense of dynamics.h (a point at offset a moves down by a beta); the pinion and motor sit
 * on the bogie-centre side of their axle (dir = -1 for the leading wheelset of a bogie).
 *
 * Gear mesh (helical pair reduced to its line of action, pressure angle alpha, backlash b):
 *   delta = cos(alpha) [dir (z_pinion_centre - z_gear_centre) - r_p theta_p - r_g beta_w],
 *   F = k(t) phi(delta) + c_m d(delta)/dt while the teeth touch, phi the backlash dead band
 *   (delta -+ b/2 outside |delta| <= b/2, 0 inside), k(t) = k_m (1 + ripple cos(2 pi f_m t)),
 *   f_m = z_g V / (2 pi r0), r_g = m z_g / 2, r_p = m z_p / 2.
 * Traction: the wheel torque T_w = r0 R / n_w holds the speed, R = M g (a + b V + c V^2) +
 * M g gradient + M acceleration (Davis, per train of mass M, n_w driven wheelsets in it);
 * the rotor carries T_m = T_w z_p / z_g (braking: R < 0) and the stator's reaction goes to
 * the bogie frame. The transmission is lossless here; gear_efficiency is what the heat
 * module charges to the gearbox. Values: loads/vehicles/motor.ini (each cited or derived).
 * One table as DYN_VEHICLE_PARAMS (fields, defaults, check, [drive] keys, cache key). */
#define DYN_DRIVE_PARAMS(X)                                                                     \
  X(gear_teeth, 85, 10, 300, "z_g (seed 000: 2451 Hz at 300 km/h; with this model's 0.92 m wheel)")           \
  X(pinion_teeth, 35, 8, 200, "z_p (ours: ratio 2.43)")                                          \
  X(gear_module_m, 0.006, 1e-3, 0.05, "normal module m (ours)")                                  \
  X(pressure_angle_rad, 0.3490658503988659, 0.1, 0.6, "alpha, 20 deg (ISO 53 basic rack)")     \
  X(mesh_stiffness_n_m, 1.4e9, 1e6, 1e11, "k_m: ISO 6336-1 c_gamma 20 N/(mm um) x 70 mm")       \
  X(mesh_ripple, 0.1, 0, 0.9, "relative amplitude of k(t) at f_m (ours)")                        \
  X(mesh_damping_ratio, 0.05, 0, 1, "zeta of the mesh, c_m = 2 zeta sqrt(k_m m_e) (ours)")       \
  X(backlash_m, 2e-4, 0, 2e-3, "total backlash on the line of action (ours)")                    \
  X(coupling_k_n_m_rad, 5e5, 1e2, 1e9, "motor-pinion coupling torsional stiffness (ours)")       \
  X(coupling_c_n_m_s_rad, 100, 0, 1e6, "its damping (ours)")                                     \
  X(rotor_inertia_kg_m2, 2.5, 1e-3, 100, "rotor, solid steel cylinder 0.30 x 0.40 m (ours)")     \
  X(pinion_inertia_kg_m2, 0.105, 1e-4, 10, "pinion, solid disc 0.21 x 0.07 m (derived)")        \
  X(gear_inertia_kg_m2, 3.56, 1e-3, 100, "gear wheel, disc 0.51/0.20 x 0.07 m (derived)")       \
  X(wheelset_spin_inertia_kg_m2, 84, 1, 1e4, "wheelset I_y about its axle (set A)")              \
  X(motor_mass_kg, 700, 1, 1e4, "traction motor (ours: a 550-600 kW frame-hung motor)")         \
  X(motor_ky_n_m, 10e6, 1e3, 1e10, "motor mount lateral stiffness (ours)")                      \
  X(motor_kz_n_m, 10e6, 1e3, 1e10, "motor mount vertical stiffness (ours)")                     \
  X(motor_c_n_s_m, 10e3, 0, 1e8, "motor mount damping, lateral and vertical (ours)")             \
  X(motor_lateral_m, 0.10, -1, 1, "motor centre from the car centre line, gear side + (ours)")   \
  X(gearbox_mass_kg, 450, 1, 1e4, "gearbox housing with pinion (ours)")                          \
  X(gearbox_pitch_inertia_kg_m2, 15, 0.1, 1e3, "its pitch inertia (ours)")                       \
  X(gearbox_cg_m, 0.15, 0, 2, "housing centre of mass from the axle, towards the pinion (ours)")\
  X(hanger_m, 0.55, 0.05, 3, "hanger link from the axle, towards the pinion (ours)")             \
  X(hanger_k_n_m, 5e6, 1e3, 1e10, "hanger link vertical stiffness (ours)")                       \
  X(hanger_c_n_s_m, 5e3, 0, 1e8, "hanger link damping (ours)")                                   \
  X(gearbox_bearing_k_n_m, 1e9, 1e5, 1e12, "housing on the axle, vertical (ours)")               \
  X(gear_lateral_m, 0.45, 0, 1.5, "gear seat from the axle centre, gear side (ours)")            \
  X(davis_a, 0.66e-3, 0, 0.1, "Davis a, N/N (CRH3: 0.66 N/kN)")                                  \
  X(davis_b_s_m, 8.82e-6, 0, 1e-2, "Davis b, N/N per m/s (CRH3: 0.00245 N/kN per km/h)")       \
  X(davis_c_s2_m2, 1.7107e-6, 0, 1e-3, "Davis c, N/N per (m/s)^2 (CRH3: 0.000132 N/kN/(km/h)^2)")\
  X(train_mass_kg, 447000, 1e3, 1e8, "train mass M (CRH3C, 8 cars)")                             \
  X(driven_wheelsets, 16, 1, 200, "driven wheelsets in the train (CRH3C: 4 motor cars x 4)")    \
  X(gradient, 0, -0.1, 0.1, "track gradient, rise per length (+ uphill)")                        \
  X(acceleration_m_s2, 0, -3, 3, "train acceleration the traction also supplies (- braking)")   \
  X(gear_efficiency, 0.98, 0.5, 1, "mesh + churning efficiency, heat only (issue 13: 0.97-0.985)")

typedef struct dyn_drive_params {
  DYN_DRIVE_PARAMS(DYN_PARAM_FIELD)
  int gear_side; /* 0: gears at the left wheels (boxes k = 2 j, bearing 1), 1: right */
} dyn_drive_params;
void dyn_drive_params_default(dyn_drive_params *d);
/* Every field in its table range; the message names the field ("drive.mesh_stiffness_n_m"). */
int dyn_drive_params_check(const dyn_drive_params *d, hb_error *err);
/* R (N) the train's driven wheelsets hold at speed V (m/s); the wheel torque per driven
 * wheelset is r0 R / driven_wheelsets. */
double dyn_drive_resistance_n(const dyn_drive_params *d, double speed_m_s, double gravity_m_s2);
/* The power one driven wheelset's traction torque delivers at V, R(V) V / driven_wheelsets
 * (W; negative when braking). */
double dyn_drive_wheelset_power_w(const dyn_drive_params *d, double speed_m_s,
                                  double gravity_m_s2);
/* Gear mesh frequency z_g V / (2 pi r0), Hz. */
double dyn_drive_mesh_hz(const dyn_drive_params *d, double speed_m_s, double radius_m);

/* ---- flexible wheelset: free–free beam modes (dyn_flexws.c) ------------------------- */
/* Bending modes of a free–free wheelset for modal superposition in dyn_model (issue 16), as
 * multibody tools couple flexible bodies. The axle is a beam along its axis s (the vehicle's
 * y, m; s = 0 at the centre) of stepped hollow circular sections, two-node Timoshenko
 * elements (Przemieniecki's stiffness with Phi = 12 EI / (kappa G A L^2), Cowper's shear
 * factor for a hollow circle, consistent translational mass, lumped section rotary inertia;
 * with shear and rotary inertia off the element is Euler–Bernoulli, exact for the static
 * deflection). Wheels (and any other disc) are rigid discs, a mass and a diametral inertia
 * at one node: the wheel web is stiff against the bending of the axle in the modes kept
 * (dyn_flexws.c says why and what is lost). The axle is axisymmetric and gyroscopic terms
 * are left out, so the vertical and the horizontal bending planes have the same modes: one
 * eigenproblem K phi = omega^2 M phi (dense, GSL's gsl_eigen_gensymmv), its two rigid-body
 * modes (translation, rotation) dropped, the others mass-normalised (phi^T M phi = 1, phi in
 * 1/sqrt(kg)). */
#define DYN_BEAM_MAX_SECTIONS 16
#define DYN_BEAM_MAX_DISCS 8
#define DYN_BEAM_MAX_POINTS 8
#define DYN_BEAM_MAX_MODES 24
#define DYN_FLEXWS_MAX_MODES 12 /* per bending plane, in dyn_model */

typedef struct dyn_beam_section {
  double s0_m, s1_m;          /* s0 < s1 */
  double outer_d_m, inner_d_m; /* inner 0: solid */
} dyn_beam_section;

typedef struct dyn_beam_disc {
  double s_m, mass_kg, inertia_kg_m2; /* diametral inertia about its own centre */
} dyn_beam_disc;

typedef struct dyn_beam {
  int n_sections; /* contiguous, sorted: the beam is [sec[0].s0, sec[n-1].s1] */
  dyn_beam_section sec[DYN_BEAM_MAX_SECTIONS];
  int n_discs;
  dyn_beam_disc disc[DYN_BEAM_MAX_DISCS];
  int n_points; /* where the mode values are wanted (each becomes a node) */
  double point_s_m[DYN_BEAM_MAX_POINTS];
  double young_pa, poisson, density_kg_m3;
  int shear, rotary;      /* 1: Timoshenko shear, section rotary inertia; 0: off */
  double max_element_m;   /* elements no longer than this */
} dyn_beam;

typedef struct dyn_beam_modes {
  int n_modes;                            /* flexible modes kept, ascending frequency */
  int n_nodes;
  double freq_hz[DYN_BEAM_MAX_MODES];
  double rigid_hz[2];                     /* the two dropped (~0: a check) */
  double w[DYN_BEAM_MAX_POINTS][DYN_BEAM_MAX_MODES];     /* deflection at point p, 1/sqrt(kg) */
  double slope[DYN_BEAM_MAX_POINTS][DYN_BEAM_MAX_MODES]; /* rotation there, 1/(m sqrt(kg)) */
  double mass_kg;                         /* 1^T M 1: beam + discs */
  double inertia_kg_m2;                   /* diametral, about s = 0 */
} dyn_beam_modes;

/* The first n_modes (<= DYN_BEAM_MAX_MODES, and < the FE DOFs - 2) flexible modes of b. */
int dyn_beam_modes_solve(const dyn_beam *b, int n_modes, dyn_beam_modes *m, hb_error *err);
/* Static deflection w (m, n_points values) under point forces f (N, n_points values,
 * self-equilibrated or not): the FE solution with the beam pinned at points 0 and 1 (w = 0
 * there), i.e. the deflection relative to the line through those two points. */
int dyn_beam_static(const dyn_beam *b, const double *f_n, double *w_m, hb_error *err);

/* The wheelset's FE model (defaults: a hollow high-speed trailer axle with 130 mm journals,
 * REFERENCE §1, the rest ours and typical, dyn_flexws.c). Journals are centred on the axle
 * boxes (vehicle.half_primary_span_m), wheel seats on the contacts (track
 * contact_half_distance_m). One table as DYN_VEHICLE_PARAMS: fields, defaults, check,
 * [flexible_wheelset] keys, cache key. */
#define DYN_FLEXWS_PARAMS(X)                                                                    \
  X(young_pa, 210e9, 1e10, 1e12, "Young's modulus (seed 002's wheelset FE model)")            \
  X(poisson, 0.3, 0, 0.49, "Poisson's ratio (seed 002)")                                        \
  X(density_kg_m3, 7800, 1000, 20000, "density (seed 002)")                                     \
  X(damping_ratio, 0.01, 0, 0.5, "modal damping ratio of every bending mode (ours)")            \
  X(journal_diameter_m, 0.130, 0.05, 0.4, "journal, the 130 mm bearing bore (REFERENCE §1)")    \
  X(journal_length_m, 0.18, 0.05, 0.5, "journal length, centred on the box (ours: 160 mm TRB)") \
  X(collar_diameter_m, 0.165, 0.05, 0.4, "dust-guard seat, journal to wheel seat (ours)")       \
  X(wheel_seat_diameter_m, 0.200, 0.05, 0.4, "wheel seat (ours)")                               \
  X(wheel_seat_length_m, 0.19, 0.05, 0.5, "wheel seat length, centred on the contact (ours)")   \
  X(body_diameter_m, 0.180, 0.05, 0.4, "axle body between the wheel seats (ours)")             \
  X(bore_diameter_m, 0.030, 0, 0.2, "bore of the hollow axle, all along (ours)")                \
  X(wheel_mass_kg, 350, 10, 3000, "one wheel, a rigid disc at its seat (ours: 920 mm wheel)")   \
  X(wheel_inertia_kg_m2, 20, 0, 500, "its diametral inertia (ours: ~ m r_g^2 / 2)")             \
  X(max_element_m, 0.02, 1e-3, 0.2, "FE element length bound")

typedef struct dyn_flexws_params {
  DYN_FLEXWS_PARAMS(DYN_PARAM_FIELD)
} dyn_flexws_params;
void dyn_flexws_params_default(dyn_flexws_params *f);
/* Every field in its table range, the bore below every diameter; the message names the
 * field ("flexible_wheelset.journal_diameter_m"). */
int dyn_flexws_params_check(const dyn_flexws_params *f, hb_error *err);
/* The beam of f: sections journal | collar | wheel seat | body | ... symmetric, the wheels at
 * +-contact_half_m, points 0, 1 = left, right contact (s = -+contact_half_m), 2, 3 = left,
 * right journal (s = -+journal_half_m). An error if the seats and journals overlap. */
int dyn_flexws_beam(const dyn_flexws_params *f, double contact_half_m, double journal_half_m,
                    int shear_and_rotary, dyn_beam *b, hb_error *err);

typedef struct dyn_model_params {
  dyn_vehicle_params vehicle;
  dyn_track_params track;
  dyn_bearing_params bearing;                /* same bearing in all 8 boxes */
  int use_defects;                           /* 0: wheels perfectly round */
  dyn_wheel_defects wheel[DYN_MODEL_NWHEEL]; /* radius_m must equal vehicle.wheel_radius_m */
  int use_irregularity;                      /* 0: smooth rails */
  dyn_irr_opts irr;                          /* all four components are used */
  int use_creep;                             /* 1 (default); 0: no tangential contact force */
  double car_lateral_force_n; /* steady lateral force on the car body (cross wind, cant
                                 deficiency), N, +y; default 0 */
  double wheelset_y0_m[DYN_MODEL_NWHEELSET]; /* initial lateral offsets, m; default 0 */
  double dt_s;                               /* > 0: this step (an error above the limit) */
  double dt_safety;                          /* Delta t = safety 2 / omega_max, default 0.5 */
  int use_drive;      /* 1: a motor car, every wheelset driven (dyn_drive_params); 0: trailer */
  int use_traction;   /* with use_drive: 1 (default) the traction torque, 0 none */
  int use_mesh_ripple; /* with use_drive: 1 (default) k(t) varies at f_m, 0 constant k_m */
  dyn_drive_params drive;
  dyn_bearing_fault fault; /* a local bearing fault (type NONE: healthy) ... */
  int fault_box;           /* ... in axle box fault_box (0..7); every other box healthy */
  /* [vehicle] wheelset = flexible: wheelset_modes > 0 bending modes per plane (vertical and
   * horizontal) of dyn_flexws_beam per wheelset, coupled at the contacts and journals; 0
   * (or rigid) is the rigid wheelset, bit for bit. */
  int wheelset_modes;          /* 0..DYN_FLEXWS_MAX_MODES; default 0 */
  dyn_flexws_params flexws;
} dyn_model_params;
/* Set A vehicle, default track and bearing, no defects, no irregularity (China spectrum,
 * 2-200 m, 2000 lines, seed 1 when switched on), creep on, dt automatic. */
void dyn_model_params_default(dyn_model_params *p);

typedef struct dyn_model dyn_model;

/* One output step (indices above). Arrays point into the model (valid during the call).
 * Bearing quantities are in the box's bearing frame; the force is the one the box (outer
 * ring) exerts on the journal (inner ring). */
typedef struct dyn_model_sample {
  double t_s; /* since the start of output (after run-in) */
  double x_m; /* car-centre position along the beam */
  double bearing_force_n[DYN_MODEL_NBOX];  /* radial resultant |(F_y, F_z)| of the box */
  double row_radial_n[DYN_MODEL_NBOX][2];  /* per row, radial resultant (row 1 0: 1 row) */
  double row_axial_n[DYN_MODEL_NBOX][2];   /* per row, axial force on the journal, +outboard */
  double row_damping_w[DYN_MODEL_NBOX][2]; /* per row, power of the bearing damping C_a |v|^2 */
  double row_damping_j[DYN_MODEL_NBOX][2]; /* its work since the start of output (time step
                                              by time step), J */
  double roller_max_n[DYN_MODEL_NBOX];     /* largest roller load */
  const double *roller_n[DYN_MODEL_NBOX];  /* rows * Z roller loads, row-major */
  const double *psi_rad[DYN_MODEL_NBOX];   /* Z roller azimuths in [0, 2 pi), 0 on top */
  double wheel_rail_n[DYN_MODEL_NWHEEL];   /* vertical wheel–rail force, compression + */
  double wheel_rail_lateral_n[DYN_MODEL_NWHEEL]; /* lateral force of the rail on the wheel,
                                                    +y (normal-force component, creep, flange) */
  double box_accel_m_s2[DYN_MODEL_NBOX];   /* axle-box vertical acceleration, down + */
  double box_accel_xyz_m_s2[DYN_MODEL_NBOX][3]; /* axle-box acceleration: longitudinal (+ as
                                                 the car's position x_m), lateral (+y), vertical
                                                 (down +, = box_accel_m_s2) */
  double wheelset_y_m[DYN_MODEL_NWHEELSET], wheelset_yaw_rad[DYN_MODEL_NWHEELSET];
  double car_accel_m_s2[2];                /* car-body centre: lateral (+y), vertical (down +) */
  /* use_drive only (else 0), per wheelset: */
  double mesh_force_n[DYN_MODEL_NWHEELSET];  /* gear mesh force on the line of action */
  double motor_torque_nm[DYN_MODEL_NWHEELSET]; /* traction torque on the rotor */
  double motor_power_w[DYN_MODEL_NWHEELSET];   /* its power T_m omega_rotor */
  double traction_n[DYN_MODEL_NWHEELSET];      /* longitudinal creep force of both wheels, + forward */
  double energy_j; /* total mechanical energy (opts.want_energy), J; else 0 */
} dyn_model_sample;
/* Return 0 to go on, non-zero to stop the run early (not an error). */
typedef int (*dyn_model_output_fn)(const dyn_model_sample *s, void *user);

typedef struct dyn_model_opts {
  double speed_m_s;  /* V > 0 */
  double distance_m; /* travelled with output, > 0 */
  double run_in_m;   /* travelled before output starts, >= 0 */
  double output_hz;  /* <= 0: every time step */
  dyn_model_output_fn output;
  void *user;
  FILE *log;       /* time step and sizes are printed here; NULL: silent */
  int want_energy; /* 1: fill sample.energy_j: kinetic + elastic (suspension, bearings,
                      Hertz, flange, track) + gravity potential - work of the steady car
                      force; conserved when nothing dissipates and nothing drives */
} dyn_model_opts;

/* What the last run used. */
typedef struct dyn_model_info {
  double dt_s, omega_max_rad_s;
  const char *dt_limit; /* "rail modes", "wheel contact", "axle box", "creep", "given" ... */
  double beam_length_m;
  int n_modes, n_fasteners; /* modes of all families and both rails; fasteners per rail */
  long steps;
  double wall_s;
  int wheelset_modes; /* flexible modes per plane used (0: rigid) */
  double wheelset_mode_hz[DYN_FLEXWS_MAX_MODES];
} dyn_model_info;

/* Checks and copies p (the model does not keep the pointer). */
int dyn_model_create(const dyn_model_params *p, dyn_model **model, hb_error *err);
void dyn_model_destroy(dyn_model **model);
/* Builds the track for the run's length L = 2 margin + vehicle length + run-in + distance
 * (rounded up to whole fastener bays), solves the static equilibrium at t = 0, integrates
 * and calls opts->output at the output rate. All allocation happens before the loop. */
int dyn_model_run(dyn_model *model, const dyn_model_opts *opts, hb_error *err);
void dyn_model_get_info(const dyn_model *model, dyn_model_info *info);

/* ---- statistics of a run's samples (dyn_summary.c) ----------------------------------
 * The one per-sample reduction of dyn_model output, used by dyn_run (the heat module's load
 * summary) and by `hotbox dynamics` (summary.json): running sums of every box's bearing,
 * wheel-rail, lateral, largest-roller and acceleration signals and of each row's radial and
 * axial force, the drive's quantities per wheelset, the roller loads per azimuth bin (bin b
 * = [b, b + 1) 360/HB_AZIMUTH_BINS deg from the top) and the last sample's bearing damping.
 * Plain data: zero it, set rows and rollers_per_row (dyn_sample_stats_init), add samples. */
typedef struct dyn_stat {
  double sum, sumsq, peak, min; /* peak, min: largest and smallest value */
} dyn_stat;
double dyn_stat_mean(const dyn_stat *a, long n); /* NaN for n = 0 */
double dyn_stat_rms(const dyn_stat *a, long n);
double dyn_stat_std(const dyn_stat *a, long n);  /* RMS about the mean, >= 0 */

typedef struct dyn_sample_stats {
  int rows, rollers_per_row;
  long n;       /* samples added */
  double t_last_s; /* time of the last sample */
  dyn_stat bearing[DYN_MODEL_NBOX], wheel_rail[DYN_MODEL_NWHEEL], lateral[DYN_MODEL_NWHEEL],
      roller[DYN_MODEL_NBOX];
  dyn_stat acc_xyz[DYN_MODEL_NBOX][3];          /* box_accel_xyz_m_s2 (longitudinal, lateral, */
  double acc_xyz_abs_peak_m_s2[DYN_MODEL_NBOX][3]; /* vertical: box_accel_m_s2) and its
                                                      largest |value| */
  dyn_stat radial[DYN_MODEL_NBOX][2], axial[DYN_MODEL_NBOX][2];
  double damping_j[DYN_MODEL_NBOX][2], damping_w[DYN_MODEL_NBOX][2]; /* last sample's */
  double bin_sum_n[DYN_MODEL_NBOX][2][HB_AZIMUTH_BINS];
  long bin_count[DYN_MODEL_NBOX][2][HB_AZIMUTH_BINS];
  dyn_stat mesh[DYN_MODEL_NWHEELSET], torque[DYN_MODEL_NWHEELSET], power[DYN_MODEL_NWHEELSET],
      traction[DYN_MODEL_NWHEELSET];
} dyn_sample_stats;
void dyn_sample_stats_init(dyn_sample_stats *s, int rows, int rollers_per_row);
void dyn_sample_stats_add(dyn_sample_stats *s, const dyn_model_sample *m);
/* Mean load of the rollers found in bin b (NaN for a bin never visited). */
double dyn_sample_stats_bin_mean(const dyn_sample_stats *s, int box, int row, int b);
/* Mean power of row's bearing damping: its work over the duration (the last sample's power
 * when the duration is 0), W. */
double dyn_sample_stats_damping_w(const dyn_sample_stats *s, int box, int row);
/* One side of the car, statically determinate: (M_c/8 + M_t/4 + M_w/2 + M_box) g, N. */
double dyn_static_wheel_load_n(const dyn_vehicle_params *v);

/* The largest local maxima of the one-sided amplitude spectrum of x (mean removed, Hann
 * window, amplitude 2 |X_k| / sum w, so that a sine of amplitude A reads A), by FFTW's real
 * transform, at most max_peaks into pk (largest first); *npk = 0 for fewer than 8 samples.
 * *df_hz = fs_hz / n, the line spacing. */
typedef struct dyn_peak {
  double f_hz, amp;
} dyn_peak;
int dyn_spectrum_peaks(const double *x, long n, double fs_hz, int max_peaks, dyn_peak *pk,
                       int *npk, double *df_hz, hb_error *err);

/* ---- vibration: spectra and envelope (dyn_envelope.c) -------------------------------
 * Resonance demodulation (seed 004 §3.1): the axle-box acceleration band-passed around a
 * resonance the bearing's impacts excite, its Hilbert envelope, the envelope's spectrum.
 * Default band (README, results/validation/vibration.md): the vertical axle-box-on-bearing
 * resonance of this model, the box (66.5 kg) on the bearing's contact stiffness, found in
 * the healthy spectrum. */
#define DYN_VIB_BAND_LO_HZ 1000.0
#define DYN_VIB_BAND_HI_HZ 2500.0

/* One-sided amplitude spectrum of x (n >= 8): amp[k], k = 0 .. n/2, at f_k = k fs / n; mean
 * removed, Hann window, amp = 2 |X_k| / sum w (a sine of amplitude A on a line reads A; the
 * same scaling as dyn_spectrum_peaks). amp: caller array of n/2 + 1. */
int dyn_amplitude_spectrum(const double *x, long n, double *amp, hb_error *err);
/* Envelope |a(t)| of the analytic signal a = x_b + i H[x_b] of x band-passed to
 * [lo_hz, hi_hz] (FFTW: the lines outside the band zeroed, the positive ones inside
 * doubled, the negative ones zeroed, inverse transform; lo_hz <= 0 keeps the mean, hi_hz
 * >= fs/2 keeps the Nyquist line). The record is taken as periodic: cos(2 pi f t) over whole
 * periods has envelope 1, its Hilbert transform is sin. env: caller array of n; hilbert
 * (n values, or NULL) receives Im a = H[x_b]. */
int dyn_envelope(const double *x, long n, double fs_hz, double lo_hz, double hi_hz, double *env,
                 double *hilbert, hb_error *err);
/* The largest local maximum of amp (nlines lines spaced df_hz, a Hann-window spectrum) in
 * [f - h, f + h], h = max(tol f, df_hz) (a low line gets one line each side), its frequency and amplitude refined from the ratio to its
 * larger neighbour (exact for one tone with the Hann window, leakage of other lines
 * aside); *pk, and 1 when found, else 0 (pk zeroed). */
int dyn_spectrum_peak_near(const double *amp, long nlines, double df_hz, double f_hz,
                           double tol_rel, dyn_peak *pk);
/* The median of amp over [f_lo, f_hi] (the envelope spectrum's background), NaN if empty. */
double dyn_spectrum_median(const double *amp, long nlines, double df_hz, double f_lo_hz,
                           double f_hi_hz);

/* ---- load summaries with a disk cache (dyn_run.c) ---------------------------------- */
/* dyn_run: one dyn_model run reduced to per-box, per-row load statistics (what the heat
 * module needs for a speed and defect state), cached on disk. Row r's radial force is the
 * resultant |(F_y, F_z)| of its rollers on the journal in the bearing frame, its axial
 * force F_x (positive outboard on the journal), dyn_model_sample.row_radial_n / row_axial_n.
 *
 * Cache: key = canonical serialisation of every input that affects the result, field by
 * field in a fixed order as little-endian int64 / IEEE-754 bit patterns (never raw struct
 * bytes: no padding, no pointers), led by DYN_RUN_CACHE_VERSION and HOTBOX_VERSION; wheel
 * defects enter only when use_defects (and polygons only up to num_polygons), irregularity
 * options only when use_irregularity, because the model ignores them otherwise. Hash:
 * 64-bit FNV-1a of the key; file cache_dir/dyn_<16 hex digits>.bin = header (magic
 * "HBDYNRUN", format version, sizeof(dyn_load_summary), hash, key length), the key itself,
 * the summary, FNV-1a of the summary bytes; written atomically (hb_out). A hit requires the
 * whole header, the exact key bytes (so a hash collision is a miss, not a wrong answer) and
 * the checksum to match. A missing, truncated, corrupt or foreign file is a miss: the run
 * is made and the file rewritten (status DYN_CACHE_REPLACED), never an error. An entry
 * whose checksum matches but whose fields are out of bounds (counts against the run and each
 * other, forces and powers finite, radial forces >= 0, all below 10 MN / 10 MW) is an error
 * naming the file and field (HB_ERR_VALUE), as is a cache path that is not a regular file.
 * From the look-up to the write the process holds cache_dir/dyn_<hash>.lock (flock,
 * waiting): a second process needing the same entry meanwhile waits and reads it. Bump
 * DYN_RUN_CACHE_VERSION whenever the model's numerics change. */
#define DYN_RUN_SERIES 2048 /* decimated (radial, axial) samples per box and row */
#define DYN_RUN_CACHE_VERSION 4

typedef struct dyn_load_summary {
  double speed_m_s;
  double duration_s; /* time of the last sample (t = 0 at the first) */
  long n_samples;
  int rows, rollers_per_row;
  /* per box and row (row 1 zero for one row), N: radial force mean / RMS / peak (max) */
  double row_mean_n[DYN_MODEL_NBOX][2], row_rms_n[DYN_MODEL_NBOX][2],
      row_peak_n[DYN_MODEL_NBOX][2];
  /* axial force (signed, + outboard): mean, RMS, peak = largest |F_a| */
  double axial_mean_n[DYN_MODEL_NBOX][2], axial_rms_n[DYN_MODEL_NBOX][2],
      axial_peak_n[DYN_MODEL_NBOX][2];
  double roller_peak_n[DYN_MODEL_NBOX]; /* largest roller load of the run, any row */
  /* mean power of the bearing damping per box and row over the output (its work divided by
   * the duration; the instantaneous power of the one sample when the duration is 0), W */
  double damping_power_w[DYN_MODEL_NBOX][2];
  /* mean load of the rollers found in bin b over all samples (0 for a bin never visited),
   * and how many roller-samples fell in it */
  double bin_mean_n[DYN_MODEL_NBOX][2][HB_AZIMUTH_BINS];
  long bin_count[DYN_MODEL_NBOX][2][HB_AZIMUTH_BINS];
  /* decimated series: entry i is the first output sample at or after t_i = i * series_dt_s,
   * series_dt_s = distance / (V DYN_RUN_SERIES); series_n <= DYN_RUN_SERIES entries (fewer
   * when the output rate is lower). For the SKF moment on instantaneous loads. */
  /* motor car (use_drive), per wheelset, over the samples: mean traction power on the
   * rotor (W), mean longitudinal creep force (N), RMS gear mesh force (N); 0 on a trailer */
  double motor_power_w[DYN_MODEL_NWHEELSET], traction_n[DYN_MODEL_NWHEELSET],
      mesh_rms_n[DYN_MODEL_NWHEELSET];
  int series_n;
  double series_dt_s;
  double series_radial_n[DYN_MODEL_NBOX][2][DYN_RUN_SERIES];
  double series_axial_n[DYN_MODEL_NBOX][2][DYN_RUN_SERIES];
} dyn_load_summary;

typedef enum dyn_cache_status {
  DYN_CACHE_OFF = 0,     /* cache_dir NULL */
  DYN_CACHE_MISS = 1,    /* no file: run and stored */
  DYN_CACHE_HIT = 2,     /* read from the file, no run */
  DYN_CACHE_REPLACED = 3 /* a file was there but invalid (truncated, corrupt, other key) */
} dyn_cache_status;

/* fraction of the distance done, in [0, 1]; return non-zero to stop (HB_ERR_INTERRUPT) */
typedef int (*dyn_run_progress_fn)(double fraction, void *user);

typedef struct dyn_run_opts {
  double speed_m_s, distance_m, run_in_m, output_hz; /* as dyn_model_opts */
  const char *cache_dir;        /* created if missing; NULL: no cache */
  dyn_run_progress_fn progress; /* may be NULL */
  void *user;
  dyn_cache_status *status;     /* out, may be NULL */
} dyn_run_opts;

/* Fills *out (zeroed first, so it compares bytewise) from the cache or a run. Errors: the
 * model's (invalid params or opts, numerics), HB_ERR_IO when cache_dir cannot be created or
 * the file cannot be written, HB_ERR_INTERRUPT when progress stopped the run (nothing is
 * cached then). */
int dyn_run(const dyn_model_params *p, const dyn_run_opts *o, dyn_load_summary *out,
            hb_error *err);
/* The cache entry of (p, o) without a run: *hit = 1 and *out filled when cache_dir holds a
 * valid entry; *hit = 0 (and *out zeroed) on a miss, never a run. The errors of dyn_run's
 * look-up (an entry out of bounds, a path that is not a regular file). No lock is taken. */
int dyn_run_cache_load(const dyn_model_params *p, const dyn_run_opts *o, dyn_load_summary *out,
                       int *hit, hb_error *err);
/* The cache key's hash of (p, o) (what names the file). */
uint64_t dyn_run_hash(const dyn_model_params *p, const dyn_run_opts *o);

#endif
