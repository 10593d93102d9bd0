#include "exact_json.h"

#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "json_read.h"

/* A member of a structure: reals are doubles, integers ints or longs. */
typedef enum { F_REAL, F_INT, F_LONG } field_type;
typedef struct {
    const char *name;
    field_type type;
    size_t offset;
} field;

#define REAL(T, m)                                                                                 \
    { #m, F_REAL, offsetof(T, m) }
#define INT(T, m)                                                                                  \
    { #m, F_INT, offsetof(T, m) }
#define LONG(T, m)                                                                                 \
    { #m, F_LONG, offsetof(T, m) }

static const field cell_fields[] = {
    LONG(phev_sweep_cell, index),        INT(phev_sweep_cell, strategy),
    INT(phev_sweep_cell, days),          REAL(phev_sweep_cell, cost_total),
    REAL(phev_sweep_cell, cost_h2),      REAL(phev_sweep_cell, cost_battery),
    REAL(phev_sweep_cell, cost_grid),    REAL(phev_sweep_cell, cost_fc),
    REAL(phev_sweep_cell, h2_kg),        REAL(phev_sweep_cell, grid_kwh),
    REAL(phev_sweep_cell, delta_b),      REAL(phev_sweep_cell, delta_fc),
    REAL(phev_sweep_cell, life_days),    REAL(phev_sweep_cell, soc_end_drive),
    REAL(phev_sweep_cell, soc_min),      REAL(phev_sweep_cell, battery_net_kwh),
    REAL(phev_sweep_cell, fc_hours),     LONG(phev_sweep_cell, fc_starts),
    LONG(phev_sweep_cell, infeasible_s),
};

static const field row_fields[] = {
    REAL(phev_replace_row, threshold),
    INT(phev_replace_row, days),
    INT(phev_replace_row, replacements),
    REAL(phev_replace_row, cost_h2),
    REAL(phev_replace_row, cost_battery),
    REAL(phev_replace_row, cost_grid),
    REAL(phev_replace_row, cost_fc),
    REAL(phev_replace_row, cost_forfeit),
    REAL(phev_replace_row, total_with_forfeit),
    REAL(phev_replace_row, total_without_forfeit),
};

static const field bounds_fields[] = {
    REAL(phev_ratio_bounds, grid_per_kwh),
    REAL(phev_ratio_bounds, ratio_first_fc),
    REAL(phev_ratio_bounds, ratio_no_discharge),
    INT(phev_ratio_bounds, evaluations),
};

#define N_FIELDS(a) (sizeof(a) / sizeof(a)[0])

/* The end-of-life reasons phev_run_end_reason names. */
static const char *const eol_names[] = {"battery", "fuelcell", "max_days"};

static json_t *exact_real(double v) {
    if (isfinite(v)) return json_real(v);
    /* the sign of a NaN too: printf shows it ("-nan"), so a CSV would differ without it */
    if (isnan(v)) return json_string(signbit(v) ? "-nan" : "nan");
    return json_string(v > 0 ? "inf" : "-inf");
}

static int read_exact_real(const json_t *j, const char *ptr, double *v, phev_error *err) {
    if (json_is_real(j) || json_is_integer(j)) {
        *v = json_number_value(j);
        return 0;
    }
    const char *s = json_string_value(j);
    if (s && !strcmp(s, "inf"))
        *v = INFINITY;
    else if (s && !strcmp(s, "-inf"))
        *v = -INFINITY;
    else if (s && !strcmp(s, "nan"))
        *v = NAN;
    else if (s && !strcmp(s, "-nan"))
        *v = -NAN;
    else
        return phev_fail(err, ptr,
                         "must be a number, \"inf\", \"-inf\", \"nan\" or \"-nan\", got %s",
                         phev_json_type_name(j));
    return 0;
}

static void put_fields(json_t *o, const void *base, const field *f, size_t n) {
    for (size_t i = 0; i < n; i++) {
        const char *at = (const char *)base + f[i].offset;
        json_t *v = f[i].type == F_REAL  ? exact_real(*(const double *)at)
                    : f[i].type == F_INT ? json_integer(*(const int *)at)
                                         : json_integer(*(const long *)at);
        json_object_set_new(o, f[i].name, v);
    }
}

static int get_fields(const json_t *o, const char *ptr, void *base, const field *f, size_t n,
                      phev_error *err) {
    for (size_t i = 0; i < n; i++) {
        char p[PHEV_POINTER_MAX];
        phev_pointer_join(p, ptr, f[i].name);
        const json_t *v = json_object_get(o, f[i].name);
        if (!v) return phev_fail(err, p, "is missing");
        char *at = (char *)base + f[i].offset;
        long long x;
        if (f[i].type == F_REAL) {
            if (read_exact_real(v, p, (double *)at, err)) return -1;
        } else if (f[i].type == F_INT) {
            if (phev_jread_int(v, p, -2147483647LL, 2147483647LL, &x, err)) return -1;
            *(int *)at = (int)x;
        } else {
            if (phev_jread_int(v, p, -(1LL << 53), 1LL << 53, &x, err)) return -1;
            *(long *)at = (long)x;
        }
    }
    return 0;
}

/* The member names: the fields and `extra`, NULL-terminated, in keys[cap]. */
static const char *const *names_of(const field *f, size_t n, const char *const *extra,
                                   const char **keys, size_t cap) {
    size_t k = 0;
    for (size_t i = 0; i < n && k + 1 < cap; i++) keys[k++] = f[i].name;
    for (; extra && *extra && k + 1 < cap; extra++) keys[k++] = *extra;
    keys[k] = NULL;
    return keys;
}

static int check_members(const json_t *j, const char *ptr, const field *f, size_t n,
                         const char *const *extra, phev_error *err) {
    const char *keys[32];
    if (phev_jread_object(j, ptr, err)) return -1;
    return phev_jread_known_keys(j, ptr, names_of(f, n, extra, keys, 32), err);
}

json_t *phev_cell_to_exact_json(const phev_sweep_spec *s, const phev_sweep_cell *c) {
    json_t *o = json_object(), *values = json_array();
    for (int a = 0; a < s->n_axes; a++) json_array_append_new(values, exact_real(c->value[a]));
    put_fields(o, c, cell_fields, N_FIELDS(cell_fields));
    json_object_set_new(o, "values", values);
    json_object_set_new(o, "eol_reason", c->eol_reason ? json_string(c->eol_reason) : json_null());
    return o;
}

static int read_eol(const json_t *j, const char *ptr, const char **out, phev_error *err) {
    char p[PHEV_POINTER_MAX];
    phev_pointer_join(p, ptr, "eol_reason");
    *out = NULL;
    if (!j) return phev_fail(err, p, "is missing");
    if (json_is_null(j)) return 0;
    for (size_t i = 0; i < N_FIELDS(eol_names); i++)
        if (json_is_string(j) && !strcmp(json_string_value(j), eol_names[i])) {
            *out = eol_names[i];
            return 0;
        }
    return phev_fail(err, p, "must be null, \"battery\", \"fuelcell\" or \"max_days\"");
}

int phev_cell_from_exact_json(const json_t *j, const phev_sweep_spec *s, const char *ptr,
                              phev_sweep_cell *c, phev_error *err) {
    static const char *const extra[] = {"values", "eol_reason", NULL};
    memset(c, 0, sizeof *c);
    if (check_members(j, ptr, cell_fields, N_FIELDS(cell_fields), extra, err) ||
        get_fields(j, ptr, c, cell_fields, N_FIELDS(cell_fields), err) ||
        read_eol(json_object_get(j, "eol_reason"), ptr, &c->eol_reason, err))
        return -1;
    char p[PHEV_POINTER_MAX];
    phev_pointer_join(p, ptr, "strategy");
    if (c->strategy < 0 || c->strategy >= s->n_strategies)
        return phev_fail(err, p, "strategy %d is not one of the sweep's %d", c->strategy,
                         s->n_strategies);
    phev_pointer_join(p, ptr, "values");
    const json_t *values = json_object_get(j, "values");
    if (!json_is_array(values) || json_array_size(values) != (size_t)s->n_axes)
        return phev_fail(err, p, "must be an array of %d values (one per axis)", s->n_axes);
    for (int a = 0; a < s->n_axes; a++) {
        char pa[PHEV_POINTER_MAX];
        phev_pointer_index(pa, p, (size_t)a);
        if (read_exact_real(json_array_get(values, (size_t)a), pa, &c->value[a], err)) return -1;
    }
    return 0;
}

json_t *phev_row_to_exact_json(const phev_replace_row *r) {
    json_t *o = json_object();
    put_fields(o, r, row_fields, N_FIELDS(row_fields));
    return o;
}

int phev_row_from_exact_json(const json_t *j, const char *ptr, phev_replace_row *r,
                             phev_error *err) {
    memset(r, 0, sizeof *r);
    return check_members(j, ptr, row_fields, N_FIELDS(row_fields), NULL, err) ||
                   get_fields(j, ptr, r, row_fields, N_FIELDS(row_fields), err)
               ? -1
               : 0;
}

json_t *phev_bounds_to_exact_json(const phev_ratio_bounds *b) {
    json_t *o = json_object();
    put_fields(o, b, bounds_fields, N_FIELDS(bounds_fields));
    return o;
}

int phev_bounds_from_exact_json(const json_t *j, const char *ptr, phev_ratio_bounds *b,
                                phev_error *err) {
    memset(b, 0, sizeof *b);
    return check_members(j, ptr, bounds_fields, N_FIELDS(bounds_fields), NULL, err) ||
                   get_fields(j, ptr, b, bounds_fields, N_FIELDS(bounds_fields), err)
               ? -1
               : 0;
}
