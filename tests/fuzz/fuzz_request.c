/* libFuzzer harness (issue 15): whole requests, for the query strings, path parameters and
 * headers of every route (server_fixture.h). The input is text:
 *     METHOD\n
 *     /path?query\n
 *     Header: value\n ...
 *     \n
 *     body
 * The path and the query are decoded as libmicrohttpd decodes them (%XX; '+' is a space in the
 * query), and the arguments split at '&' and '='. {run}-style placeholders stand for the
 * fixture's ids and tokens. */
#include <ctype.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "server_fixture.h"

#define MAX_PAIRS 64

static int hex(int c) {
    return isdigit(c) ? c - '0' : isxdigit(c) ? (tolower(c) - 'a' + 10) : -1;
}

/* In place: %XX decoded, and '+' to ' ' when `plus`. */
static void unescape(char *s, int plus) {
    char *o = s;
    for (char *c = s; *c; c++) {
        if (*c == '%' && hex((unsigned char)c[1]) >= 0 && hex((unsigned char)c[2]) >= 0) {
            *o++ = (char)(hex((unsigned char)c[1]) * 16 + hex((unsigned char)c[2]));
            c += 2;
        } else {
            *o++ = plus && *c == '+' ? ' ' : *c;
        }
    }
    *o = '\0';
}

/* The next line of *p (cut at '\n'), or NULL at the end. */
static char *line(char **p) {
    if (!*p) return NULL;
    char *start = *p, *nl = strchr(start, '\n');
    if (nl) {
        *nl = '\0';
        *p = nl + 1;
    } else {
        *p = NULL;
    }
    size_t n = strlen(start);
    if (n && start[n - 1] == '\r') start[n - 1] = '\0';
    return start;
}

/* A request the fixture's resources answer with 200: the harness checks at start-up that such
 * requests pass every check in front of their handlers (the body harnesses once did not). */
static void expect(const char *method, const char *path, const char *const *args, int want,
                   const char *why) {
    size_t n;
    char *target = fuzz_expand(path, strlen(path), &n), *token = fuzz_expand("{token}", 7, &n);
    char auth[128];
    snprintf(auth, sizeof auth, "Bearer %s", token);
    const char *headers[] = {"Authorization", auth, NULL};
    int status = fuzz_request(method, target, args, headers, "", 0);
    if (status != want) {
        fprintf(stderr, "fuzz_request: %s %s answered %d, not %d: %s\n", method, target, status,
                want, why);
        abort();
    }
    free(target);
    free(token);
}

static void expect_ok(const char *path, const char *const *args) {
    expect("GET", path, args, 200, "the inputs would not reach the handlers");
}

int LLVMFuzzerInitialize(int *argc, char ***argv) {
    (void)argc, (void)argv;
    fuzz_server_init();
    const char *limit[] = {"limit", "1", NULL}, *days[] = {"from", "1", "to", "2", NULL};
    expect_ok("/api/v1/runs/{run}", NULL);
    expect_ok("/api/v1/runs", limit);
    expect_ok("/api/v1/runs/{run}/days", days);
    expect_ok("/api/v1/sweeps/{sweep}/cells", NULL);
    expect_ok("/api/v1/banks/{bank}", NULL);
    /* an input that deletes the run must not take it from the inputs after it */
    expect("DELETE", "/api/v1/runs/{run}", NULL, 204, "the fixture's run cannot be deleted");
    expect("GET", "/api/v1/runs/{run}", NULL, 200, "the store was not put back after a delete");
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    size_t len;
    char *text = fuzz_expand((const char *)data, size, &len);
    if (strlen(text) != len) { /* a NUL ends every C string the library sees: not input */
        free(text);
        return 0;
    }
    char *p = text, *method = line(&p), *target = line(&p);
    if (!method || !target) {
        free(text);
        return 0;
    }
    const char *args[2 * MAX_PAIRS + 1], *headers[2 * MAX_PAIRS + 1];
    int na = 0, nh = 0;
    char *query = strchr(target, '?');
    if (query) *query++ = '\0';
    unescape(target, 0);
    for (char *save = NULL, *kv = query ? strtok_r(query, "&", &save) : NULL;
         kv && na < 2 * MAX_PAIRS; kv = strtok_r(NULL, "&", &save)) {
        char *eq = strchr(kv, '=');
        if (eq) *eq++ = '\0';
        unescape(kv, 1);
        if (eq) unescape(eq, 1);
        args[na++] = kv;
        args[na++] = eq ? eq : "";
    }
    args[na] = NULL;
    for (char *h; (h = line(&p)) && *h && nh < 2 * MAX_PAIRS;) {
        char *colon = strchr(h, ':');
        if (!colon) continue;
        *colon = '\0';
        char *v = colon + 1;
        while (*v == ' ') v++;
        headers[nh++] = h;
        headers[nh++] = v;
    }
    headers[nh] = NULL;
    const char *body = p ? p : "";
    fuzz_request(method, target, args, headers, body, strlen(body));
    free(text);
    return 0;
}
