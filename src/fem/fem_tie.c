/* The tie block of the AMG preconditioner (fem_amg.c): an exact solve on the nodes that stiff
 * surface pairs (bonded interfaces, h up to 1e8 W/m2K) dominate.
 *
 * A stiff pair makes every field whose two sides differ along the interface expensive.
 * BoomerAMG's coarse levels do not represent the fields continuous across a non-conforming
 * tie, so PCG's rate fell with h (bonded medium ABB: 20 iterations at 1e5 W/m2K, 137 at
 * 1e8). The stiffness sits in the rows of the interface's nodes: the tie block K_II, the
 * tangent restricted to the nodes whose surface pairs carry at least as much of their
 * diagonal as everything else. K_II is a surface's matrix (two layers of nodes along the
 * interfaces), cheap to factorise by CHOLMOD, and its exact solve S = K_II^-1 (zero
 * elsewhere) is the smoother of a symmetric multiplicative sweep around the V-cycle V of
 * the whole tangent:
 *   z = S r;  z += V (r - K z);  z += S (r - K z).
 * Its error operator (I - S K)(I - V K)(I - S K) is K-self-adjoint, so the sweep
 * preconditions CG; PCG still solves the unchanged K, so the answer does not move, only the
 * iteration count (results/bench/mesh.md). Interpolating the tied nodes out of the hierarchy
 * instead (slave = lumped mortar projection of the master face, ccx's *TIE as a
 * preconditioner) was tried first and was worse than nothing: the penalty's kernel is the
 * consistent projection M_SS^-1 M_SM, and the lumped one misses it by h dx / k ~ 1e3 in
 * energy on mesh-scale modes. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fem/fem_impl.h"

/* A node is in the block when its surface pairs' share of its diagonal is at least this
 * multiple of the rest (conduction, films). On the bonded medium ABB (PCG iterations):
 * 100: 65, 10: 46, 1: 20, 0.1: 20 (results/bench/mesh.md). A gap pair at 1e3-1e5 W/m2K on
 * mm cells stays below it. */
#define TIE_DOMINANCE 1.0

struct fem_tie {
  hb_int nn, nb;
  hb_int *node;                 /* nb: the block's mesh nodes, ascending */
  hb_int *rstart, *rcol, *rsrc; /* their rows of the mesh block: columns, positions in p->A->x */
  hb_int *bsrc;                 /* per entry of Kb its position in p->A->x */
  cholmod_common cc;            /* the block's own (the tangent's factor keeps its settings) */
  int cc_started;
  cholmod_sparse *Kb; /* K_II, lower */
  cholmod_factor *F;
  cholmod_dense *B, *X, *Y, *E; /* solve right-hand side, solution and workspace */
};

void fem_tie_free(fem_tie **pt) {
  if (!pt || !*pt) return;
  fem_tie *t = *pt;
  if (t->cc_started) {
    cholmod_l_free_sparse(&t->Kb, &t->cc);
    cholmod_l_free_factor(&t->F, &t->cc);
    cholmod_l_free_dense(&t->B, &t->cc);
    cholmod_l_free_dense(&t->X, &t->cc);
    cholmod_l_free_dense(&t->Y, &t->cc);
    cholmod_l_free_dense(&t->E, &t->cc);
    cholmod_l_finish(&t->cc);
  }
  free(t->node), free(t->rstart), free(t->rcol), free(t->rsrc), free(t->bsrc);
  free(t);
  *pt = NULL;
}

hb_int fem_tie_nodes(const fem_tie *t) { return t->nb; }

/* pd[i] = sum over the surface pairs' overlaps of their diagonal at mesh node i. */
static void pair_diagonal(const fem_problem *p, double *pd) {
  for (int k = 0; k < p->npairs; k++) {
    const fem_surf_pair *sp = &p->pairs[k];
    for (hb_int s = 0; s < sp->nseg; s++)
      for (int l = 0; l < 8; l++) {
        hb_int i = sp->seg[s].node[l];
        if (i >= 0 && i < p->nn) pd[i] += sp->seg[s].Ke[fem_sym_index(l, l)];
      }
  }
}

/* The block's nodes (pos: mesh node -> block index or -1). */
static int select_nodes(fem_tie *t, const fem_problem *p, hb_int *pos, hb_error *err) {
  hb_int nn = p->nn;
  double *pd = calloc((size_t)nn, sizeof *pd);
  if (!pd) return hb_fail(err, HB_ERR_MEM, "amg: no memory for the tie block");
  pair_diagonal(p, pd);
  const double *Ax = p->A->x;
  t->nb = 0;
  for (hb_int i = 0; i < nn; i++) {
    double rest = Ax[p->colptr[i]] - pd[i];
    pos[i] = pd[i] > 0 && pd[i] >= TIE_DOMINANCE * fmax(rest, 0) ? t->nb++ : -1;
  }
  free(pd);
  if (t->nb == 0) return HB_OK;
  t->node = malloc((size_t)t->nb * sizeof *t->node);
  if (!t->node) return hb_fail(err, HB_ERR_MEM, "amg: no memory for the tie block");
  for (hb_int i = 0; i < nn; i++)
    if (pos[i] >= 0) t->node[pos[i]] = i;
  return HB_OK;
}

/* The block nodes' full rows of the mesh block (the lower CSC mirrored), and K_II's lower
 * pattern with the positions of its values in p->A->x. */
static int build_rows(fem_tie *t, const fem_problem *p, const hb_int *pos, hb_error *err) {
  hb_int nn = p->nn, nb = t->nb, nk = 0;
  t->rstart = calloc((size_t)nb + 1, sizeof *t->rstart);
  hb_int *fill = calloc((size_t)nb + 1, sizeof *fill);
  if (!t->rstart || !fill) {
    free(fill);
    return hb_fail(err, HB_ERR_MEM, "amg: no memory for the tie block");
  }
  for (hb_int j = 0; j < nn; j++)
    for (hb_int k = p->colptr[j]; k < p->colptr[j + 1]; k++) {
      hb_int i = p->rowidx[k];
      if (i >= nn) continue;
      if (pos[i] >= 0) t->rstart[pos[i] + 1]++;
      if (i != j && pos[j] >= 0) t->rstart[pos[j] + 1]++;
      nk += pos[i] >= 0 && pos[j] >= 0;
    }
  for (hb_int b = 0; b < nb; b++) t->rstart[b + 1] += t->rstart[b];
  t->rcol = malloc(((size_t)t->rstart[nb] + 1) * sizeof *t->rcol);
  t->rsrc = malloc(((size_t)t->rstart[nb] + 1) * sizeof *t->rsrc);
  t->bsrc = malloc(((size_t)nk + 1) * sizeof *t->bsrc);
  t->Kb =
      cholmod_l_allocate_sparse((size_t)nb, (size_t)nb, (size_t)nk, 1, 1, -1, CHOLMOD_REAL, &t->cc);
  if (!t->rcol || !t->rsrc || !t->bsrc || !t->Kb) {
    free(fill);
    return hb_fail(err, HB_ERR_MEM, "amg: no memory for the tie block");
  }
  hb_int *Kp = t->Kb->p, *Ki = t->Kb->i, e = 0;
  /* K_II's columns in block order = mesh order (pos is increasing), rows sorted */
  for (hb_int j = 0; j < nn; j++) {
    if (pos[j] >= 0) Kp[pos[j]] = e;
    for (hb_int k = p->colptr[j]; k < p->colptr[j + 1]; k++) {
      hb_int i = p->rowidx[k];
      if (i >= nn) continue;
      if (pos[i] >= 0) {
        hb_int q = t->rstart[pos[i]] + fill[pos[i]]++;
        t->rcol[q] = j, t->rsrc[q] = k;
      }
      if (i != j && pos[j] >= 0) {
        hb_int q = t->rstart[pos[j]] + fill[pos[j]]++;
        t->rcol[q] = i, t->rsrc[q] = k;
      }
      if (pos[i] >= 0 && pos[j] >= 0) Ki[e] = pos[i], t->bsrc[e++] = k;
    }
  }
  Kp[nb] = e;
  free(fill);
  return HB_OK;
}

int fem_tie_build(const fem_problem *p, fem_tie **out, hb_error *err) {
  *out = NULL;
  if (p->npairs == 0 || p->nn == 0) return HB_OK;
  fem_tie *t = calloc(1, sizeof *t);
  hb_int *pos = malloc((size_t)p->nn * sizeof *pos);
  int rc = !t || !pos ? hb_fail(err, HB_ERR_MEM, "amg: no memory for the tie block") : HB_OK;
  if (rc == HB_OK) {
    t->nn = p->nn;
    cholmod_l_start(&t->cc);
    t->cc_started = 1;
    t->cc.print = 0;
    /* a surface's small factor: simplicial, no BLAS calls per solve (as fast as supernodal
     * on the bonded medium ABB) */
    t->cc.supernodal = CHOLMOD_SIMPLICIAL;
    rc = select_nodes(t, p, pos, err);
  }
  if (rc == HB_OK && t->nb > 0) rc = build_rows(t, p, pos, err);
  if (rc == HB_OK && t->nb > 0) {
    t->F = cholmod_l_analyze(t->Kb, &t->cc);
    if (!t->F) rc = hb_fail(err, HB_ERR_LIB, "amg: CHOLMOD cannot analyse the tie block");
  }
  free(pos);
  if (rc == HB_OK && t && t->nb > 0)
    *out = t;
  else
    fem_tie_free(&t);
  return rc;
}

int fem_tie_factorize(fem_tie *t, const fem_problem *p, hb_error *err) {
  const double *Ax = p->A->x;
  double *Kx = t->Kb->x;
  hb_int nk = ((hb_int *)t->Kb->p)[t->nb];
  for (hb_int e = 0; e < nk; e++) Kx[e] = Ax[t->bsrc[e]];
  if (!cholmod_l_factorize(t->Kb, t->F, &t->cc) || t->cc.status != CHOLMOD_OK)
    return hb_fail(err, HB_ERR_LIB,
                   "amg: the tie block (%lld nodes) is not positive definite (CHOLMOD status "
                   "%d)",
                   (long long)t->nb, t->cc.status);
  if (!t->B) t->B = cholmod_l_zeros((size_t)t->nb, 1, CHOLMOD_REAL, &t->cc);
  if (!t->B) return hb_fail(err, HB_ERR_MEM, "amg: no memory for the tie block");
  return HB_OK;
}

int fem_tie_solve_add(fem_tie *t, const fem_problem *p, const double *r, double *z, int zero,
                      hb_error *err) {
  const double *Ax = p->A->x;
  double *b = t->B->x;
  for (hb_int q = 0; q < t->nb; q++) {
    double res = r[t->node[q]];
    if (!zero)
      for (hb_int e = t->rstart[q]; e < t->rstart[q + 1]; e++)
        res -= Ax[t->rsrc[e]] * z[t->rcol[e]];
    b[q] = res;
  }
  if (!cholmod_l_solve2(CHOLMOD_A, t->F, t->B, NULL, &t->X, NULL, &t->Y, &t->E, &t->cc))
    return hb_fail(err, HB_ERR_LIB, "amg: the tie block's solve failed");
  const double *x = t->X->x;
  for (hb_int q = 0; q < t->nb; q++) z[t->node[q]] += x[q];
  return HB_OK;
}

void fem_tie_residual(const fem_tie *t, const fem_problem *p, const double *r, const double *z,
                      double *rr) {
  const double *Ax = p->A->x;
  memcpy(rr, r, (size_t)t->nn * sizeof *rr);
  for (hb_int q = 0; q < t->nb; q++) {
    double zq = z[t->node[q]];
    for (hb_int e = t->rstart[q]; e < t->rstart[q + 1]; e++) rr[t->rcol[e]] -= Ax[t->rsrc[e]] * zq;
  }
}
