#include "csv_out.h"

#include <stdlib.h>
#include <string.h>

#include "day_json.h"

typedef void (*leaf_fn)(FILE *f, const char *name, json_t *value, int *first);

static void walk(FILE *f, const char *prefix, json_t *obj, leaf_fn leaf, int *first) {
    const char *key;
    json_t *v;
    json_object_foreach(obj, key, v) {
        char name[256];
        snprintf(name, sizeof name, "%s%s%s", prefix, *prefix ? "." : "", key);
        if (json_is_object(v))
            walk(f, name, v, leaf, first);
        else if (!json_is_array(v))
            leaf(f, name, v, first);
    }
}

static void quoted(FILE *f, const char *s) {
    if (!strpbrk(s, ",\"\r\n")) {
        fputs(s, f);
        return;
    }
    fputc('"', f);
    for (; *s; s++) {
        if (*s == '"') fputc('"', f);
        fputc(*s, f);
    }
    fputc('"', f);
}

static void value(FILE *f, json_t *v) {
    if (json_is_null(v)) return;
    if (json_is_string(v)) {
        quoted(f, json_string_value(v));
        return;
    }
    char *s = json_dumps(v, PHEV_JSON_FLAGS | JSON_ENCODE_ANY);
    if (s) fputs(s, f);
    free(s);
}

static void header_leaf(FILE *f, const char *name, json_t *v, int *first) {
    (void)v;
    fputs(*first ? "" : ",", f);
    quoted(f, name);
    *first = 0;
}

static void value_leaf(FILE *f, const char *name, json_t *v, int *first) {
    (void)name;
    fputs(*first ? "" : ",", f);
    value(f, v);
    *first = 0;
}

void phev_csv_header(FILE *f, json_t *obj) {
    int first = 1;
    walk(f, "", obj, header_leaf, &first);
    fputc('\n', f);
}

void phev_csv_row(FILE *f, json_t *obj) {
    int first = 1;
    walk(f, "", obj, value_leaf, &first);
    fputc('\n', f);
}

void phev_csv_columns(FILE *f, json_t *obj) {
    const char *key;
    json_t *v;
    size_t rows = 0;
    int first = 1;
    json_object_foreach(obj, key, v) {
        if (!json_is_array(v)) continue;
        fputs(first ? "" : ",", f);
        quoted(f, key);
        first = 0;
        if (json_array_size(v) > rows) rows = json_array_size(v);
    }
    fputc('\n', f);
    for (size_t i = 0; i < rows; i++) {
        first = 1;
        json_object_foreach(obj, key, v) {
            if (!json_is_array(v)) continue;
            fputs(first ? "" : ",", f);
            value(f, json_array_get(v, i));
            first = 0;
        }
        fputc('\n', f);
    }
}
