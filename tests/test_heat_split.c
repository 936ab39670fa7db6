/* heat power split: the faces' powers sum to M omega (energy conservation) to 1e-12
 * relative, the seed 004 eq. (2) force ratios against hand values, the 1:1 splits of seed 003
 * eq. (17); circumferential weights: uniform loads give uniform weights, weights sum to 1, a
 * load zone gets more, the floor and limits of the rule. */
#include <math.h>
#include <string.h>

#include "heat/heat.h"
#include "testutil.h"

#define DEG (HB_PI / 180.0)

static double rel(double got, double want) { return fabs(got - want) / fabs(want); }

static double parts_sum(const heat_row_power *w) {
  return w->roller_w + w->inner_raceway_w + w->outer_raceway_w + w->roller_end_w + w->rib_w +
         w->seal_lip_w + w->seal_counterface_w;
}

static void test_faces(void) {
  heat_friction_params p;
  heat_row_geometry g;
  heat_friction_params_default(&p);
  heat_row_geometry_default(&g);
  p.seal_ks1 = 0.02; /* a contact seal, so that every face gets power: 0.02 150^2 + 10 */
  p.seal_ks2 = 10.0; /* = 460 N mm */
  double omega = 181.15942028985506;
  heat_moment_terms m;
  heat_row_power w;
  hb_error err;
  CHECK_OK(heat_row_moment(&p, &g, 36800.0, 2000.0, omega, 35e-6, &m, &err), &err);
  CHECK_NEAR(rel(m.m_seal_nm, 0.46), 0, 1e-12, "M_seal = K_S1 d_s^2 + K_S2");
  CHECK_OK(heat_row_power_split(&p, &g, &m, omega, 0.0, &w, &err), &err);
  CHECK_NEAR(rel(parts_sum(&w), m.m_nm * omega), 0, 1e-12, "parts sum to M omega");
  CHECK_NEAR(rel(w.total_w, m.m_nm * omega), 0, 1e-15, "total = M omega");
  /* on-apex rib a_f = 90 - 8.875 deg: python c_i = 1.0, c_f = 0.03926738492125661 */
  CHECK_NEAR(w.c_i, 1.0, 1e-12, "c_i = 1 on-apex (seed 004 eq. 2)");
  CHECK_NEAR(rel(w.c_f, 0.03926738492125661), 0, 1e-9, "c_f = sin(a_e - a_i)/sin(a_i + a_f)");
  CHECK_NEAR(rel(w.inner_raceway_w, w.outer_raceway_w), 0, 1e-12, "Q_i = Q_e: equal raceways");
  CHECK_NEAR(rel(w.roller_w, w.inner_raceway_w + w.outer_raceway_w), 0, 1e-12,
             "roller = rings (eq. 17, 1:1)");
  double p_sl = m.m_sl_nm * omega;
  CHECK_NEAR(rel(w.rib_w, 0.5 * 0.8 * p_sl), 0, 1e-12, "rib = half the flange share of M_sl");
  CHECK_NEAR(rel(w.roller_end_w, w.rib_w), 0, 1e-12, "roller end = rib");
  CHECK_NEAR(rel(w.seal_lip_w, 0.5 * 0.46 * omega), 0, 1e-12, "seal lip = half M_seal omega");
  CHECK_NEAR(rel(w.seal_counterface_w, w.seal_lip_w), 0, 1e-12, "seal counterface = lip");
  CHECK_NEAR(rel(w.inner_raceway_w + w.outer_raceway_w, 0.5 * (m.m_rr_nm * omega + 0.2 * p_sl)), 0,
             1e-12, "rings get half of M_rr + raceway sliding");
  /* a rib at 75 deg (not on-apex): python c_i = sin(85)/sin(82.75) = 1.0042235156320372 */
  g.alpha_rib_rad = 75.0 * DEG;
  CHECK_OK(heat_row_power_split(&p, &g, &m, omega, 0.0, &w, &err), &err);
  CHECK_NEAR(rel(w.c_i, 1.0042235156320372), 0, 1e-12, "c_i, a_f = 75 deg");
  CHECK_NEAR(rel(w.inner_raceway_w / w.outer_raceway_w, w.c_i), 0, 1e-12, "inner/outer = Q_i/Q_e");
  CHECK_NEAR(rel(parts_sum(&w), m.m_nm * omega), 0, 1e-12, "parts sum to M omega, a_f = 75");
  /* no flange share: all of M_sl on the raceways */
  p.flange_fraction = 0.0;
  CHECK_OK(heat_row_power_split(&p, &g, &m, omega, 0.0, &w, &err), &err);
  CHECK_NEAR(w.rib_w + w.roller_end_w, 0, 0, "flange_fraction 0: nothing on the rib");
  CHECK_NEAR(rel(parts_sum(&w), m.m_nm * omega), 0, 1e-12, "parts sum, flange_fraction 0");
  CHECK(heat_row_power_split(&p, &g, &m, -1.0, 0.0, &w, &err) < 0 && strstr(err.msg, "omega"),
        "negative omega rejected: %s", err.msg);
  /* bearing damping power joins the raceway contacts (split like them), the total grows by it */
  heat_row_power wd;
  CHECK_OK(heat_row_power_split(&p, &g, &m, omega, 0.0, &w, &err), &err);
  CHECK_OK(heat_row_power_split(&p, &g, &m, omega, 12.0, &wd, &err), &err);
  CHECK_NEAR(rel(wd.total_w, m.m_nm * omega + 12.0), 0, 1e-15, "total = M omega + damping");
  CHECK_NEAR(rel(parts_sum(&wd), wd.total_w), 0, 1e-12, "parts sum to the total with damping");
  CHECK_NEAR(rel(wd.roller_w + wd.inner_raceway_w + wd.outer_raceway_w -
                     (w.roller_w + w.inner_raceway_w + w.outer_raceway_w),
                 12.0),
             0, 1e-9, "the 12 W of damping go to the raceway contacts");
  CHECK_NEAR(wd.rib_w - w.rib_w, 0, 1e-12, "none of it on the rib");
  CHECK(heat_row_power_split(&p, &g, &m, omega, -1.0, &w, &err) < 0 && strstr(err.msg, "damping"),
        "negative damping power rejected: %s", err.msg);
}

static double sum36(const double *w) {
  double s = 0;
  for (int b = 0; b < HB_AZIMUTH_BINS; b++) s += w[b];
  return s;
}

/* A load zone on top (bin 0 = [0, 10) deg from the top; the journal is pressed down onto the
 * top rollers): Q(psi) = Q_max (1 - (1 - cos psi)/(2 eps))^(10/9), eps = 0.5 (Stribeck /
 * Harris line contact, zone +-90 deg), evaluated at the bin centres. */
static void load_zone(double *q) {
  for (int b = 0; b < HB_AZIMUTH_BINS; b++) {
    double psi = (10.0 * b + 5.0) * DEG, x = 1.0 - (1.0 - cos(psi)) / (2.0 * 0.5);
    q[b] = x > 0 ? 8000.0 * pow(x, 10.0 / 9.0) : 0.0;
  }
}

static void test_azimuth(void) {
  heat_friction_params p;
  heat_friction_params_default(&p);
  double q[HB_AZIMUTH_BINS], w[HB_AZIMUTH_BINS];
  hb_error err;
  for (int b = 0; b < HB_AZIMUTH_BINS; b++) q[b] = 3000.0;
  CHECK_OK(heat_azimuth_weights(&p, q, 0.3, 0.6, w, &err), &err);
  double dev = 0;
  for (int b = 0; b < HB_AZIMUTH_BINS; b++) dev = fmax(dev, fabs(w[b] - 1.0 / 36));
  CHECK_NEAR(dev, 0, 1e-15, "uniform loads: uniform weights");
  memset(q, 0, sizeof q);
  CHECK_OK(heat_azimuth_weights(&p, q, 0.3, 0.6, w, &err), &err);
  dev = 0;
  for (int b = 0; b < HB_AZIMUTH_BINS; b++) dev = fmax(dev, fabs(w[b] - 1.0 / 36));
  CHECK_NEAR(dev, 0, 0, "all loads zero: uniform weights");
  load_zone(q);
  double s = 0.0027, f = 0.68;
  CHECK_OK(heat_azimuth_weights(&p, q, s, f, w, &err), &err);
  CHECK_NEAR(sum36(w), 1.0, 1e-12, "load zone: weights sum to 1");
  CHECK(w[0] > 1.0 / 36 && w[0] > w[8] && w[8] > w[18],
        "load zone gets more (top %g, 85 deg %g, "
        "bottom %g)",
        w[0], w[8], w[18]);
  CHECK_NEAR(rel(w[18], (1 - s) * f / 36), 0, 1e-12, "unloaded bin: the load-free floor");
  CHECK_NEAR(rel(w[1], w[34]), 0, 1e-12, "symmetric zone, symmetric weights");
  /* limits of the rule: all sliding -> w ~ Q; all load-free rolling -> uniform */
  double sq = 0;
  for (int b = 0; b < HB_AZIMUTH_BINS; b++) sq += q[b];
  CHECK_OK(heat_azimuth_weights(&p, q, 1.0, 0.0, w, &err), &err);
  CHECK_NEAR(rel(w[3], q[3] / sq), 0, 1e-12, "sliding only: w = Q_b / sum Q");
  CHECK_OK(heat_azimuth_weights(&p, q, 0.0, 1.0, w, &err), &err);
  CHECK_NEAR(w[0], 1.0 / 36, 1e-15, "load-free only: uniform");
  q[5] = -1;
  CHECK(heat_azimuth_weights(&p, q, 0.3, 0.6, w, &err) < 0 && strstr(err.msg, "bin 5"),
        "negative bin load names the bin: %s", err.msg);
  CHECK(heat_azimuth_weights(&p, q, 1.5, 0.6, w, &err) < 0 && strstr(err.msg, "sliding_share"),
        "share > 1 rejected: %s", err.msg);
}

/* Shares for the REFERENCE §8 example (130 x 240, d_m 185, 36.8 kN, 1729.9 r/min, 35 mm^2/s):
 * python: M_rr = 7392.498472154603, M_sl = 101.09093980126724 N mm ->
 * s = 0.2 M_sl / (0.2 M_sl + M_rr) = 0.0027275...; Palmgren M0/(M0 + M1) = 0.682647108962604 */
static void test_shares(void) {
  heat_friction_params p;
  heat_row_geometry g;
  heat_friction_params_default(&p);
  heat_row_geometry_default(&g);
  g.outer_diameter_m = 0.240;
  g.pitch_diameter_m = 0.185;
  double omega = 181.15942028985506, s, f;
  heat_moment_terms m;
  hb_error err;
  CHECK_OK(heat_row_moment(&p, &g, 36800.0, 0.0, omega, 35e-6, &m, &err), &err);
  CHECK_OK(heat_azimuth_shares(&p, &g, &m, 36800.0, 0.0, omega, 35e-6, &s, &f, &err), &err);
  double s_hand = 0.2 * 101.09093980126724 / (0.2 * 101.09093980126724 + 7392.498472154603);
  CHECK_NEAR(rel(s, s_hand), 0, 1e-6, "sliding share of the raceway power");
  CHECK_NEAR(rel(f, 0.682647108962604), 0, 1e-6, "load-free share (Palmgren M0/M)");
}

int main(void) {
  test_faces();
  test_azimuth();
  test_shares();
  return test_summary();
}
