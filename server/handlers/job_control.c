#include "job_control.h"

#include "queue.h"
#include "store.h"

void phev_reply_queue_full(phev_request *rq, phev_response *rs, const char *what) {
    phev_reply_problem(rs, 429, NULL,
                       "your team already has %d queued %s (the limit, --max-queued); wait for "
                       "some to start",
                       rq->srv->cfg.max_queued, what);
    phev_add_header(rs, "Retry-After", "10");
}

int phev_job_stop(phev_request *rq, phev_response *rs, phev_job_kind kind, int64_t id,
                  const char *what, phev_job_status *was, int *released) {
    phev_store *s = phev_store_thread();
    int rc = s ? store_job_cancel(s, kind, rq->team_id, id, was) : STORE_ERROR;
    if (rc == STORE_NOT_FOUND)
        return phev_reply_problem(rs, 404, NULL, "no %s '%s'", what, rq->params[0]), -1;
    if (rc != STORE_OK) return phev_reply_store_error(rs), -1;
    *released = *was != PHEV_STATUS_RUNNING ||
                phev_queue_cancel(rq->srv->queue, kind, id, PHEV_CANCEL_WAIT_MS);
    return 0;
}

int phev_job_cancel(phev_request *rq, phev_response *rs, phev_job_kind kind, int64_t id,
                    const char *what, int *released) {
    phev_job_status was;
    if (phev_job_stop(rq, rs, kind, id, what, &was, released)) return -1;
    if (!phev_status_active(was))
        return phev_reply_problem(rs, 409, NULL, "%s '%s' is already %s", what, rq->params[0],
                                  phev_status_name(was)),
               -1;
    return 0;
}
