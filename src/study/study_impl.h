/* study_impl.h — internal to src/study. */
#ifndef HOTBOX_STUDY_IMPL_H
#define HOTBOX_STUDY_IMPL_H

#include <signal.h>
#include <stdarg.h>

#include "case/case.h"
#include "run/run.h"
#include "study/study.h"

#define STUDY_SETS_MAX 600 /* base --set overrides + varied keys */

/* A case's state in the coordinator; what a worker reports. */
enum { STUDY_TODO = 0, STUDY_RUNNING = 1, STUDY_DONE = 2, STUDY_FAILED = 3, STUDY_INTERRUPTED = 4 };

typedef struct study_ctx study_ctx;
struct study_ctx {
  const study_spec *s;
  const study_opts *o;
  char dir[4096];
  int width; /* digits of a case id */
  /* worker: the shared case, its group (values of the model-fixing keys), the profile */
  run_case *rc;
  long group;
  case_profile *prof;
  /* called from a worker's progress (MPI rank 0 serves the other ranks meanwhile) */
  void (*service)(study_ctx *x);
  void *mpi;
  hb_lock lock; /* the coordinator's lock on dir, for the whole study (forked workers share it) */
};

/* A growing string (printf appends; oom set when memory ran out). */
typedef struct strbuf {
  char *s;
  size_t len, cap;
  int oom;
} strbuf;
void study_sb_printf(strbuf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* study_case.c */
void study_case_id(const study_ctx *x, int c, char *buf, size_t n);
void study_case_path(const study_ctx *x, int c, const char *suffix, char *buf, size_t n);
int study_case_sets(const study_ctx *x, int c, const char **sets, char (*buf)[512]);
/* Runs case c into DIR/cases/<id>/: STUDY_DONE, STUDY_FAILED (DIR/cases/<id>.failed holds
 * the message) or STUDY_INTERRUPTED. */
int study_case_run(study_ctx *x, int c);
/* Loads the case of c (mesh, problem, pattern, symbolic analysis) without running it. */
int study_case_prepare(study_ctx *x, int c, hb_error *err);
int study_rm_rf(const char *path);
/* DIR/cases/<id>.failed holding msg (atomically). */
int study_case_write_failed(const study_ctx *x, int c, const char *msg);
/* The study directory and the width of case ids (at least 3 digits) from the options. */
void study_ctx_init(study_ctx *x);

#endif
