#include "embedded.h"

#include <string.h>

const phev_embedded *phev_embedded_find(const char *path) {
    for (const phev_embedded *e = phev_embedded_files; e->path; e++)
        if (!strcmp(e->path, path)) return e;
    return NULL;
}
