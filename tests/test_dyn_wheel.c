/* dynamics/dyn_wheel: Hertz contact, wheel flats and polygons, Kalker creep with
 * Shen-Hedrick-Elkins saturation, excitation frequencies. Expected values are computed by
 * hand (python, double precision) from the formulas of REFERENCE §3 and seeds 000, 002,
 * 003, 004; each check names its source and tolerance. */
#include <string.h>

#include "dynamics/dynamics.h"
#include "testutil.h"

#define R_TEST 0.43 /* m, REFERENCE §4 wheel radius (seeds 003/004 print none) */

static void expect_error(int rc, const hb_error *err, const char *needle) {
  int ok = rc < 0 && strstr(err->msg, needle) != NULL;
  printf("%s error contains '%s': %s\n", ok ? "ok  " : "FAIL", needle,
         rc < 0 ? err->msg : "(no error)");
  CHECK(ok, "expected an error containing '%s'", needle);
}

static double dev_at(const dyn_wheel_defects *w, double theta, double *d1) {
  double dr;
  dyn_wheel_radius_dev(w, theta, &dr, d1);
  return dr;
}

/* Central difference of dr over theta vs the analytic derivative, relative to max(|d1|, s). */
static double fd_error(const dyn_wheel_defects *w, double theta, double scale) {
  double h = 1e-7, d1;
  dev_at(w, theta, &d1);
  double fd = (dev_at(w, theta + h, NULL) - dev_at(w, theta - h, NULL)) / (2 * h);
  return fabs(fd - d1) / fmax(fabs(d1), scale);
}

static void test_hertz(void) {
  double g = dyn_hertz_g(DYN_TREAD_WORN, R_TEST), k;
  CHECK_NEAR(g, 4.253421600749904e-08, 1e-20, "G worn R=0.43 (seed 002 eq 10), abs 1e-20");
  CHECK_NEAR(dyn_hertz_g(DYN_TREAD_CONICAL, R_TEST), 4.57e-8 * pow(R_TEST, -0.149), 1e-20,
             "G conical (REFERENCE 3), abs 1e-20");
  double dz = dyn_hertz_compression(70e3, g);
  printf("static compression under 70 kN, worn tread, R = 0.43 m: %.6g m\n", dz);
  CHECK_NEAR(dz, 7.224433408342874e-05, 1e-15, "static dZ 70 kN (G P^2/3), abs 1e-15 m");
  CHECK_NEAR(dyn_hertz_force(dz, g, &k) / 70e3, 1, 1e-12, "P(dZ(70 kN)) inverse, rel 1e-12");
  printf("contact stiffness at 70 kN: %.6g N/m\n", k);
  double h = 1e-4 * dz;
  double fd = (dyn_hertz_force(dz + h, g, NULL) - dyn_hertz_force(dz - h, g, NULL)) / (2 * h);
  CHECK_NEAR(fd / k, 1, 1e-6, "dP/ddZ vs central difference, rel 1e-6");
  CHECK_NEAR(dyn_hertz_force(-1e-6, g, &k), 0, 0, "no tension (seed 000 eq 1), exact");
  CHECK_NEAR(k, 0, 0, "zero stiffness out of contact, exact");
}

static dyn_wheel_defects flat_wheel(dyn_flat_type t, double length, double depth) {
  dyn_wheel_defects w;
  memset(&w, 0, sizeof w);
  w.radius_m = R_TEST;
  w.flat = t;
  w.flat_length_m = length;
  w.flat_depth_m = depth;
  w.flat_angle_rad = 1.0;
  w.flat_wear = 0.5;
  return w;
}

/* Depth at the centre, zero outside, continuity at the ends, periodicity, derivative. */
static void check_flat_shape(const char *name, const dyn_wheel_defects *w, double depth,
                             double span) {
  hb_error err;
  char what[128];
  double r = w->radius_m, th = w->flat_angle_rad, half = 0.5 * span / r, eps = 1e-12, d1;
  CHECK_OK(dyn_wheel_defects_check(w, &err), &err);
  snprintf(what, sizeof what, "%s: dr at centre = -d, abs 1e-15 m", name);
  CHECK_NEAR(dev_at(w, th, NULL), -depth, 1e-15, what);
  snprintf(what, sizeof what, "%s: dr just outside the span = 0, exact", name);
  CHECK_NEAR(dev_at(w, th + half + eps, &d1) + fabs(d1), 0, 0, what);
  snprintf(what, sizeof what, "%s: continuous at the end (1e-12 rad in), |dr| < 1e-13 m", name);
  CHECK_NEAR(dev_at(w, th + half - eps, NULL), 0, 1e-13, what);
  CHECK_NEAR(dev_at(w, th - half + eps, NULL), 0, 1e-13, what);
  snprintf(what, sizeof what, "%s: periodic, theta +- 2 pi k, abs 1e-15 m", name);
  double a = th + 0.3 * half, ref = dev_at(w, a, NULL);
  CHECK_NEAR(dev_at(w, a + 6 * HB_PI, NULL) - ref, 0, 1e-15, what);
  CHECK_NEAR(dev_at(w, a - 4 * HB_PI, NULL) - ref, 0, 1e-15, what);
  snprintf(what, sizeof what, "%s: across theta = 0 / 2 pi, abs 1e-15 m", name);
  dyn_wheel_defects w0 = *w;
  w0.flat_angle_rad = 0;
  CHECK_NEAR(dev_at(&w0, -0.5 * half, NULL) - dev_at(&w0, 2 * HB_PI - 0.5 * half, NULL), 0, 1e-15,
             what);
  snprintf(what, sizeof what, "%s: d(dr)/dtheta vs central difference, rel 1e-5", name);
  CHECK_NEAR(fd_error(w, th + 0.37 * half, depth), 0, 1e-5, what);
  CHECK_NEAR(fd_error(w, th - 0.81 * half, depth), 0, 1e-5, what);
}

static void test_flats(void) {
  double d = 0.6e-3, l0 = dyn_flat_new_length(R_TEST, d), depth, span;
  CHECK_NEAR(l0, 0.04542730456454576, 1e-15, "L0(d=0.6mm, R=0.43) seed 004 eq 10, abs 1e-15");
  dyn_wheel_defects w = flat_wheel(DYN_FLAT_NEW, l0, 0);
  dyn_flat_size(&w, &depth, &span);
  CHECK_NEAR(depth, d, 1e-15, "new flat: depth from L0 inverts seed 004 eq 10, abs 1e-15 m");
  printf("new flat d = 0.6 mm: seed L0 %.9g m, arc span %.9g m (rel diff %.3g)\n", l0, span,
         span / l0 - 1);
  CHECK_NEAR(2 * R_TEST * sin(0.5 * span / R_TEST) / l0 - 1, -3 * d / (16 * R_TEST), 2e-6,
             "exact chord / seed L0 = 1 - 3d/(16R), abs 2e-6");
  CHECK_NEAR(span / l0 - 1, 7 * d / (48 * R_TEST), 2e-6,
             "arc span / seed L0 = 1 + 7d/(48R), abs 2e-6");
  check_flat_shape("new", &w, d, span);

  w = flat_wheel(DYN_FLAT_ROUNDED, 0, d);
  dyn_flat_size(&w, &depth, &span);
  CHECK_NEAR(span, 0.5 * HB_PI * l0, 1e-15, "rounded: L1 = pi L0/2 (seed 004 eq 10), abs 1e-15");
  check_flat_shape("rounded", &w, d, span);
  double d1, half = 0.5 * span / R_TEST;
  dev_at(&w, w.flat_angle_rad + half - 1e-12, &d1);
  CHECK_NEAR(d1, 0, 1e-12, "rounded: C1 at the end, d(dr)/dtheta -> 0, abs 1e-12 m/rad");

  w = flat_wheel(DYN_FLAT_TRANSITIONAL, 0, d);
  check_flat_shape("transitional w=0.5", &w, d, 0.5 * HB_PI * l0);
  dyn_wheel_defects wn = flat_wheel(DYN_FLAT_NEW, 0, d), wr = flat_wheel(DYN_FLAT_ROUNDED, 0, d);
  double th = w.flat_angle_rad + 0.02;
  CHECK_NEAR(dev_at(&w, th, NULL), 0.5 * (dev_at(&wn, th, NULL) + dev_at(&wr, th, NULL)), 1e-18,
             "transitional w=0.5 = mean of new and rounded, abs 1e-18 m");

  double lf = 0.030, df = dyn_flat_seed003_depth(R_TEST, lf);
  CHECK_NEAR(df, 1.308139534883721e-4, 1e-18, "D_f = L^2/(16R), L=30mm R=0.43 (seed 003 eq 2)");
  w = flat_wheel(DYN_FLAT_SEED003, lf, 0);
  check_flat_shape("seed003", &w, df, lf);
  double xp = 0.0071, x = xp - 0.5 * lf; /* seed 003's x' in [0, L_f] */
  CHECK_NEAR(dev_at(&w, w.flat_angle_rad + x / R_TEST, NULL),
             -0.5 * df * (1 - cos(2 * HB_PI * xp / lf)), 1e-18,
             "seed003 profile = 1/2 D_f (1 - cos 2 pi x'/L_f), abs 1e-18 m");
  w = flat_wheel(DYN_FLAT_ROUNDED, lf, 0);
  dyn_flat_size(&w, &depth, &span);
  printf("30 mm flat: seed 003 depth %.6g m, seed 004 rounded depth %.6g m (ratio %.4f)\n", df,
         depth, df / depth);
  CHECK_NEAR(df / depth, 2 * HB_PI * HB_PI / 16, 1e-3,
             "seed003 / rounded depth at equal length ~ 2 pi^2/16, abs 1e-3");

  /* the chord pivoting about its edges: R - R cos(alpha - |phi|), below the chord's Z */
  w = flat_wheel(DYN_FLAT_NEW_PIVOT, 0, d);
  dyn_wheel_defects wc = flat_wheel(DYN_FLAT_NEW, 0, d);
  dyn_flat_size(&w, &depth, &span);
  check_flat_shape("new_pivot", &w, d, span);
  double al = acos(1 - d / R_TEST), ph = 0.4 * al, dl, dh;
  CHECK_NEAR(dev_at(&w, w.flat_angle_rad + ph, NULL), -(R_TEST - R_TEST * cos(al - ph)), 1e-18,
             "new_pivot: Z = R - R cos(alpha - phi), abs 1e-18 m");
  CHECK(dev_at(&w, w.flat_angle_rad + ph, NULL) > dev_at(&wc, wc.flat_angle_rad + ph, NULL),
        "new_pivot: the wheel stands higher than on the chord's contact point");
  dev_at(&w, w.flat_angle_rad - 1e-12, &dl), dev_at(&w, w.flat_angle_rad + 1e-12, &dh);
  CHECK_NEAR((dh - dl) / R_TEST, 2 * sin(al), 1e-9,
             "new_pivot: one kink of 2 sin(alpha) ~ 2 alpha at the middle, abs 1e-9");
  dev_at(&w, w.flat_angle_rad + al - 1e-12, &dl);
  CHECK_NEAR(dl, 0, 1e-12, "new_pivot: smooth at the edges, abs 1e-12 m/rad");

  /* worn rounded flat (seed 004 §4.4): depth 0.1 mm kept, length 60 mm > L1 = 29.1 mm */
  w = flat_wheel(DYN_FLAT_ROUNDED, 0.060, 0.1e-3);
  dyn_flat_size(&w, &depth, &span);
  CHECK_NEAR(depth + span, 0.1e-3 + 0.060, 0, "worn rounded: given depth and length, exact");
  check_flat_shape("worn rounded 60 mm x 0.1 mm", &w, 0.1e-3, 0.060);
  CHECK_NEAR(dev_at(&w, w.flat_angle_rad + 0.015 / R_TEST, NULL), -0.05e-3, 1e-18,
             "worn rounded: Z(L/4) = d/2 (seed 004 eq 10's cosine), abs 1e-18 m");
}

static void test_polygons(void) {
  dyn_wheel_defects w;
  memset(&w, 0, sizeof w);
  w.radius_m = 0.46;
  w.num_polygons = 2;
  w.polygons[0] = (dyn_polygon){20, 0.03e-3, 0.4};
  w.polygons[1] = (dyn_polygon){3, 0.01e-3, -1.0};
  hb_error err;
  CHECK_OK(dyn_wheel_defects_check(&w, &err), &err);
  double th = 2.345, want = -(0.03e-3 * sin(20 * th + 0.4) + 0.01e-3 * sin(3 * th - 1.0));
  CHECK_NEAR(dev_at(&w, th, NULL), want, 1e-18,
             "two orders summed, dr = -sum A sin (seed 002 eq 13)");
  CHECK_NEAR(dev_at(&w, th + 2 * HB_PI, NULL), want, 1e-15, "polygon periodic in 2 pi, abs 1e-15");
  CHECK_NEAR(fd_error(&w, th, 1e-6), 0, 1e-6, "polygon derivative vs central difference, rel 1e-6");
  w.flat = DYN_FLAT_ROUNDED;
  w.flat_depth_m = 0.1e-3;
  w.flat_angle_rad = th;
  CHECK_NEAR(dev_at(&w, th, NULL), want - 0.1e-3, 1e-18, "flat and polygon add, abs 1e-18 m");
}

static void test_frequencies(void) {
  double v = 300 / 3.6, f = dyn_polygon_frequency_hz(20, v, 0.46);
  printf("20th-order polygon, 300 km/h, R = 0.46 m: %.4f Hz (REFERENCE/seed 002: 576.5)\n", f);
  CHECK_NEAR(f, 576.6483445358526, 1e-9, "N V/(2 pi R), N=20 300 km/h R=0.46, abs 1e-9 Hz");
  CHECK_NEAR(f, 576.5, 0.2, "seed 002's 576.5 Hz, abs 0.2 Hz (R = 0.46 gives 576.65)");
  CHECK_NEAR(dyn_polygon_frequency_hz(20, v, 0.460118), 576.5, 1e-3,
             "576.5 Hz needs R = 0.460118 m, abs 1e-3 Hz");
  CHECK_NEAR(dyn_flat_period_s(v, R_TEST), 2 * HB_PI * R_TEST / v, 1e-15, "flat period 2 pi R/V");
}

static void test_she(void) {
  double mun = 0.3 * 70e3;
  double u = 1e-3, rel = dyn_she_saturate(u * mun, mun) / (u * mun) - 1;
  CHECK_NEAR(rel, 0, 1e-3, "SHE at F/muN = 1e-3 is linear, rel 1e-3");
  u = 0.01;
  rel = dyn_she_saturate(u * mun, mun) / (u * mun) - 1;
  printf("SHE at F/muN = 0.01: relative reduction %.6g (= u/3 - u^2/27)\n", -rel);
  CHECK_NEAR(-rel, u / 3 - u * u / 27, 1e-12, "SHE at 0.01: 1 - F'/F = u/3 - u^2/27, abs 1e-12");
  CHECK_NEAR(dyn_she_saturate(3 * mun, mun), mun, 1e-9, "SHE at 3 muN = muN, abs 1e-9 N");
  CHECK_NEAR(dyn_she_saturate(7 * mun, mun), mun, 0, "SHE beyond 3 muN = muN exactly");
  int mono = 1;
  for (int i = 1; i <= 400; i++)
    mono &= dyn_she_saturate(i * 0.01 * mun, mun) >= dyn_she_saturate((i - 1) * 0.01 * mun, mun);
  CHECK(mono, "SHE monotone on [0, 4 muN]");
  printf("%s SHE monotone on [0, 4 muN] in steps of 0.01\n", mono ? "ok  " : "FAIL");
  double h = 1e-5 * mun, left = (mun - dyn_she_saturate(3 * mun - h, mun)) / h;
  CHECK_NEAR(left, 0, 1e-5, "SHE C1 at 3 muN: left slope -> 0, abs 1e-5");
}

static void test_creep(void) {
  dyn_contact c;
  double fx, fy, mz, e = 2.1e11, nu = 0.3;
  dyn_contact_circular(70e3, 0.3, e, nu, 0.3, &c);
  CHECK_NEAR(c.a_m, 0.005148857634577687, 1e-15, "Hertz circle a = (3PR/4E*)^(1/3), abs 1e-15 m");
  double g = e / (2 * (1 + nu)), a2 = c.a_m * c.a_m;
  dyn_creep_forces(&c, 1e-6, 0, 0, &fx, &fy, &mz);
  CHECK_NEAR(fx / (-g * a2 * 4.336 * 1e-6), 1, 1e-3, "small creep: Fx = -f11 xi_x, rel 1e-3");
  dyn_creep_forces(&c, 0, 1e-6, 0, &fx, &fy, &mz);
  CHECK_NEAR(mz / -fy * 3.732 / (1.502 * c.a_m), 1, 1e-12, "Mz/Fy = -f23/f22 (seed 002 eq 11)");
  dyn_creep_forces(&c, 0.05, 0.02, 0, &fx, &fy, &mz);
  CHECK_NEAR(hypot(fx, fy), 0.3 * 70e3, 1e-6, "large creep: |F| = mu N exactly, abs 1e-6 N");
  CHECK_NEAR(fy / fx, 0.02 * 3.732 / (0.05 * 4.336), 1e-12, "saturation keeps the direction");
  dyn_contact_circular(0, 0.3, e, nu, 0.3, &c);
  dyn_creep_forces(&c, 0.01, 0.01, 0.1, &fx, &fy, &mz);
  CHECK_NEAR(fabs(fx) + fabs(fy) + fabs(mz), 0, 0, "no normal force: no creep force, exact");
}

static void test_errors(void) {
  hb_error err;
  dyn_wheel_defects w = flat_wheel(DYN_FLAT_NEW, 0.03, 1e-4);
  expect_error(dyn_wheel_defects_check(&w, &err), &err, "exactly one of flat_length_m");
  w = flat_wheel(DYN_FLAT_ROUNDED, 0.02, 1e-4); /* L1(0.1 mm) = 29.1 mm */
  expect_error(dyn_wheel_defects_check(&w, &err), &err, "at least L1 = 0.0291");
  w = flat_wheel(DYN_FLAT_ROUNDED, 2.0, 0);
  expect_error(dyn_wheel_defects_check(&w, &err), &err, "flat_length_m = 2 must be < 2 R");
  w = flat_wheel(DYN_FLAT_SEED003, 0, 0.7 * R_TEST); /* 4 sqrt(R d) = 3.3 R > pi R */
  expect_error(dyn_wheel_defects_check(&w, &err), &err, "circumference");
  w = flat_wheel(DYN_FLAT_NEW, 2.0, 0);
  expect_error(dyn_wheel_defects_check(&w, &err), &err, "flat_length_m = 2 must be < 2 R");
  w = flat_wheel(DYN_FLAT_TRANSITIONAL, 0.03, 0);
  w.flat_wear = 1.5;
  expect_error(dyn_wheel_defects_check(&w, &err), &err, "flat_wear = 1.5");
  w = flat_wheel(DYN_FLAT_NONE, 0, 0);
  w.num_polygons = 1;
  w.polygons[0] = (dyn_polygon){0, 1e-5, 0};
  expect_error(dyn_wheel_defects_check(&w, &err), &err, "polygon 0: order = 0");
  w.radius_m = -1;
  expect_error(dyn_wheel_defects_check(&w, &err), &err, "radius_m = -1");
}

int main(void) {
  test_hertz();
  test_flats();
  test_polygons();
  test_frequencies();
  test_she();
  test_creep();
  test_errors();
  return test_summary();
}
