#include "compare.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

const char *const phev_compare_cost_keys[PHEV_COMPARE_COSTS] = {"h2", "battery", "grid", "fc",
                                                                "total"};

void phev_compare_costs_of_summary(const phev_summary *s, double out[PHEV_COMPARE_COSTS]) {
    out[0] = s->cost_h2;
    out[1] = s->cost_battery + s->cost_replacement;
    out[2] = s->cost_grid;
    out[3] = s->cost_fc;
    out[4] = s->cost_total;
}

void phev_compare_costs_of_day(const phev_day_result *d, double out[PHEV_COMPARE_COSTS]) {
    out[0] = d->cost_h2;
    out[1] = d->cost_battery + d->replacement_cost;
    out[2] = d->cost_grid;
    out[3] = d->cost_fc;
    out[4] = d->cost_total;
}

int phev_cost_history_add(phev_cost_history *h, const double day[PHEV_COMPARE_COSTS]) {
    if (h->n == h->cap) {
        int cap = h->cap ? 2 * h->cap : 1024;
        double(*cum)[PHEV_COMPARE_COSTS] = realloc(h->cum, (size_t)cap * sizeof *cum);
        if (!cum) return -1;
        h->cum = cum;
        h->cap = cap;
    }
    for (int i = 0; i < PHEV_COMPARE_COSTS; i++) {
        h->acc[i] += day[i];
        h->cum[h->n][i] = h->acc[i];
    }
    h->n++;
    return 0;
}

void phev_cost_history_free(phev_cost_history *h) {
    free(h->cum);
    memset(h, 0, sizeof *h);
}

static void ratios(const double *num, const double *den, double *out) {
    for (int i = 0; i < PHEV_COMPARE_COSTS; i++) out[i] = den[i] != 0.0 ? num[i] / den[i] : NAN;
}

void phev_compare_row_build(const phev_summary *s, const double base_total[PHEV_COMPARE_COSTS],
                            const phev_cost_history *base, phev_compare_row *out) {
    memset(out, 0, sizeof *out);
    out->summary = *s;
    phev_compare_costs_of_summary(s, out->total);
    ratios(out->total, base_total, out->relative_total);
    int d = s->days;
    out->has_same_day = d >= 1 && d <= base->n;
    if (out->has_same_day)
        ratios(out->total, base->cum[d - 1], out->relative_same_day);
    else
        for (int i = 0; i < PHEV_COMPARE_COSTS; i++) out->relative_same_day[i] = NAN;
    out->followed_trace = s->infeasible_days == 0;
}

typedef struct {
    phev_cost_history *history; /* the baseline's, while it runs; else NULL */
    int failed;
    phev_compare_day_fn on_day;
    void *ctx;
    int run;
} run_ctx;

static void on_run_day(void *ctx, const phev_day_result *d, const phev_profile *p) {
    (void)p;
    run_ctx *c = ctx;
    if (c->history) {
        double money[PHEV_COMPARE_COSTS];
        phev_compare_costs_of_day(d, money);
        if (phev_cost_history_add(c->history, money)) c->failed = 1;
    }
    if (c->on_day) c->on_day(c->ctx, c->run, d);
}

int phev_compare_runs(const phev_run_spec *specs, int n, phev_compare_day_fn on_day, void *ctx,
                      phev_compare_row *rows, phev_error *err) {
    if (n < 1 || n > PHEV_COMPARE_MAX_SPECS)
        return phev_fail(err, "/strategies", "compare needs 1 to %d runs", PHEV_COMPARE_MAX_SPECS);
    phev_cost_history base = {0, 0, NULL, {0}};
    phev_summary sums[PHEV_COMPARE_MAX_SPECS];
    int rc = 0;
    for (int i = 0; i < n && !rc; i++) {
        run_ctx c = {i == 0 ? &base : NULL, 0, on_day, ctx, i};
        rc = phev_run_to_end(&specs[i], 0, on_run_day, &c, &sums[i], err);
        if (!rc && c.failed) {
            phev_fail(err, "/", "out of memory for the baseline's costs");
            rc = -2;
        }
    }
    if (!rc) {
        double t0[PHEV_COMPARE_COSTS];
        phev_compare_costs_of_summary(&sums[0], t0);
        for (int i = 0; i < n; i++) phev_compare_row_build(&sums[i], t0, &base, &rows[i]);
    }
    phev_cost_history_free(&base);
    return rc;
}
