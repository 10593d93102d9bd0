#include "fields.h"

#include <string.h>

#define DAY(name, kind, member)                                                                    \
    { name, PHEV_FIELD_##kind, offsetof(phev_day_result, member) }
#define SUM(name, kind, member)                                                                    \
    { name, PHEV_FIELD_##kind, offsetof(phev_summary, member) }

static const phev_field day_fields[] = {
    DAY("day", INT, day),
    DAY("cycle", TEXT, cycle),
    DAY("distance_km", REAL, distance_km),
    DAY("h2_kg", REAL, h2_kg),
    DAY("grid_kwh", REAL, grid_kwh),
    DAY("cost_h2", REAL, cost_h2),
    DAY("cost_battery", REAL, cost_battery),
    DAY("cost_grid", REAL, cost_grid),
    DAY("cost_fc", REAL, cost_fc),
    DAY("cost_replacement", REAL, replacement_cost),
    DAY("replaced", BOOL, replaced),
    DAY("cost_total", REAL, cost_total),
    DAY("delta_b", REAL, delta_b),
    DAY("delta_fc", REAL, delta_fc),
    DAY("d_delta_b_cyc", REAL, d_delta_b_cyc),
    DAY("d_delta_b_cal", REAL, d_delta_b_cal),
    DAY("capacity_ah", REAL, capacity_ah),
    DAY("soc_start", REAL, soc_start),
    DAY("soc_end_drive", REAL, soc_end_drive),
    DAY("soc_min", REAL, soc_min),
    DAY("soc_next", REAL, soc_next),
    DAY("phi_dod_mean", REAL, phi_dod_mean),
    DAY("fc_hours", REAL, fc_hours),
    DAY("fc_starts", INT, fc_starts),
    DAY("infeasible_s", INT, infeasible_s),
    DAY("shortfall_kwh", REAL, shortfall_kwh),
    DAY("curtailed_s", INT, curtailed_s),
    DAY("soc_floor_hit", BOOL, soc_floor_hit),
    DAY("wheel_kwh", REAL, wheel_kwh),
    DAY("battery_out_kwh", REAL, battery_out_kwh),
    DAY("battery_in_kwh", REAL, battery_in_kwh),
    DAY("fc_bus_kwh", REAL, fc_bus_kwh),
    DAY("stored_kwh", REAL, stored_kwh),
    DAY("charge_s", REAL, charge_s),
    DAY("charge_complete", BOOL, charge_complete),
    DAY("objective", REAL, objective),
    DAY("dp_gap", REAL, dp_gap),
    DAY("compute_ms", REAL, compute_ms),
    {NULL, PHEV_FIELD_REAL, 0},
};

static const phev_field summary_fields[] = {
    SUM("days", INT, days),
    SUM("eol_reason", NAME, eol_reason),
    SUM("distance_km", REAL, distance_km),
    SUM("h2_kg", REAL, h2_kg),
    SUM("grid_kwh", REAL, grid_kwh),
    SUM("cost_h2", REAL, cost_h2),
    SUM("cost_battery", REAL, cost_battery),
    SUM("cost_grid", REAL, cost_grid),
    SUM("cost_fc", REAL, cost_fc),
    SUM("cost_replacement", REAL, cost_replacement),
    SUM("cost_total", REAL, cost_total),
    SUM("fc_hours", REAL, fc_hours),
    SUM("fc_starts", LONG, fc_starts),
    SUM("infeasible_s", LONG, infeasible_s),
    SUM("infeasible_days", INT, infeasible_days),
    SUM("replacements", INT, replacements),
    SUM("delta_b", REAL, delta_b),
    SUM("delta_fc", REAL, delta_fc),
    SUM("compute_ms", REAL, compute_ms),
    {NULL, PHEV_FIELD_REAL, 0},
};

const phev_field *phev_day_fields(void) {
    return day_fields;
}

const phev_field *phev_summary_fields(void) {
    return summary_fields;
}

int phev_field_is_number(const phev_field *f) {
    return f->kind == PHEV_FIELD_REAL || f->kind == PHEV_FIELD_INT || f->kind == PHEV_FIELD_LONG ||
           f->kind == PHEV_FIELD_BOOL;
}

double phev_field_get(const void *record, const phev_field *f) {
    const char *at = (const char *)record + f->offset;
    switch (f->kind) {
    case PHEV_FIELD_REAL:
        return *(const double *)at;
    case PHEV_FIELD_INT:
    case PHEV_FIELD_BOOL:
        return *(const int *)at;
    case PHEV_FIELD_LONG:
        return (double)*(const long *)at;
    case PHEV_FIELD_TEXT:
    case PHEV_FIELD_NAME:
        break;
    }
    return 0.0;
}

void phev_field_set(void *record, const phev_field *f, double v) {
    char *at = (char *)record + f->offset;
    switch (f->kind) {
    case PHEV_FIELD_REAL:
        memcpy(at, &v, sizeof v);
        break;
    case PHEV_FIELD_INT:
    case PHEV_FIELD_BOOL: {
        int i = (int)v;
        memcpy(at, &i, sizeof i);
        break;
    }
    case PHEV_FIELD_LONG: {
        long l = (long)v;
        memcpy(at, &l, sizeof l);
        break;
    }
    case PHEV_FIELD_TEXT:
    case PHEV_FIELD_NAME:
        break;
    }
}
