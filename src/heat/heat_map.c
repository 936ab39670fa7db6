/* heat_map — friction power onto mesh surfaces (heat.h, "mapping").
 *
 * A distributed flux on surface S is q(x) = c f(psi(x)), psi the azimuth about the axle
 * axis (mesh frame: x axle, z up; psi = atan2(y, z), 0 at the top, as the dynamics module's
 * roller azimuths). f is the periodic piecewise-linear interpolation, between bin centres,
 * of the bin densities d_b = w_b / A_b (the bin's share of the power over the bin's area of
 * S, faces binned by their centroid), so the flux follows the time-averaged roller load
 * without steps at the bin edges. c is fixed by the load's own quadrature: the FE core
 * integrates q with its face Gauss rule, and c = P / (that integral of f), measured with
 * fem_load_power, so the power that enters is P to rounding whatever the faceting. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "heat/heat.h"

#define NB HB_AZIMUTH_BINS

typedef struct map_flux {
  int surface, load;    /* mesh surface, fem load index */
  double area_bin[NB];  /* area of the faces whose centroid is in bin b */
  double density[NB];   /* f at bin centres, before scaling */
  double scale;         /* c */
  double power_w;       /* P as set */
} map_flux;

/* A field pair's conductance h(x) = scale f(psi(x)), f interpolated between bin centres. */
typedef struct map_contact {
  int pair;
  double density[NB];
  double scale;
  double total_w_k;
  double bin_integral[NB]; /* of each bin's hat function over the pair (m^2) */
} map_contact;

struct heat_map {
  fem_problem *p;
  const mesh *m;
  map_flux **flux; /* each allocated on its own: the FE problem keeps the pointer as ctx */
  hb_int n, cap;
  map_contact *contact;
  hb_int n_contact, cap_contact;
  double *t_dummy; /* temperatures for fem_load_power of T-independent loads */
};

double heat_map_azimuth(const double x[3]) {
  double psi = atan2(x[1], x[2]);
  return psi < 0 ? psi + 2 * HB_PI : psi;
}

static int bin_of(double psi) {
  int b = (int)floor(psi / (2 * HB_PI / NB));
  return b < 0 ? 0 : (b >= NB ? NB - 1 : b);
}

/* f(psi) = linear between bin centres psi_b = (b + 1/2) 2 pi / NB, periodic. */
static double density_at(const double density[NB], double psi) {
  double u = psi / (2 * HB_PI / NB) - 0.5;
  int b0 = (int)floor(u);
  double t = u - b0;
  int i0 = (b0 % NB + NB) % NB, i1 = (i0 + 1) % NB;
  return (1 - t) * density[i0] + t * density[i1];
}

static double flux_fn(const double x[3], void *ctx) {
  const map_flux *f = ctx;
  return f->scale * density_at(f->density, heat_map_azimuth(x));
}

static double contact_fn(const double x[3], void *ctx) {
  const map_contact *c = ctx;
  return c->scale * density_at(c->density, heat_map_azimuth(x));
}

/* Area of a (near-planar) quadrilateral face: half the cross product of its diagonals. */
static double quad_area(const double p[4][3]) {
  double a[3], b[3], c[3];
  for (int i = 0; i < 3; i++) a[i] = p[2][i] - p[0][i], b[i] = p[3][i] - p[1][i];
  c[0] = a[1] * b[2] - a[2] * b[1], c[1] = a[2] * b[0] - a[0] * b[2],
  c[2] = a[0] * b[1] - a[1] * b[0];
  return 0.5 * sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
}

/* Corners, node ids and area of face i of a surface listing. */
static double face_geom(const mesh *m, const hb_int *cells, const int *faces, hb_int i,
                        double p[4][3], hb_int node[4]) {
  const double *x = mesh_coords(m);
  const hb_int *cn = mesh_cells(m);
  for (int a = 0; a < 4; a++) {
    node[a] = cn[8 * cells[i] + MESH_HEX_FACE[faces[i]][a]];
    for (int k = 0; k < 3; k++) p[a][k] = x[3 * node[a] + k];
  }
  return quad_area(p);
}

static void face_centre(const double p[4][3], double xc[3]) {
  for (int k = 0; k < 3; k++) xc[k] = 0.25 * (p[0][k] + p[1][k] + p[2][k] + p[3][k]);
}

static void bin_areas(const mesh *m, int s, double area[NB]) {
  hb_int n, node[4];
  const hb_int *cells;
  const int *faces;
  memset(area, 0, NB * sizeof *area);
  mesh_surface_faces(m, s, &n, &cells, &faces);
  for (hb_int i = 0; i < n; i++) {
    double p[4][3], xc[3], a = face_geom(m, cells, faces, i, p, node);
    face_centre(p, xc);
    area[bin_of(heat_map_azimuth(xc))] += a;
  }
}

int heat_map_create(fem_problem *p, const mesh *m, heat_map **out, hb_error *err) {
  *out = NULL;
  heat_map *hm = hb_calloc(1, sizeof *hm, err);
  if (!hm) return HB_ERR_MEM;
  hm->p = p, hm->m = m;
  /* room for lumped nodes appended after the mesh nodes */
  hb_int n = mesh_num_nodes(m) + 64;
  hm->t_dummy = hb_calloc((size_t)n, sizeof(double), err);
  if (!hm->t_dummy) {
    heat_map_destroy(&hm);
    return HB_ERR_MEM;
  }
  for (hb_int i = 0; i < n; i++) hm->t_dummy[i] = 300;
  *out = hm;
  return HB_OK;
}

void heat_map_destroy(heat_map **hm) {
  if (!hm || !*hm) return;
  for (hb_int i = 0; i < (*hm)->n; i++) free((*hm)->flux[i]);
  free((*hm)->flux);
  free((*hm)->contact);
  free((*hm)->t_dummy);
  free(*hm);
  *hm = NULL;
}

int heat_map_add_flux(heat_map *hm, const char *surface, int *handle, hb_error *err) {
  int s = mesh_find_surface(hm->m, surface);
  if (s < 0) return hb_fail(err, HB_ERR_VALUE, "heat map: the mesh has no surface '%s'", surface);
  HB_CALL(hb_grow((void **)&hm->flux, &hm->cap, hm->n + 1, sizeof *hm->flux, err));
  map_flux *f = hb_calloc(1, sizeof *f, err);
  if (!f) return HB_ERR_MEM;
  f->surface = s;
  bin_areas(hm->m, s, f->area_bin);
  int rc = fem_add_flux(hm->p, s, 0, flux_fn, f, err);
  if (rc < 0) {
    free(f);
    return rc;
  }
  f->load = fem_num_loads(hm->p) - 1;
  hm->flux[hm->n] = f;
  *handle = (int)hm->n++;
  return HB_OK;
}

int heat_map_set_flux(heat_map *hm, int handle, double power_w, const double *weights,
                      hb_error *err) {
  if (handle < 0 || handle >= hm->n)
    return hb_fail(err, HB_ERR_VALUE, "heat map: bad flux handle %d", handle);
  if (!isfinite(power_w))
    return hb_fail(err, HB_ERR_VALUE, "heat map: power %g W is not finite", power_w);
  map_flux *f = hm->flux[handle];
  double wsum = 0;
  for (int b = 0; weights && b < NB; b++)
    if (f->area_bin[b] > 0) wsum += weights[b];
  if (weights && !(wsum > 0)) weights = NULL; /* no load anywhere on S: uniform */
  /* the weights are densities: a 10-degree sector of a surface of revolution has the same
   * area in every bin, so power per bin and density agree; dividing by the area of the faces
   * whose centroid falls in the bin (lumpy where the faces do not align with the bins) made
   * an even weight a density alternating bin to bin (results/validation/rom.md §2e) */
  for (int b = 0; b < NB; b++) f->density[b] = weights ? weights[b] : 1;
  f->scale = 1;
  f->power_w = power_w;
  if (power_w == 0) {
    f->scale = 0;
    return HB_OK;
  }
  double unit = fem_load_power(hm->p, f->load, hm->t_dummy, NULL, NULL);
  if (!(unit > 0))
    return hb_fail(err, HB_ERR_VALUE, "heat map: surface '%s' takes no distributed flux",
                   mesh_surface_name(hm->m, f->surface));
  f->scale = power_w / unit;
  return HB_OK;
}

int heat_map_add_contact(heat_map *hm, int pair, int *handle, hb_error *err) {
  if (isnan(fem_pair_field_integral(hm->p, pair, NULL, NULL)))
    return hb_fail(err, HB_ERR_VALUE, "heat map: pair %d is not a field (contact) pair", pair);
  HB_CALL(hb_grow((void **)&hm->contact, &hm->cap_contact, hm->n_contact + 1,
                  sizeof *hm->contact, err));
  map_contact *c = &hm->contact[hm->n_contact];
  memset(c, 0, sizeof *c);
  c->pair = pair;
  for (int b = 0; b < NB; b++) {
    map_contact hat = {.pair = pair, .scale = 1};
    hat.density[b] = 1;
    c->bin_integral[b] = fem_pair_field_integral(hm->p, pair, contact_fn, &hat);
  }
  *handle = (int)hm->n_contact++;
  return HB_OK;
}

int heat_map_set_contact(heat_map *hm, int handle, double total_w_k, const double *weights,
                         hb_error *err) {
  if (handle < 0 || handle >= hm->n_contact)
    return hb_fail(err, HB_ERR_VALUE, "heat map: bad contact handle %d", handle);
  if (!(isfinite(total_w_k) && total_w_k >= 0))
    return hb_fail(err, HB_ERR_VALUE, "heat map: contact conductance %g W/K must be >= 0",
                   total_w_k);
  map_contact *c = &hm->contact[handle];
  double wsum = 0;
  for (int b = 0; weights && b < NB; b++) {
    if (!(isfinite(weights[b]) && weights[b] >= 0))
      return hb_fail(err, HB_ERR_VALUE, "heat map: contact weight %g in bin %d", weights[b], b);
    wsum += weights[b];
  }
  for (int b = 0; b < NB; b++) c->density[b] = weights && wsum > 0 ? weights[b] : 1.0;
  c->scale = 1;
  double unit = fem_pair_field_integral(hm->p, c->pair, contact_fn, c);
  c->scale = unit > 0 ? total_w_k / unit : 0;
  c->total_w_k = total_w_k;
  return fem_pair_set_h(hm->p, c->pair, contact_fn, c, err);
}

void heat_map_contact_bin_shares(const heat_map *hm, int handle, const double *weights,
                                 double *shares) {
  const map_contact *c = &hm->contact[handle];
  double wsum = 0, total = 0;
  for (int b = 0; weights && b < NB; b++) wsum += weights[b];
  for (int b = 0; b < NB; b++)
    total += shares[b] = (weights && wsum > 0 ? weights[b] : 1.0) * c->bin_integral[b];
  for (int b = 0; b < NB; b++) shares[b] = total > 0 ? shares[b] / total : 1.0 / NB;
}

double heat_map_flux_power(const heat_map *hm, int handle) {
  return handle >= 0 && handle < hm->n ? hm->flux[handle]->power_w : NAN;
}

/* Face corners and area of face i of surface s. */
/* Area-weighted mean over the faces of a surface (half: -1 all, 1 centroid z > 0, 0 z <= 0)
 * of the corner mean of field, or of the distance from the x axis when field is NULL. */
static double surface_average(const heat_map *hm, int surface, const double *field, int half,
                              double *area_m2) {
  hb_int n, node[4];
  const hb_int *cells;
  const int *faces;
  double sum = 0, area = 0, p[4][3], xc[3];
  mesh_surface_faces(hm->m, surface, &n, &cells, &faces);
  for (hb_int i = 0; i < n; i++) {
    double a = face_geom(hm->m, cells, faces, i, p, node), v = 0;
    face_centre(p, xc);
    if (half >= 0 && (xc[2] > 0) != (half != 0)) continue;
    for (int k = 0; k < 4; k++)
      v += 0.25 * (field ? field[node[k]] : sqrt(p[k][1] * p[k][1] + p[k][2] * p[k][2]));
    sum += a * v, area += a;
  }
  if (area_m2) *area_m2 = area;
  return area > 0 ? sum / area : NAN;
}

double heat_map_surface_mean(const heat_map *hm, int surface, const double *field,
                             double *area_m2) {
  return surface_average(hm, surface, field, -1, area_m2);
}

double heat_map_surface_mean_half(const heat_map *hm, int surface, const double *field,
                                  int upper) {
  return surface_average(hm, surface, field, upper != 0, NULL);
}

int heat_map_surface_weights(const heat_map *hm, int surface, int half, double scale, double *w) {
  hb_int n, node[4];
  const hb_int *cells;
  const int *faces;
  double area, p[4][3], xc[3];
  surface_average(hm, surface, NULL, half, &area);
  if (!(area > 0)) return -1;
  mesh_surface_faces(hm->m, surface, &n, &cells, &faces);
  for (hb_int i = 0; i < n; i++) {
    double a = face_geom(hm->m, cells, faces, i, p, node);
    face_centre(p, xc);
    if (half >= 0 && (xc[2] > 0) != (half != 0)) continue;
    for (int k = 0; k < 4; k++) w[node[k]] += scale * 0.25 * a / area;
  }
  return 0;
}

int heat_map_surface_zones(const heat_map *hm, int surface, int n_az, int n_ax, double **w,
                           double *area_m2) {
  hb_int n, node[4];
  const hb_int *cells;
  const int *faces;
  double p[4][3], xc[3], x0 = INFINITY, x1 = -INFINITY;
  int nz = n_az * n_ax;
  mesh_surface_faces(hm->m, surface, &n, &cells, &faces);
  for (hb_int i = 0; i < n; i++) {
    face_geom(hm->m, cells, faces, i, p, node);
    face_centre(p, xc);
    x0 = fmin(x0, xc[0]), x1 = fmax(x1, xc[0]);
  }
  for (int z = 0; z < nz; z++) area_m2[z] = 0;
  if (n == 0) return -1;
  for (int pass = 0; pass < (w ? 2 : 1); pass++)
    for (hb_int i = 0; i < n; i++) {
      double a = face_geom(hm->m, cells, faces, i, p, node);
      face_centre(p, xc);
      double psi = heat_map_azimuth(xc); /* 0..2 pi from the top: folded to 0..pi */
      int ia = (int)((psi > HB_PI ? 2 * HB_PI - psi : psi) / HB_PI * n_az);
      int ix = x1 > x0 ? (int)((xc[0] - x0) / (x1 - x0) * n_ax) : 0;
      int z = (ia < n_az ? ia : n_az - 1) * n_ax + (ix < n_ax ? ix : n_ax - 1);
      if (pass == 0) area_m2[z] += a;
      else
        for (int k = 0; k < 4; k++) w[z][node[k]] += 0.25 * a / area_m2[z];
    }
  return 0;
}

double heat_map_surface_mean_radius(const heat_map *hm, int surface) {
  return surface_average(hm, surface, NULL, -1, NULL);
}

int heat_map_cell_flux(const heat_map *hm, double *flux_w_m2, hb_error *err) {
  hb_int nc = mesh_num_cells(hm->m);
  double *area = hb_calloc((size_t)nc, sizeof(double), err);
  if (!area) return HB_ERR_MEM;
  memset(flux_w_m2, 0, (size_t)nc * sizeof *flux_w_m2);
  for (hb_int f = 0; f < hm->n; f++) {
    const map_flux *mf = hm->flux[f];
    hb_int n, node[4];
    const hb_int *cells;
    const int *faces;
    double p[4][3];
    mesh_surface_faces(hm->m, mf->surface, &n, &cells, &faces);
    for (hb_int i = 0; i < n; i++) {
      double a = face_geom(hm->m, cells, faces, i, p, node), xc[3];
      face_centre(p, xc);
      flux_w_m2[cells[i]] += a * flux_fn(xc, (void *)mf);
      area[cells[i]] += a;
    }
  }
  for (hb_int c = 0; c < nc; c++)
    if (area[c] > 0) flux_w_m2[c] /= area[c];
  free(area);
  return HB_OK;
}
