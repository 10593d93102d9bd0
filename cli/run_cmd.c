/* `phevlife run` and `phevlife compare`. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "day_json.h"
#include "options.h"

int phev_cli_bad_input(const char *field, const char *message) {
    fprintf(stderr, "phevlife: %s: %s\n", field && *field ? field : "input", message);
    return 2;
}

static int report(const phev_error *err, int status) {
    if (status == 2) return phev_cli_bad_input(err->field, err->message);
    fprintf(stderr, "phevlife: %s: %s\n", err->field, err->message);
    return status;
}

static void print_json_line(json_t *j) {
    char *s = json_dumps(j, PHEV_JSON_FLAGS);
    puts(s);
    free(s);
    json_decref(j);
}

/* Runs one strategy to its end; calls `on_day` for every day. */
typedef void (*day_fn)(void *ctx, const phev_day_result *d, const phev_profile *p);

static int run_lifetime(const phev_run_spec *spec, int want_profile, day_fn on_day, void *ctx,
                        phev_summary *sum, phev_error *err) {
    phev_run *run;
    if (phev_run_create(spec, &run, err)) return 2;
    phev_profile prof, *pp = NULL;
    if (want_profile) {
        if (phev_profile_alloc(&prof, phev_run_max_steps(run), spec->strategy.decision_s)) {
            phev_run_destroy(run);
            phev_fail(err, "/profile", "out of memory");
            return 1;
        }
        pp = &prof;
    }
    memset(sum, 0, sizeof *sum);
    int rc;
    phev_day_result d;
    do {
        rc = phev_run_next(run, &d, pp, err);
        if (rc < 0) break;
        phev_summary_add(sum, &d);
        if (on_day) on_day(ctx, &d, pp);
        if (rc == 1) sum->eol_reason = phev_run_end_reason(spec, &d, d.day);
    } while (rc == 0);
    if (pp) phev_profile_free(pp);
    phev_run_destroy(run);
    return rc < 0 ? 1 : 0;
}

static void print_day(void *ctx, const phev_day_result *d, const phev_profile *p) {
    (void)ctx;
    print_json_line(phev_day_to_json(d, p));
}

int phev_cmd_run(int argc, char **argv) {
    phev_cli_options o;
    phev_error err = {{0}, {0}};
    if (phev_cli_parse(argc, argv, 0, &o, &err)) {
        phev_cli_options_free(&o);
        return report(&err, 2);
    }
    phev_run_spec spec = phev_cli_spec(&o, o.strategy.kind);
    phev_summary sum;
    int rc = run_lifetime(&spec, o.profile, print_day, NULL, &sum, &err);
    if (rc == 0) {
        json_t *wrap = json_object();
        json_object_set_new(wrap, "summary",
                            phev_summary_to_json(&sum, phev_strategy_name(o.strategy.kind)));
        print_json_line(wrap);
    }
    phev_cli_options_free(&o);
    return rc ? report(&err, rc) : 0;
}

/* Cumulative cost components per day of the baseline strategy (thesis table 7). */
typedef struct {
    int n, cap;
    double (*cum)[5];
    double acc[5];
} cost_history;

static void record_costs(void *ctx, const phev_day_result *d, const phev_profile *p) {
    (void)p;
    cost_history *h = ctx;
    if (h->n == h->cap) {
        h->cap = h->cap ? 2 * h->cap : 1024;
        h->cum = realloc(h->cum, (size_t)h->cap * sizeof *h->cum);
    }
    const double c[5] = {d->cost_h2, d->cost_battery + d->replacement_cost, d->cost_grid,
                         d->cost_fc, d->cost_total};
    for (int i = 0; i < 5; i++) {
        h->acc[i] += c[i];
        h->cum[h->n][i] = h->acc[i];
    }
    h->n++;
}

static void totals_of(const phev_summary *s, double t[5]) {
    t[0] = s->cost_h2;
    t[1] = s->cost_battery + s->cost_replacement;
    t[2] = s->cost_grid;
    t[3] = s->cost_fc;
    t[4] = s->cost_total;
}

static json_t *ratios_json(const double *num, const double *den) {
    static const char *keys[5] = {"h2", "battery", "grid", "fc", "total"};
    json_t *o = json_object();
    for (int i = 0; i < 5; i++)
        json_object_set_new(o, keys[i], phev_json_number(den[i] != 0.0 ? num[i] / den[i] : NAN));
    return o;
}

static void fmt_ratio(char *buf, size_t n, double num, double den) {
    if (den == 0.0)
        snprintf(buf, n, "%8s", "-");
    else
        snprintf(buf, n, "%8.2f", num / den);
}

static void print_table(const phev_cli_options *o, const phev_summary *sums,
                        const cost_history *base) {
    const char *cyc = o->has_cycle ? o->cycle.name : "bank";
    printf(
        "%s on %s; prices %s: H2 %.2f/kg, battery %.0f/kWh, grid %.3f/kWh, fuel cell %.0f/kW\n\n",
        o->vehicle.name, cyc, o->prices.currency, o->prices.h2_per_kg, o->prices.battery_per_kwh,
        o->prices.grid_per_kwh, o->prices.fc_per_kw);
    const char *first = phev_strategy_name(o->strategies[0]);
    printf("Lifetime cost at each strategy's own end of life (thesis table 6)\n");
    printf("%-10s %6s %-9s %9s %9s %9s %9s %10s %9s %10s\n", "strategy", "days", "eol", "H2",
           "battery", "grid", "fc", "total", "/first", "infeas.d");
    double t0[5];
    totals_of(&sums[0], t0);
    for (int s = 0; s < o->n_strategies; s++) {
        double t[5];
        totals_of(&sums[s], t);
        char r[16];
        fmt_ratio(r, sizeof r, t[4], t0[4]);
        printf("%-10s %6d %-9s %9.0f %9.0f %9.0f %9.0f %10.0f %s %10d\n",
               phev_strategy_name(o->strategies[s]), sums[s].days,
               sums[s].eol_reason ? sums[s].eol_reason : "-", t[0], t[1], t[2], t[3], t[4], r,
               sums[s].infeasible_days);
    }
    printf("(infeas.d: days on which the trace could not be fully driven)\n");
    printf(
        "\nEach strategy at its end-of-life day relative to %s on that same day (thesis table 7)\n",
        first);
    printf("%-10s %6s %8s %8s %8s %8s %8s\n", "strategy", "day", "H2", "battery", "grid", "fc",
           "total");
    for (int s = 1; s < o->n_strategies; s++) {
        int d = sums[s].days;
        double t[5];
        totals_of(&sums[s], t);
        printf("%-10s %6d", phev_strategy_name(o->strategies[s]), d);
        for (int i = 0; i < 5; i++) {
            char r[16];
            if (d < 1 || d > base->n)
                snprintf(r, sizeof r, "%8s", "n/a");
            else
                fmt_ratio(r, sizeof r, t[i], base->cum[d - 1][i]);
            printf(" %s", r);
        }
        printf("\n");
    }
}

static void print_compare_json(const phev_cli_options *o, const phev_summary *sums,
                               const cost_history *base) {
    json_t *arr = json_array();
    double t0[5];
    totals_of(&sums[0], t0);
    for (int s = 0; s < o->n_strategies; s++) {
        json_t *j = phev_summary_to_json(&sums[s], phev_strategy_name(o->strategies[s]));
        double t[5];
        totals_of(&sums[s], t);
        json_object_set_new(j, "relative_total", ratios_json(t, t0));
        int d = sums[s].days;
        json_object_set_new(j, "relative_same_day",
                            d >= 1 && d <= base->n ? ratios_json(t, base->cum[d - 1])
                                                   : json_null());
        json_array_append_new(arr, j);
    }
    json_t *wrap = json_object();
    json_object_set_new(wrap, "baseline", json_string(phev_strategy_name(o->strategies[0])));
    json_object_set_new(wrap, "strategies", arr);
    print_json_line(wrap);
}

int phev_cmd_compare(int argc, char **argv) {
    phev_cli_options o;
    phev_error err = {{0}, {0}};
    if (phev_cli_parse(argc, argv, 1, &o, &err)) {
        phev_cli_options_free(&o);
        return report(&err, 2);
    }
    phev_summary sums[PHEV_CLI_MAX_STRATEGIES];
    cost_history base = {0, 0, NULL, {0}};
    int rc = 0;
    for (int s = 0; s < o.n_strategies && !rc; s++) {
        phev_run_spec spec = phev_cli_spec(&o, o.strategies[s]);
        if (spec.strategy.kind == PHEV_STRATEGY_SCHEDULE && !spec.strategy.schedule) {
            phev_fail(&err, "/strategies", "schedule needs --schedule");
            rc = 2;
            break;
        }
        rc = run_lifetime(&spec, 0, s == 0 ? record_costs : NULL, &base, &sums[s], &err);
    }
    if (!rc) {
        if (o.json)
            print_compare_json(&o, sums, &base);
        else
            print_table(&o, sums, &base);
    }
    free(base.cum);
    phev_cli_options_free(&o);
    return rc ? report(&err, rc) : 0;
}
