/* JSON objects as CSV text (RFC 4180): a header of their member names (members of nested objects
 * as `parent.member`), one row per object, the values as the JSON writes them (reals with 17
 * significant digits, so that they read back bit-exact; null as an empty field; strings quoted
 * as RFC 4180 says; an array as its JSON text). The one CSV writer of the service's answers and
 * of the command line. */
#ifndef PHEV_CSV_TEXT_H
#define PHEV_CSV_TEXT_H

#include <jansson.h>
#include <stddef.h>

#include "buffer.h"

typedef struct {
    phev_buffer text; /* text.failed: out of memory, the text is incomplete */
    int lf;           /* rows end in LF (a terminal's, a script's) instead of RFC 4180's CRLF */
} phev_csv_text;

void phev_csv_free(phev_csv_text *t);
/* Appends n bytes as they are (the text stays NUL-terminated; `failed` on out of memory). */
void phev_csv_put(phev_csv_text *t, const char *s, size_t n);
/* The header row of `n` column names. */
void phev_csv_header(phev_csv_text *t, const char *const *cols, int n);
/* One row: for each column, the member of `o` it names (`a.b`: member b of member a), empty
 * when absent or null. */
void phev_csv_row(phev_csv_text *t, const json_t *o, const char *const *cols, int n);

/* The same from the JSON text of an object whose members are not nested objects (a stored day):
 * its values' text is copied as it is, so that the CSV holds exactly the JSON's digits (a nested
 * member, which has no column, or text this cannot scan, goes through jansson). -1 when the
 * text is not JSON. */
int phev_csv_row_text(phev_csv_text *t, const char *text, size_t len, const char *const *cols,
                      int n);

/* The column names of a list of objects: every leaf member, nested objects flattened as
 * `parent.member`, in the order first seen (`first`, which may be NULL, is seen first). Free
 * with phev_csv_columns_free. */
typedef struct {
    char **name;
    int n, cap;
} phev_csv_columns;
int phev_csv_columns_of(const json_t *first, const json_t *rows, phev_csv_columns *c);
void phev_csv_columns_free(phev_csv_columns *c);

/* The array members of `o` as columns (a day's profile: t_s, u, soc, ...), one row per index;
 * its other members are left out; at most PHEV_CSV_MAX_ARRAYS arrays. */
#define PHEV_CSV_MAX_ARRAYS 32
void phev_csv_arrays(phev_csv_text *t, const json_t *o);

#endif
