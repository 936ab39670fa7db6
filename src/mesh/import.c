/* mesh/import — hexahedra carried in polygon files (mesh/README.md), read through assimp.
 *
 * 0. OBJ files: face vertex indices are checked against the `v` lines first (assimp 5.2 leaks
 *    its meshes when it finds one out of range), with the line number.
 * 1. aiImportFile with no post-processing: faces keep file order, quads stay quads.
 * 2. Groups: every aiNode with meshes is one group (OBJ `g`/`o`); its meshes are the
 *    consecutive pieces of that group that assimp split at `usemtl`, in file order. Groups of
 *    the same name are one part; groups named `surface:<name>` are boundary patches.
 * 3. Scan: every face a quad with valid, finite corners; a part group has 6k faces; the
 *    bounding box gives the merge tolerance tol = max(merge_rel * size, 8 FLT_EPSILON *
 *    max|x|) (the floor covers assimp's single-precision coordinates).
 * 4. Nodes: each corner joins the nearest node of its bond class within tol (spatial hash,
 *    buckets of side tol, 27 neighbours; an exact-match probe of its own bucket first, which
 *    is what almost every corner hits), or starts a new node. For OBJ files a new node takes
 *    the coordinates of the nearest `v` line of the file re-read in double (within tol), so
 *    what we wrote with %.17g comes back bit for bit.
 * 5. Cells: faces 4 and 5 of each run give nodes 0..7 (MESH_HEX_FACE); the run must close
 *    (12 edges, each in two faces) and faces 0..3 must be the expected faces, outward.
 *    mesh_check_cell then rejects inverted and degenerate cells.
 * 6. Surfaces: each patch quad's corners are looked up among the nodes of every bond class;
 *    the sorted node ids are looked up in a hash of all cell faces. Of several matches (a
 *    face between two cells, or between unbonded parts) the one wound like the quad wins.
 * 7. mesh_check: duplicates, indices.
 *
 * mesh_import dispatches on the file extension (case-insensitive): .inp to read_inp.c;
 * .msh, .bdf, .nas, .unv to read_gmsh.c (when built with Gmsh); everything else here. In those
 * node-based formats nodes are taken as given (parts sharing nodes are bonded, parts with
 * their own nodes at an interface are not): merge_rel is not used, bond_all / bonded fail. */
#include "mesh/mesh_impl.h"

#include <assimp/cimport.h>
#include <assimp/scene.h>
#include <errno.h>
#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

#define SURFACE_PREFIX "surface:"
#define MERGE_REL_DEFAULT 1e-6
#define MERGE_REL_MAX 1e-2
#define FLOAT_FLOOR (8 * FLT_EPSILON) /* tol floor, relative to max |coordinate| */
#define MAX_NODE_DEPTH 256
#define MAX_CAND 8   /* nodes of distinct bond classes at one surface corner */
#define MAX_MATCH 16 /* cell faces one patch quad may match */

/* ---- spatial hash of points --------------------------------------------------------- */

typedef struct grid {
  double h;          /* bucket side */
  hb_int n, cap;     /* points */
  double *x;         /* 3*cap */
  int *tag;          /* cap; the bond class of a node */
  hb_int *next;      /* cap; next point of the same bucket, -1 ends */
  size_t nslot, used;
  int64_t *key;      /* 3*nslot bucket coordinates */
  hb_int *head;      /* nslot; first point of the bucket, -1 = free slot */
} grid;

static void grid_free(grid *g) {
  free(g->x);
  free(g->tag);
  free(g->next);
  free(g->key);
  free(g->head);
  memset(g, 0, sizeof *g);
}

static void grid_cell(const grid *g, const double x[3], int64_t k[3]) {
  for (int d = 0; d < 3; d++) {
    double q = floor(x[d] / g->h);
    k[d] = q > 0x1p52 ? (int64_t)0x1p52 : q < -0x1p52 ? -(int64_t)0x1p52 : (int64_t)q;
  }
}

static size_t hash3(const int64_t k[3]) {
  uint64_t h = (uint64_t)k[0] * 0x9e3779b97f4a7c15ULL ^ (uint64_t)k[1] * 0xc2b2ae3d27d4eb4fULL ^
               (uint64_t)k[2] * 0x165667b19e3779f9ULL;
  h ^= h >> 29;
  h *= 0xbf58476d1ce4e5b9ULL;
  return (size_t)(h ^ (h >> 32));
}

/* Slot of bucket k, or the free slot where it would go. */
static size_t grid_slot(const grid *g, const int64_t k[3]) {
  size_t s = hash3(k) & (g->nslot - 1);
  while (g->head[s] >= 0 && memcmp(g->key + 3 * s, k, 3 * sizeof *k) != 0)
    s = (s + 1) & (g->nslot - 1);
  return s;
}

static int grid_rehash(grid *g, size_t nslot, hb_error *err) {
  int64_t *key = hb_calloc(3 * nslot, sizeof *key, err);
  hb_int *head = hb_calloc(nslot, sizeof *head, err);
  if (!key || !head) {
    free(key);
    free(head);
    return HB_ERR_MEM;
  }
  for (size_t s = 0; s < nslot; s++) head[s] = -1;
  grid old = *g;
  g->key = key;
  g->head = head;
  g->nslot = nslot;
  for (size_t s = 0; s < old.nslot; s++) {
    if (old.head[s] < 0) continue;
    size_t t = grid_slot(g, old.key + 3 * s);
    memcpy(g->key + 3 * t, old.key + 3 * s, 3 * sizeof *key);
    g->head[t] = old.head[s];
  }
  free(old.key);
  free(old.head);
  return HB_OK;
}

static int grid_init(grid *g, double h, hb_error *err) {
  memset(g, 0, sizeof *g);
  g->h = h;
  return grid_rehash(g, 1024, err);
}

/* Appends point x with tag; returns its id (>= 0) or an error code. */
static hb_int grid_add(grid *g, const double x[3], int tag, hb_error *err) {
  if (g->n == g->cap) {
    hb_int cap = g->cap ? 2 * g->cap : 1024;
    double *nx = hb_realloc(g->x, (size_t)cap, 3 * sizeof *nx, err);
    if (!nx) return HB_ERR_MEM;
    g->x = nx;
    int *nt = hb_realloc(g->tag, (size_t)cap, sizeof *nt, err);
    if (!nt) return HB_ERR_MEM;
    g->tag = nt;
    hb_int *nn = hb_realloc(g->next, (size_t)cap, sizeof *nn, err);
    if (!nn) return HB_ERR_MEM;
    g->next = nn;
    g->cap = cap;
  }
  if (2 * (g->used + 1) > g->nslot) HB_CALL(grid_rehash(g, 2 * g->nslot, err));
  int64_t k[3];
  grid_cell(g, x, k);
  size_t s = grid_slot(g, k);
  if (g->head[s] < 0) {
    memcpy(g->key + 3 * s, k, sizeof k);
    g->used++;
  }
  hb_int id = g->n++;
  memcpy(g->x + 3 * id, x, 3 * sizeof *x);
  g->tag[id] = tag;
  g->next[id] = g->head[s];
  g->head[s] = id;
  return id;
}

static double dist2(const double a[3], const double b[3]) {
  return (a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
         (a[2] - b[2]) * (a[2] - b[2]);
}

/* Nearest point within h of x with tag (any tag if tag < 0), or -1. */
static hb_int grid_nearest(const grid *g, const double x[3], int tag) {
  int64_t k[3], q[3];
  grid_cell(g, x, k);
  size_t s = grid_slot(g, k);
  for (hb_int i = g->head[s]; i >= 0; i = g->next[i]) /* fast path: the same point again */
    if ((tag < 0 || g->tag[i] == tag) && memcmp(g->x + 3 * i, x, 3 * sizeof *x) == 0) return i;
  hb_int best = -1;
  double best_d2 = g->h * g->h;
  for (int dz = -1; dz <= 1; dz++)
    for (int dy = -1; dy <= 1; dy++)
      for (int dx = -1; dx <= 1; dx++) {
        q[0] = k[0] + dx, q[1] = k[1] + dy, q[2] = k[2] + dz;
        for (hb_int i = g->head[grid_slot(g, q)]; i >= 0; i = g->next[i]) {
          if (tag >= 0 && g->tag[i] != tag) continue;
          double d2 = dist2(g->x + 3 * i, x);
          if (d2 <= best_d2 && (best < 0 || d2 < best_d2 || i < best)) best = i, best_d2 = d2;
        }
      }
  return best;
}

/* The distinct tags of the points within h of x (at most max); returns how many. */
static int grid_tags_near(const grid *g, const double x[3], int tags[], int max) {
  int64_t k[3], q[3];
  int n = 0;
  grid_cell(g, x, k);
  for (int dz = -1; dz <= 1; dz++)
    for (int dy = -1; dy <= 1; dy++)
      for (int dx = -1; dx <= 1; dx++) {
        q[0] = k[0] + dx, q[1] = k[1] + dy, q[2] = k[2] + dz;
        for (hb_int i = g->head[grid_slot(g, q)]; i >= 0; i = g->next[i]) {
          if (dist2(g->x + 3 * i, x) > g->h * g->h) continue;
          int seen = 0;
          for (int j = 0; j < n; j++) seen |= tags[j] == g->tag[i];
          if (!seen && n < max) tags[n++] = g->tag[i];
        }
      }
  return n;
}

/* ---- the importer ------------------------------------------------------------------- */

typedef struct xform {
  double a[3][4]; /* x' = a[:, 0..2] x + a[:, 3] */
  int identity;
} xform;

typedef struct group {
  const struct aiNode *node;
  xform T;            /* node to world */
  const char *name;   /* as written in the file */
  int part;           /* mesh part, or -1 for a surface group */
  int surface;        /* index into importer.surf_names, or -1 for a part */
  hb_int first_face;  /* faces of the same part/surface in earlier groups */
  hb_int nfaces;
} group;

typedef struct importer {
  const char *path;
  const mesh_import_opts *opts;
  hb_error *err;
  const struct aiScene *sc;
  mesh *m;
  group *g;
  int ng, cap_g;
  const char **surf_names; /* distinct surface names, without the prefix */
  int nsurf;
  int *bond;               /* per part: bond class (union-find root) */
  double tol;
  grid nodes;              /* merged nodes at assimp's coordinates; tag = bond class */
  grid vlines;             /* OBJ `v` lines in double; empty for other formats */
  double *vx;              /* the `v` lines' coordinates read by check_obj_indices */
  long long nvx;           /* their number (vx_read: all of the file's) */
  int vx_read;
  mesh_face_table faces;   /* the cells' faces by node set (faces.c) */
  int *face_taken;         /* per cell face: 1 + surface that has it (current surface) */
  struct memo_slot *memo;  /* recent corners (merge_corner; set before the cells are read) */
} importer;

static const struct aiMesh *group_mesh(const importer *im, const group *g, unsigned k) {
  return im->sc->mMeshes[g->node->mMeshes[k]];
}

static void corner(const group *g, const struct aiMesh *me, unsigned v, double p[3]) {
  double x[3] = {me->mVertices[v].x, me->mVertices[v].y, me->mVertices[v].z};
  if (g->T.identity) {
    memcpy(p, x, sizeof x);
    return;
  }
  for (int i = 0; i < 3; i++)
    p[i] = g->T.a[i][0] * x[0] + g->T.a[i][1] * x[1] + g->T.a[i][2] * x[2] + g->T.a[i][3];
}

/* Where a group's face is: "part 'block'" or "surface group 'surface:top'". */
static const char *group_kind(const group *g) { return g->part >= 0 ? "part" : "surface group"; }

static void xform_compose(const xform *parent, const struct aiMatrix4x4 *t, xform *out) {
  const double l[3][4] = {{t->a1, t->a2, t->a3, t->a4}, {t->b1, t->b2, t->b3, t->b4},
                          {t->c1, t->c2, t->c3, t->c4}};
  int id = 1;
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 4; j++) id &= l[i][j] == (i == j ? 1.0 : 0.0);
  if (id) {
    *out = *parent;
    return;
  }
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 4; j++)
      out->a[i][j] = parent->a[i][0] * l[0][j] + parent->a[i][1] * l[1][j] +
                     parent->a[i][2] * l[2][j] + (j == 3 ? parent->a[i][3] : 0);
  out->identity = 0;
}

static int surface_index(importer *im, const char *name) {
  for (int i = 0; i < im->nsurf; i++)
    if (strcmp(im->surf_names[i], name) == 0) return i;
  const char **s = hb_realloc(im->surf_names, (size_t)im->nsurf + 1, sizeof *s, im->err);
  if (!s) return HB_ERR_MEM;
  im->surf_names = s;
  s[im->nsurf] = name;
  return im->nsurf++;
}

/* Registers node nd as a group (when it has faces) with its part or surface. */
static int add_group(importer *im, const struct aiNode *nd, const xform *T) {
  hb_int nfaces = 0;
  for (unsigned k = 0; k < nd->mNumMeshes; k++) {
    if (nd->mMeshes[k] >= im->sc->mNumMeshes)
      return hb_fail(im->err, HB_ERR_PARSE, "%s: node '%s' names mesh %u of %u", im->path,
                     nd->mName.data, nd->mMeshes[k], im->sc->mNumMeshes);
    nfaces += im->sc->mMeshes[nd->mMeshes[k]]->mNumFaces;
  }
  if (nfaces == 0) return HB_OK;
  const char *name = nd->mName.data;
  if (!name[0]) name = im->sc->mMeshes[nd->mMeshes[0]]->mName.data;
  if (!name[0]) name = "defaultobject";
  if (im->ng == im->cap_g) {
    int cap = im->cap_g ? 2 * im->cap_g : 16;
    group *ng = hb_realloc(im->g, (size_t)cap, sizeof *ng, im->err);
    if (!ng) return HB_ERR_MEM;
    im->g = ng;
    im->cap_g = cap;
  }
  group *g = &im->g[im->ng];
  *g = (group){.node = nd, .T = *T, .name = name, .part = -1, .surface = -1, .nfaces = nfaces};
  if (strncmp(name, SURFACE_PREFIX, strlen(SURFACE_PREFIX)) == 0) {
    const char *s = name + strlen(SURFACE_PREFIX);
    if (!s[0])
      return hb_fail(im->err, HB_ERR_MESH, "%s: group '%s' has no surface name after '%s'",
                     im->path, name, SURFACE_PREFIX);
    HB_CALL(g->surface = surface_index(im, s));
  } else {
    HB_CALL(g->part = mesh_add_part(im->m, name, im->err));
  }
  im->ng++;
  return HB_OK;
}

static int collect_groups(importer *im, const struct aiNode *nd, const xform *parent, int depth) {
  if (depth > MAX_NODE_DEPTH)
    return hb_fail(im->err, HB_ERR_PARSE, "%s: scene nodes nested deeper than %d", im->path,
                   MAX_NODE_DEPTH);
  xform T;
  xform_compose(parent, &nd->mTransformation, &T);
  HB_CALL(add_group(im, nd, &T));
  for (unsigned i = 0; i < nd->mNumChildren; i++)
    HB_CALL(collect_groups(im, nd->mChildren[i], &T, depth + 1));
  return HB_OK;
}

/* first_face of each group: faces of its part/surface in earlier groups. */
static int number_groups(importer *im) {
  int np = mesh_num_parts(im->m);
  hb_int *count = hb_calloc((size_t)np + (size_t)im->nsurf, sizeof *count, im->err);
  if (!count) return HB_ERR_MEM;
  for (int i = 0; i < im->ng; i++) {
    group *g = &im->g[i];
    hb_int *c = g->part >= 0 ? &count[g->part] : &count[np + g->surface];
    g->first_face = *c;
    *c += g->nfaces;
  }
  free(count);
  return HB_OK;
}

static int find_root(int *bond, int p) {
  while (bond[p] != p) p = bond[p] = bond[bond[p]];
  return p;
}

/* Bond classes: one per part, unions for bonded pairs (transitively), one for bond_all. */
static int make_bonds(importer *im) {
  int np = mesh_num_parts(im->m);
  im->bond = hb_calloc((size_t)np, sizeof *im->bond, im->err);
  if (!im->bond) return HB_ERR_MEM;
  for (int p = 0; p < np; p++) im->bond[p] = im->opts->bond_all ? 0 : p;
  for (int i = 0; i < im->opts->num_bonded; i++) {
    int ab[2];
    for (int j = 0; j < 2; j++) {
      const char *name = im->opts->bonded ? im->opts->bonded[2 * i + j] : NULL;
      ab[j] = name ? mesh_find_part(im->m, name) : -1;
      if (ab[j] < 0)
        return hb_fail(im->err, HB_ERR_VALUE, "%s: bonded pair %d: the file has no part '%s'",
                       im->path, i + 1, name ? name : "(null)");
    }
    im->bond[find_root(im->bond, ab[0])] = find_root(im->bond, ab[1]);
  }
  for (int p = 0; p < np; p++) im->bond[p] = find_root(im->bond, p);
  return HB_OK;
}

/* Checks every face of g (quad, valid finite corners) and grows the bounding box. */
static int scan_group(const importer *im, const group *g, double lo[3], double hi[3],
                      double *maxabs) {
  hb_int k = g->first_face;
  for (unsigned mi = 0; mi < g->node->mNumMeshes; mi++) {
    const struct aiMesh *me = group_mesh(im, g, mi);
    for (unsigned fi = 0; fi < me->mNumFaces; fi++) {
      const struct aiFace *f = &me->mFaces[fi];
      k++;
      if (f->mNumIndices != 4 || !f->mIndices)
        return hb_fail(im->err, HB_ERR_MESH, "%s: %s '%s', face %lld: a polygon of %u corners; "
                       "the convention carries quads only", im->path, group_kind(g), g->name,
                       (long long)k, f->mNumIndices);
      for (int c = 0; c < 4; c++) {
        double p[3];
        if (f->mIndices[c] >= me->mNumVertices || !me->mVertices)
          return hb_fail(im->err, HB_ERR_PARSE, "%s: %s '%s', face %lld: vertex index out of "
                         "range", im->path, group_kind(g), g->name, (long long)k);
        corner(g, me, f->mIndices[c], p);
        for (int d = 0; d < 3; d++) {
          if (!isfinite(p[d]))
            return hb_fail(im->err, HB_ERR_MESH, "%s: %s '%s', face %lld: corner %d has a "
                           "non-finite coordinate", im->path, group_kind(g), g->name,
                           (long long)k, c + 1);
          lo[d] = fmin(lo[d], p[d]);
          hi[d] = fmax(hi[d], p[d]);
          *maxabs = fmax(*maxabs, fabs(p[d]));
        }
      }
    }
  }
  if (g->part >= 0 && g->nfaces % 6 != 0)
    return hb_fail(im->err, HB_ERR_MESH, "%s: part '%s' has %lld faces (faces %lld-%lld), not a "
                   "multiple of six: every hexahedron is a run of six quads", im->path, g->name,
                   (long long)g->nfaces, (long long)g->first_face + 1,
                   (long long)(g->first_face + g->nfaces));
  return HB_OK;
}

/* Merge tolerance from the bounding box of every corner. */
static int scan_all(importer *im) {
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  double maxabs = 0;
  int parts = 0;
  for (int i = 0; i < im->ng; i++) {
    HB_CALL(scan_group(im, &im->g[i], lo, hi, &maxabs));
    parts += im->g[i].part >= 0;
  }
  if (!parts)
    return hb_fail(im->err, HB_ERR_MESH, "%s: no parts: the file has no quad faces outside "
                   "'%s' groups", im->path, SURFACE_PREFIX);
  double size = sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                     (hi[2] - lo[2]) * (hi[2] - lo[2]));
  if (!isfinite(size))
    return hb_fail(im->err, HB_ERR_MESH, "%s: coordinates too large (bounding box %g m)",
                   im->path, size);
  double rel = im->opts->merge_rel > 0 ? im->opts->merge_rel : MERGE_REL_DEFAULT;
  im->tol = fmax(rel * size, FLOAT_FLOOR * maxabs);
  if (!(im->tol > 0)) im->tol = 1; /* every corner at the origin: any tolerance will do */
  return HB_OK;
}

static int is_obj(const char *path) {
  size_t n = strlen(path);
  return n >= 4 && strcasecmp(path + n - 4, ".obj") == 0;
}

/* "v x y z ..." -> x; 0 for any other line. */
static int parse_vline(const char *s, double x[3]) {
  while (*s == ' ' || *s == '\t') s++;
  if (s[0] != 'v' || (s[1] != ' ' && s[1] != '\t')) return 0;
  s += 2;
  for (int d = 0; d < 3; d++) {
    char *end;
    x[d] = strtod(s, &end);
    if (end == s || !isfinite(x[d])) return 0;
    s = end;
  }
  return 1;
}

/* The `v` lines of an OBJ file in double precision (assimp keeps floats): those the index
 * check read on its pass over the file, or, when it left the file to assimp, the file read
 * again. A file we cannot re-read just keeps assimp's coordinates. */
static int read_vlines(importer *im) {
  HB_CALL(grid_init(&im->vlines, im->tol, im->err));
  if (!is_obj(im->path)) return HB_OK;
  if (im->vx_read) {
    for (long long i = 0; i < im->nvx; i++) {
      hb_int id = grid_add(&im->vlines, im->vx + 3 * i, 0, im->err);
      if (id < 0) return (int)id;
    }
    return HB_OK;
  }
  FILE *f = fopen(im->path, "rb");
  if (!f) return HB_OK;
  char *line = NULL;
  size_t cap = 0;
  int rc = HB_OK;
  while (rc == HB_OK && getline(&line, &cap, f) >= 0) {
    double x[3];
    if (parse_vline(line, x)) {
      hb_int id = grid_add(&im->vlines, x, 0, im->err);
      if (id < 0) rc = (int)id;
    }
  }
  free(line);
  fclose(f);
  return rc;
}

/* Node id of corner p in bond class cls by the spatial hash: an existing node within tol,
 * or a new one. */
static int merge_corner_grid(importer *im, const double p[3], int cls, hb_int *id) {
  *id = grid_nearest(&im->nodes, p, cls);
  if (*id >= 0) return HB_OK;
  const double *x = p;
  if (im->vlines.n > 0) {
    hb_int v = grid_nearest(&im->vlines, p, -1);
    if (v >= 0) x = im->vlines.x + 3 * v;
  }
  HB_CALL(mesh_add_node(im->m, x, id, im->err));
  hb_int gid = grid_add(&im->nodes, p, cls, im->err);
  return gid < 0 ? (int)gid : HB_OK;
}

/* Recent corners, direct-mapped by their coordinates' bits: a hexahedron's 24 face corners
 * are its 8 nodes three times each, and neighbours in file order share nodes, so most
 * corners repeat one seen a moment ago. A hit is a node of the same class at exactly p,
 * which is what grid_nearest's exact probe returns (a class has one node per point: a
 * second one within tol is never made); the memo only spares the spatial hash's cache
 * misses. */
#define MEMO_SLOTS 8192 /* a power of two; 40 bytes each */
typedef struct memo_slot {
  double x[3];
  int cls; /* -1: empty */
  hb_int id;
} memo_slot;

static size_t memo_index(const double p[3], int cls) {
  uint64_t b[3], h = (uint64_t)cls * 0x9e3779b97f4a7c15ULL;
  memcpy(b, p, sizeof b);
  for (int i = 0; i < 3; i++) h = (h ^ b[i]) * 0xff51afd7ed558ccdULL, h ^= h >> 29;
  return (size_t)(h & (MEMO_SLOTS - 1));
}

static int memo_init(importer *im) {
  im->memo = hb_calloc(MEMO_SLOTS, sizeof *im->memo, im->err);
  if (!im->memo) return HB_ERR_MEM;
  for (int i = 0; i < MEMO_SLOTS; i++) im->memo[i].cls = -1;
  return HB_OK;
}

/* Node id of corner p in bond class cls: an existing node within tol, or a new one. */
static int merge_corner(importer *im, const double p[3], int cls, hb_int *id) {
  memo_slot *ms = im->memo + memo_index(p, cls);
  if (ms->cls == cls && memcmp(ms->x, p, sizeof ms->x) == 0) {
    *id = ms->id;
    return HB_OK;
  }
  HB_CALL(merge_corner_grid(im, p, cls, id));
  memcpy(ms->x, p, sizeof ms->x);
  ms->cls = cls;
  ms->id = *id;
  return HB_OK;
}

/* ---- cells from runs of six faces ----------------------------------------------------- */

static int cell_fail(const importer *im, const group *g, hb_int cell, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
static int cell_fail(const importer *im, const group *g, hb_int cell, const char *fmt, ...) {
  char msg[1024];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  return hb_fail(im->err, HB_ERR_MESH, "%s: part '%s', cell %lld (faces %lld-%lld): %s", im->path,
                 g->name, (long long)cell, (long long)(6 * cell - 5), (long long)(6 * cell), msg);
}

/* +1 when quad p is quad q turned, -1 when it is q reversed, 0 when another node set. */
static int quad_orient(const hb_int p[4], const hb_int q[4]) {
  for (int r = 0; r < 4; r++) {
    int same = 1, rev = 1;
    for (int i = 0; i < 4; i++) {
      same &= p[i] == q[(i + r) & 3];
      rev &= p[i] == q[(r - i + 4) & 3];
    }
    if (same) return 1;
    if (rev) return -1;
  }
  return 0;
}

/* Nodes 0..7 from faces 4 {0,3,2,1} and 5 {4,5,6,7}; with reversed, from the faces read
 * backwards (a cell wound inside out). Returns the first face 0..3 that does not fit, or -1. */
static int nodes_from_faces(const hb_int f[6][4], int reversed, hb_int n[8]) {
  hb_int q[6][4];
  for (int k = 0; k < 6; k++)
    for (int i = 0; i < 4; i++) q[k][i] = reversed ? f[k][3 - i] : f[k][i];
  for (int i = 0; i < 4; i++) {
    n[MESH_HEX_FACE[4][i]] = q[4][i];
    n[MESH_HEX_FACE[5][i]] = q[5][i];
  }
  for (int k = 0; k < 4; k++) {
    hb_int e[4];
    for (int i = 0; i < 4; i++) e[i] = n[MESH_HEX_FACE[k][i]];
    if (quad_orient(q[k], e) != 1) return k;
  }
  return -1;
}

static int check_distinct(const importer *im, const group *g, hb_int cell, const hb_int f[6][4]) {
  for (int k = 0; k < 6; k++)
    for (int i = 0; i < 4; i++)
      for (int j = i + 1; j < 4; j++)
        if (f[k][i] == f[k][j])
          return cell_fail(im, g, cell, "degenerate cell: corners %d and %d of face %lld are one "
                           "node (closer than the merge tolerance %.3g m)", i + 1, j + 1,
                           (long long)(6 * cell - 5 + k), im->tol);
  hb_int n[8];
  for (int i = 0; i < 4; i++) n[i] = f[4][i], n[4 + i] = f[5][i];
  for (int i = 0; i < 8; i++)
    for (int j = i + 1; j < 8; j++)
      if (n[i] == n[j])
        return cell_fail(im, g, cell, "degenerate cell: its bottom and top faces (faces %lld, "
                         "%lld) share node %lld", (long long)(6 * cell - 1),
                         (long long)(6 * cell), (long long)n[i]);
  return HB_OK;
}

/* The 12 edges of a closed hexahedron each bound exactly two of its faces. */
static int check_closed(const importer *im, const group *g, hb_int cell, const hb_int f[6][4]) {
  for (int k = 0; k < 6; k++)
    for (int i = 0; i < 4; i++) {
      hb_int a = f[k][i], b = f[k][(i + 1) & 3];
      int count = 0;
      for (int l = 0; l < 6; l++)
        for (int j = 0; j < 4; j++) {
          hb_int c = f[l][j], d = f[l][(j + 1) & 3];
          count += (a == c && b == d) || (a == d && b == c);
        }
      if (count != 2) {
        const double *x = mesh_coords(im->m);
        return cell_fail(im, g, cell, "faces do not close: edge %lld-%lld is shared by %d "
                         "face(s), expected 2 (nodes at (%.9g, %.9g, %.9g) and (%.9g, %.9g, "
                         "%.9g))", (long long)a, (long long)b, count, x[3 * a], x[3 * a + 1],
                         x[3 * a + 2], x[3 * b], x[3 * b + 1], x[3 * b + 2]);
      }
    }
  return HB_OK;
}

static int build_cell(importer *im, const group *g, hb_int cell, const hb_int f[6][4]) {
  static const char *const face_name[4] = {"xi=-1", "xi=+1", "eta=-1", "eta=+1"};
  HB_CALL(check_distinct(im, g, cell, f));
  HB_CALL(check_closed(im, g, cell, f));
  hb_int n[8], r[8];
  int bad = nodes_from_faces(f, 0, n);
  if (bad >= 0 && nodes_from_faces(f, 1, r) < 0)
    return cell_fail(im, g, cell, "faces are wound inward: each quad's corners must run "
                     "counter-clockwise seen from outside the cell");
  if (bad >= 0)
    return cell_fail(im, g, cell, "face %lld should be local face %d (%s) {%lld %lld %lld %lld} "
                     "of MESH_HEX_FACE order (outward), found {%lld %lld %lld %lld}",
                     (long long)(6 * cell - 5 + bad), bad, face_name[bad],
                     (long long)n[MESH_HEX_FACE[bad][0]], (long long)n[MESH_HEX_FACE[bad][1]],
                     (long long)n[MESH_HEX_FACE[bad][2]], (long long)n[MESH_HEX_FACE[bad][3]],
                     (long long)f[bad][0], (long long)f[bad][1], (long long)f[bad][2],
                     (long long)f[bad][3]);
  hb_int id;
  HB_CALL(mesh_add_cell(im->m, g->part, n, &id, im->err));
  int rc = mesh_check_cell(im->m, id, im->err);
  if (rc < 0) {
    char msg[sizeof im->err->msg];
    snprintf(msg, sizeof msg, "%s", im->err->msg);
    return cell_fail(im, g, cell, "%s", msg);
  }
  return HB_OK;
}

static int read_cells(importer *im, const group *g) {
  int cls = im->bond[g->part], k = 0;
  hb_int f[6][4], face = g->first_face;
  for (unsigned mi = 0; mi < g->node->mNumMeshes; mi++) {
    const struct aiMesh *me = group_mesh(im, g, mi);
    for (unsigned fi = 0; fi < me->mNumFaces; fi++) {
      for (int c = 0; c < 4; c++) {
        double p[3];
        corner(g, me, me->mFaces[fi].mIndices[c], p);
        HB_CALL(merge_corner(im, p, cls, &f[k][c]));
      }
      face++;
      if (++k < 6) continue;
      HB_CALL(build_cell(im, g, face / 6, f));
      k = 0;
    }
  }
  return HB_OK;
}

/* ---- surfaces ------------------------------------------------------------------------- */

static int build_face_hash(importer *im) {
  hb_int nf = 6 * mesh_num_cells(im->m);
  im->face_taken = hb_calloc((size_t)nf, sizeof *im->face_taken, im->err);
  if (!im->face_taken) return HB_ERR_MEM;
  return mesh_faces_build(im->m, &im->faces, im->err);
}

/* Cell faces (6*cell+face) with node set p; orient[] is quad_orient of p against each. */
static int find_faces(const importer *im, const hb_int p[4], hb_int out[], int orient[], int n,
                      int max) {
  hb_int cand[MAX_MATCH + 8], q[4];
  int nc = mesh_faces_find(&im->faces, p, cand, MAX_MATCH + 8);
  for (int i = 0; i < nc && i < MAX_MATCH + 8; i++) {
    mesh_cell_face_nodes(im->m, cand[i], q);
    int o = quad_orient(p, q);
    if (o == 0 || n >= max) continue;
    out[n] = cand[i];
    orient[n++] = o;
  }
  return n;
}

static int surf_fail(const importer *im, const group *g, hb_int face, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
static int surf_fail(const importer *im, const group *g, hb_int face, const char *fmt, ...) {
  char msg[1024];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  return hb_fail(im->err, HB_ERR_MESH, "%s: surface group '%s', face %lld: %s", im->path,
                 g->name, (long long)face, msg);
}

/* All cell faces whose nodes (of one bond class) sit at the corners p. */
static int match_quad(const importer *im, const group *g, hb_int face, const double p[4][3],
                      hb_int out[], int orient[], int *n) {
  int tags[MAX_CAND];
  int nt = grid_tags_near(&im->nodes, p[0], tags, MAX_CAND);
  *n = 0;
  for (int t = 0; t < nt; t++) {
    hb_int q[4];
    int ok = 1;
    for (int c = 0; c < 4 && ok; c++) ok = (q[c] = grid_nearest(&im->nodes, p[c], tags[t])) >= 0;
    if (ok) *n = find_faces(im, q, out, orient, *n, MAX_MATCH);
  }
  for (int c = 0; c < 4 && *n == 0; c++)
    if (grid_tags_near(&im->nodes, p[c], tags, 1) == 0)
      return surf_fail(im, g, face, "corner %d at (%.9g, %.9g, %.9g) is no node of any cell",
                       c + 1, p[c][0], p[c][1], p[c][2]);
  if (*n == 0)
    return surf_fail(im, g, face, "matches no cell face (corners at (%.9g, %.9g, %.9g), ... "
                     "are nodes, but of no single cell face)", p[0][0], p[0][1], p[0][2]);
  return HB_OK;
}

/* Of the cell faces a patch quad matches, the one it is wound like (when several). */
static int pick_face(const importer *im, const group *g, hb_int face, const hb_int cf[],
                     const int orient[], int n, hb_int *pick) {
  if (n == 1) {
    *pick = cf[0];
    return HB_OK;
  }
  int same = 0;
  for (int i = 0; i < n; i++)
    if (orient[i] > 0) *pick = cf[i], same++;
  if (same == 1) return HB_OK;
  return surf_fail(im, g, face, "ambiguous: it matches %d cell faces (%d wound like it), e.g. "
                   "mesh cells %lld and %lld", n, same, (long long)(cf[0] / 6),
                   (long long)(cf[1] / 6));
}

static int read_surface_group(importer *im, const group *g) {
  hb_int face = g->first_face;
  for (unsigned mi = 0; mi < g->node->mNumMeshes; mi++) {
    const struct aiMesh *me = group_mesh(im, g, mi);
    for (unsigned fi = 0; fi < me->mNumFaces; fi++) {
      double p[4][3];
      hb_int cf[MAX_MATCH], pick = -1;
      int orient[MAX_MATCH], n;
      face++;
      for (int c = 0; c < 4; c++) corner(g, me, me->mFaces[fi].mIndices[c], p[c]);
      HB_CALL(match_quad(im, g, face, p, cf, orient, &n));
      HB_CALL(pick_face(im, g, face, cf, orient, n, &pick));
      if (im->face_taken[pick] == g->surface + 1)
        return surf_fail(im, g, face, "the same cell face (mesh cell %lld, local face %d) is "
                         "already in surface '%s'", (long long)(pick / 6), (int)(pick % 6),
                         im->surf_names[g->surface]);
      im->face_taken[pick] = g->surface + 1;
      HB_CALL(mesh_add_surface_face(im->m, im->surf_names[g->surface], pick / 6,
                                    (int)(pick % 6), im->err));
    }
  }
  return HB_OK;
}

static int read_surfaces(importer *im) {
  if (im->nsurf == 0) return HB_OK;
  HB_CALL(build_face_hash(im));
  for (int s = 0; s < im->nsurf; s++) /* one surface at a time: face_taken marks it */
    for (int i = 0; i < im->ng; i++)
      if (im->g[i].surface == s) HB_CALL(read_surface_group(im, &im->g[i]));
  return HB_OK;
}

/* ---- driver ---------------------------------------------------------------------------- */

/* ---- OBJ face indices, before assimp -------------------------------------------------- */

/* assimp 5.2 resolves OBJ vertex indices only after it has built its meshes, and leaks them
 * when one is out of range ("OBJ: vertex index out of range"). This pass rejects such a
 * file first and names the line. It mirrors how assimp reads the file:
 * - statements are what IOStreamBuffer::getNextDataLine returns. They end at \n \r \f \0,
 *   and a backslash before a line end skips to the next \n;
 * - the keyword is the statement's first character;
 * - a vertex is a `v` statement with 3, 4 or 6 numbers;
 * - in a face statement, each whitespace-separated corner's leading integer is the vertex
 *   index (atoi), and relative indices count from the vertices so far.
 * Where that reading is uncertain, the pass lets the file through to assimp: a `v` line
 * counts unless it surely has too few or too many numbers, and a face statement is judged
 * only as far as its reading is certain. A `cstype` block, or a `v` statement with a
 * backslash just before a line end, leaves the whole file to assimp. */
typedef struct obj_scan {
  long long nv;        /* `v` statements so far that assimp may keep (an upper bound) */
  long long max_idx;   /* largest positive vertex index, its line and corner */
  long long max_line;
  int max_corner;
  long long rel_idx;   /* first relative index reaching before vertex 1, or 0 */
  long long rel_line, rel_nv;
  int rel_corner;
  int has_vt, has_vn;  /* `vt` / `vn` statements so far */
  long long wide_idx;  /* first vertex index beyond 32 bits (assimp's atoi wraps it), or 0 */
  long long wide_line;
  int wide_corner;
  long long bad_v_line; /* first `v` statement surely not of 3, 4 or 6 numbers, or 0 */
  int bad_v_count;
  int give_up;         /* leave the file to assimp */
  double *vx;          /* the `v` statements' coordinates in double (read_vlines') */
  long long nvx, capvx;
  int nomem;
} obj_scan;

static int obj_line_end(int c) { return c == '\n' || c == '\r' || c == '\f' || c == '\0'; }

/* 1 when the token s..end is a decimal number as a whole. */
static int obj_number_token(const char *s, const char *end) {
  char buf[64], *e;
  if (end - s >= (ptrdiff_t)sizeof buf) return 0;
  memcpy(buf, s, (size_t)(end - s));
  buf[end - s] = 0;
  (void)strtod(buf, &e);
  return e != buf && !*e && strspn(buf, "0123456789+-.eE") == (size_t)(end - s);
}

static void obj_vertex(obj_scan *sc, const char *s, const char *end, long long line) {
  /* assimp keeps a `v` line of 3, 4 or 6 numeric components; count it unless the number of
   * tokens that may be numeric (kmin surely, kmax at most) rules that out. A line of plain
   * numbers only (ntok of them, no comment) has a certain count: another one is an error
   * reported at the line itself, not at a later face that misses the vertex. */
  int kmin = 0, kmax = 0, comment = 0, ntok = 0, plain = 1;
  for (const char *q = s + 1; q < end;) {
    while (q < end && (*q == ' ' || *q == '\t')) q++;
    if (q == end) break;
    comment |= *q == '#';
    kmin += !comment && *q >= '0' && *q <= '9';
    kmax += strchr("0123456789+-.nNiI", *q) != NULL;
    const char *t = q;
    while (q < end && *q != ' ' && *q != '\t') q++;
    ntok++;
    plain &= !comment && obj_number_token(t, q);
  }
  if (plain && ntok != 3 && ntok != 4 && ntok != 6 && !sc->bad_v_line)
    sc->bad_v_line = line, sc->bad_v_count = ntok;
  for (int k = 3; k <= 6; k++)
    if (k != 5 && kmin <= k && k <= kmax) {
      sc->nv++;
      break;
    }
}

/* assimp's ObjFileParser::getFace: after the keyword, walk the characters; '/' moves to the
 * next slot of a corner, a blank starts a new corner, anything else is atoi()'s value and
 * skips as many characters as that value has digits (and sign). */
static void obj_face(obj_scan *sc, const char *s, const char *end, long long line) {
  const char *q = s;
  while (q < end && *q != ' ' && *q != '\t') q++;
  while (q < end && (*q == ' ' || *q == '\t')) q++;
  int slot = 0, corner = 0;
  while (q < end && *q != '#') {
    int step = 1;
    if (*q == '/') {
      slot++;
    } else if (*q == ' ' || *q == '\t') {
      slot = 0;
    } else if (*q == '\v') {
      return; /* a blank to newer assimp versions, part of a number to older ones */
    } else {
      long long v64 = strtoll(q, NULL, 10);
      if (slot == 0 && (v64 > INT_MAX || v64 < INT_MIN)) { /* atoi would wrap it */
        if (!sc->wide_idx) sc->wide_idx = v64, sc->wide_line = line, sc->wide_corner = corner + 1;
        return;
      }
      int v = (int)v64; /* glibc's atoi, which assimp calls */
      if (slot == 1 && !sc->has_vt && sc->has_vn) slot = 2; /* as assimp: v//vn */
      if (v == 0 || slot > 2) return;   /* assimp: "invalid face index" / skips the rest */
      step += v < 0;
      for (int t = v / 10; t != 0; t /= 10) step++;
      if (slot == 0) {
        corner++;
        if (v > 0 && v > sc->max_idx) {
          sc->max_idx = v, sc->max_line = line, sc->max_corner = corner;
        } else if (v < 0 && sc->nv + v < 0 && sc->rel_idx == 0) {
          sc->rel_idx = v, sc->rel_line = line, sc->rel_nv = sc->nv, sc->rel_corner = corner;
        }
      }
    }
    if (step > end - q) return; /* assimp would read past the statement */
    q += step;
  }
}

/* The coordinates of `v` statement s (NUL-ended), as read_vlines would read its line. */
static void obj_keep_vertex(obj_scan *sc, const char *s) {
  double x[3];
  if (sc->nomem || !parse_vline(s, x)) return;
  if (sc->nvx == sc->capvx) {
    long long cap = sc->capvx ? 2 * sc->capvx : 4096;
    double *t = realloc(sc->vx, (size_t)cap * 3 * sizeof *t);
    if (!t) {
      sc->nomem = 1;
      return;
    }
    sc->vx = t, sc->capvx = cap;
  }
  memcpy(sc->vx + 3 * sc->nvx++, x, sizeof x);
}

/* One statement s..end (as getNextDataLine returns it, without its final '\n'). */
static void obj_statement(obj_scan *sc, const char *s, const char *end, long long line) {
  const char *e = s;
  while (e < end && !obj_line_end(*e)) e++; /* assimp's parsers stop at the first line end */
  if (e == s) return;
  if (s[0] == 'v' && e - s > 1 && (s[1] == ' ' || s[1] == '\t')) {
    for (const char *b = s; b < end; b++) /* getNumComponents would read past a "\\\n" */
      if (*b == '\\' && (b + 1 == end || obj_line_end(b[1]))) sc->give_up = 1;
    obj_vertex(sc, s, e, line);
    obj_keep_vertex(sc, s);
  } else if (s[0] == 'v' && e - s > 1) {
    sc->has_vt |= s[1] == 't';
    sc->has_vn |= s[1] == 'n';
  } else if (e - s >= 6 && memcmp(s, "cstype", 6) == 0) {
    sc->give_up = 1; /* assimp skips to `end` */
  } else if (s[0] == 'f' || s[0] == 'l' || s[0] == 'p') {
    obj_face(sc, s, e, line);
  }
}

/* The file as IOStreamBuffer<char>::getNextDataLine (assimp 5.2) cuts it, read by physical
 * lines (getline): a statement ends at a line end; a backslash followed by a line end skips
 * to just after the next '\n' and the statement goes on with whatever comes next. */
typedef struct obj_reader {
  FILE *f;
  char *buf;          /* current physical line */
  size_t cap;
  ssize_t len, pos;   /* len < 0: end of file */
  long long line;     /* number of the current physical line */
} obj_reader;

static void obj_next_line(obj_reader *r) {
  r->len = getline(&r->buf, &r->cap, r->f);
  r->pos = 0;
  r->line++;
}

/* Character i places ahead, '\n' past the end of the file (assimp's cache is '\n'-filled). */
static int obj_peek(const obj_reader *r, ssize_t i) {
  return r->len >= 0 && r->pos + i < r->len ? (unsigned char)r->buf[r->pos + i] : '\n';
}

static void obj_advance(obj_reader *r) {
  if (r->len >= 0 && ++r->pos >= r->len) obj_next_line(r);
}

/* The rest of the current physical line as one statement when it is one: no backslash and
 * no line end before its '\n' (almost every line of a file we wrote); its length, or -1. */
static ssize_t obj_plain_line(const obj_reader *r) {
  if (r->len < 0 || r->pos != 0 || r->len == 0 || r->buf[r->len - 1] != '\n') return -1;
  for (ssize_t i = 0; i < r->len - 1; i++) {
    char c = r->buf[i];
    if (c == '\\' || c == '\r' || c == '\f' || c == '\0') return -1;
  }
  return r->len - 1;
}

static int check_obj_indices(importer *im) {
  if (!is_obj(im->path)) return HB_OK;
  obj_reader r = {.f = fopen(im->path, "rb")};
  if (!r.f) return HB_OK; /* open_scene reports it */
  obj_scan sc = {0};
  char *st = NULL;
  size_t cap = 0;
  int rc = HB_OK;
  obj_next_line(&r);
  for (int first = 1; r.len >= 0 && !sc.give_up && rc == HB_OK; first = 0) {
    size_t n = 0;
    long long line = r.line;
    ssize_t plain = first ? -1 : obj_plain_line(&r);
    if (plain >= 0) { /* the fast path: the line is the statement */
      r.buf[plain] = 0; /* strtol and parse_vline stop there */
      obj_statement(&sc, r.buf, r.buf + plain, line);
      obj_next_line(&r);
      continue;
    }
    for (;;) {
      if (obj_peek(&r, 0) == '\\' && obj_line_end(obj_peek(&r, 1))) {
        obj_advance(&r);
        while (r.len >= 0 && obj_peek(&r, 0) != '\n') obj_advance(&r);
        obj_advance(&r);
      } else if (obj_line_end(obj_peek(&r, 0))) {
        break;
      }
      if (n + 1 >= cap) {
        char *t = hb_realloc(st, cap = cap ? 2 * cap : 256, 1, im->err);
        if (!t) {
          rc = HB_ERR_MEM;
          break;
        }
        st = t;
      }
      st[n++] = (char)obj_peek(&r, 0);
      obj_advance(&r);
      if (r.len < 0) break;
    }
    obj_advance(&r); /* the line end */
    if (st) st[n] = 0; /* strtol stops there at the latest */
    const char *s = st ? st : "";
    if (first && n >= 3 && memcmp(s, "\xEF\xBB\xBF", 3) == 0) s += 3, n -= 3;
    if (rc == HB_OK) obj_statement(&sc, s, s + n, line);
  }
  free(st);
  free(r.buf);
  fclose(r.f);
  if (rc == HB_OK && !sc.give_up && !sc.nomem) /* read_vlines takes them */
    im->vx = sc.vx, im->nvx = sc.nvx, im->vx_read = 1;
  else
    free(sc.vx);
  if (rc < 0 || sc.give_up) return rc;
  if (sc.bad_v_line)
    return hb_fail(im->err, HB_ERR_PARSE, "%s:%lld: a `v` line with %d numbers (expected 3, 4 "
                   "or 6: x y z [w | r g b])", im->path, sc.bad_v_line, sc.bad_v_count);
  if (sc.wide_idx)
    return hb_fail(im->err, HB_ERR_PARSE, "%s:%lld: face corner %d: vertex index %lld out of "
                   "range (the file has %lld vertices)", im->path, sc.wide_line, sc.wide_corner,
                   sc.wide_idx, sc.nv);
  if (sc.max_idx > sc.nv)
    return hb_fail(im->err, HB_ERR_PARSE, "%s:%lld: face corner %d: vertex index %lld out of "
                   "range (the file has %lld vertices)", im->path, sc.max_line, sc.max_corner,
                   sc.max_idx, sc.nv);
  if (sc.rel_idx)
    return hb_fail(im->err, HB_ERR_PARSE, "%s:%lld: face corner %d: relative vertex index %lld "
                   "out of range (only %lld vertices precede it)", im->path, sc.rel_line,
                   sc.rel_corner, sc.rel_idx, sc.rel_nv);
  return HB_OK;
}

/* ---- PLY / OFF declared counts, before assimp ---------------------------------------- */

/* The element counts a PLY header ("element NAME COUNT" lines up to end_header) or an OFF
 * header ("[C|N|ST]OFF", then "NV NF NE") declares, summed into *declared (0: none found or
 * another format); *line is the line of the largest count and *what its element. */
static void header_counts(FILE *f, int ply, double *declared, double *largest, long *line,
                          char what[32]) {
  char buf[512];
  long ln = 0;
  int off_counts = !ply;
  *declared = *largest = 0;
  while (fgets(buf, sizeof buf, f) && ln < 1000) {
    ln++;
    char name[32];
    double n[3] = {0, 0, 0};
    if (ply && !strncmp(buf, "end_header", 10)) return;
    if (ply && sscanf(buf, "element %31s %lf", name, &n[0]) == 2) {
      *declared += n[0];
      if (n[0] > *largest) *largest = n[0], *line = ln, snprintf(what, 32, "%s", name);
      continue;
    }
    if (ply || buf[0] == '#' || strspn(buf, " \t\r\n") == strlen(buf)) continue;
    const char *q = strstr(buf, "OFF");
    if (ln == 1 && q) q += 3; else q = buf; /* counts may follow the keyword on its line */
    if (off_counts && sscanf(q, "%lf %lf %lf", &n[0], &n[1], &n[2]) >= 2) {
      *declared = n[0] + n[1];
      *largest = fmax(n[0], n[1]), *line = ln;
      snprintf(what, 32, "%s", n[0] >= n[1] ? "vertex" : "face");
      return;
    }
    if (ln > 1) return;
  }
}

/* A PLY or OFF file whose header declares more elements than the file has bytes (each takes
 * at least one) is refused before assimp reserves memory for them (2e9 vertices declared in
 * a 176-byte file otherwise take minutes and gigabytes). */
static int check_declared_counts(const importer *im, long long size) {
  const char *dot = strrchr(im->path, '.');
  if (!dot || (strcasecmp(dot, ".ply") && strcasecmp(dot, ".off"))) return HB_OK;
  FILE *f = fopen(im->path, "rb");
  if (!f) return HB_OK; /* aiImportFile reports it */
  double declared, largest;
  long line = 0;
  char what[32] = "";
  header_counts(f, !strcasecmp(dot, ".ply"), &declared, &largest, &line, what);
  fclose(f);
  if (declared >= 0 && declared <= (double)size) return HB_OK;
  return hb_fail(im->err, HB_ERR_PARSE, "%s:%ld: the header declares %.0f %s elements, more "
                 "than the file's %lld bytes can hold", im->path, line, largest, what, size);
}

/* assimp's message, with context for the one its C++ library throws without any. */
static int assimp_fail(const importer *im) {
  const char *e = aiGetErrorString();
  if (e && strstr(e, "bad_alloc"))
    return hb_fail(im->err, HB_ERR_MEM, "mesh %s: out of memory while assimp read it (%s)",
                   im->path, e);
  return hb_fail(im->err, HB_ERR_PARSE, "%s: assimp cannot read it: %s", im->path, e);
}

static int open_scene(importer *im) {
  struct stat st;
  if (stat(im->path, &st) != 0)
    return hb_fail(im->err, HB_ERR_IO, "%s: cannot open: %s", im->path, strerror(errno));
  if (!S_ISREG(st.st_mode)) return hb_check_regular_file(im->path, im->err);
  if (st.st_size == 0)
    return hb_fail(im->err, HB_ERR_PARSE, "%s: empty file (no parts, no hexahedra)", im->path);
  HB_CALL(check_declared_counts(im, (long long)st.st_size));
  HB_CALL(check_obj_indices(im));
  im->sc = aiImportFile(im->path, 0); /* no triangulation, no reordering post-processing */
  if (!im->sc) return assimp_fail(im);
  if (!im->sc->mRootNode)
    return hb_fail(im->err, HB_ERR_MESH, "%s: no parts: assimp found no scene", im->path);
  return HB_OK;
}

static int check_opts(const importer *im) {
  double r = im->opts->merge_rel;
  if (!(r >= 0 && r <= MERGE_REL_MAX))
    return hb_fail(im->err, HB_ERR_VALUE, "%s: merge_rel = %g, expected 0 (default %g) .. %g",
                   im->path, r, MERGE_REL_DEFAULT, MERGE_REL_MAX);
  if (im->opts->num_bonded < 0 || (im->opts->num_bonded > 0 && !im->opts->bonded))
    return hb_fail(im->err, HB_ERR_VALUE, "%s: num_bonded = %d without a bonded list",
                   im->path, im->opts->num_bonded);
  return HB_OK;
}

static int run(importer *im) {
  static const xform identity = {{{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}}, 1};
  HB_CALL(check_opts(im));
  HB_CALL(open_scene(im));
  HB_CALL(mesh_create(&im->m, im->err));
  HB_CALL(collect_groups(im, im->sc->mRootNode, &identity, 0));
  HB_CALL(number_groups(im));
  HB_CALL(scan_all(im));
  HB_CALL(make_bonds(im));
  HB_CALL(read_vlines(im));
  HB_CALL(grid_init(&im->nodes, im->tol, im->err));
  HB_CALL(memo_init(im));
  for (int i = 0; i < im->ng; i++)
    if (im->g[i].part >= 0) HB_CALL(read_cells(im, &im->g[i]));
  HB_CALL(read_surfaces(im));
  int rc = mesh_check(im->m, im->err);
  if (rc < 0) return hb_error_prefix(im->err, "%s", im->path);
  return HB_OK;
}

static int import_assimp(const char *path, const mesh_import_opts *opts, mesh **m,
                         hb_error *err) {
  static const mesh_import_opts defaults = {0};
  *m = NULL;
  importer im = {.path = path, .opts = opts ? opts : &defaults, .err = err};
  int rc = run(&im);
  if (im.sc) aiReleaseImport(im.sc);
  grid_free(&im.nodes);
  grid_free(&im.vlines);
  free(im.vx);
  free(im.g);
  free(im.surf_names);
  free(im.bond);
  mesh_faces_free(&im.faces);
  free(im.face_taken);
  free(im.memo);
  if (rc < 0) {
    mesh_destroy(&im.m);
    return rc;
  }
  *m = im.m;
  return HB_OK;
}

/* ---- dispatch on the extension --------------------------------------------------------- */

static int has_ext(const char *path, const char *ext) {
  size_t n = strlen(path), k = strlen(ext);
  return n > k && strcasecmp(path + n - k, ext) == 0;
}

static int is_gmsh_format(const char *path) {
  return has_ext(path, ".msh") || has_ext(path, ".bdf") || has_ext(path, ".nas") ||
         has_ext(path, ".unv");
}

/* Options of a node-based format: nodes are taken as given. */
static int check_node_opts(const char *path, const mesh_import_opts *o, hb_error *err) {
  if (o && !(o->merge_rel >= 0 && o->merge_rel <= MERGE_REL_MAX))
    return hb_fail(err, HB_ERR_VALUE, "%s: merge_rel = %g, expected 0 (default %g) .. %g", path,
                   o->merge_rel, MERGE_REL_DEFAULT, MERGE_REL_MAX);
  if (o && (o->bond_all || o->num_bonded != 0))
    return hb_fail(err, HB_ERR_VALUE, "%s: bonded parts are an option of the OBJ convention; "
                   "this format's nodes are taken as given: parts that share nodes are bonded, "
                   "parts with their own nodes at an interface are not (bond them in the "
                   "mesher)", path);
  return HB_OK;
}

int mesh_import(const char *path, const mesh_import_opts *opts, mesh **m, hb_error *err) {
  *m = NULL;
  if (has_ext(path, ".inp")) {
    HB_CALL(check_node_opts(path, opts, err));
    return mesh_read_inp(path, m, err);
  }
  if (is_gmsh_format(path)) {
    HB_CALL(check_node_opts(path, opts, err));
#ifdef HOTBOX_GMSH
    return mesh_read_gmsh(path, m, err);
#else
    return hb_fail(err, HB_ERR_VALUE, "%s: .msh, .bdf, .nas and .unv files are read through "
                   "the Gmsh library, and this hotbox was built without it (install "
                   "libgmsh-dev and configure again with -DHOTBOX_GMSH=ON)", path);
#endif
  }
  return import_assimp(path, opts, m, err);
}
