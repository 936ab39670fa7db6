/* hotbox diagnose on recordings hotbox did not make (issue 12, "Independence"): a lumped
 * thermal network written here, with its own parameters and its own friction law, simulates
 * a two-car train (M01 motor, T01 trailer, 4 wheelsets each: 16 sensors) over 8 days of
 * service; each dataset carries one planted effect, and diagnose (on the coarse mesh of
 * cases/default.ini, the ROM in $HOTBOX_BUILD/fleet-test-cache) must name it: the first
 * accepted effect is the planted mechanism at the planted target, and it lowers the held-out
 * RMSE of its sensors by >= 30 %. The proof must not rest on the model matching itself.
 *
 * The network, per bearing: the bearing (heat capacity C_b = 15 kJ/K) conducts to the box
 * (C_x = 35 kJ/K) through G_bx = 55 W/K; the box to the air through G_xa(v) = 8 + 7
 * (v / 300 km/h)^0.75 W/K (film and radiation lumped); the sensor reads the box. Friction by
 * Palmgren's split (Harris & Kotzalas, Rolling Bearing Analysis, 2007, ch. 9) with its own
 * constants: M = 1e-7 f0 (nu n)^(2/3) d_m^3 + f1 P d_m, f0 = 8, nu = 150 exp(-0.025 (T_b -
 * 40 °C)) mm^2/s (a grease base oil), d_m = 185 mm, f1 = 4e-4, P = 60 kN (trailer) / 75 kN
 * (motor); heat M omega, omega = v / 0.46 m. Explicit Euler at 10 s (the fastest time
 * constant is C_b / G_bx = 270 s). Each bearing's friction x (1 + 0.02 z), its sensor's
 * offset N(0, 0.3 K), noise 0.1 K, 0.1 K rounding. The service: loads/profiles/service_day.csv
 * every day, its speeds x 0.9..1.05 by day, ambient + 4 K diurnal and a day-to-day drift.
 * Planted: (1) a wheel flat on T01:3, 200 W per bearing at 300 km/h growing linearly with
 * speed (not the dynamics' shape hotbox uses) from day 2; (2) grease degradation of M01:2:1,
 * friction + 2 %/day from day 2 (not concealed: these test
 * naming on a foreign model, the concealed ones are results/validation/diagnose.md's). The
 * second diagnosis is repeated for its first step on one thread: the same outcome, bit for bit. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/core.h"
#include "diagnose/diagnose.h"
#include "fleet/fleet.h"
#include "testutil.h"

#define DAYS 8
#define DAY_S 86400.0
#define STEP_S 60.0
#define V300 (300 / 3.6)
#define NS 16

static char cache_set[4300];
static const char *SETS[4] = {"case.mesh_level=coarse", "run.distance_m=30", "run.run_in_m=10",
                              cache_set};
static const char *CASE = "../cases/default.ini";

typedef struct profile {
  int n;
  double t[128], v[128], ta[128];
} profile;

static void read_profile(profile *p) {
  FILE *f = fopen("../loads/profiles/service_day.csv", "r");
  CHECK(f != NULL, "service_day.csv opened");
  if (!f) exit(1);
  char line[256];
  p->n = 0;
  if (!fgets(line, sizeof line, f)) exit(1);
  while (p->n < 128 && fgets(line, sizeof line, f)) {
    double a, b, c;
    if (sscanf(line, "%lf,%lf,%lf", &a, &b, &c) == 3)
      p->t[p->n] = a, p->v[p->n] = b / 3.6, p->ta[p->n] = c + 273.15, p->n++;
  }
  fclose(f);
}

static void profile_at(const profile *p, double t, double *v, double *ta) {
  int k = 0;
  while (k + 1 < p->n && p->t[k + 1] <= t) k++;
  if (k + 1 >= p->n) {
    *v = p->v[p->n - 1], *ta = p->ta[p->n - 1];
    return;
  }
  double w = (t - p->t[k]) / (p->t[k + 1] - p->t[k]);
  *v = p->v[k] + w * (p->v[k + 1] - p->v[k]);
  *ta = p->ta[k] + w * (p->ta[k + 1] - p->ta[k]);
}

/* Palmgren friction power of a bearing at speed v, bearing temperature tb (K), load p_n. */
static double friction_w(double v, double tb, double p_n) {
  double omega = v / 0.46, n_rpm = omega * 60 / (2 * HB_PI), dm = 185;
  double nu = 150 * exp(-0.025 * (tb - 273.15 - 40));
  double m = 1e-7 * 8 * pow(nu * n_rpm, 2.0 / 3) * dm * dm * dm * 1e-3 + 4e-4 * p_n * dm * 1e-3;
  return v > 0 ? m * omega : 0;
}

typedef struct plant {
  const char *flat_axle; /* "T01:3" or NULL */
  const char *lube;      /* "M01:2:1" or NULL */
} plant;

static unsigned long lcg(unsigned long *s) { return *s = *s * 6364136223846793005UL + 1442695040888963407UL; }
static double unif(unsigned long *s) { return ((lcg(s) >> 11) + 0.5) / 9007199254740992.0; }
static double gauss(unsigned long *s) { return sqrt(-2 * log(unif(s))) * cos(2 * HB_PI * unif(s)); }

/* The recording of the lumped network with the planted effects, written to path. */
static void write_recording(const char *path, const plant *pl, unsigned long seed) {
  profile p;
  read_profile(&p);
  long n = (long)(DAYS * DAY_S / STEP_S);
  fleet_sensor s[NS];
  for (int j = 0; j < NS; j++) {
    int car = j / 8, ws = (j % 8) / 2 + 1, b = j % 2 + 1;
    snprintf(s[j].id, sizeof s[j].id, "%s:%d:%d", car ? "T01" : "M01", ws, b);
    s[j].type = car ? FLEET_TRAILER : FLEET_MOTOR;
  }
  hb_error err = {0};
  fleet_rec *r = NULL;
  CHECK_OK(fleet_rec_create(n, NS, s, &r, &err), &err);
  if (!r) exit(1);
  double *t = fleet_rec_time_s_rw(r), *v = fleet_rec_speed_m_s_rw(r), *ta = fleet_rec_ambient_k_rw(r);
  unsigned long rng = seed;
  double drift = 0, fac = 1;
  for (long i = 0; i < n; i++) {
    t[i] = (double)i * STEP_S;
    long day = (long)(t[i] / DAY_S);
    if (i == 0 || (long)(t[i - 1] / DAY_S) != day)
      drift = 0.7 * drift + 1.5 * gauss(&rng), fac = 0.9 + 0.15 * unif(&rng);
    double vv, aa, h = fmod(t[i], DAY_S) / 3600;
    profile_at(&p, fmod(t[i], DAY_S), &vv, &aa);
    v[i] = vv * fac;
    ta[i] = aa + drift + 4 * cos(2 * HB_PI * (h - 15) / 24);
  }
  for (int j = 0; j < NS; j++) {
    double fm = 1 + 0.02 * gauss(&rng), off = 0.3 * gauss(&rng);
    int flat = pl->flat_axle && !strncmp(s[j].id, pl->flat_axle, strlen(pl->flat_axle));
    int lube = pl->lube && !strcmp(s[j].id, pl->lube);
    double load = s[j].type == FLEET_MOTOR ? 75e3 : 60e3;
    double tb = ta[0], tx = ta[0];
    double *y = fleet_rec_temp_k_rw(r, j);
    for (long i = 0; i < n; i++) {
      if (i > 0)
        for (int k = 0; k < (int)(STEP_S / 10); k++) {
          double w = (k + 0.5) / (STEP_S / 10), vv = v[i - 1] + w * (v[i] - v[i - 1]),
                 aa = ta[i - 1] + w * (ta[i] - ta[i - 1]), tt = t[i - 1] + w * STEP_S;
          double q = fm * friction_w(vv, tb, load);
          if (lube && tt > 2 * DAY_S) q *= 1 + 0.02 * (tt - 2 * DAY_S) / DAY_S;
          if (flat && tt > 2 * DAY_S) q += 200 * vv / V300;
          double gxa = 8 + 7 * pow(vv / V300, 0.75), qbx = 55 * (tb - tx);
          tb += 10 * (q - qbx) / 15e3;
          tx += 10 * (qbx - gxa * (tx - aa)) / 35e3;
        }
      double x = tx + off + 0.1 * gauss(&rng);
      y[i] = 273.15 + round((x - 273.15) * 10) / 10;
    }
  }
  CHECK_OK(fleet_rec_write(path, r, &err), &err);
  fleet_rec_destroy(&r);
}

/* The first step again on one thread (diagnose ranks and fits on two by default): the same
 * candidates tried in the same order with bit-identical outcomes, the same first effect. */
static void same_on_one_thread_check(fleet_train *t, const fleet_calib *cal, const diag_diagnosis *d2) {
  hb_error err = {0};
  diag_fit_opts o;
  diag_fit_opts_default(&o);
  o.threads = 1, o.max_steps = 1;
  diag_diagnosis *d1 = NULL;
  CHECK_OK(diag_diagnose(t, cal, &o, &d1, &err), &err);
  if (!d1) return;
  int n1 = diag_diagnosis_num_tried(d1), differ = 0, n2 = 0;
  for (int i = 0; i < diag_diagnosis_num_tried(d2); i++) n2 += diag_diagnosis_tried(d2, i)->step == 0;
  for (int i = 0; i < n1 && i < n2; i++) {
    const diag_candidate *a = diag_diagnosis_tried(d1, i), *b = diag_diagnosis_tried(d2, i);
    differ += a->effect.mech != b->effect.mech || strcmp(a->target, b->target) ||
              a->score != b->score || a->accepted != b->accepted ||
              (a->fitted && (a->effect.value[0] != b->effect.value[0] || a->delta_bic != b->delta_bic));
  }
  CHECK(n1 == n2 && differ == 0, "one thread and two: %d and %d candidates in step 1, %d differ",
        n1, n2, differ);
  CHECK(diag_diagnosis_num_effects(d1) == (diag_diagnosis_num_effects(d2) > 0),
        "one thread and two accept the same first effect");
  diag_diagnosis_destroy(&d1);
}

static void diagnose(const char *path, const char *id, const char *target, int same_on_one_thread) {
  hb_error err = {0};
  fleet_rec *rec = NULL;
  fleet_train *t = NULL;
  fleet_calib *cal = NULL;
  diag_diagnosis *d = NULL;
  double t0 = hb_time_s();
  CHECK_OK(fleet_rec_read_for_case(path, CASE, 4, SETS, NULL, &rec, &err), &err);
  CHECK_OK(fleet_train_create(CASE, 4, SETS, rec, FLEET_MODEL_SENSOR, NULL, &t, &err), &err);
  fleet_calib_opts co = fleet_calib_opts_default();
  CHECK_OK(fleet_calibrate(t, &co, &cal, &err), &err);
  diag_fit_opts o;
  diag_fit_opts_default(&o);
  o.log = stdout;
  CHECK_OK(diag_diagnose(t, cal, &o, &d, &err), &err);
  if (!d) exit(1);
  int ne = diag_diagnosis_num_effects(d);
  const diag_candidate *c = diag_diagnosis_effect(d, 0);
  CHECK(ne >= 1, "%s: missing physics found (%d effects)", id, ne);
  if (c) {
    CHECK(!strcmp(c->effect.mech->id, id) && !strcmp(c->target, target),
          "the first effect is %s at %s (got %s at %s)", id, target, c->effect.mech->id, c->target);
    CHECK(c->rmse_held_after_k <= 0.7 * c->rmse_held_before_k,
          "%s: held-out RMSE %.3f -> %.3f K, a fall of >= 30 %%", id, c->rmse_held_before_k,
          c->rmse_held_after_k);
    printf("%s at %s: %s = %.4g +- %.2g %s (planted: %s), %d effects, %.0f s\n", id, target,
           c->effect.mech->param[0].key, c->effect.value[0], c->se[0], c->effect.mech->param[0].unit,
           !strcmp(id, "wheel_flat") ? "200 W, linear in speed" : "2 %/day", ne, hb_time_s() - t0);
  }
  if (same_on_one_thread) same_on_one_thread_check(t, cal, d);
  fflush(stdout);
  diag_diagnosis_destroy(&d);
  fleet_calib_destroy(&cal);
  fleet_train_destroy(&t);
  fleet_rec_destroy(&rec);
}

int main(void) {
  const char *build = getenv("HOTBOX_BUILD");
  snprintf(cache_set, sizeof cache_set, "heat.cache_dir=%s/fleet-test-cache", build ? build : "/tmp");
  char dir[] = "/tmp/hotbox_indep_XXXXXX", path[256];
  CHECK(mkdtemp(dir) != NULL, "scratch directory");
  snprintf(path, sizeof path, "%s/flat.csv", dir);
  const char *only = getenv("HOTBOX_INDEP_WRITE_ONLY"); /* a directory: write there, stop */
  if (only) snprintf(path, sizeof path, "%s/flat.csv", only);
  write_recording(path, &(plant){.flat_axle = "T01:3"}, 11);
  if (!only) diagnose(path, "wheel_flat", "T01:3", 0);
  snprintf(path, sizeof path, "%s/lube.csv", only ? only : dir);
  write_recording(path, &(plant){.lube = "M01:2:1"}, 12);
  if (!only) diagnose(path, "lubricant_degradation", "M01:2:1", 1);
  char cmd[512];
  snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
  if (system(cmd)) fprintf(stderr, "could not remove %s\n", dir);
  return test_summary();
}
