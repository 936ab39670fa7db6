/* dyn_flexws — free–free bending modes of a wheelset (dynamics.h §flexible wheelset).
 *
 * Beam along the axle axis s, nodal DOFs (w, theta) per node, theta the section rotation.
 * Element of length L, E I, kappa G A (Przemieniecki, Theory of Matrix Structural Analysis,
 * 1968, §5.6, the shear-deformable beam):
 *   Phi = 12 E I / (kappa G A L^2)   (0: Euler–Bernoulli)
 *   K_e = E I / ((1 + Phi) L^3) [12, 6L, -12, 6L; 6L, (4+Phi)L^2, -6L, (2-Phi)L^2; ...]
 *   M_e = rho A L / 420 [156, 22L, 54, -13L; 22L, 4L^2, 13L, -3L^2; ...] (Hermite consistent)
 *         + rho I L / 2 on both rotations when the section rotary inertia is on (lumped).
 * The Hermite mass with the shear stiffness is not the element's own consistent Timoshenko
 * mass; both converge to the continuum as L -> 0 (the mass only enters as an L2 product),
 * and the elements here are <= 20 mm on a 2.2 m axle.
 * Cowper's shear factor of a hollow circle, m = d_i / d_o (Cowper, J. Appl. Mech. 33, 1966):
 *   kappa = 6 (1 + nu)(1 + m^2)^2 / ((7 + 6 nu)(1 + m^2)^2 + (20 + 12 nu) m^2).
 * Discs: mass on w, diametral inertia on theta at their node.
 *
 * Why a beam with rigid discs: the modes that bend the axle (what moves the journals, and so
 * the bearings) are what a beam resolves; a 3-D solid model adds the wheel-web modes
 * (umbrella, nodal-diameter modes of the wheel, which seed 002's ANSYS model has, its 20th
 * mode at 577 Hz among them) that a rigid disc cannot have. Which of our modes is nearest
 * 576.5 Hz and how far: results/validation/vibration.md §2.
 * Why dense GSL (gsl_eigen_gensymmv) and not ARPACK: about 230 DOFs, all eigenpairs in a
 * few ms with a library already in deps.txt; a Lanczos shift-invert solver pays off at 1e4+
 * DOFs (a 3-D solid model), not here.
 * Sources: docs/references.md. */
#include <gsl/gsl_eigen.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_linalg.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "dynamics/dynamics.h"

#define MAX_NODES 2048

void dyn_flexws_params_default(dyn_flexws_params *f) {
  memset(f, 0, sizeof *f);
#define SET_DEFAULT(name, def, lo, hi, doc) f->name = def;
  DYN_FLEXWS_PARAMS(SET_DEFAULT)
#undef SET_DEFAULT
}

int dyn_flexws_params_check(const dyn_flexws_params *f, hb_error *err) {
#define CHECK_RANGE(name, def, lo, hi, doc)                                                   \
  if (!(isfinite(f->name) && f->name >= (lo) && f->name <= (hi)))                             \
    return hb_fail(err, HB_ERR_VALUE, "model: flexible_wheelset.%s = %g must be in [%g, %g]", \
                   #name, f->name, (double)(lo), (double)(hi));
  DYN_FLEXWS_PARAMS(CHECK_RANGE)
#undef CHECK_RANGE
  double dmin = fmin(fmin(f->journal_diameter_m, f->collar_diameter_m),
                     fmin(f->wheel_seat_diameter_m, f->body_diameter_m));
  if (!(f->bore_diameter_m < dmin))
    return hb_fail(
        err, HB_ERR_VALUE,
        "model: flexible_wheelset.bore_diameter_m = %g must be below every diameter (%g)",
        f->bore_diameter_m, dmin);
  return HB_OK;
}

int dyn_flexws_beam(const dyn_flexws_params *f, double contact_half_m, double journal_half_m,
                    int shear_and_rotary, dyn_beam *b, hb_error *err) {
  memset(b, 0, sizeof *b);
  double c = contact_half_m, j = journal_half_m;
  double seat_in = c - 0.5 * f->wheel_seat_length_m, seat_out = c + 0.5 * f->wheel_seat_length_m;
  double jr_in = j - 0.5 * f->journal_length_m, end = j + 0.5 * f->journal_length_m;
  if (!(seat_in > 0 && seat_out < jr_in))
    return hb_fail(
        err, HB_ERR_VALUE,
        "model: [flexible_wheelset] wheel seats [%g, %g] m and journals [%g, %g] m from the "
        "centre overlap (wheel_seat_length_m, journal_length_m)",
        seat_in, seat_out, jr_in, end);
  /* right half outboard to the centre, mirrored: the sections left to right */
  double edge[5] = {end, jr_in, seat_out, seat_in, 0};
  double dia[4] = {f->journal_diameter_m, f->collar_diameter_m, f->wheel_seat_diameter_m,
                   f->body_diameter_m};
  for (int i = 0; i < 4; i++)
    b->sec[i] = (dyn_beam_section){-edge[i], -edge[i + 1], dia[i], f->bore_diameter_m};
  for (int i = 0; i < 4; i++)
    b->sec[4 + i] = (dyn_beam_section){edge[4 - i], edge[3 - i], dia[3 - i], f->bore_diameter_m};
  b->n_sections = 8;
  b->n_discs = 2;
  for (int sd = 0; sd < 2; sd++)
    b->disc[sd] = (dyn_beam_disc){(sd ? 1 : -1) * c, f->wheel_mass_kg, f->wheel_inertia_kg_m2};
  b->n_points = 4;
  b->point_s_m[0] = -c, b->point_s_m[1] = c, b->point_s_m[2] = -j, b->point_s_m[3] = j;
  b->young_pa = f->young_pa, b->poisson = f->poisson, b->density_kg_m3 = f->density_kg_m3;
  b->shear = b->rotary = shear_and_rotary != 0;
  b->max_element_m = f->max_element_m;
  return HB_OK;
}

/* ---- mesh -------------------------------------------------------------------------- */

static int cmp_double(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

/* Nodes: the section edges, points and discs, then every gap split into equal elements no
 * longer than max_element_m. Returns the node count (< 0 on error). */
static int beam_nodes(const dyn_beam *b, double *s, hb_error *err) {
  double key[2 * DYN_BEAM_MAX_SECTIONS + DYN_BEAM_MAX_POINTS + DYN_BEAM_MAX_DISCS];
  int nk = 0;
  for (int i = 0; i < b->n_sections; i++) key[nk++] = b->sec[i].s0_m, key[nk++] = b->sec[i].s1_m;
  for (int i = 0; i < b->n_points; i++) key[nk++] = b->point_s_m[i];
  for (int i = 0; i < b->n_discs; i++) key[nk++] = b->disc[i].s_m;
  qsort(key, (size_t)nk, sizeof *key, cmp_double);
  double lo = b->sec[0].s0_m, hi = b->sec[b->n_sections - 1].s1_m, tol = 1e-9 * (hi - lo);
  int n = 0;
  for (int i = 0; i < nk; i++) {
    if (key[i] < lo - tol || key[i] > hi + tol)
      return hb_fail(err, HB_ERR_VALUE, "beam: a point or disc at s = %g m is off the beam",
                     key[i]);
    if (n > 0 && key[i] - key[n - 1] <= tol) continue;
    key[n++] = key[i];
  }
  int nn = 0;
  for (int i = 0; i + 1 < n; i++) {
    int ne = (int)ceil((key[i + 1] - key[i]) / b->max_element_m - 1e-9);
    if (ne < 1) ne = 1;
    if (nn + ne + 1 > MAX_NODES)
      return hb_fail(err, HB_ERR_VALUE, "beam: more than %d nodes (max_element_m)", MAX_NODES);
    for (int e = 0; e < ne; e++) s[nn++] = key[i] + (key[i + 1] - key[i]) * e / ne;
  }
  s[nn++] = key[n - 1];
  return nn;
}

static int node_of(const double *s, int nn, double x) {
  int best = 0;
  for (int i = 1; i < nn; i++)
    if (fabs(s[i] - x) < fabs(s[best] - x)) best = i;
  return best;
}

static const dyn_beam_section *section_at(const dyn_beam *b, double x) {
  for (int i = 0; i < b->n_sections; i++)
    if (x >= b->sec[i].s0_m && x <= b->sec[i].s1_m) return &b->sec[i];
  return NULL;
}

static int check_beam(const dyn_beam *b, hb_error *err) {
  if (b->n_sections < 1 || b->n_sections > DYN_BEAM_MAX_SECTIONS || b->n_discs < 0 ||
      b->n_discs > DYN_BEAM_MAX_DISCS || b->n_points < 2 || b->n_points > DYN_BEAM_MAX_POINTS)
    return hb_fail(err, HB_ERR_VALUE, "beam: %d sections, %d discs, %d points out of range",
                   b->n_sections, b->n_discs, b->n_points);
  for (int i = 0; i < b->n_sections; i++) {
    const dyn_beam_section *c = &b->sec[i];
    if (!(c->s1_m > c->s0_m && c->outer_d_m > c->inner_d_m && c->inner_d_m >= 0) ||
        (i > 0 && fabs(c->s0_m - b->sec[i - 1].s1_m) > 1e-12))
      return hb_fail(err, HB_ERR_VALUE, "beam: section %d is empty or not contiguous", i);
  }
  if (!(b->young_pa > 0 && b->density_kg_m3 > 0 && b->poisson >= 0 && b->poisson < 0.5 &&
        b->max_element_m > 0))
    return hb_fail(err, HB_ERR_VALUE, "beam: material or element size out of range");
  return HB_OK;
}

/* ---- matrices ---------------------------------------------------------------------- */

static double cowper_kappa(double nu, double m) {
  double a = (1 + m * m) * (1 + m * m);
  return 6 * (1 + nu) * a / ((7 + 6 * nu) * a + (20 + 12 * nu) * m * m);
}

/* K and M (2 nn square, zeroed by the caller) of the beam on nodes s. */
static void assemble(const dyn_beam *b, const double *s, int nn, gsl_matrix *K, gsl_matrix *M) {
  double G = b->young_pa / (2 * (1 + b->poisson));
  for (int e = 0; e + 1 < nn; e++) {
    double L = s[e + 1] - s[e];
    const dyn_beam_section *c = section_at(b, 0.5 * (s[e] + s[e + 1]));
    double ro = 0.5 * c->outer_d_m, ri = 0.5 * c->inner_d_m;
    double A = HB_PI * (ro * ro - ri * ri), I = 0.25 * HB_PI * (pow(ro, 4) - pow(ri, 4));
    double EI = b->young_pa * I, phi = 0;
    if (b->shear) phi = 12 * EI / (cowper_kappa(b->poisson, ri / ro) * G * A * L * L);
    double k = EI / ((1 + phi) * L * L * L), L2 = L * L;
    double ke[4][4] = {{12, 6 * L, -12, 6 * L},
                       {6 * L, (4 + phi) * L2, -6 * L, (2 - phi) * L2},
                       {-12, -6 * L, 12, -6 * L},
                       {6 * L, (2 - phi) * L2, -6 * L, (4 + phi) * L2}};
    double m = b->density_kg_m3 * A * L / 420;
    double me[4][4] = {{156, 22 * L, 54, -13 * L},
                       {22 * L, 4 * L2, 13 * L, -3 * L2},
                       {54, 13 * L, 156, -22 * L},
                       {-13 * L, -3 * L2, -22 * L, 4 * L2}};
    for (int i = 0; i < 4; i++)
      for (int j = 0; j < 4; j++) {
        size_t r = (size_t)(2 * e + i), q = (size_t)(2 * e + j);
        gsl_matrix_set(K, r, q, gsl_matrix_get(K, r, q) + k * ke[i][j]);
        gsl_matrix_set(M, r, q, gsl_matrix_get(M, r, q) + m * me[i][j]);
      }
    if (b->rotary) {
      double jr = 0.5 * b->density_kg_m3 * I * L;
      for (int n = 0; n < 2; n++) {
        size_t r = (size_t)(2 * (e + n) + 1);
        gsl_matrix_set(M, r, r, gsl_matrix_get(M, r, r) + jr);
      }
    }
  }
  for (int d = 0; d < b->n_discs; d++) {
    size_t n = (size_t)node_of(s, nn, b->disc[d].s_m);
    gsl_matrix_set(M, 2 * n, 2 * n, gsl_matrix_get(M, 2 * n, 2 * n) + b->disc[d].mass_kg);
    gsl_matrix_set(M, 2 * n + 1, 2 * n + 1,
                   gsl_matrix_get(M, 2 * n + 1, 2 * n + 1) + b->disc[d].inertia_kg_m2);
  }
}

/* u^T M v */
static double m_product(const gsl_matrix *M, const gsl_vector *u, const gsl_vector *v) {
  double r = 0;
  for (size_t i = 0; i < M->size1; i++) {
    double row = 0;
    for (size_t j = 0; j < M->size2; j++) row += gsl_matrix_get(M, i, j) * gsl_vector_get(v, j);
    r += gsl_vector_get(u, i) * row;
  }
  return r;
}

/* Mass and diametral inertia about s = 0 from M and the rigid modes (1, 0) and (s, 1). */
static void rigid_mass(const gsl_matrix *M, const double *s, int nn, dyn_beam_modes *m) {
  gsl_vector *t = gsl_vector_calloc(M->size1), *r = gsl_vector_calloc(M->size1);
  for (int i = 0; i < nn; i++) {
    gsl_vector_set(t, (size_t)(2 * i), 1);
    gsl_vector_set(r, (size_t)(2 * i), s[i]), gsl_vector_set(r, (size_t)(2 * i + 1), 1);
  }
  m->mass_kg = m_product(M, t, t);
  m->inertia_kg_m2 = m_product(M, r, r);
  gsl_vector_free(t), gsl_vector_free(r);
}

typedef struct beam_fe {
  double *s;
  int nn;
  gsl_matrix *K, *M;
} beam_fe;

static void fe_free(beam_fe *f) {
  free(f->s);
  if (f->K) gsl_matrix_free(f->K);
  if (f->M) gsl_matrix_free(f->M);
  memset(f, 0, sizeof *f);
}

static int fe_build(const dyn_beam *b, beam_fe *f, hb_error *err) {
  memset(f, 0, sizeof *f);
  HB_CALL(check_beam(b, err));
  f->s = hb_calloc(MAX_NODES, sizeof *f->s, err);
  if (!f->s) return HB_ERR_MEM;
  f->nn = beam_nodes(b, f->s, err);
  if (f->nn < 0) return fe_free(f), f->nn;
  size_t nd = (size_t)(2 * f->nn);
  f->K = gsl_matrix_calloc(nd, nd), f->M = gsl_matrix_calloc(nd, nd);
  if (!f->K || !f->M) return fe_free(f), hb_fail(err, HB_ERR_MEM, "beam: out of memory");
  assemble(b, f->s, f->nn, f->K, f->M);
  return HB_OK;
}

/* ---- eigenproblem ------------------------------------------------------------------ */

static void store_modes(const dyn_beam *b, const beam_fe *f, const gsl_matrix *Msave,
                        const gsl_vector *eval, gsl_matrix *evec, int n_modes, dyn_beam_modes *m) {
  size_t nd = eval->size;
  gsl_vector *v = gsl_vector_alloc(nd);
  for (int r = 0; r < 2; r++)
    m->rigid_hz[r] = sqrt(fabs(gsl_vector_get(eval, (size_t)r))) / (2 * HB_PI);
  for (int i = 0; i < n_modes; i++) {
    gsl_matrix_get_col(v, evec, (size_t)(i + 2));
    double nrm = 1 / sqrt(m_product(Msave, v, v)), sgn = 1;
    int n0 = node_of(f->s, f->nn, b->point_s_m[0]);
    if (gsl_vector_get(v, (size_t)(2 * n0)) < 0) sgn = -1; /* a fixed sign: point 0 deflects + */
    m->freq_hz[i] = sqrt(fmax(gsl_vector_get(eval, (size_t)(i + 2)), 0)) / (2 * HB_PI);
    for (int p = 0; p < b->n_points; p++) {
      size_t n = (size_t)node_of(f->s, f->nn, b->point_s_m[p]);
      m->w[p][i] = sgn * nrm * gsl_vector_get(v, 2 * n);
      m->slope[p][i] = sgn * nrm * gsl_vector_get(v, 2 * n + 1);
    }
  }
  gsl_vector_free(v);
}

int dyn_beam_modes_solve(const dyn_beam *b, int n_modes, dyn_beam_modes *m, hb_error *err) {
  memset(m, 0, sizeof *m);
  beam_fe f;
  HB_CALL(fe_build(b, &f, err));
  size_t nd = (size_t)(2 * f.nn);
  if (n_modes < 0 || n_modes > DYN_BEAM_MAX_MODES || (size_t)n_modes + 2 > nd) {
    fe_free(&f);
    return hb_fail(err, HB_ERR_VALUE, "beam: %d modes asked, at most %d here", n_modes,
                   (int)fmin(DYN_BEAM_MAX_MODES, (double)nd - 2));
  }
  rigid_mass(f.M, f.s, f.nn, m);
  m->n_nodes = f.nn;
  m->n_modes = n_modes;
  gsl_matrix *Msave = gsl_matrix_alloc(nd, nd), *evec = gsl_matrix_alloc(nd, nd);
  gsl_vector *eval = gsl_vector_alloc(nd);
  gsl_eigen_gensymmv_workspace *ws = gsl_eigen_gensymmv_alloc(nd);
  int rc = HB_OK;
  if (!Msave || !evec || !eval || !ws) rc = hb_fail(err, HB_ERR_MEM, "beam: out of memory");
  if (rc == HB_OK) {
    gsl_matrix_memcpy(Msave, f.M);
    gsl_error_handler_t *old = gsl_set_error_handler_off(); /* a status, not an abort */
    if (gsl_eigen_gensymmv(f.K, f.M, eval, evec, ws))
      rc = hb_fail(err, HB_ERR_NUMERIC,
                   "beam: gsl_eigen_gensymmv failed (M not positive definite?)");
    gsl_set_error_handler(old);
  }
  if (rc == HB_OK) {
    gsl_eigen_gensymmv_sort(eval, evec, GSL_EIGEN_SORT_VAL_ASC);
    /* the two rigid-body modes must be clearly apart from the first flexible one */
    if (!(fabs(gsl_vector_get(eval, 1)) < 1e-6 * gsl_vector_get(eval, 2)))
      rc = hb_fail(err, HB_ERR_NUMERIC,
                   "beam: the rigid-body modes did not separate "
                   "(omega^2 = %g, %g; first flexible %g)",
                   gsl_vector_get(eval, 0), gsl_vector_get(eval, 1), gsl_vector_get(eval, 2));
  }
  if (rc == HB_OK) store_modes(b, &f, Msave, eval, evec, n_modes, m);
  if (ws) gsl_eigen_gensymmv_free(ws);
  if (eval) gsl_vector_free(eval);
  if (evec) gsl_matrix_free(evec);
  if (Msave) gsl_matrix_free(Msave);
  fe_free(&f);
  return rc;
}

/* ---- static deflection ------------------------------------------------------------- */

int dyn_beam_static(const dyn_beam *b, const double *f_n, double *w_m, hb_error *err) {
  beam_fe f;
  HB_CALL(fe_build(b, &f, err));
  size_t nd = (size_t)(2 * f.nn);
  int pin[2] = {node_of(f.s, f.nn, b->point_s_m[0]), node_of(f.s, f.nn, b->point_s_m[1])};
  gsl_vector *rhs = gsl_vector_calloc(nd), *u = gsl_vector_calloc(nd);
  for (int p = 0; p < b->n_points; p++) {
    size_t n = (size_t)node_of(f.s, f.nn, b->point_s_m[p]);
    gsl_vector_set(rhs, 2 * n, gsl_vector_get(rhs, 2 * n) + f_n[p]);
  }
  for (int k = 0; k < 2; k++) { /* w = 0 at the pins: unit row and column */
    size_t r = (size_t)(2 * pin[k]);
    for (size_t j = 0; j < nd; j++) gsl_matrix_set(f.K, r, j, 0), gsl_matrix_set(f.K, j, r, 0);
    gsl_matrix_set(f.K, r, r, 1);
    gsl_vector_set(rhs, r, 0);
  }
  int rc = HB_OK;
  gsl_error_handler_t *old = gsl_set_error_handler_off(); /* a status, not an abort */
  if (gsl_linalg_cholesky_decomp1(f.K) || gsl_linalg_cholesky_solve(f.K, rhs, u))
    rc = hb_fail(err, HB_ERR_NUMERIC, "beam: static solve failed");
  gsl_set_error_handler(old);
  for (int p = 0; rc == HB_OK && p < b->n_points; p++)
    w_m[p] = gsl_vector_get(u, (size_t)(2 * node_of(f.s, f.nn, b->point_s_m[p])));
  gsl_vector_free(rhs), gsl_vector_free(u);
  fe_free(&f);
  return rc;
}
