/* `phevlife run` and `phevlife compare`. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <unistd.h>

#include "commands.h"
#include "compare.h"
#include "csv_out.h"
#include "day_json.h"
#include "options.h"
#include "progress.h"

static const phev_opt run_own_opts[] = {
    {"--profile", NULL, "with --days 1: the day's profile per decision interval"},
    {"--csv", NULL, "the days as CSV (with --profile: the profile's columns)"},
    {NULL, NULL, NULL},
};
static const phev_opt_group run_groups[] = {
    {"strategy", phev_cli_strategy_opt},
    {"run options", phev_cli_run_opts},
    {"output", run_own_opts},
    {"progress", phev_cli_quiet_opt},
    {"help", phev_help_opts},
    {NULL, NULL},
};
const phev_cmd_doc phev_doc_run = {
    "run", "--vehicle V --cycle C|--bank B --strategy S [options]",
    "One lifetime, day after day until end of life (delta_b or delta_fc reaches 1) or --days:\n"
    "one JSON object per day, then {\"summary\": {...}} (README.md, Day fields).\n",
    NULL, run_groups};

static const phev_opt compare_own_opts[] = {
    {"--json", NULL, "one JSON object instead of the tables"},
    {"--csv", NULL, "one CSV row per strategy instead of the tables"},
    {NULL, NULL, NULL},
};
static const phev_opt_group compare_groups[] = {
    {"strategies", phev_cli_strategies_opt},
    {"run options", phev_cli_run_opts},
    {"output", compare_own_opts},
    {"progress", phev_cli_quiet_opt},
    {"help", phev_help_opts},
    {NULL, NULL},
};
const phev_cmd_doc phev_doc_compare = {
    "compare", "--vehicle V --cycle C|--bank B [--strategies ddp,sr,cdcs,unmanaged] [options]",
    "Each strategy's lifetime, then thesis tables 6 and 7 against the first one, and whether\n"
    "each strategy followed the trace.\n",
    NULL, compare_groups};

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

/* A run's status for the CLI: 2 for a refused spec (bad input), 1 for a failed day. */
static int run_status(int rc) {
    return rc == -1 ? 2 : rc ? 1 : 0;
}

/* The share of a lifetime done after a day: its wear (end of life at 1) or its days of --days. */
static double life_share(const phev_cli_options *o, const phev_day_result *d) {
    double worn = d->delta_b > d->delta_fc ? d->delta_b : d->delta_fc;
    double days = (double)d->day / (o->days ? o->days : PHEV_MAX_DAYS);
    return worn > days ? worn : days;
}

typedef struct {
    const phev_cli_options *o;
    phev_progress progress;
    int rows; /* CSV rows written */
} run_output;

static void print_day(void *ctx, const phev_day_result *d, const phev_profile *p) {
    run_output *out = ctx;
    json_t *j = phev_day_to_json(d, p);
    if (isatty(STDOUT_FILENO)) phev_progress_clear(&out->progress); /* the same terminal */
    if (!out->o->csv) {
        print_json_line(j);
    } else {
        json_t *profile = json_object_get(j, "profile");
        if (profile) {
            phev_csv_print_arrays(stdout, profile);
        } else {
            if (!out->rows++) phev_csv_print_header(stdout, j);
            phev_csv_print_row(stdout, j);
        }
        json_decref(j);
    }
    phev_progress_fraction(&out->progress, life_share(out->o, d));
    phev_progress_add(&out->progress, 1);
}

int phev_cmd_run(int argc, char **argv) {
    phev_cli_options o;
    phev_error err = {{0}, {0}};
    if (phev_cli_parse(&phev_doc_run, argc, argv, 0, &o, &err)) {
        phev_cli_options_free(&o);
        return report(&err, 2);
    }
    phev_run_spec spec = phev_cli_spec(&o, o.strategy.kind);
    phev_summary sum;
    run_output out = {.o = &o};
    char what[48];
    snprintf(what, sizeof what, "run %s", phev_strategy_name(o.strategy.kind));
    phev_progress_begin(&out.progress, o.quiet, what, "days", o.days);
    int rc = run_status(phev_run_to_end(&spec, o.profile, print_day, &out, &sum, &err));
    phev_progress_end(&out.progress);
    if (rc == 0 && !o.csv) {
        json_t *wrap = json_object();
        json_object_set_new(wrap, "summary",
                            phev_summary_to_json(&sum, phev_strategy_name(o.strategy.kind)));
        print_json_line(wrap);
    }
    phev_cli_options_free(&o);
    return rc ? report(&err, rc) : 0;
}

static void fmt_ratio(char *buf, size_t n, double r) {
    if (isnan(r))
        snprintf(buf, n, "%8s", "-");
    else
        snprintf(buf, n, "%8.2f", r);
}

static void print_table(const phev_cli_options *o, const phev_compare_row *rows) {
    const char *cyc = o->has_cycle ? o->cycle.name : "bank";
    printf(
        "%s on %s; prices %s: H2 %.2f/kg, battery %.0f/kWh, grid %.3f/kWh, fuel cell %.0f/kW\n\n",
        o->vehicle.name, cyc, o->prices.currency, o->prices.h2_per_kg, o->prices.battery_per_kwh,
        o->prices.grid_per_kwh, o->prices.fc_per_kw);
    const char *first = phev_strategy_name(o->strategies[0]);
    printf("Lifetime cost at each strategy's own end of life (thesis table 6)\n");
    printf("%-10s %6s %-9s %9s %9s %9s %9s %10s %9s  %s\n", "strategy", "days", "eol", "H2",
           "battery", "grid", "fc", "total", "/first", "trace");
    int off_trace = 0;
    for (int s = 0; s < o->n_strategies; s++) {
        const phev_compare_row *r = &rows[s];
        char ratio[16], trace[48];
        fmt_ratio(ratio, sizeof ratio, r->relative_total[4]);
        if (r->followed_trace)
            snprintf(trace, sizeof trace, "followed");
        else
            snprintf(trace, sizeof trace, "NOT FOLLOWED on %d days", r->summary.infeasible_days);
        off_trace += !r->followed_trace;
        printf("%-10s %6d %-9s %9.0f %9.0f %9.0f %9.0f %10.0f %s  %s\n",
               phev_strategy_name(o->strategies[s]), r->summary.days,
               r->summary.eol_reason ? r->summary.eol_reason : "-", r->total[0], r->total[1],
               r->total[2], r->total[3], r->total[4], ratio, trace);
    }
    if (off_trace)
        printf("A strategy that did not follow the trace left demand undelivered: its costs are "
               "not comparable\n(run unmanaged with --strategy-params fallback_cs=1 to drive the "
               "whole trace).\n");
    printf(
        "\nEach strategy at its end-of-life day relative to %s on that same day (thesis table 7)\n",
        first);
    printf("%-10s %6s %8s %8s %8s %8s %8s\n", "strategy", "day", "H2", "battery", "grid", "fc",
           "total");
    for (int s = 1; s < o->n_strategies; s++) {
        const phev_compare_row *r = &rows[s];
        printf("%-10s %6d", phev_strategy_name(o->strategies[s]), r->summary.days);
        for (int i = 0; i < PHEV_COMPARE_COSTS; i++) {
            char buf[16];
            if (!r->has_same_day)
                snprintf(buf, sizeof buf, "%8s", "n/a");
            else
                fmt_ratio(buf, sizeof buf, r->relative_same_day[i]);
            printf(" %s", buf);
        }
        printf("\n");
    }
}

static json_t *compare_row_json(const phev_cli_options *o, const phev_compare_row *rows, int s) {
    const phev_compare_row *r = &rows[s];
    json_t *j = phev_summary_to_json(&r->summary, phev_strategy_name(o->strategies[s]));
    json_object_set_new(j, "followed_trace", json_boolean(r->followed_trace));
    json_object_set_new(j, "relative_total", phev_compare_ratios_to_json(r->relative_total));
    json_object_set_new(j, "relative_same_day",
                        r->has_same_day ? phev_compare_ratios_to_json(r->relative_same_day)
                                        : json_null());
    return j;
}

/* One row per strategy; a same-day ratio the baseline did not live to is empty (as the baseline
 * row's are named by every row, the columns are the same for each). */
static void print_compare_csv(const phev_cli_options *o, const phev_compare_row *rows) {
    for (int s = 0; s < o->n_strategies; s++) {
        json_t *j = compare_row_json(o, rows, s);
        if (!rows[s].has_same_day) {
            json_t *none = json_object();
            for (int i = 0; i < PHEV_COMPARE_COSTS; i++)
                json_object_set_new(none, phev_compare_cost_keys[i], json_null());
            json_object_set_new(j, "relative_same_day", none);
        }
        if (!s) phev_csv_print_header(stdout, j);
        phev_csv_print_row(stdout, j);
        json_decref(j);
    }
}

static void print_compare_json(const phev_cli_options *o, const phev_compare_row *rows) {
    json_t *arr = json_array();
    for (int s = 0; s < o->n_strategies; s++)
        json_array_append_new(arr, compare_row_json(o, rows, s));
    json_t *wrap = json_object();
    json_object_set_new(wrap, "baseline", json_string(phev_strategy_name(o->strategies[0])));
    json_object_set_new(wrap, "strategies", arr);
    print_json_line(wrap);
}

typedef struct {
    const phev_cli_options *o;
    phev_progress progress;
    int run;
} compare_output;

/* The runs go one after the other: the share done counts each as 1 / n of the whole. */
static void compare_day(void *ctx, int run, const phev_day_result *d) {
    compare_output *out = ctx;
    int n = out->o->n_strategies;
    if (run != out->run) {
        char what[48];
        snprintf(what, sizeof what, "compare: %s (%d of %d)",
                 phev_strategy_name(out->o->strategies[run]), run + 1, n);
        phev_progress_label(&out->progress, what);
        out->run = run;
    }
    phev_progress_fraction(&out->progress, (run + life_share(out->o, d)) / n);
    phev_progress_add(&out->progress, 1);
}

int phev_cmd_compare(int argc, char **argv) {
    phev_cli_options o;
    phev_error err = {{0}, {0}};
    if (phev_cli_parse(&phev_doc_compare, argc, argv, 1, &o, &err)) {
        phev_cli_options_free(&o);
        return report(&err, 2);
    }
    phev_run_spec specs[PHEV_CLI_MAX_STRATEGIES];
    int rc = 0;
    for (int s = 0; s < o.n_strategies && !rc; s++) {
        specs[s] = phev_cli_spec(&o, o.strategies[s]);
        if (specs[s].strategy.kind == PHEV_STRATEGY_SCHEDULE && !specs[s].strategy.schedule)
            rc = 2, phev_fail(&err, "/strategies", "schedule needs --schedule");
    }
    phev_compare_row rows[PHEV_CLI_MAX_STRATEGIES];
    compare_output out = {.o = &o, .run = -1};
    phev_progress_begin(&out.progress, o.quiet, "compare", "days", 0);
    if (!rc)
        rc = run_status(phev_compare_runs(specs, o.n_strategies, compare_day, &out, rows, &err));
    phev_progress_end(&out.progress);
    if (!rc) {
        if (o.json)
            print_compare_json(&o, rows);
        else if (o.csv)
            print_compare_csv(&o, rows);
        else
            print_table(&o, rows);
    }
    phev_cli_options_free(&o);
    return rc ? report(&err, rc) : 0;
}
