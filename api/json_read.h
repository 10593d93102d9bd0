/* Typed reading of JSON request members with RFC 6901 pointers in every error, for the codecs
 * the REST API adds on top of vehicle_json.h and bank_json.h (run parameters, cycles, bank
 * requests). Each reader takes the member's pointer (`ptr`, such as "/dp/soc_points") and
 * fails with it, so that a client can mark the field. Absent members are not errors here: the
 * `get` helpers return NULL and the caller keeps its default. */
#ifndef PHEV_JSON_READ_H
#define PHEV_JSON_READ_H

#include <jansson.h>
#include <stddef.h>

#include "error.h"

#define PHEV_POINTER_MAX 128

/* base + "/" + key with '~' and '/' escaped (RFC 6901), cut at PHEV_POINTER_MAX. */
void phev_pointer_join(char out[PHEV_POINTER_MAX], const char *base, const char *key);
void phev_pointer_index(char out[PHEV_POINTER_MAX], const char *base, size_t index);

/* A stored JSON text (a database column) as a member: the parsed value, or null when the text
 * is NULL or unreadable. */
json_t *phev_json_parsed(const char *text);
/* A string member, or null for NULL. */
json_t *phev_json_string_or_null(const char *s);

/* "a string", "an array", ...: for messages. */
const char *phev_json_type_name(const json_t *j);

/* Fails on the first member of `obj` not in the NULL-terminated `allowed` list (or whose key
 * holds a NUL byte, which would otherwise pass for its prefix). */
int phev_jread_known_keys(const json_t *obj, const char *base, const char *const *allowed,
                          phev_error *err);
int phev_jread_object(const json_t *j, const char *ptr, phev_error *err);

/* A JSON number, finite, in [min, max]. */
int phev_jread_number(const json_t *j, const char *ptr, double min, double max, double *out,
                      phev_error *err);
/* A whole JSON number (2 or 2.0) in [min, max]. */
int phev_jread_int(const json_t *j, const char *ptr, long long min, long long max, long long *out,
                   phev_error *err);
int phev_jread_bool(const json_t *j, const char *ptr, int *out, phev_error *err);
/* A string of min_len to max_len bytes without NUL bytes, copied into buf[max_len + 1]. */
int phev_jread_string(const json_t *j, const char *ptr, size_t min_len, size_t max_len, char *buf,
                      phev_error *err);
/* An array of up to max_n numbers in [min, max]; *out is malloc'd (free it), *n its length. */
int phev_jread_numbers(const json_t *j, const char *ptr, size_t max_n, double min, double max,
                       double **out, int *n, phev_error *err);

#endif
