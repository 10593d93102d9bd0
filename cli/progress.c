#include "progress.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#define REDRAW_S 0.2

static double now_s(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + t.tv_nsec * 1e-9;
}

static int count_tick(void *arg) {
    phev_progress_add(arg, 1);
    return 0;
}

static void start_phase(phev_progress *p, const char *what, const char *unit, long total) {
    snprintf(p->what, sizeof p->what, "%s", what);
    p->unit = unit;
    p->total = total;
    atomic_store(&p->done, 0);
    p->fraction = 0.0;
    p->t0 = now_s();
    p->last_draw = p->t0 - REDRAW_S; /* the first unit draws at once */
}

void phev_progress_begin(phev_progress *p, int quiet, const char *what, const char *unit,
                         long total) {
    memset(p, 0, sizeof *p);
    p->on = !quiet && isatty(STDERR_FILENO);
    pthread_mutex_init(&p->mu, NULL);
    p->tick.requested = count_tick;
    p->tick.arg = p;
    start_phase(p, what, unit, total);
}

void phev_progress_phase(phev_progress *p, const char *what, const char *unit, long total) {
    pthread_mutex_lock(&p->mu);
    start_phase(p, what, unit, total);
    pthread_mutex_unlock(&p->mu);
}

void phev_progress_label(phev_progress *p, const char *what) {
    pthread_mutex_lock(&p->mu);
    snprintf(p->what, sizeof p->what, "%s", what);
    p->last_draw = 0.0; /* the new label is drawn at the next unit */
    pthread_mutex_unlock(&p->mu);
}

static void clock_text(char *buf, size_t n, double s) {
    long t = (long)(s + 0.5);
    if (t >= 3600)
        snprintf(buf, n, "%ld:%02ld:%02ld", t / 3600, t / 60 % 60, t % 60);
    else
        snprintf(buf, n, "%ld:%02ld", t / 60, t % 60);
}

/* One line: what, units done (of the total), rate, time left (or elapsed while unknown). */
static void draw(phev_progress *p, double t) {
    long done = atomic_load(&p->done);
    double elapsed = t - p->t0, rate = elapsed > 0 ? done / elapsed : 0.0;
    double share = p->total > 0 ? (double)done / p->total : p->fraction;
    char count[48], tail[48], clock[24];
    if (p->total > 0)
        snprintf(count, sizeof count, "%ld/%ld %s", done, p->total, p->unit);
    else
        snprintf(count, sizeof count, "%ld %s", done, p->unit);
    if (share > 0.0 && share < 1.0) {
        clock_text(clock, sizeof clock, elapsed * (1.0 - share) / share);
        snprintf(tail, sizeof tail, "%s left", clock);
    } else {
        clock_text(clock, sizeof clock, elapsed);
        snprintf(tail, sizeof tail, "%s elapsed", clock);
    }
    fprintf(stderr, "\r%s: %s, %.1f %s/s, %s\033[K", p->what, count, rate, p->unit, tail);
    fflush(stderr);
    p->drawn = 1;
    p->last_draw = t;
}

void phev_progress_add(phev_progress *p, long n) {
    atomic_fetch_add(&p->done, n);
    if (!p->on) return;
    double t = now_s();
    if (t - p->last_draw < REDRAW_S) return;
    if (pthread_mutex_trylock(&p->mu)) return; /* another thread is drawing */
    if (t - p->last_draw >= REDRAW_S) draw(p, t);
    pthread_mutex_unlock(&p->mu);
}

void phev_progress_fraction(phev_progress *p, double f) {
    pthread_mutex_lock(&p->mu);
    p->fraction = isfinite(f) ? (f < 0 ? 0 : f > 1 ? 1 : f) : 0.0;
    pthread_mutex_unlock(&p->mu);
}

void phev_progress_clear(phev_progress *p) {
    if (!p->on) return;
    pthread_mutex_lock(&p->mu);
    if (p->drawn) {
        fputs("\r\033[K", stderr);
        fflush(stderr);
        p->drawn = 0;
    }
    pthread_mutex_unlock(&p->mu);
}

void phev_progress_end(phev_progress *p) {
    phev_progress_clear(p);
    pthread_mutex_destroy(&p->mu);
}
