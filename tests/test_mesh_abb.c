/* The axle-box bearing generator (mesh_abb_*): mesh/abb.ini equals the built-in defaults;
 * bad parameters fail naming file, line and key; at the coarse and medium levels the mesh
 * passes mesh_check with min scaled Jacobian > 0 in every part; part volumes match closed
 * forms (rings and housing by Pappus on their sections, rollers as frustums, cage minus its
 * pockets, cover as a disc) within 1 % at medium and the faceted exact values within 1e-9;
 * raceway band areas within 2 %; rollers touch the exact raceway cones along one line of
 * nodes each (gap < 1 um, also to the faceted raceway) and clear them elsewhere; no roller
 * node lies strictly inside a ring, cage or seal cell and no such node inside a roller cell;
 * the 36 observation nodes lie in their parts; OBJ write + import keeps counts and volumes.
 * Every level is generated, checked and round-tripped; HOTBOX_ABB_QUICK=1 skips the fine
 * level and the medium round trip (for quick local runs).
 * The geometry the test compares with is rebuilt here from the parameters (on-apex cones,
 * frustums) wherever that is short; the ring sections come from mesh_abb_profile. */
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "mesh/mesh.h"
#include "testutil.h"

#define PI 3.14159265358979323846

static mesh_abb_params P;
static mesh_abb_geom G;

static double now(void) { return hb_time_s(); }

/* ---- closed forms -------------------------------------------------------------------- */

/* Integral of r dA over a polygon in (x, r) (counter-clockwise). */
static double moment_r(const double (*p)[2], int n) {
  double m = 0;
  for (int i = 0; i < n; i++) {
    int j = (i + 1) % n;
    m += (p[i][0] * p[j][1] - p[j][0] * p[i][1]) * (p[i][1] + p[j][1]);
  }
  return m / 6;
}

static double part_moment(const char *part) {
  double xr[32][2];
  int n;
  hb_error err = {0};
  CHECK_OK(mesh_abb_profile(&G, part, xr, 32, &n, &err), &err);
  return moment_r((const double(*)[2])xr, n);
}

static void meridian(double t, double a, double xr[2]) {
  xr[0] = G.xc + t * G.d[0] + a * G.n[0];
  xr[1] = G.rm + t * G.d[1] + a * G.n[1];
}

/* ---- geometry helpers ---------------------------------------------------------------- */

/* Signed distance from x to the raceway cone of half-angle alpha with apex (xa, 0) opening
 * towards -x (inside row; outside-row points are mirrored first): > 0 away from the axis. */
static double cone_sdist(const double x[3], int outside, double alpha) {
  double xx = outside ? -x[0] : x[0], rho = hypot(x[1], x[2]);
  return (xx - G.x_apex) * sin(alpha) + rho * cos(alpha);
}

static double dot3(const double a[3], const double b[3]) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* Distance from p to triangle abc (Ericson, Real-Time Collision Detection, 5.1.5). */
static double tri_dist(const double p[3], const double a[3], const double b[3], const double c[3]) {
  double ab[3], ac[3], ap[3], q[3];
  for (int i = 0; i < 3; i++) {
    ab[i] = b[i] - a[i];
    ac[i] = c[i] - a[i];
    ap[i] = p[i] - a[i];
  }
  double d1 = dot3(ab, ap), d2 = dot3(ac, ap);
  if (d1 <= 0 && d2 <= 0) {
    memcpy(q, a, sizeof q);
    goto out;
  }
  double bp[3] = {p[0] - b[0], p[1] - b[1], p[2] - b[2]};
  double d3 = dot3(ab, bp), d4 = dot3(ac, bp);
  if (d3 >= 0 && d4 <= d3) {
    memcpy(q, b, sizeof q);
    goto out;
  }
  double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    double v = d1 / (d1 - d3);
    for (int i = 0; i < 3; i++) q[i] = a[i] + v * ab[i];
    goto out;
  }
  double cp[3] = {p[0] - c[0], p[1] - c[1], p[2] - c[2]};
  double d5 = dot3(ab, cp), d6 = dot3(ac, cp);
  if (d6 >= 0 && d5 <= d6) {
    memcpy(q, c, sizeof q);
    goto out;
  }
  double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    double w = d2 / (d2 - d6);
    for (int i = 0; i < 3; i++) q[i] = a[i] + w * ac[i];
    goto out;
  }
  double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) {
    double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    for (int i = 0; i < 3; i++) q[i] = b[i] + w * (c[i] - b[i]);
    goto out;
  }
  double den = 1 / (va + vb + vc), v = vb * den, w = vc * den;
  for (int i = 0; i < 3; i++) q[i] = a[i] + ab[i] * v + ac[i] * w;
out:
  return sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
              (p[2] - q[2]) * (p[2] - q[2]));
}

/* Distance from x to the faceted surface (its quads as two triangles each). */
static double surface_dist(const mesh *m, const char *surface, const double x[3]) {
  int s = mesh_find_surface(m, surface);
  hb_int n;
  const hb_int *cells;
  const int *faces;
  mesh_surface_faces(m, s, &n, &cells, &faces);
  const double *X = mesh_coords(m);
  double best = INFINITY;
  for (hb_int i = 0; i < n; i++) {
    const hb_int *cn = mesh_cells(m) + 8 * cells[i];
    const double *q[4];
    for (int a = 0; a < 4; a++) q[a] = X + 3 * cn[MESH_HEX_FACE[faces[i]][a]];
    best = fmin(best, fmin(tri_dist(x, q[0], q[1], q[2]), tri_dist(x, q[0], q[2], q[3])));
  }
  return best;
}

/* ---- a binned point-in-cell search over chosen parts --------------------------------- */

typedef struct bins {
  const mesh *m;
  double lo[3], h;
  int n[3];
  hb_int *start, *list; /* CSR: cells of bin b are list[start[b] .. start[b+1]) */
} bins;

static void cell_box(const mesh *m, hb_int c, double lo[3], double hi[3]) {
  const double *X = mesh_coords(m);
  const hb_int *cn = mesh_cells(m) + 8 * c;
  for (int d = 0; d < 3; d++) lo[d] = hi[d] = X[3 * cn[0] + d];
  for (int a = 1; a < 8; a++)
    for (int d = 0; d < 3; d++) {
      lo[d] = fmin(lo[d], X[3 * cn[a] + d]);
      hi[d] = fmax(hi[d], X[3 * cn[a] + d]);
    }
}

static int bin_of(const bins *b, int d, double v) {
  int i = (int)floor((v - b->lo[d]) / b->h);
  return i < 0 ? 0 : i >= b->n[d] ? b->n[d] - 1 : i;
}

/* Bins of side h over the cells whose part is marked in want[]. */
static void bins_build(bins *b, const mesh *m, const int *want, double h) {
  memset(b, 0, sizeof *b);
  b->m = m;
  b->h = h;
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  const int *cp = mesh_cell_parts(m);
  for (hb_int c = 0; c < mesh_num_cells(m); c++) {
    if (!want[cp[c]]) continue;
    double l[3], u[3];
    cell_box(m, c, l, u);
    for (int d = 0; d < 3; d++) {
      lo[d] = fmin(lo[d], l[d]);
      hi[d] = fmax(hi[d], u[d]);
    }
  }
  for (int d = 0; d < 3; d++) {
    b->lo[d] = lo[d];
    b->n[d] = (int)((hi[d] - lo[d]) / h) + 1;
  }
  size_t nb = (size_t)b->n[0] * b->n[1] * b->n[2];
  b->start = calloc(nb + 1, sizeof *b->start);
  for (int pass = 0; pass < 2; pass++) {
    hb_int *fill = pass ? calloc(nb, sizeof *fill) : NULL;
    for (hb_int c = 0; c < mesh_num_cells(m); c++) {
      if (!want[cp[c]]) continue;
      double l[3], u[3];
      cell_box(m, c, l, u);
      for (int i = bin_of(b, 0, l[0]); i <= bin_of(b, 0, u[0]); i++)
        for (int j = bin_of(b, 1, l[1]); j <= bin_of(b, 1, u[1]); j++)
          for (int k = bin_of(b, 2, l[2]); k <= bin_of(b, 2, u[2]); k++) {
            size_t s = ((size_t)k * b->n[1] + j) * b->n[0] + i;
            if (pass == 0)
              b->start[s + 1]++;
            else
              b->list[b->start[s] + fill[s]++] = c;
          }
    }
    if (pass == 0) {
      for (size_t s = 0; s < nb; s++) b->start[s + 1] += b->start[s];
      b->list = calloc((size_t)b->start[nb] + 1, sizeof *b->list);
    }
    free(fill);
  }
}

static void bins_free(bins *b) {
  free(b->start);
  free(b->list);
}

/* Local coordinates of x in cell c by Newton; 0 if it does not converge. */
static int inverse_map(const mesh *m, hb_int c, const double x[3], double xi[3]) {
  const double *X = mesh_coords(m);
  const hb_int *cn = mesh_cells(m) + 8 * c;
  xi[0] = xi[1] = xi[2] = 0;
  for (int it = 0; it < 30; it++) {
    double N[8], dN[8][3], r[3] = {0}, J[3][3] = {{0}};
    mesh_hex8_shape(xi, N, dN);
    for (int a = 0; a < 8; a++)
      for (int i = 0; i < 3; i++) {
        r[i] += N[a] * X[3 * cn[a] + i];
        for (int j = 0; j < 3; j++) J[i][j] += X[3 * cn[a] + i] * dN[a][j];
      }
    for (int i = 0; i < 3; i++) r[i] = x[i] - r[i];
    double det = J[0][0] * (J[1][1] * J[2][2] - J[1][2] * J[2][1]) -
                 J[0][1] * (J[1][0] * J[2][2] - J[1][2] * J[2][0]) +
                 J[0][2] * (J[1][0] * J[2][1] - J[1][1] * J[2][0]);
    if (!(fabs(det) > 0)) return 0;
    double dx[3];
    for (int i = 0; i < 3; i++) {
      double A[3][3];
      memcpy(A, J, sizeof A);
      for (int k = 0; k < 3; k++) A[k][i] = r[k];
      dx[i] = (A[0][0] * (A[1][1] * A[2][2] - A[1][2] * A[2][1]) -
               A[0][1] * (A[1][0] * A[2][2] - A[1][2] * A[2][0]) +
               A[0][2] * (A[1][0] * A[2][1] - A[1][1] * A[2][0])) /
              det;
    }
    double step = 0;
    for (int i = 0; i < 3; i++) {
      xi[i] += dx[i];
      xi[i] = fmax(-3, fmin(3, xi[i]));
      step = fmax(step, fabs(dx[i]));
    }
    if (step < 1e-13) return 1;
  }
  return 0;
}

/* A cell (of the binned parts) holding x strictly inside (max |xi| < 1 - 1e-9), or -1. */
static hb_int strictly_inside(const bins *b, const double x[3]) {
  for (int d = 0; d < 3; d++)
    if (x[d] < b->lo[d] || x[d] > b->lo[d] + b->n[d] * b->h) return -1;
  size_t s =
      ((size_t)bin_of(b, 2, x[2]) * b->n[1] + bin_of(b, 1, x[1])) * b->n[0] + bin_of(b, 0, x[0]);
  for (hb_int i = b->start[s]; i < b->start[s + 1]; i++) {
    hb_int c = b->list[i];
    double lo[3], hi[3], xi[3];
    cell_box(b->m, c, lo, hi);
    if (x[0] <= lo[0] || x[0] >= hi[0] || x[1] <= lo[1] || x[1] >= hi[1] || x[2] <= lo[2] ||
        x[2] >= hi[2])
      continue;
    if (inverse_map(b->m, c, x, xi) && fmax(fabs(xi[0]), fmax(fabs(xi[1]), fabs(xi[2]))) < 1 - 1e-9)
      return c;
  }
  return -1;
}

/* ---- the checks ---------------------------------------------------------------------- */

static void test_params(void) {
  hb_error err = {0};
  mesh_abb_params def, file;
  mesh_abb_params_default(&def);
  char path[4200];
  const char *src = getenv("HOTBOX_SRC");
  snprintf(path, sizeof path, "%s/mesh/abb.ini", src ? src : "..");
  CHECK_OK(mesh_abb_params_load(path, 0, NULL, &file, &err), &err);
  CHECK(memcmp(&def, &file, sizeof def) == 0, "mesh/abb.ini differs from the built-in defaults");
  printf("ok   mesh/abb.ini == built-in defaults\n");

  const char *sets[] = {"abb.row_spacing_mm=30"};
  int rc = mesh_abb_params_load(path, 1, sets, &file, &err);
  CHECK(rc < 0 && strstr(err.msg, "--set abb.row_spacing_mm") && strstr(err.msg, "too small"),
        "row spacing error: %s", err.msg);
  printf("     --set abb.row_spacing_mm=30 -> %s\n", err.msg);
  const char *sets2[] = {"abb.roler_length_mm=45"};
  rc = mesh_abb_params_load(NULL, 1, sets2, &file, &err);
  CHECK(rc < 0 && strstr(err.msg, "roler_length_mm") && strstr(err.msg, "unknown key"),
        "typo error: %s", err.msg);
  const char *sets3[] = {"medium.n_theta=170"};
  rc = mesh_abb_params_load(NULL, 1, sets3, &file, &err);
  CHECK(rc < 0 && strstr(err.msg, "n_theta") && strstr(err.msg, "multiple"), "n_theta: %s",
        err.msg);
  const char *sets4[] = {"abb.roller_mean_diameter_mm=26"};
  rc = mesh_abb_params_load(NULL, 1, sets4, &file, &err);
  CHECK(rc < 0 && strstr(err.msg, "on-apex"), "on-apex: %s", err.msg);

  char tmp[64];
  snprintf(tmp, sizeof tmp, "/tmp/test_mesh_abb_%d.ini", (int)getpid());
  FILE *f = fopen(tmp, "w");
  fputs("[abb]\n; a comment\nbore_mm = 130\ncage_clearance_mm = lots\n", f);
  fclose(f);
  rc = mesh_abb_params_load(tmp, 0, NULL, &file, &err);
  char want[128];
  snprintf(want, sizeof want, "%s:4: [abb] cage_clearance_mm: expected a number", tmp);
  CHECK(rc < 0 && strstr(err.msg, want), "bad number: %s", err.msg);
  printf("     %s\n", err.msg);
  f = fopen(tmp, "w");
  fputs("[abb]\nbox_seat_height_mm = 140.5\n", f);
  fclose(f);
  rc = mesh_abb_params_load(tmp, 0, NULL, &file, &err);
  snprintf(want, sizeof want, "%s:2: [abb] box_seat_height_mm", tmp);
  CHECK(rc < 0 && strstr(err.msg, want), "seat: %s", err.msg);
  printf("     %s\n", err.msg);
  remove(tmp);
  int level;
  CHECK(mesh_abb_level_parse("huge", &level, &err) < 0 && strstr(err.msg, "coarse"), "level");
  double xr[4][2];
  int n;
  CHECK(mesh_abb_profile(&G, "rollers_i", xr, 4, &n, &err) < 0, "profile of a roller");
}

/* The on-apex geometry, rebuilt from the parameters. */
static void test_geometry(void) {
  double am = 0.5 * (P.alpha_inner_rad + P.alpha_outer_rad), rm = P.pitch_diameter_m / 2;
  double rho = P.roller_mean_diameter_m / 2;
  double beta = atan(rho * sin(am) / rm);
  CHECK_NEAR(G.beta, beta, 1e-15, "roller half-angle (on-apex)");
  CHECK_NEAR(G.beta, 0.5 * (P.alpha_outer_rad - P.alpha_inner_rad), 0.05 * PI / 180,
             "half-angle vs (alpha_o - alpha_i)/2 within 0.05 deg");
  CHECK_NEAR(G.alpha_i, am - beta, 1e-15, "inner cone angle");
  CHECK_NEAR(G.alpha_o, am + beta, 1e-15, "outer cone angle");
  CHECK_NEAR(G.x_apex, -P.row_spacing_m / 2 + rm / tan(am), 1e-12, "common apex x");
  /* the roller's inner and outer generators pass through the apex */
  for (int side = -1; side <= 1; side += 2) {
    double t = -rho / tan(beta), xr[2];
    meridian(t, side * (rho + t * tan(beta)), xr);
    CHECK_NEAR(xr[1], 0, 1e-12, "generator reaches the axis at the apex (r)");
    CHECK_NEAR(xr[0], G.x_apex, 1e-12, "generator reaches the axis at the apex (x)");
  }
}

static int part_of(const mesh *m, const char *name) {
  int p = mesh_find_part(m, name);
  CHECK(p >= 0, "part %s missing", name);
  return p;
}

static void test_volumes(const mesh *m, int level, int strict) {
  const mesh_abb_level *lv = &P.level[level];
  double nt = lv->n_theta, fac = nt * sin(2 * PI / nt); /* faceted revolve / integral r dA */
  char what[160];
  double tol = strict ? 0.01 : 0.03;
  const char *rings[] = {"axle", "inner_ring_i", "inner_ring_o", "outer_ring", "seal_i", "seal_o"};
  for (int i = 0; i < 6; i++) {
    double mom = part_moment(rings[i]), v = mesh_part_volume(m, part_of(m, rings[i]));
    snprintf(what, sizeof what, "%s volume / Pappus (%s)", rings[i], mesh_abb_level_name(level));
    CHECK_NEAR(v / (2 * PI * mom), 1, tol, what);
    snprintf(what, sizeof what, "%s volume / faceted Pappus", rings[i]);
    CHECK_NEAR(v / (fac * mom), 1, 1e-9, what);
  }
  /* the axle, independently of the profile */
  double va = PI * (P.bore_m * P.bore_m - P.axle_bore_m * P.axle_bore_m) / 4 *
              (P.width_m / 2 + P.width_m / 2 + P.axle_extension_m);
  CHECK_NEAR(mesh_part_volume(m, part_of(m, "axle")) / (fac / (2 * PI) * va), 1, 1e-9,
             "axle = faceted hollow cylinder from the parameters");
  /* rollers: Z frustums pi L (r1^2 + r1 r2 + r2^2)/3, the nominal half-angle */
  double bn = 0.5 * (P.alpha_outer_rad - P.alpha_inner_rad), L = P.roller_length_m;
  double r1 = P.roller_mean_diameter_m / 2 - L / 2 * tan(bn),
         r2 = P.roller_mean_diameter_m / 2 + L / 2 * tan(bn);
  double vr = P.rollers_per_row * PI * L * (r1 * r1 + r1 * r2 + r2 * r2) / 3;
  int M = 4 * lv->roller_core;
  double s1 = G.rho_m - L / 2 * tan(G.beta), s2 = G.rho_m + L / 2 * tan(G.beta);
  double vr_facet =
      P.rollers_per_row * M / 2.0 * sin(2 * PI / M) * L * (s1 * s1 + s1 * s2 + s2 * s2) / 3;
  for (int row = 0; row < 2; row++) {
    const char *name = row ? "rollers_o" : "rollers_i";
    double v = mesh_part_volume(m, part_of(m, name));
    snprintf(what, sizeof what, "%s volume / %d frustums (%s)", name, P.rollers_per_row,
             mesh_abb_level_name(level));
    CHECK_NEAR(v / vr, 1, tol, what);
    snprintf(what, sizeof what, "%s volume / faceted frustums (%d-gon)", name, M);
    CHECK_NEAR(v / vr_facet, 1, 1e-9, what);
  }
  /* cage: revolved shell minus Z pockets (pocket stations x 2 theta_p) */
  double pk[4][2];
  meridian(G.t_pocket_small, G.h_cage_in, pk[0]);
  meridian(G.t_pocket_large, G.h_cage_in, pk[1]);
  meridian(G.t_pocket_large, G.h_cage_out, pk[2]);
  meridian(G.t_pocket_small, G.h_cage_out, pk[3]);
  double mp = fabs(moment_r((const double(*)[2])pk, 4));
  int Z = P.rollers_per_row, kp = lv->cage_pocket, kb = lv->cage_bar;
  double dp = 2 * G.theta_pocket / kp, db = (2 * PI / Z - 2 * G.theta_pocket) / kb;
  for (int row = 0; row < 2; row++) {
    const char *name = row ? "cage_o" : "cage_i";
    double ms = part_moment(name), v = mesh_part_volume(m, part_of(m, name));
    double exact = 2 * PI * ms - Z * 2 * G.theta_pocket * mp;
    double facet = Z * (kp * sin(dp) + kb * sin(db)) * ms - Z * kp * sin(dp) * mp;
    snprintf(what, sizeof what, "%s volume / shell minus pockets (%s)", name,
             mesh_abb_level_name(level));
    CHECK_NEAR(v / exact, 1, tol, what);
    CHECK_NEAR(v / facet, 1, 1e-9, "cage volume / faceted shell minus pockets");
  }
  /* housing: revolved section plus the seat (convex hull of circle and seat corners) */
  double R = G.r_box, w = G.w_seat, zs = G.z_seat, rc = hypot(w, zs);
  double tht = atan2(w, zs) + acos(R / rc);
  double a_seat = w * zs + R * sqrt(rc * rc - R * R) - R * R * tht;
  double vb = 2 * PI * part_moment("axle_box") + (G.x_box_out - G.x_box_in) * a_seat;
  CHECK_NEAR(mesh_part_volume(m, part_of(m, "axle_box")) / vb, 1, tol,
             "axle_box volume / Pappus + seat");
  /* cover: a disc; faceted as an n_theta-gon */
  double t = G.x_cover_out - G.x_box_out, vc = PI * G.r_cover * G.r_cover * t;
  double v = mesh_part_volume(m, part_of(m, "end_cover"));
  CHECK_NEAR(v / vc, 1, tol, "end_cover volume / disc");
  CHECK_NEAR(v / (nt / 2 * sin(2 * PI / nt) * G.r_cover * G.r_cover * t), 1, 1e-9,
             "end_cover volume / faceted disc");
  CHECK_NEAR(mesh_part_volume(m, part_of(m, "inner_ring_i")),
             mesh_part_volume(m, part_of(m, "inner_ring_o")), 1e-15, "the rows are mirror images");
}

static void test_bands(const mesh *m, int level) {
  char what[160];
  for (int outer = 0; outer < 2; outer++) {
    double a[2], b[2], sg = outer ? 1 : -1;
    meridian(G.t_small, sg * (G.rho_m + G.t_small * tan(G.beta)), a);
    meridian(G.t_large, sg * (G.rho_m + G.t_large * tan(G.beta)), b);
    double area = PI * (a[1] + b[1]) * hypot(b[0] - a[0], b[1] - a[1]);
    for (int row = 0; row < 2; row++) {
      char name[32];
      snprintf(name, sizeof name, "raceway_%s_%s", outer ? "outer" : "inner", row ? "o" : "i");
      int s = mesh_find_surface(m, name);
      CHECK(s >= 0, "surface %s", name);
      snprintf(what, sizeof what, "%s area / frustum band (%s)", name, mesh_abb_level_name(level));
      CHECK_NEAR(mesh_surface_area(m, s) / area, 1, 0.02, what);
    }
  }
}

/* Roller surface nodes against the exact raceway cones and the faceted raceways. */
static void test_contact(const mesh *m, int level) {
  const mesh_abb_level *lv = &P.level[level];
  const double *X = mesh_coords(m);
  unsigned char *seen = calloc((size_t)mesh_num_nodes(m), 1);
  for (int row = 0; row < 2; row++) {
    char name[32], race[2][32];
    snprintf(name, sizeof name, "roller_%s", row ? "o" : "i");
    snprintf(race[0], sizeof race[0], "raceway_inner_%s", row ? "o" : "i");
    snprintf(race[1], sizeof race[1], "raceway_outer_%s", row ? "o" : "i");
    int s = mesh_find_surface(m, name);
    hb_int n;
    const hb_int *cells;
    const int *faces;
    mesh_surface_faces(m, s, &n, &cells, &faces);
    int count[2] = {0, 0};
    double worst_on[2] = {0, 0}, worst_facet[2] = {0, 0}, min_off[2] = {INFINITY, INFINITY};
    double min_all[2] = {INFINITY, INFINITY};
    for (hb_int i = 0; i < n; i++)
      for (int a = 0; a < 4; a++) {
        hb_int v = mesh_cells(m)[8 * cells[i] + MESH_HEX_FACE[faces[i]][a]];
        if (seen[v] & (1 << row)) continue;
        seen[v] |= (unsigned char)(1 << row);
        const double *x = X + 3 * v;
        double gap[2] = {cone_sdist(x, row, G.alpha_i), -cone_sdist(x, row, G.alpha_o)};
        for (int k = 0; k < 2; k++) {
          min_all[k] = fmin(min_all[k], gap[k]);
          if (fabs(gap[k]) < 1e-6) {
            count[k]++;
            worst_on[k] = fmax(worst_on[k], fabs(gap[k]));
            worst_facet[k] = fmax(worst_facet[k], surface_dist(m, race[k], x));
          } else {
            min_off[k] = fmin(min_off[k], gap[k]);
          }
        }
      }
    for (int k = 0; k < 2; k++) {
      char what[160];
      snprintf(what, sizeof what, "%s: nodes on the %s cone (one line per roller)", name,
               k ? "outer" : "inner");
      CHECK_NEAR(count[k], P.rollers_per_row * (lv->roller_axial + 1), 0, what);
      snprintf(what, sizeof what, "%s: contact-line gap to the exact %s cone (m)", name,
               k ? "outer" : "inner");
      CHECK_NEAR(worst_on[k], 0, 1e-6, what);
      snprintf(what, sizeof what, "%s: contact-line distance to faceted %s (m)", name, race[k]);
      CHECK_NEAR(worst_facet[k], 0, 1e-6, what);
      snprintf(what, sizeof what, "%s: min gap elsewhere to the %s cone > 0 (m)", name,
               k ? "outer" : "inner");
      CHECK(min_off[k] > 1e-6 && min_all[k] > -1e-9, "%s: %g", what, min_off[k]);
      printf("%s %-50s %.4g m\n", min_off[k] > 1e-6 ? "ok  " : "FAIL", what, min_off[k]);
    }
  }
  free(seen);
}

/* No node of `from` parts strictly inside a cell of `into` parts. */
static void no_overlap(const mesh *m, const char *const *from, int nfrom, const char *const *into,
                       int ninto, const char *what) {
  int np = mesh_num_parts(m);
  int *want = calloc((size_t)np, sizeof *want), *src = calloc((size_t)np, sizeof *src);
  for (int i = 0; i < ninto; i++) want[part_of(m, into[i])] = 1;
  for (int i = 0; i < nfrom; i++) src[part_of(m, from[i])] = 1;
  bins b;
  bins_build(&b, m, want, 4e-3);
  unsigned char *isnode = calloc((size_t)mesh_num_nodes(m), 1);
  const int *cp = mesh_cell_parts(m);
  for (hb_int c = 0; c < mesh_num_cells(m); c++)
    if (src[cp[c]])
      for (int a = 0; a < 8; a++) isnode[mesh_cells(m)[8 * c + a]] = 1;
  hb_int tested = 0, bad = 0;
  for (hb_int v = 0; v < mesh_num_nodes(m); v++) {
    if (!isnode[v]) continue;
    tested++;
    hb_int c = strictly_inside(&b, mesh_coords(m) + 3 * v);
    if (c >= 0 && bad++ < 3) {
      const double *x = mesh_coords(m) + 3 * v;
      fprintf(stderr, "  node (%.6g, %.6g, %.6g) strictly inside a cell of %s\n", x[0], x[1], x[2],
              mesh_part_name(m, cp[c]));
    }
  }
  CHECK(bad == 0, "%s: %lld nodes inside", what, (long long)bad);
  printf("%s %s: %lld nodes tested, %lld inside\n", bad ? "FAIL" : "ok  ", what, (long long)tested,
         (long long)bad);
  bins_free(&b);
  free(isnode);
  free(want);
  free(src);
}

static void test_overlap(const mesh *m) {
  const char *rollers[] = {"rollers_i", "rollers_o"};
  const char *solids[] = {"inner_ring_i", "inner_ring_o", "outer_ring", "cage_i",
                          "cage_o",       "seal_i",       "seal_o"};
  no_overlap(m, rollers, 2, solids, 7, "roller nodes vs rings, cages, seals");
  no_overlap(m, solids, 7, rollers, 2, "ring, cage, seal nodes vs rollers");
  const char *cages[] = {"cage_i", "cage_o"},
             *rings[] = {"inner_ring_i", "inner_ring_o", "outer_ring", "seal_i", "seal_o"};
  no_overlap(m, cages, 2, rings, 5, "cage nodes vs rings, seals");
}

/* mesh_locate on a sample of roller surface nodes against the rings and cage, the way a
 * user would check (linear scans: a sample only). */
static void test_locate_sample(const mesh *m) {
  hb_error err = {0};
  const char *parts[] = {"inner_ring_i", "outer_ring", "cage_i"};
  int s = mesh_find_surface(m, "roller_i");
  hb_int n;
  const hb_int *cells;
  const int *faces;
  mesh_surface_faces(m, s, &n, &cells, &faces);
  int inside = 0, tested = 0;
  for (hb_int i = 0; i < n; i += n / 40 + 1) {
    hb_int v = mesh_cells(m)[8 * cells[i] + MESH_HEX_FACE[faces[i]][0]];
    for (int k = 0; k < 3; k++) {
      hb_int cell;
      double xi[3];
      tested++;
      if (mesh_locate(m, mesh_coords(m) + 3 * v, mesh_find_part(m, parts[k]), &cell, xi, &err) ==
              HB_OK &&
          fmax(fabs(xi[0]), fmax(fabs(xi[1]), fabs(xi[2]))) < 1 - 1e-9)
        inside++;
    }
  }
  CHECK(inside == 0, "mesh_locate: %d roller nodes strictly inside", inside);
  printf("%s mesh_locate: %d (node, part) pairs, none strictly inside\n", inside ? "FAIL" : "ok  ",
         tested);
}

static void test_probes(const mesh *m, mesh_probe *p, int n) {
  hb_error err = {0};
  CHECK_NEAR(n, 36, 0, "observation nodes a1-a9, a11-a19, r1-r9, r11-r19");
  static const char *const names[36] = {
      "a1",  "a2",  "a3",  "a4",  "a5",  "a6",  "a7",  "a8",  "a9",  "a11", "a12", "a13",
      "a14", "a15", "a16", "a17", "a18", "a19", "r1",  "r2",  "r3",  "r4",  "r5",  "r6",
      "r7",  "r8",  "r9",  "r11", "r12", "r13", "r14", "r15", "r16", "r17", "r18", "r19"};
  /* the part a description names */
  static const struct {
    const char *word, *part;
  } host[] = {{"Roller large end-cage", "cage"},
              {"Roller small end-cage", "cage"},
              {"Roller", "rollers"},
              {"Outer ring", "outer_ring"},
              {"Inner ring", "inner_ring"},
              {"External surface of axle box", "axle_box"},
              {"Internal surface of axle box", "axle_box"},
              {"Axle box", "axle_box"}};
  for (int i = 0; i < n && i < 36; i++) {
    CHECK(!strcmp(p[i].name, names[i]), "probe %d is %s, want %s", i, p[i].name, names[i]);
    CHECK(p[i].x[1] == 0 && p[i].x[2] > 0, "%s not in the top vertical section", p[i].name);
    const char *want = NULL;
    for (size_t k = 0; k < sizeof host / sizeof host[0] && !want; k++)
      if (!strncmp(p[i].description, host[k].word, strlen(host[k].word))) want = host[k].part;
    CHECK(want && !strncmp(p[i].part, want, strlen(want)), "%s '%s' in part %s", p[i].name,
          p[i].description, p[i].part);
    int row_o = strstr(p[i].description, "(o)") != NULL;
    size_t lp = strlen(p[i].part);
    if (strcmp(p[i].part, "outer_ring") && strcmp(p[i].part, "axle_box"))
      CHECK(p[i].part[lp - 1] == (row_o ? 'o' : 'i'), "%s row", p[i].name);
    CHECK((p[i].x[0] > 0) == row_o, "%s: (i) at x < 0, (o) at x > 0", p[i].name);
  }
  mesh_probe *q = calloc((size_t)n, sizeof *q);
  memcpy(q, p, (size_t)n * sizeof *q);
  CHECK_OK(mesh_probes_locate(m, q, n, &err), &err);
  printf("ok   36 probes located in their named parts\n");
  free(q);
}

static void test_roundtrip(const mesh *m, int level) {
  hb_error err = {0};
  char path[64];
  snprintf(path, sizeof path, "/tmp/test_mesh_abb_%d.obj", (int)getpid());
  double t0 = now();
  CHECK_OK(mesh_write_obj(m, path, &err), &err);
  double t1 = now();
  mesh *r = NULL;
  mesh_import_opts o = {0};
  CHECK_OK(mesh_import(path, &o, &r, &err), &err);
  double t2 = now();
  remove(path);
  printf("     round trip %s: write %.2f s, import %.2f s\n", mesh_abb_level_name(level), t1 - t0,
         t2 - t1);
  CHECK_NEAR(mesh_num_nodes(r), mesh_num_nodes(m), 0, "round trip: nodes");
  CHECK_NEAR(mesh_num_cells(r), mesh_num_cells(m), 0, "round trip: cells");
  CHECK_NEAR(mesh_num_parts(r), mesh_num_parts(m), 0, "round trip: parts");
  CHECK_NEAR(mesh_num_surfaces(r), mesh_num_surfaces(m), 0, "round trip: surfaces");
  double worst = 0, worst_s = 0;
  for (int p = 0; p < mesh_num_parts(m); p++) {
    int q = mesh_find_part(r, mesh_part_name(m, p));
    CHECK(q >= 0, "part %s lost", mesh_part_name(m, p));
    if (q >= 0) worst = fmax(worst, fabs(mesh_part_volume(r, q) / mesh_part_volume(m, p) - 1));
  }
  for (int s = 0; s < mesh_num_surfaces(m); s++) {
    int q = mesh_find_surface(r, mesh_surface_name(m, s));
    CHECK(q >= 0, "surface %s lost", mesh_surface_name(m, s));
    if (q >= 0)
      worst_s = fmax(worst_s, fabs(mesh_surface_area(r, q) / mesh_surface_area(m, s) - 1));
  }
  CHECK_NEAR(worst, 0, 1e-6, "round trip: worst part volume change (relative)");
  CHECK_NEAR(worst_s, 0, 1e-6, "round trip: worst surface area change (relative)");
  /* bonded import merges the coincident interfaces node for node */
  mesh_destroy(&r);
  o.bond_all = 1;
  CHECK_OK(mesh_write_obj(m, path, &err), &err);
  CHECK_OK(mesh_import(path, &o, &r, &err), &err);
  remove(path);
  printf("     bonded import: %lld of %lld nodes remain\n", (long long)mesh_num_nodes(r),
         (long long)mesh_num_nodes(m));
  CHECK(mesh_num_nodes(r) < mesh_num_nodes(m), "bonded import merges nothing");
  CHECK_OK(mesh_check(r, &err), &err);
  mesh_destroy(&r);
}

/* hotbox mesh on the command line (ctest sets HOTBOX): files written, probes read back,
 * exit status 2 for a bad level, 1 for a bad value. */
static void test_cli(void) {
  const char *hb = getenv("HOTBOX");
  if (!hb) {
    printf("     HOTBOX not set: command-line checks skipped\n");
    return;
  }
  char cmd[8192], obj[64], csv[80];
  snprintf(obj, sizeof obj, "/tmp/test_mesh_abb_cli_%d.obj", (int)getpid());
  snprintf(csv, sizeof csv, "/tmp/test_mesh_abb_cli_%d.probes.csv", (int)getpid());
  snprintf(cmd, sizeof cmd,
           "'%s' mesh --level coarse --set abb.box_wall_mm=30 --out %s > /dev/null", hb, obj);
  int st = system(cmd);
  CHECK(WIFEXITED(st) && WEXITSTATUS(st) == 0, "hotbox mesh --level coarse: status %d", st);
  hb_error err = {0};
  mesh_probe *p = NULL;
  int n = 0;
  CHECK_OK(mesh_probes_read_csv(csv, &p, &n, &err), &err);
  CHECK_NEAR(n, 36, 0, "hotbox mesh: probes in FILE.probes.csv");
  CHECK(n > 0 && !strcmp(p[0].name, "a1") && !strcmp(p[n - 1].name, "r19") &&
            strstr(p[0].description, "axle box"),
        "probes CSV content");
  mesh *m = NULL;
  mesh_import_opts o = {0};
  CHECK_OK(mesh_import(obj, &o, &m, &err), &err);
  CHECK_OK(mesh_probes_locate(m, p, n, &err), &err);
  double wall = mesh_part_volume(m, mesh_find_part(m, "axle_box"));
  printf("ok   hotbox mesh wrote %s (%lld cells) and its probes; axle_box %.6g m^3\n", obj,
         (long long)mesh_num_cells(m), wall);
  mesh_destroy(&m);
  free(p);
  remove(obj);
  remove(csv);
  snprintf(cmd, sizeof cmd, "'%s' mesh --level huge > /dev/null 2>&1", hb);
  st = system(cmd);
  CHECK(WIFEXITED(st) && WEXITSTATUS(st) == 2, "hotbox mesh --level huge: status %d", st);
  snprintf(cmd, sizeof cmd,
           "'%s' mesh --set abb.bore_mm=wide --out %s 2>&1 | grep -q "
           "'abb.bore_mm: expected a number'",
           hb, obj);
  st = system(cmd);
  CHECK(WIFEXITED(st) && WEXITSTATUS(st) == 0, "hotbox mesh --set abb.bore_mm=wide: message");
  CHECK(access(obj, F_OK) != 0, "no output after an error");
  printf("ok   hotbox mesh: bad level -> status 2, bad value -> message, no output\n");
}

static void test_level(int level, int full) {
  hb_error err = {0};
  mesh *m = NULL;
  mesh_probe *p = NULL;
  int n = 0;
  double t0 = now();
  CHECK_OK(mesh_abb_generate(&P, level, &m, &p, &n, &err), &err);
  double t1 = now();
  CHECK_OK(mesh_check(m, &err), &err);
  printf("     level %s: %lld nodes, %lld cells, %d surfaces, generated in %.2f s\n",
         mesh_abb_level_name(level), (long long)mesh_num_nodes(m), (long long)mesh_num_cells(m),
         mesh_num_surfaces(m), t1 - t0);
  for (int part = 0; part < mesh_num_parts(m); part++) {
    double sj, ar;
    mesh_part_quality(m, part, &sj, &ar);
    char what[128];
    snprintf(what, sizeof what, "%s %s: min scaled Jacobian > 0 (aspect %.2f)",
             mesh_abb_level_name(level), mesh_part_name(m, part), ar);
    CHECK(sj > 0.3, "%s: %g", what, sj);
    printf("%s %-60s %.3f\n", sj > 0.3 ? "ok  " : "FAIL", what, sj);
  }
  static const char *const surfaces[] = {"raceway_inner_i",
                                         "raceway_inner_o",
                                         "raceway_outer_i",
                                         "raceway_outer_o",
                                         "roller_i",
                                         "roller_o",
                                         "roller_end_i",
                                         "roller_end_o",
                                         "rib_i",
                                         "rib_o",
                                         "seal_i",
                                         "seal_o",
                                         "axlebox_exterior",
                                         "axle_exposed",
                                         "axle_cut",
                                         "cavity_inner_ring_i",
                                         "cavity_inner_ring_o",
                                         "cavity_outer_ring",
                                         "cavity_rollers_i",
                                         "cavity_rollers_o",
                                         "cavity_cage_i",
                                         "cavity_cage_o",
                                         "cavity_seal_i",
                                         "cavity_seal_o",
                                         "cone_bore_i",
                                         "cone_bore_o",
                                         "axle_seat",
                                         "cup_outer",
                                         "box_bore",
                                         "cage_pocket_i",
                                         "cover_seat",
                                         "box_cover_seat"};
  for (size_t i = 0; i < sizeof surfaces / sizeof surfaces[0]; i++) {
    int s = mesh_find_surface(m, surfaces[i]);
    CHECK(s >= 0 && mesh_surface_area(m, s) > 0, "surface %s missing or empty", surfaces[i]);
  }
  /* interfaces of equal extent */
  CHECK_NEAR(mesh_surface_area(m, mesh_find_surface(m, "cup_outer")),
             mesh_surface_area(m, mesh_find_surface(m, "box_bore")), 1e-12, "cup_outer = box_bore");
  CHECK_NEAR(mesh_surface_area(m, mesh_find_surface(m, "cover_seat")),
             mesh_surface_area(m, mesh_find_surface(m, "box_cover_seat")), 1e-12,
             "cover_seat = box_cover_seat");
  test_volumes(m, level, level == MESH_ABB_MEDIUM);
  test_bands(m, level);
  test_contact(m, level);
  test_overlap(m);
  test_probes(m, p, n);
  if (full) test_locate_sample(m);
  if (full) test_roundtrip(m, level);
  free(p);
  mesh_destroy(&m);
}

int main(void) {
  hb_error err = {0};
  mesh_abb_params_default(&P);
  CHECK_OK(mesh_abb_geometry(&P, &G, &err), &err);
  test_params();
  test_geometry();
  test_cli();
  test_level(MESH_ABB_COARSE, 1);
  test_level(MESH_ABB_MEDIUM, getenv("HOTBOX_ABB_QUICK") == NULL);
  if (getenv("HOTBOX_ABB_QUICK") == NULL) test_level(MESH_ABB_FINE, 1);
  /* another bearing: the 130 x 240 unit of seed 004 Table 1 (17 rollers of 26.5 mm; pitch
   * diameter and contact angles chosen here so that it is on-apex) */
  static const char *const other[] = {"abb.rollers_per_row=17",
                                      "abb.roller_mean_diameter_mm=26.5",
                                      "abb.pitch_diameter_mm=185",
                                      "abb.contact_angle_inner_deg=7.61",
                                      "abb.contact_angle_outer_deg=10.14",
                                      "abb.outer_diameter_mm=240",
                                      "coarse.n_theta=68",
                                      "medium.n_theta=136",
                                      "fine.n_theta=204"};
  CHECK_OK(mesh_abb_params_load(NULL, 9, other, &P, &err), &err);
  CHECK_OK(mesh_abb_geometry(&P, &G, &err), &err);
  printf("     seed 004 bearing (Z = 17, D = 26.5 mm, OD 240 mm):\n");
  test_level(MESH_ABB_COARSE, 0);
  return test_summary();
}
