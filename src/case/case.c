/* case — case file -> mesh + fem problem + probes. */
#include "case/case.h"

#include <stdlib.h>
#include <string.h>

#define CASE_MAX_BONDED 64

typedef struct case_material {
  char name[64];
  double k_w_mk, rho_kg_m3, cp_j_kgk, emissivity;
  int k_table_n;
  double k_table_temp_k[64], k_table_w_mk[64];
} case_material;

struct case_def {
  hb_cfg *cfg;
  char name[128];
  char mesh_path[4096];
  char output[4096];
  char materials_dir[4096];
  mesh *mesh;
  fem_problem *problem;
  fem_steady_opts opts;
  double initial_temp_k;
  double import_s;
  int num_materials;
  case_material materials[64];
  int part_material[1024]; /* index into materials, per mesh part */
  mesh_probe *probes;
  int num_probes;
};

/* "a:b, c:d" -> pairs; or "all" / "none". */
static int parse_bonded(const char *v, mesh_import_opts *o, char names[][64], const char **ptr,
                        const char *where, hb_error *err) {
  if (!v || strcmp(v, "none") == 0) return HB_OK;
  if (strcmp(v, "all") == 0) {
    o->bond_all = 1;
    return HB_OK;
  }
  char buf[2048];
  snprintf(buf, sizeof buf, "%s", v);
  int n = 0;
  for (char *save = NULL, *tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
    char a[64], b[64], extra;
    if (n >= CASE_MAX_BONDED || sscanf(tok, " %63[^: ] : %63[^: ] %c", a, b, &extra) != 2)
      return hb_fail(err, HB_ERR_PARSE,
                     "%s: expected 'all', 'none' or 'partA:partB, partC:partD', got '%s'",
                     where, v);
    snprintf(names[2 * n], 64, "%s", a);
    snprintf(names[2 * n + 1], 64, "%s", b);
    ptr[2 * n] = names[2 * n];
    ptr[2 * n + 1] = names[2 * n + 1];
    n++;
  }
  o->num_bonded = n;
  o->bonded = ptr;
  return HB_OK;
}

static int read_case_section(case_def *cd, hb_error *err) {
  hb_cfg *c = cd->cfg;
  const char *name, *mesh_rel, *out, *mat_dir;
  HB_CALL(hb_cfg_string(c, "case", "name", 0, "case", &name, err));
  char where[1200];
  hb_cfg_origin(c, "case", "name", where, sizeof where);
  HB_CALL(hb_check_name(name, where, err));
  snprintf(cd->name, sizeof cd->name, "%s", name);
  HB_CALL(hb_cfg_string(c, "case", "mesh", 1, NULL, &mesh_rel, err));
  HB_CALL(hb_path_join(hb_cfg_dir(c), mesh_rel, cd->mesh_path, sizeof cd->mesh_path, err));
  char def_out[256];
  snprintf(def_out, sizeof def_out, "results/%s", cd->name);
  HB_CALL(hb_cfg_string(c, "case", "output", 0, def_out, &out, err));
  snprintf(cd->output, sizeof cd->output, "%s", out);
  HB_CALL(hb_cfg_string(c, "case", "materials_dir", 0, "../materials", &mat_dir, err));
  HB_CALL(hb_path_join(hb_cfg_dir(c), mat_dir, cd->materials_dir, sizeof cd->materials_dir, err));
  double t0_c;
  HB_CALL(hb_cfg_double(c, "case", "initial_temp_c", 0, 20.0, -273.0, 2000.0, &t0_c, err));
  cd->initial_temp_k = t0_c + HB_KELVIN_OFFSET;
  return HB_OK;
}

/* The index of value in names (NULL-ended), or an error naming the file, line and choices. */
static int cfg_choice(hb_cfg *c, const char *section, const char *key, const char *value,
                      const char *const *names, int *out, hb_error *err) {
  char choices[256] = "";
  for (int i = 0; names[i]; i++) {
    if (strcmp(value, names[i]) == 0) {
      *out = i;
      return HB_OK;
    }
    size_t l = strlen(choices);
    snprintf(choices + l, sizeof choices - l, "%s%s", i ? (names[i + 1] ? ", " : " or ") : "",
             names[i]);
  }
  char where[1200];
  hb_cfg_origin(c, section, key, where, sizeof where);
  return hb_fail(err, HB_ERR_VALUE, "%s: expected %s, got '%s'", where, choices, value);
}

static int read_solver_section(case_def *cd, hb_error *err) {
  hb_cfg *c = cd->cfg;
  const char *ord;
  long max_iter;
  HB_CALL(hb_cfg_double(c, "solver", "rtol", 0, 1e-10, 1e-16, 1e-2, &cd->opts.rtol, err));
  HB_CALL(hb_cfg_double(c, "solver", "utol_k", 0, 1e-8, 1e-14, 1.0, &cd->opts.utol_k, err));
  HB_CALL(hb_cfg_int(c, "solver", "max_iter", 0, 50, 1, 10000, &max_iter, err));
  cd->opts.max_iter = (int)max_iter;
  HB_CALL(hb_cfg_string(c, "solver", "ordering", 0, "default", &ord, err));
  static const char *const names[] = {"default", "amd", "metis", "nesdis", "cholmod", NULL};
  static const char *const methods[] = {"direct", "amg", "auto", NULL};
  HB_CALL(cfg_choice(c, "solver", "ordering", ord, names, &cd->opts.ordering, err));
  const char *method;
  HB_CALL(hb_cfg_string(c, "solver", "method", 0, "auto", &method, err));
  HB_CALL(hb_cfg_double(c, "solver", "amg_threshold", 0, 0.7, 0.01, 0.99,
                        &cd->opts.amg_threshold, err));
  const char *tie;
  static const char *const tie_modes[] = {"auto", "exact", "off", NULL};
  HB_CALL(hb_cfg_string(c, "solver", "amg_tie_block", 0, "auto", &tie, err));
  HB_CALL(cfg_choice(c, "solver", "amg_tie_block", tie, tie_modes, &cd->opts.amg_tie_block,
                     err));
  return cfg_choice(c, "solver", "method", method, methods, &cd->opts.method, err);
}

/* "20:46.6, 100:44" (temp_c:k) into a table in kelvin; strictly increasing temperatures. */
static int parse_k_table(const char *v, case_material *m, const char *where, hb_error *err) {
  char buf[2048];
  snprintf(buf, sizeof buf, "%s", v);
  int n = 0;
  for (char *save = NULL, *tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
    double t, k;
    char extra;
    if (n >= 64 || sscanf(tok, " %lf : %lf %c", &t, &k, &extra) != 2 || !(k > 0) ||
        (n && t + HB_KELVIN_OFFSET <= m->k_table_temp_k[n - 1]))
      return hb_fail(err, HB_ERR_PARSE,
                     "%s: expected 'temp_c:k_w_mk, ...' with rising temperatures and "
                     "k > 0 (at most 64 points), got '%s'",
                     where, v);
    m->k_table_temp_k[n] = t + HB_KELVIN_OFFSET;
    m->k_table_w_mk[n] = k;
    n++;
  }
  m->k_table_n = n;
  return HB_OK;
}

static int read_material_keys(hb_cfg *c, const char *sec, case_material *m, hb_error *err) {
  HB_CALL(hb_cfg_double(c, sec, "k_w_mk", 1, 0, 1e-6, 1e5, &m->k_w_mk, err));
  HB_CALL(hb_cfg_double(c, sec, "rho_kg_m3", 1, 0, 1e-3, 1e5, &m->rho_kg_m3, err));
  HB_CALL(hb_cfg_double(c, sec, "cp_j_kgk", 1, 0, 1e-3, 1e6, &m->cp_j_kgk, err));
  HB_CALL(hb_cfg_double(c, sec, "emissivity", 0, 0, 0, 1, &m->emissivity, err));
  const char *tab = hb_cfg_get(c, sec, "k_table");
  if (tab) {
    char where[1200];
    hb_cfg_origin(c, sec, "k_table", where, sizeof where);
    HB_CALL(parse_k_table(tab, m, where, err));
  }
  return HB_OK;
}

/* A material file may hold other modules' sections (grease.ini: [lubricant], read by heat). */
static int material_section(const char *section) { return strcmp(section, "material") == 0; }

/* Material by name: [material:NAME] in the case, else materials_dir/NAME.ini. */
static int find_material(case_def *cd, const char *name, int *idx, hb_error *err) {
  for (int i = 0; i < cd->num_materials; i++)
    if (strcmp(cd->materials[i].name, name) == 0) {
      *idx = i;
      return HB_OK;
    }
  if (cd->num_materials == 64) return hb_fail(err, HB_ERR_VALUE, "more than 64 materials");
  case_material *m = &cd->materials[cd->num_materials];
  memset(m, 0, sizeof *m);
  snprintf(m->name, sizeof m->name, "%s", name);
  char sec[128];
  snprintf(sec, sizeof sec, "material:%s", name);
  if (hb_cfg_has_section(cd->cfg, sec)) {
    HB_CALL(read_material_keys(cd->cfg, sec, m, err));
  } else {
    char file[4200], rel[200];
    snprintf(rel, sizeof rel, "%s.ini", name);
    HB_CALL(hb_path_join(cd->materials_dir, rel, file, sizeof file, err));
    hb_cfg *mc = NULL;
    int rc = hb_cfg_load(file, &mc, err);
    if (rc < 0)
      return hb_error_prefix(err, "material '%s' (no [material:%s] in the case either)", name, name);
    rc = read_material_keys(mc, "material", m, err);
    if (rc == HB_OK) rc = hb_cfg_check_unused_if(mc, material_section, err);
    hb_cfg_destroy(&mc);
    HB_CALL(rc);
  }
  *idx = cd->num_materials++;
  return HB_OK;
}

static int set_part(case_def *cd, int part, hb_error *err) {
  hb_cfg *c = cd->cfg;
  const char *pname = mesh_part_name(cd->mesh, part), *mat;
  char sec[128];
  snprintf(sec, sizeof sec, "part:%s", pname);
  if (!hb_cfg_has_section(c, sec) || !hb_cfg_get(c, sec, "material"))
    return hb_fail(err, HB_ERR_VALUE, "%s: part '%s' of %s has no material: add [%s] material = ...",
                   hb_cfg_name(c), pname, cd->mesh_path, sec);
  HB_CALL(hb_cfg_string(c, sec, "material", 1, NULL, &mat, err));
  int idx;
  if (find_material(cd, mat, &idx, err) < 0) {
    char where[1200];
    hb_cfg_origin(c, sec, "material", where, sizeof where);
    return hb_error_prefix(err, "%s", where);
  }
  cd->part_material[part] = idx;
  const case_material *m = &cd->materials[idx];
  fem_material fm = {m->k_w_mk, m->k_table_n, m->k_table_temp_k, m->k_table_w_mk, m->rho_kg_m3,
                     m->cp_j_kgk};
  HB_CALL(fem_set_material(cd->problem, part, &fm, err));
  double q;
  HB_CALL(hb_cfg_double(c, sec, "source_w_m3", 0, 0, -1e12, 1e12, &q, err));
  if (q != 0) HB_CALL(fem_add_source(cd->problem, part, q, NULL, NULL, err));
  return HB_OK;
}

static int has_prefix(const char *s, const char *prefix) {
  return strncmp(s, prefix, strlen(prefix)) == 0 && s[strlen(prefix)] != '\0';
}

int case_section_kind(const char *s) {
  static const char *const thermal[] = {"solver"}, *const dyn[] = {"run", "vehicle", "track",
                                                                    "bearing", "irregularity",
                                                                    "drive", "flexible_wheelset"};
  static const char *const thermal_pre[] = {"part:", "patch:", "pair:", "material:", "probe:"};
  static const char *const heat[] = {"heat",  "transient", "friction", "bearing_row", "films",
                                     "contact", "wheelset", "air",     "lubricant",
                                     "gearbox"};
  if (!strcmp(s, "case")) return CASE_SEC_COMMON;
  for (size_t i = 0; i < sizeof thermal / sizeof *thermal; i++)
    if (!strcmp(s, thermal[i])) return CASE_SEC_THERMAL;
  for (size_t i = 0; i < sizeof thermal_pre / sizeof *thermal_pre; i++)
    if (has_prefix(s, thermal_pre[i])) return CASE_SEC_THERMAL;
  for (size_t i = 0; i < sizeof dyn / sizeof *dyn; i++)
    if (!strcmp(s, dyn[i])) return CASE_SEC_DYNAMICS;
  if (has_prefix(s, "wheel:") || !strcmp(s, "flat")) return CASE_SEC_DYNAMICS;
  for (size_t i = 0; i < sizeof heat / sizeof *heat; i++)
    if (!strcmp(s, heat[i])) return CASE_SEC_HEAT;
  if (!strcmp(s, "train")) return CASE_SEC_FLEET;
  return CASE_SEC_UNKNOWN;
}

static int thermal_section(const char *s) {
  return case_section_kind(s) & (CASE_SEC_COMMON | CASE_SEC_THERMAL);
}

/* Every section must be one some command reads; "prefix:name" ones must name something
 * that exists. */
static int check_sections(case_def *cd, hb_error *err) {
  hb_cfg *c = cd->cfg;
  for (int i = 0; i < hb_cfg_num_sections(c); i++) {
    const char *s = hb_cfg_section(c, i);
    if (case_section_kind(s) == CASE_SEC_UNKNOWN)
      return hb_fail(err, HB_ERR_VALUE,
                     "%s: unknown section [%s] (expected case, solver, part:NAME, "
                     "patch:NAME, pair:NAME, material:NAME, probe:NAME, or the dynamics "
                     "and heat sections run, vehicle, track, bearing, irregularity, "
                     "wheel:N, heat, flat, transient, friction, bearing_row, films, contact, "
                     "wheelset, air, lubricant, and the fleet section train)",
                     hb_cfg_name(c), s);
    if (has_prefix(s, "part:") && mesh_find_part(cd->mesh, s + 5) < 0)
      return hb_fail(err, HB_ERR_VALUE, "%s: [%s]: the mesh %s has no part '%s'", hb_cfg_name(c),
                     s, cd->mesh_path, s + 5);
    if (has_prefix(s, "patch:") && mesh_find_surface(cd->mesh, s + 6) < 0)
      return hb_fail(err, HB_ERR_VALUE, "%s: [%s]: the mesh %s has no surface '%s'",
                     hb_cfg_name(c), s, cd->mesh_path, s + 6);
  }
  return HB_OK;
}

/* Emissivity of a surface from its cells' materials (all must agree). */
static int surface_emissivity(case_def *cd, int s, double *eps, hb_error *err) {
  hb_int n;
  const hb_int *cells;
  const int *faces;
  mesh_surface_faces(cd->mesh, s, &n, &cells, &faces);
  const int *part = mesh_cell_parts(cd->mesh);
  *eps = -1;
  for (hb_int i = 0; i < n; i++) {
    double e = cd->materials[cd->part_material[part[cells[i]]]].emissivity;
    if (*eps >= 0 && e != *eps)
      return hb_fail(err, HB_ERR_VALUE, "surface '%s' spans materials of different emissivity: "
                     "give [patch:%s] emissivity", mesh_surface_name(cd->mesh, s),
                     mesh_surface_name(cd->mesh, s));
    *eps = e;
  }
  if (*eps <= 0)
    return hb_fail(err, HB_ERR_VALUE, "surface '%s' radiates but its material has no emissivity: "
                   "give [patch:%s] emissivity", mesh_surface_name(cd->mesh, s),
                   mesh_surface_name(cd->mesh, s));
  return HB_OK;
}

/* Flux into the patch: flux_w_m2, or power_w spread uniformly (power / patch area). */
static int patch_flux(case_def *cd, const char *sec, int s, double *q, hb_error *err) {
  hb_cfg *c = cd->cfg;
  double power_w;
  HB_CALL(hb_cfg_double(c, sec, "flux_w_m2", 0, 0, -1e12, 1e12, q, err));
  if (!hb_cfg_get(c, sec, "power_w")) return HB_OK;
  char where[1200];
  hb_cfg_origin(c, sec, "power_w", where, sizeof where);
  if (hb_cfg_get(c, sec, "flux_w_m2"))
    return hb_fail(err, HB_ERR_VALUE, "%s: give flux_w_m2 or power_w, not both", where);
  HB_CALL(hb_cfg_double(c, sec, "power_w", 1, 0, -1e9, 1e9, &power_w, err));
  double area = mesh_surface_area(cd->mesh, s);
  if (!(area > 0))
    return hb_fail(err, HB_ERR_VALUE, "%s: surface '%s' has no area", where,
                   mesh_surface_name(cd->mesh, s));
  *q = power_w / area;
  return HB_OK;
}

static int set_patch(case_def *cd, int s, hb_error *err) {
  hb_cfg *c = cd->cfg;
  char sec[200];
  snprintf(sec, sizeof sec, "patch:%s", mesh_surface_name(cd->mesh, s));
  if (!hb_cfg_has_section(c, sec)) return HB_OK; /* adiabatic */
  double q, h, t_sink_c, eps, t_rad_c;
  HB_CALL(patch_flux(cd, sec, s, &q, err));
  if (q != 0) HB_CALL(fem_add_flux(cd->problem, s, q, NULL, NULL, err));
  HB_CALL(hb_cfg_double(c, sec, "h_w_m2k", 0, 0, 0, 1e9, &h, err));
  if (h > 0) {
    HB_CALL(hb_cfg_double(c, sec, "t_sink_c", 1, 0, -273, 5000, &t_sink_c, err));
    HB_CALL(fem_add_film(cd->problem, s, h, t_sink_c + HB_KELVIN_OFFSET, NULL, NULL, err));
  }
  if (hb_cfg_get(c, sec, "t_rad_c")) {
    HB_CALL(hb_cfg_double(c, sec, "t_rad_c", 1, 0, -273, 5000, &t_rad_c, err));
    if (hb_cfg_get(c, sec, "emissivity"))
      HB_CALL(hb_cfg_double(c, sec, "emissivity", 1, 0, 1e-6, 1, &eps, err));
    else
      HB_CALL(surface_emissivity(cd, s, &eps, err));
    HB_CALL(fem_add_radiation(cd->problem, s, eps, t_rad_c + HB_KELVIN_OFFSET, err));
  }
  return HB_OK;
}

/* ---- [pair:NAME]: a surface pair (fem_add_pair) ------------------------------------- */

static int pair_surface(case_def *cd, const char *sec, const char *key, int *s, hb_error *err) {
  const char *name;
  HB_CALL(hb_cfg_string(cd->cfg, sec, key, 1, NULL, &name, err));
  *s = mesh_find_surface(cd->mesh, name);
  if (*s >= 0) return HB_OK;
  char where[1200];
  hb_cfg_origin(cd->cfg, sec, key, where, sizeof where);
  return hb_fail(err, HB_ERR_VALUE, "%s: the mesh %s has no surface '%s'", where, cd->mesh_path,
                 name);
}

/* kind = gap | bonded | contact (a field pair: h set per overlap by the coupled run's
 * contact model, h_contact_w_m2k before it does). */
static int pair_kind(case_def *cd, const char *sec, fem_pair_opts *o, hb_error *err) {
  static const char *const kinds[] = {"gap", "bonded", "contact", NULL};
  const char *kind;
  int k = 0;
  HB_CALL(hb_cfg_string(cd->cfg, sec, "kind", 0, "gap", &kind, err));
  HB_CALL(cfg_choice(cd->cfg, sec, "kind", kind, kinds, &k, err));
  o->bonded = k == 1;
  o->field = k == 2;
  return HB_OK;
}

/* k of the gap medium: a material's k_w_mk (looked up like a part's), or k_medium_w_mk. */
static int pair_medium(case_def *cd, const char *sec, double *k, hb_error *err) {
  hb_cfg *c = cd->cfg;
  const char *med = hb_cfg_get(c, sec, "medium");
  char where[1200];
  hb_cfg_origin(c, sec, "medium", where, sizeof where);
  if (med && hb_cfg_get(c, sec, "k_medium_w_mk"))
    return hb_fail(err, HB_ERR_VALUE, "%s: give medium or k_medium_w_mk, not both", where);
  if (!med) return hb_cfg_double(c, sec, "k_medium_w_mk", 0, 0, 0, 1e5, k, err);
  int idx;
  if (find_material(cd, med, &idx, err) < 0) return hb_error_prefix(err, "%s", where);
  *k = cd->materials[idx].k_w_mk;
  return HB_OK;
}

static int pair_coupled(case_def *cd, const char *sec, hb_error *err) {
  fem_pair_stats st;
  fem_problem *p = cd->problem;
  HB_CALL(fem_get_pair_stats(p, fem_num_pairs(p) - 1, &st, err));
  if (st.points_coupled > 0) return HB_OK;
  return hb_fail(err, HB_ERR_VALUE,
                 "%s: [%s]: nothing coupled: no face of surface '%s' is within g_max_m = %g m "
                 "of a facing face of '%s' (check a, b and g_max_m)",
                 hb_cfg_name(cd->cfg), sec, mesh_surface_name(cd->mesh, st.surface_a),
                 st.g_max_m, mesh_surface_name(cd->mesh, st.surface_b));
}

/* Prefixes a fem_add_pair error with the file:line of the key it names (else of key a). */
static int pair_error(case_def *cd, const char *sec, hb_error *err) {
  static const char *const keys[] = {"g_max_m", "g_min_m", "k_medium_w_mk", "h_contact_w_m2k"};
  const char *key = "a";
  for (size_t i = 0; i < sizeof keys / sizeof *keys; i++) {
    const char *k = keys[i];
    if (i == 2 && hb_cfg_where(cd->cfg, sec, "medium")[0] != '?') k = "medium";
    if (strstr(err->msg, keys[i]) && hb_cfg_where(cd->cfg, sec, k)[0] != '?') {
      key = k;
      break;
    }
  }
  char where[1200];
  hb_cfg_origin(cd->cfg, sec, key, where, sizeof where);
  return hb_error_prefix(err, "%s", where);
}

static int add_pair_section(case_def *cd, const char *sec, hb_error *err) {
  hb_cfg *c = cd->cfg;
  fem_pair_opts o = {0};
  int sa, sb;
  HB_CALL(pair_surface(cd, sec, "a", &sa, err));
  HB_CALL(pair_surface(cd, sec, "b", &sb, err));
  HB_CALL(pair_kind(cd, sec, &o, err));
  HB_CALL(pair_medium(cd, sec, &o.k_medium_w_mk, err));
  HB_CALL(hb_cfg_double(c, sec, "h_contact_w_m2k", 0, 0, 0, 1e12, &o.h_contact_w_m2k, err));
  HB_CALL(hb_cfg_double(c, sec, "g_min_m", 0, 0, 0, 1, &o.g_min_m, err));
  HB_CALL(hb_cfg_double(c, sec, "g_max_m", 0, 0, 0, 1, &o.g_max_m, err));
  o.name = sec + 5;
  if (fem_add_pair(cd->problem, sa, sb, &o, err) < 0) return pair_error(cd, sec, err);
  return pair_coupled(cd, sec, err);
}

static int add_pairs(case_def *cd, hb_error *err) {
  for (int i = 0; i < hb_cfg_num_sections(cd->cfg); i++) {
    const char *s = hb_cfg_section(cd->cfg, i);
    if (strncmp(s, "pair:", 5) == 0) HB_CALL(add_pair_section(cd, s, err));
  }
  return HB_OK;
}

static int add_probe_sections(case_def *cd, hb_error *err) {
  hb_cfg *c = cd->cfg;
  for (int i = 0; i < hb_cfg_num_sections(c); i++) {
    const char *s = hb_cfg_section(c, i);
    if (strncmp(s, "probe:", 6) != 0) continue;
    mesh_probe *q = hb_realloc(cd->probes, (size_t)cd->num_probes + 1, sizeof *q, err);
    if (!q) return HB_ERR_MEM;
    cd->probes = q;
    mesh_probe *p = &cd->probes[cd->num_probes++];
    memset(p, 0, sizeof *p);
    if (strlen(s + 6) >= sizeof p->name)
      return hb_fail(err, HB_ERR_VALUE, "%s: [%s]: probe name longer than 63", hb_cfg_name(c), s);
    snprintf(p->name, sizeof p->name, "%s", s + 6);
    static const char *const keys[3] = {"x_m", "y_m", "z_m"};
    for (int d = 0; d < 3; d++) HB_CALL(hb_cfg_double(c, s, keys[d], 1, 0, -1e6, 1e6, &p->x[d], err));
    const char *part, *desc;
    HB_CALL(hb_cfg_string(c, s, "part", 0, "", &part, err));
    HB_CALL(hb_cfg_string(c, s, "description", 0, "", &desc, err));
    snprintf(p->part, sizeof p->part, "%s", part);
    snprintf(p->description, sizeof p->description, "%s", desc);
  }
  return HB_OK;
}

/* Appends n probes to the case's (the generator's come first when the mesh is generated). */
static int append_probes(case_def *cd, const mesh_probe *p, int n, hb_error *err) {
  if (n == 0) return HB_OK;
  mesh_probe *q = hb_realloc(cd->probes, (size_t)cd->num_probes + (size_t)n, sizeof *q, err);
  if (!q) return HB_ERR_MEM;
  memcpy(q + cd->num_probes, p, (size_t)n * sizeof *p);
  cd->probes = q;
  cd->num_probes += n;
  return HB_OK;
}

/* Where probe i came from: the generated mesh (i < n_gen), the probes file (i < n_file), or a
 * [probe:NAME] section. */
static void probe_source(const case_def *cd, int i, int n_gen, int n_file, const char *file,
                         char *buf, size_t n) {
  if (i < n_gen)
    snprintf(buf, n, "the generated mesh's observation nodes");
  else if (i < n_file)
    snprintf(buf, n, "probes = %s", file);
  else
    snprintf(buf, n, "[probe:%s]", cd->probes[i].name);
}

/* A name may be given once, over the generator's nodes, the probes file and the sections. */
static int check_probe_names(const case_def *cd, int n_gen, int n_file, const char *file,
                             hb_error *err) {
  for (int j = 1; j < cd->num_probes; j++)
    for (int i = 0; i < j; i++) {
      if (strcmp(cd->probes[i].name, cd->probes[j].name)) continue;
      char a[1200], b[1200];
      probe_source(cd, i, n_gen, n_file, file, a, sizeof a);
      probe_source(cd, j, n_gen, n_file, file, b, sizeof b);
      return hb_fail(err, HB_ERR_VALUE, "%s: probe '%s' given twice: in %s and in %s",
                     hb_cfg_name(cd->cfg), cd->probes[j].name, a, b);
    }
  return HB_OK;
}

static int read_probes(case_def *cd, hb_error *err) {
  const char *file = hb_cfg_get(cd->cfg, "case", "probes");
  int n_gen = cd->num_probes;
  if (file) {
    char path[4200];
    mesh_probe *p = NULL;
    int n = 0;
    HB_CALL(hb_path_join(hb_cfg_dir(cd->cfg), file, path, sizeof path, err));
    int rc = mesh_probes_read_csv(path, &p, &n, err);
    if (rc == HB_OK) rc = append_probes(cd, p, n, err);
    free(p);
    HB_CALL(rc);
  }
  int n_file = cd->num_probes;
  HB_CALL(add_probe_sections(cd, err));
  HB_CALL(check_probe_names(cd, n_gen, n_file, file, err));
  if (mesh_probes_locate(cd->mesh, cd->probes, cd->num_probes, err) < 0)
    return hb_error_prefix(err, "%s", hb_cfg_name(cd->cfg));
  return HB_OK;
}

static int has_suffix(const char *s, const char *suffix) {
  size_t n = strlen(s), k = strlen(suffix);
  return n >= k && strcmp(s + n - k, suffix) == 0;
}

/* mesh = FILE.ini: the ABB generator's parameters; [case] mesh_level picks the level. The
 * generator's observation nodes become the case's first probes. */
static int generate_mesh(case_def *cd, hb_error *err) {
  const char *level_name;
  int level;
  char where[1200];
  HB_CALL(hb_cfg_string(cd->cfg, "case", "mesh_level", 0, "medium", &level_name, err));
  hb_cfg_origin(cd->cfg, "case", "mesh_level", where, sizeof where);
  if (mesh_abb_level_parse(level_name, &level, err) < 0) return hb_error_prefix(err, "%s", where);
  if (hb_cfg_get(cd->cfg, "case", "bonded") || hb_cfg_get(cd->cfg, "case", "merge_rel")) {
    hb_cfg_origin(cd->cfg, "case", hb_cfg_get(cd->cfg, "case", "bonded") ? "bonded" : "merge_rel",
                  where, sizeof where);
    return hb_fail(err, HB_ERR_VALUE, "%s: applies to imported meshes only; a generated mesh "
                   "keeps its parts apart: couple them with [pair:NAME] sections", where);
  }
  mesh_abb_params ap;
  mesh_probe *probes = NULL;
  int n = 0;
  double t0 = hb_time_s();
  HB_CALL(mesh_abb_params_load(cd->mesh_path, 0, NULL, &ap, err));
  HB_CALL(mesh_abb_generate(&ap, level, &cd->mesh, &probes, &n, err));
  cd->import_s = hb_time_s() - t0;
  int rc = append_probes(cd, probes, n, err);
  free(probes);
  return rc;
}

static int import_mesh(case_def *cd, hb_error *err) {
  if (has_suffix(cd->mesh_path, ".ini")) return generate_mesh(cd, err);
  mesh_import_opts o = {0};
  char names[2 * CASE_MAX_BONDED][64];
  const char *ptr[2 * CASE_MAX_BONDED];
  char where[1200];
  hb_cfg_origin(cd->cfg, "case", "bonded", where, sizeof where);
  HB_CALL(parse_bonded(hb_cfg_get(cd->cfg, "case", "bonded"), &o, names, ptr, where, err));
  HB_CALL(hb_cfg_double(cd->cfg, "case", "merge_rel", 0, 0, 0, 1e-2, &o.merge_rel, err));
  double t0 = hb_time_s();
  HB_CALL(mesh_import(cd->mesh_path, &o, &cd->mesh, err));
  cd->import_s = hb_time_s() - t0;
  if (mesh_num_parts(cd->mesh) > 1024)
    return hb_fail(err, HB_ERR_VALUE, "%s: more than 1024 parts", cd->mesh_path);
  for (int i = 0; i < o.num_bonded * 2; i++)
    if (mesh_find_part(cd->mesh, ptr[i]) < 0)
      return hb_fail(err, HB_ERR_VALUE, "%s: bonded names part '%s', which %s does not have", where,
                     ptr[i], cd->mesh_path);
  return HB_OK;
}

static int build(case_def *cd, int nset, const char *const *sets, hb_error *err) {
  for (int i = 0; i < nset; i++) HB_CALL(hb_cfg_set(cd->cfg, sets[i], err));
  HB_CALL(read_case_section(cd, err));
  HB_CALL(read_solver_section(cd, err));
  HB_CALL(import_mesh(cd, err));
  HB_CALL(check_sections(cd, err));
  HB_CALL(fem_problem_create(cd->mesh, &cd->problem, err));
  for (int p = 0; p < mesh_num_parts(cd->mesh); p++) HB_CALL(set_part(cd, p, err));
  for (int s = 0; s < mesh_num_surfaces(cd->mesh); s++) HB_CALL(set_patch(cd, s, err));
  HB_CALL(add_pairs(cd, err));
  HB_CALL(read_probes(cd, err));
  return hb_cfg_check_unused_if(cd->cfg, thermal_section, err);
}

int case_load(const char *path, int nset, const char *const *sets, case_def **out,
              hb_error *err) {
  *out = NULL;
  case_def *cd = hb_calloc(1, sizeof *cd, err);
  if (!cd) return HB_ERR_MEM;
  int rc = hb_cfg_load(path, &cd->cfg, err);
  if (rc == HB_OK) rc = build(cd, nset, sets, err);
  if (rc < 0) {
    case_destroy(&cd);
    return rc;
  }
  *out = cd;
  return HB_OK;
}

void case_destroy(case_def **cd) {
  if (!cd || !*cd) return;
  fem_problem_destroy(&(*cd)->problem);
  mesh_destroy(&(*cd)->mesh);
  hb_cfg_destroy(&(*cd)->cfg);
  free((*cd)->probes);
  free(*cd);
  *cd = NULL;
}

const char *case_name(const case_def *cd) { return cd->name; }
const char *case_output_dir(const case_def *cd) { return cd->output; }
const char *case_mesh_path(const case_def *cd) { return cd->mesh_path; }
const mesh *case_mesh(const case_def *cd) { return cd->mesh; }
fem_problem *case_problem(case_def *cd) { return cd->problem; }
const fem_steady_opts *case_steady_opts(const case_def *cd) { return &cd->opts; }
double case_initial_temp_k(const case_def *cd) { return cd->initial_temp_k; }
int case_num_probes(const case_def *cd) { return cd->num_probes; }
const mesh_probe *case_probes(const case_def *cd) { return cd->probes; }
double case_import_s(const case_def *cd) { return cd->import_s; }
