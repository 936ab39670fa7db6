/* report plots: rep_section_sample reproduces a linear field T = a + b x + c y + d z exactly
 * (trilinear cells interpolate linear fields exactly: 1e-9 K) at every pixel centre inside
 * a block, on an axis-aligned and an oblique plane, and marks every pixel outside blank; on
 * a block of two parts the outline lies on the interface to within half a pixel and has
 * its length to within a pixel; on the medium ABB mesh the same holds for a linear field
 * (timed). Each plot writes a complete PNG whose IHDR has the requested size, leaves no
 * temporary file and restores the caller's PLplot stream; an unwritable path or a bad
 * value is an error naming it, with no file left. Value bars (signed, whiskers, NaN
 * values and whiskers, 20 long labels) and grids (a 2 x 8 train, 1 x 1, 64 x 16 at the
 * default and at a too small size, long labels) are drawn, their default sizes checked;
 * their bad arguments (counts, NULL labels, infinite or all-NaN values, one-sided or
 * negative errors) are rejected by name. Colours are not read back: look at the PNGs.
 *
 * HOTBOX_PLOT_DIR=dir keeps the PNGs there (to look at them); default: a temporary dir. */
#include <dirent.h>
#include <plplot.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "fem_testutil.h"
#include "report/report.h"

static char g_dir[4096];

/* Sanitizer builds: fontconfig (loaded by PLplot's cairo driver) keeps its configuration
 * and font cache until exit by design; LeakSanitizer calls this hook for suppressions. */
const char *__lsan_default_suppressions(void);
const char *__lsan_default_suppressions(void) { return "leak:libfontconfig.so\n"; }

static double lin(const double x[3]) { return 300 + 20 * x[0] - 35 * x[1] + 50 * x[2]; }

static double *linear_field(const mesh *m) {
  double *t = malloc(sizeof *t * (size_t)mesh_num_nodes(m));
  for (hb_int i = 0; i < mesh_num_nodes(m); i++) t[i] = lin(mesh_coords(m) + 3 * i);
  return t;
}

static void pixel_point(const rep_section *s, int i, int j, double x[3]) {
  double a = s->u_min_m + (i + 0.5) * (s->u_max_m - s->u_min_m) / s->nx;
  double b = s->v_min_m + (j + 0.5) * (s->v_max_m - s->v_min_m) / s->ny;
  for (int d = 0; d < 3; d++) x[d] = s->origin_m[d] + a * s->u[d] + b * s->v[d];
}

/* Samples s on a block [0,L]^3 and compares with the exact field and inside/outside. */
static void check_block_section(const mesh *m, const double L[3], const rep_section *s,
                                const char *what) {
  hb_error err;
  double *t = linear_field(m);
  size_t npx = (size_t)s->nx * s->ny;
  double *tp = malloc(sizeof *tp * npx);
  int *pp = malloc(sizeof *pp * npx);
  CHECK_OK(rep_section_sample(m, t, s, tp, pp, &err), &err);
  double worst = 0;
  int inside = 0, wrong = 0, skipped = 0;
  for (int j = 0; j < s->ny; j++)
    for (int i = 0; i < s->nx; i++) {
      double x[3], dist = INFINITY; /* signed distance to the block surface, > 0 inside */
      pixel_point(s, i, j, x);
      for (int d = 0; d < 3; d++) dist = fmin(dist, fmin(x[d], L[d] - x[d]));
      size_t k = (size_t)j * s->nx + i;
      if (fabs(dist) < 1e-12) { /* on the surface: either answer is right */
        skipped++;
        continue;
      }
      if (dist > 0) {
        inside++;
        wrong += pp[k] != 0;
        if (pp[k] == 0) worst = fmax(worst, fabs(tp[k] - lin(x)));
      } else {
        wrong += pp[k] != -1 || !isnan(tp[k]);
      }
    }
  printf("     %s: %d of %zu pixels inside, %d on the surface\n", what, inside, npx, skipped);
  CHECK(inside > (int)npx / 10, "%s: the section cuts the block", what);
  CHECK(wrong == 0, "%s: %d pixels classified wrongly (inside vs blank)", what, wrong);
  CHECK_NEAR(worst, 0, 1e-9, "linear field at pixel centres, max |error| (K)");
  free(t);
  free(tp);
  free(pp);
}

static void test_sample_block(void) {
  hb_error err;
  mesh *m = NULL;
  const double L[3] = {0.3, 0.1, 0.2};
  CHECK_OK(mesh_block(6, 3, 4, L[0], L[1], L[2], &m, &err), &err);
  /* plane y = 0.05 (through cell interiors), window larger than the block on every side;
   * no pixel centre on a face (centres at -0.0475 + 0.005 i, -0.0375 + 0.005 j) */
  rep_section s = {{0, 0.05, 0}, {1, 0, 0}, {0, 0, 1}, -0.05, 0.35, -0.04, 0.24, 80, 56, NULL, 0};
  check_block_section(m, L, &s, "block, plane y = 0.05");
  /* the plane y = 1/30 holds a layer of nodes and faces: both cells reach it */
  s.origin_m[1] = 0.1 / 3;
  check_block_section(m, L, &s, "block, plane on a node layer");
  /* oblique plane through the block centre, u and v orthonormal, neither on an axis */
  rep_section o = {{0.15, 0.05, 0.1}, {0.8, 0.36, 0.48}, {-0.6, 0.48, 0.64},
                   -0.25, 0.25, -0.2, 0.2, 101, 83, NULL, 0};
  check_block_section(m, L, &o, "block, oblique plane");
  mesh_destroy(&m);
}

/* Block [0,0.1] x [0,0.02] x [0,0.04] of 10 x 2 x 4 cells with shared nodes: part `left`
 * for x < 0.04, `right` beyond. */
static void cm_point(int i, int j, int k, void *ctx, double x[3]) {
  (void)ctx;
  x[0] = 0.01 * i, x[1] = 0.01 * j, x[2] = 0.01 * k;
}

static int left_right(int i, int j, int k, void *ctx) {
  const int *parts = ctx;
  (void)j, (void)k;
  return i < 4 ? parts[0] : parts[1];
}

static mesh *two_part_block(void) {
  hb_error err;
  mesh *m = NULL;
  CHECK_OK(mesh_create(&m, &err), &err);
  int parts[2] = {mesh_add_part(m, "left", &err), mesh_add_part(m, "right", &err)};
  fem_test_grid(m, 10, 2, 4, cm_point, left_right, 0, NULL, parts);
  return m;
}

static void test_outline(void) {
  hb_error err;
  mesh *m = two_part_block();
  const double x_if = 0.04, lz = 0.04, lx = 0.1;
  /* 97 x 51 pixels: the interface x = 0.04 falls inside a pixel column, not on an edge */
  rep_section s = {{0, 0.005, 0}, {1, 0, 0}, {0, 0, 1}, -0.005, 0.105, -0.005, 0.045, 97, 51,
                   NULL, 0};
  double du = 0.11 / 97, dv = 0.05 / 51;
  int *pp = malloc(sizeof *pp * 97 * 51);
  CHECK_OK(rep_section_sample(m, NULL, &s, NULL, pp, &err), &err);
  /* in each row inside the mesh the part changes left -> right once, between the pixels
   * whose centres straddle x = 0.04 */
  int rows = 0, bad = 0;
  for (int j = 0; j < s.ny; j++)
    for (int i = 0; i + 1 < s.nx; i++) {
      int a = pp[j * s.nx + i], b = pp[j * s.nx + i + 1];
      if (a == 0 && b == 1) {
        rows++;
        double ca = s.u_min_m + (i + 0.5) * du, cb = ca + du;
        bad += !(ca < x_if && cb > x_if);
      } else if (a == 1 && b == 0) {
        bad++;
      }
    }
  CHECK(bad == 0, "part switch between the pixels straddling the interface (%d bad)", bad);
  double seg_if = 0, seg_all = 0, worst = 0;
  double (*seg)[4];
  int nseg;
  CHECK_OK(rep_section_outline(&s, pp, &seg, &nseg, &err), &err);
  for (int k = 0; k < nseg; k++) {
    double len = hypot(seg[k][2] - seg[k][0], seg[k][3] - seg[k][1]);
    seg_all += len;
    if (seg[k][0] == seg[k][2] && seg[k][0] > 0.02 && seg[k][0] < 0.08) { /* interior */
      seg_if += len;
      worst = fmax(worst, fabs(seg[k][0] - x_if));
    }
  }
  printf("     outline: %d segments, %d rows cross the interface\n", nseg, rows);
  CHECK_NEAR(worst, 0, du / 2, "outline on the interface: max |u - 0.04| (m), half a pixel");
  CHECK_NEAR(seg_if, rows * dv, 1e-12, "interface outline length = rows x pixel height (m)");
  CHECK_NEAR(seg_if, lz, dv, "interface outline length vs 0.04 m, within a pixel");
  /* outer boundary 2 (0.1 + 0.04) plus the interface, each side within a pixel */
  CHECK_NEAR(seg_all, 2 * (lx + lz) + lz, 2 * du + 3 * dv, "total outline length (m)");
  free(seg);
  free(pp);
  mesh_destroy(&m);
}

/* ---- PNG files -------------------------------------------------------------------------- */

static unsigned long be32(const unsigned char *p) {
  return (unsigned long)p[0] << 24 | (unsigned long)p[1] << 16 | (unsigned long)p[2] << 8 | p[3];
}

/* The 24-byte head: signature, IHDR length 13, "IHDR", width, height. */
static void check_png(const char *path, int w, int h, const char *what) {
  static const unsigned char SIG[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  unsigned char head[24] = {0};
  struct stat st;
  FILE *f = fopen(path, "rb");
  int ok = f && fread(head, 1, 24, f) == 24;
  if (f) fclose(f);
  ok = ok && stat(path, &st) == 0;
  CHECK(ok && memcmp(head, SIG, 8) == 0 && memcmp(head + 12, "IHDR", 4) == 0,
        "%s: %s is a PNG", what, path);
  printf("%s %s: IHDR %lu x %lu (want %d x %d), %lld bytes\n", ok ? "ok  " : "FAIL", what,
         be32(head + 16), be32(head + 20), w, h, ok ? (long long)st.st_size : -1LL);
  CHECK(be32(head + 16) == (unsigned long)w && be32(head + 20) == (unsigned long)h,
        "%s: PNG size", what);
  /* a white page of this size compresses to ~3 kB; axes, text and data make it larger */
  CHECK(ok && st.st_size > 8000, "%s: PNG non-trivial (%lld bytes)", what,
        ok ? (long long)st.st_size : -1LL);
}

/* The IHDR size of a PNG, 0 x 0 when the file is not one. */
static void png_size(const char *path, int *w, int *h) {
  unsigned char head[24] = {0};
  FILE *f = fopen(path, "rb");
  int ok = f && fread(head, 1, 24, f) == 24 && memcmp(head + 12, "IHDR", 4) == 0;
  if (f) fclose(f);
  *w = ok ? (int)be32(head + 16) : 0;
  *h = ok ? (int)be32(head + 20) : 0;
}

/* A rejected call: status code, a message holding want, no file under path. */
static void check_rejected(int rc, int code, const hb_error *err, const char *want,
                           const char *path, const char *what) {
  struct stat st;
  int ok = rc == code && strstr(err->msg, want) && stat(path, &st) != 0;
  printf("%s %s -> %d: %s\n", ok ? "ok  " : "FAIL", what, rc, rc < 0 ? err->msg : "");
  CHECK(ok, "%s: status %d (want %d), message naming \"%s\", no file", what, rc, code, want);
}

/* No PATH.tmp.* left in the plot directory. */
static void check_no_tmp(const char *what) {
  DIR *d = opendir(g_dir);
  int n = 0;
  for (struct dirent *e; d && (e = readdir(d));) n += strstr(e->d_name, ".tmp.") != NULL;
  if (d) closedir(d);
  CHECK(n == 0, "%s: %d temporary files left", what, n);
}

static void plot_path(char *buf, size_t n, const char *name) {
  snprintf(buf, n, "%s/%s", g_dir, name);
}

static void test_bars(void) {
  hb_error err;
  const char *labels[] = {"roller", "cage", "inner ring", "outer ring", "axle box"};
  const double t[] = {368.2, 361.5, 357.9, 349.0, 331.4};
  const double lo[] = {360.0, 355.1, 352.0, 340.3, 318.2}, hi[] = {371.9, 364.0, 360.2, 353.5, 338.8};
  char path[4200];
  PLINT before, after;
  plgstrm(&before);
  plot_path(path, sizeof path, "bars.png");
  rep_plot_opts o = {900, 560, NULL, lo, hi};
  CHECK_OK(rep_plot_bars(path, "Component temperatures (test)", 5, labels, t, &o, &err), &err);
  plgstrm(&after);
  CHECK(before == after, "bars: caller's PLplot stream restored (%d, %d)", (int)before, (int)after);
  check_png(path, 900, 560, "bars");
  /* many long labels: written vertically */
  const char *many[] = {"axle", "inner_ring_i", "inner_ring_o", "outer_ring", "rollers_i",
                        "rollers_o", "cage_i", "cage_o", "seal_i", "seal_o", "axle_box",
                        "end_cover"};
  double tm[12];
  for (int i = 0; i < 12; i++) tm[i] = 300 + 5 * i;
  plot_path(path, sizeof path, "bars_parts.png");
  CHECK_OK(rep_plot_bars(path, NULL, 12, many, tm, NULL, &err), &err);
  check_png(path, 1000, 625, "bars, 12 parts, default size");
  /* bad values name the field */
  double bad[5] = {300, 301, NAN, 302, 303};
  int rc = rep_plot_bars(path, "x", 5, labels, bad, NULL, &err);
  int ok = rc < 0 && strstr(err.msg, "temp_k[2]");
  printf("%s NaN value -> %s\n", ok ? "ok  " : "FAIL", err.msg);
  CHECK(ok, "bars: NaN names temp_k[2]");
  rep_plot_opts inv = {0, 0, NULL, hi, lo};
  rc = rep_plot_bars(path, "x", 5, labels, t, &inv, &err);
  ok = rc < 0 && strstr(err.msg, "roller") && strstr(err.msg, "min_k");
  printf("%s min > mean -> %s\n", ok ? "ok  " : "FAIL", err.msg);
  CHECK(ok, "bars: inverted whiskers are an error naming the component");
}

static void test_value_bars(void) {
  hb_error err;
  const char *regimes[] = {"standstill", "run-up", "cruise 200-250 km/h", "cruise > 250 km/h",
                           "braking", "coasting"};
  /* a NaN value (no bar, the label stays), a NaN whisker end (no whisker), a whisker
   * crossing 0, a value rounding to -0.00 */
  const double mean[] = {0.42, -0.31, 1.27, -0.004, NAN, -1.65};
  const double elo[] = {0.10, 0.22, 0.35, 0.30, 0.2, 0.41};
  const double ehi[] = {0.12, NAN, 0.40, 0.28, 0.2, 0.39};
  char path[4200];
  PLINT before, after;
  plgstrm(&before);
  plot_path(path, sizeof path, "value_bars.png");
  CHECK_OK(rep_plot_value_bars(path, "Mean residual per regime (test)", "Mean residual [K]", 6,
                               regimes, mean, elo, ehi, NULL, &err), &err);
  plgstrm(&after);
  CHECK(before == after, "value bars: caller's PLplot stream restored (%d, %d)", (int)before,
        (int)after);
  check_png(path, 1000, 625, "value bars, 6 regimes with whiskers");
  /* the train comparison's nine regimes, regimes without data NaN, a long title */
  const char *nine[] = {"standstill", "run-up", "braking", "cruise <100 km/h",
                        "cruise 100-200 km/h", "cruise 200-250 km/h", "cruise 250-300 km/h",
                        "cruise >=300 km/h", "night 22-06 h"};
  const double r9[] = {0.81, -0.42, NAN, 0.12, -0.07, 0.33, 0.95, NAN, -0.18};
  const double e9[] = {0.20, 0.31, NAN, 0.08, 0.05, 0.06, 0.09, NAN, 0.11};
  plot_path(path, sizeof path, "value_bars_regimes.png");
  CHECK_OK(rep_plot_value_bars(path, "B-M01-1:1: residual in each regime minus the rest (95 % "
                               "interval, test)", "recorded - simulated, K", 9, nine, r9, e9, e9,
                               NULL, &err), &err);
  check_png(path, 1000, 625, "value bars, 9 regimes, long title");
  /* 20 long labels at the default 1000 x 625 */
  char name[20][40];
  const char *many[20];
  double v[20];
  for (int i = 0; i < 20; i++) {
    snprintf(name[i], sizeof name[i], "cruise %d-%d km/h", 100 + 10 * i, 110 + 10 * i);
    many[i] = name[i];
    v[i] = (i % 3 ? 1 : -1) * (0.15 * i - 1.1);
  }
  plot_path(path, sizeof path, "value_bars_20.png");
  CHECK_OK(rep_plot_value_bars(path, NULL, "Mean residual [K]", 20, many, v, NULL, NULL, NULL,
                               &err), &err);
  check_png(path, 1000, 625, "value bars, 20 long labels");
  /* all negative, a small page */
  const double neg[] = {-12.5, -3.25, -7.0};
  rep_plot_opts o = {640, 400, "All negative (test)", NULL, NULL};
  plot_path(path, sizeof path, "value_bars_negative.png");
  CHECK_OK(rep_plot_value_bars(path, NULL, "Offset [K]", 3, regimes, neg, NULL, NULL, &o, &err),
           &err);
  check_png(path, 640, 400, "value bars, all negative, 640 x 400");
  /* bad arguments name the argument and leave nothing */
  plot_path(path, sizeof path, "value_bars_bad.png");
  const char *holey[] = {"a", "b", "c", NULL, "e", "f"};
  const double nan6[6] = {NAN, NAN, NAN, NAN, NAN, NAN}, inf6[6] = {1, INFINITY, 2, 3, 4, 5};
  const double negerr[6] = {0.1, 0.1, -0.2, 0.1, 0.1, 0.1};
  check_rejected(rep_plot_value_bars(path, "x", "K", 0, regimes, mean, NULL, NULL, NULL, &err),
                 HB_ERR_VALUE, &err, "n = 0", path, "value bars: n = 0");
  check_rejected(rep_plot_value_bars(path, "x", "K", 6, NULL, mean, NULL, NULL, NULL, &err),
                 HB_ERR_VALUE, &err, "labels is NULL", path, "value bars: labels NULL");
  check_rejected(rep_plot_value_bars(path, "x", "K", 6, holey, mean, NULL, NULL, NULL, &err),
                 HB_ERR_VALUE, &err, "labels[3]", path, "value bars: labels[3] NULL");
  check_rejected(rep_plot_value_bars(path, "x", "K", 6, regimes, NULL, NULL, NULL, NULL, &err),
                 HB_ERR_VALUE, &err, "value is NULL", path, "value bars: value NULL");
  check_rejected(rep_plot_value_bars(path, "x", "K", 6, regimes, nan6, NULL, NULL, NULL, &err),
                 HB_ERR_VALUE, &err, "value: no finite", path, "value bars: all NaN");
  check_rejected(rep_plot_value_bars(path, "x", "K", 6, regimes, inf6, NULL, NULL, NULL, &err),
                 HB_ERR_VALUE, &err, "value[1]", path, "value bars: infinite value");
  check_rejected(rep_plot_value_bars(path, "x", "K", 6, regimes, mean, elo, NULL, NULL, &err),
                 HB_ERR_VALUE, &err, "err_lo and err_hi", path, "value bars: err_lo alone");
  check_rejected(rep_plot_value_bars(path, "x", "K", 6, regimes, mean, elo, negerr, NULL, &err),
                 HB_ERR_VALUE, &err, "err_hi[2]", path, "value bars: negative err_hi");
  rep_plot_opts huge = {9000, 600, NULL, NULL, NULL};
  check_rejected(rep_plot_value_bars(path, "x", "K", 6, regimes, mean, NULL, NULL, &huge, &err),
                 HB_ERR_VALUE, &err, "width_px", path, "value bars: 9000 px wide");
  char missing[4300];
  snprintf(missing, sizeof missing, "%s/no_such_dir/value_bars.png", g_dir);
  check_rejected(rep_plot_value_bars(missing, "x", "K", 6, regimes, mean, elo, ehi, NULL, &err),
                 HB_ERR_IO, &err, missing, missing, "value bars: missing directory");
}

static void test_grid(void) {
  hb_error err;
  /* a train's peer contrast: 2 cars x 8 bearing positions, one sensor missing */
  const char *cars[] = {"M01", "T01"};
  const char *pos[] = {"1:1", "1:2", "2:1", "2:2", "3:1", "3:2", "4:1", "4:2"};
  const double contrast[16] = {0.35, -0.12, 1.84, 0.02, -0.61, NAN,  0.27, -0.004,
                               -1.10, 0.48, -0.25, 0.91, 0.11, -2.37, 0.00, 0.66};
  char path[4200];
  int w, h, h8 = 0, h64 = 0;
  PLINT before, after;
  plgstrm(&before);
  plot_path(path, sizeof path, "grid_train.png");
  CHECK_OK(rep_plot_grid(path, "Peer contrast (test)", 2, 8, cars, pos, contrast, "K", NULL,
                         &err), &err);
  plgstrm(&after);
  CHECK(before == after, "grid: caller's PLplot stream restored (%d, %d)", (int)before,
        (int)after);
  png_size(path, &w, &h);
  check_png(path, 1000, h, "grid 2 x 8, default size");
  CHECK(h >= 300 && h <= 625, "grid 2 x 8: default height %d px in 300..625", h);
  /* 1 x 1 */
  const char *one[] = {"only"};
  const double v1 = -0.5;
  plot_path(path, sizeof path, "grid_1x1.png");
  CHECK_OK(rep_plot_grid(path, NULL, 1, 1, one, one, &v1, "K", NULL, &err), &err);
  png_size(path, &w, &h);
  check_png(path, 1000, h, "grid 1 x 1, default size");
  /* 8 x 8 and 64 x 16: the default page grows with the rows */
  static double big[64 * 16];
  static char rname[64][16], cname[16][16];
  const char *rows[64], *cols[16];
  for (int r = 0; r < 64; r++) {
    snprintf(rname[r], sizeof rname[r], "%c%02d", r % 2 ? 'T' : 'M', r / 2 + 1);
    rows[r] = rname[r];
    for (int c = 0; c < 16; c++) big[r * 16 + c] = 3 * sin(0.21 * r + 0.7 * c) * cos(0.05 * r);
  }
  for (int c = 0; c < 16; c++) {
    snprintf(cname[c], sizeof cname[c], "%d:%d", c / 2 + 1, c % 2 + 1);
    cols[c] = cname[c];
  }
  big[5 * 16 + 3] = NAN;
  plot_path(path, sizeof path, "grid_8x8.png");
  CHECK_OK(rep_plot_grid(path, NULL, 8, 8, rows, cols, big, "K", NULL, &err), &err);
  png_size(path, &w, &h8);
  check_png(path, 1000, h8, "grid 8 x 8, default size");
  plot_path(path, sizeof path, "grid_64x16.png");
  rep_plot_opts o = {0, 0, "64 x 16 (test)", NULL, NULL};
  CHECK_OK(rep_plot_grid(path, NULL, 64, 16, rows, cols, big, "K", &o, &err), &err);
  png_size(path, &w, &h64);
  check_png(path, 1000, h64, "grid 64 x 16, default size");
  CHECK(h64 > h8 && h64 <= 2000, "grid: default height grows with the rows (%d, %d px)", h8, h64);
  /* 64 x 16 squeezed into 1000 x 625 (cell texts left out), and long labels */
  rep_plot_opts small = {1000, 625, "64 x 16 at 1000 x 625 (test)", NULL, NULL};
  plot_path(path, sizeof path, "grid_64x16_small.png");
  CHECK_OK(rep_plot_grid(path, NULL, 64, 16, rows, cols, big, "K", &small, &err), &err);
  check_png(path, 1000, 625, "grid 64 x 16 at 1000 x 625");
  const char *lrows[] = {"M01 motor car (pantograph)", "T02 trailer car", "M03 motor car"};
  const char *lcols[] = {"axle 1 left", "axle 1 right", "axle 2 left", "axle 2 right",
                         "axle 3 left", "axle 3 right", "axle 4 left", "axle 4 right",
                         "axle 5 left", "axle 5 right", "axle 6 left", "axle 6 right"};
  plot_path(path, sizeof path, "grid_long_labels.png");
  CHECK_OK(rep_plot_grid(path, "Long labels (test)", 3, 12, lrows, lcols, big, "residual [K]",
                         NULL, &err), &err);
  png_size(path, &w, &h);
  check_png(path, 1000, h, "grid 3 x 12, long labels");
  /* bad arguments name the argument and leave nothing */
  plot_path(path, sizeof path, "grid_bad.png");
  const char *holey[] = {"1:1", "1:2", NULL, "2:2", "3:1", "3:2", "4:1", "4:2"};
  double bad[16];
  for (int k = 0; k < 16; k++) bad[k] = NAN;
  check_rejected(rep_plot_grid(path, "x", 0, 8, cars, pos, contrast, "K", NULL, &err),
                 HB_ERR_VALUE, &err, "nrows = 0", path, "grid: nrows = 0");
  check_rejected(rep_plot_grid(path, "x", 65, 8, rows, pos, big, "K", NULL, &err),
                 HB_ERR_VALUE, &err, "nrows = 65", path, "grid: nrows = 65");
  check_rejected(rep_plot_grid(path, "x", 1, 17, cars, cols, big, "K", NULL, &err),
                 HB_ERR_VALUE, &err, "ncols = 17", path, "grid: ncols = 17");
  check_rejected(rep_plot_grid(path, "x", 2, 8, NULL, pos, contrast, "K", NULL, &err),
                 HB_ERR_VALUE, &err, "row_labels is NULL", path, "grid: row_labels NULL");
  check_rejected(rep_plot_grid(path, "x", 2, 8, cars, holey, contrast, "K", NULL, &err),
                 HB_ERR_VALUE, &err, "col_labels[2]", path, "grid: col_labels[2] NULL");
  check_rejected(rep_plot_grid(path, "x", 2, 8, cars, pos, NULL, "K", NULL, &err),
                 HB_ERR_VALUE, &err, "value is NULL", path, "grid: value NULL");
  check_rejected(rep_plot_grid(path, "x", 2, 8, cars, pos, bad, "K", NULL, &err),
                 HB_ERR_VALUE, &err, "value: no finite", path, "grid: all NaN");
  bad[11] = -INFINITY;
  check_rejected(rep_plot_grid(path, "x", 2, 8, cars, pos, bad, "K", NULL, &err),
                 HB_ERR_VALUE, &err, "row T01, column 2:2", path, "grid: infinite value");
  char missing[4300];
  snprintf(missing, sizeof missing, "%s/no_such_dir/grid.png", g_dir);
  check_rejected(rep_plot_grid(missing, "x", 2, 8, cars, pos, contrast, "K", NULL, &err),
                 HB_ERR_IO, &err, missing, missing, "grid: missing directory");
}

static void test_history(void) {
  hb_error err;
  enum { N = 600 };
  double t[N], v[N], a[N], b[N];
  /* a first-order rise T = 293 + dT (1 - exp(-t/tau)) while running, a stop at mid-run */
  for (int i = 0; i < N; i++) {
    t[i] = i * 60.0;
    v[i] = (i > 20 && i < 280) || i > 320 ? 300 : 0;
    a[i] = 293.15 + 60 * (1 - exp(-t[i] / 5000.0));
    b[i] = 293.15 + 40 * (1 - exp(-t[i] / 7000.0));
  }
  const double *series[] = {a, b};
  const char *names[] = {"roller r1", "axle box a11"};
  char path[4200];
  plot_path(path, sizeof path, "history.png");
  rep_plot_opts o = {1100, 500, "Service day (test)", NULL, NULL};
  CHECK_OK(rep_plot_history(path, N, t, 2, names, series, v, &o, &err), &err);
  check_png(path, 1100, 500, "history");
  plot_path(path, sizeof path, "history_nospeed.png");
  CHECK_OK(rep_plot_history(path, 100, t, 1, names, series, NULL, NULL, &err), &err);
  check_png(path, 1000, 625, "history without speed, 99 min");
  for (int i = 100; i < 130; i++) b[i] = NAN; /* missing samples of a recording: a gap */
  plot_path(path, sizeof path, "history_gap.png");
  CHECK_OK(rep_plot_history(path, N, t, 2, names, series, v, NULL, &err), &err);
  check_png(path, 1000, 625, "history with a gap (NaN samples)");
  for (int i = 0; i < N; i++) b[i] = NAN;
  int rc0 = rep_plot_history(path, N, t, 2, names, series, v, NULL, &err);
  CHECK(rc0 < 0 && strstr(err.msg, "no finite entry"), "history: an all-NaN series is an error");
  t[5] = t[4];
  int rc = rep_plot_history(path, N, t, 2, names, series, v, NULL, &err);
  int ok = rc < 0 && strstr(err.msg, "t_s must increase") && strstr(err.msg, "t_s[5]");
  printf("%s repeated time -> %s\n", ok ? "ok  " : "FAIL", err.msg);
  CHECK(ok, "history: non-increasing time names t_s[5]");
}

/* Medium ABB mesh, T = 300 + 10 z / R (R = outer radius of the box): the linear field is
 * sampled exactly; the plot is timed at an 800 x 500 raster. */
static void test_abb_section(void) {
  hb_error err;
  mesh_abb_params p;
  mesh *m = NULL;
  mesh_probe *pr = NULL;
  int npr = 0;
  mesh_abb_params_default(&p);
  double t0 = hb_time_s();
  CHECK_OK(mesh_abb_generate(&p, MESH_ABB_MEDIUM, &m, &pr, &npr, &err), &err);
  double t_gen = hb_time_s() - t0;
  double R = 0;
  for (hb_int i = 0; i < mesh_num_nodes(m); i++) R = fmax(R, fabs(mesh_coords(m)[3 * i + 2]));
  double *t = malloc(sizeof *t * (size_t)mesh_num_nodes(m));
  for (hb_int i = 0; i < mesh_num_nodes(m); i++) t[i] = 300 + 10 * mesh_coords(m)[3 * i + 2] / R;
  rep_section s;
  CHECK_OK(rep_section_default(m, 800, 500, &s, &err), &err);
  s.probes = pr;
  s.nprobes = npr;
  size_t npx = 800 * 500;
  double *tp = malloc(sizeof *tp * npx);
  int *pp = malloc(sizeof *pp * npx);
  t0 = hb_time_s();
  CHECK_OK(rep_section_sample(m, t, &s, tp, pp, &err), &err);
  double t_sample = hb_time_s() - t0;
  double worst = 0;
  int inside = 0;
  for (int j = 0; j < s.ny; j++)
    for (int i = 0; i < s.nx; i++) {
      size_t k = (size_t)j * s.nx + i;
      if (pp[k] < 0) continue;
      double x[3];
      pixel_point(&s, i, j, x);
      worst = fmax(worst, fabs(tp[k] - (300 + 10 * x[2] / R)));
      inside++;
    }
  printf("     ABB medium: %lld cells, %d of %zu pixels inside\n", (long long)mesh_num_cells(m),
         inside, npx);
  CHECK(inside > (int)npx / 5, "ABB: the section y = 0 cuts the bearing");
  CHECK_NEAR(worst, 0, 1e-9, "ABB: linear field T = 300 + 10 z/R at pixels (K)");
  char path[4200];
  plot_path(path, sizeof path, "section_abb.png");
  rep_plot_opts o = {1000, 620, "Section y = 0 (test field 300 K + 10 K z/R)", NULL, NULL};
  t0 = hb_time_s();
  CHECK_OK(rep_plot_section(path, m, t, &s, &o, &err), &err);
  double t_plot = hb_time_s() - t0;
  printf("     timing: generate %.3f s, sample 800 x 500 %.3f s, rep_plot_section %.3f s\n",
         t_gen, t_sample, t_plot);
  check_png(path, 1000, 620, "section, ABB medium");
  free(tp);
  free(pp);
  free(t);
  free(pr);
  mesh_destroy(&m);
}

static void test_section_png_and_errors(void) {
  hb_error err;
  mesh *m = two_part_block();
  double *t = linear_field(m);
  mesh_probe pr = {.name = "p1", .x = {0.03, 0.005, 0.02}};
  rep_section s = {{0, 0.005, 0}, {1, 0, 0}, {0, 0, 1}, -0.005, 0.105, -0.005, 0.045, 220, 100,
                   &pr, 1};
  char path[4200];
  plot_path(path, sizeof path, "section_two_parts.png");
  rep_plot_opts o = {720, 400, NULL, NULL, NULL};
  CHECK_OK(rep_plot_section(path, m, t, &s, &o, &err), &err);
  check_png(path, 720, 400, "section, two parts");
  /* bad section geometry names the field */
  rep_section bad = s;
  bad.u[0] = 0.5;
  int rc = rep_plot_section(path, m, t, &bad, NULL, &err);
  int ok = rc < 0 && strstr(err.msg, "unit vectors");
  printf("%s non-unit u -> %s\n", ok ? "ok  " : "FAIL", err.msg);
  CHECK(ok, "section: non-unit u is an error");
  bad = s;
  bad.nx = 0;
  rc = rep_section_sample(m, t, &bad, NULL, NULL, &err);
  ok = rc < 0 && strstr(err.msg, "nx x ny");
  printf("%s nx = 0 -> %s\n", ok ? "ok  " : "FAIL", err.msg);
  CHECK(ok, "section: nx = 0 is an error");
  /* unwritable: a missing directory; error names the path, nothing is left */
  char missing[4300];
  snprintf(missing, sizeof missing, "%s/no_such_dir/section.png", g_dir);
  rc = rep_plot_section(missing, m, t, &s, NULL, &err);
  struct stat st;
  ok = rc < 0 && strstr(err.msg, missing) && stat(missing, &st) != 0;
  printf("%s missing directory -> %s\n", ok ? "ok  " : "FAIL", err.msg);
  CHECK(ok, "section: a missing directory is an error naming the path");
  const char *labels[] = {"a"};
  double one = 300;
  snprintf(missing, sizeof missing, "%s/no_such_dir/bars.png", g_dir);
  ok = rep_plot_bars(missing, "t", 1, labels, &one, NULL, &err) < 0 && strstr(err.msg, missing);
  snprintf(missing, sizeof missing, "%s/no_such_dir/history.png", g_dir);
  double ts[2] = {0, 1}, tk[2] = {300, 301};
  const double *ser[] = {tk};
  ok = ok && rep_plot_history(missing, 2, ts, 1, labels, ser, NULL, NULL, &err) < 0 &&
       strstr(err.msg, missing);
  CHECK(ok, "bars and history: a missing directory is an error naming the path");
  free(t);
  mesh_destroy(&m);
}

int main(void) {
  const char *keep = getenv("HOTBOX_PLOT_DIR");
  if (keep && *keep) {
    snprintf(g_dir, sizeof g_dir, "%s", keep);
  } else {
    snprintf(g_dir, sizeof g_dir, "/tmp/hotbox_plot_XXXXXX");
    if (!mkdtemp(g_dir)) return 1;
  }
  test_sample_block();
  test_outline();
  test_bars();
  test_value_bars();
  test_grid();
  test_history();
  test_section_png_and_errors();
  test_abb_section();
  check_no_tmp("all plots");
  if (!(keep && *keep)) {
    const char *names[] = {"bars.png", "bars_parts.png", "history.png", "history_nospeed.png",
                           "section_two_parts.png", "section_abb.png", "value_bars.png",
                           "value_bars_regimes.png", "value_bars_20.png",
                           "value_bars_negative.png", "grid_train.png", "grid_1x1.png",
                           "grid_8x8.png", "grid_64x16.png", "grid_64x16_small.png",
                           "grid_long_labels.png"};
    char path[4200];
    for (size_t i = 0; i < sizeof names / sizeof *names; i++) {
      plot_path(path, sizeof path, names[i]);
      remove(path);
    }
    rmdir(g_dir);
  }
  return test_summary();
}
