/* mesh/read_gmsh — Gmsh .msh (2.2, 4.1), Nastran .bdf / .nas and I-DEAS .unv meshes, read
 * through the Gmsh library's C API (gmshc.h; Debian libgmsh-dev, 4.8). Compiled only when
 * CMake finds Gmsh (HOTBOX_GMSH).
 *
 * 1. gmshInitialize (no configuration files, General.Terminal = 0: nothing printed), the
 *    logger on, gmshMerge of the file into an empty model. A failure (ierr), or an "Error"
 *    line in the log, becomes the error, with Gmsh's own words.
 * 2. Cells: the 8-node hexahedra (Gmsh type 5; its node order is VTK_HEXAHEDRON's) of every
 *    3D entity, numbered in the order of their element tags. Any other 3D element (20- and
 *    27-node hexahedra, tetrahedra, prisms, pyramids) fails, naming type and entity.
 * 3. Parts: the 3D physical groups, named by their physical names ("part<tag>" unnamed). An
 *    entity in no 3D group is part "volume<tag>"; in a file without 3D groups (.bdf: Gmsh
 *    makes an entity per property id) every entity is part "part<tag>". An entity in two 3D
 *    groups fails (a cell has one part).
 * 4. Nodes: the ones the hexahedra use, numbered in the order of their tags; their sharing is
 *    taken as given (parts that share nodes are bonded).
 * 5. Surfaces: the 2D physical groups (named, or "surface<tag>"); in a file without 2D groups
 *    every 2D entity that has elements is surface "surface<tag>". Their elements must be
 *    4-node quadrangles (type 3), each matched to the cell face with the same 4 nodes; of two
 *    (an interface inside the mesh) the one the quadrangle is wound outward from
 *    (MESH_HEX_FACE order) is taken. 1D and 0D elements are ignored.
 * Gmsh is one process-wide state and not thread-safe: a mutex keeps one reader in it at a
 * time, and the signal handlers Gmsh may install are put back afterwards. Gmsh crashes on some
 * malformed files: each file is read first in a forked child (probe_in_child), and a file
 * that crashes it is refused. */
#include "mesh/mesh_impl.h"

#include <errno.h>
#include <fcntl.h>
#include <gmshc.h>
#include <pthread.h>
#include <signal.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#define GMSH_HEX8 5
#define GMSH_QUAD4 3
#define NAME_LEN 128

static pthread_mutex_t gmsh_lock = PTHREAD_MUTEX_INITIALIZER;

typedef struct ghex {
  size_t tag;
  size_t node[8]; /* Gmsh node tags */
  int part;       /* index into greader.part */
} ghex;

typedef struct gpart {
  char name[NAME_LEN];
  int phys;    /* physical tag, or -1 for an entity outside any group */
  hb_int ncells;
  int mesh_id; /* mesh part id */
} gpart;

typedef struct gent { /* a 3D entity and its part */
  int tag, part;
} gent;

typedef struct greader {
  const char *path;
  hb_error *err;
  size_t *ntag;  /* Gmsh's node tags and coordinates (gmshFree) */
  double *nx;
  size_t nn;
  struct tag_index *sorted; /* node tags and indices, sorted by tag */
  hb_int *hb_id;  /* per node index: mesh node id or -1 */
  gpart *part;
  hb_int np, capp;
  gent *ent;
  hb_int nent, capent;
  ghex *hex;
  hb_int nh, caph;
  mesh *m;
  mesh_face_table ft;
  int *taken; /* per cell face: 1 + the surface that has it */
} greader;

/* The elements of one entity, as gmshModelMeshGetElements returns them. */
typedef struct gblock {
  int *type;
  size_t ntype;
  size_t **etag, *etag_n, etag_nn;
  size_t **ntag, *ntag_n, ntag_nn;
} gblock;

static void block_free(gblock *b) {
  for (size_t k = 0; k < b->etag_nn; k++) gmshFree(b->etag[k]);
  for (size_t k = 0; k < b->ntag_nn; k++) gmshFree(b->ntag[k]);
  gmshFree(b->type);
  gmshFree(b->etag);
  gmshFree(b->etag_n);
  gmshFree(b->ntag);
  gmshFree(b->ntag_n);
  memset(b, 0, sizeof *b);
}

/* ---- Gmsh's errors -------------------------------------------------------------------- */

static int gmsh_fail(const greader *rd, const char *what) {
  char *msg = NULL;
  int ierr;
  gmshLoggerGetLastError(&msg, &ierr);
  int rc = hb_fail(rd->err, HB_ERR_PARSE, "%s: Gmsh cannot %s: %s", rd->path, what,
                   msg && msg[0] ? msg : "(Gmsh gave no message)");
  gmshFree(msg);
  return rc;
}

#define GMSH_CALL(rd, what, call)            \
  do {                                       \
    int ierr_ = 0;                           \
    call;                                    \
    if (ierr_) return gmsh_fail(rd, what);   \
  } while (0)

/* The first "Error" line Gmsh logged (it reports some bad input only there). */
static int check_log(const greader *rd) {
  char **log = NULL;
  size_t n = 0;
  int ierr, rc = HB_OK;
  gmshLoggerGet(&log, &n, &ierr);
  for (size_t i = 0; i < n; i++) {
    if (rc == HB_OK && strncmp(log[i], "Error", 5) == 0)
      rc = hb_fail(rd->err, HB_ERR_PARSE, "%s: Gmsh cannot read it: %s", rd->path, log[i]);
    gmshFree(log[i]);
  }
  gmshFree(log);
  return rc;
}

static int get_block(const greader *rd, int dim, int tag, gblock *b) {
  GMSH_CALL(rd, "list the elements", gmshModelMeshGetElements(
      &b->type, &b->ntype, &b->etag, &b->etag_n, &b->etag_nn, &b->ntag, &b->ntag_n,
      &b->ntag_nn, dim, tag, &ierr_));
  return HB_OK;
}

static void type_name(int type, char *out, size_t size) {
  char *name = NULL;
  double *xi = NULL;
  size_t nxi;
  int dim, order, nnodes, nprimary, ierr;
  gmshModelMeshGetElementProperties(type, &name, &dim, &order, &nnodes, &xi, &nxi, &nprimary,
                                    &ierr);
  snprintf(out, size, "%s", !ierr && name ? name : "unknown");
  gmshFree(name);
  gmshFree(xi);
}

/* ---- nodes ---------------------------------------------------------------------------- */

typedef struct tag_index {
  size_t tag, index;
} tag_index;

static int cmp_tag(const void *a, const void *b) {
  size_t x = ((const tag_index *)a)->tag, y = ((const tag_index *)b)->tag;
  return (x > y) - (x < y);
}

static int read_nodes(greader *rd) {
  double *pc = NULL;
  size_t nc, npc;
  GMSH_CALL(rd, "list the nodes", gmshModelMeshGetNodes(&rd->ntag, &rd->nn, &rd->nx, &nc, &pc,
                                                        &npc, -1, -1, 0, 0, &ierr_));
  gmshFree(pc);
  rd->sorted = hb_calloc(rd->nn + 1, sizeof *rd->sorted, rd->err);
  rd->hb_id = hb_calloc(rd->nn + 1, sizeof *rd->hb_id, rd->err);
  if (!rd->sorted || !rd->hb_id) return HB_ERR_MEM;
  for (size_t i = 0; i < rd->nn; i++) rd->sorted[i] = (tag_index){rd->ntag[i], i};
  for (size_t i = 0; i < rd->nn; i++) rd->hb_id[i] = -1;
  qsort(rd->sorted, rd->nn, sizeof *rd->sorted, cmp_tag);
  return HB_OK;
}

/* Index of the node with tag, or (size_t)-1. */
static size_t find_node(const greader *rd, size_t tag) {
  size_t lo = 0, hi = rd->nn;
  while (lo < hi) {
    size_t mid = lo + (hi - lo) / 2;
    size_t t = rd->sorted[mid].tag;
    if (t == tag) return rd->sorted[mid].index;
    if (t < tag) lo = mid + 1;
    else hi = mid;
  }
  return (size_t)-1;
}

/* ---- parts ---------------------------------------------------------------------------- */

static int add_part(greader *rd, const char *name, int phys) {
  HB_CALL(hb_grow((void **)&rd->part, &rd->capp, rd->np + 1, sizeof *rd->part, rd->err));
  gpart *p = &rd->part[rd->np];
  memset(p, 0, sizeof *p);
  snprintf(p->name, sizeof p->name, "%s", name);
  p->phys = phys;
  return (int)rd->np++;
}

static int physical_name(const greader *rd, int dim, int tag, const char *fallback, char *out) {
  char *name = NULL;
  GMSH_CALL(rd, "read a physical name", gmshModelGetPhysicalName(dim, tag, &name, &ierr_));
  if (name && name[0]) snprintf(out, NAME_LEN, "%s", name);
  else snprintf(out, NAME_LEN, "%s%d", fallback, tag);
  gmshFree(name);
  return HB_OK;
}

static int entity_part(const greader *rd, int tag) {
  for (hb_int i = 0; i < rd->nent; i++)
    if (rd->ent[i].tag == tag) return rd->ent[i].part;
  return -1;
}

static int set_entity(greader *rd, int tag, int part) {
  int old = entity_part(rd, tag);
  if (old >= 0)
    return hb_fail(rd->err, HB_ERR_MESH, "%s: volume entity %d is in the physical groups '%s' "
                   "and '%s': a hotbox cell belongs to one part", rd->path, tag,
                   rd->part[old].name, rd->part[part].name);
  HB_CALL(hb_grow((void **)&rd->ent, &rd->capent, rd->nent + 1, sizeof *rd->ent, rd->err));
  rd->ent[rd->nent++] = (gent){tag, part};
  return HB_OK;
}

/* 3D physical groups -> parts; their entities -> those parts. */
static int read_groups(greader *rd, int *ngroups) {
  int *dt = NULL;
  size_t n = 0;
  GMSH_CALL(rd, "list the physical groups",
            gmshModelGetPhysicalGroups(&dt, &n, 3, &ierr_));
  int rc = HB_OK;
  for (size_t i = 0; i + 1 < n && rc == HB_OK; i += 2) {
    char name[NAME_LEN];
    int *et = NULL, ierr = 0, p = -1;
    size_t ne = 0;
    rc = physical_name(rd, 3, dt[i + 1], "part", name);
    if (rc == HB_OK) gmshModelGetEntitiesForPhysicalGroup(3, dt[i + 1], &et, &ne, &ierr);
    if (rc == HB_OK && ierr) rc = gmsh_fail(rd, "list a physical group's entities");
    if (rc == HB_OK && (p = rc = add_part(rd, name, dt[i + 1])) >= 0) rc = HB_OK;
    for (size_t k = 0; k < ne && rc == HB_OK; k++) rc = set_entity(rd, et[k], p);
    gmshFree(et);
  }
  gmshFree(dt);
  *ngroups = (int)(n / 2);
  return rc;
}

/* ---- cells ---------------------------------------------------------------------------- */

static int refuse_type(const greader *rd, int entity, int type, size_t count) {
  char name[64];
  type_name(type, name, sizeof name);
  return hb_fail(rd->err, HB_ERR_MESH, "%s: volume entity %d has %zu element(s) of Gmsh type "
                 "%d (%s): hotbox takes 8-node hexahedra only (type 5)%s", rd->path, entity,
                 count, type, name, type == 17 || type == 12 ? "; convert the mesh to first "
                 "order in the mesher" : "");
}

static int add_hexes(greader *rd, const gblock *b, size_t k, int part) {
  for (size_t i = 0; i < b->etag_n[k]; i++) {
    HB_CALL(hb_grow((void **)&rd->hex, &rd->caph, rd->nh + 1, sizeof *rd->hex, rd->err));
    ghex *h = &rd->hex[rd->nh++];
    h->tag = b->etag[k][i];
    memcpy(h->node, b->ntag[k] + 8 * i, sizeof h->node);
    h->part = part;
  }
  rd->part[part].ncells += (hb_int)b->etag_n[k];
  return HB_OK;
}

static int read_entity(greader *rd, int tag, int ngroups) {
  int part = entity_part(rd, tag);
  gblock b = {0};
  HB_CALL(get_block(rd, 3, tag, &b));
  int rc = HB_OK;
  for (size_t k = 0; k < b.ntype && rc == HB_OK; k++) {
    if (b.etag_n[k] == 0) continue;
    if (b.type[k] != GMSH_HEX8) {
      rc = refuse_type(rd, tag, b.type[k], b.etag_n[k]);
      break;
    }
    if (part < 0) {
      char name[NAME_LEN];
      snprintf(name, sizeof name, "%s%d", ngroups ? "volume" : "part", tag);
      part = rc = add_part(rd, name, -1);
      if (rc >= 0) rc = set_entity(rd, tag, part);
    }
    if (rc >= 0) rc = add_hexes(rd, &b, k, part);
  }
  block_free(&b);
  return rc < 0 ? rc : HB_OK;
}

static int cmp_hex(const void *a, const void *b) {
  size_t x = ((const ghex *)a)->tag, y = ((const ghex *)b)->tag;
  return (x > y) - (x < y);
}

static int read_cells(greader *rd) {
  int ngroups = 0;
  HB_CALL(read_groups(rd, &ngroups));
  int *dt = NULL;
  size_t n = 0;
  GMSH_CALL(rd, "list the volumes", gmshModelGetEntities(&dt, &n, 3, &ierr_));
  int rc = HB_OK;
  for (size_t i = 0; i + 1 < n && rc == HB_OK; i += 2) rc = read_entity(rd, dt[i + 1], ngroups);
  gmshFree(dt);
  HB_CALL(rc);
  if (rd->nh == 0)
    return hb_fail(rd->err, HB_ERR_MESH, "%s: no 8-node hexahedra (Gmsh type 5) in any volume",
                   rd->path);
  qsort(rd->hex, (size_t)rd->nh, sizeof *rd->hex, cmp_hex);
  return HB_OK;
}

/* Nodes of the hexahedra in tag order, then parts with cells, then the cells. */
static int build_mesh(greader *rd) {
  HB_CALL(mesh_create(&rd->m, rd->err));
  for (hb_int c = 0; c < rd->nh; c++)
    for (int a = 0; a < 8; a++) {
      size_t k = find_node(rd, rd->hex[c].node[a]);
      if (k == (size_t)-1)
        return hb_fail(rd->err, HB_ERR_MESH, "%s: hexahedron %zu: node %zu is not defined",
                       rd->path, rd->hex[c].tag, rd->hex[c].node[a]);
      rd->hex[c].node[a] = k; /* from here on an index */
      rd->hb_id[k] = 0;
    }
  for (size_t i = 0; i < rd->nn; i++) {
    size_t k = rd->sorted[i].index;
    if (rd->hb_id[k] == 0) HB_CALL(mesh_add_node(rd->m, rd->nx + 3 * k, &rd->hb_id[k], rd->err));
  }
  for (hb_int p = 0; p < rd->np; p++)
    if (rd->part[p].ncells > 0)
      HB_CALL(rd->part[p].mesh_id = mesh_add_part(rd->m, rd->part[p].name, rd->err));
  for (hb_int c = 0; c < rd->nh; c++) {
    hb_int nodes[8], id;
    for (int a = 0; a < 8; a++) nodes[a] = rd->hb_id[rd->hex[c].node[a]];
    const gpart *p = &rd->part[rd->hex[c].part];
    HB_CALL(mesh_add_cell(rd->m, p->mesh_id, nodes, &id, rd->err));
    if (mesh_check_cell(rd->m, id, rd->err) < 0)
      return hb_error_prefix(rd->err, "%s: hexahedron %zu (part '%s')", rd->path,
                             rd->hex[c].tag, p->name);
  }
  return HB_OK;
}

/* ---- surfaces ------------------------------------------------------------------------- */

static int match_quad(greader *rd, const char *surface, int s, size_t etag, const size_t *nt) {
  hb_int q[4], cf[4];
  for (int i = 0; i < 4; i++) {
    size_t k = find_node(rd, nt[i]);
    if (k == (size_t)-1 || rd->hb_id[k] < 0)
      return hb_fail(rd->err, HB_ERR_MESH, "%s: surface '%s': quadrangle %zu: node %zu is no "
                     "node of a hexahedron", rd->path, surface, etag, nt[i]);
    q[i] = rd->hb_id[k];
  }
  int n = mesh_faces_find(&rd->ft, q, cf, 4), pick = n == 1 ? 0 : -1;
  for (int i = 0; i < n && i < 4 && n > 1; i++)
    if (mesh_faces_winding(rd->m, cf[i], q) > 0) pick = pick == -1 ? i : -2;
  if (n == 0)
    return hb_fail(rd->err, HB_ERR_MESH, "%s: surface '%s': quadrangle %zu (nodes %zu %zu %zu "
                   "%zu) is no face of a hexahedron", rd->path, surface, etag, nt[0], nt[1],
                   nt[2], nt[3]);
  if (pick < 0)
    return hb_fail(rd->err, HB_ERR_MESH, "%s: surface '%s': quadrangle %zu lies between %d "
                   "cells and its winding does not tell which one's face it is (wind it "
                   "outward from its cell)", rd->path, surface, etag, n);
  int *t = &rd->taken[cf[pick]];
  if (*t == s + 1) return HB_OK;
  *t = s + 1;
  return mesh_add_surface_face(rd->m, surface, cf[pick] / 6, (int)(cf[pick] % 6), rd->err);
}

static int surface_entity(greader *rd, const char *surface, int s, int tag) {
  gblock b = {0};
  HB_CALL(get_block(rd, 2, tag, &b));
  int rc = HB_OK;
  for (size_t k = 0; k < b.ntype && rc == HB_OK; k++) {
    if (b.etag_n[k] == 0) continue;
    if (b.type[k] != GMSH_QUAD4) {
      char name[64];
      type_name(b.type[k], name, sizeof name);
      rc = hb_fail(rd->err, HB_ERR_MESH, "%s: surface '%s' (entity %d) has %zu element(s) of "
                   "Gmsh type %d (%s): a surface is made of hexahedron faces, 4-node "
                   "quadrangles (type 3)", rd->path, surface, tag, b.etag_n[k], b.type[k], name);
      break;
    }
    for (size_t i = 0; i < b.etag_n[k] && rc == HB_OK; i++)
      rc = match_quad(rd, surface, s, b.etag[k][i], b.ntag[k] + 4 * i);
  }
  block_free(&b);
  return rc;
}

static int surface_group(greader *rd, int s, int phys) {
  char name[NAME_LEN];
  int *et = NULL;
  size_t ne = 0;
  HB_CALL(physical_name(rd, 2, phys, "surface", name));
  GMSH_CALL(rd, "list a physical group's entities",
            gmshModelGetEntitiesForPhysicalGroup(2, phys, &et, &ne, &ierr_));
  int rc = HB_OK;
  for (size_t k = 0; k < ne && rc == HB_OK; k++) rc = surface_entity(rd, name, s, et[k]);
  gmshFree(et);
  return rc;
}

static int read_surfaces(greader *rd) {
  int *dt = NULL;
  size_t n = 0;
  GMSH_CALL(rd, "list the physical groups", gmshModelGetPhysicalGroups(&dt, &n, 2, &ierr_));
  int groups = n > 0;
  if (!groups) {
    gmshFree(dt);
    GMSH_CALL(rd, "list the surfaces", gmshModelGetEntities(&dt, &n, 2, &ierr_));
  }
  int rc = mesh_faces_build(rd->m, &rd->ft, rd->err);
  if (rc == HB_OK) rd->taken = hb_calloc(6 * (size_t)rd->nh, sizeof *rd->taken, rd->err);
  if (rc == HB_OK && !rd->taken) rc = HB_ERR_MEM;
  for (size_t i = 0; i + 1 < n && rc == HB_OK; i += 2) {
    char name[NAME_LEN];
    snprintf(name, sizeof name, "surface%d", dt[i + 1]);
    rc = groups ? surface_group(rd, (int)(i / 2), dt[i + 1])
                : surface_entity(rd, name, (int)(i / 2), dt[i + 1]);
  }
  gmshFree(dt);
  return rc;
}

/* ---- driver --------------------------------------------------------------------------- */

static int run(greader *rd) {
  GMSH_CALL(rd, "start", gmshModelAdd("hotbox_import", &ierr_));
  GMSH_CALL(rd, "read it", gmshMerge(rd->path, &ierr_));
  HB_CALL(check_log(rd));
  HB_CALL(read_nodes(rd));
  HB_CALL(read_cells(rd));
  HB_CALL(build_mesh(rd));
  HB_CALL(read_surfaces(rd));
  int rc = mesh_check(rd->m, rd->err);
  if (rc < 0) return hb_error_prefix(rd->err, "%s", rd->path);
  return HB_OK;
}

static int check_file(const char *path, hb_error *err) {
  struct stat st;
  if (stat(path, &st) != 0)
    return hb_fail(err, HB_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
  if (!S_ISREG(st.st_mode)) return hb_fail(err, HB_ERR_IO, "%s: not a regular file", path);
  if (st.st_size == 0) return hb_fail(err, HB_ERR_PARSE, "%s: empty file", path);
  return HB_OK;
}

static const int SAVED_SIGNALS[] = {SIGINT, SIGTERM, SIGSEGV, SIGFPE, SIGABRT, SIGBUS, SIGILL};
#define NSIG_SAVED (sizeof SAVED_SIGNALS / sizeof *SAVED_SIGNALS)

/* The read itself, under gmsh_lock. */
static int read_locked(const char *path, mesh **m, hb_error *err) {
  greader rd = {.path = path, .err = err};
  struct sigaction saved[NSIG_SAVED];
  for (size_t i = 0; i < NSIG_SAVED; i++) sigaction(SAVED_SIGNALS[i], NULL, &saved[i]);
  int ierr = 0, rc;
  gmshInitialize(0, NULL, 0, &ierr);
  if (ierr) {
    rc = gmsh_fail(&rd, "start");
  } else {
    gmshOptionSetNumber("General.Terminal", 0, &ierr);
    gmshLoggerStart(&ierr);
    rc = run(&rd);
    gmshLoggerStop(&ierr);
    gmshFree(rd.ntag);
    gmshFree(rd.nx);
    gmshFinalize(&ierr);
  }
  for (size_t i = 0; i < NSIG_SAVED; i++) sigaction(SAVED_SIGNALS[i], &saved[i], NULL);
  free(rd.sorted);
  free(rd.hb_id);
  free(rd.part);
  free(rd.ent);
  free(rd.hex);
  free(rd.taken);
  mesh_faces_free(&rd.ft);
  if (rc < 0) {
    mesh_destroy(&rd.m);
    return rc;
  }
  *m = rd.m;
  return HB_OK;
}

/* Gmsh 4.8 crashes on some malformed files (tests/fuzz/fuzz_mesh_gmsh found a SEGV in
 * GModel::setPhysicalName for a physical group of dimension 4 in a .msh 4.1 file), and a crash
 * in a library cannot be caught in-process. So the file is read first in a forked child: a
 * child that does not end by exiting with status 0 (read) or PROBE_REFUSED (a reported error)
 * — killed by a signal, or ended by a sanitizer's report — means Gmsh cannot read this file
 * safely, and it is refused before this process reads it. Costs one extra read of the file. */
#define PROBE_REFUSED 3
static int probe_in_child(const char *path, hb_error *err) {
  fflush(NULL);
  pid_t pid = fork();
  if (pid < 0) return hb_fail(err, HB_ERR_IO, "%s: cannot fork to read it: %s", path, strerror(errno));
  if (pid == 0) {
    int null_fd = open("/dev/null", O_WRONLY); /* the parent reports; a crash's report (a
                                                  sanitizer's) would only be noise */
    if (null_fd >= 0) dup2(null_fd, STDERR_FILENO), dup2(null_fd, STDOUT_FILENO);
    hb_error e = {0};
    mesh *m = NULL;
    int rc = read_locked(path, &m, &e);
    _exit(rc == HB_OK ? 0 : PROBE_REFUSED); /* no atexit handlers, no flush of the parent's buffers */
  }
  int st;
  while (waitpid(pid, &st, 0) < 0)
    if (errno != EINTR) return hb_fail(err, HB_ERR_IO, "%s: waiting for the reader: %s", path, strerror(errno));
  if (WIFEXITED(st) && (WEXITSTATUS(st) == 0 || WEXITSTATUS(st) == PROBE_REFUSED)) return HB_OK;
  if (WIFSIGNALED(st))
    return hb_fail(err, HB_ERR_PARSE,
                   "%s: Gmsh cannot read it: its reader crashed (signal %d) on this file; the "
                   "file is malformed (check it with the gmsh program)",
                   path, WTERMSIG(st));
  return hb_fail(err, HB_ERR_PARSE,
                 "%s: Gmsh cannot read it: its reader failed (exit status %d) on this file; the "
                 "file is malformed (check it with the gmsh program)",
                 path, WIFEXITED(st) ? WEXITSTATUS(st) : -1);
}

int mesh_read_gmsh(const char *path, mesh **m, hb_error *err) {
  *m = NULL;
  HB_CALL(check_file(path, err));
  pthread_mutex_lock(&gmsh_lock); /* held over the fork: the child cannot inherit it locked by another thread */
  int rc = probe_in_child(path, err);
  if (rc == HB_OK) rc = read_locked(path, m, err);
  pthread_mutex_unlock(&gmsh_lock);
  return rc;
}
