/* Writing JSON the one way every output of phevlife uses: reals with 17 significant digits, so
 * that every double reads back bit-exact, compact on one line (files may be indented), a
 * quantity that is not finite written as null. The readers are in json_read.h. */
#ifndef PHEV_JSON_WRITE_H
#define PHEV_JSON_WRITE_H

#include <jansson.h>

/* json_dumps flags of every JSON line, stored text and file. */
#define PHEV_JSON_FLAGS (JSON_REAL_PRECISION(17) | JSON_COMPACT)

/* A real, or null when not finite (JSON has no NaN). */
json_t *phev_json_number(double v);
/* A stored JSON text (a database column) as a member: the parsed value, or null when the text
 * is NULL or unreadable. */
json_t *phev_json_parsed(const char *text);
/* A string member, or null for NULL. */
json_t *phev_json_string_or_null(const char *s);

/* Serialises with 17 significant digits: compact on one line when indent is 0, else
 * pretty-printed with that many spaces (for files). Returns a malloc'd string to free(), or NULL
 * if out of memory. */
char *phev_json_dump(const json_t *j, int indent);

#endif
