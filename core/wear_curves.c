#include "wear_curves.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define N_OF(a) ((int)(sizeof(a) / sizeof((a)[0])))

/* n = a DOD^-b fitted by tools/fit_cycle_life.py to the thesis's four paper-2 lives (the exponent
 * bounded to b <= 3; docs/validation.md, "the inverse question"). A labelled sensitivity, never a
 * default: it is the curve the thesis's lives imply, not a measured one. */
#define FIT_PAPER2_A 640.0
#define FIT_PAPER2_B 2.9

double phev_naumann2020_fec_to_eol(double dod, double c_rate) {
    double k_rate = 0.0630 * c_rate + 0.0971;
    double k_dod = 4.0253 * pow(dod - 0.6, 3) + 1.0923;
    double per_sqrt_fec = k_rate * k_dod; /* % capacity loss per sqrt(FEC) */
    return pow(20.0 / per_sqrt_fec, 2);
}

double phev_naumann2018_k_soc(double soc) {
    return 2.8575 * pow(soc - 0.5, 3) + 0.60225;
}

static void naumann2020(phev_table *t) {
    t->n = 17;
    for (int i = 0; i < t->n; i++) {
        double dod = i == t->n - 1 ? 1.0 : 0.2 + 0.05 * i;
        t->x[i] = dod;
        t->y[i] = phev_naumann2020_fec_to_eol(dod, 1.0) / dod;
    }
}

static void sam_lfp(phev_table *t) {
    static const double dod[] = {0.4, 0.8, 1.0}, n[] = {14700, 9640, 7290};
    *t = phev_table_make(N_OF(dod), dod, n);
}

static void wang2011(phev_table *t) {
    static const double dod[] = {0.1, 1.0}, n[] = {79000, 7900};
    *t = phev_table_make(N_OF(dod), dod, n);
}

static void sam_leadacid(phev_table *t) {
    static const double dod[] = {0.3, 0.5, 0.6, 1.0}, n[] = {1353, 854, 714, 267};
    *t = phev_table_make(N_OF(dod), dod, n);
}

static void fit_paper2(phev_table *t) {
    t->n = 17;
    for (int i = 0; i < t->n; i++) {
        double dod = i == t->n - 1 ? 1.0 : 0.2 + 0.05 * i;
        t->x[i] = dod;
        t->y[i] = FIT_PAPER2_A * pow(dod, -FIT_PAPER2_B);
    }
}

static void flat(phev_table *t) {
    static const double x[] = {0.0}, y[] = {1.0};
    *t = phev_table_make(1, x, y);
}

static void naumann2018(phev_table *t) {
    t->n = 21;
    for (int i = 0; i < t->n; i++) {
        double soc = i == t->n - 1 ? 1.0 : 0.05 * i;
        t->x[i] = soc;
        t->y[i] = phev_naumann2018_k_soc(soc) / phev_naumann2018_k_soc(0.95);
    }
}

static const phev_wear_curve_info curves[] = {
    {"naumann2020-lfp", "cycle_life",
     "Naumann, Spingler, Jossen (2020), J. Power Sources 451, 227666: Sony/Murata US26650 "
     "LFP/graphite, Q_loss[%] = (0.0630 C + 0.0971)(4.0253 (DOD - 0.6)^3 + 1.0923) sqrt(FEC) "
     "(coefficients as in the authors' SimSES), cycles to 20 % loss at 1C, DOD 0.2-1 by 0.05",
     naumann2020},
    {"sam-lfp", "cycle_life",
     "NREL SAM BatteryStateful_LFPGraphite cycling matrix, cycles to 80 % at 40, 80, 100 % DOD "
     "(reference-data.md 1b-i); the sedan's default before issue 11",
     sam_lfp},
    {"wang2011-a123", "cycle_life",
     "Wang et al. (2011), J. Power Sources 196, 3942: A123 ANR26650, no DOD term; 7900 full "
     "cycles to 20 % loss at C/2 and 25 degC (reference-data.md 1b-iii), n = 7900 / DOD",
     wang2011},
    {"sam-leadacid", "cycle_life",
     "NREL SAM BatteryStateful_LeadAcid cycling matrix, cycles to 80 % at 30, 50, 60, 100 % DOD "
     "(reference-data.md 1a-i)",
     sam_leadacid},
    {"fit-thesis-paper2", "cycle_life",
     "not a source: n = 640 DOD^-2.9 fitted to the thesis's paper-2 lives "
     "(tools/fit_cycle_life.py, docs/validation.md), a labelled sensitivity, never a default",
     fit_paper2},
    {"flat", "storage_soc_stress", "phi_soc = 1 at every SOC (the thesis's paper 2)", flat},
    {"naumann2018-lfp", "storage_soc_stress",
     "Naumann, Schimpe, Keil, Hesse, Jossen (2018), J. Energy Storage 17, 153: k_SOC = "
     "2.8575 (SOC - 0.5)^3 + 0.60225 of the same cell, normalised to 1 at SOC 0.95 (the "
     "presets' storage SOC), SOC 0-1 by 0.05",
     naumann2018},
    {NULL, NULL, NULL, NULL},
};

const phev_wear_curve_info *phev_wear_curves(void) {
    return curves;
}

int phev_wear_curve(const char *field, const char *name, const char *pointer, phev_table *out,
                    phev_error *err) {
    char known[256] = "";
    size_t used = 0;
    for (int i = 0; curves[i].name; i++) {
        if (strcmp(curves[i].field, field)) continue;
        if (!strcmp(curves[i].name, name)) {
            memset(out, 0, sizeof *out);
            curves[i].build(out);
            return 0;
        }
        used += (size_t)snprintf(known + used, sizeof known - used, "%s%s", used ? ", " : "",
                                 curves[i].name);
        if (used >= sizeof known) used = sizeof known - 1;
    }
    return phev_fail(err, pointer, "unknown %s curve '%s' (known: %s)", field, name, known);
}
