/* core — errors with messages, atomic output files, small numeric helpers.
 *
 * Every fallible hotbox call returns an int status: HB_OK (0) or a negative
 * HB_ERR_* code, and fills an hb_error the caller owns with a message that
 * can be printed as is (file, line or field, what was expected). */
#ifndef HOTBOX_CORE_H
#define HOTBOX_CORE_H

#include <stdint.h>
#include <stdio.h>

/* One index type for nodes, cells and sparse matrices: CHOLMOD's cholmod_l_* (int64). */
typedef int64_t hb_int;

enum {
  HB_OK = 0,
  HB_ERR_IO = -1,      /* file cannot be opened, read or written */
  HB_ERR_PARSE = -2,   /* malformed input text */
  HB_ERR_MESH = -3,    /* invalid mesh (topology, geometry) */
  HB_ERR_VALUE = -4,   /* a value out of range or inconsistent */
  HB_ERR_MEM = -5,     /* out of memory */
  HB_ERR_NUMERIC = -6, /* numerical failure (not positive definite, NaN) */
  HB_ERR_LIB = -7,     /* a dependency reported an error */
  HB_ERR_INTERRUPT = -8 /* the user interrupted the run */
};

typedef struct hb_error {
  int code;
  char msg[2048];
} hb_error;

/* Set err (may be NULL) to code and a printf-formatted message; returns code. */
int hb_fail(hb_error *err, int code, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

/* Prefix the message already in err with "prefix: " (keeps the code); returns err->code. */
int hb_error_prefix(hb_error *err, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* Return the status of expr from the calling function when it is an error. */
#define HB_CALL(expr)                                                                              \
  do {                                                                                             \
    int hb_rc_ = (expr);                                                                           \
    if (hb_rc_ < 0) return hb_rc_;                                                                 \
  } while (0)

/* Jump to label `done` with rc set when expr fails (for functions that free on exit). */
#define HB_TRY(expr)                                                                               \
  do {                                                                                             \
    rc = (expr);                                                                                   \
    if (rc < 0) goto done;                                                                         \
  } while (0)

/* calloc that reports failure through err; n*size overflow is checked. */
void *hb_calloc(size_t n, size_t size, hb_error *err);
/* Processors online (sysconf), at least 1. */
int hb_num_cpus(void);
/* A copy of the string s (free with free), NULL with HB_ERR_MEM in err on failure. */
char *hb_strdup(const char *s, hb_error *err);
/* realloc to n*size bytes; on failure the old block stays valid and NULL is returned. */
void *hb_realloc(void *p, size_t n, size_t size, hb_error *err);
/* Grows the array *p (elements of size bytes, capacity *cap) to hold at least need elements,
 * doubling the capacity (from 16); keeps the contents. */
int hb_grow(void **p, hb_int *cap, hb_int need, size_t size, hb_error *err);

/* Atomic output: writes go to PATH.tmp.<pid>; hb_out_commit renames it to PATH,
 * hb_out_abort removes it. A file is never left half-written under its final name. */
typedef struct hb_out {
  FILE *f;
  char path[4096];
  char tmp[4200];
} hb_out;
int hb_out_open(hb_out *o, const char *path, hb_error *err);
int hb_out_commit(hb_out *o, hb_error *err);
void hb_out_abort(hb_out *o);

/* HB_OK when path names a regular file (symbolic links followed); else HB_ERR_IO with a
 * message naming it: missing, "is a directory", or not a regular file (a FIFO, a device such
 * as /dev/zero, a socket). Every reader calls it before opening its input. */
int hb_check_regular_file(const char *path, hb_error *err);

/* HB_OK when name can be one path component of an output (a case name): non-empty, at most
 * 128 bytes, no '/', not starting with '.', no control characters; else HB_ERR_VALUE with
 * "where: " before the message. */
int hb_check_name(const char *name, const char *where, hb_error *err);

/* mkdir -p; ok if it exists. */
int hb_mkdir_p(const char *dir, hb_error *err);

/* fsync of a stdio stream after fflush (durable before a rename or a checkpoint). */
int hb_file_sync(FILE *f, const char *path, hb_error *err);

/* An advisory lock (flock) on a file, released by hb_lock_release or when the process ends
 * (also by SIGKILL: no stale locks). fd -1: not held. */
typedef struct hb_lock {
  int fd;
  char path[4200]; /* the lock file, removed at release */
} hb_lock;
#define HB_LOCK_NONE ((hb_lock){-1, {0}})
/* The output directory's lock for the whole of a command that writes DIR: DIR is created
 * (an empty name is an error), DIR/.lock opened and locked without waiting; when another
 * process holds it: HB_ERR_IO "DIR: another hotbox is writing this directory ...". Then
 * leftovers of a killed run are removed: PATH.tmp.<pid> files (hb_out) of a pid no longer
 * alive, in DIR and in its direct subdirectories. The .lock file is removed at release,
 * while still locked; a process that meanwhile locked the removed file finds that the path
 * no longer names what it holds and takes the lock again, so a lock file is held by one
 * process at a time and none is left behind. */
int hb_lock_dir(hb_lock *l, const char *dir, hb_error *err);
/* An exclusive lock on path (created), waiting for it when another process holds it. */
int hb_lock_wait(hb_lock *l, const char *path, hb_error *err);
/* Removes the lock file and drops the lock; accepts a lock not held; sets fd to -1. */
void hb_lock_release(hb_lock *l);

/* 64-bit FNV-1a of n bytes continuing from h (start: HB_FNV_OFFSET), for cache keys. */
#define HB_FNV_OFFSET 0xcbf29ce484222325ULL
uint64_t hb_fnv1a(uint64_t h, const void *data, size_t n);
/* The same over the bytes of a file (HB_ERR_IO when it cannot be read). */
int hb_fnv1a_file(uint64_t *h, const char *path, hb_error *err);

/* Wall-clock seconds (monotonic). */
double hb_time_s(void);

/* fn(a) and fn(b) side by side, b on a second thread (both on this one, in turn, when a
 * thread cannot be made); returns when both are done. */
void hb_run_pair(void *(*fn)(void *), void *a, void *b);

/* Peak resident set size of this process in bytes (0 if unknown). */
long hb_peak_rss_bytes(void);

/* An AVX2/FMA clone of a hot function where the CPU has it, chosen at load time (GCC function
 * multiversioning; the same arithmetic in both: C11 mode, no FMA contraction). Not under
 * ThreadSanitizer, which instruments the clone's resolver: it runs before TSan's runtime is
 * up and crashes the program at load. */
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__SANITIZE_THREAD__)
#define HB_HOT_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define HB_HOT_CLONES
#endif

#define HB_PI 3.14159265358979323846
#define HB_KELVIN_OFFSET 273.15
#define HB_STEFAN_BOLTZMANN 5.670374419e-8 /* W m^-2 K^-4, CODATA 2018 */
/* Roller-load azimuth bins about the axle, bin b = [b, b + 1) 360/HB_AZIMUTH_BINS deg from
 * the top: the dynamics' bin means, the heat split's weights and the flux map's bins are
 * arrays of this length, copied between the modules. */
#define HB_AZIMUTH_BINS 36

/* ---- CSV (csv.c, libcsv strict mode) ------------------------------------------------
 * hb_csv_read calls row() for every non-blank row with its 1-based line number and fields
 * (NUL-terminated, at most HB_CSV_FIELD_MAX - 1 characters, at most max_cols per row);
 * row() returns HB_OK or an error it has set (which stops the read). Malformed CSV, a row
 * with too many columns and an over-long field are errors naming file and line. */
#define HB_CSV_FIELD_MAX 256
typedef int (*hb_csv_row_fn)(int line, int ncols, const char *const *fields, void *user,
                             hb_error *err);
int hb_csv_read(const char *path, int max_cols, hb_csv_row_fn row, void *user, hb_error *err);
/* hb_csv_read for files with a commented preamble, fed to libcsv line by line: lines
 * starting with '#' before the first row go unparsed (commas and quotes in them are text) to
 * comment() with their line number and text without the line end (NULL comment: skipped);
 * blank lines there are skipped; a UTF-8 byte-order mark is dropped. The line numbers given
 * to row() are physical lines of the file (blank and comment lines counted; a row continued
 * by a quoted newline gets the line it ends on). comment() returns HB_OK or an error it has
 * set (which stops the read). */
typedef int (*hb_csv_comment_fn)(int line, const char *text, void *user, hb_error *err);
int hb_csv_read_commented(const char *path, int max_cols, hb_csv_comment_fn comment,
                          hb_csv_row_fn row, void *user, hb_error *err);
/* The whole of s as a finite decimal double (digits, sign, '.', exponent: no hex, inf or
 * nan; leading blanks allowed): HB_OK, else HB_ERR_PARSE (no message set). */
int hb_parse_double(const char *s, double *out);

/* ---- configuration files (INI, read with libinih) ------------------------------------
 * A cfg is the key/value content of one INI file plus `--set section.key=value`
 * overrides, each value remembering where it came from (file:line or --set) so that errors
 * name it. Keys read through hb_cfg_get* are marked used; hb_cfg_check_unused reports
 * the first key nobody read (a typo) as an error. Keys before any section belong to
 * section "case"; `--set key=value` without a dot also means [case]. */
typedef struct hb_cfg hb_cfg;
int hb_cfg_load(const char *path, hb_cfg **c, hb_error *err);
/* Parse INI text held in memory; name is used in messages. */
int hb_cfg_load_string(const char *text, const char *name, hb_cfg **c, hb_error *err);
void hb_cfg_destroy(hb_cfg **c);
/* Apply "section.key=value" (the last '.' before '=' splits section from key). */
int hb_cfg_set(hb_cfg *c, const char *assignment, hb_error *err);
/* Directory of the file (for resolving relative paths), "." for strings. */
const char *hb_cfg_dir(const hb_cfg *c);
const char *hb_cfg_name(const hb_cfg *c);
/* Distinct section names in order of first appearance. */
int hb_cfg_num_sections(const hb_cfg *c);
const char *hb_cfg_section(const hb_cfg *c, int i);
int hb_cfg_has_section(const hb_cfg *c, const char *section);
/* Raw value (NULL if absent); marks the key used. */
const char *hb_cfg_get(hb_cfg *c, const char *section, const char *key);
/* "file:line" or "--set" of a key, for messages ("?" if absent). */
const char *hb_cfg_where(const hb_cfg *c, const char *section, const char *key);
/* "file:12: [section] key" (or "file: --set section.key") into buf, for messages. */
void hb_cfg_origin(const hb_cfg *c, const char *section, const char *key, char *buf, size_t n);
/* Typed getters: absent -> def (or an error when required); present but malformed or
 * outside [lo, hi] -> an error naming file, line, section and key. */
int hb_cfg_double(hb_cfg *c, const char *section, const char *key, int required, double def,
                  double lo, double hi, double *out, hb_error *err);
int hb_cfg_int(hb_cfg *c, const char *section, const char *key, int required, long def,
               long lo, long hi, long *out, hb_error *err);
int hb_cfg_string(hb_cfg *c, const char *section, const char *key, int required,
                  const char *def, const char **out, hb_error *err);
/* Error for the first key that was never read (names its file, line, section). */
int hb_cfg_check_unused(const hb_cfg *c, hb_error *err);
/* The same, only for keys of sections where checked(section) is non-zero (the sections one
 * command reads, when a case file also holds other commands' sections). NULL: all. */
int hb_cfg_check_unused_if(const hb_cfg *c, int (*checked)(const char *section),
                           hb_error *err);
/* Join dir and a relative path into out (absolute paths are kept). */
int hb_path_join(const char *dir, const char *rel, char *out, size_t size, hb_error *err);
#endif
