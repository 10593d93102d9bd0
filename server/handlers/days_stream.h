/* A run's days, streamed as CSV (issue 13) or as JSON: the days are read from the store a page at
 * a time while the answer leaves, so that a 20 000-day run never sits in memory whole, whichever
 * form is asked for. A day missing when its page is read (the run was deleted meanwhile) cuts
 * the connection: a client sees a broken transfer, never a short answer that looks whole. */
#ifndef PHEV_DAYS_STREAM_H
#define PHEV_DAYS_STREAM_H

#include <stdint.h>

#include "http.h"

/* Days per page read from the store (about 0.7 KB of CSV, 1 KB of JSON each). */
#define PHEV_DAYS_PAGE 256

/* 200 with days from..to (all committed) of the run as CSV, columns `cols` (day fields; copied),
 * as the attachment `filename`. */
void phev_reply_days_csv(phev_response *rs, int64_t run_id, int from, int to,
                         const char *const *cols, int n_cols, const char *filename);
/* 200 with `head` (the answer's members before its days, as JSON text ending in `"days":[`;
 * copied), days from..to as stored, or with only "day" and `fields` (day field names; copied)
 * when n_fields > 0, then `],"count":N}`. */
void phev_reply_days_json(phev_response *rs, int64_t run_id, int from, int to, const char *head,
                          const char *const *fields, int n_fields);

#endif
