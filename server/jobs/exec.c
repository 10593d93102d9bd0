#include "exec.h"

#include <math.h>
#include <stdio.h>
#include <time.h>

#include "day_json.h"

double phev_exec_now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

char *phev_exec_dump(json_t *j) {
    char *s = j ? json_dumps(j, PHEV_JSON_FLAGS) : NULL;
    json_decref(j);
    return s;
}

void phev_exec_error_text(const phev_error *err, char *buf, size_t n) {
    snprintf(buf, n, "%s%s%s", err->field, *err->field ? ": " : "", err->message);
}

phev_job_status phev_exec_status(phev_exec_outcome o) {
    static const phev_job_status status[] = {[PHEV_EXEC_DONE] = PHEV_STATUS_DONE,
                                             [PHEV_EXEC_FAILED] = PHEV_STATUS_FAILED,
                                             [PHEV_EXEC_CANCELLED] = PHEV_STATUS_CANCELLED,
                                             [PHEV_EXEC_REQUEUED] = PHEV_STATUS_QUEUED,
                                             [PHEV_EXEC_GONE] = PHEV_STATUS_RUNNING,
                                             [PHEV_EXEC_STORE_ERROR] = PHEV_STATUS_RUNNING};
    return status[o];
}

phev_exec_outcome phev_exec_outcome_of(int rc, phev_exec_outcome ok) {
    return rc == STORE_OK ? ok : rc == STORE_NOT_FOUND ? PHEV_EXEC_GONE : PHEV_EXEC_STORE_ERROR;
}

int phev_exec_halted(void *arg) {
    const phev_exec_control *ctl = arg;
    return atomic_load(ctl->stop) || (ctl->cancel && atomic_load(ctl->cancel));
}

/* Sleeps `seconds` in short steps, returning early (1) when the server stops. */
static int pause_unless_stopped(const phev_exec_control *ctl, double seconds) {
    const struct timespec step = {0, 50000000L};
    for (double slept = 0.0; slept < seconds; slept += 0.05) {
        if (atomic_load(ctl->stop)) return 1;
        nanosleep(&step, NULL);
    }
    return atomic_load(ctl->stop);
}

/* A write that fails for a passing reason (a full disk being cleared, a long lock held elsewhere
 * beyond the busy timeout) is retried with growing pauses, so that a job is never left
 * `running` with nobody working on it; meanwhile it is reported stalled with the reason. */
int phev_exec_write(phev_store *s, const phev_exec_control *ctl, phev_job_kind kind, int64_t id,
                    phev_store_write write, const void *arg) {
    int rc = write(s, arg), stalled = 0;
    for (double pause = PHEV_EXEC_RETRY_FIRST_S; rc == STORE_ERROR;
         pause = fmin(2.0 * pause, PHEV_EXEC_RETRY_MAX_S)) {
        stalled = 1;
        if (ctl->stalled) ctl->stalled(ctl->stalled_arg, kind, id, store_last_error(s));
        if (pause_unless_stopped(ctl, pause)) break;
        rc = write(s, arg);
    }
    if (stalled && rc != STORE_ERROR && ctl->stalled)
        ctl->stalled(ctl->stalled_arg, kind, id, NULL);
    return rc;
}

typedef struct {
    const store_study_batch *batch;
    int *cancelled;
} study_write;

static int write_study(phev_store *s, const void *arg) {
    const study_write *w = arg;
    return store_study_commit(s, w->batch, w->cancelled);
}

int phev_exec_study_commit(phev_store *s, const phev_exec_control *ctl, const store_study_batch *b,
                           int *cancelled) {
    study_write w = {b, cancelled};
    return phev_exec_write(s, ctl, store_study_job(b->kind), b->id, write_study, &w);
}
