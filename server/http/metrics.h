/* Prometheus metrics (text exposition format 0.0.4): HTTP requests by route and status code, a
 * request-latency histogram, days computed by the workers, and, read from the store at each
 * scrape, runs by status, the queue length and the number of teams. Counters are process-wide
 * and thread-safe. */
#ifndef PHEV_METRICS_H
#define PHEV_METRICS_H

#include <stddef.h>

#include "store.h"

/* `route` is the route's pattern ("/api/v1/runs/{id}") or "other"; `status` the HTTP code. */
void phev_metrics_request(const char *route, const char *method, int status, double seconds);
void phev_metrics_days(long n);
/* A run ended done, failed or cancelled. */
void phev_metrics_runs_finished(phev_job_status status);

/* The exposition text (malloc'd, *len bytes); `busy` is the number of workers computing. */
char *phev_metrics_render(phev_store *s, int workers, int busy, size_t *len);

#endif
