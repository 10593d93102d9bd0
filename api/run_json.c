#include "run_json.h"

#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include "cycle_json.h"
#include "json_write.h"
#include "json_read.h"
#include "vehicle_json.h"

static const char *const param_keys[] = {"strategy",   "strategy_params", "schedule",
                                         "dp",         "objective",       "max_days",
                                         "replace_at", "profile_days",    NULL};

const char *const *phev_run_params_keys(void) {
    return param_keys;
}

static const char *const dp_keys[] = {"decision_s",   "soc_points",   "u_points",
                                      "soc_grid_min", "soc_grid_max", "threads",
                                      "soft_weight",  "soft_width",   NULL};

static double *real_at(phev_strategy *s, const phev_strategy_param *f) {
    return (double *)((char *)s + f->offset);
}

void phev_run_params_init(phev_run_params *p) {
    memset(p, 0, sizeof *p);
    p->strategy = phev_strategy_default(PHEV_STRATEGY_CDCS);
    p->objective = phev_objective_default();
    p->dp = phev_dp_params_default();
}

void phev_run_params_free(phev_run_params *p) {
    free(p->schedule);
    p->schedule = NULL;
    p->strategy.schedule = NULL;
    p->strategy.n_schedule = 0;
}

/* The keys of strategy_params: "setting" and the names of the shared parameter table. */
static int strategy_param_keys(const char **keys, int cap) {
    int n = 0;
    keys[n++] = "setting";
    for (const phev_strategy_param *p = phev_strategy_params(); p->name && n < cap - 1; p++)
        keys[n++] = p->name;
    keys[n] = NULL;
    return n;
}

/* A flag reads as a boolean or as 0/1 (the CLI's fallback_cs=1). */
static int read_flag(const json_t *v, const char *ptr, int *out, phev_error *err) {
    if (!json_is_number(v)) return phev_jread_bool(v, ptr, out, err);
    long long x;
    if (phev_jread_int(v, ptr, 0, 1, &x, err)) return -1;
    *out = (int)x;
    return 0;
}

/* The named setting first, then the values given over it. Ranges here are the table's sanity
 * bounds; the engine's own checks (strategy_check, dp_check) then apply the model's rules and
 * name the same pointers. */
static int read_strategy_params(const json_t *j, phev_strategy *s, phev_error *err) {
    const char *keys[32];
    strategy_param_keys(keys, 32);
    if (phev_jread_object(j, "/strategy_params", err) ||
        phev_jread_known_keys(j, "/strategy_params", keys, err))
        return -1;
    const json_t *setting = json_object_get(j, "setting");
    if (setting) {
        char name[32];
        if (phev_jread_string(setting, "/strategy_params/setting", 1, sizeof name - 1, name, err) ||
            phev_strategy_apply_setting(name, s, err))
            return -1;
    }
    for (const phev_strategy_param *p = phev_strategy_params(); p->name; p++) {
        const json_t *v = json_object_get(j, p->name);
        char ptr[PHEV_POINTER_MAX];
        phev_pointer_join(ptr, "/strategy_params", p->name);
        if (!v) continue;
        if (p->is_flag ? read_flag(v, ptr, (int *)((char *)s + p->offset), err)
                       : phev_jread_number(v, ptr, p->min, p->max, real_at(s, p), err))
            return -1;
    }
    return 0;
}

static int read_int_member(const json_t *obj, const char *key, const char *base, long long min,
                           long long max, int *out, phev_error *err) {
    const json_t *v = json_object_get(obj, key);
    if (!v) return 0;
    char ptr[PHEV_POINTER_MAX];
    phev_pointer_join(ptr, base, key);
    long long x;
    if (phev_jread_int(v, ptr, min, max, &x, err)) return -1;
    *out = (int)x;
    return 0;
}

/* A real member that may be null (NAN); `lo_open` makes the lower bound exclusive. */
static int read_real_member(const json_t *obj, const char *key, const char *base, double min,
                            double max, int nullable, int lo_open, double *out, phev_error *err) {
    const json_t *v = json_object_get(obj, key);
    if (!v) return 0;
    char ptr[PHEV_POINTER_MAX];
    phev_pointer_join(ptr, base, key);
    if (nullable && json_is_null(v)) {
        *out = NAN;
        return 0;
    }
    if (phev_jread_number(v, ptr, min, max, out, err)) return -1;
    if (lo_open && *out <= min) return phev_fail(err, ptr, "must be greater than %g", min);
    return 0;
}

static int read_dp(const json_t *j, phev_run_params *p, phev_error *err) {
    if (phev_jread_object(j, "/dp", err) || phev_jread_known_keys(j, "/dp", dp_keys, err) ||
        read_int_member(j, "decision_s", "/dp", PHEV_DP_MIN_DECISION_S, PHEV_DP_MAX_DECISION_S,
                        &p->dp.decision_s, err) ||
        read_int_member(j, "soc_points", "/dp", PHEV_DP_MIN_SOC_POINTS, PHEV_DP_MAX_SOC_POINTS,
                        &p->dp.soc_points, err) ||
        read_int_member(j, "u_points", "/dp", PHEV_DP_MIN_U_POINTS, PHEV_DP_MAX_U_POINTS,
                        &p->dp.u_points, err) ||
        read_int_member(j, "threads", "/dp", 1, PHEV_DP_MAX_THREADS, &p->dp.threads, err) ||
        read_real_member(j, "soc_grid_min", "/dp", 0.0, 1.0, 1, 0, &p->dp.soc_grid_min, err) ||
        read_real_member(j, "soc_grid_max", "/dp", 0.0, 1.0, 1, 0, &p->dp.soc_grid_max, err) ||
        read_real_member(j, "soft_weight", "/dp", 0.0, 1e6, 0, 0, &p->objective.soft_weight, err) ||
        read_real_member(j, "soft_width", "/dp", 0.0, 1.0, 0, 1, &p->objective.soft_width, err))
        return -1;
    p->strategy.decision_s = p->dp.decision_s; /* as the CLI's --dp decision_s= */
    return 0;
}

static int read_objective(const json_t *j, phev_objective *o, phev_error *err) {
    char name[16];
    if (phev_jread_string(j, "/objective", 1, sizeof name - 1, name, err)) return -1;
    return phev_objective_parse(name, &o->kind, err);
}

static int read_schedule(const json_t *j, phev_run_params *p, phev_error *err) {
    double *u;
    int n;
    if (phev_jread_numbers(j, "/schedule", PHEV_SCHEDULE_MAX, 0.0, 1.0, &u, &n, err)) return -1;
    free(p->schedule);
    p->schedule = u;
    p->strategy.schedule = u;
    p->strategy.n_schedule = n;
    return 0;
}

static int read_profile_days(const json_t *j, phev_run_params *p, phev_error *err) {
    if (!json_is_array(j))
        return phev_fail(err, "/profile_days", "must be an array of day numbers");
    if (json_array_size(j) > PHEV_RUN_MAX_PROFILE_DAYS)
        return phev_fail(err, "/profile_days", "at most %d days, got %zu",
                         PHEV_RUN_MAX_PROFILE_DAYS, json_array_size(j));
    p->n_profile_days = 0;
    for (size_t i = 0; i < json_array_size(j); i++) {
        char ptr[PHEV_POINTER_MAX];
        phev_pointer_index(ptr, "/profile_days", i);
        long long d;
        if (phev_jread_int(json_array_get(j, i), ptr, 1, PHEV_MAX_DAYS, &d, err)) return -1;
        p->profile_days[p->n_profile_days++] = (int)d;
    }
    return 0;
}

static int read_strategy(const json_t *j, phev_strategy *s, phev_error *err) {
    char name[32];
    if (phev_jread_string(j, "/strategy", 1, sizeof name - 1, name, err)) return -1;
    return phev_strategy_parse(name, &s->kind, err);
}

int phev_run_params_from_json(const json_t *obj, phev_run_params *p, phev_error *err) {
    const json_t *v;
    if ((v = json_object_get(obj, "strategy")) && read_strategy(v, &p->strategy, err)) return -1;
    if ((v = json_object_get(obj, "strategy_params")) && read_strategy_params(v, &p->strategy, err))
        return -1;
    if ((v = json_object_get(obj, "dp")) && read_dp(v, p, err)) return -1;
    if ((v = json_object_get(obj, "schedule")) && read_schedule(v, p, err)) return -1;
    if ((v = json_object_get(obj, "objective")) && read_objective(v, &p->objective, err)) return -1;
    if (read_int_member(obj, "max_days", "", 0, PHEV_MAX_DAYS, &p->max_days, err) ||
        read_real_member(obj, "replace_at", "", 0.0, 1.0, 0, 0, &p->replace_at, err))
        return -1;
    if ((v = json_object_get(obj, "profile_days")) && read_profile_days(v, p, err)) return -1;
    if (p->strategy.kind == PHEV_STRATEGY_SCHEDULE && !p->schedule)
        return phev_fail(err, "/schedule", "the schedule strategy needs \"schedule\": [u1, ...]");
    return phev_strategy_check(&p->strategy, err);
}

static json_t *reals_json(const double *v, int n) {
    json_t *a = json_array();
    for (int i = 0; a && i < n; i++) json_array_append_new(a, phev_json_number(v[i]));
    return a;
}

json_t *phev_run_params_to_json(const phev_run_params *p) {
    json_t *o = json_object(), *sp = json_object(), *dp = json_object(), *pd = json_array();
    if (!o || !sp || !dp || !pd) {
        json_decref(o), json_decref(sp), json_decref(dp), json_decref(pd);
        return NULL;
    }
    json_object_set_new(o, "strategy", json_string(phev_strategy_name(p->strategy.kind)));
    phev_strategy s = p->strategy;
    for (const phev_strategy_param *f = phev_strategy_params(); f->name; f++)
        json_object_set_new(sp, f->name,
                            f->is_flag ? json_boolean(*(int *)((char *)&s + f->offset))
                                       : phev_json_number(*real_at(&s, f)));
    json_object_set_new(o, "strategy_params", sp);
    if (p->schedule)
        json_object_set_new(o, "schedule", reals_json(p->schedule, p->strategy.n_schedule));
    json_object_set_new(dp, "decision_s", json_integer(p->dp.decision_s));
    json_object_set_new(dp, "soc_points", json_integer(p->dp.soc_points));
    json_object_set_new(dp, "u_points", json_integer(p->dp.u_points));
    json_object_set_new(dp, "soc_grid_min", phev_json_number(p->dp.soc_grid_min));
    json_object_set_new(dp, "soc_grid_max", phev_json_number(p->dp.soc_grid_max));
    json_object_set_new(dp, "threads", json_integer(p->dp.threads));
    json_object_set_new(dp, "soft_weight", phev_json_number(p->objective.soft_weight));
    json_object_set_new(dp, "soft_width", phev_json_number(p->objective.soft_width));
    json_object_set_new(o, "dp", dp);
    json_object_set_new(o, "objective", json_string(phev_objective_name(p->objective.kind)));
    json_object_set_new(o, "max_days", json_integer(p->max_days));
    json_object_set_new(o, "replace_at", phev_json_number(p->replace_at));
    for (int i = 0; i < p->n_profile_days; i++)
        json_array_append_new(pd, json_integer(p->profile_days[i]));
    json_object_set_new(o, "profile_days", pd);
    return o;
}

int phev_run_params_keeps_profile(const phev_run_params *p, int day) {
    if (day == 1 || day % 100 == 0) return 1;
    for (int i = 0; i < p->n_profile_days; i++)
        if (p->profile_days[i] == day) return 1;
    return 0;
}

static const char *const snapshot_extra_keys[] = {"format", "vehicle", "prices",
                                                  "cycle",  "bank",    NULL};

static int snapshot_keys(const json_t *snap, phev_error *err) {
    return phev_jread_known_keys2(snap, "", snapshot_extra_keys, param_keys, err);
}

int phev_run_inputs_from_json(const json_t *snap, phev_run_inputs *in, phev_error *err) {
    memset(in, 0, sizeof *in);
    phev_run_params_init(&in->params);
    if (phev_jread_object(snap, "", err) || snapshot_keys(snap, err)) return -1;
    const json_t *format = json_object_get(snap, "format");
    if (!json_is_string(format) || strcmp(json_string_value(format), PHEV_RUN_SNAPSHOT_FORMAT))
        return phev_fail(err, "/format", "must be \"%s\"", PHEV_RUN_SNAPSHOT_FORMAT);
    if (phev_vehicle_from_json(json_object_get(snap, "vehicle"), &in->vehicle, err) ||
        phev_prices_from_json(json_object_get(snap, "prices"), &in->prices, err))
        return -1;
    const json_t *cycle = json_object_get(snap, "cycle");
    in->bank_json = json_object_get(snap, "bank");
    if (!cycle == !in->bank_json)
        return phev_fail(err, "/cycle", "a run needs exactly one of a cycle or a bank");
    if (cycle) {
        if (phev_cycle_from_json(cycle, "/cycle", &in->cycle, err)) return -1;
        in->has_cycle = 1;
    }
    if (phev_run_params_from_json(snap, &in->params, err)) {
        phev_run_inputs_free(in);
        return -1;
    }
    return 0;
}

int phev_run_inputs_check(const phev_run_inputs *in, phev_error *err) {
    const phev_run_params *p = &in->params;
    if (phev_vehicle_check(&in->vehicle, err) || phev_prices_check(&in->prices, err) ||
        phev_strategy_check(&p->strategy, err))
        return -1;
    if (!(p->replace_at == 0.0 || (p->replace_at > 0.0 && p->replace_at <= 1.0)))
        return phev_fail(err, "/replace_at", "must be 0 (never) or in (0, 1]");
    int steps = in->has_cycle ? in->cycle.n - 1 : PHEV_CYCLE_MAX_SAMPLES - 1;
    if (in->has_cycle && p->strategy.kind == PHEV_STRATEGY_SCHEDULE) {
        int d = p->strategy.decision_s, need = (steps + d - 1) / d;
        if (p->strategy.n_schedule != need)
            return phev_fail(err, "/schedule",
                             "the drive has %d decision intervals of %d s; %d commands given", need,
                             d, p->strategy.n_schedule);
    }
    if (p->strategy.kind == PHEV_STRATEGY_DDP || p->strategy.kind == PHEV_STRATEGY_DDP_NODEG) {
        phev_dp_params dp = p->dp;
        dp.decision_s = p->strategy.decision_s;
        return phev_dp_check(&dp, steps, err);
    }
    return 0;
}

phev_run_spec phev_run_inputs_spec(const phev_run_inputs *in, const phev_bank *bank) {
    phev_run_spec s;
    memset(&s, 0, sizeof s);
    s.vehicle = &in->vehicle;
    s.prices = &in->prices;
    s.cycle = in->has_cycle ? &in->cycle : NULL;
    s.bank = in->has_cycle ? NULL : bank;
    s.strategy = in->params.strategy;
    s.objective = in->params.objective;
    s.dp = in->params.dp;
    s.max_days = in->params.max_days;
    s.replace_at = in->params.replace_at;
    return s;
}

void phev_run_inputs_free(phev_run_inputs *in) {
    if (in->has_cycle) phev_cycle_free(&in->cycle);
    in->has_cycle = 0;
    phev_run_params_free(&in->params);
}

static json_t *dp_int(const char *name, int min, int max, int def) {
    return json_pack("{s:s, s:i, s:i, s:i}", "name", name, "min", min, "max", max, "default", def);
}

json_t *phev_dp_schema_json(void) {
    phev_dp_params d = phev_dp_params_default();
    json_t *params = json_array();
    json_array_append_new(
        params, dp_int("decision_s", PHEV_DP_MIN_DECISION_S, PHEV_DP_MAX_DECISION_S, d.decision_s));
    json_array_append_new(
        params, dp_int("soc_points", PHEV_DP_MIN_SOC_POINTS, PHEV_DP_MAX_SOC_POINTS, d.soc_points));
    json_array_append_new(
        params, dp_int("u_points", PHEV_DP_MIN_U_POINTS, PHEV_DP_MAX_U_POINTS, d.u_points));
    json_array_append_new(params, dp_int("threads", 1, PHEV_DP_MAX_THREADS, d.threads));
    return json_pack("{s:o, s:i, s:f}", "params", params, "max_cells", PHEV_DP_MAX_CELLS,
                     "max_state_seconds", PHEV_DP_MAX_STATE_SECONDS);
}
