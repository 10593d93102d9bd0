#include "run_exec.h"

#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bank_cache.h"
#include "bank_json.h"
#include "bank_params_json.h"
#include "cycle_json.h"
#include "day_json.h"
#include "metrics.h"
#include "run_json.h"
#include "run_state.h"

static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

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
    b->started = now_s();
}

static void state_free(exec_state *x) {
    phev_run_destroy(x->run);
    if (x->has_profile) phev_profile_free(&x->profile);
    phev_bank_cache_release(x->bank);
    if (x->has_inputs) phev_run_inputs_free(&x->in);
    json_decref(x->snapshot);
}

static void error_text(const phev_error *err, char *buf, size_t n) {
    snprintf(buf, n, "%s%s%s", err->field, *err->field ? ": " : "", err->message);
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

static char *dump(json_t *j) {
    char *s = j ? json_dumps(j, PHEV_JSON_FLAGS) : NULL;
    json_decref(j);
    return s;
}

/* The day as `phevlife run` prints it, and its profile object when kept. */
static int add_day(batch *b, const phev_day_result *d, const phev_profile *p, int keep) {
    int i = b->n;
    b->day[i] = d->day;
    b->body[i] = dump(phev_day_to_json(d, NULL));
    b->profile[i] = NULL;
    if (keep) {
        json_t *full = phev_day_to_json(d, p);
        b->profile[i] = dump(json_incref(json_object_get(full, "profile")));
        json_decref(full);
    }
    b->compute_s += d->compute_ms / 1000.0;
    b->n++;
    return b->body[i] && (!keep || b->profile[i]) ? 0 : -1;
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

static int write_batch(phev_store *s, const void *arg) {
    return store_commit_batch(s, arg);
}

/* Commits the batch with the run's state after its last day. */
static int commit(phev_store *s, int64_t id, exec_state *x, batch *b, const char *status,
                  const char *error, const phev_exec_control *ctl) {
    phev_run_carry carry = phev_run_get_carry(x->run);
    unsigned char state[PHEV_SUMMARY_STATE_BYTES];
    size_t state_len = phev_summary_pack(&x->sum, state);
    char *summary = dump(phev_summary_to_json(&x->sum, x->strategy));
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
    error_text(err, msg, sizeof msg);
    if (x->run) return commit(s, c->id, x, b, "failed", msg, ctl);
    store_batch sb = {.run_id = c->id,
                      .days_done = c->days_done,
                      .status = "failed",
                      .error = msg,
                      .replacements = c->replacements,
                      .carry = {c->carry[0], c->carry[1], c->carry[2]},
                      .summary_state = c->summary_state,
                      .summary_state_len = c->summary_state_len};
    return phev_exec_write(s, ctl, PHEV_JOB_RUN, c->id, write_batch, &sb);
}

static phev_exec_outcome outcome_of(int rc, phev_exec_outcome ok) {
    return rc == STORE_OK ? ok : rc == STORE_NOT_FOUND ? PHEV_EXEC_GONE : PHEV_EXEC_STORE_ERROR;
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

static int stop_with(exec_loop *l, const char *status, phev_exec_outcome outcome) {
    l->outcome = outcome_of(commit(l->s, l->c->id, l->x, l->b, status, NULL, l->ctl), outcome);
    return 1;
}

static int on_exec_day(void *ctx, const phev_day_result *d, const phev_profile *p) {
    exec_loop *l = ctx;
    if (add_day(l->b, d, p, p != NULL)) return l->out_of_memory = 1;
    if (l->x->sum.eol_reason) return stop_with(l, "done", PHEV_EXEC_DONE);
    if (atomic_load(l->ctl->cancel)) return stop_with(l, "cancelled", PHEV_EXEC_CANCELLED);
    if (atomic_load(l->ctl->stop)) return stop_with(l, "queued", PHEV_EXEC_REQUEUED);
    if (l->b->n == PHEV_EXEC_BATCH_DAYS || now_s() - l->b->started >= PHEV_EXEC_BATCH_S) {
        int crc = commit(l->s, l->c->id, l->x, l->b, NULL, NULL, l->ctl);
        if (crc != STORE_OK) return l->outcome = outcome_of(crc, PHEV_EXEC_DONE), 1;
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
        return outcome_of(record_failure(s, c, x, b, &err, ctl), PHEV_EXEC_FAILED);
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
        out = outcome_of(record_failure(s, c, &x, &b, &err, ctl), PHEV_EXEC_FAILED);
    else if (c->cancel_requested)
        out = outcome_of(commit(s, c->id, &x, &b, "cancelled", NULL, ctl), PHEV_EXEC_CANCELLED);
    else
        out = compute(s, c, &x, &b, ctl);
    batch_clear(&b);
    state_free(&x);
    return out;
}

/* ------------------------------------------------------------------------------------------ */
/* Banks                                                                                      */

static int generate(const json_t *params, const phev_cancel *cancel, phev_bank *out,
                    phev_error *err) {
    phev_bank_params p;
    phev_bank_params_default(&p);
    static const char *const extra[] = {"name", "seed_cycle", NULL};
    if (phev_bank_params_from_json(params, extra, &p, err)) return -1;
    phev_cycle seed;
    if (phev_cycle_from_json(json_object_get(params, "seed_cycle"), "/seed_cycle", &seed, err))
        return -1;
    p.seed_cycle = seed;
    int rc = phev_bank_generate_until(&p, cancel, out, err);
    phev_cycle_free(&seed);
    return rc;
}

typedef struct {
    int64_t id;
    const char *status, *body, *error;
} bank_end;

static int write_bank_end(phev_store *s, const void *arg) {
    const bank_end *e = arg;
    return store_bank_finish(s, e->id, e->status, e->body, e->error);
}

phev_exec_outcome phev_bank_exec(phev_store *s, const store_job *job,
                                 const phev_exec_control *ctl) {
    phev_error err = {{0}, {0}};
    json_error_t jerr;
    json_t *p = json_loads(job->bank_params, JSON_REJECT_DUPLICATES, &jerr);
    phev_cancel cancel = {phev_exec_halted, (void *)ctl};
    phev_bank b;
    char *body = NULL, msg[600] = "";
    phev_exec_outcome out = PHEV_EXEC_FAILED;
    if (job->bank_cancelled)
        out = PHEV_EXEC_CANCELLED;
    else if (!p)
        phev_fail(&err, "/", "unreadable bank parameters: %s", jerr.text);
    else if (!generate(p, &cancel, &b, &err)) {
        body = dump(phev_bank_to_json(&b));
        phev_bank_free(&b);
        out = body ? PHEV_EXEC_DONE : PHEV_EXEC_FAILED;
        if (!body) phev_fail(&err, "/", "out of memory");
    } else if (!strcmp(err.field, PHEV_CANCELLED_FIELD)) {
        out = atomic_load(ctl->cancel) ? PHEV_EXEC_CANCELLED : PHEV_EXEC_REQUEUED;
    }
    error_text(&err, msg, sizeof msg);
    static const char *const status[] = {[PHEV_EXEC_DONE] = "done",
                                         [PHEV_EXEC_FAILED] = "failed",
                                         [PHEV_EXEC_CANCELLED] = "cancelled",
                                         [PHEV_EXEC_REQUEUED] = "queued"};
    bank_end e = {job->bank_id, status[out], body, msg};
    int rc = phev_exec_write(s, ctl, PHEV_JOB_BANK, job->bank_id, write_bank_end, &e);
    free(body);
    json_decref(p);
    return outcome_of(rc, out);
}
