/* dyn_run — one model run reduced to per-row load summaries, cached on disk by a hash of
 * every input (dynamics.h, section "load summaries with a disk cache").
 *
 * Row forces: dyn_model_sample.row_radial_n / row_axial_n (bearing frame, on the journal).
 * Decimated series: entry i takes the first sample with t_s >= i series_dt_s. Cache key: a
 * canonical byte string built field by field (key_*), hashed with 64-bit FNV-1a
 * (offset 0xcbf29ce484222325, prime 0x100000001b3). */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "dynamics/dynamics.h"

#define KEY_MAX 8192
static const char MAGIC[8] = {'H', 'B', 'D', 'Y', 'N', 'R', 'U', 'N'};


/* ---- canonical key ------------------------------------------------------------------ */

typedef struct key_buf {
  unsigned char b[KEY_MAX];
  size_t n;
  int overflow;
} key_buf;

static void key_u64(key_buf *k, uint64_t v) {
  if (k->n + 8 > KEY_MAX) {
    k->overflow = 1;
    return;
  }
  for (int i = 0; i < 8; i++) k->b[k->n++] = (unsigned char)(v >> (8 * i)); /* little-endian */
}
static void key_int(key_buf *k, long long v) { key_u64(k, (uint64_t)v); }
static void key_dbl(key_buf *k, double v) {
  uint64_t u;
  memcpy(&u, &v, sizeof u); /* IEEE-754 bit pattern: exact, no formatting */
  key_u64(k, u);
}
static void key_str(key_buf *k, const char *s) {
  size_t n = strlen(s);
  key_int(k, (long long)n);
  for (size_t i = 0; i < n && !k->overflow; i++) {
    if (k->n + 1 > KEY_MAX)
      k->overflow = 1;
    else
      k->b[k->n++] = (unsigned char)s[i];
  }
}

/* Every field of the vehicle and track tables (dynamics.h), in table order. */
#define KEY_FIELD(name, def, lo, hi, doc) key_dbl(k, p->name);
static void key_vehicle(key_buf *k, const dyn_vehicle_params *p) {
  DYN_VEHICLE_PARAMS(KEY_FIELD)
  key_int(k, (long long)p->tread);
}

static void key_track(key_buf *k, const dyn_track_params *p) { DYN_TRACK_PARAMS(KEY_FIELD) }
static void key_flexws(key_buf *k, const dyn_flexws_params *p) { DYN_FLEXWS_PARAMS(KEY_FIELD) }
static void key_drive(key_buf *k, const dyn_drive_params *p) {
  DYN_DRIVE_PARAMS(KEY_FIELD)
  key_int(k, p->gear_side);
}
#undef KEY_FIELD

static void key_bearing(key_buf *k, const dyn_bearing_params *b) {
  key_int(k, b->rows), key_int(k, b->rollers_per_row);
  key_dbl(k, b->roller_diameter_m), key_dbl(k, b->pitch_diameter_m);
  key_dbl(k, b->alpha0_rad), key_dbl(k, b->alpha_inner_rad), key_dbl(k, b->alpha_outer_rad);
  key_dbl(k, b->roller_length_m), key_dbl(k, b->clearance_m), key_dbl(k, b->stiffness);
  key_dbl(k, b->damping_n_s_m);
}

static void key_wheel(key_buf *k, const dyn_wheel_defects *w) {
  key_dbl(k, w->radius_m), key_int(k, (long long)w->flat);
  key_dbl(k, w->flat_length_m), key_dbl(k, w->flat_depth_m);
  key_dbl(k, w->flat_angle_rad), key_dbl(k, w->flat_wear);
  int np = w->num_polygons < 0                  ? 0
           : w->num_polygons > DYN_MAX_POLYGONS ? DYN_MAX_POLYGONS
                                                : w->num_polygons;
  key_int(k, w->num_polygons);
  for (int i = 0; i < np; i++)
    key_int(k, w->polygons[i].order), key_dbl(k, w->polygons[i].amplitude_m),
        key_dbl(k, w->polygons[i].phase_rad);
}

/* Everything dyn_model_run's result depends on, in a fixed order. */
static void key_build(key_buf *k, const dyn_model_params *p, const dyn_run_opts *o) {
  k->n = 0, k->overflow = 0;
  key_str(k, "hotbox dyn_run");
  key_int(k, DYN_RUN_CACHE_VERSION);
  key_str(k, HOTBOX_VERSION);
  key_int(k, HB_AZIMUTH_BINS), key_int(k, DYN_RUN_SERIES);
  key_vehicle(k, &p->vehicle);
  key_track(k, &p->track);
  key_bearing(k, &p->bearing);
  if (p->fault.type != DYN_FAULT_NONE) { /* a healthy bearing's key is what it was before */
    const dyn_bearing_fault *f = &p->fault;
    key_str(k, "fault");
    key_int(k, (long long)f->type), key_int(k, f->row), key_int(k, p->fault_box);
    key_dbl(k, f->length_m), key_dbl(k, f->depth_m), key_dbl(k, f->angle_rad);
  }
  key_int(k, p->use_defects != 0);
  for (int j = 0; p->use_defects && j < DYN_MODEL_NWHEEL; j++) key_wheel(k, &p->wheel[j]);
  key_int(k, p->use_irregularity != 0);
  if (p->use_irregularity) {
    key_int(k, (long long)p->irr.spectrum);
    key_dbl(k, p->irr.lambda_min_m), key_dbl(k, p->irr.lambda_max_m);
    key_int(k, p->irr.n_lines), key_u64(k, (uint64_t)p->irr.seed);
  }
  key_int(k, p->use_creep != 0), key_dbl(k, p->car_lateral_force_n);
  for (int j = 0; j < DYN_MODEL_NWHEELSET; j++) key_dbl(k, p->wheelset_y0_m[j]);
  key_dbl(k, p->dt_s), key_dbl(k, p->dt_safety);
  if (p->use_drive) { /* a trailer's key is what it was before the drive existed */
    key_str(k, "drive");
    key_int(k, p->use_traction != 0), key_int(k, p->use_mesh_ripple != 0);
    key_drive(k, &p->drive);
  }
  if (p->wheelset_modes > 0) { /* a rigid wheelset's key is what it was before */
    key_str(k, "flexws");
    key_int(k, p->wheelset_modes);
    key_flexws(k, &p->flexws);
  }
  key_dbl(k, o->speed_m_s), key_dbl(k, o->distance_m), key_dbl(k, o->run_in_m);
  key_dbl(k, o->output_hz);
}

uint64_t dyn_run_hash(const dyn_model_params *p, const dyn_run_opts *o) {
  key_buf *kb = malloc(sizeof *kb); /* 8 KB: not on the stack */
  if (!kb) return 0;
  key_build(kb, p, o);
  uint64_t h = hb_fnv1a(HB_FNV_OFFSET, kb->b, kb->n);
  free(kb);
  return h;
}

/* ---- cache file --------------------------------------------------------------------- */

typedef struct file_head {
  char magic[8];
  uint32_t version, summary_size;
  uint64_t hash, key_len;
} file_head;

/* 1: a valid entry for key k was read into out; 0: missing (*present = 0) or invalid. */
static int cache_read(const char *path, const key_buf *k, uint64_t hash, dyn_load_summary *out,
                      int *present) {
  FILE *f = fopen(path, "rb");
  *present = f != NULL;
  if (!f) return 0;
  int ok = 0;
  file_head h;
  unsigned char *key = NULL;
  uint64_t sum;
  if (fread(&h, sizeof h, 1, f) != 1) goto done;
  if (memcmp(h.magic, MAGIC, sizeof MAGIC) || h.version != DYN_RUN_CACHE_VERSION ||
      h.summary_size != sizeof *out || h.hash != hash || h.key_len != k->n)
    goto done;
  key = malloc(k->n ? k->n : 1);
  if (!key || fread(key, 1, k->n, f) != k->n || memcmp(key, k->b, k->n)) goto done;
  /* read in place (the summary is 0.5 MB): the caller clears out again on a miss */
  if (fread(out, sizeof *out, 1, f) != 1 || fread(&sum, sizeof sum, 1, f) != 1) goto done;
  if (sum != hb_fnv1a(HB_FNV_OFFSET, out, sizeof *out) || fgetc(f) != EOF) goto done;
  ok = 1;
done:
  free(key);
  fclose(f);
  return ok;
}

/* Bounds of a cache entry's fields (a checksum only proves the bytes are the ones written,
 * not that a program wrote sensible ones): forces up to DYN_RUN_FORCE_MAX_N (10 MN, thirty
 * times the static load of a 34 t axle's box and above any flat impact of seeds 002/004),
 * powers up to DYN_RUN_POWER_MAX_W (10 MW, ten times a traction motor). */
#define DYN_RUN_FORCE_MAX_N 1e7
#define DYN_RUN_POWER_MAX_W 1e7

typedef struct entry_check {
  const char *path;
  hb_error *err;
  int bad;
} entry_check;

/* One field in [lo, hi] (finite); the first failure sets the message. */
static void field_in(entry_check *e, const char *name, double v, double lo, double hi) {
  if (e->bad || (isfinite(v) && v >= lo && v <= hi)) return;
  e->bad = 1;
  hb_fail(e->err, HB_ERR_VALUE,
          "%s: dynamics cache: %s = %.9g outside [%g, %g] (its checksum matches, so it was "
          "written with this value: delete the file to recompute)", e->path, name, v, lo, hi);
}

static void check_forces(entry_check *e, const dyn_load_summary *s) {
  const double F = DYN_RUN_FORCE_MAX_N;
  for (int k = 0; k < DYN_MODEL_NBOX; k++) {
    field_in(e, "roller_peak_n", s->roller_peak_n[k], 0, F);
    for (int r = 0; r < s->rows; r++) {
      field_in(e, "row_mean_n", s->row_mean_n[k][r], 0, F);
      field_in(e, "row_rms_n", s->row_rms_n[k][r], 0, F);
      field_in(e, "row_peak_n", s->row_peak_n[k][r], 0, F);
      field_in(e, "axial_mean_n", s->axial_mean_n[k][r], -F, F);
      field_in(e, "axial_rms_n", s->axial_rms_n[k][r], 0, F);
      field_in(e, "axial_peak_n", s->axial_peak_n[k][r], 0, F);
      field_in(e, "damping_power_w", s->damping_power_w[k][r], -DYN_RUN_POWER_MAX_W,
               DYN_RUN_POWER_MAX_W);
      for (int b = 0; b < HB_AZIMUTH_BINS; b++) {
        field_in(e, "bin_mean_n", s->bin_mean_n[k][r][b], 0, F);
        field_in(e, "bin_count", (double)s->bin_count[k][r][b], 0,
                 (double)s->n_samples * s->rollers_per_row);
      }
      for (int i = 0; i < s->series_n; i++) {
        field_in(e, "series_radial_n", s->series_radial_n[k][r][i], 0, F);
        field_in(e, "series_axial_n", s->series_axial_n[k][r][i], -F, F);
      }
    }
  }
  for (int j = 0; j < DYN_MODEL_NWHEELSET; j++) {
    field_in(e, "motor_power_w", s->motor_power_w[j], -DYN_RUN_POWER_MAX_W, DYN_RUN_POWER_MAX_W);
    field_in(e, "traction_n", s->traction_n[j], -F, F);
    field_in(e, "mesh_rms_n", s->mesh_rms_n[j], 0, F);
  }
}

/* Counts consistent with the run the key describes and with each other (series_n bounds the
 * series the heat module reads), then every force and power within physical bounds. */
static int check_entry(const char *path, const dyn_model_params *p, const dyn_run_opts *o,
                       const dyn_load_summary *s, hb_error *err) {
  entry_check e = {path, err, 0};
  double t_run = o->distance_m / o->speed_m_s, dt = t_run / DYN_RUN_SERIES;
  field_in(&e, "speed_m_s", s->speed_m_s, o->speed_m_s, o->speed_m_s);
  field_in(&e, "rows", s->rows, p->bearing.rows, p->bearing.rows);
  field_in(&e, "rollers_per_row", s->rollers_per_row, p->bearing.rollers_per_row,
           p->bearing.rollers_per_row);
  field_in(&e, "duration_s", s->duration_s, 0, t_run * (1 + 1e-9) + 1);
  field_in(&e, "n_samples", (double)s->n_samples, 1, 1e10);
  field_in(&e, "series_n", s->series_n, 1, fmin(DYN_RUN_SERIES, (double)s->n_samples));
  field_in(&e, "series_dt_s", s->series_dt_s, dt * (1 - 1e-9), dt * (1 + 1e-9));
  if (!e.bad) check_forces(&e, s);
  return e.bad ? HB_ERR_VALUE : HB_OK;
}

static int cache_write(const char *path, const key_buf *k, uint64_t hash, const dyn_load_summary *s,
                       hb_error *err) {
  file_head h;
  memset(&h, 0, sizeof h);
  memcpy(h.magic, MAGIC, sizeof MAGIC);
  h.version = DYN_RUN_CACHE_VERSION;
  h.summary_size = sizeof *s;
  h.hash = hash;
  h.key_len = k->n;
  uint64_t sum = hb_fnv1a(HB_FNV_OFFSET, s, sizeof *s);
  hb_out o;
  HB_CALL(hb_out_open(&o, path, err));
  fwrite(&h, sizeof h, 1, o.f);
  fwrite(k->b, 1, k->n, o.f);
  fwrite(s, sizeof *s, 1, o.f);
  fwrite(&sum, sizeof sum, 1, o.f);
  if (hb_out_commit(&o, err) < 0) return hb_error_prefix(err, "dyn_run cache");
  return HB_OK;
}

/* ---- accumulation ------------------------------------------------------------------- */

typedef struct dyn_run_acc {
  dyn_load_summary *s;
  dyn_sample_stats st; /* the per-sample reduction shared with `hotbox dynamics` */
  double distance_m;
  dyn_run_progress_fn progress;
  void *user;
  int stopped;
} dyn_run_acc;

/* The decimated series: entry i is the first sample at or after i series_dt_s. */
static void add_series(dyn_load_summary *s, const dyn_model_sample *m) {
  if (s->series_n >= DYN_RUN_SERIES || m->t_s < s->series_n * s->series_dt_s * (1 - 1e-12))
    return;
  for (int k = 0; k < DYN_MODEL_NBOX; k++)
    for (int r = 0; r < s->rows; r++) {
      s->series_radial_n[k][r][s->series_n] = m->row_radial_n[k][r];
      s->series_axial_n[k][r][s->series_n] = m->row_axial_n[k][r];
    }
  s->series_n++;
}

static int on_sample(const dyn_model_sample *m, void *user) {
  dyn_run_acc *a = user;
  dyn_load_summary *s = a->s;
  dyn_sample_stats_add(&a->st, m);
  add_series(s, m);
  if (a->progress && a->progress(m->t_s * s->speed_m_s / a->distance_m, a->user)) {
    a->stopped = 1;
    return 1;
  }
  return 0;
}

/* The summary's statistics from the run's (bins never visited: 0). */
static void summarise(const dyn_sample_stats *st, dyn_load_summary *s) {
  long n = st->n;
  s->n_samples = n;
  s->duration_s = st->t_last_s;
  for (int k = 0; k < DYN_MODEL_NBOX; k++) {
    s->roller_peak_n[k] = fmax(0, st->roller[k].peak);
    for (int r = 0; r < s->rows; r++) {
      const dyn_stat *f = &st->radial[k][r], *fa = &st->axial[k][r];
      s->row_mean_n[k][r] = dyn_stat_mean(f, n);
      s->row_rms_n[k][r] = dyn_stat_rms(f, n);
      s->row_peak_n[k][r] = f->peak;
      s->axial_mean_n[k][r] = dyn_stat_mean(fa, n);
      s->axial_rms_n[k][r] = dyn_stat_rms(fa, n);
      s->axial_peak_n[k][r] = fmax(fabs(fa->peak), fabs(fa->min));
      s->damping_power_w[k][r] = dyn_sample_stats_damping_w(st, k, r);
      for (int b = 0; b < HB_AZIMUTH_BINS; b++) {
        s->bin_count[k][r][b] = st->bin_count[k][r][b];
        s->bin_mean_n[k][r][b] = st->bin_count[k][r][b] ? dyn_sample_stats_bin_mean(st, k, r, b) : 0;
      }
    }
  }
  for (int j = 0; j < DYN_MODEL_NWHEELSET; j++) {
    s->motor_power_w[j] = dyn_stat_mean(&st->power[j], n);
    s->traction_n[j] = dyn_stat_mean(&st->traction[j], n);
    s->mesh_rms_n[j] = dyn_stat_rms(&st->mesh[j], n);
  }
}

static int dyn_run_model(const dyn_model_params *p, const dyn_run_opts *o, dyn_load_summary *s,
                     hb_error *err) {
  dyn_run_acc *a = hb_calloc(1, sizeof *a, err);
  if (!a) return HB_ERR_MEM;
  a->s = s;
  a->distance_m = o->distance_m;
  a->progress = o->progress;
  a->user = o->user;
  s->speed_m_s = o->speed_m_s;
  s->rows = p->bearing.rows;
  s->rollers_per_row = p->bearing.rollers_per_row;
  s->series_dt_s = o->distance_m / (o->speed_m_s * DYN_RUN_SERIES);
  dyn_sample_stats_init(&a->st, s->rows, s->rollers_per_row);
  dyn_model *m = NULL;
  int rc = HB_OK;
  dyn_model_opts mo = {.speed_m_s = o->speed_m_s,
                       .distance_m = o->distance_m,
                       .run_in_m = o->run_in_m,
                       .output_hz = o->output_hz,
                       .output = on_sample,
                       .user = a};
  HB_TRY(dyn_model_create(p, &m, err));
  HB_TRY(dyn_model_run(m, &mo, err));
  if (a->stopped)
    HB_TRY(hb_fail(err, HB_ERR_INTERRUPT, "dyn_run: stopped by the progress callback"));
  if (a->st.n == 0) HB_TRY(hb_fail(err, HB_ERR_VALUE, "dyn_run: the run produced no sample"));
  summarise(&a->st, s);
done:
  dyn_model_destroy(&m);
  free(a);
  return rc;
}

/* ---- entry -------------------------------------------------------------------------- */

/* The entry's file and lock paths under cache_dir; HB_OK or an error. */
static int cache_paths(const dyn_run_opts *o, uint64_t hash, char *path, size_t np, char *lpath,
                       size_t nl, hb_error *err) {
  if (snprintf(path, np, "%s/dyn_%016llx.bin", o->cache_dir, (unsigned long long)hash) >= (int)np)
    return hb_fail(err, HB_ERR_IO, "dyn_run: cache path too long under %s", o->cache_dir);
  snprintf(lpath, nl, "%s/dyn_%016llx.lock", o->cache_dir, (unsigned long long)hash);
  return HB_OK;
}

/* Looks the entry of key k up in file path: *hit = 1 and *out filled when it is there and
 * valid; *present = 1 when a file was there at all. An entry with a matching checksum but
 * fields out of bounds is an error. */
static int cache_lookup(const char *path, const key_buf *k, uint64_t hash,
                        const dyn_model_params *p, const dyn_run_opts *o, dyn_load_summary *out,
                        int *hit, int *present, hb_error *err) {
  *hit = *present = 0;
  if (access(path, F_OK) == 0) HB_CALL(hb_check_regular_file(path, err)); /* no FIFO, no dir */
  if (!cache_read(path, k, hash, out, present)) {
    memset(out, 0, sizeof *out);
    return HB_OK;
  }
  HB_CALL(check_entry(path, p, o, out, err));
  *hit = 1;
  return HB_OK;
}

static int check_args(const dyn_model_params *p, const dyn_run_opts *o, dyn_load_summary *out,
                      hb_error *err) {
  if (!p || !o || !out) return hb_fail(err, HB_ERR_VALUE, "dyn_run: NULL argument");
  memset(out, 0, sizeof *out);
  if (o->status) *o->status = DYN_CACHE_OFF;
  if (!(isfinite(o->distance_m) && o->distance_m > 0))
    return hb_fail(err, HB_ERR_VALUE, "dyn_run: distance_m = %g must be > 0", o->distance_m);
  return HB_OK;
}

int dyn_run_cache_load(const dyn_model_params *p, const dyn_run_opts *o, dyn_load_summary *out,
                       int *hit, hb_error *err) {
  *hit = 0;
  HB_CALL(check_args(p, o, out, err));
  if (!o->cache_dir) return HB_OK;
  key_buf *k = hb_calloc(1, sizeof *k, err);
  if (!k) return HB_ERR_MEM;
  key_build(k, p, o);
  uint64_t hash = hb_fnv1a(HB_FNV_OFFSET, k->b, k->n);
  char path[4096], lpath[4200];
  int present, rc = k->overflow ? hb_fail(err, HB_ERR_VALUE, "dyn_run: cache key too long")
                                : cache_paths(o, hash, path, sizeof path, lpath, sizeof lpath, err);
  if (rc == HB_OK) rc = cache_lookup(path, k, hash, p, o, out, hit, &present, err);
  if (rc == HB_OK && *hit && o->status) *o->status = DYN_CACHE_HIT;
  free(k);
  return rc;
}

int dyn_run(const dyn_model_params *p, const dyn_run_opts *o, dyn_load_summary *out,
            hb_error *err) {
  HB_CALL(check_args(p, o, out, err));
  if (!o->cache_dir) return dyn_run_model(p, o, out, err);

  int rc = HB_OK;
  hb_lock lock = HB_LOCK_NONE;
  key_buf *k = hb_calloc(1, sizeof *k, err);
  if (!k) return HB_ERR_MEM;
  key_build(k, p, o);
  if (k->overflow) HB_TRY(hb_fail(err, HB_ERR_VALUE, "dyn_run: cache key too long"));
  uint64_t hash = hb_fnv1a(HB_FNV_OFFSET, k->b, k->n);
  if (hb_mkdir_p(o->cache_dir, err) < 0) {
    rc = hb_error_prefix(err, "dyn_run cache_dir");
    goto done;
  }
  char path[4096], lpath[4200];
  HB_TRY(cache_paths(o, hash, path, sizeof path, lpath, sizeof lpath, err));
  /* The entry's lock from the look-up to the write: a second process (a study's worker, a
   * run beside) that needs the same entry waits and then reads it, not computing it twice;
   * the file itself is written atomically either way (hb_out). */
  HB_TRY(hb_lock_wait(&lock, lpath, err));
  int hit, present;
  HB_TRY(cache_lookup(path, k, hash, p, o, out, &hit, &present, err));
  if (hit) {
    if (o->status) *o->status = DYN_CACHE_HIT;
    goto done;
  }
  HB_TRY(dyn_run_model(p, o, out, err));
  HB_TRY(cache_write(path, k, hash, out, err));
  if (o->status) *o->status = present ? DYN_CACHE_REPLACED : DYN_CACHE_MISS;
done:
  hb_lock_release(&lock);
  free(k);
  return rc;
}
