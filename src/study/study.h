/* study — sweeps of a coupled case over a grid of varied keys (`hotbox study`): each grid
 * point is a case (the base case with its --set overrides and one value of every varied
 * key), run steady (optionally with the friction band) or over an operating profile.
 * Cases share one loaded case (mesh, FE pattern, symbolic analysis) and the dynamics cache;
 * a steady case starts from the saved field of its predecessor, the case nearest in the
 * varied keys among those ordered before it (a fixed tree, so results do not depend on the
 * schedule). Every finished case is kept in DIR/cases/<id>/ (renamed into place when
 * complete); a rerun of the same command skips them. Cases run in worker processes
 * (--jobs) or on MPI ranks (built with HOTBOX_MPI); the coordinator writes DIR/study.csv,
 * DIR/study.json and DIR/plots/ after every case. */
#ifndef HOTBOX_STUDY_H
#define HOTBOX_STUDY_H

#include <signal.h>

#include "core/core.h"

#define STUDY_MAX_KEYS 8
#define STUDY_MAX_CASES_UNFORCED 10000

/* One varied key: "section.key" and its values (strings as given or formatted). */
typedef struct study_key {
  char key[128];
  int n;
  char **values;
  int fixes_model; /* a value change needs its own run_case_load (run_case_key_fixes_model) */
} study_key;

typedef struct study_spec study_spec;

/* Parses nvary "KEY=SPEC" (SPEC: "a,b,c" or "start:step:end", end included to 1e-9 of the
 * step) into a grid; errors name the --vary argument: no '=', an empty value or list, a
 * range that is not three numbers, a step <= 0, end < start, a repeated key, more than
 * STUDY_MAX_KEYS keys, more than STUDY_MAX_CASES_UNFORCED cases without force. */
int study_spec_parse(int nvary, const char *const *vary, int force, study_spec **s,
                     hb_error *err);
void study_spec_destroy(study_spec **s);
int study_spec_num_keys(const study_spec *s);
const study_key *study_spec_key(const study_spec *s, int k);
int study_spec_num_cases(const study_spec *s);
/* Grid index of case c in key k (the first key varies slowest). */
int study_spec_index(const study_spec *s, int c, int k);
/* Position of case c in the run order (coarse to fine over every key: the middle value,
 * then the quarter points, ...) and its predecessor: the case nearest in the varied keys
 * (normalised index distance) among those before it in that order with the same values of
 * the keys that fix the model; -1 for none (a cold start). */
int study_spec_order(const study_spec *s, int rank);
/* The values of the model-fixing keys of case c as one number: cases of equal group share a
 * loaded case and may warm-start one another. */
long study_spec_group(const study_spec *s, int c);
int study_spec_predecessor(const study_spec *s, int c);

typedef struct study_opts {
  const char *case_path;
  int nset;
  const char *const *sets; /* base overrides, "section.key=value" */
  const char *profile;     /* NULL: steady; else a transient per case over this CSV */
  int band;                /* steady: the low / high friction band too */
  int jobs;                /* worker processes on this machine (>= 1) */
  int quiet;
  const char *out;         /* the study directory */
  /* set (by the caller's SIGINT handler) to stop: running cases are abandoned, finished ones
   * kept */
  volatile sig_atomic_t *interrupted;
} study_opts;

/* Runs every unfinished case of s. *n_failed receives the failed cases. Returns HB_OK (also
 * when cases failed), HB_ERR_INTERRUPT after Ctrl-C (finished cases and the outputs so far
 * are kept), or an error before any case ran (bad case, bad values, a directory holding a
 * different study). Under mpirun (with HOTBOX_MPI) the cases are spread over the ranks and
 * rank 0 writes the outputs; *is_root is 0 on the other ranks. */
int study_run(const study_spec *s, const study_opts *o, int *n_failed, int *is_root,
              hb_error *err);

/* 1 when built with MPI (HOTBOX_MPI). */
int study_mpi_available(void);

#endif
