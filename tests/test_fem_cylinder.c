/* fem: thick-walled cylinder r_i <= r <= r_o (mesh_annulus, height H_CYL, top and bottom
 * adiabatic) with a uniform flux q_in into the body at r_i and a film h (T - T_s) at r_o.
 * Exact (radial conduction, -k T' = q_in r_i / r at every r):
 *   T(r) = T_s + q_in r_i / (h r_o) + (q_in r_i / k) ln(r_o / r).
 * The mesh is a polygon: the inner/outer surfaces are inscribed polygons of nt sides whose
 * area is 2 pi r h (1 - pi^2/(6 nt^2) + ...), so the discrete problem carries an O(1/nt^2)
 * geometric error on top of the O(h^2) trilinear one; both vanish at order 2 and the
 * comparison is made against the exact solution above, to which the FE converges.
 * Tolerances: three meshes (nr, nt) = (3, 24), (6, 48), (12, 96), one cell high; the max
 * nodal error must fall at order 2 +- 0.3 between successive meshes and be < 1e-3 relative
 * to the temperature rise on the finest; the energy balance < 1e-8 (fem_test_solve); the
 * flux power equals q_in times the discrete inner area to 1e-12; the solution is
 * independent of z and of the angle to 1e-9 of the rise (the mesh is rotationally
 * symmetric node by node). */
#include <math.h>
#include <stdlib.h>

#include "fem_testutil.h"

static const double RI = 0.05, RO = 0.1, H_CYL = 0.02, K = 20.0, QIN = 1e5, HF = 500.0,
                    TS = 300.0;

static double exact(double r) {
  return TS + QIN * RI / (HF * RO) + (QIN * RI / K) * log(RO / r);
}

/* Max nodal error on an nr x nt x 1 annulus. */
static double run(int nr, int nt) {
  hb_error err;
  mesh *m = NULL;
  CHECK_OK(mesh_annulus(nr, nt, 1, RI, RO, H_CYL, &m, &err), &err);
  fem_problem *p = NULL;
  CHECK_OK(fem_problem_create(m, &p, &err), &err);
  fem_material mat = {K, 0, NULL, NULL, 7800, 460};
  CHECK_OK(fem_set_material(p, mesh_find_part(m, "cylinder"), &mat, &err), &err);
  int inner = mesh_find_surface(m, "inner"), outer = mesh_find_surface(m, "outer");
  CHECK(inner >= 0 && outer >= 0, "annulus has surfaces inner and outer");
  CHECK_OK(fem_add_flux(p, inner, QIN, NULL, NULL, &err), &err);
  CHECK_OK(fem_add_film(p, outer, HF, TS, NULL, NULL, &err), &err);
  hb_int n = mesh_num_nodes(m);
  double *T = calloc((size_t)n, sizeof *T);
  char what[96];
  snprintf(what, sizeof what, "annulus nr %d nt %d", nr, nt);
  fem_test_solve(p, m, TS, T, what);

  const double *x = mesh_coords(m);
  double rise = exact(RI) - TS, emax = 0, tmin_in = INFINITY, tmax_in = -INFINITY;
  for (hb_int i = 0; i < n; i++) {
    double r = hypot(x[3 * i], x[3 * i + 1]);
    emax = fmax(emax, fabs(T[i] - exact(r)));
    if (fabs(r - RI) < 1e-12 * RO) {
      tmin_in = fmin(tmin_in, T[i]);
      tmax_in = fmax(tmax_in, T[i]);
    }
  }
  char label[160];
  snprintf(label, sizeof label, "%s: inner-wall T spread (rotational symmetry, K)", what);
  CHECK_NEAR(tmax_in - tmin_in, 0, 1e-9 * rise, label);
  double area = mesh_surface_area(m, inner);
  snprintf(label, sizeof label, "%s: flux power = q_in * discrete inner area (W)", what);
  CHECK_NEAR(fem_load_power(p, 0, T, NULL, NULL), QIN * area, 1e-12 * QIN * area, label);
  printf("     %s: inner area / (2 pi r_i H) = %.9f, max nodal error %.6e K (%.3e of rise)\n",
         what, area / (2 * HB_PI * RI * H_CYL), emax, emax / rise);
  free(T);
  fem_problem_destroy(&p);
  mesh_destroy(&m);
  return emax;
}

int main(void) {
  const int nr[3] = {3, 6, 12}, nt[3] = {24, 48, 96};
  double e[3];
  for (int l = 0; l < 3; l++) e[l] = run(nr[l], nt[l]);
  for (int l = 0; l < 2; l++) {
    double order = fem_test_order(e[l], e[l + 1], 1.0 / nr[l], 1.0 / nr[l + 1]);
    char label[96];
    snprintf(label, sizeof label, "order of max nodal error, mesh %d -> %d", l + 1, l + 2);
    CHECK_NEAR(order, 2.0, 0.3, label);
  }
  CHECK_NEAR(e[2] / (exact(RI) - TS), 0, 1e-3, "finest mesh: max nodal error / rise");
  return test_summary();
}
