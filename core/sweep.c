#include "sweep.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const axis_names[] = {"h2",          "battery",  "grid", "fc", "cells_parallel",
                                         "fc_power_kw", "bank_seed"};

const char *phev_axis_name(phev_axis_kind k) {
    return axis_names[k];
}

int phev_axis_parse(const char *name, phev_axis_kind *out, phev_error *err) {
    for (int i = 0; i < (int)(sizeof axis_names / sizeof axis_names[0]); i++)
        if (!strcmp(name, axis_names[i])) {
            *out = (phev_axis_kind)i;
            return 0;
        }
    return phev_fail(err, "/axes",
                     "unknown axis '%s' (h2, battery, grid, fc, cells_parallel, "
                     "fc_power_kw, bank_seed)",
                     name);
}

long phev_sweep_count(const phev_sweep_spec *s) {
    long n = s->n_strategies;
    for (int a = 0; a < s->n_axes; a++) n *= s->axes[a].n;
    return n;
}

static int check_axis(const phev_axis *ax, phev_error *err) {
    char field[64];
    snprintf(field, sizeof field, "/axes/%s", axis_names[ax->kind]);
    if (ax->n < 1 || ax->n > PHEV_SWEEP_MAX_POINTS)
        return phev_fail(err, field, "needs 1 to %d values, got %d", PHEV_SWEEP_MAX_POINTS, ax->n);
    for (int i = 0; i < ax->n; i++) {
        double v = ax->values[i];
        int seed = ax->kind == PHEV_AXIS_BANK_SEED;
        int whole = ax->kind == PHEV_AXIS_CELLS_PARALLEL || seed;
        double lo = whole && !seed ? 1 : 0, hi = seed    ? (double)PHEV_BANK_SEED_MAX
                                                 : whole ? 1000
                                                 : ax->kind == PHEV_AXIS_FC_POWER_KW ? 2000
                                                                                     : 1e6;
        if (!isfinite(v) || v < lo || v > hi || (whole && v != floor(v)))
            return phev_fail(err, field, "value %d (%g) is outside [%g, %g]%s", i, v, lo, hi,
                             whole ? " or not whole" : "");
    }
    return 0;
}

int phev_sweep_check(const phev_sweep_spec *s, phev_error *err) {
    if (s->n_axes < 0 || s->n_axes > PHEV_SWEEP_MAX_AXES)
        return phev_fail(err, "/axes", "at most %d axes", PHEV_SWEEP_MAX_AXES);
    for (int a = 0; a < s->n_axes; a++) {
        if (check_axis(&s->axes[a], err)) return -1;
        if (s->axes[a].kind == PHEV_AXIS_BANK_SEED && !s->base.bank)
            return phev_fail(err, "/axes/bank_seed", "needs a run on a bank (\"bank\")");
        for (int b = 0; b < a; b++)
            if (s->axes[b].kind == s->axes[a].kind)
                return phev_fail(err, "/axes", "axis '%s' given twice",
                                 axis_names[s->axes[a].kind]);
    }
    if (s->n_strategies < 1 || s->n_strategies > PHEV_SWEEP_MAX_STRATEGIES)
        return phev_fail(err, "/strategies", "needs 1 to %d strategies", PHEV_SWEEP_MAX_STRATEGIES);
    long cap =
        s->horizon == PHEV_HORIZON_DAY ? PHEV_SWEEP_MAX_DAY_CELLS : PHEV_SWEEP_MAX_LIFE_CELLS;
    double cells = s->n_strategies;
    for (int a = 0; a < s->n_axes; a++) cells *= s->axes[a].n;
    if (cells > cap)
        return phev_fail(err, "/axes", "%.0f cells exceed the %s-horizon limit of %ld", cells,
                         phev_horizon_name(s->horizon), cap);
    return 0;
}

static void apply_axis(phev_axis_kind k, double v, phev_vehicle *veh, phev_prices *pr) {
    switch (k) {
    case PHEV_AXIS_H2:
        pr->h2_per_kg = v;
        break;
    case PHEV_AXIS_BATTERY:
        pr->battery_per_kwh = v;
        break;
    case PHEV_AXIS_GRID:
        pr->grid_per_kwh = v;
        break;
    case PHEV_AXIS_FC:
        pr->fc_per_kw = v;
        break;
    case PHEV_AXIS_CELLS_PARALLEL:
        veh->battery.n_parallel = (int)v;
        break;
    case PHEV_AXIS_FC_POWER_KW:
        veh->fuelcell.power_max_w = v * 1000.0;
        break;
    case PHEV_AXIS_BANK_SEED:
        break; /* a bank of its own: cell_bank */
    }
}

/* The cell's own bank when it has a seed axis: the base bank's parameters with that seed. */
static int cell_bank(const phev_sweep_spec *s, const phev_sweep_cell *cell, phev_bank *bank,
                     phev_run_spec *spec, phev_error *err) {
    memset(bank, 0, sizeof *bank);
    for (int a = 0; a < s->n_axes; a++)
        if (s->axes[a].kind == PHEV_AXIS_BANK_SEED) {
            phev_bank_params p = s->base.bank->params;
            p.seed = (uint64_t)cell->value[a];
            if (phev_bank_generate(&p, bank, err)) return -1;
            spec->bank = bank;
        }
    return 0;
}

static void keep_first_day(void *ctx, const phev_day_result *d, const phev_profile *p) {
    (void)p;
    phev_day_result *first = ctx;
    if (first && d->day == 1) *first = *d;
}

/* Runs a spec to its end (or one day) and sums it. */
static int run_summary(const phev_run_spec *spec, phev_summary *sum, phev_day_result *first,
                       phev_error *err) {
    return phev_run_to_end(spec, 0, keep_first_day, first, sum, err) ? -1 : 0;
}

/* The run of cell `index`: its axis values applied to copies of the base vehicle and prices
 * (veh, pr), which the returned spec points to. */
static int cell_spec(const phev_sweep_spec *s, long index, phev_vehicle *veh, phev_prices *pr,
                     phev_run_spec *spec, phev_sweep_cell *out, phev_error *err) {
    memset(out, 0, sizeof *out);
    if (index < 0 || index >= phev_sweep_count(s))
        return phev_fail(err, "/index", "cell %ld outside 0..%ld", index, phev_sweep_count(s) - 1);
    out->index = index;
    *veh = *s->base.vehicle;
    *pr = *s->base.prices;
    long rest = index;
    for (int a = s->n_axes - 1; a >= 0; a--) {
        int i = (int)(rest % s->axes[a].n);
        rest /= s->axes[a].n;
        out->value[a] = s->axes[a].values[i];
        apply_axis(s->axes[a].kind, out->value[a], veh, pr);
    }
    out->strategy = (int)rest;
    *spec = s->base;
    spec->vehicle = veh;
    spec->prices = pr;
    spec->strategy.kind = s->strategies[out->strategy];
    if (s->horizon == PHEV_HORIZON_DAY) spec->max_days = 1;
    /* a shared demand serves only the drivetrain it was built for */
    if (memcmp(&veh->drivetrain, &s->base.vehicle->drivetrain, sizeof veh->drivetrain))
        spec->demand = NULL;
    return 0;
}

int phev_sweep_cell_day(const phev_sweep_spec *s, long index, phev_day_result *day,
                        phev_profile *profile, phev_error *err) {
    phev_vehicle veh;
    phev_prices pr;
    phev_run_spec spec;
    phev_sweep_cell cell;
    phev_bank bank;
    if (cell_spec(s, index, &veh, &pr, &spec, &cell, err) || cell_bank(s, &cell, &bank, &spec, err))
        return -1;
    spec.max_days = 1;
    int rc = phev_run_first_day(&spec, day, profile, err);
    phev_bank_free(&bank);
    return rc;
}

int phev_sweep_run_cell(const phev_sweep_spec *s, long index, phev_sweep_cell *out,
                        phev_error *err) {
    phev_vehicle veh;
    phev_prices pr;
    phev_run_spec spec;
    phev_bank bank;
    if (cell_spec(s, index, &veh, &pr, &spec, out, err) || cell_bank(s, out, &bank, &spec, err))
        return -1;
    phev_summary sum;
    phev_day_result first;
    int rc = run_summary(&spec, &sum, &first, err);
    phev_bank_free(&bank);
    if (rc) return -1;
    out->days = sum.days;
    out->eol_reason = sum.eol_reason;
    out->cost_total = sum.cost_total;
    out->cost_h2 = sum.cost_h2;
    out->cost_battery = sum.cost_battery + sum.cost_replacement;
    out->cost_grid = sum.cost_grid;
    out->cost_fc = sum.cost_fc;
    out->h2_kg = sum.h2_kg;
    out->grid_kwh = sum.grid_kwh;
    out->delta_b = sum.delta_b;
    out->delta_fc = sum.delta_fc;
    out->fc_hours = sum.fc_hours;
    out->fc_starts = sum.fc_starts;
    out->infeasible_s = sum.infeasible_s;
    if (s->horizon == PHEV_HORIZON_DAY) {
        out->life_days = first.d_delta_b > 0.0 ? 1.0 / first.d_delta_b : INFINITY;
        out->soc_end_drive = first.soc_end_drive;
        out->soc_min = first.soc_min;
        out->battery_net_kwh = first.battery_out_kwh - first.battery_in_kwh;
    } else {
        out->life_days = sum.days;
    }
    return 0;
}

/* One optimised day at a ratio, with and without the battery wear in the objective. */
int phev_ratio_day(const phev_run_spec *base, double grid_per_kwh, double ratio,
                   int *uses_fc_for_wear, int *no_discharge, phev_error *err) {
    phev_prices pr = *base->prices;
    pr.grid_per_kwh = grid_per_kwh;
    pr.battery_per_kwh = ratio * pr.h2_per_kg / phev_battery_energy_kwh(&base->vehicle->battery);
    phev_run_spec spec = *base;
    spec.prices = &pr;
    spec.max_days = 1;
    spec.replace_at = 0.0;
    phev_day_result with, without;
    phev_summary sum;
    spec.strategy.kind = PHEV_STRATEGY_DDP;
    if (run_summary(&spec, &sum, &with, err)) return -1;
    spec.strategy.kind = PHEV_STRATEGY_DDP_NODEG;
    if (run_summary(&spec, &sum, &without, err)) return -1;
    double net_with = with.battery_out_kwh - with.battery_in_kwh;
    double net_without = without.battery_out_kwh - without.battery_in_kwh;
    *uses_fc_for_wear = with.h2_kg > without.h2_kg + 1e-6;
    *no_discharge = net_with <= 0.01 * fabs(net_without);
    return 0;
}

/* Bisects [lo, hi] (criterion false at lo, true at hi) to a relative width rel_tol. */
static int bisect(const phev_run_spec *base, double grid, double lo, double hi, double rel_tol,
                  int which, double *out, int *evals, phev_error *err) {
    while (hi / lo - 1.0 > rel_tol) {
        double mid = sqrt(lo * hi), crit[2];
        int a, b;
        if (phev_ratio_day(base, grid, mid, &a, &b, err)) return -1;
        (*evals)++;
        crit[0] = a;
        crit[1] = b;
        if (crit[which])
            hi = mid;
        else
            lo = mid;
    }
    *out = sqrt(lo * hi);
    return 0;
}

int phev_ratio_bounds_find(const phev_run_spec *base, double grid_per_kwh, double ratio_lo,
                           double ratio_hi, int scan_points, double rel_tol, phev_ratio_bounds *out,
                           phev_error *err) {
    memset(out, 0, sizeof *out);
    out->grid_per_kwh = grid_per_kwh;
    out->ratio_first_fc = out->ratio_no_discharge = NAN;
    if (!(ratio_lo > 0.0 && ratio_hi > ratio_lo && scan_points >= 2 && scan_points <= 200 &&
          rel_tol > 0.0))
        return phev_fail(err, "/bounds", "needs 0 < ratio_lo < ratio_hi, 2-200 scan points");
    double prev_r = 0.0;
    int prev[2] = {0, 0};
    for (int i = 0; i < scan_points; i++) {
        double r = ratio_lo * pow(ratio_hi / ratio_lo, (double)i / (scan_points - 1)), *found[2];
        int now[2];
        if (phev_ratio_day(base, grid_per_kwh, r, &now[0], &now[1], err)) return -1;
        out->evaluations++;
        found[0] = &out->ratio_first_fc;
        found[1] = &out->ratio_no_discharge;
        for (int w = 0; w < 2; w++) {
            if (!isnan(*found[w]) || !now[w]) continue;
            if (i == 0)
                *found[w] = r; /* already true at the bottom of the range */
            else if (!prev[w] && bisect(base, grid_per_kwh, prev_r, r, rel_tol, w, found[w],
                                        &out->evaluations, err))
                return -1;
        }
        prev[0] = now[0];
        prev[1] = now[1];
        prev_r = r;
    }
    return 0;
}

int phev_replace_horizon(const phev_run_spec *base, int horizon_days, int *out, phev_error *err) {
    if (horizon_days < 0 || horizon_days > PHEV_MAX_DAYS)
        return phev_fail(err, "/horizon_days", "must be 0 (twice the life) to %d", PHEV_MAX_DAYS);
    *out = horizon_days;
    if (horizon_days > 0) return 0;
    /* twice the life without replacement: every threshold replaces at least once */
    phev_run_spec plain = *base;
    plain.replace_at = 0.0;
    plain.max_days = 0;
    phev_summary sum;
    if (run_summary(&plain, &sum, NULL, err)) return -1;
    *out = 2 * sum.days > PHEV_MAX_DAYS ? PHEV_MAX_DAYS : 2 * sum.days;
    return 0;
}

int phev_replace_check(const double *thresholds, int n, int *bad, phev_error *err) {
    for (int i = 0; i < n; i++)
        if (!(thresholds[i] > 0.0 && thresholds[i] <= 1.0)) {
            *bad = i;
            return phev_fail(err, "/thresholds", "threshold %d (%g) must be in (0, 1]", i,
                             thresholds[i]);
        }
    return 0;
}

int phev_replace_study(const phev_run_spec *base, const double *thresholds, int n, int horizon_days,
                       phev_replace_row *rows, phev_error *err) {
    int bad;
    if (phev_replace_check(thresholds, n, &bad, err) ||
        phev_replace_horizon(base, horizon_days, &horizon_days, err))
        return -1;
    for (int i = 0; i < n; i++) {
        phev_run_spec spec = *base;
        spec.replace_at = thresholds[i];
        spec.max_days = horizon_days;
        phev_summary sum;
        if (run_summary(&spec, &sum, NULL, err)) return -1;
        phev_replace_row *r = &rows[i];
        memset(r, 0, sizeof *r);
        r->threshold = thresholds[i];
        r->days = sum.days;
        r->replacements = sum.replacements;
        r->cost_h2 = sum.cost_h2;
        r->cost_battery = sum.cost_battery;
        r->cost_grid = sum.cost_grid;
        r->cost_fc = sum.cost_fc;
        r->cost_forfeit = sum.cost_replacement;
        r->total_with_forfeit = sum.cost_total;
        r->total_without_forfeit = sum.cost_total - sum.cost_replacement;
    }
    return 0;
}
