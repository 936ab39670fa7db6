/* diagnose — what the module's report writers share (not a public interface). */
#ifndef HOTBOX_DIAG_IMPL_H
#define HOTBOX_DIAG_IMPL_H

#include "diagnose/diagnose.h"
#include "report/report.h"

/* "M01:2:1" -> "M01-2-1" (a file name). */
void diag_file_id(const char *id, char *out, size_t n);
/* One mismatch as an object of compare.json's "mismatches" (rank from 1). */
void diag_json_mismatch(rep_json *j, const fleet_rec *rec, const diag_mismatch *m, int rank);
/* Sensor s's residual by regime (mean in the regime minus the rest, 95 % interval) as bars. */
int diag_plot_regimes(const char *path, const fleet_rec *rec, const diag_compare *cmp, int s,
                      hb_error *err);

#endif
