#include "auth.h"

#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/rand.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>

#define SECRET_BYTES 24

void phev_sha256(const void *data, size_t n, unsigned char out[32]) {
    unsigned int len = 32;
    if (!EVP_Digest(data, n, out, &len, EVP_sha256(), NULL)) memset(out, 0, 32);
}

static void hex(const unsigned char *b, size_t n, char *out) {
    static const char digits[] = "0123456789abcdef";
    for (size_t i = 0; i < n; i++) {
        out[2 * i] = digits[b[i] >> 4];
        out[2 * i + 1] = digits[b[i] & 15];
    }
    out[2 * n] = '\0';
}

void phev_sha256_hex(const void *data, size_t n, char out[65]) {
    unsigned char h[32];
    phev_sha256(data, n, h);
    hex(h, 32, out);
}

int phev_token_new(char token[PHEV_TOKEN_MAX], char prefix[PHEV_TOKEN_PREFIX_LEN + 1]) {
    unsigned char p[PHEV_TOKEN_PREFIX_LEN / 2], sec[SECRET_BYTES];
    if (RAND_bytes(p, sizeof p) != 1 || RAND_bytes(sec, sizeof sec) != 1) return -1;
    char sec_hex[2 * SECRET_BYTES + 1];
    hex(p, sizeof p, prefix);
    hex(sec, sizeof sec, sec_hex);
    snprintf(token, PHEV_TOKEN_MAX, "phv_%s_%s", prefix, sec_hex);
    OPENSSL_cleanse(sec, sizeof sec);
    OPENSSL_cleanse(sec_hex, sizeof sec_hex);
    return 0;
}

int phev_admin_token_new(char token[PHEV_TOKEN_MAX]) {
    unsigned char sec[SECRET_BYTES];
    if (RAND_bytes(sec, sizeof sec) != 1) return -1;
    char sec_hex[2 * SECRET_BYTES + 1];
    hex(sec, sizeof sec, sec_hex);
    snprintf(token, PHEV_TOKEN_MAX, "phv_admin_%s", sec_hex);
    OPENSSL_cleanse(sec, sizeof sec);
    return 0;
}

const char *phev_bearer(const char *authorization) {
    if (!authorization || strncasecmp(authorization, "Bearer ", 7)) return NULL;
    const char *t = authorization + 7;
    while (*t == ' ') t++;
    return *t ? t : NULL;
}

/* "phv_" + 12 hex + "_" + 48 hex: anything else is refused before any lookup. */
static int token_prefix(const char *token, char prefix[PHEV_TOKEN_PREFIX_LEN + 1]) {
    if (strlen(token) != 4 + PHEV_TOKEN_PREFIX_LEN + 1 + 2 * SECRET_BYTES ||
        strncmp(token, "phv_", 4) || token[4 + PHEV_TOKEN_PREFIX_LEN] != '_')
        return -1;
    for (int i = 0; i < PHEV_TOKEN_PREFIX_LEN; i++) {
        char c = token[4 + i];
        if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return -1;
        prefix[i] = c;
    }
    prefix[PHEV_TOKEN_PREFIX_LEN] = '\0';
    return 0;
}

typedef struct {
    unsigned char hash[32];
    int64_t id;
    char name[64];
    int found;
} team_match;

static void on_team(void *ctx, const store_team_row *row) {
    team_match *m = ctx;
    if (!row->token_hash) return;
    if (CRYPTO_memcmp(row->token_hash, m->hash, 32) == 0) {
        m->found = 1;
        m->id = row->id;
        snprintf(m->name, sizeof m->name, "%s", row->name);
    }
}

int phev_auth_team(phev_store *s, const char *token, int64_t *team_id, char name[64]) {
    char prefix[PHEV_TOKEN_PREFIX_LEN + 1];
    if (!token || token_prefix(token, prefix)) return -1;
    team_match m;
    memset(&m, 0, sizeof m);
    phev_sha256(token, strlen(token), m.hash);
    if (store_team_by_prefix(s, prefix, on_team, &m) != STORE_OK || !m.found) return -1;
    *team_id = m.id;
    snprintf(name, 64, "%s", m.name);
    return 0;
}

int phev_auth_admin(const char *token, const unsigned char admin_hash[32]) {
    if (!token) return 0;
    unsigned char h[32];
    phev_sha256(token, strlen(token), h);
    return CRYPTO_memcmp(h, admin_hash, 32) == 0;
}

int phev_auth_new_team(phev_store *s, const char *name, char token[PHEV_TOKEN_MAX], int64_t *id,
                       char public_id[PHEV_ID_MAX]) {
    char prefix[PHEV_TOKEN_PREFIX_LEN + 1];
    if (phev_token_new(token, prefix)) return STORE_ERROR;
    unsigned char hash[32];
    phev_sha256(token, strlen(token), hash);
    return store_team_create(s, name, prefix, hash, id, public_id);
}
