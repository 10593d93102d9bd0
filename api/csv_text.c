#include "csv_text.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "day_json.h"

/* ------------------------------------------------------------------------------------------ */
/* Text                                                                                       */

void phev_csv_put(phev_csv_text *t, const char *s, size_t n) {
    phev_buffer_put(&t->text, s, n);
}

/* The end of a row: CRLF as RFC 4180 says, LF when the text was asked to end its lines so. */
static void put_eol(phev_csv_text *t) {
    if (t->lf)
        phev_csv_put(t, "\n", 1);
    else
        phev_csv_put(t, "\r\n", 2);
}

void phev_csv_free(phev_csv_text *t) {
    phev_buffer_free(&t->text);
}

/* Whether a spreadsheet would read the text as a formula (a run's name is another team's text
 * when the run is shared): such a field is written quoted after a ' (OWASP's CSV injection
 * advice), which spreadsheets show and do not evaluate. */
static int formula_like(const char *s, size_t n) {
    return n > 0 && memchr("=+-@\t\r", s[0], 6) != NULL;
}

/* A field, quoted when it holds a separator, a quote or a line break (RFC 4180), or starts as a
 * formula would. */
static void put_text(phev_csv_text *t, const char *s, size_t n) {
    int formula = formula_like(s, n);
    if (!formula && !memchr(s, ',', n) && !memchr(s, '"', n) && !memchr(s, '\n', n) &&
        !memchr(s, '\r', n))
        return phev_csv_put(t, s, n);
    phev_csv_put(t, formula ? "\"'" : "\"", formula ? 2 : 1);
    for (const char *q; (q = memchr(s, '"', n)); n -= (size_t)(q + 1 - s), s = q + 1) {
        phev_csv_put(t, s, (size_t)(q + 1 - s));
        phev_csv_put(t, "\"", 1);
    }
    phev_csv_put(t, s, n);
    phev_csv_put(t, "\"", 1);
}

/* A value as the JSON writes it: numbers with the JSON's 17 significant digits (jansson's own
 * encoder, so that the two forms hold the same text), null as nothing. */
static void put_value(phev_csv_text *t, const json_t *v) {
    char num[64];
    switch (v ? json_typeof(v) : JSON_NULL) {
    case JSON_NULL:
        return;
    case JSON_TRUE:
        return phev_csv_put(t, "true", 4);
    case JSON_FALSE:
        return phev_csv_put(t, "false", 5);
    case JSON_INTEGER:
    case JSON_REAL: {
        size_t n = json_dumpb(v, num, sizeof num, JSON_ENCODE_ANY | PHEV_JSON_FLAGS);
        return phev_csv_put(t, num, n < sizeof num ? n : 0);
    }
    case JSON_STRING:
        return put_text(t, json_string_value(v), json_string_length(v));
    default: {
        char *s = json_dumps(v, JSON_ENCODE_ANY | PHEV_JSON_FLAGS);
        if (!s) {
            t->text.failed = 1;
            return;
        }
        put_text(t, s, strlen(s));
        free(s);
    }
    }
}

void phev_csv_header(phev_csv_text *t, const char *const *cols, int n) {
    for (int i = 0; i < n; i++) {
        if (i) phev_csv_put(t, ",", 1);
        put_text(t, cols[i], strlen(cols[i]));
    }
    put_eol(t);
}

/* The member of o at the dotted path ("summary.cost_total"), NULL when absent. */
static const json_t *member(const json_t *o, const char *path) {
    char key[256];
    while (o && json_is_object(o)) {
        const char *dot = strchr(path, '.');
        if (!dot) return json_object_get(o, path);
        size_t n = (size_t)(dot - path);
        if (n >= sizeof key) return NULL;
        memcpy(key, path, n);
        key[n] = '\0';
        o = json_object_get(o, key);
        path = dot + 1;
    }
    return NULL;
}

void phev_csv_row(phev_csv_text *t, const json_t *o, const char *const *cols, int n) {
    for (int i = 0; i < n; i++) {
        if (i) phev_csv_put(t, ",", 1);
        put_value(t, member(o, cols[i]));
    }
    put_eol(t);
}

/* ------------------------------------------------------------------------------------------ */
/* Rows from stored JSON text                                                                 */

/* One member of a JSON object's text: its key (without quotes) and its value's text (a string's
 * without quotes). */
typedef struct {
    const char *key, *value;
    size_t key_len, value_len;
    char kind;   /* '"' string, '{' object or array, 'n' null, 'v' a number, true or false */
    int escaped; /* a string with backslash escapes */
} text_member;

#define MAX_MEMBERS 128

static const char *skip_ws(const char *p, const char *end) {
    while (p < end && (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r')) p++;
    return p;
}

/* The end of the string whose opening quote is at p[-1] (its closing quote), NULL if none. */
static const char *string_end(const char *p, const char *end, int *escaped) {
    for (; p < end; p++) {
        if (*p == '\\') {
            *escaped = 1;
            p++;
        } else if (*p == '"') {
            return p;
        }
    }
    return NULL;
}

/* Past the object or array that opens at p, NULL if it does not close. */
static const char *nested_end(const char *p, const char *end) {
    int depth = 0, escaped;
    for (; p < end; p++) {
        if (*p == '"') {
            if (!(p = string_end(p + 1, end, &escaped))) return NULL;
        } else if (*p == '{' || *p == '[') {
            depth++;
        } else if ((*p == '}' || *p == ']') && --depth == 0) {
            return p + 1;
        }
    }
    return NULL;
}

/* The members of the object text, in order; -1 when the text is not one. */
static int scan_object(const char *p, size_t len, text_member *m, int *n) {
    const char *end = p + len;
    *n = 0;
    p = skip_ws(p, end);
    if (p == end || *p++ != '{') return -1;
    for (;;) {
        p = skip_ws(p, end);
        if (p < end && *p == '}' && *n == 0) return 0;
        if (p == end || *p != '"' || *n == MAX_MEMBERS) return -1;
        text_member *t = &m[(*n)++];
        int escaped = 0;
        t->key = p + 1;
        if (!(p = string_end(p + 1, end, &escaped)) || escaped) return -1;
        t->key_len = (size_t)(p - t->key);
        p = skip_ws(p + 1, end);
        if (p == end || *p++ != ':') return -1;
        p = skip_ws(p, end);
        if (p == end) return -1;
        t->escaped = 0;
        t->kind = *p == '"' ? '"' : *p == '{' || *p == '[' ? '{' : *p == 'n' ? 'n' : 'v';
        if (t->kind == '"') {
            t->value = p + 1;
            if (!(p = string_end(p + 1, end, &t->escaped))) return -1;
            t->value_len = (size_t)(p - t->value);
            p++;
        } else {
            t->value = p;
            if (t->kind == '{') {
                if (!(p = nested_end(p, end))) return -1;
            } else {
                while (p < end && *p != ',' && *p != '}' && *p != ' ' && *p != '\n') p++;
            }
            t->value_len = (size_t)(p - t->value);
        }
        p = skip_ws(p, end);
        if (p < end && *p == ',') {
            p++;
            continue;
        }
        return p < end && *p == '}' ? 0 : -1;
    }
}

static void put_member(phev_csv_text *t, const text_member *m) {
    if (m->kind == 'n') return;
    if (m->kind != '"' || !m->escaped) return put_text(t, m->value, m->value_len);
    /* a string with escapes: decoded by jansson */
    json_t *v = json_loadb(m->value - 1, m->value_len + 2, JSON_DECODE_ANY, NULL);
    if (!v) t->text.failed = 1;
    put_value(t, v);
    json_decref(v);
}

int phev_csv_row_text(phev_csv_text *t, const char *text, size_t len, const char *const *cols,
                      int n) {
    text_member m[MAX_MEMBERS];
    int nm, at = 0;
    if (scan_object(text, len, m, &nm)) {
        json_t *o = json_loadb(text, len, 0, NULL);
        if (!o) return -1;
        phev_csv_row(t, o, cols, n);
        json_decref(o);
        return 0;
    }
    for (int i = 0; i < n; i++) {
        if (i) phev_csv_put(t, ",", 1);
        size_t cl = strlen(cols[i]);
        /* the members come in the columns' order, so the search mostly stops at once */
        for (int k = 0; k < nm; k++) {
            const text_member *c = &m[(at + k) % nm];
            if (c->key_len == cl && !memcmp(c->key, cols[i], cl)) {
                put_member(t, c);
                at = (at + k + 1) % nm;
                break;
            }
        }
    }
    put_eol(t);
    return 0;
}

/* ------------------------------------------------------------------------------------------ */
/* Columns                                                                                    */

void phev_csv_columns_free(phev_csv_columns *c) {
    for (int i = 0; i < c->n; i++) free(c->name[i]);
    free(c->name);
    memset(c, 0, sizeof *c);
}

static int has_column(const phev_csv_columns *c, const char *path) {
    for (int i = 0; i < c->n; i++)
        if (!strcmp(c->name[i], path)) return 1;
    return 0;
}

/* Whether path is parent or lies under it ("a.b" under "a"). */
static int under(const char *path, const char *parent, size_t pn) {
    return !strncmp(path, parent, pn) && (path[pn] == '\0' || path[pn] == '.');
}

/* Adds path after the last column of its parent object (so that a member first seen in a later
 * row sits beside its siblings), else at the end. */
static int add_column(phev_csv_columns *c, const char *path) {
    if (has_column(c, path)) return 0;
    if (c->n == c->cap) {
        int cap = c->cap ? 2 * c->cap : 64;
        char **grown = realloc(c->name, (size_t)cap * sizeof *grown);
        if (!grown) return -1;
        c->name = grown;
        c->cap = cap;
    }
    char *copy = strdup(path);
    if (!copy) return -1;
    const char *dot = strrchr(path, '.');
    int at = c->n;
    for (int i = 0; dot && i < c->n; i++)
        if (under(c->name[i], path, (size_t)(dot - path))) at = i + 1;
    memmove(c->name + at + 1, c->name + at, (size_t)(c->n - at) * sizeof *c->name);
    c->name[at] = copy;
    c->n++;
    return 0;
}

static int collect(phev_csv_columns *c, const json_t *o, const char *prefix) {
    const char *key;
    const json_t *v;
    json_object_foreach((json_t *)o, key, v) {
        char path[512];
        int n = snprintf(path, sizeof path, "%s%s%s", prefix, *prefix ? "." : "", key);
        if (n < 0 || (size_t)n >= sizeof path) continue;
        int rc =
            json_is_object(v) && json_object_size(v) ? collect(c, v, path) : add_column(c, path);
        if (rc) return -1;
    }
    return 0;
}

/* A member that is null in one row and an object in another is the object's columns. */
static void drop_parents(phev_csv_columns *c) {
    int k = 0;
    for (int i = 0; i < c->n; i++) {
        size_t n = strlen(c->name[i]);
        int parent = 0;
        for (int j = 0; j < c->n && !parent; j++)
            parent = j != i && under(c->name[j], c->name[i], n) && c->name[j][n] == '.';
        if (parent)
            free(c->name[i]);
        else
            c->name[k++] = c->name[i];
    }
    c->n = k;
}

int phev_csv_columns_of(const json_t *first, const json_t *rows, phev_csv_columns *c) {
    memset(c, 0, sizeof *c);
    size_t i;
    const json_t *o;
    if (first && collect(c, first, "")) return phev_csv_columns_free(c), -1;
    json_array_foreach(rows, i, o) {
        if (json_is_object(o) && collect(c, o, "")) return phev_csv_columns_free(c), -1;
    }
    drop_parents(c);
    return 0;
}

void phev_csv_arrays(phev_csv_text *t, const json_t *o) {
    const char *cols[PHEV_CSV_MAX_ARRAYS] = {0};
    const json_t *arrays[PHEV_CSV_MAX_ARRAYS] = {0};
    int n = 0;
    size_t rows = 0;
    const char *key;
    const json_t *v;
    json_object_foreach((json_t *)o, key, v) {
        if (!json_is_array(v) || n == PHEV_CSV_MAX_ARRAYS) continue;
        cols[n] = key;
        arrays[n++] = v;
        if (json_array_size(v) > rows) rows = json_array_size(v);
    }
    phev_csv_header(t, cols, n);
    for (size_t r = 0; r < rows; r++) {
        for (int i = 0; i < n; i++) {
            if (i) phev_csv_put(t, ",", 1);
            put_value(t, json_array_get(arrays[i], r));
        }
        put_eol(t);
    }
}
