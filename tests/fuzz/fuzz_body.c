/* libFuzzer harness (issue 15): the body of one endpoint, through the whole request path the
 * service runs (server_fixture.h): POST /runs, /sweeps, /replace-studies or /banks, chosen at
 * build time (-DENDPOINT=...), or for ENDPOINT_LIBRARY the first byte chooses among POST
 * /vehicles, /prices, /cycles (JSON), /cycles (CSV), /teams and PATCH /runs/{run}. The input is
 * the body; {run}-style placeholders are replaced by the fixture's ids. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "server_fixture.h"

#define ENDPOINT_RUNS 1
#define ENDPOINT_SWEEPS 2
#define ENDPOINT_REPLACE 3
#define ENDPOINT_BANKS 4
#define ENDPOINT_LIBRARY 5

typedef struct {
    const char *method, *path, *content_type;
    int admin;
} endpoint;

#if ENDPOINT == ENDPOINT_LIBRARY
static const endpoint library[] = {
    {"POST", "/api/v1/vehicles", "application/json", 0},
    {"POST", "/api/v1/prices", "application/json", 0},
    {"POST", "/api/v1/cycles", "application/json", 0},
    {"POST", "/api/v1/cycles", "text/csv", 0},
    {"POST", "/api/v1/teams", "application/json", 1},
    {"PATCH", "/api/v1/runs/{run}", "application/json", 0},
};
#endif

int LLVMFuzzerInitialize(int *argc, char ***argv) {
    (void)argc, (void)argv;
    fuzz_server_init();
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
#if ENDPOINT == ENDPOINT_LIBRARY
    if (size < 1) return 0;
    endpoint e = library[data[0] % (sizeof library / sizeof library[0])];
    data++, size--;
#elif ENDPOINT == ENDPOINT_RUNS
    endpoint e = {"POST", "/api/v1/runs", "application/json", 0};
#elif ENDPOINT == ENDPOINT_SWEEPS
    endpoint e = {"POST", "/api/v1/sweeps", "application/json", 0};
#elif ENDPOINT == ENDPOINT_REPLACE
    endpoint e = {"POST", "/api/v1/replace-studies", "application/json", 0};
#elif ENDPOINT == ENDPOINT_BANKS
    endpoint e = {"POST", "/api/v1/banks", "application/json", 0};
#else
#error "ENDPOINT must be one of the ENDPOINT_ values"
#endif
    size_t len, plen;
    char *body = fuzz_expand((const char *)data, size, &len);
    char *path = fuzz_expand(e.path, strlen(e.path), &plen);
    char auth[128], *token = fuzz_expand(e.admin ? "{admin}" : "{token}", 7, &plen);
    snprintf(auth, sizeof auth, "Bearer %s", token);
    const char *headers[] = {"Authorization", auth, "Content-Type", e.content_type, NULL};
    const char *args[] = {"name", "fuzz", NULL};
    fuzz_request(e.method, path, args, headers, body, len);
    free(token);
    free(path);
    free(body);
    return 0;
}
