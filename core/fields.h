/* The reported fields of a day (phev_day_result) and of a run's summary (phev_summary), by name,
 * kind and place, in the order `phevlife run` prints them and the API serves them. One table
 * drives the JSON codec (api/day_json.h), the service's stored running sums (server/run_state.h)
 * and, through what `phevlife run` prints, the OpenAPI document; a field added here appears in
 * all three, and one added to the structs but not here fails the unit test that checks the
 * summary table covers its struct. */
#ifndef PHEV_FIELDS_H
#define PHEV_FIELDS_H

#include <stddef.h>

#include "day.h"
#include "lifetime.h"

typedef enum {
    PHEV_FIELD_REAL, /* double; null in JSON when not finite */
    PHEV_FIELD_INT,  /* int */
    PHEV_FIELD_LONG, /* long */
    PHEV_FIELD_BOOL, /* int, 0 or 1 */
    PHEV_FIELD_TEXT, /* char array of PHEV_CYCLE_NAME_MAX */
    PHEV_FIELD_NAME, /* const char * to a static name, or NULL (null in JSON) */
} phev_field_kind;

typedef struct {
    const char *name; /* the JSON member */
    phev_field_kind kind;
    size_t offset;
} phev_field;

/* Terminated by an entry whose name is NULL. The day's leaves out its internal parts (d_delta_b,
 * d_delta_fc, penalty) that no output reports. */
const phev_field *phev_day_fields(void);
const phev_field *phev_summary_fields(void);

/* A numeric field's value as a double (integers are exact below 2^53), and back. */
double phev_field_get(const void *record, const phev_field *f);
void phev_field_set(void *record, const phev_field *f, double v);
/* Whether a field is one of the four numeric kinds. */
int phev_field_is_number(const phev_field *f);

#endif
