/* run_transient — a coupled transient over an operating profile: a table of dynamics runs
 * at [transient] speeds_kmh (cached), its load moments and azimuth bins interpolated
 * linearly in speed; at every residual evaluation of IDA the speed and ambient of the
 * profile at t and the field T set every load (friction at the viscosity of the current
 * contact temperature, films, radiation): fem_transient's tdep callback. Outputs: history
 * rows (appended to history.csv.part, renamed to history.csv at the end or on interrupt),
 * VTU snapshots, a checkpoint at the start and at each snapshot for --resume, plots.
 * Sources: docs/references.md. */
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "report/report.h"
#include "run/run_impl.h"

#define CK_MAGIC "HBTRANS2" /* HBTRANS1: before the input hashes */
#define CK_MAGIC_OLD "HBTRANS1"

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
  double ck_t_s; /* time of the checkpoint on disk (written or resumed from), -1: none */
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

/* ---- checkpoint ---------------------------------------------------------------------------
 * DIR/checkpoint.bin: magic, unknowns, the three input hashes (ck_hashes), the integrator's
 * state, the history rows written up to it, T, T', FNV-1a of all bytes before it (int64 and
 * doubles in this machine's byte order). Written atomically (temporary name, fsync, rename)
 * after history.csv.part is synced: the rows it counts are on disk before it is. At a
 * snapshot the integrator then restarts from the state just written (restart = 1: IDA at
 * order 1, as a --resume from it does), so that a run resumed from a snapshot's checkpoint
 * repeats the uninterrupted run's steps (the same history up to rounding) instead of
 * differing by the integration tolerance. */

typedef struct ck_hashes {
  uint64_t config;  /* case file, --set overrides, vehicle and heat parameter files */
  uint64_t profile; /* the profile's points (time, speed, ambient) */
  uint64_t mesh;    /* nodes, cells, parts */
} ck_hashes;

typedef struct ck_data {
  ck_hashes h;
  fem_transient_state s;
  int64_t rows;
} ck_data;

#define CK_FIXED_BYTES (8 + 8 + 3 * 8 + 4 * 8 + 8 + 8)
#define CK_TEMP_MAX_K 5000.0 /* a field outside 0 .. 5000 K is no bearing's: a corrupt file */

static ck_hashes input_hashes(const tr_ctx *c) {
  const mesh *m = case_mesh(c->rc->thermal);
  ck_hashes h = {.config = c->rc->input_hash, .profile = HB_FNV_OFFSET, .mesh = HB_FNV_OFFSET};
  for (int i = 0; i < case_profile_num_points(c->prof); i++) {
    double p[3];
    case_profile_point(c->prof, i, &p[0], &p[1], &p[2]);
    h.profile = hb_fnv1a(h.profile, p, sizeof p);
  }
  h.mesh = hb_fnv1a(h.mesh, mesh_coords(m), (size_t)mesh_num_nodes(m) * 3 * sizeof(double));
  h.mesh = hb_fnv1a(h.mesh, mesh_cells(m), (size_t)mesh_num_cells(m) * 8 * sizeof(hb_int));
  h.mesh = hb_fnv1a(h.mesh, mesh_cell_parts(m), (size_t)mesh_num_cells(m) * sizeof(int));
  return h;
}

static int ck_put(FILE *f, uint64_t *sum, const void *p, size_t n) {
  *sum = hb_fnv1a(*sum, p, n);
  return fwrite(p, 1, n, f) == n;
}

/* fsync of the directory after a rename into it (the new name durable too). */
static void sync_dir(const char *dir) {
  int fd = open(dir, O_RDONLY);
  if (fd >= 0) fsync(fd), close(fd);
}

static int write_checkpoint(out_ctx *x, int restart, hb_error *err) {
  hb_int n = fem_num_dofs(case_problem(x->c->rc->thermal));
  double *t = hb_calloc((size_t)n, sizeof *t, err), *dt = hb_calloc((size_t)n, sizeof *dt, err);
  int rc = t && dt ? HB_OK : HB_ERR_MEM;
  ck_data d = {.h = input_hashes(x->c), .rows = x->h.n};
  if (rc == HB_OK) rc = fem_transient_get_state(x->tr, &d.s, t, dt);
  char path[4200], part[4200];
  snprintf(path, sizeof path, "%s/checkpoint.bin", x->dir);
  snprintf(part, sizeof part, "%s/history.csv.part", x->dir);
  if (rc == HB_OK && x->f) rc = hb_file_sync(x->f, part, err); /* the rows first */
  hb_out out;
  if (rc == HB_OK) rc = hb_out_open(&out, path, err);
  if (rc == HB_OK) {
    int64_t nn = n;
    uint64_t sum = HB_FNV_OFFSET;
    int ok = ck_put(out.f, &sum, CK_MAGIC, 8) && ck_put(out.f, &sum, &nn, sizeof nn) &&
             ck_put(out.f, &sum, &d.h.config, 8) && ck_put(out.f, &sum, &d.h.profile, 8) &&
             ck_put(out.f, &sum, &d.h.mesh, 8) && ck_put(out.f, &sum, &d.s.t_s, 8) &&
             ck_put(out.f, &sum, &d.s.energy_in_j, 8) &&
             ck_put(out.f, &sum, &d.s.energy_out_j, 8) &&
             ck_put(out.f, &sum, &d.s.stored_ref_j, 8) && ck_put(out.f, &sum, &d.rows, 8) &&
             ck_put(out.f, &sum, t, (size_t)n * sizeof *t) &&
             ck_put(out.f, &sum, dt, (size_t)n * sizeof *dt);
    ok = ok && fwrite(&sum, sizeof sum, 1, out.f) == 1;
    if (!ok || hb_file_sync(out.f, path, err) < 0) {
      hb_out_abort(&out);
      rc = ok ? err->code : hb_fail(err, HB_ERR_IO, "%s: write failed", path);
    } else {
      rc = hb_out_commit(&out, err);
      if (rc == HB_OK) sync_dir(x->dir);
    }
  }
  if (rc == HB_OK) x->ck_t_s = d.s.t_s;
  if (rc == HB_OK && restart) rc = fem_transient_set_state(x->tr, &d.s, t, dt, err);
  free(t), free(dt);
  return rc;
}

static int write_snapshot(out_ctx *x, double t_s, const double *temp_k, hb_error *err) {
  char path[4200];
  snprintf(path, sizeof path, "%s/field_%07.0fs.vtu", x->dir, t_s);
  rep_field f = {"temperature_c", 0, temp_k, -HB_KELVIN_OFFSET};
  HB_CALL(rep_write_vtu(path, case_mesh(x->c->rc->thermal), &f, 1, err));
  x->snapshots++;
  return write_checkpoint(x, 1, err);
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

/* ---- resume ------------------------------------------------------------------------------
 * From DIR/checkpoint.bin (validated: size, magic, unknowns, input hashes, time within the
 * profile, finite energies, temperatures in 0 .. 5000 K, checksum) and the history of the run
 * that wrote it: history.csv.part when present (a run killed or still unfinished; it is the
 * newest), else history.csv. That history must hold at least the checkpoint's rows; rows
 * after them (written after the checkpoint by the killed run) are dropped, since this run
 * writes them again from the checkpoint's time; fewer rows than the checkpoint counts is an
 * error, nothing is truncated then. The kept rows go verbatim into a new history.csv.part,
 * written atomically before the old one is replaced. */

static int ck_fail(const char *path, hb_error *err, const char *hint, const char *what, uint64_t a,
                   uint64_t b) {
  return hb_fail(err, HB_ERR_VALUE,
                 "%s: checkpoint was written for another %s (hash %016llx vs %016llx now)%s", path,
                 what, (unsigned long long)a, (unsigned long long)b, hint);
}

/* The input hashes of the checkpoint against this run's: refused naming what differs. */
static int ck_check_hashes(const char *path, const ck_hashes *f, const ck_hashes *now,
                           hb_error *err) {
  const char *hint = "; run without --resume to start again";
  if (f->config != now->config)
    return ck_fail(path, err, hint,
                   "case configuration (case file, --set overrides, vehicle or heat "
                   "parameter files)",
                   f->config, now->config);
  if (f->profile != now->profile)
    return ck_fail(path, err, hint, "profile", f->profile, now->profile);
  if (f->mesh != now->mesh) return ck_fail(path, err, hint, "mesh", f->mesh, now->mesh);
  return HB_OK;
}

/* Time, rows, energies and temperatures within what this case and profile can give. */
static int ck_check_ranges(const char *path, const ck_data *d, const run_checkpoint_expect *e,
                           hb_int n, const double *t, const double *dt, hb_error *err) {
  double dur = e->duration_s, every = e->history_every_s;
  if (!(d->s.t_s >= 0 && d->s.t_s <= dur * (1 + 1e-12) + 1e-6))
    return hb_fail(err, HB_ERR_VALUE,
                   "%s: checkpoint time t_s = %g s is outside the profile's 0 .. %g s", path,
                   d->s.t_s, dur);
  long max_rows = (long)(dur / every) + e->profile_points + 2;
  if (d->rows < 0 || d->rows > max_rows)
    return hb_fail(err, HB_ERR_VALUE, "%s: checkpoint counts %lld history rows, expected 0 .. %ld",
                   path, (long long)d->rows, max_rows);
  if (!isfinite(d->s.energy_in_j) || !isfinite(d->s.energy_out_j) || !isfinite(d->s.stored_ref_j))
    return hb_fail(err, HB_ERR_VALUE, "%s: checkpoint energies are not finite", path);
  for (hb_int i = 0; i < n; i++) {
    if (!(t[i] > 0 && t[i] <= CK_TEMP_MAX_K))
      return hb_fail(err, HB_ERR_VALUE,
                     "%s: checkpoint temperature %g K of unknown %lld is outside 0 .. %g K", path,
                     t[i], (long long)i, CK_TEMP_MAX_K);
    if (!isfinite(dt[i]))
      return hb_fail(err, HB_ERR_VALUE, "%s: checkpoint dT/dt of unknown %lld is not finite", path,
                     (long long)i);
  }
  return HB_OK;
}

/* The whole file into *buf (the caller frees), *len its bytes. */
static int slurp(const char *path, unsigned char **buf, long *len, hb_error *err) {
  if (access(path, F_OK) == 0) HB_CALL(hb_check_regular_file(path, err));
  FILE *f = fopen(path, "rb");
  if (!f)
    return hb_fail(err, HB_ERR_IO, "%s: cannot open (nothing to resume: run without --resume)",
                   path);
  long m = fseek(f, 0, SEEK_END) == 0 ? ftell(f) : -1;
  *buf = m >= 0 ? hb_calloc((size_t)m + 1, 1, err) : NULL;
  int ok = *buf && fseek(f, 0, SEEK_SET) == 0 && fread(*buf, 1, (size_t)m, f) == (size_t)m;
  fclose(f);
  *len = m;
  if (!ok) return *buf ? hb_fail(err, HB_ERR_IO, "%s: read failed", path) : HB_ERR_MEM;
  return HB_OK;
}

static const unsigned char *ck_get(const unsigned char *p, void *v, size_t n) {
  memcpy(v, p, n);
  return p + n;
}

/* Header and size of the file image b (m bytes) for a case of n unknowns. */
static int ck_parse_head(const char *path, const unsigned char *b, long m, hb_int n, ck_data *d,
                         hb_error *err) {
  long want = CK_FIXED_BYTES + 16L * n;
  if (m >= 8 && !memcmp(b, CK_MAGIC_OLD, 8))
    return hb_fail(err, HB_ERR_VALUE,
                   "%s: a checkpoint of an older hotbox (without the input hashes): run "
                   "without --resume",
                   path);
  if (m < 8 || memcmp(b, CK_MAGIC, 8))
    return hb_fail(err, HB_ERR_PARSE, "%s: not a hotbox transient checkpoint", path);
  int64_t nn = -1;
  if (m >= 16) ck_get(b + 8, &nn, sizeof nn);
  if (m >= 16 && nn != n)
    return hb_fail(err, HB_ERR_VALUE,
                   "%s: checkpoint of %lld unknowns, this case has %lld (another mesh or case)",
                   path, (long long)nn, (long long)n);
  if (m != want)
    return hb_fail(err, HB_ERR_PARSE, "%s: checkpoint is %s (expected %ld bytes, got %ld)", path,
                   m < want ? "truncated" : "too long", want, m);
  const unsigned char *p = b + 16;
  p = ck_get(p, &d->h.config, 8), p = ck_get(p, &d->h.profile, 8), p = ck_get(p, &d->h.mesh, 8);
  p = ck_get(p, &d->s.t_s, 8), p = ck_get(p, &d->s.energy_in_j, 8);
  p = ck_get(p, &d->s.energy_out_j, 8), p = ck_get(p, &d->s.stored_ref_j, 8);
  ck_get(p, &d->rows, 8);
  return HB_OK;
}

int run_checkpoint_read(const char *path, const run_checkpoint_expect *e, run_checkpoint *ck,
                        double *temp_k, double *rate_k_s, hb_error *err) {
  unsigned char *b = NULL;
  long m = 0;
  hb_int n = e->unknowns;
  ck_data d;
  memset(&d, 0, sizeof d);
  int rc = slurp(path, &b, &m, err);
  if (rc == HB_OK) rc = ck_parse_head(path, b, m, n, &d, err);
  if (rc == HB_OK) {
    const unsigned char *p = b + CK_FIXED_BYTES - 8;
    p = ck_get(p, temp_k, (size_t)n * sizeof *temp_k);
    p = ck_get(p, rate_k_s, (size_t)n * sizeof *rate_k_s);
    uint64_t sum;
    ck_get(p, &sum, sizeof sum);
    ck_hashes now = {e->hash_config, e->hash_profile, e->hash_mesh};
    rc = ck_check_hashes(path, &d.h, &now, err);
    if (rc == HB_OK) rc = ck_check_ranges(path, &d, e, n, temp_k, rate_k_s, err);
    if (rc == HB_OK && sum != hb_fnv1a(HB_FNV_OFFSET, b, (size_t)m - 8))
      rc = hb_fail(err, HB_ERR_PARSE, "%s: checkpoint is corrupt (checksum mismatch)", path);
  }
  free(b);
  if (rc == HB_OK) *ck = (run_checkpoint){d.s.t_s, d.s.energy_in_j, d.s.energy_out_j,
                                          d.s.stored_ref_j, (long)d.rows};
  return rc;
}

static int read_checkpoint(const out_ctx *x, hb_int n, ck_data *d, double *t, double *dt,
                           hb_error *err) {
  char path[4200];
  snprintf(path, sizeof path, "%s/checkpoint.bin", x->dir);
  ck_hashes h = input_hashes(x->c);
  run_checkpoint_expect e = {n, h.config, h.profile, h.mesh, x->duration_s,
                             x->c->rc->tr.history_every_s, case_profile_num_points(x->c->prof)};
  run_checkpoint ck;
  HB_CALL(run_checkpoint_read(path, &e, &ck, t, dt, err));
  d->h = h;
  d->s = (fem_transient_state){ck.t_s, ck.energy_in_j, ck.energy_out_j, ck.stored_ref_j};
  d->rows = ck.rows;
  return HB_OK;
}

typedef struct hist_reader {
  history *h;
  const char *path;
  long want, seen; /* rows to keep; rows in the file */
  int ncol;
  double *row, t_ck; /* the checkpoint's time */
  FILE *out;         /* the new history.csv.part: the header and the kept rows verbatim */
} hist_reader;

static int on_hist_row(int line, int ncols, const char *const *f, void *user, hb_error *err) {
  hist_reader *r = user;
  if (line == 1) {
    for (int k = 0; k < ncols; k++) fprintf(r->out, "%s%s", k ? "," : "", f[k]);
    fputc('\n', r->out);
    return HB_OK;
  }
  if (r->seen++ >= r->want) { /* after the checkpoint: must lie after its time */
    double tr;
    if (r->seen == r->want + 1 && hb_parse_double(f[0], &tr) == HB_OK && tr <= r->t_ck - 1e-3)
      return hb_fail(err, HB_ERR_VALUE,
                     "%s:%d: row at t = %g s is not after the checkpoint's t = %g s: the "
                     "history does not belong to this checkpoint",
                     r->path, line, tr, r->t_ck);
    return HB_OK;
  }
  if (ncols != r->ncol)
    return hb_fail(err, HB_ERR_PARSE, "%s:%d: %d columns, expected %d", r->path, line, ncols,
                   r->ncol);
  for (int k = 0; k < ncols; k++)
    if (hb_parse_double(f[k], &r->row[k]) < 0)
      return hb_fail(err, HB_ERR_PARSE, "%s:%d: column %d is not a number", r->path, line, k + 1);
  if (r->row[0] > r->t_ck + 1e-3)
    return hb_fail(err, HB_ERR_VALUE,
                   "%s:%d: row at t = %g s is after the checkpoint's t = %g s but among its "
                   "%ld rows: the history does not belong to this checkpoint",
                   r->path, line, r->row[0], r->t_ck, r->want);
  for (int k = 0; k < ncols; k++) fprintf(r->out, "%s%s", k ? "," : "", f[k]);
  fputc('\n', r->out);
  int np = r->h->nprobe;
  for (int k = 0; k < np; k++) r->row[3 + k] += HB_KELVIN_OFFSET;
  return hist_push(r->h, r->row[0], r->row[1] / 3.6, r->row[2] + HB_KELVIN_OFFSET,
                   r->row[4 + np], r->row[3 + np] + HB_KELVIN_OFFSET, r->row + 3, err);
}

/* The history to continue: history.csv.part (newest), else history.csv. */
static int history_source(const char *dir, char *path, size_t size, hb_error *err) {
  snprintf(path, size, "%s/history.csv.part", dir);
  if (access(path, F_OK) == 0) return HB_OK;
  snprintf(path, size, "%s/history.csv", dir);
  if (access(path, F_OK) == 0) return HB_OK;
  return hb_fail(err, HB_ERR_IO,
                 "%s: neither history.csv.part nor history.csv to resume with: run without "
                 "--resume",
                 dir);
}

/* The checkpoint's rows of the source history into a new history.csv.part (atomic). */
static int resume_history(out_ctx *x, const ck_data *d, hb_error *err) {
  char src[4200], part[4200];
  HB_CALL(history_source(x->dir, src, sizeof src, err));
  snprintf(part, sizeof part, "%s/history.csv.part", x->dir);
  double *row = hb_calloc((size_t)x->h.nprobe + 8, sizeof *row, err);
  if (!row) return HB_ERR_MEM;
  hb_out out;
  int rc = hb_out_open(&out, part, err);
  hist_reader hr = {&x->h, src, (long)d->rows, 0, x->h.nprobe + 5, row, d->s.t_s, out.f};
  if (rc == HB_OK) rc = hb_csv_read(src, x->h.nprobe + 8, on_hist_row, &hr, err);
  if (rc == HB_OK && hr.seen < hr.want)
    rc = hb_fail(err, HB_ERR_VALUE,
                 "%s: %ld rows, the checkpoint at t = %g s needs %ld: the history is shorter "
                 "than the checkpoint (nothing was changed; run without --resume)",
                 src, hr.seen, d->s.t_s, hr.want);
  if (rc == HB_OK) rc = hb_file_sync(out.f, part, err);
  if (rc == HB_OK)
    rc = hb_out_commit(&out, err);
  else if (out.f)
    hb_out_abort(&out);
  if (rc == HB_OK && x->o && x->o->log && hr.seen > hr.want)
    fprintf(x->o->log,
            "  resume: %s had %ld rows after the checkpoint at t = %g s; they are "
            "computed again\n",
            src, hr.seen - hr.want, d->s.t_s);
  free(row);
  return rc;
}

static int resume(out_ctx *x, fem_transient *tr, hb_error *err) {
  hb_int n = fem_num_dofs(case_problem(x->c->rc->thermal));
  double *t = hb_calloc((size_t)n, sizeof *t, err), *dt = hb_calloc((size_t)n, sizeof *dt, err);
  int rc = t && dt ? HB_OK : HB_ERR_MEM;
  ck_data d;
  memset(&d, 0, sizeof d);
  if (rc == HB_OK) rc = read_checkpoint(x, n, &d, t, dt, err);
  if (rc == HB_OK) rc = resume_history(x, &d, err);
  if (rc == HB_OK) rc = fem_transient_set_state(tr, &d.s, t, dt, err);
  if (rc == HB_OK) x->ck_t_s = d.s.t_s;
  while (x->snapshot_every_s > 0 && x->next_snapshot_s <= d.s.t_s + 1e-6)
    x->next_snapshot_s += x->snapshot_every_s;
  free(t), free(dt);
  return rc;
}

/* A fresh start: the previous run's checkpoint goes first (it no longer matches the history
 * being written), then a history.csv.part with only the header. */
static int fresh_history(out_ctx *x, hb_error *err) {
  char path[4200];
  snprintf(path, sizeof path, "%s/checkpoint.bin", x->dir);
  if (remove(path) != 0 && errno != ENOENT)
    return hb_fail(err, HB_ERR_IO, "%s: cannot remove: %s", path, strerror(errno));
  snprintf(path, sizeof path, "%s/history.csv.part", x->dir);
  hb_out out;
  HB_CALL(hb_out_open(&out, path, err));
  csv_header(out.f, x->c->rc->thermal);
  if (hb_file_sync(out.f, path, err) < 0) {
    hb_out_abort(&out);
    return err->code;
  }
  return hb_out_commit(&out, err);
}

/* history.csv.part, fresh or continued, then open for appending. */
static int open_history(out_ctx *x, int resuming, hb_error *err) {
  HB_CALL(resuming ? resume(x, x->tr, err) : fresh_history(x, err));
  char path[4200];
  snprintf(path, sizeof path, "%s/history.csv.part", x->dir);
  if (!(x->f = fopen(path, "a"))) return hb_fail(err, HB_ERR_IO, "%s: cannot write", path);
  /* the initial state (no row yet), unchanged: a run stopped before its first snapshot
   * resumes from t = 0 and repeats the uninterrupted run */
  return resuming ? HB_OK : write_checkpoint(x, 0, err);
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
  x.ck_t_s = -1;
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
  if (r == HB_OK) r = open_history(&x, to->resume, err);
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
  /* An interrupt writes no checkpoint of its own: one at an arbitrary time would restart IDA
   * where the uninterrupted run did not (0.01 K off at rtol 1e-4); the last snapshot's (or the
   * start's) is the integrator's state, and a resume from it repeats the same steps. */
  if (r == HB_ERR_INTERRUPT) {
    interrupted = 1;
    if (o && o->log && x.ck_t_s >= 0)
      fprintf(o->log,
              "  interrupted at t = %.0f s: --resume continues from the checkpoint at t = %.0f s "
              "(the last snapshot; snapshot_every_s sets how much a stop can cost)\n",
              fem_transient_time(tr), x.ck_t_s);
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
