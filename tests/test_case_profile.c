/* case/profile: operating-profile CSV. Linear interpolation is exact for a piecewise-linear
 * profile (1e-12); SI conversion (km/h -> m/s, C -> K); held beyond the end; columns in any
 * order; every malformed file fails naming file, line and column; the shipped service day
 * (loads/profiles/service_day.csv) has the shape its README promises. */
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "case/case.h"
#include "testutil.h"

static const char *write_tmp(const char *name, const char *text) {
  static char path[256];
  snprintf(path, sizeof path, "/tmp/hb_profile_%d_%s.csv", (int)getpid(), name);
  FILE *f = fopen(path, "w");
  fputs(text, f);
  fclose(f);
  return path;
}

static void check_interpolation(void) {
  hb_error err = {0};
  case_profile *p;
  const char *path = write_tmp("ok", "ambient_c,time_s,speed_kmh,note\n"
                                      "10,0,0,depot\n"
                                      "20,100,360,run\n"
                                      "\n"
                                      "20,300,360,\n");
  CHECK_OK(case_profile_read(path, &p, &err), &err);
  CHECK(case_profile_num_points(p) == 3, "3 points, got %d", case_profile_num_points(p));
  CHECK_NEAR(case_profile_duration_s(p), 300, 0, "duration");
  double v, a;
  case_profile_at(p, 25, &v, &a); /* a quarter of the way up: 90 km/h, 12.5 C */
  CHECK_NEAR(v, 25.0, 1e-12, "speed at 25 s (m/s)");
  CHECK_NEAR(a, 12.5 + HB_KELVIN_OFFSET, 1e-12, "ambient at 25 s (K)");
  case_profile_at(p, 200, &v, &a);
  CHECK_NEAR(v, 100.0, 1e-12, "speed on the plateau");
  case_profile_at(p, 1e6, &v, &a);
  CHECK_NEAR(v, 100.0, 1e-12, "held after the end");
  case_profile_at(p, 0, &v, &a);
  CHECK_NEAR(a, 10 + HB_KELVIN_OFFSET, 1e-12, "start ambient");
  case_profile_destroy(&p);
  remove(path);
}

static void check_bad(const char *text, const char *expect) {
  hb_error err = {0};
  case_profile *p = NULL;
  const char *path = write_tmp("bad", text);
  int rc = case_profile_read(path, &p, &err);
  int named = strstr(err.msg, expect) != NULL && strstr(err.msg, path) != NULL;
  printf("%s bad profile -> \"%s\"\n", rc < 0 && named && !p ? "ok  " : "FAIL", err.msg);
  CHECK(rc < 0 && named && !p, "expected an error containing '%s'", expect);
  remove(path);
}

static void check_service_day(void) {
  hb_error err = {0};
  case_profile *p;
  CHECK_OK(case_profile_read("../loads/profiles/service_day.csv", &p, &err), &err);
  double vmax = 0, t, v, a, amin = 1e9, amax = 0, t200 = 0, t300 = 0;
  int n = case_profile_num_points(p);
  for (int i = 0; i < n; i++) {
    case_profile_point(p, i, &t, &v, &a);
    if (v > vmax) vmax = v;
    if (a < amin) amin = a;
    if (a > amax) amax = a;
  }
  for (double s = 0; s < case_profile_duration_s(p); s += 10) { /* time near each speed */
    case_profile_at(p, s, &v, &a);
    if (fabs(v * 3.6 - 300) < 1) t300 += 10;
    if (fabs(v * 3.6 - 200) < 1) t200 += 10;
  }
  CHECK_NEAR(case_profile_duration_s(p), 86400, 0, "service day lasts 24 h");
  CHECK_NEAR(vmax * 3.6, 300, 1e-9, "top speed 300 km/h");
  CHECK(t300 > 6 * 3600, "more than 6 h at 300 km/h (%g h)", t300 / 3600);
  CHECK(t200 > 1 * 3600, "more than 1 h at 200 km/h (%g h)", t200 / 3600);
  case_profile_point(p, 0, &t, &v, &a);
  CHECK(v == 0, "starts standing");
  case_profile_point(p, n - 1, &t, &v, &a);
  CHECK(v == 0, "ends standing (night stop)");
  CHECK(amin > 273.15 && amax < 273.15 + 35, "ambient between 0 and 35 C");
  case_profile_destroy(&p);
}

/* A profile from arrays (SI): linear between its points, as a file's; bad points named. */
static void check_create(void) {
  hb_error err = {0};
  case_profile *p = NULL;
  double t[3] = {0, 100, 400}, v[3] = {0, 50, 50}, ta[3] = {283.15, 283.15, 293.15}, sv, sa;
  CHECK_OK(case_profile_create(3, t, v, ta, &p, &err), &err);
  case_profile_at(p, 50, &sv, &sa);
  CHECK_NEAR(sv, 25, 1e-12, "created profile: speed halfway up (m/s)");
  case_profile_at(p, 250, &sv, &sa);
  CHECK_NEAR(sa, 288.15, 1e-12, "created profile: ambient halfway (K)");
  CHECK_NEAR(case_profile_duration_s(p), 400, 0, "created profile: duration (s)");
  case_profile_destroy(&p);
  t[2] = 100;
  CHECK(case_profile_create(3, t, v, ta, &p, &err) < 0 && strstr(err.msg, "point 2") && !p,
        "created profile: repeated time is an error naming the point: %s", err.msg);
  t[2] = 400, v[1] = -1;
  CHECK(case_profile_create(3, t, v, ta, &p, &err) < 0 && strstr(err.msg, "point 1"),
        "created profile: negative speed is an error: %s", err.msg);
  CHECK(case_profile_create(1, t, v, ta, &p, &err) < 0, "created profile: one point is an error");
}

int main(void) {
  check_interpolation();
  check_create();
  check_bad("time_s,speed_kmh\n0,0\n1,10\n", "no column 'ambient_c'");
  check_bad("time_s,speed_kmh,ambient_c\n0,0,10\n10,abc,10\n", ":3: column speed_kmh");
  check_bad("time_s,speed_kmh,ambient_c\n0,0,10\n10,50,10\n10,60,10\n", ":4: time_s = 10");
  check_bad("time_s,speed_kmh,ambient_c\n0,0,10\n10,-5,10\n", "column speed_kmh");
  check_bad("time_s,speed_kmh,ambient_c\n0,0,10\n10,50\n", ":3: 2 columns");
  check_bad("time_s,speed_kmh,ambient_c\n5,0,10\n10,50,10\n", "first time_s must be 0");
  check_bad("time_s,speed_kmh,ambient_c\n0,0,10\n", "at least 2");
  check_bad("time_s,speed_kmh,ambient_c\n0,0,\"10\n", "unterminated quote");
  check_service_day();
  return test_summary();
}
