#include "slurm_exec.h"

#include <errno.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "exec.h"
#include "slurm.h"
#include "sweep_json.h"

/* A study the executor holds. Only the executor's thread touches it, except `halt`. */
typedef struct slurm_study {
    store_study_claim c;
    phev_spool_job job;
    int has_job;
    phev_slurm_watch *w;
    unsigned char *imported; /* per task: its items are in the store (lead tasks: none to store) */
    atomic_int halt;         /* a cancel request or a deletion, from an HTTP thread */
    double claimed_at, next_look;
    double submit_failing_since; /* 0: the tasks are submitted, or sbatch took the last try */
    char *record;                /* the `slurm` record last written */
    char poll_error[256];
    struct slurm_study *link;
} slurm_study;

struct phev_slurm_exec {
    phev_slurm_site site;
    phev_slurm_config cfg;
    char extra_buf[sizeof((phev_slurm_site *)0)->extra];
    char binary[PHEV_SPOOL_PATH_MAX];
    pthread_t thread;
    int started;
    pthread_mutex_t mu; /* guards `held` (the list) and `woken` */
    pthread_cond_t wake;
    int woken;
    atomic_int stop;
    slurm_study *held;
    char last_error[256]; /* the latest failed Slurm command, "" after one that worked; mu */
};

/* What /healthz says of Slurm: the latest look or submission's outcome. */
static void note_outcome(phev_slurm_exec *x, const char *error) {
    pthread_mutex_lock(&x->mu);
    snprintf(x->last_error, sizeof x->last_error, "%s", error ? error : "");
    pthread_mutex_unlock(&x->mu);
}

/* ------------------------------------------------------------------------------------------ */
/* Writing to the store                                                                       */

static phev_exec_control control_of(phev_slurm_exec *x) {
    static atomic_int never = 0;
    phev_exec_control ctl = {&never, &x->stop, NULL, NULL, NULL, NULL, NULL};
    return ctl;
}

/* One transaction: the items given, the bounds (NULL: keep), the status after it. */
static int commit(phev_slurm_exec *x, phev_store *s, const slurm_study *st, int n, const int *idx,
                  char *const *body, const char *bounds, double compute_s, phev_job_status status,
                  const char *error, int *cancelled) {
    store_study_batch b = {.kind = st->c.kind,
                           .id = st->c.id,
                           .n = n,
                           .idx = idx,
                           .body = (const char *const *)body,
                           .bounds = bounds,
                           .compute_s = compute_s,
                           .status = status,
                           .error = error};
    phev_exec_control ctl = control_of(x);
    return phev_exec_study_commit(s, &ctl, &b, cancelled);
}

static int end_study(phev_slurm_exec *x, phev_store *s, const slurm_study *st,
                     phev_job_status status, const char *error) {
    int cancelled;
    return commit(x, s, st, 0, NULL, NULL, NULL, 0.0, status, error, &cancelled);
}

/* The study's `slurm` record: its spool, the arrays and the task states. */
static char *record_text(const slurm_study *st) {
    json_t *o = json_object();
    json_object_set_new(o, "spool", json_string(st->job.dir));
    json_object_set_new(o, "spool_id", json_string(st->job.id));
    const phev_spool_layout *l = &st->job.layout;
    json_object_set_new(o, "tasks", json_integer(l->n_tasks));
    json_object_set_new(o, "items_per_task", json_integer(l->chunk));
    json_object_set_new(o, "lead_tasks", json_integer(l->lead_tasks));
    int n = 0;
    const phev_slurm_task *t = st->w ? phev_slurm_task_states(st->w, &n) : NULL;
    int count[PHEV_TASK_FAILED + 1] = {0}, resubmissions = 0;
    json_t *states = json_array(), *resubmitted = json_array(), *arrays = json_array();
    for (int i = 0; i < n; i++) {
        count[t[i].state]++;
        json_array_append_new(states, json_string(phev_task_state_name(t[i].state)));
        if (t[i].attempts > 1) {
            resubmissions += t[i].attempts - 1;
            json_array_append_new(resubmitted, json_integer(i));
        }
    }
    char *jobs = st->w ? phev_slurm_jobs(st->w) : NULL;
    json_t *counts = json_object();
    for (int k = 0; k <= PHEV_TASK_FAILED; k++)
        json_object_set_new(counts, phev_task_state_name((phev_task_state)k),
                            json_integer(count[k]));
    json_object_set_new(o, "task_counts", counts);
    json_object_set_new(o, "task_states", states);
    json_object_set_new(o, "resubmissions", json_integer(resubmissions));
    json_object_set_new(o, "resubmitted_tasks", resubmitted);
    if (t)
        for (int i = 0; i < n; i++) {
            int seen = 0;
            for (size_t k = 0; k < json_array_size(arrays) && !seen; k++)
                seen = !strcmp(json_string_value(json_array_get(arrays, k)), t[i].job);
            if (!seen && t[i].job[0]) json_array_append_new(arrays, json_string(t[i].job));
        }
    json_object_set_new(o, "arrays", arrays);
    json_object_set_new(o, "active_arrays", json_string(jobs ? jobs : ""));
    free(jobs);
    json_object_set_new(o, "poll_error",
                        st->poll_error[0] ? json_string(st->poll_error) : json_null());
    return phev_exec_dump(o);
}

/* Writes the record when it changed. */
static void save_record(phev_store *s, slurm_study *st) {
    char *text = record_text(st);
    if (!text || (st->record && !strcmp(text, st->record))) {
        free(text);
        return;
    }
    if (store_study_set_slurm(s, st->c.id, text) == STORE_OK) {
        free(st->record);
        st->record = text;
    } else {
        free(text); /* written at the next change; the study's status says what happened */
    }
}

/* ------------------------------------------------------------------------------------------ */
/* Taking a study on                                                                          */

static void study_free(slurm_study *st) {
    if (!st) return;
    phev_slurm_close(st->w);
    if (st->has_job) phev_spool_job_free(&st->job);
    store_study_claim_free(&st->c);
    free(st->imported);
    free(st->record);
    free(st);
}

/* A new spool for the claim, DIR = ROOT/PUBLICID-SPOOLID: planned, written, recorded. */
static int new_spool(phev_slurm_exec *x, phev_store *s, slurm_study *st, phev_error *err) {
    json_error_t jerr;
    json_t *snap = json_loads(st->c.snapshot, JSON_REJECT_DUPLICATES, &jerr);
    json_t *spec = snap ? json_loads(st->c.spec, JSON_REJECT_DUPLICATES, &jerr) : NULL;
    char id[PHEV_SPOOL_ID_LEN + 1], dir[PHEV_SPOOL_PATH_MAX], abs[PHEV_SPOOL_PATH_MAX];
    int rc = -1;
    if (!spec)
        phev_fail(err, snap ? "/spec" : "/snapshot", "unreadable: %s", jerr.text);
    else if (!phev_spool_new_id(id, err)) {
        phev_spool_kind kind = st->c.kind == STORE_SWEEP ? PHEV_SPOOL_SWEEP : PHEV_SPOOL_REPLACE;
        /* the CPUs a task asks for: its optimiser's threads (one item at a time) */
        json_t *dp = json_object_get(snap, "dp");
        json_int_t threads = json_integer_value(json_object_get(dp, "threads"));
        x->cfg.cpus_per_task = threads > 0 ? (int)threads : 1;
        int at_once = phev_slurm_tasks_at_once(x->cfg.partition, 0, x->cfg.cpus_per_task,
                                               PHEV_SLURM_EXEC_COMMAND_S);
        st->has_job = 1;
        rc =
            phev_spool_job_planned(kind, id, snap, spec, x->site.max_array, at_once, &st->job, err);
    }
    json_decref(snap);
    json_decref(spec);
    if (rc) return -1;
    phev_spool_format(dir, sizeof dir, "%s/%s-%s", x->site.spool_root, st->c.public_id, st->job.id);
    if (phev_spool_create(dir, st->job.doc, abs, err)) return -1;
    snprintf(st->job.dir, sizeof st->job.dir, "%s", abs);
    /* recorded before anything is submitted: a restart finds the spool whatever happens next */
    char *text = record_text(st);
    int stored = text ? store_study_set_slurm(s, st->c.id, text) : STORE_ERROR;
    free(text);
    if (stored != STORE_OK)
        return phev_fail(err, "/slurm", "cannot record the spool %s in the database", abs);
    return 0;
}

/* The spool a restarted server recorded on the study. */
static int old_spool(slurm_study *st, phev_error *err) {
    json_t *r = json_loads(st->c.slurm, 0, NULL);
    const char *dir = json_string_value(json_object_get(r, "spool"));
    int rc = dir ? phev_spool_open(dir, &st->job, err)
                 : phev_fail(err, "/slurm", "the study's Slurm record names no spool");
    st->has_job = dir != NULL;
    json_decref(r);
    return rc;
}

typedef struct {
    const slurm_study *st;
    unsigned char *stored;
} stored_ctx;

static void on_stored(void *ctx, int idx) {
    stored_ctx *c = ctx;
    if (idx >= 0 && idx < c->st->c.items_total) c->stored[idx] = 1;
}

/* A task's items are in the store when its first one is: tasks are imported whole. */
static int mark_imported(phev_store *s, slurm_study *st, phev_error *err) {
    int n = st->job.layout.n_tasks;
    st->imported = calloc((size_t)n, 1);
    unsigned char *stored = calloc((size_t)(st->c.items_total > 0 ? st->c.items_total : 1), 1);
    stored_ctx ctx = {st, stored};
    int rc = st->imported && stored && store_study_indices(s, st->c.id, on_stored, &ctx) == STORE_OK
                 ? 0
                 : phev_fail(err, "/slurm", "cannot read the study's stored items");
    for (int t = st->job.layout.lead_tasks; !rc && t < n; t++) {
        phev_task_work w;
        if (phev_spool_task_work(&st->job, t, &w, err)) {
            rc = -1;
        } else {
            st->imported[t] = w.first < st->c.items_total && stored[w.first];
        }
    }
    free(stored);
    return rc;
}

/* Opens (or makes) the claim's spool, submits what is not yet submitted and finds what was
 * already imported. */
static int attach(phev_slurm_exec *x, phev_store *s, slurm_study *st, phev_error *err) {
    if (st->c.slurm ? old_spool(st, err) : new_spool(x, s, st, err)) return -1;
    if (phev_slurm_open(&st->job, &x->cfg, &st->w, err) || mark_imported(s, st, err)) return -1;
    char first[32];
    phev_error refused = {{0}, {0}};
    if (phev_slurm_submit(st->w, first, &refused)) { /* tried again at each look */
        phev_exec_error_text(&refused, st->poll_error, sizeof st->poll_error);
        st->submit_failing_since = phev_exec_now_s();
    }
    save_record(s, st);
    return 0;
}

static void hold(phev_slurm_exec *x, slurm_study *st) {
    pthread_mutex_lock(&x->mu);
    st->link = x->held;
    x->held = st;
    pthread_mutex_unlock(&x->mu);
}

static void let_go(phev_slurm_exec *x, slurm_study *st) {
    pthread_mutex_lock(&x->mu);
    for (slurm_study **p = &x->held; *p; p = &(*p)->link)
        if (*p == st) {
            *p = st->link;
            break;
        }
    pthread_mutex_unlock(&x->mu);
    study_free(st);
}

/* Every queued Slurm study, now held (or ended, when it cannot even start). */
static void claim_all(phev_slurm_exec *x, phev_store *s) {
    for (;;) {
        slurm_study *st = calloc(1, sizeof *st);
        if (!st) return;
        if (store_study_claim_next(s, PHEV_EXECUTOR_SLURM, &st->c) != STORE_OK) {
            free(st);
            return;
        }
        st->claimed_at = phev_exec_now_s();
        phev_error err = {{0}, {0}};
        if (st->c.cancel_requested) {
            if (st->c.slurm && !old_spool(st, &err) &&
                !phev_slurm_open(&st->job, &x->cfg, &st->w, &err))
                phev_slurm_cancel(st->w, &err);
            end_study(x, s, st, PHEV_STATUS_CANCELLED, NULL);
            study_free(st);
        } else if (attach(x, s, st, &err)) {
            char msg[600];
            phev_exec_error_text(&err, msg, sizeof msg);
            if (st->w) phev_slurm_cancel(st->w, &err);
            end_study(x, s, st, PHEV_STATUS_FAILED, msg);
            study_free(st);
        } else {
            hold(x, st);
        }
    }
}

/* ------------------------------------------------------------------------------------------ */
/* Looking at a study                                                                         */

typedef struct {
    int n, cap;
    int *idx;
    char **body;
    double compute_s;
} item_batch;

static void batch_free(item_batch *b) {
    for (int i = 0; i < b->n; i++) free(b->body[i]);
    free(b->idx);
    free(b->body);
    memset(b, 0, sizeof *b);
}

static int batch_add(item_batch *b, int idx, char *body) {
    if (!body) return -1;
    if (b->n == b->cap) {
        int cap = b->cap ? 2 * b->cap : 256;
        int *i2 = realloc(b->idx, (size_t)cap * sizeof *i2);
        if (i2) b->idx = i2;
        char **b2 = i2 ? realloc(b->body, (size_t)cap * sizeof *b2) : NULL;
        if (!b2) return free(body), -1;
        b->body = b2;
        b->cap = cap;
    }
    b->idx[b->n] = idx;
    b->body[b->n++] = body;
    return 0;
}

/* A task's items as a local worker stores them (the same JSON text, bit for bit). */
static int add_task(const slurm_study *st, const phev_task_result *r, item_batch *b) {
    for (long j = 0; j < r->work.count; j++) {
        int idx = (int)(r->work.first + j * r->work.stride);
        json_t *item = st->c.kind == STORE_SWEEP
                           ? phev_sweep_cell_to_json(&st->job.spec, &r->cells[j])
                           : phev_replace_row_to_json(&r->rows[j]);
        if (batch_add(b, idx, phev_exec_dump(item))) return -1;
    }
    return 0;
}

static double task_compute_s(const slurm_study *st, int task) {
    phev_task_timing tm;
    phev_error ignored;
    return phev_spool_read_timing(&st->job, task, &tm, &ignored) == 0 ? tm.compute_s : 0.0;
}

typedef enum { LOOK_GOING, LOOK_ENDED } look_result;

/* The tasks done since the last look, imported in one transaction. 0, or -1 with err (a result
 * file that cannot be read or is not this job's fails the study). */
static int import_done(phev_slurm_exec *x, phev_store *s, slurm_study *st, int *rc_store,
                       int *cancelled, phev_error *err) {
    int n;
    const phev_slurm_task *t = phev_slurm_task_states(st->w, &n);
    item_batch b = {0};
    unsigned char *now = calloc((size_t)n, 1);
    int rc = now ? 0 : phev_fail(err, "/slurm", "out of memory");
    for (int i = st->job.layout.lead_tasks; !rc && i < n; i++) {
        if (t[i].state != PHEV_TASK_DONE || st->imported[i]) continue;
        phev_task_result r;
        int got = phev_spool_read_result(&st->job, i, &r, err);
        if (got < 0) {
            rc = -1;
            break;
        }
        if (got == 1) continue; /* not there after all: the next look */
        if (add_task(st, &r, &b)) rc = phev_fail(err, "/slurm", "out of memory");
        b.compute_s += task_compute_s(st, i);
        now[i] = 1;
        phev_task_result_free(&r);
    }
    *rc_store = STORE_OK;
    *cancelled = 0;
    if (!rc && b.n) {
        *rc_store = commit(x, s, st, b.n, b.idx, b.body, NULL, b.compute_s, PHEV_STATUS_RUNNING,
                           NULL, cancelled);
        for (int i = 0; *rc_store == STORE_OK && i < n; i++)
            if (now[i]) st->imported[i] = 1;
    }
    batch_free(&b);
    free(now);
    return rc;
}

/* The sweep's bounds from its lead tasks, one per grid price in order, as JSON text. */
static char *bounds_text(slurm_study *st, double *compute_s, phev_error *err) {
    json_t *out = json_array();
    for (int g = 0; g < st->job.layout.lead_tasks; g++) {
        phev_task_result r;
        int got = phev_spool_read_result(&st->job, g, &r, err);
        if (got) {
            if (got == 1) phev_fail(err, "/slurm", "bounds task %d has no result", g);
            json_decref(out);
            return NULL;
        }
        json_array_append_new(out, phev_ratio_bounds_to_json(&r.bounds));
        *compute_s += task_compute_s(st, g);
        phev_task_result_free(&r);
    }
    return phev_exec_dump(out);
}

static int all_imported(const slurm_study *st) {
    for (int i = st->job.layout.lead_tasks; i < st->job.layout.n_tasks; i++)
        if (!st->imported[i]) return 0;
    return 1;
}

static look_result fail_study(phev_slurm_exec *x, phev_store *s, slurm_study *st, const char *why) {
    phev_error ignored;
    phev_slurm_cancel(st->w, &ignored);
    save_record(s, st);
    end_study(x, s, st, PHEV_STATUS_FAILED, why);
    return LOOK_ENDED;
}

static look_result finish(phev_slurm_exec *x, phev_store *s, slurm_study *st) {
    phev_error err = {{0}, {0}};
    double compute_s = 0.0;
    char *bounds = NULL;
    int want_bounds = st->c.kind == STORE_SWEEP && st->job.layout.lead_tasks > 0;
    if (want_bounds && !(bounds = bounds_text(st, &compute_s, &err))) {
        char msg[600];
        phev_exec_error_text(&err, msg, sizeof msg);
        return fail_study(x, s, st, msg);
    }
    save_record(s, st);
    int cancelled;
    int rc = commit(x, s, st, 0, NULL, NULL, bounds, compute_s, PHEV_STATUS_DONE, NULL, &cancelled);
    free(bounds);
    /* a store that fails while the server stops: the study resumes at restart, done there */
    return rc == STORE_ERROR && atomic_load(&x->stop) ? LOOK_GOING : LOOK_ENDED;
}

/* Removes a spool that is a directory of the spool root (what the executor makes), trying once
 * more after a moment: a task that scancel is stopping may still be writing its last file. */
static int discard_spool(const phev_slurm_exec *x, const char *dir, phev_error *err) {
    char *real = realpath(dir, NULL);
    if (!real) return 0; /* gone already */
    char *slash = strrchr(real, '/');
    size_t root_len = strlen(x->site.spool_root);
    int ours = slash && (size_t)(slash - real) == root_len &&
               !strncmp(real, x->site.spool_root, root_len) && slash[1];
    int rc = ours ? phev_spool_remove(real, err)
                  : phev_fail(err, "/slurm/spool", "'%s' is not a directory of the spool root %s",
                              dir, x->site.spool_root);
    if (rc && ours) {
        const struct timespec moment = {0, 200000000L};
        nanosleep(&moment, NULL);
        rc = phev_spool_remove(real, err);
    }
    free(real);
    return rc;
}

int phev_slurm_exec_discard(const phev_slurm_exec *x, const char *record, phev_error *err) {
    if (!x || !record) return 0;
    json_t *r = json_loads(record, 0, NULL);
    const char *dir = json_string_value(json_object_get(r, "spool"));
    int rc = dir ? discard_spool(x, dir, err) : 0;
    json_decref(r);
    return rc;
}

/* Cancelled through the API, or deleted: the arrays go, and the study is recorded cancelled (a
 * deleted one is not found, which is as well, and its spool goes too: a delete that came while
 * the study was being claimed found no spool to remove). */
static look_result halt_study(phev_slurm_exec *x, phev_store *s, slurm_study *st, int deleted) {
    phev_error err;
    if (phev_slurm_cancel(st->w, &err))
        fprintf(stderr, "phevlife serve: scancel of %s: %s\n", st->c.public_id, err.message);
    if (deleted && st->has_job && discard_spool(x, st->job.dir, &err))
        fprintf(stderr, "phevlife serve: the deleted study %s: %s\n", st->c.public_id, err.message);
    save_record(s, st);
    end_study(x, s, st, PHEV_STATUS_CANCELLED, NULL);
    return LOOK_ENDED;
}

/* Tasks not yet taken by sbatch. */
static int unsubmitted(const slurm_study *st) {
    int n, count = 0;
    const phev_slurm_task *t = phev_slurm_task_states(st->w, &n);
    for (int i = 0; i < n; i++) count += t[i].state == PHEV_TASK_UNSUBMITTED;
    return count;
}

static double look_interval(const slurm_study *st, double now) {
    double age = now - st->claimed_at;
    return age < 60    ? PHEV_SLURM_EXEC_POLL_FIRST_S
           : age < 600 ? PHEV_SLURM_EXEC_POLL_S
                       : PHEV_SLURM_EXEC_POLL_LATE_S;
}

static look_result look(phev_slurm_exec *x, phev_store *s, slurm_study *st) {
    /* the halt flag is set by a cancel that found the study held; one that came while it was
     * being claimed is in the store only */
    int requested = 0;
    int asked = store_study_cancel_requested(s, st->c.id, &requested);
    if (atomic_load(&st->halt) || asked == STORE_NOT_FOUND || requested)
        return halt_study(x, s, st, asked == STORE_NOT_FOUND);
    phev_slurm_progress p;
    phev_error err = {{0}, {0}};
    if (phev_slurm_poll(st->w, &p, &err)) {
        /* the controller busy or restarting: look again later, and say so meanwhile */
        phev_exec_error_text(&err, st->poll_error, sizeof st->poll_error);
        note_outcome(x, st->poll_error);
        if (!unsubmitted(st)) {
            st->submit_failing_since = 0.0;
        } else if (st->submit_failing_since == 0.0) {
            st->submit_failing_since = phev_exec_now_s();
        } else if (phev_exec_now_s() - st->submit_failing_since > x->site.give_up_s) {
            char why[400];
            snprintf(why, sizeof why, "Slurm refused the submission for %d s: %s",
                     x->site.give_up_s, st->poll_error);
            return fail_study(x, s, st, why);
        }
        save_record(s, st);
        return LOOK_GOING;
    }
    st->poll_error[0] = '\0';
    st->submit_failing_since = 0.0;
    note_outcome(x, NULL);
    int rc_store, cancelled;
    if (import_done(x, s, st, &rc_store, &cancelled, &err)) {
        char msg[600];
        phev_exec_error_text(&err, msg, sizeof msg);
        return fail_study(x, s, st, msg);
    }
    if (rc_store == STORE_NOT_FOUND || cancelled)
        return halt_study(x, s, st, rc_store == STORE_NOT_FOUND);
    save_record(s, st);
    if (rc_store != STORE_OK) return LOOK_GOING; /* stopping: resumes at restart */
    if (p.failed_for_good) {
        const char *why = phev_slurm_failure(st->w);
        return fail_study(x, s, st, why ? why : "a Slurm task failed");
    }
    if (p.complete && all_imported(st)) return finish(x, s, st);
    return LOOK_GOING;
}

/* Looks at every held study whose time has come (a halted one at once). */
static void look_all(phev_slurm_exec *x, phev_store *s) {
    pthread_mutex_lock(&x->mu);
    slurm_study *st = x->held;
    pthread_mutex_unlock(&x->mu);
    while (st && !atomic_load(&x->stop)) {
        pthread_mutex_lock(&x->mu);
        slurm_study *next = st->link;
        pthread_mutex_unlock(&x->mu);
        double now = phev_exec_now_s();
        if (atomic_load(&st->halt) || now >= st->next_look) {
            if (look(x, s, st) == LOOK_ENDED)
                let_go(x, st);
            else
                st->next_look = phev_exec_now_s() + look_interval(st, now);
        }
        st = next;
    }
}

/* ------------------------------------------------------------------------------------------ */
/* The thread                                                                                 */

static void wait_a_little(phev_slurm_exec *x) {
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    long ns = ts.tv_nsec + (long)(PHEV_SLURM_EXEC_POLL_FIRST_S * 1e9 / 2);
    ts.tv_sec += ns / 1000000000L;
    ts.tv_nsec = ns % 1000000000L;
    pthread_mutex_lock(&x->mu);
    if (!x->woken && !atomic_load(&x->stop)) pthread_cond_timedwait(&x->wake, &x->mu, &ts);
    x->woken = 0;
    pthread_mutex_unlock(&x->mu);
}

/* A server stop: the studies go back to the queue, their arrays keep running. */
static void requeue_all(phev_slurm_exec *x, phev_store *s) {
    for (;;) {
        pthread_mutex_lock(&x->mu);
        slurm_study *st = x->held;
        pthread_mutex_unlock(&x->mu);
        if (!st) return;
        save_record(s, st);
        /* one try (the server stops): a study left running is put back at the next start */
        end_study(x, s, st, PHEV_STATUS_QUEUED, NULL);
        let_go(x, st);
    }
}

static void *exec_main(void *arg) {
    phev_slurm_exec *x = arg;
    phev_store *s = phev_store_thread();
    while (s && !atomic_load(&x->stop)) {
        claim_all(x, s);
        look_all(x, s);
        wait_a_little(x);
    }
    if (s) requeue_all(x, s);
    phev_store_close_thread();
    return NULL;
}

static int check_site(phev_slurm_exec *x, phev_error *err) {
    struct stat sb;
    if (stat(x->site.spool_root, &sb) || !S_ISDIR(sb.st_mode))
        return phev_fail(err, "--slurm-spool", "'%s' is not a directory", x->site.spool_root);
    if (access(x->site.spool_root, W_OK | X_OK))
        return phev_fail(err, "--slurm-spool", "'%s' is not writable: %s", x->site.spool_root,
                         strerror(errno));
    x->cfg.partition = x->site.partition[0] ? x->site.partition : NULL;
    x->cfg.account = x->site.account[0] ? x->site.account : NULL;
    x->cfg.retries = x->site.retries;
    x->cfg.cpus_per_task = 1;
    x->cfg.command_timeout_s = PHEV_SLURM_EXEC_COMMAND_S;
    snprintf(x->extra_buf, sizeof x->extra_buf, "%s", x->site.extra);
    if (x->extra_buf[0] && phev_slurm_parse_extra(x->extra_buf, &x->cfg, err)) return -1;
    ssize_t n = readlink("/proc/self/exe", x->binary, sizeof x->binary - 1);
    if (n <= 0)
        return phev_fail(err, "--executor", "cannot find this program's path: %s", strerror(errno));
    x->binary[n] = '\0';
    x->cfg.binary = x->binary;
    /* a partition the controller does not know, or a controller that does not answer, is said
     * at once; studies wait for Slurm meanwhile (their looks are repeated) */
    int cpus;
    phev_error slurm = {{0}, {0}};
    if (phev_slurm_partition_cpus(x->cfg.partition, 10.0, &cpus, &slurm)) {
        fprintf(stderr, "phevlife serve: warning: Slurm: %s: %s\n", slurm.field, slurm.message);
        phev_exec_error_text(&slurm, x->last_error, sizeof x->last_error);
    }
    return 0;
}

int phev_slurm_exec_start(const phev_slurm_site *site, phev_slurm_exec **out, phev_error *err) {
    phev_slurm_exec *x = calloc(1, sizeof *x);
    if (!x) return phev_fail(err, "--executor", "out of memory");
    x->site = *site;
    pthread_mutex_init(&x->mu, NULL);
    pthread_cond_init(&x->wake, NULL);
    if (check_site(x, err)) {
        phev_slurm_exec_free(x);
        return -1;
    }
    if (pthread_create(&x->thread, NULL, exec_main, x)) {
        phev_slurm_exec_free(x);
        return phev_fail(err, "--executor", "cannot start the Slurm executor's thread");
    }
    x->started = 1;
    *out = x;
    return 0;
}

int phev_slurm_exec_health(phev_slurm_exec *x, char *error, size_t n) {
    pthread_mutex_lock(&x->mu);
    int held = 0;
    for (slurm_study *st = x->held; st; st = st->link) held++;
    snprintf(error, n, "%s", x->last_error);
    pthread_mutex_unlock(&x->mu);
    return held;
}

const char *phev_slurm_exec_spool_root(const phev_slurm_exec *x) {
    return x->site.spool_root;
}

void phev_slurm_exec_notify(phev_slurm_exec *x) {
    if (!x) return;
    pthread_mutex_lock(&x->mu);
    x->woken = 1;
    pthread_cond_signal(&x->wake);
    pthread_mutex_unlock(&x->mu);
}

static slurm_study *held_study(phev_slurm_exec *x, store_study_kind kind, int64_t id) {
    for (slurm_study *st = x->held; st; st = st->link)
        if (st->c.kind == kind && st->c.id == id) return st;
    return NULL;
}

int phev_slurm_exec_holds(phev_slurm_exec *x, store_study_kind kind, int64_t id) {
    if (!x) return 0;
    pthread_mutex_lock(&x->mu);
    int held = held_study(x, kind, id) != NULL;
    pthread_mutex_unlock(&x->mu);
    return held;
}

void phev_slurm_exec_halt(phev_slurm_exec *x, store_study_kind kind, int64_t id) {
    if (!x) return;
    pthread_mutex_lock(&x->mu);
    slurm_study *st = held_study(x, kind, id);
    if (st) atomic_store(&st->halt, 1);
    x->woken = 1;
    pthread_cond_signal(&x->wake);
    pthread_mutex_unlock(&x->mu);
}

void phev_slurm_exec_stop(phev_slurm_exec *x) {
    if (!x || !x->started) return;
    phev_slurm_exec_notify(x);
    atomic_store(&x->stop, 1);
    phev_slurm_exec_notify(x);
    pthread_join(x->thread, NULL);
    x->started = 0;
}

void phev_slurm_exec_free(phev_slurm_exec *x) {
    if (!x) return;
    phev_slurm_exec_stop(x);
    pthread_cond_destroy(&x->wake);
    pthread_mutex_destroy(&x->mu);
    free(x);
}
