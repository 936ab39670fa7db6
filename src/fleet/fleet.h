/* fleet — a train in service: its recordings (axle-box temperatures logged once a minute,
 * fleet_rec.c), the train of motor and trailer cars whose every sensor is simulated through the
 * case's reduced-order model (fleet_train.c), and synthetic recordings made from that model
 * (fleet_synth.c, `hotbox synth`). SI inside: time in s, speed in m/s, temperatures in K. */
#ifndef HOTBOX_FLEET_H
#define HOTBOX_FLEET_H

#include <stdio.h>

#include "core/core.h"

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

#endif
