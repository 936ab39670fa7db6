/* Benchmark (not a test): steady block with flux, film and radiation — hotbox against
 * CalculiX 2.20 (SPOOLES and ITERATIVE CHOLESKY) on the same exported problem, in one
 * run, medians of N runs; writes a markdown report.
 *
 * usage: bench_fem_steady [--n NX,NY,NZ] [--runs N] [--spooles-runs N] [--work DIR]
 *                         [--out FILE.md] [--methods direct,amg] [--ccx 0|1]
 * --methods: hotbox's linear solvers to time (fem_steady_opts.method), each in the same
 * run; the ratio line is for the one [solver] method = auto picks at this size.
 * --ccx 0: no CalculiX runs (a size series of hotbox alone).
 * --csv FILE: append one line per method: nodes, stored entries, method, the median total
 *   less the median import (s): the part the two methods can differ in.
 * --fit FILE: no runs; fit the cost model's constants to such a file by least squares
 *   (GSL): direct t = C n^E (log-log), AMG t = A0 + A1 nnz; print them and the fit's
 *   residuals (tests/bench/fem_amg.sh).
 * (SPOOLES is some 20x slower than the other two: --spooles-runs 1 saves minutes and
 * does not change the ratio, which is against the fastest.)
 * Each hotbox repetition runs in a child process (import + problem + solve), so its peak
 * RSS is its own; ccx runs as a child the same way. */
#define _DEFAULT_SOURCE /* wait4 */
#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gsl/gsl_fit.h>

#include "fem/fem.h"
#include "mesh/mesh.h"
#include "bench_util.h"


typedef struct run {
  double t_import, t_pattern, t_assembly, t_analysis, t_factor, t_solve, t_total;
  double t_amg_setup, flops, nnz_l, nnz_a, imbalance, peak_mb;
  int iterations, factorizations, pcg, amg_setups, method;
} run;

static const double LX = 1.0, LY = 0.4, LZ = 0.4;


/* The benchmark problem: steel; flux in at xmin; film + radiation at xmax and ymax. */
static int setup(fem_problem *p, const mesh *m, hb_error *e) {
  fem_material steel = {46.6, 0, NULL, NULL, 7810, 475};
  HB_CALL(fem_set_material(p, 0, &steel, e));
  HB_CALL(fem_add_flux(p, mesh_find_surface(m, "xmin"), 2e4, NULL, NULL, e));
  const char *cooled[2] = {"xmax", "ymax"};
  for (int i = 0; i < 2; i++) {
    int s = mesh_find_surface(m, cooled[i]);
    HB_CALL(fem_add_film(p, s, 25.0, 293.15, NULL, NULL, e));
    HB_CALL(fem_add_radiation(p, s, 0.5, 293.15, e));
  }
  return HB_OK;
}

static int g_nx, g_ny, g_nz; /* block divisions, for node matching */

/* The importer numbers nodes in the order it meets them: put each imported node's value
 * at its mesh_block id, (k (ny+1) + j)(nx+1) + i, found from its coordinates. */
static void scatter_to_block(const mesh *m, const double *t, double *out) {
  const double *x = mesh_coords(m);
  for (hb_int n = 0; n < mesh_num_nodes(m); n++) {
    long i = lround(x[3 * n] / LX * g_nx), j = lround(x[3 * n + 1] / LY * g_ny),
         k = lround(x[3 * n + 2] / LZ * g_nz);
    out[(k * (g_ny + 1) + j) * (g_nx + 1) + i] = t[n];
  }
}

static void solve_once(const char *obj, int method, run *r, double *temp_out, hb_int nn) {
  hb_error e;
  mesh *m = NULL;
  fem_problem *p = NULL;
  double t0 = hb_time_s();
  mesh_import_opts io = {0};
  if (mesh_import(obj, &io, &m, &e) < 0) die(&e);
  r->t_import = hb_time_s() - t0;
  if (fem_problem_create(m, &p, &e) < 0 || setup(p, m, &e) < 0) die(&e);
  double *t = malloc((size_t)mesh_num_nodes(m) * sizeof *t);
  for (hb_int i = 0; i < mesh_num_nodes(m); i++) t[i] = 293.15;
  fem_stats st;
  fem_steady_opts so = {.method = method};
  if (fem_solve_steady(p, &so, t, &st, &e) < 0) die(&e);
  r->t_amg_setup = st.t_amg_setup_s;
  r->amg_setups = st.amg_setups;
  r->method = st.method_used;
  r->nnz_a = st.nnz_matrix;
  r->t_total = hb_time_s() - t0;
  r->t_pattern = st.t_pattern_s;
  r->t_assembly = st.t_assembly_s;
  r->t_analysis = st.t_analysis_s;
  r->t_factor = st.t_factor_s;
  r->t_solve = st.t_solve_s;
  r->flops = st.factor_flops;
  r->nnz_l = st.nnz_factor;
  r->imbalance = st.imbalance_rel;
  r->iterations = st.iterations;
  r->factorizations = st.factorizations;
  r->pcg = st.pcg_iterations;
  if (temp_out && mesh_num_nodes(m) == nn) scatter_to_block(m, t, temp_out);
  free(t);
  fem_problem_destroy(&p);
  mesh_destroy(&m);
}

/* Runs hotbox in a child; the run record (and, when temps, the field) come back by pipe. */
static run child_solve(const char *obj, int method, double *temps, hb_int nn) {
  int fd[2];
  run r = {0};
  if (pipe(fd) != 0) exit(1);
  pid_t pid = fork();
  if (pid == 0) {
    close(fd[0]);
    double *t = temps ? malloc((size_t)nn * sizeof *t) : NULL;
    solve_once(obj, method, &r, t, nn);
    r.peak_mb = hb_peak_rss_bytes() / 1048576.0;
    pipe_write_all(fd[1], &r, sizeof r);
    if (t) pipe_write_all(fd[1], t, (size_t)nn * sizeof *t);
    _exit(0);
  }
  close(fd[1]);
  pipe_read_all(fd[0], &r, sizeof r);
  if (temps) pipe_read_all(fd[0], temps, (size_t)nn * sizeof *temps);
  close(fd[0]);
  int status;
  waitpid(pid, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status)) exit(1);
  return r;
}

/* Median over runs of the double member at byte offset off. */
static double median_of(const run *runs, int n, size_t off) {
  double v[64];
  for (int i = 0; i < n; i++) memcpy(&v[i], (const char *)&runs[i] + off, sizeof(double));
  return median(v, n);
}
#define MED(field) median_of(runs, nruns, offsetof(run, field))

/* What limits the ratio, from the measured phases (generated, so it follows the numbers). */
static void limits(FILE *f, const run *runs, int nruns, double t_hb, double best) {
  double fac = MED(t_factor), ana = MED(t_analysis), imp = MED(t_import);
  double gf = runs[0].flops / fac / runs[0].factorizations / 1e9;
  fprintf(f, "\n## What limits the direct path\n\n");
  fprintf(f, "- Numeric factorisation is %.0f %% of hotbox's time: %.3g flop (CHOLMOD's count for "
             "the METIS ordering; AMD needs about 3x more) at %.1f GFlop/s on %d OpenBLAS "
             "threads, a fraction of the two cores' AVX2-FMA peak (16 flop/cycle/core, about "
             "80-100 GFlop/s) that is typical of supernodal Cholesky on a 3-D grid, whose "
             "many small supernodes keep BLAS-3 kernels short.\n",
          100 * fac / t_hb, runs[0].flops, gf, openblas_get_num_threads());
  fprintf(f, "- Symbolic analysis (METIS nested dissection of the 27-point graph) takes %.2f s "
             "and the OBJ import through assimp %.2f s: together %.0f %% of the time. Even with "
             "a free factorisation the ratio would be %.2f.\n",
          ana, imp, 100 * (ana + imp) / t_hb, (t_hb - fac) / best);
  fprintf(f, "- ccx's ITERATIVE CHOLESKY is PCG with an incomplete Cholesky preconditioner: its "
             "cost grows like n^(4/3) on a well-conditioned 3-D block, a direct factorisation's "
             "like n^2, so on one solve of a mesh this size on 2 cores the iterative solver is "
             "ahead. hotbox keeps the direct factor because later runs reuse it: a steady "
             "Newton solve needs %d factorisation(s) for %d iterations, a transient run one per "
             "Jacobian update of many steps, and the stiff surface pairs (bonded interfaces, "
             "h up to 1e8 W/m2K) degrade incomplete-Cholesky PCG but not a direct solve.\n",
          runs[0].factorizations, runs[0].iterations);
  fprintf(f, "- Memory: the factor holds %.3g nonzeros (%.0f MB as doubles), most of hotbox's "
             "peak RSS.\n", runs[0].nnz_l, runs[0].nnz_l * 8 / 1048576.0);
  (void)best;
}

static const char *method_name(int m) { return m == FEM_METHOD_AMG ? "amg" : "direct"; }

/* The phases table, one column per timed method. */
static void phases(FILE *f, run runs[][64], const int *methods, int nm, int nruns) {
  fprintf(f, "\n## hotbox (import + problem + steady Newton solve)\n\n| phase (median s) |");
  for (int k = 0; k < nm; k++) fprintf(f, " %s |", method_name(methods[k]));
  fprintf(f, "\n|---|");
  for (int k = 0; k < nm; k++) fprintf(f, "---|");
  static const struct { const char *name; size_t off; } rows[] = {
      {"import (assimp OBJ, merge)", offsetof(run, t_import)},
      {"sparsity pattern", offsetof(run, t_pattern)},
      {"assembly", offsetof(run, t_assembly)},
      {"symbolic analysis", offsetof(run, t_analysis)},
      {"numeric factorisation", offsetof(run, t_factor)},
      {"AMG setup (BoomerAMG)", offsetof(run, t_amg_setup)},
      {"solves (incl. PCG)", offsetof(run, t_solve)},
      {"**total**", offsetof(run, t_total)},
      {"peak RSS (MB)", offsetof(run, peak_mb)}};
  for (size_t r = 0; r < sizeof rows / sizeof *rows; r++) {
    fprintf(f, "\n| %s |", rows[r].name);
    for (int k = 0; k < nm; k++) fprintf(f, " %.3f |", median_of(runs[k], nruns, rows[r].off));
  }
  fprintf(f, "\n\n");
  for (int k = 0; k < nm; k++) {
    const run *r0 = &runs[k][0];
    fprintf(f, "- %s: Newton iterations %d, factorisations %d, AMG setups %d, PCG iterations "
               "%d; energy imbalance %.2e", method_name(methods[k]), r0->iterations,
            r0->factorizations, r0->amg_setups, r0->pcg, r0->imbalance);
    if (r0->factorizations)
      fprintf(f, "; nnz(L) %.3g; factorisation %.3g flop (CHOLMOD's count) -> %.1f GFlop/s",
              r0->nnz_l, r0->flops,
              r0->flops / median_of(runs[k], nruns, offsetof(run, t_factor)) /
                  r0->factorizations / 1e9);
    fprintf(f, ".\n");
  }
}

static int parse_methods(const char *v, int *methods) {
  int n = 0;
  char buf[64];
  snprintf(buf, sizeof buf, "%s", v);
  for (char *save = NULL, *t = strtok_r(buf, ",", &save); t && n < 3; t = strtok_r(NULL, ",", &save))
    methods[n++] = !strcmp(t, "amg") ? FEM_METHOD_AMG : FEM_METHOD_DIRECT;
  return n;
}

/* --fit: the cost model's constants from a --csv file. */
static int fit(const char *path, FILE *f) {
  FILE *in = fopen(path, "r");
  if (!in) {
    fprintf(stderr, "bench_fem_steady: cannot open %s\n", path);
    return 1;
  }
  double ln_n[64], ln_t[64], nz[64], ta[64], n, nnz, t;
  int nd = 0, na = 0;
  char m[16];
  while (fscanf(in, "%lf,%lf,%15[a-z],%lf\n", &n, &nnz, m, &t) == 4) {
    if (!strcmp(m, "direct") && nd < 64) ln_n[nd] = log(n), ln_t[nd++] = log(t);
    if (!strcmp(m, "amg") && na < 64) nz[na] = nnz, ta[na++] = t;
  }
  fclose(in);
  if (nd < 2 || na < 2) {
    fprintf(stderr, "bench_fem_steady: %s: need two sizes of each method\n", path);
    return 1;
  }
  double c0, c1, cov00, cov01, cov11, ssd, ssa, a0, a1;
  gsl_fit_linear(ln_n, 1, ln_t, 1, (size_t)nd, &c0, &c1, &cov00, &cov01, &cov11, &ssd);
  double sd_e = sqrt(cov11);
  gsl_fit_linear(nz, 1, ta, 1, (size_t)na, &a0, &a1, &cov00, &cov01, &cov11, &ssa);
  fprintf(f, "- direct: t = %.3g n^%.3f s (exponent +- %.3f; rms log residual %.3f over %d "
             "sizes)\n", exp(c0), c1, sd_e, sqrt(ssd / nd), nd);
  fprintf(f, "- AMG: t = %.3g + %.3g nnz s (rms residual %.3f s over %d sizes)\n", a0, a1,
          sqrt(ssa / na), na);
  return 0;
}

int main(int argc, char **argv) {
  for (int i = 1; i + 1 < argc; i++)
    if (!strcmp(argv[i], "--fit")) return fit(argv[i + 1], stdout);
  int nx = 100, ny = 40, nz = 40, nruns = 3, spooles_runs = 3, with_ccx = 1;
  int methods[3] = {FEM_METHOD_DIRECT, FEM_METHOD_AMG}, nm = fem_amg_available() ? 2 : 1;
  const char *work = "/tmp/hotbox_bench_fem", *out = "results/bench/fem-steady.md", *csv = NULL;
  const char *methods_arg = nm == 2 ? "direct,amg" : "direct";
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!strcmp(argv[i], "--n")) sscanf(argv[i + 1], "%d,%d,%d", &nx, &ny, &nz);
    else if (!strcmp(argv[i], "--runs")) nruns = atoi(argv[i + 1]);
    else if (!strcmp(argv[i], "--spooles-runs")) spooles_runs = atoi(argv[i + 1]);
    else if (!strcmp(argv[i], "--work")) work = argv[i + 1];
    else if (!strcmp(argv[i], "--out")) out = argv[i + 1];
    else if (!strcmp(argv[i], "--ccx")) with_ccx = atoi(argv[i + 1]);
    else if (!strcmp(argv[i], "--csv")) csv = argv[i + 1];
    else if (!strcmp(argv[i], "--methods")) nm = parse_methods(methods_arg = argv[i + 1], methods);
  }
  if (nruns < 1 || nruns > 64) nruns = 3;
  if (spooles_runs < 1 || spooles_runs > 64) spooles_runs = nruns;
  g_nx = nx, g_ny = ny, g_nz = nz;
  hb_error e;
  mesh *m = NULL;
  fem_problem *p = NULL;
  char obj[600];
  if (hb_mkdir_p(work, &e) < 0) die(&e);
  snprintf(obj, sizeof obj, "%s/block.obj", work);
  if (mesh_block(nx, ny, nz, LX, LY, LZ, &m, &e) < 0 || mesh_write_obj(m, obj, &e) < 0) die(&e);
  hb_int nn = mesh_num_nodes(m), nc = mesh_num_cells(m);
  if (fem_problem_create(m, &p, &e) < 0 || setup(p, m, &e) < 0) die(&e);
  static const char *const jobs[2] = {"spooles", "itchol"};
  for (int s = 0; with_ccx && s < 2; s++) {
    char inp[700];
    snprintf(inp, sizeof inp, "%s/%s.inp", work, jobs[s]);
    fem_ccx_opts co = {.solver = s ? FEM_CCX_ITERATIVE_CHOLESKY : FEM_CCX_SPOOLES, .t_init_k = 293.15};
    if (fem_write_ccx_opts(p, inp, &co, &e) < 0) die(&e);
  }
  fem_problem_destroy(&p);
  mesh_destroy(&m);

  static run runs[3][64];
  double *temps = malloc((size_t)nn * sizeof *temps), *t_amg = malloc((size_t)nn * sizeof *t_amg);
  double t_hb[3], d_amg = -1;
  for (int k = 0; k < nm; k++) {
    double *keep = methods[k] == FEM_METHOD_AMG ? t_amg : temps;
    for (int i = 0; i < nruns; i++) {
      runs[k][i] = child_solve(obj, methods[k], i == 0 ? keep : NULL, nn);
      fprintf(stderr, "hotbox %s run %d: %.3f s\n", method_name(methods[k]), i + 1,
              runs[k][i].t_total);
    }
    t_hb[k] = median_of(runs[k], nruns, offsetof(run, t_total));
  }
  FILE *fc = csv ? fopen(csv, "a") : NULL;
  for (int k = 0; fc && k < nm; k++)
    fprintf(fc, "%lld,%.0f,%s,%.4f\n", (long long)nn, runs[k][0].nnz_a, method_name(methods[k]),
            t_hb[k] - median_of(runs[k], nruns, offsetof(run, t_import)));
  if (fc) fclose(fc);
  if (nm == 2) {
    d_amg = 0;
    for (hb_int i = 0; i < nn; i++) d_amg = fmax(d_amg, fabs(t_amg[i] - temps[i]));
  }
  fem_cost cost = fem_method_cost((double)nn, runs[0][0].nnz_a, 1);
  int pick = 0;
  for (int k = 0; k < nm; k++)
    if (methods[k] == cost.method) pick = k;
  double ccx_t[2][64], ccx_mb[2][64], ccx_diff[2], t_cc[2] = {INFINITY, INFINITY};
  for (int s = 0; with_ccx && s < 2; s++) {
    for (int i = 0; i < (s ? nruns : spooles_runs); i++) {
      ccx_t[s][i] = run_ccx(work, jobs[s], &ccx_mb[s][i]);
      fprintf(stderr, "ccx %s run %d: %.3f s\n", jobs[s], i + 1, ccx_t[s][i]);
    }
    ccx_diff[s] = ccx_max_diff(work, jobs[s], temps, nn);
    t_cc[s] = median(ccx_t[s], s ? nruns : spooles_runs);
  }
  double best = t_cc[0] < t_cc[1] ? t_cc[0] : t_cc[1];
  hb_out o;
  if (hb_out_open(&o, out, &e) < 0) die(&e);
  FILE *f = o.f;
  fprintf(f, "# Steady FE benchmark: hotbox%s\n\n", with_ccx ? " vs CalculiX" : "");
  fprintf(f, "Block %dx%dx%d = %lld hexahedra, %lld nodes, %.1f x %.1f x %.1f m steel; flux "
             "20 kW/m² in at xmin; film 25 W/m²K + radiation (ε 0.5) to 20 °C at xmax and ymax.\n\n",
          nx, ny, nz, (long long)nc, (long long)nn, LX, LY, LZ);
  fprintf(f, "Command: `build/bench_fem_steady --n %d,%d,%d --runs %d --spooles-runs %d "
             "--methods %s --ccx %d`. Medians of %d runs (SPOOLES: %d), each in its own "
             "process.\n\n", nx, ny, nz, nruns, spooles_runs, methods_arg, with_ccx, nruns,
          spooles_runs);
  machine(f);
  phases(f, runs, methods, nm, nruns);
  if (d_amg >= 0) fprintf(f, "- max |T_amg - T_direct| = %.2e K.\n", d_amg);
  fprintf(f, "- [solver] method = auto's cost model (fem_method_cost, one solve): direct %.2f s, "
             "AMG %.2f s -> %s.\n", cost.direct_s, cost.amg_s, method_name(cost.method));
  if (with_ccx) {
    fprintf(f, "\n## CalculiX 2.20 on the exported deck (`hotbox export-ccx`)\n\n");
    fprintf(f, "| solver | median wall s | peak RSS MB | max |T_ccx - T_hotbox| K |\n|---|---|---|---|\n");
    for (int s = 0; s < 2; s++)
      fprintf(f, "| %s | %.3f | %.0f | %.2e |\n", s ? "ITERATIVE CHOLESKY" : "SPOOLES", t_cc[s],
              median(ccx_mb[s], s ? nruns : spooles_runs), ccx_diff[s]);
    for (int k = 0; k < nm; k++)
      fprintf(f, "\nhotbox %s / ccx-fastest = %.3f; peak memory %s / ccx-fastest = %.2f\n",
              method_name(methods[k]), t_hb[k] / best, method_name(methods[k]),
              median_of(runs[k], nruns, offsetof(run, peak_mb)) /
                  median(ccx_mb[t_cc[0] < t_cc[1] ? 0 : 1], t_cc[0] < t_cc[1] ? spooles_runs : nruns));
    fprintf(f, "\n**Ratio hotbox / ccx-fastest = %.3f** (goal <= 0.5; hotbox with method = auto, "
               "which picks %s here).\n", t_hb[pick] / best, method_name(methods[pick]));
    if (methods[0] == FEM_METHOD_DIRECT) limits(f, runs[0], nruns, t_hb[0], best);
  }
  free(temps), free(t_amg);
  if (hb_out_commit(&o, &e) < 0) die(&e);
  for (int k = 0; k < nm; k++)
    printf("%s: hotbox %s %.3f s (ccx best %.3f s)\n", out, method_name(methods[k]), t_hb[k], best);
  return 0;
}
