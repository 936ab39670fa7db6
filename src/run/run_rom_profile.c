/* run_rom_profile — the reduced model over an operating profile (hotbox rom): history.csv as
 * the transient writes it, and the comparison with a full transient's history.csv. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "report/report.h"
#include "run/run_impl.h"

/* The full transient's history: its times and the probe columns by name. */
typedef struct full_hist {
  const char *path;
  int ncol, nprobe;
  int *col_of_probe; /* file column of the ROM's probe i, -1 if absent */
  const case_def *cd;
  long n, cap;
  double *t, *vals; /* vals: n x nprobe */
} full_hist;

static int on_full_row(int line, int ncols, const char *const *f, void *user, hb_error *err) {
  full_hist *h = user;
  if (line == 1) {
    h->ncol = ncols;
    for (int i = 0; i < h->nprobe; i++) {
      h->col_of_probe[i] = -1;
      for (int k = 0; k < ncols; k++)
        if (!strcmp(f[k], case_probes(h->cd)[i].name)) h->col_of_probe[i] = k;
    }
    if (ncols < 1 || strcmp(f[0], "time_s"))
      return hb_fail(err, HB_ERR_PARSE, "%s:1: expected a transient history (first column time_s)",
                     h->path);
    return HB_OK;
  }
  if (ncols != h->ncol)
    return hb_fail(err, HB_ERR_PARSE, "%s:%d: %d columns, the header has %d", h->path, line, ncols,
                   h->ncol);
  if (h->n == h->cap) {
    long cap = h->cap ? 2 * h->cap : 1024;
    double *t = hb_realloc(h->t, (size_t)cap, sizeof *t, err);
    if (!t) return HB_ERR_MEM;
    h->t = t;
    double *v = hb_realloc(h->vals, (size_t)cap * h->nprobe, sizeof *v, err);
    if (!v) return HB_ERR_MEM;
    h->vals = v;
    h->cap = cap;
  }
  if (hb_parse_double(f[0], &h->t[h->n]) < 0)
    return hb_fail(err, HB_ERR_PARSE, "%s:%d: time_s is not a number", h->path, line);
  for (int i = 0; i < h->nprobe; i++) {
    double v = NAN;
    int c = h->col_of_probe[i];
    if (c >= 0 && hb_parse_double(f[c], &v) < 0)
      return hb_fail(err, HB_ERR_PARSE, "%s:%d: column %d is not a number", h->path, line, c + 1);
    h->vals[(size_t)h->n * h->nprobe + i] = v + HB_KELVIN_OFFSET;
  }
  h->n++;
  return HB_OK;
}

/* max |ROM - full| per probe over the full history's times that the ROM has (same grid). */
static int compare_full(const case_def *cd, const char *path, long n, const double *t,
                        const double *probe_k, int np, double *max_err, double *at_s,
                        long *matched, hb_error *err) {
  full_hist h = {.path = path, .nprobe = np, .cd = cd};
  h.col_of_probe = hb_calloc((size_t)np, sizeof *h.col_of_probe, err);
  if (!h.col_of_probe) return HB_ERR_MEM;
  int r = hb_csv_read(path, np + 16, on_full_row, &h, err);
  *matched = 0;
  for (int i = 0; i < np; i++) max_err[i] = 0, at_s[i] = 0;
  long j = 0;
  for (long k = 0; r == HB_OK && k < h.n; k++) {
    while (j < n && t[j] < h.t[k] - 1e-6) j++;
    if (j == n || fabs(t[j] - h.t[k]) > 1e-6) continue;
    (*matched)++;
    for (int i = 0; i < np; i++) {
      double e = fabs(probe_k[(size_t)j * np + i] - h.vals[(size_t)k * np + i]);
      if (isfinite(e) && e > max_err[i]) max_err[i] = e, at_s[i] = h.t[k];
    }
  }
  if (r == HB_OK && *matched == 0)
    r = hb_fail(err, HB_ERR_VALUE, "%s: no time in common with the profile's minute grid", path);
  free(h.col_of_probe), free(h.t), free(h.vals);
  return r;
}

static int write_history(const char *path, const case_def *cd, long n, const double *t,
                         const double *v, const double *ta, const double *probe_k, int np,
                         const double *power, hb_error *err) {
  hb_out o;
  HB_CALL(hb_out_open(&o, path, err));
  fprintf(o.f, "time_s,speed_kmh,ambient_c");
  for (int i = 0; i < np; i++) fprintf(o.f, ",%s", case_probes(cd)[i].name);
  fprintf(o.f, ",power_w\n");
  for (long k = 0; k < n; k++) {
    fprintf(o.f, "%.3f,%.3f,%.3f", t[k], v[k] * 3.6, ta[k] - HB_KELVIN_OFFSET);
    for (int i = 0; i < np; i++) fprintf(o.f, ",%.4f", probe_k[(size_t)k * np + i] - HB_KELVIN_OFFSET);
    fprintf(o.f, ",%.3f\n", power[k]);
  }
  if (ferror(o.f)) {
    hb_out_abort(&o);
    return hb_fail(err, HB_ERR_IO, "%s: write failed", path);
  }
  return hb_out_commit(&o, err);
}

static int write_summary(const char *dir, const run_rom *rom, const fem_rom_sim_stats *st,
                         double t_sim_s, long n, const case_def *cd, const double *max_err,
                         const double *at_s, long matched, const char *full, hb_error *err) {
  char path[4200];
  snprintf(path, sizeof path, "%s/summary.json", dir);
  fem_rom_info in;
  fem_rom_get_info(run_rom_model(rom), &in);
  rep_json *j;
  HB_CALL(rep_json_open(path, &j, err));
  rep_json_string(j, "command", "rom");
  rep_json_string(j, "model", run_rom_path(rom));
  rep_json_bool(j, "from_cache", run_rom_from_cache(rom));
  rep_json_number(j, "build_or_load_s", run_rom_time_s(rom));
  rep_json_int(j, "dim", in.dim);
  rep_json_int(j, "candidates", in.candidates);
  rep_json_number(j, "error_estimate_k", in.est_err);
  rep_json_number(j, "steady_error_check_k", in.steady_err);
  rep_json_array(j, "estimate_by_dim");
  for (int i = 0; i < in.n_curve; i++) {
    rep_json_object(j, NULL);
    rep_json_int(j, "dim", in.curve_dim[i]);
    rep_json_number(j, "error_k", in.curve_err[i]);
    rep_json_end(j);
  }
  rep_json_end(j);
  rep_json_int(j, "samples", n);
  rep_json_number(j, "simulate_s", t_sim_s);
  rep_json_int(j, "cvode_steps", st->steps);
  rep_json_int(j, "cvode_rhs", st->rhs);
  if (full) {
    rep_json_object(j, "against_full");
    rep_json_string(j, "history", full);
    rep_json_int(j, "times_compared", matched);
    double worst = 0;
    int wi = 0;
    for (int i = 0; i < case_num_probes(cd); i++)
      if (max_err[i] > worst) worst = max_err[i], wi = i;
    rep_json_number(j, "max_abs_error_k", worst);
    rep_json_string(j, "worst_node", case_probes(cd)[wi].name);
    rep_json_number(j, "worst_at_s", at_s[wi]);
    rep_json_object(j, "max_abs_error_by_node_k");
    for (int i = 0; i < case_num_probes(cd); i++) rep_json_number(j, case_probes(cd)[i].name, max_err[i]);
    rep_json_end(j);
    rep_json_end(j);
  }
  return rep_json_close(&j, err);
}

int run_rom_profile(run_case *rc, const run_rom *rom, const case_profile *prof, double step_s,
                    const char *dir, const char *full_history, double *max_err_k,
                    double *probe_err_k, hb_error *err) {
  double dur = case_profile_duration_s(prof), *t = NULL;
  unsigned char *is_row = NULL;
  long n = 0;
  /* the rows at step_s and the profile's own points (its kinks: samples of its speed only at
   * the rows would move a stop to the next row) */
  int r = run_profile_times(prof, -step_s, step_s, dur, &t, &is_row, &n, err);
  int np = run_rom_num_probes(rom);
  const case_def *cd = rc->thermal;
  double *v = hb_calloc((size_t)n, sizeof *v, err), *ta = hb_calloc((size_t)n, sizeof *ta, err),
         *pw = hb_calloc((size_t)n, sizeof *pw, err), *pk = hb_calloc((size_t)n * np, sizeof *pk, err),
         *me = hb_calloc((size_t)np, sizeof *me, err), *at = hb_calloc((size_t)np, sizeof *at, err);
  if (r == HB_OK && !(v && ta && pw && pk && me && at)) r = HB_ERR_MEM;
  for (long k = 0; r == HB_OK && k < n; k++) case_profile_at(prof, t[k], &v[k], &ta[k]);
  run_rom_series s = {.n = n, .t_s = t, .speed_m_s = v, .ambient_k = ta};
  fem_rom_sim_stats st = {0};
  double t0 = hb_time_s();
  if (r == HB_OK) r = run_rom_simulate(rc, rom, &s, pk, pw, &st, err);
  double t_sim = hb_time_s() - t0;
  long rows = 0; /* keep the rows only */
  for (long k = 0; r == HB_OK && k < n; k++) {
    if (!is_row[k]) continue;
    t[rows] = t[k], v[rows] = v[k], ta[rows] = ta[k], pw[rows] = pw[k];
    memmove(pk + (size_t)rows * np, pk + (size_t)k * np, (size_t)np * sizeof *pk);
    rows++;
  }
  n = rows;
  char path[4200];
  long matched = 0;
  if (r == HB_OK) r = hb_mkdir_p(dir, err);
  snprintf(path, sizeof path, "%s/history.csv", dir);
  if (r == HB_OK) r = write_history(path, cd, n, t, v, ta, pk, np, pw, err);
  if (r == HB_OK && full_history)
    r = compare_full(cd, full_history, n, t, pk, np, me, at, &matched, err);
  if (r == HB_OK)
    r = write_summary(dir, rom, &st, t_sim, n, cd, me, at, matched, full_history, err);
  if (r == HB_OK && max_err_k) {
    *max_err_k = 0;
    for (int i = 0; i < np; i++) *max_err_k = fmax(*max_err_k, me[i]);
  }
  if (r == HB_OK && probe_err_k) memcpy(probe_err_k, me, (size_t)np * sizeof *me);
  free(t), free(is_row), free(v), free(ta), free(pw), free(pk), free(me), free(at);
  return r;
}
