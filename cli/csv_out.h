/* JSON objects as CSV on a stream, through the service's CSV writer (api/csv_text.h), with LF
 * line ends: a header of their member names, nested objects flattened with a dot as pandas'
 * json_normalize names them (relative_total.h2), then one row per object. */
#ifndef PHEV_CLI_CSV_OUT_H
#define PHEV_CLI_CSV_OUT_H

#include <jansson.h>
#include <stdio.h>

/* The header row of obj's members (array members are left out). */
void phev_csv_print_header(FILE *f, json_t *obj);
/* obj's values in the order of its members (array members left out). */
void phev_csv_print_row(FILE *f, json_t *obj);
/* The arrays that are members of obj as columns, one row per index (a day's profile). */
void phev_csv_print_arrays(FILE *f, json_t *obj);

#endif
