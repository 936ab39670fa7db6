/* core/csv — a CSV file row by row through libcsv (strict mode), with line numbers. */
#include <csv.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/core.h"

typedef struct reader {
  const char *path;
  int line, col, failed, max_cols;
  int physical; /* line is set by the caller per physical line (hb_csv_read_commented) */
  char **fields; /* max_cols buffers of HB_CSV_FIELD_MAX bytes */
  char *store;   /* the memory of those buffers */
  hb_csv_row_fn row;
  void *user;
  hb_error *err;
} reader;

/* The line being parsed, for messages. */
static int reader_line(const reader *r) { return r->physical ? r->line : r->line + 1; }

static void on_field(void *s, size_t len, void *data) {
  reader *r = data;
  if (r->failed) return;
  if (r->col >= r->max_cols) {
    hb_fail(r->err, HB_ERR_PARSE, "%s:%d: more than %d columns", r->path, reader_line(r),
            r->max_cols);
    r->failed = 1;
    return;
  }
  if (len >= HB_CSV_FIELD_MAX) {
    hb_fail(r->err, HB_ERR_PARSE, "%s:%d: column %d longer than %d characters", r->path,
            reader_line(r), r->col + 1, HB_CSV_FIELD_MAX - 1);
    r->failed = 1;
    return;
  }
  memcpy(r->fields[r->col], s ? s : "", s ? len : 0);
  r->fields[r->col][s ? len : 0] = 0;
  r->col++;
}

static void on_row(int c, void *data) {
  (void)c;
  reader *r = data;
  if (r->failed) return;
  if (!r->physical) r->line++;
  int blank = r->col == 1 && r->fields[0][0] == 0;
  if (!blank && r->row(r->line, r->col, (const char *const *)r->fields, r->user, r->err) < 0)
    r->failed = 1;
  r->col = 0;
}

/* Opens path, the field buffers and the parser; on failure everything is released. */
static int reader_open(reader *r, struct csv_parser *csv, FILE **f, hb_error *err) {
  HB_CALL(hb_check_regular_file(r->path, err));
  *f = fopen(r->path, "rb");
  if (!*f) return hb_fail(err, HB_ERR_IO, "%s: cannot open: %s", r->path, strerror(errno));
  r->fields = hb_calloc((size_t)r->max_cols, sizeof *r->fields, err);
  if (r->fields) r->store = hb_calloc((size_t)r->max_cols, HB_CSV_FIELD_MAX, err);
  int rc = r->store ? HB_OK : HB_ERR_MEM;
  for (int i = 0; r->store && i < r->max_cols; i++)
    r->fields[i] = r->store + (size_t)i * HB_CSV_FIELD_MAX;
  if (rc == HB_OK && csv_init(csv, CSV_STRICT | CSV_STRICT_FINI | CSV_APPEND_NULL) != 0)
    rc = hb_fail(err, HB_ERR_MEM, "%s: cannot start the CSV parser", r->path);
  if (rc < 0) {
    fclose(*f);
    free(r->store);
    free(r->fields);
  }
  return rc;
}

/* csv_fini, then releases what reader_open made; returns the status of the read. */
static int reader_close(reader *r, struct csv_parser *csv, FILE *f, int rc, hb_error *err) {
  if (rc == HB_OK && !r->failed && csv_fini(csv, on_field, on_row, r) != 0)
    rc = hb_fail(err, HB_ERR_PARSE, "%s:%d: %s (an unterminated quote?)", r->path,
                 reader_line(r), csv_strerror(csv_error(csv)));
  csv_free(csv);
  fclose(f);
  free(r->store);
  free(r->fields);
  if (rc == HB_OK && r->failed) rc = err->code;
  return rc;
}

int hb_csv_read(const char *path, int max_cols, hb_csv_row_fn row, void *user,
                hb_error *err) {
  reader r = {.path = path, .max_cols = max_cols, .row = row, .user = user, .err = err};
  struct csv_parser csv;
  FILE *f;
  HB_CALL(reader_open(&r, &csv, &f, err));
  int rc = HB_OK;
  char buf[8192];
  size_t got;
  while (!r.failed && (got = fread(buf, 1, sizeof buf, f)) > 0)
    if (csv_parse(&csv, buf, got, on_field, on_row, &r) != got && !r.failed) {
      rc = hb_fail(err, HB_ERR_PARSE, "%s:%d: %s", path, r.line + 1,
                   csv_strerror(csv_error(&csv)));
      break;
    }
  return reader_close(&r, &csv, f, rc, err);
}

/* Strips the line terminator (LF or CRLF) of text, in place. */
static void chomp(char *text, size_t *len) {
  while (*len > 0 && (text[*len - 1] == '\n' || text[*len - 1] == '\r')) text[--*len] = 0;
}

int hb_csv_read_commented(const char *path, int max_cols, hb_csv_comment_fn comment,
                          hb_csv_row_fn row, void *user, hb_error *err) {
  reader r = {.path = path, .max_cols = max_cols, .physical = 1, .row = row, .user = user,
              .err = err};
  struct csv_parser csv;
  FILE *f;
  HB_CALL(reader_open(&r, &csv, &f, err));
  int rc = HB_OK, preamble = 1;
  char *buf = NULL;
  size_t cap = 0;
  ssize_t got;
  while (rc == HB_OK && !r.failed && (got = getline(&buf, &cap, f)) > 0) {
    char *s = buf;
    size_t len = (size_t)got;
    r.line++;
    if (r.line == 1 && len >= 3 && !memcmp(s, "\xEF\xBB\xBF", 3)) s += 3, len -= 3; /* BOM */
    if (preamble && s[0] == '#') {
      chomp(s, &len);
      if (strlen(s) != len)
        rc = hb_fail(err, HB_ERR_PARSE, "%s:%d: a NUL byte in a comment line", path, r.line);
      else if (comment)
        rc = comment(r.line, s, user, err);
      continue;
    }
    if (preamble && strspn(s, " \t\r\n") == len) continue; /* blank lines around comments */
    preamble = 0;
    if (csv_parse(&csv, s, len, on_field, on_row, &r) != len && !r.failed)
      rc = hb_fail(err, HB_ERR_PARSE, "%s:%d: %s", path, r.line, csv_strerror(csv_error(&csv)));
  }
  if (rc == HB_OK && ferror(f))
    rc = hb_fail(err, HB_ERR_IO, "%s:%d: read error: %s", path, r.line + 1, strerror(errno));
  free(buf);
  return reader_close(&r, &csv, f, rc, err);
}

int hb_parse_double(const char *s, double *out) {
  s += strspn(s, " \t");
  size_t n = strlen(s);
  if (n == 0 || strspn(s, "0123456789+-.eE") != n)
    return HB_ERR_PARSE; /* decimal only: strtod would read 0x12C as 300 */
  char *end;
  errno = 0;
  *out = strtod(s, &end);
  return end == s + n && !errno && isfinite(*out) ? HB_OK : HB_ERR_PARSE;
}
