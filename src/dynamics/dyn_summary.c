/* dyn_summary — the statistics of a run's samples (dynamics.h): running sums, azimuth bins,
 * damping power, the static wheel load and the amplitude spectrum's peaks. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "dynamics/dynamics.h"

double dyn_stat_mean(const dyn_stat *a, long n) { return n ? a->sum / n : NAN; }

double dyn_stat_rms(const dyn_stat *a, long n) { return n ? sqrt(a->sumsq / n) : NAN; }

double dyn_stat_std(const dyn_stat *a, long n) {
  double mean = dyn_stat_mean(a, n), ms = n ? a->sumsq / n : NAN;
  return sqrt(fmax(ms - mean * mean, 0));
}

static void stat_add(dyn_stat *a, double v, long n) {
  a->sum += v;
  a->sumsq += v * v;
  if (!n || v > a->peak) a->peak = v;
  if (!n || v < a->min) a->min = v;
}

void dyn_sample_stats_init(dyn_sample_stats *s, int rows, int rollers_per_row) {
  memset(s, 0, sizeof *s);
  s->rows = rows;
  s->rollers_per_row = rollers_per_row;
}

static void bin_rollers(dyn_sample_stats *s, const dyn_model_sample *m, int k) {
  int z = s->rollers_per_row;
  for (int row = 0; row < s->rows; row++)
    for (int j = 0; j < z; j++) {
      int b = (int)(m->psi_rad[k][j] / (2 * HB_PI) * HB_AZIMUTH_BINS);
      b = b < 0 ? 0 : b >= HB_AZIMUTH_BINS ? HB_AZIMUTH_BINS - 1 : b;
      s->bin_sum_n[k][row][b] += m->roller_n[k][(size_t)row * z + j];
      s->bin_count[k][row][b]++;
    }
}

void dyn_sample_stats_add(dyn_sample_stats *s, const dyn_model_sample *m) {
  long n = s->n;
  for (int k = 0; k < DYN_MODEL_NBOX; k++) {
    for (int row = 0; row < s->rows; row++) {
      stat_add(&s->radial[k][row], m->row_radial_n[k][row], n);
      stat_add(&s->axial[k][row], m->row_axial_n[k][row], n);
      s->damping_j[k][row] = m->row_damping_j[k][row];
      s->damping_w[k][row] = m->row_damping_w[k][row];
    }
    stat_add(&s->bearing[k], m->bearing_force_n[k], n);
    stat_add(&s->roller[k], m->roller_max_n[k], n);
    for (int d = 0; d < 3; d++) {
      double a = m->box_accel_xyz_m_s2[k][d];
      stat_add(&s->acc_xyz[k][d], a, n);
      s->acc_xyz_abs_peak_m_s2[k][d] = fmax(s->acc_xyz_abs_peak_m_s2[k][d], fabs(a));
    }
    bin_rollers(s, m, k);
  }
  for (int k = 0; k < DYN_MODEL_NWHEEL; k++) {
    stat_add(&s->wheel_rail[k], m->wheel_rail_n[k], n);
    stat_add(&s->lateral[k], m->wheel_rail_lateral_n[k], n);
  }
  for (int j = 0; j < DYN_MODEL_NWHEELSET; j++) {
    stat_add(&s->mesh[j], m->mesh_force_n[j], n);
    stat_add(&s->torque[j], m->motor_torque_nm[j], n);
    stat_add(&s->power[j], m->motor_power_w[j], n);
    stat_add(&s->traction[j], m->traction_n[j], n);
  }
  s->t_last_s = m->t_s;
  s->n++;
}

double dyn_sample_stats_bin_mean(const dyn_sample_stats *s, int box, int row, int b) {
  long c = s->bin_count[box][row][b];
  return c ? s->bin_sum_n[box][row][b] / c : NAN;
}

double dyn_sample_stats_damping_w(const dyn_sample_stats *s, int box, int row) {
  return s->t_last_s > 0 ? s->damping_j[box][row] / s->t_last_s : s->damping_w[box][row];
}

double dyn_static_wheel_load_n(const dyn_vehicle_params *v) {
  return v->gravity_m_s2 *
         (v->car_mass_kg / 8 + v->bogie_mass_kg / 4 + v->wheelset_mass_kg / 2 + v->axle_box_mass_kg);
}

/* Inserts p into the descending list pk[0..*npk) of at most max entries. */
static void insert_peak(dyn_peak *pk, int *npk, int max, dyn_peak p) {
  int i = *npk < max ? (*npk)++ : max;
  for (; i > 0 && pk[i - 1].amp < p.amp; i--)
    if (i < max) pk[i] = pk[i - 1];
  if (i < max) pk[i] = p;
}

int dyn_spectrum_peaks(const double *x, long n, double fs_hz, int max_peaks, dyn_peak *pk,
                       int *npk, double *df_hz, hb_error *err) {
  *npk = 0;
  *df_hz = n > 0 ? fs_hz / n : 0;
  if (n < 8) return HB_OK;
  double *amp = hb_calloc((size_t)n / 2 + 1, sizeof *amp, err);
  if (!amp) return HB_ERR_MEM;
  int rc = dyn_amplitude_spectrum(x, n, amp, err); /* Hann-windowed, mean removed */
  long kmax = (n - 1) / 2; /* lines 0 < k < n/2, below Nyquist */
  for (long k = 2; rc == HB_OK && k < kmax; k++)
    if (amp[k] > amp[k - 1] && amp[k] >= amp[k + 1])
      insert_peak(pk, npk, max_peaks, (dyn_peak){k * fs_hz / n, amp[k]});
  free(amp);
  return rc;
}
