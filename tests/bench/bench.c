/* `make bench`: the figures the issues ask for, timed on this machine (medians of repeats).
 * Timing lives here only, never in pass/fail tests. `build/bench --quick` skips the lifetimes,
 * the grid-cost table and the sweep. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>

#include "../unit/day_setup.h"
#include "bank.h"
#include "day_json.h"
#include "lifetime.h"

#if defined(__GNUC__) && defined(__x86_64__)
#include <immintrin.h>
#define BENCH_X86 1
#endif

static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* This thread's CPU time: the micro-measurements below count only the time the thread ran, so
 * that another job sharing the core does not inflate them (caches still suffer). */
static double thread_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* CPU time of this process (all its threads), or of its finished children. */
static double cpu_s(int children) {
    struct rusage u;
    getrusage(children ? RUSAGE_CHILDREN : RUSAGE_SELF, &u);
    return u.ru_utime.tv_sec + u.ru_stime.tv_sec + (u.ru_utime.tv_usec + u.ru_stime.tv_usec) * 1e-6;
}

/* The machine's load average (others' jobs make every wall time longer). */
static void print_load(const char *when) {
    double l[3] = {0, 0, 0};
    FILE *f = fopen("/proc/loadavg", "r");
    if (f) {
        if (fscanf(f, "%lf %lf %lf", &l[0], &l[1], &l[2]) != 3) l[0] = NAN;
        fclose(f);
    }
    printf("load average %s: %.2f %.2f %.2f\n", when, l[0], l[1], l[2]);
}

static int cmp_double(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *v, int n) {
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

static void die(const phev_error *err) {
    fprintf(stderr, "bench: %s: %s\n", err->field, err->message);
    exit(1);
}

typedef fixture setup;

static setup *setup_new(const char *vehicle, const char *cycle) {
    setup *s = calloc(1, sizeof *s);
    phev_error err;
    if (fixture_open(s, vehicle, cycle, 0, 0.3, &err)) die(&err);
    return s;
}

static void setup_free(setup *s) {
    fixture_release(s);
    free(s);
}

/* --- the machine -------------------------------------------------------------------------- */

static void cpu_model(char *out, size_t n) {
    snprintf(out, n, "unknown");
    FILE *f = fopen("/proc/cpuinfo", "r");
    if (!f) return;
    char line[512];
    while (fgets(line, sizeof line, f))
        if (!strncmp(line, "model name", 10)) {
            char *c = strchr(line, ':');
            if (c) snprintf(out, n, "%s", c + 2);
            out[strcspn(out, "\n")] = '\0';
            break;
        }
    fclose(f);
}

#ifdef BENCH_X86
/* Core clock while running, from a chain of dependent one-cycle integer additions. */
__attribute__((noinline)) static double clock_ghz(void) {
    const long n = 100000000;
    long x = 0;
    double t0 = thread_s();
    for (long i = 0; i < n; i++)
        __asm__ volatile("add $1, %0\n\tadd $1, %0\n\tadd $1, %0\n\tadd $1, %0" : "+r"(x));
    return 4.0 * n / (thread_s() - t0) / 1e9;
}

/* Throughput of what every state-second must do on the divider: one square root and one
 * division (i = 2p / (em + sqrt(disc))), 16 independent chains, in ns per lane. */
#define DIVSQRT_PROBE(name, attr, T, set1, add, sqrt_, div_, lanes)                                \
    attr __attribute__((noinline)) static double name(void) {                                      \
        const long n = 4000000;                                                                    \
        T a[16], two = set1(2.0000001);                                                            \
        for (int k = 0; k < 16; k++) a[k] = set1(1.1 + 0.01 * k);                                  \
        double t0 = thread_s();                                                                    \
        for (long i = 0; i < n; i++)                                                               \
            for (int k = 0; k < 16; k++) a[k] = div_(two, add(two, sqrt_(a[k])));                  \
        double t = thread_s() - t0;                                                                \
        volatile double sink = 0.0;                                                                \
        for (int k = 0; k < 16; k++) sink += *(double *)&a[k];                                     \
        return t * 1e9 / (n * 16.0 * (lanes));                                                     \
    }
static double set1_1(double x) {
    return x;
}
static double add_1(double a, double b) {
    return a + b;
}
static double div_1(double a, double b) {
    return a / b;
}
DIVSQRT_PROBE(probe_scalar, , double, set1_1, add_1, sqrt, div_1, 1)
DIVSQRT_PROBE(probe_avx2, __attribute__((target("avx2"))), __m256d, _mm256_set1_pd, _mm256_add_pd,
              _mm256_sqrt_pd, _mm256_div_pd, 4)
DIVSQRT_PROBE(probe_avx512, __attribute__((target("avx512f"))), __m512d, _mm512_set1_pd,
              _mm512_add_pd, _mm512_sqrt_pd, _mm512_div_pd, 8)

static double divsqrt_ns(phev_kernel_kind kind) {
    switch (phev_kernel_resolve(kind)) {
    case PHEV_KERNEL_AVX512:
        return probe_avx512();
    case PHEV_KERNEL_AVX2:
        return probe_avx2();
    default:
        return probe_scalar();
    }
}
#else
static double clock_ghz(void) {
    return NAN;
}
static double divsqrt_ns(phev_kernel_kind kind) {
    (void)kind;
    return NAN;
}
#endif

/* --- the engine --------------------------------------------------------------------------- */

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

/* ns per state-second of one 200 s decision interval over 100 SOC points on a path. */
static double interval_kernel_ns(setup *s, phev_kernel_kind kind) {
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
    int reps = kind == PHEV_KERNEL_SCALAR ? 10 : 50;
    for (int r = 0; r < 41; r++) {
        double t0 = thread_s();
        for (int rep = 0; rep < reps; rep++) step(&job, k0, k1, p_fc, soc0, N, end, wear, pen);
        t[r] = (thread_s() - t0) / reps;
    }
    free(tables);
    return median(t, 41) * 1e9 / (200.0 * N);
}

static void bench_kernels(setup *s) {
    static const phev_kernel_kind kinds[] = {PHEV_KERNEL_SCALAR, PHEV_KERNEL_AVX2,
                                             PHEV_KERNEL_AVX512};
    for (int k = 0; k < 3; k++) {
        if (!phev_kernel_available(kinds[k])) {
            printf("one 200 s decision interval over 100 SOC points (%s path): not supported "
                   "here\n",
                   phev_kernel_name(kinds[k]));
            continue;
        }
        printf("one 200 s decision interval over 100 SOC points (%s path): median %.2f ns per "
               "state-second (thread CPU time)\n",
               phev_kernel_name(kinds[k]), interval_kernel_ns(s, kinds[k]));
    }
}

static void machine(setup *s) {
    char model[256];
    cpu_model(model, sizeof model);
    phev_kernel_kind best = phev_kernel_resolve(PHEV_KERNEL_AUTO);
    int lanes = phev_kernel_width(best);
    double ghz = clock_ghz(), limit = divsqrt_ns(best), ns = interval_kernel_ns(s, best);
    printf("machine: %s; kernel path %s, %d doubles = %d-bit vectors; clock %.2f GHz while "
           "running (dependent additions over the thread's CPU time)\n",
           model, phev_kernel_name(best), lanes, 64 * lanes, ghz);
    printf("limit: one sqrt + one division per state-second (plus one division per vector "
           "outside the soft SOC window); their throughput on the %s path %.3f ns per lane = "
           "%.2f cycles; the kernel's %.2f ns per state-second is %.1f x that\n",
           phev_kernel_name(best), limit, limit * ghz, ns, ns / limit);
}

typedef struct {
    double median_ms, cpu_ms, state_seconds; /* wall and process CPU time, medians */
    phev_dp_timing phases;                   /* medians */
} day_timing;

#define DP_REPEATS 21

static day_timing time_ddp_day(setup *s, phev_dp_params p, int repeats) {
    phev_dp *dp;
    phev_error err;
    if (phev_dp_create(&p, s->demand.n_steps, &dp, &err)) die(&err);
    phev_carry c = {0.95, 0.3, 0.1};
    phev_day_result d;
    double t[DP_REPEATS], cpu[DP_REPEATS], ph[7][DP_REPEATS];
    day_timing out = {0};
    for (int r = 0; r < repeats; r++) {
        double t0 = now_s(), c0 = cpu_s(0);
        if (phev_dp_day(dp, &s->env, &s->pack, &c, &s->obj, &d, NULL, &err)) die(&err);
        t[r] = (now_s() - t0) * 1e3;
        cpu[r] = (cpu_s(0) - c0) * 1e3;
        const phev_dp_timing *tm = phev_dp_last_timing(dp);
        double v[7] = {tm->prepare_ms,  tm->reachable_ms, tm->stages_ms, tm->terminal_ms,
                       tm->backward_ms, tm->forward_ms,   tm->drive_ms};
        for (int k = 0; k < 7; k++) ph[k][r] = v[k];
    }
    out.median_ms = median(t, repeats);
    out.cpu_ms = median(cpu, repeats);
    out.state_seconds = phev_dp_state_seconds(dp);
    double *m[7] = {&out.phases.prepare_ms,  &out.phases.reachable_ms, &out.phases.stages_ms,
                    &out.phases.terminal_ms, &out.phases.backward_ms,  &out.phases.forward_ms,
                    &out.phases.drive_ms};
    for (int k = 0; k < 7; k++) *m[k] = median(ph[k], repeats);
    phev_dp_destroy(dp);
    return out;
}

static void print_phases(const phev_dp_timing *p) {
    printf("    phases (medians, ms): tables %.3f, reachable range %.3f, stage simulations %.3f "
           "(terminal charge %.3f of it, on the last worker), backward %.3f, forward %.3f, the "
           "day's own simulation %.3f\n",
           p->prepare_ms, p->reachable_ms, p->stages_ms, p->terminal_ms, p->backward_ms,
           p->forward_ms, p->drive_ms);
}

static void bench_ddp_day(setup *s, int threads) {
    phev_dp_params p = phev_dp_params_default();
    p.threads = threads;
    day_timing t = time_ddp_day(s, p, DP_REPEATS);
    printf("ddp day (sedan-lfp, commute, decision_s=200, soc_points=101, u_points=11), %d "
           "thread%s: median %.2f ms wall (%.2f ms CPU), %.3g state-seconds per second\n",
           threads, threads > 1 ? "s" : "", t.median_ms, t.cpu_ms,
           t.state_seconds / t.median_ms * 1e3);
    print_phases(&t.phases);
}

/* ms per day against one grid dimension, one thread; the exponent of a power law fitted in
 * log-log by least squares. */
static void growth_row(setup *s, const char *name, const int *values, int n, int which) {
    double lx[8], ly[8];
    printf("| %s |", name);
    for (int i = 0; i < n; i++) {
        phev_dp_params p = phev_dp_params_default();
        if (which == 0) p.soc_points = values[i];
        if (which == 1) p.u_points = values[i];
        if (which == 2) p.decision_s = values[i];
        day_timing t = time_ddp_day(s, p, 7);
        printf(" %d: %.2f |", values[i], t.cpu_ms);
        lx[i] = log(values[i]);
        ly[i] = log(t.cpu_ms);
    }
    double mx = 0, my = 0, sxy = 0, sxx = 0;
    for (int i = 0; i < n; i++) mx += lx[i] / n, my += ly[i] / n;
    for (int i = 0; i < n; i++)
        sxy += (lx[i] - mx) * (ly[i] - my), sxx += (lx[i] - mx) * (lx[i] - mx);
    printf(" exponent %.2f |\n", sxy / sxx);
}

static void bench_growth(setup *s) {
    static const int soc[] = {51, 101, 201, 401}, u[] = {6, 11, 21, 41},
                     dec[] = {400, 200, 100, 50};
    printf("cost of each grid dimension (ms per ddp day, CPU time, sedan-lfp commute, 1 thread, "
           "the other two at 200 s / 101 / 11; medians of 7):\n");
    growth_row(s, "soc_points", soc, 4, 0);
    growth_row(s, "u_points", u, 4, 1);
    growth_row(s, "decision_s", dec, 4, 2);
}

typedef struct {
    int days, solved;
    double wall_s, cost_total;
} lifetime_figures;

static lifetime_figures bench_lifetime(const char *vehicle, const char *cycle,
                                       phev_strategy_kind kind, int threads, double reuse_tol) {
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
    spec.dp.reuse_tol = reuse_tol;
    phev_run *run;
    phev_error err;
    if (phev_run_create(&spec, &run, &err)) die(&err);
    double *day_ms = calloc(PHEV_MAX_DAYS, sizeof *day_ms);
    double *out_ms = calloc(PHEV_MAX_DAYS, sizeof *out_ms);
    double t0 = now_s(), c0 = cpu_s(0), inside = 0.0, cost = 0.0;
    phev_day_result d;
    int rc, n = 0, solved = 0;
    do {
        /* a day as the CLI computes and prints it */
        double a = now_s();
        rc = phev_run_next(run, &d, NULL, &err);
        if (rc < 0) die(&err);
        char *line = json_dumps(phev_day_to_json(&d, NULL), PHEV_JSON_FLAGS);
        free(line);
        day_ms[n] = (now_s() - a) * 1e3;
        cost += d.cost_total;
        const phev_dp *dp = phev_run_solver(run);
        if (dp) {
            solved += phev_dp_solved(dp);
            const phev_dp_timing *tm = phev_dp_last_timing(dp);
            out_ms[n] = day_ms[n] - tm->stages_ms - tm->backward_ms;
            inside += tm->stages_ms + tm->backward_ms;
        }
        n++;
    } while (rc == 0);
    double wall = now_s() - t0, cpu = cpu_s(0) - c0;
    char reuse[64] = "";
    if (reuse_tol > 0.0)
        snprintf(reuse, sizeof reuse, ", reuse_tol=%g: %d days solved", reuse_tol, solved);
    printf("%s lifetime (%s, %s, %d thread%s%s): %d days in %.2f s wall (%.2f ms per day), "
           "%.2f s CPU\n",
           phev_strategy_name(kind), vehicle, cycle, threads, threads > 1 ? "s" : "", reuse, d.day,
           wall, wall * 1e3 / d.day, cpu);
    if (phev_run_solver(run) && reuse_tol == 0.0) {
        double total = wall * 1e3, m_day = median(day_ms, n), m_out = median(out_ms, n);
        printf("    a lifetime day outside the optimisation (everything but the stage "
               "simulations and the backward recursion: tables, reachable range, forward pass, "
               "the day's simulation and charge, JSON line): median %.3f ms of %.3f ms = %.1f "
               "%%; over the run %.1f %%\n",
               m_out, m_day, 100.0 * m_out / m_day, 100.0 * (total - inside) / total);
    }
    free(day_ms);
    free(out_ms);
    phev_run_destroy(run);
    setup_free(s);
    lifetime_figures f = {d.day, solved, wall, cost};
    return f;
}

/* Cross-day reuse against the exact lifetime: its time, and what it changes. */
static void bench_reuse(const lifetime_figures *exact, double reuse_tol) {
    lifetime_figures r = bench_lifetime("sedan-lfp", "commute", PHEV_STRATEGY_DDP, 1, reuse_tol);
    printf("    against the exact lifetime: %.2f x faster, life %+d days, total cost %+.4f "
           "(%+.2e relative)\n",
           exact->wall_s / r.wall_s, r.days - exact->days, r.cost_total - exact->cost_total,
           (r.cost_total - exact->cost_total) / exact->cost_total);
}

static void bench_bank(void) {
    double t[5];
    phev_bank b;
    phev_error err;
    for (int r = 0; r < 5; r++) {
        double t0 = now_s();
        if (phev_bank_preset("hwfet-161", &b, &err)) die(&err);
        t[r] = now_s() - t0;
        if (r < 4) phev_bank_free(&b);
    }
    printf("bank hwfet-161 (1000 cycles of 161 km from HWFET), generated and validated: median "
           "%.3f s, %ld rejected attempts\n",
           median(t, 5), b.rejections);
    phev_bank_free(&b);
}

/* The README's paper-1 sweep through the CLI, as a user runs it. */
static void bench_sweep(const char *bin, const char *parallel) {
    char out[] = "/tmp/phevlife-bench-sweep-XXXXXX", cmd[1024];
    int fd = mkstemp(out);
    if (fd < 0) return;
    snprintf(cmd, sizeof cmd,
             "%s sweep --vehicle lsv-leadacid --cycle udds-lsv --strategies ddp --h2 1:20:1 "
             "--battery 150:1100:50 --grid 0.10,0.12 %s --bounds 10:5000 --out %s > /dev/null",
             bin, parallel, out);
    double t0 = now_s(), c0 = cpu_s(1);
    int rc = system(cmd);
    double wall = now_s() - t0, cpu = cpu_s(1) - c0;
    remove(out);
    printf("sweep lsv-leadacid udds-lsv, 20 x 20 x 2 day cells and the ratio bounds (%s): %.1f s "
           "wall, %.1f s CPU%s\n",
           parallel, wall, cpu, rc ? " (FAILED)" : "");
}

int main(int argc, char **argv) {
    int quick = argc > 1 && !strcmp(argv[1], "--quick");
    print_load("at the start");
    setup *s = setup_new("sedan-lfp", "commute");
    machine(s);
    bench_day_simulation(s);
    bench_kernels(s);
    bench_ddp_day(s, 1);
    bench_ddp_day(s, 2);
    if (!quick) bench_growth(s);
    setup_free(s);
    bench_bank();
    bench_lifetime("sedan-lfp", "commute", PHEV_STRATEGY_SR, 1, 0.0);
    if (!quick) {
        lifetime_figures exact = bench_lifetime("sedan-lfp", "commute", PHEV_STRATEGY_DDP, 1, 0.0);
        bench_lifetime("sedan-lfp", "commute", PHEV_STRATEGY_DDP, 2, 0.0);
        bench_reuse(&exact, 0.005);
        bench_reuse(&exact, 0.01);
        bench_sweep("build/phevlife", "--threads 2");
        bench_sweep("build/phevlife", "--jobs 2 --threads 1");
    }
    print_load("at the end");
    return 0;
}
