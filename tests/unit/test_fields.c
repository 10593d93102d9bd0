/* The day and summary field table (core/fields.h): it covers the summary struct, every summary
 * field round-trips through the service's stored state (server/run_state.h) and through JSON
 * (api/day_json.h); and the one key check of api/json_read.h refuses keys with a NUL byte in
 * every codec that uses it (the run snapshot included). */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdalign.h>
#include <string.h>

#include "day_json.h"
#include "fields.h"
#include "json_read.h"
#include "run_json.h"
#include "run_state.h"

static size_t field_size(const phev_field *f) {
    switch (f->kind) {
    case PHEV_FIELD_REAL:
        return sizeof(double);
    case PHEV_FIELD_INT:
    case PHEV_FIELD_BOOL:
        return sizeof(int);
    case PHEV_FIELD_LONG:
        return sizeof(long);
    case PHEV_FIELD_TEXT:
        return PHEV_CYCLE_NAME_MAX;
    case PHEV_FIELD_NAME:
        return sizeof(const char *);
    }
    return 0;
}

static size_t field_align(const phev_field *f) {
    switch (f->kind) {
    case PHEV_FIELD_REAL:
        return alignof(double);
    case PHEV_FIELD_INT:
    case PHEV_FIELD_BOOL:
        return alignof(int);
    case PHEV_FIELD_LONG:
        return alignof(long);
    case PHEV_FIELD_TEXT:
        return 1;
    case PHEV_FIELD_NAME:
        return alignof(const char *);
    }
    return 1;
}

static size_t round_up(size_t n, size_t a) {
    return (n + a - 1) / a * a;
}

/* The summary table lists the struct's members in order with nothing between them but the
 * padding their alignment requires: a member added to phev_summary and not to the table (which
 * would then be missing from the JSON and from the stored state) fails here. */
static void test_summary_table_covers_struct(void **state) {
    (void)state;
    size_t end = 0, max_align = 1;
    int n = 0;
    for (const phev_field *f = phev_summary_fields(); f->name; f++, n++) {
        size_t a = field_align(f);
        if (a > max_align) max_align = a;
        if (f->offset != round_up(end, a))
            fail_msg("summary field '%s' at offset %zu; the member before ends at %zu", f->name,
                     f->offset, end);
        end = f->offset + field_size(f);
    }
    assert_int_equal(sizeof(phev_summary), round_up(end, max_align));
    assert_true(n >= 19);
}

static void test_field_names_unique(void **state) {
    (void)state;
    const phev_field *tables[] = {phev_day_fields(), phev_summary_fields()};
    for (int t = 0; t < 2; t++)
        for (const phev_field *f = tables[t]; f->name; f++)
            for (const phev_field *g = f + 1; g->name; g++)
                assert_string_not_equal(f->name, g->name);
}

/* Every numeric field of the table set to its own value (integral where the kind is). */
static void fill_distinct(void *record, const phev_field *fields) {
    int i = 0;
    for (const phev_field *f = fields; f->name; f++, i++) {
        if (!phev_field_is_number(f)) continue;
        double v = f->kind == PHEV_FIELD_REAL   ? 1000.25 + i / 7.0
                   : f->kind == PHEV_FIELD_BOOL ? 1.0
                                                : 100.0 + i;
        phev_field_set(record, f, v);
    }
}

static void assert_fields_equal(const void *a, const void *b, const phev_field *fields) {
    for (const phev_field *f = fields; f->name; f++)
        if (phev_field_is_number(f) && phev_field_get(a, f) != phev_field_get(b, f))
            fail_msg("field '%s': %.17g, read back %.17g", f->name, phev_field_get(a, f),
                     phev_field_get(b, f));
}

static void test_every_summary_field_round_trips_run_state(void **state) {
    (void)state;
    phev_summary s, back;
    memset(&s, 0, sizeof s);
    fill_distinct(&s, phev_summary_fields());
    int numbers = 0;
    for (const phev_field *f = phev_summary_fields(); f->name; f++)
        numbers += phev_field_is_number(f);
    unsigned char blob[PHEV_SUMMARY_STATE_BYTES];
    size_t n = phev_summary_pack(&s, blob);
    assert_int_equal(n, 8 + 8 * (size_t)numbers);
    assert_int_equal(phev_summary_unpack(blob, n, &back), 0);
    assert_fields_equal(&s, &back, phev_summary_fields());
    assert_memory_equal(&s, &back, sizeof s); /* eol_reason is NULL in both */
    /* a blob of another length or tag (another version's) is refused, not misread */
    assert_int_equal(phev_summary_unpack(blob, n - 8, &back), -1);
    blob[0] ^= 1;
    assert_int_equal(phev_summary_unpack(blob, n, &back), -1);
}

static void test_summary_round_trips_json(void **state) {
    (void)state;
    phev_summary s, back;
    memset(&s, 0, sizeof s);
    fill_distinct(&s, phev_summary_fields());
    s.eol_reason = "fuelcell";
    json_t *j = phev_summary_to_json(&s, "ddp");
    assert_string_equal(json_string_value(json_object_get(j, "strategy")), "ddp");
    for (const phev_field *f = phev_summary_fields(); f->name; f++)
        assert_non_null(json_object_get(j, f->name));
    phev_summary_from_json(j, &back);
    json_decref(j);
    assert_fields_equal(&s, &back, phev_summary_fields());
    assert_ptr_equal(back.eol_reason, phev_run_end_reason_named("fuelcell"));
    assert_string_equal(back.eol_reason, "fuelcell");
}

static void test_day_round_trips_json(void **state) {
    (void)state;
    phev_day_result d, back;
    memset(&d, 0, sizeof d);
    fill_distinct(&d, phev_day_fields());
    snprintf(d.cycle, sizeof d.cycle, "%s", "udds");
    d.dp_gap = NAN; /* written as null, read back as NaN */
    json_t *j = phev_day_to_json(&d, NULL);
    assert_true(json_is_null(json_object_get(j, "dp_gap")));
    assert_true(json_is_boolean(json_object_get(j, "replaced")));
    assert_true(json_is_integer(json_object_get(j, "fc_starts")));
    phev_day_from_json(j, &back);
    json_decref(j);
    assert_true(isnan(back.dp_gap));
    back.dp_gap = d.dp_gap = 0.0;
    assert_fields_equal(&d, &back, phev_day_fields());
    assert_string_equal(back.cycle, "udds");
}

/* {"<key>\0x": 1, ...}: the key passes for "<key>" to strcmp. */
static json_t *with_nul_key(const char *key) {
    json_t *o = json_object();
    char k[64];
    size_t n = strlen(key);
    memcpy(k, key, n);
    memcpy(k + n, "\0x", 2);
    json_object_setn_new(o, k, n + 2, json_integer(1));
    return o;
}

static void test_run_snapshot_refuses_nul_key(void **state) {
    (void)state;
    json_t *snap = with_nul_key("max_days");
    json_object_set_new(snap, "format", json_string(PHEV_RUN_SNAPSHOT_FORMAT));
    phev_run_inputs in;
    phev_error err;
    assert_int_equal(phev_run_inputs_from_json(snap, &in, &err), -1);
    assert_string_equal(err.field, "/max_days");
    assert_non_null(strstr(err.message, "unknown field"));
    json_decref(snap);
}

static void test_key_check_two_lists(void **state) {
    (void)state;
    static const char *const a[] = {"name", NULL}, *const b[] = {"vehicle", NULL};
    json_t *o = json_pack("{s:i, s:i}", "name", 1, "vehicle", 2);
    phev_error err;
    assert_int_equal(phev_jread_known_keys2(o, "/x", a, b, &err), 0);
    assert_int_equal(phev_jread_known_keys(o, "/x", a, &err), -1);
    assert_string_equal(err.field, "/x/vehicle");
    json_decref(o);
    o = with_nul_key("name");
    assert_int_equal(phev_jread_known_keys2(o, "", a, b, &err), -1);
    assert_string_equal(err.field, "/name");
    json_decref(o);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_summary_table_covers_struct),
        cmocka_unit_test(test_field_names_unique),
        cmocka_unit_test(test_every_summary_field_round_trips_run_state),
        cmocka_unit_test(test_summary_round_trips_json),
        cmocka_unit_test(test_day_round_trips_json),
        cmocka_unit_test(test_run_snapshot_refuses_nul_key),
        cmocka_unit_test(test_key_check_two_lists),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
