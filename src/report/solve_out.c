/* report: a steady solve's outputs (report.h): nodes.csv, field.vtu, summary.json and the
 * terminal summary of `hotbox solve`. */
#include <stdlib.h>

#include "report/report.h"

static int write_summary(const char *path, const rep_solve *s, hb_error *err) {
  rep_json *j;
  HB_CALL(rep_json_open(path, &j, err));
  rep_json_string(j, "case", s->name);
  rep_json_string(j, "mesh", s->mesh_path);
  rep_json_int(j, "nodes", mesh_num_nodes(s->m));
  rep_json_int(j, "cells", mesh_num_cells(s->m));
  rep_json_fem(j, s->m, s->p, s->st, s->temp_k, s->import_s, s->wall_s);
  return rep_json_close(&j, err);
}

static int write_field(const char *path, const rep_solve *s, hb_error *err) {
  double *flux = hb_calloc((size_t)mesh_num_cells(s->m), sizeof *flux, err);
  if (!flux) return HB_ERR_MEM;
  int rc = fem_cell_flux(s->p, s->temp_k, flux, err);
  if (rc == HB_OK) {
    rep_field f[2] = {{"temperature_c", 0, s->temp_k, -HB_KELVIN_OFFSET},
                      {"heat_flux_w_m2", 1, flux, 0}};
    rc = rep_write_vtu(path, s->m, f, 2, err);
  }
  free(flux);
  return rc;
}

int rep_write_solve(const char *dir, const rep_solve *s, hb_error *err) {
  char path[4200];
  HB_CALL(hb_mkdir_p(dir, err));
  snprintf(path, sizeof path, "%s/nodes.csv", dir);
  HB_CALL(rep_write_nodes_csv(path, s->m, s->probes, s->nprobes, s->temp_k, err));
  snprintf(path, sizeof path, "%s/field.vtu", dir);
  HB_CALL(write_field(path, s, err));
  snprintf(path, sizeof path, "%s/summary.json", dir);
  return write_summary(path, s, err);
}

void rep_print_solve(FILE *f, const rep_solve *s) {
  const fem_stats *st = s->st;
  fprintf(f, "solved %s: %s in %d iteration(s), %d factorisation(s), %d PCG iteration(s)\n",
          s->name, st->converged ? "converged" : "NOT converged", st->iterations,
          st->factorizations, st->pcg_iterations);
  fprintf(f, "  energy: in %.6g W, out %.6g W, imbalance %.2e\n", st->power_in_w,
          st->power_out_w, st->imbalance_rel);
  for (int i = 0; i < fem_num_pairs(s->p); i++) {
    fem_pair_stats ps;
    hb_error err;
    if (fem_get_pair_stats(s->p, i, &ps, &err) == HB_OK)
      fprintf(f, "  pair %s: %.6g W from %s to %s\n", ps.name,
              fem_pair_power(s->p, i, s->temp_k, NULL), mesh_surface_name(s->m, ps.surface_a),
              mesh_surface_name(s->m, ps.surface_b));
  }
  fprintf(f, "  time: import %.3f s, assembly %.3f s, analysis %.3f s, factorisation %.3f s, "
             "solves %.3f s\n",
          s->import_s, st->t_assembly_s, st->t_analysis_s, st->t_factor_s, st->t_solve_s);
  for (int i = 0; i < s->nprobes; i++)
    fprintf(f, "  %-12s %9.3f °C\n", s->probes[i].name,
            mesh_interp(s->m, s->probes[i].cell, s->probes[i].xi, s->temp_k) - HB_KELVIN_OFFSET);
}
