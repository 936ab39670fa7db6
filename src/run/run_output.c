/* run_output — what a steady coupled run writes: nodes.csv, field.vtu (temperature, heat
 * flux, the friction flux as applied), summary.json, plots/components.png and
 * plots/section.png. Every file is written atomically by the report module.
 * Sources: docs/references.md. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "report/report.h"
#include "run/run_impl.h"

#define C(t) ((t) - HB_KELVIN_OFFSET)

static int write_vtu(run_case *rc, const char *dir, const double *t, hb_error *err) {
  const mesh *m = case_mesh(rc->thermal);
  size_t nc = (size_t)mesh_num_cells(m);
  double *flux = hb_calloc(nc, sizeof *flux, err), *input = hb_calloc(nc, sizeof *input, err);
  int r = flux && input ? HB_OK : HB_ERR_MEM;
  if (r == HB_OK) r = fem_cell_flux(case_problem(rc->thermal), t, flux, err);
  if (r == HB_OK) r = heat_map_cell_flux(rc->model.map, input, err);
  if (r == HB_OK) {
    char path[4200];
    rep_field f[3] = {{"temperature_c", 0, t, -HB_KELVIN_OFFSET},
                      {"heat_flux_w_m2", 1, flux, 0},
                      {"friction_flux_w_m2", 1, input, 0}};
    snprintf(path, sizeof path, "%s/field.vtu", dir);
    r = rep_write_vtu(path, m, f, 3, err);
  }
  free(flux), free(input);
  return r;
}

static void json_row(rep_json *j, const char *key, const run_row_result *r) {
  const heat_moment_terms *m = &r->moment;
  const heat_row_power *p = &r->power;
  rep_json_object(j, key);
  rep_json_number(j, "contact_temp_c", C(r->contact_temp_k));
  rep_json_number(j, "viscosity_temp_c", C(r->viscosity_temp_k));
  rep_json_number(j, "viscosity_mm2_s", r->viscosity_m2_s * 1e6);
  rep_json_number(j, "radial_mean_n", r->fr_mean_n);
  rep_json_number(j, "radial_rms_n", r->fr_rms_n);
  rep_json_number(j, "axial_mean_n", r->fa_mean_n);
  rep_json_number(j, "axial_factor", m->axial_factor);
  rep_json_object(j, "moment_nm");
  rep_json_number(j, "rolling", m->m_rr_nm);
  rep_json_number(j, "sliding", m->m_sl_nm);
  rep_json_number(j, "seal", m->m_seal_nm);
  rep_json_number(j, "drag", m->m_drag_nm);
  rep_json_number(j, "total", m->m_nm);
  rep_json_number(j, "phi_ish", m->phi_ish);
  rep_json_number(j, "phi_rs", m->phi_rs);
  rep_json_number(j, "phi_bl", m->phi_bl);
  rep_json_number(j, "mu_sl", m->mu_sl);
  rep_json_end(j);
  rep_json_object(j, "power_w");
  rep_json_number(j, "roller", p->roller_w);
  rep_json_number(j, "inner_raceway", p->inner_raceway_w);
  rep_json_number(j, "outer_raceway", p->outer_raceway_w);
  rep_json_number(j, "roller_end", p->roller_end_w);
  rep_json_number(j, "rib", p->rib_w);
  rep_json_number(j, "seal_lip", p->seal_lip_w);
  rep_json_number(j, "seal_counterface", p->seal_counterface_w);
  rep_json_number(j, "bearing_damping", p->damping_w);
  rep_json_number(j, "total", p->total_w);
  rep_json_end(j);
  rep_json_object(j, "contact_conductance_w_k"); /* the roller set's, time-averaged */
  rep_json_number(j, "cone", r->g_contact_w_k[0]);
  rep_json_number(j, "cup", r->g_contact_w_k[1]);
  rep_json_number(j, "rib", r->g_contact_w_k[2]);
  rep_json_number(j, "most_loaded_roller_cone", r->g_peak_w_k);
  rep_json_number(j, "most_loaded_roller_film_um", r->film_peak_m * 1e6);
  rep_json_end(j);
  rep_json_array(j, "outer_raceway_weights");
  for (int b = 0; b < HB_AZIMUTH_BINS; b++) rep_json_number(j, NULL, r->weights[b]);
  rep_json_end(j);
  rep_json_end(j);
}

/* Outer raceway of each row, top (loaded zone) and bottom halves. */
static void json_loaded_zone(rep_json *j, const run_case *rc, const double *t) {
  const mesh *m = case_mesh(rc->thermal);
  static const char *const surf[RUN_ROWS] = {"raceway_outer_i", "raceway_outer_o"};
  static const char *const key[RUN_ROWS] = {"inside", "outside"};
  rep_json_object(j, "outer_raceway_c");
  for (int r = 0; r < RUN_ROWS; r++) {
    int s = mesh_find_surface(m, surf[r]);
    if (s < 0) continue;
    rep_json_object(j, key[r]);
    rep_json_number(j, "top", C(heat_map_surface_mean_half(rc->model.map, s, t, 1)));
    rep_json_number(j, "bottom", C(heat_map_surface_mean_half(rc->model.map, s, t, 0)));
    rep_json_end(j);
  }
  rep_json_end(j);
}

static void json_films(rep_json *j, const run_films *f) {
  rep_json_object(j, "films_w_m2k");
  rep_json_number(j, "axlebox_exterior", f->exterior_h_w_m2k);
  rep_json_number(j, "axle_exposed", f->axle_exposed_h_w_m2k);
  rep_json_number(j, "inner_ring", f->inner_ring_h_w_m2k);
  rep_json_number(j, "roller", f->roller_h_w_m2k);
  rep_json_number(j, "cage", f->cage_h_w_m2k);
  rep_json_number(j, "outer_ring", f->outer_ring_h_w_m2k);
  rep_json_number(j, "seal", f->seal_h_w_m2k);
  rep_json_number(j, "axle_cut", f->axle_cut_h_w_m2k);
  rep_json_end(j);
  const heat_axle_continuation *c = &f->continuation;
  rep_json_object(j, "axle_continuation");
  rep_json_number(j, "wheel_h_w_m2k", c->h_wheel_w_m2k);
  rep_json_number(j, "wheel_fin_efficiency", c->wheel_efficiency);
  rep_json_number(j, "wheel_w_k", c->g_wheel_w_k);
  rep_json_number(j, "axle_body_h_w_m2k", c->h_body_w_m2k);
  rep_json_number(j, "axle_body_w_k", c->g_body_w_k);
  rep_json_number(j, "total_w_k", c->g_cut_w_k);
  rep_json_end(j);
}

/* Where the heat goes, W and as a share of the friction power. */
static void json_paths(rep_json *j, const run_heat_paths *hp, double power_w) {
  double s = power_w > 0 ? 1 / power_w : 0;
  rep_json_object(j, "heat_paths_w");
  rep_json_number(j, "box_exterior_film", hp->exterior_film_w);
  rep_json_number(j, "box_exterior_radiation", hp->exterior_radiation_w);
  rep_json_number(j, "axle_exposed", hp->axle_exposed_w);
  rep_json_number(j, "axle_to_wheelset", hp->axle_cut_w);
  rep_json_number(j, "axle_bore", hp->axle_bore_w);
  rep_json_number(j, "total_out", hp->total_out_w);
  rep_json_number(j, "cavity_to_outer_ring", hp->cavity_to_outer_ring_w);
  static const char *const row[RUN_ROWS] = {"rollers_to_rings_inside", "rollers_to_rings_outside"};
  for (int r = 0; r < RUN_ROWS; r++) {
    rep_json_object(j, row[r]);
    rep_json_number(j, "cone", hp->rollers_to_rings_w[r][0]);
    rep_json_number(j, "cup", hp->rollers_to_rings_w[r][1]);
    rep_json_number(j, "rib", hp->rollers_to_rings_w[r][2]);
    rep_json_end(j);
  }
  rep_json_end(j);
  rep_json_object(j, "heat_paths_share");
  rep_json_number(j, "box_exterior_film", hp->exterior_film_w * s);
  rep_json_number(j, "box_exterior_radiation", hp->exterior_radiation_w * s);
  rep_json_number(j, "axle_exposed", hp->axle_exposed_w * s);
  rep_json_number(j, "axle_to_wheelset", hp->axle_cut_w * s);
  rep_json_number(j, "axle_bore", hp->axle_bore_w * s);
  rep_json_end(j);
}

/* A motor car's gearbox (heat_gearbox_eval) at the solution; absent on a trailer. */
static void json_gearbox(rep_json *j, const run_steady_result *res) {
  if (!res->gearbox_on) return;
  const heat_gearbox_result *g = &res->gearbox;
  rep_json_object(j, "gearbox");
  rep_json_bool(j, "gear_side", res->gear_side);
  rep_json_number(j, "loss_w", g->loss_w);
  rep_json_number(j, "temp_c", C(g->t_gearbox_k));
  rep_json_number(j, "to_air_w", g->q_housing_w);
  rep_json_number(j, "into_axle_w", g->q_axle_w);
  rep_json_number(j, "to_gear_side_cut_w", g->q_near_w);
  rep_json_number(j, "to_other_cut_w", g->q_far_w);
  rep_json_number(j, "into_this_box_w", res->gear_side ? g->q_near_w : g->q_far_w);
  rep_json_number(j, "seat_temp_c", C(g->t_seat_k));
  rep_json_number(j, "g_air_w_k", g->g_air_w_k);
  rep_json_number(j, "g_hub_w_k", g->g_hub_w_k);
  rep_json_end(j);
}

static const char *const CACHE_NAME[] = {"off", "miss", "hit", "replaced"};

/* The band: each end's friction, coupling iterations, the sensor-like nodes and part means. */
static void json_band(rep_json *j, const run_case *rc, const run_band_result *b) {
  static const char *const end[3] = {"nominal", "low", "high"};
  const mesh *m = case_mesh(rc->thermal);
  const mesh_probe *pr = case_probes(rc->thermal);
  rep_json_object(j, "band");
  rep_json_string(j, "definition",
                  "low / high: the smallest / largest SKF moment at every update over axial_rule "
                  "induced | seed003 and viscosity_at outer_ring | bearing_mean | contact, with "
                  "the catalogue's lowest / highest tapered-roller R1, R2, S1 (friction.ini "
                  "band_*); nominal: the case's choices");
  for (int e = 0; e < 3; e++) {
    const run_steady_result *r = &b->res[e];
    rep_json_object(j, end[e]);
    rep_json_number(j, "friction_power_w", r->power_w);
    rep_json_int(j, "coupling_iterations", r->iterations);
    rep_json_number(j, "t_total_s", r->t_total_s);
    rep_json_object(j, "nodes_c");
    for (int i = 0; i < case_num_probes(rc->thermal); i++)
      rep_json_number(j, pr[i].name, C(mesh_interp(m, pr[i].cell, pr[i].xi, b->temp_k[e])));
    rep_json_end(j);
    rep_json_object(j, "parts_mean_c");
    for (int part = 0; part < mesh_num_parts(m); part++) {
      double lo, hi, mean;
      rep_part_temps(m, part, b->temp_k[e], &lo, &hi, &mean);
      rep_json_number(j, mesh_part_name(m, part), C(mean));
    }
    rep_json_end(j);
    rep_json_end(j);
  }
  rep_json_end(j);
}

static int write_summary(run_case *rc, const char *dir, const double *t,
                         const run_steady_result *res, const run_band_result *band,
                         hb_error *err) {
  char path[4200];
  rep_json *j;
  const mesh *m = case_mesh(rc->thermal);
  static const char *const dist[] = {"azimuth", "uniform", "azimuth_all"};
  static const char *const mode[] = {"instant", "mean", "rms", "peak"};
  static const char *const axial[] = {"induced", "none", "seed003"};
  static const char *const nu_at[] = {"outer_ring", "bearing_mean", "contact"};
  snprintf(path, sizeof path, "%s/summary.json", dir);
  HB_CALL(rep_json_open(path, &j, err));
  rep_json_string(j, "case", case_name(rc->thermal));
  rep_json_string(j, "command", "run");
  rep_json_number(j, "speed_kmh", res->speed_m_s * 3.6);
  rep_json_number(j, "ambient_c", C(res->ambient_k));
  rep_json_int(j, "axle_box", rc->heat.box);
  rep_json_string(j, "moment_averaging", mode[rc->heat.moment]);
  rep_json_string(j, "distribution", dist[rc->heat.distribution]);
  rep_json_string(j, "axial_rule", axial[rc->friction.axial_rule]);
  rep_json_string(j, "viscosity_at", nu_at[rc->friction.viscosity_at]);
  rep_json_number(j, "friction_scale", rc->friction.friction_scale);
  rep_json_number(j, "film_installation_factor", rc->films.installation_factor);
  rep_json_number(j, "bearing_clearance_um", rc->dyn.model.bearing.clearance_m * 1e6);
  rep_json_number(j, "bearing_damping_n_s_m", rc->dyn.model.bearing.damping_n_s_m);
  rep_json_string(j, "dynamics_cache", CACHE_NAME[res->cache]);
  rep_json_number(j, "friction_power_w", res->power_w);
  rep_json_number(j, "cavity_temp_c", C(res->cavity_temp_k));
  rep_json_int(j, "coupling_iterations", res->iterations);
  rep_json_number(j, "coupling_change_k", res->change_k);
  json_row(j, "row_inside", &res->row[0]);
  json_row(j, "row_outside", &res->row[1]);
  json_films(j, &res->films);
  json_paths(j, &res->paths, res->power_w);
  json_gearbox(j, res);
  json_loaded_zone(j, rc, t);
  if (band) json_band(j, rc, band);
  rep_json_object(j, "run_timings_s");
  rep_json_number(j, "dynamics", res->t_dynamics_s);
  rep_json_number(j, "fe_solves", res->t_solve_s);
  rep_json_number(j, "total", res->t_total_s);
  rep_json_end(j);
  rep_json_int(j, "nodes", mesh_num_nodes(m));
  rep_json_int(j, "cells", mesh_num_cells(m));
  rep_json_fem(j, m, case_problem(rc->thermal), &res->fem, t, case_import_s(rc->thermal),
               res->t_total_s);
  return rep_json_close(&j, err);
}

/* Bars of the bearing's components in the seed 003 order, then the housing. */
static int plot_components(run_case *rc, const char *dir, const double *t, hb_error *err) {
  static const char *const parts[] = {"rollers_o", "rollers_i",    "cage_o",    "cage_i",
                                      "inner_ring_o", "inner_ring_i", "outer_ring", "seal_o",
                                      "seal_i",    "axle",         "axle_box",  "end_cover"};
  static const char *const labels[] = {"roller o", "roller i", "cage o", "cage i",
                                       "inner o",  "inner i",  "outer",  "seal o",
                                       "seal i",   "axle",     "box",    "cover"};
  const mesh *m = case_mesh(rc->thermal);
  double mean[12], lo[12], hi[12];
  const char *lab[12];
  int n = 0;
  for (int i = 0; i < 12; i++) {
    int part = mesh_find_part(m, parts[i]);
    if (part < 0) continue;
    rep_part_temps(m, part, t, &lo[n], &hi[n], &mean[n]);
    lab[n++] = labels[i];
  }
  char path[4200], title[256];
  snprintf(title, sizeof title, "part temperatures (mean, min-max), %.0f km/h, %.1f °C",
           rc->dyn.speed_m_s * 3.6, C(rc->heat.ambient_k));
  rep_plot_opts po = {.min_k = lo, .max_k = hi};
  snprintf(path, sizeof path, "%s/plots/components.png", dir);
  return rep_plot_bars(path, title, n, lab, mean, &po, err);
}

static int plot_section(run_case *rc, const char *dir, const double *t, hb_error *err) {
  const mesh *m = case_mesh(rc->thermal);
  rep_section s;
  HB_CALL(rep_section_default(m, 1000, 800, &s, err));
  s.probes = case_probes(rc->thermal);
  s.nprobes = case_num_probes(rc->thermal);
  char path[4200], title[256];
  snprintf(title, sizeof title, "vertical section y = 0 (loaded zone at the top), %.0f km/h",
           rc->dyn.speed_m_s * 3.6);
  rep_plot_opts po = {.title = title};
  snprintf(path, sizeof path, "%s/plots/section.png", dir);
  return rep_plot_section(path, m, t, &s, &po, err);
}

int run_write_steady(run_case *rc, const char *dir, const double *t, const run_steady_result *res,
                     const run_band_result *band, hb_error *err) {
  char path[4200];
  HB_CALL(hb_mkdir_p(dir, err));
  snprintf(path, sizeof path, "%s/plots", dir);
  HB_CALL(hb_mkdir_p(path, err));
  snprintf(path, sizeof path, "%s/nodes.csv", dir);
  const mesh *m = case_mesh(rc->thermal);
  const mesh_probe *pr = case_probes(rc->thermal);
  int np = case_num_probes(rc->thermal);
  if (band) {
    static const char *const col[3] = {"temp_low_c", "temp_c", "temp_high_c"};
    const double *tk[3] = {band->temp_k[RUN_BAND_LOW], t, band->temp_k[RUN_BAND_HIGH]};
    HB_CALL(rep_write_nodes_csv_cols(path, m, pr, np, 3, col, tk, err));
  } else {
    HB_CALL(rep_write_nodes_csv(path, m, pr, np, t, err));
  }
  HB_CALL(write_vtu(rc, dir, t, err));
  HB_CALL(write_summary(rc, dir, t, res, band, err));
  HB_CALL(plot_components(rc, dir, t, err));
  return plot_section(rc, dir, t, err);
}
