/* heat_split — where a row's friction power P = M omega goes (faces, and around the row).
 *
 * Faces. Roller equilibrium under the cup force Q_e, the cone force Q_i and the rib force
 * Q_f (seed 004 eq. (1), with the rib force's radial component taken with the sign that
 * makes the printed eq. (2) for Q_i come out):
 *   Q_i = Q_e sin(a_e + a_f) / sin(a_i + a_f) = c_i Q_e,
 *   Q_f = Q_e sin(a_e - a_i) / sin(a_i + a_f) = c_f Q_e.
 * Seed 004 prints sin(a_e - a_f) in Q_f: negative for any real rib angle (a_f ~ 80 deg), a
 * misprint; sin(a_e - a_i) is what the same equilibrium gives (Harris, Rolling Bearing
 * Analysis, tapered roller equilibrium). With the on-apex rib a_f = 90 - (a_i + a_e)/2 the
 * mesh's bearing has c_i = 1, c_f = 0.039.
 * The raceway power (M_rr plus the raceway share of M_sl) is split between the cone and cup
 * contacts in proportion to Q_i : Q_e, and each contact's power 1:1 between roller and ring
 * (seed 003 eq. (17)). flange_fraction of M_sl is the rib / roller-end sliding: the SKF model
 * lumps all sliding of a tapered roller bearing in G_sl = S1 d_m^0.82 (F_r + S2 Y F_a); the
 * catalogue's cylindrical roller bearings, whose radial load does not touch the flanges, have
 * a raceway-only radial sliding term S2 d_m F_r with S2 = 0.0015, i.e. 0.0015 x 180.5 =
 * 0.27 F_r against 0.019 x 180.5^0.82 = 1.34 F_r for the tapered row: about 80 % of a
 * tapered row's sliding is beyond raceway sliding, and in a tapered roller bearing that is
 * the rib / large-end contact (flange_fraction = 0.8, an estimate; friction.ini).
 *
 * Circumference. Per roller, the SKF rolling term scales as Q^0.31 (G_rr ~ F^0.31 with the
 * load distribution fixed), the sliding term as Q (G_sl ~ F). Part of the rolling friction
 * does not depend on load at all (viscous rolling/EHL loss of every roller, loaded or not):
 * the Palmgren model's M0 (seed 000 eq. (9)) against its M1 (eq. (10)) measures that share,
 * so f = M0/(M0 + M1) of the rolling power is spread evenly (the unloaded-zone floor) and the
 * rest follows Q_b^0.31; the sliding share follows Q_b.
 * Sources: docs/references.md. */
#include <math.h>
#include <string.h>

#include "heat/heat.h"

static double rib_angle(const heat_row_geometry *g) {
  if (g->alpha_rib_rad > 0) return g->alpha_rib_rad;
  return 0.5 * HB_PI - 0.5 * (g->alpha_inner_rad + g->alpha_outer_rad); /* on-apex */
}

int heat_row_power_split(const heat_friction_params *p, const heat_row_geometry *g,
                         const heat_moment_terms *m, double omega_rad_s, double damping_w,
                         heat_row_power *out, hb_error *err) {
  memset(out, 0, sizeof *out);
  HB_CALL(heat_friction_params_check(p, err));
  HB_CALL(heat_row_geometry_check(g, err));
  if (!(isfinite(omega_rad_s) && omega_rad_s >= 0))
    return hb_fail(err, HB_ERR_VALUE, "power split: omega = %g rad/s must be finite and >= 0",
                   omega_rad_s);
  if (!(isfinite(m->m_rr_nm) && isfinite(m->m_sl_nm) && isfinite(m->m_seal_nm) &&
        isfinite(m->m_drag_nm) && m->m_rr_nm >= 0 && m->m_sl_nm >= 0 && m->m_seal_nm >= 0 &&
        m->m_drag_nm >= 0))
    return hb_fail(err, HB_ERR_VALUE, "power split: moment terms must be finite and >= 0");
  if (!(isfinite(damping_w) && damping_w >= 0))
    return hb_fail(err, HB_ERR_VALUE, "power split: damping power %g W must be finite and >= 0",
                   damping_w);
  double a_f = rib_angle(g), den = sin(g->alpha_inner_rad + a_f);
  out->c_i = sin(g->alpha_outer_rad + a_f) / den;                /* seed 004 eq. (2) */
  out->c_f = sin(g->alpha_outer_rad - g->alpha_inner_rad) / den; /* (corrected, above) */
  double share_inner = out->c_i / (1.0 + out->c_i);
  double p_sl = m->m_sl_nm * omega_rad_s, p_fl = p->flange_fraction * p_sl;
  double p_race =
      m->m_rr_nm * omega_rad_s + (p_sl - p_fl) + m->m_drag_nm * omega_rad_s + damping_w;
  double p_inner = share_inner * p_race, p_outer = p_race - p_inner;
  out->inner_raceway_w = 0.5 * p_inner; /* seed 003 eq. (17): 1:1 per contact */
  out->outer_raceway_w = 0.5 * p_outer;
  out->roller_w = (p_inner - out->inner_raceway_w) + (p_outer - out->outer_raceway_w);
  out->rib_w = 0.5 * p_fl;
  out->roller_end_w = p_fl - out->rib_w;
  double p_seal = m->m_seal_nm * omega_rad_s;
  out->seal_lip_w = 0.5 * p_seal;
  out->seal_counterface_w = p_seal - out->seal_lip_w;
  out->damping_w = damping_w;
  out->total_w = m->m_nm * omega_rad_s + damping_w;
  return HB_OK;
}

static int check_share(double v, const char *name, hb_error *err) {
  if (isfinite(v) && v >= 0 && v <= 1) return HB_OK;
  return hb_fail(err, HB_ERR_VALUE, "azimuth weights: %s = %g must be in [0, 1]", name, v);
}

int heat_azimuth_weights(const heat_friction_params *p, const double q_bin_n[HB_AZIMUTH_BINS],
                         double sliding_share, double load_free_share, double w[HB_AZIMUTH_BINS],
                         hb_error *err) {
  HB_CALL(check_share(sliding_share, "sliding_share", err));
  HB_CALL(check_share(load_free_share, "load_free_share", err));
  if (!(isfinite(p->azimuth_exponent) && p->azimuth_exponent >= 0))
    return hb_fail(err, HB_ERR_VALUE, "azimuth weights: azimuth_exponent = %g must be >= 0",
                   p->azimuth_exponent);
  double sum_q = 0, sum_qe = 0;
  for (int b = 0; b < HB_AZIMUTH_BINS; b++) {
    if (!(isfinite(q_bin_n[b]) && q_bin_n[b] >= 0))
      return hb_fail(err, HB_ERR_VALUE, "azimuth weights: bin %d load %g N must be finite and >= 0",
                     b, q_bin_n[b]);
    sum_q += q_bin_n[b];
    sum_qe += q_bin_n[b] > 0 ? pow(q_bin_n[b], p->azimuth_exponent) : 0.0;
  }
  double uniform = 1.0 / HB_AZIMUTH_BINS;
  for (int b = 0; b < HB_AZIMUTH_BINS; b++) {
    if (!(sum_q > 0)) {
      w[b] = uniform;
      continue;
    }
    double qe = q_bin_n[b] > 0 ? pow(q_bin_n[b], p->azimuth_exponent) : 0.0;
    double rolling = load_free_share * uniform + (1.0 - load_free_share) * qe / sum_qe;
    w[b] = (1.0 - sliding_share) * rolling + sliding_share * q_bin_n[b] / sum_q;
  }
  return HB_OK;
}

int heat_azimuth_shares(const heat_friction_params *p, const heat_row_geometry *g,
                        const heat_moment_terms *m, double fr_mean_n, double fa_mean_n,
                        double omega_rad_s, double nu_m2_s, double *sliding_share,
                        double *load_free_share, hb_error *err) {
  heat_palmgren pg;
  HB_CALL(heat_palmgren_moment(p, g, fr_mean_n, fa_mean_n, omega_rad_s, nu_m2_s, &pg, err));
  double sl = (1.0 - p->flange_fraction) * m->m_sl_nm, race = sl + m->m_rr_nm;
  *sliding_share = race > 0 ? sl / race : 0.0;
  *load_free_share = pg.m_nm > 0 ? pg.m0_nm / pg.m_nm : 1.0;
  return HB_OK;
}
