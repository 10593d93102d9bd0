#include "queue.h"

#include <errno.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "metrics.h"
#include "run_exec.h"
#include "store.h"
#include "study_exec.h"

typedef struct {
    pthread_t thread;
    phev_queue *q;
    int64_t run_id; /* 0 when idle or on a bank; guarded by q->mu */
    int busy;       /* guarded by q->mu */
    atomic_int cancel;
} worker;

struct phev_queue {
    pthread_mutex_t mu;
    pthread_cond_t work;     /* new work, or stopping */
    pthread_cond_t released; /* a worker let go of a run */
    atomic_int stop;
    atomic_uint posted; /* bumped by every notify: helpers of a study go back to the queue */
    int pending;        /* notifications not yet taken */
    int n;
    worker w[];
};

static void deadline_in(struct timespec *ts, long ms) {
    clock_gettime(CLOCK_REALTIME, ts);
    ts->tv_sec += ms / 1000;
    ts->tv_nsec += (ms % 1000) * 1000000L;
    if (ts->tv_nsec >= 1000000000L) {
        ts->tv_sec++;
        ts->tv_nsec -= 1000000000L;
    }
}

/* Claims under the queue lock, so that a cancel never falls between the claim and the worker
 * recording which run it holds. */
static int claim_run(worker *w, phev_store *s, store_claim *c) {
    phev_queue *q = w->q;
    pthread_mutex_lock(&q->mu);
    int rc = store_run_claim(s, c);
    if (rc == STORE_OK) {
        w->run_id = c->id;
        w->busy = 1;
        atomic_store(&w->cancel, 0);
    }
    pthread_mutex_unlock(&q->mu);
    return rc;
}

static void let_go(worker *w) {
    pthread_mutex_lock(&w->q->mu);
    w->run_id = 0;
    w->busy = 0;
    pthread_cond_broadcast(&w->q->released);
    pthread_mutex_unlock(&w->q->mu);
}

static void set_busy(worker *w, int busy) {
    pthread_mutex_lock(&w->q->mu);
    w->busy = busy;
    pthread_mutex_unlock(&w->q->mu);
}

static const char *outcome_status(phev_exec_outcome o) {
    return o == PHEV_EXEC_DONE ? "done" : o == PHEV_EXEC_FAILED ? "failed" : "cancelled";
}

/* Wakes the idle workers (without posting work) so that they join a study just opened. */
static void wake_idle(void *arg) {
    phev_queue *q = arg;
    pthread_mutex_lock(&q->mu);
    pthread_cond_broadcast(&q->work);
    pthread_mutex_unlock(&q->mu);
}

/* A sweep or a replacement study (after banks and runs), else a hand with one. */
static int study_once(worker *w, phev_store *s) {
    phev_exec_control ctl = {&w->cancel, &w->q->stop, &w->q->posted, wake_idle, w->q};
    store_study_claim sc;
    if (store_study_claim_next(s, &sc) != STORE_OK) {
        if (!phev_study_open()) return 0; /* an idle worker is not counted busy */
        set_busy(w, 1);
        int helped = phev_study_help(s, &ctl);
        set_busy(w, 0);
        return helped;
    }
    set_busy(w, 1);
    phev_exec_outcome o = phev_study_exec(s, &sc, &ctl);
    if (o == PHEV_EXEC_STORE_ERROR)
        fprintf(stderr, "phevlife serve: %s %lld: the store failed; it resumes at restart\n",
                sc.kind == STORE_SWEEP ? "sweep" : "replace study", (long long)sc.id);
    store_study_claim_free(&sc);
    set_busy(w, 0);
    return 1;
}

/* One unit of work if there is any: 1 if something was done, 0 if the queue was empty. */
static int work_once(worker *w, phev_store *s) {
    int64_t bank_id;
    char *params;
    if (store_bank_claim(s, &bank_id, &params) == STORE_OK) {
        set_busy(w, 1);
        phev_bank_exec(s, bank_id, params);
        free(params);
        set_busy(w, 0);
        return 1;
    }
    store_claim c;
    if (claim_run(w, s, &c) != STORE_OK) return study_once(w, s);
    phev_exec_control ctl = {&w->cancel, &w->q->stop, NULL, NULL, NULL};
    phev_exec_outcome o = phev_run_exec(s, &c, &ctl);
    if (o == PHEV_EXEC_DONE || o == PHEV_EXEC_FAILED || o == PHEV_EXEC_CANCELLED)
        phev_metrics_runs_finished(outcome_status(o));
    if (o == PHEV_EXEC_STORE_ERROR)
        fprintf(stderr, "phevlife serve: run %lld: the store failed; it resumes at restart\n",
                (long long)c.id);
    store_claim_free(&c);
    let_go(w);
    return 1;
}

static void wait_for_work(phev_queue *q) {
    pthread_mutex_lock(&q->mu);
    if (!q->pending && !atomic_load(&q->stop)) {
        struct timespec ts;
        deadline_in(&ts, PHEV_QUEUE_POLL_S * 1000L);
        pthread_cond_timedwait(&q->work, &q->mu, &ts);
    }
    if (q->pending > 0) q->pending--;
    pthread_mutex_unlock(&q->mu);
}

static void *worker_main(void *arg) {
    worker *w = arg;
    phev_store *s = phev_store_thread();
    while (s && !atomic_load(&w->q->stop))
        if (!work_once(w, s)) wait_for_work(w->q);
    phev_store_close_thread();
    return NULL;
}

int phev_queue_start(int workers, phev_queue **out) {
    if (workers < 1) workers = 1;
    if (workers > PHEV_QUEUE_MAX_WORKERS) workers = PHEV_QUEUE_MAX_WORKERS;
    phev_queue *q = calloc(1, sizeof *q + (size_t)workers * sizeof(worker));
    if (!q) return -1;
    pthread_mutex_init(&q->mu, NULL);
    pthread_cond_init(&q->work, NULL);
    pthread_cond_init(&q->released, NULL);
    q->n = workers;
    for (int i = 0; i < workers; i++) {
        q->w[i].q = q;
        if (pthread_create(&q->w[i].thread, NULL, worker_main, &q->w[i])) {
            q->n = i;
            phev_queue_stop(q);
            return -1;
        }
    }
    *out = q;
    return 0;
}

void phev_queue_notify(phev_queue *q) {
    atomic_fetch_add(&q->posted, 1);
    pthread_mutex_lock(&q->mu);
    if (q->pending < q->n) q->pending++;
    pthread_cond_signal(&q->work);
    pthread_mutex_unlock(&q->mu);
}

static worker *holder(phev_queue *q, int64_t run_id) {
    for (int i = 0; i < q->n; i++)
        if (q->w[i].run_id == run_id) return &q->w[i];
    return NULL;
}

int phev_queue_cancel(phev_queue *q, int64_t run_id, int timeout_ms) {
    struct timespec ts;
    deadline_in(&ts, timeout_ms);
    pthread_mutex_lock(&q->mu);
    worker *w = holder(q, run_id);
    if (w) atomic_store(&w->cancel, 1);
    int rc = 0;
    while ((w = holder(q, run_id)) && rc != ETIMEDOUT)
        rc = pthread_cond_timedwait(&q->released, &q->mu, &ts);
    int released = holder(q, run_id) == NULL;
    pthread_mutex_unlock(&q->mu);
    return released;
}

int phev_queue_busy(phev_queue *q) {
    pthread_mutex_lock(&q->mu);
    int n = 0;
    for (int i = 0; i < q->n; i++) n += q->w[i].busy;
    pthread_mutex_unlock(&q->mu);
    return n;
}

int phev_queue_workers(const phev_queue *q) {
    return q->n;
}

void phev_queue_stop(phev_queue *q) {
    if (!q) return;
    pthread_mutex_lock(&q->mu);
    atomic_store(&q->stop, 1);
    pthread_cond_broadcast(&q->work);
    pthread_mutex_unlock(&q->mu);
    for (int i = 0; i < q->n; i++) pthread_join(q->w[i].thread, NULL);
    pthread_cond_destroy(&q->work);
    pthread_cond_destroy(&q->released);
    pthread_mutex_destroy(&q->mu);
    free(q);
}
