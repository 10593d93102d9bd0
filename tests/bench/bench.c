/* `make bench`: the figures the issues ask for, timed on this machine (medians of repeats).
 * Timing lives here only, never in pass/fail tests. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bank.h"
#include "ddp.h"
#include "lifetime.h"

static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

static int cmp_double(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *v, int n) {
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

typedef struct {
    phev_vehicle vehicle;
    phev_prices prices;
    phev_cycle cycle;
    phev_demand demand;
    phev_day_env env;
    phev_pack_day pack;
    phev_objective obj;
} setup;

static setup *setup_new(const char *vehicle, const char *cycle) {
    setup *s = calloc(1, sizeof *s);
    phev_error err;
    if (phev_vehicle_preset(vehicle, &s->vehicle, &err) ||
        phev_cycle_builtin(cycle, &s->cycle, &err) ||
        phev_demand_build(&s->vehicle.drivetrain, &s->cycle, &s->demand, &err)) {
        fprintf(stderr, "bench: %s\n", err.message);
        exit(1);
    }
    s->prices = phev_prices_default();
    phev_day_env_init(&s->env, &s->vehicle, &s->prices, &s->cycle, &s->demand, &err);
    phev_pack_day_build(&s->vehicle.battery, 0.3, &s->pack);
    s->obj = phev_objective_default();
    return s;
}

static void setup_free(setup *s) {
    phev_demand_free(&s->demand);
    phev_cycle_free(&s->cycle);
    free(s);
}

static void bench_day_simulation(setup *s) {
    phev_strategy st = phev_strategy_default(PHEV_STRATEGY_CDCS);
    phev_carry c = {0.95, 0.3, 0.1};
    double t[41];
    phev_day_result d;
    for (int r = 0; r < 41; r++) {
        double t0 = now_s();
        phev_day_run(&s->env, &s->pack, &c, &st, &s->obj, &d, NULL);
        t[r] = now_s() - t0;
    }
    printf("day simulation (sedan-lfp, commute, cdcs, drive + charge + rest): median %.3f ms\n",
           median(t, 41) * 1e3);
}

static void bench_interval_kernel(setup *s, phev_kernel_kind kind) {
    if (!phev_kernel_available(kind)) return;
    enum { N = 100 };
    double soc0[N], end[N], wear[N], pen[N], p_fc[N];
    phev_kernel_tables *tables = aligned_alloc(64, sizeof *tables);
    phev_kernel_tables_build(&s->pack, tables);
    phev_kernel_job job;
    phev_dp_kernel_job(&job, &s->env, &s->pack, tables, &s->obj);
    phev_kernel_fn step = phev_kernel_get(kind);
    for (int i = 0; i < N; i++) {
        soc0[i] = 0.05 + 0.9 * i / (N - 1.0);
        p_fc[i] = phev_fc_bus_w(&s->vehicle.fuelcell, 0.3);
    }
    double t[41];
    const int k0 = 1000, k1 = 1200; /* a 200 s decision interval inside UDDS out */
    for (int r = 0; r < 41; r++) {
        double t0 = now_s();
        for (int rep = 0; rep < 50; rep++) step(&job, k0, k1, p_fc, soc0, N, end, wear, pen);
        t[r] = (now_s() - t0) / 50;
    }
    double m = median(t, 41);
    printf("one 200 s decision interval over %d SOC points (%s path): median %.1f us = %.2f ns per "
           "state-second\n",
           N, phev_kernel_name(phev_kernel_resolve(kind)), m * 1e6, m * 1e9 / (200 * N));
    free(tables);
}

static void bench_ddp_day(setup *s, int threads) {
    phev_dp_params p = phev_dp_params_default();
    p.decision_s = 200;
    p.soc_points = 101;
    p.u_points = 11;
    p.threads = threads;
    phev_dp *dp;
    phev_error err;
    if (phev_dp_create(&p, s->demand.n_steps, &dp, &err)) {
        fprintf(stderr, "bench: %s\n", err.message);
        exit(1);
    }
    phev_carry c = {0.95, 0.3, 0.1};
    phev_day_result d;
    double t[21], states = 0.0;
    for (int r = 0; r < 21; r++) {
        double t0 = now_s();
        phev_dp_day(dp, &s->env, &s->pack, &c, &s->obj, &d, NULL, &err);
        t[r] = now_s() - t0;
        states = phev_dp_state_seconds(dp);
    }
    double m = median(t, 21);
    printf("ddp day (sedan-lfp, commute, decision_s=200, soc_points=101, u_points=11), %d "
           "thread%s: median %.1f ms, %.3g state-seconds per second\n",
           threads, threads > 1 ? "s" : "", m * 1e3, states / m);
    phev_dp_destroy(dp);
}

static void bench_lifetime(const char *vehicle, const char *cycle, phev_strategy_kind kind,
                           int threads) {
    setup *s = setup_new(vehicle, cycle);
    phev_run_spec spec;
    memset(&spec, 0, sizeof spec);
    spec.vehicle = &s->vehicle;
    spec.prices = &s->prices;
    spec.cycle = &s->cycle;
    spec.strategy = phev_strategy_default(kind);
    spec.objective = phev_objective_default();
    spec.dp = phev_dp_params_default();
    spec.dp.threads = threads;
    phev_run *run;
    phev_error err;
    if (phev_run_create(&spec, &run, &err)) {
        fprintf(stderr, "bench: %s\n", err.message);
        exit(1);
    }
    double t0 = now_s();
    phev_day_result d;
    int rc;
    while ((rc = phev_run_next(run, &d, NULL, &err)) == 0) {
    }
    double wall = now_s() - t0;
    printf("%s lifetime (%s, %s, %d thread%s): %d days in %.2f s wall (%.2f ms per day)\n",
           phev_strategy_name(kind), vehicle, cycle, threads, threads > 1 ? "s" : "", d.day, wall,
           wall * 1e3 / d.day);
    phev_run_destroy(run);
    setup_free(s);
}

static void bench_bank(void) {
    double t[5];
    phev_bank b;
    phev_error err;
    for (int r = 0; r < 5; r++) {
        double t0 = now_s();
        if (phev_bank_preset("hwfet-161", &b, &err)) {
            fprintf(stderr, "bench: %s\n", err.message);
            exit(1);
        }
        t[r] = now_s() - t0;
        if (r < 4) phev_bank_free(&b);
    }
    printf("bank hwfet-161 (1000 cycles of 161 km from HWFET), generated and validated: median "
           "%.3f s, %ld rejected attempts\n",
           median(t, 5), b.rejections);
    phev_bank_free(&b);
}

int main(int argc, char **argv) {
    int quick = argc > 1 && !strcmp(argv[1], "--quick");
    setup *s = setup_new("sedan-lfp", "commute");
    bench_day_simulation(s);
    bench_interval_kernel(s, PHEV_KERNEL_SCALAR);
    bench_interval_kernel(s, PHEV_KERNEL_AVX2);
    bench_interval_kernel(s, PHEV_KERNEL_AVX512);
    bench_ddp_day(s, 1);
    bench_ddp_day(s, 2);
    setup_free(s);
    bench_bank();
    bench_lifetime("sedan-lfp", "commute", PHEV_STRATEGY_SR, 1);
    if (!quick) {
        bench_lifetime("sedan-lfp", "commute", PHEV_STRATEGY_DDP, 1);
        bench_lifetime("sedan-lfp", "commute", PHEV_STRATEGY_DDP, 2);
    }
    return 0;
}
