/* study_spec — the --vary grid: parsing, the coarse-to-fine run order and each case's
 * predecessor (whose field warm-starts it). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "run/run.h"
#include "study/study.h"

struct study_spec {
  int nkeys, ncases;
  study_key keys[STUDY_MAX_KEYS];
  int *order; /* rank -> case */
  int *pred;  /* case -> predecessor or -1 */
};

static int add_value(study_key *k, const char *v, size_t len, hb_error *err) {
  char **nv = realloc(k->values, (size_t)(k->n + 1) * sizeof *nv);
  if (!nv) return hb_fail(err, HB_ERR_MEM, "out of memory");
  k->values = nv;
  k->values[k->n] = hb_calloc(len + 1, 1, err);
  if (!k->values[k->n]) return HB_ERR_MEM;
  memcpy(k->values[k->n], v, len);
  k->n++;
  return HB_OK;
}

/* "start:step:end" -> values start, start + step, ... <= end (to 1e-9 of a step). */
static int parse_range(const char *arg, const char *spec, study_key *k, hb_error *err) {
  double v[3];
  char buf[3][64];
  const char *p = spec;
  for (int i = 0; i < 3; i++) {
    size_t len = strcspn(p, ":");
    if (len >= sizeof buf[i] || (i < 2 && p[len] != ':') || (i == 2 && p[len]))
      return hb_fail(err, HB_ERR_VALUE,
                     "--vary %s: a range is start:step:end (three numbers), got '%s'", arg, spec);
    memcpy(buf[i], p, len);
    buf[i][len] = 0;
    if (hb_parse_double(buf[i], &v[i]) < 0)
      return hb_fail(err, HB_ERR_VALUE, "--vary %s: '%s' is not a number (range start:step:end)",
                     arg, buf[i]);
    p += len + 1;
  }
  if (!(v[1] > 0))
    return hb_fail(err, HB_ERR_VALUE, "--vary %s: the step must be > 0, got %g", arg, v[1]);
  if (v[2] < v[0])
    return hb_fail(err, HB_ERR_VALUE,
                   "--vary %s: the range is reversed (end %g < start %g): it holds no value",
                   arg, v[2], v[0]);
  double n = floor((v[2] - v[0]) / v[1] + 1e-9);
  if (n + 1 > STUDY_MAX_CASES_UNFORCED * 100.0)
    return hb_fail(err, HB_ERR_VALUE, "--vary %s: %.0f values are too many", arg, n + 1);
  for (long i = 0; i <= (long)n; i++) {
    char s[64];
    int len = snprintf(s, sizeof s, "%.10g", v[0] + (double)i * v[1]);
    HB_CALL(add_value(k, s, (size_t)len, err));
  }
  return HB_OK;
}

static int parse_list(const char *arg, const char *spec, study_key *k, hb_error *err) {
  for (const char *p = spec;;) {
    while (*p == ' ') p++;
    size_t len = strcspn(p, ",");
    size_t trim = len;
    while (trim && p[trim - 1] == ' ') trim--;
    if (!trim)
      return hb_fail(err, HB_ERR_VALUE, "--vary %s: empty value in the list '%s'", arg, spec);
    HB_CALL(add_value(k, p, trim, err));
    if (!p[len]) return HB_OK;
    p += len + 1;
  }
}

static int parse_one(const char *arg, study_key *k, hb_error *err) {
  const char *eq = strchr(arg, '=');
  if (!eq || eq == arg)
    return hb_fail(err, HB_ERR_VALUE, "--vary %s: expected KEY=SPEC (a list a,b,c or a range "
                   "start:step:end)", arg);
  size_t klen = (size_t)(eq - arg);
  if (klen >= sizeof k->key || !memchr(arg, '.', klen))
    return hb_fail(err, HB_ERR_VALUE, "--vary %s: KEY must be section.key", arg);
  memcpy(k->key, arg, klen);
  k->key[klen] = 0;
  const char *spec = eq + 1;
  if (!*spec)
    return hb_fail(err, HB_ERR_VALUE, "--vary %s: no values after '='", arg);
  k->fixes_model = run_case_key_fixes_model(arg);
  return strchr(spec, ':') ? parse_range(arg, spec, k, err) : parse_list(arg, spec, k, err);
}

/* Bisection level of each index of 0..n-1: the middle 0, the middles of the halves 1, ... */
static void levels(int lo, int hi, int level, int *out) {
  if (lo > hi) return;
  int mid = (lo + hi) / 2;
  out[mid] = level;
  levels(lo, mid - 1, level + 1, out);
  levels(mid + 1, hi, level + 1, out);
}

typedef struct order_item {
  int c, max_level, sum_level;
} order_item;

static int cmp_order(const void *a, const void *b) {
  const order_item *x = a, *y = b;
  if (x->max_level != y->max_level) return x->max_level - y->max_level;
  if (x->sum_level != y->sum_level) return x->sum_level - y->sum_level;
  return x->c - y->c;
}

long study_spec_group(const study_spec *s, int c) {
  long g = 0;
  for (int k = 0; k < s->nkeys; k++)
    if (s->keys[k].fixes_model) g = g * s->keys[k].n + study_spec_index(s, c, k);
  return g;
}

static double distance(const study_spec *s, int a, int b) {
  double d = 0;
  for (int k = 0; k < s->nkeys; k++) {
    int n = s->keys[k].n;
    d += fabs((double)(study_spec_index(s, a, k) - study_spec_index(s, b, k))) / (n > 1 ? n - 1 : 1);
  }
  return d;
}

static int build_order(study_spec *s, hb_error *err) {
  int n = s->ncases;
  order_item *it = hb_calloc((size_t)n, sizeof *it, err);
  int *lv[STUDY_MAX_KEYS] = {0};
  s->order = hb_calloc((size_t)n, sizeof *s->order, err);
  s->pred = hb_calloc((size_t)n, sizeof *s->pred, err);
  int r = it && s->order && s->pred ? HB_OK : HB_ERR_MEM;
  for (int k = 0; r == HB_OK && k < s->nkeys; k++) {
    lv[k] = hb_calloc((size_t)s->keys[k].n, sizeof *lv[k], err);
    if (!lv[k]) r = HB_ERR_MEM;
    else levels(0, s->keys[k].n - 1, 0, lv[k]);
  }
  for (int c = 0; r == HB_OK && c < n; c++) {
    it[c].c = c;
    for (int k = 0; k < s->nkeys; k++) {
      int l = lv[k][study_spec_index(s, c, k)];
      it[c].max_level = l > it[c].max_level ? l : it[c].max_level;
      it[c].sum_level += l;
    }
  }
  if (r == HB_OK) {
    qsort(it, (size_t)n, sizeof *it, cmp_order);
    for (int i = 0; i < n; i++) s->order[i] = it[i].c;
    /* O(n^2) over at most a few thousand cases */
    for (int i = 0; i < n; i++) {
      int c = s->order[i], best = -1;
      double dbest = INFINITY;
      for (int j = 0; j < i; j++) {
        int b = s->order[j];
        if (study_spec_group(s, b) != study_spec_group(s, c)) continue;
        double d = distance(s, b, c);
        if (d < dbest - 1e-12) dbest = d, best = b;
      }
      s->pred[c] = best;
    }
  }
  for (int k = 0; k < s->nkeys; k++) free(lv[k]);
  free(it);
  return r;
}

int study_spec_parse(int nvary, const char *const *vary, int force, study_spec **out,
                     hb_error *err) {
  *out = NULL;
  if (nvary < 1) return hb_fail(err, HB_ERR_VALUE, "study needs at least one --vary KEY=SPEC");
  if (nvary > STUDY_MAX_KEYS)
    return hb_fail(err, HB_ERR_VALUE, "study: at most %d --vary keys, got %d", STUDY_MAX_KEYS,
                   nvary);
  study_spec *s = hb_calloc(1, sizeof *s, err);
  if (!s) return HB_ERR_MEM;
  int r = HB_OK;
  double cases = 1;
  for (int i = 0; r == HB_OK && i < nvary; i++) {
    r = parse_one(vary[i], &s->keys[i], err);
    s->nkeys = i + 1;
    for (int j = 0; r == HB_OK && j < i; j++)
      if (!strcmp(s->keys[j].key, s->keys[i].key))
        r = hb_fail(err, HB_ERR_VALUE, "--vary %s: the key %s is varied twice", vary[i],
                    s->keys[i].key);
    if (r == HB_OK) cases *= s->keys[i].n;
  }
  if (r == HB_OK && cases > STUDY_MAX_CASES_UNFORCED && !force)
    r = hb_fail(err, HB_ERR_VALUE,
                "study: the grid has %.0f cases (more than %d): add --force to run it", cases,
                STUDY_MAX_CASES_UNFORCED);
  if (r == HB_OK && cases > 1e7)
    r = hb_fail(err, HB_ERR_VALUE, "study: the grid has %.0f cases, too many", cases);
  if (r == HB_OK) {
    s->ncases = (int)cases;
    r = build_order(s, err);
  }
  if (r < 0) {
    study_spec_destroy(&s);
    return r;
  }
  *out = s;
  return HB_OK;
}

void study_spec_destroy(study_spec **s) {
  if (!s || !*s) return;
  for (int k = 0; k < (*s)->nkeys; k++) {
    for (int i = 0; i < (*s)->keys[k].n; i++) free((*s)->keys[k].values[i]);
    free((*s)->keys[k].values);
  }
  free((*s)->order);
  free((*s)->pred);
  free(*s);
  *s = NULL;
}

int study_spec_num_keys(const study_spec *s) { return s->nkeys; }
const study_key *study_spec_key(const study_spec *s, int k) { return &s->keys[k]; }
int study_spec_num_cases(const study_spec *s) { return s->ncases; }

int study_spec_index(const study_spec *s, int c, int k) {
  for (int j = s->nkeys - 1; j > k; j--) c /= s->keys[j].n;
  return c % s->keys[k].n;
}

int study_spec_order(const study_spec *s, int rank) { return s->order[rank]; }
int study_spec_predecessor(const study_spec *s, int c) { return s->pred[c]; }
