/* Bearer tokens (issue 5): a team token is "phv_<prefix>_<secret>", 12 and 48 hex digits from
 * the system's CSPRNG (OpenSSL RAND_bytes). The database keeps the prefix, to find the team, and
 * the SHA-256 of the whole token, compared in constant time (CRYPTO_memcmp): the secret itself
 * is never stored, logged or used as an index key. The admin token may be any string of 16 to
 * 256 printable bytes (from --admin-token-file); only its hash is kept in memory. */
#ifndef PHEV_AUTH_H
#define PHEV_AUTH_H

#include <stddef.h>
#include <stdint.h>

#include "store.h"

#define PHEV_TOKEN_MAX 72
#define PHEV_TOKEN_PREFIX_LEN 12
#define PHEV_ADMIN_TOKEN_MIN 16
#define PHEV_ADMIN_TOKEN_MAX 256

void phev_sha256(const void *data, size_t n, unsigned char out[32]);
/* Lower-case hex of the SHA-256 (65 bytes with the NUL). */
void phev_sha256_hex(const void *data, size_t n, char out[65]);

/* A new team token and its prefix; -1 if the CSPRNG fails. */
int phev_token_new(char token[PHEV_TOKEN_MAX], char prefix[PHEV_TOKEN_PREFIX_LEN + 1]);
/* A new admin token "phv_admin_<48 hex>". */
int phev_admin_token_new(char token[PHEV_TOKEN_MAX]);

/* The token of an "Authorization: Bearer TOKEN" header value, or NULL. */
const char *phev_bearer(const char *authorization);

/* The team a token belongs to: 0 and *team_id / name, or -1 (unknown or malformed token). */
int phev_auth_team(phev_store *s, const char *token, int64_t *team_id, char name[64]);
/* Whether token hashes to admin_hash (constant time). */
int phev_auth_admin(const char *token, const unsigned char admin_hash[32]);

/* Creates a team with a fresh token (returned here once; only its hash is stored). Returns a
 * STORE_* code: STORE_CONFLICT when the name is taken. */
int phev_auth_new_team(phev_store *s, const char *name, char token[PHEV_TOKEN_MAX], int64_t *id,
                       char public_id[PHEV_ID_MAX]);

#endif
