/* mesh/abb — parameters, derived geometry and observation nodes of the axle-box bearing
 * generator (mesh.h, "ABB generator"; the meshing itself is in abb_build.c).
 *
 * Geometry of the inside row in its meridian plane (x, r); the outside row is the mirror.
 *   alpha_m = (alpha_i + alpha_o)/2                 roller axis tilt (seed 003 §4.1: small
 *                                                   ends face the centre plane)
 *   tan beta = rho_m sin(alpha_m) / r_m             on-apex condition: the roller cone's apex
 *                                                   lies on the axle axis, where the raceway
 *                                                   cones (alpha_m -+ beta) have theirs
 *   P(t, a) = (xc, r_m) + t d + a n,  d = (-cos alpha_m, sin alpha_m), n = (sin, cos)
 *   rho(t) = rho_m + t tan beta                     roller radius at station t
 * Two cones with a common apex whose axes and a common generator lie in one plane have the
 * same tangent plane along that generator, and a direction within beta of the roller axis
 * makes an angle >= alpha_m - beta = alpha_i with the axle axis (and <= alpha_o): the roller
 * touches the raceway cones exactly along the lines a = -+rho(t) and lies strictly between
 * them elsewhere.
 *
 * Clearances (rib faces, cage side rings, cage bars) are solved for the *minimum* distance
 * to the roller solid over the revolved face, not the distance in the meridian: a flat
 * roller end against a revolved face that is normal to the roller axis in the meridian
 * comes closer off the meridian (by about y^2/(2r) sin(alpha_m), ~0.1 mm here).
 * Sources: docs/references.md. */
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include "mesh/abb_impl.h"

#define MM 1e-3
#define DEG (HB_PI / 180)

/* ---- parameters ---------------------------------------------------------------------- */

void mesh_abb_params_default(mesh_abb_params *p) {
  memset(p, 0, sizeof *p);
  p->roller_mean_diameter_m = 23 * MM;
  p->roller_length_m = 45 * MM;
  p->pitch_diameter_m = 180.5 * MM;
  p->alpha_inner_rad = 7.75 * DEG;
  p->alpha_outer_rad = 10 * DEG;
  p->rollers_per_row = 21;
  p->bore_m = 130 * MM;
  p->outer_diameter_m = 230 * MM;
  p->width_m = 160 * MM;
  p->row_spacing_m = 80 * MM;
  p->rib_large_height_m = 6 * MM;
  p->rib_small_height_m = 4 * MM;
  p->rib_gap_m = 0.2 * MM;
  p->cage_inner_offset_m = 7 * MM;
  p->cage_outer_offset_m = 9.5 * MM;
  p->cage_clearance_m = 0.5 * MM;
  p->cage_ring_small_m = 4 * MM;
  p->cage_ring_large_m = 4 * MM;
  p->seal_width_m = 8 * MM;
  p->seal_gap_m = 0.3 * MM;
  p->axle_bore_m = 60 * MM;
  p->axle_extension_m = 200 * MM;
  p->box_wall_m = 25 * MM;
  p->box_seat_height_m = 160 * MM;
  p->box_seat_width_m = 120 * MM;
  p->box_recess_inboard_m = 15 * MM;
  p->box_recess_outboard_m = 25 * MM;
  p->box_back_wall_m = 15 * MM;
  p->labyrinth_gap_m = 1 * MM;
  p->cover_thickness_m = 12 * MM;
  p->cover_seat_m = 15 * MM;
  p->probe_depth_m = 0.3 * MM;
  p->level[MESH_ABB_COARSE] = (mesh_abb_level){84, 6.5 * MM, 16 * MM, 5, 2, 6, 4, 2};
  p->level[MESH_ABB_MEDIUM] = (mesh_abb_level){168, 4.5 * MM, 10 * MM, 7, 3, 10, 6, 2};
  p->level[MESH_ABB_FINE] = (mesh_abb_level){252, 2.8 * MM, 6 * MM, 10, 4, 16, 8, 3};
}

static const char *const LEVEL_NAMES[MESH_ABB_NUM_LEVELS] = {"coarse", "medium", "fine"};

const char *mesh_abb_level_name(int level) {
  return level >= 0 && level < MESH_ABB_NUM_LEVELS ? LEVEL_NAMES[level] : "?";
}

int mesh_abb_level_parse(const char *name, int *level, hb_error *err) {
  if (!name) {
    *level = MESH_ABB_MEDIUM;
    return HB_OK;
  }
  for (int i = 0; i < MESH_ABB_NUM_LEVELS; i++)
    if (!strcmp(name, LEVEL_NAMES[i])) {
      *level = i;
      return HB_OK;
    }
  return hb_fail(err, HB_ERR_VALUE, "level '%s': expected coarse, medium or fine", name);
}

/* One [abb] key: value in the file's unit times scale lands at offset (a double). */
typedef struct key_def {
  const char *key;
  size_t offset;
  double scale, lo, hi; /* lo, hi in the file's unit */
} key_def;

#define K(name, field, scale, lo, hi) \
  { name, offsetof(mesh_abb_params, field), scale, lo, hi }
static const key_def ABB_KEYS[] = {
    K("roller_mean_diameter_mm", roller_mean_diameter_m, MM, 1, 500),
    K("roller_length_mm", roller_length_m, MM, 1, 1000),
    K("pitch_diameter_mm", pitch_diameter_m, MM, 10, 5000),
    K("contact_angle_inner_deg", alpha_inner_rad, DEG, 0.5, 45),
    K("contact_angle_outer_deg", alpha_outer_rad, DEG, 0.5, 45),
    K("bore_mm", bore_m, MM, 5, 5000),
    K("outer_diameter_mm", outer_diameter_m, MM, 10, 5000),
    K("width_mm", width_m, MM, 5, 5000),
    K("row_spacing_mm", row_spacing_m, MM, 1, 5000),
    K("rib_large_height_mm", rib_large_height_m, MM, 0.1, 100),
    K("rib_small_height_mm", rib_small_height_m, MM, 0.1, 100),
    K("rib_gap_mm", rib_gap_m, MM, 0.01, 10),
    K("cage_inner_offset_mm", cage_inner_offset_m, MM, 0, 100),
    K("cage_outer_offset_mm", cage_outer_offset_m, MM, 0.1, 100),
    K("cage_clearance_mm", cage_clearance_m, MM, 0.01, 10),
    K("cage_ring_small_mm", cage_ring_small_m, MM, 0.2, 100),
    K("cage_ring_large_mm", cage_ring_large_m, MM, 0.2, 100),
    K("seal_width_mm", seal_width_m, MM, 0.5, 100),
    K("seal_gap_mm", seal_gap_m, MM, 0.01, 10),
    K("axle_bore_mm", axle_bore_m, MM, 1, 5000),
    K("axle_extension_mm", axle_extension_m, MM, 1, 10000),
    K("box_wall_mm", box_wall_m, MM, 1, 1000),
    K("box_seat_height_mm", box_seat_height_m, MM, 1, 5000),
    K("box_seat_width_mm", box_seat_width_m, MM, 1, 5000),
    K("box_recess_inboard_mm", box_recess_inboard_m, MM, 0.5, 1000),
    K("box_recess_outboard_mm", box_recess_outboard_m, MM, 0.5, 1000),
    K("box_back_wall_mm", box_back_wall_m, MM, 0.5, 1000),
    K("labyrinth_gap_mm", labyrinth_gap_m, MM, 0.05, 100),
    K("cover_thickness_mm", cover_thickness_m, MM, 0.5, 1000),
    K("cover_seat_mm", cover_seat_m, MM, 0.5, 1000),
    K("probe_depth_mm", probe_depth_m, MM, 0.01, 5),
};
#undef K

static int load_level(hb_cfg *c, const char *sec, mesh_abb_level *lv, hb_error *err) {
  long v;
  double h;
  HB_CALL(hb_cfg_int(c, sec, "n_theta", 0, lv->n_theta, 8, 4096, &v, err));
  lv->n_theta = (int)v;
  if (hb_cfg_get(c, sec, "h_bearing_mm")) {
    HB_CALL(hb_cfg_double(c, sec, "h_bearing_mm", 1, 0, 0.1, 100, &h, err));
    lv->h_bearing_m = h * MM;
  }
  if (hb_cfg_get(c, sec, "h_outer_mm")) {
    HB_CALL(hb_cfg_double(c, sec, "h_outer_mm", 1, 0, 0.1, 500, &h, err));
    lv->h_outer_m = h * MM;
  }
  HB_CALL(hb_cfg_int(c, sec, "roller_core", 0, lv->roller_core, 2, 64, &v, err));
  lv->roller_core = (int)v;
  HB_CALL(hb_cfg_int(c, sec, "roller_rings", 0, lv->roller_rings, 1, 64, &v, err));
  lv->roller_rings = (int)v;
  HB_CALL(hb_cfg_int(c, sec, "roller_axial", 0, lv->roller_axial, 1, 512, &v, err));
  lv->roller_axial = (int)v;
  HB_CALL(hb_cfg_int(c, sec, "cage_pocket", 0, lv->cage_pocket, 1, 64, &v, err));
  lv->cage_pocket = (int)v;
  HB_CALL(hb_cfg_int(c, sec, "cage_bar", 0, lv->cage_bar, 1, 64, &v, err));
  lv->cage_bar = (int)v;
  if (lv->n_theta % 4) {
    char where[1200];
    hb_cfg_origin(c, sec, "n_theta", where, sizeof where);
    return hb_fail(err, HB_ERR_VALUE,
                   "%s = %d: expected a multiple of 4 (the end cover's "
                   "O-grid matches the housing node for node)",
                   where, lv->n_theta);
  }
  return HB_OK;
}

/* Where a key's value came from, for messages about inconsistent dimensions. */
static void key_origin(hb_cfg *c, const char *sec, const char *key, char *buf, size_t n) {
  if (c && hb_cfg_get(c, sec, key))
    hb_cfg_origin(c, sec, key, buf, n);
  else if (c)
    snprintf(buf, n, "%s: [%s] %s (default)", hb_cfg_name(c), sec, key);
  else
    snprintf(buf, n, "[%s] %s", sec, key);
}

static int derive(const mesh_abb_params *p, hb_cfg *c, mesh_abb_geom *g, hb_error *err);

int mesh_abb_params_load(const char *path, int nset, const char *const *sets, mesh_abb_params *p,
                         hb_error *err) {
  mesh_abb_params_default(p);
  hb_cfg *c = NULL;
  int rc = path ? hb_cfg_load(path, &c, err) : hb_cfg_load_string("", "built-in defaults", &c, err);
  if (rc < 0) return rc;
  for (int i = 0; i < nset; i++) HB_TRY(hb_cfg_set(c, sets[i], err));
  for (size_t i = 0; i < sizeof ABB_KEYS / sizeof ABB_KEYS[0]; i++) {
    const key_def *k = &ABB_KEYS[i];
    double *field = (double *)((char *)p + k->offset), v;
    if (!hb_cfg_get(c, "abb", k->key)) continue; /* keep the default bit for bit */
    HB_TRY(hb_cfg_double(c, "abb", k->key, 1, 0, k->lo, k->hi, &v, err));
    *field = v * k->scale;
  }
  long z;
  HB_TRY(hb_cfg_int(c, "abb", "rollers_per_row", 0, p->rollers_per_row, 3, 200, &z, err));
  p->rollers_per_row = (int)z;
  for (int l = 0; l < MESH_ABB_NUM_LEVELS; l++)
    HB_TRY(load_level(c, LEVEL_NAMES[l], &p->level[l], err));
  for (int l = 0; l < MESH_ABB_NUM_LEVELS; l++)
    if (p->level[l].n_theta % p->rollers_per_row) {
      char where[1200];
      key_origin(c, LEVEL_NAMES[l], "n_theta", where, sizeof where);
      rc = hb_fail(err, HB_ERR_VALUE,
                   "%s = %d: expected a multiple of rollers_per_row (%d), "
                   "so that every roller's contact lines lie on ring node lines",
                   where, p->level[l].n_theta, p->rollers_per_row);
      goto done;
    }
  HB_TRY(hb_cfg_check_unused(c, err));
  mesh_abb_geom g;
  HB_TRY(derive(p, c, &g, err));
done:
  hb_cfg_destroy(&c);
  return rc;
}

/* ---- geometry ------------------------------------------------------------------------ */

void abb_point(const mesh_abb_geom *g, double t, double a, double xr[2]) {
  xr[0] = g->xc + t * g->d[0] + a * g->n[0];
  xr[1] = g->rm + t * g->d[1] + a * g->n[1];
}

double abb_rho(const mesh_abb_geom *g, double t) { return g->rho_m + t * tan(g->beta); }

void abb_revolve_point(double x, double r, double theta, double out[3]) {
  out[0] = x;
  out[1] = r * sin(theta);
  out[2] = r * cos(theta);
}

/* Distance from (px, py) to the segment a-b. */
static double seg_dist(double px, double py, double ax, double ay, double bx, double by) {
  double ex = bx - ax, ey = by - ay, l2 = ex * ex + ey * ey;
  double s = l2 > 0 ? ((px - ax) * ex + (py - ay) * ey) / l2 : 0;
  s = s < 0 ? 0 : s > 1 ? 1 : s;
  return hypot(px - ax - s * ex, py - ay - s * ey);
}

/* Signed distance (negative inside) from q to roller 0 of the inside row (azimuth 0): the
 * solid is the trapezoid 0 <= rho <= rho(tau), |tau| <= L/2 revolved about its axis. */
static double roller_sdist(const mesh_abb_geom *g, const double q[3]) {
  double dx = q[0] - g->xc, dz = q[2] - g->rm;
  double tau = dx * g->d[0] + dz * g->d[1], a = dx * g->n[0] + dz * g->n[1];
  double rr = hypot(a, q[1]), h = g->len / 2;
  double r0 = abb_rho(g, -h), r1 = abb_rho(g, h);
  double dmin = fmin(seg_dist(tau, rr, -h, 0, -h, r0), seg_dist(tau, rr, h, 0, h, r1));
  dmin = fmin(dmin, seg_dist(tau, rr, -h, r0, h, r1));
  int inside = tau >= -h && tau <= h && rr <= abb_rho(g, tau);
  return inside ? -dmin : dmin;
}

/* Minimum distance to roller 0 over the face {P(t(s), a(s)) revolved to theta}, s in a
 * sample grid: the meridian segment from P(t0, a0) to P(t1, a1) at azimuths theta in
 * [th0, th1] (nth samples). */
static double face_clearance(const mesh_abb_geom *g, double t0, double a0, double t1, double a1,
                             double th0, double th1, int nth) {
  const int ns = 32;
  double best = INFINITY;
  for (int i = 0; i <= ns; i++) {
    double s = (double)i / ns, xr[2], q[3];
    abb_point(g, t0 + s * (t1 - t0), a0 + s * (a1 - a0), xr);
    for (int k = 0; k < nth; k++) {
      double th = nth > 1 ? th0 + (th1 - th0) * k / (nth - 1) : th0;
      abb_revolve_point(xr[0], xr[1], th, q);
      best = fmin(best, roller_sdist(g, q));
    }
  }
  return best;
}

/* Station offset o >= want (face at t = sgn (L/2 + o), heights a0(o)..a1(o) given by
 * the callers' rule) with minimum clearance want, by bisection. */
typedef struct face_rule {
  int sgn;               /* -1 small end, +1 large end */
  int on_raceway;        /* heights from the inner contact line up by `height` (ribs) */
  double height, h0, h1; /* rib height, or the cage shell heights */
} face_rule;

static double rule_clearance(const mesh_abb_geom *g, const face_rule *f, double o) {
  double t = f->sgn * (g->len / 2 + o), a0, a1;
  if (f->on_raceway) {
    a0 = -abb_rho(g, t);
    a1 = a0 + f->height;
  } else {
    a0 = f->h0;
    a1 = f->h1;
  }
  return face_clearance(g, t, a0, t, a1, -HB_PI / g->z, HB_PI / g->z, 121);
}

static double solve_offset(const mesh_abb_geom *g, const face_rule *f, double want) {
  double lo = want, hi = want + 0.02 * g->len + 5e-3;
  if (rule_clearance(g, f, lo) >= want) return lo;
  for (int it = 0; it < 50; it++) {
    double mid = 0.5 * (lo + hi);
    if (rule_clearance(g, f, mid) >= want)
      hi = mid;
    else
      lo = mid;
  }
  return hi;
}

/* Pocket half-angle: the bar side faces theta = +-theta_p over the pocket's stations and
 * the shell's heights clear the roller by want. Returns < 0 if even half a pitch fails. */
static double solve_pocket(const mesh_abb_geom *g, double want) {
  double lo = 0, hi = HB_PI / g->z;
  const int nt = 40;
  double worst = INFINITY;
  for (int k = 0; k <= nt; k++) {
    double t = g->t_pocket_small + (g->t_pocket_large - g->t_pocket_small) * k / nt;
    worst = fmin(worst, face_clearance(g, t, g->h_cage_in, t, g->h_cage_out, hi, hi, 1));
  }
  if (worst < want) return -1;
  for (int it = 0; it < 50; it++) {
    double mid = 0.5 * (lo + hi), c = INFINITY;
    for (int k = 0; k <= nt; k++) {
      double t = g->t_pocket_small + (g->t_pocket_large - g->t_pocket_small) * k / nt;
      c = fmin(c, face_clearance(g, t, g->h_cage_in, t, g->h_cage_out, mid, mid, 1));
    }
    if (c >= want)
      hi = mid;
    else
      lo = mid;
  }
  return hi;
}

typedef struct chk {
  hb_cfg *c;
  hb_error *err;
} chk;

static int bad(const chk *k, const char *key, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static int bad(const chk *k, const char *key, const char *fmt, ...) {
  char where[1200], msg[1024];
  key_origin(k->c, "abb", key, where, sizeof where);
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  return hb_fail(k->err, HB_ERR_VALUE, "%s: %s", where, msg);
}

/* r of the inner (outer) raceway line of the inside row at x. */
static double inner_line_r(const mesh_abb_geom *g, double x) {
  return (g->x_apex - x) * tan(g->alpha_i);
}
static double outer_line_r(const mesh_abb_geom *g, double x) {
  return (g->x_apex - x) * tan(g->alpha_o);
}

/* Clearances the derived geometry must keep, so that every part meshes with positive
 * cells and no two parts touch where the drawing has a gap. */
#define ON_APEX_TOL_RAD (0.05 * DEG) /* roller half-angle vs the contact angles' half difference */
#define MIN_GAP_M 0.5e-3             /* between parts: cage, ribs, seals, raceways, cup bore */
#define MIN_BAR_M 0.5e-3             /* width of a cage bar between two pockets */
#define MIN_WALL_M 1e-3              /* a wall under a raceway, seal, seat or cover */
#define MIN_AXLE_WALL_M 2e-3         /* radial: the axle's bore and the housing's back wall */

/* the roller and raceway cones of the inside row: angles, apex, pitch (on-apex check) */
static int derive_cones(const mesh_abb_params *p, const chk *k, mesh_abb_geom *g) {
  g->z = p->rollers_per_row;
  if (!(p->alpha_outer_rad > p->alpha_inner_rad))
    return bad(k, "contact_angle_outer_deg",
               "must exceed contact_angle_inner_deg (%g deg): "
               "the roller tapers by their difference",
               p->alpha_inner_rad / DEG);
  g->alpha_m = 0.5 * (p->alpha_inner_rad + p->alpha_outer_rad);
  g->rm = p->pitch_diameter_m / 2;
  g->rho_m = p->roller_mean_diameter_m / 2;
  g->len = p->roller_length_m;
  g->beta = atan(g->rho_m * sin(g->alpha_m) / g->rm);
  g->alpha_i = g->alpha_m - g->beta;
  g->alpha_o = g->alpha_m + g->beta;
  double half = 0.5 * (p->alpha_outer_rad - p->alpha_inner_rad);
  if (fabs(g->beta - half) > ON_APEX_TOL_RAD)
    return bad(k, "roller_mean_diameter_mm",
               "with pitch_diameter_mm and the contact angles the bearing is not on-apex: "
               "raceway and roller cones sharing their apex need a roller half-angle of "
               "%.4f deg, the contact angles give %.4f deg (a difference above 0.05 deg)",
               g->beta / DEG, half / DEG);
  g->d[0] = -cos(g->alpha_m);
  g->d[1] = sin(g->alpha_m);
  g->n[0] = sin(g->alpha_m);
  g->n[1] = cos(g->alpha_m);
  g->xc = -p->row_spacing_m / 2;
  g->x_apex = g->xc + g->rm / tan(g->alpha_m);
  if (abb_rho(g, -g->len / 2) <= 0)
    return bad(k, "roller_length_mm", "the roller cone closes before its small end");
  return HB_OK;
}

/* the cone's ribs: faces normal to the roller axis in the meridian, clearance rib_gap */
static int derive_ribs(const mesh_abb_params *p, const chk *k, mesh_abb_geom *g) {
  double h = g->len / 2;
  face_rule large = {+1, 1, p->rib_large_height_m, 0, 0}, small = {-1, 1, p->rib_small_height_m, 0, 0};
  if (p->rib_large_height_m >= 2 * abb_rho(g, h))
    return bad(k, "rib_large_height_mm", "must be below the roller's large-end diameter");
  if (p->rib_small_height_m >= 2 * abb_rho(g, -h))
    return bad(k, "rib_small_height_mm", "must be below the roller's small-end diameter");
  g->t_large = h + solve_offset(g, &large, p->rib_gap_m);
  g->t_small = -h - solve_offset(g, &small, p->rib_gap_m);
  double top[2];
  abb_point(g, g->t_large, -abb_rho(g, g->t_large) + p->rib_large_height_m, top);
  g->r_rib_large = top[1];
  g->x_rib_large = top[0];
  abb_point(g, g->t_small, -abb_rho(g, g->t_small) + p->rib_small_height_m, top);
  g->r_rib_small = top[1];
  g->x_rib_small = top[0];
  return HB_OK;
}

/* the cage: a shell between heights h_in..h_out above the pitch line, pockets and bars */
static int derive_cage(const mesh_abb_params *p, const chk *k, mesh_abb_geom *g) {
  double h = g->len / 2;
  g->h_cage_in = p->cage_inner_offset_m;
  g->h_cage_out = p->cage_outer_offset_m;
  if (!(g->h_cage_out > g->h_cage_in))
    return bad(k, "cage_outer_offset_mm", "must exceed cage_inner_offset_mm");
  if (g->h_cage_out > abb_rho(g, -h) - MIN_WALL_M)
    return bad(k, "cage_outer_offset_mm",
               "the cage shell must stay 1 mm inside the outer "
               "raceway (roller small-end radius %.3f mm)",
               abb_rho(g, -h) / MM);
  face_rule cs = {-1, 0, 0, g->h_cage_in, g->h_cage_out};
  face_rule cl = {+1, 0, 0, g->h_cage_in, g->h_cage_out};
  g->t_pocket_small = -h - solve_offset(g, &cs, p->cage_clearance_m);
  g->t_pocket_large = h + solve_offset(g, &cl, p->cage_clearance_m);
  g->t_cage_small = g->t_pocket_small - p->cage_ring_small_m;
  g->t_cage_large = g->t_pocket_large + p->cage_ring_large_m;
  g->theta_pocket = solve_pocket(g, p->cage_clearance_m);
  if (g->theta_pocket < 0)
    return bad(k, "cage_inner_offset_mm",
               "no room for cage bars between the rollers with "
               "cage_clearance_mm = %g: raise the cage shell (cage_inner_offset_mm)",
               p->cage_clearance_m / MM);
  double bar = (HB_PI / g->z - g->theta_pocket) * 2 * (g->rm - h * g->d[1]);
  if (bar < MIN_BAR_M)
    return bad(k, "cage_inner_offset_mm",
               "the cage bars would be %.3f mm wide (< 0.5 mm): "
               "raise the cage shell or lower cage_clearance_mm",
               bar / MM);
  return HB_OK;
}

/* the cone bore, cup and seals, and the clearances between raceways, ribs, cage and seals */
static int derive_rings(const mesh_abb_params *p, const chk *k, mesh_abb_geom *g) {
  g->r_bore = p->bore_m / 2;
  g->r_cup = p->outer_diameter_m / 2;
  g->half_width = p->width_m / 2;
  g->x_seal = -p->width_m / 2 + p->seal_width_m;
  g->r_seal_bore = outer_line_r(g, g->x_seal);
  g->r_seal_lip = g->r_rib_large + p->seal_gap_m;
  /* band ends (the inner large end is the cone's lowest x, the outer small end the cup
   * land's start) and the cage's corners */
  double bl[2], os[2], ca[2], cb[2], cc[2], cd[2];
  abb_point(g, g->t_large, -abb_rho(g, g->t_large), bl);
  abb_point(g, g->t_small, abb_rho(g, g->t_small), os);
  abb_point(g, g->t_cage_small, g->h_cage_out, ca);
  abb_point(g, g->t_cage_small, g->h_cage_in, cb);
  abb_point(g, g->t_cage_large, g->h_cage_out, cc);
  abb_point(g, g->t_cage_large, g->h_cage_in, cd);
  if (fmax(g->x_rib_small, fmax(os[0], ca[0])) > -MIN_GAP_M)
    return bad(k, "row_spacing_mm",
               "too small: the inside row's small rib, raceway or cage "
               "reaches the centre plane (x = %.2f mm); increase it",
               fmax(g->x_rib_small, fmax(os[0], ca[0])) / MM);
  if (fmin(bl[0], fmin(cc[0], cd[0])) < g->x_seal + MIN_GAP_M)
    return bad(k, "seal_width_mm",
               "the seal (inner face x = %.2f mm) must clear the "
               "raceways and the cage (reaching x = %.2f mm) by 0.5 mm: reduce it, widen "
               "width_mm or reduce row_spacing_mm",
               g->x_seal / MM, fmin(bl[0], fmin(cc[0], cd[0])) / MM);
  if (g->x_rib_large < g->x_seal + MIN_GAP_M)
    return bad(k, "seal_width_mm", "the seal must leave 0.5 mm of the large rib top free");
  if (g->r_rib_large < inner_line_r(g, -p->width_m / 2) + MIN_GAP_M)
    return bad(k, "rib_large_height_mm",
               "the rib top (r = %.2f mm) must stand 0.5 mm above "
               "the raceway cone at the cone's back face (r = %.2f mm)",
               g->r_rib_large / MM, inner_line_r(g, -p->width_m / 2) / MM);
  if (inner_line_r(g, 0) < g->r_bore + MIN_WALL_M)
    return bad(k, "bore_mm", "the cone wall under the raceway would be thinner than 1 mm");
  if (g->r_cup < g->r_seal_bore + MIN_WALL_M)
    return bad(k, "outer_diameter_mm",
               "the cup wall under the seal would be thinner than "
               "1 mm (seal bore r = %.2f mm)",
               g->r_seal_bore / MM);
  if (fmin(cb[1], cd[1]) < fmax(g->r_rib_large, g->r_rib_small) + MIN_GAP_M)
    return bad(k, "cage_inner_offset_mm", "the cage must clear the cone rib tops by 0.5 mm");
  if (fmax(ca[1], cb[1]) > os[1] - MIN_GAP_M || fmax(cc[1], cd[1]) > outer_line_r(g, cc[0]) - MIN_GAP_M)
    return bad(k, "cage_outer_offset_mm",
               "the cage side rings must clear the cup bore by "
               "0.5 mm");
  if (g->r_seal_bore < g->r_rib_large + p->seal_gap_m + MIN_WALL_M)
    return bad(k, "seal_gap_mm", "no room for a seal ring above the rib");
  return HB_OK;
}

/* the axle, the axle box housing and its end cover */
static int derive_housing(const mesh_abb_params *p, const chk *k, mesh_abb_geom *g) {
  g->r_axle_bore = p->axle_bore_m / 2;
  if (g->r_axle_bore > g->r_bore - MIN_AXLE_WALL_M)
    return bad(k, "axle_bore_mm", "must be at least 4 mm below bore_mm");
  g->r_labyrinth = g->r_bore + p->labyrinth_gap_m;
  if (g->r_labyrinth > g->r_cup - MIN_AXLE_WALL_M)
    return bad(k, "labyrinth_gap_mm", "the back wall would not reach below the cup");
  g->r_box = g->r_cup + p->box_wall_m;
  g->r_cover = g->r_cup + p->cover_seat_m;
  if (g->r_cover > g->r_box - MIN_WALL_M)
    return bad(k, "cover_seat_mm", "must be at least 1 mm below box_wall_mm (%g mm)",
               p->box_wall_m / MM);
  g->z_seat = p->box_seat_height_m;
  g->w_seat = p->box_seat_width_m / 2;
  if (g->z_seat < g->r_box + MIN_WALL_M)
    return bad(k, "box_seat_height_mm",
               "the seat must stand above the housing radius "
               "(%g mm) by 1 mm",
               g->r_box / MM);
  if (g->w_seat > 0.9 * g->r_box)
    return bad(k, "box_seat_width_mm", "must be below 1.8 times the housing radius");
  g->x_wall_in = -p->width_m / 2 - p->box_recess_inboard_m;
  g->x_box_in = g->x_wall_in - p->box_back_wall_m;
  g->x_box_out = p->width_m / 2 + p->box_recess_outboard_m;
  g->x_cover_out = g->x_box_out + p->cover_thickness_m;
  g->x_cut = -p->width_m / 2 - p->axle_extension_m;
  if (g->x_cut > g->x_box_in - MIN_WALL_M)
    return bad(k, "axle_extension_mm",
               "the axle must reach 1 mm beyond the housing's "
               "inboard end (at least %g mm)",
               (p->box_recess_inboard_m + p->box_back_wall_m + MIN_WALL_M) / MM);
  return HB_OK;
}

static int derive(const mesh_abb_params *p, hb_cfg *c, mesh_abb_geom *g, hb_error *err) {
  chk k = {c, err};
  memset(g, 0, sizeof *g);
  HB_CALL(derive_cones(p, &k, g));
  HB_CALL(derive_ribs(p, &k, g));
  HB_CALL(derive_cage(p, &k, g));
  HB_CALL(derive_rings(p, &k, g));
  return derive_housing(p, &k, g);
}

int mesh_abb_geometry(const mesh_abb_params *p, mesh_abb_geom *g, hb_error *err) {
  return derive(p, NULL, g, err);
}

/* ---- Pappus profiles ----------------------------------------------------------------- */

static int push(double (*xr)[2], int max, int *n, double x, double r) {
  if (*n >= max) return 0;
  xr[*n][0] = x;
  xr[*n][1] = r;
  (*n)++;
  return 1;
}

static void make_ccw(double (*xr)[2], int n) {
  double a = 0;
  for (int i = 0; i < n; i++) {
    int j = (i + 1) % n;
    a += xr[i][0] * xr[j][1] - xr[j][0] * xr[i][1];
  }
  if (a >= 0) return;
  for (int i = 0, j = n - 1; i < j; i++, j--) {
    double t0 = xr[i][0], t1 = xr[i][1];
    xr[i][0] = xr[j][0];
    xr[i][1] = xr[j][1];
    xr[j][0] = t0;
    xr[j][1] = t1;
  }
}

/* The polygon of the inside-row part (row = 0) or its mirror (row = 1). */
static int ring_profile(const mesh_abb_geom *g, const char *base, double (*xr)[2], int max,
                        int *n) {
  double b[2], t[2];
  int ok = 1;
  if (!strcmp(base, "inner_ring")) {
    ok &= push(xr, max, n, -g->half_width, g->r_bore);
    ok &= push(xr, max, n, 0, g->r_bore);
    ok &= push(xr, max, n, 0, g->r_rib_small);
    ok &= push(xr, max, n, g->x_rib_small, g->r_rib_small);
    abb_point(g, g->t_small, -abb_rho(g, g->t_small), b);
    ok &= push(xr, max, n, b[0], b[1]);
    abb_point(g, g->t_large, -abb_rho(g, g->t_large), t);
    ok &= push(xr, max, n, t[0], t[1]);
    ok &= push(xr, max, n, g->x_rib_large, g->r_rib_large);
    ok &= push(xr, max, n, -g->half_width, g->r_rib_large);
  } else if (!strcmp(base, "seal")) {
    ok &= push(xr, max, n, -g->half_width, g->r_seal_lip);
    ok &= push(xr, max, n, g->x_seal, g->r_seal_lip);
    ok &= push(xr, max, n, g->x_seal, g->r_seal_bore);
    ok &= push(xr, max, n, -g->half_width, g->r_seal_bore);
  } else if (!strcmp(base, "cage")) {
    double ts[2] = {g->t_cage_small, g->t_cage_large}, hs[2] = {g->h_cage_in, g->h_cage_out};
    static const int order[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    for (int i = 0; i < 4; i++) {
      abb_point(g, ts[order[i][0]], hs[order[i][1]], b);
      ok &= push(xr, max, n, b[0], b[1]);
    }
  } else {
    return -1;
  }
  return ok;
}

int mesh_abb_profile(const mesh_abb_geom *g, const char *part, double (*xr)[2], int max, int *n,
                     hb_error *err) {
  *n = 0;
  int ok = 1;
  char base[64];
  size_t len = strlen(part);
  int row = -1;
  if (len > 2 && len < sizeof base && part[len - 2] == '_' &&
      (part[len - 1] == 'i' || part[len - 1] == 'o')) {
    row = part[len - 1] == 'o';
    memcpy(base, part, len - 2);
    base[len - 2] = 0;
  }
  if (!strcmp(part, "axle")) {
    ok &= push(xr, max, n, g->x_cut, g->r_axle_bore);
    ok &= push(xr, max, n, g->half_width, g->r_axle_bore);
    ok &= push(xr, max, n, g->half_width, g->r_bore);
    ok &= push(xr, max, n, g->x_cut, g->r_bore);
  } else if (!strcmp(part, "axle_box")) {
    ok &= push(xr, max, n, g->x_box_in, g->r_labyrinth);
    ok &= push(xr, max, n, g->x_wall_in, g->r_labyrinth);
    ok &= push(xr, max, n, g->x_wall_in, g->r_cup);
    ok &= push(xr, max, n, g->x_box_out, g->r_cup);
    ok &= push(xr, max, n, g->x_box_out, g->r_box);
    ok &= push(xr, max, n, g->x_box_in, g->r_box);
  } else if (!strcmp(part, "outer_ring")) {
    double ol[2], os[2];
    abb_point(g, g->t_large, abb_rho(g, g->t_large), ol);
    abb_point(g, g->t_small, abb_rho(g, g->t_small), os);
    const double pts[][2] = {{-g->half_width, g->r_seal_bore},
                             {g->x_seal, g->r_seal_bore},
                             {ol[0], ol[1]},
                             {os[0], os[1]},
                             {-os[0], os[1]},
                             {-ol[0], ol[1]},
                             {-g->x_seal, g->r_seal_bore},
                             {g->half_width, g->r_seal_bore},
                             {g->half_width, g->r_cup},
                             {-g->half_width, g->r_cup}};
    for (size_t i = 0; i < sizeof pts / sizeof pts[0]; i++)
      ok &= push(xr, max, n, pts[i][0], pts[i][1]);
  } else if (row >= 0) {
    int r = ring_profile(g, base, xr, max, n);
    if (r < 0) goto unknown;
    ok &= r;
    if (row == 1)
      for (int i = 0; i < *n; i++) xr[i][0] = -xr[i][0];
  } else {
    goto unknown;
  }
  if (!ok)
    return hb_fail(err, HB_ERR_VALUE, "mesh_abb_profile '%s': more than %d points", part, max);
  make_ccw(xr, *n);
  return HB_OK;
unknown:
  return hb_fail(err, HB_ERR_VALUE,
                 "mesh_abb_profile: '%s' is not a revolved part (axle, "
                 "inner_ring_i/o, outer_ring, seal_i/o, cage_i/o, axle_box)",
                 part);
}

/* ---- observation nodes (seed 003 Table 2) -------------------------------------------- */

void abb_subst(char *out, size_t n, const char *pattern, const char *suffix) {
  const char *at = strstr(pattern, "%s");
  if (!at)
    snprintf(out, n, "%s", pattern);
  else
    snprintf(out, n, "%.*s%s%s", (int)(at - pattern), pattern, suffix, at + 2);
}

typedef struct probe_list {
  mesh_probe *p;
  int n, cap;
} probe_list;

/* Adds probe `name` of `part` at (x, 0, z); mirror = the outside row's image of an
 * inside-row point (x -> -x). */
static void add_probe(probe_list *l, const char *name, const char *part, const char *desc, double x,
                      double z) {
  if (l->n == l->cap) return; /* sized by the caller */
  mesh_probe *q = &l->p[l->n++];
  memset(q, 0, sizeof *q);
  snprintf(q->name, sizeof q->name, "%s", name);
  snprintf(q->part, sizeof q->part, "%s", part);
  snprintf(q->description, sizeof q->description, "%s", desc);
  q->x[0] = x;
  q->x[1] = 0;
  q->x[2] = z;
  q->cell = -1;
}

int abb_probes(const mesh_abb_params *p, const mesh_abb_geom *g, mesh_probe **out, int *n,
               hb_error *err) {
  probe_list l = {hb_calloc(36, sizeof(mesh_probe), err), 0, 36};
  if (!l.p) return HB_ERR_MEM;
  const double dp = p->probe_depth_m, h = g->len / 2, w2 = g->half_width;
  const double z_end = 0.5 * (g->r_cover + g->r_box);
  double pt[2];
  /* inside-row points; the outside row's are their mirror images */
  double o_end[2] = {-w2 + dp, 0.5 * (g->r_seal_bore + g->r_cup)};
  double i_end[2] = {-w2 + dp, 0.5 * (g->r_bore + g->r_rib_large)};
  double rl_o[2], rs_o[2], rl_i[2], rs_i[2], cup_c[2], cone_c[2];
  abb_point(g, h - dp, abb_rho(g, h - dp) - dp, rl_o);
  abb_point(g, -h + dp, abb_rho(g, -h + dp) - dp, rs_o);
  abb_point(g, h - dp, -(abb_rho(g, h - dp) - dp), rl_i);
  abb_point(g, -h + dp, -(abb_rho(g, -h + dp) - dp), rs_i);
  abb_point(g, 0, g->rho_m, pt);
  cup_c[0] = pt[0] + dp * sin(g->alpha_o);
  cup_c[1] = pt[1] + dp * cos(g->alpha_o);
  abb_point(g, 0, -g->rho_m, pt);
  cone_c[0] = pt[0] - dp * sin(g->alpha_i);
  cone_c[1] = pt[1] - dp * cos(g->alpha_i);
  /* axial nodes: outer line a1-a9 from the inboard end of the box to its outboard end,
   * inner line a11-a19 (a11: box exterior, a12-a19 along the cones) */
  add_probe(&l, "a1", "axle_box", "External surface of axle box (i)", g->x_box_in + dp, z_end);
  add_probe(&l, "a2", "outer_ring", "Outer ring end face (i)", o_end[0], o_end[1]);
  add_probe(&l, "a3", "rollers_i", "Roller large end-outer ring contacts (i)", rl_o[0], rl_o[1]);
  add_probe(&l, "a4", "rollers_i", "Roller small end-outer ring contacts (i)", rs_o[0], rs_o[1]);
  add_probe(&l, "a5", "outer_ring", "Outer ring-roller contacts (i)", cup_c[0], cup_c[1]);
  add_probe(&l, "a6", "outer_ring", "Outer ring-roller contacts (o)", -cup_c[0], cup_c[1]);
  add_probe(&l, "a7", "rollers_o", "Roller small end-outer ring contacts (o)", -rs_o[0], rs_o[1]);
  add_probe(&l, "a8", "rollers_o", "Roller large end-outer ring contacts (o)", -rl_o[0], rl_o[1]);
  add_probe(&l, "a9", "outer_ring", "Outer ring end face (o)", -o_end[0], o_end[1]);
  add_probe(&l, "a11", "axle_box", "External surface of axle box (o)", g->x_box_out - dp, z_end);
  add_probe(&l, "a12", "inner_ring_i", "Inner ring end face (i)", i_end[0], i_end[1]);
  add_probe(&l, "a13", "rollers_i", "Roller large end-inner ring contacts (i)", rl_i[0], rl_i[1]);
  add_probe(&l, "a14", "rollers_i", "Roller small end-inner ring contacts (i)", rs_i[0], rs_i[1]);
  add_probe(&l, "a15", "inner_ring_i", "Inner ring-roller contacts (i)", cone_c[0], cone_c[1]);
  add_probe(&l, "a16", "inner_ring_o", "Inner ring-roller contacts (o)", -cone_c[0], cone_c[1]);
  add_probe(&l, "a17", "rollers_o", "Roller small end-inner ring contacts (o)", -rs_i[0], rs_i[1]);
  add_probe(&l, "a18", "rollers_o", "Roller large end-inner ring contacts (o)", -rl_i[0], rl_i[1]);
  add_probe(&l, "a19", "inner_ring_o", "Inner ring end face (o)", -i_end[0], i_end[1]);
  /* radial nodes: the radial line through each row's roller centre (r2/r12: the housing's
   * internal surface in the box interior beside the bearing, r5/r7: the cage side rings) */
  const char *rs[2] = {"i", "o"};
  for (int row = 0; row < 2; row++) {
    double s = row ? -1 : 1, xc = s * g->xc;
    char name[8], part[32], desc[96];
#define RP(num, prt, text, x, z)                          \
  do {                                                    \
    snprintf(name, sizeof name, "r%d", (num) + 10 * row); \
    abb_subst(part, sizeof part, prt, rs[row]);           \
    snprintf(desc, sizeof desc, text " (%s)", rs[row]);   \
    add_probe(&l, name, part, desc, x, z);                \
  } while (0)
    double x_int = row ? 0.5 * (w2 + g->x_box_out) : 0.5 * (g->x_wall_in - w2);
    double r_o = (g->x_apex - g->xc) * tan(g->alpha_o), r_i = (g->x_apex - g->xc) * tan(g->alpha_i);
    double cage_l[2], cage_s[2], ctr[2];
    double hm = 0.5 * (g->h_cage_in + g->h_cage_out);
    abb_point(g, g->t_pocket_large + dp, hm, cage_l);
    abb_point(g, g->t_pocket_small - dp, hm, cage_s);
    abb_point(g, 0, 0, ctr);
    RP(1, "axle_box", "External surface of axle box", xc, g->z_seat - dp);
    RP(2, "axle_box", "Internal surface of axle box", x_int, g->r_cup + dp);
    RP(3, "axle_box", "Axle box-outer ring contacts", xc, g->r_cup + dp);
    RP(4, "outer_ring", "Outer ring", xc, 0.5 * (r_o + g->r_cup));
    RP(5, "cage_%s", "Roller large end-cage contacts", s * cage_l[0], cage_l[1]);
    RP(6, "rollers_%s", "Roller", s * ctr[0], ctr[1]);
    RP(7, "cage_%s", "Roller small end-cage contacts", s * cage_s[0], cage_s[1]);
    RP(8, "inner_ring_%s", "Inner ring", xc, 0.5 * (r_i + g->r_bore));
    RP(9, "inner_ring_%s", "Inner ring-wheelset axle contacts", xc, g->r_bore + dp);
#undef RP
  }
  *out = l.p;
  *n = l.n;
  return HB_OK;
}
