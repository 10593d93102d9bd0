/* The run queue: N worker threads taking work from the store, banks to generate first (runs may
 * wait for them), then queued runs, fairly across teams (store_run_claim). Each worker computes
 * with its own store connection (run_exec.h). Posting work wakes a worker; workers also poll the
 * store every PHEV_QUEUE_POLL_S in case work arrived from elsewhere. */
#ifndef PHEV_QUEUE_H
#define PHEV_QUEUE_H

#include <stdint.h>

#define PHEV_QUEUE_MAX_WORKERS 256
#define PHEV_QUEUE_POLL_S 1

typedef struct phev_queue phev_queue;

int phev_queue_start(int workers, phev_queue **out);
/* New work is in the store. */
void phev_queue_notify(phev_queue *q);
/* Makes the worker computing run_id stop it after its current day (the store must already hold
 * the cancel request) and waits up to timeout_ms for it to let go. 1 when no worker holds the run
 * any more, 0 on timeout. */
int phev_queue_cancel(phev_queue *q, int64_t run_id, int timeout_ms);
/* Workers currently computing. */
int phev_queue_busy(phev_queue *q);
int phev_queue_workers(const phev_queue *q);
/* Stops every worker after its current day; their runs are checkpointed back to `queued`. */
void phev_queue_stop(phev_queue *q);

#endif
