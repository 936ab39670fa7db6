/* run — the coupled runs hotbox exists for: bearing loads from the dynamics module at a
 * speed and defect state (cached), the heat module's SKF friction power mapped onto the
 * bearing's faces and its film coefficients, and the FE temperature field of the bearing
 * and axle box, iterated to consistency (steady: viscosity at the contact temperature,
 * films at the surface temperatures) or integrated over an operating profile (transient,
 * IDA + CHOLMOD, loads interpolated in a per-speed table of dynamics runs). One case file
 * (cases/default.ini) holds every section: [case], [part:*], [pair:*], [probe:*], [solver]
 * (thermal), [run], [vehicle], [track], [bearing], [irregularity], [wheel:*], [flat]
 * (dynamics), [heat] and [transient] (this module; README.md lists the keys). SI inside;
 * temperatures in K.
 * Sources: docs/references.md. */
#ifndef HOTBOX_RUN_H
#define HOTBOX_RUN_H

#include <signal.h>
#include <stdio.h>

#include "case/case.h"
#include "dynamics/dynamics.h"
#include "fem/fem.h"
#include "heat/heat.h"

#define RUN_ROWS 2 /* row 0: inside (mesh suffix _i), row 1: outside (_o) */

typedef enum run_distribution {
  RUN_DIST_AZIMUTH = 0,    /* stationary outer raceway by the roller load per azimuth bin;
                            * rotating faces (rollers, inner ring, rib) uniform (default) */
  RUN_DIST_UNIFORM = 1,    /* every face uniform (seed 003's "evenly distributed") */
  RUN_DIST_AZIMUTH_ALL = 2 /* every contact face by load (as if the rings stood still) */
} run_distribution;

typedef struct run_case run_case;

/* The friction band (README "Uncertainty band"): LOW / HIGH take, at every update of the
 * coupled model, the smallest / largest SKF moment over the documented alternatives
 * (axial_rule induced or seed003; viscosity_at outer_ring, bearing_mean or contact) with the
 * catalogue's lowest / highest tapered-roller constants (friction.ini band_*); NOMINAL the
 * case's own choices. */
typedef enum run_band { RUN_BAND_NOMINAL = 0, RUN_BAND_LOW = 1, RUN_BAND_HIGH = 2 } run_band;

/* Loads the case (thermal model, dynamics parameters, heat parameters) with nset
 * "section.key=value" overrides. Every section and key is checked. */
int run_case_load(const char *path, int nset, const char *const *sets, run_case **rc,
                  hb_error *err);
void run_case_destroy(run_case **rc);
/* Reads the case's parameters anew with nset overrides, keeping its mesh, FE problem (with
 * its pattern, symbolic analysis and factor) and loads: the dynamics sections, [heat],
 * [transient] and the heat module's parameter files may change; what the FE problem fixed
 * at load time (run_case_key_fixes_model) may not (an error). A study's cases share one
 * loaded case this way. */
int run_case_reload(run_case *rc, const char *path, int nset, const char *const *sets,
                    hb_error *err);
/* The FE problem's pattern and symbolic analysis now, ahead of the first run. */
int run_case_prepare(run_case *rc, hb_error *err);
/* Checks what run_case_reload would read (every key of the dynamics, [heat], [transient]
 * and parameter-file sections, their ranges, the dynamics model's rules) without building
 * the mesh. */
int run_case_check_params(const char *path, int nset, const char *const *sets, hb_error *err);
/* 1 when the "section.key=value" assignment changes what run_case_load builds once (the
 * mesh, the thermal sections, [case], the lumped capacities, ...): a case with a different
 * value needs its own run_case_load. */
int run_case_key_fixes_model(const char *assignment);
const char *run_case_output_dir(const run_case *rc);
const case_def *run_case_thermal(const run_case *rc);
double run_case_speed_m_s(const run_case *rc);
double run_case_ambient_k(const run_case *rc);
/* The two parameters a calibration may fit (README "Calibration"): the installation factor
 * of the outside air films ([films] installation_factor, in [0.5, 2.5]) and the scale of
 * the SKF moment ([friction] friction_scale, in [0.5, 2]); out of range is an error. */
int run_case_set_calibration(run_case *rc, double installation_factor, double friction_scale,
                             hb_error *err);
/* The mass an axle carries and is: (car body + 2 bogies + 4 wheelsets + 8 boxes) / 4, kg. */
double run_case_axle_mass_kg(const run_case *rc);
double run_case_wheel_radius_m(const run_case *rc); /* [vehicle] wheel_radius_m */
/* The axle box whose loads the case's bearing carries ([heat] box: 2 wheelset + side, side 0
 * left) and the side of its wheelset's gearbox: 0 left, 1 right, -1 without a traction drive
 * ([drive] enabled = 0, a trailer). */
int run_case_box(const run_case *rc);
int run_case_gear_side(const run_case *rc);
/* The case's dynamics parameters (vehicle, drive, ...), valid while rc lives. */
const dyn_model_params *run_case_dyn_params(const run_case *rc);
void run_case_get_calibration(const run_case *rc, double *installation_factor,
                              double *friction_scale);
/* Temperature (K) of the named observation node of the case in a field, NaN if absent. */
double run_case_probe_temp(const run_case *rc, const char *name, const double *temp_k);

/* Progress callback (fraction of the current stage in [0, 1], a stage label); non-zero
 * stops the run (HB_ERR_INTERRUPT). */
typedef int (*run_progress_fn)(const char *stage, double fraction, void *user);

typedef struct run_row_result {
  heat_moment_terms moment; /* at convergence */
  heat_row_power power;     /* split onto faces */
  double contact_temp_k;    /* mean over the row's raceways and rollers */
  double viscosity_temp_k;  /* where the SKF viscosity is taken ([friction] viscosity_at) */
  double viscosity_m2_s;    /* base oil at viscosity_temp_k */
  double fr_mean_n, fa_mean_n, fr_rms_n;
  double weights[HB_AZIMUTH_BINS]; /* outer-raceway azimuth weights used */
  /* contact conductance of the row's roller set (W/K, the time average of its rollers: Z x
   * the mean over the azimuth bins), 0 where the case has no contact pair; the film and the
   * conductance of the most loaded roller's cone contact */
  double g_contact_w_k[3]; /* cone, cup, rib */
  double film_peak_m, g_peak_w_k;
} run_row_result;

typedef struct run_films {
  double exterior_h_w_m2k, axle_exposed_h_w_m2k, inner_ring_h_w_m2k, roller_h_w_m2k,
      outer_ring_h_w_m2k, cage_h_w_m2k, seal_h_w_m2k;
  double axle_cut_h_w_m2k;             /* the continuation's conductance over the cut's area */
  heat_axle_continuation continuation; /* wheel web and axle body beyond the cut */
} run_films;

/* Where the friction heat goes at a field (W): out of the model to the air (the box's film
 * and radiation, the exposed axle, the cut into the wheelset, the bore), and two internal
 * paths, the cavity's film into the outer ring and each contact pair from the rollers to the
 * rings (cone, cup, rib per row). */
typedef struct run_heat_paths {
  double exterior_film_w, exterior_radiation_w, axle_exposed_w, axle_cut_w, axle_bore_w;
  double total_out_w;
  double cavity_to_outer_ring_w;
  double rollers_to_rings_w[RUN_ROWS][3];
} run_heat_paths;

typedef struct run_steady_result {
  double speed_m_s, ambient_k;
  run_row_result row[RUN_ROWS];
  run_films films;
  double power_w;       /* total friction power of the bearing */
  double cavity_temp_k; /* lumped grease/air node */
  int iterations, converged;
  double change_k; /* last max change of the contact / cavity temperatures */
  dyn_cache_status cache;
  double t_dynamics_s, t_solve_s, t_total_s;
  fem_stats fem;               /* last FE solve, energy balance at the solution */
  run_heat_paths paths;        /* at the solution */
  int gearbox_on;              /* a motor car with [heat] gearbox = 1 */
  int gear_side;               /* 1: this box is on the gear side (bearing 1) */
  heat_gearbox_result gearbox; /* its gearbox; coeffs' cut_flux_w is q_near or q_far */
} run_steady_result;

typedef struct run_opts {
  run_progress_fn progress;
  void *user;
  FILE *log;        /* iterations; NULL: quiet */
  int warm_start;   /* run_steady: start from temp_k as given (else the case's initial T) */
  int fresh_factor; /* run_steady: factor anew at the first solve instead of letting the
                     * problem's last factor precondition it (the result then does not depend
                     * on what the problem solved before: a study's cases are reproducible) */
  int exact_inner;  /* run_steady: every coupling iteration factors anew and solves to the
                     * [solver] tolerances (the reference for the default, which reuses the
                     * factor and stops the early iterations' FE solves sooner) */
} run_opts;

/* Steady run at the case's speed and ambient: temp_k (fem_num_dofs of the case's problem)
 * receives the field. */
int run_steady(run_case *rc, const run_opts *o, double *temp_k, run_steady_result *res,
               hb_error *err);
hb_int run_num_dofs(const run_case *rc);

/* The band: nominal (from the case's initial T), then low and high from the nominal field
 * (warm starts: fewer coupling iterations); temp_k[b] (run_num_dofs each) and res[b] in
 * run_band order. Afterwards the model's loads are the nominal ones again (for outputs). */
typedef struct run_band_result {
  double *temp_k[3];
  run_steady_result res[3];
} run_band_result;
int run_steady_band(run_case *rc, const run_opts *o, run_band_result *b, hb_error *err);

/* Writes nodes.csv, field.vtu, summary.json, plots/components.png and plots/section.png
 * into dir (created). With band (may be NULL): nodes.csv has temp_low_c, temp_c,
 * temp_high_c and summary.json a "band" object; temp_k and res are the nominal ones. */
int run_write_steady(run_case *rc, const char *dir, const double *temp_k,
                     const run_steady_result *res, const run_band_result *band, hb_error *err);

/* Transient over an operating profile (case.h: case_profile) from a cold start at the
 * profile's first ambient: writes dir/history.csv (time_s, speed_kmh, ambient_c, every
 * observation node in °C, cavity_c, power_w; a row every [transient] history_every_s),
 * dir/field_<t>s.vtu snapshots and dir/checkpoint.bin every snapshot_every_s,
 * dir/summary.json (IDA steps, factorisations, solves, energy balance, timings) and
 * dir/plots/history.png. Rows are appended to dir/history.csv.part (fsync'ed before each
 * checkpoint; renamed at the end); the checkpoint (atomic) holds the hashes of the case
 * configuration, the profile and the mesh, and the integrator restarts from it at every
 * snapshot. A fresh run removes dir/checkpoint.bin first. resume: continue from
 * dir/checkpoint.bin (refused, naming why, when its hashes differ from this run's, or it is
 * truncated or out of range) with its rows of dir/history.csv.part, else dir/history.csv;
 * later rows are dropped, fewer rows is an error. An interrupt (progress returning non-zero)
 * still writes the checkpoint, history.csv up to the last row, summary.json ("interrupted":
 * true) and the plot, and returns HB_ERR_INTERRUPT. The caller holds dir's lock
 * (hb_lock_dir). */
typedef struct run_transient_opts {
  const run_opts *run;
  const char *dir;
  int resume;
} run_transient_opts;
int run_transient(run_case *rc, const case_profile *prof, const run_transient_opts *o,
                  fem_transient_stats *st, hb_error *err);

/* What a transient over prof would take, checked before it starts: the profile at most
 * RUN_TRANSIENT_MAX_S long and the VTU snapshots (every snapshot_every_s, about 1.34 (32
 * bytes per node + 80 per cell), base64 of Float64) at most RUN_TRANSIENT_MAX_SNAPSHOT_BYTES;
 * force lifts both. HB_ERR_VALUE with the estimate otherwise (prof_path names the profile). */
#define RUN_TRANSIENT_MAX_S (366.0 * 86400)          /* a year of service */
#define RUN_TRANSIENT_MAX_SNAPSHOT_BYTES 20e9        /* 20 GB of snapshots */
int run_transient_check_plan(const run_case *rc, const case_profile *prof,
                             const char *prof_path, int force, hb_error *err);
/* HB_ERR_VALUE naming the first row of prof (1-based data row, its time) faster than the
 * top speed of the dynamics table ([transient] speeds_kmh): the loads are not extrapolated. */
int run_profile_check_speeds(const run_case *rc, const case_profile *prof, const char *prof_path,
                             hb_error *err);

/* ---- frozen problem (run_freeze.c) -----------------------------------------------------
 * A new FE problem on the case's mesh with its materials and every load of the coupled
 * model at its current coefficients (those the last run_model update set, e.g. at the
 * convergence of run_steady): fluxes keep the heat map's spatial functions (borrowed:
 * valid while rc lives and until its loads are next updated), films to a lumped node
 * become films to a fixed sink at that node's temperature in temp_k (run_num_dofs
 * entries), node powers are dropped (the node's temperature is fixed), and the case's
 * surface pairs are copied (contact pairs with their current h); with bond_gaps, gap and contact
 * pairs become bonded pairs over the same
 * reach g_max with the bonded default h_contact (so that fem_write_ccx_opts can write
 * them as *TIE). No lumped nodes: fem_num_dofs of *out is the mesh's node count, and its
 * steady solution with bond_gaps = 0 is the coupled field at a converged temp_k. The
 * caller destroys *out (before rc). */
int run_freeze_problem(run_case *rc, const double *temp_k, int bond_gaps, fem_problem **out,
                       hb_error *err);

/* ---- reduced-order model of the case (run_rom.c) ---------------------------------------
 * The case's coupled transient as fem_rom (fem.h) over the FE matrices of the case at its
 * reference steady field (the case's speed and ambient). Terms (coefficients): the exterior
 * film plus radiation (one film radiating the total of 12 zones of the exterior, each at its
 * mean), the exposed axle, the cut, the bore, the cavity films by role, the interior films by
 * surface, each contact pair per W/K in three azimuth patterns of the roller loads
 * (run_contact_patterns). Inputs: the friction power by row and face (the outer raceway in
 * three azimuth patterns), the four films' sinks, and RUN_ROM_NEXTRA extra heat inputs.
 * Outputs: the case's observation nodes, the temperatures the heat model reads
 * (run_model_temps) and the radiation zones' means. At every right-hand side the
 * coefficients come from run_model_coeffs at that time's speed and ambient and the model's
 * own outputs. Stored as <[heat] cache_dir>/rom_<key>.bin, key = FNV-1a of the case file, the
 * overrides, the vehicle and heat parameter files, the mesh and the options. */
enum {
  RUN_ROM_EXTRA_EXTERIOR = 0, /* W spread uniformly on axlebox_exterior */
  RUN_ROM_EXTRA_UPPER = 1,    /* W on its upper half (z > 0: sunshine) */
  RUN_ROM_EXTRA_AXLE = 2,     /* W into the axle at the wheel side (axle_cut) */
  RUN_ROM_NEXTRA = 3
};

typedef struct run_rom_opts {
  double tol_k; /* error estimate target (K per typical input); default 0.01 */
  int moments;  /* shifts per training point (fem_rom_spec); default 4 */
  int rebuild;  /* ignore a stored model */
} run_rom_opts;

typedef struct run_rom run_rom;
int run_rom_get(run_case *rc, const run_opts *o, const run_rom_opts *ro, run_rom **rom,
                hb_error *err);
void run_rom_destroy(run_rom **rom);
const fem_rom *run_rom_model(const run_rom *rom);
/* A model of the same case's inputs and outputs on another basis (fem_rom_project of
 * parent's model): *model is taken over (NULL after), path the file it is stored in ("" when
 * not), from_cache whether it was read from there. */
int run_rom_derived(const run_rom *parent, fem_rom **model, const char *path, int from_cache,
                    run_rom **out, hb_error *err);
/* The key of rc's models (the case, its overrides and parameter files, the mesh): for files
 * derived from its ROM. */
uint64_t run_rom_case_key(const run_case *rc);
int run_rom_from_cache(const run_rom *rom);
double run_rom_time_s(const run_rom *rom); /* build or load */
const char *run_rom_path(const run_rom *rom);
int run_rom_num_probes(const run_rom *rom); /* = case_num_probes, in its order */
/* The smallest leading sub-basis whose error estimate (fem_rom_dim_for) is <= tol_k for every
 * named observation node (rc's probe names; the model's outputs 0..nprobe-1 are the probes in
 * the case's order): *dim for run_rom_series.dim, its estimate in *est_k (may be NULL). A mean
 * of those nodes (a sensor) is within the same estimate. HB_ERR_VALUE on an unknown name. */
int run_rom_dim_for_probes(const run_rom *rom, const run_case *rc, int n, const char *const *names,
                           double tol_k, int *dim, double *est_k, hb_error *err);

/* A series to simulate: n samples at increasing t_s with speed and ambient (no gaps: the
 * caller bridges them), optional extra heat inputs per sample (NULL: none) and a multiplier
 * of the friction power (0: 1; a bearing's own scale), optionally varying in time. */
typedef struct run_rom_series {
  long n;
  const double *t_s, *speed_m_s, *ambient_k;
  const double *extra_w[RUN_ROM_NEXTRA];
  double friction_mult;
  const double *friction_mult_t; /* NULL, or n factors (linear between) times friction_mult */
  const double *seal_w;          /* NULL, or n W of extra seal friction: half per row's seal, split
                                    between lip and counterface as the model's seal heat */
  const double *bearing_w;       /* NULL, or n W of extra heat in the bearing distributed as its
                                    friction power (rows, faces, azimuth): dissipation at the rolling
                                    contacts, e.g. a wheel flat's impacts; none at standstill */
  double rtol;                   /* CVODE; 0: 1e-6 */
  int dim;                       /* leading basis vectors (run_rom_dim_for_probes); 0: all */
  double *state; /* NULL, or n x (dim or all) doubles: the model's state at every sample */
  /* The resolution speed and ambient were recorded at (m/s, K; 0: exact values): a sample
   * off the chord of its neighbours by no more than this is rounding, not a kink. */
  double speed_quantum_m_s, ambient_quantum_k;
} run_rom_series;
/* From the uniform field at the first ambient: probe_k (n x nprobe, may be NULL) and the
 * friction power (n, may be NULL) at every sample. The integration stops at every sample where
 * an input changes slope (fem_rom_sim_stop_at) by more than its recorded values' rounding. Uses
 * rc's loads over speed (built at the first call: dynamics runs or the cache) and its friction and
 * film parameters as they are (run_case_set_calibration). */
int run_rom_simulate(run_case *rc, const run_rom *rom, const run_rom_series *s, double *probe_k,
                     double *power_w, fem_rom_sim_stats *st, hb_error *err);

/* The reduced model over a profile at step_s (hotbox rom): dir/history.csv (time_s,
 * speed_kmh, ambient_c, every observation node in °C, power_w) and dir/summary.json (the
 * basis, its error estimate against its size, the timings); with full_history (a transient's
 * history.csv, may be NULL) the largest |ROM - full| per node over their common times, in
 * summary.json, per node in probe_err_k (run_rom_num_probes entries, in the case's order) and
 * over all nodes in *max_err_k (either may be NULL). */
int run_rom_profile(run_case *rc, const run_rom *rom, const case_profile *prof, double step_s,
                    const char *dir, const char *full_history, double *max_err_k,
                    double *probe_err_k, hb_error *err);


/* ---- `hotbox dynamics`: one dynamics case run with its outputs (run_dynamics.c) -------
 * Runs model m of case cd (case_dyn_load, dyn_model_create) writing, each atomically:
 * DIR/loads.csv (a row per output sample: per box its rows' radial and axial forces, the
 * bearing force, the largest roller load, the wheel–rail vertical and lateral forces, the
 * box acceleration), DIR/rollers_<box>.csv (every step, when cd->rollers_box >= 0) and then
 * DIR/summary.json (the statistics of dyn_summary.c, roller loads by azimuth, the spectrum
 * peaks of box 0, the drive). A non-zero *stop (a signal handler's flag) ends the run at
 * the next sample; what was computed is written and summary.json says "interrupted". */
typedef struct run_dyn_opts {
  const volatile sig_atomic_t *stop; /* may be NULL */
  int progress;                      /* percent done on stderr */
  FILE *log;                         /* the model's set-up lines; NULL: silent */
  int print;                         /* the terminal summary on stdout */
  int vibration;                     /* --vibration: run_vibration_write's outputs too */
} run_dyn_opts;
int run_dynamics(const case_dyn *cd, dyn_model *m, const char *dir, const run_dyn_opts *o,
                 double *t_last_s, hb_error *err);

/* `hotbox dynamics --vibration` (run_vibration.c): from the acceleration of axle box `box`
 * (acc[0..2][0..n-1]: longitudinal, lateral, vertical, sampled every time step at fs_hz),
 * each atomically: DIR/vibration.csv (the signal), DIR/vibration_spectrum.csv (its
 * amplitude spectrum), DIR/envelope_spectrum.csv (the spectrum of the Hilbert envelope of
 * the signal band-passed to [run] vibration_band_lo_hz .. _hi_hz), DIR/vibration.json
 * (band, resolution, the bearing's fault frequencies of REFERENCE §1 and of the model's
 * kinematics, the envelope peaks found within 1 % of each with their amplitudes and the
 * spectrum's median background), and the PNG plots vibration_accel.png,
 * vibration_spectrum.png, envelope_spectrum.png (fault frequencies marked). print: a
 * summary line on stdout. */
int run_vibration_write(const char *dir, const case_dyn *cd, int box, const double *const acc[3],
                        long n, double fs_hz, int print, hb_error *err);


/* ---- a transient's checkpoint (run_transient.c) --------------------------------------
 * Reads DIR/checkpoint.bin as --resume does, checked against what this run expects: its
 * size (a truncated file says so), magic, the number of unknowns, the three input hashes
 * (a mismatch names the case configuration, the profile or the mesh), t_s within
 * 0 .. duration_s, the row count, finite energies, temperatures in 0 .. 5000 K, finite
 * rates and the checksum. temp_k and rate_k_s get `unknowns` values each. */
typedef struct run_checkpoint_expect {
  hb_int unknowns;
  uint64_t hash_config, hash_profile, hash_mesh;
  double duration_s, history_every_s;
  int profile_points;
} run_checkpoint_expect;
typedef struct run_checkpoint {
  double t_s, energy_in_j, energy_out_j, stored_ref_j;
  long rows; /* history rows written up to it */
} run_checkpoint;
int run_checkpoint_read(const char *path, const run_checkpoint_expect *e, run_checkpoint *ck,
                        double *temp_k, double *rate_k_s, hb_error *err);

#endif
