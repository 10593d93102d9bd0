/* The service's persistent store: SQLite in WAL mode, one connection per thread, every statement
 * prepared once per connection with bound parameters (no SQL is ever built from input). All SQL
 * of the service lives in server/store/ and migrations/: db.c (connection, health, migrations),
 * library.c (teams, vehicles, prices, cycles, banks), jobs.c (the lifecycle of every job kind,
 * claims, recovery, counts), runs.c (runs and their days), studies.c (sweeps and replacement
 * studies). Job statuses are jobs/lifecycle.h's.
 *
 * Rows come back through callbacks that receive a view (`const char *` into SQLite's buffers,
 * valid only during the call), so that a handler turns them into JSON without copies. Functions
 * return STORE_OK, or one of the outcomes below; STORE_ERROR is logged on stderr. */
#ifndef PHEV_STORE_H
#define PHEV_STORE_H

#include <stddef.h>
#include <stdint.h>

#include "ids.h"
#include "lifecycle.h"

#define STORE_OK 0
#define STORE_NOT_FOUND 1 /* no such row, or not visible to the team */
#define STORE_CONFLICT 2  /* a unique name taken, or a resource used by an active run */
#define STORE_LIMIT 3     /* the team has too many queued runs */
#define STORE_ERROR (-1)

typedef struct phev_store phev_store;

/* The schema this program reads and writes (PRAGMA user_version after the migrations). */
#define PHEV_STORE_SCHEMA 6

/* One schema migration: its file name (NNN_name.sql, numbered from 001 without gaps) and its
 * SQL, a script that is part of the program (embedded.h, or a source tree's migrations/). */
typedef struct {
    const char *name, *sql;
} store_migration;
/* The NNN_name.sql files of dir, read (names and texts malloc'd): 0, or -1 with the reason. */
int store_migrations_read(const char *dir, store_migration **out, int *n, char *errbuf,
                          size_t errlen);
/* The same from the migrations embedded in the program (embedded.h). */
int store_migrations_builtin(store_migration **out, int *n, char *errbuf, size_t errlen);
void store_migrations_free(store_migration *m, int n);

/* Opens the database (creating it), sets WAL mode and applies the migrations (in any order
 * here; refused with a gap or a duplicate number) newer than PRAGMA user_version in order, each
 * in its own transaction. *created tells a new database (user_version was 0). Refuses a
 * read-only database and one left below PHEV_STORE_SCHEMA (`source`, where the migrations came
 * from, is named then), with the reason in errbuf. Must run before any other call. */
int phev_store_init(const char *db_path, const store_migration *m, int n, const char *source,
                    int *created, char *errbuf, size_t errlen);
/* From now on every write checks first that the write-ahead log is still the file SQLite has
 * open (same inode): a WAL deleted or replaced under the running server would lose every write
 * since the last checkpoint at the next crash, so writes are then refused (STORE_ERROR, "the
 * write-ahead log ... was deleted") until a restart, and what was committed is checkpointed into
 * the database file at once. Call once the server holds a connection for its whole life. */
void phev_store_watch_wal(void);

/* Whether writes are failing: 0 when the last write (or probe) succeeded; else 1 with the
 * reason ("database or disk is full", "the write-ahead log ... was deleted") in msg. */
int phev_store_degraded(char *msg, size_t n);
/* A one-row write that tells whether the store takes writes again (after a failure); updates
 * the degraded state. STORE_OK or STORE_ERROR. */
int store_probe(phev_store *s);
/* The message of this connection's last failure ("" if none). */
const char *store_last_error(const phev_store *s);

/* The row behind a public id of that kind (any team's: callers check visibility with the row's
 * team). STORE_NOT_FOUND when no row has it. */
int store_id_lookup(phev_store *s, phev_id_kind kind, const char *public_id, int64_t *id);
/* This thread's connection, opened on first use and closed when the thread exits. */
phev_store *phev_store_thread(void);
/* Closes this thread's connection now (the main thread at shutdown). */
void phev_store_close_thread(void);

/* ---- teams ---- */
typedef struct {
    int64_t id;
    const char *name, *token_prefix, *created_at;
    const void *token_hash; /* 32 bytes */
    const char *public_id;
} store_team_row;
typedef void (*store_team_cb)(void *ctx, const store_team_row *row);

/* New rows get a fresh public id, returned in public_id (all create functions). */
int store_team_create(phev_store *s, const char *name, const char *token_prefix,
                      const unsigned char hash[32], int64_t *id, char public_id[PHEV_ID_MAX]);
int store_team_by_prefix(phev_store *s, const char *prefix, store_team_cb cb, void *ctx);
int store_team_get(phev_store *s, int64_t id, store_team_cb cb, void *ctx);
int store_team_list(phev_store *s, int64_t before_id, int limit, store_team_cb cb, void *ctx);

/* ---- vehicles, price sets, uploaded cycles: same shape ---- */
typedef enum { STORE_VEHICLES, STORE_PRICES, STORE_CYCLES, STORE_N_KINDS } store_kind;
typedef struct {
    int64_t id, team_id;
    const char *name, *body, *info, *created_at; /* body NULL unless asked for */
    const char *public_id;
} store_object_row;
typedef void (*store_object_cb)(void *ctx, const store_object_row *row);

int store_object_create(phev_store *s, store_kind kind, int64_t team, const char *name,
                        const char *body, const char *info, int64_t *id,
                        char public_id[PHEV_ID_MAX]);
int store_object_get(phev_store *s, store_kind kind, int64_t team, int64_t id, int with_body,
                     store_object_cb cb, void *ctx);
int store_object_list(phev_store *s, store_kind kind, int64_t team, int64_t before_id, int limit,
                      store_object_cb cb, void *ctx);
/* STORE_CONFLICT while a queued or running run was made from it. */
int store_object_delete(phev_store *s, store_kind kind, int64_t team, int64_t id);

/* ---- banks ---- */
typedef struct {
    int64_t id, team_id;
    const char *name, *params, *body, *error, *created_at, *finished_at;
    const char *public_id;
    phev_job_status status;
    int cancel_requested;
} store_bank_row;
typedef void (*store_bank_cb)(void *ctx, const store_bank_row *row);

/* STORE_LIMIT when the team has max_queued (> 0) banks queued. */
int store_bank_create(phev_store *s, int64_t team, const char *name, const char *params,
                      int max_queued, int64_t *id, char public_id[PHEV_ID_MAX]);
int store_bank_get(phev_store *s, int64_t team, int64_t id, int with_body, store_bank_cb cb,
                   void *ctx);
int store_bank_list(phev_store *s, int64_t team, int64_t before_id, int limit, store_bank_cb cb,
                    void *ctx);
int store_bank_delete(phev_store *s, int64_t team, int64_t id);
/* The end of a running bank: done with body, failed with error, cancelled, or queued (back to
 * the queue: the server stops); STORE_ERROR for a status the lifecycle does not allow.
 * STORE_NOT_FOUND when it is no longer running. */
int store_bank_finish(phev_store *s, int64_t id, phev_job_status status, const char *body,
                      const char *error);

/* ---- every job kind: runs, banks, sweeps, replacement studies ---- */
/* The lifecycle's cancel (jobs/lifecycle.h) on the team's job: a queued one becomes cancelled
 * at once, a running one gets cancel_requested (its worker stops it), a finished one is left as
 * it is (the caller answers 409). *was receives the status found. */
int store_job_cancel(phev_store *s, phev_job_kind kind, int64_t team, int64_t id,
                     phev_job_status *was);

/* ---- runs ---- */
typedef struct {
    int64_t team_id;
    const char *name, *strategy, *tags_json, *inputs, *snapshot;
    const char *const *tags;
    int n_tags;
    int shared, share_snapshot, max_days;
    int64_t vehicle_id, prices_id, cycle_id, bank_id; /* 0: none */
    int max_queued;                                   /* per team; STORE_LIMIT beyond */
} store_run_new;

typedef struct {
    int64_t id, team_id;
    const char *team_name, *name, *strategy, *tags, *inputs, *snapshot, *summary, *eol_reason,
        *error, *created_at, *started_at, *finished_at;
    phev_job_status status;
    int shared, max_days, days_done, cancel_requested;
    double compute_s;
    const double *carry; /* soc, delta_b, delta_fc (for the progress estimate); NULL before day 1 */
    const char *public_id, *team_public_id;
    int share_snapshot;
} store_run_row;
typedef void (*store_run_cb)(void *ctx, const store_run_row *row);

typedef struct {
    int status;                 /* a phev_job_status, or -1: any */
    const char *strategy, *tag; /* NULL: any */
    int shared;                 /* -1 any, 0, 1 */
    int mine;                   /* -1 any, 1 the caller's only, 0 other teams' only */
} store_run_filter;

int store_run_create(phev_store *s, const store_run_new *r, int64_t *id,
                     char public_id[PHEV_ID_MAX]);
/* A run the team owns, or any team's shared run. */
int store_run_get(phev_store *s, int64_t viewer_team, int64_t id, int with_snapshot,
                  store_run_cb cb, void *ctx);
int store_run_list(phev_store *s, int64_t viewer_team, const store_run_filter *f, int64_t before_id,
                   int limit, store_run_cb cb, void *ctx);
/* The owner's edit of name (NULL: keep), shared and share_snapshot (-1: keep) and tags (NULL:
 * keep). */
int store_run_update(phev_store *s, int64_t team, int64_t id, const char *name, int shared,
                     int share_snapshot, const char *tags_json, const char *const *tags,
                     int n_tags);
int store_run_delete(phev_store *s, int64_t team, int64_t id);
/* The owner of a run visible to viewer_team (for "only the owner may change it"). */
int store_run_owner(phev_store *s, int64_t viewer_team, int64_t id, int64_t *owner);

/* Days of a run in [from, to], in order; `profile` NULL unless kept and asked for. */
typedef void (*store_day_cb)(void *ctx, int day, const char *body, size_t len, const char *profile);
int store_days(phev_store *s, int64_t run_id, int from, int to, int with_profile, store_day_cb cb,
               void *ctx);

/* ---- sweeps and replacement studies (issue 7): one table, items computed in order ---- */
typedef enum { STORE_SWEEP, STORE_REPLACE, STORE_N_STUDY_KINDS } store_study_kind;
/* The study kind's job kind (PHEV_JOB_SWEEP, PHEV_JOB_REPLACE). */
phev_job_kind store_study_job(store_study_kind kind);
typedef struct {
    int64_t id, team_id;
    const char *name, *spec, *bounds, *error, *created_at, *started_at, *finished_at;
    phev_job_status status;
    const char *base;     /* the base run for display (migration 004); NULL for older studies */
    const char *snapshot; /* only when asked for */
    const char *public_id;
    int items_total, items_done, cancel_requested;
    double compute_s;
    phev_executor executor;
    const char *slurm; /* a Slurm study's spool and task states (JSON), NULL until submitted */
} store_study_row;
typedef void (*store_study_cb)(void *ctx, const store_study_row *row);
/* One item (a sweep cell, a study row) as stored. */
typedef void (*store_item_cb)(void *ctx, int idx, const char *body, size_t len);

/* STORE_LIMIT when the team has max_queued (> 0) of this kind queued. */
int store_study_create(phev_store *s, store_study_kind kind, int64_t team, const char *name,
                       const char *snapshot, const char *base, const char *spec, int items_total,
                       phev_executor executor, int max_queued, int64_t *id,
                       char public_id[PHEV_ID_MAX]);
int store_study_get(phev_store *s, store_study_kind kind, int64_t team, int64_t id,
                    int with_snapshot, store_study_cb cb, void *ctx);
/* Newest first, ids below before_id. */
int store_study_list(phev_store *s, store_study_kind kind, int64_t team, int64_t before_id,
                     int limit, store_study_cb cb, void *ctx);
/* Also while running: the worker's next commit finds it gone and drops its items. */
int store_study_delete(phev_store *s, store_study_kind kind, int64_t team, int64_t id);
/* The items committed so far, in order (the caller has checked the team owns the study). */
int store_study_items(phev_store *s, int64_t id, store_item_cb cb, void *ctx);
/* The indices of the committed items, in no order (a resumed study computes the others). */
typedef void (*store_index_cb)(void *ctx, int idx);
int store_study_indices(phev_store *s, int64_t id, store_index_cb cb, void *ctx);
/* One committed item; STORE_NOT_FOUND if not (yet) computed. */
int store_study_item(phev_store *s, int64_t id, int idx, store_item_cb cb, void *ctx);

typedef struct {
    store_study_kind kind;
    int64_t id;
    char *snapshot, *spec, *bounds; /* malloc'd; bounds NULL until computed */
    char *slurm;                    /* malloc'd; NULL until a Slurm study is submitted */
    char public_id[PHEV_ID_MAX];
    int items_done, items_total, cancel_requested;
} store_study_claim;
void store_study_claim_free(store_study_claim *c);
/* The oldest queued sweep, else the oldest queued study, of this executor, now running.
 * STORE_NOT_FOUND if none. */
int store_study_claim_next(phev_store *s, phev_executor executor, store_study_claim *out);
/* Whether a cancel of the study was requested; STORE_NOT_FOUND when it is gone. */
int store_study_cancel_requested(phev_store *s, int64_t id, int *requested);
/* A running study's Slurm record (its spool and task states, JSON text); STORE_NOT_FOUND when
 * it is gone or no longer running. */
int store_study_set_slurm(phev_store *s, int64_t id, const char *slurm);
/* Studies of an executor that are queued or running (a server without Slurm warns of those
 * that wait for one). */
int store_studies_waiting(phev_store *s, phev_executor executor, int *count);

typedef struct {
    store_study_kind kind;
    int64_t id;
    int n;
    const int *idx;
    const char *const *body;
    const char *bounds; /* NULL: keep */
    double compute_s;
    phev_job_status status; /* running: stays running (or becomes cancelled when asked) */
    const char *error;
} store_study_batch;
/* Commits the items and the progress (items_done: the items stored) in one transaction;
 * several workers may commit items of the same study. *cancelled tells that a cancel was
 * requested (the study is then cancelled unless `status` finished it). STORE_NOT_FOUND when the
 * study is gone or no longer running. */
int store_study_commit(phev_store *s, const store_study_batch *b, int *cancelled);

/* ---- the worker's side ---- */
typedef struct {
    int64_t id;
    char *snapshot; /* malloc'd */
    int days_done, replacements, cancel_requested;
    int has_carry;
    double carry[3];     /* soc, delta_b, delta_fc after day days_done */
    void *summary_state; /* malloc'd, or NULL before day 1 */
    size_t summary_state_len;
} store_claim;
void store_claim_free(store_claim *c);

/* The next queued run or bank, fairly across teams (the team with the fewest running runs and
 * banks first, then the oldest job of either kind), now running. */
typedef enum { STORE_JOB_RUN, STORE_JOB_BANK } store_job_kind;
typedef struct {
    store_job_kind kind;
    store_claim run;    /* a run */
    int64_t bank_id;    /* a bank */
    char *bank_params;  /* malloc'd */
    int bank_cancelled; /* the bank had a cancel request (it ends cancelled) */
} store_job;
void store_job_free(store_job *j);
/* STORE_NOT_FOUND when nothing is queued. */
int store_job_claim(phev_store *s, store_job *out);

/* One batch of computed days and the run's state after the last of them, committed in one
 * transaction (so a crash loses at most the batch, never leaves a gap or a torn day). */
typedef struct {
    int64_t run_id;
    int n;
    const int *day;
    const char *const *body;
    const char *const *profile; /* entries may be NULL */
    int days_done, replacements;
    double carry[3];
    const void *summary_state;
    size_t summary_state_len;
    const char *summary_json;
    double compute_s;       /* added to the run's total */
    phev_job_status status; /* running: stays running; else done, failed, cancelled, queued */
    const char *eol_reason, *error;
} store_batch;
/* STORE_NOT_FOUND when the run is gone or no longer running (deleted meanwhile): nothing is
 * written then. */
int store_commit_batch(phev_store *s, const store_batch *b);

/* At start-up: runs, banks and studies left `running` by a crash go back to `queued` (their
 * committed days and items stay; they resume after them); those with a cancel request become
 * cancelled. */
int store_recover(phev_store *s, int *requeued);

/* ---- metrics ---- */
typedef struct {
    long runs[PHEV_STATUS_N], banks[PHEV_STATUS_N]; /* by phev_job_status */
    long days;
    long teams;
} store_counts;
int store_counts_get(phev_store *s, store_counts *c);

#endif
