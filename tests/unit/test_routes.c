/* Routing (server/http/routes.h) and the answers it leads to (phev_http_answer): patterns and
 * their path parameters, HEAD as GET, the methods a path allows (405 with Allow), the fallbacks
 * at the end of the table (no endpoint under /api/: 404; any other path: a dashboard file,
 * embedded in the binary), and paths too deep to route. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include <stdio.h>
#include <string.h>

#include "embedded.h"
#include "http.h"
#include "routes.h"

typedef struct {
    const phev_route *route;
    const char *params[PHEV_MAX_PATH_PARAMS];
    int n_params;
    char scratch[1024], allowed[128];
} match;

static const phev_route *route_of(const char *method, const char *path, match *m) {
    memset(m, 0, sizeof *m);
    m->route = phev_route_match(method, path, m->params, &m->n_params, m->scratch,
                                sizeof m->scratch, m->allowed, sizeof m->allowed);
    return m->route;
}

static void test_patterns_and_params(void **state) {
    (void)state;
    match m;
    assert_non_null(route_of("GET", "/api/v1/runs/run_abc/days/7", &m));
    assert_string_equal(m.route->pattern, "/api/v1/runs/{id}/days/{day}");
    assert_int_equal(m.n_params, 2);
    assert_string_equal(m.params[0], "run_abc");
    assert_string_equal(m.params[1], "7");
    assert_string_equal(phev_route_label(m.route), "/api/v1/runs/{id}/days/{day}");
    /* the same path under another method is another route */
    assert_non_null(route_of("DELETE", "/api/v1/runs/run_abc", &m));
    assert_string_equal(m.route->method, "DELETE");
    assert_int_equal(m.n_params, 1);
    /* HEAD is answered by the GET route; repeated and trailing slashes do not count */
    assert_non_null(route_of("HEAD", "//healthz/", &m));
    assert_string_equal(m.route->pattern, "/healthz");
    assert_non_null(route_of("GET", "/api/v1/banks/bank_1/cycles/3", &m));
    assert_string_equal(m.params[1], "3");
    /* one segment more or less is no match of that pattern */
    assert_non_null(route_of("GET", "/api/v1/runs/run_1/days/7/extra", &m));
    assert_string_equal(phev_route_label(m.route), "unmatched");
}

static void test_methods_allowed(void **state) {
    (void)state;
    match m;
    assert_null(route_of("PUT", "/api/v1/runs", &m));
    assert_string_equal(m.allowed, "POST, GET, HEAD");
    assert_null(route_of("DELETE", "/api/v1/team", &m));
    assert_string_equal(m.allowed, "GET, HEAD");
    assert_null(route_of("POST", "/api/v1/runs/run_1", &m));
    assert_string_equal(m.allowed, "GET, HEAD, PATCH, DELETE");
    /* a file of the dashboard is read, not written */
    assert_null(route_of("POST", "/index.html", &m));
    assert_string_equal(m.allowed, "GET, HEAD");
}

static void test_fallbacks(void **state) {
    (void)state;
    match m;
    /* any method on an unknown path under /api/: the no-endpoint route */
    assert_non_null(route_of("GET", "/api/v1/nothing", &m));
    assert_string_equal(phev_route_label(m.route), "unmatched");
    const phev_route *none = m.route;
    assert_ptr_equal(route_of("PATCH", "/api/other", &m), none);
    /* any other path: the static files, the table's last entry */
    assert_non_null(route_of("GET", "/", &m));
    assert_string_equal(phev_route_label(m.route), "static");
    const phev_route *files = m.route;
    assert_ptr_equal(route_of("HEAD", "/js/views/runs.js", &m), files);
    assert_int_equal(m.n_params, 0);
    /* a path that an endpoint has is never a file: /healthz with POST is a 405 */
    assert_null(route_of("POST", "/healthz", &m));
    assert_string_equal(m.allowed, "GET, HEAD");
    /* too deep (more than 16 segments) or too long to cut: nothing, 404 */
    assert_null(route_of("GET", "/a/b/c/d/e/f/g/h/i/j/k/l/m/n/o/p/q", &m));
    assert_string_equal(m.allowed, "");
    assert_string_equal(phev_route_label(NULL), "unmatched");
}

/* ------------------------------------------------------------------------------------------ */
/* The answers                                                                                */

static phev_server g_srv;

static void answer(const char *method, const char *path, const char *const *headers,
                   phev_response *rs) {
    static const char *const none[] = {NULL};
    phev_request rq;
    memset(&rq, 0, sizeof rq);
    rq.srv = &g_srv;
    rq.method = method;
    rq.path = path;
    rq.route = "unmatched";
    rq.args = none;
    rq.headers = headers ? headers : none;
    rq.body = "";
    memset(rs, 0, sizeof *rs);
    rs->fd = -1;
    phev_http_answer(&rq, 0, rs);
}

static const char *header_of(const phev_response *rs, const char *name) {
    for (int i = 0; i < rs->n_headers; i++)
        if (!strcmp(rs->header_name[i], name)) return rs->header_value[i];
    return NULL;
}

static void test_answers(void **state) {
    (void)state;
    g_srv.cfg.max_body = 1024;
    phev_response rs;
    answer("GET", "/api/v1/nothing", NULL, &rs);
    assert_int_equal(rs.status, 404);
    assert_string_equal(rs.content_type, "application/problem+json");
    assert_non_null(strstr(rs.body, "no such endpoint: /api/v1/nothing"));
    phev_response_free(&rs);

    answer("PUT", "/api/v1/runs", NULL, &rs);
    assert_int_equal(rs.status, 405);
    assert_string_equal(header_of(&rs, "Allow"), "POST, GET, HEAD");
    assert_non_null(strstr(rs.body, "PUT is not allowed here"));
    phev_response_free(&rs);

    answer("DELETE", "/index.html", NULL, &rs);
    assert_int_equal(rs.status, 405);
    assert_string_equal(header_of(&rs, "Allow"), "GET, HEAD");
    phev_response_free(&rs);

    /* the dashboard from the binary (no static directory given) */
    answer("GET", "/", NULL, &rs);
    const phev_embedded *index = phev_embedded_find("static/index.html");
    assert_non_null(index);
    assert_int_equal(rs.status, 200);
    assert_string_equal(rs.content_type, "text/html; charset=utf-8");
    assert_ptr_equal(rs.embedded, index->data);
    assert_int_equal(rs.len, index->len);
    char etag[64];
    snprintf(etag, sizeof etag, "%s", header_of(&rs, "ETag"));
    phev_response_free(&rs);
    const char *const revalidate[] = {"If-None-Match", etag, NULL};
    answer("GET", "/index.html", revalidate, &rs);
    assert_int_equal(rs.status, 304);
    phev_response_free(&rs);

    answer("GET", "/missing.css", NULL, &rs);
    assert_int_equal(rs.status, 404);
    phev_response_free(&rs);
    answer("GET", "/.hidden", NULL, &rs);
    assert_int_equal(rs.status, 404);
    phev_response_free(&rs);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_patterns_and_params),
        cmocka_unit_test(test_methods_allowed),
        cmocka_unit_test(test_fallbacks),
        cmocka_unit_test(test_answers),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
