/* mesh — hexahedral meshes: nodes, 8-node cells in VTK_HEXAHEDRON order, parts, named
 * boundary surfaces and probes; import/export of the hex-in-polygon-file convention
 * (mesh/README.md) through assimp, import of .inp decks and (through Gmsh) .msh, .bdf, .unv
 * meshes; structured generators; quality checks; the trilinear
 * shape functions shared by everything that interpolates on a cell.
 *
 * Coordinates are in metres. Knows nothing of physics.
 * Sources: docs/references.md. */
#ifndef HOTBOX_MESH_H
#define HOTBOX_MESH_H

#include "core/core.h"

typedef struct mesh mesh;

/* Local faces of a hexahedron (VTK node order 0..7: 0-3 at zeta=-1 counter-clockwise seen
 * from +zeta, 4-7 above them). Each face lists its 4 local nodes counter-clockwise seen
 * from outside, so the normal (p1-p0)x(p3-p0) points out of the cell.
 *   face 0: xi=-1   {0,4,7,3}      face 1: xi=+1   {1,2,6,5}
 *   face 2: eta=-1  {0,1,5,4}      face 3: eta=+1  {3,7,6,2}
 *   face 4: zeta=-1 {0,3,2,1}      face 5: zeta=+1 {4,5,6,7}
 * This is also the order of the six quads of a cell in an imported file. */
extern const int MESH_HEX_FACE[6][4];

/* ---- building ------------------------------------------------------------------------ */
int mesh_create(mesh **m, hb_error *err);
void mesh_destroy(mesh **m); /* accepts NULL and *m == NULL; sets *m = NULL */

/* Returns the part id (>= 0) of name, creating the part if new; < 0 on error. */
int mesh_add_part(mesh *m, const char *name, hb_error *err);
/* Appends a node; returns its id through id (may be NULL). */
int mesh_add_node(mesh *m, const double x[3], hb_int *id, hb_error *err);
/* Appends a cell of 8 node ids (VTK order) in part; id may be NULL. */
int mesh_add_cell(mesh *m, int part, const hb_int nodes[8], hb_int *id, hb_error *err);
/* Adds (cell, local face 0..5) to the named surface, creating the surface if new. */
int mesh_add_surface_face(mesh *m, const char *surface, hb_int cell, int face, hb_error *err);

/* ---- reading ------------------------------------------------------------------------- */
hb_int mesh_num_nodes(const mesh *m);
hb_int mesh_num_cells(const mesh *m);
int mesh_num_parts(const mesh *m);
int mesh_num_surfaces(const mesh *m);
const double *mesh_coords(const mesh *m);   /* 3*num_nodes, node-major: x0 y0 z0 x1 ... */
const hb_int *mesh_cells(const mesh *m);    /* 8*num_cells */
const int *mesh_cell_parts(const mesh *m);  /* num_cells */
const char *mesh_part_name(const mesh *m, int part);
int mesh_find_part(const mesh *m, const char *name);       /* -1 if absent */
const char *mesh_surface_name(const mesh *m, int surface);
int mesh_find_surface(const mesh *m, const char *name);    /* -1 if absent */
/* The faces of a surface: n pairs (cell, local face) as cells[i], faces[i]. */
void mesh_surface_faces(const mesh *m, int surface, hb_int *n, const hb_int **cells,
                        const int **faces);
/* Diagonal of the bounding box (m); 0 for an empty mesh. */
double mesh_size(const mesh *m);

/* ---- shape functions of the 8-node trilinear hexahedron ------------------------------ */
/* N[a] and dN[a][0..2] = dN_a/d(xi,eta,zeta) at local point xi in [-1,1]^3. */
void mesh_hex8_shape(const double xi[3], double N[8], double dN[8][3]);
/* Local coordinates of the 8 nodes (+-1). */
extern const double MESH_HEX_NODE_XI[8][3];
/* 2x2x2 Gauss points (+-1/sqrt 3), weights 1. */
extern const double MESH_GAUSS2[8][3];
/* Jacobian J[i][j] = dx_i/dxi_j and its determinant at xi for cell c. */
double mesh_cell_jacobian(const mesh *m, hb_int c, const double xi[3], double J[3][3]);
/* Volume of cell c by 2x2x2 Gauss (exact for trilinear maps). */
double mesh_cell_volume(const mesh *m, hb_int c);
/* Total volume of a part (or of all cells for part < 0). */
double mesh_part_volume(const mesh *m, int part);
/* Area of a named surface by 2x2 Gauss on its bilinear faces. */
double mesh_surface_area(const mesh *m, int surface);

/* ---- checks -------------------------------------------------------------------------- */
/* Every cell has det J > 0 at all 8 Gauss points and at the 8 corners; no duplicate cells
 * (same node set); every surface face's cell and face index valid. Error names part+cell. */
int mesh_check(const mesh *m, hb_error *err);
/* det J of cell c at its 8 Gauss points and 8 corners: fails (HB_ERR_MESH) when det J <= 0
 * ("inverted") or ~0 relative to the cell size ("degenerate"); the message says where in the
 * cell but not which cell (callers prefix it). Used by mesh_check and mesh_import. */
int mesh_check_cell(const mesh *m, hb_int c, hb_error *err);
/* Quality of one part: min scaled Jacobian (corner det J / product of edge lengths) and
 * max aspect ratio (longest / shortest edge) over its cells. */
void mesh_part_quality(const mesh *m, int part, double *min_scaled_jac, double *max_aspect);

/* ---- import / export (mesh/README.md) ------------------------------------------------ */
typedef struct mesh_import_opts {
  /* Relative merge tolerance: corners closer than merge_rel * mesh_size are one node. */
  double merge_rel;          /* default 1e-6 when 0 */
  /* Parts whose coincident nodes are merged with each other (bonded); all others keep
   * their own nodes at a shared interface. bond_all merges across every part. */
  int bond_all;
  int num_bonded;            /* number of pairs in bonded */
  const char *const *bonded; /* 2*num_bonded part names: a0 b0 a1 b1 ... */
} mesh_import_opts;

/* Reads a mesh file, by its extension (case-insensitive):
 *   .inp                     CalculiX / Abaqus deck (*NODE, *ELEMENT C3D8/DC3D8, *ELSET parts,
 *                            *SURFACE and *NSET surfaces; read_inp.c)
 *   .msh .bdf .nas .unv      Gmsh 2.2/4.1, Nastran, I-DEAS universal, through the Gmsh
 *                            library (3D physical groups parts, 2D ones surfaces; read_gmsh.c);
 *                            HB_ERR_VALUE naming the missing library when built without it
 *   anything else            the hex-in-polygon convention through assimp (OBJ tested).
 * The node-based formats take nodes as given (parts sharing nodes are bonded): merge_rel is
 * not used there and bond_all / bonded fail (HB_ERR_VALUE). Errors name file and line (.inp)
 * or carry Gmsh's message. */
int mesh_import(const char *path, const mesh_import_opts *opts, mesh **m, hb_error *err);
/* Writes the convention as Wavefront OBJ (shortest round-trip %.15g..%.17g), atomically. */
int mesh_write_obj(const mesh *m, const char *path, hb_error *err);

/* ---- generators ---------------------------------------------------------------------- */
/* Block [0,lx]x[0,ly]x[0,lz] of nx*ny*nz cells in one part `block` with surfaces xmin,
 * xmax, ymin, ymax, zmin, zmax. */
int mesh_block(int nx, int ny, int nz, double lx, double ly, double lz, mesh **m,
               hb_error *err);
/* Hollow cylinder r_in..r_out, height h (z), nr*nt*nz cells, revolved structured grid;
 * part `cylinder`, surfaces inner, outer, bottom, top. nt >= 3 cells around. */
int mesh_annulus(int nr, int nt, int nz, double r_in, double r_out, double h, mesh **m,
                 hb_error *err);

/* ---- probes -------------------------------------------------------------------------- */
/* Locate point x (m) in a cell (of part, or any part if part < 0): local coordinates by
 * Newton on the trilinear map, inside within 1e-8. Fails with a message when outside. */
int mesh_locate(const mesh *m, const double x[3], int part, hb_int *cell, double xi[3],
                hb_error *err);
/* Local coordinates xi of point x in the one cell c (the test of mesh_locate, for callers
 * with their own search structure): 1 when x is inside (max |xi| <= 1 + 1e-8), else 0. */
int mesh_cell_contains(const mesh *m, hb_int c, const double x[3], double xi[3]);
/* Interpolate nodal values u (num_nodes) at (cell, xi) with the shape functions. */
double mesh_interp(const mesh *m, hb_int cell, const double xi[3], const double *u);

/* ---- named probes (observation nodes) ------------------------------------------------ */
typedef struct mesh_probe {
  char name[64];
  char part[64];         /* part the point must lie in; "" = any part */
  char description[192];
  double x[3];           /* m */
  hb_int cell;           /* filled by mesh_probes_locate */
  double xi[3];
} mesh_probe;
/* Reads CSV with the header `name,part,x_m,y_m,z_m[,description]` (libcsv); *probes is
 * malloc'ed (free()). Errors name file, line and column. */
int mesh_probes_read_csv(const char *path, mesh_probe **probes, int *n, hb_error *err);
/* Writes the same format, atomically. */
int mesh_probes_write_csv(const char *path, const mesh_probe *probes, int n, hb_error *err);
/* Locates every probe in its part (mesh_locate); error names the probe. */
int mesh_probes_locate(const mesh *m, mesh_probe *probes, int n, hb_error *err);

/* ---- ABB generator: double-row tapered roller bearing in its axle box ---------------- */
/* Parametric hexahedral mesh of the axle-box bearing (ABB) of seed 003 §2.2: two cones
 * (inner_ring_i/o), one double cup (outer_ring), two rows of tapered rollers
 * (rollers_i/o, O-grid sections), two pocketed cages (cage_i/o), two seal rings
 * (seal_i/o), the hollow axle journal (axle), the housing with a flat suspension seat
 * on top (axle_box: its section is the convex hull of the circle r_box and the seat's
 * corners (+-w_seat, z_seat)) and its front cover (end_cover). mesh/abb.ini documents
 * every parameter with its source; units there are mm and degrees, here m and radians.
 *
 * Frame: x = axle axis, positive outboard; z vertical up; y completes the right-handed
 * frame (longitudinal). The bearing centre plane is x = 0; i = inside row (x < 0),
 * o = outside row (x > 0, the mirror image). A revolved point (x, r, theta) is at
 * (x, r sin theta, r cos theta): theta = 0 is the top, where roller 0 of each row and the
 * observation nodes are (vertical section y = 0, z > 0).
 *
 * Raceway and roller cones share their apex on the axle axis (on-apex design): the roller
 * axis is tilted by alpha_m = (alpha_i + alpha_o)/2 and its half-angle beta follows from
 * tan beta = (D/2) sin alpha_m / (d_m/2), so the roller touches both raceways along
 * straight lines; the raceway angles actually meshed are alpha_m -+ beta (reported in
 * mesh_abb_geom; loading fails if they differ from the given ones by > 0.05 deg).
 * Parts never share nodes; coincident interfaces (cone bore / axle seat, cup / housing
 * bore, cone / cone, seal / cup, cover / housing) have coincident nodes, so importing with
 * bonded parts merges them conformingly. */
enum { MESH_ABB_COARSE, MESH_ABB_MEDIUM, MESH_ABB_FINE, MESH_ABB_NUM_LEVELS };

/* Mesh density of one level ([coarse], [medium], [fine] in abb.ini). */
typedef struct mesh_abb_level {
  int n_theta;       /* cells around the revolved parts: a multiple of rollers_per_row and 4 */
  double h_bearing_m;  /* target cell size in the ring, seal and cage profiles (m) */
  double h_outer_m;    /* axial cell size in axle, housing, cover (m); radially twice that */
  int roller_core;   /* O-grid core cells per side; 4*roller_core cells round a roller */
  int roller_rings;  /* O-grid cell layers from the core to the roller surface */
  int roller_axial;  /* cells along a roller and along each raceway band */
  int cage_pocket;   /* cage cells across a pocket (left out) and across a bar */
  int cage_bar;
} mesh_abb_level;

typedef struct mesh_abb_params {
  /* bearing: seed 000 Table 2 / seed 002 Table 3 and the 130 x 230 x 160 envelope */
  double roller_mean_diameter_m, roller_length_m, pitch_diameter_m;
  double alpha_inner_rad, alpha_outer_rad; /* roller-inner and roller-outer raceway contact angles */
  int rollers_per_row;
  double bore_m, outer_diameter_m, width_m; /* cone bore, cup OD, width of cup = two cones */
  /* chosen (abb.ini says why) */
  double row_spacing_m;                 /* axial distance of the two rows' roller centres */
  double rib_large_height_m, rib_small_height_m, rib_gap_m;
  double cage_inner_offset_m, cage_outer_offset_m; /* cage shell, normal to the pitch cone */
  double cage_clearance_m, cage_ring_small_m, cage_ring_large_m;
  double seal_width_m, seal_gap_m;
  double axle_bore_m, axle_extension_m;
  double box_wall_m, box_seat_height_m, box_seat_width_m;
  double box_recess_inboard_m, box_recess_outboard_m, box_back_wall_m, labyrinth_gap_m;
  double cover_thickness_m, cover_seat_m;
  double probe_depth_m; /* how far inside its part a contact/surface probe sits */
  mesh_abb_level level[MESH_ABB_NUM_LEVELS];
} mesh_abb_params;

/* The built-in defaults, identical to mesh/abb.ini. */
void mesh_abb_params_default(mesh_abb_params *p);
/* Defaults, then the INI file at path (NULL: none), then nset "section.key=value"
 * overrides (sections abb, coarse, medium, fine). Values out of range, unknown keys and
 * inconsistent dimensions fail with a message naming file, line, section and key. */
int mesh_abb_params_load(const char *path, int nset, const char *const *sets,
                         mesh_abb_params *p, hb_error *err);
/* "coarse" | "medium" | "fine" -> MESH_ABB_*; NULL name -> medium. */
int mesh_abb_level_parse(const char *name, int *level, hb_error *err);
const char *mesh_abb_level_name(int level);

/* Derived geometry of the inside row in its meridian plane (x, r), m and rad; the
 * outside row is the mirror x -> -x. P(t, a) = (xc, rm) + t d + a n is the point at
 * station t along the roller axis (small end -L/2 .. large end +L/2) and height a normal
 * to it; the roller radius there is rho(t) = rho_m + t tan(beta); its inner contact line
 * is a = -rho(t), its outer one a = +rho(t). */
typedef struct mesh_abb_geom {
  int z;                           /* rollers per row */
  double alpha_m, beta;            /* roller axis tilt, roller half-angle */
  double alpha_i, alpha_o;         /* meshed raceway cone half-angles (alpha_m -+ beta) */
  double xc, rm, rho_m, len;       /* roller centre (x, r), mean radius, length */
  double d[2], n[2];               /* roller axis direction (to the large end), normal */
  double x_apex;                   /* common apex of the inside row's cones on the axis */
  double t_small, t_large;         /* stations of the small and large rib faces (band ends) */
  double t_pocket_small, t_pocket_large; /* stations of the cage side-ring pocket faces */
  double t_cage_small, t_cage_large;     /* stations of the cage's ends */
  double h_cage_in, h_cage_out;    /* cage shell between these heights */
  double theta_pocket;             /* cage pocket half-angle about the roller azimuth */
  double r_bore, r_axle_bore, r_cup, r_box, r_cover, z_seat, w_seat, r_labyrinth;
  double r_rib_large, r_rib_small; /* radii of the cone rib tops */
  double x_rib_large, x_rib_small; /* x of the rib faces' top corners */
  double r_seal_bore, r_seal_lip;  /* seal ring radii: cup bore under it, its bore */
  double half_width;               /* cones and cup span -half_width .. +half_width */
  double x_seal;                   /* inner face of the inside seal (-half_width + seal width) */
  double x_box_in, x_wall_in, x_box_out, x_cover_out, x_cut; /* housing, cover, axle ends */
} mesh_abb_geom;

int mesh_abb_geometry(const mesh_abb_params *p, mesh_abb_geom *g, hb_error *err);
/* Meridian section of a revolved part as a counter-clockwise polygon (x, r) in m, at most
 * max points, for Pappus volumes: axle, inner_ring_i/o, outer_ring, seal_i/o, axle_box
 * (without the seat, i.e. revolved at r_box), cage_i/o (the shell before the pockets). */
int mesh_abb_profile(const mesh_abb_geom *g, const char *part, double (*xr)[2], int max,
                     int *n, hb_error *err);
/* Generates the mesh at level (MESH_ABB_*) and the 36 observation nodes of seed 003
 * Table 2 (a1-a9, a11-a19, r1-r9, r11-r19; *probes malloc'ed, located in their parts).
 * The mesh passes mesh_check. */
int mesh_abb_generate(const mesh_abb_params *p, int level, mesh **m, mesh_probe **probes,
                      int *nprobes, hb_error *err);

#endif
