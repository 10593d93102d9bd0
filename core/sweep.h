/* Price and size sweeps, cost-ratio bounds and the preemptive-replacement study (the thesis's
 * analyses: paper 1's price maps and battery:H2 ratio band, paper 3's replacement question).
 *
 * A sweep is a base run specification, axes over prices, component sizes and (for a run on a
 * bank) the bank's seed, a list of strategies and a horizon: one day per cell (from a new pack;
 * projected battery life = 1 / the day's wear, as paper 1) or a whole lifetime per cell. Cells are
 * numbered so that any one can be computed alone from (spec, index): a sweep is resumable and
 * splits over workers. */
#ifndef PHEV_SWEEP_H
#define PHEV_SWEEP_H

#include "error.h"
#include "lifetime.h"

#define PHEV_SWEEP_MAX_AXES 6
#define PHEV_SWEEP_MAX_POINTS 1000      /* values on one axis */
#define PHEV_SWEEP_MAX_DAY_CELLS 100000 /* cells of a day sweep */
#define PHEV_SWEEP_MAX_LIFE_CELLS 2000  /* cells of a lifetime sweep */
#define PHEV_SWEEP_MAX_STRATEGIES 6

typedef enum {
    PHEV_AXIS_H2,             /* a_H2, per kg */
    PHEV_AXIS_BATTERY,        /* a_b, per kWh */
    PHEV_AXIS_GRID,           /* a_g, per kWh */
    PHEV_AXIS_FC,             /* a_fc, per kW */
    PHEV_AXIS_CELLS_PARALLEL, /* battery strings in parallel */
    PHEV_AXIS_FC_POWER_KW,    /* fuel-cell rated power */
    /* the seed of the base run's bank: each cell drives a bank generated from the base bank's
     * parameters with this seed (a batch of runs over bank seeds, issue 16) */
    PHEV_AXIS_BANK_SEED,
} phev_axis_kind;

typedef struct {
    phev_axis_kind kind;
    int n;
    const double *values; /* not owned */
} phev_axis;

typedef struct {
    phev_run_spec base; /* its strategy kind is replaced by each of `strategies` */
    int n_axes;
    phev_axis axes[PHEV_SWEEP_MAX_AXES];
    int n_strategies;
    phev_strategy_kind strategies[PHEV_SWEEP_MAX_STRATEGIES];
    phev_horizon horizon;
} phev_sweep_spec;

typedef struct {
    long index;
    int strategy; /* index into spec.strategies */
    double value[PHEV_SWEEP_MAX_AXES];
    int days;
    const char *eol_reason; /* lifetime horizon */
    double cost_total, cost_h2, cost_battery, cost_grid, cost_fc;
    double h2_kg, grid_kwh;
    double delta_b, delta_fc;      /* day: the day's wear; lifetime: at the end */
    double life_days;              /* day: projected battery life 1 / delta_b; lifetime: days */
    double soc_end_drive, soc_min; /* day horizon */
    double battery_net_kwh;        /* day horizon: out of the terminals minus in */
    double fc_hours;
    long fc_starts;
    long infeasible_s;
} phev_sweep_cell;

const char *phev_axis_name(phev_axis_kind k); /* "h2", "battery", "grid", "fc", ... */
int phev_axis_parse(const char *name, phev_axis_kind *out, phev_error *err);

int phev_sweep_check(const phev_sweep_spec *s, phev_error *err);
long phev_sweep_count(const phev_sweep_spec *s);
/* Computes cell `index` (strategies slowest, the last axis fastest). */
int phev_sweep_run_cell(const phev_sweep_spec *s, long index, phev_sweep_cell *out,
                        phev_error *err);
/* The first day of cell `index` (for a day sweep, the cell's own day) with its profile at the
 * strategy's decision interval, which the caller frees with phev_profile_free. Recomputing is
 * deterministic, so it equals the day the cell was computed from; nothing per cell is kept. */
int phev_sweep_cell_day(const phev_sweep_spec *s, long index, phev_day_result *day,
                        phev_profile *profile, phev_error *err);

/* The battery:H2 price-ratio band of thesis table 3, at one grid price: the ratio r = pack price
 * (a_b * nominal pack kWh) / a_H2 at which ddp first uses more hydrogen than ddp_nodeg (wear
 * management starts), and the one at which its day no longer discharges the battery (net
 * battery energy out below 1 % of ddp_nodeg's). a_H2 stays the base price; a_b follows r. Both
 * are located on a log-spaced scan of [ratio_lo, ratio_hi] and refined by bisection to a
 * relative width of rel_tol. */
typedef struct {
    double grid_per_kwh;
    double ratio_first_fc;     /* NAN if not found in the range */
    double ratio_no_discharge; /* NAN if not found in the range */
    int evaluations;           /* ddp days solved */
} phev_ratio_bounds;

int phev_ratio_bounds_find(const phev_run_spec *base, double grid_per_kwh, double ratio_lo,
                           double ratio_hi, int scan_points, double rel_tol, phev_ratio_bounds *out,
                           phev_error *err);

/* The day-horizon criteria of the bounds at one ratio (exposed so tests can compare the
 * bisection with a dense grid). */
int phev_ratio_day(const phev_run_spec *base, double grid_per_kwh, double ratio,
                   int *uses_fc_for_wear, int *no_discharge, phev_error *err);

/* Preemptive replacement: a run of horizon_days (0: twice the life without replacement) with
 * the pack replaced whenever delta_b reaches each threshold (1 = at end of life), its costs
 * with and without the forfeited remaining pack life. */
typedef struct {
    double threshold;
    int days;
    int replacements;
    double cost_h2, cost_battery, cost_grid, cost_fc, cost_forfeit;
    double total_with_forfeit, total_without_forfeit;
} phev_replace_row;

int phev_replace_study(const phev_run_spec *base, const double *thresholds, int n, int horizon_days,
                       phev_replace_row *rows, phev_error *err);
/* Fails (field "/thresholds") on the first threshold outside (0, 1], its index in *bad. */
int phev_replace_check(const double *thresholds, int n, int *bad, phev_error *err);
/* The horizon a study of horizon_days runs over: horizon_days itself, or for 0 twice the life
 * without replacement (one lifetime run; at most PHEV_MAX_DAYS). Computed once, it lets the
 * thresholds be studied one call each with the same horizon. */
int phev_replace_horizon(const phev_run_spec *base, int horizon_days, int *out, phev_error *err);

#endif
