/* report/solve_json — the FE solve's part of a summary.json: solver statistics, energy
 * balance, timings, the power of every load and surface pair, per-part temperatures. */
#include <stdio.h>

#include "report/report.h"

void rep_part_temps(const mesh *m, int part, const double *t, double *tmin, double *tmax,
                    double *tmean) {
  const hb_int *cells = mesh_cells(m);
  const int *cp = mesh_cell_parts(m);
  double vsum = 0, tv = 0;
  *tmin = 1e300;
  *tmax = -1e300;
  for (hb_int c = 0; c < mesh_num_cells(m); c++) {
    if (cp[c] != part) continue;
    double avg = 0;
    for (int a = 0; a < 8; a++) {
      double v = t[cells[8 * c + a]];
      avg += v / 8;
      if (v < *tmin) *tmin = v;
      if (v > *tmax) *tmax = v;
    }
    double vol = mesh_cell_volume(m, c);
    vsum += vol;
    tv += vol * avg;
  }
  *tmean = vsum > 0 ? tv / vsum : 0;
}

static void json_stats(rep_json *j, const fem_stats *st, double import_s, double wall_s) {
  rep_json_object(j, "solver");
  rep_json_bool(j, "converged", st->converged);
  rep_json_string(j, "method", st->method_used == FEM_METHOD_AMG ? "amg" : "direct");
  rep_json_int(j, "iterations", st->iterations);
  rep_json_int(j, "factorizations", st->factorizations);
  rep_json_int(j, "pcg_iterations", st->pcg_iterations);
  rep_json_int(j, "amg_setups", st->amg_setups);
  rep_json_int(j, "amg_tie_nodes", st->amg_tie_nodes);
  rep_json_number(j, "residual_rel", st->residual_rel);
  rep_json_number(j, "update_k", st->update_k);
  rep_json_string(j, "ordering", st->ordering_used ? st->ordering_used : "");
  rep_json_number(j, "factor_flops", st->factor_flops);
  rep_json_number(j, "nnz_factor", st->nnz_factor);
  rep_json_number(j, "nnz_matrix", st->nnz_matrix);
  rep_json_end(j);
  rep_json_object(j, "energy_balance_w");
  rep_json_number(j, "sources", st->source_w);
  rep_json_number(j, "fluxes", st->flux_w);
  rep_json_number(j, "films", st->film_w);
  rep_json_number(j, "radiation", st->radiation_w);
  rep_json_number(j, "power_in", st->power_in_w);
  rep_json_number(j, "power_out", st->power_out_w);
  rep_json_number(j, "imbalance_rel", st->imbalance_rel);
  rep_json_number(j, "pairs_internal", st->pair_w);
  rep_json_number(j, "pairs_mismatch", st->pair_mismatch_w);
  rep_json_end(j);
  rep_json_object(j, "timings_s");
  rep_json_number(j, "import", import_s);
  rep_json_number(j, "assembly", st->t_assembly_s);
  rep_json_number(j, "analysis", st->t_analysis_s);
  rep_json_number(j, "factorization", st->t_factor_s);
  rep_json_number(j, "solves", st->t_solve_s);
  rep_json_number(j, "total", wall_s);
  rep_json_end(j);
}

/* Surface pairs: power from side a to side b (each summed over its own side) and geometry. */
static void json_pairs(rep_json *j, const fem_problem *p, const double *t) {
  rep_json_object(j, "pairs");
  for (int i = 0; i < fem_num_pairs(p); i++) {
    fem_pair_stats s;
    hb_error err;
    if (fem_get_pair_stats(p, i, &s, &err) < 0) continue;
    double into_b, out_a = fem_pair_power(p, i, t, &into_b);
    rep_json_object(j, s.name);
    rep_json_string(j, "kind", s.bonded ? "bonded" : "gap");
    rep_json_number(j, "a_to_b_w", out_a);
    rep_json_number(j, "into_b_w", into_b);
    rep_json_number(j, "area_a_m2", s.area_a_m2);
    rep_json_number(j, "coupled_area_m2", s.area_coupled_m2);
    rep_json_number(j, "gap_min_m", s.gap_min_m);
    rep_json_number(j, "gap_max_m", s.gap_max_m);
    rep_json_number(j, "conductance_w_k", s.conductance_w_k);
    rep_json_end(j);
  }
  rep_json_end(j);
}

void rep_json_fem(rep_json *j, const mesh *m, const fem_problem *p, const fem_stats *st,
                  const double *t, double import_s, double wall_s) {
  json_stats(j, st, import_s, wall_s);
  rep_json_number(j, "peak_rss_mb", hb_peak_rss_bytes() / 1048576.0);
  rep_json_object(j, "bcs_w");
  for (int i = 0; i < fem_num_loads(p); i++) {
    const char *surf, *kind;
    double w = fem_load_power(p, i, t, &surf, &kind);
    char key[256];
    snprintf(key, sizeof key, "%s:%s", kind, surf);
    rep_json_number(j, key, w);
  }
  rep_json_end(j);
  json_pairs(j, p, t);
  rep_json_object(j, "parts_temp_c");
  for (int part = 0; part < mesh_num_parts(m); part++) {
    double lo, hi, mean;
    rep_part_temps(m, part, t, &lo, &hi, &mean);
    rep_json_object(j, mesh_part_name(m, part));
    rep_json_number(j, "min", lo - HB_KELVIN_OFFSET);
    rep_json_number(j, "mean", mean - HB_KELVIN_OFFSET);
    rep_json_number(j, "max", hi - HB_KELVIN_OFFSET);
    rep_json_end(j);
  }
  rep_json_end(j);
}
