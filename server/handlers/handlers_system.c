#include "handlers_system.h"

#include <fcntl.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "bank_json.h"
#include "embedded.h"
#include "cycle_json.h"
#include "metrics.h"
#include "run_json.h"
#include "store.h"
#include "strategy.h"
#include "vehicle_json.h"

#define STATIC_PATH_MAX 512

/* While writes fail, whether they work again is probed with a one-row write, at most once a
 * second over all requests (the workers' retries find out too). */
static int store_writable(phev_store *s, char *why, size_t n) {
    static atomic_long last_probe;
    if (!phev_store_degraded(why, n)) return 1;
    long now = (long)time(NULL), before = atomic_load(&last_probe);
    if (s && now != before && atomic_compare_exchange_strong(&last_probe, &before, now))
        store_probe(s);
    return !phev_store_degraded(why, n);
}

/* Slurm's side, null without it: trouble there does not degrade the service (the studies on
 * Slurm wait, the local work goes on). */
static json_t *slurm_health(const phev_server *srv) {
    phev_slurm_exec *x = phev_queue_slurm(srv->queue);
    if (!x) return json_null();
    char error[256];
    int held = phev_slurm_exec_health(x, error, sizeof error);
    json_t *o = json_object();
    json_object_set_new(o, "spool_root", json_string(phev_slurm_exec_spool_root(x)));
    json_object_set_new(o, "studies", json_integer(held));
    json_object_set_new(o, "error", error[0] ? json_string(error) : json_null());
    return o;
}

void phev_h_healthz(phev_request *rq, phev_response *rs) {
    json_t *o = json_object();
    phev_store *s = phev_store_thread();
    char why[512] = "";
    int db = s != NULL, writable = db && store_writable(s, why, sizeof why);
    int stopping = atomic_load(&rq->srv->draining);
    const char *status = stopping ? "stopping" : db && writable ? "ok" : "degraded";
    json_object_set_new(o, "status", json_string(status));
    json_object_set_new(o, "database", json_boolean(db));
    json_object_set_new(o, "writable", json_boolean(writable));
    json_object_set_new(o, "store_error", why[0] ? json_string(why) : json_null());
    json_object_set_new(o, "workers", json_integer(phev_queue_workers(rq->srv->queue)));
    json_object_set_new(o, "slurm", slurm_health(rq->srv));
    phev_reply_json(rs, strcmp(status, "ok") ? 503 : 200, o);
}

void phev_h_metrics(phev_request *rq, phev_response *rs) {
    size_t len;
    phev_queue *q = rq->srv->queue;
    char *text =
        phev_metrics_render(phev_store_thread(), phev_queue_workers(q), phev_queue_busy(q), &len);
    if (!text) return phev_reply_store_error(rs);
    phev_reply_raw(rs, 200, "text/plain; version=0.0.4; charset=utf-8", text, len);
}

void phev_h_openapi(phev_request *rq, phev_response *rs) {
    char *copy = malloc(rq->srv->openapi_len);
    if (!copy) return phev_reply_problem(rs, 500, NULL, "out of memory");
    memcpy(copy, rq->srv->openapi, rq->srv->openapi_len);
    phev_reply_raw(rs, 200, "application/json", copy, rq->srv->openapi_len);
    phev_add_header(rs, "Cache-Control", "no-cache");
}

/* ------------------------------------------------------------------------------------------ */
/* Presets                                                                                    */

static json_t *vehicle_presets(void) {
    json_t *a = json_array();
    for (const char *const *n = phev_vehicle_preset_names(); *n; n++) {
        phev_vehicle v;
        phev_error err;
        if (phev_vehicle_preset(*n, &v, &err)) continue;
        json_t *o = json_object();
        json_object_set_new(o, "name", json_string(*n));
        json_object_set_new(o, "description", json_string(phev_vehicle_preset_description(*n)));
        json_object_set_new(o, "prices", json_string(phev_vehicle_preset_prices(*n)));
        json_object_set_new(o, "vehicle", phev_vehicle_to_json(&v));
        json_object_set_new(o, "pack_kwh", json_real(phev_battery_energy_kwh(&v.battery)));
        json_array_append_new(a, o);
    }
    return a;
}

static json_t *price_presets(void) {
    static const char *const names[] = {"default", "paper1"};
    static const char *const docs[] = {"thesis papers 2-3 (CAD)", "paper 1: grid at 0.10 /kWh"};
    json_t *a = json_array();
    for (int i = 0; i < 2; i++) {
        phev_prices p = phev_prices_default();
        phev_error err;
        if (phev_prices_load(names[i], &p, &err)) continue;
        json_t *o = json_object();
        json_object_set_new(o, "name", json_string(names[i]));
        json_object_set_new(o, "description", json_string(docs[i]));
        json_object_set_new(o, "prices", phev_prices_to_json(&p));
        json_array_append_new(a, o);
    }
    return a;
}

static json_t *cycle_presets(void) {
    json_t *a = json_array();
    for (const char *const *n = phev_cycle_builtin_names(); *n; n++) {
        phev_cycle c;
        phev_error err;
        if (phev_cycle_builtin(*n, &c, &err)) continue;
        json_t *o = phev_cycle_info_json(&c);
        json_object_set_new(o, "description", json_string(phev_cycle_builtin_description(*n)));
        json_array_append_new(a, o);
        phev_cycle_free(&c);
    }
    return a;
}

/* The presets' parameters, known without generating them: this endpoint needs no token, and
 * generating a bank here would be work of seconds on an HTTP thread. */
static json_t *bank_presets(void) {
    json_t *a = json_array();
    for (const char *const *n = phev_bank_preset_names(); *n; n++) {
        phev_error err;
        phev_bank_params p;
        if (phev_bank_preset_params(*n, &p, &err)) continue;
        json_t *o = json_object();
        json_object_set_new(o, "name", json_string(*n));
        json_object_set_new(o, "seed_cycle", json_string(p.seed_cycle.name));
        json_object_set_new(o, "count", json_integer(p.count));
        json_object_set_new(o, "target_km", json_real(p.target_km));
        json_object_set_new(o, "seed", json_integer((json_int_t)p.seed));
        json_array_append_new(a, o);
        phev_cycle_free(&p.seed_cycle);
    }
    return a;
}

static json_t *strategy_names(void) {
    json_t *a = json_array();
    for (int k = PHEV_STRATEGY_UNMANAGED; k <= PHEV_STRATEGY_DDP_NODEG; k++)
        json_array_append_new(a, json_string(phev_strategy_name((phev_strategy_kind)k)));
    return a;
}

/* Where this server can compute a study, its default first. */
static json_t *executors(const phev_server *srv) {
    json_t *a = json_array();
    phev_executor first = srv->cfg.executor;
    json_array_append_new(a, json_string(phev_executor_name(first)));
    if (phev_queue_has_slurm(srv->queue)) /* --executor slurm needs it too */
        json_array_append_new(
            a, json_string(phev_executor_name(first == PHEV_EXECUTOR_LOCAL ? PHEV_EXECUTOR_SLURM
                                                                           : PHEV_EXECUTOR_LOCAL)));
    return a;
}

void phev_h_presets(phev_request *rq, phev_response *rs) {
    json_t *o = json_object();
    json_object_set_new(o, "executors", executors(rq->srv));
    json_object_set_new(o, "vehicles", vehicle_presets());
    json_object_set_new(o, "prices", price_presets());
    json_object_set_new(o, "cycles", cycle_presets());
    json_object_set_new(o, "banks", bank_presets());
    json_object_set_new(o, "strategies", strategy_names());
    json_object_set_new(o, "vehicle_schema", phev_vehicle_schema_json());
    json_object_set_new(o, "dp_schema", phev_dp_schema_json());
    phev_reply_json(rs, 200, o);
    phev_add_header(rs, "Cache-Control", "public, max-age=300");
}

/* ------------------------------------------------------------------------------------------ */
/* Static files                                                                               */

static const char *content_type_of(const char *path) {
    static const char *const types[][2] = {
        {".html", "text/html; charset=utf-8"},
        {".js", "text/javascript; charset=utf-8"},
        {".mjs", "text/javascript; charset=utf-8"},
        {".css", "text/css; charset=utf-8"},
        {".json", "application/json"},
        {".svg", "image/svg+xml"},
        {".png", "image/png"},
        {".ico", "image/x-icon"},
        {".txt", "text/plain; charset=utf-8"},
        {".map", "application/json"},
        {".woff2", "font/woff2"},
    };
    const char *dot = strrchr(path, '.');
    for (size_t i = 0; dot && i < sizeof types / sizeof types[0]; i++)
        if (!strcmp(dot, types[i][0])) return types[i][1];
    return "application/octet-stream";
}

/* Only plain relative names below the static directory: no "..", no hidden files, no
 * backslashes or control bytes. */
static int safe_path(const char *p) {
    if (strlen(p) >= STATIC_PATH_MAX) return 0;
    for (const char *c = p; *c; c++)
        if ((unsigned char)*c < 0x20 || *c == '\\') return 0;
    for (const char *seg = p; seg;) {
        if (seg[0] == '.') return 0;
        seg = strchr(seg, '/');
        if (seg) seg++;
    }
    return 1;
}

static void not_found(phev_response *rs, const char *path) {
    phev_reply_problem(rs, 404, NULL, "no such file: %s", path);
}

void phev_h_no_endpoint(phev_request *rq, phev_response *rs) {
    phev_reply_problem(rs, 404, NULL, "no such endpoint: %s", rq->path);
}

/* The file's validators: an ETag of its size and version (the modification time of a file, a
 * hash of embedded bytes) and, for a file on disk, its Last-Modified. */
static void validators(phev_response *rs, const char *etag, const char *modified) {
    phev_add_header(rs, "ETag", etag);
    if (modified) phev_add_header(rs, "Last-Modified", modified);
    /* module URLs carry no version: always revalidate (ETag, 304) so that after an upgrade a
     * browser never runs old and new modules together */
    phev_add_header(rs, "Cache-Control", "no-cache");
}

static int not_modified(const phev_request *rq, phev_response *rs, const char *etag) {
    const char *inm = phev_header(rq, "If-None-Match");
    if (!inm || strcmp(inm, etag)) return 0;
    phev_reply_empty(rs, 304);
    return 1;
}

/* FNV-1a: an embedded file's version for its ETag. */
static uint64_t hash_of(const char *p, size_t n) {
    uint64_t h = 1469598103934665603ull;
    for (size_t i = 0; i < n; i++) h = (h ^ (unsigned char)p[i]) * 1099511628211ull;
    return h;
}

/* Whether Accept-Encoding takes gzip: a "gzip" (or "x-gzip", or "*") coding whose q is not 0. */
static int accepts_gzip(const phev_request *rq) {
    const char *h = phev_header(rq, "Accept-Encoding");
    for (const char *p = h; p && *p;) {
        p += strspn(p, " \t,");
        size_t n = strcspn(p, " \t;,");
        int named = (n == 4 && !strncasecmp(p, "gzip", 4)) ||
                    (n == 6 && !strncasecmp(p, "x-gzip", 6)) || (n == 1 && *p == '*');
        const char *end = p + strcspn(p, ",");
        const char *q = memchr(p, ';', (size_t)(end - p));
        double weight = 1.0;
        if (q) {
            q += 1 + strspn(q + 1, " \t");
            if (!strncasecmp(q, "q=", 2)) weight = strtod(q + 2, NULL);
        }
        if (named && weight > 0.0) return 1;
        p = end;
    }
    return 0;
}

/* An embedded file, its gzip form to a client that takes it (a representation of its own: its
 * ETag ends in -gz, and Vary says the answer depends on Accept-Encoding). */
static void embedded_file(phev_request *rq, phev_response *rs, const char *rel) {
    char path[STATIC_PATH_MAX + 16], etag[64];
    snprintf(path, sizeof path, "static/%s", rel);
    const phev_embedded *e = phev_embedded_find(path);
    if (!e) return not_found(rs, rq->path);
    int gz = e->gz && accepts_gzip(rq);
    snprintf(etag, sizeof etag, "\"%llx-%llx%s\"", (unsigned long long)e->len,
             (unsigned long long)hash_of(e->data, e->len), gz ? "-gz" : "");
    if (!not_modified(rq, rs, etag)) {
        rs->status = 200;
        rs->content_type = content_type_of(rel);
        rs->embedded = gz ? e->gz : e->data;
        rs->len = gz ? e->gz_len : e->len;
        if (gz) phev_add_header(rs, "Content-Encoding", "gzip");
    }
    if (e->gz) phev_add_header(rs, "Vary", "Accept-Encoding");
    validators(rs, etag, NULL);
}

void phev_h_static(phev_request *rq, phev_response *rs) {
    const char *rel = rq->path[0] == '/' ? rq->path + 1 : rq->path;
    if (!*rel) rel = "index.html";
    if (!safe_path(rel)) return not_found(rs, rq->path);
    if (!rq->srv->static_dir[0]) return embedded_file(rq, rs, rel);
    char full[PHEV_PATH_MAX + STATIC_PATH_MAX + 2];
    snprintf(full, sizeof full, "%s/%s", rq->srv->static_dir, rel);
    int fd = open(full, O_RDONLY | O_CLOEXEC);
    struct stat st;
    if (fd < 0 || fstat(fd, &st) || !S_ISREG(st.st_mode)) {
        if (fd >= 0) close(fd);
        return not_found(rs, rq->path);
    }
    char etag[64], modified[64];
    snprintf(etag, sizeof etag, "\"%llx-%llx\"", (unsigned long long)st.st_size,
             (unsigned long long)st.st_mtim.tv_sec * 1000000000ull + st.st_mtim.tv_nsec);
    struct tm tm;
    gmtime_r(&st.st_mtim.tv_sec, &tm);
    strftime(modified, sizeof modified, "%a, %d %b %Y %H:%M:%S GMT", &tm);
    if (not_modified(rq, rs, etag)) {
        close(fd);
    } else {
        rs->status = 200;
        rs->content_type = content_type_of(rel);
        rs->fd = fd;
        rs->fd_len = (size_t)st.st_size;
    }
    validators(rs, etag, modified);
}
