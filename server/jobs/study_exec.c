#include "study_exec.h"

#include <jansson.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bank_cache.h"
#include "day_json.h"
#include "run_json.h"
#include "sweep_json.h"

typedef struct {
    json_t *snapshot, *spec_json;
    phev_run_inputs in;
    int has_inputs;
    const phev_bank *bank;
    phev_run_spec base;
    phev_sweep_params sweep;
    phev_sweep_spec spec;
    phev_replace_params replace;
    /* asked by the engine between days: the server stops or the study halts (a cancel, a
     * failure of another worker) */
    phev_cancel cancel;
    const phev_exec_control *ctl;
    const atomic_int *halt;
} study_state;

static int study_halted(void *arg) {
    const study_state *x = arg;
    return (x->ctl && atomic_load(x->ctl->stop)) || (x->halt && atomic_load(x->halt));
}

typedef struct {
    int n;
    int idx[PHEV_STUDY_BATCH_ITEMS];
    char *body[PHEV_STUDY_BATCH_ITEMS];
    double started, compute_s;
} study_batch;

static void batch_clear(study_batch *b) {
    for (int i = 0; i < b->n; i++) free(b->body[i]);
    b->n = 0;
    b->compute_s = 0.0;
    b->started = phev_exec_now_s();
}

/* An empty batch, its clock started. */
static void batch_init(study_batch *b) {
    memset(b, 0, sizeof *b);
    batch_clear(b);
}

static void state_free(study_state *x) {
    phev_sweep_params_free(&x->sweep);
    phev_replace_params_free(&x->replace);
    phev_bank_cache_release(x->bank);
    if (x->has_inputs) phev_run_inputs_free(&x->in);
    json_decref(x->spec_json);
    json_decref(x->snapshot);
}

static int prepare(study_state *x, store_study_kind kind, const char *snapshot, const char *spec,
                   phev_error *err) {
    json_error_t jerr;
    x->snapshot = json_loads(snapshot, JSON_REJECT_DUPLICATES, &jerr);
    if (!x->snapshot) return phev_fail(err, "/snapshot", "unreadable snapshot: %s", jerr.text);
    x->spec_json = json_loads(spec, JSON_REJECT_DUPLICATES, &jerr);
    if (!x->spec_json) return phev_fail(err, "/spec", "unreadable spec: %s", jerr.text);
    if (phev_run_inputs_from_json(x->snapshot, &x->in, err)) return -1;
    x->has_inputs = 1;
    if (x->in.bank_json && !(x->bank = phev_bank_cache_get(x->in.bank_json, err))) return -1;
    x->base = phev_run_inputs_spec(&x->in, x->bank);
    x->cancel = (phev_cancel){study_halted, x};
    x->base.cancel = x->ctl || x->halt ? &x->cancel : NULL;
    if (kind == STORE_REPLACE) return phev_replace_params_from_json(x->spec_json, &x->replace, err);
    if (phev_sweep_params_from_json(x->spec_json, &x->sweep, err)) return -1;
    x->spec.base = x->base;
    phev_sweep_params_apply(&x->sweep, &x->spec);
    return phev_sweep_check(&x->spec, err);
}

json_t *phev_study_cell_day(const char *snapshot, const char *spec, long index, phev_error *err) {
    study_state x;
    memset(&x, 0, sizeof x);
    json_t *out = NULL;
    phev_day_result d;
    phev_profile p;
    if (!prepare(&x, STORE_SWEEP, snapshot, spec, err) &&
        !phev_sweep_cell_day(&x.spec, index, &d, &p, err)) {
        out = phev_day_to_json(&d, &p);
        phev_profile_free(&p);
    }
    state_free(&x);
    return out;
}

/* The bounds, one per grid price (the grid axis, else the base price), as a JSON text. */
static char *compute_bounds(study_state *x, phev_error *err) {
    const phev_axis *grid = NULL;
    for (int a = 0; a < x->spec.n_axes; a++)
        if (x->spec.axes[a].kind == PHEV_AXIS_GRID) grid = &x->spec.axes[a];
    int ng = grid ? grid->n : 1;
    json_t *out = json_array();
    for (int g = 0; g < ng; g++) {
        if (study_halted(x)) {
            json_decref(out);
            phev_fail(err, PHEV_CANCELLED_FIELD, "stopped before grid price %d", g);
            return NULL;
        }
        phev_ratio_bounds b;
        double price = grid ? grid->values[g] : x->base.prices->grid_per_kwh;
        if (phev_ratio_bounds_find(&x->base, price, x->sweep.ratio_lo, x->sweep.ratio_hi,
                                   PHEV_STUDY_BOUNDS_SCAN, PHEV_STUDY_BOUNDS_TOL, &b, err)) {
            json_decref(out);
            return NULL;
        }
        json_array_append_new(out, phev_ratio_bounds_to_json(&b));
    }
    char *text = phev_exec_dump(out);
    if (!text) phev_fail(err, "/bounds", "out of memory");
    return text;
}

static int commit(phev_store *s, const store_study_claim *c, study_batch *b, const char *bounds,
                  phev_job_status status, const char *error, int *cancelled,
                  const phev_exec_control *ctl) {
    store_study_batch sb = {.kind = c->kind,
                            .id = c->id,
                            .n = b->n,
                            .idx = b->idx,
                            .body = (const char *const *)b->body,
                            .bounds = bounds,
                            .compute_s = b->compute_s,
                            .status = status,
                            .error = error};
    int rc = phev_exec_study_commit(s, ctl, &sb, cancelled);
    batch_clear(b);
    return rc;
}

/* ------------------------------------------------------------------------------------------ */
/* A study shared by the workers                                                              */

/* Why the workers on a study stop before its last item. */
typedef enum { HALT_NONE, HALT_FAILED, HALT_CANCELLED, HALT_GONE, HALT_STORE } halt_reason;

/* A claimed study while workers compute it: its owner (the worker that claimed it) and any idle
 * worker that joins take the next item not yet committed from one counter, compute it alone
 * from (spec, index) and commit it with their own batches, so a study's items come out the
 * same with any number of workers; the last worker to leave ends the study. */
typedef struct study_job {
    store_study_claim c;    /* own copies of the texts */
    unsigned char *stored;  /* 1 for each item committed before the claim */
    atomic_int next;        /* the next index to hand out */
    atomic_int halt;        /* a halt_reason */
    int workers;            /* guarded by jobs_mu */
    int finishing;          /* its last worker is ending it; guarded by jobs_mu */
    char error[600];        /* the first failure; guarded by jobs_mu */
    struct study_job *link; /* guarded by jobs_mu */
    pthread_mutex_t horizon_mu;
    int horizon; /* a replacement study's, once resolved; guarded by horizon_mu */
} study_job;

static pthread_mutex_t jobs_mu = PTHREAD_MUTEX_INITIALIZER;
static study_job *jobs;

static void on_stored(void *ctx, int idx) {
    study_job *j = ctx;
    if (idx >= 0 && idx < j->c.items_total) j->stored[idx] = 1;
}

static void job_free(study_job *j) {
    if (!j) return;
    pthread_mutex_destroy(&j->horizon_mu);
    store_study_claim_free(&j->c);
    free(j->stored);
    free(j);
}

static char *dup_text(const char *t, int *ok) {
    char *d = t ? strdup(t) : NULL;
    if (t && !d) *ok = 0;
    return d;
}

/* The job of a claim, with the items already stored; NULL on a store or memory failure. */
static study_job *job_new(phev_store *s, const store_study_claim *c) {
    study_job *j = calloc(1, sizeof *j);
    if (!j) return NULL;
    pthread_mutex_init(&j->horizon_mu, NULL);
    int ok = 1;
    j->c = *c;
    j->c.snapshot = dup_text(c->snapshot, &ok);
    j->c.spec = dup_text(c->spec, &ok);
    j->c.bounds = dup_text(c->bounds, &ok);
    j->stored = calloc((size_t)(c->items_total > 0 ? c->items_total : 1), 1);
    if (!ok || !j->stored || store_study_indices(s, c->id, on_stored, j) != STORE_OK) {
        job_free(j);
        return NULL;
    }
    j->workers = 1;
    return j;
}

static void job_publish(study_job *j) {
    pthread_mutex_lock(&jobs_mu);
    j->link = jobs;
    jobs = j;
    pthread_mutex_unlock(&jobs_mu);
}

/* A published job with items left to hand out; NULL if none (the caller holds jobs_mu). */
static study_job *open_job(void) {
    study_job *j = jobs;
    while (j &&
           (j->finishing || atomic_load(&j->halt) || atomic_load(&j->next) >= j->c.items_total))
        j = j->link;
    return j;
}

int phev_study_open(void) {
    pthread_mutex_lock(&jobs_mu);
    int open = open_job() != NULL;
    pthread_mutex_unlock(&jobs_mu);
    return open;
}

/* A published job with items left, now with one more worker; NULL if none. */
static study_job *job_join(void) {
    pthread_mutex_lock(&jobs_mu);
    study_job *j = open_job();
    if (j) j->workers++;
    pthread_mutex_unlock(&jobs_mu);
    return j;
}

/* 1 when the caller was the job's last worker: it then ends the job, which nobody else joins,
 * and unpublishes it (job_unpublish) once the end is recorded. */
static int job_leave(study_job *j) {
    pthread_mutex_lock(&jobs_mu);
    int last = --j->workers == 0;
    if (last) j->finishing = 1;
    pthread_mutex_unlock(&jobs_mu);
    return last;
}

static void job_unpublish(study_job *j) {
    pthread_mutex_lock(&jobs_mu);
    for (study_job **p = &jobs; *p; p = &(*p)->link)
        if (*p == j) {
            *p = j->link;
            break;
        }
    pthread_mutex_unlock(&jobs_mu);
}

static void job_halt(study_job *j, halt_reason why, const phev_error *err) {
    int none = HALT_NONE;
    if (!atomic_compare_exchange_strong(&j->halt, &none, (int)why) || !err) return;
    pthread_mutex_lock(&jobs_mu);
    phev_exec_error_text(err, j->error, sizeof j->error);
    pthread_mutex_unlock(&jobs_mu);
}

/* The next index to compute, or -1 when every item is handed out. */
static int job_next(study_job *j) {
    for (;;) {
        int i = atomic_fetch_add(&j->next, 1);
        if (i >= j->c.items_total) return -1;
        if (!j->stored[i]) return i;
    }
}

int phev_study_workers(store_study_kind kind, int64_t id) {
    pthread_mutex_lock(&jobs_mu);
    int n = 0;
    for (study_job *j = jobs; j; j = j->link)
        if (j->c.kind == kind && j->c.id == id) n = j->workers + j->finishing;
    pthread_mutex_unlock(&jobs_mu);
    return n;
}

/* The horizon of a replacement study's job, resolved once (a whole lifetime when it is "twice
 * the life"), by whichever worker needs it first. */
static int job_horizon(study_job *j, const study_state *x, int *out, phev_error *err) {
    pthread_mutex_lock(&j->horizon_mu);
    int rc =
        j->horizon ? 0 : phev_replace_horizon(&x->base, x->replace.horizon_days, &j->horizon, err);
    *out = j->horizon;
    pthread_mutex_unlock(&j->horizon_mu);
    return rc;
}

/* One item's JSON text. */
static char *compute_item(study_state *x, study_job *j, int i, phev_error *err) {
    if (j->c.kind == STORE_SWEEP) {
        phev_sweep_cell cell;
        if (phev_sweep_run_cell(&x->spec, i, &cell, err)) return NULL;
        return phev_exec_dump(phev_sweep_cell_to_json(&x->spec, &cell));
    }
    phev_replace_row row;
    int horizon;
    if (job_horizon(j, x, &horizon, err) ||
        phev_replace_study(&x->base, &x->replace.thresholds[i], 1, horizon, &row, err))
        return NULL;
    return phev_exec_dump(phev_replace_row_to_json(&row));
}

/* ------------------------------------------------------------------------------------------ */
/* One worker's share, and the end                                                            */

/* Commits the batch; a cancel request, a deleted study or a store failure halts the job. */
static void flush(phev_store *s, study_job *j, study_batch *b, const phev_exec_control *ctl) {
    int cancelled = 0;
    int rc = commit(s, &j->c, b, NULL, PHEV_STATUS_RUNNING, NULL, &cancelled, ctl);
    if (rc == STORE_NOT_FOUND)
        job_halt(j, HALT_GONE, NULL);
    else if (rc != STORE_OK)
        job_halt(j, HALT_STORE, NULL);
    else if (cancelled)
        job_halt(j, HALT_CANCELLED, NULL);
}

static int yields(const phev_exec_control *ctl, unsigned posted_at_join) {
    return ctl->posted && atomic_load(ctl->posted) != posted_at_join;
}

/* Items until none is left, the study halts, the server stops or (a helper) new work is posted.
 * Every item computed is committed. */
static void work(phev_store *s, study_job *j, study_state *x, const phev_exec_control *ctl,
                 int helper, unsigned posted_at_join) {
    study_batch b;
    batch_init(&b);
    phev_error err = {{0}, {0}};
    for (;;) {
        if (atomic_load(&j->halt) || atomic_load(ctl->stop)) break;
        if (helper && yields(ctl, posted_at_join)) break;
        int i = job_next(j);
        if (i < 0) break;
        double t0 = phev_exec_now_s();
        char *body = compute_item(x, j, i, &err);
        if (!body) {
            /* stopped within the item: it is not stored, so a resume computes it again */
            if (strcmp(err.field, PHEV_CANCELLED_FIELD)) job_halt(j, HALT_FAILED, &err);
            break;
        }
        b.idx[b.n] = i;
        b.body[b.n++] = body;
        b.compute_s += phev_exec_now_s() - t0;
        if (b.n == PHEV_STUDY_BATCH_ITEMS || phev_exec_now_s() - b.started >= PHEV_EXEC_BATCH_S)
            flush(s, j, &b, ctl);
    }
    if (b.n) flush(s, j, &b, ctl); /* flush empties the batch */
}

/* The last worker out: the study failed, is cancelled or gone, goes back to the queue (the
 * server stops, or items were left), or is done (after its ratio bounds, when asked for). */
static phev_exec_outcome finish(phev_store *s, study_job *j, study_state *x,
                                const phev_exec_control *ctl) {
    study_batch b;
    batch_init(&b);
    int cancelled;
    switch ((halt_reason)atomic_load(&j->halt)) {
    case HALT_FAILED:
        return phev_exec_outcome_of(
            commit(s, &j->c, &b, NULL, PHEV_STATUS_FAILED, j->error, &cancelled, ctl),
            PHEV_EXEC_FAILED);
    case HALT_CANCELLED: {
        /* not found: a commit that saw the request already cancelled it */
        int rc = commit(s, &j->c, &b, NULL, PHEV_STATUS_CANCELLED, NULL, &cancelled, ctl);
        return rc == STORE_ERROR ? PHEV_EXEC_STORE_ERROR : PHEV_EXEC_CANCELLED;
    }
    case HALT_GONE:
        return PHEV_EXEC_GONE;
    case HALT_STORE:
        return PHEV_EXEC_STORE_ERROR; /* still running in the store: resumes at restart */
    case HALT_NONE:
        break;
    }
    if (atomic_load(ctl->stop) || atomic_load(&j->next) < j->c.items_total)
        return phev_exec_outcome_of(
            commit(s, &j->c, &b, NULL, PHEV_STATUS_QUEUED, NULL, &cancelled, ctl),
            PHEV_EXEC_REQUEUED);
    if (j->c.kind != STORE_SWEEP || !x->sweep.bounds || j->c.bounds)
        return phev_exec_outcome_of(
            commit(s, &j->c, &b, NULL, PHEV_STATUS_DONE, NULL, &cancelled, ctl), PHEV_EXEC_DONE);
    phev_error err = {{0}, {0}};
    double t0 = phev_exec_now_s();
    char *bounds = compute_bounds(x, &err);
    b.compute_s = phev_exec_now_s() - t0;
    phev_exec_outcome o;
    if (bounds)
        o = phev_exec_outcome_of(
            commit(s, &j->c, &b, bounds, PHEV_STATUS_DONE, NULL, &cancelled, ctl), PHEV_EXEC_DONE);
    else if (atomic_load(ctl->stop))
        o = phev_exec_outcome_of(
            commit(s, &j->c, &b, NULL, PHEV_STATUS_QUEUED, NULL, &cancelled, ctl),
            PHEV_EXEC_REQUEUED);
    else if (atomic_load(&j->halt) == HALT_CANCELLED) {
        int rc = commit(s, &j->c, &b, NULL, PHEV_STATUS_CANCELLED, NULL, &cancelled, ctl);
        o = rc == STORE_ERROR ? PHEV_EXEC_STORE_ERROR : PHEV_EXEC_CANCELLED;
    } else {
        char msg[600];
        phev_exec_error_text(&err, msg, sizeof msg);
        o = phev_exec_outcome_of(
            commit(s, &j->c, &b, NULL, PHEV_STATUS_FAILED, msg, &cancelled, ctl), PHEV_EXEC_FAILED);
    }
    free(bounds);
    return o;
}

/* Works on j with a state of its own, leaves it and, when last, ends it. */
static phev_exec_outcome take_part(phev_store *s, study_job *j, const phev_exec_control *ctl,
                                   int helper, unsigned posted_at_join) {
    study_state x;
    memset(&x, 0, sizeof x);
    phev_error err = {{0}, {0}};
    x.ctl = ctl;
    x.halt = &j->halt;
    if (prepare(&x, j->c.kind, j->c.snapshot, j->c.spec, &err))
        job_halt(j, HALT_FAILED, &err);
    else
        work(s, j, &x, ctl, helper, posted_at_join);
    phev_exec_outcome o = PHEV_EXEC_DONE;
    if (job_leave(j)) {
        o = finish(s, j, &x, ctl);
        job_unpublish(j);
        job_free(j);
    }
    state_free(&x);
    return o;
}

void phev_study_halt(store_study_kind kind, int64_t id) {
    pthread_mutex_lock(&jobs_mu);
    for (study_job *j = jobs; j; j = j->link)
        if (j->c.kind == kind && j->c.id == id) {
            int none = HALT_NONE;
            atomic_compare_exchange_strong(&j->halt, &none, HALT_CANCELLED);
        }
    pthread_mutex_unlock(&jobs_mu);
}

phev_exec_outcome phev_study_exec(phev_store *s, const store_study_claim *c,
                                  const phev_exec_control *ctl) {
    if (c->cancel_requested) {
        study_batch b;
        batch_init(&b);
        int cancelled;
        return phev_exec_outcome_of(
            commit(s, c, &b, NULL, PHEV_STATUS_CANCELLED, NULL, &cancelled, ctl),
            PHEV_EXEC_CANCELLED);
    }
    study_job *j = job_new(s, c);
    if (!j) return PHEV_EXEC_STORE_ERROR;
    job_publish(j);
    if (ctl->shared) ctl->shared(ctl->shared_arg);
    return take_part(s, j, ctl, 0, 0);
}

int phev_study_help(phev_store *s, const phev_exec_control *ctl) {
    unsigned posted = ctl->posted ? atomic_load(ctl->posted) : 0;
    study_job *j = job_join();
    if (!j) return 0;
    take_part(s, j, ctl, 1, posted);
    return 1;
}
