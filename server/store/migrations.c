/* The schema's migrations (store.h): read from a directory or given (embedded), checked for
 * their numbering, and applied in order. */
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "embedded.h"
#include "store_impl.h"

#define MAX_MIGRATIONS 999

/* NNN of NNN_name.sql, or -1. */
static int migration_number(const char *name) {
    size_t n = strlen(name);
    if (n < 9 || strcmp(name + n - 4, ".sql") || name[3] != '_') return -1;
    for (int i = 0; i < 3; i++)
        if (name[i] < '0' || name[i] > '9') return -1;
    return (name[0] - '0') * 100 + (name[1] - '0') * 10 + (name[2] - '0');
}

static int cmp_migration(const void *a, const void *b) {
    return migration_number(((const store_migration *)a)->name) -
           migration_number(((const store_migration *)b)->name);
}

static char *read_text(const char *path) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    char *buf = NULL;
    long n;
    if (fseek(f, 0, SEEK_END) == 0 && (n = ftell(f)) >= 0 && fseek(f, 0, SEEK_SET) == 0 &&
        (buf = malloc((size_t)n + 1))) {
        if (fread(buf, 1, (size_t)n, f) == (size_t)n)
            buf[n] = '\0';
        else {
            free(buf);
            buf = NULL;
        }
    }
    fclose(f);
    return buf;
}

void store_migrations_free(store_migration *m, int n) {
    for (int i = 0; m && i < n; i++) {
        free((char *)m[i].name);
        free((char *)m[i].sql);
    }
    free(m);
}

int store_migrations_read(const char *dir, store_migration **out, int *n, char *errbuf,
                          size_t errlen) {
    *out = NULL;
    *n = 0;
    DIR *d = opendir(dir);
    if (!d) return snprintf(errbuf, errlen, "cannot open migrations directory '%s'", dir), -1;
    store_migration *m = calloc(MAX_MIGRATIONS, sizeof *m);
    int rc = m ? 0 : (snprintf(errbuf, errlen, "out of memory"), -1);
    for (struct dirent *e; !rc && (e = readdir(d));) {
        if (migration_number(e->d_name) < 1 || *n == MAX_MIGRATIONS) continue;
        char path[4400];
        snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        m[*n].name = strdup(e->d_name);
        m[*n].sql = read_text(path);
        if (!m[(*n)++].sql) rc = (snprintf(errbuf, errlen, "cannot read %s", path), -1);
    }
    closedir(d);
    if (rc) {
        store_migrations_free(m, *n);
        *n = 0;
        return -1;
    }
    *out = m;
    return 0;
}

int store_migrations_builtin(store_migration **out, int *n, char *errbuf, size_t errlen) {
    static const char dir[] = "migrations/";
    int count = 0;
    for (const phev_embedded *e = phev_embedded_files; e->path; e++)
        count += !strncmp(e->path, dir, sizeof dir - 1);
    *n = 0;
    *out = calloc((size_t)count + 1, sizeof **out);
    int rc = *out ? 0 : -1;
    for (const phev_embedded *e = phev_embedded_files; !rc && e->path; e++)
        if (!strncmp(e->path, dir, sizeof dir - 1)) {
            store_migration *m = &(*out)[(*n)++];
            m->name = strdup(e->path + sizeof dir - 1);
            m->sql = strdup(e->data);
            if (!m->name || !m->sql) rc = -1;
        }
    if (rc) {
        snprintf(errbuf, errlen, "out of memory");
        store_migrations_free(*out, *n);
        *out = NULL;
        *n = 0;
    }
    return rc;
}

/* Sorted by number; refuses gaps and duplicates so that two databases at the same
 * user_version always have the same schema. */
static int sorted(const store_migration *m, int n, store_migration *out, char *errbuf,
                  size_t errlen) {
    memcpy(out, m, (size_t)n * sizeof *m);
    qsort(out, (size_t)n, sizeof *out, cmp_migration);
    for (int i = 0; i < n; i++)
        if (migration_number(out[i].name) != i + 1)
            return snprintf(errbuf, errlen,
                            "migrations must be numbered 001, 002, ... without "
                            "gaps or duplicates: found %s",
                            out[i].name),
                   -1;
    return 0;
}

int store_user_version(phev_store *s) {
    sqlite3_stmt *st;
    int v = -1;
    if (sqlite3_prepare_v2(s->db, "PRAGMA user_version", -1, &st, NULL) == SQLITE_OK &&
        sqlite3_step(st) == SQLITE_ROW)
        v = sqlite3_column_int(st, 0);
    sqlite3_finalize(st);
    return v;
}

/* One migration and the version bump in one transaction: a failure leaves the previous schema.
 * Migrations are part of the program, not input, so they run as scripts. */
static int apply(phev_store *s, const store_migration *m, char *errbuf, size_t errlen) {
    char bump[64];
    snprintf(bump, sizeof bump, "PRAGMA user_version = %d", migration_number(m->name));
    char *msg = NULL;
    int rc = sqlite3_exec(s->db, "BEGIN IMMEDIATE", NULL, NULL, &msg);
    if (rc == SQLITE_OK) rc = sqlite3_exec(s->db, m->sql, NULL, NULL, &msg);
    if (rc == SQLITE_OK) rc = sqlite3_exec(s->db, bump, NULL, NULL, &msg);
    if (rc == SQLITE_OK) rc = sqlite3_exec(s->db, "COMMIT", NULL, NULL, &msg);
    if (rc != SQLITE_OK) {
        snprintf(errbuf, errlen, "migration %s failed: %s", m->name, msg ? msg : "?");
        sqlite3_exec(s->db, "ROLLBACK", NULL, NULL, NULL);
    }
    sqlite3_free(msg);
    return rc == SQLITE_OK ? 0 : -1;
}

int store_migrate(phev_store *s, const store_migration *given, int n, int *created, char *errbuf,
                  size_t errlen) {
    if (n > MAX_MIGRATIONS) return snprintf(errbuf, errlen, "too many migrations"), -1;
    static store_migration m[MAX_MIGRATIONS];
    if (sorted(given, n, m, errbuf, errlen)) return -1;
    int v = store_user_version(s);
    if (v < 0) return snprintf(errbuf, errlen, "cannot read user_version"), -1;
    if (v > n)
        return snprintf(errbuf, errlen,
                        "the database is at schema version %d but only %d migrations are known: "
                        "it was written by a newer phevlife",
                        v, n),
               -1;
    *created = v == 0;
    for (int i = v; i < n; i++)
        if (apply(s, &m[i], errbuf, errlen)) return -1;
    return 0;
}
