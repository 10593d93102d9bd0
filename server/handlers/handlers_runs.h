/* Lifetime runs: queue (202 + Location), list with filters (status, strategy, tag, shared,
 * mine) and cursor pagination, read (status, days_done, progress, ETA, eol_reason, summary,
 * error), change (name, shared, tags: owner only), cancel (stops within one day's compute),
 * delete (owner only), the per-day objects with the CLI's field names, one day with its profile
 * where kept, and the lifetime comparison of several runs (thesis tables 6 and 7). A run of
 * another team answers 404 unless it is shared: then it may be read but not changed (403). */
#ifndef PHEV_HANDLERS_RUNS_H
#define PHEV_HANDLERS_RUNS_H

#include "http.h"

#define PHEV_COMPARE_MAX_RUNS 16

void phev_h_run_create(phev_request *rq, phev_response *rs);
void phev_h_run_list(phev_request *rq, phev_response *rs);
void phev_h_run_get(phev_request *rq, phev_response *rs);
void phev_h_run_update(phev_request *rq, phev_response *rs);
void phev_h_run_delete(phev_request *rq, phev_response *rs);
void phev_h_run_cancel(phev_request *rq, phev_response *rs);
void phev_h_run_days(phev_request *rq, phev_response *rs);
void phev_h_run_day(phev_request *rq, phev_response *rs);
void phev_h_compare(phev_request *rq, phev_response *rs);

#endif
