/* run_vibration — `hotbox dynamics --vibration` (run.h): the sensor box's acceleration, its
 * spectrum and its envelope spectrum (resonance demodulation, seed 004 §3.1) written as
 * CSV, JSON and PNG, the bearing's fault frequencies marked and searched for.
 *
 * The axle box is a rigid body with translations only (dyn_model.c: x, y, z per box), so
 * its acceleration is the same at every point of it: the "sensor position" is the box, in
 * the vehicle's directions (longitudinal + forward, lateral +y, vertical down +). The
 * fault lines are those of the model's kinematics (dyn_bearing_fault_frequencies); the
 * REFERENCE §1 values (dyn_bearing_frequencies) are listed beside them. A line is found
 * when the envelope spectrum has a local maximum within 1 % of it, at least one spectral
 * line each side (dyn_spectrum_peak_near);
 * its ratio to the median of the envelope spectrum (the background) says how clear it is.
 * Sources: docs/references.md. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "report/report.h"
#include "run/run.h"

#define VIB_TOL 0.01        /* peak search window, relative */
#define VIB_SPECTRUM_HZ 5000 /* upper end of the acceleration spectrum's plot */
#define VIB_NLINES 11
#define DEG (HB_PI / 180.0)

static const char *const DIRS[3] = {"longitudinal", "lateral", "vertical"};

typedef struct vib_line {
  const char *name;
  double f_hz;
} vib_line;

/* The lines searched and marked: shaft, cage, BPFO and harmonics, BPFI, harmonics and its
 * shaft sidebands, twice the roller spin (a roller defect strikes both races). */
static void fault_lines(const dyn_bearing_freqs *f, vib_line *l) {
  vib_line v[VIB_NLINES] = {{"f_s", f->shaft_hz},          {"FTF", f->ftf_hz},
                            {"f_o", f->bpfo_hz},           {"2f_o", 2 * f->bpfo_hz},
                            {"3f_o", 3 * f->bpfo_hz},      {"f_i", f->bpfi_hz},
                            {"2f_i", 2 * f->bpfi_hz},      {"3f_i", 3 * f->bpfi_hz},
                            {"f_i-f_s", f->bpfi_hz - f->shaft_hz},
                            {"f_i+f_s", f->bpfi_hz + f->shaft_hz},
                            {"2BSF", 2 * f->bsf_hz}};
  memcpy(l, v, sizeof v);
}

typedef struct vib_data {
  long n, nf, ne;    /* samples, spectrum lines, envelope-spectrum lines written */
  double fs_hz, df_hz;
  const double *acc[3];
  double *spec[3], *env_spec[3], *f; /* amplitude spectra (n/2 + 1 lines), frequencies */
  double rms[3], background[3];
  dyn_bearing_freqs ref, kin;
  vib_line lines[VIB_NLINES];
  dyn_peak peak[3][VIB_NLINES];
  int found[3][VIB_NLINES];
} vib_data;

static void vib_free(vib_data *v) {
  for (int d = 0; d < 3; d++) free(v->spec[d]), free(v->env_spec[d]);
  free(v->f);
}

static int vib_analyse(vib_data *v, const case_dyn *cd, hb_error *err) {
  long n = v->n, nl = n / 2 + 1;
  double *env = hb_calloc((size_t)n, sizeof *env, err);
  if (!env) return HB_ERR_MEM;
  int rc = HB_OK;
  v->f = hb_calloc((size_t)nl, sizeof *v->f, err);
  for (int d = 0; d < 3 && v->f; d++) {
    v->spec[d] = hb_calloc((size_t)nl, sizeof(double), err);
    v->env_spec[d] = hb_calloc((size_t)nl, sizeof(double), err);
    if (!v->spec[d] || !v->env_spec[d]) break;
  }
  if (!v->f || !v->spec[2] || !v->env_spec[2]) HB_TRY(HB_ERR_MEM);
  v->df_hz = v->fs_hz / n;
  for (long k = 0; k < nl; k++) v->f[k] = k * v->df_hz;
  double top = 0;
  for (int i = 0; i < VIB_NLINES; i++) top = fmax(top, v->lines[i].f_hz);
  for (int d = 0; d < 3; d++) {
    double s2 = 0, mean = 0;
    for (long i = 0; i < n; i++) mean += v->acc[d][i] / n;
    for (long i = 0; i < n; i++) s2 += (v->acc[d][i] - mean) * (v->acc[d][i] - mean);
    v->rms[d] = sqrt(s2 / n);
    HB_TRY(dyn_amplitude_spectrum(v->acc[d], n, v->spec[d], err));
    HB_TRY(dyn_envelope(v->acc[d], n, v->fs_hz, cd->band_lo_hz, cd->band_hi_hz, env, NULL, err));
    HB_TRY(dyn_amplitude_spectrum(env, n, v->env_spec[d], err));
    v->background[d] = dyn_spectrum_median(v->env_spec[d], nl, v->df_hz, 5.0, 1.2 * top);
    for (int i = 0; i < VIB_NLINES; i++)
      v->found[d][i] = dyn_spectrum_peak_near(v->env_spec[d], nl, v->df_hz, v->lines[i].f_hz,
                                              VIB_TOL, &v->peak[d][i]);
  }
  v->nf = nl;
  v->ne = (long)fmin(nl, floor((cd->band_hi_hz - cd->band_lo_hz) / v->df_hz) + 1);
done:
  free(env);
  return rc;
}

/* ---- files ----------------------------------------------------------------------------- */

static int write_csv(const char *dir, const char *name, const char *head, long n,
                     const double *x, double x_scale, const double *const y[3], hb_error *err) {
  char path[4200];
  hb_out o;
  snprintf(path, sizeof path, "%s/%s", dir, name);
  HB_CALL(hb_out_open(&o, path, err));
  fprintf(o.f, "%s,%s_m_s2,%s_m_s2,%s_m_s2\n", head, DIRS[0], DIRS[1], DIRS[2]);
  for (long i = 0; i < n; i++)
    fprintf(o.f, "%.9g,%.9g,%.9g,%.9g\n", x ? x[i] : i * x_scale, y[0][i], y[1][i], y[2][i]);
  if (ferror(o.f)) {
    hb_out_abort(&o);
    return hb_fail(err, HB_ERR_IO, "%s: write failed", path);
  }
  return hb_out_commit(&o, err);
}

static void json_freqs(rep_json *j, const char *key, const dyn_bearing_freqs *f) {
  rep_json_object(j, key);
  rep_json_number(j, "shaft_hz", f->shaft_hz);
  rep_json_number(j, "ftf_hz", f->ftf_hz);
  rep_json_number(j, "bpfo_hz", f->bpfo_hz);
  rep_json_number(j, "bpfi_hz", f->bpfi_hz);
  rep_json_number(j, "bsf_hz", f->bsf_hz);
  rep_json_end(j);
}

static void json_fault(rep_json *j, const case_dyn *cd) {
  static const char *const types[] = {"none", "outer", "inner", "roller"};
  const dyn_bearing_fault *f = &cd->model.fault;
  rep_json_object(j, "fault");
  rep_json_string(j, "type", types[f->type]);
  rep_json_int(j, "box", cd->model.fault_box);
  if (f->type != DYN_FAULT_NONE) {
    rep_json_int(j, "row", f->row);
    rep_json_number(j, "length_mm", f->length_m * 1e3);
    rep_json_number(j, "depth_mm", f->depth_m * 1e3);
    rep_json_number(j, "angle_deg", f->angle_rad / DEG);
    /* H_0 against each race it touches (a roller defect: both) */
    const dyn_bearing_params *b = &cd->model.bearing;
    if (f->type != DYN_FAULT_INNER)
      rep_json_number(j, "release_outer_um", 1e6 * dyn_bearing_fault_release(b, f, 0));
    if (f->type != DYN_FAULT_OUTER)
      rep_json_number(j, "release_inner_um", 1e6 * dyn_bearing_fault_release(b, f, 1));
  }
  rep_json_end(j);
}

static int write_json(const char *dir, const case_dyn *cd, int box, const vib_data *v,
                      hb_error *err) {
  char path[4200];
  snprintf(path, sizeof path, "%s/vibration.json", dir);
  rep_json *j;
  HB_CALL(rep_json_open(path, &j, err));
  rep_json_string(j, "case", cd->name);
  rep_json_number(j, "speed_kmh", cd->speed_m_s * 3.6);
  rep_json_bool(j, "irregularity", cd->model.use_irregularity);
  rep_json_int(j, "sensor_box", box);
  rep_json_string(j, "sensor", "axle box (rigid, translations only): its acceleration, "
                  "longitudinal + forward, lateral +y, vertical down +");
  rep_json_number(j, "sample_rate_hz", v->fs_hz);
  rep_json_int(j, "samples", v->n);
  rep_json_number(j, "duration_s", v->n / v->fs_hz);
  rep_json_number(j, "resolution_hz", v->df_hz);
  rep_json_array(j, "band_hz");
  rep_json_number(j, NULL, cd->band_lo_hz);
  rep_json_number(j, NULL, cd->band_hi_hz);
  rep_json_end(j);
  rep_json_string(j, "window", "hann");
  json_fault(j, cd);
  rep_json_object(j, "frequencies");
  json_freqs(j, "reference", &v->ref); /* REFERENCE §1, cos alpha0 */
  json_freqs(j, "model", &v->kin);     /* the model's kinematics, cos a_m: searched */
  rep_json_end(j);
  rep_json_number(j, "tolerance_rel", VIB_TOL);
  rep_json_array(j, "directions");
  for (int d = 0; d < 3; d++) {
    rep_json_object(j, NULL);
    rep_json_string(j, "direction", DIRS[d]);
    rep_json_number(j, "rms_m_s2", v->rms[d]);
    rep_json_number(j, "envelope_background_m_s2", v->background[d]);
    rep_json_array(j, "lines");
    for (int i = 0; i < VIB_NLINES; i++) {
      const dyn_peak *p = &v->peak[d][i];
      rep_json_object(j, NULL);
      rep_json_string(j, "line", v->lines[i].name);
      rep_json_number(j, "f_hz", v->lines[i].f_hz);
      rep_json_bool(j, "found", v->found[d][i]);
      rep_json_number(j, "f_peak_hz", v->found[d][i] ? p->f_hz : NAN);
      rep_json_number(j, "rel_error", v->found[d][i] ? p->f_hz / v->lines[i].f_hz - 1 : NAN);
      rep_json_number(j, "amplitude_m_s2", v->found[d][i] ? p->amp : NAN);
      rep_json_number(j, "ratio_to_background",
                      v->found[d][i] ? p->amp / v->background[d] : NAN);
      rep_json_end(j);
    }
    rep_json_end(j);
    rep_json_end(j);
  }
  rep_json_end(j);
  return rep_json_close(&j, err);
}

static int write_plots(const char *dir, const case_dyn *cd, int box, const vib_data *v,
                       hb_error *err) {
  char path[4200], title[256];
  const char *names[2] = {"lateral", "vertical"};
  int n = (int)v->n;
  double *t = hb_calloc((size_t)n, sizeof *t, err);
  if (!t) return HB_ERR_MEM;
  int rc = HB_OK;
  for (long i = 0; i < n; i++) t[i] = i / v->fs_hz;
  rep_plot_opts po = {0};
  po.title = title;
  const double *ya[2] = {v->acc[1], v->acc[2]};
  rep_xy_plot xy = {"Time [s]", "Acceleration [m/s^2]", 0, 0, 0, 0, NULL, NULL};
  snprintf(title, sizeof title, "Axle box %d acceleration, %.0f km/h", box, cd->speed_m_s * 3.6);
  snprintf(path, sizeof path, "%s/vibration_accel.png", dir);
  HB_TRY(rep_plot_xy(path, n, t, 2, names, ya, &xy, &po, err));
  /* spectrum, the envelope's band marked */
  const double *ys[2] = {v->spec[1] + 1, v->spec[2] + 1};
  double band[2] = {cd->band_lo_hz, cd->band_hi_hz};
  const char *band_names[2] = {"band", "band"};
  rep_xy_plot xs = {"Frequency [Hz]", "Amplitude [m/s^2]", 1, 0,
                    fmin(VIB_SPECTRUM_HZ, 0.5 * v->fs_hz), 2, band, band_names};
  snprintf(title, sizeof title, "Axle box %d acceleration spectrum (Hann, %.2f Hz lines)", box,
           v->df_hz);
  snprintf(path, sizeof path, "%s/vibration_spectrum.png", dir);
  HB_TRY(rep_plot_xy(path, (int)v->nf - 1, v->f + 1, 2, names, ys, &xs, &po, err));
  /* envelope spectrum with the fault lines */
  double mx[VIB_NLINES], top = 0;
  const char *ml[VIB_NLINES];
  for (int i = 0; i < VIB_NLINES; i++) { /* by frequency (insertion), for the staggering */
    int k = i;
    for (; k > 0 && mx[k - 1] > v->lines[i].f_hz; k--) mx[k] = mx[k - 1], ml[k] = ml[k - 1];
    mx[k] = v->lines[i].f_hz, ml[k] = v->lines[i].name;
    top = fmax(top, v->lines[i].f_hz);
  }
  const double *ye[2] = {v->env_spec[1] + 1, v->env_spec[2] + 1};
  rep_xy_plot xe = {"Frequency [Hz]", "Envelope amplitude [m/s^2]", 0, 0,
                    fmin(1.15 * top, (v->ne - 1) * v->df_hz), VIB_NLINES, mx, ml};
  snprintf(title, sizeof title, "Envelope spectrum, band %.0f-%.0f Hz (box %d)",
           cd->band_lo_hz, cd->band_hi_hz, box);
  snprintf(path, sizeof path, "%s/envelope_spectrum.png", dir);
  HB_TRY(rep_plot_xy(path, (int)v->ne - 1, v->f + 1, 2, names, ye, &xe, &po, err));
done:
  free(t);
  return rc;
}

int run_vibration_write(const char *dir, const case_dyn *cd, int box, const double *const acc[3],
                        long n, double fs_hz, int print, hb_error *err) {
  if (n < 64)
    return hb_fail(err, HB_ERR_VALUE, "--vibration: %ld samples of box %d, too few for a "
                   "spectrum (a longer [run] distance_m)", n, box);
  if (!(cd->band_hi_hz <= 0.5 * fs_hz))
    return hb_fail(err, HB_ERR_VALUE, "--vibration: [run] vibration_band_hi_hz = %g Hz is "
                   "above the Nyquist frequency %g Hz of the time step", cd->band_hi_hz,
                   0.5 * fs_hz);
  vib_data v;
  memset(&v, 0, sizeof v);
  v.n = n, v.fs_hz = fs_hz;
  for (int d = 0; d < 3; d++) v.acc[d] = acc[d];
  double omega = cd->speed_m_s / cd->model.vehicle.wheel_radius_m;
  dyn_bearing_frequencies(&cd->model.bearing, cd->speed_m_s, cd->model.vehicle.wheel_radius_m,
                          &v.ref);
  dyn_bearing_fault_frequencies(&cd->model.bearing, omega, &v.kin);
  fault_lines(&v.kin, v.lines);
  int rc = HB_OK;
  HB_TRY(vib_analyse(&v, cd, err));
  HB_TRY(write_csv(dir, "vibration.csv", "t_s", n, NULL, 1.0 / fs_hz, acc, err));
  const double *sp[3] = {v.spec[0], v.spec[1], v.spec[2]};
  HB_TRY(write_csv(dir, "vibration_spectrum.csv", "f_hz", v.nf, v.f, 0, sp, err));
  const double *es[3] = {v.env_spec[0], v.env_spec[1], v.env_spec[2]};
  HB_TRY(write_csv(dir, "envelope_spectrum.csv", "f_hz", v.ne, v.f, 0, es, err));
  HB_TRY(write_json(dir, cd, box, &v, err));
  HB_TRY(write_plots(dir, cd, box, &v, err));
  if (print) {
    printf("  vibration of box %d: %ld samples at %.0f Hz (%.3f Hz lines), envelope band "
           "%.0f-%.0f Hz; vertical envelope peaks:", box, n, fs_hz, v.df_hz, cd->band_lo_hz,
           cd->band_hi_hz);
    for (int i = 2; i < 6; i++)
      if (v.found[2][i])
        printf(" %s %.2f Hz (%.3g x bg)", v.lines[i].name, v.peak[2][i].f_hz,
               v.peak[2][i].amp / v.background[2]);
    printf("\n  wrote %s/{vibration.csv,vibration_spectrum.csv,envelope_spectrum.csv,"
           "vibration.json,*.png}\n", dir);
  }
done:
  vib_free(&v);
  return rc;
}
