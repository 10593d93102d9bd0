/* Runs (store.h): their rows, tags and days, and the worker's batches of days with the carry
 * state (the lifecycle's statements are jobs.c's). */
#include <stdlib.h>
#include <string.h>

#include "store_impl.h"

enum {
    Q_RUN_INSERT,
    Q_TAG_INSERT,
    Q_TAG_CLEAR,
    Q_RUN_GET,
    Q_RUN_GET_SNAPSHOT,
    Q_RUN_LIST,
    Q_RUN_UPDATE,
    Q_RUN_DELETE,
    Q_RUN_OWNER,
    Q_DAYS,
    Q_DAYS_PROFILE,
    Q_DAY_INSERT,
    Q_RUN_CHECKPOINT,
    Q_N
};

/* The run columns read by run_row(); the same in get, get-with-snapshot and list. */
#define RUN_COLUMNS                                                                                \
    "r.id, r.team_id, t.name, r.name, r.status, r.shared, r.strategy, r.tags, r.inputs, "          \
    "r.max_days, r.days_done, r.summary, r.eol_reason, r.error, r.cancel_requested, "              \
    "r.compute_s, r.created_at, r.started_at, r.finished_at, r.carry_soc, r.carry_delta_b, "       \
    "r.carry_delta_fc, r.public_id, t.public_id, r.share_snapshot"

static const char *const sql_text[Q_N] = {
    [Q_RUN_INSERT] = "INSERT INTO runs (team_id, name, status, shared, strategy, tags, inputs, "
                     "snapshot, vehicle_id, prices_id, cycle_id, bank_id, max_days, public_id, "
                     "share_snapshot) VALUES (?1, ?2, ?15, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, "
                     "?11, ?12, ?13, ?14)",
    [Q_TAG_INSERT] = "INSERT OR IGNORE INTO run_tags (run_id, tag) VALUES (?1, ?2)",
    [Q_TAG_CLEAR] = "DELETE FROM run_tags WHERE run_id = ?1",
    [Q_RUN_GET] = "SELECT " RUN_COLUMNS ", NULL FROM runs r JOIN teams t ON t.id = r.team_id "
                  "WHERE r.id = ?1 AND (r.team_id = ?2 OR r.shared = 1)",
    [Q_RUN_GET_SNAPSHOT] = "SELECT " RUN_COLUMNS ", r.snapshot FROM runs r "
                           "JOIN teams t ON t.id = r.team_id "
                           "WHERE r.id = ?1 AND (r.team_id = ?2 OR r.shared = 1)",
    [Q_RUN_LIST] = "SELECT " RUN_COLUMNS ", NULL FROM runs r JOIN teams t ON t.id = r.team_id "
                   "WHERE (r.team_id = ?1 OR r.shared = 1) AND r.id < ?2 "
                   "AND (?3 IS NULL OR r.status = ?3) AND (?4 IS NULL OR r.strategy = ?4) "
                   "AND (?5 IS NULL OR r.shared = ?5) "
                   "AND (?6 IS NULL OR EXISTS (SELECT 1 FROM run_tags g "
                   "WHERE g.run_id = r.id AND g.tag = ?6)) "
                   "AND (?7 IS NULL OR (r.team_id = ?1) = ?7) "
                   "ORDER BY r.id DESC LIMIT ?8",
    [Q_RUN_UPDATE] = "UPDATE runs SET name = COALESCE(?3, name), "
                     "shared = CASE WHEN ?4 < 0 THEN shared ELSE ?4 END, "
                     "tags = COALESCE(?5, tags), "
                     "share_snapshot = CASE WHEN ?6 < 0 THEN share_snapshot ELSE ?6 END "
                     "WHERE id = ?1 AND team_id = ?2",
    [Q_RUN_DELETE] = "DELETE FROM runs WHERE id = ?1 AND team_id = ?2",
    [Q_RUN_OWNER] = "SELECT team_id FROM runs WHERE id = ?1 AND (team_id = ?2 OR shared = 1)",
    [Q_DAYS] = "SELECT day, body, NULL FROM days WHERE run_id = ?1 AND day BETWEEN ?2 AND ?3 "
               "ORDER BY day",
    [Q_DAYS_PROFILE] = "SELECT day, body, profile FROM days WHERE run_id = ?1 "
                       "AND day BETWEEN ?2 AND ?3 ORDER BY day",
    [Q_DAY_INSERT] = "INSERT INTO days (run_id, day, body, profile) VALUES (?1, ?2, ?3, ?4)",
    /* ?10 the status after the batch (running: stays), ?13 whether it is final, ?14 running */
    [Q_RUN_CHECKPOINT] =
        "UPDATE runs SET days_done = ?2, carry_replacements = ?3, carry_soc = ?4, "
        "carry_delta_b = ?5, carry_delta_fc = ?6, summary_state = COALESCE(?7, summary_state), "
        "summary = COALESCE(?8, summary), "
        "compute_s = compute_s + ?9, status = ?10, eol_reason = ?11, "
        "error = ?12, finished_at = CASE WHEN ?13 THEN " NOW
        " ELSE finished_at END WHERE id = ?1 AND status = ?14",
};

static sqlite3_stmt *q(phev_store *s, int id) {
    return store_stmt(s, SQL_RUNS, id, sql_text);
}

static int insert_tags(phev_store *s, int64_t run, const char *const *tags, int n) {
    for (int i = 0; i < n; i++) {
        sqlite3_stmt *st = q(s, Q_TAG_INSERT);
        if (!st) return STORE_ERROR;
        sqlite3_bind_int64(st, 1, run);
        store_bind_text(st, 2, tags[i]);
        if (store_exec(s, st)) return STORE_ERROR;
    }
    return STORE_OK;
}

/* The limit check and the insert share the transaction, so concurrent posts cannot overshoot. */
int store_run_create(phev_store *s, const store_run_new *r, int64_t *id,
                     char public_id[PHEV_ID_MAX]) {
    if (store_begin(s)) return STORE_ERROR;
    int rc = store_job_under_limit(s, PHEV_JOB_RUN, r->team_id, r->max_queued);
    sqlite3_stmt *st = rc == STORE_OK ? q(s, Q_RUN_INSERT) : NULL;
    if (rc == STORE_OK && !st) rc = STORE_ERROR;
    if (rc == STORE_OK) {
        sqlite3_bind_int64(st, 1, r->team_id);
        store_bind_text(st, 2, r->name);
        sqlite3_bind_int(st, 3, r->shared);
        store_bind_text(st, 4, r->strategy);
        store_bind_text(st, 5, r->tags_json);
        store_bind_text(st, 6, r->inputs);
        store_bind_text(st, 7, r->snapshot);
        store_bind_id(st, 8, r->vehicle_id);
        store_bind_id(st, 9, r->prices_id);
        store_bind_id(st, 10, r->cycle_id);
        store_bind_id(st, 11, r->bank_id);
        sqlite3_bind_int(st, 12, r->max_days);
        sqlite3_bind_int(st, 14, r->share_snapshot);
        store_bind_status(st, 15, PHEV_STATUS_QUEUED);
        rc = store_bind_new_id(s, st, 13, PHEV_ID_RUN, public_id) ? (store_done(st), STORE_ERROR)
                                                                  : store_exec(s, st);
    }
    if (rc == STORE_OK) {
        *id = sqlite3_last_insert_rowid(s->db);
        rc = insert_tags(s, *id, r->tags, r->n_tags);
    }
    return store_end(s, rc);
}

static void run_row(sqlite3_stmt *st, void *cb, void *ctx) {
    double carry[3];
    int has_carry = store_col_blob_double(st, 19, &carry[0]) &&
                    store_col_blob_double(st, 20, &carry[1]) &&
                    store_col_blob_double(st, 21, &carry[2]);
    store_run_row r = {
        .id = sqlite3_column_int64(st, 0),
        .team_id = sqlite3_column_int64(st, 1),
        .team_name = store_col_text(st, 2),
        .name = store_col_text(st, 3),
        .status = store_col_status(st, 4),
        .shared = sqlite3_column_int(st, 5),
        .strategy = store_col_text(st, 6),
        .tags = store_col_text(st, 7),
        .inputs = store_col_text(st, 8),
        .max_days = sqlite3_column_int(st, 9),
        .days_done = sqlite3_column_int(st, 10),
        .summary = store_col_text(st, 11),
        .eol_reason = store_col_text(st, 12),
        .error = store_col_text(st, 13),
        .cancel_requested = sqlite3_column_int(st, 14),
        .compute_s = sqlite3_column_double(st, 15),
        .created_at = store_col_text(st, 16),
        .started_at = store_col_text(st, 17),
        .finished_at = store_col_text(st, 18),
        .carry = has_carry ? carry : NULL,
        .public_id = store_col_text(st, 22),
        .team_public_id = store_col_text(st, 23),
        .share_snapshot = sqlite3_column_int(st, 24),
        .snapshot = store_col_text(st, 25),
    };
    ((store_run_cb)cb)(ctx, &r);
}

int store_run_get(phev_store *s, int64_t viewer_team, int64_t id, int with_snapshot,
                  store_run_cb cb, void *ctx) {
    sqlite3_stmt *st = q(s, with_snapshot ? Q_RUN_GET_SNAPSHOT : Q_RUN_GET);
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, id);
    sqlite3_bind_int64(st, 2, viewer_team);
    return store_each_row(s, st, run_row, (void *)cb, ctx);
}

int store_run_list(phev_store *s, int64_t viewer_team, const store_run_filter *f, int64_t before_id,
                   int limit, store_run_cb cb, void *ctx) {
    sqlite3_stmt *st = q(s, Q_RUN_LIST);
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, viewer_team);
    sqlite3_bind_int64(st, 2, before_id);
    if (f->status >= 0) store_bind_status(st, 3, (phev_job_status)f->status);
    store_bind_text(st, 4, f->strategy);
    if (f->shared >= 0) sqlite3_bind_int(st, 5, f->shared);
    store_bind_text(st, 6, f->tag);
    if (f->mine >= 0) sqlite3_bind_int(st, 7, f->mine);
    sqlite3_bind_int(st, 8, limit);
    return store_list_rc(store_each_row(s, st, run_row, (void *)cb, ctx));
}

int store_run_update(phev_store *s, int64_t team, int64_t id, const char *name, int shared,
                     int share_snapshot, const char *tags_json, const char *const *tags,
                     int n_tags) {
    if (store_begin(s)) return STORE_ERROR;
    sqlite3_stmt *st = q(s, Q_RUN_UPDATE);
    int rc = st ? STORE_OK : STORE_ERROR;
    if (rc == STORE_OK) {
        sqlite3_bind_int64(st, 1, id);
        sqlite3_bind_int64(st, 2, team);
        store_bind_text(st, 3, name);
        sqlite3_bind_int(st, 4, shared);
        store_bind_text(st, 5, tags_json);
        sqlite3_bind_int(st, 6, share_snapshot);
        rc = store_exec(s, st);
        if (rc == STORE_OK && sqlite3_changes(s->db) == 0) rc = STORE_NOT_FOUND;
    }
    if (rc == STORE_OK && tags_json) {
        sqlite3_stmt *clear = q(s, Q_TAG_CLEAR);
        if (!clear)
            rc = STORE_ERROR;
        else {
            sqlite3_bind_int64(clear, 1, id);
            rc = store_exec(s, clear);
        }
        if (rc == STORE_OK) rc = insert_tags(s, id, tags, n_tags);
    }
    return store_end(s, rc);
}

int store_run_delete(phev_store *s, int64_t team, int64_t id) {
    sqlite3_stmt *st = q(s, Q_RUN_DELETE);
    if (!st || store_writable(s)) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, id);
    sqlite3_bind_int64(st, 2, team);
    int rc = store_exec(s, st);
    if (rc == STORE_OK && sqlite3_changes(s->db) == 0) rc = STORE_NOT_FOUND;
    return rc;
}

int store_run_owner(phev_store *s, int64_t viewer_team, int64_t id, int64_t *owner) {
    sqlite3_stmt *st = q(s, Q_RUN_OWNER);
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, id);
    sqlite3_bind_int64(st, 2, viewer_team);
    return store_scalar(s, st, owner);
}

static void day_row(sqlite3_stmt *st, void *cb, void *ctx) {
    ((store_day_cb)cb)(ctx, sqlite3_column_int(st, 0), store_col_text(st, 1),
                       (size_t)sqlite3_column_bytes(st, 1), store_col_text(st, 2));
}

int store_days(phev_store *s, int64_t run_id, int from, int to, int with_profile, store_day_cb cb,
               void *ctx) {
    sqlite3_stmt *st = q(s, with_profile ? Q_DAYS_PROFILE : Q_DAYS);
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, run_id);
    sqlite3_bind_int(st, 2, from);
    sqlite3_bind_int(st, 3, to);
    return store_list_rc(store_each_row(s, st, day_row, (void *)cb, ctx));
}

/* ------------------------------------------------------------------------------------------ */
/* A worker's batch of days                                                                   */

static int insert_days(phev_store *s, const store_batch *b) {
    for (int i = 0; i < b->n; i++) {
        sqlite3_stmt *st = q(s, Q_DAY_INSERT);
        if (!st) return STORE_ERROR;
        sqlite3_bind_int64(st, 1, b->run_id);
        sqlite3_bind_int(st, 2, b->day[i]);
        sqlite3_bind_text(st, 3, b->body[i], -1, SQLITE_STATIC);
        if (b->profile && b->profile[i]) sqlite3_bind_text(st, 4, b->profile[i], -1, SQLITE_STATIC);
        int rc = store_exec(s, st);
        if (rc) return rc;
    }
    return STORE_OK;
}

static int checkpoint(phev_store *s, const store_batch *b) {
    sqlite3_stmt *st = q(s, Q_RUN_CHECKPOINT);
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, b->run_id);
    sqlite3_bind_int(st, 2, b->days_done);
    sqlite3_bind_int(st, 3, b->replacements);
    for (int i = 0; i < 3; i++)
        sqlite3_bind_blob(st, 4 + i, &b->carry[i], sizeof(double), SQLITE_TRANSIENT);
    if (b->summary_state)
        sqlite3_bind_blob(st, 7, b->summary_state, (int)b->summary_state_len, SQLITE_STATIC);
    store_bind_text(st, 8, b->summary_json);
    sqlite3_bind_double(st, 9, b->compute_s);
    store_bind_status(st, 10, b->status);
    store_bind_text(st, 11, b->eol_reason);
    store_bind_text(st, 12, b->error);
    sqlite3_bind_int(st, 13, phev_status_final(b->status));
    store_bind_status(st, 14, PHEV_STATUS_RUNNING);
    int rc = store_exec(s, st);
    if (rc == STORE_OK && sqlite3_changes(s->db) == 0) rc = STORE_NOT_FOUND;
    return rc;
}

/* The run row is updated first: if it is gone or no longer running, nothing is inserted. */
int store_commit_batch(phev_store *s, const store_batch *b) {
    if (!phev_job_can(PHEV_STATUS_RUNNING, b->status)) return STORE_ERROR;
    if (store_begin(s)) return STORE_ERROR;
    int rc = checkpoint(s, b);
    if (rc == STORE_OK) rc = insert_days(s, b);
    return store_end(s, rc);
}
