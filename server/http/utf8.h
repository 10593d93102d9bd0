/* UTF-8 checks for text that reaches JSON (issue 15): jansson refuses a string that is not valid
 * UTF-8, so a message echoing a client's bytes, or cut in the middle of a character, would lose
 * the member it belonged to. */
#ifndef PHEV_UTF8_H
#define PHEV_UTF8_H

#include <stddef.h>

/* Whether s[0..n) is valid UTF-8 (no overlong forms, surrogates or code points over U+10FFFF). */
int phev_utf8_valid(const char *s, size_t n);
/* Makes the NUL-terminated s valid UTF-8 in place: each byte that does not start a valid
 * sequence becomes '?', and a sequence cut short at the end (a truncation) is dropped. */
void phev_utf8_clean(char *s);

#endif
