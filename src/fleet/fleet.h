/* fleet — a train in service: its recordings (axle-box temperatures logged once a minute,
 * fleet_rec.c), the train of motor and trailer cars whose every sensor is simulated through the
 * case's reduced-order model (fleet_train.c), and synthetic recordings made from that model
 * (fleet_synth.c, `hotbox synth`). SI inside: time in s, speed in m/s, temperatures in K.
 * Sources: docs/references.md. */
#ifndef HOTBOX_FLEET_H
#define HOTBOX_FLEET_H

#include <stdio.h>

#include "core/core.h"
#include "run/run.h"

/* ---- recordings (fleet_rec.c) -------------------------------------------------------------
 * Train recordings: the axle-box temperatures an on-board system logs on a train in service,
 * read from and written to CSV.
 *
 * File format (one row per sample, usually once a minute):
 *
 *   # train: ICE-x 12                optional '# key: value' lines before the header
 *   # sampling_s: 60                 (a positive number; the median time step is checked)
 *   # cars: M01=motor,T02=trailer    (car types; commas here are not CSV)
 *   time_s,speed_kmh,ambient_c,M01:1:1,M01:1:2,T02:3:1
 *   0,0.00,12.50,15.20,15.10,
 *   60,35.20,12.50,15.90,,14.80
 *
 * The first three columns are exactly time_s, speed_kmh, ambient_c, in this order; every
 * further column is a sensor <car>:<wheelset>:<bearing>: car 1..15 characters [A-Za-z0-9_-]
 * starting with a letter or digit, wheelset 1..8, bearing 1 or 2 (1 = gearbox side on a motor
 * car, left side on a trailer). A car's type comes from the file's `cars` line, else from the
 * caller (fleet_rec_opts, the case's [train] section), else from its first letter (M motor,
 * T trailer); both given and different is an error. An empty cell is a missing sample (NaN,
 * never filled); an empty time is an error. Times increase strictly; a step longer than
 * max_gap_s is an error. Temperatures must lie in [-60, 250] °C, speeds in [0, 500] km/h.
 * A sensor column without any sample is kept and reported as a warning.
 *
 * Inside, everything is SI: time in s, speed in m/s, temperatures in K. Errors name the
 * file, the line, the column (number and name) and what was expected. */

#define FLEET_MAX_SENSORS 1024
#define FLEET_CAR_MAX 16         /* car id: at most FLEET_CAR_MAX - 1 characters */
#define FLEET_TEMP_MIN_C (-60.0) /* physically possible range of a recorded temperature */
#define FLEET_TEMP_MAX_C 250.0
#define FLEET_SPEED_MAX_KMH 500.0
#define FLEET_MAX_GAP_S_DEFAULT 3600.0

typedef struct fleet_rec fleet_rec;

typedef enum { FLEET_MOTOR = 0, FLEET_TRAILER = 1 } fleet_car_type;

/* "motor" / "trailer" (NULL for anything else). */
const char *fleet_car_type_name(fleet_car_type t);
/* "motor" -> FLEET_MOTOR, "trailer" -> FLEET_TRAILER: HB_OK, else HB_ERR_VALUE (no message). */
int fleet_car_type_parse(const char *s, fleet_car_type *out);

typedef struct fleet_sensor {
  char id[32];             /* "M01:2:1" */
  char car[FLEET_CAR_MAX]; /* "M01" */
  int wheelset;            /* 1..8 */
  int bearing;             /* 1..2 */
  fleet_car_type type;
} fleet_sensor;

/* Checks that s is a sensor id <car>:<wheelset>:<bearing> (written exactly so: no leading
 * zeros or spaces) and fills out's id, car, wheelset, bearing; out->type is left to the
 * caller. HB_OK, else HB_ERR_PARSE (no message; out may be NULL). */
int fleet_parse_sensor_id(const char *s, fleet_sensor *out);

typedef struct fleet_rec_opts {
  double max_gap_s; /* longest time step allowed; 0 = no limit */
  int n_car_types;  /* car types from the case ([train] section): car_ids[i] -> car_types[i] */
  const char *const *car_ids;
  const fleet_car_type *car_types;
  FILE *log; /* warnings ("hotbox: warning: ..."), NULL: not printed (still counted) */
} fleet_rec_opts;

/* Defaults: max_gap_s = FLEET_MAX_GAP_S_DEFAULT, no car types, no log. */
fleet_rec_opts fleet_rec_opts_default(void);

/* Reads a recording (o NULL: defaults). On error *out is NULL and err names file:line,
 * column and what was expected; HB_ERR_PARSE for malformed text, HB_ERR_VALUE for values
 * out of range (temperature, speed, time gap, sampling_s), HB_ERR_IO, HB_ERR_MEM. */
int fleet_rec_read(const char *path, const fleet_rec_opts *o, fleet_rec **out, hb_error *err);

/* A recording of n_samples samples of the given sensors (ids and types are used; car,
 * wheelset and bearing are taken from the id), every value NaN (times included), no meta;
 * for writers such as a synthetic-recording generator. The ids must be distinct sensor ids,
 * the sensors of one car of one type. */
int fleet_rec_create(long n_samples, int n_sensors, const fleet_sensor *sensors, fleet_rec **out,
                     hb_error *err);
/* Frees r (NULL or *r NULL: nothing) and sets *r to NULL. */
void fleet_rec_destroy(fleet_rec **r);

/* Writes r atomically (hb_out): the meta as '# key: value' lines in order, a '# cars:' line
 * with every car's type, the header, then one row per sample: time "%.0f" when integral,
 * else "%.3f"; speed km/h, ambient and sensors °C, all "%.2f"; NaN as an empty cell.
 * Times must be finite and increasing and the values in the ranges the reader accepts
 * (HB_ERR_VALUE naming the sample and column otherwise), so what is written reads back. */
int fleet_rec_write(const char *path, const fleet_rec *r, hb_error *err);

long fleet_rec_num_samples(const fleet_rec *r);
int fleet_rec_num_sensors(const fleet_rec *r);
const fleet_sensor *fleet_rec_sensor(const fleet_rec *r, int i);
/* Index of the sensor with this id, -1 if absent. */
int fleet_rec_find_sensor(const fleet_rec *r, const char *id);

/* Distinct cars in order of first appearance among the sensors, with their types. */
int fleet_rec_num_cars(const fleet_rec *r);
const char *fleet_rec_car(const fleet_rec *r, int i, fleet_car_type *type /* may be NULL */);

/* Arrays of fleet_rec_num_samples values owned by r (NaN = missing sample), valid until
 * fleet_rec_destroy: times in s, speed in m/s, ambient and sensor temperatures in K. */
const double *fleet_rec_time_s(const fleet_rec *r);
const double *fleet_rec_speed_m_s(const fleet_rec *r);
const double *fleet_rec_ambient_k(const fleet_rec *r);
const double *fleet_rec_temp_k(const fleet_rec *r, int sensor);
/* The same arrays, writable (to fill a recording from fleet_rec_create). */
double *fleet_rec_time_s_rw(fleet_rec *r);
double *fleet_rec_speed_m_s_rw(fleet_rec *r);
double *fleet_rec_ambient_k_rw(fleet_rec *r);
double *fleet_rec_temp_k_rw(fleet_rec *r, int sensor);

/* Missing (NaN) samples of one sensor, counted now. */
long fleet_rec_num_missing(const fleet_rec *r, int sensor);
/* Sensors without any sample, counted now (the reader also warns about each). */
int fleet_rec_num_empty_sensors(const fleet_rec *r);
/* Warnings the reader gave (empty sensor columns, a median time step off sampling_s). */
int fleet_rec_num_warnings(const fleet_rec *r);

/* Meta data: the '# key: value' lines. The value of key, NULL if absent. `cars` is not a
 * meta key: car types live in the sensors (fleet_rec_car). */
const char *fleet_rec_meta(const fleet_rec *r, const char *key);
/* Sets (or replaces) key: 1..63 characters [A-Za-z0-9_-], not "cars"; the value is trimmed
 * and holds no line break; sampling_s must be a positive number. HB_ERR_VALUE otherwise. */
int fleet_rec_set_meta(fleet_rec *r, const char *key, const char *value, hb_error *err);
int fleet_rec_num_meta(const fleet_rec *r);
/* The i-th key in order of appearance; its value into *value (may be NULL). */
const char *fleet_rec_meta_key(const fleet_rec *r, int i, const char **value);

/* ---- the train's case: the [train] section (fleet_train.c) --------------------------------
 * A case's [train] section says how a recording's sensors map onto the case (README "Train
 * and recordings"; every key optional):
 *   sensor = r3, r13        the observation nodes whose mean is the recorded temperature
 *                           (seed 000 Fig. 3: the sensor sits on top of the axle box)
 *   trailer_sets =          ';'-separated section.key=value overrides that make the case a
 *   motor_sets = ...        trailer / a motor car (default: none / FLEET_MOTOR_SETS_DEFAULT);
 *                           they may not change the thermal model (one ROM serves both)
 *   cars = A03=trailer, B07=motor   types of car ids that start with neither M nor T
 *   max_bridge_s = 600      speed/ambient gaps up to this long are bridged linearly; inside
 *                           longer ones the simulated sensors are NaN (unusable)
 *   service_day = ../loads/profiles/service_day.csv   the day `hotbox synth` varies
 *   rom_tol_k = 0.05        the sensor is simulated on the smallest leading sub-basis of the
 *                           ROM whose error estimate on every sensor node is within this
 *                           (0: the whole basis)
 * Only [train] is read here, and its keys are checked (an unknown one is an error). */

/* A motor car is the case on loads/vehicles/motor.ini: the trailer model with a traction
 * transmission on every wheelset (issue 13; seed 000 §2), so its bearing 1 (gear side) and
 * bearing 2 carry their own loads (model classes below). The path resolves against the case
 * file's directory, as [vehicle] file does. */
#define FLEET_MOTOR_SETS_DEFAULT "vehicle.file=../loads/vehicles/motor.ini"
#define FLEET_MAX_SENSOR_PROBES 16 /* names in [train] sensor */
#define FLEET_MAX_TYPE_SETS 32     /* overrides in one of trailer_sets / motor_sets */
#define FLEET_MAX_CAR_TYPES 128    /* entries in [train] cars */

typedef struct fleet_train_cfg fleet_train_cfg;

/* Reads the [train] section of the case at case_path with nset "section.key=value" overrides
 * (only train.* ones matter here). Errors name the file, line and key. */
int fleet_train_cfg_load(const char *case_path, int nset, const char *const *sets,
                         fleet_train_cfg **out, hb_error *err);
void fleet_train_cfg_destroy(fleet_train_cfg **c);
/* Reader options: fleet_rec_opts_default() with the [train] cars map (pointers into c, valid
 * while c lives) and log. */
fleet_rec_opts fleet_train_cfg_rec_opts(const fleet_train_cfg *c, FILE *log);
int fleet_train_cfg_num_probes(const fleet_train_cfg *c);
const char *fleet_train_cfg_probe(const fleet_train_cfg *c, int i);
/* The overrides of a car type (trailer_sets / motor_sets), in order. */
int fleet_train_cfg_num_sets(const fleet_train_cfg *c, fleet_car_type type);
const char *const *fleet_train_cfg_sets(const fleet_train_cfg *c, fleet_car_type type);
double fleet_train_cfg_max_bridge_s(const fleet_train_cfg *c);
double fleet_train_cfg_rom_tol_k(const fleet_train_cfg *c);
/* [train] service_day resolved against the case file's directory. */
const char *fleet_train_cfg_service_day(const fleet_train_cfg *c);
/* The [train] sensor probes joined by ", " into buf ("r3, r13"). */
void fleet_train_cfg_probe_list(const fleet_train_cfg *c, char *buf, size_t n);

/* Reads a recording with the case's [train] cars map (fleet_train_cfg_load + fleet_rec_read). */
int fleet_rec_read_for_case(const char *rec_path, const char *case_path, int nset,
                            const char *const *sets, FILE *log, fleet_rec **out, hb_error *err);

/* ---- gaps in speed and ambient (fleet_train.c) ----------------------------------------------
 * The model needs speed and ambient at every sample. A gap (a run of missing samples) whose
 * span — the time from the sample before it to the sample after it, or from the record's
 * first / to its last time at an edge — is at most max_bridge_s is filled linearly (held at an
 * edge); a longer one is filled the same way but its samples are marked unusable. */
enum { FLEET_CH_SPEED = 0, FLEET_CH_AMBIENT = 1, FLEET_NCH = 2 };

typedef struct fleet_gap {
  int channel;      /* FLEET_CH_SPEED or FLEET_CH_AMBIENT */
  long first, last; /* the missing samples, first..last */
  double span_s;
  int bridged; /* 1: span <= max_bridge_s */
} fleet_gap;

/* Fills the NaN runs of x (n samples at increasing times t_s) in place and appends one
 * fleet_gap per run to *gaps (grown with hb_grow; *ngaps, *cap as hb_grow's; the caller frees
 * *gaps). A channel without any sample is an error (HB_ERR_VALUE). */
int fleet_bridge(long n, const double *t_s, double *x, double max_bridge_s, int channel,
                 fleet_gap **gaps, int *ngaps, hb_int *cap, hb_error *err);

/* ---- the train (fleet_train.c) -------------------------------------------------------------
 * Every sensor of a recording simulated through the case's reduced-order model (run.h,
 * run_rom_*): one run_case per model class present (the case with the user's overrides, then
 * the type's [train] *_sets, then the class's [heat] box; classes below), one ROM for all (built or loaded with run_rom_get for the trailer
 * type if present, else the motor type: the same thermal model; its cache key is then the
 * one `hotbox rom CASE` with the same overrides uses), and per type a calibration (the
 * installation factor of the outside films and the friction scale, run_case_set_calibration).
 * A sensor's temperature is the mean of the [train] sensor probes, plus the bearing's mounting
 * offset; its own friction factor multiplies the friction power. No global state; one call at
 * a time per train (its run_cases and buffers are reused from call to call). */
typedef struct fleet_train fleet_train;

typedef struct fleet_bearing_params {
  double friction_mult; /* the bearing's own friction factor (1 nominal; 0 means 1) */
  double offset_k;      /* the sensor's mounting offset, added to the simulated K */
} fleet_bearing_params;

/* The model the sensors are simulated on:
 *  - FLEET_MODEL_ROM: the case's ROM, on the leading part of its basis whose error estimate
 *    on the sensor nodes is within [train] rom_tol_k (hotbox synth: the recordings' truth);
 *  - FLEET_MODEL_SENSOR: the sensor model (fleet_train.c: the ROM on a POD basis of its own
 *    service-day trajectories, sized on the recording against the ROM within [train]
 *    rom_tol_k; the ROM as above when no size is; hotbox compare's many simulations). */
typedef enum { FLEET_MODEL_ROM = 0, FLEET_MODEL_SENSOR = 1 } fleet_model;

/* Loads the case once per car type of rec, gets the ROM, bridges rec's speed and ambient
 * ([train] max_bridge_s), prepares each type's loads over speed (dynamics table, cached) and
 * the model. rec is borrowed: it must outlive the train. log (may be NULL): progress and the
 * bridging report. train.* overrides are read for [train] and not passed to the run_cases. */
int fleet_train_create(const char *case_path, int nset, const char *const *sets,
                       const fleet_rec *rec, fleet_model model, FILE *log, fleet_train **out,
                       hb_error *err);
void fleet_train_destroy(fleet_train **t);

/* Simulates sensor `sensor` of the recording from a cold start (uniform field at the first
 * ambient) over every sample: sim_k[i] (n = fleet_rec_num_samples) is the mean of the [train]
 * sensor probes plus bp->offset_k, NaN at unusable samples (inside a gap too long to bridge).
 * bp NULL: nominal (friction 1, offset 0). */
int fleet_train_simulate(fleet_train *t, int sensor, const fleet_bearing_params *bp, double *sim_k,
                         hb_error *err);

/* Changes to one sensor's simulation, the knobs through which a mechanism the base model
 * leaves out acts (diagnose.h's candidates; synth's planted effects): heat into the ROM's
 * extra inputs (RUN_ROM_EXTRA_*: the box exterior, its upper half, the axle at the wheel
 * side; W per sample, linear between; NULL: none), the bearing's friction factor over time
 * (multiplying bp->friction_mult; NULL: 1), a factor on the type's installation factor of the
 * outside films (0: 1; the product within the bounds of run_case_set_calibration), extra
 * friction heat at the seals (W per sample; NULL: none) and a
 * first-order lag of the sensor (tau_s; 0: none). Series have fleet_rec_num_samples values. */
typedef struct fleet_perturb {
  const double *extra_w[RUN_ROM_NEXTRA];
  const double *seal_w;    /* extra seal friction, W (run_rom_series.seal_w) */
  const double *bearing_w; /* extra heat spread as the friction, W (run_rom_series.bearing_w) */
  const double *friction_mult_t;
  double film_factor;
  double sensor_tau_s;
} fleet_perturb;
/* Room for a perturbation's series (n values each, owned by the caller of a
 * fleet_perturb_fn), what a perturbation may depend on, and a function that fills p for a
 * sensor (its series in buf): synth's planted effects (diagnose.h). */
typedef struct fleet_perturb_buf {
  double *extra_w[RUN_ROM_NEXTRA];
  double *seal_w, *bearing_w;
  double *friction_mult_t;
} fleet_perturb_buf;
/* Every series of buf in one block of n values each (free with fleet_perturb_buf_free). */
int fleet_perturb_buf_alloc(long n, fleet_perturb_buf *buf, hb_error *err);
void fleet_perturb_buf_free(fleet_perturb_buf *buf);
typedef struct fleet_perturb_in {
  const fleet_sensor *sensor;
  long n;
  const double *t_s, *speed_m_s; /* the samples, speed as simulated */
  double axle_mass_kg;           /* of the sensor's car type (run_case_axle_mass_kg) */
  double wheel_radius_m;         /* its wheels' rolling radius (the axle's speed v / r) */
  const dyn_model_params *dyn;   /* its case's dynamics (run_case_dyn_params: the drive) */
} fleet_perturb_in;
typedef int (*fleet_perturb_fn)(void *user, const fleet_perturb_in *in, fleet_perturb_buf *buf,
                                fleet_perturb *p, hb_error *err);
/* fleet_train_simulate with the changes p (NULL: none). */
int fleet_train_simulate_perturbed(fleet_train *t, int sensor, const fleet_bearing_params *bp,
                                   const fleet_perturb *p, double *sim_k, hb_error *err);
/* x (n samples at t_s) read through a sensor of time constant tau_s > 0, tau y' = x - y with x
 * linear between samples (exact); y = x at the first sample and after a NaN, NaN kept. */
void fleet_sensor_lag(long n, const double *t_s, double tau_s, double *x);

/* Model classes: the sensors one simulation serves. A car type's sensors share its case's
 * loads (the case's wheelset, whichever wheelset the sensor is on), except that a motor car
 * whose case has a traction drive ([drive] enabled, loads/vehicles/motor.ini) has one class
 * per bearing: bearing 1 (the gearbox side, seed 000 Fig. 3) on the gear-side box of the
 * case's wheelset, bearing 2 on the other box (run_case_gear_side; the classes' cases differ
 * in [heat] box only, so one ROM serves them). A trailer's two bearings run alike (one class,
 * the case's box). A class's calibration is its car type's. The MOTOR and TRAILER classes
 * have the values of FLEET_MOTOR and FLEET_TRAILER. */
typedef enum {
  FLEET_CLASS_MOTOR = 0,     /* a motor car; with a drive, its bearing 1 */
  FLEET_CLASS_TRAILER = 1,   /* a trailer car */
  FLEET_CLASS_MOTOR_FAR = 2, /* bearing 2 of a motor car with a drive */
  FLEET_NCLASS = 3
} fleet_class;
fleet_car_type fleet_class_type(fleet_class c);
/* "trailer", "motor" (no drive), "motor bearing 1", "motor bearing 2". */
const char *fleet_train_class_name(const fleet_train *t, fleet_class c);
int fleet_train_has_class(const fleet_train *t, fleet_class c);
fleet_class fleet_sensor_class(const fleet_train *t, const fleet_sensor *s);
int fleet_train_sensor_class(const fleet_train *t, int sensor); /* of the recording's sensor */

/* The [train] sensor of a model class as simulated (no offset) with the bearing friction
 * factor friction_mult over the recording's first n_samples samples
 * (2..fleet_rec_num_samples): every sensor of one class shares the loads and the model, so
 * this is any of them. Two classes may be simulated on two threads at once (each has its own
 * case and buffers; the models are only read), one class on one thread at a time, with BLAS
 * on one thread (fem_blas_threads). */
int fleet_train_simulate_class(fleet_train *t, fleet_class c, double friction_mult, long n_samples,
                               double *sim_k, hb_error *err);
/* The same with the changes p (NULL: none), p's series of fleet_rec_num_samples values. */
int fleet_train_simulate_class_perturbed(fleet_train *t, fleet_class c, double friction_mult,
                                         const fleet_perturb *p, long n_samples, double *sim_k,
                                         hb_error *err);
/* Simulation workers: worker 0 is the train's own run_case and buffer per class; after
 * fleet_train_add_worker (which loads a second run_case per class, as fleet_train_create did)
 * worker 1 has its own, and the same class may be simulated on two threads at once, one
 * per worker. Each (worker, class) on one thread at a time; a calibration set with
 * fleet_train_set_type_calibration applies to both (not while they run). */
#define FLEET_MAX_WORKERS 2
int fleet_train_add_worker(fleet_train *t, hb_error *err);
int fleet_train_num_workers(const fleet_train *t);
/* fleet_train_simulate_class on worker `worker` at the calibration (installation_factor,
 * friction_scale; bounds as run_case_set_calibration's) instead of the type's, which stays as
 * it is: two calibrations of one class on two threads. */
int fleet_train_simulate_class_at(fleet_train *t, int worker, fleet_class c,
                                  double installation_factor, double friction_scale, long n_samples,
                                  double *sim_k, hb_error *err);
/* fleet_train_simulate_class_perturbed on worker 0..fleet_train_num_workers - 1. */
int fleet_train_simulate_class_on(fleet_train *t, int worker, fleet_class c, double friction_mult,
                                  const fleet_perturb *p, long n_samples, double *sim_k,
                                  hb_error *err);

/* A car type's calibration (bounds as run_case_set_calibration's; HB_ERR_VALUE for a type the
 * recording does not have). The initial one is the type's case's own ([films]
 * installation_factor, [friction] friction_scale with the overrides). */
int fleet_train_set_type_calibration(fleet_train *t, fleet_car_type type,
                                     double installation_factor, double friction_scale,
                                     hb_error *err);
int fleet_train_get_type_calibration(const fleet_train *t, fleet_car_type type,
                                     double *installation_factor, double *friction_scale);
int fleet_train_has_type(const fleet_train *t, fleet_car_type type);

const fleet_rec *fleet_train_rec(const fleet_train *t);
const fleet_train_cfg *fleet_train_config(const fleet_train *t);
const run_rom *fleet_train_rom(const fleet_train *t);
/* Directions the sensors are simulated on: the sensor model's (fleet_train.c) or, when it is
 * not within [train] rom_tol_k (or that is 0), the ROM's. */
int fleet_train_dim(const fleet_train *t);
/* Whether the sensor model is used, its build or load time and its largest difference from
 * the ROM's sensor over the recording's first day (K). */
void fleet_train_sensor_model(const fleet_train *t, int *reduced, double *build_s, double *gap_k);
/* The sensor model's largest difference from the ROM's sensor over the recording's first day
 * at the types' present calibration (after a fit: at the fitted values), K; 0 when the ROM
 * itself is used. */
int fleet_train_check_sensor_model(fleet_train *t, double *gap_k, hb_error *err);
/* The run_case of a car type (NULL if absent; a motor car's: its bearing 1's): for reading
 * its parameters; its calibration is set from the train's at every simulation. */
run_case *fleet_train_case(fleet_train *t, fleet_car_type type);
/* Speed (m/s) and ambient (K) as simulated (bridged), n samples each; usable[i] 0 inside a
 * gap too long to bridge. */
const double *fleet_train_speed_m_s(const fleet_train *t);
const double *fleet_train_ambient_k(const fleet_train *t);
const unsigned char *fleet_train_usable(const fleet_train *t);
/* Simulations so far (fleet_train_simulate, _simulate_class), their total wall time (summed
 * over threads) and the days they simulated; each may be NULL. */
void fleet_train_sim_stats(const fleet_train *t, long *calls, double *seconds, double *days);

/* The bridging report: samples filled per channel (in bridged gaps), samples unusable, and
 * every gap (fleet_train_gap, in channel then time order). */
typedef struct fleet_bridge_report {
  long bridged[FLEET_NCH];
  long unusable;
  int n_gaps, n_long; /* gaps in all, of them too long to bridge */
} fleet_bridge_report;
void fleet_train_bridge_report(const fleet_train *t, fleet_bridge_report *r);
const fleet_gap *fleet_train_gap(const fleet_train *t, int i);
/* The report as text: a line per channel with gaps, one per gap too long (at most max_lines
 * of them; 0: all). */
void fleet_train_bridge_print(const fleet_train *t, FILE *f, int max_lines);

/* ---- calibration (fleet_calib.c) ------------------------------------------------------------
 * The base model's uncertain parameters fitted to a recording's training part (its first
 * train_days days; the rest is held out): per car type the outside films' installation
 * factor and the friction scale (bounds as run_case_set_calibration's), per bearing its own
 * friction factor and its sensor's mounting offset as random effects with normal priors (a
 * penalised least-squares fit, GSL multifit_nlinear; fleet_calib.c gives the model). A
 * bearing's friction factor enters linearly through the type's sensitivity to the friction
 * scale. The standard errors come from (J'J)^-1 with the samples weighted at their effective
 * number (the residuals' lag-1 correlation). */
typedef struct fleet_calib_opts {
  double train_days;        /* days fitted from the first sample; 0: half the record, 1..7 */
  double friction_prior_sd; /* a bearing's ln friction factor ~ N(0, sd^2) (default 0.03) */
  double offset_prior_sd_k; /* a mounting offset ~ N(0, sd^2) (default 0.5 K) */
  int max_iter;             /* Levenberg-Marquardt iterations per pass (default 25) */
  FILE *log;                /* progress and the results, NULL: quiet */
} fleet_calib_opts;
fleet_calib_opts fleet_calib_opts_default(void);

typedef struct fleet_calib_type {
  int present;
  double installation_factor, se_installation_factor;
  double friction_scale, se_friction_scale;
  double corr_inst_fscale;     /* correlation of the two estimates */
  double installation_factor0; /* the starting values (the type's case) */
  double friction_scale0;
  int at_bound;         /* an estimate sits on its bound */
  int converged;        /* the last pass met its tolerances within max_iter */
  double residual_sd_k; /* training residuals: sd and lag-1 correlation */
  double residual_phi;
  int n_sensors, iterations;
  long simulations; /* of the training part, and two of the whole record */
} fleet_calib_type;

typedef struct fleet_calib_sensor {
  double friction_mult, se_friction_mult; /* the bearing's own friction factor */
  double offset_k, se_offset_k;           /* its sensor's mounting offset */
  int offset_supported;                   /* |offset| > 2.576 se (p < 0.01) */
  double rmse_train_k, bias_train_k;      /* recorded - fitted, training part */
  double rmse_held_k, bias_held_k;        /* the same, held-out part (NaN: none) */
} fleet_calib_sensor;

typedef struct fleet_calib fleet_calib;
/* Fits every car type of t's recording (leaves t's type calibrations at the estimates). */
int fleet_calibrate(fleet_train *t, const fleet_calib_opts *o, fleet_calib **out, hb_error *err);
void fleet_calib_destroy(fleet_calib **c);
/* Samples 0..n_train-1 are the training part; the split time (first sample + train_days). */
long fleet_calib_num_train_samples(const fleet_calib *c);
double fleet_calib_split_s(const fleet_calib *c);
/* NULL for a type the recording does not have. */
const fleet_calib_type *fleet_calib_type_result(const fleet_calib *c, fleet_car_type type);
const fleet_calib_sensor *fleet_calib_sensor_result(const fleet_calib *c, int sensor);
/* The fitted simulation of a sensor at every sample (K, NaN where unusable). */
const double *fleet_calib_sim_k(const fleet_calib *c, int sensor);
/* The correlation matrix of a type's parameters (row-major, returns their number, 0 when
 * absent) and their names ("installation_factor", "friction_scale", "<id> friction",
 * "<id> offset"). */
int fleet_calib_correlation(const fleet_calib *c, fleet_car_type type, const double **corr);
const char *fleet_calib_param_name(const fleet_calib *c, fleet_car_type type, int i);

/* ---- synthetic recordings (fleet_synth.c, `hotbox synth`) -----------------------------------
 * A recording made by hotbox's own model: days of service shaped after the case's [train]
 * service_day profile (its trips, with a start-time jitter, the number of trips, a cruise
 * speed and a cruise length per trip and the stop lengths drawn per day; depot nights at
 * standstill, still sampled), an ambient with a diurnal cycle (minimum at 05:00, maximum at
 * 15:00) around the case's [heat] ambient_c plus a day-to-day weather drift (AR(1)), every
 * sensor simulated through fleet_train with its bearing's own friction factor and mounting
 * offset, then sensor noise, quantisation and dropouts (empty cells). Every draw comes from
 * GSL's MT19937 seeded from (seed, what is drawn): a bearing's truth depends only on the seed
 * and its id, the service only on the seed. The truth is written as meta lines
 * (truth_friction_mult, truth_offset_k, truth_calibration). The model's choices are the
 * fields of fleet_synth_params (README "Train and recordings"). */
#define FLEET_SYNTH_MAX_CARS 64

typedef struct fleet_synth_car {
  char id[FLEET_CAR_MAX];
  fleet_car_type type;
  int wheelsets; /* 1..8, two bearings each */
} fleet_synth_car;

/* "M01:motor,T02:trailer[:W]" (W wheelsets, default 4) into cars (at most max): HB_OK, else
 * HB_ERR_PARSE naming the entry and what was expected (ids as in a sensor id, distinct). */
int fleet_synth_parse_train(const char *spec, fleet_synth_car *cars, int max, int *n,
                            hb_error *err);
/* The sensors of synth's train (n_cars 0: M01 motor and T01 trailer, 4 wheelsets each), car by
 * car, wheelset by wheelset, bearing 1 then 2, into out (at most max; id, car, wheelset,
 * bearing, type): HB_ERR_VALUE for a bad car id or wheelset count, or more than max. */
int fleet_synth_sensors(int n_cars, const fleet_synth_car *cars, fleet_sensor *out, int max, int *n,
                        hb_error *err);

typedef struct fleet_synth_params {
  /* service */
  double profile_start_h;    /* clock time of the profile's t = 0 (service_day.csv: 6) */
  double departure_jitter_s; /* sd of the first departure's time, clipped to 3 sd */
  int trips_dropped_max;     /* a day runs the profile's first N - U{0..this} trips */
  double cruise_factor_lo, cruise_factor_hi; /* a trip's speeds x U(lo, hi) (300 -> 250..310) */
  double cruise_time_sd;                     /* a trip's cruise lengths x exp(N(0, sd)) */
  double stop_time_sd; /* a stop's length x exp(N(0, sd)), at least one sample */
  double min_depot_s;  /* the night in the depot lasts at least this */
  /* ambient (°C about the case's [heat] ambient_c) */
  double diurnal_amp_k, diurnal_amp_sd; /* half the daily range, its day-to-day relative sd */
  double t_min_h, t_max_h;              /* clock times of the daily minimum and maximum */
  double drift_phi, drift_sd_k;         /* AR(1) of the daily mean: a_d = phi a_{d-1} + sd z */
  /* bearings and sensors */
  double friction_sd;                   /* friction_mult = 1 + sd z */
  double offset_sd_k, offset_clip_k;    /* mounting offset N(0, sd) clipped to +-clip */
  double noise_sd_k, quantum_k;         /* sensor noise, then rounding to the quantum */
  double dropout_p;                     /* isolated missing samples: probability per sample */
  double dropout_runs_per_day;          /* runs of missing samples per sensor and day (Poisson) */
  int dropout_run_min, dropout_run_max; /* their length in samples, uniform */
  double sampling_s;
} fleet_synth_params;
fleet_synth_params fleet_synth_params_default(void);

typedef struct fleet_synth_opts {
  long days; /* 1..FLEET_SYNTH_MAX_DAYS */
  unsigned long seed;
  int n_cars; /* 0: M01 motor and T01 trailer, 4 wheelsets each */
  const fleet_synth_car *cars;
  const char *service_day;          /* NULL: the case's [train] service_day */
  const fleet_synth_params *params; /* NULL: fleet_synth_params_default() */
  /* the truth per car type (FLEET_MOTOR, FLEET_TRAILER): installation factor and friction
   * scale; 0 = the type's case's */
  double installation_factor[2], friction_scale[2];
  /* planted effects: each sensor simulated with the perturbation perturb fills (NULL: none;
   * called from two threads at once, one per car type), and the truth_effects meta line
   * (NULL: none) */
  fleet_perturb_fn perturb;
  void *perturb_user;
  const char *truth_effects;
  FILE *log; /* progress, NULL: quiet */
} fleet_synth_opts;
#define FLEET_SYNTH_MAX_DAYS 3650

typedef struct fleet_synth_stats {
  long samples;
  int sensors;
  long missing; /* empty sensor cells written */
  int trips;    /* over all days */
  int rom_from_cache;
  double t_train_s;    /* cases, ROM and loads */
  double t_simulate_s; /* the sensors' simulations */
} fleet_synth_stats;

/* Writes a synthetic recording of the case to out_path (atomically, fleet_rec_write). st may
 * be NULL. */
int fleet_synth_write(const char *case_path, int nset, const char *const *sets,
                      const fleet_synth_opts *o, const char *out_path, fleet_synth_stats *st,
                      hb_error *err);

#endif
