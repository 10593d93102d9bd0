/* Discrete dynamic programming for one day (model.md section 10).
 *
 * Stages are the drive cut into decision intervals; the state is SOC on a uniform grid and, when
 * fuel-cell wear is priced, the previous command level (so start-stop and load-change wear are
 * priced exactly); the control is the fuel-cell command on u_points levels in [0, 1]. The stage
 * cost comes from the exact 1 s model (battery.h) run from each grid point; the terminal cost is
 * the recharge and the rest of the day's calendar wear as a function of the SOC at the end of the
 * drive. The backward recursion interpolates the cost-to-go linearly in SOC; the forward pass
 * re-minimises at the real state from the real initial SOC, and the reported day is the exact
 * forward simulation of the resulting schedule (day.h).
 *
 * The stage simulations do not depend on the cost-to-go, so all of them (stages x levels x grid
 * points) run first, split over threads by (stage, level) task; each task writes only its own
 * slots, so results are bit-identical for any thread count. */
#ifndef PHEV_DDP_H
#define PHEV_DDP_H

#include "day.h"
#include "ddp_kernel.h"
#include "error.h"

/* The grid's limits (served to clients by GET /presets as `dp_schema`, api/run_json.h). */
#define PHEV_DP_MIN_SOC_POINTS 3
#define PHEV_DP_MAX_SOC_POINTS 1001
#define PHEV_DP_MIN_U_POINTS 2
#define PHEV_DP_MAX_U_POINTS 51
#define PHEV_DP_MAX_THREADS 64
#define PHEV_DP_MIN_DECISION_S 1
#define PHEV_DP_MAX_DECISION_S 3600
#define PHEV_DP_MAX_REUSE_TOL 0.1
/* stages x levels x grid points held in memory at once (3 doubles each) */
#define PHEV_DP_MAX_CELLS 4000000
/* driving seconds x levels x grid points simulated per day */
#define PHEV_DP_MAX_STATE_SECONDS 500000000.0

typedef struct {
    int decision_s;
    int soc_points;
    int u_points;
    double soc_grid_min, soc_grid_max; /* NAN: the battery's hard limits */
    int threads;
    phev_kernel_kind kernel; /* the stepping path (AUTO: the widest this processor has) */
    /* 0: every day is solved exactly. > 0: cross-day reuse, an approximation (model.md 10):
     * a day keeps the backward solution of the last solved day while its degradations, rounded
     * down to multiples of reuse_tol, and its start SOC, rounded to the grid, are unchanged;
     * the forward pass and the reported day are always the day's own. */
    double reuse_tol;
} phev_dp_params;

phev_dp_params phev_dp_params_default(void);

/* Refuses grids too large for a day of n_steps driving seconds, naming the parameter. */
int phev_dp_check(const phev_dp_params *p, int n_steps, phev_error *err);

typedef struct phev_dp phev_dp;

/* A solver able to take any day of up to max_steps driving seconds; owns its worker threads. */
int phev_dp_create(const phev_dp_params *p, int max_steps, phev_dp **out, phev_error *err);
void phev_dp_destroy(phev_dp *dp);

/* Solves the day from `carry` and drives it; out->dp_gap holds the grid estimate's relative
 * difference from the forward result. */
int phev_dp_day(phev_dp *dp, const phev_day_env *env, const phev_pack_day *pack,
                const phev_carry *carry, const phev_objective *obj, phev_day_result *out,
                phev_profile *profile, phev_error *err);

/* 1 if the last day computed a backward solution, 0 if it reused one (reuse_tol > 0). */
int phev_dp_solved(const phev_dp *dp);

/* The day's stepping problem for the kernel (ddp_kernel.h), `tables` built from `pack`: the
 * optimiser's hot loop, exposed for the benchmark and the tests. */
void phev_dp_kernel_job(phev_kernel_job *job, const phev_day_env *env, const phev_pack_day *pack,
                        const phev_kernel_tables *tables, const phev_objective *obj);

/* State-seconds simulated by the last solved day (for the benchmark's throughput figure). */
double phev_dp_state_seconds(const phev_dp *dp);

/* Wall time of the last solved day's phases (for the benchmark): grid, levels and tables; the
 * first stage's reachable range (each later stage's is found from the stage simulations before
 * it, among them); the stage simulations (every worker, the terminal cost included); the
 * terminal cost alone (a charge simulation, on the last worker); the backward recursion; the
 * forward re-minimisation; the reported day's own simulation (drive and charge). On two threads
 * or more a worker runs the day's charge beside the drive, or, where a day repeats the previous
 * day's choices, the forward pass's simulations along them and the charge after them beside the
 * other workers' stage simulations (ddp.c, `ahead`); on one thread the charge is stepped beside
 * the drive. */
typedef struct {
    double prepare_ms, reachable_ms, stages_ms, terminal_ms, backward_ms, forward_ms, drive_ms;
    /* two threads or more: the drive's wait for the worker's charge, and the stages the
     * forward pass took from the worker's simulations ahead */
    double charge_wait_ms;
    int stages_ahead;
} phev_dp_timing;
const phev_dp_timing *phev_dp_last_timing(const phev_dp *dp);

#endif
