/* Lumped nodes: extra unknowns T_n (index nn + n) with a heat capacity, coupled to surfaces
 * by films whose sink is T_n, and receiving power. For a film to node n on surface S
 *   R_i += h (int N_i N_j dA T_j - int N_i dA T_n)       (mesh node i of a face of S)
 *   R_n -= h (int N_j dA T_j - A T_n)                     (what the faces lose, n gains)
 * i.e. the weak form int_S h (T - T_n)(v - v_n) dA: symmetric tangent entries
 * h int N_i N_j dA, -h int N_i dA and h A (exact: linear in T). A node power P enters as
 * R_n -= P. Summed over all unknowns the film terms cancel (partition of unity): the node
 * couples energy conservatively. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fem/fem_impl.h"

static int check_node(const fem_problem *p, int node, const char *what, hb_error *err) {
  if (node < 0 || node >= p->nlumped)
    return hb_fail(err, HB_ERR_VALUE, "%s: lumped node %d does not exist (%d defined)", what,
                   node, p->nlumped);
  return HB_OK;
}

int fem_add_lumped_node(fem_problem *p, const char *name, double capacity_j_k,
                                int *index, hb_error *err) {
  if (index) *index = -1;
  if (!name || !*name || strlen(name) >= sizeof p->lumped[0].name)
    return hb_fail(err, HB_ERR_VALUE, "lumped node: name must have 1 to %zu characters",
                   sizeof p->lumped[0].name - 1);
  if (fem_find_lumped(p, name) >= 0)
    return hb_fail(err, HB_ERR_VALUE, "lumped node '%s' is defined twice", name);
  if (!(capacity_j_k >= 0 && isfinite(capacity_j_k)))
    return hb_fail(err, HB_ERR_VALUE, "lumped node '%s': capacity_j_k = %g must be >= 0", name,
                   capacity_j_k);
  if (p->nlumped == p->cap_lumped) {
    int cap = p->cap_lumped ? 2 * p->cap_lumped : 4;
    fem_lumped *q = hb_realloc(p->lumped, (size_t)cap, sizeof *q, err);
    if (!q) return HB_ERR_MEM;
    p->lumped = q;
    p->cap_lumped = cap;
  }
  fem_lumped *l = &p->lumped[p->nlumped];
  memset(l, 0, sizeof *l);
  snprintf(l->name, sizeof l->name, "%s", name);
  l->capacity_j_k = capacity_j_k;
  p->pattern_stale = 1; /* one more unknown */
  if (index) *index = p->nlumped;
  p->nlumped++;
  p->ndof = p->nn + p->nlumped;
  return HB_OK;
}

int fem_add_film_to_node(fem_problem *p, int surface, double h_w_m2k, int node,
                                 hb_error *err) {
  int ns = mesh_num_surfaces(p->m);
  if (surface < 0 || surface >= ns)
    return hb_fail(err, HB_ERR_VALUE, "fem: surface %d does not exist (mesh has %d surfaces)",
                   surface, ns);
  const char *name = mesh_surface_name(p->m, surface);
  char what[160];
  snprintf(what, sizeof what, "film to node on surface '%s'", name);
  HB_CALL(check_node(p, node, what, err));
  if (!(h_w_m2k >= 0 && isfinite(h_w_m2k)))
    return hb_fail(err, HB_ERR_VALUE, "%s: h = %g W/m2K must be >= 0", what, h_w_m2k);
  fem_load ld = {FEM_LOAD_FILM_NODE, surface, h_w_m2k, 0.0, NULL, NULL, node};
  HB_CALL(fem_push_load(p, &ld, err));
  p->pattern_stale = 1; /* new couplings */
  return HB_OK;
}

int fem_add_node_power(fem_problem *p, int node, double power_w, hb_error *err) {
  HB_CALL(check_node(p, node, "node power", err));
  if (!isfinite(power_w))
    return hb_fail(err, HB_ERR_VALUE, "power into lumped node '%s': %g W is not finite",
                   p->lumped[node].name, power_w);
  fem_load ld = {FEM_LOAD_NODE_POWER, -1, power_w, 0.0, NULL, NULL, node};
  return fem_push_load(p, &ld, err);
}

int fem_num_lumped(const fem_problem *p) { return p ? p->nlumped : 0; }
hb_int fem_num_dofs(const fem_problem *p) { return p ? p->ndof : 0; }

const char *fem_lumped_name(const fem_problem *p, int node) {
  return p && node >= 0 && node < p->nlumped ? p->lumped[node].name : NULL;
}

double fem_lumped_capacity(const fem_problem *p, int node) {
  return p && node >= 0 && node < p->nlumped ? p->lumped[node].capacity_j_k : NAN;
}

int fem_find_lumped(const fem_problem *p, const char *name) {
  if (!p || !name) return -1;
  for (int i = 0; i < p->nlumped; i++)
    if (strcmp(p->lumped[i].name, name) == 0) return i;
  return -1;
}

double fem_lumped_temp(const fem_problem *p, const double *temp_k, int node) {
  return p && temp_k && node >= 0 && node < p->nlumped ? temp_k[p->nn + node] : NAN;
}

double fem_lumped_film_heat(const fem_problem *p, int node, const double *temp_k) {
  if (!p || node < 0 || node >= p->nlumped) return NAN;
  double q = 0;
  for (int i = 0; i < p->nloads; i++)
    if (p->loads[i].kind == FEM_LOAD_FILM_NODE && p->loads[i].node == node)
      q -= fem_lumped_film_power(p, &p->loads[i], temp_k);
  return q;
}

void fem_lumped_free(fem_problem *p) {
  free(p->lumped);
  p->lumped = NULL;
  p->nlumped = p->cap_lumped = 0;
}

/* One face: fe_i = h (mm T_e - ni T_n); returns int h (T - T_n) dA (outflow, W). */
static double face_film(const fem_problem *p, const fem_load *ld, hb_int c, int f,
                        const double *T, double mm[4][4], double ni[4], double fe[4],
                        double se[4]) {
  double X[8][3];
  const hb_int *n = mesh_cells(p->m) + 8 * c;
  const int *lf = MESH_HEX_FACE[f];
  fem_cell_gather(p, c, NULL, X, NULL);
  fem_face_mass(&p->ref, X, f, mm, ni);
  double h = ld->value, tn = T[p->nn + ld->node], out = 0;
  for (int i = 0; i < 4; i++) {
    double r = -ni[i] * tn, s = fabs(r);
    for (int j = 0; j < 4; j++) {
      double t = mm[i][j] * T[n[lf[j]]];
      r += t;
      s += fabs(t);
    }
    fe[i] = h * r;
    if (se) se[i] = h * s;
    out += fe[i];
  }
  return out;
}

double fem_lumped_film_power(const fem_problem *p, const fem_load *ld, const double *T) {
  hb_int nf;
  const hb_int *fc;
  const int *ff;
  mesh_surface_faces(p->m, ld->target, &nf, &fc, &ff);
  double sum = 0, mm[4][4], ni[4], fe[4];
  for (hb_int j = 0; j < nf; j++) sum -= face_film(p, ld, fc[j], ff[j], T, mm, ni, fe, NULL);
  return sum;
}

/* Tangent of one face: h mm among the face nodes, -h ni against the node, h A on it. */
static void scatter_face(const fem_problem *p, const fem_load *ld, hb_int c, int f,
                         double mm[4][4], double ni[4], hb_int diag, double *Kx) {
  const hb_int *n = mesh_cells(p->m) + 8 * c;
  const int *lf = MESH_HEX_FACE[f];
  const hb_int *map = p->cellmap + FEM_NPAIR * c;
  double h = ld->value, area = 0;
  hb_int row = p->nn + ld->node;
  for (int i = 0; i < 4; i++) {
    for (int k = i; k < 4; k++) {
      int a = lf[i], b = lf[k];
      Kx[map[fem_sym_index(a, b)]] += (a != b && n[a] == n[b]) ? 2 * h * mm[i][k] : h * mm[i][k];
    }
    Kx[fem_pattern_find(p, row, n[lf[i]])] -= h * ni[i];
    area += ni[i];
  }
  Kx[diag] += h * area;
}

int fem_lumped_assemble_film(const fem_problem *p, const fem_load *ld, const double *T,
                             double *R, double *S, double *Kx, double *power_scale,
                             hb_error *err) {
  hb_int nf, row = p->nn + ld->node;
  const hb_int *fc;
  const int *ff;
  mesh_surface_faces(p->m, ld->target, &nf, &fc, &ff);
  hb_int diag = Kx ? fem_pattern_find(p, row, row) : -1;
  if (Kx && diag < 0)
    return hb_fail(err, HB_ERR_LIB, "fem: lumped node '%s' is not in the matrix pattern",
                   p->lumped[ld->node].name);
  const hb_int *cells = mesh_cells(p->m);
  for (hb_int j = 0; j < nf; j++) {
    double mm[4][4], ni[4], fe[4], se[4];
    double out = face_film(p, ld, fc[j], ff[j], T, mm, ni, fe, se);
    const int *lf = MESH_HEX_FACE[ff[j]];
    for (int i = 0; i < 4; i++) {
      hb_int a = cells[8 * fc[j] + lf[i]];
      R[a] += fe[i];
      if (S) {
        S[a] += se[i];
        S[row] += se[i];
      }
      *power_scale += fabs(fe[i]);
    }
    R[row] -= out;
    if (Kx) scatter_face(p, ld, fc[j], ff[j], mm, ni, diag, Kx);
  }
  return HB_OK;
}

void fem_lumped_links(const fem_problem *p, void (*join)(hb_int a, hb_int b, void *ctx),
                      void *ctx) {
  const hb_int *cells = mesh_cells(p->m);
  for (int i = 0; i < p->nloads; i++) {
    const fem_load *ld = &p->loads[i];
    if (ld->kind != FEM_LOAD_FILM_NODE || !(ld->value > 0)) continue;
    hb_int nf;
    const hb_int *fc;
    const int *ff;
    mesh_surface_faces(p->m, ld->target, &nf, &fc, &ff);
    for (hb_int j = 0; j < nf; j++)
      join(cells[8 * fc[j] + MESH_HEX_FACE[ff[j]][0]], p->nn + ld->node, ctx);
  }
}

/* Marks in stamp (value node) the mesh nodes of node's film faces; counts or lists them. */
static void visit_node(const fem_problem *p, int node, hb_int *stamp, hb_int *count,
                       hb_int *fill, int *list) {
  const hb_int *cells = mesh_cells(p->m);
  for (int i = 0; i < p->nloads; i++) {
    const fem_load *ld = &p->loads[i];
    if (ld->kind != FEM_LOAD_FILM_NODE || ld->node != node) continue;
    hb_int nf;
    const hb_int *fc;
    const int *ff;
    mesh_surface_faces(p->m, ld->target, &nf, &fc, &ff);
    for (hb_int j = 0; j < nf; j++)
      for (int k = 0; k < 4; k++) {
        hb_int a = cells[8 * fc[j] + MESH_HEX_FACE[ff[j]][k]];
        if (stamp[a] == node) continue;
        stamp[a] = node;
        if (count) count[a + 1]++;
        if (list) list[fill[a]++] = node;
      }
  }
}

int fem_lumped_node_lists(const fem_problem *p, hb_int **start, int **list, hb_error *err) {
  hb_int nn = p->nn;
  hb_int *s = hb_calloc((size_t)nn + 1, sizeof *s, err);
  hb_int *stamp = hb_calloc((size_t)nn, sizeof *stamp, err);
  hb_int *fill = hb_calloc((size_t)nn, sizeof *fill, err);
  int *l = NULL, rc = HB_OK;
  if (!s || !stamp || !fill) {
    rc = HB_ERR_MEM;
    goto done;
  }
  for (hb_int i = 0; i < nn; i++) stamp[i] = -1;
  for (int n = 0; n < p->nlumped; n++) visit_node(p, n, stamp, s, NULL, NULL);
  for (hb_int i = 0; i < nn; i++) s[i + 1] += s[i];
  l = hb_calloc((size_t)(s[nn] > 0 ? s[nn] : 1), sizeof *l, err);
  if (!l) {
    rc = HB_ERR_MEM;
    goto done;
  }
  for (hb_int i = 0; i < nn; i++) {
    stamp[i] = -1;
    fill[i] = s[i];
  }
  for (int n = 0; n < p->nlumped; n++) visit_node(p, n, stamp, NULL, fill, l);
  *start = s;
  *list = l;
  s = NULL;
  l = NULL;
done:
  free(s);
  free(l);
  free(stamp);
  free(fill);
  return rc;
}
