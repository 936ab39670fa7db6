/* Benchmark (not a test): OBJ import time per million cells (issue 14, lever 4). Structured
 * blocks of four sizes (one part) and the ABB mesh at its three levels (13 parts, nodes
 * merged per part) are written as OBJ in the import convention (mesh_write_obj), then
 * imported by mesh_import (assimp, the index check, the merge, mesh_check) --runs times
 * each, every import in its own child process, so that its peak RSS is its own. The cost
 * per million cells is the slope of a least-squares line (GSL) through the medians.
 *
 * usage: bench_import [--runs N] [--work DIR] [--out FILE.md] */
#define _DEFAULT_SOURCE /* wait4 */
#include <gsl/gsl_fit.h>
#include <sys/stat.h>

#include "bench_util.h"
#include "mesh/mesh.h"

typedef struct size_case {
  const char *name;
  int block[3]; /* block cells per axis; 0: an ABB level */
  int level;
} size_case;

static const size_case CASES[] = {
    {"block 40x16x16", {40, 16, 16}, 0},   {"block 100x40x40", {100, 40, 40}, 0},
    {"block 160x64x64", {160, 64, 64}, 0}, {"block 200x80x80", {200, 80, 80}, 0},
    {"ABB coarse", {0}, MESH_ABB_COARSE},  {"ABB medium", {0}, MESH_ABB_MEDIUM},
    {"ABB fine", {0}, MESH_ABB_FINE},
};
#define NCASES ((int)(sizeof CASES / sizeof CASES[0]))
#define MAXRUNS 9

static long long write_case(const size_case *c, const char *path) {
  hb_error e;
  mesh *m = NULL;
  if (c->block[0]) {
    const int *b = c->block;
    if (mesh_block(b[0], b[1], b[2], b[0] * 0.01, b[1] * 0.01, b[2] * 0.01, &m, &e) < 0) die(&e);
  } else {
    mesh_abb_params p;
    mesh_probe *pr = NULL;
    int npr = 0;
    if (mesh_abb_params_load(NULL, 0, NULL, &p, &e) < 0) die(&e);
    if (mesh_abb_generate(&p, c->level, &m, &pr, &npr, &e) < 0) die(&e);
    free(pr);
  }
  long long cells = mesh_num_cells(m);
  if (mesh_write_obj(m, path, &e) < 0) die(&e);
  mesh_destroy(&m);
  return cells;
}

/* One import in a child: wall seconds (through a pipe) and the child's peak RSS (MB). */
static double import_once(const char *path, double *peak_mb) {
  int fd[2];
  if (pipe(fd) != 0) exit(1);
  pid_t pid = fork();
  if (pid == 0) {
    close(fd[0]);
    hb_error e;
    mesh *m = NULL;
    mesh_import_opts o = {0};
    double t0 = hb_time_s();
    if (mesh_import(path, &o, &m, &e) < 0) die(&e);
    double t = hb_time_s() - t0;
    pipe_write_all(fd[1], &t, sizeof t);
    mesh_destroy(&m);
    _exit(0);
  }
  close(fd[1]);
  double t = 0;
  pipe_read_all(fd[0], &t, sizeof t);
  close(fd[0]);
  int status;
  struct rusage ru;
  wait4(pid, &status, 0, &ru);
  if (!WIFEXITED(status) || WEXITSTATUS(status)) exit(1);
  *peak_mb = ru.ru_maxrss / 1024.0;
  return t;
}

int main(int argc, char **argv) {
  int runs = 3;
  const char *work = "/tmp/hotbox_bench_import", *out = "results/bench/mesh-import.md";
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--runs") && i + 1 < argc)
      runs = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--work") && i + 1 < argc)
      work = argv[++i];
    else if (!strcmp(argv[i], "--out") && i + 1 < argc)
      out = argv[++i];
    else {
      fprintf(stderr, "usage: bench_import [--runs N] [--work DIR] [--out FILE.md]\n");
      return 2;
    }
  }
  if (runs < 1 || runs > MAXRUNS) runs = 3;
  mkdir(work, 0755);
  double cells_m[NCASES], med[NCASES], peak[NCASES], mb[NCASES], all[NCASES][MAXRUNS];
  for (int k = 0; k < NCASES; k++) {
    char path[600];
    snprintf(path, sizeof path, "%s/case%d.obj", work, k);
    cells_m[k] = write_case(&CASES[k], path) / 1e6;
    struct stat st;
    mb[k] = stat(path, &st) == 0 ? st.st_size / 1048576.0 : 0;
    double t[MAXRUNS], pk[MAXRUNS];
    for (int r = 0; r < runs; r++) all[k][r] = t[r] = import_once(path, &pk[r]);
    med[k] = median(t, runs);
    peak[k] = median(pk, runs);
    remove(path);
    fprintf(stderr, "bench_import: %s: %.3f s\n", CASES[k].name, med[k]);
  }
  /* t = a + b cells, separately for the one-part blocks and the 13-part ABB */
  double fit[2][2], cov00, cov01, cov11, ss;
  gsl_fit_linear(cells_m, 1, med, 1, 4, &fit[0][0], &fit[0][1], &cov00, &cov01, &cov11, &ss);
  gsl_fit_linear(cells_m + 4, 1, med + 4, 1, 3, &fit[1][0], &fit[1][1], &cov00, &cov01, &cov11,
                 &ss);
  char tmp[700];
  snprintf(tmp, sizeof tmp, "%s.tmp", out);
  FILE *f = fopen(tmp, "w");
  if (!f) return 1;
  fprintf(f, "# OBJ import time per million cells (issue 14, lever 4)\n\n");
  fprintf(f, "- command: `tests/bench/import.sh` (`bench_import --runs %d`), medians of %d "
             "imports, each in its own process\n", runs, runs);
  machine(f);
  fprintf(f, "- what is timed: `mesh_import` of an OBJ written by `mesh_write_obj` (assimp's "
             "read, hotbox's index check, the node merge, mesh_check); OMP_NUM_THREADS=%s\n\n",
          getenv("OMP_NUM_THREADS") ? getenv("OMP_NUM_THREADS") : "unset");
  fprintf(f, "| mesh | cells | OBJ MB | import s (median) | runs s | s per million cells | "
             "peak RSS MB |\n|---|---|---|---|---|---|---|\n");
  for (int k = 0; k < NCASES; k++) {
    fprintf(f, "| %s | %.0f | %.0f | %.3f | ", CASES[k].name, cells_m[k] * 1e6, mb[k], med[k]);
    for (int r = 0; r < runs; r++) fprintf(f, "%.3f ", all[k][r]);
    fprintf(f, "| %.2f | %.0f |\n", med[k] / cells_m[k], peak[k]);
  }
  fprintf(f, "\nLeast-squares line t = a + b cells through the medians (GSL gsl_fit_linear):\n\n");
  fprintf(f, "- one-part blocks: **%.2f s per million cells**, a = %.3f s\n", fit[0][1],
          fit[0][0]);
  fprintf(f, "- ABB (13 parts, merged per part): **%.2f s per million cells**, a = %.3f s\n",
          fit[1][1], fit[1][0]);
  fclose(f);
  if (rename(tmp, out) != 0) return 1;
  printf("wrote %s\n", out);
  return 0;
}
