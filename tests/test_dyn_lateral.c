/* dynamics/dyn_model, lateral and energy checks of the 3-D model: (3) energy conservation
 * with nothing dissipating; hunting stability at 300 km/h; the kinematic (Klingel)
 * wavelength of a wheelset on a soft suspension; the bearing axial forces balancing the
 * wheel–rail lateral forces under a steady lateral car load. Each check states its
 * tolerance. The track is irrelevant here, so the beam is kept short (margin 2 m, half a
 * mode per fastener bay) to keep the runs fast. */
#include <string.h>

#include "dynamics/dynamics.h"
#include "dyn_testutil.h"
#include "testutil.h"

#define NWS DYN_MODEL_NWHEELSET
#define MAX_SAMPLES 200000

typedef struct record {
  int n;
  double t[MAX_SAMPLES], y0[MAX_SAMPLES], e[MAX_SAMPLES];
  dyn_model_sample last;
  int finite;
} record;

static int on_sample(const dyn_model_sample *s, void *user) {
  record *r = user;
  if (r->n < MAX_SAMPLES) {
    r->t[r->n] = s->t_s, r->y0[r->n] = s->wheelset_y_m[0], r->e[r->n] = s->energy_j;
    r->n++;
  }
  r->finite &= isfinite(s->wheelset_y_m[0]) && isfinite(s->energy_j);
  r->last = *s;
  return 0;
}

static record rec;

static void run(const dyn_model_params *p, double v, double dist, double hz, int energy) {
  hb_error err;
  dyn_model *m = NULL;
  CHECK_OK(dyn_model_create(p, &m, &err), &err);
  memset(&rec, 0, sizeof rec);
  rec.finite = 1;
  dyn_model_opts o = {.speed_m_s = v,
                      .distance_m = dist,
                      .output_hz = hz,
                      .output = on_sample,
                      .user = &rec,
                      .log = stdout,
                      .want_energy = energy};
  CHECK_OK(dyn_model_run(m, &o, &err), &err);
  dyn_model_info info;
  dyn_model_get_info(m, &info);
  printf("  %ld steps, wall %.2f s for %.3f s simulated\n", info.steps, info.wall_s,
         info.steps * info.dt_s);
  dyn_model_destroy(&m);
}

static void short_track(dyn_model_params *p) {
  p->track.margin_m = 2;
  p->track.modes_per_spacing = 0.5;
}

/* 3. Energy. Dampers (suspension, yaw dampers, track, bearings) and creep off, no irregularity, no
 * defect; wheelset 0 starts 2 mm to the right of the static equilibrium. What is left that
 * is not conservative is the parametric excitation of moving loads: rollers orbiting change
 * the bearing stiffness, wheels moving over discrete fasteners change the track's; both
 * scale with the speed, so the car creeps at 0.1 mm/s (it gained 0.02 J/s at 10 mm/s, 100x
 * less at 0.1 mm/s). "Relative" is to the energy of the perturbation, E(0) - E_static with
 * E_static the energy of the same run without the offset (the total E is dominated by an
 * arbitrary gravity datum and means nothing). dt = 1e-5 s: at the automatic 2.8e-5 s
 * Zhai's scheme itself drifts by 1.6e-4 of the perturbation over 1 s. */

static void test_energy(void) {
  printf("-- 3. energy conserved without damping, creep and excitation, 1 s\n");
  dyn_model_params p;
  dyn_test_free_decay_params(&p);
  p.bearing.damping_n_s_m = 0;
  p.bearing.clearance_m = 0; /* with the mounted clearance (62 um) rollers enter and leave
                              * the load zone every step of the bounce, and the explicit
                              * scheme's error at those kinks is 2.8e-4 of the perturbation;
                              * the scheme itself is checked on the smooth zero-clearance law */
  double V = 1e-4;
  run(&p, V, V * 1.0, 2000, 1);
  double e_static = rec.e[0];
  p.wheelset_y0_m[0] = 2e-3;
  run(&p, V, V * 1.0, 2000, 1);
  double e0 = rec.e[0], dmax = 0;
  for (int i = 0; i < rec.n; i++) dmax = fmax(dmax, fabs(rec.e[i] - e0));
  printf("  E_static %.6f J, perturbation %.6f J, max |E - E(0)| %.3e J over %d samples\n",
         e_static, e0 - e_static, dmax, rec.n);
  CHECK(rec.finite && e0 - e_static > 1, "(3) finite, a perturbation of > 1 J");
  CHECK_NEAR(dmax / (e0 - e_static), 0, 1e-4, "(3) max |E - E(0)| / perturbation, tol 1e-4");
}

/* 3b. The bearing damping's work (seed 003 eq. (4)). The free decay of test 3 with the
 * bearing damping C_a = 2e5 N s/m per row as the one dissipative element: the mechanical
 * energy lost, E(0) - E(T), equals the work the damping did, summed over the eight boxes
 * and both rows (dyn_model_sample.row_damping_j), to 1 % of that work. The decay must be
 * substantial (more than 5 % of the perturbation) for the check to mean anything. */
static void test_damping_energy(void) {
  printf("-- 3b. free decay: energy lost = work of the bearing damping, 1 s\n");
  dyn_model_params p;
  dyn_test_free_decay_params(&p);
  double V = 1e-4;
  run(&p, V, V * 1.0, 2000, 1);
  double e_static = rec.e[0];
  p.wheelset_y0_m[0] = 2e-3;
  p.bearing.damping_n_s_m = 2e5;
  run(&p, V, V * 1.0, 2000, 1);
  double e0 = rec.e[0], e1 = rec.e[rec.n - 1], work = 0;
  for (int k = 0; k < DYN_MODEL_NBOX; k++)
    for (int r = 0; r < 2; r++) work += rec.last.row_damping_j[k][r];
  printf("  perturbation %.6f J, lost %.6f J, damping work %.6f J\n", e0 - e_static, e0 - e1, work);
  CHECK(rec.finite && work > 0.05 * (e0 - e_static), "(3b) the damping took > 5 %% (%.3g J)", work);
  CHECK_NEAR((e0 - e1) / work, 1, 0.01, "(3b) energy lost / damping work, tol 1 %");
}

static double max_abs(const double *x, int i0, int i1) {
  double m = 0;
  for (int i = i0; i < i1; i++) m = fmax(m, fabs(x[i]));
  return m;
}

/* Hunting: wheelset 0 starts 3 mm off centre at 300 km/h (default conicity 0.05, yaw
 * dampers); stable means the lateral motion decays: the largest |y| in the last of 3 s is
 * below that of the first second (measured: see the printout). */
static void test_hunting(void) {
  printf("-- hunting: 3 mm initial offset at 300 km/h decays\n");
  dyn_model_params p;
  dyn_model_params_default(&p);
  short_track(&p);
  p.wheelset_y0_m[0] = 3e-3;
  double V = 300 / 3.6;
  run(&p, V, 3 * V, 500, 0);
  int s = rec.n / 3;
  double a1 = max_abs(rec.y0, 0, s), a3 = max_abs(rec.y0, 2 * s, rec.n);
  printf("  max |y_0|: first second %.3f mm, last second %.3f mm\n", 1e3 * a1, 1e3 * a3);
  CHECK(rec.finite, "(hunt) finite");
  CHECK(a3 < 0.7 * a1, "(hunt) last-second amplitude < 0.7 x first-second amplitude");
}

/* Klingel: a wheelset on a soft primary (k_x = k_y = 1 kN/m: practically free in yaw and
 * lateral) at 10 m/s rolls with the kinematic wavelength 2 pi sqrt(r0 b0 / lambda) (no
 * spin moment matters at this creep stiffness). Wavelength from the mean spacing of the
 * zero crossings of y_0(x) over 3 wavelengths; tolerance 5 %. */
static void test_klingel(void) {
  printf("-- Klingel wavelength of a free wheelset, 10 m/s\n");
  dyn_model_params p;
  dyn_model_params_default(&p);
  short_track(&p);
  p.vehicle.primary_kx_n_m = p.vehicle.primary_ky_n_m = 1e3;
  p.wheelset_y0_m[0] = 2e-3;
  double V = 10, r0 = p.vehicle.wheel_radius_m, b0 = p.track.contact_half_distance_m;
  double want = 2 * HB_PI * sqrt(r0 * b0 / p.vehicle.conicity);
  run(&p, V, 3 * want, 1000, 0);
  double first = -1, last = -1;
  int nc = 0;
  for (int i = 1; i < rec.n; i++)
    if ((rec.y0[i - 1] < 0) != (rec.y0[i] < 0)) {
      double tc =
          rec.t[i - 1] + (rec.t[i] - rec.t[i - 1]) * rec.y0[i - 1] / (rec.y0[i - 1] - rec.y0[i]);
      if (first < 0) first = tc;
      last = tc, nc++;
    }
  double got = nc > 1 ? 2 * (last - first) / (nc - 1) * V : 0;
  printf("  %d zero crossings; wavelength %.3f m, Klingel %.3f m\n", nc, got, want);
  CHECK(nc >= 4, "(klingel) at least 4 zero crossings");
  CHECK_NEAR(got / want, 1, 0.05, "(klingel) wavelength / 2 pi sqrt(r0 b0 / lambda), tol 5 %");
}

/* Quasi-static lateral load: 20 kN on the car body at 1 m/s, 4 s (the car's lateral mode,
 * ~1 Hz and well damped, has settled). Each wheelset's lateral equilibrium: the rails'
 * lateral forces on its two wheels balance the two bearings' axial forces (on the journal,
 * + outboard: +y on the right, -y on the left), up to its inertia. Tolerance 1 % of the
 * wheel–rail lateral force carried by the wheelset. */
static void test_axial_balance(void) {
  printf("-- bearing axial force balances the wheel–rail lateral force, 20 kN on the car\n");
  dyn_model_params p;
  dyn_model_params_default(&p);
  short_track(&p);
  p.car_lateral_force_n = 20e3;
  run(&p, 1.0, 4.0, 100, 0);
  const dyn_model_sample *s = &rec.last;
  double total = 0;
  for (int j = 0; j < NWS; j++) {
    double wr = s->wheel_rail_lateral_n[2 * j] + s->wheel_rail_lateral_n[2 * j + 1];
    double ax_l = s->row_axial_n[2 * j][0] + s->row_axial_n[2 * j][1];
    double ax_r = s->row_axial_n[2 * j + 1][0] + s->row_axial_n[2 * j + 1][1];
    double brg = ax_r - ax_l; /* lateral force of both boxes on the journals, +y */
    total += wr;
    printf("  wheelset %d: wheel–rail lateral %.2f N, bearings %.2f N (left %.2f, right %.2f)\n", j,
           wr, brg, ax_l, ax_r);
    char what[96];
    snprintf(what, sizeof what, "(axial) wheelset %d (F_wr + F_brg) / F_wr, tol 1 %%", j);
    CHECK_NEAR((wr + brg) / wr, 0, 0.01, what);
  }
  /* the whole car is not yet at rest laterally after 4 s (roll/lateral modes): the sum is
   * only reported, with the car body's inertia force for scale */
  printf("  sum of wheel–rail lateral forces %.1f N, car load %.1f N, car body m a_y %.1f N\n",
         total, p.car_lateral_force_n, p.vehicle.car_mass_kg * s->car_accel_m_s2[0]);
}

int main(void) {
  test_energy();
  test_damping_energy();
  test_klingel();
  test_hunting();
  test_axial_balance();
  return test_summary();
}
