/* dyn_track_impl.h — internal to src/dynamics: the slab track under both rails, for
 * dyn_model. Each rail is an Euler–Bernoulli beam, simply supported on [0, L], by modal
 * superposition in three families: vertical bending (EI_y), lateral bending (EI_z) and
 * torsion (GK, polar mass), REFERENCE §5; discrete fasteners (vertical, lateral, torsional
 * spring–dampers) at x_i = (i + 1/2) s tie it to one slab mass per rail seat (vertical), which
 * rests on CA mortar; laterally the fastener acts against the slab taken rigid.
 *
 * Frame (dyn_model's, Zhai's): x along the track (forward), y lateral to the RIGHT, z DOWN,
 * roll phi about +x. Side 0 = left rail (y = -b0), side 1 = right rail (y = +b0).
 *
 * State: the track owns a contiguous slice of the model's generalised coordinates,
 * dyn_track_ndof() values (modal coordinates with unit modal mass, then slab coordinates:
 * the slab displacements in the orthonormal sine basis of the fasteners, which decouples
 * them, same mass each; dyn_track_slab_displacement gives the displacements); the caller
 * integrates them with its own scheme. No allocation after dyn_track_create (but in
 * dyn_track_static, which runs once).
 * Sources: docs/references.md. */
#ifndef HOTBOX_DYN_TRACK_IMPL_H
#define HOTBOX_DYN_TRACK_IMPL_H

#include "dynamics/dynamics.h"

#define DYN_TRACK_MAX_POINTS 16 /* contact points per evaluation (8 wheels today) */

typedef struct dyn_track dyn_track;

typedef struct dyn_track_sizes {
  double length_m;
  int n_fast;                          /* fasteners per rail */
  int n_modes_v, n_modes_l, n_modes_t; /* modes per rail and family */
  int ndof;                            /* size of the state slice */
} dyn_track_sizes;

/* Beam of whole fastener bays covering at least need_m. t must be checked
 * (dyn_track_params_check). */
int dyn_track_create(const dyn_track_params *t, double need_m, dyn_track **out, hb_error *err);
void dyn_track_destroy(dyn_track **t);
void dyn_track_get_sizes(const dyn_track *t, dyn_track_sizes *s);
/* ndof values: 1 for modal coordinates, 1/m_slab for slab masses. */
void dyn_track_inverse_mass(const dyn_track *t, double *minv);

/* Contact points for the next point_state / forces calls: n <= DYN_TRACK_MAX_POINTS,
 * positions x_m in (0, L), side 0/1. Evaluates and caches the mode shapes there. */
void dyn_track_set_points(dyn_track *t, int n, const double *x_m, const int *side);
/* Rail displacement at the points (shear centre): vertical z (down +), lateral y (right +),
 * roll phi (rad), and rates; any output may be NULL. */
void dyn_track_point_state(const dyn_track *t, const double *q, const double *qd, double *z,
                           double *y, double *phi, double *zd, double *yd, double *phid);
/* f (ndof) += generalised forces: modal stiffness, fasteners, CA mortar, their dampers, and
 * the point loads ON THE RAIL at the set points: fz (down +), fy (right +), mx (about +x),
 * N and N m; any load array may be NULL (zero). */
void dyn_track_forces(dyn_track *t, const double *q, const double *qd, const double *fz,
                      const double *fy, const double *mx, double *f);
/* Static solution under the point loads (velocities zero): fills q (ndof). */
int dyn_track_static(dyn_track *t, const double *fz, const double *fy, const double *mx,
                     double *q, hb_error *err);
/* Slab displacements (m, down +) under the 2 n_fast rail seats: side 0 then side 1,
 * seat i at (i + 1/2) spacing. */
void dyn_track_slab_displacement(const dyn_track *t, const double *q, double *z_m);
/* Elastic energy of the state: modal strain + fasteners + CA mortar, J. */
double dyn_track_potential(const dyn_track *t, const double *q);
/* Upper bound of omega^2 (rad^2/s^2) of the track's stiffest DOF with a contact stiffness
 * k_contact_v (vertical) and k_contact_l (lateral) added at a point: sets the time step. */
double dyn_track_omega2_max(const dyn_track *t, double k_contact_v, double k_contact_l);

#endif
