/* run_table — the loads of a bearing over a range of speeds: one (cached) dynamics run per
 * [transient] speeds_kmh entry, the load moments and azimuth bins linear in between (the
 * transient's and the reduced model's loads). */
#include <stdlib.h>
#include <string.h>

#include "run/run_impl.h"

static double lerp(double a, double b, double w) { return a + w * (b - a); }

/* Load moments between two table speeds: the sums linear, mode, sample count and axial factor
 * of the nearer entry. */
static void lerp_loads(const heat_row_loads *la, const heat_row_loads *lb, double w,
                       heat_row_loads *o) {
  *o = w < 0.5 ? *la : *lb;
  o->fr_mean_n = lerp(la->fr_mean_n, lb->fr_mean_n, w);
  o->fa_mean_n = lerp(la->fa_mean_n, lb->fa_mean_n, w);
  o->fr_rms_n = lerp(la->fr_rms_n, lb->fr_rms_n, w);
  o->fa_rms_n = lerp(la->fa_rms_n, lb->fa_rms_n, w);
  o->fr_peak_n = lerp(la->fr_peak_n, lb->fr_peak_n, w);
  o->fa_peak_n = lerp(la->fa_peak_n, lb->fa_peak_n, w);
  o->g_rr_mean = lerp(la->g_rr_mean, lb->g_rr_mean, w);
  o->g_sl_mean = lerp(la->g_sl_mean, lb->g_sl_mean, w);
}

void run_speed_table_apply(run_case *rc, const run_speed_table *t, double v) {
  int i = 0;
  while (i + 2 < t->n && v > t->e[i + 1].speed_m_s) i++;
  const run_speed_entry *a = &t->e[i], *b = &t->e[i + 1];
  double w = (v - a->speed_m_s) / (b->speed_m_s - a->speed_m_s);
  w = w < 0 ? 0 : (w > 1 ? 1 : w);
  for (int r = 0; r < RUN_ROWS; r++) {
    run_row_state *st = &rc->rows[r];
    const run_row_state *sa = &a->rows[r], *sb = &b->rows[r];
    lerp_loads(&sa->loads, &sb->loads, w, &st->loads);
    for (int e = 0; e < 2; e++)
      for (int k = 0; k < 2; k++) lerp_loads(&sa->band[e][k], &sb->band[e][k], w, &st->band[e][k]);
    for (int k = 0; k < HB_AZIMUTH_BINS; k++)
      st->bins[k] = lerp(a->rows[r].bins[k], b->rows[r].bins[k], w);
    st->damping_w = lerp(a->rows[r].damping_w, b->rows[r].damping_w, w);
  }
  rc->have_bins = 1;
}

/* Speed 0 takes the lowest positive speed's loads (no friction at rest anyway: omega = 0). */
int run_speed_table_build(run_case *rc, const run_opts *o, run_speed_table *tab, hb_error *err) {
  const run_transient_cfg *t = &rc->tr;
  memset(tab, 0, sizeof *tab);
  if (t->n_speeds < 2)
    return hb_fail(err, HB_ERR_VALUE, "[transient] speeds_kmh: at least two speeds");
  tab->e = hb_calloc((size_t)t->n_speeds, sizeof *tab->e, err);
  dyn_load_summary *s = hb_calloc(1, sizeof *s, err);
  if (!tab->e || !s) {
    free(s);
    return HB_ERR_MEM;
  }
  int rc_ = HB_OK, first_pos = -1;
  for (int i = 0; i < t->n_speeds && rc_ == HB_OK; i++) {
    tab->e[i].speed_m_s = t->speeds_m_s[i];
    if (t->speeds_m_s[i] <= 0) continue;
    if (o && o->log)
      fprintf(o->log, "  dynamics table: %.0f km/h\n", t->speeds_m_s[i] * 3.6);
    rc_ = run_loads_at(rc, t->speeds_m_s[i], s, tab->e[i].rows, o, NULL, err);
    if (first_pos < 0) first_pos = i;
  }
  free(s);
  if (rc_ == HB_OK && first_pos < 0)
    rc_ = hb_fail(err, HB_ERR_VALUE, "[transient] speeds_kmh: no speed > 0");
  if (rc_ < 0) {
    run_speed_table_free(tab);
    return rc_;
  }
  for (int i = 0; i < first_pos; i++) { /* at rest: no friction (omega = 0), no damping */
    memcpy(tab->e[i].rows, tab->e[first_pos].rows, sizeof tab->e[i].rows);
    for (int r = 0; r < RUN_ROWS; r++) tab->e[i].rows[r].damping_w = 0;
  }
  tab->n = t->n_speeds;
  return HB_OK;
}

void run_speed_table_free(run_speed_table *t) {
  free(t->e);
  memset(t, 0, sizeof *t);
}

int run_case_table(run_case *rc, const run_opts *o, const run_speed_table **t, hb_error *err) {
  if (!rc->table.e) HB_CALL(run_speed_table_build(rc, o, &rc->table, err));
  *t = &rc->table;
  return HB_OK;
}
