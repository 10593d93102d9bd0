#include "days_csv.h"

#include <stdlib.h>
#include <string.h>

#include "csv.h"
#include "store.h"

typedef struct {
    int64_t run_id;
    int next, to; /* the next day to write, the last */
    int header_done;
    char **cols;
    int n_cols;
} days_source;

typedef struct {
    days_source *src;
    phev_csv_text *out;
    int rows;
} page_ctx;

static void on_day(void *ctx, int day, const char *body, size_t len, const char *profile) {
    (void)day, (void)profile;
    page_ctx *p = ctx;
    if (!phev_csv_row_text(p->out, body, len, (const char *const *)p->src->cols, p->src->n_cols))
        p->rows++;
}

static int next_page(void *ctx, phev_csv_text *out) {
    days_source *s = ctx;
    if (!s->header_done) {
        phev_csv_header(out, (const char *const *)s->cols, s->n_cols);
        s->header_done = 1;
    }
    if (s->next > s->to) return 0;
    int last = s->next + PHEV_DAYS_CSV_PAGE - 1 < s->to ? s->next + PHEV_DAYS_CSV_PAGE - 1 : s->to;
    page_ctx p = {s, out, 0};
    phev_store *st = phev_store_thread();
    if (!st || store_days(st, s->run_id, s->next, last, 0, on_day, &p) != STORE_OK ||
        p.rows != last - s->next + 1)
        return -1;
    s->next = last + 1;
    return s->next <= s->to;
}

static void source_free(void *ctx) {
    days_source *s = ctx;
    for (int i = 0; i < s->n_cols; i++) free(s->cols[i]);
    free(s->cols);
    free(s);
}

void phev_reply_days_csv(phev_response *rs, int64_t run_id, int from, int to,
                         const char *const *cols, int n_cols, const char *filename) {
    days_source *s = calloc(1, sizeof *s);
    if (s) s->cols = calloc((size_t)(n_cols > 0 ? n_cols : 1), sizeof *s->cols);
    int ok = s && s->cols;
    for (int i = 0; ok && i < n_cols; i++) ok = (s->cols[s->n_cols++] = strdup(cols[i])) != NULL;
    if (!ok) {
        if (s) source_free(s);
        return phev_reply_problem(rs, 500, NULL, "out of memory");
    }
    s->run_id = run_id;
    s->next = from;
    s->to = to;
    phev_reply_csv_stream(rs, filename, next_page, s, source_free);
}
