/* fem loads: the load list (sources, fluxes, films, radiation, node powers), the checks of
 * their targets and values, and the setters that change a load's value between solves.
 * A leaf of the fem module: it calls nothing in the other fem files. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "fem/fem_impl.h"

int fem_check_part(const fem_problem *p, int part, hb_error *err) {
  if (part < 0 || part >= p->np)
    return hb_fail(err, HB_ERR_VALUE, "fem: part %d does not exist (mesh has %d parts)", part,
                   p->np);
  return HB_OK;
}

int fem_check_surface(const fem_problem *p, int surface, hb_error *err) {
  int ns = mesh_num_surfaces(p->m);
  if (surface < 0 || surface >= ns)
    return hb_fail(err, HB_ERR_VALUE, "fem: surface %d does not exist (mesh has %d surfaces)",
                   surface, ns);
  return HB_OK;
}

int fem_push_load(fem_problem *p, const fem_load *ld, hb_error *err) {
  if (p->nloads == p->cap_loads) {
    int cap = p->cap_loads ? 2 * p->cap_loads : 8;
    fem_load *q = hb_realloc(p->loads, (size_t)cap, sizeof *q, err);
    if (!q) return HB_ERR_MEM;
    p->loads = q;
    p->cap_loads = cap;
  }
  p->loads[p->nloads++] = *ld;
  return HB_OK;
}

int fem_add_source(fem_problem *p, int part, double q_w_m3, fem_field_fn fn, void *ctx,
                   hb_error *err) {
  HB_CALL(fem_check_part(p, part, err));
  if (!fn && !isfinite(q_w_m3))
    return hb_fail(err, HB_ERR_VALUE, "source in part '%s': value %g is not finite",
                   mesh_part_name(p->m, part), q_w_m3);
  fem_load ld = {FEM_LOAD_SOURCE, part, fn ? 0.0 : q_w_m3, 0.0, fn, ctx, -1};
  return fem_push_load(p, &ld, err);
}

int fem_add_flux(fem_problem *p, int surface, double q_w_m2, fem_field_fn fn, void *ctx,
                 hb_error *err) {
  HB_CALL(fem_check_surface(p, surface, err));
  if (!fn && !isfinite(q_w_m2))
    return hb_fail(err, HB_ERR_VALUE, "flux on surface '%s': value %g is not finite",
                   mesh_surface_name(p->m, surface), q_w_m2);
  fem_load ld = {FEM_LOAD_FLUX, surface, fn ? 0.0 : q_w_m2, 0.0, fn, ctx, -1};
  return fem_push_load(p, &ld, err);
}

int fem_add_film(fem_problem *p, int surface, double h_w_m2k, double t_sink_k,
                 fem_field_fn sink_fn, void *ctx, hb_error *err) {
  HB_CALL(fem_check_surface(p, surface, err));
  const char *name = mesh_surface_name(p->m, surface);
  if (!(h_w_m2k >= 0 && isfinite(h_w_m2k)))
    return hb_fail(err, HB_ERR_VALUE, "film on surface '%s': h = %g W/m2K must be >= 0", name,
                   h_w_m2k);
  if (!sink_fn && !(t_sink_k >= 0 && isfinite(t_sink_k)))
    return hb_fail(err, HB_ERR_VALUE, "film on surface '%s': sink %g K must be >= 0 K", name,
                   t_sink_k);
  fem_load ld = {FEM_LOAD_FILM, surface, h_w_m2k, sink_fn ? 0.0 : t_sink_k, sink_fn, ctx, -1};
  return fem_push_load(p, &ld, err);
}

int fem_add_radiation(fem_problem *p, int surface, double emissivity, double t_amb_k,
                      hb_error *err) {
  HB_CALL(fem_check_surface(p, surface, err));
  const char *name = mesh_surface_name(p->m, surface);
  if (!(emissivity >= 0 && emissivity <= 1))
    return hb_fail(err, HB_ERR_VALUE, "radiation on surface '%s': emissivity %g not in [0, 1]",
                   name, emissivity);
  if (!(t_amb_k >= 0 && isfinite(t_amb_k)))
    return hb_fail(err, HB_ERR_VALUE, "radiation on surface '%s': ambient %g K must be >= 0 K",
                   name, t_amb_k);
  fem_load ld = {FEM_LOAD_RADIATION, surface, emissivity, t_amb_k, NULL, NULL, -1};
  return fem_push_load(p, &ld, err);
}

int fem_num_loads(const fem_problem *p) { return p ? p->nloads : 0; }

const char *fem_load_name(const fem_problem *p, const fem_load *ld) {
  if (ld->kind == FEM_LOAD_NODE_POWER) return p->lumped[ld->node].name;
  return ld->kind == FEM_LOAD_SOURCE ? mesh_part_name(p->m, ld->target)
                                     : mesh_surface_name(p->m, ld->target);
}

/* The message goes to err and to p->set_err: the transient reports it when its
 * time-dependent callback fails (the callback has no error argument). */
static int set_fail(fem_problem *p, hb_error *err, const char *msg) {
  hb_fail(&p->set_err, HB_ERR_VALUE, "%s", msg);
  return hb_fail(err, HB_ERR_VALUE, "%s", msg);
}

static fem_load *load_of_kind(fem_problem *p, int load, int kind, hb_error *err) {
  static const char *names[] = {"source", "flux", "film", "radiation", "film to node",
                                "node power"};
  if (load < 0 || load >= p->nloads || p->loads[load].kind != kind) {
    hb_fail(&p->set_err, HB_ERR_VALUE, "fem_set: load %d is not a %s", load,
            names[kind]);
    if (err) *err = p->set_err;
    return NULL;
  }
  return &p->loads[load];
}

int fem_set_film(fem_problem *p, int load, double h_w_m2k, double t_sink_k,
                         hb_error *err) {
  fem_load *ld = load_of_kind(p, load, FEM_LOAD_FILM, err);
  if (!ld) return HB_ERR_VALUE;
  if (!(h_w_m2k >= 0 && isfinite(h_w_m2k)) || !(t_sink_k >= 0 && isfinite(t_sink_k)))
  {
    char m[200];
    snprintf(m, sizeof m, "film (load %d): h = %g W/m2K must be >= 0, sink %g K >= 0 K", load,
             h_w_m2k, t_sink_k);
    return set_fail(p, err, m);
  }
  ld->value = h_w_m2k;
  ld->t_ref_k = t_sink_k;
  return HB_OK;
}

int fem_set_film_to_node(fem_problem *p, int load, double h_w_m2k, hb_error *err) {
  fem_load *ld = load_of_kind(p, load, FEM_LOAD_FILM_NODE, err);
  if (!ld) return HB_ERR_VALUE;
  if (!(h_w_m2k >= 0 && isfinite(h_w_m2k)))
  {
    char m[200];
    snprintf(m, sizeof m, "film to node (load %d): h = %g W/m2K must be >= 0", load, h_w_m2k);
    return set_fail(p, err, m);
  }
  ld->value = h_w_m2k;
  return HB_OK;
}

static int set_value(fem_problem *p, int load, int kind, double v, const char *what,
                     hb_error *err) {
  fem_load *ld = load_of_kind(p, load, kind, err);
  if (!ld) return HB_ERR_VALUE;
  if (!isfinite(v)) {
    char m[200];
    snprintf(m, sizeof m, "%s (load %d): %g is not finite", what, load, v);
    return set_fail(p, err, m);
  }
  ld->value = v;
  return HB_OK;
}

int fem_set_flux(fem_problem *p, int load, double q_w_m2, hb_error *err) {
  return set_value(p, load, FEM_LOAD_FLUX, q_w_m2, "flux q_w_m2", err);
}

int fem_set_source(fem_problem *p, int load, double q_w_m3, hb_error *err) {
  return set_value(p, load, FEM_LOAD_SOURCE, q_w_m3, "source q_w_m3", err);
}

int fem_set_node_power(fem_problem *p, int load, double power_w, hb_error *err) {
  return set_value(p, load, FEM_LOAD_NODE_POWER, power_w, "node power_w", err);
}

int fem_set_radiation(fem_problem *p, int load, double emissivity, double t_amb_k,
                              hb_error *err) {
  fem_load *ld = load_of_kind(p, load, FEM_LOAD_RADIATION, err);
  if (!ld) return HB_ERR_VALUE;
  if (!(emissivity >= 0 && emissivity <= 1) || !(t_amb_k >= 0 && isfinite(t_amb_k)))
  {
    char m[200];
    snprintf(m, sizeof m, "radiation (load %d): emissivity %g not in [0, 1] or ambient %g K < 0 K",
             load, emissivity, t_amb_k);
    return set_fail(p, err, m);
  }
  ld->value = emissivity;
  ld->t_ref_k = t_amb_k;
  return HB_OK;
}

int fem_get_load(const fem_problem *p, int i, fem_load_info *bc, hb_error *err) {
  static const char *const kinds[] = {"source", "flux", "film", "radiation", "film_node",
                                      "node_power"};
  if (i < 0 || i >= p->nloads)
    return hb_fail(err, HB_ERR_VALUE, "fem_get_load: no load %d (%d loads)", i, p->nloads);
  const fem_load *ld = &p->loads[i];
  *bc = (fem_load_info){kinds[ld->kind], ld->kind == FEM_LOAD_NODE_POWER ? -1 : ld->target,
                      ld->value, ld->t_ref_k, ld->fn, ld->ctx, ld->node};
  return HB_OK;
}

