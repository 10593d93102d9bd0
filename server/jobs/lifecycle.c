#include "lifecycle.h"

#include <string.h>

static const char *const names[PHEV_STATUS_N] = {"queued", "running", "done", "failed",
                                                 "cancelled"};

/* next[from][event]: the status after it, or -1 (illegal). */
#define ILLEGAL (-1)
static const int next[PHEV_STATUS_N][PHEV_EVENT_N] = {
    [PHEV_STATUS_QUEUED] = {[PHEV_EVENT_START] = PHEV_STATUS_RUNNING,
                            [PHEV_EVENT_DONE] = ILLEGAL,
                            [PHEV_EVENT_FAIL] = ILLEGAL,
                            [PHEV_EVENT_STOP] = ILLEGAL,
                            [PHEV_EVENT_CANCELLED] = ILLEGAL,
                            [PHEV_EVENT_CANCEL] = PHEV_STATUS_CANCELLED},
    [PHEV_STATUS_RUNNING] = {[PHEV_EVENT_START] = ILLEGAL,
                             [PHEV_EVENT_DONE] = PHEV_STATUS_DONE,
                             [PHEV_EVENT_FAIL] = PHEV_STATUS_FAILED,
                             [PHEV_EVENT_STOP] = PHEV_STATUS_QUEUED,
                             [PHEV_EVENT_CANCELLED] = PHEV_STATUS_CANCELLED,
                             [PHEV_EVENT_CANCEL] = PHEV_STATUS_RUNNING},
    [PHEV_STATUS_DONE] = {ILLEGAL, ILLEGAL, ILLEGAL, ILLEGAL, ILLEGAL, ILLEGAL},
    [PHEV_STATUS_FAILED] = {ILLEGAL, ILLEGAL, ILLEGAL, ILLEGAL, ILLEGAL, ILLEGAL},
    [PHEV_STATUS_CANCELLED] = {ILLEGAL, ILLEGAL, ILLEGAL, ILLEGAL, ILLEGAL, ILLEGAL},
};

const char *phev_status_name(phev_job_status s) {
    return (unsigned)s < PHEV_STATUS_N ? names[s] : "unknown";
}

int phev_status_parse(const char *name, phev_job_status *out) {
    for (int i = 0; name && i < PHEV_STATUS_N; i++)
        if (!strcmp(name, names[i])) return *out = (phev_job_status)i, 0;
    return -1;
}

const char *phev_status_names(void) {
    return "queued, running, done, failed or cancelled";
}

int phev_job_transition(phev_job_status from, phev_job_event ev, phev_job_status *to,
                        int *requested) {
    if (requested) *requested = 0;
    if ((unsigned)from >= PHEV_STATUS_N || (unsigned)ev >= PHEV_EVENT_N) return -1;
    int n = next[from][ev];
    if (n == ILLEGAL) return -1;
    *to = (phev_job_status)n;
    if (requested) *requested = ev == PHEV_EVENT_CANCEL && from == PHEV_STATUS_RUNNING;
    return 0;
}

int phev_job_can(phev_job_status from, phev_job_status to) {
    phev_job_status t;
    for (int e = 0; e < PHEV_EVENT_N; e++)
        if (!phev_job_transition(from, (phev_job_event)e, &t, NULL) && t == to) return 1;
    return 0;
}

int phev_status_active(phev_job_status s) {
    return s == PHEV_STATUS_QUEUED || s == PHEV_STATUS_RUNNING;
}

int phev_status_final(phev_job_status s) {
    return s == PHEV_STATUS_DONE || s == PHEV_STATUS_FAILED || s == PHEV_STATUS_CANCELLED;
}

const char *phev_job_kind_name(phev_job_kind k) {
    static const char *const kinds[PHEV_JOB_N_KINDS] = {"run", "bank", "sweep",
                                                        "replacement study"};
    return (unsigned)k < PHEV_JOB_N_KINDS ? kinds[k] : "job";
}

const char *phev_executor_name(phev_executor e) {
    static const char *const names[PHEV_EXECUTOR_N] = {"local", "slurm"};
    return (unsigned)e < PHEV_EXECUTOR_N ? names[e] : "local";
}

int phev_executor_parse(const char *name, phev_executor *out) {
    for (int e = 0; name && e < PHEV_EXECUTOR_N; e++)
        if (!strcmp(name, phev_executor_name((phev_executor)e))) return *out = (phev_executor)e, 0;
    return -1;
}
