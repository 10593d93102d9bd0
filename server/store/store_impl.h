/* What the store's files share (store.h is the interface): the connection, the statements of
 * each concern prepared once per connection, and the helpers that step, bind and end a
 * transaction. Only server/store/ includes this. */
#ifndef PHEV_STORE_IMPL_H
#define PHEV_STORE_IMPL_H

#include <sqlite3.h>

#include "store.h"

#define NOW "strftime('%Y-%m-%dT%H:%M:%fZ', 'now')"

/* Each concern numbers its statements from 0 in its own table. */
typedef enum { SQL_DB, SQL_LIBRARY, SQL_JOBS, SQL_RUNS, SQL_STUDIES, SQL_N_SECTIONS } sql_section;
#define SQL_MAX_PER_SECTION 96

struct phev_store {
    sqlite3 *db;
    sqlite3_stmt *stmt[SQL_N_SECTIONS][SQL_MAX_PER_SECTION];
    char last_error[512];
};

/* Applies the migrations newer than the database's PRAGMA user_version in order, each with its
 * version bump in one transaction (migrations.c); *created: the database was new. */
int store_migrate(phev_store *s, const store_migration *m, int n, int *created, char *errbuf,
                  size_t errlen);
/* PRAGMA user_version, or -1. */
int store_user_version(phev_store *s);

/* Statement `id` of a section whose texts are `text`, prepared on first use, ready for binding;
 * NULL (logged) if it does not prepare. */
sqlite3_stmt *store_stmt(phev_store *s, sql_section section, int id, const char *const *text);

/* Resets a statement and its bindings after use. */
void store_done(sqlite3_stmt *st);
/* Runs a statement that returns no rows: STORE_OK, STORE_CONFLICT (a unique constraint),
 * STORE_NOT_FOUND (a foreign key) or STORE_ERROR (logged; a failed write degrades the store). */
int store_exec(phev_store *s, sqlite3_stmt *st);
/* Steps through rows, handing each to `row`; STORE_NOT_FOUND when there was none. */
typedef void (*store_row_fn)(sqlite3_stmt *st, void *cb, void *ctx);
int store_each_row(phev_store *s, sqlite3_stmt *st, store_row_fn row, void *cb, void *ctx);
/* A list is never "not found": an empty page is a page. */
int store_list_rc(int rc);
/* The first column of the statement's one row as an integer: STORE_OK, STORE_NOT_FOUND (no row)
 * or STORE_ERROR. */
int store_scalar(phev_store *s, sqlite3_stmt *st, int64_t *out);

/* Every single-statement write asks first (the write-ahead log is still ours). */
int store_writable(phev_store *s);
/* BEGIN IMMEDIATE (after store_writable). */
int store_begin(phev_store *s);
/* The end of every write transaction: commits when rc is STORE_OK (a failing commit makes it
 * STORE_ERROR), else rolls back; returns the outcome. */
int store_end(phev_store *s, int rc);
/* Records "the random number generator failed" etc. as this connection's last error. */
void store_set_error(phev_store *s, const char *msg);

void store_bind_text(sqlite3_stmt *st, int i, const char *v);
/* A job status by its lifecycle name. */
void store_bind_status(sqlite3_stmt *st, int i, phev_job_status status);
/* 0 binds NULL: ids start at 1. */
void store_bind_id(sqlite3_stmt *st, int i, int64_t v);
const char *store_col_text(sqlite3_stmt *st, int i);
char *store_col_dup(sqlite3_stmt *st, int i);
/* A double stored as an 8-byte blob (bit-exact): 1 with *out set, 0 if the column is not one. */
int store_col_blob_double(sqlite3_stmt *st, int col, double *out);
/* A job status as the database holds it (its CHECK constraint admits only these). */
phev_job_status store_col_status(sqlite3_stmt *st, int i);
/* A fresh public id of that kind bound as parameter i; -1 if the CSPRNG fails. */
int store_bind_new_id(phev_store *s, sqlite3_stmt *st, int i, phev_id_kind kind,
                      char out[PHEV_ID_MAX]);

/* The lifecycle's statements on one job kind's rows (jobs.c), for the files of runs, banks and
 * studies: whether the team has room for one more queued (STORE_LIMIT when it has max_queued,
 * if > 0), and the row's status by (id, team). */
int store_job_under_limit(phev_store *s, phev_job_kind kind, int64_t team, int max_queued);
int store_job_status(phev_store *s, phev_job_kind kind, int64_t team, int64_t id,
                     phev_job_status *status);
/* A claimed job: queued -> running (STORE_NOT_FOUND if it was not queued). */
int store_job_start(phev_store *s, phev_job_kind kind, int64_t id);

#endif
