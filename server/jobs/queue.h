/* The job queue: N worker threads taking work from the store: queued runs and banks, fairly
 * across teams (store_job_claim: the team with the fewest running jobs first, then the oldest
 * job of either kind), then sweeps and replacement studies, which every otherwise idle worker
 * helps with (study_exec.h). Each worker computes with its own store connection (run_exec.h).
 * Posting work wakes a worker; workers also poll the store every PHEV_QUEUE_POLL_S in case work
 * arrived from elsewhere. A NULL queue (a server without workers: tests, fuzzing) accepts every
 * call and does nothing. */
#ifndef PHEV_QUEUE_H
#define PHEV_QUEUE_H

#include <stddef.h>
#include <stdint.h>

#include "lifecycle.h"
#include "slurm_exec.h"

#define PHEV_QUEUE_MAX_WORKERS 256
#define PHEV_QUEUE_POLL_S 1

typedef struct phev_queue phev_queue;

int phev_queue_start(int workers, phev_queue **out);
/* Hands the Slurm studies to x (jobs/slurm_exec.h), which the queue then owns: notified with
 * the workers, cancelled through phev_queue_cancel, stopped and freed with the queue. */
void phev_queue_set_slurm(phev_queue *q, phev_slurm_exec *x);
/* Whether the server can run studies on Slurm. */
int phev_queue_has_slurm(const phev_queue *q);
/* Its Slurm executor, or NULL. */
phev_slurm_exec *phev_queue_slurm(const phev_queue *q);
/* New work is in the store. */
void phev_queue_notify(phev_queue *q);
/* Makes the workers computing job (kind, id) stop it before their next simulated day, cycle
 * attempt or study item (the store must already hold the cancel request) and waits up to
 * timeout_ms for them to let go. 1 when no worker holds the job any more, 0 on timeout. */
int phev_queue_cancel(phev_queue *q, phev_job_kind kind, int64_t id, int timeout_ms);
/* Whether a worker's write of job (kind, id) is failing and being retried: 1 with the store's
 * message in msg, else 0. */
int phev_queue_stalled(phev_queue *q, phev_job_kind kind, int64_t id, char *msg, size_t n);
/* Workers currently computing. */
int phev_queue_busy(phev_queue *q);
int phev_queue_workers(const phev_queue *q);
/* Stops every worker before its next simulated day (or cycle attempt, or study item) and waits
 * for them: runs and banks are checkpointed back to `queued`, studies keep their committed items
 * and go back to `queued`; each resumes at the next start. The queue still answers the other
 * calls (HTTP threads may still be asking) until phev_queue_free. */
void phev_queue_stop(phev_queue *q);
void phev_queue_free(phev_queue *q);

#endif
