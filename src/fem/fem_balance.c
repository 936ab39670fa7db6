/* Energy balance: the power of every load integrated from the load itself at a temperature
 * field (2x2x2 Gauss in cells, 2x2 on faces), not taken from the residual:
 *   source  P = int q_v dV           flux       P = int q_s dA
 *   film    P = -int h (T - T_s) dA  radiation  P = -int eps sigma (T^4 - T_amb^4) dA
 * At a converged solution sum_i P_i = sum_a R_a (partition of unity) ~ 0. Surface pairs are
 * internal transfers: reported (leaving A, entering B, each summed over its own side's
 * nodes) but not part of in/out; their sum over both sides cancels. Lumped nodes: a node
 * power P is in; a film to a node is internal too (what the faces lose the node gains) and
 * is reported as node_film_w. */
#include <math.h>

#include "fem/fem_impl.h"

static double source_power(const fem_problem *p, const fem_load *ld, hb_error *err) {
  const int *cp = mesh_cell_parts(p->m);
  double sum = 0;
  for (hb_int c = 0; c < p->nc; c++) {
    if (cp[c] != ld->target) continue;
    double X[8][3], fe[8], pw;
    fem_cell_gather(p, c, NULL, X, NULL);
    if (fem_load_cell(p, ld, c, X, fe, &pw, err) < 0) return NAN;
    sum += pw;
  }
  return sum;
}

static double face_power(const fem_problem *p, const fem_load *ld, const double *T,
                         hb_error *err) {
  hb_int nf;
  const hb_int *fc;
  const int *ff;
  mesh_surface_faces(p->m, ld->target, &nf, &fc, &ff);
  double sum = 0;
  int bad = 0;
  for (hb_int j = 0; j < nf; j++) {
    double X[8][3], Te[8], fe[4], pw;
    fem_cell_gather(p, fc[j], T, X, Te);
    if (fem_load_face(p, ld, fc[j], ff[j], X, Te, fe, NULL, &pw, &bad, err) < 0) return NAN;
    sum += pw;
  }
  return sum;
}

static double load_power(const fem_problem *p, const fem_load *ld, const double *T) {
  hb_error err;
  switch (ld->kind) {
  case FEM_LOAD_SOURCE: return source_power(p, ld, &err);
  case FEM_LOAD_FILM_NODE: return fem_lumped_film_power(p, ld, T);
  case FEM_LOAD_NODE_POWER: return ld->value;
  default: return face_power(p, ld, T, &err);
  }
}

static int is_in(int kind) {
  return kind == FEM_LOAD_SOURCE || kind == FEM_LOAD_FLUX || kind == FEM_LOAD_NODE_POWER;
}

void fem_balance_in_out(const fem_problem *p, const double *T, double *in_w, double *out_w) {
  double in = 0, out = 0;
  for (int i = 0; i < p->nloads; i++) {
    const fem_load *ld = &p->loads[i];
    if (ld->kind == FEM_LOAD_FILM_NODE) continue;
    double pw = load_power(p, ld, T);
    if (is_in(ld->kind))
      in += pw;
    else
      out -= pw;
  }
  *in_w = in;
  *out_w = out;
}

double fem_load_power(const fem_problem *p, int i, const double *temp_k, const char **name,
                    const char **kind) {
  static const char *kinds[] = {"source", "flux", "film", "radiation", "film_node",
                                "node_power"};
  if (name) *name = NULL;
  if (kind) *kind = NULL;
  if (!p || i < 0 || i >= p->nloads) return NAN;
  const fem_load *ld = &p->loads[i];
  if (name) *name = fem_load_name(p, ld);
  if (kind) *kind = kinds[ld->kind];
  return load_power(p, ld, temp_k);
}

void fem_energy_balance(const fem_problem *p, const double *temp_k, fem_stats *st) {
  double by_kind[6] = {0, 0, 0, 0, 0, 0}, pos = 0, neg = 0;
  for (int i = 0; i < p->nloads; i++) {
    const fem_load *ld = &p->loads[i];
    double pw = load_power(p, ld, temp_k);
    by_kind[ld->kind] += pw;
    if (ld->kind == FEM_LOAD_FILM_NODE) continue; /* internal */
    if (pw > 0)
      pos += pw;
    else
      neg -= pw;
    if (isnan(pw)) pos = NAN;
  }
  st->source_w = by_kind[FEM_LOAD_SOURCE];
  st->flux_w = by_kind[FEM_LOAD_FLUX];
  st->film_w = -by_kind[FEM_LOAD_FILM];
  st->radiation_w = -by_kind[FEM_LOAD_RADIATION];
  st->node_power_w = by_kind[FEM_LOAD_NODE_POWER];
  st->node_film_w = -by_kind[FEM_LOAD_FILM_NODE];
  st->power_in_w = st->source_w + st->flux_w + st->node_power_w;
  st->power_out_w = st->film_w + st->radiation_w;
  double scale = pos > neg ? pos : neg;
  if (isnan(pos)) scale = NAN;
  st->imbalance_rel = scale > 0 ? (st->power_in_w - st->power_out_w) / scale
                      : (scale == 0 ? 0.0 : NAN);
  st->pair_w = st->pair_mismatch_w = 0;
  for (int i = 0; i < p->npairs; i++) {
    double into_b, out_a = fem_pair_power(p, i, temp_k, &into_b);
    st->pair_w += out_a;
    st->pair_mismatch_w += fabs(out_a - into_b);
  }
}
