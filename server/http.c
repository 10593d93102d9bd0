#include "http.h"

#include <ctype.h>
#include <microhttpd.h>
#include <arpa/inet.h>
#include <netinet/in.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "auth.h"
#include "day_json.h"
#include "handlers_system.h"
#include "metrics.h"
#include "routes.h"
#include "store.h"

#define CONNECTION_TIMEOUT_S 120

/* One request's state across the calls MHD makes while the body arrives. */
typedef struct {
    double t0;
    char *body;
    size_t len, cap;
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
    case 415:
        return "Unsupported Media Type";
    case 422:
        return "Unprocessable Content";
    case 429:
        return "Too Many Requests";
    case 500:
        return "Internal Server Error";
    case 503:
        return "Service Unavailable";
    default:
        return "Error";
    }
}

static void clear_body(phev_response *rs) {
    free(rs->body);
    rs->body = NULL;
    rs->len = 0;
}

void phev_reply_raw(phev_response *rs, int status, const char *content_type, char *body,
                    size_t len) {
    clear_body(rs);
    rs->status = status;
    rs->content_type = content_type;
    rs->body = body;
    rs->len = body ? len : 0;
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

static void problem(phev_response *rs, int status, const char *member, const char *where,
                    const char *detail) {
    json_t *p = json_object();
    json_object_set_new(p, "type", json_string("about:blank"));
    json_object_set_new(p, "title", json_string(reason(status)));
    json_object_set_new(p, "status", json_integer(status));
    json_object_set_new(p, "detail", json_string(detail));
    if (member && where) json_object_set_new(p, member, json_string(where));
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
    phev_reply_problem(rs, 503, NULL, "the database is unavailable; retry shortly");
    phev_add_header(rs, "Retry-After", "1");
}

void phev_add_header(phev_response *rs, const char *name, const char *value) {
    if (rs->n_headers == PHEV_MAX_HEADERS) return;
    rs->header_name[rs->n_headers] = strdup(name);
    rs->header_value[rs->n_headers] = strdup(value);
    rs->n_headers++;
}

/* ------------------------------------------------------------------------------------------ */
/* Requests                                                                                   */

const char *phev_query(const phev_request *rq, const char *key) {
    return MHD_lookup_connection_value(rq->conn, MHD_GET_ARGUMENT_KIND, key);
}

const char *phev_header(const phev_request *rq, const char *name) {
    return MHD_lookup_connection_value(rq->conn, MHD_HEADER_KIND, name);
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

/* "application/json; charset=utf-8" -> "application/json" */
static void media_type(const char *header, char *out, size_t n) {
    size_t i = 0;
    for (const char *c = header ? header : ""; *c && *c != ';' && i + 1 < n; c++)
        if (!isspace((unsigned char)*c)) out[i++] = (char)tolower((unsigned char)*c);
    out[i] = '\0';
}

static int accepts(phev_body_kind kind, const char *type) {
    if (!strcmp(type, "application/json")) return kind != PHEV_BODY_NONE;
    if (!strcmp(type, "text/csv")) return kind == PHEV_BODY_JSON_OR_CSV;
    return 0;
}

/* Who is calling: 0 when the route's requirement is met, else a 401/403 reply. */
static int authenticate(phev_request *rq, const phev_route *r, phev_response *rs) {
    if (r->auth == PHEV_AUTH_NONE) return 0;
    const char *token = phev_bearer(phev_header(rq, MHD_HTTP_HEADER_AUTHORIZATION));
    if (r->auth == PHEV_AUTH_ADMIN) {
        if (phev_auth_admin(token, rq->srv->admin_hash)) return 0;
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
    phev_reply_problem(rs, 401, NULL,
                       token ? "unknown token"
                             : "missing bearer token "
                               "(Authorization: Bearer TOKEN)");
    phev_add_header(rs, "WWW-Authenticate", "Bearer realm=\"phevlife\"");
    return -1;
}

/* Route, authenticate, check the body, and run the handler. */
static void dispatch(phev_request *rq, request_state *st, phev_response *rs) {
    char scratch[2048], allowed[128];
    const phev_route *r = phev_route_match(rq->method, rq->path, rq->params, &rq->n_params, scratch,
                                           sizeof scratch, allowed, sizeof allowed);
    /* the metrics label: a route pattern, never the raw path (its cardinality is unbounded) */
    rq->route = r                                              ? r->pattern
                : strncmp(rq->path, "/api/", 5) && !allowed[0] ? "static"
                                                               : "unmatched";
    if (!r && !allowed[0] && strncmp(rq->path, "/api/", 5)) {
        phev_h_static(rq, rs);
        return;
    }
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
    if (authenticate(rq, r, rs)) return;
    if (st->too_large) {
        phev_reply_problem(rs, 413, NULL, "the body exceeds the limit of %zu bytes (--max-body)",
                           rq->srv->cfg.max_body);
        return;
    }
    media_type(phev_header(rq, MHD_HTTP_HEADER_CONTENT_TYPE), rq->content_type,
               sizeof rq->content_type);
    if (r->body != PHEV_BODY_NONE && !accepts(r->body, rq->content_type)) {
        phev_reply_problem(rs, 415, NULL, "the body must be %s, got '%s'",
                           r->body == PHEV_BODY_JSON ? "application/json"
                                                     : "application/json or text/csv",
                           rq->content_type[0] ? rq->content_type : "no Content-Type");
        return;
    }
    r->fn(rq, rs);
}

/* ------------------------------------------------------------------------------------------ */
/* MHD glue                                                                                   */

static void free_response(phev_response *rs) {
    free(rs->body);
    for (int i = 0; i < rs->n_headers; i++) {
        free(rs->header_name[i]);
        free(rs->header_value[i]);
    }
}

static struct MHD_Response *mhd_response(phev_response *rs) {
    struct MHD_Response *m;
    if (rs->fd >= 0) {
        m = MHD_create_response_from_fd(rs->fd_len, rs->fd);
        if (!m) close(rs->fd);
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
    return m;
}

static enum MHD_Result respond(struct MHD_Connection *c, phev_server *srv, const char *url,
                               const char *method, request_state *st) {
    phev_request rq;
    memset(&rq, 0, sizeof rq);
    rq.srv = srv;
    rq.conn = c;
    rq.method = method;
    rq.path = url;
    rq.body = st->body ? st->body : "";
    rq.body_len = st->len;
    phev_response rs;
    memset(&rs, 0, sizeof rs);
    rs.fd = -1;
    dispatch(&rq, st, &rs);
    if (rs.status == 0) phev_reply_problem(&rs, 500, NULL, "the handler gave no answer");
    /* counted before the answer leaves, so that a client's next request sees it counted */
    phev_metrics_request(rq.route, method, rs.status, now_s() - st->t0);
    struct MHD_Response *m = mhd_response(&rs);
    enum MHD_Result ok = m ? MHD_queue_response(c, (unsigned)rs.status, m) : MHD_NO;
    if (m) MHD_destroy_response(m);
    free_response(&rs);
    return ok;
}

/* Appends a piece of the body; past max_body it only counts, so that the 413 goes out after the
 * client finished sending (answering mid-upload makes many clients report a broken pipe). */
static void take_body(request_state *st, const char *data, size_t n, size_t max) {
    if (st->too_large || st->len + n > max) {
        st->too_large = 1;
        free(st->body);
        st->body = NULL;
        st->len = st->cap = 0;
        return;
    }
    if (st->len + n + 1 > st->cap) {
        size_t cap = st->cap ? st->cap : 4096;
        while (cap < st->len + n + 1) cap *= 2;
        char *grown = realloc(st->body, cap);
        if (!grown) {
            st->too_large = 1;
            return;
        }
        st->body = grown;
        st->cap = cap;
    }
    memcpy(st->body + st->len, data, n);
    st->len += n;
    st->body[st->len] = '\0';
}

static enum MHD_Result on_request(void *cls, struct MHD_Connection *c, const char *url,
                                  const char *method, const char *version, const char *upload_data,
                                  size_t *upload_size, void **con_cls) {
    (void)version;
    phev_server *srv = cls;
    request_state *st = *con_cls;
    if (!st) {
        if (!(st = calloc(1, sizeof *st))) return MHD_NO;
        st->t0 = now_s();
        const char *cl =
            MHD_lookup_connection_value(c, MHD_HEADER_KIND, MHD_HTTP_HEADER_CONTENT_LENGTH);
        if (cl && strtoull(cl, NULL, 10) > srv->cfg.max_body) st->too_large = 1;
        *con_cls = st;
        return MHD_YES;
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
    (void)cls, (void)c, (void)toe;
    request_state *st = *con_cls;
    if (!st) return;
    free(st->body);
    free(st);
    *con_cls = NULL;
}

static void on_mhd_log(void *cls, const char *fmt, va_list ap) {
    (void)cls;
    fputs("phevlife serve: http: ", stderr);
    vfprintf(stderr, fmt, ap);
}

int phev_http_start(phev_server *srv, struct MHD_Daemon **out) {
    struct sockaddr_in addr;
    memset(&addr, 0, sizeof addr);
    addr.sin_family = AF_INET;
    addr.sin_port = htons((uint16_t)srv->cfg.port);
    if (inet_pton(AF_INET, srv->cfg.bind, &addr.sin_addr) != 1) {
        fprintf(stderr, "phevlife serve: --bind: '%s' is not an IPv4 address\n", srv->cfg.bind);
        return -1;
    }
    unsigned flags = MHD_USE_AUTO_INTERNAL_THREAD | MHD_USE_ERROR_LOG;
    struct MHD_Daemon *d =
        MHD_start_daemon(flags, (uint16_t)srv->cfg.port, NULL, NULL, on_request, srv,
                         MHD_OPTION_EXTERNAL_LOGGER, on_mhd_log, NULL, MHD_OPTION_SOCK_ADDR, &addr,
                         MHD_OPTION_THREAD_POOL_SIZE, (unsigned)srv->cfg.http_threads,
                         MHD_OPTION_CONNECTION_TIMEOUT, (unsigned)CONNECTION_TIMEOUT_S,
                         MHD_OPTION_NOTIFY_COMPLETED, on_completed, NULL, MHD_OPTION_END);
    if (!d) {
        fprintf(stderr, "phevlife serve: cannot listen on %s:%d\n", srv->cfg.bind, srv->cfg.port);
        return -1;
    }
    const union MHD_DaemonInfo *info = MHD_get_daemon_info(d, MHD_DAEMON_INFO_BIND_PORT);
    srv->port = info ? info->port : srv->cfg.port;
    *out = d;
    return 0;
}

void phev_http_stop(struct MHD_Daemon *d) {
    if (d) MHD_stop_daemon(d);
}
