#include "day_json.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fields.h"

static json_t *array_of(const double *v, int n) {
    json_t *a = json_array();
    for (int i = 0; i < n; i++) json_array_append_new(a, phev_json_number(v[i]));
    return a;
}

static json_t *profile_to_json(const phev_profile *p) {
    json_t *o = json_object();
    json_object_set_new(o, "step_s", json_integer(p->step_s));
    json_object_set_new(o, "t_s", array_of(p->t_s, p->n));
    json_object_set_new(o, "u", array_of(p->u, p->n));
    json_object_set_new(o, "soc", array_of(p->soc, p->n));
    json_object_set_new(o, "p_batt_w", array_of(p->p_batt_w, p->n));
    json_object_set_new(o, "p_fc_w", array_of(p->p_fc_w, p->n));
    return o;
}

static json_t *field_to_json(const void *record, const phev_field *f) {
    const char *at = (const char *)record + f->offset;
    switch (f->kind) {
    case PHEV_FIELD_REAL:
        return phev_json_number(phev_field_get(record, f));
    case PHEV_FIELD_INT:
    case PHEV_FIELD_LONG:
        return json_integer((json_int_t)phev_field_get(record, f));
    case PHEV_FIELD_BOOL:
        return json_boolean(phev_field_get(record, f) != 0.0);
    case PHEV_FIELD_TEXT:
        return json_string(at);
    case PHEV_FIELD_NAME:
        return phev_json_string_or_null(*(const char *const *)at);
    }
    return json_null();
}

static void fields_to_json(json_t *o, const void *record, const phev_field *fields) {
    for (const phev_field *f = fields; f->name; f++)
        json_object_set_new(o, f->name, field_to_json(record, f));
}

json_t *phev_day_to_json(const phev_day_result *d, const phev_profile *profile) {
    json_t *o = json_object();
    fields_to_json(o, d, phev_day_fields());
    if (profile) json_object_set_new(o, "profile", profile_to_json(profile));
    return o;
}

json_t *phev_summary_to_json(const phev_summary *s, const char *strategy) {
    json_t *o = json_object();
    json_object_set_new(o, "strategy", json_string(strategy));
    fields_to_json(o, s, phev_summary_fields());
    return o;
}

static void fields_from_json(const json_t *j, void *record, const phev_field *fields) {
    for (const phev_field *f = fields; f->name; f++) {
        const json_t *v = json_object_get(j, f->name);
        char *at = (char *)record + f->offset;
        if (phev_field_is_number(f))
            phev_field_set(record, f,
                           json_is_null(v)   ? NAN
                           : json_is_true(v) ? 1.0
                                             : json_number_value(v));
        else if (f->kind == PHEV_FIELD_TEXT && json_is_string(v))
            snprintf(at, PHEV_CYCLE_NAME_MAX, "%s", json_string_value(v));
        else if (f->kind == PHEV_FIELD_NAME)
            *(const char **)at =
                json_is_string(v) ? phev_run_end_reason_named(json_string_value(v)) : NULL;
    }
}

void phev_day_from_json(const json_t *j, phev_day_result *out) {
    memset(out, 0, sizeof *out);
    fields_from_json(j, out, phev_day_fields());
}

void phev_summary_from_json(const json_t *j, phev_summary *out) {
    memset(out, 0, sizeof *out);
    fields_from_json(j, out, phev_summary_fields());
}

json_t *phev_compare_ratios_to_json(const double r[PHEV_COMPARE_COSTS]) {
    json_t *o = json_object();
    for (int i = 0; i < PHEV_COMPARE_COSTS; i++)
        json_object_set_new(o, phev_compare_cost_keys[i], phev_json_number(r[i]));
    return o;
}
