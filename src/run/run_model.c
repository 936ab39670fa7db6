/* run_model — the FE loads of a coupled run: friction power onto the bearing's faces
 * (heat_map), films of seed 003 eqs. (20)-(25) from the faces to the cavity's grease/air
 * node and from the exterior to the ambient air, radiation to the surroundings, and the
 * boundaries the case file does not model (the axle's continuation into the wheel, the
 * axle bore, the box interior's air). Surface names are the ABB generator's (README.md,
 * "ABB mesh"): rows _i (inside, dynamics row 0) and _o (outside, row 1).
 * Sources: docs/references.md. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "run/run_impl.h"

static const char *const ROW_SUFFIX[RUN_ROWS] = {"i", "o"};
static const char *const SINK_NAME[NSINK] = {"roller",     "raceway_inner", "raceway_outer",
                                            "roller_end", "rib",           "seal_lip",
                                            "seal"};

static int need_surface(const mesh *m, const char *name, hb_error *err) {
  int s = mesh_find_surface(m, name);
  if (s < 0)
    return hb_fail(err, HB_ERR_VALUE,
                   "run: the mesh has no surface '%s' (the coupled run needs the ABB "
                   "generator's surfaces: README.md, \"ABB mesh\")",
                   name);
  return s;
}

static int optional_film(fem_problem *p, const mesh *m, const char *name, double t_k, int *load,
                         hb_error *err) {
  int s = mesh_find_surface(m, name);
  *load = -1;
  if (s < 0) return HB_OK;
  HB_CALL(fem_add_film(p, s, 0, t_k, NULL, NULL, err));
  *load = fem_num_loads(p) - 1;
  return HB_OK;
}

static int cavity_role(const char *part) {
  if (!strncmp(part, "inner_ring", 10)) return ROLE_INNER;
  if (!strncmp(part, "rollers", 7)) return ROLE_ROLLER;
  if (!strncmp(part, "cage", 4)) return ROLE_CAGE;
  if (!strncmp(part, "seal", 4)) return ROLE_SEAL;
  return ROLE_OUTER; /* outer ring, axle box: stationary walls */
}

/* Films from every cavity_* surface to the cavity node, interior_* to the box-air node. */
static int add_node_films(run_case *rc, fem_problem *p, const mesh *m, hb_error *err) {
  run_model *md = &rc->model;
  for (int s = 0; s < mesh_num_surfaces(m); s++) {
    const char *name = mesh_surface_name(m, s);
    int cav = !strncmp(name, "cavity_", 7), in = !strncmp(name, "interior_", 9);
    if (!cav && !in) continue;
    if ((cav ? md->n_cav : md->n_int) == RUN_MAX_FILMS)
      return hb_fail(err, HB_ERR_VALUE, "run: more than %d %s surfaces", RUN_MAX_FILMS,
                     cav ? "cavity_*" : "interior_*");
    double h = cav ? 0 : rc->heat.h_interior_w_m2k;
    HB_CALL(fem_add_film_to_node(p, s, h, cav ? md->cav_node : md->int_node, err));
    int load = fem_num_loads(p) - 1;
    if (cav) {
      md->cav_load[md->n_cav] = load;
      md->cav_surface[md->n_cav] = s;
      md->cav_role[md->n_cav++] = cavity_role(name + 7);
    } else {
      md->int_surface[md->n_int] = s;
      md->int_load[md->n_int++] = load;
    }
  }
  if (md->n_cav == 0) return need_surface(m, "cavity_outer_ring", err);
  return HB_OK;
}

static int add_flux_loads(run_case *rc, hb_error *err) {
  run_model *md = &rc->model;
  const mesh *m = case_mesh(rc->thermal);
  char name[128];
  for (int r = 0; r < RUN_ROWS; r++)
    for (int k = 0; k < NSINK; k++) {
      snprintf(name, sizeof name, "%s_%s", SINK_NAME[k], ROW_SUFFIX[r]);
      md->flux[r][k] = -1;
      if (mesh_find_surface(m, name) < 0 && (k == SINK_SEAL_LIP || k == SINK_SEAL_FACE))
        continue; /* a bearing without seals: its seal moment is reported, not applied */
      HB_CALL(need_surface(m, name, err));
      HB_CALL(heat_map_add_flux(md->map, name, &md->flux[r][k], err));
    }
  for (int r = 0; r < RUN_ROWS; r++) {
    static const char *const contact[3] = {"raceway_inner", "raceway_outer", "roller"};
    for (int k = 0; k < 3; k++) {
      snprintf(name, sizeof name, "%s_%s", contact[k], ROW_SUFFIX[r]);
      md->contact_surf[r][k] = mesh_find_surface(m, name);
    }
    snprintf(name, sizeof name, "cavity_inner_ring_%s", ROW_SUFFIX[r]);
    md->surf_inner[r] = mesh_find_surface(m, name);
  }
  md->surf_outer = mesh_find_surface(m, "cavity_outer_ring");
  return HB_OK;
}

/* Volume mean over the cells of the named parts (each cell's volume shared by its 8 corners). */
static int build_node_mean(const mesh *m, const char *const *parts, int nparts,
                           run_node_mean *nm, hb_error *err) {
  hb_int nn = mesh_num_nodes(m), nc = mesh_num_cells(m);
  double *acc = hb_calloc((size_t)nn, sizeof *acc, err), total = 0;
  if (!acc) return HB_ERR_MEM;
  int ids[8];
  for (int i = 0; i < nparts; i++) ids[i] = mesh_find_part(m, parts[i]);
  const hb_int *cells = mesh_cells(m);
  const int *cp = mesh_cell_parts(m);
  for (hb_int c = 0; c < nc; c++) {
    int in = 0;
    for (int i = 0; i < nparts; i++) in |= ids[i] >= 0 && cp[c] == ids[i];
    if (!in) continue;
    double v = mesh_cell_volume(m, c);
    for (int a = 0; a < 8; a++) acc[cells[8 * c + a]] += v / 8;
    total += v;
  }
  hb_int n = 0;
  for (hb_int i = 0; i < nn; i++) n += acc[i] > 0;
  nm->node = hb_calloc((size_t)(n ? n : 1), sizeof *nm->node, err);
  nm->w = hb_calloc((size_t)(n ? n : 1), sizeof *nm->w, err);
  if (!nm->node || !nm->w) {
    free(acc);
    return HB_ERR_MEM;
  }
  nm->n = 0;
  for (hb_int i = 0; i < nn; i++)
    if (acc[i] > 0) nm->node[nm->n] = i, nm->w[nm->n++] = acc[i] / total;
  free(acc);
  if (nm->n == 0)
    return hb_fail(err, HB_ERR_VALUE, "run: the mesh has none of the parts %s, %s, %s, %s "
                   "(viscosity_at = bearing_mean needs them)", parts[0], parts[1], parts[2],
                   parts[3]);
  return HB_OK;
}

static double node_mean(const run_node_mean *nm, const double *t) {
  double s = 0;
  for (hb_int i = 0; i < nm->n; i++) s += nm->w[i] * t[nm->node[i]];
  return s;
}

/* The field (kind = contact) pair between surfaces named a and b (either order), or -1. */
static int find_field_pair(const fem_problem *p, const mesh *m, const char *a, const char *b) {
  int sa = mesh_find_surface(m, a), sb = mesh_find_surface(m, b);
  for (int i = 0; sa >= 0 && sb >= 0 && i < fem_num_pairs(p); i++) {
    fem_pair_stats st;
    if (fem_get_pair_stats(p, i, &st, NULL) < 0 || isnan(fem_pair_field_integral(p, i, NULL, NULL)))
      continue;
    if ((st.surface_a == sa && st.surface_b == sb) || (st.surface_a == sb && st.surface_b == sa))
      return i;
  }
  return -1;
}

/* Contact pairs of each row: roller on cone and cup raceways, roller end on the rib. */
static int build_contacts(run_case *rc, hb_error *err) {
  run_model *md = &rc->model;
  const mesh *m = case_mesh(rc->thermal);
  fem_problem *p = case_problem(rc->thermal);
  static const char *const a_of[NCONTACT] = {"roller", "roller", "roller_end"};
  static const char *const b_of[NCONTACT] = {"raceway_inner", "raceway_outer", "rib"};
  for (int r = 0; r < RUN_ROWS; r++)
    for (int c = 0; c < NCONTACT; c++) {
      char a[64], b[64];
      snprintf(a, sizeof a, "%s_%s", a_of[c], ROW_SUFFIX[r]);
      snprintf(b, sizeof b, "%s_%s", b_of[c], ROW_SUFFIX[r]);
      int pair = find_field_pair(p, m, a, b);
      md->contact[r][c] = -1;
      md->contact_pair[r][c] = pair;
      if (pair >= 0) HB_CALL(heat_map_add_contact(md->map, pair, &md->contact[r][c], err));
    }
  run_model_contact_geometry(rc);
  return HB_OK;
}

void run_model_contact_geometry(run_case *rc) {
  const dyn_bearing_params *bp = &rc->dyn.model.bearing;
  heat_row_contact_geometry(&rc->contact, bp->roller_diameter_m, bp->roller_length_m,
                            bp->pitch_diameter_m, bp->alpha_inner_rad, bp->alpha_outer_rad,
                            &rc->model.contact_geo);
}

static int build_bearing_means(run_case *rc, hb_error *err) {
  const mesh *m = case_mesh(rc->thermal);
  for (int r = 0; r < RUN_ROWS; r++) {
    char ring[64], rollers[64], cage[64];
    snprintf(ring, sizeof ring, "inner_ring_%s", ROW_SUFFIX[r]);
    snprintf(rollers, sizeof rollers, "rollers_%s", ROW_SUFFIX[r]);
    snprintf(cage, sizeof cage, "cage_%s", ROW_SUFFIX[r]);
    const char *parts[4] = {ring, rollers, cage, "outer_ring"};
    HB_CALL(build_node_mean(m, parts, 4, &rc->model.bearing_mean[r], err));
  }
  return HB_OK;
}

int run_model_build(run_case *rc, hb_error *err) {
  run_model *md = &rc->model;
  fem_problem *p = case_problem(rc->thermal);
  const mesh *m = case_mesh(rc->thermal);
  double ta = rc->heat.ambient_k;
  memset(md, 0, sizeof *md);
  md->ext_film = md->ext_rad = md->axle_film = md->cut_film = md->bore_film = -1;
  HB_CALL(heat_map_create(p, m, &md->map, err));
  HB_CALL(add_flux_loads(rc, err));
  HB_CALL(md->surf_ext = need_surface(m, "axlebox_exterior", err));
  HB_CALL(fem_add_film(p, md->surf_ext, 0, ta, NULL, NULL, err));
  md->ext_film = fem_num_loads(p) - 1;
  if (rc->heat.emissivity_exterior > 0) {
    HB_CALL(fem_add_radiation(p, md->surf_ext, rc->heat.emissivity_exterior, ta, err));
    md->ext_rad = fem_num_loads(p) - 1;
  }
  HB_CALL(optional_film(p, m, "axle_exposed", ta, &md->axle_film, err));
  HB_CALL(optional_film(p, m, "axle_cut", ta, &md->cut_film, err));
  HB_CALL(optional_film(p, m, "axle_bore", ta, &md->bore_film, err));
  HB_CALL(fem_add_lumped_node(p, "cavity", rc->heat.cavity_capacity_j_k,
                                      &md->cav_node, err));
  HB_CALL(fem_add_lumped_node(p, "box_interior", rc->heat.interior_capacity_j_k,
                                      &md->int_node, err));
  HB_CALL(add_node_films(rc, p, m, err));
  md->box_radius_m = heat_map_surface_mean_radius(md->map, md->surf_ext);
  md->axle_surf = mesh_find_surface(m, "axle_exposed");
  md->axle_radius_m = md->axle_surf >= 0 ? heat_map_surface_mean_radius(md->map, md->axle_surf) : 0;
  md->surf_cut = mesh_find_surface(m, "axle_cut");
  md->cut_area_m2 = md->surf_cut >= 0 ? mesh_surface_area(m, md->surf_cut) : 0;
  md->cut_flux = -1;
  if (md->surf_cut >= 0) HB_CALL(heat_map_add_flux(md->map, "axle_cut", &md->cut_flux, err));
  HB_CALL(build_bearing_means(rc, err)); /* viscosity_at = bearing_mean, the band */
  HB_CALL(build_contacts(rc, err));
  rc->model_built = 1;
  return HB_OK;
}

void run_model_free(run_model *m) {
  heat_map_destroy(&m->map);
  for (int r = 0; r < RUN_ROWS; r++) {
    free(m->bearing_mean[r].node), free(m->bearing_mean[r].w);
    m->bearing_mean[r].node = NULL, m->bearing_mean[r].w = NULL, m->bearing_mean[r].n = 0;
  }
}

double run_model_surface_mean(const run_case *rc, int s, const double *temp_k) {
  return heat_map_surface_mean(rc->model.map, s, temp_k, NULL);
}

double run_model_contact_temp(const run_case *rc, int r, const double *t) {
  double sum = 0, area = 0;
  for (int k = 0; k < 3; k++) {
    int s = rc->model.contact_surf[r][k];
    if (s < 0) continue;
    double a, mean = heat_map_surface_mean(rc->model.map, s, t, &a);
    sum += mean * a, area += a;
  }
  return sum / area;
}

/* Conductance of row r's contacts from the roller loads per azimuth bin (heat_contact.c):
 * per bin the cone and cup contacts of a roller there (Q_i = c_i Q_e) and its end on the rib
 * (Q_f = c_f Q_e); the roller set's total is Z times the bin mean (every roller passes every
 * azimuth), spread over the pair by azimuth where the face stands still (the cup) and
 * uniformly on the rotating cone and rib, as the friction power ([heat] distribution). */
/* Bilinear in the table (pattern k), clamped at its edges. */
static double table_g(const run_contact_table *t, double v, double tk, int r, int c, int k) {
  double x = v < t->vmin_m_s ? fmax(v, 0) / t->vmin_m_s : 1 + log(v / t->vmin_m_s) / t->log_ratio;
  double y = (tk - t->t0_k) / t->dt_k;
  x = x < 0 ? 0 : (x > RUN_CT_NV - 1 ? RUN_CT_NV - 1 : x);
  y = y < 0 ? 0 : (y > RUN_CT_NT - 1 ? RUN_CT_NT - 1 : y);
  int i = x >= RUN_CT_NV - 1 ? RUN_CT_NV - 2 : (int)x, j = y >= RUN_CT_NT - 1 ? RUN_CT_NT - 2 : (int)y;
  double a = x - i, b = y - j;
  return (1 - a) * (1 - b) * t->g[i][j][r][c][k] + a * (1 - b) * t->g[i + 1][j][r][c][k] +
         (1 - a) * b * t->g[i][j + 1][r][c][k] + a * b * t->g[i + 1][j + 1][r][c][k];
}

static void uniform_mix(double s[RUN_GPAT]) {
  s[0] = 1;
  for (int k = 1; k < RUN_GPAT; k++) s[k] = 0;
}

int run_contact_by_load(const run_case *rc, int c) {
  return c == CONTACT_OUTER ? rc->heat.distribution != RUN_DIST_UNIFORM
                            : rc->heat.distribution == RUN_DIST_AZIMUTH_ALL;
}

static int update_contacts(run_case *rc, int r, double omega, double t_contact_k,
                           run_row_result *out, run_coeffs *co, hb_error *err) {
  run_model *md = &rc->model;
  if (rc->ctab) {
    double v = omega * rc->dyn.model.vehicle.wheel_radius_m;
    for (int c = 0; c < NCONTACT; c++) {
      double g[RUN_GPAT], total = 0;
      for (int k = 0; k < RUN_GPAT; k++)
        total += g[k] = md->contact[r][c] >= 0 ? table_g(rc->ctab, v, t_contact_k, r, c, k) : 0;
      co->g_w_k[r][c] = out->g_contact_w_k[c] = total;
      co->g_by_load[r][c] = 0;
      uniform_mix(co->g_mix[r][c]);
      for (int k = 0; total > 0 && k < RUN_GPAT; k++) co->g_mix[r][c][k] = g[k] / total;
    }
    out->film_peak_m = out->g_peak_w_k = 0;
    return HB_OK;
  }
  const heat_row_contact_geometry_t *g = &md->contact_geo;
  const dyn_bearing_params *bp = &rc->dyn.model.bearing;
  heat_fluid oil;
  HB_CALL(heat_lubricant_props(&rc->lube, t_contact_k, &oil, err));
  double u = g->rolling_speed_per_omega_m * omega;
  double a_m = 0.5 * (bp->alpha_inner_rad + bp->alpha_outer_rad);
  double v_rib = (omega - dyn_bearing_cage_speed(bp, omega)) * g->rib_radius_m,
         v_end = heat_roller_spin(omega, bp->pitch_diameter_m, bp->roller_diameter_m, a_m) *
                 g->rib_offset_m;
  double (*gb)[HB_AZIMUTH_BINS] = co->g_bins[r];
  double sum[NCONTACT] = {0, 0, 0}, qmax = 0;
  const double *q = rc->rows[r].bins;
  for (int b = 0; b < HB_AZIMUTH_BINS; b++) {
    heat_contact_result ci, co_, cf;
    heat_line_contact(rc->contact_model, out->power.c_i * q[b], g->length_m, g->radius_inner_m, u,
                      &oil, &ci);
    heat_line_contact(rc->contact_model, q[b], g->length_m, g->radius_outer_m, u, &oil, &co_);
    heat_point_contact(rc->contact_model, out->power.c_f * q[b], g->rib_rx_m, g->rib_ry_m, v_rib,
                       v_end, &oil, &cf);
    gb[CONTACT_INNER][b] = ci.g_w_k, gb[CONTACT_OUTER][b] = co_.g_w_k, gb[CONTACT_RIB][b] = cf.g_w_k;
    for (int c = 0; c < NCONTACT; c++) sum[c] += gb[c][b];
    if (q[b] > qmax) qmax = q[b], out->film_peak_m = ci.film_m, out->g_peak_w_k = ci.g_w_k;
  }
  for (int c = 0; c < NCONTACT; c++) {
    out->g_contact_w_k[c] = md->contact[r][c] >= 0
                                ? bp->rollers_per_row * sum[c] / HB_AZIMUTH_BINS : 0;
    co->g_w_k[r][c] = out->g_contact_w_k[c];
    co->g_by_load[r][c] = run_contact_by_load(rc, c) && rc->have_bins;
    uniform_mix(co->g_mix[r][c]);
    if (run_contact_by_load(rc, c) && md->contact[r][c] >= 0) /* by bin, uniform when unloaded */
      heat_map_contact_bin_shares(md->map, md->contact[r][c],
                                  co->g_by_load[r][c] && sum[c] > 0 ? gb[c] : NULL,
                                  co->g_mix[r][c]);
  }
  return HB_OK;
}

/* Temperature of row r where the SKF viscosity is taken at reference `at`. */
static double viscosity_temp(heat_viscosity_ref at, int r, const run_model_temps *t) {
  switch (at) {
  case HEAT_NU_OUTER_RING: return t->race_outer_k[r];
  case HEAT_NU_BEARING_MEAN: return t->bearing_mean_k[r];
  default: return t->contact_k[r];
  }
}

/* The band's moment of row r (run.h): the smallest (LOW) or largest (HIGH) over the axial
 * rules induced / seed003 and the three viscosity references, with the band's constants. */
static int band_moment(run_case *rc, int r, double omega, const run_model_temps *t,
                       run_row_result *out, hb_error *err) {
  static const heat_axial_rule rules[2] = {HEAT_AXIAL_INDUCED, HEAT_AXIAL_SEED003};
  static const heat_viscosity_ref refs[3] = {HEAT_NU_OUTER_RING, HEAT_NU_BEARING_MEAN,
                                             HEAT_NU_CONTACT};
  int high = rc->band == RUN_BAND_HIGH, have = 0;
  for (int k = 0; k < 2; k++)
    for (int v = 0; v < 3; v++) {
      heat_friction_params q;
      heat_friction_band_params(&rc->friction, high, rules[k], &q);
      double tv = viscosity_temp(refs[v], r, t);
      double nu = heat_walther_nu(&rc->walther, tv);
      heat_moment_terms m;
      HB_CALL(heat_row_moment_from_loads(&q, &rc->geometry, &rc->rows[r].band[high][k], omega,
                                         nu, &m, err));
      if (have && (high ? m.m_nm <= out->moment.m_nm : m.m_nm >= out->moment.m_nm)) continue;
      out->moment = m, out->viscosity_temp_k = tv, out->viscosity_m2_s = nu, have = 1;
    }
  return HB_OK;
}

/* One row: viscosity, SKF moment, split (with the bearing damping's power), azimuth weights;
 * sets its fluxes. */
static int update_row(run_case *rc, int r, double omega, const run_model_temps *t,
                      run_row_result *out, run_coeffs *co, hb_error *err) {
  run_model *md = &rc->model;
  out->contact_temp_k = t->contact_k[r];
  const heat_row_loads *ld = &rc->rows[r].loads;
  out->fr_mean_n = ld->fr_mean_n, out->fa_mean_n = ld->fa_mean_n, out->fr_rms_n = ld->fr_rms_n;
  if (rc->band == RUN_BAND_NOMINAL) {
    out->viscosity_temp_k = viscosity_temp(rc->friction.viscosity_at, r, t);
    out->viscosity_m2_s = heat_walther_nu(&rc->walther, out->viscosity_temp_k);
    HB_CALL(heat_row_moment_from_loads(&rc->friction, &rc->geometry, ld, omega,
                                       out->viscosity_m2_s, &out->moment, err));
  } else {
    HB_CALL(band_moment(rc, r, omega, t, out, err));
  }
  double damping_w = omega > 0 ? rc->rows[r].damping_w : 0;
  HB_CALL(heat_row_power_split(&rc->friction, &rc->geometry, &out->moment, omega, damping_w,
                               &out->power, err));
  const double *w = NULL;
  if (rc->heat.distribution != RUN_DIST_UNIFORM && rc->have_bins) {
    double s, f;
    HB_CALL(heat_azimuth_shares(&rc->friction, &rc->geometry, &out->moment, ld->fr_mean_n,
                                ld->fa_mean_n, omega, out->viscosity_m2_s, &s, &f, err));
    HB_CALL(heat_azimuth_weights(&rc->friction, rc->rows[r].bins, s, f, out->weights, err));
    w = out->weights;
    co->az_mix[r][0] = (1 - s) * f, co->az_mix[r][1] = (1 - s) * (1 - f), co->az_mix[r][2] = s;
  } else {
    for (int b = 0; b < HB_AZIMUTH_BINS; b++) out->weights[b] = 1.0 / HB_AZIMUTH_BINS;
    co->az_mix[r][0] = 1, co->az_mix[r][1] = co->az_mix[r][2] = 0;
  }
  const heat_row_power *pw = &out->power;
  double watts[NSINK] = {pw->roller_w,   pw->inner_raceway_w, pw->outer_raceway_w,
                         pw->roller_end_w, pw->rib_w,        pw->seal_lip_w,
                         pw->seal_counterface_w};
  for (int k = 0; k < NSINK; k++) {
    co->flux_w[r][k] = md->flux[r][k] < 0 ? 0 : watts[k];
    co->flux_by_load[r][k] = w && (k == SINK_RACE_OUT ? rc->heat.distribution != RUN_DIST_UNIFORM
                                                      : rc->heat.distribution == RUN_DIST_AZIMUTH_ALL &&
                                                            k <= SINK_RIB);
  }
  memcpy(co->weights[r], out->weights, sizeof co->weights[r]);
  return update_contacts(rc, r, omega, out->contact_temp_k, out, co, err);
}

/* Cavity films (seed 003 eqs. (20), (23), (24)) in the base oil at the cavity node's T. */
static int cavity_films(run_case *rc, double omega, const run_model_temps *t, run_films *f,
                        run_coeffs *co, hb_error *err) {
  run_model *md = &rc->model;
  const dyn_bearing_params *b = &rc->dyn.model.bearing;
  double t_cav = t->cavity_k;
  heat_fluid oil;
  HB_CALL(heat_lubricant_props(&rc->lube, t_cav, &oil, err));
  double r_in = 0.5 * (b->pitch_diameter_m - b->roller_diameter_m),
         r_out = 0.5 * (b->pitch_diameter_m + b->roller_diameter_m);
  double t_in = 0.5 * (t->inner_cavity_k[0] + t->inner_cavity_k[1]), t_out = t->outer_cavity_k;
  double w_cage = dyn_bearing_cage_speed(b, omega),
         w_roll = heat_roller_spin(omega, b->pitch_diameter_m, b->roller_diameter_m,
                                   b->alpha0_rad);
  f->inner_ring_h_w_m2k = heat_film_inner_ring(&rc->films, &oil, omega, r_in, t_in - t_cav);
  f->roller_h_w_m2k = heat_film_roller(&rc->films, &oil, w_roll, b->roller_diameter_m);
  f->cage_h_w_m2k = heat_film_inner_ring(&rc->films, &oil, w_cage, 0.5 * b->pitch_diameter_m,
                                         t_in - t_cav);
  f->outer_ring_h_w_m2k = heat_film_outer_ring(&rc->films, &oil, r_out, t_out - t_cav);
  f->seal_h_w_m2k = heat_film_outer_ring(&rc->films, &oil, 0.5 * rc->geometry.seal_diameter_m,
                                         t_out - t_cav);
  double h_role[NROLE] = {f->inner_ring_h_w_m2k, f->roller_h_w_m2k, f->cage_h_w_m2k,
                          f->outer_ring_h_w_m2k, f->seal_h_w_m2k};
  for (int k = 0; k < NROLE; k++) {
    if (!isfinite(h_role[k]) || h_role[k] < 0)
      return hb_fail(err, HB_ERR_NUMERIC, "run: cavity film coefficient %g W/m2K", h_role[k]);
    co->h_role[k] = h_role[k];
  }
  for (int i = 0; i < md->n_cav; i++) co->h_cav[i] = h_role[md->cav_role[i]];
  return HB_OK;
}

/* Outside, in air at the film temperature (heat.h): the box exterior as a bluff body in
 * cross-flow with natural convection as its floor, radiation to the ambient; the exposed axle
 * as a rotating shaft; the cut as the wheelset beyond it; the fixed bore film. */
static int outside_films(run_case *rc, double speed, double ta, const run_model_temps *t,
                         run_films *f, run_coeffs *co, hb_error *err) {
  run_model *md = &rc->model;
  double omega = speed / rc->dyn.model.vehicle.wheel_radius_m;
  heat_fluid air;
  HB_CALL(heat_air_props(&rc->air, 0.5 * (t->ext_k + ta), &air, err));
  f->exterior_h_w_m2k = heat_film_exterior(&rc->films, &air, speed, md->box_radius_m, t->ext_k - ta);
  co->h_ext = f->exterior_h_w_m2k;
  co->h_axle = co->h_cut = 0;
  if (md->axle_film >= 0) {
    HB_CALL(heat_air_props(&rc->air, 0.5 * (t->axle_k + ta), &air, err));
    f->axle_exposed_h_w_m2k =
        heat_film_shaft(&rc->films, &air, speed, omega, md->axle_radius_m, t->axle_k - ta);
    co->h_axle = f->axle_exposed_h_w_m2k;
  }
  if (md->cut_film >= 0) {
    HB_CALL(heat_air_props(&rc->air, 0.5 * (t->cut_k + ta), &air, err));
    heat_axle_continuation_eval(&rc->films, &rc->wheelset, &air, speed, omega, t->cut_k - ta,
                                &f->continuation);
    f->axle_cut_h_w_m2k = f->continuation.g_cut_w_k / md->cut_area_m2;
    co->h_cut = f->axle_cut_h_w_m2k;
  }
  co->h_bore = rc->heat.h_axle_bore_w_m2k;
  return HB_OK;
}

/* A motor car's gearbox (heat_gearbox_eval), in steady runs only (rc->quasi_steady): the
 * model gives the housing and oil no heat capacity, and in a transient that quasi-steady node
 * would cool to the air the moment the train stops and draw heat out of the axle, where the
 * real gearbox (some 250 kJ/K of steel and oil) stays hot for hours. Its loss is (1/eta - 1)
 * of the power the wheelset's traction torque delivers at this speed (the dynamics' torque);
 * the share that reaches this box's cut through the axle is the near one on the gear side
 * (bearing 1), the far one on the other. The other box's cut is taken at this one's
 * temperature (heat.h). */
static int gearbox_heat(run_case *rc, double speed, double ta, const run_model_temps *t,
                        run_steady_result *res, run_coeffs *co, hb_error *err) {
  const dyn_model_params *dp = &rc->dyn.model;
  co->cut_flux_w = 0;
  res->gearbox_on = dp->use_drive && dp->use_traction && rc->heat.gearbox &&
                    rc->model.cut_flux >= 0 && rc->quasi_steady;
  res->gear_side = rc->heat.box % 2 == dp->drive.gear_side;
  memset(&res->gearbox, 0, sizeof res->gearbox);
  if (!res->gearbox_on) return HB_OK;
  const dyn_drive_params *d = &dp->drive;
  double p_w = fabs(dyn_drive_wheelset_power_w(d, speed, dp->vehicle.gravity_m_s2));
  double loss = (1 / d->gear_efficiency - 1) * p_w;
  HB_CALL(heat_gearbox_eval(&rc->gearbox, &rc->films, &rc->wheelset, &rc->air, loss, speed, ta,
                            t->cut_k, res->films.continuation.h_body_w_m2k, &res->gearbox,
                            err));
  co->cut_flux_w = res->gear_side ? res->gearbox.q_near_w : res->gearbox.q_far_w;
  return HB_OK;
}

/* Box interior: natural convection plus radiation across the enclosure, each surface to the
 * interior node's temperature, linearised symmetrically: h_r = eps sigma (T_s^2 + T_n^2)
 * (T_s + T_n) at the surface's mean and the node's temperature (seed 003 eq. (26)). */
static void interior_films(run_case *rc, const run_model_temps *t, run_coeffs *co) {
  run_model *md = &rc->model;
  for (int i = 0; i < md->n_int; i++)
    co->h_int[i] = rc->heat.h_interior_w_m2k +
                   (rc->heat.emissivity_interior > 0
                        ? heat_radiation_h(rc->heat.emissivity_interior, t->int_surf_k[i],
                                           t->interior_k)
                        : 0);
}

static double mean_or(const run_case *rc, int s, const double *t, double def) {
  return s >= 0 ? run_model_surface_mean(rc, s, t) : def;
}

void run_model_measure(const run_case *rc, const double *t, run_model_temps *mt) {
  const run_model *md = &rc->model;
  const fem_problem *p = case_problem(rc->thermal);
  mt->cavity_k = fem_lumped_temp(p, t, md->cav_node);
  mt->interior_k = fem_lumped_temp(p, t, md->int_node);
  for (int r = 0; r < RUN_ROWS; r++) {
    mt->contact_k[r] = run_model_contact_temp(rc, r, t);
    mt->race_outer_k[r] = mean_or(rc, md->contact_surf[r][1], t, mt->contact_k[r]);
    mt->bearing_mean_k[r] = node_mean(&md->bearing_mean[r], t);
    mt->inner_cavity_k[r] = mean_or(rc, md->surf_inner[r], t, mt->cavity_k);
  }
  mt->outer_cavity_k = mean_or(rc, md->surf_outer, t, mt->cavity_k);
  mt->ext_k = run_model_surface_mean(rc, md->surf_ext, t);
  mt->axle_k = mean_or(rc, md->axle_surf, t, mt->ext_k);
  mt->cut_k = mean_or(rc, md->surf_cut, t, mt->ext_k);
  for (int i = 0; i < md->n_int; i++) mt->int_surf_k[i] = run_model_surface_mean(rc, md->int_surface[i], t);
}

int run_model_coeffs(run_case *rc, double speed, double ta, const run_model_temps *t,
                     run_steady_result *res, run_coeffs *co, hb_error *err) {
  double omega = speed / rc->dyn.model.vehicle.wheel_radius_m;
  res->power_w = 0;
  for (int r = 0; r < RUN_ROWS; r++) {
    HB_CALL(update_row(rc, r, omega, t, &res->row[r], co, err));
    res->power_w += res->row[r].power.total_w;
  }
  HB_CALL(cavity_films(rc, omega, t, &res->films, co, err));
  HB_CALL(outside_films(rc, speed, ta, t, &res->films, co, err));
  HB_CALL(gearbox_heat(rc, speed, ta, t, res, co, err));
  interior_films(rc, t, co);
  res->cavity_temp_k = t->cavity_k;
  return HB_OK;
}

int run_model_apply(run_case *rc, double ta, const run_coeffs *co, hb_error *err) {
  run_model *md = &rc->model;
  fem_problem *p = case_problem(rc->thermal);
  for (int r = 0; r < RUN_ROWS; r++) {
    for (int k = 0; k < NSINK; k++)
      if (md->flux[r][k] >= 0)
        HB_CALL(heat_map_set_flux(md->map, md->flux[r][k], co->flux_w[r][k],
                                  co->flux_by_load[r][k] ? co->weights[r] : NULL, err));
    for (int c = 0; c < NCONTACT; c++)
      if (md->contact[r][c] >= 0)
        HB_CALL(heat_map_set_contact(md->map, md->contact[r][c], co->g_w_k[r][c],
                                     co->g_by_load[r][c] ? co->g_bins[r][c] : NULL, err));
  }
  for (int i = 0; i < md->n_cav; i++)
    HB_CALL(fem_set_film_to_node(p, md->cav_load[i], co->h_cav[i], err));
  HB_CALL(fem_set_film(p, md->ext_film, co->h_ext, ta, err));
  if (md->ext_rad >= 0)
    HB_CALL(fem_set_radiation(p, md->ext_rad, rc->heat.emissivity_exterior, ta, err));
  if (md->axle_film >= 0) HB_CALL(fem_set_film(p, md->axle_film, co->h_axle, ta, err));
  if (md->cut_film >= 0) HB_CALL(fem_set_film(p, md->cut_film, co->h_cut, ta, err));
  if (md->cut_flux >= 0) HB_CALL(heat_map_set_flux(md->map, md->cut_flux, co->cut_flux_w, NULL, err));
  if (md->bore_film >= 0) HB_CALL(fem_set_film(p, md->bore_film, co->h_bore, ta, err));
  for (int i = 0; i < md->n_int; i++)
    HB_CALL(fem_set_film_to_node(p, md->int_load[i], co->h_int[i], err));
  return HB_OK;
}

int run_model_update(run_case *rc, double speed, double ta, const double *t,
                     run_steady_result *res, hb_error *err) {
  run_model_temps mt;
  run_model_measure(rc, t, &mt);
  HB_CALL(run_model_coeffs(rc, speed, ta, &mt, res, &rc->model.coeffs, err));
  return run_model_apply(rc, ta, &rc->model.coeffs, err);
}

/* Where the heat goes (run.h): the outside loads' powers, the cavity's film into the outer
 * ring, and the contact pairs' powers from rollers to rings. */
void run_model_heat_paths(const run_case *rc, const double *t, run_heat_paths *hp) {
  const run_model *md = &rc->model;
  const fem_problem *p = case_problem(rc->thermal);
  const mesh *m = case_mesh(rc->thermal);
  memset(hp, 0, sizeof *hp);
#define OUT(load) ((load) >= 0 ? -fem_load_power(p, (load), t, NULL, NULL) : 0)
  hp->exterior_film_w = OUT(md->ext_film);
  hp->exterior_radiation_w = OUT(md->ext_rad);
  hp->axle_exposed_w = OUT(md->axle_film);
  hp->axle_cut_w = OUT(md->cut_film);
  hp->axle_bore_w = OUT(md->bore_film);
#undef OUT
  hp->total_out_w = hp->exterior_film_w + hp->exterior_radiation_w + hp->axle_exposed_w +
                    hp->axle_cut_w + hp->axle_bore_w;
  for (int i = 0; i < md->n_cav; i++)
    if (!strcmp(mesh_surface_name(m, md->cav_surface[i]), "cavity_outer_ring"))
      hp->cavity_to_outer_ring_w += fem_load_power(p, md->cav_load[i], t, NULL, NULL);
  for (int r = 0; r < RUN_ROWS; r++)
    for (int c = 0; c < NCONTACT; c++) {
      int i = md->contact_pair[r][c];
      if (i < 0) continue;
      fem_pair_stats st;
      double w = fem_pair_power(p, i, t, NULL);
      if (fem_get_pair_stats(p, i, &st, NULL) == HB_OK && strncmp(mesh_surface_name(m, st.surface_a), "roller", 6))
        w = -w; /* A is the ring: roller -> ring is what enters A */
      hp->rollers_to_rings_w[r][c] = w;
    }
}
