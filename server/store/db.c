/* The store's connection (store_impl.h): one per thread, its health (failing writes, the
 * write-ahead log's identity), the helpers every statement goes through, public ids, and the
 * migrations. */
#include <errno.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include "store_impl.h"

#define BUSY_TIMEOUT_MS 10000

enum { Q_BEGIN, Q_COMMIT, Q_ROLLBACK, Q_PROBE, Q_ID_FIRST, Q_N = Q_ID_FIRST + PHEV_ID_N_KINDS };

static const char *const db_sql[Q_N] = {
    [Q_BEGIN] = "BEGIN IMMEDIATE",
    [Q_COMMIT] = "COMMIT",
    [Q_ROLLBACK] = "ROLLBACK",
    [Q_PROBE] = "UPDATE store_probe SET at = " NOW " WHERE id = 1",
    /* in the order of phev_id_kind */
    [Q_ID_FIRST] = "SELECT id FROM teams WHERE public_id = ?1",
    "SELECT id FROM vehicles WHERE public_id = ?1",
    "SELECT id FROM prices WHERE public_id = ?1",
    "SELECT id FROM cycles WHERE public_id = ?1",
    "SELECT id FROM banks WHERE public_id = ?1",
    "SELECT id FROM runs WHERE public_id = ?1",
    "SELECT id FROM studies WHERE public_id = ?1 AND kind = 'sweep'",
    "SELECT id FROM studies WHERE public_id = ?1 AND kind = 'replace'",
};

static char g_path[4096];
static pthread_key_t g_key;
static pthread_once_t g_once = PTHREAD_ONCE_INIT;

/* ------------------------------------------------------------------------------------------ */
/* Health: whether writes fail, and the write-ahead log's identity                           */

static pthread_mutex_t g_health_mu = PTHREAD_MUTEX_INITIALIZER;
static int g_degraded;           /* guarded by g_health_mu */
static char g_degraded_msg[512]; /* guarded by g_health_mu */
static atomic_int g_wal_watched; /* 1 once phev_store_watch_wal ran */
static atomic_int g_wal_lost;    /* 1 once the WAL was found deleted or replaced: sticky */
static dev_t g_wal_dev;
static ino_t g_wal_ino;

/* A failing store logs at most this often: a full disk would otherwise print a line per
 * attempt of every worker. */
#define LOG_EVERY_S 10

static void set_degraded(const char *msg) {
    pthread_mutex_lock(&g_health_mu);
    if (msg) snprintf(g_degraded_msg, sizeof g_degraded_msg, "%s", msg);
    g_degraded = msg != NULL;
    pthread_mutex_unlock(&g_health_mu);
}

int phev_store_degraded(char *msg, size_t n) {
    pthread_mutex_lock(&g_health_mu);
    int d = g_degraded;
    if (msg && n) snprintf(msg, n, "%s", d ? g_degraded_msg : "");
    pthread_mutex_unlock(&g_health_mu);
    return d;
}

const char *store_last_error(const phev_store *s) {
    return s ? s->last_error : "";
}

static void log_db(phev_store *s, const char *what) {
    static atomic_long last_logged;
    const char *msg = sqlite3_errmsg(s->db);
    snprintf(s->last_error, sizeof s->last_error, "%s", msg);
    long now = (long)time(NULL), before = atomic_load(&last_logged);
    if (now - before >= LOG_EVERY_S && atomic_compare_exchange_strong(&last_logged, &before, now))
        fprintf(stderr, "phevlife serve: sqlite: %s: %s\n", what, msg);
}

/* A write that failed for a reason of the storage (not a constraint: that is the request's):
 * the store is degraded until a write succeeds again. */
static void write_failed(phev_store *s) {
    int code = sqlite3_errcode(s->db);
    if (code != SQLITE_CONSTRAINT) set_degraded(s->last_error[0] ? s->last_error : "write failed");
}

static void wal_path(char *out, size_t n) {
    snprintf(out, n, "%s-wal", g_path);
}

void phev_store_watch_wal(void) {
    char path[sizeof g_path + 8];
    wal_path(path, sizeof path);
    struct stat st;
    if (stat(path, &st)) return; /* no WAL yet: nothing to compare with */
    g_wal_dev = st.st_dev;
    g_wal_ino = st.st_ino;
    atomic_store(&g_wal_watched, 1);
}

/* 0 when the WAL is still the file the connections write; else fails the write. Once lost, the
 * committed frames still in the (unlinked) WAL are copied into the database file, which is then
 * complete on disk whatever happens next. */
static int wal_intact(phev_store *s) {
    if (!atomic_load(&g_wal_watched)) return 0;
    char path[sizeof g_path + 8];
    wal_path(path, sizeof path);
    struct stat st;
    int lost = atomic_load(&g_wal_lost) || stat(path, &st) != 0 || st.st_dev != g_wal_dev ||
               st.st_ino != g_wal_ino;
    if (!lost) return 0;
    snprintf(s->last_error, sizeof s->last_error,
             "the write-ahead log %.300s was deleted or replaced while the server ran: writes are "
             "refused (they would be lost at the next crash); restart the server",
             path);
    int expected = 0;
    if (atomic_compare_exchange_strong(&g_wal_lost, &expected, 1)) {
        fprintf(stderr, "phevlife serve: %s\n", s->last_error);
        int logged = 0, frames = 0;
        sqlite3_wal_checkpoint_v2(s->db, "main", SQLITE_CHECKPOINT_FULL, &logged, &frames);
        fprintf(stderr, "phevlife serve: %d of %d committed WAL frames copied to %s\n", frames,
                logged, g_path);
    }
    set_degraded(s->last_error);
    return -1;
}

static void store_free(phev_store *s) {
    if (!s) return;
    for (int k = 0; k < SQL_N_SECTIONS; k++)
        for (int i = 0; i < SQL_MAX_PER_SECTION; i++) sqlite3_finalize(s->stmt[k][i]);
    sqlite3_close(s->db);
    free(s);
}

static void thread_exit(void *p) {
    store_free(p);
}

static void make_key(void) {
    pthread_key_create(&g_key, thread_exit);
}

/* Each connection: a busy timeout (writers queue behind each other instead of failing), foreign
 * keys (days and tags go with their run), synchronous=NORMAL (in WAL mode a process crash never
 * loses a committed transaction; only a power cut may lose the last ones, never consistency),
 * and the WAL file cut back to 64 MiB after a checkpoint (it may grow while readers are busy). */
static phev_store *store_open(const char *path, char *errbuf, size_t errlen) {
    phev_store *s = calloc(1, sizeof *s);
    if (!s) return NULL;
    int flags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX;
    if (sqlite3_open_v2(path, &s->db, flags, NULL) != SQLITE_OK ||
        sqlite3_busy_timeout(s->db, BUSY_TIMEOUT_MS) != SQLITE_OK ||
        sqlite3_exec(s->db,
                     "PRAGMA foreign_keys = ON; PRAGMA synchronous = NORMAL; "
                     "PRAGMA journal_size_limit = 67108864;",
                     NULL, NULL, NULL) != SQLITE_OK) {
        if (errbuf) snprintf(errbuf, errlen, "%s: %s", path, sqlite3_errmsg(s->db));
        store_free(s);
        return NULL;
    }
    return s;
}

phev_store *phev_store_thread(void) {
    pthread_once(&g_once, make_key);
    phev_store *s = pthread_getspecific(g_key);
    if (s) return s;
    char err[512];
    s = store_open(g_path, err, sizeof err);
    if (!s) {
        fprintf(stderr, "phevlife serve: %s\n", err);
        return NULL;
    }
    pthread_setspecific(g_key, s);
    return s;
}

void phev_store_close_thread(void) {
    pthread_once(&g_once, make_key);
    store_free(pthread_getspecific(g_key));
    pthread_setspecific(g_key, NULL);
}

sqlite3_stmt *store_stmt(phev_store *s, sql_section section, int id, const char *const *text) {
    sqlite3_stmt **slot = &s->stmt[section][id];
    if (!*slot && sqlite3_prepare_v3(s->db, text[id], -1, SQLITE_PREPARE_PERSISTENT, slot, NULL) !=
                      SQLITE_OK) {
        log_db(s, text[id]);
        return NULL;
    }
    return *slot;
}

void store_done(sqlite3_stmt *st) {
    sqlite3_reset(st);
    sqlite3_clear_bindings(st);
}

int store_exec(phev_store *s, sqlite3_stmt *st) {
    int rc = sqlite3_step(st);
    if (rc != SQLITE_DONE && rc != SQLITE_ROW) {
        int ext = sqlite3_extended_errcode(s->db);
        if (ext != SQLITE_CONSTRAINT_UNIQUE && ext != SQLITE_CONSTRAINT_FOREIGNKEY) {
            log_db(s, sqlite3_sql(st));
            if (!sqlite3_stmt_readonly(st)) write_failed(s);
        }
        store_done(st);
        return ext == SQLITE_CONSTRAINT_UNIQUE       ? STORE_CONFLICT
               : ext == SQLITE_CONSTRAINT_FOREIGNKEY ? STORE_NOT_FOUND
                                                     : STORE_ERROR;
    }
    store_done(st);
    return STORE_OK;
}

static int simple(phev_store *s, int id) {
    sqlite3_stmt *st = store_stmt(s, SQL_DB, id, db_sql);
    return st ? store_exec(s, st) : STORE_ERROR;
}

int store_writable(phev_store *s) {
    return wal_intact(s) ? STORE_ERROR : STORE_OK;
}

int store_begin(phev_store *s) {
    if (store_writable(s)) return STORE_ERROR;
    int rc = simple(s, Q_BEGIN);
    if (rc == STORE_ERROR) write_failed(s);
    return rc;
}

int store_end(phev_store *s, int rc) {
    if (rc == STORE_OK) {
        rc = simple(s, Q_COMMIT);
        if (rc == STORE_ERROR)
            write_failed(s);
        else if (!atomic_load(&g_wal_lost))
            set_degraded(NULL);
    }
    if (rc != STORE_OK && !sqlite3_get_autocommit(s->db)) simple(s, Q_ROLLBACK);
    return rc;
}

void store_set_error(phev_store *s, const char *msg) {
    snprintf(s->last_error, sizeof s->last_error, "%s", msg);
}

void store_bind_text(sqlite3_stmt *st, int i, const char *v) {
    if (v)
        sqlite3_bind_text(st, i, v, -1, SQLITE_TRANSIENT);
    else
        sqlite3_bind_null(st, i);
}

void store_bind_status(sqlite3_stmt *st, int i, phev_job_status status) {
    sqlite3_bind_text(st, i, phev_status_name(status), -1, SQLITE_STATIC);
}

void store_bind_id(sqlite3_stmt *st, int i, int64_t v) {
    if (v)
        sqlite3_bind_int64(st, i, v);
    else
        sqlite3_bind_null(st, i);
}

const char *store_col_text(sqlite3_stmt *st, int i) {
    return (const char *)sqlite3_column_text(st, i);
}

char *store_col_dup(sqlite3_stmt *st, int i) {
    const char *t = store_col_text(st, i);
    return t ? strdup(t) : NULL;
}

int store_col_blob_double(sqlite3_stmt *st, int col, double *out) {
    if (sqlite3_column_bytes(st, col) != (int)sizeof(double)) return 0;
    memcpy(out, sqlite3_column_blob(st, col), sizeof(double));
    return 1;
}

phev_job_status store_col_status(sqlite3_stmt *st, int i) {
    phev_job_status status = PHEV_STATUS_FAILED;
    phev_status_parse(store_col_text(st, i), &status);
    return status;
}

int store_bind_new_id(phev_store *s, sqlite3_stmt *st, int i, phev_id_kind kind,
                      char out[PHEV_ID_MAX]) {
    if (phev_id_new(out, kind)) {
        store_set_error(s, "the random number generator failed");
        return -1;
    }
    sqlite3_bind_text(st, i, out, -1, SQLITE_TRANSIENT);
    return 0;
}

int store_each_row(phev_store *s, sqlite3_stmt *st, store_row_fn row, void *cb, void *ctx) {
    int rc, n = 0;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        row(st, cb, ctx);
        n++;
    }
    if (rc != SQLITE_DONE) {
        log_db(s, sqlite3_sql(st));
        store_done(st);
        return STORE_ERROR;
    }
    store_done(st);
    return n ? STORE_OK : STORE_NOT_FOUND;
}

int store_list_rc(int rc) {
    return rc == STORE_NOT_FOUND ? STORE_OK : rc;
}

int store_scalar(phev_store *s, sqlite3_stmt *st, int64_t *out) {
    int rc = sqlite3_step(st);
    *out = rc == SQLITE_ROW ? sqlite3_column_int64(st, 0) : 0;
    if (rc != SQLITE_ROW && rc != SQLITE_DONE) log_db(s, sqlite3_sql(st));
    store_done(st);
    return rc == SQLITE_ROW ? STORE_OK : rc == SQLITE_DONE ? STORE_NOT_FOUND : STORE_ERROR;
}

int store_id_lookup(phev_store *s, phev_id_kind kind, const char *public_id, int64_t *id) {
    sqlite3_stmt *st = store_stmt(s, SQL_DB, Q_ID_FIRST + (int)kind, db_sql);
    if (!st) return STORE_ERROR;
    store_bind_text(st, 1, public_id);
    return store_scalar(s, st, id);
}

int store_probe(phev_store *s) {
    int rc = store_begin(s);
    return rc ? rc : store_end(s, simple(s, Q_PROBE));
}

/* ------------------------------------------------------------------------------------------ */
/* Opening the database                                                                       */

int phev_store_init(const char *db_path, const store_migration *m, int n, const char *source,
                    int *created, char *errbuf, size_t errlen) {
    if (strlen(db_path) >= sizeof g_path)
        return snprintf(errbuf, errlen, "database path too long"), -1;
    snprintf(g_path, sizeof g_path, "%s", db_path);
    phev_store *s = store_open(db_path, errbuf, errlen);
    if (!s) return -1;
    /* SQLite opens a file it may not write read-only without saying so; the service needs to
     * write, and finding out at the first run would leave it half working */
    if (sqlite3_db_readonly(s->db, "main") == 1) {
        snprintf(errbuf, errlen,
                 "the database %s is read-only (its permissions, attributes or file system): "
                 "the service needs to write it",
                 db_path);
        store_free(s);
        return -1;
    }
    char *msg = NULL;
    int rc = 0;
    /* WAL lets readers (every API request) run while a worker writes its batch */
    if (sqlite3_exec(s->db, "PRAGMA journal_mode = WAL", NULL, NULL, &msg) != SQLITE_OK) {
        snprintf(errbuf, errlen, "cannot enable WAL: %s", msg ? msg : "?");
        rc = -1;
    }
    sqlite3_free(msg);
    if (!rc) rc = store_migrate(s, m, n, created, errbuf, errlen);
    int v = rc ? 0 : store_user_version(s);
    if (!rc && v < PHEV_STORE_SCHEMA) {
        snprintf(errbuf, errlen,
                 "the database is at schema version %d; this phevlife needs %d (is %s "
                 "complete?)",
                 v, PHEV_STORE_SCHEMA, source);
        rc = -1;
    }
    store_free(s);
    return rc;
}
