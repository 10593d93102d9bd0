#include "bank_params_json.h"

#include <stddef.h>
#include <string.h>

#include "json_write.h"
#include "json_read.h"

static const char *const own_keys[] = {
    "count",         "target_km",    "seed",       "speed_bin_kmh",
    "accel_bin_ms2", "max_attempts", "tolerances", NULL};

typedef struct {
    const char *name;
    size_t offset;
} tol_field;

static const tol_field tol_fields[] = {
    {"mean_speed_rel", offsetof(phev_bank_tolerances, mean_speed_rel)},
    {"max_speed_rel", offsetof(phev_bank_tolerances, max_speed_rel)},
    {"rms_accel_rel", offsetof(phev_bank_tolerances, rms_accel_rel)},
    {"idle_fraction_abs", offsetof(phev_bank_tolerances, idle_fraction_abs)},
    {"pke_rel", offsetof(phev_bank_tolerances, pke_rel)},
    {"freq_distance_max", offsetof(phev_bank_tolerances, freq_distance_max)},
};
#define N_TOLS (sizeof tol_fields / sizeof tol_fields[0])

static double *tol_at(phev_bank_tolerances *t, const tol_field *f) {
    return (double *)((char *)t + f->offset);
}

static int check_keys(const json_t *obj, const char *const *extra, phev_error *err) {
    return phev_jread_known_keys2(obj, "", own_keys, extra, err);
}

static int read_tolerances(const json_t *j, phev_bank_tolerances *t, phev_error *err) {
    const char *keys[N_TOLS + 1];
    for (size_t i = 0; i < N_TOLS; i++) keys[i] = tol_fields[i].name;
    keys[N_TOLS] = NULL;
    if (phev_jread_object(j, "/tolerances", err) ||
        phev_jread_known_keys(j, "/tolerances", keys, err))
        return -1;
    for (size_t i = 0; i < N_TOLS; i++) {
        const json_t *v = json_object_get(j, tol_fields[i].name);
        char ptr[PHEV_POINTER_MAX];
        phev_pointer_join(ptr, "/tolerances", tol_fields[i].name);
        if (v && phev_jread_number(v, ptr, 0.0, 1e6, tol_at(t, &tol_fields[i]), err)) return -1;
    }
    return 0;
}

int phev_bank_params_from_json(const json_t *obj, const char *const *extra_keys,
                               phev_bank_params *p, phev_error *err) {
    if (phev_jread_object(obj, "", err) || check_keys(obj, extra_keys, err)) return -1;
    const json_t *v;
    long long x;
    if ((v = json_object_get(obj, "count"))) {
        if (phev_jread_int(v, "/count", 1, PHEV_BANK_MAX_COUNT, &x, err)) return -1;
        p->count = (int)x;
    }
    if ((v = json_object_get(obj, "target_km"))) {
        if (phev_jread_number(v, "/target_km", 0.0, PHEV_BANK_MAX_TARGET_KM, &p->target_km, err))
            return -1;
        if (p->target_km <= 0.0) return phev_fail(err, "/target_km", "must be greater than 0");
    }
    if ((v = json_object_get(obj, "seed"))) {
        if (phev_jread_int(v, "/seed", 0, (long long)PHEV_BANK_SEED_MAX, &x, err)) return -1;
        p->seed = (uint64_t)x;
    }
    if ((v = json_object_get(obj, "speed_bin_kmh")) &&
        phev_jread_number(v, "/speed_bin_kmh", 0.01, 100.0, &p->speed_bin_kmh, err))
        return -1;
    if ((v = json_object_get(obj, "accel_bin_ms2")) &&
        phev_jread_number(v, "/accel_bin_ms2", 0.001, 10.0, &p->accel_bin_ms2, err))
        return -1;
    if ((v = json_object_get(obj, "max_attempts"))) {
        if (phev_jread_int(v, "/max_attempts", 1, PHEV_BANK_MAX_ATTEMPTS, &x, err)) return -1;
        p->max_attempts = (int)x;
    }
    if ((v = json_object_get(obj, "tolerances")) && read_tolerances(v, &p->tol, err)) return -1;
    return 0;
}

json_t *phev_bank_params_to_json(const phev_bank_params *p) {
    json_t *o = json_object(), *t = json_object();
    if (!o || !t) {
        json_decref(o);
        json_decref(t);
        return NULL;
    }
    json_object_set_new(o, "count", json_integer(p->count));
    json_object_set_new(o, "target_km", phev_json_number(p->target_km));
    json_object_set_new(o, "seed", json_integer((json_int_t)p->seed));
    json_object_set_new(o, "speed_bin_kmh", phev_json_number(p->speed_bin_kmh));
    json_object_set_new(o, "accel_bin_ms2", phev_json_number(p->accel_bin_ms2));
    json_object_set_new(o, "max_attempts", json_integer(p->max_attempts));
    phev_bank_tolerances tol = p->tol;
    for (size_t i = 0; i < N_TOLS; i++)
        json_object_set_new(t, tol_fields[i].name, phev_json_number(*tol_at(&tol, &tol_fields[i])));
    json_object_set_new(o, "tolerances", t);
    return o;
}
