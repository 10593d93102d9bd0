/* The library (store.h): teams, and what runs are made from: vehicles, price sets, uploaded
 * cycles and banks (a bank's generation is a job: its lifecycle is jobs.c's). */
#include <string.h>

#include "store_impl.h"

enum {
    Q_TEAM_INSERT,
    Q_TEAM_BY_PREFIX,
    Q_TEAM_GET,
    Q_TEAM_LIST,
    /* vehicles, prices, cycles: insert, get, get with body, list, in use, delete (x3) */
    Q_OBJ_FIRST,
    Q_BANK_INSERT = Q_OBJ_FIRST + 6 * STORE_N_KINDS,
    Q_BANK_GET,
    Q_BANK_GET_BODY,
    Q_BANK_LIST,
    Q_BANK_IN_USE,
    Q_BANK_DELETE,
    Q_BANK_FINISH,
    Q_N
};

#define OBJ_Q(kind, op) (Q_OBJ_FIRST + 6 * (kind) + (op))
enum { OBJ_INSERT, OBJ_GET, OBJ_GET_BODY, OBJ_LIST, OBJ_IN_USE, OBJ_DELETE };

/* A run made from it that is active: ?2 and ?3 are bound to queued and running. */
#define IN_USE(ref) "SELECT 1 FROM runs WHERE " ref " = ?1 AND status IN (?2, ?3) LIMIT 1"

#define BANK_COLUMNS                                                                               \
    "id, team_id, name, status, params, error, created_at, finished_at, public_id, "               \
    "cancel_requested"

#define OBJ_SQL(table, ref)                                                                        \
    "INSERT INTO " table " (team_id, name, body, info, public_id) VALUES (?1, ?2, ?3, ?4, ?5)",    \
        "SELECT id, team_id, name, NULL, info, created_at, public_id FROM " table                  \
        " WHERE id = ?1 AND team_id = ?2",                                                         \
        "SELECT id, team_id, name, body, info, created_at, public_id FROM " table                  \
        " WHERE id = ?1 AND team_id = ?2",                                                         \
        "SELECT id, team_id, name, NULL, info, created_at, public_id FROM " table                  \
        " WHERE team_id = ?1 AND id < ?2 ORDER BY id DESC LIMIT ?3",                               \
        IN_USE(ref), "DELETE FROM " table " WHERE id = ?1 AND team_id = ?2"

static const char *const sql_text[Q_N] = {
    [Q_TEAM_INSERT] = "INSERT INTO teams (name, token_prefix, token_hash, public_id) "
                      "VALUES (?1, ?2, ?3, ?4)",
    [Q_TEAM_BY_PREFIX] = "SELECT id, name, token_prefix, token_hash, created_at, public_id "
                         "FROM teams WHERE token_prefix = ?1",
    [Q_TEAM_GET] = "SELECT id, name, token_prefix, token_hash, created_at, public_id FROM teams "
                   "WHERE id = ?1",
    [Q_TEAM_LIST] = "SELECT id, name, token_prefix, token_hash, created_at, public_id FROM teams "
                    "WHERE id < ?1 ORDER BY id DESC LIMIT ?2",
    [Q_OBJ_FIRST] = OBJ_SQL("vehicles", "vehicle_id"),
    OBJ_SQL("prices", "prices_id"),
    OBJ_SQL("cycles", "cycle_id"),
    [Q_BANK_INSERT] = "INSERT INTO banks (team_id, name, status, params, public_id) "
                      "VALUES (?1, ?2, ?5, ?3, ?4)",
    [Q_BANK_GET] = "SELECT " BANK_COLUMNS ", NULL FROM banks WHERE id = ?1 AND team_id = ?2",
    [Q_BANK_GET_BODY] = "SELECT " BANK_COLUMNS ", body FROM banks WHERE id = ?1 AND team_id = ?2",
    [Q_BANK_LIST] = "SELECT " BANK_COLUMNS ", NULL FROM banks WHERE team_id = ?1 AND id < ?2 "
                    "ORDER BY id DESC LIMIT ?3",
    [Q_BANK_IN_USE] = IN_USE("bank_id"),
    [Q_BANK_DELETE] = "DELETE FROM banks WHERE id = ?1 AND team_id = ?2",
    /* the end of a generation: ?2 the status, ?3 the body (done), ?4 the error (failed; kept
     * unless ?5), ?6 whether the status is final, ?7 running */
    [Q_BANK_FINISH] = "UPDATE banks SET status = ?2, body = COALESCE(?3, body), "
                      "error = CASE WHEN ?5 THEN ?4 ELSE error END, "
                      "finished_at = CASE WHEN ?6 THEN " NOW " ELSE finished_at END "
                      "WHERE id = ?1 AND status = ?7",
};

static sqlite3_stmt *q(phev_store *s, int id) {
    return store_stmt(s, SQL_LIBRARY, id, sql_text);
}

/* ------------------------------------------------------------------------------------------ */
/* Teams                                                                                      */

static void team_row(sqlite3_stmt *st, void *cb, void *ctx) {
    store_team_row r = {sqlite3_column_int64(st, 0), store_col_text(st, 1),
                        store_col_text(st, 2),       store_col_text(st, 4),
                        sqlite3_column_blob(st, 3),  store_col_text(st, 5)};
    if (sqlite3_column_bytes(st, 3) != 32) r.token_hash = NULL;
    ((store_team_cb)cb)(ctx, &r);
}

int store_team_create(phev_store *s, const char *name, const char *token_prefix,
                      const unsigned char hash[32], int64_t *id, char public_id[PHEV_ID_MAX]) {
    sqlite3_stmt *st = q(s, Q_TEAM_INSERT);
    if (!st || store_writable(s)) return STORE_ERROR;
    store_bind_text(st, 1, name);
    store_bind_text(st, 2, token_prefix);
    sqlite3_bind_blob(st, 3, hash, 32, SQLITE_TRANSIENT);
    if (store_bind_new_id(s, st, 4, PHEV_ID_TEAM, public_id)) return store_done(st), STORE_ERROR;
    int rc = store_exec(s, st);
    if (rc == STORE_OK) *id = sqlite3_last_insert_rowid(s->db);
    return rc;
}

int store_team_by_prefix(phev_store *s, const char *prefix, store_team_cb cb, void *ctx) {
    sqlite3_stmt *st = q(s, Q_TEAM_BY_PREFIX);
    if (!st) return STORE_ERROR;
    store_bind_text(st, 1, prefix);
    return store_each_row(s, st, team_row, (void *)cb, ctx);
}

int store_team_get(phev_store *s, int64_t id, store_team_cb cb, void *ctx) {
    sqlite3_stmt *st = q(s, Q_TEAM_GET);
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, id);
    return store_each_row(s, st, team_row, (void *)cb, ctx);
}

int store_team_list(phev_store *s, int64_t before_id, int limit, store_team_cb cb, void *ctx) {
    sqlite3_stmt *st = q(s, Q_TEAM_LIST);
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, before_id);
    sqlite3_bind_int(st, 2, limit);
    return store_list_rc(store_each_row(s, st, team_row, (void *)cb, ctx));
}

/* ------------------------------------------------------------------------------------------ */
/* Vehicles, prices, cycles                                                                   */

static void object_row(sqlite3_stmt *st, void *cb, void *ctx) {
    store_object_row r = {sqlite3_column_int64(st, 0), sqlite3_column_int64(st, 1),
                          store_col_text(st, 2),       store_col_text(st, 3),
                          store_col_text(st, 4),       store_col_text(st, 5),
                          store_col_text(st, 6)};
    ((store_object_cb)cb)(ctx, &r);
}

static const phev_id_kind object_id_kind[STORE_N_KINDS] = {PHEV_ID_VEHICLE, PHEV_ID_PRICES,
                                                           PHEV_ID_CYCLE};

int store_object_create(phev_store *s, store_kind kind, int64_t team, const char *name,
                        const char *body, const char *info, int64_t *id,
                        char public_id[PHEV_ID_MAX]) {
    sqlite3_stmt *st = q(s, OBJ_Q(kind, OBJ_INSERT));
    if (!st || store_writable(s)) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, team);
    store_bind_text(st, 2, name);
    store_bind_text(st, 3, body);
    store_bind_text(st, 4, info);
    if (store_bind_new_id(s, st, 5, object_id_kind[kind], public_id))
        return store_done(st), STORE_ERROR;
    int rc = store_exec(s, st);
    if (rc == STORE_OK) *id = sqlite3_last_insert_rowid(s->db);
    return rc;
}

int store_object_get(phev_store *s, store_kind kind, int64_t team, int64_t id, int with_body,
                     store_object_cb cb, void *ctx) {
    sqlite3_stmt *st = q(s, OBJ_Q(kind, with_body ? OBJ_GET_BODY : OBJ_GET));
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, id);
    sqlite3_bind_int64(st, 2, team);
    return store_each_row(s, st, object_row, (void *)cb, ctx);
}

int store_object_list(phev_store *s, store_kind kind, int64_t team, int64_t before_id, int limit,
                      store_object_cb cb, void *ctx) {
    sqlite3_stmt *st = q(s, OBJ_Q(kind, OBJ_LIST));
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, team);
    sqlite3_bind_int64(st, 2, before_id);
    sqlite3_bind_int(st, 3, limit);
    return store_list_rc(store_each_row(s, st, object_row, (void *)cb, ctx));
}

/* 1 when a run the statement finds (bound to `id`) is active: queued or running. */
static int used_by_active_run(phev_store *s, int qid, int64_t id) {
    sqlite3_stmt *st = q(s, qid);
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, id);
    store_bind_status(st, 2, PHEV_STATUS_QUEUED);
    store_bind_status(st, 3, PHEV_STATUS_RUNNING);
    int rc = sqlite3_step(st);
    store_done(st);
    return rc == SQLITE_ROW ? 1 : rc == SQLITE_DONE ? 0 : STORE_ERROR;
}

/* 1 when the statement (bound to id, team) returns a row. */
static int owned(phev_store *s, int qid, int64_t team, int64_t id) {
    sqlite3_stmt *st = q(s, qid);
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, id);
    sqlite3_bind_int64(st, 2, team);
    int rc = sqlite3_step(st);
    store_done(st);
    return rc == SQLITE_ROW ? 1 : rc == SQLITE_DONE ? 0 : STORE_ERROR;
}

/* Deletes id of the team unless an active run was made from it, atomically. Ownership is
 * checked first so that another team's resource answers 404, never 409. */
static int delete_unless_used(phev_store *s, int owned_q, int in_use_q, int delete_q, int64_t team,
                              int64_t id) {
    if (store_begin(s)) return STORE_ERROR;
    int mine = owned(s, owned_q, team, id),
        used = mine == 1 ? used_by_active_run(s, in_use_q, id) : 0, rc;
    if (mine < 0 || used < 0)
        rc = STORE_ERROR;
    else if (!mine)
        rc = STORE_NOT_FOUND;
    else if (used)
        rc = STORE_CONFLICT;
    else {
        sqlite3_stmt *st = q(s, delete_q);
        if (!st)
            rc = STORE_ERROR;
        else {
            sqlite3_bind_int64(st, 1, id);
            sqlite3_bind_int64(st, 2, team);
            rc = store_exec(s, st);
        }
    }
    return store_end(s, rc);
}

int store_object_delete(phev_store *s, store_kind kind, int64_t team, int64_t id) {
    return delete_unless_used(s, OBJ_Q(kind, OBJ_GET), OBJ_Q(kind, OBJ_IN_USE),
                              OBJ_Q(kind, OBJ_DELETE), team, id);
}

/* ------------------------------------------------------------------------------------------ */
/* Banks                                                                                      */

static void bank_row(sqlite3_stmt *st, void *cb, void *ctx) {
    store_bank_row r = {.id = sqlite3_column_int64(st, 0),
                        .team_id = sqlite3_column_int64(st, 1),
                        .name = store_col_text(st, 2),
                        .status = store_col_status(st, 3),
                        .params = store_col_text(st, 4),
                        .error = store_col_text(st, 5),
                        .created_at = store_col_text(st, 6),
                        .finished_at = store_col_text(st, 7),
                        .public_id = store_col_text(st, 8),
                        .cancel_requested = sqlite3_column_int(st, 9),
                        .body = store_col_text(st, 10)};
    ((store_bank_cb)cb)(ctx, &r);
}

int store_bank_create(phev_store *s, int64_t team, const char *name, const char *params,
                      int max_queued, int64_t *id, char public_id[PHEV_ID_MAX]) {
    if (store_begin(s)) return STORE_ERROR;
    int rc = store_job_under_limit(s, PHEV_JOB_BANK, team, max_queued);
    sqlite3_stmt *st = rc == STORE_OK ? q(s, Q_BANK_INSERT) : NULL;
    if (rc == STORE_OK && !st) rc = STORE_ERROR;
    if (rc == STORE_OK) {
        sqlite3_bind_int64(st, 1, team);
        store_bind_text(st, 2, name);
        store_bind_text(st, 3, params);
        store_bind_status(st, 5, PHEV_STATUS_QUEUED);
        rc = store_bind_new_id(s, st, 4, PHEV_ID_BANK, public_id) ? (store_done(st), STORE_ERROR)
                                                                  : store_exec(s, st);
    }
    if (rc == STORE_OK) *id = sqlite3_last_insert_rowid(s->db);
    return store_end(s, rc);
}

int store_bank_get(phev_store *s, int64_t team, int64_t id, int with_body, store_bank_cb cb,
                   void *ctx) {
    sqlite3_stmt *st = q(s, with_body ? Q_BANK_GET_BODY : Q_BANK_GET);
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, id);
    sqlite3_bind_int64(st, 2, team);
    return store_each_row(s, st, bank_row, (void *)cb, ctx);
}

int store_bank_list(phev_store *s, int64_t team, int64_t before_id, int limit, store_bank_cb cb,
                    void *ctx) {
    sqlite3_stmt *st = q(s, Q_BANK_LIST);
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, team);
    sqlite3_bind_int64(st, 2, before_id);
    sqlite3_bind_int(st, 3, limit);
    return store_list_rc(store_each_row(s, st, bank_row, (void *)cb, ctx));
}

int store_bank_delete(phev_store *s, int64_t team, int64_t id) {
    return delete_unless_used(s, Q_BANK_GET, Q_BANK_IN_USE, Q_BANK_DELETE, team, id);
}

int store_bank_finish(phev_store *s, int64_t id, phev_job_status status, const char *body,
                      const char *error) {
    if (!phev_job_can(PHEV_STATUS_RUNNING, status) || status == PHEV_STATUS_RUNNING)
        return STORE_ERROR;
    if (store_begin(s)) return STORE_ERROR;
    sqlite3_stmt *st = q(s, Q_BANK_FINISH);
    int rc = st ? STORE_OK : STORE_ERROR;
    if (rc == STORE_OK) {
        sqlite3_bind_int64(st, 1, id);
        store_bind_status(st, 2, status);
        store_bind_text(st, 3, status == PHEV_STATUS_DONE ? body : NULL);
        store_bind_text(st, 4, status == PHEV_STATUS_FAILED ? error : NULL);
        sqlite3_bind_int(st, 5, status == PHEV_STATUS_DONE || status == PHEV_STATUS_FAILED);
        sqlite3_bind_int(st, 6, phev_status_final(status));
        store_bind_status(st, 7, PHEV_STATUS_RUNNING);
        rc = store_exec(s, st);
        if (rc == STORE_OK && sqlite3_changes(s->db) == 0) rc = STORE_NOT_FOUND;
    }
    return store_end(s, rc);
}
