/* A POST /runs body turned into the row the store queues: every reference resolved
 * (resolve.h), the parameters read (api/run_json.h), the frozen snapshot assembled and checked
 * as the engine will check it, so that a bad run is refused with 422 before it is queued.
 *
 * Body members: name (1 to PHEV_RUN_NAME_MAX bytes; default "<strategy> on <cycle>"), vehicle
 * (required), prices (default: the vehicle preset's price set, else "default"), exactly one of
 * cycle and bank, shared (false), share_snapshot (false: other teams reading a shared run do not
 * see its frozen inputs), tags (up to PHEV_RUN_MAX_TAGS strings of 1 to PHEV_RUN_TAG_MAX bytes),
 * and the run parameters of api/run_json.h. */
#ifndef PHEV_RUN_REQUEST_H
#define PHEV_RUN_REQUEST_H

#include <jansson.h>

#include "context.h"
#include "http.h"
#include "store.h"

#define PHEV_RUN_NAME_MAX 128
#define PHEV_RUN_MAX_TAGS 16
#define PHEV_RUN_TAG_MAX 64

typedef struct {
    store_run_new row; /* points into the strings below */
    char *name, *tags_json, *inputs, *snapshot;
    char *tags[PHEV_RUN_MAX_TAGS];
    int n_tags;
} phev_run_request;

/* 0, or -1 with the problem: 422 (invalid), 409 (a bank not done), 503 (store), 500. */
int phev_run_request_build(phev_store *s, const phev_server *srv, int64_t team, const json_t *body,
                           phev_run_request *out, phev_problem *pb);
void phev_run_request_free(phev_run_request *r);

/* The "tags" member: strings, no duplicates; *json the array as stored. */
int phev_run_tags_read(const json_t *j, char **tags, int *n, char **json, phev_error *err);
void phev_run_tags_free(char **tags, int n);

#endif
