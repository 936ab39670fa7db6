/* dyncase — dynamics case file -> dyn_model_params + run options (case.h). Every key is
 * read through the typed hb_cfg getters with a range, in the unit its name carries, and
 * converted to SI here; the model never sees km/h or mm.
 * Sources: docs/references.md. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "case/case.h"

#define DEG (HB_PI / 180.0)

/* Reads section.key as a double in [lo, hi] into *v (unchanged when absent) times scale. */
static int get_scaled(hb_cfg *c, const char *sec, const char *key, double lo, double hi,
                      double scale, double *v, hb_error *err) {
  double d;
  HB_CALL(hb_cfg_double(c, sec, key, 0, *v / scale, lo, hi, &d, err));
  *v = d * scale;
  return HB_OK;
}

/* name among names[n] -> its index; an error naming file:line and the choices otherwise. */
static int get_choice(hb_cfg *c, const char *sec, const char *key, const char *def,
                      const char *const *names, int n, int *idx, hb_error *err) {
  const char *v;
  HB_CALL(hb_cfg_string(c, sec, key, 0, def, &v, err));
  for (int i = 0; i < n; i++)
    if (strcmp(v, names[i]) == 0) {
      *idx = i;
      return HB_OK;
    }
  char where[1200], list[512] = "";
  hb_cfg_origin(c, sec, key, where, sizeof where);
  for (int i = 0; i < n; i++) {
    size_t len = strlen(list);
    snprintf(list + len, sizeof list - len, "%s%s", i ? (i + 1 == n ? " or " : ", ") : "",
             names[i]);
  }
  return hb_fail(err, HB_ERR_VALUE, "%s: expected %s, got '%s'", where, list, v);
}

/* Vehicle keys (the file's [vehicle] section, then the case's [vehicle] over it): the
 * fields of DYN_VEHICLE_PARAMS (dynamics.h), named as the fields, in their SI units. */
static int read_vehicle_keys(hb_cfg *c, dyn_vehicle_params *v, hb_error *err) {
  const char *s = "vehicle";
#define READ_KEY(name, def, lo, hi, doc) HB_CALL(get_scaled(c, s, #name, lo, hi, 1, &v->name, err));
  DYN_VEHICLE_PARAMS(READ_KEY)
#undef READ_KEY
  static const char *const treads[] = {"worn", "conical"};
  int t = (int)v->tread;
  HB_CALL(get_choice(c, s, "tread", treads[t], treads, 2, &t, err));
  v->tread = (dyn_tread)t;
  return HB_OK;
}

/* [drive] (a motor car's traction transmission, loads/vehicles/motor.ini): enabled, traction
 * and mesh_variation as 0/1, gear_side left | right, and the fields of DYN_DRIVE_PARAMS. */
static int read_drive_keys(hb_cfg *c, dyn_model_params *p, hb_error *err) {
  const char *s = "drive";
  long on = p->use_drive, tr = p->use_traction, rip = p->use_mesh_ripple;
  HB_CALL(hb_cfg_int(c, s, "enabled", 0, on, 0, 1, &on, err));
  HB_CALL(hb_cfg_int(c, s, "traction", 0, tr, 0, 1, &tr, err));
  HB_CALL(hb_cfg_int(c, s, "mesh_variation", 0, rip, 0, 1, &rip, err));
  p->use_drive = (int)on, p->use_traction = (int)tr, p->use_mesh_ripple = (int)rip;
  static const char *const sides[] = {"left", "right"};
  int g = p->drive.gear_side;
  HB_CALL(get_choice(c, s, "gear_side", sides[g], sides, 2, &g, err));
  p->drive.gear_side = g;
  dyn_drive_params *d = &p->drive;
#define READ_KEY(name, def, lo, hi, doc) HB_CALL(get_scaled(c, s, #name, lo, hi, 1, &d->name, err));
  DYN_DRIVE_PARAMS(READ_KEY)
#undef READ_KEY
  return HB_OK;
}

/* [vehicle] wheelset = rigid | flexible, wheelset_modes = N (bending modes per plane, 1 ..
 * DYN_FLEXWS_MAX_MODES, default 6 when flexible); [flexible_wheelset]: the fields of
 * DYN_FLEXWS_PARAMS (the beam model and the modal damping ratio, dynamics.h). */
static int read_flexws_keys(hb_cfg *c, dyn_model_params *p, hb_error *err) {
  static const char *const kinds[] = {"rigid", "flexible"};
  int flex = p->wheelset_modes > 0;
  HB_CALL(get_choice(c, "vehicle", "wheelset", kinds[flex], kinds, 2, &flex, err));
  long n = p->wheelset_modes > 0 ? p->wheelset_modes : 6;
  HB_CALL(hb_cfg_int(c, "vehicle", "wheelset_modes", 0, n, 1, DYN_FLEXWS_MAX_MODES, &n, err));
  if (!flex && hb_cfg_get(c, "vehicle", "wheelset_modes")) {
    char where[1200];
    hb_cfg_origin(c, "vehicle", "wheelset_modes", where, sizeof where);
    return hb_fail(err, HB_ERR_VALUE, "%s: wheelset_modes needs [vehicle] wheelset = flexible",
                   where);
  }
  p->wheelset_modes = flex ? (int)n : 0;
  dyn_flexws_params *f = &p->flexws;
#define READ_KEY(name, def, lo, hi, doc) \
  HB_CALL(get_scaled(c, "flexible_wheelset", #name, lo, hi, 1, &f->name, err));
  DYN_FLEXWS_PARAMS(READ_KEY)
#undef READ_KEY
  return HB_OK;
}

static int read_vehicle(hb_cfg *c, case_dyn *cd, hb_error *err) {
  const char *rel;
  HB_CALL(hb_cfg_string(c, "vehicle", "file", 0, "../loads/vehicles/trailer.ini", &rel, err));
  HB_CALL(hb_path_join(hb_cfg_dir(c), rel, cd->vehicle_path, sizeof cd->vehicle_path, err));
  hb_cfg *vc = NULL;
  int rc = hb_cfg_load(cd->vehicle_path, &vc, err);
  if (rc < 0) {
    char where[1200];
    hb_cfg_origin(c, "vehicle", "file", where, sizeof where);
    return hb_error_prefix(err, "%s", hb_cfg_get(c, "vehicle", "file") ? where : "vehicle file");
  }
  rc = read_vehicle_keys(vc, &cd->model.vehicle, err);
  if (rc == HB_OK) rc = read_drive_keys(vc, &cd->model, err);
  if (rc == HB_OK) rc = read_flexws_keys(vc, &cd->model, err);
  if (rc == HB_OK) rc = hb_cfg_check_unused(vc, err);
  hb_cfg_destroy(&vc);
  HB_CALL(rc);
  HB_CALL(read_vehicle_keys(c, &cd->model.vehicle, err));
  HB_CALL(read_flexws_keys(c, &cd->model, err));
  return read_drive_keys(c, &cd->model, err);
}

static int read_run(hb_cfg *c, case_dyn *cd, hb_error *err) {
  const char *s = "run";
  HB_CALL(hb_cfg_double(c, s, "speed_kmh", 1, 0, 1, 600, &cd->speed_m_s, err));
  cd->speed_m_s /= 3.6;
  HB_CALL(hb_cfg_double(c, s, "distance_m", 1, 0, 0.01, 1e5, &cd->distance_m, err));
  HB_CALL(hb_cfg_double(c, s, "run_in_m", 0, 20, 0, 1e4, &cd->run_in_m, err));
  HB_CALL(hb_cfg_double(c, s, "output_hz", 0, 5000, 0, 1e7, &cd->output_hz, err));
  HB_CALL(hb_cfg_double(c, s, "dt_s", 0, 0, 0, 1e-2, &cd->model.dt_s, err));
  long rb = -1;
  HB_CALL(hb_cfg_int(c, s, "rollers_box", 0, -1, -1, DYN_MODEL_NBOX - 1, &rb, err));
  cd->rollers_box = (int)rb;
  long vb = -1; /* -1: the fault's box ([bearing] fault_box) */
  HB_CALL(hb_cfg_int(c, s, "vibration_box", 0, -1, -1, DYN_MODEL_NBOX - 1, &vb, err));
  cd->vibration_box = (int)vb;
  HB_CALL(hb_cfg_double(c, s, "vibration_band_lo_hz", 0, DYN_VIB_BAND_LO_HZ, 1, 1e6,
                        &cd->band_lo_hz, err));
  HB_CALL(hb_cfg_double(c, s, "vibration_band_hi_hz", 0, DYN_VIB_BAND_HI_HZ, 1, 1e6,
                        &cd->band_hi_hz, err));
  if (!(cd->band_lo_hz < cd->band_hi_hz)) {
    char where[1200];
    hb_cfg_origin(c, s, "vibration_band_lo_hz", where, sizeof where);
    return hb_fail(err, HB_ERR_VALUE, "%s: vibration_band_lo_hz = %g must be below "
                   "vibration_band_hi_hz = %g", where, cd->band_lo_hz, cd->band_hi_hz);
  }
  HB_CALL(hb_cfg_double(c, s, "dt_safety", 0, cd->model.dt_safety, 0.01, 0.99, &cd->model.dt_safety,
                        err));
  return HB_OK;
}

/* [track]: the fields of DYN_TRACK_PARAMS (dynamics.h), named as the fields. */
static int read_track(hb_cfg *c, dyn_track_params *t, hb_error *err) {
  const char *s = "track";
#define READ_KEY(name, def, lo, hi, doc) HB_CALL(get_scaled(c, s, #name, lo, hi, 1, &t->name, err));
  DYN_TRACK_PARAMS(READ_KEY)
#undef READ_KEY
  return HB_OK;
}

static int read_bearing(hb_cfg *c, dyn_bearing_params *b, hb_error *err) {
  const char *s = "bearing";
  long rows = b->rows, z = b->rollers_per_row;
  HB_CALL(hb_cfg_int(c, s, "rows", 0, rows, 1, 2, &rows, err));
  HB_CALL(hb_cfg_int(c, s, "rollers_per_row", 0, z, 3, 200, &z, err));
  b->rows = (int)rows;
  b->rollers_per_row = (int)z;
  HB_CALL(get_scaled(c, s, "roller_diameter_mm", 1, 500, 1e-3, &b->roller_diameter_m, err));
  HB_CALL(get_scaled(c, s, "pitch_diameter_mm", 1, 5000, 1e-3, &b->pitch_diameter_m, err));
  HB_CALL(get_scaled(c, s, "roller_length_mm", 1, 500, 1e-3, &b->roller_length_m, err));
  HB_CALL(get_scaled(c, s, "alpha_inner_deg", 0, 45, DEG, &b->alpha_inner_rad, err));
  HB_CALL(get_scaled(c, s, "alpha_outer_deg", 0, 45, DEG, &b->alpha_outer_rad, err));
  b->alpha0_rad = b->alpha_outer_rad; /* as dyn_bearing_params_default */
  HB_CALL(get_scaled(c, s, "clearance_um", 0, 1000, 1e-6, &b->clearance_m, err));
  HB_CALL(get_scaled(c, s, "damping_n_s_m", 0, 1e8, 1, &b->damping_n_s_m, err));
  /* default: Palmgren from the (possibly changed) geometry */
  b->stiffness =
      dyn_bearing_palmgren_stiffness(b->roller_length_m, b->alpha_inner_rad, b->alpha_outer_rad);
  HB_CALL(get_scaled(c, s, "stiffness_n_m109", 1e6, 1e13, 1, &b->stiffness, err));
  return HB_OK;
}

/* [bearing] fault = none | outer | inner | roller with fault_length_mm, fault_depth_mm
 * (both > 0), fault_angle_deg, fault_row and fault_box (dynamics.h, dyn_bearing_fault);
 * sizes without a fault, or a fault without both sizes, are errors. */
static int read_fault(hb_cfg *c, dyn_model_params *p, hb_error *err) {
  const char *s = "bearing";
  static const char *const types[] = {"none", "outer", "inner", "roller"};
  dyn_bearing_fault *f = &p->fault;
  int t = (int)f->type;
  HB_CALL(get_choice(c, s, "fault", types[t], types, 4, &t, err));
  f->type = (dyn_fault_type)t;
  HB_CALL(get_scaled(c, s, "fault_length_mm", 0, 100, 1e-3, &f->length_m, err));
  HB_CALL(get_scaled(c, s, "fault_depth_mm", 0, 10, 1e-3, &f->depth_m, err));
  HB_CALL(get_scaled(c, s, "fault_angle_deg", -360, 360, DEG, &f->angle_rad, err));
  long row = f->row, box = p->fault_box;
  HB_CALL(hb_cfg_int(c, s, "fault_row", 0, row, 0, 1, &row, err));
  HB_CALL(hb_cfg_int(c, s, "fault_box", 0, box, 0, DYN_MODEL_NBOX - 1, &box, err));
  f->row = (int)row, p->fault_box = (int)box;
  char where[1200];
  int sized = f->length_m > 0 || f->depth_m > 0;
  if (f->type == DYN_FAULT_NONE && sized) {
    hb_cfg_origin(c, s, f->length_m > 0 ? "fault_length_mm" : "fault_depth_mm", where,
                  sizeof where);
    return hb_fail(err, HB_ERR_VALUE, "%s: a fault size is given but [bearing] fault = none",
                   where);
  }
  if (f->type != DYN_FAULT_NONE && !(f->length_m > 0 && f->depth_m > 0)) {
    hb_cfg_origin(c, s, "fault", where, sizeof where);
    return hb_fail(err, HB_ERR_VALUE, "%s: fault = %s needs [bearing] fault_length_mm and "
                   "fault_depth_mm (> 0)", where, types[t]);
  }
  if (dyn_bearing_fault_check(&p->bearing, f, err) < 0) { /* name the key of the field */
    static const char *const keys[][2] = {{"fault.row", "fault_row"},
                                          {"fault.length_m", "fault_length_mm"},
                                          {"fault.depth_m", "fault_depth_mm"},
                                          {"fault.angle_rad", "fault_angle_deg"}};
    const char *key = "fault";
    for (int i = 0; i < 4; i++)
      if (strstr(err->msg, keys[i][0]) && hb_cfg_get(c, s, keys[i][1])) key = keys[i][1];
    hb_cfg_origin(c, s, key, where, sizeof where);
    return hb_error_prefix(err, "%s", where);
  }
  return HB_OK;
}

static int read_irregularity(hb_cfg *c, dyn_model_params *p, hb_error *err) {
  const char *s = "irregularity";
  static const char *const names[] = {"china", "german_low", "german_high", "none"};
  int sp = 0;
  HB_CALL(get_choice(c, s, "spectrum", "none", names, 4, &sp, err));
  long seed = (long)p->irr.seed, lines = p->irr.n_lines;
  HB_CALL(hb_cfg_int(c, s, "seed", 0, seed, 0, 4294967295L, &seed, err));
  HB_CALL(hb_cfg_int(c, s, "n_lines", 0, lines, 2, 1000000, &lines, err));
  p->irr.seed = (unsigned long)seed;
  p->irr.n_lines = (int)lines;
  p->use_irregularity = sp != 3;
  p->irr.spectrum = sp == 3 ? DYN_IRR_CHINA_BALLASTLESS : (dyn_irr_spectrum)sp;
  double lo, hi;
  HB_CALL(dyn_irr_band_default(p->irr.spectrum, &lo, &hi, err));
  HB_CALL(hb_cfg_double(c, s, "lambda_min_m", 0, lo, 0.01, 1e4, &lo, err));
  HB_CALL(hb_cfg_double(c, s, "lambda_max_m", 0, hi, 0.01, 1e4, &hi, err));
  if (!(lo < hi)) {
    char where[1200];
    hb_cfg_origin(c, s, "lambda_min_m", where, sizeof where);
    return hb_fail(err, HB_ERR_VALUE, "%s: lambda_min_m = %g must be below lambda_max_m = %g",
                   where, lo, hi);
  }
  p->irr.lambda_min_m = lo;
  p->irr.lambda_max_m = hi;
  return HB_OK;
}

/* Flat keys of section s: type_key (none | new | ...), then PREFIX length_mm, depth_mm,
 * angle_deg, wear. A size without a type means seed003 when def_type_by_size. */
static int read_flat_keys(hb_cfg *c, const char *s, const char *type_key, const char *prefix,
                          int def_type_by_size, dyn_wheel_defects *w, hb_error *err) {
  static const char *const flats[] = {"none",    "new",      "transitional", "rounded",
                                       "seed003", "new_pivot"};
  char k_len[64], k_dep[64], k_ang[64], k_wear[64];
  snprintf(k_len, sizeof k_len, "%slength_mm", prefix);
  snprintf(k_dep, sizeof k_dep, "%sdepth_mm", prefix);
  snprintf(k_ang, sizeof k_ang, "%sangle_deg", prefix);
  snprintf(k_wear, sizeof k_wear, "%swear", prefix);
  HB_CALL(get_scaled(c, s, k_len, 0, 5000, 1e-3, &w->flat_length_m, err));
  HB_CALL(get_scaled(c, s, k_dep, 0, 100, 1e-3, &w->flat_depth_m, err));
  HB_CALL(get_scaled(c, s, k_ang, -360, 360, DEG, &w->flat_angle_rad, err));
  HB_CALL(get_scaled(c, s, k_wear, 0, 1, 1, &w->flat_wear, err));
  char where[1200];
  if (w->flat_length_m >= 2 * w->radius_m) { /* no chord of the tread is longer */
    hb_cfg_origin(c, s, k_len, where, sizeof where);
    return hb_fail(err, HB_ERR_VALUE, "%s = %g mm is not below the wheel's diameter %g mm "
                   "([vehicle] wheel_radius_m = %g)", where, w->flat_length_m * 1e3,
                   2e3 * w->radius_m, w->radius_m);
  }
  int sized = w->flat_length_m > 0 || w->flat_depth_m > 0, flat = 0;
  const char *def = def_type_by_size && sized && !hb_cfg_get(c, s, type_key) ? "seed003" : "none";
  HB_CALL(get_choice(c, s, type_key, def, flats, 6, &flat, err));
  w->flat = (dyn_flat_type)flat;
  if (w->flat == DYN_FLAT_NONE && sized) {
    hb_cfg_origin(c, s, hb_cfg_get(c, s, k_len) ? k_len : k_dep, where, sizeof where);
    return hb_fail(err, HB_ERR_VALUE, "%s: a flat size is given but [%s] %s = none", where, s,
                   type_key);
  }
  int both = w->flat_length_m > 0 && w->flat_depth_m > 0; /* a worn rounded flat */
  if (w->flat != DYN_FLAT_NONE && (!sized || (both && w->flat != DYN_FLAT_ROUNDED))) {
    hb_cfg_origin(c, s, type_key, where, sizeof where);
    return hb_fail(err, HB_ERR_VALUE,
                   "%s: give exactly one of [%s] %s and %s (> 0; both only for %s = rounded)",
                   where, s, k_len, k_dep, type_key);
  }
  double l1 = 0.5 * HB_PI * dyn_flat_new_length(w->radius_m, w->flat_depth_m); /* eq. (10) */
  if (both && w->flat_depth_m < w->radius_m && w->flat_length_m < l1 * (1 - 1e-9)) {
    hb_cfg_origin(c, s, k_len, where, sizeof where);
    return hb_fail(err, HB_ERR_VALUE,
                   "%s = %g mm is shorter than L1 = %.2f mm, the least length of a rounded flat "
                   "%g mm deep ([%s] %s; seed 004 eq. (10))",
                   where, w->flat_length_m * 1e3, l1 * 1e3, w->flat_depth_m * 1e3, s, k_dep);
  }
  return HB_OK;
}

static int read_wheel(hb_cfg *c, int k, dyn_wheel_defects *w, int *used, hb_error *err) {
  char s[32];
  snprintf(s, sizeof s, "wheel:%d", k);
  HB_CALL(read_flat_keys(c, s, "flat", "flat_", 0, w, err));
  long order = 0;
  dyn_polygon pg = {0, 0, 0};
  HB_CALL(hb_cfg_int(c, s, "polygon_order", 0, 0, 0, 1000, &order, err));
  HB_CALL(get_scaled(c, s, "polygon_amplitude_mm", 0, 10, 1e-3, &pg.amplitude_m, err));
  HB_CALL(get_scaled(c, s, "polygon_phase_deg", -360, 360, DEG, &pg.phase_rad, err));
  pg.order = (int)order;
  if (order > 0) w->polygons[w->num_polygons++] = pg;
  if (dyn_wheel_defects_check(w, err) < 0)
    return hb_error_prefix(err, "%s: [%s]", hb_cfg_name(c), s);
  *used |= w->flat != DYN_FLAT_NONE || w->num_polygons > 0;
  return HB_OK;
}

/* [flat] wheel = K (default 0, the wheel under axle box 0), type, length_mm | depth_mm,
 * angle_deg, wear: the shorthand for the observed wheel's flat (--set flat.length_mm=30;
 * a size without a type is a seed 003 flat, seed 003 eq. (2)). Overrides [wheel:K]. */
static int read_flat_section(hb_cfg *c, dyn_model_params *p, hb_error *err) {
  if (!hb_cfg_has_section(c, "flat")) return HB_OK;
  long k;
  HB_CALL(hb_cfg_int(c, "flat", "wheel", 0, 0, 0, DYN_MODEL_NWHEEL - 1, &k, err));
  dyn_wheel_defects *w = &p->wheel[k];
  HB_CALL(read_flat_keys(c, "flat", "type", "", 1, w, err));
  if (dyn_wheel_defects_check(w, err) < 0) return hb_error_prefix(err, "%s: [flat]", hb_cfg_name(c));
  p->use_defects |= w->flat != DYN_FLAT_NONE;
  return HB_OK;
}

/* Sections any command reads are allowed (one case file serves all: case.h); wheel:K
 * must name one of the model's wheels. */
static int check_dyn_sections(hb_cfg *c, int *has_thermal, hb_error *err) {
  *has_thermal = 0;
  for (int i = 0; i < hb_cfg_num_sections(c); i++) {
    const char *s = hb_cfg_section(c, i);
    int kind = case_section_kind(s);
    if (kind == CASE_SEC_UNKNOWN)
      return hb_fail(err, HB_ERR_VALUE,
                     "%s: unknown section [%s] (dynamics: case, run, vehicle, track, bearing, "
                     "irregularity, drive, flexible_wheelset, flat, wheel:0 .. wheel:7, wheel k = 2 j + side)",
                     hb_cfg_name(c), s);
    *has_thermal |= kind == CASE_SEC_THERMAL;
    if (!strncmp(s, "wheel:", 6)) {
      char *end;
      long k = strtol(s + 6, &end, 10);
      if (*end || end == s + 6 || k < 0 || k >= DYN_MODEL_NWHEEL)
        return hb_fail(err, HB_ERR_VALUE, "%s: unknown section [%s]: wheels are wheel:0 .. wheel:%d (k = 2 j + side)",
                       hb_cfg_name(c), s, DYN_MODEL_NWHEEL - 1);
    }
  }
  return HB_OK;
}

static int dyn_section(const char *s) { return case_section_kind(s) == CASE_SEC_DYNAMICS; }
static int dyn_or_case_section(const char *s) {
  return case_section_kind(s) & (CASE_SEC_DYNAMICS | CASE_SEC_COMMON);
}

static int load_all(hb_cfg *c, case_dyn *cd, hb_error *err) {
  int has_thermal;
  HB_CALL(check_dyn_sections(c, &has_thermal, err));
  const char *name, *out;
  HB_CALL(hb_cfg_string(c, "case", "name", 0, "dynamics", &name, err));
  char where[1200];
  hb_cfg_origin(c, "case", "name", where, sizeof where);
  HB_CALL(hb_check_name(name, where, err));
  snprintf(cd->name, sizeof cd->name, "%s", name);
  char def_out[256];
  snprintf(def_out, sizeof def_out, "results/%s", cd->name);
  HB_CALL(hb_cfg_string(c, "case", "output", 0, def_out, &out, err));
  snprintf(cd->output, sizeof cd->output, "%s", out);
  dyn_model_params *p = &cd->model;
  HB_CALL(read_run(c, cd, err));
  HB_CALL(read_vehicle(c, cd, err));
  HB_CALL(read_track(c, &p->track, err));
  HB_CALL(read_bearing(c, &p->bearing, err));
  HB_CALL(read_fault(c, p, err));
  HB_CALL(read_irregularity(c, p, err));
  p->use_defects = 0;
  for (int k = 0; k < DYN_MODEL_NWHEEL; k++) {
    p->wheel[k].radius_m = p->vehicle.wheel_radius_m;
    HB_CALL(read_wheel(c, k, &p->wheel[k], &p->use_defects, err));
  }
  HB_CALL(read_flat_section(c, p, err));
  /* [case] holds the thermal model's keys too when the file has one (case_load checks them) */
  return hb_cfg_check_unused_if(c, has_thermal ? dyn_section : dyn_or_case_section, err);
}

int case_dyn_load(const char *path, int nset, const char *const *sets, case_dyn *cd,
                  hb_error *err) {
  memset(cd, 0, sizeof *cd);
  dyn_model_params_default(&cd->model);
  hb_cfg *c = NULL;
  HB_CALL(hb_cfg_load(path, &c, err));
  int rc = HB_OK;
  for (int i = 0; i < nset && rc == HB_OK; i++) rc = hb_cfg_set(c, sets[i], err);
  if (rc == HB_OK) rc = load_all(c, cd, err);
  hb_cfg_destroy(&c);
  return rc;
}
