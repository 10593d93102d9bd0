#include "listing.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "store.h"

int phev_parse_digits(const char *text, long long max, long long *out) {
    size_t n = strlen(text);
    if (n == 0 || n > 18 || strspn(text, "0123456789") != n) return -1;
    long long v = 0;
    for (size_t i = 0; i < n; i++) v = v * 10 + (text[i] - '0');
    if (v > max) return -1;
    *out = v;
    return 0;
}

int phev_query_int(const phev_request *rq, phev_response *rs, const char *key, long min, long max,
                   long *out) {
    const char *v = phev_query(rq, key);
    if (!v) return 0;
    int negative = min < 0 && v[0] == '-';
    long long x = 0;
    int bad = phev_parse_digits(v + negative, negative ? -(long long)min : max, &x);
    if (negative) x = -x;
    if (bad || x < min || x > max) {
        phev_reply_bad_param(rs, key, "'%s' must be an integer from %ld to %ld", key, min, max);
        return -1;
    }
    *out = x;
    return 0;
}

int phev_query_bool(const phev_request *rq, phev_response *rs, const char *key, int *out) {
    const char *v = phev_query(rq, key);
    if (!v) return 0;
    if (!strcmp(v, "true") || !strcmp(v, "1"))
        *out = 1;
    else if (!strcmp(v, "false") || !strcmp(v, "0"))
        *out = 0;
    else {
        phev_reply_bad_param(rs, key, "'%s' must be true or false", key);
        return -1;
    }
    return 0;
}

/* The row a cursor stands for: an item's public id, or (pages before migration 005) its row
 * number. 0, or -1 after a reply. */
static int cursor_row(const phev_request *rq, phev_response *rs, phev_id_kind kind, const char *key,
                      int64_t *row) {
    const char *v = phev_query(rq, key);
    long long n;
    if (!v) return 0;
    if (!phev_parse_digits(v, INT64_MAX, &n) && n > 0) {
        *row = n;
        return 0;
    }
    phev_store *s = phev_store_thread();
    int rc = !phev_id_valid(v, kind) ? STORE_NOT_FOUND
             : s                     ? store_id_lookup(s, kind, v, row)
                                     : STORE_ERROR;
    if (rc == STORE_OK) return 0;
    if (rc == STORE_NOT_FOUND)
        phev_reply_bad_param(rs, key, "'%s' is not a cursor of this list", key);
    else
        phev_reply_store_error(rs);
    return -1;
}

int phev_page_begin(const phev_request *rq, phev_response *rs, phev_id_kind kind, phev_page *p) {
    memset(p, 0, sizeof *p);
    long limit = PHEV_LIST_DEFAULT;
    int64_t cursor = 0;
    if (phev_query_int(rq, rs, "limit", 1, PHEV_LIST_MAX, &limit)) return -1;
    const char *key = phev_query(rq, "next") ? "next" : "cursor";
    if (cursor_row(rq, rs, kind, key, &cursor)) return -1;
    p->limit = (int)limit;
    p->first = cursor == 0;
    p->before = cursor ? cursor : INT64_MAX;
    p->items = json_array();
    return 0;
}

void phev_page_add(phev_page *p, const char *public_id, json_t *item) {
    if ((int)json_array_size(p->items) >= p->limit) {
        p->more = 1;
        json_decref(item);
        return;
    }
    json_array_append_new(p->items, item);
    snprintf(p->last_id, sizeof p->last_id, "%s", public_id ? public_id : "");
}

json_t *phev_page_end(phev_page *p) {
    json_t *o = json_object();
    json_object_set_new(o, "items", p->items);
    if (p->more) {
        json_object_set_new(o, "next", json_string(p->last_id));
    } else {
        json_object_set_new(o, "next", json_null());
    }
    p->items = NULL;
    return o;
}
