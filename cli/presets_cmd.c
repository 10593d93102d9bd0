/* `phevlife presets`: what is built in, and any preset as a JSON starting point. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "args.h"
#include "bank.h"
#include "commands.h"
#include "cycle.h"
#include "range.h"
#include "strategy.h"
#include "vehicle.h"
#include "vehicle_json.h"
#include "wear_curves.h"

static const char *const price_sets[] = {"default", "paper1", NULL};

static const phev_opt presets_opts[] = {
    {"--show", "NAME", "a vehicle preset or price set as a complete JSON file to start from"},
    {"--strategy-params", NULL, "the strategy parameters and settings as JSON"},
    {NULL, NULL, NULL},
};
static const phev_opt_group presets_groups[] = {
    {"options", presets_opts},
    {"help", phev_help_opts},
    {NULL, NULL},
};
const phev_cmd_doc phev_doc_presets = {
    "presets", "[--show NAME | --strategy-params]",
    "What is built in: vehicles, price sets, cycles, banks, wear curves and strategy settings.\n"
    "--show prints each number in the fewest digits that read back to the same double.\n",
    NULL, presets_groups};

static const phev_opt range_opts[] = {
    {"--vehicle", "PRESET|FILE.json", "the vehicle"},
    {"--cycle", "NAME", "the cycle repeated (default udds)"},
    {"--soc-stop", "S", "the SOC to stop at (default the vehicle's soft floor)"},
    {NULL, NULL, NULL},
};
static const phev_opt_group range_groups[] = {
    {"options", range_opts},
    {"help", phev_help_opts},
    {NULL, NULL},
};
const phev_cmd_doc phev_doc_range = {
    "range", "--vehicle V [--cycle udds] [--soc-stop S]",
    "All-electric range on the repeated cycle, as one JSON object.\n", NULL, range_groups};

/* The fewest significant digits (15, 16 or 17) that read back to exactly v: 0.287, not
 * 0.28699999999999998. A whole number keeps a ".0", as jansson writes reals. */
static void shortest_real(char *buf, size_t n, double v) {
    for (int digits = 15; digits <= 17; digits++) {
        snprintf(buf, n, "%.*g", digits, v);
        if (strtod(buf, NULL) == v) break;
    }
    if (!strpbrk(buf, ".eEn")) snprintf(buf + strlen(buf), n - strlen(buf), ".0");
}

static void indent(int depth) {
    printf("%*s", 2 * depth, "");
}

/* JSON indented by 2, reals at their shortest round trip; strings, integers and the rest as
 * jansson writes them. */
static void print_shortest(json_t *j, int depth) {
    const char *key;
    json_t *v;
    size_t i, n = json_is_object(j) ? json_object_size(j) : json_array_size(j);
    if (json_is_real(j)) {
        char buf[40];
        shortest_real(buf, sizeof buf, json_real_value(j));
        fputs(buf, stdout);
    } else if ((json_is_object(j) || json_is_array(j)) && n == 0) {
        fputs(json_is_object(j) ? "{}" : "[]", stdout);
    } else if (json_is_object(j)) {
        puts("{");
        i = 0;
        json_object_foreach(j, key, v) {
            json_t *name = json_string(key);
            char *text = json_dumps(name, JSON_ENCODE_ANY);
            indent(depth + 1);
            printf("%s: ", text);
            free(text);
            json_decref(name);
            print_shortest(v, depth + 1);
            puts(++i < n ? "," : "");
        }
        indent(depth);
        putchar('}');
    } else if (json_is_array(j)) {
        puts("[");
        json_array_foreach(j, i, v) {
            indent(depth + 1);
            print_shortest(v, depth + 1);
            puts(i + 1 < n ? "," : "");
        }
        indent(depth);
        putchar(']');
    } else {
        char *text = json_dumps(j, JSON_ENCODE_ANY);
        fputs(text, stdout);
        free(text);
    }
}

static void list_all(void) {
    printf("vehicles:\n");
    for (const char *const *n = phev_vehicle_preset_names(); *n; n++)
        printf("  %-14s %s\n", *n, phev_vehicle_preset_description(*n));
    printf("prices:\n");
    printf("  %-14s H2 2.88 /kg, battery 500 /kWh, grid 0.11 /kWh, fuel cell 55 /kW (CAD, papers "
           "2-3)\n",
           "default");
    printf("  %-14s the same with grid 0.10 /kWh (paper 1)\n", "paper1");
    printf("cycles:\n");
    for (const char *const *n = phev_cycle_builtin_names(); *n; n++) {
        phev_cycle c;
        phev_error err;
        if (phev_cycle_builtin(*n, &c, &err)) continue;
        printf("  %-14s %7.2f km %6d s driving %6.0f s parked  %s\n", *n,
               phev_cycle_distance_m(&c) / 1000.0, c.n - 1, phev_cycle_pause_s(&c),
               phev_cycle_builtin_description(*n));
        phev_cycle_free(&c);
    }
    printf("banks:\n");
    for (const char *const *n = phev_bank_preset_names(); *n; n++)
        printf("  %-14s Markov bank (see `phevlife bank --show %s`)\n", *n, *n);
    printf("wear curves (battery.cycle_life / battery.storage_soc_stress by name):\n");
    for (const phev_wear_curve_info *c = phev_wear_curves(); c->name; c++)
        printf("  %-18s %-18s %s\n", c->name, c->field, c->source);
    printf("strategy settings (--strategy-params setting=NAME):\n");
    for (const phev_strategy_setting_info *s = phev_strategy_settings(); s->name; s++)
        printf("  %-14s %s\n", s->name, s->doc);
}

/* The strategy parameters and settings as JSON (server/gen_openapi.py reads it). */
static int show_strategy_params(void) {
    phev_strategy d = phev_strategy_default(PHEV_STRATEGY_CDCS);
    json_t *params = json_array(), *settings = json_array();
    for (const phev_strategy_param *p = phev_strategy_params(); p->name; p++) {
        const char *at = (const char *)&d + p->offset;
        json_array_append_new(
            params,
            json_pack("{s:s, s:s, s:f, s:f, s:o, s:s}", "name", p->name, "type",
                      p->is_flag ? "flag" : "number", "min", p->min, "max", p->max, "default",
                      p->is_flag ? json_boolean(*(const int *)at) : json_real(*(const double *)at),
                      "doc", p->doc));
    }
    for (const phev_strategy_setting_info *s = phev_strategy_settings(); s->name; s++)
        json_array_append_new(settings, json_pack("{s:s, s:s}", "name", s->name, "doc", s->doc));
    json_t *j = json_pack("{s:o, s:o}", "params", params, "settings", settings);
    char *text = json_dumps(j, JSON_REAL_PRECISION(17) | JSON_COMPACT);
    puts(text);
    free(text);
    json_decref(j);
    return 0;
}

static int in_list(const char *const *list, const char *name) {
    for (; *list; list++)
        if (!strcmp(*list, name)) return 1;
    return 0;
}

static int show(const char *name) {
    json_t *j = NULL;
    phev_error err;
    if (in_list(phev_vehicle_preset_names(), name)) {
        phev_vehicle v;
        if (phev_vehicle_preset(name, &v, &err)) return phev_cli_bad_input(err.field, err.message);
        j = phev_vehicle_to_json(&v);
    } else if (in_list(price_sets, name)) {
        phev_prices p = phev_prices_default();
        if (phev_prices_load(name, &p, &err)) return phev_cli_bad_input(err.field, err.message);
        j = phev_prices_to_json(&p);
    } else {
        return phev_cli_bad_input("--show",
                                  "not a vehicle or price preset (see `phevlife presets`)");
    }
    print_shortest(j, 0);
    putchar('\n');
    json_decref(j);
    return 0;
}

int phev_cmd_presets(int argc, char **argv) {
    phev_args a;
    phev_args_init(&a, &phev_doc_presets, argc, argv);
    const phev_opt *opt;
    const char *val, *name = NULL;
    int params = 0, rc;
    phev_error err;
    while ((rc = phev_args_next(&a, &opt, &val, &err)) == 1) {
        if (!strcmp(opt->name, "--show"))
            name = val;
        else
            params = 1;
    }
    if (rc < 0) return phev_cli_bad_input(err.field, err.message);
    if (name && params)
        return phev_cli_bad_input("--show", "give --show NAME or --strategy-params, not both");
    if (name) return show(name);
    if (params) return show_strategy_params();
    list_all();
    return 0;
}

/* `phevlife range --vehicle V [--cycle C] [--soc-stop S]`: all-electric range on the repeated
 * cycle (default UDDS, stopping at the soft SOC floor). */
int phev_cmd_range(int argc, char **argv) {
    const char *vehicle = NULL, *cycle = "udds";
    double soc_stop = -1.0;
    phev_args a;
    phev_args_init(&a, &phev_doc_range, argc, argv);
    const phev_opt *opt;
    const char *val;
    int rc;
    phev_error err;
    while ((rc = phev_args_next(&a, &opt, &val, &err)) == 1) {
        if (!strcmp(opt->name, "--vehicle"))
            vehicle = val;
        else if (!strcmp(opt->name, "--cycle"))
            cycle = val;
        else {
            char *end;
            soc_stop = strtod(val, &end);
            if (end == val || *end) return phev_cli_bad_input("/soc_stop", "not a number");
        }
    }
    if (rc < 0) return phev_cli_bad_input(err.field, err.message);
    if (!vehicle) return phev_cli_bad_input("/vehicle", "--vehicle PRESET|FILE.json is required");
    phev_vehicle v;
    phev_cycle c;
    if (phev_vehicle_load(vehicle, &v, &err) || phev_cycle_builtin(cycle, &c, &err))
        return phev_cli_bad_input(err.field, err.message);
    if (soc_stop < 0.0) soc_stop = v.battery.soc_min;
    phev_range_result r;
    rc = phev_electric_range(&v, &c, soc_stop, &r, &err);
    phev_cycle_free(&c);
    if (rc) return phev_cli_bad_input(err.field, err.message);
    printf("{\"vehicle\": \"%s\", \"cycle\": \"%s\", \"soc_stop\": %.17g, \"range_km\": %.17g, "
           "\"battery_kwh\": %.17g, \"soc_end\": %.17g, \"repetitions\": %d, \"stopped_by\": "
           "\"%s\"}\n",
           v.name, cycle, soc_stop, r.distance_km, r.battery_kwh, r.soc_end, r.repetitions,
           r.stopped_by);
    return 0;
}
