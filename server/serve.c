#include "serve.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include "auth.h"
#include "bank_cache.h"
#include "context.h"
#include "embedded.h"
#include "http.h"
#include "queue.h"
#include "slurm.h"
#include "store.h"

#define DEFAULT_MAX_BODY (8u << 20)
#define DEFAULT_MAX_QUEUED 100
#define MAX_BODY_LIMIT (1024u << 20)
/* Connections: a browser opens about 6, a script a few; 64 from one address is generous and one
 * client holding them all still leaves the other 960 to everyone else. */
#define DEFAULT_MAX_CONNECTIONS 1024
#define DEFAULT_MAX_CONNECTIONS_PER_IP 64
/* A client sends its headers within a round trip; 10 s covers a slow mobile link. The body
 * timeout is an idle time (no byte in either direction), not a total. */
#define DEFAULT_HEADER_TIMEOUT_S 10
#define DEFAULT_BODY_TIMEOUT_S 60

static int cores(void) {
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n < 1 ? 1 : n > 256 ? 256 : (int)n;
}

static void defaults(phev_config *c) {
    memset(c, 0, sizeof *c);
    c->port = 8080;
    snprintf(c->bind, sizeof c->bind, "127.0.0.1");
    snprintf(c->db, sizeof c->db, "var/phevlife.db");
    c->workers = cores();
    c->http_threads = cores() < 4 ? 4 : cores();
    c->dp_threads_max = cores();
    c->max_body = DEFAULT_MAX_BODY;
    c->max_queued = DEFAULT_MAX_QUEUED;
    c->max_connections = DEFAULT_MAX_CONNECTIONS;
    c->max_connections_per_ip = DEFAULT_MAX_CONNECTIONS_PER_IP;
    c->header_timeout_s = DEFAULT_HEADER_TIMEOUT_S;
    c->body_timeout_s = DEFAULT_BODY_TIMEOUT_S;
    c->executor = PHEV_EXECUTOR_LOCAL;
    c->slurm.max_array = PHEV_SPOOL_DEFAULT_MAX_ARRAY;
    c->slurm.retries = PHEV_SLURM_DEFAULT_RETRIES;
    c->slurm.give_up_s = PHEV_SLURM_EXEC_SUBMIT_GIVE_UP_S;
}

static int bad(const char *opt, const char *msg) {
    fprintf(stderr, "phevlife: %s: %s\n", opt, msg);
    return -1;
}

static int parse_long(const char *v, long min, long max, long *out) {
    char *end;
    errno = 0;
    long x = strtol(v, &end, 10);
    if (!*v || *end || errno || x < min || x > max) return -1;
    *out = x;
    return 0;
}

/* "8388608", "512K", "8M" */
static int parse_size(const char *v, size_t *out) {
    char *end;
    errno = 0;
    unsigned long long x = strtoull(v, &end, 10);
    if (end == v || errno || *v == '-') return -1;
    if (*end == 'K' || *end == 'k')
        x <<= 10, end++;
    else if (*end == 'M' || *end == 'm')
        x <<= 20, end++;
    if (*end || x < 1 || x > MAX_BODY_LIMIT) return -1;
    *out = (size_t)x;
    return 0;
}

static int copy_path(char *dst, size_t n, const char *v, const char *opt) {
    if (strlen(v) >= n || !*v) return bad(opt, "path empty or too long");
    snprintf(dst, n, "%s", v);
    return 0;
}

static int parse_int_opt(const char *opt, const char *v, long min, long max, int *out) {
    long x;
    if (parse_long(v, min, max, &x)) {
        char msg[96];
        snprintf(msg, sizeof msg, "must be an integer from %ld to %ld", min, max);
        return bad(opt, msg);
    }
    *out = (int)x;
    return 0;
}

static void usage(void) {
    printf(
        "usage: phevlife serve [--port 8080] [--bind 127.0.0.1] [--db var/phevlife.db]\n"
        "                      [--workers N] [--admin-token-file FILE] [--max-body 8M]\n"
        "                      [--max-queued 100] [--http-threads N] [--dp-threads-max N]\n"
        "                      [--max-connections 1024] [--max-connections-per-ip 64]\n"
        "                      [--header-timeout 10] [--body-timeout 60]\n"
        "                      [--metrics-token TOKEN] [--root DIR] [--quiet]\n"
        "                      [--executor local|slurm] [--slurm-spool DIR]\n"
        "                      [--slurm-partition P] [--slurm-account A] [--slurm-max-array 1000]\n"
        "                      [--slurm-extra \"SBATCH OPTIONS\"] [--slurm-retries 2]\n"
        "                      [--slurm-give-up 600]\n"
        "Serves the REST API (/api/v1, documented at /api/v1/openapi.json) and the dashboard.\n"
        "With --slurm-spool (a directory the compute nodes share), sweeps and replacement\n"
        "studies may run as Slurm job arrays (\"executor\": \"slurm\" in the request, or every\n"
        "one with --executor slurm); see docs/slurm.md.\n");
}

/* The token is kept for hashing at start-up, and wiped from the command line at once so that
 * ps does not show it to other users for the life of the server. */
static int metrics_token(phev_config *c, char *v) {
    size_t n = strlen(v);
    if (n < PHEV_ADMIN_TOKEN_MIN || n > PHEV_ADMIN_TOKEN_MAX)
        return bad("--metrics-token", "must be 16 to 256 characters");
    snprintf(c->metrics_token, sizeof c->metrics_token, "%s", v);
    memset(v, 'x', n);
    return 0;
}

static int slurm_option(phev_config *c, const char *o, const char *v) {
    phev_error err = {{0}, {0}};
    int rc = 0;
    if (!strcmp(o, "--executor")) {
        if (phev_executor_parse(v, &c->executor)) return bad(o, "must be local or slurm");
    } else if (!strcmp(o, "--slurm-spool")) {
        rc = copy_path(c->slurm.spool_root, sizeof c->slurm.spool_root, v, o);
        c->has_slurm = 1;
    } else if (!strcmp(o, "--slurm-partition") || !strcmp(o, "--slurm-account")) {
        if (phev_slurm_check_name(v, o, &err)) return bad(o, err.message);
        char *dst = o[8] == 'p' ? c->slurm.partition : c->slurm.account;
        snprintf(dst, sizeof c->slurm.partition, "%s", v);
    } else if (!strcmp(o, "--slurm-extra")) {
        if (strlen(v) >= sizeof c->slurm.extra) return bad(o, "at most 1023 bytes");
        snprintf(c->slurm.extra, sizeof c->slurm.extra, "%s", v);
        phev_slurm_config cfg;
        char words[sizeof c->slurm.extra];
        memset(&cfg, 0, sizeof cfg);
        snprintf(words, sizeof words, "%s", v);
        if (phev_slurm_parse_extra(words, &cfg, &err)) return bad(o, err.message);
    } else if (!strcmp(o, "--slurm-max-array")) {
        rc = parse_int_opt(o, v, 1, PHEV_SPOOL_MAX_TASKS, &c->slurm.max_array);
    } else if (!strcmp(o, "--slurm-retries")) {
        rc = parse_int_opt(o, v, 0, PHEV_SLURM_MAX_RETRIES, &c->slurm.retries);
    } else if (!strcmp(o, "--slurm-give-up")) {
        rc = parse_int_opt(o, v, 1, 86400, &c->slurm.give_up_s);
    } else {
        rc = bad(o, "unknown option (see phevlife --help)");
    }
    return rc;
}

/* The Slurm options together: --executor slurm and every --slurm-* option need the spool. */
static int slurm_options_check(const phev_config *c, const char *first_slurm_opt) {
    if (c->has_slurm) return 0;
    if (c->executor == PHEV_EXECUTOR_SLURM)
        return bad("--executor", "slurm needs --slurm-spool DIR, a directory the compute nodes "
                                 "share");
    return first_slurm_opt ? bad(first_slurm_opt, "needs --slurm-spool DIR") : 0;
}

/* 0 to serve, 1 after --help, -1 on a bad option. */
static int parse_options(int argc, char **argv, phev_config *c) {
    defaults(c);
    const char *first_slurm_opt = NULL;
    for (int i = 0; i < argc; i++) {
        const char *o = argv[i];
        if (!strcmp(o, "--help") || !strcmp(o, "-h")) return usage(), 1;
        if (!strcmp(o, "--quiet")) {
            c->quiet = 1;
            continue;
        }
        if (i + 1 >= argc) return bad(o, strncmp(o, "--", 2) ? "unknown option" : "needs a value");
        const char *v = argv[++i];
        int rc;
        if (!strcmp(o, "--port"))
            rc = parse_int_opt(o, v, 0, 65535, &c->port);
        else if (!strcmp(o, "--workers"))
            rc = parse_int_opt(o, v, 1, PHEV_QUEUE_MAX_WORKERS, &c->workers);
        else if (!strcmp(o, "--http-threads"))
            rc = parse_int_opt(o, v, 1, 256, &c->http_threads);
        else if (!strcmp(o, "--dp-threads-max"))
            rc = parse_int_opt(o, v, 1, 64, &c->dp_threads_max);
        else if (!strcmp(o, "--max-queued"))
            rc = parse_int_opt(o, v, 1, 1000000, &c->max_queued);
        else if (!strcmp(o, "--max-connections"))
            rc = parse_int_opt(o, v, 1, 1000000, &c->max_connections);
        else if (!strcmp(o, "--max-connections-per-ip"))
            rc = parse_int_opt(o, v, 1, 1000000, &c->max_connections_per_ip);
        else if (!strcmp(o, "--header-timeout"))
            rc = parse_int_opt(o, v, 1, 3600, &c->header_timeout_s);
        else if (!strcmp(o, "--body-timeout"))
            rc = parse_int_opt(o, v, 1, 86400, &c->body_timeout_s);
        else if (!strcmp(o, "--metrics-token"))
            rc = metrics_token(c, argv[i]);
        else if (!strcmp(o, "--max-body"))
            rc =
                parse_size(v, &c->max_body) ? bad(o, "must be 1 byte to 1024M (K, M suffixes)") : 0;
        else if (!strcmp(o, "--bind"))
            rc = copy_path(c->bind, sizeof c->bind, v, o);
        else if (!strcmp(o, "--db"))
            rc = copy_path(c->db, sizeof c->db, v, o);
        else if (!strcmp(o, "--root"))
            rc = copy_path(c->root, sizeof c->root, v, o);
        else if (!strcmp(o, "--admin-token-file"))
            rc = copy_path(c->admin_token_file, sizeof c->admin_token_file, v, o);
        else if (!strncmp(o, "--slurm-", 8) || !strcmp(o, "--executor"))
            rc = slurm_option(c, o, v);
        else
            rc = bad(o, "unknown option (see phevlife --help)");
        if (rc) return -1;
        if (!strncmp(o, "--slurm-", 8) && strcmp(o, "--slurm-spool") && !first_slurm_opt)
            first_slurm_opt = o;
    }
    return slurm_options_check(c, first_slurm_opt);
}

/* ------------------------------------------------------------------------------------------ */
/* Files                                                                                      */

static int is_dir(const char *p) {
    struct stat st;
    return stat(p, &st) == 0 && S_ISDIR(st.st_mode);
}

/* Without --root the data files are the embedded ones (embedded.h): nothing is read from the
 * current directory or the source tree. */
static int check_root(const phev_config *c) {
    return !c->root[0] || is_dir(c->root) ? 0 : bad("--root", "not a directory");
}

static void dir_of(const char *path, char *out, size_t n) {
    snprintf(out, n, "%s", path);
    char *slash = strrchr(out, '/');
    if (slash)
        *slash = '\0';
    else
        snprintf(out, n, ".");
}

static int mkdirs(const char *dir) {
    char buf[PHEV_PATH_MAX];
    snprintf(buf, sizeof buf, "%s", dir);
    for (char *p = buf + 1; *p; p++) {
        if (*p != '/') continue;
        *p = '\0';
        if (mkdir(buf, 0755) && errno != EEXIST) return -1;
        *p = '/';
    }
    return mkdir(buf, 0755) && errno != EEXIST ? -1 : 0;
}

static char *read_small(const char *path, size_t max, size_t *len) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    char *buf = malloc(max + 1);
    size_t n = buf ? fread(buf, 1, max + 1, f) : 0;
    fclose(f);
    if (!buf || n > max) {
        free(buf);
        return NULL;
    }
    buf[n] = '\0';
    if (len) *len = n;
    return buf;
}

/* A secret next to the database, readable by the owner only (0600 even if it existed). */
static int write_secret(const char *path, const char *text) {
    int fd = open(path, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
    if (fd < 0) return -1;
    size_t n = strlen(text);
    int ok = fchmod(fd, 0600) == 0 && write(fd, text, n) == (ssize_t)n && write(fd, "\n", 1) == 1;
    return close(fd) == 0 && ok ? 0 : -1;
}

static void trim(char *s) {
    size_t n = strlen(s);
    while (n && (s[n - 1] == '\n' || s[n - 1] == '\r' || s[n - 1] == ' ' || s[n - 1] == '\t'))
        s[--n] = '\0';
}

/* ------------------------------------------------------------------------------------------ */
/* Start-up                                                                                   */

/* The admin token: from --admin-token-file, else admin.token next to the database, made on
 * first start. Only its hash stays in memory. */
static int load_admin(phev_server *srv, const char *dbdir) {
    char path[PHEV_PATH_MAX + 32], token[PHEV_ADMIN_TOKEN_MAX + 2];
    int given = srv->cfg.admin_token_file[0] != '\0';
    if (given)
        snprintf(path, sizeof path, "%s", srv->cfg.admin_token_file);
    else
        snprintf(path, sizeof path, "%s/admin.token", dbdir);
    char *text = read_small(path, PHEV_ADMIN_TOKEN_MAX + 2, NULL);
    if (!text && given)
        return fprintf(stderr, "phevlife: --admin-token-file: cannot read '%s'\n", path), -1;
    if (text) {
        snprintf(token, sizeof token, "%s", text);
        free(text);
        trim(token);
    } else if (phev_admin_token_new(token) || write_secret(path, token)) {
        return fprintf(stderr, "phevlife serve: cannot write %s: %s\n", path, strerror(errno)), -1;
    }
    size_t n = strlen(token);
    if (n < PHEV_ADMIN_TOKEN_MIN || n > PHEV_ADMIN_TOKEN_MAX)
        return fprintf(stderr, "phevlife: %s: the admin token must be %d to %d characters\n", path,
                       PHEV_ADMIN_TOKEN_MIN, PHEV_ADMIN_TOKEN_MAX),
               -1;
    phev_sha256(token, n, srv->admin_hash);
    if (srv->cfg.metrics_token[0]) {
        phev_sha256(srv->cfg.metrics_token, strlen(srv->cfg.metrics_token), srv->metrics_hash);
        srv->has_metrics_token = 1;
        memset(srv->cfg.metrics_token, 0, sizeof srv->cfg.metrics_token);
    }
    return 0;
}

/* On a new database, team "default" and its token file; later, the token file if still there. */
static int default_team(int created, const char *dbdir, char token[PHEV_TOKEN_MAX]) {
    char path[PHEV_PATH_MAX + 32];
    snprintf(path, sizeof path, "%s/default.token", dbdir);
    token[0] = '\0';
    if (!created) {
        char *t = read_small(path, PHEV_TOKEN_MAX, NULL);
        if (t) {
            snprintf(token, PHEV_TOKEN_MAX, "%s", t);
            trim(token);
            free(t);
        }
        return 0;
    }
    phev_store *s = phev_store_thread();
    int64_t id;
    char public_id[PHEV_ID_MAX];
    if (!s || phev_auth_new_team(s, "default", token, &id, public_id) != STORE_OK)
        return fprintf(stderr, "phevlife serve: cannot create the default team\n"), -1;
    if (write_secret(path, token))
        return fprintf(stderr, "phevlife serve: cannot write %s: %s\n", path, strerror(errno)), -1;
    return 0;
}

static int load_openapi(phev_server *srv) {
    char path[PHEV_PATH_MAX + 32];
    snprintf(path, sizeof path, "%s%sserver/openapi.json", srv->cfg.root,
             srv->cfg.root[0] ? "/" : "");
    const phev_embedded *emb = srv->cfg.root[0] ? NULL : phev_embedded_find(path);
    if (emb && (srv->openapi = malloc(emb->len + 1))) {
        memcpy(srv->openapi, emb->data, emb->len + 1);
        srv->openapi_len = emb->len;
    } else if (!emb) {
        srv->openapi = read_small(path, 4u << 20, &srv->openapi_len);
    }
    json_error_t e;
    json_t *j = srv->openapi ? json_loadb(srv->openapi, srv->openapi_len, 0, &e) : NULL;
    if (!j) {
        fprintf(stderr, "phevlife serve: %s: %s\n", path,
                srv->openapi ? e.text : "cannot read the OpenAPI document");
        return -1;
    }
    json_decref(j);
    return 0;
}

/* One server per database: a second one would put the first one's running runs back in the
 * queue at its start-up and compute them twice. The lock goes with the process (also on kill -9).
 */
static int lock_database(const char *db) {
    char path[PHEV_PATH_MAX + 8];
    snprintf(path, sizeof path, "%s.lock", db);
    int fd = open(path, O_RDWR | O_CREAT | O_CLOEXEC, 0600);
    if (fd < 0 && (errno == EROFS || errno == EACCES || errno == EPERM))
        return fprintf(stderr,
                       "phevlife serve: the database %s is read-only (cannot open %s: %s): the "
                       "service needs to write it\n",
                       db, path, strerror(errno)),
               -1;
    if (fd < 0)
        return fprintf(stderr, "phevlife serve: cannot open %s: %s\n", path, strerror(errno)), -1;
    if (flock(fd, LOCK_EX | LOCK_NB)) {
        fprintf(stderr, "phevlife serve: %s is in use by another phevlife serve\n", db);
        close(fd);
        return -1;
    }
    return 0; /* fd stays open, and locked, until the process ends */
}

/* The embedded migrations (names without their directory), or those of --root. */
static int migrations_of(const phev_config *c, store_migration **m, int *n, char *source,
                         size_t len, char *err, size_t errlen) {
    if (c->root[0]) {
        snprintf(source, len, "%s/migrations", c->root);
        return store_migrations_read(source, m, n, err, errlen);
    }
    snprintf(source, len, "the migrations built into this phevlife");
    return store_migrations_builtin(m, n, err, errlen);
}

static int open_store(phev_server *srv, int *created) {
    char dbdir[PHEV_PATH_MAX], source[PHEV_PATH_MAX + 16], err[1024];
    dir_of(srv->cfg.db, dbdir, sizeof dbdir);
    if (mkdirs(dbdir))
        return fprintf(stderr, "phevlife serve: cannot create %s: %s\n", dbdir, strerror(errno)),
               -1;
    if (lock_database(srv->cfg.db)) return -1;
    store_migration *m = NULL;
    int n = 0;
    int rc = migrations_of(&srv->cfg, &m, &n, source, sizeof source, err, sizeof err);
    if (!rc) rc = phev_store_init(srv->cfg.db, m, n, source, created, err, sizeof err);
    store_migrations_free(m, n);
    if (rc) return fprintf(stderr, "phevlife serve: %s\n", err), -1;
    int requeued = 0;
    phev_store *s = phev_store_thread();
    if (!s || store_recover(s, &requeued) != STORE_OK)
        return fprintf(stderr, "phevlife serve: cannot recover interrupted runs\n"), -1;
    if (requeued && !srv->cfg.quiet)
        printf("phevlife serve: %d interrupted run(s) resume from their last committed day\n",
               requeued);
    phev_store_watch_wal(); /* this thread's connection lives until the end: the WAL stays */
    return 0;
}

static void announce(const phev_server *srv, const char *token) {
    const char *host = strcmp(srv->cfg.bind, "0.0.0.0") ? srv->cfg.bind : "localhost";
    printf("phevlife serve: listening on http://%s:%d/ (%d workers, database %s)\n", host,
           srv->port, srv->cfg.workers, srv->cfg.db);
    if (token[0])
        printf("phevlife serve: dashboard http://%s:%d/#token=%s\n", host, srv->port, token);
    fflush(stdout);
}

/* SIGINT and SIGTERM are blocked in every thread and taken here by sigwait, so that the stop
 * runs in order on the main thread: no new requests, workers checkpoint, database closed. */
static int wait_for_signal(void) {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    int sig = 0;
    sigwait(&set, &sig);
    return sig;
}

static void block_signals(void) {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &set, NULL);
    signal(SIGPIPE, SIG_IGN);
}

/* Slurm studies of an earlier server stay queued until a server with Slurm takes them up: say
 * so, rather than leave them waiting unexplained. */
static void warn_slurm_waiting(void) {
    int n = 0;
    if (store_studies_waiting(phev_store_thread(), PHEV_EXECUTOR_SLURM, &n) != STORE_OK || !n)
        return;
    fprintf(stderr,
            "phevlife serve: warning: %d Slurm stud%s queued or running: without --slurm-spool "
            "this server does not compute %s; start it with --slurm-spool DIR (the spool root "
            "%s used before) or cancel them\n",
            n, n == 1 ? "y is" : "ies are", n == 1 ? "it" : "them", n == 1 ? "it" : "they");
}

/* The Slurm executor, its spool root made absolute (tasks on other nodes read it). */
static int start_slurm(phev_server *srv) {
    phev_slurm_site *site = &srv->cfg.slurm;
    char abs[PHEV_PATH_MAX];
    errno = 0;
    if (!realpath(site->spool_root, abs) || strlen(abs) >= sizeof site->spool_root)
        return fprintf(stderr, "phevlife: --slurm-spool: '%s': %s\n", site->spool_root,
                       strerror(errno ? errno : ENAMETOOLONG)),
               -1;
    memcpy(site->spool_root, abs, strlen(abs) + 1);
    phev_slurm_exec *x;
    phev_error err = {{0}, {0}};
    if (phev_slurm_exec_start(site, &x, &err))
        return fprintf(stderr, "phevlife: %s: %s\n", err.field, err.message), -1;
    phev_queue_set_slurm(srv->queue, x);
    return 0;
}

static int start(phev_server *srv, struct MHD_Daemon **d) {
    int created = 0;
    char dbdir[PHEV_PATH_MAX], token[PHEV_TOKEN_MAX];
    dir_of(srv->cfg.db, dbdir, sizeof dbdir);
    if (srv->cfg.root[0])
        snprintf(srv->static_dir, sizeof srv->static_dir, "%s/static", srv->cfg.root);
    if (load_openapi(srv) || open_store(srv, &created) || load_admin(srv, dbdir) ||
        default_team(created, dbdir, token))
        return -1;
    if (phev_queue_start(srv->cfg.workers, &srv->queue))
        return fprintf(stderr, "phevlife serve: cannot start the workers\n"), -1;
    if (srv->cfg.has_slurm && start_slurm(srv)) return -1;
    if (!srv->cfg.has_slurm) warn_slurm_waiting();
    if (phev_http_start(srv, d)) return -1;
    announce(srv, token); /* always: tests and scripts read the port from it */
    return 0;
}

int phev_cmd_serve(int argc, char **argv) {
    static phev_server srv;
    memset(&srv, 0, sizeof srv);
    int parsed = parse_options(argc, argv, &srv.cfg);
    if (parsed) return parsed > 0 ? 0 : 2;
    if (check_root(&srv.cfg)) return 2;
    block_signals();
    umask(077); /* the database and the token files are the teams' business only */
    struct MHD_Daemon *d = NULL;
    int rc = start(&srv, &d);
    if (!rc) {
        int sig = wait_for_signal();
        if (!srv.cfg.quiet) {
            printf("phevlife serve: %s: stopping; running runs are checkpointed\n",
                   sig == SIGINT ? "SIGINT" : "SIGTERM");
            fflush(stdout);
        }
    }
    /* new work is refused (503) while the workers checkpoint; then the daemon goes */
    atomic_store(&srv.draining, 1);
    phev_queue_stop(srv.queue);
    phev_http_stop(d);
    phev_queue_free(srv.queue);
    phev_bank_cache_clear();
    phev_store_close_thread();
    free(srv.openapi);
    if (!rc && !srv.cfg.quiet) printf("phevlife serve: stopped\n");
    return rc ? 1 : 0;
}
