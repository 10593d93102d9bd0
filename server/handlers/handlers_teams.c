#include "handlers_teams.h"

#include <ctype.h>
#include <string.h>

#include "auth.h"
#include "ids.h"
#include "json_read.h"
#include "listing.h"
#include "store.h"

static json_t *team_json(const store_team_row *r) {
    json_t *o = json_object();
    json_object_set_new(o, "id", json_string(r->public_id));
    json_object_set_new(o, "name", json_string(r->name));
    json_object_set_new(o, "created_at", json_string(r->created_at));
    return o;
}

/* Team names appear in URLs, logs and tables: letters, digits, '-', '_', '.'. */
static int valid_name(const char *s) {
    for (; *s; s++)
        if (!isalnum((unsigned char)*s) && *s != '-' && *s != '_' && *s != '.') return 0;
    return 1;
}

static const char *const create_keys[] = {"name", NULL};

void phev_h_team_create(phev_request *rq, phev_response *rs) {
    json_t *body = phev_body_json(rq, rs);
    if (!body) return;
    phev_error err = {{0}, {0}};
    char name[PHEV_TEAM_NAME_MAX + 1];
    const json_t *n = json_object_get(body, "name");
    if (phev_jread_object(body, "", &err) || phev_jread_known_keys(body, "", create_keys, &err) ||
        (!n && phev_fail(&err, "/name", "missing field 'name'")) ||
        phev_jread_string(n, "/name", 1, PHEV_TEAM_NAME_MAX, name, &err) ||
        (!valid_name(name) &&
         phev_fail(&err, "/name", "only letters, digits, '-', '_' and '.' are allowed"))) {
        json_decref(body);
        return phev_reply_invalid(rs, &err);
    }
    json_decref(body);
    phev_store *s = phev_store_thread();
    char token[PHEV_TOKEN_MAX], ids[PHEV_ID_MAX];
    int64_t id;
    int rc = s ? phev_auth_new_team(s, name, token, &id, ids) : STORE_ERROR;
    if (rc == STORE_CONFLICT)
        return phev_reply_problem(rs, 409, "/name", "a team named '%s' exists", name);
    if (rc != STORE_OK) return phev_reply_store_error(rs);
    json_t *o = json_object();
    json_object_set_new(o, "id", json_string(ids));
    json_object_set_new(o, "name", json_string(name));
    json_object_set_new(o, "token", json_string(token));
    phev_reply_json(rs, 201, o);
    phev_add_header(rs, "Location", "/api/v1/team");
}

static void on_team_page(void *ctx, const store_team_row *r) {
    phev_page_add(ctx, r->public_id, team_json(r));
}

void phev_h_team_list(phev_request *rq, phev_response *rs) {
    phev_page p;
    if (phev_page_begin(rq, rs, PHEV_ID_TEAM, &p)) return;
    phev_store *s = phev_store_thread();
    if (!s || store_team_list(s, p.before, phev_page_fetch_limit(&p), on_team_page, &p)) {
        json_decref(phev_page_end(&p));
        return phev_reply_store_error(rs);
    }
    phev_reply_json(rs, 200, phev_page_end(&p));
}

static void on_team(void *ctx, const store_team_row *r) {
    *(json_t **)ctx = team_json(r);
}

void phev_h_team_self(phev_request *rq, phev_response *rs) {
    phev_store *s = phev_store_thread();
    json_t *o = NULL;
    if (!s || store_team_get(s, rq->team_id, on_team, &o) != STORE_OK || !o)
        return phev_reply_store_error(rs);
    phev_reply_json(rs, 200, o);
}
