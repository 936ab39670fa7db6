/* dyn_model — the 3-D vehicle–track–bearing model (dynamics.h §model), Zhai's explicit
 * integration.
 *
 * Degrees of freedom (frame and signs in dynamics.h: x forward, y right, z down):
 *   0..4          car body y, z, phi, psi, beta
 *   5 + 5 i       bogie i = 0 (front, a = +l_c), 1 (rear): y, z, phi, psi, beta
 *   15 + 4 j      wheelset j, a = a_bogie + (j even ? +l_t : -l_t): y, z, phi, psi
 *   31 + 3 k      axle box k = 2 j + side: x, y, z
 *   55 ...        the track's slice (dyn_track_impl.h)
 *   then, on a motor car, 8 per wheelset: the traction transmission (dyn_drive.c)
 *   then, with flexible wheelsets, 2 N per wheelset: N vertical, N horizontal bending modes
 *   (unit modal mass; dyn_flexws.c, flex_pt in dyn_model_impl.h)
 * Body points (pt_disp): offset (a, s, h) moves by dx = -s psi - h beta, dy = y + a psi - h phi,
 * dz = z + s phi + a beta; a force F at the point adds J^T F to the generalised forces
 * (pt_force). Heights h are down + from the centre of mass.
 * Suspension (REFERENCE §4): primary between box k and the bogie point (a_w, sg d_w, h_tp),
 *   secondary between the bogie point (0, sg b_s, -h_ts) and the car point (a_i, sg b_s,
 *   h_cs); e = d_upper - d_lower, force on the upper body -(k e + c e'), sg = -1 left, +1 right.
 * Bearing (seed 002 eqs. (7)-(9)): journal point (0, sg d_w, 0) of wheelset j minus box k,
 *   d = u_w - u_b, mapped to the bearing frame: right (d_y, d_x, -d_z), left (-d_y, -d_x, -d_z)
 *   (an orthogonal map, its own inverse), dyn_bearing_contact_cage with the cage shift
 *   sg omega_cage t (dyn_bearing_contact_fault with the shaft angle sg V t / r0 in the
 *   fault's box); the force on the journal maps back the same way, the box gets -F.
 * Wheel–rail at contact k (point (0, sg b0, r0) of the wheelset, rail k at the wheel's x):
 *   y_rel = d_y - (y_r + H phi_r) - (al + sg ga/2)   (H: contact above the rail shear centre)
 *   dZ = d_z - z_r - (zv + sg cl/2) + sg lambda y_rel + eps y_rel^2/(2 b0) + dr(theta)
 *   (seed 003 eq. (1) with the equivalent-conicity profile: rolling radius r0 + sg lambda
 *   y_rel, tan delta = lambda + sg eps y_rel/b0 = sg d dZ/d y_rel), P = dyn_hertz_force(dZ),
 *   a potential force: on the wheel (0, -P g, -P) with g = d dZ/d y_rel, on the rail
 *   (fz, fy, mx) = (P, P g, H P g). Flange: pen = sg y_rel - c_f > 0 adds -sg k_f pen
 *   laterally. Creep (Kalker linear, seed 002 eqs. (11)-(12), Shen–Hedrick–Elkins):
 *   xi_x = d_x'/V - sg lambda y_rel/r0, xi_y = d_y'/V - psi_w, xi_sp = psi_w'/V - sg delta/r0,
 *   on a circular contact of R_e = sqrt(r0 R_rail). The rail's own velocity is left out of
 *   the creepages: the rail's modal point mass is a few kg, and f/V acting on it as a damper
 *   would need c dt/m < 1, dt ~ 1e-7 s at creeping speed (the rail moves the wheel through
 *   y_rel in the conicity terms all the same).
 * Irregularity (REFERENCE §6): vertical zv, alignment al, cross-level cl (right rail lower
 *   for cl > 0), gauge ga (each rail moves out by ga/2).
 * Time step: dt = safety 2/omega_max, omega_max^2 the largest of the track's bound
 *   (dyn_track_omega2_max with the Hertz and flange stiffness), wheelset bounce and roll
 *   (Hertz + bearing), wheelset yaw (bearing, longitudinal), box (bearing + primary), and
 *   the creep damping (2 c/m: AB2-like velocity update, stable for c dt/m < 1), contact
 *   stiffnesses at OVERLOAD times the static load.
 * Zhai (REFERENCE §7): X+ = X + V dt + (1/2 + psi) A dt^2 - psi A- dt^2,
 *   V+ = V + (1 + phi) A dt - phi A- dt, psi = phi = 0 on the first step, 1/2 after.
 * Sources: docs/references.md. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "dynamics/dyn_model_impl.h"

#define FAULT_STEPS 10 /* time steps per passage of a roller over a bearing fault, at least */

struct dyn_model {
  dyn_model_params p;
  dyn_model_info info;
};

/* ---- parameters -------------------------------------------------------------------- */

void dyn_vehicle_params_default(dyn_vehicle_params *v) {
  memset(v, 0, sizeof *v);
#define SET_DEFAULT(name, def, lo, hi, doc) v->name = def;
  DYN_VEHICLE_PARAMS(SET_DEFAULT)
#undef SET_DEFAULT
  v->tread = DYN_TREAD_WORN;
}

void dyn_model_params_default(dyn_model_params *p) {
  memset(p, 0, sizeof *p);
  dyn_vehicle_params_default(&p->vehicle);
  dyn_track_params_default(&p->track);
  dyn_bearing_params_default(&p->bearing);
  for (int k = 0; k < NW; k++) p->wheel[k].radius_m = p->vehicle.wheel_radius_m;
  p->irr.spectrum = DYN_IRR_CHINA_BALLASTLESS;
  p->irr.n_lines = 2000;
  p->irr.seed = 1;
  p->use_creep = 1;
  p->dt_safety = 0.5;
  p->use_traction = p->use_mesh_ripple = 1;
  dyn_drive_params_default(&p->drive);
  dyn_flexws_params_default(&p->flexws);
}

static int check_range(double v, double lo, double hi, const char *name, hb_error *err) {
  if (!(isfinite(v) && v >= lo && v <= hi))
    return hb_fail(err, HB_ERR_VALUE, "model: %s = %g must be in [%g, %g]", name, v, lo, hi);
  return HB_OK;
}

static int check_pos(double v, const char *name, hb_error *err) {
  if (!(isfinite(v) && v > 0))
    return hb_fail(err, HB_ERR_VALUE, "model: %s = %g must be finite and > 0", name, v);
  return HB_OK;
}

static int check_nonneg(double v, const char *name, hb_error *err) {
  if (!(isfinite(v) && v >= 0))
    return hb_fail(err, HB_ERR_VALUE, "model: %s = %g must be finite and >= 0", name, v);
  return HB_OK;
}

int dyn_vehicle_params_check(const dyn_vehicle_params *v, hb_error *err) {
#define CHECK_RANGE(name, def, lo, hi, doc) \
  HB_CALL(check_range(v->name, lo, hi, "vehicle." #name, err));
  DYN_VEHICLE_PARAMS(CHECK_RANGE)
#undef CHECK_RANGE
  if (v->tread != DYN_TREAD_WORN && v->tread != DYN_TREAD_CONICAL)
    return hb_fail(err, HB_ERR_VALUE, "model: vehicle.tread = %d is not a tread", (int)v->tread);
  if (v->half_wheelbase_m >= v->half_bogie_spacing_m)
    return hb_fail(err, HB_ERR_VALUE,
                   "model: vehicle.half_wheelbase_m = %g must be < "
                   "half_bogie_spacing_m = %g",
                   v->half_wheelbase_m, v->half_bogie_spacing_m);
  return HB_OK;
}

static int check_wheels(const dyn_model_params *p, hb_error *err) {
  for (int k = 0; p->use_defects && k < NW; k++) {
    if (fabs(p->wheel[k].radius_m - p->vehicle.wheel_radius_m) > 1e-12)
      return hb_fail(err, HB_ERR_VALUE,
                     "model: wheel[%d].radius_m = %g differs from "
                     "vehicle.wheel_radius_m = %g",
                     k, p->wheel[k].radius_m, p->vehicle.wheel_radius_m);
    if (dyn_wheel_defects_check(&p->wheel[k], err) < 0)
      return hb_error_prefix(err, "model: wheel[%d]", k);
  }
  return HB_OK;
}

static int check_params(const dyn_model_params *p, hb_error *err) {
  HB_CALL(dyn_vehicle_params_check(&p->vehicle, err));
  if (dyn_track_params_check(&p->track, err) < 0) return hb_error_prefix(err, "model");
  if (dyn_bearing_params_check(&p->bearing, err) < 0) return hb_error_prefix(err, "model");
  if (dyn_bearing_fault_check(&p->bearing, &p->fault, err) < 0)
    return hb_error_prefix(err, "model");
  if (p->fault_box < 0 || p->fault_box >= NW)
    return hb_fail(err, HB_ERR_VALUE, "model: fault_box = %d must be in 0..%d", p->fault_box,
                   NW - 1);
  HB_CALL(check_wheels(p, err));
  if (p->use_drive) HB_CALL(dyn_drive_params_check(&p->drive, err));
  HB_CALL(check_nonneg(p->dt_s, "dt_s", err));
  HB_CALL(check_range(p->car_lateral_force_n, -1e6, 1e6, "car_lateral_force_n", err));
  for (int j = 0; j < NWS; j++)
    if (!(isfinite(p->wheelset_y0_m[j]) && fabs(p->wheelset_y0_m[j]) <= 0.05))
      return hb_fail(err, HB_ERR_VALUE, "model: wheelset_y0_m[%d] = %g must be in [-0.05, 0.05]",
                     j, p->wheelset_y0_m[j]);
  if (p->wheelset_modes < 0 || p->wheelset_modes > DYN_FLEXWS_MAX_MODES)
    return hb_fail(err, HB_ERR_VALUE, "model: wheelset_modes = %d must be in [0, %d]",
                   p->wheelset_modes, DYN_FLEXWS_MAX_MODES);
  if (p->wheelset_modes > 0) HB_CALL(dyn_flexws_params_check(&p->flexws, err));
  if (!(p->dt_safety > 0 && p->dt_safety <= 1))
    return hb_fail(err, HB_ERR_VALUE, "model: dt_safety = %g must be in (0, 1]", p->dt_safety);
  return HB_OK;
}

int dyn_model_create(const dyn_model_params *p, dyn_model **model, hb_error *err) {
  *model = NULL;
  HB_CALL(check_params(p, err));
  dyn_model *m = hb_calloc(1, sizeof *m, err);
  if (!m) return HB_ERR_MEM;
  m->p = *p;
  *model = m;
  return HB_OK;
}

void dyn_model_destroy(dyn_model **model) {
  if (!model || !*model) return;
  free(*model);
  *model = NULL;
}

void dyn_model_get_info(const dyn_model *model, dyn_model_info *info) { *info = model->info; }

/* ---- geometry and body points ------------------------------------------------------ */

static body_pt journal_pt(const dyn_ws *w, const dyn_vehicle_params *v, int k) {
  body_pt p = ws_point(w, k / 2, side_sign(k % 2) * v->half_primary_span_m, 0);
  if (w->nflex) p.fx = &w->fj[k];
  return p;
}

static body_pt contact_pt(const dyn_ws *w, const dyn_vehicle_params *v, int k) {
  body_pt p = ws_point(w, k / 2, side_sign(k % 2) * w->b0, v->wheel_radius_m);
  if (w->nflex) p.fx = &w->fc[k];
  return p;
}

static body_pt box_pt(int k) { return point(I_BOX + 3 * k, K_BOX, 0, 0, 0); }

/* Primary spring k (box k to its bogie), secondary spring 8 + 2 i + side. */
static void build_connections(dyn_ws *w, const dyn_vehicle_params *v) {
  for (int k = 0; k < NW; k++) {
    int j = k / 2;
    conn *c = &w->cn[k];
    c->upper = point(I_BOGIE + 5 * (j / 2), K_BODY, wheel_in_bogie(v, j),
                     side_sign(k % 2) * v->half_primary_span_m, v->bogie_cg_above_axle_m);
    c->lower = box_pt(k);
    double kk[3] = {v->primary_kx_n_m, v->primary_ky_n_m, v->primary_kz_n_m};
    double cc[3] = {v->primary_cx_n_s_m, v->primary_cy_n_s_m, v->primary_cz_n_s_m};
    memcpy(c->k, kk, sizeof kk), memcpy(c->c, cc, sizeof cc);
  }
  for (int i = 0; i < 2; i++)
    for (int sd = 0; sd < 2; sd++) {
      conn *c = &w->cn[NW + 2 * i + sd];
      double s = side_sign(sd) * v->half_secondary_span_m;
      c->upper = point(I_CAR, K_BODY, bogie_offset(v, i), s, v->car_cg_above_secondary_m);
      c->lower = point(I_BOGIE + 5 * i, K_BODY, 0, s, -v->secondary_above_bogie_cg_m);
      double kk[3] = {v->secondary_kx_n_m, v->secondary_ky_n_m, v->secondary_kz_n_m};
      double cc[3] = {v->secondary_cx_n_s_m, v->secondary_cy_n_s_m, v->secondary_cz_n_s_m};
      memcpy(c->k, kk, sizeof kk), memcpy(c->c, cc, sizeof cc);
    }
  w->ncn = NCONN;
}

/* Vehicle frame <-> bearing frame of box k (an orthogonal involution, file opening). */
static void to_bearing(int k, const double d[3], double b[3]) {
  double sg = side_sign(k % 2);
  b[0] = sg * d[1], b[1] = sg * d[0], b[2] = -d[2];
}

/* Static spring forces (symmetric car, no irregularity): per secondary spring, per primary
 * spring, per bearing, per wheel. */
typedef struct static_loads {
  double secondary, primary, bearing, wheel;
} static_loads;

static void car_loads(const dyn_vehicle_params *v, static_loads *s) {
  double g = v->gravity_m_s2;
  s->secondary = v->car_mass_kg * g / 4;
  s->primary = (2 * s->secondary + v->bogie_mass_kg * g) / 4;
  s->bearing = s->primary + v->axle_box_mass_kg * g;
  s->wheel = s->bearing + 0.5 * v->wheelset_mass_kg * g;
}

/* ---- flexible wheelset (dyn_flexws.c) ---------------------------------------------- */

/* One point's modal table from the beam's mode values at point ip, height h below the axis. */
static void flex_point(const dyn_beam_modes *m, int ip, double h, int q0, int n, flex_pt *f) {
  memset(f, 0, sizeof *f);
  f->q0 = q0, f->n = n;
  for (int i = 0; i < n; i++) {
    f->z[i] = f->x[i] = m->w[ip][i];
    f->y[i] = -h * m->slope[ip][i];
    f->mz[i] = -m->slope[ip][i];
  }
}

/* The modes of dyn_flexws_beam and the modal DOFs appended to the state (unit modal mass). */
static int flex_build(dyn_ws *w, const dyn_model_params *p, hb_error *err) {
  int n = p->wheelset_modes;
  w->i_flex = -1, w->nflex = 0;
  if (n == 0) return HB_OK;
  dyn_beam b;
  dyn_beam_modes m;
  HB_CALL(dyn_flexws_beam(&p->flexws, w->b0, p->vehicle.half_primary_span_m, 1, &b, err));
  HB_CALL(dyn_beam_modes_solve(&b, n, &m, err));
  w->i_flex = w->ndof, w->nflex = n;
  w->ndof += 2 * n * NWS;
  for (int i = 0; i < n; i++) {
    double om = 2 * HB_PI * m.freq_hz[i];
    w->flex_hz[i] = m.freq_hz[i];
    w->flex_w2[i] = om * om;
    w->flex_c[i] = 2 * p->flexws.damping_ratio * om;
  }
  for (int k = 0; k < NW; k++) {
    int q0 = w->i_flex + 2 * n * (k / 2), sd = k % 2; /* points 0, 1: contacts; 2, 3: journals */
    flex_point(&m, sd, p->vehicle.wheel_radius_m, q0, n, &w->fc[k]);
    flex_point(&m, 2 + sd, 0, q0, n, &w->fj[k]);
  }
  return HB_OK;
}

/* Modal stiffness and damping into f; the strain energy into w->e_flex. */
static void flex_forces(dyn_ws *w, const double *x, const double *xd, double *f) {
  double e = 0;
  for (int j = 0; j < NWS; j++)
    for (int i = 0; i < 2 * w->nflex; i++) {
      int d = w->i_flex + 2 * w->nflex * j + i, m = i % w->nflex;
      f[d] -= w->flex_w2[m] * x[d] + w->flex_c[m] * xd[d];
      e += 0.5 * w->flex_w2[m] * x[d] * x[d];
    }
  w->e_flex = e;
}

/* ---- workspace --------------------------------------------------------------------- */

static void ws_free(dyn_ws *w) {
  free(w->x), free(w->v), free(w->a), free(w->a_prev), free(w->minv);
  for (int c = 0; c < DYN_IRR_NCOMP; c++) free(w->irr[c]);
  free(w->psi), free(w->q);
  dyn_track_destroy(&w->track);
  memset(w, 0, sizeof *w);
}

static int ws_alloc(dyn_ws *w, const dyn_bearing_params *b, hb_error *err) {
  size_t nd = (size_t)w->ndof, z = (size_t)b->rollers_per_row;
  w->x = hb_calloc(nd, sizeof(double), err);
  w->v = hb_calloc(nd, sizeof(double), err);
  w->a = hb_calloc(nd, sizeof(double), err);
  w->a_prev = hb_calloc(nd, sizeof(double), err);
  w->minv = hb_calloc(nd, sizeof(double), err);
  w->psi = hb_calloc(NW * z, sizeof(double), err);
  w->q = hb_calloc(NW * z * (size_t)b->rows, sizeof(double), err);
  if (!w->x || !w->v || !w->a || !w->a_prev || !w->minv || !w->psi || !w->q) return HB_ERR_MEM;
  return HB_OK;
}

static void ws_masses(dyn_ws *w, const dyn_vehicle_params *v) {
  double car[5] = {v->car_mass_kg, v->car_mass_kg, v->car_roll_inertia_kg_m2,
                   v->car_yaw_inertia_kg_m2, v->car_pitch_inertia_kg_m2};
  double bogie[5] = {v->bogie_mass_kg, v->bogie_mass_kg, v->bogie_roll_inertia_kg_m2,
                     v->bogie_yaw_inertia_kg_m2, v->bogie_pitch_inertia_kg_m2};
  double ws[4] = {v->wheelset_mass_kg, v->wheelset_mass_kg, v->wheelset_roll_inertia_kg_m2,
                  v->wheelset_yaw_inertia_kg_m2};
  for (int d = 0; d < 5; d++) {
    w->minv[I_CAR + d] = 1 / car[d];
    w->minv[I_BOGIE + d] = w->minv[I_BOGIE + 5 + d] = 1 / bogie[d];
  }
  for (int j = 0; j < NWS; j++)
    for (int d = 0; d < 4; d++) w->minv[I_WS + 4 * j + d] = 1 / ws[d];
  for (int k = 0; k < 3 * NW; k++) w->minv[I_BOX + k] = 1 / v->axle_box_mass_kg;
  dyn_track_inverse_mass(w->track, w->minv + NV);
  for (int i = 0; i < 2 * w->nflex * NWS; i++) w->minv[w->i_flex + i] = 1; /* unit modal mass */
  w->unit_lo = w->unit_hi = NV; /* the modal coordinates' unit masses need no scaling */
  while (w->unit_hi < w->ndof && w->minv[w->unit_hi] == 1) w->unit_hi++;
}

static int ws_build(dyn_ws *w, const dyn_model_params *p, const dyn_model_opts *o, hb_error *err) {
  const dyn_vehicle_params *v = &p->vehicle;
  double vehicle_len = 2 * (v->half_bogie_spacing_m + v->half_wheelbase_m);
  double need = 2 * p->track.margin_m + vehicle_len + o->run_in_m + o->distance_m;
  HB_CALL(dyn_track_create(&p->track, need, &w->track, err));
  dyn_track_get_sizes(w->track, &w->ts);
  w->ndof = NV + w->ts.ndof;
  w->i_drv = -1;
  if (p->use_drive) w->i_drv = w->ndof, w->ndof += ND * NWS;
  w->b0 = p->track.contact_half_distance_m;
  HB_CALL(flex_build(w, p, err));
  w->z = p->bearing.rollers_per_row;
  w->speed = o->speed_m_s;
  w->omega_cage = dyn_bearing_cage_speed(&p->bearing, o->speed_m_s / v->wheel_radius_m);
  w->x0_car = p->track.margin_m + 0.5 * vehicle_len;
  w->re_m = sqrt(v->wheel_radius_m * v->rail_head_radius_m);
  HB_CALL(ws_alloc(w, &p->bearing, err));
  for (int k = 0; k < NW; k++) w->side[k] = k % 2;
  build_connections(w, v);
  ws_masses(w, v);
  if (p->use_drive) drive_build(w, p);
  return HB_OK;
}

static int ws_irregularity(dyn_ws *w, const dyn_model_params *p, hb_error *err) {
  if (!p->use_irregularity) return HB_OK;
  w->n_irr = (hb_int)ceil(w->ts.length_m / IRR_DS_M) + 2;
  for (int c = 0; c < DYN_IRR_NCOMP; c++) {
    w->irr[c] = hb_calloc((size_t)w->n_irr, sizeof(double), err);
    if (!w->irr[c]) return HB_ERR_MEM;
  }
  if (dyn_irr_synthesize(&p->irr, IRR_DS_M, w->n_irr, w->irr, err) < 0)
    return hb_error_prefix(err, "model: irregularity");
  return HB_OK;
}

/* Irregularity components at x (linear between samples; 0 when off). */
static void irr_at(const dyn_ws *w, double x, double out[DYN_IRR_NCOMP]) {
  if (!w->irr[0]) {
    memset(out, 0, DYN_IRR_NCOMP * sizeof *out);
    return;
  }
  double s = x / IRR_DS_M;
  hb_int i = (hb_int)floor(s);
  double f = s - (double)i;
  if (i < 0) i = 0, f = 0;
  if (i >= w->n_irr - 1) i = w->n_irr - 2, f = 1;
  for (int c = 0; c < DYN_IRR_NCOMP; c++) out[c] = (1 - f) * w->irr[c][i] + f * w->irr[c][i + 1];
}

/* ---- forces ------------------------------------------------------------------------ */

static void suspension_forces(dyn_ws *w, const double *x, const double *xd, double *f) {
  double e_spring = 0;
  for (int n = 0; n < w->ncn; n++) {
    const conn *c = &w->cn[n];
    double du[3], dl[3], vu[3], vl[3], F[3];
    pt_disp(&c->upper, x, du), pt_disp(&c->lower, x, dl);
    pt_disp(&c->upper, xd, vu), pt_disp(&c->lower, xd, vl);
    for (int d = 0; d < 3; d++) {
      double e = du[d] - dl[d];
      F[d] = -(c->k[d] * e + c->c[d] * (vu[d] - vl[d]));
      e_spring += 0.5 * c->k[d] * e * e;
    }
    pt_force(&c->upper, F, f);
    for (int d = 0; d < 3; d++) F[d] = -F[d];
    pt_force(&c->lower, F, f);
  }
  w->e_spring = e_spring;
}

/* Two-stage damper force for velocity u (c up to the blow-off force, then c2). */
static double yaw_damper_force(const dyn_vehicle_params *v, double u) {
  double c = v->yaw_damper_c_n_s_m, fb = v->yaw_damper_blowoff_n, au = fabs(u);
  if (!(fb > 0) || c * au <= fb) return c * u;
  double f = fb + v->yaw_damper_c2_n_s_m * (au - fb / c);
  return u > 0 ? f : -f;
}

/* Yaw dampers 2 i + side between bogie i and the car, longitudinal, at the secondary's
 * heights (dissipative: no energy term). */
static void yaw_damper_forces(const dyn_vehicle_params *v, const double *xd, double *f) {
  if (!(v->yaw_damper_c_n_s_m > 0)) return;
  for (int i = 0; i < 2; i++)
    for (int sd = 0; sd < 2; sd++) {
      double s = side_sign(sd) * v->half_yaw_damper_span_m, vu[3], vl[3];
      body_pt up = point(I_CAR, K_BODY, bogie_offset(v, i), s, v->car_cg_above_secondary_m);
      body_pt lo = point(I_BOGIE + 5 * i, K_BODY, 0, s, -v->secondary_above_bogie_cg_m);
      pt_disp(&up, xd, vu), pt_disp(&lo, xd, vl);
      double F[3] = {-yaw_damper_force(v, vu[0] - vl[0]), 0, 0};
      pt_force(&up, F, f);
      F[0] = -F[0];
      pt_force(&lo, F, f);
    }
}

/* |(F_y, F_z)| (sqrt, not hypot: bearing forces are far from overflow, hypot is slower) */
static double radial(const double f[3]) { return sqrt(f[1] * f[1] + f[2] * f[2]); }

/* Bearing damping of seed 003 eq. (4): each row that has a roller in contact adds
 * -C_a v to the force on the journal, v the journal's velocity relative to the box in the
 * bearing frame (radial y, z and axial x alike); its power C_a |v|^2 is dissipated in the
 * row's contacts. Returns the power of the rows (W) into p_row. */
static void bearing_damping(const dyn_bearing_params *b, const dyn_bearing_load *ld,
                            const double vel[3], double force[3], double p_row[2]) {
  double c = b->damping_n_s_m, v2 = vel[0] * vel[0] + vel[1] * vel[1] + vel[2] * vel[2];
  for (int r = 0; r < 2; r++) {
    p_row[r] = 0;
    if (!(c > 0) || r >= b->rows || ld->n_contact[r] == 0) continue;
    for (int a = 0; a < 3; a++) force[a] -= c * vel[a];
    p_row[r] = c * v2;
  }
}

/* Bearing k at time t: roller loads into ws, force between journal and box into f. */
static void bearing_forces(dyn_ws *w, const dyn_model_params *p, double t, const double *x,
                           const double *xd, double *f) {
  const dyn_bearing_params *b = &p->bearing;
  double e = 0;
  for (int k = 0; k < NW; k++) {
    body_pt jp = journal_pt(w, &p->vehicle, k), bp = box_pt(k);
    double dw[3], db[3], d[3], disp[3], F[3], vw[3], vb[3], vel[3];
    pt_disp(&jp, x, dw), pt_disp(&bp, x, db);
    for (int a = 0; a < 3; a++) d[a] = dw[a] - db[a];
    to_bearing(k, d, disp);
    pt_disp(&jp, xd, vw), pt_disp(&bp, xd, vb);
    for (int a = 0; a < 3; a++) d[a] = vw[a] - vb[a];
    to_bearing(k, d, vel);
    dyn_bearing_load ld;
    double shift = side_sign(k % 2) * w->omega_cage * t; /* seed 002 eq. (6) */
    double shaft = side_sign(k % 2) * w->speed / p->vehicle.wheel_radius_m * t;
    dyn_bearing_contact_fault(b, k == p->fault_box ? &p->fault : NULL, shift, shaft, disp,
                              w->q + (size_t)k * w->z * b->rows, w->psi + (size_t)k * w->z, &ld);
    bearing_damping(b, &ld, vel, ld.force, w->p_damp[k]);
    to_bearing(k, ld.force, F);
    pt_force(&jp, F, f);
    for (int a = 0; a < 3; a++) F[a] = -F[a];
    pt_force(&bp, F, f);
    w->f_brg[k] = radial(ld.force);
    w->q_max[k] = ld.q_max;
    for (int r = 0; r < 2; r++) {
      w->row_rad[k][r] = radial(ld.row_force[r]);
      w->row_ax[k][r] = ld.row_force[r][0];
    }
    e += ld.energy_j;
  }
  w->e_bearing = e;
}

/* Rail state under the wheels at time t (also sets the track's contact points). */
static void rail_state(dyn_ws *w, const dyn_model_params *p, double t, const double *x,
                       const double *xd) {
  for (int k = 0; k < NW; k++)
    w->xw[k] = w->x0_car + w->speed * t + wheelset_offset(&p->vehicle, k / 2);
  dyn_track_set_points(w->track, NW, w->xw, w->side);
  dyn_track_point_state(w->track, x + NV, xd + NV, w->zr, w->yr, w->phir, w->zrd, w->yrd,
                        w->phird);
}

/* Geometry of contact k (file opening): y_rel, compression dZ, g = d dZ / d y_rel. */
typedef struct contact_geo {
  double y_rel, dz, g;
  double d[3], dv[3]; /* contact point displacement and velocity on the wheelset */
} contact_geo;

static void contact_geometry(const dyn_ws *w, const dyn_model_params *p, int k, double t,
                             const double *x, const double *xd, contact_geo *c) {
  const dyn_vehicle_params *v = &p->vehicle;
  double sg = side_sign(k % 2), irr[DYN_IRR_NCOMP], dr = 0;
  body_pt cp = contact_pt(w, v, k);
  pt_disp(&cp, x, c->d), pt_disp(&cp, xd, c->dv);
  irr_at(w, w->xw[k], irr);
  if (p->use_defects)
    dyn_wheel_radius_dev(&p->wheel[k], w->speed * t / v->wheel_radius_m, &dr, NULL);
  double y_head = w->yr[k] + RAIL_CONTACT_ABOVE_SC_M * w->phir[k];
  c->y_rel = c->d[1] - y_head - (irr[DYN_IRR_ALIGNMENT] + 0.5 * sg * irr[DYN_IRR_GAUGE]);
  double eps_b0 = v->contact_angle_param / w->b0;
  c->dz = c->d[2] - w->zr[k] - (irr[DYN_IRR_VERTICAL] + 0.5 * sg * irr[DYN_IRR_CROSS_LEVEL]) +
          sg * v->conicity * c->y_rel + 0.5 * eps_b0 * c->y_rel * c->y_rel + dr;
  c->g = sg * v->conicity + eps_b0 * c->y_rel;
}

/* Kalker creep forces on the wheel at contact k (seed 002 eqs. (11)-(12)). */
static void creep_forces(const dyn_ws *w, const dyn_model_params *p, int k, const double *x,
                         const double *xd, const contact_geo *c, double p_n, double F[3],
                         double *mz) {
  const dyn_vehicle_params *v = &p->vehicle;
  F[0] = F[1] = *mz = 0;
  if (!p->use_creep || !(p_n > 0)) return;
  double sg = side_sign(k % 2), r0 = v->wheel_radius_m, V = w->speed;
  const double *qw = xd + I_WS + 4 * (k / 2);
  double xi_x = c->dv[0] / V - sg * v->conicity * c->y_rel / r0;
  double xi_y = c->dv[1] / V - x[I_WS + 4 * (k / 2) + 3];
  double xi_sp = qw[3] / V - sg * atan(sg * c->g) / r0;
  dyn_contact ct;
  dyn_contact_circular(p_n, w->re_m, RAIL_YOUNG_PA, RAIL_POISSON, v->friction_coefficient, &ct);
  dyn_creep_forces(&ct, xi_x, xi_y, xi_sp, &F[0], &F[1], mz);
}

/* Wheel–rail contact forces into f (wheelsets) and the rail loads fz, fy, mx. */
static void wheel_rail_forces(dyn_ws *w, const dyn_model_params *p, double t, const double *x,
                              const double *xd, double *f) {
  const dyn_vehicle_params *v = &p->vehicle;
  double g = dyn_hertz_g(v->tread, v->wheel_radius_m), e = 0;
  for (int k = 0; k < NW; k++) {
    contact_geo c;
    contact_geometry(w, p, k, t, x, xd, &c);
    double sg = side_sign(k % 2), P = dyn_hertz_force(c.dz, g, NULL);
    double F[3] = {0, -P * c.g, -P}, mz = 0, pen = sg * c.y_rel - v->flange_clearance_m;
    e += 0.4 * P * (c.dz > 0 ? c.dz : 0); /* integral of (dZ/G)^(3/2) */
    if (pen > 0) {
      F[1] -= sg * v->flange_k_n_m * pen;
      e += 0.5 * v->flange_k_n_m * pen * pen;
    }
    double Fc[3];
    creep_forces(w, p, k, x, xd, &c, P, Fc, &mz);
    F[0] += Fc[0], F[1] += Fc[1];
    w->f_creep_x[k] = Fc[0];
    body_pt cp = contact_pt(w, v, k);
    pt_force(&cp, F, f);
    f[I_WS + 4 * (k / 2) + 3] += mz;
    for (int i = 0; cp.fx && i < cp.fx->n; i++) f[cp.fx->q0 + cp.fx->n + i] += cp.fx->mz[i] * mz;
    w->p_wr[k] = P;
    w->f_lat[k] = F[1];
    w->fz[k] = P;
    w->fy[k] = -F[1];
    w->mx[k] = RAIL_CONTACT_ABOVE_SC_M * w->fy[k];
  }
  w->e_contact = e;
}

static void body_forces(const dyn_model_params *p, double *f) {
  const dyn_vehicle_params *v = &p->vehicle;
  double g = v->gravity_m_s2;
  f[I_CAR + 1] += v->car_mass_kg * g;
  f[I_CAR] += p->car_lateral_force_n;
  for (int i = 0; i < 2; i++) f[I_BOGIE + 5 * i + 1] += v->bogie_mass_kg * g;
  for (int j = 0; j < NWS; j++) f[I_WS + 4 * j + 1] += v->wheelset_mass_kg * g;
  for (int k = 0; k < NW; k++) f[I_BOX + 3 * k + 2] += v->axle_box_mass_kg * g;
}

/* a = M^-1 f(t, x, v): the whole right-hand side, no allocation. */
static void accelerations(dyn_ws *w, const dyn_model_params *p, double t) {
  double *f = w->a;
  memset(f, 0, (size_t)w->ndof * sizeof *f);
  body_forces(p, f);
  suspension_forces(w, w->x, w->v, f);
  yaw_damper_forces(&p->vehicle, w->v, f);
  bearing_forces(w, p, t, w->x, w->v, f);
  rail_state(w, p, t, w->x, w->v);
  wheel_rail_forces(w, p, t, w->x, w->v, f);
  if (p->use_drive) {
    drive_gravity(w, p, f);
    drive_forces(w, p, t, w->x, w->v, f);
  }
  if (w->nflex) flex_forces(w, w->x, w->v, f);
  dyn_track_forces(w->track, w->x + NV, w->v + NV, w->fz, w->fy, w->mx, f + NV);
  for (int i = 0; i < w->unit_lo; i++) f[i] *= w->minv[i];
  for (int i = w->unit_hi; i < w->ndof; i++) f[i] *= w->minv[i];
}

/* ---- static equilibrium ------------------------------------------------------------ */

/* Least-squares plane z = z0 + s phi + a beta through n points (a, s symmetric: exact when
 * the points are coplanar). */
static void fit_body(const double *a, const double *s, const double *z, int n, double *q) {
  double z0 = 0, sa = 0, ss = 0, za = 0, zs = 0;
  for (int i = 0; i < n; i++) z0 += z[i] / n;
  for (int i = 0; i < n; i++) sa += a[i] * a[i], ss += s[i] * s[i];
  for (int i = 0; i < n; i++) za += a[i] * (z[i] - z0), zs += s[i] * (z[i] - z0);
  q[1] = z0, q[2] = zs / ss, q[4] = za / sa;
}

/* Static loads of every box and wheel: the car's weight on the four secondary springs, each
 * bogie on its four equal primary springs as a rigid body (their forces follow from its
 * vertical load, roll and pitch moments, so the compressions are coplanar and the bogie's
 * fit below is exact), the box weight, the wheelset's own and its drive's loads shared by
 * the wheels by the lever rule. Without a drive every box and wheel gets car_loads' values
 * bit for bit. */
typedef struct box_static {
  double primary[NW];   /* primary spring force, N (up on the bogie) */
  double bearing[NW];   /* vertical load the journal carries, N */
  double traction[NW];  /* longitudinal force the box holds the journal back with, N */
  double wheel[NW];     /* wheel load, N */
  drive_static drive;
} box_static;

static void bogie_primary(const dyn_ws *w, const dyn_model_params *p, const static_loads *s,
                          const box_static *b, int i, double P[4]) {
  const dyn_vehicle_params *v = &p->vehicle;
  double z = 2 * s->secondary + v->bogie_mass_kg * v->gravity_m_s2, roll = 0, pitch = 0;
  for (int jj = 0; p->use_drive && jj < 2; jj++) {
    int j = 2 * i + jj;
    for (int m = 0; m < 2; m++) {
      const body_pt *q = &b->drive.bogie_pt[j][m];
      double f = b->drive.bogie_fz[j][m];
      z += f, roll += q->s * f, pitch += q->a * f;
    }
    pitch += b->drive.bogie_moment[j];
    pitch -= v->bogie_cg_above_axle_m * b->drive.traction_n[j]; /* primary x forces, -h F_x */
  }
  double d = v->half_primary_span_m, l = v->half_wheelbase_m;
  for (int n = 0; n < 4; n++) {
    const conn *c = &w->cn[4 * i + n];
    P[n] = z / 4;
    if (p->use_drive) P[n] += roll * c->upper.s / (4 * d * d) + pitch * c->upper.a / (4 * l * l);
  }
}

static void box_loads(const dyn_ws *w, const dyn_model_params *p, const static_loads *s,
                      box_static *b) {
  const dyn_vehicle_params *v = &p->vehicle;
  double g = v->gravity_m_s2, b0 = w->b0, d = v->half_primary_span_m;
  memset(b, 0, sizeof *b);
  if (p->use_drive) drive_static_loads(w, p, &b->drive);
  for (int i = 0; i < 2; i++) {
    double P[4];
    bogie_primary(w, p, s, b, i, P);
    for (int n = 0; n < 4; n++) {
      int k = 4 * i + n;
      b->primary[k] = P[n];
      b->bearing[k] = P[n] + v->axle_box_mass_kg * g;
      b->traction[k] = p->use_drive ? 0.5 * b->drive.traction_n[k / 2] : 0;
    }
  }
  for (int j = 0; j < NWS; j++) {
    double fl = b->bearing[2 * j], fr = b->bearing[2 * j + 1], lever = (b0 - d) / (2 * b0);
    b->wheel[2 * j] = fl + 0.5 * v->wheelset_mass_kg * g + (fr - fl) * lever;
    b->wheel[2 * j + 1] = fr + 0.5 * v->wheelset_mass_kg * g + (fl - fr) * lever;
    if (!p->use_drive) continue;
    double f = b->drive.axle_fz[j], sg = w->dg.s_gear; /* a force at s: shares (b0 -+ s)/2b0 */
    b->wheel[2 * j] += f * (b0 - sg) / (2 * b0);
    b->wheel[2 * j + 1] += f * (b0 + sg) / (2 * b0);
  }
}

/* Both rails under the static wheel loads, with the lateral (spreading) components of the
 * normal forces at y_rel = 0. */
static int static_track(dyn_ws *w, const dyn_model_params *p, const box_static *b,
                        hb_error *err) {
  for (int k = 0; k < NW; k++) {
    w->fz[k] = b->wheel[k];
    w->fy[k] = b->wheel[k] * side_sign(k % 2) * p->vehicle.conicity;
    w->mx[k] = RAIL_CONTACT_ABOVE_SC_M * w->fy[k];
  }
  rail_state(w, p, 0.0, w->x, w->v); /* sets the points */
  HB_CALL(dyn_track_static(w->track, w->fz, w->fy, w->mx, w->x + NV, err));
  rail_state(w, p, 0.0, w->x, w->v);
  return HB_OK;
}

/* Wheelset j's z and roll so that each wheel carries its static load (y, psi set). */
static void static_wheelset(dyn_ws *w, const dyn_model_params *p, int j, const double p_wheel[2]) {
  double g = dyn_hertz_g(p->vehicle.tread, p->vehicle.wheel_radius_m);
  double want[2] = {dyn_hertz_compression(p_wheel[0], g), dyn_hertz_compression(p_wheel[1], g)};
  double *q = w->x + I_WS + 4 * j;
  for (int it = 0; it < 4; it++) { /* roll enters y_rel through the contact height */
    double dz[2];
    for (int sd = 0; sd < 2; sd++) {
      contact_geo c;
      contact_geometry(w, p, 2 * j + sd, 0.0, w->x, w->v, &c);
      dz[sd] = c.dz;
    }
    double d0 = want[0] - dz[0], d1 = want[1] - dz[1]; /* changes of dZ, left and right */
    q[1] += 0.5 * (d0 + d1);
    q[2] += (d1 - d0) / (2 * w->b0);
  }
}

/* Box k at the journal less the bearing's static deflection under its loads. */
static int static_box(dyn_ws *w, const dyn_model_params *p, const box_static *b, int k,
                      hb_error *err) {
  double fext[3] = {0, side_sign(k % 2) * b->traction[k], b->bearing[k]}, db[3], dv[3];
  dyn_bearing_static bs;
  HB_CALL(dyn_bearing_solve_static(&p->bearing, NULL, fext, NULL, &bs, err));
  if (!bs.converged)
    return hb_fail(err, HB_ERR_NUMERIC, "model: static bearing solve did not converge");
  body_pt jp = journal_pt(w, &p->vehicle, k);
  pt_disp(&jp, w->x, db);
  to_bearing(k, bs.disp, dv); /* the map is its own inverse */
  for (int a = 0; a < 3; a++) w->x[I_BOX + 3 * k + a] = db[a] - dv[a];
  return HB_OK;
}

/* A driven wheelset and its boxes moved forward so that the primary x springs hold the
 * traction: box x = bogie point x + T / k_x (the spring pulls the box back by T). */
static void static_traction_shift(dyn_ws *w, const dyn_model_params *p, const box_static *b,
                                  int j) {
  double shift = 0;
  for (int sd = 0; sd < 2; sd++) {
    int k = 2 * j + sd;
    double du[3];
    pt_disp(&w->cn[k].upper, w->x, du);
    shift += 0.5 * (du[0] + b->traction[k] / p->vehicle.primary_kx_n_m - w->x[I_BOX + 3 * k]);
  }
  w->x[w->i_drv + ND * j + D_X] += shift;
  for (int sd = 0; sd < 2; sd++) w->x[I_BOX + 3 * (2 * j + sd)] += shift;
}

/* Longitudinal creep force of wheelset j's two wheels at the static loads and the state. */
static double creep_x(const dyn_ws *w, const dyn_model_params *p, const box_static *b, int j) {
  double fx = 0;
  for (int sd = 0; sd < 2; sd++) {
    int k = 2 * j + sd;
    contact_geo c;
    double F[3], mz;
    contact_geometry(w, p, k, 0.0, w->x, w->v, &c);
    creep_forces(w, p, k, w->x, w->v, &c, b->wheel[k], F, &mz);
    fx += F[0];
  }
  return fx;
}

/* A driven wheelset spins faster than it rolls by the creep that carries the traction
 * (bisection on the spin rate, the creep force increasing with it); pinion and rotor turn
 * with it at the gear ratio, so the mesh keeps its static deflection. */
static void static_spin(dyn_ws *w, const dyn_model_params *p, const box_static *b, int j) {
  double want = b->drive.traction_n[j], *v = w->v + w->i_drv + ND * j;
  double lo = 0, hi = want >= 0 ? 1e-3 : -1e-3;
  if (want == 0 || !p->use_creep) return;
  for (int it = 0; it < 60; it++) { /* bracket: |F| grows with |rate| up to saturation */
    v[D_SPIN] = hi;
    if (fabs(creep_x(w, p, b, j)) >= fabs(want)) break;
    lo = hi, hi *= 2;
  }
  for (int it = 0; it < 80; it++) {
    v[D_SPIN] = 0.5 * (lo + hi);
    if (fabs(creep_x(w, p, b, j)) < fabs(want)) lo = v[D_SPIN];
    else hi = v[D_SPIN];
  }
  v[D_SPIN] = 0.5 * (lo + hi);
  v[D_PINION] = v[D_ROTOR] = -w->dg.r_g / w->dg.r_p * v[D_SPIN];
}

/* The modal coordinates at rest under the static loads, q = Q / omega^2: at contact k the
 * rail's force on the wheel (longitudinal creep carrying the traction, the lateral component
 * -P g of the normal force at y_rel = 0, -P vertical), at journal k the box's (holding the
 * traction back, pressing down). Gravity does no work on a flexible mode: 1^T M phi = 0,
 * the modes being mass-orthogonal to the rigid translation. */
static void flex_static(dyn_ws *w, const dyn_model_params *p, const box_static *b) {
  const dyn_vehicle_params *v = &p->vehicle;
  for (int k = 0; w->nflex && k < NW; k++) {
    double sg = side_sign(k % 2), P = b->wheel[k], drive = p->use_drive ? b->traction[k] : 0;
    double Fc[3] = {drive, -P * sg * v->conicity, -P}, Fj[3] = {-drive, 0, b->bearing[k]};
    body_pt cp = contact_pt(w, v, k), jp = journal_pt(w, v, k);
    double *f = w->a; /* scratch: the accelerations are computed after the static state */
    memset(f, 0, (size_t)w->ndof * sizeof *f);
    pt_force(&cp, Fc, f), pt_force(&jp, Fj, f);
    for (int i = 0; i < 2 * w->nflex; i++) {
      int d = cp.fx->q0 + i;
      w->x[d] += f[d] / w->flex_w2[i % w->nflex];
    }
  }
  memset(w->a, 0, (size_t)w->ndof * sizeof *w->a);
}

/* Boxes from the journals and the static bearing solutions; bogies and car from the
 * compressed primary and secondary springs (bottom-up); the drive train last. */
static int static_vehicle(dyn_ws *w, const dyn_model_params *p, const static_loads *s,
                          const box_static *b, hb_error *err) {
  const dyn_vehicle_params *v = &p->vehicle;
  flex_static(w, p, b);
  for (int j = 0; j < NWS; j++) {
    w->x[I_WS + 4 * j] = p->wheelset_y0_m[j];
    static_wheelset(w, p, j, b->wheel + 2 * j);
  }
  for (int k = 0; k < NW; k++) HB_CALL(static_box(w, p, b, k, err));
  for (int i = 0; i < 2; i++) { /* bogie i: primary points at box + compression */
    double a[4], sd[4], z[4];
    for (int n = 0; n < 4; n++) {
      const conn *c = &w->cn[4 * i + n];
      a[n] = c->upper.a, sd[n] = c->upper.s;
      z[n] = w->x[I_BOX + 3 * (4 * i + n) + 2] + b->primary[4 * i + n] / v->primary_kz_n_m;
    }
    fit_body(a, sd, z, 4, w->x + I_BOGIE + 5 * i);
  }
  for (int j = 0; p->use_drive && j < NWS; j++) static_traction_shift(w, p, b, j);
  double a[4], sd[4], z[4];
  for (int n = 0; n < 4; n++) { /* car: secondary points at bogie point + compression */
    const conn *c = &w->cn[NW + n];
    double dl[3];
    pt_disp(&c->lower, w->x, dl);
    a[n] = c->upper.a, sd[n] = c->upper.s;
    z[n] = dl[2] + s->secondary / v->secondary_kz_n_m;
  }
  fit_body(a, sd, z, 4, w->x + I_CAR);
  if (p->use_drive) drive_static_state(w, p, &b->drive);
  for (int j = 0; p->use_drive && j < NWS; j++) static_spin(w, p, b, j);
  return HB_OK;
}

static int static_equilibrium(dyn_ws *w, const dyn_model_params *p, hb_error *err) {
  static_loads s;
  car_loads(&p->vehicle, &s);
  memset(w->x, 0, (size_t)w->ndof * sizeof *w->x);
  memset(w->v, 0, (size_t)w->ndof * sizeof *w->v);
  box_static *b = hb_calloc(1, sizeof *b, err);
  if (!b) return HB_ERR_MEM;
  box_loads(w, p, &s, b);
  int rc = static_track(w, p, b, err);
  if (rc == HB_OK) rc = static_vehicle(w, p, &s, b, err);
  free(b);
  return rc;
}

/* ---- time step --------------------------------------------------------------------- */

/* Bearing stiffness (vertical and longitudinal, N/m) at OVERLOAD x the static load. */
static void bearing_stiffness(const dyn_model_params *p, double load, double *kv, double *kl) {
  double fext[3] = {0, 0, OVERLOAD * load};
  dyn_bearing_static bs;
  *kv = *kl = 0;
  if (dyn_bearing_solve_static(&p->bearing, NULL, fext, NULL, &bs, NULL) == HB_OK)
    *kv = -bs.load.jac[2][2], *kl = -bs.load.jac[1][1];
}

/* Creep damping per wheel, N s/m: f22 / V at the overloaded wheel (largest coefficient). */
static double creep_damping(const dyn_ws *w, const dyn_model_params *p, double p_wheel) {
  if (!p->use_creep) return 0;
  dyn_contact ct;
  dyn_contact_circular(OVERLOAD * p_wheel, w->re_m, RAIL_YOUNG_PA, RAIL_POISSON, 1, &ct);
  double f11 = ct.shear_modulus_pa * ct.a_m * ct.b_m * 4.336; /* C11, REFERENCE §3 */
  return f11 / w->speed;
}

static void time_step(const dyn_ws *w, const dyn_model_params *p, dyn_model_info *info) {
  const dyn_vehicle_params *v = &p->vehicle;
  static_loads s;
  car_loads(v, &s);
  double g = dyn_hertz_g(v->tread, v->wheel_radius_m), kh, kbv, kbl;
  dyn_hertz_force(dyn_hertz_compression(OVERLOAD * s.wheel, g), g, &kh);
  bearing_stiffness(p, s.bearing, &kbv, &kbl);
  double b0 = w->b0, dw = v->half_primary_span_m, c = creep_damping(w, p, s.wheel);
  double kp = fmax(v->primary_kx_n_m, fmax(v->primary_ky_n_m, v->primary_kz_n_m));
  double r0 = v->wheel_radius_m, c_spin = 0; /* creep on a driven wheelset's spin */
  if (p->use_drive)
    c_spin = 2 * c * r0 * r0 / (p->drive.wheelset_spin_inertia_kg_m2 + p->drive.gear_inertia_kg_m2);
  double c_flex = 0, w2_flex = 0; /* modal coordinates: unit mass, the points' stiffnesses */
  for (int i = 0; i < w->nflex; i++) {
    double kv = w->flex_w2[i], kx = w->flex_w2[i], cm = 0; /* vertical, horizontal plane */
    for (int k = 0; k < 2; k++) {
      const flex_pt *fc = &w->fc[k], *fj = &w->fj[k];
      kv += kh * fc->z[i] * fc->z[i] + v->flange_k_n_m * fc->y[i] * fc->y[i] +
            kbv * fj->z[i] * fj->z[i];
      kx += fmax(kbv, kbl) * fj->x[i] * fj->x[i];
      cm += c * (fc->x[i] * fc->x[i] + fc->y[i] * fc->y[i]);
    }
    w2_flex = fmax(w2_flex, fmax(kv, kx));
    c_flex = fmax(c_flex, cm + w->flex_c[i]);
  }
  double w2[8] = {
      dyn_track_omega2_max(w->track, kh, v->flange_k_n_m),
      2 * (kh + kbv) / v->wheelset_mass_kg,
      2 * (kh * b0 * b0 + kbv * dw * dw) / v->wheelset_roll_inertia_kg_m2,
      2 * kbl * dw * dw / v->wheelset_yaw_inertia_kg_m2,
      (fmax(kbv, kbl) + kp) / v->axle_box_mass_kg,
      pow(2 * fmax(fmax(fmax(2 * c / v->wheelset_mass_kg,
                             2 * c * b0 * b0 / v->wheelset_yaw_inertia_kg_m2),
                        2 * c * r0 * r0 / v->wheelset_roll_inertia_kg_m2),
                   fmax(c_spin, c_flex)),
          2),
      p->use_drive ? drive_omega2_max(w, p) : 0,
      w2_flex};
  static const char *names[8] = {"rail modes", "wheel contact", "wheelset roll",
                                 "wheelset yaw", "axle box", "creep", "drive train",
                                 "wheelset bending"};
  int imax = 0;
  for (int i = 1; i < 8; i++)
    if (w2[i] > w2[imax]) imax = i;
  info->omega_max_rad_s = sqrt(w2[imax]);
  info->dt_s = p->dt_safety * 2 / info->omega_max_rad_s;
  info->dt_limit = names[imax];
  /* a roller crossing a bearing fault: at least FAULT_STEPS steps in the defect */
  double t_fault = p->fault.type ? dyn_bearing_fault_passage_s(&p->bearing, &p->fault,
                                                               w->speed / r0) : INFINITY;
  if (t_fault / FAULT_STEPS < info->dt_s)
    info->dt_s = t_fault / FAULT_STEPS, info->dt_limit = "bearing fault";
  if (p->dt_s > 0 && p->dt_s < info->dt_s) info->dt_s = p->dt_s, info->dt_limit = "given";
}

/* ---- energy ------------------------------------------------------------------------ */

/* Kinetic + elastic + gravity - work of the steady car force, at the state of the last
 * accelerations() call (whose force pass left the elastic terms in ws). */
static double total_energy(const dyn_ws *w, const dyn_model_params *p) {
  const dyn_vehicle_params *v = &p->vehicle;
  double e = 0, g = v->gravity_m_s2;
  for (int i = 0; i < w->ndof; i++) e += 0.5 * w->v[i] * w->v[i] / w->minv[i];
  e += w->e_spring + w->e_bearing + w->e_contact + dyn_track_potential(w->track, w->x + NV);
  e -= v->car_mass_kg * g * w->x[I_CAR + 1] + p->car_lateral_force_n * w->x[I_CAR];
  for (int i = 0; i < 2; i++) e -= v->bogie_mass_kg * g * w->x[I_BOGIE + 5 * i + 1];
  for (int j = 0; j < NWS; j++) e -= v->wheelset_mass_kg * g * w->x[I_WS + 4 * j + 1];
  for (int k = 0; k < NW; k++) e -= v->axle_box_mass_kg * g * w->x[I_BOX + 3 * k + 2];
  if (p->use_drive) e += w->e_drive + drive_gravity_energy(w, p);
  return e + w->e_flex;
}

/* ---- integration ------------------------------------------------------------------- */

/* The displacement and velocity update of Zhai's scheme (REFERENCE §7) over n DOFs. */
static void zhai_update(int n, double psi, double phi, double dt, double *restrict x,
                        double *restrict v, const double *restrict a,
                        const double *restrict a_prev) {
  double dt2 = dt * dt;
  for (int i = 0; i < n; i++) {
    double an = a[i], ap = a_prev[i];
    x[i] += v[i] * dt + (0.5 + psi) * an * dt2 - psi * ap * dt2;
    v[i] += (1 + phi) * an * dt - phi * ap * dt;
  }
}

/* Zhai's explicit step (REFERENCE §7); a holds A_n on entry and A_{n+1} on exit. */
static void zhai_step(dyn_ws *w, const dyn_model_params *p, double t, double dt, int first) {
  double psi = first ? 0 : 0.5, phi = first ? 0 : 0.5, *an = w->a;
  zhai_update(w->ndof, psi, phi, dt, w->x, w->v, w->a, w->a_prev);
  w->a = w->a_prev, w->a_prev = an; /* A_n becomes A-: swap the buffers, no copy */
  accelerations(w, p, t + dt);
}

static void fill_sample(const dyn_ws *w, const dyn_model_params *p, const dyn_model_opts *o,
                        double t_out, double t, dyn_model_sample *s) {
  int z = w->z;
  s->t_s = t_out;
  s->x_m = w->x0_car + w->speed * t;
  for (int k = 0; k < NW; k++) {
    s->bearing_force_n[k] = w->f_brg[k];
    for (int r = 0; r < 2; r++) s->row_radial_n[k][r] = w->row_rad[k][r];
    for (int r = 0; r < 2; r++) s->row_axial_n[k][r] = w->row_ax[k][r];
    for (int r = 0; r < 2; r++) s->row_damping_w[k][r] = w->p_damp[k][r];
    for (int r = 0; r < 2; r++) s->row_damping_j[k][r] = w->e_damp[k][r];
    s->roller_max_n[k] = w->q_max[k];
    s->roller_n[k] = w->q + (size_t)k * z * p->bearing.rows;
    s->psi_rad[k] = w->psi + (size_t)k * z;
    s->wheel_rail_n[k] = w->p_wr[k];
    s->wheel_rail_lateral_n[k] = w->f_lat[k];
    s->box_accel_m_s2[k] = w->a[I_BOX + 3 * k + 2];
    for (int d = 0; d < 3; d++) s->box_accel_xyz_m_s2[k][d] = w->a[I_BOX + 3 * k + d];
  }
  for (int j = 0; j < NWS; j++) {
    s->wheelset_y_m[j] = w->x[I_WS + 4 * j];
    s->wheelset_yaw_rad[j] = w->x[I_WS + 4 * j + 3];
  }
  s->car_accel_m_s2[0] = w->a[I_CAR];
  s->car_accel_m_s2[1] = w->a[I_CAR + 1];
  for (int j = 0; p->use_drive && j < NWS; j++) {
    double omega = w->dg.ratio * w->speed / p->vehicle.wheel_radius_m -
                   w->v[w->i_drv + ND * j + D_ROTOR]; /* the rotor turns in -theta */
    s->mesh_force_n[j] = w->mesh_f[j];
    s->motor_torque_nm[j] = w->motor_t[j];
    s->motor_power_w[j] = w->motor_t[j] * omega;
    s->traction_n[j] = w->f_creep_x[2 * j] + w->f_creep_x[2 * j + 1];
  }
  s->energy_j = o->want_energy ? total_energy(w, p) : 0;
}

static int check_opts(const dyn_model_opts *o, hb_error *err) {
  if (!(isfinite(o->speed_m_s) && o->speed_m_s > 0))
    return hb_fail(err, HB_ERR_VALUE, "model: speed_m_s = %g must be > 0", o->speed_m_s);
  HB_CALL(check_pos(o->distance_m, "distance_m", err));
  HB_CALL(check_nonneg(o->run_in_m, "run_in_m", err));
  if (!isfinite(o->output_hz))
    return hb_fail(err, HB_ERR_VALUE, "model: output_hz = %g must be finite", o->output_hz);
  return HB_OK;
}

static int integrate(dyn_model *m, dyn_ws *w, const dyn_model_opts *o, hb_error *err) {
  double dt = m->info.dt_s, t_run_in = o->run_in_m / o->speed_m_s;
  long n_run_in = (long)ceil(t_run_in / dt),
       n_total = n_run_in + (long)ceil(o->distance_m / o->speed_m_s / dt);
  double out_every = o->output_hz > 0 ? 1.0 / o->output_hz : 0, next_out = 0;
  accelerations(w, &m->p, 0.0);
  dyn_model_sample s;
  memset(&s, 0, sizeof s);
  for (long n = 0; n < n_total; n++) {
    double t = n * dt;
    zhai_step(w, &m->p, t, dt, n == 0);
    if (!isfinite(w->x[I_CAR]) || !isfinite(w->x[I_WS]) || !isfinite(w->x[I_WS + 1]))
      return hb_fail(err, HB_ERR_NUMERIC, "model: solution not finite at t = %g s (dt = %g s)",
                     t + dt, dt);
    m->info.steps = n + 1;
    if (n + 1 > n_run_in) /* work of the bearing damping since the start of output */
      for (int k = 0; k < NW; k++)
        for (int r = 0; r < 2; r++) w->e_damp[k][r] += w->p_damp[k][r] * dt;
    double t_out = (n + 1 - n_run_in) * dt;
    if (n + 1 < n_run_in || !o->output || t_out + 1e-9 * dt < next_out) continue;
    fill_sample(w, &m->p, o, t_out, t + dt, &s);
    next_out += out_every;
    if (o->output(&s, o->user)) break;
  }
  return HB_OK;
}

int dyn_model_run(dyn_model *m, const dyn_model_opts *o, hb_error *err) {
  HB_CALL(check_opts(o, err));
  dyn_ws w;
  memset(&w, 0, sizeof w);
  memset(&m->info, 0, sizeof m->info);
  double t0 = hb_time_s();
  int rc;
  HB_TRY(ws_build(&w, &m->p, o, err));
  HB_TRY(ws_irregularity(&w, &m->p, err));
  HB_TRY(static_equilibrium(&w, &m->p, err));
  time_step(&w, &m->p, &m->info);
  if (m->p.dt_s > m->info.dt_s) /* the explicit step would be unstable: say so, not ignore it */
    HB_TRY(hb_fail(err, HB_ERR_VALUE, "model: dt_s ([run] dt_s) = %g s is above the stable step %.4g s (%s "
                   "limit, dt_safety %g): give a smaller dt_s, or 0 for the automatic step",
                   m->p.dt_s, m->info.dt_s, m->info.dt_limit, m->p.dt_safety));
  m->info.beam_length_m = w.ts.length_m;
  m->info.n_modes = w.ts.n_modes_v + w.ts.n_modes_l + w.ts.n_modes_t;
  m->info.n_fasteners = w.ts.n_fast;
  m->info.wheelset_modes = w.nflex;
  for (int i = 0; i < w.nflex; i++) m->info.wheelset_mode_hz[i] = w.flex_hz[i];
  if (o->log)
    fprintf(o->log,
            "dynamics: dt = %.4g s (omega_max = %.4g rad/s, limited by %s), beam %.2f m, "
            "%d + %d + %d modes per rail, %d fasteners per rail, %d DOFs\n",
            m->info.dt_s, m->info.omega_max_rad_s, m->info.dt_limit, w.ts.length_m,
            w.ts.n_modes_v, w.ts.n_modes_l, w.ts.n_modes_t, w.ts.n_fast, w.ndof);
  if (o->log && w.nflex)
    fprintf(o->log, "dynamics: flexible wheelsets, %d bending modes per plane, %.1f .. %.1f Hz\n",
            w.nflex, w.flex_hz[0], w.flex_hz[w.nflex - 1]);
  HB_TRY(integrate(m, &w, o, err));
done:
  m->info.wall_s = hb_time_s() - t0;
  ws_free(&w);
  return rc;
}
