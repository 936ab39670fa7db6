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
  key_int(k, DYN_RUN_BINS), key_int(k, DYN_RUN_SERIES);
  key_vehicle(k, &p->vehicle);
  key_track(k, &p->track);
  key_bearing(k, &p->bearing);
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

typedef struct run_acc {
  dyn_load_summary *s;
  double sum[DYN_MODEL_NBOX][2], sumsq[DYN_MODEL_NBOX][2];
  double asum[DYN_MODEL_NBOX][2], asumsq[DYN_MODEL_NBOX][2];
  double bin_sum[DYN_MODEL_NBOX][2][DYN_RUN_BINS];
  double mesh_sumsq[DYN_MODEL_NWHEELSET];
  double distance_m;
  dyn_run_progress_fn progress;
  void *user;
  int stopped;
} run_acc;

static void bin_rollers(run_acc *a, const dyn_model_sample *m, int k) {
  dyn_load_summary *s = a->s;
  int z = s->rollers_per_row;
  for (int j = 0; j < z; j++) {
    int b = (int)(m->psi_rad[k][j] / (2 * HB_PI) * DYN_RUN_BINS);
    b = b < 0 ? 0 : b >= DYN_RUN_BINS ? DYN_RUN_BINS - 1 : b;
    for (int r = 0; r < s->rows; r++) {
      a->bin_sum[k][r][b] += m->roller_n[k][(size_t)r * z + j];
      s->bin_count[k][r][b]++;
    }
  }
}

static void add_sample(run_acc *a, const dyn_model_sample *m) {
  dyn_load_summary *s = a->s;
  int first = s->n_samples == 0, ser = s->series_n < DYN_RUN_SERIES &&
                                       m->t_s >= s->series_n * s->series_dt_s * (1 - 1e-12);
  for (int k = 0; k < DYN_MODEL_NBOX; k++) {
    if (m->roller_max_n[k] > s->roller_peak_n[k]) s->roller_peak_n[k] = m->roller_max_n[k];
    for (int r = 0; r < s->rows; r++) {
      double f = m->row_radial_n[k][r], fa = m->row_axial_n[k][r];
      a->sum[k][r] += f, a->sumsq[k][r] += f * f;
      a->asum[k][r] += fa, a->asumsq[k][r] += fa * fa;
      if (first || f > s->row_peak_n[k][r]) s->row_peak_n[k][r] = f;
      if (first || fabs(fa) > s->axial_peak_n[k][r]) s->axial_peak_n[k][r] = fabs(fa);
      if (ser) {
        s->series_radial_n[k][r][s->series_n] = f;
        s->series_axial_n[k][r][s->series_n] = fa;
      }
    }
    bin_rollers(a, m, k);
  }
  s->series_n += ser;
  for (int j = 0; j < DYN_MODEL_NWHEELSET; j++) {
    s->motor_power_w[j] += m->motor_power_w[j]; /* sums until run_model divides */
    s->traction_n[j] += m->traction_n[j];
    a->mesh_sumsq[j] += m->mesh_force_n[j] * m->mesh_force_n[j];
  }
}

static int on_sample(const dyn_model_sample *m, void *user) {
  run_acc *a = user;
  dyn_load_summary *s = a->s;
  add_sample(a, m);
  for (int k = 0; k < DYN_MODEL_NBOX; k++)
    for (int r = 0; r < s->rows; r++)
      s->damping_power_w[k][r] = m->t_s > 0 ? m->row_damping_j[k][r] / m->t_s
                                            : m->row_damping_w[k][r];
  s->duration_s = m->t_s;
  s->n_samples++;
  if (a->progress && a->progress(m->t_s * s->speed_m_s / a->distance_m, a->user)) {
    a->stopped = 1;
    return 1;
  }
  return 0;
}

static int run_model(const dyn_model_params *p, const dyn_run_opts *o, dyn_load_summary *s,
                     hb_error *err) {
  run_acc *a = hb_calloc(1, sizeof *a, err);
  if (!a) return HB_ERR_MEM;
  a->s = s;
  a->distance_m = o->distance_m;
  a->progress = o->progress;
  a->user = o->user;
  s->speed_m_s = o->speed_m_s;
  s->rows = p->bearing.rows;
  s->rollers_per_row = p->bearing.rollers_per_row;
  s->series_dt_s = o->distance_m / (o->speed_m_s * DYN_RUN_SERIES);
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
  if (s->n_samples == 0) HB_TRY(hb_fail(err, HB_ERR_VALUE, "dyn_run: the run produced no sample"));
  for (int k = 0; k < DYN_MODEL_NBOX; k++)
    for (int r = 0; r < s->rows; r++) {
      s->row_mean_n[k][r] = a->sum[k][r] / s->n_samples;
      s->row_rms_n[k][r] = sqrt(a->sumsq[k][r] / s->n_samples);
      s->axial_mean_n[k][r] = a->asum[k][r] / s->n_samples;
      s->axial_rms_n[k][r] = sqrt(a->asumsq[k][r] / s->n_samples);
      for (int b = 0; b < DYN_RUN_BINS; b++)
        s->bin_mean_n[k][r][b] =
            s->bin_count[k][r][b] ? a->bin_sum[k][r][b] / s->bin_count[k][r][b] : 0;
    }
  for (int j = 0; j < DYN_MODEL_NWHEELSET; j++) {
    s->motor_power_w[j] /= s->n_samples, s->traction_n[j] /= s->n_samples;
    s->mesh_rms_n[j] = sqrt(a->mesh_sumsq[j] / s->n_samples);
  }
done:
  dyn_model_destroy(&m);
  free(a);
  return rc;
}

/* ---- entry -------------------------------------------------------------------------- */

int dyn_run(const dyn_model_params *p, const dyn_run_opts *o, dyn_load_summary *out,
            hb_error *err) {
  if (!p || !o || !out) return hb_fail(err, HB_ERR_VALUE, "dyn_run: NULL argument");
  memset(out, 0, sizeof *out);
  if (o->status) *o->status = DYN_CACHE_OFF;
  if (!(isfinite(o->distance_m) && o->distance_m > 0))
    return hb_fail(err, HB_ERR_VALUE, "dyn_run: distance_m = %g must be > 0", o->distance_m);
  if (!o->cache_dir) return run_model(p, o, out, err);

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
  char path[4096];
  if (snprintf(path, sizeof path, "%s/dyn_%016llx.bin", o->cache_dir, (unsigned long long)hash) >=
      (int)sizeof path)
    HB_TRY(hb_fail(err, HB_ERR_IO, "dyn_run: cache path too long under %s", o->cache_dir));
  /* The entry's lock from the look-up to the write: a second process (a study's worker, a
   * run beside) that needs the same entry waits and then reads it, not computing it twice;
   * the file itself is written atomically either way (hb_out). */
  char lpath[4200];
  snprintf(lpath, sizeof lpath, "%s/dyn_%016llx.lock", o->cache_dir, (unsigned long long)hash);
  HB_TRY(hb_lock_wait(&lock, lpath, err));
  int present;
  if (cache_read(path, k, hash, out, &present)) {
    if (o->status) *o->status = DYN_CACHE_HIT;
    goto done;
  }
  memset(out, 0, sizeof *out);
  HB_TRY(run_model(p, o, out, err));
  HB_TRY(cache_write(path, k, hash, out, err));
  if (o->status) *o->status = present ? DYN_CACHE_REPLACED : DYN_CACHE_MISS;
done:
  hb_lock_release(&lock);
  free(k);
  return rc;
}
