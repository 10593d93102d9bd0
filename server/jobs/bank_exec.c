/* Generating a claimed bank on a worker (bank_exec.h). */
#include "bank_exec.h"

#include <jansson.h>
#include <string.h>

#include "bank_json.h"
#include "bank_params_json.h"
#include "cycle_json.h"

static int generate(const json_t *params, const phev_cancel *cancel, phev_bank *out,
                    phev_error *err) {
    phev_bank_params p;
    phev_bank_params_default(&p);
    static const char *const extra[] = {"name", "seed_cycle", NULL};
    if (phev_bank_params_from_json(params, extra, &p, err)) return -1;
    phev_cycle seed;
    if (phev_cycle_from_json(json_object_get(params, "seed_cycle"), "/seed_cycle", &seed, err))
        return -1;
    p.seed_cycle = seed;
    int rc = phev_bank_generate_until(&p, cancel, out, err);
    phev_cycle_free(&seed);
    return rc;
}

typedef struct {
    int64_t id;
    phev_job_status status;
    const char *body, *error;
} bank_end;

static int write_bank_end(phev_store *s, const void *arg) {
    const bank_end *e = arg;
    return store_bank_finish(s, e->id, e->status, e->body, e->error);
}

phev_exec_outcome phev_bank_exec(phev_store *s, const store_job *job,
                                 const phev_exec_control *ctl) {
    phev_error err = {{0}, {0}};
    json_error_t jerr;
    json_t *p = json_loads(job->bank_params, JSON_REJECT_DUPLICATES, &jerr);
    phev_cancel cancel = {phev_exec_halted, (void *)ctl};
    phev_bank b;
    char *body = NULL, msg[600] = "";
    phev_exec_outcome out = PHEV_EXEC_FAILED;
    if (job->bank_cancelled)
        out = PHEV_EXEC_CANCELLED;
    else if (!p)
        phev_fail(&err, "/", "unreadable bank parameters: %s", jerr.text);
    else if (!generate(p, &cancel, &b, &err)) {
        body = phev_exec_dump(phev_bank_to_json(&b));
        phev_bank_free(&b);
        out = body ? PHEV_EXEC_DONE : PHEV_EXEC_FAILED;
        if (!body) phev_fail(&err, "/", "out of memory");
    } else if (!strcmp(err.field, PHEV_CANCELLED_FIELD)) {
        out = atomic_load(ctl->cancel) ? PHEV_EXEC_CANCELLED : PHEV_EXEC_REQUEUED;
    }
    phev_exec_error_text(&err, msg, sizeof msg);
    bank_end e = {job->bank_id, phev_exec_status(out), body, msg};
    int rc = phev_exec_write(s, ctl, PHEV_JOB_BANK, job->bank_id, write_bank_end, &e);
    free(body);
    json_decref(p);
    return phev_exec_outcome_of(rc, out);
}
