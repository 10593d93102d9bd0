/* CSV answers (issue 13): the one CSV writer of the service. A route that has a CSV form takes
 * `?format=csv` (or `json`, the default) or `Accept: text/csv`; its CSV has a header row of the
 * JSON's field names (members of nested objects as `parent.member`), one row per object, the
 * values as the JSON writes them (reals with 17 significant digits, so that they read back
 * bit-exact; null as an empty field; strings quoted as RFC 4180 says; an array as its JSON
 * text), CRLF line ends, `Content-Type: text/csv; charset=utf-8` and `Content-Disposition:
 * attachment; filename="..."`. Long answers are streamed: a page source writes the next rows
 * while the body leaves, so that memory stays bounded whatever the number of rows. */
#ifndef PHEV_CSV_H
#define PHEV_CSV_H

#include <jansson.h>
#include <stddef.h>

#include "csv_text.h"
#include "http.h"

#define PHEV_CSV_TYPE "text/csv; charset=utf-8"

/* Which form the client asked for: ?format= (json or csv) wins over Accept (text/csv preferred
 * to application/json). 0 with *csv set, or -1 after a 400 naming `format`. */
int phev_csv_wanted(const phev_request *rq, phev_response *rs, int *csv);

/* 200 with the CSV text (taken) as the attachment `filename`. */
void phev_reply_csv(phev_response *rs, phev_csv_text *t, const char *filename);
/* 200 with one row per object of the array `rows`, columns as phev_csv_columns_of. */
void phev_reply_csv_rows(phev_response *rs, const json_t *first, const json_t *rows,
                         const char *filename);
/* 200 with the array members of `o` as columns (a day's profile: t_s, u, soc, ...), one row per
 * index; its other members are left out. */
void phev_reply_csv_arrays(phev_response *rs, const json_t *o, const char *filename);

/* A streamed CSV: next(ctx, out) appends the next rows (the header first) and returns 1 while
 * more may follow, 0 after the last, -1 on an error (the connection is then cut, so that a
 * client sees a broken transfer, never a short file that looks whole); done(ctx) frees ctx
 * when the answer is over (or was never sent). */
typedef int (*phev_csv_page_fn)(void *ctx, phev_csv_text *out);
void phev_reply_csv_stream(phev_response *rs, const char *filename, phev_csv_page_fn next,
                           void *ctx, void (*done)(void *ctx));
/* The same paging for an answer of another type (a run's days as JSON, days_stream.h): 200,
 * no attachment. */
void phev_reply_paged(phev_response *rs, const char *content_type, phev_csv_page_fn next, void *ctx,
                      void (*done)(void *ctx));

#endif
