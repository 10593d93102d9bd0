#include "ddp_kernel.h"

#include <math.h>
#include <pthread.h>
#include <string.h>

#include "day.h"

/* Margin that keeps the limit bounds conservative against the rounding of an interpolation
 * (a few units in the last place of values of order 1e3-1e5 W). */
#define LIMIT_MARGIN 1e-9

/* An interpolation between two rows never leaves [min, max] of the two by more than a few ulp;
 * p_dis_max >= 0 and p_chg_min <= 0 make 0 an exact bound as well. */
static double floor_bound(double v) {
    return v > 0.0 ? v * (1.0 - LIMIT_MARGIN) : 0.0;
}

static double ceil_bound(double v) {
    return v < 0.0 ? v * (1.0 - LIMIT_MARGIN) : 0.0;
}

/* Row i's aging columns and their differences to the next row, the very ones PHEV_LERP forms. */
static void age_rows(const phev_pack_day *pack, phev_kernel_tables *t, int i) {
    const phev_lut_row *r = &pack->lut[i], *n = i < PHEV_LUT_N ? r + 1 : r;
    double *d = t->row[0][i], *c = t->row[1][i];
    d[PHEV_KROW_X] = r->phi;
    d[PHEV_KROW_CAL] = c[PHEV_KROW_CAL] = r->cal;
    d[4 + PHEV_KROW_X] = n->phi - r->phi;
    d[4 + PHEV_KROW_CAL] = c[4 + PHEV_KROW_CAL] = n->cal - r->cal;
}

void phev_kernel_tables_refresh(const phev_pack_day *pack, phev_kernel_tables *t) {
    if (!t->fixed_id || t->fixed_id != pack->fixed_id) {
        phev_kernel_tables_build(pack, t);
        return;
    }
    for (int i = 0; i <= PHEV_LUT_N; i++) age_rows(pack, t, i);
}

void phev_kernel_tables_build(const phev_pack_day *pack, phev_kernel_tables *t) {
    t->fixed_id = pack->fixed_id;
    for (int i = 0; i <= PHEV_LUT_N; i++) {
        t->dis_floor[0][i] = floor_bound(pack->lut[i].p_dis_max);
        t->chg_ceil[0][i] = ceil_bound(pack->lut[i].p_chg_min);
    }
    for (int l = 1; l < PHEV_KERNEL_LEVELS; l++)
        for (int i = 0; i + (1 << l) <= PHEV_LUT_N + 1; i++) {
            int j = i + (1 << (l - 1));
            double a = t->dis_floor[l - 1][i], b = t->dis_floor[l - 1][j];
            double c = t->chg_ceil[l - 1][i], d = t->chg_ceil[l - 1][j];
            t->dis_floor[l][i] = a < b ? a : b;
            t->chg_ceil[l][i] = c > d ? c : d;
        }
    for (int i = 0; i <= PHEV_LUT_N; i++) {
        const phev_lut_row *r = &pack->lut[i], *n = i < PHEV_LUT_N ? r + 1 : r;
        double *d = t->row[0][i], *c = t->row[1][i], *l = t->lim[i];
        d[PHEV_KROW_EM] = c[PHEV_KROW_EM] = r->em;
        d[PHEV_KROW_R] = r->r_dis;
        c[PHEV_KROW_R] = r->r_chg;
        c[PHEV_KROW_X] = r->eps;
        /* the very differences PHEV_LERP forms */
        d[4 + PHEV_KROW_EM] = c[4 + PHEV_KROW_EM] = n->em - r->em;
        d[4 + PHEV_KROW_R] = n->r_dis - r->r_dis;
        c[4 + PHEV_KROW_R] = n->r_chg - r->r_chg;
        c[4 + PHEV_KROW_X] = n->eps - r->eps;
        age_rows(pack, t, i); /* phi_dod and the calendar wear */
        l[0] = r->p_dis_max;
        l[1] = r->p_chg_min;
        l[2] = n->p_dis_max - r->p_dis_max;
        l[3] = n->p_chg_min - r->p_chg_min;
    }
    for (int k = 0; k <= PHEV_RATE_LUT_N; k++) {
        t->rate[k][0] = pack->inv_rate[k];
        t->rate[k][1] = k < PHEV_RATE_LUT_N ? pack->inv_rate[k + 1] - pack->inv_rate[k] : 0.0;
    }
    for (int j = 0; j < PHEV_RATE_LUT_N + 24; j++) {
        int k = j - 8 < 0 ? 0 : j - 8 > PHEV_RATE_LUT_N ? PHEV_RATE_LUT_N : j - 8;
        t->rate_v[j] = t->rate[k][0];
        t->rate_d[j] = t->rate[k][1];
    }
}

/* One second of the pack from the optimiser's side: a broken hard limit sets *bad (and the
 * second runs at zero power so the chain stays finite; the point is discarded). */
static inline double dp_second(const phev_pack_day *pk, double soc, double p, double regen,
                               double *wear, int *bad) {
    double f, cur;
    const phev_lut_row *r = phev_pack_row(pk, soc, &f);
    double p_max = soc <= pk->soc_hard_min ? 0.0 : PHEV_LERP(r, p_dis_max, f);
    double p_min = soc >= pk->soc_hard_max ? 0.0 : PHEV_LERP(r, p_chg_min, f);
    if (p < p_min) p += regen < p_min - p ? regen : p_min - p;
    if (p > p_max || p < p_min) {
        *bad = 1;
        p = 0.0;
    }
    return phev_pack_step_at(pk, r, f, soc, p, wear, wear, &cur);
}

#define BLOCK 8 /* states stepped together: independent chains hide the sqrt latency */

static void scalar_block(const phev_kernel_job *job, int k0, int k1, const double *p_fc,
                         const double *soc0, int n, double *soc_out, double *wear_out,
                         double *pen_out) {
    const phev_pack_day *pk = job->pack;
    phev_objective o = {PHEV_OBJECTIVE_LINEAR, 1, job->soft_weight, job->soft_width};
    double soc[BLOCK], wear[BLOCK], pen[BLOCK];
    int bad[BLOCK];
    for (int q = 0; q < n; q++) {
        soc[q] = soc0[q];
        wear[q] = pen[q] = 0.0;
        bad[q] = 0;
    }
    int pause = 0, alive = n;
    while (pause < job->n_pauses && job->pauses[pause].at < k0) pause++;
    for (int k = k0; k < k1 && alive; k++) {
        for (; pause < job->n_pauses && job->pauses[pause].at == k; pause++)
            for (int q = 0; q < n; q++)
                wear[q] += phev_pack_calendar_rate(pk, soc[q]) * job->pauses[pause].duration_s;
        const double bus = job->bus_w[k], regen = job->regen_w[k];
        for (int q = 0; q < n; q++) {
            if (soc[q] < job->soc_min || soc[q] > job->soc_max)
                pen[q] += phev_soft_penalty(&o, job->soc_min, job->soc_max, soc[q]);
            int was_bad = bad[q];
            soc[q] = dp_second(pk, soc[q], bus - p_fc[q], regen, &wear[q], &bad[q]);
            alive -= bad[q] && !was_bad;
        }
        if (job->trace)
            for (int q = 0; q < n; q++)
                job->trace[(size_t)(k - k0) * (size_t)job->trace_stride + (size_t)q] = soc[q];
    }
    for (int q = 0; q < n; q++) {
        bad[q] |= soc[q] < pk->soc_hard_min || soc[q] > pk->soc_hard_max;
        soc_out[q] = bad[q] ? NAN : soc[q];
        wear_out[q] = bad[q] ? NAN : wear[q];
        pen_out[q] = bad[q] ? NAN : pen[q];
    }
}

void phev_kernel_scalar(const phev_kernel_job *job, int k0, int k1, const double *p_fc,
                        const double *soc0, int n, double *soc_end, double *wear, double *pen) {
    for (int i = 0; i < n; i += BLOCK) {
        phev_kernel_job part = *job;
        if (part.trace) part.trace += i;
        scalar_block(&part, k0, k1, p_fc + i, soc0 + i, n - i < BLOCK ? n - i : BLOCK, soc_end + i,
                     wear + i, pen + i);
    }
}

#if !(defined(__GNUC__) && defined(__x86_64__))
/* Elsewhere the vector paths are never selected (cpu_has); these keep the linker satisfied. */
void phev_kernel_avx2(const phev_kernel_job *job, int k0, int k1, const double *p_fc,
                      const double *soc0, int n, double *soc_end, double *wear, double *pen) {
    phev_kernel_scalar(job, k0, k1, p_fc, soc0, n, soc_end, wear, pen);
}

void phev_kernel_avx512(const phev_kernel_job *job, int k0, int k1, const double *p_fc,
                        const double *soc0, int n, double *soc_end, double *wear, double *pen) {
    phev_kernel_scalar(job, k0, k1, p_fc, soc0, n, soc_end, wear, pen);
}
#endif

static phev_kernel_kind best_kind;
static pthread_once_t best_once = PTHREAD_ONCE_INIT;

static int cpu_has(phev_kernel_kind kind) {
#if defined(__GNUC__) && defined(__x86_64__)
    __builtin_cpu_init();
    if (kind == PHEV_KERNEL_AVX512)
        return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq");
    if (kind == PHEV_KERNEL_AVX2) return __builtin_cpu_supports("avx2");
#endif
    return kind == PHEV_KERNEL_SCALAR;
}

static void pick_best(void) {
    best_kind = cpu_has(PHEV_KERNEL_AVX512) ? PHEV_KERNEL_AVX512
                : cpu_has(PHEV_KERNEL_AVX2) ? PHEV_KERNEL_AVX2
                                            : PHEV_KERNEL_SCALAR;
}

phev_kernel_kind phev_kernel_resolve(phev_kernel_kind kind) {
    if (kind != PHEV_KERNEL_AUTO) return kind;
    pthread_once(&best_once, pick_best);
    return best_kind;
}

int phev_kernel_available(phev_kernel_kind kind) {
    return kind == PHEV_KERNEL_AUTO || cpu_has(kind);
}

phev_kernel_fn phev_kernel_get(phev_kernel_kind kind) {
    switch (phev_kernel_resolve(kind)) {
    case PHEV_KERNEL_AVX512:
        return phev_kernel_avx512;
    case PHEV_KERNEL_AVX2:
        return phev_kernel_avx2;
    default:
        return phev_kernel_scalar;
    }
}

static const char *const kernel_names[] = {"auto", "scalar", "avx2", "avx512"};

const char *phev_kernel_name(phev_kernel_kind kind) {
    return kernel_names[kind];
}

int phev_kernel_width(phev_kernel_kind kind) {
    static const int width[] = {0, 1, 4, 8};
    return width[phev_kernel_resolve(kind)];
}

int phev_kernel_parse(const char *name, const char *field, phev_kernel_kind *out, phev_error *err) {
    for (int k = 0; k < (int)(sizeof kernel_names / sizeof kernel_names[0]); k++)
        if (!strcmp(name, kernel_names[k])) {
            if (!phev_kernel_available((phev_kernel_kind)k))
                return phev_fail(err, field, "the %s path is not supported by this processor",
                                 name);
            *out = (phev_kernel_kind)k;
            return 0;
        }
    return phev_fail(err, field, "unknown kernel '%s' (auto, scalar, avx2, avx512)", name);
}
