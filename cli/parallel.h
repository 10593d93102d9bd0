/* Independent items on a few threads: the sweep's cells and the replacement study's thresholds
 * are each computed from their index alone, so any number of threads gives the same results,
 * written by index. */
#ifndef PHEV_PARALLEL_H
#define PHEV_PARALLEL_H

#include "error.h"

#define PHEV_CLI_MAX_JOBS 64

/* Calls item(ctx, i, err) for i in [0, n) on `jobs` threads (1: this one), each taking the next
 * index. On failures, err is the one of the lowest failing index and -1 is returned; items
 * after a failure may be left out. */
int phev_parallel_for(long n, int jobs, int (*item)(void *ctx, long i, phev_error *err), void *ctx,
                      phev_error *err);

#endif
