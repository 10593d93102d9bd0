#include "handlers_runs.h"

#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "buffer.h"
#include "csv.h"
#include "day_json.h"
#include "days_stream.h"
#include "ids.h"
#include "job_control.h"
#include "json_read.h"
#include "listing.h"
#include "queue.h"
#include "resolve.h"
#include "run_request.h"
#include "run_state.h"
#include "store.h"
#include "strategy.h"

/* ------------------------------------------------------------------------------------------ */
/* The run object                                                                             */

static void add_progress(json_t *o, const store_run_row *r, int stalled) {
    double db = r->carry ? r->carry[1] : 0.0, dfc = r->carry ? r->carry[2] : 0.0;
    double p =
        r->status == PHEV_STATUS_DONE ? 1.0 : phev_run_progress(r->days_done, r->max_days, db, dfc);
    double eta = !stalled && phev_status_active(r->status) ? phev_run_eta_s(p, r->compute_s) : -1.0;
    json_object_set_new(o, "progress", json_real(p));
    json_object_set_new(o, "eta_s", eta >= 0.0 ? json_real(eta) : json_null());
}

/* The run as a viewer sees it; a running run whose worker cannot write is `stalled`, with the
 * store's message as its error, until a write succeeds. */
static json_t *run_json(const store_run_row *r, int64_t viewer, phev_queue *q) {
    char stall[512];
    int stalled = r->status == PHEV_STATUS_RUNNING &&
                  phev_queue_stalled(q, PHEV_JOB_RUN, r->id, stall, sizeof stall);
    json_t *o = json_object();
    json_object_set_new(o, "id", json_string(r->public_id));
    json_object_set_new(o, "name", json_string(r->name));
    json_object_set_new(o, "team", json_string(r->team_public_id));
    json_object_set_new(o, "team_name", json_string(r->team_name));
    json_object_set_new(o, "mine", json_boolean(r->team_id == viewer));
    json_object_set_new(o, "shared", json_boolean(r->shared));
    json_object_set_new(o, "share_snapshot", json_boolean(r->share_snapshot));
    json_object_set_new(o, "tags", phev_json_parsed(r->tags));
    json_object_set_new(o, "status",
                        json_string(stalled ? "stalled" : phev_status_name(r->status)));
    json_object_set_new(o, "cancel_requested", json_boolean(r->cancel_requested));
    json_object_set_new(o, "strategy", json_string(r->strategy));
    json_object_set_new(o, "inputs", phev_json_parsed(r->inputs));
    json_object_set_new(o, "max_days", json_integer(r->max_days));
    json_object_set_new(o, "days_done", json_integer(r->days_done));
    add_progress(o, r, stalled);
    json_object_set_new(o, "eol_reason", phev_json_string_or_null(r->eol_reason));
    json_object_set_new(o, "summary", phev_json_parsed(r->summary));
    json_object_set_new(o, "error", phev_json_string_or_null(stalled ? stall : r->error));
    json_object_set_new(o, "compute_s", json_real(r->compute_s));
    json_object_set_new(o, "created_at", phev_json_string_or_null(r->created_at));
    json_object_set_new(o, "started_at", phev_json_string_or_null(r->started_at));
    json_object_set_new(o, "finished_at", phev_json_string_or_null(r->finished_at));
    if (r->snapshot) json_object_set_new(o, "snapshot", phev_json_parsed(r->snapshot));
    return o;
}

typedef struct {
    int64_t viewer;
    phev_queue *q;
    json_t *out;
    int forbidden; /* the snapshot of another team's run that does not share it */
    char id[PHEV_ID_MAX];
} view_ctx;

static void on_run(void *ctx, const store_run_row *r) {
    view_ctx *v = ctx;
    snprintf(v->id, sizeof v->id, "%s", r->public_id);
    if (r->snapshot && r->team_id != v->viewer && !r->share_snapshot) {
        v->forbidden = 1;
        return;
    }
    v->out = run_json(r, v->viewer, v->q);
}

/* The row of the run id in the path text: 0, or -1 after a 404 (or 503). */
static int parse_run_id(phev_response *rs, const char *text, int64_t *id) {
    int rc = phev_resolve_id(phev_store_thread(), PHEV_ID_RUN, text, id);
    if (rc == STORE_OK) return 0;
    if (rc == STORE_NOT_FOUND)
        phev_reply_problem(rs, 404, NULL, "no run '%s'", text);
    else
        phev_reply_store_error(rs);
    return -1;
}

/* Replies with the run as the caller sees it. */
static void reply_run(phev_request *rq, phev_response *rs, int64_t id, int status,
                      int with_snapshot) {
    view_ctx v = {rq->team_id, rq->srv->queue, NULL, 0, ""};
    phev_store *s = phev_store_thread();
    int rc = s ? store_run_get(s, rq->team_id, id, with_snapshot, on_run, &v) : STORE_ERROR;
    if (rc == STORE_NOT_FOUND) return phev_reply_problem(rs, 404, NULL, "no such run");
    if (v.forbidden)
        return phev_reply_problem(rs, 403, NULL,
                                  "run '%s' is shared without its inputs: only its owner may "
                                  "read its snapshot (\"share_snapshot\": true shares it)",
                                  v.id);
    if (rc != STORE_OK || !v.out) return phev_reply_store_error(rs);
    phev_reply_json(rs, status, v.out);
    if (status == 201 || status == 202) {
        char loc[96];
        snprintf(loc, sizeof loc, "/api/v1/runs/%s", v.id);
        phev_add_header(rs, "Location", loc);
    }
}

/* 0 when the caller owns the visible run `id`; else replies 404 (not visible) or 403. */
static int require_owner(phev_request *rq, phev_response *rs, int64_t id) {
    phev_store *s = phev_store_thread();
    int64_t owner = 0;
    int rc = s ? store_run_owner(s, rq->team_id, id, &owner) : STORE_ERROR;
    if (rc == STORE_NOT_FOUND)
        return phev_reply_problem(rs, 404, NULL, "no run '%s'", rq->params[0]), -1;
    if (rc != STORE_OK) return phev_reply_store_error(rs), -1;
    if (owner != rq->team_id)
        return phev_reply_problem(rs, 403, NULL,
                                  "run '%s' is shared by another team: it can be read, but only "
                                  "its owner may change it",
                                  rq->params[0]),
               -1;
    return 0;
}

/* ------------------------------------------------------------------------------------------ */
/* Create, list, read, change                                                                 */

void phev_h_run_create(phev_request *rq, phev_response *rs) {
    json_t *body = phev_body_json(rq, rs);
    if (!body) return;
    phev_store *s = phev_store_thread();
    if (!s) return json_decref(body), phev_reply_store_error(rs);
    phev_run_request r;
    phev_problem pb = PHEV_PROBLEM_INIT;
    int rc = phev_run_request_build(s, rq->srv, rq->team_id, body, &r, &pb);
    json_decref(body);
    if (rc) return phev_reply_problem_of(rs, &pb);
    int64_t id = 0;
    char public_id[PHEV_ID_MAX];
    rc = store_run_create(s, &r.row, &id, public_id);
    phev_run_request_free(&r);
    if (rc == STORE_LIMIT) {
        return phev_reply_queue_full(rq, rs, "runs");
    }
    if (rc != STORE_OK) return phev_reply_store_error(rs);
    phev_queue_notify(rq->srv->queue);
    reply_run(rq, rs, id, 202, 0);
}

static int read_filter(phev_request *rq, phev_response *rs, store_run_filter *f) {
    const char *status = phev_query(rq, "status");
    phev_job_status st;
    f->status = -1;
    f->strategy = phev_query(rq, "strategy");
    f->tag = phev_query(rq, "tag");
    f->shared = -1;
    f->mine = -1;
    phev_strategy_kind k;
    phev_error err;
    if (status && phev_status_parse(status, &st))
        return phev_reply_bad_param(rs, "status", "'status' must be %s", phev_status_names()), -1;
    if (status) f->status = (int)st;
    if (f->strategy && phev_strategy_parse(f->strategy, &k, &err))
        return phev_reply_bad_param(rs, "strategy", "%s", err.message), -1;
    return phev_query_bool(rq, rs, "shared", &f->shared) ||
                   phev_query_bool(rq, rs, "mine", &f->mine)
               ? -1
               : 0;
}

typedef struct {
    phev_page *page;
    int64_t viewer;
    phev_queue *q;
} list_ctx;

static void on_list(void *ctx, const store_run_row *r) {
    list_ctx *l = ctx;
    phev_page_add(l->page, r->public_id, run_json(r, l->viewer, l->q));
}

void phev_h_run_list(phev_request *rq, phev_response *rs) {
    store_run_filter f;
    phev_page p;
    if (read_filter(rq, rs, &f) || phev_page_begin(rq, rs, PHEV_ID_RUN, &p)) return;
    list_ctx l = {&p, rq->team_id, rq->srv->queue};
    phev_store *s = phev_store_thread();
    if (!s ||
        store_run_list(s, rq->team_id, &f, p.before, phev_page_fetch_limit(&p), on_list, &l)) {
        json_decref(phev_page_end(&p));
        return phev_reply_store_error(rs);
    }
    phev_reply_json(rs, 200, phev_page_end(&p));
}

void phev_h_run_get(phev_request *rq, phev_response *rs) {
    int64_t id;
    int snapshot = 0;
    if (parse_run_id(rs, rq->params[0], &id) || phev_query_bool(rq, rs, "snapshot", &snapshot))
        return;
    reply_run(rq, rs, id, 200, snapshot);
}

static const char *const update_keys[] = {"name", "shared", "share_snapshot", "tags", NULL};

void phev_h_run_update(phev_request *rq, phev_response *rs) {
    int64_t id;
    if (parse_run_id(rs, rq->params[0], &id) || require_owner(rq, rs, id)) return;
    json_t *body = phev_body_json(rq, rs);
    if (!body) return;
    phev_error err = {{0}, {0}};
    char name[PHEV_RUN_NAME_MAX + 1], *tags_json = NULL, *tags[PHEV_RUN_MAX_TAGS];
    int shared = -1, share_snapshot = -1, n_tags = 0;
    const json_t *jn = json_object_get(body, "name"), *js = json_object_get(body, "shared"),
                 *jt = json_object_get(body, "tags"), *jp = json_object_get(body, "share_snapshot");
    int bad = phev_jread_object(body, "", &err) ||
              phev_jread_known_keys(body, "", update_keys, &err) ||
              (jn && phev_jread_string(jn, "/name", 1, PHEV_RUN_NAME_MAX, name, &err)) ||
              (js && phev_jread_bool(js, "/shared", &shared, &err)) ||
              (jp && phev_jread_bool(jp, "/share_snapshot", &share_snapshot, &err)) ||
              (jt && phev_run_tags_read(jt, tags, &n_tags, &tags_json, &err));
    json_decref(body);
    if (bad) return phev_reply_invalid(rs, &err);
    phev_store *s = phev_store_thread();
    int rc = s ? store_run_update(s, rq->team_id, id, jn ? name : NULL, shared, share_snapshot,
                                  tags_json, (const char *const *)tags, n_tags)
               : STORE_ERROR;
    free(tags_json);
    phev_run_tags_free(tags, n_tags);
    if (rc == STORE_NOT_FOUND)
        return phev_reply_problem(rs, 404, NULL, "no run '%s'", rq->params[0]);
    if (rc != STORE_OK) return phev_reply_store_error(rs);
    reply_run(rq, rs, id, 200, 0);
}

/* ------------------------------------------------------------------------------------------ */
/* Cancel and delete                                                                          */

void phev_h_run_cancel(phev_request *rq, phev_response *rs) {
    int64_t id;
    if (parse_run_id(rs, rq->params[0], &id) || require_owner(rq, rs, id)) return;
    int released;
    if (phev_job_cancel(rq, rs, PHEV_JOB_RUN, id, "run", &released)) return;
    /* 202 only if the worker is still finishing its day (a long optimiser day) */
    reply_run(rq, rs, id, released ? 200 : 202, 0);
}

void phev_h_run_delete(phev_request *rq, phev_response *rs) {
    int64_t id;
    if (parse_run_id(rs, rq->params[0], &id) || require_owner(rq, rs, id)) return;
    phev_job_status was;
    int released;
    if (phev_job_stop(rq, rs, PHEV_JOB_RUN, id, "run", &was, &released)) return;
    /* even if the worker has not let go yet, its next commit finds the run gone and drops it */
    int rc = store_run_delete(phev_store_thread(), rq->team_id, id);
    if (rc == STORE_NOT_FOUND)
        return phev_reply_problem(rs, 404, NULL, "no run '%s'", rq->params[0]);
    if (rc != STORE_OK) return phev_reply_store_error(rs);
    phev_reply_empty(rs, 204);
}

/* ------------------------------------------------------------------------------------------ */
/* Days                                                                                       */

static void puts_(phev_buffer *b, const char *s) {
    phev_buffer_put(b, s, strlen(s));
}

/* The field names of a day object, as phev_day_to_json writes them. */
static json_t *g_day_keys;
static pthread_once_t g_keys_once = PTHREAD_ONCE_INIT;

static void make_day_keys(void) {
    phev_day_result d;
    memset(&d, 0, sizeof d);
    g_day_keys = phev_day_to_json(&d, NULL);
}

typedef struct {
    int64_t viewer;
    int found, days_done;
    char status[16];
} run_info;

static void on_info(void *ctx, const store_run_row *r) {
    run_info *i = ctx;
    i->found = 1;
    i->days_done = r->days_done;
    snprintf(i->status, sizeof i->status, "%s", phev_status_name(r->status));
}

/* The visible run of the path: 0, or -1 after replying. */
static int visible_run(phev_request *rq, phev_response *rs, int64_t *id, run_info *info) {
    if (parse_run_id(rs, rq->params[0], id)) return -1;
    memset(info, 0, sizeof *info);
    phev_store *s = phev_store_thread();
    int rc = s ? store_run_get(s, rq->team_id, *id, 0, on_info, info) : STORE_ERROR;
    if (rc == STORE_NOT_FOUND)
        return phev_reply_problem(rs, 404, NULL, "no run '%s'", rq->params[0]), -1;
    if (rc != STORE_OK) return phev_reply_store_error(rs), -1;
    return 0;
}

#define MAX_FIELDS 64

/* The day fields ?fields= asks for (pointers into the caller's copy of the parameter). */
typedef struct {
    const char *fields[MAX_FIELDS];
    int n_fields;
} days_ctx;

/* ?fields=a,b,c against the day's field names; -1 after a 400. */
static int read_fields(phev_request *rq, phev_response *rs, char *buf, size_t n, days_ctx *c) {
    const char *f = phev_query(rq, "fields");
    if (!f || !*f) return 0;
    if (strlen(f) >= n) return phev_reply_bad_param(rs, "fields", "'fields' is too long"), -1;
    strcpy(buf, f);
    pthread_once(&g_keys_once, make_day_keys);
    for (char *save = NULL, *tok = strtok_r(buf, ",", &save); tok;
         tok = strtok_r(NULL, ",", &save)) {
        if (!json_object_get(g_day_keys, tok))
            return phev_reply_bad_param(rs, "fields", "unknown day field '%s'", tok), -1;
        if (c->n_fields == MAX_FIELDS)
            return phev_reply_bad_param(rs, "fields", "at most %d fields", MAX_FIELDS), -1;
        if (strcmp(tok, "day")) c->fields[c->n_fields++] = tok;
    }
    return 0;
}

/* The days as CSV: "day" and the fields asked (once each), or every day field. */
static void reply_days_csv(phev_request *rq, phev_response *rs, int64_t id, long from, long to,
                           const days_ctx *c) {
    const char *cols[MAX_FIELDS + 1] = {"day"};
    int n = 1;
    if (!c->n_fields) {
        pthread_once(&g_keys_once, make_day_keys);
        n = 0;
        for (void *it = json_object_iter(g_day_keys); it && n < MAX_FIELDS + 1;
             it = json_object_iter_next(g_day_keys, it))
            cols[n++] = json_object_iter_key(it);
    }
    for (int i = 0; i < c->n_fields; i++) {
        int seen = 0;
        for (int j = 0; j < n; j++) seen |= !strcmp(cols[j], c->fields[i]);
        if (!seen) cols[n++] = c->fields[i];
    }
    char name[128];
    if (phev_query(rq, "from") || phev_query(rq, "to"))
        snprintf(name, sizeof name, "run-%s-days-%ld-%ld.csv", rq->params[0], from, to);
    else
        snprintf(name, sizeof name, "run-%s-days.csv", rq->params[0]);
    phev_reply_days_csv(rs, id, (int)from, (int)to, cols, n, name);
}

void phev_h_run_days(phev_request *rq, phev_response *rs) {
    int64_t id;
    run_info info;
    int csv;
    if (phev_csv_wanted(rq, rs, &csv) || visible_run(rq, rs, &id, &info)) return;
    long from = 1, to = -1; /* no 'to': up to the last committed day */
    if (phev_query_int(rq, rs, "from", 1, PHEV_MAX_DAYS, &from) ||
        phev_query_int(rq, rs, "to", 1, PHEV_MAX_DAYS, &to))
        return;
    if (to != -1 && to < from)
        return phev_reply_bad_param(rs, "to", "'to' must not be below 'from'");
    if (to == -1 || to > info.days_done) to = info.days_done; /* polling past the end: no days */
    days_ctx c;
    memset(&c, 0, sizeof c);
    char fields[2048];
    if (read_fields(rq, rs, fields, sizeof fields, &c)) return;
    if (csv) return reply_days_csv(rq, rs, id, from, to, &c);
    char head[256];
    snprintf(head, sizeof head,
             "{\"run\":\"%s\",\"status\":\"%s\",\"days_done\":%d,\"from\":%ld,\"to\":%ld,"
             "\"days\":[",
             rq->params[0], info.status, info.days_done, from, to);
    phev_reply_days_json(rs, id, (int)from, (int)to, head, c.fields, c.n_fields);
}

typedef struct {
    phev_buffer out; /* the day's JSON, its profile member last */
    int found;
} day_ctx;

/* The day as `phevlife run --profile` prints it: the profile member last. */
static void on_one_day(void *ctx, int day, const char *body, size_t len, const char *profile) {
    (void)day;
    day_ctx *c = ctx;
    c->found = 1;
    if (!profile || len < 2) {
        phev_buffer_put(&c->out, body, len);
        return;
    }
    phev_buffer_put(&c->out, body, len - 1);
    puts_(&c->out, ",\"profile\":");
    puts_(&c->out, profile);
    phev_buffer_put(&c->out, "}", 1);
}

/* The day's profile as CSV: one row per decision interval. */
static void reply_profile_csv(phev_request *rq, phev_response *rs, day_ctx *c, long long d) {
    json_t *day = json_loadb(c->out.data, c->out.len, 0, NULL);
    phev_buffer_free(&c->out);
    const json_t *profile = json_object_get(day, "profile");
    char name[128];
    snprintf(name, sizeof name, "run-%s-day-%lld-profile.csv", rq->params[0], d);
    if (profile)
        phev_reply_csv_arrays(rs, profile, name);
    else
        phev_reply_problem(rs, 404, NULL,
                           "day %lld of run '%s' has no profile (kept for the first day, every "
                           "100th, the last and the run's profile_days)",
                           d, rq->params[0]);
    json_decref(day);
}

void phev_h_run_day(phev_request *rq, phev_response *rs) {
    int64_t id;
    run_info info;
    int csv;
    if (phev_csv_wanted(rq, rs, &csv) || visible_run(rq, rs, &id, &info)) return;
    long long d = 0;
    if (phev_parse_digits(rq->params[1], PHEV_MAX_DAYS, &d) || d < 1 || d > info.days_done)
        return phev_reply_problem(rs, 404, NULL, "run '%s' has days 1 to %d", rq->params[0],
                                  info.days_done);
    day_ctx c;
    memset(&c, 0, sizeof c);
    int rc = store_days(phev_store_thread(), id, (int)d, (int)d, 1, on_one_day, &c);
    if (rc != STORE_OK || c.out.failed) {
        phev_buffer_free(&c.out);
        return phev_reply_store_error(rs);
    }
    if (!c.found) return phev_reply_problem(rs, 404, NULL, "day %lld is not stored", d);
    if (csv) return reply_profile_csv(rq, rs, &c, d);
    phev_reply_raw(rs, 200, "application/json", c.out.data, c.out.len);
}

/* ------------------------------------------------------------------------------------------ */
/* Compare (thesis tables 6 and 7, as `phevlife compare --json`)                              */

typedef struct {
    int64_t viewer;
    json_t *run;
    int done;
} compare_row;

static void on_compare_run(void *ctx, const store_run_row *r) {
    compare_row *c = ctx;
    c->run = run_json(r, c->viewer, NULL);
    c->done = r->status == PHEV_STATUS_DONE;
}

/* The baseline's cumulative costs after each stored day, summed in day order as the CLI does. */
typedef struct {
    phev_cost_history h;
    int failed;
} history;

static void on_history_day(void *ctx, int day, const char *body, size_t len, const char *p) {
    (void)day, (void)p;
    history *h = ctx;
    json_t *j = json_loadb(body, len, 0, NULL);
    phev_day_result d;
    phev_day_from_json(j, &d);
    json_decref(j);
    double money[PHEV_COMPARE_COSTS];
    phev_compare_costs_of_day(&d, money);
    if (phev_cost_history_add(&h->h, money)) h->failed = 1;
}

/* ids in ?runs=, at most PHEV_COMPARE_MAX_RUNS; -1 after a 400. */
static int read_run_ids(phev_request *rq, phev_response *rs, int64_t *ids,
                        char names[][PHEV_ID_MAX], int *n, int *baseline) {
    const char *list = phev_query(rq, "runs"), *base = phev_query(rq, "baseline");
    char buf[PHEV_COMPARE_MAX_RUNS * PHEV_ID_MAX];
    if (!list || !*list || strlen(list) >= sizeof buf)
        return phev_reply_bad_param(rs, "runs", "'runs' must list 1 to %d run ids, comma-separated",
                                    PHEV_COMPARE_MAX_RUNS),
               -1;
    strcpy(buf, list);
    *n = 0;
    for (char *save = NULL, *tok = strtok_r(buf, ",", &save); tok;
         tok = strtok_r(NULL, ",", &save)) {
        if (*n == PHEV_COMPARE_MAX_RUNS)
            return phev_reply_bad_param(rs, "runs", "at most %d runs", PHEV_COMPARE_MAX_RUNS), -1;
        if (!phev_id_valid(tok, PHEV_ID_RUN))
            return phev_reply_bad_param(rs, "runs", "'%s' is not a run id", tok), -1;
        ids[*n] = 0;
        snprintf(names[*n], PHEV_ID_MAX, "%s", tok);
        (*n)++;
    }
    *baseline = 0;
    if (base) {
        *baseline = -1;
        for (int i = 0; i < *n; i++)
            if (!strcmp(names[i], base)) *baseline = i;
        if (*baseline < 0)
            return phev_reply_bad_param(rs, "baseline", "'baseline' must be one of 'runs'"), -1;
    }
    return 0;
}

/* The runs of the comparison, all finished; 0, or -1 after replying (404, 409, 503). */
static int load_rows(phev_request *rq, phev_response *rs, phev_store *s, int64_t *ids,
                     char names[][PHEV_ID_MAX], int n, compare_row *rows, int *max_days) {
    *max_days = 0;
    for (int i = 0; i < n; i++) {
        rows[i].viewer = rq->team_id;
        int rc = store_id_lookup(s, PHEV_ID_RUN, names[i], &ids[i]);
        if (rc == STORE_OK) rc = store_run_get(s, rq->team_id, ids[i], 0, on_compare_run, &rows[i]);
        if (rc == STORE_NOT_FOUND)
            return phev_reply_problem(rs, 404, NULL, "no run '%s'", names[i]), -1;
        if (rc != STORE_OK) return phev_reply_store_error(rs), -1;
        if (!rows[i].done)
            return phev_reply_problem(rs, 409, NULL, "run '%s' is %s; compare needs finished runs",
                                      names[i],
                                      json_string_value(json_object_get(rows[i].run, "status"))),
                   -1;
        int d = (int)json_integer_value(json_object_get(rows[i].run, "days_done"));
        if (d > *max_days) *max_days = d;
    }
    return 0;
}

/* Table 6 and table 7 (core/compare.h) from the stored summaries and the baseline's days. */
static json_t *compare_json(compare_row *rows, int n, int b, const history *h, const char *base) {
    phev_summary sum;
    double t0[PHEV_COMPARE_COSTS];
    phev_summary_from_json(json_object_get(rows[b].run, "summary"), &sum);
    phev_compare_costs_of_summary(&sum, t0);
    json_t *arr = json_array();
    for (int k = 0; k < n; k++) {
        json_t *o = rows[k].run;
        phev_compare_row row;
        phev_summary_from_json(json_object_get(o, "summary"), &sum);
        phev_compare_row_build(&sum, t0, &h->h, &row);
        json_object_set_new(o, "relative_total", phev_compare_ratios_to_json(row.relative_total));
        json_object_set_new(o, "relative_same_day",
                            row.has_same_day ? phev_compare_ratios_to_json(row.relative_same_day)
                                             : json_null());
        json_array_append(arr, o);
    }
    json_t *out = json_object();
    json_object_set_new(out, "baseline", json_string(base));
    json_object_set_new(out, "runs", arr);
    return out;
}

/* The comparison as CSV: one row per run, the baseline's id in each. */
static void reply_compare_csv(phev_response *rs, json_t *cmp, char names[][PHEV_ID_MAX], int n) {
    json_t *runs = json_object_get(cmp, "runs"), *base = json_object_get(cmp, "baseline"), *run;
    json_t *first = json_pack("{sO}", "baseline", base);
    size_t i;
    json_array_foreach(runs, i, run) json_object_set(run, "baseline", base);
    /* the runs' ids while the name stays short enough for any file system */
    char name[256] = "compare";
    size_t len = strlen(name);
    for (int k = 0; k < n; k++) len += 1 + strlen(names[k]);
    for (int k = 0; k < n && len < 200; k++) strcat(strcat(name, "-"), names[k]);
    if (len >= 200)
        snprintf(name + strlen(name), sizeof name - strlen(name), "-%d-runs-%s", n,
                 json_string_value(base));
    strcat(name, ".csv");
    phev_reply_csv_rows(rs, first, runs, name);
    json_decref(first);
    json_decref(cmp);
}

void phev_h_compare(phev_request *rq, phev_response *rs) {
    int64_t ids[PHEV_COMPARE_MAX_RUNS];
    char names[PHEV_COMPARE_MAX_RUNS][PHEV_ID_MAX];
    int n, b, max_days, csv;
    if (phev_csv_wanted(rq, rs, &csv) || read_run_ids(rq, rs, ids, names, &n, &b)) return;
    phev_store *s = phev_store_thread();
    if (!s) return phev_reply_store_error(rs);
    compare_row rows[PHEV_COMPARE_MAX_RUNS];
    memset(rows, 0, sizeof rows);
    history h = {{0, 0, NULL, {0}}, 0};
    if (!load_rows(rq, rs, s, ids, names, n, rows, &max_days)) {
        if (store_days(s, ids[b], 1, max_days, 0, on_history_day, &h) != STORE_OK || h.failed)
            phev_reply_store_error(rs);
        else if (csv)
            reply_compare_csv(rs, compare_json(rows, n, b, &h, names[b]), names, n);
        else
            phev_reply_json(rs, 200, compare_json(rows, n, b, &h, names[b]));
    }
    for (int k = 0; k < n; k++) json_decref(rows[k].run);
    phev_cost_history_free(&h.h);
}
