/* The case's reduced-order model (run_rom.c) against the full coupled transient it reduces
 * (issue 11, "Tests: the ROM against the full FE"), on the coarse mesh of cases/default.ini
 * over a short profile with every regime where the coefficients move: 5 min standing, a
 * run-up to 300 km/h in 10 min, 20 min cruising, braking to standstill in 5 min and 10 min
 * standing (15 C). Both from the same cold start, compared at every minute:
 * - at the sensor's nodes (r3, r13, the top of the box: what compare and diagnose fit) within
 *   0.05 K (measured 0.020 / 0.025 K);
 * - at every one of the 36 observation nodes within 0.1 K, the goal (measured 0.069 K,
 *   a7 at the stop; results/validation/rom.md §2f). It was 0.28 K with one radiation film for
 *   the whole exterior, three load patterns for the cup contact and the flux weights divided
 *   by lumpy bin areas, 0.61 K before the state moments, 1.5-1.9 K before the contacts had
 *   their load patterns.
 * The ROM is stored in $HOTBOX_BUILD/fleet-test-cache (first run: its build, about 5 min with
 * its 55-minute training transient; the full transient about 1 min).
 * Recorded inputs are rounded (0.01 km/h, 0.01 K): a sample off the chord of its neighbours
 * by no more than that is not a kink to stop at (run_rom_series *_quantum). Over 12 h of
 * minute samples with a rounded diurnal ambient, the ROM with and without that allowance
 * agrees within 0.02 K at every node (measured 0.008 K), with fewer integrator steps.
 * The model's key is the same from any heat.cache_dir and changes with a result's input. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "case/case.h"
#include "core/core.h"
#include "run/run.h"
#include "testutil.h"

static const char *PROFILE = "time_s,speed_kmh,ambient_c\n"
                             "0,0,15\n300,0,15\n900,300,15\n2100,300,15\n2400,0,15\n3000,0,15\n";

/* The ROM over 12 h of rounded minute samples, stopping at every kink of the rounded values
 * and only at those beyond their rounding. */
static void rounding_check(run_case *rc, const run_rom *rom, int np) {
  enum { N = 721 };
  static double ts[N], v[N], ta[N], z0[N * 64], z1[N * 64];
  for (int i = 0; i < N; i++) {
    double t = 60.0 * i, kmh = t < 1800 ? 0 : (t < 2400 ? 300 * (t - 1800) / 600 : 300);
    if (t > 30000) kmh = t < 30600 ? 300 * (30600 - t) / 600 : 0;
    ts[i] = t;
    v[i] = round(kmh * 100) / 100 / 3.6;
    ta[i] = 273.15 + round((12 + 4 * sin(2 * HB_PI * t / 86400)) * 100) / 100;
  }
  hb_error err = {0};
  fem_rom_sim_stats s0, s1;
  run_rom_series ser = {.n = N, .t_s = ts, .speed_m_s = v, .ambient_k = ta};
  CHECK_OK(run_rom_simulate(rc, rom, &ser, z0, NULL, &s0, &err), &err);
  ser.speed_quantum_m_s = 0.01 / 3.6, ser.ambient_quantum_k = 0.01;
  CHECK_OK(run_rom_simulate(rc, rom, &ser, z1, NULL, &s1, &err), &err);
  double d = 0;
  for (int i = 0; i < N * np; i++) d = fmax(d, fabs(z1[i] - z0[i]));
  printf("rounded inputs: %ld steps stopping at every kink, %ld within rounding; max |diff| "
         "%.2g K\n", s0.steps, s1.steps, d);
  CHECK_NEAR(d, 0, 0.02, "max |ROM(rounding allowed) - ROM(every kink)| (K)");
  CHECK(s1.steps <= s0.steps, "no more steps with the rounding allowed (%ld, %ld)", s1.steps,
        s0.steps);
}

/* The stored model's key: the same from another cache directory (where models are kept
 * changes no result), another for a tolerance that changes them. */
static void key_check(const run_case *rc, const char *const *sets) {
  const char *moved[4] = {sets[0], sets[1], sets[2], " heat.cache_dir = /tmp/hb_elsewhere"};
  const char *tighter[5] = {sets[0], sets[1], sets[2], sets[3], "heat.tol_k=0.05"};
  run_case *a = NULL, *b = NULL;
  hb_error err = {0};
  CHECK_OK(run_case_load("../cases/default.ini", 4, moved, &a, &err), &err);
  CHECK_OK(run_case_load("../cases/default.ini", 5, tighter, &b, &err), &err);
  CHECK(a && run_rom_case_key(a) == run_rom_case_key(rc),
        "the ROM's key does not depend on heat.cache_dir");
  CHECK(b && run_rom_case_key(b) != run_rom_case_key(rc), "the ROM's key depends on heat.tol_k");
  run_case_destroy(&a), run_case_destroy(&b);
}

int main(void) {
  char cache_set[4300], prof_path[64], dir_full[64] = "/tmp/hb_romfull_XXXXXX",
       dir_rom[64] = "/tmp/hb_romred_XXXXXX", hist[128];
  const char *build = getenv("HOTBOX_BUILD");
  snprintf(cache_set, sizeof cache_set, "heat.cache_dir=%s/fleet-test-cache",
           build ? build : "/tmp");
  const char *sets[4] = {"case.mesh_level=coarse", "run.distance_m=30", "run.run_in_m=10",
                         cache_set};
  hb_error err = {0};
  run_case *rc = NULL;
  CHECK_OK(run_case_load("../cases/default.ini", 4, sets, &rc, &err), &err);
  case_profile *prof = NULL;
  CHECK_OK(case_profile_read(test_write_tmp(prof_path, sizeof prof_path, "romprof", PROFILE),
                             &prof, &err),
           &err);
  if (!mkdtemp(dir_full) || !mkdtemp(dir_rom)) {
    perror("mkdtemp");
    return 1;
  }
  key_check(rc, sets);
  run_rom *rom = NULL;
  CHECK_OK(run_rom_get(rc, NULL, NULL, &rom, &err), &err);
  printf("ROM %s: %d basis vectors, %d terms (%s in %.1f s)\n", run_rom_path(rom),
         fem_rom_dim(run_rom_model(rom)), fem_rom_num_terms(run_rom_model(rom)),
         run_rom_from_cache(rom) ? "loaded" : "built", run_rom_time_s(rom));

  double t0 = hb_time_s();
  fem_transient_stats st;
  run_transient_opts to = {.dir = dir_full};
  CHECK_OK(run_transient(rc, prof, &to, &st, &err), &err);
  printf("full transient: %.1f s\n", hb_time_s() - t0);

  snprintf(hist, sizeof hist, "%s/history.csv", dir_full);
  double max_err_k = -1, probe_err_k[64];
  int np = run_rom_num_probes(rom);
  CHECK(np <= 64, "%d observation nodes, the test holds 64", np);
  t0 = hb_time_s();
  CHECK_OK(run_rom_profile(rc, rom, prof, 60, dir_rom, hist, &max_err_k, probe_err_k, &err), &err);
  printf("ROM over the profile: %.2f s\n", hb_time_s() - t0);
  CHECK(max_err_k >= 0, "the ROM and the full history share no time (max error %g)", max_err_k);
  CHECK_NEAR(max_err_k, 0, 0.1, "max |ROM - full| at any observation node (K)");
  static const char *const sensor[2] = {"r3", "r13"};
  const case_def *cd = run_case_thermal(rc);
  for (int k = 0; k < 2; k++) {
    double e = NAN;
    for (int i = 0; i < np; i++)
      if (!strcmp(case_probes(cd)[i].name, sensor[k])) e = probe_err_k[i];
    char what[80];
    snprintf(what, sizeof what, "max |ROM - full| at the sensor node %s (K)", sensor[k]);
    CHECK_NEAR(e, 0, 0.05, what);
  }

  rounding_check(rc, rom, np);

  run_rom_destroy(&rom);
  case_profile_destroy(&prof);
  run_case_destroy(&rc);
  unlink(prof_path);
  char cmd[256];
  snprintf(cmd, sizeof cmd, "rm -rf %s %s", dir_full, dir_rom);
  if (system(cmd) != 0) fprintf(stderr, "could not remove %s, %s\n", dir_full, dir_rom);
  return test_summary();
}
