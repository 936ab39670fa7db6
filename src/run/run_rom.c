/* run_rom — the reduced-order model of a case's coupled transient (run.h): the FE matrices
 * of every coefficient the coupled model sets (films by surface or role, contact pairs by
 * pattern of load, run_contact_patterns), the input vectors of every heat source (friction
 * per row and face, the films' sinks, heat on the box exterior and into the axle), the
 * outputs the heat model reads and the observation nodes; fem_rom builds the basis; the
 * coefficients come from run_model_coeffs at each step, from the reduced model's own
 * outputs. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "run/run_impl.h"

#define ROM_VERSION 9
/* Candidates kept at most: 1 + 55 training fields + 6 training points x 3 shifts x (37 inputs
 * + 5 state moments) = 812 before deflation; fem_rom's default 400 would drop the last
 * training points'. */
#define ROM_MAX_CANDIDATES 900

/* Terms (coefficients theta): the films to fixed sinks, the cavity films by role, the
 * interior films by surface, the contact pairs by row and contact, one term for a contact
 * uniform in azimuth and one per loaded azimuth bin for a contact by load (run_rom.cterm),
 * then the exterior's radiation zones. Every term is stored sparse (its nonzeros only). */
enum { T_EXT, T_AXLE, T_CUT, T_BORE, T_ROLE0, T_INT0 = T_ROLE0 + NROLE };
#define T_CONTACT0(n_int) (T_INT0 + (n_int))
/* The exterior's radiation zones: RAD_AZ sectors of azimuth x RAD_AX axial bands
 * (heat_map_surface_zones), each its own term and sink (rad_zone_terms). */
#define RAD_AZ 4
#define RAD_AX 3
#define NRADZ (RAD_AZ * RAD_AX)
/* Inputs: friction by row and face, the sinks of the four films, the extra heat inputs, the
 * radiation zones' sinks. */
/* The outer raceway's friction in three azimuth patterns (run_coeffs.az_mix): the flux input
 * uniform, then q^e and q at the reference loads per row. */
enum { U_FLUX0 = 0, U_RACEPAT0 = U_FLUX0 + RUN_ROWS * NSINK, U_SINK0 = U_RACEPAT0 + 2 * RUN_ROWS,
       U_EXTRA0 = U_SINK0 + 4, U_RAD0 = U_EXTRA0 + RUN_ROM_NEXTRA, U_N = U_RAD0 + NRADZ };
/* Outputs after the probes: run_model_temps in this order, then the radiation zones' mean
 * temperatures. */
enum { Z_CONTACT, Z_RACE = Z_CONTACT + RUN_ROWS, Z_BMEAN = Z_RACE + RUN_ROWS,
       Z_INCAV = Z_BMEAN + RUN_ROWS, Z_OUTCAV = Z_INCAV + RUN_ROWS, Z_CAV, Z_INT, Z_EXT, Z_AXLE,
       Z_CUT, Z_INTSURF0 };

struct run_rom {
  fem_rom *rom;
  int nprobe, n_int, nk, nz;
  double zone_area_m2[NRADZ]; /* of the exterior's radiation zones */
  /* the contact terms: cterm[r][c][k] the term of row r's contact c in bin k (k = 0 alone for
   * a uniform contact), -1 for none; per term its row, contact and bin (-1: uniform) */
  int cterm[RUN_ROWS][NCONTACT][RUN_GPAT];
  int n_cterm, t_rad0;
  int term_row[RUN_ROWS * NCONTACT * RUN_GPAT], term_contact[RUN_ROWS * NCONTACT * RUN_GPAT],
      term_bin[RUN_ROWS * NCONTACT * RUN_GPAT];
  int from_cache;
  double t_build_s;
  char path[4200];
};

/* The contact terms: a uniform contact one, a contact by load one per bin loaded at any
 * speed of the table (all bins when none is: its uniform shares spread over them). */
static void contact_terms(const run_case *rc, const run_speed_table *tab, run_rom *rr) {
  int nt = 0;
  for (int r = 0; r < RUN_ROWS; r++)
    for (int c = 0; c < NCONTACT; c++) {
      for (int k = 0; k < RUN_GPAT; k++) rr->cterm[r][c][k] = -1;
      if (rc->model.contact[r][c] < 0) continue;
      int by_load = run_contact_by_load(rc, c), loaded[RUN_GPAT] = {0}, any = 0;
      for (int i = 0; by_load && i < tab->n; i++)
        for (int k = 0; k < RUN_GPAT; k++)
          if (tab->e[i].rows[r].bins[k] > 0) loaded[k] = 1, any = 1;
      for (int k = 0; k < (by_load ? RUN_GPAT : 1); k++) {
        if (by_load && any && !loaded[k]) continue;
        rr->term_row[nt] = r, rr->term_contact[nt] = c, rr->term_bin[nt] = by_load ? k : -1;
        rr->cterm[r][c][k] = T_CONTACT0(rr->n_int) + nt++;
      }
    }
  rr->n_cterm = nt;
  rr->t_rad0 = T_CONTACT0(rr->n_int) + nt;
  rr->nk = rr->t_rad0 + NRADZ;
}

/* The term holding row r's contact c's share in bin k: its own, else the nearest bin's with
 * a term (a share where no table speed loads the bin: none at the table's speeds). */
static int contact_term_of(const run_rom *rr, int r, int c, int k) {
  for (int d = 0; d <= RUN_GPAT / 2; d++) {
    int a = rr->cterm[r][c][(k + d) % RUN_GPAT], b = rr->cterm[r][c][(k - d + RUN_GPAT) % RUN_GPAT];
    if (a >= 0) return a;
    if (b >= 0) return b;
  }
  return -1;
}

/* ---- the key ----------------------------------------------------------------------------- */

static uint64_t rom_key(const run_case *rc, const run_rom_opts *ro) {
  const mesh *m = case_mesh(rc->thermal);
  uint64_t h = rc->input_hash;
  int v = ROM_VERSION;
  h = hb_fnv1a(h, &v, sizeof v);
  h = hb_fnv1a(h, mesh_coords(m), (size_t)mesh_num_nodes(m) * 3 * sizeof(double));
  h = hb_fnv1a(h, mesh_cells(m), (size_t)mesh_num_cells(m) * 8 * sizeof(hb_int));
  h = hb_fnv1a(h, mesh_cell_parts(m), (size_t)mesh_num_cells(m) * sizeof(int));
  h = hb_fnv1a(h, &ro->tol_k, sizeof ro->tol_k);
  h = hb_fnv1a(h, &ro->moments, sizeof ro->moments);
  return h;
}

/* ---- coefficients ------------------------------------------------------------------------- */

static void temps_from_outputs(const run_rom *rr, const double *z, run_model_temps *t) {
  const double *q = z + rr->nprobe;
  for (int r = 0; r < RUN_ROWS; r++) {
    t->contact_k[r] = q[Z_CONTACT + r];
    t->race_outer_k[r] = q[Z_RACE + r];
    t->bearing_mean_k[r] = q[Z_BMEAN + r];
    t->inner_cavity_k[r] = q[Z_INCAV + r];
  }
  t->outer_cavity_k = q[Z_OUTCAV];
  t->cavity_k = q[Z_CAV], t->interior_k = q[Z_INT];
  t->ext_k = q[Z_EXT], t->axle_k = q[Z_AXLE], t->cut_k = q[Z_CUT];
  for (int i = 0; i < rr->n_int; i++) t->int_surf_k[i] = q[Z_INTSURF0 + i];
}

/* The exterior's radiation linearised per zone about the zone's mean T_z (z: its outputs):
 * h_z = eps sigma (T_z^2 + T_a^2)(T_z + T_a). One film h for the whole exterior left the
 * box 0.14 K off at standstill, where its hotter faces radiate more (T^4 is convex;
 * results/validation/rom.md §2e). */
static void radiation_h(const run_case *rc, const double *zt, double ta, double *h) {
  double eps = rc->heat.emissivity_exterior;
  for (int z = 0; z < NRADZ; z++) h[z] = eps > 0 ? heat_radiation_h(eps, zt[z], ta) : 0;
}

/* theta and u from the coupled model's coefficients (radiation: radiation_h by zone). */
static void theta_u(const run_rom *rr, const run_coeffs *co, double ta, const double *h_rad,
                    double friction_mult, const double *extra, double seal_w, double *th,
                    double *u) {
  th[T_EXT] = co->h_ext, th[T_AXLE] = co->h_axle, th[T_CUT] = co->h_cut;
  th[T_BORE] = co->h_bore;
  for (int k = 0; k < NROLE; k++) th[T_ROLE0 + k] = co->h_role[k];
  for (int i = 0; i < rr->n_int; i++) th[T_INT0 + i] = co->h_int[i];
  for (int i = 0; i < rr->n_cterm; i++) th[T_CONTACT0(rr->n_int) + i] = 0;
  for (int r = 0; r < RUN_ROWS; r++)
    for (int c = 0; c < NCONTACT; c++)
      for (int k = 0; k < RUN_GPAT; k++) {
        double g = co->g_w_k[r][c] * co->g_mix[r][c][k];
        int t = g != 0 ? contact_term_of(rr, r, c, k) : -1;
        if (t >= 0) th[t] += g;
      }
  for (int r = 0; r < RUN_ROWS; r++) {
    for (int k = 0; k < NSINK; k++) u[U_FLUX0 + r * NSINK + k] = friction_mult * co->flux_w[r][k];
    double p_out = friction_mult * co->flux_w[r][SINK_RACE_OUT];
    int by_load = co->flux_by_load[r][SINK_RACE_OUT];
    u[U_FLUX0 + r * NSINK + SINK_RACE_OUT] = by_load ? p_out * co->az_mix[r][0] : p_out;
    u[U_RACEPAT0 + 2 * r] = by_load ? p_out * co->az_mix[r][1] : 0;
    u[U_RACEPAT0 + 2 * r + 1] = by_load ? p_out * co->az_mix[r][2] : 0;
  }
  /* extra seal friction: half per row's seal, split between lip and counterface as the
   * model's own seal heat (halves when it has none) */
  for (int r = 0; seal_w != 0 && r < RUN_ROWS; r++) {
    double lip = co->flux_w[r][SINK_SEAL_LIP], face = co->flux_w[r][SINK_SEAL_FACE];
    double f = lip + face > 0 ? lip / (lip + face) : 0.5;
    u[U_FLUX0 + r * NSINK + SINK_SEAL_LIP] += 0.5 * seal_w * f;
    u[U_FLUX0 + r * NSINK + SINK_SEAL_FACE] += 0.5 * seal_w * (1 - f);
  }
  for (int k = 0; k < 4; k++) u[U_SINK0 + k] = th[T_EXT + k] * ta;
  for (int k = 0; k < RUN_ROM_NEXTRA; k++) u[U_EXTRA0 + k] = extra ? extra[k] : 0;
  u[U_EXTRA0 + 2] += co->cut_flux_w; /* a motor car's gearbox heat, spread on the cut */
  for (int z = 0; z < NRADZ; z++) {
    th[rr->t_rad0 + z] = h_rad[z];
    u[U_RAD0 + z] = h_rad[z] * ta;
  }
}

/* The coefficients at speed v, ambient ta and the temperatures of outputs z. */
static int coeffs_at(run_case *rc, const run_rom *rr, const run_speed_table *tab, double v,
                     double ta, const double *z, double friction_mult, const double *extra,
                     double seal_w, double bearing_w, double *th, double *u, double *power_w,
                     hb_error *err) {
  run_model_temps t;
  run_steady_result res;
  run_coeffs co;
  temps_from_outputs(rr, z, &t);
  run_speed_table_apply(rc, tab, v);
  HB_CALL(run_model_coeffs(rc, v, ta, &t, &res, &co, err));
  /* extra bearing heat spread as the friction power: its share raises the factor */
  if (bearing_w != 0 && res.power_w > 1e-9) friction_mult += bearing_w / res.power_w;
  double h_rad[NRADZ];
  radiation_h(rc, z + rr->nprobe + Z_INTSURF0 + rr->n_int, ta, h_rad);
  theta_u(rr, &co, ta, h_rad, friction_mult, extra, seal_w, th, u);
  if (power_w) *power_w = friction_mult * res.power_w;
  return HB_OK;
}

/* ---- the FE operators ----------------------------------------------------------------------- */

typedef struct ops {
  hb_int n, nnz;
  hb_int *colptr, *rowidx;
  double *m_val, *k0;
  double **k;   /* nk sparse terms: klen[i] values at positions kpos[i] */
  hb_int **kpos, *klen;
  double **b;   /* U_N */
  double **c;   /* nz */
  double u_ref[U_N];
  int nk, nz;
} ops;

static void ops_free(ops *o) {
  free(o->colptr), free(o->rowidx), free(o->m_val), free(o->k0);
  for (int i = 0; o->k && i < o->nk; i++) free(o->k[i]), free(o->kpos[i]);
  for (int i = 0; o->b && i < U_N; i++) free(o->b[i]);
  for (int i = 0; o->c && i < o->nz; i++) free(o->c[i]);
  free(o->k), free(o->kpos), free(o->klen), free(o->b), free(o->c);
}

/* Term i from its values over the whole pattern (freed): its nonzeros only. */
static int keep_sparse(ops *o, int i, double *val, hb_error *err) {
  hb_int len = 0;
  for (hb_int p = 0; p < o->nnz; p++) len += val[p] != 0;
  o->kpos[i] = hb_calloc((size_t)len + 1, sizeof **o->kpos, err);
  o->k[i] = hb_calloc((size_t)len + 1, sizeof **o->k, err);
  if (!o->kpos[i] || !o->k[i]) {
    free(val);
    return HB_ERR_MEM;
  }
  len = 0;
  for (hb_int p = 0; p < o->nnz; p++)
    if (val[p] != 0) o->kpos[i][len] = p, o->k[i][len++] = val[p];
  o->klen[i] = len;
  free(val);
  return HB_OK;
}

/* The tangent's values at temp_k with the coefficients co applied (t_sink the films' sink). */
static int tangent_with(run_case *rc, const run_coeffs *co, double t_sink, int radiate,
                        const double *temp_k, double **val, hb_error *err) {
  fem_problem *p = case_problem(rc->thermal);
  HB_CALL(run_model_apply(rc, t_sink, co, err));
  if (rc->model.ext_rad >= 0)
    HB_CALL(fem_set_radiation(p, rc->model.ext_rad,
                                      radiate ? rc->heat.emissivity_exterior : 0, t_sink, err));
  hb_int *cp, *ri;
  HB_CALL(fem_tangent(p, temp_k, NULL, &cp, &ri, val, err));
  free(cp), free(ri);
  return HB_OK;
}

/* -R(0) with the coefficients co: the load vector of the sources and sinks they set. */
static int load_with(run_case *rc, const run_coeffs *co, double t_sink, double *b, hb_error *err) {
  fem_problem *p = case_problem(rc->thermal);
  hb_int n = fem_num_dofs(p);
  double *zero = hb_calloc((size_t)n, sizeof *zero, err);
  if (!zero) return HB_ERR_MEM;
  int r = run_model_apply(rc, t_sink, co, err);
  if (r == HB_OK && rc->model.ext_rad >= 0)
    r = fem_set_radiation(p, rc->model.ext_rad, 0, t_sink, err);
  if (r == HB_OK) r = fem_tangent(p, zero, b, NULL, NULL, NULL, err);
  for (hb_int i = 0; i < n; i++) b[i] = -b[i];
  free(zero);
  return r;
}

static void zero_coeffs(const run_coeffs *ref, run_coeffs *z) {
  *z = *ref;
  memset(z->flux_w, 0, sizeof z->flux_w);
  memset(z->g_w_k, 0, sizeof z->g_w_k);
  memset(z->h_role, 0, sizeof z->h_role);
  memset(z->h_cav, 0, sizeof z->h_cav);
  memset(z->h_int, 0, sizeof z->h_int);
  z->h_ext = z->h_axle = z->h_cut = z->h_bore = 0;
  z->cut_flux_w = 0;
}

/* Term i's unit coefficient in co (a zeroed copy of the reference): a contact pair's 1 W/K,
 * uniform or in its bin's hat function (heat_map_set_contact). */
static void unit_term(const run_case *rc, const run_rom *rr, int i, run_coeffs *co) {
  const run_model *md = &rc->model;
  int n_int = md->n_int;
  if (i == T_EXT) co->h_ext = 1;
  else if (i == T_AXLE) co->h_axle = 1;
  else if (i == T_CUT) co->h_cut = 1;
  else if (i == T_BORE) co->h_bore = 1;
  else if (i < T_INT0) {
    for (int s = 0; s < md->n_cav; s++) co->h_cav[s] = md->cav_role[s] == i - T_ROLE0;
    co->h_role[i - T_ROLE0] = 1;
  } else if (i < T_CONTACT0(n_int)) {
    co->h_int[i - T_INT0] = 1;
  } else {
    int j = i - T_CONTACT0(n_int), r = rr->term_row[j], c = rr->term_contact[j];
    int k = rr->term_bin[j];
    co->g_w_k[r][c] = 1;
    co->g_by_load[r][c] = k >= 0;
    if (k >= 0) {
      memset(co->g_bins[r][c], 0, sizeof co->g_bins[r][c]);
      co->g_bins[r][c][k] = 1;
    }
  }
}

static int term_matrices(run_case *rc, const run_rom *rr, const run_coeffs *ref,
                         const double *t_ref, ops *o, hb_error *err) {
  run_coeffs z, co;
  zero_coeffs(ref, &z);
  HB_CALL(tangent_with(rc, &z, rc->heat.ambient_k, 0, t_ref, &o->k0, err));
  for (int i = 0; i < rr->t_rad0; i++) { /* the zones: rad_zone_terms */
    double *val = NULL;
    co = z;
    unit_term(rc, rr, i, &co);
    HB_CALL(tangent_with(rc, &co, rc->heat.ambient_k, 0, t_ref, &val, err));
    for (hb_int p = 0; p < o->nnz; p++) val[p] -= o->k0[p];
    HB_CALL(keep_sparse(o, i, val, err));
  }
  return HB_OK;
}

/* The exterior film matrix split by radiation zone: K_z = 1/2 (D_z K_ext + K_ext D_z), D_z the
 * node's share of its film area in zone z (the zone outputs' weights times the zone areas),
 * so that sum_z K_z = K_ext exactly and each K_z is symmetric; the zones' sinks K_z 1. */
static int rad_zone_terms(const run_case *rc, const run_rom *rr, ops *o, hb_error *err) {
  hb_int n = o->n;
  double *const *w = o->c + rr->nprobe + Z_INTSURF0 + rr->n_int;
  double *tot = hb_calloc((size_t)n, sizeof *tot, err), *d = hb_calloc((size_t)n, sizeof *d, err);
  int r = tot && d ? HB_OK : HB_ERR_MEM;
  for (int z = 0; r == HB_OK && z < NRADZ; z++)
    for (hb_int i = 0; i < n; i++) tot[i] += rr->zone_area_m2[z] * w[z][i];
  double ta = rc->heat.ambient_k;
  double h_ta = fmax(heat_radiation_h(fmax(rc->heat.emissivity_exterior, 0), ta, ta), 1);
  const hb_int *pos = o->kpos[T_EXT], len = o->klen[T_EXT];
  const double *kext = o->k[T_EXT];
  hb_int *col = hb_calloc((size_t)len + 1, sizeof *col, err);
  if (!col) r = HB_ERR_MEM;
  for (hb_int j = 0, q = 0; col && j < n; j++)
    for (; q < len && pos[q] < o->colptr[j + 1]; q++) col[q] = j;
  for (int z = 0; r == HB_OK && z < NRADZ; z++) {
    double *k = hb_calloc((size_t)o->nnz, sizeof *k, err);
    double *b = o->b[U_RAD0 + z];
    if (!k) {
      r = HB_ERR_MEM;
      break;
    }
    for (hb_int i = 0; i < n; i++) d[i] = tot[i] > 0 ? rr->zone_area_m2[z] * w[z][i] / tot[i] : 0;
    for (hb_int q = 0; q < len; q++) {
      hb_int p = pos[q], i = o->rowidx[p], j = col[q];
      k[p] = 0.5 * (d[i] + d[j]) * kext[q];
      b[i] += k[p];
      if (i != j) b[j] += k[p]; /* the lower triangle's mirror */
    }
    o->u_ref[U_RAD0 + z] = h_ta * 10; /* a 10 K change of the ambient */
    r = keep_sparse(o, rr->t_rad0 + z, k, err);
  }
  free(col);
  free(tot), free(d);
  return r;
}

static int input_vectors(run_case *rc, const run_coeffs *ref, ops *o, hb_error *err) {
  const run_model *md = &rc->model;
  run_coeffs z, co;
  zero_coeffs(ref, &z);
  for (int r = 0; r < RUN_ROWS; r++)
    for (int k = 0; k < NSINK; k++) {
      int j = U_FLUX0 + r * NSINK + k;
      o->u_ref[j] = fmax(ref->flux_w[r][k], 1);
      if (md->flux[r][k] < 0) continue;
      co = z;
      co.flux_w[r][k] = 1;
      co.flux_by_load[r][k] = 0; /* uniform: the outer raceway's patterns follow */
      HB_CALL(load_with(rc, &co, rc->heat.ambient_k, o->b[j], err));
    }
  for (int r = 0; r < RUN_ROWS; r++)
    for (int e = 0; e < 2; e++) {
      int j = U_RACEPAT0 + 2 * r + e;
      o->u_ref[j] = fmax(ref->flux_w[r][SINK_RACE_OUT], 1);
      if (md->flux[r][SINK_RACE_OUT] < 0) continue;
      co = z;
      co.flux_w[r][SINK_RACE_OUT] = 1;
      co.flux_by_load[r][SINK_RACE_OUT] = 1;
      HB_CALL(heat_azimuth_weights(&rc->friction, rc->rows[r].bins, e ? 1 : 0, 0, co.weights[r], err));
      HB_CALL(load_with(rc, &co, rc->heat.ambient_k, o->b[j], err));
    }
  for (int k = 0; k < 4; k++) {
    co = z;
    unit_term(rc, NULL, T_EXT + k, &co);
    HB_CALL(load_with(rc, &co, 1.0, o->b[U_SINK0 + k], err));
    double h[4] = {ref->h_ext, ref->h_axle, ref->h_cut, ref->h_bore};
    o->u_ref[U_SINK0 + k] = fmax(h[k], 1) * 10; /* a 10 K change of the ambient */
  }
  /* extra inputs: 1 W spread uniformly on the exterior, on its upper half, on the axle cut */
  const int surf[RUN_ROM_NEXTRA] = {md->surf_ext, md->surf_ext, md->surf_cut};
  const int half[RUN_ROM_NEXTRA] = {-1, 1, -1};
  for (int k = 0; k < RUN_ROM_NEXTRA; k++) {
    o->u_ref[U_EXTRA0 + k] = 100;
    if (surf[k] >= 0) heat_map_surface_weights(md->map, surf[k], half[k], 1.0, o->b[U_EXTRA0 + k]);
  }
  return HB_OK;
}

/* Shape-function weights of each probe, then the run_model_temps functionals. */
static int output_vectors(run_case *rc, ops *o, hb_error *err) {
  const run_model *md = &rc->model;
  const case_def *cd = rc->thermal;
  const mesh *m = case_mesh(cd);
  hb_int nn = mesh_num_nodes(m);
  double *unit = hb_calloc((size_t)o->n, sizeof *unit, err);
  if (!unit) return HB_ERR_MEM;
  int np = case_num_probes(cd);
  for (int i = 0; i < np; i++) {
    const mesh_probe *pr = &case_probes(cd)[i];
    const hb_int *nd = mesh_cells(m) + 8 * pr->cell;
    for (int a = 0; a < 8; a++) {
      unit[nd[a]] = 1;
      o->c[i][nd[a]] = mesh_interp(m, pr->cell, pr->xi, unit);
      unit[nd[a]] = 0;
    }
  }
  double **q = o->c + np;
  for (int r = 0; r < RUN_ROWS; r++) {
    double area[3] = {0, 0, 0}, total = 0;
    for (int k = 0; k < 3; k++)
      if (md->contact_surf[r][k] >= 0) {
        heat_map_surface_mean(md->map, md->contact_surf[r][k], unit, &area[k]);
        total += area[k];
      }
    for (int k = 0; k < 3; k++)
      if (md->contact_surf[r][k] >= 0)
        heat_map_surface_weights(md->map, md->contact_surf[r][k], -1, area[k] / total,
                                 q[Z_CONTACT + r]);
    if (md->contact_surf[r][1] >= 0)
      heat_map_surface_weights(md->map, md->contact_surf[r][1], -1, 1, q[Z_RACE + r]);
    else
      memcpy(q[Z_RACE + r], q[Z_CONTACT + r], (size_t)o->n * sizeof **q);
    const run_node_mean *bm = &md->bearing_mean[r];
    for (hb_int i = 0; i < bm->n; i++) q[Z_BMEAN + r][bm->node[i]] += bm->w[i];
    if (md->surf_inner[r] >= 0)
      heat_map_surface_weights(md->map, md->surf_inner[r], -1, 1, q[Z_INCAV + r]);
    else
      q[Z_INCAV + r][nn + md->cav_node] = 1;
  }
  if (md->surf_outer >= 0) heat_map_surface_weights(md->map, md->surf_outer, -1, 1, q[Z_OUTCAV]);
  else q[Z_OUTCAV][nn + md->cav_node] = 1;
  q[Z_CAV][nn + md->cav_node] = 1;
  q[Z_INT][nn + md->int_node] = 1;
  heat_map_surface_weights(md->map, md->surf_ext, -1, 1, q[Z_EXT]);
  const int opt[2] = {md->axle_surf, md->surf_cut};
  for (int k = 0; k < 2; k++) {
    if (opt[k] >= 0) heat_map_surface_weights(md->map, opt[k], -1, 1, q[Z_AXLE + k]);
    else memcpy(q[Z_AXLE + k], q[Z_EXT], (size_t)o->n * sizeof **q);
  }
  for (int i = 0; i < md->n_int; i++)
    heat_map_surface_weights(md->map, md->int_surface[i], -1, 1, q[Z_INTSURF0 + i]);
  double area[NRADZ];
  heat_map_surface_zones(md->map, md->surf_ext, RAD_AZ, RAD_AX, q + Z_INTSURF0 + md->n_int, area);
  free(unit);
  return HB_OK;
}

static int ops_alloc(ops *o, hb_int n, int nk, int nz, hb_error *err) {
  o->n = n, o->nk = nk, o->nz = nz;
  o->k = hb_calloc((size_t)nk, sizeof *o->k, err);
  o->kpos = hb_calloc((size_t)nk, sizeof *o->kpos, err);
  o->klen = hb_calloc((size_t)nk, sizeof *o->klen, err);
  o->b = hb_calloc(U_N, sizeof *o->b, err);
  o->c = hb_calloc((size_t)nz, sizeof *o->c, err);
  if (!o->k || !o->kpos || !o->klen || !o->b || !o->c) return HB_ERR_MEM;
  for (int i = 0; i < U_N; i++)
    if (!(o->b[i] = hb_calloc((size_t)n, sizeof(double), err))) return HB_ERR_MEM;
  for (int i = 0; i < nz; i++)
    if (!(o->c[i] = hb_calloc((size_t)n, sizeof(double), err))) return HB_ERR_MEM;
  return HB_OK;
}

/* Training points: the coefficients at the reference field for speeds spanning the table;
 * check points: the speeds between them, and the cold field (ambient everywhere). */
static int sample_points(run_case *rc, run_rom *rr, const run_speed_table *tab, const double *z_ref,
                         double **train, double **u_train, int *ns, double **check, int *nv,
                         hb_error *err) {
  /* speeds (km/h) at the reference field (hot) and at the ambient (cold: viscous oil, other
   * cavity films) */
  static const double train_kmh[] = {0, 150, 300, 380, 150, 300};
  static const int train_cold[] = {0, 0, 0, 0, 1, 1};
  static const double check_kmh[] = {75, 225, 340, 225};
  static const int check_cold[] = {0, 0, 0, 1};
  const int nt = 6, nc = 4, nk = rr->nk;
  *train = hb_calloc((size_t)nt * nk, sizeof **train, err);
  *check = hb_calloc((size_t)nc * nk, sizeof **check, err);
  *u_train = hb_calloc((size_t)nt * U_N, sizeof **u_train, err);
  double *u = hb_calloc(U_N, sizeof *u, err), *zc = hb_calloc((size_t)rr->nz, sizeof *zc, err);
  int r = *train && *check && *u_train && u && zc ? HB_OK : HB_ERR_MEM;
  double ta = rc->heat.ambient_k;
  for (int i = 0; i < rr->nz && zc; i++) zc[i] = ta;
  for (int i = 0; r == HB_OK && i < nt; i++)
    r = coeffs_at(rc, rr, tab, train_kmh[i] / 3.6, ta, train_cold[i] ? zc : z_ref, 1, NULL, 0, 0,
                  *train + (size_t)i * nk, *u_train + (size_t)i * U_N, NULL, err);
  for (int i = 0; r == HB_OK && i < nc; i++)
    r = coeffs_at(rc, rr, tab, check_kmh[i] / 3.6, ta, check_cold[i] ? zc : z_ref, 1, NULL, 0, 0,
                  *check + (size_t)i * nk, u, NULL, err);
  free(u), free(zc);
  *ns = nt, *nv = nc;
  return r;
}

/* The fields of a training transient every minute, candidates of the basis: the directions
 * of a stop's and a run-up's relaxing field that the moments miss (results/validation/rom.md
 * §2e). From a cold start at the case's ambient: up to the case's speed in 5 min, 15 min
 * there, a stop in 3 min, 10 min standing, up to 60 % of the speed in 5 min, 10 min there, a
 * stop in 2 min, 5 min standing (55 min; the validation profiles differ from it). */
static int training_fields(run_case *rc, const run_opts *o, long *n, double **f, hb_error *err) {
  static const double t_min[] = {0, 5, 20, 23, 33, 38, 48, 50, 55};
  static const double v_rel[] = {0, 1, 1, 0, 0, 0.6, 0.6, 0, 0};
  enum { NP = sizeof t_min / sizeof *t_min };
  double t[NP], v[NP], ta[NP];
  for (int i = 0; i < NP; i++)
    t[i] = 60 * t_min[i], v[i] = v_rel[i] * rc->dyn.speed_m_s, ta[i] = rc->heat.ambient_k;
  case_profile *prof = NULL;
  HB_CALL(case_profile_create(NP, t, v, ta, &prof, err));
  if (o && o->log) fprintf(o->log, "reduced model: a training transient (55 min from cold)\n");
  int r = run_transient_fields(rc, o, prof, 60, n, f, err);
  case_profile_destroy(&prof);
  return r;
}

/* The reference: the steady field at the case's speed and ambient. */
static int build(run_case *rc, const run_opts *o, const run_rom_opts *ro, run_rom *rr,
                 hb_error *err) {
  fem_problem *p = case_problem(rc->thermal);
  hb_int n = fem_num_dofs(p);
  double *t_ref = hb_calloc((size_t)n, sizeof *t_ref, err), *z_ref = NULL;
  double *train = NULL, *check = NULL, *u_train = NULL;
  run_steady_result *res = hb_calloc(1, sizeof *res, err);
  ops op = {0};
  const run_speed_table *tab;
  int r = t_ref && res ? HB_OK : HB_ERR_MEM;
  if (o && o->log) fprintf(o->log, "reduced model: the reference steady field\n");
  if (r == HB_OK) r = run_steady(rc, o, t_ref, res, err);
  run_coeffs ref = rc->model.coeffs;
  if (r == HB_OK) r = ops_alloc(&op, n, rr->nk, rr->nz, err);
  if (r == HB_OK) r = fem_capacity(p, 0, &op.colptr, &op.rowidx, &op.m_val, err);
  if (r == HB_OK) {
    op.nnz = op.colptr[n];
    if (o && o->log) fprintf(o->log, "reduced model: %d term matrices, %d inputs, %d outputs\n",
                             rr->nk, U_N, rr->nz);
    r = term_matrices(rc, rr, &ref, t_ref, &op, err);
  }
  if (r == HB_OK) r = input_vectors(rc, &ref, &op, err);
  if (r == HB_OK) r = output_vectors(rc, &op, err);
  if (r == HB_OK) r = rad_zone_terms(rc, rr, &op, err);
  if (r == HB_OK && !(z_ref = hb_calloc((size_t)rr->nz, sizeof *z_ref, err))) r = HB_ERR_MEM;
  for (int k = 0; r == HB_OK && k < rr->nz; k++) {
    double s = 0;
    for (hb_int i = 0; i < n; i++) s += op.c[k][i] * t_ref[i];
    z_ref[k] = s;
  }
  if (r == HB_OK) r = run_case_table(rc, o, &tab, err);
  int ns = 0, nv = 0;
  if (r == HB_OK) r = sample_points(rc, rr, tab, z_ref, &train, &u_train, &ns, &check, &nv, err);
  long n_extra = 0;
  double *extra = NULL;
  if (r == HB_OK) r = training_fields(rc, o, &n_extra, &extra, err);
  /* the problem back at the reference (outputs and later runs see the coupled loads) */
  if (r == HB_OK) r = run_model_update(rc, rc->dyn.speed_m_s, rc->heat.ambient_k, t_ref, res, err);
  if (r == HB_OK) {
    fem_rom_spec s = {.n = n, .colptr = op.colptr, .rowidx = op.rowidx, .m_val = op.m_val,
                      .k0_val = op.k0, .nk = rr->nk, .k_val = (const double *const *)op.k,
                      .k_pos = (const hb_int *const *)op.kpos, .k_len = op.klen,
                      .nb = U_N, .b = (const double *const *)op.b, .u_ref = op.u_ref,
                      .nc = rr->nz, .c = (const double *const *)op.c, .ns = ns,
                      .theta_train = train, .u_train = u_train, .nv = nv,
                      .theta_check = check, .moments = ro->moments, .tol_k = ro->tol_k,
                      .max_dim = ROM_MAX_CANDIDATES, .n_extra = n_extra, .extra = extra};
    if (o && o->log) fprintf(o->log, "reduced model: the basis (moment matching, POD)\n");
    r = fem_rom_build(&s, &rr->rom, err);
  }
  ops_free(&op);
  free(t_ref), free(z_ref), free(res), free(train), free(check), free(u_train), free(extra);
  return r;
}

int run_rom_get(run_case *rc, const run_opts *o, const run_rom_opts *ro_in, run_rom **out,
                hb_error *err) {
  double t0 = hb_time_s();
  *out = NULL;
  run_rom_opts ro = ro_in ? *ro_in : (run_rom_opts){0};
  if (!(ro.tol_k > 0)) ro.tol_k = 0.05;
  if (ro.moments <= 0) ro.moments = 3;
  run_rom *rr = hb_calloc(1, sizeof *rr, err);
  if (!rr) return HB_ERR_MEM;
  rr->nprobe = case_num_probes(rc->thermal);
  rr->n_int = rc->model.n_int;
  rr->nz = rr->nprobe + Z_INTSURF0 + rr->n_int + NRADZ;
  const run_speed_table *tab;
  int rt = run_case_table(rc, o, &tab, err);
  if (rt != HB_OK) {
    free(rr);
    return rt;
  }
  contact_terms(rc, tab, rr);
  if (heat_map_surface_zones(rc->model.map, rc->model.surf_ext, RAD_AZ, RAD_AX, NULL,
                             rr->zone_area_m2) < 0)
    memset(rr->zone_area_m2, 0, sizeof rr->zone_area_m2);
  uint64_t key = rom_key(rc, &ro);
  int r = HB_OK;
  if (rc->heat.cache_dir[0]) {
    r = hb_mkdir_p(rc->heat.cache_dir, err);
    snprintf(rr->path, sizeof rr->path, "%s/rom_%016llx.bin", rc->heat.cache_dir,
             (unsigned long long)key);
  }
  hb_error e2 = {0};
  if (r == HB_OK && rr->path[0] && !ro.rebuild && fem_rom_read(rr->path, key, &rr->rom, &e2) == HB_OK)
    rr->from_cache = 1;
  if (r == HB_OK && !rr->rom) {
    r = build(rc, o, &ro, rr, err);
    if (r == HB_OK && rr->path[0]) r = fem_rom_write(rr->rom, rr->path, key, err);
  }
  if (r == HB_OK && fem_rom_num_outputs(rr->rom) != rr->nz)
    r = hb_fail(err, HB_ERR_VALUE, "%s: %d outputs, the case has %d", rr->path,
                fem_rom_num_outputs(rr->rom), rr->nz);
  if (r < 0) {
    run_rom_destroy(&rr);
    return r;
  }
  rr->t_build_s = hb_time_s() - t0;
  *out = rr;
  return HB_OK;
}

void run_rom_destroy(run_rom **rr) {
  if (!rr || !*rr) return;
  fem_rom_destroy(&(*rr)->rom);
  free(*rr);
  *rr = NULL;
}

const fem_rom *run_rom_model(const run_rom *rr) { return rr->rom; }

int run_rom_derived(const run_rom *parent, fem_rom **model, const char *path, int from_cache,
                    run_rom **out, hb_error *err) {
  *out = NULL;
  if (fem_rom_num_outputs(*model) != parent->nz || fem_rom_num_terms(*model) != parent->nk)
    return hb_fail(err, HB_ERR_VALUE, "run_rom_derived: %d outputs and %d terms, expected %d and %d",
                   fem_rom_num_outputs(*model), fem_rom_num_terms(*model), parent->nz, parent->nk);
  run_rom *rr = hb_calloc(1, sizeof *rr, err);
  if (!rr) return HB_ERR_MEM;
  *rr = *parent;
  rr->rom = *model, *model = NULL;
  rr->from_cache = from_cache;
  snprintf(rr->path, sizeof rr->path, "%s", path ? path : "");
  *out = rr;
  return HB_OK;
}

uint64_t run_rom_case_key(const run_case *rc) {
  run_rom_opts ro = {0};
  return rom_key(rc, &ro);
}
int run_rom_from_cache(const run_rom *rr) { return rr->from_cache; }
double run_rom_time_s(const run_rom *rr) { return rr->t_build_s; }
const char *run_rom_path(const run_rom *rr) { return rr->path; }
int run_rom_num_probes(const run_rom *rr) { return rr->nprobe; }

int run_rom_dim_for_probes(const run_rom *rr, const run_case *rc, int n, const char *const *names,
                           double tol_k, int *dim, double *est_k, hb_error *err) {
  const case_def *cd = rc->thermal;
  if (n < 1) return hb_fail(err, HB_ERR_VALUE, "run_rom_dim_for_probes: no observation node");
  if (case_num_probes(cd) != rr->nprobe)
    return hb_fail(err, HB_ERR_VALUE,
                   "run_rom_dim_for_probes: the case has %d observation "
                   "nodes, the model %d",
                   case_num_probes(cd), rr->nprobe);
  int *idx = hb_calloc((size_t)n, sizeof *idx, err);
  if (!idx) return HB_ERR_MEM;
  int r = HB_OK;
  for (int j = 0; j < n && r == HB_OK; j++) {
    idx[j] = -1;
    for (int i = 0; i < rr->nprobe; i++)
      if (!strcmp(case_probes(cd)[i].name, names[j])) idx[j] = i;
    if (idx[j] < 0)
      r = hb_fail(err, HB_ERR_VALUE, "run_rom_dim_for_probes: no observation node '%s' in %s",
                  names[j], case_name(cd));
  }
  if (r == HB_OK) r = fem_rom_dim_for(rr->rom, n, idx, tol_k, dim, est_k, err);
  free(idx);
  return r;
}

/* ---- simulation ----------------------------------------------------------------------------- */

static int contact_table(run_case *rc, const run_speed_table *tab, run_contact_table *ct,
                         hb_error *err) {
  ct->vmin_m_s = 0.001 / 3.6, ct->t0_k = 233.15, ct->dt_k = 5;
  ct->log_ratio = log(400 / 3.6 / ct->vmin_m_s) / (RUN_CT_NV - 2);
  run_model_temps t;
  run_steady_result res;
  run_coeffs co;
  for (int i = 0; i < RUN_CT_NV; i++) {
    double v = i ? ct->vmin_m_s * exp((i - 1) * ct->log_ratio) : 0;
    run_speed_table_apply(rc, tab, v);
    for (int j = 0; j < RUN_CT_NT; j++) {
      double tk = ct->t0_k + j * ct->dt_k, *f = (double *)&t;
      for (size_t k = 0; k < sizeof t / sizeof(double); k++) f[k] = tk;
      HB_CALL(run_model_coeffs(rc, v, 293.15, &t, &res, &co, err));
      for (int r = 0; r < RUN_ROWS; r++)
        for (int c = 0; c < NCONTACT; c++)
          for (int k = 0; k < RUN_GPAT; k++)
            ct->g[i][j][r][c][k] = co.g_w_k[r][c] * co.g_mix[r][c][k];
    }
  }
  return HB_OK;
}

typedef struct sim_ctx {
  run_case *rc;
  const run_rom *rr;
  const run_speed_table *tab;
  const run_rom_series *s;
  double mult;
  long k; /* interval of the last call */
  double power_w;
} sim_ctx;

/* Speed, ambient, extra inputs and the friction factor at t: linear between samples. */
static void series_at(sim_ctx *c, double t, double *v, double *ta, double extra[RUN_ROM_NEXTRA],
                      double *mult, double *seal_w, double *bearing_w) {
  const run_rom_series *s = c->s;
  long k = c->k;
  while (k > 0 && t < s->t_s[k]) k--;
  while (k + 1 < s->n && t >= s->t_s[k + 1]) k++;
  c->k = k;
  double w = 0;
  if (k + 1 < s->n) w = (t - s->t_s[k]) / (s->t_s[k + 1] - s->t_s[k]);
  w = w < 0 ? 0 : (w > 1 ? 1 : w);
  long k1 = k + 1 < s->n ? k + 1 : k;
  *v = s->speed_m_s[k] + w * (s->speed_m_s[k1] - s->speed_m_s[k]);
  *ta = s->ambient_k[k] + w * (s->ambient_k[k1] - s->ambient_k[k]);
  for (int j = 0; j < RUN_ROM_NEXTRA; j++)
    extra[j] = s->extra_w[j] ? s->extra_w[j][k] + w * (s->extra_w[j][k1] - s->extra_w[j][k]) : 0;
  const double *fm = s->friction_mult_t;
  *mult = c->mult * (fm ? fm[k] + w * (fm[k1] - fm[k]) : 1);
  const double *sw = s->seal_w;
  *seal_w = sw ? sw[k] + w * (sw[k1] - sw[k]) : 0;
  const double *bw = s->bearing_w;
  *bearing_w = bw ? bw[k] + w * (bw[k1] - bw[k]) : 0;
}

static int sim_coef(double t, const double *z, double *th, double *u, void *user, hb_error *err) {
  sim_ctx *c = user;
  double v, ta, extra[RUN_ROM_NEXTRA], mult, seal, bear;
  series_at(c, t, &v, &ta, extra, &mult, &seal, &bear);
  return coeffs_at(c->rc, c->rr, c->tab, v, ta, z, mult, extra, seal, bear, th, u, &c->power_w,
                   err);
}

/* 1 when an input changes slope at sample i: the middle value off the chord of its neighbours
 * beyond floating-point rounding and, for speed and ambient, beyond the rounding of recorded
 * values (each of the three off by up to half a quantum: the middle off the chord by up to
 * one). The coefficients have a kink there. */
static int series_kink(const run_rom_series *s, long i) {
  const double *x[5 + RUN_ROM_NEXTRA] = {s->speed_m_s, s->ambient_k, s->friction_mult_t,
                                         s->seal_w, s->bearing_w};
  const double quantum[2] = {s->speed_quantum_m_s, s->ambient_quantum_k};
  for (int j = 0; j < RUN_ROM_NEXTRA; j++) x[5 + j] = s->extra_w[j];
  double d0 = s->t_s[i] - s->t_s[i - 1], d1 = s->t_s[i + 1] - s->t_s[i];
  for (int j = 0; j < 5 + RUN_ROM_NEXTRA; j++) {
    if (!x[j]) continue;
    double a = x[j][i - 1], b = x[j][i], c = x[j][i + 1];
    double scale = fmax(fmax(fabs(a), fabs(b)), fmax(fabs(c), 1));
    double tol = 1e-12 * scale + (j < 2 ? 1.000001 * quantum[j] : 0);
    if (fabs(b - (a * d1 + c * d0) / (d0 + d1)) > tol) return 1;
  }
  return 0;
}

/* The first kink at or after sample i (0 < i), n - 1 (the end) when none. */
static long next_kink(const run_rom_series *s, long i) {
  while (i < s->n - 1 && !series_kink(s, i)) i++;
  return i;
}

int run_rom_simulate(run_case *rc, const run_rom *rr, const run_rom_series *s, double *probe_k,
                     double *power_w, fem_rom_sim_stats *st, hb_error *err) {
  if (s->n < 1) return hb_fail(err, HB_ERR_VALUE, "run_rom_simulate: no samples");
  if (s->seal_w) /* the model is built at run_case_load */
    for (int r = 0; r < RUN_ROWS; r++)
      if (rc->model.flux[r][SINK_SEAL_LIP] < 0 || rc->model.flux[r][SINK_SEAL_FACE] < 0)
        return hb_fail(err, HB_ERR_VALUE, "run_rom_simulate: extra seal heat, but row %d of the "
                       "mesh has no seal lip or counterface to put it on", r);
  for (long i = 1; i < s->n; i++)
    if (!(s->t_s[i] > s->t_s[i - 1]))
      return hb_fail(err, HB_ERR_VALUE, "run_rom_simulate: times must increase (sample %ld)", i);
  const run_speed_table *tab;
  HB_CALL(run_case_table(rc, NULL, &tab, err));
  if (!rc->ctab_own) {
    rc->ctab_own = hb_calloc(1, sizeof *rc->ctab_own, err);
    if (!rc->ctab_own) return HB_ERR_MEM;
    int r = contact_table(rc, tab, rc->ctab_own, err);
    if (r < 0) {
      free(rc->ctab_own);
      rc->ctab_own = NULL;
      return r;
    }
  }
  sim_ctx c = {.rc = rc, .rr = rr, .tab = tab, .s = s, .mult = s->friction_mult > 0 ? s->friction_mult : 1};
  double *z = hb_calloc((size_t)rr->nz, sizeof *z, err), *th = hb_calloc((size_t)rr->nk, sizeof *th, err),
         *u = hb_calloc(U_N, sizeof *u, err);
  fem_rom_sim *sim = NULL;
  int r = z && th && u ? HB_OK : HB_ERR_MEM;
  rc->ctab = rc->ctab_own;
  fem_rom_sim_opts so = {.rtol = s->rtol, .dim = s->dim};
  if (r == HB_OK) r = fem_rom_sim_create(rr->rom, &so, sim_coef, &c, &sim, err);
  if (r == HB_OK) r = fem_rom_sim_start(sim, s->t_s[0], s->ambient_k[0], err);
  /* the integration stops at each kink of the inputs, each set when the one before is reached */
  long kink = s->n > 1 ? next_kink(s, 1) : 0;
  if (r == HB_OK && kink > 0 && kink < s->n - 1) r = fem_rom_sim_stop_at(sim, s->t_s[kink], err);
  for (long i = 0; r == HB_OK && i < s->n; i++) {
    if (i > 0) r = fem_rom_sim_advance(sim, s->t_s[i], err);
    if (r == HB_OK && i > 0 && i == kink && (kink = next_kink(s, i + 1)) < s->n - 1)
      r = fem_rom_sim_stop_at(sim, s->t_s[kink], err);
    if (r < 0) break;
    fem_rom_sim_outputs(sim, z);
    if (s->state) fem_rom_sim_state(sim, s->state + (size_t)i * fem_rom_sim_dim(sim));
    if (probe_k) memcpy(probe_k + (size_t)i * rr->nprobe, z, (size_t)rr->nprobe * sizeof *z);
    if (power_w) {
      r = sim_coef(s->t_s[i], z, th, u, &c, err);
      power_w[i] = c.power_w;
    }
  }
  rc->ctab = NULL;
  if (r == HB_OK && st) fem_rom_sim_get_stats(sim, st);
  fem_rom_sim_destroy(&sim);
  free(z), free(th), free(u);
  return r;
}
