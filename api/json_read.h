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

/* "a string", "an array", ...: for messages. */
const char *phev_json_type_name(const json_t *j);

/* The one check of an object's keys: fails with "unknown field" at base + "/" + key on the first
 * key that `accept` refuses, or that holds a NUL byte (it would otherwise pass for its prefix). */
typedef int (*phev_key_accept_fn)(const char *key, const void *ctx);
int phev_jread_keys(const json_t *obj, const char *base, phev_key_accept_fn accept, const void *ctx,
                    phev_error *err);
/* The same for keys listed in the NULL-terminated `allowed`, or in either of two lists (`more`
 * may be NULL). */
int phev_jread_known_keys(const json_t *obj, const char *base, const char *const *allowed,
                          phev_error *err);
int phev_jread_known_keys2(const json_t *obj, const char *base, const char *const *allowed,
                           const char *const *more, phev_error *err);
/* Whether `key` is in the NULL-terminated `list` (NULL: no). */
int phev_key_in_list(const char *key, const char *const *list);
/* "missing field 'key'" at base + "/" + key. */
int phev_jread_missing(const char *base, const char *key, phev_error *err);
int phev_jread_object(const json_t *j, const char *ptr, phev_error *err);

/* A JSON number, finite, in [min, max]. */
int phev_jread_number(const json_t *j, const char *ptr, double min, double max, double *out,
                      phev_error *err);
/* Any JSON number (jansson reads only finite ones). */
int phev_jread_real(const json_t *j, const char *ptr, double *out, phev_error *err);
/* A whole JSON number (2 or 2.0) in [min, max]. */
int phev_jread_int(const json_t *j, const char *ptr, long long min, long long max, long long *out,
                   phev_error *err);
/* A whole JSON number that fits an int. */
int phev_jread_int32(const json_t *j, const char *ptr, int *out, phev_error *err);
int phev_jread_bool(const json_t *j, const char *ptr, int *out, phev_error *err);
/* A string of min_len to max_len bytes without NUL bytes, copied into buf[max_len + 1]. */
int phev_jread_string(const json_t *j, const char *ptr, size_t min_len, size_t max_len, char *buf,
                      phev_error *err);
/* An array of up to max_n numbers in [min, max]; *out is malloc'd (free it), *n its length. */
int phev_jread_numbers(const json_t *j, const char *ptr, size_t max_n, double min, double max,
                       double **out, int *n, phev_error *err);

#endif
