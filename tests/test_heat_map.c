/* heat/heat_map: friction power onto mesh surfaces. On a ring about the x axis (an annulus
 * rotated so that its axis is the mesh frame's axle axis): the FE integral of a mapped flux
 * equals the power set, uniform or by azimuth weights (1e-12 relative: c is fixed by the
 * load's own quadrature); uniform weights give a uniform flux (1e-12); a load zone puts the
 * weights' share of the power into the top half within 2 % (the smoothing between bin
 * centres moves a little across the boundary); the azimuth convention is the dynamics
 * module's (psi = 0 at the top, pi/2 towards +y); surface means of a field linear in z
 * over the full ring equal the constant term, and the mean radius of the outer surface is
 * r_out (the faceted corners lie on it), to 1e-12. */
#include <string.h>

#include "heat/heat.h"
#include "testutil.h"

/* Annulus about z, rotated to (x, y, z) <- (z, x, y): axis along x. */
static mesh *ring_about_x(hb_error *err) {
  mesh *a, *m;
  CHECK_OK(mesh_annulus(2, 72, 3, 0.08, 0.1, 0.03, &a, err), err);
  CHECK_OK(mesh_create(&m, err), err);
  const double *x = mesh_coords(a);
  for (hb_int i = 0; i < mesh_num_nodes(a); i++) {
    double y[3] = {x[3 * i + 2], x[3 * i], x[3 * i + 1]};
    hb_int id;
    CHECK_OK(mesh_add_node(m, y, &id, err), err);
  }
  int part;
  CHECK_OK(mesh_add_part(m, "ring", err), err);
  part = mesh_find_part(m, "ring");
  for (hb_int c = 0; c < mesh_num_cells(a); c++) {
    hb_int id;
    CHECK_OK(mesh_add_cell(m, part, mesh_cells(a) + 8 * c, &id, err), err);
  }
  for (int s = 0; s < mesh_num_surfaces(a); s++) {
    hb_int n;
    const hb_int *cells;
    const int *faces;
    mesh_surface_faces(a, s, &n, &cells, &faces);
    for (hb_int i = 0; i < n; i++)
      CHECK_OK(mesh_add_surface_face(m, mesh_surface_name(a, s), cells[i], faces[i], err), err);
  }
  mesh_destroy(&a);
  return m;
}

static double top_half_share(const mesh *m, const heat_map *hm, int surface) {
  double *q = calloc((size_t)mesh_num_cells(m), sizeof *q);
  hb_error err = {0};
  CHECK_OK(heat_map_cell_flux(hm, q, &err), &err);
  hb_int n;
  const hb_int *cells;
  const int *faces;
  mesh_surface_faces(m, surface, &n, &cells, &faces);
  double top = 0, all = 0;
  const double *x = mesh_coords(m);
  for (hb_int i = 0; i < n; i++) {
    const hb_int *cn = mesh_cells(m) + 8 * cells[i];
    double p[4][3], xc[3] = {0, 0, 0};
    for (int a = 0; a < 4; a++)
      for (int k = 0; k < 3; k++) {
        p[a][k] = x[3 * cn[MESH_HEX_FACE[faces[i]][a]] + k];
        xc[k] += 0.25 * p[a][k];
      }
    double d1[3], d2[3], c[3];
    for (int k = 0; k < 3; k++) d1[k] = p[2][k] - p[0][k], d2[k] = p[3][k] - p[1][k];
    c[0] = d1[1] * d2[2] - d1[2] * d2[1], c[1] = d1[2] * d2[0] - d1[0] * d2[2],
    c[2] = d1[0] * d2[1] - d1[1] * d2[0];
    double w = 0.5 * sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]) * q[cells[i]];
    all += w;
    if (xc[2] > 0) top += w;
  }
  free(q);
  return top / all;
}

/* Contact maps: a second ring outside the first (its own nodes), a field pair between the
 * rings' touching faces; the pair's total conductance equals the total set, uniform or by
 * load-zone weights, to 1e-12. */
/* The pair with weights w at total G carries what the sum over bins b of s_b G times the pair
 * of bin b alone at 1 W/K carries (heat_map_contact_bin_shares), to rounding, on a field that
 * varies round the ring and jumps across the pair; on a mesh whose faces do not align with the bins (n_az = 50) the
 * shares differ from w / sum w. */
static void bin_superposition(const mesh *m, hb_int n_first, fem_problem *p, heat_map *hm, int h,
                              const double *w, int n_az) {
  hb_error err = {0};
  hb_int nn = mesh_num_nodes(m);
  double *t = calloc((size_t)nn, sizeof *t), s[HB_AZIMUTH_BINS], e[HB_AZIMUTH_BINS], wsum = 0;
  for (hb_int i = 0; i < nn; i++) {
    const double *x = mesh_coords(m) + 3 * i;
    t[i] = 300 + 40 * (sqrt(x[1] * x[1] + x[2] * x[2]) - 0.1) / 0.02 + 5 * x[2] / 0.1 + 3 * x[1] / 0.1;
    t[i] += i >= n_first ? 20 : 0; /* the second ring warmer: heat crosses the pair */
  }
  CHECK_OK(heat_map_set_contact(hm, h, 80.0, w, &err), &err);
  double full = fem_pair_power(p, 0, t, NULL), sum = 0, off = 0;
  heat_map_contact_bin_shares(hm, h, w, s);
  for (int b = 0; b < HB_AZIMUTH_BINS; b++) wsum += w[b];
  for (int b = 0; b < HB_AZIMUTH_BINS; b++) {
    if (s[b] == 0) continue;
    for (int k = 0; k < HB_AZIMUTH_BINS; k++) e[k] = k == b;
    CHECK_OK(heat_map_set_contact(hm, h, 1.0, e, &err), &err);
    sum += s[b] * 80.0 * fem_pair_power(p, 0, t, NULL);
    off = fmax(off, fabs(s[b] - w[b] / wsum));
  }
  CHECK(fabs(full) > 10, "bins: the pair carries heat (%g W)", full);
  CHECK_NEAR(sum / full, 1, 1e-12, n_az == 50 ? "bins: sum of s_b G P_b / P(w), 50 faces round"
                                               : "bins: sum of s_b G P_b / P(w), 72 faces round");
  if (n_az == 50) CHECK(off > 1e-3, "bins: shares differ from w / sum w (%g)", off);
  free(t);
}

static void test_contact(int n_az) {
  hb_error err = {0};
  mesh *a, *b;
  CHECK_OK(mesh_annulus(2, n_az, 3, 0.08, 0.1, 0.03, &a, &err), &err);
  CHECK_OK(mesh_annulus(2, n_az, 3, 0.1, 0.12, 0.03, &b, &err), &err);
  mesh *m;
  CHECK_OK(mesh_create(&m, &err), &err);
  const mesh *src[2] = {a, b};
  const char *part[2] = {"ring", "ring2"}, *suffix[2] = {"", "2"};
  for (int r = 0; r < 2; r++) {
    hb_int base = mesh_num_nodes(m);
    const double *x = mesh_coords(src[r]);
    for (hb_int i = 0; i < mesh_num_nodes(src[r]); i++) {
      double y[3] = {x[3 * i + 2], x[3 * i], x[3 * i + 1]};
      CHECK_OK(mesh_add_node(m, y, NULL, &err), &err);
    }
    CHECK_OK(mesh_add_part(m, part[r], &err), &err);
    int pid = mesh_find_part(m, part[r]);
    for (hb_int c = 0; c < mesh_num_cells(src[r]); c++) {
      hb_int n[8];
      for (int k = 0; k < 8; k++) n[k] = base + mesh_cells(src[r])[8 * c + k];
      CHECK_OK(mesh_add_cell(m, pid, n, NULL, &err), &err);
    }
    for (int s = 0; s < mesh_num_surfaces(src[r]); s++) {
      hb_int n;
      const hb_int *cells;
      const int *faces;
      char name[64];
      snprintf(name, sizeof name, "%s%s", mesh_surface_name(src[r], s), suffix[r]);
      mesh_surface_faces(src[r], s, &n, &cells, &faces);
      hb_int c0 = mesh_num_cells(m) - mesh_num_cells(src[r]);
      for (hb_int i = 0; i < n; i++)
        CHECK_OK(mesh_add_surface_face(m, name, c0 + cells[i], faces[i], &err), &err);
    }
  }
  fem_problem *p;
  CHECK_OK(fem_problem_create(m, &p, &err), &err);
  fem_pair_opts o = {.field = 1, .g_max_m = 1e-4};
  CHECK_OK(fem_add_pair(p, mesh_find_surface(m, "outer"), mesh_find_surface(m, "inner2"), &o,
                        &err),
           &err);
  heat_map *hm;
  CHECK_OK(heat_map_create(p, m, &hm, &err), &err);
  int h;
  CHECK_OK(heat_map_add_contact(hm, 0, &h, &err), &err);
  fem_pair_stats st;
  CHECK_OK(heat_map_set_contact(hm, h, 50.0, NULL, &err), &err);
  CHECK_OK(fem_get_pair_stats(p, 0, &st, &err), &err);
  CHECK_NEAR(st.conductance_w_k / 50.0, 1, 1e-12, "contact map, uniform: total conductance");
  double w[HB_AZIMUTH_BINS];
  for (int b = 0; b < HB_AZIMUTH_BINS; b++)
    w[b] = fmax(cos((b + 0.5) * 2 * HB_PI / HB_AZIMUTH_BINS), 0) * 3; /* top only */
  CHECK_OK(heat_map_set_contact(hm, h, 80.0, w, &err), &err);
  CHECK_OK(fem_get_pair_stats(p, 0, &st, &err), &err);
  CHECK_NEAR(st.conductance_w_k / 80.0, 1, 1e-12, "contact map, load zone: total conductance");
  bin_superposition(m, mesh_num_nodes(a), p, hm, h, w, n_az);
  CHECK_OK(heat_map_set_contact(hm, h, 0.0, w, &err), &err);
  CHECK_OK(fem_get_pair_stats(p, 0, &st, &err), &err);
  CHECK_NEAR(st.conductance_w_k, 0, 0, "contact map: zero");
  CHECK(heat_map_set_contact(hm, h, -1, NULL, &err) < 0, "negative conductance is an error");
  CHECK(heat_map_add_contact(hm, 5, &h, &err) < 0 && strstr(err.msg, "field"),
        "not a field pair: %s", err.msg);
  heat_map_destroy(&hm);
  fem_problem_destroy(&p);
  mesh_destroy(&m), mesh_destroy(&a), mesh_destroy(&b);
}

/* The outer surface in 4 azimuth sectors x 3 axial bands (heat_map_surface_zones): the zones'
 * areas add up to the surface's; each zone's weights sum to 1; on T = 310 + 50 z the top and
 * bottom sectors' means lie symmetrically about 310 (the ring is symmetric in z), the top
 * above; the area-weighted mean of the zone means is the surface mean. */
static void zones_check(const heat_map *hm, const mesh *m, int so, const double *t, double area) {
  enum { NAZ = 4, NAX = 3, NZ = NAZ * NAX };
  hb_int nn = mesh_num_nodes(m);
  double *w[NZ], a[NZ], total = 0, mean[NZ], wmean = 0;
  for (int z = 0; z < NZ; z++) w[z] = calloc((size_t)nn, sizeof **w);
  CHECK(heat_map_surface_zones(hm, so, NAZ, NAX, w, a) == 0, "zones of the outer surface");
  for (int z = 0; z < NZ; z++) {
    double ws = 0, tm = 0;
    for (hb_int i = 0; i < nn; i++) ws += w[z][i], tm += w[z][i] * t[i];
    if (a[z] > 0) CHECK_NEAR(ws, 1, 1e-12, "a zone's weights sum to 1");
    total += a[z], mean[z] = tm, wmean += a[z] * tm;
  }
  CHECK_NEAR(total / area, 1, 1e-12, "zones: areas add up to the surface's");
  CHECK_NEAR(wmean / total, 310, 1e-9, "zones: area-weighted mean of the zone means");
  CHECK_NEAR(mean[0] - 310, 310 - mean[(NAZ - 1) * NAX], 1e-9, "top and bottom sector symmetric");
  CHECK(mean[0] > 310, "the top sector is the warm one on 310 + 50 z (%g)", mean[0]);
  for (int z = 0; z < NZ; z++) free(w[z]);
}

int main(void) {
  hb_error err = {0};
  double up[3] = {0, 0, 1}, side[3] = {0, 1, 0}, down[3] = {0, 0, -1};
  CHECK_NEAR(heat_map_azimuth(up), 0, 1e-15, "azimuth of +z (top)");
  CHECK_NEAR(heat_map_azimuth(side), HB_PI / 2, 1e-15, "azimuth of +y");
  CHECK_NEAR(heat_map_azimuth(down), HB_PI, 1e-15, "azimuth of -z (bottom)");

  mesh *m = ring_about_x(&err);
  fem_problem *p;
  CHECK_OK(fem_problem_create(m, &p, &err), &err);
  heat_map *hm;
  CHECK_OK(heat_map_create(p, m, &hm, &err), &err);
  int h;
  CHECK_OK(heat_map_add_flux(hm, "inner", &h, &err), &err);
  int s = mesh_find_surface(m, "inner"), so = mesh_find_surface(m, "outer");
  double *t = calloc((size_t)mesh_num_nodes(m) + 64, sizeof *t);
  for (hb_int i = 0; i < mesh_num_nodes(m); i++) t[i] = 300;

  CHECK_OK(heat_map_set_flux(hm, h, 125.0, NULL, &err), &err);
  double pw = fem_load_power(p, fem_num_loads(p) - 1, t, NULL, NULL);
  CHECK_NEAR(pw / 125.0, 1, 1e-12, "uniform: FE power / power set");
  double *q = calloc((size_t)mesh_num_cells(m), sizeof *q), qmin = 1e300, qmax = 0;
  CHECK_OK(heat_map_cell_flux(hm, q, &err), &err);
  for (hb_int c = 0; c < mesh_num_cells(m); c++)
    if (q[c] > 0) qmin = fmin(qmin, q[c]), qmax = fmax(qmax, q[c]);
  CHECK_NEAR(qmax / qmin, 1, 1e-12, "uniform: flux max / min");

  double w[HB_AZIMUTH_BINS], wtop = 0, wsum = 0;
  for (int b = 0; b < HB_AZIMUTH_BINS; b++) {
    double psi = (b + 0.5) * 2 * HB_PI / HB_AZIMUTH_BINS;
    w[b] = 0.1 + fmax(cos(psi), 0) * 2; /* a load zone at the top on a floor */
    wsum += w[b];
    if (cos(psi) > 0) wtop += w[b];
  }
  CHECK_OK(heat_map_set_flux(hm, h, 300.0, w, &err), &err);
  pw = fem_load_power(p, fem_num_loads(p) - 1, t, NULL, NULL);
  CHECK_NEAR(pw / 300.0, 1, 1e-12, "load zone: FE power / power set");
  CHECK_NEAR(heat_map_flux_power(hm, h), 300.0, 0, "power reported");
  CHECK_NEAR(top_half_share(m, hm, s), wtop / wsum, 0.02, "load zone: top-half share");
  CHECK_OK(heat_map_set_flux(hm, h, 0.0, w, &err), &err);
  CHECK_NEAR(fem_load_power(p, fem_num_loads(p) - 1, t, NULL, NULL), 0, 0, "zero power");
  CHECK(heat_map_set_flux(hm, h, NAN, NULL, &err) < 0, "NaN power is an error");
  CHECK(heat_map_set_flux(hm, 7, 1, NULL, &err) < 0, "bad handle is an error");
  CHECK(heat_map_add_flux(hm, "nowhere", &h, &err) < 0 && strstr(err.msg, "nowhere"),
        "unknown surface named: %s", err.msg);

  const double *x = mesh_coords(m);
  for (hb_int i = 0; i < mesh_num_nodes(m); i++) t[i] = 310 + 50 * x[3 * i + 2];
  double area;
  CHECK_NEAR(heat_map_surface_mean(hm, so, t, &area), 310, 1e-12, "mean of 310 + 50 z");
  CHECK_NEAR(heat_map_surface_mean_radius(hm, so), 0.1, 1e-12, "mean radius of outer");
  zones_check(hm, m, so, t, area);
  free(q), free(t);
  heat_map_destroy(&hm);
  fem_problem_destroy(&p);
  mesh_destroy(&m);
  test_contact(72);
  test_contact(50);
  return test_summary();
}
