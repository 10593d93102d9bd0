/* JSON objects as CSV rows (RFC 4180): a header of their member names, then one row per object,
 * every value written as the JSON output writes it (reals with 17 significant digits, so a CSV
 * reads back to the same doubles), null as an empty field. Members that are objects are
 * flattened with a dot, as pandas' json_normalize names them: relative_total.h2. */
#ifndef PHEV_CLI_CSV_OUT_H
#define PHEV_CLI_CSV_OUT_H

#include <jansson.h>
#include <stdio.h>

/* The header row of obj's members (array members are left out). */
void phev_csv_header(FILE *f, json_t *obj);
/* obj's values in the order of its members (array members left out). */
void phev_csv_row(FILE *f, json_t *obj);
/* The arrays that are members of obj as columns, one row per index (a day's profile). */
void phev_csv_columns(FILE *f, json_t *obj);

#endif
