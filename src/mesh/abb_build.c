/* mesh/abb_build — the hexahedral mesh of the axle-box bearing (mesh.h, "ABB generator").
 *
 * Two constructions:
 *  - revolved parts (axle, cones, cup, seals, cages, housing): a 2-D multi-block profile in
 *    the meridian plane (x, r) — bilinear blocks whose shared sides have equal divisions,
 *    nodes merged by position — revolved about the x axis through node angles theta_k.
 *    Rings, seals, axle and housing use n_theta uniform angles (a multiple of Z, so each
 *    roller's contact lines lie on ring node lines at theta = 2 pi j / Z); the cage uses
 *    Z (pocket + bar) angles per pitch and leaves out the pocket cells. The housing's outer
 *    layer is stretched radially into the flat seat on top.
 *  - O-grid (butterfly) parts (rollers, end cover): a square core (tan-spaced so that its
 *    boundary nodes lie on the rays of the circle nodes) and radial ring layers to a circle
 *    of 4m nodes at angles 2 pi p / 4m, extruded through stations. A roller's section at
 *    station t is the unit section scaled by rho(t) about P(t, 0), so its lateral surface is
 *    the exact cone at the nodes and the nodes at p = 0 and p = 2m lie on the outer and inner
 *    contact lines. The cover's circle nodes coincide with the housing's.
 * Every part is built in a node pool, compacted (nodes of left-out cells dropped) and added
 * to the mesh; a cell whose Jacobian at its centre is negative (mirrored row, profile
 * orientation) has its two theta/station layers swapped, which maps local faces 4 <-> 5. */
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "mesh/abb_impl.h"

#define MAXTAG 3
#define MAXNAMES 128

typedef struct tags {
  int n;
  int id[MAXTAG];
} tags;

typedef struct build {
  mesh *m;
  const mesh_abb_params *p;
  const mesh_abb_level *lv;
  mesh_abb_geom g;
  hb_error *err;
  int row; /* 0 inside (x < 0), 1 outside: suffix and mirror */
  int nnames;
  char names[MAXNAMES][48];
} build;

/* Surface name id of pattern (its "%s" becomes the current row's suffix). */
static int name_id(build *b, const char *pattern) {
  char s[48];
  abb_subst(s, sizeof s, pattern, b->row ? "o" : "i");
  for (int i = 0; i < b->nnames; i++)
    if (!strcmp(b->names[i], s)) return i;
  if (b->nnames == MAXNAMES) return -1;
  snprintf(b->names[b->nnames], sizeof b->names[0], "%s", s);
  return b->nnames++;
}

static tags tg(build *b, const char *n1, const char *n2, const char *n3) {
  tags t = {0, {-1, -1, -1}};
  const char *v[3] = {n1, n2, n3};
  for (int i = 0; i < 3; i++)
    if (v[i]) {
      int id = name_id(b, v[i]);
      if (id >= 0) t.id[t.n++] = id;
    }
  return t;
}

static const tags NOTAG = {0, {-1, -1, -1}};

static int div_of(double len, double h) {
  int n = (int)ceil(fabs(len) / h - 0.05);
  return n < 1 ? 1 : n;
}


/* ---- 2-D point set with merging ------------------------------------------------------ */

typedef struct pset {
  double tol; /* points closer than tol (max norm) are one */
  hb_int n, cap;
  double (*p)[2];
  size_t nslot;
  int64_t *key; /* 2 per slot */
  hb_int *idx;  /* -1 free */
} pset;

static void pset_free(pset *s) {
  free(s->p);
  free(s->key);
  free(s->idx);
  memset(s, 0, sizeof *s);
}

static size_t hash2(int64_t a, int64_t b) {
  uint64_t h = (uint64_t)a * 0x9e3779b97f4a7c15ULL ^ (uint64_t)b * 0xc2b2ae3d27d4eb4fULL;
  h ^= h >> 31;
  h *= 0xbf58476d1ce4e5b9ULL;
  return (size_t)(h ^ (h >> 29));
}

static int pset_rehash(pset *s, size_t nslot, hb_error *err) {
  int64_t *key = hb_calloc(2 * nslot, sizeof *key, err);
  hb_int *idx = hb_calloc(nslot, sizeof *idx, err);
  if (!key || !idx) {
    free(key);
    free(idx);
    return HB_ERR_MEM;
  }
  for (size_t i = 0; i < nslot; i++) idx[i] = -1;
  for (size_t i = 0; i < s->nslot; i++) {
    if (s->idx[i] < 0) continue;
    size_t h = hash2(s->key[2 * i], s->key[2 * i + 1]) & (nslot - 1);
    while (idx[h] >= 0) h = (h + 1) & (nslot - 1);
    key[2 * h] = s->key[2 * i];
    key[2 * h + 1] = s->key[2 * i + 1];
    idx[h] = s->idx[i];
  }
  free(s->key);
  free(s->idx);
  s->key = key;
  s->idx = idx;
  s->nslot = nslot;
  return HB_OK;
}

static int pset_init(pset *s, double tol, hb_error *err) {
  memset(s, 0, sizeof *s);
  s->tol = tol;
  return pset_rehash(s, 256, err);
}

/* Index of the point at x (added if new); < 0 on error. Buckets of side 4 tol: a match is
 * in the point's bucket or a neighbour. */
static hb_int pset_add(pset *s, const double x[2], hb_error *err) {
  double q = 4 * s->tol;
  int64_t k0 = (int64_t)floor(x[0] / q), k1 = (int64_t)floor(x[1] / q);
  for (int64_t a = k0 - 1; a <= k0 + 1; a++)
    for (int64_t c = k1 - 1; c <= k1 + 1; c++) {
      size_t h = hash2(a, c) & (s->nslot - 1);
      for (; s->idx[h] >= 0; h = (h + 1) & (s->nslot - 1)) {
        if (s->key[2 * h] != a || s->key[2 * h + 1] != c) continue;
        const double *p = s->p[s->idx[h]];
        if (fabs(p[0] - x[0]) <= s->tol && fabs(p[1] - x[1]) <= s->tol) return s->idx[h];
      }
    }
  if (2 * (size_t)(s->n + 1) > s->nslot) HB_CALL(pset_rehash(s, 2 * s->nslot, err));
  HB_CALL(hb_grow((void **)&s->p, &s->cap, s->n + 1, sizeof *s->p, err));
  s->p[s->n][0] = x[0];
  s->p[s->n][1] = x[1];
  size_t h = hash2(k0, k1) & (s->nslot - 1);
  while (s->idx[h] >= 0) h = (h + 1) & (s->nslot - 1);
  s->key[2 * h] = k0;
  s->key[2 * h + 1] = k1;
  s->idx[h] = s->n;
  return s->n++;
}

/* ---- node pool of one part ----------------------------------------------------------- */

typedef struct pool {
  hb_int nn, capn;
  double *x;
  hb_int nc, capc;
  hb_int *c;
  hb_int nf, capf;
  hb_int *fc;
  int *ff, *fs;
} pool;

static void pool_free(pool *pl) {
  free(pl->x);
  free(pl->c);
  free(pl->fc);
  free(pl->ff);
  free(pl->fs);
  memset(pl, 0, sizeof *pl);
}

static hb_int pool_node(pool *pl, const double x[3], hb_error *err) {
  HB_CALL(hb_grow((void **)&pl->x, &pl->capn, pl->nn + 1, 3 * sizeof(double), err));
  memcpy(pl->x + 3 * pl->nn, x, 3 * sizeof(double));
  return pl->nn++;
}

static hb_int pool_cell(pool *pl, const hb_int n[8], hb_error *err) {
  HB_CALL(hb_grow((void **)&pl->c, &pl->capc, pl->nc + 1, 8 * sizeof(hb_int), err));
  memcpy(pl->c + 8 * pl->nc, n, 8 * sizeof(hb_int));
  return pl->nc++;
}

static int pool_face(pool *pl, hb_int cell, int face, const tags *t, hb_error *err) {
  for (int i = 0; i < t->n; i++) {
    hb_int cap = pl->capf;
    HB_CALL(hb_grow((void **)&pl->fc, &cap, pl->nf + 1, sizeof(hb_int), err));
    cap = pl->capf;
    HB_CALL(hb_grow((void **)&pl->ff, &cap, pl->nf + 1, sizeof(int), err));
    cap = pl->capf;
    HB_CALL(hb_grow((void **)&pl->fs, &cap, pl->nf + 1, sizeof(int), err));
    pl->capf = cap;
    pl->fc[pl->nf] = cell;
    pl->ff[pl->nf] = face;
    pl->fs[pl->nf] = t->id[i];
    pl->nf++;
  }
  return HB_OK;
}

/* det J at the centre of the hexahedron with corners X (VTK order). */
static double centre_det(const double X[8][3]) {
  static const double xi0[3] = {0, 0, 0};
  double dN[8][3], J[3][3] = {{0}};
  mesh_hex8_shape(xi0, NULL, dN);
  for (int a = 0; a < 8; a++)
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++) J[i][j] += X[a][i] * dN[a][j];
  return J[0][0] * (J[1][1] * J[2][2] - J[1][2] * J[2][1]) -
         J[0][1] * (J[1][0] * J[2][2] - J[1][2] * J[2][0]) +
         J[0][2] * (J[1][0] * J[2][1] - J[1][1] * J[2][0]);
}

/* Adds the pool's used nodes, its cells (oriented) and its faces to the mesh as part. */
static int pool_commit(build *b, pool *pl, const char *part_pattern) {
  char part_name[64];
  abb_subst(part_name, sizeof part_name, part_pattern, b->row ? "o" : "i");
  int part = mesh_add_part(b->m, part_name, b->err);
  if (part < 0) return part;
  int rc = HB_OK;
  hb_int *map = hb_calloc((size_t)pl->nn + 1, sizeof *map, b->err);
  unsigned char *flip = hb_calloc((size_t)pl->nc + 1, 1, b->err);
  if (!map || !flip) {
    rc = HB_ERR_MEM;
    goto done;
  }
  for (hb_int i = 0; i < pl->nn; i++) map[i] = -1;
  for (hb_int i = 0; i < 8 * pl->nc; i++) map[pl->c[i]] = 0;
  hb_int next = mesh_num_nodes(b->m);
  for (hb_int i = 0; i < pl->nn; i++) {
    if (map[i] < 0) continue;
    map[i] = next++;
    HB_TRY(mesh_add_node(b->m, pl->x + 3 * i, NULL, b->err));
  }
  hb_int first = mesh_num_cells(b->m);
  for (hb_int c = 0; c < pl->nc; c++) {
    const hb_int *cn = pl->c + 8 * c;
    double X[8][3];
    for (int a = 0; a < 8; a++) memcpy(X[a], pl->x + 3 * cn[a], sizeof X[a]);
    hb_int nodes[8];
    flip[c] = centre_det(X) < 0;
    for (int a = 0; a < 8; a++) nodes[a] = map[cn[flip[c] ? (a + 4) % 8 : a]];
    HB_TRY(mesh_add_cell(b->m, part, nodes, NULL, b->err));
  }
  for (hb_int f = 0; f < pl->nf; f++) {
    int face = pl->ff[f];
    if (flip[pl->fc[f]] && face >= 4) face = 9 - face;
    HB_TRY(mesh_add_surface_face(b->m, b->names[pl->fs[f]], first + pl->fc[f], face, b->err));
  }
done:
  free(map);
  free(flip);
  return rc;
}

/* ---- profiles: multi-block quads in (x, r) ------------------------------------------- */

typedef struct prof {
  pset ps;
  hb_int nq, capq;
  int (*q)[4];    /* a b c d: (i,j) (i+1,j) (i+1,j+1) (i,j+1) */
  tags (*tag)[4]; /* sides a-b, b-c, c-d, d-a */
  int *flag;
  int (*nb)[4]; /* quad across each side, -1 on the boundary */
} prof;

static void prof_free(prof *pr) {
  pset_free(&pr->ps);
  free(pr->q);
  free(pr->tag);
  free(pr->flag);
  free(pr->nb);
  memset(pr, 0, sizeof *pr);
}

/* Bilinear block with corners c = p00, p10, p11, p01 ((x, r), the current row's mirror
 * applied), ni x nj quads, tags of its sides bottom (p00-p10), right, top, left. */
static int prof_block(build *b, prof *pr, const double c[4][2], int ni, int nj, const tags side[4],
                      int flag) {
  hb_error *err = b->err;
  double s = b->row ? -1 : 1;
  hb_int *id = hb_calloc((size_t)(ni + 1) * (nj + 1), sizeof *id, err);
  if (!id) return HB_ERR_MEM;
  int rc = HB_OK;
  for (int j = 0; j <= nj; j++)
    for (int i = 0; i <= ni; i++) {
      double u = (double)i / ni, v = (double)j / nj, x[2];
      for (int d = 0; d < 2; d++)
        x[d] = (1 - u) * (1 - v) * c[0][d] + u * (1 - v) * c[1][d] + u * v * c[2][d] +
               (1 - u) * v * c[3][d];
      /* edges exactly linear between their corners, whichever block computes them */
      if (j == 0 || j == nj || i == 0 || i == ni) {
        const double *e0 = j == 0 ? c[0] : j == nj ? c[3] : i == 0 ? c[0] : c[1];
        const double *e1 = j == 0 ? c[1] : j == nj ? c[2] : i == 0 ? c[3] : c[2];
        double w = (j == 0 || j == nj) ? u : v;
        for (int d = 0; d < 2; d++) x[d] = e0[d] + w * (e1[d] - e0[d]);
      }
      x[0] *= s;
      hb_int k = pset_add(&pr->ps, x, err);
      if (k < 0) {
        rc = (int)k;
        goto done;
      }
      id[j * (ni + 1) + i] = k;
    }
  for (int j = 0; j < nj; j++)
    for (int i = 0; i < ni; i++) {
      hb_int cap = pr->capq;
      HB_TRY(hb_grow((void **)&pr->q, &cap, pr->nq + 1, sizeof *pr->q, err));
      cap = pr->capq;
      HB_TRY(hb_grow((void **)&pr->tag, &cap, pr->nq + 1, sizeof *pr->tag, err));
      cap = pr->capq;
      HB_TRY(hb_grow((void **)&pr->flag, &cap, pr->nq + 1, sizeof *pr->flag, err));
      pr->capq = cap;
      int *q = pr->q[pr->nq];
      q[0] = (int)id[j * (ni + 1) + i];
      q[1] = (int)id[j * (ni + 1) + i + 1];
      q[2] = (int)id[(j + 1) * (ni + 1) + i + 1];
      q[3] = (int)id[(j + 1) * (ni + 1) + i];
      pr->tag[pr->nq][0] = j == 0 ? side[0] : NOTAG;
      pr->tag[pr->nq][1] = i == ni - 1 ? side[1] : NOTAG;
      pr->tag[pr->nq][2] = j == nj - 1 ? side[2] : NOTAG;
      pr->tag[pr->nq][3] = i == 0 ? side[3] : NOTAG;
      pr->flag[pr->nq] = flag;
      pr->nq++;
    }
done:
  free(id);
  return rc;
}

/* Shorthand: block from 4 corner points and the 4 side tags. */
static int blk(build *b, prof *pr, const double p00[2], const double p10[2], const double p11[2],
               const double p01[2], int ni, int nj, tags t0, tags t1, tags t2, tags t3, int flag) {
  const double c[4][2] = {{p00[0], p00[1]}, {p10[0], p10[1]}, {p11[0], p11[1]}, {p01[0], p01[1]}};
  const tags side[4] = {t0, t1, t2, t3};
  return prof_block(b, pr, c, ni, nj, side, flag);
}

typedef struct edge_rec {
  int a, b, q, s;
} edge_rec;

static int cmp_edge(const void *x, const void *y) {
  const edge_rec *e = x, *f = y;
  if (e->a != f->a) return e->a < f->a ? -1 : 1;
  if (e->b != f->b) return e->b < f->b ? -1 : 1;
  return 0;
}

/* Neighbours across quad sides. */
static int prof_finish(build *b, prof *pr) {
  edge_rec *e = hb_calloc((size_t)(4 * pr->nq + 1), sizeof *e, b->err);
  pr->nb = hb_calloc((size_t)pr->nq + 1, sizeof *pr->nb, b->err);
  if (!e || !pr->nb) {
    free(e);
    return HB_ERR_MEM;
  }
  for (hb_int q = 0; q < pr->nq; q++)
    for (int s = 0; s < 4; s++) {
      int u = pr->q[q][s], v = pr->q[q][(s + 1) % 4];
      e[4 * q + s] = (edge_rec){u < v ? u : v, u < v ? v : u, (int)q, s};
      pr->nb[q][s] = -1;
    }
  qsort(e, (size_t)(4 * pr->nq), sizeof *e, cmp_edge);
  for (hb_int i = 0; i + 1 < 4 * pr->nq; i++)
    if (e[i].a == e[i + 1].a && e[i].b == e[i + 1].b) {
      pr->nb[e[i].q][e[i].s] = e[i + 1].q;
      pr->nb[e[i + 1].q][e[i + 1].s] = e[i].q;
    }
  free(e);
  return HB_OK;
}

/* ---- revolving ----------------------------------------------------------------------- */

typedef void (*rev_map)(const build *b, double x, double r, double theta, double out[3]);
typedef int (*rev_keep)(const build *b, const prof *pr, hb_int q, int k);

typedef struct rev_opts {
  const double *theta; /* nt node angles; cell k spans theta[k] .. theta[k+1 mod nt] */
  int nt;
  rev_map map;   /* NULL: plain revolution */
  rev_keep keep; /* NULL: every cell */
  tags removed;  /* tags of faces exposed by left-out cells */
} rev_opts;

static const int SIDE_FACE[4] = {2, 1, 3, 0}; /* quad side -> local face of the hexahedron */

static int revolve(build *b, const prof *pr, const rev_opts *o, pool *pl) {
  hb_error *err = b->err;
  hb_int base = pl->nn, nn = pr->ps.n;
  for (int k = 0; k < o->nt; k++)
    for (hb_int i = 0; i < nn; i++) {
      double x[3];
      if (o->map)
        o->map(b, pr->ps.p[i][0], pr->ps.p[i][1], o->theta[k], x);
      else
        abb_revolve_point(pr->ps.p[i][0], pr->ps.p[i][1], o->theta[k], x);
      hb_int id = pool_node(pl, x, err);
      if (id < 0) return (int)id;
    }
  for (int k = 0; k < o->nt; k++) {
    int k1 = (k + 1) % o->nt;
    for (hb_int q = 0; q < pr->nq; q++) {
      if (o->keep && !o->keep(b, pr, q, k)) continue;
      const int *v = pr->q[q];
      hb_int n[8];
      for (int a = 0; a < 4; a++) {
        n[a] = base + (hb_int)k * nn + v[a];
        n[a + 4] = base + (hb_int)k1 * nn + v[a];
      }
      hb_int c = pool_cell(pl, n, err);
      if (c < 0) return (int)c;
      for (int s = 0; s < 4; s++) {
        int nbq = pr->nb[q][s];
        if (nbq < 0)
          HB_CALL(pool_face(pl, c, SIDE_FACE[s], &pr->tag[q][s], err));
        else if (o->keep && !o->keep(b, pr, nbq, k))
          HB_CALL(pool_face(pl, c, SIDE_FACE[s], &o->removed, err));
      }
      if (o->keep && !o->keep(b, pr, q, (k + o->nt - 1) % o->nt))
        HB_CALL(pool_face(pl, c, 4, &o->removed, err));
      if (o->keep && !o->keep(b, pr, q, k1)) HB_CALL(pool_face(pl, c, 5, &o->removed, err));
    }
  }
  return HB_OK;
}

static double *uniform_theta(int n, hb_error *err) {
  double *t = hb_calloc((size_t)n, sizeof *t, err);
  if (t)
    for (int k = 0; k < n; k++) t[k] = 2 * HB_PI * k / n;
  return t;
}

/* Revolve pr uniformly (n_theta) with map into a fresh pool and commit it as part. */
static int revolve_part(build *b, prof *pr, rev_map map, const char *part) {
  pool pl = {0};
  int rc = prof_finish(b, pr);
  double *th = rc == HB_OK ? uniform_theta(b->lv->n_theta, b->err) : NULL;
  if (rc == HB_OK && !th) rc = HB_ERR_MEM;
  if (rc == HB_OK) {
    rev_opts o = {th, b->lv->n_theta, map, NULL, NOTAG};
    rc = revolve(b, pr, &o, &pl);
  }
  if (rc == HB_OK) rc = pool_commit(b, &pl, part);
  free(th);
  pool_free(&pl);
  prof_free(pr);
  return rc;
}

/* ---- O-grid sections ----------------------------------------------------------------- */

typedef struct section {
  pset ps;
  hb_int nq, capq;
  int (*q)[4];
  int *zone; /* 0 inside the blend circle, 1 + e in the e-th extra layer */
  int *rim;  /* side on the outermost circle, -1 */
} section;

static void section_free(section *s) {
  pset_free(&s->ps);
  free(s->q);
  free(s->zone);
  free(s->rim);
  memset(s, 0, sizeof *s);
}

static int section_quad(section *s, const hb_int v[4], int zone, int rim, hb_error *err) {
  hb_int cap = s->capq;
  HB_CALL(hb_grow((void **)&s->q, &cap, s->nq + 1, sizeof *s->q, err));
  cap = s->capq;
  HB_CALL(hb_grow((void **)&s->zone, &cap, s->nq + 1, sizeof *s->zone, err));
  cap = s->capq;
  HB_CALL(hb_grow((void **)&s->rim, &cap, s->nq + 1, sizeof *s->rim, err));
  s->capq = cap;
  for (int a = 0; a < 4; a++) s->q[s->nq][a] = (int)v[a];
  s->zone[s->nq] = zone;
  s->rim[s->nq] = rim;
  s->nq++;
  return HB_OK;
}

/* Section of a disc: core square of half-side core*r1 with m x m cells, nblend radial
 * layers to the circle r1, then circles at radii extra[0..nextra-1]; 4m nodes round, at
 * angles 2 pi p / 4m (p = 0 on the +a axis). Coordinates (a, b) = r (cos phi, sin phi). */
static int section_build(build *b, section *s, int m, double core, double r1, int nblend,
                         const double *extra, int nextra) {
  hb_error *err = b->err;
  int M = 4 * m, rc = HB_OK, nl = nblend + nextra;
  double phi_c = m % 2 == 0 ? HB_PI / 4 : 0, psi = phi_c - HB_PI / 4, c = core * r1;
  memset(s, 0, sizeof *s);
  HB_CALL(pset_init(&s->ps, 1e-9 * r1, err));
  hb_int *cid = hb_calloc((size_t)(m + 1) * (m + 1), sizeof *cid, err);
  hb_int *rid = hb_calloc((size_t)M * (nl + 1), sizeof *rid, err);
  if (!cid || !rid) {
    rc = HB_ERR_MEM;
    goto done;
  }
  for (int j = 0; j <= m; j++)
    for (int i = 0; i <= m; i++) {
      double u = tan(-HB_PI / 4 + HB_PI / 2 * i / m), v = tan(-HB_PI / 4 + HB_PI / 2 * j / m);
      double x[2] = {c * (u * cos(psi) - v * sin(psi)), c * (u * sin(psi) + v * cos(psi))};
      hb_int k = pset_add(&s->ps, x, err);
      if (k < 0) {
        rc = (int)k;
        goto done;
      }
      cid[j * (m + 1) + i] = k;
    }
  for (int p = 0; p < M; p++) {
    double phi = 2 * HB_PI * p / M, dl = phi - phi_c - HB_PI / 4;
    dl -= HB_PI / 2 * round(dl / (HB_PI / 2));
    double r0 = c / cos(dl);
    for (int l = 0; l <= nl; l++) {
      double r = l <= nblend ? r0 + (r1 - r0) * l / nblend : extra[l - nblend - 1];
      double x[2] = {r * cos(phi), r * sin(phi)};
      hb_int k = pset_add(&s->ps, x, err);
      if (k < 0) {
        rc = (int)k;
        goto done;
      }
      rid[p * (nl + 1) + l] = k;
    }
  }
  if (s->ps.n != (hb_int)(m + 1) * (m + 1) + (hb_int)M * nl) {
    rc = hb_fail(err, HB_ERR_MESH,
                 "O-grid section: the core and ring nodes do not match "
                 "(%lld nodes)",
                 (long long)s->ps.n);
    goto done;
  }
  for (int j = 0; j < m; j++)
    for (int i = 0; i < m; i++) {
      hb_int v[4] = {cid[j * (m + 1) + i], cid[j * (m + 1) + i + 1], cid[(j + 1) * (m + 1) + i + 1],
                     cid[(j + 1) * (m + 1) + i]};
      HB_TRY(section_quad(s, v, 0, -1, err));
    }
  for (int p = 0; p < M; p++)
    for (int l = 0; l < nl; l++) {
      int p1 = (p + 1) % M;
      hb_int v[4] = {rid[p * (nl + 1) + l], rid[p1 * (nl + 1) + l], rid[p1 * (nl + 1) + l + 1],
                     rid[p * (nl + 1) + l + 1]};
      HB_TRY(section_quad(s, v, l < nblend ? 0 : 1 + l - nblend, l == nl - 1 ? 2 : -1, err));
    }
done:
  free(cid);
  free(rid);
  if (rc < 0) section_free(s);
  return rc;
}

typedef void (*sec_map)(const build *b, const void *ctx, int k, double a, double bb, double out[3]);

/* Extrudes the section through stations 0..nk: lateral (rim) faces get lat, the faces at
 * station 0 end0[zone > 0], at station nk end1[zone > 0]. */
static int extrude(build *b, const section *s, int nk, sec_map map, const void *ctx,
                   const tags *lat, const tags end0[2], const tags end1[2], pool *pl) {
  hb_error *err = b->err;
  hb_int base = pl->nn, nn = s->ps.n;
  for (int k = 0; k <= nk; k++)
    for (hb_int i = 0; i < nn; i++) {
      double x[3];
      map(b, ctx, k, s->ps.p[i][0], s->ps.p[i][1], x);
      hb_int id = pool_node(pl, x, err);
      if (id < 0) return (int)id;
    }
  for (int k = 0; k < nk; k++)
    for (hb_int q = 0; q < s->nq; q++) {
      hb_int n[8];
      for (int a = 0; a < 4; a++) {
        n[a] = base + (hb_int)k * nn + s->q[q][a];
        n[a + 4] = base + (hb_int)(k + 1) * nn + s->q[q][a];
      }
      hb_int c = pool_cell(pl, n, err);
      if (c < 0) return (int)c;
      int z = s->zone[q] > 0;
      if (s->rim[q] >= 0) HB_CALL(pool_face(pl, c, SIDE_FACE[s->rim[q]], lat, err));
      if (k == 0) HB_CALL(pool_face(pl, c, 4, &end0[z], err));
      if (k == nk - 1) HB_CALL(pool_face(pl, c, 5, &end1[z], err));
    }
  return HB_OK;
}

/* ---- the parts ----------------------------------------------------------------------- */

static double inner_r(const mesh_abb_geom *g, double x) {
  return (g->x_apex - x) * tan(g->alpha_i);
}
static double outer_r(const mesh_abb_geom *g, double x) {
  return (g->x_apex - x) * tan(g->alpha_o);
}

/* Axial divisions shared by parts that touch: the cones' x breakpoints (inside row,
 * increasing x) and the cup's. */
typedef struct xdivs {
  double x[5];
  int n[4];
} xdivs;

static xdivs cone_xdivs(const build *b) {
  const mesh_abb_geom *g = &b->g;
  double bl[2], bs[2];
  abb_point(g, g->t_large, -abb_rho(g, g->t_large), bl);
  abb_point(g, g->t_small, -abb_rho(g, g->t_small), bs);
  double h = b->lv->h_bearing_m;
  xdivs d = {{-g->half_width, g->x_seal, bl[0], bs[0], 0},
             {div_of(b->p->seal_width_m, h), div_of(bl[0] - g->x_seal, h), b->lv->roller_axial,
              div_of(bs[0], h)}};
  return d;
}

static xdivs cup_xdivs(const build *b) {
  const mesh_abb_geom *g = &b->g;
  double ol[2], os[2];
  abb_point(g, g->t_large, abb_rho(g, g->t_large), ol);
  abb_point(g, g->t_small, abb_rho(g, g->t_small), os);
  double h = b->lv->h_bearing_m;
  xdivs d = {{-g->half_width, g->x_seal, ol[0], os[0], 0},
             {div_of(b->p->seal_width_m, h), div_of(ol[0] - g->x_seal, h), b->lv->roller_axial,
              div_of(os[0], h)}};
  return d;
}

static void pt(double out[2], double x, double r) {
  out[0] = x;
  out[1] = r;
}

static int build_cone(build *b) {
  const mesh_abb_geom *g = &b->g;
  prof pr = {0};
  HB_CALL(pset_init(&pr.ps, 1e-9, b->err));
  xdivs xd = cone_xdivs(b);
  double h = b->lv->h_bearing_m, rb = g->r_bore;
  int nr = div_of(inner_r(g, g->xc) - rb, h);
  int nul = div_of(b->p->rib_large_height_m, h), nus = div_of(b->p->rib_small_height_m, h);
  double B0[2], B1[2], B2[2], B3[2], B4[2], L0[2], L1[2], L2[2], L3[2], L4[2];
  double R0[2], R1[2], Tl[2], Ts[2], R4[2];
  for (int i = 0; i < 5; i++) {
    double *bp[5] = {B0, B1, B2, B3, B4}, *lp[5] = {L0, L1, L2, L3, L4};
    pt(bp[i], xd.x[i], rb);
    pt(lp[i], xd.x[i], inner_r(g, xd.x[i]));
  }
  abb_point(g, g->t_large, -abb_rho(g, g->t_large), L2);
  abb_point(g, g->t_small, -abb_rho(g, g->t_small), L3);
  pt(R0, -g->half_width, g->r_rib_large);
  pt(R1, g->x_seal, g->r_rib_large);
  pt(Tl, g->x_rib_large, g->r_rib_large);
  pt(Ts, g->x_rib_small, g->r_rib_small);
  pt(R4, 0, g->r_rib_small);
  tags bore = tg(b, "cone_bore_%s", NULL, NULL), intr = tg(b, "interior_inner_ring_%s", NULL, NULL);
  tags front = tg(b, "cone_front_%s", NULL, NULL), cav = tg(b, "cavity_inner_ring_%s", NULL, NULL);
  int rc = HB_OK;
  HB_TRY(blk(b, &pr, B0, B1, L1, L0, xd.n[0], nr, bore, NOTAG, NOTAG, intr, 0));
  HB_TRY(blk(b, &pr, B1, B2, L2, L1, xd.n[1], nr, bore, NOTAG, NOTAG, NOTAG, 0));
  HB_TRY(blk(b, &pr, B2, B3, L3, L2, xd.n[2], nr, bore, NOTAG,
             tg(b, "raceway_inner_%s", "cavity_inner_ring_%s", NULL), NOTAG, 0));
  HB_TRY(blk(b, &pr, B3, B4, L4, L3, xd.n[3], nr, bore, front, NOTAG, NOTAG, 0));
  HB_TRY(blk(b, &pr, L0, L1, R1, R0, xd.n[0], nul, NOTAG, NOTAG, tg(b, "seal_%s", NULL, NULL), intr,
             0));
  HB_TRY(blk(b, &pr, L1, L2, Tl, R1, xd.n[1], nul, NOTAG,
             tg(b, "rib_%s", "cavity_inner_ring_%s", NULL), cav, NOTAG, 0));
  HB_TRY(blk(b, &pr, L3, L4, R4, Ts, xd.n[3], nus, NOTAG, front, cav,
             tg(b, "rib_small_%s", "cavity_inner_ring_%s", NULL), 0));
  return revolve_part(b, &pr, NULL, "inner_ring_%s");
done:
  prof_free(&pr);
  return rc;
}

static int build_cup(build *b) {
  const mesh_abb_geom *g = &b->g;
  prof pr = {0};
  HB_CALL(pset_init(&pr.ps, 1e-9, b->err));
  xdivs xd = cup_xdivs(b);
  double rc_ = g->r_cup, h = b->lv->h_bearing_m;
  int nr = div_of(rc_ - outer_r(g, g->xc), h), rc = HB_OK;
  for (b->row = 0; b->row < 2; b->row++) {
    double S0[2], S1[2], Ol[2], Os[2], E[2], T0[2], T1[2], T2[2], T3[2], T4[2];
    pt(S0, -g->half_width, g->r_seal_bore);
    pt(S1, g->x_seal, g->r_seal_bore);
    abb_point(g, g->t_large, abb_rho(g, g->t_large), Ol);
    abb_point(g, g->t_small, abb_rho(g, g->t_small), Os);
    pt(E, 0, Os[1]);
    double *tp[5] = {T0, T1, T2, T3, T4};
    for (int i = 0; i < 5; i++) pt(tp[i], xd.x[i], rc_);
    tags top = tg(b, "cup_outer", NULL, NULL), cav = tg(b, "cavity_outer_ring", NULL, NULL);
    HB_TRY(blk(b, &pr, S0, S1, T1, T0, xd.n[0], nr, tg(b, "seal_seat_%s", NULL, NULL), NOTAG, top,
               tg(b, "interior_outer_ring", NULL, NULL), 0));
    HB_TRY(blk(b, &pr, S1, Ol, T2, T1, xd.n[1], nr, cav, NOTAG, top, NOTAG, 0));
    HB_TRY(blk(b, &pr, Ol, Os, T3, T2, xd.n[2], nr,
               tg(b, "raceway_outer_%s", "cavity_outer_ring", NULL), NOTAG, top, NOTAG, 0));
    HB_TRY(blk(b, &pr, Os, E, T4, T3, xd.n[3], nr, cav, NOTAG, top, NOTAG, 0));
  }
  b->row = 0;
  return revolve_part(b, &pr, NULL, "outer_ring");
done:
  b->row = 0;
  prof_free(&pr);
  return rc;
}

static int build_seal(build *b) {
  const mesh_abb_geom *g = &b->g;
  prof pr = {0};
  HB_CALL(pset_init(&pr.ps, 1e-9, b->err));
  double p0[2], p1[2], p2[2], p3[2];
  pt(p0, -g->half_width, g->r_seal_lip);
  pt(p1, g->x_seal, g->r_seal_lip);
  pt(p2, g->x_seal, g->r_seal_bore);
  pt(p3, -g->half_width, g->r_seal_bore);
  int rc = blk(b, &pr, p0, p1, p2, p3, cone_xdivs(b).n[0],
               div_of(g->r_seal_bore - g->r_seal_lip, b->lv->h_bearing_m),
               tg(b, "seal_lip_%s", NULL, NULL), tg(b, "cavity_seal_%s", NULL, NULL),
               tg(b, "seal_od_%s", NULL, NULL), tg(b, "interior_seal_%s", NULL, NULL), 0);
  if (rc < 0) {
    prof_free(&pr);
    return rc;
  }
  return revolve_part(b, &pr, NULL, "seal_%s");
}

/* Cage: keep a cell unless it is in the pocket stations and a pocket angle. */
static int cage_keep(const build *b, const prof *pr, hb_int q, int k) {
  int per = b->lv->cage_pocket + b->lv->cage_bar;
  return !(pr->flag[q] && k % per < b->lv->cage_pocket);
}

static int build_cage(build *b) {
  const mesh_abb_geom *g = &b->g;
  const mesh_abb_level *lv = b->lv;
  prof pr = {0};
  pool pl = {0};
  double *th = NULL;
  HB_CALL(pset_init(&pr.ps, 1e-9, b->err));
  double h = lv->h_bearing_m;
  int nh = div_of(g->h_cage_out - g->h_cage_in, h), rc = HB_OK;
  double ts[4] = {g->t_cage_small, g->t_pocket_small, g->t_pocket_large, g->t_cage_large};
  int nt[3] = {div_of(b->p->cage_ring_small_m, h), lv->roller_axial,
               div_of(b->p->cage_ring_large_m, h)};
  tags cav = tg(b, "cavity_cage_%s", NULL, NULL);
  for (int s = 0; s < 3; s++) {
    double p0[2], p1[2], p2[2], p3[2];
    abb_point(g, ts[s], g->h_cage_in, p0);
    abb_point(g, ts[s + 1], g->h_cage_in, p1);
    abb_point(g, ts[s + 1], g->h_cage_out, p2);
    abb_point(g, ts[s], g->h_cage_out, p3);
    HB_TRY(blk(b, &pr, p0, p1, p2, p3, nt[s], nh, cav, s == 2 ? cav : NOTAG, cav,
               s == 0 ? cav : NOTAG, s == 1));
  }
  HB_TRY(prof_finish(b, &pr));
  int per = lv->cage_pocket + lv->cage_bar, n = g->z * per;
  th = hb_calloc((size_t)n, sizeof *th, b->err);
  if (!th) {
    rc = HB_ERR_MEM;
    goto done;
  }
  double pitch = 2 * HB_PI / g->z, tp = g->theta_pocket;
  for (int j = 0; j < g->z; j++) {
    for (int i = 0; i < lv->cage_pocket; i++)
      th[j * per + i] = j * pitch - tp + 2 * tp * i / lv->cage_pocket;
    for (int i = 0; i < lv->cage_bar; i++)
      th[j * per + lv->cage_pocket + i] = j * pitch + tp + (pitch - 2 * tp) * i / lv->cage_bar;
  }
  rev_opts o = {th, n, NULL, cage_keep, tg(b, "cage_pocket_%s", "cavity_cage_%s", NULL)};
  HB_TRY(revolve(b, &pr, &o, &pl));
  HB_TRY(pool_commit(b, &pl, "cage_%s"));
done:
  free(th);
  pool_free(&pl);
  prof_free(&pr);
  return rc;
}

typedef struct roller_ctx {
  double theta; /* azimuth of the roller */
} roller_ctx;

static void roller_map(const build *b, const void *ctx, int k, double a, double bb, double out[3]) {
  const mesh_abb_geom *g = &b->g;
  double th = ((const roller_ctx *)ctx)->theta;
  double t = -g->len / 2 + g->len * k / b->lv->roller_axial, rho = abb_rho(g, t), xr[2];
  abb_point(g, t, rho * a, xr);
  double y = rho * bb;
  out[0] = b->row ? -xr[0] : xr[0];
  out[1] = xr[1] * sin(th) + y * cos(th);
  out[2] = xr[1] * cos(th) - y * sin(th);
}

static int build_rollers(build *b) {
  section s;
  pool pl = {0};
  HB_CALL(section_build(b, &s, b->lv->roller_core, 0.5, 1.0, b->lv->roller_rings, NULL, 0));
  tags lat = tg(b, "roller_%s", "cavity_rollers_%s", NULL);
  tags e0[2] = {tg(b, "roller_small_end_%s", "cavity_rollers_%s", NULL)};
  tags e1[2] = {tg(b, "roller_end_%s", "cavity_rollers_%s", NULL)};
  e0[1] = e0[0];
  e1[1] = e1[0];
  int rc = HB_OK;
  for (int j = 0; j < b->g.z; j++) {
    roller_ctx c = {2 * HB_PI * j / b->g.z};
    HB_TRY(extrude(b, &s, b->lv->roller_axial, roller_map, &c, &lat, e0, e1, &pl));
  }
  HB_TRY(pool_commit(b, &pl, "rollers_%s"));
done:
  section_free(&s);
  pool_free(&pl);
  return rc;
}

/* A strip of blocks between radii r0 and r1 over x breakpoints xs[0..ns], divisions
 * n[0..ns-1] axially and nr radially; bottom/top tags per segment, end tags. */
static int strip(build *b, prof *pr, const double *xs, const int *n, int ns, double r0, double r1,
                 int nr, const tags *bot, const tags *top, tags left, tags right) {
  for (int i = 0; i < ns; i++) {
    double p0[2], p1[2], p2[2], p3[2];
    pt(p0, xs[i], r0);
    pt(p1, xs[i + 1], r0);
    pt(p2, xs[i + 1], r1);
    pt(p3, xs[i], r1);
    HB_CALL(blk(b, pr, p0, p1, p2, p3, n[i], nr, bot[i], i == ns - 1 ? right : NOTAG, top[i],
                i == 0 ? left : NOTAG, 0));
  }
  return HB_OK;
}

/* Breakpoints of a part that spans the bearing: `before` (x, n) pairs, then the bearing
 * segments of xd mirrored to both rows, then `after`. */
static int bearing_breaks(const xdivs *xd, const double *bx, const int *bn, int nb,
                          const double *ax, const int *an, int na, double *xs, int *n) {
  int k = 0;
  for (int i = 0; i < nb; i++) {
    xs[k] = bx[i];
    n[k++] = bn[i];
  }
  for (int i = 0; i < 4; i++) {
    xs[k] = xd->x[i];
    n[k++] = xd->n[i];
  }
  for (int i = 0; i < 4; i++) {
    xs[k] = -xd->x[4 - i];
    n[k++] = xd->n[3 - i];
  }
  for (int i = 0; i < na; i++) {
    xs[k] = ax[i];
    n[k++] = an[i];
  }
  return k; /* segments; xs[k] must be set by the caller (the last end) */
}

static int build_axle(build *b) {
  const mesh_abb_geom *g = &b->g;
  prof pr = {0};
  HB_CALL(pset_init(&pr.ps, 1e-9, b->err));
  double h = b->lv->h_outer_m;
  xdivs xd = cone_xdivs(b);
  double bx[3] = {g->x_cut, g->x_box_in, g->x_wall_in};
  int bn[3] = {div_of((g->x_box_in - g->x_cut) / 2, h), div_of(b->p->box_back_wall_m, h),
               div_of(b->p->box_recess_inboard_m, h)};
  double xs[16];
  int n[16];
  int ns = bearing_breaks(&xd, bx, bn, 3, NULL, NULL, 0, xs, n);
  xs[ns] = g->half_width;
  tags bot[16], top[16];
  for (int i = 0; i < ns; i++) {
    bot[i] = tg(b, "axle_bore", NULL, NULL);
    top[i] = tg(b,
                i == 0   ? "axle_exposed"
                : i == 1 ? "axle_labyrinth"
                : i == 2 ? "interior_axle"
                         : "axle_seat",
                NULL, NULL);
  }
  int nr = div_of(g->r_bore - g->r_axle_bore, 2 * h);
  int rc = strip(b, &pr, xs, n, ns, g->r_axle_bore, g->r_bore, nr < 2 ? 2 : nr, bot, top,
                 tg(b, "axle_cut", NULL, NULL), tg(b, "interior_axle", NULL, NULL));
  if (rc < 0) {
    prof_free(&pr);
    return rc;
  }
  return revolve_part(b, &pr, NULL, "axle");
}

/* Radius of the housing's outer surface at azimuth theta: the convex hull of the disc
 * r_box and the seat's top corners (+-w_seat, z_seat): a flat top |y| <= w_seat at
 * z = z_seat, shoulders tangent to the disc at theta_t = theta_c + acos(r_box / |C|). */
static double seat_radius(const mesh_abb_geom *g, double theta) {
  double th = fabs(remainder(theta, 2 * HB_PI));
  double rc = hypot(g->w_seat, g->z_seat), thc = atan2(g->w_seat, g->z_seat);
  double tht = thc + acos(g->r_box / rc);
  if (th <= thc) return g->z_seat / cos(th);
  if (th < tht) return g->r_box / cos(th - tht);
  return g->r_box;
}

static void box_map(const build *b, double x, double r, double theta, double out[3]) {
  const mesh_abb_geom *g = &b->g;
  if (r > g->r_cover + 1e-9)
    r = g->r_cover +
        (r - g->r_cover) * (seat_radius(g, theta) - g->r_cover) / (g->r_box - g->r_cover);
  abb_revolve_point(x, r, theta, out);
}

/* Radial cells of the housing's layer under the cover seat (also the cover's rim layers).
 * Outside the bearing radial cells are twice h_outer long. */
static int box_seat_layers(const build *b) { return div_of(b->p->cover_seat_m, 2 * b->lv->h_outer_m); }

static int build_box(build *b) {
  const mesh_abb_geom *g = &b->g;
  prof pr = {0};
  HB_CALL(pset_init(&pr.ps, 1e-9, b->err));
  double h = b->lv->h_outer_m;
  xdivs xd = cup_xdivs(b);
  double bx[2] = {g->x_box_in, g->x_wall_in}, ax[1] = {g->half_width};
  int bn[2] = {div_of(b->p->box_back_wall_m, h), div_of(b->p->box_recess_inboard_m, h)};
  int an[1] = {div_of(b->p->box_recess_outboard_m, h)};
  double xs[16];
  int n[16];
  int ns = bearing_breaks(&xd, bx, bn, 2, ax, an, 1, xs, n);
  xs[ns] = g->x_box_out;
  tags bot[16], mid[16], top[16];
  for (int i = 0; i < ns; i++) {
    bot[i] = i == 0 ? NOTAG
                    : tg(b, i == 1 || i == ns - 1 ? "interior_axle_box" : "box_bore", NULL, NULL);
    mid[i] = NOTAG;
    top[i] = tg(b, "axlebox_exterior", NULL, NULL);
  }
  tags ext = tg(b, "axlebox_exterior", NULL, NULL);
  int rc = HB_OK;
  HB_TRY(strip(b, &pr, xs, n, ns, g->r_cup, g->r_cover, box_seat_layers(b), bot, mid, ext,
               tg(b, "box_cover_seat", NULL, NULL)));
  HB_TRY(strip(b, &pr, xs, n, ns, g->r_cover, g->r_box, div_of(g->z_seat - g->r_cover, 2 * h), mid,
               top, ext, ext));
  double p0[2], p1[2], p2[2], p3[2];
  pt(p0, g->x_box_in, g->r_labyrinth);
  pt(p1, g->x_wall_in, g->r_labyrinth);
  pt(p2, g->x_wall_in, g->r_cup);
  pt(p3, g->x_box_in, g->r_cup);
  HB_TRY(blk(b, &pr, p0, p1, p2, p3, n[0], div_of(g->r_cup - g->r_labyrinth, 2 * h),
             tg(b, "box_labyrinth", NULL, NULL), tg(b, "interior_axle_box", NULL, NULL), NOTAG, ext,
             0));
  return revolve_part(b, &pr, box_map, "axle_box");
done:
  prof_free(&pr);
  return rc;
}

static void cover_map(const build *b, const void *ctx, int k, double a, double bb, double out[3]) {
  (void)ctx;
  const mesh_abb_geom *g = &b->g;
  int nk = div_of(b->p->cover_thickness_m, b->lv->h_outer_m);
  nk = nk < 2 ? 2 : nk;
  out[0] = g->x_box_out + (g->x_cover_out - g->x_box_out) * k / nk;
  out[1] = bb;
  out[2] = a;
}

static int build_cover(build *b) {
  const mesh_abb_geom *g = &b->g;
  int nseat = box_seat_layers(b), nk = div_of(b->p->cover_thickness_m, b->lv->h_outer_m);
  nk = nk < 2 ? 2 : nk;
  double extra[64];
  if (nseat > 64) nseat = 64;
  for (int i = 0; i < nseat; i++) extra[i] = g->r_cup + (g->r_cover - g->r_cup) * (i + 1) / nseat;
  section s;
  pool pl = {0};
  HB_CALL(section_build(b, &s, b->lv->n_theta / 4, 0.5, g->r_cup,
                        div_of(0.5 * g->r_cup, b->lv->h_outer_m), extra, nseat));
  tags ext = tg(b, "axlebox_exterior", NULL, NULL);
  tags e0[2] = {tg(b, "interior_end_cover", NULL, NULL), tg(b, "cover_seat", NULL, NULL)};
  tags e1[2] = {ext, ext};
  int rc = extrude(b, &s, nk, cover_map, NULL, &ext, e0, e1, &pl);
  if (rc == HB_OK) rc = pool_commit(b, &pl, "end_cover");
  section_free(&s);
  pool_free(&pl);
  return rc;
}

/* ---- the generator ------------------------------------------------------------------- */

int mesh_abb_generate(const mesh_abb_params *p, int level, mesh **out, mesh_probe **probes,
                      int *nprobes, hb_error *err) {
  *out = NULL;
  if (probes) *probes = NULL;
  if (nprobes) *nprobes = 0;
  if (level < 0 || level >= MESH_ABB_NUM_LEVELS)
    return hb_fail(err, HB_ERR_VALUE, "mesh_abb_generate: level %d out of range", level);
  build *b = hb_calloc(1, sizeof *b, err);
  if (!b) return HB_ERR_MEM;
  b->p = p;
  b->lv = &p->level[level];
  b->err = err;
  int rc = HB_OK;
  mesh_probe *pr = NULL;
  int npr = 0;
  HB_TRY(mesh_abb_geometry(p, &b->g, err));
  if (b->lv->n_theta % b->g.z || b->lv->n_theta % 4) {
    rc = hb_fail(err, HB_ERR_VALUE,
                 "level %s: n_theta = %d must be a multiple of 4 and of "
                 "rollers_per_row (%d)",
                 mesh_abb_level_name(level), b->lv->n_theta, b->g.z);
    goto done;
  }
  HB_TRY(mesh_create(&b->m, err));
  HB_TRY(build_axle(b));
  for (b->row = 0; b->row < 2; b->row++) HB_TRY(build_cone(b));
  b->row = 0;
  HB_TRY(build_cup(b));
  for (b->row = 0; b->row < 2; b->row++) HB_TRY(build_rollers(b));
  for (b->row = 0; b->row < 2; b->row++) HB_TRY(build_cage(b));
  for (b->row = 0; b->row < 2; b->row++) HB_TRY(build_seal(b));
  b->row = 0;
  HB_TRY(build_box(b));
  HB_TRY(build_cover(b));
  HB_TRY(mesh_check(b->m, err));
  HB_TRY(abb_probes(p, &b->g, &pr, &npr, err));
  HB_TRY(mesh_probes_locate(b->m, pr, npr, err));
done:
  if (rc < 0) {
    mesh_destroy(&b->m);
    free(pr);
    pr = NULL;
    npr = 0;
  }
  *out = b->m;
  if (probes)
    *probes = pr;
  else
    free(pr);
  if (nprobes) *nprobes = npr;
  free(b);
  return rc;
}
