/* case — reads a case file (INI, commented examples in cases/) with --set overrides and
 * builds what a solve needs: the imported mesh, the FE problem (materials per part,
 * sources, patch boundary conditions) and the located probes. File format: README.md.
 * Paths in a case are relative to the case file; the output directory is relative to the
 * current directory. Every key is checked: unknown keys and parts without a material are
 * errors naming the file and line. */
#ifndef HOTBOX_CASE_H
#define HOTBOX_CASE_H

#include "core/core.h"
#include "dynamics/dynamics.h"
#include "fem/fem.h"
#include "mesh/mesh.h"

typedef struct case_def case_def;

/* Section families. One case file may hold every command's sections (cases/default.ini
 * does); a command reads its families, checks their keys, and leaves the others alone.
 * Unknown section names are errors for every command. */
enum {
  CASE_SEC_UNKNOWN = 0,
  CASE_SEC_COMMON = 1,   /* [case] */
  CASE_SEC_THERMAL = 2,  /* [solver], [part:*], [patch:*], [pair:*], [material:*], [probe:*] */
  CASE_SEC_DYNAMICS = 4, /* [run], [vehicle], [track], [bearing], [irregularity], [wheel:N],
                          * [flat] */
  CASE_SEC_HEAT = 8,     /* [heat], [transient] */
  CASE_SEC_FLEET = 16    /* [train] (the fleet module: recordings, hotbox synth) */
};
int case_section_kind(const char *section);

/* Loads path, applies nset "section.key=value" overrides, imports the mesh, builds the
 * problem. */
int case_load(const char *path, int nset, const char *const *sets, case_def **cd,
              hb_error *err);
void case_destroy(case_def **cd);

const char *case_name(const case_def *cd);
const char *case_output_dir(const case_def *cd);
const char *case_mesh_path(const case_def *cd);
const mesh *case_mesh(const case_def *cd);
fem_problem *case_problem(case_def *cd);
const fem_steady_opts *case_steady_opts(const case_def *cd);
double case_initial_temp_k(const case_def *cd);
/* Named observation nodes, located in their cells. */
int case_num_probes(const case_def *cd);
const mesh_probe *case_probes(const case_def *cd);
/* Seconds spent importing the mesh. */
double case_import_s(const case_def *cd);

/* ---- operating profiles (profile.c) -------------------------------------------------
 * CSV with the header columns time_s, speed_kmh, ambient_c (any order, other columns
 * allowed and ignored), one row per point, time strictly increasing from 0; speed and
 * ambient linear in time between points, held beyond the last. Errors name file, line and
 * column. Converted to SI (m/s, K) when read. */
typedef struct case_profile case_profile;
int case_profile_read(const char *path, case_profile **p, hb_error *err);
/* A profile of n points given in SI (the same rules as a file's; errors name the point). */
int case_profile_create(int n, const double *t_s, const double *speed_m_s,
                        const double *ambient_k, case_profile **p, hb_error *err);
void case_profile_destroy(case_profile **p);
double case_profile_duration_s(const case_profile *p);
int case_profile_num_points(const case_profile *p);
void case_profile_point(const case_profile *p, int i, double *t_s, double *speed_m_s,
                        double *ambient_k);
/* Not thread-safe (an interpolation accelerator is kept). */
void case_profile_at(const case_profile *p, double t_s, double *speed_m_s, double *ambient_k);

/* ---- dynamics case (dyncase.c) ------------------------------------------------------
 * A dynamics case (cases/dynamics.ini) gives [case] name/output, [run] speed and distances,
 * [vehicle] file = a vehicle INI (loads/vehicles/) whose keys, and then the case's own
 * [vehicle] keys, override dyn_vehicle_params_default, [track], [bearing], [irregularity]
 * and [wheel:0..3]. Keys carry their units (speed_kmh, flat_length_mm, ...) and are
 * converted to SI here; unknown sections and keys are errors naming file and line. */

typedef struct case_dyn {
  char name[128];
  char output[4096];       /* default results/<name> */
  char vehicle_path[4096]; /* the vehicle INI read */
  dyn_model_params model;
  double speed_m_s, distance_m, run_in_m, output_hz; /* output_hz 0: every time step */
  int rollers_box; /* [run] rollers_box: box whose every roller load is written, -1 none */
  int vibration_box; /* [run] vibration_box: the sensor's box of --vibration, -1: fault_box */
  double band_lo_hz, band_hi_hz; /* [run] vibration_band_lo_hz, _hi_hz: the envelope's band */
} case_dyn;

/* Loads path with nset "section.key=value" overrides into cd (checked by dyn_model_create's
 * rules only when the model is created). */
int case_dyn_load(const char *path, int nset, const char *const *sets, case_dyn *cd,
                  hb_error *err);

#endif
