/* What every executor shares (runs: run_exec.h, banks: bank_exec.h, sweeps and replacement
 * studies: study_exec.h): the control a worker hands it (cancel and stop flags, callbacks), the
 * outcome it reports and the lifecycle status that outcome ends the job in, and the retried
 * store write.
 *
 * A write that fails (a full disk, a read-only or vanished database file) leaves the job
 * `stalled` (reported through the control's callback, with the store's message) and is retried
 * with growing pauses (PHEV_EXEC_RETRY_FIRST_S doubling up to PHEV_EXEC_RETRY_MAX_S) until it
 * succeeds, when the job goes on where it was, or the server stops, when it resumes from its
 * last commit at the next start: nothing committed is lost and nothing is left `running`. */
#ifndef PHEV_EXEC_H
#define PHEV_EXEC_H

#include <jansson.h>
#include <stdatomic.h>

#include "error.h"
#include "lifecycle.h"
#include "store.h"

/* A crash loses at most this much work; fewer, larger transactions cost less (the store's share
 * of a cheap 1 ms day is then a few percent). */
#define PHEV_EXEC_BATCH_S 0.5
#define PHEV_EXEC_RETRY_FIRST_S 0.1
#define PHEV_EXEC_RETRY_MAX_S 5.0

typedef struct {
    atomic_int *cancel; /* set: stop after the current day, the job becomes cancelled */
    atomic_int *stop;   /* set: stop after the current day, the job goes back to queued */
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
    PHEV_EXEC_FAILED, /* bad snapshot or an engine error: recorded on the job */
    PHEV_EXEC_CANCELLED,
    PHEV_EXEC_REQUEUED, /* stopped by the server's shutdown */
    PHEV_EXEC_GONE,     /* the job was deleted meanwhile */
    PHEV_EXEC_STORE_ERROR,
} phev_exec_outcome;

/* The status a job ends in after the outcome: done, failed, cancelled, queued (requeued); the
 * last two outcomes leave the store as it was (running, shown as the status). */
phev_job_status phev_exec_status(phev_exec_outcome o);
/* The outcome of a store write that was to end the job with `ok`. */
phev_exec_outcome phev_exec_outcome_of(int store_rc, phev_exec_outcome ok);

/* A store write `write(s, arg)` retried as above while it fails with STORE_ERROR; the job it
 * belongs to is reported stalled meanwhile. Returns the write's last result (STORE_ERROR when
 * the server stops first). */
typedef int (*phev_store_write)(phev_store *s, const void *arg);
int phev_exec_write(phev_store *s, const phev_exec_control *ctl, phev_job_kind kind, int64_t id,
                    phev_store_write write, const void *arg);

/* A study's batch (store_study_commit) written as above. */
int phev_exec_study_commit(phev_store *s, const phev_exec_control *ctl, const store_study_batch *b,
                           int *cancelled);

/* The control's flags as a phev_cancel for the engine: stop or cancel set. */
int phev_exec_halted(void *ctl);

/* Seconds of a monotonic clock. */
double phev_exec_now_s(void);
/* The JSON as compact text (PHEV_JSON_FLAGS), the reference released; NULL if j is. */
char *phev_exec_dump(json_t *j);
/* "field: message" (or the message alone) as stored in a job's error. */
void phev_exec_error_text(const phev_error *err, char *buf, size_t n);

#endif
