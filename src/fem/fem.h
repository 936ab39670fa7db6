/* fem — finite-element heat conduction on 8-node hexahedra (2x2x2 Gauss): conduction with
 * isotropic, optionally temperature-dependent conductivity; volumetric sources; surface
 * flux, film convection h(T - T_sink) and radiation eps*sigma*(T^4 - T_amb^4) on named
 * surfaces; assembly straight into CHOLMOD's symmetric CSC (lower triangle); steady
 * nonlinear solve (Newton on a symmetric tangent, the factorisation reused as a PCG
 * preconditioner while it still converges fast); energy balance; capacity matrix;
 * lumped nodes (well-mixed fluids as extra unknowns); transient solve by SUNDIALS IDA with
 * a CHOLMOD linear solver; export of the same problem as a CalculiX deck.
 *
 * Temperatures in kelvin, SI units throughout. Knows nothing of bearings. */
#ifndef HOTBOX_FEM_H
#define HOTBOX_FEM_H

#include "core/core.h"
#include "mesh/mesh.h"

typedef struct fem_problem fem_problem;

/* Spatially varying data: value at point x (m); ctx is the caller's. */
typedef double (*fem_field_fn)(const double x[3], void *ctx);

typedef struct fem_material {
  double k_w_mk;            /* conductivity when k_table_n == 0; > 0 */
  int k_table_n;            /* > 0: k(T) by linear interpolation, constant beyond the ends */
  const double *k_table_temp_k; /* strictly increasing */
  const double *k_table_w_mk;   /* all > 0 */
  double rho_kg_m3;         /* >= 0 (only the capacity matrix and the deck use it) */
  double cp_j_kgk;          /* >= 0 */
} fem_material;

/* The problem keeps a pointer to m: m must outlive it and must not change. The sparsity
 * pattern (mesh cells plus the couplings of surface pairs) is built at the first solve (or
 * fem_capacity / fem_tangent) after creation or after fem_add_pair, then reused
 * (fem_stats.t_pattern_s). */
int fem_problem_create(const mesh *m, fem_problem **p, hb_error *err);
void fem_problem_destroy(fem_problem **p); /* accepts NULL and *p == NULL; sets *p = NULL */

/* Directory where the fill-reducing ordering of the symbolic analysis is kept (NULL or ""
 * : none, the default), in order_<key>.bin keyed by a hash of the sparsity pattern and the
 * ordering and factor options; a later problem with the same pattern gives CHOLMOD that
 * permutation (CHOLMOD_GIVEN) and skips METIS. A file that does not match (another
 * pattern, truncated, corrupt, not a permutation) is never used: the ordering is computed
 * and the file rewritten (temporary name, then rename). The directory is created at the
 * first write; a cache that cannot be written is skipped silently. */
int fem_set_ordering_cache(fem_problem *p, const char *dir, hb_error *err);

/* Material of every cell of part (copied, tables too). Every part that has cells needs one
 * before solving; setting it again replaces it. */
int fem_set_material(fem_problem *p, int part, const fem_material *mat, hb_error *err);

/* Loads, kept in the order added (index i of fem_num_loads / fem_load_power). fn, sink_fn and
 * ctx are borrowed: they must stay valid while the problem is used. Values must be finite;
 * h >= 0, 0 <= emissivity <= 1, t_sink/t_amb >= 0 K. */
/* Volumetric source in part (W/m^3): q_w_m3, or fn(x) when fn != NULL. */
int fem_add_source(fem_problem *p, int part, double q_w_m3, fem_field_fn fn, void *ctx,
                   hb_error *err);
/* Heat flux into the body through surface (W/m^2): q_w_m2, or fn(x) when fn != NULL. */
int fem_add_flux(fem_problem *p, int surface, double q_w_m2, fem_field_fn fn, void *ctx,
                 hb_error *err);
/* Film: outflow h (T - T_sink); T_sink = t_sink_k, or sink_fn(x) when sink_fn != NULL. */
int fem_add_film(fem_problem *p, int surface, double h_w_m2k, double t_sink_k,
                 fem_field_fn sink_fn, void *ctx, hb_error *err);
/* Radiation to surroundings: outflow eps sigma (T^4 - T_amb^4). */
int fem_add_radiation(fem_problem *p, int surface, double emissivity, double t_amb_k,
                      hb_error *err);

/* ---- surface pairs ---------------------------------------------------------------------
 * Heat transfer between two named surfaces A and B that touch or face each other without
 * shared nodes (rollers on raceways, cage against rollers across a grease film, interference
 * fits of parts whose nodes are not merged). Flux from A to B per unit area of A:
 *   q(x) = h(g) (T_A(x) - T_B(p(x))),  p(x) the point of B on the normal of A's face at x,
 *   g = (p - x).n_A the gap (< 0 where B overlaps A: counted as contact, g = 0)
 *   gap pair      h = h_contact for g <= g_min,  k_medium / g for g_min < g <= g_max,
 *                 0 beyond g_max
 *   bonded pair   h = h_contact for g <= g_max (a penalty: the interface jump is q / h)
 *   field pair    h = h_seg for g <= g_max, h_seg a value per overlap (below) that the
 *                 caller sets with fem_pair_set_h from a field h(x) evaluated at each
 *                 overlap's centroid (sub-grid contact models: a rolling contact's
 *                 conductance that follows the load around a bearing); h_contact before
 * Overlaps deeper than 0.1 x the size (sqrt of the area) of the A face are not coupled (a B
 * face behind A, not touching it); B faces must face A (n_A.n_B < -0.2).
 *
 * Discretisation (mortar, integrated over A only): each A face is clipped against every B
 * face it overlaps, projected on the plane of the A face; each overlap polygon is split into
 * triangles with 6 Gauss points (degree 4) and T_B is interpolated with B's face shape
 * functions at p(x). Weak form  int_A h (T_A - T_B o p) (v_A - v_B o p) dA : symmetric, and
 * conservative by construction (what leaves A enters B, the same N on both sides); exact for
 * planar interfaces of parallelogram faces, matching or not. The geometry (overlaps, gaps,
 * h) is computed once, in fem_add_pair; the coupling is linear in T. On planar interfaces
 * A and B are interchangeable (the same overlaps); on curved ones A's normals define the
 * gap. */
typedef struct fem_pair_opts {
  double h_contact_w_m2k; /* gap: default (0) k_medium / g_min; bonded: default 1e8 W/m2K
                           * (steel 50 W/mK across 0.5 um: 1e-8 K per W/m2 of flux) */
  double k_medium_w_mk;   /* gap pairs: conductivity of the medium in the gap (0: none);
                           * must be 0 for bonded pairs */
  double g_min_m;         /* contact gap; default (0) 1e-6 m */
  double g_max_m;         /* no coupling beyond; default (0): g_min for gap pairs, 0.1 x the
                           * A face size for bonded pairs */
  int bonded;             /* 0: gap pair, 1: bonded pair */
  int field;              /* 1: field pair (h per overlap, fem_pair_set_h; h_contact the
                           * initial value, default 0; not with bonded or k_medium) */
  const char *name;       /* for messages and reports (copied); NULL: "A:B" surface names */
} fem_pair_opts;

/* Adds pair i = fem_num_pairs() - 1 between surface_a and surface_b (distinct). o may be NULL
 * (a gap pair needs h_contact or k_medium though: an error). Errors: bad surfaces or values,
 * k_medium > 0 with g_max <= g_min (the medium would never conduct), a face that is not
 * convex in its plane (names it). A pair that couples nothing is not an error (see
 * fem_pair_stats.points_coupled). Invalidates the sparsity pattern and CHOLMOD's analysis. */
int fem_add_pair(fem_problem *p, int surface_a, int surface_b, const fem_pair_opts *o,
                 hb_error *err);
int fem_num_pairs(const fem_problem *p);

typedef struct fem_pair_stats {
  const char *name;        /* valid while the problem lives */
  int surface_a, surface_b, bonded;
  double h_contact_w_m2k, k_medium_w_mk, g_min_m; /* as used (defaults resolved) */
  double g_max_m;          /* largest g_max used (bonded default: per A face) */
  hb_int faces_a;          /* faces of surface A */
  hb_int points;           /* integration points of A over facing B faces within reach */
  hb_int points_coupled;   /* of which coupled (h > 0) */
  hb_int points_contact;   /* of which in contact (g <= g_min) */
  double area_a_m2;        /* area of surface A */
  double area_coupled_m2;  /* area of A coupled to B */
  double gap_min_m, gap_max_m; /* over the coupled points (< 0: overlap); NaN when none */
  double conductance_w_k;  /* sum of h dA over the coupled points */
  double t_setup_s;        /* search, clipping and integration in fem_add_pair */
} fem_pair_stats;
/* HB_ERR_VALUE for a bad i. */
int fem_get_pair_stats(const fem_problem *p, int i, fem_pair_stats *s, hb_error *err);

/* Field pair i: h_seg = h_fn(c_seg, ctx) (W/m^2K, finite, >= 0) at the centroid c_seg of each
 * overlap's coupled points; the overlap's matrix becomes h_seg times its unit-h matrix. No
 * allocation, no change of pattern: cheap enough for every residual evaluation of a
 * transient. Updates the stats' conductance. HB_ERR_VALUE for a bad i, a pair that is not a
 * field pair, or a bad value (names the pair). */
int fem_pair_set_h(fem_problem *p, int i, fem_field_fn h_fn, void *ctx, hb_error *err);
/* Field pair i: sum over its overlaps of fn(c_seg, ctx) A_seg, A_seg the overlap's coupled
 * area (fn NULL: 1, the coupled area): what a field normalises against. NaN for a bad i or
 * a pair that is not a field pair. */
double fem_pair_field_integral(const fem_problem *p, int i, fem_field_fn fn, void *ctx);
/* Field pair i: copies the per-overlap h of pair j of src (the same surfaces and options on
 * the same mesh, e.g. a frozen copy of a problem). */
int fem_pair_copy_h(fem_problem *dst, int i, const fem_problem *src, int j, hb_error *err);

/* Power through pair i at temp_k (W): returns what leaves side A (the sum of the pair's
 * residual over A's nodes); *into_b_w (may be NULL) is what enters B, summed over B's nodes
 * independently (equal up to rounding: the pair conserves energy). NaN for a bad i. */
double fem_pair_power(const fem_problem *p, int i, const double *temp_k, double *into_b_w);

/* ---- lumped nodes ----------------------------------------------------------------------
 * A lumped node is one extra unknown temperature T_n with a heat capacity C_n (J/K): a
 * well-mixed fluid (the bearing cavity's grease and air) exchanging heat with surfaces by
 * films whose sink is T_n, and receiving power. Unknowns: mesh nodes 0..nn-1, then lumped
 * node k at index nn + k; every temperature array of the solvers (fem_solve_steady,
 * fem_energy_balance, fem_load_power, fem_tangent, fem_capacity, the transient) has
 * fem_num_dofs(p) entries. Node energy balance: sum over its films of int h (T - T_n) dA
 * + P_n = C_n dT_n/dt (0 in steady). A film to node n on surface S has the weak form
 * int_S h (T - T_n)(v - v_n) dA: symmetric tangent entries h int N_i N_j dA, -h int N_i dA
 * and h A (the node's row couples every face node: dense-ish, fine for CHOLMOD). In the
 * energy balance a node power is "in"; node films are internal (fem_stats.node_film_w).
 * Adding a node or a film to a node invalidates the pattern and CHOLMOD's analysis.
 * CalculiX export fails on problems with lumped nodes (names the node). */
/* Adds node *index (may be NULL) = fem_num_lumped() - 1; name unique, 1..63 characters;
 * capacity_j_k >= 0 (0: steady only; the transient needs > 0). */
int fem_add_lumped_node(fem_problem *p, const char *name, double capacity_j_k,
                                int *index, hb_error *err);
/* Film on surface with sink T_node: outflow h (T - T_node), h >= 0. A load (fem_num_loads),
 * kind "film_node"; its fem_load_power is the power into the body. */
int fem_add_film_to_node(fem_problem *p, int surface, double h_w_m2k, int node,
                                 hb_error *err);
/* Power into node (W, finite; negative = extracted). A load, kind "node_power". */
int fem_add_node_power(fem_problem *p, int node, double power_w, hb_error *err);
int fem_num_lumped(const fem_problem *p);
hb_int fem_num_dofs(const fem_problem *p); /* mesh nodes + lumped nodes */
const char *fem_lumped_name(const fem_problem *p, int node);  /* NULL for a bad node */
double fem_lumped_capacity(const fem_problem *p, int node);   /* J/K; NaN for a bad node */
int fem_find_lumped(const fem_problem *p, const char *name);  /* -1 when absent */
/* T of node in a solution array temp_k (fem_num_dofs entries); NaN for a bad node. */
double fem_lumped_temp(const fem_problem *p, const double *temp_k, int node);
/* Heat into node from all its films at temp_k, sum of int h (T - T_node) dA (W). */
double fem_lumped_film_heat(const fem_problem *p, int node, const double *temp_k);

/* Fill-reducing orderings. FEM_ORDER_DEFAULT is hotbox's choice, the fastest
 * analysis + factorisation measured on a 160k-cell block (METIS); FEM_ORDER_CHOLMOD is
 * CHOLMOD's own default (AMD, then METIS when AMD's fill is large, the better kept). */
enum {
  FEM_ORDER_DEFAULT = 0,
  FEM_ORDER_AMD,
  FEM_ORDER_METIS,
  FEM_ORDER_NESDIS,
  FEM_ORDER_CHOLMOD
};
/* Factorisation: supernodal LL' through BLAS (default) or simplicial LDL'. */
enum { FEM_FACTOR_SUPERNODAL = 0, FEM_FACTOR_SIMPLICIAL };
/* Linear solver of the Newton steps: the CHOLMOD factor (exact, then PCG with it on later
 * steps), conjugate gradients preconditioned by hypre's BoomerAMG, or the cheaper of the
 * two by fem_method_cost's model. */
enum { FEM_METHOD_DIRECT = 0, FEM_METHOD_AMG, FEM_METHOD_AUTO };
/* fem_steady_opts.amg_tie_block: AMG's tie block (fem_tie.c) when PCG on a fresh hierarchy
 * converges slowly (auto), always (exact) or never (off). */
enum { FEM_TIE_AUTO = 0, FEM_TIE_EXACT, FEM_TIE_OFF };

typedef struct fem_steady_opts {
  double rtol;       /* ||R||_2 <= rtol * (power scale); default 1e-10 */
  double utol_k;     /* max |dT| <= utol_k; default 1e-8 K */
  int max_iter;      /* nonlinear iterations; default 50 */
  int ordering;      /* FEM_ORDER_* */
  int factor;        /* FEM_FACTOR_* */
  int pcg_max_iter;  /* inner PCG iterations before refactoring now; default 25 */
  int pcg_fast_iter; /* more PCG iterations than this: refactor at the next step; default 10 */
  int reuse_factor;  /* 1: the first Newton step tries PCG preconditioned by the factor left
                      * by the previous solve of this problem (a coupled iteration whose
                      * tangent changed a little then needs no factorisation); it refactors
                      * when PCG is slow, as any later step does */
  int method;        /* FEM_METHOD_*; default direct */
  double amg_threshold; /* BoomerAMG's strength threshold in (0, 1); default 0.7 */
  int amg_tie_block;  /* FEM_TIE_*: exact solves on the nodes stiff surface pairs dominate,
                      * around AMG's V-cycle (fem_tie.c); default auto */
  int solves_expected; /* for auto: steady solves of this problem the caller expects (a
                        * coupled run's iterations); <= 0: 1 */
  int verbose;       /* print iterations to stderr */
} fem_steady_opts;

typedef struct fem_stats {
  int converged;
  int iterations;      /* nonlinear iterations (updates of T) */
  int factorizations;
  int analyses;        /* symbolic analyses done by this solve (0 when reused) */
  int ordering_cached; /* analyses whose permutation came from the ordering cache */
  int pcg_iterations;  /* total inner PCG iterations (the old factor's, or AMG's) */
  int method_used;     /* FEM_METHOD_DIRECT or FEM_METHOD_AMG */
  int amg_setups;      /* BoomerAMG hierarchies built */
  double t_amg_setup_s; /* their time (part of t_total_s) */
  long amg_tie_nodes;  /* the tie block of the hierarchy the solve ended with (nodes solved
                        * exactly, fem_tie.c; 0: none) */
  int line_search_cuts; /* step halvings */
  double residual_rel; /* final ||R||_2 / power scale */
  double update_k;     /* final max |dT| */
  double power_scale_w; /* sum of |nodal load terms| at the solution */
  int patterns;        /* sparsity patterns built by this solve (0 when reused) */
  double t_pattern_s;  /* the last pattern build (cells and pairs; part of t_total_s when
                        * patterns = 1) */
  double t_assembly_s, t_analysis_s, t_factor_s, t_solve_s, t_total_s;
  double factor_flops; /* CHOLMOD's flop count of one factorisation (common->fl) */
  double nnz_factor;   /* nonzeros in L (common->lnz) */
  double nnz_matrix;   /* stored nonzeros of the lower triangle of the tangent */
  const char *ordering_used; /* "amd", "metis", "nesdis", ... (static string) */
  int supernodal;      /* 1 when L is supernodal */
  /* energy balance at the solution (W): in = sources + fluxes; out = films + radiation */
  double source_w, flux_w, film_w, radiation_w;
  double power_in_w, power_out_w;
  double imbalance_rel; /* (in - out) / max(sum of positive, sum of negative bc powers) */
  /* surface pairs: internal transfers, not in power_in/out (what leaves A enters B) */
  double pair_w;          /* sum over pairs of the power leaving side A */
  double pair_mismatch_w; /* sum over pairs of |leaving A - entering B| (rounding only) */
  /* lumped nodes: power into them (part of power_in_w), and what their films take from the
   * body (internal, not in power_in/out) */
  double node_power_w, node_film_w;
} fem_stats;

/* Steady solve. temp_k (fem_num_dofs: mesh nodes, then lumped nodes) holds the initial guess on entry, the solution on exit.
 * opts may be NULL (defaults; zero fields take defaults). Non-convergence is a result
 * (st->converged = 0, HB_OK), not an error. Errors: missing material (names the part), a
 * connected region without film or radiation (undetermined temperature, names the part),
 * non-positive initial temperature on a radiating surface, cell with det J <= 0, NaN/Inf
 * in data or solution, non-positive-definite tangent (names the node). Prints a warning
 * to stderr when |imbalance_rel| > max(1e-8, 10 rtol). */
int fem_solve_steady(fem_problem *p, const fem_steady_opts *opts, double *temp_k,
                     fem_stats *st, hb_error *err);

/* 1 when this hotbox was built with hypre (FEM_METHOD_AMG works). */
int fem_amg_available(void);

/* The cost model of FEM_METHOD_AUTO: predicted wall time (s) of `solves` steady solves of
 * a problem of n unknowns and nnz stored lower-triangle entries, by the direct path and by
 * AMG-PCG. The constants were measured on the 2-core machine (results/bench/fem-amg.md). */
typedef struct fem_cost {
  double direct_s, amg_s;
  int method; /* the cheaper: FEM_METHOD_DIRECT or FEM_METHOD_AMG */
} fem_cost;
fem_cost fem_method_cost(double n, double nnz, int solves);

/* Builds the sparsity pattern and CHOLMOD's symbolic analysis for opts (NULL: defaults)
 * ahead of the first solve, which then only factors (a study's worker prepares its problem
 * while it waits for its first case). */
int fem_steady_prepare(fem_problem *p, const fem_steady_opts *opts, hb_error *err);

/* Energy balance of a temperature field (fills the balance fields of st only). */
void fem_energy_balance(const fem_problem *p, const double *temp_k, fem_stats *st);

/* Number of loads added (sources, fluxes, films, radiation, in the order added), and the
 * power of load i at temp_k (W, positive = into the body; films and radiation negative
 * when they cool). *name is its surface's name (its part's for a source), *kind one of
 * "source", "flux", "film", "radiation"; either pointer may be NULL. NaN for a bad i. */
int fem_num_loads(const fem_problem *p);
double fem_load_power(const fem_problem *p, int i, const double *temp_k, const char **name,
                    const char **kind);

/* Residual R(T) (W per node: conduction, films, radiation and pairs, minus sources and
 * fluxes; zero at a steady solution) into resid (num_nodes, may be NULL), and the symmetric
 * tangent dR/dT as used by the solve (dk/dT dropped) as a CHOLMOD-independent CSC lower
 * triangle in the solver's pattern (colptr, rowidx, val may all be NULL; else the caller
 * frees them with free()). For checks and external solvers. */
int fem_tangent(const fem_problem *p, const double *temp_k, double *resid, hb_int **colptr,
                hb_int **rowidx, double **val, hb_error *err);

/* Capacity matrix rho cp N_a N_b (consistent) or row-summed diagonal (lumped), as a
 * CHOLMOD-independent CSC lower triangle: colptr (n+1), rowidx, val; caller frees with
 * free(). Lumped gives one entry per column. */
int fem_capacity(const fem_problem *p, int lumped, hb_int **colptr, hb_int **rowidx,
                 double **val, hb_error *err);

/* Heat flux magnitude |k grad T| (W/m^2) per cell at its centre (k at the centre's T). */
int fem_cell_flux(const fem_problem *p, const double *temp_k, double *flux_w_m2,
                  hb_error *err);

/* ---- time-dependent data ---------------------------------------------------------------
 * Cheap setters of a load's coefficients by its index i (0..fem_num_loads - 1, the order of
 * the fem_add_* calls), for the transient's fem_tdep_fn: no allocation,
 * no change of pattern. The load must be of the named kind; values checked as when added.
 * A film keeps its sink function when it has one (t_sink_k is then unused). On failure
 * the message is also kept for the transient to report. */
int fem_set_film(fem_problem *p, int i, double h_w_m2k, double t_sink_k,
                         hb_error *err);
int fem_set_film_to_node(fem_problem *p, int i, double h_w_m2k, hb_error *err);
int fem_set_flux(fem_problem *p, int i, double q_w_m2, hb_error *err);
int fem_set_source(fem_problem *p, int i, double q_w_m3, hb_error *err);
int fem_set_node_power(fem_problem *p, int i, double power_w, hb_error *err);
int fem_set_radiation(fem_problem *p, int i, double emissivity, double t_amb_k,
                              hb_error *err);

/* ---- transient solve (SUNDIALS IDA + CHOLMOD) ------------------------------------------
 *   F(t, T, T') = C T' + R(t, T) = 0,   R as in fem_solve_steady (K(T) T - q(t, T)),
 *   C the capacity matrix (fem_capacity, consistent or lumped; lumped nodes C_n),
 * integrated by IDA (variable-order, variable-step BDF, SUNDIALS 6.4) with a direct
 * SUNLinearSolver on a custom SUNMatrix wrapping CHOLMOD: IDA's Jacobian callback
 * assembles J = K_t(T) + c_j C into the problem's pattern and the solver's setup factors
 * it (the symbolic analysis of the steady solver, reused), only when IDA asks for a
 * Jacobian update (first step, c_j changed by more than 25 %, convergence failure); every
 * Newton iteration in between is one cholmod_solve (IDA scales the correction by
 * 2 / (1 + c_j / c_j,setup) for the stale c_j). The dk/dT term is dropped as in the steady
 * tangent (modified Newton converges anyway).
 * Initial condition: T(t0) given; T'(t0) from C T' = -R(t0, T(t0)) (one CHOLMOD
 * factorisation and solve of C, or a division by the lumped C): consistent by construction.
 * Energy: E_in, E_out = int (in), int (out) dt (in: sources, fluxes, node powers; out: films
 * to fixed sinks, radiation) by 2-point Gauss on every internal step, on IDA's interpolant
 * (IDAGetDky) with fem_tdep_fn called at the Gauss times; stored = sum_a C_a (T_a - T_a(0))
 * = int rho cp (T - T0) dV + sum_n C_n (T_n - T_n(0)) (cp constant per material).
 * The transient needs rho cp > 0 in every part and capacity > 0 on every lumped node (an
 * error names the part or node). */

/* Called before every residual evaluation (and at the energy quadrature points) with the
 * time and temperatures (fem_num_dofs) being evaluated; may change load coefficients with
 * the fem_set_* setters of loads, must be cheap and depend on (t_s, temp_k) only (IDA
 * evaluates out of order). Returns HB_OK or a negative HB_ERR_* (stops the run: the error
 * names the time, and the setter's message when a setter failed). */
typedef int (*fem_tdep_fn)(double t_s, const double *temp_k, fem_problem *p, void *user);

typedef struct fem_transient_opts {
  double rtol;          /* IDA relative tolerance; default 1e-6 */
  double atol_k;        /* IDA absolute tolerance (K); default 1e-4 */
  int lumped_capacity;  /* 1: row-summed (diagonal) capacity; 0: consistent (default) */
  int max_order;        /* BDF order limit 1..5; default 5 */
  double max_step_s;    /* 0: no limit */
  double init_step_s;   /* 0: IDA's estimate */
  long max_steps;       /* per output interval; default 500000 */
  double lsetup_dcj;    /* refactor when c_j changed by more than this fraction since the
                         * last factorisation (IDASetDeltaCjLSetup); 0: IDA's 0.25 */
  int ordering;         /* FEM_ORDER_* (of the analysis shared with the steady solver) */
  int factor;           /* FEM_FACTOR_* */
  fem_tdep_fn tdep;     /* may be NULL (constant data) */
  void *tdep_user;
  int verbose;          /* a line per output to stderr */
} fem_transient_opts;

typedef struct fem_transient_stats {
  double t_s;                 /* time reached */
  long steps;                 /* IDA steps */
  long residuals;             /* residual evaluations (IDA's; Jacobian assembly excluded) */
  long jacobians;             /* Jacobian assemblies = factorisations requested by IDA */
  long factorizations;        /* numeric factorisations of K_t + c_j C */
  long solves;                /* cholmod_solve calls (Newton iterations) */
  long nonlin_iters, nonlin_conv_fails, err_test_fails;
  int last_order, current_order;
  double last_step_s, current_step_s;
  double t_residual_s, t_jacobian_s, t_factor_s, t_solve_s, t_energy_s, t_total_s;
  double t_analysis_s;        /* symbolic analysis done by this transient (0 when reused) */
  /* energy since t0 (J) and the power at t_s (W) */
  double energy_in_j, energy_out_j, stored_j;
  double imbalance_rel;       /* (E_in - E_out - stored) / max(|E_in|, |E_out|, |stored|) */
  double power_in_w, power_out_w;
} fem_transient_stats;

typedef struct fem_transient fem_transient;

/* Starts at t0_s from temp0_k (fem_num_dofs, copied; finite, > 0 K on radiating surfaces).
 * opts may be NULL (defaults). The problem must outlive the transient; adding loads,
 * pairs or lumped nodes while it lives is not allowed (setters are). Errors: missing
 * material, rho cp = 0 in a part or capacity 0 on a lumped node, bad options, NaN. */
int fem_transient_create(fem_problem *p, const fem_transient_opts *opts, double t0_s,
                         const double *temp0_k, fem_transient **tr, hb_error *err);
void fem_transient_destroy(fem_transient **tr); /* accepts NULL; sets *tr = NULL */

/* Integrates to t_out_s (> the current time) exactly (IDA stop time). Errors: IDA failure
 * (its message, e.g. repeated error-test or convergence failures at t), a callback error,
 * max_steps exceeded. After an error the state is the last successful step's. */
int fem_transient_advance(fem_transient *tr, double t_out_s, hb_error *err);

/* Called at each output time with the state there; HB_OK continues, a negative code
 * (e.g. HB_ERR_INTERRUPT, with a message in err) stops fem_transient_run, which returns it. */
typedef int (*fem_output_fn)(double t_s, const double *temp_k, const fem_transient_stats *st,
                             void *user, hb_error *err);
/* Advances to each of t_out[0..n_out-1] (increasing, > the current time) and calls out
 * (may be NULL) there. */
int fem_transient_run(fem_transient *tr, const double *t_out_s, int n_out, fem_output_fn out,
                      void *user, hb_error *err);
/* The same with dense output: where stop[i] is 0 the integrator does not stop at t_out_s[i]
 * but steps on (to the next stop at most) and out gets the state interpolated there on IDA's
 * polynomial (IDAGetDky), with the problem's data set at that time; where stop[i] is nonzero
 * (a kink of the inputs, a checkpoint; stop NULL: everywhere) and at the last time it stops
 * there. An interrupt (out returning HB_ERR_INTERRUPT) at an interpolated output still
 * delivers the outputs up to fem_transient_time (out's returns then ignored), so that they
 * and the state there agree, and returns HB_ERR_INTERRUPT. */
int fem_transient_run_dense(fem_transient *tr, const double *t_out_s, const unsigned char *stop,
                            int n_out, fem_output_fn out, void *user, hb_error *err);

double fem_transient_time(const fem_transient *tr);
/* Current temperatures (fem_num_dofs), valid until the next advance. */
const double *fem_transient_temp(const fem_transient *tr);
void fem_transient_get_stats(const fem_transient *tr, fem_transient_stats *st);

/* Checkpoint: time, T and T' (fem_num_dofs each, the caller's arrays) and the energy
 * accumulators. set_state restarts IDA there (IDAReInit: order 1, a new initial step);
 * dtemp_k_s may be NULL (recomputed from C T' = -R). Counters keep accumulating. */
typedef struct fem_transient_state {
  double t_s;
  double energy_in_j, energy_out_j;
  double stored_ref_j;  /* sum_a C_a T_a at the start of the run (J) */
} fem_transient_state;
int fem_transient_get_state(const fem_transient *tr, fem_transient_state *s, double *temp_k,
                            double *dtemp_k_s);
int fem_transient_set_state(fem_transient *tr, const fem_transient_state *s,
                            const double *temp_k, const double *dtemp_k_s, hb_error *err);

/* CalculiX 2.20 deck (*HEAT TRANSFER, STEADY STATE; DC3D8; *FILM, *DFLUX, *RADIATE;
 * kelvin, absolute zero 0). Spatially varying data are evaluated at each face/cell
 * centre; several loads of one kind on one face are merged into one exact equivalent.
 * Bonded pairs become *TIE (slave A, master B, POSITION TOLERANCE = g_max: exact continuity
 * where hotbox has the jump q / h_contact; node-to-face, so exact for matching interfaces
 * only: put the finer mesh on A). Gap pairs cannot be expressed: CalculiX applies
 * *GAP CONDUCTANCE only through mechanical contact, which a DC3D8 heat-transfer deck lacks;
 * the export fails naming the pair. */
enum {
  FEM_CCX_SPOOLES = 0,          /* ccx's default direct solver */
  FEM_CCX_ITERATIVE_CHOLESKY,   /* SOLVER=ITERATIVE CHOLESKY */
  FEM_CCX_ITERATIVE_SCALING,    /* SOLVER=ITERATIVE SCALING */
  FEM_CCX_PARDISO               /* SOLVER=PARDISO (only if ccx was built with it) */
};
typedef struct fem_ccx_opts {
  int solver;            /* FEM_CCX_* */
  const double *temp_k;  /* initial temperatures per node, or NULL: */
  double t_init_k;       /* uniform initial temperature; 0: mean of the film sink and
                          * radiation ambient temperatures (293.15 K without any) */
  double tol_rel;        /* *CONTROLS field tolerance (residual and correction ratios,
                          * R_n and C_n); default 1e-8 (ccx's own is 5e-3 / 2e-2) */
  double time_end_s;     /* > 0: a transient step instead (*HEAT TRANSFER, DIRECT: fixed
                          * increments of time_step_s, implicit Euler in ccx) from the
                          * initial temperatures to time_end_s, loads applied at once
                          * (ccx's default in heat transfer: checked by
                          * test_fem_transient_ccx); T printed at the end only */
  double time_step_s;    /* with time_end_s: the increment, > 0 and <= time_end_s */
  int write_surfaces;    /* 1: every named surface of the mesh as *SURFACE, NAME=S<i>_<NAME>,
                          * TYPE=ELEMENT (what mesh_import reads back; parts are the
                          * ELSETs P<i>_<NAME>) */
} fem_ccx_opts;
/* opts may be NULL (defaults). Written atomically. */
int fem_write_ccx_opts(const fem_problem *p, const char *path, const fem_ccx_opts *opts,
                       hb_error *err);
/* = fem_write_ccx_opts(p, path, NULL, err). */
int fem_write_ccx(const fem_problem *p, const char *path, hb_error *err);

/* ---- read-back (for building a copy of a problem, e.g. run_freeze_problem) ------------
 * Load i as added: kind as in fem_load_power; target the part (source) or surface, -1 for a
 * node power; value q (W/m^3, W/m^2), h (W/m^2K), emissivity or power (W, node power);
 * t_ref_k the film sink or radiation ambient; fn/ctx as given (borrowed); node the lumped
 * node of a film to a node or a node power, else -1. HB_ERR_VALUE for a bad i. */
typedef struct fem_load_info {
  const char *kind;
  int target;
  double value, t_ref_k;
  fem_field_fn fn;
  void *ctx;
  int node;
} fem_load_info;
int fem_get_load(const fem_problem *p, int i, fem_load_info *bc, hb_error *err);
/* Material of part (its k table points into p, valid while p lives); HB_ERR_VALUE for a
 * bad part or a part without a material. */
int fem_get_material(const fem_problem *p, int part, fem_material *mat, hb_error *err);
/* Options of pair i with its defaults resolved (a bonded pair's per-face g_max stays 0),
 * o->name pointing into p; fem_add_pair with them builds the same pair. */
int fem_get_pair_opts(const fem_problem *p, int i, fem_pair_opts *o, hb_error *err);

/* ---- reduced-order model (fem_rom.c) ---------------------------------------------------
 * A linear parametric model of n unknowns with affine coefficients:
 *   M T' + (K_0 + sum_i theta_i(t) K_i) T = sum_j u_j(t) b_j,   outputs z_k = c_k . T,
 * M, K_0, K_i symmetric (CSC lower triangles in one sparsity pattern: what fem_capacity and
 * fem_tangent give, so that a film's unit matrix is the difference of two tangents),
 * theta_i >= 0 (film coefficients, contact conductances by their reference, ...), u_j the
 * inputs (powers, theta_i T_sink of a film's sink). Nonlinear dependences (friction on the
 * oil temperature, films on surface temperatures) are the caller's: it evaluates theta and
 * u from the outputs at each step (fem_rom_sim).
 * Basis V (n x r, V' M V = I): the uniform field first (exact when every film to a fixed
 * sink has its sink vector among the inputs: K(theta) 1 = sum theta_i f_i), then the
 * caller's extra states (snapshots of a training trajectory, if any), then multi-point
 * rational moment matching: at each training point theta^s and real shift sigma in
 * {0, 1/1 h, 1/10 min, 1/2 min, 1/30 s} (the first `moments`) the block (K(theta^s) +
 * sigma M)^-1 B, factored by CHOLMOD, each input's
 * column scaled by its typical magnitude u_ref_j; with u_train (the inputs at the training
 * points), also the state moments (K(theta^t) + sigma M)^-1 (K(theta^t) - K(theta^p)) x^p,
 * x^p = K(theta^p)^-1 B u^p less its mean, for every other training point p: p's steady
 * field relaxing under t's coefficients (a stop from speed), which the input moments do not
 * span. All M-orthonormalised (modified Gram-Schmidt,
 * twice, dependent vectors deflated) and compressed by an SVD of the snapshots' coordinates
 * (POD in the M inner product). Size: the smallest r whose error estimate is below tol_k,
 * the estimate being max over the training and check points and the frequencies
 * 0, 2 pi / 4 h, 2 pi / 30 min, 2 pi / 5 min of |H_r(i w) - H_full(i w)| u_ref_j over every
 * output and input, H_r the transfer function of the first r basis vectors and H_full that
 * of all candidates. The exact steady error at the check points (full CHOLMOD solves) is
 * measured too (fem_rom_info.steady_err_k). */
typedef struct fem_rom fem_rom;

typedef struct fem_rom_spec {
  hb_int n;                      /* unknowns (fem_num_dofs) */
  const hb_int *colptr, *rowidx; /* the shared pattern (lower triangle) */
  const double *m_val, *k0_val;  /* capacity and K_0 values in it */
  int nk;
  const double *const *k_val;    /* nk unit matrices K_i (values in the pattern) */
  /* or sparse terms: k_pos[i] (NULL: K_i dense in the pattern) lists the k_len[i] positions
   * in the pattern (0..colptr[n]-1, increasing) of k_val[i]'s values; k_pos NULL: all dense */
  const hb_int *const *k_pos;
  const hb_int *k_len;
  int nb;
  const double *const *b;        /* nb input vectors (n each) */
  const double *u_ref;           /* nb typical magnitudes (> 0) */
  int nc;
  const double *const *c;        /* nc output functionals (n each) */
  int ns;
  const double *theta_train;     /* ns x nk training points (Krylov expansion) */
  const double *u_train;         /* ns x nb inputs there, or NULL: with them, the state moments */
  int nv;
  const double *theta_check;     /* nv x nk check points of the estimate (may be 0) */
  int moments;                   /* shifts per training point, 1..5; default (0) 4 */
  double tol_k;                  /* default (0) 0.01 (output units per u_ref) */
  int max_dim;                   /* candidates kept at most; default (0) 400 */
  long n_extra;                  /* states of the model (a trajectory's fields), n_extra x n, */
  const double *extra;           /* candidates after the uniform field, before the moments */
} fem_rom_spec;

#define FEM_ROM_MAX_CURVE 64
typedef struct fem_rom_info {
  int dim;            /* r chosen */
  int candidates;     /* M-orthonormal candidates before the truncation */
  double est_err;     /* estimate at r (output units) */
  double steady_err;  /* exact steady error at the check points with r: max |z_r - z| */
  int n_curve;        /* the estimate against the size */
  int curve_dim[FEM_ROM_MAX_CURVE];
  double curve_err[FEM_ROM_MAX_CURVE];
  double t_build_s, t_krylov_s, t_project_s;
  /* the terms' factored form K_i ~ U_i diag(lambda_i) U_i' (fem_rom_sim's right-hand side):
   * eigenpairs with |lambda| <= terms_rtol max |lambda| of the term dropped, i.e.
   * ||K_i - U_i diag(lambda_i) U_i'||_2 <= terms_err max |lambda| of K_i */
  int terms_rank; /* sum of the ranks kept */
  double terms_rtol, terms_err;
} fem_rom_info;

int fem_rom_build(const fem_rom_spec *s, fem_rom **rom, hb_error *err);
void fem_rom_destroy(fem_rom **rom);
/* The same model with only the first r basis vectors (1 <= r <= dim): the error curve. */
int fem_rom_truncated(const fem_rom *rom, int r, fem_rom **out, hb_error *err);
/* A basis of the model's own space from trajectories (proper orthogonal decomposition):
 * snap holds n_snap states (fem_rom_sim_state, rows of dim values). v gets dim vectors of dim
 * values (vector j at v + j dim), orthonormal: first the uniform field, then the principal
 * directions of the snapshots with the uniform field projected out, by decreasing singular
 * value sv[j] (sv[0]: the snapshots' norm along the uniform field). */
int fem_rom_pod_basis(const fem_rom *rom, long n_snap, const double *snap, double *v, double *sv,
                      hb_error *err);
/* The model on the span of the first q vectors of v (orthonormal, as fem_rom_pod_basis's):
 * K_i' = W' K_i W, B' = W' B, C' = C W, its terms factored anew; no output curve. Exact for
 * the uniform field when it is the first vector. */
int fem_rom_project(const fem_rom *rom, const double *v, int q, fem_rom **out, hb_error *err);
void fem_rom_get_info(const fem_rom *rom, fem_rom_info *info);
int fem_rom_dim(const fem_rom *rom);
int fem_rom_num_terms(const fem_rom *rom);   /* nk */
int fem_rom_num_inputs(const fem_rom *rom);  /* nb */
int fem_rom_num_outputs(const fem_rom *rom); /* nc */
/* The estimate per output against the size, as the build measured it (the same estimate as
 * est_err, each output's own maximum over the points, frequencies and inputs) at sizes 1, 2,
 * ... growing by ~1/8 up to dim: *n sizes dims[i] (increasing, <= fem_rom_dim) with the nc
 * estimates err[i nc + k] (K). Pointers into the model, valid while it lives. */
void fem_rom_output_curve(const fem_rom *rom, int *n, const int **dims, const double **err);
/* The smallest leading sub-basis for a purpose: the smallest size of that curve whose
 * estimate for every output out_idx[0..n_out-1] is <= tol_k, into *dim, its estimate (the
 * largest over those outputs) into *est_k (may be NULL). When no size qualifies, *dim =
 * fem_rom_dim and *est_k the estimate at the largest size of the curve. A mean of several
 * outputs is within the largest of theirs. HB_ERR_VALUE on an index outside 0..nc-1. */
int fem_rom_dim_for(const fem_rom *rom, int n_out, const int *out_idx, double tol_k, int *dim,
                    double *est_k, hb_error *err);
/* Binary file (atomic); key: a caller's 64-bit hash stored with it, read back checks it
 * (HB_ERR_VALUE on a different key: a stale file). */
int fem_rom_write(const fem_rom *rom, const char *path, uint64_t key, hb_error *err);
int fem_rom_read(const char *path, uint64_t key, fem_rom **rom, hb_error *err);
/* Steady outputs z (nc) at theta (nk) and u (nb): K_r(theta) y = B_r u. */
int fem_rom_steady(const fem_rom *rom, const double *theta, const double *u, double *z,
                   hb_error *err);

/* Integration of the reduced system by SUNDIALS CVODE (BDF): at every right-hand side the
 * caller's coef(t, z) gives theta (nk) and u (nb) from the outputs z (nc) there, so that
 * nonlinear coefficients (friction on the oil temperature, films on surface temperatures)
 * follow the reduced state continuously. coef returns HB_OK or an error it has set in err
 * (the integration stops with it).
 * Right-hand side -K_r(theta) y + B_r u without forming K_r(theta): K_0 y plus, per term,
 * theta_i K_i y with K_i dense or factored (fem_rom_info.terms_*: U_i (lambda_i .* (U_i' y))),
 * whichever costs less at the dimension used. Newton systems I + gamma K_r(theta) (symmetric
 * positive definite; the Jacobian -K_r(theta) at the last right-hand side, the
 * coefficients' own dependence on the state dropped: a modified Newton iteration) by
 * LAPACK's Cholesky (dpotrf of the BLAS library, then two triangular solves). BLAS runs on
 * one thread inside start, advance and outputs (OpenBLAS's count set to 1 and restored:
 * these operations are too small for threads, whose waiting costs more than they save; not
 * for simulations on several threads of one process at once). */
typedef int (*fem_rom_coef_fn)(double t_s, const double *z, double *theta, double *u,
                               void *user, hb_error *err);
typedef struct fem_rom_sim fem_rom_sim;
enum {
  FEM_ROM_RHS_AUTO = 0,    /* each term dense or factored, whichever is cheaper */
  FEM_ROM_RHS_DENSE = 1,   /* every term dense (exact: the reference for checks) */
  FEM_ROM_RHS_FACTORED = 2 /* every term factored */
};
enum {
  FEM_ROM_LS_CHOLESKY = 0, /* LAPACK dpotrf, two triangular solves */
  FEM_ROM_LS_DENSE_LU = 1  /* SUNDIALS' own dense LU (the reference for checks) */
};
typedef struct fem_rom_sim_opts {
  double rtol; /* CVODE's relative tolerance; 0: 1e-6 */
  int dim;     /* leading basis vectors integrated, 1..fem_rom_dim (fem_rom_dim_for); 0: all */
  int rhs;     /* FEM_ROM_RHS_* */
  int linsol;  /* FEM_ROM_LS_* */
} fem_rom_sim_opts;
typedef struct fem_rom_sim_stats {
  long steps, rhs, jacobians, coef_calls;
  long setups; /* Newton matrix factorisations */
  long err_test_fails, conv_fails;
  int dim;                                        /* basis vectors integrated */
  int dense_terms, factored_terms, factored_rank; /* the right-hand side's terms */
} fem_rom_sim_stats;
/* opts may be NULL (defaults); the outputs are those of all nc functionals on the first dim
 * vectors. HB_ERR_VALUE on a dim outside 0..fem_rom_dim. */
int fem_rom_sim_create(const fem_rom *rom, const fem_rom_sim_opts *opts, fem_rom_coef_fn coef,
                       void *user, fem_rom_sim **sim, hb_error *err);
void fem_rom_sim_destroy(fem_rom_sim **sim);
/* Starts at t0_s from the uniform field temp0_k. */
int fem_rom_sim_start(fem_rom_sim *sim, double t0_s, double temp0_k, hb_error *err);
/* Advances to t1_s > the current time (steps may go past it: the state at t1_s is
 * interpolated), but not past a time set by fem_rom_sim_stop_at. */
int fem_rom_sim_advance(fem_rom_sim *sim, double t1_s, hb_error *err);
/* No step across t_s until it is reached: an instant where coef's theta or u are not smooth in
 * time (a kink of piecewise-linear inputs), which a step across would smear (BDF's error
 * estimate assumes a smooth solution). Steps may run ahead of the last t1_s, not of a stop:
 * set each stop at the start or when the one before is reached (HB_ERR_VALUE when the
 * integration is already past t_s). */
int fem_rom_sim_stop_at(fem_rom_sim *sim, double t_s, hb_error *err);
/* Outputs z (nc) at the current time. */
void fem_rom_sim_outputs(const fem_rom_sim *sim, double *z);
void fem_rom_sim_get_stats(const fem_rom_sim *sim, fem_rom_sim_stats *st);
/* OpenBLAS's thread count set to n (>= 1): the count before, 0 when the BLAS library is not
 * OpenBLAS (nothing done). Simulations on several threads at once need 1 for the whole
 * time (start, advance and outputs then leave it alone). */
int fem_blas_threads(int n);
/* The state (the integrated dimension's coordinates) at the current time. */
void fem_rom_sim_state(const fem_rom_sim *sim, double *y);
int fem_rom_sim_dim(const fem_rom_sim *sim); /* the dimension integrated */
/* Outputs of the uniform field T (nc): the c_k . 1 T (for a cold start's coefficients). */
void fem_rom_uniform_outputs(const fem_rom *rom, double temp_k, double *z);

#endif
