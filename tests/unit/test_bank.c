/* Markov drive-cycle banks (model.md section 12): the chain, the walk, bank validation,
 * reproducibility, parameter errors and the JSON round trip. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bank.h"
#include "countdown.h"
#include "bank_json.h"
#include "markov.h"
#include "rng.h"

/* The 1000-cycle hwfet-161 preset, generated once for the tests that read it. */
static phev_bank preset;

static int setup_preset(void **state) {
    (void)state;
    phev_error err = {0};
    return phev_bank_preset("hwfet-161", &preset, &err);
}

static int teardown_preset(void **state) {
    (void)state;
    phev_bank_free(&preset);
    return 0;
}

static void builtin(const char *name, phev_cycle *c) {
    phev_error err = {0};
    assert_int_equal(phev_cycle_builtin(name, c, &err), 0);
}

/* Default parameters on a built-in seed; free p->seed_cycle afterwards. */
static void params_on(const char *seed, int count, double target_km, phev_bank_params *p) {
    phev_bank_params_default(p);
    builtin(seed, &p->seed_cycle);
    p->count = count;
    p->target_km = target_km;
}

static void small_bank(int count, phev_bank *b) {
    phev_bank_params p;
    params_on("hwfet", count, 161.0, &p);
    phev_error err = {0};
    assert_int_equal(phev_bank_generate(&p, b, &err), 0);
    phev_cycle_free(&p.seed_cycle);
}

static void assert_rows_stochastic(const phev_markov *m) {
    for (int s = 0; s < m->n_states; s++) {
        assert_true(m->row_start[s + 1] > m->row_start[s]); /* no empty row is left */
        double sum = 0.0;
        for (int e = m->row_start[s]; e < m->row_start[s + 1]; e++) {
            assert_true(m->prob[e] > 0.0 && m->prob[e] <= 1.0);
            sum += m->prob[e];
        }
        assert_true(fabs(sum - 1.0) <= 1e-12);
    }
}

static void test_rows_sum_to_one(void **state) {
    (void)state;
    const char *seeds[] = {"hwfet", "udds", "us06", "nycc", "la92", "commute"};
    for (size_t i = 0; i < sizeof seeds / sizeof seeds[0]; i++) {
        phev_cycle c;
        builtin(seeds[i], &c);
        phev_markov m;
        phev_error err = {0};
        assert_int_equal(phev_markov_estimate(&c, 2.0, 0.25, &m, &err), 0);
        assert_true(m.n_states > 10);
        assert_rows_stochastic(&m);
        phev_markov_free(&m);
        phev_cycle_free(&c);
    }
}

/* 5 s idle, 20 s at +1 m/s^2 to 72 km/h, 2 s at -1 m/s^2, `cruise` s at 64.8 km/h, then the
 * `tail` samples (km/h). */
static void synthetic(int cruise, const double *tail_kmh, int n_tail, phev_cycle *c) {
    double kmh[400];
    int n = 0;
    for (int k = 0; k < 5; k++) kmh[n++] = 0.0;
    for (int k = 1; k <= 20; k++) kmh[n++] = 3.6 * k;
    kmh[n++] = 68.4;
    for (int k = 0; k < cruise; k++) kmh[n++] = 64.8;
    for (int k = 0; k < n_tail; k++) kmh[n++] = tail_kmh[k];
    phev_error err = {0};
    assert_int_equal(phev_cycle_from_kmh(kmh, n, "synthetic", "/cycle", c, &err), 0);
}

static void test_absorbing_and_empty_rows_repaired(void **state) {
    (void)state;
    phev_cycle c;
    phev_markov m;
    phev_error err = {0};
    /* Ends cruising: the cruise state is only ever followed by itself. */
    synthetic(100, NULL, 0, &c);
    assert_int_equal(phev_markov_estimate(&c, 2.0, 0.25, &m, &err), 0);
    assert_int_equal(m.repaired_absorbing, 1);
    assert_int_equal(m.repaired_empty, 0);
    assert_rows_stochastic(&m);
    phev_markov_free(&m);
    phev_cycle_free(&c);
    /* Ends with a deceleration at speeds seen nowhere else: its state is never left. */
    const double tail[] = {61.2, 57.6};
    synthetic(100, tail, 2, &c);
    assert_int_equal(phev_markov_estimate(&c, 2.0, 0.25, &m, &err), 0);
    assert_int_equal(m.repaired_empty, 1);
    assert_int_equal(m.repaired_absorbing, 0);
    assert_rows_stochastic(&m);
    /* Such chains still walk to a target and stop there. */
    double *buf = malloc(PHEV_CYCLE_MAX_SAMPLES * sizeof *buf);
    phev_rng rng = phev_rng_stream(7, 0, 0);
    int n = phev_markov_walk(&m, &rng, 20000.0, buf, PHEV_CYCLE_MAX_SAMPLES);
    assert_true(n > 0);
    assert_true(buf[n - 1] == 0.0);
    free(buf);
    phev_markov_free(&m);
    phev_cycle_free(&c);
}

static void test_rng_streams(void **state) {
    (void)state;
    phev_rng a = phev_rng_stream(1, 2, 3), b = phev_rng_stream(1, 2, 3);
    phev_rng c = phev_rng_stream(1, 2, 4), d = phev_rng_stream(1, 3, 3);
    uint64_t xa = phev_rng_next(&a);
    assert_true(xa == phev_rng_next(&b));
    assert_true(xa != phev_rng_next(&c));
    assert_true(xa != phev_rng_next(&d));
    double sum = 0.0;
    for (int i = 0; i < 100000; i++) {
        double u = phev_rng_uniform(&a);
        assert_true(u >= 0.0 && u < 1.0);
        sum += u;
    }
    assert_true(fabs(sum / 100000 - 0.5) < 0.01);
}

static void assert_same_cycle(const phev_cycle *x, const phev_cycle *y) {
    assert_int_equal(x->n, y->n);
    assert_string_equal(x->name, y->name);
    assert_memory_equal(x->speed_ms, y->speed_ms, (size_t)x->n * sizeof *x->speed_ms);
}

static void test_same_index_same_cycle(void **state) {
    (void)state;
    phev_bank a, b;
    small_bank(12, &a);
    small_bank(12, &b); /* generated again from the same parameters */
    assert_memory_equal(a.attempts, b.attempts, 12 * sizeof *a.attempts);
    phev_error err = {0};
    for (int i = 0; i < 12; i += 5) {
        phev_cycle x, y, z;
        assert_int_equal(phev_bank_cycle(&a, i, &x, &err), 0);
        assert_int_equal(phev_bank_cycle(&a, i, &y, &err), 0);
        assert_int_equal(phev_bank_cycle(&b, i, &z, &err), 0);
        assert_same_cycle(&x, &y);
        assert_same_cycle(&x, &z);
        phev_cycle_free(&x);
        phev_cycle_free(&y);
        phev_cycle_free(&z);
    }
    phev_bank_free(&a);
    phev_bank_free(&b);
}

static void test_indices_differ(void **state) {
    (void)state;
    phev_error err = {0};
    phev_cycle x, y;
    assert_int_equal(phev_bank_cycle(&preset, 0, &x, &err), 0);
    for (int i = 1; i < 20; i++) {
        assert_int_equal(phev_bank_cycle(&preset, i, &y, &err), 0);
        int n = x.n < y.n ? x.n : y.n;
        assert_true(x.n != y.n || memcmp(x.speed_ms, y.speed_ms, (size_t)n * sizeof(double)));
        phev_cycle_free(&y);
    }
    phev_cycle_free(&x);
}

static void test_cycle_names(void **state) {
    (void)state;
    phev_error err = {0};
    phev_cycle c;
    assert_string_equal(preset.name, "hwfet-161");
    assert_int_equal(phev_bank_cycle(&preset, 17, &c, &err), 0);
    assert_string_equal(c.name, "hwfet-161#17");
    assert_int_equal(c.n_pauses, 0);
    phev_cycle_free(&c);
    assert_int_equal(phev_bank_cycle(&preset, 1000, &c, &err), -1);
    assert_string_equal(err.field, "/index");
    assert_int_equal(phev_bank_cycle(&preset, -1, &c, &err), -1);
}

/* Every cycle: target distance within 0.5 km, starts and ends at rest, speeds in [0, cap],
 * accelerations in the seed's range (to rounding: v_{k+1} - v_k is recomputed from speeds). */
static void test_cycles_valid(void **state) {
    (void)state;
    const phev_markov *m = &preset.chain;
    assert_true(fabs(m->speed_cap_ms - 1.05 * m->speed_max_ms) < 1e-12);
    phev_error err = {0};
    for (int i = 0; i < preset.params.count; i++) {
        phev_cycle c;
        assert_int_equal(phev_bank_cycle(&preset, i, &c, &err), 0);
        assert_true(fabs(phev_cycle_distance_m(&c) / 1000.0 - 161.0) <= 0.5);
        assert_true(phev_cycle_distance_m(&c) / 1000.0 == preset.stats[i].distance_km);
        assert_true(c.speed_ms[0] == 0.0 && c.speed_ms[c.n - 1] == 0.0);
        for (int k = 0; k < c.n; k++) {
            assert_true(c.speed_ms[k] >= 0.0 && c.speed_ms[k] <= m->speed_cap_ms);
            if (k + 1 == c.n) break;
            double a = c.speed_ms[k + 1] - c.speed_ms[k];
            assert_true(a >= m->accel_min_ms2 - 1e-9 && a <= m->accel_max_ms2 + 1e-9);
        }
        phev_cycle_free(&c);
    }
}

static double rel(double x, double ref) {
    return fabs(x / ref - 1.0);
}

/* Every cycle passed its tolerances, and the bank as a whole is close to its seed. */
static void test_preset_statistics(void **state) {
    (void)state;
    const phev_cycle_stats *s = &preset.seed_stats, *m = &preset.mean_stats;
    const phev_bank_tolerances *t = &preset.params.tol;
    assert_int_equal(preset.params.count, 1000);
    assert_true(preset.params.seed == 1);
    long attempts = 0;
    for (int i = 0; i < 1000; i++) {
        const phev_cycle_stats *c = &preset.stats[i];
        attempts += preset.attempts[i];
        assert_true(rel(c->mean_speed_kmh, s->mean_speed_kmh) <= t->mean_speed_rel);
        assert_true(rel(c->max_speed_kmh, s->max_speed_kmh) <= t->max_speed_rel);
        assert_true(rel(c->rms_accel_ms2, s->rms_accel_ms2) <= t->rms_accel_rel);
        assert_true(fabs(c->idle_fraction - s->idle_fraction) <= t->idle_fraction_abs);
        assert_true(rel(c->pke_ms2, s->pke_ms2) <= t->pke_rel);
        assert_true(c->freq_distance <= t->freq_distance_max);
    }
    assert_true(attempts == preset.rejections);
    assert_true(preset.rejections < 100); /* tolerances reject outliers, not the bulk */
    /* HWFET itself: 765 s, 16.51 km, 96.4 km/h top speed. */
    assert_true(fabs(s->distance_km - 16.5065) < 1e-3);
    assert_true(fabs(s->max_speed_kmh - 96.3997) < 1e-3);
    assert_true(s->freq_distance == 0.0);
    /* The bank's means against the seed's. */
    assert_true(rel(m->mean_speed_kmh, s->mean_speed_kmh) < 0.03);
    assert_true(rel(m->max_speed_kmh, s->max_speed_kmh) < 0.01);
    assert_true(rel(m->rms_accel_ms2, s->rms_accel_ms2) < 0.10);
    assert_true(fabs(m->idle_fraction - s->idle_fraction) < 0.001);
    assert_true(rel(m->pke_ms2, s->pke_ms2) < 0.06);
    assert_true(m->freq_distance < 0.2);
    assert_true(fabs(m->distance_km - 161.0) < 0.05);
}

static void test_index_for_day(void **state) {
    (void)state;
    assert_int_equal(phev_bank_index_for_day(&preset, 0), -1);
    char *seen = calloc(1000, 1);
    int distinct = 0;
    for (int day = 1; day <= 5000; day++) {
        int i = phev_bank_index_for_day(&preset, day);
        assert_true(i >= 0 && i < 1000);
        assert_int_equal(i, phev_bank_index_for_day(&preset, day));
        distinct += !seen[i];
        seen[i] = 1;
    }
    assert_true(distinct > 950); /* 5000 uniform draws from 1000 leave ~7 unseen */
    free(seen);
}

static void expect_error(const phev_bank_params *p, const char *field) {
    phev_bank b;
    phev_error err = {0};
    assert_int_equal(phev_bank_generate(p, &b, &err), -1);
    assert_string_equal(err.field, field);
    assert_true(err.message[0] != '\0');
    assert_null(b.attempts);
}

/* phev_bank_check refuses what generate refuses before walking, and passes what only the
 * attempts can fail. */
static void expect_bank_check(const phev_bank_params *p, const char *field) {
    phev_error err = {0};
    int rc = phev_bank_check(p, &err);
    if (!field) {
        assert_int_equal(rc, 0);
        return;
    }
    assert_int_equal(rc, -1);
    assert_string_equal(err.field, field);
}

static void test_invalid_params(void **state) {
    (void)state;
    phev_bank_params p;
    params_on("hwfet", 3, 161.0, &p);
    p.count = 0;
    expect_error(&p, "/count");
    p.count = PHEV_BANK_MAX_COUNT + 1;
    expect_error(&p, "/count");
    p.count = 3;
    p.target_km = 0.0;
    expect_error(&p, "/target_km");
    p.target_km = -5.0;
    expect_error(&p, "/target_km");
    p.target_km = 1000.5;
    expect_error(&p, "/target_km");
    p.target_km = NAN;
    expect_error(&p, "/target_km");
    p.target_km = 161.0;
    p.seed = PHEV_BANK_SEED_MAX + 1;
    expect_error(&p, "/seed");
    p.seed = 1;
    p.speed_bin_kmh = 0.0;
    expect_error(&p, "/speed_bin_kmh");
    p.speed_bin_kmh = 2.0;
    p.accel_bin_ms2 = -1.0;
    expect_error(&p, "/accel_bin_ms2");
    p.accel_bin_ms2 = 0.25;
    p.max_attempts = 0;
    expect_error(&p, "/max_attempts");
    p.max_attempts = 50;
    p.tol.pke_rel = -0.1;
    expect_error(&p, "/tolerances/pke_rel");
    p.tol.pke_rel = PHEV_BANK_TOL_PKE;
    /* A tolerance nothing can meet: each index gives up after max_attempts. */
    p.tol.mean_speed_rel = 0.0;
    p.max_attempts = 3;
    expect_error(&p, "/tolerances/mean_speed_rel");
    expect_bank_check(&p, NULL); /* only generating tells */
    {
        phev_bank b;
        phev_error err = {0};
        assert_int_equal(phev_bank_generate(&p, &b, &err), -1);
        assert_non_null(strstr(err.message, "seed cycle 'hwfet'")); /* issue 15: named */
    }
    p.max_attempts = 0;
    expect_bank_check(&p, "/max_attempts");
    phev_cycle_free(&p.seed_cycle);

    /* NYCC averages 11.4 km/h: 24 h cover ~270 km. */
    params_on("nycc", 3, 500.0, &p);
    expect_error(&p, "/target_km");
    expect_bank_check(&p, "/target_km");
    phev_cycle_free(&p.seed_cycle);

    /* 10 s idle, 30 s of driving: too little to estimate from. */
    phev_bank_params_default(&p);
    double kmh[50] = {0};
    for (int k = 10; k < 40; k++) kmh[k] = 20.0 - fabs(25.0 - k);
    phev_error err = {0};
    assert_int_equal(phev_cycle_from_kmh(kmh, 50, "short", "/cycle", &p.seed_cycle, &err), 0);
    expect_error(&p, "/seed_cycle");
    phev_cycle_free(&p.seed_cycle);

    /* A seed that never leaves standstill cannot teach a walk from rest. */
    phev_bank_params_default(&p);
    double cruise[200];
    for (int k = 0; k < 200; k++) cruise[k] = 50.0 + 10.0 * sin(k / 10.0);
    assert_int_equal(phev_cycle_from_kmh(cruise, 200, "cruise", "/cycle", &p.seed_cycle, &err), 0);
    expect_error(&p, "/seed_cycle");
    phev_cycle_free(&p.seed_cycle);
}

/* Generation stops at the first attempt after the callback says so, leaves nothing allocated,
 * and a callback that never says stop changes nothing (bit-identical bank). */
static void test_generation_stops_when_asked(void **state) {
    (void)state;
    phev_bank_params p;
    params_on("hwfet", 20, 161.0, &p);
    countdown c = {0, 7};
    phev_cancel cancel = {count_down, &c};
    phev_bank b;
    phev_error err = {0};
    assert_int_equal(phev_bank_generate_until(&p, &cancel, &b, &err), -1);
    assert_string_equal(err.field, PHEV_CANCELLED_FIELD);
    assert_int_equal(c.asked, 7); /* asked once per attempt, not once more */
    assert_null(b.attempts);
    countdown never = {0, 1 << 30};
    phev_cancel patient = {count_down, &never};
    phev_bank with, without;
    assert_int_equal(phev_bank_generate_until(&p, &patient, &with, &err), 0);
    assert_int_equal(phev_bank_generate(&p, &without, &err), 0);
    assert_int_equal(never.asked, 20 + (int)with.rejections);
    assert_memory_equal(with.attempts, without.attempts, 20 * sizeof *with.attempts);
    assert_memory_equal(with.stats, without.stats, 20 * sizeof *with.stats);
    phev_bank_free(&with);
    phev_bank_free(&without);
    phev_cycle_free(&p.seed_cycle);
}

static void test_presets(void **state) {
    (void)state;
    const char *const *names = phev_bank_preset_names();
    assert_string_equal(names[0], "hwfet-161");
    assert_null(names[1]);
    phev_bank b;
    phev_error err = {0};
    assert_int_equal(phev_bank_preset("nope", &b, &err), -1);
    assert_string_equal(err.field, "/bank");
}

static void assert_same_bank(const phev_bank *a, const phev_bank *b) {
    assert_string_equal(a->name, b->name);
    const phev_cycle *sa = &a->params.seed_cycle, *sb = &b->params.seed_cycle;
    assert_string_equal(sa->name, sb->name);
    assert_int_equal(sa->n, sb->n);
    assert_memory_equal(sa->speed_ms, sb->speed_ms, (size_t)sa->n * sizeof(double));
    assert_int_equal(a->params.count, b->params.count);
    assert_true(a->params.target_km == b->params.target_km);
    assert_true(a->params.seed == b->params.seed);
    assert_true(a->params.speed_bin_kmh == b->params.speed_bin_kmh);
    assert_true(a->params.accel_bin_ms2 == b->params.accel_bin_ms2);
    assert_int_equal(a->params.max_attempts, b->params.max_attempts);
    assert_memory_equal(&a->params.tol, &b->params.tol, sizeof a->params.tol);
    assert_memory_equal(a->attempts, b->attempts, (size_t)a->params.count * sizeof(int));
    assert_memory_equal(a->stats, b->stats, (size_t)a->params.count * sizeof *a->stats);
    assert_memory_equal(&a->seed_stats, &b->seed_stats, sizeof a->seed_stats);
    assert_memory_equal(&a->mean_stats, &b->mean_stats, sizeof a->mean_stats);
    assert_true(a->rejections == b->rejections);
    phev_error err = {0};
    for (int i = 0; i < a->params.count; i++) {
        phev_cycle x, y;
        assert_int_equal(phev_bank_cycle(a, i, &x, &err), 0);
        assert_int_equal(phev_bank_cycle(b, i, &y, &err), 0);
        assert_same_cycle(&x, &y);
        phev_cycle_free(&x);
        phev_cycle_free(&y);
    }
}

static void test_json_round_trip(void **state) {
    (void)state;
    phev_bank a, b, c;
    phev_error err = {0};
    /* A seed with an uneven km/h form: its speeds must still come back to the bit. */
    phev_bank_params p;
    params_on("udds", 30, 61.7, &p);
    for (int k = 0; k < p.seed_cycle.n; k++) p.seed_cycle.speed_ms[k] *= 1.0 + 1e-9 * (k % 7);
    assert_int_equal(phev_bank_generate(&p, &a, &err), 0);
    phev_cycle_free(&p.seed_cycle);

    json_t *j = phev_bank_to_json(&a);
    assert_non_null(j);
    char *text = json_dumps(j, PHEV_JSON_FLAGS);
    json_decref(j);
    json_error_t jerr;
    json_t *back = json_loads(text, 0, &jerr);
    assert_non_null(back);
    assert_int_equal(phev_bank_from_json(back, &b, &err), 0);
    json_decref(back);
    free(text);
    assert_same_bank(&a, &b);

    /* And through a file, restoring from params + attempts alone. */
    char path[] = "/tmp/phevlife-bank-XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    assert_int_equal(phev_bank_save_json(&b, path, &err), 0);
    assert_int_equal(phev_bank_load_json(path, &c, &err), 0);
    remove(path);
    assert_same_bank(&a, &c);
    phev_bank d;
    assert_int_equal(phev_bank_restore(&a.params, a.attempts, a.params.count, &d, &err), 0);
    assert_same_bank(&a, &d);
    phev_bank_free(&a);
    phev_bank_free(&b);
    phev_bank_free(&c);
    phev_bank_free(&d);
}

/* Loads `text` as a bank and expects an error at `field`. */
static void expect_json_error(json_t *j, const char *field) {
    phev_bank b;
    phev_error err = {0};
    assert_int_equal(phev_bank_from_json(j, &b, &err), -1);
    assert_string_equal(err.field, field);
    assert_null(b.attempts);
}

static void test_json_errors(void **state) {
    (void)state;
    phev_bank a;
    small_bank(5, &a);
    json_t *j;
#define MUTATE(stmt, field)                                                                        \
    do {                                                                                           \
        j = phev_bank_to_json(&a);                                                                 \
        stmt;                                                                                      \
        expect_json_error(j, field);                                                               \
        json_decref(j);                                                                            \
    } while (0)
    MUTATE(json_object_set_new(j, "bogus", json_true()), "/bogus");
    MUTATE(json_object_set_new(j, "a/b~", json_true()), "/a~1b~0");
    MUTATE(json_object_set_new(j, "format", json_string("other")), "/format");
    MUTATE(json_object_del(j, "attempts"), "/attempts");
    MUTATE(json_object_set_new(j, "count", json_string("5")), "/count");
    MUTATE(json_object_set_new(j, "count", json_integer(0)), "/count");
    MUTATE(json_object_set_new(j, "target_km", json_real(0.0)), "/target_km");
    MUTATE(json_object_set_new(j, "seed", json_integer(-1)), "/seed");
    MUTATE(json_object_set_new(j, "name", json_string("other")), "/name");
    MUTATE(json_object_set_new(json_object_get(j, "tolerances"), "x", json_real(1)),
           "/tolerances/x");
    MUTATE(json_object_set_new(json_object_get(j, "tolerances"), "pke_rel", json_string("a")),
           "/tolerances/pke_rel");
    MUTATE(json_array_set_new(json_object_get(j, "attempts"), 3, json_integer(-1)), "/attempts/3");
    MUTATE(json_array_set_new(json_object_get(j, "attempts"), 2, json_real(0.5)), "/attempts/2");
    MUTATE(json_array_remove(json_object_get(j, "attempts"), 0), "/attempts");
    MUTATE(json_array_set_new(json_object_get(j, "seed_speed_kmh"), 5, json_string("x")),
           "/seed_speed_kmh/5");
    MUTATE(json_array_set_new(json_object_get(j, "seed_speed_kmh"), 5, json_real(-3.0)),
           "/seed_speed_kmh");
    MUTATE(json_array_clear(json_object_get(j, "seed_speed_kmh")), "/seed_speed_kmh");
    MUTATE(json_object_set_new(json_object_get(j, "stats"), "rejections", json_integer(99)),
           "/stats/rejections");
    MUTATE(json_object_set_new(json_object_get(json_object_get(j, "stats"), "mean"), "pke_ms2",
                               json_real(0.5)),
           "/stats/mean/pke_ms2");
    MUTATE(
        json_array_set_new(json_object_get(json_object_get(json_object_get(j, "stats"), "cycles"),
                                           "mean_speed_kmh"),
                           2, json_real(1.0)),
        "/stats/cycles/mean_speed_kmh/2");
#undef MUTATE
    /* A definition without statistics restores too. */
    j = phev_bank_to_json(&a);
    json_object_del(j, "stats");
    json_object_del(j, "name");
    phev_bank b;
    phev_error err = {0};
    assert_int_equal(phev_bank_from_json(j, &b, &err), 0);
    assert_memory_equal(&a.mean_stats, &b.mean_stats, sizeof a.mean_stats);
    json_decref(j);
    phev_bank_free(&b);
    assert_int_equal(phev_bank_load_json("/nonexistent/bank.json", &b, &err), -1);
    phev_bank_free(&a);
}

static void test_csv(void **state) {
    (void)state;
    phev_error err = {0};
    phev_cycle c, back;
    assert_int_equal(phev_bank_cycle(&preset, 3, &c, &err), 0);
    FILE *f = tmpfile();
    assert_non_null(f);
    assert_int_equal(phev_cycle_write_csv(&c, f, &err), 0);
    long size = ftell(f);
    rewind(f);
    char *text = calloc((size_t)size + 1, 1);
    assert_int_equal(fread(text, 1, (size_t)size, f), (size_t)size);
    fclose(f);
    assert_int_equal(strncmp(text, "time_s,speed_kmh\n0,0\n1,", 23), 0);
    assert_int_equal(phev_cycle_from_csv(text, "back", &back, &err), 0);
    assert_int_equal(back.n, c.n);
    for (int k = 0; k < c.n; k++) assert_true(fabs(back.speed_ms[k] - c.speed_ms[k]) <= 1e-13);
    free(text);
    phev_cycle_free(&c);
    phev_cycle_free(&back);
}

/* A cycle read from km/h (a CSV file, an upload, a built-in) writes out as CSV and reads back
 * bit-identical (issue 15, found by fuzzing: 1.5 and 12.25 km/h came back an ulp off). */
static void test_csv_round_trip_is_exact(void **state) {
    (void)state;
    phev_error err = {0};
    phev_cycle c, back;
    assert_int_equal(
        phev_cycle_from_csv("time_s,speed_kmh\n0,0\n1,1.5\n2,12.25\n3,0.1\n4,0\n", "t", &c, &err),
        0);
    phev_cycle built;
    assert_int_equal(phev_cycle_builtin("us06", &built, &err), 0);
    const phev_cycle *cycles[2] = {&c, &built};
    for (int i = 0; i < 2; i++) {
        char *text = NULL;
        size_t len = 0;
        FILE *f = open_memstream(&text, &len);
        assert_int_equal(phev_cycle_write_csv(cycles[i], f, &err), 0);
        fclose(f);
        assert_int_equal(phev_cycle_from_csv(text, "back", &back, &err), 0);
        assert_int_equal(back.n, cycles[i]->n);
        assert_memory_equal(back.speed_ms, cycles[i]->speed_ms, (size_t)back.n * sizeof(double));
        phev_cycle_free(&back);
        free(text);
    }
    phev_cycle_free(&c);
    phev_cycle_free(&built);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_rows_sum_to_one),
        cmocka_unit_test(test_absorbing_and_empty_rows_repaired),
        cmocka_unit_test(test_rng_streams),
        cmocka_unit_test(test_same_index_same_cycle),
        cmocka_unit_test(test_indices_differ),
        cmocka_unit_test(test_cycle_names),
        cmocka_unit_test(test_cycles_valid),
        cmocka_unit_test(test_preset_statistics),
        cmocka_unit_test(test_index_for_day),
        cmocka_unit_test(test_invalid_params),
        cmocka_unit_test(test_generation_stops_when_asked),
        cmocka_unit_test(test_presets),
        cmocka_unit_test(test_json_round_trip),
        cmocka_unit_test(test_json_errors),
        cmocka_unit_test(test_csv),
        cmocka_unit_test(test_csv_round_trip_is_exact),
    };
    return cmocka_run_group_tests(tests, setup_preset, teardown_preset);
}
