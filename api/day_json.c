#include "day_json.h"

#include <math.h>

json_t *phev_json_number(double v) {
    return isfinite(v) ? json_real(v) : json_null();
}

static void set_num(json_t *o, const char *key, double v) {
    json_object_set_new(o, key, phev_json_number(v));
}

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

json_t *phev_day_to_json(const phev_day_result *d, const phev_profile *profile) {
    json_t *o = json_object();
    json_object_set_new(o, "day", json_integer(d->day));
    json_object_set_new(o, "cycle", json_string(d->cycle));
    set_num(o, "distance_km", d->distance_km);
    set_num(o, "h2_kg", d->h2_kg);
    set_num(o, "grid_kwh", d->grid_kwh);
    set_num(o, "cost_h2", d->cost_h2);
    set_num(o, "cost_battery", d->cost_battery);
    set_num(o, "cost_grid", d->cost_grid);
    set_num(o, "cost_fc", d->cost_fc);
    set_num(o, "cost_replacement", d->replacement_cost);
    json_object_set_new(o, "replaced", json_boolean(d->replaced));
    set_num(o, "cost_total", d->cost_total);
    set_num(o, "delta_b", d->delta_b);
    set_num(o, "delta_fc", d->delta_fc);
    set_num(o, "d_delta_b_cyc", d->d_delta_b_cyc);
    set_num(o, "d_delta_b_cal", d->d_delta_b_cal);
    set_num(o, "capacity_ah", d->capacity_ah);
    set_num(o, "soc_start", d->soc_start);
    set_num(o, "soc_end_drive", d->soc_end_drive);
    set_num(o, "soc_min", d->soc_min);
    set_num(o, "soc_next", d->soc_next);
    set_num(o, "phi_dod_mean", d->phi_dod_mean);
    set_num(o, "fc_hours", d->fc_hours);
    json_object_set_new(o, "fc_starts", json_integer(d->fc_starts));
    json_object_set_new(o, "infeasible_s", json_integer(d->infeasible_s));
    set_num(o, "shortfall_kwh", d->shortfall_kwh);
    json_object_set_new(o, "curtailed_s", json_integer(d->curtailed_s));
    json_object_set_new(o, "soc_floor_hit", json_boolean(d->soc_floor_hit));
    set_num(o, "wheel_kwh", d->wheel_kwh);
    set_num(o, "battery_out_kwh", d->battery_out_kwh);
    set_num(o, "battery_in_kwh", d->battery_in_kwh);
    set_num(o, "fc_bus_kwh", d->fc_bus_kwh);
    set_num(o, "stored_kwh", d->stored_kwh);
    set_num(o, "charge_s", d->charge_s);
    json_object_set_new(o, "charge_complete", json_boolean(d->charge_complete));
    set_num(o, "objective", d->objective);
    set_num(o, "dp_gap", d->dp_gap);
    set_num(o, "compute_ms", d->compute_ms);
    if (profile) json_object_set_new(o, "profile", profile_to_json(profile));
    return o;
}

json_t *phev_summary_to_json(const phev_summary *s, const char *strategy) {
    json_t *o = json_object();
    json_object_set_new(o, "strategy", json_string(strategy));
    json_object_set_new(o, "days", json_integer(s->days));
    json_object_set_new(o, "eol_reason", s->eol_reason ? json_string(s->eol_reason) : json_null());
    set_num(o, "distance_km", s->distance_km);
    set_num(o, "h2_kg", s->h2_kg);
    set_num(o, "grid_kwh", s->grid_kwh);
    set_num(o, "cost_h2", s->cost_h2);
    set_num(o, "cost_battery", s->cost_battery);
    set_num(o, "cost_grid", s->cost_grid);
    set_num(o, "cost_fc", s->cost_fc);
    set_num(o, "cost_replacement", s->cost_replacement);
    set_num(o, "cost_total", s->cost_total);
    set_num(o, "fc_hours", s->fc_hours);
    json_object_set_new(o, "fc_starts", json_integer(s->fc_starts));
    json_object_set_new(o, "infeasible_s", json_integer(s->infeasible_s));
    json_object_set_new(o, "infeasible_days", json_integer(s->infeasible_days));
    json_object_set_new(o, "replacements", json_integer(s->replacements));
    set_num(o, "delta_b", s->delta_b);
    set_num(o, "delta_fc", s->delta_fc);
    set_num(o, "compute_ms", s->compute_ms);
    return o;
}
