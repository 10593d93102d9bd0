/* The HTTP front: a libmicrohttpd daemon (internal polling with a thread pool) that reads each
 * request body up to --max-body, matches the route (routes.h), authenticates, checks the content
 * type and hands a phev_request to the route's handler, which fills a phev_response. Errors are
 * RFC 7807 problem documents (application/problem+json) with "status", "title", "detail" and, for
 * validation errors, the JSON "pointer" of the offending member (or the query "parameter").
 *
 * Before any handler (issue 15): connections beyond --max-connections, or beyond
 * --max-connections-per-ip from one address, get a canned 503 and are closed at once; a client
 * has --header-timeout seconds to send its headers (and between two requests on a connection)
 * and --body-timeout seconds of silence while its body arrives or its answer leaves; the framing
 * is checked when the headers are in (a second, different Content-Length, Content-Length with
 * Transfer-Encoding: 400; a transfer coding other than chunked: 501; a declared body over
 * --max-body with Expect: 100-continue: 413 before the upload; a URL over PHEV_HTTP_URL_MAX:
 * 414; headers over PHEV_HTTP_HEADERS_MAX: 431); invalid UTF-8 in the path or the query is a
 * 400 naming the parameter; a Content-Type charset other than UTF-8 is a 415; and while the
 * server stops, requests that would change anything get 503. */
#ifndef PHEV_HTTP_H
#define PHEV_HTTP_H

#include <jansson.h>
#include <stddef.h>
#include <stdint.h>

#include "context.h"
#include "error.h"

#define PHEV_MAX_PATH_PARAMS 4
#define PHEV_MAX_HEADERS 8
#define PHEV_HTTP_URL_MAX 8192      /* path and query, decoded */
#define PHEV_HTTP_HEADERS_MAX 16384 /* the request line and headers */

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
    /* A request made without a connection (tests, fuzzing: conn NULL) carries its query
     * arguments and headers here: key, value, key, value, ..., NULL. */
    const char *const *args;
    const char *const *headers;
} phev_request;

typedef struct {
    int status; /* 0 until a handler answers */
    char *body; /* malloc'd */
    size_t len;
    const char *content_type;
    int fd; /* a file to send instead of body (static files), -1 if none */
    size_t fd_len;
    const char *embedded; /* with len: bytes of the program to send (embedded.h), or NULL */
    int n_headers;
    char *header_name[PHEV_MAX_HEADERS], *header_value[PHEV_MAX_HEADERS];
    /* A body written while it leaves (long CSV answers, csv.h) instead of body: stream(ctx, buf,
     * max) writes up to max bytes and returns how many, 0 at the end, -1 on an error (the
     * connection is then cut); stream_free(ctx) once the answer is over. */
    long (*stream)(void *ctx, char *buf, size_t max);
    void (*stream_free)(void *ctx);
    void *stream_ctx;
} phev_response;

int phev_http_start(phev_server *srv, struct MHD_Daemon **out);
void phev_http_stop(struct MHD_Daemon *d);

/* The whole answer to a request whose body has been read (body_too_large: it was over
 * --max-body): framing, routing, authentication, checks and the handler; a streamed body is
 * read into `body` (or the answer becomes a 500 if it fails). Free the response with
 * phev_response_free. */
void phev_http_answer(phev_request *rq, int body_too_large, phev_response *rs);
void phev_response_free(phev_response *rs);

/* A query argument (decoded) or a request header (the first of that name), NULL if absent. */
const char *phev_query(const phev_request *rq, const char *key);
const char *phev_header(const phev_request *rq, const char *name);
/* Calls fn for every query argument (kind 0) or header (kind 1), in order; stops when it
 * returns nonzero. */
void phev_request_each(const phev_request *rq, int kind,
                       int (*fn)(void *ctx, const char *key, const char *value), void *ctx);

/* Replies. Each takes ownership of what it is given. */
void phev_reply_json(phev_response *rs, int status, json_t *body);
void phev_reply_raw(phev_response *rs, int status, const char *content_type, char *body,
                    size_t len);
void phev_reply_empty(phev_response *rs, int status);
/* A streamed body (see phev_response.stream); it owns ctx from here on. */
void phev_reply_stream(phev_response *rs, int status, const char *content_type,
                       long (*stream)(void *ctx, char *buf, size_t max),
                       void (*stream_free)(void *ctx), void *ctx);
/* A problem document; `pointer` (a JSON pointer into the body) may be NULL. */
void phev_reply_problem(phev_response *rs, int status, const char *pointer, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
/* A problem naming a query parameter (400). */
void phev_reply_bad_param(phev_response *rs, const char *param, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
/* 422 with the engine's error: its field is the pointer. */
void phev_reply_invalid(phev_response *rs, const phev_error *err);
void phev_reply_store_error(phev_response *rs);
/* 503 for a reader's failure (resolve.h): its message when it has one (the server is busy), else
 * the store's. */
void phev_reply_unavailable(phev_response *rs, const phev_error *err);
void phev_add_header(phev_response *rs, const char *name, const char *value);

/* An error on its way to the client: the status it answers with and what went wrong (the JSON
 * pointer of the offending member, a message), together. 422 a bad or unknown value (the
 * initial status: api/ fills `err` through &p->err), 409 a conflict (a bank not generated yet),
 * 503 the store failed or the server is busy (an empty message: the store's), 500 out of
 * memory or an encoding failure. */
typedef struct {
    int status;
    phev_error err;
} phev_problem;
#define PHEV_PROBLEM_INIT                                                                          \
    {                                                                                              \
        422, {                                                                                     \
            {0}, {                                                                                 \
                0                                                                                  \
            }                                                                                      \
        }                                                                                          \
    }
/* Sets both and returns -1 (as phev_fail does). */
int phev_problem_set(phev_problem *p, int status, const char *pointer, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
/* Its problem document: 422 as phev_reply_invalid, 503 as phev_reply_unavailable, others with
 * the pointer (none for 500). */
void phev_reply_problem_of(phev_response *rs, const phev_problem *p);

/* Work of up to seconds on an HTTP thread (a sweep cell's day recomputed, a bank regenerated
 * into the cache): at most PHEV_HEAVY_MAX at once over all requests, so that a burst cannot take
 * every HTTP thread. 0 when admitted (then call phev_heavy_end), else -1 after a 503 with
 * Retry-After naming `what`. */
#define PHEV_HEAVY_MAX 2
int phev_heavy_begin(phev_response *rs, const char *what);
/* The same without replying: 0 when admitted. */
int phev_heavy_try(void);
void phev_heavy_end(void);

/* The body parsed as JSON (duplicate keys refused); NULL after replying 400. */
json_t *phev_body_json(const phev_request *rq, phev_response *rs);

#endif
