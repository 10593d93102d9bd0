/* Public identifiers of stored resources: a kind prefix and the row id ("run_42"), so that an id
 * is never mistaken for a preset name ("sedan-lfp") where a request accepts either, and a
 * mistyped kind ("veh_3" given as a bank) is refused rather than looked up. */
#ifndef PHEV_IDS_H
#define PHEV_IDS_H

#include <stdint.h>

#define PHEV_ID_MAX 32

typedef enum {
    PHEV_ID_TEAM,
    PHEV_ID_VEHICLE,
    PHEV_ID_PRICES,
    PHEV_ID_CYCLE,
    PHEV_ID_BANK,
    PHEV_ID_RUN,
    PHEV_ID_SWEEP,
    PHEV_ID_REPLACE
} phev_id_kind;

void phev_id_format(char out[PHEV_ID_MAX], phev_id_kind kind, int64_t id);
/* 0 and *id when `s` is an id of that kind; -1 otherwise. */
int phev_id_parse(const char *s, phev_id_kind kind, int64_t *id);
/* Whether `s` has the form of an id of that kind (for "not found" vs "not a preset"). */
int phev_id_looks_like(const char *s, phev_id_kind kind);

#endif
