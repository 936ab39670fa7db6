/* Users' own meshes (mesh_import by extension): CalculiX/Abaqus .inp (read_inp.c) and, through
 * Gmsh (read_gmsh.c), .msh 4.1 and 2.2, I-DEAS .unv and Nastran .bdf.
 *
 * Round trips of two meshes: a two-part block with shared nodes (bonded parts; interior nodes
 * moved off the grid; surfaces bottom, top, xmin across both parts and mid, the interface,
 * as faces of the lower cells) and the coarse axle-box bearing (12 parts with their own
 * nodes, 56 surfaces). Each is written as .inp by fem_write_ccx (write_surfaces), as .msh
 * and .unv by Gmsh's writer (discrete entities: a volume per part, a surface per named
 * surface, physical groups named like them) and as .bdf here, read back, and compared:
 * node, cell, part and surface counts; node coordinates (max difference printed); cell
 * connectivity and parts; every part's volume to 1e-12 relative; every surface's faces (same
 * cells and local faces) and area to 1e-12 relative; the steady temperatures at every node
 * to 1e-10 K: on the block after every format (flux on bottom, films on top and xmin, two
 * conductivities), on the ABB after .msh 4.1 (a film on every surface, a flux on one; about
 * 1.5 s a solve). The .bdf is written here (free field, 17 digits), the other Gmsh formats
 * by Gmsh.
 * The .inp reader's features on tests/data/features.inp, the Gmsh reader's names for
 * unnamed and missing groups and its winding rule on tests/data/groups.msh; a mesh Gmsh
 * makes itself from CAD (two fragmented boxes, hexahedra). Bad files of each format fail
 * with the file's line (.inp) or Gmsh's message. */
#include <string.h>
#include <strings.h>

#include "fem/fem.h"
#include "mesh/mesh.h"
#include "testutil.h"
#ifdef HOTBOX_GMSH
#include <gmshc.h>
#endif

enum { FMT_INP, FMT_MSH41, FMT_MSH22, FMT_UNV, FMT_BDF, NUM_FMT };
static const char *const FMT_EXT[NUM_FMT] = {"inp", "msh", "msh", "unv", "bdf"};
static const char *const FMT_NAME[NUM_FMT] = {"inp", "msh4.1", "msh2.2", "unv", "bdf"};

/* ---- the block ----------------------------------------------------------------------- */

#define NX 4
#define NY 3
#define NZ 6
static const double LX = 0.13, LY = 0.07, LZ = 0.11;

static hb_int node_id(int i, int j, int k) { return i + (NX + 1) * (j + (NY + 1) * k); }

static mesh *make_block(void) {
  hb_error err;
  mesh *m = NULL;
  CHECK_OK(mesh_create(&m, &err), &err);
  int lower = mesh_add_part(m, "lower", &err), upper = mesh_add_part(m, "upper", &err);
  CHECK_OK(lower, &err);
  CHECK_OK(upper, &err);
  unsigned s = 2026u;
  for (int k = 0; k <= NZ; k++)
    for (int j = 0; j <= NY; j++)
      for (int i = 0; i <= NX; i++) {
        double d[3];
        for (int c = 0; c < 3; c++) {
          s = s * 1103515245u + 12345u;
          d[c] = 0.4 * (((s >> 8) & 0xffff) / 65535.0 - 0.5);
        }
        double x[3] = {LX * (i + (i > 0 && i < NX ? d[0] : 0)) / NX,
                       LY * (j + (j > 0 && j < NY ? d[1] : 0)) / NY,
                       LZ * (k + (k > 0 && k < NZ && k != NZ / 2 ? d[2] : 0)) / NZ};
        CHECK_OK(mesh_add_node(m, x, NULL, &err), &err);
      }
  for (int k = 0; k < NZ; k++)
    for (int j = 0; j < NY; j++)
      for (int i = 0; i < NX; i++) {
        hb_int n[8] = {node_id(i, j, k),     node_id(i + 1, j, k),     node_id(i + 1, j + 1, k),
                       node_id(i, j + 1, k), node_id(i, j, k + 1),     node_id(i + 1, j, k + 1),
                       node_id(i + 1, j + 1, k + 1), node_id(i, j + 1, k + 1)};
        hb_int c;
        CHECK_OK(mesh_add_cell(m, k < NZ / 2 ? lower : upper, n, &c, &err), &err);
        if (k == 0) CHECK_OK(mesh_add_surface_face(m, "bottom", c, 4, &err), &err);
        if (k == NZ - 1) CHECK_OK(mesh_add_surface_face(m, "top", c, 5, &err), &err);
        if (i == 0) CHECK_OK(mesh_add_surface_face(m, "xmin", c, 0, &err), &err);
        if (k == NZ / 2 - 1) CHECK_OK(mesh_add_surface_face(m, "mid", c, 5, &err), &err);
      }
  CHECK_OK(mesh_check(m, &err), &err);
  return m;
}

/* ---- the problem on the block -------------------------------------------------------- */

static fem_problem *block_problem(const mesh *m, const char *const sname[], hb_error *err) {
  fem_problem *p = NULL;
  CHECK_OK(fem_problem_create(m, &p, err), err);
  for (int part = 0; part < mesh_num_parts(m); part++) {
    fem_material mat = {part == 0 ? 45.0 : 15.0, 0, NULL, NULL, 7800, 460};
    CHECK_OK(fem_set_material(p, part, &mat, err), err);
  }
  CHECK_OK(fem_add_flux(p, mesh_find_surface(m, sname[0]), 5e4, NULL, NULL, err), err);
  CHECK_OK(fem_add_film(p, mesh_find_surface(m, sname[1]), 120.0, 300.0, NULL, NULL, err), err);
  CHECK_OK(fem_add_film(p, mesh_find_surface(m, sname[2]), 30.0, 280.0, NULL, NULL, err), err);
  return p;
}

/* The steady field of p from 293.15 K everywhere (checked to converge); p is destroyed. */
static double *steady_field(fem_problem *p, const mesh *m) {
  hb_error err;
  double *T = calloc((size_t)mesh_num_nodes(m), sizeof *T);
  for (hb_int i = 0; i < mesh_num_nodes(m); i++) T[i] = 293.15;
  fem_stats st;
  CHECK_OK(fem_solve_steady(p, NULL, T, &st, &err), &err);
  CHECK(st.converged, "steady solve converged");
  fem_problem_destroy(&p);
  return T;
}

static double *solve(const mesh *m, const char *const sname[]) {
  hb_error err;
  fem_problem *p = block_problem(m, sname, &err);
  return steady_field(p, m);
}

/* On the ABB (parts with their own nodes): a film on every surface (h 5..11 W/m2K, sink
 * 290 K + its index), so every part is determined, and a flux on surface 0. Surfaces are
 * found by the names the format gives them (sname[s] for surface s of the original). */
static double *solve_all_films(const mesh *m, char (*sname)[160]) {
  hb_error err;
  fem_problem *p = NULL;
  CHECK_OK(fem_problem_create(m, &p, &err), &err);
  fem_material mat = {50, 0, NULL, NULL, 7800, 460};
  for (int part = 0; part < mesh_num_parts(m); part++)
    CHECK_OK(fem_set_material(p, part, &mat, &err), &err);
  for (int s = 0; s < mesh_num_surfaces(m); s++) {
    int t = mesh_find_surface(m, sname[s]);
    CHECK_OK(fem_add_film(p, t, 5.0 + s % 7, 290.0 + s, NULL, NULL, &err), &err);
  }
  CHECK_OK(fem_add_flux(p, mesh_find_surface(m, sname[0]), 2e4, NULL, NULL, &err), &err);
  return steady_field(p, m);
}

/* ---- writers ------------------------------------------------------------------------- */

/* All parts get a material (the deck needs one per part); loads do not matter here. */
static void write_inp(const mesh *m, const char *path) {
  hb_error err;
  fem_problem *p = NULL;
  CHECK_OK(fem_problem_create(m, &p, &err), &err);
  fem_material mat = {50, 0, NULL, NULL, 7800, 460};
  for (int part = 0; part < mesh_num_parts(m); part++)
    CHECK_OK(fem_set_material(p, part, &mat, &err), &err);
  fem_ccx_opts o = {.write_surfaces = 1};
  CHECK_OK(fem_write_ccx_opts(p, path, &o, &err), &err);
  fem_problem_destroy(&p);
}

#ifdef HOTBOX_GMSH
static void gmsh_check(int ierr, const char *what) {
  if (!ierr) return;
  char *msg = NULL;
  int e;
  gmshLoggerGetLastError(&msg, &e);
  fprintf(stderr, "FAIL gmsh %s: %s\n", what, msg ? msg : "?");
  exit(1);
}

/* Discrete volume p+1 per part (its cells; each node on the volume of its first cell),
 * discrete surface s+1 per surface (quadrangles wound outward from their cells), physical
 * groups of the same names: volumes p+1, surfaces np+s+1 (.unv groups have one numbering for
 * all dimensions: Gmsh names a group by its number). Element tags: cells 1..nc, then the
 * quadrangles. */
static void gmsh_model(const mesh *m) {
  int ierr, np = mesh_num_parts(m), ns = mesh_num_surfaces(m);
  hb_int nn = mesh_num_nodes(m), nc = mesh_num_cells(m);
  const hb_int *cells = mesh_cells(m);
  const int *cp = mesh_cell_parts(m);
  gmshModelAdd("hotbox_export", &ierr);
  gmsh_check(ierr, "model");
  int *owner = malloc((size_t)nn * sizeof *owner);
  for (hb_int i = 0; i < nn; i++) owner[i] = -1;
  for (hb_int c = nc - 1; c >= 0; c--)
    for (int a = 0; a < 8; a++) owner[cells[8 * c + a]] = cp[c];
  size_t *tags = malloc((size_t)(8 * nc + nn + 1) * sizeof *tags);
  double *x = malloc((size_t)(3 * nn + 1) * sizeof *x);
  for (int p = 0; p < np; p++) {
    gmshModelAddDiscreteEntity(3, p + 1, NULL, 0, &ierr);
    gmsh_check(ierr, "volume");
    size_t n = 0;
    for (hb_int i = 0; i < nn; i++)
      if (owner[i] == p) {
        tags[n] = (size_t)i + 1;
        memcpy(x + 3 * n, mesh_coords(m) + 3 * i, 3 * sizeof *x);
        n++;
      }
    gmshModelMeshAddNodes(3, p + 1, tags, n, x, 3 * n, NULL, 0, &ierr);
    gmsh_check(ierr, "nodes");
    size_t ne = 0, *et = malloc((size_t)(nc + 1) * sizeof *et);
    for (hb_int c = 0; c < nc; c++)
      if (cp[c] == p) {
        et[ne] = (size_t)c + 1;
        for (int a = 0; a < 8; a++) tags[8 * ne + a] = (size_t)cells[8 * c + a] + 1;
        ne++;
      }
    gmshModelMeshAddElementsByType(p + 1, 5, et, ne, tags, 8 * ne, &ierr);
    gmsh_check(ierr, "hexahedra");
    free(et);
    int t = p + 1;
    gmshModelAddPhysicalGroup(3, &t, 1, p + 1, &ierr);
    gmshModelSetPhysicalName(3, p + 1, mesh_part_name(m, p), &ierr);
    gmsh_check(ierr, "physical volume");
  }
  size_t next = (size_t)nc + 1;
  for (int s = 0; s < ns; s++) {
    hb_int n;
    const hb_int *fc;
    const int *ff;
    mesh_surface_faces(m, s, &n, &fc, &ff);
    gmshModelAddDiscreteEntity(2, s + 1, NULL, 0, &ierr);
    gmsh_check(ierr, "surface");
    size_t *et = malloc((size_t)(n + 1) * sizeof *et);
    size_t *qn = malloc((size_t)(4 * n + 1) * sizeof *qn);
    for (hb_int j = 0; j < n; j++) {
      et[j] = next++;
      for (int a = 0; a < 4; a++)
        qn[4 * j + a] = (size_t)cells[8 * fc[j] + MESH_HEX_FACE[ff[j]][a]] + 1;
    }
    gmshModelMeshAddElementsByType(s + 1, 3, et, (size_t)n, qn, 4 * (size_t)n, &ierr);
    gmsh_check(ierr, "quadrangles");
    free(et);
    free(qn);
    int t = s + 1;
    gmshModelAddPhysicalGroup(2, &t, 1, np + s + 1, &ierr);
    gmshModelSetPhysicalName(2, np + s + 1, mesh_surface_name(m, s), &ierr);
    gmsh_check(ierr, "physical surface");
  }
  free(owner);
  free(tags);
  free(x);
}

/* Nastran free field with %.17g coordinates (Gmsh's own .bdf writer prints 10 digits, which
 * a round trip to 1e-12 cannot take): GRID, CHEXA (property p+1, a continuation line as
 * Gmsh writes it), CQUAD4 (property s+1). */
static void write_bdf(const mesh *m, const char *path) {
  FILE *f = fopen(path, "w");
  CHECK(f != NULL, "open %s", path);
  if (!f) exit(1);
  const double *x = mesh_coords(m);
  const hb_int *cells = mesh_cells(m);
  fprintf(f, "$ hotbox test_mesh_formats\nBEGIN BULK\n");
  for (hb_int i = 0; i < mesh_num_nodes(m); i++)
    fprintf(f, "GRID,%lld,,%.17g,%.17g,%.17g\n", (long long)i + 1, x[3 * i], x[3 * i + 1],
            x[3 * i + 2]);
  for (hb_int c = 0; c < mesh_num_cells(m); c++) {
    const hb_int *n = cells + 8 * c;
    fprintf(f, "CHEXA,%lld,%d,%lld,%lld,%lld,%lld,%lld,%lld,+E%lld\n+E%lld,%lld,%lld\n",
            (long long)c + 1, mesh_cell_parts(m)[c] + 1, (long long)n[0] + 1,
            (long long)n[1] + 1, (long long)n[2] + 1, (long long)n[3] + 1, (long long)n[4] + 1,
            (long long)n[5] + 1, (long long)c + 1, (long long)c + 1, (long long)n[6] + 1,
            (long long)n[7] + 1);
  }
  hb_int next = mesh_num_cells(m) + 1;
  for (int s = 0; s < mesh_num_surfaces(m); s++) {
    hb_int n;
    const hb_int *fc;
    const int *ff;
    mesh_surface_faces(m, s, &n, &fc, &ff);
    for (hb_int j = 0; j < n; j++) {
      fprintf(f, "CQUAD4,%lld,%d", (long long)next++, s + 1);
      for (int a = 0; a < 4; a++)
        fprintf(f, ",%lld", (long long)cells[8 * fc[j] + MESH_HEX_FACE[ff[j]][a]] + 1);
      fprintf(f, "\n");
    }
  }
  fprintf(f, "ENDDATA\n");
  fclose(f);
}

static void write_gmsh(const mesh *m, const char *path, int fmt) {
  int ierr;
  gmshInitialize(0, NULL, 0, &ierr);
  gmsh_check(ierr, "initialize");
  gmshOptionSetNumber("General.Terminal", 0, &ierr);
  gmsh_model(m);
  gmshOptionSetNumber("Mesh.MshFileVersion", fmt == FMT_MSH22 ? 2.2 : 4.1, &ierr);
  gmshOptionSetNumber("Mesh.SaveAll", 0, &ierr);
  gmshWrite(path, &ierr);
  gmsh_check(ierr, "write");
  gmshFinalize(&ierr);
}
#endif

/* ---- comparison ---------------------------------------------------------------------- */

/* The name a format gives part / surface i back. */
static void read_name(int fmt, int surface, int i, const char *name, char *out, size_t n) {
  if (fmt == FMT_BDF) { /* Nastran keeps property ids only */
    snprintf(out, n, "%s%d", surface ? "surface" : "part", i + 1);
    return;
  }
  if (fmt != FMT_INP) {
    snprintf(out, n, "%s", name);
    return;
  }
  int k = snprintf(out, n, "%s%d_", surface ? "S" : "P", i);
  for (const char *s = name; *s && (size_t)k + 1 < n; s++)
    out[k++] = (char)((*s >= 'a' && *s <= 'z') ? *s - 'a' + 'A' : *s);
  out[k] = 0;
}

static int cmp_face(const void *a, const void *b) {
  hb_int x = *(const hb_int *)a, y = *(const hb_int *)b;
  return (x > y) - (x < y);
}

/* Sorted 6 * cell + face of surface s. */
static hb_int *face_keys(const mesh *m, int s, hb_int *n) {
  const hb_int *fc;
  const int *ff;
  mesh_surface_faces(m, s, n, &fc, &ff);
  hb_int *k = malloc((size_t)(*n + 1) * sizeof *k);
  for (hb_int j = 0; j < *n; j++) k[j] = 6 * fc[j] + ff[j];
  qsort(k, (size_t)*n, sizeof *k, cmp_face);
  return k;
}

static void compare_surfaces(const mesh *a, const mesh *b, int fmt, const char *what) {
  double worst = 0;
  int bad_faces = 0, missing = 0;
  for (int s = 0; s < mesh_num_surfaces(a); s++) {
    char name[160];
    read_name(fmt, 1, s, mesh_surface_name(a, s), name, sizeof name);
    int t = mesh_find_surface(b, name);
    if (t < 0) {
      missing++;
      fprintf(stderr, "%s: surface '%s' not read back\n", what, name);
      continue;
    }
    hb_int na, nb;
    hb_int *ka = face_keys(a, s, &na), *kb = face_keys(b, t, &nb);
    bad_faces += na != nb || memcmp(ka, kb, (size_t)na * sizeof *ka) != 0;
    free(ka);
    free(kb);
    double aa = mesh_surface_area(a, s), ab = mesh_surface_area(b, t);
    worst = fmax(worst, fabs(ab - aa) / aa);
  }
  char label[160];
  snprintf(label, sizeof label, "%s: surfaces not read back", what);
  CHECK_NEAR(missing, 0, 0, label);
  snprintf(label, sizeof label, "%s: surfaces with other faces", what);
  CHECK_NEAR(bad_faces, 0, 0, label);
  snprintf(label, sizeof label, "%s: max surface area error (rel)", what);
  CHECK_NEAR(worst, 0, 1e-12, label);
}

static void compare_parts(const mesh *a, const mesh *b, int fmt, const char *what) {
  double worst = 0;
  int bad_names = 0;
  for (int p = 0; p < mesh_num_parts(a) && p < mesh_num_parts(b); p++) {
    char name[160];
    read_name(fmt, 0, p, mesh_part_name(a, p), name, sizeof name);
    bad_names += strcmp(name, mesh_part_name(b, p)) != 0;
    double va = mesh_part_volume(a, p), vb = mesh_part_volume(b, p);
    worst = fmax(worst, fabs(vb - va) / va);
  }
  char label[160];
  snprintf(label, sizeof label, "%s: parts named otherwise", what);
  CHECK_NEAR(bad_names, 0, 0, label);
  snprintf(label, sizeof label, "%s: max part volume error (rel)", what);
  CHECK_NEAR(worst, 0, 1e-12, label);
}

/* Counts, coordinates, connectivity, parts, surfaces. */
static void compare(const mesh *a, const mesh *b, int fmt, const char *what) {
  char label[160];
  snprintf(label, sizeof label, "%s: nodes", what);
  CHECK_NEAR(mesh_num_nodes(b), mesh_num_nodes(a), 0, label);
  snprintf(label, sizeof label, "%s: cells", what);
  CHECK_NEAR(mesh_num_cells(b), mesh_num_cells(a), 0, label);
  snprintf(label, sizeof label, "%s: parts", what);
  CHECK_NEAR(mesh_num_parts(b), mesh_num_parts(a), 0, label);
  snprintf(label, sizeof label, "%s: surfaces", what);
  CHECK_NEAR(mesh_num_surfaces(b), mesh_num_surfaces(a), 0, label);
  if (mesh_num_nodes(a) != mesh_num_nodes(b) || mesh_num_cells(a) != mesh_num_cells(b)) return;
  double dx = 0;
  for (hb_int i = 0; i < 3 * mesh_num_nodes(a); i++)
    dx = fmax(dx, fabs(mesh_coords(a)[i] - mesh_coords(b)[i]));
  snprintf(label, sizeof label, "%s: max node coordinate difference (m)", what);
  CHECK_NEAR(dx, 0, 1e-15, label);
  hb_int bad = 0;
  for (hb_int c = 0; c < mesh_num_cells(a); c++)
    bad += memcmp(mesh_cells(a) + 8 * c, mesh_cells(b) + 8 * c, 8 * sizeof(hb_int)) != 0 ||
           mesh_cell_parts(a)[c] != mesh_cell_parts(b)[c];
  snprintf(label, sizeof label, "%s: cells with other nodes or part", what);
  CHECK_NEAR(bad, 0, 0, label);
  compare_parts(a, b, fmt, what);
  compare_surfaces(a, b, fmt, what);
}

static void compare_solution(const mesh *a, const double *Ta, const mesh *b, int fmt,
                             const char *what) {
  static const char *const names[3] = {"bottom", "top", "xmin"};
  char buf[3][160];
  const char *sname[3];
  for (int i = 0; i < 3; i++) {
    read_name(fmt, 1, mesh_find_surface(a, names[i]), names[i], buf[i], sizeof buf[i]);
    sname[i] = buf[i];
  }
  double *Tb = solve(b, sname), dt = 0;
  for (hb_int i = 0; i < mesh_num_nodes(a); i++) dt = fmax(dt, fabs(Tb[i] - Ta[i]));
  char label[160];
  snprintf(label, sizeof label, "%s: max temperature difference (K)", what);
  CHECK_NEAR(dt, 0, 1e-10, label);
  free(Tb);
}

/* The ABB's all-films solution on b against Ta (on a). */
static void compare_films_solution(const mesh *a, const double *Ta, const mesh *b, int fmt,
                                   const char *what) {
  int ns = mesh_num_surfaces(a);
  char (*sname)[160] = calloc((size_t)ns + 1, sizeof *sname);
  for (int s = 0; s < ns; s++) read_name(fmt, 1, s, mesh_surface_name(a, s), sname[s], 160);
  double t0 = hb_time_s(), *Tb = solve_all_films(b, sname), dt = 0;
  for (hb_int i = 0; i < mesh_num_nodes(a); i++) dt = fmax(dt, fabs(Tb[i] - Ta[i]));
  char label[160];
  snprintf(label, sizeof label, "%s: max temperature difference (K)", what);
  CHECK_NEAR(dt, 0, 1e-10, label);
  printf("     %s: solved in %.2f s\n", what, hb_time_s() - t0);
  free(Tb);
  free(sname);
}

/* Writes m in format fmt, reads it back, compares; T: the block's solution (or NULL), T_films:
 * the ABB's all-films solution (or NULL). */
static void round_trip(const mesh *m, const double *T, const double *T_films, const char *tag,
                       int fmt) {
  char path[256], what[64];
  snprintf(path, sizeof path, "/tmp/hb_formats_%d_%s_%s.%s", (int)getpid(), tag, FMT_NAME[fmt],
           FMT_EXT[fmt]);
  snprintf(what, sizeof what, "%s %s", tag, FMT_NAME[fmt]);
  double t0 = hb_time_s();
  if (fmt == FMT_INP) write_inp(m, path);
#ifdef HOTBOX_GMSH
  else if (fmt == FMT_BDF) write_bdf(m, path);
  else write_gmsh(m, path, fmt);
#endif
  double t1 = hb_time_s();
  hb_error err;
  mesh *b = NULL;
  CHECK_OK(mesh_import(path, NULL, &b, &err), &err);
  printf("     %s: written in %.2f s, read in %.2f s\n", what, t1 - t0, hb_time_s() - t1);
  compare(m, b, fmt, what);
  if (T && mesh_num_nodes(b) == mesh_num_nodes(m)) compare_solution(m, T, b, fmt, what);
  if (T_films && mesh_num_nodes(b) == mesh_num_nodes(m))
    compare_films_solution(m, T_films, b, fmt, what);
  mesh_destroy(&b);
  if (!getenv("HB_KEEP")) remove(path);
}

/* ---- the .inp reader's features (tests/data/features.inp) ---------------------------- */

static double surface_area(const mesh *m, const char *name) {
  int s = mesh_find_surface(m, name);
  return s < 0 ? -1 : mesh_surface_area(m, s);
}

/* Four unit cubes along x, node ids 3 (1 + i + 5 j + 10 k) written shuffled in two *NODE
 * blocks (Fortran exponents, trailing commas), an element over two lines, elements in
 * several blocks and out of id order; parts from ELSET= (Left), the first *ELSET holding an
 * element (Mid, then ALL by GENERATE for the rest) and `default`; surfaces from *SURFACE
 * (face labels S4/s4/S6, an ELSET name, a repeated face), *NSET (GENERATE; a set named in
 * another), *SURFACE TYPE=NODE; no surface from NSET= on *NODE, a set of points, or an *NSET
 * named like a *SURFACE; keyword continuation lines; *STEP data skipped. */
static void inp_features(void) {
  hb_error err;
  mesh *m = NULL;
  CHECK_OK(mesh_import("data/features.inp", NULL, &m, &err), &err);
  CHECK_NEAR(mesh_num_nodes(m), 20, 0, "features.inp: nodes");
  CHECK_NEAR(mesh_num_cells(m), 4, 0, "features.inp: cells");
  static const char *const parts[4] = {"Left", "Mid", "ALL", "default"};
  static const double x0[4] = {1, 2, 0, 3}; /* cells by element id: 10, 20, 30, 40 */
  static const int part_of[4] = {1, 2, 0, 3};
  int bad = mesh_num_parts(m) != 4;
  for (int p = 0; p < 4 && !bad; p++) bad |= strcmp(mesh_part_name(m, p), parts[p]) != 0;
  CHECK(!bad, "features.inp: parts Left, Mid, ALL, default in that order");
  const double *x = mesh_coords(m);
  for (hb_int c = 0; c < mesh_num_cells(m) && c < 4; c++) {
    const hb_int *n = mesh_cells(m) + 8 * c;
    int ok = mesh_cell_parts(m)[c] == part_of[c];
    for (int a = 0; a < 8; a++) /* VTK order: corner a at MESH_HEX_NODE_XI[a] */
      for (int d = 0; d < 3; d++)
        ok &= x[3 * n[a] + d] == (d == 0 ? x0[c] : 0) + (MESH_HEX_NODE_XI[a][d] + 1) / 2;
    CHECK(ok, "features.inp: cell %lld at x = %g..%g in part %s, nodes in VTK order",
          (long long)c, x0[c], x0[c] + 1, parts[part_of[c]]);
  }
  for (hb_int i = 1; i < mesh_num_nodes(m); i++) /* numbered by id: id grows with i, j, k */
    CHECK(x[3 * i] + 5 * x[3 * i + 1] + 10 * x[3 * i + 2] >
              x[3 * i - 3] + 5 * x[3 * i - 2] + 10 * x[3 * i - 1],
          "features.inp: node %lld follows node %lld by id", (long long)i, (long long)i - 1);
  CHECK_NEAR(mesh_num_surfaces(m), 5, 0, "features.inp: surfaces");
  CHECK_NEAR(surface_area(m, "xmin"), 1, 1e-13, "features.inp: xmin (S6) area");
  CHECK_NEAR(surface_area(m, "ends"), 2, 1e-13, "features.inp: ends (ELSET, S4 twice)");
  CHECK_NEAR(surface_area(m, "top"), 4, 1e-13, "features.inp: top (*NSET, GENERATE) area");
  CHECK_NEAR(surface_area(m, "y0"), 4, 1e-13, "features.inp: y0 (*NSET naming a set) area");
  CHECK_NEAR(surface_area(m, "x4"), 1, 1e-13, "features.inp: x4 (TYPE=NODE) area");
  CHECK(mesh_find_surface(m, "NALL") < 0 && mesh_find_surface(m, "bottom_y0") < 0 &&
            mesh_find_surface(m, "pt") < 0,
        "features.inp: no surface from NSET= on *NODE or from sets of points");
  hb_int n;
  const hb_int *fc;
  const int *ff;
  mesh_surface_faces(m, mesh_find_surface(m, "ends"), &n, &fc, &ff);
  CHECK(n == 2 && fc[0] == 2 && ff[0] == 0 && fc[1] == 3 && ff[1] == 1,
        "features.inp: ends = (cell 2, face 0), (cell 3, face 1): S6 -> 0, S4 -> 1");
  mesh_destroy(&m);
}

#ifdef HOTBOX_GMSH
/* tests/data/groups.msh (2.2): a volume in an unnamed 3D group (part7), one in none
 * (volume2), an unnamed 2D group (surface9) of the bottom face and of the interface face
 * the two cells share, wound outward from the upper cell; a line element (ignored). */
static void gmsh_groups(void) {
  hb_error err;
  mesh *m = NULL;
  CHECK_OK(mesh_import("data/groups.msh", NULL, &m, &err), &err);
  CHECK(mesh_num_parts(m) == 2 && strcmp(mesh_part_name(m, 0), "part7") == 0 &&
            strcmp(mesh_part_name(m, 1), "volume2") == 0,
        "groups.msh: parts part7 (unnamed group), volume2 (no group)");
  CHECK_NEAR(mesh_num_nodes(m), 12, 0, "groups.msh: nodes (shared at the interface)");
  int s = mesh_find_surface(m, "surface9");
  hb_int n = 0;
  const hb_int *fc = NULL;
  const int *ff = NULL;
  if (s >= 0) mesh_surface_faces(m, s, &n, &fc, &ff);
  CHECK(mesh_num_surfaces(m) == 1 && n == 2 && fc[0] == 0 && ff[0] == 4 && fc[1] == 1 &&
            ff[1] == 4,
        "groups.msh: surface9 = (cell 0, face 4), (cell 1, face 4): the interface quad goes "
        "to the cell it is wound outward from");
  mesh_destroy(&m);
}
#endif

#ifdef HOTBOX_GMSH
/* A mesh as a user makes it in Gmsh: two OpenCASCADE boxes fragmented (one shared face),
 * transfinite and recombined into hexahedra, physical groups for both volumes and for every
 * boundary face of the lower box, saved as .msh 4.1 (nodes on points, curves and surfaces).
 * Read back: the volumes share the interface's nodes, part volumes and surface areas equal
 * the CAD's (gmshModelOccGetMass). */
static void gmsh_meshed(void) {
  char path[256];
  snprintf(path, sizeof path, "/tmp/hb_formats_%d_cad.msh", (int)getpid());
  int ierr, *out = NULL, **map = NULL;
  size_t nout, *map_n = NULL, map_nn;
  gmshInitialize(0, NULL, 0, &ierr);
  gmshOptionSetNumber("General.Terminal", 0, &ierr);
  gmshModelAdd("cad", &ierr);
  int obj[2] = {3, gmshModelOccAddBox(0, 0, 0, 0.1, 0.05, 0.02, -1, &ierr)};
  int tool[2] = {3, gmshModelOccAddBox(0, 0, 0.02, 0.1, 0.05, 0.03, -1, &ierr)};
  gmshModelOccFragment(obj, 2, tool, 2, &out, &nout, &map, &map_n, &map_nn, -1, 1, 1, &ierr);
  gmsh_check(ierr, "fragment");
  gmshModelOccSynchronize(&ierr);
  gmshOptionSetNumber("Mesh.MeshSizeMax", 0.01, &ierr);
  gmshModelMeshSetTransfiniteAutomatic(NULL, 0, 2.35, 1, &ierr);
  gmshModelMeshGenerate(3, &ierr);
  gmsh_check(ierr, "mesh");
  double vol[2], area[6];
  for (int i = 0; i < 2; i++) {
    int t = out[2 * i + 1];
    gmshModelOccGetMass(3, t, &vol[i], &ierr);
    gmshModelAddPhysicalGroup(3, &t, 1, 1 + i, &ierr);
    gmshModelSetPhysicalName(3, 1 + i, i == 0 ? "lower" : "upper", &ierr);
  }
  int *bnd = NULL;
  size_t nbnd = 0;
  gmshModelGetBoundary(out, 2, &bnd, &nbnd, 0, 0, 0, &ierr); /* the lower box's faces */
  gmsh_check(ierr, "boundary");
  int nface = (int)(nbnd / 2) < 6 ? (int)(nbnd / 2) : 6;
  for (int i = 0; i < nface; i++) {
    int t = abs(bnd[2 * i + 1]);
    char name[32];
    snprintf(name, sizeof name, "face%d", i);
    gmshModelOccGetMass(2, t, &area[i], &ierr);
    gmshModelAddPhysicalGroup(2, &t, 1, 10 + i, &ierr);
    gmshModelSetPhysicalName(2, 10 + i, name, &ierr);
  }
  gmshOptionSetNumber("Mesh.MshFileVersion", 4.1, &ierr);
  gmshWrite(path, &ierr);
  gmsh_check(ierr, "write");
  gmshFree(out);
  for (size_t i = 0; i < map_nn; i++) gmshFree(map[i]);
  gmshFree(map);
  gmshFree(map_n);
  gmshFree(bnd);
  gmshFinalize(&ierr);

  hb_error err;
  mesh *m = NULL;
  CHECK_OK(mesh_import(path, NULL, &m, &err), &err);
  remove(path);
  hb_int nc = mesh_num_cells(m), nn = mesh_num_nodes(m);
  printf("     Gmsh-meshed boxes: %lld nodes, %lld cells, %d surfaces\n", (long long)nn,
         (long long)nc, mesh_num_surfaces(m));
  CHECK(nface == 6 && mesh_num_surfaces(m) == 6, "cad: 6 faces of the lower box");
  CHECK(mesh_num_parts(m) == 2 && nc > 0, "cad: two parts");
  /* the interface's nodes belong to cells of both parts (bonded), and lie at z = 0.02 */
  unsigned char *used = calloc((size_t)nn + 1, 1);
  for (hb_int c = 0; c < nc; c++)
    for (int a = 0; a < 8; a++) used[mesh_cells(m)[8 * c + a]] |= 1 << mesh_cell_parts(m)[c];
  hb_int shared = 0, off = 0;
  for (hb_int i = 0; i < nn; i++)
    if (used[i] == 3) shared++, off += fabs(mesh_coords(m)[3 * i + 2] - 0.02) > 1e-12;
  free(used);
  printf("     Gmsh-meshed boxes: %lld nodes shared by both parts\n", (long long)shared);
  CHECK(shared > 0 && off == 0, "cad: %lld nodes shared by both parts, %lld off the interface",
        (long long)shared, (long long)off);
  double worst = 0;
  for (int p = 0; p < mesh_num_parts(m) && p < 2; p++)
    worst = fmax(worst, fabs(mesh_part_volume(m, p) - vol[p]) / vol[p]);
  CHECK_NEAR(worst, 0, 1e-12, "cad: max part volume error against the CAD (rel)");
  worst = 0;
  for (int i = 0; i < nface && i < mesh_num_surfaces(m); i++) {
    char name[32];
    snprintf(name, sizeof name, "face%d", i);
    worst = fmax(worst, fabs(surface_area(m, name) - area[i]) / area[i]);
  }
  CHECK_NEAR(worst, 0, 1e-12, "cad: max surface area error against the CAD (rel)");
  mesh_destroy(&m);
}
#endif

/* ---- bad files ----------------------------------------------------------------------- */

/* tests/data/<file> fails with a message holding want (and want2, may be NULL). */
static void expect_error(const char *file, const char *want, const char *want2) {
  char path[256];
  snprintf(path, sizeof path, "data/%s", file);
  hb_error err = {0};
  mesh *m = NULL;
  int rc = mesh_import(path, NULL, &m, &err);
  int ok = rc < 0 && !m && strstr(err.msg, want) && (!want2 || strstr(err.msg, want2));
  printf("%s %-28s -> %d: %s\n", ok ? "ok  " : "FAIL", file, rc, err.msg);
  CHECK(ok, "%s: expected an error with '%s'%s%s", file, want, want2 ? " and " : "",
        want2 ? want2 : "");
  mesh_destroy(&m);
}

static void bad_files(void) {
  expect_error("bad_truncated.inp", "bad_truncated.inp:9:", "expected 8 node ids");
  expect_error("bad_type.inp", "bad_type.inp:12:", "TYPE=C3D4");
  expect_error("bad_c3d20.inp", "bad_c3d20.inp:25:", "second-order");
  expect_error("bad_node.inp", "bad_node.inp:12:", "node 99 is not defined");
  expect_error("bad_number.inp", "bad_number.inp:5:", "expected a number, found '0.1.5'");
  expect_error("bad_face.inp", "bad_face.inp:15:", "expected S1..S6");
  expect_error("bad_set.inp", "bad_set.inp:14:", "element 5 is not defined");
  expect_error("bad_inverted.inp", "bad_inverted.inp:12: element 1", "inverted");
  hb_error err = {0};
  mesh *m = NULL;
  const char *bonded[2] = {"A", "B"};
  mesh_import_opts o = {.num_bonded = 1, .bonded = bonded};
  int rc = mesh_import("data/bad_node.inp", &o, &m, &err);
  CHECK(rc == HB_ERR_VALUE && strstr(err.msg, "taken as given"), "bonded with .inp: %s",
        err.msg);
#ifdef HOTBOX_GMSH
  expect_error("bad_truncated.msh", "Gmsh cannot", "nodes");
  expect_error("bad_type.msh", "Gmsh type 4 (Tetrahedron 4)", "8-node hexahedra only");
  expect_error("bad_node.msh", "bad_node.msh: Gmsh cannot read it", "Unknown node 99");
  expect_error("bad_number.msh", "Gmsh cannot", NULL);
  expect_error("bad_truncated.unv", "Gmsh cannot read it", NULL);
  expect_error("bad_node.unv", "Gmsh cannot read it", "node index 99");
  expect_error("bad_type.bdf", "Gmsh type 4", "8-node hexahedra only");
  expect_error("bad_quad.msh", "quadrangle 3", "no face of a hexahedron");
  /* a physical group of dimension 4: Gmsh 4.8 crashes (SEGV), the forked probe refuses it
   * ("crashed (signal 11)"; under ASan the child ends by its report: "failed (exit status 1)") */
  expect_error("bad_dim4.msh", "Gmsh cannot read it: its reader", "malformed");
  /* a node line cut short, a hexahedron line with 13 numbers: Gmsh 4.8 SEGV in
   * _associateEntityWithMeshVertices under readUNV (fuzz_mesh_gmsh) */
  expect_error("bad_crash.unv", "Gmsh cannot read it: its reader", "malformed");
#else
  expect_error("bad_truncated.msh", "built without", "Gmsh");
#endif
}

int main(void) {
  hb_error err;
  mesh *block = make_block();
  static const char *const names[3] = {"bottom", "top", "xmin"};
  double *T = solve(block, names);
  int nfmt = NUM_FMT;
#ifndef HOTBOX_GMSH
  nfmt = 1;
  printf("built without Gmsh: .inp only\n");
#endif
  for (int f = 0; f < nfmt; f++) round_trip(block, T, NULL, "block", f);
  free(T);
  mesh_destroy(&block);

  mesh_abb_params ap;
  mesh_abb_params_default(&ap);
  mesh *abb = NULL;
  mesh_probe *probes = NULL;
  int nprobes = 0;
  CHECK_OK(mesh_abb_generate(&ap, MESH_ABB_COARSE, &abb, &probes, &nprobes, &err), &err);
  free(probes);
  printf("     coarse ABB: %lld nodes, %lld cells, %d parts, %d surfaces\n",
         (long long)mesh_num_nodes(abb), (long long)mesh_num_cells(abb), mesh_num_parts(abb),
         mesh_num_surfaces(abb));
  int ns = mesh_num_surfaces(abb);
  char (*sname)[160] = calloc((size_t)ns + 1, sizeof *sname);
  for (int s = 0; s < ns; s++) snprintf(sname[s], 160, "%s", mesh_surface_name(abb, s));
  double t0 = hb_time_s(), *T_films = solve_all_films(abb, sname);
  printf("     abb: all-films solution in %.2f s\n", hb_time_s() - t0);
  free(sname);
  for (int f = 0; f < nfmt; f++) round_trip(abb, NULL, f == FMT_MSH41 ? T_films : NULL, "abb", f);
  free(T_films);
  mesh_destroy(&abb);

  inp_features();
#ifdef HOTBOX_GMSH
  gmsh_groups();
  gmsh_meshed();
#endif
  bad_files();
  return test_summary();
}
