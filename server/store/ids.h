/* Public identifiers of stored resources (issue 15): a kind prefix and 22 random base64url
 * characters ("run_Xq3...", 128 bits from the system's CSPRNG), unguessable and shared by no
 * sequence, so that an id tells nothing about other teams' resources and cannot be enumerated.
 * Rows made before migration 005 keep the id they had ("run_42"). The prefix keeps an id from
 * being mistaken for a preset name ("sedan-lfp") where a request accepts either, and a mistyped
 * kind ("veh_..." given as a bank) is refused before any lookup. The store maps a public id to
 * its row (store_id_lookup). */
#ifndef PHEV_IDS_H
#define PHEV_IDS_H

#include <stdint.h>

#define PHEV_ID_MAX 32
#define PHEV_ID_RANDOM_CHARS 22 /* 16 bytes in base64url, unpadded */

typedef enum {
    PHEV_ID_TEAM,
    PHEV_ID_VEHICLE,
    PHEV_ID_PRICES,
    PHEV_ID_CYCLE,
    PHEV_ID_BANK,
    PHEV_ID_RUN,
    PHEV_ID_SWEEP,
    PHEV_ID_REPLACE,
    PHEV_ID_N_KINDS
} phev_id_kind;

/* A new random id of that kind; -1 if the CSPRNG fails. */
int phev_id_new(char out[PHEV_ID_MAX], phev_id_kind kind);
/* Whether `s` has the form of an id of that kind: its prefix, then 1 to PHEV_ID_RANDOM_CHARS
 * base64url characters (old ids are digits, which are among them). */
int phev_id_valid(const char *s, phev_id_kind kind);
/* Whether `s` starts with the kind's prefix (for "not found" vs "not a preset"). */
int phev_id_looks_like(const char *s, phev_id_kind kind);

#endif
