/* hotbox synth end to end, on the coarse mesh of cases/default.ini: a one-day recording of a
 * two-car train (M01 motor, T01 trailer, one wheelset each: 4 sensors) over a short service
 * day (up to three trips at 300 km/h in the morning, then standing until midnight) reads back
 * with fleet_rec_read; it has the 4 sensor columns, 1440 one-minute samples, the header's meta
 * and truth lines (parsed: every sensor once, friction factors within 5 sd, offsets within the
 * clip, calibration nominal 1/1); every temperature is a multiple of 0.1 K; the missing
 * fraction lies in its band (isolated dropouts 0.5 % plus runs, about 1.1 % in all: band 0.3
 * to 2.5 %; isolated ones alone 0.3 to 0.75 %). Physics: cruising at >= 240 km/h after 15 min
 * above 200 km/h, every sensor is well above ambient (> 30 K; the uncalibrated model gives
 * about 70-100 K); after at least 11 h standing (21:00 to midnight) every sensor is within 5 K
 * of ambient (the box cools with a time constant of a few hours). The same seed with the
 * trailer alone gives the same service, ambient, truth and trailer samples (draws per seed and
 * sensor id). Then the train on the recording: the trailer sensor simulated with its own
 * friction factor plus its offset reproduces its recorded series to the noise (mean within
 * 0.05 K, sd 0.25 to 0.35 K: N(0, 0.3) noise and 0.1 K rounding give 0.30 K); the motor car
 * with the same bearing runs warmer while cruising (expected sign +: its box carries 63.6 kN
 * against the trailer's 51.5 kN, and the SKF moment rises with the load, G_rr ~ F^0.31 and
 * G_sl ~ F: more friction heat at the same speed); a 5-min speed gap is bridged and a 2-h
 * ambient gap at the end is reported and makes its samples NaN. The sensors run on the sensor
 * model, which agrees with the ROM itself off the nominal calibration within 0.1 K (2 x [train]
 * rom_tol_k; the ROM run here directly), and the perturbations (fleet_perturb) equal their
 * equivalents and add heat linearly; effects planted with --effect change their sensors and
 * no other. The ROM is stored in
 * $HOTBOX_BUILD/fleet-test-cache and reused by later runs (first run about 3 min: the ROM's
 * build; then about 40 s). */
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "case/case.h"
#include "core/core.h"
#include "fleet/fleet.h"
#include "testutil.h"

#define NSET 4
#define KMH (1 / 3.6)

static char cache_set[4300];
static const char *SETS[NSET] = {"case.mesh_level=coarse", "run.distance_m=30", "run.run_in_m=10",
                                 cache_set};
static const char *CASE = "../cases/default.ini";

/* 06:00 depot, three trips at 300 km/h (run-up 7 min, cruise 30, braking 5; 5-min stops), then
 * standing (the synth stands after a day's last trip anyway): a day's service ends by 10:00. */
static const char *PROFILE =
    "time_s,speed_kmh,ambient_c\n"
    "0,0,15\n1800,0,15\n2220,300,15\n4020,300,15\n4320,0,15\n"
    "4620,0,15\n5040,300,15\n6840,300,15\n7140,0,15\n"
    "7440,0,15\n7860,300,15\n9660,300,15\n9960,0,15\n14400,0,15\n";

static int sensor_index(const fleet_rec *r, fleet_car_type type) {
  for (int j = 0; j < fleet_rec_num_sensors(r); j++)
    if (fleet_rec_sensor(r, j)->type == type) return j;
  return -1;
}

/* "id=value,id=value" -> values in sensor order; the number of entries parsed (-1: malformed). */
static int parse_truth(const fleet_rec *r, const char *v, double *out) {
  int ns = fleet_rec_num_sensors(r), n = 0;
  for (int j = 0; j < ns; j++) out[j] = NAN;
  for (const char *p = v; p && *p;) {
    char id[64];
    double x;
    int used = 0;
    if (sscanf(p, "%63[^=]=%lf%n", id, &x, &used) != 2) return -1;
    int j = fleet_rec_find_sensor(r, id);
    if (j < 0 || !isnan(out[j])) return -1;
    out[j] = x;
    n++;
    p += used;
    if (*p == ',')
      p++;
    else if (*p)
      return -1;
  }
  return n;
}

static void check_meta(const fleet_rec *r, double *fm, double *off) {
  const char *keys[] = {"train",          "sampling_s",       "sensor_location",
                        "synth_seed",     "synth_days",       "truth_friction_mult",
                        "truth_offset_k", "truth_calibration"};
  for (size_t k = 0; k < sizeof keys / sizeof *keys; k++)
    CHECK(fleet_rec_meta(r, keys[k]) != NULL, "meta %s present", keys[k]);
  const char *loc = fleet_rec_meta(r, "sensor_location");
  CHECK(loc && !strcmp(loc, "axle box top (mean of r3, r13)"), "sensor_location '%s'", loc);
  CHECK(!strcmp(fleet_rec_meta(r, "sampling_s"), "60"), "sampling_s 60");
  CHECK(!strcmp(fleet_rec_meta(r, "synth_seed"), "7") &&
            !strcmp(fleet_rec_meta(r, "synth_days"), "1"),
        "synth_seed 7, synth_days 1");
  int ns = fleet_rec_num_sensors(r);
  int nf = parse_truth(r, fleet_rec_meta(r, "truth_friction_mult"), fm);
  int no = parse_truth(r, fleet_rec_meta(r, "truth_offset_k"), off);
  CHECK(nf == ns && no == ns, "truth lines parse: %d and %d of %d sensors", nf, no, ns);
  for (int j = 0; j < ns; j++) {
    CHECK(fabs(fm[j] - 1) <= 5 * 0.03, "%s friction x%.4f within 5 sd", fleet_rec_sensor(r, j)->id,
          fm[j]);
    CHECK(fabs(off[j]) <= 1, "%s offset %+.3f K within the 1 K clip", fleet_rec_sensor(r, j)->id,
          off[j]);
    printf("ok   truth %s: friction x%.4f, offset %+.3f K\n", fleet_rec_sensor(r, j)->id, fm[j],
           off[j]);
  }
  const char *cal = fleet_rec_meta(r, "truth_calibration");
  CHECK(cal && !strcmp(cal, "motor=1.0000/1.0000,trailer=1.0000/1.0000"), "truth_calibration '%s'",
        cal);
}

static void check_samples(const fleet_rec *r) {
  long n = fleet_rec_num_samples(r);
  int ns = fleet_rec_num_sensors(r);
  long missing = 0, isolated = 0, offgrid = 0;
  for (int j = 0; j < ns; j++) {
    const double *x = fleet_rec_temp_k(r, j);
    for (long i = 0; i < n; i++) {
      if (isnan(x[i])) {
        missing++;
        isolated += (i == 0 || !isnan(x[i - 1])) && (i + 1 == n || !isnan(x[i + 1]));
        continue;
      }
      double c10 = (x[i] - HB_KELVIN_OFFSET) * 10;
      offgrid += fabs(c10 - rint(c10)) > 1e-6;
    }
  }
  double tot = (double)n * ns, fm = missing / tot, fi = isolated / tot;
  printf("%s missing %.3f %% (band 0.3..2.5 %%), isolated %.3f %% (band 0.3..0.75 %%)\n",
         fm >= 0.003 && fm <= 0.025 && fi >= 0.003 && fi <= 0.0075 ? "ok  " : "FAIL", 100 * fm,
         100 * fi);
  CHECK(fm >= 0.003 && fm <= 0.025, "missing fraction %.4f", fm);
  CHECK(fi >= 0.003 && fi <= 0.0075, "isolated missing fraction %.4f", fi);
  CHECK(offgrid == 0, "%ld temperatures off the 0.1 K grid", offgrid);
  printf("%s every temperature a multiple of 0.1 K\n", offgrid ? "FAIL" : "ok  ");
}

/* Samples cruising (>= 240 km/h, above 200 km/h for the 15 min before) into mask. */
static long cruise_mask(const double *v, long n, unsigned char *mask) {
  long k = 0, since = 0;
  for (long i = 0; i < n; i++) {
    since = v[i] >= 200 * KMH ? since + 1 : 0;
    mask[i] = v[i] >= 240 * KMH && since > 15;
    k += mask[i];
  }
  return k;
}

static void check_physics(const fleet_rec *r, const unsigned char *cruise, long ncruise) {
  long n = fleet_rec_num_samples(r);
  const double *t = fleet_rec_time_s(r), *v = fleet_rec_speed_m_s(r), *ta = fleet_rec_ambient_k(r);
  long last_moving = -1;
  for (long i = 0; i < n; i++)
    if (v[i] > 0) last_moving = i;
  CHECK(ncruise >= 10, "%ld cruising samples (at least 10)", ncruise);
  long night0 = (long)(21 * 3600 / 60);
  CHECK(last_moving >= 0 && night0 - last_moving >= 660,
        "standing %ld min before 21:00 (want "
        ">= 11 h)",
        night0 - last_moving);
  printf("ok   %ld cruising samples; standing from %.2f h\n", ncruise, (last_moving + 1) / 60.0);
  for (int j = 0; j < fleet_rec_num_sensors(r); j++) {
    const double *x = fleet_rec_temp_k(r, j);
    double min_rise = INFINITY, max_night = 0;
    for (long i = 0; i < n; i++) {
      if (isnan(x[i])) continue;
      if (cruise[i]) min_rise = fmin(min_rise, x[i] - ta[i]);
      if (t[i] >= 21 * 3600 && i > last_moving) max_night = fmax(max_night, fabs(x[i] - ta[i]));
    }
    const char *id = fleet_rec_sensor(r, j)->id;
    printf(
        "%s %s: cruising >= %.1f K above ambient (want > 30 K); 21:00-24:00 within %.2f K "
        "of ambient (want <= 5 K)\n",
        min_rise > 30 && max_night <= 5 ? "ok  " : "FAIL", id, min_rise, max_night);
    CHECK(min_rise > 30, "%s cruising rise %.1f K", id, min_rise);
    CHECK(max_night <= 5, "%s night excess %.2f K", id, max_night);
  }
}

/* The perturbations (fleet_perturb) against their equivalents: a constant friction series of
 * 1.05 is the bearing factor 1.05, a film factor of 1.2 is the type calibrated at 1.2 times its
 * installation factor (both the same simulation: 1e-9 K); heat into the axle (50 and 100 W
 * from the start) warms the sensor, twice the heat by more but by less than twice (ratio 1.5
 * to 2.02): the model is linear in its inputs but the friction falls as the lubricant warms
 * (the SKF moment's viscosity terms): a negative feedback; 50 W at the seals warms it too. */
static void check_perturb(fleet_train *t, int j, long n, double *a, double *b) {
  hb_error err = {0};
  double *fm = hb_calloc((size_t)n, sizeof *fm, &err), *q = hb_calloc((size_t)n, sizeof *q, &err);
  double *d1 = hb_calloc((size_t)n, sizeof *d1, &err);
  CHECK_OK(fm && q && d1 ? HB_OK : HB_ERR_MEM, &err);
  for (long i = 0; i < n; i++) fm[i] = 1.05;
  fleet_perturb p = {.friction_mult_t = fm};
  CHECK_OK(fleet_train_simulate_perturbed(t, j, NULL, &p, a, &err), &err);
  CHECK_OK(fleet_train_simulate(t, j, &(fleet_bearing_params){1.05, 0}, b, &err), &err);
  double g = 0;
  for (long i = 0; i < n; i++)
    if (!isnan(a[i])) g = fmax(g, fabs(a[i] - b[i]));
  CHECK_NEAR(g, 0, 1e-9, "friction series 1.05 = bearing factor 1.05: max |dT| (K)");
  fleet_car_type ty = fleet_rec_sensor(fleet_train_rec(t), j)->type;
  double inst, fs;
  CHECK_OK(fleet_train_get_type_calibration(t, ty, &inst, &fs), &err);
  p = (fleet_perturb){.film_factor = 1.2};
  CHECK_OK(fleet_train_simulate_perturbed(t, j, NULL, &p, a, &err), &err);
  CHECK_OK(fleet_train_set_type_calibration(t, ty, inst * 1.2, fs, &err), &err);
  CHECK_OK(fleet_train_simulate(t, j, NULL, b, &err), &err);
  CHECK_OK(fleet_train_set_type_calibration(t, ty, inst, fs, &err), &err);
  g = 0;
  for (long i = 0; i < n; i++)
    if (!isnan(a[i])) g = fmax(g, fabs(a[i] - b[i]));
  CHECK_NEAR(g, 0, 1e-9, "film factor 1.2 = installation factor x 1.2: max |dT| (K)");
  CHECK_OK(fleet_train_simulate(t, j, NULL, b, &err), &err);
  double rise[2] = {0, 0};
  for (int k = 0; k < 2; k++) {
    for (long i = 0; i < n; i++) q[i] = 50.0 * (k + 1);
    p = (fleet_perturb){.extra_w[RUN_ROM_EXTRA_AXLE] = q};
    CHECK_OK(fleet_train_simulate_perturbed(t, j, NULL, &p, k ? a : d1, &err), &err);
  }
  long m = 0;
  for (long i = 0; i < n; i++)
    if (!isnan(a[i]) && !isnan(d1[i])) rise[0] += d1[i] - b[i], rise[1] += a[i] - b[i], m++;
  rise[0] /= m, rise[1] /= m;
  printf("     axle heat: 50 W warms the sensor by %.3f K, 100 W by %.3f K (day means)\n", rise[0],
         rise[1]);
  CHECK(rise[0] > 0.05, "50 W into the axle warms the sensor (%.3f K)", rise[0]);
  for (long i = 0; i < n; i++) q[i] = 50;
  p = (fleet_perturb){.seal_w = q};
  CHECK_OK(fleet_train_simulate_perturbed(t, j, NULL, &p, d1, &err), &err);
  double seal = 0;
  m = 0;
  for (long i = 0; i < n; i++)
    if (!isnan(d1[i])) seal += d1[i] - b[i], m++;
  seal /= m;
  printf("     seal heat: 50 W warms the sensor by %.3f K (day mean)\n", seal);
  CHECK(seal > 0.05, "50 W at the seals warms the sensor (%.3f K)", seal);
  CHECK(rise[1] / rise[0] >= 1.5 && rise[1] / rise[0] <= 2.02,
        "twice the heat, more rise but "
        "less than twice (ratio %.3f)",
        rise[1] / rise[0]);
  free(fm), free(q), free(d1);
}

/* The sensor model (fleet_train.c: the ROM on a POD basis of its service-day states) against
 * the ROM itself, run here directly on the recording's day with the trailer off its nominal
 * calibration (installation 1.3, friction 0.8: inside the corners the basis was built from,
 * not a point it was built or checked at): within 2 x [train] rom_tol_k (0.1 K). */
static void check_sensor_model(fleet_train *t, long n, double *a, double *b) {
  hb_error err = {0};
  int reduced = 0;
  double build_s, gap0;
  fleet_train_sensor_model(t, &reduced, &build_s, &gap0);
  CHECK(reduced && fleet_train_dim(t) < fem_rom_dim(run_rom_model(fleet_train_rom(t))),
        "the sensors on the sensor model (%d of %d directions, %.3f K from the ROM on day 1)",
        fleet_train_dim(t), fem_rom_dim(run_rom_model(fleet_train_rom(t))), gap0);
  run_case *rc = fleet_train_case(t, FLEET_TRAILER);
  CHECK_OK(fleet_train_set_type_calibration(t, FLEET_TRAILER, 1.3, 0.8, &err), &err);
  CHECK_OK(fleet_train_simulate_class(t, FLEET_CLASS_TRAILER, 1.0, n, a, &err), &err);
  const run_rom *rom = fleet_train_rom(t);
  int np = run_rom_num_probes(rom), i3 = -1, i13 = -1;
  const mesh_probe *pr = case_probes(run_case_thermal(rc));
  for (int k = 0; k < np; k++) {
    if (!strcmp(pr[k].name, "r3")) i3 = k;
    if (!strcmp(pr[k].name, "r13")) i13 = k;
  }
  CHECK(i3 >= 0 && i13 >= 0, "the case has r3 and r13");
  double *z = hb_calloc((size_t)n * np, sizeof *z, &err);
  run_rom_series ser = {.n = n,
                        .t_s = fleet_rec_time_s(fleet_train_rec(t)),
                        .speed_m_s = fleet_train_speed_m_s(t),
                        .ambient_k = fleet_train_ambient_k(t)};
  CHECK_OK(z && i3 >= 0 && i13 >= 0 ? HB_OK : HB_ERR_MEM, &err);
  CHECK_OK(run_case_set_calibration(rc, 1.3, 0.8, &err), &err);
  CHECK_OK(run_rom_simulate(rc, rom, &ser, z, NULL, NULL, &err), &err);
  double gap = 0;
  for (long i = 0; i < n; i++) {
    b[i] = 0.5 * (z[(size_t)i * np + i3] + z[(size_t)i * np + i13]);
    if (!isnan(a[i])) gap = fmax(gap, fabs(a[i] - b[i]));
  }
  CHECK_NEAR(gap, 0, 0.1, "sensor model vs ROM, trailer at 1.3 / 0.8: max |dT| over the day (K)");
  CHECK_OK(fleet_train_set_type_calibration(t, FLEET_TRAILER, 1, 1, &err), &err);
  free(z);
}

/* The train on the recording, with a bridged speed gap and a too-long ambient gap punched in. */
static void check_train(fleet_rec *r, const double *fm, const double *off,
                        const unsigned char *cruise) {
  hb_error err = {0};
  long n = fleet_rec_num_samples(r);
  double *v = fleet_rec_speed_m_s_rw(r), *ta = fleet_rec_ambient_k_rw(r);
  for (long i = 120; i < 125; i++) v[i] = NAN;    /* 02:00-02:04, standing: span 360 s */
  for (long i = n - 120; i < n; i++) ta[i] = NAN; /* the last 2 h: held, unusable */
  fleet_train *t = NULL;
  double t0 = hb_time_s();
  CHECK_OK(fleet_train_create(CASE, NSET, SETS, r, FLEET_MODEL_SENSOR, NULL, &t, &err), &err);
  printf("ok   fleet_train_create in %.1f s (model %s)\n", hb_time_s() - t0,
         run_rom_from_cache(fleet_train_rom(t)) ? "loaded" : "built");
  fleet_bridge_report br;
  fleet_train_bridge_report(t, &br);
  CHECK(br.bridged[FLEET_CH_SPEED] == 5 && br.bridged[FLEET_CH_AMBIENT] == 0 && br.n_long == 1 &&
            br.unusable == 120 && br.n_gaps == 2,
        "bridging report: speed %ld bridged, ambient %ld, %d long, %ld unusable", br.bridged[0],
        br.bridged[1], br.n_long, br.unusable);
  fleet_train_bridge_print(t, stdout, 0);
  CHECK(fabs(fleet_train_speed_m_s(t)[122]) < 1e-12, "bridged standstill is 0");
  int jt = sensor_index(r, FLEET_TRAILER), jm = sensor_index(r, FLEET_MOTOR);
  double *a = hb_calloc((size_t)n, sizeof *a, &err), *b = hb_calloc((size_t)n, sizeof *b, &err);
  CHECK_OK(a && b ? HB_OK : HB_ERR_MEM, &err);
  fleet_bearing_params pt = {fm[jt], 0};
  CHECK_OK(fleet_train_simulate(t, jt, &pt, a, &err), &err);
  CHECK_OK(fleet_train_simulate(t, jm, &pt, b, &err), &err); /* the same bearing on the motor */
  long nan_ok = 0;
  for (long i = n - 120; i < n; i++) nan_ok += isnan(a[i]) && isnan(b[i]);
  CHECK(nan_ok == 120 && !isnan(a[n - 121]), "NaN exactly inside the long gap (%ld of 120)",
        nan_ok);
  const double *rec = fleet_rec_temp_k(r, jt);
  double s = 0, s2 = 0, dmt = 0;
  long k = 0, kc = 0;
  for (long i = 0; i < n; i++) {
    if (!isnan(rec[i]) && !isnan(a[i])) {
      double d = rec[i] - (a[i] + off[jt]);
      s += d, s2 += d * d, k++;
    }
    if (cruise[i] && !isnan(a[i])) dmt += b[i] - a[i], kc++;
  }
  double mean = s / k, sd = sqrt(fmax(s2 / k - mean * mean, 0));
  dmt /= kc > 0 ? kc : 1;
  printf(
      "%s %s recorded - simulated(truth): mean %+.4f K (want |.| < 0.05), sd %.4f K (want "
      "0.25..0.35)\n",
      fabs(mean) < 0.05 && sd >= 0.25 && sd <= 0.35 ? "ok  " : "FAIL", fleet_rec_sensor(r, jt)->id,
      mean, sd);
  CHECK(fabs(mean) < 0.05 && sd >= 0.25 && sd <= 0.35, "residual mean %g sd %g", mean, sd);
  printf(
      "%s motor - trailer, same bearing, cruising: %+.2f K (want > +1 K: heavier box, more "
      "friction)\n",
      dmt > 1 ? "ok  " : "FAIL", dmt);
  CHECK(dmt > 1, "motor - trailer %+.2f K", dmt);
  /* the motor car's two bearings (model classes): bearing 1 on the gear-side box runs hotter
   * at cruising by the drive's loads (results/validation/motor_car.md: +0.65 / +0.75 K
   * steady at 200 / 300 km/h on the medium mesh) */
  CHECK(fleet_train_has_class(t, FLEET_CLASS_MOTOR_FAR) &&
            fleet_train_sensor_class(t, jm) != FLEET_CLASS_TRAILER,
        "a motor car with a drive: a class per bearing");
  CHECK_OK(fleet_train_simulate_class(t, FLEET_CLASS_MOTOR, 1, n, a, &err), &err);
  CHECK_OK(fleet_train_simulate_class(t, FLEET_CLASS_MOTOR_FAR, 1, n, b, &err), &err);
  double d12 = 0;
  kc = 0;
  for (long i = 0; i < n; i++)
    if (cruise[i] && !isnan(a[i])) d12 += a[i] - b[i], kc++;
  d12 /= kc > 0 ? kc : 1;
  printf("%s motor bearing 1 - bearing 2, cruising: %+.3f K (want +0.3 .. +1.5 K)\n",
         d12 > 0.3 && d12 < 1.5 ? "ok  " : "FAIL", d12);
  CHECK(d12 > 0.3 && d12 < 1.5, "bearing 1 - 2 %+.3f K", d12);
  check_sensor_model(t, n, a, b);
  check_perturb(t, jt, n, a, b);
  long calls;
  double secs;
  fleet_train_sim_stats(t, &calls, &secs, NULL);
  printf("ok   %ld simulations of %ld samples in %.1f s\n", calls, n, secs);
  free(a), free(b);
  fleet_train_destroy(&t);
  fleet_train_destroy(&t);
}

/* hotbox synth over the test's service day with the test's overrides. */
static int run_synth(const char *hotbox, const char *train, const char *profile, const char *out,
                     const char *extra) {
  char cmd[16384];
  int k = snprintf(cmd, sizeof cmd,
                   "'%s' synth %s --days 1 --seed 7 --train %s --profile '%s' --out '%s' %s",
                   hotbox, CASE, train, profile, out, extra);
  for (int i = 0; i < NSET; i++)
    k += snprintf(cmd + k, sizeof cmd - (size_t)k, " --set '%s'", SETS[i]);
  printf("running: %s\n", cmd);
  fflush(stdout);
  return system(cmd);
}

/* The same seed with the trailer alone: its service, ambient, truth and samples are the same
 * (a bearing's draws depend on the seed and its id only). */
static void check_same_trailer(const fleet_rec *r, const fleet_rec *q) {
  long n = fleet_rec_num_samples(r);
  int same = fleet_rec_num_samples(q) == n && fleet_rec_num_sensors(q) == 2;
  for (long i = 0; same && i < n; i++)
    same = fleet_rec_speed_m_s(r)[i] == fleet_rec_speed_m_s(q)[i] &&
           fleet_rec_ambient_k(r)[i] == fleet_rec_ambient_k(q)[i];
  long diff = 0;
  for (int j = 0; same && j < 2; j++) {
    const fleet_sensor *sq = fleet_rec_sensor(q, j);
    int jr = fleet_rec_find_sensor(r, sq->id);
    const double *a = fleet_rec_temp_k(r, jr), *b = fleet_rec_temp_k(q, j);
    for (long i = 0; i < n; i++) diff += !(a[i] == b[i] || (isnan(a[i]) && isnan(b[i])));
  }
  int truth = 1; /* q's "T01:1:1=..,T01:1:2=.." is the tail of r's */
  const char *keys[2] = {"truth_offset_k", "truth_friction_mult"};
  for (int k = 0; k < 2; k++) {
    const char *tr = fleet_rec_meta(r, keys[k]), *tq = fleet_rec_meta(q, keys[k]);
    truth &= tr && tq && strlen(tr) > strlen(tq) && !strcmp(tr + strlen(tr) - strlen(tq), tq);
  }
  printf(
      "%s seed 7, trailer alone: same service, ambient and truth; %ld of %ld trailer samples "
      "differ (want 0)\n",
      same && truth && diff == 0 ? "ok  " : "FAIL", diff, 2 * n);
  CHECK(same && truth && diff == 0, "the trailer alone differs (%ld samples, truth %d)", diff,
        truth);
}

/* Planted effects (--effect): the same seed with lubricant degradation on T01:1:1 (40 %/day
 * from midnight: its friction about 1.12 times during the morning's trips, 06:30 to 09:30; a
 * cruise's rise of ~60 K becomes ~+7 K) and a 600 s sensor
 * lag on car M01. The header carries the spec (truth_effects); T01:1:2, outside both, is the
 * null recording's to the bit; T01:1:1 runs warmer while cruising (mean > +0.5 K); M01's
 * sensors read differently (the lag: somewhere > 1 K off during the run-ups). */
static void check_planted(const char *hotbox, const char *profile, const char *dir,
                          const fleet_rec *r, const unsigned char *cruise) {
  const char *spec = "lubricant_degradation:at=T01:1:1,rate_pct_day=40;sensor_lag:at=M01,tau_s=600";
  char out[4200], extra[512];
  snprintf(out, sizeof out, "%s/rec_effect.csv", dir);
  snprintf(extra, sizeof extra, "--quiet --effect '%s'", spec);
  int rc = run_synth(hotbox, "M01:motor:1,T01:trailer:1", profile, out, extra);
  CHECK(rc == 0, "hotbox synth --effect exits 0 (status %d)", rc);
  if (rc != 0) return;
  hb_error err = {0};
  fleet_rec *q = NULL;
  CHECK_OK(fleet_rec_read_for_case(out, CASE, NSET, SETS, stderr, &q, &err), &err);
  const char *te = fleet_rec_meta(q, "truth_effects");
  CHECK(te && !strcmp(te, spec), "truth_effects: %s", te ? te : "(none)");
  long n = fleet_rec_num_samples(r), same = 0, both = 0, nw = 0;
  double warm = 0, lag = 0;
  int jt1 = fleet_rec_find_sensor(r, "T01:1:1"), jt2 = fleet_rec_find_sensor(r, "T01:1:2"),
      jm = fleet_rec_find_sensor(r, "M01:1:1");
  for (long i = 0; i < n; i++) {
    double a = fleet_rec_temp_k(r, jt2)[i], b = fleet_rec_temp_k(q, jt2)[i];
    same += a == b || (isnan(a) && isnan(b));
    a = fleet_rec_temp_k(r, jt1)[i], b = fleet_rec_temp_k(q, jt1)[i];
    if (!isnan(a) && !isnan(b) && cruise[i]) warm += b - a, nw++;
    a = fleet_rec_temp_k(r, jm)[i], b = fleet_rec_temp_k(q, jm)[i];
    if (!isnan(a) && !isnan(b)) lag = fmax(lag, fabs(b - a)), both++;
  }
  warm /= nw > 0 ? nw : 1;
  printf("     planted: T01:1:1 %+.2f K cruising, M01:1:1 up to %.2f K off\n", warm, lag);
  CHECK(same == n, "T01:1:2 outside the effects: %ld of %ld samples the same", same, n);
  CHECK(warm > 0.5, "lubricant degradation warms T01:1:1 (%+.2f K)", warm);
  CHECK(lag > 1 && both > n / 2, "the sensor lag changes M01:1:1's reading (%.2f K)", lag);
  fleet_rec_destroy(&q);
  unlink(out);
}

int main(void) {
  const char *hotbox = getenv("HOTBOX"), *build = getenv("HOTBOX_BUILD");
  if (!hotbox) {
    fprintf(stderr, "FAIL: HOTBOX is not set (run under ctest)\n");
    return 1;
  }
  double t0 = hb_time_s();
  char dir[] = "/tmp/hb_fleet_synth_XXXXXX", path[4200], rec_path[4200], rec2[4200];
  if (!mkdtemp(dir)) return perror("mkdtemp"), 1;
  snprintf(cache_set, sizeof cache_set, "heat.cache_dir=%s/%s", build ? build : dir,
           build ? "fleet-test-cache" : "cache");
  snprintf(path, sizeof path, "%s/day.csv", dir);
  FILE *f = fopen(path, "w");
  fputs(PROFILE, f);
  fclose(f);
  snprintf(rec_path, sizeof rec_path, "%s/rec.csv", dir);
  snprintf(rec2, sizeof rec2, "%s/rec_trailer.csv", dir);
  int rc = run_synth(hotbox, "M01:motor:1,T01:trailer:1", path, rec_path, "");
  CHECK(rc == 0, "hotbox synth exits 0 (status %d)", rc);
  printf("%s hotbox synth in %.1f s\n", rc == 0 ? "ok  " : "FAIL", hb_time_s() - t0);
  if (rc != 0) return test_summary();

  hb_error err = {0};
  fleet_rec *r = NULL;
  CHECK_OK(fleet_rec_read_for_case(rec_path, CASE, NSET, SETS, stderr, &r, &err), &err);
  int ns = fleet_rec_num_sensors(r);
  long n = fleet_rec_num_samples(r);
  const char *ids[] = {"M01:1:1", "M01:1:2", "T01:1:1", "T01:1:2"};
  int ids_ok = ns == 4;
  for (int j = 0; ids_ok && j < 4; j++) ids_ok = !strcmp(fleet_rec_sensor(r, j)->id, ids[j]);
  CHECK(ids_ok, "4 sensor columns M01:1:1 .. T01:1:2, got %d", ns);
  CHECK(n == 1440 && fleet_rec_time_s(r)[1] == 60, "1440 samples a minute apart, got %ld", n);
  CHECK(fleet_rec_num_warnings(r) == 0, "read without warnings");
  fleet_car_type ty;
  fleet_rec_car(r, 0, &ty);
  CHECK(fleet_rec_num_cars(r) == 2 && ty == FLEET_MOTOR, "cars: M01 motor, T01 trailer");
  printf("%s read back: %d sensors x %ld samples\n", ids_ok && n == 1440 ? "ok  " : "FAIL", ns, n);
  double fm[4], off[4];
  check_meta(r, fm, off);
  check_samples(r);
  unsigned char *cruise = hb_calloc((size_t)n, 1, &err);
  CHECK_OK(cruise ? HB_OK : HB_ERR_MEM, &err);
  long nc = cruise_mask(fleet_rec_speed_m_s(r), n, cruise);
  check_physics(r, cruise, nc);
  double t1 = hb_time_s();
  rc = run_synth(hotbox, "T01:trailer:1", path, rec2, "--quiet");
  CHECK(rc == 0, "hotbox synth (trailer alone) exits 0 (status %d)", rc);
  printf("%s hotbox synth (trailer alone) in %.1f s\n", rc == 0 ? "ok  " : "FAIL",
         hb_time_s() - t1);
  fleet_rec *q = NULL;
  if (rc == 0) {
    CHECK_OK(fleet_rec_read_for_case(rec2, CASE, NSET, SETS, stderr, &q, &err), &err);
    check_same_trailer(r, q);
  }
  fleet_rec_destroy(&q);
  check_planted(hotbox, path, dir, r, cruise);
  check_train(r, fm, off, cruise);
  free(cruise);
  fleet_rec_destroy(&r);
  unlink(rec_path), unlink(rec2), unlink(path), rmdir(dir);
  printf("wall time %.1f s\n", hb_time_s() - t0);
  return test_summary();
}
