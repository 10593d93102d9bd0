/* Sweep cells, replacement-study rows and ratio bounds as lossless JSON, for the result files of
 * the Slurm spool (slurm/spool.h): a value read back is bit for bit the value computed, so the
 * output merged from a spool is byte for byte that of the same study computed here.
 *
 * Every field of the structure is written; reals with 17 significant digits (they read back
 * exactly), a real that is not finite as "inf", "-inf", "nan" or "-nan" (a day cell without
 * battery wear has life_days = inf; a bound not found is nan), integers as integers, a cell's
 * eol_reason as the engine's name or null. Readers reject unknown, missing and mistyped members
 * and name them by JSON pointer under `ptr`. */
#ifndef PHEV_EXACT_JSON_H
#define PHEV_EXACT_JSON_H

#include <jansson.h>

#include "error.h"
#include "sweep.h"

/* {"index", "strategy" (its position in s->strategies), "values" (one per axis), "days",
 *  "eol_reason", "cost_total", ..., "fc_starts", "infeasible_s"} */
json_t *phev_cell_to_exact_json(const phev_sweep_spec *s, const phev_sweep_cell *c);
/* Checks the strategy position and the number of values against s. */
int phev_cell_from_exact_json(const json_t *j, const phev_sweep_spec *s, const char *ptr,
                              phev_sweep_cell *c, phev_error *err);

json_t *phev_row_to_exact_json(const phev_replace_row *r);
int phev_row_from_exact_json(const json_t *j, const char *ptr, phev_replace_row *r,
                             phev_error *err);

json_t *phev_bounds_to_exact_json(const phev_ratio_bounds *b);
int phev_bounds_from_exact_json(const json_t *j, const char *ptr, phev_ratio_bounds *b,
                                phev_error *err);

#endif
