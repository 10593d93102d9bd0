#include "sweep_json.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "json_write.h"
#include "json_read.h"
#include "strategy.h"

static const char *const sweep_keys[] = {"strategies", "axes", "horizon", "bounds", NULL};
static const char *const replace_keys[] = {"thresholds", "horizon_days", NULL};

const char *const *phev_sweep_params_keys(void) {
    return sweep_keys;
}

const char *const *phev_replace_params_keys(void) {
    return replace_keys;
}

/* A list of numbers or {"start", "stop", "step"} (stop included), as the CLI's start:stop:step. */
static int read_values(const json_t *j, const char *ptr, int max_n, double **out, int *n,
                       phev_error *err) {
    *out = NULL;
    *n = 0;
    if (json_is_array(j)) {
        if (phev_jread_numbers(j, ptr, (size_t)max_n, -1e300, 1e300, out, n, err)) return -1;
        if (*n == 0) {
            free(*out);
            *out = NULL;
            return phev_fail(err, ptr, "needs at least one value");
        }
        return 0;
    }
    if (!json_is_object(j))
        return phev_fail(err, ptr, "must be an array or {\"start\", \"stop\", \"step\"}, got %s",
                         phev_json_type_name(j));
    static const char *const range_keys[] = {"start", "stop", "step", NULL};
    if (phev_jread_known_keys(j, ptr, range_keys, err)) return -1;
    double v[3];
    for (int i = 0; i < 3; i++) {
        char p[PHEV_POINTER_MAX];
        snprintf(p, sizeof p, "%s/%s", ptr, range_keys[i]);
        const json_t *m = json_object_get(j, range_keys[i]);
        if (!m) return phev_fail(err, p, "is required");
        if (phev_jread_number(m, p, -1e300, 1e300, &v[i], err)) return -1;
    }
    if (!(v[2] > 0.0) || v[1] < v[0])
        return phev_fail(err, ptr, "a range needs start <= stop and step > 0");
    double count = floor((v[1] - v[0]) / v[2] + 1e-9) + 1;
    if (count > max_n) return phev_fail(err, ptr, "%.0f values exceed %d", count, max_n);
    *out = malloc((size_t)count * sizeof(double));
    if (!*out) return phev_fail(err, ptr, "out of memory");
    for (int i = 0; i < (int)count; i++) (*out)[i] = v[0] + i * v[2];
    *n = (int)count;
    return 0;
}

static json_t *numbers(const double *v, int n) {
    json_t *a = json_array();
    for (int i = 0; i < n; i++) json_array_append_new(a, json_real(v[i]));
    return a;
}

static int read_strategies(const json_t *j, phev_sweep_params *p, phev_error *err) {
    if (!j) return phev_fail(err, "/strategies", "is required");
    if (!json_is_array(j))
        return phev_fail(err, "/strategies", "must be an array, got %s", phev_json_type_name(j));
    size_t n = json_array_size(j);
    if (n < 1 || n > PHEV_SWEEP_MAX_STRATEGIES)
        return phev_fail(err, "/strategies", "needs 1 to %d strategies, got %zu",
                         PHEV_SWEEP_MAX_STRATEGIES, n);
    for (size_t i = 0; i < n; i++) {
        char ptr[PHEV_POINTER_MAX], name[32];
        phev_pointer_index(ptr, "/strategies", i);
        if (phev_jread_string(json_array_get(j, i), ptr, 1, 31, name, err)) return -1;
        if (phev_strategy_parse(name, &p->strategies[i], err)) {
            snprintf(err->field, sizeof err->field, "%s", ptr);
            return -1;
        }
        for (size_t k = 0; k < i; k++)
            if (p->strategies[k] == p->strategies[i])
                return phev_fail(err, ptr, "strategy '%s' given twice", name);
    }
    p->n_strategies = (int)n;
    return 0;
}

static int read_axes(const json_t *j, phev_sweep_params *p, phev_error *err) {
    if (!j) return phev_fail(err, "/axes", "is required");
    if (!json_is_object(j))
        return phev_fail(err, "/axes", "must be an object, got %s", phev_json_type_name(j));
    if (json_object_size(j) > PHEV_SWEEP_MAX_AXES)
        return phev_fail(err, "/axes", "at most %d axes", PHEV_SWEEP_MAX_AXES);
    const char *key;
    const json_t *v;
    json_object_foreach((json_t *)j, key, v) {
        char ptr[PHEV_POINTER_MAX];
        snprintf(ptr, sizeof ptr, "/axes/%s", key);
        int a = p->n_axes;
        if (phev_axis_parse(key, &p->kind[a], err)) {
            snprintf(err->field, sizeof err->field, "%s", ptr);
            return -1;
        }
        if (read_values(v, ptr, PHEV_SWEEP_MAX_POINTS, &p->values[a], &p->n[a], err)) return -1;
        p->n_axes++;
    }
    return 0;
}

static int read_bounds(const json_t *j, phev_sweep_params *p, phev_error *err) {
    p->ratio_lo = 50;
    p->ratio_hi = 5000;
    if (!j || json_is_null(j)) return 0;
    static const char *const keys[] = {"ratio_lo", "ratio_hi", NULL};
    if (phev_jread_object(j, "/bounds", err) || phev_jread_known_keys(j, "/bounds", keys, err))
        return -1;
    const json_t *lo = json_object_get(j, "ratio_lo"), *hi = json_object_get(j, "ratio_hi");
    if (lo && phev_jread_number(lo, "/bounds/ratio_lo", 1e-9, 1e12, &p->ratio_lo, err)) return -1;
    if (hi && phev_jread_number(hi, "/bounds/ratio_hi", 1e-9, 1e12, &p->ratio_hi, err)) return -1;
    if (!(p->ratio_hi > p->ratio_lo))
        return phev_fail(err, "/bounds", "needs 0 < ratio_lo < ratio_hi (pack:H2 price ratio)");
    p->bounds = 1;
    return 0;
}

int phev_sweep_params_from_json(const json_t *body, phev_sweep_params *p, phev_error *err) {
    memset(p, 0, sizeof *p);
    p->horizon = PHEV_HORIZON_DAY;
    if (read_strategies(json_object_get(body, "strategies"), p, err) ||
        read_axes(json_object_get(body, "axes"), p, err) ||
        read_bounds(json_object_get(body, "bounds"), p, err))
        return -1;
    const json_t *h = json_object_get(body, "horizon");
    if (h) {
        char name[16];
        if (phev_jread_string(h, "/horizon", 1, 15, name, err)) return -1;
        if (phev_horizon_parse(name, &p->horizon, err)) return -1;
    }
    return 0;
}

json_t *phev_sweep_strategies_to_json(const phev_sweep_params *p) {
    json_t *a = json_array();
    for (int i = 0; i < p->n_strategies; i++)
        json_array_append_new(a, json_string(phev_strategy_name(p->strategies[i])));
    return a;
}

json_t *phev_sweep_params_to_json(const phev_sweep_params *p) {
    json_t *o = json_object(), *axes = json_object();
    for (int a = 0; a < p->n_axes; a++)
        json_object_set_new(axes, phev_axis_name(p->kind[a]), numbers(p->values[a], p->n[a]));
    json_object_set_new(o, "strategies", phev_sweep_strategies_to_json(p));
    json_object_set_new(o, "axes", axes);
    json_object_set_new(o, "horizon", json_string(phev_horizon_name(p->horizon)));
    if (p->bounds) {
        json_t *b = json_object();
        json_object_set_new(b, "ratio_lo", json_real(p->ratio_lo));
        json_object_set_new(b, "ratio_hi", json_real(p->ratio_hi));
        json_object_set_new(o, "bounds", b);
    } else {
        json_object_set_new(o, "bounds", json_null());
    }
    return o;
}

json_t *phev_sweep_axes_to_json(const phev_sweep_params *p) {
    json_t *axes = json_array();
    for (int a = 0; a < p->n_axes; a++) {
        json_t *named = json_object();
        json_object_set_new(named, "name", json_string(phev_axis_name(p->kind[a])));
        json_object_set_new(named, "values", numbers(p->values[a], p->n[a]));
        json_array_append_new(axes, named);
    }
    return axes;
}

void phev_sweep_params_free(phev_sweep_params *p) {
    for (int a = 0; a < PHEV_SWEEP_MAX_AXES; a++) free(p->values[a]);
    memset(p, 0, sizeof *p);
}

void phev_sweep_params_apply(const phev_sweep_params *p, phev_sweep_spec *s) {
    s->n_axes = p->n_axes;
    for (int a = 0; a < p->n_axes; a++) {
        s->axes[a].kind = p->kind[a];
        s->axes[a].n = p->n[a];
        s->axes[a].values = p->values[a];
    }
    s->n_strategies = p->n_strategies;
    memcpy(s->strategies, p->strategies, sizeof s->strategies);
    s->horizon = p->horizon;
}

/* The fields and their order of `phevlife sweep --out` (cli/sweep_cmd.c). */
json_t *phev_sweep_cell_to_json(const phev_sweep_spec *s, const phev_sweep_cell *c) {
    json_t *o = json_object();
    json_object_set_new(o, "index", json_integer(c->index));
    json_object_set_new(o, "strategy", json_string(phev_strategy_name(s->strategies[c->strategy])));
    for (int a = 0; a < s->n_axes; a++)
        json_object_set_new(o, phev_axis_name(s->axes[a].kind), json_real(c->value[a]));
    json_object_set_new(o, "days", json_integer(c->days));
    json_object_set_new(o, "eol_reason", c->eol_reason ? json_string(c->eol_reason) : json_null());
    const struct {
        const char *k;
        double v;
    } nums[] = {{"cost_total", c->cost_total},
                {"cost_h2", c->cost_h2},
                {"cost_battery", c->cost_battery},
                {"cost_grid", c->cost_grid},
                {"cost_fc", c->cost_fc},
                {"h2_kg", c->h2_kg},
                {"grid_kwh", c->grid_kwh},
                {"delta_b", c->delta_b},
                {"delta_fc", c->delta_fc},
                {"life_days", c->life_days},
                {"soc_end_drive", c->soc_end_drive},
                {"soc_min", c->soc_min},
                {"battery_net_kwh", c->battery_net_kwh},
                {"fc_hours", c->fc_hours}};
    for (size_t i = 0; i < sizeof nums / sizeof nums[0]; i++)
        json_object_set_new(o, nums[i].k, phev_json_number(nums[i].v));
    json_object_set_new(o, "fc_starts", json_integer(c->fc_starts));
    json_object_set_new(o, "infeasible_s", json_integer(c->infeasible_s));
    return o;
}

json_t *phev_ratio_bounds_to_json(const phev_ratio_bounds *b) {
    json_t *o = json_object();
    json_object_set_new(o, "grid_per_kwh", json_real(b->grid_per_kwh));
    json_object_set_new(o, "ratio_first_fc", phev_json_number(b->ratio_first_fc));
    json_object_set_new(o, "ratio_no_discharge", phev_json_number(b->ratio_no_discharge));
    json_object_set_new(o, "evaluations", json_integer(b->evaluations));
    return o;
}

int phev_replace_params_from_json(const json_t *body, phev_replace_params *p, phev_error *err) {
    memset(p, 0, sizeof *p);
    const json_t *t = json_object_get(body, "thresholds");
    if (t) {
        if (read_values(t, "/thresholds", PHEV_REPLACE_MAX_THRESHOLDS, &p->thresholds, &p->n, err))
            return -1;
    } else {
        json_t *def = json_pack("{s:f,s:f,s:f}", "start", 0.5, "stop", 0.95, "step", 0.05);
        int rc = read_values(def, "/thresholds", PHEV_REPLACE_MAX_THRESHOLDS, &p->thresholds, &p->n,
                             err);
        json_decref(def);
        if (rc) return -1;
    }
    int bad;
    if (phev_replace_check(p->thresholds, p->n, &bad, err)) {
        /* a listed value is named by its own pointer */
        if (json_is_array(t)) phev_pointer_index(err->field, "/thresholds", (size_t)bad);
        return -1;
    }
    const json_t *h = json_object_get(body, "horizon_days");
    if (h) {
        long long v;
        if (phev_jread_int(h, "/horizon_days", 0, PHEV_MAX_DAYS, &v, err)) return -1;
        p->horizon_days = (int)v;
    }
    return 0;
}

json_t *phev_replace_params_to_json(const phev_replace_params *p) {
    json_t *o = json_object();
    json_object_set_new(o, "thresholds", numbers(p->thresholds, p->n));
    json_object_set_new(o, "horizon_days", json_integer(p->horizon_days));
    return o;
}

void phev_replace_params_free(phev_replace_params *p) {
    free(p->thresholds);
    memset(p, 0, sizeof *p);
}

json_t *phev_replace_row_to_json(const phev_replace_row *r) {
    json_t *o = json_object();
    json_object_set_new(o, "threshold", json_real(r->threshold));
    json_object_set_new(o, "days", json_integer(r->days));
    json_object_set_new(o, "replacements", json_integer(r->replacements));
    const struct {
        const char *k;
        double v;
    } nums[] = {{"cost_h2", r->cost_h2},
                {"cost_battery", r->cost_battery},
                {"cost_grid", r->cost_grid},
                {"cost_fc", r->cost_fc},
                {"cost_forfeit", r->cost_forfeit},
                {"total_with_forfeit", r->total_with_forfeit},
                {"total_without_forfeit", r->total_without_forfeit}};
    for (size_t i = 0; i < sizeof nums / sizeof nums[0]; i++)
        json_object_set_new(o, nums[i].k, phev_json_number(nums[i].v));
    return o;
}
