/* Shared set-up for the engine's unit tests: a preset vehicle on a built-in cycle, ready to
 * simulate single days. */
#ifndef PHEV_TEST_FIXTURE_H
#define PHEV_TEST_FIXTURE_H

#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include <stdlib.h>
#include <string.h>

#include "day_setup.h"
#include "lifetime.h"

/* Builds the fixture for a preset and a cycle; `cut` > 0 keeps only the first `cut` samples. */
static inline fixture *fixture_new(const char *vehicle, const char *cycle, int cut) {
    fixture *f = calloc(1, sizeof *f);
    phev_error err;
    assert_int_equal(fixture_open(f, vehicle, cycle, cut, 0.0, &err), 0);
    return f;
}

/* Re-reads the prices and the degradation after a test changed them. */
static inline void fixture_refresh(fixture *f, double delta_b) {
    phev_error err;
    assert_int_equal(
        phev_day_env_init(&f->env, &f->vehicle, &f->prices, &f->cycle, &f->demand, &err), 0);
    phev_pack_day_build(&f->vehicle.battery, delta_b, &f->pack);
}

static inline void fixture_free(fixture *f) {
    fixture_release(f);
    free(f);
}

static inline phev_carry fresh_carry(const fixture *f, double soc) {
    phev_carry c = {soc, 0.0, 0.0};
    (void)f;
    return c;
}

/* A run of the fixture's vehicle on its cycle with one strategy and every default. */
static inline phev_run_spec fixture_spec(fixture *f, phev_strategy_kind kind) {
    phev_run_spec s;
    memset(&s, 0, sizeof s);
    s.vehicle = &f->vehicle;
    s.prices = &f->prices;
    s.cycle = &f->cycle;
    s.strategy = phev_strategy_default(kind);
    s.objective = phev_objective_default();
    s.dp = phev_dp_params_default();
    return s;
}

/* Runs `days` days of `spec`, restarting from the carry after `split` of them when split > 0
 * (as the service resumes a run); returns how many days computed their own DP solution. */
static inline int fixture_run_days(const phev_run_spec *spec, int days, int split,
                                   phev_day_result *out) {
    phev_run *run;
    phev_error err;
    int solved = 0;
    assert_int_equal(phev_run_create(spec, &run, &err), 0);
    for (int i = 0; i < days; i++) {
        if (split > 0 && i == split) {
            phev_run_carry c = phev_run_get_carry(run);
            phev_run_destroy(run);
            assert_int_equal(phev_run_create(spec, &run, &err), 0);
            phev_run_restore(run, &c);
        }
        assert_true(phev_run_next(run, &out[i], NULL, &err) >= 0);
        const phev_dp *dp = phev_run_solver(run);
        solved += dp && phev_dp_solved(dp);
    }
    phev_run_destroy(run);
    return solved;
}

/* Every result field but the wall-clock compute time. */
static inline void assert_days_identical(phev_day_result a, phev_day_result b) {
    a.compute_ms = b.compute_ms = 0.0;
    assert_memory_equal(&a, &b, sizeof a);
}

#endif
