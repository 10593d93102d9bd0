/* The growing byte string (core/buffer.h) that request bodies, command output, the /metrics page
 * and CSV texts are built in: every byte put is there in order, the text stays a C string, and a
 * failed allocation is remembered and keeps what came before. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <stdio.h>
#include <string.h>

#include "buffer.h"

/* Many small pieces across several doublings hold exactly the bytes put, NULs inside included. */
static void test_pieces_kept_in_order(void **state) {
    (void)state;
    phev_buffer b = {0};
    size_t total = 0;
    for (int i = 0; i < 20000; i++) {
        char piece[3] = {(char)('a' + i % 26), (char)(i % 7 == 0 ? '\0' : 'x'), '.'};
        assert_int_equal(phev_buffer_put(&b, piece, sizeof piece), 0);
        total += sizeof piece;
        assert_int_equal(b.len, total);
        assert_true(b.cap > b.len);
        assert_int_equal(b.data[b.len], '\0');
    }
    for (int i = 0; i < 20000; i++) {
        assert_int_equal(b.data[3 * i], 'a' + i % 26);
        assert_int_equal(b.data[3 * i + 1], i % 7 == 0 ? '\0' : 'x');
    }
    assert_false(b.failed);
    phev_buffer_free(&b);
    assert_null(b.data);
    assert_int_equal(b.len, 0);
}

/* An empty put still makes a string: a command with no output reads as "". */
static void test_empty_put_is_a_string(void **state) {
    (void)state;
    phev_buffer b = {0};
    assert_int_equal(phev_buffer_put(&b, "", 0), 0);
    assert_non_null(b.data);
    assert_string_equal(b.data, "");
    phev_buffer_free(&b);
}

/* printf text equals snprintf's, including a piece longer than the first allocation. */
static void test_printf_matches_snprintf(void **state) {
    (void)state;
    phev_buffer b = {0};
    assert_int_equal(phev_buffer_printf(&b, "%s=%d;", "days", 2293), 0);
    char wide[10000];
    memset(wide, 'w', sizeof wide - 1);
    wide[sizeof wide - 1] = '\0';
    assert_int_equal(phev_buffer_printf(&b, "[%s]%.3f", wide, 0.5), 0);
    char expect[10100];
    int n = snprintf(expect, sizeof expect, "days=2293;[%s]0.500", wide);
    assert_int_equal(b.len, (size_t)n);
    assert_string_equal(b.data, expect);
    phev_buffer_free(&b);
}

/* A size that cannot be allocated fails, is remembered, and leaves the text as it was. */
static void test_failure_is_sticky_and_keeps_the_text(void **state) {
    (void)state;
    phev_buffer b = {0};
    assert_int_equal(phev_buffer_put(&b, "kept", 4), 0);
    assert_int_equal(phev_buffer_reserve(&b, (size_t)-1), -1);
    assert_true(b.failed);
    assert_int_equal(phev_buffer_put(&b, "lost", 4), -1);
    assert_int_equal(phev_buffer_printf(&b, "%d", 1), -1);
    assert_int_equal(b.len, 4);
    assert_string_equal(b.data, "kept");
    phev_buffer_free(&b);
    assert_false(b.failed);
    assert_int_equal(phev_buffer_put(&b, "again", 5), 0);
    assert_string_equal(b.data, "again");
    phev_buffer_free(&b);
}

/* A writer that fills the reserved space itself (a streamed answer read whole). */
static void test_reserve_then_fill(void **state) {
    (void)state;
    phev_buffer b = {0};
    for (int i = 0; i < 5; i++) {
        assert_int_equal(phev_buffer_reserve(&b, 70000), 0);
        assert_true(b.cap - b.len >= 70001);
        memset(b.data + b.len, '0' + i, 70000);
        b.len += 70000;
    }
    assert_int_equal(b.len, 350000);
    assert_int_equal(b.data[0], '0');
    assert_int_equal(b.data[349999], '4');
    phev_buffer_free(&b);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pieces_kept_in_order),
        cmocka_unit_test(test_empty_put_is_a_string),
        cmocka_unit_test(test_printf_matches_snprintf),
        cmocka_unit_test(test_failure_is_sticky_and_keeps_the_text),
        cmocka_unit_test(test_reserve_then_fill),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
