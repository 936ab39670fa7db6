/* Algebraic multigrid for the steady solver: hypre's BoomerAMG on the tangent, one V-cycle
 * as the preconditioner of fem_steady's conjugate gradients (the factor's alternative).
 *
 * hypre is an MPI library; hotbox runs it on MPI_COMM_SELF. MPI is initialised here at the
 * first use when the process has not done it (a singleton: no mpirun needed) and finalised
 * at exit; a study under mpirun has initialised it before any solve. That, and HYPRE_Init,
 * are per process, not per problem: the one static flag of the fem module. */
#include <stdio.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fem/fem_impl.h"

#ifdef HOTBOX_AMG
#include <mpi.h>

#include "HYPRE.h"
#include "HYPRE_parcsr_ls.h"

struct fem_amg {
  hb_int ndof, nnz;    /* the pattern the CSR below was built for */
  hb_int n, full;      /* the hierarchy's unknowns (the mesh nodes) and matrix entries */
  int pattern_builds;  /* p->pattern_builds then */
  HYPRE_Int *ncols, *rows, *cols; /* full CSR of the symmetric lower CSC */
  hb_int *src;         /* per CSR entry its position in p->A->x */
  double *vals;
  double *work;        /* ndof: fem_amg_apply's lumped diagonal and mesh residual */
  double *diag0;       /* n: the matrix's diagonal when the hierarchy was built */
  hb_int nlk;          /* entries of the lumped nodes' rows (i >= nn) in the pattern ... */
  hb_int *lk_col, *lk_pos; /* ... their columns and positions in p->A->x, by column */
  fem_tie *tie;        /* the tie block solved exactly around the V-cycle (NULL: none) */
  double *tr, *tz;     /* n: with a tie block, the V-cycle's residual and correction */
  HYPRE_IJMatrix ij;
  HYPRE_IJVector bi, xi;
  HYPRE_Solver amg;
  int ready;           /* amg holds a hierarchy */
};

static void finalize_mpi(void) {
  int done = 0;
  MPI_Finalized(&done);
  if (!done) MPI_Finalize();
}

static int runtime_init(hb_error *err) {
  static int started; /* per process: see the file comment */
  if (started) return HB_OK;
  int flag = 0;
  MPI_Initialized(&flag);
  if (!flag) {
    /* A singleton (not started by mpirun) talks to itself only: OpenMPI's shared-memory
     * and network transports are not probed (UCX's probe is 0.2 s of a 0.32 s start).
     * Settings the user made win (no overwrite). */
    if (!getenv("OMPI_COMM_WORLD_SIZE") && !getenv("PMIX_RANK")) {
      setenv("OMPI_MCA_pml", "ob1", 0);
      setenv("OMPI_MCA_btl", "self", 0);
    }
    int provided;
    if (MPI_Init_thread(NULL, NULL, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS)
      return hb_fail(err, HB_ERR_LIB, "amg: MPI_Init failed (hypre needs MPI)");
    atexit(finalize_mpi);
  }
  if (HYPRE_Init() != 0) return hb_fail(err, HB_ERR_LIB, "amg: HYPRE_Init failed");
  started = 1;
  return HB_OK;
}

int fem_amg_available(void) { return 1; }

static void free_solver(fem_amg *a) {
  if (a->amg) HYPRE_BoomerAMGDestroy(a->amg);
  if (a->ij) HYPRE_IJMatrixDestroy(a->ij);
  a->amg = NULL, a->ij = NULL, a->ready = 0;
}

static void free_csr(fem_amg *a) {
  free_solver(a);
  if (a->bi) HYPRE_IJVectorDestroy(a->bi);
  if (a->xi) HYPRE_IJVectorDestroy(a->xi);
  a->bi = a->xi = NULL;
  free(a->ncols), free(a->rows), free(a->cols), free(a->src), free(a->vals), free(a->work);
  free(a->lk_col), free(a->lk_pos);
  a->lk_col = a->lk_pos = NULL, a->nlk = 0;
  free(a->diag0);
  a->ncols = a->rows = a->cols = NULL, a->src = NULL, a->vals = a->work = a->diag0 = NULL;
}

static void free_tie(fem_amg *a) {
  fem_tie_free(&a->tie);
  free(a->tr), free(a->tz);
  a->tr = a->tz = NULL;
}

void fem_amg_free(fem_amg **pa) {
  if (!pa || !*pa) return;
  free_csr(*pa);
  free_tie(*pa);
  free(*pa);
  *pa = NULL;
}

static int make_vector(hb_int n, HYPRE_IJVector *v, hb_error *err) {
  if (HYPRE_IJVectorCreate(MPI_COMM_SELF, 0, (HYPRE_BigInt)n - 1, v) ||
      HYPRE_IJVectorSetObjectType(*v, HYPRE_PARCSR) || HYPRE_IJVectorInitialize(*v) ||
      HYPRE_IJVectorAssemble(*v))
    return hb_fail(err, HB_ERR_LIB, "amg: cannot create a hypre vector of %lld", (long long)n);
  return HB_OK;
}

/* The entries of the lumped nodes' rows (i >= nn), by column: their number, and when col is
 * not NULL their columns and positions in the value array. Rows are sorted, so a column's
 * lumped rows are its last entries. */
static hb_int lumped_entries(const fem_problem *p, hb_int *col, hb_int *pos) {
  hb_int e = 0;
  for (hb_int j = 0; j < p->ndof; j++)
    for (hb_int k = p->colptr[j + 1] - 1; k >= p->colptr[j] && p->rowidx[k] >= p->nn; k--, e++)
      if (col) col[e] = j, pos[e] = k;
  return e;
}

/* The full rows of the mesh nodes' block of the lower-triangle CSC pattern: row i holds
 * (i, j) of column j and, off the diagonal, the mirror (j, i). The lumped nodes stay out:
 * a cavity's node couples to every face of its films (a row of 43 000 entries on the
 * medium ABB), and with it BoomerAMG's first coarse level had 234 million entries
 * (operator complexity 59); fem_amg_apply treats them apart. */
static int build_csr(fem_amg *a, const fem_problem *p, hb_error *err) {
  hb_int n = p->nn, full = 0;
  for (hb_int j = 0; j < n; j++)
    for (hb_int k = p->colptr[j]; k < p->colptr[j + 1]; k++)
      if (p->rowidx[k] < n) full += p->rowidx[k] == j ? 1 : 2;
  if (n > 2147483647 || full > 2147483647)
    return hb_fail(err, HB_ERR_VALUE, "amg: %lld unknowns, %lld entries: too many for hypre's "
                   "32-bit indices", (long long)n, (long long)full);
  a->ncols = calloc((size_t)n, sizeof *a->ncols);
  a->rows = malloc((size_t)n * sizeof *a->rows);
  a->cols = malloc((size_t)full * sizeof *a->cols);
  a->src = malloc((size_t)full * sizeof *a->src);
  a->vals = malloc((size_t)full * sizeof *a->vals);
  a->work = malloc((size_t)p->ndof * sizeof *a->work);
  a->diag0 = malloc((size_t)n * sizeof *a->diag0);
  hb_int *start = malloc(((size_t)n + 1) * sizeof *start);
  if (!a->ncols || !a->rows || !a->cols || !a->src || !a->vals || !a->work || !a->diag0 ||
      !start) {
    free(start);
    return hb_fail(err, HB_ERR_MEM, "amg: no memory for the %lld-entry matrix", (long long)full);
  }
  for (hb_int j = 0; j < n; j++)
    for (hb_int k = p->colptr[j]; k < p->colptr[j + 1]; k++) {
      hb_int i = p->rowidx[k];
      if (i >= n) continue;
      a->ncols[i]++;
      if (i != j) a->ncols[j]++;
    }
  start[0] = 0;
  for (hb_int i = 0; i < n; i++) start[i + 1] = start[i] + a->ncols[i], a->rows[i] = (HYPRE_Int)i;
  for (hb_int j = 0; j < n; j++)
    for (hb_int k = p->colptr[j]; k < p->colptr[j + 1]; k++) {
      hb_int i = p->rowidx[k];
      if (i >= n) continue;
      a->cols[start[i]] = (HYPRE_Int)j, a->src[start[i]++] = k;
      if (i != j) a->cols[start[j]] = (HYPRE_Int)i, a->src[start[j]++] = k;
    }
  free(start);
  /* the lumped rows' entries: the sweep of fem_amg_apply visits these only */
  hb_int nlk = lumped_entries(p, NULL, NULL);
  a->lk_col = malloc(((size_t)nlk + 1) * sizeof *a->lk_col);
  a->lk_pos = malloc(((size_t)nlk + 1) * sizeof *a->lk_pos);
  if (!a->lk_col || !a->lk_pos)
    return hb_fail(err, HB_ERR_MEM, "amg: no memory for the lumped rows");
  a->nlk = lumped_entries(p, a->lk_col, a->lk_pos);
  a->n = n, a->full = full;
  a->ndof = p->ndof, a->nnz = p->nnz, a->pattern_builds = p->pattern_builds;
  HB_CALL(make_vector(n, &a->bi, err));
  return make_vector(n, &a->xi, err);
}

static int make_matrix(fem_amg *a, const fem_problem *p, HYPRE_ParCSRMatrix *A, hb_error *err) {
  const double *Ax = p->A->x;
  for (hb_int e = 0; e < a->full; e++) a->vals[e] = Ax[a->src[e]];
  HYPRE_BigInt last = (HYPRE_BigInt)a->n - 1;
  if (HYPRE_IJMatrixCreate(MPI_COMM_SELF, 0, last, 0, last, &a->ij) ||
      HYPRE_IJMatrixSetObjectType(a->ij, HYPRE_PARCSR) ||
      HYPRE_IJMatrixSetRowSizes(a->ij, a->ncols) || HYPRE_IJMatrixInitialize(a->ij) ||
      HYPRE_IJMatrixSetValues(a->ij, (HYPRE_Int)a->n, a->ncols, a->rows, a->cols, a->vals) ||
      HYPRE_IJMatrixAssemble(a->ij) || HYPRE_IJMatrixGetObject(a->ij, (void **)A))
    return hb_fail(err, HB_ERR_LIB, "amg: cannot build the hypre matrix");
  return HB_OK;
}

static HYPRE_ParVector par(HYPRE_IJVector v) {
  HYPRE_ParVector x = NULL;
  HYPRE_IJVectorGetObject(v, (void **)&x);
  return x;
}

/* BoomerAMG as a preconditioner: one V-cycle from zero. HMIS coarsening with extended+i
 * interpolation (hypre's advice for 3-D problems); the symmetric hybrid Gauss-Seidel
 * smoother keeps the cycle symmetric, as CG needs. The strength threshold is the caller's
 * (fem_steady_opts.amg_threshold, default 0.7: results/bench/fem-amg.md). */
static void configure(HYPRE_Solver s, double threshold) {
  HYPRE_BoomerAMGSetPrintLevel(s, 0);
  HYPRE_BoomerAMGSetMaxIter(s, 1);
  HYPRE_BoomerAMGSetTol(s, 0.0);
  HYPRE_BoomerAMGSetCoarsenType(s, 10);
  HYPRE_BoomerAMGSetInterpType(s, 6);
  HYPRE_BoomerAMGSetPMaxElmts(s, 4);
  HYPRE_BoomerAMGSetAggNumLevels(s, 1);
  HYPRE_BoomerAMGSetStrongThreshold(s, threshold);
  HYPRE_BoomerAMGSetRelaxType(s, 6);
  HYPRE_BoomerAMGSetNumSweeps(s, 1);
}

/* The tie block (fem_tie.c) at the tangent of this setup: its nodes follow the values, so
 * it is rebuilt with the hierarchy. */
static int setup_tie(fem_amg *a, const fem_problem *p, hb_error *err) {
  free_tie(a);
  HB_CALL(fem_tie_build(p, &a->tie, err));
  if (!a->tie) return HB_OK;
  a->tr = malloc((size_t)a->n * sizeof *a->tr);
  a->tz = malloc((size_t)a->n * sizeof *a->tz);
  if (!a->tr || !a->tz) return hb_fail(err, HB_ERR_MEM, "amg: no memory for the tie block");
  return fem_tie_factorize(a->tie, p, err);
}

int fem_amg_setup(fem_problem *p, double threshold, int tie_block, fem_stats *st,
                  hb_error *err) {
  double t0 = hb_time_s();
  HB_CALL(runtime_init(err));
  if (!p->amg) {
    p->amg = calloc(1, sizeof *p->amg);
    if (!p->amg) return hb_fail(err, HB_ERR_MEM, "amg: no memory");
  }
  fem_amg *a = p->amg;
  if (a->ndof != p->ndof || a->nnz != p->nnz || a->pattern_builds != p->pattern_builds) {
    free_csr(a);
    HB_CALL(build_csr(a, p, err));
  }
  free_solver(a);
  HYPRE_ParCSRMatrix A;
  HB_CALL(make_matrix(a, p, &A, err));
  if (HYPRE_BoomerAMGCreate(&a->amg))
    return hb_fail(err, HB_ERR_LIB, "amg: cannot create BoomerAMG");
  configure(a->amg, threshold);
  if (HYPRE_BoomerAMGSetup(a->amg, A, par(a->bi), par(a->xi)))
    return hb_fail(err, HB_ERR_LIB, "amg: BoomerAMG setup failed");
  const double *Ax = p->A->x;
  for (hb_int j = 0; j < a->n; j++) a->diag0[j] = Ax[p->colptr[j]];
  if (tie_block) HB_CALL(setup_tie(a, p, err));
  else free_tie(a);
  a->ready = 1;
  st->amg_setups++;
  st->t_amg_setup_s += hb_time_s() - t0;
  return HB_OK;
}

int fem_amg_add_tie(fem_problem *p, fem_stats *st, hb_error *err) {
  fem_amg *a = p->amg;
  if (!a || !a->ready) return hb_fail(err, HB_ERR_VALUE, "amg: no hierarchy set up");
  double t0 = hb_time_s();
  HB_CALL(setup_tie(a, p, err));
  st->t_amg_setup_s += hb_time_s() - t0;
  return a->tie != NULL;
}

long fem_amg_tie_nodes(const fem_problem *p) {
  return p->amg && p->amg->tie ? (long)fem_tie_nodes(p->amg->tie) : 0;
}

double fem_amg_drift(const fem_problem *p) {
  const fem_amg *a = p->amg;
  if (!a || !a->ready || !a->diag0) return INFINITY;
  const double *Ax = p->A->x;
  double d = 0;
  for (hb_int j = 0; j < a->n; j++) {
    double r = fabs(Ax[p->colptr[j]] / a->diag0[j] - 1);
    if (!(r <= d)) d = r; /* NaN propagates as a drift too large */
  }
  return d;
}

/* z = one V-cycle of the hierarchy on r over the mesh nodes (from z = 0). */
static int vcycle(fem_amg *a, const double *r, double *z, hb_error *err) {
  HYPRE_Int n = (HYPRE_Int)a->n;
  HYPRE_ParCSRMatrix A;
  if (HYPRE_IJVectorSetValues(a->bi, n, a->rows, r) ||
      HYPRE_ParVectorSetConstantValues(par(a->xi), 0.0) ||
      HYPRE_IJMatrixGetObject(a->ij, (void **)&A) ||
      HYPRE_BoomerAMGSolve(a->amg, A, par(a->bi), par(a->xi)) ||
      HYPRE_IJVectorGetValues(a->xi, n, a->rows, z)) {
    HYPRE_ClearAllErrors();
    return hb_fail(err, HB_ERR_LIB, "amg: the V-cycle failed");
  }
  return HB_OK;
}

/* z = M r over the mesh nodes: the V-cycle, or with a tie block the symmetric sweep of
 * fem_tie.c: z = S r, z += V (r - K z), z += S (r - K z). */
static int mesh_precond(fem_amg *a, const fem_problem *p, const double *r, double *z,
                        hb_error *err) {
  if (!a->tie) return vcycle(a, r, z, err);
  memset(z, 0, (size_t)a->n * sizeof *z);
  HB_CALL(fem_tie_solve_add(a->tie, p, r, z, 1, err));
  fem_tie_residual(a->tie, p, r, z, a->tr);
  HB_CALL(vcycle(a, a->tr, a->tz, err));
  for (hb_int i = 0; i < a->n; i++) z[i] += a->tz[i];
  return fem_tie_solve_add(a->tie, p, r, z, 0, err);
}

/* (r - K z) at the lumped nodes, into out (nl entries), with the current tangent. */
static void lumped_residual(const fem_amg *a, const fem_problem *p, const double *r,
                            const double *z, double *out) {
  hb_int nn = p->nn, nl = p->ndof - nn;
  const double *Ax = p->A->x;
  for (hb_int l = 0; l < nl; l++) out[l] = r[nn + l];
  /* entry (i, j), i >= j: K_ij z_j into row i, and K_ij z_i into row j off the diagonal */
  for (hb_int e = 0; e < a->nlk; e++) {
    hb_int j = a->lk_col[e], k = a->lk_pos[e], i = p->rowidx[k];
    out[i - nn] -= Ax[k] * z[j];
    if (i != j && j >= nn) out[j - nn] -= Ax[k] * z[i];
  }
}

/* z = M r. Without lumped nodes M is one V-cycle. With them (a few dense rows), M is the
 * symmetric block Gauss-Seidel sweep lumped -> mesh -> lumped: z_l = D_l^-1 r_l, then
 * z_m = V(r_m - K_ml z_l), then z_l += D_l^-1 (r - K z)_l, D_l the lumped nodes' diagonal.
 * Its error operator (I - P_l K)(I - P_m K)(I - P_l K) is K-self-adjoint, so M is a
 * symmetric preconditioner for CG. When the tangent has changed since the setup (a later
 * Newton step), the V-cycle's operator is the older one: M is still fixed and symmetric,
 * only less close to K^-1. */
int fem_amg_apply(fem_problem *p, const double *r, double *z, hb_error *err) {
  fem_amg *a = p->amg;
  if (!a || !a->ready) return hb_fail(err, HB_ERR_VALUE, "amg: no hierarchy set up");
  hb_int nn = p->nn, nl = p->ndof - nn;
  if (nl == 0) return mesh_precond(a, p, r, z, err);
  const double *Ax = p->A->x;
  double *dl = a->work, *rm = a->work + nl;
  memset(z, 0, (size_t)p->ndof * sizeof *z);
  for (hb_int l = 0; l < nl; l++) {
    dl[l] = Ax[p->colptr[nn + l]]; /* sorted rows: the diagonal leads its column */
    z[nn + l] = r[nn + l] / dl[l];
  }
  memcpy(rm, r, (size_t)nn * sizeof *rm);
  for (hb_int e = 0; e < a->nlk && a->lk_col[e] < nn; e++) /* r_m - K_ml z_l */
    rm[a->lk_col[e]] -= Ax[a->lk_pos[e]] * z[p->rowidx[a->lk_pos[e]]];
  HB_CALL(mesh_precond(a, p, rm, z, err));
  double *res = rm; /* reused: nl entries */
  lumped_residual(a, p, r, z, res);
  for (hb_int l = 0; l < nl; l++) z[nn + l] += res[l] / dl[l];
  return HB_OK;
}

#else /* built without hypre */

int fem_amg_available(void) { return 0; }
long fem_amg_tie_nodes(const fem_problem *p) {
  (void)p;
  return 0;
}
double fem_amg_drift(const fem_problem *p) {
  (void)p;
  return INFINITY;
}
void fem_amg_free(fem_amg **pa) { (void)pa; }
static int unavailable(hb_error *err) {
  return hb_fail(err, HB_ERR_VALUE,
                 "[solver] method = amg: this hotbox was built without hypre (cmake "
                 "-DHOTBOX_MPI=ON with libhypre-dev)");
}
int fem_amg_setup(fem_problem *p, double threshold, int tie_block, fem_stats *st,
                  hb_error *err) {
  (void)p, (void)threshold, (void)tie_block, (void)st;
  return unavailable(err);
}
int fem_amg_apply(fem_problem *p, const double *r, double *z, hb_error *err) {
  (void)p, (void)r, (void)z;
  return unavailable(err);
}
int fem_amg_add_tie(fem_problem *p, fem_stats *st, hb_error *err) {
  (void)p, (void)st;
  return unavailable(err);
}
#endif
