#include "options.h"

#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bank_json.h"
#include "run_json.h"
#include "vehicle_json.h"

#define MAX_FILE_BYTES (64L << 20)

char *phev_read_file(const char *path, long max_bytes, const char *field, phev_error *err) {
    FILE *f = fopen(path, "rb");
    if (!f) {
        phev_fail(err, field, "cannot open '%s': %s", path, strerror(errno));
        return NULL;
    }
    char *buf = NULL;
    long n = 0;
    if (fseek(f, 0, SEEK_END) == 0 && (n = ftell(f)) >= 0 && n <= max_bytes &&
        fseek(f, 0, SEEK_SET) == 0) {
        buf = malloc((size_t)n + 1);
        if (buf && fread(buf, 1, (size_t)n, f) == (size_t)n)
            buf[n] = '\0';
        else {
            free(buf);
            buf = NULL;
        }
    }
    fclose(f);
    if (!buf) phev_fail(err, field, "cannot read '%s' (at most %ld bytes)", path, max_bytes);
    return buf;
}

static int looks_like_path(const char *s, const char *ext) {
    size_t n = strlen(s), e = strlen(ext);
    return strchr(s, '/') || (n > e && !strcmp(s + n - e, ext));
}

static int parse_double(const char *s, double *v) {
    char *end;
    errno = 0;
    *v = strtod(s, &end);
    return (end == s || *end || errno || !isfinite(*v)) ? -1 : 0;
}

static int parse_int(const char *s, int *v) {
    char *end;
    errno = 0;
    long x = strtol(s, &end, 10);
    if (end == s || *end || errno || x < -2000000000L || x > 2000000000L) return -1;
    *v = (int)x;
    return 0;
}

static const char *base_name(const char *path) {
    const char *base = strrchr(path, '/');
    return base ? base + 1 : path;
}

static int load_cycle(const char *arg, phev_cli_options *o, phev_error *err) {
    free(o->cycle_csv);
    o->cycle_csv = NULL;
    o->cycle_builtin[0] = '\0';
    if (!looks_like_path(arg, ".csv")) {
        if (phev_cycle_builtin(arg, &o->cycle, err)) return -1;
        snprintf(o->cycle_builtin, sizeof o->cycle_builtin, "%s", arg);
        return 0;
    }
    char *text = phev_read_file(arg, MAX_FILE_BYTES, "/cycle", err);
    if (!text) return -1;
    int rc = phev_cycle_from_csv(text, base_name(arg), &o->cycle, err);
    if (rc)
        free(text);
    else
        o->cycle_csv = text; /* kept for the snapshot: read back exactly as here */
    return rc;
}

static int load_bank(const char *arg, phev_bank *b, phev_error *err) {
    if (!looks_like_path(arg, ".json")) return phev_bank_preset(arg, b, err);
    return phev_bank_load_json(arg, b, err);
}

/* Splits "k=v,k=v" and hands each pair to `set`. */
typedef int (*kv_setter)(phev_cli_options *o, const char *key, const char *val, phev_error *err);

static int parse_kv_list(const char *list, kv_setter set, phev_cli_options *o, const char *field,
                         phev_error *err) {
    char buf[1024];
    if (strlen(list) >= sizeof buf) return phev_fail(err, field, "option value too long");
    strcpy(buf, list);
    for (char *save = NULL, *tok = strtok_r(buf, ",", &save); tok;
         tok = strtok_r(NULL, ",", &save)) {
        char *eq = strchr(tok, '=');
        if (!eq) return phev_fail(err, field, "expected key=value, got '%s'", tok);
        *eq = '\0';
        if (set(o, tok, eq + 1, err)) return -1;
    }
    return 0;
}

static int set_dp(phev_cli_options *o, const char *k, const char *v, phev_error *err) {
    char field[96];
    snprintf(field, sizeof field, "/dp/%s", k);
    int iv;
    double dv;
    if (!strcmp(k, "decision_s") || !strcmp(k, "soc_points") || !strcmp(k, "u_points")) {
        if (parse_int(v, &iv)) return phev_fail(err, field, "'%s' is not an integer", v);
        if (!strcmp(k, "decision_s"))
            o->strategy.decision_s = o->dp.decision_s = iv;
        else if (!strcmp(k, "soc_points"))
            o->dp.soc_points = iv;
        else
            o->dp.u_points = iv;
        return 0;
    }
    if (!strcmp(k, "kernel")) return phev_kernel_parse(v, field, &o->dp.kernel, err);
    if (parse_double(v, &dv)) return phev_fail(err, field, "'%s' is not a number", v);
    if (!strcmp(k, "soc_grid_min"))
        o->dp.soc_grid_min = dv;
    else if (!strcmp(k, "soc_grid_max"))
        o->dp.soc_grid_max = dv;
    else if (!strcmp(k, "soft_weight") && dv >= 0.0)
        o->objective.soft_weight = dv;
    else if (!strcmp(k, "soft_width") && dv > 0.0)
        o->objective.soft_width = dv;
    else if (!strcmp(k, "reuse_tol"))
        o->dp.reuse_tol = dv; /* checked with the grid (phev_dp_check) */
    else
        return phev_fail(err, field,
                         "unknown or out-of-range DP parameter (decision_s, soc_points, u_points, "
                         "soc_grid_min, soc_grid_max, soft_weight >= 0, soft_width > 0, "
                         "kernel, reuse_tol)");
    return 0;
}

/* key=value over the shared parameter table; "setting" names a preset of values and must come
 * first, so that explicit values after it win (as in the API, where a setting applies first). */
static int set_strategy_param(phev_cli_options *o, const char *k, const char *v, phev_error *err) {
    char field[96];
    snprintf(field, sizeof field, "/strategy_params/%s", k);
    if (!strcmp(k, "setting")) {
        if (o->n_strategy_params > 0)
            return phev_fail(err, field, "setting must come first in --strategy-params");
        o->n_strategy_params++;
        return phev_strategy_apply_setting(v, &o->strategy, err);
    }
    double dv;
    if (parse_double(v, &dv)) return phev_fail(err, field, "'%s' is not a number", v);
    for (const phev_strategy_param *p = phev_strategy_params(); p->name; p++) {
        if (strcmp(k, p->name)) continue;
        if (dv < p->min || dv > p->max)
            return phev_fail(err, field, "must be in [%g, %g], got %g", p->min, p->max, dv);
        if (p->is_flag)
            *(int *)((char *)&o->strategy + p->offset) = dv != 0.0;
        else
            *(double *)((char *)&o->strategy + p->offset) = dv;
        o->n_strategy_params++;
        return 0;
    }
    char names[256] = "setting";
    for (const phev_strategy_param *p = phev_strategy_params(); p->name; p++)
        snprintf(names + strlen(names), sizeof names - strlen(names), ", %s", p->name);
    return phev_fail(err, field, "unknown strategy parameter (%s)", names);
}

static int parse_schedule(const char *list, phev_cli_options *o, phev_error *err) {
    int cap = 1;
    for (const char *p = list; *p; p++) cap += *p == ',';
    if (cap > PHEV_SCHEDULE_MAX)
        return phev_fail(err, "/schedule", "at most %d commands", PHEV_SCHEDULE_MAX);
    free(o->schedule);
    o->schedule = calloc((size_t)cap, sizeof(double));
    if (!o->schedule) return phev_fail(err, "/schedule", "out of memory");
    char *buf = strdup(list);
    int n = 0, rc = 0;
    for (char *save = NULL, *tok = strtok_r(buf, ",", &save); tok && !rc;
         tok = strtok_r(NULL, ",", &save))
        if (parse_double(tok, &o->schedule[n++]))
            rc = phev_fail(err, "/schedule", "command %d ('%s') is not a number", n, tok);
    free(buf);
    o->strategy.schedule = o->schedule;
    o->strategy.n_schedule = n;
    return rc;
}

static int parse_strategy_list(const char *list, phev_cli_options *o, phev_error *err) {
    char buf[256];
    if (strlen(list) >= sizeof buf) return phev_fail(err, "/strategies", "list too long");
    strcpy(buf, list);
    o->n_strategies = 0;
    for (char *save = NULL, *tok = strtok_r(buf, ",", &save); tok;
         tok = strtok_r(NULL, ",", &save)) {
        if (o->n_strategies == PHEV_CLI_MAX_STRATEGIES)
            return phev_fail(err, "/strategies", "at most %d strategies", PHEV_CLI_MAX_STRATEGIES);
        if (phev_strategy_parse(tok, &o->strategies[o->n_strategies++], err))
            return phev_fail(err, "/strategies", "unknown strategy '%s'", tok);
    }
    if (o->n_strategies == 0) return phev_fail(err, "/strategies", "no strategy given");
    return 0;
}

const phev_opt phev_cli_run_opts[] = {
    {"--vehicle", "PRESET|FILE.json", "the vehicle (`phevlife presets`; docs/json-formats.md)"},
    {"--cycle", "NAME|FILE.csv", "the day's drive cycle (time_s,speed_kmh at 1 Hz)"},
    {"--bank", "NAME|BANK.json", "a Markov cycle bank instead of --cycle"},
    {"--prices", "SET|FILE.json|k=v,..",
     "default, paper1, a file, or h2=..,battery=..,grid=..,fc=.."},
    {"--days", "N", "stop after N days (1 to 20000; default: end of life)"},
    {"--dp", "k=v,..", "decision_s, soc_points, u_points, kernel, reuse_tol, soft_weight, ..."},
    {"--threads", "N", "the optimiser's threads within one day"},
    {"--objective", "linear|quadratic", "the money objective's form"},
    {"--schedule", "u1,u2,..", "the schedule strategy: one command per decision interval"},
    {"--strategy-params", "k=v,..", "[setting=NAME,]soc_cs, u_min_cs, cs_tau_s, u_sr, ..."},
    {"--replace-at", "DELTA", "replace the pack when delta_b reaches DELTA"},
    {NULL, NULL, NULL},
};
const phev_opt phev_cli_strategy_opt[] = {
    {"--strategy", "S", "required: unmanaged, cdcs, sr, schedule, ddp or ddp_nodeg"},
    {NULL, NULL, NULL},
};
const phev_opt phev_cli_strategies_opt[] = {
    {"--strategies", "S,S,..", "the strategies, the first the baseline"},
    {NULL, NULL, NULL},
};
const phev_opt phev_cli_quiet_opt[] = {
    {"--quiet", NULL, "no progress line on standard error (there is none off a terminal)"},
    {NULL, NULL, NULL},
};

void phev_cli_init(phev_cli_options *o, int compare) {
    memset(o, 0, sizeof *o);
    o->strategy = phev_strategy_default(PHEV_STRATEGY_CDCS);
    o->objective = phev_objective_default();
    o->dp = phev_dp_params_default();
    if (compare) {
        const phev_strategy_kind def[] = {PHEV_STRATEGY_DDP, PHEV_STRATEGY_SR, PHEV_STRATEGY_CDCS,
                                          PHEV_STRATEGY_UNMANAGED};
        o->n_strategies = 4;
        memcpy(o->strategies, def, sizeof def);
    }
}

static int set_flag(phev_cli_options *o, const char *opt) {
    int *flag = !strcmp(opt, "--profile") ? &o->profile
                : !strcmp(opt, "--json")  ? &o->json
                : !strcmp(opt, "--csv")   ? &o->csv
                : !strcmp(opt, "--quiet") ? &o->quiet
                                          : NULL;
    if (!flag) return 1;
    *flag = 1;
    return 0;
}

static int replace_cycle(phev_cli_options *o, const char *val, phev_error *err) {
    if (o->has_cycle) phev_cycle_free(&o->cycle);
    o->has_cycle = 0;
    if (load_cycle(val, o, err)) return -1;
    o->has_cycle = 1;
    return 0;
}

static int replace_bank(phev_cli_options *o, const char *val, phev_error *err) {
    if (o->has_bank) phev_bank_free(&o->bank);
    o->has_bank = 0;
    if (load_bank(val, &o->bank, err)) return -1;
    o->has_bank = 1;
    return 0;
}

static int set_number_option(phev_cli_options *o, const char *opt, const char *val,
                             phev_error *err) {
    if (!strcmp(opt, "--days")) {
        if (parse_int(val, &o->days) || o->days < 1 || o->days > PHEV_MAX_DAYS)
            return phev_fail(err, "/max_days", "--days must be 1 to %d", PHEV_MAX_DAYS);
    } else if (!strcmp(opt, "--replace-at")) {
        if (parse_double(val, &o->replace_at))
            return phev_fail(err, "/replace_at", "'%s' is not a number", val);
    } else if (!strcmp(opt, "--threads")) {
        if (parse_int(val, &o->dp.threads))
            return phev_fail(err, "/dp/threads", "'%s' is not an integer", val);
    } else if (!strcmp(opt, "--objective")) {
        return phev_objective_parse(val, &o->objective.kind, err);
    } else {
        return 1;
    }
    return 0;
}

int phev_cli_option(phev_cli_options *o, const char *opt, const char *val, phev_error *err) {
    if (!set_flag(o, opt)) return 0;
    if (!val) return 1;
    if (!strcmp(opt, "--vehicle")) {
        o->vehicle_arg = val;
        return 0;
    }
    if (!strcmp(opt, "--prices")) {
        o->prices_arg = val;
        return 0;
    }
    if (!strcmp(opt, "--cycle")) return replace_cycle(o, val, err);
    if (!strcmp(opt, "--bank")) return replace_bank(o, val, err);
    if (!strcmp(opt, "--strategy")) {
        o->has_strategy = 1;
        return phev_strategy_parse(val, &o->strategy.kind, err) ? -1 : 0;
    }
    if (!strcmp(opt, "--strategies")) return parse_strategy_list(val, o, err);
    if (!strcmp(opt, "--strategy-params"))
        return parse_kv_list(val, set_strategy_param, o, "/strategy_params", err);
    if (!strcmp(opt, "--dp")) return parse_kv_list(val, set_dp, o, "/dp", err);
    if (!strcmp(opt, "--schedule")) return parse_schedule(val, o, err);
    return set_number_option(o, opt, val, err);
}

int phev_cli_finish(phev_cli_options *o, int compare, phev_error *err) {
    if (!o->vehicle_arg)
        return phev_fail(err, "/vehicle", "--vehicle PRESET|FILE.json is required");
    if (phev_vehicle_load(o->vehicle_arg, &o->vehicle, err)) return -1;
    if (!o->has_cycle && !o->has_bank)
        return phev_fail(err, "/cycle",
                         "--cycle NAME|FILE.csv or --bank NAME|FILE.json is required");
    if (o->has_cycle && o->has_bank)
        return phev_fail(err, "/bank", "give either --cycle or --bank, not both");
    if (!compare && !o->has_strategy)
        return phev_fail(err, "--strategy",
                         "required: unmanaged, cdcs, sr, schedule, ddp or ddp_nodeg");
    /* the vehicle's own price set, which key=value pairs change (a preset or a file replaces
     * it), as a run body's prices do */
    o->prices = phev_prices_default();
    if (phev_prices_load(phev_vehicle_preset_prices(o->vehicle_arg), &o->prices, err)) return -1;
    if (o->prices_arg && phev_prices_load(o->prices_arg, &o->prices, err)) return -1;
    if (o->profile && o->days != 1) return phev_fail(err, "--profile", "--profile needs --days 1");
    if (o->has_cycle) return phev_dp_check(&o->dp, o->cycle.n - 1, err);
    return phev_dp_check(&o->dp, 1, err);
}

int phev_cli_parse(const phev_cmd_doc *doc, int argc, char **argv, int compare, phev_cli_options *o,
                   phev_error *err) {
    phev_cli_init(o, compare);
    phev_args a;
    phev_args_init(&a, doc, argc, argv);
    const phev_opt *opt;
    const char *val;
    int rc;
    while ((rc = phev_args_next(&a, &opt, &val, err)) == 1) {
        int took = phev_cli_option(o, opt->name, val, err);
        if (took < 0) return -1;
        if (took) return phev_fail(err, opt->name, "not an option of phevlife %s", doc->name);
    }
    return rc < 0 ? -1 : phev_cli_finish(o, compare, err);
}

void phev_cli_options_free(phev_cli_options *o) {
    if (o->has_cycle) phev_cycle_free(&o->cycle);
    if (o->has_bank) phev_bank_free(&o->bank);
    free(o->schedule);
    free(o->cycle_csv);
    memset(o, 0, sizeof *o);
}

static json_t *cycle_json(const phev_cli_options *o) {
    if (o->cycle_csv) return json_pack("{s:s,s:s}", "name", o->cycle.name, "csv", o->cycle_csv);
    return json_pack("{s:s}", "builtin", o->cycle_builtin);
}

json_t *phev_cli_snapshot(const phev_cli_options *o, phev_strategy_kind kind, phev_error *err) {
    phev_run_params p;
    phev_run_params_init(&p);
    p.strategy = o->strategy;
    p.strategy.kind = kind;
    p.schedule = o->schedule; /* borrowed: p is not freed */
    p.objective = o->objective;
    p.dp = o->dp;
    p.max_days = o->days;
    p.replace_at = o->replace_at;
    json_t *snap = json_object(), *veh = phev_vehicle_to_json(&o->vehicle),
           *prices = phev_prices_to_json(&o->prices), *params = phev_run_params_to_json(&p),
           *source = o->has_cycle ? cycle_json(o) : phev_bank_to_json(&o->bank);
    if (!snap || !veh || !prices || !params || !source) {
        json_decref(snap), json_decref(veh), json_decref(prices), json_decref(params);
        json_decref(source);
        phev_fail(err, "/vehicle", "cannot write the run's inputs (a value that is not finite?)");
        return NULL;
    }
    json_object_set_new(snap, "format", json_string(PHEV_RUN_SNAPSHOT_FORMAT));
    json_object_set_new(snap, "vehicle", veh);
    json_object_set_new(snap, "prices", prices);
    json_object_set_new(snap, o->has_cycle ? "cycle" : "bank", source);
    json_object_update_new(snap, params);
    return snap;
}

phev_run_spec phev_cli_spec(const phev_cli_options *o, phev_strategy_kind kind) {
    phev_run_spec s;
    memset(&s, 0, sizeof s);
    s.vehicle = &o->vehicle;
    s.prices = &o->prices;
    s.cycle = o->has_cycle ? &o->cycle : NULL;
    s.bank = o->has_bank ? &o->bank : NULL;
    s.strategy = o->strategy;
    s.strategy.kind = kind;
    s.objective = o->objective;
    s.dp = o->dp;
    s.max_days = o->days;
    s.replace_at = o->replace_at;
    return s;
}
