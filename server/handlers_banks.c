#include "handlers_banks.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bank_cache.h"
#include "bank_json.h"
#include "bank_params_json.h"
#include "cycle_json.h"
#include "day_json.h"
#include "ids.h"
#include "json_read.h"
#include "listing.h"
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

/* Generating cycle 0 alone runs every check the full bank will make (cycle i depends only on
 * the seed and i), in well under a second: the 422 comes before any work is queued. */
static int check_generation(const json_t *params, phev_error *err) {
    phev_bank_params p;
    phev_bank_params_default(&p);
    if (phev_bank_params_from_json(params, extra_keys, &p, err)) return -1;
    phev_cycle seed;
    if (phev_cycle_from_json(json_object_get(params, "seed_cycle"), "/seed_cycle", &seed, err))
        return -1;
    p.seed_cycle = seed;
    p.count = 1;
    phev_bank b;
    int rc = phev_bank_generate(&p, &b, err);
    if (!rc) phev_bank_free(&b);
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
    phev_error err = {{0}, {0}};
    int status = 422;
    phev_resolved seed = {NULL, 0, ""};
    json_t *params = NULL;
    char name[PHEV_BANK_NAME_MAX], *text = NULL;
    phev_store *s = phev_store_thread();
    int ok = s && !phev_jread_object(body, "", &err) &&
             !phev_bank_params_from_json(body, extra_keys, &(phev_bank_params){0}, &err);
    if (ok && !json_object_get(body, "seed_cycle"))
        ok = !phev_fail(&err, "/seed_cycle", "missing field 'seed_cycle'");
    ok = ok && !phev_resolve_cycle(s, rq->team_id, json_object_get(body, "seed_cycle"),
                                   "/seed_cycle", &seed, &status, &err);
    ok = ok && (params = resolved_params(body, seed.json, &err)) &&
         !bank_name(body, seed.label, params, name, &err) && !check_generation(params, &err);
    if (!s) status = 503;
    if (ok) json_object_set_new(params, "name", json_string(name));
    int64_t id = 0;
    int rc = ok && (text = json_dumps(params, PHEV_JSON_FLAGS))
                 ? store_bank_create(s, rq->team_id, name, text, &id)
                 : STORE_ERROR;
    free(text);
    json_decref(params);
    phev_resolved_free(&seed);
    json_decref(body);
    if (!ok && status == 503) return phev_reply_store_error(rs);
    if (!ok && status == 409) return phev_reply_problem(rs, 409, err.field, "%s", err.message);
    if (!ok) return phev_reply_invalid(rs, &err);
    if (rc != STORE_OK) return phev_reply_store_error(rs);
    phev_queue_notify(rq->srv->queue);
    reply_bank(rq, rs, id, 202);
}

/* ------------------------------------------------------------------------------------------ */
/* Read                                                                                       */

typedef struct {
    json_t *out;
    int with_stats, cycles;
} bank_view;

/* {id, name, status, builtin, count, target_km, seed, seed_cycle, created_at, ...}. */
static json_t *stored_json(const store_bank_row *r, int with_stats, int cycles) {
    char id[PHEV_ID_MAX];
    phev_id_format(id, PHEV_ID_BANK, r->id);
    json_t *o = json_object(), *p = json_loads(r->params, 0, NULL);
    json_object_set_new(o, "id", json_string(id));
    json_object_set_new(o, "name", json_string(r->name));
    json_object_set_new(o, "builtin", json_false());
    json_object_set_new(o, "status", json_string(r->status));
    const json_t *seed = json_object_get(p, "seed_cycle");
    json_object_set_new(o, "seed_cycle",
                        json_string(json_string_value(json_object_get(seed, "builtin"))
                                        ? json_string_value(json_object_get(seed, "builtin"))
                                        : json_string_value(json_object_get(seed, "name"))));
    json_object_del(p, "seed_cycle");
    json_object_del(p, "name");
    json_object_set_new(o, "params", p);
    json_object_set_new(o, "error", phev_json_string_or_null(r->error));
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
    v->out = stored_json(r, v->with_stats, v->cycles);
}

static void reply_bank(phev_request *rq, phev_response *rs, int64_t id, int status) {
    int cycles = 0;
    if (status == 200 && phev_query_bool(rq, rs, "cycles", &cycles)) return;
    bank_view v = {NULL, status == 200, cycles};
    phev_store *s = phev_store_thread();
    int rc = s ? store_bank_get(s, rq->team_id, id, v.with_stats, on_view, &v) : STORE_ERROR;
    char ids[PHEV_ID_MAX];
    phev_id_format(ids, PHEV_ID_BANK, id);
    if (rc == STORE_NOT_FOUND) return phev_reply_problem(rs, 404, NULL, "no bank '%s'", ids);
    if (rc != STORE_OK || !v.out) return phev_reply_store_error(rs);
    phev_reply_json(rs, status, v.out);
    if (status != 200) {
        char loc[96];
        snprintf(loc, sizeof loc, "/api/v1/banks/%s", ids);
        phev_add_header(rs, "Location", loc);
    }
}

static json_t *preset_json(const char *name, int with_stats, int cycles, phev_error *err) {
    const phev_bank *b = phev_bank_cache_preset(name, err);
    if (!b) return NULL;
    json_t *o = json_object(), *full = phev_bank_to_json(b);
    json_object_set_new(o, "id", json_string(name));
    json_object_set_new(o, "name", json_string(name));
    json_object_set_new(o, "builtin", json_true());
    json_object_set_new(o, "status", json_string("done"));
    json_object_set_new(o, "seed_cycle", json_string(b->params.seed_cycle.name));
    json_t *p = phev_bank_params_to_json(&b->params);
    json_object_set_new(o, "params", p);
    if (with_stats) json_object_set_new(o, "stats", stats_of(full, cycles));
    json_decref(full);
    phev_bank_cache_release(b);
    return o;
}

static void on_page(void *ctx, const store_bank_row *r) {
    phev_page_add(ctx, r->id, stored_json(r, 0, 0));
}

void phev_h_bank_list(phev_request *rq, phev_response *rs) {
    phev_page p;
    if (phev_page_begin(rq, rs, &p)) return;
    phev_error err;
    for (const char *const *n = phev_bank_preset_names(); *n && p.first; n++) {
        json_t *o = preset_json(*n, 0, 0, &err);
        if (o) json_array_append_new(p.items, o);
    }
    p.limit += (int)json_array_size(p.items);
    phev_store *s = phev_store_thread();
    if (!s || store_bank_list(s, rq->team_id, p.before, phev_page_fetch_limit(&p), on_page, &p)) {
        json_decref(phev_page_end(&p));
        return phev_reply_store_error(rs);
    }
    phev_reply_json(rs, 200, phev_page_end(&p));
}

void phev_h_bank_get(phev_request *rq, phev_response *rs) {
    const char *id = rq->params[0];
    if (is_preset(id)) {
        int cycles = 0;
        if (phev_query_bool(rq, rs, "cycles", &cycles)) return;
        phev_error err;
        json_t *o = preset_json(id, 1, cycles, &err);
        if (!o) return phev_reply_problem(rs, 500, NULL, "%s", err.message);
        return phev_reply_json(rs, 200, o);
    }
    int64_t n;
    if (phev_id_parse(id, PHEV_ID_BANK, &n))
        return phev_reply_problem(rs, 404, NULL, "no bank '%s'", id);
    reply_bank(rq, rs, n, 200);
}

void phev_h_bank_delete(phev_request *rq, phev_response *rs) {
    const char *id = rq->params[0];
    if (is_preset(id))
        return phev_reply_problem(rs, 409, NULL, "'%s' is a built-in bank and cannot be deleted",
                                  id);
    int64_t n;
    if (phev_id_parse(id, PHEV_ID_BANK, &n))
        return phev_reply_problem(rs, 404, NULL, "no bank '%s'", id);
    phev_store *s = phev_store_thread();
    int rc = s ? store_bank_delete(s, rq->team_id, n) : STORE_ERROR;
    if (rc == STORE_NOT_FOUND) return phev_reply_problem(rs, 404, NULL, "no bank '%s'", id);
    if (rc == STORE_CONFLICT)
        return phev_reply_problem(rs, 409, NULL, "bank '%s' is used by a queued or running run",
                                  id);
    if (rc != STORE_OK) return phev_reply_store_error(rs);
    phev_reply_empty(rs, 204);
}

/* ------------------------------------------------------------------------------------------ */
/* One cycle of a bank                                                                        */

typedef struct {
    json_t *body;
    char status[16];
} body_ctx;

static void on_body(void *ctx, const store_bank_row *r) {
    body_ctx *b = ctx;
    b->body = r->body ? json_loads(r->body, 0, NULL) : NULL;
    snprintf(b->status, sizeof b->status, "%s", r->status);
}

/* The bank of the path (preset or the team's done bank), from the cache. NULL after replying. */
static const phev_bank *path_bank(phev_request *rq, phev_response *rs) {
    const char *id = rq->params[0];
    phev_error err = {{0}, {0}};
    if (is_preset(id)) {
        const phev_bank *b = phev_bank_cache_preset(id, &err);
        if (!b) phev_reply_problem(rs, 500, NULL, "%s", err.message);
        return b;
    }
    int64_t n;
    body_ctx bc = {NULL, ""};
    phev_store *s = phev_store_thread();
    int rc = phev_id_parse(id, PHEV_ID_BANK, &n) ? STORE_NOT_FOUND
             : s ? store_bank_get(s, rq->team_id, n, 1, on_body, &bc)
                 : STORE_ERROR;
    if (rc == STORE_NOT_FOUND) return phev_reply_problem(rs, 404, NULL, "no bank '%s'", id), NULL;
    if (rc != STORE_OK) return phev_reply_store_error(rs), NULL;
    if (!bc.body)
        return phev_reply_problem(rs, 409, NULL, "bank '%s' is %s, not done", id, bc.status), NULL;
    json_object_del(bc.body, "stats"); /* the same cache entry as runs on this bank */
    const phev_bank *b = phev_bank_cache_get(bc.body, &err);
    json_decref(bc.body);
    if (!b) phev_reply_problem(rs, 500, NULL, "the stored bank is unreadable: %s", err.message);
    return b;
}

static int wants_csv(const phev_request *rq) {
    const char *f = phev_query(rq, "format"), *accept = phev_header(rq, "Accept");
    return (f && !strcmp(f, "csv")) || (!f && accept && strstr(accept, "text/csv"));
}

static void reply_csv(phev_response *rs, const phev_cycle *c) {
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
    phev_reply_raw(rs, 200, "text/csv; charset=utf-8", buf, len);
}

void phev_h_bank_cycle(phev_request *rq, phev_response *rs) {
    char *end;
    long index = strtol(rq->params[1], &end, 10);
    if (!*rq->params[1] || *end || index < 0 || index >= PHEV_BANK_MAX_COUNT)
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
    if (wants_csv(rq))
        reply_csv(rs, &c);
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
