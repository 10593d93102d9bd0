#include "queue.h"

#include <errno.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bank_exec.h"
#include "metrics.h"
#include "run_exec.h"
#include "slurm_exec.h"
#include "store.h"
#include "study_exec.h"

#define STALL_MSG_MAX 512

typedef struct {
    pthread_t thread;
    phev_queue *q;
    /* what the worker holds (runs and banks; studies are found through study_exec.h) and
     * whether its writes are stalled: guarded by q->mu */
    int holds;
    phev_job_kind kind;
    int64_t id;
    int busy;
    int stalled;
    phev_job_kind stalled_kind;
    int64_t stalled_id;
    char stall_msg[STALL_MSG_MAX];
    atomic_int cancel;
} worker;

struct phev_queue {
    pthread_mutex_t mu;
    pthread_cond_t work;     /* new work, or stopping */
    pthread_cond_t released; /* a worker let go of a job */
    atomic_int stop;
    atomic_uint posted;     /* bumped by every notify: helpers of a study go back to the queue */
    int pending;            /* notifications not yet taken */
    int stopped;            /* the workers are joined (only the stopping thread touches it) */
    phev_slurm_exec *slurm; /* NULL: no Slurm */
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
 * recording which job it holds. */
static int claim_job(worker *w, phev_store *s, store_job *j) {
    phev_queue *q = w->q;
    pthread_mutex_lock(&q->mu);
    int rc = store_job_claim(s, j);
    if (rc == STORE_OK) {
        w->holds = 1;
        w->kind = j->kind == STORE_JOB_RUN ? PHEV_JOB_RUN : PHEV_JOB_BANK;
        w->id = j->kind == STORE_JOB_RUN ? j->run.id : j->bank_id;
        w->busy = 1;
        atomic_store(&w->cancel, 0);
    }
    pthread_mutex_unlock(&q->mu);
    return rc;
}

static void let_go(worker *w) {
    pthread_mutex_lock(&w->q->mu);
    w->holds = 0;
    w->busy = 0;
    w->stalled = 0;
    pthread_cond_broadcast(&w->q->released);
    pthread_mutex_unlock(&w->q->mu);
}

static void set_busy(worker *w, int busy) {
    pthread_mutex_lock(&w->q->mu);
    w->busy = busy;
    if (!busy) w->stalled = 0;
    pthread_mutex_unlock(&w->q->mu);
}

static void on_stalled(void *arg, phev_job_kind kind, int64_t id, const char *msg) {
    worker *w = arg;
    pthread_mutex_lock(&w->q->mu);
    w->stalled = msg != NULL;
    w->stalled_kind = kind;
    w->stalled_id = id;
    snprintf(w->stall_msg, sizeof w->stall_msg, "%s", msg ? msg : "");
    pthread_mutex_unlock(&w->q->mu);
}

/* Wakes the idle workers (without posting work) so that they join a study just opened. */
static void wake_idle(void *arg) {
    phev_queue *q = arg;
    pthread_mutex_lock(&q->mu);
    pthread_cond_broadcast(&q->work);
    pthread_mutex_unlock(&q->mu);
}

static phev_exec_control control_of(worker *w, int with_posted) {
    phev_exec_control ctl = {&w->cancel,
                             &w->q->stop,
                             with_posted ? &w->q->posted : NULL,
                             with_posted ? wake_idle : NULL,
                             w->q,
                             on_stalled,
                             w};
    return ctl;
}

/* A sweep or a replacement study (after runs and banks), else a hand with one. */
static int study_once(worker *w, phev_store *s) {
    phev_exec_control ctl = control_of(w, 1);
    store_study_claim sc;
    if (store_study_claim_next(s, PHEV_EXECUTOR_LOCAL, &sc) != STORE_OK) {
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
    store_job j;
    if (claim_job(w, s, &j) != STORE_OK) return study_once(w, s);
    phev_exec_control ctl = control_of(w, 0);
    phev_exec_outcome o;
    if (j.kind == STORE_JOB_BANK) {
        o = phev_bank_exec(s, &j, &ctl);
    } else {
        o = phev_run_exec(s, &j.run, &ctl);
        if (phev_status_final(phev_exec_status(o))) phev_metrics_runs_finished(phev_exec_status(o));
    }
    if (o == PHEV_EXEC_STORE_ERROR)
        fprintf(stderr, "phevlife serve: %s %lld: the store failed; it resumes at restart\n",
                phev_job_kind_name(j.kind == STORE_JOB_BANK ? PHEV_JOB_BANK : PHEV_JOB_RUN),
                (long long)w->id);
    store_job_free(&j);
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
            phev_queue_free(q);
            return -1;
        }
    }
    *out = q;
    return 0;
}

void phev_queue_set_slurm(phev_queue *q, phev_slurm_exec *x) {
    q->slurm = x;
}

int phev_queue_has_slurm(const phev_queue *q) {
    return q && q->slurm;
}

phev_slurm_exec *phev_queue_slurm(const phev_queue *q) {
    return q ? q->slurm : NULL;
}

void phev_queue_notify(phev_queue *q) {
    if (!q) return;
    phev_slurm_exec_notify(q->slurm);
    atomic_fetch_add(&q->posted, 1);
    pthread_mutex_lock(&q->mu);
    if (q->pending < q->n) q->pending++;
    pthread_cond_signal(&q->work);
    pthread_mutex_unlock(&q->mu);
}

static worker *holder(phev_queue *q, phev_job_kind kind, int64_t id) {
    for (int i = 0; i < q->n; i++)
        if (q->w[i].holds && q->w[i].kind == kind && q->w[i].id == id) return &q->w[i];
    return NULL;
}

/* A study is held by whichever workers compute it; study_exec.h halts it and counts them. */
static int cancel_study(phev_queue *q, phev_job_kind kind, int64_t id, int timeout_ms) {
    store_study_kind sk = kind == PHEV_JOB_SWEEP ? STORE_SWEEP : STORE_REPLACE;
    phev_slurm_exec *slurm = q ? q->slurm : NULL;
    phev_study_halt(sk, id);
    phev_slurm_exec_halt(slurm, sk, id);
    const struct timespec step = {0, 10000000L};
    for (int waited = 0; phev_study_workers(sk, id) > 0 || phev_slurm_exec_holds(slurm, sk, id);
         waited += 10) {
        if (waited >= timeout_ms) return 0;
        nanosleep(&step, NULL);
    }
    return 1;
}

int phev_queue_cancel(phev_queue *q, phev_job_kind kind, int64_t id, int timeout_ms) {
    if (kind == PHEV_JOB_SWEEP || kind == PHEV_JOB_REPLACE)
        return cancel_study(q, kind, id, timeout_ms);
    if (!q) return 1;
    struct timespec ts;
    deadline_in(&ts, timeout_ms);
    pthread_mutex_lock(&q->mu);
    worker *w = holder(q, kind, id);
    if (w) atomic_store(&w->cancel, 1);
    int rc = 0;
    while ((w = holder(q, kind, id)) && rc != ETIMEDOUT)
        rc = pthread_cond_timedwait(&q->released, &q->mu, &ts);
    int released = holder(q, kind, id) == NULL;
    pthread_mutex_unlock(&q->mu);
    return released;
}

int phev_queue_stalled(phev_queue *q, phev_job_kind kind, int64_t id, char *msg, size_t n) {
    if (!q) return 0;
    int found = 0;
    pthread_mutex_lock(&q->mu);
    for (int i = 0; i < q->n && !found; i++) {
        const worker *w = &q->w[i];
        if (w->stalled && w->stalled_kind == kind && w->stalled_id == id) {
            found = 1;
            if (msg && n) snprintf(msg, n, "%s", w->stall_msg);
        }
    }
    pthread_mutex_unlock(&q->mu);
    return found;
}

int phev_queue_busy(phev_queue *q) {
    if (!q) return 0;
    pthread_mutex_lock(&q->mu);
    int n = 0;
    for (int i = 0; i < q->n; i++) n += q->w[i].busy;
    pthread_mutex_unlock(&q->mu);
    return n;
}

int phev_queue_workers(const phev_queue *q) {
    return q ? q->n : 0;
}

void phev_queue_stop(phev_queue *q) {
    if (!q || q->stopped) return;
    pthread_mutex_lock(&q->mu);
    atomic_store(&q->stop, 1);
    pthread_cond_broadcast(&q->work);
    pthread_mutex_unlock(&q->mu);
    for (int i = 0; i < q->n; i++) pthread_join(q->w[i].thread, NULL);
    phev_slurm_exec_stop(q->slurm);
    q->stopped = 1;
}

void phev_queue_free(phev_queue *q) {
    if (!q) return;
    phev_queue_stop(q);
    phev_slurm_exec_free(q->slurm);
    pthread_cond_destroy(&q->work);
    pthread_cond_destroy(&q->released);
    pthread_mutex_destroy(&q->mu);
    free(q);
}
