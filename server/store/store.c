/* SQLite store (store.h). Every statement is a constant below, prepared once per connection
 * (SQLITE_PREPARE_PERSISTENT) and reset after each use; inputs are only ever bound. */
#include "store.h"

#include <dirent.h>
#include <errno.h>
#include <pthread.h>
#include <sqlite3.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#define NOW "strftime('%Y-%m-%dT%H:%M:%fZ', 'now')"
#define ACTIVE "('queued', 'running')"
#define BUSY_TIMEOUT_MS 10000
#define MAX_MIGRATIONS 999

/* ------------------------------------------------------------------------------------------ */
/* Statements                                                                                 */

/* The statements of one study kind, in the order of STUDY_SQL. */
#define STUDY_Q(kind, op) (Q_STUDY_FIRST + ST_N * (kind) + (op))
enum {
    ST_INSERT,
    ST_GET,
    ST_LIST,
    ST_STATUS,
    ST_CANCEL_QUEUED,
    ST_CANCEL_RUNNING,
    ST_DELETE,
    ST_ITEMS,
    ST_NEXT,
    ST_START,
    ST_CLAIMED,
    ST_ITEM_INSERT,
    ST_CHECKPOINT,
    ST_CANCEL_FLAG,
    ST_RECOVER_CANCELLED,
    ST_RECOVER,
    ST_QUEUED_COUNT,
    ST_GET_SNAPSHOT,
    ST_ITEM,
    ST_ITEM_INDICES,
    ST_N
};

enum {
    Q_BEGIN,
    Q_COMMIT,
    Q_ROLLBACK,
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
    Q_BANK_START,
    Q_BANK_DONE,
    Q_BANK_FAILED,
    Q_BANK_REQUEUE,
    Q_BANK_CANCELLED,
    Q_BANK_QUEUED_COUNT,
    Q_BANK_STATUS,
    Q_BANK_CANCEL_QUEUED,
    Q_BANK_CANCEL_RUNNING,
    Q_BANK_CLAIMED,
    Q_JOB_NEXT,
    Q_RUN_QUEUED_COUNT,
    Q_RUN_INSERT,
    Q_TAG_INSERT,
    Q_TAG_CLEAR,
    Q_RUN_GET,
    Q_RUN_GET_SNAPSHOT,
    Q_RUN_LIST,
    Q_RUN_UPDATE,
    Q_RUN_STATUS,
    Q_RUN_CANCEL_QUEUED,
    Q_RUN_CANCEL_RUNNING,
    Q_RUN_DELETE,
    Q_RUN_OWNER,
    Q_DAYS,
    Q_DAYS_PROFILE,
    Q_RUN_START,
    Q_RUN_CLAIMED,
    Q_DAY_INSERT,
    Q_RUN_CHECKPOINT,
    Q_RECOVER_CANCELLED,
    Q_RECOVER_RUNS,
    Q_RECOVER_BANKS,
    Q_RECOVER_BANKS_CANCELLED,
    Q_PROBE,
    Q_COUNT_RUNS,
    Q_COUNT_BANKS,
    Q_COUNT_DAYS,
    Q_COUNT_TEAMS,
    Q_ID_FIRST,
    Q_STUDY_FIRST = Q_ID_FIRST + PHEV_ID_N_KINDS,
    Q_N = Q_STUDY_FIRST + ST_N * STORE_N_STUDY_KINDS
};

#define OBJ_Q(kind, op) (Q_OBJ_FIRST + 6 * (kind) + (op))
enum { OBJ_INSERT, OBJ_GET, OBJ_GET_BODY, OBJ_LIST, OBJ_IN_USE, OBJ_DELETE };

#define STUDY_COLUMNS                                                                              \
    "id, team_id, name, status, spec, items_total, items_done, bounds, cancel_requested, error, "  \
    "compute_s, created_at, started_at, finished_at, base, public_id"

/* A sweep (sweep_cells) or a replacement study (replace_rows), in the order of the ST_ enum. */
#define STUDY_SQL(table, items, fk)                                                                \
    "INSERT INTO " table " (team_id, name, status, snapshot, spec, items_total, base, public_id) " \
    "VALUES (?1, ?2, 'queued', ?3, ?4, ?5, ?6, ?7)",                                               \
        "SELECT " STUDY_COLUMNS " FROM " table " WHERE id = ?1 AND team_id = ?2",                  \
        "SELECT " STUDY_COLUMNS " FROM " table " WHERE team_id = ?1 AND id < ?3 "                  \
        "ORDER BY id DESC LIMIT ?2",                                                               \
        "SELECT status FROM " table " WHERE id = ?1 AND team_id = ?2",                             \
        "UPDATE " table " SET status = 'cancelled', finished_at = " NOW                            \
        " WHERE id = ?1 AND status = 'queued'",                                                    \
        "UPDATE " table " SET cancel_requested = 1 WHERE id = ?1 AND status = 'running'",          \
        "DELETE FROM " table " WHERE id = ?1 AND team_id = ?2",                                    \
        "SELECT idx, body FROM " items " WHERE " fk " = ?1 ORDER BY idx",                          \
        "SELECT id FROM " table " WHERE status = 'queued' ORDER BY id LIMIT 1",                    \
        "UPDATE " table " SET status = 'running', started_at = COALESCE(started_at, " NOW          \
        ") WHERE id = ?1 AND status = 'queued'",                                                   \
        "SELECT snapshot, spec, bounds, items_done, items_total, cancel_requested FROM " table     \
        " WHERE id = ?1",                                                                          \
        "INSERT INTO " items " (" fk ", idx, body) VALUES (?1, ?2, ?3)",                           \
        "UPDATE " table " SET items_done = (SELECT COUNT(*) FROM " items " WHERE " fk " = ?1), "   \
        "bounds = COALESCE(?2, bounds), compute_s = compute_s + ?3, error = ?5, "                  \
        "finished_at = CASE WHEN COALESCE(?4, CASE WHEN cancel_requested = 1 THEN 'cancelled' "    \
        "END) IN ('done', 'failed', 'cancelled') THEN " NOW " ELSE finished_at END, "              \
        "status = CASE WHEN ?4 IS NULL AND cancel_requested = 1 THEN 'cancelled' "                 \
        "ELSE COALESCE(?4, status) END WHERE id = ?1 AND status = 'running'",                      \
        "SELECT cancel_requested FROM " table " WHERE id = ?1",                                    \
        "UPDATE " table " SET status = 'cancelled', finished_at = " NOW                            \
        " WHERE status = 'running' AND cancel_requested = 1",                                      \
        "UPDATE " table " SET status = 'queued' WHERE status = 'running'",                         \
        "SELECT COUNT(*) FROM " table " WHERE team_id = ?1 AND status = 'queued'",                 \
        "SELECT " STUDY_COLUMNS ", snapshot FROM " table " WHERE id = ?1 AND team_id = ?2",        \
        "SELECT idx, body FROM " items " WHERE " fk " = ?1 AND idx = ?2",                          \
        "SELECT idx, NULL FROM " items " WHERE " fk " = ?1"

/* The run column columns read by run_row(); the same in get, get-with-snapshot and list. */
#define RUN_COLUMNS                                                                                \
    "r.id, r.team_id, t.name, r.name, r.status, r.shared, r.strategy, r.tags, r.inputs, "          \
    "r.max_days, r.days_done, r.summary, r.eol_reason, r.error, r.cancel_requested, "              \
    "r.compute_s, r.created_at, r.started_at, r.finished_at, r.carry_soc, r.carry_delta_b, "       \
    "r.carry_delta_fc, r.public_id, t.public_id, r.share_snapshot"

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
        "SELECT 1 FROM runs WHERE " ref " = ?1 AND status IN " ACTIVE " LIMIT 1",                  \
        "DELETE FROM " table " WHERE id = ?1 AND team_id = ?2"

static const char *const sql_text[Q_N] = {
    [Q_BEGIN] = "BEGIN IMMEDIATE",
    [Q_COMMIT] = "COMMIT",
    [Q_ROLLBACK] = "ROLLBACK",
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
                      "VALUES (?1, ?2, 'queued', ?3, ?4)",
    [Q_BANK_GET] = "SELECT " BANK_COLUMNS ", NULL FROM banks WHERE id = ?1 AND team_id = ?2",
    [Q_BANK_GET_BODY] = "SELECT " BANK_COLUMNS ", body FROM banks WHERE id = ?1 AND team_id = ?2",
    [Q_BANK_LIST] = "SELECT " BANK_COLUMNS ", NULL FROM banks WHERE team_id = ?1 AND id < ?2 "
                    "ORDER BY id DESC LIMIT ?3",
    [Q_BANK_IN_USE] = "SELECT 1 FROM runs WHERE bank_id = ?1 AND status IN " ACTIVE " LIMIT 1",
    [Q_BANK_DELETE] = "DELETE FROM banks WHERE id = ?1 AND team_id = ?2",
    [Q_BANK_START] = "UPDATE banks SET status = 'running' WHERE id = ?1 AND status = 'queued'",
    [Q_BANK_DONE] = "UPDATE banks SET status = 'done', body = ?2, error = NULL, finished_at = " NOW
                    " WHERE id = ?1 AND status = 'running'",
    [Q_BANK_FAILED] = "UPDATE banks SET status = 'failed', error = ?2, finished_at = " NOW
                      " WHERE id = ?1 AND status = 'running'",
    [Q_BANK_REQUEUE] = "UPDATE banks SET status = 'queued' WHERE id = ?1 AND status = 'running'",
    [Q_BANK_CANCELLED] = "UPDATE banks SET status = 'cancelled', finished_at = " NOW
                         " WHERE id = ?1 AND status = 'running'",
    [Q_BANK_QUEUED_COUNT] = "SELECT COUNT(*) FROM banks WHERE team_id = ?1 AND status = 'queued'",
    [Q_BANK_STATUS] = "SELECT status FROM banks WHERE id = ?1 AND team_id = ?2",
    [Q_BANK_CANCEL_QUEUED] = "UPDATE banks SET status = 'cancelled', finished_at = " NOW
                             " WHERE id = ?1 AND status = 'queued'",
    [Q_BANK_CANCEL_RUNNING] = "UPDATE banks SET cancel_requested = 1 "
                              "WHERE id = ?1 AND status = 'running'",
    [Q_BANK_CLAIMED] = "SELECT params, cancel_requested FROM banks WHERE id = ?1",
    /* fairness across teams and kinds: the team with the fewest running runs and banks first,
     * then the oldest job (a run or a bank) */
    [Q_JOB_NEXT] = "WITH busy AS (SELECT team_id, COUNT(*) AS n FROM ("
                   "SELECT team_id FROM runs WHERE status = 'running' UNION ALL "
                   "SELECT team_id FROM banks WHERE status = 'running') GROUP BY team_id), "
                   "jobs AS (SELECT 0 AS kind, id, team_id, created_at FROM runs "
                   "WHERE status = 'queued' UNION ALL "
                   "SELECT 1, id, team_id, created_at FROM banks WHERE status = 'queued') "
                   "SELECT j.kind, j.id FROM jobs j LEFT JOIN busy b ON b.team_id = j.team_id "
                   "ORDER BY COALESCE(b.n, 0), j.created_at, j.kind, j.id LIMIT 1",
    [Q_RUN_QUEUED_COUNT] = "SELECT COUNT(*) FROM runs WHERE team_id = ?1 AND status = 'queued'",
    [Q_RUN_INSERT] = "INSERT INTO runs (team_id, name, status, shared, strategy, tags, inputs, "
                     "snapshot, vehicle_id, prices_id, cycle_id, bank_id, max_days, public_id, "
                     "share_snapshot) VALUES (?1, ?2, 'queued', ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, "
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
    [Q_RUN_STATUS] = "SELECT status FROM runs WHERE id = ?1 AND team_id = ?2",
    [Q_RUN_CANCEL_QUEUED] = "UPDATE runs SET status = 'cancelled', finished_at = " NOW
                            " WHERE id = ?1 AND status = 'queued'",
    [Q_RUN_CANCEL_RUNNING] = "UPDATE runs SET cancel_requested = 1 "
                             "WHERE id = ?1 AND status = 'running'",
    [Q_RUN_DELETE] = "DELETE FROM runs WHERE id = ?1 AND team_id = ?2",
    [Q_RUN_OWNER] = "SELECT team_id FROM runs WHERE id = ?1 AND (team_id = ?2 OR shared = 1)",
    [Q_DAYS] = "SELECT day, body, NULL FROM days WHERE run_id = ?1 AND day BETWEEN ?2 AND ?3 "
               "ORDER BY day",
    [Q_DAYS_PROFILE] = "SELECT day, body, profile FROM days WHERE run_id = ?1 "
                       "AND day BETWEEN ?2 AND ?3 ORDER BY day",
    [Q_RUN_START] = "UPDATE runs SET status = 'running', started_at = COALESCE(started_at, " NOW
                    ") WHERE id = ?1 AND status = 'queued'",
    [Q_RUN_CLAIMED] = "SELECT snapshot, days_done, carry_replacements, carry_soc, carry_delta_b, "
                      "carry_delta_fc, summary_state, cancel_requested FROM runs WHERE id = ?1",
    [Q_DAY_INSERT] = "INSERT INTO days (run_id, day, body, profile) VALUES (?1, ?2, ?3, ?4)",
    [Q_RUN_CHECKPOINT] =
        "UPDATE runs SET days_done = ?2, carry_replacements = ?3, carry_soc = ?4, "
        "carry_delta_b = ?5, carry_delta_fc = ?6, summary_state = COALESCE(?7, summary_state), "
        "summary = COALESCE(?8, summary), "
        "compute_s = compute_s + ?9, status = COALESCE(?10, status), eol_reason = ?11, "
        "error = ?12, finished_at = CASE WHEN ?10 IN ('done', 'failed', 'cancelled') THEN " NOW
        " ELSE finished_at END WHERE id = ?1 AND status = 'running'",
    [Q_RECOVER_CANCELLED] = "UPDATE runs SET status = 'cancelled', finished_at = " NOW
                            " WHERE status = 'running' AND cancel_requested = 1",
    [Q_RECOVER_RUNS] = "UPDATE runs SET status = 'queued' WHERE status = 'running'",
    [Q_RECOVER_BANKS] = "UPDATE banks SET status = 'queued' WHERE status = 'running'",
    [Q_RECOVER_BANKS_CANCELLED] = "UPDATE banks SET status = 'cancelled', finished_at = " NOW
                                  " WHERE status = 'running' AND cancel_requested = 1",
    [Q_PROBE] = "UPDATE store_probe SET at = " NOW " WHERE id = 1",
    [Q_COUNT_RUNS] = "SELECT status, COUNT(*) FROM runs GROUP BY status",
    [Q_COUNT_BANKS] = "SELECT status, COUNT(*) FROM banks GROUP BY status",
    [Q_COUNT_DAYS] = "SELECT COALESCE(SUM(days_done), 0) FROM runs",
    [Q_COUNT_TEAMS] = "SELECT COUNT(*) FROM teams",
    [Q_ID_FIRST] = "SELECT id FROM teams WHERE public_id = ?1",
    "SELECT id FROM vehicles WHERE public_id = ?1",
    "SELECT id FROM prices WHERE public_id = ?1",
    "SELECT id FROM cycles WHERE public_id = ?1",
    "SELECT id FROM banks WHERE public_id = ?1",
    "SELECT id FROM runs WHERE public_id = ?1",
    "SELECT id FROM sweeps WHERE public_id = ?1",
    "SELECT id FROM replace_studies WHERE public_id = ?1",
    [Q_STUDY_FIRST] = STUDY_SQL("sweeps", "sweep_cells", "sweep_id"),
    STUDY_SQL("replace_studies", "replace_rows", "study_id"),
};

struct phev_store {
    sqlite3 *db;
    sqlite3_stmt *stmt[Q_N];
    char last_error[512];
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
    for (int i = 0; i < Q_N; i++) sqlite3_finalize(s->stmt[i]);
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

/* The statement, prepared on first use, ready for binding. */
static sqlite3_stmt *q(phev_store *s, int id) {
    if (!s->stmt[id] && sqlite3_prepare_v3(s->db, sql_text[id], -1, SQLITE_PREPARE_PERSISTENT,
                                           &s->stmt[id], NULL) != SQLITE_OK) {
        log_db(s, sql_text[id]);
        return NULL;
    }
    return s->stmt[id];
}

static void done(sqlite3_stmt *st) {
    sqlite3_reset(st);
    sqlite3_clear_bindings(st);
}

/* Runs a statement that returns no rows; SQLITE_DONE is success. */
static int exec_stmt(phev_store *s, sqlite3_stmt *st) {
    int rc = sqlite3_step(st);
    if (rc != SQLITE_DONE && rc != SQLITE_ROW) {
        int ext = sqlite3_extended_errcode(s->db);
        if (ext != SQLITE_CONSTRAINT_UNIQUE && ext != SQLITE_CONSTRAINT_FOREIGNKEY) {
            log_db(s, sqlite3_sql(st));
            if (!sqlite3_stmt_readonly(st)) write_failed(s);
        }
        done(st);
        return ext == SQLITE_CONSTRAINT_UNIQUE       ? STORE_CONFLICT
               : ext == SQLITE_CONSTRAINT_FOREIGNKEY ? STORE_NOT_FOUND
                                                     : STORE_ERROR;
    }
    done(st);
    return STORE_OK;
}

static int simple(phev_store *s, int id) {
    sqlite3_stmt *st = q(s, id);
    return st ? exec_stmt(s, st) : STORE_ERROR;
}

/* Every write transaction starts here (and every single-statement write calls writable()). */
static int writable(phev_store *s) {
    return wal_intact(s) ? STORE_ERROR : STORE_OK;
}

static int begin(phev_store *s) {
    if (writable(s)) return STORE_ERROR;
    int rc = simple(s, Q_BEGIN);
    if (rc == STORE_ERROR) write_failed(s);
    return rc;
}
static int commit(phev_store *s) {
    int rc = simple(s, Q_COMMIT);
    if (rc == STORE_ERROR)
        write_failed(s);
    else if (!atomic_load(&g_wal_lost))
        set_degraded(NULL);
    return rc;
}
static void rollback(phev_store *s) {
    if (!sqlite3_get_autocommit(s->db)) simple(s, Q_ROLLBACK);
}

static void bind_text(sqlite3_stmt *st, int i, const char *v) {
    if (v)
        sqlite3_bind_text(st, i, v, -1, SQLITE_TRANSIENT);
    else
        sqlite3_bind_null(st, i);
}

/* 0 binds NULL: ids start at 1. */
static void bind_id(sqlite3_stmt *st, int i, int64_t v) {
    if (v)
        sqlite3_bind_int64(st, i, v);
    else
        sqlite3_bind_null(st, i);
}

static const char *col_text(sqlite3_stmt *st, int i) {
    return (const char *)sqlite3_column_text(st, i);
}

/* Steps through rows, handing each to `row`; STORE_NOT_FOUND when there was none. */
typedef void (*row_fn)(sqlite3_stmt *st, void *cb, void *ctx);

static int each_row(phev_store *s, sqlite3_stmt *st, row_fn row, void *cb, void *ctx) {
    int rc, n = 0;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        row(st, cb, ctx);
        n++;
    }
    if (rc != SQLITE_DONE) {
        log_db(s, sqlite3_sql(st));
        done(st);
        return STORE_ERROR;
    }
    done(st);
    return n ? STORE_OK : STORE_NOT_FOUND;
}

/* A list is never "not found": an empty page is a page. */
static int list_rc(int rc) {
    return rc == STORE_NOT_FOUND ? STORE_OK : rc;
}

/* ------------------------------------------------------------------------------------------ */
/* Migrations                                                                                 */

typedef struct {
    int number;
    char name[256];
} migration;

static int migration_number(const char *name) {
    size_t n = strlen(name);
    if (n < 9 || strcmp(name + n - 4, ".sql") || name[3] != '_') return -1;
    for (int i = 0; i < 3; i++)
        if (name[i] < '0' || name[i] > '9') return -1;
    return (name[0] - '0') * 100 + (name[1] - '0') * 10 + (name[2] - '0');
}

static int cmp_migration(const void *a, const void *b) {
    return ((const migration *)a)->number - ((const migration *)b)->number;
}

/* The NNN_name.sql files of `dir`, sorted; refuses gaps and duplicates so that two databases at
 * the same user_version always have the same schema. */
static int list_migrations(const char *dir, migration *m, int *n, char *errbuf, size_t errlen) {
    DIR *d = opendir(dir);
    if (!d) return snprintf(errbuf, errlen, "cannot open migrations directory '%s'", dir), -1;
    *n = 0;
    for (struct dirent *e; (e = readdir(d));) {
        int num = migration_number(e->d_name);
        if (num < 1 || *n == MAX_MIGRATIONS || strlen(e->d_name) >= sizeof m->name) continue;
        m[*n].number = num;
        snprintf(m[*n].name, sizeof m[*n].name, "%s", e->d_name);
        (*n)++;
    }
    closedir(d);
    qsort(m, (size_t)*n, sizeof *m, cmp_migration);
    for (int i = 0; i < *n; i++)
        if (m[i].number != i + 1)
            return snprintf(errbuf, errlen,
                            "migrations must be numbered 001, 002, ... without "
                            "gaps or duplicates: found %s",
                            m[i].name),
                   -1;
    return 0;
}

static char *read_text(const char *path) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    char *buf = NULL;
    long n;
    if (fseek(f, 0, SEEK_END) == 0 && (n = ftell(f)) >= 0 && fseek(f, 0, SEEK_SET) == 0 &&
        (buf = malloc((size_t)n + 1))) {
        if (fread(buf, 1, (size_t)n, f) == (size_t)n)
            buf[n] = '\0';
        else {
            free(buf);
            buf = NULL;
        }
    }
    fclose(f);
    return buf;
}

static int user_version(phev_store *s) {
    sqlite3_stmt *st;
    int v = -1;
    if (sqlite3_prepare_v2(s->db, "PRAGMA user_version", -1, &st, NULL) == SQLITE_OK &&
        sqlite3_step(st) == SQLITE_ROW)
        v = sqlite3_column_int(st, 0);
    sqlite3_finalize(st);
    return v;
}

/* One migration and the version bump in one transaction: a failure leaves the previous schema.
 * Migration files are part of the program, not input, so they run as scripts. */
static int apply_migration(phev_store *s, const char *dir, const migration *m, char *errbuf,
                           size_t errlen) {
    char path[4400];
    snprintf(path, sizeof path, "%s/%s", dir, m->name);
    char *sql = read_text(path);
    if (!sql) return snprintf(errbuf, errlen, "cannot read %s", path), -1;
    char bump[64];
    snprintf(bump, sizeof bump, "PRAGMA user_version = %d", m->number);
    char *msg = NULL;
    int rc = sqlite3_exec(s->db, "BEGIN IMMEDIATE", NULL, NULL, &msg);
    if (rc == SQLITE_OK) rc = sqlite3_exec(s->db, sql, NULL, NULL, &msg);
    if (rc == SQLITE_OK) rc = sqlite3_exec(s->db, bump, NULL, NULL, &msg);
    if (rc == SQLITE_OK) rc = sqlite3_exec(s->db, "COMMIT", NULL, NULL, &msg);
    if (rc != SQLITE_OK) {
        snprintf(errbuf, errlen, "migration %s failed: %s", m->name, msg ? msg : "?");
        sqlite3_exec(s->db, "ROLLBACK", NULL, NULL, NULL);
    }
    sqlite3_free(msg);
    free(sql);
    return rc == SQLITE_OK ? 0 : -1;
}

static int migrate(phev_store *s, const char *dir, int *created, char *errbuf, size_t errlen) {
    static migration m[MAX_MIGRATIONS];
    int n;
    if (list_migrations(dir, m, &n, errbuf, errlen)) return -1;
    int v = user_version(s);
    if (v < 0) return snprintf(errbuf, errlen, "cannot read user_version"), -1;
    if (v > n)
        return snprintf(errbuf, errlen,
                        "the database is at schema version %d but only %d migrations are known: "
                        "it was written by a newer phevlife",
                        v, n),
               -1;
    *created = v == 0;
    for (int i = v; i < n; i++)
        if (apply_migration(s, dir, &m[i], errbuf, errlen)) return -1;
    return 0;
}

int phev_store_init(const char *db_path, const char *migrations_dir, int *created, char *errbuf,
                    size_t errlen) {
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
    if (!rc) rc = migrate(s, migrations_dir, created, errbuf, errlen);
    int v = rc ? 0 : user_version(s);
    if (!rc && v < PHEV_STORE_SCHEMA) {
        snprintf(errbuf, errlen,
                 "the database is at schema version %d; this phevlife needs %d (is %s "
                 "complete?)",
                 v, PHEV_STORE_SCHEMA, migrations_dir);
        rc = -1;
    }
    store_free(s);
    return rc;
}

/* ------------------------------------------------------------------------------------------ */
/* Teams                                                                                      */

static void team_row(sqlite3_stmt *st, void *cb, void *ctx) {
    store_team_row r = {
        sqlite3_column_int64(st, 0), col_text(st, 1), col_text(st, 2), col_text(st, 4),
        sqlite3_column_blob(st, 3),  col_text(st, 5)};
    if (sqlite3_column_bytes(st, 3) != 32) r.token_hash = NULL;
    ((store_team_cb)cb)(ctx, &r);
}

/* A fresh public id bound as parameter `i`; -1 if the CSPRNG fails. */
static int bind_new_id(phev_store *s, sqlite3_stmt *st, int i, phev_id_kind kind,
                       char out[PHEV_ID_MAX]) {
    if (phev_id_new(out, kind)) {
        snprintf(s->last_error, sizeof s->last_error, "the random number generator failed");
        return -1;
    }
    sqlite3_bind_text(st, i, out, -1, SQLITE_TRANSIENT);
    return 0;
}

int store_id_lookup(phev_store *s, phev_id_kind kind, const char *public_id, int64_t *id) {
    sqlite3_stmt *st = q(s, Q_ID_FIRST + (int)kind);
    if (!st) return STORE_ERROR;
    bind_text(st, 1, public_id);
    int rc = sqlite3_step(st);
    if (rc == SQLITE_ROW) *id = sqlite3_column_int64(st, 0);
    if (rc != SQLITE_ROW && rc != SQLITE_DONE) log_db(s, sqlite3_sql(st));
    done(st);
    return rc == SQLITE_ROW ? STORE_OK : rc == SQLITE_DONE ? STORE_NOT_FOUND : STORE_ERROR;
}

int store_probe(phev_store *s) {
    if (begin(s)) return STORE_ERROR;
    int rc = simple(s, Q_PROBE);
    if (rc == STORE_OK && commit(s)) rc = STORE_ERROR;
    if (rc != STORE_OK) rollback(s);
    return rc;
}

int store_team_create(phev_store *s, const char *name, const char *token_prefix,
                      const unsigned char hash[32], int64_t *id, char public_id[PHEV_ID_MAX]) {
    sqlite3_stmt *st = q(s, Q_TEAM_INSERT);
    if (!st || writable(s)) return STORE_ERROR;
    bind_text(st, 1, name);
    bind_text(st, 2, token_prefix);
    sqlite3_bind_blob(st, 3, hash, 32, SQLITE_TRANSIENT);
    if (bind_new_id(s, st, 4, PHEV_ID_TEAM, public_id)) return done(st), STORE_ERROR;
    int rc = exec_stmt(s, st);
    if (rc == STORE_OK) *id = sqlite3_last_insert_rowid(s->db);
    return rc;
}

int store_team_by_prefix(phev_store *s, const char *prefix, store_team_cb cb, void *ctx) {
    sqlite3_stmt *st = q(s, Q_TEAM_BY_PREFIX);
    if (!st) return STORE_ERROR;
    bind_text(st, 1, prefix);
    return each_row(s, st, team_row, (void *)cb, ctx);
}

int store_team_get(phev_store *s, int64_t id, store_team_cb cb, void *ctx) {
    sqlite3_stmt *st = q(s, Q_TEAM_GET);
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, id);
    return each_row(s, st, team_row, (void *)cb, ctx);
}

int store_team_list(phev_store *s, int64_t before_id, int limit, store_team_cb cb, void *ctx) {
    sqlite3_stmt *st = q(s, Q_TEAM_LIST);
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, before_id);
    sqlite3_bind_int(st, 2, limit);
    return list_rc(each_row(s, st, team_row, (void *)cb, ctx));
}

/* ------------------------------------------------------------------------------------------ */
/* Vehicles, prices, cycles                                                                   */

static void object_row(sqlite3_stmt *st, void *cb, void *ctx) {
    store_object_row r = {sqlite3_column_int64(st, 0),
                          sqlite3_column_int64(st, 1),
                          col_text(st, 2),
                          col_text(st, 3),
                          col_text(st, 4),
                          col_text(st, 5),
                          col_text(st, 6)};
    ((store_object_cb)cb)(ctx, &r);
}

static const phev_id_kind object_id_kind[STORE_N_KINDS] = {PHEV_ID_VEHICLE, PHEV_ID_PRICES,
                                                           PHEV_ID_CYCLE};

int store_object_create(phev_store *s, store_kind kind, int64_t team, const char *name,
                        const char *body, const char *info, int64_t *id,
                        char public_id[PHEV_ID_MAX]) {
    sqlite3_stmt *st = q(s, OBJ_Q(kind, OBJ_INSERT));
    if (!st || writable(s)) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, team);
    bind_text(st, 2, name);
    bind_text(st, 3, body);
    bind_text(st, 4, info);
    if (bind_new_id(s, st, 5, object_id_kind[kind], public_id)) return done(st), STORE_ERROR;
    int rc = exec_stmt(s, st);
    if (rc == STORE_OK) *id = sqlite3_last_insert_rowid(s->db);
    return rc;
}

int store_object_get(phev_store *s, store_kind kind, int64_t team, int64_t id, int with_body,
                     store_object_cb cb, void *ctx) {
    sqlite3_stmt *st = q(s, OBJ_Q(kind, with_body ? OBJ_GET_BODY : OBJ_GET));
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, id);
    sqlite3_bind_int64(st, 2, team);
    return each_row(s, st, object_row, (void *)cb, ctx);
}

int store_object_list(phev_store *s, store_kind kind, int64_t team, int64_t before_id, int limit,
                      store_object_cb cb, void *ctx) {
    sqlite3_stmt *st = q(s, OBJ_Q(kind, OBJ_LIST));
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, team);
    sqlite3_bind_int64(st, 2, before_id);
    sqlite3_bind_int(st, 3, limit);
    return list_rc(each_row(s, st, object_row, (void *)cb, ctx));
}

/* 1 when the statement (bound to `id`) returns a row. */
static int exists(phev_store *s, int qid, int64_t id) {
    sqlite3_stmt *st = q(s, qid);
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, id);
    int rc = sqlite3_step(st);
    done(st);
    return rc == SQLITE_ROW ? 1 : rc == SQLITE_DONE ? 0 : STORE_ERROR;
}

/* 1 when the statement (bound to id, team) returns a row. */
static int owned(phev_store *s, int qid, int64_t team, int64_t id) {
    sqlite3_stmt *st = q(s, qid);
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, id);
    sqlite3_bind_int64(st, 2, team);
    int rc = sqlite3_step(st);
    done(st);
    return rc == SQLITE_ROW ? 1 : rc == SQLITE_DONE ? 0 : STORE_ERROR;
}

/* Deletes id of the team unless an active run was made from it, atomically. Ownership is
 * checked first so that another team's resource answers 404, never 409. */
static int delete_unless_used(phev_store *s, int owned_q, int in_use_q, int delete_q, int64_t team,
                              int64_t id) {
    if (begin(s)) return STORE_ERROR;
    int mine = owned(s, owned_q, team, id), used = mine == 1 ? exists(s, in_use_q, id) : 0, rc;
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
            rc = exec_stmt(s, st);
        }
    }
    if (rc == STORE_OK && commit(s)) rc = STORE_ERROR;
    if (rc != STORE_OK) rollback(s);
    return rc;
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
                        .name = col_text(st, 2),
                        .status = col_text(st, 3),
                        .params = col_text(st, 4),
                        .error = col_text(st, 5),
                        .created_at = col_text(st, 6),
                        .finished_at = col_text(st, 7),
                        .public_id = col_text(st, 8),
                        .cancel_requested = sqlite3_column_int(st, 9),
                        .body = col_text(st, 10)};
    ((store_bank_cb)cb)(ctx, &r);
}

/* The number of rows the statement (bound to the team) counts. */
static int count_of(phev_store *s, int qid, int64_t team, long *n) {
    sqlite3_stmt *st = q(s, qid);
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, team);
    int rc = sqlite3_step(st);
    *n = rc == SQLITE_ROW ? (long)sqlite3_column_int64(st, 0) : 0;
    if (rc != SQLITE_ROW) log_db(s, sqlite3_sql(st));
    done(st);
    return rc == SQLITE_ROW ? STORE_OK : STORE_ERROR;
}

/* STORE_LIMIT when the team has max_queued (> 0) rows queued by the counting statement. */
static int under_limit(phev_store *s, int count_q, int64_t team, int max_queued) {
    long n = 0;
    int rc = count_of(s, count_q, team, &n);
    return rc == STORE_OK && max_queued > 0 && n >= max_queued ? STORE_LIMIT : rc;
}

int store_bank_create(phev_store *s, int64_t team, const char *name, const char *params,
                      int max_queued, int64_t *id, char public_id[PHEV_ID_MAX]) {
    if (begin(s)) return STORE_ERROR;
    int rc = under_limit(s, Q_BANK_QUEUED_COUNT, team, max_queued);
    sqlite3_stmt *st = rc == STORE_OK ? q(s, Q_BANK_INSERT) : NULL;
    if (rc == STORE_OK && !st) rc = STORE_ERROR;
    if (rc == STORE_OK) {
        sqlite3_bind_int64(st, 1, team);
        bind_text(st, 2, name);
        bind_text(st, 3, params);
        rc = bind_new_id(s, st, 4, PHEV_ID_BANK, public_id) ? (done(st), STORE_ERROR)
                                                            : exec_stmt(s, st);
    }
    if (rc == STORE_OK) *id = sqlite3_last_insert_rowid(s->db);
    if (rc == STORE_OK && commit(s)) rc = STORE_ERROR;
    if (rc != STORE_OK) rollback(s);
    return rc;
}

int store_bank_get(phev_store *s, int64_t team, int64_t id, int with_body, store_bank_cb cb,
                   void *ctx) {
    sqlite3_stmt *st = q(s, with_body ? Q_BANK_GET_BODY : Q_BANK_GET);
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, id);
    sqlite3_bind_int64(st, 2, team);
    return each_row(s, st, bank_row, (void *)cb, ctx);
}

int store_bank_list(phev_store *s, int64_t team, int64_t before_id, int limit, store_bank_cb cb,
                    void *ctx) {
    sqlite3_stmt *st = q(s, Q_BANK_LIST);
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, team);
    sqlite3_bind_int64(st, 2, before_id);
    sqlite3_bind_int(st, 3, limit);
    return list_rc(each_row(s, st, bank_row, (void *)cb, ctx));
}

int store_bank_delete(phev_store *s, int64_t team, int64_t id) {
    return delete_unless_used(s, Q_BANK_GET, Q_BANK_IN_USE, Q_BANK_DELETE, team, id);
}

static int cancel_with(phev_store *s, int status_q, int queued_q, int running_q, int64_t team,
                       int64_t id, const char **status);

int store_bank_cancel(phev_store *s, int64_t team, int64_t id, const char **status) {
    return cancel_with(s, Q_BANK_STATUS, Q_BANK_CANCEL_QUEUED, Q_BANK_CANCEL_RUNNING, team, id,
                       status);
}

int store_bank_finish(phev_store *s, int64_t id, const char *status, const char *body,
                      const char *error) {
    int qid = !strcmp(status, "done")        ? Q_BANK_DONE
              : !strcmp(status, "failed")    ? Q_BANK_FAILED
              : !strcmp(status, "cancelled") ? Q_BANK_CANCELLED
                                             : Q_BANK_REQUEUE;
    if (begin(s)) return STORE_ERROR;
    sqlite3_stmt *st = q(s, qid);
    int rc = st ? STORE_OK : STORE_ERROR;
    if (rc == STORE_OK) {
        sqlite3_bind_int64(st, 1, id);
        if (qid == Q_BANK_DONE || qid == Q_BANK_FAILED)
            bind_text(st, 2, qid == Q_BANK_DONE ? body : error);
        rc = exec_stmt(s, st);
        if (rc == STORE_OK && sqlite3_changes(s->db) == 0) rc = STORE_NOT_FOUND;
    }
    if (rc == STORE_OK && commit(s)) rc = STORE_ERROR;
    if (rc != STORE_OK) rollback(s);
    return rc;
}

/* ------------------------------------------------------------------------------------------ */
/* Runs                                                                                       */

static int insert_tags(phev_store *s, int64_t run, const char *const *tags, int n) {
    for (int i = 0; i < n; i++) {
        sqlite3_stmt *st = q(s, Q_TAG_INSERT);
        if (!st) return STORE_ERROR;
        sqlite3_bind_int64(st, 1, run);
        bind_text(st, 2, tags[i]);
        if (exec_stmt(s, st)) return STORE_ERROR;
    }
    return STORE_OK;
}

/* The limit check and the insert share the transaction, so concurrent posts cannot overshoot. */
int store_run_create(phev_store *s, const store_run_new *r, int64_t *id,
                     char public_id[PHEV_ID_MAX]) {
    if (begin(s)) return STORE_ERROR;
    int rc = under_limit(s, Q_RUN_QUEUED_COUNT, r->team_id, r->max_queued);
    sqlite3_stmt *st = rc == STORE_OK ? q(s, Q_RUN_INSERT) : NULL;
    if (rc == STORE_OK && !st) rc = STORE_ERROR;
    if (rc == STORE_OK) {
        sqlite3_bind_int64(st, 1, r->team_id);
        bind_text(st, 2, r->name);
        sqlite3_bind_int(st, 3, r->shared);
        bind_text(st, 4, r->strategy);
        bind_text(st, 5, r->tags_json);
        bind_text(st, 6, r->inputs);
        bind_text(st, 7, r->snapshot);
        bind_id(st, 8, r->vehicle_id);
        bind_id(st, 9, r->prices_id);
        bind_id(st, 10, r->cycle_id);
        bind_id(st, 11, r->bank_id);
        sqlite3_bind_int(st, 12, r->max_days);
        sqlite3_bind_int(st, 14, r->share_snapshot);
        rc = bind_new_id(s, st, 13, PHEV_ID_RUN, public_id) ? (done(st), STORE_ERROR)
                                                            : exec_stmt(s, st);
    }
    if (rc == STORE_OK) {
        *id = sqlite3_last_insert_rowid(s->db);
        rc = insert_tags(s, *id, r->tags, r->n_tags);
    }
    if (rc == STORE_OK && commit(s)) rc = STORE_ERROR;
    if (rc != STORE_OK) rollback(s);
    return rc;
}

static int blob_double(sqlite3_stmt *st, int col, double *out) {
    if (sqlite3_column_bytes(st, col) != (int)sizeof(double)) return 0;
    memcpy(out, sqlite3_column_blob(st, col), sizeof(double));
    return 1;
}

static void run_row(sqlite3_stmt *st, void *cb, void *ctx) {
    double carry[3];
    int has_carry = blob_double(st, 19, &carry[0]) && blob_double(st, 20, &carry[1]) &&
                    blob_double(st, 21, &carry[2]);
    store_run_row r = {
        .id = sqlite3_column_int64(st, 0),
        .team_id = sqlite3_column_int64(st, 1),
        .team_name = col_text(st, 2),
        .name = col_text(st, 3),
        .status = col_text(st, 4),
        .shared = sqlite3_column_int(st, 5),
        .strategy = col_text(st, 6),
        .tags = col_text(st, 7),
        .inputs = col_text(st, 8),
        .max_days = sqlite3_column_int(st, 9),
        .days_done = sqlite3_column_int(st, 10),
        .summary = col_text(st, 11),
        .eol_reason = col_text(st, 12),
        .error = col_text(st, 13),
        .cancel_requested = sqlite3_column_int(st, 14),
        .compute_s = sqlite3_column_double(st, 15),
        .created_at = col_text(st, 16),
        .started_at = col_text(st, 17),
        .finished_at = col_text(st, 18),
        .carry = has_carry ? carry : NULL,
        .public_id = col_text(st, 22),
        .team_public_id = col_text(st, 23),
        .share_snapshot = sqlite3_column_int(st, 24),
        .snapshot = col_text(st, 25),
    };
    ((store_run_cb)cb)(ctx, &r);
}

int store_run_get(phev_store *s, int64_t viewer_team, int64_t id, int with_snapshot,
                  store_run_cb cb, void *ctx) {
    sqlite3_stmt *st = q(s, with_snapshot ? Q_RUN_GET_SNAPSHOT : Q_RUN_GET);
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, id);
    sqlite3_bind_int64(st, 2, viewer_team);
    return each_row(s, st, run_row, (void *)cb, ctx);
}

int store_run_list(phev_store *s, int64_t viewer_team, const store_run_filter *f, int64_t before_id,
                   int limit, store_run_cb cb, void *ctx) {
    sqlite3_stmt *st = q(s, Q_RUN_LIST);
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, viewer_team);
    sqlite3_bind_int64(st, 2, before_id);
    bind_text(st, 3, f->status);
    bind_text(st, 4, f->strategy);
    if (f->shared >= 0) sqlite3_bind_int(st, 5, f->shared);
    bind_text(st, 6, f->tag);
    if (f->mine >= 0) sqlite3_bind_int(st, 7, f->mine);
    sqlite3_bind_int(st, 8, limit);
    return list_rc(each_row(s, st, run_row, (void *)cb, ctx));
}

int store_run_update(phev_store *s, int64_t team, int64_t id, const char *name, int shared,
                     int share_snapshot, const char *tags_json, const char *const *tags,
                     int n_tags) {
    if (begin(s)) return STORE_ERROR;
    sqlite3_stmt *st = q(s, Q_RUN_UPDATE);
    int rc = st ? STORE_OK : STORE_ERROR;
    if (rc == STORE_OK) {
        sqlite3_bind_int64(st, 1, id);
        sqlite3_bind_int64(st, 2, team);
        bind_text(st, 3, name);
        sqlite3_bind_int(st, 4, shared);
        bind_text(st, 5, tags_json);
        sqlite3_bind_int(st, 6, share_snapshot);
        rc = exec_stmt(s, st);
        if (rc == STORE_OK && sqlite3_changes(s->db) == 0) rc = STORE_NOT_FOUND;
    }
    if (rc == STORE_OK && tags_json) {
        sqlite3_stmt *clear = q(s, Q_TAG_CLEAR);
        if (!clear)
            rc = STORE_ERROR;
        else {
            sqlite3_bind_int64(clear, 1, id);
            rc = exec_stmt(s, clear);
        }
        if (rc == STORE_OK) rc = insert_tags(s, id, tags, n_tags);
    }
    if (rc == STORE_OK && commit(s)) rc = STORE_ERROR;
    if (rc != STORE_OK) rollback(s);
    return rc;
}

static const char *static_status(const char *st) {
    static const char *const names[] = {"queued", "running", "done", "failed", "cancelled"};
    for (int i = 0; i < 5; i++)
        if (st && !strcmp(st, names[i])) return names[i];
    return "unknown";
}

/* A queued row becomes cancelled at once, a running one gets cancel_requested; *status is the
 * status found. The statements: status by (id, team), cancel queued by id, flag running by id. */
static int cancel_with(phev_store *s, int status_q, int queued_q, int running_q, int64_t team,
                       int64_t id, const char **status) {
    *status = NULL;
    if (begin(s)) return STORE_ERROR;
    sqlite3_stmt *st = q(s, status_q);
    int rc = st ? STORE_OK : STORE_ERROR;
    if (rc == STORE_OK) {
        sqlite3_bind_int64(st, 1, id);
        sqlite3_bind_int64(st, 2, team);
        int r = sqlite3_step(st);
        if (r == SQLITE_ROW)
            *status = static_status(col_text(st, 0));
        else
            rc = r == SQLITE_DONE ? STORE_NOT_FOUND : STORE_ERROR;
        done(st);
    }
    if (rc == STORE_OK && (!strcmp(*status, "queued") || !strcmp(*status, "running"))) {
        sqlite3_stmt *up = q(s, !strcmp(*status, "queued") ? queued_q : running_q);
        if (!up)
            rc = STORE_ERROR;
        else {
            sqlite3_bind_int64(up, 1, id);
            rc = exec_stmt(s, up);
        }
    }
    if (rc == STORE_OK && commit(s)) rc = STORE_ERROR;
    if (rc != STORE_OK) rollback(s);
    return rc;
}

int store_run_cancel(phev_store *s, int64_t team, int64_t id, const char **status) {
    return cancel_with(s, Q_RUN_STATUS, Q_RUN_CANCEL_QUEUED, Q_RUN_CANCEL_RUNNING, team, id,
                       status);
}

int store_run_delete(phev_store *s, int64_t team, int64_t id) {
    sqlite3_stmt *st = q(s, Q_RUN_DELETE);
    if (!st || writable(s)) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, id);
    sqlite3_bind_int64(st, 2, team);
    int rc = exec_stmt(s, st);
    if (rc == STORE_OK && sqlite3_changes(s->db) == 0) rc = STORE_NOT_FOUND;
    return rc;
}

int store_run_owner(phev_store *s, int64_t viewer_team, int64_t id, int64_t *owner) {
    sqlite3_stmt *st = q(s, Q_RUN_OWNER);
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, id);
    sqlite3_bind_int64(st, 2, viewer_team);
    int rc = sqlite3_step(st);
    if (rc == SQLITE_ROW) *owner = sqlite3_column_int64(st, 0);
    done(st);
    return rc == SQLITE_ROW ? STORE_OK : rc == SQLITE_DONE ? STORE_NOT_FOUND : STORE_ERROR;
}

static void day_row(sqlite3_stmt *st, void *cb, void *ctx) {
    ((store_day_cb)cb)(ctx, sqlite3_column_int(st, 0), col_text(st, 1),
                       (size_t)sqlite3_column_bytes(st, 1), col_text(st, 2));
}

int store_days(phev_store *s, int64_t run_id, int from, int to, int with_profile, store_day_cb cb,
               void *ctx) {
    sqlite3_stmt *st = q(s, with_profile ? Q_DAYS_PROFILE : Q_DAYS);
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, run_id);
    sqlite3_bind_int(st, 2, from);
    sqlite3_bind_int(st, 3, to);
    return list_rc(each_row(s, st, day_row, (void *)cb, ctx));
}

/* ------------------------------------------------------------------------------------------ */
/* Worker side                                                                                */

void store_claim_free(store_claim *c) {
    free(c->snapshot);
    free(c->summary_state);
    memset(c, 0, sizeof *c);
}

static int mark_started(phev_store *s, int64_t id) {
    sqlite3_stmt *st = q(s, Q_RUN_START);
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, id);
    return exec_stmt(s, st);
}

static int read_claimed(phev_store *s, store_claim *c) {
    sqlite3_stmt *st = q(s, Q_RUN_CLAIMED);
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, c->id);
    int rc = sqlite3_step(st);
    if (rc == SQLITE_ROW) {
        const char *snap = col_text(st, 0);
        c->snapshot = strdup(snap ? snap : "");
        c->days_done = sqlite3_column_int(st, 1);
        c->replacements = sqlite3_column_int(st, 2);
        c->has_carry = blob_double(st, 3, &c->carry[0]) && blob_double(st, 4, &c->carry[1]) &&
                       blob_double(st, 5, &c->carry[2]);
        int n = sqlite3_column_bytes(st, 6);
        if (n > 0 && (c->summary_state = malloc((size_t)n))) {
            memcpy(c->summary_state, sqlite3_column_blob(st, 6), (size_t)n);
            c->summary_state_len = (size_t)n;
        }
        c->cancel_requested = sqlite3_column_int(st, 7);
    }
    done(st);
    return rc == SQLITE_ROW && c->snapshot ? STORE_OK : STORE_ERROR;
}

void store_job_free(store_job *j) {
    store_claim_free(&j->run);
    free(j->bank_params);
    memset(j, 0, sizeof *j);
}

static int next_job(phev_store *s, store_job_kind *kind, int64_t *id) {
    sqlite3_stmt *st = q(s, Q_JOB_NEXT);
    if (!st) return STORE_ERROR;
    int rc = sqlite3_step(st);
    if (rc == SQLITE_ROW) {
        *kind = sqlite3_column_int(st, 0) ? STORE_JOB_BANK : STORE_JOB_RUN;
        *id = sqlite3_column_int64(st, 1);
    } else if (rc != SQLITE_DONE) {
        log_db(s, sqlite3_sql(st));
    }
    done(st);
    return rc == SQLITE_ROW ? STORE_OK : rc == SQLITE_DONE ? STORE_NOT_FOUND : STORE_ERROR;
}

static int claim_bank(phev_store *s, store_job *j) {
    sqlite3_stmt *st = q(s, Q_BANK_START);
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, j->bank_id);
    int rc = exec_stmt(s, st);
    if (rc != STORE_OK || !(st = q(s, Q_BANK_CLAIMED))) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, j->bank_id);
    int r = sqlite3_step(st);
    if (r == SQLITE_ROW) {
        const char *p = col_text(st, 0);
        j->bank_params = strdup(p ? p : "{}");
        j->bank_cancelled = sqlite3_column_int(st, 1);
    }
    done(st);
    return r == SQLITE_ROW && j->bank_params ? STORE_OK : STORE_ERROR;
}

int store_job_claim(phev_store *s, store_job *out) {
    memset(out, 0, sizeof *out);
    if (begin(s)) return STORE_ERROR;
    int64_t id = 0;
    int rc = next_job(s, &out->kind, &id);
    if (rc == STORE_OK && out->kind == STORE_JOB_RUN) {
        out->run.id = id;
        rc = mark_started(s, id);
        if (rc == STORE_OK) rc = read_claimed(s, &out->run);
    } else if (rc == STORE_OK) {
        out->bank_id = id;
        rc = claim_bank(s, out);
    }
    if (rc == STORE_OK && commit(s)) rc = STORE_ERROR;
    if (rc != STORE_OK) {
        rollback(s);
        store_job_free(out);
    }
    return rc;
}

static int insert_days(phev_store *s, const store_batch *b) {
    for (int i = 0; i < b->n; i++) {
        sqlite3_stmt *st = q(s, Q_DAY_INSERT);
        if (!st) return STORE_ERROR;
        sqlite3_bind_int64(st, 1, b->run_id);
        sqlite3_bind_int(st, 2, b->day[i]);
        sqlite3_bind_text(st, 3, b->body[i], -1, SQLITE_STATIC);
        if (b->profile && b->profile[i]) sqlite3_bind_text(st, 4, b->profile[i], -1, SQLITE_STATIC);
        int rc = exec_stmt(s, st);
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
    bind_text(st, 8, b->summary_json);
    sqlite3_bind_double(st, 9, b->compute_s);
    bind_text(st, 10, b->status);
    bind_text(st, 11, b->eol_reason);
    bind_text(st, 12, b->error);
    int rc = exec_stmt(s, st);
    if (rc == STORE_OK && sqlite3_changes(s->db) == 0) rc = STORE_NOT_FOUND;
    return rc;
}

/* The run row is updated first: if it is gone or no longer running, nothing is inserted. */
int store_commit_batch(phev_store *s, const store_batch *b) {
    if (begin(s)) return STORE_ERROR;
    int rc = checkpoint(s, b);
    if (rc == STORE_OK) rc = insert_days(s, b);
    if (rc == STORE_OK && commit(s)) rc = STORE_ERROR;
    if (rc != STORE_OK) rollback(s);
    return rc;
}

static int recover_studies(phev_store *s);

int store_recover(phev_store *s, int *requeued) {
    *requeued = 0;
    if (begin(s)) return STORE_ERROR;
    int rc = simple(s, Q_RECOVER_CANCELLED);
    if (rc == STORE_OK) rc = simple(s, Q_RECOVER_RUNS);
    if (rc == STORE_OK) *requeued = sqlite3_changes(s->db);
    if (rc == STORE_OK) rc = simple(s, Q_RECOVER_BANKS_CANCELLED);
    if (rc == STORE_OK) rc = simple(s, Q_RECOVER_BANKS);
    if (rc == STORE_OK) rc = recover_studies(s);
    if (rc == STORE_OK && commit(s)) rc = STORE_ERROR;
    if (rc != STORE_OK) rollback(s);
    return rc;
}

/* ------------------------------------------------------------------------------------------ */
/* Metrics                                                                                    */

static int status_index(const char *st) {
    static const char *const names[] = {"queued", "running", "done", "failed", "cancelled"};
    for (int i = 0; i < 5; i++)
        if (st && !strcmp(st, names[i])) return i;
    return -1;
}

static int scalar(phev_store *s, int qid, long *out) {
    sqlite3_stmt *st = q(s, qid);
    if (!st) return STORE_ERROR;
    int rc = sqlite3_step(st);
    *out = rc == SQLITE_ROW ? (long)sqlite3_column_int64(st, 0) : 0;
    done(st);
    return rc == SQLITE_ROW ? STORE_OK : STORE_ERROR;
}

int store_counts_get(phev_store *s, store_counts *c) {
    memset(c, 0, sizeof *c);
    sqlite3_stmt *st = q(s, Q_COUNT_RUNS);
    if (!st) return STORE_ERROR;
    while (sqlite3_step(st) == SQLITE_ROW) {
        int i = status_index(col_text(st, 0));
        if (i >= 0) c->runs[i] = (long)sqlite3_column_int64(st, 1);
    }
    done(st);
    if (!(st = q(s, Q_COUNT_BANKS))) return STORE_ERROR;
    while (sqlite3_step(st) == SQLITE_ROW) {
        int i = status_index(col_text(st, 0));
        if (i == 0) c->banks_queued = (long)sqlite3_column_int64(st, 1);
        if (i == 1) c->banks_running = (long)sqlite3_column_int64(st, 1);
    }
    done(st);
    if (scalar(s, Q_COUNT_DAYS, &c->days) || scalar(s, Q_COUNT_TEAMS, &c->teams))
        return STORE_ERROR;
    return STORE_OK;
}

/* ------------------------------------------------------------------------------------------ */
/* Sweeps and replacement studies                                                             */

static void study_row(sqlite3_stmt *st, void *cb, void *ctx) {
    store_study_row r = {
        .id = sqlite3_column_int64(st, 0),
        .team_id = sqlite3_column_int64(st, 1),
        .name = col_text(st, 2),
        .status = col_text(st, 3),
        .spec = col_text(st, 4),
        .items_total = sqlite3_column_int(st, 5),
        .items_done = sqlite3_column_int(st, 6),
        .bounds = col_text(st, 7),
        .cancel_requested = sqlite3_column_int(st, 8),
        .error = col_text(st, 9),
        .compute_s = sqlite3_column_double(st, 10),
        .created_at = col_text(st, 11),
        .started_at = col_text(st, 12),
        .finished_at = col_text(st, 13),
        .base = col_text(st, 14),
        .public_id = col_text(st, 15),
        .snapshot = sqlite3_column_count(st) > 16 ? col_text(st, 16) : NULL,
    };
    ((store_study_cb)cb)(ctx, &r);
}

int store_study_create(phev_store *s, store_study_kind kind, int64_t team, const char *name,
                       const char *snapshot, const char *base, const char *spec, int items_total,
                       int max_queued, int64_t *id, char public_id[PHEV_ID_MAX]) {
    if (begin(s)) return STORE_ERROR;
    int rc = under_limit(s, STUDY_Q(kind, ST_QUEUED_COUNT), team, max_queued);
    sqlite3_stmt *st = NULL;
    if (rc == STORE_OK && !(st = q(s, STUDY_Q(kind, ST_INSERT)))) rc = STORE_ERROR;
    if (rc == STORE_OK) {
        sqlite3_bind_int64(st, 1, team);
        bind_text(st, 2, name);
        bind_text(st, 3, snapshot);
        bind_text(st, 4, spec);
        sqlite3_bind_int(st, 5, items_total);
        bind_text(st, 6, base);
        rc = bind_new_id(s, st, 7, kind == STORE_SWEEP ? PHEV_ID_SWEEP : PHEV_ID_REPLACE, public_id)
                 ? (done(st), STORE_ERROR)
                 : exec_stmt(s, st);
    }
    if (rc == STORE_OK) *id = sqlite3_last_insert_rowid(s->db);
    if (rc == STORE_OK && commit(s)) rc = STORE_ERROR;
    if (rc != STORE_OK) rollback(s);
    return rc;
}

int store_study_get(phev_store *s, store_study_kind kind, int64_t team, int64_t id,
                    int with_snapshot, store_study_cb cb, void *ctx) {
    sqlite3_stmt *st = q(s, STUDY_Q(kind, with_snapshot ? ST_GET_SNAPSHOT : ST_GET));
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, id);
    sqlite3_bind_int64(st, 2, team);
    return each_row(s, st, study_row, (void *)cb, ctx);
}

int store_study_list(phev_store *s, store_study_kind kind, int64_t team, int64_t before_id,
                     int limit, store_study_cb cb, void *ctx) {
    sqlite3_stmt *st = q(s, STUDY_Q(kind, ST_LIST));
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, team);
    sqlite3_bind_int(st, 2, limit);
    sqlite3_bind_int64(st, 3, before_id);
    return list_rc(each_row(s, st, study_row, (void *)cb, ctx));
}

static int study_status(phev_store *s, store_study_kind kind, int64_t team, int64_t id,
                        const char **status) {
    sqlite3_stmt *st = q(s, STUDY_Q(kind, ST_STATUS));
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, id);
    sqlite3_bind_int64(st, 2, team);
    int r = sqlite3_step(st);
    int rc = r == SQLITE_ROW ? STORE_OK : r == SQLITE_DONE ? STORE_NOT_FOUND : STORE_ERROR;
    if (r == SQLITE_ROW) *status = static_status(col_text(st, 0));
    done(st);
    return rc;
}

int store_study_cancel(phev_store *s, store_study_kind kind, int64_t team, int64_t id,
                       const char **status) {
    return cancel_with(s, STUDY_Q(kind, ST_STATUS), STUDY_Q(kind, ST_CANCEL_QUEUED),
                       STUDY_Q(kind, ST_CANCEL_RUNNING), team, id, status);
}

int store_study_delete(phev_store *s, store_study_kind kind, int64_t team, int64_t id) {
    if (begin(s)) return STORE_ERROR;
    const char *status = NULL;
    int rc = study_status(s, kind, team, id, &status);
    sqlite3_stmt *st = rc == STORE_OK ? q(s, STUDY_Q(kind, ST_DELETE)) : NULL;
    if (rc == STORE_OK && !st) rc = STORE_ERROR;
    if (rc == STORE_OK) {
        sqlite3_bind_int64(st, 1, id);
        sqlite3_bind_int64(st, 2, team);
        rc = exec_stmt(s, st);
    }
    if (rc == STORE_OK && commit(s)) rc = STORE_ERROR;
    if (rc != STORE_OK) rollback(s);
    return rc;
}

static void item_row(sqlite3_stmt *st, void *cb, void *ctx) {
    ((store_item_cb)cb)(ctx, sqlite3_column_int(st, 0), col_text(st, 1),
                        (size_t)sqlite3_column_bytes(st, 1));
}

int store_study_items(phev_store *s, store_study_kind kind, int64_t id, store_item_cb cb,
                      void *ctx) {
    sqlite3_stmt *st = q(s, STUDY_Q(kind, ST_ITEMS));
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, id);
    return list_rc(each_row(s, st, item_row, (void *)cb, ctx));
}

int store_study_item(phev_store *s, store_study_kind kind, int64_t id, int idx, store_item_cb cb,
                     void *ctx) {
    sqlite3_stmt *st = q(s, STUDY_Q(kind, ST_ITEM));
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, id);
    sqlite3_bind_int(st, 2, idx);
    return each_row(s, st, item_row, (void *)cb, ctx);
}

static void index_row(sqlite3_stmt *st, void *cb, void *ctx) {
    ((store_index_cb)cb)(ctx, sqlite3_column_int(st, 0));
}

int store_study_indices(phev_store *s, store_study_kind kind, int64_t id, store_index_cb cb,
                        void *ctx) {
    sqlite3_stmt *st = q(s, STUDY_Q(kind, ST_ITEM_INDICES));
    if (!st) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, id);
    return list_rc(each_row(s, st, index_row, (void *)cb, ctx));
}

void store_study_claim_free(store_study_claim *c) {
    free(c->snapshot);
    free(c->spec);
    free(c->bounds);
    memset(c, 0, sizeof *c);
}

static char *dup_col(sqlite3_stmt *st, int i) {
    const char *t = col_text(st, i);
    return t ? strdup(t) : NULL;
}

static int claim_kind(phev_store *s, store_study_kind kind, store_study_claim *c) {
    sqlite3_stmt *st = q(s, STUDY_Q(kind, ST_NEXT));
    if (!st) return STORE_ERROR;
    int r = sqlite3_step(st);
    if (r == SQLITE_ROW) c->id = sqlite3_column_int64(st, 0);
    done(st);
    if (r != SQLITE_ROW) return r == SQLITE_DONE ? STORE_NOT_FOUND : STORE_ERROR;
    c->kind = kind;
    if (!(st = q(s, STUDY_Q(kind, ST_START)))) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, c->id);
    if (exec_stmt(s, st)) return STORE_ERROR;
    if (!(st = q(s, STUDY_Q(kind, ST_CLAIMED)))) return STORE_ERROR;
    sqlite3_bind_int64(st, 1, c->id);
    r = sqlite3_step(st);
    if (r == SQLITE_ROW) {
        c->snapshot = dup_col(st, 0);
        c->spec = dup_col(st, 1);
        c->bounds = dup_col(st, 2);
        c->items_done = sqlite3_column_int(st, 3);
        c->items_total = sqlite3_column_int(st, 4);
        c->cancel_requested = sqlite3_column_int(st, 5);
    }
    done(st);
    return r == SQLITE_ROW && c->snapshot && c->spec ? STORE_OK : STORE_ERROR;
}

int store_study_claim_next(phev_store *s, store_study_claim *out) {
    memset(out, 0, sizeof *out);
    if (begin(s)) return STORE_ERROR;
    int rc = STORE_NOT_FOUND;
    for (int k = 0; k < STORE_N_STUDY_KINDS && rc == STORE_NOT_FOUND; k++)
        rc = claim_kind(s, (store_study_kind)k, out);
    if (rc == STORE_OK && commit(s)) rc = STORE_ERROR;
    if (rc != STORE_OK) {
        rollback(s);
        store_study_claim_free(out);
    }
    return rc;
}

int store_study_commit(phev_store *s, const store_study_batch *b, int *cancelled) {
    *cancelled = 0;
    if (begin(s)) return STORE_ERROR;
    int rc = STORE_OK;
    sqlite3_stmt *st = q(s, STUDY_Q(b->kind, ST_CANCEL_FLAG));
    if (!st) rc = STORE_ERROR;
    if (rc == STORE_OK) {
        sqlite3_bind_int64(st, 1, b->id);
        int r = sqlite3_step(st);
        if (r == SQLITE_ROW) *cancelled = sqlite3_column_int(st, 0);
        rc = r == SQLITE_ROW ? STORE_OK : r == SQLITE_DONE ? STORE_NOT_FOUND : STORE_ERROR;
        done(st);
    }
    for (int i = 0; rc == STORE_OK && i < b->n; i++) {
        if (!(st = q(s, STUDY_Q(b->kind, ST_ITEM_INSERT)))) {
            rc = STORE_ERROR;
            break;
        }
        sqlite3_bind_int64(st, 1, b->id);
        sqlite3_bind_int(st, 2, b->idx[i]);
        sqlite3_bind_text(st, 3, b->body[i], -1, SQLITE_STATIC);
        rc = exec_stmt(s, st);
    }
    /* after the items: items_done counts what is stored, whichever workers stored it */
    if (rc == STORE_OK && !(st = q(s, STUDY_Q(b->kind, ST_CHECKPOINT)))) rc = STORE_ERROR;
    if (rc == STORE_OK) {
        sqlite3_bind_int64(st, 1, b->id);
        bind_text(st, 2, b->bounds);
        sqlite3_bind_double(st, 3, b->compute_s);
        bind_text(st, 4, b->status);
        bind_text(st, 5, b->error);
        rc = exec_stmt(s, st);
        if (rc == STORE_OK && sqlite3_changes(s->db) == 0) rc = STORE_NOT_FOUND;
    }
    if (rc == STORE_OK && commit(s)) rc = STORE_ERROR;
    if (rc != STORE_OK) rollback(s);
    return rc;
}

static int recover_studies(phev_store *s) {
    int rc = STORE_OK;
    for (int k = 0; k < STORE_N_STUDY_KINDS && rc == STORE_OK; k++) {
        rc = simple(s, STUDY_Q(k, ST_RECOVER_CANCELLED));
        if (rc == STORE_OK) rc = simple(s, STUDY_Q(k, ST_RECOVER));
    }
    return rc;
}
