/* Transient solve (fem.h): F(t, T, T') = C T' + R(t, T) = 0 by SUNDIALS IDA 6.4 (BDF).
 *
 * Linear solver: IDA's Newton iteration solves J dT = -F with J = dF/dT + c_j dF/dT' =
 * K_t(T) + c_j C. It plugs in as a SUNLINEARSOLVER_DIRECT solver on a custom SUNMatrix
 * (content: this transient): IDALS then calls, only when IDA decides the Jacobian is out of
 * date (first step, c_j ratio outside [0.6, 1.67], convergence failure),
 *   SUNMatZero (no-op) -> jac_fn (assembles K_t(T) + c_j C into the CHOLMOD matrix p->A)
 *   -> ls_setup (numeric factorisation with the problem's symbolic analysis),
 * and in every Newton iteration ls_solve (cholmod_solve). IDA itself scales the correction
 * by 2 / (1 + c_j / c_j,setup) for direct solvers. (The SUNLINEARSOLVER_MATRIX_EMBEDDED
 * type was not used: IDALS disables the setup call for it, so it could not tell when to
 * factor.)
 *
 * Symbols: C capacity (values in the pattern, or diagonal when lumped), c_a = sum_b C_ab
 * (row sums: 1'C, used for the stored energy sum_a c_a T_a), R the residual of
 * fem_assemble (conduction + loads, W). */
#include <ida/ida.h>
#include <math.h>
#include <nvector/nvector_serial.h>
#include <stdlib.h>
#include <string.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>
#include <sundials/sundials_matrix.h>

#include "fem/fem_impl.h"

/* Node counts go to N_VNew_Serial as sunindextype: 64-bit like hb_int, so no mesh is cut. */
_Static_assert(sizeof(sunindextype) == sizeof(hb_int),
               "SUNDIALS must be built with 64-bit indices (sunindextype), like hb_int");

struct fem_transient {
  fem_problem *p;
  fem_transient_opts o;
  hb_int n;
  SUNContext sun;
  void *ida;
  N_Vector y, yp, yg;  /* state, derivative, interpolated state at a Gauss time */
  N_Vector yo;         /* interpolated state at a dense output time */
  SUNMatrix J;
  SUNLinearSolver LS;
  double *C;           /* capacity values: nnz (consistent) or n (lumped) */
  double *crow;        /* row sums of C (n) */
  double *R;           /* residual work (n) */
  cholmod_dense *X, *Y, *E;
  double t;            /* time of y */
  double t_step;       /* end of the last internal step integrated for energy */
  double e_in, e_out, stored_ref;
  fem_transient_stats base; /* counters of earlier IDA runs (before a set_state) */
  fem_stats chol;      /* CHOLMOD counters and times */
  long residuals, jacobians, solves;
  double t_residual, t_jacobian, t_solve, t_energy, t_total;
  int cb_rc;           /* first callback error (rc < 0), with its message in cb_err */
  hb_error cb_err;
  char ida_msg[512];
};

/* ---- options and checks ---------------------------------------------------------------- */

static int opts_defaults(const fem_transient_opts *in, fem_transient_opts *o, hb_error *err) {
  memset(o, 0, sizeof *o);
  if (in) *o = *in;
  if (o->rtol == 0) o->rtol = 1e-6;
  if (o->atol_k == 0) o->atol_k = 1e-4;
  if (o->max_order == 0) o->max_order = 5;
  if (o->max_steps == 0) o->max_steps = 500000;
  if (o->ordering == FEM_ORDER_DEFAULT) o->ordering = FEM_ORDER_METIS;
  if (!(o->rtol > 0 && o->rtol < 1))
    return hb_fail(err, HB_ERR_VALUE, "transient: rtol = %g must be in (0, 1)", o->rtol);
  if (!(o->atol_k > 0 && isfinite(o->atol_k)))
    return hb_fail(err, HB_ERR_VALUE, "transient: atol_k = %g must be > 0", o->atol_k);
  if (o->max_order < 1 || o->max_order > 5)
    return hb_fail(err, HB_ERR_VALUE, "transient: max_order = %d must be 1..5", o->max_order);
  if (!(o->max_step_s >= 0 && isfinite(o->max_step_s)) ||
      !(o->init_step_s >= 0 && isfinite(o->init_step_s)))
    return hb_fail(err, HB_ERR_VALUE, "transient: max_step_s = %g and init_step_s = %g must "
                   "be >= 0", o->max_step_s, o->init_step_s);
  if (o->max_steps < 0)
    return hb_fail(err, HB_ERR_VALUE, "transient: max_steps = %ld must be > 0", o->max_steps);
  if (o->ordering < 0 || o->ordering > FEM_ORDER_CHOLMOD)
    return hb_fail(err, HB_ERR_VALUE, "transient: unknown ordering %d", o->ordering);
  if (o->factor != FEM_FACTOR_SUPERNODAL && o->factor != FEM_FACTOR_SIMPLICIAL)
    return hb_fail(err, HB_ERR_VALUE, "transient: unknown factor %d", o->factor);
  return HB_OK;
}

/* Without capacity a part or node would be algebraic (a DAE this solver does not set up). */
static int check_capacity(const fem_problem *p, hb_error *err) {
  const int *cp = mesh_cell_parts(p->m);
  for (hb_int c = 0; c < p->nc; c++) {
    const fem_material *m = &p->mat[cp[c]].m;
    if (!(m->rho_kg_m3 * m->cp_j_kgk > 0))
      return hb_fail(err, HB_ERR_VALUE,
                     "transient: part '%s' has rho_kg_m3 * cp_j_kgk = %g * %g: the heat "
                     "capacity must be > 0",
                     mesh_part_name(p->m, cp[c]), m->rho_kg_m3, m->cp_j_kgk);
  }
  for (int k = 0; k < p->nlumped; k++)
    if (!(p->lumped[k].capacity_j_k > 0))
      return hb_fail(err, HB_ERR_VALUE,
                     "transient: lumped node '%s' has capacity_j_k = %g: must be > 0",
                     p->lumped[k].name, p->lumped[k].capacity_j_k);
  return HB_OK;
}

static int check_temps(const fem_problem *p, const double *T, const char *what,
                       hb_error *err) {
  for (hb_int i = 0; i < p->ndof; i++)
    if (!isfinite(T[i])) return fem_node_error(p, i, HB_ERR_VALUE, what, err);
  return HB_OK;
}

/* ---- capacity -------------------------------------------------------------------------- */

static int build_capacity(fem_transient *tr, hb_error *err) {
  hb_int *cp = NULL, *ri = NULL;
  double *v = NULL;
  HB_CALL(fem_capacity(tr->p, tr->o.lumped_capacity, &cp, &ri, &v, err));
  tr->C = v;
  tr->crow = hb_calloc((size_t)tr->n, sizeof *tr->crow, err);
  if (!tr->crow) {
    free(cp);
    free(ri);
    return HB_ERR_MEM;
  }
  for (hb_int j = 0; j < tr->n; j++)
    for (hb_int q = cp[j]; q < cp[j + 1]; q++) {
      tr->crow[ri[q]] += v[q];
      if (ri[q] != j) tr->crow[j] += v[q];
    }
  free(cp);
  free(ri);
  return HB_OK;
}

/* y += C x */
static void capacity_apply(const fem_transient *tr, const double *x, double *y) {
  const fem_problem *p = tr->p;
  if (tr->o.lumped_capacity) {
    for (hb_int i = 0; i < tr->n; i++) y[i] += tr->C[i] * x[i];
    return;
  }
  for (hb_int j = 0; j < tr->n; j++) {
    double xj = x[j], yj = 0;
    for (hb_int q = p->colptr[j]; q < p->colptr[j + 1]; q++) {
      hb_int i = p->rowidx[q];
      y[i] += tr->C[q] * xj;
      if (i != j) yj += tr->C[q] * x[i];
    }
    y[j] += yj;
  }
}

/* A->x += s C (the diagonal is the first entry of each sorted lower-triangle column). */
static void capacity_add(const fem_transient *tr, double s, double *Ax) {
  const fem_problem *p = tr->p;
  if (tr->o.lumped_capacity) {
    for (hb_int j = 0; j < tr->n; j++) Ax[p->colptr[j]] += s * tr->C[j];
    return;
  }
  for (hb_int q = 0; q < p->nnz; q++) Ax[q] += s * tr->C[q];
}

static double stored_abs(const fem_transient *tr, const double *T) {
  double e = 0;
  for (hb_int i = 0; i < tr->n; i++) e += tr->crow[i] * T[i];
  return e;
}

/* ---- callbacks ------------------------------------------------------------------------- */

static int callback_failed(fem_transient *tr, int rc, double t, hb_error *err) {
  if (tr->cb_rc < 0) return tr->cb_rc;
  tr->cb_rc = rc;
  if (err != &tr->cb_err) tr->cb_err = *err;
  hb_error_prefix(&tr->cb_err, "transient at t = %.9g s", t);
  return rc;
}

static int apply_tdep(fem_transient *tr, double t, const double *T) {
  if (!tr->o.tdep) return HB_OK;
  tr->p->set_err.msg[0] = 0;
  int rc = tr->o.tdep(t, T, tr->p, tr->o.tdep_user);
  if (rc >= 0) return HB_OK;
  hb_error e;
  if (tr->p->set_err.msg[0])
    e = tr->p->set_err;
  else
    hb_fail(&e, rc, "the time-dependent data callback failed (code %d)", rc);
  e.code = rc;
  return callback_failed(tr, rc, t, &e);
}

/* apply_tdep outside IDA's callbacks: its failure as the caller's error. */
static int set_data(fem_transient *tr, double t, const double *T, hb_error *err) {
  if (apply_tdep(tr, t, T) >= 0) return HB_OK;
  *err = tr->cb_err;
  return tr->cb_rc;
}

/* IDA residual: F = C T' + R(t, T). Returns 1 (recoverable: IDA cuts the step) when a
 * radiating Gauss point is at T <= 0 or F is not finite; -1 on errors. */
static int residual_fn(double t, N_Vector y, N_Vector yp, N_Vector rr, void *user) {
  fem_transient *tr = user;
  double t0 = hb_time_s();
  const double *T = N_VGetArrayPointer(y);
  double *F = N_VGetArrayPointer(rr);
  tr->residuals++;
  if (apply_tdep(tr, t, T) < 0) return -1;
  fem_eval ev;
  hb_error e;
  int rc = fem_assemble(tr->p, T, F, NULL, NULL, &ev, &e);
  if (rc < 0) {
    callback_failed(tr, rc, t, &e);
    return -1;
  }
  capacity_apply(tr, N_VGetArrayPointer(yp), F);
  tr->t_residual += hb_time_s() - t0;
  if (ev.bad_radiation) return 1;
  for (hb_int i = 0; i < tr->n; i++)
    if (!isfinite(F[i])) return 1;
  return 0;
}

/* IDALS Jacobian: K_t(T) + c_j C into p->A (the SUNMatrix only carries the transient). */
static int jac_fn(double t, double cj, N_Vector y, N_Vector yp, N_Vector r, SUNMatrix Jm,
                  void *user, N_Vector t1, N_Vector t2, N_Vector t3) {
  (void)yp, (void)r, (void)Jm, (void)t1, (void)t2, (void)t3;
  fem_transient *tr = user;
  double t0 = hb_time_s();
  const double *T = N_VGetArrayPointer(y);
  tr->jacobians++;
  if (apply_tdep(tr, t, T) < 0) return -1;
  fem_eval ev;
  hb_error e;
  int rc = fem_assemble(tr->p, T, tr->R, NULL, tr->p->A->x, &ev, &e);
  if (rc < 0) {
    callback_failed(tr, rc, t, &e);
    return -1;
  }
  capacity_add(tr, cj, tr->p->A->x);
  tr->t_jacobian += hb_time_s() - t0;
  return 0;
}

/* ---- the custom SUNMatrix and SUNLinearSolver ------------------------------------------ */

static SUNMatrix_ID mat_id(SUNMatrix A) {
  (void)A;
  return SUNMATRIX_CUSTOM;
}
static int mat_zero(SUNMatrix A) { /* jac_fn overwrites every value */
  (void)A;
  return 0;
}
static void mat_destroy(SUNMatrix A) { SUNMatFreeEmpty(A); }

static SUNLinearSolver_Type ls_type(SUNLinearSolver S) {
  (void)S;
  return SUNLINEARSOLVER_DIRECT;
}
static SUNLinearSolver_ID ls_id(SUNLinearSolver S) {
  (void)S;
  return SUNLINEARSOLVER_CUSTOM;
}
static int ls_init(SUNLinearSolver S) {
  (void)S;
  return 0;
}

/* Factorisation: only here, i.e. only when IDA asked for a Jacobian update. Not positive
 * definite is recoverable (IDA retries with a smaller step, larger c_j). */
static int ls_setup(SUNLinearSolver S, SUNMatrix A) {
  (void)A;
  fem_transient *tr = S->content;
  hb_error e;
  int rc = fem_chol_factorize(tr->p, &tr->chol, &e);
  if (rc == HB_ERR_NUMERIC) return 1;
  if (rc < 0) {
    callback_failed(tr, rc, tr->t, &e);
    return -1;
  }
  return 0;
}

static int ls_solve(SUNLinearSolver S, SUNMatrix A, N_Vector x, N_Vector b, double tol) {
  (void)A, (void)tol;
  fem_transient *tr = S->content;
  double t0 = hb_time_s();
  hb_error e;
  tr->solves++;
  int rc = fem_chol_solve(tr->p, &tr->X, &tr->Y, &tr->E, N_VGetArrayPointer(b),
                          N_VGetArrayPointer(x), &e);
  tr->t_solve += hb_time_s() - t0;
  if (rc < 0) {
    callback_failed(tr, rc, tr->t, &e);
    return -1;
  }
  return 0;
}

static int ls_free(SUNLinearSolver S) {
  SUNLinSolFreeEmpty(S);
  return 0;
}

static int make_solver(fem_transient *tr, hb_error *err) {
  tr->J = SUNMatNewEmpty(tr->sun);
  tr->LS = SUNLinSolNewEmpty(tr->sun);
  if (!tr->J || !tr->LS) return hb_fail(err, HB_ERR_MEM, "transient: out of memory (SUNDIALS)");
  tr->J->content = tr;
  tr->J->ops->getid = mat_id;
  tr->J->ops->zero = mat_zero;
  tr->J->ops->destroy = mat_destroy;
  tr->LS->content = tr;
  tr->LS->ops->gettype = ls_type;
  tr->LS->ops->getid = ls_id;
  tr->LS->ops->initialize = ls_init;
  tr->LS->ops->setup = ls_setup;
  tr->LS->ops->solve = ls_solve;
  tr->LS->ops->free = ls_free;
  return HB_OK;
}

static void ida_messages(int code, const char *module, const char *function, char *msg,
                         void *user) {
  fem_transient *tr = user;
  if (code < 0)
    snprintf(tr->ida_msg, sizeof tr->ida_msg, "%s (%s, %s, flag %d)", msg, module, function,
             code);
}

static int ida_failed(fem_transient *tr, const char *what, int flag, hb_error *err) {
  if (tr->cb_rc < 0) {
    *err = tr->cb_err;
    return tr->cb_rc;
  }
  return hb_fail(err, HB_ERR_NUMERIC, "transient: %s failed at t = %.9g s: %s", what, tr->t,
                 tr->ida_msg[0] ? tr->ida_msg : "IDA error");
  (void)flag;
}

/* ---- initial condition ----------------------------------------------------------------- */

/* T' from C T' = -R(t, T): a diagonal division, or one factorisation of C (in p->L: the
 * first Jacobian update refactors it) and one solve. */
static int consistent_rate(fem_transient *tr, double t, const double *T, double *Tp,
                           hb_error *err) {
  fem_problem *p = tr->p;
  tr->cb_rc = 0;
  HB_CALL(set_data(tr, t, T, err));
  fem_eval ev;
  HB_CALL(fem_assemble(p, T, tr->R, NULL, NULL, &ev, err));
  if (ev.bad_radiation)
    return hb_fail(err, HB_ERR_VALUE,
                   "transient: initial temperature <= 0 K on a radiating surface");
  for (hb_int i = 0; i < tr->n; i++) tr->R[i] = -tr->R[i];
  if (tr->o.lumped_capacity) {
    for (hb_int i = 0; i < tr->n; i++) Tp[i] = tr->R[i] / tr->C[i];
  } else {
    memcpy(p->A->x, tr->C, (size_t)p->nnz * sizeof(double));
    fem_stats st = {0};
    HB_CALL(fem_chol_factorize(p, &st, err));
    HB_CALL(fem_chol_solve(p, &tr->X, &tr->Y, &tr->E, tr->R, Tp, err));
    tr->chol.t_factor_s += st.t_factor_s;
  }
  return check_temps(p, Tp, "initial rate dT/dt is not finite", err);
}

/* ---- IDA set-up ------------------------------------------------------------------------ */

static int ida_setup(fem_transient *tr, double t0, hb_error *err) {
  const fem_transient_opts *o = &tr->o;
  tr->ida = IDACreate(tr->sun);
  if (!tr->ida) return hb_fail(err, HB_ERR_MEM, "transient: IDACreate failed");
  int f = IDASetErrHandlerFn(tr->ida, ida_messages, tr);
  if (!f) f = IDAInit(tr->ida, residual_fn, t0, tr->y, tr->yp);
  if (!f) f = IDASStolerances(tr->ida, o->rtol, o->atol_k);
  if (!f) f = IDASetUserData(tr->ida, tr);
  if (!f) f = IDASetLinearSolver(tr->ida, tr->LS, tr->J);
  if (!f) f = IDASetJacFn(tr->ida, jac_fn);
  if (!f) f = IDASetMaxOrd(tr->ida, o->max_order);
  if (!f) f = IDASetMaxNumSteps(tr->ida, o->max_steps);
  if (!f && o->max_step_s > 0) f = IDASetMaxStep(tr->ida, o->max_step_s);
  if (!f && o->init_step_s > 0) f = IDASetInitStep(tr->ida, o->init_step_s);
  if (!f && o->lsetup_dcj > 0) f = IDASetDeltaCjLSetup(tr->ida, o->lsetup_dcj);
  if (f) return ida_failed(tr, "IDA set-up", f, err);
  return HB_OK;
}

static int alloc_vectors(fem_transient *tr, hb_error *err) {
  tr->y = N_VNew_Serial((sunindextype)tr->n, tr->sun);
  tr->yp = N_VNew_Serial((sunindextype)tr->n, tr->sun);
  tr->yg = N_VNew_Serial((sunindextype)tr->n, tr->sun);
  tr->yo = N_VNew_Serial((sunindextype)tr->n, tr->sun);
  tr->R = hb_calloc((size_t)tr->n, sizeof *tr->R, err);
  if (!tr->y || !tr->yp || !tr->yg || !tr->yo) return hb_fail(err, HB_ERR_MEM, "transient: out of memory");
  return tr->R ? HB_OK : HB_ERR_MEM;
}

static int prepare_problem(fem_transient *tr, hb_error *err) {
  fem_problem *p = tr->p;
  HB_CALL(fem_check_materials(p, err));
  HB_CALL(check_capacity(p, err));
  HB_CALL(fem_pattern_ensure(p, err));
  HB_CALL(fem_chol_matrix(p, err));
  HB_CALL(fem_chol_analyze(p, tr->o.ordering, tr->o.factor, &tr->chol, err));
  return build_capacity(tr, err);
}

int fem_transient_create(fem_problem *p, const fem_transient_opts *opts, double t0_s,
                         const double *temp0_k, fem_transient **out, hb_error *err) {
  *out = NULL;
  if (!p || !temp0_k) return hb_fail(err, HB_ERR_VALUE, "fem_transient_create: no problem");
  if (!isfinite(t0_s))
    return hb_fail(err, HB_ERR_VALUE, "transient: start time %g s is not finite", t0_s);
  fem_transient *tr = hb_calloc(1, sizeof *tr, err);
  if (!tr) return HB_ERR_MEM;
  double t0 = hb_time_s();
  tr->p = p;
  tr->n = p->ndof;
  tr->t = tr->t_step = t0_s;
  int rc = HB_OK;
  HB_TRY(opts_defaults(opts, &tr->o, err));
  HB_TRY(check_temps(p, temp0_k, "initial temperature is not finite", err));
  if (SUNContext_Create(NULL, &tr->sun)) {
    rc = hb_fail(err, HB_ERR_LIB, "transient: SUNContext_Create failed");
    goto done;
  }
  HB_TRY(prepare_problem(tr, err));
  HB_TRY(alloc_vectors(tr, err));
  HB_TRY(make_solver(tr, err));
  memcpy(N_VGetArrayPointer(tr->y), temp0_k, (size_t)tr->n * sizeof(double));
  HB_TRY(consistent_rate(tr, t0_s, temp0_k, N_VGetArrayPointer(tr->yp), err));
  tr->stored_ref = stored_abs(tr, temp0_k);
  HB_TRY(ida_setup(tr, t0_s, err));
  tr->t_total = hb_time_s() - t0;
done:
  if (rc < 0) fem_transient_destroy(&tr);
  *out = tr;
  return rc;
}

void fem_transient_destroy(fem_transient **ptr) {
  if (!ptr || !*ptr) return;
  fem_transient *tr = *ptr;
  if (tr->ida) IDAFree(&tr->ida);
  if (tr->LS) SUNLinSolFree(tr->LS);
  if (tr->J) SUNMatDestroy(tr->J);
  if (tr->y) N_VDestroy(tr->y);
  if (tr->yp) N_VDestroy(tr->yp);
  if (tr->yg) N_VDestroy(tr->yg);
  if (tr->yo) N_VDestroy(tr->yo);
  if (tr->p && tr->p->cc_started) {
    cholmod_l_free_dense(&tr->X, &tr->p->cc);
    cholmod_l_free_dense(&tr->Y, &tr->p->cc);
    cholmod_l_free_dense(&tr->E, &tr->p->cc);
  }
  if (tr->sun) SUNContext_Free(&tr->sun);
  free(tr->C);
  free(tr->crow);
  free(tr->R);
  free(tr);
  *ptr = NULL;
}

/* ---- stepping -------------------------------------------------------------------------- */

/* int (in - out) dt over the last internal step [tn - h, tn]: 2-point Gauss on IDA's
 * interpolating polynomial (exact to the order of the step's own truncation error). */
static int step_energy(fem_transient *tr, hb_error *err) {
  double t0 = hb_time_s(), tn = 0, h = 0;
  IDAGetCurrentTime(tr->ida, &tn);
  IDAGetLastStep(tr->ida, &h);
  double a = tr->t_step, w = 0.5 * (tn - a), g = w / sqrt(3.0);
  const double tg[2] = {a + w - g, a + w + g};
  for (int k = 0; k < 2; k++) {
    if (IDAGetDky(tr->ida, tg[k], 0, tr->yg)) return ida_failed(tr, "interpolation", 0, err);
    const double *T = N_VGetArrayPointer(tr->yg);
    HB_CALL(set_data(tr, tg[k], T, err));
    double in, out;
    fem_balance_in_out(tr->p, T, &in, &out);
    tr->e_in += w * in;
    tr->e_out += w * out;
  }
  tr->t_step = tn;
  tr->t_energy += hb_time_s() - t0;
  (void)h;
  return HB_OK;
}

/* Internal steps until the integrator has reached t, never beyond the stop time t_stop >= t. */
static int step_past(fem_transient *tr, double t, double t_stop, hb_error *err) {
  if (tr->t >= t) return HB_OK;
  if (IDASetStopTime(tr->ida, t_stop)) return ida_failed(tr, "IDASetStopTime", 0, err);
  for (long k = 0;; k++) {
    if (k >= tr->o.max_steps)
      return hb_fail(err, HB_ERR_NUMERIC, "transient: more than %ld steps before t = %.9g s "
                     "(at %.9g s)", tr->o.max_steps, t, tr->t);
    double tret = tr->t;
    int f = IDASolve(tr->ida, t_stop, &tret, tr->y, tr->yp, IDA_ONE_STEP);
    if (f < 0) return ida_failed(tr, "IDASolve", f, err);
    tr->t = tret;
    HB_CALL(step_energy(tr, err));
    if (f == IDA_TSTOP_RETURN || tret >= t) return HB_OK;
  }
}

int fem_transient_advance(fem_transient *tr, double t_out_s, hb_error *err) {
  if (!(t_out_s > tr->t) || !isfinite(t_out_s))
    return hb_fail(err, HB_ERR_VALUE, "transient: output time %.9g s must be finite and after "
                   "the current time %.9g s", t_out_s, tr->t);
  double t0 = hb_time_s();
  tr->cb_rc = 0;
  tr->ida_msg[0] = 0;
  int rc = step_past(tr, t_out_s, t_out_s, err);
  if (rc == HB_OK) {
    tr->t = t_out_s;
    /* leave the data of the output time in the problem (the last call was a Gauss point) */
    rc = set_data(tr, tr->t, N_VGetArrayPointer(tr->y), err);
  }
  tr->t_total += hb_time_s() - t0;
  return rc;
}

int fem_transient_run(fem_transient *tr, const double *t_out_s, int n_out, fem_output_fn out,
                      void *user, hb_error *err) {
  return fem_transient_run_dense(tr, t_out_s, NULL, n_out, out, user, err);
}

/* Output i interpolated on the last internal step, the problem's data set there. */
static int dense_output(fem_transient *tr, double t, hb_error *err) {
  if (IDAGetDky(tr->ida, t, 0, tr->yo)) return ida_failed(tr, "interpolation", 0, err);
  return set_data(tr, t, N_VGetArrayPointer(tr->yo), err);
}

int fem_transient_run_dense(fem_transient *tr, const double *t_out_s, const unsigned char *stop,
                            int n_out, fem_output_fn out, void *user, hb_error *err) {
  int interrupted = 0;
  hb_error ierr = {0};
  for (int i = 0; i < n_out; i++) {
    double t = t_out_s[i];
    if (!isfinite(t) || (i > 0 && !(t > t_out_s[i - 1])) || (i == 0 && !(t > tr->t)))
      return hb_fail(err, HB_ERR_VALUE, "transient: output time %.9g s must be finite and "
                     "increasing", t);
    const double *T;
    if (!stop || stop[i] || i == n_out - 1) {
      if (tr->t < t) {
        if (interrupted) break; /* the rows up to the integrator's time are out */
        HB_CALL(fem_transient_advance(tr, t, err));
      } else { /* reached as the last segment's stop */
        HB_CALL(set_data(tr, t, N_VGetArrayPointer(tr->y), err));
      }
      T = N_VGetArrayPointer(tr->y);
    } else {
      if (interrupted && t > tr->t) break;
      int j = i + 1;
      while (j < n_out - 1 && !stop[j]) j++;
      double t0 = hb_time_s();
      tr->cb_rc = 0;
      int rc = step_past(tr, t, t_out_s[j], err);
      if (rc == HB_OK) rc = dense_output(tr, t, err);
      tr->t_total += hb_time_s() - t0;
      if (rc != HB_OK) return rc;
      T = N_VGetArrayPointer(tr->yo);
    }
    if (!out) continue;
    fem_transient_stats st;
    fem_transient_get_stats(tr, &st);
    int rc = out(t, T, &st, user, interrupted ? &(hb_error){0} : err);
    if (rc == HB_ERR_INTERRUPT && !interrupted) {
      interrupted = 1, ierr = *err;
      continue;
    }
    if (rc < 0 && !interrupted) return rc;
  }
  if (interrupted) {
    *err = ierr;
    return HB_ERR_INTERRUPT;
  }
  return HB_OK;
}

double fem_transient_time(const fem_transient *tr) { return tr ? tr->t : NAN; }

const double *fem_transient_temp(const fem_transient *tr) {
  return tr ? N_VGetArrayPointer(tr->y) : NULL;
}

static void ida_counters(const fem_transient *tr, fem_transient_stats *st) {
  long v = 0;
  IDAGetNumSteps(tr->ida, &v);
  st->steps += v;
  IDAGetNumNonlinSolvIters(tr->ida, &v);
  st->nonlin_iters += v;
  IDAGetNumNonlinSolvConvFails(tr->ida, &v);
  st->nonlin_conv_fails += v;
  IDAGetNumErrTestFails(tr->ida, &v);
  st->err_test_fails += v;
  IDAGetLastOrder(tr->ida, &st->last_order);
  IDAGetCurrentOrder(tr->ida, &st->current_order);
  IDAGetLastStep(tr->ida, &st->last_step_s);
  IDAGetCurrentStep(tr->ida, &st->current_step_s);
}

void fem_transient_get_stats(const fem_transient *tr, fem_transient_stats *st) {
  *st = tr->base;
  ida_counters(tr, st);
  st->t_s = tr->t;
  st->residuals = tr->residuals;
  st->jacobians = tr->jacobians;
  st->factorizations = tr->chol.factorizations;
  st->solves = tr->solves;
  st->t_residual_s = tr->t_residual;
  st->t_jacobian_s = tr->t_jacobian;
  st->t_factor_s = tr->chol.t_factor_s;
  st->t_solve_s = tr->t_solve;
  st->t_energy_s = tr->t_energy;
  st->t_total_s = tr->t_total;
  st->t_analysis_s = tr->chol.t_analysis_s;
  st->energy_in_j = tr->e_in;
  st->energy_out_j = tr->e_out;
  const double *T = N_VGetArrayPointer(tr->y);
  st->stored_j = stored_abs(tr, T) - tr->stored_ref;
  double s = fmax(fabs(tr->e_in), fmax(fabs(tr->e_out), fabs(st->stored_j)));
  st->imbalance_rel = s > 0 ? (tr->e_in - tr->e_out - st->stored_j) / s : 0;
  fem_balance_in_out(tr->p, T, &st->power_in_w, &st->power_out_w);
}

int fem_transient_get_state(const fem_transient *tr, fem_transient_state *s, double *temp_k,
                            double *dtemp_k_s) {
  s->t_s = tr->t;
  s->energy_in_j = tr->e_in;
  s->energy_out_j = tr->e_out;
  s->stored_ref_j = tr->stored_ref;
  size_t bytes = (size_t)tr->n * sizeof(double);
  if (temp_k) memcpy(temp_k, N_VGetArrayPointer(tr->y), bytes);
  if (dtemp_k_s) memcpy(dtemp_k_s, N_VGetArrayPointer(tr->yp), bytes);
  return HB_OK;
}

int fem_transient_set_state(fem_transient *tr, const fem_transient_state *s,
                            const double *temp_k, const double *dtemp_k_s, hb_error *err) {
  if (!s || !temp_k || !isfinite(s->t_s) || !isfinite(s->energy_in_j) ||
      !isfinite(s->energy_out_j) || !isfinite(s->stored_ref_j))
    return hb_fail(err, HB_ERR_VALUE, "transient: checkpoint without state or with a "
                   "non-finite time or energy");
  HB_CALL(check_temps(tr->p, temp_k, "checkpoint temperature is not finite", err));
  double *Tp = N_VGetArrayPointer(tr->yp);
  if (dtemp_k_s) {
    HB_CALL(check_temps(tr->p, dtemp_k_s, "checkpoint dT/dt is not finite", err));
    memcpy(Tp, dtemp_k_s, (size_t)tr->n * sizeof(double));
  } else {
    HB_CALL(consistent_rate(tr, s->t_s, temp_k, Tp, err));
  }
  fem_transient_stats st = tr->base;
  ida_counters(tr, &st);
  tr->base = st;
  memcpy(N_VGetArrayPointer(tr->y), temp_k, (size_t)tr->n * sizeof(double));
  tr->t = tr->t_step = s->t_s;
  tr->e_in = s->energy_in_j;
  tr->e_out = s->energy_out_j;
  tr->stored_ref = s->stored_ref_j;
  int f = IDAReInit(tr->ida, s->t_s, tr->y, tr->yp);
  if (f) return ida_failed(tr, "IDAReInit", f, err);
  return HB_OK;
}
