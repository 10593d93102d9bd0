/* Restored banks shared between requests and workers. Restoring a bank regenerates all its
 * cycles (a 1000-cycle bank takes ~0.3 s), so a run's worker, each GET of a bank's cycle and
 * twenty runs on the same bank would each pay it; the cache pays once per bank. Entries are
 * immutable, reference-counted, keyed by a string the caller derives from the bank's content or
 * stored id, and the least recently used unreferenced one is dropped beyond PHEV_BANK_CACHE_MAX. */
#ifndef PHEV_BANK_CACHE_H
#define PHEV_BANK_CACHE_H

#include <jansson.h>

#include "bank.h"
#include "error.h"

#define PHEV_BANK_CACHE_MAX 8

/* The bank of a definition (api/bank_json.h), keyed by the SHA-256 of its compact text. Release
 * it with phev_bank_cache_release. NULL on error (err filled). */
const phev_bank *phev_bank_cache_get(const json_t *definition, phev_error *err);
/* The cached bank of a definition, or NULL when it is not cached (nothing is built). */
const phev_bank *phev_bank_cache_find(const json_t *definition);
/* A preset bank by name. */
const phev_bank *phev_bank_cache_preset(const char *name, phev_error *err);
/* The cached preset bank, or NULL when it is not cached (nothing is built). */
const phev_bank *phev_bank_cache_preset_find(const char *name);
void phev_bank_cache_release(const phev_bank *b);
/* Frees every entry (at shutdown, when no bank is in use). */
void phev_bank_cache_clear(void);

#endif
