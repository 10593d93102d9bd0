/* The vehicle and price JSON codec: exact round trips, partial files, and errors that name the
 * offending field's JSON pointer. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "vehicle_json.h"
#include "wear_curves.h"

/* ------------------------------------------------------------------------------------------ */
/* Helpers                                                                                    */

static json_t *parse(const char *text) {
    json_error_t je;
    json_t *j = json_loads(text, 0, &je);
    if (!j) fail_msg("test JSON does not parse: %s (line %d)", je.text, je.line);
    return j;
}

static int vehicle_from_text(const char *text, phev_vehicle *v, phev_error *err) {
    json_t *j = parse(text);
    int rc = phev_vehicle_from_json(j, v, err);
    json_decref(j);
    return rc;
}

/* The decoding of text must fail, naming field. */
static void expect_vehicle_error(const char *text, const char *field) {
    phev_vehicle v;
    phev_error err = {"", ""};
    assert_int_equal(vehicle_from_text(text, &v, &err), -1);
    assert_string_equal(err.field, field);
    assert_true(err.message[0] != '\0');
}

static json_t *preset_json(const char *name) {
    phev_vehicle v;
    assert_int_equal(phev_vehicle_preset(name, &v, NULL), 0);
    json_t *j = phev_vehicle_to_json(&v);
    assert_non_null(j);
    return j;
}

/* A complete preset as JSON, with one field of one group removed, must fail naming it. */
static void expect_missing(const char *group, const char *field, const char *pointer) {
    json_t *j = preset_json("sedan-lfp");
    if (field)
        assert_int_equal(json_object_del(json_object_get(j, group), field), 0);
    else
        assert_int_equal(json_object_del(j, group), 0);
    phev_vehicle v;
    phev_error err = {"", ""};
    assert_int_equal(phev_vehicle_from_json(j, &v, &err), -1);
    assert_string_equal(err.field, pointer);
    assert_non_null(strstr(err.message, "missing"));
    json_decref(j);
}

static void assert_same_bits(const double *a, const double *b, size_t n, const char *what) {
    if (memcmp(a, b, n * sizeof *a)) fail_msg("%s differs after the round trip", what);
}

/* Every schema parameter, whole arrays included (points past n must stay 0 as well). */
static void assert_same_vehicle(const phev_vehicle *a, const phev_vehicle *b) {
    assert_string_equal(a->name, b->name);
    for (const phev_param *p = phev_vehicle_params(); p->name; p++) {
        const char *pa = (const char *)a + p->offset, *pb = (const char *)b + p->offset;
        switch (p->kind) {
        case PHEV_PARAM_NUMBER:
            assert_same_bits((const double *)pa, (const double *)pb, 1, p->name);
            break;
        case PHEV_PARAM_INT:
        case PHEV_PARAM_ENUM:
            assert_int_equal(*(const int *)pa, *(const int *)pb);
            break;
        case PHEV_PARAM_TABLE: {
            const phev_table *ta = (const phev_table *)pa, *tb = (const phev_table *)pb;
            assert_int_equal(ta->n, tb->n);
            assert_same_bits(ta->x, tb->x, PHEV_TABLE_MAX, p->name);
            assert_same_bits(ta->y, tb->y, PHEV_TABLE_MAX, p->name);
            break;
        }
        case PHEV_PARAM_MAP: {
            const phev_map *ma = (const phev_map *)pa, *mb = (const phev_map *)pb;
            assert_int_equal(ma->nx, mb->nx);
            assert_int_equal(ma->ny, mb->ny);
            assert_same_bits(ma->x, mb->x, PHEV_MAP_MAX, p->name);
            assert_same_bits(ma->y, mb->y, PHEV_MAP_MAX, p->name);
            assert_same_bits(&ma->z[0][0], &mb->z[0][0], PHEV_MAP_MAX * PHEV_MAP_MAX, p->name);
            break;
        }
        }
    }
}

/* v -> text -> parsed -> vehicle, which must equal v in every bit; returns the text. */
static char *round_trip(const phev_vehicle *v, int indent, phev_vehicle *back) {
    json_t *j = phev_vehicle_to_json(v);
    assert_non_null(j);
    char *text = phev_json_dump(j, indent);
    json_decref(j);
    assert_non_null(text);
    memset(back, 0, sizeof *back);
    phev_error err = {"", ""};
    if (vehicle_from_text(text, back, &err))
        fail_msg("round trip rejected at %s: %s", err.field, err.message);
    assert_same_vehicle(v, back);
    return text;
}

/* A temporary file holding text; its name (in buf) ends in ".json". */
static void write_temp_json(char *buf, size_t size, const char *text) {
    snprintf(buf, size, "/tmp/phev_test_XXXXXX.json");
    int fd = mkstemps(buf, 5);
    assert_true(fd >= 0);
    size_t len = strlen(text);
    assert_int_equal(write(fd, text, len), (ssize_t)len);
    close(fd);
}

/* ------------------------------------------------------------------------------------------ */
/* Vehicles: round trips                                                                      */

static void test_presets_round_trip_bit_exact(void **state) {
    (void)state;
    for (const char *const *name = phev_vehicle_preset_names(); *name; name++) {
        phev_vehicle v, back;
        memset(&v, 0, sizeof v);
        assert_int_equal(phev_vehicle_preset(*name, &v, NULL), 0);
        for (int indent = 0; indent <= 2; indent += 2) {
            char *text = round_trip(&v, indent, &back);
            assert_memory_equal(&v, &back, sizeof v);
            /* and the decoded vehicle encodes to the very same text */
            json_t *again = phev_vehicle_to_json(&back);
            char *text2 = phev_json_dump(again, indent);
            assert_string_equal(text, text2);
            free(text2);
            json_decref(again);
            free(text);
        }
    }
}

/* Values that 15 or 16 significant digits would not bring back. */
static void test_awkward_doubles_round_trip(void **state) {
    (void)state;
    phev_vehicle v, back;
    assert_int_equal(phev_vehicle_preset("sedan-lfp", &v, NULL), 0);
    v.drivetrain.drag_coefficient = 0.1 + 0.2;
    v.drivetrain.mass_kg = nextafter(1721.0, 2000.0);
    v.drivetrain.grade_percent = -0.0;
    v.battery.cell_capacity_ah = 1.0 / 3.0;
    v.battery.wear.activation_energy_j_mol = 47000.0 + 1e-11;
    v.battery.ocv_v.y[3] = nextafter(v.battery.ocv_v.y[3], 0.0);
    free(round_trip(&v, 0, &back));
    assert_true(signbit(back.drivetrain.grade_percent));

    /* the dump helper alone, on the extremes of the double range */
    const double extremes[] = {DBL_MAX, DBL_MIN, 5e-324, -DBL_MAX, 0.1, 2.0 / 3.0};
    json_t *a = json_array();
    for (size_t i = 0; i < sizeof extremes / sizeof extremes[0]; i++)
        json_array_append_new(a, json_real(extremes[i]));
    char *text = phev_json_dump(a, 0);
    json_decref(a);
    json_t *b = parse(text);
    for (size_t i = 0; i < sizeof extremes / sizeof extremes[0]; i++) {
        double d = json_real_value(json_array_get(b, i));
        assert_memory_equal(&d, &extremes[i], sizeof d);
    }
    json_decref(b);
    free(text);
}

static void test_to_json_layout(void **state) {
    (void)state;
    json_t *j = preset_json("sedan-lfp");
    assert_string_equal(json_string_value(json_object_get(j, "name")), "sedan-lfp");
    json_t *battery = json_object_get(j, "battery");
    assert_true(json_is_integer(json_object_get(battery, "n_series")));
    assert_true(json_is_real(json_object_get(battery, "cell_capacity_ah")));
    assert_true(json_is_real(json_object_get(battery, "eol_capacity"))); /* wear is flattened */
    json_t *ocv = json_object_get(battery, "ocv_v");
    assert_int_equal(json_array_size(json_object_get(ocv, "x")), 13);
    json_t *map = json_object_get(json_object_get(j, "drivetrain"), "motor_efficiency");
    json_t *z = json_object_get(map, "z");
    assert_int_equal(json_array_size(z), json_array_size(json_object_get(map, "x")));
    assert_int_equal(json_array_size(json_array_get(z, 0)),
                     json_array_size(json_object_get(map, "y")));
    int params = 0;
    for (const phev_param *p = phev_vehicle_params(); p->name; p++) {
        assert_non_null(json_object_get(json_object_get(j, p->group), p->name));
        params++;
    }
    size_t fields = 0;
    const char *group;
    json_t *members;
    json_object_foreach(j, group, members) {
        if (json_is_object(members)) fields += json_object_size(members);
    }
    assert_int_equal(fields, params);
    char *compact = phev_json_dump(j, 0);
    assert_null(strchr(compact, '\n'));
    free(compact);
    json_decref(j);
}

static void test_to_json_refuses_nan(void **state) {
    (void)state;
    phev_vehicle v;
    assert_int_equal(phev_vehicle_preset("sedan-lfp", &v, NULL), 0);
    v.battery.ocv_v.y[2] = NAN;
    assert_null(phev_vehicle_to_json(&v));
    v.battery.ocv_v.y[2] = 3.0;
    v.charger.cutoff_c_rate = INFINITY;
    assert_null(phev_vehicle_to_json(&v));
}

/* ------------------------------------------------------------------------------------------ */
/* Vehicles: partial files                                                                    */

static void test_partial_overrides_one_field(void **state) {
    (void)state;
    phev_vehicle expected, v;
    memset(&v, 0, sizeof v);
    assert_int_equal(phev_vehicle_preset("sedan-lfp", &expected, NULL), 0);
    expected.battery.n_parallel = 4;
    phev_error err = {"", ""};
    assert_int_equal(
        vehicle_from_text("{\"base\":\"sedan-lfp\",\"battery\":{\"n_parallel\":4}}", &v, &err), 0);
    assert_same_vehicle(&expected, &v);
    assert_memory_equal(&expected, &v, sizeof v);
}

static void test_partial_overrides_table_and_name(void **state) {
    (void)state;
    phev_vehicle expected, v;
    assert_int_equal(phev_vehicle_preset("lsv-leadacid", &expected, NULL), 0);
    static const double x[] = {0.0, 1.0}, y[] = {0.9, 0.92};
    expected.charger.efficiency = phev_table_make(2, x, y);
    snprintf(expected.name, sizeof expected.name, "%s", "my truck");
    expected.battery.n_series = 40;
    phev_error err = {"", ""};
    assert_int_equal(
        vehicle_from_text("{\"base\":\"lsv-leadacid\",\"name\":\"my truck\","
                          "\"battery\":{\"n_series\":40.0},"
                          "\"charger\":{\"efficiency\":{\"x\":[0,1],\"y\":[0.9,0.92]}}}",
                          &v, &err),
        0);
    assert_same_vehicle(&expected, &v);
}

static void test_complete_vehicle_needs_no_base(void **state) {
    (void)state;
    json_t *j = preset_json("lsv-leadacid");
    json_object_del(j, "name");
    phev_vehicle v;
    phev_error err = {"", ""};
    assert_int_equal(phev_vehicle_from_json(j, &v, &err), 0);
    assert_string_equal(v.name, "");
    assert_int_equal(v.battery.n_series, 36);
    json_decref(j);
}

static void test_failure_leaves_output_alone(void **state) {
    (void)state;
    phev_vehicle v;
    assert_int_equal(phev_vehicle_preset("sedan-lfp", &v, NULL), 0);
    phev_vehicle before = v;
    phev_error err;
    assert_int_equal(
        vehicle_from_text("{\"base\":\"lsv-leadacid\",\"battery\":{\"n_series\":0}}", &v, &err),
        -1);
    assert_memory_equal(&before, &v, sizeof v);
    /* and a NULL error is allowed */
    assert_int_equal(vehicle_from_text("{\"colour\":1}", &v, NULL), -1);
}

/* ------------------------------------------------------------------------------------------ */
/* Vehicles: errors                                                                           */

static void test_unknown_fields(void **state) {
    (void)state;
    expect_vehicle_error("{\"base\":\"sedan-lfp\",\"colour\":\"red\"}", "/colour");
    expect_vehicle_error("{\"base\":\"sedan-lfp\",\"battery\":{\"n_parralel\":4}}",
                         "/battery/n_parralel");
    expect_vehicle_error("{\"base\":\"sedan-lfp\",\"battery\":{\"ocv_v\":"
                         "{\"x\":[0,1],\"y\":[3,3.5],\"z\":[]}}}",
                         "/battery/ocv_v/z");
    expect_vehicle_error("{\"base\":\"sedan-lfp\",\"fuelcell\":{\"a/b~c\":1}}",
                         "/fuelcell/a~1b~0c");
    /* a parameter under the wrong group is unknown there */
    expect_vehicle_error("{\"base\":\"sedan-lfp\",\"charger\":{\"n_series\":4}}",
                         "/charger/n_series");
}

static void test_wrong_types(void **state) {
    (void)state;
    expect_vehicle_error("{\"base\":\"sedan-lfp\",\"battery\":{\"cell_capacity_ah\":\"15\"}}",
                         "/battery/cell_capacity_ah");
    expect_vehicle_error("{\"base\":\"sedan-lfp\",\"battery\":{\"n_series\":4.5}}",
                         "/battery/n_series");
    expect_vehicle_error("{\"base\":\"sedan-lfp\",\"battery\":{\"n_series\":true}}",
                         "/battery/n_series");
    expect_vehicle_error("{\"base\":\"sedan-lfp\",\"battery\":{\"n_series\":1e12}}",
                         "/battery/n_series");
    expect_vehicle_error("{\"base\":\"sedan-lfp\",\"battery\":[1,2]}", "/battery");
    expect_vehicle_error("{\"base\":\"sedan-lfp\",\"battery\":{\"ocv_v\":[1,2]}}",
                         "/battery/ocv_v");
    expect_vehicle_error("{\"base\":\"sedan-lfp\",\"name\":7}", "/name");
    expect_vehicle_error("{\"base\":\"sedan-lfp\",\"name\":\"0123456789012345678901234567890123"
                         "456789012345678901234567890123\"}",
                         "/name");
    expect_vehicle_error("{\"base\":\"minivan\"}", "/base");
    expect_vehicle_error("{\"base\":3}", "/base");
    expect_vehicle_error("[1,2]", "/vehicle");
}

static void test_name_of_63_characters_fits(void **state) {
    (void)state;
    phev_vehicle v;
    phev_error err;
    char text[256];
    snprintf(text, sizeof text, "{\"base\":\"sedan-lfp\",\"name\":\"%s\"}",
             "012345678901234567890123456789012345678901234567890123456789012");
    assert_int_equal(vehicle_from_text(text, &v, &err), 0);
    assert_int_equal(strlen(v.name), 63);
}

static void test_missing_fields(void **state) {
    (void)state;
    expect_missing("battery", "ocv_v", "/battery/ocv_v");
    expect_missing("battery", "n_series", "/battery/n_series");
    expect_missing("battery", "float_life_years", "/battery/float_life_years");
    expect_missing("charger", NULL, "/charger");
    expect_vehicle_error("{\"base\":\"sedan-lfp\",\"battery\":{\"ocv_v\":{\"x\":[0,1]}}}",
                         "/battery/ocv_v/y");
    expect_vehicle_error("{\"base\":\"sedan-lfp\",\"drivetrain\":{\"motor_efficiency\":"
                         "{\"x\":[0,1],\"y\":[0,1]}}}",
                         "/drivetrain/motor_efficiency/z");
}

/* A wear curve may be named instead of listed, and the calendar model is chosen by name; the
 * encoder writes the points and the name back, so the vehicle round-trips. A complete vehicle
 * written before calendar_model existed reads as the thesis model. */
static void test_named_curves_and_calendar_model(void **state) {
    (void)state;
    phev_vehicle v, back;
    phev_error err = {"", ""};
    const char *text = "{\"base\":\"sedan-lfp\",\"battery\":{\"cycle_life\":\"sam-lfp\","
                       "\"storage_soc_stress\":\"naumann2018-lfp\",\"calendar_model\":"
                       "\"storage_soc\"}}";
    if (vehicle_from_text(text, &v, &err)) fail_msg("%s: %s", err.field, err.message);
    phev_table sam, stress;
    assert_int_equal(phev_wear_curve("cycle_life", "sam-lfp", "/p", &sam, &err), 0);
    assert_int_equal(phev_wear_curve("storage_soc_stress", "naumann2018-lfp", "/p", &stress, &err),
                     0);
    assert_memory_equal(&v.battery.wear.cycle_life, &sam, sizeof sam);
    assert_memory_equal(&v.battery.wear.storage_soc_stress, &stress, sizeof stress);
    assert_int_equal(v.battery.wear.calendar_model, PHEV_CALENDAR_STORAGE_SOC);
    char *out = round_trip(&v, 0, &back);
    assert_non_null(strstr(out, "\"calendar_model\":\"storage_soc\""));
    free(out);

    json_t *j = preset_json("sedan-lfp");
    assert_int_equal(json_object_del(json_object_get(j, "battery"), "calendar_model"), 0);
    assert_int_equal(phev_vehicle_from_json(j, &v, &err), 0);
    assert_int_equal(v.battery.wear.calendar_model, PHEV_CALENDAR_THESIS);
    json_decref(j);

    expect_vehicle_error("{\"base\":\"sedan-lfp\",\"battery\":{\"calendar_model\":\"x\"}}",
                         "/battery/calendar_model");
    expect_vehicle_error("{\"base\":\"sedan-lfp\",\"battery\":{\"calendar_model\":1}}",
                         "/battery/calendar_model");
    expect_vehicle_error("{\"base\":\"sedan-lfp\",\"battery\":{\"cycle_life\":\"flat\"}}",
                         "/battery/cycle_life");
    expect_vehicle_error("{\"base\":\"sedan-lfp\",\"battery\":{\"ocv_v\":\"sam-lfp\"}}",
                         "/battery/ocv_v");
}

static void test_out_of_range_values(void **state) {
    (void)state;
    expect_vehicle_error("{\"base\":\"sedan-lfp\",\"battery\":{\"n_series\":0}}",
                         "/battery/n_series");
    expect_vehicle_error("{\"base\":\"sedan-lfp\",\"charger\":{\"power_max_w\":-5}}",
                         "/charger/power_max_w");
    expect_vehicle_error("{\"base\":\"sedan-lfp\",\"charger\":{\"efficiency\":"
                         "{\"x\":[0,1],\"y\":[0.9,1.5]}}}",
                         "/charger/efficiency");
    expect_vehicle_error("{\"base\":\"sedan-lfp\",\"battery\":{\"ocv_v\":"
                         "{\"x\":[1,0],\"y\":[3,3.5]}}}",
                         "/battery/ocv_v");
}

static void test_bad_tables(void **state) {
    (void)state;
    /* lengths differ */
    expect_vehicle_error("{\"base\":\"sedan-lfp\",\"battery\":{\"ocv_v\":"
                         "{\"x\":[0,0.5,1],\"y\":[3,3.5]}}}",
                         "/battery/ocv_v");
    /* empty */
    expect_vehicle_error("{\"base\":\"sedan-lfp\",\"battery\":{\"ocv_v\":{\"x\":[],\"y\":[]}}}",
                         "/battery/ocv_v/x");
    /* a point that is not a number */
    expect_vehicle_error("{\"base\":\"sedan-lfp\",\"battery\":{\"ocv_v\":"
                         "{\"x\":[0,1],\"y\":[3,\"3.5\"]}}}",
                         "/battery/ocv_v/y/1");
    expect_vehicle_error("{\"base\":\"sedan-lfp\",\"battery\":{\"ocv_v\":{\"x\":3,\"y\":[3]}}}",
                         "/battery/ocv_v/x");
    /* too many points */
    char text[1024] = "{\"base\":\"sedan-lfp\",\"battery\":{\"ocv_v\":{\"x\":[";
    for (int i = 0; i <= PHEV_TABLE_MAX; i++)
        snprintf(text + strlen(text), sizeof text - strlen(text), "%s%d", i ? "," : "", i);
    strcat(text, "],\"y\":[3]}}}");
    expect_vehicle_error(text, "/battery/ocv_v/x");
}

static void test_bad_maps(void **state) {
    (void)state;
    const char *head = "{\"base\":\"sedan-lfp\",\"drivetrain\":{\"motor_efficiency\":";
    char text[512];
    snprintf(text, sizeof text, "%s{\"x\":[0,1],\"y\":[0,0.5,1],\"z\":[[0.8,0.8,0.8]]}}}", head);
    expect_vehicle_error(text, "/drivetrain/motor_efficiency/z");
    snprintf(text, sizeof text, "%s{\"x\":[0,1],\"y\":[0,0.5,1],\"z\":[[0.8,0.8,0.8],[0.9]]}}}",
             head);
    expect_vehicle_error(text, "/drivetrain/motor_efficiency/z/1");
    snprintf(text, sizeof text, "%s{\"x\":[0,1],\"y\":[0,1],\"z\":[[0.8,0.8],[0.9,null]]}}}", head);
    expect_vehicle_error(text, "/drivetrain/motor_efficiency/z/1/1");

    /* a good 2 x 3 map, rows by x */
    snprintf(text, sizeof text,
             "%s{\"x\":[0,1],\"y\":[0,0.5,1],\"z\":[[0.7,0.8,0.9],[0.6,0.5,0.4]]}}}", head);
    phev_vehicle v;
    phev_error err = {"", ""};
    if (vehicle_from_text(text, &v, &err)) fail_msg("%s: %s", err.field, err.message);
    assert_int_equal(v.drivetrain.motor_efficiency.nx, 2);
    assert_int_equal(v.drivetrain.motor_efficiency.ny, 3);
    assert_true(v.drivetrain.motor_efficiency.z[1][2] == 0.4);
}

/* ------------------------------------------------------------------------------------------ */
/* Vehicles: loading                                                                          */

static void test_load_preset_and_file(void **state) {
    (void)state;
    phev_vehicle a, b;
    phev_error err = {"", ""};
    assert_int_equal(phev_vehicle_load("sedan-lfp", &a, &err), 0);
    char path[64];
    write_temp_json(path, sizeof path,
                    "{\"base\": \"sedan-lfp\",\n \"fuelcell\": {\"h2_tank_kg\": 4}}\n");
    if (phev_vehicle_load(path, &b, &err)) fail_msg("%s: %s", err.field, err.message);
    unlink(path);
    a.fuelcell.h2_tank_kg = 4;
    assert_same_vehicle(&a, &b);

    assert_int_equal(phev_vehicle_load("minivan", &a, &err), -1);
    assert_string_equal(err.field, "/vehicle");
    assert_non_null(strstr(err.message, "sedan-lfp"));
    assert_int_equal(phev_vehicle_load("/nonexistent/vehicle.json", &a, &err), -1);
    assert_string_equal(err.field, "/vehicle");
}

static void test_load_malformed_json(void **state) {
    (void)state;
    char path[64];
    write_temp_json(path, sizeof path,
                    "{\n  \"base\": \"sedan-lfp\",\n  \"battery\": {\"n_series\": }\n}\n");
    phev_vehicle v;
    phev_error err = {"", ""};
    assert_int_equal(phev_vehicle_load(path, &v, &err), -1);
    assert_string_equal(err.field, "/vehicle");
    assert_non_null(strstr(err.message, "line 3"));
    assert_non_null(strstr(err.message, "column"));
    unlink(path);

    write_temp_json(path, sizeof path, "{\"base\": \"sedan-lfp\", \"base\": \"lsv-leadacid\"}");
    assert_int_equal(phev_vehicle_load(path, &v, &err), -1);
    assert_string_equal(err.field, "/vehicle");
    unlink(path);
}

static void test_load_names_file_in_decoding_errors(void **state) {
    (void)state;
    char path[64];
    write_temp_json(path, sizeof path, "{\"base\": \"sedan-lfp\", \"battery\": {\"n_series\": 0}}");
    phev_vehicle v;
    phev_error err = {"", ""};
    assert_int_equal(phev_vehicle_load(path, &v, &err), -1);
    assert_string_equal(err.field, "/battery/n_series");
    assert_memory_equal(err.message, path, strlen(path));
    unlink(path);
}

/* ------------------------------------------------------------------------------------------ */
/* Prices                                                                                     */

static void assert_same_prices(const phev_prices *a, const phev_prices *b) {
    assert_memory_equal(&a->h2_per_kg, &b->h2_per_kg, sizeof(double));
    assert_memory_equal(&a->battery_per_kwh, &b->battery_per_kwh, sizeof(double));
    assert_memory_equal(&a->grid_per_kwh, &b->grid_per_kwh, sizeof(double));
    assert_memory_equal(&a->fc_per_kw, &b->fc_per_kw, sizeof(double));
    assert_string_equal(a->currency, b->currency);
}

static int prices_from_text(const char *text, phev_prices *p, phev_error *err) {
    json_t *j = parse(text);
    int rc = phev_prices_from_json(j, p, err);
    json_decref(j);
    return rc;
}

static void expect_prices_error(const char *text, const char *field) {
    phev_prices p = phev_prices_default();
    phev_error err = {"", ""};
    assert_int_equal(prices_from_text(text, &p, &err), -1);
    assert_string_equal(err.field, field);
}

static void test_prices_round_trip(void **state) {
    (void)state;
    phev_prices p = phev_prices_paper1(), back;
    p.h2_per_kg = 0.1 + 0.2;
    json_t *j = phev_prices_to_json(&p);
    assert_int_equal(json_object_size(j), 5);
    char *text = phev_json_dump(j, 0);
    json_decref(j);
    phev_error err = {"", ""};
    assert_int_equal(prices_from_text(text, &back, &err), 0);
    assert_same_prices(&p, &back);
    free(text);
}

static void test_prices_partial(void **state) {
    (void)state;
    phev_prices p, expected = phev_prices_default();
    phev_error err = {"", ""};
    assert_int_equal(prices_from_text("{}", &p, &err), 0);
    assert_same_prices(&expected, &p);
    expected.grid_per_kwh = 0.2;
    assert_int_equal(prices_from_text("{\"grid_per_kwh\": 0.2}", &p, &err), 0);
    assert_same_prices(&expected, &p);
    expected = phev_prices_paper1();
    snprintf(expected.currency, sizeof expected.currency, "EUR");
    expected.fc_per_kw = 80;
    assert_int_equal(
        prices_from_text("{\"base\":\"paper1\",\"currency\":\"EUR\",\"fc_per_kw\":80}", &p, &err),
        0);
    assert_same_prices(&expected, &p);
}

static void test_prices_errors(void **state) {
    (void)state;
    expect_prices_error("{\"h2\": 3}", "/h2");
    expect_prices_error("{\"h2_per_kg\": \"3\"}", "/h2_per_kg");
    expect_prices_error("{\"grid_per_kwh\": -0.1}", "/grid_per_kwh");
    expect_prices_error("{\"currency\": \"DOLLARS!\"}", "/currency");
    expect_prices_error("{\"currency\": \"\"}", "/currency");
    expect_prices_error("{\"base\": \"paper9\"}", "/base");
    expect_prices_error("[]", "/prices");
}

static void test_prices_spec(void **state) {
    (void)state;
    phev_prices p = phev_prices_default();
    phev_error err = {"", ""};
    assert_int_equal(phev_prices_from_spec("h2=3.5,battery=400,grid=0.12,fc=55", &p, &err), 0);
    assert_true(p.h2_per_kg == 3.5 && p.battery_per_kwh == 400);
    assert_true(p.grid_per_kwh == 0.12 && p.fc_per_kw == 55);
    assert_string_equal(p.currency, "CAD");

    p = phev_prices_paper1();
    assert_int_equal(phev_prices_from_spec("grid = 0.2, currency=EUR", &p, &err), 0);
    phev_prices expected = phev_prices_paper1();
    expected.grid_per_kwh = 0.2;
    snprintf(expected.currency, sizeof expected.currency, "EUR");
    assert_same_prices(&expected, &p);
    assert_int_equal(phev_prices_from_spec("h2_per_kg=4", &p, &err), 0);
    assert_true(p.h2_per_kg == 4.0);
}

static void expect_spec_error(const char *spec, const char *field) {
    phev_prices p = phev_prices_default(), before = p;
    phev_error err = {"", ""};
    assert_int_equal(phev_prices_from_spec(spec, &p, &err), -1);
    assert_string_equal(err.field, field);
    assert_same_prices(&before, &p);
}

static void test_prices_spec_errors(void **state) {
    (void)state;
    expect_spec_error("hydrogen=3", "/hydrogen");
    expect_spec_error("h2=abc", "/h2_per_kg");
    expect_spec_error("grid=0.1,h2=3.5x", "/h2_per_kg");
    expect_spec_error("h2=", "/h2_per_kg");
    expect_spec_error("h2", "/h2_per_kg");
    expect_spec_error("h2=nan", "/h2_per_kg");
    expect_spec_error("grid=-1", "/grid_per_kwh");
    expect_spec_error("battery=1e400", "/battery_per_kwh");
    expect_spec_error("currency=TOOLONGX", "/currency");
    expect_spec_error("h2=3.00000000000000000000000000000000000000000000000000000000000000001",
                      "/h2_per_kg"); /* too long to parse whole */
    expect_spec_error("h2=3,,grid=1", "/prices");
    expect_spec_error("", "/prices");
}

static void test_prices_load(void **state) {
    (void)state;
    phev_prices p, expected = phev_prices_paper1();
    phev_error err = {"", ""};
    assert_int_equal(phev_prices_load("paper1", &p, &err), 0);
    assert_same_prices(&expected, &p);
    expected.h2_per_kg = 6;
    assert_int_equal(phev_prices_load("h2=6", &p, &err), 0); /* on top of paper1 */
    assert_same_prices(&expected, &p);
    assert_int_equal(phev_prices_load("default", &p, &err), 0);
    expected = phev_prices_default();
    assert_same_prices(&expected, &p);

    char path[64];
    write_temp_json(path, sizeof path, "{\"base\": \"paper1\", \"h2_per_kg\": 5}");
    assert_int_equal(phev_prices_load(path, &p, &err), 0);
    expected = phev_prices_paper1();
    expected.h2_per_kg = 5;
    assert_same_prices(&expected, &p);
    unlink(path);

    write_temp_json(path, sizeof path, "{\"h2_per_kg\": 5,}");
    assert_int_equal(phev_prices_load(path, &p, &err), -1);
    assert_string_equal(err.field, "/prices");
    assert_non_null(strstr(err.message, "line 1"));
    unlink(path);

    assert_int_equal(phev_prices_load("cheap", &p, &err), -1);
    assert_string_equal(err.field, "/prices");
}

/* ------------------------------------------------------------------------------------------ */
/* Schema                                                                                     */

static void test_schema_lists_every_parameter(void **state) {
    (void)state;
    json_t *schema = phev_vehicle_schema_json();
    assert_true(json_is_array(schema));
    size_t n = 0;
    for (const phev_param *p = phev_vehicle_params(); p->name; p++) n++;
    assert_int_equal(json_array_size(schema), n);
    json_t *first = json_array_get(schema, 0);
    assert_string_equal(json_string_value(json_object_get(first, "path")), "/drivetrain/mass_kg");
    assert_string_equal(json_string_value(json_object_get(first, "kind")), "number");
    assert_string_equal(json_string_value(json_object_get(first, "unit")), "kg");
    size_t i;
    json_t *entry;
    int seen_int = 0, seen_map = 0;
    json_array_foreach(schema, i, entry) {
        const char *kind = json_string_value(json_object_get(entry, "kind"));
        assert_non_null(json_string_value(json_object_get(entry, "doc")));
        if (!strcmp(kind, "integer")) seen_int++;
        if (!strcmp(kind, "map")) {
            seen_map++;
            assert_int_equal(json_integer_value(json_object_get(entry, "max_points")),
                             PHEV_MAP_MAX);
        }
    }
    assert_int_equal(seen_int, 2);
    assert_int_equal(seen_map, 1);
    json_decref(schema);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_presets_round_trip_bit_exact),
        cmocka_unit_test(test_awkward_doubles_round_trip),
        cmocka_unit_test(test_to_json_layout),
        cmocka_unit_test(test_to_json_refuses_nan),
        cmocka_unit_test(test_partial_overrides_one_field),
        cmocka_unit_test(test_partial_overrides_table_and_name),
        cmocka_unit_test(test_complete_vehicle_needs_no_base),
        cmocka_unit_test(test_failure_leaves_output_alone),
        cmocka_unit_test(test_unknown_fields),
        cmocka_unit_test(test_wrong_types),
        cmocka_unit_test(test_name_of_63_characters_fits),
        cmocka_unit_test(test_missing_fields),
        cmocka_unit_test(test_named_curves_and_calendar_model),
        cmocka_unit_test(test_out_of_range_values),
        cmocka_unit_test(test_bad_tables),
        cmocka_unit_test(test_bad_maps),
        cmocka_unit_test(test_load_preset_and_file),
        cmocka_unit_test(test_load_malformed_json),
        cmocka_unit_test(test_load_names_file_in_decoding_errors),
        cmocka_unit_test(test_prices_round_trip),
        cmocka_unit_test(test_prices_partial),
        cmocka_unit_test(test_prices_errors),
        cmocka_unit_test(test_prices_spec),
        cmocka_unit_test(test_prices_spec_errors),
        cmocka_unit_test(test_prices_load),
        cmocka_unit_test(test_schema_lists_every_parameter),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
