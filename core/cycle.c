#include "cycle.h"
#include "cycle_data.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define KMH_TO_MS (1.0 / 3.6)

static const char *const builtin_names[] = {"udds", "hwfet",   "us06",     "nycc", "la92",
                                            "ftp",  "commute", "udds-lsv", NULL};

const char *const *phev_cycle_builtin_names(void) {
    return builtin_names;
}

const char *phev_cycle_builtin_description(const char *name) {
    if (!strcmp(name, "commute"))
        return "US06, UDDS, NYCC out; 8 h parked at work (compressed); NYCC, UDDS, US06 back";
    if (!strcmp(name, "udds-lsv"))
        return "UDDS scaled to a 40 km/h top speed, repeated with compressed stops to 97.03 km "
               "over 8 h (thesis paper 1)";
    if (!strcmp(name, "udds")) return "EPA Urban Dynamometer Driving Schedule";
    if (!strcmp(name, "hwfet")) return "EPA Highway Fuel Economy Test";
    if (!strcmp(name, "us06")) return "EPA US06 supplemental (aggressive) schedule";
    if (!strcmp(name, "nycc")) return "EPA New York City Cycle";
    if (!strcmp(name, "la92")) return "CARB LA92 unified cycle";
    if (!strcmp(name, "ftp")) return "EPA FTP-75 (UDDS plus bag 3, no hot soak)";
    return NULL;
}

static const phev_cycle_data *find_data(const char *name) {
    for (const phev_cycle_data *d = phev_cycle_data_table; d->name; d++)
        if (!strcmp(d->name, name)) return d;
    return NULL;
}

static int alloc_cycle(phev_cycle *c, int n, const char *name, const char *field, phev_error *err) {
    memset(c, 0, sizeof *c);
    if (n < 2 || n > PHEV_CYCLE_MAX_SAMPLES)
        return phev_fail(err, field, "a cycle needs 2 to %d samples at 1 Hz, got %d",
                         PHEV_CYCLE_MAX_SAMPLES, n);
    c->speed_ms = malloc((size_t)n * sizeof *c->speed_ms);
    if (!c->speed_ms) return phev_fail(err, field, "out of memory for %d samples", n);
    c->n = n;
    snprintf(c->name, sizeof c->name, "%s", name ? name : "cycle");
    return 0;
}

void phev_cycle_free(phev_cycle *c) {
    if (!c) return;
    free(c->speed_ms);
    c->speed_ms = NULL;
    c->n = 0;
}

int phev_cycle_from_kmh(const double *kmh, int n, const char *name, const char *field,
                        phev_cycle *out, phev_error *err) {
    if (alloc_cycle(out, n, name, field, err)) return -1;
    for (int i = 0; i < n; i++) {
        if (!isfinite(kmh[i]) || kmh[i] < 0.0 || kmh[i] > PHEV_CYCLE_MAX_KMH) {
            phev_cycle_free(out);
            return phev_fail(err, field, "speed at t = %d s is %g km/h; must be in [0, %g]", i,
                             kmh[i], PHEV_CYCLE_MAX_KMH);
        }
        out->speed_ms[i] = kmh[i] * KMH_TO_MS;
    }
    return 0;
}

/* Appends `n` samples of `kmh` (scaled by `scale`), merging the shared standstill at the joint,
 * after an optional compressed pause at the joint. */
typedef struct {
    phev_cycle *c;
    int cap;
} builder;

static void append(builder *b, const double *kmh, int n, double scale, double pause_s) {
    phev_cycle *c = b->c;
    int start = 0;
    if (c->n > 0) {
        start = 1; /* sample 0 of the next piece is the standstill the last one ended at */
        if (pause_s > 0.0 && c->n_pauses < PHEV_CYCLE_MAX_PAUSES)
            c->pauses[c->n_pauses++] = (phev_pause){c->n - 1, pause_s};
    }
    for (int i = start; i < n && c->n < b->cap; i++)
        c->speed_ms[c->n++] = kmh[i] * scale * KMH_TO_MS;
}

static int build_commute(phev_cycle *c, phev_error *err) {
    const phev_cycle_data *us06 = find_data("us06"), *udds = find_data("udds"),
                          *nycc = find_data("nycc");
    int cap = 2 * (us06->n + udds->n + nycc->n);
    if (alloc_cycle(c, cap, "commute", "/cycle", err)) return -1;
    c->n = 0;
    builder b = {c, cap};
    append(&b, us06->speed_kmh, us06->n, 1.0, 0.0);
    append(&b, udds->speed_kmh, udds->n, 1.0, 0.0);
    append(&b, nycc->speed_kmh, nycc->n, 1.0, 0.0);
    append(&b, nycc->speed_kmh, nycc->n, 1.0, 8.0 * 3600.0); /* the working day, parked */
    append(&b, udds->speed_kmh, udds->n, 1.0, 0.0);
    append(&b, us06->speed_kmh, us06->n, 1.0, 0.0);
    return 0;
}

/* Distance in m of the first `n` samples of a km/h trace scaled by `scale`. */
static double prefix_distance_m(const double *kmh, int n, double scale) {
    double d = 0.0;
    for (int i = 0; i + 1 < n; i++) d += 0.5 * (kmh[i] + kmh[i + 1]) * scale * KMH_TO_MS;
    return d;
}

/* Thesis paper 1: UDDS scaled to the truck's 40 km/h top speed, repeated to 97.03 km; the last
 * repetition is cut at the stop that brings the distance closest to 97.03 km, and the stops
 * between repetitions (compressed pauses) fill the day's driving to 8 h. */
static int build_udds_lsv(phev_cycle *c, phev_error *err) {
    const phev_cycle_data *udds = find_data("udds");
    double vmax = 0.0;
    for (int i = 0; i < udds->n; i++) vmax = fmax(vmax, udds->speed_kmh[i]);
    const double scale = 40.0 / vmax, target_m = 97030.0, span_s = 8.0 * 3600.0;
    const double rep_m = prefix_distance_m(udds->speed_kmh, udds->n, scale);
    int full = (int)floor(target_m / rep_m);
    double remaining = target_m - full * rep_m;
    int cut = 1; /* samples of the partial repetition */
    double best = remaining;
    for (int i = 1; i < udds->n; i++) {
        if (udds->speed_kmh[i] != 0.0 || udds->speed_kmh[i - 1] == 0.0) continue;
        double miss = fabs(prefix_distance_m(udds->speed_kmh, i + 1, scale) - remaining);
        if (miss < best) {
            best = miss;
            cut = i + 1;
        }
    }
    int pieces = full + (cut > 1 ? 1 : 0);
    int cap = full * udds->n + cut;
    if (alloc_cycle(c, cap, "udds-lsv", "/cycle", err)) return -1;
    double drive_s = full * (udds->n - 1) + (cut - 1);
    double pause_s = pieces > 1 ? (span_s - drive_s) / (pieces - 1) : 0.0;
    c->n = 0;
    builder b = {c, cap};
    for (int r = 0; r < full; r++) append(&b, udds->speed_kmh, udds->n, scale, pause_s);
    if (cut > 1) append(&b, udds->speed_kmh, cut, scale, pause_s);
    return 0;
}

int phev_cycle_builtin(const char *name, phev_cycle *out, phev_error *err) {
    if (!strcmp(name, "commute")) return build_commute(out, err);
    if (!strcmp(name, "udds-lsv")) return build_udds_lsv(out, err);
    const phev_cycle_data *d = find_data(name);
    if (!d) return phev_fail(err, "/cycle", "unknown cycle '%s' (see `phevlife presets`)", name);
    return phev_cycle_from_kmh(d->speed_kmh, d->n, name, "/cycle", out, err);
}

/* Parses one number from `p` and moves it past; returns 0 on success. */
static int parse_number(const char **p, double *v) {
    char *end;
    while (**p == ' ' || **p == '\t') (*p)++;
    *v = strtod(*p, &end);
    if (end == *p) return -1;
    *p = end;
    while (**p == ' ' || **p == '\t') (*p)++;
    return 0;
}

static int skip_eol(const char **p) {
    if (**p == '\r') (*p)++;
    if (**p == '\n') {
        (*p)++;
        return 0;
    }
    return **p == '\0' ? 0 : -1;
}

int phev_cycle_from_csv(const char *text, const char *name, phev_cycle *out, phev_error *err) {
    const char *p = text;
    if (!strncmp(p, "\xEF\xBB\xBF", 3)) p += 3;
    const char *header = "time_s,speed_kmh";
    if (strncmp(p, header, strlen(header)))
        return phev_fail(err, "/cycle", "CSV line 1: the header must be '%s'", header);
    p += strlen(header);
    if (skip_eol(&p)) return phev_fail(err, "/cycle", "CSV line 1: unexpected text after header");
    int cap = 4096, n = 0;
    double *kmh = malloc((size_t)cap * sizeof *kmh);
    if (!kmh) return phev_fail(err, "/cycle", "out of memory");
    int line = 1, rc = 0;
    while (*p) {
        line++;
        if (*p == '\n' || (*p == '\r' && p[1] == '\n')) { /* tolerate trailing blank lines */
            skip_eol(&p);
            continue;
        }
        double t, v;
        if (parse_number(&p, &t) || *p++ != ',' || parse_number(&p, &v) || skip_eol(&p)) {
            rc = phev_fail(err, "/cycle", "CSV line %d: expected 'time_s,speed_kmh' numbers", line);
            break;
        }
        if (t != (double)n) {
            rc = phev_fail(err, "/cycle", "CSV line %d: time_s is %g, expected %d (1 Hz from 0)",
                           line, t, n);
            break;
        }
        if (n >= PHEV_CYCLE_MAX_SAMPLES) {
            rc = phev_fail(err, "/cycle", "CSV: more than %d rows", PHEV_CYCLE_MAX_SAMPLES);
            break;
        }
        if (n == cap) {
            cap *= 2;
            double *grown = realloc(kmh, (size_t)cap * sizeof *kmh);
            if (!grown) {
                rc = phev_fail(err, "/cycle", "out of memory");
                break;
            }
            kmh = grown;
        }
        kmh[n++] = v;
    }
    if (!rc) rc = phev_cycle_from_kmh(kmh, n, name, "/cycle", out, err);
    free(kmh);
    return rc;
}

double phev_cycle_distance_m(const phev_cycle *c) {
    double d = 0.0;
    for (int i = 0; i + 1 < c->n; i++) d += 0.5 * (c->speed_ms[i] + c->speed_ms[i + 1]);
    return d;
}

double phev_cycle_pause_s(const phev_cycle *c) {
    double s = 0.0;
    for (int i = 0; i < c->n_pauses; i++) s += c->pauses[i].duration_s;
    return s;
}

double phev_cycle_max_speed_ms(const phev_cycle *c) {
    double m = 0.0;
    for (int i = 0; i < c->n; i++) m = fmax(m, c->speed_ms[i]);
    return m;
}

double phev_cycle_duration_s(const phev_cycle *c) {
    return (c->n - 1) + phev_cycle_pause_s(c);
}
