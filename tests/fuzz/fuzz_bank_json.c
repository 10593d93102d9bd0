/* libFuzzer harness (issue 15): bank files (api/bank_json.h), as `phevlife --bank FILE.json` and
 * the store read them. Restoring a bank walks every one of its cycles (about a millisecond each
 * here), so inputs declaring more than FUZZ_BANK_MAX_COUNT cycles are skipped: the code paths
 * do not depend on the count beyond the first few. An accepted bank must write out and read back
 * to the same file. */
#include <jansson.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "bank_json.h"

#define FUZZ_BANK_MAX_COUNT 8
#define FUZZ_BANK_MAX_KM 200.0

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    json_t *j = json_loadb((const char *)data, size, JSON_REJECT_DUPLICATES, NULL);
    if (!j) return 0;
    const json_t *count = json_object_get(j, "count"), *km = json_object_get(j, "target_km");
    if ((json_is_number(count) && json_number_value(count) > FUZZ_BANK_MAX_COUNT) ||
        (json_is_number(km) && json_number_value(km) > FUZZ_BANK_MAX_KM)) {
        json_decref(j);
        return 0;
    }
    phev_bank b;
    phev_error err;
    if (!phev_bank_from_json(j, &b, &err)) {
        json_t *out = phev_bank_to_json(&b);
        phev_bank back;
        if (!out || phev_bank_from_json(out, &back, &err)) abort();
        json_t *again = phev_bank_to_json(&back);
        if (!again || !json_equal(out, again)) abort();
        json_decref(again);
        json_decref(out);
        phev_bank_free(&back);
        phev_bank_free(&b);
    }
    json_decref(j);
    return 0;
}
