/* Computing one claimed run on a worker thread: decode its frozen snapshot, continue from its
 * stored carry state (phev_run_restore), and compute day after day with phev_run_next,
 * committing the days in batches together with the carry state and the summary sums, in one
 * transaction each (store_commit_batch). A batch closes every PHEV_EXEC_BATCH_DAYS days or
 * PHEV_EXEC_BATCH_S seconds, at the end of the run, and when the run is cancelled (checked after
 * every day) or the server stops (the run goes back to the queue and resumes at the next start).
 * Per-stage profiles are kept for the first day, every 100th, the last and the run's
 * profile_days. */
#ifndef PHEV_RUN_EXEC_H
#define PHEV_RUN_EXEC_H

#include <stdatomic.h>

#include "store.h"

/* A crash loses at most this much work; fewer, larger transactions cost less (the store's share
 * of a cheap 1 ms day is then a few percent). */
#define PHEV_EXEC_BATCH_DAYS 500
#define PHEV_EXEC_BATCH_S 0.5
/* A failed commit is retried after 0.1, 0.2, 0.4, 0.8 and 1.6 s before the run is given up (it
 * then resumes at the next start). */
#define PHEV_EXEC_COMMIT_RETRIES 5

typedef struct {
    atomic_int *cancel; /* set: stop after the current day, the run becomes cancelled */
    atomic_int *stop;   /* set: stop after the current day, the run goes back to queued */
    /* bumped whenever new work is posted: a worker helping with another's sweep goes back to
     * the queue when it changes (NULL: never) */
    const atomic_uint *posted;
    /* called once a study is open for other workers to join (NULL: nobody to tell) */
    void (*shared)(void *arg);
    void *shared_arg;
} phev_exec_control;

typedef enum {
    PHEV_EXEC_DONE,
    PHEV_EXEC_FAILED, /* bad snapshot or an engine error: recorded on the run */
    PHEV_EXEC_CANCELLED,
    PHEV_EXEC_REQUEUED, /* stopped by the server's shutdown */
    PHEV_EXEC_GONE,     /* the run was deleted meanwhile */
    PHEV_EXEC_STORE_ERROR,
} phev_exec_outcome;

phev_exec_outcome phev_run_exec(phev_store *s, const store_claim *c, const phev_exec_control *ctl);

/* Generates a claimed bank from its stored params and records it (done or failed). */
void phev_bank_exec(phev_store *s, int64_t bank_id, const char *params);

#endif
