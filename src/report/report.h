/* report — what a person or ParaView reads: the named-node temperature table (CSV), the
 * field file (XML VTU, binary base64, ParaView-readable) and JSON summaries written by a
 * small streaming writer. Every file is written to a temporary name and renamed. */
#ifndef HOTBOX_REPORT_H
#define HOTBOX_REPORT_H

#include "core/core.h"
#include "fem/fem.h"
#include "mesh/mesh.h"

/* nodes.csv: name,part,x_m,y_m,z_m,temp_c for located probes, interpolated from temp_k. */
int rep_write_nodes_csv(const char *path, const mesh *m, const mesh_probe *probes, int n,
                        const double *temp_k, hb_error *err);
/* The same with ncols temperature columns named col[c] (e.g. temp_low_c, temp_c, temp_high_c),
 * each interpolated from temp_k[c]. */
int rep_write_nodes_csv_cols(const char *path, const mesh *m, const mesh_probe *probes, int n,
                             int ncols, const char *const *col, const double *const *temp_k,
                             hb_error *err);

/* One data array of a VTU file: num_nodes (point data) or num_cells (cell data) values,
 * written as value + offset (e.g. offset -273.15 turns kelvin into °C). */
typedef struct rep_field {
  const char *name;
  int on_cells;
  const double *data;
  double offset;
} rep_field;
/* field.vtu: the mesh as VTK_HEXAHEDRON cells, the given fields, and `part` (cell data). */
int rep_write_vtu(const char *path, const mesh *m, const rep_field *fields, int nfields,
                  hb_error *err);

/* Streaming JSON writer: keys are ignored inside arrays (pass NULL). Errors are sticky and
 * reported by rep_json_close, which commits the file only when all went well. */
typedef struct rep_json rep_json;
int rep_json_open(const char *path, rep_json **j, hb_error *err);
void rep_json_object(rep_json *j, const char *key); /* begin {...} */
void rep_json_array(rep_json *j, const char *key);  /* begin [...] */
void rep_json_end(rep_json *j);                     /* end the innermost object or array */
void rep_json_number(rep_json *j, const char *key, double v); /* non-finite -> null */
void rep_json_int(rep_json *j, const char *key, long long v);
void rep_json_string(rep_json *j, const char *key, const char *v);
void rep_json_bool(rep_json *j, const char *key, int v);
int rep_json_close(rep_json **j, hb_error *err);
void rep_json_abort(rep_json **j);

/* ---- FE solve summaries (solve_json.c) ----------------------------------------------- */
/* Min, max (nodal) and volume-weighted mean (cell corner means) temperature of a part, K. */
void rep_part_temps(const mesh *m, int part, const double *temp_k, double *tmin, double *tmax,
                    double *tmean);
/* Into the open object of j: "solver", "energy_balance_w", "timings_s" (import_s, wall_s
 * and the solve's), "peak_rss_mb", "bcs_w" (every load's power, "kind:surface"), "pairs",
 * "parts_temp_c" (min/mean/max per part, °C). */
void rep_json_fem(rep_json *j, const mesh *m, const fem_problem *p, const fem_stats *st,
                  const double *temp_k, double import_s, double wall_s);

/* ---- a steady solve's outputs (solve_out.c) ------------------------------------------
 * `hotbox solve`'s files, each atomically: dir/nodes.csv (the probes' temperatures),
 * dir/field.vtu (temperature_c at the nodes, heat_flux_w_m2 per cell) and dir/summary.json
 * (name, mesh, sizes and rep_json_fem); and its terminal report. */
typedef struct rep_solve {
  const char *name, *mesh_path;
  const mesh *m;
  const fem_problem *p;
  const mesh_probe *probes;
  int nprobes;
  const double *temp_k;
  const fem_stats *st;
  double import_s, wall_s;
} rep_solve;
int rep_write_solve(const char *dir, const rep_solve *s, hb_error *err);
void rep_print_solve(FILE *f, const rep_solve *s);

/* ---- plots (plot.c) ------------------------------------------------------------------
 * PNG plots a person reads at a glance, drawn with PLplot's pngcairo driver. Each plot
 * runs on a PLplot stream of its own, ended with plend1 (the caller's current stream is
 * restored), and is written to PATH.tmp.<pid>, checked to be a complete PNG and renamed:
 * never a half-written file under PATH. Inputs are SI (K, m, s); axes show °C, mm, km/h
 * and h (min or s for short histories). A failure returns an error naming the path. */

/* Common options; NULL or zero fields take the defaults. */
typedef struct rep_plot_opts {
  int width_px, height_px; /* PNG size, 64..8000 (1000 x 625; section: 1000 x 800) */
  const char *title;       /* section and history title (bars, value bars and grid: used
                              when title is NULL) */
  /* rep_plot_bars only: per-component range drawn as whiskers (both or neither) */
  const double *min_k, *max_k;
} rep_plot_opts;

/* Component temperatures as bars (temp_k, e.g. the mean), one per label, the value in °C
 * printed above each bar; with opts->min_k/max_k a min-max whisker on each bar. */
int rep_plot_bars(const char *path, const char *title, int n, const char *const *labels,
                  const double *temp_k, const rep_plot_opts *opts, hb_error *err);

/* Signed values as bars from 0, one per label (e.g. a mean residual per operating regime),
 * plotted as given in the unit ylabel names (no conversion): red above 0, blue below, the
 * zero line drawn, each value printed with 2 decimals beyond its bar's end; NaN draws no
 * bar and keeps the label. With err_lo and err_hi (both or neither; distances >= 0, NaN: no
 * whisker) a whisker from value - err_lo to value + err_hi. The y range covers the bars
 * and whiskers with a margin and always holds 0; long or many labels are shrunk or
 * written vertically. n = 1..200, at least one value finite; title NULL: opts->title. */
int rep_plot_value_bars(const char *path, const char *title, const char *ylabel, int n,
                        const char *const *labels, const double *value, const double *err_lo,
                        const double *err_hi, const rep_plot_opts *opts, hb_error *err);

/* A plane section: the points origin + a u + b v (u, v orthonormal; the plot's right and
 * up), a in [u_min_m, u_max_m], b in [v_min_m, v_max_m], sampled at the centres of an
 * nx x ny raster. Probes within one pixel of the plane are marked with their names. */
typedef struct rep_section {
  double origin_m[3];
  double u[3], v[3];
  double u_min_m, u_max_m, v_min_m, v_max_m;
  int nx, ny;               /* raster pixels along u and v, 1..10000 */
  const mesh_probe *probes; /* optional markers (NULL) */
  int nprobes;
} rep_section;

/* The vertical section through the axle axis (plane y = 0: u = +x axial, v = +z up; the
 * loaded zone of an axle-box bearing is z > 0) over the mesh's extent in x and z plus a 3 %
 * margin, widened in one direction so that an nx x ny raster has square pixels. */
int rep_section_default(const mesh *m, int nx, int ny, rep_section *s, hb_error *err);

/* Samples the section: pixel (i, j), i = 0..nx-1 along u, j = 0..ny-1 along v, centre
 * origin + (u_min + (i + 1/2) du) u + (v_min + (j + 1/2) dv) v, is stored at j * nx + i:
 * temp_px_k the field temp_k interpolated in the cell holding the centre (the first by cell
 * index when several do), part_px that cell's part; NaN and -1 where no cell holds it
 * (blank). temp_k may be NULL (parts only); either output may be NULL. Cells are binned
 * once per call by their projected bounding boxes, so the cost is about one cell test per
 * pixel, not a search of the mesh. */
int rep_section_sample(const mesh *m, const double *temp_k, const rep_section *s,
                       double *temp_px_k, int *part_px, hb_error *err);

/* Part outlines of a sampled raster: segments {a0, b0, a1, b1} (m, in the section's u, v
 * coordinates) along the pixel edges where part_px changes between neighbouring pixels
 * (a part against blank included), collinear neighbours merged. *seg is malloc'ed (free()). */
int rep_section_outline(const rep_section *s, const int *part_px, double (**seg)[4],
                        int *nseg, hb_error *err);

/* Temperature map of the section (perceptually ordered colour map, colour bar in °C) with
 * part outlines and probe markers; blank outside the mesh; equal scales, axes in mm. */
int rep_plot_section(const char *path, const mesh *m, const double *temp_k,
                     const rep_section *s, const rep_plot_opts *opts, hb_error *err);

/* Histories against time: nseries temperatures temp_k[k][0..n-1] named names[k] (left axis,
 * °C; NaN: a missing sample, which breaks the line) and, when speed_kmh is not NULL, the speed
 * (right axis, km/h, grey area); t_s increasing; legend above the plot area. */
int rep_plot_history(const char *path, int n, const double *t_s, int nseries,
                     const char *const *names, const double *const *temp_k,
                     const double *speed_kmh, const rep_plot_opts *opts, hb_error *err);

/* Temperatures against a varied quantity x (increasing; a study's key): nseries lines
 * temp_k[k][0..n-1] (K, NaN where a case has no value) named names[k], dashed[k] != 0 for
 * a dashed line (NULL: all solid), a marker at every point, the legend above. */
int rep_plot_lines(const char *path, int n, const double *x, const char *xlabel, int nseries,
                   const char *const *names, const double *const *temp_k, const int *dashed,
                   const rep_plot_opts *opts, hb_error *err);

/* Lines y[k][0..n-1] against x (increasing; e.g. a spectrum or a signal), as given in
 * the units xlabel and ylabel name (no conversion), without point markers, the legend
 * above; log_y: logarithmic y axis (values <= 0 left out). With nmarks > 0, a dashed
 * vertical line at each mark_x[m] inside the x range, labelled mark_labels[m] at its top
 * (e.g. a bearing's fault frequencies on an envelope spectrum). x range [x_lo, x_hi] when
 * x_lo < x_hi, else the data's. nseries 1..10, n >= 2. */
typedef struct rep_xy_plot {
  const char *xlabel, *ylabel;
  int log_y;
  double x_lo, x_hi;
  int nmarks;
  const double *mark_x;
  const char *const *mark_labels;
} rep_xy_plot;
int rep_plot_xy(const char *path, int n, const double *x, int nseries, const char *const *names,
                const double *const *y, const rep_xy_plot *xy, const rep_plot_opts *opts,
                hb_error *err);

/* A coloured table of nrows x ncols cells (e.g. a train's peer contrast: rows the cars,
 * columns the bearing positions): value[r * ncols + c] (row-major; NaN: no cell, grey with
 * a dash) under col_labels[c] (along the top) and right of row_labels[r] (row 0 at the
 * top), printed in its cell with 2 decimals. Diverging colours symmetric about 0: blue
 * negative, white 0, red positive, saturated at +-max |value| (at least 1e-6); a colour bar
 * labelled unit (printed as given, e.g. "K"; values are not converted). nrows 1..64, ncols
 * 1..16, at least one value finite; title NULL: opts->title. Default size 1000 px wide and
 * as tall as the rows need (300 px for a few rows, about 1.6k px for 64); cell texts too
 * small to read on a smaller page are left out. */
int rep_plot_grid(const char *path, const char *title, int nrows, int ncols,
                  const char *const *row_labels, const char *const *col_labels,
                  const double *value, const char *unit, const rep_plot_opts *opts,
                  hb_error *err);

#endif
