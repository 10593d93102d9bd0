/* The lifetime run (model.md section 11): days repeated until the battery or the fuel cell
 * reaches end of life (delta >= 1) or max_days, each day's cycle taken from a fixed cycle or a
 * bank, each day solved by the strategy, the state carried to the next day. Optional preemptive
 * replacement of the pack at a delta_b threshold (2017 paper).
 *
 * A run is a sequence of phev_run_next() calls; the state between two days is the small
 * phev_run_carry, so a run stored after any day resumes bit-identically (the service relies on
 * this). */
#ifndef PHEV_LIFETIME_H
#define PHEV_LIFETIME_H

#include "bank.h"
#include "cancel.h"
#include "day.h"
#include "ddp.h"
#include "error.h"
#include "strategy.h"
#include "vehicle.h"

#define PHEV_MAX_DAYS 20000 /* ~55 years: the cap when no end of life comes */

typedef struct {
    const phev_vehicle *vehicle;
    const phev_prices *prices;
    const phev_cycle *cycle; /* every day this cycle, or NULL with a bank */
    const phev_bank *bank;
    /* Optional, with `cycle`: its bus demand for this vehicle's drivetrain, already built and
     * outliving the run (the cells of a sweep share one); NULL: the run builds it. */
    const phev_demand *demand;
    phev_strategy strategy;
    phev_objective objective;
    phev_dp_params dp;
    int max_days;      /* 0: until end of life (capped at PHEV_MAX_DAYS) */
    double replace_at; /* 0: never; else replace the pack when delta_b reaches it */
    /* asked between the days of the whole-run computations of sweep.h (a lifetime cell, a
     * replacement row, the bounds' days); NULL: never stop. phev_run_next does not ask: its
     * caller decides between two calls. */
    const phev_cancel *cancel;
} phev_run_spec;

/* Everything needed to continue a run after day `day`. */
typedef struct {
    int day; /* days completed */
    phev_carry state;
    int replacements;
} phev_run_carry;

typedef struct {
    int days;
    const char *eol_reason; /* "battery", "fuelcell", "max_days", or NULL while running */
    double distance_km, h2_kg, grid_kwh;
    double cost_h2, cost_battery, cost_grid, cost_fc, cost_replacement, cost_total;
    double fc_hours;
    long fc_starts;
    long infeasible_s;
    int infeasible_days;
    int replacements;
    double delta_b, delta_fc;
    double compute_ms;
} phev_summary;

typedef struct phev_run phev_run;

int phev_run_create(const phev_run_spec *spec, phev_run **out, phev_error *err);
void phev_run_destroy(phev_run *r);
/* Continue from a stored carry (resume). */
void phev_run_restore(phev_run *r, const phev_run_carry *c);
phev_run_carry phev_run_get_carry(const phev_run *r);

/* Computes the next day. Returns 1 when the run has ended with this day (or had already ended:
 * then out->day is 0), 0 when more days follow, -1 on error. `profile` may be NULL. */
int phev_run_next(phev_run *r, phev_day_result *out, phev_profile *profile, phev_error *err);

/* The longest drive of any day of this run, in steps (for sizing profiles). */
int phev_run_max_steps(const phev_run *r);

/* The run's optimiser (NULL for rule-based strategies), for the benchmark's phase timings. */
const phev_dp *phev_run_solver(const phev_run *r);

void phev_summary_add(phev_summary *s, const phev_day_result *d);

/* Called after each day of phev_run_to_end with its profile (NULL unless asked for). */
typedef void (*phev_day_fn)(void *ctx, const phev_day_result *d, const phev_profile *p);

/* What a caller of phev_run_continue hooks into its days. */
typedef struct {
    /* Whether day `day` fills the profile; NULL: every day does. The last day always does (it is
     * known to be the last only once computed, so it is then computed again from the carry
     * before it, with its profile: the engine is deterministic, the day is the same). */
    int (*wants_profile)(void *ctx, int day);
    /* After each day, with eol_reason of *sum already set on the last one and `p` the profile if
     * this day filled it, else NULL. Nonzero stops the run after this day. May be NULL. */
    int (*on_day)(void *ctx, const phev_day_result *d, const phev_profile *p);
    void *ctx;
} phev_run_hooks;

/* The one loop of days: continues `run` from its carry to its end, adding each day into *sum
 * (which holds the sums of the days before) and handing it to the hooks; `profile` may be NULL.
 * Asks the spec's cancel before each day. Returns 0 when the run ended, the on_day hook's value
 * when it stopped the run, -1 on error (err set; a cancel is PHEV_CANCELLED_FIELD). */
int phev_run_continue(phev_run *run, phev_profile *profile, const phev_run_hooks *hooks,
                      phev_summary *sum, phev_error *err);

/* Runs a spec to its end, summing its days into *sum (eol_reason set) and handing each to
 * on_day (may be NULL). Returns 0; -1 if the spec is refused (bad input, err names the field);
 * -2 if a day fails. */
int phev_run_to_end(const phev_run_spec *spec, int want_profile, phev_day_fn on_day, void *ctx,
                    phev_summary *sum, phev_error *err);
/* The first day of a spec alone; with `profile` non-NULL, its profile is allocated here and
 * filled (free it with phev_profile_free; on failure nothing is left to free). 0 or -1. */
int phev_run_first_day(const phev_run_spec *spec, phev_day_result *day, phev_profile *profile,
                       phev_error *err);
/* The end-of-life reason after a day, or NULL if the run goes on. */
const char *phev_run_end_reason(const phev_run_spec *spec, const phev_day_result *d, int day_count);
/* The engine's own end-of-life reason spelled `name` (for summaries read back), or NULL. */
const char *phev_run_end_reason_named(const char *name);

#endif
