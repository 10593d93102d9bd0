#include "json_write.h"

#include <math.h>

json_t *phev_json_number(double v) {
    return isfinite(v) ? json_real(v) : json_null();
}

json_t *phev_json_parsed(const char *text) {
    json_t *j = text ? json_loads(text, 0, NULL) : NULL;
    return j ? j : json_null();
}

json_t *phev_json_string_or_null(const char *s) {
    return s ? json_string(s) : json_null();
}

char *phev_json_dump(const json_t *j, int indent) {
    size_t layout = indent > 0 ? JSON_INDENT(indent > 31 ? 31 : indent) : JSON_COMPACT;
    return json_dumps(j, JSON_REAL_PRECISION(17) | JSON_ENCODE_ANY | layout);
}
