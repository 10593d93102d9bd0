#include "handlers_library.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cycle_json.h"
#include "day_json.h"
#include "ids.h"
#include "json_read.h"
#include "listing.h"
#include "resolve.h"
#include "store.h"
#include "vehicle_json.h"

#define NAME_MAX_LEN 63

/* What differs between the three kinds. */
typedef struct {
    store_kind kind;
    phev_id_kind id_kind;
    const char *collection; /* "/api/v1/vehicles" */
    const char *member;     /* key of the body in a response: "vehicle", "prices", "cycle" */
    const char *noun;       /* for messages */
} kind_info;

static const kind_info VEHICLES = {STORE_VEHICLES, PHEV_ID_VEHICLE, "/api/v1/vehicles", "vehicle",
                                   "vehicle"};
static const kind_info PRICES = {STORE_PRICES, PHEV_ID_PRICES, "/api/v1/prices", "prices",
                                 "price set"};
static const kind_info CYCLES = {STORE_CYCLES, PHEV_ID_CYCLE, "/api/v1/cycles", "cycle", "cycle"};

static char *dump(json_t *j) {
    char *s = j ? json_dumps(j, PHEV_JSON_FLAGS) : NULL;
    json_decref(j);
    return s;
}

/* ------------------------------------------------------------------------------------------ */
/* Shared by the three kinds                                                                  */

/* The common fields of a stored item with its `info` merged in. */
static json_t *item_json(const kind_info *k, const store_object_row *r) {
    json_t *o = json_object();
    json_object_set_new(o, "id", json_string(r->public_id));
    json_object_set_new(o, "name", json_string(r->name));
    if (k->kind == STORE_CYCLES) json_object_set_new(o, "builtin", json_false());
    json_t *info = r->info ? json_loads(r->info, 0, NULL) : NULL;
    if (info) json_object_update(o, info);
    json_decref(info);
    json_object_set_new(o, "created_at", json_string(r->created_at));
    return o;
}

typedef struct {
    const kind_info *k;
    int samples; /* cycles: include the trace */
    json_t *out;
} get_ctx;

/* A cycle's response body: the trace and pauses on request (the stored form is not served: a
 * CSV upload is stored verbatim). */
static void add_cycle_body(json_t *o, const char *body, int samples) {
    json_t *j = json_loads(body, 0, NULL);
    phev_cycle c;
    phev_error err;
    if (j && !phev_cycle_from_json(j, "", &c, &err)) {
        json_object_set_new(o, "pauses", phev_cycle_pauses_json(&c));
        if (samples) json_object_set_new(o, "speed_kmh", phev_cycle_speeds_json(&c));
        phev_cycle_free(&c);
    }
    json_decref(j);
}

static void on_get(void *ctx, const store_object_row *r) {
    get_ctx *g = ctx;
    g->out = item_json(g->k, r);
    if (!r->body) return;
    if (g->k->kind == STORE_CYCLES) return add_cycle_body(g->out, r->body, g->samples);
    json_t *body = json_loads(r->body, 0, NULL);
    phev_vehicle v;
    if (g->k->kind == STORE_VEHICLES && !json_object_get(g->out, "pack_kwh") &&
        !phev_vehicle_from_json(body, &v, NULL)) /* stored before its info carried it */
        json_object_set_new(g->out, "pack_kwh", json_real(phev_battery_energy_kwh(&v.battery)));
    json_object_set_new(g->out, g->k->member, body);
}

/* Replies with item `id_text` of the team (status 200, or 201 right after creating it). */
static void reply_item(phev_request *rq, phev_response *rs, const kind_info *k, const char *id_text,
                       int samples, int status) {
    int64_t id = 0;
    phev_store *s = phev_store_thread();
    get_ctx g = {k, samples, NULL};
    int rc = phev_resolve_id(s, k->id_kind, id_text, &id);
    if (rc == STORE_OK) rc = store_object_get(s, k->kind, rq->team_id, id, 1, on_get, &g);
    if (rc == STORE_NOT_FOUND)
        return phev_reply_problem(rs, 404, NULL, "no %s '%s'", k->noun, id_text);
    if (rc != STORE_OK || !g.out) return phev_reply_store_error(rs);
    phev_reply_json(rs, status, g.out);
    if (status == 201) {
        char loc[128];
        snprintf(loc, sizeof loc, "%s/%s", k->collection, id_text);
        phev_add_header(rs, "Location", loc);
    }
}

/* Stores a validated body; replies 201 with the item and its Location. Takes body and info. */
static void create(phev_request *rq, phev_response *rs, const kind_info *k, const char *name,
                   json_t *body, json_t *info) {
    char *body_text = dump(body), *info_text = dump(info);
    phev_store *s = phev_store_thread();
    int64_t id = 0;
    char ids[PHEV_ID_MAX];
    int rc = body_text && info_text && s ? store_object_create(s, k->kind, rq->team_id, name,
                                                               body_text, info_text, &id, ids)
                                         : STORE_ERROR;
    free(body_text);
    free(info_text);
    if (rc != STORE_OK) return phev_reply_store_error(rs);
    reply_item(rq, rs, k, ids, 0, 201);
}

typedef struct {
    const kind_info *k;
    phev_page *page;
} list_ctx;

static void on_list(void *ctx, const store_object_row *r) {
    list_ctx *l = ctx;
    phev_page_add(l->page, r->public_id, item_json(l->k, r));
}

static void list(phev_request *rq, phev_response *rs, const kind_info *k, json_t *builtins) {
    phev_page p;
    if (phev_page_begin(rq, rs, k->id_kind, &p)) return json_decref(builtins);
    if (builtins && p.first) json_array_extend(p.items, builtins);
    json_decref(builtins);
    p.limit += (int)json_array_size(p.items); /* built-ins do not count against the page */
    list_ctx l = {k, &p};
    phev_store *s = phev_store_thread();
    if (!s || store_object_list(s, k->kind, rq->team_id, p.before, phev_page_fetch_limit(&p),
                                on_list, &l)) {
        json_decref(phev_page_end(&p));
        return phev_reply_store_error(rs);
    }
    phev_reply_json(rs, 200, phev_page_end(&p));
}

static void delete_item(phev_request *rq, phev_response *rs, const kind_info *k) {
    int64_t id = 0;
    const char *id_text = rq->params[0];
    phev_store *s = phev_store_thread();
    int rc = phev_resolve_id(s, k->id_kind, id_text, &id);
    if (rc == STORE_OK) rc = store_object_delete(s, k->kind, rq->team_id, id);
    if (rc == STORE_NOT_FOUND)
        return phev_reply_problem(rs, 404, NULL, "no %s '%s'", k->noun, id_text);
    if (rc == STORE_CONFLICT)
        return phev_reply_problem(rs, 409, NULL,
                                  "%s '%s' is used by a queued or running run; cancel or wait "
                                  "for it first",
                                  k->noun, id_text);
    if (rc != STORE_OK) return phev_reply_store_error(rs);
    phev_reply_empty(rs, 204);
}

/* ------------------------------------------------------------------------------------------ */
/* Vehicles                                                                                   */

/* The listed figures of a vehicle, its nominal pack energy the engine's (core/battery.h). */
static json_t *vehicle_info(const json_t *v, const phev_vehicle *veh) {
    json_t *o = json_object();
    const json_t *b = json_object_get(v, "battery"), *fc = json_object_get(v, "fuelcell");
    const json_t *dt = json_object_get(v, "drivetrain");
    json_object_set(o, "mass_kg", json_object_get(dt, "mass_kg"));
    json_object_set(o, "n_series", json_object_get(b, "n_series"));
    json_object_set(o, "n_parallel", json_object_get(b, "n_parallel"));
    json_object_set(o, "cell_capacity_ah", json_object_get(b, "cell_capacity_ah"));
    json_object_set(o, "fc_power_max_w", json_object_get(fc, "power_max_w"));
    json_object_set_new(o, "pack_kwh", json_real(phev_battery_energy_kwh(&veh->battery)));
    return o;
}

void phev_h_vehicle_create(phev_request *rq, phev_response *rs) {
    json_t *body = phev_body_json(rq, rs);
    if (!body) return;
    phev_vehicle v;
    phev_error err = {{0}, {0}};
    int rc = phev_vehicle_from_json(body, &v, &err);
    json_decref(body);
    if (rc) return phev_reply_invalid(rs, &err);
    json_t *full = phev_vehicle_to_json(&v);
    if (!full) return phev_reply_problem(rs, 500, NULL, "cannot encode the vehicle");
    create(rq, rs, &VEHICLES, v.name[0] ? v.name : "vehicle", full, vehicle_info(full, &v));
}

void phev_h_vehicle_list(phev_request *rq, phev_response *rs) {
    list(rq, rs, &VEHICLES, NULL);
}
void phev_h_vehicle_get(phev_request *rq, phev_response *rs) {
    reply_item(rq, rs, &VEHICLES, rq->params[0], 0, 200);
}
void phev_h_vehicle_delete(phev_request *rq, phev_response *rs) {
    delete_item(rq, rs, &VEHICLES);
}

/* ------------------------------------------------------------------------------------------ */
/* Prices                                                                                     */

/* ?name= for bodies whose schema has no name (price sets, CSV cycles). */
static int name_param(const phev_request *rq, phev_response *rs, const char *fallback,
                      char name[NAME_MAX_LEN + 1]) {
    const char *n = phev_query(rq, "name");
    if (!n) n = fallback;
    if (!*n || strlen(n) > NAME_MAX_LEN) {
        phev_reply_bad_param(rs, "name", "'name' must be 1 to %d characters", NAME_MAX_LEN);
        return -1;
    }
    snprintf(name, NAME_MAX_LEN + 1, "%s", n);
    return 0;
}

void phev_h_prices_create(phev_request *rq, phev_response *rs) {
    char name[NAME_MAX_LEN + 1];
    if (name_param(rq, rs, "prices", name)) return;
    json_t *body = phev_body_json(rq, rs);
    if (!body) return;
    phev_prices p;
    phev_error err = {{0}, {0}};
    int rc = phev_prices_from_json(body, &p, &err);
    json_decref(body);
    if (rc) return phev_reply_invalid(rs, &err);
    json_t *full = phev_prices_to_json(&p);
    create(rq, rs, &PRICES, name, full, json_deep_copy(full));
}

void phev_h_prices_list(phev_request *rq, phev_response *rs) {
    list(rq, rs, &PRICES, NULL);
}
void phev_h_prices_get(phev_request *rq, phev_response *rs) {
    reply_item(rq, rs, &PRICES, rq->params[0], 0, 200);
}
void phev_h_prices_delete(phev_request *rq, phev_response *rs) {
    delete_item(rq, rs, &PRICES);
}

/* ------------------------------------------------------------------------------------------ */
/* Cycles                                                                                     */

/* The stored form of an upload: the JSON body itself, or the CSV text under its name. */
static json_t *upload_form(phev_request *rq, phev_response *rs) {
    if (!strcmp(rq->content_type, "text/csv")) {
        char name[NAME_MAX_LEN + 1];
        if (name_param(rq, rs, "upload", name)) return NULL;
        if (strlen(rq->body) != rq->body_len) {
            phev_reply_problem(rs, 400, NULL, "the CSV text contains a NUL byte");
            return NULL;
        }
        json_t *o = json_object();
        json_object_set_new(o, "name", json_string(name));
        json_object_set_new(o, "csv", json_string(rq->body));
        if (!json_object_get(o, "csv")) {
            json_decref(o);
            phev_reply_problem(rs, 400, NULL, "the CSV text is not valid UTF-8");
            return NULL;
        }
        return o;
    }
    json_t *j = phev_body_json(rq, rs);
    phev_error err = {{0}, {0}};
    if (j && json_is_object(j) && (json_object_get(j, "builtin") || json_object_get(j, "csv"))) {
        phev_fail(&err, json_object_get(j, "builtin") ? "/builtin" : "/csv",
                  "unknown field (upload {name, speed_kmh}, or send text/csv)");
        json_decref(j);
        phev_reply_invalid(rs, &err);
        return NULL;
    }
    return j;
}

void phev_h_cycle_create(phev_request *rq, phev_response *rs) {
    json_t *form = upload_form(rq, rs);
    if (!form) return;
    phev_cycle c;
    phev_error err = {{0}, {0}};
    if (phev_cycle_from_json(form, "", &c, &err)) {
        json_decref(form);
        return phev_reply_invalid(rs, &err);
    }
    json_t *info = phev_cycle_info_json(&c);
    char name[PHEV_CYCLE_NAME_MAX];
    snprintf(name, sizeof name, "%s", c.name);
    phev_cycle_free(&c);
    create(rq, rs, &CYCLES, name, form, info);
}

static int is_builtin(const char *name) {
    for (const char *const *n = phev_cycle_builtin_names(); *n; n++)
        if (!strcmp(*n, name)) return 1;
    return 0;
}

static json_t *builtin_json(const char *name, int samples) {
    phev_cycle c;
    phev_error err;
    if (phev_cycle_builtin(name, &c, &err)) return NULL;
    json_t *o = json_object();
    json_object_set_new(o, "id", json_string(name));
    json_object_set_new(o, "builtin", json_true());
    json_object_update_new(o, phev_cycle_info_json(&c));
    json_object_set_new(o, "description", json_string(phev_cycle_builtin_description(name)));
    if (samples >= 0) json_object_set_new(o, "pauses", phev_cycle_pauses_json(&c));
    if (samples > 0) json_object_set_new(o, "speed_kmh", phev_cycle_speeds_json(&c));
    phev_cycle_free(&c);
    return o;
}

void phev_h_cycle_list(phev_request *rq, phev_response *rs) {
    json_t *b = json_array();
    for (const char *const *n = phev_cycle_builtin_names(); *n; n++)
        json_array_append_new(b, builtin_json(*n, -1));
    list(rq, rs, &CYCLES, b);
}

void phev_h_cycle_get(phev_request *rq, phev_response *rs) {
    int samples = 0;
    if (phev_query_bool(rq, rs, "samples", &samples)) return;
    const char *id = rq->params[0];
    if (is_builtin(id)) return phev_reply_json(rs, 200, builtin_json(id, samples));
    reply_item(rq, rs, &CYCLES, id, samples, 200);
}

void phev_h_cycle_delete(phev_request *rq, phev_response *rs) {
    if (is_builtin(rq->params[0]))
        return phev_reply_problem(rs, 409, NULL, "'%s' is a built-in cycle and cannot be deleted",
                                  rq->params[0]);
    delete_item(rq, rs, &CYCLES);
}
