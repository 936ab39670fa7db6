/* mesh/read_inp — the mesh of a CalculiX / Abaqus input deck (.inp), read by hand (no C
 * library reads the format).
 *
 * Read: *NODE (NSET=), *ELEMENT (TYPE=, ELSET=), *ELSET (ELSET=, GENERATE), *NSET (NSET=,
 * GENERATE) and *SURFACE (NAME=, TYPE=ELEMENT | NODE); every other keyword and its data lines
 * are skipped (materials, steps, loads), except *PART, *INSTANCE, *ASSEMBLY, *INCLUDE and
 * *NSET with ELSET=, which fail with a message (their meshes would be read wrongly). Keywords and parameters are case-insensitive, set
 * names are compared case-insensitively and keep the spelling of their first definition. A
 * line starting with `**` is a comment; blank lines are skipped; a keyword line ending in a
 * comma goes on on the next line. Data lines are comma-separated; an element's node list may
 * go on over further lines (what a 20-node element needs). Fortran exponents (1.5D-3) are read.
 *
 * Elements: the 8-node hexahedra C3D8, C3D8R, C3D8I, C3D8H, C3D8RH, DC3D8. Their node order is
 * VTK_HEXAHEDRON's: nodes 1-4 the face zeta = -1 counter-clockwise seen from +zeta, nodes 5-8
 * above them (Abaqus Analysis User's Guide, "Three-dimensional solid element library";
 * CalculiX 2.20 manual, sec. 6.2.1). Second-order hexahedra (C3D20, C3D20R, C3D20H, C3D20RH,
 * DC3D20) are refused with a message: taking their corners only would silently straighten
 * curved edges and drop nodes the deck's loads may name; convert to first order in the mesher.
 * Every other type (tetrahedra, wedges, shells, beams) is refused, naming type and line.
 *
 * Parts: an element's part is the ELSET= of its *ELEMENT block; an element without one goes to
 * the first *ELSET (in file order) that holds it, else to part `default`. Parts are numbered in
 * the order their sets are first defined. Nodes and cells are numbered in the order of their
 * ids (ids may be sparse and in any order); nodes no element uses are left out.
 *
 * Surfaces, in the order of their definitions:
 * - *SURFACE, TYPE=ELEMENT (the default): lines `element id or ELSET name, Sk`. The faces of
 *   C3D8 (same references): S1 1-2-3-4, S2 5-8-7-6, S3 1-5-6-2, S4 2-6-7-3, S5 3-7-8-4,
 *   S6 4-8-5-1, i.e. hotbox's local faces (mesh.h) 4, 5, 2, 1, 3, 0 (same node sets).
 * - *NSET and *SURFACE, TYPE=NODE (lines: node ids or NSET names): the boundary cell faces (a
 *   face of one cell only; an interface between parts that share nodes is not one) whose 4
 *   nodes are all in the set. A node set that holds no such face (points for a boundary
 *   condition) makes no surface. NSET= on *NODE (usually "all nodes") is a set other sets may
 *   name, never a surface; an *NSET named like a *SURFACE is left out.
 * A face listed twice in one surface counts once. Errors name file and line and say what was
 * expected there. */
#include "mesh/mesh_impl.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

#define MAX_TOK 64
#define NAME_MAX_LEN 80 /* Abaqus: labels of up to 80 characters */

/* Abaqus / CalculiX face Sk of C3D8 -> hotbox local face (MESH_HEX_FACE), by node set. */
static const int INP_FACE[6] = {4, 5, 2, 1, 3, 0};

static const char *const HEX8_TYPES[] = {"C3D8", "C3D8R", "C3D8I", "C3D8H", "C3D8RH", "DC3D8"};
static const char *const HEX20_TYPES[] = {"C3D20", "C3D20R", "C3D20H", "C3D20RH", "DC3D20"};

enum { SET_ELEM, SET_NODE, SET_SURF_ELEM, SET_SURF_NODE };
enum { KW_SKIP, KW_NODE, KW_ELEMENT, KW_ELSET, KW_NSET, KW_SURFACE };

typedef struct inp_node {
  long long id, line;
  double x[3];
} inp_node;

typedef struct inp_elem {
  long long id, line;
  long long node[8]; /* node ids; after link_nodes: indices into the sorted nodes */
  int set;           /* ELSET= of its *ELEMENT block, or -1 */
} inp_elem;

typedef struct inp_item { /* ids first..last by step, or (ref >= 0) all of set ref */
  long long first, last, step, line;
  int ref;
  int face; /* element surfaces: hotbox local face */
} inp_item;

typedef struct inp_set {
  char name[NAME_MAX_LEN + 1];
  int kind;
  int on_node; /* NSET= of a *NODE block only: never a surface */
  inp_item *item;
  hb_int n, cap;
} inp_set;

typedef struct reader {
  const char *path;
  hb_error *err;
  FILE *f;
  char *buf, *kwbuf;
  size_t cap, kwcap;
  long long line;
  inp_node *node;
  hb_int nn, capn;
  inp_elem *elem;
  hb_int ne, cape;
  inp_set *set;
  hb_int nset, capset;
  int kw, cur, generate; /* current keyword, its set (or -1), GENERATE */
  inp_elem pend;         /* element whose node list is still being read */
  int npend;             /* values of it read so far (id + nodes); 0 = none */
  mesh *m;
  hb_int *hb_id;         /* per sorted node: hotbox node id or -1 */
  unsigned char *mask;   /* scratch, max(ne, nn) */
  int *taken;            /* per cell face: 1 + the surface (set) that has it */
} reader;

static int fail_line(const reader *rd, long long line, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static int fail_line(const reader *rd, long long line, const char *fmt, ...) {
  char msg[1800];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  return hb_fail(rd->err, HB_ERR_PARSE, "%s:%lld: %s", rd->path, line, msg);
}

/* ---- tokens --------------------------------------------------------------------------- */

static char *trim(char *s) {
  while (isspace((unsigned char)*s)) s++;
  size_t n = strlen(s);
  while (n > 0 && isspace((unsigned char)s[n - 1])) s[--n] = 0;
  return s;
}

/* Splits s at commas in place; a last empty field (a line ending in a comma) is dropped.
 * Returns the number of fields, or -1 when there are more than max. */
static int split(char *s, char *tok[], int max) {
  int n = 0;
  for (char *p = s;;) {
    char *c = strchr(p, ',');
    if (c) *c = 0;
    if (n == max) return -1;
    tok[n++] = trim(p);
    if (!c) break;
    p = c + 1;
  }
  if (n > 0 && tok[n - 1][0] == 0) n--;
  return n;
}

static int parse_ll(const char *s, long long *v) {
  char *end;
  errno = 0;
  *v = strtoll(s, &end, 10);
  return s[0] && *end == 0 && errno == 0;
}

static int parse_real(const char *s, double *v) {
  char b[64];
  size_t n = strlen(s);
  if (n == 0 || n >= sizeof b) return 0;
  for (size_t i = 0; i <= n; i++) b[i] = (s[i] == 'd' || s[i] == 'D') ? 'e' : s[i];
  char *end;
  *v = strtod(b, &end);
  return *end == 0 && isfinite(*v);
}

/* An id field: a positive integer. */
static int get_id(const reader *rd, const char *tok, const char *what, long long *v) {
  if (!parse_ll(tok, v) || *v < 1)
    return fail_line(rd, rd->line, "%s: expected a positive integer, found '%s'", what, tok);
  return HB_OK;
}

static int is_number(const char *s) {
  return isdigit((unsigned char)s[0]) || ((s[0] == '-' || s[0] == '+') && s[1]);
}

/* ---- sets ----------------------------------------------------------------------------- */

static int find_set(const reader *rd, const char *name, int kind) {
  for (hb_int i = 0; i < rd->nset; i++)
    if (rd->set[i].kind == kind && strcasecmp(rd->set[i].name, name) == 0) return (int)i;
  return -1;
}

/* The set name of kind (created if new); appending to an existing one, as Abaqus does. */
static int open_set(reader *rd, const char *name, int kind, const char *param) {
  if (!name || !name[0])
    return fail_line(rd, rd->line, "%s= is missing: expected the set's name", param);
  if (strlen(name) > NAME_MAX_LEN)
    return fail_line(rd, rd->line, "%s=%s: a name of at most %d characters expected", param,
                     name, NAME_MAX_LEN);
  int s = find_set(rd, name, kind);
  if (s >= 0) return s;
  HB_CALL(hb_grow((void **)&rd->set, &rd->capset, rd->nset + 1, sizeof *rd->set, rd->err));
  inp_set *st = &rd->set[rd->nset];
  memset(st, 0, sizeof *st);
  memcpy(st->name, name, strlen(name) + 1);
  st->kind = kind;
  return (int)rd->nset++;
}

static int add_item(reader *rd, int s, inp_item it) {
  inp_set *st = &rd->set[s];
  HB_CALL(hb_grow((void **)&st->item, &st->cap, st->n + 1, sizeof *st->item, rd->err));
  st->item[st->n++] = it;
  return HB_OK;
}

static const char *set_word(int kind) {
  return kind == SET_ELEM ? "ELSET" : kind == SET_NODE ? "NSET" : "SURFACE";
}

/* An item naming set `name` of kind: defined above this line. */
static int ref_item(reader *rd, const char *name, int kind, int face, inp_item *it) {
  int r = find_set(rd, name, kind);
  if (r < 0)
    return fail_line(rd, rd->line, "'%s' is neither an id nor the name of an %s defined above",
                     name, set_word(kind));
  *it = (inp_item){.ref = r, .face = face, .line = rd->line, .step = 1};
  return HB_OK;
}

/* ---- keyword lines -------------------------------------------------------------------- */

/* Value of parameter key among tok[1..n-1] ("KEY=value", case-insensitive key), or NULL;
 * surrounding double quotes are dropped. A flag without '=' gives "". */
static char *param(char *tok[], int n, const char *key) {
  size_t k = strlen(key);
  for (int i = 1; i < n; i++) {
    if (strncasecmp(tok[i], key, k) != 0) continue;
    char *v = tok[i] + k;
    while (*v == ' ') v++;
    if (*v == 0) return v;
    if (*v != '=') continue;
    v = trim(v + 1);
    size_t len = strlen(v);
    if (len >= 2 && v[0] == '"' && v[len - 1] == '"') v[len - 1] = 0, v++;
    return v;
  }
  return NULL;
}

static int in_list(const char *s, const char *const *list, size_t n) {
  for (size_t i = 0; i < n; i++)
    if (strcasecmp(s, list[i]) == 0) return 1;
  return 0;
}

#define COUNT(a) (sizeof(a) / sizeof *(a))

static int kw_element(reader *rd, char *tok[], int n) {
  const char *type = param(tok, n, "TYPE");
  if (!type || !type[0])
    return fail_line(rd, rd->line, "*ELEMENT without TYPE=: expected TYPE=C3D8 or DC3D8");
  if (in_list(type, HEX20_TYPES, COUNT(HEX20_TYPES)))
    return fail_line(rd, rd->line, "*ELEMENT, TYPE=%s: second-order (20-node) hexahedra are "
                     "not accepted (hotbox's cells are 8-node); convert the mesh to first "
                     "order (C3D8 / DC3D8) in the mesher", type);
  if (!in_list(type, HEX8_TYPES, COUNT(HEX8_TYPES)))
    return fail_line(rd, rd->line, "*ELEMENT, TYPE=%s: unknown or not a hexahedron; expected "
                     "an 8-node hexahedron: C3D8, C3D8R, C3D8I, C3D8H, C3D8RH or DC3D8", type);
  rd->kw = KW_ELEMENT;
  const char *es = param(tok, n, "ELSET");
  rd->cur = -1;
  if (es) HB_CALL(rd->cur = open_set(rd, es, SET_ELEM, "ELSET"));
  return HB_OK;
}

static int kw_surface(reader *rd, char *tok[], int n) {
  const char *type = param(tok, n, "TYPE");
  int kind = SET_SURF_ELEM;
  if (type && strcasecmp(type, "NODE") == 0) kind = SET_SURF_NODE;
  else if (type && strcasecmp(type, "ELEMENT") != 0)
    return fail_line(rd, rd->line, "*SURFACE, TYPE=%s: expected TYPE=ELEMENT or TYPE=NODE", type);
  if (find_set(rd, param(tok, n, "NAME") ? param(tok, n, "NAME") : "",
               kind == SET_SURF_ELEM ? SET_SURF_NODE : SET_SURF_ELEM) >= 0)
    return fail_line(rd, rd->line, "*SURFACE, NAME=%s: defined before with the other TYPE",
                     param(tok, n, "NAME"));
  rd->kw = KW_SURFACE;
  HB_CALL(rd->cur = open_set(rd, param(tok, n, "NAME"), kind, "NAME"));
  return HB_OK;
}

static int keyword(reader *rd, char *line) {
  char *tok[MAX_TOK];
  int n = split(line + 1, tok, MAX_TOK);
  if (n < 1 || !tok[0][0]) return fail_line(rd, rd->line, "'*' without a keyword");
  const char *k = tok[0];
  rd->kw = KW_SKIP;
  rd->cur = -1;
  rd->generate = param(tok, n, "GENERATE") != NULL;
  if (strcasecmp(k, "NODE") == 0) {
    rd->kw = KW_NODE;
    const char *ns = param(tok, n, "NSET");
    if (ns && find_set(rd, ns, SET_NODE) < 0) {
      HB_CALL(rd->cur = open_set(rd, ns, SET_NODE, "NSET"));
      rd->set[rd->cur].on_node = 1;
    } else if (ns) {
      rd->cur = find_set(rd, ns, SET_NODE);
    }
  } else if (strcasecmp(k, "ELEMENT") == 0) {
    return kw_element(rd, tok, n);
  } else if (strcasecmp(k, "ELSET") == 0) {
    rd->kw = KW_ELSET;
    HB_CALL(rd->cur = open_set(rd, param(tok, n, "ELSET"), SET_ELEM, "ELSET"));
  } else if (strcasecmp(k, "NSET") == 0) {
    if (param(tok, n, "ELSET"))
      return fail_line(rd, rd->line, "*NSET with ELSET= (the nodes of elements) is not read; "
                       "list the nodes, or make the surface a *SURFACE of element faces");
    rd->kw = KW_NSET;
    HB_CALL(rd->cur = open_set(rd, param(tok, n, "NSET"), SET_NODE, "NSET"));
    rd->set[rd->cur].on_node = 0;
  } else if (strcasecmp(k, "SURFACE") == 0) {
    return kw_surface(rd, tok, n);
  } else if (strcasecmp(k, "PART") == 0 || strcasecmp(k, "INSTANCE") == 0 ||
             strcasecmp(k, "ASSEMBLY") == 0) {
    return fail_line(rd, rd->line, "*%s: parts and assemblies are not read; write the input "
                     "file flattened (one *NODE / *ELEMENT list with global ids)", k);
  } else if (strcasecmp(k, "INCLUDE") == 0) {
    return fail_line(rd, rd->line, "*INCLUDE is not read; put the included file's lines in "
                     "its place");
  }
  return HB_OK;
}

/* ---- data lines ----------------------------------------------------------------------- */

static int data_node(reader *rd, char *tok[], int n) {
  if (n < 2 || n > 4)
    return fail_line(rd, rd->line, "*NODE: expected 'id, x, y, z', found %d field(s)", n);
  inp_node nd = {.line = rd->line};
  HB_CALL(get_id(rd, tok[0], "*NODE: node id", &nd.id));
  for (int i = 1; i < n; i++)
    if (!parse_real(tok[i], &nd.x[i - 1]))
      return fail_line(rd, rd->line, "*NODE %lld: coordinate %d: expected a number, found '%s'",
                       nd.id, i, tok[i]);
  HB_CALL(hb_grow((void **)&rd->node, &rd->capn, rd->nn + 1, sizeof *rd->node, rd->err));
  rd->node[rd->nn++] = nd;
  if (rd->cur >= 0)
    HB_CALL(add_item(rd, rd->cur, (inp_item){nd.id, nd.id, 1, rd->line, -1, -1}));
  return HB_OK;
}

static int end_element(reader *rd) {
  HB_CALL(hb_grow((void **)&rd->elem, &rd->cape, rd->ne + 1, sizeof *rd->elem, rd->err));
  rd->pend.set = rd->cur;
  rd->elem[rd->ne++] = rd->pend;
  rd->npend = 0;
  if (rd->cur >= 0)
    HB_CALL(add_item(rd, rd->cur, (inp_item){rd->pend.id, rd->pend.id, 1, rd->pend.line, -1,
                                             -1}));
  return HB_OK;
}

static int data_element(reader *rd, char *tok[], int n) {
  for (int i = 0; i < n; i++) {
    if (rd->npend == 0) {
      rd->pend = (inp_elem){.line = rd->line};
      HB_CALL(get_id(rd, tok[i], "*ELEMENT: element id", &rd->pend.id));
    } else {
      char what[64];
      snprintf(what, sizeof what, "element %lld: node %d", rd->pend.id, rd->npend);
      HB_CALL(get_id(rd, tok[i], what, &rd->pend.node[rd->npend - 1]));
    }
    if (++rd->npend == 9) {
      if (i + 1 < n)
        return fail_line(rd, rd->line, "element %lld: more than 8 node ids (an 8-node "
                         "hexahedron expected)", rd->pend.id);
      HB_CALL(end_element(rd));
    }
  }
  return HB_OK;
}

/* An unfinished element before a keyword or the end of the file. */
static int check_pending(const reader *rd, const char *where) {
  if (rd->npend == 0) return HB_OK;
  return fail_line(rd, rd->pend.line, "element %lld: expected 8 node ids, found %d before %s",
                   rd->pend.id, rd->npend - 1, where);
}

static int data_set(reader *rd, char *tok[], int n, int kind) {
  inp_item it = {.ref = -1, .face = -1, .line = rd->line, .step = 1};
  if (rd->generate) {
    if (n < 2 || n > 3)
      return fail_line(rd, rd->line, "GENERATE: expected 'first, last[, step]', found %d "
                       "field(s)", n);
    HB_CALL(get_id(rd, tok[0], "GENERATE: first", &it.first));
    HB_CALL(get_id(rd, tok[1], "GENERATE: last", &it.last));
    if (n == 3) HB_CALL(get_id(rd, tok[2], "GENERATE: step", &it.step));
    if (it.last < it.first)
      return fail_line(rd, rd->line, "GENERATE: last %lld < first %lld", it.last, it.first);
    return add_item(rd, rd->cur, it);
  }
  for (int i = 0; i < n; i++) {
    it = (inp_item){.ref = -1, .face = -1, .line = rd->line, .step = 1};
    if (!tok[i][0]) return fail_line(rd, rd->line, "field %d is empty: expected an id", i + 1);
    if (is_number(tok[i])) {
      HB_CALL(get_id(rd, tok[i], set_word(kind), &it.first));
      it.last = it.first;
    } else {
      HB_CALL(ref_item(rd, tok[i], kind, -1, &it));
    }
    HB_CALL(add_item(rd, rd->cur, it));
  }
  return HB_OK;
}

static int data_surface(reader *rd, char *tok[], int n) {
  int elem = rd->set[rd->cur].kind == SET_SURF_ELEM;
  if (n < 1 || n > 2 || (elem && n != 2))
    return fail_line(rd, rd->line, "*SURFACE, TYPE=%s: expected '%s', found %d field(s)",
                     elem ? "ELEMENT" : "NODE", elem ? "element or ELSET, S1..S6" :
                     "node or NSET[, weight]", n);
  inp_item it = {.ref = -1, .face = -1, .line = rd->line, .step = 1};
  if (elem) {
    const char *s = tok[1];
    if (!((s[0] == 'S' || s[0] == 's') && s[1] >= '1' && s[1] <= '6' && s[2] == 0))
      return fail_line(rd, rd->line, "*SURFACE: face '%s': expected S1..S6 (faces of a "
                       "hexahedron)", s);
    it.face = INP_FACE[s[1] - '1'];
  }
  if (is_number(tok[0])) {
    HB_CALL(get_id(rd, tok[0], elem ? "*SURFACE: element" : "*SURFACE: node", &it.first));
    it.last = it.first;
  } else {
    HB_CALL(ref_item(rd, tok[0], elem ? SET_ELEM : SET_NODE, it.face, &it));
  }
  return add_item(rd, rd->cur, it);
}

static int data_line(reader *rd, char *line) {
  if (rd->kw == KW_SKIP) return HB_OK;
  char *tok[MAX_TOK];
  int n = split(line, tok, MAX_TOK);
  if (n < 0) return fail_line(rd, rd->line, "more than %d fields on one line", MAX_TOK);
  switch (rd->kw) {
  case KW_NODE: return data_node(rd, tok, n);
  case KW_ELEMENT: return data_element(rd, tok, n);
  case KW_ELSET: return data_set(rd, tok, n, SET_ELEM);
  case KW_NSET: return data_set(rd, tok, n, SET_NODE);
  default: return data_surface(rd, tok, n);
  }
}

/* ---- the file ------------------------------------------------------------------------- */

static ssize_t next_line(reader *rd) {
  ssize_t len = getline(&rd->buf, &rd->cap, rd->f);
  if (len < 0) return len;
  rd->line++;
  if (rd->line == 1 && len >= 3 && memcmp(rd->buf, "\xEF\xBB\xBF", 3) == 0)
    memmove(rd->buf, rd->buf + 3, (size_t)(len -= 3) + 1);
  if (memchr(rd->buf, 0, (size_t)len))
    return fail_line(rd, rd->line, "a NUL byte: not a text file"), -2;
  return len;
}

/* A keyword line with its continuation lines (a keyword line ending in a comma). */
static int keyword_lines(reader *rd, const char *first) {
  size_t n = strlen(first);
  if (n + 1 > rd->kwcap) {
    char *t = hb_realloc(rd->kwbuf, n + 1, 1, rd->err);
    if (!t) return HB_ERR_MEM;
    rd->kwbuf = t, rd->kwcap = n + 1;
  }
  memcpy(rd->kwbuf, first, n + 1);
  while (n > 0 && rd->kwbuf[n - 1] == ',') {
    ssize_t len = next_line(rd);
    if (len == -2) return HB_ERR_PARSE;
    if (len < 0) break;
    char *s = trim(rd->buf);
    size_t m = strlen(s);
    char *t = hb_realloc(rd->kwbuf, n + m + 1, 1, rd->err);
    if (!t) return HB_ERR_MEM;
    rd->kwbuf = t, rd->kwcap = n + m + 1;
    memcpy(rd->kwbuf + n, s, m + 1);
    n += m;
  }
  return keyword(rd, rd->kwbuf);
}

static int read_file(reader *rd) {
  rd->cur = -1;
  for (;;) {
    ssize_t len = next_line(rd);
    if (len == -2) return HB_ERR_PARSE;
    if (len < 0) break;
    char *s = trim(rd->buf);
    if (!s[0] || (s[0] == '*' && s[1] == '*')) continue;
    if (s[0] == '*') {
      HB_CALL(check_pending(rd, "the next keyword"));
      HB_CALL(keyword_lines(rd, s));
    } else {
      HB_CALL(data_line(rd, s));
    }
  }
  if (ferror(rd->f)) return hb_fail(rd->err, HB_ERR_IO, "%s: read error", rd->path);
  return check_pending(rd, "the end of the file");
}

/* ---- ids to indices ------------------------------------------------------------------- */

static int cmp_node(const void *a, const void *b) {
  long long x = ((const inp_node *)a)->id, y = ((const inp_node *)b)->id;
  return (x > y) - (x < y);
}

static int cmp_elem(const void *a, const void *b) {
  long long x = ((const inp_elem *)a)->id, y = ((const inp_elem *)b)->id;
  return (x > y) - (x < y);
}

/* Index of id in the nodes (elements) sorted by id, by the sorts' own comparison; -1 if
 * absent. */
static hb_int find_node(const reader *rd, long long id) {
  inp_node key = {.id = id};
  const inp_node *f = rd->nn > 0 ? bsearch(&key, rd->node, (size_t)rd->nn, sizeof key, cmp_node) : NULL;
  return f ? (hb_int)(f - rd->node) : -1;
}

static hb_int find_elem(const reader *rd, long long id) {
  inp_elem key = {.id = id};
  const inp_elem *f = rd->ne > 0 ? bsearch(&key, rd->elem, (size_t)rd->ne, sizeof key, cmp_elem) : NULL;
  return f ? (hb_int)(f - rd->elem) : -1;
}

/* Sorts nodes and elements by id; a repeated id fails naming both lines. */
static int sort_ids(reader *rd) {
  if (rd->ne == 0)
    return hb_fail(rd->err, HB_ERR_MESH, "%s: no hexahedra: expected *ELEMENT, TYPE=C3D8 (or "
                   "DC3D8) with data lines", rd->path);
  if (rd->nn > 0) qsort(rd->node, (size_t)rd->nn, sizeof *rd->node, cmp_node);
  qsort(rd->elem, (size_t)rd->ne, sizeof *rd->elem, cmp_elem);
  for (hb_int i = 1; i < rd->nn; i++)
    if (rd->node[i].id == rd->node[i - 1].id) {
      const inp_node *a = &rd->node[i - 1], *b = &rd->node[i];
      return fail_line(rd, a->line > b->line ? a->line : b->line, "node %lld defined again "
                       "(also at line %lld)", a->id, a->line < b->line ? a->line : b->line);
    }
  for (hb_int i = 1; i < rd->ne; i++)
    if (rd->elem[i].id == rd->elem[i - 1].id) {
      const inp_elem *a = &rd->elem[i - 1], *b = &rd->elem[i];
      return fail_line(rd, a->line > b->line ? a->line : b->line, "element %lld defined again "
                       "(also at line %lld)", a->id, a->line < b->line ? a->line : b->line);
    }
  return HB_OK;
}

/* Element node ids -> sorted node indices; the used nodes become mesh nodes in id order. */
static int link_nodes(reader *rd) {
  rd->hb_id = hb_calloc((size_t)rd->nn + 1, sizeof *rd->hb_id, rd->err);
  if (!rd->hb_id) return HB_ERR_MEM;
  for (hb_int i = 0; i < rd->nn; i++) rd->hb_id[i] = -1;
  for (hb_int e = 0; e < rd->ne; e++) {
    inp_elem *el = &rd->elem[e];
    for (int a = 0; a < 8; a++) {
      hb_int k = find_node(rd, el->node[a]);
      if (k < 0)
        return fail_line(rd, el->line, "element %lld: node %lld is not defined (no *NODE line "
                         "has it)", el->id, el->node[a]);
      el->node[a] = k;
      rd->hb_id[k] = 0;
    }
  }
  for (hb_int i = 0; i < rd->nn; i++)
    if (rd->hb_id[i] == 0) HB_CALL(mesh_add_node(rd->m, rd->node[i].x, &rd->hb_id[i], rd->err));
  return HB_OK;
}

/* ---- sets to masks -------------------------------------------------------------------- */

static int item_range(const reader *rd, const inp_set *st, const inp_item *it, int elem,
                      unsigned char *mask) {
  for (long long id = it->first; id <= it->last; id += it->step) {
    hb_int k = elem ? find_elem(rd, id) : find_node(rd, id);
    if (k < 0)
      return fail_line(rd, it->line, "%s %s: %s %lld is not defined", set_word(st->kind),
                       st->name, elem ? "element" : "node", id);
    mask[k] = 1;
    if (it->last - id < it->step) break; /* no overflow past last */
  }
  return HB_OK;
}

/* Marks the elements (elem) or sorted nodes of set s and of the sets it names (depth guards
 * against a cycle made by appending to a set named inside it). */
static int set_mask(const reader *rd, int s, int elem, unsigned char *mask, int depth) {
  const inp_set *st = &rd->set[s];
  if (depth > rd->nset)
    return fail_line(rd, st->n ? st->item[0].line : rd->line, "%s %s names itself (through "
                     "other sets)", set_word(st->kind), st->name);
  for (hb_int i = 0; i < st->n; i++) {
    const inp_item *it = &st->item[i];
    if (it->ref >= 0) HB_CALL(set_mask(rd, it->ref, elem, mask, depth + 1));
    else HB_CALL(item_range(rd, st, it, elem, mask));
  }
  return HB_OK;
}

/* ---- parts and cells ------------------------------------------------------------------ */

static int assign_sets(reader *rd) {
  for (hb_int s = 0; s < rd->nset; s++) {
    if (rd->set[s].kind != SET_ELEM) continue;
    memset(rd->mask, 0, (size_t)rd->ne);
    HB_CALL(set_mask(rd, (int)s, 1, rd->mask, 0));
    for (hb_int e = 0; e < rd->ne; e++)
      if (rd->mask[e] && rd->elem[e].set < 0) rd->elem[e].set = (int)s;
  }
  return HB_OK;
}

static int add_cells(reader *rd) {
  int *part = hb_calloc((size_t)rd->nset + 1, sizeof *part, rd->err);
  if (!part) return HB_ERR_MEM;
  int rc = HB_OK, any_default = 0;
  for (hb_int e = 0; e < rd->ne; e++) {
    if (rd->elem[e].set >= 0) part[rd->elem[e].set] = 1;
    else any_default = 1;
  }
  for (hb_int s = 0; s < rd->nset && rc >= 0; s++)
    part[s] = part[s] ? (rc = mesh_add_part(rd->m, rd->set[s].name, rd->err)) : -1;
  if (rc >= 0 && any_default) rc = part[rd->nset] = mesh_add_part(rd->m, "default", rd->err);
  for (hb_int e = 0; e < rd->ne && rc >= 0; e++) {
    const inp_elem *el = &rd->elem[e];
    hb_int nodes[8], c;
    for (int a = 0; a < 8; a++) nodes[a] = rd->hb_id[el->node[a]];
    int p = part[el->set >= 0 ? el->set : rd->nset];
    rc = mesh_add_cell(rd->m, p, nodes, &c, rd->err);
    if (rc >= 0 && (rc = mesh_check_cell(rd->m, c, rd->err)) < 0)
      hb_error_prefix(rd->err, "%s:%lld: element %lld (part '%s')", rd->path, el->line, el->id,
                      mesh_part_name(rd->m, p));
  }
  free(part);
  return rc < 0 ? rc : HB_OK;
}

/* ---- surfaces ------------------------------------------------------------------------- */

static int add_face(reader *rd, int s, hb_int cell, int face) {
  int *t = &rd->taken[6 * cell + face];
  if (*t == s + 1) return HB_OK;
  *t = s + 1;
  return mesh_add_surface_face(rd->m, rd->set[s].name, cell, face, rd->err);
}

static int surface_elem(reader *rd, int s) {
  const inp_set *st = &rd->set[s];
  for (hb_int i = 0; i < st->n; i++) {
    const inp_item *it = &st->item[i];
    if (it->ref < 0) { /* one element (what nearly every line is) */
      hb_int e = find_elem(rd, it->first);
      if (e < 0)
        return fail_line(rd, it->line, "SURFACE %s: element %lld is not defined", st->name,
                         it->first);
      HB_CALL(add_face(rd, s, e, it->face));
      continue;
    }
    memset(rd->mask, 0, (size_t)rd->ne);
    HB_CALL(set_mask(rd, it->ref, 1, rd->mask, 0));
    for (hb_int e = 0; e < rd->ne; e++)
      if (rd->mask[e]) HB_CALL(add_face(rd, s, e, it->face));
  }
  return HB_OK;
}

/* Boundary faces with all 4 nodes in the node set s. */
static int surface_node(reader *rd, int s, const mesh_face_table *ft) {
  memset(rd->mask, 0, (size_t)(rd->nn > rd->ne ? rd->nn : rd->ne));
  HB_CALL(set_mask(rd, s, 0, rd->mask, 0));
  unsigned char *in = hb_calloc((size_t)mesh_num_nodes(rd->m) + 1, 1, rd->err);
  if (!in) return HB_ERR_MEM;
  for (hb_int i = 0; i < rd->nn; i++)
    if (rd->mask[i] && rd->hb_id[i] >= 0) in[rd->hb_id[i]] = 1;
  const hb_int *cells = mesh_cells(rd->m);
  int rc = HB_OK;
  for (hb_int c = 0; c < mesh_num_cells(rd->m) && rc == HB_OK; c++)
    for (int f = 0; f < 6 && rc == HB_OK; f++) {
      hb_int q[4], hit[2];
      int all = 1;
      for (int k = 0; k < 4; k++) all &= in[q[k] = cells[8 * c + MESH_HEX_FACE[f][k]]];
      if (all && mesh_faces_find(ft, q, hit, 2) == 1) rc = add_face(rd, s, c, f);
    }
  free(in);
  return rc;
}

static int add_surfaces(reader *rd) {
  mesh_face_table ft = {0};
  rd->taken = hb_calloc(6 * (size_t)rd->ne, sizeof *rd->taken, rd->err);
  if (!rd->taken) return HB_ERR_MEM;
  int rc = HB_OK;
  for (hb_int s = 0; s < rd->nset && rc == HB_OK; s++) {
    const inp_set *st = &rd->set[s];
    if (st->kind == SET_SURF_ELEM) {
      rc = surface_elem(rd, (int)s);
      continue;
    }
    int node_surf = st->kind == SET_SURF_NODE ||
                    (st->kind == SET_NODE && !st->on_node &&
                     find_set(rd, st->name, SET_SURF_ELEM) < 0 &&
                     find_set(rd, st->name, SET_SURF_NODE) < 0);
    if (!node_surf) continue;
    if (!ft.slot) rc = mesh_faces_build(rd->m, &ft, rd->err);
    if (rc == HB_OK) rc = surface_node(rd, (int)s, &ft);
  }
  mesh_faces_free(&ft);
  return rc;
}

/* ---- driver --------------------------------------------------------------------------- */

static int run(reader *rd) {
  struct stat st;
  if (stat(rd->path, &st) != 0)
    return hb_fail(rd->err, HB_ERR_IO, "%s: cannot open: %s", rd->path, strerror(errno));
  if (!S_ISREG(st.st_mode)) return hb_fail(rd->err, HB_ERR_IO, "%s: not a regular file", rd->path);
  rd->f = fopen(rd->path, "r");
  if (!rd->f) return hb_fail(rd->err, HB_ERR_IO, "%s: cannot open: %s", rd->path, strerror(errno));
  HB_CALL(read_file(rd));
  HB_CALL(sort_ids(rd));
  HB_CALL(mesh_create(&rd->m, rd->err));
  HB_CALL(link_nodes(rd));
  size_t nmask = (size_t)(rd->nn > rd->ne ? rd->nn : rd->ne);
  rd->mask = hb_calloc(nmask, 1, rd->err);
  if (!rd->mask) return HB_ERR_MEM;
  HB_CALL(assign_sets(rd));
  HB_CALL(add_cells(rd));
  HB_CALL(add_surfaces(rd));
  int rc = mesh_check(rd->m, rd->err);
  if (rc < 0) return hb_error_prefix(rd->err, "%s", rd->path);
  return HB_OK;
}

int mesh_read_inp(const char *path, mesh **m, hb_error *err) {
  *m = NULL;
  reader rd = {.path = path, .err = err};
  int rc = run(&rd);
  if (rd.f) fclose(rd.f);
  free(rd.buf);
  free(rd.kwbuf);
  free(rd.node);
  free(rd.elem);
  for (hb_int s = 0; s < rd.nset; s++) free(rd.set[s].item);
  free(rd.set);
  free(rd.hb_id);
  free(rd.mask);
  free(rd.taken);
  if (rc < 0) {
    mesh_destroy(&rd.m);
    return rc;
  }
  *m = rd.m;
  return HB_OK;
}
