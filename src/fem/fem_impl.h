/* fem internals shared by the files of src/fem (not part of the public API).
 *
 * Symbols (all SI):
 *   T_a      nodal temperature              N_a, dN_a   trilinear shape functions
 *   J        dx/dxi (3x3), detJ             G_a = grad N_a = J^-T dN_a
 *   k(T)     conductivity at the Gauss-point temperature T_g = sum_a N_a T_a
 *   R_a      residual  = int k grad N_a . grad T dV                       (conduction)
 *                      + int N_a [h (T - T_s) + eps sigma (T^4 - T_amb^4)] dA  (out)
 *                      - int N_a q_v dV - int N_a q_s dA                  (in)
 *                      + sum over pair overlaps of (Ke Te)_a            (fem_pair.c)
 *   K_ab     symmetric tangent = int k grad N_a . grad N_b dV (dk/dT dropped: Picard in k)
 *                      + int (h + 4 eps sigma T^3) N_a N_b dA            (exact for these)
 *                      + pair overlaps' Ke                               (linear: exact) */
#ifndef HOTBOX_FEM_IMPL_H
#define HOTBOX_FEM_IMPL_H

#include <cholmod.h>

#include "fem/fem.h"

/* hb_int arrays are handed to cholmod_l_* as its index arrays (Perm, p, i) without copies. */
_Static_assert(sizeof(hb_int) == sizeof(SuiteSparse_long) && (hb_int)-1 < 0,
               "hb_int must be CHOLMOD's signed cholmod_l_* index type (SuiteSparse_long)");

/* FEM_LOAD_FILM_NODE: film whose sink is lumped node `node` (outflow h (T - T_node));
 * FEM_LOAD_NODE_POWER: power `value` (W) into lumped node `node` (target unused). */
enum {
  FEM_LOAD_SOURCE = 0,
  FEM_LOAD_FLUX,
  FEM_LOAD_FILM,
  FEM_LOAD_RADIATION,
  FEM_LOAD_FILM_NODE,
  FEM_LOAD_NODE_POWER
};

typedef struct fem_amg fem_amg;

typedef struct fem_load {
  int kind;          /* FEM_LOAD_* */
  int target;        /* part for a source, surface otherwise */
  double value;      /* q (W/m^3, W/m^2), h (W/m^2K) or emissivity */
  double t_ref_k;    /* film sink or radiation ambient temperature */
  fem_field_fn fn;   /* q(x) for source/flux, T_sink(x) for a film; NULL: constant */
  void *ctx;
  int node;          /* lumped node of FEM_LOAD_FILM_NODE / FEM_LOAD_NODE_POWER */
} fem_load;

/* A lumped node (fem_lumped.c): one extra unknown, index nn + its number. */
typedef struct fem_lumped {
  char name[64];
  double capacity_j_k;
} fem_lumped;

/* Material of a part with its own copy of the k(T) table. */
typedef struct fem_part_mat {
  int set;
  fem_material m;    /* m.k_table_* point into the owned arrays below */
  double *tab_t, *tab_k;
} fem_part_mat;

/* Reference-element data, evaluated once per problem. */
typedef struct fem_ref {
  double N[8][8];        /* N[g][a] at the 8 Gauss points */
  double dN[8][8][3];    /* dN[g][a][j] = dN_a/dxi_j */
  double N0[8], dN0[8][3]; /* at the cell centre */
  double fN[4][4];       /* bilinear face: fN[g][i] at the 2x2 Gauss points */
  double fdN[4][4][2];
} fem_ref;

/* 36 entries a <= b of the symmetric 8x8 element matrix: index of (a, b). */
static inline int fem_sym_index(int a, int b) {
  if (a > b) {
    int t = a;
    a = b;
    b = t;
  }
  return b * (b + 1) / 2 + a;
}
#define FEM_NPAIR 36

/* ---- surface pairs (fem_pair.c) ------------------------------------------------------- */
/* The overlap of one A face with one B face: local nodes 0-3 on A, 4-7 on B, and its
 * constant element matrix Ke_ab = int h N_a N_b dA over the overlap, N = (N_A, -N_B o p). */
typedef struct fem_pair_seg {
  hb_int node[8];
  double Ke[FEM_NPAIR];  /* W/K */
  hb_int map[FEM_NPAIR]; /* positions in the pattern's value array (fem_pattern.c) */
} fem_pair_seg;

typedef struct fem_surf_pair {
  char name[128];
  fem_pair_stats st;     /* st.name is set when copied out (the array may move) */
  fem_pair_opts opts;    /* as resolved by fem_add_pair (opts.name unset) */
  fem_pair_seg *seg;
  hb_int nseg, cap;
  /* field pairs: per overlap the unit-h matrix, the coupled area, its centroid, h */
  double *unit;          /* nseg x FEM_NPAIR */
  double *area, *centre, *h; /* nseg, 3 nseg, nseg */
  hb_int fcap;               /* their capacity (in overlaps) */
} fem_surf_pair;

struct fem_problem {
  const mesh *m;
  hb_int nn, nc;
  hb_int ndof;         /* unknowns: nn mesh nodes, then nlumped lumped nodes */
  int np;
  fem_part_mat *mat;   /* np */
  fem_load *loads;
  int nloads, cap_loads;
  fem_ref ref;
  fem_surf_pair *pairs;
  int npairs, cap_pairs;
  fem_lumped *lumped;
  int nlumped, cap_lumped;
  hb_error set_err;    /* the last failure of a fem_set_* of a load (for the transient) */
  /* sparsity pattern of the lower triangle (CSC, sorted rows) and per cell the position
   * in the value array of each of its 36 pairs; built lazily (fem_pattern_ensure), NULL
   * cellmap = not built */
  hb_int *colptr, *rowidx, nnz;
  hb_int *cellmap;     /* FEM_NPAIR * nc */
  double t_pattern_s;
  int pattern_builds;
  int pattern_stale; /* couplings or unknowns added since the build: rebuilt when next needed */
  /* CHOLMOD: the tangent A (values assembled in place), its symbolic+numeric factor */
  cholmod_common cc;
  int cc_started;
  cholmod_sparse *A;
  cholmod_factor *L;
  int L_ordering, L_factor; /* options L was analysed with (-1: none) */
  int L_numeric;            /* L holds a numeric factorisation (of the steady tangent or
                             * of K + c_j C: whatever factorised last) */
  const char *L_ordering_name;
  char order_dir[4096]; /* fem_set_ordering_cache ("" none) */
  fem_amg *amg;         /* BoomerAMG hierarchy of the last AMG setup (NULL: none) */
  int amg_fresh_its;    /* PCG iterations it took when fresh (0: no usable hierarchy) */
  int amg_tie_on;       /* the hierarchy is set up with its tie block (fem_tie.c): with
                         * FEM_TIE_AUTO, once a fresh hierarchy alone has been slow */
  double L_flops, L_lnz;
  /* the conduction matrix's values in the pattern when every material's k is constant,
   * and the sum over cells of their magnitudes (built at the first assembly that can use
   * them; NULL: not built) */
  double *Kc, *Ka;
};

/* ---- fem_pattern.c ------------------------------------------------------------------- */
/* Builds the pattern (cells and pair segments) and the scatter maps unless built and not
 * stale; a stale one (p->pattern_stale, set by whoever adds couplings or unknowns) is
 * dropped first, with the maps, CHOLMOD's matrix and factor and the conduction matrix.
 * Takes a const problem: the pattern is a cache derived from the mesh and the pairs. */
int fem_pattern_ensure(const fem_problem *p, hb_error *err);
/* Position of entry (i, j), i >= j, in the value array; -1 when not in the pattern. */
hb_int fem_pattern_find(const fem_problem *p, hb_int i, hb_int j);

/* ---- fem_pair.c, fem_overlap.c, fem_facetree.c: surface pairs ------------------------ */
void fem_pairs_free(fem_problem *p);
/* re = Ke Te of one overlap, se = sum_b |Ke_ab Te_b| (may be NULL). */
void fem_pair_seg_residual(const fem_pair_seg *sg, const double *T, double re[8],
                           double se[8]);

/* Plane of a bilinear face (corners P, counter-clockwise seen from outside): centre c,
 * outward unit normal n (from the diagonals), in-plane axes e1, e2 and the corners in
 * them, q. */
typedef struct fem_face_plane {
  double c[3], n[3], e1[3], e2[3];
  double q[4][2];
} fem_face_plane;
/* 0, or -1 when the face is degenerate or not convex in its plane. */
int fem_face_plane_init(const double P[4][3], fem_face_plane *pl);

/* An integration point of an A/B overlap: shape functions of A at x and of B at p(x), the
 * area element of A and the gap (p - x).n_A. */
typedef struct fem_overlap_pt {
  double NA[4], NB[4];
  double dA, gap;
} fem_overlap_pt;
#define FEM_OVERLAP_MAX 84 /* 6 points on each of <= 14 fan triangles (an 8-gon has 6) */
/* Points of the overlap of face B (corners PB) with the A face of plane pl and corners PA,
 * B projected along n_A: their number (0 when B does not face A or they do not overlap), or
 * -1 when B is degenerate or not convex in A's plane. */
int fem_face_overlap(const fem_face_plane *pl, const double PA[4][3], const double PB[4][3],
                     fem_overlap_pt pts[FEM_OVERLAP_MAX]);

/* Bounding-volume tree over n boxes (lo[3], hi[3] per item, 6 doubles). */
typedef struct fem_facetree fem_facetree;
int fem_facetree_build(const double *box, hb_int n, fem_facetree **t, hb_error *err);
void fem_facetree_destroy(fem_facetree **t);
/* The items whose boxes meet [lo, hi], into *out (grown as needed; *cap its size): their
 * number, or < 0 (out of memory). */
hb_int fem_facetree_query(const fem_facetree *t, const double lo[3], const double hi[3],
                          hb_int **out, hb_int *cap, hb_error *err);

/* ---- fem_kernel.c: element and face integrals ---------------------------------------- */
void fem_ref_init(fem_ref *ref);
/* Bilinear face shape functions N[i] and dN[i] = dN_i/d(s,t) at (s, t) in [-1,1]^2. */
void fem_face_shape(double s, double t, double N[4], double dN[4][2]);
/* Conductivity of mat at T (table: linear, constant beyond the ends). */
double fem_material_k(const fem_material *mat, double t_k);
/* Coordinates X[8][3] and temperatures Te[8] (Te may be NULL when T is NULL) of cell c. */
void fem_cell_gather(const fem_problem *p, hb_int c, const double *T, double X[8][3],
                     double Te[8]);
/* grad N_a at local point with derivatives dN: G[a][i]; returns det J. */
double fem_cell_gradients(const double X[8][3], const double dN[8][3], double G[8][3]);
/* Conduction of cell c: Ke (36 pairs, may be NULL), re = Ke Te, se = sum_b |Ke_ab Te_b|
 * (may be NULL). Fails on det J <= 0 naming the part and cell. */
int fem_cell_conduction(const fem_problem *p, hb_int c, const double X[8][3],
                        const double Te[8], double *Ke, double re[8], double se[8],
                        hb_error *err);
/* Load on cell c (source) or on face (c, f) (flux, film, radiation): residual
 * contribution fe (outflow positive, per local node of the cell or face), tangent ke
 * (4x4 for faces, 8x8 pairs for a cell; NULL to skip) and the power into the body (W) by
 * integrating the load itself. *bad is set when a radiating Gauss point has T <= 0. */
int fem_load_cell(const fem_problem *p, const fem_load *ld, hb_int c, const double X[8][3],
                  double fe[8], double *power_w, hb_error *err);
int fem_load_face(const fem_problem *p, const fem_load *ld, hb_int c, int f,
                  const double X[8][3], const double Te[8], double fe[4], double ke[4][4],
                  double *power_w, int *bad, hb_error *err);
/* Face f of a cell with coordinates X: mm_ij = int N_i N_j dA, ni_i = int N_i dA (2x2 Gauss;
 * sum_i ni_i is the area). */
void fem_face_mass(const fem_ref *ref, const double X[8][3], int f, double mm[4][4],
                   double ni[4]);
/* Centre and area of face f of a cell with coordinates X (by 2x2 Gauss). */
void fem_face_centre(const fem_ref *ref, const double X[8][3], int f, double xc[3],
                     double *area);

/* ---- fem_cholmod.c ------------------------------------------------------------------- */
/* Error "what at node i (x, y, z)" (or "at lumped node 'name'"). */
int fem_node_error(const fem_problem *p, hb_int node, int code, const char *what,
                   hb_error *err);
/* p->A with the pattern (values left to the caller), allocated once. */
int fem_chol_matrix(fem_problem *p, hb_error *err);
/* Symbolic analysis of p->A into p->L unless done with these options (FEM_ORDER_* other
 * than DEFAULT, FEM_FACTOR_*); counts into st->analyses, t_analysis_s. */
int fem_chol_analyze(fem_problem *p, int ordering, int factor, fem_stats *st, hb_error *err);
/* Numeric factorisation of p->A into p->L; counts into st->factorizations, t_factor_s;
 * not positive definite names the node. */
int fem_chol_factorize(fem_problem *p, fem_stats *st, hb_error *err);
/* x = A^-1 b with the factor; X, Y, E: CHOLMOD workspace kept by the caller (start NULL,
 * free with cholmod_l_free_dense). */
int fem_chol_solve(fem_problem *p, cholmod_dense **X, cholmod_dense **Y, cholmod_dense **E,
                   const double *b, double *x, hb_error *err);

/* ---- fem_amg.c: BoomerAMG (hypre) ----------------------------------------------------- */
/* Hierarchy of p->A (values as assembled) at this strength threshold, with the tie block
 * of fem_tie.c when tie_block; counts into st->amg_setups, t_amg_setup_s. */
int fem_amg_setup(fem_problem *p, double threshold, int tie_block, fem_stats *st,
                  hb_error *err);
/* Nodes of the last hierarchy's tie block (0: none). */
long fem_amg_tie_nodes(const fem_problem *p);
/* Adds the tie block to the last hierarchy: 1 when there is one, 0 when no node is
 * tie-dominated (nothing changed), < 0 on error. */
int fem_amg_add_tie(fem_problem *p, fem_stats *st, hb_error *err);
/* z = the last hierarchy's preconditioner on r: a V-cycle (in the sweep of the tie block
 * and of the lumped nodes when there are any). */
int fem_amg_apply(fem_problem *p, const double *r, double *z, hb_error *err);
/* max over the mesh nodes of |a_jj / a_jj(setup) - 1|: how far the matrix's diagonal moved
 * since the hierarchy was built (INFINITY: no hierarchy). */
double fem_amg_drift(const fem_problem *p);
void fem_amg_free(fem_amg **a);

/* ---- fem_tie.c: the tie block of the AMG preconditioner ------------------------------ */
typedef struct fem_tie fem_tie;
/* The mesh nodes stiff surface pairs dominate at the assembled tangent, their rows and the
 * symbolic analysis of K_II; *t is NULL when there are none. */
int fem_tie_build(const fem_problem *p, fem_tie **t, hb_error *err);
void fem_tie_free(fem_tie **t);
hb_int fem_tie_nodes(const fem_tie *t);
/* K_II's numeric factorisation at the current tangent values. */
int fem_tie_factorize(fem_tie *t, const fem_problem *p, hb_error *err);
/* z_I += K_II^-1 (r - K z)_I (zero: z is 0, the residual is r). */
int fem_tie_solve_add(fem_tie *t, const fem_problem *p, const double *r, double *z, int zero,
                      hb_error *err);
/* rr = r - K z over the mesh nodes, for z nonzero on the block's nodes only. */
void fem_tie_residual(const fem_tie *t, const fem_problem *p, const double *r, const double *z,
                      double *rr);

/* ---- fem_lumped.c: lumped nodes -------------------------------------------------------- */
/* Film-to-node load ld: residual into R (faces and the node), |terms| into S (may be NULL),
 * tangent into Kx (may be NULL); power_scale accumulated. */
int fem_lumped_assemble_film(const fem_problem *p, const fem_load *ld, const double *T,
                             double *R, double *S, double *Kx, double *power_scale,
                             hb_error *err);
/* Power into the body through film-to-node load ld at T (W; the node loses as much). */
double fem_lumped_film_power(const fem_problem *p, const fem_load *ld, const double *T);
/* For union-find: calls join(a, b, ctx) for one face node of every film-to-node face and
 * the node's unknown (nn + node). */
void fem_lumped_links(const fem_problem *p, void (*join)(hb_int a, hb_int b, void *ctx),
                      void *ctx);
/* Mesh node -> coupled lumped nodes, deduplicated (CSR start[nn + 1], list of node
 * numbers); caller frees both. */
int fem_lumped_node_lists(const fem_problem *p, hb_int **start, int **list, hb_error *err);
void fem_lumped_free(fem_problem *p);

/* ---- fem_balance.c ------------------------------------------------------------------- */
/* Power in (sources, fluxes, node powers) and out (films to fixed sinks, radiation) at T,
 * W; NaN when a load cannot be evaluated. */
void fem_balance_in_out(const fem_problem *p, const double *T, double *in_w, double *out_w);

/* ---- fem_assemble.c ------------------------------------------------------------------ */
typedef struct fem_eval {
  double power_scale; /* sum over elements and load terms of |fe_a| */
  int bad_radiation;  /* some radiating Gauss point has T <= 0 */
} fem_eval;
/* R (ndof) = residual at T; S (ndof, may be NULL) = sum of |terms| per node (rounding scale);
 * Kx (nnz, may be NULL) = tangent values in the pattern. */
int fem_assemble(const fem_problem *p, const double *T, double *R, double *S, double *Kx,
                 fem_eval *ev, hb_error *err);
/* Drops the cached conduction matrix (the pattern or a material changed). */
void fem_conduction_clear(fem_problem *p);
/* y = A x for the symmetric matrix whose lower triangle is (colptr, rowidx, val). */
void fem_symv(hb_int n, const hb_int *colptr, const hb_int *rowidx, const double *val,
              const double *x, double *y);

/* ---- fem_problem.c ------------------------------------------------------------------- */
/* Every part with cells has a material; else an error naming the part. */
int fem_check_materials(const fem_problem *p, hb_error *err);
/* Every connected region of the mesh has a film or a radiation face. */
int fem_check_cooled(const fem_problem *p, hb_error *err);

/* ---- fem_load.c (a leaf: calls no other fem file) ------------------------------------- */
/* Appends a load (grows the array). */
int fem_push_load(fem_problem *p, const fem_load *ld, hb_error *err);
/* The part or surface (or lumped node) a load acts on, for messages. */
const char *fem_load_name(const fem_problem *p, const fem_load *ld);
/* part / surface is an index of the mesh; else an error saying how many there are. */
int fem_check_part(const fem_problem *p, int part, hb_error *err);
int fem_check_surface(const fem_problem *p, int surface, hb_error *err);

#endif
