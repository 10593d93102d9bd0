#include "resolve.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "bank_cache.h"
#include "bank_json.h"
#include "cycle_json.h"
#include "http.h"
#include "vehicle_json.h"

void phev_resolved_free(phev_resolved *r) {
    json_decref(r->json);
    memset(r, 0, sizeof *r);
}

int phev_resolve_id(phev_store *s, phev_id_kind kind, const char *text, int64_t *id) {
    if (!text || !phev_id_valid(text, kind)) return STORE_NOT_FOUND;
    return s ? store_id_lookup(s, kind, text, id) : STORE_ERROR;
}

/* Errors inside an inline object are named below the reference: "/vehicle" + "/battery/...". */
static void prefix_pointer(phev_error *err, const char *ptr) {
    char buf[sizeof err->field];
    snprintf(buf, sizeof buf, "%s%s", ptr, err->field[0] == '/' ? err->field : "");
    memcpy(err->field, buf, sizeof buf);
}

typedef struct {
    json_t *body;
    char name[80];
} body_ctx;

static void on_object(void *ctx, const store_object_row *r) {
    body_ctx *b = ctx;
    b->body = r->body ? json_loads(r->body, 0, NULL) : NULL;
    snprintf(b->name, sizeof b->name, "%s", r->name);
}

/* A stored vehicle, price set or cycle of the team by id text. */
static int stored(phev_store *s, int64_t team, store_kind kind, phev_id_kind idk, const char *text,
                  const char *ptr, const char *noun, phev_resolved *out, phev_problem *pb) {
    int64_t id = 0;
    body_ctx b = {NULL, ""};
    int rc = phev_resolve_id(s, idk, text, &id);
    if (rc == STORE_OK) rc = store_object_get(s, kind, team, id, 1, on_object, &b);
    if (rc == STORE_NOT_FOUND)
        return phev_problem_set(pb, 422, ptr, "your team has no %s '%s'", noun, text);
    if (rc != STORE_OK || !b.body) {
        json_decref(b.body);
        return phev_problem_set(pb, 503, ptr, "%s", ""); /* empty: the store's message is given */
    }
    out->json = b.body;
    out->id = id;
    snprintf(out->label, sizeof out->label, "%s", text);
    return 0;
}

static const char *text_of(const json_t *ref) {
    return json_string_value(ref);
}

int phev_resolve_vehicle(phev_store *s, int64_t team, const json_t *ref, const char *ptr,
                         phev_resolved *out, const char **price_set, phev_problem *pb) {
    phev_error *err = &pb->err;
    memset(out, 0, sizeof *out);
    *price_set = "default";
    phev_vehicle v;
    if (!ref) return phev_problem_set(pb, 422, ptr, "missing field '%s'", ptr + 1);
    if (json_is_string(ref) && phev_id_looks_like(text_of(ref), PHEV_ID_VEHICLE))
        return stored(s, team, STORE_VEHICLES, PHEV_ID_VEHICLE, text_of(ref), ptr, "vehicle", out,
                      pb);
    pb->status = 422;
    if (json_is_string(ref)) {
        if (phev_vehicle_preset(text_of(ref), &v, err)) {
            snprintf(err->field, sizeof err->field, "%s", ptr);
            return -1;
        }
        *price_set = phev_vehicle_preset_prices(text_of(ref));
        snprintf(out->label, sizeof out->label, "%s", text_of(ref));
    } else if (json_is_object(ref)) {
        if (phev_vehicle_from_json(ref, &v, err)) return prefix_pointer(err, ptr), -1;
        snprintf(out->label, sizeof out->label, "inline");
    } else {
        return phev_problem_set(pb, 422, ptr,
                                "must be a preset name, a vehicle id or a vehicle object");
    }
    out->json = phev_vehicle_to_json(&v);
    return out->json ? 0 : phev_problem_set(pb, 500, ptr, "cannot encode the vehicle");
}

int phev_resolve_prices(phev_store *s, int64_t team, const json_t *ref, const char *ptr,
                        const char *default_set, phev_resolved *out, phev_problem *pb) {
    phev_error *err = &pb->err;
    memset(out, 0, sizeof *out);
    if (ref && json_is_string(ref) && phev_id_looks_like(text_of(ref), PHEV_ID_PRICES))
        return stored(s, team, STORE_PRICES, PHEV_ID_PRICES, text_of(ref), ptr, "price set", out,
                      pb);
    pb->status = 422;
    phev_prices p = phev_prices_default();
    const char *name = ref ? text_of(ref) : default_set;
    if (name) {
        /* only the two preset names here: phev_prices_load would also read files and specs */
        if (strcmp(name, "default") && strcmp(name, "paper1"))
            return phev_problem_set(pb, 422, ptr,
                                    "unknown price set '%s' (default, paper1, or prc_N)", name);
        if (phev_prices_load(name, &p, err)) return prefix_pointer(err, ptr), -1;
        snprintf(out->label, sizeof out->label, "%s", name);
    } else if (json_is_object(ref)) {
        if (phev_prices_from_json(ref, &p, err)) return prefix_pointer(err, ptr), -1;
        snprintf(out->label, sizeof out->label, "inline");
    } else {
        return phev_problem_set(pb, 422, ptr, "must be a preset name, a price-set id or an object");
    }
    out->json = phev_prices_to_json(&p);
    return out->json ? 0 : phev_problem_set(pb, 500, ptr, "cannot encode the prices");
}

int phev_resolve_cycle(phev_store *s, int64_t team, const json_t *ref, const char *ptr,
                       phev_resolved *out, phev_problem *pb) {
    phev_error *err = &pb->err;
    memset(out, 0, sizeof *out);
    if (json_is_string(ref) && phev_id_looks_like(text_of(ref), PHEV_ID_CYCLE))
        return stored(s, team, STORE_CYCLES, PHEV_ID_CYCLE, text_of(ref), ptr, "cycle", out, pb);
    pb->status = 422;
    phev_cycle c;
    if (json_is_string(ref)) {
        if (phev_cycle_builtin(text_of(ref), &c, err)) {
            snprintf(err->field, sizeof err->field, "%s", ptr);
            return -1;
        }
        phev_cycle_free(&c);
        out->json = json_pack("{ss}", "builtin", text_of(ref));
        snprintf(out->label, sizeof out->label, "%s", text_of(ref));
        return 0;
    }
    if (!json_is_object(ref) || json_object_get(ref, "builtin") || json_object_get(ref, "csv"))
        return phev_problem_set(
            pb, 422, ptr, "must be a built-in name, an uploaded cycle id or {name, speed_kmh}");
    if (phev_cycle_from_json(ref, ptr, &c, err)) return -1;
    phev_cycle_free(&c);
    out->json = json_deep_copy(ref);
    snprintf(out->label, sizeof out->label, "inline");
    return 0;
}

typedef struct {
    json_t *body;
    phev_job_status status;
} bank_ctx;

static void on_bank(void *ctx, const store_bank_row *r) {
    bank_ctx *b = ctx;
    b->body = r->body ? json_loads(r->body, 0, NULL) : NULL;
    b->status = r->status;
}

int phev_resolve_bank_id(phev_store *s, int64_t team, const char *text, int64_t *id, json_t **body,
                         phev_job_status *status) {
    bank_ctx b = {NULL, PHEV_STATUS_QUEUED};
    int rc = phev_resolve_id(s, PHEV_ID_BANK, text, id);
    if (rc == STORE_OK) rc = store_bank_get(s, team, *id, 1, on_bank, &b);
    *body = b.body;
    *status = b.status;
    return rc;
}

static int known_preset(const char *name) {
    for (const char *const *n = phev_bank_preset_names(); *n; n++)
        if (!strcmp(*n, name)) return 1;
    return 0;
}

int phev_resolve_bank(phev_store *s, int64_t team, const json_t *ref, const char *ptr,
                      phev_resolved *out, phev_problem *pb) {
    phev_error *err = &pb->err;
    memset(out, 0, sizeof *out);
    pb->status = 422;
    if (!json_is_string(ref))
        return phev_problem_set(pb, 422, ptr, "must be a preset name or a bank id");
    const char *text = text_of(ref);
    snprintf(out->label, sizeof out->label, "%s", text);
    if (!phev_id_looks_like(text, PHEV_ID_BANK)) {
        /* a preset not generated yet is generated here, once (0.3 s for hwfet-161): heavy work
         * on the HTTP thread, so it waits for a place among those */
        const phev_bank *b = phev_bank_cache_preset_find(text);
        int gated = !b && known_preset(text);
        if (gated && phev_heavy_try())
            return phev_problem_set(
                pb, 503, ptr, "the server is busy generating banks; retry shortly (preset '%s')",
                text);
        if (!b) b = phev_bank_cache_preset(text, err);
        if (gated) phev_heavy_end();
        if (!b) return snprintf(err->field, sizeof err->field, "%s", ptr), -1;
        out->json = phev_bank_to_json(b);
        phev_bank_cache_release(b);
    } else {
        int64_t id = 0;
        json_t *body;
        phev_job_status status;
        int rc = phev_resolve_bank_id(s, team, text, &id, &body, &status);
        if (rc == STORE_NOT_FOUND)
            return phev_problem_set(pb, 422, ptr, "your team has no bank '%s'", text);
        if (rc != STORE_OK) return json_decref(body), phev_problem_set(pb, 503, ptr, "%s", "");
        if (!body)
            return phev_problem_set(pb, 409, ptr, "bank '%s' is %s, not done", text,
                                    phev_status_name(status));
        out->json = body;
        out->id = id;
    }
    if (!out->json) return phev_problem_set(pb, 500, ptr, "cannot encode the bank");
    json_object_del(out->json, "stats"); /* regenerated from the definition when used */
    return 0;
}
