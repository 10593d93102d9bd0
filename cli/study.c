#include "study.h"

#include <jansson.h>
#include <stdio.h>
#include <string.h>

#include "parallel.h"
#include "sweep_json.h"

typedef struct {
    const phev_sweep_spec *spec;
    long first, stride, count;
    phev_sweep_cell *cells;
    phev_progress *progress;
    atomic_long done;
} cell_loop;

/* A day cell is a unit of the progress line; a lifetime cell's days are, counted by the tick,
 * and the cells done give the share. */
static int compute_cell(void *ctx, long i, phev_error *err) {
    cell_loop *l = ctx;
    int rc = phev_sweep_run_cell(l->spec, l->first + i * l->stride, &l->cells[i], err);
    if (rc || !l->progress) return rc;
    if (l->spec->horizon == PHEV_HORIZON_DAY)
        phev_progress_add(l->progress, 1);
    else
        phev_progress_fraction(l->progress, (double)(atomic_fetch_add(&l->done, 1) + 1) / l->count);
    return 0;
}

/* A Slurm task computes its share from the frozen spec alone: the cycle's bus demand, which the
 * local sweep builds once for all its work, is built here once for the task's share. */
static const phev_sweep_spec *with_demand(const phev_sweep_spec *s, phev_sweep_spec *copy,
                                          phev_demand *demand, phev_error *err) {
    memset(demand, 0, sizeof *demand);
    if (s->base.demand || !s->base.cycle) return s;
    if (phev_demand_build(&s->base.vehicle->drivetrain, s->base.cycle, demand, err)) return NULL;
    *copy = *s;
    copy->base.demand = demand;
    return copy;
}

int phev_study_cells(const phev_sweep_spec *s, long first, long stride, long count, int jobs,
                     phev_progress *progress, phev_sweep_cell *cells, phev_error *err) {
    phev_sweep_spec copy, ticked;
    phev_demand demand;
    const phev_sweep_spec *use = with_demand(s, &copy, &demand, err);
    if (!use) return -1;
    if (progress && use->horizon == PHEV_HORIZON_LIFETIME) {
        ticked = *use;
        ticked.base.cancel = &progress->tick;
        use = &ticked;
    }
    cell_loop loop = {use, first, stride, count, cells, progress, 0};
    atomic_init(&loop.done, 0);
    int rc = phev_parallel_for(count, jobs, compute_cell, &loop, err);
    phev_demand_free(&demand);
    return rc;
}

static const phev_axis *grid_axis(const phev_sweep_spec *s) {
    for (int a = 0; a < s->n_axes; a++)
        if (s->axes[a].kind == PHEV_AXIS_GRID) return &s->axes[a];
    return NULL;
}

int phev_study_bound_count(const phev_sweep_spec *s) {
    const phev_axis *grid = grid_axis(s);
    return grid ? grid->n : 1;
}

int phev_study_bound(const phev_sweep_spec *s, double ratio_lo, double ratio_hi, int g,
                     phev_ratio_bounds *out, phev_error *err) {
    const phev_axis *grid = grid_axis(s);
    double price = grid ? grid->values[g] : s->base.prices->grid_per_kwh;
    phev_sweep_spec copy;
    phev_demand demand;
    const phev_sweep_spec *use = with_demand(s, &copy, &demand, err);
    if (!use) return -1;
    int rc = phev_ratio_bounds_find(&use->base, price, ratio_lo, ratio_hi, PHEV_CLI_BOUNDS_SCAN,
                                    PHEV_CLI_BOUNDS_TOL, out, err);
    phev_demand_free(&demand);
    return rc;
}

typedef struct {
    const phev_run_spec *base;
    const double *thresholds;
    long first, stride;
    int horizon;
    phev_replace_row *rows;
} threshold_loop;

static int compute_threshold(void *ctx, long i, phev_error *err) {
    threshold_loop *l = ctx;
    return phev_replace_study(l->base, &l->thresholds[l->first + i * l->stride], 1, l->horizon,
                              &l->rows[i], err);
}

int phev_study_thresholds(const phev_run_spec *base, const double *thresholds, long first,
                          long stride, long count, int horizon_days, int jobs,
                          phev_replace_row *rows, phev_error *err) {
    threshold_loop loop = {base, thresholds, first, stride, horizon_days, rows};
    return phev_parallel_for(count, jobs, compute_threshold, &loop, err);
}

static void print_csv_row(const phev_sweep_spec *s, const phev_sweep_cell *c) {
    printf("%s", phev_strategy_name(s->strategies[c->strategy]));
    for (int a = 0; a < s->n_axes; a++) printf(",%.17g", c->value[a]);
    printf(",%d,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", c->days, c->cost_total,
           c->cost_h2, c->cost_battery, c->cost_grid, c->cost_fc, c->h2_kg, c->grid_kwh, c->delta_b,
           c->life_days);
}

#define STUDY_JSON_FLAGS (JSON_REAL_PRECISION(17) | JSON_INDENT(1))

static int write_json_file(json_t *j, const char *path, phev_error *err) {
    int rc = json_dump_file(j, path, STUDY_JSON_FLAGS);
    json_decref(j);
    return rc ? phev_fail(err, "--out", "cannot write '%s'", path) : 0;
}

static json_t *sweep_doc(const phev_sweep_spec *s, const phev_sweep_cell *cells,
                         const phev_ratio_bounds *bounds, int n_bounds) {
    json_t *doc = json_object(), *axes = json_array(), *cj = json_array(), *bj = json_array();
    for (int ax = 0; ax < s->n_axes; ax++) {
        json_t *values = json_array(), *named = json_object();
        for (int i = 0; i < s->axes[ax].n; i++)
            json_array_append_new(values, json_real(s->axes[ax].values[i]));
        json_object_set_new(named, "name", json_string(phev_axis_name(s->axes[ax].kind)));
        json_object_set_new(named, "values", values);
        json_array_append_new(axes, named);
    }
    long n = phev_sweep_count(s);
    for (long i = 0; i < n; i++) json_array_append_new(cj, phev_sweep_cell_to_json(s, &cells[i]));
    for (int b = 0; b < n_bounds; b++)
        json_array_append_new(bj, phev_ratio_bounds_to_json(&bounds[b]));
    json_object_set_new(doc, "horizon", json_string(phev_horizon_name(s->horizon)));
    json_object_set_new(doc, "axes", axes);
    json_object_set_new(doc, "cells", cj);
    json_object_set_new(doc, "bounds", bj);
    return doc;
}

int phev_sweep_write(const phev_sweep_spec *s, const phev_sweep_cell *cells,
                     const phev_ratio_bounds *bounds, int n_bounds, const char *out, int csv,
                     phev_error *err) {
    long n = phev_sweep_count(s);
    if (csv) {
        printf("strategy");
        for (int ax = 0; ax < s->n_axes; ax++) printf(",%s", phev_axis_name(s->axes[ax].kind));
        printf(",days,cost_total,cost_h2,cost_battery,cost_grid,cost_fc,h2_kg,grid_kwh,delta_b,"
               "life_days\n");
        for (long i = 0; i < n; i++) print_csv_row(s, &cells[i]);
    } else if (!out) {
        /* no file asked for: the document itself, as --out would write it */
        json_t *doc = sweep_doc(s, cells, bounds, n_bounds);
        json_dumpf(doc, stdout, STUDY_JSON_FLAGS);
        putchar('\n');
        json_decref(doc);
    } else {
        for (int b = 0; b < n_bounds; b++)
            printf("grid %.3f /kWh: ddp starts wear management at pack:H2 = %.1f:1, stops "
                   "discharging the battery at %.1f:1 (%d optimised days)\n",
                   bounds[b].grid_per_kwh, bounds[b].ratio_first_fc, bounds[b].ratio_no_discharge,
                   bounds[b].evaluations);
        printf("%ld cells computed\n", n);
    }
    fflush(stdout);
    return out && write_json_file(sweep_doc(s, cells, bounds, n_bounds), out, err) ? 1 : 0;
}

int phev_replace_write(const phev_replace_row *rows, int n, int horizon_days, const char *out,
                       int csv, phev_error *err) {
    if (csv) {
        printf("threshold,days,replacements,cost_h2,cost_battery,cost_grid,cost_fc,cost_forfeit,"
               "total_with_forfeit,total_without_forfeit\n");
        for (int i = 0; i < n; i++)
            printf("%.17g,%d,%d,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", rows[i].threshold,
                   rows[i].days, rows[i].replacements, rows[i].cost_h2, rows[i].cost_battery,
                   rows[i].cost_grid, rows[i].cost_fc, rows[i].cost_forfeit,
                   rows[i].total_with_forfeit, rows[i].total_without_forfeit);
    } else {
        printf("%-9s %6s %5s %9s %9s %9s %9s %9s %12s %12s\n", "replace", "days", "packs", "H2",
               "battery", "grid", "fc", "forfeit", "with", "without");
        for (int i = 0; i < n; i++)
            printf("%-9.3f %6d %5d %9.0f %9.0f %9.0f %9.0f %9.0f %12.0f %12.0f\n",
                   rows[i].threshold, rows[i].days, rows[i].replacements, rows[i].cost_h2,
                   rows[i].cost_battery, rows[i].cost_grid, rows[i].cost_fc, rows[i].cost_forfeit,
                   rows[i].total_with_forfeit, rows[i].total_without_forfeit);
    }
    fflush(stdout);
    if (!out) return 0;
    json_t *doc = json_object(), *rj = json_array();
    for (int i = 0; i < n; i++) json_array_append_new(rj, phev_replace_row_to_json(&rows[i]));
    json_object_set_new(doc, "horizon_days", json_integer(horizon_days));
    json_object_set_new(doc, "rows", rj);
    return write_json_file(doc, out, err) ? 1 : 0;
}
