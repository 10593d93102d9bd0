#include "server_fixture.h"

#include <jansson.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "auth.h"
#include "bank_cache.h"
#include "bank_exec.h"
#include "run_exec.h"
#include "store.h"
#include "study_exec.h"

#ifndef FUZZ_ROOT
#error "FUZZ_ROOT (the repository, for migrations/ and static/) must be defined"
#endif

#define ADMIN_TOKEN "fuzz-admin-token-0123456789abcdef"

static phev_server g_srv;
static char g_dir[256], g_db[320], g_pristine[340];
static char g_token[PHEV_TOKEN_MAX];
/* the placeholders and what they stand for now */
static const char *const g_names[] = {"{run}", "{bank}", "{sweep}", "{study}", "{veh}",
                                      "{prc}", "{cyc}",  "{token}", "{admin}"};
#define N_NAMES (sizeof g_names / sizeof g_names[0])
static char g_values[N_NAMES][PHEV_TOKEN_MAX];
static long g_requests;

static void die(const char *what) {
    fprintf(stderr, "fuzz fixture: %s\n", what);
    abort();
}

phev_server *fuzz_server(void) {
    return &g_srv;
}

/* A response as the service must always give one: a status, and a body that is what its type
 * says (a problem document with every member present: issue 15's vanishing detail). */
static void check_response(const phev_response *rs) {
    if (rs->status < 100 || rs->status > 599) die("a response without a valid status");
    if (!rs->content_type || rs->fd >= 0) return;
    int problem = !strcmp(rs->content_type, "application/problem+json");
    if (!problem && strcmp(rs->content_type, "application/json")) return;
    json_error_t e;
    json_t *j = json_loadb(rs->body ? rs->body : "", rs->len, 0, &e);
    if (!j) die("a JSON response that does not parse");
    if (problem && (json_integer_value(json_object_get(j, "status")) != rs->status ||
                    !json_is_string(json_object_get(j, "title")) ||
                    !json_is_string(json_object_get(j, "detail"))))
        die("a problem document without its status, title or detail");
    json_decref(j);
}

static json_t *answer(const char *method, const char *path, const char *const *args,
                      const char *const *headers, const char *body, size_t len, int *status) {
    phev_request rq;
    memset(&rq, 0, sizeof rq);
    rq.srv = &g_srv;
    rq.method = method;
    rq.path = path;
    rq.route = "unmatched";
    rq.args = args;
    rq.headers = headers;
    rq.body = body ? body : "";
    rq.body_len = len;
    phev_response rs;
    memset(&rs, 0, sizeof rs);
    rs.fd = -1;
    phev_http_answer(&rq, len > g_srv.cfg.max_body, &rs);
    check_response(&rs);
    if (rs.fd >= 0) close(rs.fd);
    *status = rs.status;
    json_t *j = rs.body && rs.content_type && !strcmp(rs.content_type, "application/json")
                    ? json_loadb(rs.body, rs.len, 0, NULL)
                    : NULL;
    phev_response_free(&rs);
    return j;
}

static void restore_store(void);

/* A request that deleted, cancelled or changed a resource: the inputs after it would otherwise
 * find it gone (a 404 for every later input that names it, until the next reset). */
static int changes_resources(const char *method, const char *path, int status) {
    if (status < 200 || status > 299) return 0;
    size_t n = strlen(path);
    return !strcmp(method, "DELETE") || !strcmp(method, "PATCH") ||
           (n >= 7 && !strcmp(path + n - 7, "/cancel"));
}

int fuzz_request(const char *method, const char *path, const char *const *args,
                 const char *const *headers, const char *body, size_t body_len) {
    int status;
    json_decref(answer(method, path, args, headers, body, body_len, &status));
    if (changes_resources(method, path, status))
        restore_store();
    else
        fuzz_server_tick();
    return status;
}

/* POSTs a body with the team token; the id of what it made. */
static void make(const char *path, const char *const *args, const char *body, char *id) {
    char auth[PHEV_TOKEN_MAX + 16];
    snprintf(auth, sizeof auth, "Bearer %s", g_token);
    const char *headers[] = {"Authorization", auth, "Content-Type", "application/json", NULL};
    int status;
    json_t *j = answer("POST", path, args, headers, body, strlen(body), &status);
    const char *s = json_string_value(json_object_get(j, "id"));
    if (!s || (status != 201 && status != 202)) die(path);
    snprintf(id, PHEV_TOKEN_MAX, "%s", s);
    json_decref(j);
}

/* What a worker does with the next queued job, here on this thread. */
static void work_one(phev_store *s) {
    static atomic_int cancel, stop;
    phev_exec_control ctl = {&cancel, &stop, NULL, NULL, NULL, NULL, NULL};
    store_job job;
    if (store_job_claim(s, &job) == STORE_OK) {
        if (job.kind == STORE_JOB_BANK)
            phev_bank_exec(s, &job, &ctl);
        else
            phev_run_exec(s, &job.run, &ctl);
        store_job_free(&job);
        return;
    }
    store_study_claim c;
    if (store_study_claim_next(s, PHEV_EXECUTOR_LOCAL, &c) != STORE_OK) die("no job to compute");
    phev_study_exec(s, &c, &ctl);
    store_study_claim_free(&c);
}

static void make_resources(void) {
    phev_store *s = phev_store_thread();
    int64_t team;
    char public_id[PHEV_ID_MAX];
    if (!s || phev_auth_new_team(s, "fuzz", g_token, &team, public_id) != STORE_OK)
        die("cannot make the team");
    const char *none[] = {NULL};
    const char *named[] = {"name", "dear", NULL};
    make("/api/v1/vehicles", none,
         "{\"base\":\"sedan-lfp\",\"name\":\"four\",\"battery\":{\"n_parallel\":4}}", g_values[4]);
    make("/api/v1/prices", named, "{\"h2_per_kg\":9}", g_values[5]);
    make("/api/v1/cycles", none, "{\"name\":\"trip\",\"speed_kmh\":[0,10,20,20,10,0]}",
         g_values[6]);
    make("/api/v1/banks", none,
         "{\"seed_cycle\":\"hwfet\",\"count\":2,\"target_km\":20,\"seed\":3}", g_values[1]);
    work_one(s);
    make("/api/v1/runs", none,
         "{\"vehicle\":\"lsv-leadacid\",\"cycle\":\"nycc\",\"strategy\":\"cdcs\",\"max_days\":3,"
         "\"shared\":true,\"tags\":[\"t\"],\"profile_days\":[2]}",
         g_values[0]);
    work_one(s);
    make("/api/v1/sweeps", none,
         "{\"vehicle\":\"lsv-leadacid\",\"cycle\":\"nycc\",\"dp\":{\"soc_points\":11,\"u_points\":"
         "3},"
         "\"strategies\":[\"cdcs\",\"ddp\"],\"axes\":{\"h2\":[2,4]},\"bounds\":{\"ratio_lo\":50,"
         "\"ratio_hi\":500}}",
         g_values[2]);
    work_one(s);
    make("/api/v1/replace-studies", none,
         "{\"vehicle\":\"lsv-leadacid\",\"cycle\":\"nycc\",\"strategy\":\"cdcs\",\"thresholds\":"
         "[0.9,1],\"horizon_days\":5}",
         g_values[3]);
    work_one(s);
    /* The preset bank is generated once per process, at its first use (seconds under the
     * fuzzer's instrumentation on a busy machine): paid here, not by whichever input asks first,
     * which would read as a hang. */
    phev_error err;
    const phev_bank *preset = phev_bank_cache_preset("hwfet-161", &err);
    if (!preset) die("cannot build the preset bank");
    phev_bank_cache_release(preset);
    snprintf(g_values[7], sizeof g_values[7], "%s", g_token);
    snprintf(g_values[8], sizeof g_values[8], "%s", ADMIN_TOKEN);
}

static void copy_file(const char *from, const char *to) {
    FILE *in = fopen(from, "rb"), *out = in ? fopen(to, "wb") : NULL;
    if (!in || !out) die("cannot copy the store");
    char buf[1 << 16];
    for (size_t n; (n = fread(buf, 1, sizeof buf, in)) > 0;)
        if (fwrite(buf, 1, n, out) != n) die("cannot copy the store");
    if (ferror(in) || fclose(out)) die("cannot copy the store");
    fclose(in);
}

static void unlink_wal(void) {
    static const char *const suffixes[] = {"-wal", "-shm"};
    for (int i = 0; i < 2; i++) {
        char p[400];
        snprintf(p, sizeof p, "%s%s", g_db, suffixes[i]);
        unlink(p);
    }
}

/* The store as make_resources left it, ids and all: copied back after a request that changed a
 * resource and every FUZZ_STORE_RESET_EVERY requests, in a millisecond instead of computing the
 * resources again. The last connection's close has written the WAL into the file. */
static void keep_pristine(void) {
    phev_store_close_thread();
    char wal[400];
    snprintf(wal, sizeof wal, "%s-wal", g_db);
    if (access(wal, F_OK) == 0) die("the store's WAL outlived its last connection");
    copy_file(g_db, g_pristine);
}

static void restore_store(void) {
    phev_store_close_thread();
    unlink_wal();
    copy_file(g_pristine, g_db);
    if (!phev_store_thread()) die("no store connection after the restore");
}

static void open_store(void) {
    char err[1024];
    int created;
    store_migration *m = NULL;
    int n = 0, rc = store_migrations_read(FUZZ_ROOT "/migrations", &m, &n, err, sizeof err);
    if (!rc) rc = phev_store_init(g_db, m, n, FUZZ_ROOT "/migrations", &created, err, sizeof err);
    store_migrations_free(m, n);
    if (rc) die(err);
    if (!phev_store_thread()) die("no store connection");
    make_resources();
    keep_pristine();
}

static void remove_store(void) {
    phev_store_close_thread();
    unlink_wal();
    unlink(g_db);
    unlink(g_pristine);
}

static void at_exit(void) {
    remove_store();
    rmdir(g_dir);
}

void fuzz_server_init(void) {
    if (g_dir[0]) return;
    const char *base = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
    snprintf(g_dir, sizeof g_dir, "%s/phevlife-fuzz-XXXXXX", base);
    if (!mkdtemp(g_dir)) die("cannot make a temporary directory");
    snprintf(g_db, sizeof g_db, "%s/fuzz.db", g_dir);
    snprintf(g_pristine, sizeof g_pristine, "%s/pristine.db", g_dir);
    atexit(at_exit);
    phev_config *c = &g_srv.cfg;
    c->port = 0;
    snprintf(c->bind, sizeof c->bind, "127.0.0.1");
    snprintf(c->db, sizeof c->db, "%s", g_db);
    snprintf(c->root, sizeof c->root, "%s", FUZZ_ROOT);
    c->workers = 1;
    c->http_threads = 1;
    c->dp_threads_max = 2;
    c->max_body = 8u << 20;
    c->max_queued = 0; /* no workers: nothing ever leaves the queue */
    c->max_connections = 1024;
    c->max_connections_per_ip = 64;
    c->header_timeout_s = 10;
    c->body_timeout_s = 60;
    snprintf(g_srv.static_dir, sizeof g_srv.static_dir, "%s/static", FUZZ_ROOT);
    phev_sha256(ADMIN_TOKEN, strlen(ADMIN_TOKEN), g_srv.admin_hash);
    phev_sha256("fuzz-metrics-token-0123456789", 29, g_srv.metrics_hash);
    g_srv.has_metrics_token = 1;
    g_srv.openapi = strdup("{}");
    g_srv.openapi_len = 2;
    open_store();
}

void fuzz_server_tick(void) {
    if (++g_requests % FUZZ_STORE_RESET_EVERY) return;
    restore_store();
}

char *fuzz_expand(const char *text, size_t n, size_t *out_len) {
    size_t cap = n + 1;
    for (size_t i = 0; i < n; i++)
        if (text[i] == '{') cap += PHEV_TOKEN_MAX;
    char *out = malloc(cap);
    if (!out) die("out of memory");
    size_t o = 0;
    for (size_t i = 0; i < n;) {
        size_t k = 0;
        while (k < N_NAMES &&
               (n - i < strlen(g_names[k]) || memcmp(text + i, g_names[k], strlen(g_names[k]))))
            k++;
        if (k < N_NAMES) {
            size_t v = strlen(g_values[k]);
            memcpy(out + o, g_values[k], v);
            o += v;
            i += strlen(g_names[k]);
        } else {
            out[o++] = text[i++];
        }
    }
    out[o] = '\0';
    *out_len = o;
    return out;
}
