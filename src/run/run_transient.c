/* run_transient — a coupled transient over an operating profile: a table of dynamics runs
 * at [transient] speeds_kmh (cached), its load moments and azimuth bins interpolated
 * linearly in speed; at every residual evaluation of IDA the speed and ambient of the
 * profile at t and the field T set every load (friction at the viscosity of the current
 * contact temperature, films, radiation): fem_transient's tdep callback. Outputs: history
 * rows (appended to history.csv.part, renamed to history.csv at the end or on interrupt),
 * VTU snapshots, a checkpoint at each snapshot (and on interrupt) for --resume, plots.
 * Sources: docs/references.md. */
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "report/report.h"
#include "run/run_impl.h"

#define CK_MAGIC "HBTRANS1"

typedef struct tr_ctx {
  run_case *rc;
  const case_profile *prof;
  run_speed_table table;
  run_steady_result scratch; /* last update's powers and films */
  hb_error *err;
} tr_ctx;

static int tdep(double t, const double *temp_k, fem_problem *p, void *user) {
  (void)p;
  tr_ctx *c = user;
  double v, ta;
  case_profile_at(c->prof, t, &v, &ta);
  run_speed_table_apply(c->rc, &c->table, v);
  return run_model_update(c->rc, v, ta, temp_k, &c->scratch, c->err);
}

/* The speed table, then the integrator from a cold start at the profile's first ambient with
 * the case's [transient] tolerances and every load set at t = 0. */
static int start_cold(tr_ctx *c, const run_opts *o, fem_transient **tr, hb_error *err) {
  fem_problem *p = case_problem(c->rc->thermal);
  hb_int n = fem_num_dofs(p);
  double *t_init = hb_calloc((size_t)n, sizeof *t_init, err), v0, ta0;
  if (!t_init) return HB_ERR_MEM;
  int r = run_speed_table_build(c->rc, o, &c->table, err);
  case_profile_at(c->prof, 0, &v0, &ta0);
  for (hb_int i = 0; i < n; i++) t_init[i] = ta0;
  const run_transient_cfg *cf = &c->rc->tr;
  fem_transient_opts fo = {.rtol = cf->rtol, .atol_k = cf->atol_k, .lsetup_dcj = cf->jacobian_dcj,
                           .tdep = tdep, .tdep_user = c};
  if (r == HB_OK) r = tdep(0, t_init, p, c);
  if (r == HB_OK) r = fem_transient_create(p, &fo, 0, t_init, tr, err);
  free(t_init);
  return r;
}

/* ---- history, snapshots, checkpoints ---------------------------------------------------- */

typedef struct history {
  int nprobe;
  long n, cap;
  double *t, *v, *ta, *power, *cav, *temps; /* temps: n x nprobe */
} history;

static int hist_push(history *h, double t, double v, double ta, double power, double cav,
                     const double *temps, hb_error *err) {
  if (h->n == h->cap) {
    long cap = h->cap ? 2 * h->cap : 256;
    double **arr[5] = {&h->t, &h->v, &h->ta, &h->power, &h->cav};
    for (int k = 0; k < 5; k++) {
      double *q = hb_realloc(*arr[k], (size_t)cap, sizeof(double), err);
      if (!q) return HB_ERR_MEM;
      *arr[k] = q;
    }
    double *q = hb_realloc(h->temps, (size_t)cap * (size_t)(h->nprobe ? h->nprobe : 1),
                           sizeof(double), err);
    if (!q) return HB_ERR_MEM;
    h->temps = q;
    h->cap = cap;
  }
  h->t[h->n] = t, h->v[h->n] = v, h->ta[h->n] = ta, h->power[h->n] = power, h->cav[h->n] = cav;
  memcpy(h->temps + (size_t)h->n * h->nprobe, temps, (size_t)h->nprobe * sizeof *temps);
  h->n++;
  return HB_OK;
}

static void hist_free(history *h) {
  free(h->t), free(h->v), free(h->ta), free(h->power), free(h->cav), free(h->temps);
  memset(h, 0, sizeof *h);
}

typedef struct out_ctx {
  tr_ctx *c;
  const run_opts *o;
  const char *dir;
  FILE *f; /* history.csv.part */
  history h;
  double *probe_k;
  double snapshot_every_s, duration_s, next_snapshot_s;
  int snapshots;
  fem_transient *tr;
  const unsigned char *is_row; /* per output time: a history row (else a profile kink) */
  long k_out;
} out_ctx;

static void csv_header(FILE *f, const case_def *cd) {
  fprintf(f, "time_s,speed_kmh,ambient_c");
  for (int i = 0; i < case_num_probes(cd); i++) fprintf(f, ",%s", case_probes(cd)[i].name);
  fprintf(f, ",cavity_c,power_w\n");
}

static void csv_row(FILE *f, const history *h, long i) {
  fprintf(f, "%.3f,%.3f,%.3f", h->t[i], h->v[i] * 3.6, h->ta[i] - HB_KELVIN_OFFSET);
  for (int k = 0; k < h->nprobe; k++)
    fprintf(f, ",%.4f", h->temps[(size_t)i * h->nprobe + k] - HB_KELVIN_OFFSET);
  fprintf(f, ",%.4f,%.3f\n", h->cav[i] - HB_KELVIN_OFFSET, h->power[i]);
}

/* Checkpoint: magic, dofs, state, history rows written so far, T, T' (atomic). */
static int write_checkpoint(out_ctx *x, hb_error *err) {
  hb_int n = fem_num_dofs(case_problem(x->c->rc->thermal));
  double *t = hb_calloc((size_t)n, sizeof *t, err), *dt = hb_calloc((size_t)n, sizeof *dt, err);
  int rc = t && dt ? HB_OK : HB_ERR_MEM;
  fem_transient_state s;
  if (rc == HB_OK) rc = fem_transient_get_state(x->tr, &s, t, dt);
  char path[4200];
  snprintf(path, sizeof path, "%s/checkpoint.bin", x->dir);
  hb_out out;
  if (rc == HB_OK) rc = hb_out_open(&out, path, err);
  if (rc == HB_OK) {
    int64_t nn = n, rows = x->h.n;
    int ok = fwrite(CK_MAGIC, 8, 1, out.f) == 1 && fwrite(&nn, sizeof nn, 1, out.f) == 1 &&
             fwrite(&s, sizeof s, 1, out.f) == 1 && fwrite(&rows, sizeof rows, 1, out.f) == 1 &&
             fwrite(t, sizeof *t, (size_t)n, out.f) == (size_t)n &&
             fwrite(dt, sizeof *dt, (size_t)n, out.f) == (size_t)n;
    if (!ok) {
      hb_out_abort(&out);
      rc = hb_fail(err, HB_ERR_IO, "%s: write failed", path);
    } else {
      rc = hb_out_commit(&out, err);
    }
  }
  free(t), free(dt);
  return rc;
}

static int write_snapshot(out_ctx *x, double t_s, const double *temp_k, hb_error *err) {
  char path[4200];
  snprintf(path, sizeof path, "%s/field_%07.0fs.vtu", x->dir, t_s);
  rep_field f = {"temperature_c", 0, temp_k, -HB_KELVIN_OFFSET};
  HB_CALL(rep_write_vtu(path, case_mesh(x->c->rc->thermal), &f, 1, err));
  x->snapshots++;
  return write_checkpoint(x, err);
}

static int on_output(double t_s, const double *temp_k, const fem_transient_stats *st,
                     void *user, hb_error *err) {
  (void)st;
  out_ctx *x = user;
  if (x->is_row && !x->is_row[x->k_out++]) return HB_OK;
  const case_def *cd = x->c->rc->thermal;
  const mesh *m = case_mesh(cd);
  double v, ta;
  case_profile_at(x->c->prof, t_s, &v, &ta);
  HB_CALL(tdep(t_s, temp_k, case_problem(x->c->rc->thermal), x->c));
  for (int i = 0; i < case_num_probes(cd); i++)
    x->probe_k[i] = mesh_interp(m, case_probes(cd)[i].cell, case_probes(cd)[i].xi, temp_k);
  HB_CALL(hist_push(&x->h, t_s, v, ta, x->c->scratch.power_w, x->c->scratch.cavity_temp_k,
                    x->probe_k, err));
  csv_row(x->f, &x->h, x->h.n - 1);
  fflush(x->f);
  if (x->snapshot_every_s > 0 && t_s + 1e-6 >= x->next_snapshot_s) {
    HB_CALL(write_snapshot(x, t_s, temp_k, err));
    x->next_snapshot_s += x->snapshot_every_s;
  }
  if (x->o && x->o->progress &&
      x->o->progress("transient", t_s / x->duration_s, x->o->user))
    return hb_fail(err, HB_ERR_INTERRUPT, "interrupted at t = %.0f s", t_s);
  return HB_OK;
}

/* ---- resume ------------------------------------------------------------------------------ */

typedef struct hist_reader {
  history *h;
  long want;
  int ncol;
  double *row;
} hist_reader;

static int on_hist_row(int line, int ncols, const char *const *f, void *user, hb_error *err) {
  hist_reader *r = user;
  if (line == 1 || r->h->n >= r->want) return HB_OK;
  if (ncols != r->ncol)
    return hb_fail(err, HB_ERR_PARSE, "history.csv:%d: %d columns, expected %d", line, ncols,
                   r->ncol);
  for (int k = 0; k < ncols; k++)
    if (hb_parse_double(f[k], &r->row[k]) < 0)
      return hb_fail(err, HB_ERR_PARSE, "history.csv:%d: column %d is not a number", line, k + 1);
  int np = r->h->nprobe;
  for (int k = 0; k < np; k++) r->row[3 + k] += HB_KELVIN_OFFSET;
  return hist_push(r->h, r->row[0], r->row[1] / 3.6, r->row[2] + HB_KELVIN_OFFSET,
                   r->row[4 + np], r->row[3 + np] + HB_KELVIN_OFFSET, r->row + 3, err);
}

static int read_checkpoint(const char *dir, hb_int n, fem_transient_state *s, double *t,
                           double *dt, long *rows, hb_error *err) {
  char path[4200], magic[8];
  snprintf(path, sizeof path, "%s/checkpoint.bin", dir);
  HB_CALL(hb_check_regular_file(path, err));
  FILE *f = fopen(path, "rb");
  if (!f) return hb_fail(err, HB_ERR_IO, "%s: cannot open (nothing to resume)", path);
  int64_t nn = 0, r = 0;
  int ok = fread(magic, 8, 1, f) == 1 && !memcmp(magic, CK_MAGIC, 8) &&
           fread(&nn, sizeof nn, 1, f) == 1 && nn == n && fread(s, sizeof *s, 1, f) == 1 &&
           fread(&r, sizeof r, 1, f) == 1 && r >= 0 && r <= LONG_MAX &&
           fread(t, sizeof *t, (size_t)n, f) == (size_t)n &&
           fread(dt, sizeof *dt, (size_t)n, f) == (size_t)n;
  fclose(f);
  if (!ok)
    return hb_fail(err, HB_ERR_PARSE,
                   "%s: not a checkpoint of this case (%lld unknowns expected, file has %lld)",
                   path, (long long)n, (long long)nn);
  *rows = (long)r;
  return HB_OK;
}

static int resume(out_ctx *x, fem_transient *tr, hb_error *err) {
  hb_int n = fem_num_dofs(case_problem(x->c->rc->thermal));
  double *t = hb_calloc((size_t)n, sizeof *t, err), *dt = hb_calloc((size_t)n, sizeof *dt, err);
  int rc = t && dt ? HB_OK : HB_ERR_MEM;
  fem_transient_state s;
  long rows = 0;
  if (rc == HB_OK) rc = read_checkpoint(x->dir, n, &s, t, dt, &rows, err);
  if (rc == HB_OK) rc = fem_transient_set_state(tr, &s, t, dt, err);
  char path[4200];
  snprintf(path, sizeof path, "%s/history.csv", x->dir);
  double *row = hb_calloc((size_t)x->h.nprobe + 8, sizeof *row, err);
  hist_reader hr = {&x->h, rows, x->h.nprobe + 5, row};
  if (rc == HB_OK && !row) rc = HB_ERR_MEM;
  if (rc == HB_OK) rc = hb_csv_read(path, x->h.nprobe + 8, on_hist_row, &hr, err);
  if (rc == HB_OK && x->h.n != rows)
    rc = hb_fail(err, HB_ERR_PARSE, "%s: %ld rows, the checkpoint needs %ld", path, x->h.n, rows);
  for (long i = 0; rc == HB_OK && i < x->h.n; i++) csv_row(x->f, &x->h, i);
  while (x->snapshot_every_s > 0 && x->next_snapshot_s <= s.t_s + 1e-6)
    x->next_snapshot_s += x->snapshot_every_s;
  free(t), free(dt), free(row);
  return rc;
}

/* ---- the run ------------------------------------------------------------------------------ */

static int write_summary(out_ctx *x, const fem_transient_stats *st, int interrupted,
                         double wall_s, hb_error *err) {
  char path[4200];
  rep_json *j;
  snprintf(path, sizeof path, "%s/summary.json", x->dir);
  HB_CALL(rep_json_open(path, &j, err));
  rep_json_string(j, "case", case_name(x->c->rc->thermal));
  rep_json_string(j, "command", "transient");
  rep_json_bool(j, "interrupted", interrupted);
  rep_json_number(j, "t_end_s", st->t_s);
  rep_json_number(j, "profile_duration_s", x->duration_s);
  rep_json_int(j, "history_rows", x->h.n);
  rep_json_int(j, "snapshots", x->snapshots);
  rep_json_array(j, "dynamics_table_kmh");
  for (int i = 0; i < x->c->table.n; i++)
    rep_json_number(j, NULL, x->c->table.e[i].speed_m_s * 3.6);
  rep_json_end(j);
  rep_json_object(j, "ida");
  rep_json_int(j, "steps", st->steps);
  rep_json_int(j, "residuals", st->residuals);
  rep_json_int(j, "jacobians", st->jacobians);
  rep_json_int(j, "factorizations", st->factorizations);
  rep_json_int(j, "solves", st->solves);
  rep_json_int(j, "nonlinear_iterations", st->nonlin_iters);
  rep_json_int(j, "nonlinear_failures", st->nonlin_conv_fails);
  rep_json_int(j, "error_test_failures", st->err_test_fails);
  rep_json_int(j, "last_order", st->last_order);
  rep_json_end(j);
  rep_json_object(j, "energy_j");
  rep_json_number(j, "in", st->energy_in_j);
  rep_json_number(j, "out", st->energy_out_j);
  rep_json_number(j, "stored", st->stored_j);
  rep_json_number(j, "imbalance_rel", st->imbalance_rel);
  rep_json_end(j);
  rep_json_object(j, "timings_s");
  rep_json_number(j, "residuals", st->t_residual_s);
  rep_json_number(j, "jacobians", st->t_jacobian_s);
  rep_json_number(j, "factorizations", st->t_factor_s);
  rep_json_number(j, "solves", st->t_solve_s);
  rep_json_number(j, "energy", st->t_energy_s);
  rep_json_number(j, "integration", st->t_total_s);
  rep_json_number(j, "total", wall_s);
  rep_json_end(j);
  return rep_json_close(&j, err);
}

/* The history plot: the row's roller, cage, inner and outer ring, the box sensor seat and
 * the box exterior at the top (seed 003 Table 2 names), whichever the case has. */
static int plot_history(out_ctx *x, hb_error *err) {
  static const char *const want[] = {"r16", "r15", "r18", "r14", "r13", "r11", "r6", "r4"};
  const case_def *cd = x->c->rc->thermal;
  const double *series[8];
  const char *names[8];
  int ns = 0;
  double *buf = hb_calloc((size_t)x->h.n * 8 + 1, sizeof *buf, err);
  if (!buf) return HB_ERR_MEM;
  for (int w = 0; w < 8 && ns < 6; w++)
    for (int i = 0; i < case_num_probes(cd); i++) {
      if (strcmp(case_probes(cd)[i].name, want[w])) continue;
      double *s = buf + (size_t)ns * x->h.n;
      for (long k = 0; k < x->h.n; k++) s[k] = x->h.temps[(size_t)k * x->h.nprobe + i];
      series[ns] = s;
      names[ns++] = case_probes(cd)[i].name;
    }
  double *kmh = buf + (size_t)7 * x->h.n;
  for (long k = 0; k < x->h.n; k++) kmh[k] = x->h.v[k] * 3.6;
  char path[4200];
  snprintf(path, sizeof path, "%s/plots/history.png", x->dir);
  rep_plot_opts po = {.title = "temperatures at the observation nodes and speed"};
  int rc = x->h.n >= 2 ? rep_plot_history(path, (int)x->h.n, x->h.t, ns, names, series, kmh,
                                          &po, err)
                       : HB_OK;
  free(buf);
  return rc;
}

/* history.csv.part -> history.csv, summary, plots: also after an interrupt. */
static int finish(out_ctx *x, const fem_transient_stats *st, int interrupted, double wall_s,
                  hb_error *err) {
  char part[4200], final[4200];
  snprintf(part, sizeof part, "%s/history.csv.part", x->dir);
  snprintf(final, sizeof final, "%s/history.csv", x->dir);
  if (x->f && fclose(x->f) != 0) {
    x->f = NULL;
    return hb_fail(err, HB_ERR_IO, "%s: write failed", final);
  }
  x->f = NULL;
  if (rename(part, final) != 0)
    return hb_fail(err, HB_ERR_IO, "%s: cannot write (moving it into place): %s", final,
                   strerror(errno));
  HB_CALL(write_summary(x, st, interrupted, wall_s, err));
  return plot_history(x, err);
}

int run_profile_times(const case_profile *prof, double t, double dt, double dur, double **tout,
                      unsigned char **is_row, long *n, hb_error *err) {
  long k0 = (long)floor(t / dt + 1e-9) + 1, k1 = (long)ceil(dur / dt - 1e-9);
  long nrow = k1 - k0 + 1 > 0 ? k1 - k0 + 1 : 0, np = case_profile_num_points(prof);
  *n = 0;
  *tout = hb_calloc((size_t)(nrow + np + 1), sizeof **tout, err);
  *is_row = hb_calloc((size_t)(nrow + np + 1), 1, err);
  if (!*tout || !*is_row) return HB_ERR_MEM;
  long k = k0;
  for (int i = 0; i <= np; i++) {
    double tp = dur, vp, tap;
    if (i < np) case_profile_point(prof, i, &tp, &vp, &tap);
    if (!(tp > t + 1e-9 * dt) || tp > dur) continue;
    for (; k <= k1 && fmin(k * dt, dur) <= tp + 1e-9 * dt; k++) {
      double tr = fmin(k * dt, dur);
      if (*n > 0 && tr <= (*tout)[*n - 1] + 1e-9 * dt) continue;
      (*tout)[*n] = tr, (*is_row)[(*n)++] = 1;
    }
    if (*n > 0 && tp <= (*tout)[*n - 1] + 1e-9 * dt) continue;
    (*tout)[*n] = tp, (*is_row)[(*n)++] = 0;
  }
  return HB_OK;
}

/* Where the integrator stops: the profile's points (its kinks) and the rows that write a
 * snapshot and checkpoint (the state there must be the integrator's); the other rows are
 * interpolated (fem_transient_run_dense). */
static unsigned char *profile_stops(const case_profile *prof, const double *tout,
                                     const unsigned char *is_row, long n_out, double dt,
                                     hb_error *err) {
  unsigned char *stop = hb_calloc((size_t)n_out + 1, 1, err);
  int np = case_profile_num_points(prof), k = 0;
  for (long i = 0; stop && i < n_out; i++) {
    double tp = -1, v, ta;
    while (k < np && (case_profile_point(prof, k, &tp, &v, &ta), tp < tout[i] - 1e-9 * dt)) k++;
    /* a profile point, or a row on one (run_profile_times keeps one output there) */
    stop[i] = !is_row[i] || (k < np && tp <= tout[i] + 1e-9 * dt);
  }
  return stop;
}

static unsigned char *stops(const out_ctx *x, const double *tout, long n_out, hb_error *err) {
  unsigned char *stop = profile_stops(x->c->prof, tout, x->is_row, n_out,
                                      x->c->rc->tr.history_every_s, err);
  double next = x->next_snapshot_s;
  for (long i = 0; stop && i < n_out; i++) {
    if (x->is_row[i] && x->snapshot_every_s > 0 && tout[i] + 1e-6 >= next) {
      stop[i] = 1;
      next += x->snapshot_every_s;
    }
  }
  return stop;
}

int run_transient(run_case *rc, const case_profile *prof, const run_transient_opts *to,
                  fem_transient_stats *st, hb_error *err) {
  double t0 = hb_time_s();
  const run_opts *o = to->run;
  tr_ctx c = {.rc = rc, .prof = prof, .err = err};
  out_ctx x = {.c = &c, .o = o, .dir = to->dir, .duration_s = case_profile_duration_s(prof),
               .snapshot_every_s = rc->tr.snapshot_every_s};
  x.next_snapshot_s = x.snapshot_every_s;
  x.h.nprobe = case_num_probes(rc->thermal);
  double *probe = hb_calloc((size_t)x.h.nprobe + 1, sizeof *probe, err), *tout = NULL;
  fem_transient *tr = NULL;
  int r = probe ? HB_OK : HB_ERR_MEM, interrupted = 0;
  x.probe_k = probe;
  char path[4200];
  if (r == HB_OK) r = hb_mkdir_p(to->dir, err);
  snprintf(path, sizeof path, "%s/plots", to->dir);
  if (r == HB_OK) r = hb_mkdir_p(path, err);
  if (r == HB_OK) r = start_cold(&c, o, &tr, err);
  x.tr = tr;
  snprintf(path, sizeof path, "%s/history.csv.part", to->dir);
  if (r == HB_OK && !(x.f = fopen(path, "w")))
    r = hb_fail(err, HB_ERR_IO, "%s/history.csv: cannot write: %s", to->dir, strerror(errno));
  if (r == HB_OK) csv_header(x.f, rc->thermal);
  if (r == HB_OK && to->resume) r = resume(&x, tr, err);
  long n_out = 0;
  unsigned char *is_row = NULL;
  if (r == HB_OK)
    r = run_profile_times(prof, fem_transient_time(tr), rc->tr.history_every_s, x.duration_s,
                          &tout, &is_row, &n_out, err);
  x.is_row = is_row;
  unsigned char *stop = r == HB_OK ? stops(&x, tout, n_out, err) : NULL;
  if (r == HB_OK && !stop) r = HB_ERR_MEM;
  if (r == HB_OK && n_out > 0)
    r = fem_transient_run_dense(tr, tout, stop, (int)n_out, on_output, &x, err);
  free(stop);
  if (r == HB_ERR_INTERRUPT) {
    interrupted = 1;
    hb_error e2 = {0};
    write_checkpoint(&x, &e2);
  }
  if (tr) fem_transient_get_stats(tr, st);
  if ((r == HB_OK || interrupted) && x.f) {
    hb_error e2 = {0};
    int f = finish(&x, st, interrupted, hb_time_s() - t0, interrupted ? &e2 : err);
    if (r == HB_OK) r = f;
  }
  if (x.f) fclose(x.f);
  fem_transient_destroy(&tr);
  hist_free(&x.h);
  run_speed_table_free(&c.table);
  free(probe), free(tout), free(is_row);
  return r;
}

/* ---- a transient's fields, no files (run_impl.h) ------------------------------------------ */

typedef struct fields_ctx {
  tr_ctx *c;
  const run_opts *o;
  const unsigned char *is_row;
  long k_out, n, n_dof;
  double *fields, duration_s;
} fields_ctx;

static int on_field(double t_s, const double *temp_k, const fem_transient_stats *st, void *user,
                    hb_error *err) {
  (void)st;
  fields_ctx *x = user;
  if (!x->is_row[x->k_out++]) return HB_OK;
  memcpy(x->fields + (size_t)x->n++ * x->n_dof, temp_k, (size_t)x->n_dof * sizeof *temp_k);
  if (x->o && x->o->progress && x->o->progress("transient", t_s / x->duration_s, x->o->user))
    return hb_fail(err, HB_ERR_INTERRUPT, "interrupted at t = %.0f s", t_s);
  return HB_OK;
}

int run_transient_fields(run_case *rc, const run_opts *o, const case_profile *prof, double dt_s,
                         long *n_fields, double **fields, hb_error *err) {
  hb_int n = fem_num_dofs(case_problem(rc->thermal));
  tr_ctx c = {.rc = rc, .prof = prof, .err = err};
  fields_ctx x = {.c = &c, .o = o, .n_dof = n, .duration_s = case_profile_duration_s(prof)};
  double *tout = NULL;
  unsigned char *is_row = NULL;
  fem_transient *tr = NULL;
  long n_out = 0, n_rows = 0;
  *n_fields = 0, *fields = NULL;
  int r = start_cold(&c, o, &tr, err);
  if (r == HB_OK) r = run_profile_times(prof, 0, dt_s, x.duration_s, &tout, &is_row, &n_out, err);
  for (long i = 0; r == HB_OK && i < n_out; i++) n_rows += is_row[i];
  if (r == HB_OK && !(x.fields = hb_calloc((size_t)n_rows * n + 1, sizeof *x.fields, err)))
    r = HB_ERR_MEM;
  x.is_row = is_row;
  unsigned char *stop = r == HB_OK ? profile_stops(prof, tout, is_row, n_out, dt_s, err) : NULL;
  if (r == HB_OK && !stop) r = HB_ERR_MEM;
  if (r == HB_OK && n_out > 0)
    r = fem_transient_run_dense(tr, tout, stop, (int)n_out, on_field, &x, err);
  free(stop);
  fem_transient_destroy(&tr);
  run_speed_table_free(&c.table);
  free(tout), free(is_row);
  if (r < 0) {
    free(x.fields);
    return r;
  }
  *n_fields = x.n, *fields = x.fields;
  return HB_OK;
}
