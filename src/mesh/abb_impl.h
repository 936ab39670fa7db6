/* Shared by the files of the ABB generator (abb.c: parameters, geometry, probes;
 * abb_build.c: the meshing). Private to module mesh.
 * Sources: docs/references.md. */
#ifndef HOTBOX_MESH_ABB_IMPL_H
#define HOTBOX_MESH_ABB_IMPL_H
#include <stddef.h>

#include "mesh/mesh.h"

/* Meridian point P(t, a) of the inside row (mesh.h, mesh_abb_geom). */
void abb_point(const mesh_abb_geom *g, double t, double a, double xr[2]);
/* Roller radius at station t. */
double abb_rho(const mesh_abb_geom *g, double t);
/* (x, r, theta) -> (x, r sin theta, r cos theta). */
void abb_revolve_point(double x, double r, double theta, double out[3]);
/* pattern with its first "%s" replaced by suffix (names like "raceway_inner_%s"). */
void abb_subst(char *out, size_t n, const char *pattern, const char *suffix);
/* The 36 observation nodes of seed 003 Table 2; *probes malloc'ed. */
int abb_probes(const mesh_abb_params *p, const mesh_abb_geom *g, mesh_probe **probes, int *n,
               hb_error *err);

#endif
