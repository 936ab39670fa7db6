/* core/cfg — INI files through libinih, with origins for messages and --set overrides. */
#include "core/core.h"

#include <errno.h>
#include <ini.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct cfg_entry {
  char *section, *key, *value;
  char where[64];
  int used;
} cfg_entry;

struct hb_cfg {
  char name[1024];
  char dir[1024];
  int n, cap;
  cfg_entry *e;
  int line;          /* current line while parsing */
  int indented;      /* the current line starts with a blank */
  int too_long_line; /* first line longer than inih's buffer */
  hb_error *err;     /* first error raised inside a handler */
  int failed;
};

static char *dup_str(const char *s) {
  size_t n = strlen(s) + 1;
  char *d = malloc(n);
  if (d) memcpy(d, s, n);
  return d;
}

static cfg_entry *find(const hb_cfg *c, const char *section, const char *key) {
  for (int i = c->n - 1; i >= 0; i--)
    if (strcmp(c->e[i].section, section) == 0 && strcmp(c->e[i].key, key) == 0) return &c->e[i];
  return NULL;
}

/* Insert or replace section.key = value, recording where it came from. */
static int put(hb_cfg *c, const char *section, const char *key, const char *value,
               const char *where, hb_error *err) {
  cfg_entry *old = find(c, section, key);
  char *v = dup_str(value);
  if (!v) return hb_fail(err, HB_ERR_MEM, "out of memory");
  if (old) {
    free(old->value);
    old->value = v;
    snprintf(old->where, sizeof old->where, "%s", where);
    return HB_OK;
  }
  if (c->n == c->cap) {
    int cap = c->cap ? 2 * c->cap : 32;
    cfg_entry *e = realloc(c->e, (size_t)cap * sizeof *e);
    if (!e) {
      free(v);
      return hb_fail(err, HB_ERR_MEM, "out of memory");
    }
    c->e = e;
    c->cap = cap;
  }
  cfg_entry *e = &c->e[c->n];
  e->section = dup_str(section);
  e->key = dup_str(key);
  e->value = v;
  e->used = 0;
  snprintf(e->where, sizeof e->where, "%s", where);
  if (!e->section || !e->key) {
    free(e->section);
    free(e->key);
    free(v);
    return hb_fail(err, HB_ERR_MEM, "out of memory");
  }
  c->n++;
  return HB_OK;
}

static int on_entry(void *user, const char *section, const char *key, const char *value) {
  hb_cfg *c = user;
  if (c->failed) return 0;
  const char *sec = section[0] ? section : "case";
  char where[64];
  snprintf(where, sizeof where, "line %d", c->line);
  cfg_entry *dup = find(c, sec, key);
  if (dup && c->indented && dup == &c->e[c->n - 1]) {
    /* inih reads an indented line after a key as a continuation of that key's value */
    hb_fail(c->err, HB_ERR_PARSE,
            "%s:%d: an indented line (read as a continuation of [%s] %s, %s): start keys "
            "at the beginning of the line", c->name, c->line, sec, key, dup->where);
    c->failed = 1;
    return 0;
  }
  if (dup) {
    hb_fail(c->err, HB_ERR_PARSE, "%s:%d: [%s] %s given twice (first at %s)", c->name, c->line,
            sec, key, dup->where);
    c->failed = 1;
    return 0;
  }
  if (put(c, sec, key, value, where, c->err) < 0) {
    c->failed = 1;
    return 0;
  }
  return 1;
}

typedef struct line_reader {
  hb_cfg *c;
  const char *text; /* string source */
  FILE *f;          /* file source */
} line_reader;

/* fgets-like reader that counts lines and notices lines longer than inih's buffer. */
static char *read_line(char *str, int num, void *stream) {
  line_reader *r = stream;
  char *got;
  if (r->f) {
    got = fgets(str, num, r->f);
  } else {
    if (!*r->text) return NULL;
    int i = 0;
    while (i < num - 1 && r->text[i] && r->text[i] != '\n') i++;
    if (r->text[i] == '\n' && i < num - 1) i++;
    memcpy(str, r->text, (size_t)i);
    str[i] = 0;
    r->text += i;
    got = str;
  }
  if (!got) return NULL;
  size_t len = strlen(str);
  int complete = len > 0 && str[len - 1] == '\n';
  if (!complete && (r->f ? !feof(r->f) : *r->text != 0) && !r->c->too_long_line)
    r->c->too_long_line = r->c->line + 1;
  if (complete || (r->f ? feof(r->f) : *r->text == 0)) r->c->line++;
  r->c->indented = str[0] == ' ' || str[0] == '\t';
  return got;
}

static void set_dir(hb_cfg *c, const char *path) {
  const char *slash = strrchr(path, '/');
  if (!slash)
    snprintf(c->dir, sizeof c->dir, ".");
  else if (slash == path)
    snprintf(c->dir, sizeof c->dir, "/");
  else
    snprintf(c->dir, sizeof c->dir, "%.*s", (int)(slash - path), path);
}

static int parse(hb_cfg *c, line_reader *r, hb_error *err) {
  c->err = err;
  c->line = 0;
  int bad = ini_parse_stream(read_line, r, on_entry, c);
  if (c->failed) return err->code;
  if (c->too_long_line)
    return hb_fail(err, HB_ERR_PARSE, "%s:%d: line longer than %d characters", c->name,
                   c->too_long_line, INI_MAX_LINE - 2);
  if (bad > 0)
    return hb_fail(err, HB_ERR_PARSE,
                   "%s:%d: cannot parse: expected '[section]', 'key = value' or a comment",
                   c->name, bad);
  if (bad < 0) return hb_fail(err, HB_ERR_MEM, "%s: out of memory while parsing", c->name);
  return HB_OK;
}

static int load(const char *name, FILE *f, const char *text, hb_cfg **out, hb_error *err) {
  hb_cfg *c = hb_calloc(1, sizeof *c, err);
  if (!c) return HB_ERR_MEM;
  snprintf(c->name, sizeof c->name, "%s", name);
  if (f) set_dir(c, name); else snprintf(c->dir, sizeof c->dir, ".");
  line_reader r = {c, text, f};
  int rc = parse(c, &r, err);
  if (rc < 0) {
    hb_cfg_destroy(&c);
    return rc;
  }
  *out = c;
  return HB_OK;
}

int hb_cfg_load(const char *path, hb_cfg **out, hb_error *err) {
  *out = NULL;
  HB_CALL(hb_check_regular_file(path, err));
  FILE *f = fopen(path, "r");
  if (!f) return hb_fail(err, HB_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
  int rc = load(path, f, NULL, out, err);
  fclose(f);
  return rc;
}

int hb_cfg_load_string(const char *text, const char *name, hb_cfg **out, hb_error *err) {
  *out = NULL;
  return load(name, NULL, text, out, err);
}

void hb_cfg_destroy(hb_cfg **c) {
  if (!c || !*c) return;
  for (int i = 0; i < (*c)->n; i++) {
    free((*c)->e[i].section);
    free((*c)->e[i].key);
    free((*c)->e[i].value);
  }
  free((*c)->e);
  free(*c);
  *c = NULL;
}

static void trim(char *s) {
  size_t n = strlen(s);
  while (n && (s[n - 1] == ' ' || s[n - 1] == '\t')) s[--n] = 0;
  size_t i = 0;
  while (s[i] == ' ' || s[i] == '\t') i++;
  memmove(s, s + i, n - i + 1);
}

int hb_cfg_set(hb_cfg *c, const char *assignment, hb_error *err) {
  char buf[1024];
  if (strlen(assignment) >= sizeof buf)
    return hb_fail(err, HB_ERR_VALUE, "--set %.40s...: too long", assignment);
  snprintf(buf, sizeof buf, "%s", assignment);
  char *eq = strchr(buf, '=');
  if (!eq || eq == buf)
    return hb_fail(err, HB_ERR_VALUE, "--set %s: expected section.key=value", assignment);
  *eq = 0;
  char def_section[] = "case";
  char *value = eq + 1, *dot = strrchr(buf, '.'), *section = def_section, *key = buf;
  if (dot) {
    *dot = 0;
    section = buf;
    key = dot + 1;
  }
  trim(section);
  trim(key);
  trim(value);
  if (!*section || !*key)
    return hb_fail(err, HB_ERR_VALUE, "--set %s: expected section.key=value", assignment);
  return put(c, section, key, value, "--set", err);
}

const char *hb_cfg_dir(const hb_cfg *c) { return c->dir; }
const char *hb_cfg_name(const hb_cfg *c) { return c->name; }

int hb_cfg_num_sections(const hb_cfg *c) {
  int n = 0;
  for (int i = 0; i < c->n; i++) {
    int seen = 0;
    for (int j = 0; j < i && !seen; j++) seen = strcmp(c->e[j].section, c->e[i].section) == 0;
    n += !seen;
  }
  return n;
}

const char *hb_cfg_section(const hb_cfg *c, int k) {
  int n = 0;
  for (int i = 0; i < c->n; i++) {
    int seen = 0;
    for (int j = 0; j < i && !seen; j++) seen = strcmp(c->e[j].section, c->e[i].section) == 0;
    if (!seen && n++ == k) return c->e[i].section;
  }
  return NULL;
}

int hb_cfg_has_section(const hb_cfg *c, const char *section) {
  for (int i = 0; i < c->n; i++)
    if (strcmp(c->e[i].section, section) == 0) return 1;
  return 0;
}

const char *hb_cfg_get(hb_cfg *c, const char *section, const char *key) {
  cfg_entry *e = find(c, section, key);
  if (!e) return NULL;
  e->used = 1;
  return e->value;
}

const char *hb_cfg_where(const hb_cfg *c, const char *section, const char *key) {
  cfg_entry *e = find(c, section, key);
  return e ? e->where : "?";
}

/* "case.ini:12: [patch:x] h_w_m2k" or "--set patch:x.h_w_m2k" */
void hb_cfg_origin(const hb_cfg *c, const char *section, const char *key, char *buf,
                   size_t n) {
  const char *w = hb_cfg_where(c, section, key);
  if (strncmp(w, "line ", 5) == 0)
    snprintf(buf, n, "%s:%s: [%s] %s", c->name, w + 5, section, key);
  else
    snprintf(buf, n, "%s: --set %s.%s", c->name, section, key);
}

static int missing(hb_cfg *c, const char *section, const char *key, hb_error *err) {
  return hb_fail(err, HB_ERR_VALUE, "%s: [%s] %s is required but missing", c->name, section,
                 key);
}

int hb_cfg_double(hb_cfg *c, const char *section, const char *key, int required, double def,
                  double lo, double hi, double *out, hb_error *err) {
  const char *v = hb_cfg_get(c, section, key);
  if (!v) {
    if (required) return missing(c, section, key, err);
    *out = def;
    return HB_OK;
  }
  double d;
  char where[1200];
  hb_cfg_origin(c, section, key, where, sizeof where);
  if (hb_parse_double(v, &d) < 0)
    return hb_fail(err, HB_ERR_PARSE, "%s: expected a number, got '%s'%s", where, v,
                   strpbrk(v, "xX") ? " (numbers are decimal)" : "");
  if (d < lo || d > hi)
    return hb_fail(err, HB_ERR_VALUE, "%s = %g is out of range [%g, %g]", where, d, lo, hi);
  *out = d;
  return HB_OK;
}

int hb_cfg_int(hb_cfg *c, const char *section, const char *key, int required, long def,
               long lo, long hi, long *out, hb_error *err) {
  const char *v = hb_cfg_get(c, section, key);
  if (!v) {
    if (required) return missing(c, section, key, err);
    *out = def;
    return HB_OK;
  }
  char *end;
  errno = 0;
  long d = strtol(v, &end, 10);
  while (*end == ' ' || *end == '\t') end++;
  char where[1200];
  hb_cfg_origin(c, section, key, where, sizeof where);
  if (end == v || *end || errno == ERANGE)
    return hb_fail(err, HB_ERR_PARSE, "%s: expected an integer, got '%s'", where, v);
  if (d < lo || d > hi)
    return hb_fail(err, HB_ERR_VALUE, "%s = %ld is out of range [%ld, %ld]", where, d, lo, hi);
  *out = d;
  return HB_OK;
}

int hb_cfg_string(hb_cfg *c, const char *section, const char *key, int required,
                  const char *def, const char **out, hb_error *err) {
  const char *v = hb_cfg_get(c, section, key);
  if (!v) {
    if (required) return missing(c, section, key, err);
    *out = def;
    return HB_OK;
  }
  if (!*v) {
    char where[1200];
    hb_cfg_origin(c, section, key, where, sizeof where);
    return hb_fail(err, HB_ERR_VALUE, "%s: empty value", where);
  }
  *out = v;
  return HB_OK;
}

int hb_cfg_check_unused_if(const hb_cfg *c, int (*checked)(const char *section),
                           hb_error *err) {
  for (int i = 0; i < c->n; i++) {
    if (c->e[i].used || (checked && !checked(c->e[i].section))) continue;
    char where[1200];
    hb_cfg_origin(c, c->e[i].section, c->e[i].key, where, sizeof where);
    return hb_fail(err, HB_ERR_VALUE, "%s: unknown key (misspelt, or not used by this section)",
                   where);
  }
  return HB_OK;
}

int hb_cfg_check_unused(const hb_cfg *c, hb_error *err) {
  return hb_cfg_check_unused_if(c, NULL, err);
}

int hb_path_join(const char *dir, const char *rel, char *out, size_t size, hb_error *err) {
  int n = rel[0] == '/' || !dir || !*dir ? snprintf(out, size, "%s", rel)
                                         : snprintf(out, size, "%s/%s", dir, rel);
  if (n < 0 || (size_t)n >= size) return hb_fail(err, HB_ERR_VALUE, "path too long: %s", rel);
  return HB_OK;
}
