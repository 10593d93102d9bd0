#include "cycle_json.h"

#include <stdlib.h>
#include <string.h>

#include "json_write.h"
#include "json_read.h"

/* m/s back to km/h by dividing by the factor the engine multiplied with (cycle.c), which returns
 * the uploaded km/h exactly far more often than multiplying by 3.6. */
static double kmh(double ms) {
    return ms / (1.0 / 3.6);
}

static const char *const builtin_keys[] = {"builtin", NULL};
static const char *const trace_keys[] = {"name", "speed_kmh", NULL};
static const char *const csv_keys[] = {"name", "csv", NULL};

static int read_builtin(const json_t *j, const char *ptr, phev_cycle *out, phev_error *err) {
    char p[PHEV_POINTER_MAX], name[PHEV_CYCLE_NAME_MAX];
    phev_pointer_join(p, ptr, "builtin");
    if (phev_jread_known_keys(j, ptr, builtin_keys, err) ||
        phev_jread_string(json_object_get(j, "builtin"), p, 1, sizeof name - 1, name, err))
        return -1;
    if (phev_cycle_builtin(name, out, err)) {
        /* the engine names "/cycle"; the pointer of this member is more precise */
        snprintf(err->field, sizeof err->field, "%s", p);
        return -1;
    }
    return 0;
}

static int read_name(const json_t *j, const char *ptr, char name[PHEV_CYCLE_NAME_MAX],
                     phev_error *err) {
    char p[PHEV_POINTER_MAX];
    phev_pointer_join(p, ptr, "name");
    const json_t *v = json_object_get(j, "name");
    if (!v) return phev_fail(err, p, "missing field 'name'");
    return phev_jread_string(v, p, 1, PHEV_CYCLE_NAME_MAX - 1, name, err);
}

static int read_trace(const json_t *j, const char *ptr, phev_cycle *out, phev_error *err) {
    char p[PHEV_POINTER_MAX], name[PHEV_CYCLE_NAME_MAX];
    if (phev_jread_known_keys(j, ptr, trace_keys, err) || read_name(j, ptr, name, err)) return -1;
    phev_pointer_join(p, ptr, "speed_kmh");
    double *kmh;
    int n;
    if (phev_jread_numbers(json_object_get(j, "speed_kmh"), p, PHEV_CYCLE_MAX_SAMPLES, 0.0,
                           PHEV_CYCLE_MAX_KMH, &kmh, &n, err))
        return -1;
    int rc = phev_cycle_from_kmh(kmh, n, name, p, out, err);
    free(kmh);
    return rc;
}

static int read_csv(const json_t *j, const char *ptr, phev_cycle *out, phev_error *err) {
    char p[PHEV_POINTER_MAX], name[PHEV_CYCLE_NAME_MAX];
    if (phev_jread_known_keys(j, ptr, csv_keys, err) || read_name(j, ptr, name, err)) return -1;
    phev_pointer_join(p, ptr, "csv");
    const json_t *csv = json_object_get(j, "csv");
    if (!json_is_string(csv) || strlen(json_string_value(csv)) != json_string_length(csv))
        return phev_fail(err, p, "must be CSV text");
    if (phev_cycle_from_csv(json_string_value(csv), name, out, err)) {
        snprintf(err->field, sizeof err->field, "%s", p);
        return -1;
    }
    return 0;
}

int phev_cycle_from_json(const json_t *j, const char *ptr, phev_cycle *out, phev_error *err) {
    memset(out, 0, sizeof *out);
    if (phev_jread_object(j, ptr, err)) return -1;
    if (json_object_get(j, "builtin")) return read_builtin(j, ptr, out, err);
    if (json_object_get(j, "csv")) return read_csv(j, ptr, out, err);
    if (json_object_get(j, "speed_kmh")) return read_trace(j, ptr, out, err);
    char p[PHEV_POINTER_MAX];
    phev_pointer_join(p, ptr, "speed_kmh");
    return phev_fail(err, p,
                     "missing field 'speed_kmh' (a cycle is {name, speed_kmh: [...]} at 1 Hz)");
}

json_t *phev_cycle_info_json(const phev_cycle *c) {
    double dist_m = phev_cycle_distance_m(c);
    double driving_s = c->n - 1;
    json_t *o = json_object();
    if (!o) return NULL;
    json_object_set_new(o, "name", json_string(c->name));
    json_object_set_new(o, "samples", json_integer(c->n));
    json_object_set_new(o, "driving_s", json_integer(c->n - 1));
    json_object_set_new(o, "parked_s", phev_json_number(phev_cycle_pause_s(c)));
    json_object_set_new(o, "n_pauses", json_integer(c->n_pauses));
    json_object_set_new(o, "distance_km", phev_json_number(dist_m / 1000.0));
    json_object_set_new(o, "max_speed_kmh", phev_json_number(kmh(phev_cycle_max_speed_ms(c))));
    json_object_set_new(o, "mean_speed_kmh",
                        phev_json_number(driving_s > 0 ? kmh(dist_m / driving_s) : 0.0));
    return o;
}

json_t *phev_cycle_speeds_json(const phev_cycle *c) {
    json_t *a = json_array();
    for (int i = 0; a && i < c->n; i++)
        json_array_append_new(a, phev_json_number(kmh(c->speed_ms[i])));
    return a;
}

json_t *phev_cycle_pauses_json(const phev_cycle *c) {
    json_t *a = json_array();
    for (int i = 0; a && i < c->n_pauses; i++) {
        json_t *p = json_object();
        json_object_set_new(p, "at", json_integer(c->pauses[i].at));
        json_object_set_new(p, "duration_s", phev_json_number(c->pauses[i].duration_s));
        json_array_append_new(a, p);
    }
    return a;
}
