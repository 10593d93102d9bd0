#include "ddp.h"

#include <math.h>
#include <pthread.h>
#include <sched.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define J_PER_KWH 3.6e6
#define GRID_SNAP 1e-9 /* a SOC this close (in grid cells) to a grid point is on it */

struct phev_dp {
    phev_dp_params p;
    int max_steps, max_stages;
    /* per day */
    int n_stages, n_prev;
    double gmin, dx;
    void *block;                  /* every table below */
    double *grid;                 /* soc_points */
    double *fc_bus_w, *u;         /* u_points */
    double *fc_rep;               /* [level][point]: fc_bus_w[level] repeated */
    double *c_h2, *c_fc_fixed;    /* [stage][level], money */
    double *c_fc_change;          /* [from level][level]: the command change's fuel-cell money */
    double *base, *ctg_end;       /* [level][point]: a stage's terms independent of the entry */
    double *soc_end, *wear, *pen; /* [stage][level][point] */
    double *cost_to_go;           /* [stage + 1][prev][point] */
    double *schedule;             /* max_stages */
    int *i_lo, *i_hi;             /* per stage: grid points reachable from today's start */
    atomic_int *bounds_done;      /* per stage: its two bounding tasks that have ended */
    double *trace_soc, *trace_wall, *trace_cal; /* terminal-cost charge trace */
    /* The forward pass's path: the SOC after each driving second along the schedule (path[k +
     * 1]), copied from the stage simulations' traces ([second][level], `stride` levels a row),
     * which the day's own simulation may go on from (day.h phev_day_help) */
    double *path, *stage_trace;
    int stride;
    double state_seconds;
    /* workers */
    int n_threads;
    pthread_t *threads;
    pthread_barrier_t start, done;
    int quit;
    /* what the workers do between start and done: the stage simulations, or the day's charge
     * on the last worker */
    enum { WORK_SOLVE, WORK_CHARGE } work;
    /* WORK_CHARGE: the last worker charges from the SOC the forward pass ends at, which the
     * day's drive ends at too unless the drive must depart from the schedule */
    double charge_from;
    const phev_pack_day *charge_pack;
    phev_charge_result charge;
    int charge_pending; /* a WORK_CHARGE is under way: its end is still to be waited for */
    /* `ahead` (where the previous day repeated the one before): the last worker, beside the
     * other workers' stage simulations, also runs the forward pass's stage simulations along
     * the previous day's choices (`guess`) from `ahead_start`, which need nothing from the
     * recursion, and then, beside the recursion (which has one thread), the day's charge from
     * where that path ends: the forward pass and the drive find both done */
    int ahead;
    double ahead_start;
    double *ahead_from;                   /* per stage: the SOC it was simulated from */
    double *ahead_e, *ahead_w, *ahead_pn; /* [stage][level]: its results */
    int *guess;                           /* per stage: the level chosen the day before */
    double *ahead_path, *ahead_trace;     /* the path along `guess`, and the worker's trace */
    int guess_stages;                     /* the stages of that day */
    int repeated; /* that day chose as the day before it: worth running ahead */
    atomic_int next_task;
    atomic_int ranges_known; /* stages whose reachable range is known (what their tasks read) */
    int widen;               /* grid points added to each side of every reachable range */
    /* the day's stepping problem */
    phev_kernel_fn kernel;
    phev_kernel_tables *tables;
    phev_kernel_job job;
    const phev_day_env *env;
    const phev_objective *obj;
    int n_steps;
    phev_dp_timing timing;
    int solved; /* the last day computed its own solution (reuse_tol: or an anchor's) */
    /* cross-day reuse: the anchor the kept solution was computed for */
    phev_pack_day *anchor_pack;
    int have_anchor;
    phev_carry anchor;
    const phev_demand *anchor_demand;
    const phev_prices *anchor_prices;
    phev_objective anchor_obj;
};

static double now_ms(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

phev_dp_params phev_dp_params_default(void) {
    phev_dp_params p = {200, 101, 11, NAN, NAN, 1, PHEV_KERNEL_AUTO, 0.0};
    return p;
}

static int n_stages_for(int n_steps, int decision_s) {
    return (n_steps + decision_s - 1) / decision_s;
}

int phev_dp_check(const phev_dp_params *p, int n_steps, phev_error *err) {
    if (p->decision_s < PHEV_DP_MIN_DECISION_S || p->decision_s > PHEV_DP_MAX_DECISION_S)
        return phev_fail(err, "/dp/decision_s", "must be %d to %d s, got %d",
                         PHEV_DP_MIN_DECISION_S, PHEV_DP_MAX_DECISION_S, p->decision_s);
    if (p->soc_points < PHEV_DP_MIN_SOC_POINTS || p->soc_points > PHEV_DP_MAX_SOC_POINTS)
        return phev_fail(err, "/dp/soc_points", "must be %d to %d, got %d", PHEV_DP_MIN_SOC_POINTS,
                         PHEV_DP_MAX_SOC_POINTS, p->soc_points);
    if (p->u_points < PHEV_DP_MIN_U_POINTS || p->u_points > PHEV_DP_MAX_U_POINTS)
        return phev_fail(err, "/dp/u_points", "must be %d to %d, got %d", PHEV_DP_MIN_U_POINTS,
                         PHEV_DP_MAX_U_POINTS, p->u_points);
    if (!(p->reuse_tol >= 0.0 && p->reuse_tol <= PHEV_DP_MAX_REUSE_TOL))
        return phev_fail(err, "/dp/reuse_tol", "must be 0 (solve every day) to %g, got %g",
                         PHEV_DP_MAX_REUSE_TOL, p->reuse_tol);
    if (!phev_kernel_available(p->kernel))
        return phev_fail(err, "/dp/kernel", "the %s path is not supported by this processor",
                         phev_kernel_name(p->kernel));
    if (p->threads < 1 || p->threads > PHEV_DP_MAX_THREADS)
        return phev_fail(err, "/dp/threads", "must be 1 to %d, got %d", PHEV_DP_MAX_THREADS,
                         p->threads);
    if (!isnan(p->soc_grid_min) || !isnan(p->soc_grid_max)) {
        if (!(p->soc_grid_min >= 0.0 && p->soc_grid_max <= 1.0 &&
              p->soc_grid_min < p->soc_grid_max))
            return phev_fail(err, "/dp/soc_grid_min",
                             "the SOC grid needs 0 <= soc_grid_min < soc_grid_max <= 1");
    }
    double cells = (double)n_stages_for(n_steps, p->decision_s) * p->u_points * p->soc_points;
    if (cells > PHEV_DP_MAX_CELLS)
        return phev_fail(err, "/dp/decision_s",
                         "stages x u_points x soc_points = %.0f exceeds the limit %d: use "
                         "longer decision intervals or a coarser grid",
                         cells, PHEV_DP_MAX_CELLS);
    double work = (double)n_steps * p->u_points * p->soc_points;
    if (work > PHEV_DP_MAX_STATE_SECONDS)
        return phev_fail(err, "/dp/soc_points",
                         "driving seconds x u_points x soc_points = %.3g exceeds the limit %.3g",
                         work, PHEV_DP_MAX_STATE_SECONDS);
    return 0;
}

static size_t cell(const phev_dp *dp, int s, int j, int i) {
    return ((size_t)s * dp->p.u_points + (size_t)j) * dp->p.soc_points + (size_t)i;
}

static size_t ctg(const phev_dp *dp, int s, int prev, int i) {
    return ((size_t)s * dp->n_prev + (size_t)prev) * dp->p.soc_points + (size_t)i;
}

void phev_dp_kernel_job(phev_kernel_job *job, const phev_day_env *env, const phev_pack_day *pack,
                        const phev_kernel_tables *tables, const phev_objective *obj) {
    const phev_battery *b = &env->vehicle->battery;
    job->pack = pack;
    job->tables = tables;
    job->bus_w = env->demand->bus_w;
    job->regen_w = env->demand->regen_w;
    job->pauses = env->cycle->pauses;
    job->n_pauses = env->cycle->n_pauses;
    job->soc_min = b->soc_min;
    job->soc_max = b->soc_max;
    job->soft_weight = obj->soft_weight;
    job->soft_width = obj->soft_width;
    job->trace = NULL;
    job->trace_stride = 0;
}

static void stage_bounds(const phev_dp *dp, int s, int n_steps, int *k0, int *k1) {
    *k0 = s * dp->p.decision_s;
    *k1 = *k0 + dp->p.decision_s;
    if (*k1 > n_steps) *k1 = n_steps;
}

/* All grid points of one (stage, level) task. */
static void run_task(phev_dp *dp, int s, int j) {
    int k0, k1;
    stage_bounds(dp, s, dp->n_steps, &k0, &k1);
    for (int i = 0; i < dp->i_lo[s]; i++) dp->soc_end[cell(dp, s, j, i)] = NAN;
    for (int i = dp->i_hi[s] + 1; i < dp->p.soc_points; i++) dp->soc_end[cell(dp, s, j, i)] = NAN;
    int lo = dp->i_lo[s], n = dp->i_hi[s] + 1 - lo;
    size_t c = cell(dp, s, j, lo);
    dp->kernel(&dp->job, k0, k1, &dp->fc_rep[(size_t)j * dp->p.soc_points + (size_t)lo],
               &dp->grid[lo], n, &dp->soc_end[c], &dp->wear[c], &dp->pen[c]);
}

static void terminal_cost(phev_dp *dp);
static void next_range(phev_dp *dp, int s);

static double run_ahead(phev_dp *dp);

/* The last worker's serial work of a day before its stage tasks, chains of dependent steps that
 * the other workers' tasks run beside: the terminal cost (a charge simulation), and `ahead` the
 * forward pass's simulations along yesterday's choices. */
static void serial_share(phev_dp *dp) {
    terminal_cost(dp);
    if (dp->ahead) dp->charge_from = run_ahead(dp);
}

/* A worker's part of the day: the last worker first does its serial share (serial_share), then
 * every worker takes the next (stage, level) task, stage after stage, each stage's two bounding
 * levels (u = 0 and u = 1) first: whoever ends the second of them finds the next stage's reachable
 * range from their end points, which the next stage's tasks wait for. Which worker computes a task
 * does not change its result. */
static void run_share(phev_dp *dp, int worker) {
    int nu = dp->p.u_points, tasks = dp->n_stages * nu;
    if (worker == dp->n_threads - 1) serial_share(dp);
    for (;;) {
        int t = atomic_fetch_add(&dp->next_task, 1);
        if (t >= tasks) break;
        int s = t / nu, slot = t % nu, j = slot == 0 ? 0 : slot == 1 ? nu - 1 : slot - 1;
        while (atomic_load_explicit(&dp->ranges_known, memory_order_acquire) <= s) sched_yield();
        run_task(dp, s, j);
        /* the second bounding task to end reads both ends (the other's through this order) */
        if (slot < 2 &&
            atomic_fetch_add_explicit(&dp->bounds_done[s], 1, memory_order_acq_rel) == 1)
            next_range(dp, s);
    }
}

typedef struct {
    phev_dp *dp;
    int worker;
} worker_arg;

static void *worker_main(void *arg) {
    worker_arg a = *(worker_arg *)arg;
    free(arg);
    phev_dp *dp = a.dp;
    for (;;) {
        pthread_barrier_wait(&dp->start);
        if (dp->quit) return NULL;
        if (dp->work == WORK_SOLVE) {
            run_share(dp, a.worker);
        } else if (a.worker == dp->n_threads - 1) {
            const phev_vehicle *v = dp->env->vehicle;
            phev_charge(&v->charger, &v->battery, dp->charge_pack, dp->charge_from, dp->env->rest_s,
                        &dp->charge, NULL);
        }
        pthread_barrier_wait(&dp->done);
    }
}

/* Every table of the solver in one block, so that a solver freed and created again (a sweep
 * creates one per cell) gets the same memory back from the allocator instead of fresh pages,
 * which the kernel would have to fault in and clear. The large tables are not cleared: every
 * slot is written before it is read (points outside a stage's reachable range get a NAN end
 * SOC and are never read otherwise). */
static void *carve(char **cursor, size_t bytes) {
    void *p = *cursor;
    *cursor += (bytes + 63) / 64 * 64;
    return p;
}

static int alloc_all(phev_dp *dp) {
    size_t ns = (size_t)dp->p.soc_points, nu = (size_t)dp->p.u_points, st = (size_t)dp->max_stages;
    size_t cells = st * nu * ns, d = sizeof(double), trace = (PHEV_DAY_S + 1) * d;
    size_t small = (2 * ns + 2 * nu + 3 * nu * ns + 6 * st * nu + nu * nu + 2 * st) * d +
                   3 * st * sizeof(int) + st * sizeof(atomic_int);
    size_t stride = (nu + 7) / 8 * 8, steps = (size_t)dp->max_steps + 1;
    size_t paths = (2 * steps + 2 * (size_t)dp->p.decision_s * stride) * d;
    size_t bytes = sizeof *dp->tables + small + 3 * cells * d + (st + 1) * nu * ns * d + 3 * trace +
                   paths + (dp->p.reuse_tol > 0.0 ? sizeof *dp->anchor_pack : 0) + 64 * 32;
    dp->block = aligned_alloc(64, (bytes + 63) / 64 * 64);
    if (!dp->block) return -1;
    char *at = dp->block;
    dp->tables = carve(&at, sizeof *dp->tables);
    dp->tables->fixed_id = 0; /* built from no pack yet */
    dp->grid = carve(&at, ns * d);
    dp->fc_bus_w = carve(&at, nu * d);
    dp->u = carve(&at, nu * d);
    dp->fc_rep = carve(&at, nu * ns * d);
    dp->c_h2 = carve(&at, st * nu * d);
    dp->c_fc_fixed = carve(&at, st * nu * d);
    dp->c_fc_change = carve(&at, nu * nu * d);
    dp->base = carve(&at, nu * ns * d);
    dp->ctg_end = carve(&at, nu * ns * d);
    dp->schedule = carve(&at, st * d);
    dp->i_lo = carve(&at, st * sizeof(int));
    dp->i_hi = carve(&at, st * sizeof(int));
    dp->bounds_done = carve(&at, st * sizeof(atomic_int));
    dp->ahead_from = carve(&at, st * d);
    dp->ahead_e = carve(&at, st * nu * d);
    dp->ahead_w = carve(&at, st * nu * d);
    dp->ahead_pn = carve(&at, st * nu * d);
    dp->guess = carve(&at, st * sizeof(int));
    memset(dp->grid, 0, (size_t)(at - (char *)dp->grid)); /* the small ones, for tidiness */
    dp->soc_end = carve(&at, cells * d);
    dp->wear = carve(&at, cells * d);
    dp->pen = carve(&at, cells * d);
    dp->cost_to_go = carve(&at, (st + 1) * nu * ns * d);
    dp->trace_soc = carve(&at, trace);
    dp->trace_wall = carve(&at, trace);
    dp->trace_cal = carve(&at, trace);
    dp->stride = (int)stride;
    dp->path = carve(&at, steps * d);
    dp->ahead_path = carve(&at, steps * d);
    dp->stage_trace = carve(&at, (size_t)dp->p.decision_s * stride * d);
    dp->ahead_trace = carve(&at, (size_t)dp->p.decision_s * stride * d);
    dp->anchor_pack = dp->p.reuse_tol > 0.0 ? carve(&at, sizeof *dp->anchor_pack) : NULL;
    return 0;
}

static void free_all(phev_dp *dp) {
    free(dp->block);
}

int phev_dp_create(const phev_dp_params *p, int max_steps, phev_dp **out, phev_error *err) {
    *out = NULL;
    if (phev_dp_check(p, max_steps, err)) return -1;
    phev_dp *dp = calloc(1, sizeof *dp);
    if (!dp) return phev_fail(err, "/dp", "out of memory");
    dp->p = *p;
    dp->kernel = phev_kernel_get(p->kernel);
    dp->max_steps = max_steps;
    dp->max_stages = n_stages_for(max_steps, p->decision_s);
    if (alloc_all(dp)) {
        free_all(dp);
        free(dp);
        return phev_fail(err, "/dp", "out of memory for the DP tables");
    }
    dp->n_threads = p->threads;
    if (dp->n_threads > 1) {
        pthread_barrier_init(&dp->start, NULL, (unsigned)dp->n_threads);
        pthread_barrier_init(&dp->done, NULL, (unsigned)dp->n_threads);
        dp->threads = calloc((size_t)dp->n_threads, sizeof *dp->threads);
        for (int t = 1; t < dp->n_threads; t++) {
            worker_arg *a = malloc(sizeof *a);
            a->dp = dp;
            a->worker = t;
            pthread_create(&dp->threads[t], NULL, worker_main, a);
        }
    }
    *out = dp;
    return 0;
}

void phev_dp_destroy(phev_dp *dp) {
    if (!dp) return;
    if (dp->n_threads > 1) {
        dp->quit = 1;
        pthread_barrier_wait(&dp->start);
        for (int t = 1; t < dp->n_threads; t++) pthread_join(dp->threads[t], NULL);
        pthread_barrier_destroy(&dp->start);
        pthread_barrier_destroy(&dp->done);
        free(dp->threads);
    }
    free_all(dp);
    free(dp);
}

/* A stage's objective c_h2 + c_b + c_fc + pen (or the sum of squares), in two parts: the
 * hydrogen and wear terms, then the fuel-cell money (which depends on the level the stage is
 * entered from) and the penalty, added in the same order as one expression would. */
static double stage_base(const phev_objective *o, double c_h2, double c_b) {
    return o->kind == PHEV_OBJECTIVE_LINEAR ? c_h2 + c_b : c_h2 * c_h2 + c_b * c_b;
}

static double stage_with_fc(const phev_objective *o, double base, double c_fc, double pen) {
    return o->kind == PHEV_OBJECTIVE_LINEAR ? base + c_fc + pen : base + c_fc * c_fc + pen;
}

/* Cost-to-go of level j's table at a SOC, linear between grid points; +inf off the grid. A SOC
 * within GRID_SNAP cells of a grid point reads that point alone (as grid_index rounds). */
static double interp_ctg(const phev_dp *dp, int s, int prev, double soc) {
    if (isnan(soc)) return INFINITY;
    double t = (soc - dp->gmin) / dp->dx;
    int n = dp->p.soc_points;
    if (t < -GRID_SNAP || t > n - 1 + GRID_SNAP) return INFINITY;
    const double *row = &dp->cost_to_go[ctg(dp, s, prev, 0)];
    double nearest = floor(t + 0.5);
    if (fabs(t - nearest) <= GRID_SNAP) return row[(int)nearest];
    int i = (int)t;
    double f = t - i;
    return row[i] + f * (row[i + 1] - row[i]);
}

/* Pauses strictly inside a stage stop and restart a running stack; one at its first step means
 * the stage starts with the stack off. */
static int pause_at(const phev_cycle *c, int k) {
    for (int i = 0; i < c->n_pauses; i++)
        if (c->pauses[i].at == k) return 1;
    return 0;
}

static int pauses_inside(const phev_cycle *c, int k0, int k1) {
    int n = 0;
    for (int i = 0; i < c->n_pauses; i++) n += c->pauses[i].at > k0 && c->pauses[i].at < k1;
    return n;
}

/* Levels, grid, and the state-independent money of each (stage, level). */
static void prepare_day(phev_dp *dp, const phev_day_env *env, const phev_carry *carry) {
    const phev_vehicle *v = env->vehicle;
    const phev_fuelcell *fc = &v->fuelcell;
    int n_steps = env->demand->n_steps;
    dp->n_stages = n_stages_for(n_steps, dp->p.decision_s);
    dp->n_prev = env->fc_cost > 0.0 ? dp->p.u_points : 1;
    double lo = isnan(dp->p.soc_grid_min) ? v->battery.soc_hard_min : dp->p.soc_grid_min;
    double hi = isnan(dp->p.soc_grid_max) ? v->battery.soc_hard_max : dp->p.soc_grid_max;
    dp->gmin = lo;
    dp->dx = (hi - lo) / (dp->p.soc_points - 1);
    for (int i = 0; i < dp->p.soc_points; i++) dp->grid[i] = lo + i * dp->dx;
    dp->grid[dp->p.soc_points - 1] = hi;
    for (int j = 0; j < dp->p.u_points; j++) {
        dp->u[j] = (double)j / (dp->p.u_points - 1);
        dp->fc_bus_w[j] = phev_fc_bus_w(fc, dp->u[j]);
        for (int i = 0; i < dp->p.soc_points; i++)
            dp->fc_rep[(size_t)j * dp->p.soc_points + (size_t)i] = dp->fc_bus_w[j];
    }
    for (int a = 0; a < dp->p.u_points; a++)
        for (int j = 0; j < dp->p.u_points; j++)
            dp->c_fc_change[a * dp->p.u_points + j] =
                env->fc_cost *
                phev_fc_delta_of_uv(fc, phev_fc_transition_uv(fc, dp->u[a], dp->u[j]));
    for (int s = 0; s < dp->n_stages; s++) {
        int k0, k1;
        stage_bounds(dp, s, n_steps, &k0, &k1);
        int restarts = pauses_inside(env->cycle, k0, k1);
        for (int j = 0; j < dp->p.u_points; j++) {
            double len = k1 - k0, u = dp->u[j];
            double uv = phev_fc_time_uv_per_s(fc, u) * len;
            if (u > 0.0) uv += restarts * phev_fc_transition_uv(fc, 0.0, u);
            dp->c_h2[s * dp->p.u_points + j] =
                env->prices->h2_per_kg * phev_fc_h2_kg_s(fc, u, carry->delta_fc) * len;
            dp->c_fc_fixed[s * dp->p.u_points + j] = env->fc_cost * phev_fc_delta_of_uv(fc, uv);
        }
    }
}

/* Terminal cost on the grid: recharge money and the rest of the day's calendar wear, read off
 * one charge from the bottom of the grid (a charge from any SOC is the tail of that one). */
static void terminal_cost(phev_dp *dp) {
    double t0 = now_ms();
    const phev_day_env *env = dp->env;
    const phev_pack_day *pack = dp->job.pack;
    const phev_objective *obj = dp->obj;
    const phev_vehicle *v = env->vehicle;
    phev_charge_trace tr = {PHEV_DAY_S + 1, 0, dp->trace_soc, dp->trace_wall, dp->trace_cal};
    phev_charge_result ch;
    phev_charge(&v->charger, &v->battery, pack, dp->grid[0], PHEV_DAY_S, &ch, &tr);
    double rest = env->rest_s, wear_price = obj->battery_wear ? env->battery_cost : 0.0;
    for (int i = 0; i < dp->p.soc_points; i++) {
        double x = dp->grid[i], wall = 0.0, cal = 0.0, t_charge = 0.0, soc_after = x;
        if (x < v->battery.soc_full && tr.n > 1) {
            int lo = 0, hi = tr.n - 1; /* first trace second at or above x */
            while (lo < hi) {
                int mid = (lo + hi) / 2;
                if (tr.soc[mid] >= x)
                    hi = mid;
                else
                    lo = mid + 1;
            }
            double start = lo;
            if (lo > 0 && tr.soc[lo] > tr.soc[lo - 1])
                start = lo - (tr.soc[lo] - x) / (tr.soc[lo] - tr.soc[lo - 1]);
            double end = fmin((double)(tr.n - 1), start + rest);
            int e = (int)end;
            double ef = end - e;
            int si = (int)start;
            double sf = start - si;
#define AT(a, i, f) ((a)[i] + ((f) > 0.0 ? (f) * ((a)[(i) + 1] - (a)[i]) : 0.0))
            wall = AT(tr.wall_j, e, ef) - AT(tr.wall_j, si, sf);
            cal = AT(tr.wear_cal, e, ef) - AT(tr.wear_cal, si, sf);
            soc_after = AT(tr.soc, e, ef);
#undef AT
            t_charge = end - start;
        }
        double rest_wear = cal + (rest - t_charge) * phev_pack_calendar_rate(pack, soc_after);
        double c_g = env->prices->grid_per_kwh * wall / J_PER_KWH, c_b = wear_price * rest_wear;
        double j = obj->kind == PHEV_OBJECTIVE_LINEAR ? c_g + c_b : c_g * c_g + c_b * c_b;
        for (int p = 0; p < dp->n_prev; p++) dp->cost_to_go[ctg(dp, dp->n_stages, p, i)] = j;
    }
    dp->timing.terminal_ms = now_ms() - t0;
}

/* The objective of taking level j at stage s from a simulated (soc_end, wear, pen), arriving
 * from level `prev`, plus the cost-to-go. */
static double choice_value(const phev_dp *dp, const phev_day_env *env, const phev_objective *obj,
                           int s, int prev, int j, double soc_end, double wear, double pen) {
    if (isnan(soc_end)) return INFINITY;
    double c_fc = dp->c_fc_fixed[s * dp->p.u_points + j];
    if (dp->n_prev > 1) c_fc += dp->c_fc_change[prev * dp->p.u_points + j];
    double c_b = obj->battery_wear ? env->battery_cost * wear : 0.0;
    double g =
        stage_with_fc(obj, stage_base(obj, dp->c_h2[s * dp->p.u_points + j], c_b), c_fc, pen);
    return g + interp_ctg(dp, s + 1, dp->n_prev > 1 ? j : 0, soc_end);
}

/* best[i] = min(best[i], stage objective + cost-to-go) over points lo..hi of one level, in
 * choice_value()'s order of operations. */
static void min_linear(double *best, const double *base, double c_fc, const double *pen,
                       const double *end, int lo, int hi) {
    for (int i = lo; i <= hi; i++) {
        double v = base[i] + c_fc + pen[i] + end[i];
        best[i] = v < best[i] ? v : best[i];
    }
}

static void min_quadratic(double *best, const double *base, double c_fc, const double *pen,
                          const double *end, int lo, int hi) {
    double fc2 = c_fc * c_fc;
    for (int i = lo; i <= hi; i++) {
        double v = base[i] + fc2 + pen[i] + end[i];
        best[i] = v < best[i] ? v : best[i];
    }
}

/* The recursion, choice_value() term by term: what does not depend on the level a stage is
 * entered from (the hydrogen and wear terms, the cost-to-go at the end point) is computed once
 * per (stage, level, point), the fuel-cell money per entering level, the minimum over levels in
 * the same order as choice by choice. Points the day cannot reach were not simulated (end SOC
 * NAN, every choice infinite) and are set at once. */
static void backward(phev_dp *dp, const phev_day_env *env, const phev_objective *obj) {
    int n_steps = env->demand->n_steps, ns = dp->p.soc_points, nu = dp->p.u_points;
    double wear_price = obj->battery_wear ? env->battery_cost : 0.0;
    for (int s = dp->n_stages - 1; s >= 0; s--) {
        int k0, k1, lo = dp->i_lo[s], hi = dp->i_hi[s];
        stage_bounds(dp, s, n_steps, &k0, &k1);
        for (int j = 0; j < nu; j++) {
            double c_h2 = dp->c_h2[s * nu + j];
            double *base = &dp->base[(size_t)j * ns], *end = &dp->ctg_end[(size_t)j * ns];
            for (int i = lo; i <= hi; i++) {
                size_t c = cell(dp, s, j, i);
                double c_b = obj->battery_wear ? wear_price * dp->wear[c] : 0.0;
                base[i] = stage_base(obj, c_h2, c_b);
                end[i] = interp_ctg(dp, s + 1, dp->n_prev > 1 ? j : 0, dp->soc_end[c]);
            }
        }
        int off_at_start = pause_at(env->cycle, k0);
        for (int p = 0; p < dp->n_prev; p++) {
            double *best = &dp->cost_to_go[ctg(dp, s, p, 0)];
            if (off_at_start && p > 0) { /* entered with the stack off whatever the level */
                memcpy(best, &dp->cost_to_go[ctg(dp, s, 0, 0)], (size_t)ns * sizeof *best);
                continue;
            }
            for (int i = 0; i < ns; i++) best[i] = INFINITY;
            for (int j = 0; j < nu; j++) {
                double c_fc = dp->c_fc_fixed[s * nu + j];
                if (dp->n_prev > 1) c_fc += dp->c_fc_change[p * nu + j];
                const double *base = &dp->base[(size_t)j * ns], *end = &dp->ctg_end[(size_t)j * ns];
                const double *pen = &dp->pen[cell(dp, s, j, 0)];
                if (obj->kind == PHEV_OBJECTIVE_LINEAR)
                    min_linear(best, base, c_fc, pen, end, lo, hi);
                else
                    min_quadratic(best, base, c_fc, pen, end, lo, hi);
            }
        }
    }
}

/* The forward pass's simulations of stage s: every level from one SOC, each second's SOC in
 * `trace`. */
static void stage_from(phev_dp *dp, int s, double soc, double *e, double *w, double *pn,
                       double *trace) {
    int k0, k1;
    stage_bounds(dp, s, dp->n_steps, &k0, &k1);
    double from[PHEV_DP_MAX_U_POINTS];
    for (int j = 0; j < dp->p.u_points; j++) from[j] = soc;
    phev_kernel_job job = dp->job;
    job.trace = trace;
    job.trace_stride = dp->stride;
    dp->kernel(&job, k0, k1, dp->fc_bus_w, from, dp->p.u_points, e, w, pn);
}

/* Stage s's part of a path: level j's trace, or NAN (which no simulated second matches) where
 * the level broke a limit and its trace may be incomplete. */
static void path_from_trace(const phev_dp *dp, int s, const double *trace, int j, int feasible,
                            double *path) {
    int k0, k1;
    stage_bounds(dp, s, dp->n_steps, &k0, &k1);
    for (int k = k0; k < k1; k++)
        path[k + 1] = feasible ? trace[(size_t)(k - k0) * (size_t)dp->stride + (size_t)j] : NAN;
}

/* `ahead`: the forward pass's stage simulations along the previous day's choices, which the
 * lifetime's days (the same cycle on a pack a little older) mostly repeat; returns the SOC the
 * path ends at. The forward pass uses a stage's results if it starts that stage from the very
 * SOC they were simulated from. */
static double run_ahead(phev_dp *dp) {
    int nu = dp->p.u_points;
    double soc = dp->ahead_start;
    for (int s = 0; s < dp->n_stages; s++) {
        double *e = &dp->ahead_e[(size_t)s * nu];
        dp->ahead_from[s] = soc;
        stage_from(dp, s, soc, e, &dp->ahead_w[(size_t)s * nu], &dp->ahead_pn[(size_t)s * nu],
                   dp->ahead_trace);
        int feasible = !isnan(e[dp->guess[s]]);
        path_from_trace(dp, s, dp->ahead_trace, dp->guess[s], feasible, dp->ahead_path);
        soc = feasible ? e[dp->guess[s]] : soc;
    }
    return soc;
}

static int same_bits(double a, double b) {
    return memcmp(&a, &b, sizeof a) == 0;
}

/* From the real initial state, re-minimise each stage with the exact model at the real SOC
 * (`ahead`: with the stages a worker simulated ahead where they start from that SOC); returns
 * the SOC the schedule ends the drive at. */
static double forward(phev_dp *dp, const phev_day_env *env, const phev_carry *carry,
                      const phev_objective *obj, int ahead) {
    int n_steps = env->demand->n_steps, prev = 0, nu = dp->p.u_points;
    int repeated = dp->n_stages == dp->guess_stages;
    double soc = carry->soc;
    dp->path[0] = soc;
    for (int s = 0; s < dp->n_stages; s++) {
        int k0, k1;
        stage_bounds(dp, s, n_steps, &k0, &k1);
        if (pause_at(env->cycle, k0)) prev = 0;
        double best = INFINITY, best_soc = soc;
        int best_j = nu - 1; /* nothing feasible: the most fuel-cell support */
        double e_here[PHEV_DP_MAX_U_POINTS], w_here[PHEV_DP_MAX_U_POINTS],
            pn_here[PHEV_DP_MAX_U_POINTS];
        const double *e = e_here, *w = w_here, *pn = pn_here;
        int from_ahead = ahead && same_bits(dp->ahead_from[s], soc);
        if (from_ahead) {
            dp->timing.stages_ahead++;
            e = &dp->ahead_e[(size_t)s * nu];
            w = &dp->ahead_w[(size_t)s * nu];
            pn = &dp->ahead_pn[(size_t)s * nu];
        } else {
            stage_from(dp, s, soc, e_here, w_here, pn_here, dp->stage_trace);
        }
        for (int j = 0; j < nu; j++) {
            double v = choice_value(dp, env, obj, s, prev, j, e[j], w[j], pn[j]);
            if (v < best) {
                best = v;
                best_j = j;
                best_soc = e[j];
            }
        }
        dp->schedule[s] = dp->u[best_j];
        if (!from_ahead) /* ahead: the path along the guess, if that is the choice */
            path_from_trace(dp, s, dp->stage_trace, best_j, !isnan(best_soc), dp->path);
        else if (best_j == dp->guess[s])
            memcpy(&dp->path[k0 + 1], &dp->ahead_path[k0 + 1], (size_t)(k1 - k0) * sizeof(double));
        else /* a level the worker's path did not follow: no trace of it */
            path_from_trace(dp, s, NULL, best_j, 0, dp->path);
        repeated = repeated && best_j == dp->guess[s];
        dp->guess[s] = best_j;
        prev = best_j;
        soc = isnan(best_soc) ? soc : best_soc;
    }
    dp->guess_stages = dp->n_stages;
    dp->repeated = repeated;
    return soc;
}

/* The grid points each stage can start from. The stage map is increasing in SOC and in u, so
 * every state reachable from the evaluated points of stage s lies between the image of the
 * lowest one under u = 0 and of the highest under u = 1 (two of the stage's own simulations);
 * the next stage evaluates the grid points bracketing that interval, so every interpolation
 * reads evaluated points only. A broken limit on either bounding path opens that side to the
 * grid's edge. */
static int grid_index(const phev_dp *dp, double soc, int round_up) {
    double t = (soc - dp->gmin) / dp->dx;
    t = round_up ? ceil(t - GRID_SNAP) : floor(t + GRID_SNAP);
    int last = dp->p.soc_points - 1;
    return t < 0 ? 0 : t > last ? last : (int)t;
}

/* Stage s's range: the points from a to b, widened by dp->widen on each side. */
static void set_range(phev_dp *dp, int s, int a, int b) {
    int last = dp->p.soc_points - 1;
    dp->i_lo[s] = a - dp->widen > 0 ? a - dp->widen : 0;
    dp->i_hi[s] = b + dp->widen < last ? b + dp->widen : last;
}

/* Stage s + 1's range from the end points of stage s's bounding simulations, published to the
 * tasks that wait for it. */
static void next_range(phev_dp *dp, int s) {
    if (s + 1 < dp->n_stages) {
        int last = dp->p.soc_points - 1;
        double lowest = dp->soc_end[cell(dp, s, 0, dp->i_lo[s])];
        double highest = dp->soc_end[cell(dp, s, dp->p.u_points - 1, dp->i_hi[s])];
        int a = isnan(lowest) ? 0 : grid_index(dp, lowest, 0);
        int b = isnan(highest) ? last : grid_index(dp, highest, 1);
        set_range(dp, s + 1, a > b ? b : a, b);
    }
    atomic_store_explicit(&dp->ranges_known, s + 2, memory_order_release);
}

/* The backward solution for a day from `carry` on `pack`: grid and tables, stage simulations
 * on the reachable range (widened by `widen` grid points on each side) with the terminal cost,
 * the recursion. */
static void solve(phev_dp *dp, const phev_day_env *env, const phev_pack_day *pack,
                  const phev_carry *carry, const phev_objective *obj, int widen, int ahead) {
    phev_dp_timing *tm = &dp->timing;
    double t0 = now_ms();
    prepare_day(dp, env, carry);
    dp->env = env;
    dp->obj = obj;
    phev_kernel_tables_refresh(pack, dp->tables);
    phev_dp_kernel_job(&dp->job, env, pack, dp->tables, obj);
    double t1 = now_ms();
    /* the first stage's range; each later one is found by the stage simulations before it */
    dp->widen = widen;
    set_range(dp, 0, grid_index(dp, carry->soc, 0), grid_index(dp, carry->soc, 1));
    for (int s = 0; s < dp->n_stages; s++) atomic_store(&dp->bounds_done[s], 0);
    atomic_store(&dp->next_task, 0);
    atomic_store(&dp->ranges_known, 1);
    double t2 = now_ms();
    dp->work = WORK_SOLVE;
    dp->ahead = ahead;
    dp->ahead_start = carry->soc;
    dp->charge_pack = pack;
    if (dp->n_threads > 1) pthread_barrier_wait(&dp->start);
    run_share(dp, 0);
    if (dp->n_threads > 1) pthread_barrier_wait(&dp->done);
    double t3 = now_ms();
    if (ahead) { /* the charge from where the path ahead ends, beside the recursion */
        dp->work = WORK_CHARGE;
        dp->charge_pending = 1;
        pthread_barrier_wait(&dp->start);
    }
    dp->state_seconds = 0.0;
    for (int s = 0; s < dp->n_stages; s++) {
        int k0, k1;
        stage_bounds(dp, s, dp->n_steps, &k0, &k1);
        dp->state_seconds += (double)(k1 - k0) * dp->p.u_points * (dp->i_hi[s] - dp->i_lo[s] + 1);
    }
    backward(dp, env, obj);
    tm->prepare_ms = t1 - t0;
    tm->reachable_ms = t2 - t1;
    tm->stages_ms = t3 - t2;
    tm->backward_ms = now_ms() - t3;
}

/* Cross-day reuse (reuse_tol > 0): the solution is computed for the day's anchor, a function of
 * its state alone (degradations rounded down to multiples of the tolerance, the start SOC to the
 * nearest grid point), and kept while the anchor does not change. The anchor being a function of
 * the state, a run resumed on any day computes the days it would have computed. */
static int anchor_changed(phev_dp *dp, const phev_day_env *env, const phev_carry *carry,
                          const phev_objective *obj, phev_carry *anchor) {
    double tol = dp->p.reuse_tol;
    anchor->delta_b = floor(carry->delta_b / tol) * tol;
    anchor->delta_fc = floor(carry->delta_fc / tol) * tol;
    int soc_point = grid_index(dp, carry->soc + 0.5 * dp->dx, 0);
    anchor->soc = dp->grid[soc_point];
    int same = dp->have_anchor && anchor->delta_b == dp->anchor.delta_b &&
               anchor->delta_fc == dp->anchor.delta_fc && anchor->soc == dp->anchor.soc &&
               env->demand == dp->anchor_demand && env->prices == dp->anchor_prices &&
               obj->kind == dp->anchor_obj.kind && obj->battery_wear == dp->anchor_obj.battery_wear;
    return !same;
}

/* The day's charge (phev_charge_fn): the worker's, once it has ended, if the drive ended where
 * the worker's charge began; otherwise simulated here. */
static void take_charge(void *ctx, const phev_day_env *env, const phev_pack_day *pack,
                        double soc_end_drive, phev_charge_result *out) {
    phev_dp *dp = ctx;
    if (dp->charge_pending) {
        double t0 = now_ms();
        pthread_barrier_wait(&dp->done);
        dp->timing.charge_wait_ms = now_ms() - t0;
        dp->charge_pending = 0;
    }
    if (same_bits(soc_end_drive, dp->charge_from)) {
        *out = dp->charge;
        return;
    }
    const phev_vehicle *v = env->vehicle;
    phev_charge(&v->charger, &v->battery, pack, soc_end_drive, env->rest_s, out, NULL);
}

int phev_dp_day(phev_dp *dp, const phev_day_env *env, const phev_pack_day *pack,
                const phev_carry *carry, const phev_objective *obj, phev_day_result *out,
                phev_profile *profile, phev_error *err) {
    int n_steps = env->demand->n_steps;
    if (n_steps > dp->max_steps)
        return phev_fail(err, "/cycle", "the cycle has %d s; this solver was sized for %d", n_steps,
                         dp->max_steps);
    phev_dp_timing *tm = &dp->timing;
    memset(tm, 0, sizeof *tm);
    dp->n_steps = n_steps;
    int ahead = 0;
    if (dp->p.reuse_tol > 0.0) {
        prepare_day(dp, env, carry); /* the grid the anchor's SOC is rounded to */
        phev_carry anchor;
        dp->solved = anchor_changed(dp, env, carry, obj, &anchor);
        if (dp->solved) {
            phev_pack_day_build(&env->vehicle->battery, anchor.delta_b, dp->anchor_pack);
            /* two more points each side: today's real states start up to half a cell away */
            solve(dp, env, dp->anchor_pack, &anchor, obj, 2, 0);
            dp->have_anchor = 1;
            dp->anchor = anchor;
            dp->anchor_demand = env->demand;
            dp->anchor_prices = env->prices;
            dp->anchor_obj = *obj;
        } else {
            dp->state_seconds = 0.0;
        }
        /* the forward pass is today's: today's money per level, today's pack */
        prepare_day(dp, env, carry);
        phev_kernel_tables_refresh(pack, dp->tables);
        phev_dp_kernel_job(&dp->job, env, pack, dp->tables, obj);
    } else {
        dp->solved = 1;
        ahead = dp->n_threads > 1 && dp->repeated;
        solve(dp, env, pack, carry, obj, 0, ahead);
    }
    double t4 = now_ms();
    double drive_end = forward(dp, env, carry, obj, ahead);
    double t5 = now_ms();
    phev_strategy s =
        phev_strategy_default(obj->battery_wear ? PHEV_STRATEGY_DDP : PHEV_STRATEGY_DDP_NODEG);
    s.decision_s = dp->p.decision_s;
    s.n_schedule = dp->n_stages;
    s.schedule = dp->schedule;
    if (dp->n_threads > 1) { /* the charge beside the drive, on a worker (begun ahead) */
        if (!ahead) {
            dp->env = env;
            dp->work = WORK_CHARGE;
            dp->charge_pending = 1;
            dp->charge_from = drive_end;
            dp->charge_pack = pack;
            pthread_barrier_wait(&dp->start);
        }
        phev_day_help help = {take_charge, dp, dp->path, NAN};
        phev_day_run_helped(env, pack, carry, &s, obj, out, profile, &help);
    } else {
        phev_day_help help = {NULL, NULL, dp->path, drive_end};
        phev_day_run_helped(env, pack, carry, &s, obj, out, profile, &help);
    }
    tm->forward_ms = t5 - t4;
    tm->drive_ms = now_ms() - t5;
    double estimate = interp_ctg(dp, 0, 0, carry->soc);
    out->dp_gap = out->objective != 0.0 ? (estimate - out->objective) / fabs(out->objective) : 0.0;
    if (!isfinite(out->dp_gap)) out->dp_gap = NAN;
    return 0;
}

int phev_dp_solved(const phev_dp *dp) {
    return dp->solved;
}

double phev_dp_state_seconds(const phev_dp *dp) {
    return dp->state_seconds;
}

const phev_dp_timing *phev_dp_last_timing(const phev_dp *dp) {
    return &dp->timing;
}
