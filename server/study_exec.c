#include "study_exec.h"

#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bank_cache.h"
#include "day_json.h"
#include "run_json.h"
#include "sweep_json.h"

static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

typedef struct {
    json_t *snapshot, *spec_json;
    phev_run_inputs in;
    int has_inputs;
    const phev_bank *bank;
    phev_run_spec base;
    phev_sweep_params sweep;
    phev_sweep_spec spec;
    phev_replace_params replace;
} study_state;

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
    b->started = now_s();
}

static char *dump(json_t *j) {
    char *s = j ? json_dumps(j, PHEV_JSON_FLAGS) : NULL;
    json_decref(j);
    return s;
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

/* One item's JSON text. */
static char *compute_item(study_state *x, const store_study_claim *c, int i, phev_error *err) {
    if (c->kind == STORE_SWEEP) {
        phev_sweep_cell cell;
        if (phev_sweep_run_cell(&x->spec, i, &cell, err)) return NULL;
        return dump(phev_sweep_cell_to_json(&x->spec, &cell));
    }
    phev_replace_row row;
    if (phev_replace_study(&x->base, &x->replace.thresholds[i], 1, x->replace.horizon_days, &row,
                           err))
        return NULL;
    return dump(phev_replace_row_to_json(&row));
}

/* The bounds, one per grid price (the grid axis, else the base price), as a JSON text. */
static char *compute_bounds(study_state *x, const phev_exec_control *ctl, phev_error *err) {
    const phev_axis *grid = NULL;
    for (int a = 0; a < x->spec.n_axes; a++)
        if (x->spec.axes[a].kind == PHEV_AXIS_GRID) grid = &x->spec.axes[a];
    int ng = grid ? grid->n : 1;
    json_t *out = json_array();
    for (int g = 0; g < ng; g++) {
        if (atomic_load(ctl->stop)) {
            json_decref(out);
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
    char *text = dump(out);
    if (!text) phev_fail(err, "/bounds", "out of memory");
    return text;
}

static phev_exec_outcome outcome_of(int rc, phev_exec_outcome ok) {
    return rc == STORE_OK ? ok : rc == STORE_NOT_FOUND ? PHEV_EXEC_GONE : PHEV_EXEC_STORE_ERROR;
}

static int commit(phev_store *s, const store_study_claim *c, study_batch *b, int done,
                  const char *bounds, const char *status, const char *error, int *cancelled) {
    store_study_batch sb = {.kind = c->kind,
                            .id = c->id,
                            .n = b->n,
                            .idx = b->idx,
                            .body = (const char *const *)b->body,
                            .items_done = done,
                            .bounds = bounds,
                            .compute_s = b->compute_s,
                            .status = status,
                            .error = error};
    int rc = store_study_commit(s, &sb, cancelled);
    for (int attempt = 0; rc == STORE_ERROR && attempt < PHEV_EXEC_COMMIT_RETRIES; attempt++) {
        struct timespec pause = {0, 100000000L << attempt};
        while (pause.tv_nsec >= 1000000000L) pause.tv_sec++, pause.tv_nsec -= 1000000000L;
        nanosleep(&pause, NULL);
        rc = store_study_commit(s, &sb, cancelled);
    }
    batch_clear(b);
    return rc;
}

static phev_exec_outcome fail(phev_store *s, const store_study_claim *c, study_batch *b, int done,
                              const phev_error *err) {
    char msg[600];
    int cancelled;
    snprintf(msg, sizeof msg, "%s%s%s", err->field, *err->field ? ": " : "", err->message);
    return outcome_of(commit(s, c, b, done, NULL, "failed", msg, &cancelled), PHEV_EXEC_FAILED);
}

static phev_exec_outcome compute(phev_store *s, const store_study_claim *c, study_state *x,
                                 study_batch *b, const phev_exec_control *ctl) {
    phev_error err = {{0}, {0}};
    int cancelled = 0, i = c->items_done;
    for (; i < c->items_total; i++) {
        double t0 = now_s();
        char *body = compute_item(x, c, i, &err);
        if (!body) return fail(s, c, b, i, &err);
        b->idx[b->n] = i;
        b->body[b->n++] = body;
        b->compute_s += now_s() - t0;
        if (i + 1 == c->items_total) break;
        if (atomic_load(ctl->stop))
            return outcome_of(commit(s, c, b, i + 1, NULL, "queued", NULL, &cancelled),
                              PHEV_EXEC_REQUEUED);
        if (b->n == PHEV_STUDY_BATCH_ITEMS || now_s() - b->started >= PHEV_EXEC_BATCH_S) {
            int rc = commit(s, c, b, i + 1, NULL, NULL, NULL, &cancelled);
            if (rc != STORE_OK) return outcome_of(rc, PHEV_EXEC_DONE);
            if (cancelled) return PHEV_EXEC_CANCELLED;
        }
    }
    int done = c->items_total;
    if (c->kind == STORE_SWEEP && x->sweep.bounds && !c->bounds) {
        /* the cells first, so that they are readable while the bounds are searched */
        int rc = commit(s, c, b, done, NULL, NULL, NULL, &cancelled);
        if (rc != STORE_OK) return outcome_of(rc, PHEV_EXEC_DONE);
        if (cancelled) return PHEV_EXEC_CANCELLED;
        double t0 = now_s();
        char *bounds = compute_bounds(x, ctl, &err);
        b->compute_s += now_s() - t0;
        if (!bounds && atomic_load(ctl->stop))
            return outcome_of(commit(s, c, b, done, NULL, "queued", NULL, &cancelled),
                              PHEV_EXEC_REQUEUED);
        if (!bounds) return fail(s, c, b, done, &err);
        rc = commit(s, c, b, done, bounds, "done", NULL, &cancelled);
        free(bounds);
        return outcome_of(rc, PHEV_EXEC_DONE);
    }
    return outcome_of(commit(s, c, b, done, NULL, "done", NULL, &cancelled), PHEV_EXEC_DONE);
}

phev_exec_outcome phev_study_exec(phev_store *s, const store_study_claim *c,
                                  const phev_exec_control *ctl) {
    study_state x;
    memset(&x, 0, sizeof x);
    study_batch b;
    memset(&b, 0, sizeof b);
    batch_clear(&b);
    phev_error err = {{0}, {0}};
    phev_exec_outcome out;
    int cancelled;
    if (prepare(&x, c->kind, c->snapshot, c->spec, &err))
        out = fail(s, c, &b, c->items_done, &err);
    else if (c->cancel_requested)
        out = outcome_of(commit(s, c, &b, c->items_done, NULL, "cancelled", NULL, &cancelled),
                         PHEV_EXEC_CANCELLED);
    else
        out = compute(s, c, &x, &b, ctl);
    batch_clear(&b);
    state_free(&x);
    return out;
}
