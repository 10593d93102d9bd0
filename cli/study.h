/* Sweeps and replacement studies, computed and written out: one piece of code for the local
 * commands (`phevlife sweep`, `phevlife replace-study`), the Slurm array tasks (`phevlife task`)
 * and `phevlife collect`, so that a study computed on Slurm and merged prints and writes the
 * same bytes as the same study computed here, whatever its chunking. */
#ifndef PHEV_CLI_STUDY_H
#define PHEV_CLI_STUDY_H

#include "error.h"
#include "progress.h"
#include "sweep.h"

/* The bounds search of `--bounds`: log-spaced scan points and bisection tolerance. */
#define PHEV_CLI_BOUNDS_SCAN 16
#define PHEV_CLI_BOUNDS_TOL 1e-3

/* Cells first + j * stride, j < count, into cells[j], `jobs` side by side; `progress` (may be
 * NULL) counts the cells of a day sweep, the days of a lifetime sweep. */
int phev_study_cells(const phev_sweep_spec *s, long first, long stride, long count, int jobs,
                     phev_progress *progress, phev_sweep_cell *cells, phev_error *err);
/* How many bounds a sweep with --bounds has: one per grid price (the grid axis, else 1). */
int phev_study_bound_count(const phev_sweep_spec *s);
/* The bounds at grid price g of the sweep. */
int phev_study_bound(const phev_sweep_spec *s, double ratio_lo, double ratio_hi, int g,
                     phev_ratio_bounds *out, phev_error *err);
/* Thresholds first + j * stride, j < count, over a resolved horizon into rows[j]. */
int phev_study_thresholds(const phev_run_spec *base, const double *thresholds, long first,
                          long stride, long count, int horizon_days, int jobs,
                          phev_replace_row *rows, phev_error *err);

/* What `phevlife sweep` prints (the CSV with --csv, else a line per bound and a count) and
 * writes to `out` (the sweep as JSON) when out is not NULL. 1 when the file cannot be written. */
int phev_sweep_write(const phev_sweep_spec *s, const phev_sweep_cell *cells,
                     const phev_ratio_bounds *bounds, int n_bounds, const char *out, int csv,
                     phev_error *err);
/* What `phevlife replace-study` prints (the table, or CSV with --csv) and writes to `out`
 * ({"horizon_days", "rows"}). */
int phev_replace_write(const phev_replace_row *rows, int n, int horizon_days, const char *out,
                       int csv, phev_error *err);

#endif
