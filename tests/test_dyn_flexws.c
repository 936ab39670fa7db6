/* dynamics/dyn_flexws and its coupling in dyn_model (issue 16, flexible wheelset):
 * (1) uniform free–free Euler–Bernoulli beam, beta L = 4.7300, 7.8532;
 * (2) free–free beam with end masses and rotary inertia: the analytic frequency equation
 *     (root finding, GSL Brent) vs the FE, first two bending modes to 1 %;
 * (3) mass: the FE's rigid-body mass and inertia equal the sections' and discs' sums;
 * (4) static deflection: FE vs the analytic overhung beam (exact for cubic elements) and the
 *     Timoshenko simply supported beam (bending + shear), the Timoshenko modes' mesh
 *     convergence, and the modal superposition of the wheelset's modes vs its direct static
 *     FE solution;
 * (5) 0 modes is the rigid model bit for bit;
 * (6) static equilibrium with the flexible wheelset (creeping speed: wheel and bearing
 *     loads, modal coordinates at rest);
 * (7) energy conserved with the flexible wheelset, nothing dissipating;
 * (8) the dynamics cache key.
 * Each check states its tolerance. */
#include <gsl/gsl_errno.h>
#include <gsl/gsl_roots.h>
#include <string.h>

#include "dynamics/dynamics.h"
#include "dyn_testutil.h"
#include "testutil.h"

#define NWS DYN_MODEL_NWHEELSET

static const double E = 210e9, RHO = 7800, NU = 0.3;

/* A uniform solid beam [-L/2, L/2] of diameter d, end discs (m, J), points at the ends. */
static void uniform_beam(double L, double d, double m, double J, dyn_beam *b) {
  memset(b, 0, sizeof *b);
  b->n_sections = 1;
  b->sec[0] = (dyn_beam_section){-L / 2, L / 2, d, 0};
  if (m > 0 || J > 0) {
    b->n_discs = 2;
    b->disc[0] = (dyn_beam_disc){-L / 2, m, J};
    b->disc[1] = (dyn_beam_disc){L / 2, m, J};
  }
  b->n_points = 2;
  b->point_s_m[0] = -L / 2, b->point_s_m[1] = L / 2;
  b->young_pa = E, b->poisson = NU, b->density_kg_m3 = RHO;
  b->max_element_m = L / 100;
}

/* ---- analytic: free–free Euler–Bernoulli beam with end masses m and rotary inertias J.
 * w = a1 cosh bx + a2 sinh bx + a3 cos bx + a4 sin bx on [0, L], omega^2 = b^4 EI/(rho A);
 * natural conditions from Hamilton's principle: at x = 0, EI w'' = -omega^2 J w',
 * EI w''' = omega^2 m w; at x = L, EI w'' = omega^2 J w', EI w''' = -omega^2 m w. */
typedef struct tip_beam {
  double L, rhoA, m, J;
} tip_beam;

static double det4(double a[4][4]) {
  double d = 0;
  for (int c = 0; c < 4; c++) {
    double sub[3][3];
    for (int i = 1; i < 4; i++)
      for (int j = 0, k = 0; j < 4; j++)
        if (j != c) sub[i - 1][k++] = a[i][j];
    double m3 = sub[0][0] * (sub[1][1] * sub[2][2] - sub[1][2] * sub[2][1]) -
                sub[0][1] * (sub[1][0] * sub[2][2] - sub[1][2] * sub[2][0]) +
                sub[0][2] * (sub[1][0] * sub[2][1] - sub[1][1] * sub[2][0]);
    d += (c % 2 ? -1 : 1) * a[0][c] * m3;
  }
  return d;
}

/* Rows: the four conditions, each divided by b^2 or b^3; the result by cosh(bL)^2. */
static double tip_det(double b, void *par) {
  const tip_beam *t = par;
  double mu = pow(b, 4) * t->m / t->rhoA, jj = pow(b, 4) * t->J / t->rhoA, a[4][4];
  for (int e = 0; e < 2; e++) {
    double x = e ? t->L : 0, sg = e ? -1 : 1, bx = b * x;
    double ch = cosh(bx), sh = sinh(bx), c = cos(bx), s = sin(bx);
    double w[4] = {ch, sh, c, s}, w1[4] = {b * sh, b * ch, -b * s, b * c};
    double w2[4] = {b * b * ch, b * b * sh, -b * b * c, -b * b * s};
    double w3[4] = {b * b * b * sh, b * b * b * ch, b * b * b * s, -b * b * b * c};
    for (int k = 0; k < 4; k++) {
      a[2 * e][k] = (w2[k] + sg * jj * w1[k]) / (b * b);
      a[2 * e + 1][k] = (w3[k] - sg * mu * w[k]) / (b * b * b);
    }
  }
  double ch = cosh(b * t->L);
  return det4(a) / (ch * ch);
}

/* The first n roots b > 0 (scan, then Brent), as frequencies in Hz. */
static int tip_freqs(const tip_beam *t, double EI, int n, double *f_hz) {
  gsl_function F = {tip_det, (void *)t};
  gsl_root_fsolver *s = gsl_root_fsolver_alloc(gsl_root_fsolver_brent);
  double db = 0.01 / t->L, b0 = 0.2 / t->L, d0 = tip_det(b0, (void *)t);
  int k = 0;
  for (double b = b0 + db; k < n && b < 100 / t->L; b += db) {
    double d1 = tip_det(b, (void *)t);
    if (d0 * d1 < 0) {
      gsl_root_fsolver_set(s, &F, b - db, b);
      double r = b;
      for (int it = 0; it < 100; it++) {
        gsl_root_fsolver_iterate(s);
        r = gsl_root_fsolver_root(s);
        if (gsl_root_test_interval(gsl_root_fsolver_x_lower(s), gsl_root_fsolver_x_upper(s), 0,
                                   1e-13) == GSL_SUCCESS)
          break;
      }
      f_hz[k++] = r * r * sqrt(EI / t->rhoA) / (2 * HB_PI);
    }
    d0 = d1;
  }
  gsl_root_fsolver_free(s);
  return k;
}

static void test_uniform(void) {
  printf("-- 1. uniform free-free beam (Euler-Bernoulli), beta L = 4.7300, 7.8532\n");
  double L = 2.0, d = 0.18, A = HB_PI * d * d / 4, I = HB_PI * pow(d, 4) / 64;
  dyn_beam b;
  uniform_beam(L, d, 0, 0, &b);
  dyn_beam_modes m;
  hb_error err;
  CHECK_OK(dyn_beam_modes_solve(&b, 2, &m, &err), &err);
  double bl[2] = {4.730040745, 7.853204624};
  for (int i = 0; i < 2; i++) {
    double f = bl[i] * bl[i] / (L * L) * sqrt(E * I / (RHO * A)) / (2 * HB_PI);
    char what[80];
    snprintf(what, sizeof what, "(1) mode %d f_FE / f_exact - 1 (%.2f Hz), tol 1e-4", i + 1, f);
    CHECK_NEAR(m.freq_hz[i] / f - 1, 0, 1e-4, what);
  }
  printf("  rigid-body modes dropped at %.2e, %.2e Hz\n", m.rigid_hz[0], m.rigid_hz[1]);
  CHECK(m.rigid_hz[1] < 1e-3 * m.freq_hz[0], "(1) rigid-body modes near 0 Hz");
}

static void test_tip_masses(void) {
  printf("-- 2. free-free beam with end masses and rotary inertia vs the analytic equation\n");
  double L = 2.0, d = 0.18, A = HB_PI * d * d / 4, I = HB_PI * pow(d, 4) / 64;
  double mt = 350, Jt = 20;
  tip_beam t = {L, RHO * A, mt, Jt}, t0 = {L, RHO * A, 0, 0};
  double fa[2], f0[2];
  int na = tip_freqs(&t, E * I, 2, fa), n0 = tip_freqs(&t0, E * I, 2, f0);
  CHECK(na == 2 && n0 == 2, "(2) two analytic roots found");
  printf("  analytic, no end masses: %.3f, %.3f Hz (beta L = %.4f, %.4f)\n", f0[0], f0[1],
         sqrt(f0[0] * 2 * HB_PI / sqrt(E * I / (RHO * A))) * L,
         sqrt(f0[1] * 2 * HB_PI / sqrt(E * I / (RHO * A))) * L);
  CHECK_NEAR(sqrt(f0[0] * 2 * HB_PI / sqrt(E * I / (RHO * A))) * L, 4.7300, 1e-4,
             "(2) analytic equation, no masses: beta_1 L");
  CHECK_NEAR(sqrt(f0[1] * 2 * HB_PI / sqrt(E * I / (RHO * A))) * L, 7.8532, 1e-4,
             "(2) analytic equation, no masses: beta_2 L");
  dyn_beam b;
  uniform_beam(L, d, mt, Jt, &b);
  dyn_beam_modes m;
  hb_error err;
  CHECK_OK(dyn_beam_modes_solve(&b, 2, &m, &err), &err);
  for (int i = 0; i < 2; i++) {
    char what[96];
    printf("  mode %d: FE %.4f Hz, analytic %.4f Hz\n", i + 1, m.freq_hz[i], fa[i]);
    snprintf(what, sizeof what, "(2) bending mode %d, f_FE / f_analytic - 1, tol 1 %%", i + 1);
    CHECK_NEAR(m.freq_hz[i] / fa[i] - 1, 0, 0.01, what);
  }
}

static void wheelset_beam(int shear, dyn_beam *b, dyn_flexws_params *f) {
  dyn_model_params p;
  dyn_model_params_default(&p);
  *f = p.flexws;
  hb_error err;
  CHECK_OK(dyn_flexws_beam(f, p.track.contact_half_distance_m, p.vehicle.half_primary_span_m, shear,
                           b, &err),
           &err);
}

static void test_mass(void) {
  printf("-- 3. mass and inertia of the wheelset FE model\n");
  dyn_beam b;
  dyn_flexws_params f;
  wheelset_beam(1, &b, &f);
  double m = 0, J = 0;
  for (int i = 0; i < b.n_sections; i++) {
    const dyn_beam_section *c = &b.sec[i];
    double ro = c->outer_d_m / 2, ri = c->inner_d_m / 2, A = HB_PI * (ro * ro - ri * ri);
    double I = HB_PI / 4 * (pow(ro, 4) - pow(ri, 4)), l = c->s1_m - c->s0_m;
    m += RHO * A * l;
    J += RHO * A * (pow(c->s1_m, 3) - pow(c->s0_m, 3)) / 3 + RHO * I * l;
  }
  for (int i = 0; i < b.n_discs; i++)
    m += b.disc[i].mass_kg,
        J += b.disc[i].mass_kg * b.disc[i].s_m * b.disc[i].s_m + b.disc[i].inertia_kg_m2;
  dyn_beam_modes md;
  hb_error err;
  CHECK_OK(dyn_beam_modes_solve(&b, 4, &md, &err), &err);
  printf("  mass %.3f kg (sum %.3f), inertia about the centre %.3f kg m^2 (sum %.3f), %d nodes\n",
         md.mass_kg, m, md.inertia_kg_m2, J, md.n_nodes);
  for (int sh = 1; sh >= 0; sh--) { /* the mode table (results/validation/vibration.md §2) */
    dyn_beam bb;
    wheelset_beam(sh, &bb, &f);
    dyn_beam_modes mm;
    CHECK_OK(dyn_beam_modes_solve(&bb, DYN_FLEXWS_MAX_MODES, &mm, &err), &err);
    printf(
        "  %s modes (Hz); w at the left / right contact, left / right journal "
        "(1/sqrt(kg)); slope at the left contact (1/(m sqrt(kg))):\n",
        sh ? "Timoshenko" : "Euler-Bernoulli");
    for (int i = 0; i < mm.n_modes; i++)
      printf("   %2d %9.2f  %+.4f %+.4f  %+.4f %+.4f  %+.4f  %s\n", i + 1, mm.freq_hz[i],
             mm.w[0][i], mm.w[1][i], mm.w[2][i], mm.w[3][i], mm.slope[0][i],
             mm.w[0][i] * mm.w[1][i] > 0 ? "symmetric" : "antisymmetric");
  }
  CHECK_NEAR(md.mass_kg / m - 1, 0, 1e-12, "(3) FE mass / sections + discs - 1, tol 1e-12");
  CHECK_NEAR(md.inertia_kg_m2 / J - 1, 0, 1e-12, "(3) FE inertia / sum - 1, tol 1e-12");
}

static void test_static(void) {
  printf("-- 4. static deflection: analytic overhung beam; modal superposition\n");
  /* uniform EB beam pinned at +-c, forces F at the tips +-j: w_tip = F a^3/(3EI) +
   * F a^2 c/EI, w_centre = -F a (2c)^2/(8EI), a = j - c */
  double L = 2.2, d = 0.18, c = 0.75, jh = 1.0, F = 1e5, a = jh - c;
  double EI = E * HB_PI * pow(d, 4) / 64;
  dyn_beam b;
  uniform_beam(L, d, 0, 0, &b);
  b.n_points = 5;
  double pts[5] = {-c, c, -jh, jh, 0};
  memcpy(b.point_s_m, pts, sizeof pts);
  double fn[5] = {0, 0, F, F, 0}, w[5];
  hb_error err;
  CHECK_OK(dyn_beam_static(&b, fn, w, &err), &err);
  double tip = F * pow(a, 3) / (3 * EI) + F * a * a * c / EI, mid = -F * a * 4 * c * c / (8 * EI);
  printf("  tip %.6e m (analytic %.6e), centre %.6e m (analytic %.6e)\n", w[3], tip, w[4], mid);
  CHECK_NEAR(w[3] / tip - 1, 0, 1e-9, "(4) FE tip deflection / analytic - 1, tol 1e-9");
  CHECK_NEAR(w[4] / mid - 1, 0, 1e-9, "(4) FE centre deflection / analytic - 1, tol 1e-9");

  /* Timoshenko: simply supported hollow beam, central load: w = F L^3/(48 EI) + F L/(4 kappa G A)
   * (the element is exact for nodal loads), Cowper's kappa for m = d_i/d_o */
  double Ls = 1.5, dov = 0.18, di = 0.06, mm = di / dov;
  double As = HB_PI / 4 * (dov * dov - di * di), Is = HB_PI / 64 * (pow(dov, 4) - pow(di, 4));
  double kap = 6 * (1 + NU) * pow(1 + mm * mm, 2) /
               ((7 + 6 * NU) * pow(1 + mm * mm, 2) + (20 + 12 * NU) * mm * mm);
  double Gs = E / (2 * (1 + NU));
  uniform_beam(Ls, dov, 0, 0, &b);
  b.sec[0].inner_d_m = di;
  b.shear = b.rotary = 1;
  b.n_points = 3;
  b.point_s_m[0] = -Ls / 2, b.point_s_m[1] = Ls / 2, b.point_s_m[2] = 0;
  double f3[3] = {0, 0, F}, w3[3];
  CHECK_OK(dyn_beam_static(&b, f3, w3, &err), &err);
  double wb = F * pow(Ls, 3) / (48 * E * Is), ws = F * Ls / (4 * kap * Gs * As);
  printf("  Timoshenko, simply supported, central load: %.6e m (bending %.6e + shear %.6e)\n",
         w3[2], wb, ws);
  CHECK_NEAR(w3[2] / (wb + ws) - 1, 0, 1e-9,
             "(4) Timoshenko static deflection / analytic - 1, tol 1e-9");
  /* the mass matrix paired with the shear stiffness converges: halving the elements moves
   * the wheelset's first six frequencies by < 0.1 % */
  {
    dyn_flexws_params fq;
    dyn_beam bq;
    dyn_beam_modes m1, m2;
    wheelset_beam(1, &bq, &fq);
    CHECK_OK(dyn_beam_modes_solve(&bq, 6, &m1, &err), &err);
    bq.max_element_m /= 2;
    CHECK_OK(dyn_beam_modes_solve(&bq, 6, &m2, &err), &err);
    double dmax = 0;
    for (int i = 0; i < 6; i++) dmax = fmax(dmax, fabs(m1.freq_hz[i] / m2.freq_hz[i] - 1));
    printf(
        "  wheelset, elements 20 -> 10 mm: largest change of modes 1-6 %.2e (mode 6 %.3f -> %.3f "
        "Hz)\n",
        dmax, m1.freq_hz[5], m2.freq_hz[5]);
    CHECK_NEAR(dmax, 0, 1e-3, "(4) Timoshenko mesh convergence, modes 1-6, tol 0.1 %");
  }

  /* the wheelset (Timoshenko) under its static loads, 4-point: journals down F, contacts
   * up F (self-equilibrated), from its modes vs directly */
  dyn_flexws_params fp;
  wheelset_beam(1, &b, &fp);
  double load[4] = {-F, -F, F, F}, wd[4];
  CHECK_OK(dyn_beam_static(&b, load, wd, &err), &err);
  int nm[3] = {4, DYN_FLEXWS_MAX_MODES, DYN_BEAM_MAX_MODES};
  for (int r = 0; r < 3; r++) {
    dyn_beam_modes m;
    CHECK_OK(dyn_beam_modes_solve(&b, nm[r], &m, &err), &err);
    double u[4] = {0};
    for (int i = 0; i < m.n_modes; i++) {
      double q = 0, w2 = pow(2 * HB_PI * m.freq_hz[i], 2);
      for (int p = 0; p < 4; p++) q += m.w[p][i] * load[p] / w2;
      for (int p = 0; p < 4; p++) u[p] += m.w[p][i] * q;
    }
    /* relative to the line through the contacts (points 0, 1; symmetric load) */
    double rel = u[3] - 0.5 * (u[0] + u[1]);
    printf("  %2d modes: journal deflection %.6e m, direct FE %.6e m (%.3f %%)\n", m.n_modes, rel,
           wd[3], 100 * (rel / wd[3] - 1));
    if (nm[r] == DYN_FLEXWS_MAX_MODES)
      CHECK_NEAR(rel / wd[3] - 1, 0, 0.01,
                 "(4) journal deflection, modal (12 modes) / direct - 1, tol 1 %");
  }
}

/* ---- the coupled model ----------------------------------------------------------------- */

#define MAX_SAMPLES 120000
typedef struct record {
  int n, finite;
  double e[MAX_SAMPLES], p0[MAX_SAMPLES], a0[MAX_SAMPLES];
  dyn_model_sample first, last;
  double psi_last[DYN_MODEL_NBOX][400], q_last[DYN_MODEL_NBOX][800];
  int nq;
} record;

static record rec;
static dyn_model_sample *seq; /* every sample of the last run (test 5) */
static int seq_n, seq_cap;

static int on_sample(const dyn_model_sample *s, void *user) {
  record *r = user;
  if (r->n == 0) r->first = *s;
  if (r->n < MAX_SAMPLES) {
    r->e[r->n] = s->energy_j, r->p0[r->n] = s->wheel_rail_n[0], r->a0[r->n] = s->box_accel_m_s2[0];
  }
  r->n++;
  r->finite &=
      isfinite(s->wheel_rail_n[0]) && isfinite(s->energy_j) && isfinite(s->box_accel_m_s2[0]);
  r->last = *s;
  if (seq && seq_n < seq_cap) {
    seq[seq_n] = *s;
    for (int k = 0; k < DYN_MODEL_NBOX; k++) seq[seq_n].roller_n[k] = seq[seq_n].psi_rad[k] = NULL;
    seq_n++;
  }
  return 0;
}

static void run(const dyn_model_params *p, double v, double dist, double hz, int energy,
                dyn_model_info *info) {
  hb_error err;
  dyn_model *m = NULL;
  CHECK_OK(dyn_model_create(p, &m, &err), &err);
  memset(&rec, 0, sizeof rec);
  rec.finite = 1;
  seq_n = 0;
  dyn_model_opts o = {.speed_m_s = v,
                      .distance_m = dist,
                      .output_hz = hz,
                      .output = on_sample,
                      .user = &rec,
                      .log = stdout,
                      .want_energy = energy};
  CHECK_OK(dyn_model_run(m, &o, &err), &err);
  dyn_model_get_info(m, info);
  printf("  %ld steps of %.3g s (%s), wall %.2f s\n", info->steps, info->dt_s, info->dt_limit,
         info->wall_s);
  dyn_model_destroy(&m);
}

/* 5. Modes off: the flexible wheelset's parameters do not reach the model (bit for bit). */
static void test_modes_off(void) {
  printf(
      "-- 5. 0 modes: identical to the rigid model, bit for bit (300 km/h, polygon, "
      "irregularity)\n");
  dyn_model_params p;
  dyn_model_params_default(&p);
  p.use_irregularity = 1;
  p.use_defects = 1;
  p.wheel[0].num_polygons = 1;
  p.wheel[0].polygons[0] = (dyn_polygon){20, 3e-5, 0};
  p.track.margin_m = 2;
  seq_cap = 4000;
  dyn_model_sample *a = calloc((size_t)seq_cap, sizeof *a), *b = calloc((size_t)seq_cap, sizeof *b);
  dyn_model_info info;
  seq = a;
  run(&p, 300 / 3.6, 1.0, 0, 0, &info);
  int na = seq_n;
  p.flexws.young_pa *= 0.5, p.flexws.wheel_mass_kg *= 2, p.flexws.damping_ratio = 0.2;
  seq = b;
  run(&p, 300 / 3.6, 1.0, 0, 0, &info);
  seq = NULL;
  CHECK(na == seq_n && na > 100, "(5) same sample count (%d, %d)", na, seq_n);
  CHECK(memcmp(a, b, (size_t)na * sizeof *a) == 0, "(5) every sample bit for bit");
  printf("  %d samples compared bytewise\n", na);
  free(a), free(b);
}

/* 6. Static equilibrium with the flexible wheelset, creeping speed, no excitation. */
static void test_static_flex(void) {
  printf("-- 6. static equilibrium with flexible wheelsets (12 modes per plane), 1 m/s\n");
  dyn_model_params p;
  dyn_model_params_default(&p);
  dyn_model_info info;
  run(&p, 1.0, 0.05, 2000, 0, &info); /* rigid, for the drift's scale */
  double dp_rigid = 0;
  for (int i = 0; i < rec.n && i < MAX_SAMPLES; i++)
    dp_rigid = fmax(dp_rigid, fabs(rec.p0[i] - rec.first.wheel_rail_n[0]));
  p.wheelset_modes = DYN_FLEXWS_MAX_MODES;
  run(&p, 1.0, 0.05, 2000, 0, &info);
  double sum = 0, w = 8 * dyn_static_wheel_load_n(&p.vehicle) /* the car's weight */, dp = 0, da = 0, fb = 0;
  for (int k = 0; k < DYN_MODEL_NWHEEL; k++) sum += rec.last.wheel_rail_n[k];
  for (int i = 0; i < rec.n && i < MAX_SAMPLES; i++)
    dp = fmax(dp, fabs(rec.p0[i] - rec.first.wheel_rail_n[0])), da = fmax(da, fabs(rec.a0[i]));
  const dyn_vehicle_params *v = &p.vehicle;
  double fr = (0.25 * v->car_mass_kg + 0.5 * v->bogie_mass_kg) * v->gravity_m_s2 / 2 +
              v->axle_box_mass_kg * v->gravity_m_s2;
  for (int k = 0; k < DYN_MODEL_NBOX; k++)
    fb = fmax(fb, fabs(rec.last.bearing_force_n[k] / fr - 1));
  printf(
      "  sum P %.3f N, weight %.3f N; wheel 0 P drift %.3e N (rigid %.3e N); max |a_box| "
      "%.3e m/s^2; modes %.1f .. %.1f Hz\n",
      sum, w, dp, dp_rigid, da, info.wheelset_mode_hz[0],
      info.wheelset_mode_hz[info.wheelset_modes - 1]);
  CHECK(info.wheelset_modes == DYN_FLEXWS_MAX_MODES, "(6) the model used the modes");
  CHECK_NEAR(sum / w, 1.0, 1e-3, "(6) sum P / car weight, tol 0.1 %");
  CHECK_NEAR(fb, 0, 1e-3, "(6) max |bearing force / static - 1| over the boxes, tol 0.1 %");
  /* the rigid model's own drift at creeping speed is 7e-3 P (fasteners passing, creep) */
  CHECK_NEAR(dp / rec.first.wheel_rail_n[0], 0, 1e-3,
             "(6) wheel 0: max |P - P(0)| / P(0) at rest, tol 1e-3");
}

/* 7. Energy: test_dyn_lateral's test 3 (dampers, creep, excitation off; zero clearance;
 * dt 1e-5 s; wheelset 0 starts 2 mm off centre) with flexible wheelsets, modal damping 0. */
static void test_energy_flex(void) {
  printf("-- 7. energy conserved with flexible wheelsets, nothing dissipating, 1 s\n");
  dyn_model_params p;
  dyn_test_free_decay_params(&p);
  p.bearing.damping_n_s_m = 0;
  p.bearing.clearance_m = 0;
  p.wheelset_modes = 6;
  p.flexws.damping_ratio = 0;
  double V = 1e-4;
  dyn_model_info info;
  run(&p, V, V * 1.0, 2000, 1, &info);
  double e_static = rec.e[0];
  p.wheelset_y0_m[0] = 2e-3;
  run(&p, V, V * 1.0, 2000, 1, &info);
  double e0 = rec.e[0], dmax = 0;
  for (int i = 0; i < rec.n && i < MAX_SAMPLES; i++) dmax = fmax(dmax, fabs(rec.e[i] - e0));
  printf("  E_static %.6f J, perturbation %.6f J, max |E - E(0)| %.3e J over %d samples\n",
         e_static, e0 - e_static, dmax, rec.n);
  CHECK(rec.finite && e0 - e_static > 1, "(7) finite, a perturbation of > 1 J");
  CHECK_NEAR(dmax / (e0 - e_static), 0, 1e-4, "(7) max |E - E(0)| / perturbation, tol 1e-4");
}

/* 8. The dynamics cache key: a rigid wheelset's is what it was (the flexible-wheelset
 * parameters do not enter), a flexible one's changes with the mode count and every parameter. */
static void test_cache_key(void) {
  printf("-- 8. cache key\n");
  dyn_model_params p;
  dyn_model_params_default(&p);
  dyn_run_opts o = {.speed_m_s = 300 / 3.6, .distance_m = 10, .run_in_m = 1, .output_hz = 1000};
  uint64_t rigid = dyn_run_hash(&p, &o);
  p.flexws.damping_ratio = 0.3;
  CHECK(dyn_run_hash(&p, &o) == rigid, "(8) rigid: the flexible parameters do not enter the key");
  p.wheelset_modes = 6;
  uint64_t f6 = dyn_run_hash(&p, &o);
  p.wheelset_modes = 7;
  uint64_t f7 = dyn_run_hash(&p, &o);
  p.flexws.damping_ratio = 0.02;
  uint64_t fz = dyn_run_hash(&p, &o);
  p.flexws.journal_length_m += 1e-3;
  uint64_t fj = dyn_run_hash(&p, &o);
  CHECK(f6 != rigid && f7 != f6 && fz != f7 && fj != fz,
        "(8) flexible: the key changes with the modes, the damping ratio and the geometry");
}

int main(void) {
  test_cache_key();
  test_uniform();
  test_tip_masses();
  test_mass();
  test_static();
  test_modes_off();
  test_static_flex();
  test_energy_flex();
  return test_summary();
}
