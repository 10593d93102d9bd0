/* The store (server/store/) on a temporary database: the migrations from an empty file (and their
 * numbering rules), every statement through its function, and the job lifecycle of
 * server/jobs/lifecycle.h, legal and illegal transitions, as the store applies them. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "lifecycle.h"
#include "store.h"

static char g_dir[64];
static char g_db[128];
static int g_dbs;

/* A fresh database file in the temporary directory, migrated by the built-in migrations. */
static phev_store *fresh_store(int *created) {
    phev_store_close_thread();
    snprintf(g_db, sizeof g_db, "%s/store%d.db", g_dir, g_dbs++);
    store_migration *m = NULL;
    int n = 0;
    char err[1024] = "";
    assert_int_equal(store_migrations_builtin(&m, &n, err, sizeof err), 0);
    assert_true(n >= PHEV_STORE_SCHEMA);
    int rc = phev_store_init(g_db, m, n, "builtin", created, err, sizeof err);
    store_migrations_free(m, n);
    if (rc) fail_msg("%s", err);
    phev_store *s = phev_store_thread();
    assert_non_null(s);
    return s;
}

static int setup(void **state) {
    (void)state;
    snprintf(g_dir, sizeof g_dir, "/tmp/phevlife-store-XXXXXX");
    return mkdtemp(g_dir) ? 0 : -1;
}

static int teardown(void **state) {
    (void)state;
    phev_store_close_thread();
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", g_dir);
    return system(cmd) == 0 ? 0 : -1;
}

/* ------------------------------------------------------------------------------------------ */
/* The lifecycle                                                                              */

static void test_lifecycle_names(void **state) {
    (void)state;
    for (int i = 0; i < PHEV_STATUS_N; i++) {
        phev_job_status back;
        assert_int_equal(phev_status_parse(phev_status_name((phev_job_status)i), &back), 0);
        assert_int_equal(back, i);
    }
    phev_job_status st;
    assert_int_equal(phev_status_parse("stalled", &st), -1);
    assert_int_equal(phev_status_parse(NULL, &st), -1);
    assert_string_equal(phev_status_name(PHEV_STATUS_N), "unknown");
    assert_true(phev_status_active(PHEV_STATUS_QUEUED) && phev_status_active(PHEV_STATUS_RUNNING));
    assert_false(phev_status_active(PHEV_STATUS_DONE));
    assert_true(phev_status_final(PHEV_STATUS_CANCELLED) &&
                !phev_status_final(PHEV_STATUS_RUNNING));
    for (int e = 0; e < PHEV_EXECUTOR_N; e++) {
        phev_executor back;
        assert_int_equal(phev_executor_parse(phev_executor_name((phev_executor)e), &back), 0);
        assert_int_equal(back, e);
    }
    phev_executor ex;
    assert_int_equal(phev_executor_parse("Slurm", &ex), -1);
    assert_int_equal(phev_executor_parse(NULL, &ex), -1);
}

/* Every (status, event) pair against the machine drawn in lifecycle.h. */
static void test_lifecycle_transitions(void **state) {
    (void)state;
    static const int want[PHEV_STATUS_N][PHEV_EVENT_N] = {
        /* start, done, fail, stop, cancelled, cancel */
        [PHEV_STATUS_QUEUED] = {PHEV_STATUS_RUNNING, -1, -1, -1, -1, PHEV_STATUS_CANCELLED},
        [PHEV_STATUS_RUNNING] = {-1, PHEV_STATUS_DONE, PHEV_STATUS_FAILED, PHEV_STATUS_QUEUED,
                                 PHEV_STATUS_CANCELLED, PHEV_STATUS_RUNNING},
        [PHEV_STATUS_DONE] = {-1, -1, -1, -1, -1, -1},
        [PHEV_STATUS_FAILED] = {-1, -1, -1, -1, -1, -1},
        [PHEV_STATUS_CANCELLED] = {-1, -1, -1, -1, -1, -1},
    };
    for (int f = 0; f < PHEV_STATUS_N; f++)
        for (int e = 0; e < PHEV_EVENT_N; e++) {
            phev_job_status to = PHEV_STATUS_N;
            int requested = -1;
            int rc = phev_job_transition((phev_job_status)f, (phev_job_event)e, &to, &requested);
            if (want[f][e] < 0) {
                assert_int_equal(rc, -1);
            } else {
                assert_int_equal(rc, 0);
                assert_int_equal(to, want[f][e]);
                assert_int_equal(requested, f == PHEV_STATUS_RUNNING && e == PHEV_EVENT_CANCEL);
            }
        }
    assert_true(phev_job_can(PHEV_STATUS_RUNNING, PHEV_STATUS_QUEUED));
    assert_false(phev_job_can(PHEV_STATUS_DONE, PHEV_STATUS_QUEUED));
    assert_false(phev_job_can(PHEV_STATUS_QUEUED, PHEV_STATUS_DONE));
    phev_job_status to;
    assert_int_equal(phev_job_transition(PHEV_STATUS_N, PHEV_EVENT_START, &to, NULL), -1);
}

/* ------------------------------------------------------------------------------------------ */
/* Migrations                                                                                 */

static void test_migrations_from_empty(void **state) {
    (void)state;
    int created = 0;
    fresh_store(&created);
    assert_int_equal(created, 1);
    /* opened again: nothing to apply */
    store_migration *m = NULL;
    int n = 0;
    char err[1024] = "";
    assert_int_equal(store_migrations_builtin(&m, &n, err, sizeof err), 0);
    phev_store_close_thread();
    assert_int_equal(phev_store_init(g_db, m, n, "builtin", &created, err, sizeof err), 0);
    assert_int_equal(created, 0);
    /* the same files from the source tree give the same list */
    store_migration *d = NULL;
    int nd = 0;
    if (store_migrations_read("migrations", &d, &nd, err, sizeof err) == 0) {
        assert_int_equal(nd, n);
        store_migrations_free(d, nd);
    }
    /* fewer migrations than the database has: written by a newer phevlife */
    phev_store_close_thread();
    assert_int_equal(phev_store_init(g_db, m, n - 1, "builtin", &created, err, sizeof err), -1);
    assert_non_null(strstr(err, "written by a newer phevlife"));
    store_migrations_free(m, n);
}

static void test_migrations_rules(void **state) {
    (void)state;
    char db[160], err[1024];
    int created;
    snprintf(db, sizeof db, "%s/rules.db", g_dir);
    store_migration gap[] = {{"001_a.sql", "CREATE TABLE a (x);"}, {"003_c.sql", "SELECT 1;"}};
    phev_store_close_thread();
    assert_int_equal(phev_store_init(db, gap, 2, "test", &created, err, sizeof err), -1);
    assert_non_null(strstr(err, "without gaps or duplicates: found 003_c.sql"));
    store_migration dup[] = {{"001_a.sql", "SELECT 1;"}, {"001_b.sql", "SELECT 1;"}};
    assert_int_equal(phev_store_init(db, dup, 2, "test", &created, err, sizeof err), -1);
    /* a failing migration leaves the one before: applied in order, each in a transaction */
    store_migration bad[] = {{"002_b.sql", "CREATE TABLE b (x); SELECT * FROM nowhere;"},
                             {"001_a.sql", "CREATE TABLE a (x);"}};
    assert_int_equal(phev_store_init(db, bad, 2, "test", &created, err, sizeof err), -1);
    assert_non_null(strstr(err, "migration 002_b.sql failed: no such table: nowhere"));
    /* below this program's schema: refused, naming where the migrations came from */
    assert_int_equal(phev_store_init(db, bad + 1, 1, "somewhere", &created, err, sizeof err), -1);
    assert_non_null(strstr(err, "the database is at schema version 1"));
    assert_non_null(strstr(err, "somewhere"));
}

/* ------------------------------------------------------------------------------------------ */
/* Teams, vehicles, prices, cycles, ids, probe                                                */

typedef struct {
    int n;
    int64_t id;
    char name[64], public_id[PHEV_ID_MAX];
    phev_job_status status;
    int cancel_requested, days_done, items_done;
    char body[256];
} seen;

static void on_team(void *ctx, const store_team_row *r) {
    seen *v = ctx;
    v->n++;
    v->id = r->id;
    snprintf(v->name, sizeof v->name, "%s", r->name);
    snprintf(v->public_id, sizeof v->public_id, "%s", r->public_id);
    assert_non_null(r->token_hash);
}

static int64_t make_team(phev_store *s, const char *name, char *pub) {
    unsigned char hash[32];
    memset(hash, name[0], sizeof hash);
    int64_t id = 0;
    char prefix[32];
    snprintf(prefix, sizeof prefix, "phv_%s", name);
    assert_int_equal(store_team_create(s, name, prefix, hash, &id, pub), STORE_OK);
    return id;
}

static void test_teams_and_ids(void **state) {
    (void)state;
    int created;
    phev_store *s = fresh_store(&created);
    char a_pub[PHEV_ID_MAX], b_pub[PHEV_ID_MAX];
    int64_t a = make_team(s, "alpha", a_pub), b = make_team(s, "beta", b_pub);
    unsigned char hash[32] = {0};
    int64_t id;
    char pub[PHEV_ID_MAX];
    assert_int_equal(store_team_create(s, "alpha", "phv_other", hash, &id, pub), STORE_CONFLICT);
    seen v = {0};
    assert_int_equal(store_team_by_prefix(s, "phv_beta", on_team, &v), STORE_OK);
    assert_int_equal(v.id, b);
    assert_string_equal(v.name, "beta");
    assert_int_equal(store_team_by_prefix(s, "phv_none", on_team, &v), STORE_NOT_FOUND);
    memset(&v, 0, sizeof v);
    assert_int_equal(store_team_get(s, a, on_team, &v), STORE_OK);
    assert_string_equal(v.public_id, a_pub);
    memset(&v, 0, sizeof v);
    assert_int_equal(store_team_list(s, INT64_MAX, 10, on_team, &v), STORE_OK);
    assert_int_equal(v.n, 2);
    assert_int_equal(v.id, a); /* newest first: alpha last */
    memset(&v, 0, sizeof v);
    assert_int_equal(store_team_list(s, a, 10, on_team, &v), STORE_OK); /* a page past the end */
    assert_int_equal(v.n, 0);
    assert_int_equal(store_id_lookup(s, PHEV_ID_TEAM, b_pub, &id), STORE_OK);
    assert_int_equal(id, b);
    assert_int_equal(store_id_lookup(s, PHEV_ID_RUN, b_pub, &id), STORE_NOT_FOUND);
    assert_int_equal(store_probe(s), STORE_OK);
    char msg[128];
    assert_int_equal(phev_store_degraded(msg, sizeof msg), 0);
    assert_string_equal(store_last_error(s), "");
}

static void on_object(void *ctx, const store_object_row *r) {
    seen *v = ctx;
    v->n++;
    v->id = r->id;
    snprintf(v->name, sizeof v->name, "%s", r->name);
    snprintf(v->body, sizeof v->body, "%s", r->body ? r->body : "(none)");
}

static void test_library_objects(void **state) {
    (void)state;
    int created;
    phev_store *s = fresh_store(&created);
    char pub[PHEV_ID_MAX];
    int64_t team = make_team(s, "t", pub), other = make_team(s, "u", pub);
    for (int k = 0; k < STORE_N_KINDS; k++) {
        int64_t id;
        char vpub[PHEV_ID_MAX];
        assert_int_equal(
            store_object_create(s, (store_kind)k, team, "one", "{\"x\":1}", "{}", &id, vpub),
            STORE_OK);
        seen v = {0};
        assert_int_equal(store_object_get(s, (store_kind)k, team, id, 1, on_object, &v), STORE_OK);
        assert_string_equal(v.body, "{\"x\":1}");
        assert_int_equal(store_object_get(s, (store_kind)k, team, id, 0, on_object, &v), STORE_OK);
        assert_string_equal(v.body, "(none)");
        /* another team's: not found, never a conflict */
        assert_int_equal(store_object_get(s, (store_kind)k, other, id, 1, on_object, &v),
                         STORE_NOT_FOUND);
        assert_int_equal(store_object_delete(s, (store_kind)k, other, id), STORE_NOT_FOUND);
        memset(&v, 0, sizeof v);
        assert_int_equal(store_object_list(s, (store_kind)k, team, INT64_MAX, 5, on_object, &v),
                         STORE_OK);
        assert_int_equal(v.n, 1);
        assert_int_equal(store_object_delete(s, (store_kind)k, team, id), STORE_OK);
        assert_int_equal(store_object_delete(s, (store_kind)k, team, id), STORE_NOT_FOUND);
    }
}

/* ------------------------------------------------------------------------------------------ */
/* Runs: create, read, change, the lifecycle through claims and batches, days                 */

static void on_run(void *ctx, const store_run_row *r) {
    seen *v = ctx;
    v->n++;
    v->id = r->id;
    v->status = r->status;
    v->cancel_requested = r->cancel_requested;
    v->days_done = r->days_done;
    snprintf(v->name, sizeof v->name, "%s", r->name);
    snprintf(v->body, sizeof v->body, "%s", r->snapshot ? r->snapshot : "(none)");
}

static int64_t make_run(phev_store *s, int64_t team, const char *name, int64_t vehicle,
                        int max_queued, int *rc) {
    const char *tags[] = {"a", "b"};
    store_run_new r = {.team_id = team,
                       .name = name,
                       .strategy = "cdcs",
                       .tags_json = "[\"a\",\"b\"]",
                       .inputs = "{}",
                       .snapshot = "{\"snap\":1}",
                       .tags = tags,
                       .n_tags = 2,
                       .max_days = 10,
                       .vehicle_id = vehicle,
                       .max_queued = max_queued};
    int64_t id = 0;
    char pub[PHEV_ID_MAX];
    *rc = store_run_create(s, &r, &id, pub);
    return id;
}

static phev_job_status run_status(phev_store *s, int64_t team, int64_t id, int *cancel_requested) {
    seen v = {0};
    assert_int_equal(store_run_get(s, team, id, 0, on_run, &v), STORE_OK);
    if (cancel_requested) *cancel_requested = v.cancel_requested;
    return v.status;
}

static void on_day(void *ctx, int day, const char *body, size_t len, const char *profile) {
    seen *v = ctx;
    v->n++;
    v->days_done = day;
    assert_int_equal(strlen(body), len);
    if (profile) snprintf(v->body, sizeof v->body, "%s", profile);
}

static store_batch batch_of(int64_t run, int n, const int *day, const char *const *body,
                            int days_done, phev_job_status status) {
    static const char state[8] = "summary";
    store_batch b = {.run_id = run,
                     .n = n,
                     .day = day,
                     .body = body,
                     .days_done = days_done,
                     .carry = {0.5, 0.1, 0.2},
                     .summary_state = state,
                     .summary_state_len = sizeof state,
                     .summary_json = "{\"days\":1}",
                     .compute_s = 0.25,
                     .status = status};
    return b;
}

static void test_runs(void **state) {
    (void)state;
    int created, rc;
    phev_store *s = fresh_store(&created);
    char pub[PHEV_ID_MAX];
    int64_t team = make_team(s, "t", pub), other = make_team(s, "u", pub);
    int64_t veh;
    assert_int_equal(store_object_create(s, STORE_VEHICLES, team, "v", "{}", "{}", &veh, pub),
                     STORE_OK);
    int64_t r1 = make_run(s, team, "first", veh, 2, &rc);
    assert_int_equal(rc, STORE_OK);
    int64_t r2 = make_run(s, team, "second", 0, 2, &rc);
    assert_int_equal(rc, STORE_OK);
    make_run(s, team, "third", 0, 2, &rc);
    assert_int_equal(rc, STORE_LIMIT); /* two queued: the limit */
    /* reads: the owner's, another team's only when shared; snapshot on request */
    seen v = {0};
    assert_int_equal(store_run_get(s, team, r1, 1, on_run, &v), STORE_OK);
    assert_string_equal(v.body, "{\"snap\":1}");
    assert_int_equal(store_run_get(s, other, r1, 0, on_run, &v), STORE_NOT_FOUND);
    assert_int_equal(store_run_update(s, team, r1, "renamed", 1, -1, NULL, NULL, 0), STORE_OK);
    memset(&v, 0, sizeof v);
    assert_int_equal(store_run_get(s, other, r1, 0, on_run, &v), STORE_OK);
    assert_string_equal(v.name, "renamed");
    int64_t owner = 0;
    assert_int_equal(store_run_owner(s, other, r1, &owner), STORE_OK);
    assert_int_equal(owner, team);
    assert_int_equal(store_run_update(s, other, r1, "x", -1, -1, NULL, NULL, 0), STORE_NOT_FOUND);
    /* lists by status and tag */
    store_run_filter f = {.status = PHEV_STATUS_QUEUED, .tag = "a", .shared = -1, .mine = 1};
    memset(&v, 0, sizeof v);
    assert_int_equal(store_run_list(s, team, &f, INT64_MAX, 10, on_run, &v), STORE_OK);
    assert_int_equal(v.n, 2);
    const char *tags[] = {"c"};
    assert_int_equal(store_run_update(s, team, r2, NULL, -1, -1, "[\"c\"]", tags, 1), STORE_OK);
    memset(&v, 0, sizeof v);
    assert_int_equal(store_run_list(s, team, &f, INT64_MAX, 10, on_run, &v), STORE_OK);
    assert_int_equal(v.n, 1);
    f.status = PHEV_STATUS_DONE;
    memset(&v, 0, sizeof v);
    assert_int_equal(store_run_list(s, team, &f, INT64_MAX, 10, on_run, &v), STORE_OK);
    assert_int_equal(v.n, 0);

    /* a vehicle an active run was made from cannot go */
    assert_int_equal(store_object_delete(s, STORE_VEHICLES, team, veh), STORE_CONFLICT);

    /* queued -> running: the oldest first */
    store_job j;
    assert_int_equal(store_job_claim(s, &j), STORE_OK);
    assert_int_equal(j.kind, STORE_JOB_RUN);
    assert_int_equal(j.run.id, r1);
    assert_string_equal(j.run.snapshot, "{\"snap\":1}");
    assert_int_equal(j.run.days_done, 0);
    assert_false(j.run.has_carry);
    store_job_free(&j);
    assert_int_equal(run_status(s, team, r1, NULL), PHEV_STATUS_RUNNING);

    /* a batch that stays running, then one that ends done */
    const int days[] = {1, 2};
    const char *bodies[] = {"{\"day\":1}", "{\"day\":2}"};
    const char *profiles[] = {"{\"p\":1}", NULL};
    store_batch b = batch_of(r1, 2, days, bodies, 2, PHEV_STATUS_RUNNING);
    b.profile = profiles;
    assert_int_equal(store_commit_batch(s, &b), STORE_OK);
    assert_int_equal(run_status(s, team, r1, NULL), PHEV_STATUS_RUNNING);
    /* a worker's illegal end: running -> running is no end, but queued is (the server stops);
     * a status the lifecycle cannot reach from running is refused before any write */
    store_batch illegal = batch_of(r1, 0, NULL, NULL, 2, PHEV_STATUS_N);
    assert_int_equal(store_commit_batch(s, &illegal), STORE_ERROR);
    memset(&v, 0, sizeof v);
    assert_int_equal(store_days(s, r1, 1, 5, 1, on_day, &v), STORE_OK);
    assert_int_equal(v.n, 2);
    assert_int_equal(v.days_done, 2);
    assert_string_equal(v.body, "{\"p\":1}");
    const int day3[] = {3};
    const char *body3[] = {"{\"day\":3}"};
    b = batch_of(r1, 1, day3, body3, 3, PHEV_STATUS_DONE);
    assert_int_equal(store_commit_batch(s, &b), STORE_OK);
    assert_int_equal(run_status(s, team, r1, NULL), PHEV_STATUS_DONE);
    /* done is final: no more batches, no cancel */
    b = batch_of(r1, 0, NULL, NULL, 3, PHEV_STATUS_RUNNING);
    assert_int_equal(store_commit_batch(s, &b), STORE_NOT_FOUND);
    phev_job_status was;
    assert_int_equal(store_job_cancel(s, PHEV_JOB_RUN, team, r1, &was), STORE_OK);
    assert_int_equal(was, PHEV_STATUS_DONE);
    assert_int_equal(run_status(s, team, r1, NULL), PHEV_STATUS_DONE);
    /* the vehicle is free again */
    assert_int_equal(store_object_delete(s, STORE_VEHICLES, team, veh), STORE_OK);

    /* a claim resumes from the carry; a running run's cancel is a request */
    assert_int_equal(store_job_claim(s, &j), STORE_OK);
    assert_int_equal(j.run.id, r2);
    store_job_free(&j);
    b = batch_of(r2, 1, days, bodies, 1, PHEV_STATUS_QUEUED); /* the server stops */
    assert_int_equal(store_commit_batch(s, &b), STORE_OK);
    assert_int_equal(run_status(s, team, r2, NULL), PHEV_STATUS_QUEUED);
    assert_int_equal(store_job_claim(s, &j), STORE_OK);
    assert_int_equal(j.run.days_done, 1);
    assert_true(j.run.has_carry);
    assert_true(j.run.carry[0] == 0.5 && j.run.carry[2] == 0.2);
    assert_int_equal(j.run.summary_state_len, 8);
    store_job_free(&j);
    assert_int_equal(store_job_cancel(s, PHEV_JOB_RUN, other, r2, &was), STORE_NOT_FOUND);
    assert_int_equal(store_job_cancel(s, PHEV_JOB_RUN, team, r2, &was), STORE_OK);
    assert_int_equal(was, PHEV_STATUS_RUNNING);
    int requested = 0;
    assert_int_equal(run_status(s, team, r2, &requested), PHEV_STATUS_RUNNING);
    assert_int_equal(requested, 1);
    /* nothing left to claim */
    assert_int_equal(store_job_claim(s, &j), STORE_NOT_FOUND);

    /* a crash: running with a cancel request -> cancelled */
    int requeued = -1;
    assert_int_equal(store_recover(s, &requeued), STORE_OK);
    assert_int_equal(requeued, 0);
    assert_int_equal(run_status(s, team, r2, NULL), PHEV_STATUS_CANCELLED);

    /* queued -> cancelled at once; a crash puts a running one back in the queue */
    int64_t r3 = make_run(s, team, "third", 0, 0, &rc), r4 = make_run(s, team, "fourth", 0, 0, &rc);
    assert_int_equal(store_job_cancel(s, PHEV_JOB_RUN, team, r3, &was), STORE_OK);
    assert_int_equal(was, PHEV_STATUS_QUEUED);
    assert_int_equal(run_status(s, team, r3, NULL), PHEV_STATUS_CANCELLED);
    assert_int_equal(store_job_claim(s, &j), STORE_OK);
    assert_int_equal(j.run.id, r4);
    store_job_free(&j);
    assert_int_equal(store_recover(s, &requeued), STORE_OK);
    assert_int_equal(requeued, 1);
    assert_int_equal(run_status(s, team, r4, NULL), PHEV_STATUS_QUEUED);

    store_counts c;
    assert_int_equal(store_counts_get(s, &c), STORE_OK);
    assert_int_equal(c.runs[PHEV_STATUS_DONE], 1);
    assert_int_equal(c.runs[PHEV_STATUS_CANCELLED], 2);
    assert_int_equal(c.runs[PHEV_STATUS_QUEUED], 1);
    assert_int_equal(c.days, 3 + 1);
    assert_int_equal(c.teams, 2);

    /* delete: the owner's only; the days go with it */
    assert_int_equal(store_run_delete(s, other, r1), STORE_NOT_FOUND);
    assert_int_equal(store_run_delete(s, team, r1), STORE_OK);
    memset(&v, 0, sizeof v);
    assert_int_equal(store_days(s, r1, 1, 5, 0, on_day, &v), STORE_OK);
    assert_int_equal(v.n, 0);
    assert_int_equal(store_run_get(s, team, r1, 0, on_run, &v), STORE_NOT_FOUND);
}

/* ------------------------------------------------------------------------------------------ */
/* Banks                                                                                      */

static void on_bank(void *ctx, const store_bank_row *r) {
    seen *v = ctx;
    v->n++;
    v->status = r->status;
    v->cancel_requested = r->cancel_requested;
    snprintf(v->body, sizeof v->body, "%s|%s", r->body ? r->body : "-", r->error ? r->error : "-");
}

static void test_banks(void **state) {
    (void)state;
    int created;
    phev_store *s = fresh_store(&created);
    char pub[PHEV_ID_MAX];
    int64_t team = make_team(s, "t", pub);
    int64_t b1, b2, b3;
    assert_int_equal(store_bank_create(s, team, "one", "{\"p\":1}", 3, &b1, pub), STORE_OK);
    assert_int_equal(store_bank_create(s, team, "two", "{\"p\":2}", 3, &b2, pub), STORE_OK);
    assert_int_equal(store_bank_create(s, team, "three", "{}", 3, &b3, pub), STORE_OK);
    int64_t b4;
    assert_int_equal(store_bank_create(s, team, "four", "{}", 3, &b4, pub), STORE_LIMIT);
    seen v = {0};
    assert_int_equal(store_bank_list(s, team, INT64_MAX, 10, on_bank, &v), STORE_OK);
    assert_int_equal(v.n, 3);
    /* claimed, generated: done with its body */
    store_job j;
    assert_int_equal(store_job_claim(s, &j), STORE_OK);
    assert_int_equal(j.kind, STORE_JOB_BANK);
    assert_int_equal(j.bank_id, b1);
    assert_string_equal(j.bank_params, "{\"p\":1}");
    assert_int_equal(j.bank_cancelled, 0);
    store_job_free(&j);
    /* an end the lifecycle does not allow: refused */
    assert_int_equal(store_bank_finish(s, b1, PHEV_STATUS_RUNNING, NULL, NULL), STORE_ERROR);
    assert_int_equal(store_bank_finish(s, b1, PHEV_STATUS_DONE, "{\"cycles\":[]}", NULL), STORE_OK);
    memset(&v, 0, sizeof v);
    assert_int_equal(store_bank_get(s, team, b1, 1, on_bank, &v), STORE_OK);
    assert_int_equal(v.status, PHEV_STATUS_DONE);
    assert_string_equal(v.body, "{\"cycles\":[]}|-");
    /* a finished bank ends no more */
    assert_int_equal(store_bank_finish(s, b1, PHEV_STATUS_FAILED, NULL, "late"), STORE_NOT_FOUND);
    /* the next one fails with its message */
    assert_int_equal(store_job_claim(s, &j), STORE_OK);
    assert_int_equal(j.bank_id, b2);
    store_job_free(&j);
    assert_int_equal(store_bank_finish(s, b2, PHEV_STATUS_FAILED, NULL, "no cycle"), STORE_OK);
    memset(&v, 0, sizeof v);
    assert_int_equal(store_bank_get(s, team, b2, 1, on_bank, &v), STORE_OK);
    assert_int_equal(v.status, PHEV_STATUS_FAILED);
    assert_string_equal(v.body, "-|no cycle");
    /* running: a cancel is a request the claim of a requeued bank carries */
    assert_int_equal(store_job_claim(s, &j), STORE_OK);
    store_job_free(&j);
    phev_job_status was;
    assert_int_equal(store_job_cancel(s, PHEV_JOB_BANK, team, b3, &was), STORE_OK);
    assert_int_equal(was, PHEV_STATUS_RUNNING);
    assert_int_equal(store_bank_finish(s, b3, PHEV_STATUS_QUEUED, NULL, NULL), STORE_OK);
    assert_int_equal(store_job_claim(s, &j), STORE_OK);
    assert_int_equal(j.bank_id, b3);
    assert_int_equal(j.bank_cancelled, 1);
    store_job_free(&j);
    assert_int_equal(store_bank_finish(s, b3, PHEV_STATUS_CANCELLED, NULL, NULL), STORE_OK);
    assert_int_equal(store_job_cancel(s, PHEV_JOB_BANK, team, b3, &was), STORE_OK);
    assert_int_equal(was, PHEV_STATUS_CANCELLED);
    store_counts c;
    assert_int_equal(store_counts_get(s, &c), STORE_OK);
    assert_int_equal(c.banks[PHEV_STATUS_DONE] + c.banks[PHEV_STATUS_FAILED] +
                         c.banks[PHEV_STATUS_CANCELLED],
                     3);
    /* a bank a queued run uses cannot go */
    store_run_new r = {.team_id = team,
                       .name = "r",
                       .strategy = "cdcs",
                       .tags_json = "[]",
                       .inputs = "{}",
                       .snapshot = "{}",
                       .bank_id = b1};
    int64_t run;
    assert_int_equal(store_run_create(s, &r, &run, pub), STORE_OK);
    assert_int_equal(store_bank_delete(s, team, b1), STORE_CONFLICT);
    assert_int_equal(store_bank_delete(s, team, b2), STORE_OK);
    assert_int_equal(store_bank_get(s, team, b2, 0, on_bank, &v), STORE_NOT_FOUND);
}

/* ------------------------------------------------------------------------------------------ */
/* Sweeps and replacement studies: one table                                                  */

static void on_study(void *ctx, const store_study_row *r) {
    seen *v = ctx;
    v->n++;
    v->id = r->id;
    v->status = r->status;
    v->items_done = r->items_done;
    v->cancel_requested = r->cancel_requested;
    snprintf(v->body, sizeof v->body, "%s", r->bounds ? r->bounds : "-");
}

static void on_study_executor(void *ctx, const store_study_row *r) {
    seen *v = ctx;
    v->n++;
    v->status = r->status;
    snprintf(v->name, sizeof v->name, "%s", phev_executor_name(r->executor));
    snprintf(v->body, sizeof v->body, "%s", r->slurm ? r->slurm : "-");
}

static void on_item(void *ctx, int idx, const char *body, size_t len) {
    seen *v = ctx;
    v->n++;
    v->days_done += idx;
    assert_int_equal(strlen(body), len);
}

static void on_index(void *ctx, int idx) {
    seen *v = ctx;
    v->n++;
    v->days_done += idx;
}

static int commit_items(phev_store *s, store_study_kind kind, int64_t id, int n, const int *idx,
                        const char *bounds, phev_job_status status, int *cancelled) {
    const char *body[] = {"{\"i\":0}", "{\"i\":1}", "{\"i\":2}"};
    store_study_batch b = {.kind = kind,
                           .id = id,
                           .n = n,
                           .idx = idx,
                           .body = body,
                           .bounds = bounds,
                           .compute_s = 0.5,
                           .status = status};
    return store_study_commit(s, &b, cancelled);
}

static void test_studies(void **state) {
    (void)state;
    int created;
    phev_store *s = fresh_store(&created);
    char pub[PHEV_ID_MAX], sweep_pub[PHEV_ID_MAX], study_pub[PHEV_ID_MAX];
    int64_t team = make_team(s, "t", pub);
    int64_t sw, st, id;
    assert_int_equal(store_study_create(s, STORE_REPLACE, team, "study", "{\"s\":2}", "{}", "{}", 2,
                                        PHEV_EXECUTOR_LOCAL, 5, &st, study_pub),
                     STORE_OK);
    assert_int_equal(store_study_create(s, STORE_SWEEP, team, "sweep", "{\"s\":1}", "{}", "{}", 3,
                                        PHEV_EXECUTOR_LOCAL, 1, &sw, sweep_pub),
                     STORE_OK);
    assert_int_equal(store_study_create(s, STORE_SWEEP, team, "more", "{}", "{}", "{}", 3,
                                        PHEV_EXECUTOR_LOCAL, 1, &id, pub),
                     STORE_LIMIT); /* one queued sweep: the limit, whatever the studies */
    /* one table, each kind its own: ids and lists do not cross */
    assert_int_equal(store_id_lookup(s, PHEV_ID_SWEEP, sweep_pub, &id), STORE_OK);
    assert_int_equal(id, sw);
    assert_int_equal(store_id_lookup(s, PHEV_ID_SWEEP, study_pub, &id), STORE_NOT_FOUND);
    assert_int_equal(store_id_lookup(s, PHEV_ID_REPLACE, study_pub, &id), STORE_OK);
    seen v = {0};
    assert_int_equal(store_study_get(s, STORE_SWEEP, team, st, 0, on_study, &v), STORE_NOT_FOUND);
    assert_int_equal(store_study_list(s, STORE_SWEEP, team, INT64_MAX, 10, on_study, &v), STORE_OK);
    assert_int_equal(v.n, 1);
    assert_int_equal(v.id, sw);
    /* sweeps are claimed before studies */
    store_study_claim c;
    assert_int_equal(store_study_claim_next(s, PHEV_EXECUTOR_LOCAL, &c), STORE_OK);
    assert_int_equal(c.kind, STORE_SWEEP);
    assert_int_equal(c.id, sw);
    assert_string_equal(c.snapshot, "{\"s\":1}");
    assert_int_equal(c.items_total, 3);
    store_study_claim_free(&c);
    int cancelled = -1;
    const int first[] = {2, 0};
    assert_int_equal(
        commit_items(s, STORE_SWEEP, sw, 2, first, NULL, PHEV_STATUS_RUNNING, &cancelled),
        STORE_OK);
    assert_int_equal(cancelled, 0);
    memset(&v, 0, sizeof v);
    assert_int_equal(store_study_get(s, STORE_SWEEP, team, sw, 1, on_study, &v), STORE_OK);
    assert_int_equal(v.status, PHEV_STATUS_RUNNING);
    assert_int_equal(v.items_done, 2);
    memset(&v, 0, sizeof v);
    assert_int_equal(store_study_indices(s, sw, on_index, &v), STORE_OK);
    assert_int_equal(v.n, 2);
    assert_int_equal(v.days_done, 2);
    memset(&v, 0, sizeof v);
    assert_int_equal(store_study_item(s, sw, 1, on_item, &v), STORE_NOT_FOUND);
    assert_int_equal(store_study_item(s, sw, 2, on_item, &v), STORE_OK);
    /* the same item twice: a constraint, the batch rolled back */
    assert_int_equal(
        commit_items(s, STORE_SWEEP, sw, 1, first, NULL, PHEV_STATUS_RUNNING, &cancelled),
        STORE_CONFLICT);
    const int last[] = {1};
    assert_int_equal(
        commit_items(s, STORE_SWEEP, sw, 1, last, "[1,2]", PHEV_STATUS_DONE, &cancelled), STORE_OK);
    memset(&v, 0, sizeof v);
    assert_int_equal(store_study_get(s, STORE_SWEEP, team, sw, 0, on_study, &v), STORE_OK);
    assert_int_equal(v.status, PHEV_STATUS_DONE);
    assert_int_equal(v.items_done, 3);
    assert_string_equal(v.body, "[1,2]");
    memset(&v, 0, sizeof v);
    assert_int_equal(store_study_items(s, sw, on_item, &v), STORE_OK);
    assert_int_equal(v.n, 3);
    /* done is final */
    assert_int_equal(
        commit_items(s, STORE_SWEEP, sw, 0, NULL, NULL, PHEV_STATUS_FAILED, &cancelled),
        STORE_NOT_FOUND);
    assert_int_equal(commit_items(s, STORE_SWEEP, sw, 0, NULL, NULL, PHEV_STATUS_N, &cancelled),
                     STORE_ERROR);

    /* the study: a cancel request ends it at its next batch */
    assert_int_equal(store_study_claim_next(s, PHEV_EXECUTOR_LOCAL, &c), STORE_OK);
    assert_int_equal(c.kind, STORE_REPLACE);
    store_study_claim_free(&c);
    phev_job_status was;
    assert_int_equal(store_job_cancel(s, PHEV_JOB_SWEEP, team, st, &was), STORE_NOT_FOUND);
    assert_int_equal(store_job_cancel(s, PHEV_JOB_REPLACE, team, st, &was), STORE_OK);
    assert_int_equal(was, PHEV_STATUS_RUNNING);
    const int one[] = {0};
    assert_int_equal(
        commit_items(s, STORE_REPLACE, st, 1, one, NULL, PHEV_STATUS_RUNNING, &cancelled),
        STORE_OK);
    assert_int_equal(cancelled, 1);
    memset(&v, 0, sizeof v);
    assert_int_equal(store_study_get(s, STORE_REPLACE, team, st, 0, on_study, &v), STORE_OK);
    assert_int_equal(v.status, PHEV_STATUS_CANCELLED);
    assert_int_equal(v.items_done, 1);
    assert_int_equal(store_study_claim_next(s, PHEV_EXECUTOR_LOCAL, &c), STORE_NOT_FOUND);

    /* a crash: a running study goes back to the queue with its items */
    int64_t again;
    assert_int_equal(store_study_create(s, STORE_REPLACE, team, "again", "{}", "{}", "{}", 2,
                                        PHEV_EXECUTOR_LOCAL, 0, &again, pub),
                     STORE_OK);
    assert_int_equal(store_study_claim_next(s, PHEV_EXECUTOR_LOCAL, &c), STORE_OK);
    store_study_claim_free(&c);
    assert_int_equal(
        commit_items(s, STORE_REPLACE, again, 1, one, NULL, PHEV_STATUS_RUNNING, &cancelled),
        STORE_OK);
    int requeued;
    assert_int_equal(store_recover(s, &requeued), STORE_OK);
    assert_int_equal(store_study_claim_next(s, PHEV_EXECUTOR_LOCAL, &c), STORE_OK);
    assert_int_equal(c.id, again);
    assert_int_equal(c.items_done, 1);
    store_study_claim_free(&c);
    /* delete, also while running: the items go with it */
    assert_int_equal(store_study_delete(s, STORE_SWEEP, team, again), STORE_NOT_FOUND);
    assert_int_equal(store_study_delete(s, STORE_REPLACE, team, again), STORE_OK);
    memset(&v, 0, sizeof v);
    assert_int_equal(store_study_items(s, again, on_item, &v), STORE_OK);
    assert_int_equal(v.n, 0);
    assert_int_equal(
        commit_items(s, STORE_REPLACE, again, 0, NULL, NULL, PHEV_STATUS_DONE, &cancelled),
        STORE_NOT_FOUND);
}

/* Issue 16: each executor claims its own studies only; a Slurm study's record survives a crash. */
static void test_study_executors(void **state) {
    (void)state;
    int created = 0;
    phev_store *s = fresh_store(&created);
    char pub[PHEV_ID_MAX], local_pub[PHEV_ID_MAX], slurm_pub[PHEV_ID_MAX];
    int64_t team = make_team(s, "t", pub);
    int64_t local, slurm;
    assert_int_equal(store_study_create(s, STORE_SWEEP, team, "on slurm", "{}", "{}", "{}", 4,
                                        PHEV_EXECUTOR_SLURM, 0, &slurm, slurm_pub),
                     STORE_OK);
    assert_int_equal(store_study_create(s, STORE_SWEEP, team, "local", "{}", "{}", "{}", 4,
                                        PHEV_EXECUTOR_LOCAL, 0, &local, local_pub),
                     STORE_OK);
    store_study_claim c;
    assert_int_equal(store_study_claim_next(s, PHEV_EXECUTOR_LOCAL, &c), STORE_OK);
    assert_int_equal(c.id, local); /* the older Slurm sweep is not the workers' */
    store_study_claim_free(&c);
    assert_int_equal(store_study_claim_next(s, PHEV_EXECUTOR_LOCAL, &c), STORE_NOT_FOUND);
    /* the record can only be written while it runs */
    assert_int_equal(store_study_set_slurm(s, slurm, "{\"spool\":\"/x\"}"), STORE_NOT_FOUND);
    assert_int_equal(store_study_claim_next(s, PHEV_EXECUTOR_SLURM, &c), STORE_OK);
    assert_int_equal(c.id, slurm);
    assert_null(c.slurm);
    assert_string_equal(c.public_id, slurm_pub);
    store_study_claim_free(&c);
    assert_int_equal(store_study_set_slurm(s, slurm, "{\"spool\":\"/x\"}"), STORE_OK);
    seen v = {0};
    assert_int_equal(store_study_get(s, STORE_SWEEP, team, slurm, 0, on_study_executor, &v),
                     STORE_OK);
    assert_string_equal(v.name, "slurm");
    assert_string_equal(v.body, "{\"spool\":\"/x\"}");
    memset(&v, 0, sizeof v);
    assert_int_equal(store_study_get(s, STORE_SWEEP, team, local, 0, on_study_executor, &v),
                     STORE_OK);
    assert_string_equal(v.name, "local");
    assert_string_equal(v.body, "-");
    /* a crash: back in the queue with its spool, claimed again by the Slurm executor only */
    int requeued;
    assert_int_equal(store_recover(s, &requeued), STORE_OK);
    assert_int_equal(requeued, 0); /* runs only */
    assert_int_equal(store_study_claim_next(s, PHEV_EXECUTOR_LOCAL, &c), STORE_OK);
    assert_int_equal(c.id, local);
    store_study_claim_free(&c);
    assert_int_equal(store_study_claim_next(s, PHEV_EXECUTOR_LOCAL, &c), STORE_NOT_FOUND);
    assert_int_equal(store_study_claim_next(s, PHEV_EXECUTOR_SLURM, &c), STORE_OK);
    assert_int_equal(c.id, slurm);
    assert_string_equal(c.slurm, "{\"spool\":\"/x\"}");
    store_study_claim_free(&c);
    /* the executor's look at a study it holds: a cancel request, then its deletion */
    int requested = -1;
    assert_int_equal(store_study_cancel_requested(s, slurm, &requested), STORE_OK);
    assert_int_equal(requested, 0);
    phev_job_status was;
    assert_int_equal(store_job_cancel(s, PHEV_JOB_SWEEP, team, slurm, &was), STORE_OK);
    assert_int_equal(store_study_cancel_requested(s, slurm, &requested), STORE_OK);
    assert_int_equal(requested, 1);
    assert_int_equal(store_study_delete(s, STORE_SWEEP, team, slurm), STORE_OK);
    assert_int_equal(store_study_cancel_requested(s, slurm, &requested), STORE_NOT_FOUND);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_lifecycle_names),
        cmocka_unit_test(test_lifecycle_transitions),
        cmocka_unit_test(test_migrations_from_empty),
        cmocka_unit_test(test_migrations_rules),
        cmocka_unit_test(test_teams_and_ids),
        cmocka_unit_test(test_library_objects),
        cmocka_unit_test(test_runs),
        cmocka_unit_test(test_banks),
        cmocka_unit_test(test_studies),
        cmocka_unit_test(test_study_executors),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
