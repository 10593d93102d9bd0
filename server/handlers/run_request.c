#include "run_request.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "day_json.h"
#include "json_read.h"
#include "resolve.h"
#include "run_json.h"

static const char *const own_keys[] = {"name",   "vehicle",        "prices", "cycle", "bank",
                                       "shared", "share_snapshot", "tags",   NULL};

static int check_keys(const json_t *body, phev_error *err) {
    return phev_jread_known_keys2(body, "", own_keys, phev_run_params_keys(), err);
}

void phev_run_tags_free(char **tags, int n) {
    for (int i = 0; i < n; i++) free(tags[i]);
}

int phev_run_tags_read(const json_t *j, char **tags, int *n, char **json, phev_error *err) {
    *n = 0;
    *json = NULL;
    if (!json_is_array(j)) return phev_fail(err, "/tags", "must be an array of strings");
    if (json_array_size(j) > PHEV_RUN_MAX_TAGS)
        return phev_fail(err, "/tags", "at most %d tags", PHEV_RUN_MAX_TAGS);
    for (size_t i = 0; i < json_array_size(j); i++) {
        char ptr[PHEV_POINTER_MAX], tag[PHEV_RUN_TAG_MAX + 1];
        phev_pointer_index(ptr, "/tags", i);
        if (phev_jread_string(json_array_get(j, i), ptr, 1, PHEV_RUN_TAG_MAX, tag, err)) {
            /* the caller frees what *n counts: leave nothing for it to free twice */
            phev_run_tags_free(tags, *n);
            *n = 0;
            return -1;
        }
        int dup = 0;
        for (int k = 0; k < *n && !dup; k++) dup = !strcmp(tags[k], tag);
        if (!dup) tags[(*n)++] = strdup(tag);
    }
    json_t *a = json_array();
    for (int i = 0; i < *n; i++) json_array_append_new(a, json_string(tags[i]));
    *json = json_dumps(a, JSON_COMPACT);
    json_decref(a);
    return 0;
}

/* Everything but the inputs: name, sharing, tags. */
static int read_meta(const json_t *body, phev_run_request *r, const char *default_name,
                     phev_error *err) {
    char name[PHEV_RUN_NAME_MAX + 1];
    const json_t *v = json_object_get(body, "name");
    if (v && phev_jread_string(v, "/name", 1, PHEV_RUN_NAME_MAX, name, err)) return -1;
    r->name = strdup(v ? name : default_name);
    int shared = 0;
    if ((v = json_object_get(body, "shared")) && phev_jread_bool(v, "/shared", &shared, err))
        return -1;
    r->row.shared = shared;
    int share_snapshot = 0;
    if ((v = json_object_get(body, "share_snapshot")) &&
        phev_jread_bool(v, "/share_snapshot", &share_snapshot, err))
        return -1;
    r->row.share_snapshot = share_snapshot;
    if ((v = json_object_get(body, "tags"))) {
        if (phev_run_tags_read(v, r->tags, &r->n_tags, &r->tags_json, err)) return -1;
    } else {
        r->tags_json = strdup("[]");
    }
    return 0;
}

/* The resolved inputs of a run. */
typedef struct {
    phev_resolved vehicle, prices, cycle, bank;
} resolved_set;

static void resolved_free(resolved_set *x) {
    phev_resolved_free(&x->vehicle);
    phev_resolved_free(&x->prices);
    phev_resolved_free(&x->cycle);
    phev_resolved_free(&x->bank);
}

static int resolve_all(phev_store *s, int64_t team, const json_t *body, resolved_set *x,
                       phev_problem *pb) {
    const char *price_set;
    const json_t *cycle = json_object_get(body, "cycle"), *bank = json_object_get(body, "bank");
    if (phev_resolve_vehicle(s, team, json_object_get(body, "vehicle"), "/vehicle", &x->vehicle,
                             &price_set, pb) ||
        phev_resolve_prices(s, team, json_object_get(body, "prices"), "/prices", price_set,
                            &x->prices, pb))
        return -1;
    if (!cycle == !bank)
        return phev_problem_set(pb, 422, cycle ? "/bank" : "/cycle", "%s",
                                cycle ? "give either a cycle or a bank, not both"
                                      : "a run needs a cycle or a bank");
    if (cycle) return phev_resolve_cycle(s, team, cycle, "/cycle", &x->cycle, pb);
    return phev_resolve_bank(s, team, bank, "/bank", &x->bank, pb);
}

static json_t *snapshot_of(const resolved_set *x, const phev_run_params *p) {
    json_t *o = json_object();
    json_object_set_new(o, "format", json_string(PHEV_RUN_SNAPSHOT_FORMAT));
    json_object_set(o, "vehicle", x->vehicle.json);
    json_object_set(o, "prices", x->prices.json);
    if (x->cycle.json)
        json_object_set(o, "cycle", x->cycle.json);
    else
        json_object_set(o, "bank", x->bank.json);
    json_object_update_new(o, phev_run_params_to_json(p));
    return o;
}

static json_t *inputs_of(const resolved_set *x) {
    json_t *o = json_object();
    json_object_set_new(o, "vehicle", json_string(x->vehicle.label));
    json_object_set_new(o, "prices", json_string(x->prices.label));
    if (x->cycle.json)
        json_object_set_new(o, "cycle", json_string(x->cycle.label));
    else
        json_object_set_new(o, "bank", json_string(x->bank.label));
    return o;
}

/* Decodes the snapshot exactly as the worker will, and runs the engine's checks on it. */
static int check_snapshot(const json_t *snap, const phev_server *srv, phev_error *err) {
    phev_run_inputs in;
    if (phev_run_inputs_from_json(snap, &in, err)) return -1;
    int rc = phev_run_inputs_check(&in, err);
    if (!rc && in.params.dp.threads > srv->cfg.dp_threads_max)
        rc = phev_fail(err, "/dp/threads", "this server allows 1 to %d optimiser threads per run",
                       srv->cfg.dp_threads_max);
    phev_run_inputs_free(&in);
    return rc;
}

static int build(phev_store *s, const phev_server *srv, int64_t team, const json_t *body,
                 phev_run_request *out, resolved_set *x, phev_problem *pb) {
    phev_error *err = &pb->err;
    pb->status = 422;
    if (phev_jread_object(body, "", err) || check_keys(body, err)) return -1;
    phev_run_params p;
    phev_run_params_init(&p);
    int rc = phev_run_params_from_json(body, &p, err);
    if (!rc) rc = resolve_all(s, team, body, x, pb);
    json_t *snap = rc ? NULL : snapshot_of(x, &p);
    if (!rc) rc = check_snapshot(snap, srv, err); /* a 422 */
    const char *strategy = phev_strategy_name(p.strategy.kind);
    char default_name[PHEV_RUN_NAME_MAX + 1];
    snprintf(default_name, sizeof default_name, "%s on %s", strategy,
             x->cycle.json ? x->cycle.label : x->bank.label);
    if (!rc) rc = read_meta(body, out, default_name, err);
    if (!rc) {
        out->snapshot = json_dumps(snap, PHEV_JSON_FLAGS);
        json_t *inputs = inputs_of(x);
        out->inputs = json_dumps(inputs, JSON_COMPACT);
        json_decref(inputs);
        out->row.max_days = p.max_days;
        out->row.strategy = strategy;
    }
    json_decref(snap);
    phev_run_params_free(&p);
    return rc;
}

int phev_run_request_build(phev_store *s, const phev_server *srv, int64_t team, const json_t *body,
                           phev_run_request *out, phev_problem *pb) {
    memset(out, 0, sizeof *out);
    resolved_set x;
    memset(&x, 0, sizeof x);
    int rc = build(s, srv, team, body, out, &x, pb);
    if (!rc) {
        store_run_new *r = &out->row;
        r->team_id = team;
        r->name = out->name;
        r->tags_json = out->tags_json;
        r->inputs = out->inputs;
        r->snapshot = out->snapshot;
        r->tags = (const char *const *)out->tags;
        r->n_tags = out->n_tags;
        r->vehicle_id = x.vehicle.id;
        r->prices_id = x.prices.id;
        r->cycle_id = x.cycle.id;
        r->bank_id = x.bank.id;
        r->max_queued = srv->cfg.max_queued;
        if (!out->snapshot || !out->inputs || !out->name || !out->tags_json)
            rc = phev_problem_set(pb, 500, "/", "out of memory");
    }
    resolved_free(&x);
    if (rc) phev_run_request_free(out);
    return rc;
}

void phev_run_request_free(phev_run_request *r) {
    free(r->name);
    free(r->tags_json);
    free(r->inputs);
    free(r->snapshot);
    phev_run_tags_free(r->tags, r->n_tags);
    memset(r, 0, sizeof *r);
}
