/* report/vtu — VTK XML UnstructuredGrid, binary (base64, UInt64 headers), little-endian. */
#include "report/report.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

static const char B64[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

#define B64_BUF 4096 /* encoded bytes written per fwrite (a multiple of 4) */
typedef struct b64 {
  FILE *f;
  unsigned char pend[3];
  int npend;
  char out[B64_BUF];
  int nout;
} b64;

static void b64_drain(b64 *s) {
  if (s->nout) fwrite(s->out, 1, (size_t)s->nout, s->f);
  s->nout = 0;
}

static void b64_flush3(b64 *s) {
  unsigned char *p = s->pend;
  char *o = s->out + s->nout;
  o[0] = B64[p[0] >> 2];
  o[1] = B64[((p[0] & 3) << 4) | (p[1] >> 4)];
  o[2] = s->npend < 2 ? '=' : B64[((p[1] & 15) << 2) | (p[2] >> 6)];
  o[3] = s->npend < 3 ? '=' : B64[p[2] & 63];
  s->npend = 0;
  if ((s->nout += 4) == B64_BUF) b64_drain(s);
}

static void b64_put(b64 *s, const void *data, size_t n) {
  const unsigned char *d = data;
  for (size_t i = 0; i < n; i++) {
    s->pend[s->npend++] = d[i];
    if (s->npend == 3) b64_flush3(s);
  }
}

static void b64_end(b64 *s) {
  if (s->npend) {
    for (int i = s->npend; i < 3; i++) s->pend[i] = 0;
    b64_flush3(s);
  }
  b64_drain(s);
}

/* One DataArray: UInt64 byte count, then the values, all in one base64 stream. */
static void array_begin(FILE *f, const char *type, const char *name, int ncomp, b64 *s,
                        uint64_t nbytes) {
  fprintf(f, "        <DataArray type=\"%s\" Name=\"%s\" NumberOfComponents=\"%d\" "
             "format=\"binary\">\n          ", type, name, ncomp);
  s->f = f;
  s->npend = 0;
  s->nout = 0;
  b64_put(s, &nbytes, sizeof nbytes);
}

static void array_end(FILE *f, b64 *s) {
  b64_end(s);
  fputs("\n        </DataArray>\n", f);
}

static void write_doubles(FILE *f, const char *name, const double *v, hb_int n, double off) {
  b64 s;
  array_begin(f, "Float64", name, 1, &s, (uint64_t)n * 8);
  for (hb_int i = 0; i < n; i++) {
    double x = v[i] + off;
    b64_put(&s, &x, 8);
  }
  array_end(f, &s);
}

static void write_fields(FILE *f, const rep_field *fl, int nf, int on_cells, hb_int n) {
  for (int i = 0; i < nf; i++)
    if (fl[i].on_cells == on_cells) write_doubles(f, fl[i].name, fl[i].data, n, fl[i].offset);
}

static void write_cells(FILE *f, const mesh *m) {
  hb_int nc = mesh_num_cells(m);
  const hb_int *cells = mesh_cells(m);
  b64 s;
  fputs("      <Cells>\n", f);
  array_begin(f, "Int64", "connectivity", 1, &s, (uint64_t)nc * 64);
  b64_put(&s, cells, (size_t)nc * 8 * sizeof(hb_int));
  array_end(f, &s);
  array_begin(f, "Int64", "offsets", 1, &s, (uint64_t)nc * 8);
  for (hb_int c = 0; c < nc; c++) {
    int64_t off = 8 * (c + 1);
    b64_put(&s, &off, 8);
  }
  array_end(f, &s);
  array_begin(f, "UInt8", "types", 1, &s, (uint64_t)nc);
  for (hb_int c = 0; c < nc; c++) {
    uint8_t t = 12; /* VTK_HEXAHEDRON */
    b64_put(&s, &t, 1);
  }
  array_end(f, &s);
  fputs("      </Cells>\n", f);
}

int rep_write_vtu(const char *path, const mesh *m, const rep_field *fl, int nf,
                  hb_error *err) {
  hb_int nn = mesh_num_nodes(m), nc = mesh_num_cells(m);
  hb_out o;
  HB_CALL(hb_out_open(&o, path, err));
  FILE *f = o.f;
  fputs("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" "
        "byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <UnstructuredGrid>\n",
        f);
  fprintf(f, "    <Piece NumberOfPoints=\"%lld\" NumberOfCells=\"%lld\">\n", (long long)nn,
          (long long)nc);
  b64 s;
  fputs("      <Points>\n", f);
  array_begin(f, "Float64", "coordinates", 3, &s, (uint64_t)nn * 24);
  b64_put(&s, mesh_coords(m), (size_t)nn * 3 * sizeof(double));
  array_end(f, &s);
  fputs("      </Points>\n", f);
  write_cells(f, m);
  fputs("      <PointData>\n", f);
  write_fields(f, fl, nf, 0, nn);
  fputs("      </PointData>\n      <CellData>\n", f);
  array_begin(f, "Int32", "part", 1, &s, (uint64_t)nc * 4);
  b64_put(&s, mesh_cell_parts(m), (size_t)nc * sizeof(int));
  array_end(f, &s);
  write_fields(f, fl, nf, 1, nc);
  fputs("      </CellData>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n", f);
  return hb_out_commit(&o, err);
}
