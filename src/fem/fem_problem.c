/* fem problem: creation, materials, loads and the checks done before a solve. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fem/fem_impl.h"

static void cholmod_setup(fem_problem *p) {
  cholmod_l_start(&p->cc);
  p->cc_started = 1;
  p->cc.print = 0; /* errors come back as hb_error messages, not printed by CHOLMOD */
  p->L_ordering = -1;
  p->L_factor = -1;
}

int fem_problem_create(const mesh *m, fem_problem **pp, hb_error *err) {
  *pp = NULL;
  if (!m) return hb_fail(err, HB_ERR_VALUE, "fem_problem_create: no mesh");
  if (mesh_num_cells(m) < 1) return hb_fail(err, HB_ERR_MESH, "fem: the mesh has no cells");
  fem_problem *p = hb_calloc(1, sizeof *p, err);
  if (!p) return HB_ERR_MEM;
  p->m = m;
  p->nn = mesh_num_nodes(m);
  p->ndof = p->nn;
  p->nc = mesh_num_cells(m);
  p->np = mesh_num_parts(m);
  fem_ref_init(&p->ref);
  cholmod_setup(p);
  int rc = HB_OK;
  p->mat = hb_calloc((size_t)(p->np > 0 ? p->np : 1), sizeof *p->mat, err);
  if (!p->mat) {
    rc = HB_ERR_MEM;
    goto done;
  }
  HB_TRY(fem_check_cell_nodes(p, err)); /* the pattern itself is built when first needed */
done:
  if (rc < 0)
    fem_problem_destroy(&p);
  *pp = p;
  return rc;
}

void fem_problem_destroy(fem_problem **pp) {
  if (!pp || !*pp) return;
  fem_problem *p = *pp;
  fem_amg_free(&p->amg);
  if (p->cc_started) {
    cholmod_l_free_factor(&p->L, &p->cc);
    p->L_numeric = 0;
    cholmod_l_free_sparse(&p->A, &p->cc);
    cholmod_l_finish(&p->cc);
  }
  if (p->mat)
    for (int i = 0; i < p->np; i++) {
      free(p->mat[i].tab_t);
      free(p->mat[i].tab_k);
    }
  free(p->mat);
  free(p->loads);
  fem_pairs_free(p);
  fem_lumped_free(p);
  free(p->colptr);
  free(p->rowidx);
  free(p->cellmap);
  fem_conduction_clear(p);
  free(p);
  *pp = NULL;
}

static int check_part(const fem_problem *p, int part, hb_error *err) {
  if (part < 0 || part >= p->np)
    return hb_fail(err, HB_ERR_VALUE, "fem: part %d does not exist (mesh has %d parts)", part,
                   p->np);
  return HB_OK;
}

static int check_surface(const fem_problem *p, int surface, hb_error *err) {
  int ns = mesh_num_surfaces(p->m);
  if (surface < 0 || surface >= ns)
    return hb_fail(err, HB_ERR_VALUE, "fem: surface %d does not exist (mesh has %d surfaces)",
                   surface, ns);
  return HB_OK;
}

static int check_material(const fem_material *mat, const char *part, hb_error *err) {
  if (!(mat->rho_kg_m3 >= 0 && isfinite(mat->rho_kg_m3)) ||
      !(mat->cp_j_kgk >= 0 && isfinite(mat->cp_j_kgk)))
    return hb_fail(err, HB_ERR_VALUE,
                   "material of part '%s': density %g and specific heat %g must be >= 0",
                   part, mat->rho_kg_m3, mat->cp_j_kgk);
  if (mat->k_table_n < 0)
    return hb_fail(err, HB_ERR_VALUE, "material of part '%s': k table size %d < 0", part,
                   mat->k_table_n);
  if (mat->k_table_n == 0) {
    if (!(mat->k_w_mk > 0 && isfinite(mat->k_w_mk)))
      return hb_fail(err, HB_ERR_VALUE, "material of part '%s': conductivity %g must be > 0",
                     part, mat->k_w_mk);
    return HB_OK;
  }
  if (!mat->k_table_temp_k || !mat->k_table_w_mk)
    return hb_fail(err, HB_ERR_VALUE, "material of part '%s': k table without data", part);
  for (int i = 0; i < mat->k_table_n; i++) {
    double t = mat->k_table_temp_k[i], k = mat->k_table_w_mk[i];
    if (!isfinite(t) || !(k > 0 && isfinite(k)))
      return hb_fail(err, HB_ERR_VALUE,
                     "material of part '%s': k table row %d (T %g K, k %g W/mK): k must be > 0",
                     part, i + 1, t, k);
    if (i > 0 && !(t > mat->k_table_temp_k[i - 1]))
      return hb_fail(err, HB_ERR_VALUE,
                     "material of part '%s': k table temperatures must increase (row %d: %g K "
                     "after %g K)",
                     part, i + 1, t, mat->k_table_temp_k[i - 1]);
  }
  return HB_OK;
}

int fem_set_material(fem_problem *p, int part, const fem_material *mat, hb_error *err) {
  HB_CALL(check_part(p, part, err));
  const char *name = mesh_part_name(p->m, part);
  HB_CALL(check_material(mat, name, err));
  fem_part_mat *pm = &p->mat[part];
  double *t = NULL, *k = NULL;
  int n = mat->k_table_n;
  if (n > 0) {
    t = hb_calloc((size_t)n, sizeof *t, err);
    k = hb_calloc((size_t)n, sizeof *k, err);
    if (!t || !k) {
      free(t);
      free(k);
      return HB_ERR_MEM;
    }
    memcpy(t, mat->k_table_temp_k, (size_t)n * sizeof *t);
    memcpy(k, mat->k_table_w_mk, (size_t)n * sizeof *k);
  }
  free(pm->tab_t);
  free(pm->tab_k);
  pm->m = *mat;
  pm->tab_t = t;
  pm->tab_k = k;
  pm->m.k_table_temp_k = t;
  pm->m.k_table_w_mk = k;
  pm->set = 1;
  fem_conduction_clear(p);
  return HB_OK;
}

int fem_push_load(fem_problem *p, const fem_load *ld, hb_error *err) {
  if (p->nloads == p->cap_loads) {
    int cap = p->cap_loads ? 2 * p->cap_loads : 8;
    fem_load *q = hb_realloc(p->loads, (size_t)cap, sizeof *q, err);
    if (!q) return HB_ERR_MEM;
    p->loads = q;
    p->cap_loads = cap;
  }
  p->loads[p->nloads++] = *ld;
  return HB_OK;
}

int fem_add_source(fem_problem *p, int part, double q_w_m3, fem_field_fn fn, void *ctx,
                   hb_error *err) {
  HB_CALL(check_part(p, part, err));
  if (!fn && !isfinite(q_w_m3))
    return hb_fail(err, HB_ERR_VALUE, "source in part '%s': value %g is not finite",
                   mesh_part_name(p->m, part), q_w_m3);
  fem_load ld = {FEM_LOAD_SOURCE, part, fn ? 0.0 : q_w_m3, 0.0, fn, ctx, -1};
  return fem_push_load(p, &ld, err);
}

int fem_add_flux(fem_problem *p, int surface, double q_w_m2, fem_field_fn fn, void *ctx,
                 hb_error *err) {
  HB_CALL(check_surface(p, surface, err));
  if (!fn && !isfinite(q_w_m2))
    return hb_fail(err, HB_ERR_VALUE, "flux on surface '%s': value %g is not finite",
                   mesh_surface_name(p->m, surface), q_w_m2);
  fem_load ld = {FEM_LOAD_FLUX, surface, fn ? 0.0 : q_w_m2, 0.0, fn, ctx, -1};
  return fem_push_load(p, &ld, err);
}

int fem_add_film(fem_problem *p, int surface, double h_w_m2k, double t_sink_k,
                 fem_field_fn sink_fn, void *ctx, hb_error *err) {
  HB_CALL(check_surface(p, surface, err));
  const char *name = mesh_surface_name(p->m, surface);
  if (!(h_w_m2k >= 0 && isfinite(h_w_m2k)))
    return hb_fail(err, HB_ERR_VALUE, "film on surface '%s': h = %g W/m2K must be >= 0", name,
                   h_w_m2k);
  if (!sink_fn && !(t_sink_k >= 0 && isfinite(t_sink_k)))
    return hb_fail(err, HB_ERR_VALUE, "film on surface '%s': sink %g K must be >= 0 K", name,
                   t_sink_k);
  fem_load ld = {FEM_LOAD_FILM, surface, h_w_m2k, sink_fn ? 0.0 : t_sink_k, sink_fn, ctx, -1};
  return fem_push_load(p, &ld, err);
}

int fem_add_radiation(fem_problem *p, int surface, double emissivity, double t_amb_k,
                      hb_error *err) {
  HB_CALL(check_surface(p, surface, err));
  const char *name = mesh_surface_name(p->m, surface);
  if (!(emissivity >= 0 && emissivity <= 1))
    return hb_fail(err, HB_ERR_VALUE, "radiation on surface '%s': emissivity %g not in [0, 1]",
                   name, emissivity);
  if (!(t_amb_k >= 0 && isfinite(t_amb_k)))
    return hb_fail(err, HB_ERR_VALUE, "radiation on surface '%s': ambient %g K must be >= 0 K",
                   name, t_amb_k);
  fem_load ld = {FEM_LOAD_RADIATION, surface, emissivity, t_amb_k, NULL, NULL, -1};
  return fem_push_load(p, &ld, err);
}

int fem_num_bcs(const fem_problem *p) { return p ? p->nloads : 0; }

const char *fem_load_name(const fem_problem *p, const fem_load *ld) {
  if (ld->kind == FEM_LOAD_NODE_POWER) return p->lumped[ld->node].name;
  return ld->kind == FEM_LOAD_SOURCE ? mesh_part_name(p->m, ld->target)
                                     : mesh_surface_name(p->m, ld->target);
}

int fem_check_materials(const fem_problem *p, hb_error *err) {
  const int *cp = mesh_cell_parts(p->m);
  for (hb_int c = 0; c < p->nc; c++)
    if (cp[c] < 0 || cp[c] >= p->np || !p->mat[cp[c]].set)
      return hb_fail(err, HB_ERR_VALUE, "part '%s' has no material (cell %lld)",
                     cp[c] >= 0 && cp[c] < p->np ? mesh_part_name(p->m, cp[c]) : "?",
                     (long long)c);
  return HB_OK;
}

/* Union-find root with path halving. */
static hb_int uf_root(hb_int *parent, hb_int a) {
  while (parent[a] != a) {
    parent[a] = parent[parent[a]];
    a = parent[a];
  }
  return a;
}

static void uf_join(hb_int a, hb_int b, void *ctx) {
  hb_int *parent = ctx;
  hb_int ra = uf_root(parent, a), rb = uf_root(parent, b);
  if (ra != rb) parent[rb] = ra;
}

static void uf_cells(const fem_problem *p, hb_int *parent) {
  const hb_int *cells = mesh_cells(p->m);
  for (hb_int i = 0; i < p->ndof; i++) parent[i] = i;
  for (hb_int c = 0; c < p->nc; c++) {
    hb_int r0 = uf_root(parent, cells[8 * c]);
    for (int a = 1; a < 8; a++) {
      hb_int r = uf_root(parent, cells[8 * c + a]);
      if (r != r0) parent[r] = r0;
    }
  }
}

/* A surface pair joins the regions of its sides (every stored overlap conducts). */
static void uf_pairs(const fem_problem *p, hb_int *parent) {
  for (int i = 0; i < p->npairs; i++)
    for (hb_int k = 0; k < p->pairs[i].nseg; k++) {
      const hb_int *n = p->pairs[i].seg[k].node;
      hb_int ra = uf_root(parent, n[0]), rb = uf_root(parent, n[4]);
      if (ra != rb) parent[rb] = ra;
    }
}

static void mark_cooled(const fem_problem *p, hb_int *parent, char *cooled) {
  const hb_int *cells = mesh_cells(p->m);
  for (int i = 0; i < p->nloads; i++) {
    const fem_load *ld = &p->loads[i];
    if (ld->kind != FEM_LOAD_FILM && ld->kind != FEM_LOAD_RADIATION) continue;
    if (!(ld->value > 0)) continue;
    hb_int n;
    const hb_int *fc;
    const int *ff;
    mesh_surface_faces(p->m, ld->target, &n, &fc, &ff);
    for (hb_int j = 0; j < n; j++)
      cooled[uf_root(parent, cells[8 * fc[j] + MESH_HEX_FACE[ff[j]][0]])] = 1;
  }
}

/* A region the films and radiation do not reach has a singular conduction matrix. */
int fem_check_cooled(const fem_problem *p, hb_error *err) {
  hb_int *parent = hb_calloc((size_t)p->ndof, sizeof *parent, err);
  char *cooled = hb_calloc((size_t)p->ndof, 1, err);
  int rc = HB_OK;
  if (!parent || !cooled) {
    rc = HB_ERR_MEM;
    goto done;
  }
  uf_cells(p, parent);
  uf_pairs(p, parent);
  fem_lumped_links(p, uf_join, parent);
  mark_cooled(p, parent, cooled);
  const hb_int *cells = mesh_cells(p->m);
  const int *cp = mesh_cell_parts(p->m);
  for (hb_int c = 0; c < p->nc; c++) {
    if (cooled[uf_root(parent, cells[8 * c])]) continue;
    rc = hb_fail(err, HB_ERR_VALUE,
                 "part '%s' (cell %lld) is in a region without film or radiation: its steady "
                 "temperature is undetermined",
                 mesh_part_name(p->m, cp[c]), (long long)c);
    goto done;
  }
  for (int k = 0; k < p->nlumped; k++)
    if (!cooled[uf_root(parent, p->nn + k)]) {
      rc = hb_fail(err, HB_ERR_VALUE,
                   "lumped node '%s' reaches no film to a fixed sink or radiation (through "
                   "its films): its steady temperature is undetermined",
                   p->lumped[k].name);
      break;
    }
done:
  free(parent);
  free(cooled);
  return rc;
}

/* ---- cheap setters for time-dependent data ------------------------------------------- */

/* The message goes to err and to p->set_err: the transient reports it when its
 * time-dependent callback fails (the callback has no error argument). */
static int set_fail(fem_problem *p, hb_error *err, const char *msg) {
  hb_fail(&p->set_err, HB_ERR_VALUE, "%s", msg);
  return hb_fail(err, HB_ERR_VALUE, "%s", msg);
}

static fem_load *load_of_kind(fem_problem *p, int load, int kind, hb_error *err) {
  static const char *names[] = {"source", "flux", "film", "radiation", "film to node",
                                "node power"};
  if (load < 0 || load >= p->nloads || p->loads[load].kind != kind) {
    hb_fail(&p->set_err, HB_ERR_VALUE, "fem_problem_set: load %d is not a %s", load,
            names[kind]);
    if (err) *err = p->set_err;
    return NULL;
  }
  return &p->loads[load];
}

int fem_problem_set_film(fem_problem *p, int load, double h_w_m2k, double t_sink_k,
                         hb_error *err) {
  fem_load *ld = load_of_kind(p, load, FEM_LOAD_FILM, err);
  if (!ld) return HB_ERR_VALUE;
  if (!(h_w_m2k >= 0 && isfinite(h_w_m2k)) || !(t_sink_k >= 0 && isfinite(t_sink_k)))
  {
    char m[200];
    snprintf(m, sizeof m, "film (load %d): h = %g W/m2K must be >= 0, sink %g K >= 0 K", load,
             h_w_m2k, t_sink_k);
    return set_fail(p, err, m);
  }
  ld->value = h_w_m2k;
  ld->t_ref_k = t_sink_k;
  return HB_OK;
}

int fem_problem_set_film_to_node(fem_problem *p, int load, double h_w_m2k, hb_error *err) {
  fem_load *ld = load_of_kind(p, load, FEM_LOAD_FILM_NODE, err);
  if (!ld) return HB_ERR_VALUE;
  if (!(h_w_m2k >= 0 && isfinite(h_w_m2k)))
  {
    char m[200];
    snprintf(m, sizeof m, "film to node (load %d): h = %g W/m2K must be >= 0", load, h_w_m2k);
    return set_fail(p, err, m);
  }
  ld->value = h_w_m2k;
  return HB_OK;
}

static int set_value(fem_problem *p, int load, int kind, double v, const char *what,
                     hb_error *err) {
  fem_load *ld = load_of_kind(p, load, kind, err);
  if (!ld) return HB_ERR_VALUE;
  if (!isfinite(v)) {
    char m[200];
    snprintf(m, sizeof m, "%s (load %d): %g is not finite", what, load, v);
    return set_fail(p, err, m);
  }
  ld->value = v;
  return HB_OK;
}

int fem_problem_set_flux(fem_problem *p, int load, double q_w_m2, hb_error *err) {
  return set_value(p, load, FEM_LOAD_FLUX, q_w_m2, "flux q_w_m2", err);
}

int fem_problem_set_source(fem_problem *p, int load, double q_w_m3, hb_error *err) {
  return set_value(p, load, FEM_LOAD_SOURCE, q_w_m3, "source q_w_m3", err);
}

int fem_problem_set_node_power(fem_problem *p, int load, double power_w, hb_error *err) {
  return set_value(p, load, FEM_LOAD_NODE_POWER, power_w, "node power_w", err);
}

int fem_problem_set_radiation(fem_problem *p, int load, double emissivity, double t_amb_k,
                              hb_error *err) {
  fem_load *ld = load_of_kind(p, load, FEM_LOAD_RADIATION, err);
  if (!ld) return HB_ERR_VALUE;
  if (!(emissivity >= 0 && emissivity <= 1) || !(t_amb_k >= 0 && isfinite(t_amb_k)))
  {
    char m[200];
    snprintf(m, sizeof m, "radiation (load %d): emissivity %g not in [0, 1] or ambient %g K < 0 K",
             load, emissivity, t_amb_k);
    return set_fail(p, err, m);
  }
  ld->value = emissivity;
  ld->t_ref_k = t_amb_k;
  return HB_OK;
}

int fem_get_bc(const fem_problem *p, int i, fem_bc_info *bc, hb_error *err) {
  static const char *const kinds[] = {"source", "flux", "film", "radiation", "film_node",
                                      "node_power"};
  if (i < 0 || i >= p->nloads)
    return hb_fail(err, HB_ERR_VALUE, "fem_get_bc: no load %d (%d loads)", i, p->nloads);
  const fem_load *ld = &p->loads[i];
  *bc = (fem_bc_info){kinds[ld->kind], ld->kind == FEM_LOAD_NODE_POWER ? -1 : ld->target,
                      ld->value, ld->t_ref_k, ld->fn, ld->ctx, ld->node};
  return HB_OK;
}

int fem_get_material(const fem_problem *p, int part, fem_material *mat, hb_error *err) {
  HB_CALL(check_part(p, part, err));
  if (!p->mat[part].set)
    return hb_fail(err, HB_ERR_VALUE, "part '%s' has no material", mesh_part_name(p->m, part));
  *mat = p->mat[part].m;
  return HB_OK;
}
