/* dyn_run: a short 300 km/h run on smooth track fills the load summary sensibly (row means
 * at the static share of dyn_bearing_solve_static, azimuth bins symmetric about the top,
 * loaded zone at the top; axial means at the static solution's; the decimated series a
 * subsample of the same record: its mean within sampling error of the row mean); the disk
 * cache hits bit for bit (series and axial fields too), misses on a changed speed or
 * flat, survives truncated and corrupted files (miss and rewrite), and reports a cache
 * directory that cannot be created. */
#include <stddef.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "dynamics/dynamics.h"
#include "testutil.h"

static char dir[256];

static void opts_base(dyn_run_opts *o, dyn_cache_status *st) {
  memset(o, 0, sizeof *o);
  o->speed_m_s = 300 / 3.6;
  o->distance_m = 5;
  o->run_in_m = 2;
  o->output_hz = 0; /* every step */
  o->cache_dir = dir;
  o->status = st;
}

static double timed(const dyn_model_params *p, const dyn_run_opts *o, dyn_load_summary *s,
                    hb_error *err) {
  double t0 = hb_time_s();
  CHECK_OK(dyn_run(p, o, s, err), err);
  return hb_time_s() - t0;
}

static void cache_path(const dyn_model_params *p, const dyn_run_opts *o, char *path, size_t n) {
  snprintf(path, n, "%s/dyn_%016llx.bin", dir, (unsigned long long)dyn_run_hash(p, o));
}

static long file_size(const char *path) {
  struct stat st;
  return stat(path, &st) == 0 ? (long)st.st_size : -1;
}

/* Static share per row: the half-car load on one bearing (dyn_model.c half_car_loads),
 * solved by dyn_bearing_solve_static; row force z component = -share; axial: the rows'
 * x components (+outboard on the journal) in the same solution (NULL: not wanted). */
static void static_share_axial(const dyn_model_params *p, double share[2], double axial[2],
                               hb_error *err) {
  const dyn_vehicle_params *v = &p->vehicle;
  double g = v->gravity_m_s2;
  double sec = 0.5 * v->car_mass_kg * g / 2, pri = (sec + 0.5 * v->bogie_mass_kg * g) / 2;
  double fext[3] = {0, 0, pri + v->axle_box_mass_kg * g};
  dyn_bearing_static bs;
  CHECK_OK(dyn_bearing_solve_static(&p->bearing, NULL, fext, NULL, &bs, err), err);
  CHECK(bs.converged, "static bearing solve converged");
  for (int r = 0; r < 2; r++) share[r] = -bs.load.row_force[r][2];
  for (int r = 0; axial && r < 2; r++) axial[r] = bs.load.row_force[r][0];
  printf("  static bearing load %.1f N, row shares %.1f %.1f N\n", fext[2], share[0], share[1]);
}

static void static_share(const dyn_model_params *p, double share[2], hb_error *err) {
  static_share_axial(p, share, NULL, err);
}

/* mean, and the standard error of the mean of n samples of a series with RMS rms about a
 * mean m over the whole run (sigma = sqrt(rms^2 - m^2)) */
static double series_mean(const double *x, int n) {
  double m = 0;
  for (int i = 0; i < n; i++) m += x[i] / n;
  return m;
}

static double std_error(double rms, double mean, int n) {
  double v = rms * rms - mean * mean;
  return sqrt(v > 0 ? v : 0) / sqrt((double)n);
}

/* Axial statistics and the decimated series of a smooth-track run with output every step.
 * Axial mean per row against the static solution's row x force (straight, symmetric track:
 * the dynamic part averages out as for the radial force, same 2 %); the two rows' axial
 * forces oppose (a radial load only); the series (DYN_RUN_SERIES entries,
 * as the output step is below series_dt_s) is a subsample of the same record, so its mean
 * lies within 4 standard errors of the row mean (+ 1e-9 relative for rounding), its peak
 * within the run's peak and its RMS within 2 % of the run's. */
static void check_axial_series(const dyn_model_params *p, const dyn_run_opts *o,
                               const dyn_load_summary *s, hb_error *err) {
  double share[2], axial[2];
  static_share_axial(p, share, axial, err);
  printf(
      "  static row axial %.1f %.1f N; box 0 axial mean %.1f %.1f rms %.1f %.1f peak %.1f "
      "%.1f N\n",
      axial[0], axial[1], s->axial_mean_n[0][0], s->axial_mean_n[0][1], s->axial_rms_n[0][0],
      s->axial_rms_n[0][1], s->axial_peak_n[0][0], s->axial_peak_n[0][1]);
  /* a radial load only: row 0 (n_x = +sin a0) pushes the journal inboard, row 1 outboard,
   * equally (dynamics.h) */
  CHECK(axial[0] < 0 && axial[1] > 0 && fabs(axial[0] + axial[1]) < 1e-9 * fabs(axial[0]),
        "static rows' axial forces oppose (%g, %g)", axial[0], axial[1]);
  CHECK(s->series_n == DYN_RUN_SERIES, "series length %d = DYN_RUN_SERIES", s->series_n);
  CHECK_NEAR(s->series_dt_s, o->distance_m / (o->speed_m_s * DYN_RUN_SERIES), 1e-15,
             "series_dt_s = distance / (V DYN_RUN_SERIES)");
  int n = s->series_n;
  for (int k = 0; k < DYN_MODEL_NBOX; k++)
    for (int r = 0; r < 2; r++) {
      char what[96];
      double am = s->axial_mean_n[k][r], ar = s->axial_rms_n[k][r], ap = s->axial_peak_n[k][r];
      snprintf(what, sizeof what, "box %d row %d axial mean / static", k, r);
      CHECK_NEAR(am / axial[r], 1, 0.02, what);
      CHECK(ar >= fabs(am) * (1 - 1e-12) && ap >= ar * (1 - 1e-12),
            "box %d row %d: |axial mean| %g <= rms %g <= peak %g", k, r, fabs(am), ar, ap);
      const double *sr = s->series_radial_n[k][r], *sa = s->series_axial_n[k][r];
      double mr = series_mean(sr, n), ma = series_mean(sa, n), pr = 0, pa = 0, qr = 0;
      for (int i = 0; i < n; i++)
        pr = fmax(pr, sr[i]), pa = fmax(pa, fabs(sa[i])), qr += sr[i] * sr[i] / n;
      double er = 4 * std_error(s->row_rms_n[k][r], s->row_mean_n[k][r], n) +
                  1e-9 * s->row_mean_n[k][r],
             ea = 4 * std_error(ar, am, n) + 1e-9 * fabs(am);
      CHECK(fabs(mr - s->row_mean_n[k][r]) <= er,
            "box %d row %d: series radial mean %.3f vs row mean %.3f (bound %.3f)", k, r, mr,
            s->row_mean_n[k][r], er);
      CHECK(fabs(ma - am) <= ea, "box %d row %d: series axial mean %.3f vs %.3f (bound %.3f)", k, r,
            ma, am, ea);
      CHECK(pr <= s->row_peak_n[k][r] && pa <= ap, "box %d row %d: series within the run's peaks",
            k, r);
      snprintf(what, sizeof what, "box %d row %d series RMS / run RMS", k, r);
      CHECK_NEAR(sqrt(qr) / s->row_rms_n[k][r], 1, 0.02, what);
      if (k == 0 && r == 0)
        printf(
            "  box 0 row 0 series: %d entries, radial mean %.2f (run %.2f), axial mean %.2f "
            "(run %.2f) N\n",
            n, mr, s->row_mean_n[k][r], ma, am);
    }
}

static void check_summary(const dyn_model_params *p, const dyn_load_summary *s, hb_error *err) {
  double share[2];
  static_share(p, share, err);
  printf("  %ld samples over %.4f s at %.2f m/s\n", s->n_samples, s->duration_s, s->speed_m_s);
  CHECK(s->n_samples > 100, "samples %ld", s->n_samples);
  CHECK_NEAR(s->duration_s, 5 / s->speed_m_s, 0.01 * 5 / s->speed_m_s, "duration");
  CHECK(s->rows == 2 && s->rollers_per_row == 21, "rows, Z");
  for (int k = 0; k < DYN_MODEL_NWHEEL; k++) {
    for (int r = 0; r < 2; r++) {
      char what[96];
      snprintf(what, sizeof what, "box %d row %d mean force / static share", k, r);
      CHECK_NEAR(s->row_mean_n[k][r] / share[r], 1, 0.02, what);
      CHECK(s->row_rms_n[k][r] >= s->row_mean_n[k][r] && s->row_peak_n[k][r] >= s->row_rms_n[k][r],
            "box %d row %d: mean %g <= rms %g <= peak %g", k, r, s->row_mean_n[k][r],
            s->row_rms_n[k][r], s->row_peak_n[k][r]);
      /* bins: b covers [10b, 10b+10) deg, its mirror about the top is 35 - b */
      const double *bin = s->bin_mean_n[k][r];
      double top = 0.5 * (bin[0] + bin[HB_AZIMUTH_BINS - 1]), bmax = 0, asym = 0;
      int imax = 0;
      for (int b = 0; b < HB_AZIMUTH_BINS; b++) {
        if (bin[b] > bmax) bmax = bin[b], imax = b;
        double d = fabs(bin[b] - bin[HB_AZIMUTH_BINS - 1 - b]);
        if (d > asym) asym = d;
      }
      double bottom = 0.5 * (bin[17] + bin[18]);
      if (k == 0 && r == 0) {
        printf("  box 0 row 0 bins (N):");
        for (int b = 0; b < HB_AZIMUTH_BINS; b++) printf(" %.0f", bin[b]);
        printf("\n");
      }
      snprintf(what, sizeof what, "box %d row %d bin asymmetry / max bin", k, r);
      CHECK_NEAR(asym / bmax, 0, 0.05, what);
      CHECK(imax == 0 || imax == HB_AZIMUTH_BINS - 1, "box %d row %d: largest bin %d at the top", k, r,
            imax);
      CHECK(top > 0.9 * bmax && bottom < 0.01 * bmax,
            "box %d row %d: loaded at the top (%g N), not at the bottom (%g N)", k, r, top, bottom);
    }
    CHECK(s->roller_peak_n[k] > s->bin_mean_n[k][0][0], "box %d roller peak", k);
  }
}

static int progress_calls;
static int on_progress(double f, void *user) {
  (void)user;
  progress_calls++;
  return f > 0.5; /* stop half way */
}

int main(void) {
  hb_error err;
  snprintf(dir, sizeof dir, "/tmp/hotbox_test_dyn_run_%ld/cache", (long)getpid());
  dyn_model_params p;
  dyn_model_params_default(&p);
  dyn_run_opts o;
  dyn_cache_status st;
  opts_base(&o, &st);
  char path[512];
  cache_path(&p, &o, path, sizeof path);
  unlink(path);

  /* 1. miss: run, summary sane, file written */
  dyn_load_summary s1, s2;
  double t_miss = timed(&p, &o, &s1, &err);
  CHECK(st == DYN_CACHE_MISS, "first call is a miss (status %d)", st);
  CHECK(file_size(path) > (long)sizeof s1, "cache file %s written (%ld bytes)", path,
        file_size(path));
  check_summary(&p, &s1, &err);
  check_axial_series(&p, &o, &s1, &err);

  /* 2. hit: identical bit for bit, much faster */
  double t_hit = timed(&p, &o, &s2, &err);
  printf("  miss %.3f s, hit %.6f s\n", t_miss, t_hit);
  CHECK(st == DYN_CACHE_HIT, "second call hits (status %d)", st);
  CHECK(memcmp(&s1, &s2, sizeof s1) == 0, "hit returns the identical summary");
  CHECK(s2.series_n == s1.series_n && s2.series_dt_s == s1.series_dt_s &&
            !memcmp(s1.series_radial_n, s2.series_radial_n, sizeof s1.series_radial_n) &&
            !memcmp(s1.series_axial_n, s2.series_axial_n, sizeof s1.series_axial_n) &&
            !memcmp(s1.axial_mean_n, s2.axial_mean_n, sizeof s1.axial_mean_n) &&
            !memcmp(s1.axial_rms_n, s2.axial_rms_n, sizeof s1.axial_rms_n) &&
            !memcmp(s1.axial_peak_n, s2.axial_peak_n, sizeof s1.axial_peak_n),
        "hit: series and axial statistics round-trip bit for bit");
  /* 0.5: the run takes ~0.07 s, reading the 0.5 MB summary a few ms (other processes may
   * share the cores) */
  CHECK(t_hit < 0.5 * t_miss, "hit %.6f s faster than miss %.3f s", t_hit, t_miss);

  /* 2b. the look-up alone: the same entry, and a miss (no run) for another speed */
  int hit = 0;
  CHECK_OK(dyn_run_cache_load(&p, &o, &s2, &hit, &err), &err);
  CHECK(hit && memcmp(&s1, &s2, sizeof s1) == 0, "dyn_run_cache_load: the stored entry");
  dyn_run_opts o_other = o;
  o_other.speed_m_s *= 1.01;
  CHECK_OK(dyn_run_cache_load(&p, &o_other, &s2, &hit, &err), &err);
  CHECK(!hit && s2.n_samples == 0, "dyn_run_cache_load: another speed misses without a run");

  /* 3. no cache: the same numbers (the run is deterministic), status OFF */
  dyn_run_opts o_nc = o;
  o_nc.cache_dir = NULL;
  CHECK_OK(dyn_run(&p, &o_nc, &s2, &err), &err);
  CHECK(st == DYN_CACHE_OFF, "no cache_dir: status OFF");
  CHECK(memcmp(&s1, &s2, sizeof s1) == 0, "uncached run equals the cached summary");

  /* 3b. output rate below the series rate: one series entry per sample (dynamics.h) */
  dyn_run_opts o_sp = o_nc;
  o_sp.output_hz = 5000; /* 2e-4 s > series_dt_s = 2.9e-5 s */
  CHECK(dyn_run_hash(&p, &o_sp) != dyn_run_hash(&p, &o), "output_hz changes the hash");
  CHECK_OK(dyn_run(&p, &o_sp, &s2, &err), &err);
  printf("  output 5 kHz: %ld samples, series %d\n", s2.n_samples, s2.series_n);
  CHECK(s2.series_n == s2.n_samples && s2.series_n < DYN_RUN_SERIES,
        "sparse output: series_n %d = samples %ld", s2.series_n, s2.n_samples);
  CHECK(s2.series_n < DYN_RUN_SERIES && s2.series_radial_n[0][0][s2.series_n] == 0,
        "entries past series_n stay zero");

  /* 4. a changed speed or flat misses (different hash, different file) */
  dyn_run_opts o2 = o;
  o2.speed_m_s = 200 / 3.6;
  uint64_t h0 = dyn_run_hash(&p, &o);
  CHECK(dyn_run_hash(&p, &o2) != h0, "speed changes the hash");
  dyn_model_params pf = p;
  pf.use_defects = 1;
  pf.wheel[0].flat = DYN_FLAT_ROUNDED;
  pf.wheel[0].flat_length_m = 0.03;
  CHECK(dyn_run_hash(&pf, &o) != h0, "a flat changes the hash");
  dyn_model_params pf2 = pf;
  pf2.wheel[0].flat_length_m = 0.031;
  CHECK(dyn_run_hash(&pf2, &o) != dyn_run_hash(&pf, &o), "the flat length changes the hash");
  /* parameters the model ignores do not: wheel data with use_defects = 0, progress, dir */
  dyn_model_params pi = p;
  pi.wheel[2].flat_length_m = 0.05;
  pi.irr.seed = 99;
  dyn_run_opts o3 = o;
  o3.progress = on_progress;
  o3.cache_dir = "/elsewhere";
  CHECK(dyn_run_hash(&pi, &o3) == h0, "unused wheel/irregularity data, progress, dir: same hash");
  CHECK_OK(dyn_run(&pf, &o, &s2, &err), &err);
  CHECK(st == DYN_CACHE_MISS, "flat: miss (status %d)", st);
  CHECK(memcmp(&s1, &s2, sizeof s1) != 0, "flat: another summary");
  printf("  30 mm flat on wheel 0: row peak %.0f N (round %.0f N)\n", s2.row_peak_n[0][0],
         s1.row_peak_n[0][0]);
  CHECK(s2.row_peak_n[0][0] > s1.row_peak_n[0][0], "flat raises the peak row force");

  /* 5. truncated and corrupted files: detected, miss, rewritten, same summary again */
  long full = file_size(path);
  CHECK(truncate(path, full - 9) == 0, "truncate");
  CHECK_OK(dyn_run(&p, &o, &s2, &err), &err);
  CHECK(st == DYN_CACHE_REPLACED, "truncated file: replaced (status %d)", st);
  CHECK(memcmp(&s1, &s2, sizeof s1) == 0 && file_size(path) == full, "rewritten in full");
  FILE *f = fopen(path, "r+b");
  CHECK(f != NULL, "open for corruption");
  if (f) {
    fseek(f, full - 200, SEEK_SET); /* inside the summary */
    int c = fgetc(f);
    fseek(f, full - 200, SEEK_SET);
    fputc(c ^ 0x10, f);
    fclose(f);
  }
  CHECK_OK(dyn_run(&p, &o, &s2, &err), &err);
  CHECK(st == DYN_CACHE_REPLACED, "corrupt summary: replaced (status %d)", st);
  CHECK(memcmp(&s1, &s2, sizeof s1) == 0, "corrupt: recomputed identically");
  f = fopen(path, "wb"); /* garbage shorter than a header */
  if (f) fputs("junk", f), fclose(f);
  CHECK_OK(dyn_run(&p, &o, &s2, &err), &err);
  CHECK(st == DYN_CACHE_REPLACED, "junk file: replaced (status %d)", st);
  CHECK_OK(dyn_run(&p, &o, &s2, &err), &err);
  CHECK(st == DYN_CACHE_HIT && memcmp(&s1, &s2, sizeof s1) == 0, "and hits again");

  /* 5b. a valid checksum over out-of-bounds fields (series_n = 1e8 once overran the series,
   * -1e6 N loads once ran to 77.8 kW): an error naming the file and the field */
  const struct { const char *field; size_t off; } poison[] = {
      {"series_n", offsetof(dyn_load_summary, series_n)},
      {"row_mean_n", offsetof(dyn_load_summary, row_mean_n)}};
  for (int i = 0; i < 2; i++) {
    dyn_load_summary bad_s = s1;
    if (i == 0) bad_s.series_n = 100000000;
    else bad_s.row_mean_n[0][0] = -1e6;
    uint64_t sum = hb_fnv1a(HB_FNV_OFFSET, &bad_s, sizeof bad_s);
    f = fopen(path, "r+b");
    CHECK(f != NULL, "open for poisoning");
    if (f) {
      fseek(f, full - 8 - (long)sizeof bad_s, SEEK_SET); /* the summary, then its checksum */
      fwrite(&bad_s, sizeof bad_s, 1, f);
      fwrite(&sum, sizeof sum, 1, f);
      fclose(f);
    }
    int prc = dyn_run(&p, &o, &s2, &err);
    printf("  poisoned %s (offset %zu) -> %d: %s\n", poison[i].field, poison[i].off, prc, err.msg);
    CHECK(prc == HB_ERR_VALUE && strstr(err.msg, poison[i].field) && strstr(err.msg, path),
          "poisoned %s: HB_ERR_VALUE naming file and field", poison[i].field);
  }
  remove(path);
  CHECK_OK(dyn_run(&p, &o, &s2, &err), &err);
  CHECK(st == DYN_CACHE_MISS && memcmp(&s1, &s2, sizeof s1) == 0, "deleted: recomputed");

  /* 6. a cache_dir that cannot be created: a clear error, nothing run */
  char bad[600];
  snprintf(bad, sizeof bad, "%s/not_a_dir", path); /* below a regular file */
  dyn_run_opts ob = o;
  ob.cache_dir = bad;
  int rc = dyn_run(&p, &ob, &s2, &err);
  printf("  bad cache_dir -> %d: %s\n", rc, err.msg);
  CHECK(rc == HB_ERR_IO && strstr(err.msg, "cache_dir") && strstr(err.msg, "not_a_dir"),
        "bad cache_dir: HB_ERR_IO naming it");

  /* 7. progress callback stops the run: HB_ERR_INTERRUPT, nothing cached */
  dyn_run_opts op = o2; /* 200 km/h, not cached yet */
  op.progress = on_progress;
  char path2[512];
  cache_path(&p, &op, path2, sizeof path2);
  rc = dyn_run(&p, &op, &s2, &err);
  CHECK(rc == HB_ERR_INTERRUPT && progress_calls > 0, "progress stop -> %d (%s)", rc, err.msg);
  CHECK(file_size(path2) < 0, "stopped run not cached");

  /* 8. invalid parameters: the model's error */
  dyn_model_params pn = p;
  pn.vehicle.car_mass_kg = -1;
  rc = dyn_run(&pn, &o, &s2, &err);
  CHECK(rc == HB_ERR_VALUE && strstr(err.msg, "car_mass_kg"), "negative mass: %s", err.msg);

  unlink(path);
  unlink(path2);
  char pf_path[512];
  cache_path(&pf, &o, pf_path, sizeof pf_path);
  unlink(pf_path);
  rmdir(dir);
  char parent[256];
  snprintf(parent, sizeof parent, "/tmp/hotbox_test_dyn_run_%ld", (long)getpid());
  rmdir(parent);
  return test_summary();
}
