/* The one lifecycle of every job the service computes (runs, banks, sweeps, replacement
 * studies): its status and the transitions between them, used by the store (which writes them),
 * the queue and executors (which cause them), the handlers (which answer by them) and the
 * metrics (which count them).
 *
 *     queued --start--> running --done--> done
 *       |                  |----fail----> failed
 *       |                  |----stop----> queued     (the server stops; resumes at next start)
 *       |                  `--cancelled-> cancelled  (the worker honours a cancel request)
 *       `----cancel------> cancelled
 *
 * Cancelling a running job only requests it (the worker stops before its next day, cycle
 * attempt or item); cancelling a finished job is illegal (409). A job may be deleted in any
 * status (a running one is asked to stop first). After a crash, running jobs go back to queued
 * (those with a cancel request become cancelled). No SQL, HTTP or JSON here. */
#ifndef PHEV_LIFECYCLE_H
#define PHEV_LIFECYCLE_H

/* What a worker holds. */
typedef enum {
    PHEV_JOB_RUN,
    PHEV_JOB_BANK,
    PHEV_JOB_SWEEP,
    PHEV_JOB_REPLACE,
    PHEV_JOB_N_KINDS
} phev_job_kind;

typedef enum {
    PHEV_STATUS_QUEUED,
    PHEV_STATUS_RUNNING,
    PHEV_STATUS_DONE,
    PHEV_STATUS_FAILED,
    PHEV_STATUS_CANCELLED,
    PHEV_STATUS_N
} phev_job_status;

typedef enum {
    PHEV_EVENT_START,     /* a worker claims it */
    PHEV_EVENT_DONE,      /* computed to the end */
    PHEV_EVENT_FAIL,      /* an error recorded on the job */
    PHEV_EVENT_STOP,      /* the server stops, or restarts after a crash: back to the queue */
    PHEV_EVENT_CANCELLED, /* the worker honoured a cancel request */
    PHEV_EVENT_CANCEL,    /* a client asks */
    PHEV_EVENT_N
} phev_job_event;

/* "queued", "running", "done", "failed", "cancelled" (the API's and the database's names). */
const char *phev_status_name(phev_job_status s);
/* 0 with *out set, or -1 for a name that is none of them. */
int phev_status_parse(const char *name, phev_job_status *out);
/* The names joined for a message: "queued, running, done, failed or cancelled". */
const char *phev_status_names(void);

/* The status after `ev` in status `from`: 0 with *to set, -1 when the event is illegal there.
 * PHEV_EVENT_CANCEL of a running job leaves it running (*to = running) and sets *requested: the
 * worker then ends it with PHEV_EVENT_CANCELLED. */
int phev_job_transition(phev_job_status from, phev_job_event ev, phev_job_status *to,
                        int *requested);

/* Whether some event leads from `from` to `to` (a worker's end of a job: done, failed,
 * cancelled, queued; running -> running is a cancel request). */
int phev_job_can(phev_job_status from, phev_job_status to);

/* Queued or running: a job that holds what it was made from (a vehicle, a bank) in use. */
int phev_status_active(phev_job_status s);
/* Done, failed or cancelled: finished_at is set. */
int phev_status_final(phev_job_status s);

/* A job kind's name in messages and metrics: "run", "bank", "sweep", "replacement study". */
const char *phev_job_kind_name(phev_job_kind k);

/* Where a sweep or replacement study is computed (issue 16): on the server's worker threads, or
 * as Slurm job arrays (jobs/slurm_exec.h). Chosen per job when it is created; it never changes. */
typedef enum { PHEV_EXECUTOR_LOCAL, PHEV_EXECUTOR_SLURM, PHEV_EXECUTOR_N } phev_executor;

/* "local", "slurm" (the API's and the database's names). */
const char *phev_executor_name(phev_executor e);
/* 0 with *out set, or -1 for a name that is neither. */
int phev_executor_parse(const char *name, phev_executor *out);

#endif
