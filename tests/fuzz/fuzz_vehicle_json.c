/* libFuzzer harness (issue 15): vehicle and price JSON (api/vehicle_json.h), as the CLI files and
 * the API bodies are read. The first byte chooses the reader (even: vehicle, odd: prices; the
 * second bit: the CLI's key=value price spec instead of JSON). What is accepted must write out
 * and read back to the same object (the round trip the files rely on). */
#include <jansson.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "vehicle_json.h"

static void round_trip_vehicle(const phev_vehicle *v) {
    json_t *a = phev_vehicle_to_json(v);
    if (!a) return; /* a value JSON cannot hold (documented: NULL) */
    phev_vehicle back;
    phev_error err;
    if (phev_vehicle_from_json(a, &back, &err)) abort();
    json_t *b = phev_vehicle_to_json(&back);
    if (!b || !json_equal(a, b)) abort();
    json_decref(a);
    json_decref(b);
}

static void round_trip_prices(const phev_prices *p) {
    json_t *a = phev_prices_to_json(p);
    if (!a) return;
    phev_prices back;
    phev_error err;
    if (phev_prices_from_json(a, &back, &err)) abort();
    json_t *b = phev_prices_to_json(&back);
    if (!b || !json_equal(a, b)) abort();
    json_decref(a);
    json_decref(b);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    if (size < 1) return 0;
    int which = data[0] & 3;
    data++, size--;
    phev_error err;
    if (which == 3) {
        char *spec = malloc(size + 1);
        memcpy(spec, data, size);
        spec[size] = '\0';
        phev_prices p = phev_prices_default();
        if (strlen(spec) == size && !phev_prices_from_spec(spec, &p, &err)) round_trip_prices(&p);
        free(spec);
        return 0;
    }
    json_t *j = json_loadb((const char *)data, size, JSON_REJECT_DUPLICATES, NULL);
    if (!j) return 0;
    if (which & 1) {
        phev_prices p;
        if (!phev_prices_from_json(j, &p, &err)) round_trip_prices(&p);
    } else {
        phev_vehicle v;
        if (!phev_vehicle_from_json(j, &v, &err)) round_trip_vehicle(&v);
    }
    json_decref(j);
    return 0;
}
