/* Sweeps and preemptive-replacement studies as JSON, for the REST API (core/sweep.h). A sweep
 * body is a run body (api/run_json.h, server/run_request.h) without "strategy", plus:
 *
 *   "strategies"  ["ddp", "cdcs", ...] 1 to PHEV_SWEEP_MAX_STRATEGIES strategy names
 *   "axes"        {"h2": [v, ...] | {"start", "stop", "step"}, "battery": ..., "grid": ...,
 *                  "fc": ..., "cells_parallel": ..., "fc_power_kw": ...} in the order given
 *                  (the last axis varies fastest); a range includes stop
 *   "horizon"     "day" (default) | "lifetime"
 *   "bounds"      optional {"ratio_lo" (50), "ratio_hi" (5000)}: the battery:H2 ratio bounds,
 *                 one per grid price, computed after the cells
 *
 * A replace-study body is a run body plus "thresholds" ([v, ...] or a range, each in (0, 1];
 * default 0.5 to 0.95 by 0.05) and "horizon_days" (0, the default: twice the life).
 * Cells, bounds and rows are written with the field names of `phevlife sweep --out`. */
#ifndef PHEV_SWEEP_JSON_H
#define PHEV_SWEEP_JSON_H

#include <jansson.h>

#include "error.h"
#include "sweep.h"

#define PHEV_REPLACE_MAX_THRESHOLDS 100

typedef struct {
    int n_axes;
    phev_axis_kind kind[PHEV_SWEEP_MAX_AXES];
    int n[PHEV_SWEEP_MAX_AXES];
    double *values[PHEV_SWEEP_MAX_AXES]; /* owned */
    int n_strategies;
    phev_strategy_kind strategies[PHEV_SWEEP_MAX_STRATEGIES];
    phev_horizon horizon;
    int bounds;
    double ratio_lo, ratio_hi;
} phev_sweep_params;

/* The members above, NULL-terminated. */
const char *const *phev_sweep_params_keys(void);
/* Reads them from a sweep body (other members are ignored). */
int phev_sweep_params_from_json(const json_t *body, phev_sweep_params *p, phev_error *err);
/* The stored form: the members above, every one explicit (readable by _from_json). */
json_t *phev_sweep_params_to_json(const phev_sweep_params *p);
void phev_sweep_params_free(phev_sweep_params *p);
/* The spec's axes, strategies and horizon (the values stay owned by p); base left to the caller. */
void phev_sweep_params_apply(const phev_sweep_params *p, phev_sweep_spec *s);
/* [{"name": "h2", "values": [...]}, ...] */
json_t *phev_sweep_axes_to_json(const phev_sweep_params *p);
json_t *phev_sweep_strategies_to_json(const phev_sweep_params *p);

json_t *phev_sweep_cell_to_json(const phev_sweep_spec *s, const phev_sweep_cell *c);
json_t *phev_ratio_bounds_to_json(const phev_ratio_bounds *b);

typedef struct {
    int n;
    double *thresholds; /* owned */
    int horizon_days;
} phev_replace_params;

const char *const *phev_replace_params_keys(void);
int phev_replace_params_from_json(const json_t *body, phev_replace_params *p, phev_error *err);
json_t *phev_replace_params_to_json(const phev_replace_params *p);
void phev_replace_params_free(phev_replace_params *p);
json_t *phev_replace_row_to_json(const phev_replace_row *r);

#endif
