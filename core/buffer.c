#include "buffer.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Doubling keeps the cost of n puts linear in the bytes put. */
int phev_buffer_reserve(phev_buffer *b, size_t extra) {
    if (b->failed) return -1;
    if (extra >= (size_t)-1 - b->len) return b->failed = 1, -1;
    size_t need = b->len + extra + 1;
    if (need <= b->cap) return 0;
    size_t cap = b->cap ? b->cap : 4096;
    while (cap < need) cap = cap > (size_t)-1 / 2 ? need : cap * 2;
    char *grown = realloc(b->data, cap);
    if (!grown) return b->failed = 1, -1;
    b->data = grown;
    b->cap = cap;
    return 0;
}

int phev_buffer_put(phev_buffer *b, const void *bytes, size_t n) {
    if (phev_buffer_reserve(b, n)) return -1;
    if (n) memcpy(b->data + b->len, bytes, n);
    b->len += n;
    b->data[b->len] = '\0';
    return 0;
}

int phev_buffer_printf(phev_buffer *b, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(NULL, 0, fmt, ap);
    va_end(ap);
    if (n < 0 || phev_buffer_reserve(b, (size_t)n)) return b->failed = 1, -1;
    va_start(ap, fmt);
    vsnprintf(b->data + b->len, b->cap - b->len, fmt, ap);
    va_end(ap);
    b->len += (size_t)n;
    return 0;
}

void phev_buffer_free(phev_buffer *b) {
    free(b->data);
    memset(b, 0, sizeof *b);
}
