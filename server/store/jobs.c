/* The lifecycle of jobs in the store (store.h, jobs/lifecycle.h): the same statements on the
 * rows of every job kind (runs, banks, sweeps, replacement studies), written once; the fair
 * claim of runs and banks; the recovery after a crash; the counts for the metrics. Every status
 * is bound from the lifecycle's names, never written in SQL. */
#include <stdlib.h>
#include <string.h>

#include "store_impl.h"

/* The statements of one job kind, in the order of JOB_SQL. */
enum { J_STATUS, J_SET, J_REQUEST_CANCEL, J_QUEUED_COUNT, J_RECOVER, J_COUNTS, J_N };
#define JOB_Q(kind, op) (J_N * (int)(kind) + (op))

/* ?1 id, ?2 the status it must have, ?3 the new one, ?4 whether that is final (finished_at),
 * ?5 whether it is running (started_at, where the table has it). */
#define JOB_SQL(table, cond, started)                                                              \
    "SELECT status FROM " table " WHERE id = ?1 AND team_id = ?2" cond,                            \
        "UPDATE " table " SET status = ?3, "                                                       \
        "finished_at = CASE WHEN ?4 THEN " NOW " ELSE finished_at END" started                     \
        " WHERE id = ?1 AND status = ?2",                                                          \
        "UPDATE " table " SET cancel_requested = 1 WHERE id = ?1 AND status = ?2",                 \
        "SELECT COUNT(*) FROM " table " WHERE team_id = ?1 AND status = ?2" cond,                  \
        "UPDATE " table " SET status = ?2, finished_at = CASE WHEN ?3 THEN " NOW                   \
        " ELSE finished_at END WHERE status = ?1 AND cancel_requested = ?4" cond,                  \
        "SELECT status, COUNT(*) FROM " table " WHERE 1" cond " GROUP BY status"

#define STARTED ", started_at = CASE WHEN ?5 THEN COALESCE(started_at, " NOW ") ELSE started_at END"

enum {
    Q_JOB_NEXT = J_N * PHEV_JOB_N_KINDS,
    Q_RUN_CLAIMED,
    Q_BANK_CLAIMED,
    Q_COUNT_DAYS,
    Q_COUNT_TEAMS,
    Q_N
};

static const char *const sql_text[Q_N] = {
    /* in the order of phev_job_kind */
    JOB_SQL("runs", "", STARTED),
    JOB_SQL("banks", "", ""),
    JOB_SQL("studies", " AND kind = 'sweep'", STARTED),
    JOB_SQL("studies", " AND kind = 'replace'", STARTED),
    /* fairness across teams and kinds: the team with the fewest running runs and banks first,
     * then the oldest job (a run or a bank); ?1 running, ?2 queued */
    [Q_JOB_NEXT] = "WITH busy AS (SELECT team_id, COUNT(*) AS n FROM ("
                   "SELECT team_id FROM runs WHERE status = ?1 UNION ALL "
                   "SELECT team_id FROM banks WHERE status = ?1) GROUP BY team_id), "
                   "jobs AS (SELECT 0 AS kind, id, team_id, created_at FROM runs "
                   "WHERE status = ?2 UNION ALL "
                   "SELECT 1, id, team_id, created_at FROM banks WHERE status = ?2) "
                   "SELECT j.kind, j.id FROM jobs j LEFT JOIN busy b ON b.team_id = j.team_id "
                   "ORDER BY COALESCE(b.n, 0), j.created_at, j.kind, j.id LIMIT 1",
    [Q_RUN_CLAIMED] = ("SELECT snapshot, days_done, carry_replacements, carry_soc, carry_delta_b, "
                       "carry_delta_fc, summary_state, cancel_requested FROM runs WHERE id = ?1"),
    [Q_BANK_CLAIMED] = "SELECT params, cancel_requested FROM banks WHERE id = ?1",
    [Q_COUNT_DAYS] = "SELECT COALESCE(SUM(days_done), 0) FROM runs",
    [Q_COUNT_TEAMS] = "SELECT COUNT(*) FROM teams",
};

static sqlite3_stmt *q(phev_store *s, int id) {
    return store_stmt(s, SQL_JOBS, id, sql_text);
}

phev_job_kind store_study_job(store_study_kind kind) {
    return kind == STORE_SWEEP ? PHEV_JOB_SWEEP : PHEV_JOB_REPLACE;
}

/* ------------------------------------------------------------------------------------------ */
/* The lifecycle's statements                                                                 */

int store_job_status(phev_store *s, phev_job_kind kind, int64_t team, int64_t id,
                     phev_job_status *status) {
    sqlite3_stmt *st = q(s, JOB_Q(kind, J_STATUS));
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, id);
    sqlite3_bind_int64(st, 2, team);
    int r = sqlite3_step(st);
    if (r == SQLITE_ROW) *status = store_col_status(st, 0);
    store_done(st);
    return r == SQLITE_ROW ? STORE_OK : r == SQLITE_DONE ? STORE_NOT_FOUND : STORE_ERROR;
}

/* from -> to on row id; STORE_NOT_FOUND when the row was not in `from`. */
static int set_status(phev_store *s, phev_job_kind kind, int64_t id, phev_job_status from,
                      phev_job_status to) {
    sqlite3_stmt *st = q(s, JOB_Q(kind, J_SET));
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, id);
    store_bind_status(st, 2, from);
    store_bind_status(st, 3, to);
    sqlite3_bind_int(st, 4, phev_status_final(to));
    if (sqlite3_bind_parameter_count(st) >= 5) sqlite3_bind_int(st, 5, to == PHEV_STATUS_RUNNING);
    int rc = store_exec(s, st);
    return rc == STORE_OK && sqlite3_changes(s->db) == 0 ? STORE_NOT_FOUND : rc;
}

int store_job_start(phev_store *s, phev_job_kind kind, int64_t id) {
    return set_status(s, kind, id, PHEV_STATUS_QUEUED, PHEV_STATUS_RUNNING);
}

int store_job_under_limit(phev_store *s, phev_job_kind kind, int64_t team, int max_queued) {
    sqlite3_stmt *st = q(s, JOB_Q(kind, J_QUEUED_COUNT));
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, team);
    store_bind_status(st, 2, PHEV_STATUS_QUEUED);
    int64_t n = 0;
    int rc = store_scalar(s, st, &n);
    if (rc == STORE_NOT_FOUND) rc = STORE_ERROR;
    return rc == STORE_OK && max_queued > 0 && n >= max_queued ? STORE_LIMIT : rc;
}

static int request_cancel(phev_store *s, phev_job_kind kind, int64_t id) {
    sqlite3_stmt *st = q(s, JOB_Q(kind, J_REQUEST_CANCEL));
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, id);
    store_bind_status(st, 2, PHEV_STATUS_RUNNING);
    return store_exec(s, st);
}

int store_job_cancel(phev_store *s, phev_job_kind kind, int64_t team, int64_t id,
                     phev_job_status *was) {
    if (store_begin(s)) return STORE_ERROR;
    int rc = store_job_status(s, kind, team, id, was);
    phev_job_status to;
    int requested;
    if (rc == STORE_OK && !phev_job_transition(*was, PHEV_EVENT_CANCEL, &to, &requested))
        rc = requested ? request_cancel(s, kind, id) : set_status(s, kind, id, *was, to);
    return store_end(s, rc);
}

/* Running rows with (or without) a cancel request become cancelled (queued). */
static int recover_kind(phev_store *s, phev_job_kind kind, int cancel_requested, int *changed) {
    sqlite3_stmt *st = q(s, JOB_Q(kind, J_RECOVER));
    if (!st) return STORE_ERROR;
    phev_job_status to;
    phev_job_transition(PHEV_STATUS_RUNNING,
                        cancel_requested ? PHEV_EVENT_CANCELLED : PHEV_EVENT_STOP, &to, NULL);
    store_bind_status(st, 1, PHEV_STATUS_RUNNING);
    store_bind_status(st, 2, to);
    sqlite3_bind_int(st, 3, phev_status_final(to));
    sqlite3_bind_int(st, 4, cancel_requested);
    int rc = store_exec(s, st);
    if (changed) *changed = rc == STORE_OK ? sqlite3_changes(s->db) : 0;
    return rc;
}

int store_recover(phev_store *s, int *requeued) {
    *requeued = 0;
    if (store_begin(s)) return STORE_ERROR;
    int rc = STORE_OK;
    for (int k = 0; k < PHEV_JOB_N_KINDS && rc == STORE_OK; k++) {
        rc = recover_kind(s, (phev_job_kind)k, 1, NULL);
        if (rc == STORE_OK)
            rc = recover_kind(s, (phev_job_kind)k, 0, k == PHEV_JOB_RUN ? requeued : NULL);
    }
    return store_end(s, rc);
}

/* ------------------------------------------------------------------------------------------ */
/* Claiming a run or a bank                                                                   */

void store_claim_free(store_claim *c) {
    free(c->snapshot);
    free(c->summary_state);
    memset(c, 0, sizeof *c);
}

void store_job_free(store_job *j) {
    store_claim_free(&j->run);
    free(j->bank_params);
    memset(j, 0, sizeof *j);
}

static int read_claimed(phev_store *s, store_claim *c) {
    sqlite3_stmt *st = q(s, Q_RUN_CLAIMED);
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, c->id);
    int rc = sqlite3_step(st);
    if (rc == SQLITE_ROW) {
        const char *snap = store_col_text(st, 0);
        c->snapshot = strdup(snap ? snap : "");
        c->days_done = sqlite3_column_int(st, 1);
        c->replacements = sqlite3_column_int(st, 2);
        c->has_carry = store_col_blob_double(st, 3, &c->carry[0]) &&
                       store_col_blob_double(st, 4, &c->carry[1]) &&
                       store_col_blob_double(st, 5, &c->carry[2]);
        int n = sqlite3_column_bytes(st, 6);
        if (n > 0 && (c->summary_state = malloc((size_t)n))) {
            memcpy(c->summary_state, sqlite3_column_blob(st, 6), (size_t)n);
            c->summary_state_len = (size_t)n;
        }
        c->cancel_requested = sqlite3_column_int(st, 7);
    }
    store_done(st);
    return rc == SQLITE_ROW && c->snapshot ? STORE_OK : STORE_ERROR;
}

static int next_job(phev_store *s, store_job_kind *kind, int64_t *id) {
    sqlite3_stmt *st = q(s, Q_JOB_NEXT);
    if (!st) return STORE_ERROR;
    store_bind_status(st, 1, PHEV_STATUS_RUNNING);
    store_bind_status(st, 2, PHEV_STATUS_QUEUED);
    int rc = sqlite3_step(st);
    if (rc == SQLITE_ROW) {
        *kind = sqlite3_column_int(st, 0) ? STORE_JOB_BANK : STORE_JOB_RUN;
        *id = sqlite3_column_int64(st, 1);
    }
    store_done(st);
    return rc == SQLITE_ROW ? STORE_OK : rc == SQLITE_DONE ? STORE_NOT_FOUND : STORE_ERROR;
}

static int read_bank_claimed(phev_store *s, store_job *j) {
    sqlite3_stmt *st = q(s, Q_BANK_CLAIMED);
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, j->bank_id);
    int r = sqlite3_step(st);
    if (r == SQLITE_ROW) {
        const char *p = store_col_text(st, 0);
        j->bank_params = strdup(p ? p : "{}");
        j->bank_cancelled = sqlite3_column_int(st, 1);
    }
    store_done(st);
    return r == SQLITE_ROW && j->bank_params ? STORE_OK : STORE_ERROR;
}

int store_job_claim(phev_store *s, store_job *out) {
    memset(out, 0, sizeof *out);
    if (store_begin(s)) return STORE_ERROR;
    int64_t id = 0;
    int rc = next_job(s, &out->kind, &id);
    int bank = out->kind == STORE_JOB_BANK;
    /* found queued in this very transaction: it starts */
    if (rc == STORE_OK && store_job_start(s, bank ? PHEV_JOB_BANK : PHEV_JOB_RUN, id))
        rc = STORE_ERROR;
    if (rc == STORE_OK && bank) {
        out->bank_id = id;
        rc = read_bank_claimed(s, out);
    } else if (rc == STORE_OK) {
        out->run.id = id;
        rc = read_claimed(s, &out->run);
    }
    rc = store_end(s, rc);
    if (rc != STORE_OK) store_job_free(out);
    return rc;
}

/* ------------------------------------------------------------------------------------------ */
/* Metrics                                                                                    */

static int counts_of(phev_store *s, phev_job_kind kind, long out[PHEV_STATUS_N]) {
    sqlite3_stmt *st = q(s, JOB_Q(kind, J_COUNTS));
    if (!st) return STORE_ERROR;
    while (sqlite3_step(st) == SQLITE_ROW)
        out[store_col_status(st, 0)] += (long)sqlite3_column_int64(st, 1);
    store_done(st);
    return STORE_OK;
}

static int count(phev_store *s, int qid, long *out) {
    sqlite3_stmt *st = q(s, qid);
    int64_t n = 0;
    int rc = st ? store_scalar(s, st, &n) : STORE_ERROR;
    *out = (long)n;
    return rc == STORE_OK ? STORE_OK : STORE_ERROR;
}

int store_counts_get(phev_store *s, store_counts *c) {
    memset(c, 0, sizeof *c);
    if (counts_of(s, PHEV_JOB_RUN, c->runs) || counts_of(s, PHEV_JOB_BANK, c->banks) ||
        count(s, Q_COUNT_DAYS, &c->days) || count(s, Q_COUNT_TEAMS, &c->teams))
        return STORE_ERROR;
    return STORE_OK;
}
