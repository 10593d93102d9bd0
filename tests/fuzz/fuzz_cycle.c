/* libFuzzer harness (issue 15): drive cycles as CSV (core/cycle.h, the CLI's files and the
 * API's text/csv uploads) and as JSON (api/cycle_json.h, uploads and run bodies). The first
 * byte chooses (even: CSV, odd: JSON). An accepted cycle must write out as CSV and read back
 * bit-identical. */
#include <jansson.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bank_json.h"
#include "cycle.h"
#include "cycle_json.h"

static void round_trip(const phev_cycle *c) {
    char *text = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&text, &len);
    phev_error err;
    if (!f || phev_cycle_write_csv(c, f, &err)) abort();
    fclose(f);
    phev_cycle back;
    if (phev_cycle_from_csv(text, c->name, &back, &err)) abort();
    if (back.n != c->n || memcmp(back.speed_ms, c->speed_ms, (size_t)c->n * sizeof(double)))
        abort();
    phev_cycle_free(&back);
    free(text);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    if (size < 1) return 0;
    int json = data[0] & 1;
    data++, size--;
    phev_error err;
    phev_cycle c;
    if (json) {
        json_t *j = json_loadb((const char *)data, size, JSON_REJECT_DUPLICATES, NULL);
        if (!j) return 0;
        if (!phev_cycle_from_json(j, "", &c, &err)) {
            json_decref(phev_cycle_info_json(&c));
            phev_cycle_free(&c);
        }
        json_decref(j);
        return 0;
    }
    char *text = malloc(size + 1);
    memcpy(text, data, size);
    text[size] = '\0';
    if (!phev_cycle_from_csv(text, "fuzz", &c, &err)) {
        if (c.n_pauses == 0) round_trip(&c); /* the CSV form carries no pauses */
        phev_cycle_free(&c);
    }
    free(text);
    return 0;
}
