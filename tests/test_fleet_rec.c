/* fleet/rec: train recordings. Sensor ids parse exactly (<car>:<wheelset 1..8>:<bearing 1|2>);
 * every malformed file fails naming file, physical line (comment and blank lines counted) and
 * column; car types from the first letter, the file's cars line or the caller's map (a
 * conflict is an error); SI inside (36 km/h = 10 m/s, 20 °C = 293.15 K, 1e-12); gaps (empty
 * cells) survive a write/read round trip at exactly the same places, values within 0.005,
 * meta and car types kept, a second write byte-identical; an empty sensor column and a
 * median step off sampling_s are warnings; the writer refuses what the reader would refuse
 * and leaves no file; a 30-day, 16-sensor, 1-minute file reads in under 1 s. */
#include <stdio.h>
#include <string.h>
#include <unistd.h>
#if defined(__has_include)
#if __has_include(<valgrind/valgrind.h>)
#include <valgrind/valgrind.h>
#endif
#endif
#ifndef RUNNING_ON_VALGRIND
#define RUNNING_ON_VALGRIND 0
#endif

#include "core/core.h"
#include "fleet/fleet.h"
#include "testutil.h"

static char *slurp(const char *path) {
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  fseek(f, 0, SEEK_END);
  long n = ftell(f);
  rewind(f);
  char *s = malloc((size_t)n + 1);
  s[fread(s, 1, (size_t)n, f)] = 0;
  fclose(f);
  return s;
}

static void check_sensor_ids(void) {
  fleet_sensor s = {0};
  int ok = fleet_parse_sensor_id("M01:8:2", &s) == HB_OK;
  CHECK(
      ok && !strcmp(s.car, "M01") && s.wheelset == 8 && s.bearing == 2 && !strcmp(s.id, "M01:8:2"),
      "M01:8:2 -> car %s wheelset %d bearing %d", s.car, s.wheelset, s.bearing);
  CHECK(fleet_parse_sensor_id("T_2-b:1:1", NULL) == HB_OK, "T_2-b:1:1 is an id");
  const char *bad[] = {"M01:0:1",
                       "M01:9:1",
                       "M01:08:1",
                       "M01:1:0",
                       "M01:1:3",
                       "M01:1:12",
                       ":1:1",
                       "M01:1",
                       "M01:1:1:1",
                       "M 01:1:1",
                       "M01-2-1",
                       "_M:1:1",
                       "M0123456789abcde:1:1",
                       "M01:1:",
                       ""};
  for (size_t i = 0; i < sizeof bad / sizeof *bad; i++)
    CHECK(fleet_parse_sensor_id(bad[i], &s) == HB_ERR_PARSE, "'%s' is not a sensor id", bad[i]);
  fleet_car_type t;
  CHECK(fleet_car_type_parse("trailer", &t) == HB_OK && t == FLEET_TRAILER, "trailer");
  CHECK(fleet_car_type_parse("Motor", &t) < 0, "types are lower case");
  CHECK(!strcmp(fleet_car_type_name(FLEET_MOTOR), "motor"), "name of FLEET_MOTOR");
}

/* text must fail with code (0: any error) and a message holding the path and each fragment. */
static void check_bad_opts(const char *text, const fleet_rec_opts *o, int code, const char *e1,
                           const char *e2) {
  char path[64];
  hb_error err = {0};
  fleet_rec *r = (fleet_rec *)&err; /* must be nulled */
  test_write_tmp(path, sizeof path, "fleet_rec", text);
  int rc = fleet_rec_read(path, o, &r, &err);
  int named = strstr(err.msg, path) && strstr(err.msg, e1) && (!e2 || strstr(err.msg, e2));
  int pass = rc < 0 && (!code || rc == code) && named && !r;
  printf("%s bad recording (rc %d) -> \"%s\"\n", pass ? "ok  " : "FAIL", rc, err.msg);
  CHECK(pass, "expected code %d and an error containing '%s' and '%s'", code, e1, e2 ? e2 : "");
  remove(path);
}

static void check_bad(const char *text, int code, const char *e1, const char *e2) {
  check_bad_opts(text, NULL, code, e1, e2);
}

#define H "time_s,speed_kmh,ambient_c,M01:1:1,T02:1:1\n"

static void check_malformed(void) {
  const int P = HB_ERR_PARSE, V = HB_ERR_VALUE;
  /* sensor ids */
  check_bad("time_s,speed_kmh,ambient_c,X1:2:3\n0,0,10,20\n", P, ":1: column 4 'X1:2:3'",
            "bearing");
  check_bad("# train: x\ntime_s,speed_kmh,ambient_c,M01:0:1\n0,0,10,20\n", P,
            ":2: column 4 'M01:0:1'", "wheelset");
  check_bad("time_s,speed_kmh,ambient_c,M01:1:1,M01:2:3\n0,0,10,20,20\n", P,
            ":1: column 5 'M01:2:3'", "bearing");
  check_bad("time_s,speed_kmh,ambient_c,M01-2-1\n0,0,10,20\n", P, ":1: column 4 'M01-2-1'", NULL);
  check_bad("time_s,speed_kmh,ambient_c,M01:1:1,T02:1:1,M01:1:1\n0,0,10,20,20,20\n", P,
            ":1: column 6 (M01:1:1)", "column 4");
  /* header */
  check_bad("time,speed_kmh,ambient_c,M01:1:1\n0,0,10,20\n", P, ":1: column 1 is 'time'", "time_s");
  check_bad("time_s,ambient_c,speed_kmh,M01:1:1\n0,0,10,20\n", P, ":1: column 2", "speed_kmh");
  check_bad("time_s,speed_kmh,ambient_c\n0,0,10\n", P, ":1:", "no sensor columns");
  check_bad("# train: x\n", P, "no header", NULL);
  check_bad("\n# train: x\n\n" H, P, ":4:", "no samples");
  /* cells */
  check_bad(H "0,0,10,20,20\n60,abc,10,20,20\n", P, ":3: column 2 (speed_kmh)", "'abc'");
  check_bad(H "0,0,10,20,20\n\n60,50,10,20,2O.5\n", P, ":4: column 5 (T02:1:1)", "2O.5");
  check_bad(H "0,0,10,20,20\n60,50,10,nan,20\n", P, ":3: column 4 (M01:1:1)", "number");
  check_bad(H "0,0,10,20,20\n60,50,10,20,20\n60,50,10,20,20\n", P, ":4: column 1 (time_s)",
            "line 3");
  check_bad(H "0,0,10,20,20\n60,50,10,20,20\n30,50,10,20,20\n", P, ":4: column 1 (time_s)",
            "before");
  check_bad(H "0,0,10,20,20\n60,50,10,300,20\n", V, ":3: column 4 (M01:1:1)", "300");
  check_bad(H "0,0,10,20,20\n60,50,10,20,250.01\n", V, ":3: column 5 (T02:1:1)", "250");
  check_bad(H "0,0,-70,20,20\n", V, ":2: column 3 (ambient_c)", "-70");
  check_bad(H "0,0,10,20,-70\n", V, ":2: column 5 (T02:1:1)", "-70");
  check_bad(H "0,-1,10,20,20\n", V, ":2: column 2 (speed_kmh)", "-1 km/h");
  check_bad(H "0,600,10,20,20\n", V, ":2: column 2 (speed_kmh)", "600 km/h");
  check_bad(H "0,0,10,20,20\n60,0,10,20,20\n3661,0,10,20,20\n", V, ":4: column 1 (time_s)",
            "gap of 3601 s after line 3");
  fleet_rec_opts o = fleet_rec_opts_default();
  o.max_gap_s = 100;
  check_bad_opts(H "0,0,10,20,20\n60,0,10,20,20\n180,0,10,20,20\n", &o, V,
                 ":4:", "max_gap_s = 100");
  check_bad(H "0,0,10,20,20\n60,0,10,20\n", P, ":3: 4 columns", "has 5");
  check_bad(H "0,0,10,20,20\n60,0,10,20,20,20\n", P, ":3: 6 columns", "has 5");
  check_bad(H "0,0,10,20,20\n,0,10,20,20\n", P, ":3: column 1 (time_s)", "empty");
  check_bad(H "0,0,10,20,\"20\n", P, ":2:", "unterminated quote");
  /* car types */
  check_bad("time_s,speed_kmh,ambient_c,M01:1:1,A03:1:1\n0,0,10,20,20\n", V,
            ":1: column 5 (A03:1:1)", "car A03 has no type");
  check_bad("# cars: M01=motor,T02=bogie\n" H "0,0,10,20,20\n", V, ":1: cars: car T02", "'bogie'");
  check_bad("# cars: M01=motor,T02\n" H "0,0,10,20,20\n", P, ":1: cars", "'T02'");
  check_bad("# cars: M01=motor,M01=trailer\n" H "0,0,10,20,20\n", P, ":1: cars", "named twice");
  /* preamble */
  check_bad("# train: x\n# a note without colon\n" H "0,0,10,20,20\n", P, ":2:", "no ':'");
  check_bad("# train: x\n# sampling_s: -60\n" H "0,0,10,20,20\n", V, ":2:", "sampling_s");
  check_bad("# train: x\n# sampling_s: often\n" H "0,0,10,20,20\n", V, ":2:", "sampling_s");
  check_bad("# train: x\n# train: y\n" H "0,0,10,20,20\n", P, ":2:", "twice");
  check_bad("# train car: x\n" H "0,0,10,20,20\n", P, ":1:", "key");
  check_bad("# train: x\r\n" H "0,0,10,20,20\r\n60,0,x,20,20\r\n", P, ":4: column 3", NULL);
}

static void check_car_types(void) {
  char path[64];
  hb_error err = {0};
  fleet_rec *r = NULL;
  const char *ids[] = {"A03", "M01"};
  const fleet_car_type types[] = {FLEET_TRAILER, FLEET_TRAILER};
  fleet_rec_opts o = fleet_rec_opts_default();
  o.n_car_types = 2, o.car_ids = ids, o.car_types = types;
  test_write_tmp(
      path, sizeof path, "fleet_rec",
      "time_s,speed_kmh,ambient_c,A03:1:1,M01:1:1,A03:1:2,T02:4:2\n0,0,10,20,20,20,20\n");
  CHECK_OK(fleet_rec_read(path, &o, &r, &err), &err);
  fleet_car_type t = FLEET_MOTOR;
  CHECK(fleet_rec_num_cars(r) == 3, "3 cars, got %d", fleet_rec_num_cars(r));
  CHECK(!strcmp(fleet_rec_car(r, 0, &t), "A03") && t == FLEET_TRAILER, "A03 a trailer (map)");
  CHECK(!strcmp(fleet_rec_car(r, 1, &t), "M01") && t == FLEET_TRAILER,
        "M01 a trailer (the map before the first letter)");
  CHECK(!strcmp(fleet_rec_car(r, 2, &t), "T02") && t == FLEET_TRAILER, "T02 a trailer");
  CHECK(fleet_rec_sensor(r, 2)->type == FLEET_TRAILER && fleet_rec_sensor(r, 2)->bearing == 2,
        "sensor A03:1:2");
  CHECK(fleet_rec_find_sensor(r, "T02:4:2") == 3 && fleet_rec_find_sensor(r, "T02:4:1") == -1,
        "find_sensor");
  fleet_rec_destroy(&r);
  fleet_rec_destroy(&r); /* NULL: nothing */
  CHECK(r == NULL, "destroy nulls");
  remove(path);
  /* the file's cars line against the map */
  const fleet_car_type motor[] = {FLEET_MOTOR, FLEET_MOTOR};
  o.car_types = motor;
  check_bad_opts("# cars: A03=trailer\ntime_s,speed_kmh,ambient_c,A03:1:1\n0,0,10,20\n", &o,
                 HB_ERR_VALUE, ":1: car A03 is a trailer car here but a motor car", "[train]");
  fleet_car_type wrong[] = {(fleet_car_type)7, FLEET_MOTOR};
  o.car_types = wrong;
  check_bad_opts("time_s,speed_kmh,ambient_c,A03:1:1\n0,0,10,20\n", &o, HB_ERR_VALUE, "car type 1",
                 NULL);
}

/* Same NaN places and values within tol (file units) in two recordings. */
static void compare(const fleet_rec *a, const fleet_rec *b, double tol, const char *what) {
  long n = fleet_rec_num_samples(a), nan_diff = 0, val_diff = 0, nans = 0;
  int ns = fleet_rec_num_sensors(a);
  CHECK(n == fleet_rec_num_samples(b) && ns == fleet_rec_num_sensors(b), "%s: sizes", what);
  if (n != fleet_rec_num_samples(b) || ns != fleet_rec_num_sensors(b)) return;
  double worst = 0;
  for (int j = -3; j < ns; j++) {
    const double *x = j == -3   ? fleet_rec_time_s(a)
                      : j == -2 ? fleet_rec_speed_m_s(a)
                      : j == -1 ? fleet_rec_ambient_k(a)
                                : fleet_rec_temp_k(a, j);
    const double *y = j == -3   ? fleet_rec_time_s(b)
                      : j == -2 ? fleet_rec_speed_m_s(b)
                      : j == -1 ? fleet_rec_ambient_k(b)
                                : fleet_rec_temp_k(b, j);
    double scale = j == -2 ? 3.6 : 1; /* m/s -> km/h */
    if (j >= 0)
      CHECK(!strcmp(fleet_rec_sensor(a, j)->id, fleet_rec_sensor(b, j)->id) &&
                fleet_rec_sensor(a, j)->type == fleet_rec_sensor(b, j)->type,
            "%s: sensor %d id and type", what, j);
    for (long i = 0; i < n; i++) {
      nans += isnan(x[i]) != 0;
      if (isnan(x[i]) != isnan(y[i]))
        nan_diff++;
      else if (!isnan(x[i]) && fabs(x[i] - y[i]) * scale > worst)
        worst = fabs(x[i] - y[i]) * scale;
    }
  }
  if (worst > tol) val_diff = 1;
  printf("%s %s: %ld NaN, %ld NaN places differ, largest difference %.3g (tol %g)\n",
         nan_diff || val_diff ? "FAIL" : "ok  ", what, nans, nan_diff, worst, tol);
  CHECK(!nan_diff && !val_diff, "%s", what);
}

static void check_round_trip(void) {
  char in[64], out[64], out2[64];
  hb_error err = {0};
  fleet_rec *a = NULL, *b = NULL;
  test_write_tmp(in, sizeof in, "fleet_rec",
                 "# train: ICE-x 12\n"
                 "# sampling_s: 60\n"
                 "# sensor_location: axle box top: outer\n"
                 "# cars: M01=motor,X05=motor, T02 = trailer\n"
                 "\n"
                 "time_s,speed_kmh,ambient_c,M01:1:1,M01:1:2,T02:3:1,X05:8:2\n"
                 "0,0,12.5,15.2,15.1,,14.0\n"
                 "60,36,,15.9,,14.8,14.1\n"
                 "120,123.456,12.75,16.004,16.5,,\n"
                 "180.5,,12.8,,17.25,15.333,14.3\n"
                 "240,299.99,13,17.5,17.6,15.9,-12.346\n");
  CHECK_OK(fleet_rec_read(in, NULL, &a, &err), &err);
  CHECK(fleet_rec_num_samples(a) == 5 && fleet_rec_num_sensors(a) == 4, "5 samples, 4 sensors");
  /* SI inside */
  CHECK_NEAR(fleet_rec_speed_m_s(a)[1], 10.0, 1e-12, "36 km/h in m/s");
  CHECK_NEAR(fleet_rec_speed_m_s(a)[2], 123.456 / 3.6, 1e-12, "123.456 km/h in m/s");
  CHECK_NEAR(fleet_rec_ambient_k(a)[0], 12.5 + HB_KELVIN_OFFSET, 1e-12, "12.5 °C in K");
  CHECK_NEAR(fleet_rec_temp_k(a, 3)[4], -12.346 + 273.15, 1e-12, "-12.346 °C in K");
  CHECK_NEAR(fleet_rec_time_s(a)[3], 180.5, 0, "time 180.5 s");
  CHECK(isnan(fleet_rec_ambient_k(a)[1]) && isnan(fleet_rec_speed_m_s(a)[3]) &&
            isnan(fleet_rec_temp_k(a, 2)[0]) && isnan(fleet_rec_temp_k(a, 3)[2]),
        "empty cells are NaN");
  CHECK(fleet_rec_num_missing(a, 0) == 1 && fleet_rec_num_missing(a, 2) == 2, "missing counts");
  CHECK(fleet_rec_num_warnings(a) == 0 && fleet_rec_num_empty_sensors(a) == 0, "no warnings");
  const char *loc = fleet_rec_meta(a, "sensor_location");
  CHECK(loc && !strcmp(loc, "axle box top: outer"), "meta with a ':' in its value: '%s'",
        loc ? loc : "(null)");
  CHECK(!fleet_rec_meta(a, "cars") && !fleet_rec_meta(a, "nothing"), "cars is not meta");
  fleet_car_type t;
  CHECK(!strcmp(fleet_rec_car(a, 2, &t), "X05") && t == FLEET_MOTOR, "X05 motor from the file");

  test_write_tmp(out, sizeof out, "fleet_rec", "");
  CHECK_OK(fleet_rec_write(out, a, &err), &err);
  CHECK_OK(fleet_rec_read(out, NULL, &b, &err), &err);
  compare(a, b, 0.005, "round trip");
  for (int i = 0; i < fleet_rec_num_meta(a); i++) {
    const char *va, *vb = NULL;
    const char *k = fleet_rec_meta_key(a, i, &va);
    vb = fleet_rec_meta(b, k);
    CHECK(vb && !strcmp(va, vb), "meta %s kept: '%s' -> '%s'", k, va, vb ? vb : "(null)");
  }
  CHECK(fleet_rec_num_meta(b) == 3, "3 meta keys, got %d", fleet_rec_num_meta(b));
  for (int k = 0; k < fleet_rec_num_cars(a); k++) {
    fleet_car_type ta, tb;
    const char *ca = fleet_rec_car(a, k, &ta), *cb = fleet_rec_car(b, k, &tb);
    CHECK(!strcmp(ca, cb) && ta == tb, "car %s type kept", ca);
  }
  char *text = slurp(out);
  CHECK(text && !strncmp(text, "# train: ICE-x 12\n# sampling_s: 60\n", 35) &&
            strstr(text,
                   "# cars: M01=motor,T02=trailer,X05=motor\n"
                   "time_s,speed_kmh,ambient_c,M01:1:1,M01:1:2,T02:3:1,X05:8:2\n"
                   "0,0.00,12.50,15.20,15.10,,14.00\n"
                   "60,36.00,,15.90,,14.80,14.10\n") &&
            strstr(text, "\n180.500,,12.80,,17.25,15.33,14.30\n"),
        "written text:\n%s", text ? text : "(none)");
  test_write_tmp(out2, sizeof out2, "fleet_rec", "");
  CHECK_OK(fleet_rec_write(out2, b, &err), &err);
  char *text2 = slurp(out2);
  CHECK(text && text2 && !strcmp(text, text2), "a second write is byte-identical");
  free(text), free(text2);
  fleet_rec_destroy(&a), fleet_rec_destroy(&b);
  remove(in), remove(out), remove(out2);
}

static void check_warnings(void) {
  char path[64];
  hb_error err = {0};
  fleet_rec *r = NULL;
  char *log = NULL;
  size_t nlog = 0;
  FILE *f = open_memstream(&log, &nlog);
  fleet_rec_opts o = fleet_rec_opts_default();
  o.log = f;
  test_write_tmp(path, sizeof path, "fleet_rec",
                 "# sampling_s: 30\n" H "0,0,10,20,\n60,0,10,20,\n120,0,10,,\n180,0,10,20,\n");
  CHECK_OK(fleet_rec_read(path, &o, &r, &err), &err);
  fclose(f);
  printf("log:\n%s", log);
  CHECK(fleet_rec_num_empty_sensors(r) == 1 && fleet_rec_num_missing(r, 1) == 4,
        "one empty sensor column");
  CHECK(fleet_rec_num_sensors(r) == 2 && fleet_rec_find_sensor(r, "T02:1:1") == 1,
        "the empty column is kept");
  CHECK(fleet_rec_num_warnings(r) == 2, "2 warnings, got %d", fleet_rec_num_warnings(r));
  CHECK(log && strstr(log, "column 5 (T02:1:1) has no sample") &&
            strstr(log, "median time step 60 s differs from sampling_s = 30 s (line 1)"),
        "warnings name the column and the sampling");
  fleet_rec_destroy(&r);
  free(log);
  o.log = NULL; /* counted, not printed; 60.5 s is within 1 % of 60 s */
  remove(path);
  test_write_tmp(path, sizeof path, "fleet_rec",
                 "# sampling_s: 60\n" H "0,0,10,20,1\n60.5,0,10,20,1\n");
  CHECK_OK(fleet_rec_read(path, &o, &r, &err), &err);
  CHECK(fleet_rec_num_warnings(r) == 0, "no warning within 1 %%");
  fleet_rec_destroy(&r);
  remove(path);
  /* max_gap_s = 0: no limit */
  o.max_gap_s = 0;
  test_write_tmp(path, sizeof path, "fleet_rec", H "0,0,10,20,1\n1e6,0,10,20,1\n");
  CHECK_OK(fleet_rec_read(path, &o, &r, &err), &err);
  CHECK(fleet_rec_num_samples(r) == 2, "a day-long gap read with max_gap_s = 0");
  fleet_rec_destroy(&r);
  remove(path);
}

static void check_create_write(void) {
  hb_error err = {0};
  fleet_rec *r = NULL, *b = NULL;
  fleet_sensor s[3] = {{.id = "M01:1:1", .type = FLEET_MOTOR},
                       {.id = "B7:2:2", .type = FLEET_TRAILER},
                       {.id = "M01:1:2", .type = FLEET_MOTOR}};
  CHECK_OK(fleet_rec_create(4, 3, s, &r, &err), &err);
  CHECK(isnan(fleet_rec_time_s(r)[3]) && isnan(fleet_rec_temp_k(r, 2)[0]), "created all NaN");
  CHECK(fleet_rec_sensor(r, 1)->wheelset == 2 && !strcmp(fleet_rec_sensor(r, 1)->car, "B7"),
        "car and wheelset from the id");
  double *t = fleet_rec_time_s_rw(r), *v = fleet_rec_speed_m_s_rw(r);
  for (int i = 0; i < 4; i++) {
    t[i] = 60.0 * i, v[i] = 10.0 * i;
    fleet_rec_ambient_k_rw(r)[i] = 283.15;
    fleet_rec_temp_k_rw(r, 0)[i] = 300 + i;
    fleet_rec_temp_k_rw(r, 1)[i] = i == 2 ? NAN : 290;
  }
  CHECK_OK(fleet_rec_set_meta(r, "train", "  synthetic 1 ", &err), &err);
  CHECK_OK(fleet_rec_set_meta(r, "train", "synthetic 2", &err), &err);
  CHECK(!strcmp(fleet_rec_meta(r, "train"), "synthetic 2") && fleet_rec_num_meta(r) == 1,
        "set_meta replaces");
  CHECK(fleet_rec_set_meta(r, "cars", "M01=motor", &err) == HB_ERR_VALUE, "cars is not meta");
  CHECK(fleet_rec_set_meta(r, "bad key", "x", &err) == HB_ERR_VALUE, "bad key: %s", err.msg);
  CHECK(fleet_rec_set_meta(r, "note", "a\nb", &err) == HB_ERR_VALUE, "line break in a value");
  CHECK(fleet_rec_set_meta(r, "sampling_s", "0", &err) == HB_ERR_VALUE, "sampling_s 0");
  char path[64];
  snprintf(path, sizeof path, "/tmp/hb_fleet_rec_w_%d.csv", (int)getpid());
  CHECK_OK(fleet_rec_write(path, r, &err), &err);
  fleet_rec_opts o = fleet_rec_opts_default();
  CHECK_OK(fleet_rec_read(path, &o, &b, &err), &err);
  compare(r, b, 0.005, "created, written, read");
  fleet_car_type ty;
  CHECK(!strcmp(fleet_rec_car(b, 1, &ty), "B7") && ty == FLEET_TRAILER,
        "B7 a trailer through the cars line");
  fleet_rec_destroy(&b);
  remove(path);
  /* the writer refuses what the reader would refuse, and leaves no file */
  fleet_rec_temp_k_rw(r, 0)[3] = 600;
  int rc = fleet_rec_write(path, r, &err);
  printf("%s writer -> \"%s\"\n", rc == HB_ERR_VALUE ? "ok  " : "FAIL", err.msg);
  CHECK(rc == HB_ERR_VALUE && strstr(err.msg, "sample 4, M01:1:1") && access(path, F_OK) != 0,
        "a temperature out of range is not written");
  fleet_rec_temp_k_rw(r, 0)[3] = 300;
  t[2] = NAN;
  rc = fleet_rec_write(path, r, &err);
  CHECK(rc == HB_ERR_VALUE && strstr(err.msg, "sample 3: time_s") && access(path, F_OK) != 0,
        "a missing time is not written: %s", err.msg);
  t[2] = 60.0001; /* written as 60.000, no later than the 60 before */
  rc = fleet_rec_write(path, r, &err);
  CHECK(rc == HB_ERR_VALUE && strstr(err.msg, "sample 3: time_s 60.000") && access(path, F_OK) != 0,
        "times not increasing as written: %s", err.msg);
  fleet_rec_destroy(&r);
  /* create's checks */
  s[1].type = FLEET_TRAILER, snprintf(s[2].id, sizeof s[2].id, "M01:1:1");
  CHECK(fleet_rec_create(4, 3, s, &r, &err) == HB_ERR_VALUE && !r && strstr(err.msg, "both"),
        "duplicate sensor: %s", err.msg);
  snprintf(s[2].id, sizeof s[2].id, "M01:1:2"), s[2].type = FLEET_TRAILER;
  CHECK(fleet_rec_create(4, 3, s, &r, &err) == HB_ERR_VALUE && !r && strstr(err.msg, "M01"),
        "one car, two types: %s", err.msg);
  snprintf(s[2].id, sizeof s[2].id, "M01:9:2");
  CHECK(fleet_rec_create(4, 3, s, &r, &err) == HB_ERR_VALUE && !r && strstr(err.msg, "wheelset"),
        "bad id: %s", err.msg);
  CHECK(fleet_rec_create(0, 3, s, &r, &err) == HB_ERR_VALUE && !r, "no samples");
}

/* A 30-day, 16-sensor, 1-minute recording (43200 rows x 19 columns) read in under 1 s. */
static void check_performance(void) {
  enum { N = 43200, NS = 16 };
  char path[64];
  test_write_tmp(path, sizeof path, "fleet_rec", "");
  FILE *f = fopen(path, "w");
  fprintf(f, "# train: perf\n# sampling_s: 60\ntime_s,speed_kmh,ambient_c");
  for (int j = 0; j < NS; j++)
    fprintf(f, ",%c%02d:%d:%d", j < 8 ? 'M' : 'T', 1 + j / 8, 1 + (j % 8) / 2, 1 + j % 2);
  fputc('\n', f);
  long empty = 0;
  for (long i = 0; i < N; i++) {
    double v = 150 + 140 * sin(i * 1e-3), a = 10 + 8 * sin(i * 4.4e-3);
    fprintf(f, "%ld,%.2f,%.2f", 60 * i, v, a);
    for (int j = 0; j < NS; j++) {
      if ((i * 7 + j * 13) % 997 == 0) {
        fputc(',', f), empty++;
        continue;
      }
      fprintf(f, ",%.2f", a + 20 + 0.1 * v + j);
    }
    fputc('\n', f);
  }
  fclose(f);
  hb_error err = {0};
  fleet_rec *r = NULL;
  double t0 = hb_time_s();
  CHECK_OK(fleet_rec_read(path, NULL, &r, &err), &err);
  double dt = hb_time_s() - t0;
  long missing = 0;
  for (int j = 0; j < NS; j++) missing += fleet_rec_num_missing(r, j);
  CHECK(fleet_rec_num_samples(r) == N && fleet_rec_num_sensors(r) == NS && missing == empty,
        "%ld samples, %ld missing (%ld written empty)", fleet_rec_num_samples(r), missing, empty);
  CHECK(fleet_rec_num_warnings(r) == 0, "no warnings");
  printf("%s read %d rows x %d columns in %.3f s (limit 1 s%s)\n",
         dt < 1 || RUNNING_ON_VALGRIND ? "ok  " : "FAIL", N, NS + 3, dt,
         RUNNING_ON_VALGRIND ? ", not checked under valgrind" : "");
  CHECK(dt < 1 || RUNNING_ON_VALGRIND, "read in %.3f s", dt);
  char out[64];
  test_write_tmp(out, sizeof out, "fleet_rec", "");
  t0 = hb_time_s();
  CHECK_OK(fleet_rec_write(out, r, &err), &err);
  printf("     wrote it in %.3f s\n", hb_time_s() - t0);
  fleet_rec_destroy(&r);
  remove(path), remove(out);
}

int main(void) {
  check_sensor_ids();
  check_malformed();
  check_car_types();
  check_round_trip();
  check_warnings();
  check_create_write();
  check_performance();
  return test_summary();
}
