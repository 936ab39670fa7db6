/* study_case — one case of a study, run by a worker: its overrides, the shared run_case
 * (loaded once per combination of model-fixing keys, else reloaded in place), the warm
 * start from the predecessor's saved field, the run, and its record: DIR/cases/<id>/ with
 * the run's outputs, state.bin (the field) and row.csv (its line of study.csv), written as
 * <id>.part and renamed into place when complete; a failure leaves <id>.failed. */
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "report/report.h"
#include "study/study_impl.h"

void study_ctx_init(study_ctx *x) {
  snprintf(x->dir, sizeof x->dir, "%s", x->o->out);
  x->width = 1;
  for (int v = study_spec_num_cases(x->s) - 1; v >= 10; v /= 10) x->width++;
  x->width = x->width < 3 ? 3 : x->width;
}

void study_case_id(const study_ctx *x, int c, char *buf, size_t n) {
  snprintf(buf, n, "c%0*d", x->width, c);
}

void study_case_path(const study_ctx *x, int c, const char *suffix, char *buf, size_t n) {
  char id[32];
  study_case_id(x, c, id, sizeof id);
  snprintf(buf, n, "%s/cases/%s%s", x->dir, id, suffix);
}

/* The base overrides followed by key=value of every varied key (later ones win). */
int study_case_sets(const study_ctx *x, int c, const char **sets, char (*buf)[512]) {
  int n = 0;
  for (int i = 0; i < x->o->nset; i++) sets[n++] = x->o->sets[i];
  for (int k = 0; k < study_spec_num_keys(x->s); k++) {
    const study_key *key = study_spec_key(x->s, k);
    snprintf(buf[k], 512, "%s=%s", key->key, key->values[study_spec_index(x->s, c, k)]);
    sets[n++] = buf[k];
  }
  return n;
}

int study_rm_rf(const char *path) {
  struct stat st;
  if (lstat(path, &st) < 0) return errno == ENOENT ? 0 : -1;
  if (S_ISDIR(st.st_mode)) {
    DIR *d = opendir(path);
    if (!d) return -1;
    struct dirent *e;
    while ((e = readdir(d))) {
      if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
      char sub[4600];
      snprintf(sub, sizeof sub, "%s/%s", path, e->d_name);
      study_rm_rf(sub);
    }
    closedir(d);
    return rmdir(path);
  }
  return unlink(path);
}

/* ---- the saved field ------------------------------------------------------------------- */

static const char STATE_MAGIC[8] = {'H', 'B', 'S', 'T', 'A', 'T', 'E', '1'};

static int write_state(const char *path, const double *t, hb_int n, hb_error *err) {
  hb_out o;
  HB_CALL(hb_out_open(&o, path, err));
  int64_t nn = n;
  int ok = fwrite(STATE_MAGIC, 1, 8, o.f) == 8 && fwrite(&nn, sizeof nn, 1, o.f) == 1 &&
           fwrite(t, sizeof *t, (size_t)n, o.f) == (size_t)n;
  if (!ok) {
    hb_out_abort(&o);
    return hb_fail(err, HB_ERR_IO, "%s: write failed", path);
  }
  return hb_out_commit(&o, err);
}

/* 1 when path holds a field of n values (read into t), else 0 (t untouched or garbage). */
static int read_state(const char *path, double *t, hb_int n) {
  FILE *f = fopen(path, "rb");
  if (!f) return 0;
  char magic[8];
  int64_t nn = -1;
  int ok = fread(magic, 1, 8, f) == 8 && !memcmp(magic, STATE_MAGIC, 8) &&
           fread(&nn, sizeof nn, 1, f) == 1 && nn == n &&
           fread(t, sizeof *t, (size_t)n, f) == (size_t)n;
  fclose(f);
  for (hb_int i = 0; ok && i < n; i++) ok = isfinite(t[i]) && t[i] > 0;
  return ok;
}

/* ---- the case's line of study.csv -------------------------------------------------------- */

void study_sb_printf(strbuf *b, const char *fmt, ...) {
  for (;;) {
    va_list ap;
    va_start(ap, fmt);
    size_t room = b->cap - b->len;
    int n = b->cap ? vsnprintf(b->s + b->len, room, fmt, ap) : -2;
    va_end(ap);
    if (n >= 0 && (size_t)n < room) {
      b->len += (size_t)n;
      return;
    }
    size_t cap = b->cap ? 2 * b->cap + (n > 0 ? (size_t)n : 0) : 4096;
    char *s = realloc(b->s, cap);
    if (!s) {
      b->oom = 1;
      return;
    }
    b->s = s, b->cap = cap;
  }
}

static void row_start(const study_ctx *x, int c, strbuf *h, strbuf *v) {
  char id[32];
  study_case_id(x, c, id, sizeof id);
  study_sb_printf(h, "case");
  study_sb_printf(v, "%s", id);
  for (int k = 0; k < study_spec_num_keys(x->s); k++) {
    const study_key *key = study_spec_key(x->s, k);
    study_sb_printf(h, ",%s", key->key);
    study_sb_printf(v, ",%s", key->values[study_spec_index(x->s, c, k)]);
  }
  study_sb_printf(h, ",status");
  study_sb_printf(v, ",done");
}

static double celsius(double k) { return k - HB_KELVIN_OFFSET; }

static void row_steady(const study_ctx *x, int c, run_case *rc, const run_band_result *b,
                       int band, const char *warm_from, strbuf *h, strbuf *v) {
  const case_def *cd = run_case_thermal(rc);
  const mesh *m = case_mesh(cd);
  const mesh_probe *p = case_probes(cd);
  const run_steady_result *r = &b->res[0];
  row_start(x, c, h, v);
  for (int i = 0; i < case_num_probes(cd); i++) {
    study_sb_printf(h, ",%s", p[i].name);
    study_sb_printf(v, ",%.9f", celsius(run_case_probe_temp(rc, p[i].name, b->temp_k[0])));
    for (int e = RUN_BAND_LOW; band && e <= RUN_BAND_HIGH; e++) {
      study_sb_printf(h, ",%s_%s", p[i].name, e == RUN_BAND_LOW ? "low" : "high");
      study_sb_printf(v, ",%.9f", celsius(run_case_probe_temp(rc, p[i].name, b->temp_k[e])));
    }
  }
  for (int part = 0; part < mesh_num_parts(m); part++) {
    double lo, hi, mean;
    rep_part_temps(m, part, b->temp_k[0], &lo, &hi, &mean);
    study_sb_printf(h, ",%s_mean_c,%s_max_c", mesh_part_name(m, part), mesh_part_name(m, part));
    study_sb_printf(v, ",%.9f,%.9f", celsius(mean), celsius(hi));
  }
  static const char *const row_name[RUN_ROWS] = {"inside", "outside"};
  for (int k = 0; k < RUN_ROWS; k++) {
    study_sb_printf(h, ",friction_%s_w", row_name[k]);
    study_sb_printf(v, ",%.9g", r->row[k].power.total_w - r->row[k].power.damping_w);
  }
  for (int k = 0; k < RUN_ROWS; k++) {
    study_sb_printf(h, ",damping_%s_w", row_name[k]);
    study_sb_printf(v, ",%.9g", r->row[k].power.damping_w);
  }
  study_sb_printf(h, ",power_w");
  study_sb_printf(v, ",%.9g", r->power_w);
  if (band) {
    study_sb_printf(h, ",power_low_w,power_high_w");
    study_sb_printf(v, ",%.9g,%.9g", b->res[RUN_BAND_LOW].power_w, b->res[RUN_BAND_HIGH].power_w);
  }
  study_sb_printf(h, ",coupling_iterations,warm_start_from,error\n");
  study_sb_printf(v, ",%d,%s,\n", r->iterations + (band ? b->res[1].iterations + b->res[2].iterations : 0),
                  warm_from);
}

/* The transient's history: the maximum and the final value of every column after the
 * operating point (the named nodes, the cavity, the power). */
typedef struct hist_acc {
  int ncols, rows;
  char names[256][HB_CSV_FIELD_MAX];
  double max[256], end[256];
} hist_acc;

static int hist_row(int line, int ncols, const char *const *f, void *user, hb_error *err) {
  hist_acc *a = user;
  if (line == 1) {
    if (ncols < 4 || strcmp(f[0], "time_s"))
      return hb_fail(err, HB_ERR_PARSE, "history.csv: unexpected header");
    a->ncols = ncols - 3;
    for (int i = 0; i < a->ncols; i++) {
      snprintf(a->names[i], sizeof a->names[i], "%s", f[i + 3]);
      a->max[i] = -INFINITY;
    }
    return HB_OK;
  }
  for (int i = 0; i < a->ncols && i + 3 < ncols; i++) {
    double d;
    if (hb_parse_double(f[i + 3], &d) < 0)
      return hb_fail(err, HB_ERR_PARSE, "history.csv:%d: not a number", line);
    a->max[i] = fmax(a->max[i], d);
    a->end[i] = d;
  }
  a->rows++;
  return HB_OK;
}

static int row_transient(const study_ctx *x, int c, const char *dir, strbuf *h, strbuf *v,
                         hb_error *err) {
  char path[4600];
  snprintf(path, sizeof path, "%s/history.csv", dir);
  hist_acc *a = hb_calloc(1, sizeof *a, err);
  if (!a) return HB_ERR_MEM;
  int r = hb_csv_read(path, 259, hist_row, a, err);
  if (r == HB_OK && a->rows < 1) r = hb_fail(err, HB_ERR_VALUE, "%s: no rows", path);
  if (r == HB_OK) {
    row_start(x, c, h, v);
    for (int i = 0; i < a->ncols; i++) {
      study_sb_printf(h, ",%s_max,%s_end", a->names[i], a->names[i]);
      study_sb_printf(v, ",%.9g,%.9g", a->max[i], a->end[i]);
    }
    study_sb_printf(h, ",error\n");
    study_sb_printf(v, ",\n");
  }
  free(a);
  return r;
}

static int write_row(const char *dir, const strbuf *h, const strbuf *v, hb_error *err) {
  if (h->oom || v->oom) return hb_fail(err, HB_ERR_MEM, "out of memory");
  char path[4600];
  snprintf(path, sizeof path, "%s/row.csv", dir);
  hb_out o;
  HB_CALL(hb_out_open(&o, path, err));
  if (fputs(h->s, o.f) < 0 || fputs(v->s, o.f) < 0) {
    hb_out_abort(&o);
    return hb_fail(err, HB_ERR_IO, "%s: write failed", path);
  }
  return hb_out_commit(&o, err);
}

/* ---- running the case --------------------------------------------------------------------- */

static int progress(const char *stage, double fraction, void *user) {
  (void)stage, (void)fraction;
  study_ctx *x = user;
  if (x->service) x->service(x);
  return x->o->interrupted && *x->o->interrupted;
}

static int ensure_case(study_ctx *x, int c, hb_error *err) {
  const char *sets[STUDY_SETS_MAX];
  char buf[STUDY_MAX_KEYS][512];
  int n = study_case_sets(x, c, sets, buf);
  long g = study_spec_group(x->s, c);
  if (x->rc && x->group == g) return run_case_reload(x->rc, x->o->case_path, n, sets, err);
  run_case_destroy(&x->rc);
  HB_CALL(run_case_load(x->o->case_path, n, sets, &x->rc, err));
  x->group = g;
  return HB_OK;
}

int study_case_prepare(study_ctx *x, int c, hb_error *err) {
  HB_CALL(ensure_case(x, c, err));
  return run_case_prepare(x->rc, err);
}

static int steady_case(study_ctx *x, int c, const char *part, hb_error *err) {
  run_case *rc = x->rc;
  hb_int n = run_num_dofs(rc);
  run_band_result b;
  memset(&b, 0, sizeof b);
  int ne = x->o->band ? 3 : 1, r = HB_OK;
  for (int e = 0; e < ne && r == HB_OK; e++)
    if (!(b.temp_k[e] = hb_calloc((size_t)n, sizeof(double), err))) r = HB_ERR_MEM;
  int pred = study_spec_predecessor(x->s, c);
  char path[4600], warm_from[32] = "";
  if (pred >= 0) {
    study_case_path(x, pred, "/state.bin", path, sizeof path);
    if (r == HB_OK && read_state(path, b.temp_k[0], n)) study_case_id(x, pred, warm_from, sizeof warm_from);
  }
  run_opts ro = {.progress = progress, .user = x, .warm_start = warm_from[0] != 0, .fresh_factor = 1};
  if (r == HB_OK)
    r = x->o->band ? run_steady_band(rc, &ro, &b, err) : run_steady(rc, &ro, b.temp_k[0], &b.res[0], err);
  if (r == HB_OK) r = run_write_steady(rc, part, b.temp_k[0], &b.res[0], x->o->band ? &b : NULL, err);
  snprintf(path, sizeof path, "%s/state.bin", part);
  if (r == HB_OK) r = write_state(path, b.temp_k[0], n, err);
  strbuf h = {0}, v = {0};
  if (r == HB_OK) {
    row_steady(x, c, rc, &b, x->o->band, warm_from, &h, &v);
    r = write_row(part, &h, &v, err);
  }
  free(h.s), free(v.s);
  for (int e = 0; e < 3; e++) free(b.temp_k[e]);
  return r;
}

static int transient_case(study_ctx *x, int c, const char *part, hb_error *err) {
  run_opts ro = {.progress = progress, .user = x};
  run_transient_opts to = {.run = &ro, .dir = part, .resume = 0};
  fem_transient_stats st;
  memset(&st, 0, sizeof st);
  HB_CALL(run_transient(x->rc, x->prof, &to, &st, err));
  strbuf h = {0}, v = {0};
  int r = row_transient(x, c, part, &h, &v, err);
  if (r == HB_OK) r = write_row(part, &h, &v, err);
  free(h.s), free(v.s);
  return r;
}

int study_case_write_failed(const study_ctx *x, int c, const char *msg) {
  char path[4400];
  hb_out o;
  hb_error e2 = {0};
  study_case_path(x, c, ".failed", path, sizeof path);
  if (hb_out_open(&o, path, &e2) < 0) return -1;
  fprintf(o.f, "%s\n", msg);
  return hb_out_commit(&o, &e2);
}

int study_case_run(study_ctx *x, int c) {
  char part[4400], final[4400], failed[4400];
  study_case_path(x, c, ".part", part, sizeof part);
  study_case_path(x, c, "", final, sizeof final);
  study_case_path(x, c, ".failed", failed, sizeof failed);
  study_rm_rf(part);
  hb_error err = {0};
  int r = ensure_case(x, c, &err);
  if (r == HB_OK) r = hb_mkdir_p(part, &err);
  if (r == HB_OK) r = x->prof ? transient_case(x, c, part, &err) : steady_case(x, c, part, &err);
  if (r == HB_OK) {
    study_rm_rf(final); /* a stale directory without its row */
    if (rename(part, final) < 0)
      r = hb_fail(&err, HB_ERR_IO, "%s: cannot rename to %s: %s", part, final, strerror(errno));
  }
  if (r == HB_OK) {
    unlink(failed);
    return STUDY_DONE;
  }
  study_rm_rf(part);
  if (r == HB_ERR_INTERRUPT) return STUDY_INTERRUPTED;
  /* the run_case may be half-updated: load it anew for the next case */
  run_case_destroy(&x->rc);
  study_case_write_failed(x, c, err.msg[0] ? err.msg : "failed");
  return STUDY_FAILED;
}
