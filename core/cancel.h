/* Stopping a long computation from outside (issue 15): the engine asks a caller-given callback
 * between its units of work (a simulated day of a lifetime, a cycle of a bank, an attempt at a
 * cycle) and, when it answers true, stops and fails with PHEV_CANCELLED_FIELD. The engine knows
 * nothing of why (a cancel request, a server stopping); the caller knows from its own flags. A
 * NULL phev_cancel, or one without a callback, never stops anything. */
#ifndef PHEV_CANCEL_H
#define PHEV_CANCEL_H

#include <stddef.h>

#define PHEV_CANCELLED_FIELD "/cancelled"

typedef struct {
    int (*requested)(void *arg); /* nonzero: stop now */
    void *arg;
} phev_cancel;

static inline int phev_cancel_requested(const phev_cancel *c) {
    return c && c->requested && c->requested(c->arg);
}

#endif
