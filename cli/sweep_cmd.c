/* `phevlife sweep` and `phevlife replace-study`: the thesis's price maps, ratio band and
 * preemptive-replacement question from the command line. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "day_json.h"
#include "options.h"
#include "parallel.h"
#include "progress.h"
#include "slurm_cli.h"
#include "study.h"
#include "sweep.h"
#include "sweep_json.h"

static const struct {
    const char *option;
    phev_axis_kind kind;
} axis_options[] = {
    {"--h2", PHEV_AXIS_H2},
    {"--battery", PHEV_AXIS_BATTERY},
    {"--grid", PHEV_AXIS_GRID},
    {"--fc", PHEV_AXIS_FC},
    {"--cells-parallel", PHEV_AXIS_CELLS_PARALLEL},
    {"--fc-power-kw", PHEV_AXIS_FC_POWER_KW},
    {"--bank-seed", PHEV_AXIS_BANK_SEED},
};
#define N_AXIS_OPTIONS ((int)(sizeof axis_options / sizeof axis_options[0]))

static const phev_opt sweep_axis_opts[] = {
    {"--h2", "LIST|A:B:STEP", "H2 prices, per kg (a list a,b,c or a range, stop included)"},
    {"--battery", "LIST|A:B:STEP", "battery pack prices, per kWh"},
    {"--grid", "LIST|A:B:STEP", "grid prices, per kWh"},
    {"--fc", "LIST|A:B:STEP", "fuel-cell prices, per kW"},
    {"--cells-parallel", "LIST|A:B:STEP", "battery strings in parallel"},
    {"--fc-power-kw", "LIST|A:B:STEP", "fuel-cell rated power"},
    {"--bank-seed", "LIST|A:B:STEP", "seeds of --bank's generator: each cell drives its own bank"},
    {NULL, NULL, NULL},
};
static const phev_opt sweep_own_opts[] = {
    {"--horizon", "day|lifetime", "one optimised day per cell (default) or a lifetime"},
    {"--bounds", "LO:HI", "the pack:H2 price-ratio bounds at each grid price, searched in LO:HI"},
    {"--jobs", "N", "cells side by side (1 to 64; the output is the same for any N)"},
    {"--out", "F.json", "write the sweep as JSON (else it goes to standard output)"},
    {"--csv", NULL, "print the cells as CSV"},
    {NULL, NULL, NULL},
};
static const phev_opt_group sweep_groups[] = {
    {"strategies", phev_cli_strategies_opt},
    {"axes", sweep_axis_opts},
    {"sweep", sweep_own_opts},
    {"run options", phev_cli_run_opts},
    {"Slurm", phev_slurm_opts},
    {"progress", phev_cli_quiet_opt},
    {"help", phev_help_opts},
    {NULL, NULL},
};
const phev_cmd_doc phev_doc_sweep = {
    "sweep", "--vehicle V --cycle C|--bank B [--strategies ddp,cdcs] AXES [options]",
    "One optimised day (or a lifetime) per cell of price and size axes. Without --out and\n"
    "--csv the sweep's JSON (axes, cells, bounds) goes to standard output; with --out F.json\n"
    "it goes to F.json and a line per bound and a count are printed.\n",
    NULL, sweep_groups};

static const phev_opt replace_own_opts[] = {
    {"--thresholds", "LIST|A:B:STEP", "delta_b thresholds in (0, 1] (default 0.5:1:0.05)"},
    {"--horizon-days", "N", "the common horizon (default 0: twice the life without replacement)"},
    {"--jobs", "N", "thresholds side by side (1 to 64)"},
    {"--out", "F.json", "also write {\"horizon_days\", \"rows\"} as JSON"},
    {"--csv", NULL, "the rows as CSV instead of the table"},
    {NULL, NULL, NULL},
};
static const phev_opt_group replace_groups[] = {
    {"strategy", phev_cli_strategy_opt},
    {"study", replace_own_opts},
    {"run options", phev_cli_run_opts},
    {"Slurm", phev_slurm_opts},
    {"progress", phev_cli_quiet_opt},
    {"help", phev_help_opts},
    {NULL, NULL},
};
const phev_cmd_doc phev_doc_replace_study = {
    "replace-study", "--vehicle V --cycle C|--bank B --strategy S [options]",
    "The lifetime with the pack replaced at each delta_b threshold over a common horizon, its\n"
    "totals with and without the forfeited remaining pack life.\n",
    NULL, replace_groups};

typedef struct {
    double *values[PHEV_SWEEP_MAX_AXES];
    phev_sweep_spec spec;
    const char *out;
    int csv;
    int bounds;
    int jobs;
    double ratio_lo, ratio_hi;
    phev_slurm_args slurm;
} sweep_args;

/* --jobs N: threads computing cells (or thresholds) side by side. */
static int parse_jobs(const char *val, int *jobs, phev_error *err) {
    char *end;
    long v = val ? strtol(val, &end, 10) : 0;
    if (!val || *end || end == val || v < 1 || v > PHEV_CLI_MAX_JOBS)
        return phev_fail(err, "--jobs", "must be 1 to %d", PHEV_CLI_MAX_JOBS);
    *jobs = (int)v;
    return 0;
}

static int strict_number(const char *s, double *v) {
    char *end;
    errno = 0;
    *v = strtod(s, &end);
    return end == s || *end || errno || !isfinite(*v) ? -1 : 0;
}

/* "start:stop:step" (stop included) or "a,b,c". */
static int parse_values(const char *text, const char *field, double **out, int *n,
                        phev_error *err) {
    *out = NULL;
    *n = 0;
    double a, b, step;
    char buf[4096];
    if (strlen(text) >= sizeof buf) return phev_fail(err, field, "list too long");
    strcpy(buf, text);
    char *c1 = strchr(buf, ':');
    if (c1) {
        char *c2 = strchr(c1 + 1, ':');
        if (!c2) return phev_fail(err, field, "a range is start:stop:step");
        *c1 = *c2 = '\0';
        if (strict_number(buf, &a) || strict_number(c1 + 1, &b) || strict_number(c2 + 1, &step) ||
            step <= 0.0 || b < a)
            return phev_fail(err, field, "a range needs numbers start <= stop and step > 0");
        double count = floor((b - a) / step + 1e-9) + 1;
        if (count > PHEV_SWEEP_MAX_POINTS)
            return phev_fail(err, field, "%.0f values exceed %d", count, PHEV_SWEEP_MAX_POINTS);
        *out = malloc((size_t)count * sizeof(double));
        for (int i = 0; i < (int)count; i++) (*out)[i] = a + i * step;
        if (fabs((*out)[(int)count - 1] - b) < 1e-9 * step)
            (*out)[(int)count - 1] = b; /* exact stop */
        *n = (int)count;
        return 0;
    }
    *out = malloc(PHEV_SWEEP_MAX_POINTS * sizeof(double));
    for (char *save = NULL, *tok = strtok_r(buf, ",", &save); tok;
         tok = strtok_r(NULL, ",", &save)) {
        if (*n == PHEV_SWEEP_MAX_POINTS || strict_number(tok, &(*out)[*n])) {
            free(*out);
            *out = NULL;
            return phev_fail(err, field, "'%s' is not a number (or too many values)", tok);
        }
        (*n)++;
    }
    if (*n == 0) return phev_fail(err, field, "no values");
    return 0;
}

static void free_args(sweep_args *a) {
    for (int i = 0; i < PHEV_SWEEP_MAX_AXES; i++) free(a->values[i]);
}

static int add_axis(sweep_args *a, int axis, const char *val, phev_error *err) {
    int n_ax = a->spec.n_axes;
    if (n_ax == PHEV_SWEEP_MAX_AXES)
        return phev_fail(err, axis_options[axis].option, "too many axes");
    char field[64];
    snprintf(field, sizeof field, "/axes/%s", phev_axis_name(axis_options[axis].kind));
    phev_axis *ax = &a->spec.axes[n_ax];
    if (parse_values(val, field, &a->values[n_ax], &ax->n, err)) return -1;
    ax->kind = axis_options[axis].kind;
    ax->values = a->values[n_ax];
    a->spec.n_axes++;
    return 0;
}

/* One of the sweep's own options: 0 taken, 1 not one of them, -1 on a bad value. */
static int sweep_option(sweep_args *a, const char *opt, const char *val, phev_error *err) {
    for (int k = 0; k < N_AXIS_OPTIONS; k++)
        if (!strcmp(opt, axis_options[k].option)) return add_axis(a, k, val, err);
    if (!strcmp(opt, "--csv")) {
        a->csv = 1;
    } else if (!strcmp(opt, "--jobs")) {
        return parse_jobs(val, &a->jobs, err);
    } else if (!strcmp(opt, "--out")) {
        a->out = val;
    } else if (!strcmp(opt, "--horizon")) {
        if (!strcmp(val, "day"))
            a->spec.horizon = PHEV_HORIZON_DAY;
        else if (!strcmp(val, "lifetime"))
            a->spec.horizon = PHEV_HORIZON_LIFETIME;
        else
            return phev_fail(err, "/horizon", "must be day or lifetime");
    } else if (!strcmp(opt, "--bounds")) {
        a->bounds = 1;
        if (sscanf(val, "%lf:%lf", &a->ratio_lo, &a->ratio_hi) != 2 || !(a->ratio_lo > 0) ||
            !(a->ratio_hi > a->ratio_lo))
            return phev_fail(err, "/bounds", "--bounds LO:HI with 0 < LO < HI (pack:H2 ratio)");
    } else {
        return 1;
    }
    return 0;
}

/* The sweep's own options, the Slurm ones, and the run options into o. */
static int parse_sweep_args(int argc, char **argv, sweep_args *a, phev_cli_options *o,
                            phev_error *err) {
    memset(a, 0, sizeof *a);
    a->ratio_lo = 50;
    a->ratio_hi = 5000;
    a->jobs = 1;
    phev_slurm_args_init(&a->slurm);
    phev_cli_init(o, 1);
    phev_args args;
    phev_args_init(&args, &phev_doc_sweep, argc, argv);
    const phev_opt *opt;
    const char *val;
    int rc;
    while ((rc = phev_args_next(&args, &opt, &val, err)) == 1) {
        int took = phev_slurm_args_set(&a->slurm, opt->name, val, err);
        if (took == 1) took = sweep_option(a, opt->name, val, err);
        if (took == 1) took = phev_cli_option(o, opt->name, val, err);
        if (took) return -1;
    }
    if (rc < 0 || phev_slurm_args_check(&a->slurm, err)) return -1;
    return phev_cli_finish(o, 1, err);
}

static int sweep_cells(sweep_args *a, phev_sweep_spec *s, int quiet, phev_error *err);

static int run_sweep(sweep_args *a, phev_cli_options *o, phev_error *err) {
    phev_sweep_spec *s = &a->spec;
    s->base = phev_cli_spec(o, o->strategies[0]);
    s->n_strategies = o->n_strategies;
    memcpy(s->strategies, o->strategies, sizeof s->strategies);
    if (phev_sweep_check(s, err)) return 2;
    if (a->slurm.on) {
        phev_slurm_study st = {.o = o,
                               .sweep = s,
                               .bounds = a->bounds,
                               .ratio_lo = a->ratio_lo,
                               .ratio_hi = a->ratio_hi,
                               .jobs = a->jobs,
                               .out = a->out,
                               .csv = a->csv};
        return phev_slurm_run(&a->slurm, &st, err);
    }
    /* the cycle's bus demand, built once for every cell and bisection day */
    phev_demand demand;
    memset(&demand, 0, sizeof demand);
    if (s->base.cycle) {
        if (phev_demand_build(&s->base.vehicle->drivetrain, s->base.cycle, &demand, err)) return 2;
        s->base.demand = &demand;
    }
    int rc = sweep_cells(a, s, o->quiet, err);
    s->base.demand = NULL;
    phev_demand_free(&demand);
    return rc;
}

/* The bounds, one grid price after the other, their days counted by the engine's tick. */
static int sweep_bounds(sweep_args *a, phev_sweep_spec *s, phev_progress *p,
                        phev_ratio_bounds *bounds, int n_bounds, phev_error *err) {
    phev_run_spec base = s->base;
    s->base.cancel = &p->tick;
    int rc = 0;
    for (int g = 0; !rc && g < n_bounds; g++) {
        char what[48];
        snprintf(what, sizeof what, "sweep bounds (%d of %d)", g + 1, n_bounds);
        phev_progress_label(p, what);
        phev_progress_fraction(p, (double)g / n_bounds);
        rc = phev_study_bound(s, a->ratio_lo, a->ratio_hi, g, &bounds[g], err);
    }
    s->base = base;
    return rc;
}

static int sweep_cells(sweep_args *a, phev_sweep_spec *s, int quiet, phev_error *err) {
    long n = phev_sweep_count(s);
    int n_bounds = a->bounds ? phev_study_bound_count(s) : 0;
    phev_sweep_cell *cells = calloc((size_t)n, sizeof *cells);
    phev_ratio_bounds *bounds = calloc((size_t)n_bounds + 1, sizeof *bounds);
    phev_progress progress;
    if (s->horizon == PHEV_HORIZON_DAY)
        phev_progress_begin(&progress, quiet, "sweep", "cells", n);
    else
        phev_progress_begin(&progress, quiet, "sweep (lifetimes)", "days", 0);
    int rc = 0;
    if (!cells || !bounds) {
        phev_fail(err, "/axes", "no memory for %ld cells", n);
        rc = 2;
    } else if (phev_study_cells(s, 0, 1, n, a->jobs, &progress, cells, err)) {
        rc = 2;
    }
    if (!rc && n_bounds) {
        phev_progress_phase(&progress, "sweep bounds", "days", 0);
        if (sweep_bounds(a, s, &progress, bounds, n_bounds, err)) rc = 2;
    }
    phev_progress_end(&progress);
    if (!rc) rc = phev_sweep_write(s, cells, bounds, n_bounds, a->out, a->csv, err);
    free(cells);
    free(bounds);
    return rc;
}

int phev_cmd_sweep(int argc, char **argv) {
    sweep_args a;
    phev_error err = {{0}, {0}};
    phev_cli_options o;
    int rc = 2;
    if (!parse_sweep_args(argc, argv, &a, &o, &err)) rc = run_sweep(&a, &o, &err);
    phev_cli_options_free(&o);
    free_args(&a);
    if (rc) phev_cli_bad_input(err.field, err.message);
    return rc;
}

static int parse_horizon_days(const char *val, int *out, phev_error *err) {
    char *end;
    long v = strtol(val, &end, 10);
    if (*end || end == val || v < 0 || v > PHEV_MAX_DAYS)
        return phev_fail(err, "/horizon_days", "--horizon-days must be 0 (twice the life) to %d",
                         PHEV_MAX_DAYS);
    *out = (int)v;
    return 0;
}

typedef struct {
    double *thr;
    int n, horizon, jobs, csv;
    const char *out;
    phev_slurm_args slurm;
} replace_args;

static int replace_option(replace_args *r, const char *opt, const char *val, phev_error *err) {
    if (!strcmp(opt, "--thresholds")) {
        free(r->thr);
        r->thr = NULL;
        return parse_values(val, "/thresholds", &r->thr, &r->n, err);
    }
    if (!strcmp(opt, "--horizon-days")) return parse_horizon_days(val, &r->horizon, err);
    if (!strcmp(opt, "--jobs")) return parse_jobs(val, &r->jobs, err);
    if (!strcmp(opt, "--out")) {
        r->out = val;
        return 0;
    }
    if (!strcmp(opt, "--csv")) return r->csv = 1, 0;
    return 1;
}

static int parse_replace_args(int argc, char **argv, replace_args *r, phev_cli_options *o,
                              phev_error *err) {
    phev_args args;
    phev_args_init(&args, &phev_doc_replace_study, argc, argv);
    const phev_opt *opt;
    const char *val;
    int got;
    while ((got = phev_args_next(&args, &opt, &val, err)) == 1) {
        int took = phev_slurm_args_set(&r->slurm, opt->name, val, err);
        if (took == 1) took = replace_option(r, opt->name, val, err);
        if (took == 1) took = phev_cli_option(o, opt->name, val, err);
        if (took) return -1;
    }
    if (got < 0 || phev_slurm_args_check(&r->slurm, err)) return -1;
    if (!r->thr && parse_values("0.5:1:0.05", "/thresholds", &r->thr, &r->n, err)) return -1;
    int bad;
    /* up front: before the horizon's lifetime, and with each threshold's own index (the
     * study below runs one threshold per call) */
    if (phev_replace_check(r->thr, r->n, &bad, err)) return -1;
    return phev_cli_finish(o, 0, err);
}

/* The horizon (a whole lifetime when it is twice the life), then the thresholds, their days
 * counted by the engine's tick. */
static int replace_rows(const replace_args *r, const phev_cli_options *o, phev_error *err) {
    phev_run_spec base = phev_cli_spec(o, o->strategy.kind);
    phev_replace_row *rows = calloc((size_t)r->n, sizeof *rows);
    if (!rows) return phev_fail(err, "/thresholds", "no memory for %d rows", r->n), 2;
    phev_progress p;
    phev_progress_begin(&p, o->quiet, "replace-study horizon", "days", 0);
    base.cancel = &p.tick;
    int horizon_days, rc = 2;
    if (!phev_replace_horizon(&base, r->horizon, &horizon_days, err)) {
        phev_progress_phase(&p, "replace-study", "days", (long)r->n * horizon_days);
        if (!phev_study_thresholds(&base, r->thr, 0, 1, r->n, horizon_days, r->jobs, rows, err))
            rc = 0;
    }
    phev_progress_end(&p);
    if (!rc) rc = phev_replace_write(rows, r->n, horizon_days, r->out, r->csv, err);
    free(rows);
    return rc;
}

int phev_cmd_replace_study(int argc, char **argv) {
    phev_error err = {{0}, {0}};
    replace_args r = {.jobs = 1};
    phev_slurm_args_init(&r.slurm);
    phev_cli_options o;
    phev_cli_init(&o, 0);
    int rc = 2;
    if (!parse_replace_args(argc, argv, &r, &o, &err)) {
        if (r.slurm.on) {
            phev_slurm_study st = {.o = &o,
                                   .thresholds = r.thr,
                                   .n_thresholds = r.n,
                                   .horizon_days = r.horizon,
                                   .jobs = r.jobs,
                                   .out = r.out,
                                   .csv = r.csv};
            rc = phev_slurm_run(&r.slurm, &st, &err);
        } else {
            rc = replace_rows(&r, &o, &err);
        }
    }
    if (rc == 2) phev_cli_bad_input(err.field, err.message);
    if (rc == 1) fprintf(stderr, "phevlife: %s: %s\n", err.field, err.message);
    phev_cli_options_free(&o);
    free(r.thr);
    return rc;
}
