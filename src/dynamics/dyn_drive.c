/* dyn_drive — the traction transmission of a motor car (dynamics.h, DYN_DRIVE_PARAMS;
 * seed 000 §2, Table 1): per driven wheelset the motor on its mounts, the rotor and the
 * pinion on their coupling, the gear mesh and the gearbox housing between axle and bogie.
 *
 * DOFs of wheelset j at w->i_drv + ND j (dyn_model_impl.h): x_w, beta_w (the wheelset's,
 * read through ws_point), y_m, z_m, theta_m, theta_p, z_g, beta_g. Geometry along the car
 * (x forward), relative to the axle, on the pinion's side dir = +-1: pinion centre at
 * dir c_d (c_d = r_p + r_g, the centre line taken horizontal, so the line of action is near
 * vertical), housing centre of mass at dir e_g, hanger at dir l_h, motor mount at dir c_d
 * (the motor's shaft in line with the pinion). Housing points relative to its centre of
 * mass: axle -dir e_g, pinion dir (c_d - e_g), hanger dir (l_h - e_g).
 *
 * The mesh deflection delta (dynamics.h) is linear in the DOFs, delta = G . q; its force F
 * acts on every DOF as -F G (virtual work), which makes the mesh's reaction on pinion,
 * housing, gear and axle consistent by construction.
 * Sources: docs/references.md. */
#include <math.h>
#include <string.h>

#include "dynamics/dyn_model_impl.h"

void dyn_drive_params_default(dyn_drive_params *d) {
  memset(d, 0, sizeof *d);
#define SET_DEFAULT(name, def, lo, hi, doc) d->name = def;
  DYN_DRIVE_PARAMS(SET_DEFAULT)
#undef SET_DEFAULT
  d->gear_side = 0;
}

int dyn_drive_params_check(const dyn_drive_params *d, hb_error *err) {
#define CHECK_RANGE(name, def, lo, hi, doc)                                                    \
  if (!(isfinite(d->name) && d->name >= (lo) && d->name <= (hi)))                            \
    return hb_fail(err, HB_ERR_VALUE, "model: drive." #name " = %g must be in [%g, %g]",      \
                   d->name, (double)(lo), (double)(hi));
  DYN_DRIVE_PARAMS(CHECK_RANGE)
#undef CHECK_RANGE
  if (d->gear_side != 0 && d->gear_side != 1)
    return hb_fail(err, HB_ERR_VALUE, "model: drive.gear_side = %d must be 0 (left) or 1 (right)",
                   d->gear_side);
  if (d->hanger_m <= 0.5 * d->gear_module_m * (d->gear_teeth + d->pinion_teeth))
    return hb_fail(err, HB_ERR_VALUE,
                   "model: drive.hanger_m = %g must lie beyond the pinion centre (%g m)",
                   d->hanger_m, 0.5 * d->gear_module_m * (d->gear_teeth + d->pinion_teeth));
  return HB_OK;
}

double dyn_drive_resistance_n(const dyn_drive_params *d, double v, double g) {
  double m = d->train_mass_kg;
  return m * g * (d->davis_a + d->davis_b_s_m * v + d->davis_c_s2_m2 * v * v + d->gradient) +
         m * d->acceleration_m_s2;
}

double dyn_drive_wheelset_power_w(const dyn_drive_params *d, double v, double g) {
  return dyn_drive_resistance_n(d, v, g) * v / d->driven_wheelsets;
}

double dyn_drive_mesh_hz(const dyn_drive_params *d, double v, double r0) {
  return d->gear_teeth * v / (2 * HB_PI * r0);
}

/* ---- geometry ---------------------------------------------------------------------- */

static double centre_distance(const drive_geo *g) { return g->r_g + g->r_p; }

static double spin_inertia(const dyn_drive_params *d) {
  return d->wheelset_spin_inertia_kg_m2 + d->gear_inertia_kg_m2;
}

static void geo_build(const dyn_ws *w, const dyn_model_params *p, drive_geo *g) {
  const dyn_drive_params *d = &p->drive;
  const dyn_vehicle_params *v = &p->vehicle;
  g->r_g = 0.5 * d->gear_module_m * d->gear_teeth;
  g->r_p = 0.5 * d->gear_module_m * d->pinion_teeth;
  g->cos_a = cos(d->pressure_angle_rad);
  g->ratio = d->gear_teeth / d->pinion_teeth;
  g->k_m = d->mesh_stiffness_n_m;
  /* effective mass on the line of action: 1 / (cos^2 a (r_p^2 / I_p + r_g^2 / I_w)) */
  double inv = g->cos_a * g->cos_a *
               (g->r_p * g->r_p / d->pinion_inertia_kg_m2 + g->r_g * g->r_g / spin_inertia(d));
  g->c_m = 2 * d->mesh_damping_ratio * sqrt(g->k_m / inv);
  g->omega_mesh = 2 * HB_PI * dyn_drive_mesh_hz(d, w->speed, v->wheel_radius_m);
  g->torque_w = p->use_traction ? v->wheel_radius_m *
                                      dyn_drive_resistance_n(d, w->speed, v->gravity_m_s2) /
                                      d->driven_wheelsets
                                : 0;
  for (int j = 0; j < NWS; j++) g->dir[j] = wheel_in_bogie(v, j) > 0 ? -1 : 1;
  g->s_gear = side_sign(d->gear_side) * d->gear_lateral_m;
}

static int dof(const dyn_ws *w, int j, int k) { return w->i_drv + ND * j + k; }

static body_pt bogie_pt(const dyn_vehicle_params *v, int j, double a, double s) {
  return point(I_BOGIE + 5 * (j / 2), K_BODY, wheel_in_bogie(v, j) + a, s,
               v->bogie_cg_above_axle_m);
}

static conn spring(body_pt up, body_pt lo, double ky, double kz, double cy, double cz) {
  conn c = {up, lo, {0, ky, kz}, {0, cy, cz}};
  return c;
}

void drive_build(dyn_ws *w, const dyn_model_params *p) {
  const dyn_drive_params *d = &p->drive;
  const dyn_vehicle_params *v = &p->vehicle;
  drive_geo *g = &w->dg;
  geo_build(w, p, g);
  double cd = centre_distance(g), s_motor = side_sign(d->gear_side) * d->motor_lateral_m;
  for (int j = 0; j < NWS; j++) {
    double dir = g->dir[j], e = d->gearbox_cg_m;
    body_pt motor = point(dof(w, j, D_MY), K_YZ, 0, 0, 0);
    body_pt hang = point(dof(w, j, D_GZ), K_ZB, dir * (d->hanger_m - e), 0, 0);
    body_pt seat = point(dof(w, j, D_GZ), K_ZB, -dir * e, 0, 0);
    w->cn[w->ncn++] = spring(bogie_pt(v, j, dir * cd, s_motor), motor, d->motor_ky_n_m,
                             d->motor_kz_n_m, d->motor_c_n_s_m, d->motor_c_n_s_m);
    w->cn[w->ncn++] = spring(bogie_pt(v, j, dir * d->hanger_m, g->s_gear), hang, 0,
                             d->hanger_k_n_m, 0, d->hanger_c_n_s_m);
    w->cn[w->ncn++] = spring(ws_point(w, j, g->s_gear, 0), seat, 0, d->gearbox_bearing_k_n_m, 0, 0);
    double m[ND] = {v->wheelset_mass_kg,   spin_inertia(d),          d->motor_mass_kg,
                    d->motor_mass_kg,      d->rotor_inertia_kg_m2,   d->pinion_inertia_kg_m2,
                    d->gearbox_mass_kg,    d->gearbox_pitch_inertia_kg_m2};
    for (int k = 0; k < ND; k++) w->minv[dof(w, j, k)] = 1 / m[k];
  }
}

/* ---- forces ------------------------------------------------------------------------ */

/* d delta / d q for wheelset j: the DOFs it touches and their coefficients. */
typedef struct mesh_grad {
  int idx[6];
  double c[6];
} mesh_grad;

static void mesh_gradient(const dyn_ws *w, const dyn_model_params *p, int j, mesh_grad *m) {
  const drive_geo *g = &w->dg;
  double dir = g->dir[j], ca = g->cos_a;
  double a_p = dir * (centre_distance(g) - p->drive.gearbox_cg_m);
  int ws = I_WS + 4 * j;
  int idx[6] = {dof(w, j, D_GZ), dof(w, j, D_GB), dof(w, j, D_PINION), dof(w, j, D_SPIN),
                ws + 1, ws + 2};
  double c[6] = {ca * dir, ca * dir * a_p, -ca * g->r_p, -ca * g->r_g, -ca * dir,
                 -ca * dir * g->s_gear};
  memcpy(m->idx, idx, sizeof idx), memcpy(m->c, c, sizeof c);
}

static double dot(const mesh_grad *m, const double *x) {
  double s = 0;
  for (int i = 0; i < 6; i++) s += m->c[i] * x[m->idx[i]];
  return s;
}

/* The backlash dead band: delta -+ b/2 outside |delta| <= b/2. */
static double dead_band(double delta, double half) {
  return delta > half ? delta - half : (delta < -half ? delta + half : 0);
}

static double mesh_stiffness(const dyn_ws *w, const dyn_model_params *p, double t) {
  double k = w->dg.k_m;
  return p->use_mesh_ripple ? k * (1 + p->drive.mesh_ripple * cos(w->dg.omega_mesh * t)) : k;
}

void drive_forces(dyn_ws *w, const dyn_model_params *p, double t, const double *x,
                  const double *xd, double *f) {
  const dyn_drive_params *d = &p->drive;
  double e = 0, k = mesh_stiffness(w, p, t), half = 0.5 * d->backlash_m;
  for (int j = 0; j < NWS; j++) {
    int ir = dof(w, j, D_ROTOR), ip = dof(w, j, D_PINION);
    double tw = x[ir] - x[ip], mc = d->coupling_k_n_m_rad * tw +
                                    d->coupling_c_n_m_s_rad * (xd[ir] - xd[ip]);
    f[ir] -= mc, f[ip] += mc;
    e += 0.5 * d->coupling_k_n_m_rad * tw * tw;
    double tm = w->dg.torque_w / w->dg.ratio; /* on the rotor in -theta; the stator reacts */
    f[ir] -= tm;
    f[I_BOGIE + 5 * (j / 2) + 4] += tm;
    mesh_grad m;
    mesh_gradient(w, p, j, &m);
    double delta = dot(&m, x), phi = dead_band(delta, half);
    double force = k * phi + (phi != 0 ? w->dg.c_m * dot(&m, xd) : 0);
    for (int i = 0; i < 6; i++) f[m.idx[i]] -= force * m.c[i];
    e += 0.5 * k * phi * phi;
    w->mesh_f[j] = force, w->motor_t[j] = tm;
  }
  w->e_drive = e;
}

void drive_gravity(const dyn_ws *w, const dyn_model_params *p, double *f) {
  double g = p->vehicle.gravity_m_s2;
  for (int j = 0; j < NWS; j++) {
    f[dof(w, j, D_MZ)] += p->drive.motor_mass_kg * g;
    f[dof(w, j, D_GZ)] += p->drive.gearbox_mass_kg * g;
  }
}

double drive_gravity_energy(const dyn_ws *w, const dyn_model_params *p) {
  double g = p->vehicle.gravity_m_s2, e = 0;
  for (int j = 0; j < NWS; j++)
    e -= g * (p->drive.motor_mass_kg * w->x[dof(w, j, D_MZ)] +
              p->drive.gearbox_mass_kg * w->x[dof(w, j, D_GZ)]);
  return e;
}

double drive_omega2_max(const dyn_ws *w, const dyn_model_params *p) {
  const dyn_drive_params *d = &p->drive;
  const drive_geo *g = &w->dg;
  double e = d->gearbox_cg_m, lh = d->hanger_m - e, ap = centre_distance(g) - e;
  double ca2 = g->cos_a * g->cos_a, kmax = g->k_m * (1 + (p->use_mesh_ripple ? d->mesh_ripple : 0));
  double w2[5] = {
      kmax * ca2 *
          (g->r_p * g->r_p / d->pinion_inertia_kg_m2 + g->r_g * g->r_g / spin_inertia(d) +
           1 / d->gearbox_mass_kg + ap * ap / d->gearbox_pitch_inertia_kg_m2),
      d->coupling_k_n_m_rad * (1 / d->rotor_inertia_kg_m2 + 1 / d->pinion_inertia_kg_m2),
      fmax(d->motor_ky_n_m, d->motor_kz_n_m) / d->motor_mass_kg,
      (d->gearbox_bearing_k_n_m + d->hanger_k_n_m) / d->gearbox_mass_kg,
      (d->gearbox_bearing_k_n_m * e * e + d->hanger_k_n_m * lh * lh) /
          d->gearbox_pitch_inertia_kg_m2};
  double m = 0;
  for (int i = 0; i < 5; i++) m = fmax(m, w2[i]);
  return m;
}

/* ---- static equilibrium ------------------------------------------------------------ */

/* The connections of wheelset j: motor mount, hanger, housing on the axle. */
static const conn *drive_conn(const dyn_ws *w, int j, int n) {
  return &w->cn[NCONN + NCONN_DRIVE * j + n];
}

void drive_static_loads(const dyn_ws *w, const dyn_model_params *p, drive_static *s) {
  const dyn_drive_params *d = &p->drive;
  const drive_geo *g = &w->dg;
  double grav = p->vehicle.gravity_m_s2, e = d->gearbox_cg_m;
  for (int j = 0; j < NWS; j++) {
    double dir = g->dir[j], f0 = g->torque_w / (g->r_g * g->cos_a);
    double fp = -f0 * g->cos_a * dir; /* mesh force on the pinion centre, down + */
    double a1 = -dir * e, a2 = dir * (d->hanger_m - e), ap = dir * (centre_distance(g) - e);
    double wg = d->gearbox_mass_kg * grav;
    double r2 = (-ap * fp + a1 * (wg + fp)) / (a2 - a1), r1 = -(wg + fp) - r2;
    s->f_mesh[j] = f0;
    s->traction_n[j] = g->torque_w / p->vehicle.wheel_radius_m;
    s->housing_r[j][0] = r1, s->housing_r[j][1] = r2;
    s->bogie_pt[j][0] = drive_conn(w, j, 0)->upper;
    s->bogie_fz[j][0] = d->motor_mass_kg * grav;
    s->bogie_pt[j][1] = drive_conn(w, j, 1)->upper;
    s->bogie_fz[j][1] = -r2;
    s->bogie_moment[j] = g->torque_w / g->ratio;
    s->axle_fz[j] = -r1 + f0 * g->cos_a * dir;
  }
}

/* z of a connection's lower point for the spring force f (down +) it must exert on it:
 * k (z_upper - z_lower) = f. */
static double hung_z(const dyn_ws *w, const conn *c, double f) {
  double du[3];
  pt_disp(&c->upper, w->x, du);
  return du[2] - f / c->k[2];
}

void drive_static_state(dyn_ws *w, const dyn_model_params *p, const drive_static *s) {
  const dyn_drive_params *d = &p->drive;
  const drive_geo *g = &w->dg;
  double grav = p->vehicle.gravity_m_s2, e = d->gearbox_cg_m;
  double k0 = mesh_stiffness(w, p, 0), half = 0.5 * d->backlash_m;
  for (int j = 0; j < NWS; j++) {
    double *q = w->x + dof(w, j, 0), dir = g->dir[j], du[3];
    pt_disp(&drive_conn(w, j, 0)->upper, w->x, du);
    q[D_MY] = du[1];
    q[D_MZ] = hung_z(w, drive_conn(w, j, 0), -d->motor_mass_kg * grav);
    double z1 = hung_z(w, drive_conn(w, j, 2), s->housing_r[j][0]);
    double z2 = hung_z(w, drive_conn(w, j, 1), s->housing_r[j][1]);
    double a1 = -dir * e, a2 = dir * (d->hanger_m - e);
    q[D_GB] = (z2 - z1) / (a2 - a1);
    q[D_GZ] = z1 - a1 * q[D_GB];
    /* the mesh at its static force: theta_p from delta = G . q with beta_w = 0 */
    double f0 = s->f_mesh[j];
    double delta0 = f0 > 0 ? f0 / k0 + half : (f0 < 0 ? f0 / k0 - half : 0);
    mesh_grad m;
    mesh_gradient(w, p, j, &m);
    q[D_SPIN] = q[D_PINION] = 0;
    double rest = dot(&m, w->x); /* delta without the pinion's rotation */
    q[D_PINION] = (delta0 - rest) / (-g->cos_a * g->r_p);
    q[D_ROTOR] = q[D_PINION] - f0 * g->cos_a * g->r_p / d->coupling_k_n_m_rad;
  }
}
