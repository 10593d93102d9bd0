/* A run's days as CSV (issue 13), streamed: the days are read from the store a page at a time
 * while the answer leaves, so that a 20 000-day run never sits in memory whole. */
#ifndef PHEV_DAYS_CSV_H
#define PHEV_DAYS_CSV_H

#include <stdint.h>

#include "http.h"

/* Days per page read from the store (about 0.7 KB of CSV each). */
#define PHEV_DAYS_CSV_PAGE 256

/* 200 with days from..to (all committed) of the run as CSV, columns `cols` (day fields; copied),
 * as the attachment `filename`. A day missing when its page is read (the run was deleted
 * meanwhile) cuts the connection. */
void phev_reply_days_csv(phev_response *rs, int64_t run_id, int from, int to,
                         const char *const *cols, int n_cols, const char *filename);

#endif
