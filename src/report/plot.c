/* report/plot — PNG plots with PLplot (pngcairo): component bars, a section temperature
 * map with part outlines, and histories.
 *
 * PLplot keeps a current stream and exits the process on some errors (plexit), so every
 * plot makes its own stream, checks beforehand what PLplot would otherwise fail on (the
 * driver exists, the temporary file can be written) and ends the stream with plend1. The
 * pngcairo driver writes the whole PNG at the end of the page; the file is renamed to its
 * final name only when it is a complete PNG (signature, IHDR, IEND at the end). */
#include "report/report.h"

#include <errno.h>
#include <math.h>
#include <plplot.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define PLOT_MAX_PX 8000
#define PLOT_MIN_PX 64
#define RASTER_MAX 10000

/* cmap0 entries */
enum { COL_BG, COL_FG, COL_GRID, COL_BAR, COL_SPEED_FILL, COL_SPEED, COL_MARK, COL_SERIES };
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

static void set_colours(void) {
  plscmap0n(COL_SERIES + NUM_SERIES_COLOURS);
  plscol0(COL_BG, 255, 255, 255);
  plscol0(COL_FG, 0, 0, 0);
  plscol0(COL_GRID, 222, 222, 222);
  plscol0(COL_BAR, 70, 120, 170);
  plscol0(COL_SPEED_FILL, 232, 232, 232);
  plscol0(COL_SPEED, 150, 150, 150);
  plscol0(COL_MARK, 255, 255, 255);
  for (int k = 0; k < NUM_SERIES_COLOURS; k++)
    plscol0(COL_SERIES + k, SERIES_RGB[k][0], SERIES_RGB[k][1], SERIES_RGB[k][2]);
  PLFLT pos[9], r[9], g[9], b[9];
  for (int i = 0; i < 9; i++) {
    pos[i] = i / 8.0;
    r[i] = VIRIDIS[i][0] / 255;
    g[i] = VIRIDIS[i][1] / 255;
    b[i] = VIRIDIS[i][2] / 255;
  }
  plscmap1n(256);
  plscmap1l(1, 9, pos, r, g, b, NULL);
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
    return hb_fail(err, HB_ERR_IO, "%s: cannot rename from %s: %s", pg->path, pg->tmp,
                   strerror(e));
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

/* Title above the viewport, disp character heights (of the normal size) above it. */
static void title_text(const char *title, double disp) {
  plcol0(COL_FG);
  plschr(0, 1.25);
  plmtex("t", disp / 1.25, 0.5, 0.5, title);
  plschr(0, 1.0);
}

/* ---- bars ------------------------------------------------------------------------------- */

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

static void bar_range(int n, const double *t_c, const double *lo_c, const double *hi_c,
                      double *ylo, double *yhi) {
  double a = INFINITY, b = -INFINITY;
  for (int i = 0; i < n; i++) {
    a = fmin(a, lo_c ? lo_c[i] : t_c[i]);
    b = fmax(b, hi_c ? hi_c[i] : t_c[i]);
  }
  a = fmin(a, 0); /* bars start at 0 °C unless a value is below it */
  nice_range(a, b + 0.12 * (b - a > 0 ? b - a : 1), ylo, yhi);
}

static void draw_bar(int i, double base, double t_c, const double *lo_c, const double *hi_c) {
  PLFLT x[4] = {i + 0.18, i + 0.82, i + 0.82, i + 0.18}, y[4] = {base, base, t_c, t_c};
  plcol0(COL_BAR);
  plfill(4, x, y);
  double top = t_c;
  plcol0(COL_FG);
  if (lo_c && hi_c) {
    plwidth(1.5);
    pljoin(i + 0.5, lo_c[i], i + 0.5, hi_c[i]);
    pljoin(i + 0.4, lo_c[i], i + 0.6, lo_c[i]);
    pljoin(i + 0.4, hi_c[i], i + 0.6, hi_c[i]);
    plwidth(1.0);
    top = hi_c[i];
  }
  char txt[64];
  snprintf(txt, sizeof txt, "%.1f", t_c);
  PLFLT wx0, wx1, wy0, wy1, def, ht, vx0, vx1, vy0, vy1, sx0, sx1, sy0, sy1;
  plgvpw(&wx0, &wx1, &wy0, &wy1);
  plgchr(&def, &ht);
  plgvpd(&vx0, &vx1, &vy0, &vy1);
  plgspa(&sx0, &sx1, &sy0, &sy1);
  /* plptex centres the text vertically on its point: lift it by 0.9 character heights */
  double lift = 0.9 * ht / ((vy1 - vy0) * (sy1 - sy0)) * (wy1 - wy0);
  plptex(i + 0.5, top + lift, 1, 0, 0.5, txt);
}

/* Label length in characters, counting UTF-8 code points. */
static int text_chars(const char *s) {
  int n = 0;
  for (; *s; s++) n += ((unsigned char)*s & 0xC0) != 0x80;
  return n;
}

static void draw_bars(int n, const char *const *labels, const double *t_c, const double *lo_c,
                     const double *hi_c, const char *title) {
  PLFLT def, ht, sx0, sx1, sy0, sy1;
  plgchr(&def, &ht);
  plgspa(&sx0, &sx1, &sy0, &sy1);
  int longest = 0;
  for (int i = 0; i < n; i++) longest = longest > text_chars(labels[i]) ? longest : text_chars(labels[i]);
  double slot_mm = 0.85 * (sx1 - sx0) / n, label_mm = 0.62 * ht * longest;
  int vertical = label_mm > 0.95 * slot_mm;
  double bottom = vertical ? fmin(0.5 * (sy1 - sy0) / ht, 2.5 + label_mm / ht) : 3.2;
  double ylo, yhi;
  bar_range(n, t_c, lo_c, hi_c, &ylo, &yhi);
  viewport_chars(6, 2, bottom, 3.5, 0);
  plwind(0, n, ylo, yhi);
  plcol0(COL_GRID);
  plbox("", 0, 0, "g", 0, 0);
  plschr(0, n > 8 ? 0.8 : 1.0);
  for (int i = 0; i < n; i++) draw_bar(i, fmax(ylo, 0), t_c[i], lo_c, hi_c);
  plschr(0, 1.0);
  plcol0(COL_FG);
  plbox("bc", 0, 0, "bcnstv", 0, 0);
  for (int i = 0; i < n; i++) {
    if (vertical)
      plmtex("bv", 0.8, (i + 0.5) / n, 1.0, labels[i]);
    else
      plmtex("b", 1.6, (i + 0.5) / n, 0.5, labels[i]);
  }
  plmtex("l", 3.8, 0.5, 0.5, "Temperature [°C]");
  title_text(title, 1.6);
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
  plot_page pg;
  HB_TRY(page_open(&pg, path, w, h, err));
  draw_bars(n, labels, t_c, spread ? t_c + n : NULL, spread ? t_c + 2 * n : NULL, title);
  rc = page_commit(&pg, err);
done:
  free(t_c);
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

static void draw_colour_bar(double lo, double hi) {
  PLFLT cw, ch;
  PLINT label_opt[] = {PL_COLORBAR_LABEL_RIGHT};
  const char *label[] = {"Temperature [°C]"};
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
  draw_colour_bar(lo, hi);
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
    HB_CALL(check_finite(temp_k[k], n, what, err));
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
