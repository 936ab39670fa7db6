/* fleet/train without the model: the [train] section (defaults; cases/default.ini's block
 * equals them; every key read, lists split and trimmed; malformed values, a per-type override
 * of the thermal model and an unknown key fail naming file, line and key; the case readers
 * accept the section); the gap bridging (an interior gap filled linearly, edges held, a gap
 * exactly max_bridge_s long bridged, a longer one reported and flagged, an empty channel an
 * error); synth's --train lists (defaults, wheelsets, malformed entries, duplicates); the
 * sensor lag against the first-order response. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "case/case.h"
#include "core/core.h"
#include "fleet/fleet.h"
#include "testutil.h"

/* Loads [train] from text; returns the status, the message into err. */
static int cfg_of(const char *text, int nset, const char *const *sets, fleet_train_cfg **c,
                  hb_error *err) {
  char path[64];
  test_write_tmp(path, sizeof path, "fleet_train", text);
  int rc = fleet_train_cfg_load(path, nset, sets, c, err);
  unlink(path);
  return rc;
}

static void check_defaults(void) {
  hb_error err = {0};
  fleet_train_cfg *c = NULL;
  CHECK_OK(cfg_of("[case]\nname = x\n", 0, NULL, &c, &err), &err);
  char buf[256];
  fleet_train_cfg_probe_list(c, buf, sizeof buf);
  CHECK(!strcmp(buf, "r3, r13"), "default sensor: '%s'", buf);
  CHECK(fleet_train_cfg_num_sets(c, FLEET_TRAILER) == 0, "no trailer overrides by default");
  CHECK(fleet_train_cfg_num_sets(c, FLEET_MOTOR) == 1 &&
            !strcmp(fleet_train_cfg_sets(c, FLEET_MOTOR)[0], FLEET_MOTOR_SETS_DEFAULT),
        "default motor overrides: %s", FLEET_MOTOR_SETS_DEFAULT);
  CHECK_NEAR(fleet_train_cfg_max_bridge_s(c), 600, 0, "default max_bridge_s");
  CHECK(strstr(fleet_train_cfg_service_day(c), "loads/profiles/service_day.csv") != NULL,
        "default service day: %s", fleet_train_cfg_service_day(c));
  fleet_rec_opts o = fleet_train_cfg_rec_opts(c, NULL);
  CHECK(o.n_car_types == 0 && o.max_gap_s == FLEET_MAX_GAP_S_DEFAULT, "default reader options");

  /* the shipped case's [train] block states the built-in defaults */
  fleet_train_cfg *d = NULL;
  CHECK_OK(fleet_train_cfg_load("../cases/default.ini", 0, NULL, &d, &err), &err);
  char bd[256];
  fleet_train_cfg_probe_list(d, bd, sizeof bd);
  int same = !strcmp(buf, bd) && fleet_train_cfg_max_bridge_s(c) == fleet_train_cfg_max_bridge_s(d);
  for (int ty = 0; ty < 2; ty++) {
    same &= fleet_train_cfg_num_sets(c, ty) == fleet_train_cfg_num_sets(d, ty);
    for (int i = 0; same && i < fleet_train_cfg_num_sets(c, ty); i++)
      same &= !strcmp(fleet_train_cfg_sets(c, ty)[i], fleet_train_cfg_sets(d, ty)[i]);
  }
  const char *a = strstr(fleet_train_cfg_service_day(c), "loads/"),
             *b = strstr(fleet_train_cfg_service_day(d), "loads/");
  same &= a && b && !strcmp(a, b);
  CHECK(same, "cases/default.ini [train] equals the built-in defaults");
  printf("%s cases/default.ini [train] = the defaults (sensor %s, motor %s)\n",
         same ? "ok  " : "FAIL", bd, FLEET_MOTOR_SETS_DEFAULT);
  fleet_train_cfg_destroy(&d);
  fleet_train_cfg_destroy(&c);
  fleet_train_cfg_destroy(&c); /* NULL: nothing */
}

static void check_keys(void) {
  hb_error err = {0};
  fleet_train_cfg *c = NULL;
  /* in the file no blank before ';' (libinih: " ;" starts a comment); --set has no comments */
  const char *sets[] = {"train.max_bridge_s=120", "speed_kmh=200",
                        "train.trailer_sets= friction.friction_scale=1.1 ; "
                        "films.installation_factor=1.2;"};
  CHECK_OK(cfg_of("[train]\nsensor = a1 ,r5,  r13\n"
                  "trailer_sets = friction.friction_scale=1.3;films.installation_factor=1.4\n"
                  "motor_sets = vehicle.car_mass_kg=40000\n"
                  "cars = A03=trailer, B07 = motor\n"
                  "max_bridge_s = 900\n"
                  "service_day = day.csv\n",
                  3, sets, &c, &err),
           &err);
  char buf[256];
  fleet_train_cfg_probe_list(c, buf, sizeof buf);
  CHECK(!strcmp(buf, "a1, r5, r13"), "sensor list trimmed: '%s'", buf);
  CHECK(fleet_train_cfg_num_sets(c, FLEET_TRAILER) == 2 &&
            !strcmp(fleet_train_cfg_sets(c, FLEET_TRAILER)[0], "friction.friction_scale=1.1") &&
            !strcmp(fleet_train_cfg_sets(c, FLEET_TRAILER)[1], "films.installation_factor=1.2"),
        "trailer_sets (from --set) split at ';' and trimmed");
  CHECK(fleet_train_cfg_num_sets(c, FLEET_MOTOR) == 1 &&
            !strcmp(fleet_train_cfg_sets(c, FLEET_MOTOR)[0], "vehicle.car_mass_kg=40000"),
        "motor_sets");
  CHECK_NEAR(fleet_train_cfg_max_bridge_s(c), 120, 0, "--set train.max_bridge_s overrides");
  fleet_rec_opts o = fleet_train_cfg_rec_opts(c, NULL);
  CHECK(o.n_car_types == 2 && !strcmp(o.car_ids[0], "A03") && o.car_types[0] == FLEET_TRAILER &&
            !strcmp(o.car_ids[1], "B07") && o.car_types[1] == FLEET_MOTOR,
        "cars map: %d entries", o.n_car_types);
  const char *sd = fleet_train_cfg_service_day(c);
  CHECK(strlen(sd) > 8 && !strcmp(sd + strlen(sd) - 8, "/day.csv") && sd[0] == '/',
        "service_day relative to the case file: %s", sd);
  fleet_train_cfg_destroy(&c);

  /* a recording with a car the [train] cars map types */
  char rec[64], cas[64];
  test_write_tmp(rec, sizeof rec, "fleet_train",
                 "time_s,speed_kmh,ambient_c,A03:1:1\n0,0,10,10\n60,0,10,10\n");
  test_write_tmp(cas, sizeof cas, "fleet_train", "[train]\ncars = A03=motor\n");
  fleet_rec *r = NULL;
  CHECK_OK(fleet_rec_read_for_case(rec, cas, 0, NULL, NULL, &r, &err), &err);
  fleet_car_type ty;
  fleet_rec_car(r, 0, &ty);
  CHECK(ty == FLEET_MOTOR, "fleet_rec_read_for_case: A03 typed by [train] cars");
  fleet_rec_destroy(&r);
  unlink(rec), unlink(cas);

  struct {
    const char *text, *frag;
  } bad[] = {
      {"[train]\nsensor = r3,,r13\n", "[train] sensor"},
      {"[train]\nsensor =\n", "[train] sensor: empty value"},
      {"[train]\nmotor_sets = vehicle.car_mass_kg\n", "expected section.key=value"},
      {"[train]\nmotor_sets = car_mass_kg=4\n", "expected section.key=value"},
      {"[train]\nmotor_sets = case.mesh_level=fine\n", "changes the thermal model"},
      {"[train]\ntrailer_sets = part:axle.material=x\n", "changes the thermal model"},
      {"[train]\ntrailer_sets = train.sensor=r1\n", "cannot be set per car type"},
      {"[train]\ncars = A03\n", "[train] cars"},
      {"[train]\ncars = A03=bus\n", "<car>=motor or <car>=trailer"},
      {"[train]\ncars = A:3=motor\n", "<car>=motor"},
      {"[train]\ncars = A03=motor, A03=trailer\n", "car A03 named twice"},
      {"[train]\nmax_bridge_s = -1\n", "max_bridge_s"},
      {"[train]\nmax_bridge_s = soon\n", "max_bridge_s"},
      {"[train]\nsensors = r3\n", "sensors"},
  };
  for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
    hb_error e = {0};
    int rc = cfg_of(bad[i].text, 0, NULL, &c, &e);
    int ok =
        rc < 0 && c == NULL && strstr(e.msg, bad[i].frag) && strstr(e.msg, "/tmp/hb_fleet_train_");
    printf("%s bad [train] %zu: %s\n", ok ? "ok  " : "FAIL", i, e.msg);
    CHECK(ok, "bad [train] %zu: rc %d, message '%s' lacks '%s' or the file", i, rc, e.msg,
          bad[i].frag);
    fleet_train_cfg_destroy(&c);
  }
  CHECK(case_section_kind("train") == CASE_SEC_FLEET, "[train] is a known section (fleet)");
}

static void check_bridge(void) {
  hb_error err = {0};
  const double t[8] = {0, 60, 120, 180, 240, 300, 960, 1020};
  double x[8] = {NAN, 1, NAN, NAN, 4, NAN, NAN, NAN};
  fleet_gap *g = NULL;
  int ng = 0;
  hb_int cap = 0;
  /* gaps: [0] edge (span 60), [2,3] interior (span 180), [5..7] edge to the end (span 780) */
  CHECK_OK(fleet_bridge(8, t, x, 180, FLEET_CH_SPEED, &g, &ng, &cap, &err), &err);
  CHECK(ng == 3, "three gaps, got %d", ng);
  CHECK_NEAR(x[0], 1, 0, "leading gap held");
  CHECK_NEAR(x[2], 2, 1e-12, "interior gap linear at 120 s");
  CHECK_NEAR(x[3], 3, 1e-12, "interior gap linear at 180 s");
  CHECK_NEAR(x[7], 4, 0, "trailing gap held");
  CHECK(ng == 3 && g[0].first == 0 && g[0].last == 0 && g[0].bridged && g[0].span_s == 60,
        "gap 1: sample 0, span 60 s, bridged");
  CHECK(ng == 3 && g[1].first == 2 && g[1].last == 3 && g[1].bridged && g[1].span_s == 180,
        "gap 2: samples 2..3, span 180 s = max_bridge_s, bridged");
  CHECK(ng == 3 && g[2].first == 5 && g[2].last == 7 && !g[2].bridged && g[2].span_s == 780 &&
            g[2].channel == FLEET_CH_SPEED,
        "gap 3: samples 5..7, span 780 s > 180 s, not bridged");
  double y[3] = {NAN, NAN, NAN};
  hb_error e = {0};
  int rc = fleet_bridge(3, t, y, 600, FLEET_CH_AMBIENT, &g, &ng, &cap, &e);
  CHECK(rc == HB_ERR_VALUE && strstr(e.msg, "ambient_c has no sample"), "empty channel: %s", e.msg);
  free(g);
}

static void check_train_spec(void) {
  hb_error err = {0};
  fleet_synth_car cars[8];
  int n = 0;
  CHECK_OK(fleet_synth_parse_train("M01:motor,T02:trailer:2, X_9:motor:8", cars, 8, &n, &err),
           &err);
  CHECK(n == 3 && !strcmp(cars[0].id, "M01") && cars[0].type == FLEET_MOTOR &&
            cars[0].wheelsets == 4 && !strcmp(cars[1].id, "T02") && cars[1].type == FLEET_TRAILER &&
            cars[1].wheelsets == 2 && cars[2].wheelsets == 8,
        "--train M01:motor,T02:trailer:2,X_9:motor:8");
  const char *bad[] = {"M01",
                       "M01:bus",
                       "M01:motor:0",
                       "M01:motor:9",
                       "M01:motor:2x",
                       ":motor",
                       "M01:motor,",
                       "M01:motor,M01:trailer",
                       "M0123456789abcdef:motor",
                       "M 01:motor",
                       "M01:motor:4:1"};
  for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
    hb_error e = {0};
    int rc = fleet_synth_parse_train(bad[i], cars, 8, &n, &e);
    CHECK(rc == HB_ERR_PARSE && strstr(e.msg, "--train"), "--train '%s': rc %d '%s'", bad[i], rc,
          e.msg);
    printf("%s --train '%s': %s\n", rc == HB_ERR_PARSE ? "ok  " : "FAIL", bad[i], e.msg);
  }
  hb_error e = {0};
  CHECK(fleet_synth_parse_train("A:motor,B:motor,C:motor", cars, 2, &n, &e) == HB_ERR_PARSE,
        "more cars than room: %s", e.msg);
}

/* fleet_sensor_lag against the first-order sensor's exact response: a ramp x = s t from y(0) =
 * x(0) gives y = s t - tau s (1 - exp(-t / tau)) at every sample (1e-12 K), uneven steps
 * included; a constant stays; a NaN is kept and the filter restarts after it. */
static void check_sensor_lag(void) {
  enum { N = 200 };
  double t[N], x[N], tau = 300, s = 0.01;
  for (int i = 0; i < N; i++) t[i] = 60.0 * i + (i % 3 == 1 ? 17 : 0), x[i] = 300 + s * t[i];
  fleet_sensor_lag(N, t, tau, x);
  double worst = 0;
  for (int i = 0; i < N; i++)
    worst = fmax(worst, fabs(x[i] - (300 + s * t[i] - tau * s * (1 - exp(-t[i] / tau)))));
  CHECK_NEAR(worst, 0, 1e-9, "sensor lag: ramp against the exact response (K)");
  CHECK_NEAR(300 + s * t[N - 1] - x[N - 1], tau * s, 1e-9, "sensor lag: ramp's steady lag tau s (K)");
  for (int i = 0; i < N; i++) x[i] = 290;
  x[50] = NAN, x[51] = 320;
  fleet_sensor_lag(N, t, tau, x);
  CHECK(x[10] == 290 && isnan(x[50]) && x[51] == 320 && x[52] < 320 && x[52] > 290,
        "sensor lag: constant kept, NaN kept, restart at the next sample (%g, %g, %g)", x[10],
        x[51], x[52]);
}

int main(void) {
  check_defaults();
  check_keys();
  check_bridge();
  check_train_spec();
  check_sensor_lag();
  return test_summary();
}
