/* A preset vehicle on a built-in cycle, ready to simulate single days: shared by the unit tests
 * (fixture.h) and the benchmark (tests/bench/bench.c), so both time and check the same set-up. */
#ifndef PHEV_TEST_DAY_SETUP_H
#define PHEV_TEST_DAY_SETUP_H

#include <stdlib.h>

#include "day.h"
#include "ddp.h"

typedef struct {
    phev_vehicle vehicle;
    phev_prices prices;
    phev_cycle cycle;
    phev_demand demand;
    phev_day_env env;
    phev_pack_day pack;
    phev_objective obj;
} fixture;

/* Fills *f for a preset and a cycle with default prices and the pack at `delta_b`; `cut` > 0
 * keeps only the first `cut` samples. 0, or -1 with err set (then fixture_release(f)). */
static inline int fixture_open(fixture *f, const char *vehicle, const char *cycle, int cut,
                               double delta_b, phev_error *err) {
    if (phev_vehicle_preset(vehicle, &f->vehicle, err) || phev_cycle_builtin(cycle, &f->cycle, err))
        return -1;
    if (cut > 0 && cut < f->cycle.n) f->cycle.n = cut;
    f->prices = phev_prices_default();
    if (phev_demand_build(&f->vehicle.drivetrain, &f->cycle, &f->demand, err) ||
        phev_day_env_init(&f->env, &f->vehicle, &f->prices, &f->cycle, &f->demand, err))
        return -1;
    phev_pack_day_build(&f->vehicle.battery, delta_b, &f->pack);
    f->obj = phev_objective_default();
    return 0;
}

static inline void fixture_release(fixture *f) {
    phev_demand_free(&f->demand);
    phev_cycle_free(&f->cycle);
}

#endif
