#include "run_exec.h"

#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bank_cache.h"
#include "day_json.h"
#include "metrics.h"
#include "run_json.h"
#include "run_state.h"

/* Everything a run needs while it computes. */
typedef struct {
    json_t *snapshot;
    phev_run_inputs in;
    int has_inputs;
    const phev_bank *bank;
    phev_run_spec spec;
    phev_run *run;
    phev_profile profile;
    int has_profile;
    phev_summary sum;
    const char *strategy;
} exec_state;

/* The days computed since the last commit. */
typedef struct {
    int n;
    int day[PHEV_EXEC_BATCH_DAYS];
    char *body[PHEV_EXEC_BATCH_DAYS];
    char *profile[PHEV_EXEC_BATCH_DAYS];
    double started, compute_s;
} batch;

static void batch_clear(batch *b) {
    for (int i = 0; i < b->n; i++) {
        free(b->body[i]);
        free(b->profile[i]);
    }
    b->n = 0;
    b->compute_s = 0.0;
    b->started = phev_exec_now_s();
}

static void state_free(exec_state *x) {
    phev_run_destroy(x->run);
    if (x->has_profile) phev_profile_free(&x->profile);
    phev_bank_cache_release(x->bank);
    if (x->has_inputs) phev_run_inputs_free(&x->in);
    json_decref(x->snapshot);
}

/* Builds the engine run from the claim, restored to its last committed day. */
static int prepare(exec_state *x, const store_claim *c, phev_error *err) {
    json_error_t jerr;
    x->snapshot = json_loads(c->snapshot, JSON_REJECT_DUPLICATES, &jerr);
    if (!x->snapshot) return phev_fail(err, "/snapshot", "unreadable snapshot: %s", jerr.text);
    if (phev_run_inputs_from_json(x->snapshot, &x->in, err)) return -1;
    x->has_inputs = 1;
    if (x->in.bank_json && !(x->bank = phev_bank_cache_get(x->in.bank_json, err))) return -1;
    x->spec = phev_run_inputs_spec(&x->in, x->bank);
    x->strategy = phev_strategy_name(x->spec.strategy.kind);
    if (phev_run_create(&x->spec, &x->run, err)) return -1;
    if (phev_profile_alloc(&x->profile, phev_run_max_steps(x->run), x->spec.strategy.decision_s))
        return phev_fail(err, "/profile", "out of memory");
    x->has_profile = 1;
    if (c->days_done > 0) {
        if (!c->has_carry || phev_summary_unpack(c->summary_state, c->summary_state_len, &x->sum))
            return phev_fail(err, "/", "the stored state of day %d is unreadable", c->days_done);
        phev_run_carry carry = {
            c->days_done, {c->carry[0], c->carry[1], c->carry[2]}, c->replacements};
        phev_run_restore(x->run, &carry);
    }
    return 0;
}

/* The day as `phevlife run` prints it, and its profile object when kept. */
static int add_day(batch *b, const phev_day_result *d, const phev_profile *p, int keep) {
    int i = b->n;
    b->day[i] = d->day;
    b->body[i] = phev_exec_dump(phev_day_to_json(d, NULL));
    b->profile[i] = NULL;
    if (keep) {
        json_t *full = phev_day_to_json(d, p);
        b->profile[i] = phev_exec_dump(json_incref(json_object_get(full, "profile")));
        json_decref(full);
    }
    b->compute_s += d->compute_ms / 1000.0;
    b->n++;
    return b->body[i] && (!keep || b->profile[i]) ? 0 : -1;
}

static int write_batch(phev_store *s, const void *arg) {
    return store_commit_batch(s, arg);
}

/* Commits the batch with the run's state after its last day. */
static int commit(phev_store *s, int64_t id, exec_state *x, batch *b, phev_job_status status,
                  const char *error, const phev_exec_control *ctl) {
    phev_run_carry carry = phev_run_get_carry(x->run);
    unsigned char state[PHEV_SUMMARY_STATE_BYTES];
    size_t state_len = phev_summary_pack(&x->sum, state);
    char *summary = phev_exec_dump(phev_summary_to_json(&x->sum, x->strategy));
    store_batch sb = {
        .run_id = id,
        .n = b->n,
        .day = b->day,
        .body = (const char *const *)b->body,
        .profile = (const char *const *)b->profile,
        .days_done = carry.day,
        .replacements = carry.replacements,
        .carry = {carry.state.soc, carry.state.delta_b, carry.state.delta_fc},
        .summary_state = state,
        .summary_state_len = state_len,
        .summary_json = summary,
        .compute_s = b->compute_s,
        .status = status,
        .eol_reason = x->sum.eol_reason,
        .error = error,
    };
    int rc = phev_exec_write(s, ctl, PHEV_JOB_RUN, id, write_batch, &sb);
    free(summary);
    if (rc == STORE_OK) phev_metrics_days(b->n);
    batch_clear(b);
    return rc;
}

/* A failure before or during the computation, recorded on the run with the days so far. */
static int record_failure(phev_store *s, const store_claim *c, exec_state *x, batch *b,
                          const phev_error *err, const phev_exec_control *ctl) {
    char msg[600];
    phev_exec_error_text(err, msg, sizeof msg);
    if (x->run) return commit(s, c->id, x, b, PHEV_STATUS_FAILED, msg, ctl);
    store_batch sb = {.run_id = c->id,
                      .days_done = c->days_done,
                      .status = PHEV_STATUS_FAILED,
                      .error = msg,
                      .replacements = c->replacements,
                      .carry = {c->carry[0], c->carry[1], c->carry[2]},
                      .summary_state = c->summary_state,
                      .summary_state_len = c->summary_state_len};
    return phev_exec_write(s, ctl, PHEV_JOB_RUN, c->id, write_batch, &sb);
}

/* The run's loop as the service drives it: days until the end, a cancel or a stop, each batch
 * committed as it fills. */
typedef struct {
    phev_store *s;
    const store_claim *c;
    exec_state *x;
    batch *b;
    const phev_exec_control *ctl;
    phev_exec_outcome outcome;
    int out_of_memory;
} exec_loop;

/* Profiles are filled only for the days known in advance to be kept (filling one costs a few
 * percent of a cheap day); core fills the last day's too. */
static int keeps_profile(void *ctx, int day) {
    const exec_loop *l = ctx;
    return phev_run_params_keeps_profile(&l->x->in.params, day);
}

static int stop_with(exec_loop *l, phev_job_status status, phev_exec_outcome outcome) {
    l->outcome =
        phev_exec_outcome_of(commit(l->s, l->c->id, l->x, l->b, status, NULL, l->ctl), outcome);
    return 1;
}

static int on_exec_day(void *ctx, const phev_day_result *d, const phev_profile *p) {
    exec_loop *l = ctx;
    if (add_day(l->b, d, p, p != NULL)) return l->out_of_memory = 1;
    if (l->x->sum.eol_reason) return stop_with(l, PHEV_STATUS_DONE, PHEV_EXEC_DONE);
    if (atomic_load(l->ctl->cancel))
        return stop_with(l, PHEV_STATUS_CANCELLED, PHEV_EXEC_CANCELLED);
    if (atomic_load(l->ctl->stop)) return stop_with(l, PHEV_STATUS_QUEUED, PHEV_EXEC_REQUEUED);
    if (l->b->n == PHEV_EXEC_BATCH_DAYS || phev_exec_now_s() - l->b->started >= PHEV_EXEC_BATCH_S) {
        int crc = commit(l->s, l->c->id, l->x, l->b, PHEV_STATUS_RUNNING, NULL, l->ctl);
        if (crc != STORE_OK) return l->outcome = phev_exec_outcome_of(crc, PHEV_EXEC_DONE), 1;
    }
    return 0;
}

static phev_exec_outcome compute(phev_store *s, const store_claim *c, exec_state *x, batch *b,
                                 const phev_exec_control *ctl) {
    phev_error err = {{0}, {0}};
    exec_loop l = {s, c, x, b, ctl, PHEV_EXEC_DONE, 0};
    phev_run_hooks hooks = {keeps_profile, on_exec_day, &l};
    int rc = phev_run_continue(x->run, &x->profile, &hooks, &x->sum, &err);
    if (l.out_of_memory) phev_fail(&err, "/", "out of memory");
    if (rc < 0 || l.out_of_memory)
        return phev_exec_outcome_of(record_failure(s, c, x, b, &err, ctl), PHEV_EXEC_FAILED);
    return l.outcome;
}

phev_exec_outcome phev_run_exec(phev_store *s, const store_claim *c, const phev_exec_control *ctl) {
    exec_state x;
    memset(&x, 0, sizeof x);
    batch b;
    memset(&b, 0, sizeof b);
    batch_clear(&b);
    phev_error err = {{0}, {0}};
    phev_exec_outcome out;
    if (prepare(&x, c, &err))
        out = phev_exec_outcome_of(record_failure(s, c, &x, &b, &err, ctl), PHEV_EXEC_FAILED);
    else if (c->cancel_requested)
        out = phev_exec_outcome_of(commit(s, c->id, &x, &b, PHEV_STATUS_CANCELLED, NULL, ctl),
                                   PHEV_EXEC_CANCELLED);
    else
        out = compute(s, c, &x, &b, ctl);
    batch_clear(&b);
    state_free(&x);
    return out;
}
