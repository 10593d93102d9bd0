/* The references a request body may make to inputs, resolved to the objects they denote:
 *   vehicle   a preset name ("sedan-lfp"), a stored vehicle ("veh_3") or an inline vehicle
 *   prices    a preset name ("default", "paper1"), a stored set ("prc_2") or an inline object
 *   cycle     a built-in name ("udds"), an uploaded cycle ("cyc_4") or an inline
 *             {name, speed_kmh}
 *   bank      a preset name ("hwfet-161") or a generated bank ("bank_1", which must be done)
 * Each gives the resolved JSON (complete, in the form a run snapshot freezes), the stored id it
 * came from (0 for presets and inline objects) and a label for display. Failures fill the
 * problem (http.h) with the pointer of the reference and its status: 422 (bad or unknown
 * reference), 409 (a bank not generated yet) or 503 (the store failed, or the server is busy). */
#ifndef PHEV_RESOLVE_H
#define PHEV_RESOLVE_H

#include <jansson.h>
#include <stdint.h>

#include "http.h"
#include "ids.h"
#include "store.h"

typedef struct {
    json_t *json; /* owned */
    int64_t id;
    char label[80];
} phev_resolved;

void phev_resolved_free(phev_resolved *r);

/* The row of a public id of that kind (ids.h): STORE_OK, STORE_NOT_FOUND (not of that form, or
 * no such row: any team's; the caller checks the team) or STORE_ERROR. */
int phev_resolve_id(phev_store *s, phev_id_kind kind, const char *text, int64_t *id);

/* *price_set receives the preset's price set when the vehicle is a preset, else "default". */
int phev_resolve_vehicle(phev_store *s, int64_t team, const json_t *ref, const char *ptr,
                         phev_resolved *out, const char **price_set, phev_problem *pb);
/* ref NULL: the named default set. */
int phev_resolve_prices(phev_store *s, int64_t team, const json_t *ref, const char *ptr,
                        const char *default_set, phev_resolved *out, phev_problem *pb);
int phev_resolve_cycle(phev_store *s, int64_t team, const json_t *ref, const char *ptr,
                       phev_resolved *out, phev_problem *pb);
/* The team's bank of a public id: STORE_OK with its definition (*body, owned; NULL unless the
 * bank is done) and status, STORE_NOT_FOUND, or STORE_ERROR. */
int phev_resolve_bank_id(phev_store *s, int64_t team, const char *text, int64_t *id, json_t **body,
                         phev_job_status *status);
/* The bank's definition without its statistics. */
int phev_resolve_bank(phev_store *s, int64_t team, const json_t *ref, const char *ptr,
                      phev_resolved *out, phev_problem *pb);

#endif
