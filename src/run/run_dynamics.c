/* run_dynamics — `hotbox dynamics`: one dynamics case's run with its outputs written as it
 * goes (run.h): loads.csv and rollers_<box>.csv by the sample callback, summary.json from
 * the run's statistics (dyn_summary.c), the terminal summary. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "report/report.h"
#include "run/run.h"

#define DYN_PEAKS 5 /* spectrum peaks reported */

/* What the sample callback writes (loads.csv) and accumulates (summary.json). */
typedef struct dyn_acc {
  FILE *csv;
  int rows, z;
  double speed_m_s, distance_m;
  int progress, last_pct;
  int failed; /* HB_ERR_MEM when the series could not grow */
  long cap;
  dyn_sample_stats st;    /* the run's statistics (dyn_summary.c) */
  FILE *rollers;   /* DIR/rollers_<box>.csv at full rate, or NULL */
  int rollers_box; /* -1: none */
  int full_rate;   /* the model outputs every step (rollers, vibration) */
  double out_every, next_out; /* at full rate: loads.csv decimation (0: every step) */
  double *acc0, *wr0; /* box 0 series for the spectra */
  int vib_box;        /* --vibration: the sensor's box, else -1 */
  double *vib[3];     /* its acceleration, every step (longitudinal, lateral, vertical) */
  long vib_n;
  const volatile sig_atomic_t *stop;
} dyn_acc;

static int dyn_grow(dyn_acc *r) {
  long cap = 2 * r->cap + 1024;
  double *a = realloc(r->acc0, (size_t)cap * sizeof *a);
  if (!a) return HB_ERR_MEM;
  r->acc0 = a;
  double *w = realloc(r->wr0, (size_t)cap * sizeof *w);
  if (!w) return HB_ERR_MEM;
  r->wr0 = w;
  for (int d = 0; r->vib_box >= 0 && d < 3; d++) {
    double *v = realloc(r->vib[d], (size_t)cap * sizeof *v);
    if (!v) return HB_ERR_MEM;
    r->vib[d] = v;
  }
  r->cap = cap;
  return HB_OK;
}

static int stopped(const dyn_acc *r) { return r->stop && *r->stop; }

static int dyn_on_sample(const dyn_model_sample *s, void *user) {
  dyn_acc *r = user;
  if (r->st.n == r->cap && dyn_grow(r) < 0) {
    r->failed = HB_ERR_MEM;
    return 1;
  }
  if (r->vib_box >= 0) {
    if (r->vib_n == r->cap && dyn_grow(r) < 0) {
      r->failed = HB_ERR_MEM;
      return 1;
    }
    for (int d = 0; d < 3; d++) r->vib[d][r->vib_n] = s->box_accel_xyz_m_s2[r->vib_box][d];
    r->vib_n++;
  }
  if (r->rollers) {
    int b = r->rollers_box;
    fprintf(r->rollers, "%.9g,%.9g", s->t_s, s->psi_rad[b][0]);
    for (int i = 0; i < r->rows * r->z; i++) fprintf(r->rollers, ",%.6g", s->roller_n[b][i]);
    fputc('\n', r->rollers);
  }
  if (r->full_rate) {
    if (s->t_s + 1e-12 < r->next_out) return stopped(r);
    r->next_out += r->out_every;
  }
  fprintf(r->csv, "%.9g,%.9g", s->t_s, s->x_m);
  for (int k = 0; k < DYN_MODEL_NBOX; k++) {
    for (int row = 0; row < 2; row++)
      fprintf(r->csv, ",%.9g,%.9g", s->row_radial_n[k][row], s->row_axial_n[k][row]);
    fprintf(r->csv, ",%.9g,%.9g,%.9g,%.9g,%.9g", s->bearing_force_n[k], s->roller_max_n[k],
            s->wheel_rail_n[k], s->wheel_rail_lateral_n[k], s->box_accel_m_s2[k]);
  }
  fputc('\n', r->csv);
  r->acc0[r->st.n] = s->box_accel_m_s2[0];
  r->wr0[r->st.n] = s->wheel_rail_n[0];
  dyn_sample_stats_add(&r->st, s);
  if (r->progress) {
    int pct = (int)(100 * s->t_s * r->speed_m_s / r->distance_m);
    if (pct != r->last_pct) fprintf(stderr, "\rdynamics: %3d %%", pct);
    r->last_pct = pct;
  }
  return stopped(r);
}

static void dyn_json_stat(rep_json *j, const char *key, const dyn_stat *a, long n) {
  rep_json_object(j, key);
  rep_json_number(j, "mean", dyn_stat_mean(a, n));
  rep_json_number(j, "rms", dyn_stat_rms(a, n));
  rep_json_number(j, "std", dyn_stat_std(a, n));
  rep_json_number(j, "peak", n ? a->peak : NAN);
  rep_json_number(j, "min", n ? a->min : NAN);
  rep_json_end(j);
}

static void dyn_json_peaks(rep_json *j, const char *key, const dyn_peak *pk, int npk) {
  rep_json_array(j, key);
  for (int i = 0; i < npk; i++) {
    rep_json_object(j, NULL);
    rep_json_number(j, "f_hz", pk[i].f_hz);
    rep_json_number(j, "amplitude", pk[i].amp);
    rep_json_end(j);
  }
  rep_json_end(j);
}

/* The axle-box acceleration in the sample's three directions (dynamics.h): the statistics
 * and the largest |value| of each. */
static void dyn_json_acc_xyz(rep_json *j, const dyn_acc *r, int k) {
  static const char *const dir[3] = {"longitudinal", "lateral", "vertical"};
  rep_json_object(j, "box_acc_xyz_m_s2");
  for (int d = 0; d < 3; d++) {
    const dyn_stat *a = &r->st.acc_xyz[k][d];
    rep_json_object(j, dir[d]);
    rep_json_number(j, "mean", dyn_stat_mean(a, r->st.n));
    rep_json_number(j, "rms", dyn_stat_rms(a, r->st.n));
    rep_json_number(j, "std", dyn_stat_std(a, r->st.n));
    rep_json_number(j, "abs_peak", r->st.n ? r->st.acc_xyz_abs_peak_m_s2[k][d] : NAN);
    rep_json_end(j);
  }
  rep_json_end(j);
}

static void dyn_json_box(rep_json *j, const dyn_acc *r, int k) {
  rep_json_object(j, NULL);
  rep_json_int(j, "box", k);
  dyn_json_stat(j, "bearing_force_n", &r->st.bearing[k], r->st.n);
  rep_json_array(j, "rows");
  for (int row = 0; row < r->rows; row++) {
    rep_json_object(j, NULL);
    dyn_json_stat(j, "radial_n", &r->st.radial[k][row], r->st.n);
    dyn_json_stat(j, "axial_n", &r->st.axial[k][row], r->st.n);
    /* mean power of the bearing damping (seed 003 eq. (4)): its work over the duration */
    rep_json_number(j, "damping_power_w",
                    dyn_sample_stats_damping_w(&r->st, k, row));
    rep_json_end(j);
  }
  rep_json_end(j);
  dyn_json_stat(j, "wheel_rail_n", &r->st.wheel_rail[k], r->st.n);
  dyn_json_stat(j, "wheel_rail_lateral_n", &r->st.lateral[k], r->st.n);
  dyn_json_stat(j, "max_roller_n", &r->st.roller[k], r->st.n);
  dyn_json_stat(j, "box_acc_m_s2", &r->st.acc_xyz[k][2], r->st.n); /* vertical */
  rep_json_number(j, "box_acc_abs_peak_m_s2", r->st.acc_xyz_abs_peak_m_s2[k][2]);
  dyn_json_acc_xyz(j, r, k);
  rep_json_object(j, "roller_load_by_azimuth_n");
  rep_json_number(j, "bin_width_deg", 360.0 / HB_AZIMUTH_BINS);
  rep_json_string(j, "azimuth", "bin b covers [10 b, 10 b + 10) deg from the top (psi = 0)");
  rep_json_array(j, "rows");
  for (int row = 0; row < r->rows; row++) {
    rep_json_array(j, NULL);
    for (int b = 0; b < HB_AZIMUTH_BINS; b++)
      rep_json_number(j, NULL,
                      dyn_sample_stats_bin_mean(&r->st, k, row, b));
    rep_json_end(j);
  }
  rep_json_end(j);
  rep_json_end(j);
  rep_json_end(j);
}

static int dyn_write_summary(const char *path, const case_dyn *cd, const dyn_acc *r,
                             const dyn_model_info *info, hb_error *err) {
  static const char *const spectra[] = {"china", "german_low", "german_high"};
  double fs = r->st.n > 1 && r->st.t_last_s > 0 ? (r->st.n - 1) / r->st.t_last_s : 0, df;
  dyn_peak pa[DYN_PEAKS], pw[DYN_PEAKS];
  int na, nw;
  HB_CALL(dyn_spectrum_peaks(r->acc0, r->st.n, fs, DYN_PEAKS, pa, &na, &df, err));
  HB_CALL(dyn_spectrum_peaks(r->wr0, r->st.n, fs, DYN_PEAKS, pw, &nw, &df, err));
  const dyn_vehicle_params *v = &cd->model.vehicle;
  rep_json *j;
  HB_CALL(rep_json_open(path, &j, err));
  rep_json_string(j, "case", cd->name);
  rep_json_string(j, "vehicle_file", cd->vehicle_path);
  rep_json_bool(j, "interrupted", stopped(r));
  rep_json_number(j, "speed_kmh", cd->speed_m_s * 3.6);
  rep_json_number(j, "distance_m", cd->distance_m);
  rep_json_number(j, "distance_done_m", r->st.t_last_s * cd->speed_m_s);
  rep_json_number(j, "run_in_m", cd->run_in_m);
  rep_json_number(j, "duration_s", r->st.t_last_s);
  rep_json_number(j, "sample_rate_hz", fs);
  rep_json_int(j, "samples", r->st.n);
  rep_json_string(j, "irregularity",
                  cd->model.use_irregularity ? spectra[cd->model.irr.spectrum] : "none");
  rep_json_int(j, "irregularity_seed", (long long)cd->model.irr.seed);
  rep_json_bool(j, "wheel_defects", cd->model.use_defects);
  rep_json_number(j, "static_wheel_load_n", dyn_static_wheel_load_n(v));
  rep_json_object(j, "model");
  rep_json_number(j, "dt_s", info->dt_s);
  rep_json_string(j, "dt_limit", info->dt_limit ? info->dt_limit : "");
  rep_json_number(j, "beam_length_m", info->beam_length_m);
  rep_json_int(j, "modes", info->n_modes);
  rep_json_int(j, "fasteners", info->n_fasteners);
  rep_json_int(j, "steps", info->steps);
  rep_json_number(j, "wall_s", info->wall_s);
  rep_json_number(j, "simulated_per_wall",
                  info->wall_s > 0 ? info->steps * info->dt_s / info->wall_s : NAN);
  rep_json_end(j);
  rep_json_array(j, "boxes");
  for (int k = 0; k < DYN_MODEL_NWHEEL; k++) dyn_json_box(j, r, k);
  rep_json_end(j);
  if (cd->model.use_drive) {
    const dyn_drive_params *d = &cd->model.drive;
    rep_json_object(j, "drive");
    rep_json_string(j, "gear_side", d->gear_side ? "right" : "left");
    rep_json_bool(j, "traction", cd->model.use_traction);
    rep_json_bool(j, "mesh_variation", cd->model.use_mesh_ripple);
    rep_json_number(j, "mesh_hz", dyn_drive_mesh_hz(d, cd->speed_m_s, v->wheel_radius_m));
    rep_json_number(j, "train_resistance_n",
                    dyn_drive_resistance_n(d, cd->speed_m_s, v->gravity_m_s2));
    rep_json_array(j, "wheelsets");
    for (int w = 0; w < DYN_MODEL_NWHEELSET; w++) {
      rep_json_object(j, NULL);
      dyn_json_stat(j, "mesh_force_n", &r->st.mesh[w], r->st.n);
      dyn_json_stat(j, "motor_torque_nm", &r->st.torque[w], r->st.n);
      dyn_json_stat(j, "motor_power_w", &r->st.power[w], r->st.n);
      dyn_json_stat(j, "traction_n", &r->st.traction[w], r->st.n);
      rep_json_end(j);
    }
    rep_json_end(j);
    rep_json_end(j);
  }
  rep_json_object(j, "spectrum_box0");
  rep_json_string(j, "window", "hann");
  rep_json_number(j, "resolution_hz", df);
  rep_json_number(j, "nyquist_hz", 0.5 * fs); /* lines above it alias (run.output_hz = 0: every step) */
  dyn_json_peaks(j, "box_acc_m_s2", pa, na);
  dyn_json_peaks(j, "wheel_rail_n", pw, nw);
  rep_json_end(j);
  return rep_json_close(&j, err);
}

static void dyn_print(const case_dyn *cd, const dyn_acc *r, const dyn_model_info *info,
                      const char *dir) {
  printf("dynamics %s: %.1f m at %.1f km/h after %.1f m run-in%s, %ld samples\n", cd->name,
         r->st.t_last_s * cd->speed_m_s, cd->speed_m_s * 3.6, cd->run_in_m,
         stopped(r) ? " (INTERRUPTED)" : "", r->st.n);
  printf("  dt %.4g s (%s), %ld steps, wall %.2f s (%.3g simulated s per wall s)\n", info->dt_s,
         info->dt_limit ? info->dt_limit : "?", info->steps, info->wall_s,
         info->wall_s > 0 ? info->steps * info->dt_s / info->wall_s : 0.0);
  for (int k = 0; k < DYN_MODEL_NWHEEL && r->st.n; k++)
    printf(
        "  box %d: bearing mean %.1f kN peak %.1f kN, wheel-rail mean %.1f kN peak %.1f kN, "
        "max roller %.2f kN\n",
        k, r->st.bearing[k].sum / r->st.n / 1e3, r->st.bearing[k].peak / 1e3,
        r->st.wheel_rail[k].sum / r->st.n / 1e3, r->st.wheel_rail[k].peak / 1e3, r->st.roller[k].peak / 1e3);
  if (cd->model.use_drive && r->st.n) {
    const dyn_drive_params *d = &cd->model.drive;
    double fm = dyn_drive_mesh_hz(d, cd->speed_m_s, cd->model.vehicle.wheel_radius_m), p = 0;
    double fs = r->st.t_last_s > 0 ? (r->st.n - 1) / r->st.t_last_s : 0;
    for (int w = 0; w < DYN_MODEL_NWHEELSET; w++) p += r->st.power[w].sum / r->st.n;
    printf("  drive: mesh %.0f Hz, traction power %.1f kW on the car's rotors (R V = %.1f kW)\n",
           fm, p / 1e3,
           DYN_MODEL_NWHEELSET *
               dyn_drive_wheelset_power_w(d, cd->speed_m_s, cd->model.vehicle.gravity_m_s2) / 1e3);
    if (fs > 0 && fm > 0.5 * fs)
      printf("  note: the output's %.0f Hz sampling aliases the mesh line (its spectrum in "
             "summary.json); run.output_hz = 0 samples every step\n", fs);
  }
  printf("  wrote %s/{loads.csv,summary.json}\n", dir);
}

static void dyn_csv_header(FILE *f) {
  fputs("t_s,x_m", f);
  for (int k = 0; k < DYN_MODEL_NBOX; k++)
    fprintf(f,
            ",b%d_r0_radial_n,b%d_r0_axial_n,b%d_r1_radial_n,b%d_r1_axial_n,b%d_bearing_force_n,"
            "b%d_max_roller_n,w%d_wheel_rail_n,w%d_lateral_n,b%d_box_acc_m_s2",
            k, k, k, k, k, k, k, k, k);
  fputc('\n', f);
}

/* Runs the model with the callback writing loads.csv; commits it and summary.json also when
 * interrupted. */
static int run_and_write(const case_dyn *cd, dyn_model *m, const char *dir, const run_dyn_opts *ro,
                         dyn_acc *r, dyn_model_info *info, hb_error *err) {
  char path[4200];
  hb_out csv;
  HB_CALL(hb_mkdir_p(dir, err));
  snprintf(path, sizeof path, "%s/loads.csv", dir);
  HB_CALL(hb_out_open(&csv, path, err));
  dyn_csv_header(csv.f);
  r->csv = csv.f;
  hb_out rol = {0};
  r->rollers_box = cd->rollers_box;
  if (cd->rollers_box >= 0) { /* full rate: every step, loads.csv decimated in the callback */
    char rpath[4200];
    snprintf(rpath, sizeof rpath, "%s/rollers_%d.csv", dir, cd->rollers_box);
    if (hb_out_open(&rol, rpath, err) < 0) {
      hb_out_abort(&csv);
      return err->code;
    }
    fputs("t_s,psi0_rad", rol.f);
    for (int row = 0; row < r->rows; row++)
      for (int j = 0; j < r->z; j++) fprintf(rol.f, ",r%d_q%d_n", row, j);
    fputc('\n', rol.f);
    r->rollers = rol.f;
  }
  r->full_rate = cd->rollers_box >= 0 || r->vib_box >= 0;
  r->out_every = r->full_rate && cd->output_hz > 0 ? 1 / cd->output_hz : 0;
  dyn_model_opts o = {.speed_m_s = cd->speed_m_s,
                      .distance_m = cd->distance_m,
                      .run_in_m = cd->run_in_m,
                      .output_hz = r->full_rate ? 0 : cd->output_hz,
                      .output = dyn_on_sample,
                      .user = r,
                      .log = ro->log};
  int rc = dyn_model_run(m, &o, err);
  if (r->progress) fputc('\n', stderr);
  if (rc == HB_OK && r->failed) rc = hb_fail(err, r->failed, "out of memory for the series");
  if (rc == HB_OK && ferror(csv.f)) rc = hb_fail(err, HB_ERR_IO, "%s: write failed", path);
  dyn_model_get_info(m, info);
  if (rc == HB_OK && r->vib_box >= 0 && !stopped(r)) { /* before the commits: a bad band
                                                          leaves no file */
    const double *acc[3] = {r->vib[0], r->vib[1], r->vib[2]};
    rc = run_vibration_write(dir, cd, r->vib_box, acc, r->vib_n, 1.0 / info->dt_s, ro->print,
                             err);
  }
  if (rc < 0) {
    hb_out_abort(&csv);
    if (r->rollers) hb_out_abort(&rol);
    return rc;
  }
  if (r->rollers && hb_out_commit(&rol, err) < 0) {
    hb_out_abort(&csv);
    return err->code;
  }
  HB_CALL(hb_out_commit(&csv, err));
  snprintf(path, sizeof path, "%s/summary.json", dir);
  return dyn_write_summary(path, cd, r, info, err);
}

int run_dynamics(const case_dyn *cd, dyn_model *m, const char *dir, const run_dyn_opts *o,
                 double *t_last_s, hb_error *err) {
  dyn_acc *r = hb_calloc(1, sizeof *r, err);
  if (!r) return HB_ERR_MEM;
  r->rows = cd->model.bearing.rows;
  r->z = cd->model.bearing.rollers_per_row;
  dyn_sample_stats_init(&r->st, r->rows, r->z);
  r->speed_m_s = cd->speed_m_s;
  r->distance_m = cd->distance_m;
  r->progress = o->progress;
  r->last_pct = -1;
  r->stop = o->stop;
  r->vib_box = !o->vibration          ? -1
               : cd->vibration_box >= 0 ? cd->vibration_box
                                        : cd->model.fault_box;
  if (cd->output_hz > 0) r->cap = (long)(cd->distance_m / cd->speed_m_s * cd->output_hz) + 16;
  r->acc0 = hb_calloc((size_t)r->cap + 1, sizeof(double), err);
  r->wr0 = hb_calloc((size_t)r->cap + 1, sizeof(double), err);
  dyn_model_info info;
  int rc = HB_ERR_MEM;
  if (r->acc0 && r->wr0) rc = r->vib_box < 0 || dyn_grow(r) == HB_OK ? HB_OK : HB_ERR_MEM;
  if (rc == HB_OK) rc = run_and_write(cd, m, dir, o, r, &info, err);
  else hb_fail(err, HB_ERR_MEM, "out of memory for the series");
  if (rc == HB_OK && o->print) dyn_print(cd, r, &info, dir);
  if (t_last_s) *t_last_s = r->st.t_last_s;
  free(r->acc0), free(r->wr0);
  for (int d = 0; d < 3; d++) free(r->vib[d]);
  free(r);
  return rc;
}
