#include "bank_cache.h"

#include <pthread.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "auth.h"
#include "bank_json.h"

typedef struct {
    char key[80];
    phev_bank *bank;
    int refs;
    uint64_t used; /* LRU clock */
} entry;

static entry g_entries[PHEV_BANK_CACHE_MAX];
static uint64_t g_clock;
static pthread_mutex_t g_mu = PTHREAD_MUTEX_INITIALIZER;

static entry *find_key(const char *key) {
    for (int i = 0; i < PHEV_BANK_CACHE_MAX; i++)
        if (g_entries[i].bank && !strcmp(g_entries[i].key, key)) return &g_entries[i];
    return NULL;
}

static entry *find_bank(const phev_bank *b) {
    for (int i = 0; i < PHEV_BANK_CACHE_MAX; i++)
        if (g_entries[i].bank == b) return &g_entries[i];
    return NULL;
}

/* A free slot, or the least recently used unreferenced one (its bank freed); NULL if all busy. */
static entry *free_slot(void) {
    entry *best = NULL;
    for (int i = 0; i < PHEV_BANK_CACHE_MAX; i++) {
        entry *e = &g_entries[i];
        if (!e->bank) return e;
        if (e->refs == 0 && (!best || e->used < best->used)) best = e;
    }
    if (best) {
        phev_bank_free(best->bank);
        free(best->bank);
        best->bank = NULL;
    }
    return best;
}

static const phev_bank *lookup(const char *key) {
    pthread_mutex_lock(&g_mu);
    entry *e = find_key(key);
    if (e) {
        e->refs++;
        e->used = ++g_clock;
    }
    pthread_mutex_unlock(&g_mu);
    return e ? e->bank : NULL;
}

/* Inserts a freshly built bank, unless another thread built the same meanwhile (then ours goes
 * and theirs is returned). With every slot referenced the bank is handed out uncached: release
 * frees it. */
static const phev_bank *insert(const char *key, phev_bank *b) {
    pthread_mutex_lock(&g_mu);
    entry *e = find_key(key);
    if (e) {
        phev_bank_free(b);
        free(b);
    } else if ((e = free_slot())) {
        snprintf(e->key, sizeof e->key, "%s", key);
        e->bank = b;
        e->refs = 0;
    }
    const phev_bank *out = b;
    if (e) {
        e->refs++;
        e->used = ++g_clock;
        out = e->bank;
    }
    pthread_mutex_unlock(&g_mu);
    return out;
}

typedef int (*build_fn)(const void *arg, phev_bank *out, phev_error *err);

static const phev_bank *get(const char *key, build_fn build, const void *arg, phev_error *err) {
    const phev_bank *hit = lookup(key);
    if (hit) return hit;
    phev_bank *b = malloc(sizeof *b);
    if (!b) {
        phev_fail(err, "/bank", "out of memory");
        return NULL;
    }
    if (build(arg, b, err)) { /* built outside the lock: it may take a while */
        free(b);
        return NULL;
    }
    return insert(key, b);
}

static int build_json(const void *arg, phev_bank *out, phev_error *err) {
    return phev_bank_from_json(arg, out, err);
}

static int build_preset(const void *arg, phev_bank *out, phev_error *err) {
    return phev_bank_preset(arg, out, err);
}

/* The cache key of a definition: the SHA-256 of its compact text; -1 when out of memory. */
static int definition_key(const json_t *definition, char key[80]) {
    char *text = json_dumps(definition, PHEV_JSON_FLAGS | JSON_SORT_KEYS);
    if (!text) return -1;
    snprintf(key, 80, "def:");
    phev_sha256_hex(text, strlen(text), key + 4);
    free(text);
    return 0;
}

const phev_bank *phev_bank_cache_get(const json_t *definition, phev_error *err) {
    char key[80];
    if (definition_key(definition, key)) {
        phev_fail(err, "/bank", "out of memory");
        return NULL;
    }
    return get(key, build_json, definition, err);
}

const phev_bank *phev_bank_cache_find(const json_t *definition) {
    char key[80];
    return definition_key(definition, key) ? NULL : lookup(key);
}

static void preset_key(const char *name, char key[80]) {
    snprintf(key, 80, "preset:%.60s", name);
}

const phev_bank *phev_bank_cache_preset(const char *name, phev_error *err) {
    char key[80];
    preset_key(name, key);
    return get(key, build_preset, name, err);
}

const phev_bank *phev_bank_cache_preset_find(const char *name) {
    char key[80];
    preset_key(name, key);
    return lookup(key);
}

void phev_bank_cache_release(const phev_bank *b) {
    if (!b) return;
    pthread_mutex_lock(&g_mu);
    entry *e = find_bank(b);
    if (e) e->refs--;
    pthread_mutex_unlock(&g_mu);
    if (!e) { /* handed out uncached */
        phev_bank_free((phev_bank *)b);
        free((phev_bank *)b);
    }
}

void phev_bank_cache_clear(void) {
    pthread_mutex_lock(&g_mu);
    for (int i = 0; i < PHEV_BANK_CACHE_MAX; i++) {
        if (!g_entries[i].bank) continue;
        phev_bank_free(g_entries[i].bank);
        free(g_entries[i].bank);
        g_entries[i].bank = NULL;
    }
    pthread_mutex_unlock(&g_mu);
}
