#include "http.h"

#include <ctype.h>
#include <microhttpd.h>
#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "auth.h"
#include "buffer.h"
#include "day_json.h"
#include "metrics.h"
#include "routes.h"
#include "store.h"
#include "utf8.h"

/* libmicrohttpd answers by itself (with its own HTML) only what it cannot hand to us: requests
 * whose head does not fit this much memory, and malformed request lines or headers. */
#define MHD_POOL_BYTES (64u << 10)
/* How long a connection refused with the canned 503 may linger, and when it may come back. */
#define REFUSED_TIMEOUT_S 1
#define REFUSED_RETRY_S 2
/* libmicrohttpd's own limits (all connections, and per client address) sit this far above ours,
 * so that the connections we refuse with a 503 can be accepted first; beyond them, it closes new
 * connections without a word (a burst from one address still cannot fill every place). */
#define REFUSE_HEADROOM 64

/* One request's state across the calls MHD makes while the body arrives. */
typedef struct {
    double t0;
    phev_buffer body;
    int too_large;
} request_state;

static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* ------------------------------------------------------------------------------------------ */
/* Replies                                                                                    */

static const char *reason(int status) {
    switch (status) {
    case 200:
        return "OK";
    case 201:
        return "Created";
    case 202:
        return "Accepted";
    case 204:
        return "No Content";
    case 304:
        return "Not Modified";
    case 400:
        return "Bad Request";
    case 401:
        return "Unauthorized";
    case 403:
        return "Forbidden";
    case 404:
        return "Not Found";
    case 405:
        return "Method Not Allowed";
    case 409:
        return "Conflict";
    case 413:
        return "Content Too Large";
    case 414:
        return "URI Too Long";
    case 415:
        return "Unsupported Media Type";
    case 422:
        return "Unprocessable Content";
    case 429:
        return "Too Many Requests";
    case 431:
        return "Request Header Fields Too Large";
    case 500:
        return "Internal Server Error";
    case 501:
        return "Not Implemented";
    case 503:
        return "Service Unavailable";
    default:
        return "Error";
    }
}

static void clear_stream(phev_response *rs) {
    if (rs->stream && rs->stream_free) rs->stream_free(rs->stream_ctx);
    rs->stream = NULL;
    rs->stream_free = NULL;
    rs->stream_ctx = NULL;
}

static void clear_body(phev_response *rs) {
    free(rs->body);
    rs->body = NULL;
    rs->len = 0;
    clear_stream(rs);
}

void phev_reply_raw(phev_response *rs, int status, const char *content_type, char *body,
                    size_t len) {
    clear_body(rs);
    rs->status = status;
    rs->content_type = content_type;
    rs->body = body;
    rs->len = body ? len : 0;
}

void phev_reply_stream(phev_response *rs, int status, const char *content_type,
                       long (*stream)(void *ctx, char *buf, size_t max),
                       void (*stream_free)(void *ctx), void *ctx) {
    phev_reply_raw(rs, status, content_type, NULL, 0);
    rs->stream = stream;
    rs->stream_free = stream_free;
    rs->stream_ctx = ctx;
}

void phev_reply_empty(phev_response *rs, int status) {
    phev_reply_raw(rs, status, NULL, NULL, 0);
}

void phev_reply_json(phev_response *rs, int status, json_t *body) {
    char *text = body ? json_dumps(body, PHEV_JSON_FLAGS) : NULL;
    json_decref(body);
    if (!text) {
        phev_reply_raw(rs, 500, "text/plain", strdup("out of memory"), 13);
        return;
    }
    phev_reply_raw(rs, status, "application/json", text, strlen(text));
}

/* A JSON string of text that may echo a client's bytes or be cut mid-character. */
static json_t *clean_string(const char *text) {
    char buf[1024];
    snprintf(buf, sizeof buf, "%s", text);
    phev_utf8_clean(buf);
    return json_string(buf);
}

static void problem(phev_response *rs, int status, const char *member, const char *where,
                    const char *detail) {
    json_t *p = json_object();
    json_object_set_new(p, "type", json_string("about:blank"));
    json_object_set_new(p, "title", json_string(reason(status)));
    json_object_set_new(p, "status", json_integer(status));
    json_object_set_new(p, "detail", clean_string(detail));
    if (member && where) json_object_set_new(p, member, clean_string(where));
    phev_reply_json(rs, status, p);
    if (rs->status == status) rs->content_type = "application/problem+json";
}

void phev_reply_problem(phev_response *rs, int status, const char *pointer, const char *fmt, ...) {
    char detail[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(detail, sizeof detail, fmt, ap);
    va_end(ap);
    problem(rs, status, "pointer", pointer, detail);
}

void phev_reply_bad_param(phev_response *rs, const char *param, const char *fmt, ...) {
    char detail[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(detail, sizeof detail, fmt, ap);
    va_end(ap);
    problem(rs, 400, "parameter", param, detail);
}

/* The engine names fields by JSON pointer; a field that is not one (a CLI option name) goes into
 * the detail instead, so that "pointer" is always a pointer. */
void phev_reply_invalid(phev_response *rs, const phev_error *err) {
    if (err->field[0] == '/' || err->field[0] == '\0')
        phev_reply_problem(rs, 422, err->field, "%s", err->message);
    else
        phev_reply_problem(rs, 422, NULL, "%s: %s", err->field, err->message);
}

void phev_reply_store_error(phev_response *rs) {
    char why[512];
    if (phev_store_degraded(why, sizeof why))
        phev_reply_problem(rs, 503, NULL, "the database does not take writes: %s; retry later",
                           why);
    else
        phev_reply_problem(rs, 503, NULL, "the database is unavailable; retry shortly");
    phev_add_header(rs, "Retry-After", "1");
}

void phev_reply_unavailable(phev_response *rs, const phev_error *err) {
    if (!err->message[0]) return phev_reply_store_error(rs);
    phev_reply_problem(rs, 503, NULL, "%s", err->message);
    phev_add_header(rs, "Retry-After", "1");
}

int phev_problem_set(phev_problem *p, int status, const char *pointer, const char *fmt, ...) {
    p->status = status;
    snprintf(p->err.field, sizeof p->err.field, "%s", pointer ? pointer : "");
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(p->err.message, sizeof p->err.message, fmt, ap);
    va_end(ap);
    return -1;
}

void phev_reply_problem_of(phev_response *rs, const phev_problem *p) {
    switch (p->status) {
    case 422:
        return phev_reply_invalid(rs, &p->err);
    case 503:
        return phev_reply_unavailable(rs, &p->err);
    case 500:
        return phev_reply_problem(rs, 500, NULL, "%s", p->err.message);
    default:
        return phev_reply_problem(rs, p->status, p->err.field, "%s", p->err.message);
    }
}

void phev_add_header(phev_response *rs, const char *name, const char *value) {
    if (rs->n_headers == PHEV_MAX_HEADERS) return;
    rs->header_name[rs->n_headers] = strdup(name);
    rs->header_value[rs->n_headers] = strdup(value);
    rs->n_headers++;
}

void phev_response_free(phev_response *rs) {
    clear_stream(rs);
    free(rs->body);
    for (int i = 0; i < rs->n_headers; i++) {
        free(rs->header_name[i]);
        free(rs->header_value[i]);
    }
    rs->body = NULL;
    rs->n_headers = 0;
}

/* ------------------------------------------------------------------------------------------ */
/* Requests                                                                                   */

static const char *pair_lookup(const char *const *kv, const char *key, int caseless) {
    for (int i = 0; kv && kv[i] && kv[i + 1]; i += 2)
        if (caseless ? !strcasecmp(kv[i], key) : !strcmp(kv[i], key)) return kv[i + 1];
    return NULL;
}

const char *phev_query(const phev_request *rq, const char *key) {
    if (!rq->conn) return pair_lookup(rq->args, key, 0);
    return MHD_lookup_connection_value(rq->conn, MHD_GET_ARGUMENT_KIND, key);
}

const char *phev_header(const phev_request *rq, const char *name) {
    if (!rq->conn) return pair_lookup(rq->headers, name, 1);
    return MHD_lookup_connection_value(rq->conn, MHD_HEADER_KIND, name);
}

typedef struct {
    int (*fn)(void *ctx, const char *key, const char *value);
    void *ctx;
} each_ctx;

static enum MHD_Result each_value(void *cls, enum MHD_ValueKind kind, const char *key,
                                  const char *value) {
    (void)kind;
    each_ctx *e = cls;
    return e->fn(e->ctx, key ? key : "", value) ? MHD_NO : MHD_YES;
}

void phev_request_each(const phev_request *rq, int kind,
                       int (*fn)(void *ctx, const char *key, const char *value), void *ctx) {
    if (!rq->conn) {
        const char *const *kv = kind ? rq->headers : rq->args;
        for (int i = 0; kv && kv[i] && kv[i + 1]; i += 2)
            if (fn(ctx, kv[i], kv[i + 1])) return;
        return;
    }
    each_ctx e = {fn, ctx};
    MHD_get_connection_values(rq->conn, kind ? MHD_HEADER_KIND : MHD_GET_ARGUMENT_KIND, each_value,
                              &e);
}

static atomic_int g_heavy;

int phev_heavy_try(void) {
    if (atomic_fetch_add(&g_heavy, 1) < PHEV_HEAVY_MAX) return 0;
    atomic_fetch_sub(&g_heavy, 1);
    return -1;
}

int phev_heavy_begin(phev_response *rs, const char *what) {
    if (!phev_heavy_try()) return 0;
    phev_reply_problem(rs, 503, NULL,
                       "%d requests that compute (%s and the like) are running; retry shortly",
                       PHEV_HEAVY_MAX, what);
    phev_add_header(rs, "Retry-After", "1");
    return -1;
}

void phev_heavy_end(void) {
    atomic_fetch_sub(&g_heavy, 1);
}

json_t *phev_body_json(const phev_request *rq, phev_response *rs) {
    if (rq->body_len == 0) {
        phev_reply_problem(rs, 400, "", "the request needs a JSON body");
        return NULL;
    }
    json_error_t e;
    json_t *j = json_loadb(rq->body, rq->body_len, JSON_REJECT_DUPLICATES, &e);
    if (!j)
        phev_reply_problem(rs, 400, NULL, "malformed JSON at line %d, column %d: %s", e.line,
                           e.column, e.text);
    return j;
}

/* "application/json; charset=utf-8" -> "application/json"; *charset the charset parameter's
 * value (unquoted, lower case), "" when there is none. */
static void media_type(const char *header, char *out, size_t n, char *charset, size_t cn) {
    size_t i = 0;
    const char *c = header ? header : "";
    for (; *c && *c != ';'; c++)
        if (!isspace((unsigned char)*c) && i + 1 < n) out[i++] = (char)tolower((unsigned char)*c);
    out[i] = '\0';
    charset[0] = '\0';
    while (*c == ';') {
        c++;
        while (isspace((unsigned char)*c)) c++;
        const char *key = c;
        while (*c && *c != '=' && *c != ';') c++;
        size_t klen = (size_t)(c - key);
        while (klen && isspace((unsigned char)key[klen - 1])) klen--;
        if (*c != '=') continue;
        c++;
        while (isspace((unsigned char)*c)) c++;
        int quoted = *c == '"';
        if (quoted) c++;
        size_t v = 0;
        char value[64];
        for (; *c && (quoted ? *c != '"' : *c != ';'); c++)
            if ((quoted || !isspace((unsigned char)*c)) && v + 1 < sizeof value)
                value[v++] = (char)tolower((unsigned char)*c);
        value[v] = '\0';
        if (quoted && *c == '"') c++;
        while (*c && *c != ';') c++;
        if (klen == 7 && !strncasecmp(key, "charset", 7)) snprintf(charset, cn, "%s", value);
    }
}

static int accepts(phev_body_kind kind, const char *type) {
    if (!strcmp(type, "application/json")) return kind != PHEV_BODY_NONE;
    if (!strcmp(type, "text/csv")) return kind == PHEV_BODY_JSON_OR_CSV;
    return 0;
}

static void unauthorized(phev_response *rs, const char *token) {
    phev_reply_problem(rs, 401, NULL,
                       token ? "unknown token"
                             : "missing bearer token (Authorization: Bearer TOKEN)");
    phev_add_header(rs, "WWW-Authenticate", "Bearer realm=\"phevlife\"");
}

/* Who is calling: 0 when the route's requirement is met, else a 401/403 reply. */
static int authenticate(phev_request *rq, const phev_route *r, phev_response *rs) {
    if (r->auth == PHEV_AUTH_NONE) return 0;
    const char *token = phev_bearer(phev_header(rq, MHD_HTTP_HEADER_AUTHORIZATION));
    if (r->auth == PHEV_AUTH_ADMIN || r->auth == PHEV_AUTH_METRICS) {
        if (phev_auth_admin(token, rq->srv->admin_hash)) return 0;
        if (r->auth == PHEV_AUTH_METRICS && rq->srv->has_metrics_token &&
            phev_auth_admin(token, rq->srv->metrics_hash))
            return 0;
    } else {
        phev_store *s = phev_store_thread();
        if (!s) return phev_reply_store_error(rs), -1;
        if (!phev_auth_team(s, token, &rq->team_id, rq->team_name)) return 0;
        if (phev_auth_admin(token, rq->srv->admin_hash)) {
            phev_reply_problem(rs, 403, NULL,
                               "the admin token only manages teams; use a team "
                               "token (POST /api/v1/teams makes one)");
            return -1;
        }
    }
    unauthorized(rs, token);
    return -1;
}

/* The name of the i-th {parameter} of a route pattern, into out. */
static void param_name(const char *pattern, int i, char *out, size_t n) {
    snprintf(out, n, "path");
    for (const char *p = strchr(pattern, '{'); p; p = strchr(p + 1, '{'))
        if (i-- == 0) {
            const char *end = strchr(p, '}');
            if (end) snprintf(out, n, "%.*s", (int)(end - p - 1), p + 1);
            return;
        }
}

typedef struct {
    char bad[128]; /* the first argument whose key or value is not UTF-8 */
} utf8_scan;

static int check_arg(void *ctx, const char *key, const char *value) {
    utf8_scan *u = ctx;
    if (phev_utf8_valid(key, strlen(key)) && (!value || phev_utf8_valid(value, strlen(value))))
        return 0;
    snprintf(u->bad, sizeof u->bad, "%s", key);
    phev_utf8_clean(u->bad);
    return 1;
}

/* 0 when the path and the query are valid UTF-8, else a 400 naming the parameter. */
static int check_utf8(phev_request *rq, const phev_route *r, phev_response *rs) {
    if (!phev_utf8_valid(rq->path, strlen(rq->path))) {
        char name[64] = "path";
        for (int i = 0; r && i < rq->n_params; i++)
            if (!phev_utf8_valid(rq->params[i], strlen(rq->params[i])))
                param_name(r->pattern, i, name, sizeof name);
        phev_reply_bad_param(rs, name, "the path parameter '%s' is not valid UTF-8", name);
        return -1;
    }
    utf8_scan u = {""};
    phev_request_each(rq, 0, check_arg, &u);
    if (!u.bad[0]) return 0;
    phev_reply_bad_param(rs, u.bad, "the query parameter '%s' is not valid UTF-8", u.bad);
    return -1;
}

typedef struct {
    const phev_route *r;
    int found;
    char unknown[128]; /* the first parameter the route does not take ("" an empty name) */
} query_scan;

static int check_key(void *ctx, const char *key, const char *value) {
    (void)value;
    query_scan *q = ctx;
    if (phev_route_takes(q->r, key)) return 0;
    q->found = 1;
    snprintf(q->unknown, sizeof q->unknown, "%s", key);
    return 1;
}

/* 0 when the route takes every query parameter given (routes.c declares them), else a 400
 * naming the first it does not: a misspelt parameter must not be silently ignored. */
static int check_query(phev_request *rq, const phev_route *r, phev_response *rs) {
    if (!r->query) return 0; /* a fallback: any query */
    query_scan q = {r, 0, ""};
    phev_request_each(rq, 0, check_key, &q);
    if (!q.found) return 0;
    if (!r->query[0])
        phev_reply_bad_param(rs, q.unknown, "unknown query parameter '%s': %s %s takes none",
                             q.unknown, r->method, r->pattern);
    else
        phev_reply_bad_param(rs, q.unknown, "unknown query parameter '%s'; %s %s takes: %s",
                             q.unknown, r->method, r->pattern, r->query);
    return -1;
}

/* While the server stops, only reads are answered: anything that would queue or change work
 * gets 503 (the workers are checkpointing). */
static int refused_while_stopping(const phev_request *rq, phev_response *rs) {
    if (!atomic_load(&rq->srv->draining)) return 0;
    if (!strcmp(rq->method, "GET") || !strcmp(rq->method, "HEAD")) return 0;
    phev_reply_problem(rs, 503, NULL,
                       "the server is stopping (its workers are checkpointing); retry once it "
                       "is back");
    phev_add_header(rs, "Retry-After", "5");
    return -1;
}

/* Route, authenticate, check the body, and run the handler. */
static void dispatch(phev_request *rq, int too_large, phev_response *rs) {
    char scratch[PHEV_HTTP_URL_MAX + 1], allowed[128];
    const phev_route *r = phev_route_match(rq->method, rq->path, rq->params, &rq->n_params, scratch,
                                           sizeof scratch, allowed, sizeof allowed);
    rq->route = phev_route_label(r);
    if (check_utf8(rq, r, rs) || refused_while_stopping(rq, rs)) return;
    if (!r && allowed[0]) {
        phev_reply_problem(rs, 405, NULL, "%s is not allowed here; allowed: %s", rq->method,
                           allowed);
        phev_add_header(rs, MHD_HTTP_HEADER_ALLOW, allowed);
        return;
    }
    if (!r) {
        phev_reply_problem(rs, 404, NULL, "no such endpoint: %s", rq->path);
        return;
    }
    if (authenticate(rq, r, rs) || check_query(rq, r, rs)) return;
    if (too_large) {
        phev_reply_problem(rs, 413, NULL, "the body exceeds the limit of %zu bytes (--max-body)",
                           rq->srv->cfg.max_body);
        return;
    }
    char charset[64];
    media_type(phev_header(rq, MHD_HTTP_HEADER_CONTENT_TYPE), rq->content_type,
               sizeof rq->content_type, charset, sizeof charset);
    if (r->body != PHEV_BODY_NONE && !accepts(r->body, rq->content_type)) {
        phev_reply_problem(rs, 415, NULL, "the body must be %s, got '%s'",
                           r->body == PHEV_BODY_JSON ? "application/json"
                                                     : "application/json or text/csv",
                           rq->content_type[0] ? rq->content_type : "no Content-Type");
        return;
    }
    if (r->body != PHEV_BODY_NONE && charset[0] && strcmp(charset, "utf-8") &&
        strcmp(charset, "utf8")) {
        phev_reply_problem(rs, 415, NULL, "the body's charset must be UTF-8, got '%s'", charset);
        return;
    }
    r->fn(rq, rs);
}

/* ------------------------------------------------------------------------------------------ */
/* Framing: checked once the headers are in, before any body is read                          */

typedef struct {
    int n_length, lengths_differ;
    char first_length[32];
    const char *encoding;
} framing;

static int see_header(void *ctx, const char *key, const char *value) {
    framing *f = ctx;
    if (!strcasecmp(key, MHD_HTTP_HEADER_CONTENT_LENGTH)) {
        if (f->n_length++ == 0)
            snprintf(f->first_length, sizeof f->first_length, "%s", value ? value : "");
        else if (strcmp(f->first_length, value ? value : ""))
            f->lengths_differ = 1;
    } else if (!strcasecmp(key, MHD_HTTP_HEADER_TRANSFER_ENCODING) && !f->encoding) {
        f->encoding = value ? value : "";
    }
    return 0;
}

/* The transfer coding without surrounding blanks is exactly "chunked". */
static int only_chunked(const char *te) {
    while (isspace((unsigned char)*te)) te++;
    size_t n = strlen(te);
    while (n && isspace((unsigned char)te[n - 1])) n--;
    return n == 7 && !strncasecmp(te, "chunked", 7);
}

/* 0, or a reply to send at once instead of reading the body. */
static int check_framing(const phev_request *rq, size_t url_len, size_t header_len,
                         phev_response *rs) {
    framing f = {0, 0, "", NULL};
    phev_request_each(rq, 1, see_header, &f);
    if (header_len > PHEV_HTTP_HEADERS_MAX)
        return phev_reply_problem(rs, 431, NULL, "the request's headers exceed %d bytes",
                                  PHEV_HTTP_HEADERS_MAX),
               -1;
    if (url_len > PHEV_HTTP_URL_MAX)
        return phev_reply_problem(rs, 414, NULL, "the URL exceeds %d bytes", PHEV_HTTP_URL_MAX), -1;
    if (f.lengths_differ)
        return phev_reply_problem(rs, 400, NULL, "two different Content-Length headers"), -1;
    if (f.encoding && f.n_length)
        return phev_reply_problem(rs, 400, NULL,
                                  "Content-Length together with Transfer-Encoding: the body's "
                                  "length is ambiguous"),
               -1;
    if (f.encoding && !only_chunked(f.encoding))
        return phev_reply_problem(rs, 501, NULL,
                                  "the transfer coding '%s' is not supported (only chunked)",
                                  f.encoding),
               -1;
    const char *expect = phev_header(rq, MHD_HTTP_HEADER_EXPECT);
    if (f.n_length && expect && !strcasecmp(expect, "100-continue") &&
        strtoull(f.first_length, NULL, 10) > rq->srv->cfg.max_body)
        return phev_reply_problem(rs, 413, NULL,
                                  "the body would exceed the limit of %zu bytes (--max-body)",
                                  rq->srv->cfg.max_body),
               -1;
    return 0;
}

typedef struct {
    size_t len;
} length_sum;

static int add_length(void *ctx, const char *key, const char *value) {
    length_sum *l = ctx;
    l->len += strlen(key) + (value ? strlen(value) + 1 : 0) + 1;
    return 0;
}

/* A streamed body read whole into rs->body (answers made without a connection). */
static void drain_stream(phev_response *rs) {
    phev_buffer b = {0};
    long n = 1;
    while (n > 0 && !phev_buffer_reserve(&b, 65536)) {
        n = rs->stream(rs->stream_ctx, b.data + b.len, b.cap - b.len - 1);
        if (n > 0) b.len += (size_t)n;
    }
    clear_stream(rs);
    rs->body = b.data;
    rs->len = b.len;
    if (n != 0) phev_reply_problem(rs, 500, NULL, "the streamed answer failed");
}

void phev_http_answer(phev_request *rq, int body_too_large, phev_response *rs) {
    length_sum l = {strlen(rq->path)};
    phev_request_each(rq, 0, add_length, &l);
    if (check_framing(rq, l.len, 0, rs)) return;
    dispatch(rq, body_too_large, rs);
    if (rs->status == 0) phev_reply_problem(rs, 500, NULL, "the handler gave no answer");
    if (rs->stream) drain_stream(rs);
}

/* ------------------------------------------------------------------------------------------ */
/* Connection limits                                                                          */

/* Open connections per client address (IPv4: the daemon binds IPv4 only), in an open-addressed
 * table at least twice the connection limit, so it never fills. */
typedef struct {
    uint32_t addr;
    int count; /* 0: free slot */
} ip_slot;

static pthread_mutex_t g_conn_mu = PTHREAD_MUTEX_INITIALIZER;
static ip_slot *g_ips;
static size_t g_ips_cap; /* a power of two */
static int g_open, g_limit, g_per_ip;

static size_t ip_hash(uint32_t a) {
    uint64_t h = (uint64_t)a * 0x9e3779b97f4a7c15ull;
    return (size_t)(h >> 32) & (g_ips_cap - 1);
}

/* The slot of addr, or the free one where it goes. */
static ip_slot *ip_find(uint32_t addr) {
    for (size_t i = ip_hash(addr);; i = (i + 1) & (g_ips_cap - 1))
        if (!g_ips[i].count || g_ips[i].addr == addr) return &g_ips[i];
}

/* Removes addr's slot when its count reaches 0, moving later entries of its probe run back so
 * that lookups still find them (linear probing deletion). */
static void ip_release(uint32_t addr) {
    ip_slot *s = ip_find(addr);
    if (!s->count || --s->count) return;
    size_t i = (size_t)(s - g_ips);
    for (size_t j = (i + 1) & (g_ips_cap - 1); g_ips[j].count; j = (j + 1) & (g_ips_cap - 1)) {
        size_t home = ip_hash(g_ips[j].addr);
        /* j's entry may move to the hole at i unless its home lies cyclically in (i, j] */
        int stays = i <= j ? (home > i && home <= j) : (home > i || home <= j);
        if (stays) continue;
        g_ips[i] = g_ips[j];
        g_ips[j].count = 0;
        i = j;
    }
}

static int conn_addr(struct MHD_Connection *c, uint32_t *addr) {
    const union MHD_ConnectionInfo *ci =
        MHD_get_connection_info(c, MHD_CONNECTION_INFO_CLIENT_ADDRESS);
    if (!ci || !ci->client_addr || ci->client_addr->sa_family != AF_INET) return -1;
    *addr = ((const struct sockaddr_in *)(const void *)ci->client_addr)->sin_addr.s_addr;
    return 0;
}

#define REFUSED_BODY                                                                               \
    "{\"type\":\"about:blank\",\"title\":\"Service Unavailable\",\"status\":503,"                  \
    "\"detail\":\"too many open connections (--max-connections, --max-connections-per-ip); "       \
    "retry\"}"
#define STR_(x) #x
#define STR(x) STR_(x)
static const char refused_response[] =
    "HTTP/1.1 503 Service Unavailable\r\n"
    "Content-Type: application/problem+json\r\n"
    "Retry-After: " STR(REFUSED_RETRY_S) "\r\n"
                                         "Connection: close\r\n"
                                         "Content-Length: %zu\r\n"
                                         "\r\n" REFUSED_BODY;
static char g_refused[sizeof refused_response + 16];
static size_t g_refused_len;

/* Sent on the raw socket as the connection opens: the client gets its answer at once, before it
 * sent anything. Both directions are then shut, so that libmicrohttpd reads the end of the
 * stream at its next poll and frees the connection at once, whatever the client does (a refused
 * connection that lingered would itself hold a place); the timeout is the fallback. */
static void refuse(struct MHD_Connection *c) {
    const union MHD_ConnectionInfo *ci =
        MHD_get_connection_info(c, MHD_CONNECTION_INFO_CONNECTION_FD);
    if (ci) {
        ssize_t sent = send(ci->connect_fd, g_refused, g_refused_len, MSG_NOSIGNAL | MSG_DONTWAIT);
        (void)sent;
        shutdown(ci->connect_fd, SHUT_RDWR);
    }
    MHD_set_connection_option(c, MHD_CONNECTION_OPTION_TIMEOUT, (unsigned)REFUSED_TIMEOUT_S);
}

/* socket_context: NULL for a connection within the limits (counted), this address for a refused
 * one (not counted: it goes at once). */
static int refused_marker;

static void on_connection(void *cls, struct MHD_Connection *c, void **socket_context,
                          enum MHD_ConnectionNotificationCode code) {
    (void)cls;
    uint32_t addr;
    int has_addr = conn_addr(c, &addr) == 0;
    if (code == MHD_CONNECTION_NOTIFY_CLOSED) {
        if (*socket_context == &refused_marker) return;
        pthread_mutex_lock(&g_conn_mu);
        g_open--;
        if (has_addr) ip_release(addr);
        pthread_mutex_unlock(&g_conn_mu);
        return;
    }
    pthread_mutex_lock(&g_conn_mu);
    ip_slot *s = has_addr ? ip_find(addr) : NULL;
    int over = g_open >= g_limit || (s && s->count >= g_per_ip);
    if (!over) {
        g_open++;
        if (s) {
            s->addr = addr;
            s->count++;
        }
    }
    pthread_mutex_unlock(&g_conn_mu);
    if (over) {
        *socket_context = &refused_marker;
        refuse(c);
    }
}

static int limits_init(const phev_config *cfg) {
    int n = snprintf(g_refused, sizeof g_refused, refused_response, sizeof REFUSED_BODY - 1);
    g_refused_len = n > 0 ? (size_t)n : 0;
    g_limit = cfg->max_connections;
    g_per_ip = cfg->max_connections_per_ip;
    g_ips_cap = 64;
    while (g_ips_cap < 2 * (size_t)(g_limit + REFUSE_HEADROOM)) g_ips_cap *= 2;
    free(g_ips);
    g_ips = calloc(g_ips_cap, sizeof *g_ips);
    g_open = 0;
    return g_ips ? 0 : -1;
}

/* ------------------------------------------------------------------------------------------ */
/* MHD glue                                                                                   */

/* keep_alive_s: the idle time after which the connection is closed (--header-timeout), told to
 * the client so that it does not send its next request on a connection the server is closing. */
typedef struct {
    long (*read)(void *ctx, char *buf, size_t max);
    void (*done)(void *ctx);
    void *ctx;
} stream_glue;

static ssize_t stream_read(void *cls, uint64_t pos, char *buf, size_t max) {
    (void)pos;
    stream_glue *g = cls;
    long n = g->read(g->ctx, buf, max);
    return n > 0    ? (ssize_t)n
           : n == 0 ? MHD_CONTENT_READER_END_OF_STREAM
                    : MHD_CONTENT_READER_END_WITH_ERROR;
}

static void stream_done(void *cls) {
    stream_glue *g = cls;
    if (g->done) g->done(g->ctx);
    free(g);
}

/* A streamed body goes out in chunks of this size (the buffer libmicrohttpd fills). */
#define STREAM_BLOCK (64u << 10)

static struct MHD_Response *stream_response(phev_response *rs) {
    stream_glue *g = malloc(sizeof *g);
    if (!g) return NULL;
    *g = (stream_glue){rs->stream, rs->stream_free, rs->stream_ctx};
    struct MHD_Response *m = MHD_create_response_from_callback(MHD_SIZE_UNKNOWN, STREAM_BLOCK,
                                                               stream_read, g, stream_done);
    if (!m) return free(g), NULL;
    rs->stream = NULL; /* libmicrohttpd frees it now */
    return m;
}

static struct MHD_Response *mhd_response(phev_response *rs, int keep_alive_s) {
    struct MHD_Response *m;
    if (rs->stream) {
        m = stream_response(rs);
    } else if (rs->fd >= 0) {
        m = MHD_create_response_from_fd(rs->fd_len, rs->fd);
        if (!m) close(rs->fd);
    } else if (rs->embedded) {
        m = MHD_create_response_from_buffer(rs->len, (void *)rs->embedded, MHD_RESPMEM_PERSISTENT);
    } else {
        m = MHD_create_response_from_buffer(rs->len, rs->body, MHD_RESPMEM_MUST_FREE);
        if (m) rs->body = NULL;
    }
    if (!m) return NULL;
    if (rs->content_type)
        MHD_add_response_header(m, MHD_HTTP_HEADER_CONTENT_TYPE, rs->content_type);
    int has_cache = 0;
    for (int i = 0; i < rs->n_headers; i++) {
        MHD_add_response_header(m, rs->header_name[i], rs->header_value[i]);
        has_cache |= !strcasecmp(rs->header_name[i], MHD_HTTP_HEADER_CACHE_CONTROL);
    }
    if (!has_cache) MHD_add_response_header(m, MHD_HTTP_HEADER_CACHE_CONTROL, "no-store");
    MHD_add_response_header(m, "X-Content-Type-Options", "nosniff");
    char keep[32];
    snprintf(keep, sizeof keep, "timeout=%d", keep_alive_s);
    MHD_add_response_header(m, MHD_HTTP_HEADER_KEEP_ALIVE, keep);
    return m;
}

static enum MHD_Result send_response(struct MHD_Connection *c, const phev_server *srv,
                                     const char *route, const char *method, double t0,
                                     phev_response *rs) {
    /* counted before the answer leaves, so that a client's next request sees it counted */
    phev_metrics_request(route, method, rs->status, now_s() - t0);
    struct MHD_Response *m = mhd_response(rs, srv->cfg.header_timeout_s);
    enum MHD_Result ok = m ? MHD_queue_response(c, (unsigned)rs->status, m) : MHD_NO;
    if (m) MHD_destroy_response(m);
    phev_response_free(rs);
    return ok;
}

static void request_init(phev_request *rq, phev_server *srv, struct MHD_Connection *c,
                         const char *url, const char *method) {
    memset(rq, 0, sizeof *rq);
    rq->srv = srv;
    rq->conn = c;
    rq->method = method;
    rq->path = url;
    rq->body = "";
    rq->route = "unmatched";
}

static enum MHD_Result respond(struct MHD_Connection *c, phev_server *srv, const char *url,
                               const char *method, request_state *st) {
    phev_request rq;
    request_init(&rq, srv, c, url, method);
    rq.body = st->body.data ? st->body.data : "";
    rq.body_len = st->body.len;
    phev_response rs;
    memset(&rs, 0, sizeof rs);
    rs.fd = -1;
    dispatch(&rq, st->too_large, &rs);
    if (rs.status == 0) phev_reply_problem(&rs, 500, NULL, "the handler gave no answer");
    return send_response(c, srv, rq.route, method, st->t0, &rs);
}

/* Appends a piece of the body; past max_body it only counts, so that the 413 goes out after the
 * client finished sending (answering mid-upload makes many clients report a broken pipe). */
static void take_body(request_state *st, const char *data, size_t n, size_t max) {
    if (st->too_large || st->body.len + n > max) {
        st->too_large = 1;
        phev_buffer_free(&st->body);
        return;
    }
    if (phev_buffer_put(&st->body, data, n)) st->too_large = 1;
}

/* The headers are in: the framing checks, then the longer timeout for the body and the answer.
 * A refusal is answered now, and libmicrohttpd then closes the connection without reading the
 * body (and without sending 100 Continue). */
static enum MHD_Result on_headers(struct MHD_Connection *c, phev_server *srv, const char *url,
                                  const char *method, request_state *st) {
    phev_request rq;
    request_init(&rq, srv, c, url, method);
    const union MHD_ConnectionInfo *hi =
        MHD_get_connection_info(c, MHD_CONNECTION_INFO_REQUEST_HEADER_SIZE);
    length_sum l = {strlen(url)};
    phev_request_each(&rq, 0, add_length, &l);
    phev_response rs;
    memset(&rs, 0, sizeof rs);
    rs.fd = -1;
    if (check_framing(&rq, l.len, hi ? hi->header_size : 0, &rs))
        return send_response(c, srv, "unmatched", method, st->t0, &rs);
    MHD_set_connection_option(c, MHD_CONNECTION_OPTION_TIMEOUT, (unsigned)srv->cfg.body_timeout_s);
    const char *cl =
        MHD_lookup_connection_value(c, MHD_HEADER_KIND, MHD_HTTP_HEADER_CONTENT_LENGTH);
    if (cl && strtoull(cl, NULL, 10) > srv->cfg.max_body) st->too_large = 1;
    return MHD_YES;
}

static enum MHD_Result on_request(void *cls, struct MHD_Connection *c, const char *url,
                                  const char *method, const char *version, const char *upload_data,
                                  size_t *upload_size, void **con_cls) {
    (void)version;
    phev_server *srv = cls;
    request_state *st = *con_cls;
    if (!st) {
        const union MHD_ConnectionInfo *sc =
            MHD_get_connection_info(c, MHD_CONNECTION_INFO_SOCKET_CONTEXT);
        if (sc && sc->socket_context == &refused_marker) return MHD_NO; /* answered already */
        if (!(st = calloc(1, sizeof *st))) return MHD_NO;
        st->t0 = now_s();
        *con_cls = st;
        return on_headers(c, srv, url, method, st);
    }
    if (*upload_size) {
        take_body(st, upload_data, *upload_size, srv->cfg.max_body);
        *upload_size = 0;
        return MHD_YES;
    }
    return respond(c, srv, url, method, st);
}

static void on_completed(void *cls, struct MHD_Connection *c, void **con_cls,
                         enum MHD_RequestTerminationCode toe) {
    const phev_server *srv = cls;
    request_state *st = *con_cls;
    /* back to the short timeout while the connection waits for its next request */
    if (toe == MHD_REQUEST_TERMINATED_COMPLETED_OK)
        MHD_set_connection_option(c, MHD_CONNECTION_OPTION_TIMEOUT,
                                  (unsigned)srv->cfg.header_timeout_s);
    if (!st) return;
    phev_buffer_free(&st->body);
    free(st);
    *con_cls = NULL;
}

/* libmicrohttpd's messages, at most LOG_BURST in any LOG_WINDOW_S seconds: 3000 refused
 * connections must not write 3000 lines. */
#define LOG_BURST 20
#define LOG_WINDOW_S 10

static void on_mhd_log(void *cls, const char *fmt, va_list ap) {
    (void)cls;
    static pthread_mutex_t mu = PTHREAD_MUTEX_INITIALIZER;
    static time_t window;
    static int printed, dropped;
    time_t now = time(NULL);
    pthread_mutex_lock(&mu);
    if (now - window >= LOG_WINDOW_S) {
        if (dropped) fprintf(stderr, "phevlife serve: http: %d more messages dropped\n", dropped);
        window = now;
        printed = dropped = 0;
    }
    int print = printed++ < LOG_BURST;
    dropped += !print;
    if (print) {
        fputs("phevlife serve: http: ", stderr);
        vfprintf(stderr, fmt, ap);
    }
    pthread_mutex_unlock(&mu);
}

/* Open files: every connection takes one; the soft limit (often 1024) goes up to the hard one so
 * that --max-connections and the database fit. */
static int raise_file_limit(int want) {
    struct rlimit rl;
    if (getrlimit(RLIMIT_NOFILE, &rl)) return -1;
    if (rl.rlim_cur < (rlim_t)want && rl.rlim_cur < rl.rlim_max) {
        rl.rlim_cur = rl.rlim_max < (rlim_t)want ? rl.rlim_max : (rlim_t)want;
        setrlimit(RLIMIT_NOFILE, &rl);
        getrlimit(RLIMIT_NOFILE, &rl);
    }
    return (int)(rl.rlim_cur > 1u << 30 ? 1u << 30 : rl.rlim_cur);
}

/* Files the server keeps open besides connections: database connections (one per thread, each
 * with its WAL and shared-memory files), static files being sent, the listening socket. */
#define FILES_RESERVED 256

int phev_http_start(phev_server *srv, struct MHD_Daemon **out) {
    struct sockaddr_in addr;
    memset(&addr, 0, sizeof addr);
    addr.sin_family = AF_INET;
    addr.sin_port = htons((uint16_t)srv->cfg.port);
    if (inet_pton(AF_INET, srv->cfg.bind, &addr.sin_addr) != 1) {
        fprintf(stderr, "phevlife serve: --bind: '%s' is not an IPv4 address\n", srv->cfg.bind);
        return -1;
    }
    int files = raise_file_limit(srv->cfg.max_connections + REFUSE_HEADROOM + FILES_RESERVED);
    int fit = files - REFUSE_HEADROOM - FILES_RESERVED;
    if (fit < 1) {
        fprintf(stderr, "phevlife serve: only %d open files allowed (ulimit -n): too few\n", files);
        return -1;
    }
    if (srv->cfg.max_connections > fit) {
        fprintf(stderr,
                "phevlife serve: --max-connections %d lowered to %d: the open-file limit is %d "
                "(ulimit -n)\n",
                srv->cfg.max_connections, fit, files);
        srv->cfg.max_connections = fit;
    }
    if (limits_init(&srv->cfg)) return -1;
    unsigned flags = MHD_USE_AUTO_INTERNAL_THREAD | MHD_USE_ERROR_LOG;
    /* the backlog holds what arrives while the pool is busy accepting; above the connection
     * limit so that a burst is answered (503) rather than left unanswered in the kernel */
    unsigned backlog = (unsigned)(srv->cfg.max_connections + REFUSE_HEADROOM) * 2;
    struct MHD_Daemon *d = MHD_start_daemon(
        flags, (uint16_t)srv->cfg.port, NULL, NULL, on_request, srv, MHD_OPTION_EXTERNAL_LOGGER,
        on_mhd_log, NULL, MHD_OPTION_SOCK_ADDR, &addr, MHD_OPTION_THREAD_POOL_SIZE,
        (unsigned)srv->cfg.http_threads, MHD_OPTION_CONNECTION_TIMEOUT,
        (unsigned)srv->cfg.header_timeout_s, MHD_OPTION_CONNECTION_LIMIT,
        (unsigned)(srv->cfg.max_connections + REFUSE_HEADROOM), MHD_OPTION_PER_IP_CONNECTION_LIMIT,
        (unsigned)(srv->cfg.max_connections_per_ip + REFUSE_HEADROOM),
        MHD_OPTION_LISTEN_BACKLOG_SIZE, backlog, MHD_OPTION_CONNECTION_MEMORY_LIMIT,
        (size_t)MHD_POOL_BYTES, MHD_OPTION_NOTIFY_CONNECTION, on_connection, NULL,
        MHD_OPTION_NOTIFY_COMPLETED, on_completed, srv, MHD_OPTION_END);
    if (!d) {
        /* the commonest cause, said plainly: another server holds the port */
        int fd = socket(AF_INET, SOCK_STREAM, 0);
        int in_use =
            fd >= 0 && bind(fd, (struct sockaddr *)&addr, sizeof addr) && errno == EADDRINUSE;
        if (fd >= 0) close(fd);
        if (in_use)
            fprintf(stderr,
                    "phevlife serve: --port: %s:%d is already in use (another server?); choose "
                    "another with --port N (make run PORT=N)\n",
                    srv->cfg.bind, srv->cfg.port);
        else
            fprintf(stderr, "phevlife serve: cannot listen on %s:%d\n", srv->cfg.bind,
                    srv->cfg.port);
        return -1;
    }
    const union MHD_DaemonInfo *info = MHD_get_daemon_info(d, MHD_DAEMON_INFO_BIND_PORT);
    srv->port = info ? info->port : srv->cfg.port;
    *out = d;
    return 0;
}

void phev_http_stop(struct MHD_Daemon *d) {
    if (d) MHD_stop_daemon(d);
    free(g_ips);
    g_ips = NULL;
}
