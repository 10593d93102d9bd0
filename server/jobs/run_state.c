#include "run_state.h"

#include <string.h>

static const char tag[8] = {'p', 'h', 'v', 's', 'u', 'm', '0', '1'};

/* The fields in storage order; integers travel as doubles (exact below 2^53). */
static void to_array(const phev_summary *s, double v[18]) {
    const double a[18] = {s->days,
                          s->distance_km,
                          s->h2_kg,
                          s->grid_kwh,
                          s->cost_h2,
                          s->cost_battery,
                          s->cost_grid,
                          s->cost_fc,
                          s->cost_replacement,
                          s->cost_total,
                          s->fc_hours,
                          (double)s->fc_starts,
                          (double)s->infeasible_s,
                          s->infeasible_days,
                          s->replacements,
                          s->delta_b,
                          s->delta_fc,
                          s->compute_ms};
    memcpy(v, a, sizeof a);
}

void phev_summary_pack(const phev_summary *s, unsigned char *out) {
    double v[18];
    to_array(s, v);
    memcpy(out, tag, sizeof tag);
    memcpy(out + sizeof tag, v, sizeof v);
}

int phev_summary_unpack(const void *blob, size_t n, phev_summary *s) {
    memset(s, 0, sizeof *s);
    if (n != PHEV_SUMMARY_STATE_BYTES || memcmp(blob, tag, sizeof tag)) return -1;
    double v[18];
    memcpy(v, (const unsigned char *)blob + sizeof tag, sizeof v);
    s->days = (int)v[0];
    s->distance_km = v[1];
    s->h2_kg = v[2];
    s->grid_kwh = v[3];
    s->cost_h2 = v[4];
    s->cost_battery = v[5];
    s->cost_grid = v[6];
    s->cost_fc = v[7];
    s->cost_replacement = v[8];
    s->cost_total = v[9];
    s->fc_hours = v[10];
    s->fc_starts = (long)v[11];
    s->infeasible_s = (long)v[12];
    s->infeasible_days = (int)v[13];
    s->replacements = (int)v[14];
    s->delta_b = v[15];
    s->delta_fc = v[16];
    s->compute_ms = v[17];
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
