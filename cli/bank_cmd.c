/* `phevlife bank`: generate a Markov drive-cycle bank to a file, or show one (statistics against
 * its seed, or one cycle as CSV). */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bank.h"
#include "bank_json.h"
#include "commands.h"
#include "options.h"
#include "progress.h"

static const phev_opt generate_opts[] = {
    {"--seed-cycle", "NAME|FILE.csv", "the cycle the chain is learnt from"},
    {"--count", "N", "cycles in the bank (1 to 10000; default 1000)"},
    {"--target-km", "KM", "each cycle's distance (0 to 1000 km; default 161)"},
    {"--seed", "S", "the random seed (0 to 2^53 - 1; default 1)"},
    {"--speed-bin-kmh", "B", "the chain's speed bin (default 2)"},
    {"--accel-bin", "A", "the chain's acceleration bin, m/s2 (default 0.25)"},
    {"--out", "BANK.json", "the bank file to write (required)"},
    {NULL, NULL, NULL},
};
static const phev_opt show_opts[] = {
    {"--show", "BANK.json|NAME", "a bank's statistics against its seed cycle"},
    {"--index", "I", "with --csv: one cycle of the bank"},
    {"--csv", NULL, "that cycle as time_s,speed_kmh"},
    {NULL, NULL, NULL},
};
static const phev_opt_group bank_groups[] = {
    {"generate", generate_opts}, {"show", show_opts}, {"progress", phev_cli_quiet_opt},
    {"help", phev_help_opts},    {NULL, NULL},
};
const phev_cmd_doc phev_doc_bank = {
    "bank",
    "--seed-cycle C --count N --target-km KM --seed S [--speed-bin-kmh B] [--accel-bin A]\n"
    "                     --out BANK.json\n"
    "       phevlife bank --show BANK.json|NAME [--index I --csv]",
    "Generates a Markov drive-cycle bank (model.md 12) into a file, or shows one.\n", NULL,
    bank_groups};

typedef struct {
    const char *seed_cycle, *out, *show;
    int count, index, csv, quiet;
    double target_km, speed_bin, accel_bin;
    unsigned long long seed;
    int have_count, have_target, have_seed, have_index;
} bank_args;

static int number(const char *v, double *out) {
    char *end;
    errno = 0;
    *out = strtod(v, &end);
    return end == v || *end || errno || !isfinite(*out) ? -1 : 0;
}

static int set_number(bank_args *a, const char *opt, double x, phev_error *err) {
    if (!strcmp(opt, "--count")) {
        if (x != floor(x) || x < 1 || x > PHEV_BANK_MAX_COUNT)
            return phev_fail(err, "/count", "must be a whole number 1 to %d", PHEV_BANK_MAX_COUNT);
        a->count = (int)x;
        a->have_count = 1;
    } else if (!strcmp(opt, "--target-km")) {
        a->target_km = x;
        a->have_target = 1;
    } else if (!strcmp(opt, "--seed")) {
        if (x != floor(x) || x < 0 || x > (double)PHEV_BANK_SEED_MAX)
            return phev_fail(err, "/seed", "must be a whole number 0 to 2^53 - 1");
        a->seed = (unsigned long long)x;
        a->have_seed = 1;
    } else if (!strcmp(opt, "--speed-bin-kmh")) {
        a->speed_bin = x;
    } else if (!strcmp(opt, "--accel-bin")) {
        a->accel_bin = x;
    } else {
        if (x != floor(x) || x < 0 || x > PHEV_BANK_MAX_COUNT)
            return phev_fail(err, "/index", "must be a cycle index");
        a->index = (int)x;
        a->have_index = 1;
    }
    return 0;
}

static int parse_args(int argc, char **argv, bank_args *a, phev_error *err) {
    memset(a, 0, sizeof *a);
    phev_args args;
    phev_args_init(&args, &phev_doc_bank, argc, argv);
    const phev_opt *o;
    const char *v;
    int rc;
    while ((rc = phev_args_next(&args, &o, &v, err)) == 1) {
        const char *opt = o->name;
        double x;
        if (!strcmp(opt, "--csv"))
            a->csv = 1;
        else if (!strcmp(opt, "--quiet"))
            a->quiet = 1;
        else if (!strcmp(opt, "--seed-cycle"))
            a->seed_cycle = v;
        else if (!strcmp(opt, "--out"))
            a->out = v;
        else if (!strcmp(opt, "--show"))
            a->show = v;
        else if (number(v, &x))
            return phev_fail(err, opt, "'%s' is not a number", v);
        else if (set_number(a, opt, x, err))
            return -1;
    }
    return rc;
}

static void print_stats_row(const char *label, const phev_cycle_stats *s) {
    printf("%-10s %9.2f %9.2f %9.3f %8.3f %9.3f %8.3f %9.2f %8.0f\n", label, s->mean_speed_kmh,
           s->max_speed_kmh, s->rms_accel_ms2, s->idle_fraction, s->pke_ms2, s->freq_distance,
           s->distance_km, s->duration_s);
}

static void print_bank(const phev_bank *b) {
    printf("bank %s: %d cycles of %.1f km from seed cycle '%s', seed %llu, bins %.2f km/h x "
           "%.3f m/s2, %ld rejected attempts\n",
           b->name, b->params.count, b->params.target_km, b->params.seed_cycle.name,
           (unsigned long long)b->params.seed, b->params.speed_bin_kmh, b->params.accel_bin_ms2,
           b->rejections);
    printf("%-10s %9s %9s %9s %8s %9s %8s %9s %8s\n", "", "mean km/h", "max km/h", "rms a", "idle",
           "PKE m/s2", "freq TV", "km", "s");
    print_stats_row("seed", &b->seed_stats);
    print_stats_row("bank mean", &b->mean_stats);
}

static int load_bank(const char *arg, phev_bank *b, phev_error *err) {
    if (strchr(arg, '/') || strstr(arg, ".json")) return phev_bank_load_json(arg, b, err);
    return phev_bank_preset(arg, b, err);
}

static int show(const bank_args *a, phev_error *err) {
    phev_bank b;
    if (load_bank(a->show, &b, err)) return 2;
    int rc = 0;
    if (a->csv || a->have_index) {
        if (!a->have_index)
            rc = phev_fail(err, "/index", "--csv needs --index I");
        else if (a->index >= b.params.count)
            rc = phev_fail(err, "/index", "the bank has cycles 0 to %d", b.params.count - 1);
        phev_cycle c;
        if (!rc && !(rc = phev_bank_cycle(&b, a->index, &c, err))) {
            rc = phev_cycle_write_csv(&c, stdout, err);
            phev_cycle_free(&c);
        }
    } else {
        print_bank(&b);
    }
    phev_bank_free(&b);
    return rc ? 2 : 0;
}

static int generate(const bank_args *a, phev_error *err) {
    if (!a->seed_cycle)
        return phev_fail(err, "/seed_cycle", "--seed-cycle NAME|FILE.csv is required"), 2;
    if (!a->out) return phev_fail(err, "--out", "--out BANK.json is required"), 2;
    phev_bank_params p;
    phev_bank_params_default(&p);
    if (a->have_count) p.count = a->count;
    if (a->have_target) p.target_km = a->target_km;
    if (a->have_seed) p.seed = a->seed;
    if (a->speed_bin > 0) p.speed_bin_kmh = a->speed_bin;
    if (a->accel_bin > 0) p.accel_bin_ms2 = a->accel_bin;
    phev_cycle seed;
    int rc;
    if (strchr(a->seed_cycle, '/') || strstr(a->seed_cycle, ".csv")) {
        char *text = phev_read_file(a->seed_cycle, 64L << 20, "/seed_cycle", err);
        if (!text) return 2;
        rc = phev_cycle_from_csv(text, a->seed_cycle, &seed, err);
        free(text);
    } else {
        rc = phev_cycle_builtin(a->seed_cycle, &seed, err);
    }
    if (rc) return 2;
    p.seed_cycle = seed;
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    phev_bank b;
    /* the engine asks before every attempt at a cycle: attempts, of at least `count` */
    phev_progress progress;
    phev_progress_begin(&progress, a->quiet, "bank", "attempts", p.count);
    rc = phev_bank_generate_until(&p, &progress.tick, &b, err);
    phev_progress_end(&progress);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    phev_cycle_free(&seed);
    if (rc) return 2;
    rc = phev_bank_save_json(&b, a->out, err);
    if (!rc) {
        print_bank(&b);
        printf("generated and validated in %.3f s; written to %s\n",
               (t1.tv_sec - t0.tv_sec) + (t1.tv_nsec - t0.tv_nsec) * 1e-9, a->out);
    }
    phev_bank_free(&b);
    return rc ? 1 : 0;
}

int phev_cmd_bank(int argc, char **argv) {
    bank_args a;
    phev_error err = {{0}, {0}};
    int rc = parse_args(argc, argv, &a, &err) ? 2 : a.show ? show(&a, &err) : generate(&a, &err);
    if (rc) phev_cli_bad_input(err.field, err.message);
    return rc;
}
