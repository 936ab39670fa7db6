/* CHOLMOD for the fem solvers: the matrix in the problem's pattern, symbolic analysis once
 * per problem and options, numeric factorisation, solve; errors name the node. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fem/fem_impl.h"

static hb_int first_nonfinite(hb_int n, const double *v) {
  for (hb_int i = 0; i < n; i++)
    if (!isfinite(v[i])) return i;
  return -1;
}

int fem_node_error(const fem_problem *p, hb_int node, int code, const char *what,
                   hb_error *err) {
  if (node >= p->nn)
    return hb_fail(err, code, "%s at lumped node '%s'", what, p->lumped[node - p->nn].name);
  const double *x = mesh_coords(p->m) + 3 * node;
  return hb_fail(err, code, "%s at node %lld (%g, %g, %g)", what, (long long)node, x[0], x[1],
                 x[2]);
}

/* ---- CHOLMOD ----------------------------------------------------------------------- */

int fem_chol_matrix(fem_problem *p, hb_error *err) {
  if (p->A) return HB_OK;
  p->A = cholmod_l_allocate_sparse((size_t)p->ndof, (size_t)p->ndof, (size_t)p->nnz, 1, 1, -1,
                                   CHOLMOD_REAL, &p->cc);
  if (!p->A) return hb_fail(err, HB_ERR_MEM, "cholmod: cannot allocate the %lld x %lld matrix",
                            (long long)p->ndof, (long long)p->ndof);
  memcpy(p->A->p, p->colptr, ((size_t)p->ndof + 1) * sizeof(hb_int));
  memcpy(p->A->i, p->rowidx, (size_t)p->nnz * sizeof(hb_int));
  return HB_OK;
}

static const char *ordering_name(int o) {
  switch (o) {
  case CHOLMOD_NATURAL: return "natural";
  case CHOLMOD_GIVEN: return "given";
  case CHOLMOD_AMD: return "amd";
  case CHOLMOD_METIS: return "metis";
  case CHOLMOD_NESDIS: return "nesdis";
  case CHOLMOD_COLAMD: return "colamd";
  case CHOLMOD_POSTORDERED: return "postordered";
  default: return "?";
  }
}

static void set_ordering(cholmod_common *cc, int ordering) {
  static const int method[] = {CHOLMOD_METIS, CHOLMOD_AMD, CHOLMOD_METIS, CHOLMOD_NESDIS};
  cc->postorder = 1;
  if (ordering == FEM_ORDER_CHOLMOD) {
    cc->nmethods = 0;
    return;
  }
  cc->nmethods = 1;
  cc->method[0].ordering = method[ordering];
}

static int cholmod_failed(const fem_problem *p, const char *what, hb_error *err) {
  int s = p->cc.status;
  return hb_fail(err, s == CHOLMOD_OUT_OF_MEMORY ? HB_ERR_MEM : HB_ERR_LIB,
                 "cholmod %s failed (status %d)", what, s);
}

/* ---- the ordering cache ------------------------------------------------------------
 * order_<key>.bin: magic, key, n, the ordering CHOLMOD selected, the permutation (n int64),
 * a hash of the permutation. */
#define ORDER_MAGIC "HBORDER1"

int fem_set_ordering_cache(fem_problem *p, const char *dir, hb_error *err) {
  p->order_dir[0] = 0;
  if (!dir || !dir[0]) return HB_OK;
  if (strlen(dir) >= sizeof p->order_dir - 64)
    return hb_fail(err, HB_ERR_VALUE, "ordering cache: directory name too long");
  snprintf(p->order_dir, sizeof p->order_dir, "%s", dir);
  return HB_OK;
}

static uint64_t pattern_key(const fem_problem *p, int ordering, int factor) {
  uint64_t h = hb_fnv1a(0, ORDER_MAGIC, 8);
  int64_t n = p->ndof;
  int opt[2] = {ordering, factor};
  h = hb_fnv1a(h, &n, sizeof n);
  h = hb_fnv1a(h, opt, sizeof opt);
  h = hb_fnv1a(h, p->colptr, ((size_t)p->ndof + 1) * sizeof *p->colptr);
  return hb_fnv1a(h, p->rowidx, (size_t)p->nnz * sizeof *p->rowidx);
}

static void order_path(const fem_problem *p, uint64_t key, char *path, size_t size) {
  snprintf(path, size, "%s/order_%016llx.bin", p->order_dir, (unsigned long long)key);
}

/* 1 when path holds a permutation of 0..n-1 for key (into perm, its ordering in *method). */
static int read_order(const char *path, uint64_t key, hb_int n, hb_int *perm, int *method) {
  FILE *f = fopen(path, "rb");
  if (!f) return 0;
  char magic[8];
  uint64_t k = 0, h = 0;
  int64_t nn = 0;
  int32_t m = 0;
  int ok = fread(magic, 8, 1, f) == 1 && !memcmp(magic, ORDER_MAGIC, 8) &&
           fread(&k, sizeof k, 1, f) == 1 && k == key && fread(&nn, sizeof nn, 1, f) == 1 &&
           nn == n && fread(&m, sizeof m, 1, f) == 1 &&
           fread(perm, sizeof *perm, (size_t)n, f) == (size_t)n &&
           fread(&h, sizeof h, 1, f) == 1 && fgetc(f) == EOF;
  fclose(f);
  if (!ok || h != hb_fnv1a(key, perm, (size_t)n * sizeof *perm)) return 0;
  unsigned char *seen = calloc((size_t)n, 1);
  for (hb_int i = 0; ok && seen && i < n; i++) {
    ok = perm[i] >= 0 && perm[i] < n && !seen[perm[i]];
    if (ok) seen[perm[i]] = 1;
  }
  ok = ok && seen;
  free(seen);
  *method = m;
  return ok;
}

/* Writes the analysis's permutation (creating dir) through hb_out; a failure only loses the
 * cache (nothing half-written is left under the final name). */
static void write_order(const char *dir, const char *path, uint64_t key, hb_int n,
                        const hb_int *perm, int method) {
  hb_error e;
  hb_out o;
  if (hb_mkdir_p(dir, &e) < 0 || hb_out_open(&o, path, &e) < 0) return;
  int64_t nn = n;
  int32_t m = method;
  uint64_t h = hb_fnv1a(key, perm, (size_t)n * sizeof *perm);
  int ok = fwrite(ORDER_MAGIC, 8, 1, o.f) == 1 && fwrite(&key, sizeof key, 1, o.f) == 1 &&
           fwrite(&nn, sizeof nn, 1, o.f) == 1 && fwrite(&m, sizeof m, 1, o.f) == 1 &&
           fwrite(perm, sizeof *perm, (size_t)n, o.f) == (size_t)n &&
           fwrite(&h, sizeof h, 1, o.f) == 1;
  if (ok) hb_out_commit(&o, &e);
  else hb_out_abort(&o);
}

/* The analysis with the cached permutation when there is one (1), else 0 and p->L NULL. */
static int analyze_cached(fem_problem *p, uint64_t key, const char *path) {
  hb_int *perm = malloc((size_t)p->ndof * sizeof *perm);
  int method = 0, used = perm && read_order(path, key, p->ndof, perm, &method);
  if (used) {
    p->cc.postorder = 1;
    p->cc.nmethods = 1;
    p->cc.method[0].ordering = CHOLMOD_GIVEN;
    p->L = cholmod_l_analyze_p(p->A, perm, NULL, 0, &p->cc);
    used = p->L && p->cc.status >= 0;
    if (used) p->L_ordering_name = ordering_name(method);
    else cholmod_l_free_factor(&p->L, &p->cc);
  }
  free(perm);
  return used;
}

int fem_chol_analyze(fem_problem *p, int ordering, int factor, fem_stats *st, hb_error *err) {
  if (p->L && p->L_ordering == ordering && p->L_factor == factor) return HB_OK;
  double t0 = hb_time_s();
  cholmod_l_free_factor(&p->L, &p->cc);
  p->L_numeric = 0;
  p->L_ordering = p->L_factor = -1;
  p->cc.supernodal = factor == FEM_FACTOR_SIMPLICIAL ? CHOLMOD_SIMPLICIAL : CHOLMOD_SUPERNODAL;
  char path[4200];
  uint64_t key = 0;
  int cached = 0;
  if (p->order_dir[0]) {
    key = pattern_key(p, ordering, factor);
    order_path(p, key, path, sizeof path);
    cached = analyze_cached(p, key, path);
  }
  if (!cached) {
    set_ordering(&p->cc, ordering);
    p->L = cholmod_l_analyze(p->A, &p->cc);
    if (!p->L || p->cc.status < 0) return cholmod_failed(p, "analysis", err);
    int method = p->cc.method[p->cc.selected].ordering;
    p->L_ordering_name = ordering_name(method);
    if (p->order_dir[0] && p->L->Perm) write_order(p->order_dir, path, key, p->ndof, p->L->Perm, method);
  }
  st->ordering_cached += cached;
  p->L_ordering = ordering;
  p->L_factor = factor;
  p->L_flops = p->cc.fl;
  p->L_lnz = p->cc.lnz;
  st->analyses++;
  st->t_analysis_s += hb_time_s() - t0;
  return HB_OK;
}

int fem_chol_factorize(fem_problem *p, fem_stats *st, hb_error *err) {
  hb_int bad = first_nonfinite(p->nnz, p->A->x);
  if (bad >= 0) {
    hb_int j = 0;
    while (p->colptr[j + 1] <= bad) j++;
    return fem_node_error(p, j, HB_ERR_NUMERIC, "tangent matrix is not finite", err);
  }
  double t0 = hb_time_s();
  int ok = cholmod_l_factorize(p->A, p->L, &p->cc);
  st->t_factor_s += hb_time_s() - t0;
  st->factorizations++;
  if (p->cc.status == CHOLMOD_NOT_POSDEF) {
    hb_int col = (hb_int)p->L->minor;
    hb_int node = p->L->Perm ? ((const hb_int *)p->L->Perm)[col] : col;
    char what[160];
    snprintf(what, sizeof what,
             "tangent matrix not positive definite (factor column %lld of %lld)",
             (long long)col, (long long)p->ndof);
    return fem_node_error(p, node, HB_ERR_NUMERIC, what, err);
  }
  if (!ok || p->cc.status < 0) return cholmod_failed(p, "factorisation", err);
  p->L_numeric = 1;
  return HB_OK;
}

int fem_chol_solve(fem_problem *p, cholmod_dense **X, cholmod_dense **Y, cholmod_dense **E,
                   const double *b, double *x, hb_error *err) {
  cholmod_dense B = {(size_t)p->ndof, 1, (size_t)p->ndof, (size_t)p->ndof, (void *)b, NULL,
                     CHOLMOD_REAL, CHOLMOD_DOUBLE};
  if (!cholmod_l_solve2(CHOLMOD_A, p->L, &B, NULL, X, NULL, Y, E, &p->cc))
    return cholmod_failed(p, "solve", err);
  memcpy(x, (*X)->x, (size_t)p->ndof * sizeof *x);
  return HB_OK;
}

