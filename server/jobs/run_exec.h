/* Computing one claimed run on a worker thread: decode its frozen snapshot, continue from its
 * stored carry state (phev_run_restore), and compute day after day with phev_run_next,
 * committing the days in batches together with the carry state and the summary sums, in one
 * transaction each (store_commit_batch). A batch closes every PHEV_EXEC_BATCH_DAYS days or
 * PHEV_EXEC_BATCH_S seconds, at the end of the run, and when the run is cancelled (checked after
 * every day) or the server stops (the run goes back to the queue and resumes at the next start).
 * Per-stage profiles are kept for the first day, every 100th, the last and the run's
 * profile_days. Banks are generated here too, asking the cancel and stop flags before every
 * attempt at a cycle.
 *
 * A write that fails (a full disk, a read-only or vanished database file) leaves the job
 * `stalled` (reported through the control's callback, with the store's message) and is retried
 * with growing pauses (PHEV_EXEC_RETRY_FIRST_S doubling up to PHEV_EXEC_RETRY_MAX_S) until it
 * succeeds, when the job goes on where it was, or the server stops, when it resumes from its
 * last commit at the next start: nothing committed is lost and nothing is left `running`. */
#ifndef PHEV_RUN_EXEC_H
#define PHEV_RUN_EXEC_H

#include <stdatomic.h>

#include "store.h"

/* A crash loses at most this much work; fewer, larger transactions cost less (the store's share
 * of a cheap 1 ms day is then a few percent). */
#define PHEV_EXEC_BATCH_DAYS 500
#define PHEV_EXEC_BATCH_S 0.5
#define PHEV_EXEC_RETRY_FIRST_S 0.1
#define PHEV_EXEC_RETRY_MAX_S 5.0

/* What a worker holds. */
typedef enum { PHEV_JOB_RUN, PHEV_JOB_BANK, PHEV_JOB_SWEEP, PHEV_JOB_REPLACE } phev_job_kind;

typedef struct {
    atomic_int *cancel; /* set: stop after the current day, the run becomes cancelled */
    atomic_int *stop;   /* set: stop after the current day, the run goes back to queued */
    /* bumped whenever new work is posted: a worker helping with another's sweep goes back to
     * the queue when it changes (NULL: never) */
    const atomic_uint *posted;
    /* called once a study is open for other workers to join (NULL: nobody to tell) */
    void (*shared)(void *arg);
    void *shared_arg;
    /* a write of job (kind, id) failed with msg and is being retried; msg NULL: it succeeded
     * again (NULL: nobody to tell) */
    void (*stalled)(void *arg, phev_job_kind kind, int64_t id, const char *msg);
    void *stalled_arg;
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

/* Generates a claimed bank from its stored params and records it: done, failed, cancelled (the
 * cancel flag, or a request made before the claim), or back to queued (the server stops). */
phev_exec_outcome phev_bank_exec(phev_store *s, const store_job *job, const phev_exec_control *ctl);

/* A store write `write(s, arg)` retried as above while it fails with STORE_ERROR; the job it
 * belongs to is reported stalled meanwhile. Returns the write's last result (STORE_ERROR when
 * the server stops first). */
typedef int (*phev_store_write)(phev_store *s, const void *arg);
int phev_exec_write(phev_store *s, const phev_exec_control *ctl, phev_job_kind kind, int64_t id,
                    phev_store_write write, const void *arg);

/* The control's flags as a phev_cancel for the engine: stop or cancel set. */
int phev_exec_halted(void *ctl);

#endif
