/* dynamics: local bearing faults (issue 16, seed 004 eq. (7)) and their envelope spectra.
 *   1. geometry: H_0 = min(H, geometric penetration); for a small gap the exact circle
 *      formulas agree with the second-order L^2/8 (1/rho -+ 1/r) to 0.2 % (L = 1 mm), a
 *      shallow defect releases its depth; the checks name the field (a length above the
 *      roller diameter, a row the bearing lacks);
 *   2. contact: an outer-race defect (5 um deep) at the top under roller 0 (cage shift 0)
 *      takes H_0 off that roller's compression only: its load K (delta - H_0)^(10/9) (1e-9
 *      relative), the other rollers as the healthy bearing's; half a roller spacing on,
 *      nothing changes; an inner-race defect found by the shaft angle, a roller defect by
 *      its spin;
 *   3. model, 300 km/h, smooth track, L = 2 mm, H = 0.1 mm in box 0, row 0, 0.48 s output
 *      every step (the step refined to 10 per defect passage, dt_limit "bearing fault"):
 *      the vertical envelope spectrum (band DYN_VIB_BAND_LO_HZ..HI_HZ) has its peak at BPFO
 *      (outer) / BPFI and f_i +- f_s (inner) within 1 % of the model's kinematic frequency
 *      and of REFERENCE §1's, above THRESHOLD; the healthy bearing shows no line of either
 *      family above THRESHOLD (its BPFO line, the varying compliance of the rollers passing
 *      the load zone, is there but small: results/validation/vibration.md);
 *   4. the cache key (dyn_run_hash) holds every fault field, a healthy key none. */
#include <string.h>

#include "dynamics/dynamics.h"
#include "dyn_testutil.h"
#include "testutil.h"

#define THRESHOLD 2.0 /* m/s^2, vertical envelope-spectrum line */
#define DEG (HB_PI / 180.0)

static double rel(double a, double b) { return a / b - 1; }

static void test_geometry(void) {
  dyn_bearing_params p;
  dyn_bearing_params_default(&p);
  double rho = 0.5 * p.roller_diameter_m, am = 0.5 * (p.alpha_inner_rad + p.alpha_outer_rad);
  double ro = 0.5 * (p.pitch_diameter_m + p.roller_diameter_m * cos(am));
  double ri = 0.5 * (p.pitch_diameter_m - p.roller_diameter_m * cos(am));
  dyn_bearing_fault f = {DYN_FAULT_OUTER, 0, 1e-3, 1.0, 0};
  double L2 = f.length_m * f.length_m / 8;
  CHECK_NEAR(rel(dyn_bearing_fault_release(&p, &f, 0), L2 * (1 / rho - 1 / ro)), 0, 2e-3,
             "1. outer H_0 vs L^2/8 (1/rho - 1/r_o), rel");
  f.type = DYN_FAULT_INNER;
  CHECK_NEAR(rel(dyn_bearing_fault_release(&p, &f, 1), L2 * (1 / rho + 1 / ri)), 0, 2e-3,
             "1. inner H_0 vs L^2/8 (1/rho + 1/r_i), rel");
  f.type = DYN_FAULT_ROLLER;
  CHECK_NEAR(rel(dyn_bearing_fault_release(&p, &f, 0), L2 * (1 / rho - 1 / ro)), 0, 2e-3,
             "1. roller on outer race, rel");
  CHECK_NEAR(rel(dyn_bearing_fault_release(&p, &f, 1), L2 * (1 / rho + 1 / ri)), 0, 2e-3,
             "1. roller on inner race, rel");
  f.depth_m = 5e-6; /* shallower than the 10.5 um geometric penetration */
  CHECK_NEAR(dyn_bearing_fault_release(&p, &f, 1), 5e-6, 0, "1. shallow: H_0 = H");
  hb_error err;
  f.type = DYN_FAULT_OUTER, f.length_m = 2 * HB_PI * ro / p.rollers_per_row;
  CHECK(dyn_bearing_fault_check(&p, &f, &err) == HB_ERR_VALUE, "length at the spacing (> D_b)");
  printf("  %s\n", err.msg);
  CHECK(strstr(err.msg, "fault.length_m") != NULL, "names fault.length_m");
  f.length_m = 2e-3, f.row = 1, p.rows = 1;
  CHECK(dyn_bearing_fault_check(&p, &f, &err) == HB_ERR_VALUE, "row 1 of a single row");
  printf("  %s\n", err.msg);
}

static void test_contact(void) {
  dyn_bearing_params p;
  dyn_bearing_params_default(&p);
  int z = p.rollers_per_row;
  double disp[3] = {0, 0, 0.5 * cos(p.alpha0_rad) * p.clearance_m + 10e-6}, q0[42], q1[42], psi[21];
  dyn_bearing_load l0, l1;
  dyn_bearing_fault f = {DYN_FAULT_OUTER, 0, 2e-3, 5e-6, 0}; /* shallow: the roller stays loaded */
  double h = dyn_bearing_fault_release(&p, &f, 0);
  dyn_bearing_contact_cage(&p, 0, disp, q0, psi, &l0);
  dyn_bearing_contact_fault(&p, &f, 0, 0, disp, q1, psi, &l1);
  double delta = cos(p.alpha0_rad) * disp[2] - 0.5 * cos(p.alpha0_rad) * p.clearance_m;
  double want = delta > h ? p.stiffness * pow(delta - h, 10.0 / 9.0) : 0;
  printf("  roller 0: healthy %.1f N, in the defect %.1f N (H_0 %.2f um, delta %.2f um)\n",
         q0[0], q1[0], h * 1e6, delta * 1e6);
  CHECK_NEAR(q1[0], want, 1e-9 * q0[0], "2. outer: roller 0 load K (delta - H_0)^(10/9)");
  double other = 0;
  for (int i = 1; i < 2 * z; i++) other = fmax(other, fabs(q1[i] - q0[i]));
  CHECK_NEAR(other, 0, 0, "2. outer: every other roller as healthy");
  double half = HB_PI / z;
  dyn_bearing_contact_cage(&p, half, disp, q0, psi, &l0);
  dyn_bearing_contact_fault(&p, &f, half, 0, disp, q1, psi, &l1);
  CHECK_NEAR(l1.force[2] - l0.force[2], 0, 0, "2. outer: half a spacing on, no change");
  /* inner: the defect at angle -shaft is at the top when the shaft has turned by it */
  f.type = DYN_FAULT_INNER, f.angle_rad = -0.3;
  dyn_bearing_contact_fault(&p, &f, 0, 0.3, disp, q1, psi, &l1);
  dyn_bearing_contact_cage(&p, 0, disp, q0, psi, &l0);
  CHECK(q1[0] < q0[0] && fabs(q1[1] - q0[1]) == 0, "2. inner: roller 0 released (%g < %g N)",
        q1[0], q0[0]);
  dyn_bearing_contact_fault(&p, &f, 0, 0.3 + half, disp, q1, psi, &l1);
  CHECK(q1[0] == q0[0], "2. inner: turned on by half a spacing, roller 0 loaded");
  /* roller: spin angle (shaft - cage) r_i / rho = 0 at the start, defect outward */
  f.type = DYN_FAULT_ROLLER, f.angle_rad = 0;
  dyn_bearing_contact_fault(&p, &f, 0, 0, disp, q1, psi, &l1);
  CHECK(q1[0] < q0[0], "2. roller: outward defect releases roller 0");
  f.angle_rad = HB_PI / 2; /* sideways: no contact with either race */
  dyn_bearing_contact_fault(&p, &f, 0, 0, disp, q1, psi, &l1);
  CHECK(q1[0] == q0[0], "2. roller: defect sideways, roller 0 loaded");
}

/* ---- model runs ----------------------------------------------------------------------- */

typedef struct env_result {
  double df_hz, fs_hz;
  long nl;
  double *amp;
  dyn_model_info info;
} env_result;

static void run_envelope(dyn_fault_type type, env_result *r) {
  dyn_model_params p;
  dyn_model_params_default(&p);
  p.fault = (dyn_bearing_fault){type, 0, 2e-3, 0.1e-3, 0};
  p.fault_box = 0;
  dyn_model *m = NULL;
  hb_error err;
  dyn_series v = {0};
  CHECK_OK(dyn_model_create(&p, &m, &err), &err);
  dyn_model_opts o = {.speed_m_s = 300 / 3.6, .distance_m = 40, .run_in_m = 10,
                      .output_hz = 0, .output = dyn_series_add, .user = &v};
  CHECK_OK(dyn_model_run(m, &o, &err), &err);
  dyn_model_get_info(m, &r->info);
  dyn_model_destroy(&m);
  r->fs_hz = 1 / r->info.dt_s;
  r->nl = v.n / 2 + 1;
  r->df_hz = r->fs_hz / v.n;
  double *env = malloc((size_t)v.n * sizeof *env);
  r->amp = malloc((size_t)r->nl * sizeof *r->amp);
  CHECK_OK(dyn_envelope(v.a_m_s2, v.n, r->fs_hz, DYN_VIB_BAND_LO_HZ, DYN_VIB_BAND_HI_HZ, env, NULL,
                        &err), &err);
  CHECK_OK(dyn_amplitude_spectrum(env, v.n, r->amp, &err), &err);
  printf("  fault %d: %ld samples, dt %.4g s (%s), %.3f Hz lines, wall %.1f s\n", (int)type, v.n,
         r->info.dt_s, r->info.dt_limit, r->df_hz, r->info.wall_s);
  free(env);
  dyn_series_free(&v);
}

/* The line near f: found within 1 % of both frequencies, above THRESHOLD. */
static void check_line(const env_result *r, const char *name, double f_kin, double f_ref) {
  dyn_peak pk;
  int found = dyn_spectrum_peak_near(r->amp, r->nl, r->df_hz, f_kin, 0.01, &pk);
  printf("  %-8s model %.3f Hz, REFERENCE %.3f Hz: peak %.3f Hz, %.3f m/s^2\n", name, f_kin,
         f_ref, pk.f_hz, pk.amp);
  CHECK(found, "%s: a peak within 1 %%", name);
  char what[96];
  snprintf(what, sizeof what, "3. %s peak vs model kinematics, rel", name);
  CHECK_NEAR(rel(pk.f_hz, f_kin), 0, 0.01, what);
  snprintf(what, sizeof what, "3. %s peak vs REFERENCE §1, rel", name);
  CHECK_NEAR(rel(pk.f_hz, f_ref), 0, 0.01, what);
  CHECK(pk.amp > THRESHOLD, "%s amplitude %g > %g m/s^2", name, pk.amp, THRESHOLD);
}

/* The largest envelope line within 1 % of f (0 when none). */
static double line_amp(const env_result *r, double f) {
  dyn_peak pk;
  dyn_spectrum_peak_near(r->amp, r->nl, r->df_hz, f, 0.01, &pk);
  return pk.amp;
}

static void test_model(void) {
  dyn_model_params p;
  dyn_model_params_default(&p);
  double v = 300 / 3.6, omega = v / p.vehicle.wheel_radius_m;
  dyn_bearing_freqs ref, kin;
  dyn_bearing_frequencies(&p.bearing, v, p.vehicle.wheel_radius_m, &ref);
  dyn_bearing_fault_frequencies(&p.bearing, omega, &kin);
  env_result r;
  run_envelope(DYN_FAULT_OUTER, &r);
  CHECK(!strcmp(r.info.dt_limit, "bearing fault"), "3. dt limited by the fault (%s)",
        r.info.dt_limit);
  dyn_bearing_fault f = {DYN_FAULT_OUTER, 0, 2e-3, 0.1e-3, 0};
  CHECK(r.info.dt_s <= dyn_bearing_fault_passage_s(&p.bearing, &f, omega) / 10 * (1 + 1e-12),
        "3. 10 steps per passage");
  check_line(&r, "BPFO", kin.bpfo_hz, ref.bpfo_hz);
  check_line(&r, "2 BPFO", 2 * kin.bpfo_hz, 2 * ref.bpfo_hz);
  free(r.amp);
  run_envelope(DYN_FAULT_INNER, &r);
  check_line(&r, "BPFI", kin.bpfi_hz, ref.bpfi_hz);
  check_line(&r, "BPFI-fs", kin.bpfi_hz - kin.shaft_hz, ref.bpfi_hz - ref.shaft_hz);
  check_line(&r, "BPFI+fs", kin.bpfi_hz + kin.shaft_hz, ref.bpfi_hz + ref.shaft_hz);
  free(r.amp);
  run_envelope(DYN_FAULT_NONE, &r);
  double lines[6] = {kin.bpfo_hz, 2 * kin.bpfo_hz, kin.bpfi_hz, 2 * kin.bpfi_hz,
                     kin.bpfi_hz - kin.shaft_hz, kin.bpfi_hz + kin.shaft_hz}, worst = 0;
  for (int i = 0; i < 6; i++) {
    double a = line_amp(&r, lines[i]);
    printf("  healthy: line near %.2f Hz: %.4f m/s^2\n", lines[i], a);
    worst = fmax(worst, a);
  }
  CHECK(worst < THRESHOLD, "3. healthy: largest fault line %g < %g m/s^2", worst, THRESHOLD);
  printf("ok   3. healthy: largest fault line %.4f m/s^2 < threshold %.1f\n", worst, THRESHOLD);
  free(r.amp);
}

/* 4. the dynamics cache key: each fault field changes it; a healthy bearing's key ignores
 * the fault's fields (it is what it was before faults existed). */
static void test_hash(void) {
  dyn_model_params p;
  dyn_model_params_default(&p);
  dyn_run_opts o = {.speed_m_s = 300 / 3.6, .distance_m = 10, .run_in_m = 20, .output_hz = 5000};
  uint64_t h0 = dyn_run_hash(&p, &o);
  dyn_model_params q = p;
  q.fault.length_m = 2e-3, q.fault_box = 3;
  CHECK(dyn_run_hash(&q, &o) == h0, "4. healthy: the fault's fields are not in the key");
  p.fault = (dyn_bearing_fault){DYN_FAULT_OUTER, 0, 2e-3, 0.1e-3, 0};
  uint64_t hf = dyn_run_hash(&p, &o);
  CHECK(hf != h0, "4. a fault changes the key");
  int n = 0, changed = 0;
  q = p, q.fault.type = DYN_FAULT_INNER, n++, changed += dyn_run_hash(&q, &o) != hf;
  q = p, q.fault.row = 1, n++, changed += dyn_run_hash(&q, &o) != hf;
  q = p, q.fault_box = 2, n++, changed += dyn_run_hash(&q, &o) != hf;
  q = p, q.fault.length_m = 3e-3, n++, changed += dyn_run_hash(&q, &o) != hf;
  q = p, q.fault.depth_m = 0.2e-3, n++, changed += dyn_run_hash(&q, &o) != hf;
  q = p, q.fault.angle_rad = 0.1, n++, changed += dyn_run_hash(&q, &o) != hf;
  printf("  %d of %d fault perturbations change the key\n", changed, n);
  CHECK(changed == n, "4. every fault field changes the key (%d of %d)", changed, n);
}

int main(void) {
  test_hash();
  test_geometry();
  test_contact();
  test_model();
  return test_summary();
}
