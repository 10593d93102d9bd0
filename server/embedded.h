/* The data files the service needs, embedded in the binary at build time (tools/embed.c):
 * migrations/NNN_name.sql, server/openapi.json and the dashboard under static/. `phevlife serve`
 * reads them from here unless --root names a source tree to read them from instead (development).
 */
#ifndef PHEV_EMBEDDED_H
#define PHEV_EMBEDDED_H

#include <stddef.h>

typedef struct {
    const char *path; /* as in the source tree: "static/index.html" */
    const char *data; /* len bytes, then a NUL */
    size_t len;
    const char *gz; /* its gzip form (gz_len bytes) when smaller (dashboard text), else NULL */
    size_t gz_len;
} phev_embedded;

/* Every embedded file, in the order the build gave them (migrations sorted), then {NULL}. */
extern const phev_embedded phev_embedded_files[];

/* The file at path, or NULL. */
const phev_embedded *phev_embedded_find(const char *path);

#endif
