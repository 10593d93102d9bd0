/* libFuzzer harness (issue 15): the body of one endpoint, through the whole request path the
 * service runs (server_fixture.h): POST /runs, /sweeps, /replace-studies or /banks, chosen at
 * build time (-DENDPOINT=...), or for ENDPOINT_LIBRARY the first byte chooses among POST
 * /vehicles, /prices, /cycles (JSON), /cycles (CSV), /teams and PATCH /runs/{run}. The input is
 * the body; {run}-style placeholders are replaced by the fixture's ids. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "server_fixture.h"

#define ENDPOINT_RUNS 1
#define ENDPOINT_SWEEPS 2
#define ENDPOINT_REPLACE 3
#define ENDPOINT_BANKS 4
#define ENDPOINT_LIBRARY 5

/* An endpoint, its query arguments (NULL-terminated pairs, or none), and a body it accepts
 * with `accepted`: the harness checks at start-up that such a body reaches the handler, so that
 * a check before it (a query parameter the route does not take, say) cannot silently turn every
 * input into the same early refusal, as it once did for every endpoint but the CSV upload. */
typedef struct {
    const char *method, *path, *content_type;
    int admin;
    const char *const *args;
    const char *valid;
    int accepted;
} endpoint;

#if ENDPOINT == ENDPOINT_LIBRARY
static const char *const named[] = {"name", "fuzz", NULL}; /* the CSV upload's ?name= */
static const endpoint endpoints[] = {
    {"POST", "/api/v1/vehicles", "application/json", 0, NULL,
     "{\"base\":\"sedan-lfp\",\"name\":\"four\",\"battery\":{\"n_parallel\":4}}", 201},
    {"POST", "/api/v1/prices", "application/json", 0, NULL,
     "{\"base\":\"paper1\",\"h2_per_kg\":3.5}", 201},
    {"POST", "/api/v1/cycles", "application/json", 0, NULL,
     "{\"name\":\"trip\",\"speed_kmh\":[0,1.5,10,20,0]}", 201},
    {"POST", "/api/v1/cycles", "text/csv", 0, named, "time_s,speed_kmh\n0,0\n1,3.5\n2,0\n", 201},
    {"POST", "/api/v1/teams", "application/json", 1, NULL, "{\"name\":\"alpha.team-1\"}", 201},
    {"PATCH", "/api/v1/runs/{run}", "application/json", 0, NULL, "{\"name\":\"renamed\"}", 200},
};
#elif ENDPOINT == ENDPOINT_RUNS
static const endpoint endpoints[] = {{"POST", "/api/v1/runs", "application/json", 0, NULL,
                                      "{\"vehicle\":\"sedan-lfp\",\"cycle\":\"udds\",\"strategy\":"
                                      "\"cdcs\",\"max_days\":3}",
                                      202}};
#elif ENDPOINT == ENDPOINT_SWEEPS
static const endpoint endpoints[] = {
    {"POST", "/api/v1/sweeps", "application/json", 0, NULL,
     "{\"vehicle\":\"lsv-leadacid\",\"cycle\":\"nycc\",\"strategies\":[\"cdcs\"],\"axes\":{\"h2\":["
     "2,6]}}",
     202}};
#elif ENDPOINT == ENDPOINT_REPLACE
static const endpoint endpoints[] = {
    {"POST", "/api/v1/replace-studies", "application/json", 0, NULL,
     "{\"vehicle\":\"sedan-lfp\",\"cycle\":\"udds\",\"strategy\":\"sr\",\"thresholds\":[0.5,"
     "1]}",
     202}};
#elif ENDPOINT == ENDPOINT_BANKS
static const endpoint endpoints[] = {
    {"POST", "/api/v1/banks", "application/json", 0, NULL,
     "{\"seed_cycle\":\"hwfet\",\"count\":5,\"target_km\":20,\"seed\":3}", 202}};
#else
#error "ENDPOINT must be one of the ENDPOINT_ values"
#endif

#define N_ENDPOINTS (sizeof endpoints / sizeof endpoints[0])

/* The endpoint's request with `body`; its status. */
static int send(const endpoint *e, const char *data, size_t size) {
    size_t len, plen;
    char *body = fuzz_expand(data, size, &len);
    char *path = fuzz_expand(e->path, strlen(e->path), &plen);
    char auth[128], *token = fuzz_expand(e->admin ? "{admin}" : "{token}", 7, &plen);
    snprintf(auth, sizeof auth, "Bearer %s", token);
    const char *headers[] = {"Authorization", auth, "Content-Type", e->content_type, NULL};
    int status = fuzz_request(e->method, path, e->args, headers, body, len);
    free(token);
    free(path);
    free(body);
    return status;
}

int LLVMFuzzerInitialize(int *argc, char ***argv) {
    (void)argc, (void)argv;
    fuzz_server_init();
    for (size_t i = 0; i < N_ENDPOINTS; i++) {
        const endpoint *e = &endpoints[i];
        int status = send(e, e->valid, strlen(e->valid));
        if (status != e->accepted) {
            fprintf(stderr,
                    "fuzz_body: %s %s answered %d to a body it accepts (%d): the inputs "
                    "would not reach its handler\n",
                    e->method, e->path, status, e->accepted);
            abort();
        }
    }
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
#if ENDPOINT == ENDPOINT_LIBRARY
    if (size < 1) return 0;
    const endpoint *e = &endpoints[data[0] % N_ENDPOINTS];
    data++, size--;
#else
    const endpoint *e = &endpoints[0];
#endif
    send(e, (const char *)data, size);
    return 0;
}
