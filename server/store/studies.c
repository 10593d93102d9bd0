/* Sweeps and replacement studies (store.h): one table of both kinds (migration 006), their
 * items in order, the claim of the next one and the workers' batches of items (the lifecycle's
 * statements are jobs.c's). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "store_impl.h"

/* The statements of one study kind, in the order of STUDY_SQL. */
enum { ST_INSERT, ST_GET, ST_LIST, ST_DELETE, ST_NEXT, ST_GET_SNAPSHOT, ST_N };
#define STUDY_Q(kind, op) (ST_N * (int)(kind) + (op))

/* Items belong to one study whichever its kind. */
enum {
    Q_ITEMS = ST_N * STORE_N_STUDY_KINDS,
    Q_CLAIMED,
    Q_ITEM_INSERT,
    Q_CHECKPOINT,
    Q_CANCEL_FLAG,
    Q_ITEM,
    Q_ITEM_INDICES,
    Q_SET_SLURM,
    Q_WAITING,
    Q_N
};

#define STUDY_COLUMNS                                                                              \
    "id, team_id, name, status, spec, items_total, items_done, bounds, cancel_requested, error, "  \
    "compute_s, created_at, started_at, finished_at, base, public_id, executor, slurm"

/* The statements of a study kind ('sweep', 'replace'), in the order of the ST_ enum. */
#define STUDY_SQL(kind)                                                                            \
    "INSERT INTO studies (kind, team_id, name, status, snapshot, spec, items_total, base, "        \
    "public_id, executor) VALUES ('" kind "', ?1, ?2, ?8, ?3, ?4, ?5, ?6, ?7, ?9)",                \
        "SELECT " STUDY_COLUMNS " FROM studies WHERE id = ?1 AND team_id = ?2 AND kind = '" kind   \
        "'",                                                                                       \
        "SELECT " STUDY_COLUMNS " FROM studies WHERE team_id = ?1 AND id < ?3 AND kind = '" kind   \
        "' ORDER BY id DESC LIMIT ?2",                                                             \
        "DELETE FROM studies WHERE id = ?1 AND team_id = ?2 AND kind = '" kind "'",                \
        "SELECT id FROM studies WHERE status = ?1 AND kind = '" kind "' AND executor = ?2 "        \
        "ORDER BY id LIMIT 1",                                                                     \
        "SELECT " STUDY_COLUMNS ", snapshot FROM studies WHERE id = ?1 AND team_id = ?2 "          \
        "AND kind = '" kind "'"

static const char *const sql_text[Q_N] = {
    /* in the order of store_study_kind */
    STUDY_SQL("sweep"),
    STUDY_SQL("replace"),
    [Q_ITEMS] = "SELECT idx, body FROM study_items WHERE study_id = ?1 ORDER BY idx",
    [Q_CLAIMED] = "SELECT snapshot, spec, bounds, items_done, items_total, cancel_requested, "
                  "slurm, public_id FROM studies WHERE id = ?1",
    [Q_ITEM_INSERT] = "INSERT INTO study_items (study_id, idx, body) VALUES (?1, ?2, ?3)",
    /* ?4 the status after the batch (running: stays), ?6 whether it is final, ?7 running */
    [Q_CHECKPOINT] = "UPDATE studies SET items_done = (SELECT COUNT(*) FROM study_items "
                     "WHERE study_id = ?1), bounds = COALESCE(?2, bounds), "
                     "compute_s = compute_s + ?3, error = ?5, status = ?4, "
                     "finished_at = CASE WHEN ?6 THEN " NOW " ELSE finished_at END "
                     "WHERE id = ?1 AND status = ?7",
    [Q_CANCEL_FLAG] = "SELECT cancel_requested FROM studies WHERE id = ?1",
    [Q_ITEM] = "SELECT idx, body FROM study_items WHERE study_id = ?1 AND idx = ?2",
    [Q_ITEM_INDICES] = "SELECT idx, NULL FROM study_items WHERE study_id = ?1",
    [Q_SET_SLURM] = "UPDATE studies SET slurm = ?2 WHERE id = ?1 AND status = ?3",
    [Q_WAITING] = "SELECT count(*) FROM studies WHERE executor = ?1 AND status IN (?2, ?3)",
};

static sqlite3_stmt *q(phev_store *s, int id) {
    return store_stmt(s, SQL_STUDIES, id, sql_text);
}

static phev_executor store_col_executor(sqlite3_stmt *st, int col) {
    phev_executor e = PHEV_EXECUTOR_LOCAL;
    phev_executor_parse(store_col_text(st, col), &e);
    return e;
}

static void study_row(sqlite3_stmt *st, void *cb, void *ctx) {
    store_study_row r = {
        .id = sqlite3_column_int64(st, 0),
        .team_id = sqlite3_column_int64(st, 1),
        .name = store_col_text(st, 2),
        .status = store_col_status(st, 3),
        .spec = store_col_text(st, 4),
        .items_total = sqlite3_column_int(st, 5),
        .items_done = sqlite3_column_int(st, 6),
        .bounds = store_col_text(st, 7),
        .cancel_requested = sqlite3_column_int(st, 8),
        .error = store_col_text(st, 9),
        .compute_s = sqlite3_column_double(st, 10),
        .created_at = store_col_text(st, 11),
        .started_at = store_col_text(st, 12),
        .finished_at = store_col_text(st, 13),
        .base = store_col_text(st, 14),
        .public_id = store_col_text(st, 15),
        .executor = store_col_executor(st, 16),
        .slurm = store_col_text(st, 17),
        .snapshot = sqlite3_column_count(st) > 18 ? store_col_text(st, 18) : NULL,
    };
    ((store_study_cb)cb)(ctx, &r);
}

int store_study_create(phev_store *s, store_study_kind kind, int64_t team, const char *name,
                       const char *snapshot, const char *base, const char *spec, int items_total,
                       phev_executor executor, int max_queued, int64_t *id,
                       char public_id[PHEV_ID_MAX]) {
    if (store_begin(s)) return STORE_ERROR;
    int rc = store_job_under_limit(s, store_study_job(kind), team, max_queued);
    sqlite3_stmt *st = NULL;
    if (rc == STORE_OK && !(st = q(s, STUDY_Q(kind, ST_INSERT)))) rc = STORE_ERROR;
    if (rc == STORE_OK) {
        sqlite3_bind_int64(st, 1, team);
        store_bind_text(st, 2, name);
        store_bind_text(st, 3, snapshot);
        store_bind_text(st, 4, spec);
        sqlite3_bind_int(st, 5, items_total);
        store_bind_text(st, 6, base);
        store_bind_status(st, 8, PHEV_STATUS_QUEUED);
        store_bind_text(st, 9, phev_executor_name(executor));
        rc = store_bind_new_id(s, st, 7, kind == STORE_SWEEP ? PHEV_ID_SWEEP : PHEV_ID_REPLACE,
                               public_id)
                 ? (store_done(st), STORE_ERROR)
                 : store_exec(s, st);
    }
    if (rc == STORE_OK) *id = sqlite3_last_insert_rowid(s->db);
    return store_end(s, rc);
}

int store_study_get(phev_store *s, store_study_kind kind, int64_t team, int64_t id,
                    int with_snapshot, store_study_cb cb, void *ctx) {
    sqlite3_stmt *st = q(s, STUDY_Q(kind, with_snapshot ? ST_GET_SNAPSHOT : ST_GET));
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, id);
    sqlite3_bind_int64(st, 2, team);
    return store_each_row(s, st, study_row, (void *)cb, ctx);
}

int store_study_list(phev_store *s, store_study_kind kind, int64_t team, int64_t before_id,
                     int limit, store_study_cb cb, void *ctx) {
    sqlite3_stmt *st = q(s, STUDY_Q(kind, ST_LIST));
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, team);
    sqlite3_bind_int(st, 2, limit);
    sqlite3_bind_int64(st, 3, before_id);
    return store_list_rc(store_each_row(s, st, study_row, (void *)cb, ctx));
}

int store_study_delete(phev_store *s, store_study_kind kind, int64_t team, int64_t id) {
    if (store_begin(s)) return STORE_ERROR;
    phev_job_status status;
    int rc = store_job_status(s, store_study_job(kind), team, id, &status);
    sqlite3_stmt *st = rc == STORE_OK ? q(s, STUDY_Q(kind, ST_DELETE)) : NULL;
    if (rc == STORE_OK && !st) rc = STORE_ERROR;
    if (rc == STORE_OK) {
        sqlite3_bind_int64(st, 1, id);
        sqlite3_bind_int64(st, 2, team);
        rc = store_exec(s, st);
    }
    return store_end(s, rc);
}

static void item_row(sqlite3_stmt *st, void *cb, void *ctx) {
    ((store_item_cb)cb)(ctx, sqlite3_column_int(st, 0), store_col_text(st, 1),
                        (size_t)sqlite3_column_bytes(st, 1));
}

int store_study_items(phev_store *s, int64_t id, store_item_cb cb, void *ctx) {
    sqlite3_stmt *st = q(s, Q_ITEMS);
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, id);
    return store_list_rc(store_each_row(s, st, item_row, (void *)cb, ctx));
}

int store_study_item(phev_store *s, int64_t id, int idx, store_item_cb cb, void *ctx) {
    sqlite3_stmt *st = q(s, Q_ITEM);
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, id);
    sqlite3_bind_int(st, 2, idx);
    return store_each_row(s, st, item_row, (void *)cb, ctx);
}

static void index_row(sqlite3_stmt *st, void *cb, void *ctx) {
    ((store_index_cb)cb)(ctx, sqlite3_column_int(st, 0));
}

int store_study_indices(phev_store *s, int64_t id, store_index_cb cb, void *ctx) {
    sqlite3_stmt *st = q(s, Q_ITEM_INDICES);
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, id);
    return store_list_rc(store_each_row(s, st, index_row, (void *)cb, ctx));
}

void store_study_claim_free(store_study_claim *c) {
    free(c->snapshot);
    free(c->spec);
    free(c->bounds);
    free(c->slurm);
    memset(c, 0, sizeof *c);
}

static int claim_kind(phev_store *s, store_study_kind kind, phev_executor executor,
                      store_study_claim *c) {
    sqlite3_stmt *st = q(s, STUDY_Q(kind, ST_NEXT));
    if (!st) return STORE_ERROR;
    store_bind_status(st, 1, PHEV_STATUS_QUEUED);
    store_bind_text(st, 2, phev_executor_name(executor));
    int r = sqlite3_step(st);
    if (r == SQLITE_ROW) c->id = sqlite3_column_int64(st, 0);
    store_done(st);
    if (r != SQLITE_ROW) return r == SQLITE_DONE ? STORE_NOT_FOUND : STORE_ERROR;
    c->kind = kind;
    if (store_job_start(s, store_study_job(kind), c->id)) return STORE_ERROR;
    if (!(st = q(s, Q_CLAIMED))) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, c->id);
    r = sqlite3_step(st);
    if (r == SQLITE_ROW) {
        c->snapshot = store_col_dup(st, 0);
        c->spec = store_col_dup(st, 1);
        c->bounds = store_col_dup(st, 2);
        c->items_done = sqlite3_column_int(st, 3);
        c->items_total = sqlite3_column_int(st, 4);
        c->cancel_requested = sqlite3_column_int(st, 5);
        c->slurm = store_col_dup(st, 6);
        const char *pub = store_col_text(st, 7);
        snprintf(c->public_id, sizeof c->public_id, "%s", pub ? pub : "");
    }
    store_done(st);
    return r == SQLITE_ROW && c->snapshot && c->spec ? STORE_OK : STORE_ERROR;
}

int store_study_claim_next(phev_store *s, phev_executor executor, store_study_claim *out) {
    memset(out, 0, sizeof *out);
    if (store_begin(s)) return STORE_ERROR;
    int rc = STORE_NOT_FOUND;
    for (int k = 0; k < STORE_N_STUDY_KINDS && rc == STORE_NOT_FOUND; k++)
        rc = claim_kind(s, (store_study_kind)k, executor, out);
    rc = store_end(s, rc);
    if (rc != STORE_OK) store_study_claim_free(out);
    return rc;
}

int store_study_commit(phev_store *s, const store_study_batch *b, int *cancelled) {
    *cancelled = 0;
    if (!phev_job_can(PHEV_STATUS_RUNNING, b->status)) return STORE_ERROR;
    if (store_begin(s)) return STORE_ERROR;
    sqlite3_stmt *st = NULL;
    int rc = store_study_cancel_requested(s, b->id, cancelled);
    for (int i = 0; rc == STORE_OK && i < b->n; i++) {
        if (!(st = q(s, Q_ITEM_INSERT))) {
            rc = STORE_ERROR;
            break;
        }
        sqlite3_bind_int64(st, 1, b->id);
        sqlite3_bind_int(st, 2, b->idx[i]);
        sqlite3_bind_text(st, 3, b->body[i], -1, SQLITE_STATIC);
        rc = store_exec(s, st);
    }
    /* after the items: items_done counts what is stored, whichever workers stored it */
    if (rc == STORE_OK && !(st = q(s, Q_CHECKPOINT))) rc = STORE_ERROR;
    /* a cancel request ends a study that would stay running */
    phev_job_status to =
        b->status == PHEV_STATUS_RUNNING && *cancelled ? PHEV_STATUS_CANCELLED : b->status;
    if (rc == STORE_OK) {
        sqlite3_bind_int64(st, 1, b->id);
        store_bind_text(st, 2, b->bounds);
        sqlite3_bind_double(st, 3, b->compute_s);
        store_bind_status(st, 4, to);
        store_bind_text(st, 5, b->error);
        sqlite3_bind_int(st, 6, phev_status_final(to));
        store_bind_status(st, 7, PHEV_STATUS_RUNNING);
        rc = store_exec(s, st);
        if (rc == STORE_OK && sqlite3_changes(s->db) == 0) rc = STORE_NOT_FOUND;
    }
    return store_end(s, rc);
}

int store_study_set_slurm(phev_store *s, int64_t id, const char *slurm) {
    sqlite3_stmt *st = q(s, Q_SET_SLURM);
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, id);
    store_bind_text(st, 2, slurm);
    store_bind_status(st, 3, PHEV_STATUS_RUNNING);
    int rc = store_exec(s, st);
    return rc == STORE_OK && sqlite3_changes(s->db) == 0 ? STORE_NOT_FOUND : rc;
}

int store_study_cancel_requested(phev_store *s, int64_t id, int *requested) {
    *requested = 0;
    sqlite3_stmt *st = q(s, Q_CANCEL_FLAG);
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, id);
    int r = sqlite3_step(st);
    if (r == SQLITE_ROW) *requested = sqlite3_column_int(st, 0);
    store_done(st);
    return r == SQLITE_ROW ? STORE_OK : r == SQLITE_DONE ? STORE_NOT_FOUND : STORE_ERROR;
}

int store_studies_waiting(phev_store *s, phev_executor executor, int *count) {
    *count = 0;
    sqlite3_stmt *st = q(s, Q_WAITING);
    if (!st) return STORE_ERROR;
    store_bind_text(st, 1, phev_executor_name(executor));
    store_bind_status(st, 2, PHEV_STATUS_QUEUED);
    store_bind_status(st, 3, PHEV_STATUS_RUNNING);
    int r = sqlite3_step(st);
    if (r == SQLITE_ROW) *count = sqlite3_column_int(st, 0);
    store_done(st);
    return r == SQLITE_ROW ? STORE_OK : STORE_ERROR;
}
