#include "metrics.h"

#include <pthread.h>
#include <stdio.h>
#include <string.h>

#include "buffer.h"

#define MAX_SERIES 512

static const double buckets[] = {0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05,
                                 0.1,    0.25,  0.5,    1.0,   2.5,  5.0};
#define N_BUCKETS (sizeof buckets / sizeof buckets[0])

typedef struct {
    const char *route, *method; /* static strings (route patterns, method names) */
    int status;
    long count;
} series;

static pthread_mutex_t g_mu = PTHREAD_MUTEX_INITIALIZER;
static series g_series[MAX_SERIES];
static int g_n_series;
static long g_bucket[N_BUCKETS + 1];
static double g_latency_sum;
static long g_latency_count;
static long g_days;
static long g_finished[PHEV_STATUS_N]; /* by final status, since start */

static const char *method_name(const char *m) {
    static const char *const known[] = {"GET", "HEAD", "POST", "PUT", "PATCH", "DELETE", "OPTIONS"};
    for (size_t i = 0; i < sizeof known / sizeof known[0]; i++)
        if (!strcmp(m, known[i])) return known[i];
    return "other";
}

void phev_metrics_request(const char *route, const char *method, int status, double seconds) {
    const char *m = method_name(method);
    pthread_mutex_lock(&g_mu);
    int i = 0;
    while (i < g_n_series &&
           !(g_series[i].route == route && g_series[i].method == m && g_series[i].status == status))
        i++;
    if (i == g_n_series && g_n_series < MAX_SERIES)
        g_series[g_n_series++] = (series){route, m, status, 0};
    if (i < g_n_series) g_series[i].count++;
    size_t b = 0;
    while (b < N_BUCKETS && seconds > buckets[b]) b++;
    g_bucket[b]++;
    g_latency_sum += seconds;
    g_latency_count++;
    pthread_mutex_unlock(&g_mu);
}

void phev_metrics_days(long n) {
    pthread_mutex_lock(&g_mu);
    g_days += n;
    pthread_mutex_unlock(&g_mu);
}

void phev_metrics_runs_finished(phev_job_status status) {
    if (!phev_status_final(status)) return;
    pthread_mutex_lock(&g_mu);
    g_finished[status]++;
    pthread_mutex_unlock(&g_mu);
}

static void render_store(phev_buffer *t, phev_store *s) {
    store_counts c;
    if (!s || store_counts_get(s, &c) != STORE_OK) return;
    phev_buffer_printf(
        t, "# HELP phevlife_runs Runs in the store by status.\n# TYPE phevlife_runs gauge\n");
    for (int i = 0; i < PHEV_STATUS_N; i++)
        phev_buffer_printf(t, "phevlife_runs{status=\"%s\"} %ld\n",
                           phev_status_name((phev_job_status)i), c.runs[i]);
    phev_buffer_printf(t,
                       "# HELP phevlife_queue_length Runs and banks waiting for a worker.\n"
                       "# TYPE phevlife_queue_length gauge\nphevlife_queue_length %ld\n",
                       c.runs[PHEV_STATUS_QUEUED] + c.banks[PHEV_STATUS_QUEUED]);
    phev_buffer_printf(t,
                       "# HELP phevlife_banks_generating Banks being generated.\n"
                       "# TYPE phevlife_banks_generating gauge\nphevlife_banks_generating %ld\n",
                       c.banks[PHEV_STATUS_RUNNING]);
    phev_buffer_printf(t,
                       "# HELP phevlife_stored_days Days stored over all runs.\n"
                       "# TYPE phevlife_stored_days gauge\nphevlife_stored_days %ld\n",
                       c.days);
    phev_buffer_printf(
        t, "# HELP phevlife_teams Teams.\n# TYPE phevlife_teams gauge\nphevlife_teams %ld\n",
        c.teams);
}

static void render_requests(phev_buffer *t) {
    phev_buffer_printf(
        t, "# HELP phevlife_http_requests_total HTTP requests by route, method and status.\n"
           "# TYPE phevlife_http_requests_total counter\n");
    for (int i = 0; i < g_n_series; i++)
        phev_buffer_printf(
            t, "phevlife_http_requests_total{route=\"%s\",method=\"%s\",code=\"%d\"} %ld\n",
            g_series[i].route, g_series[i].method, g_series[i].status, g_series[i].count);
    phev_buffer_printf(
        t, "# HELP phevlife_http_request_duration_seconds Time from request to response.\n"
           "# TYPE phevlife_http_request_duration_seconds histogram\n");
    long cum = 0;
    for (size_t b = 0; b < N_BUCKETS; b++) {
        cum += g_bucket[b];
        phev_buffer_printf(t, "phevlife_http_request_duration_seconds_bucket{le=\"%g\"} %ld\n",
                           buckets[b], cum);
    }
    cum += g_bucket[N_BUCKETS];
    phev_buffer_printf(t, "phevlife_http_request_duration_seconds_bucket{le=\"+Inf\"} %ld\n", cum);
    phev_buffer_printf(t, "phevlife_http_request_duration_seconds_sum %.6f\n", g_latency_sum);
    phev_buffer_printf(t, "phevlife_http_request_duration_seconds_count %ld\n", g_latency_count);
}

char *phev_metrics_render(phev_store *s, int workers, int busy, size_t *len) {
    phev_buffer t = {0};
    render_store(&t, s);
    phev_buffer_printf(&t,
                       "# HELP phevlife_workers Worker threads.\n# TYPE phevlife_workers gauge\n"
                       "phevlife_workers %d\n",
                       workers);
    phev_buffer_printf(&t,
                       "# HELP phevlife_workers_busy Workers computing a run or a bank.\n"
                       "# TYPE phevlife_workers_busy gauge\nphevlife_workers_busy %d\n",
                       busy);
    pthread_mutex_lock(&g_mu);
    phev_buffer_printf(
        &t,
        "# HELP phevlife_days_computed_total Days computed by the workers since start.\n"
        "# TYPE phevlife_days_computed_total counter\nphevlife_days_computed_total %ld\n",
        g_days);
    phev_buffer_printf(
        &t, "# HELP phevlife_runs_finished_total Runs finished since start, by outcome.\n"
            "# TYPE phevlife_runs_finished_total counter\n");
    for (int i = 0; i < PHEV_STATUS_N; i++)
        if (phev_status_final((phev_job_status)i))
            phev_buffer_printf(&t, "phevlife_runs_finished_total{status=\"%s\"} %ld\n",
                               phev_status_name((phev_job_status)i), g_finished[i]);
    render_requests(&t);
    pthread_mutex_unlock(&g_mu);
    if (t.failed) phev_buffer_free(&t); /* a partial page would read as missing series */
    *len = t.len;
    return t.data;
}
