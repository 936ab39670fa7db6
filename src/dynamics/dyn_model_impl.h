/* dyn_model_impl.h — what dyn_model.c and dyn_drive.c share: the DOF layout, body points,
 * spring-damper connections and the run's workspace. Not part of the public API.
 * Sources: docs/references.md. */
#ifndef HOTBOX_DYN_MODEL_IMPL_H
#define HOTBOX_DYN_MODEL_IMPL_H

#include "dynamics/dyn_track_impl.h"

#define NWS DYN_MODEL_NWHEELSET
#define NW DYN_MODEL_NWHEEL
#define I_CAR 0
#define I_BOGIE 5
#define I_WS 15
#define I_BOX 31
#define NV 55         /* vehicle DOFs */
#define NCONN 12      /* 8 primary + 4 secondary */
#define NCONN_DRIVE 3 /* per driven wheelset: motor mount, hanger link, housing on the axle */
#define NCONN_MAX (NCONN + NWS * NCONN_DRIVE)
#define ND 8          /* DOFs per driven wheelset (dynamics.h, DYN_DRIVE_PARAMS) */
enum { D_X, D_SPIN, D_MY, D_MZ, D_ROTOR, D_PINION, D_GZ, D_GB };
#define OVERLOAD 3.0  /* load factor at which contact stiffnesses bound omega_max */
#define IRR_DS_M 0.05 /* irregularity sampling step along the beam */
#define RAIL_YOUNG_PA 2.059e11 /* REFERENCE §5 */
#define RAIL_POISSON 0.3
#define RAIL_CONTACT_ABOVE_SC_M 0.1 /* H: CHN60 head contact above the shear centre, *ours* */

/* K_BODY: y, z, phi, psi, beta; K_WS: y, z, phi, psi (+ x and spin at xb when driven);
 * K_BOX: x, y, z; K_YZ (motor): y, z; K_ZB (gearbox housing): z, beta. */
enum { K_BODY, K_WS, K_BOX, K_YZ, K_ZB };

/* The bending modes of a flexible wheelset at one of its points (dyn_flexws.c): vertical
 * modes at q0 .. q0 + n - 1, horizontal ones at q0 + n .. q0 + 2n - 1. Per mode the point's
 * displacement per unit modal coordinate: z = phi(s) (vertical plane), y = -h phi'(s) (the
 * section's roll about x carries a point h below the axis sideways, as the rigid roll does),
 * x = phi(s) (horizontal plane); mz = -phi'(s), the work of a yaw moment on the section's
 * rotation about z (dx = -s psi for the rigid yaw). */
typedef struct flex_pt {
  int q0, n;
  double z[DYN_FLEXWS_MAX_MODES], y[DYN_FLEXWS_MAX_MODES], x[DYN_FLEXWS_MAX_MODES],
      mz[DYN_FLEXWS_MAX_MODES];
} flex_pt;

typedef struct body_pt {
  int base, kind;
  int xb; /* K_WS of a driven wheelset: index of its x (spin at xb + 1); else -1 */
  double a, s, h;
  const flex_pt *fx; /* K_WS of a flexible wheelset: its modes at this point; else NULL */
} body_pt;

typedef struct conn {
  body_pt upper, lower;
  double k[3], c[3];
} conn;

/* The drive train's constants, derived once from dyn_drive_params (dyn_drive.c). */
typedef struct drive_geo {
  double r_g, r_p, cos_a, ratio;  /* pitch radii, cos(alpha), z_g / z_p */
  double k_m, c_m, omega_mesh;    /* mesh stiffness, damping, 2 pi f_m (rad/s) */
  double torque_w;                /* wheel torque per driven wheelset, N m */
  double dir[NWS];                /* -1: pinion behind the axle (leading wheelset of a bogie) */
  double s_gear;                  /* lateral offset of the gear seat, m (side sign included) */
} drive_geo;

typedef struct dyn_ws {
  int ndof, z;
  int unit_lo, unit_hi; /* DOFs [unit_lo, unit_hi) have unit mass (track modes) */
  int i_drv;            /* first drive DOF (after the track), -1 without the drive */
  dyn_track *track;
  dyn_track_sizes ts;
  double speed, omega_cage, x0_car, b0, re_m;
  double *x, *v, *a, *a_prev, *minv;
  double *irr[DYN_IRR_NCOMP];
  hb_int n_irr;
  int ncn;
  conn cn[NCONN_MAX];
  double *psi, *q; /* NW x Z azimuths, NW x rows*Z roller loads */
  double xw[NW];
  int side[NW];
  double zr[NW], yr[NW], phir[NW], zrd[NW], yrd[NW], phird[NW];
  double fz[NW], fy[NW], mx[NW];
  double p_wr[NW], f_lat[NW], f_brg[NW], q_max[NW], row_rad[NW][2], row_ax[NW][2];
  double f_creep_x[NW];    /* longitudinal creep force on wheel k, + forward */
  double p_damp[NW][2];    /* bearing damping power per box and row at the last force pass */
  double e_damp[NW][2];    /* its work since the start of output, J */
  double e_spring, e_contact, e_bearing, e_drive;
  drive_geo dg;
  double mesh_f[NWS], motor_t[NWS]; /* at the last force pass */
  /* flexible wheelset (dynamics.h §flexible wheelset): nflex modes per plane, wheelset j's
   * at i_flex + 2 nflex j (vertical, then horizontal); none: nflex = 0, i_flex = -1 */
  int i_flex, nflex;
  double flex_w2[DYN_FLEXWS_MAX_MODES], flex_c[DYN_FLEXWS_MAX_MODES]; /* omega^2, 2 zeta omega */
  double flex_hz[DYN_FLEXWS_MAX_MODES];
  flex_pt fj[NW], fc[NW]; /* at journal k and contact k */
  double e_flex;          /* modal strain energy at the last force pass */
} dyn_ws;

static inline double side_sign(int side) { return side ? 1.0 : -1.0; }

static inline double bogie_offset(const dyn_vehicle_params *v, int i) {
  return i == 0 ? v->half_bogie_spacing_m : -v->half_bogie_spacing_m;
}

static inline double wheel_in_bogie(const dyn_vehicle_params *v, int j) {
  return j % 2 == 0 ? v->half_wheelbase_m : -v->half_wheelbase_m;
}

static inline double wheelset_offset(const dyn_vehicle_params *v, int j) {
  return bogie_offset(v, j / 2) + wheel_in_bogie(v, j);
}

static inline body_pt point(int base, int kind, double a, double s, double h) {
  body_pt p = {base, kind, -1, a, s, h, NULL};
  return p;
}

/* A point of wheelset j: with its x and spin when the wheelset is driven. */
static inline body_pt ws_point(const dyn_ws *w, int j, double s, double h) {
  body_pt p = point(I_WS + 4 * j, K_WS, 0, s, h);
  if (w->i_drv >= 0) p.xb = w->i_drv + ND * j + D_X;
  return p;
}

/* Displacement of a body point (dyn_model.c opening); the same map gives velocities. */
static inline void pt_disp(const body_pt *p, const double *x, double d[3]) {
  const double *q = x + p->base;
  switch (p->kind) {
  case K_BOX: d[0] = q[0], d[1] = q[1], d[2] = q[2]; return;
  case K_YZ: d[0] = 0, d[1] = q[0], d[2] = q[1]; return;
  case K_ZB: d[0] = -p->h * q[1], d[1] = 0, d[2] = q[0] + p->a * q[1]; return;
  default: break;
  }
  double beta = p->kind == K_BODY ? q[4] : 0;
  d[0] = -p->s * q[3] - p->h * beta;
  d[1] = q[0] + p->a * q[3] - p->h * q[2];
  d[2] = q[1] + p->s * q[2] + p->a * beta;
  if (p->xb >= 0) d[0] += x[p->xb] - p->h * x[p->xb + 1]; /* spin: beta_w in the pitch sense */
  if (p->fx) {
    const flex_pt *m = p->fx;
    const double *qv = x + m->q0, *qh = qv + m->n;
    for (int i = 0; i < m->n; i++) {
      d[2] += m->z[i] * qv[i], d[1] += m->y[i] * qv[i];
      d[0] += m->x[i] * qh[i];
    }
  }
}

/* f += J^T F for a force F at the point. */
static inline void pt_force(const body_pt *p, const double F[3], double *f) {
  double *g = f + p->base;
  switch (p->kind) {
  case K_BOX: g[0] += F[0], g[1] += F[1], g[2] += F[2]; return;
  case K_YZ: g[0] += F[1], g[1] += F[2]; return;
  case K_ZB: g[0] += F[2], g[1] += p->a * F[2] - p->h * F[0]; return;
  default: break;
  }
  g[0] += F[1];
  g[1] += F[2];
  g[2] += -p->h * F[1] + p->s * F[2];
  g[3] += -p->s * F[0] + p->a * F[1];
  if (p->kind == K_BODY) g[4] += -p->h * F[0] + p->a * F[2];
  if (p->xb >= 0) f[p->xb] += F[0], f[p->xb + 1] += -p->h * F[0];
  if (p->fx) {
    const flex_pt *m = p->fx;
    double *qv = f + m->q0, *qh = qv + m->n;
    for (int i = 0; i < m->n; i++) qv[i] += m->z[i] * F[2] + m->y[i] * F[1], qh[i] += m->x[i] * F[0];
  }
}

/* ---- dyn_drive.c: the traction transmission (dynamics.h, DYN_DRIVE_PARAMS) ----------- */
/* Constants, the connections (appended to w->cn) and the inverse masses of the drive DOFs
 * (w->i_drv set by the caller). */
void drive_build(dyn_ws *w, const dyn_model_params *p);
/* Coupling, mesh and motor torque into f; fills w->mesh_f, w->motor_t, w->e_drive. */
void drive_forces(dyn_ws *w, const dyn_model_params *p, double t, const double *x,
                  const double *xd, double *f);
/* Weights of the motor and housing into f (gravity). */
void drive_gravity(const dyn_ws *w, const dyn_model_params *p, double *f);
/* Their potential energy, -sum m g z. */
double drive_gravity_energy(const dyn_ws *w, const dyn_model_params *p);
/* The largest omega^2 of the drive train (mesh, coupling, mounts, housing), rad^2/s^2. */
double drive_omega2_max(const dyn_ws *w, const dyn_model_params *p);

/* Static loads of a driven car (dyn_model.c's static equilibrium): per driven wheelset j the
 * vertical forces its drive puts on the bogie frame (points and values) and on the axle, the
 * pitch moment of the stator's reaction on the bogie, the traction force. */
typedef struct drive_static {
  double f_mesh[NWS];              /* static mesh force, N */
  double traction_n[NWS];          /* longitudinal force of the rail on wheelset j, N */
  body_pt bogie_pt[NWS][2];        /* motor mount, hanger link on the bogie */
  double bogie_fz[NWS][2];         /* their vertical forces on the bogie, down + */
  double bogie_moment[NWS];        /* stator reaction on the bogie pitch */
  double axle_fz[NWS];             /* housing bearing + mesh force on the axle, down + */
  double housing_r[NWS][2];        /* support forces on the housing: axle, hanger (down +) */
} drive_static;
void drive_static_loads(const dyn_ws *w, const dyn_model_params *p, drive_static *s);
/* The drive DOFs at rest on the bogie and axle positions already set in w->x, the mesh at
 * its static force, the spin at the creep that carries the traction. */
void drive_static_state(dyn_ws *w, const dyn_model_params *p, const drive_static *s);

#endif
