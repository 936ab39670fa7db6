/* run_impl.h — internal to src/run.
 * Sources: docs/references.md. */
#ifndef HOTBOX_RUN_IMPL_H
#define HOTBOX_RUN_IMPL_H

#include "run/run.h"

/* Faces that receive friction power, per row (heat_row_power's fields). */
enum { SINK_ROLLER, SINK_RACE_IN, SINK_RACE_OUT, SINK_ROLLER_END, SINK_RIB, SINK_SEAL_LIP,
       SINK_SEAL_FACE, NSINK };

/* The rolling contacts whose conductance the contact model sets (field pairs). */
enum { CONTACT_INNER, CONTACT_OUTER, CONTACT_RIB, NCONTACT };

/* Film roles of the cavity surfaces (seed 003 eqs. (20), (23), (24)). */
enum { ROLE_INNER, ROLE_ROLLER, ROLE_CAGE, ROLE_OUTER, ROLE_SEAL, NROLE };

#define RUN_MAX_FILMS 32

typedef struct run_heat_opts {
  double ambient_k;
  int box;                     /* dynamics axle box whose loads the bearing carries */
  heat_avg_mode moment;
  run_distribution distribution;
  char cache_dir[4096];        /* "" : no cache */
  double tol_k;                /* steady: contact and cavity temperatures settle to this */
  int max_iter;
  double emissivity_exterior;  /* painted cast steel */
  double h_axle_bore_w_m2k;
  double h_interior_w_m2k;     /* box interior air beside the bearing */
  double emissivity_interior;  /* radiation across the box interior (to its mean radiant T) */
  double cavity_capacity_j_k, interior_capacity_j_k;
  int gearbox; /* 1 (default): a motor car's gearbox heats the axle; 0: loads only */
} run_heat_opts;

#define RUN_MAX_SPEEDS 32

typedef struct run_transient_cfg {
  double rtol, atol_k;
  double jacobian_dcj; /* fem_transient_opts.lsetup_dcj */
  double snapshot_every_s, history_every_s;
  int n_speeds;
  double speeds_m_s[RUN_MAX_SPEEDS]; /* increasing, the dynamics table */
} run_transient_cfg;

/* What the heat model needs of a row's dynamics at one speed: its load moments (for the SKF
 * moment), the time-averaged roller load per azimuth bin (power and conductance around the
 * circumference) and the mean power of the bearing damping (a source at its contacts). */
typedef struct run_row_state {
  heat_row_loads loads;
  heat_row_loads band[2][2]; /* the band's ends [low, high] x axial rule [induced, seed003] */
  double bins[HB_AZIMUTH_BINS];
  double damping_w;
} run_row_state;

/* The loads at the [transient] speeds_kmh (run_table.c): one dynamics run each (cached). */
typedef struct run_speed_entry {
  double speed_m_s;
  run_row_state rows[RUN_ROWS];
} run_speed_entry;
typedef struct run_speed_table {
  int n;
  run_speed_entry *e;
} run_speed_table;
int run_speed_table_build(run_case *rc, const run_opts *o, run_speed_table *t, hb_error *err);
/* Sets rc's row states (loads, bins, damping) at speed v, linear between table speeds. */
void run_speed_table_apply(run_case *rc, const run_speed_table *t, double v);
void run_speed_table_free(run_speed_table *t);

/* The coupled transient over prof from a cold start at its first ambient (run_transient's
 * model, no files): *fields gets the field (fem_num_dofs values) at every dt_s, *n_fields of
 * them (the caller frees). o's progress may interrupt it (HB_ERR_INTERRUPT). */
int run_transient_fields(run_case *rc, const run_opts *o, const case_profile *prof, double dt_s,
                         long *n_fields, double **fields, hb_error *err);

/* rc's speed table, built at the first call (freed with rc, dropped by a reload). */
int run_case_table(run_case *rc, const run_opts *o, const run_speed_table **t, hb_error *err);

/* A weighted nodal mean: T = sum w_i T[node_i], sum w = 1 (volume means of parts). */
typedef struct run_node_mean {
  hb_int n;
  hb_int *node;
  double *w;
} run_node_mean;

/* The temperatures the heat model reads of a field (K): each a linear functional of it
 * (surface and volume means, lumped nodes), so that a reduced model can give them. */
typedef struct run_model_temps {
  double contact_k[RUN_ROWS];      /* raceways + roller lateral faces (area mean) */
  double race_outer_k[RUN_ROWS];   /* raceway_outer_<row> (viscosity_at = outer_ring) */
  double bearing_mean_k[RUN_ROWS]; /* rings, rollers, cage (volume mean) */
  double inner_cavity_k[RUN_ROWS]; /* cavity_inner_ring_<row> */
  double outer_cavity_k;           /* cavity_outer_ring */
  double cavity_k, interior_k;     /* lumped nodes */
  double ext_k, axle_k, cut_k;     /* axlebox_exterior, axle_exposed, axle_cut */
  double int_surf_k[RUN_MAX_FILMS]; /* interior_* surfaces */
} run_model_temps;

/* A contact's conductance over azimuth by bin: RUN_GPAT shares of its total, one per azimuth
 * bin (heat_map_contact_bin_shares), or (1, 0, ...) for a contact uniform in azimuth. A
 * reduced model's contact terms are these bins, so it matches the full model's conductance
 * exactly (three load patterns missed the load zone's edges: results/validation/rom.md §2e). */
#define RUN_GPAT HB_AZIMUTH_BINS
/* Whether row r's contact c takes its conductance by azimuth from the loads. */
int run_contact_by_load(const run_case *rc, int c);

/* Every coefficient the run sets on the FE problem (run_model_apply). */
typedef struct run_coeffs {
  double flux_w[RUN_ROWS][NSINK];
  int flux_by_load[RUN_ROWS][NSINK];
  double weights[RUN_ROWS][HB_AZIMUTH_BINS];
  /* the outer raceway's weights = mix[0] uniform + mix[1] q^e / sum q^e + mix[2] q / sum q
   * (heat_azimuth_weights) */
  double az_mix[RUN_ROWS][3];
  double g_w_k[RUN_ROWS][NCONTACT];
  int g_by_load[RUN_ROWS][NCONTACT];
  double g_bins[RUN_ROWS][NCONTACT][HB_AZIMUTH_BINS];
  /* g_w_k's shares by bin (RUN_GPAT; >= 0, sum 1; (1, 0, ...) where the contact is uniform):
   * a reduced model's term per bin */
  double g_mix[RUN_ROWS][NCONTACT][RUN_GPAT];
  double h_role[NROLE];            /* cavity films by role */
  double h_cav[RUN_MAX_FILMS], h_int[RUN_MAX_FILMS];
  double h_ext, h_axle, h_cut, h_bore; /* W/m2K; radiation is separate */
  double cut_flux_w; /* a motor car's gearbox heat reaching the cut (heat_gearbox_eval), W */
} run_coeffs;

/* The FE loads the run owns, by fem load index (fem_num_loads order) or heat_map handle. */
typedef struct run_model {
  heat_map *map;
  int flux[RUN_ROWS][NSINK];   /* heat_map handles, -1 where the mesh lacks the surface */
  int ext_film, ext_rad, axle_film, cut_film, bore_film; /* fem load indices, -1: none */
  int cav_node, int_node;      /* lumped nodes */
  int n_cav;
  int cav_load[RUN_MAX_FILMS], cav_role[RUN_MAX_FILMS], cav_surface[RUN_MAX_FILMS];
  int n_int;
  int int_load[RUN_MAX_FILMS], int_surface[RUN_MAX_FILMS];
  int contact_surf[RUN_ROWS][3]; /* raceways and roller lateral face, for T_contact */
  int surf_inner[RUN_ROWS], surf_outer, surf_ext; /* surfaces for film temperatures */
  double box_radius_m, axle_radius_m; /* mean radii of the exterior and the exposed axle */
  double cut_area_m2;                 /* area of axle_cut */
  int surf_cut, axle_surf;
  int cut_flux; /* heat_map handle of the gearbox heat on axle_cut, -1 */
  run_node_mean bearing_mean[RUN_ROWS]; /* volume mean of each row's rings, rollers, cage */
  int contact[RUN_ROWS][NCONTACT];      /* heat_map contact handles of the field pairs, -1 */
  int contact_pair[RUN_ROWS][NCONTACT]; /* their fem pair indices, -1 */
  heat_row_contact_geometry_t contact_geo;
  run_coeffs coeffs; /* the last update's */
} run_model;

struct run_case {
  case_def *thermal;
  case_dyn dyn;
  run_heat_opts heat;
  run_transient_cfg tr;
  heat_friction_params friction;
  heat_row_geometry geometry;
  heat_film_params films;
  heat_wheelset wheelset;
  heat_gearbox_params gearbox;
  heat_contact_params contact;
  heat_contact_model *contact_model;
  heat_air air;
  heat_lubricant lube;
  heat_walther walther;
  run_model model;
  int model_built;
  int quasi_steady; /* 1 inside run_steady: quasi-steady sources (the gearbox) apply */
  dyn_load_summary *loads; /* at the case's speed, once run */
  run_row_state rows[RUN_ROWS]; /* what the next update uses */
  int have_bins;
  run_band band;                /* which friction the updates use */
  uint64_t input_hash; /* FNV-1a of the case file, the --set overrides, the vehicle and the
                        * heat parameter files (the reduced model's key, with the mesh) */
  run_speed_table table; /* the loads over speed, built at first use (run_case_table) */
  struct run_contact_table *ctab_own;   /* built at the first reduced-model run */
  const struct run_contact_table *ctab; /* non-NULL: contact conductances from this table
                                          * (the reduced model's fast path) */
};

/* Contact conductance totals (W/K) of each row's contacts on a grid of speed x contact
 * temperature, bilinear in between (run_rom.c). */
#define RUN_CT_NV 61
#define RUN_CT_NT 61
typedef struct run_contact_table {
  /* speeds 0, then vmin r^(i-1) up to vmax (r = (vmax / vmin)^(1 / (NV - 2))): a rolling
   * contact's conductance falls to the standing one logarithmically in the speed, from ~4 km/h
   * down to the floor of Jaeger's Peclet number at ~0.004 km/h (heat_contact.c) */
  double vmin_m_s, log_ratio, t0_k, dt_k;
  double g[RUN_CT_NV][RUN_CT_NT][RUN_ROWS][NCONTACT][RUN_GPAT]; /* W/K in each pattern */
} run_contact_table;

/* run_transient.c: the times after t to stop an integration at: every row k dt (and dur) and
 * every point of the profile, where speed or ambient changes slope; is_row[k] marks the rows.
 * The reduced model's series needs the points (sampled at the rows only, a stop between two
 * rows moved to the next: 1.3 K at the rollers); IDA steps over them well (0.03 K, up to 0.15 K
 * at a stop's sample) but restarts there exactly. results/validation/rom.md §2a. The caller
 * frees both. */
int run_profile_times(const case_profile *prof, double t, double dt, double dur, double **tout,
                      unsigned char **is_row, long *n, hb_error *err);

/* run_model.c */
int run_model_build(run_case *rc, hb_error *err);
void run_model_free(run_model *m);
/* The contact geometry of the rows from the case's bearing and [contact] parameters. */
void run_model_contact_geometry(run_case *rc);
/* Sets every load the run owns for speed, ambient and the temperature field temp_k (which
 * gives the contact, cavity and surface temperatures); fills res rows, films, power. */
int run_model_update(run_case *rc, double speed_m_s, double ambient_k, const double *temp_k,
                     run_steady_result *res, hb_error *err);
/* run_model_update = measure (the temperatures of a field), coeffs (every coefficient from
 * them: no FE call), apply (onto the FE problem). */
void run_model_measure(const run_case *rc, const double *temp_k, run_model_temps *mt);
int run_model_coeffs(run_case *rc, double speed_m_s, double ambient_k, const run_model_temps *mt,
                     run_steady_result *res, run_coeffs *co, hb_error *err);
int run_model_apply(run_case *rc, double ambient_k, const run_coeffs *co, hb_error *err);
double run_model_surface_mean(const run_case *rc, int surface, const double *temp_k);
void run_model_heat_paths(const run_case *rc, const double *temp_k, run_heat_paths *hp);
/* Area-weighted mean temperature of row r's contact faces (raceways, roller lateral). */
double run_model_contact_temp(const run_case *rc, int r, const double *temp_k);
/* run_steady.c: loads at a speed (dynamics run or cache) and the rows' states from them. */
int run_loads_at(run_case *rc, double speed_m_s, dyn_load_summary *out,
                 run_row_state rows[RUN_ROWS], const run_opts *o, dyn_cache_status *status,
                 hb_error *err);
/* The rows' states from a summary with the case's friction parameters (the axial factor and
 * the averaging mode enter the load moments). */
int run_rows_from_summary(const run_case *rc, const dyn_load_summary *s,
                          run_row_state rows[RUN_ROWS], hb_error *err);

#endif
