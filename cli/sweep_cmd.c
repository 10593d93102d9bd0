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
};
#define N_AXIS_OPTIONS ((int)(sizeof axis_options / sizeof axis_options[0]))

typedef struct {
    double *values[PHEV_SWEEP_MAX_AXES];
    phev_sweep_spec spec;
    const char *out;
    int csv;
    int bounds;
    int jobs;
    double ratio_lo, ratio_hi;
    char **rest;
    int n_rest;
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
    free(a->rest);
}

/* Takes the sweep's own options out of argv; the rest are run options. */
static int parse_sweep_args(int argc, char **argv, sweep_args *a, phev_error *err) {
    memset(a, 0, sizeof *a);
    a->rest = calloc((size_t)argc + 1, sizeof *a->rest);
    a->ratio_lo = 50;
    a->ratio_hi = 5000;
    a->jobs = 1;
    for (int i = 0; i < argc; i++) {
        const char *opt = argv[i], *val = i + 1 < argc ? argv[i + 1] : NULL;
        int axis = -1;
        for (int k = 0; k < N_AXIS_OPTIONS; k++)
            if (!strcmp(opt, axis_options[k].option)) axis = k;
        if (!strcmp(opt, "--csv")) {
            a->csv = 1;
            continue;
        }
        if (!strcmp(opt, "--jobs")) {
            if (parse_jobs(val, &a->jobs, err)) return -1;
            i++;
            continue;
        }
        if (axis < 0 && strcmp(opt, "--horizon") && strcmp(opt, "--out") &&
            strcmp(opt, "--bounds")) {
            a->rest[a->n_rest++] = argv[i];
            continue;
        }
        if (!val) return phev_fail(err, opt, "needs a value");
        i++;
        if (axis >= 0) {
            int n_ax = a->spec.n_axes;
            if (n_ax == PHEV_SWEEP_MAX_AXES) return phev_fail(err, opt, "too many axes");
            char field[64];
            snprintf(field, sizeof field, "/axes/%s", phev_axis_name(axis_options[axis].kind));
            phev_axis *ax = &a->spec.axes[n_ax];
            if (parse_values(val, field, &a->values[n_ax], &ax->n, err)) return -1;
            ax->kind = axis_options[axis].kind;
            ax->values = a->values[n_ax];
            a->spec.n_axes++;
        } else if (!strcmp(opt, "--horizon")) {
            if (!strcmp(val, "day"))
                a->spec.horizon = PHEV_HORIZON_DAY;
            else if (!strcmp(val, "lifetime"))
                a->spec.horizon = PHEV_HORIZON_LIFETIME;
            else
                return phev_fail(err, "/horizon", "must be day or lifetime");
        } else if (!strcmp(opt, "--out")) {
            a->out = val;
        } else {
            a->bounds = 1;
            if (sscanf(val, "%lf:%lf", &a->ratio_lo, &a->ratio_hi) != 2 || !(a->ratio_lo > 0) ||
                !(a->ratio_hi > a->ratio_lo))
                return phev_fail(err, "/bounds", "--bounds LO:HI with 0 < LO < HI (pack:H2 ratio)");
        }
    }
    return 0;
}

static void print_csv_row(const phev_sweep_spec *s, const phev_sweep_cell *c) {
    printf("%s", phev_strategy_name(s->strategies[c->strategy]));
    for (int a = 0; a < s->n_axes; a++) printf(",%.17g", c->value[a]);
    printf(",%d,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", c->days, c->cost_total,
           c->cost_h2, c->cost_battery, c->cost_grid, c->cost_fc, c->h2_kg, c->grid_kwh, c->delta_b,
           c->life_days);
}

static int write_json_file(json_t *j, const char *path, phev_error *err) {
    if (json_dump_file(j, path, JSON_REAL_PRECISION(17) | JSON_INDENT(1)))
        return phev_fail(err, "--out", "cannot write '%s'", path);
    return 0;
}

typedef struct {
    const phev_sweep_spec *spec;
    phev_sweep_cell *cells;
} cell_loop;

static int compute_cell(void *ctx, long i, phev_error *err) {
    cell_loop *l = ctx;
    return phev_sweep_run_cell(l->spec, i, &l->cells[i], err);
}

static int sweep_cells(sweep_args *a, phev_sweep_spec *s, phev_error *err);

static int run_sweep(sweep_args *a, phev_cli_options *o, phev_error *err) {
    phev_sweep_spec *s = &a->spec;
    s->base = phev_cli_spec(o, o->strategies[0]);
    s->n_strategies = o->n_strategies;
    memcpy(s->strategies, o->strategies, sizeof s->strategies);
    if (phev_sweep_check(s, err)) return 2;
    /* the cycle's bus demand, built once for every cell and bisection day */
    phev_demand demand;
    memset(&demand, 0, sizeof demand);
    if (s->base.cycle) {
        if (phev_demand_build(&s->base.vehicle->drivetrain, s->base.cycle, &demand, err)) return 2;
        s->base.demand = &demand;
    }
    int rc = sweep_cells(a, s, err);
    s->base.demand = NULL;
    phev_demand_free(&demand);
    return rc;
}

static int sweep_cells(sweep_args *a, phev_sweep_spec *s, phev_error *err) {
    long n = phev_sweep_count(s);
    json_t *cells = json_array();
    if (a->csv) {
        printf("strategy");
        for (int ax = 0; ax < s->n_axes; ax++) printf(",%s", phev_axis_name(s->axes[ax].kind));
        printf(",days,cost_total,cost_h2,cost_battery,cost_grid,cost_fc,h2_kg,grid_kwh,delta_b,"
               "life_days\n");
    }
    cell_loop loop = {s, calloc((size_t)n, sizeof(phev_sweep_cell))};
    if (!loop.cells) {
        json_decref(cells);
        return phev_fail(err, "/axes", "no memory for %ld cells", n), 2;
    }
    int rc = phev_parallel_for(n, a->jobs, compute_cell, &loop, err) ? 2 : 0;
    for (long i = 0; i < n && !rc; i++) {
        json_array_append_new(cells, phev_sweep_cell_to_json(s, &loop.cells[i]));
        if (a->csv) print_csv_row(s, &loop.cells[i]);
    }
    free(loop.cells);
    json_t *bounds = json_array();
    if (!rc && a->bounds) {
        const phev_axis *grid = NULL;
        for (int ax = 0; ax < s->n_axes; ax++)
            if (s->axes[ax].kind == PHEV_AXIS_GRID) grid = &s->axes[ax];
        int ng = grid ? grid->n : 1;
        for (int g = 0; g < ng && !rc; g++) {
            phev_ratio_bounds b;
            double price = grid ? grid->values[g] : s->base.prices->grid_per_kwh;
            if (phev_ratio_bounds_find(&s->base, price, a->ratio_lo, a->ratio_hi, 16, 1e-3, &b,
                                       err)) {
                rc = 2;
                break;
            }
            json_t *bj = phev_ratio_bounds_to_json(&b);
            json_array_append_new(bounds, bj);
            if (!a->csv)
                printf("grid %.3f /kWh: ddp starts wear management at pack:H2 = %.1f:1, stops "
                       "discharging the battery at %.1f:1 (%d optimised days)\n",
                       price, b.ratio_first_fc, b.ratio_no_discharge, b.evaluations);
        }
    }
    if (!rc && !a->csv) printf("%ld cells computed\n", n);
    if (!rc && a->out) {
        json_t *doc = json_object();
        json_t *axes = json_array();
        for (int ax = 0; ax < s->n_axes; ax++) {
            json_t *aj = json_array();
            for (int i = 0; i < s->axes[ax].n; i++)
                json_array_append_new(aj, json_real(s->axes[ax].values[i]));
            json_t *named = json_object();
            json_object_set_new(named, "name", json_string(phev_axis_name(s->axes[ax].kind)));
            json_object_set_new(named, "values", aj);
            json_array_append_new(axes, named);
        }
        json_object_set_new(doc, "horizon",
                            json_string(s->horizon == PHEV_HORIZON_DAY ? "day" : "lifetime"));
        json_object_set_new(doc, "axes", axes);
        json_object_set_new(doc, "cells", json_incref(cells));
        json_object_set_new(doc, "bounds", json_incref(bounds));
        if (write_json_file(doc, a->out, err)) rc = 1;
        json_decref(doc);
    }
    json_decref(cells);
    json_decref(bounds);
    return rc;
}

int phev_cmd_sweep(int argc, char **argv) {
    sweep_args a;
    phev_error err = {{0}, {0}};
    phev_cli_options o;
    memset(&o, 0, sizeof o);
    int rc = 2;
    if (!parse_sweep_args(argc, argv, &a, &err) && !phev_cli_parse(a.n_rest, a.rest, 1, &o, &err))
        rc = run_sweep(&a, &o, &err);
    phev_cli_options_free(&o);
    free_args(&a);
    if (rc) phev_cli_bad_input(err.field, err.message);
    return rc;
}

typedef struct {
    const phev_run_spec *base;
    const double *thresholds;
    int horizon;
    phev_replace_row *rows;
} threshold_loop;

static int compute_threshold(void *ctx, long i, phev_error *err) {
    threshold_loop *l = ctx;
    return phev_replace_study(l->base, &l->thresholds[i], 1, l->horizon, &l->rows[i], err);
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

int phev_cmd_replace_study(int argc, char **argv) {
    phev_error err = {{0}, {0}};
    double *thr = NULL;
    int n = 0, horizon = 0, n_rest = 0, rc = 2, jobs = 1;
    char **rest = calloc((size_t)argc + 1, sizeof *rest);
    phev_cli_options o;
    memset(&o, 0, sizeof o);
    for (int i = 0; i < argc; i++) {
        if (!strcmp(argv[i], "--thresholds") && i + 1 < argc) {
            free(thr);
            if (parse_values(argv[++i], "/thresholds", &thr, &n, &err)) goto out;
        } else if (!strcmp(argv[i], "--horizon-days") && i + 1 < argc) {
            if (parse_horizon_days(argv[++i], &horizon, &err)) goto out;
        } else if (!strcmp(argv[i], "--jobs")) {
            if (parse_jobs(i + 1 < argc ? argv[i + 1] : NULL, &jobs, &err)) goto out;
            i++;
        } else {
            rest[n_rest++] = argv[i];
        }
    }
    if (!thr && parse_values("0.5:1:0.05", "/thresholds", &thr, &n, &err)) goto out;
    int bad;
    /* up front: before the horizon's lifetime, and with each threshold's own index (the
     * study below runs one threshold per call) */
    if (phev_replace_check(thr, n, &bad, &err)) goto out;
    if (phev_cli_parse(n_rest, rest, 0, &o, &err)) goto out;
    phev_run_spec base = phev_cli_spec(&o, o.strategy.kind);
    phev_replace_row *rows = calloc((size_t)n, sizeof *rows);
    threshold_loop loop = {&base, thr, 0, rows};
    /* the horizon once (a whole lifetime when it is twice the life), then each threshold */
    if (!rows || phev_replace_horizon(&base, horizon, &loop.horizon, &err) ||
        phev_parallel_for(n, jobs, compute_threshold, &loop, &err)) {
        if (!rows) phev_fail(&err, "/thresholds", "no memory for %d rows", n);
        free(rows);
        goto out;
    }
    printf("%-9s %6s %5s %9s %9s %9s %9s %9s %12s %12s\n", "replace", "days", "packs", "H2",
           "battery", "grid", "fc", "forfeit", "with", "without");
    for (int i = 0; i < n; i++)
        printf("%-9.3f %6d %5d %9.0f %9.0f %9.0f %9.0f %9.0f %12.0f %12.0f\n", rows[i].threshold,
               rows[i].days, rows[i].replacements, rows[i].cost_h2, rows[i].cost_battery,
               rows[i].cost_grid, rows[i].cost_fc, rows[i].cost_forfeit, rows[i].total_with_forfeit,
               rows[i].total_without_forfeit);
    free(rows);
    rc = 0;
out:
    if (rc) phev_cli_bad_input(err.field, err.message);
    phev_cli_options_free(&o);
    free(thr);
    free(rest);
    return rc;
}
