#include "days_stream.h"

#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "csv.h"
#include "json_write.h"
#include "store.h"

typedef struct {
    int64_t run_id;
    int next, to; /* the next day to write, the last */
    int started;  /* the CSV header or the JSON head is written */
    int json;
    char *head;  /* JSON: the members before the days */
    char **cols; /* CSV: the columns; JSON: the fields asked for (none: every field) */
    int n_cols;
    int count; /* days written */
} days_source;

typedef struct {
    days_source *src;
    phev_csv_text *out;
    int rows;
} page_ctx;

/* A JSON day with only "day" and the fields asked for, in the order asked. */
static int put_selected(page_ctx *p, const char *body, size_t len) {
    json_t *d = json_loadb(body, len, 0, NULL), *o = json_object();
    json_object_set(o, "day", json_object_get(d, "day"));
    for (int i = 0; i < p->src->n_cols; i++)
        json_object_set(o, p->src->cols[i], json_object_get(d, p->src->cols[i]));
    char *s = d ? json_dumps(o, PHEV_JSON_FLAGS) : NULL;
    if (s) phev_csv_put(p->out, s, strlen(s));
    free(s);
    json_decref(o);
    json_decref(d);
    return s ? 0 : -1;
}

static void on_day(void *ctx, int day, const char *body, size_t len, const char *profile) {
    (void)day, (void)profile;
    page_ctx *p = ctx;
    days_source *s = p->src;
    int rc;
    if (!s->json) {
        rc = phev_csv_row_text(p->out, body, len, (const char *const *)s->cols, s->n_cols);
    } else {
        if (s->count) phev_csv_put(p->out, ",", 1);
        if (s->n_cols) {
            rc = put_selected(p, body, len);
        } else {
            phev_csv_put(p->out, body, len); /* stored exactly as served: no re-encoding */
            rc = 0;
        }
    }
    if (!rc) {
        p->rows++;
        s->count++;
    }
}

static void start(days_source *s, phev_csv_text *out) {
    if (s->json)
        phev_csv_put(out, s->head, strlen(s->head));
    else
        phev_csv_header(out, (const char *const *)s->cols, s->n_cols);
    s->started = 1;
}

/* The next page of days (the header or head first, the JSON's tail after the last). */
static int next_page(void *ctx, phev_csv_text *out) {
    days_source *s = ctx;
    if (!s->started) start(s, out);
    if (s->next > s->to) {
        if (s->json) {
            char tail[48];
            int n = snprintf(tail, sizeof tail, "],\"count\":%d}", s->count);
            phev_csv_put(out, tail, (size_t)n);
        }
        return 0;
    }
    int last = s->next + PHEV_DAYS_PAGE - 1 < s->to ? s->next + PHEV_DAYS_PAGE - 1 : s->to;
    page_ctx p = {s, out, 0};
    phev_store *st = phev_store_thread();
    if (!st || store_days(st, s->run_id, s->next, last, 0, on_day, &p) != STORE_OK ||
        p.rows != last - s->next + 1)
        return -1;
    s->next = last + 1;
    return 1; /* the JSON's tail, or nothing, follows */
}

static void source_free(void *ctx) {
    days_source *s = ctx;
    for (int i = 0; i < s->n_cols; i++) free(s->cols[i]);
    free(s->cols);
    free(s->head);
    free(s);
}

/* A source of the days with its own copies of the names, or NULL. */
static days_source *source_new(int64_t run_id, int from, int to, const char *const *names, int n) {
    days_source *s = calloc(1, sizeof *s);
    if (s) s->cols = calloc((size_t)(n > 0 ? n : 1), sizeof *s->cols);
    int ok = s && s->cols;
    for (int i = 0; ok && i < n; i++) ok = (s->cols[s->n_cols++] = strdup(names[i])) != NULL;
    if (!ok) {
        if (s) source_free(s);
        return NULL;
    }
    s->run_id = run_id;
    s->next = from;
    s->to = to;
    return s;
}

void phev_reply_days_csv(phev_response *rs, int64_t run_id, int from, int to,
                         const char *const *cols, int n_cols, const char *filename) {
    days_source *s = source_new(run_id, from, to, cols, n_cols);
    if (!s) return phev_reply_problem(rs, 500, NULL, "out of memory");
    phev_reply_csv_stream(rs, filename, next_page, s, source_free);
}

void phev_reply_days_json(phev_response *rs, int64_t run_id, int from, int to, const char *head,
                          const char *const *fields, int n_fields) {
    days_source *s = source_new(run_id, from, to, fields, n_fields);
    if (s && !(s->head = strdup(head))) {
        source_free(s);
        s = NULL;
    }
    if (!s) return phev_reply_problem(rs, 500, NULL, "out of memory");
    s->json = 1;
    phev_reply_paged(rs, "application/json", next_page, s, source_free);
}
