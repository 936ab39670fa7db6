/* fem problem: creation, materials and the checks done before a solve (loads: fem_load.c). */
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

static int check_cell_nodes(const fem_problem *p, hb_error *err) {
  const hb_int *cells = mesh_cells(p->m);
  for (hb_int i = 0; i < 8 * p->nc; i++)
    if (cells[i] < 0 || cells[i] >= p->nn)
      return hb_fail(err, HB_ERR_MESH, "fem: cell %lld refers to node %lld of %lld",
                     (long long)(i / 8), (long long)cells[i], (long long)p->nn);
  return HB_OK;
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
  HB_TRY(check_cell_nodes(p, err)); /* the pattern itself is built when first needed */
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
  HB_CALL(fem_check_part(p, part, err));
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

int fem_get_material(const fem_problem *p, int part, fem_material *mat, hb_error *err) {
  HB_CALL(fem_check_part(p, part, err));
  if (!p->mat[part].set)
    return hb_fail(err, HB_ERR_VALUE, "part '%s' has no material", mesh_part_name(p->m, part));
  *mat = p->mat[part].m;
  return HB_OK;
}
