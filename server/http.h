/* The HTTP front: a libmicrohttpd daemon (internal polling with a thread pool) that reads each
 * request body up to --max-body, matches the route (routes.h), authenticates, checks the content
 * type and hands a phev_request to the route's handler, which fills a phev_response. Errors are
 * RFC 7807 problem documents (application/problem+json) with "status", "title", "detail" and, for
 * validation errors, the JSON "pointer" of the offending member (or the query "parameter"). */
#ifndef PHEV_HTTP_H
#define PHEV_HTTP_H

#include <jansson.h>
#include <stddef.h>
#include <stdint.h>

#include "context.h"
#include "error.h"

#define PHEV_MAX_PATH_PARAMS 4
#define PHEV_MAX_HEADERS 8

struct MHD_Connection;
struct MHD_Daemon;

typedef struct {
    phev_server *srv;
    struct MHD_Connection *conn;
    const char *method, *path, *route;
    const char *params[PHEV_MAX_PATH_PARAMS]; /* the {...} segments of the route, in order */
    int n_params;
    const char *body;
    size_t body_len;
    char content_type[96]; /* media type, lower case, parameters dropped; "" when absent */
    int64_t team_id;       /* the caller's team (team routes) */
    char team_name[64];
} phev_request;

typedef struct {
    int status; /* 0 until a handler answers */
    char *body; /* malloc'd */
    size_t len;
    const char *content_type;
    int fd; /* a file to send instead of body (static files), -1 if none */
    size_t fd_len;
    int n_headers;
    char *header_name[PHEV_MAX_HEADERS], *header_value[PHEV_MAX_HEADERS];
} phev_response;

int phev_http_start(phev_server *srv, struct MHD_Daemon **out);
void phev_http_stop(struct MHD_Daemon *d);

/* A query argument (decoded) or a request header, NULL if absent. */
const char *phev_query(const phev_request *rq, const char *key);
const char *phev_header(const phev_request *rq, const char *name);

/* Replies. Each takes ownership of what it is given. */
void phev_reply_json(phev_response *rs, int status, json_t *body);
void phev_reply_raw(phev_response *rs, int status, const char *content_type, char *body,
                    size_t len);
void phev_reply_empty(phev_response *rs, int status);
/* A problem document; `pointer` (a JSON pointer into the body) may be NULL. */
void phev_reply_problem(phev_response *rs, int status, const char *pointer, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
/* A problem naming a query parameter (400). */
void phev_reply_bad_param(phev_response *rs, const char *param, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
/* 422 with the engine's error: its field is the pointer. */
void phev_reply_invalid(phev_response *rs, const phev_error *err);
void phev_reply_store_error(phev_response *rs);
void phev_add_header(phev_response *rs, const char *name, const char *value);

/* The body parsed as JSON (duplicate keys refused); NULL after replying 400. */
json_t *phev_body_json(const phev_request *rq, phev_response *rs);

#endif
