/* fem lumped nodes (a well-mixed fluid as one extra unknown).
 *  - steady: a 0.1 x 0.05 x 0.04 m steel block with a flux into xmin and a film to a fixed
 *    sink on ymin; a lumped node "cavity" with no other heat exchanges with xmax (h 30) and
 *    zmax (h 80). Its energy balance sum_s h_s int (T - T_n) dA = 0 makes T_n the h-area-
 *    weighted mean of those surfaces' temperatures, computed here independently (faces are
 *    rectangles: int T dA = area x mean of the 4 corners, exact for bilinear T): within 1e-10
 *    relative to T_n - T_sink; the heat into the node 0 within 1e-9 of the flux power; the
 *    block's balance (flux in = film out) within 1e-8; the stored pattern is symmetric
 *    positive definite (CHOLMOD factors it).
 *  - two-body exchange: a cube with k = 1e5 W/mK (Biot 2e-6, uniform) of capacity C_b
 *    exchanging through h A with a node of capacity C_n that also receives a power P:
 *      C_b T_b + C_n T_n = E_0 + P t,  dT = T_b - T_n = dT_inf + (dT_0 - dT_inf) e^{-lambda t},
 *      lambda = h A (1/C_b + 1/C_n),  dT_inf = -P / (C_n lambda),
 *    transient (IDA, rtol 1e-9) within 1e-4 relative to |dT_0| at four times; E_in = P t
 *    within 1e-9; the system has no steady state (no sink), so the steady solve must fail
 *    (the error names the first uncooled region).
 *  - errors name the field: capacity < 0, duplicate name, bad node, transient with capacity
 *    0, CalculiX export. */
#include <math.h>
#include <stdlib.h>

#include "fem_testutil.h"

/* h-area-weighted mean of the temperature over surfaces s[0..k-1] with coefficients h. */
static double weighted_mean(const mesh *m, const int *s, const double *h, int k,
                            const double *T) {
  const hb_int *cells = mesh_cells(m);
  const double *x = mesh_coords(m);
  double num = 0, den = 0;
  for (int q = 0; q < k; q++) {
    hb_int nf;
    const hb_int *fc;
    const int *ff;
    mesh_surface_faces(m, s[q], &nf, &fc, &ff);
    for (hb_int j = 0; j < nf; j++) {
      hb_int nd[4];
      for (int i = 0; i < 4; i++) nd[i] = cells[8 * fc[j] + MESH_HEX_FACE[ff[j]][i]];
      double e1[3], e2[3], c[3];
      for (int d = 0; d < 3; d++) {
        e1[d] = x[3 * nd[1] + d] - x[3 * nd[0] + d];
        e2[d] = x[3 * nd[3] + d] - x[3 * nd[0] + d];
      }
      c[0] = e1[1] * e2[2] - e1[2] * e2[1];
      c[1] = e1[2] * e2[0] - e1[0] * e2[2];
      c[2] = e1[0] * e2[1] - e1[1] * e2[0];
      double area = sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
      double tm = 0.25 * (T[nd[0]] + T[nd[1]] + T[nd[2]] + T[nd[3]]);
      num += h[q] * area * tm;
      den += h[q] * area;
    }
  }
  return num / den;
}

static void steady_node(void) {
  hb_error err;
  mesh *m = NULL;
  CHECK_OK(mesh_block(10, 5, 4, 0.1, 0.05, 0.04, &m, &err), &err);
  fem_problem *p = NULL;
  CHECK_OK(fem_problem_create(m, &p, &err), &err);
  fem_material mat = {45, 0, NULL, NULL, 7800, 460};
  CHECK_OK(fem_set_material(p, 0, &mat, &err), &err);
  CHECK_OK(fem_add_flux(p, mesh_find_surface(m, "xmin"), 5e3, NULL, NULL, &err), &err);
  CHECK_OK(fem_add_film(p, mesh_find_surface(m, "ymin"), 25, 300, NULL, NULL, &err), &err);
  int node = -1;
  CHECK_OK(fem_add_lumped_node(p, "cavity", 0, &node, &err), &err);
  const int s[2] = {mesh_find_surface(m, "xmax"), mesh_find_surface(m, "zmax")};
  const double h[2] = {30, 80};
  for (int q = 0; q < 2; q++) CHECK_OK(fem_add_film_to_node(p, s[q], h[q], node, &err), &err);
  hb_int n = fem_num_dofs(p);
  CHECK_NEAR((double)n, (double)mesh_num_nodes(m) + 1, 0, "unknowns = mesh nodes + 1");
  double *T = calloc((size_t)n, sizeof *T);
  fem_stats st = fem_test_solve(p, m, 300, T, "steady block + cavity node");
  double tn = fem_lumped_temp(p, T, node), want = weighted_mean(m, s, h, 2, T);
  printf("     cavity node %.9f K, h-area-weighted mean of xmax, zmax %.9f K\n", tn, want);
  CHECK_NEAR((tn - want) / (want - 300), 0, 1e-10,
             "node T = weighted surface mean, rel. to T - T_sink");
  double q = fem_lumped_film_heat(p, node, T);
  CHECK_NEAR(q, 0, 1e-9 * st.flux_w, "heat into the node (W)");
  CHECK_NEAR(st.node_film_w, 0, 1e-9 * st.flux_w, "fem_stats.node_film_w (W)");
  CHECK(fem_find_lumped(p, "cavity") == node, "find the node by name");
  fem_test_error(fem_write_ccx(p, "/tmp/hotbox_lumped_never.inp", &err), &err,
                 "lumped node 'cavity'");
  free(T);
  fem_problem_destroy(&p);
  mesh_destroy(&m);
}

static void two_body(void) {
  hb_error err;
  const double L = 0.02, h = 50, rho = 8900, cp = 385, Cn = 800, P = 5, Tb0 = 350, Tn0 = 300;
  mesh *m = NULL;
  CHECK_OK(mesh_block(2, 2, 2, L, L, L, &m, &err), &err);
  fem_problem *p = NULL;
  CHECK_OK(fem_problem_create(m, &p, &err), &err);
  fem_material mat = {1e5, 0, NULL, NULL, rho, cp};
  CHECK_OK(fem_set_material(p, 0, &mat, &err), &err);
  int node;
  CHECK_OK(fem_add_lumped_node(p, "grease", Cn, &node, &err), &err);
  for (int s = 0; s < mesh_num_surfaces(m); s++)
    CHECK_OK(fem_add_film_to_node(p, s, h, node, &err), &err);
  CHECK_OK(fem_add_node_power(p, node, P, &err), &err);
  hb_int n = fem_num_dofs(p);
  double *T = calloc((size_t)n, sizeof *T);
  for (hb_int i = 0; i < n; i++) T[i] = Tb0;
  T[n - 1] = Tn0;
  /* steady: no sink anywhere */
  fem_test_error(fem_solve_steady(p, NULL, T, NULL, &err), &err, "without film or radiation");
  for (hb_int i = 0; i < n; i++) T[i] = Tb0;
  T[n - 1] = Tn0;
  const double Cb = rho * cp * L * L * L, hA = h * 6 * L * L, lam = hA * (1 / Cb + 1 / Cn);
  const double dT0 = Tb0 - Tn0, dTinf = -P / (Cn * lam), E0 = Cb * Tb0 + Cn * Tn0;
  fem_transient_opts o = {.rtol = 1e-9, .atol_k = 1e-9};
  fem_transient *tr = NULL;
  CHECK_OK(fem_transient_create(p, &o, 0, T, &tr, &err), &err);
  double worst = 0;
  for (int k = 1; k <= 4; k++) {
    double t = k * 0.75 / lam;
    CHECK_OK(fem_transient_advance(tr, t, &err), &err);
    const double *Tt = fem_transient_temp(tr);
    double dT = dTinf + (dT0 - dTinf) * exp(-lam * t), E = E0 + P * t;
    double tb = (E + Cn * dT) / (Cb + Cn), tn = tb - dT;
    worst = fmax(worst, fabs(Tt[n - 1] - tn) / dT0);
    for (hb_int i = 0; i + 1 < n; i++) worst = fmax(worst, fabs(Tt[i] - tb) / dT0);
    printf("     t = %.5g s: block %.8f K (analytic %.8f), node %.8f K (analytic %.8f)\n", t,
           Tt[0], tb, Tt[n - 1], tn);
  }
  CHECK_NEAR(worst, 0, 1e-4, "two-body: max |T - T_exact| / |dT_0|");
  fem_transient_stats st;
  fem_transient_get_stats(tr, &st);
  printf("     two-body: %ld steps, %ld factorisations, %ld solves; E_in %.6g J, stored "
         "%.6g J\n", st.steps, st.factorizations, st.solves, st.energy_in_j, st.stored_j);
  CHECK_NEAR(st.energy_in_j, P * st.t_s, 1e-9 * P * st.t_s, "two-body: E_in = P t (J)");
  CHECK_NEAR(st.imbalance_rel, 0, 1e-4, "two-body: energy imbalance (rel)");
  fem_transient_destroy(&tr);
  free(T);
  fem_problem_destroy(&p);
  mesh_destroy(&m);
}

static void errors(void) {
  hb_error err;
  mesh *m = NULL;
  CHECK_OK(mesh_block(1, 1, 1, 1, 1, 1, &m, &err), &err);
  fem_problem *p = NULL;
  CHECK_OK(fem_problem_create(m, &p, &err), &err);
  fem_material mat = {10, 0, NULL, NULL, 1000, 500};
  CHECK_OK(fem_set_material(p, 0, &mat, &err), &err);
  int node;
  fem_test_error(fem_add_lumped_node(p, "air", -1, &node, &err), &err, "capacity_j_k");
  CHECK_OK(fem_add_lumped_node(p, "air", 0, &node, &err), &err);
  int other;
  fem_test_error(fem_add_lumped_node(p, "air", 1, &other, &err), &err, "twice");
  fem_test_error(fem_add_film_to_node(p, 0, 10, 3, &err), &err, "lumped node 3");
  fem_test_error(fem_add_film_to_node(p, 0, -1, 0, &err), &err, "h = -1");
  fem_test_error(fem_add_node_power(p, 0, NAN, &err), &err, "'air'");
  CHECK_OK(fem_add_film_to_node(p, 0, 10, node, &err), &err);
  CHECK_OK(fem_add_film(p, 1, 10, 300, NULL, NULL, &err), &err);
  double T[9];
  for (int i = 0; i < 9; i++) T[i] = 300;
  fem_transient *tr = NULL;
  fem_test_error(fem_transient_create(p, NULL, 0, T, &tr, &err), &err,
                 "lumped node 'air' has capacity_j_k = 0");
  fem_test_error(fem_set_film_to_node(p, 0, -5, &err), &err, "h = -5");
  T[8] = NAN;
  fem_test_error(fem_solve_steady(p, NULL, T, NULL, &err), &err, "lumped node 'air'");
  fem_problem_destroy(&p);
  mesh_destroy(&m);
}

int main(void) {
  steady_node();
  two_body();
  errors();
  return test_summary();
}
