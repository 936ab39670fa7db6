/* Benchmark (not a test): the 3-D vehicle–track–bearing model (dyn_model_run: car body, 2
 * bogies, 4 wheelsets, 8 axle boxes with 2 x 21 rollers each, two rails with vertical,
 * lateral and torsion modes on fasteners and slabs) at 300 km/h, wall time per simulated
 * second, median of N runs, one thread, output every step, for four cases:
 *   "smooth"  no irregularity, no defect, run-in 10 m + 40 m (90 m beam, 3 x 286 modes per
 *             rail, 143 fasteners per rail);
 *   "full"    China ballastless irregularity (seed 1, 2000 lines) and a 30 mm newly formed
 *             flat on wheel 0, same length;
 *   "full, case length"  the same over cases/dynamics.ini's run-in 20 m + 100 m (160 m beam,
 *             3 x 508 modes per rail): the cost per step grows with the beam;
 *   "motor car"  the same on the motor car (issue 13: 8 more DOFs per wheelset, the gear
 *             mesh; its own stability limit, 8e-5 s with motor.ini, is above the rail
 *             modes' 2.78e-5 s, which still set dt);
 *   "flexible wheelsets"  the trailer's case-length run with 6 or 12 bending modes per plane
 *             per wheelset (issue 16, dyn_flexws.c).
 * --dump FILE writes every step's wheel–rail and bearing forces of every case (binary);
 * --ref FILE compares this build's forces with such a dump (max |difference| relative to
 * max |force|), which is how a change to the integrator's arithmetic is shown harmless.
 * --convergence adds the beam-margin / mode-count doubling study (RMS and peak wheel–rail
 * force of wheel 0 with a wheel polygon, see convergence()). The load average of the machine
 * (other processes share its 2 cores) is printed before and after.
 *
 * --only CASE runs only case CASE (0 .. 5: the order above), e.g. under perf.
 *
 * usage: bench_dyn [--runs N] [--only CASE] [--dump FILE] [--ref FILE] [--convergence]
 *                  [--out FILE.md] */
#define _DEFAULT_SOURCE /* wait4 in bench_util.h */
#include <time.h>

#include "bench_util.h"
#include "dynamics/dynamics.h"

#define NW DYN_MODEL_NWHEEL
#define NSIGNAL (2 * NW) /* wheel–rail, bearing force per wheel */

typedef struct trace {
  long n, cap;
  double *v; /* n x NSIGNAL */
} trace;

static int on_sample(const dyn_model_sample *s, void *user) {
  trace *t = user;
  if (t->n == t->cap) {
    t->cap = t->cap ? 2 * t->cap : 4096;
    t->v = realloc(t->v, (size_t)t->cap * NSIGNAL * sizeof(double));
    if (!t->v) exit(1);
  }
  double *row = t->v + (size_t)t->n * NSIGNAL;
  for (int j = 0; j < NW; j++) row[j] = s->wheel_rail_n[j], row[NW + j] = s->bearing_force_n[j];
  t->n++;
  return 0;
}

/* full: 0 smooth, 1 irregularity + flat, 2 the same on the motor car (motor.ini: the
 * built-in drive table, traction and mesh variation on, the gear wheel on the wheelset) */
static void case_params(int full, dyn_model_params *p) {
  dyn_model_params_default(p);
  if (!full) return;
  p->use_irregularity = 1;
  p->use_defects = 1;
  p->wheel[0].flat = DYN_FLAT_NEW;
  p->wheel[0].flat_length_m = 0.030;
  if (full < 2) return;
  if (full >= 3) { /* 3, 4: the trailer with flexible wheelsets, 6 or 12 modes per plane */
    p->wheelset_modes = full == 3 ? 6 : DYN_FLEXWS_MAX_MODES;
    return;
  }
  p->use_drive = 1;
  p->vehicle.wheelset_mass_kg += 95;
}

/* CPU seconds of this process (less disturbed than wall time when other processes share
 * the cores). */
static double cpu_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* One run; wall seconds per simulated second (CPU seconds per simulated second in *cpu);
 * the trace when t != NULL. */
static double run_once(const dyn_model_params *p, double dist, double run_in, trace *t,
                       dyn_model_info *info, double *cpu) {
  double c0 = cpu_s();
  hb_error e;
  dyn_model *m = NULL;
  if (dyn_model_create(p, &m, &e) < 0) die(&e);
  trace dummy = {0};
  dyn_model_opts o = {.speed_m_s = 300 / 3.6,
                      .distance_m = dist,
                      .run_in_m = run_in,
                      .output_hz = 0,
                      .output = on_sample,
                      .user = t ? t : &dummy};
  if (dyn_model_run(m, &o, &e) < 0) die(&e);
  dyn_model_get_info(m, info);
  dyn_model_destroy(&m);
  free(dummy.v);
  if (cpu) *cpu = (cpu_s() - c0) / (info->steps * info->dt_s);
  return info->wall_s / (info->steps * info->dt_s);
}

static void stats(const trace *t, int sig, double *rms, double *peak) {
  double s = 0, pk = 0;
  for (long i = 0; i < t->n; i++) {
    double v = t->v[(size_t)i * NSIGNAL + sig];
    s += v * v, pk = fmax(pk, v);
  }
  *rms = sqrt(s / (double)t->n), *peak = pk;
}

/* max |a - b| over each signal family relative to max |a|. */
static void compare(const trace *a, const trace *b, double rel[2]) {
  for (int f = 0; f < 2; f++) {
    double d = 0, m = 0;
    for (long i = 0; i < a->n && i < b->n; i++)
      for (int j = 0; j < NW; j++) {
        double x = a->v[(size_t)i * NSIGNAL + f * NW + j],
               y = b->v[(size_t)i * NSIGNAL + f * NW + j];
        d = fmax(d, fabs(x - y)), m = fmax(m, fabs(x));
      }
    rel[f] = a->n == b->n ? d / m : INFINITY;
  }
}

static int read_trace(FILE *f, trace *t) {
  if (fread(&t->n, sizeof t->n, 1, f) != 1) return -1;
  t->cap = t->n;
  t->v = malloc((size_t)t->n * NSIGNAL * sizeof(double));
  return fread(t->v, sizeof(double), (size_t)t->n * NSIGNAL, f) == (size_t)t->n * NSIGNAL ? 0 : -1;
}

/* Margin and mode count doubled, apart and together: a 20th-order polygon 0.02 mm on every
 * wheel (tied to the wheel, so every beam sees the same input; an irregularity is tied to
 * the beam coordinate and a longer margin would move the vehicle onto another stretch),
 * all at the dt of the finest model (dt falls 4x with 2x modes). */
static void convergence(FILE *o, double dist) {
  fprintf(o,
          "\n## Convergence: beam margin and mode count doubled (wheel 0, polygon 20 x 0.02 mm "
          "on every wheel, 300 km/h, run-in 10 m + %.0f m, common dt)\n\n",
          dist);
  fprintf(o,
          "| margin m | modes/spacing | beam m | modes | rms P N | peak P N | rms(P - mean) N "
          "| rms change | peak change | rms(P - mean) change | wall s |\n"
          "|---|---|---|---|---|---|---|---|---|---|---|\n");
  double r0 = 0, p0 = 0, d0 = 0, dt = 0;
  static const int order[4] = {3, 0, 1, 2}; /* finest first: its dt for all */
  double res[4][5];
  dyn_model_info inf[4];
  for (int c = 0; c < 4; c++) {
    int v = order[c];
    dyn_model_params p;
    dyn_model_params_default(&p);
    p.use_defects = 1;
    for (int j = 0; j < NW; j++) {
      p.wheel[j].num_polygons = 1;
      p.wheel[j].polygons[0] = (dyn_polygon){.order = 20, .amplitude_m = 0.02e-3};
    }
    if (v & 1) p.track.margin_m *= 2;
    if (v & 2) p.track.modes_per_spacing *= 2;
    p.dt_s = dt;
    trace t = {0};
    run_once(&p, dist, 10, &t, &inf[v], NULL);
    if (c == 0) dt = inf[v].dt_s;
    double mean = 0, d = 0;
    for (long i = 0; i < t.n; i++) mean += t.v[(size_t)i * NSIGNAL] / (double)t.n;
    for (long i = 0; i < t.n; i++) d += pow(t.v[(size_t)i * NSIGNAL] - mean, 2) / (double)t.n;
    stats(&t, 0, &res[v][0], &res[v][1]);
    res[v][2] = sqrt(d), res[v][3] = p.track.margin_m, res[v][4] = p.track.modes_per_spacing;
    free(t.v);
  }
  for (int v = 0; v < 4; v++) {
    if (v == 0) r0 = res[0][0], p0 = res[0][1], d0 = res[0][2];
    fprintf(o,
            "| %.0f | %.0f | %.2f | %d | %.1f | %.1f | %.1f | %+.3f %% | %+.3f %% | %+.3f %% | "
            "%.2f |\n",
            res[v][3], res[v][4], inf[v].beam_length_m, inf[v].n_modes, res[v][0], res[v][1],
            res[v][2], 100 * (res[v][0] / r0 - 1), 100 * (res[v][1] / p0 - 1),
            100 * (res[v][2] / d0 - 1), inf[v].wall_s);
  }
  fprintf(o, "\nAll four at dt = %.4g s (the automatic dt of the doubled-modes model).\n", dt);
}

/* The machine's 1, 5 and 15 min load averages (/proc/loadavg), or "?". */
static void load_average(char *buf, size_t n) {
  FILE *f = fopen("/proc/loadavg", "r");
  double a = 0, b = 0, c = 0;
  if (f && fscanf(f, "%lf %lf %lf", &a, &b, &c) == 3)
    snprintf(buf, n, "%.2f, %.2f, %.2f", a, b, c);
  else
    snprintf(buf, n, "?");
  if (f) fclose(f);
}

typedef struct bench_case {
  const char *name;
  int full;
  double run_in_m, distance_m;
} bench_case;

static const bench_case CASES[] = {{"smooth", 0, 10, 40},
                                   {"irregularity + 30 mm flat", 1, 10, 40},
                                   {"irregularity + 30 mm flat, case length", 1, 20, 100},
                                   {"motor car (traction, mesh), irregularity + 30 mm flat, case length", 2, 20, 100},
                                   {"flexible wheelsets, 6 modes per plane, irregularity + 30 mm flat, case length", 3, 20, 100},
                                   {"flexible wheelsets, 12 modes per plane, irregularity + 30 mm flat, case length", 4, 20, 100}};
#define NCASE ((int)(sizeof CASES / sizeof CASES[0]))

/* One table row: median of runs; the first run's trace dumped / compared. Returns dt. */
static double bench_row(FILE *o, const bench_case *c, int runs, FILE *fd, FILE *fr) {
  dyn_model_params p;
  case_params(c->full, &p);
  double w[100], u[100];
  dyn_model_info info;
  trace t = {0};
  for (int r = 0; r < runs; r++)
    w[r] = run_once(&p, c->distance_m, c->run_in_m, r == 0 ? &t : NULL, &info, &u[r]);
  double med = median(w, runs), cpu = median(u, runs);
  fprintf(o, "| %s | %.0f + %.0f | %.2f | %d | %d | %.3g | %ld | %.3f | %.3f | %.2f | %.0f |",
          c->name, c->run_in_m, c->distance_m, info.beam_length_m, info.n_modes, info.n_fasteners,
          info.dt_s, info.steps, med, cpu, 1 / med, 1 / (med * info.dt_s));
  if (fd) {
    fwrite(&t.n, sizeof t.n, 1, fd);
    fwrite(t.v, sizeof(double), (size_t)t.n * NSIGNAL, fd);
  }
  if (fr) {
    trace tr = {0};
    double rel[2];
    if (read_trace(fr, &tr) < 0)
      fprintf(o, " - | - |");
    else {
      compare(&tr, &t, rel);
      fprintf(o, " %.2e | %.2e |", rel[0], rel[1]);
    }
    free(tr.v);
  }
  fprintf(o, "\n");
  fflush(o);
  free(t.v);
  return info.dt_s;
}

int main(int argc, char **argv) {
  int runs = 3, conv = 0, only = -1;
  const char *out = NULL, *dump = NULL, *ref = NULL;
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--runs") && i + 1 < argc)
      runs = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--out") && i + 1 < argc)
      out = argv[++i];
    else if (!strcmp(argv[i], "--dump") && i + 1 < argc)
      dump = argv[++i];
    else if (!strcmp(argv[i], "--ref") && i + 1 < argc)
      ref = argv[++i];
    else if (!strcmp(argv[i], "--convergence"))
      conv = 1;
    else if (!strcmp(argv[i], "--only") && i + 1 < argc)
      only = atoi(argv[++i]);
    else {
      fprintf(stderr,
              "usage: bench_dyn [--runs N] [--only CASE] [--dump FILE] [--ref FILE] "
              "[--convergence] [--out FILE.md]\n");
      return 2;
    }
  }
  if (runs < 1 || runs > 100) runs = 3;
  FILE *o = out ? fopen(out, "w") : stdout;
  if (!o) return 1;
  FILE *fd = dump ? fopen(dump, "wb") : NULL, *fr = ref ? fopen(ref, "rb") : NULL;
  if ((dump && !fd) || (ref && !fr)) return 1;
  char load[64];
  load_average(load, sizeof load);
  fprintf(o, "# Dynamics benchmark: dyn_model_run wall time per simulated second\n\n");
  machine(o);
  fprintf(o, "- command: `");
  for (int i = 0; i < argc; i++) fprintf(o, "%s%s", i ? " " : "", argv[i]);
  fprintf(o, "` (tests/bench/dynamics.sh)\n");
  fprintf(o, "- load average before (1, 5, 15 min): %s\n", load);
  fprintf(o,
          "- full 3-D model (car body, 2 bogies, 4 wheelsets, 8 axle boxes x 2 x 21 rollers, two "
          "rails: vertical, lateral and torsion modes, fasteners, slabs), 300 km/h, output every "
          "step, one thread, median of %d runs\n\n",
          runs);
  fprintf(o,
          "| case | run-in + distance m | beam m | modes | fasteners | dt s | steps | wall s / "
          "simulated s | CPU s / simulated s | simulated / wall | steps / s |%s\n"
          "|---|---|---|---|---|---|---|---|---|---|---|%s\n",
          ref ? " max rel diff P | max rel diff bearing |" : "", ref ? "---|---|" : "");
  double dt_motor = 0;
  for (int c = 0; c < NCASE; c++)
    if (only < 0 || only == c) {
      double dt = bench_row(o, &CASES[c], runs, fd, fr);
      if (CASES[c].full == 2) dt_motor = dt;
    }
  load_average(load, sizeof load);
  fprintf(o,
          "\nmodes: all three families of both rails; fasteners: per rail. Load average after: "
          "%s.\n",
          load);
  if (dt_motor > 0) {
    dyn_model_params pm;
    case_params(2, &pm);
    double v = 300 / 3.6, fm = dyn_drive_mesh_hz(&pm.drive, v, pm.vehicle.wheel_radius_m);
    fprintf(o,
            "\nMotor car (issue 13): 8 more DOFs per wheelset; the gear mesh's own stability "
            "limit (the pinion on the mesh stiffness, 8.1e-5 s with loads/vehicles/motor.ini) "
            "is above the rail modes', which still set dt: %.1f steps per mesh period at "
            "%.0f Hz (300 km/h). Goal: simulated / wall >= 1 on one core.\n",
            1 / (fm * dt_motor), fm);
  }
  if (fd) fclose(fd);
  if (fr) {
    fclose(fr);
    fprintf(o,
            "\nmax rel diff: max over steps and wheels of |F_this - F_ref| / max |F_ref|, "
            "F_ref from `--dump` of the reference build (`%s`).\n",
            ref);
  }
  if (conv) convergence(o, 20);
  if (out) fclose(o);
  return 0;
}
