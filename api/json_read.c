#include "json_read.h"

#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void phev_pointer_join(char out[PHEV_POINTER_MAX], const char *base, const char *key) {
    size_t n = (size_t)snprintf(out, PHEV_POINTER_MAX, "%s/", base);
    if (n >= PHEV_POINTER_MAX) n = PHEV_POINTER_MAX - 1;
    for (const char *c = key; *c && n + 3 < PHEV_POINTER_MAX; c++) {
        if (*c == '~' || *c == '/') {
            out[n++] = '~';
            out[n++] = *c == '~' ? '0' : '1';
        } else {
            out[n++] = *c;
        }
    }
    out[n] = '\0';
}

void phev_pointer_index(char out[PHEV_POINTER_MAX], const char *base, size_t index) {
    char key[24];
    snprintf(key, sizeof key, "%zu", index);
    phev_pointer_join(out, base, key);
}

const char *phev_json_type_name(const json_t *j) {
    switch (json_typeof(j)) {
    case JSON_OBJECT:
        return "an object";
    case JSON_ARRAY:
        return "an array";
    case JSON_STRING:
        return "a string";
    case JSON_INTEGER:
    case JSON_REAL:
        return "a number";
    case JSON_TRUE:
    case JSON_FALSE:
        return "a boolean";
    case JSON_NULL:
        return "null";
    }
    return "an unknown JSON value";
}

int phev_key_in_list(const char *key, const char *const *list) {
    for (; list && *list; list++)
        if (!strcmp(key, *list)) return 1;
    return 0;
}

int phev_jread_keys(const json_t *obj, const char *base, phev_key_accept_fn accept, const void *ctx,
                    phev_error *err) {
    json_t *o = (json_t *)obj; /* jansson's iterators take no const; they do not modify */
    for (void *it = json_object_iter(o); it; it = json_object_iter_next(o, it)) {
        const char *key = json_object_iter_key(it);
        if (json_object_iter_key_len(it) != strlen(key) || !accept(key, ctx)) {
            char ptr[PHEV_POINTER_MAX];
            phev_pointer_join(ptr, base, key);
            return phev_fail(err, ptr, "unknown field '%s'", key);
        }
    }
    return 0;
}

typedef struct {
    const char *const *a, *const *b;
} two_lists;

static int in_two_lists(const char *key, const void *ctx) {
    const two_lists *l = ctx;
    return phev_key_in_list(key, l->a) || phev_key_in_list(key, l->b);
}

int phev_jread_known_keys(const json_t *obj, const char *base, const char *const *allowed,
                          phev_error *err) {
    return phev_jread_known_keys2(obj, base, allowed, NULL, err);
}

int phev_jread_known_keys2(const json_t *obj, const char *base, const char *const *allowed,
                           const char *const *more, phev_error *err) {
    two_lists l = {allowed, more};
    return phev_jread_keys(obj, base, in_two_lists, &l, err);
}

int phev_jread_missing(const char *base, const char *key, phev_error *err) {
    char ptr[PHEV_POINTER_MAX];
    phev_pointer_join(ptr, base, key);
    return phev_fail(err, ptr, "missing field '%s'", key);
}

int phev_jread_object(const json_t *j, const char *ptr, phev_error *err) {
    if (json_is_object(j)) return 0;
    return phev_fail(err, ptr, "must be an object, got %s", phev_json_type_name(j));
}

int phev_jread_number(const json_t *j, const char *ptr, double min, double max, double *out,
                      phev_error *err) {
    if (!json_is_number(j))
        return phev_fail(err, ptr, "must be a number, got %s", phev_json_type_name(j));
    double v = json_number_value(j);
    if (!isfinite(v) || v < min || v > max)
        return phev_fail(err, ptr, "must be in [%g, %g], got %g", min, max, v);
    *out = v;
    return 0;
}

int phev_jread_real(const json_t *j, const char *ptr, double *out, phev_error *err) {
    return phev_jread_number(j, ptr, -DBL_MAX, DBL_MAX, out, err);
}

int phev_jread_int32(const json_t *j, const char *ptr, int *out, phev_error *err) {
    long long v;
    if (phev_jread_int(j, ptr, INT_MIN, INT_MAX, &v, err)) return -1;
    *out = (int)v;
    return 0;
}

int phev_jread_int(const json_t *j, const char *ptr, long long min, long long max, long long *out,
                   phev_error *err) {
    if (json_is_integer(j)) {
        json_int_t v = json_integer_value(j);
        if (v < min || v > max)
            return phev_fail(err, ptr, "must be %lld to %lld, got %lld", min, max, (long long)v);
        *out = (long long)v;
        return 0;
    }
    if (json_is_real(j)) { /* 96.0 is the integer 96, as in the vehicle files */
        double v = json_real_value(j);
        if (v != floor(v)) return phev_fail(err, ptr, "must be an integer, got %g", v);
        if (!(v >= (double)min && v <= (double)max))
            return phev_fail(err, ptr, "must be %lld to %lld, got %g", min, max, v);
        *out = (long long)v;
        return 0;
    }
    return phev_fail(err, ptr, "must be an integer, got %s", phev_json_type_name(j));
}

int phev_jread_bool(const json_t *j, const char *ptr, int *out, phev_error *err) {
    if (!json_is_boolean(j))
        return phev_fail(err, ptr, "must be true or false, got %s", phev_json_type_name(j));
    *out = json_is_true(j);
    return 0;
}

int phev_jread_string(const json_t *j, const char *ptr, size_t min_len, size_t max_len, char *buf,
                      phev_error *err) {
    if (!json_is_string(j))
        return phev_fail(err, ptr, "must be a string, got %s", phev_json_type_name(j));
    const char *s = json_string_value(j);
    size_t n = json_string_length(j);
    if (strlen(s) != n) return phev_fail(err, ptr, "must not contain a NUL character");
    if (n < min_len || n > max_len)
        return min_len ? phev_fail(err, ptr, "must be %zu to %zu characters long, got %zu", min_len,
                                   max_len, n)
                       : phev_fail(err, ptr, "must be at most %zu characters, got %zu", max_len, n);
    memcpy(buf, s, n + 1);
    return 0;
}

int phev_jread_numbers(const json_t *j, const char *ptr, size_t max_n, double min, double max,
                       double **out, int *n, phev_error *err) {
    *out = NULL;
    *n = 0;
    if (!json_is_array(j))
        return phev_fail(err, ptr, "must be an array, got %s", phev_json_type_name(j));
    size_t len = json_array_size(j);
    if (len > max_n) return phev_fail(err, ptr, "at most %zu values, got %zu", max_n, len);
    double *v = malloc((len ? len : 1) * sizeof *v);
    if (!v) return phev_fail(err, ptr, "out of memory");
    for (size_t i = 0; i < len; i++) {
        char p[PHEV_POINTER_MAX];
        phev_pointer_index(p, ptr, i);
        if (phev_jread_number(json_array_get(j, i), p, min, max, &v[i], err)) {
            free(v);
            return -1;
        }
    }
    *out = v;
    *n = (int)len;
    return 0;
}
