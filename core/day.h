/* One 24 h day (model.md sections 1, 5, 7, 8): drive the cycle second by second under a strategy,
 * recharge from the grid to SOC_full, rest at SOC_full; the day's money and wear.
 *
 * The state-independent parts (bus demand each second, pack tables for the day's degradation)
 * are built once (phev_day_env, phev_pack_day) and shared with the optimiser (ddp.h), which
 * evaluates the same per-second model from many SOC grid points. */
#ifndef PHEV_DAY_H
#define PHEV_DAY_H

#include "battery.h"
#include "cycle.h"
#include "drivetrain.h"
#include "error.h"
#include "prices.h"
#include "strategy.h"
#include "vehicle.h"

#define PHEV_DAY_S 86400

/* What the optimiser minimises (the reported costs are always plain money). */
typedef struct {
    phev_objective_kind kind;
    int battery_wear;   /* 0 for ddp_nodeg: battery wear left out (still reported) */
    double soft_weight; /* money per second at soft_width outside [soc_min, soc_max] */
    double soft_width;  /* SOC distance at which the quadratic penalty reaches soft_weight */
} phev_objective;

phev_objective phev_objective_default(void);

/* Everything about a day that does not depend on the battery state. */
typedef struct {
    const phev_vehicle *vehicle;
    const phev_prices *prices;
    const phev_cycle *cycle;
    const phev_demand *demand;
    double pack_kwh;     /* nominal pack energy, for the wear price */
    double battery_cost; /* a_b * E_pack: money per unit of delta_b */
    double fc_cost;      /* a_fc * P_fc_max_kW: money per unit of delta_fc */
    double pause_s;      /* compressed pauses */
    double rest_s;       /* 24 h minus driving and pauses: charging + storage */
} phev_day_env;

/* The state one day hands to the next. */
typedef struct {
    double soc;
    double delta_b, delta_fc;
} phev_carry;

typedef struct {
    int day;
    char cycle[PHEV_CYCLE_NAME_MAX];
    double distance_km;
    double h2_kg, grid_kwh;
    double cost_h2, cost_battery, cost_grid, cost_fc, cost_total;
    double delta_b, delta_fc; /* at the end of the day */
    double d_delta_b, d_delta_b_cyc, d_delta_b_cal, d_delta_fc;
    double capacity_ah; /* capacity the day was driven with */
    double soc_start, soc_end_drive, soc_min, soc_next;
    double phi_dod_mean; /* over the driving seconds */
    double fc_hours;
    int fc_starts;
    int infeasible_s;     /* seconds the trace could not be followed */
    double shortfall_kwh; /* traction energy not delivered */
    int curtailed_s;      /* seconds the fuel cell was held back (charge limit, empty tank) */
    int soc_floor_hit;    /* the pack reached soc_hard_min while driving */
    double wheel_kwh, battery_out_kwh, battery_in_kwh, fc_bus_kwh, stored_kwh;
    double charge_s;
    int charge_complete;
    double objective; /* the optimiser's objective evaluated on this day */
    double penalty;   /* soft-SOC part of it */
    double dp_gap;    /* (grid estimate - objective) / objective, ddp only */
    double compute_ms;
    double replacement_cost; /* preemptive replacement: forfeited pack life charged today */
    int replaced;            /* the pack was replaced at the end of this day */
} phev_day_result;

/* Per-interval profile of the drive: means over each `step_s` seconds, SOC at the interval end. */
typedef struct {
    int cap, n, step_s;
    double *t_s, *u, *soc, *p_batt_w, *p_fc_w;
} phev_profile;

int phev_profile_alloc(phev_profile *p, int n_steps, int step_s);
void phev_profile_free(phev_profile *p);

int phev_day_env_init(phev_day_env *env, const phev_vehicle *v, const phev_prices *prices,
                      const phev_cycle *c, const phev_demand *d, phev_error *err);

/* Drives the day with a rule-based strategy or a schedule and returns its result; `pack` must be
 * built for carry->delta_b. `profile` may be NULL. */
void phev_day_run(const phev_day_env *env, const phev_pack_day *pack, const phev_carry *carry,
                  const phev_strategy *s, const phev_objective *obj, phev_day_result *out,
                  phev_profile *profile);

/* The charge after the drive, from the SOC the drive ended at (phev_charge over env->rest_s):
 * called once per day, it may hand over a charge simulated elsewhere meanwhile from that very
 * SOC, which gives the same result. */
typedef void (*phev_charge_fn)(void *ctx, const phev_day_env *env, const phev_pack_day *pack,
                               double soc_end_drive, phev_charge_result *out);

/* What a caller that has already simulated the day's schedule can hand to the day's own
 * simulation (phev_dp_day): each is used only where it gives the very bits that simulation
 * would compute itself, so the result never depends on it. */
typedef struct {
    phev_charge_fn charge; /* NULL: the charge is simulated here */
    void *ctx;
    /* NULL, or the SOC the schedule predicts after each driving second k, at [k + 1]: a second
     * whose own step gives those bits goes on from the value in memory, so the processor can
     * start the next second before this one's chain of dependent operations has ended */
    const double *soc_path;
    /* with no `charge`: NAN, or the SOC the drive is predicted to end at, from which the charge
     * is stepped second by second beside the drive (kept if the drive ends there) */
    double charge_from;
} phev_day_help;

/* phev_day_run with that help. */
void phev_day_run_helped(const phev_day_env *env, const phev_pack_day *pack,
                         const phev_carry *carry, const phev_strategy *s, const phev_objective *obj,
                         phev_day_result *out, phev_profile *profile, const phev_day_help *help);

/* The carry state after a day. */
phev_carry phev_day_next(const phev_carry *c, const phev_day_result *r);

/* Money per second of the soft SOC penalty. */
static inline double phev_soft_penalty(const phev_objective *o, double soc_min, double soc_max,
                                       double soc) {
    double x = soc < soc_min ? soc_min - soc : soc > soc_max ? soc - soc_max : 0.0;
    if (x == 0.0) return 0.0;
    x /= o->soft_width;
    return o->soft_weight * x * x;
}

#endif
