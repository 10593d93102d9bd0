#include "bank_json.h"
#include "json_write.h"
#include "json_read.h"

#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#define POINTER_MAX PHEV_POINTER_MAX
#define MS_TO_KMH 3.6

typedef struct {
    const char *name;
    size_t offset;
} double_field;

#define STAT(f)                                                                                    \
    { #f, offsetof(phev_cycle_stats, f) }
static const double_field stat_fields[] = {
    STAT(mean_speed_kmh), STAT(max_speed_kmh), STAT(rms_accel_ms2), STAT(idle_fraction),
    STAT(pke_ms2),        STAT(freq_distance), STAT(distance_km),   STAT(duration_s),
};
#undef STAT
#define N_STATS (sizeof stat_fields / sizeof stat_fields[0])

#define TOL(f)                                                                                     \
    { #f, offsetof(phev_bank_tolerances, f) }
static const double_field tol_fields[] = {
    TOL(mean_speed_rel),    TOL(max_speed_rel), TOL(rms_accel_rel),
    TOL(idle_fraction_abs), TOL(pke_rel),       TOL(freq_distance_max),
};
#undef TOL
#define N_TOLS (sizeof tol_fields / sizeof tol_fields[0])

static const char *const root_keys[] = {"format",        "name",
                                        "seed_name",     "seed_speed_kmh",
                                        "count",         "target_km",
                                        "seed",          "speed_bin_kmh",
                                        "accel_bin_ms2", "max_attempts",
                                        "tolerances",    "attempts",
                                        "stats",         NULL};
static const char *const stats_keys[] = {"rejections", "seed", "mean", "cycles", NULL};

static double get_double(const void *base, const double_field *f) {
    return *(const double *)((const char *)base + f->offset);
}

static void set_double(void *base, const double_field *f, double v) {
    *(double *)((char *)base + f->offset) = v;
}

/* ------------------------------------------------------------------------------------------ */
/* Writing                                                                                    */

/* Adds key: value to obj, remembering a failure (value NULL: out of memory) in *ok. */
static void put(json_t *obj, const char *key, json_t *value, int *ok) {
    if (!value || json_object_set_new(obj, key, value)) *ok = 0;
}

static void push(json_t *arr, json_t *value, int *ok) {
    if (!value || json_array_append_new(arr, value)) *ok = 0;
}

static json_t *doubles_json(const void *base, const double_field *fields, size_t n, int *ok) {
    json_t *obj = json_object();
    if (!obj) *ok = 0;
    for (size_t i = 0; obj && i < n; i++)
        put(obj, fields[i].name, json_real(get_double(base, &fields[i])), ok);
    return obj;
}

json_t *phev_cycle_stats_to_json(const phev_cycle_stats *s) {
    json_t *o = json_object();
    for (size_t i = 0; o && i < N_STATS; i++)
        json_object_set_new(o, stat_fields[i].name,
                            phev_json_number(get_double(s, &stat_fields[i])));
    return o;
}

static json_t *cycle_columns_json(const phev_bank *b, int *ok) {
    json_t *cols = json_object();
    if (!cols) *ok = 0;
    for (size_t f = 0; cols && f < N_STATS; f++) {
        json_t *col = json_array();
        for (int i = 0; col && i < b->params.count; i++)
            push(col, json_real(get_double(&b->stats[i], &stat_fields[f])), ok);
        put(cols, stat_fields[f].name, col, ok);
    }
    return cols;
}

static json_t *stats_json(const phev_bank *b, int *ok) {
    json_t *st = json_object();
    if (!st) {
        *ok = 0;
        return NULL;
    }
    put(st, "rejections", json_integer(b->rejections), ok);
    put(st, "seed", doubles_json(&b->seed_stats, stat_fields, N_STATS, ok), ok);
    put(st, "mean", doubles_json(&b->mean_stats, stat_fields, N_STATS, ok), ok);
    put(st, "cycles", cycle_columns_json(b, ok), ok);
    return st;
}

json_t *phev_bank_to_json(const phev_bank *b) {
    const phev_bank_params *p = &b->params;
    const phev_cycle *seed = &p->seed_cycle;
    int ok = 1;
    json_t *root = json_object();
    if (!root) return NULL;
    put(root, "format", json_string(PHEV_BANK_JSON_FORMAT), &ok);
    put(root, "name", json_string(b->name), &ok);
    put(root, "seed_name", json_string(seed->name), &ok);
    json_t *speeds = json_array();
    /* v * 3.6 is exactly the km/h value the bank's seed was made from (bank.c). */
    for (int k = 0; speeds && k < seed->n; k++)
        push(speeds, json_real(seed->speed_ms[k] * MS_TO_KMH), &ok);
    put(root, "seed_speed_kmh", speeds, &ok);
    put(root, "count", json_integer(p->count), &ok);
    put(root, "target_km", json_real(p->target_km), &ok);
    put(root, "seed", json_integer((json_int_t)p->seed), &ok);
    put(root, "speed_bin_kmh", json_real(p->speed_bin_kmh), &ok);
    put(root, "accel_bin_ms2", json_real(p->accel_bin_ms2), &ok);
    put(root, "max_attempts", json_integer(p->max_attempts), &ok);
    put(root, "tolerances", doubles_json(&p->tol, tol_fields, N_TOLS, &ok), &ok);
    json_t *attempts = json_array();
    for (int i = 0; attempts && i < p->count; i++)
        push(attempts, json_integer(b->attempts[i]), &ok);
    put(root, "attempts", attempts, &ok);
    put(root, "stats", stats_json(b, &ok), &ok);
    if (!ok) {
        json_decref(root);
        return NULL;
    }
    return root;
}

/* ------------------------------------------------------------------------------------------ */

/* ------------------------------------------------------------------------------------------ */
/* Reading                                                                                    */

static int in_fields(const char *key, const double_field *fields, size_t n) {
    for (size_t i = 0; i < n; i++)
        if (!strcmp(key, fields[i].name)) return 1;
    return 0;
}

typedef struct {
    const char *const *list;
    const double_field *fields;
    size_t n_fields;
} known_keys;

static int is_known(const char *key, const void *ctx) {
    const known_keys *k = ctx;
    return phev_key_in_list(key, k->list) || (k->fields && in_fields(key, k->fields, k->n_fields));
}

/* Fails on the first key of obj that is neither in `list` nor in `fields` (either may be NULL). */
static int reject_unknown(const json_t *obj, const char *base, const char *const *list,
                          const double_field *fields, size_t n_fields, phev_error *err) {
    known_keys k = {list, fields, n_fields};
    return phev_jread_keys(obj, base, is_known, &k, err);
}

/* key of obj: NULL when absent, else the value; `required` turns absence into an error. */
static int member(const json_t *obj, const char *key, int required, const json_t **out,
                  phev_error *err) {
    *out = json_object_get(obj, key);
    if (*out || !required) return 0;
    return phev_jread_missing("", key, err);
}

static int read_tolerances(const json_t *j, phev_bank_tolerances *tol, phev_error *err) {
    if (phev_jread_object(j, "/tolerances", err) ||
        reject_unknown(j, "/tolerances", NULL, tol_fields, N_TOLS, err))
        return -1;
    for (size_t i = 0; i < N_TOLS; i++) {
        const json_t *v = json_object_get(j, tol_fields[i].name);
        if (!v) continue;
        char ptr[POINTER_MAX];
        phev_pointer_join(ptr, "/tolerances", tol_fields[i].name);
        double x = 0.0;
        if (phev_jread_real(v, ptr, &x, err)) return -1;
        set_double(tol, &tol_fields[i], x);
    }
    return 0;
}

static int read_seed_cycle(const json_t *root, phev_cycle *out, phev_error *err) {
    const json_t *name, *speeds;
    if (member(root, "seed_name", 1, &name, err) || member(root, "seed_speed_kmh", 1, &speeds, err))
        return -1;
    if (!json_is_string(name) || json_string_length(name) == 0 ||
        json_string_length(name) >= PHEV_CYCLE_NAME_MAX)
        return phev_fail(err, "/seed_name", "must be a string of 1 to %d characters",
                         PHEV_CYCLE_NAME_MAX - 1);
    if (!json_is_array(speeds)) return phev_fail(err, "/seed_speed_kmh", "must be an array");
    size_t n = json_array_size(speeds);
    if (n < 2 || n > PHEV_CYCLE_MAX_SAMPLES)
        return phev_fail(err, "/seed_speed_kmh", "needs 2 to %d samples, got %zu",
                         PHEV_CYCLE_MAX_SAMPLES, n);
    double *kmh = malloc(n * sizeof *kmh);
    if (!kmh) return phev_fail(err, "/seed_speed_kmh", "out of memory");
    for (size_t k = 0; k < n; k++) {
        char ptr[POINTER_MAX];
        phev_pointer_index(ptr, "/seed_speed_kmh", k);
        if (phev_jread_real(json_array_get(speeds, k), ptr, &kmh[k], err)) {
            free(kmh);
            return -1;
        }
    }
    int rc = phev_cycle_from_kmh(kmh, (int)n, json_string_value(name), "/seed_speed_kmh", out, err);
    free(kmh);
    return rc;
}

static int read_attempts(const json_t *root, int count, int **out, phev_error *err) {
    const json_t *arr;
    *out = NULL;
    if (member(root, "attempts", 1, &arr, err)) return -1;
    if (!json_is_array(arr)) return phev_fail(err, "/attempts", "must be an array");
    if ((long)json_array_size(arr) != count)
        return phev_fail(err, "/attempts", "has %zu entries for a bank of %d cycles",
                         json_array_size(arr), count);
    *out = malloc((size_t)(count > 0 ? count : 1) * sizeof **out);
    if (!*out) return phev_fail(err, "/attempts", "out of memory");
    for (int i = 0; i < count; i++) {
        char ptr[POINTER_MAX];
        phev_pointer_index(ptr, "/attempts", (size_t)i);
        if (phev_jread_int32(json_array_get(arr, (size_t)i), ptr, &(*out)[i], err)) {
            free(*out);
            *out = NULL;
            return -1;
        }
    }
    return 0;
}

/* Everything but the seed cycle and the attempts. */
static int read_params(const json_t *root, phev_bank_params *p, phev_error *err) {
    const json_t *format, *count, *target, *seed, *vbin, *abin, *attempts, *tol;
    if (member(root, "format", 1, &format, err) || member(root, "count", 1, &count, err) ||
        member(root, "target_km", 1, &target, err) || member(root, "seed", 1, &seed, err) ||
        member(root, "speed_bin_kmh", 0, &vbin, err) ||
        member(root, "accel_bin_ms2", 0, &abin, err) ||
        member(root, "max_attempts", 0, &attempts, err) || member(root, "tolerances", 0, &tol, err))
        return -1;
    if (!json_is_string(format) || strcmp(json_string_value(format), PHEV_BANK_JSON_FORMAT))
        return phev_fail(err, "/format", "must be \"%s\"", PHEV_BANK_JSON_FORMAT);
    if (phev_jread_int32(count, "/count", &p->count, err) ||
        phev_jread_real(target, "/target_km", &p->target_km, err))
        return -1;
    if (p->count < 1 || p->count > PHEV_BANK_MAX_COUNT) /* before "attempts" is sized by it */
        return phev_fail(err, "/count", "a bank holds 1 to %d cycles, got %d", PHEV_BANK_MAX_COUNT,
                         p->count);
    if (!json_is_integer(seed) || json_integer_value(seed) < 0)
        return phev_fail(err, "/seed", "must be an integer >= 0");
    p->seed = (uint64_t)json_integer_value(seed);
    if ((vbin && phev_jread_real(vbin, "/speed_bin_kmh", &p->speed_bin_kmh, err)) ||
        (abin && phev_jread_real(abin, "/accel_bin_ms2", &p->accel_bin_ms2, err)) ||
        (attempts && phev_jread_int32(attempts, "/max_attempts", &p->max_attempts, err)) ||
        (tol && read_tolerances(tol, &p->tol, err)))
        return -1;
    return 0;
}

static int same_number(const json_t *j, double expected, const char *ptr, phev_error *err) {
    double stored = 0.0;
    if (phev_jread_real(j, ptr, &stored, err)) return -1;
    if (stored == expected) return 0;
    return phev_fail(err, ptr,
                     "stored %.17g, regenerated %.17g: the file was edited or written by a "
                     "different generator",
                     stored, expected);
}

static int check_figures(const json_t *j, const char *base, const phev_cycle_stats *s,
                         phev_error *err) {
    if (phev_jread_object(j, base, err) || reject_unknown(j, base, NULL, stat_fields, N_STATS, err))
        return -1;
    for (size_t f = 0; f < N_STATS; f++) {
        const json_t *v = json_object_get(j, stat_fields[f].name);
        char ptr[POINTER_MAX];
        phev_pointer_join(ptr, base, stat_fields[f].name);
        if (v && same_number(v, get_double(s, &stat_fields[f]), ptr, err)) return -1;
    }
    return 0;
}

static int check_columns(const json_t *j, const phev_bank *b, phev_error *err) {
    const char *base = "/stats/cycles";
    if (phev_jread_object(j, base, err) || reject_unknown(j, base, NULL, stat_fields, N_STATS, err))
        return -1;
    for (size_t f = 0; f < N_STATS; f++) {
        const json_t *col = json_object_get(j, stat_fields[f].name);
        if (!col) continue;
        char ptr[POINTER_MAX];
        phev_pointer_join(ptr, base, stat_fields[f].name);
        if (!json_is_array(col) || (long)json_array_size(col) != b->params.count)
            return phev_fail(err, ptr, "must be an array of %d numbers", b->params.count);
        for (int i = 0; i < b->params.count; i++) {
            char at[POINTER_MAX];
            phev_pointer_index(at, ptr, (size_t)i);
            if (same_number(json_array_get(col, (size_t)i),
                            get_double(&b->stats[i], &stat_fields[f]), at, err))
                return -1;
        }
    }
    return 0;
}

/* Stored statistics, where given, must be the regenerated ones to the bit. */
static int check_stats(const json_t *st, const phev_bank *b, phev_error *err) {
    if (phev_jread_object(st, "/stats", err) ||
        reject_unknown(st, "/stats", stats_keys, NULL, 0, err))
        return -1;
    const json_t *rej = json_object_get(st, "rejections"), *seed = json_object_get(st, "seed"),
                 *mean = json_object_get(st, "mean"), *cols = json_object_get(st, "cycles");
    if (rej && (!json_is_integer(rej) || json_integer_value(rej) != b->rejections))
        return phev_fail(err, "/stats/rejections", "must be the integer %ld (sum of attempts)",
                         b->rejections);
    if ((seed && check_figures(seed, "/stats/seed", &b->seed_stats, err)) ||
        (mean && check_figures(mean, "/stats/mean", &b->mean_stats, err)) ||
        (cols && check_columns(cols, b, err)))
        return -1;
    return 0;
}

static int restore(const phev_bank_params *p, const int *attempts, phev_bank *out,
                   phev_error *err) {
    if (!phev_bank_restore(p, attempts, p->count, out, err)) return 0;
    /* The engine names the seed "/seed_cycle"; in a file it is the km/h array. */
    if (err && !strcmp(err->field, "/seed_cycle"))
        snprintf(err->field, sizeof err->field, "%s", "/seed_speed_kmh");
    return -1;
}

int phev_bank_from_json(const json_t *j, phev_bank *out, phev_error *err) {
    memset(out, 0, sizeof *out);
    if (!json_is_object(j)) return phev_fail(err, "", "a bank must be a JSON object");
    if (reject_unknown(j, "", root_keys, NULL, 0, err)) return -1;
    phev_bank_params p;
    phev_bank_params_default(&p);
    int *attempts = NULL;
    int rc = -1;
    if (read_params(j, &p, err) || read_seed_cycle(j, &p.seed_cycle, err)) goto done;
    if (read_attempts(j, p.count, &attempts, err) || restore(&p, attempts, out, err)) goto done;
    const json_t *name = json_object_get(j, "name"), *stats = json_object_get(j, "stats");
    if (name && (!json_is_string(name) || strcmp(json_string_value(name), out->name))) {
        phev_fail(err, "/name", "must be \"%s\" (the name follows from seed_name and target_km)",
                  out->name);
        goto done;
    }
    if (stats && check_stats(stats, out, err)) goto done;
    rc = 0;
done:
    if (rc) phev_bank_free(out);
    phev_cycle_free(&p.seed_cycle);
    free(attempts);
    return rc;
}

int phev_bank_save_json(const phev_bank *b, const char *path, phev_error *err) {
    json_t *j = phev_bank_to_json(b);
    if (!j) return phev_fail(err, "", "out of memory");
    int rc = json_dump_file(j, path, PHEV_JSON_FLAGS);
    json_decref(j);
    return rc ? phev_fail(err, "", "cannot write the bank to '%s'", path) : 0;
}

int phev_bank_load_json(const char *path, phev_bank *out, phev_error *err) {
    memset(out, 0, sizeof *out);
    json_error_t jerr;
    json_t *j = json_load_file(path, JSON_REJECT_DUPLICATES, &jerr);
    if (!j)
        return phev_fail(err, "", "%s: line %d, column %d: %s", path, jerr.line, jerr.column,
                         jerr.text);
    int rc = phev_bank_from_json(j, out, err);
    json_decref(j);
    return rc;
}

/* The shortest %.*g form that reads back as v (15 to 17 digits), so that CSV files stay
 * readable ("3.218688") yet lose nothing. */
static void shortest(char *buf, size_t size, double v) {
    for (int digits = 15; digits <= 17; digits++) {
        snprintf(buf, size, "%.*g", digits, v);
        if (strtod(buf, NULL) == v) return;
    }
}

/* The km/h value that reads back (cycle.c: kmh * (1 / 3.6)) as exactly v m/s. v * 3.6 rounded
 * may miss it by an ulp or two, so its neighbours are tried; every speed that came from km/h (a
 * CSV or JSON upload, a built-in cycle) has one. Found by fuzzing (issue 15): a cycle written
 * and read back came back different in its last bits. */
static double kmh_of(double v) {
    const double to_ms = 1.0 / 3.6;
    double k = v * MS_TO_KMH;
    double up = k, down = k;
    for (int step = 0; step < 4; step++) {
        if (up * to_ms == v) return up;
        if (down * to_ms == v) return down;
        up = nextafter(up, INFINITY);
        down = nextafter(down, -INFINITY);
    }
    return k; /* a speed no km/h value gives: the nearest */
}

int phev_cycle_write_csv(const phev_cycle *c, FILE *f, phev_error *err) {
    if (fputs("time_s,speed_kmh\n", f) < 0) return phev_fail(err, "/cycle", "write error");
    for (int k = 0; k < c->n; k++) {
        char num[32];
        shortest(num, sizeof num, kmh_of(c->speed_ms[k]));
        if (fprintf(f, "%d,%s\n", k, num) < 0) return phev_fail(err, "/cycle", "write error");
    }
    return ferror(f) ? phev_fail(err, "/cycle", "write error") : 0;
}
