/* report/plot — PNG plots with PLplot (pngcairo): component bars and signed value bars, a
 * section temperature map with part outlines, histories, lines and a coloured table.
 *
 * PLplot keeps a current stream and exits the process on some errors (plexit), so every
 * plot makes its own stream, checks beforehand what PLplot would otherwise fail on (the
 * driver exists, the temporary file can be written) and ends the stream with plend1. The
 * pngcairo driver writes the whole PNG at the end of the page; the file is renamed to its
 * final name only when it is a complete PNG (signature, IHDR, IEND at the end). */
#include "report/report.h"

#include <errno.h>
#include <ctype.h>
#include <math.h>
#include <plplot.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define PLOT_MAX_PX 8000
#define PLOT_MIN_PX 64
#define RASTER_MAX 10000

/* cmap0 entries */
enum {
  COL_BG, COL_FG, COL_GRID, COL_BAR, COL_SPEED_FILL, COL_SPEED, COL_MARK, COL_POS, COL_NEG,
  COL_NODATA, COL_SERIES
};
#define NUM_SERIES_COLOURS 10

/* Tableau 10: distinct at a glance, readable on white. */
static const int SERIES_RGB[NUM_SERIES_COLOURS][3] = {
    {31, 119, 180}, {255, 127, 14}, {44, 160, 44},  {214, 39, 40},  {148, 103, 189},
    {140, 86, 75},  {227, 119, 194}, {127, 127, 127}, {188, 189, 34}, {23, 190, 207}};

/* Viridis (van der Walt & Smith, matplotlib) at 9 equally spaced points: perceptually
 * uniform, ordered in lightness, readable by colour-blind readers and in grey scale. */
static const double VIRIDIS[9][3] = {
    {68, 1, 84},    {72, 40, 120},  {62, 73, 137},  {49, 104, 142}, {38, 130, 142},
    {31, 158, 137}, {53, 183, 121}, {110, 206, 88}, {253, 231, 37}};

/* ColorBrewer RdBu, 11 classes (C. Brewer, colorbrewer2.org), from blue to red, its middle
 * class (247, 247, 247) made white: a diverging map whose two halves have the same
 * lightness steps, readable by colour-blind readers; white is 0. */
#define NUM_RDBU 11
static const double RDBU[NUM_RDBU][3] = {
    {5, 48, 97},     {33, 102, 172},  {67, 147, 195}, {146, 197, 222}, {209, 229, 240},
    {255, 255, 255}, {253, 219, 199}, {244, 165, 130}, {214, 96, 77},  {178, 24, 43},
    {103, 0, 31}};

/* ---- page: one PLplot stream writing one PNG ------------------------------------------ */

typedef struct plot_page {
  PLINT prev_stream;
  int open;
  char path[4096];
  char tmp[4200];
  int width_px, height_px;
} plot_page;

static int driver_available(void) {
  const char *menu[128], *dev[128], **mp = menu, **dp = dev;
  int ndev = 128;
  plgDevs(&mp, &dp, &ndev);
  for (int i = 0; i < ndev; i++)
    if (strcmp(dev[i], "pngcairo") == 0) return 1;
  return 0;
}

static int page_size(const rep_plot_opts *o, int def_w, int def_h, int *w, int *h,
                     hb_error *err) {
  *w = o && o->width_px ? o->width_px : def_w;
  *h = o && o->height_px ? o->height_px : def_h;
  if (*w < PLOT_MIN_PX || *w > PLOT_MAX_PX || *h < PLOT_MIN_PX || *h > PLOT_MAX_PX)
    return hb_fail(err, HB_ERR_VALUE, "plot: width_px x height_px = %d x %d must be in %d..%d",
                   *w, *h, PLOT_MIN_PX, PLOT_MAX_PX);
  return HB_OK;
}

/* cmap1 (images, colour bars, plcol1): n = 2..16 colours rgb (0..255) equally spaced over
 * 0..1, interpolated in RGB. */
static void set_cmap1(const double (*rgb)[3], int n) {
  PLFLT pos[16], r[16], g[16], b[16];
  if (n > 16) n = 16;
  for (int i = 0; i < n; i++) {
    pos[i] = i / (n - 1.0);
    r[i] = rgb[i][0] / 255;
    g[i] = rgb[i][1] / 255;
    b[i] = rgb[i][2] / 255;
  }
  plscmap1n(256);
  plscmap1l(1, n, pos, r, g, b, NULL);
}

static void set_colours(void) {
  plscmap0n(COL_SERIES + NUM_SERIES_COLOURS);
  plscol0(COL_BG, 255, 255, 255);
  plscol0(COL_FG, 0, 0, 0);
  plscol0(COL_GRID, 222, 222, 222);
  plscol0(COL_BAR, 70, 120, 170);
  plscol0(COL_SPEED_FILL, 232, 232, 232);
  plscol0(COL_SPEED, 150, 150, 150);
  plscol0(COL_MARK, 255, 255, 255);
  plscol0(COL_POS, 214, 96, 77);  /* RdBu's reds and blues at +-0.6 */
  plscol0(COL_NEG, 67, 147, 195);
  plscol0(COL_NODATA, 190, 190, 190);
  for (int k = 0; k < NUM_SERIES_COLOURS; k++)
    plscol0(COL_SERIES + k, SERIES_RGB[k][0], SERIES_RGB[k][1], SERIES_RGB[k][2]);
  set_cmap1(VIRIDIS, 9);
}

/* Opens a stream on PATH.tmp.<pid>, size w x h px, white background; pladv'ed. */
static int page_open(plot_page *pg, const char *path, int w, int h, hb_error *err) {
  memset(pg, 0, sizeof *pg);
  if (!path || !*path) return hb_fail(err, HB_ERR_VALUE, "plot: path is empty");
  if (strlen(path) >= sizeof pg->path) return hb_fail(err, HB_ERR_IO, "%s: path too long", path);
  snprintf(pg->path, sizeof pg->path, "%s", path);
  snprintf(pg->tmp, sizeof pg->tmp, "%s.tmp.%ld", path, (long)getpid());
  FILE *f = fopen(pg->tmp, "wb");
  if (!f)
    return hb_fail(err, HB_ERR_IO, "%s: cannot write the plot: %s", path, strerror(errno));
  fclose(f);
  if (!driver_available()) {
    remove(pg->tmp);
    return hb_fail(err, HB_ERR_LIB, "%s: PLplot has no pngcairo driver "
                   "(install plplot-driver-cairo)", path);
  }
  PLINT strm;
  plgstrm(&pg->prev_stream);
  plmkstrm(&strm);
  if (strm < 0) {
    remove(pg->tmp);
    return hb_fail(err, HB_ERR_LIB, "%s: PLplot has no free stream", path);
  }
  pg->open = 1;
  pg->width_px = w;
  pg->height_px = h;
  plsdev("pngcairo");
  plsfnam(pg->tmp);
  plspage(0, 0, w, h, 0, 0);
  set_colours();
  plinit();
  pladv(0);
  plfont(1);
  return HB_OK;
}

static unsigned long be32(const unsigned char *p) {
  return (unsigned long)p[0] << 24 | (unsigned long)p[1] << 16 | (unsigned long)p[2] << 8 | p[3];
}

/* A complete PNG of the expected size: signature, IHDR, and IEND as the last chunk. */
static int png_complete(const char *file, int w, int h) {
  static const unsigned char SIG[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  unsigned char head[24], tail[12];
  FILE *f = fopen(file, "rb");
  if (!f) return 0;
  int ok = fread(head, 1, 24, f) == 24 && fseek(f, -12, SEEK_END) == 0 &&
           fread(tail, 1, 12, f) == 12;
  fclose(f);
  return ok && memcmp(head, SIG, 8) == 0 && memcmp(head + 12, "IHDR", 4) == 0 &&
         be32(head + 16) == (unsigned long)w && be32(head + 20) == (unsigned long)h &&
         memcmp(tail + 4, "IEND", 4) == 0;
}

static void page_end(plot_page *pg) {
  if (!pg->open) return;
  plend1();
  plsstrm(pg->prev_stream);
  pg->open = 0;
}

static int page_commit(plot_page *pg, hb_error *err) {
  page_end(pg);
  if (!png_complete(pg->tmp, pg->width_px, pg->height_px)) {
    remove(pg->tmp);
    return hb_fail(err, HB_ERR_IO, "%s: PLplot did not write a complete %d x %d PNG", pg->path,
                   pg->width_px, pg->height_px);
  }
  if (rename(pg->tmp, pg->path) != 0) {
    int e = errno;
    remove(pg->tmp);
    return hb_fail(err, HB_ERR_IO, "%s: cannot write (moving the finished plot into place): %s",
                   pg->path, strerror(e));
  }
  return HB_OK;
}

static void page_abort(plot_page *pg) {
  page_end(pg);
  if (pg->tmp[0]) remove(pg->tmp);
}

/* ---- small helpers ---------------------------------------------------------------------- */

/* 1, 2, 2.5 or 5 times a power of ten, nearest above x > 0. */
static double nice_step(double x) {
  double p = pow(10, floor(log10(x))), f = x / p;
  return p * (f <= 1 ? 1 : f <= 2 ? 2 : f <= 2.5 ? 2.5 : f <= 5 ? 5 : 10);
}

/* Axis range [lo, hi] covering [a, b] on a grid of about 5 nice steps. */
static void nice_range(double a, double b, double *lo, double *hi) {
  if (!(b > a)) {
    double d = fmax(1.0, fabs(a) * 0.05);
    a -= d;
    b += d;
  }
  double step = nice_step((b - a) / 5);
  *lo = floor(a / step) * step;
  *hi = ceil(b / step) * step;
}

static int check_finite(const double *v, int n, const char *what, hb_error *err) {
  for (int i = 0; i < n; i++)
    if (!isfinite(v[i]))
      return hb_fail(err, HB_ERR_VALUE, "%s[%d] is not finite (%g)", what, i, v[i]);
  return HB_OK;
}

static int check_strings(const char *const *s, int n, const char *what, hb_error *err) {
  if (!s) return hb_fail(err, HB_ERR_VALUE, "%s is NULL", what);
  for (int i = 0; i < n; i++)
    if (!s[i]) return hb_fail(err, HB_ERR_VALUE, "%s[%d] is NULL", what, i);
  return HB_OK;
}

/* Finite or NaN (no value) entries, at least one of them finite. */
static int check_finite_or_nan(const double *v, int n, const char *what, hb_error *err) {
  int nfinite = 0;
  for (int i = 0; i < n; i++) {
    if (isinf(v[i])) return hb_fail(err, HB_ERR_VALUE, "%s[%d] is not finite (%g)", what, i, v[i]);
    nfinite += !isnan(v[i]);
  }
  if (!nfinite) return hb_fail(err, HB_ERR_VALUE, "%s: no finite entry (all %d NaN)", what, n);
  return HB_OK;
}

/* v with `decimals` decimals, without the sign of a value that rounds to zero ("-0.00"). */
static void format_value(char *buf, size_t n, double v, int decimals) {
  snprintf(buf, n, "%.*f", decimals, v);
  if (buf[0] == '-' && strspn(buf + 1, "0.") == strlen(buf + 1)) memmove(buf, buf + 1, strlen(buf));
}

/* Advance width of character c in em, grouped from DejaVu Sans (fontconfig's "sans" on
 * Debian, which the cairo driver uses); any other code point counts 0.8 em. */
static double char_em(unsigned char c) {
  static const char *const GROUP[] = {" .,:;'|!ijl", "ftr()[]{}-/\\I\"", "csz_J`", "kvxy?^*L",
                                      "<>=+~", "mwMW%@&"};
  static const double EM[] = {0.30, 0.38, 0.53, 0.60, 0.84, 0.92};
  if (c >= 0x80) return (c & 0xC0) == 0x80 ? 0 : 0.8; /* UTF-8: once per code point */
  for (int k = 0; k < 6; k++)
    if (c && strchr(GROUP[k], c)) return EM[k];
  return c >= 'A' && c <= 'Z' ? 0.72 : 0.63; /* capitals; digits and other lower case */
}

/* Width of s in character heights at the current size: pngcairo draws an em of 1.2 to 1.4
 * PLplot character heights (measured on its PNGs; within 5 % for labels and values). */
static double text_width(const char *s) {
  double em = 0;
  for (; *s; s++) em += char_em((unsigned char)*s);
  return 1.33 * em;
}

/* The current character height in world units along y. */
static double char_height_world(void) {
  PLFLT wx0, wx1, wy0, wy1, def, ht, vx0, vx1, vy0, vy1, sx0, sx1, sy0, sy1;
  plgvpw(&wx0, &wx1, &wy0, &wy1);
  plgchr(&def, &ht);
  plgvpd(&vx0, &vx1, &vy0, &vy1);
  plgspa(&sx0, &sx1, &sy0, &sy1);
  return ht / ((vy1 - vy0) * (sy1 - sy0)) * (wy1 - wy0);
}

/* Viewport with margins given in character heights (left, right, bottom, top), so that
 * labels fit whatever the page size; aspect > 0 fixes height/width in world units. */
static void viewport_chars(double left, double right, double bottom, double top, double aspect) {
  PLFLT def, ht, sx0, sx1, sy0, sy1;
  plgchr(&def, &ht);
  plgspa(&sx0, &sx1, &sy0, &sy1);
  double w = sx1 - sx0, h = sy1 - sy0;
  double x0 = left * ht / w, x1 = 1 - right * ht / w, y0 = bottom * ht / h, y1 = 1 - top * ht / h;
  if (y1 < y0 + 0.2) y1 = y0 + 0.2; /* a tiny page: keep something to draw on */
  if (x1 < x0 + 0.2) x1 = x0 + 0.2;
  if (aspect > 0)
    plvpas(x0, x1, y0, y1, aspect);
  else
    plvpor(x0, x1, y0, y1);
}

/* Title above the viewport, disp character heights (of the normal size) above it, 1.25
 * times the normal size or smaller when it would not fit the page. */
static void title_text(const char *title, double disp) {
  PLFLT def, ht, sx0, sx1, sy0, sy1, vx0, vx1, vy0, vy1;
  plgchr(&def, &ht);
  plgspa(&sx0, &sx1, &sy0, &sy1);
  plgvpd(&vx0, &vx1, &vy0, &vy1);
  double half_mm = fmin(vx0 + vx1, 2 - vx0 - vx1) / 2 * (sx1 - sx0); /* to the nearer side */
  double scale = fmin(1.25, 0.95 * 2 * half_mm / (fmax(text_width(title), 0.1) * ht));
  plcol0(COL_FG);
  plschr(0, scale);
  plmtex("t", disp / scale, 0.5, 0.5, title);
  plschr(0, 1.0);
}

/* ---- axis labels ------------------------------------------------------------------------ */

#define LABEL_MAX 256 /* longer labels are never broken in two lines */

/* Where s is best broken in two lines: the index of the space that makes the longer line
 * the shortest, -1 when there is none; *width: that line's width (character heights), or
 * the width of s when it cannot be broken. */
static int label_break(const char *s, double *width) {
  size_t n = strlen(s);
  int best = -1;
  *width = text_width(s);
  for (size_t i = 1; n < LABEL_MAX && i + 1 < n; i++) {
    char head[LABEL_MAX];
    if (s[i] != ' ') continue;
    memcpy(head, s, i);
    head[i] = 0;
    double w = fmax(text_width(head), text_width(s + i + 1));
    if (w < *width) {
      *width = w;
      best = (int)i;
    }
  }
  return best;
}

/* How n labels, one per slot of slot_mm along a horizontal edge of the viewport, fit:
 * across, on one line or broken at a space on two, at full size or shrunk to no less than
 * 0.8; else vertically, shrunk to the slot's width and (to no less than 0.6) to a depth of
 * max_mm, longer ones cut. */
typedef struct label_fit {
  int vertical, two_lines;
  double scale;  /* character size, times the normal size */
  double room;   /* a slot's width, normal character heights */
  double margin; /* the depth the labels need, normal character heights */
} label_fit;

static label_fit label_fit_edge(int n, const char *const *labels, double slot_mm,
                                double max_mm) {
  PLFLT def, ht;
  plgchr(&def, &ht);
  double one = 0.1, two = 0.1; /* the widest label on one line, on two */
  for (int i = 0; i < n; i++) {
    double w;
    label_break(labels[i], &w);
    one = fmax(one, text_width(labels[i]));
    two = fmax(two, w);
  }
  label_fit f = {0, 0, 1.0, 0.95 * slot_mm / ht, 0};
  f.scale = fmin(1.0, f.room / one);
  if (f.scale >= 0.8) {
    f.margin = 2.2 + f.scale;
    return f;
  }
  f.scale = fmin(1.0, f.room / two);
  if (f.scale >= 0.8) {
    f.two_lines = 1;
    f.margin = 2.2 + 2.15 * f.scale;
    return f;
  }
  f.vertical = 1;
  f.scale = fmin(fmin(1.0, 0.9 * slot_mm / ht), fmax(0.6, (max_mm / ht - 2.5) / one));
  f.margin = fmin(max_mm / ht, 2.5 + one * f.scale);
  return f;
}

/* Labels laid out by label_fit_edge under ('b') or over ('t') the viewport, each centred
 * on its slot; in two-line mode the labels too wide for one line are broken. */
static void draw_edge_labels(char side, int n, const char *const *labels, const label_fit *f) {
  int top = side == 't';
  double s = f->scale, near = (1.1 + 0.5 * s) / s, far = near + 1.15; /* line centres */
  plcol0(COL_FG);
  plschr(0, s);
  for (int i = 0; i < n; i++) {
    double pos = (i + 0.5) / n, w;
    if (f->vertical) { /* reading upwards: the end at the bottom edge, the start at the top */
      plmtex(top ? "tv" : "bv", 0.8 / s, pos, top ? 0.0 : 1.0, labels[i]);
      continue;
    }
    int k = f->two_lines && text_width(labels[i]) * s > f->room ? label_break(labels[i], &w) : -1;
    if (k < 0) {
      plmtex(top ? "t" : "b", near, pos, 0.5, labels[i]);
      continue;
    }
    char head[LABEL_MAX];
    memcpy(head, labels[i], (size_t)k);
    head[k] = 0;
    plmtex(top ? "t" : "b", top ? far : near, pos, 0.5, head);
    plmtex(top ? "t" : "b", top ? near : far, pos, 0.5, labels[i] + k + 1);
  }
  plschr(0, 1.0);
}

/* ---- bars ------------------------------------------------------------------------------- */

/* Bars from 0 to v[i], one per label, in the unit ylabel names: NaN draws no bar (the
 * label stays); with lo/hi a whisker lo[i]..hi[i] (NaN: none on that bar); the value
 * printed with `decimals` beyond the bar's end (above a bar >= 0, below a negative one). */
typedef struct bar_plot {
  int n;
  const char *const *labels;
  const double *v, *lo, *hi;
  int decimals;
  int by_sign; /* red above zero, blue below; else every bar COL_BAR */
  const char *ylabel, *title;
} bar_plot;

static int check_bars(int n, const char *const *labels, const double *temp_k,
                      const rep_plot_opts *o, hb_error *err) {
  if (n < 1 || n > 200) return hb_fail(err, HB_ERR_VALUE, "plot bars: n = %d must be 1..200", n);
  HB_CALL(check_strings(labels, n, "plot bars: labels", err));
  if (!temp_k) return hb_fail(err, HB_ERR_VALUE, "plot bars: temp_k is NULL");
  HB_CALL(check_finite(temp_k, n, "plot bars: temp_k", err));
  if (!o || (!o->min_k && !o->max_k)) return HB_OK;
  if (!o->min_k || !o->max_k)
    return hb_fail(err, HB_ERR_VALUE, "plot bars: give both min_k and max_k, or neither");
  HB_CALL(check_finite(o->min_k, n, "plot bars: min_k", err));
  HB_CALL(check_finite(o->max_k, n, "plot bars: max_k", err));
  for (int i = 0; i < n; i++)
    if (o->min_k[i] > temp_k[i] || o->max_k[i] < temp_k[i])
      return hb_fail(err, HB_ERR_VALUE,
                     "plot bars: %s: need min_k <= temp_k <= max_k (got %g, %g, %g K)",
                     labels[i], o->min_k[i], temp_k[i], o->max_k[i]);
  return HB_OK;
}

static int bar_whisker(const bar_plot *b, int i) {
  return b->lo && !isnan(b->lo[i]) && !isnan(b->hi[i]);
}

/* The end of bar i away from 0: the value, or its whisker's end on the same side. */
static double bar_end(const bar_plot *b, int i) {
  if (!bar_whisker(b, i)) return b->v[i];
  return b->v[i] < 0 ? fmin(b->v[i], b->lo[i]) : fmax(b->v[i], b->hi[i]);
}

/* y range over 0, the bars and the whiskers, with 12 % of that span beyond every bar's
 * end for its printed value; on the nice steps of nice_range. */
static void bar_range(const bar_plot *b, double *ylo, double *yhi) {
  double a = 0, c = 0;
  for (int i = 0; i < b->n; i++) {
    if (isnan(b->v[i])) continue;
    a = fmin(a, fmin(b->v[i], bar_whisker(b, i) ? b->lo[i] : b->v[i]));
    c = fmax(c, fmax(b->v[i], bar_whisker(b, i) ? b->hi[i] : b->v[i]));
  }
  double pad = 0.12 * (c > a ? c - a : 1), lo = a, hi = c;
  for (int i = 0; i < b->n; i++) {
    if (isnan(b->v[i])) continue;
    if (b->v[i] < 0)
      lo = fmin(lo, bar_end(b, i) - pad);
    else
      hi = fmax(hi, bar_end(b, i) + pad);
  }
  nice_range(lo, hi, ylo, yhi);
}

/* Size of the printed values: 1, or 0.8 with more than 8 bars, smaller when the widest
 * is wider than 85 % of its slot. */
static double bar_value_scale(const bar_plot *b, double slot_mm) {
  PLFLT def, ht;
  plgchr(&def, &ht);
  double widest = 0.1;
  for (int i = 0; i < b->n; i++) {
    char txt[64];
    if (isnan(b->v[i])) continue;
    format_value(txt, sizeof txt, b->v[i], b->decimals);
    widest = fmax(widest, text_width(txt));
  }
  return fmin(b->n > 8 ? 0.8 : 1.0, 0.85 * slot_mm / (ht * widest));
}

static void draw_bar(const bar_plot *b, int i, double lift) {
  double v = b->v[i];
  if (isnan(v)) return;
  PLFLT x[4] = {i + 0.18, i + 0.82, i + 0.82, i + 0.18}, y[4] = {0, 0, v, v};
  plcol0(!b->by_sign ? COL_BAR : v < 0 ? COL_NEG : COL_POS);
  plfill(4, x, y);
  plcol0(COL_FG);
  if (bar_whisker(b, i)) {
    plwidth(1.5);
    pljoin(i + 0.5, b->lo[i], i + 0.5, b->hi[i]);
    pljoin(i + 0.4, b->lo[i], i + 0.6, b->lo[i]);
    pljoin(i + 0.4, b->hi[i], i + 0.6, b->hi[i]);
    plwidth(1.0);
  }
  char txt[64];
  format_value(txt, sizeof txt, v, b->decimals);
  plptex(i + 0.5, bar_end(b, i) + (v < 0 ? -lift : lift), 1, 0, 0.5, txt);
}

static void draw_bar_plot(const bar_plot *b) {
  PLFLT def, ht, sx0, sx1, sy0, sy1;
  plgchr(&def, &ht);
  plgspa(&sx0, &sx1, &sy0, &sy1);
  double slot_mm = (sx1 - sx0 - 8 * ht) / b->n; /* the viewport's margins: 6 + 2 characters */
  label_fit lf = label_fit_edge(b->n, b->labels, slot_mm, 0.45 * (sy1 - sy0));
  double ylo, yhi;
  bar_range(b, &ylo, &yhi);
  viewport_chars(6, 2, lf.margin, 3.5, 0);
  plwind(0, b->n, ylo, yhi);
  plcol0(COL_GRID);
  plbox("", 0, 0, "g", 0, 0);
  plschr(0, bar_value_scale(b, slot_mm));
  /* plptex centres the text vertically on its point: 0.9 character heights off the end */
  double lift = 0.9 * char_height_world();
  for (int i = 0; i < b->n; i++) draw_bar(b, i, lift);
  plschr(0, 1.0);
  plcol0(COL_FG);
  if (ylo < 0 && yhi > 0) pljoin(0, 0, b->n, 0); /* the zero line */
  plbox("bc", 0, 0, "bcnstv", 0, 0);
  draw_edge_labels('b', b->n, b->labels, &lf);
  plmtex("l", 3.8, 0.5, 0.5, b->ylabel);
  title_text(b->title, 1.6);
}

int rep_plot_bars(const char *path, const char *title, int n, const char *const *labels,
                  const double *temp_k, const rep_plot_opts *opts, hb_error *err) {
  int w, h, rc = HB_OK;
  HB_CALL(check_bars(n, labels, temp_k, opts, err));
  HB_CALL(page_size(opts, 1000, 625, &w, &h, err));
  double *t_c = hb_calloc(3 * (size_t)n, sizeof *t_c, err);
  if (!t_c) return HB_ERR_MEM;
  int spread = opts && opts->min_k;
  for (int i = 0; i < n; i++) {
    t_c[i] = temp_k[i] - HB_KELVIN_OFFSET;
    if (spread) {
      t_c[n + i] = opts->min_k[i] - HB_KELVIN_OFFSET;
      t_c[2 * n + i] = opts->max_k[i] - HB_KELVIN_OFFSET;
    }
  }
  if (!title) title = opts && opts->title ? opts->title : "Component temperatures";
  bar_plot b = {n, labels, t_c, spread ? t_c + n : NULL, spread ? t_c + 2 * n : NULL, 1, 0,
                "Temperature [°C]", title};
  plot_page pg;
  HB_TRY(page_open(&pg, path, w, h, err));
  draw_bar_plot(&b);
  rc = page_commit(&pg, err);
done:
  free(t_c);
  return rc;
}

static int check_value_bars(int n, const char *const *labels, const double *value,
                            const double *err_lo, const double *err_hi, hb_error *err) {
  if (n < 1 || n > 200)
    return hb_fail(err, HB_ERR_VALUE, "plot value bars: n = %d must be 1..200", n);
  HB_CALL(check_strings(labels, n, "plot value bars: labels", err));
  if (!value) return hb_fail(err, HB_ERR_VALUE, "plot value bars: value is NULL");
  HB_CALL(check_finite_or_nan(value, n, "plot value bars: value", err));
  if (!err_lo != !err_hi)
    return hb_fail(err, HB_ERR_VALUE, "plot value bars: give both err_lo and err_hi, or neither");
  const double *e[2] = {err_lo, err_hi};
  const char *name[2] = {"err_lo", "err_hi"};
  for (int k = 0; err_lo && k < 2; k++)
    for (int i = 0; i < n; i++)
      if (isinf(e[k][i]) || e[k][i] < 0)
        return hb_fail(err, HB_ERR_VALUE, "plot value bars: %s[%d] (%s) = %g must be finite "
                       "and >= 0 (a distance from the value; NaN: no whisker)", name[k], i,
                       labels[i], e[k][i]);
  return HB_OK;
}

int rep_plot_value_bars(const char *path, const char *title, const char *ylabel, int n,
                        const char *const *labels, const double *value, const double *err_lo,
                        const double *err_hi, const rep_plot_opts *opts, hb_error *err) {
  int w, h, rc = HB_OK;
  HB_CALL(check_value_bars(n, labels, value, err_lo, err_hi, err));
  HB_CALL(page_size(opts, 1000, 625, &w, &h, err));
  double *ends = NULL; /* whisker ends: lo[0..n-1], hi[0..n-1] (NaN propagates) */
  if (err_lo) {
    ends = hb_calloc(2 * (size_t)n, sizeof *ends, err);
    if (!ends) return HB_ERR_MEM;
    for (int i = 0; i < n; i++) {
      ends[i] = value[i] - err_lo[i];
      ends[n + i] = value[i] + err_hi[i];
    }
  }
  if (!title) title = opts && opts->title ? opts->title : "Values";
  bar_plot b = {n, labels, value, ends, ends ? ends + n : NULL, 2, 1, ylabel ? ylabel : "",
                title};
  plot_page pg;
  HB_TRY(page_open(&pg, path, w, h, err));
  draw_bar_plot(&b);
  rc = page_commit(&pg, err);
done:
  free(ends);
  return rc;
}

/* ---- section sampling ------------------------------------------------------------------- */

static double dot3(const double a[3], const double b[3]) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static int check_section(const rep_section *s, hb_error *err) {
  if (!s) return hb_fail(err, HB_ERR_VALUE, "section: NULL");
  const double *vals[] = {s->origin_m, s->u, s->v};
  const char *names[] = {"origin_m", "u", "v"};
  for (int k = 0; k < 3; k++)
    for (int d = 0; d < 3; d++)
      if (!isfinite(vals[k][d]))
        return hb_fail(err, HB_ERR_VALUE, "section: %s[%d] is not finite", names[k], d);
  if (fabs(dot3(s->u, s->u) - 1) > 1e-6 || fabs(dot3(s->v, s->v) - 1) > 1e-6)
    return hb_fail(err, HB_ERR_VALUE, "section: u and v must be unit vectors (|u| = %g, |v| = %g)",
                   sqrt(dot3(s->u, s->u)), sqrt(dot3(s->v, s->v)));
  if (fabs(dot3(s->u, s->v)) > 1e-6)
    return hb_fail(err, HB_ERR_VALUE, "section: u and v must be orthogonal (u.v = %g)",
                   dot3(s->u, s->v));
  if (!(s->u_max_m > s->u_min_m) || !(s->v_max_m > s->v_min_m) || !isfinite(s->u_min_m) ||
      !isfinite(s->u_max_m) || !isfinite(s->v_min_m) || !isfinite(s->v_max_m))
    return hb_fail(err, HB_ERR_VALUE,
                   "section: window u_min_m..u_max_m = %g..%g, v_min_m..v_max_m = %g..%g must be "
                   "finite and increasing", s->u_min_m, s->u_max_m, s->v_min_m, s->v_max_m);
  if (s->nx < 1 || s->nx > RASTER_MAX || s->ny < 1 || s->ny > RASTER_MAX)
    return hb_fail(err, HB_ERR_VALUE, "section: nx x ny = %d x %d must be in 1..%d", s->nx,
                   s->ny, RASTER_MAX);
  if (s->nprobes < 0 || (s->nprobes > 0 && !s->probes))
    return hb_fail(err, HB_ERR_VALUE, "section: nprobes = %d but probes is NULL", s->nprobes);
  return HB_OK;
}

int rep_section_default(const mesh *m, int nx, int ny, rep_section *s, hb_error *err) {
  memset(s, 0, sizeof *s);
  if (mesh_num_nodes(m) == 0) return hb_fail(err, HB_ERR_VALUE, "section: the mesh is empty");
  if (nx < 1 || nx > RASTER_MAX || ny < 1 || ny > RASTER_MAX)
    return hb_fail(err, HB_ERR_VALUE, "section: nx x ny = %d x %d must be in 1..%d", nx, ny,
                   RASTER_MAX);
  const double *x = mesh_coords(m);
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (hb_int i = 0; i < mesh_num_nodes(m); i++)
    for (int d = 0; d < 3; d++) {
      lo[d] = fmin(lo[d], x[3 * i + d]);
      hi[d] = fmax(hi[d], x[3 * i + d]);
    }
  double cu = (lo[0] + hi[0]) / 2, cv = (lo[2] + hi[2]) / 2;
  double wu = 1.03 * (hi[0] - lo[0]), wv = 1.03 * (hi[2] - lo[2]);
  double px = fmax(wu / nx, wv / ny); /* square pixels */
  if (!(px > 0)) return hb_fail(err, HB_ERR_VALUE, "section: the mesh is flat in x or z");
  s->u[0] = 1;
  s->v[2] = 1;
  s->u_min_m = cu - px * nx / 2;
  s->u_max_m = cu + px * nx / 2;
  s->v_min_m = cv - px * ny / 2;
  s->v_max_m = cv + px * ny / 2;
  s->nx = nx;
  s->ny = ny;
  return HB_OK;
}

/* Pixel range [*i0, *i1] whose centres a_min + (i + 1/2) da lie in [lo, hi]. */
static void pixel_range(double lo, double hi, double a_min, double da, int n, int *i0, int *i1) {
  double f0 = (lo - a_min) / da - 0.5, f1 = (hi - a_min) / da - 0.5;
  *i0 = f0 < 0 ? 0 : f0 >= n ? n : (int)ceil(f0);
  *i1 = f1 < 0 ? -1 : f1 >= n ? n - 1 : (int)floor(f1);
}

typedef struct section_grid {
  const rep_section *s;
  double n[3], du, dv, tol_m;
} section_grid;

/* The pixels whose centres fall in the projected bounding box of cell c, if c reaches the
 * plane (the trilinear cell lies in the convex hull of its corners). */
static int cell_window(const mesh *m, const section_grid *g, hb_int c, int r[4]) {
  const rep_section *s = g->s;
  const double *x = mesh_coords(m);
  const hb_int *cn = mesh_cells(m) + 8 * c;
  double dmin = INFINITY, dmax = -INFINITY, a0 = INFINITY, a1 = -INFINITY, b0 = INFINITY,
         b1 = -INFINITY;
  for (int k = 0; k < 8; k++) {
    const double *p = x + 3 * cn[k];
    double q[3] = {p[0] - s->origin_m[0], p[1] - s->origin_m[1], p[2] - s->origin_m[2]};
    double dn = dot3(q, g->n), a = dot3(q, s->u), b = dot3(q, s->v);
    dmin = fmin(dmin, dn);
    dmax = fmax(dmax, dn);
    a0 = fmin(a0, a);
    a1 = fmax(a1, a);
    b0 = fmin(b0, b);
    b1 = fmax(b1, b);
  }
  if (dmin > g->tol_m || dmax < -g->tol_m) return 0;
  pixel_range(a0 - g->tol_m, a1 + g->tol_m, s->u_min_m, g->du, s->nx, &r[0], &r[1]);
  pixel_range(b0 - g->tol_m, b1 + g->tol_m, s->v_min_m, g->dv, s->ny, &r[2], &r[3]);
  return r[0] <= r[1] && r[2] <= r[3];
}

static void pixel_point(const section_grid *g, int i, int j, double x[3]) {
  const rep_section *s = g->s;
  double a = s->u_min_m + (i + 0.5) * g->du, b = s->v_min_m + (j + 0.5) * g->dv;
  for (int d = 0; d < 3; d++) x[d] = s->origin_m[d] + a * s->u[d] + b * s->v[d];
}

int rep_section_sample(const mesh *m, const double *temp_k, const rep_section *s,
                       double *temp_px_k, int *part_px, hb_error *err) {
  HB_CALL(check_section(s, err));
  if (temp_k) HB_CALL(check_finite(temp_k, (int)mesh_num_nodes(m), "section: temp_k", err));
  size_t npx = (size_t)s->nx * (size_t)s->ny;
  int *part = part_px ? part_px : hb_calloc(npx, sizeof *part, err);
  if (!part) return HB_ERR_MEM;
  for (size_t k = 0; k < npx; k++) {
    part[k] = -1;
    if (temp_px_k) temp_px_k[k] = NAN;
  }
  section_grid g = {s, {0}, (s->u_max_m - s->u_min_m) / s->nx, (s->v_max_m - s->v_min_m) / s->ny,
                    1e-9 * fmax(mesh_size(m), 1e-30)};
  g.n[0] = s->u[1] * s->v[2] - s->u[2] * s->v[1];
  g.n[1] = s->u[2] * s->v[0] - s->u[0] * s->v[2];
  g.n[2] = s->u[0] * s->v[1] - s->u[1] * s->v[0];
  const int *cp = mesh_cell_parts(m);
  for (hb_int c = 0; c < mesh_num_cells(m); c++) {
    int r[4];
    if (!cell_window(m, &g, c, r)) continue;
    for (int j = r[2]; j <= r[3]; j++)
      for (int i = r[0]; i <= r[1]; i++) {
        size_t k = (size_t)j * s->nx + i;
        double x[3], xi[3];
        if (part[k] >= 0) continue;
        pixel_point(&g, i, j, x);
        if (!mesh_cell_contains(m, c, x, xi)) continue;
        part[k] = cp[c];
        if (temp_px_k && temp_k) temp_px_k[k] = mesh_interp(m, c, xi, temp_k);
      }
  }
  if (!part_px) free(part);
  return HB_OK;
}

/* ---- outlines --------------------------------------------------------------------------- */

typedef struct seg_list {
  double (*seg)[4];
  hb_int n, cap;
} seg_list;

static int seg_add(seg_list *l, double a0, double b0, double a1, double b1, hb_error *err) {
  HB_CALL(hb_grow((void **)&l->seg, &l->cap, l->n + 1, sizeof *l->seg, err));
  double *q = l->seg[l->n++];
  q[0] = a0;
  q[1] = b0;
  q[2] = a1;
  q[3] = b1;
  return HB_OK;
}

/* Edges between pixels (i, j) and (i + di, j + dj) on line `line`, along `run` pixels;
 * a maximal run of differing neighbours becomes one segment. */
static int outline_lines(const rep_section *s, const int *part, int vertical, seg_list *l,
                         hb_error *err) {
  int nline = vertical ? s->nx - 1 : s->ny - 1, nrun = vertical ? s->ny : s->nx;
  double du = (s->u_max_m - s->u_min_m) / s->nx, dv = (s->v_max_m - s->v_min_m) / s->ny;
  for (int line = 0; line < nline; line++) {
    int start = -1;
    for (int t = 0; t <= nrun; t++) {
      int diff = 0;
      if (t < nrun) {
        size_t k0 = vertical ? (size_t)t * s->nx + line : (size_t)line * s->nx + t;
        size_t k1 = vertical ? k0 + 1 : k0 + (size_t)s->nx;
        diff = part[k0] != part[k1];
      }
      if (diff && start < 0) start = t;
      if (diff || start < 0) continue;
      if (vertical) {
        double a = s->u_min_m + (line + 1) * du;
        HB_CALL(seg_add(l, a, s->v_min_m + start * dv, a, s->v_min_m + t * dv, err));
      } else {
        double b = s->v_min_m + (line + 1) * dv;
        HB_CALL(seg_add(l, s->u_min_m + start * du, b, s->u_min_m + t * du, b, err));
      }
      start = -1;
    }
  }
  return HB_OK;
}

int rep_section_outline(const rep_section *s, const int *part_px, double (**seg)[4],
                        int *nseg, hb_error *err) {
  *seg = NULL;
  *nseg = 0;
  HB_CALL(check_section(s, err));
  seg_list l = {0};
  int rc;
  HB_TRY(outline_lines(s, part_px, 1, &l, err));
  HB_TRY(outline_lines(s, part_px, 0, &l, err));
  *seg = l.seg;
  *nseg = (int)l.n;
  return HB_OK;
done:
  free(l.seg);
  return rc;
}

/* ---- section plot ----------------------------------------------------------------------- */

/* "x [mm]" for a coordinate axis (with its sign), else "u [mm]". */
static void axis_label(const double d[3], const char *fallback, char *buf, size_t n) {
  static const char *AX[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; k++)
    if (fabs(fabs(d[k]) - 1) < 1e-9) {
      snprintf(buf, n, "%s%s [mm]", d[k] < 0 ? "−" : "", AX[k]);
      return;
    }
  snprintf(buf, n, "%s [mm]", fallback);
}

static void field_range(const double *t_c, size_t npx, double *lo, double *hi) {
  *lo = INFINITY;
  *hi = -INFINITY;
  for (size_t k = 0; k < npx; k++)
    if (!isnan(t_c[k])) {
      *lo = fmin(*lo, t_c[k]);
      *hi = fmax(*hi, t_c[k]);
    }
  if (!(*hi > *lo)) { /* uniform or empty: a 1 K wide bar around the value */
    double c = isfinite(*lo) ? *lo : 0;
    *lo = c - 0.5;
    *hi = c + 0.5;
  }
}

/* Raster corner (x, y) in pixel units -> plot coordinates (mm); PLplot passes corners
 * 0..nx, 0..ny, so pixel (i, j) covers exactly its part of the window. */
static void raster_to_plot(PLFLT x, PLFLT y, PLFLT *tx, PLFLT *ty, PLPointer data) {
  const double *a = data; /* u0, du, v0, dv */
  *tx = a[0] + x * a[1];
  *ty = a[2] + y * a[3];
}

static void draw_image(const rep_section *s, double *t_c, double lo, double hi, double mm) {
  PLFLT **rows = malloc(sizeof *rows * (size_t)s->nx);
  if (!rows) return;
  /* PLplot wants idata[ix][iy]; the raster is row-major in j: transpose via pointers is not
   * possible, so copy column-wise into t_c's second half. */
  size_t npx = (size_t)s->nx * s->ny;
  for (int i = 0; i < s->nx; i++) {
    rows[i] = t_c + npx + (size_t)i * s->ny;
    for (int j = 0; j < s->ny; j++) rows[i][j] = t_c[(size_t)j * s->nx + i];
  }
  double map[4] = {s->u_min_m * mm, (s->u_max_m - s->u_min_m) * mm / s->nx, s->v_min_m * mm,
                   (s->v_max_m - s->v_min_m) * mm / s->ny};
  plimagefr((PLFLT_MATRIX)rows, s->nx, s->ny, s->u_min_m * mm, s->u_max_m * mm, s->v_min_m * mm,
            s->v_max_m * mm, lo, hi, lo, hi, raster_to_plot, map);
  free(rows);
}

static void draw_outlines(const double (*seg)[4], int nseg, double mm) {
  plcol0(COL_FG);
  plwidth(1.0);
  for (int k = 0; k < nseg; k++)
    pljoin(seg[k][0] * mm, seg[k][1] * mm, seg[k][2] * mm, seg[k][3] * mm);
}

static void draw_probes(const rep_section *s, double px_m, double mm) {
  double n[3] = {s->u[1] * s->v[2] - s->u[2] * s->v[1], s->u[2] * s->v[0] - s->u[0] * s->v[2],
                 s->u[0] * s->v[1] - s->u[1] * s->v[0]};
  plschr(0, 0.7);
  for (int p = 0; p < s->nprobes; p++) {
    const double *x = s->probes[p].x;
    double q[3] = {x[0] - s->origin_m[0], x[1] - s->origin_m[1], x[2] - s->origin_m[2]};
    double a = dot3(q, s->u), b = dot3(q, s->v);
    if (fabs(dot3(q, n)) > px_m || a < s->u_min_m || a > s->u_max_m || b < s->v_min_m ||
        b > s->v_max_m)
      continue;
    PLFLT pa = a * mm, pb = b * mm;
    plcol0(COL_MARK);
    plssym(0, 0.9);
    plpoin(1, &pa, &pb, 17); /* filled dot */
    plcol0(COL_FG);
    plssym(0, 0.6);
    plpoin(1, &pa, &pb, 4); /* ring around it */
    plptex(pa + 0.008 * (s->u_max_m - s->u_min_m) * mm, pb, 1, 0, 0, s->probes[p].name);
  }
  plschr(0, 1.0);
}

/* cmap1 from lo to hi right of the viewport, labelled `text`. */
static void draw_colour_bar(double lo, double hi, const char *text) {
  PLFLT cw, ch;
  PLINT label_opt[] = {PL_COLORBAR_LABEL_RIGHT};
  const char *label[] = {text};
  const char *axis[] = {"bcvtm"};
  PLFLT ticks[] = {0};
  PLINT sub[] = {0}, nval[] = {2};
  PLFLT vals[2] = {lo, hi};
  const PLFLT *valp[] = {vals};
  plcol0(COL_FG);
  /* IMAGE, not GRADIENT: the cairo driver of PLplot 5.15 leaks its gradient pattern */
  plcolorbar(&cw, &ch, PL_COLORBAR_IMAGE | PL_COLORBAR_CAP_NONE,
             PL_POSITION_RIGHT | PL_POSITION_OUTSIDE | PL_POSITION_VIEWPORT, 0.03, 0, 0.04,
             0.9, COL_BG, COL_FG, 1, 0, 0, COL_FG, 1, 1, label_opt, label, 1, axis, ticks,
             sub, nval, valp);
}

/* Default PNG height: the window's aspect over about 80 % of the width, plus the margins. */
static int section_height_px(const rep_section *s, const rep_plot_opts *o) {
  int w = o && o->width_px ? o->width_px : 1000;
  double aspect = (s->v_max_m - s->v_min_m) / (s->u_max_m - s->u_min_m);
  double h = 0.80 * w * aspect + 0.12 * w;
  return h < 300 ? 300 : h > 2 * w ? 2 * w : (int)lround(h);
}

int rep_plot_section(const char *path, const mesh *m, const double *temp_k,
                     const rep_section *s, const rep_plot_opts *opts, hb_error *err) {
  int w, h, rc, nseg = 0;
  double (*seg)[4] = NULL;
  if (!temp_k) return hb_fail(err, HB_ERR_VALUE, "plot section: temp_k is NULL");
  HB_CALL(check_section(s, err));
  HB_CALL(page_size(opts, 1000, section_height_px(s, opts), &w, &h, err));
  size_t npx = (size_t)s->nx * s->ny;
  double *t = hb_calloc(2 * npx, sizeof *t, err);
  int *part = t ? hb_calloc(npx, sizeof *part, err) : NULL;
  plot_page pg = {0};
  if (!part) {
    rc = HB_ERR_MEM;
    goto done;
  }
  HB_TRY(rep_section_sample(m, temp_k, s, t, part, err));
  HB_TRY(rep_section_outline(s, part, &seg, &nseg, err));
  for (size_t k = 0; k < npx; k++) t[k] -= HB_KELVIN_OFFSET; /* NaN stays NaN */
  double lo, hi, mm = 1000, px_m = (s->u_max_m - s->u_min_m) / s->nx;
  field_range(t, npx, &lo, &hi);
  char xl[64], yl[64];
  axis_label(s->u, "u", xl, sizeof xl);
  axis_label(s->v, "v", yl, sizeof yl);
  HB_TRY(page_open(&pg, path, w, h, err));
  viewport_chars(6.5, 12, 4.5, 3.5, (s->v_max_m - s->v_min_m) / (s->u_max_m - s->u_min_m));
  plwind(s->u_min_m * mm, s->u_max_m * mm, s->v_min_m * mm, s->v_max_m * mm);
  draw_image(s, t, lo, hi, mm);
  draw_outlines((const double(*)[4])seg, nseg, mm);
  draw_probes(s, px_m, mm);
  plcol0(COL_FG);
  plbox("bcnst", 0, 0, "bcnstv", 0, 0);
  plmtex("b", 3.0, 0.5, 0.5, xl);
  plmtex("l", 4.0, 0.5, 0.5, yl);
  draw_colour_bar(lo, hi, "Temperature [°C]");
  title_text(opts && opts->title ? opts->title : "Temperature in the section", 1.6);
  rc = page_commit(&pg, err);
done:
  if (rc < 0) page_abort(&pg);
  free(seg);
  free(part);
  free(t);
  return rc;
}

/* ---- history ---------------------------------------------------------------------------- */

static int check_history(int n, const double *t_s, int nseries, const char *const *names,
                         const double *const *temp_k, const double *speed_kmh, hb_error *err) {
  if (n < 2) return hb_fail(err, HB_ERR_VALUE, "plot history: n = %d must be >= 2", n);
  if (nseries < 0 || nseries > 100 || (nseries == 0 && !speed_kmh))
    return hb_fail(err, HB_ERR_VALUE, "plot history: nseries = %d must be 1..100 (0 with a "
                   "speed)", nseries);
  if (!t_s) return hb_fail(err, HB_ERR_VALUE, "plot history: t_s is NULL");
  HB_CALL(check_finite(t_s, n, "plot history: t_s", err));
  for (int i = 1; i < n; i++)
    if (!(t_s[i] > t_s[i - 1]))
      return hb_fail(err, HB_ERR_VALUE, "plot history: t_s must increase (t_s[%d] = %g s, "
                     "t_s[%d] = %g s)", i - 1, t_s[i - 1], i, t_s[i]);
  if (nseries) HB_CALL(check_strings(names, nseries, "plot history: names", err));
  if (nseries && !temp_k) return hb_fail(err, HB_ERR_VALUE, "plot history: temp_k is NULL");
  for (int k = 0; k < nseries; k++) {
    char what[160];
    if (!temp_k[k]) return hb_fail(err, HB_ERR_VALUE, "plot history: temp_k[%d] (%s) is NULL", k, names[k]);
    snprintf(what, sizeof what, "plot history: temp_k (%s)", names[k]);
    HB_CALL(check_finite_or_nan(temp_k[k], n, what, err)); /* NaN: a missing sample */
  }
  if (speed_kmh) HB_CALL(check_finite(speed_kmh, n, "plot history: speed_kmh", err));
  return HB_OK;
}

/* Seconds per unit and the unit's name: h for runs of 2 h and more, else min or s. */
static double time_unit(double span_s, const char **name) {
  if (span_s >= 7200) {
    *name = "Time [h]";
    return 3600;
  }
  *name = span_s >= 120 ? "Time [min]" : "Time [s]";
  return span_s >= 120 ? 60 : 1;
}

typedef struct history {
  int n, nseries;
  const double *const *temp_k;
  const double *speed_kmh;
  double *tx, *y; /* time (or the varied quantity) in the plot's unit; scratch */
  const int *dashed; /* NULL: styles by series index; else 1 = dashed line for series k */
  int markers;       /* points drawn at the samples */
} history;

static int series_style(const history *hs, int k) {
  return hs->dashed ? 1 + (hs->dashed[k] != 0) : 1 + (k / NUM_SERIES_COLOURS) % 8;
}

/* Series k in °C as lines through its finite samples (a NaN breaks the line). */
static void draw_series(const history *hs, int k) {
  int start = 0;
  for (int i = 0; i <= hs->n; i++) {
    int finite = i < hs->n && isfinite(hs->temp_k[k][i]);
    if (finite) hs->y[i] = hs->temp_k[k][i] - HB_KELVIN_OFFSET;
    if (!finite) {
      if (i - start > 1) plline(i - start, hs->tx + start, hs->y + start);
      if (hs->markers)
        for (int j = start; j < i; j++) plpoin(1, hs->tx + j, hs->y + j, 17);
      start = i + 1;
    }
  }
}

static void draw_speed(const history *hs, double t0, double t1) {
  double vmax = 0;
  for (int i = 0; i < hs->n; i++) vmax = fmax(vmax, hs->speed_kmh[i]);
  double lo, hi;
  nice_range(0, vmax > 0 ? vmax * 1.05 : 1, &lo, &hi);
  plwind(t0, t1, 0, hi);
  /* the area under the speed curve: polygon of the curve closed along v = 0 */
  double *px = hs->y, *py = hs->y + hs->n + 2;
  for (int i = 0; i < hs->n; i++) {
    px[i] = hs->tx[i];
    py[i] = fmax(hs->speed_kmh[i], 0);
  }
  px[hs->n] = hs->tx[hs->n - 1];
  px[hs->n + 1] = hs->tx[0];
  py[hs->n] = py[hs->n + 1] = 0;
  plcol0(COL_SPEED_FILL);
  plfill(hs->n + 2, px, py);
  plcol0(COL_SPEED);
  plwidth(1.5);
  plline(hs->n, px, py);
  plwidth(1.0);
  plcol0(COL_FG);
  plbox("", 0, 0, "cmstv", 0, 0);
  plmtex("r", 4.4, 0.5, 0.5, "Speed [km/h]");
}

static void draw_temps(const history *hs, double t0, double t1) {
  double a = INFINITY, b = -INFINITY, lo, hi;
  for (int k = 0; k < hs->nseries; k++)
    for (int i = 0; i < hs->n; i++)
      if (isfinite(hs->temp_k[k][i])) {
        a = fmin(a, hs->temp_k[k][i] - HB_KELVIN_OFFSET);
        b = fmax(b, hs->temp_k[k][i] - HB_KELVIN_OFFSET);
      }
  if (!(a <= b)) a = 0, b = 1;
  nice_range(a, b, &lo, &hi);
  plwind(t0, t1, lo, hi);
  plcol0(COL_GRID);
  plbox("g", 0, 0, "g", 0, 0);
  for (int k = 0; k < hs->nseries; k++) {
    plcol0(COL_SERIES + k % NUM_SERIES_COLOURS);
    pllsty(series_style(hs, k));
    plwidth(2.0);
    draw_series(hs, k);
  }
  pllsty(1);
  plwidth(1.0);
  plcol0(COL_FG);
  plbox("bcnst", 0, 0, hs->speed_kmh ? "bnstv" : "bcnstv", 0, 0);
  plmtex("l", 3.8, 0.5, 0.5, "Temperature [°C]");
}

static void draw_legend(const history *hs, const char *const *names, int ncol) {
  int nl = hs->nseries + (hs->speed_kmh != NULL);
  PLINT opt[101], tcol[101], lcol[101], lsty[101];
  PLFLT lwid[101];
  const char *text[101];
  for (int k = 0; k < nl; k++) {
    int is_speed = k == hs->nseries;
    opt[k] = PL_LEGEND_LINE;
    tcol[k] = COL_FG;
    lcol[k] = is_speed ? COL_SPEED : COL_SERIES + k % NUM_SERIES_COLOURS;
    lsty[k] = is_speed ? 1 : series_style(hs, k);
    lwid[k] = is_speed ? 4.0 : 2.0;
    text[k] = is_speed ? "speed" : names[k];
  }
  PLFLT lw, lh;
  int nrow = (nl + ncol - 1) / ncol;
  pllegend(&lw, &lh, PL_LEGEND_ROW_MAJOR, PL_POSITION_TOP | PL_POSITION_OUTSIDE, 0, 0.02, 0.06,
           COL_BG, COL_FG, 1, nrow, ncol, nl, opt, 0.8, 0.9, 1.8, 0, tcol, text, NULL, NULL,
           NULL, NULL, lcol, lsty, lwid, NULL, NULL, NULL, NULL);
}

int rep_plot_history(const char *path, int n, const double *t_s, int nseries,
                     const char *const *names, const double *const *temp_k,
                     const double *speed_kmh, const rep_plot_opts *opts, hb_error *err) {
  int w, h, rc;
  HB_CALL(check_history(n, t_s, nseries, names, temp_k, speed_kmh, err));
  HB_CALL(page_size(opts, 1000, 625, &w, &h, err));
  history hs = {n, nseries, temp_k, speed_kmh, NULL, NULL, NULL, 0};
  hs.tx = hb_calloc(3 * (size_t)n + 4, sizeof *hs.tx, err);
  if (!hs.tx) return HB_ERR_MEM;
  hs.y = hs.tx + n;
  const char *tname;
  double unit = time_unit(t_s[n - 1] - t_s[0], &tname);
  for (int i = 0; i < n; i++) hs.tx[i] = t_s[i] / unit;
  int nl = nseries + (speed_kmh != NULL), ncol = nl < 5 ? nl : 5, nrow = (nl + ncol - 1) / ncol;
  plot_page pg;
  HB_TRY(page_open(&pg, path, w, h, err));
  viewport_chars(6, speed_kmh ? 6 : 2, 4.5, 3.8 + 1.9 * nrow, 0);
  if (speed_kmh) draw_speed(&hs, hs.tx[0], hs.tx[n - 1]);
  draw_temps(&hs, hs.tx[0], hs.tx[n - 1]);
  plmtex("b", 3.0, 0.5, 0.5, tname);
  draw_legend(&hs, names, ncol);
  title_text(opts && opts->title ? opts->title : "Temperature history", nrow * 1.9 + 2.2);
  rc = page_commit(&pg, err);
done:
  free(hs.tx);
  return rc;
}

/* Temperatures against a varied quantity (a study): the history's axes and legend without
 * the speed, markers at the points, NaN samples left out. */
int rep_plot_lines(const char *path, int n, const double *x, const char *xlabel, int nseries,
                   const char *const *names, const double *const *temp_k, const int *dashed,
                   const rep_plot_opts *opts, hb_error *err) {
  int w, h, rc;
  if (n < 2) return hb_fail(err, HB_ERR_VALUE, "plot lines: n = %d must be >= 2", n);
  if (nseries < 1 || nseries > 100)
    return hb_fail(err, HB_ERR_VALUE, "plot lines: nseries = %d must be 1..100", nseries);
  HB_CALL(check_finite(x, n, "plot lines: x", err));
  for (int i = 1; i < n; i++)
    if (!(x[i] > x[i - 1])) return hb_fail(err, HB_ERR_VALUE, "plot lines: x must increase");
  HB_CALL(check_strings(names, nseries, "plot lines: names", err));
  HB_CALL(page_size(opts, 1000, 625, &w, &h, err));
  history hs = {n, nseries, temp_k, NULL, NULL, NULL, dashed, 1};
  hs.tx = hb_calloc(2 * (size_t)n + 2, sizeof *hs.tx, err);
  if (!hs.tx) return HB_ERR_MEM;
  hs.y = hs.tx + n;
  memcpy(hs.tx, x, (size_t)n * sizeof *x);
  int ncol = nseries < 4 ? nseries : 4, nrow = (nseries + ncol - 1) / ncol;
  double pad = 0.02 * (x[n - 1] - x[0]);
  plot_page pg;
  HB_TRY(page_open(&pg, path, w, h, err));
  viewport_chars(6, 2, 4.5, 3.8 + 1.9 * nrow, 0);
  draw_temps(&hs, x[0] - pad, x[n - 1] + pad);
  plmtex("b", 3.0, 0.5, 0.5, xlabel ? xlabel : "");
  draw_legend(&hs, names, ncol);
  title_text(opts && opts->title ? opts->title : "Temperatures", nrow * 1.9 + 2.2);
  rc = page_commit(&pg, err);
done:
  free(hs.tx);
  return rc;
}

/* ---- xy: lines with labelled vertical marks --------------------------------------------- */

static int check_xy(int n, const double *x, int nseries, const char *const *names,
                    const double *const *y, const rep_xy_plot *xy, hb_error *err) {
  if (n < 2) return hb_fail(err, HB_ERR_VALUE, "plot xy: n = %d must be >= 2", n);
  if (nseries < 1 || nseries > NUM_SERIES_COLOURS)
    return hb_fail(err, HB_ERR_VALUE, "plot xy: nseries = %d must be 1..%d", nseries,
                   NUM_SERIES_COLOURS);
  if (!x || !y || !xy) return hb_fail(err, HB_ERR_VALUE, "plot xy: x, y or xy is NULL");
  HB_CALL(check_finite(x, n, "plot xy: x", err));
  for (int i = 1; i < n; i++)
    if (!(x[i] > x[i - 1])) return hb_fail(err, HB_ERR_VALUE, "plot xy: x must increase");
  HB_CALL(check_strings(names, nseries, "plot xy: names", err));
  for (int k = 0; k < nseries; k++) {
    if (!y[k]) return hb_fail(err, HB_ERR_VALUE, "plot xy: y[%d] is NULL", k);
    HB_CALL(check_finite(y[k], n, "plot xy: y", err));
  }
  if (xy->nmarks < 0 || (xy->nmarks > 0 && (!xy->mark_x || !xy->mark_labels)))
    return hb_fail(err, HB_ERR_VALUE, "plot xy: %d marks without positions or labels",
                   xy->nmarks);
  if (xy->nmarks > 0) HB_CALL(check_strings(xy->mark_labels, xy->nmarks, "plot xy: labels", err));
  return HB_OK;
}

/* y range over the samples with x in [x0, x1] (log10 values for a log axis). */
static void xy_range(int n, const double *x, int nseries, const double *const *y, int log_y,
                     double x0, double x1, double *lo, double *hi) {
  double a = INFINITY, b = -INFINITY;
  for (int k = 0; k < nseries; k++)
    for (int i = 0; i < n; i++) {
      if (x[i] < x0 || x[i] > x1 || (log_y && !(y[k][i] > 0))) continue;
      double v = log_y ? log10(y[k][i]) : y[k][i];
      a = fmin(a, v), b = fmax(b, v);
    }
  if (!(a <= b)) a = 0, b = 1;
  if (log_y) {
    *lo = floor(fmax(a, b - 6)), *hi = ceil(b + 0.05); /* six decades at most */
    if (*hi <= *lo) *hi = *lo + 1;
  } else {
    nice_range(a, b + 0.05 * (b - a), lo, hi);
  }
}

/* "f_i-f_s" -> "f#di#u-f#ds#u": an underscore subscripts the letters and digits after it, in
 * PLplot's escapes (#d down, #u up), so marker labels read as the symbols they name. */
static void subscripted(const char *in, char *out, size_t n) {
  size_t k = 0;
  for (const char *c = in; *c && k + 8 < n; c++) {
    if (*c != '_' || !isalnum((unsigned char)c[1])) {
      out[k++] = *c;
      continue;
    }
    out[k++] = '#', out[k++] = 'd';
    for (c++; isalnum((unsigned char)*c) && k + 4 < n; c++) out[k++] = *c;
    out[k++] = '#', out[k++] = 'u';
    c--;
  }
  out[k] = 0;
}

static void xy_marks(const rep_xy_plot *xy, double x0, double x1, double ylo, double yhi) {
  plcol0(COL_FG);
  plschr(0, 0.7);
  double prev = -INFINITY;
  int low = 0;
  for (int m = 0; m < xy->nmarks; m++) {
    double xm = xy->mark_x[m];
    if (!(xm >= x0 && xm <= x1)) continue;
    low = fabs(xm - prev) < 0.03 * (x1 - x0) ? !low : 0; /* close neighbours: staggered */
    prev = xm;
    PLFLT lx[2] = {xm, xm}, ly[2] = {ylo, yhi};
    pllsty(3);
    plline(2, lx, ly);
    pllsty(1);
    /* label along the line, at its top, inside the box */
    char label[128];
    subscripted(xy->mark_labels[m], label, sizeof label);
    plptex(xm, yhi - (low ? 0.2 : 0.02) * (yhi - ylo), 0, -1, 0.0, label);
  }
  plschr(0, 1.0);
}

static void xy_legend(int nseries, const char *const *names) {
  PLINT opt[NUM_SERIES_COLOURS], tcol[NUM_SERIES_COLOURS], lcol[NUM_SERIES_COLOURS],
      lsty[NUM_SERIES_COLOURS];
  PLFLT lwid[NUM_SERIES_COLOURS], lw, lh;
  for (int k = 0; k < nseries; k++)
    opt[k] = PL_LEGEND_LINE, tcol[k] = COL_FG, lcol[k] = COL_SERIES + k, lsty[k] = 1,
    lwid[k] = 2.0;
  pllegend(&lw, &lh, PL_LEGEND_ROW_MAJOR, PL_POSITION_TOP | PL_POSITION_OUTSIDE, 0, 0.02, 0.06,
           COL_BG, COL_FG, 1, 1, nseries, nseries, opt, 0.8, 0.9, 1.8, 0, tcol,
           (const char **)names, NULL, NULL, NULL, NULL, lcol, lsty, lwid, NULL, NULL, NULL,
           NULL);
}

int rep_plot_xy(const char *path, int n, const double *x, int nseries, const char *const *names,
                const double *const *y, const rep_xy_plot *xy, const rep_plot_opts *opts,
                hb_error *err) {
  int w, h, rc;
  HB_CALL(check_xy(n, x, nseries, names, y, xy, err));
  HB_CALL(page_size(opts, 1000, 625, &w, &h, err));
  double x0 = x[0], x1 = x[n - 1], ylo, yhi;
  if (xy->x_lo < xy->x_hi) x0 = xy->x_lo, x1 = xy->x_hi;
  xy_range(n, x, nseries, y, xy->log_y, x0, x1, &ylo, &yhi);
  double *yy = hb_calloc((size_t)n, sizeof *yy, err);
  if (!yy) return HB_ERR_MEM;
  plot_page pg;
  HB_TRY(page_open(&pg, path, w, h, err));
  viewport_chars(7, 2, 4.5, 5.7, 0);
  plwind(x0, x1, ylo, yhi);
  plcol0(COL_GRID);
  plbox("g", 0, 0, "g", 0, 0);
  for (int k = 0; k < nseries; k++) {
    plcol0(COL_SERIES + k);
    plwidth(1.2);
    int start = 0; /* a log axis breaks the line at values <= 0 */
    for (int i = 0; i <= n; i++) {
      int ok = i < n && (!xy->log_y || y[k][i] > 0);
      if (ok) yy[i] = xy->log_y ? log10(y[k][i]) : y[k][i];
      if (!ok) {
        if (i - start > 1) plline(i - start, (PLFLT *)x + start, yy + start);
        start = i + 1;
      }
    }
  }
  plwidth(1.0);
  xy_marks(xy, x0, x1, ylo, yhi);
  plcol0(COL_FG);
  plbox("bcnst", 0, 0, xy->log_y ? "bcnstvl" : "bcnstv", 0, 0);
  plmtex("l", 4.8, 0.5, 0.5, xy->ylabel ? xy->ylabel : "");
  plmtex("b", 3.0, 0.5, 0.5, xy->xlabel ? xy->xlabel : "");
  xy_legend(nseries, names);
  title_text(opts && opts->title ? opts->title : "", 4.1);
  rc = page_commit(&pg, err);
done:
  free(yy);
  return rc;
}

/* ---- grid: a coloured table ------------------------------------------------------------- */

#define GRID_MAX_ROWS 64
#define GRID_MAX_COLS 16

typedef struct grid_plot {
  int nrows, ncols;
  const char *const *row_labels;
  const char *const *col_labels;
  const double *value; /* row-major, NaN: no cell */
  double limit;        /* the colour map spans -limit..limit */
} grid_plot;

static int check_grid(int nrows, int ncols, const char *const *row_labels,
                      const char *const *col_labels, const double *value, hb_error *err) {
  if (nrows < 1 || nrows > GRID_MAX_ROWS)
    return hb_fail(err, HB_ERR_VALUE, "plot grid: nrows = %d must be 1..%d", nrows,
                   GRID_MAX_ROWS);
  if (ncols < 1 || ncols > GRID_MAX_COLS)
    return hb_fail(err, HB_ERR_VALUE, "plot grid: ncols = %d must be 1..%d", ncols,
                   GRID_MAX_COLS);
  HB_CALL(check_strings(row_labels, nrows, "plot grid: row_labels", err));
  HB_CALL(check_strings(col_labels, ncols, "plot grid: col_labels", err));
  if (!value) return hb_fail(err, HB_ERR_VALUE, "plot grid: value is NULL");
  for (int k = 0; k < nrows * ncols; k++)
    if (isinf(value[k]))
      return hb_fail(err, HB_ERR_VALUE, "plot grid: value[%d] (row %s, column %s) is not "
                     "finite (%g)", k, row_labels[k / ncols], col_labels[k % ncols], value[k]);
  return check_finite_or_nan(value, nrows * ncols, "plot grid: value", err);
}

/* Position 0..1 of v in the colour map. */
static double grid_frac(const grid_plot *g, double v) {
  double f = 0.5 + 0.5 * v / g->limit;
  return f < 0 ? 0 : f > 1 ? 1 : f;
}

/* A cell of colour-map position f is dark when its relative luminance (WCAG 2, of the
 * sRGB colour interpolated as plscmap1l does) is below 0.179, where black and white text
 * have the same contrast ratio on it. */
static int grid_dark(double f) {
  static const double W[3] = {0.2126, 0.7152, 0.0722};
  double x = f * (NUM_RDBU - 1);
  int k = x >= NUM_RDBU - 1 ? NUM_RDBU - 2 : (int)x;
  double t = x - k, y = 0;
  for (int c = 0; c < 3; c++) {
    double s = (RDBU[k][c] + t * (RDBU[k + 1][c] - RDBU[k][c])) / 255;
    y += W[c] * (s <= 0.04045 ? s / 12.92 : pow((s + 0.055) / 1.055, 2.4));
  }
  return y < 0.179;
}

/* The text of cell k: its value with 2 decimals, or a dash for no value. */
static void grid_text(const grid_plot *g, int k, char *buf, size_t n) {
  if (isnan(g->value[k]))
    snprintf(buf, n, "—");
  else
    format_value(buf, n, g->value[k], 2);
}

/* Size of the cell texts: the widest within 80 % of a cell's width, the height within 60 %
 * of its height, at most the normal size; 0 (none) below 0.35 of it. */
static double grid_text_scale(const grid_plot *g, double cell_w_mm, double cell_h_mm) {
  PLFLT def, ht;
  plgchr(&def, &ht);
  double widest = 0.1;
  for (int k = 0; k < g->nrows * g->ncols; k++) {
    char txt[64];
    grid_text(g, k, txt, sizeof txt);
    widest = fmax(widest, text_width(txt));
  }
  double s = fmin(1.0, fmin(0.6 * cell_h_mm / ht, 0.8 * cell_w_mm / (ht * widest)));
  return s < 0.35 ? 0 : s;
}

/* Cells in world units: column c spans x = c..c+1, row r (0 at the top) y = nrows-1-r..nrows-r. */
static void draw_cells(const grid_plot *g, double text_scale) {
  plschr(0, text_scale > 0 ? text_scale : 1.0);
  for (int r = 0; r < g->nrows; r++)
    for (int c = 0; c < g->ncols; c++) {
      int k = r * g->ncols + c;
      double v = g->value[k], y0 = g->nrows - 1 - r, f = grid_frac(g, v);
      PLFLT x[4] = {c, c + 1, c + 1, c}, y[4] = {y0, y0, y0 + 1, y0 + 1};
      if (isnan(v))
        plcol0(COL_NODATA);
      else
        plcol1(f);
      plfill(4, x, y);
      if (text_scale <= 0) continue;
      char txt[64];
      grid_text(g, k, txt, sizeof txt);
      plcol0(!isnan(v) && grid_dark(f) ? COL_BG : COL_FG);
      plptex(c + 0.5, y0 + 0.5, 1, 0, 0.5, txt);
    }
  plschr(0, 1.0);
  plcol0(COL_BG); /* white rules between the cells */
  for (int c = 1; c < g->ncols; c++) pljoin(c, 0, c, g->nrows);
  for (int r = 1; r < g->nrows; r++) pljoin(0, r, g->ncols, r);
}

/* Row labels right-aligned left of their rows, at size scale. */
static void draw_row_labels(const grid_plot *g, double scale) {
  plcol0(COL_FG);
  plschr(0, scale);
  for (int r = 0; r < g->nrows; r++)
    plmtex("lv", 0.6 / scale, (g->nrows - r - 0.5) / g->nrows, 1.0, g->row_labels[r]);
  plschr(0, 1.0);
}

static void draw_grid(const grid_plot *g, const char *unit, const char *title) {
  PLFLT def, ht, sx0, sx1, sy0, sy1;
  plgspa(&sx0, &sx1, &sy0, &sy1);
  double page_w = sx1 - sx0, page_h = sy1 - sy0, bottom = 1.0, right = 11;
  plgchr(&def, &ht);
  /* PLplot's character height grows with the page's height too: on a tall table keep
   * that of a 1000 x 625 page of the same width (1.625 % of the width) */
  if (ht > 0.01625 * page_w) plschr(def * 0.01625 * page_w / ht, 1.0);
  plgchr(&def, &ht);
  double widest = 0.1;
  for (int r = 0; r < g->nrows; r++) widest = fmax(widest, text_width(g->row_labels[r]));
  /* the row labels sized for column labels across (top margin 6.2) and at most 30 % of
   * the width; the columns' slots from the margin they leave; the row labels again for
   * the rows' real height */
  double max_left = 0.3 * page_w / ht;
  double row_scale = fmin(1.0, 0.7 * (page_h / ht - bottom - 6.2) / g->nrows);
  row_scale = fmin(row_scale, fmax(0.5, (max_left - 1.5) / widest));
  double left = fmin(1.5 + widest * row_scale, max_left);
  double cell_w = (page_w - (left + right) * ht) / g->ncols;
  label_fit lf = label_fit_edge(g->ncols, g->col_labels, cell_w, 0.3 * page_h);
  double top = lf.margin + 3.0;
  double cell_h = (page_h - (bottom + top) * ht) / g->nrows;
  row_scale = fmin(row_scale, 0.7 * cell_h / ht);
  viewport_chars(left, right, bottom, top, 0);
  plwind(0, g->ncols, 0, g->nrows);
  draw_cells(g, grid_text_scale(g, cell_w, cell_h));
  plcol0(COL_FG);
  plbox("bc", 0, 0, "bc", 0, 0);
  draw_row_labels(g, row_scale);
  draw_edge_labels('t', g->ncols, g->col_labels, &lf);
  draw_colour_bar(-g->limit, g->limit, unit);
  title_text(title, lf.margin + 1.3);
}

/* Default PNG height: rows half as tall as the columns are wide, 2.2 to 6.4 % of the width
 * each, plus the margins. */
static int grid_height_px(int nrows, int ncols, const rep_plot_opts *o) {
  int w = o && o->width_px ? o->width_px : 1000;
  double col_px = 0.74 * w / ncols, row_px = fmin(fmax(0.5 * col_px, 0.022 * w), 0.064 * w);
  double h = 0.16 * w + nrows * row_px;
  return h < 300 ? 300 : h > PLOT_MAX_PX ? PLOT_MAX_PX : (int)lround(h);
}

int rep_plot_grid(const char *path, const char *title, int nrows, int ncols,
                  const char *const *row_labels, const char *const *col_labels,
                  const double *value, const char *unit, const rep_plot_opts *opts,
                  hb_error *err) {
  int w, h;
  HB_CALL(check_grid(nrows, ncols, row_labels, col_labels, value, err));
  HB_CALL(page_size(opts, 1000, grid_height_px(nrows, ncols, opts), &w, &h, err));
  grid_plot g = {nrows, ncols, row_labels, col_labels, value, 1e-6};
  for (int k = 0; k < nrows * ncols; k++)
    if (!isnan(value[k])) g.limit = fmax(g.limit, fabs(value[k]));
  if (!title) title = opts && opts->title ? opts->title : "Values";
  plot_page pg;
  HB_CALL(page_open(&pg, path, w, h, err));
  set_cmap1(RDBU, NUM_RDBU);
  draw_grid(&g, unit ? unit : "", title);
  return page_commit(&pg, err);
}
