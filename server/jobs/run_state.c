#include "run_state.h"

#include <string.h>

#include "fields.h"

static const char tag[8] = {'p', 'h', 'v', 's', 'u', 'm', '0', '1'};

size_t phev_summary_pack(const phev_summary *s, unsigned char *out) {
    size_t n = sizeof tag;
    memcpy(out, tag, sizeof tag);
    for (const phev_field *f = phev_summary_fields(); f->name; f++) {
        if (!phev_field_is_number(f)) continue; /* eol_reason is stored with the run */
        double v = phev_field_get(s, f);
        memcpy(out + n, &v, sizeof v);
        n += sizeof v;
    }
    return n;
}

int phev_summary_unpack(const void *blob, size_t n, phev_summary *s) {
    memset(s, 0, sizeof *s);
    unsigned char probe[PHEV_SUMMARY_STATE_BYTES];
    if (n != phev_summary_pack(s, probe) || memcmp(blob, tag, sizeof tag)) return -1;
    size_t at = sizeof tag;
    for (const phev_field *f = phev_summary_fields(); f->name; f++) {
        if (!phev_field_is_number(f)) continue;
        double v;
        memcpy(&v, (const unsigned char *)blob + at, sizeof v);
        phev_field_set(s, f, v);
        at += sizeof v;
    }
    return 0;
}

double phev_run_progress(int days_done, int max_days, double delta_b, double delta_fc) {
    int cap = max_days > 0 ? max_days : PHEV_MAX_DAYS;
    double p = (double)days_done / cap;
    double wear = delta_b > delta_fc ? delta_b : delta_fc;
    if (wear > p) p = wear;
    return p < 0.0 ? 0.0 : p > 1.0 ? 1.0 : p;
}

double phev_run_eta_s(double progress, double compute_s) {
    if (progress <= 0.0 || compute_s <= 0.0) return -1.0;
    return compute_s * (1.0 - progress) / progress;
}
