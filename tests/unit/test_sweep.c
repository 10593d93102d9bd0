/* Sweeps, ratio bounds and the replacement study: monotone where physics demands it,
 * reproducible cell by cell, bounds that agree with a dense grid, limits enforced. */
#include "countdown.h"
#include "fixture.h"

#include <math.h>

#include "sweep.h"

typedef struct {
    fixture *f;
    phev_sweep_spec s;
    double h2[5], battery[5];
} sweep_fixture;

static sweep_fixture *sweep_new(void) {
    sweep_fixture *w = calloc(1, sizeof *w);
    w->f = fixture_new("lsv-leadacid", "udds-lsv", 2801);
    w->s.base = fixture_spec(w->f, PHEV_STRATEGY_DDP);
    w->s.base.dp.soc_points = 41;
    w->s.base.dp.u_points = 6;
    const double h2[5] = {1, 3, 5, 8, 12}, battery[5] = {100, 300, 600, 1000, 2000};
    memcpy(w->h2, h2, sizeof h2);
    memcpy(w->battery, battery, sizeof battery);
    w->s.n_axes = 2;
    w->s.axes[0] = (phev_axis){PHEV_AXIS_H2, 5, w->h2};
    w->s.axes[1] = (phev_axis){PHEV_AXIS_BATTERY, 5, w->battery};
    w->s.n_strategies = 1;
    w->s.strategies[0] = PHEV_STRATEGY_DDP;
    w->s.horizon = PHEV_HORIZON_DAY;
    return w;
}

static void sweep_free(sweep_fixture *w) {
    fixture_free(w->f);
    free(w);
}

static void day_sweep_is_monotone_where_physics_demands(void **state) {
    (void)state;
    sweep_fixture *w = sweep_new();
    phev_error err;
    assert_int_equal(phev_sweep_check(&w->s, &err), 0);
    assert_int_equal(phev_sweep_count(&w->s), 25);
    phev_sweep_cell c[25];
    for (long i = 0; i < 25; i++) assert_int_equal(phev_sweep_run_cell(&w->s, i, &c[i], &err), 0);
    for (int i = 0; i < 5; i++)
        for (int j = 0; j < 5; j++) {
            const phev_sweep_cell *x = &c[i * 5 + j];
            assert_true(x->value[0] == w->h2[i] && x->value[1] == w->battery[j]);
            if (i > 0) assert_true(x->h2_kg <= c[(i - 1) * 5 + j].h2_kg + 1e-12); /* dearer H2 */
            if (j > 0) assert_true(x->h2_kg >= c[i * 5 + j - 1].h2_kg - 1e-12);   /* dearer pack */
            assert_true(fabs(x->life_days * x->delta_b - 1.0) < 1e-12);
        }
    /* a cell recomputed alone is the same cell: sweeps resume and split by index */
    phev_sweep_cell again;
    assert_int_equal(phev_sweep_run_cell(&w->s, 17, &again, &err), 0);
    assert_memory_equal(&again, &c[17], sizeof again);
    /* and the same with the cycle's demand built once and shared, as the CLI runs a sweep */
    w->s.base.demand = &w->f->demand;
    for (long i = 0; i < 25; i += 6) {
        assert_int_equal(phev_sweep_run_cell(&w->s, i, &again, &err), 0);
        assert_memory_equal(&again, &c[i], sizeof again);
    }
    sweep_free(w);
}

/* The profile a dashboard shows for a clicked cell is the cell's own day, recomputed. */
static void a_cells_day_is_the_day_it_was_computed_from(void **state) {
    (void)state;
    sweep_fixture *w = sweep_new();
    phev_error err;
    for (long i = 3; i < 25; i += 7) {
        phev_sweep_cell c;
        assert_int_equal(phev_sweep_run_cell(&w->s, i, &c, &err), 0);
        phev_day_result d;
        phev_profile p;
        assert_int_equal(phev_sweep_cell_day(&w->s, i, &d, &p, &err), 0);
        assert_true(d.h2_kg == c.h2_kg && d.cost_total == c.cost_total);
        assert_true(d.d_delta_b == c.delta_b && d.soc_min == c.soc_min);
        assert_int_equal(p.step_s, w->s.base.strategy.decision_s);
        assert_true(p.n >= 2);
        for (int k = 0; k < p.n; k++) assert_true(p.t_s[k] == (double)k * p.step_s);
        assert_true(fabs(p.soc[p.n - 1] - d.soc_end_drive) < 1e-12);
        phev_profile_free(&p);
    }
    assert_int_equal(phev_sweep_cell_day(&w->s, 25, &(phev_day_result){0}, NULL, &err), -1);
    assert_string_equal(err.field, "/index");
    sweep_free(w);
}

static void ratio_bounds_agree_with_a_dense_grid(void **state) {
    (void)state;
    sweep_fixture *w = sweep_new();
    phev_error err;
    phev_ratio_bounds b;
    assert_int_equal(phev_ratio_bounds_find(&w->s.base, 0.10, 20, 3000, 8, 1e-3, &b, &err), 0);
    assert_true(isfinite(b.ratio_first_fc) && isfinite(b.ratio_no_discharge));
    assert_true(b.ratio_first_fc < b.ratio_no_discharge);
    /* a dense grid changes its verdict exactly across each bound */
    for (int k = -1; k <= 1; k += 2) {
        int uses, none;
        assert_int_equal(
            phev_ratio_day(&w->s.base, 0.10, b.ratio_first_fc * (1 + k * 0.01), &uses, &none, &err),
            0);
        assert_int_equal(uses, k > 0);
        assert_int_equal(phev_ratio_day(&w->s.base, 0.10, b.ratio_no_discharge * (1 + k * 0.01),
                                        &uses, &none, &err),
                         0);
        assert_int_equal(none, k > 0);
    }
    double r[24];
    int first = -1;
    for (int i = 0; i < 24; i++) {
        r[i] = 20 * pow(3000 / 20.0, i / 23.0);
        int uses, none;
        assert_int_equal(phev_ratio_day(&w->s.base, 0.10, r[i], &uses, &none, &err), 0);
        if (uses && first < 0) first = i;
    }
    assert_true(first > 0 && r[first - 1] < b.ratio_first_fc &&
                b.ratio_first_fc <= r[first] * 1.001);
    sweep_free(w);
}

static void sweep_limits_are_enforced(void **state) {
    (void)state;
    sweep_fixture *w = sweep_new();
    phev_error err;
    static double many[PHEV_SWEEP_MAX_POINTS];
    for (int i = 0; i < PHEV_SWEEP_MAX_POINTS; i++) many[i] = 1 + i;
    w->s.axes[0] = (phev_axis){PHEV_AXIS_H2, PHEV_SWEEP_MAX_POINTS, many};
    w->s.axes[1] = (phev_axis){PHEV_AXIS_BATTERY, PHEV_SWEEP_MAX_POINTS, many};
    assert_int_equal(phev_sweep_check(&w->s, &err), -1);
    assert_string_equal(err.field, "/axes");
    w->s.axes[1] = (phev_axis){PHEV_AXIS_H2, 3, many};
    assert_int_equal(phev_sweep_check(&w->s, &err), -1); /* the same axis twice */
    double bad[2] = {2, -1};
    w->s.axes[1] = (phev_axis){PHEV_AXIS_GRID, 2, bad};
    assert_int_equal(phev_sweep_check(&w->s, &err), -1);
    assert_string_equal(err.field, "/axes/grid");
    double half[1] = {2.5};
    w->s.n_axes = 1;
    w->s.axes[0] = (phev_axis){PHEV_AXIS_CELLS_PARALLEL, 1, half};
    assert_int_equal(phev_sweep_check(&w->s, &err), -1);
    assert_string_equal(err.field, "/axes/cells_parallel");
    w->s.n_strategies = 0;
    w->s.axes[0] = (phev_axis){PHEV_AXIS_H2, 3, many};
    assert_int_equal(phev_sweep_check(&w->s, &err), -1);
    assert_string_equal(err.field, "/strategies");
    sweep_free(w);
}

/* Replacing early never lowers the cost once the forfeited life is charged, and a threshold of
 * 1 forfeits nothing. */
static void replacement_study_charges_forfeited_life(void **state) {
    (void)state;
    fixture *f = fixture_new("sedan-lfp", "udds", 0);
    f->vehicle.battery.wear.float_life_years = 0.3; /* short lives keep the test quick */
    phev_run_spec base = fixture_spec(f, PHEV_STRATEGY_CDCS);
    base.strategy.u_min_cs = 0.1;
    base.strategy.cs_band = 0.05;
    const double thr[3] = {0.5, 0.8, 1.0};
    phev_replace_row rows[3];
    phev_error err;
    assert_int_equal(phev_replace_study(&base, thr, 3, 0, rows, &err), 0);
    for (int i = 0; i < 3; i++) {
        assert_int_equal(rows[i].days, rows[0].days);
        assert_true(rows[i].replacements >= 1);
        assert_true(fabs(rows[i].total_with_forfeit - rows[i].total_without_forfeit -
                         rows[i].cost_forfeit) < 1e-9);
    }
    assert_true(rows[2].cost_forfeit == 0.0);
    assert_true(rows[0].cost_forfeit > rows[1].cost_forfeit);
    assert_true(rows[0].total_with_forfeit > rows[2].total_with_forfeit);
    double bad = 1.5;
    assert_int_equal(phev_replace_study(&base, &bad, 1, 10, rows, &err), -1);
    assert_string_equal(err.field, "/thresholds");
    fixture_free(f);
}

/* A lifetime cell, a replacement row and the twice-the-life horizon stop within one day of
 * being asked (issue 15: cancel and stop within one simulated day), and a callback that never
 * asks to stop changes nothing. */
static void whole_run_computations_stop_within_a_day(void **state) {
    (void)state;
    sweep_fixture *w = sweep_new();
    w->s.base.strategy = phev_strategy_default(PHEV_STRATEGY_CDCS);
    w->s.strategies[0] = PHEV_STRATEGY_CDCS;
    w->s.horizon = PHEV_HORIZON_LIFETIME;
    phev_sweep_cell plain, patient;
    phev_error err;
    assert_int_equal(phev_sweep_run_cell(&w->s, 3, &plain, &err), 0);
    assert_true(plain.days > 20);
    countdown c = {0, 12};
    phev_cancel cancel = {count_down, &c};
    w->s.base.cancel = &cancel;
    assert_int_equal(phev_sweep_run_cell(&w->s, 3, &patient, &err), -1);
    assert_string_equal(err.field, PHEV_CANCELLED_FIELD);
    assert_int_equal(c.asked, 12); /* once before each day: 11 days computed */
    countdown never = {0, 1 << 30};
    phev_cancel none = {count_down, &never};
    w->s.base.cancel = &none;
    assert_int_equal(phev_sweep_run_cell(&w->s, 3, &patient, &err), 0);
    assert_int_equal(never.asked, plain.days);
    assert_memory_equal(&patient, &plain, sizeof plain);

    c = (countdown){0, 5};
    w->s.base.cancel = &cancel;
    const double thr = 0.8;
    phev_replace_row row;
    int horizon;
    assert_int_equal(phev_replace_horizon(&w->s.base, 0, &horizon, &err), -1);
    assert_string_equal(err.field, PHEV_CANCELLED_FIELD);
    c = (countdown){0, 5};
    assert_int_equal(phev_replace_study(&w->s.base, &thr, 1, 30, &row, &err), -1);
    assert_string_equal(err.field, PHEV_CANCELLED_FIELD);
    assert_int_equal(c.asked, 5);
    sweep_free(w);
}

/* A bank-seed axis (a batch of runs over bank seeds): each cell is the run on the bank generated
 * with its seed, the seeds give different drives, and the axis needs a bank and whole seeds. */
static void a_bank_seed_axis_runs_each_seed_on_its_own_bank(void **state) {
    (void)state;
    sweep_fixture *w = sweep_new();
    phev_bank_params p;
    phev_bank_params_default(&p);
    phev_error err = {{0}, {0}};
    assert_int_equal(phev_cycle_builtin("udds-lsv", &p.seed_cycle, &err), 0);
    p.count = 6;
    p.target_km = 20.0;
    p.seed = 1;
    phev_bank base;
    assert_int_equal(phev_bank_generate(&p, &base, &err), 0);
    const double seeds[2] = {5, 9};
    w->s.n_axes = 1;
    w->s.axes[0] = (phev_axis){PHEV_AXIS_BANK_SEED, 2, seeds};
    w->s.strategies[0] = PHEV_STRATEGY_CDCS;
    w->s.horizon = PHEV_HORIZON_LIFETIME;
    w->s.base.max_days = 12;
    assert_int_equal(phev_sweep_check(&w->s, &err), -1); /* the fixture drives a cycle */
    assert_string_equal(err.field, "/axes/bank_seed");
    w->s.base.cycle = NULL;
    w->s.base.demand = NULL;
    w->s.base.bank = &base;
    assert_int_equal(phev_sweep_check(&w->s, &err), 0);
    phev_sweep_cell c[2];
    for (int i = 0; i < 2; i++) {
        assert_int_equal(phev_sweep_run_cell(&w->s, i, &c[i], &err), 0);
        assert_true(c[i].value[0] == seeds[i]);
        /* the run on a bank generated with the cell's seed, computed directly */
        phev_bank_params q = p;
        q.seed = (uint64_t)seeds[i];
        phev_bank own;
        assert_int_equal(phev_bank_generate(&q, &own, &err), 0);
        phev_run_spec spec = w->s.base;
        spec.bank = &own;
        spec.strategy.kind = PHEV_STRATEGY_CDCS;
        phev_summary sum;
        assert_int_equal(phev_run_to_end(&spec, 0, NULL, NULL, &sum, &err), 0);
        assert_int_equal(c[i].days, sum.days);
        assert_true(c[i].cost_total == sum.cost_total && c[i].h2_kg == sum.h2_kg);
        phev_bank_free(&own);
    }
    assert_int_equal(c[0].days, 12);
    assert_true(c[0].cost_total != c[1].cost_total); /* other seeds, other drives */
    const double half[1] = {1.5};
    w->s.axes[0] = (phev_axis){PHEV_AXIS_BANK_SEED, 1, half};
    assert_int_equal(phev_sweep_check(&w->s, &err), -1);
    assert_string_equal(err.field, "/axes/bank_seed");
    phev_bank_free(&base);
    phev_cycle_free(&p.seed_cycle);
    sweep_free(w);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(day_sweep_is_monotone_where_physics_demands),
        cmocka_unit_test(a_cells_day_is_the_day_it_was_computed_from),
        cmocka_unit_test(ratio_bounds_agree_with_a_dense_grid),
        cmocka_unit_test(sweep_limits_are_enforced),
        cmocka_unit_test(replacement_study_charges_forfeited_life),
        cmocka_unit_test(whole_run_computations_stop_within_a_day),
        cmocka_unit_test(a_bank_seed_axis_runs_each_seed_on_its_own_bank),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
