/* Cursor pagination of lists, newest first: `?limit=` (1 to PHEV_LIST_MAX, default
 * PHEV_LIST_DEFAULT) and `?next=` (or `?cursor=`), the opaque cursor a previous page returned in
 * "next" (null on the last page): the id of the page's last item (a number, as pages before
 * migration 005 gave, is still taken). Pages are {"items": [...], "next": ...}. Also the
 * parsing of query and path numbers: plain decimal digits only (no sign, no blank). */
#ifndef PHEV_LISTING_H
#define PHEV_LISTING_H

#include <jansson.h>
#include <stdint.h>

#include "http.h"
#include "ids.h"

#define PHEV_LIST_DEFAULT 100
#define PHEV_LIST_MAX 500

typedef struct {
    int limit;
    int64_t before; /* rows with a smaller id */
    int first;      /* no cursor was given */
    json_t *items;
    char last_id[PHEV_ID_MAX];
    int more;
} phev_page;

/* A page of resources of that kind. -1 after a reply: 400 naming the bad parameter (or 503). */
int phev_page_begin(const phev_request *rq, phev_response *rs, phev_id_kind kind, phev_page *p);
/* Rows are fetched with limit + 1 so that the extra one tells whether a next page exists. */
static inline int phev_page_fetch_limit(const phev_page *p) {
    return p->limit + 1;
}
/* Adds the item whose public id is `public_id` unless the page is full (then it only notes that
 * there is more). */
void phev_page_add(phev_page *p, const char *public_id, json_t *item);
/* {"items", "next"}: the page's JSON (consumes the items). */
json_t *phev_page_end(phev_page *p);

/* Whether text is a plain decimal number (digits only, at most 18) in [0, max]: 0 and *out. */
int phev_parse_digits(const char *text, long long max, long long *out);
/* An integer query parameter in [min, max] (a '-' allowed when min < 0); absent leaves *out. -1
 * after a 400. */
int phev_query_int(const phev_request *rq, phev_response *rs, const char *key, long min, long max,
                   long *out);
/* A boolean query parameter: true/false/1/0; absent leaves *out. -1 after a 400. */
int phev_query_bool(const phev_request *rq, phev_response *rs, const char *key, int *out);

#endif
