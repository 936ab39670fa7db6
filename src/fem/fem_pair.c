/* Surface pairs (fem.h): options, the search for the B faces each A face overlaps (a
 * bounding-volume tree over B's faces, fem_facetree.c), the constant element matrix of every
 * overlap (fem_overlap.c), power and statistics.
 *
 * One-sided integration over A (not both sides halved): the weak form
 *   int_A h (T_A - T_B o p) (v_A - v_B o p) dA
 * is already symmetric and conservative with one side, and segment-based integration makes it
 * exact for planar interfaces; integrating from B too and halving doubles the work and, for
 * curved faceted surfaces, averages two slightly different overlap areas instead of keeping
 * one consistent one. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fem/fem_impl.h"

#define BOND_H_DEFAULT 1e8 /* W/m2K: steel 50 W/mK across 0.5 um */
#define G_MIN_DEFAULT 1e-6 /* m */
#define REACH_REL 0.1      /* x A face size: overlap depth still contact; bonded g_max */

/* ---- options ------------------------------------------------------------------------- */

static int bad_opt(const char *pair, const char *key, double v, const char *why, hb_error *err) {
  return hb_fail(err, HB_ERR_VALUE, "pair '%s': %s = %g %s", pair, key, v, why);
}

static int check_nonneg(const char *pair, const fem_pair_opts *o, hb_error *err) {
  const char *keys[4] = {"h_contact_w_m2k", "k_medium_w_mk", "g_min_m", "g_max_m"};
  double v[4] = {o->h_contact_w_m2k, o->k_medium_w_mk, o->g_min_m, o->g_max_m};
  for (int i = 0; i < 4; i++)
    if (!(v[i] >= 0 && isfinite(v[i])))
      return bad_opt(pair, keys[i], v[i], "must be >= 0 and finite", err);
  return HB_OK;
}

/* Defaults (fem.h) and consistency; g_max stays 0 for a bonded pair's per-face default. */
static int resolve_opts(const char *pair, const fem_pair_opts *in, fem_pair_opts *o,
                        hb_error *err) {
  *o = *in;
  HB_CALL(check_nonneg(pair, o, err));
  if (o->g_min_m == 0) o->g_min_m = G_MIN_DEFAULT;
  if (o->field) {
    if (o->bonded || o->k_medium_w_mk > 0)
      return hb_fail(err, HB_ERR_VALUE,
                     "pair '%s': a field pair takes neither bonded nor k_medium_w_mk (its h is "
                     "set per overlap by the caller)",
                     pair);
    if (!(o->g_max_m > 0))
      return hb_fail(err, HB_ERR_VALUE, "pair '%s': a field pair needs its reach g_max_m > 0",
                     pair);
    o->g_min_m = o->g_max_m; /* every coupled point is "in contact" */
    return HB_OK;
  }
  if (o->bonded) {
    if (o->k_medium_w_mk > 0)
      return bad_opt(pair, "k_medium_w_mk", o->k_medium_w_mk,
                     "has no meaning for a bonded pair (it takes h_contact_w_m2k only)", err);
    if (o->h_contact_w_m2k == 0) o->h_contact_w_m2k = BOND_H_DEFAULT;
    return HB_OK;
  }
  if (o->h_contact_w_m2k == 0 && o->k_medium_w_mk == 0)
    return hb_fail(err, HB_ERR_VALUE,
                   "pair '%s': a gap pair needs h_contact_w_m2k > 0 or k_medium_w_mk > 0", pair);
  if (o->h_contact_w_m2k == 0) o->h_contact_w_m2k = o->k_medium_w_mk / o->g_min_m;
  if (o->g_max_m == 0) o->g_max_m = o->g_min_m;
  if (o->g_max_m < o->g_min_m)
    return bad_opt(pair, "g_max_m", o->g_max_m, "must be >= g_min_m", err);
  if (o->k_medium_w_mk > 0 && !(o->g_max_m > o->g_min_m))
    return hb_fail(err, HB_ERR_VALUE,
                   "pair '%s': k_medium_w_mk = %g but g_max_m = %g <= g_min_m = %g: the medium "
                   "would never conduct (set g_max_m)",
                   pair, o->k_medium_w_mk, o->g_max_m, o->g_min_m);
  return HB_OK;
}

/* h at gap g (W/m2K), 0 outside [-depth, g_max]; a field pair's unit weight 1. */
static double law_h(const fem_pair_opts *o, double g, double g_max, double depth) {
  if (!(g >= -depth && g <= g_max)) return 0;
  if (o->field) return 1.0;
  if (o->bonded || g <= o->g_min_m) return o->h_contact_w_m2k;
  return o->k_medium_w_mk / g;
}

/* ---- faces --------------------------------------------------------------------------- */

typedef struct side {
  hb_int n;
  const hb_int *cell;
  const int *face;
} side;

static side get_side(const fem_problem *p, int surface) {
  side s;
  mesh_surface_faces(p->m, surface, &s.n, &s.cell, &s.face);
  return s;
}

static void face_nodes(const fem_problem *p, const side *s, hb_int j, hb_int nd[4],
                       double P[4][3]) {
  const hb_int *cn = mesh_cells(p->m) + 8 * s->cell[j];
  const double *xyz = mesh_coords(p->m);
  for (int k = 0; k < 4; k++) {
    nd[k] = cn[MESH_HEX_FACE[s->face[j]][k]];
    memcpy(P[k], xyz + 3 * nd[k], sizeof P[k]);
  }
}

static void face_box(const double P[4][3], double pad, double box[6]) {
  for (int d = 0; d < 3; d++) {
    box[d] = box[3 + d] = P[0][d];
    for (int k = 1; k < 4; k++) {
      box[d] = fmin(box[d], P[k][d]);
      box[3 + d] = fmax(box[3 + d], P[k][d]);
    }
    box[d] -= pad;
    box[3 + d] += pad;
  }
}

static int build_tree(const fem_problem *p, const side *b, fem_facetree **t, hb_error *err) {
  double *box = hb_calloc((size_t)(b->n > 0 ? 6 * b->n : 1), sizeof *box, err);
  if (!box) return HB_ERR_MEM;
  for (hb_int j = 0; j < b->n; j++) {
    hb_int nd[4];
    double P[4][3];
    face_nodes(p, b, j, nd, P);
    face_box(P, 0, box + 6 * j);
  }
  int rc = fem_facetree_build(box, b->n, t, err);
  free(box);
  return rc;
}

static int bad_face(const fem_problem *p, const fem_surf_pair *sp, int surface, const side *s,
                    hb_int j, hb_error *err) {
  hb_int c = s->cell[j];
  return hb_fail(err, HB_ERR_MESH,
                 "pair '%s': face %d of cell %lld (surface '%s', part '%s') is degenerate or "
                 "not convex in the plane of the A face it meets",
                 sp->name, s->face[j], (long long)c, mesh_surface_name(p->m, surface),
                 mesh_part_name(p->m, mesh_cell_parts(p->m)[c]));
}

/* ---- overlaps ------------------------------------------------------------------------ */

typedef struct a_face {
  hb_int nd[4];
  double P[4][3];
  fem_face_plane pl;
  double g_max, depth; /* coupling window of this face's points */
} a_face;

static int push_seg(fem_surf_pair *sp, const fem_pair_seg *sg, double area, const double c[3],
                    hb_error *err) {
  HB_CALL(hb_grow((void **)&sp->seg, &sp->cap, sp->nseg + 1, sizeof *sp->seg, err));
  if (sp->opts.field) { /* four arrays grown alike from the same capacity */
    hb_int need = sp->nseg + 1, fc = sp->fcap;
    HB_CALL(hb_grow((void **)&sp->unit, &fc, need, FEM_NPAIR * sizeof *sp->unit, err));
    fc = sp->fcap;
    HB_CALL(hb_grow((void **)&sp->area, &fc, need, sizeof *sp->area, err));
    fc = sp->fcap;
    HB_CALL(hb_grow((void **)&sp->centre, &fc, need, 3 * sizeof *sp->centre, err));
    fc = sp->fcap;
    HB_CALL(hb_grow((void **)&sp->h, &fc, need, sizeof *sp->h, err));
    sp->fcap = fc;
    hb_int k = sp->nseg;
    double h0 = sp->opts.h_contact_w_m2k;
    memcpy(sp->unit + FEM_NPAIR * k, sg->Ke, sizeof sg->Ke);
    sp->area[k] = area;
    memcpy(sp->centre + 3 * k, c, 3 * sizeof *c);
    sp->h[k] = h0;
    sp->seg[sp->nseg] = *sg;
    for (int e = 0; e < FEM_NPAIR; e++) sp->seg[sp->nseg].Ke[e] = h0 * sg->Ke[e];
    sp->nseg++;
    return HB_OK;
  }
  sp->seg[sp->nseg++] = *sg;
  return HB_OK;
}

static void count_point(fem_pair_stats *st, const fem_pair_opts *o, const fem_overlap_pt *pt,
                        double h) {
  st->points++;
  if (!(h > 0)) return;
  st->points_coupled++;
  if (pt->gap <= o->g_min_m) st->points_contact++;
  st->area_coupled_m2 += pt->dA;
  st->conductance_w_k += h * pt->dA;
  st->gap_min_m = fmin(st->gap_min_m, pt->gap);
  st->gap_max_m = fmax(st->gap_max_m, pt->gap);
}

/* Element matrix of the overlap of A face fa with B face j; pushed when anything couples. */
static int overlap_seg(const fem_problem *p, fem_surf_pair *sp, const fem_pair_opts *o,
                       const a_face *fa, const side *b, hb_int j, hb_error *err) {
  fem_pair_seg sg;
  double PB[4][3];
  fem_overlap_pt pts[FEM_OVERLAP_MAX];
  memset(&sg, 0, sizeof sg);
  memcpy(sg.node, fa->nd, sizeof fa->nd);
  face_nodes(p, b, j, sg.node + 4, PB);
  int np = fem_face_overlap(&fa->pl, fa->P, PB, pts);
  if (np < 0) return bad_face(p, sp, sp->st.surface_b, b, j, err);
  int coupled = 0;
  double area = 0, c[3] = {0, 0, 0};
  for (int g = 0; g < np; g++) {
    double h = law_h(o, pts[g].gap, fa->g_max, fa->depth), N[8];
    count_point(&sp->st, o, &pts[g], h);
    if (!(h > 0)) continue;
    coupled = 1;
    area += pts[g].dA;
    for (int k = 0; k < 4; k++)
      for (int d = 0; d < 3; d++) c[d] += pts[g].dA * pts[g].NA[k] * fa->P[k][d];
    for (int k = 0; k < 4; k++) {
      N[k] = pts[g].NA[k];
      N[4 + k] = -pts[g].NB[k];
    }
    double w = h * pts[g].dA;
    for (int bb = 0; bb < 8; bb++)
      for (int a = 0; a <= bb; a++) sg.Ke[fem_sym_index(a, bb)] += w * N[a] * N[bb];
  }
  if (!coupled) return HB_OK;
  for (int d = 0; d < 3; d++) c[d] /= area;
  return push_seg(sp, &sg, area, c, err);
}

static double face_area(const fem_face_plane *pl) {
  double a = 0;
  for (int k = 0; k < 4; k++)
    a += pl->q[k][0] * pl->q[(k + 1) % 4][1] - pl->q[(k + 1) % 4][0] * pl->q[k][1];
  return 0.5 * a;
}

static int a_face_init(const fem_problem *p, const fem_surf_pair *sp, const fem_pair_opts *o,
                       const side *a, hb_int j, a_face *fa, hb_error *err) {
  face_nodes(p, a, j, fa->nd, fa->P);
  if (fem_face_plane_init(fa->P, &fa->pl) < 0) return bad_face(p, sp, sp->st.surface_a, a, j, err);
  double size = sqrt(face_area(&fa->pl));
  fa->depth = REACH_REL * size;
  fa->g_max = o->g_max_m > 0 ? o->g_max_m : fa->depth;
  return HB_OK;
}

static int project(const fem_problem *p, fem_surf_pair *sp, const fem_pair_opts *o, hb_error *err) {
  side a = get_side(p, sp->st.surface_a), b = get_side(p, sp->st.surface_b);
  fem_facetree *tree = NULL;
  HB_CALL(build_tree(p, &b, &tree, err));
  hb_int *cand = NULL, cap = 0;
  int rc = HB_OK;
  for (hb_int j = 0; j < a.n; j++) {
    a_face fa;
    HB_TRY(a_face_init(p, sp, o, &a, j, &fa, err));
    sp->st.g_max_m = fmax(sp->st.g_max_m, fa.g_max);
    double box[6];
    face_box(fa.P, fmax(fa.g_max, fa.depth), box);
    hb_int nc = fem_facetree_query(tree, box, box + 3, &cand, &cap, err);
    if (nc < 0) {
      rc = (int)nc;
      goto done;
    }
    for (hb_int k = 0; k < nc; k++) HB_TRY(overlap_seg(p, sp, o, &fa, &b, cand[k], err));
  }
done:
  free(cand);
  fem_facetree_destroy(&tree);
  return rc;
}

/* ---- public -------------------------------------------------------------------------- */

static int check_surfaces(const fem_problem *p, int sa, int sb, hb_error *err) {
  int ns = mesh_num_surfaces(p->m);
  for (int i = 0; i < 2; i++) {
    int s = i ? sb : sa;
    if (s < 0 || s >= ns)
      return hb_fail(err, HB_ERR_VALUE,
                     "fem_add_pair: surface %s = %d does not exist (mesh has %d surfaces)",
                     i ? "b" : "a", s, ns);
  }
  if (sa == sb)
    return hb_fail(err, HB_ERR_VALUE, "fem_add_pair: surfaces a and b are both '%s'",
                   mesh_surface_name(p->m, sa));
  return HB_OK;
}

static int push_pair(fem_problem *p, hb_error *err) {
  if (p->npairs == p->cap_pairs) {
    int cap = p->cap_pairs ? 2 * p->cap_pairs : 4;
    fem_surf_pair *q = hb_realloc(p->pairs, (size_t)cap, sizeof *q, err);
    if (!q) return HB_ERR_MEM;
    p->pairs = q;
    p->cap_pairs = cap;
  }
  memset(&p->pairs[p->npairs], 0, sizeof *p->pairs);
  return HB_OK;
}

static void stats_init(const fem_problem *p, fem_surf_pair *sp, int sa, int sb,
                       const fem_pair_opts *o) {
  fem_pair_stats *st = &sp->st;
  st->surface_a = sa;
  st->surface_b = sb;
  st->bonded = o->bonded != 0;
  st->h_contact_w_m2k = o->h_contact_w_m2k;
  st->k_medium_w_mk = o->k_medium_w_mk;
  st->g_min_m = o->g_min_m;
  st->faces_a = get_side(p, sa).n;
  st->area_a_m2 = mesh_surface_area(p->m, sa);
  st->gap_min_m = INFINITY;
  st->gap_max_m = -INFINITY;
}

static void free_field(fem_surf_pair *sp) {
  free(sp->unit), free(sp->area), free(sp->centre), free(sp->h);
  sp->unit = sp->area = sp->centre = sp->h = NULL;
  sp->fcap = 0;
}

int fem_add_pair(fem_problem *p, int surface_a, int surface_b, const fem_pair_opts *opts,
                 hb_error *err) {
  double t0 = hb_time_s();
  HB_CALL(check_surfaces(p, surface_a, surface_b, err));
  HB_CALL(push_pair(p, err));
  fem_surf_pair *sp = &p->pairs[p->npairs];
  if (opts && opts->name)
    snprintf(sp->name, sizeof sp->name, "%s", opts->name);
  else
    snprintf(sp->name, sizeof sp->name, "%s:%s", mesh_surface_name(p->m, surface_a),
             mesh_surface_name(p->m, surface_b));
  fem_pair_opts zero = {0}, o;
  HB_CALL(resolve_opts(sp->name, opts ? opts : &zero, &o, err));
  sp->opts = o;
  sp->opts.name = NULL;
  stats_init(p, sp, surface_a, surface_b, &o);
  int rc = project(p, sp, &o, err);
  if (rc < 0) {
    free(sp->seg);
    free_field(sp);
    return rc;
  }
  if (o.field) sp->st.conductance_w_k *= o.h_contact_w_m2k; /* counted with the unit h */
  if (sp->st.points_coupled == 0) sp->st.gap_min_m = sp->st.gap_max_m = NAN;
  sp->st.t_setup_s = hb_time_s() - t0;
  p->npairs++;
  p->pattern_stale = 1; /* new couplings: pattern, maps and analysis are stale */
  return HB_OK;
}

void fem_pairs_free(fem_problem *p) {
  for (int i = 0; i < p->npairs; i++) free(p->pairs[i].seg), free_field(&p->pairs[i]);
  free(p->pairs);
  p->pairs = NULL;
  p->npairs = p->cap_pairs = 0;
}

int fem_num_pairs(const fem_problem *p) { return p ? p->npairs : 0; }

int fem_get_pair_stats(const fem_problem *p, int i, fem_pair_stats *s, hb_error *err) {
  if (!p || i < 0 || i >= p->npairs)
    return hb_fail(err, HB_ERR_VALUE, "fem: pair %d does not exist (%d pairs)", i,
                   p ? p->npairs : 0);
  *s = p->pairs[i].st;
  s->name = p->pairs[i].name;
  return HB_OK;
}

/* Every row of Ke sums to zero exactly (sum N_A = sum N_B = 1: a uniform T has no flux), so
 * Ke Te = Ke (Te - t_ref). With t_ref the mean of Te the terms are local differences instead
 * of absolute temperatures: bonded pairs (h ~ 1e8) then keep their rounding, and with it
 * the difference between what leaves A and what enters B, ~1e-13 instead of ~1e-10 of the
 * power. se also counts the rounding defect of the stored row sums. */
void fem_pair_seg_residual(const fem_pair_seg *sg, const double *T, double re[8], double se[8]) {
  double d[8], tref = 0;
  for (int a = 0; a < 8; a++) tref += T[sg->node[a]];
  tref /= 8;
  for (int a = 0; a < 8; a++) d[a] = T[sg->node[a]] - tref;
  for (int a = 0; a < 8; a++) {
    double r = 0, s = 0, row = 0;
    for (int b = 0; b < 8; b++) {
      double k = sg->Ke[fem_sym_index(a, b)], t = k * d[b];
      r += t;
      s += fabs(t);
      row += k;
    }
    re[a] = r;
    if (se) se[a] = s + fabs(row * tref);
  }
}

double fem_pair_power(const fem_problem *p, int i, const double *temp_k, double *into_b_w) {
  if (into_b_w) *into_b_w = NAN;
  if (!p || i < 0 || i >= p->npairs) return NAN;
  const fem_surf_pair *sp = &p->pairs[i];
  double out_a = 0, in_b = 0;
  for (hb_int k = 0; k < sp->nseg; k++) {
    double re[8];
    fem_pair_seg_residual(&sp->seg[k], temp_k, re, NULL);
    for (int a = 0; a < 4; a++) {
      out_a += re[a];
      in_b -= re[4 + a];
    }
  }
  if (into_b_w) *into_b_w = in_b;
  return out_a;
}

int fem_get_pair_opts(const fem_problem *p, int i, fem_pair_opts *o, hb_error *err) {
  if (i < 0 || i >= p->npairs)
    return hb_fail(err, HB_ERR_VALUE, "fem_get_pair_opts: no pair %d (%d pairs)", i, p->npairs);
  *o = p->pairs[i].opts;
  o->name = p->pairs[i].name;
  return HB_OK;
}

/* ---- field pairs ------------------------------------------------------------------------ */

static fem_surf_pair *field_pair(const fem_problem *p, int i) {
  if (!p || i < 0 || i >= p->npairs || !p->pairs[i].opts.field) return NULL;
  return &p->pairs[i];
}

static int set_seg_h(fem_surf_pair *sp, hb_int k, double h) {
  sp->h[k] = h;
  const double *u = sp->unit + FEM_NPAIR * k;
  for (int e = 0; e < FEM_NPAIR; e++) sp->seg[k].Ke[e] = h * u[e];
  return HB_OK;
}

int fem_pair_set_h(fem_problem *p, int i, fem_field_fn h_fn, void *ctx, hb_error *err) {
  fem_surf_pair *sp = field_pair(p, i);
  if (!sp || !h_fn)
    return hb_fail(err, HB_ERR_VALUE, "fem_pair_set_h: pair %d is not a field pair (or no h)",
                   i);
  double g = 0;
  for (hb_int k = 0; k < sp->nseg; k++) {
    double h = h_fn(sp->centre + 3 * k, ctx);
    if (!(isfinite(h) && h >= 0))
      return hb_fail(err, HB_ERR_VALUE, "pair '%s': h = %g W/m2K at (%g, %g, %g) m must be finite "
                     "and >= 0", sp->name, h, sp->centre[3 * k], sp->centre[3 * k + 1],
                     sp->centre[3 * k + 2]);
    set_seg_h(sp, k, h);
    g += h * sp->area[k];
  }
  sp->st.conductance_w_k = g;
  return HB_OK;
}

double fem_pair_field_integral(const fem_problem *p, int i, fem_field_fn fn, void *ctx) {
  const fem_surf_pair *sp = field_pair(p, i);
  if (!sp) return NAN;
  double s = 0;
  for (hb_int k = 0; k < sp->nseg; k++) s += (fn ? fn(sp->centre + 3 * k, ctx) : 1.0) * sp->area[k];
  return s;
}

int fem_pair_copy_h(fem_problem *dst, int i, const fem_problem *src, int j, hb_error *err) {
  fem_surf_pair *d = field_pair(dst, i);
  const fem_surf_pair *s = field_pair(src, j);
  if (!d || !s || d->nseg != s->nseg)
    return hb_fail(err, HB_ERR_VALUE, "fem_pair_copy_h: pairs %d and %d are not matching field "
                   "pairs", i, j);
  for (hb_int k = 0; k < d->nseg; k++) set_seg_h(d, k, s->h[k]);
  d->st.conductance_w_k = s->st.conductance_w_k;
  return HB_OK;
}
