#include "handlers_banks.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bank_cache.h"
#include "csv.h"
#include "bank_json.h"
#include "bank_params_json.h"
#include "cycle_json.h"
#include "day_json.h"
#include "ids.h"
#include "job_control.h"
#include "json_read.h"
#include "handlers_runs.h"
#include "listing.h"
#include "queue.h"
#include "resolve.h"
#include "store.h"

static const char *const extra_keys[] = {"name", "seed_cycle", NULL};

static int is_preset(const char *name) {
    for (const char *const *n = phev_bank_preset_names(); *n; n++)
        if (!strcmp(*n, name)) return 1;
    return 0;
}

/* The figures of a bank (seed, bank mean, rejections) from its stored or generated JSON;
 * with `cycles`, the per-cycle columns too. */
static json_t *stats_of(const json_t *bank_json, int cycles) {
    json_t *st = json_deep_copy(json_object_get(bank_json, "stats"));
    if (st && !cycles) json_object_del(st, "cycles");
    return st;
}

/* ------------------------------------------------------------------------------------------ */
/* Create                                                                                     */

/* Every check that needs no walking (the parameters, the seed cycle and the chain it gives,
 * whether the target is reachable in 24 h): bounded work on the HTTP thread, and the 422 comes
 * before anything is queued. Whether the attempts pass validation only generating tells (a
 * cycle may need up to max_attempts walks): a bank that cannot be generated fails on its
 * worker, with the message of the test that failed. */
static int check_generation(const json_t *params, phev_error *err) {
    phev_bank_params p;
    phev_bank_params_default(&p);
    if (phev_bank_params_from_json(params, extra_keys, &p, err)) return -1;
    phev_cycle seed;
    if (phev_cycle_from_json(json_object_get(params, "seed_cycle"), "/seed_cycle", &seed, err))
        return -1;
    p.seed_cycle = seed;
    int rc = phev_bank_check(&p, err);
    phev_cycle_free(&seed);
    return rc;
}

/* The stored params: the request's numbers, explicit, and the seed cycle resolved. */
static json_t *resolved_params(const json_t *body, json_t *seed, phev_error *err) {
    phev_bank_params p;
    phev_bank_params_default(&p);
    if (phev_bank_params_from_json(body, extra_keys, &p, err)) return NULL;
    json_t *o = phev_bank_params_to_json(&p);
    json_object_set(o, "seed_cycle", seed);
    return o;
}

static int bank_name(const json_t *body, const char *seed_label, const json_t *params,
                     char name[PHEV_BANK_NAME_MAX], phev_error *err) {
    const json_t *n = json_object_get(body, "name");
    if (n) return phev_jread_string(n, "/name", 1, PHEV_BANK_NAME_MAX - 1, name, err);
    char full[160]; /* "<seed>-<km>", cut to the name's size */
    snprintf(full, sizeof full, "%.80s-%g", seed_label,
             json_number_value(json_object_get(params, "target_km")));
    snprintf(name, PHEV_BANK_NAME_MAX, "%.*s", PHEV_BANK_NAME_MAX - 1, full);
    return 0;
}

static void reply_bank(phev_request *rq, phev_response *rs, int64_t id, int status);

void phev_h_bank_create(phev_request *rq, phev_response *rs) {
    json_t *body = phev_body_json(rq, rs);
    if (!body) return;
    phev_problem pb = PHEV_PROBLEM_INIT;
    phev_error *err = &pb.err;
    phev_resolved seed = {NULL, 0, ""};
    json_t *params = NULL;
    char name[PHEV_BANK_NAME_MAX], *text = NULL;
    phev_store *s = phev_store_thread();
    int ok = s && !phev_jread_object(body, "", err) &&
             !phev_bank_params_from_json(body, extra_keys, &(phev_bank_params){0}, err);
    if (ok && !json_object_get(body, "seed_cycle"))
        ok = !phev_fail(err, "/seed_cycle", "missing field 'seed_cycle'");
    ok = ok && !phev_resolve_cycle(s, rq->team_id, json_object_get(body, "seed_cycle"),
                                   "/seed_cycle", &seed, &pb);
    ok = ok && (params = resolved_params(body, seed.json, err)) &&
         !bank_name(body, seed.label, params, name, err) && !check_generation(params, err);
    if (!s) pb.status = 503;
    if (ok) json_object_set_new(params, "name", json_string(name));
    int64_t id = 0;
    char public_id[PHEV_ID_MAX];
    int rc =
        ok && (text = json_dumps(params, PHEV_JSON_FLAGS))
            ? store_bank_create(s, rq->team_id, name, text, rq->srv->cfg.max_queued, &id, public_id)
            : STORE_ERROR;
    free(text);
    json_decref(params);
    phev_resolved_free(&seed);
    json_decref(body);
    if (!ok) return phev_reply_problem_of(rs, &pb);
    if (rc == STORE_LIMIT) return phev_reply_queue_full(rq, rs, "banks");
    if (rc != STORE_OK) return phev_reply_store_error(rs);
    phev_queue_notify(rq->srv->queue);
    reply_bank(rq, rs, id, 202);
}

/* ------------------------------------------------------------------------------------------ */
/* Read                                                                                       */

typedef struct {
    json_t *out;
    int with_stats, cycles;
    phev_queue *q;
    char id[PHEV_ID_MAX];
} bank_view;

/* {id, name, status, builtin, count, target_km, seed, seed_cycle, created_at, ...}; a running
 * bank whose worker cannot write is `stalled`, with the store's message as its error. */
static json_t *stored_json(const store_bank_row *r, int with_stats, int cycles, phev_queue *q) {
    char stall[512];
    int stalled = r->status == PHEV_STATUS_RUNNING &&
                  phev_queue_stalled(q, PHEV_JOB_BANK, r->id, stall, sizeof stall);
    json_t *o = json_object(), *p = json_loads(r->params, 0, NULL);
    json_object_set_new(o, "id", json_string(r->public_id));
    json_object_set_new(o, "name", json_string(r->name));
    json_object_set_new(o, "builtin", json_false());
    json_object_set_new(o, "status",
                        json_string(stalled ? "stalled" : phev_status_name(r->status)));
    json_object_set_new(o, "cancel_requested", json_boolean(r->cancel_requested));
    const json_t *seed = json_object_get(p, "seed_cycle");
    json_object_set_new(o, "seed_cycle",
                        json_string(json_string_value(json_object_get(seed, "builtin"))
                                        ? json_string_value(json_object_get(seed, "builtin"))
                                        : json_string_value(json_object_get(seed, "name"))));
    json_object_del(p, "seed_cycle");
    json_object_del(p, "name");
    json_object_set_new(o, "params", p);
    json_object_set_new(o, "error", phev_json_string_or_null(stalled ? stall : r->error));
    json_object_set_new(o, "created_at", json_string(r->created_at));
    json_object_set_new(o, "finished_at", phev_json_string_or_null(r->finished_at));
    if (with_stats && r->body) {
        json_t *b = json_loads(r->body, 0, NULL);
        json_object_set_new(o, "stats", stats_of(b, cycles));
        json_decref(b);
    }
    return o;
}

static void on_view(void *ctx, const store_bank_row *r) {
    bank_view *v = ctx;
    v->out = stored_json(r, v->with_stats, v->cycles, v->q);
    snprintf(v->id, sizeof v->id, "%s", r->public_id);
}

/* 200 with the statistics; 202 (queued, with Location) or 200 after a cancel without them. */
static void reply_bank(phev_request *rq, phev_response *rs, int64_t id, int status) {
    int cycles = 0, details = status == 200 && !strcmp(rq->method, "GET");
    if (details && phev_query_bool(rq, rs, "cycles", &cycles)) return;
    bank_view v = {NULL, details, cycles, rq->srv->queue, ""};
    phev_store *s = phev_store_thread();
    int rc = s ? store_bank_get(s, rq->team_id, id, v.with_stats, on_view, &v) : STORE_ERROR;
    if (rc == STORE_NOT_FOUND) return phev_reply_problem(rs, 404, NULL, "no such bank");
    if (rc != STORE_OK || !v.out) return phev_reply_store_error(rs);
    phev_reply_json(rs, status, v.out);
    if (status == 202 && !strcmp(rq->route, "/api/v1/banks")) {
        char loc[96];
        snprintf(loc, sizeof loc, "/api/v1/banks/%s", v.id);
        phev_add_header(rs, "Location", loc);
    }
}

/* The row of the stored bank in the path: 0, or -1 after a 404 or 503. */
static int path_bank_id(phev_request *rq, phev_response *rs, int64_t *id) {
    int rc = phev_resolve_id(phev_store_thread(), PHEV_ID_BANK, rq->params[0], id);
    if (rc == STORE_OK) return 0;
    if (rc == STORE_NOT_FOUND)
        phev_reply_problem(rs, 404, NULL, "no bank '%s'", rq->params[0]);
    else
        phev_reply_store_error(rs);
    return -1;
}

/* A preset bank, generated (about 0.3 s for hwfet-161) unless cached: the generation counts as
 * heavy work on this HTTP thread. NULL after replying (503 when too much such work runs). */
static const phev_bank *gated_preset(const char *name, phev_response *rs) {
    const phev_bank *b = phev_bank_cache_preset_find(name);
    if (b) return b;
    if (phev_heavy_begin(rs, "banks generated")) return NULL;
    phev_error err = {{0}, {0}};
    b = phev_bank_cache_preset(name, &err);
    phev_heavy_end();
    if (!b) phev_reply_problem(rs, 500, NULL, "%s", err.message);
    return b;
}

/* A preset's object: its parameters (known without generating it) and, with_stats, its
 * figures (which need the bank). NULL after replying. */
static json_t *preset_json(const char *name, int with_stats, int cycles, phev_response *rs) {
    phev_bank_params p;
    phev_error err = {{0}, {0}};
    if (phev_bank_preset_params(name, &p, &err)) {
        phev_reply_problem(rs, 500, NULL, "%s", err.message);
        return NULL;
    }
    json_t *o = json_object();
    json_object_set_new(o, "id", json_string(name));
    json_object_set_new(o, "name", json_string(name));
    json_object_set_new(o, "builtin", json_true());
    json_object_set_new(o, "status", json_string("done"));
    json_object_set_new(o, "seed_cycle", json_string(p.seed_cycle.name));
    json_object_set_new(o, "params", phev_bank_params_to_json(&p));
    phev_cycle_free(&p.seed_cycle);
    if (!with_stats) return o;
    const phev_bank *b = gated_preset(name, rs);
    if (!b) return json_decref(o), NULL;
    json_t *full = phev_bank_to_json(b);
    json_object_set_new(o, "stats", stats_of(full, cycles));
    json_decref(full);
    phev_bank_cache_release(b);
    return o;
}

typedef struct {
    phev_page page;
    phev_queue *q;
} bank_page;

static void on_page(void *ctx, const store_bank_row *r) {
    bank_page *b = ctx;
    phev_page_add(&b->page, r->public_id, stored_json(r, 0, 0, b->q));
}

void phev_h_bank_list(phev_request *rq, phev_response *rs) {
    bank_page b = {.q = rq->srv->queue};
    if (phev_page_begin(rq, rs, PHEV_ID_BANK, &b.page)) return;
    for (const char *const *n = phev_bank_preset_names(); *n && b.page.first; n++) {
        json_t *o = preset_json(*n, 0, 0, rs);
        if (!o) return json_decref(phev_page_end(&b.page));
        json_array_append_new(b.page.items, o);
    }
    b.page.limit += (int)json_array_size(b.page.items);
    phev_store *s = phev_store_thread();
    if (!s || store_bank_list(s, rq->team_id, b.page.before, phev_page_fetch_limit(&b.page),
                              on_page, &b)) {
        json_decref(phev_page_end(&b.page));
        return phev_reply_store_error(rs);
    }
    phev_reply_json(rs, 200, phev_page_end(&b.page));
}

void phev_h_bank_get(phev_request *rq, phev_response *rs) {
    const char *id = rq->params[0];
    if (is_preset(id)) {
        int cycles = 0;
        if (phev_query_bool(rq, rs, "cycles", &cycles)) return;
        json_t *o = preset_json(id, 1, cycles, rs);
        if (o) phev_reply_json(rs, 200, o);
        return;
    }
    int64_t n;
    if (path_bank_id(rq, rs, &n)) return;
    reply_bank(rq, rs, n, 200);
}

void phev_h_bank_delete(phev_request *rq, phev_response *rs) {
    const char *id = rq->params[0];
    if (is_preset(id))
        return phev_reply_problem(rs, 409, NULL, "'%s' is a built-in bank and cannot be deleted",
                                  id);
    int64_t n;
    if (path_bank_id(rq, rs, &n)) return;
    phev_job_status was;
    int released;
    /* a running bank's worker stops first (it would otherwise generate for nothing) */
    if (phev_job_stop(rq, rs, PHEV_JOB_BANK, n, "bank", &was, &released)) return;
    int rc = store_bank_delete(phev_store_thread(), rq->team_id, n);
    if (rc == STORE_NOT_FOUND) return phev_reply_problem(rs, 404, NULL, "no bank '%s'", id);
    if (rc == STORE_CONFLICT)
        return phev_reply_problem(rs, 409, NULL, "bank '%s' is used by a queued or running run",
                                  id);
    if (rc != STORE_OK) return phev_reply_store_error(rs);
    phev_reply_empty(rs, 204);
}

/* ------------------------------------------------------------------------------------------ */
/* One cycle of a bank                                                                        */

/* The bank of the path (preset or the team's done bank), from the cache. NULL after replying. */
static const phev_bank *path_bank(phev_request *rq, phev_response *rs) {
    const char *id = rq->params[0];
    phev_error err = {{0}, {0}};
    if (is_preset(id)) return gated_preset(id, rs);
    int64_t n = 0;
    json_t *body = NULL;
    phev_job_status status;
    int rc = phev_resolve_bank_id(phev_store_thread(), rq->team_id, id, &n, &body, &status);
    if (rc == STORE_NOT_FOUND) return phev_reply_problem(rs, 404, NULL, "no bank '%s'", id), NULL;
    if (rc != STORE_OK) return json_decref(body), phev_reply_store_error(rs), NULL;
    if (!body)
        return phev_reply_problem(rs, 409, NULL, "bank '%s' is %s, not done", id,
                                  phev_status_name(status)),
               NULL;
    json_object_del(body, "stats"); /* the same cache entry as runs on this bank */
    /* not cached: regenerating its cycles takes up to seconds on this HTTP thread */
    const phev_bank *b = phev_bank_cache_find(body);
    if (!b && phev_heavy_begin(rs, "banks regenerated")) return json_decref(body), NULL;
    if (!b) {
        b = phev_bank_cache_get(body, &err);
        phev_heavy_end();
    }
    json_decref(body);
    if (!b) phev_reply_problem(rs, 500, NULL, "the stored bank is unreadable: %s", err.message);
    return b;
}

static void reply_cycle_csv(phev_request *rq, phev_response *rs, const phev_cycle *c,
                            long long index) {
    char *buf = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&buf, &len);
    phev_error err;
    int rc = f ? phev_cycle_write_csv(c, f, &err) : -1;
    if (f) fclose(f);
    if (rc) {
        free(buf);
        return phev_reply_problem(rs, 500, NULL, "cannot write the CSV");
    }
    phev_csv_text t = {.text = {.data = buf, .len = len, .cap = len}};
    char name[128];
    snprintf(name, sizeof name, "bank-%s-cycle-%lld.csv", rq->params[0], index);
    phev_reply_csv(rs, &t, name);
}

void phev_h_bank_cycle(phev_request *rq, phev_response *rs) {
    long long index = 0;
    int csv;
    if (phev_csv_wanted(rq, rs, &csv)) return;
    if (phev_parse_digits(rq->params[1], PHEV_BANK_MAX_COUNT - 1, &index))
        return phev_reply_problem(rs, 404, NULL, "no cycle '%s' (indexes are 0 to count - 1)",
                                  rq->params[1]);
    const phev_bank *b = path_bank(rq, rs);
    if (!b) return;
    if (index >= b->params.count) {
        phev_bank_cache_release(b);
        return phev_reply_problem(rs, 404, NULL, "the bank has cycles 0 to %d",
                                  b->params.count - 1);
    }
    phev_cycle c;
    phev_error err;
    if (phev_bank_cycle(b, (int)index, &c, &err)) {
        phev_bank_cache_release(b);
        return phev_reply_problem(rs, 500, NULL, "%s", err.message);
    }
    if (csv)
        reply_cycle_csv(rq, rs, &c, index);
    else {
        json_t *o = json_object();
        json_object_set_new(o, "bank", json_string(rq->params[0]));
        json_object_set_new(o, "index", json_integer(index));
        json_object_set_new(o, "name", json_string(c.name));
        json_object_set_new(o, "attempt", json_integer(b->attempts[index]));
        json_object_set_new(o, "stats", phev_cycle_stats_to_json(&b->stats[index]));
        json_object_set_new(o, "speed_kmh", phev_cycle_speeds_json(&c));
        phev_reply_json(rs, 200, o);
    }
    phev_cycle_free(&c);
    phev_bank_cache_release(b);
}

/* ------------------------------------------------------------------------------------------ */
/* Cancel                                                                                     */

void phev_h_bank_cancel(phev_request *rq, phev_response *rs) {
    const char *id = rq->params[0];
    if (is_preset(id)) return phev_reply_problem(rs, 409, NULL, "'%s' is a built-in bank", id);
    int64_t n;
    if (path_bank_id(rq, rs, &n)) return;
    int released;
    if (phev_job_cancel(rq, rs, PHEV_JOB_BANK, n, "bank", &released)) return;
    /* 202 only if the worker has not let go within the wait */
    reply_bank(rq, rs, n, released ? 200 : 202);
}
