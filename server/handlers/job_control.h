/* Cancel and delete, the same for every job kind (runs, banks, sweeps, replacement studies):
 * the lifecycle's cancel in the store, then the workers holding the job are asked to stop. */
#ifndef PHEV_JOB_CONTROL_H
#define PHEV_JOB_CONTROL_H

#include <stdint.h>

#include "http.h"
#include "lifecycle.h"

/* How long cancel and delete wait for the worker to let go of a running job. */
#define PHEV_CANCEL_WAIT_MS 5000

/* Cancels the team's job (kind, id; `what` and the path's id name it in a 404) and, if it was
 * running, asks its workers to stop, waiting up to PHEV_CANCEL_WAIT_MS: 0 with
 * *was (the status it had) and *released (no worker holds it any more), or -1 after replying
 * (404, or the store's error). */
int phev_job_stop(phev_request *rq, phev_response *rs, phev_job_kind kind, int64_t id,
                  const char *what, phev_job_status *was, int *released);
/* 429 with Retry-After: the team has --max-queued jobs of this kind (`what`: "runs") queued. */
void phev_reply_queue_full(phev_request *rq, phev_response *rs, const char *what);
/* POST .../cancel: phev_job_stop, then 409 if the job had already finished. 0 when the caller
 * replies with the job (200 if released, else 202: its worker is still finishing a day), -1
 * after replying. */
int phev_job_cancel(phev_request *rq, phev_response *rs, phev_job_kind kind, int64_t id,
                    const char *what, int *released);

#endif
