/* A cancel callback (core/cancel.h) that says stop at its n-th question: how the unit tests check
 * that a computation stops within one step of being asked, and that a callback which never says
 * stop changes nothing. */
#ifndef PHEV_TEST_COUNTDOWN_H
#define PHEV_TEST_COUNTDOWN_H

typedef struct {
    int asked, stop_at;
} countdown;

static inline int count_down(void *arg) {
    countdown *c = arg;
    return ++c->asked >= c->stop_at;
}

#endif
