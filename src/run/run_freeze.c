/* run_freeze — the coupled model's FE problem frozen at a temperature field: the same mesh,
 * materials and loads at their current coefficients, with the lumped nodes replaced by
 * fixed sinks at their temperatures, so that it can be solved on its own or exported to
 * CalculiX (which has neither lumped nodes nor gap pairs in a DC3D8 heat-transfer deck). */
#include <math.h>
#include <string.h>

#include "run/run_impl.h"

static int copy_materials(const fem_problem *src, fem_problem *dst, const mesh *m,
                          hb_error *err) {
  hb_error ignore;
  for (int part = 0; part < mesh_num_parts(m); part++) {
    fem_material mat;
    if (fem_get_material(src, part, &mat, &ignore) < 0) continue; /* the solve names it */
    HB_CALL(fem_set_material(dst, part, &mat, err));
  }
  return HB_OK;
}

/* Sink temperature of lumped node `node` in temp_k (mesh nodes first, then lumped). */
static int node_temp(const fem_problem *src, const double *temp_k, int node, double *t_k,
                     hb_error *err) {
  *t_k = fem_lumped_temp(src, temp_k, node);
  if (!(isfinite(*t_k) && *t_k > 0))
    return hb_fail(err, HB_ERR_VALUE,
                   "run_freeze_problem: temp_k of lumped node '%s' is %g K (must be finite "
                   "and > 0)",
                   fem_lumped_name(src, node), *t_k);
  return HB_OK;
}

/* Load i of src into dst. A node power is dropped: with the node's temperature fixed it
 * reaches the body only through the node's films, which the fixed sinks now carry. */
static int copy_load(const fem_problem *src, fem_problem *dst, int i, const double *temp_k,
                     hb_error *err) {
  fem_load_info bc;
  HB_CALL(fem_get_load(src, i, &bc, err));
  if (!strcmp(bc.kind, "source"))
    return fem_add_source(dst, bc.target, bc.value, bc.fn, bc.ctx, err);
  if (!strcmp(bc.kind, "flux")) return fem_add_flux(dst, bc.target, bc.value, bc.fn, bc.ctx, err);
  if (!strcmp(bc.kind, "film"))
    return fem_add_film(dst, bc.target, bc.value, bc.t_ref_k, bc.fn, bc.ctx, err);
  if (!strcmp(bc.kind, "radiation"))
    return fem_add_radiation(dst, bc.target, bc.value, bc.t_ref_k, err);
  if (!strcmp(bc.kind, "film_node")) {
    double t_node;
    HB_CALL(node_temp(src, temp_k, bc.node, &t_node, err));
    return fem_add_film(dst, bc.target, bc.value, t_node, NULL, NULL, err);
  }
  return HB_OK; /* node_power */
}

/* A gap or contact pair as a bonded one over the same reach (g_max), with the bonded default
 * h_contact (1e8 W/m2K: near continuity, as CalculiX's *TIE). */
static void bond(fem_pair_opts *o) {
  if (o->bonded) return;
  o->bonded = 1;
  o->field = 0;
  o->k_medium_w_mk = 0;
  o->h_contact_w_m2k = 0;
}

static int copy_pairs(const fem_problem *src, fem_problem *dst, int bond_gaps, hb_error *err) {
  for (int i = 0; i < fem_num_pairs(src); i++) {
    fem_pair_opts o;
    fem_pair_stats st;
    HB_CALL(fem_get_pair_opts(src, i, &o, err));
    HB_CALL(fem_get_pair_stats(src, i, &st, err));
    if (bond_gaps) bond(&o);
    HB_CALL(fem_add_pair(dst, st.surface_a, st.surface_b, &o, err));
    if (o.field) HB_CALL(fem_pair_copy_h(dst, fem_num_pairs(dst) - 1, src, i, err));
  }
  return HB_OK;
}

int run_freeze_problem(run_case *rc, const double *temp_k, int bond_gaps, fem_problem **out,
                       hb_error *err) {
  if (!out) return hb_fail(err, HB_ERR_VALUE, "run_freeze_problem: out is NULL");
  *out = NULL;
  if (!rc || !temp_k)
    return hb_fail(err, HB_ERR_VALUE, "run_freeze_problem: %s is NULL", rc ? "temp_k" : "rc");
  const fem_problem *src = case_problem(rc->thermal);
  const mesh *m = case_mesh(rc->thermal);
  fem_problem *p = NULL;
  int r = fem_problem_create(m, &p, err);
  if (r == HB_OK) r = copy_materials(src, p, m, err);
  for (int i = 0; r == HB_OK && i < fem_num_loads(src); i++) r = copy_load(src, p, i, temp_k, err);
  if (r == HB_OK) r = copy_pairs(src, p, bond_gaps, err);
  if (r < 0) {
    fem_problem_destroy(&p);
    return r;
  }
  *out = p;
  return HB_OK;
}
