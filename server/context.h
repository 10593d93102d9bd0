/* The running service as the handlers see it: its configuration (serve.c fills it from the
 * command line) and its shared parts. One instance per process, read-only after start-up except
 * for the queue, which is thread-safe. */
#ifndef PHEV_CONTEXT_H
#define PHEV_CONTEXT_H

#include <stdatomic.h>
#include <stddef.h>

#include "queue.h"

#define PHEV_PATH_MAX 4096

typedef struct {
    int port;      /* 0: any free port (printed) */
    char bind[64]; /* IPv4 address to listen on */
    char db[PHEV_PATH_MAX];
    /* --root: a source tree whose migrations/, static/ and server/openapi.json are read instead
     * of the embedded ones (development); "" for the embedded ones */
    char root[PHEV_PATH_MAX];
    char admin_token_file[PHEV_PATH_MAX];
    int workers;
    int http_threads;
    int dp_threads_max; /* a run may ask its optimiser for at most this many threads */
    size_t max_body;
    int max_queued; /* per team and kind of job */
    int max_connections, max_connections_per_ip;
    int header_timeout_s;              /* until a request's headers are in, and between requests */
    int body_timeout_s;                /* idle time while a body arrives or the answer leaves */
    char metrics_token[PHEV_PATH_MAX]; /* "" unless --metrics-token */
    int quiet;
    /* issue 16: where a study runs unless its request says ("executor"), and the Slurm site
     * (has_slurm: --slurm-spool was given, so studies may ask for Slurm) */
    phev_executor executor;
    int has_slurm;
    phev_slurm_site slurm;
} phev_config;

typedef struct {
    phev_config cfg;
    phev_queue *queue;
    unsigned char admin_hash[32];
    unsigned char metrics_hash[32]; /* with has_metrics_token */
    int has_metrics_token;
    atomic_int draining; /* stopping: new work answers 503 while the workers checkpoint */
    char *openapi;       /* the OpenAPI document, validated at start-up */
    size_t openapi_len;
    char static_dir[PHEV_PATH_MAX + 16]; /* "": the embedded dashboard */
    int port;                            /* the port actually bound */
} phev_server;

#endif
