#include "ids.h"

#include <openssl/rand.h>
#include <stdio.h>
#include <string.h>

static const char *const prefixes[PHEV_ID_N_KINDS] = {"team_", "veh_", "prc_", "cyc_",
                                                      "bank_", "run_", "swp_", "rps_"};

static const char base64url[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";

int phev_id_new(char out[PHEV_ID_MAX], phev_id_kind kind) {
    unsigned char b[18]; /* 16 bytes are used: 128 random bits in 22 characters */
    if (RAND_bytes(b, 16) != 1) return -1;
    b[16] = b[17] = 0;
    size_t n = (size_t)snprintf(out, PHEV_ID_MAX, "%s", prefixes[kind]);
    for (int i = 0; i < 18 && n < PHEV_ID_MAX - 1; i += 3) {
        unsigned v = (unsigned)b[i] << 16 | (unsigned)b[i + 1] << 8 | b[i + 2];
        for (int k = 3; k >= 0 && n < strlen(prefixes[kind]) + PHEV_ID_RANDOM_CHARS; k--)
            out[n++] = base64url[(v >> (6 * k)) & 63];
    }
    out[n] = '\0';
    return 0;
}

int phev_id_looks_like(const char *s, phev_id_kind kind) {
    return s && !strncmp(s, prefixes[kind], strlen(prefixes[kind]));
}

int phev_id_valid(const char *s, phev_id_kind kind) {
    if (!phev_id_looks_like(s, kind)) return 0;
    const char *d = s + strlen(prefixes[kind]);
    size_t n = strlen(d);
    return n >= 1 && n <= PHEV_ID_RANDOM_CHARS && strspn(d, base64url) == n;
}
