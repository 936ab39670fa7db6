/* run_case — one case file read three ways: the thermal model (case_load), the dynamics
 * parameters (case_dyn_load) and the [heat] / [transient] sections with the heat module's
 * parameter files (here). Each reader checks the keys of its own sections. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "run/run_impl.h"

static int heat_section(const char *s) { return case_section_kind(s) == CASE_SEC_HEAT; }

/* [heat] file = PATH relative to the case file; the named section of it read by fn. */
static int read_param_file(hb_cfg *c, const char *key, const char *def, char *path, size_t n,
                           hb_cfg **out, hb_error *err) {
  const char *rel;
  HB_CALL(hb_cfg_string(c, "heat", key, 0, def, &rel, err));
  HB_CALL(hb_path_join(hb_cfg_dir(c), rel, path, n, err));
  if (hb_cfg_load(path, out, err) < 0) {
    char where[1200];
    hb_cfg_origin(c, "heat", key, where, sizeof where);
    return hb_error_prefix(err, "%s", where);
  }
  return HB_OK;
}

/* The sections the heat module's parameter files hold (checked for unknown keys). */
static int param_section(const char *s) {
  static const char *const known[] = {"friction", "bearing_row", "films",     "wheelset",
                                      "contact",  "air",         "lubricant", "gearbox"};
  for (size_t i = 0; i < sizeof known / sizeof *known; i++)
    if (!strcmp(s, known[i])) return 1;
  return 0;
}

static int read_friction(hb_cfg *f, run_case *rc, hb_error *err) {
  HB_CALL(heat_friction_params_read(f, "friction", &rc->friction, err));
  return heat_row_geometry_read(f, "bearing_row", &rc->geometry, err);
}
static int read_films(hb_cfg *f, run_case *rc, hb_error *err) {
  HB_CALL(heat_film_params_read(f, "films", &rc->films, err));
  HB_CALL(heat_contact_params_read(f, "contact", &rc->contact, err));
  HB_CALL(heat_wheelset_read(f, "wheelset", &rc->wheelset, err));
  HB_CALL(heat_gearbox_read(f, "gearbox", &rc->gearbox, err));
  if (heat_gearbox_params_check(&rc->gearbox, &rc->wheelset, err) < 0)
    return hb_error_prefix(err, "%s [gearbox]", hb_cfg_name(f));
  return HB_OK;
}
static int read_air(hb_cfg *f, run_case *rc, hb_error *err) {
  return heat_air_read(f, "air", &rc->air, err);
}
static int read_lubricant(hb_cfg *f, run_case *rc, hb_error *err) {
  return heat_lubricant_read(f, "lubricant", &rc->lube, err);
}

/* [heat] key names a parameter file (def when absent): read it with fn, check its keys; then
 * the case's own sections of the same names (and --set friction.KEY=...) override it, as a
 * case's [vehicle] keys override its vehicle file. */
static int with_param_file(run_case *rc, hb_cfg *c, const char *key, const char *def,
                           int (*fn)(hb_cfg *, run_case *, hb_error *), hb_error *err) {
  char path[4200];
  hb_cfg *f = NULL;
  HB_CALL(read_param_file(c, key, def, path, sizeof path, &f, err));
  int r = hb_fnv1a_file(&rc->input_hash, path, err);
  if (r == HB_OK) r = fn(f, rc, err);
  if (r == HB_OK) r = hb_cfg_check_unused_if(f, param_section, err);
  hb_cfg_destroy(&f);
  HB_CALL(r);
  return fn(c, rc, err);
}

static int read_heat_files(run_case *rc, hb_cfg *c, hb_error *err) {
  heat_friction_params_default(&rc->friction);
  heat_row_geometry_default(&rc->geometry);
  heat_film_params_default(&rc->films);
  heat_wheelset_default(&rc->wheelset);
  heat_gearbox_params_default(&rc->gearbox);
  heat_contact_params_default(&rc->contact);
  rc->wheelset.wheel_radius_m = rc->dyn.model.vehicle.wheel_radius_m;
  heat_air_default(&rc->air);
  heat_lubricant_default(&rc->lube);
  HB_CALL(with_param_file(rc, c, "friction", "../loads/friction.ini", read_friction, err));
  HB_CALL(with_param_file(rc, c, "films", "../loads/films.ini", read_films, err));
  HB_CALL(with_param_file(rc, c, "air", "../materials/air.ini", read_air, err));
  return with_param_file(rc, c, "lubricant", "../materials/grease.ini", read_lubricant, err);
}

static int read_choice(hb_cfg *c, const char *key, const char *def, const char *const *names, int n,
                       int *out, hb_error *err) {
  const char *v;
  HB_CALL(hb_cfg_string(c, "heat", key, 0, def, &v, err));
  for (int i = 0; i < n; i++)
    if (!strcmp(v, names[i])) {
      *out = i;
      return HB_OK;
    }
  char where[1200], list[256] = "";
  for (int i = 0; i < n; i++)
    snprintf(list + strlen(list), sizeof list - strlen(list), "%s%s", i ? " | " : "", names[i]);
  hb_cfg_origin(c, "heat", key, where, sizeof where);
  return hb_fail(err, HB_ERR_VALUE, "%s: expected %s, got '%s'", where, list, v);
}

static int get_heat(hb_cfg *c, const char *key, double def, double lo, double hi, double *v,
                    hb_error *err) {
  return hb_cfg_double(c, "heat", key, 0, def, lo, hi, v, err);
}

static int read_heat_section(run_case *rc, hb_cfg *c, hb_error *err) {
  run_heat_opts *h = &rc->heat;
  static const char *const moments[] = {"instant", "mean", "rms", "peak"};
  static const char *const dists[] = {"azimuth", "uniform", "azimuth_all"};
  double amb_c;
  long box, gb, it;
  int mode, dist;
  HB_CALL(get_heat(c, "ambient_c", 20, -60, 60, &amb_c, err));
  h->ambient_k = amb_c + HB_KELVIN_OFFSET;
  HB_CALL(hb_cfg_int(c, "heat", "box", 0, 0, 0, DYN_MODEL_NBOX - 1, &box, err));
  h->box = (int)box;
  HB_CALL(hb_cfg_int(c, "heat", "gearbox", 0, 1, 0, 1, &gb, err));
  h->gearbox = gb != 0;
  HB_CALL(read_choice(c, "moment", "instant", moments, 4, &mode, err));
  HB_CALL(read_choice(c, "distribution", "azimuth", dists, 3, &dist, err));
  h->moment = (heat_avg_mode)mode;
  h->distribution = (run_distribution)dist;
  const char *cache;
  HB_CALL(hb_cfg_string(c, "heat", "cache_dir", 0, "results/cache", &cache, err));
  snprintf(h->cache_dir, sizeof h->cache_dir, "%s", strcmp(cache, "none") ? cache : "");
  HB_CALL(get_heat(c, "tol_k", 0.01, 1e-6, 10, &h->tol_k, err));
  HB_CALL(hb_cfg_int(c, "heat", "max_iter", 0, 30, 1, 1000, &it, err));
  h->max_iter = (int)it;
  HB_CALL(get_heat(c, "emissivity_exterior", 0.8, 0, 1, &h->emissivity_exterior, err));
  HB_CALL(get_heat(c, "h_axle_bore_w_m2k", 5, 0, 1e5, &h->h_axle_bore_w_m2k, err));
  HB_CALL(get_heat(c, "h_interior_w_m2k", 10, 0, 1e5, &h->h_interior_w_m2k, err));
  HB_CALL(get_heat(c, "emissivity_interior", 0.5, 0, 1, &h->emissivity_interior, err));
  HB_CALL(get_heat(c, "cavity_capacity_j_k", 1000, 0, 1e8, &h->cavity_capacity_j_k, err));
  HB_CALL(get_heat(c, "interior_capacity_j_k", 50, 0, 1e8, &h->interior_capacity_j_k, err));
  return read_heat_files(rc, c, err);
}

/* "0, 50, 100" -> increasing speeds (km/h in the file). */
static int read_speeds(hb_cfg *c, run_transient_cfg *t, hb_error *err) {
  const char *v;
  HB_CALL(hb_cfg_string(c, "transient", "speeds_kmh", 0, "0, 50, 100, 150, 200, 250, 300, 350", &v,
                        err));
  char where[1200];
  hb_cfg_origin(c, "transient", "speeds_kmh", where, sizeof where);
  t->n_speeds = 0;
  for (const char *p = v; *p;) {
    char *end;
    double kmh = strtod(p, &end);
    if (end == p || !(kmh >= 0 && kmh <= 600) || t->n_speeds == RUN_MAX_SPEEDS ||
        (t->n_speeds && kmh / 3.6 <= t->speeds_m_s[t->n_speeds - 1]))
      return hb_fail(err, HB_ERR_VALUE,
                     "%s: expected up to %d increasing speeds in [0, 600] km/h separated by "
                     "commas, got '%s'",
                     where, RUN_MAX_SPEEDS, v);
    t->speeds_m_s[t->n_speeds++] = kmh / 3.6;
    p = end;
    while (*p == ' ' || *p == ',') p++;
  }
  if (t->n_speeds < 2)
    return hb_fail(err, HB_ERR_VALUE, "%s: at least two speeds are needed", where);
  return HB_OK;
}

static int read_transient_section(run_case *rc, hb_cfg *c, hb_error *err) {
  run_transient_cfg *t = &rc->tr;
  HB_CALL(hb_cfg_double(c, "transient", "rtol", 0, 1e-4, 1e-10, 0.1, &t->rtol, err));
  HB_CALL(hb_cfg_double(c, "transient", "atol_k", 0, 1e-3, 1e-10, 10, &t->atol_k, err));
  HB_CALL(
      hb_cfg_double(c, "transient", "jacobian_dcj", 0, 0.25, 0.01, 0.95, &t->jacobian_dcj, err));
  HB_CALL(hb_cfg_double(c, "transient", "snapshot_every_s", 0, 3600, 0, 1e9, &t->snapshot_every_s,
                        err));
  HB_CALL(
      hb_cfg_double(c, "transient", "history_every_s", 0, 60, 1e-3, 1e9, &t->history_every_s, err));
  return read_speeds(c, t, err);
}

/* Does the override "section.key=value" change a result? [heat] cache_dir says only where
 * results are kept: the stored models' keys (input_hash) leave it out, so that the same case
 * finds its models from any cache directory. */
static int set_changes_results(const char *set) {
  char name[64];
  size_t k = 0;
  for (; *set && *set != '=' && k + 1 < sizeof name; set++)
    if (*set != ' ' && *set != '\t') name[k++] = *set; /* hb_cfg_set trims them */
  name[k] = 0;
  return strcmp(name, "heat.cache_dir") != 0;
}

/* What is read beside the thermal model (the dynamics, [heat], [transient] and the heat
 * module's parameter files): all run_case_reload may change. */
static int load_params(run_case *rc, const char *path, int nset, const char *const *sets,
                       hb_error *err) {
  hb_cfg *c = NULL;
  rc->input_hash = HB_FNV_OFFSET;
  int r = hb_fnv1a_file(&rc->input_hash, path, err);
  for (int i = 0; r == HB_OK && i < nset; i++)
    if (set_changes_results(sets[i]))
      rc->input_hash = hb_fnv1a(rc->input_hash, sets[i], strlen(sets[i]) + 1);
  if (r == HB_OK) r = case_dyn_load(path, nset, sets, &rc->dyn, err);
  if (r == HB_OK && rc->dyn.vehicle_path[0])
    r = hb_fnv1a_file(&rc->input_hash, rc->dyn.vehicle_path, err);
  if (r == HB_OK) r = hb_cfg_load(path, &c, err);
  for (int i = 0; r == HB_OK && i < nset; i++) r = hb_cfg_set(c, sets[i], err);
  if (r == HB_OK) r = read_heat_section(rc, c, err);
  if (r == HB_OK) r = read_transient_section(rc, c, err);
  if (r == HB_OK) r = hb_cfg_check_unused_if(c, heat_section, err);
  if (r == HB_OK) r = heat_walther_fit(rc->lube.nu40_m2_s, rc->lube.nu100_m2_s, &rc->walther, err);
  if (r == HB_OK) r = heat_contact_model_create(&rc->contact, &rc->contact_model, err);
  hb_cfg_destroy(&c);
  return r;
}

int run_case_load(const char *path, int nset, const char *const *sets, run_case **out,
                  hb_error *err) {
  *out = NULL;
  run_case *rc = hb_calloc(1, sizeof *rc, err);
  if (!rc) return HB_ERR_MEM;
  int r = case_load(path, nset, sets, &rc->thermal, err);
  if (r == HB_OK) r = load_params(rc, path, nset, sets, err);
  if (r == HB_OK) r = run_model_build(rc, err);
  /* the fill-reducing ordering beside the dynamics cache: a repeated case skips METIS */
  if (r == HB_OK)
    r = fem_set_ordering_cache(case_problem(rc->thermal), rc->heat.cache_dir, err);
  if (r < 0) {
    run_case_destroy(&rc);
    return r;
  }
  *out = rc;
  return HB_OK;
}

int run_case_prepare(run_case *rc, hb_error *err) {
  return fem_steady_prepare(case_problem(rc->thermal), case_steady_opts(rc->thermal), err);
}

int run_case_check_params(const char *path, int nset, const char *const *sets, hb_error *err) {
  run_case *t = hb_calloc(1, sizeof *t, err);
  if (!t) return HB_ERR_MEM;
  int r = load_params(t, path, nset, sets, err);
  dyn_model *m = NULL;
  if (r == HB_OK) r = dyn_model_create(&t->dyn.model, &m, err);
  dyn_model_destroy(&m);
  heat_contact_model_destroy(&t->contact_model);
  free(t);
  return r;
}

/* [heat] keys that run_model_build fixes into the FE problem (the lumped capacities, whether
 * the exterior radiates, the box whose loads apply) and the file-level keys of the thermal
 * model: a study must load the case anew when one of these changes. */
int run_case_key_fixes_model(const char *assignment) {
  static const char *const fixed[] = {"heat.box", "heat.cavity_capacity_j_k",
                                      "heat.interior_capacity_j_k", "heat.emissivity_exterior"};
  char section[128];
  size_t n = strcspn(assignment, ".=");
  if (assignment[n] != '.' || n >= sizeof section) return 1;
  memcpy(section, assignment, n);
  section[n] = 0;
  int kind = case_section_kind(section);
  if (kind == CASE_SEC_COMMON || kind == CASE_SEC_THERMAL) return 1;
  size_t k = strcspn(assignment, "=");
  for (size_t i = 0; i < sizeof fixed / sizeof *fixed; i++)
    if (strlen(fixed[i]) == k && !strncmp(assignment, fixed[i], k)) return 1;
  return 0;
}

int run_case_reload(run_case *rc, const char *path, int nset, const char *const *sets,
                    hb_error *err) {
  run_case *t = hb_calloc(1, sizeof *t, err);
  if (!t) return HB_ERR_MEM;
  int r = load_params(t, path, nset, sets, err);
  const run_heat_opts *a = &rc->heat, *b = &t->heat;
  if (r == HB_OK && (a->box != b->box || a->cavity_capacity_j_k != b->cavity_capacity_j_k ||
                     a->interior_capacity_j_k != b->interior_capacity_j_k ||
                     (a->emissivity_exterior > 0) != (b->emissivity_exterior > 0)))
    r = hb_fail(err, HB_ERR_VALUE,
                "%s: [heat] box, cavity_capacity_j_k, interior_capacity_j_k or whether "
                "emissivity_exterior is 0 changed: the case must be loaded anew",
                path);
  if (r < 0) {
    heat_contact_model_destroy(&t->contact_model);
    free(t);
    return r;
  }
  heat_contact_model_destroy(&rc->contact_model);
  rc->dyn = t->dyn, rc->heat = t->heat, rc->tr = t->tr;
  rc->friction = t->friction, rc->geometry = t->geometry, rc->films = t->films;
  rc->wheelset = t->wheelset, rc->contact = t->contact, rc->contact_model = t->contact_model;
  rc->air = t->air, rc->lube = t->lube, rc->walther = t->walther;
  rc->input_hash = t->input_hash;
  free(t);
  free(rc->loads);
  rc->loads = NULL;
  run_speed_table_free(&rc->table);
  free(rc->ctab_own);
  rc->ctab_own = NULL;
  rc->have_bins = 0;
  rc->band = RUN_BAND_NOMINAL;
  run_model_contact_geometry(rc);
  return HB_OK;
}

void run_case_destroy(run_case **rc) {
  if (!rc || !*rc) return;
  run_model_free(&(*rc)->model);
  run_speed_table_free(&(*rc)->table);
  free((*rc)->ctab_own);
  heat_contact_model_destroy(&(*rc)->contact_model);
  case_destroy(&(*rc)->thermal);
  free((*rc)->loads);
  free(*rc);
  *rc = NULL;
}

const char *run_case_output_dir(const run_case *rc) { return case_output_dir(rc->thermal); }
const case_def *run_case_thermal(const run_case *rc) { return rc->thermal; }
double run_case_speed_m_s(const run_case *rc) { return rc->dyn.speed_m_s; }
double run_case_ambient_k(const run_case *rc) { return rc->heat.ambient_k; }
double run_case_wheel_radius_m(const run_case *rc) { return rc->dyn.model.vehicle.wheel_radius_m; }
int run_case_box(const run_case *rc) { return rc->heat.box; }
const dyn_model_params *run_case_dyn_params(const run_case *rc) { return &rc->dyn.model; }
int run_case_gear_side(const run_case *rc) {
  return rc->dyn.model.use_drive ? rc->dyn.model.drive.gear_side : -1;
}
double run_case_axle_mass_kg(const run_case *rc) {
  const dyn_vehicle_params *v = &rc->dyn.model.vehicle;
  return (v->car_mass_kg + 2 * v->bogie_mass_kg + 4 * v->wheelset_mass_kg +
          8 * v->axle_box_mass_kg) /
         4;
}
hb_int run_num_dofs(const run_case *rc) { return fem_num_dofs(case_problem(rc->thermal)); }

int run_case_set_calibration(run_case *rc, double installation_factor, double friction_scale,
                             hb_error *err) {
  heat_film_params f = rc->films;
  heat_friction_params q = rc->friction;
  f.installation_factor = installation_factor;
  q.friction_scale = friction_scale;
  HB_CALL(heat_film_params_check(&f, err));
  HB_CALL(heat_friction_params_check(&q, err));
  rc->films = f, rc->friction = q;
  return HB_OK;
}

void run_case_get_calibration(const run_case *rc, double *installation_factor,
                              double *friction_scale) {
  *installation_factor = rc->films.installation_factor;
  *friction_scale = rc->friction.friction_scale;
}

double run_case_probe_temp(const run_case *rc, const char *name, const double *temp_k) {
  const mesh_probe *p = case_probes(rc->thermal);
  for (int i = 0; i < case_num_probes(rc->thermal); i++)
    if (!strcmp(p[i].name, name))
      return mesh_interp(case_mesh(rc->thermal), p[i].cell, p[i].xi, temp_k);
  return NAN;
}

int run_profile_check_speeds(const run_case *rc, const case_profile *prof, const char *prof_path,
                             hb_error *err) {
  const run_transient_cfg *t = &rc->tr;
  double top = t->n_speeds > 0 ? t->speeds_m_s[t->n_speeds - 1] : 0;
  for (int i = 0; i < case_profile_num_points(prof); i++) {
    double ts, v, a;
    case_profile_point(prof, i, &ts, &v, &a);
    if (v > top * (1 + 1e-12))
      return hb_fail(err, HB_ERR_VALUE, "%s: row %d (time_s = %g): speed_kmh = %g is above the "
                     "dynamics table's top speed %g km/h ([transient] speeds_kmh): add a "
                     "higher speed to speeds_kmh", prof_path, i + 1, ts, v * 3.6, top * 3.6);
  }
  return HB_OK;
}

int run_transient_check_plan(const run_case *rc, const case_profile *prof,
                             const char *prof_path, int force, hb_error *err) {
  HB_CALL(run_profile_check_speeds(rc, prof, prof_path, err));
  const mesh *m = case_mesh(rc->thermal);
  double dur = case_profile_duration_s(prof), every = rc->tr.snapshot_every_s;
  double n = every > 0 ? floor(dur / every) : 0;
  double bytes = n * 1.34 * (32.0 * (double)mesh_num_nodes(m) + 80.0 * (double)mesh_num_cells(m));
  if (force) return HB_OK;
  if (dur > RUN_TRANSIENT_MAX_S)
    return hb_fail(err, HB_ERR_VALUE, "%s: the profile lasts %.6g s, more than %.0f s (366 "
                   "days): shorten it or add --force", prof_path, dur,
                   RUN_TRANSIENT_MAX_S);
  if (bytes > RUN_TRANSIENT_MAX_SNAPSHOT_BYTES)
    return hb_fail(err, HB_ERR_VALUE, "case %s: [transient] snapshot_every_s = %g gives %.0f "
                   "snapshots of about %.3g MB, %.3g GB in all (more than %.0f GB): raise it, "
                   "set it to 0 (none) or add --force", case_name(rc->thermal), every, n,
                   bytes / n / 1e6, bytes / 1e9, RUN_TRANSIENT_MAX_SNAPSHOT_BYTES / 1e9);
  return HB_OK;
}
