/* The fem problem as a CalculiX 2.20 input deck (ccx -i job).
 *
 * Nodes and DC3D8 elements are 1-based (hotbox id + 1); VTK_HEXAHEDRON and C3D8 share the
 * node order. CalculiX numbers the faces of C3D8 as
 *   1: 1-2-3-4   2: 5-8-7-6   3: 1-5-6-2   4: 2-6-7-3   5: 3-7-8-4   6: 4-8-5-1
 * (CalculiX 2.20 manual, sec. 6.2.1); hotbox's local faces (mesh.h) are matched to them by
 * their node sets. Several loads of one kind on one face are merged into one exact
 * equivalent (CalculiX keeps one per face and label):
 *   flux       q = sum q_i
 *   film       h = sum h_i,   T_s = sum h_i T_s,i / h                     (linear in T)
 *   radiation  eps = sum eps_i, T_amb^4 = sum eps_i T_amb,i^4 / eps        (linear in T^4)
 * Spatially varying data are evaluated at face and cell centres.
 *
 * Surface pairs: a bonded pair is a *TIE of element-face surfaces (slave A, master B,
 * POSITION TOLERANCE = its largest g_max, ADJUST=NO to keep the geometry), which CalculiX
 * applies to the temperature in a heat-transfer step (checked with ccx 2.20); it is exact
 * continuity where hotbox has the penalty jump q / h_contact. A gap pair has no equivalent:
 * *GAP CONDUCTANCE acts only through mechanical contact (*CONTACT PAIR needs displacement
 * degrees of freedom, which DC3D8 lacks: ccx then starts a static analysis and diverges). */
#include <ctype.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fem/fem_impl.h"

static const int CCX_FACE[6][4] = {{0, 1, 2, 3}, {4, 7, 6, 5}, {0, 4, 5, 1},
                                   {1, 5, 6, 2}, {2, 6, 7, 3}, {3, 7, 4, 0}};

static int same_set(const int a[4], const int b[4]) {
  for (int i = 0; i < 4; i++) {
    int found = 0;
    for (int j = 0; j < 4; j++) found |= a[i] == b[j];
    if (!found) return 0;
  }
  return 1;
}

/* CalculiX face number (1..6) of hotbox local face f. */
static int ccx_face(int f) {
  for (int k = 0; k < 6; k++)
    if (same_set(MESH_HEX_FACE[f], CCX_FACE[k])) return k + 1;
  return 0;
}

/* A name CalculiX accepts: letters, digits and '_' , at most 60 characters. */
static void ccx_name(char *out, size_t size, const char *prefix, int id, const char *name) {
  int n = snprintf(out, size, "%s%d_", prefix, id);
  size_t k = (size_t)(n > 0 ? n : 0);
  for (const char *s = name ? name : ""; *s && k + 1 < size && k < 60; s++)
    out[k++] = isalnum((unsigned char)*s) ? (char)toupper((unsigned char)*s) : '_';
  out[k] = 0;
}

/* A real as CalculiX reads it: ccx 2.20 parses a real data field from its first 20
 * characters only (read(textpart(k)(1:20),'(f20.0)'), e.g. nodes.f), silently dropping the
 * rest, so "-5.51091059616309e-18" (21 characters, %.15g of a rounding-level coordinate)
 * is read as -0.551091059616309 and "-0.000123456789012345" loses a digit. Print the most
 * significant digits (at most 15) that fit in 20 characters; %.13g always fits. */
#define CCX_REAL 32
static const char *ccx_real(char buf[CCX_REAL], double v) {
  for (int prec = 15; prec > 1; prec--) {
    int n = snprintf(buf, CCX_REAL, "%.*g", prec, v);
    if (n > 0 && n <= 20) return buf;
  }
  snprintf(buf, CCX_REAL, "%.1g", v);
  return buf;
}

typedef struct face_rec {
  hb_int cell;
  int face, kind;
  double a, b; /* flux: q, 0; film: h, h T_s; radiation: eps, eps T_amb^4 */
} face_rec;

static int cmp_rec(const void *x, const void *y) {
  const face_rec *a = x, *b = y;
  if (a->kind != b->kind) return a->kind - b->kind;
  if (a->cell != b->cell) return a->cell < b->cell ? -1 : 1;
  return a->face - b->face;
}

static double face_value(const fem_problem *p, const fem_load *ld, hb_int c, int f) {
  double X[8][3], xc[3], area;
  if (!ld->fn) return ld->kind == FEM_LOAD_FILM ? ld->t_ref_k : ld->value;
  fem_cell_gather(p, c, NULL, X, NULL);
  fem_face_centre(&p->ref, X, f, xc, &area);
  return ld->fn(xc, ld->ctx);
}

static face_rec make_rec(const fem_problem *p, const fem_load *ld, hb_int c, int f) {
  face_rec r = {c, f, ld->kind, ld->value, 0};
  double v = face_value(p, ld, c, f);
  if (ld->kind == FEM_LOAD_FLUX) r.a = v;
  if (ld->kind == FEM_LOAD_FILM) r.b = ld->value * v;
  if (ld->kind == FEM_LOAD_RADIATION) r.b = ld->value * pow(ld->t_ref_k, 4);
  return r;
}

static int collect_faces(const fem_problem *p, face_rec **out, hb_int *nout, hb_error *err) {
  hb_int total = 0;
  for (int i = 0; i < p->nloads; i++) {
    if (p->loads[i].kind == FEM_LOAD_SOURCE) continue;
    hb_int n;
    const hb_int *fc;
    const int *ff;
    mesh_surface_faces(p->m, p->loads[i].target, &n, &fc, &ff);
    total += n;
  }
  face_rec *r = hb_calloc((size_t)total, sizeof *r, err);
  if (!r) return HB_ERR_MEM;
  hb_int k = 0;
  for (int i = 0; i < p->nloads; i++) {
    const fem_load *ld = &p->loads[i];
    if (ld->kind == FEM_LOAD_SOURCE) continue;
    hb_int n;
    const hb_int *fc;
    const int *ff;
    mesh_surface_faces(p->m, ld->target, &n, &fc, &ff);
    for (hb_int j = 0; j < n; j++) r[k++] = make_rec(p, ld, fc[j], ff[j]);
  }
  qsort(r, (size_t)total, sizeof *r, cmp_rec);
  *out = r;
  *nout = total;
  return HB_OK;
}

static void write_face_rec(FILE *f, const face_rec *r, int *last_kind) {
  static const char *card[] = {"", "*DFLUX", "*FILM", "*RADIATE"};
  if (r->kind == FEM_LOAD_FILM || r->kind == FEM_LOAD_RADIATION) {
    if (!(r->a > 0)) return; /* h or eps = 0: no load */
  }
  if (r->kind != *last_kind) {
    fprintf(f, "%s\n", card[r->kind]);
    *last_kind = r->kind;
  }
  long long eid = (long long)r->cell + 1;
  int face = ccx_face(r->face);
  char b1[CCX_REAL], b2[CCX_REAL];
  if (r->kind == FEM_LOAD_FLUX)
    fprintf(f, "%lld, S%d, %s\n", eid, face, ccx_real(b1, r->a));
  else if (r->kind == FEM_LOAD_FILM)
    fprintf(f, "%lld, F%d, %s, %s\n", eid, face, ccx_real(b1, r->b / r->a),
            ccx_real(b2, r->a));
  else
    fprintf(f, "%lld, R%d, %s, %s\n", eid, face, ccx_real(b1, pow(r->b / r->a, 0.25)),
            ccx_real(b2, r->a));
}

/* Merged face loads, one *DFLUX / *FILM / *RADIATE block each. */
static int write_face_loads(const fem_problem *p, FILE *f, hb_error *err) {
  face_rec *r = NULL;
  hb_int n = 0;
  HB_CALL(collect_faces(p, &r, &n, err));
  int last_kind = -1;
  for (hb_int i = 0; i < n;) {
    face_rec m = r[i];
    hb_int j = i + 1;
    for (; j < n && cmp_rec(&r[j], &m) == 0; j++) {
      m.a += r[j].a;
      m.b += r[j].b;
    }
    write_face_rec(f, &m, &last_kind);
    i = j;
  }
  free(r);
  return HB_OK;
}

/* Volumetric sources: *DFLUX BF per cell, all sources of the cell's part summed. */
static int write_body_flux(const fem_problem *p, FILE *f, hb_error *err) {
  int any = 0;
  for (int i = 0; i < p->nloads; i++) any |= p->loads[i].kind == FEM_LOAD_SOURCE;
  if (!any) return HB_OK;
  const int *cp = mesh_cell_parts(p->m);
  fprintf(f, "*DFLUX\n");
  for (hb_int c = 0; c < p->nc; c++) {
    double q = 0, X[8][3], xc[3] = {0, 0, 0};
    int hit = 0;
    fem_cell_gather(p, c, NULL, X, NULL);
    for (int a = 0; a < 8; a++)
      for (int k = 0; k < 3; k++) xc[k] += 0.125 * X[a][k];
    for (int i = 0; i < p->nloads; i++) {
      const fem_load *ld = &p->loads[i];
      if (ld->kind != FEM_LOAD_SOURCE || ld->target != cp[c]) continue;
      q += ld->fn ? ld->fn(xc, ld->ctx) : ld->value;
      hit = 1;
    }
    char b[CCX_REAL];
    if (hit) fprintf(f, "%lld, BF, %s\n", (long long)c + 1, ccx_real(b, q));
  }
  (void)err;
  return HB_OK;
}

static void write_mesh(const fem_problem *p, FILE *f) {
  const double *x = mesh_coords(p->m);
  fprintf(f, "*NODE, NSET=NALL\n");
  char b0[CCX_REAL], b1[CCX_REAL], b2[CCX_REAL];
  for (hb_int i = 0; i < p->nn; i++)
    fprintf(f, "%lld, %s, %s, %s\n", (long long)i + 1, ccx_real(b0, x[3 * i]),
            ccx_real(b1, x[3 * i + 1]), ccx_real(b2, x[3 * i + 2]));
  const hb_int *cells = mesh_cells(p->m);
  const int *cp = mesh_cell_parts(p->m);
  for (int part = 0; part < p->np; part++) {
    int header = 0;
    char name[96];
    ccx_name(name, sizeof name, "P", part, mesh_part_name(p->m, part));
    for (hb_int c = 0; c < p->nc; c++) {
      if (cp[c] != part) continue;
      if (!header) fprintf(f, "*ELEMENT, TYPE=DC3D8, ELSET=%s\n", name);
      header = 1;
      const hb_int *n = cells + 8 * c;
      fprintf(f, "%lld", (long long)c + 1);
      for (int a = 0; a < 8; a++) fprintf(f, ", %lld", (long long)n[a] + 1);
      fprintf(f, "\n");
    }
  }
}

static void write_surface(const fem_problem *p, FILE *f, const char *name, int surface) {
  hb_int n;
  const hb_int *fc;
  const int *ff;
  mesh_surface_faces(p->m, surface, &n, &fc, &ff);
  fprintf(f, "*SURFACE, NAME=%s, TYPE=ELEMENT\n", name);
  for (hb_int j = 0; j < n; j++) fprintf(f, "%lld, S%d\n", (long long)fc[j] + 1, ccx_face(ff[j]));
}

/* Every named surface (fem_ccx_opts.write_surfaces), model data. */
static void write_named_surfaces(const fem_problem *p, FILE *f) {
  for (int s = 0; s < mesh_num_surfaces(p->m); s++) {
    char name[96];
    ccx_name(name, sizeof name, "S", s, mesh_surface_name(p->m, s));
    write_surface(p, f, name, s);
  }
}

/* Bonded pairs as *TIE (model data, before the step). */
static void write_ties(const fem_problem *p, FILE *f) {
  for (int i = 0; i < p->npairs; i++) {
    const fem_surf_pair *sp = &p->pairs[i];
    char sa[96], sb[96], tie[96];
    ccx_name(sa, sizeof sa, "PA", i, sp->name);
    ccx_name(sb, sizeof sb, "PB", i, sp->name);
    ccx_name(tie, sizeof tie, "T", i, sp->name);
    write_surface(p, f, sa, sp->st.surface_a);
    write_surface(p, f, sb, sp->st.surface_b);
    fprintf(f, "*TIE, NAME=%s, POSITION TOLERANCE=%.9g, ADJUST=NO\n%s, %s\n", tie,
            sp->st.g_max_m, sa, sb);
  }
}

static int check_pairs(const fem_problem *p, hb_error *err) {
  for (int i = 0; i < p->npairs; i++)
    if (!p->pairs[i].st.bonded)
      return hb_fail(err, HB_ERR_VALUE,
                     "fem_write_ccx: gap pair '%s' cannot be exported: CalculiX applies *GAP "
                     "CONDUCTANCE only through mechanical contact (*CONTACT PAIR), which a "
                     "DC3D8 heat-transfer deck lacks (bonded pairs are exported as *TIE)",
                     p->pairs[i].name);
  return HB_OK;
}

static int part_has_cells(const fem_problem *p, int part) {
  const int *cp = mesh_cell_parts(p->m);
  for (hb_int c = 0; c < p->nc; c++)
    if (cp[c] == part) return 1;
  return 0;
}

static void write_materials(const fem_problem *p, FILE *f) {
  for (int part = 0; part < p->np; part++) {
    if (!part_has_cells(p, part)) continue;
    const fem_material *m = &p->mat[part].m;
    char mname[96], ename[96];
    ccx_name(mname, sizeof mname, "M", part, mesh_part_name(p->m, part));
    ccx_name(ename, sizeof ename, "P", part, mesh_part_name(p->m, part));
    char b1[CCX_REAL], b2[CCX_REAL];
    fprintf(f, "*MATERIAL, NAME=%s\n*CONDUCTIVITY\n", mname);
    if (m->k_table_n == 0) fprintf(f, "%s\n", ccx_real(b1, m->k_w_mk));
    for (int i = 0; i < m->k_table_n; i++)
      fprintf(f, "%s, %s\n", ccx_real(b1, m->k_table_w_mk[i]),
              ccx_real(b2, m->k_table_temp_k[i]));
    fprintf(f, "*DENSITY\n%s\n*SPECIFIC HEAT\n%s\n", ccx_real(b1, m->rho_kg_m3),
            ccx_real(b2, m->cp_j_kgk));
    fprintf(f, "*SOLID SECTION, ELSET=%s, MATERIAL=%s\n", ename, mname);
  }
}

/* Mean of the film sinks and radiation ambients (constant ones), else 293.15 K. */
static double default_t_init(const fem_problem *p) {
  double s = 0;
  int n = 0;
  for (int i = 0; i < p->nloads; i++) {
    const fem_load *ld = &p->loads[i];
    if ((ld->kind == FEM_LOAD_FILM && !ld->fn) || ld->kind == FEM_LOAD_RADIATION) {
      s += ld->t_ref_k;
      n++;
    }
  }
  return n ? s / n : 293.15;
}

static void write_initial(const fem_problem *p, const fem_ccx_opts *o, FILE *f) {
  fprintf(f, "*PHYSICAL CONSTANTS, ABSOLUTE ZERO=0, STEFAN BOLTZMANN=%.10g\n",
          HB_STEFAN_BOLTZMANN);
  fprintf(f, "*INITIAL CONDITIONS, TYPE=TEMPERATURE\n");
  char b[CCX_REAL];
  if (o->temp_k) {
    for (hb_int i = 0; i < p->nn; i++)
      fprintf(f, "%lld, %s\n", (long long)i + 1, ccx_real(b, o->temp_k[i]));
    return;
  }
  fprintf(f, "NALL, %s\n", ccx_real(b, o->t_init_k > 0 ? o->t_init_k : default_t_init(p)));
}

static const char *solver_param(int solver) {
  switch (solver) {
  case FEM_CCX_ITERATIVE_CHOLESKY: return ", SOLVER=ITERATIVE CHOLESKY";
  case FEM_CCX_ITERATIVE_SCALING: return ", SOLVER=ITERATIVE SCALING";
  case FEM_CCX_PARDISO: return ", SOLVER=PARDISO";
  default: return ", SOLVER=SPOOLES";
  }
}

/* Transient: INC large enough for the fixed increments; output at the last one only. */
static void write_procedure(const fem_ccx_opts *o, FILE *f, long *incs) {
  *incs = 1;
  if (!(o->time_end_s > 0)) {
    fprintf(f, "*STEP\n*HEAT TRANSFER, STEADY STATE%s\n1., 1.\n", solver_param(o->solver));
    return;
  }
  *incs = (long)ceil(o->time_end_s / o->time_step_s - 1e-9);
  char b1[CCX_REAL], b2[CCX_REAL];
  fprintf(f, "*STEP, INC=%ld\n*HEAT TRANSFER, DIRECT%s\n%s, %s\n", *incs + 10,
          solver_param(o->solver), ccx_real(b1, o->time_step_s), ccx_real(b2, o->time_end_s));
}

static int write_step(const fem_problem *p, const fem_ccx_opts *o, FILE *f, hb_error *err) {
  long incs;
  write_procedure(o, f, &incs);
  double tol = o->tol_rel > 0 ? o->tol_rel : 1e-8;
  fprintf(f, "*CONTROLS, PARAMETERS=FIELD\n%.3g, %.3g\n", tol, tol);
  HB_CALL(write_face_loads(p, f, err));
  HB_CALL(write_body_flux(p, f, err));
  fprintf(f, "*NODE PRINT, NSET=NALL, FREQUENCY=%ld\nNT\n*NODE FILE, FREQUENCY=%ld\nNT\n"
             "*END STEP\n", incs, incs);
  return HB_OK;
}

int fem_write_ccx_opts(const fem_problem *p, const char *path, const fem_ccx_opts *opts,
                       hb_error *err) {
  fem_ccx_opts o = {0};
  if (opts) o = *opts;
  if (o.solver < FEM_CCX_SPOOLES || o.solver > FEM_CCX_PARDISO)
    return hb_fail(err, HB_ERR_VALUE, "fem_write_ccx: unknown solver %d", o.solver);
  if (o.time_end_s != 0 && !(o.time_end_s > 0 && o.time_step_s > 0 &&
                             o.time_step_s <= o.time_end_s && isfinite(o.time_end_s)))
    return hb_fail(err, HB_ERR_VALUE,
                   "fem_write_ccx: transient time_end_s = %g needs 0 < time_step_s (%g) <= "
                   "time_end_s", o.time_end_s, o.time_step_s);
  HB_CALL(fem_check_materials(p, err));
  HB_CALL(check_pairs(p, err));
  if (p->nlumped > 0)
    return hb_fail(err, HB_ERR_VALUE,
                   "fem_write_ccx: lumped node '%s' cannot be exported (a DC3D8 deck has no "
                   "node outside the mesh; CalculiX needs fluid network elements for it)",
                   p->lumped[0].name);
  hb_out out;
  HB_CALL(hb_out_open(&out, path, err));
  FILE *f = out.f;
  fprintf(f, "** hotbox %s: steady heat conduction, %lld nodes, %lld DC3D8 cells; SI units, "
             "kelvin\n*HEADING\nhotbox fem export\n",
          HOTBOX_VERSION, (long long)p->nn, (long long)p->nc);
  write_mesh(p, f);
  write_materials(p, f);
  if (o.write_surfaces) write_named_surfaces(p, f);
  write_ties(p, f);
  write_initial(p, &o, f);
  int rc = write_step(p, &o, f, err);
  if (rc < 0) {
    hb_out_abort(&out);
    return rc;
  }
  return hb_out_commit(&out, err);
}

int fem_write_ccx(const fem_problem *p, const char *path, hb_error *err) {
  return fem_write_ccx_opts(p, path, NULL, err);
}
