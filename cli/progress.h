/* A progress line on standard error for the long commands (lifetimes, compares, sweeps,
 * replacement studies, reproduce, bank generation): units done, their rate and the time left,
 * rewritten in place at most a few times a second. Only when standard error is a terminal and
 * --quiet was not given: a file or a pipe gets nothing, so logs and scripts see the same output
 * as before.
 *
 * The engine's long computations ask their phev_cancel callback before every simulated day
 * (lifetime.h) and every bank attempt (bank.h); `tick` is such a callback that never stops
 * anything and counts a unit each time it is asked, which is how days are counted inside a sweep
 * cell, a replacement row or a reproduce case without the engine knowing of any display. */
#ifndef PHEV_CLI_PROGRESS_H
#define PHEV_CLI_PROGRESS_H

#include <pthread.h>
#include <stdatomic.h>

#include "cancel.h"

typedef struct {
    int on;
    char what[48];    /* "run ddp", "sweep cells" */
    const char *unit; /* "days", "cells" */
    long total;       /* 0: not known in advance (then `fraction` estimates the share done) */
    atomic_long done;
    double fraction; /* set by phev_progress_fraction when total is 0; guarded by mu */
    double t0, last_draw;
    int drawn;
    pthread_mutex_t mu;
    phev_cancel tick; /* counts one unit each time it is asked; never stops */
} phev_progress;

/* Starts a line (nothing is drawn until the first update, a few tenths of a second on). */
void phev_progress_begin(phev_progress *p, int quiet, const char *what, const char *unit,
                         long total);
/* A new phase on the same line: the count, rate and clock start again. */
void phev_progress_phase(phev_progress *p, const char *what, const char *unit, long total);
/* A new label, the count and clock going on. */
void phev_progress_label(phev_progress *p, const char *what);
/* n more units done (any thread). */
void phev_progress_add(phev_progress *p, long n);
/* The share done in [0, 1] when the total is not known (a lifetime to its end of life). */
void phev_progress_fraction(phev_progress *p, double f);
/* Erases the line, so that what follows on the terminal starts clean. */
void phev_progress_clear(phev_progress *p);
/* Erases the line and releases it. */
void phev_progress_end(phev_progress *p);

#endif
