/* The vector paths' body, written once over the operations each path defines (ddp_kernel_avx2.c,
 * ddp_kernel_avx512.c) and included by both: VW lanes of VD doubles, VM lane masks, VI integer
 * row indices. Every lane performs the operations of ddp_kernel.c's dp_second() and battery.h's
 * phev_pack_step_at() in their order; the comments name the scalar line each step mirrors.
 *
 * The states are stepped second-major (every vector through second k, then second k + 1), so
 * the independent chains of a whole grid keep the divider and square-root units busy; a
 * second's power limits are read only when its power is close enough to them to matter. */
#ifndef KERNEL_NAME
#error "define the path's operations before including ddp_kernel_simd.h"
#endif

#include <math.h>

#define MAX_VECTORS (PHEV_KERNEL_MAX_STATES / VW)

/* The row (int)t of t = soc * N held in [0, N - 1e-9]; a path may compute it from the unheld t
 * instead, the same row by a shorter way to the table. */
#ifndef ROW_INDEX
#define ROW_INDEX(unheld, held) V_TRUNC(held)
#endif

KERNEL_ATTR static void run_chunk(const phev_kernel_job *job, int k0, int k1, const double *p_fc,
                                  const double *soc0, int n, double *soc_end, double *wear_out,
                                  double *pen_out) {
    const phev_pack_day *pk = job->pack;
    const phev_kernel_tables *tb = job->tables;
    const int nv = (n + VW - 1) / VW;
    _Alignas(64) double S[PHEV_KERNEL_MAX_STATES], W[PHEV_KERNEL_MAX_STATES];
    _Alignas(64) double PN[PHEV_KERNEL_MAX_STATES], PF[PHEV_KERNEL_MAX_STATES];
    VM BAD[MAX_VECTORS];
    double pf_min = INFINITY, pf_max = -INFINITY;
    for (int q = 0; q < nv * VW; q++) {
        int from = q < n ? q : n - 1; /* padding lanes repeat the last state */
        S[q] = soc0[from];
        PF[q] = p_fc[from];
        W[q] = PN[q] = 0.0;
        pf_min = PF[q] < pf_min ? PF[q] : pf_min; /* fmin and fmax (finite), without calls */
        pf_max = PF[q] > pf_max ? PF[q] : pf_max;
    }
    for (int v = 0; v < nv; v++) BAD[v] = M_NONE;
    const VD zero = V_SET1(0.0), two = V_SET1(2.0), four = V_SET1(4.0);
    const VD n_lut = V_SET1(PHEV_LUT_N), lut_top = V_SET1(PHEV_LUT_N - 1e-9);
    const VD n_rate = V_SET1(PHEV_RATE_LUT_N), rate_top = V_SET1(PHEV_RATE_LUT_N - 1e-9);
    const VD rate_scale = V_SET1(pk->rate_scale), inv_cap = V_SET1(pk->inv_capacity_as);
    const VD inv_kmax = V_SET1(pk->inv_kmax_as);
    const VD hard_min = V_SET1(pk->soc_hard_min), hard_max = V_SET1(pk->soc_hard_max);
    const VD soft_min = V_SET1(job->soc_min), soft_max = V_SET1(job->soc_max);
    const VD weight = V_SET1(job->soft_weight), width = V_SET1(job->soft_width);
    const VD pinf = V_SET1(INFINITY), ninf = V_SET1(-INFINITY);
    const int has_rate = pk->has_rate;
    double *const trace = job->trace;
    /* every state inside the soft window is off the hard limits */
    const int soft_inside_hard = pk->soc_hard_min < job->soc_min && job->soc_max < pk->soc_hard_max;
    const char *rows = (const char *)tb->row, *lims = (const char *)tb->lim;
    const long long charge_rows = (long long)sizeof tb->row[0];
    double all_floor, all_ceil; /* the bounds over every row */
    phev_kernel_limit_bounds(tb, 0, PHEV_LUT_N, &all_floor, &all_ceil);
    _Alignas(64) long long addr[2][VW]; /* row offsets, from the first stage to the second */
    int pause = 0;
    while (pause < job->n_pauses && job->pauses[pause].at < k0) pause++;
    for (int k = k0; k < k1; k++) {
        for (; pause < job->n_pauses && job->pauses[pause].at == k; pause++)
            for (int q = 0; q < nv * VW; q++)
                W[q] += phev_pack_calendar_rate(pk, S[q]) * job->pauses[pause].duration_s;
        const double bus = job->bus_w[k];
        /* every lane's power within the bounds: no interpolated limit can be broken */
        const double p_hi = bus - pf_min, p_lo = bus - pf_max; /* every lane's p in between */
        const int safe = p_hi <= all_floor && p_lo >= all_ceil;
        const VD v_bus = V_SET1(bus), regen = V_SET1(job->regen_w[k]);
        /* Each step is cut in three stages: the first (penalty, limits, the table row's
         * offsets) and the second (the row read, up to the discriminant) mostly load and
         * shuffle, the third (square root, division, charge and wear) mostly waits for the
         * divider. In iteration v the first stage steps vector v, the second vector v - 1 (its
         * offsets through addr[(v - 1) & 1], its state in b_), the third vector v - 3 (handed
         * over in registers: g_ from the second stage one iteration back, h_ two back). No
         * stage waits on the one before it: the processor, which sees only so many instructions
         * ahead, overlaps the chains of several vectors instead of waiting through one. */
        VD b_s = zero, b_p = zero, b_f = zero;
        VM b_dis = M_NONE;
        VD h_s = zero, h_w = zero, h_em = zero, h_disc = zero, h_two_p = zero, h_x = zero;
        VM h_dis = M_NONE;
        VD g_s = zero, g_w = zero, g_em = zero, g_disc = zero, g_two_p = zero, g_x = zero;
        VM g_dis = M_NONE;
        int b_on = 0, h_on = 0, g_on = 0; /* the vector in the stage is stepped */
#pragma GCC unroll 2 /* two vectors per iteration, their independent work interleaved */
        for (int v = 0; v <= nv + 2; v++) {
            VD n_s = zero, n_w = zero, n_em = zero, n_disc = zero, n_two_p = zero, n_x = zero;
            VM n_dis = M_NONE;
            VD a_s = zero, a_p = zero, a_f = zero;
            VM a_dis = M_NONE;
            /* a vector whose every state broke a limit is discarded: not stepped further */
            int a_on = v < nv && !M_ALL(BAD[v]);
            if (a_on) {
                const int o = v * VW;
                long long *off = addr[v & 1];
                VD s = V_LOAD(S + o);
                VD p = V_SUB(v_bus, V_LOAD(PF + o)); /* bus_w[k] - p_fc */
                /* if (soc < soc_min || soc > soc_max) pen += phev_soft_penalty(...) */
                VM below = V_LT(s, soft_min), outside = M_OR(below, V_GT(s, soft_max));
                if (M_ANY(outside)) {
                    VD x = V_BLEND(below, V_SUB(s, soft_max), V_SUB(soft_min, s));
                    x = V_DIV(x, width);
                    VD pen = V_LOAD(PN + o);
                    V_STORE(PN + o, V_MASK_ADD(pen, outside, pen, V_MUL(V_MUL(weight, x), x)));
                }
                /* phev_pack_row: t = soc * N held in [0, N - 1e-9], i = (int)t, f = t - i
                 * (max(t, 0) is the scalar's t <= 0 ? 0 : t for every finite t) */
                const VD unheld = V_MUL(s, n_lut);
                VD t = V_MAX(unheld, zero);
                t = V_BLEND(V_GE(t, n_lut), t, lut_top);
                VI row = ROW_INDEX(unheld, t);
                VD f = V_SUB(t, V_FROM_INT(row));
                /* p_max = soc <= soc_hard_min ? 0 : LERP(p_dis_max); p_min likewise. Far from
                 * every limit (safe) and off the hard SOC limits, nothing below can trigger. */
                VM at_min = M_NONE, at_max = M_NONE;
                if (!soft_inside_hard || M_ANY(outside)) {
                    at_min = V_LE(s, hard_min);
                    at_max = V_GE(s, hard_max);
                }
                /* not safe for every row: perhaps for the rows this vector's states are on */
                int near = 0;
                if (!safe) { /* a state on row i reads rows i and i + 1 */
                    double floor_v, ceil_v;
                    phev_kernel_limit_bounds(tb, ROW_MIN(row), ROW_MAX(row) + 1, &floor_v, &ceil_v);
                    near = !(p_hi <= floor_v && p_lo >= ceil_v);
                }
                if (near || M_ANY(M_OR(at_min, at_max))) {
                    VD p_max, p_min;
                    if (!near) {
                        p_max = V_BLEND(at_min, pinf, zero);
                        p_min = V_BLEND(at_max, ninf, zero);
                    } else {
                        VD dis_max, chg_min;
                        OFFSETS(row, 5, off);
                        LERP_LIMITS(lims, off, f, &dis_max, &chg_min);
                        p_max = V_BLEND(at_min, dis_max, zero);
                        p_min = V_BLEND(at_max, chg_min, zero);
                    }
                    /* if (p < p_min) p += regen < p_min - p ? regen : p_min - p */
                    VM lift = V_LT(p, p_min);
                    if (M_ANY(lift)) p = V_MASK_ADD(p, lift, p, V_MIN(regen, V_SUB(p_min, p)));
                    /* if (p > p_max || p < p_min) { bad = 1; p = 0; } */
                    VM broken = M_OR(V_GT(p, p_max), V_LT(p, p_min));
                    if (M_ANY(broken)) {
                        BAD[v] = M_OR(BAD[v], broken);
                        p = V_BLEND(broken, p, zero);
                    }
                }
                /* phev_pack_step_at: the discharging (p >= 0) or the charging row */
                a_dis = V_GE(p, zero);
                ROW_OFFSETS(row, a_dis, charge_rows, off);
                a_s = s;
                a_p = p;
                a_f = f;
            }
            int n_on = b_on;
            if (b_on) { /* the second stage of vector v - 1 */
                const int o = (v - 1) * VW;
                VD res, cal;
                LERP_ROW(rows, addr[(v - 1) & 1], b_f, &n_em, &res, &n_x, &cal);
                n_s = b_s;
                n_dis = b_dis;
                n_w = V_ADD(V_LOAD(W + o), cal); /* *wear_cal += LERP(cal) */
                /* disc = em * em - res * (4.0 * p_w), held at 0 (a no-op when charging, where
                 * p_w < 0 makes it exceed em * em) */
                n_disc = V_MAX(V_SUB(V_MUL(n_em, n_em), V_MUL(res, V_MUL(four, b_p))), zero);
                n_two_p = V_MUL(two, b_p);
            }
            b_on = a_on;
            b_s = a_s;
            b_p = a_p;
            b_f = a_f;
            b_dis = a_dis;
            if (h_on) { /* the third stage of vector v - 3 */
                const int o = (v - 3) * VW;
                /* i = 2.0 * p_w / (em + sqrt(disc)) */
                VD i = V_DIV(h_two_p, V_ADD(h_em, V_SQRT(h_disc)));
                VD dq_dis = i;
                if (has_rate) { /* dq = i * LERP(inv_rate at t = i * rate_scale) */
                    VD tr = V_BLEND(h_dis, zero, V_MUL(i, rate_scale));
                    tr = V_BLEND(V_GE(tr, n_rate), tr, rate_top);
                    VI k_rate = V_TRUNC(tr);
                    VD g = V_SUB(tr, V_FROM_INT(k_rate)), inv_rate;
                    LERP_RATE(tb, k_rate, g, &inv_rate);
                    dq_dis = V_MUL(i, inv_rate);
                }
                VD dq = V_BLEND(h_dis, V_MUL(h_x, i), dq_dis); /* charging: LERP(eps) * i */
                /* *wear_cyc += i * LERP(phi) * inv_kmax_as, discharging only */
                V_STORE(W + o, V_MASK_ADD(h_w, h_dis, h_w, V_MUL(V_MUL(i, h_x), inv_kmax)));
                const VD next = V_SUB(h_s, V_MUL(dq, inv_cap)); /* soc - dq * inv_cap */
                V_STORE(S + o, next);
                if (trace) V_STORE(trace + (size_t)(k - k0) * (size_t)job->trace_stride + o, next);
            }
            h_on = g_on;
            g_on = n_on;
            h_s = g_s;
            h_w = g_w;
            h_em = g_em;
            h_disc = g_disc;
            h_two_p = g_two_p;
            h_x = g_x;
            h_dis = g_dis;
            g_s = n_s;
            g_w = n_w;
            g_em = n_em;
            g_disc = n_disc;
            g_two_p = n_two_p;
            g_x = n_x;
            g_dis = n_dis;
        }
    }
    const VD nan = V_SET1(NAN);
    for (int v = 0; v < nv; v++) {
        const int o = v * VW;
        VD s = V_LOAD(S + o);
        VM bad = M_OR(BAD[v], M_OR(V_LT(s, hard_min), V_GT(s, hard_max)));
        V_STORE(S + o, V_BLEND(bad, s, nan));
        V_STORE(W + o, V_BLEND(bad, V_LOAD(W + o), nan));
        V_STORE(PN + o, V_BLEND(bad, V_LOAD(PN + o), nan));
    }
    for (int q = 0; q < n; q++) {
        soc_end[q] = S[q];
        wear_out[q] = W[q];
        pen_out[q] = PN[q];
    }
}

KERNEL_ATTR void KERNEL_NAME(const phev_kernel_job *job, int k0, int k1, const double *p_fc,
                             const double *soc0, int n, double *soc_end, double *wear,
                             double *pen) {
    for (int i = 0; i < n; i += PHEV_KERNEL_MAX_STATES) {
        int m = n - i < PHEV_KERNEL_MAX_STATES ? n - i : PHEV_KERNEL_MAX_STATES;
        phev_kernel_job part = *job;
        if (part.trace) part.trace += i;
        run_chunk(&part, k0, k1, p_fc + i, soc0 + i, m, soc_end + i, wear + i, pen + i);
    }
}
