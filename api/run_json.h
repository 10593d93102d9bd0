/* Lifetime-run parameters and frozen run snapshots as JSON, for the REST API (model.md sections
 * 9 to 11). The members and their meaning follow `phevlife run`'s options:
 *
 *   "strategy"         "unmanaged" | "cdcs" (default) | "sr" | "schedule" | "ddp" | "ddp_nodeg"
 *   "strategy_params"  {"setting", and the names of phev_strategy_params(): "soc_cs",
 *                       "u_min_cs", "cs_tau_s", "cs_band", "soc_on", "soc_off", "u_sr",
 *                       "fallback_cs"}; the setting applies first, the values over it
 *   "schedule"         [u1, u2, ...] one command in [0, 1] per decision interval (schedule only)
 *   "dp"               {"decision_s", "soc_points", "u_points", "soc_grid_min", "soc_grid_max",
 *                       "threads", "soft_weight", "soft_width"}; the grid bounds may be null
 *                       (the battery's hard limits)
 *   "objective"        "linear" (default) | "quadratic"
 *   "max_days"         0 (until end of life, capped at PHEV_MAX_DAYS) to PHEV_MAX_DAYS
 *   "replace_at"       0 (never) or delta_b in (0, 1] at which the pack is replaced
 *   "profile_days"     up to PHEV_RUN_MAX_PROFILE_DAYS day numbers whose per-stage profile is
 *                      kept besides the first, the last and every 100th
 *
 * A snapshot is those members, every one written out, plus the resolved inputs:
 *   {"format": "phevlife-run-1", "vehicle": {complete vehicle}, "prices": {all five},
 *    "cycle": {cycle_json.h form} | "bank": {bank_json.h definition}, ...parameters}
 * so that a run computes from its snapshot alone, whatever happens later to the resources it
 * was made from. Errors name the member by JSON pointer ("/dp/soc_points"). */
#ifndef PHEV_RUN_JSON_H
#define PHEV_RUN_JSON_H

#include <jansson.h>
#include <stddef.h>

#include "bank.h"
#include "error.h"
#include "lifetime.h"

#define PHEV_RUN_SNAPSHOT_FORMAT "phevlife-run-1"
#define PHEV_RUN_MAX_PROFILE_DAYS 100

typedef struct {
    phev_strategy strategy; /* .schedule points into `schedule` */
    double *schedule;       /* owned */
    phev_objective objective;
    phev_dp_params dp;
    int max_days;
    double replace_at;
    int n_profile_days;
    int profile_days[PHEV_RUN_MAX_PROFILE_DAYS];
} phev_run_params;

/* The CLI's defaults: cdcs, linear objective, phev_dp_params_default(), until end of life. */
void phev_run_params_init(phev_run_params *p);
/* Reads the members above that `obj` has (others are left to the caller) over *p. */
int phev_run_params_from_json(const json_t *obj, phev_run_params *p, phev_error *err);
/* Every member, explicit. NULL when out of memory. */
json_t *phev_run_params_to_json(const phev_run_params *p);
void phev_run_params_free(phev_run_params *p);
/* The member names read by phev_run_params_from_json, NULL-terminated. */
const char *const *phev_run_params_keys(void);

/* The optimiser's grid settings with their limits and defaults (core/ddp.h), for clients:
 * {"params": [{"name", "min", "max", "default"}, ...] (decision_s, soc_points, u_points,
 * threads: the "dp" members a run body takes), "max_cells", "max_state_seconds"}. */
json_t *phev_dp_schema_json(void);
/* Whether the per-stage profile of `day` is kept (the last day is the caller's to add). */
int phev_run_params_keeps_profile(const phev_run_params *p, int day);

typedef struct {
    phev_vehicle vehicle;
    phev_prices prices;
    phev_cycle cycle;
    int has_cycle;
    const json_t *bank_json; /* the bank definition, borrowed from the snapshot, or NULL */
    phev_run_params params;
} phev_run_inputs;

/* Decodes a snapshot, except the bank, which stays JSON (bank_json) so that the caller can take
 * it from a cache: restoring a bank regenerates its cycles. */
int phev_run_inputs_from_json(const json_t *snapshot, phev_run_inputs *in, phev_error *err);
/* The checks phev_run_create makes, without allocating the optimiser (for a 422 before any
 * work): strategy, schedule length, the DP grid against the longest possible drive. */
int phev_run_inputs_check(const phev_run_inputs *in, phev_error *err);
/* `bank` must be the bank of in->bank_json when there is one. */
phev_run_spec phev_run_inputs_spec(const phev_run_inputs *in, const phev_bank *bank);
void phev_run_inputs_free(phev_run_inputs *in);

#endif
