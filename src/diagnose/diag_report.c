/* diagnose/report — hotbox compare's outputs (diagnose.h): compare.json, report.md and its
 * PNG plots. Temperatures and their differences are written in °C (a difference in K is
 * one in °C). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "diagnose/diag_impl.h"
#include "diagnose/diagnose.h"
#include "report/report.h"

#define NWORST 3

static const char *sensor_id(const fleet_rec *r, int s) { return fleet_rec_sensor(r, s)->id; }

void diag_file_id(const char *id, char *out, size_t n) {
  snprintf(out, n, "%s", id);
  for (char *p = out; *p; p++)
    if (*p == ':') *p = '-';
}

/* ---- compare.json ----------------------------------------------------------------------- */

static void json_type(rep_json *j, const fleet_calib *cal, fleet_car_type ty) {
  const fleet_calib_type *T = fleet_calib_type_result(cal, ty);
  if (!T) return;
  rep_json_object(j, fleet_car_type_name(ty));
  rep_json_number(j, "installation_factor", T->installation_factor);
  rep_json_number(j, "installation_factor_se", T->se_installation_factor);
  rep_json_number(j, "friction_scale", T->friction_scale);
  rep_json_number(j, "friction_scale_se", T->se_friction_scale);
  rep_json_number(j, "correlation", T->corr_inst_fscale);
  rep_json_number(j, "installation_factor_start", T->installation_factor0);
  rep_json_number(j, "friction_scale_start", T->friction_scale0);
  rep_json_bool(j, "at_bound", T->at_bound);
  rep_json_bool(j, "converged", T->converged);
  rep_json_number(j, "residual_sd_c", T->residual_sd_k);
  rep_json_number(j, "residual_lag1", T->residual_phi);
  rep_json_int(j, "sensors", T->n_sensors);
  rep_json_int(j, "iterations", T->iterations);
  rep_json_int(j, "simulations", T->simulations);
  const double *corr;
  int np = fleet_calib_correlation(cal, ty, &corr);
  rep_json_object(j, "correlation_matrix");
  rep_json_array(j, "parameters");
  for (int a = 0; a < np; a++) rep_json_string(j, NULL, fleet_calib_param_name(cal, ty, a));
  rep_json_end(j);
  rep_json_array(j, "matrix");
  for (int a = 0; a < np; a++) {
    rep_json_array(j, NULL);
    for (int b = 0; b < np; b++) rep_json_number(j, NULL, corr[a * np + b]);
    rep_json_end(j);
  }
  rep_json_end(j);
  rep_json_end(j);
  rep_json_end(j);
}

static void json_test(rep_json *j, const char *name, const diag_test *t, int ok, double scale) {
  rep_json_object(j, NULL);
  rep_json_string(j, "name", name);
  rep_json_number(j, "estimate", ok ? t->estimate * scale : NAN);
  rep_json_number(j, "se", ok ? t->se * scale : NAN);
  rep_json_number(j, "p", ok ? t->p : NAN);
  rep_json_end(j);
}

static void json_sensor(rep_json *j, const diag_compare_result *res, int s) {
  const fleet_rec *rec = res->rec;
  const fleet_sensor *se = fleet_rec_sensor(rec, s);
  const fleet_calib_sensor *C = fleet_calib_sensor_result(res->calib, s);
  const diag_sensor_report *R = diag_compare_sensor(res->cmp, s);
  rep_json_object(j, NULL);
  rep_json_string(j, "id", se->id);
  rep_json_string(j, "car", se->car);
  rep_json_string(j, "car_type", fleet_car_type_name(se->type));
  rep_json_int(j, "wheelset", se->wheelset);
  rep_json_int(j, "bearing", se->bearing);
  rep_json_int(j, "missing_samples", fleet_rec_num_missing(rec, s));
  rep_json_number(j, "friction_mult", C->friction_mult);
  rep_json_number(j, "friction_mult_se", C->se_friction_mult);
  rep_json_number(j, "offset_c", C->offset_k);
  rep_json_number(j, "offset_se_c", C->se_offset_k);
  rep_json_bool(j, "offset_supported", C->offset_supported);
  rep_json_number(j, "rmse_train_c", C->rmse_train_k);
  rep_json_number(j, "rmse_held_out_c", C->rmse_held_k);
  rep_json_number(j, "bias_held_out_c", C->bias_held_k);
  rep_json_number(j, "bias_c", R->ok_all ? R->all.bias : NAN);
  rep_json_number(j, "bias_se_c", R->ok_all ? R->all.se_bias : NAN);
  rep_json_number(j, "bias_p", R->ok_all ? R->all.p_bias : NAN);
  rep_json_number(j, "rmse_c", R->ok_all ? R->all.rmse : NAN);
  rep_json_number(j, "lag1", R->ok_all ? R->all.phi : NAN);
  rep_json_number(j, "ljung_box_q", R->ok_lb ? R->ljung_box.stat : NAN);
  rep_json_number(j, "ljung_box_p", R->ok_lb ? R->ljung_box.p : NAN);
  rep_json_number(j, "cumulated_periodogram_d", R->ok_cp ? R->cumper.stat : NAN);
  rep_json_number(j, "cumulated_periodogram_p", R->ok_cp ? R->cumper.p : NAN);
  rep_json_array(j, "regimes");
  for (int k = 0; k < DIAG_NREGIME; k++)
    json_test(j, diag_regime_name(k), &R->regime[k], R->regime_ok[k], 1);
  rep_json_end(j);
  rep_json_array(j, "regressors");
  for (int k = 0; k < DIAG_NREGRESSOR; k++)
    json_test(j, diag_regressor_name(k), &R->regressor[k], R->regressor_ok[k], 1);
  rep_json_end(j);
  rep_json_array(j, "peers");
  for (int k = 0; k < DIAG_NPEER; k++) {
    rep_json_object(j, NULL);
    rep_json_string(j, "against", diag_peer_name(k));
    rep_json_int(j, "peers", R->peer_n[k]);
    rep_json_number(j, "difference_c", R->peer_diff_k[k]);
    rep_json_number(j, "p", R->peer_p[k]);
    rep_json_end(j);
  }
  rep_json_end(j);
  rep_json_end(j);
}

void diag_json_mismatch(rep_json *j, const fleet_rec *rec, const diag_mismatch *m, int rank) {
  rep_json_object(j, NULL);
  rep_json_int(j, "rank", rank);
  rep_json_array(j, "sensors");
  for (int q = 0; q < m->n_sensors; q++) rep_json_string(j, NULL, sensor_id(rec, m->sensor[q]));
  rep_json_end(j);
  rep_json_string(j, "scope", diag_scope_name(m->scope));
  rep_json_string(j, "group", m->group);
  rep_json_string(j, "same_as", m->same_as);
  rep_json_number(j, "start_s", m->start_s);
  rep_json_number(j, "start_min_s", m->start_min_s);
  rep_json_number(j, "start_max_s", m->start_max_s);
  rep_json_number(j, "end_s", m->end_s);
  rep_json_string(j, "regime", m->regime);
  rep_json_number(j, "magnitude_c", m->magnitude_k);
  rep_json_string(j, "signature", m->signature);
  rep_json_number(j, "p_value", m->p_value);
  rep_json_number(j, "p_unadjusted", m->p_raw);
  rep_json_number(j, "evidence", m->evidence);
  rep_json_array(j, "correlates");
  for (int k = 0; k < m->n_corr; k++) {
    rep_json_object(j, NULL);
    rep_json_string(j, "regressor", diag_regressor_name(m->corr[k]));
    rep_json_number(j, "slope", m->corr_slope[k]);
    rep_json_number(j, "p", m->corr_p[k]);
    rep_json_end(j);
  }
  rep_json_end(j);
  rep_json_end(j);
}

static int write_json(const char *path, const diag_compare_result *res, hb_error *err) {
  rep_json *j;
  HB_CALL(rep_json_open(path, &j, err));
  const fleet_rec *rec = res->rec;
  long n = fleet_rec_num_samples(rec);
  const double *t = fleet_rec_time_s(rec);
  rep_json_string(j, "command", "compare");
  rep_json_string(j, "case", res->case_path);
  rep_json_string(j, "recordings", res->rec_path);
  rep_json_int(j, "samples", n);
  rep_json_int(j, "sensors", fleet_rec_num_sensors(rec));
  rep_json_number(j, "days", (t[n - 1] - t[0]) / 86400);
  rep_json_number(j, "train_until_s", fleet_calib_split_s(res->calib));
  rep_json_int(j, "train_samples", fleet_calib_num_train_samples(res->calib));
  rep_json_object(j, "rom");
  rep_json_string(j, "path", res->rom_path);
  rep_json_int(j, "dim", res->rom_dim);
  rep_json_bool(j, "from_cache", res->rom_from_cache);
  rep_json_bool(j, "sensor_model", res->sensor_model);
  rep_json_number(j, "sensor_model_gap_start_k", res->sensor_gap_start_k);
  rep_json_number(j, "sensor_model_gap_fitted_k", res->sensor_gap_fitted_k);
  rep_json_number(j, "sensor_model_tol_k", res->sensor_tol_k);
  rep_json_number(j, "sensor_model_build_or_load_s", res->sensor_build_s);
  rep_json_int(j, "simulations", res->sims);
  rep_json_number(j, "simulated_days", res->sim_days);
  rep_json_number(j, "simulation_s", res->sim_s);
  rep_json_end(j);
  rep_json_object(j, "calibration");
  json_type(j, res->calib, FLEET_MOTOR);
  json_type(j, res->calib, FLEET_TRAILER);
  rep_json_end(j);
  rep_json_array(j, "sensors");
  for (int s = 0; s < fleet_rec_num_sensors(rec); s++) json_sensor(j, res, s);
  rep_json_end(j);
  rep_json_array(j, "mismatches");
  for (int k = 0; k < diag_compare_num_mismatches(res->cmp); k++)
    diag_json_mismatch(j, rec, diag_compare_mismatch(res->cmp, k), k + 1);
  rep_json_end(j);
  rep_json_object(j, "search");
  rep_json_int(j, "groups", diag_compare_num_groups(res->cmp));
  rep_json_int(j, "tests", diag_compare_num_tests(res->cmp));
  rep_json_end(j);
  rep_json_object(j, "timings_s");
  for (int k = 0; k < DIAG_REPORT_NTIMES; k++)
    if (res->time_name[k]) rep_json_number(j, res->time_name[k], res->time_s[k]);
  rep_json_end(j);
  return rep_json_close(&j, err);
}

/* ---- plots ----------------------------------------------------------------------------- */

/* The sensors with the largest RMSE (members of the top mismatch first). */
static int worst_sensors(const diag_compare_result *res, int *out) {
  int ns = fleet_rec_num_sensors(res->rec), k = 0;
  const diag_mismatch *m = diag_compare_mismatch(res->cmp, 0);
  for (int q = 0; m && q < m->n_sensors && k < NWORST; q++) out[k++] = m->sensor[q];
  while (k < NWORST && k < ns) {
    int b = -1;
    double br = -1;
    for (int s = 0; s < ns; s++) {
      int used = 0;
      for (int q = 0; q < k; q++) used |= out[q] == s;
      const diag_sensor_report *R = diag_compare_sensor(res->cmp, s);
      double r = R->ok_all ? R->all.rmse : 0;
      if (!used && r > br) br = r, b = s;
    }
    if (b < 0) break;
    out[k++] = b;
  }
  return k;
}

static int plot_sensor(const char *dir, const diag_compare_result *res, int s, char *name,
                       size_t nn, hb_error *err) {
  const fleet_rec *rec = res->rec;
  long n = fleet_rec_num_samples(rec);
  char fid[40], path[4200], title[160];
  diag_file_id(sensor_id(rec, s), fid, sizeof fid);
  snprintf(name, nn, "sensor_%s.png", fid);
  snprintf(path, sizeof path, "%s/%s", dir, name);
  snprintf(title, sizeof title, "%s: recorded and simulated", sensor_id(rec, s));
  double *kmh = hb_calloc((size_t)n, sizeof *kmh, err);
  if (!kmh) return HB_ERR_MEM;
  for (long i = 0; i < n; i++) kmh[i] = res->speed_m_s[i] * 3.6;
  const char *names[2] = {"recorded", "simulated"};
  const double *series[2] = {fleet_rec_temp_k(rec, s), fleet_calib_sim_k(res->calib, s)};
  rep_plot_opts po = {.title = title};
  int rc = rep_plot_history(path, (int)n, fleet_rec_time_s(rec), 2, names, series, kmh, &po, err);
  free(kmh);
  return rc;
}

int diag_plot_regimes(const char *path, const fleet_rec *rec, const diag_compare *cmp, int s,
                      hb_error *err) {
  const diag_sensor_report *R = diag_compare_sensor(cmp, s);
  const char *labels[DIAG_NREGIME];
  double v[DIAG_NREGIME], e[DIAG_NREGIME];
  for (int k = 0; k < DIAG_NREGIME; k++) {
    labels[k] = diag_regime_name(k);
    v[k] = R->regime_ok[k] ? R->regime[k].estimate : NAN;
    e[k] = R->regime_ok[k] ? 1.96 * R->regime[k].se : NAN;
  }
  char title[160];
  snprintf(title, sizeof title, "%s: residual in each regime minus the rest (95 %% interval)",
           sensor_id(rec, s));
  return rep_plot_value_bars(path, title, "recorded - simulated, K", DIAG_NREGIME, labels, v, e,
                             e, NULL, err);
}

/* Cars x positions (wheelset:bearing), the mean residual of the held-out part (all samples
 * when nothing was held out). */
static int plot_peers(const char *dir, const diag_compare_result *res, hb_error *err) {
  const fleet_rec *rec = res->rec;
  int nc = fleet_rec_num_cars(rec), ns = fleet_rec_num_sensors(rec), maxw = 1;
  for (int s = 0; s < ns; s++)
    if (fleet_rec_sensor(rec, s)->wheelset > maxw) maxw = fleet_rec_sensor(rec, s)->wheelset;
  int ncol = 2 * maxw;
  double *v = hb_calloc((size_t)nc * (size_t)ncol, sizeof *v, err);
  char (*cl)[16] = hb_calloc((size_t)ncol, sizeof *cl, err);
  const char **rows = hb_calloc((size_t)nc, sizeof *rows, err), **cols = hb_calloc((size_t)ncol, sizeof *cols, err);
  int rc = v && cl && rows && cols ? HB_OK : HB_ERR_MEM;
  if (rc == HB_OK) {
    for (int i = 0; i < nc * ncol; i++) v[i] = NAN;
    for (int k = 0; k < nc; k++) rows[k] = fleet_rec_car(rec, k, NULL);
    for (int c = 0; c < ncol; c++) {
      snprintf(cl[c], sizeof cl[c], "%d:%d", c / 2 + 1, c % 2 + 1);
      cols[c] = cl[c];
    }
    long n = fleet_rec_num_samples(rec), a = fleet_calib_num_train_samples(res->calib);
    if (a >= n) a = 0;
    for (int s = 0; s < ns; s++) {
      const fleet_sensor *se = fleet_rec_sensor(rec, s);
      int row = 0;
      while (row < nc && strcmp(rows[row], se->car)) row++;
      const double *r = diag_compare_residual_k(res->cmp, s);
      double sum = 0;
      long cnt = 0;
      for (long i = a; i < n; i++)
        if (isfinite(r[i])) sum += r[i], cnt++;
      if (row < nc && cnt) v[row * ncol + 2 * (se->wheelset - 1) + se->bearing - 1] = sum / cnt;
    }
    char path[4200];
    snprintf(path, sizeof path, "%s/peer_map.png", dir);
    rc = rep_plot_grid(path, "mean residual (recorded - simulated), held-out days", nc, ncol, rows,
                       cols, v, "K", NULL, err);
  }
  free(v), free(cl), free(rows), free(cols);
  return rc;
}

/* ---- report.md ------------------------------------------------------------------------- */

static void md_calibration(FILE *f, const fleet_calib *cal) {
  fprintf(f, "## Calibration\n\n| car type | installation factor | friction scale | correlation "
             "| residual sd (K) | lag-1 | iterations | simulations |\n|---|---|---|---|---|---|---|---|\n");
  for (int ty = 0; ty < 2; ty++) {
    const fleet_calib_type *T = fleet_calib_type_result(cal, (fleet_car_type)ty);
    if (!T) continue;
    fprintf(f, "| %s | %.3f ± %.3f (from %.3f) | %.3f ± %.3f (from %.3f) | %+.2f | %.3f | %.2f | %d | %ld |\n",
            fleet_car_type_name((fleet_car_type)ty), T->installation_factor,
            T->se_installation_factor, T->installation_factor0, T->friction_scale,
            T->se_friction_scale, T->friction_scale0, T->corr_inst_fscale, T->residual_sd_k,
            T->residual_phi, T->iterations, T->simulations);
  }
  fprintf(f, "\n± one standard error; a bearing's own friction factor and its sensor's offset are "
             "random effects with priors N(0, 0.03²) in ln f and N(0, 0.5² K²) (compare.json has "
             "them and the full correlation matrices).\n\n");
}

static void md_mismatches(FILE *f, const diag_compare_result *res) {
  int nm = diag_compare_num_mismatches(res->cmp);
  fprintf(f, "## Mismatches\n\n");
  if (!nm) {
    fprintf(f, "None: no group of sensors (of %d searched, %ld tests) differs from the "
               "simulation with an adjusted p < 0.01 and at least 0.25 K.\n\n",
            diag_compare_num_groups(res->cmp), diag_compare_num_tests(res->cmp));
    return;
  }
  fprintf(f, "| rank | scope | group | start (day h) | magnitude (K) | shape | regime | p "
             "(adjusted) | correlates with |\n|---|---|---|---|---|---|---|---|---|\n");
  for (int k = 0; k < nm; k++) {
    const diag_mismatch *m = diag_compare_mismatch(res->cmp, k);
    char corr[256] = "";
    for (int q = 0; q < m->n_corr; q++) {
      size_t l = strlen(corr);
      snprintf(corr + l, sizeof corr - l, "%s%s", q ? ", " : "", diag_regressor_name(m->corr[q]));
    }
    fprintf(f, "| %d | %s | %s | day %.0f, %.1f h (%.1f..%.1f h) | %+.2f | %s | %s | %.2g | %s |\n",
            k + 1, diag_scope_name(m->scope), m->group, floor(m->start_s / 86400),
            fmod(m->start_s, 86400) / 3600, m->start_min_s / 3600, m->start_max_s / 3600,
            m->magnitude_k, m->signature, m->regime, m->p_value, corr);
  }
  fprintf(f, "\nStart: the midpoint of the onsets that fit equally well (the range in hours "
             "from the record's start); before it the effect could not have been seen.\n\n");
}

static void md_sensors(FILE *f, const diag_compare_result *res) {
  fprintf(f, "## Sensors\n\n| sensor | friction factor | offset (K) | RMSE train / held out (K) "
             "| bias (K) | p bias | Ljung-Box p | periodogram p |\n|---|---|---|---|---|---|---|---|\n");
  for (int s = 0; s < fleet_rec_num_sensors(res->rec); s++) {
    const fleet_calib_sensor *C = fleet_calib_sensor_result(res->calib, s);
    const diag_sensor_report *R = diag_compare_sensor(res->cmp, s);
    fprintf(f, "| %s | %.3f ± %.3f | %+.2f ± %.2f%s | %.3f / %.3f | %+.3f | %.2g | %.2g | %.2g |\n",
            sensor_id(res->rec, s), C->friction_mult, C->se_friction_mult, C->offset_k,
            C->se_offset_k, C->offset_supported ? " (supported)" : "", C->rmse_train_k,
            C->rmse_held_k, R->all.bias, R->all.p_bias, R->ljung_box.p, R->cumper.p);
  }
  fprintf(f, "\n");
}

static int write_md(const char *path, const diag_compare_result *res, const char *const *png,
                    int npng, hb_error *err) {
  hb_out o;
  HB_CALL(hb_out_open(&o, path, err));
  FILE *f = o.f;
  const fleet_rec *rec = res->rec;
  long n = fleet_rec_num_samples(rec);
  const double *t = fleet_rec_time_s(rec);
  fprintf(f, "# hotbox compare: %s against %s\n\n", res->rec_path, res->case_path);
  fprintf(f, "%d sensors, %ld samples over %.1f days; the first %.1f days fitted, the rest held "
             "out. Reduced-order model %s; the sensors simulated on %d directions",
          fleet_rec_num_sensors(rec), n, (t[n - 1] - t[0]) / 86400,
          (fleet_calib_split_s(res->calib) - t[0]) / 86400,
          res->rom_from_cache ? "loaded" : "built", res->rom_dim);
  if (res->sensor_model)
    fprintf(f, " (the sensor model: within %.3f K of the ROM's sensor over the first day at the "
               "start, %.3f K at the fitted calibration; tolerance %.3g K%s)",
            res->sensor_gap_start_k, res->sensor_gap_fitted_k, res->sensor_tol_k,
            res->sensor_gap_fitted_k > res->sensor_tol_k ? ": EXCEEDED at the fit" : "");
  fprintf(f, "; %ld simulations, %.0f simulated days in %.1f s.\n\n", res->sims, res->sim_days,
          res->sim_s);
  md_mismatches(f, res);
  md_calibration(f, res->calib);
  md_sensors(f, res);
  fprintf(f, "## Plots\n\n");
  for (int k = 0; k < npng; k++) fprintf(f, "![%s](%s)\n\n", png[k], png[k]);
  fprintf(f, "p-values account for the minute samples' autocorrelation: AR prewhitening and "
             "Newey-West (HAC) standard errors with Satterthwaite degrees of freedom "
             "(diagnose.h).\n");
  return hb_out_commit(&o, err);
}

int diag_compare_write(const char *dir, const diag_compare_result *res, hb_error *err) {
  HB_CALL(hb_mkdir_p(dir, err));
  char path[4200], names[NWORST + 2][64];
  const char *png[NWORST + 2];
  int npng = 0, worst[NWORST], nw = worst_sensors(res, worst);
  for (int k = 0; k < nw; k++) {
    HB_CALL(plot_sensor(dir, res, worst[k], names[npng], sizeof names[0], err));
    png[npng] = names[npng], npng++;
  }
  if (nw > 0) {
    snprintf(path, sizeof path, "%s/residual_by_regime.png", dir);
    HB_CALL(diag_plot_regimes(path, res->rec, res->cmp, worst[0], err));
    snprintf(names[npng], sizeof names[0], "residual_by_regime.png");
    png[npng] = names[npng], npng++;
  }
  HB_CALL(plot_peers(dir, res, err));
  snprintf(names[npng], sizeof names[0], "peer_map.png");
  png[npng] = names[npng], npng++;
  snprintf(path, sizeof path, "%s/compare.json", dir);
  HB_CALL(write_json(path, res, err));
  snprintf(path, sizeof path, "%s/report.md", dir);
  return write_md(path, res, png, npng, err);
}
