/* A growing byte string, always NUL-terminated once anything was put in it: a request body as it
 * arrives, a command's output, the /metrics page, a CSV text. An allocation that fails leaves
 * what came before and marks the buffer `failed`, so that a writer of many pieces checks once at
 * the end. */
#ifndef PHEV_BUFFER_H
#define PHEV_BUFFER_H

#include <stddef.h>

typedef struct {
    char *data;
    size_t len, cap;
    int failed; /* a put did not fit in memory: data is incomplete */
} phev_buffer;

/* Makes room for `extra` more bytes and a NUL after them, for a writer that fills data + len
 * itself and then adds to len (and writes the NUL if it wants a string); -1 as phev_buffer_put. */
int phev_buffer_reserve(phev_buffer *b, size_t extra);
/* Appends n bytes (n may be 0, which still makes data a string); -1 when memory ran out or an
 * earlier put failed. */
int phev_buffer_put(phev_buffer *b, const void *bytes, size_t n);
/* Appends printf's text; -1 as phev_buffer_put. */
int phev_buffer_printf(phev_buffer *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* Frees the bytes and empties the buffer for reuse. */
void phev_buffer_free(phev_buffer *b);

#endif
