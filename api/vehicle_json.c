#include "vehicle_json.h"
#include "json_read.h"
#include "wear_curves.h"

#include <errno.h>
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* JSON pointers are at most as long as phev_error.field; longer ones are cut there. Values are
 * read with json_read.h, so every codec words its errors alike. */
#define POINTER_MAX PHEV_POINTER_MAX

/* ------------------------------------------------------------------------------------------ */
/* Encoding                                                                                   */

/* NULL when out of memory or when a value is not finite (json_real refuses NaN and infinity). */
static json_t *reals_to_json(const double *x, int n) {
    json_t *a = json_array();
    for (int i = 0; a && i < n; i++) {
        if (json_array_append_new(a, json_real(x[i]))) {
            json_decref(a);
            return NULL;
        }
    }
    return a;
}

/* json_object_set_new fails on a NULL value (and frees the value on a NULL object), so a chain
 * of these stops at the first failed allocation without leaking. */
static json_t *table_to_json(const phev_table *t) {
    json_t *o = json_object();
    if (json_object_set_new(o, "x", reals_to_json(t->x, t->n)) ||
        json_object_set_new(o, "y", reals_to_json(t->y, t->n))) {
        json_decref(o);
        return NULL;
    }
    return o;
}

static json_t *map_rows_to_json(const phev_map *m) {
    json_t *rows = json_array();
    for (int i = 0; rows && i < m->nx; i++) {
        if (json_array_append_new(rows, reals_to_json(m->z[i], m->ny))) {
            json_decref(rows);
            return NULL;
        }
    }
    return rows;
}

static json_t *map_to_json(const phev_map *m) {
    json_t *o = json_object();
    if (json_object_set_new(o, "x", reals_to_json(m->x, m->nx)) ||
        json_object_set_new(o, "y", reals_to_json(m->y, m->ny)) ||
        json_object_set_new(o, "z", map_rows_to_json(m))) {
        json_decref(o);
        return NULL;
    }
    return o;
}

static const void *param_in(const phev_vehicle *v, const phev_param *p) {
    return (const char *)v + p->offset;
}

static void *param_out(phev_vehicle *v, const phev_param *p) {
    return (char *)v + p->offset;
}

static json_t *param_to_json(const phev_vehicle *v, const phev_param *p) {
    const void *at = param_in(v, p);
    switch (p->kind) {
    case PHEV_PARAM_NUMBER:
        return json_real(*(const double *)at);
    case PHEV_PARAM_INT:
        return json_integer(*(const int *)at);
    case PHEV_PARAM_TABLE:
        return table_to_json(at);
    case PHEV_PARAM_MAP:
        return map_to_json(at);
    case PHEV_PARAM_ENUM:
        return json_string(p->choices[*(const int *)at]);
    }
    return NULL;
}

/* The group object of root, created on first use so that groups appear in schema order. */
static json_t *group_of(json_t *root, const char *group) {
    json_t *g = json_object_get(root, group);
    if (g) return g;
    g = json_object();
    return json_object_set_new(root, group, g) ? NULL : g;
}

json_t *phev_vehicle_to_json(const phev_vehicle *v) {
    json_t *root = json_object();
    if (json_object_set_new(root, "name", json_stringn(v->name, strnlen(v->name, sizeof v->name))))
        goto fail;
    for (const phev_param *p = phev_vehicle_params(); p->name; p++) {
        json_t *g = group_of(root, p->group);
        if (!g || json_object_set_new(g, p->name, param_to_json(v, p))) goto fail;
    }
    return root;
fail:
    json_decref(root);
    return NULL;
}

/* ------------------------------------------------------------------------------------------ */
/* Decoding tables and maps                                                                   */

static int is_axis_key(const char *key, const void *ctx) {
    for (const char *const *k = ctx; *k; k++)
        if (!strcmp(key, *k)) return true;
    return false;
}

/* The members "x", "y" (and "z" for a map) of a table object, each required. */
static int table_members(const json_t *j, const char *ptr, const char *const *keys,
                         const json_t **found, phev_error *err) {
    if (!json_is_object(j))
        return phev_fail(err, ptr, "must be an object with arrays %s, got %s",
                         keys[2] ? "x, y and z" : "x and y", phev_json_type_name(j));
    if (phev_jread_keys(j, ptr, is_axis_key, keys, err)) return -1;
    for (int i = 0; keys[i]; i++) {
        found[i] = json_object_get(j, keys[i]);
        if (!found[i]) return phev_jread_missing(ptr, keys[i], err);
    }
    return 0;
}

/* A non-empty array of at most max numbers into out[]; *n its length. */
static int read_reals(const json_t *a, const char *ptr, int max, double *out, int *n,
                      phev_error *err) {
    if (!json_is_array(a))
        return phev_fail(err, ptr, "must be an array of numbers, got %s", phev_json_type_name(a));
    size_t size = json_array_size(a);
    if (size == 0) return phev_fail(err, ptr, "must not be empty");
    if (size > (size_t)max)
        return phev_fail(err, ptr, "has %zu points; at most %d are allowed", size, max);
    for (size_t i = 0; i < size; i++) {
        char elem[POINTER_MAX];
        phev_pointer_index(elem, ptr, i);
        if (phev_jread_real(json_array_get(a, i), elem, &out[i], err)) return -1;
    }
    *n = (int)size;
    return 0;
}

static int read_table(const json_t *j, const char *ptr, phev_table *out, phev_error *err) {
    static const char *const keys[] = {"x", "y", NULL};
    const json_t *m[2];
    if (table_members(j, ptr, keys, m, err)) return -1;
    phev_table t;
    memset(&t, 0, sizeof t); /* points past n stay 0 so that equal tables compare equal */
    char ptr_x[POINTER_MAX], ptr_y[POINTER_MAX];
    phev_pointer_join(ptr_x, ptr, "x");
    phev_pointer_join(ptr_y, ptr, "y");
    int ny = 0;
    if (read_reals(m[0], ptr_x, PHEV_TABLE_MAX, t.x, &t.n, err) ||
        read_reals(m[1], ptr_y, PHEV_TABLE_MAX, t.y, &ny, err))
        return -1;
    if (ny != t.n)
        return phev_fail(err, ptr, "x has %d points but y has %d; they must match", t.n, ny);
    memcpy(out, &t, sizeof t);
    return 0;
}

/* z must hold one row per x, each with one value per y. */
static int read_map_rows(const json_t *z, const char *ptr, phev_map *m, phev_error *err) {
    if (!json_is_array(z))
        return phev_fail(err, ptr, "must be an array of rows, got %s", phev_json_type_name(z));
    if (json_array_size(z) != (size_t)m->nx)
        return phev_fail(err, ptr, "must have %d rows (one per x), got %zu", m->nx,
                         json_array_size(z));
    for (int i = 0; i < m->nx; i++) {
        char row_ptr[POINTER_MAX];
        phev_pointer_index(row_ptr, ptr, (size_t)i);
        const json_t *row = json_array_get(z, (size_t)i);
        int n = 0;
        if (read_reals(row, row_ptr, PHEV_MAP_MAX, m->z[i], &n, err)) return -1;
        if (n != m->ny)
            return phev_fail(err, row_ptr, "must have %d values (one per y), got %d", m->ny, n);
    }
    return 0;
}

static int read_map(const json_t *j, const char *ptr, phev_map *out, phev_error *err) {
    static const char *const keys[] = {"x", "y", "z", NULL};
    const json_t *members[3];
    if (table_members(j, ptr, keys, members, err)) return -1;
    phev_map m;
    memset(&m, 0, sizeof m);
    char ptr_x[POINTER_MAX], ptr_y[POINTER_MAX], ptr_z[POINTER_MAX];
    phev_pointer_join(ptr_x, ptr, "x");
    phev_pointer_join(ptr_y, ptr, "y");
    phev_pointer_join(ptr_z, ptr, "z");
    if (read_reals(members[0], ptr_x, PHEV_MAP_MAX, m.x, &m.nx, err) ||
        read_reals(members[1], ptr_y, PHEV_MAP_MAX, m.y, &m.ny, err) ||
        read_map_rows(members[2], ptr_z, &m, err))
        return -1;
    memcpy(out, &m, sizeof m);
    return 0;
}

/* ------------------------------------------------------------------------------------------ */
/* Decoding a vehicle                                                                         */

/* One of the names of an enum parameter, stored as its index. */
static int read_choice(const json_t *j, const char *ptr, const phev_param *p, int *out,
                       phev_error *err) {
    char name[64], known[256] = "";
    if (phev_jread_string(j, ptr, 0, sizeof name - 1, name, err)) return -1;
    size_t used = 0;
    for (int i = 0; p->choices[i]; i++) {
        if (!strcmp(name, p->choices[i])) {
            *out = i;
            return 0;
        }
        used += (size_t)snprintf(known + used, sizeof known - used, "%s\"%s\"", i ? ", " : "",
                                 p->choices[i]);
        if (used >= sizeof known) used = sizeof known - 1;
    }
    return phev_fail(err, ptr, "unknown value '%s' (known: %s)", name, known);
}

static bool has_named_curves(const char *field) {
    for (const phev_wear_curve_info *c = phev_wear_curves(); c->name; c++)
        if (!strcmp(c->field, field)) return true;
    return false;
}

/* A table given as the name of a sourced curve (wear_curves.h) instead of its points. */
static int read_named_table(const json_t *j, const char *ptr, const phev_param *p, phev_table *out,
                            phev_error *err) {
    char name[64];
    if (phev_jread_string(j, ptr, 0, sizeof name - 1, name, err)) return -1;
    return phev_wear_curve(p->name, name, ptr, out, err);
}

static int read_param(const json_t *j, const phev_param *p, phev_vehicle *v, phev_error *err) {
    char ptr[POINTER_MAX];
    snprintf(ptr, sizeof ptr, "/%s/%s", p->group, p->name);
    void *at = param_out(v, p);
    switch (p->kind) {
    case PHEV_PARAM_NUMBER:
        return phev_jread_real(j, ptr, at, err);
    case PHEV_PARAM_INT:
        return phev_jread_int32(j, ptr, at, err);
    case PHEV_PARAM_TABLE:
        return json_is_string(j) && has_named_curves(p->name) ? read_named_table(j, ptr, p, at, err)
                                                              : read_table(j, ptr, at, err);
    case PHEV_PARAM_MAP:
        return read_map(j, ptr, at, err);
    case PHEV_PARAM_ENUM:
        return read_choice(j, ptr, p, at, err);
    }
    return phev_fail(err, ptr, "parameter of an unknown kind");
}

static int is_param_of_group(const char *key, const void *group) {
    for (const phev_param *p = phev_vehicle_params(); p->name; p++)
        if (!strcmp(p->group, group) && !strcmp(p->name, key)) return true;
    return false;
}

static bool is_group(const char *key) {
    for (const phev_param *p = phev_vehicle_params(); p->name; p++)
        if (!strcmp(p->group, key)) return true;
    return false;
}

static int is_vehicle_key(const char *key, const void *ctx) {
    (void)ctx;
    return !strcmp(key, "name") || !strcmp(key, "base") || is_group(key);
}

/* Reads every parameter of one group; a missing one is an error unless a base supplied it. */
static int read_group(const json_t *root, const char *group, bool have_base, phev_vehicle *v,
                      phev_error *err) {
    const json_t *g = json_object_get(root, group);
    if (!g) return have_base ? 0 : phev_jread_missing("", group, err);
    char ptr[POINTER_MAX];
    phev_pointer_join(ptr, "", group);
    if (!json_is_object(g))
        return phev_fail(err, ptr, "must be an object, got %s", phev_json_type_name(g));
    if (phev_jread_keys(g, ptr, is_param_of_group, group, err)) return -1;
    for (const phev_param *p = phev_vehicle_params(); p->name; p++) {
        if (strcmp(p->group, group)) continue;
        const json_t *value = json_object_get(g, p->name);
        if (!value) {
            /* an enum left out takes its first value (files written before it existed) */
            if (have_base || p->kind == PHEV_PARAM_ENUM) continue;
            return phev_jread_missing(ptr, p->name, err);
        }
        if (read_param(value, p, v, err)) return -1;
    }
    return 0;
}

/* Every group once, in schema order (the params of a group are contiguous in the schema, but
 * this does not rely on it). */
static int read_groups(const json_t *root, bool have_base, phev_vehicle *v, phev_error *err) {
    const phev_param *params = phev_vehicle_params();
    for (const phev_param *p = params; p->name; p++) {
        bool seen = false;
        for (const phev_param *q = params; q < p && !seen; q++) seen = !strcmp(q->group, p->group);
        if (!seen && read_group(root, p->group, have_base, v, err)) return -1;
    }
    return 0;
}

static void list_vehicle_presets(char *buf, size_t size) {
    size_t n = 0;
    buf[0] = '\0';
    for (const char *const *name = phev_vehicle_preset_names(); *name && n < size; name++)
        n += (size_t)snprintf(buf + n, size - n, "%s%s", n ? ", " : "", *name);
}

static int start_from_base(const json_t *base, phev_vehicle *v, phev_error *err) {
    char name[64];
    if (phev_jread_string(base, "/base", 0, sizeof name - 1, name, err)) return -1;
    if (phev_vehicle_preset(name, v, NULL)) {
        char names[256];
        list_vehicle_presets(names, sizeof names);
        return phev_fail(err, "/base", "unknown vehicle preset '%s' (known: %s)", name, names);
    }
    return 0;
}

int phev_vehicle_from_json(const json_t *j, phev_vehicle *out, phev_error *err) {
    if (!json_is_object(j))
        return phev_fail(err, "/vehicle", "a vehicle must be a JSON object, got %s",
                         j ? phev_json_type_name(j) : "nothing");
    if (phev_jread_keys(j, "", is_vehicle_key, NULL, err)) return -1;
    phev_vehicle v;
    memset(&v, 0, sizeof v);
    const json_t *base = json_object_get(j, "base");
    if (base && start_from_base(base, &v, err)) return -1;
    const json_t *name = json_object_get(j, "name");
    if (name && phev_jread_string(name, "/name", 0, sizeof v.name - 1, v.name, err)) return -1;
    if (read_groups(j, base != NULL, &v, err) || phev_vehicle_check(&v, err)) return -1;
    memcpy(out, &v, sizeof v); /* bytewise, padding included, so that copies memcmp equal */
    return 0;
}

/* ------------------------------------------------------------------------------------------ */
/* Prices                                                                                     */

typedef struct {
    const char *field; /* JSON name */
    const char *key;   /* short name of the CLI spec */
    size_t offset;
} price_field;

static const price_field price_fields[] = {
    {"h2_per_kg", "h2", offsetof(phev_prices, h2_per_kg)},
    {"battery_per_kwh", "battery", offsetof(phev_prices, battery_per_kwh)},
    {"grid_per_kwh", "grid", offsetof(phev_prices, grid_per_kwh)},
    {"fc_per_kw", "fc", offsetof(phev_prices, fc_per_kw)},
};

#define N_PRICE_FIELDS (sizeof price_fields / sizeof price_fields[0])

static double *price_at(phev_prices *p, const price_field *f) {
    return (double *)((char *)p + f->offset);
}

static double price_value(const phev_prices *p, const price_field *f) {
    return *(const double *)((const char *)p + f->offset);
}

static int prices_preset(const char *name, phev_prices *out) {
    if (!strcmp(name, "default"))
        *out = phev_prices_default();
    else if (!strcmp(name, "paper1"))
        *out = phev_prices_paper1();
    else
        return -1;
    return 0;
}

json_t *phev_prices_to_json(const phev_prices *p) {
    json_t *o = json_object();
    for (size_t i = 0; i < N_PRICE_FIELDS; i++)
        if (json_object_set_new(o, price_fields[i].field,
                                json_real(price_value(p, &price_fields[i])))) {
            json_decref(o);
            return NULL;
        }
    size_t len = strnlen(p->currency, sizeof p->currency);
    if (json_object_set_new(o, "currency", json_stringn(p->currency, len))) {
        json_decref(o);
        return NULL;
    }
    return o;
}

static int is_price_key(const char *key, const void *ctx) {
    (void)ctx;
    if (!strcmp(key, "base") || !strcmp(key, "currency")) return true;
    for (size_t i = 0; i < N_PRICE_FIELDS; i++)
        if (!strcmp(key, price_fields[i].field)) return true;
    return false;
}

static int set_currency(const char *code, const char *ptr, phev_prices *p, phev_error *err) {
    size_t len = strlen(code);
    if (len < 1 || len >= sizeof p->currency)
        return phev_fail(err, ptr, "must be 1 to %zu characters, got %zu", sizeof p->currency - 1,
                         len);
    memset(p->currency, 0, sizeof p->currency);
    memcpy(p->currency, code, len);
    return 0;
}

static int read_currency(const json_t *j, const char *ptr, phev_prices *p, phev_error *err) {
    char code[sizeof p->currency];
    if (phev_jread_string(j, ptr, 1, sizeof code - 1, code, err)) return -1;
    return set_currency(code, ptr, p, err);
}

int phev_prices_from_json(const json_t *j, phev_prices *out, phev_error *err) {
    if (!json_is_object(j))
        return phev_fail(err, "/prices", "prices must be a JSON object, got %s",
                         j ? phev_json_type_name(j) : "nothing");
    if (phev_jread_keys(j, "", is_price_key, NULL, err)) return -1;
    phev_prices p = phev_prices_default();
    const json_t *base = json_object_get(j, "base");
    if (base) {
        char name[16];
        if (phev_jread_string(base, "/base", 0, sizeof name - 1, name, err)) return -1;
        if (prices_preset(name, &p))
            return phev_fail(err, "/base", "unknown prices '%s' (known: default, paper1)", name);
    }
    for (size_t i = 0; i < N_PRICE_FIELDS; i++) {
        const json_t *value = json_object_get(j, price_fields[i].field);
        char ptr[POINTER_MAX];
        phev_pointer_join(ptr, "", price_fields[i].field);
        if (value && phev_jread_real(value, ptr, price_at(&p, &price_fields[i]), err)) return -1;
    }
    const json_t *currency = json_object_get(j, "currency");
    if (currency && read_currency(currency, "/currency", &p, err)) return -1;
    if (phev_prices_check(&p, err)) return -1;
    *out = p;
    return 0;
}

/* The text between begin and end without surrounding blanks, into buf, cut to fit; false if it
 * had to be cut (a cut number would silently read as another number). */
static bool copy_trimmed(const char *begin, const char *end, char *buf, size_t size) {
    while (begin < end && (*begin == ' ' || *begin == '\t')) begin++;
    while (end > begin && (end[-1] == ' ' || end[-1] == '\t')) end--;
    size_t len = (size_t)(end - begin) < size - 1 ? (size_t)(end - begin) : size - 1;
    memcpy(buf, begin, len);
    buf[len] = '\0';
    return len == (size_t)(end - begin);
}

static const price_field *find_price_key(const char *key) {
    for (size_t i = 0; i < N_PRICE_FIELDS; i++)
        if (!strcmp(key, price_fields[i].key) || !strcmp(key, price_fields[i].field))
            return &price_fields[i];
    return NULL;
}

static int parse_price_value(const char *text, const char *ptr, double *out, phev_error *err) {
    char *end;
    errno = 0;
    double v = strtod(text, &end);
    if (!*text || *end || errno == ERANGE || !isfinite(v))
        return phev_fail(err, ptr, "'%s' is not a number", text);
    *out = v;
    return 0;
}

/* One "key=value" of a price spec, the item running from begin to end. */
static int apply_spec_item(const char *begin, const char *end, phev_prices *p, phev_error *err) {
    const char *eq = memchr(begin, '=', (size_t)(end - begin));
    char key[32], value[64], ptr[POINTER_MAX];
    copy_trimmed(begin, eq ? eq : end, key, sizeof key);
    if (!key[0]) return phev_fail(err, "/prices", "empty item in the price spec");
    bool is_currency = !strcmp(key, "currency");
    const price_field *f = find_price_key(key);
    phev_pointer_join(ptr, "", is_currency ? "currency" : f ? f->field : key);
    if (!is_currency && !f)
        return phev_fail(err, ptr, "unknown price '%s' (known: h2, battery, grid, fc, currency)",
                         key);
    if (!eq) return phev_fail(err, ptr, "'%s' needs a value: %s=<value>", key, key);
    if (!copy_trimmed(eq + 1, end, value, sizeof value))
        return phev_fail(err, ptr, "the value is longer than %zu characters", sizeof value - 1);
    if (is_currency) return set_currency(value, ptr, p, err);
    return parse_price_value(value, ptr, price_at(p, f), err);
}

int phev_prices_from_spec(const char *spec, phev_prices *out, phev_error *err) {
    phev_prices p = *out;
    const char *begin = spec;
    for (;;) {
        const char *end = strchr(begin, ',');
        if (!end) end = begin + strlen(begin);
        if (apply_spec_item(begin, end, &p, err)) return -1;
        if (!*end) break;
        begin = end + 1;
    }
    if (phev_prices_check(&p, err)) return -1;
    *out = p;
    return 0;
}

/* ------------------------------------------------------------------------------------------ */
/* Loading from names and files                                                               */

static bool looks_like_path(const char *s) {
    size_t len = strlen(s);
    return strchr(s, '/') || (len >= 5 && !strcmp(s + len - 5, ".json"));
}

/* Duplicate keys are rejected: which of two values a file meant is anyone's guess. */
static json_t *load_json_file(const char *path, const char *field, phev_error *err) {
    json_error_t je;
    json_t *j = json_load_file(path, JSON_REJECT_DUPLICATES, &je);
    if (j) return j;
    if (je.line > 0)
        phev_fail(err, field, "%s: line %d, column %d: %s", path, je.line, je.column, je.text);
    else /* jansson's text names the file already ("unable to open <path>: ...") */
        phev_fail(err, field, "%s", je.text);
    return NULL;
}

/* "<path>: " before a decoding error, so that the CLI user knows which file is at fault. */
static void prefix_message(phev_error *err, const char *path) {
    if (!err) return;
    size_t size = sizeof err->message, head = strlen(path) + 2;
    if (head >= size) return;
    size_t tail = strnlen(err->message, size - 1);
    if (tail > size - 1 - head) tail = size - 1 - head; /* cut the end, as snprintf would */
    memmove(err->message + head, err->message, tail);
    memcpy(err->message, path, head - 2);
    memcpy(err->message + head - 2, ": ", 2);
    err->message[head + tail] = '\0';
}

int phev_vehicle_load(const char *name_or_path, phev_vehicle *out, phev_error *err) {
    if (!looks_like_path(name_or_path)) {
        if (!phev_vehicle_preset(name_or_path, out, NULL)) return 0;
        char names[256];
        list_vehicle_presets(names, sizeof names);
        return phev_fail(err, "/vehicle",
                         "unknown vehicle preset '%s' (known: %s; or a .json file)", name_or_path,
                         names);
    }
    json_t *j = load_json_file(name_or_path, "/vehicle", err);
    if (!j) return -1;
    int rc = phev_vehicle_from_json(j, out, err);
    json_decref(j);
    if (rc) prefix_message(err, name_or_path);
    return rc;
}

int phev_prices_load(const char *name_or_path_or_spec, phev_prices *out, phev_error *err) {
    const char *s = name_or_path_or_spec;
    if (!prices_preset(s, out)) return 0;
    if (looks_like_path(s)) {
        json_t *j = load_json_file(s, "/prices", err);
        if (!j) return -1;
        int rc = phev_prices_from_json(j, out, err);
        json_decref(j);
        if (rc) prefix_message(err, s);
        return rc;
    }
    if (strchr(s, '=')) return phev_prices_from_spec(s, out, err);
    return phev_fail(err, "/prices",
                     "unknown prices '%s' (known: default, paper1; or a .json file, or "
                     "key=value pairs such as h2=3.5,grid=0.12)",
                     s);
}

/* ------------------------------------------------------------------------------------------ */
/* Dumping and the schema                                                                     */

static const char *kind_name(phev_param_kind kind) {
    switch (kind) {
    case PHEV_PARAM_NUMBER:
        return "number";
    case PHEV_PARAM_INT:
        return "integer";
    case PHEV_PARAM_TABLE:
        return "table";
    case PHEV_PARAM_MAP:
        return "map";
    case PHEV_PARAM_ENUM:
        return "enum";
    }
    return "unknown";
}

/* The enum's names, or the names of the curves a table may be given as; NULL if none. */
static json_t *param_names(const phev_param *p) {
    json_t *a = json_array();
    if (p->kind == PHEV_PARAM_ENUM)
        for (int i = 0; a && p->choices[i]; i++)
            json_array_append_new(a, json_string(p->choices[i]));
    if (p->kind == PHEV_PARAM_TABLE)
        for (const phev_wear_curve_info *c = phev_wear_curves(); a && c->name; c++)
            if (!strcmp(c->field, p->name)) json_array_append_new(a, json_string(c->name));
    if (a && json_array_size(a) == 0) {
        json_decref(a);
        return NULL;
    }
    return a;
}

static json_t *param_schema(const phev_param *p) {
    char path[POINTER_MAX];
    snprintf(path, sizeof path, "/%s/%s", p->group, p->name);
    json_t *o = json_pack("{s:s, s:s, s:s, s:s, s:s, s:s}", "path", path, "group", p->group, "name",
                          p->name, "kind", kind_name(p->kind), "unit", p->unit, "doc", p->doc);
    int max_points = p->kind == PHEV_PARAM_TABLE ? PHEV_TABLE_MAX
                     : p->kind == PHEV_PARAM_MAP ? PHEV_MAP_MAX
                                                 : 0;
    if (o && max_points && json_object_set_new(o, "max_points", json_integer(max_points))) {
        json_decref(o);
        return NULL;
    }
    json_t *names = param_names(p);
    if (o && names &&
        json_object_set_new(o, p->kind == PHEV_PARAM_ENUM ? "values" : "names", names)) {
        json_decref(o);
        return NULL;
    }
    return o;
}

json_t *phev_vehicle_schema_json(void) {
    json_t *a = json_array();
    for (const phev_param *p = phev_vehicle_params(); a && p->name; p++) {
        if (json_array_append_new(a, param_schema(p))) {
            json_decref(a);
            return NULL;
        }
    }
    return a;
}
