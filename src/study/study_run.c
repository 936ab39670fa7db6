/* study_run — the coordinator: checks the grid before any case runs, finds the cases a
 * previous run finished, hands out ready cases (a case is ready when its predecessor has
 * finished or failed) to workers — this process (--jobs 1), forked worker processes
 * (--jobs N) or MPI ranks — and after every finished case rewrites DIR/study.csv and
 * DIR/study.json; DIR/plots/ at the end.
 *
 * Processes, not threads, for --jobs: a case holds a whole FE problem with CHOLMOD's factor
 * and OpenBLAS's threads, the transient's profile keeps an interpolation accelerator, and
 * the run's error paths assume one case per process; a worker that crashes takes only its
 * case with it (recorded as failed, the worker replaced), and the same worker loop serves
 * the MPI ranks.
 * Sources: docs/references.md. */
#include <errno.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "report/report.h"
#include "study/study_impl.h"
#ifdef _OPENMP
#include <omp.h>
#endif

void openblas_set_num_threads(int n);

/* A worker's share of the cores, for OpenBLAS and for the assembly's OpenMP threads. */
static void set_threads(int n) {
  openblas_set_num_threads(n);
#ifdef _OPENMP
  omp_set_num_threads(n);
#endif
}

typedef struct coord {
  study_ctx *x;
  int n;
  signed char *state;
  double *secs, *t_start;
  char **row;    /* value line of a done case (with its newline) */
  char **error;  /* message of a failed case */
  char *header;  /* of the first done case's row.csv */
  int ndone, nfailed, nrunning, nprior; /* nprior: done before this run */
  int workers;                          /* processes or ranks running cases */
  double t0, t_last_write;
  int tty;
} coord;

/* ---- the spec file: a directory holds one study ------------------------------------------- */

static void spec_text(const study_ctx *x, strbuf *b) {
  study_sb_printf(b, "case=%s\n", x->o->case_path);
  for (int i = 0; i < x->o->nset; i++) study_sb_printf(b, "set=%s\n", x->o->sets[i]);
  for (int k = 0; k < study_spec_num_keys(x->s); k++) {
    const study_key *key = study_spec_key(x->s, k);
    study_sb_printf(b, "vary=%s=", key->key);
    for (int i = 0; i < key->n; i++) study_sb_printf(b, "%s%s", i ? "," : "", key->values[i]);
    study_sb_printf(b, "\n");
  }
  study_sb_printf(b, "mode=%s\nband=%d\n", x->o->profile ? "transient" : "steady", x->o->band);
  if (x->o->profile) study_sb_printf(b, "profile=%s\n", x->o->profile);
}

static int check_spec_file(const study_ctx *x, hb_error *err) {
  char path[4200];
  snprintf(path, sizeof path, "%s/spec.txt", x->dir);
  strbuf b = {0};
  spec_text(x, &b);
  if (b.oom) return hb_fail(err, HB_ERR_MEM, "out of memory");
  FILE *f = fopen(path, "r");
  int r = HB_OK;
  if (f) {
    char *old = hb_calloc(b.len + 2, 1, err);
    size_t got = old ? fread(old, 1, b.len + 1, f) : 0;
    fclose(f);
    if (old && (got != b.len || memcmp(old, b.s, b.len)))
      r = hb_fail(err, HB_ERR_VALUE,
                  "%s: the directory holds a different study (case, --set, --vary, --band or "
                  "--profile differ; see %s): use another --out or remove it",
                  x->dir, path);
    if (!old) r = HB_ERR_MEM;
    free(old);
  } else {
    hb_out o;
    r = hb_out_open(&o, path, err);
    if (r == HB_OK) {
      fputs(b.s, o.f);
      r = hb_out_commit(&o, err);
    }
  }
  free(b.s);
  return r;
}

/* ---- the checks before any case runs ------------------------------------------------------ */

/* Every value of every key with the others at their first value: unknown keys, values out of
 * range or of the wrong kind fail here, naming the key (the model-fixing keys, which need a
 * mesh, are checked by loading the first case). */
static int check_values(study_ctx *x, hb_error *err) {
  const char *sets[STUDY_SETS_MAX];
  char buf[STUDY_MAX_KEYS][512];
  int nk = study_spec_num_keys(x->s);
  for (int k = 0; k < nk; k++) {
    const study_key *key = study_spec_key(x->s, k);
    for (int i = 0; i < key->n; i++) {
      int ns = study_case_sets(x, 0, sets, buf);
      snprintf(buf[k], 512, "%s=%s", key->key, key->values[i]);
      if (run_case_check_params(x->o->case_path, ns, sets, err) < 0)
        return hb_error_prefix(err, "--vary %s (value '%s')", key->key, key->values[i]);
    }
  }
  return HB_OK;
}

/* ---- the coordinator's bookkeeping ----------------------------------------------------------- */

static char *read_text(const char *path, size_t max) {
  FILE *f = fopen(path, "r");
  if (!f) return NULL;
  char *s = calloc(max + 1, 1);
  size_t n = s ? fread(s, 1, max, f) : 0;
  fclose(f);
  if (s) s[n] = 0;
  return s;
}

/* row.csv of a done case: header line and value line. */
static int load_row(coord *cd, int c) {
  char path[4400];
  study_case_path(cd->x, c, "/row.csv", path, sizeof path);
  char *s = read_text(path, 1 << 22);
  if (!s) return 0;
  char *nl = strchr(s, '\n');
  if (!nl || !strchr(nl + 1, '\n')) {
    free(s);
    return 0;
  }
  if (!cd->header) {
    cd->header = hb_calloc((size_t)(nl - s) + 2, 1, NULL);
    if (cd->header) memcpy(cd->header, s, (size_t)(nl - s) + 1);
  }
  cd->row[c] = strdup(nl + 1);
  free(s);
  return cd->row[c] != NULL;
}

static void load_error(coord *cd, int c, const char *fallback) {
  char path[4400];
  study_case_path(cd->x, c, ".failed", path, sizeof path);
  char *s = read_text(path, 4000);
  if (!s && fallback) s = strdup(fallback);
  if (s) s[strcspn(s, "\n")] = 0;
  free(cd->error[c]);
  cd->error[c] = s;
}

static void finish(coord *cd, int c, int status, const char *why) {
  if (cd->state[c] == STUDY_RUNNING) cd->nrunning--;
  cd->secs[c] = hb_time_s() - cd->t_start[c];
  if (status == STUDY_DONE && load_row(cd, c)) {
    cd->state[c] = STUDY_DONE, cd->ndone++;
  } else if (status == STUDY_INTERRUPTED) {
    cd->state[c] = STUDY_TODO;
  } else {
    cd->state[c] = STUDY_FAILED, cd->nfailed++;
    if (why) study_case_write_failed(cd->x, c, why);
    load_error(cd, c, why ? why : "failed (no row written)");
  }
}

static int ready(const coord *cd, int c) {
  int p = study_spec_predecessor(cd->x->s, c);
  return cd->state[c] == STUDY_TODO && (p < 0 || cd->state[p] >= STUDY_DONE);
}

/* The first ready case in the run order, marked running; -1 when none. */
static int pick(coord *cd) {
  for (int i = 0; i < cd->n; i++) {
    int c = study_spec_order(cd->x->s, i);
    if (ready(cd, c)) {
      cd->state[c] = STUDY_RUNNING, cd->nrunning++;
      cd->t_start[c] = hb_time_s();
      return c;
    }
  }
  return -1;
}

static int interrupted(const coord *cd) {
  return cd->x->o->interrupted && *cd->x->o->interrupted;
}

/* ---- outputs ----------------------------------------------------------------------------- */

static void csv_quoted(FILE *f, const char *s) {
  fputc('"', f);
  for (; *s; s++) {
    if (*s == '"') fputc('"', f);
    fputc(*s == '\n' || *s == '\r' ? ' ' : *s, f);
  }
  fputc('"', f);
}

static int count_cols(const char *line) {
  int n = 1;
  for (; *line && *line != '\n'; line++) n += *line == ',';
  return n;
}

static int write_csv(coord *cd, hb_error *err) {
  const study_ctx *x = cd->x;
  char path[4200];
  snprintf(path, sizeof path, "%s/study.csv", x->dir);
  hb_out o;
  HB_CALL(hb_out_open(&o, path, err));
  int nk = study_spec_num_keys(x->s);
  int ncols = cd->header ? count_cols(cd->header) : nk + 3;
  if (cd->header) fputs(cd->header, o.f);
  else {
    fputs("case", o.f);
    for (int k = 0; k < nk; k++) fprintf(o.f, ",%s", study_spec_key(x->s, k)->key);
    fputs(",status,error\n", o.f);
  }
  for (int c = 0; c < cd->n; c++) {
    if (cd->state[c] == STUDY_DONE) fputs(cd->row[c], o.f);
    if (cd->state[c] != STUDY_FAILED) continue;
    char id[32];
    study_case_id(x, c, id, sizeof id);
    fputs(id, o.f);
    for (int k = 0; k < nk; k++) {
      const study_key *key = study_spec_key(x->s, k);
      fprintf(o.f, ",%s", key->values[study_spec_index(x->s, c, k)]);
    }
    fputs(",failed", o.f);
    for (int i = nk + 2; i < ncols - 1; i++) fputc(',', o.f);
    fputc(',', o.f);
    csv_quoted(o.f, cd->error[c] ? cd->error[c] : "failed");
    fputc('\n', o.f);
  }
  return hb_out_commit(&o, err);
}

static const char *const STATE_NAME[] = {"pending", "running", "done", "failed", "pending"};

static int write_json(coord *cd, hb_error *err) {
  const study_ctx *x = cd->x;
  char path[4200];
  snprintf(path, sizeof path, "%s/study.json", x->dir);
  rep_json *j;
  HB_CALL(rep_json_open(path, &j, err));
  rep_json_string(j, "hotbox_version", HOTBOX_VERSION);
  rep_json_string(j, "case", x->o->case_path);
  rep_json_array(j, "set");
  for (int i = 0; i < x->o->nset; i++) rep_json_string(j, NULL, x->o->sets[i]);
  rep_json_end(j);
  rep_json_array(j, "vary");
  for (int k = 0; k < study_spec_num_keys(x->s); k++) {
    const study_key *key = study_spec_key(x->s, k);
    rep_json_object(j, NULL);
    rep_json_string(j, "key", key->key);
    rep_json_bool(j, "reloads_model", key->fixes_model);
    rep_json_array(j, "values");
    for (int i = 0; i < key->n; i++) rep_json_string(j, NULL, key->values[i]);
    rep_json_end(j);
    rep_json_end(j);
  }
  rep_json_end(j);
  rep_json_string(j, "mode", x->o->profile ? "transient" : "steady");
  rep_json_bool(j, "band", x->o->band);
  if (x->o->profile) rep_json_string(j, "profile", x->o->profile);
  rep_json_int(j, "cases_total", cd->n);
  rep_json_int(j, "cases_done", cd->ndone);
  rep_json_int(j, "cases_failed", cd->nfailed);
  rep_json_int(j, "cases_done_before_this_run", cd->nprior);
  rep_json_array(j, "cases");
  for (int c = 0; c < cd->n; c++) {
    char id[32];
    study_case_id(x, c, id, sizeof id);
    rep_json_object(j, NULL);
    rep_json_string(j, "id", id);
    rep_json_object(j, "values");
    for (int k = 0; k < study_spec_num_keys(x->s); k++) {
      const study_key *key = study_spec_key(x->s, k);
      rep_json_string(j, key->key, key->values[study_spec_index(x->s, c, k)]);
    }
    rep_json_end(j);
    rep_json_string(j, "status", STATE_NAME[cd->state[c]]);
    int p = study_spec_predecessor(x->s, c);
    if (p >= 0) {
      study_case_id(x, p, id, sizeof id);
      rep_json_string(j, "predecessor", id);
    }
    if (cd->state[c] == STUDY_FAILED) rep_json_string(j, "error", cd->error[c] ? cd->error[c] : "");
    if (cd->secs[c] > 0) rep_json_number(j, "seconds", cd->secs[c]);
    rep_json_end(j);
  }
  rep_json_end(j);
  return rep_json_close(&j, err);
}

static int write_outputs(coord *cd, hb_error *err) {
  HB_CALL(write_csv(cd, err));
  HB_CALL(write_json(cd, err));
  cd->t_last_write = hb_time_s();
  return HB_OK;
}

/* ---- progress ------------------------------------------------------------------------------ */

static void fmt_time(double s, char *buf, size_t n) {
  if (s >= 3600) snprintf(buf, n, "%.0f h %02.0f min", floor(s / 3600), fmod(s, 3600) / 60);
  else if (s >= 60) snprintf(buf, n, "%.0f min %02.0f s", floor(s / 60), fmod(s, 60));
  else snprintf(buf, n, "%.0f s", s);
}

static void show_progress(coord *cd, int c_done) {
  if (cd->x->o->quiet) return;
  int left = cd->n - cd->ndone - cd->nfailed;
  /* the time left: the mean case so far for each case to come, less what the running ones
   * have done, shared by the workers */
  double sum = 0, now = hb_time_s(), work = 0;
  int fresh = 0;
  for (int c = 0; c < cd->n; c++)
    if (cd->state[c] >= STUDY_DONE && cd->secs[c] > 0) sum += cd->secs[c], fresh++;
  char eta[64] = "?";
  if (fresh > 0) {
    double mean = sum / fresh;
    for (int c = 0; c < cd->n; c++)
      if (cd->state[c] == STUDY_TODO) work += mean;
      else if (cd->state[c] == STUDY_RUNNING) work += fmax(mean - (now - cd->t_start[c]), 0);
    fmt_time(work / (cd->workers > 0 ? cd->workers : 1), eta, sizeof eta);
  }
  if (cd->tty) {
    fprintf(stderr, "\r  study: %d/%d done, %d running, %d failed; about %s left   ", cd->ndone,
            cd->n, cd->nrunning, cd->nfailed, left ? eta : "0 s");
  } else if (c_done >= 0) {
    char id[32];
    study_case_id(cd->x, c_done, id, sizeof id);
    fprintf(stderr, "  study: %s %s in %.1f s (%d/%d done, %d failed; about %s left)\n", id,
            STATE_NAME[cd->state[c_done]], cd->secs[c_done], cd->ndone, cd->n, cd->nfailed,
            left ? eta : "0 s");
  }
}

static void report(coord *cd, int c, int status, const char *why) {
  finish(cd, c, status, why);
  hb_error e2 = {0};
  if (write_outputs(cd, &e2) < 0 && !cd->x->o->quiet) fprintf(stderr, "hotbox: %s\n", e2.msg);
  if (status != STUDY_INTERRUPTED) show_progress(cd, c);
}

/* ---- plots: seed 003 Figs 12-13's node groups against each varied key ---------------------- */

typedef struct node_info {
  char name[64];
  int group, row; /* group index, row 0 inside / 1 outside */
  int col;        /* column in study.csv */
} node_info;

static const char *const GROUPS[] = {"axle_box", "outer_ring", "inner_ring", "rollers", "cage"};
static const char *const GROUP_TITLE[] = {"Axle box", "Outer ring", "Inner ring", "Roller",
                                          "Cage"};
enum { NGROUPS = 5 };

typedef struct nodes_acc {
  node_info *v;
  int n, cap;
} nodes_acc;

static int node_row(int line, int ncols, const char *const *f, void *user, hb_error *err) {
  nodes_acc *a = user;
  if (line == 1 || ncols < 3) return HB_OK;
  int g = -1;
  for (int i = 0; i < NGROUPS; i++)
    if (!strncmp(f[1], GROUPS[i], strlen(GROUPS[i]))) g = i;
  if (g < 0) return HB_OK;
  if (a->n == a->cap) {
    node_info *nv = realloc(a->v, (size_t)(a->cap = a->cap ? 2 * a->cap : 64) * sizeof *nv);
    if (!nv) return hb_fail(err, HB_ERR_MEM, "out of memory");
    a->v = nv;
  }
  node_info *ni = &a->v[a->n++];
  snprintf(ni->name, sizeof ni->name, "%s", f[0]);
  ni->group = g;
  size_t len = strlen(f[1]);
  double xm = atof(f[2]);
  ni->row = len > 2 && !strcmp(f[1] + len - 2, "_o") ? 1
            : len > 2 && !strcmp(f[1] + len - 2, "_i") ? 0
                                                        : xm > 0;
  ni->col = -1;
  return HB_OK;
}

/* Value of column col in a row line (NaN if absent or not a number). */
static double row_value(const char *line, int col) {
  for (int i = 0; i < col && line; i++) {
    line = strchr(line, ',');
    if (line) line++;
  }
  if (!line) return NAN;
  char buf[64];
  size_t n = strcspn(line, ",\n");
  if (n >= sizeof buf) return NAN;
  memcpy(buf, line, n);
  buf[n] = 0;
  double d;
  return hb_parse_double(buf, &d) == HB_OK ? d : NAN;
}

static int header_col(const char *header, const char *name) {
  int col = 0;
  size_t n = strlen(name);
  for (const char *p = header; p && *p;) {
    size_t len = strcspn(p, ",\n");
    if (len == n && !strncmp(p, name, n)) return col;
    p += len;
    if (*p != ',') break;
    p++, col++;
  }
  return -1;
}

/* Numeric increasing values of key k, else 0. */
static int key_numeric(const study_key *key, double *x) {
  for (int i = 0; i < key->n; i++)
    if (hb_parse_double(key->values[i], &x[i]) < 0 || (i && !(x[i] > x[i - 1]))) return 0;
  return key->n >= 2;
}

/* The case index with key k at i, key k2 at i2 (k2 < 0: none), the others at their first value. */
static int grid_case(const study_spec *s, int k, int i, int k2, int i2) {
  int c = 0;
  for (int j = 0; j < study_spec_num_keys(s); j++) {
    int idx = j == k ? i : j == k2 ? i2 : 0;
    c = c * study_spec_key(s, j)->n + idx;
  }
  return c;
}

static int plot_group(coord *cd, const nodes_acc *na, int k, int g, const double *xv, hb_error *err) {
  const study_spec *s = cd->x->s;
  const study_key *key = study_spec_key(s, k);
  int k2 = study_spec_num_keys(s) > 1 ? (k == 0 ? 1 : 0) : -1;
  int n2 = k2 >= 0 ? study_spec_key(s, k2)->n : 1;
  int ns = 0, r = HB_OK;
  enum { MAXS = 100 };
  double *y[MAXS];
  char names[MAXS][256];
  const char *np[MAXS];
  int dashed[MAXS];
  /* one key: every node of the group; two or more: the group's mean per row and per value
   * of the second key */
  for (int i2 = 0; i2 < n2 && r == HB_OK; i2++)
    for (int row = 0; row < 2 && r == HB_OK; row++) {
      int members = 0;
      for (int m = 0; m < na->n; m++) {
        const node_info *ni = &na->v[m];
        if (ni->group != g || ni->row != row || ni->col < 0) continue;
        if (k2 < 0 || !members) {
          if (ns == MAXS) break;
          y[ns] = hb_calloc((size_t)key->n, sizeof(double), err);
          if (!y[ns]) {
            r = HB_ERR_MEM;
            break;
          }
          if (k2 < 0) snprintf(names[ns], sizeof names[ns], "%s (%s)", ni->name, row ? "outside" : "inside");
          else snprintf(names[ns], sizeof names[ns], "%s=%s, %s row", study_spec_key(s, k2)->key,
                        study_spec_key(s, k2)->values[i2], row ? "outside" : "inside");
          np[ns] = names[ns];
          dashed[ns] = row;
          ns++;
        }
        members++;
        for (int i = 0; i < key->n; i++) {
          int c = grid_case(s, k, i, k2, i2);
          double v = cd->state[c] == STUDY_DONE ? row_value(cd->row[c], ni->col) : NAN;
          y[ns - 1][i] = k2 < 0 ? v : y[ns - 1][i] + (v - y[ns - 1][i]) / members;
        }
      }
    }
  if (r == HB_OK && ns > 0) {
    for (int i = 0; i < ns; i++)
      for (int p = 0; p < key->n; p++) y[i][p] += HB_KELVIN_OFFSET;
    char path[4400], title[256];
    snprintf(path, sizeof path, "%s/plots/%s_%s.png", cd->x->dir, key->key, GROUPS[g]);
    for (char *p = strrchr(path, '/') + 1; *p; p++)
      if (*p == ':') *p = '_';
    snprintf(title, sizeof title, "%s: named nodes (dashed: outside row)", GROUP_TITLE[g]);
    rep_plot_opts po = {.title = title};
    r = rep_plot_lines(path, key->n, xv, key->key, ns, np, (const double *const *)y, dashed, &po, err);
  }
  for (int i = 0; i < ns; i++) free(y[i]);
  return r;
}

static int write_plots(coord *cd, hb_error *err) {
  if (cd->x->o->profile || !cd->header) return HB_OK;
  int first = -1;
  for (int c = 0; c < cd->n && first < 0; c++)
    if (cd->state[c] == STUDY_DONE) first = c;
  char path[4400];
  study_case_path(cd->x, first, "/nodes.csv", path, sizeof path);
  nodes_acc na = {0};
  int r = hb_csv_read(path, 16, node_row, &na, err);
  for (int m = 0; r == HB_OK && m < na.n; m++) na.v[m].col = header_col(cd->header, na.v[m].name);
  snprintf(path, sizeof path, "%s/plots", cd->x->dir);
  if (r == HB_OK) r = hb_mkdir_p(path, err);
  for (int k = 0; r == HB_OK && k < study_spec_num_keys(cd->x->s); k++) {
    const study_key *key = study_spec_key(cd->x->s, k);
    double *xv = hb_calloc((size_t)key->n, sizeof *xv, err);
    if (!xv) r = HB_ERR_MEM;
    if (xv && key_numeric(key, xv))
      for (int g = 0; r == HB_OK && g < NGROUPS; g++) r = plot_group(cd, &na, k, g, xv, err);
    free(xv);
  }
  free(na.v);
  return r;
}

/* ---- workers -------------------------------------------------------------------------------- */

/* OpenBLAS threads for a case when `busy` cases (this one included) share the machine. */
static int threads_for(int busy) {
  int cores = hb_num_cpus();
  int t = busy > 0 ? cores / busy : 1;
  return t > 0 ? t : 1;
}

static int count_ready(const coord *cd) {
  int n = 0;
  for (int c = 0; c < cd->n; c++) n += ready(cd, c);
  return n;
}

static void worker_free(study_ctx *x) { run_case_destroy(&x->rc); }

typedef struct worker {
  pid_t pid;
  int to, from; /* pipes: case index to the worker, {case, status} back */
  int c;        /* running case, -1 idle */
} worker;

static int spawn(study_ctx *x, worker *w, hb_error *err) {
  int a[2], b[2];
  if (pipe(a) < 0) return hb_fail(err, HB_ERR_IO, "pipe: %s", strerror(errno));
  if (pipe(b) < 0) {
    close(a[0]), close(a[1]);
    return hb_fail(err, HB_ERR_IO, "pipe: %s", strerror(errno));
  }
  fflush(NULL);
  pid_t pid = fork();
  if (pid < 0) {
    close(a[0]), close(a[1]), close(b[0]), close(b[1]);
    return hb_fail(err, HB_ERR_IO, "fork: %s", strerror(errno));
  }
  if (pid == 0) {
    close(a[1]), close(b[0]);
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    int job[2]; /* case (-2 - c: prepare for c), OpenBLAS threads */
    while (read(a[0], job, sizeof job) == (ssize_t)sizeof job && job[0] != -1) {
      int c = job[0];
      if (c < -1) {
        /* a failure here shows again, with its message, when a case runs */
        hb_error e2 = {0};
        set_threads(job[1]);
        if (study_case_prepare(x, -2 - c, &e2) < 0) run_case_destroy(&x->rc);
        continue;
      }
      set_threads(job[1]);
      int msg[2] = {c, study_case_run(x, c)};
      if (write(b[1], msg, sizeof msg) != (ssize_t)sizeof msg) break;
    }
    worker_free(x);
    _exit(0);
  }
  close(a[0]), close(b[1]);
  w->pid = pid, w->to = a[1], w->from = b[0], w->c = -1;
  return HB_OK;
}

static void stop_worker(worker *w) {
  if (w->pid <= 0) return;
  int stop[2] = {-1, 0};
  if (write(w->to, stop, sizeof stop) < 0) kill(w->pid, SIGKILL);
  close(w->to), close(w->from);
  waitpid(w->pid, NULL, 0);
  w->pid = 0;
}

static int run_forked(coord *cd, int jobs, hb_error *err) {
  study_ctx *x = cd->x;
  worker *w = hb_calloc((size_t)jobs, sizeof *w, err);
  if (!w) return HB_ERR_MEM;
  int r = HB_OK, forwarded = 0;
  /* a worker that died must not take the coordinator with it on the next write */
  struct sigaction ign = {.sa_handler = SIG_IGN}, old_pipe;
  sigemptyset(&ign.sa_mask);
  sigaction(SIGPIPE, &ign, &old_pipe);
  for (int i = 0; i < jobs && r == HB_OK; i++) r = spawn(x, &w[i], err);
  /* workers that get no case at once load the case and analyse its matrix meanwhile, on one
   * thread (the first case, which the others wait for, keeps the rest) */
  int first = -1;
  for (int i = 0; i < cd->n && first < 0; i++)
    if (cd->state[study_spec_order(x->s, i)] == STUDY_TODO) first = study_spec_order(x->s, i);
  for (int i = 1; first >= 0 && i < jobs && r == HB_OK; i++) {
    int job[2] = {-2 - first, 1};
    if (write(w[i].to, job, sizeof job) != (ssize_t)sizeof job)
      r = hb_fail(err, HB_ERR_IO, "study: cannot reach worker %d", (int)w[i].pid);
  }
  while (r == HB_OK) {
    if (interrupted(cd) && !forwarded) {
      for (int i = 0; i < jobs; i++)
        if (w[i].pid > 0 && w[i].c >= 0) kill(w[i].pid, SIGINT);
      forwarded = 1;
    }
    for (int i = 0; i < jobs && !interrupted(cd); i++) {
      if (w[i].pid <= 0 || w[i].c >= 0) continue;
      int c = pick(cd);
      if (c < 0) break;
      /* the machine's cores over the cases that run now or could start at once: the first
       * case of a study (every other waits for its field) gets them all */
      int busy = cd->nrunning + count_ready(cd);
      int job[2] = {c, threads_for(busy < jobs ? busy : jobs)};
      if (write(w[i].to, job, sizeof job) != (ssize_t)sizeof job) {
        /* the idle worker died (e.g. while preparing): the case waits for a new one */
        finish(cd, c, STUDY_INTERRUPTED, NULL);
        close(w[i].to), close(w[i].from);
        waitpid(w[i].pid, NULL, 0);
        w[i].pid = 0;
        r = spawn(x, &w[i], err);
        break;
      }
      w[i].c = c;
    }
    if (cd->nrunning == 0) break;
    struct pollfd pf[64];
    int np = 0, map[64];
    for (int i = 0; i < jobs && np < 64; i++)
      if (w[i].pid > 0 && w[i].c >= 0) pf[np] = (struct pollfd){w[i].from, POLLIN, 0}, map[np++] = i;
    int got = poll(pf, (nfds_t)np, 500);
    if (got < 0 && errno != EINTR) r = hb_fail(err, HB_ERR_IO, "poll: %s", strerror(errno));
    if (cd->tty && !x->o->quiet) show_progress(cd, -1);
    for (int q = 0; got > 0 && q < np; q++) {
      if (!(pf[q].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      worker *wk = &w[map[q]];
      int msg[2];
      if (read(wk->from, msg, sizeof msg) == (ssize_t)sizeof msg && msg[0] == wk->c) {
        wk->c = -1;
        report(cd, msg[0], msg[1], NULL);
        continue;
      }
      /* the worker died with its case: record it, replace the worker */
      int st = 0;
      close(wk->to), close(wk->from);
      waitpid(wk->pid, &st, 0);
      char why[160];
      if (WIFSIGNALED(st))
        snprintf(why, sizeof why, "the worker process died (signal %d) running this case",
                 WTERMSIG(st));
      else
        snprintf(why, sizeof why, "the worker process exited (status %d) running this case",
                 WEXITSTATUS(st));
      int c = wk->c;
      wk->pid = 0, wk->c = -1;
      report(cd, c, interrupted(cd) ? STUDY_INTERRUPTED : STUDY_FAILED, why);
      if (!interrupted(cd)) r = spawn(x, wk, err);
    }
  }
  for (int i = 0; i < jobs; i++) {
    if (w[i].c >= 0) finish(cd, w[i].c, STUDY_INTERRUPTED, NULL);
    stop_worker(&w[i]);
  }
  sigaction(SIGPIPE, &old_pipe, NULL);
  free(w);
  return r;
}

static void run_here(coord *cd) {
  int c;
  while (!interrupted(cd) && (c = pick(cd)) >= 0) report(cd, c, study_case_run(cd->x, c), NULL);
}

/* ---- MPI: rank 0 coordinates and runs cases itself, serving the other ranks from its
 * progress callback between the steps of its own case -------------------------------------- */

#ifdef HOTBOX_MPI
#include <mpi.h>

enum { TAG_ASSIGN = 1, TAG_RESULT = 2 };

typedef struct mpi_state {
  coord *cd;
  int size;
  int *busy; /* rank -> case or -1; -2 stopped */
} mpi_state;

static void mpi_assign(mpi_state *m) {
  for (int q = 1; q < m->size; q++) {
    if (m->busy[q] != -1) continue;
    int c = interrupted(m->cd) ? -1 : pick(m->cd);
    if (c < 0) {
      /* nothing ready now: stop the rank only when nothing can become ready */
      if (m->cd->nrunning > 0 && !interrupted(m->cd)) continue;
      MPI_Send(&c, 1, MPI_INT, q, TAG_ASSIGN, MPI_COMM_WORLD);
      m->busy[q] = -2;
      continue;
    }
    MPI_Send(&c, 1, MPI_INT, q, TAG_ASSIGN, MPI_COMM_WORLD);
    m->busy[q] = c;
  }
}

static void mpi_receive(mpi_state *m, int block) {
  for (;;) {
    int flag = 0;
    MPI_Status st;
    if (block) MPI_Probe(MPI_ANY_SOURCE, TAG_RESULT, MPI_COMM_WORLD, &st), flag = 1;
    else MPI_Iprobe(MPI_ANY_SOURCE, TAG_RESULT, MPI_COMM_WORLD, &flag, &st);
    if (!flag) return;
    int msg[2];
    MPI_Recv(msg, 2, MPI_INT, st.MPI_SOURCE, TAG_RESULT, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    m->busy[st.MPI_SOURCE] = -1;
    report(m->cd, msg[0], msg[1], NULL);
    block = 0;
  }
}

static void mpi_service(study_ctx *x) {
  mpi_state *m = x->mpi;
  mpi_receive(m, 0);
  mpi_assign(m);
}

static int mpi_others_running(const mpi_state *m) {
  for (int q = 1; q < m->size; q++)
    if (m->busy[q] >= 0) return 1;
  return 0;
}

static int run_mpi_root(coord *cd, int size, hb_error *err) {
  mpi_state m = {cd, size, hb_calloc((size_t)size, sizeof(int), err)};
  if (!m.busy) return HB_ERR_MEM;
  for (int q = 0; q < size; q++) m.busy[q] = -1;
  cd->x->mpi = &m;
  cd->x->service = mpi_service;
  for (;;) {
    mpi_service(cd->x);
    int c = interrupted(cd) ? -1 : pick(cd);
    if (c >= 0) {
      report(cd, c, study_case_run(cd->x, c), NULL);
      continue;
    }
    if (!mpi_others_running(&m)) break;
    mpi_receive(&m, 1);
  }
  /* stop every rank still waiting */
  for (int q = 1; q < size; q++)
    if (m.busy[q] == -1) {
      int stop = -1;
      MPI_Send(&stop, 1, MPI_INT, q, TAG_ASSIGN, MPI_COMM_WORLD);
    }
  cd->x->service = NULL;
  free(m.busy);
  return HB_OK;
}

static void run_mpi_worker(study_ctx *x) {
  for (;;) {
    int c;
    MPI_Recv(&c, 1, MPI_INT, 0, TAG_ASSIGN, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    if (c < 0) break;
    int msg[2] = {c, study_case_run(x, c)};
    MPI_Send(msg, 2, MPI_INT, 0, TAG_RESULT, MPI_COMM_WORLD);
  }
}

static int mpi_launched(void) {
  return getenv("OMPI_COMM_WORLD_SIZE") || getenv("PMI_SIZE") || getenv("PMIX_RANK");
}

int study_mpi_available(void) { return 1; }
#else
static int mpi_launched(void) { return getenv("OMPI_COMM_WORLD_SIZE") || getenv("PMI_SIZE"); }
int study_mpi_available(void) { return 0; }
#endif

/* ---- the study ------------------------------------------------------------------------------- */

static void coord_free(coord *cd) {
  for (int c = 0; cd->row && c < cd->n; c++) free(cd->row[c]);
  for (int c = 0; cd->error && c < cd->n; c++) free(cd->error[c]);
  free(cd->row), free(cd->error), free(cd->state), free(cd->secs), free(cd->t_start);
  free(cd->header);
}

static int coord_init(coord *cd, study_ctx *x, hb_error *err) {
  memset(cd, 0, sizeof *cd);
  cd->x = x;
  cd->n = study_spec_num_cases(x->s);
  cd->state = hb_calloc((size_t)cd->n, 1, err);
  cd->secs = hb_calloc((size_t)cd->n, sizeof *cd->secs, err);
  cd->t_start = hb_calloc((size_t)cd->n, sizeof *cd->t_start, err);
  cd->row = hb_calloc((size_t)cd->n, sizeof *cd->row, err);
  cd->error = hb_calloc((size_t)cd->n, sizeof *cd->error, err);
  if (!cd->state || !cd->secs || !cd->t_start || !cd->row || !cd->error) return HB_ERR_MEM;
  cd->t0 = hb_time_s();
  cd->tty = isatty(STDERR_FILENO);
  /* what an earlier run finished (a failed case is tried again; a leftover <id>.part of an
   * interrupted case is removed when it runs) */
  for (int c = 0; c < cd->n; c++)
    if (load_row(cd, c)) cd->state[c] = STUDY_DONE, cd->ndone++;
  cd->nprior = cd->ndone;
  return HB_OK;
}

static int prepare(study_ctx *x, hb_error *err) {
  const study_opts *o = x->o;
  study_ctx_init(x);
  HB_CALL(hb_lock_dir(&x->lock, x->dir, err)); /* one study per directory */
  for (int k = 0; o->profile && k < study_spec_num_keys(x->s); k++) {
    const char *key = study_spec_key(x->s, k)->key;
    if (!strcmp(key, "heat.ambient_c") || !strcmp(key, "run.speed_kmh"))
      return hb_fail(err, HB_ERR_VALUE,
                     "--vary %s with --profile: the profile gives the speed and the ambient of "
                     "a transient, so the key would change nothing (vary the profile's cases "
                     "as separate studies)",
                     key);
  }
  HB_CALL(check_values(x, err));
  if (o->profile) HB_CALL(case_profile_read(o->profile, &x->prof, err));
  char cases[4200];
  snprintf(cases, sizeof cases, "%s/cases", x->dir);
  HB_CALL(hb_mkdir_p(cases, err));
  return check_spec_file(x, err);
}

static int finish_study(coord *cd, int *n_failed, hb_error *err) {
  if (cd->tty && !cd->x->o->quiet) fputc('\n', stderr);
  HB_CALL(write_outputs(cd, err));
  HB_CALL(write_plots(cd, err));
  *n_failed = cd->nfailed;
  if (interrupted(cd))
    return hb_fail(err, HB_ERR_INTERRUPT,
                   "interrupted: %d of %d cases finished (kept in %s/cases); the same command "
                   "continues",
                   cd->ndone, cd->n, cd->x->dir);
  return HB_OK;
}

int study_run(const study_spec *s, const study_opts *o, int *n_failed, int *is_root,
              hb_error *err) {
  *n_failed = 0, *is_root = 1;
  if (o->jobs < 1 || o->jobs > 64)
    return hb_fail(err, HB_ERR_VALUE, "--jobs %d: expected 1..64", o->jobs);
  study_ctx x = {.s = s, .o = o, .group = -1, .lock = HB_LOCK_NONE};
  coord cd;
  memset(&cd, 0, sizeof cd);
  int r = HB_OK;
#ifdef HOTBOX_MPI
  if (mpi_launched()) {
    int rank, size;
    MPI_Init(NULL, NULL);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    *is_root = rank == 0;
    if (o->jobs > 1 && rank == 0)
      fprintf(stderr, "hotbox: under mpirun every rank runs one case at a time (--jobs ignored)\n");
    /* rank 0 checks and prepares; the others wait for its verdict */
    int ok = 1;
    if (rank == 0) {
      r = prepare(&x, err);
      if (r == HB_OK) r = coord_init(&cd, &x, err);
      ok = r == HB_OK;
    }
    MPI_Bcast(&ok, 1, MPI_INT, 0, MPI_COMM_WORLD);
    if (ok && rank != 0) {
      study_ctx_init(&x);
      if (o->profile) r = case_profile_read(o->profile, &x.prof, err);
      run_mpi_worker(&x);
    }
    if (ok && rank == 0) {
      cd.workers = size;
      r = run_mpi_root(&cd, size, err);
      if (r == HB_OK) r = finish_study(&cd, n_failed, err);
    }
    MPI_Bcast(n_failed, 1, MPI_INT, 0, MPI_COMM_WORLD);
    worker_free(&x);
    case_profile_destroy(&x.prof);
    coord_free(&cd);
    hb_lock_release(&x.lock);
    MPI_Finalize();
    if (!ok && rank != 0) r = hb_fail(err, HB_ERR_VALUE, "study: rank 0 stopped the study");
    return r;
  }
#else
  if (mpi_launched())
    return hb_fail(err, HB_ERR_VALUE,
                   "study: started under mpirun, but MPI is not built in (configure with "
                   "-DHOTBOX_MPI=ON; README \"Studies\")");
#endif
  r = prepare(&x, err);
  if (r == HB_OK) r = coord_init(&cd, &x, err);
  if (r == HB_OK) {
    cd.workers = o->jobs;
    if (o->jobs == 1) run_here(&cd);
    else r = run_forked(&cd, o->jobs, err);
  }
  if (r == HB_OK) r = finish_study(&cd, n_failed, err);
  else if (cd.state) {
    hb_error e2 = {0};
    write_outputs(&cd, &e2);
  }
  worker_free(&x);
  case_profile_destroy(&x.prof);
  coord_free(&cd);
  hb_lock_release(&x.lock);
  return r;
}
