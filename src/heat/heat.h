/* heat — heat generation and heat-transfer data of an axle-box bearing: the SKF frictional
 * moment of each tapered roller row from its loads, speed and base-oil viscosity (REFERENCE
 * §8, seed 003 eqs. (5)-(16)), averaging over a load history, the ASTM D341 (Walther)
 * viscosity-temperature relation, the split of the friction power onto the bearing's faces
 * (seed 003 eq. (17), seed 004 eq. (2)) and around the circumference, and the film and
 * radiation coefficients of seed 003 eqs. (20)-(26) with air and base-oil properties from
 * tables. Knows nothing of time integration or of the FE mesh.
 *
 * SI at the interface (N, m, rad/s, K, m^2/s, W, N m); the SKF catalogue's units (N mm,
 * r/min, mm^2/s, mm) are used only inside heat_friction.c, converted in one place. Constants
 * of the catalogue's empirical formulas (R1, S1, K_rs, ...) keep the catalogue's units.
 * Every constant has a default (the *_default functions) and a key with its source in a
 * commented file: loads/friction.ini, loads/films.ini, materials/air.ini, materials/grease.ini
 * ([lubricant]).
 * Sources: docs/references.md. */
#ifndef HOTBOX_HEAT_H
#define HOTBOX_HEAT_H

#include "core/core.h"
#include "fem/fem.h"
#include "mesh/mesh.h"

/* ---- SKF frictional moment of one tapered roller row (heat_friction.c) ---------------- */
/* M = M_rr + M_sl + M_seal + M_drag (M_drag = 0 for grease), per row, n in r/min, nu in
 * mm^2/s, lengths in mm, loads in N, M in N mm (converted to N m on output):
 *   M_rr = phi_ish phi_rs G_rr (nu n)^0.6,
 *   phi_ish = 1 / (1 + k_ish (n d_m)^1.28 nu^0.64),
 *   phi_rs = exp(-k_rs nu n (d + D) sqrt(k_z / (2 (D - d)))),
 *   G_rr = R1 d_m^2.38 (F_r + R2 Y F_a)^0.31,
 *   M_sl = mu_sl G_sl,  G_sl = S1 d_m^0.82 (F_r + S2 Y F_a),
 *   mu_sl = phi_bl mu_bl + (1 - phi_bl) mu_EHL,  phi_bl = exp(-k_bl (n nu)^1.4 d_m),
 *   M_seal = K_S1 d_s^beta + K_S2.
 * A double-row bearing is two single rows, each with its own (F_r, F_a), their moments
 * added (SKF: "for paired bearings, the frictional moment can be calculated separately for
 * each bearing and the results added together"). The axial load (friction.ini axial_rule):
 *   HEAT_AXIAL_INDUCED (default): F_a = the row's own axial force as the dynamics gives it
 *     (the thrust its rollers carry: induced by the radial load through the contact angle,
 *     reacted by the other row, plus any external axial load), with the catalogue's
 *     single-row Y = 0.4 cot(alpha_outer) (SKF 2016 Table 2a: "Y for single row bearings";
 *     axial_y > 0 overrides it);
 *   HEAT_AXIAL_NONE: F_a = 0 (radial load only; a tapered row always carries its induced
 *     thrust, so this understates it);
 *   HEAT_AXIAL_SEED003: Y = seed 003 eq. (11)'s gamma_b = y1 if F_am/F_rm <= e, else y2, on
 *     the MEAN loads of the history: paired-bearing equivalent-load factors of a 16 deg
 *     bearing, not this bearing's (heat_friction.c).
 * friction_scale multiplies the whole moment: 1 unless calibrated (bounded [0.5, 2]). */
/* The bounds of the two calibrated parameters: [friction] friction_scale and [films]
 * installation_factor (checked by their readers and heat_*_params_check; fitted within them
 * by the fleet's calibration). */
#define HEAT_FRICTION_SCALE_MIN 0.5
#define HEAT_FRICTION_SCALE_MAX 2.0
#define HEAT_INSTALLATION_MIN 0.5
#define HEAT_INSTALLATION_MAX 2.5
typedef enum heat_axial_rule {
  HEAT_AXIAL_INDUCED = 0,
  HEAT_AXIAL_NONE = 1,
  HEAT_AXIAL_SEED003 = 2
} heat_axial_rule;

/* Temperature at which the base-oil viscosity nu enters the moment (friction.ini
 * viscosity_at; the run module evaluates it on the field). SKF: nu is "the actual operating
 * viscosity of the oil or the base oil of the grease", the operating temperature "the
 * steady-state temperature [the bearing] attains when running", and the inlet shear heating
 * of the contact is what phi_ish accounts for. OUTER_RING (default): the row's outer
 * raceway, the bearing temperature the catalogue's constants were measured against;
 * BEARING_MEAN: the volume mean of the row's rings, rollers and cage; CONTACT: the row's
 * raceways and roller faces (counts the contact heating twice with phi_ish). */
typedef enum heat_viscosity_ref {
  HEAT_NU_OUTER_RING = 0,
  HEAT_NU_BEARING_MEAN = 1,
  HEAT_NU_CONTACT = 2
} heat_viscosity_ref;

typedef struct heat_friction_params {
  double r1, r2, s1, s2; /* G_rr, G_sl constants (catalogue units): 2.31e-6, 10.9, 0.019, 2 */
  double k_ish;          /* inlet shear heating constant, 1.84e-9 */
  double k_rs;           /* replenishment/starvation constant, 6e-8 (grease) */
  double k_z;            /* bearing-type constant, 6 (tapered roller) */
  double k_bl;           /* phi_bl constant on d_m, 2.6e-8 (= seed 003's 5.2e-8 on R_m) */
  double mu_bl, mu_ehl;  /* 0.15, 0.002 (SKF, tapered roller; seed 003 prints 0.05) */
  heat_axial_rule axial_rule;           /* HEAT_AXIAL_INDUCED */
  double axial_e, axial_y1, axial_y2;   /* seed 003 eq. (11): 0.43, 1.6, 2.3 */
  double axial_y;                       /* INDUCED: Y; <= 0: 0.4 cot(alpha_outer) */
  heat_viscosity_ref viscosity_at;      /* HEAT_NU_OUTER_RING */
  double friction_scale;                /* calibration multiplier of M, 1 (in [0.5, 2]) */
  /* the band's constants (heat_friction_band_params): the lowest and highest of the
   * catalogue's tapered-roller series, R1 1.76e-6 (302) .. 2.71e-6 (330), R2 10.9 .. 11.3,
   * S1 0.010 (330) .. 0.019 (all other series) */
  double band_r1_low, band_r1_high, band_r2_low, band_r2_high, band_s1_low, band_s1_high;
  double seal_ks1, seal_beta, seal_ks2; /* M_seal [N mm] = K_S1 d_s[mm]^beta + K_S2: 0, 2, 0 */
  double flange_fraction;               /* share of M_sl on the rib / roller large end, 0.8 */
  double azimuth_exponent;              /* per-roller rolling friction ~ Q^e around the row, 0.31 */
  double palmgren_f0, palmgren_f1;      /* seed 000 eqs. (9)-(11) cross-check: 6, 0.0004 */
} heat_friction_params;

/* One tapered roller row. The catalogue's d and D are the bearing's bore and outside
 * diameter (seed 003 eq. (9) writes the same expression with the raceway radii R_iex, R_oin;
 * pass those here to follow the seed literally). */
typedef struct heat_row_geometry {
  double bore_m;           /* d */
  double outer_diameter_m; /* D > d */
  double pitch_diameter_m; /* d_m, d < d_m < D */
  double seal_diameter_m;  /* d_s (seal counterface) */
  double alpha_inner_rad;  /* roller-cone raceway angle alpha_i */
  double alpha_outer_rad;  /* roller-cup raceway angle alpha_e (the catalogue's alpha) */
  double alpha_rib_rad;    /* rib contact angle alpha_f; <= 0: on-apex 90 deg - (a_i+a_e)/2 */
} heat_row_geometry;

/* SKF 2016 generic tapered-roller series constants and seed 003 eq. (11) (see friction.ini). */
void heat_friction_params_default(heat_friction_params *p);
/* The parameters of one end of the friction band: p with R1, R2, S1 at the band's low (high
 * = 0) or high end and the axial rule given. */
void heat_friction_band_params(const heat_friction_params *p, int high, heat_axial_rule rule,
                               heat_friction_params *out);
/* The mesh's bearing (README, seed 000 Table 2): 130 x 230 mm, d_m = 180.5 mm, alpha_i =
 * 7.75 deg, alpha_e = 10 deg, d_s = 150 mm, on-apex rib. */
void heat_row_geometry_default(heat_row_geometry *g);
/* Ranges; messages name friction params by their friction.ini key, geometry by field. */
int heat_friction_params_check(const heat_friction_params *p, hb_error *err);
int heat_row_geometry_check(const heat_row_geometry *g, hb_error *err);

/* Every term of one row's moment (moments in N m; G in catalogue units). */
typedef struct heat_moment_terms {
  double n_rpm, nu_mm2_s; /* catalogue-unit speed and viscosity used */
  double axial_factor;    /* Y or gamma_b used */
  double phi_ish, phi_rs, phi_bl, mu_sl;
  double g_rr, g_sl; /* G_rr, G_sl (mean over the history for averaged moments) */
  double m_rr_nm, m_sl_nm, m_seal_nm, m_drag_nm, m_nm;
} heat_moment_terms;

/* Axial load factor for mean row loads |F_r|, |F_a| (N) by p->axial_rule. */
double heat_axial_factor(const heat_friction_params *p, const heat_row_geometry *g,
                         double fr_mean_n, double fa_mean_n);

/* Moment at one load state: radial fr_n, axial fa_n (magnitudes are used), inner-ring speed
 * omega_rad_s >= 0 relative to the outer ring, base-oil viscosity nu_m2_s > 0. */
int heat_row_moment(const heat_friction_params *p, const heat_row_geometry *g, double fr_n,
                    double fa_n, double omega_rad_s, double nu_m2_s, heat_moment_terms *out,
                    hb_error *err);

/* Averaging over a load history. INSTANT (default): M on every sample, averaged. Since
 * phi_ish, phi_rs, phi_bl and mu_sl do not depend on load, <M> = phi_ish phi_rs (nu n)^0.6
 * <G_rr> + mu_sl <G_sl> + M_seal exactly, so the load history enters only through <G_rr>
 * and <G_sl> (one pass, then any number of cheap evaluations in the viscosity iteration).
 * MEAN / RMS: M at the mean / RMS loads (the literature's equivalent-load shortcuts).
 * PEAK: M at the peak loads of the history (largest |F_r| and |F_a|), as if the bearing
 * carried its peak load all the time: seed 003's apparent method for its wheel-flat results,
 * not physical (friction is a function of the instantaneous load). */
typedef enum heat_avg_mode {
  HEAT_AVG_INSTANT = 0,
  HEAT_AVG_MEAN = 1,
  HEAT_AVG_RMS = 2,
  HEAT_AVG_PEAK = 3
} heat_avg_mode;

typedef struct heat_row_loads {
  heat_avg_mode mode;
  long n_samples;
  double fr_mean_n, fa_mean_n, fr_rms_n, fa_rms_n; /* of |F_r|, |F_a| */
  double fr_peak_n, fa_peak_n;                     /* largest |F_r|, |F_a| */
  double axial_factor;                             /* from the mean loads */
  double g_rr_mean, g_sl_mean;                     /* <G_rr>, <G_sl> for the mode */
} heat_row_loads;

/* One pass over n_samples >= 1 samples fr_n[], fa_n[] (N; fa_n may be NULL: zero axial
 * load). A non-finite sample is an error naming its index. */
int heat_row_load_moments(const heat_friction_params *p, const heat_row_geometry *g, long n_samples,
                          const double *fr_n, const double *fa_n, heat_avg_mode mode,
                          heat_row_loads *out, hb_error *err);
/* The averaged moment from precomputed load moments at speed and viscosity. */
int heat_row_moment_from_loads(const heat_friction_params *p, const heat_row_geometry *g,
                               const heat_row_loads *loads, double omega_rad_s, double nu_m2_s,
                               heat_moment_terms *out, hb_error *err);
/* Both steps at once. */
int heat_row_moment_avg(const heat_friction_params *p, const heat_row_geometry *g, long n_samples,
                        const double *fr_n, const double *fa_n, double omega_rad_s, double nu_m2_s,
                        heat_avg_mode mode, heat_moment_terms *out, hb_error *err);

/* Older Palmgren model (seed 000 eqs. (9)-(11) as REFERENCE §8 states it), N m:
 * M0 = 1e-7 f0 (nu n)^(2/3) d_m^3 (nu n >= 2000), else 160e-7 f0 d_m^3 (load-independent);
 * M1 = f1 P1 d_m, P1 = max(2 Y F_a, F_r) (load-dependent). Y as heat_axial_factor. */
typedef struct heat_palmgren {
  double m0_nm, m1_nm, m_nm;
} heat_palmgren;
int heat_palmgren_moment(const heat_friction_params *p, const heat_row_geometry *g, double fr_n,
                         double fa_n, double omega_rad_s, double nu_m2_s, heat_palmgren *out,
                         hb_error *err);

/* ---- lubricant viscosity, fluid property tables (heat_lube.c) ------------------------- */
/* ASTM D341 (Walther): log10(log10(nu_cSt + 0.7)) = A - B log10(T_K), fitted through
 * nu(40 C) and nu(100 C) (the simple Z = nu + 0.7 form of D341, meant for nu >= 2 cSt). */
typedef struct heat_walther {
  double a, b;
} heat_walther;
/* nu40_m2_s > nu100_m2_s > 0, else an error naming nu40_mm2_s / nu100_mm2_s. */
int heat_walther_fit(double nu40_m2_s, double nu100_m2_s, heat_walther *w, hb_error *err);
double heat_walther_nu(const heat_walther *w, double temp_k); /* m^2/s */
/* Fit and evaluate at once; NAN when the inputs are not nu40 > nu100 > 0, temp_k > 0 (use
 * heat_walther_fit to get a message). */
double heat_viscosity_walther(double nu40_m2_s, double nu100_m2_s, double temp_k);

/* A property against temperature, linear between points (GSL bsearch), constant beyond. */
#define HEAT_TABLE_MAX 32
typedef struct heat_table {
  int n; /* >= 1 */
  double temp_k[HEAT_TABLE_MAX];
  double value[HEAT_TABLE_MAX];
} heat_table;
double heat_table_eval(const heat_table *t, double temp_k);

/* Fluid properties at one temperature, as the film correlations use them. */
typedef struct heat_fluid {
  double k_w_mk, nu_m2_s, pr, beta_1_k;
  double rho_kg_m3; /* the lubricant's (EHL film); 0 where unused */
} heat_fluid;

/* Air at atmospheric pressure: k, nu, Pr tables; beta = 1/T (ideal gas). */
typedef struct heat_air {
  heat_table k_w_mk, nu_m2_s, pr;
} heat_air;
/* Incropera & DeWitt, Fundamentals of Heat and Mass Transfer, Table A.4, 250-500 K. */
void heat_air_default(heat_air *a);
int heat_air_props(const heat_air *a, double temp_k, heat_fluid *out, hb_error *err);

/* Grease base oil: Walther viscosity, k / rho / cp tables, constant expansion coefficient;
 * Pr = nu rho cp / k. */
typedef struct heat_lubricant {
  double nu40_m2_s, nu100_m2_s;
  double beta_1_k;
  heat_table k_w_mk, rho_kg_m3, cp_j_kgk;
} heat_lubricant;
/* materials/grease.ini [lubricant] defaults (base oil 110 / 11 mm^2/s, Incropera Table A.5
 * mineral oil properties). */
void heat_lubricant_default(heat_lubricant *l);
int heat_lubricant_check(const heat_lubricant *l, hb_error *err);
int heat_lubricant_props(const heat_lubricant *l, double temp_k, heat_fluid *out, hb_error *err);

/* ---- power split (heat_split.c) ------------------------------------------------------- */
/* P = M omega of one row onto its faces: M_rr and the raceway share (1 - flange_fraction)
 * of M_sl go to the two raceway contacts in proportion to the contact forces Q_i = c_i Q_e
 * of seed 004 eq. (2), each contact's power 1:1 between roller and ring (seed 003 eq. (17));
 * flange_fraction of M_sl goes to the rib contact, 1:1 roller large end / rib; M_seal 1:1
 * seal lip / counterface. damping_w >= 0, the power the bearing damping dissipates in the
 * row (seed 003 eq. (4); the dynamics module's), joins the raceway power: it is the work of
 * the roller contacts' damping forces. The parts sum to M omega + damping_w. */
typedef struct heat_row_power {
  double roller_w, inner_raceway_w, outer_raceway_w, roller_end_w, rib_w, seal_lip_w,
      seal_counterface_w;
  double total_w;   /* M omega + damping_w */
  double damping_w; /* bearing damping dissipated in the row's raceway contacts */
  double c_i, c_f; /* seed 004 eq. (2) force ratios Q_i/Q_e, Q_f/Q_e used */
} heat_row_power;
int heat_row_power_split(const heat_friction_params *p, const heat_row_geometry *g,
                         const heat_moment_terms *m, double omega_rad_s, double damping_w,
                         heat_row_power *out, hb_error *err);

/* Circumferential weights of a row's raceway/roller power, from the time-averaged roller
 * load per azimuth bin (bin b = [10 b, 10 b + 10) deg from the top, as the dynamics module
 * bins them): with s the sliding share of the raceway power and f the load-independent
 * share of its rolling part,
 *   w_b = (1 - s) [f / 36 + (1 - f) Q_b^e / sum Q^e] + s Q_b / sum Q,
 * e = p->azimuth_exponent. Uniform when every Q_b is 0. Sum 1. heat_split.c explains. */
int heat_azimuth_weights(const heat_friction_params *p, const double q_bin_n[HB_AZIMUTH_BINS],
                         double sliding_share, double load_free_share, double w[HB_AZIMUTH_BINS],
                         hb_error *err);
/* The two shares for a row: s = (1 - flange_fraction) M_sl / ((1 - flange_fraction) M_sl
 * + M_rr) from m; f = M0 / (M0 + M1) of the Palmgren model at the row's mean loads. */
int heat_azimuth_shares(const heat_friction_params *p, const heat_row_geometry *g,
                        const heat_moment_terms *m, double fr_mean_n, double fa_mean_n,
                        double omega_rad_s, double nu_m2_s, double *sliding_share,
                        double *load_free_share, hb_error *err);

/* ---- film and radiation coefficients (heat_film.c) ------------------------------------ */
/* Inside the bearing, seed 003 eqs. (20), (23), (24), Nu = C X^m with the seed's constants
 * (films.ini; heat_film.c lists the corrections to the printed equations):
 *   inner ring (rotating, in base oil): h = C_i k/D (Re^2 + Gr)^m_i, Re = omega D^2/nu,
 *     Gr = g beta |dT| D^3/nu^2, D = 2 R_iex;
 *   roller: h = C_r k/D_r (omega_r D_r^2/nu)^m_r;
 *   outer ring (natural, in base oil): h = C_o k/D (Gr Pr)^m_o, D = 2 R_oin.
 * Outside, in air, standard correlations instead of seed 003 eq. (25) (which gives ~6 W/m^2K
 * at 300 km/h, below natural convection plus radiation: misprinted), each multiplied by the
 * one installation factor (films.ini installation_factor, 1, bounded [0.5, 2.5]: what a
 * calibration may fit):
 *   box exterior, a bluff body in cross-flow at u = air_speed_fraction V: Churchill &
 *     Bernstein (1977) for a cylinder of the box's mean diameter, combined with Churchill &
 *     Chu's (1975) natural convection of a horizontal cylinder as Nu^n = Nu_F^n + Nu_N^n
 *     (Incropera & DeWitt, mixed convection, n = mixed_exponent = 4 for transverse flow over
 *     cylinders), so the film falls to natural convection at standstill;
 *   exposed axle, a rotating shaft in cross-flow: Kays & Bjorklund (1958);
 *   the axle's continuation beyond the mesh's cut into the wheel (heat_axle_continuation).
 * Radiation is separate (heat_radiation_h). h in W/(m^2 K). The functions assume checked
 * inputs: params from heat_film_params_check, a fluid from heat_air_props /
 * heat_lubricant_props, lengths > 0. */
typedef struct heat_film_params {
  double inner_c, inner_exp;   /* 0.19, 1/3 */
  double roller_c, roller_exp; /* 0.33, 0.57 */
  double outer_c, outer_exp;   /* 0.53, 0.25 */
  double air_speed_fraction;   /* u_air / V beside the axle box, 0.5 */
  double installation_factor;  /* multiplier of the outside air films, 1 (in [0.5, 2.5]) */
  double mixed_exponent;       /* n of Nu^n = Nu_F^n + Nu_N^n, 4 */
  double gravity_m_s2;         /* 9.81 */
} heat_film_params;
void heat_film_params_default(heat_film_params *p);
int heat_film_params_check(const heat_film_params *p, hb_error *err);

double heat_film_inner_ring(const heat_film_params *p, const heat_fluid *f, double omega_rad_s,
                            double radius_m, double dtemp_k);
double heat_film_roller(const heat_film_params *p, const heat_fluid *f, double omega_roller_rad_s,
                        double roller_diameter_m);
double heat_film_outer_ring(const heat_film_params *p, const heat_fluid *f, double radius_m,
                            double dtemp_k);

/* Mean Nusselt numbers of the correlations (dimensionless groups in, Nu out). */
/* Churchill & Bernstein, J. Heat Transfer 99 (1977) 300: cylinder in cross-flow, Re Pr > 0.2:
 * Nu = 0.3 + 0.62 Re^(1/2) Pr^(1/3) / [1 + (0.4/Pr)^(2/3)]^(1/4) [1 + (Re/282000)^(5/8)]^(4/5) */
double heat_nu_churchill_bernstein(double re, double pr);
/* Churchill & Chu, Int. J. Heat Mass Transfer 18 (1975) 1049: horizontal cylinder,
 * Ra <= 1e12: Nu = {0.60 + 0.387 Ra^(1/6) / [1 + (0.559/Pr)^(9/16)]^(8/27)}^2 */
double heat_nu_churchill_chu_cylinder(double ra, double pr);
/* Churchill & Chu, Int. J. Heat Mass Transfer 18 (1975) 1323: vertical plate, all Ra:
 * Nu = {0.825 + 0.387 Ra^(1/6) / [1 + (0.492/Pr)^(9/16)]^(8/27)}^2 */
double heat_nu_churchill_chu_plate(double ra, double pr);
/* Kays & Bjorklund, Trans. ASME 80 (1958) 70: rotating cylinder with cross-flow in air,
 * Nu = 0.135 [(0.5 Re_w^2 + Re_D^2 + Gr) Pr]^(1/3), Re_w = omega D^2/nu, Re_D = u D/nu. */
double heat_nu_kays_bjorklund(double re_w, double re_d, double gr, double pr);
/* Free rotating disc in air, mean over one face, Re = omega R^2/nu: laminar 0.36 Re^(1/2)
 * (Cobb & Saunders, Proc. R. Soc. A 236, 1956), turbulent 0.015 Re^0.8 (Dorfman's local
 * 0.0195 Re^0.8 averaged) above Re = 2.4e5, the larger of the two. Nu = h R / k. */
double heat_nu_rotating_disc(double re);
/* (Nu_F^n + Nu_N^n)^(1/n) */
double heat_nu_mixed(double nu_forced, double nu_natural, double n);

/* Box exterior in air: h = installation_factor k/D Nu, D = 2 radius_m, Nu the mixed
 * Churchill-Bernstein (u = air_speed_fraction V) and Churchill-Chu (|dT| between surface
 * and air) numbers; air at the film temperature. */
double heat_film_exterior(const heat_film_params *p, const heat_fluid *air,
                          double train_speed_m_s, double radius_m, double dtemp_k);
/* Rotating axle in cross-flow (Kays & Bjorklund) at axle speed omega and u = fraction V, times
 * the installation factor. */
double heat_film_shaft(const heat_film_params *p, const heat_fluid *air, double train_speed_m_s,
                       double omega_rad_s, double radius_m, double dtemp_k);
/* Seed 003 eq. (25) as printed, h = 0.03 k/(2 R_a) (2 u R_a/nu)^0.57 with u = fraction V: for
 * comparison only (it is not used; results/validation/heat_paths.md). */
double heat_film_seed003_box(const heat_film_params *p, const heat_fluid *air,
                             double train_speed_m_s, double radius_m);

/* The wheelset beyond the mesh's axle cut (films.ini [wheelset]): the cut is the plane where
 * the axle enters the wheel hub; beyond it the wheel web and the axle body to the axle's
 * centre (adiabatic by symmetry: the other wheel and bearing mirror this one). */
typedef struct heat_wheelset {
  double wheel_radius_m;  /* tread radius (the dynamics' vehicle.wheel_radius_m) */
  double web_thickness_m; /* wheel web (plate), 0.03 */
  double hub_radius_m;    /* web root, 0.14 */
  double body_diameter_m; /* axle body, 0.19 */
  double bore_diameter_m; /* axle bore, 0.06 */
  double half_length_m;   /* wheel to the axle's centre, 0.75 */
  double k_w_mk;          /* wheel and axle steel, 45 */
} heat_wheelset;
void heat_wheelset_default(heat_wheelset *w);
int heat_wheelset_check(const heat_wheelset *w, hb_error *err);

/* Efficiency of an annular fin of constant thickness t (Incropera & DeWitt eq. 3.96 with the
 * corrected radius r2c = r2 + t/2 for the tip), m = sqrt(2 h / (k t)): GSL Bessel functions,
 * exponentially scaled. */
double heat_annular_fin_efficiency(double m_1_m, double r1_m, double r2c_m);

typedef struct heat_axle_continuation {
  double h_wheel_w_m2k; /* both faces of the web: rotating disc, installation factor */
  double h_body_w_m2k;  /* the axle body: rotating shaft in cross-flow */
  double wheel_efficiency;
  double g_wheel_w_k;   /* the web as an annular fin from the hub */
  double g_body_w_k;    /* the axle body to the centre, a fin with an adiabatic tip */
  double g_cut_w_k;     /* in parallel: the conductance from the cut to the air */
} heat_axle_continuation;
/* At train speed V (u = fraction V) and axle speed omega, with air at the film temperature and
 * dT = T_cut - T_air for the natural-convection floor of both films. */
void heat_axle_continuation_eval(const heat_film_params *p, const heat_wheelset *w,
                                 const heat_fluid *air, double train_speed_m_s,
                                 double omega_rad_s, double dtemp_k, heat_axle_continuation *out);
/* ---- a motor car's gearbox heat into the axle (heat_gearbox.c, issue 13) ------------------
 * The gearbox loses (1/eta - 1) of the power it transmits (mesh and churning). Its housing and
 * oil are one node at T_g, losing G_air (T_g - T_a) to the air (the exterior film correlation
 * of the axle box on a cylinder of the housing's equivalent diameter, plus radiation) and
 * G_hub (T_g - T_s) into the axle at the gear seat: the oil film on the gear wheel's faces
 * and rim, radial conduction through the gear (a disc, 2 pi k b / ln(r_o / r_i)) and the
 * press fit's contact conductance, in series. The axle body between the two wheel hubs is a
 * pin fin of length 2 L (L = heat_wheelset.half_length_m), m = sqrt(h P / (k A)) with the
 * axle body's film; the seat sits at x_s = L - seat_from_centre from the near (gear-side)
 * hub. By superposition on the continuation the mesh's cut already has (heat_axle_
 * continuation, both cuts at the same temperature), the source Q enters a fin whose ends are
 * held at the air temperature: Q_near = Q sinh(m (2L - x_s)) / sinh(2 m L) reaches the gear
 * side's cut, Q_far = Q sinh(m x_s) / sinh(2 m L) the other, the rest leaves the body's
 * surface; the seat's temperature is T_a + Q R_s + (T_cut - T_a) cosh(m (L - x_s)) / cosh(m L),
 * R_s = sinh(m x_s) sinh(m (2L - x_s)) / (k A m sinh(2 m L)). */
typedef struct heat_gearbox_params {
  double housing_area_m2;        /* wetted outside of the housing, 1.2 (ours) */
  double housing_diameter_m;     /* its equivalent cylinder for the film, 0.45 (ours) */
  double emissivity;             /* painted housing, 0.9 (Incropera Table A.11) */
  double oil_film_w_m2k;         /* splash oil on the gear wheel, 300 (ours) */
  double gear_outer_radius_m;    /* the gear wheel's pitch radius, 0.255 (motor.ini) */
  double gear_width_m;           /* its face width, 0.07 (motor.ini) */
  double hub_length_m;           /* press-fit length on the axle, 0.12 (ours) */
  double fit_conductance_w_m2k;  /* press-fit contact conductance, 1e4 (ours: 3e3-3e4) */
  double seat_from_centre_m;     /* the gear seat from the axle's centre, 0.45 (motor.ini) */
} heat_gearbox_params;
void heat_gearbox_params_default(heat_gearbox_params *g);
int heat_gearbox_params_check(const heat_gearbox_params *g, const heat_wheelset *w,
                              hb_error *err);
int heat_gearbox_read(hb_cfg *cfg, const char *section, heat_gearbox_params *g, hb_error *err);

typedef struct heat_gearbox_result {
  double loss_w;           /* the gearbox's loss */
  double t_gearbox_k;      /* housing and oil */
  double g_air_w_k, g_hub_w_k;
  double q_housing_w;      /* to the air */
  double q_axle_w;         /* into the axle at the seat */
  double q_near_w, q_far_w; /* reaching the gear side's and the other cut */
  double t_seat_k;
} heat_gearbox_result;
/* For a loss (W) at train speed V, axle speed omega, air temperature t_air and the gear
 * side's cut at t_cut (K), h_body the axle body's film (heat_axle_continuation). Fixed-point
 * on the housing's film and radiation (converged to 1e-9 K). */
int heat_gearbox_eval(const heat_gearbox_params *g, const heat_film_params *fp,
                      const heat_wheelset *w, const heat_air *air, double loss_w,
                      double train_speed_m_s, double t_air_k, double t_cut_k,
                      double h_body_w_m2k, heat_gearbox_result *out, hb_error *err);

/* Roller spin about its own axis, outer ring fixed: omega_r = omega d_m/(2 D_r)
 * (1 - (D_r cos a / d_m)^2) (2 pi BSF, REFERENCE §1), a = mean contact angle. */
double heat_roller_spin(double omega_inner_rad_s, double pitch_diameter_m, double roller_diameter_m,
                        double alpha_rad);
/* Radiation (seed 003 eq. (26) with sigma = 5.670374419e-8, not its 5.73): power eps sigma A
 * (T1^4 - T2^4) W, and the linearised coefficient h_r = eps sigma (T1^2 + T2^2)(T1 + T2),
 * exact in the sense h_r (T1 - T2) = eps sigma (T1^4 - T2^4). Temperatures in K. */
double heat_radiation_power(double emissivity, double area_m2, double t1_k, double t2_k);
double heat_radiation_h(double emissivity, double t1_k, double t2_k);

/* ---- rolling-contact conductance (heat_contact.c) --------------------------------------
 * The thermal conductance of one roller's contact under its load Q: Hertz contact, the EHL
 * film in it, and the moving-source (flash) resistance of each body, in series (heat_contact.c
 * gives the formulas and their sources). Line contact on the raceways, point contact of the
 * spherical large end on the cone rib. SI; the oil at the contact temperature. */
typedef struct heat_contact_params {
  double young_pa, poisson;               /* bearing steel: 208e9, 0.3 */
  double k_w_mk, rho_kg_m3, cp_j_kgk;     /* 46.6, 7810, 475 (materials/steel.ini) */
  double alpha_pv_a, alpha_pv_b;          /* pressure-viscosity alpha = a nu^b, nu m^2/s:
                                             1.29e-7, 0.204 (Jungnickel 2010) */
  double end_radius_ratio;                /* roller end sphere / apex distance, 0.9 */
  double rib_contact_offset_m;            /* rib contact below the roller axis, 9e-3 */
} heat_contact_params;
void heat_contact_params_default(heat_contact_params *p);
int heat_contact_params_check(const heat_contact_params *p, hb_error *err);

/* The model holds a table of the band's mean rise F(L) (GSL quadrature once, a cubic spline
 * in log-log) so that the conductances are cheap in every update of a transient. */
typedef struct heat_contact_model heat_contact_model;
int heat_contact_model_create(const heat_contact_params *p, heat_contact_model **m,
                              hb_error *err);
void heat_contact_model_destroy(heat_contact_model **m);
const heat_contact_params *heat_contact_model_params(const heat_contact_model *m);
/* Jaeger's band source: F(L) = theta_mean / (q b / k) at Peclet L = u b / (2 kappa), by
 * quadrature (heat_band_mean_rise) or from the model's table (heat_contact_band_rise). */
double heat_band_mean_rise(double peclet);
double heat_contact_band_rise(const heat_contact_model *m, double peclet);
/* Pressure-viscosity coefficient (1/Pa) at kinematic viscosity nu. */
double heat_contact_alpha_pv(const heat_contact_params *p, double nu_m2_s);

typedef struct heat_contact_result {
  double half_width_m; /* Hertz b (line) or a (point); 0 out of contact */
  double peclet;       /* u b / (2 kappa), floored at b / l for a line */
  double r_body_k_w;   /* moving-source resistance of one body (the mean of the two, point) */
  double film_m;       /* central EHL film */
  double r_film_k_w;
  double g_w_k;        /* 1 / (2 R_body + R_film); 0 for Q <= 0 */
} heat_contact_result;
/* Roller on a raceway: load Q (N) over the effective length, radius R' of the curvature sum,
 * entrainment speed u; oil (nu, rho, k) at the contact temperature. */
void heat_line_contact(const heat_contact_model *m, double load_n, double length_m,
                       double radius_m, double speed_m_s, const heat_fluid *oil,
                       heat_contact_result *out);
/* Roller end on the rib: load F, principal radii R_x (motion), R_y, the surface speeds of the
 * two bodies relative to the contact (rib, roller end). */
void heat_point_contact(const heat_contact_model *m, double load_n, double rx_m, double ry_m,
                        double speed_a_m_s, double speed_b_m_s, const heat_fluid *oil,
                        heat_contact_result *out);

/* The contacts of a tapered row: R' of the cone and cup contacts, the rolling speed per unit
 * axle speed, the rib contact's radii, radius and offset. */
typedef struct heat_row_contact_geometry_t {
  double length_m, radius_inner_m, radius_outer_m;
  double rolling_speed_per_omega_m; /* u = this x omega (outer ring fixed) */
  double rib_rx_m, rib_ry_m;        /* end sphere against the cone rib */
  double rib_radius_m;              /* distance of the rib contact from the axle axis */
  double rib_offset_m;              /* and from the roller axis */
} heat_row_contact_geometry_t;
void heat_row_contact_geometry(const heat_contact_params *p, double roller_diameter_m,
                               double roller_length_m, double pitch_diameter_m,
                               double alpha_inner_rad, double alpha_outer_rad,
                               heat_row_contact_geometry_t *g);

/* ---- readers (heat_params.c) ---------------------------------------------------------- */
/* Each starts from *p as given (the caller sets the defaults) and overrides every key of
 * `section` that is present; malformed or out-of-range values are errors naming file:line,
 * section and key. They do not check for unknown keys (the caller owns the cfg). */
int heat_friction_params_read(hb_cfg *cfg, const char *section, heat_friction_params *p,
                              hb_error *err);
int heat_row_geometry_read(hb_cfg *cfg, const char *section, heat_row_geometry *g, hb_error *err);
int heat_film_params_read(hb_cfg *cfg, const char *section, heat_film_params *p, hb_error *err);
int heat_wheelset_read(hb_cfg *cfg, const char *section, heat_wheelset *w, hb_error *err);
int heat_contact_params_read(hb_cfg *cfg, const char *section, heat_contact_params *p,
                             hb_error *err);
int heat_air_read(hb_cfg *cfg, const char *section, heat_air *a, hb_error *err);
int heat_lubricant_read(hb_cfg *cfg, const char *section, heat_lubricant *l, hb_error *err);

/* ---- mapping (heat_map.c) -------------------------------------------------------------
 * Puts powers onto mesh surfaces as FE flux loads. Azimuth psi about the axle axis (mesh
 * frame: x axle, z up): psi = atan2(y, z) in [0, 2 pi), 0 at the top, the dynamics
 * module's roller azimuth; bin b covers [b, b + 1) 2 pi / HB_AZIMUTH_BINS. */
typedef struct heat_map heat_map;
int heat_map_create(fem_problem *p, const mesh *m, heat_map **out, hb_error *err);
void heat_map_destroy(heat_map **hm);
double heat_map_azimuth(const double x[3]);
/* Adds a (zero) flux load on the named surface; *handle names it for heat_map_set_flux. */
int heat_map_add_flux(heat_map *hm, const char *surface, int *handle, hb_error *err);
/* Sets the load's total power (W, into the body) and its azimuthal distribution: weights
 * (HB_AZIMUTH_BINS values, any scale; NULL: uniform per area) are the flux densities at the
 * bin centres, linear in between: on a surface of revolution the shares of the power per
 * bin, whatever the faces. The FE integral of the flux equals
 * power_w to rounding. Cheap: call it at every change of the powers. */
int heat_map_set_flux(heat_map *hm, int handle, double power_w, const double *weights,
                      hb_error *err);
double heat_map_flux_power(const heat_map *hm, int handle);
/* A field (contact) pair's conductance around the circumference: h(x) = c f(psi(x)) with f
 * the periodic linear interpolation between bin centres of weights (HB_AZIMUTH_BINS values >=
 * 0, any scale; NULL or all 0: uniform), c such that the pair's total conductance sum h A
 * over its overlaps is total_w_k (W/K) exactly. Cheap: call it at every change. */
int heat_map_add_contact(heat_map *hm, int pair, int *handle, hb_error *err);
int heat_map_set_contact(heat_map *hm, int handle, double total_w_k, const double *weights,
                         hb_error *err);
/* The shares of the contact's total in each bin's weight under those weights (as
 * heat_map_set_contact's): s_b = w_b I_b / sum w I, I_b the pair integral of bin b's hat
 * function (the bins' overlaps are unequal on a mesh whose faces do not align with them), so
 * that the pair with weights w is the sum over b of s_b times the pair of weights e_b at 1
 * W/K: what a model with one term per bin needs to match it exactly. NULL or all-0 weights:
 * the uniform pair's shares. */
void heat_map_contact_bin_shares(const heat_map *hm, int handle, const double *weights,
                                 double *shares);
/* Area-weighted mean of a nodal field over a surface (corner mean per face), NaN for an
 * empty surface; *area_m2 (may be NULL) its area. */
double heat_map_surface_mean(const heat_map *hm, int surface, const double *field,
                             double *area_m2);
/* The same over the faces whose centroid lies above (upper != 0: z > 0, the loaded zone of
 * a vertically loaded bearing) or below the axle axis. */
double heat_map_surface_mean_half(const heat_map *hm, int surface, const double *field,
                                  int upper);
/* Area-weighted mean distance from the axle axis (x) of a surface, m. */
/* Adds to w (one entry per mesh node) scale times the weights of heat_map_surface_mean
 * (half as heat_map_surface_mean_half, -1: all): sum_i w_i T_i is the mean. -1 when the
 * (half) surface has no area. */
int heat_map_surface_weights(const heat_map *hm, int surface, int half, double scale, double *w);
double heat_map_surface_mean_radius(const heat_map *hm, int surface);
/* Zones of a surface, for a piecewise treatment of a nonlinear film (the reduced model's
 * radiation): n_az sectors of |azimuth| from the top (0..pi) times n_ax equal bands of x over
 * the range of the faces' centroids; a face's zone z = sector * n_ax + band, by its centroid.
 * area_m2[z] gets each zone's area (0: no face); with w (n_az n_ax vectors of one entry per
 * mesh node, zeroed by the caller) also each zone's mean weights, as heat_map_surface_weights.
 * -1 when the surface has no face. */
int heat_map_surface_zones(const heat_map *hm, int surface, int n_az, int n_ax, double **w,
                           double *area_m2);
/* Flux of every mapped load at each cell's face centres, averaged per cell over its mapped
 * faces (W/m^2; 0 for cells without one): for the VTU. flux_w_m2: num_cells values. */
int heat_map_cell_flux(const heat_map *hm, double *flux_w_m2, hb_error *err);

#endif
