#include "utf8.h"

#include <string.h>

/* The length of the valid sequence at s (at most n bytes available), or 0 if there is none;
 * *cut is set when the bytes are a valid start that the end of the text cut short. */
static size_t sequence(const unsigned char *s, size_t n, int *cut) {
    *cut = 0;
    unsigned c = s[0];
    size_t len;
    unsigned min;
    if (c < 0x80) return 1;
    if (c >= 0xc2 && c <= 0xdf)
        len = 2, min = 0x80;
    else if (c >= 0xe0 && c <= 0xef)
        len = 3, min = 0x800;
    else if (c >= 0xf0 && c <= 0xf4)
        len = 4, min = 0x10000;
    else
        return 0;
    unsigned cp = c & (0x3f >> (len - 1));
    for (size_t i = 1; i < len; i++) {
        if (i >= n) {
            *cut = 1;
            return 0;
        }
        if ((s[i] & 0xc0) != 0x80) return 0;
        cp = cp << 6 | (s[i] & 0x3f);
    }
    if (cp < min || cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff)) return 0;
    return len;
}

int phev_utf8_valid(const char *s, size_t n) {
    const unsigned char *u = (const unsigned char *)s;
    for (size_t i = 0; i < n;) {
        int cut;
        size_t k = sequence(u + i, n - i, &cut);
        if (!k) return 0;
        i += k;
    }
    return 1;
}

void phev_utf8_clean(char *s) {
    unsigned char *u = (unsigned char *)s;
    size_t n = strlen(s);
    for (size_t i = 0; i < n;) {
        int cut;
        size_t k = sequence(u + i, n - i, &cut);
        if (k) {
            i += k;
        } else if (cut) {
            u[i] = '\0';
            return;
        } else {
            u[i++] = '?';
        }
    }
}
