#include "csv.h"

#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

/* ------------------------------------------------------------------------------------------ */
/* Which form                                                                                 */

/* The q value of the media range `want` in an Accept header (-1 when it is not listed). */
static double accept_q(const char *accept, const char *want) {
    double best = -1.0;
    size_t wn = strlen(want);
    for (const char *p = accept; p && *p;) {
        while (*p == ' ' || *p == '\t' || *p == ',') p++;
        const char *end = strchr(p, ','), *type_end = p;
        if (!end) end = p + strlen(p);
        while (type_end < end && *type_end != ';' && *type_end != ' ' && *type_end != '\t')
            type_end++;
        if ((size_t)(type_end - p) == wn && !strncasecmp(p, want, wn)) {
            double q = 1.0;
            for (const char *a = type_end; a < end; a++)
                if ((*a == 'q' || *a == 'Q') && a + 1 < end && a[1] == '=' &&
                    (a[-1] == ';' || a[-1] == ' ' || a[-1] == '\t'))
                    q = strtod(a + 2, NULL);
            if (q > best) best = q;
        }
        p = end;
    }
    return best;
}

int phev_csv_wanted(const phev_request *rq, phev_response *rs, int *csv) {
    const char *f = phev_query(rq, "format");
    if (f) {
        *csv = !strcmp(f, "csv");
        if (*csv || !strcmp(f, "json")) return 0;
        phev_reply_bad_param(rs, "format", "'format' must be json or csv");
        return -1;
    }
    const char *accept = phev_header(rq, "Accept");
    double q_csv = accept_q(accept, "text/csv"), q_json = accept_q(accept, "application/json");
    *csv = q_csv > 0.0 && q_csv > q_json;
    return 0;
}

/* ------------------------------------------------------------------------------------------ */
/* Replies                                                                                    */

static void attach(phev_response *rs, const char *filename) {
    char v[512];
    snprintf(v, sizeof v, "attachment; filename=\"%s\"", filename);
    phev_add_header(rs, "Content-Disposition", v);
}

void phev_reply_csv(phev_response *rs, phev_csv_text *t, const char *filename) {
    if (t->text.failed) {
        phev_csv_free(t);
        return phev_reply_problem(rs, 500, NULL, "out of memory writing the CSV");
    }
    phev_reply_raw(rs, 200, PHEV_CSV_TYPE, t->text.data ? t->text.data : strdup(""), t->text.len);
    memset(t, 0, sizeof *t);
    attach(rs, filename);
}

void phev_reply_csv_rows(phev_response *rs, const json_t *first, const json_t *rows,
                         const char *filename) {
    phev_csv_columns c;
    if (phev_csv_columns_of(first, rows, &c))
        return phev_reply_problem(rs, 500, NULL, "out of memory writing the CSV");
    phev_csv_text t = {0};
    phev_csv_header(&t, (const char *const *)c.name, c.n);
    size_t i;
    const json_t *o;
    json_array_foreach(rows, i, o) phev_csv_row(&t, o, (const char *const *)c.name, c.n);
    phev_csv_columns_free(&c);
    phev_reply_csv(rs, &t, filename);
}

void phev_reply_csv_arrays(phev_response *rs, const json_t *o, const char *filename) {
    phev_csv_text t = {0};
    phev_csv_arrays(&t, o);
    phev_reply_csv(rs, &t, filename);
}

/* ------------------------------------------------------------------------------------------ */
/* Streams                                                                                    */

typedef struct {
    phev_csv_page_fn next;
    void (*done)(void *ctx);
    void *ctx;
    phev_csv_text page; /* the rows written, not yet sent from `sent` on */
    size_t sent;
    int last; /* the source said the page was its last */
} csv_stream;

static long stream_read(void *cls, char *buf, size_t max) {
    csv_stream *s = cls;
    while (s->sent == s->page.text.len && !s->last) {
        s->page.text.len = s->sent = 0;
        int rc = s->next(s->ctx, &s->page);
        if (rc < 0 || s->page.text.failed) return -1;
        s->last = rc == 0;
    }
    size_t n = s->page.text.len - s->sent;
    if (n > max) n = max;
    memcpy(buf, s->page.text.data + s->sent, n);
    s->sent += n;
    return (long)n;
}

static void stream_free(void *cls) {
    csv_stream *s = cls;
    if (s->done) s->done(s->ctx);
    phev_csv_free(&s->page);
    free(s);
}

void phev_reply_paged(phev_response *rs, const char *content_type, phev_csv_page_fn next, void *ctx,
                      void (*done)(void *ctx)) {
    csv_stream *s = calloc(1, sizeof *s);
    if (!s) {
        if (done) done(ctx);
        return phev_reply_problem(rs, 500, NULL, "out of memory");
    }
    s->next = next;
    s->done = done;
    s->ctx = ctx;
    phev_reply_stream(rs, 200, content_type, stream_read, stream_free, s);
}

void phev_reply_csv_stream(phev_response *rs, const char *filename, phev_csv_page_fn next,
                           void *ctx, void (*done)(void *ctx)) {
    phev_reply_paged(rs, PHEV_CSV_TYPE, next, ctx, done);
    if (rs->stream) attach(rs, filename);
}
