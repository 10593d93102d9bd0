#include "listing.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int phev_query_int(const phev_request *rq, phev_response *rs, const char *key, long min, long max,
                   long *out) {
    const char *v = phev_query(rq, key);
    if (!v) return 0;
    char *end;
    errno = 0;
    long x = strtol(v, &end, 10);
    if (!*v || *end || errno || x < min || x > max) {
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

int phev_page_begin(const phev_request *rq, phev_response *rs, phev_page *p) {
    memset(p, 0, sizeof *p);
    long limit = PHEV_LIST_DEFAULT, cursor = 0;
    if (phev_query_int(rq, rs, "limit", 1, PHEV_LIST_MAX, &limit)) return -1;
    const char *key = phev_query(rq, "next") ? "next" : "cursor";
    if (phev_query_int(rq, rs, key, 1, 0x7fffffffffffffffL, &cursor)) return -1;
    p->limit = (int)limit;
    p->first = cursor == 0;
    p->before = cursor ? cursor : INT64_MAX;
    p->items = json_array();
    return 0;
}

void phev_page_add(phev_page *p, int64_t id, json_t *item) {
    if ((int)json_array_size(p->items) >= p->limit) {
        p->more = 1;
        json_decref(item);
        return;
    }
    json_array_append_new(p->items, item);
    p->last_id = id;
}

json_t *phev_page_end(phev_page *p) {
    json_t *o = json_object();
    json_object_set_new(o, "items", p->items);
    if (p->more) {
        char next[32];
        snprintf(next, sizeof next, "%lld", (long long)p->last_id);
        json_object_set_new(o, "next", json_string(next));
    } else {
        json_object_set_new(o, "next", json_null());
    }
    p->items = NULL;
    return o;
}
