#include "routes.h"

#include <stdio.h>
#include <string.h>

#include "handlers_banks.h"
#include "handlers_library.h"
#include "handlers_runs.h"
#include "handlers_sweeps.h"
#include "handlers_system.h"
#include "handlers_teams.h"

#define V1 "/api/v1"
#define MAX_SEGMENTS 16
/* the cursor pages of every list (listing.h) */
#define LIST "limit next cursor"

static const phev_route routes[] = {
    {"GET", "/healthz", PHEV_AUTH_NONE, PHEV_BODY_NONE, phev_h_healthz, ""},
    {"GET", "/metrics", PHEV_AUTH_METRICS, PHEV_BODY_NONE, phev_h_metrics, ""},
    {"GET", V1 "/openapi.json", PHEV_AUTH_NONE, PHEV_BODY_NONE, phev_h_openapi, ""},
    {"GET", V1 "/presets", PHEV_AUTH_NONE, PHEV_BODY_NONE, phev_h_presets, ""},
    {"POST", V1 "/teams", PHEV_AUTH_ADMIN, PHEV_BODY_JSON, phev_h_team_create, ""},
    {"GET", V1 "/teams", PHEV_AUTH_ADMIN, PHEV_BODY_NONE, phev_h_team_list, LIST},
    {"GET", V1 "/team", PHEV_AUTH_TEAM, PHEV_BODY_NONE, phev_h_team_self, ""},
    {"POST", V1 "/vehicles", PHEV_AUTH_TEAM, PHEV_BODY_JSON, phev_h_vehicle_create, ""},
    {"GET", V1 "/vehicles", PHEV_AUTH_TEAM, PHEV_BODY_NONE, phev_h_vehicle_list, LIST},
    {"GET", V1 "/vehicles/{id}", PHEV_AUTH_TEAM, PHEV_BODY_NONE, phev_h_vehicle_get, ""},
    {"DELETE", V1 "/vehicles/{id}", PHEV_AUTH_TEAM, PHEV_BODY_NONE, phev_h_vehicle_delete, ""},
    {"POST", V1 "/prices", PHEV_AUTH_TEAM, PHEV_BODY_JSON, phev_h_prices_create, "name"},
    {"GET", V1 "/prices", PHEV_AUTH_TEAM, PHEV_BODY_NONE, phev_h_prices_list, LIST},
    {"GET", V1 "/prices/{id}", PHEV_AUTH_TEAM, PHEV_BODY_NONE, phev_h_prices_get, ""},
    {"DELETE", V1 "/prices/{id}", PHEV_AUTH_TEAM, PHEV_BODY_NONE, phev_h_prices_delete, ""},
    {"POST", V1 "/cycles", PHEV_AUTH_TEAM, PHEV_BODY_JSON_OR_CSV, phev_h_cycle_create, "name"},
    {"GET", V1 "/cycles", PHEV_AUTH_TEAM, PHEV_BODY_NONE, phev_h_cycle_list, LIST},
    {"GET", V1 "/cycles/{id}", PHEV_AUTH_TEAM, PHEV_BODY_NONE, phev_h_cycle_get, "samples"},
    {"DELETE", V1 "/cycles/{id}", PHEV_AUTH_TEAM, PHEV_BODY_NONE, phev_h_cycle_delete, ""},
    {"POST", V1 "/banks", PHEV_AUTH_TEAM, PHEV_BODY_JSON, phev_h_bank_create, ""},
    {"GET", V1 "/banks", PHEV_AUTH_TEAM, PHEV_BODY_NONE, phev_h_bank_list, LIST},
    {"GET", V1 "/banks/{id}", PHEV_AUTH_TEAM, PHEV_BODY_NONE, phev_h_bank_get, "cycles"},
    {"DELETE", V1 "/banks/{id}", PHEV_AUTH_TEAM, PHEV_BODY_NONE, phev_h_bank_delete, ""},
    {"GET", V1 "/banks/{id}/cycles/{index}", PHEV_AUTH_TEAM, PHEV_BODY_NONE, phev_h_bank_cycle,
     "format"},
    {"POST", V1 "/banks/{id}/cancel", PHEV_AUTH_TEAM, PHEV_BODY_NONE, phev_h_bank_cancel, ""},
    {"POST", V1 "/runs", PHEV_AUTH_TEAM, PHEV_BODY_JSON, phev_h_run_create, ""},
    {"GET", V1 "/runs", PHEV_AUTH_TEAM, PHEV_BODY_NONE, phev_h_run_list,
     LIST " status strategy tag shared mine"},
    {"GET", V1 "/runs/{id}", PHEV_AUTH_TEAM, PHEV_BODY_NONE, phev_h_run_get, "snapshot"},
    {"PATCH", V1 "/runs/{id}", PHEV_AUTH_TEAM, PHEV_BODY_JSON, phev_h_run_update, ""},
    {"DELETE", V1 "/runs/{id}", PHEV_AUTH_TEAM, PHEV_BODY_NONE, phev_h_run_delete, ""},
    {"POST", V1 "/runs/{id}/cancel", PHEV_AUTH_TEAM, PHEV_BODY_NONE, phev_h_run_cancel, ""},
    {"GET", V1 "/runs/{id}/days", PHEV_AUTH_TEAM, PHEV_BODY_NONE, phev_h_run_days,
     "from to fields format"},
    {"GET", V1 "/runs/{id}/days/{day}", PHEV_AUTH_TEAM, PHEV_BODY_NONE, phev_h_run_day, "format"},
    {"GET", V1 "/compare", PHEV_AUTH_TEAM, PHEV_BODY_NONE, phev_h_compare, "runs baseline format"},
    {"POST", V1 "/sweeps", PHEV_AUTH_TEAM, PHEV_BODY_JSON, phev_h_sweep_create, ""},
    {"GET", V1 "/sweeps", PHEV_AUTH_TEAM, PHEV_BODY_NONE, phev_h_sweep_list, LIST},
    {"GET", V1 "/sweeps/{id}", PHEV_AUTH_TEAM, PHEV_BODY_NONE, phev_h_sweep_get, ""},
    {"DELETE", V1 "/sweeps/{id}", PHEV_AUTH_TEAM, PHEV_BODY_NONE, phev_h_sweep_delete, ""},
    {"GET", V1 "/sweeps/{id}/cells", PHEV_AUTH_TEAM, PHEV_BODY_NONE, phev_h_sweep_cells, "format"},
    {"GET", V1 "/sweeps/{id}/cells/{index}", PHEV_AUTH_TEAM, PHEV_BODY_NONE, phev_h_sweep_cell,
     "format"},
    {"GET", V1 "/sweeps/{id}/bounds", PHEV_AUTH_TEAM, PHEV_BODY_NONE, phev_h_sweep_bounds, ""},
    {"POST", V1 "/sweeps/{id}/cancel", PHEV_AUTH_TEAM, PHEV_BODY_NONE, phev_h_sweep_cancel, ""},
    {"POST", V1 "/replace-studies", PHEV_AUTH_TEAM, PHEV_BODY_JSON, phev_h_replace_create, ""},
    {"GET", V1 "/replace-studies", PHEV_AUTH_TEAM, PHEV_BODY_NONE, phev_h_replace_list, LIST},
    {"GET", V1 "/replace-studies/{id}", PHEV_AUTH_TEAM, PHEV_BODY_NONE, phev_h_replace_get,
     "format"},
    {"DELETE", V1 "/replace-studies/{id}", PHEV_AUTH_TEAM, PHEV_BODY_NONE, phev_h_replace_delete,
     ""},
    {"POST", V1 "/replace-studies/{id}/cancel", PHEV_AUTH_TEAM, PHEV_BODY_NONE,
     phev_h_replace_cancel, ""},
    /* the fallbacks, not endpoints of the API (outside the OpenAPI document); a NULL query list
     * takes any query (a dashboard file ignores it) */
    {.method = PHEV_ANY_METHOD, .pattern = "/api/{rest*}", .fn = phev_h_no_endpoint},
    {.method = "GET", .pattern = "/{file*}", .fn = phev_h_static},
};
#define N_ROUTES (sizeof routes / sizeof routes[0])

/* Cuts a copy of the path into segments ("/a/b/" -> "a", "b"); -1 if too long or too deep. */
static int split(const char *path, char *scratch, size_t len, char **seg, int *n) {
    if (strlen(path) >= len) return -1;
    strcpy(scratch, path);
    *n = 0;
    for (char *p = scratch; *p;) {
        while (*p == '/') *p++ = '\0';
        if (!*p) break;
        if (*n == MAX_SEGMENTS) return -1;
        seg[(*n)++] = p;
        while (*p && *p != '/') p++;
    }
    return 0;
}

/* A pattern ending in "{name*}": the rest of the path, any number of segments. */
static int is_fallback(const phev_route *r) {
    return strstr(r->pattern, "*}") != NULL;
}

const char *phev_route_label(const phev_route *r) {
    if (r && r->fn == phev_h_static) return "static";
    return r && !is_fallback(r) ? r->pattern : "unmatched";
}

/* Whether the pattern matches the segments; its {..} segments go to params (not a "{name*}"). */
static int matches(const char *pattern, char **seg, int n, const char **params, int *n_params) {
    int i = 0, np = 0;
    for (const char *p = pattern; *p;) {
        while (*p == '/') p++;
        if (!*p) break;
        const char *end = strchr(p, '/');
        size_t plen = end ? (size_t)(end - p) : strlen(p);
        if (p[0] == '{' && p[plen - 2] == '*') {
            *n_params = np;
            return 1;
        }
        if (i == n) return 0;
        if (p[0] == '{') {
            if (np == PHEV_MAX_PATH_PARAMS) return 0;
            params[np++] = seg[i];
        } else if (strlen(seg[i]) != plen || strncmp(seg[i], p, plen)) {
            return 0;
        }
        i++;
        p += plen;
    }
    *n_params = np;
    return i == n;
}

static void add_allowed(char *allowed, size_t len, const char *method) {
    if (strstr(allowed, method)) return;
    size_t used = strlen(allowed);
    snprintf(allowed + used, len - used, "%s%s", used ? ", " : "", method);
}

int phev_route_takes(const phev_route *r, const char *key) {
    size_t n = strlen(key);
    if (!r->query) return 1;
    if (n == 0) return 0;
    for (const char *p = r->query; (p = strstr(p, key)); p += n)
        if ((p == r->query || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return 1;
    return 0;
}

const phev_route *phev_route_match(const char *method, const char *path, const char **params,
                                   int *n_params, char *scratch, size_t scratch_len, char *allowed,
                                   size_t allowed_len) {
    allowed[0] = '\0';
    *n_params = 0;
    char *seg[MAX_SEGMENTS];
    int n;
    if (split(path, scratch, scratch_len, seg, &n)) return NULL;
    const char *want = strcmp(method, "HEAD") ? method : "GET";
    const phev_route *found = NULL;
    /* the endpoints first; the fallbacks only for a path none of them has */
    for (int fallbacks = 0; fallbacks < 2 && !allowed[0]; fallbacks++)
        for (size_t r = 0; r < N_ROUTES; r++) {
            const char *tmp[PHEV_MAX_PATH_PARAMS];
            int nt = 0, any = !strcmp(routes[r].method, PHEV_ANY_METHOD);
            if (is_fallback(&routes[r]) != fallbacks ||
                !matches(routes[r].pattern, seg, n, tmp, &nt))
                continue;
            add_allowed(allowed, allowed_len, any ? method : routes[r].method);
            if (!strcmp(routes[r].method, "GET")) add_allowed(allowed, allowed_len, "HEAD");
            if (!found && (any || !strcmp(routes[r].method, want))) {
                found = &routes[r];
                memcpy(params, tmp, sizeof tmp);
                *n_params = nt;
            }
        }
    return found;
}
