#include "run_exec.h"

#include <jansson.h>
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

/* A commit that fails for a passing reason (a long lock held elsewhere beyond the busy timeout,
 * a full disk being cleared) is retried with growing pauses, so that a run is not left stranded
 * in `running` until the next restart. */
static int commit_with_retry(phev_store *s, const store_batch *sb) {
    int rc = store_commit_batch(s, sb);
    for (int attempt = 0; rc == STORE_ERROR && attempt < PHEV_EXEC_COMMIT_RETRIES; attempt++) {
        struct timespec pause = {0, 100000000L << attempt};
        while (pause.tv_nsec >= 1000000000L) pause.tv_sec++, pause.tv_nsec -= 1000000000L;
        nanosleep(&pause, NULL);
        rc = store_commit_batch(s, sb);
    }
    return rc;
}

/* Commits the batch with the run's state after its last day. */
static int commit(phev_store *s, int64_t id, exec_state *x, batch *b, const char *status,
                  const char *error) {
    phev_run_carry carry = phev_run_get_carry(x->run);
    unsigned char state[PHEV_SUMMARY_STATE_BYTES];
    phev_summary_pack(&x->sum, state);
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
        .summary_state_len = sizeof state,
        .summary_json = summary,
        .compute_s = b->compute_s,
        .status = status,
        .eol_reason = x->sum.eol_reason,
        .error = error,
    };
    int rc = commit_with_retry(s, &sb);
    free(summary);
    if (rc == STORE_OK) phev_metrics_days(b->n);
    batch_clear(b);
    return rc;
}

/* A failure before or during the computation, recorded on the run with the days so far. */
static int record_failure(phev_store *s, const store_claim *c, exec_state *x, batch *b,
                          const phev_error *err) {
    char msg[600];
    error_text(err, msg, sizeof msg);
    if (x->run) return commit(s, c->id, x, b, "failed", msg);
    store_batch sb = {.run_id = c->id,
                      .days_done = c->days_done,
                      .status = "failed",
                      .error = msg,
                      .replacements = c->replacements,
                      .carry = {c->carry[0], c->carry[1], c->carry[2]},
                      .summary_state = c->summary_state,
                      .summary_state_len = c->summary_state_len};
    return store_commit_batch(s, &sb);
}

static phev_exec_outcome outcome_of(int rc, phev_exec_outcome ok) {
    return rc == STORE_OK ? ok : rc == STORE_NOT_FOUND ? PHEV_EXEC_GONE : PHEV_EXEC_STORE_ERROR;
}

/* The next day, and whether its profile is kept. Profiles are filled only for the days known in
 * advance to be kept (filling one costs a few percent of a cheap day); the last day is known only
 * once computed, so it is computed again from the carry before it, with its profile: the engine
 * is deterministic, the result is the same. */
static int next_day(exec_state *x, phev_day_result *d, int *keep, phev_error *err) {
    phev_run_carry before = phev_run_get_carry(x->run);
    int want = phev_run_params_keeps_profile(&x->in.params, before.day + 1);
    int rc = phev_run_next(x->run, d, want ? &x->profile : NULL, err);
    *keep = want;
    if (rc == 1 && !want) {
        phev_day_result again;
        phev_run_restore(x->run, &before);
        if (phev_run_next(x->run, &again, &x->profile, err) < 0) return -1;
        *keep = 1;
    }
    return rc;
}

/* Days until the end, a cancel or a stop; each batch committed as it fills. */
static phev_exec_outcome compute(phev_store *s, const store_claim *c, exec_state *x, batch *b,
                                 const phev_exec_control *ctl) {
    phev_error err = {{0}, {0}};
    for (;;) {
        phev_day_result d;
        int keep, rc = next_day(x, &d, &keep, &err);
        if (rc < 0) return outcome_of(record_failure(s, c, x, b, &err), PHEV_EXEC_FAILED);
        phev_summary_add(&x->sum, &d);
        if (rc == 1) x->sum.eol_reason = phev_run_end_reason(&x->spec, &d, d.day);
        if (add_day(b, &d, &x->profile, keep)) {
            phev_fail(&err, "/", "out of memory");
            return outcome_of(record_failure(s, c, x, b, &err), PHEV_EXEC_FAILED);
        }
        if (rc == 1) return outcome_of(commit(s, c->id, x, b, "done", NULL), PHEV_EXEC_DONE);
        if (atomic_load(ctl->cancel))
            return outcome_of(commit(s, c->id, x, b, "cancelled", NULL), PHEV_EXEC_CANCELLED);
        if (atomic_load(ctl->stop))
            return outcome_of(commit(s, c->id, x, b, "queued", NULL), PHEV_EXEC_REQUEUED);
        if (b->n == PHEV_EXEC_BATCH_DAYS || now_s() - b->started >= PHEV_EXEC_BATCH_S) {
            int crc = commit(s, c->id, x, b, NULL, NULL);
            if (crc != STORE_OK) return outcome_of(crc, PHEV_EXEC_DONE);
        }
    }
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
        out = outcome_of(record_failure(s, c, &x, &b, &err), PHEV_EXEC_FAILED);
    else if (c->cancel_requested)
        out = outcome_of(commit(s, c->id, &x, &b, "cancelled", NULL), PHEV_EXEC_CANCELLED);
    else
        out = compute(s, c, &x, &b, ctl);
    batch_clear(&b);
    state_free(&x);
    return out;
}

/* ------------------------------------------------------------------------------------------ */
/* Banks                                                                                      */

static int generate(const json_t *params, phev_bank *out, phev_error *err) {
    phev_bank_params p;
    phev_bank_params_default(&p);
    static const char *const extra[] = {"name", "seed_cycle", NULL};
    if (phev_bank_params_from_json(params, extra, &p, err)) return -1;
    phev_cycle seed;
    if (phev_cycle_from_json(json_object_get(params, "seed_cycle"), "/seed_cycle", &seed, err))
        return -1;
    p.seed_cycle = seed;
    int rc = phev_bank_generate(&p, out, err);
    phev_cycle_free(&seed);
    return rc;
}

void phev_bank_exec(phev_store *s, int64_t bank_id, const char *params) {
    phev_error err = {{0}, {0}};
    json_error_t jerr;
    json_t *p = json_loads(params, JSON_REJECT_DUPLICATES, &jerr);
    phev_bank b;
    char *body = NULL;
    int ok = p && generate(p, &b, &err) == 0;
    if (ok) {
        body = dump(phev_bank_to_json(&b));
        phev_bank_free(&b);
        if (!body) ok = 0, phev_fail(&err, "/", "out of memory");
    } else if (!p) {
        phev_fail(&err, "/", "unreadable bank parameters: %s", jerr.text);
    }
    char msg[600];
    error_text(&err, msg, sizeof msg);
    store_bank_finish(s, bank_id, ok ? body : NULL, ok ? NULL : msg);
    free(body);
    json_decref(p);
}
