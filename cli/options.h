/* Command-line options of `phevlife run` and `phevlife compare`: parsed into the engine's run
 * specification, with every bad value reported as a phev_error naming the option or field. */
#ifndef PHEV_CLI_OPTIONS_H
#define PHEV_CLI_OPTIONS_H

#include <jansson.h>

#include "args.h"
#include "bank.h"
#include "compare.h"
#include "lifetime.h"

#define PHEV_CLI_MAX_STRATEGIES PHEV_COMPARE_MAX_SPECS

typedef struct {
    phev_vehicle vehicle;
    phev_prices prices;
    phev_cycle cycle;
    int has_cycle;
    char *cycle_csv;        /* the CSV text a --cycle FILE.csv was read from, or NULL */
    char cycle_builtin[64]; /* the name of a built-in --cycle, or "" */
    phev_bank bank;
    int has_bank;
    phev_strategy strategy;
    int n_strategy_params; /* key=value pairs read so far */
    double *schedule;
    phev_objective objective;
    phev_dp_params dp;
    int days;
    double replace_at;
    int profile;
    int json;         /* compare: print JSON instead of the table */
    int csv;          /* CSV instead of JSON lines or the table */
    int quiet;        /* no progress line */
    int has_strategy; /* --strategy given */
    const char *vehicle_arg, *prices_arg;
    int n_strategies;
    phev_strategy_kind strategies[PHEV_CLI_MAX_STRATEGIES];
} phev_cli_options;

/* The options every command that runs lifetimes has (run, compare, sweep, replace-study), the
 * one-strategy ones (--strategy), the several-strategy ones (--strategies) and --quiet. */
extern const phev_opt phev_cli_run_opts[];
extern const phev_opt phev_cli_strategy_opt[];
extern const phev_opt phev_cli_strategies_opt[];
extern const phev_opt phev_cli_quiet_opt[];

/* The defaults; `compare` selects the --strategies form (ddp, sr, cdcs, unmanaged). */
void phev_cli_init(phev_cli_options *o, int compare);
/* One option of the tables above (or --csv, --json, --profile) and its value: 0 when taken, 1
 * when it is none of them, -1 with err on a bad value. */
int phev_cli_option(phev_cli_options *o, const char *opt, const char *val, phev_error *err);
/* After the options: the vehicle and prices loaded and the whole checked (--strategy is
 * required unless `compare`). */
int phev_cli_finish(phev_cli_options *o, int compare, phev_error *err);
/* All three over argv by the command's table (run, compare). */
int phev_cli_parse(const phev_cmd_doc *doc, int argc, char **argv, int compare, phev_cli_options *o,
                   phev_error *err);
void phev_cli_options_free(phev_cli_options *o);
/* The run specification for one strategy of the options. */
phev_run_spec phev_cli_spec(const phev_cli_options *o, phev_strategy_kind kind);

/* The run snapshot (api/run_json.h, "phevlife-run-1") of the options with strategy `kind`: the
 * vehicle, prices, cycle (built-in by name, a CSV file verbatim) or bank (its definition) and
 * every run parameter, as the server freezes a run. NULL with err on failure. */
json_t *phev_cli_snapshot(const phev_cli_options *o, phev_strategy_kind kind, phev_error *err);

/* Reads a whole file (at most max_bytes) into a NUL-terminated malloc'd string. */
char *phev_read_file(const char *path, long max_bytes, const char *field, phev_error *err);

#endif
