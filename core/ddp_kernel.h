/* The optimiser's hot loop (model.md section 10): the 1 s pack model of battery.h stepped from
 * many states at once, each with its own fuel-cell bus power, over a range of driving seconds.
 *
 * Three paths compute it: a portable scalar one (the model exactly as battery.h states it) and
 * AVX2 and AVX-512 ones that step 4 or 8 states per instruction. The vector paths perform, lane
 * by lane, the same IEEE double operations in the same order as the scalar path (no fused
 * multiply-add, no reciprocal approximations: +, -, *, / and sqrt are correctly rounded on every
 * path), so every path gives bit-identical results and no result depends on the machine. The
 * best path the processor supports is selected once; tests run every available path against the
 * scalar one. */
#ifndef PHEV_DDP_KERNEL_H
#define PHEV_DDP_KERNEL_H

#include "battery.h"
#include "cycle.h"
#include "error.h"

typedef enum {
    PHEV_KERNEL_AUTO, /* the best path this processor supports */
    PHEV_KERNEL_SCALAR,
    PHEV_KERNEL_AVX2,
    PHEV_KERNEL_AVX512,
} phev_kernel_kind;

/* The day's pack table rearranged for the vector paths: per 0.001-SOC row, the values one
 * second needs and their differences to the next row, so that one row read gives
 * value + f * difference, the very operations of PHEV_LERP. */
enum { PHEV_KROW_EM, PHEV_KROW_R, PHEV_KROW_X, PHEV_KROW_CAL, PHEV_KROW_N = 8 };
#define PHEV_KERNEL_LEVELS 10 /* 2^10 > PHEV_LUT_N + 1 rows */

typedef struct {
    /* [0] discharging: em, r_dis, phi, cal; [1] charging: em, r_chg, eps, cal; then the four
     * differences to the next row */
    _Alignas(64) double row[2][PHEV_LUT_N + 1][PHEV_KROW_N];
    /* p_dis_max, p_chg_min, and their differences */
    _Alignas(64) double lim[PHEV_LUT_N + 1][4];
    /* 1 / f_C and its difference (lead-acid's rate-dependent capacity), as pairs and as two
     * arrays from entry -8 (rate_v[8 + k]), padded with the first and the last entry so that
     * the 16 entries around any k can be read */
    _Alignas(64) double rate[PHEV_RATE_LUT_N + 1][2];
    _Alignas(64) double rate_v[PHEV_RATE_LUT_N + 24], rate_d[PHEV_RATE_LUT_N + 24];
    /* Range extremes of the limits (sparse tables: level l holds, from each row, the smallest
     * p_dis_max and the largest p_chg_min of the next 2^l rows), less a margin: a second whose
     * powers all lie between the bounds of the rows its states read needs no limit lookups. */
    double dis_floor[PHEV_KERNEL_LEVELS][PHEV_LUT_N + 1];
    double chg_ceil[PHEV_KERNEL_LEVELS][PHEV_LUT_N + 1];
    unsigned long fixed_id; /* the pack build these are from (battery.h), 0 for none */
} phev_kernel_tables;

/* One day's stepping problem. */
typedef struct {
    const phev_pack_day *pack;
    const phev_kernel_tables *tables;
    const double *bus_w, *regen_w; /* per driving second */
    const phev_pause *pauses;
    int n_pauses;
    double soc_min, soc_max;        /* soft window */
    double soft_weight, soft_width; /* soft penalty (day.h phev_soft_penalty) */
    /* NULL, or where each state's SOC after each second goes: trace[(k - k0) * trace_stride +
     * q], 64-byte aligned, trace_stride a multiple of 8 at least n (the padding lanes of a
     * vector path are written too). The forward pass records its path with it (ddp.c). */
    double *trace;
    int trace_stride;
} phev_kernel_job;

/* Bounds on the limits over table rows first..last: no interpolated p_dis_max on them is below
 * *dis_floor, no p_chg_min above *chg_ceil. */
static inline void phev_kernel_limit_bounds(const phev_kernel_tables *t, int first, int last,
                                            double *dis_floor, double *chg_ceil) {
    int l = 31 - __builtin_clz((unsigned)(last - first + 1)), second = last - (1 << l) + 1;
    double a = t->dis_floor[l][first], b = t->dis_floor[l][second];
    double c = t->chg_ceil[l][first], d = t->chg_ceil[l][second];
    *dis_floor = a < b ? a : b;
    *chg_ceil = c > d ? c : d;
}

/* Most states one call steps at once (larger calls are split). */
#define PHEV_KERNEL_MAX_STATES 1024

void phev_kernel_tables_build(const phev_pack_day *pack, phev_kernel_tables *t);

/* The same tables, rewriting only the columns that age (phi_dod and the calendar wear) where
 * `t` was built from an earlier age of the same pack build (pack->fixed_id), as a lifetime's
 * days are: bit for bit phev_kernel_tables_build's. */
void phev_kernel_tables_refresh(const phev_pack_day *pack, phev_kernel_tables *t);

/* Steps k0..k1-1 from n states (soc0[q], fuel-cell bus power p_fc[q], finite); out: the end
 * SOC, the battery wear (cycling and calendar) and the soft penalty, all three NAN where a hard
 * limit was broken (such a state is discarded, so its chain need not be stepped further). */
typedef void (*phev_kernel_fn)(const phev_kernel_job *job, int k0, int k1, const double *p_fc,
                               const double *soc0, int n, double *soc_end, double *wear,
                               double *pen);

/* AUTO resolves to the widest path this processor (and its operating system) supports. */
phev_kernel_kind phev_kernel_resolve(phev_kernel_kind kind);
int phev_kernel_available(phev_kernel_kind kind);
/* The path's function (kind must be available). */
phev_kernel_fn phev_kernel_get(phev_kernel_kind kind);
const char *phev_kernel_name(phev_kernel_kind kind);
/* "auto", "scalar", "avx2", "avx512"; an unavailable path is refused under `field`. */
int phev_kernel_parse(const char *name, const char *field, phev_kernel_kind *out, phev_error *err);

/* Lanes each path steps per instruction (1, 4, 8). */
int phev_kernel_width(phev_kernel_kind kind);

/* The paths themselves (ddp_kernel.c, ddp_kernel_avx2.c, ddp_kernel_avx512.c; on other
 * processors than x86-64 the vector names stand for the scalar path and are never selected). */
void phev_kernel_scalar(const phev_kernel_job *job, int k0, int k1, const double *p_fc,
                        const double *soc0, int n, double *soc_end, double *wear, double *pen);
void phev_kernel_avx2(const phev_kernel_job *job, int k0, int k1, const double *p_fc,
                      const double *soc0, int n, double *soc_end, double *wear, double *pen);
void phev_kernel_avx512(const phev_kernel_job *job, int k0, int k1, const double *p_fc,
                        const double *soc0, int n, double *soc_end, double *wear, double *pen);

#endif
