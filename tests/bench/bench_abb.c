/* Benchmark (not a test): the ABB mesh generator and the ABB smoke case per level, and
 * the smoke case against CalculiX 2.20. ccx cannot express hotbox's gap pairs (its
 * *CONTACT PAIR + *GAP CONDUCTANCE turns the step into a static analysis), so the
 * comparison runs a bonded variant: every pair of cases/abb_smoke.ini made bonded
 * (hotbox: conductance 1e8 W/m2K within g_max; ccx: *TIE within the same tolerance).
 *
 * usage: bench_abb [--levels coarse,medium,fine] [--ccx-levels coarse,medium] [--runs N]
 *                  [--spooles-runs N] [--src DIR] [--work DIR] [--out FILE.md]
 *                  [--method direct|amg|auto]
 * --method: hotbox's [solver] method for every solve (default: the cases' own).
 * Each hotbox solve runs in its own child process (peak RSS is its own). */
#define _DEFAULT_SOURCE /* wait4 */
#include <stddef.h>

#include "bench_util.h"
#include "case/case.h"
#include "fem/fem.h"
#include "mesh/mesh.h"

typedef struct solve_run {
  double t_generate, t_assembly, t_analysis, t_factor, t_solve, t_total, peak_mb;
  double imbalance, flops, t_amg_setup;
  int iterations, factorizations, pairs, pcg;
  long long nodes, cells;
} solve_run;

static const char *g_method; /* --method (NULL: the case's) */

/* One smoke-case solve at level; temps (nodes) back through the pipe when wanted. */
static void solve_case(const char *case_path, const char *level, solve_run *r, double **temps) {
  hb_error e;
  case_def *cd = NULL;
  char set[64];
  snprintf(set, sizeof set, "case.mesh_level=%s", level);
  char method[64];
  snprintf(method, sizeof method, "solver.method=%s", g_method ? g_method : "");
  const char *sets[2] = {set, method};
  double t0 = hb_time_s();
  if (case_load(case_path, g_method ? 2 : 1, sets, &cd, &e) < 0) die(&e);
  const mesh *m = case_mesh(cd);
  hb_int n = mesh_num_nodes(m);
  double *t = malloc((size_t)n * sizeof *t);
  for (hb_int i = 0; i < n; i++) t[i] = case_initial_temp_k(cd);
  fem_stats st;
  fem_steady_opts o = *case_steady_opts(cd);
  o.verbose = 0;
  if (fem_solve_steady(case_problem(cd), &o, t, &st, &e) < 0) die(&e);
  *r = (solve_run){.t_generate = case_import_s(cd), .t_assembly = st.t_assembly_s,
                   .t_analysis = st.t_analysis_s, .t_factor = st.t_factor_s,
                   .t_solve = st.t_solve_s, .t_total = hb_time_s() - t0,
                   .imbalance = st.imbalance_rel, .flops = st.factor_flops,
                   .iterations = st.iterations, .factorizations = st.factorizations,
                   .t_amg_setup = st.t_amg_setup_s, .pcg = st.pcg_iterations,
                   .pairs = fem_num_pairs(case_problem(cd)), .nodes = n,
                   .cells = mesh_num_cells(m)};
  if (temps) *temps = t;
  else free(t);
  case_destroy(&cd);
}

static solve_run child_solve(const char *case_path, const char *level, double **temps) {
  int fd[2];
  solve_run r = {0};
  if (pipe(fd) != 0) exit(1);
  pid_t pid = fork();
  if (pid == 0) {
    close(fd[0]);
    double *t = NULL;
    solve_case(case_path, level, &r, temps ? &t : NULL);
    r.peak_mb = hb_peak_rss_bytes() / 1048576.0;
    pipe_write_all(fd[1], &r, sizeof r);
    if (t) pipe_write_all(fd[1], t, (size_t)r.nodes * sizeof *t);
    _exit(0);
  }
  close(fd[1]);
  pipe_read_all(fd[0], &r, sizeof r);
  if (temps) {
    *temps = malloc((size_t)r.nodes * sizeof **temps);
    if (!*temps) exit(1);
    pipe_read_all(fd[0], *temps, (size_t)r.nodes * sizeof **temps);
  }
  close(fd[0]);
  int status;
  waitpid(pid, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status)) exit(1);
  return r;
}

/* The bonded variant of the smoke case in work/: gap pairs made bonded (medium -> kind =
 * bonded, g_min dropped), paths made absolute. */
static void write_bonded_case(const char *src, const char *work, char *out, size_t n) {
  char in[4200], line[1024];
  snprintf(in, sizeof in, "%s/cases/abb_smoke.ini", src);
  snprintf(out, n, "%s/abb_bonded.ini", work);
  FILE *f = fopen(in, "r"), *g = fopen(out, "w");
  if (!f || !g) exit(1);
  while (fgets(line, sizeof line, f)) {
    if (!strncmp(line, "medium", 6)) fputs("kind = bonded\n", g);
    else if (!strncmp(line, "g_min_m", 7)) continue;
    else if (!strncmp(line, "mesh =", 6)) fprintf(g, "mesh = %s/mesh/abb.ini\n", src);
    else if (!strncmp(line, "materials_dir", 13)) fprintf(g, "materials_dir = %s/materials\n", src);
    else if (!strncmp(line, "name =", 6)) fputs("name = abb_bonded\n", g);
    else fputs(line, g);
  }
  fclose(f);
  fclose(g);
}

/* Generation alone (parameters + mesh + probes), median of runs. */
static double time_generate(const char *src, int level, int runs, long long *cells) {
  char path[4200];
  snprintf(path, sizeof path, "%s/mesh/abb.ini", src);
  double t[64];
  hb_error e;
  for (int i = 0; i < runs; i++) {
    mesh_abb_params p;
    mesh *m = NULL;
    mesh_probe *pr = NULL;
    int np;
    double t0 = hb_time_s();
    if (mesh_abb_params_load(path, 0, NULL, &p, &e) < 0 ||
        mesh_abb_generate(&p, level, &m, &pr, &np, &e) < 0)
      die(&e);
    t[i] = hb_time_s() - t0;
    *cells = mesh_num_cells(m);
    free(pr);
    mesh_destroy(&m);
  }
  return median(t, runs);
}

#define MED(arr, field, n) med_field(arr, n, offsetof(solve_run, field))
static double med_field(const solve_run *r, int n, size_t off) {
  double v[64];
  for (int i = 0; i < n; i++) memcpy(&v[i], (const char *)&r[i] + off, sizeof(double));
  return median(v, n);
}

static int in_list(const char *list, const char *name) {
  char buf[256];
  snprintf(buf, sizeof buf, ",%s,", list);
  char key[64];
  snprintf(key, sizeof key, ",%s,", name);
  return strstr(buf, key) != NULL;
}

/* ccx on the bonded variant at one level: both solvers, hotbox's field to compare. */
static void ccx_level(FILE *o, const char *bonded, const char *work, const char *level,
                      int runs, int spooles_runs) {
  double *temps = NULL;
  solve_run hb[64];
  for (int i = 0; i < runs; i++) hb[i] = child_solve(bonded, level, i == 0 ? &temps : NULL);
  double t_hb = MED(hb, t_total, runs);
  hb_error e;
  case_def *cd = NULL;
  char set[64];
  snprintf(set, sizeof set, "case.mesh_level=%s", level);
  const char *sets[1] = {set};
  if (case_load(bonded, 1, sets, &cd, &e) < 0) die(&e);
  static const char *const jobs[2] = {"spooles", "itchol"};
  double best = 1e300, tc[2], mb[2], diff[2];
  for (int s = 0; s < 2; s++) {
    char inp[4300], job[64];
    snprintf(job, sizeof job, "%s_%s", jobs[s], level);
    snprintf(inp, sizeof inp, "%s/%s.inp", work, job);
    fem_ccx_opts co = {.solver = s ? FEM_CCX_ITERATIVE_CHOLESKY : FEM_CCX_SPOOLES,
                       .t_init_k = case_initial_temp_k(cd)};
    if (fem_write_ccx_opts(case_problem(cd), inp, &co, &e) < 0) die(&e);
    int n = s ? runs : spooles_runs;
    double t[64], m[64];
    for (int i = 0; i < n; i++) {
      t[i] = run_ccx(work, job, &m[i]);
      fprintf(stderr, "  ccx %s %s run %d: %.2f s\n", jobs[s], level, i + 1, t[i]);
    }
    tc[s] = median(t, n);
    mb[s] = median(m, n);
    diff[s] = ccx_max_diff(work, job, temps, hb[0].nodes);
    if (tc[s] < best) best = tc[s];
  }
  fprintf(o, "| %s | %.2f | %.0f | %.2f (%d run%s) | %.0f | %.2f | %.0f | %.3g | **%.2f** |\n",
          level, t_hb, MED(hb, peak_mb, runs), tc[0], spooles_runs, spooles_runs > 1 ? "s" : "",
          mb[0], tc[1], mb[1], diff[0] > diff[1] ? diff[0] : diff[1], t_hb / best);
  fprintf(stderr, "%s: hotbox %.2f s, ccx best %.2f s, ratio %.2f\n", level, t_hb, best,
          t_hb / best);
  case_destroy(&cd);
  free(temps);
}

int main(int argc, char **argv) {
  const char *levels = "coarse,medium,fine", *ccx_levels = "coarse,medium", *src = ".";
  const char *work = "/tmp/hotbox_bench_abb", *out = "results/bench/mesh.md";
  int runs = 3, spooles_runs = 1;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!strcmp(argv[i], "--levels")) levels = argv[i + 1];
    else if (!strcmp(argv[i], "--ccx-levels")) ccx_levels = argv[i + 1];
    else if (!strcmp(argv[i], "--runs")) runs = atoi(argv[i + 1]);
    else if (!strcmp(argv[i], "--spooles-runs")) spooles_runs = atoi(argv[i + 1]);
    else if (!strcmp(argv[i], "--src")) src = argv[i + 1];
    else if (!strcmp(argv[i], "--work")) work = argv[i + 1];
    else if (!strcmp(argv[i], "--out")) out = argv[i + 1];
    else if (!strcmp(argv[i], "--method")) g_method = argv[i + 1];
  }
  if (runs < 1 || runs > 64) runs = 3;
  if (spooles_runs < 1 || spooles_runs > 64) spooles_runs = 1;
  hb_error e;
  if (hb_mkdir_p(work, &e) < 0) die(&e);
  char smoke[4200], bonded[4300];
  snprintf(smoke, sizeof smoke, "%s/cases/abb_smoke.ini", src);
  write_bonded_case(src, work, bonded, sizeof bonded);
  hb_out o;
  if (hb_out_open(&o, out, &e) < 0) die(&e);
  FILE *f = o.f;
  fprintf(f, "# ABB mesh benchmark: generation, smoke-case solve, CalculiX\n\n");
  fprintf(f, "Command: `tests/bench/mesh.sh` (runs `build/bench_abb --levels %s --ccx-levels %s "
             "--runs %d --spooles-runs %d%s%s`). Medians of %d runs; each solve in its own "
             "process.\n\n",
          levels, ccx_levels, runs, spooles_runs, g_method ? " --method " : "",
          g_method ? g_method : "", runs);
  machine(f);
  fprintf(f, "\n## Generation and the smoke case (`cases/abb_smoke.ini`, gap + bonded pairs)\n\n");
  fprintf(f, "| level | cells | nodes | generate s | assembly s | analysis s | factorisation s | "
             "AMG setup s | solves s | total s | Newton it. | PCG it. | factor GFlop | peak RSS "
             "MB | imbalance |\n");
  fprintf(f, "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  double lv_n[MESH_ABB_NUM_LEVELS], lv_t[MESH_ABB_NUM_LEVELS];
  const char *lv_name[MESH_ABB_NUM_LEVELS];
  int nlv = 0;
  for (int l = 0; l < MESH_ABB_NUM_LEVELS; l++) {
    const char *name = mesh_abb_level_name(l);
    if (!in_list(levels, name)) continue;
    long long cells;
    double tg = time_generate(src, l, runs, &cells);
    solve_run r[64];
    for (int i = 0; i < runs; i++) {
      r[i] = child_solve(smoke, name, NULL);
      fprintf(stderr, "  smoke %s run %d: %.2f s\n", name, i + 1, r[i].t_total);
    }
    fprintf(f, "| %s | %lld | %lld | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %d | %d | "
               "%.1f | %.0f | %.1e |\n",
            name, cells, r[0].nodes, tg, MED(r, t_assembly, runs), MED(r, t_analysis, runs),
            MED(r, t_factor, runs), MED(r, t_amg_setup, runs), MED(r, t_solve, runs),
            MED(r, t_total, runs), r[0].iterations, r[0].pcg, r[0].flops / 1e9,
            MED(r, peak_mb, runs), r[0].imbalance);
    lv_n[nlv] = (double)r[0].nodes, lv_t[nlv] = MED(r, t_total, runs), lv_name[nlv++] = name;
  }
  /* cost ~ n^p between consecutive levels */
  for (int k = 1; k < nlv; k++)
    fprintf(f, "%sgrowth exponent %s -> %s: total ~ nodes^%.2f", k == 1 ? "\n" : "; ",
            lv_name[k - 1], lv_name[k], log(lv_t[k] / lv_t[k - 1]) / log(lv_n[k] / lv_n[k - 1]));
  if (nlv > 1) fprintf(f, ".\n");
  fprintf(f, "\n'total' is the whole case: parameters, generation, pair search, sparsity "
             "pattern, assembly, analysis, factorisation, Newton/PCG solves, energy balance.\n");
  fprintf(f, "\n## Bonded variant: hotbox against CalculiX 2.20\n\n");
  fprintf(f, "| level | hotbox s | hotbox MB | ccx SPOOLES s | MB | ccx ITERATIVE CHOLESKY s | MB "
             "| max abs(T_ccx - T_hotbox) K | ratio hotbox / ccx-fastest |\n");
  fprintf(f, "|---|---|---|---|---|---|---|---|---|\n");
  for (int l = 0; l < MESH_ABB_NUM_LEVELS; l++)
    if (in_list(ccx_levels, mesh_abb_level_name(l)))
      ccx_level(f, bonded, work, mesh_abb_level_name(l), runs, spooles_runs);
  if (hb_out_commit(&o, &e) < 0) die(&e);
  printf("wrote %s\n", out);
  return 0;
}
