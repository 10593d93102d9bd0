/* The service's routes: method, path pattern ("{name}" matches one segment, a last "{name*}" the
 * rest of the path), who may call it, what body it takes, its handler and the query parameters it
 * takes. The table is the one place that lists every endpoint; the OpenAPI document
 * (server/openapi.json) describes the same set, which the API tests check. Its last entries are
 * the fallbacks, tried only for a path no other pattern matches: the rest of /api/ is no endpoint
 * (404), and any other path is a file of the dashboard (handlers_system.h). */
#ifndef PHEV_ROUTES_H
#define PHEV_ROUTES_H

#include <stddef.h>

#include "http.h"

typedef void (*phev_handler)(phev_request *rq, phev_response *rs);

/* METRICS: the admin token or the --metrics-token. */
typedef enum { PHEV_AUTH_NONE, PHEV_AUTH_TEAM, PHEV_AUTH_ADMIN, PHEV_AUTH_METRICS } phev_auth_kind;
typedef enum { PHEV_BODY_NONE, PHEV_BODY_JSON, PHEV_BODY_JSON_OR_CSV } phev_body_kind;

/* A fallback's method: any. */
#define PHEV_ANY_METHOD "*"

typedef struct {
    const char *method;
    const char *pattern;
    phev_auth_kind auth;
    phev_body_kind body;
    phev_handler fn;
    /* The query parameters it takes, separated by blanks; any other is a 400 naming it
     * (checked for every route before its handler runs). */
    const char *query;
} phev_route;

/* The route's label in the metrics: its pattern, "static" for the dashboard's files, and
 * "unmatched" for no endpoint (or NULL). Never the raw path: its cardinality is unbounded. */
const char *phev_route_label(const phev_route *r);

/* The route of method and path, its parameters pointing into `scratch` (a copy of the path cut
 * into segments). NULL when none: then `allowed` holds the methods the path has ("GET, DELETE",
 * for a 405) or "" (404: a path too long or too deep). HEAD matches GET routes. */
const phev_route *phev_route_match(const char *method, const char *path, const char **params,
                                   int *n_params, char *scratch, size_t scratch_len, char *allowed,
                                   size_t allowed_len);

/* Whether the route takes the query parameter `key`. */
int phev_route_takes(const phev_route *r, const char *key);

#endif
