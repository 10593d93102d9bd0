#include "parallel.h"

#include <pthread.h>
#include <stdatomic.h>
#include <string.h>

typedef struct {
    long n;
    int (*item)(void *ctx, long i, phev_error *err);
    void *ctx;
    atomic_long next;
    atomic_int failed;
    pthread_mutex_t mu;
    long failed_at; /* the lowest failing index; guarded by mu */
    phev_error err; /* its error; guarded by mu */
} shared_loop;

static void record_failure(shared_loop *l, long i, const phev_error *err) {
    pthread_mutex_lock(&l->mu);
    if (l->failed_at < 0 || i < l->failed_at) {
        l->failed_at = i;
        l->err = *err;
    }
    pthread_mutex_unlock(&l->mu);
    atomic_store(&l->failed, 1);
}

static void *run_items(void *arg) {
    shared_loop *l = arg;
    phev_error err = {{0}, {0}};
    while (!atomic_load(&l->failed)) {
        long i = atomic_fetch_add(&l->next, 1);
        if (i >= l->n) break;
        if (l->item(l->ctx, i, &err)) record_failure(l, i, &err);
    }
    return NULL;
}

int phev_parallel_for(long n, int jobs, int (*item)(void *ctx, long i, phev_error *err), void *ctx,
                      phev_error *err) {
    shared_loop l = {.n = n, .item = item, .ctx = ctx, .failed_at = -1};
    atomic_init(&l.next, 0);
    atomic_init(&l.failed, 0);
    pthread_mutex_init(&l.mu, NULL);
    if (jobs < 1) jobs = 1;
    if (jobs > PHEV_CLI_MAX_JOBS) jobs = PHEV_CLI_MAX_JOBS;
    pthread_t threads[PHEV_CLI_MAX_JOBS];
    int started = 0;
    for (int k = 1; k < jobs; k++, started++)
        if (pthread_create(&threads[k - 1], NULL, run_items, &l)) break;
    run_items(&l);
    for (int k = 0; k < started; k++) pthread_join(threads[k], NULL);
    pthread_mutex_destroy(&l.mu);
    if (l.failed_at < 0) return 0;
    *err = l.err;
    return -1;
}
