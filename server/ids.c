#include "ids.h"

#include <stdio.h>
#include <string.h>

static const char *const prefixes[] = {"team_", "veh_", "prc_", "cyc_",
                                       "bank_", "run_", "swp_", "rps_"};

void phev_id_format(char out[PHEV_ID_MAX], phev_id_kind kind, int64_t id) {
    snprintf(out, PHEV_ID_MAX, "%s%lld", prefixes[kind], (long long)id);
}

int phev_id_looks_like(const char *s, phev_id_kind kind) {
    return s && !strncmp(s, prefixes[kind], strlen(prefixes[kind]));
}

/* Digits only, no sign, no leading zero, at most 18 digits (fits int64 with room). */
int phev_id_parse(const char *s, phev_id_kind kind, int64_t *id) {
    if (!phev_id_looks_like(s, kind)) return -1;
    const char *d = s + strlen(prefixes[kind]);
    size_t n = strlen(d);
    if (n == 0 || n > 18 || d[0] == '0') return -1;
    int64_t v = 0;
    for (size_t i = 0; i < n; i++) {
        if (d[i] < '0' || d[i] > '9') return -1;
        v = v * 10 + (d[i] - '0');
    }
    *id = v;
    return 0;
}
