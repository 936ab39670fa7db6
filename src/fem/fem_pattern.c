/* Sparsity pattern of the conduction/tangent matrix, built lazily (at the first solve, or
 * fem_capacity / fem_tangent) and again after a surface pair is added.
 *
 * Two nodes couple when they share an element: a cell, or the overlap of an A face with a B
 * face of a surface pair (8 nodes each, fem_pair.c), whose nodes need not be neighbours in
 * the mesh. The lower triangle is stored as CHOLMOD wants it (cholmod_l_*, stype = -1):
 * column j holds the sorted rows i >= j. For each element the positions of its 36 pairs
 * (a <= b, fem_pair) in the value array are stored, so the numeric assembly is a scatter
 * without any search. */
#include <stdlib.h>

#include "fem/fem_impl.h"

/* The 8 nodes of every element: cells, then the overlaps of each pair in order. */
static const hb_int **element_nodes(const fem_problem *p, hb_int *ne, hb_error *err) {
  hb_int n = p->nc;
  for (int i = 0; i < p->npairs; i++) n += p->pairs[i].nseg;
  const hb_int **en = hb_calloc((size_t)n, sizeof *en, err);
  if (!en) return NULL;
  const hb_int *cells = mesh_cells(p->m);
  hb_int e = 0;
  for (hb_int c = 0; c < p->nc; c++) en[e++] = cells + 8 * c;
  for (int i = 0; i < p->npairs; i++)
    for (hb_int k = 0; k < p->pairs[i].nseg; k++) en[e++] = p->pairs[i].seg[k].node;
  *ne = n;
  return en;
}

/* Node -> incident elements (CSR: start[nn+1], list). */
static int node_elements(const fem_problem *p, const hb_int *const *en, hb_int ne, hb_int **start,
                         hb_int **list, hb_error *err) {
  hb_int *s = hb_calloc((size_t)p->nn + 1, sizeof *s, err);
  hb_int *l = hb_calloc((size_t)(8 * ne), sizeof *l, err);
  if (!s || !l) {
    free(s);
    free(l);
    return HB_ERR_MEM;
  }
  for (hb_int e = 0; e < ne; e++)
    for (int a = 0; a < 8; a++) s[en[e][a] + 1]++;
  for (hb_int i = 0; i < p->nn; i++) s[i + 1] += s[i];
  for (hb_int e = 0; e < ne; e++)
    for (int a = 0; a < 8; a++) l[s[en[e][a]]++] = e;
  for (hb_int i = p->nn; i > 0; i--) s[i] = s[i - 1]; /* undo the shift of the fill */
  s[0] = 0;
  *start = s;
  *list = l;
  return HB_OK;
}

static int cmp_int(const void *a, const void *b) {
  hb_int x = *(const hb_int *)a, y = *(const hb_int *)b;
  return (x > y) - (x < y);
}

static void sort_rows(hb_int *r, hb_int n) {
  if (n > 32) {
    qsort(r, (size_t)n, sizeof *r, cmp_int);
    return;
  }
  for (hb_int i = 1; i < n; i++) {
    hb_int v = r[i], k = i;
    while (k > 0 && r[k - 1] > v) {
      r[k] = r[k - 1];
      k--;
    }
    r[k] = v;
  }
}

/* Rows i >= j of column j < nn: the nodes of the elements around j, deduplicated by stamp,
 * then the lumped nodes coupled to j (rows nn + k, after every mesh row). Columns of lumped
 * nodes hold their diagonal only. */
static int fill_columns(fem_problem *p, const hb_int *const *en, const hb_int *start,
                        const hb_int *list, const hb_int *lstart, const int *llist,
                        hb_error *err) {
  hb_int n = p->ndof, cap = 14 * n + 64, nnz = 0;
  hb_int *colptr = hb_calloc((size_t)n + 1, sizeof *colptr, err);
  hb_int *rows = hb_calloc((size_t)cap, sizeof *rows, err);
  hb_int *stamp = hb_calloc((size_t)n, sizeof *stamp, err);
  int rc = HB_OK;
  if (!colptr || !rows || !stamp) {
    rc = HB_ERR_MEM;
    goto done;
  }
  for (hb_int i = 0; i < n; i++) stamp[i] = -1;
  for (hb_int j = 0; j < n; j++) {
    colptr[j] = nnz;
    hb_int deg = j < p->nn ? 8 * (start[j + 1] - start[j]) + (lstart[j + 1] - lstart[j]) : 0;
    HB_TRY(hb_grow((void **)&rows, &cap, nnz + deg + 1, sizeof *rows, err));
    stamp[j] = j; /* the diagonal is always present, even for an unused node */
    rows[nnz++] = j;
    if (j >= p->nn) continue;
    for (hb_int q = start[j]; q < start[j + 1]; q++)
      for (int a = 0; a < 8; a++) {
        hb_int i = en[list[q]][a];
        if (i <= j || stamp[i] == j) continue;
        stamp[i] = j;
        rows[nnz++] = i;
      }
    sort_rows(rows + colptr[j], nnz - colptr[j]);
    for (hb_int q = lstart[j]; q < lstart[j + 1]; q++) rows[nnz++] = p->nn + llist[q];
  }
  colptr[n] = nnz;
  p->colptr = colptr;
  p->rowidx = rows;
  p->nnz = nnz;
  colptr = NULL;
  rows = NULL;
done:
  free(colptr);
  free(rows);
  free(stamp);
  return rc;
}

hb_int fem_pattern_find(const fem_problem *p, hb_int i, hb_int j) {
  hb_int lo = p->colptr[j], hi = p->colptr[j + 1] - 1;
  while (lo <= hi) {
    hb_int mid = lo + (hi - lo) / 2, r = p->rowidx[mid];
    if (r == i) return mid;
    if (r < i)
      lo = mid + 1;
    else
      hi = mid - 1;
  }
  return -1;
}

static void fill_map(const fem_problem *p, const hb_int n[8], hb_int map[FEM_NPAIR]) {
  for (int b = 0; b < 8; b++)
    for (int a = 0; a <= b; a++) {
      hb_int i = n[a] > n[b] ? n[a] : n[b], j = n[a] > n[b] ? n[b] : n[a];
      map[fem_sym_index(a, b)] = fem_pattern_find(p, i, j);
    }
}

static int fill_maps(fem_problem *p, hb_error *err) {
  const hb_int *cells = mesh_cells(p->m);
  p->cellmap = hb_calloc((size_t)(FEM_NPAIR * p->nc), sizeof *p->cellmap, err);
  if (!p->cellmap) return HB_ERR_MEM;
  for (hb_int c = 0; c < p->nc; c++) fill_map(p, cells + 8 * c, p->cellmap + FEM_NPAIR * c);
  for (int i = 0; i < p->npairs; i++)
    for (hb_int k = 0; k < p->pairs[i].nseg; k++)
      fill_map(p, p->pairs[i].seg[k].node, p->pairs[i].seg[k].map);
  return HB_OK;
}

static void pattern_clear(fem_problem *p);

static int build(fem_problem *p, hb_error *err) {
  double t0 = hb_time_s();
  hb_int ne = 0, *start = NULL, *list = NULL, *lstart = NULL;
  int *llist = NULL;
  const hb_int **en = element_nodes(p, &ne, err);
  if (!en) return HB_ERR_MEM;
  int rc = node_elements(p, en, ne, &start, &list, err);
  if (rc == HB_OK) rc = fem_lumped_node_lists(p, &lstart, &llist, err);
  if (rc == HB_OK) rc = fill_columns(p, en, start, list, lstart, llist, err);
  free(start);
  free(list);
  free(lstart);
  free(llist);
  free(en);
  if (rc == HB_OK) rc = fill_maps(p, err);
  if (rc < 0) {
    pattern_clear(p);
    return rc;
  }
  p->t_pattern_s = hb_time_s() - t0;
  p->pattern_builds++;
  return HB_OK;
}

int fem_pattern_ensure(const fem_problem *cp, hb_error *err) {
  if (cp->cellmap && !cp->pattern_stale) return HB_OK;
  /* The pattern is a cache derived from the mesh and the pairs (it changes no result), so
   * const users such as fem_capacity may fill it; every problem is a heap object created
   * non-const by fem_problem_create, which makes the cast well defined. */
  fem_problem *p = (fem_problem *)cp;
  pattern_clear(p);
  p->pattern_stale = 0;
  return build(p, err);
}

static void pattern_clear(fem_problem *p) {
  free(p->colptr);
  free(p->rowidx);
  free(p->cellmap);
  p->colptr = p->rowidx = p->cellmap = NULL;
  p->nnz = 0;
  fem_conduction_clear(p);
  if (p->cc_started) {
    cholmod_l_free_factor(&p->L, &p->cc);
    p->L_numeric = 0;
    cholmod_l_free_sparse(&p->A, &p->cc);
  }
  p->L_ordering = p->L_factor = -1;
  p->amg_fresh_its = 0; /* the hierarchy is of the old pattern: rebuilt at the next setup */
  p->amg_tie_on = 0;
}
