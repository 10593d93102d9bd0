#include "handlers_sweeps.h"

#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "csv.h"
#include "ids.h"
#include "job_control.h"
#include "json_read.h"
#include "json_write.h"
#include "listing.h"
#include "handlers_runs.h"
#include "queue.h"
#include "resolve.h"
#include "run_request.h"
#include "store.h"
#include "strategy.h"
#include "study_exec.h"
#include "sweep_json.h"

typedef struct {
    store_study_kind kind;
    phev_id_kind id_kind;
    phev_job_kind job;
    const char *what, *plural, *path, *items; /* "sweep", "sweeps", "/api/v1/sweeps/", "cells" */
} study_type;

static const study_type sweep_type = {STORE_SWEEP, PHEV_ID_SWEEP,     PHEV_JOB_SWEEP, "sweep",
                                      "sweeps",    "/api/v1/sweeps/", "cells"};
static const study_type replace_type = {
    STORE_REPLACE,   PHEV_ID_REPLACE,       PHEV_JOB_REPLACE,
    "replace study", "replacement studies", "/api/v1/replace-studies/",
    "rows"};

/* ------------------------------------------------------------------------------------------ */
/* The objects                                                                                */

/* The study; a running one some of whose workers cannot write is `stalled`, with the store's
 * message as its error. */
static json_t *study_json(const study_type *t, const store_study_row *r, phev_queue *q) {
    char stall[512];
    int stalled = r->status == PHEV_STATUS_RUNNING &&
                  phev_queue_stalled(q, t->job, r->id, stall, sizeof stall);
    json_t *spec = r->spec ? json_loads(r->spec, 0, NULL) : NULL;
    if (!spec) spec = json_object();
    json_t *o = json_object();
    json_object_set_new(o, "id", json_string(r->public_id));
    json_object_set_new(o, "name", phev_json_string_or_null(r->name));
    json_object_set_new(o, "base", phev_json_parsed(r->base));
    json_object_set_new(o, "status",
                        json_string(stalled ? "stalled" : phev_status_name(r->status)));
    json_object_set_new(o, "cancel_requested", json_boolean(r->cancel_requested));
    char done[32], total[32];
    snprintf(done, sizeof done, "%s_done", t->items);
    snprintf(total, sizeof total, "%s_total", t->items);
    json_object_set_new(o, done, json_integer(r->items_done));
    json_object_set_new(o, total, json_integer(r->items_total));
    double p = r->status == PHEV_STATUS_DONE ? 1.0
               : r->items_total > 0          ? (double)r->items_done / r->items_total
                                             : 0.0;
    json_object_set_new(o, "progress", json_real(p));
    json_object_set_new(o, "workers", json_integer(phev_study_workers(t->kind, r->id)));
    json_object_set_new(o, "executor", json_string(phev_executor_name(r->executor)));
    json_object_set_new(
        o, "slurm", r->executor == PHEV_EXECUTOR_SLURM ? phev_json_parsed(r->slurm) : json_null());
    if (t->kind == STORE_SWEEP) {
        phev_sweep_params sp;
        phev_error err;
        if (!phev_sweep_params_from_json(spec, &sp, &err)) {
            json_object_set_new(o, "horizon", json_string(phev_horizon_name(sp.horizon)));
            json_object_set_new(o, "strategies", phev_sweep_strategies_to_json(&sp));
            json_object_set_new(o, "axes", phev_sweep_axes_to_json(&sp));
            json_object_set_new(o, "bounds_requested", json_boolean(sp.bounds));
            if (sp.bounds) {
                json_t *b = json_object();
                json_object_set_new(b, "ratio_lo", json_real(sp.ratio_lo));
                json_object_set_new(b, "ratio_hi", json_real(sp.ratio_hi));
                json_object_set_new(o, "bounds_range", b);
            }
        }
        phev_sweep_params_free(&sp);
        json_object_set_new(o, "bounds_ready", json_boolean(r->bounds != NULL));
    } else {
        json_object_set_new(o, "thresholds", json_incref(json_object_get(spec, "thresholds")));
        json_object_set_new(o, "horizon_days", json_incref(json_object_get(spec, "horizon_days")));
    }
    json_object_set_new(o, "error", phev_json_string_or_null(stalled ? stall : r->error));
    json_object_set_new(o, "compute_s", json_real(r->compute_s));
    json_object_set_new(o, "created_at", phev_json_string_or_null(r->created_at));
    json_object_set_new(o, "started_at", phev_json_string_or_null(r->started_at));
    json_object_set_new(o, "finished_at", phev_json_string_or_null(r->finished_at));
    json_decref(spec);
    return o;
}

typedef struct {
    const study_type *t;
    phev_queue *q;
    json_t *out;
    char *bounds, *snapshot, *spec; /* snapshot and spec: only when loaded with the snapshot */
    char id[PHEV_ID_MAX];
} view_ctx;

static char *dup_or_null(const char *s) {
    return s ? strdup(s) : NULL;
}

static void on_study(void *ctx, const store_study_row *r) {
    view_ctx *v = ctx;
    v->out = study_json(v->t, r, v->q);
    snprintf(v->id, sizeof v->id, "%s", r->public_id);
    v->bounds = dup_or_null(r->bounds);
    v->snapshot = dup_or_null(r->snapshot);
    v->spec = r->snapshot ? dup_or_null(r->spec) : NULL;
}

static void view_free(view_ctx *v) {
    json_decref(v->out);
    free(v->bounds);
    free(v->snapshot);
    free(v->spec);
    memset(v, 0, sizeof *v);
}

static int parse_id(const study_type *t, phev_response *rs, const char *text, int64_t *id) {
    int rc = phev_resolve_id(phev_store_thread(), t->id_kind, text, id);
    if (rc == STORE_OK) return 0;
    if (rc == STORE_NOT_FOUND)
        phev_reply_problem(rs, 404, NULL, "no %s '%s'", t->what, text);
    else
        phev_reply_store_error(rs);
    return -1;
}

/* The study of row id as a JSON object (v->out), or a reply (404, 503) and -1. */
static int load_row(const study_type *t, phev_request *rq, phev_response *rs, int with_snapshot,
                    int64_t id, view_ctx *v) {
    memset(v, 0, sizeof *v);
    v->t = t;
    v->q = rq->srv->queue;
    phev_store *s = phev_store_thread();
    int rc =
        s ? store_study_get(s, t->kind, rq->team_id, id, with_snapshot, on_study, v) : STORE_ERROR;
    if (rc == STORE_NOT_FOUND) return phev_reply_problem(rs, 404, NULL, "no such %s", t->what), -1;
    if (rc != STORE_OK || !v->out || (with_snapshot && !v->snapshot)) {
        view_free(v);
        return phev_reply_store_error(rs), -1;
    }
    return 0;
}

static void on_item(void *ctx, int idx, const char *body, size_t len) {
    (void)idx;
    json_t *j = json_loadb(body, len, 0, NULL);
    json_array_append_new(ctx, j ? j : json_null());
}

static json_t *items_of(int64_t id, int *rc) {
    json_t *a = json_array();
    phev_store *s = phev_store_thread();
    *rc = s ? store_study_items(s, id, on_item, a) : STORE_ERROR;
    return a;
}

/* The study of the path: its row and object, or a reply and -1. */
static int load(const study_type *t, phev_request *rq, phev_response *rs, int with_snapshot,
                int64_t *id, view_ctx *v) {
    memset(v, 0, sizeof *v);
    if (parse_id(t, rs, rq->params[0], id)) return -1;
    return load_row(t, rq, rs, with_snapshot, *id, v);
}

/* A cell of the sweep object's axes with every member zero: the columns of its cells. */
static json_t *cell_columns(const json_t *sweep) {
    phev_sweep_spec *s = calloc(1, sizeof *s);
    phev_sweep_cell zero;
    memset(&zero, 0, sizeof zero);
    const json_t *axes = json_object_get(sweep, "axes"), *a;
    size_t i;
    phev_error err;
    int ok = s != NULL;
    json_array_foreach(axes, i, a) {
        const char *name = json_string_value(json_object_get(a, "name"));
        ok = ok && s->n_axes < PHEV_SWEEP_MAX_AXES && name &&
             !phev_axis_parse(name, &s->axes[s->n_axes++].kind, &err);
    }
    json_t *o = ok ? (s->n_strategies = 1, phev_sweep_cell_to_json(s, &zero)) : NULL;
    free(s);
    return o;
}

/* The study's items as CSV (sweep-ID-cells.csv, replace-study-ID-rows.csv); a study without
 * items yet still has the header of its items. */
static void reply_items_csv(const study_type *t, phev_response *rs, view_ctx *v, json_t *items) {
    phev_replace_row zero;
    memset(&zero, 0, sizeof zero);
    json_t *first =
        t->kind == STORE_REPLACE ? phev_replace_row_to_json(&zero) : cell_columns(v->out);
    char name[128];
    snprintf(name, sizeof name, "%s-%s-%s.csv", t->kind == STORE_SWEEP ? "sweep" : "replace-study",
             v->id, t->items);
    phev_reply_csv_rows(rs, first, items, name);
    json_decref(first);
    json_decref(items);
    json_decref(v->out);
}

static void reply_study(const study_type *t, phev_request *rq, phev_response *rs, int64_t id,
                        int status, int with_items) {
    view_ctx v;
    int csv = 0;
    if ((with_items && phev_csv_wanted(rq, rs, &csv)) || load_row(t, rq, rs, 0, id, &v)) return;
    free(v.bounds);
    if (with_items && csv) {
        int rc;
        json_t *items = items_of(id, &rc);
        if (rc != STORE_OK)
            return json_decref(items), json_decref(v.out), phev_reply_store_error(rs);
        return reply_items_csv(t, rs, &v, items);
    }
    if (with_items) {
        int rc;
        json_object_set_new(v.out, t->items, items_of(id, &rc));
        if (rc != STORE_OK) return json_decref(v.out), phev_reply_store_error(rs);
    }
    phev_reply_json(rs, status, v.out);
    if (status == 202 && strstr(rq->route, "{id}") == NULL) {
        char loc[96];
        snprintf(loc, sizeof loc, "%s%s", t->path, v.id);
        phev_add_header(rs, "Location", loc);
    }
}

/* ------------------------------------------------------------------------------------------ */
/* Create                                                                                     */

/* The body without the study's own members, with `strategy` set: a run body. */
static json_t *run_body(const json_t *body, const char *const *own, const char *strategy) {
    json_t *r = json_deep_copy(body);
    for (const char *const *k = own; *k; k++) json_object_del(r, *k);
    if (strategy) json_object_set_new(r, "strategy", json_string(strategy));
    return r;
}

/* Builds the run request of the base run (checked as a run is), or replies. */
static int base_run(phev_request *rq, phev_response *rs, phev_store *s, const json_t *body,
                    phev_run_request *r) {
    phev_problem pb = PHEV_PROBLEM_INIT;
    if (!phev_run_request_build(s, rq->srv, rq->team_id, body, r, &pb)) return 0;
    return phev_reply_problem_of(rs, &pb), -1;
}

/* The base run for display: the snapshot's parameters and prices, with the vehicle, the prices
 * and the cycle or bank named (the run's inputs) rather than copied. A sweep's strategies are
 * its own member. */
static char *base_of(const study_type *t, const phev_run_request *r) {
    json_t *b = json_loads(r->snapshot, 0, NULL);
    if (!b) return NULL;
    static const char *const copied[] = {"format", "vehicle", "cycle", "bank", NULL};
    for (const char *const *k = copied; *k; k++) json_object_del(b, *k);
    if (t->kind == STORE_SWEEP) json_object_del(b, "strategy");
    json_object_set_new(b, "inputs", phev_json_parsed(r->inputs));
    char *text = json_dumps(b, JSON_REAL_PRECISION(17) | JSON_COMPACT);
    json_decref(b);
    return text;
}

/* Without a "name" in the body: "<what> of <strategies> on <cycle or bank>". */
static void default_name(const json_t *body, const char *what, const char *strategies,
                         phev_run_request *r) {
    if (json_object_get(body, "name")) return;
    json_t *in = json_loads(r->inputs, 0, NULL);
    const char *on = json_string_value(json_object_get(in, "cycle"));
    if (!on) on = json_string_value(json_object_get(in, "bank"));
    char name[PHEV_RUN_NAME_MAX + 1];
    snprintf(name, sizeof name, "%s of %s on %s", what, strategies, on ? on : "?");
    json_decref(in);
    char *copy = strdup(name);
    if (!copy) return;
    free(r->name);
    r->name = copy;
}

static void create(const study_type *t, phev_request *rq, phev_response *rs, const char *spec,
                   const phev_run_request *r, int total, phev_executor executor) {
    phev_store *s = phev_store_thread();
    int64_t id = 0;
    char *base = base_of(t, r), public_id[PHEV_ID_MAX];
    int rc = s && base
                 ? store_study_create(s, t->kind, rq->team_id, r->name, r->snapshot, base, spec,
                                      total, executor, rq->srv->cfg.max_queued, &id, public_id)
                 : STORE_ERROR;
    free(base);
    if (rc == STORE_LIMIT) return phev_reply_queue_full(rq, rs, t->plural);
    if (rc != STORE_OK) return phev_reply_store_error(rs);
    phev_queue_notify(rq->srv->queue);
    reply_study(t, rq, rs, id, 202, 0);
}

/* The body's "executor" (taken out of it: the base run does not know it), else the server's
 * default; 422 for Slurm on a server started without it. */
static int take_executor(phev_request *rq, phev_response *rs, json_t *body, phev_executor *out) {
    *out = rq->srv->cfg.executor;
    json_t *e = json_object_get(body, "executor");
    if (!e) return 0;
    if (!json_is_string(e) || phev_executor_parse(json_string_value(e), out))
        return phev_reply_problem(rs, 422, "/executor", "must be \"local\" or \"slurm\""), -1;
    json_object_del(body, "executor");
    if (*out == PHEV_EXECUTOR_SLURM && !phev_queue_has_slurm(rq->srv->queue))
        return phev_reply_problem(rs, 422, "/executor",
                                  "this server has no Slurm (start it with --slurm-spool DIR)"),
               -1;
    return 0;
}

static int object_body(phev_request *rq, phev_response *rs, json_t **body,
                       phev_executor *executor) {
    *body = phev_body_json(rq, rs);
    if (!*body) return -1;
    if (!json_is_object(*body)) {
        json_decref(*body);
        return phev_reply_problem(rs, 422, "", "the body must be a JSON object"), -1;
    }
    if (take_executor(rq, rs, *body, executor)) return json_decref(*body), -1;
    return 0;
}

void phev_h_sweep_create(phev_request *rq, phev_response *rs) {
    json_t *body;
    phev_executor executor;
    if (object_body(rq, rs, &body, &executor)) return;
    phev_store *s = phev_store_thread();
    if (!s) return json_decref(body), phev_reply_store_error(rs);
    phev_error err = {{0}, {0}};
    phev_sweep_params p;
    if (json_object_get(body, "strategy")) {
        json_decref(body);
        return phev_reply_problem(rs, 422, "/strategy",
                                  "a sweep takes \"strategies\": [...] instead of \"strategy\"");
    }
    if (phev_sweep_params_from_json(body, &p, &err)) {
        json_decref(body);
        phev_sweep_params_free(&p);
        return phev_reply_invalid(rs, &err);
    }
    phev_sweep_spec spec;
    memset(&spec, 0, sizeof spec);
    phev_sweep_params_apply(&p, &spec);
    /* the base run is built below; of it the check asks only whether it drives a bank */
    static const phev_bank a_bank;
    if (json_object_get(body, "bank")) spec.base.bank = &a_bank;
    if (phev_sweep_check(&spec, &err)) {
        json_decref(body);
        phev_sweep_params_free(&p);
        return phev_reply_invalid(rs, &err);
    }
    /* the base run as each strategy would run it: every one checked before any work */
    phev_run_request first;
    int ok = 1;
    for (int i = 0; i < p.n_strategies && ok; i++) {
        json_t *rb = run_body(body, phev_sweep_params_keys(), phev_strategy_name(p.strategies[i]));
        phev_run_request r;
        if (base_run(rq, rs, s, rb, i == 0 ? &first : &r)) {
            ok = 0;
            if (i > 0) phev_run_request_free(&first);
        } else if (i > 0) {
            phev_run_request_free(&r);
        }
        json_decref(rb);
    }
    if (ok) {
        char names[PHEV_RUN_NAME_MAX + 1] = "";
        for (int i = 0; i < p.n_strategies; i++)
            snprintf(names + strlen(names), sizeof names - strlen(names), "%s%s", i ? ", " : "",
                     phev_strategy_name(p.strategies[i]));
        default_name(body, "sweep", names, &first);
    }
    json_decref(body);
    if (ok) {
        json_t *sj = phev_sweep_params_to_json(&p);
        char *text = json_dumps(sj, JSON_REAL_PRECISION(17));
        json_decref(sj);
        create(&sweep_type, rq, rs, text, &first, (int)phev_sweep_count(&spec), executor);
        free(text);
        phev_run_request_free(&first);
    }
    phev_sweep_params_free(&p);
}

void phev_h_replace_create(phev_request *rq, phev_response *rs) {
    json_t *body;
    phev_executor executor;
    if (object_body(rq, rs, &body, &executor)) return;
    phev_store *s = phev_store_thread();
    if (!s) return json_decref(body), phev_reply_store_error(rs);
    phev_error err = {{0}, {0}};
    phev_replace_params p;
    if (phev_replace_params_from_json(body, &p, &err)) {
        json_decref(body);
        phev_replace_params_free(&p);
        return phev_reply_invalid(rs, &err);
    }
    json_t *rb = run_body(body, phev_replace_params_keys(), NULL);
    phev_run_request r;
    int bad = base_run(rq, rs, s, rb, &r);
    json_decref(rb);
    if (!bad) {
        json_t *snap = json_loads(r.snapshot, 0, NULL);
        const char *strategy = json_string_value(json_object_get(snap, "strategy"));
        default_name(body, "replacement study", strategy ? strategy : "?", &r);
        json_decref(snap);
    }
    json_decref(body);
    if (!bad) {
        json_t *spec = phev_replace_params_to_json(&p);
        char *text = json_dumps(spec, JSON_REAL_PRECISION(17));
        json_decref(spec);
        create(&replace_type, rq, rs, text, &r, p.n, executor);
        free(text);
        phev_run_request_free(&r);
    }
    phev_replace_params_free(&p);
}

/* ------------------------------------------------------------------------------------------ */
/* List, read, cancel, delete                                                                 */

typedef struct {
    const study_type *t;
    phev_queue *q;
    phev_page page;
} list_ctx;

static void on_list(void *ctx, const store_study_row *r) {
    list_ctx *l = ctx;
    phev_page_add(&l->page, r->public_id, study_json(l->t, r, l->q));
}

/* Newest first, a page at a time as every list ({"items", "next"}). */
static void list(const study_type *t, phev_request *rq, phev_response *rs) {
    list_ctx l = {t, rq->srv->queue, {0}};
    if (phev_page_begin(rq, rs, t->id_kind, &l.page)) return;
    phev_store *s = phev_store_thread();
    int rc = s ? store_study_list(s, t->kind, rq->team_id, l.page.before,
                                  phev_page_fetch_limit(&l.page), on_list, &l)
               : STORE_ERROR;
    if (rc != STORE_OK) return json_decref(phev_page_end(&l.page)), phev_reply_store_error(rs);
    phev_reply_json(rs, 200, phev_page_end(&l.page));
}

static void cancel(const study_type *t, phev_request *rq, phev_response *rs) {
    int64_t id;
    if (parse_id(t, rs, rq->params[0], &id)) return;
    /* a running one stops before its workers' next simulated day; 202 only if they have not
     * let go within the wait */
    int released;
    if (phev_job_cancel(rq, rs, t->job, id, t->what, &released)) return;
    reply_study(t, rq, rs, id, released ? 200 : 202, 0);
}

static void on_slurm_record(void *ctx, const store_study_row *row) {
    char **record = ctx;
    *record = row->slurm ? strdup(row->slurm) : NULL;
}

/* A Slurm study's spool goes with it: nothing of the API can reach it afterwards. */
static void delete (const study_type *t, phev_request *rq, phev_response *rs) {
    int64_t id;
    if (parse_id(t, rs, rq->params[0], &id)) return;
    phev_job_status was;
    int released;
    if (phev_job_stop(rq, rs, t->job, id, t->what, &was, &released)) return;
    phev_store *s = phev_store_thread();
    char *record = NULL;
    int rc =
        s ? store_study_get(s, t->kind, rq->team_id, id, 0, on_slurm_record, &record) : STORE_ERROR;
    if (rc == STORE_OK) rc = store_study_delete(s, t->kind, rq->team_id, id);
    phev_error err;
    if (rc == STORE_OK && phev_slurm_exec_discard(phev_queue_slurm(rq->srv->queue), record, &err))
        fprintf(stderr, "phevlife serve: the deleted %s %s: %s\n", t->what, rq->params[0],
                err.message);
    free(record);
    if (rc == STORE_NOT_FOUND)
        return phev_reply_problem(rs, 404, NULL, "no %s '%s'", t->what, rq->params[0]);
    if (rc != STORE_OK) return phev_reply_store_error(rs);
    phev_reply_empty(rs, 204);
}

void phev_h_sweep_list(phev_request *rq, phev_response *rs) {
    list(&sweep_type, rq, rs);
}

void phev_h_sweep_get(phev_request *rq, phev_response *rs) {
    int64_t id;
    if (parse_id(&sweep_type, rs, rq->params[0], &id)) return;
    reply_study(&sweep_type, rq, rs, id, 200, 0);
}

void phev_h_sweep_cells(phev_request *rq, phev_response *rs) {
    int64_t id;
    if (parse_id(&sweep_type, rs, rq->params[0], &id)) return;
    reply_study(&sweep_type, rq, rs, id, 200, 1);
}

static void on_one_item(void *ctx, int idx, const char *body, size_t len) {
    (void)idx;
    json_t **out = ctx;
    json_decref(*out);
    *out = json_loadb(body, len, 0, NULL);
}

/* The stored cell (null until computed) and its day with the profile, recomputed. */
void phev_h_sweep_cell(phev_request *rq, phev_response *rs) {
    int64_t id;
    view_ctx v;
    int csv;
    if (phev_csv_wanted(rq, rs, &csv) || load(&sweep_type, rq, rs, 1, &id, &v)) return;
    long total = (long)json_integer_value(json_object_get(v.out, "cells_total"));
    long long index = 0;
    if (phev_parse_digits(rq->params[1], PHEV_SWEEP_MAX_DAY_CELLS, &index) || index >= total) {
        phev_reply_problem(rs, 404, NULL, "sweep '%s' has cells 0 to %ld; no cell '%s'",
                           rq->params[0], total - 1, rq->params[1]);
        return view_free(&v);
    }
    json_t *cell = NULL;
    phev_store *s = phev_store_thread();
    int rc = s ? store_study_item(s, id, (int)index, on_one_item, &cell) : STORE_ERROR;
    if (rc != STORE_OK && rc != STORE_NOT_FOUND) return view_free(&v), phev_reply_store_error(rs);
    /* one optimised day on this HTTP thread */
    if (phev_heavy_begin(rs, "cell days")) {
        json_decref(cell);
        return view_free(&v);
    }
    phev_error err = {{0}, {0}};
    json_t *day = phev_study_cell_day(v.snapshot, v.spec, index, &err);
    phev_heavy_end();
    if (!day) {
        json_decref(cell);
        view_free(&v);
        return phev_reply_problem(rs, 500, NULL, "cannot recompute cell %lld: %s%s%s", index,
                                  err.field, *err.field ? ": " : "", err.message);
    }
    if (csv) {
        char name[128];
        snprintf(name, sizeof name, "sweep-%s-cell-%lld-profile.csv", v.id, index);
        phev_reply_csv_arrays(rs, json_object_get(day, "profile"), name);
        json_decref(cell);
        json_decref(day);
        return view_free(&v);
    }
    json_t *o = json_object();
    json_object_set_new(o, "sweep", json_incref(json_object_get(v.out, "id")));
    json_object_set_new(o, "index", json_integer(index));
    json_object_set_new(o, "cell", cell ? cell : json_null());
    json_object_set_new(o, "day", day);
    view_free(&v);
    phev_reply_json(rs, 200, o);
}

void phev_h_sweep_bounds(phev_request *rq, phev_response *rs) {
    int64_t id;
    view_ctx v;
    if (load(&sweep_type, rq, rs, 0, &id, &v)) return;
    json_t *req = json_object_get(v.out, "bounds_requested");
    json_t *b = v.bounds ? json_loads(v.bounds, 0, NULL) : NULL;
    free(v.bounds);
    if (!b) {
        int asked = json_is_true(req);
        json_decref(v.out);
        return phev_reply_problem(rs, 409, NULL,
                                  asked ? "the bounds of sweep '%s' are not computed yet"
                                        : "sweep '%s' was queued without \"bounds\"",
                                  rq->params[0]);
    }
    json_t *o = json_object();
    json_object_set_new(o, "id", json_incref(json_object_get(v.out, "id")));
    json_object_set_new(o, "status", json_incref(json_object_get(v.out, "status")));
    json_object_set_new(o, "bounds", b);
    json_decref(v.out);
    phev_reply_json(rs, 200, o);
}

void phev_h_sweep_cancel(phev_request *rq, phev_response *rs) {
    cancel(&sweep_type, rq, rs);
}

void phev_h_sweep_delete(phev_request *rq, phev_response *rs) {
    delete (&sweep_type, rq, rs);
}

void phev_h_replace_list(phev_request *rq, phev_response *rs) {
    list(&replace_type, rq, rs);
}

void phev_h_replace_get(phev_request *rq, phev_response *rs) {
    int64_t id;
    if (parse_id(&replace_type, rs, rq->params[0], &id)) return;
    reply_study(&replace_type, rq, rs, id, 200, 1);
}

void phev_h_replace_cancel(phev_request *rq, phev_response *rs) {
    cancel(&replace_type, rq, rs);
}

void phev_h_replace_delete(phev_request *rq, phev_response *rs) {
    delete (&replace_type, rq, rs);
}
