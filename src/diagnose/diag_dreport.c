/* diagnose/dreport — hotbox diagnose's outputs (diagnose.h): diagnosis.json, report.md,
 * report.html (the same content, its plots embedded as data URIs: one file that opens
 * offline) and the PNGs. Temperatures in °C, their differences in K = °C. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "diagnose/diag_impl.h"

#define DAY_S 86400.0
#define MAX_PNG 24
/* an accepted effect this correlated with a parameter that has a prior (diag_candidate
 * max_corr_tested) has the trade-off said in the summary: the acceptance's corr_max */
#define PRIOR_CORR 0.95

typedef struct out_ctx {
  const diag_diagnosis_result *res;
  const diag_diagnosis *d;
  const fleet_rec *rec;
  long n, n_train;
} out_ctx;

/* ---- plain language ------------------------------------------------------------------- */

/* Who the effect acts on, as a sentence's subject. */
static void who(const diag_candidate *c, char *buf, size_t n) {
  const diag_effect *e = &c->effect;
  int gear = !strcmp(e->mech->id, "gear_side_load");
  switch (e->scope) {
  case DIAG_SCOPE_BEARING:
    snprintf(buf, n, "Bearing %d of wheelset %d of car %s", e->bearing, e->wheelset, e->car);
    break;
  case DIAG_SCOPE_AXLE: snprintf(buf, n, "Both bearings of wheelset %d of car %s", e->wheelset, e->car); break;
  case DIAG_SCOPE_BOGIE: snprintf(buf, n, "The bearings of bogie %d of car %s", e->bogie, e->car); break;
  case DIAG_SCOPE_CAR:
    snprintf(buf, n, gear ? "The gearbox-side bearings (bearing 1) of motor car %s"
                          : "The bearings of car %s", e->car);
    break;
  case DIAG_SCOPE_CAR_TYPE: snprintf(buf, n, "The bearings of the %s cars", fleet_car_type_name(e->type)); break;
  case DIAG_SCOPE_SIDE: snprintf(buf, n, "Bearing %d of every axle", e->bearing); break;
  default: snprintf(buf, n, "Every bearing"); break;
  }
}

/* The sensors c acts on (the first of those it was fitted on). */
static int targets(const diag_candidate *c) { return c->n_target > 0 ? c->n_target : c->n_sensors; }

/* What the held-out RMSE is of, in words: "hourly means" for the default block. */
static void block_words(const diag_diagnosis *d, char *buf, size_t n) {
  double b = diag_diagnosis_held_block_s(d);
  if (b <= 0) snprintf(buf, n, "samples");
  else if (fabs(b - 3600) < 0.5) snprintf(buf, n, "hourly means");
  else if (fmod(b, 60) == 0) snprintf(buf, n, "%g-minute means", b / 60);
  else snprintf(buf, n, "%g-s means", b);
}

/* Two candidates whose ΔBIC differ by no more than this are equally supported by the data
 * ("not worth more than a bare mention", Kass & Raftery 1995, J. Am. Stat. Assoc. 90: 773). */
#define EQUIV_DBIC 2.0

static int same_candidate(const diag_candidate *a, const diag_candidate *b) {
  return a->step == b->step && a->effect.mech == b->effect.mech && !strcmp(a->target, b->target);
}

/* Is tried candidate c one that passed every test in effect e's step but was not chosen
 * (another had the lower ΔBIC)? */
static int passed_beside(const diag_candidate *c, const diag_candidate *e) {
  return c->accepted && c->step == e->step && !same_candidate(c, e);
}

/* Does the data tell c, passed beside e, from e? Not when their ΔBIC differ by <= EQUIV_DBIC. */
static int equally_supported(const diag_candidate *c, const diag_candidate *e) {
  return c->delta_bic - e->delta_bic <= EQUIV_DBIC;
}

/* The accepted effect of tried candidate c's step, or NULL. */
static const diag_candidate *effect_of_step(const diag_diagnosis *d, const diag_candidate *c) {
  for (int k = 0; k < diag_diagnosis_num_effects(d); k++) {
    const diag_candidate *e = diag_diagnosis_effect(d, k);
    if (e->step == c->step) return e;
  }
  return NULL;
}

/* The largest change, signed, the accepted effects made to c's sensors (final minus initial:
 * every accepted effect, so on a sensor two effects share it counts both), its sensor into
 * *sensor (may be NULL; -1 when c has none). */
static double largest_change(const out_ctx *o, const diag_candidate *c, int *sensor) {
  double pk = 0;
  int best = c->n_sensors ? c->sensor[0] : -1;
  for (int q = 0; q < targets(c); q++) {
    const double *a = diag_diagnosis_sim_k(o->d, c->sensor[q], 0),
                 *b = diag_diagnosis_sim_k(o->d, c->sensor[q], 1);
    for (long i = 0; i < o->n; i++) {
      double x = b[i] - a[i];
      if (isfinite(x) && fabs(x) > fabs(pk)) pk = x, best = c->sensor[q];
    }
  }
  if (sensor) *sensor = best;
  return pk;
}

static void summary_effect(const out_ctx *o, const diag_candidate *c, char *buf, size_t n) {
  const diag_mech *m = c->effect.mech;
  char w[160];
  who(c, w, sizeof w);
  double pk = largest_change(o, c, NULL);
  int one = c->effect.scope == DIAG_SCOPE_BEARING;
  size_t k = !strcmp(m->id, "sensor_lag")
                 ? (size_t)snprintf(buf, n, "%s read%s up to %.1f °C behind the model when the "
                                    "temperature changes fast", w, one ? "s" : "", fabs(pk))
                 : (size_t)snprintf(buf, n, "%s run%s up to %.1f °C %s than the model", w,
                                    one ? "s" : "", fabs(pk), pk >= 0 ? "hotter" : "cooler");
  if (m->onset && c->effect.onset_s > fleet_rec_time_s(o->rec)[0] + 3600 && k < n)
    k += (size_t)snprintf(buf + k, n - k, " from day %.1f", c->effect.onset_s / DAY_S);
  if (k < n) k += (size_t)snprintf(buf + k, n - k, ". Left out: %s (%s %.3g ± %.2g %s", m->description,
                                   m->param[0].meaning, c->effect.value[0], c->se[0], m->param[0].unit);
  for (int j = 1; j < m->n_param && k < n; j++)
    k += (size_t)snprintf(buf + k, n - k, "; %s %.3g ± %.2g %s", m->param[j].meaning,
                          c->effect.value[j], c->se[j], m->param[j].unit);
  if (k < n) k += (size_t)snprintf(buf + k, n - k, ").");
  if (isfinite(c->type_film_factor) && k < n)
    k += (size_t)snprintf(buf + k, n - k, " The factor is relative to the other %s sensors: the "
                          "car type's installation factor was refitted with it (x %.4f ± %.4f on "
                          "the calibration's), since the calibration had fitted one factor to "
                          "them and the target alike.", fleet_car_type_name(c->effect.type),
                          c->type_film_factor, c->type_film_factor_se);
  if (!strcmp(m->id, "wheel_flat") && k < n) {
    if (isfinite(c->flat_mm))
      k += (size_t)snprintf(buf + k, n - k, " In hotbox's dynamics and friction chain that is "
                            "the heat of a flat about %.0f mm long.", c->flat_mm);
    else
      k += (size_t)snprintf(buf + k, n - k, " That is more heat than a wheel flat's impacts can "
                            "make (%.1f W per bearing at 300 km/h for a 60 mm flat in hotbox's "
                            "chain): the likelier cause is a damaged bearing (a spalled raceway, "
                            "a rubbing cage or seal), to be inspected.", diag_flat_max_heat_w());
  }
  if (c->max_corr > PRIOR_CORR && c->max_corr > c->max_corr_tested && k < n)
    k += (size_t)snprintf(buf + k, n - k, " Its response resembles a change of %s "
                          "(correlation %.3f between the two estimates): the recordings tell them "
                          "apart by the shape of the response, and the standard error above "
                          "includes that trade-off and the calibration's prior on the scatter of "
                          "nominally identical bearings.", c->max_corr_with, c->max_corr);
  for (int t = 0; t < diag_diagnosis_num_tried(o->d) && k < n; t++) {
    const diag_candidate *a = diag_diagnosis_tried(o->d, t);
    if (!passed_beside(a, c) || !equally_supported(a, c)) continue;
    const char *u = a->effect.mech->param[0].unit;
    k += (size_t)snprintf(buf + k, n - k, " Equally supported by the data (ΔBIC within %.0f): "
                          "%s at %s (%s %.4g ± %.2g%s%s); the recordings do not tell the two "
                          "apart.", EQUIV_DBIC, a->effect.mech->id, a->target,
                          a->effect.mech->param[0].key, a->effect.value[0], a->se[0],
                          strcmp(u, "1") ? " " : "", strcmp(u, "1") ? u : "");
  }
  char bw[32];
  block_words(o->d, bw, sizeof bw);
  if (k < n)
    snprintf(buf + k, n - k, " Modelling it lowers the held-out error of those sensors' %s "
             "from %.2f °C to %.2f °C (of the samples, with the sensor's noise: "
             "%.2f °C to %.2f °C).", bw, c->rmse_held_before_k, c->rmse_held_after_k,
             c->rmse_held_sample_before_k, c->rmse_held_sample_after_k);
}

/* ---- diagnosis.json ------------------------------------------------------------------- */

static void json_sensors(rep_json *j, const fleet_rec *rec, const diag_candidate *c) {
  rep_json_array(j, "sensors");
  for (int q = 0; q < targets(c); q++) rep_json_string(j, NULL, fleet_rec_sensor(rec, c->sensor[q])->id);
  rep_json_end(j);
  if (c->n_sensors == targets(c)) return;
  rep_json_array(j, "refitted_sensors"); /* the type's others, with its installation factor */
  for (int q = targets(c); q < c->n_sensors; q++)
    rep_json_string(j, NULL, fleet_rec_sensor(rec, c->sensor[q])->id);
  rep_json_end(j);
}

static void json_alternatives(rep_json *j, const out_ctx *o, const diag_candidate *e);

/* effect: 0 a rejected candidate, 1 an accepted effect, 2 an alternative that passed beside
 * one. */
static void json_candidate(rep_json *j, const out_ctx *o, const diag_candidate *c, int effect) {
  const diag_mech *m = c->effect.mech;
  rep_json_object(j, NULL);
  rep_json_string(j, "id", m->id);
  if (effect) rep_json_string(j, "description", m->description);
  rep_json_string(j, "scope", diag_scope_name(c->effect.scope));
  rep_json_string(j, "target", c->target);
  json_sensors(j, o->rec, c);
  rep_json_int(j, "step", c->step + 1);
  rep_json_int(j, "mismatch", c->mismatch + 1); /* 0: the scan of effects from the start */
  rep_json_number(j, "score", c->score);
  if (c->fitted) {
    rep_json_object(j, "parameters");
    for (int k = 0; k < m->n_param; k++) {
      rep_json_object(j, m->param[k].key);
      rep_json_number(j, "value", c->effect.value[k]);
      rep_json_number(j, "std", c->se[k]);
      rep_json_string(j, "unit", m->param[k].unit);
      rep_json_end(j);
    }
    rep_json_end(j);
    if (isfinite(c->type_film_factor)) {
      rep_json_object(j, "type_installation_factor"); /* on the calibration's */
      rep_json_number(j, "value", c->type_film_factor);
      rep_json_number(j, "std", c->type_film_factor_se);
      rep_json_string(j, "unit", "1");
      rep_json_end(j);
    }
    rep_json_number(j, "start_s", m->onset ? c->effect.onset_s : fleet_rec_time_s(o->rec)[0]);
    rep_json_number(j, "start_std_s", m->onset ? c->onset_se_s : NAN);
    rep_json_number(j, "delta_bic", c->delta_bic);
    rep_json_number(j, "n_eff", c->n_eff);
    rep_json_int(j, "n_samples", c->n_obs);
    rep_json_object(j, "rmse_before_c");
    rep_json_number(j, "training", c->rmse_train_before_k);
    rep_json_number(j, "held_out", c->rmse_held_before_k);
    rep_json_number(j, "held_out_samples", c->rmse_held_sample_before_k);
    rep_json_end(j);
    rep_json_object(j, "rmse_after_c");
    rep_json_number(j, "training", c->rmse_train_after_k);
    rep_json_number(j, "held_out", c->rmse_held_after_k);
    rep_json_number(j, "held_out_samples", c->rmse_held_sample_after_k);
    rep_json_end(j);
    rep_json_number(j, "ljung_box_before", c->lb_before);
    rep_json_number(j, "ljung_box_after", c->lb_after);
    rep_json_number(j, "max_correlation", c->max_corr);
    rep_json_string(j, "max_correlation_with", c->max_corr_with);
    rep_json_number(j, "max_correlation_tested", c->max_corr_tested);
    rep_json_int(j, "iterations", c->iterations);
    if (!strcmp(m->id, "wheel_flat")) {
      rep_json_number(j, "implied_flat_length_mm", c->flat_mm);
      rep_json_bool(j, "flat_plausible", isfinite(c->flat_mm));
      if (!isfinite(c->flat_mm))
        rep_json_string(j, "alternative", "a damaged bearing (spalled raceway, rubbing cage or seal)");
    }
  }
  if (!effect) rep_json_string(j, "failed", c->failed);
  const diag_candidate *e = effect == 2 ? effect_of_step(o->d, c) : NULL;
  if (e) {
    rep_json_number(j, "delta_bic_gap", c->delta_bic - e->delta_bic);
    rep_json_bool(j, "equally_supported", equally_supported(c, e));
  }
  if (effect == 1) json_alternatives(j, o, c);
  rep_json_end(j);
}

/* The candidates that passed every test in e's step beside it, each with its ΔBIC gap to e
 * and whether the data tell it from e (gap > EQUIV_DBIC). */
static void json_alternatives(rep_json *j, const out_ctx *o, const diag_candidate *e) {
  rep_json_array(j, "alternatives");
  for (int k = 0; k < diag_diagnosis_num_tried(o->d); k++) {
    const diag_candidate *c = diag_diagnosis_tried(o->d, k);
    if (passed_beside(c, e)) json_candidate(j, o, c, 2);
  }
  rep_json_end(j);
}

static void json_mismatches(rep_json *j, const char *key, const out_ctx *o, const diag_compare *cmp) {
  rep_json_array(j, key);
  for (int k = 0; k < diag_compare_num_mismatches(cmp); k++)
    diag_json_mismatch(j, o->rec, diag_compare_mismatch(cmp, k), k + 1);
  rep_json_end(j);
}

static int write_json(const char *path, const out_ctx *o, const char *summary, hb_error *err) {
  rep_json *j;
  HB_CALL(rep_json_open(path, &j, err));
  const diag_diagnosis *d = o->d;
  int ne = diag_diagnosis_num_effects(d);
  rep_json_string(j, "case", o->res->case_path);
  rep_json_string(j, "recordings", o->res->rec_path);
  rep_json_string(j, "verdict", ne ? "missing_physics" : "adequate");
  rep_json_string(j, "summary", summary);
  rep_json_int(j, "sensors", fleet_rec_num_sensors(o->rec));
  rep_json_int(j, "samples", o->n);
  rep_json_number(j, "split_s", fleet_calib_split_s(o->res->calib));
  json_mismatches(j, "mismatches", o, diag_diagnosis_compare(d, 0));
  rep_json_array(j, "effects");
  for (int k = 0; k < ne; k++) json_candidate(j, o, diag_diagnosis_effect(d, k), 1);
  rep_json_end(j);
  rep_json_array(j, "rejected");
  for (int k = 0; k < diag_diagnosis_num_tried(d); k++) {
    const diag_candidate *c = diag_diagnosis_tried(d, k);
    if (!c->accepted) json_candidate(j, o, c, 0);
  }
  rep_json_end(j);
  json_mismatches(j, "mismatches_after", o, diag_diagnosis_compare(d, 1));
  long sims;
  double ss;
  diag_diagnosis_sim_stats(d, &sims, &ss);
  rep_json_object(j, "timings_s");
  rep_json_number(j, "read_and_model", o->res->time_s[0]);
  rep_json_number(j, "calibration", o->res->time_s[1]);
  rep_json_number(j, "diagnosis", o->res->time_s[2]);
  rep_json_number(j, "total", o->res->time_s[3]);
  rep_json_number(j, "rom_build_or_load", o->res->rom_s);
  rep_json_end(j);
  rep_json_int(j, "diagnosis_simulations", sims);
  rep_json_number(j, "diagnosis_simulation_s", ss);
  return rep_json_close(&j, err);
}

/* ---- plots -------------------------------------------------------------------------------- */

/* The sensor of c with the largest |final - initial|. */
static int worst_of(const out_ctx *o, const diag_candidate *c) {
  int s;
  largest_change(o, c, &s);
  return s;
}

static int plot_before_after(const char *dir, const out_ctx *o, int s, char *name, size_t nn,
                             hb_error *err) {
  char fid[40], path[4200], title[160];
  diag_file_id(fleet_rec_sensor(o->rec, s)->id, fid, sizeof fid);
  snprintf(name, nn, "before_after_%s.png", fid);
  snprintf(path, sizeof path, "%s/%s", dir, name);
  snprintf(title, sizeof title, "%s: recorded, the model before and with the effects found",
           fleet_rec_sensor(o->rec, s)->id);
  double *kmh = hb_calloc((size_t)o->n, sizeof *kmh, err);
  if (!kmh) return HB_ERR_MEM;
  for (long i = 0; i < o->n; i++) kmh[i] = o->res->speed_m_s[i] * 3.6;
  const char *names[3] = {"recorded", "before", "with effects"};
  const double *series[3] = {fleet_rec_temp_k(o->rec, s), diag_diagnosis_sim_k(o->d, s, 0),
                             diag_diagnosis_sim_k(o->d, s, 1)};
  rep_plot_opts po = {.title = title};
  int rc = rep_plot_history(path, (int)o->n, fleet_rec_time_s(o->rec), 3, names, series, kmh, &po, err);
  free(kmh);
  return rc;
}

/* ---- report.md and report.html, written side by side ---------------------------------- */

typedef struct doc {
  FILE *md, *html;
  const char *dir;
} doc;

static void html_text(FILE *f, const char *s) {
  for (; *s; s++) {
    if (*s == '<') fputs("&lt;", f);
    else if (*s == '>') fputs("&gt;", f);
    else if (*s == '&') fputs("&amp;", f);
    else fputc(*s, f);
  }
}

static void doc_h(doc *d, int level, const char *s) {
  fprintf(d->md, "%.*s %s\n\n", level, "####", s);
  fprintf(d->html, "<h%d>", level);
  html_text(d->html, s);
  fprintf(d->html, "</h%d>\n", level);
}

static void doc_p(doc *d, const char *s) {
  fprintf(d->md, "%s\n\n", s);
  fputs("<p>", d->html);
  html_text(d->html, s);
  fputs("</p>\n", d->html);
}

/* A table row of nc cells ('|'-free text); header rows start the table. */
static void doc_row(doc *d, int header, int nc, const char *const *cells) {
  fputs("|", d->md);
  for (int k = 0; k < nc; k++) fprintf(d->md, " %s |", cells[k]);
  fputs("\n", d->md);
  if (header) {
    fputs("|", d->md);
    for (int k = 0; k < nc; k++) fputs("---|", d->md);
    fputs("\n", d->md);
    fputs("<table>\n", d->html);
  }
  fputs("<tr>", d->html);
  for (int k = 0; k < nc; k++) {
    fputs(header ? "<th>" : "<td>", d->html);
    html_text(d->html, cells[k]);
    fputs(header ? "</th>" : "</td>", d->html);
  }
  fputs("</tr>\n", d->html);
}

static void doc_table_end(doc *d) {
  fputs("\n", d->md);
  fputs("</table>\n", d->html);
}

static const char B64[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/* The PNG dir/name as a data URI into f (RFC 4648 base64). */
static int embed_png(FILE *f, const char *dir, const char *name, hb_error *err) {
  char path[4200];
  snprintf(path, sizeof path, "%s/%s", dir, name);
  FILE *in = fopen(path, "rb");
  if (!in) return hb_fail(err, HB_ERR_IO, "%s: cannot read the plot to embed it", path);
  fputs("data:image/png;base64,", f);
  unsigned char b[3];
  size_t k;
  while ((k = fread(b, 1, 3, in)) > 0) {
    unsigned v = (unsigned)b[0] << 16 | (k > 1 ? (unsigned)b[1] << 8 : 0) | (k > 2 ? b[2] : 0);
    char o[4] = {B64[v >> 18 & 63], B64[v >> 12 & 63], k > 1 ? B64[v >> 6 & 63] : '=',
                 k > 2 ? B64[v & 63] : '='};
    fwrite(o, 1, 4, f);
  }
  int bad = ferror(in);
  fclose(in);
  return bad ? hb_fail(err, HB_ERR_IO, "%s: read error", path) : HB_OK;
}

static int doc_img(doc *d, const char *name, const char *caption, hb_error *err) {
  fprintf(d->md, "![%s](%s)\n\n", caption, name);
  fputs("<figure><img alt=\"", d->html);
  html_text(d->html, caption);
  fputs("\" src=\"", d->html);
  HB_CALL(embed_png(d->html, d->dir, name, err));
  fputs("\"><figcaption>", d->html);
  html_text(d->html, caption);
  fputs("</figcaption></figure>\n", d->html);
  return HB_OK;
}

static void cand_row(doc *dc, const diag_diagnosis *d, const diag_candidate *c) {
  char par[160] = "", dbic[32] = "", held[48] = "", score[16], outcome[200];
  const diag_mech *m = c->effect.mech;
  if (c->fitted) {
    for (int k = 0; k < m->n_param; k++)
      snprintf(par + strlen(par), sizeof par - strlen(par), "%s%s %.3g ± %.2g %s", k ? "; " : "",
               m->param[k].key, c->effect.value[k], c->se[k], m->param[k].unit);
    if (m->onset)
      snprintf(par + strlen(par), sizeof par - strlen(par), "; onset day %.2f", c->effect.onset_s / DAY_S);
    snprintf(dbic, sizeof dbic, "%+.1f", c->delta_bic);
    snprintf(held, sizeof held, "%.3f -> %.3f", c->rmse_held_before_k, c->rmse_held_after_k);
  }
  snprintf(score, sizeof score, "%.3f", c->score);
  char step[32];
  if (c->mismatch >= 0) snprintf(step, sizeof step, "%d / %d", c->step + 1, c->mismatch + 1);
  else snprintf(step, sizeof step, "%d / scan", c->step + 1);
  const diag_candidate *e = c->accepted ? effect_of_step(d, c) : NULL;
  if (!c->accepted) snprintf(outcome, sizeof outcome, "%s", c->failed);
  else if (!e || same_candidate(c, e)) snprintf(outcome, sizeof outcome, "accepted");
  else
    snprintf(outcome, sizeof outcome, "passed every test, not chosen: ΔBIC %+.1f on %s at %s%s",
             c->delta_bic - e->delta_bic, e->effect.mech->id, e->target,
             equally_supported(c, e) ? " (equally supported)" : "");
  const char *cells[8] = {step, m->id, c->target, score, par, dbic, held, outcome};
  doc_row(dc, 0, 8, cells);
}

static int write_docs(doc *dc, const out_ctx *o, const char *summary, char png[][64], int npng,
                      hb_error *err) {
  const diag_diagnosis *d = o->d;
  const fleet_rec *rec = o->rec;
  const double *t = fleet_rec_time_s(rec);
  char buf[1024];
  snprintf(buf, sizeof buf, "hotbox diagnose: %s against %s", o->res->rec_path, o->res->case_path);
  doc_h(dc, 1, buf);
  doc_p(dc, summary);
  snprintf(buf, sizeof buf, "%d sensors, %ld samples over %.1f days; the first %.1f days fitted "
           "(calibration and every candidate), the rest held out. Verdict: %s.",
           fleet_rec_num_sensors(rec), o->n, (t[o->n - 1] - t[0]) / DAY_S,
           (fleet_calib_split_s(o->res->calib) - t[0]) / DAY_S,
           diag_diagnosis_num_effects(d) ? "missing_physics" : "adequate");
  doc_p(dc, buf);
  doc_h(dc, 2, "Before and after");
  for (int k = 0; k < npng; k++)
    if (!strncmp(png[k], "before_after", 12)) HB_CALL(doc_img(dc, png[k], png[k], err));
  doc_h(dc, 2, "The residual patterns that pointed to the mechanism");
  const diag_compare *c0 = diag_diagnosis_compare(d, 0);
  int nm = diag_compare_num_mismatches(c0);
  if (!nm) doc_p(dc, "No mismatch was located: the residuals show no change at an onset larger "
                     "than the compare thresholds (README \"Compare\").");
  else {
    const char *hd[7] = {"rank", "scope", "group", "signature", "magnitude K", "from day", "regime / moves with"};
    doc_row(dc, 1, 7, hd);
    for (int k = 0; k < nm; k++) {
      const diag_mismatch *m = diag_compare_mismatch(c0, k);
      char r[16], mag[32], day[32], reg[160];
      snprintf(r, sizeof r, "%d", k + 1);
      snprintf(mag, sizeof mag, "%+.2f", m->magnitude_k);
      snprintf(day, sizeof day, "%.2f", m->start_s / DAY_S);
      snprintf(reg, sizeof reg, "%s", m->regime);
      for (int q = 0; q < m->n_corr; q++)
        snprintf(reg + strlen(reg), sizeof reg - strlen(reg), "%s%s", q ? ", " : "; ",
                 diag_regressor_name(m->corr[q]));
      const char *cells[7] = {r, diag_scope_name(m->scope), m->group, m->signature, mag, day, reg};
      doc_row(dc, 0, 7, cells);
    }
    doc_table_end(dc);
  }
  for (int k = 0; k < npng; k++)
    if (!strncmp(png[k], "residual_by_regime", 18)) HB_CALL(doc_img(dc, png[k], png[k], err));
  doc_h(dc, 2, "Candidates: accepted and rejected");
  char bw[32];
  block_words(d, bw, sizeof bw);
  snprintf(buf, sizeof buf, "Step / mismatch, mechanism, target, ranking score (share of the "
           "residual its linearised fit explains), the fitted parameters (± standard error), ΔBIC "
           "at the effective sample size, the held-out RMSE of its sensors' %s before and after "
           "(°C), and the outcome: accepted, or the first test it failed.", bw);
  doc_p(dc, buf);
  const char *hd[8] = {"step", "mechanism", "target", "score", "parameters", "ΔBIC", "held-out RMSE", "outcome"};
  doc_row(dc, 1, 8, hd);
  for (int k = 0; k < diag_diagnosis_num_tried(d); k++) cand_row(dc, d, diag_diagnosis_tried(d, k));
  doc_table_end(dc);
  snprintf(buf, sizeof buf, "Acceptance needs all of: ΔBIC <= -10 with the effective sample "
           "size of the autocorrelated residuals, the held-out RMSE of the affected sensors (of %s, "
           "where the effect acts: the sensor's white noise is no model's to predict) down by at "
           "least 20 %%, parameters identifiable (standard error below half the value, no "
           "correlation above 0.95 with a parameter that has no prior, not at a bound; a "
           "sensor's friction factor and offset carry the calibration's priors, which the "
           "standard errors include), and the residuals' whiteness (Ljung-Box) "
           "no worse. Method: src/diagnose/diag_fit.c.", bw);
  doc_p(dc, buf);
  return HB_OK;
}

int diag_diagnosis_write(const char *dir, const diag_diagnosis_result *res, hb_error *err) {
  HB_CALL(hb_mkdir_p(dir, err));
  out_ctx o = {.res = res, .d = res->diag, .rec = res->rec, .n = fleet_rec_num_samples(res->rec),
               .n_train = diag_diagnosis_num_train(res->diag)};
  const diag_diagnosis *d = res->diag;
  int ne = diag_diagnosis_num_effects(d);
  /* the summary */
  char summary[4096] = "";
  if (!ne)
    snprintf(summary, sizeof summary, "The model explains the recordings: no candidate mechanism "
             "passed the four tests (%d tried on %d located mismatch%s). Verdict: adequate.",
             diag_diagnosis_num_tried(d), diag_compare_num_mismatches(diag_diagnosis_compare(d, 0)),
             diag_compare_num_mismatches(diag_diagnosis_compare(d, 0)) == 1 ? "" : "es");
  for (int k = 0; k < ne; k++) {
    size_t l = strlen(summary);
    if (l) summary[l++] = ' ', summary[l] = 0;
    summary_effect(&o, diag_diagnosis_effect(d, k), summary + l, sizeof summary - l);
  }
  /* plots: before/after of each effect's most affected sensor, the residual by regime of
   * the first mismatch's first sensor */
  char png[MAX_PNG][64], path[4200];
  int npng = 0;
  for (int k = 0; k < ne && npng < MAX_PNG - 1; k++) {
    int s = worst_of(&o, diag_diagnosis_effect(d, k));
    int dup = 0;
    for (int j = 0; j < k; j++) dup |= worst_of(&o, diag_diagnosis_effect(d, j)) == s;
    if (s < 0 || dup) continue;
    HB_CALL(plot_before_after(dir, &o, s, png[npng], sizeof png[0], err));
    npng++;
  }
  const diag_compare *c0 = diag_diagnosis_compare(d, 0);
  if (diag_compare_num_mismatches(c0)) {
    snprintf(png[npng], sizeof png[0], "residual_by_regime.png");
    snprintf(path, sizeof path, "%s/%s", dir, png[npng]);
    HB_CALL(diag_plot_regimes(path, res->rec, c0, diag_compare_mismatch(c0, 0)->sensor[0], err));
    npng++;
  }
  snprintf(path, sizeof path, "%s/diagnosis.json", dir);
  HB_CALL(write_json(path, &o, summary, err));
  hb_out md, html;
  snprintf(path, sizeof path, "%s/report.md", dir);
  HB_CALL(hb_out_open(&md, path, err));
  snprintf(path, sizeof path, "%s/report.html", dir);
  int rc = hb_out_open(&html, path, err);
  if (rc < 0) {
    hb_out_abort(&md);
    return rc;
  }
  fputs("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>hotbox "
        "diagnose</title><style>body{font-family:sans-serif;max-width:70em;margin:2em auto;"
        "line-height:1.4}table{border-collapse:collapse;font-size:90%}td,th{border:1px solid "
        "#bbb;padding:2px 6px;vertical-align:top}img{max-width:100%}</style></head><body>\n",
        html.f);
  doc dc = {.md = md.f, .html = html.f, .dir = dir};
  rc = write_docs(&dc, &o, summary, png, npng, err);
  fputs("</body></html>\n", html.f);
  if (rc < 0) {
    hb_out_abort(&md), hb_out_abort(&html);
    return rc;
  }
  rc = hb_out_commit(&md, err);
  if (rc < 0) {
    hb_out_abort(&html);
    return rc;
  }
  return hb_out_commit(&html, err);
}
