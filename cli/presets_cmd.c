/* `phevlife presets`: what is built in, and any preset as a JSON starting point. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bank.h"
#include "commands.h"
#include "cycle.h"
#include "range.h"
#include "strategy.h"
#include "vehicle.h"
#include "vehicle_json.h"
#include "wear_curves.h"

static const char *const price_sets[] = {"default", "paper1", NULL};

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
    char *s = json_dumps(j, JSON_REAL_PRECISION(17) | JSON_INDENT(2));
    puts(s);
    free(s);
    json_decref(j);
    return 0;
}

int phev_cmd_presets(int argc, char **argv) {
    if (argc == 0) {
        list_all();
        return 0;
    }
    if (argc == 2 && !strcmp(argv[0], "--show")) return show(argv[1]);
    if (argc == 1 && !strcmp(argv[0], "--strategy-params")) return show_strategy_params();
    return phev_cli_bad_input(argv[0], "usage: phevlife presets [--show NAME | --strategy-params]");
}

/* `phevlife range --vehicle V [--cycle C] [--soc-stop S]`: all-electric range on the repeated
 * cycle (default UDDS, stopping at the soft SOC floor). */
int phev_cmd_range(int argc, char **argv) {
    const char *vehicle = NULL, *cycle = "udds";
    double soc_stop = -1.0;
    for (int i = 0; i + 1 < argc; i += 2) {
        if (!strcmp(argv[i], "--vehicle"))
            vehicle = argv[i + 1];
        else if (!strcmp(argv[i], "--cycle"))
            cycle = argv[i + 1];
        else if (!strcmp(argv[i], "--soc-stop")) {
            char *end;
            soc_stop = strtod(argv[i + 1], &end);
            if (end == argv[i + 1] || *end) return phev_cli_bad_input("/soc_stop", "not a number");
        } else
            return phev_cli_bad_input(argv[i], "unknown option");
    }
    if (argc % 2) return phev_cli_bad_input(argv[argc - 1], "needs a value");
    if (!vehicle) return phev_cli_bad_input("/vehicle", "--vehicle PRESET|FILE.json is required");
    phev_vehicle v;
    phev_cycle c;
    phev_error err;
    if (phev_vehicle_load(vehicle, &v, &err) || phev_cycle_builtin(cycle, &c, &err))
        return phev_cli_bad_input(err.field, err.message);
    if (soc_stop < 0.0) soc_stop = v.battery.soc_min;
    phev_range_result r;
    int rc = phev_electric_range(&v, &c, soc_stop, &r, &err);
    phev_cycle_free(&c);
    if (rc) return phev_cli_bad_input(err.field, err.message);
    printf("{\"vehicle\": \"%s\", \"cycle\": \"%s\", \"soc_stop\": %.17g, \"range_km\": %.17g, "
           "\"battery_kwh\": %.17g, \"soc_end\": %.17g, \"repetitions\": %d, \"stopped_by\": "
           "\"%s\"}\n",
           v.name, cycle, soc_stop, r.distance_km, r.battery_kwh, r.soc_end, r.repetitions,
           r.stopped_by);
    return 0;
}
