#include "slurm.h"

#include <errno.h>
#include <fcntl.h>
#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <time.h>
#include <unistd.h>

#include "command.h"
#include "day_json.h"
#include "json_read.h"

#define MAX_ARGS (24 + PHEV_SLURM_MAX_EXTRA)

static const char *const state_names[] = {"unsubmitted", "pending", "running",
                                          "done",        "retry",   "failed"};

const char *phev_task_state_name(phev_task_state s) {
    return state_names[s];
}

struct phev_slurm_watch {
    const phev_spool_job *job;
    phev_slurm_config cfg;
    int lock_fd;
    phev_slurm_task *tasks;
    int resubmissions;
    json_t *submissions; /* [{"job_id", "array", "stage", "after", "at"}] */
    json_t *failures;    /* every attempt that ended without a result */
    char failure[2048];  /* the job's failure, once a task is out of attempts */
    json_t *config;      /* the sbatch options of the first submission, which cfg points into */
};

static double unix_now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

static double timeout_of(const phev_slurm_config *c) {
    return c->command_timeout_s > 0 ? c->command_timeout_s : 60.0;
}

/* ------------------------------------------------------------------------------------------ */
/* Options                                                                                    */

int phev_slurm_check_name(const char *val, const char *opt, phev_error *err) {
    size_t n = val ? strlen(val) : 0;
    if (n < 1 || n > 64 ||
        strspn(val, "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_.,-") != n)
        return phev_fail(err, opt,
                         "must be 1 to 64 letters, digits or '_', '.', ',', '-', got '%s'",
                         val ? val : "");
    return 0;
}

int phev_slurm_parse_extra(char *buf, phev_slurm_config *cfg, phev_error *err) {
    static const char *const own[] = {
        "--array",    "-a",      "--output",     "-o",         "--error",
        "-e",         "--chdir", "-D",           "--parsable", "--wrap",
        "--job-name", "-J",      "--dependency", "-d",         "--kill-on-invalid-dep",
        NULL};
    cfg->n_extra = 0;
    for (char *save = NULL, *w = strtok_r(buf, " \t", &save); w; w = strtok_r(NULL, " \t", &save)) {
        if (cfg->n_extra == PHEV_SLURM_MAX_EXTRA)
            return phev_fail(err, "--slurm-extra", "at most %d words", PHEV_SLURM_MAX_EXTRA);
        for (const char *const *o = own; *o; o++) {
            size_t n = strlen(*o);
            if (!strncmp(w, *o, n) && (w[n] == '\0' || w[n] == '=' || (o[0][1] != '-' && w[n])))
                return phev_fail(err, "--slurm-extra",
                                 "'%s': phevlife sets %s itself (the spool's array, files and "
                                 "dependencies)",
                                 w, *o);
        }
        for (const char *c = w; *c; c++)
            if ((unsigned char)*c < 0x20)
                return phev_fail(err, "--slurm-extra", "control character in '%s'", w);
        cfg->extra[cfg->n_extra++] = w;
    }
    return 0;
}

/* ------------------------------------------------------------------------------------------ */
/* The record (DIR/slurm.json)                                                                */

static int save_record(phev_slurm_watch *w, phev_error *err) {
    json_t *o = json_object(), *tasks = json_array();
    json_object_set_new(o, "format", json_string(PHEV_SLURM_RECORD_FORMAT));
    json_object_set_new(o, "job", json_string(w->job->id));
    for (int t = 0; t < w->job->layout.n_tasks; t++) {
        const phev_slurm_task *k = &w->tasks[t];
        json_t *e = json_object();
        json_object_set_new(e, "state", json_string(state_names[k->state]));
        json_object_set_new(e, "attempts", json_integer(k->attempts));
        json_object_set_new(e, "job", json_string(k->job));
        json_object_set_new(e, "slurm", json_string(k->slurm));
        json_array_append_new(tasks, e);
    }
    json_object_set_new(o, "tasks", tasks);
    json_object_set_new(o, "resubmissions", json_integer(w->resubmissions));
    json_object_set(o, "submissions", w->submissions);
    json_object_set(o, "failures", w->failures);
    json_object_set_new(o, "failure", w->failure[0] ? json_string(w->failure) : json_null());
    json_object_set(o, "config", w->config);
    int rc = phev_spool_write_json(w->job->dir, "slurm.json", o, "/slurm", err);
    json_decref(o);
    return rc;
}

static json_t *config_json(const phev_slurm_config *c) {
    json_t *o = json_object(), *extra = json_array();
    for (int i = 0; i < c->n_extra; i++) json_array_append_new(extra, json_string(c->extra[i]));
    json_object_set_new(o, "partition", c->partition ? json_string(c->partition) : json_null());
    json_object_set_new(o, "account", c->account ? json_string(c->account) : json_null());
    json_object_set_new(o, "extra", extra);
    json_object_set_new(o, "cpus_per_task", json_integer(c->cpus_per_task));
    json_object_set_new(o, "binary", json_string(c->binary ? c->binary : ""));
    return o;
}

/* The sbatch options recorded at the first submission, for every resubmission. */
static int use_config(phev_slurm_watch *w, const json_t *c) {
    const json_t *extra = json_object_get(c, "extra");
    const char *binary = json_string_value(json_object_get(c, "binary"));
    if (!json_is_array(extra) || json_array_size(extra) > PHEV_SLURM_MAX_EXTRA || !binary ||
        !json_is_integer(json_object_get(c, "cpus_per_task")))
        return -1;
    w->cfg.partition = json_string_value(json_object_get(c, "partition"));
    w->cfg.account = json_string_value(json_object_get(c, "account"));
    w->cfg.n_extra = 0;
    for (size_t i = 0; i < json_array_size(extra); i++) {
        const char *e = json_string_value(json_array_get(extra, i));
        if (!e) return -1;
        w->cfg.extra[w->cfg.n_extra++] = e;
    }
    w->cfg.cpus_per_task = (int)json_integer_value(json_object_get(c, "cpus_per_task"));
    w->cfg.binary = binary;
    return 0;
}

static int read_task_entry(const json_t *e, phev_slurm_task *k) {
    const char *state = json_string_value(json_object_get(e, "state"));
    const char *job = json_string_value(json_object_get(e, "job"));
    const char *slurm = json_string_value(json_object_get(e, "slurm"));
    const json_t *att = json_object_get(e, "attempts");
    if (!state || !job || !slurm || !json_is_integer(att)) return -1;
    int found = -1;
    for (int s = 0; s <= PHEV_TASK_FAILED; s++)
        if (!strcmp(state, state_names[s])) found = s;
    if (found < 0) return -1;
    k->state = (phev_task_state)found;
    k->attempts = (int)json_integer_value(att);
    snprintf(k->job, sizeof k->job, "%s", job);
    snprintf(k->slurm, sizeof k->slurm, "%s", slurm);
    return 0;
}

/* 0 read (or none there yet), -1 a record that is not this spool's. */
static int load_record(phev_slurm_watch *w, phev_error *err) {
    char path[PHEV_SPOOL_PATH_MAX + 16];
    snprintf(path, sizeof path, "%s/slurm.json", w->job->dir);
    if (access(path, F_OK) != 0) return 0;
    json_error_t jerr;
    json_t *o = json_load_file(path, JSON_REJECT_DUPLICATES, &jerr);
    if (!o) return phev_fail(err, "slurm.json", "cannot read '%s': %s", path, jerr.text);
    const char *format = json_string_value(json_object_get(o, "format"));
    const char *id = json_string_value(json_object_get(o, "job"));
    const json_t *tasks = json_object_get(o, "tasks");
    int rc = 0;
    if (!format || strcmp(format, PHEV_SLURM_RECORD_FORMAT) || !id || strcmp(id, w->job->id) ||
        !json_is_array(tasks) || json_array_size(tasks) != (size_t)w->job->layout.n_tasks)
        rc = phev_fail(err, "slurm.json", "'%s' is not the record of this spool's job", path);
    for (size_t t = 0; !rc && t < json_array_size(tasks); t++)
        if (read_task_entry(json_array_get(tasks, t), &w->tasks[t]))
            rc = phev_fail(err, "slurm.json", "task %zu's entry is unreadable", t);
    if (!rc) {
        const json_t *s = json_object_get(o, "submissions"), *f = json_object_get(o, "failures");
        const char *failure = json_string_value(json_object_get(o, "failure"));
        if (json_is_array(s)) json_array_extend(w->submissions, (json_t *)s);
        if (json_is_array(f)) json_array_extend(w->failures, (json_t *)f);
        w->resubmissions = (int)json_integer_value(json_object_get(o, "resubmissions"));
        if (failure) snprintf(w->failure, sizeof w->failure, "%s", failure);
        const json_t *c = json_object_get(o, "config");
        if (json_is_object(c)) {
            json_decref(w->config);
            w->config = json_deep_copy(c);
            if (!w->config || use_config(w, w->config))
                rc = phev_fail(err, "slurm.json", "its sbatch options are unreadable");
        }
    }
    json_decref(o);
    return rc;
}

int phev_slurm_open(const phev_spool_job *job, const phev_slurm_config *cfg, phev_slurm_watch **out,
                    phev_error *err) {
    *out = NULL;
    phev_slurm_watch *w = calloc(1, sizeof *w);
    if (!w) return phev_fail(err, "/slurm", "out of memory");
    w->job = job;
    w->cfg = *cfg;
    w->lock_fd = -1;
    w->tasks = calloc((size_t)job->layout.n_tasks, sizeof *w->tasks);
    w->submissions = json_array();
    w->failures = json_array();
    w->config = config_json(cfg);
    if (!w->tasks || !w->submissions || !w->failures || !w->config) {
        phev_slurm_close(w);
        return phev_fail(err, "/slurm", "out of memory");
    }
    char lock[PHEV_SPOOL_PATH_MAX + 16];
    snprintf(lock, sizeof lock, "%s/slurm.lock", job->dir);
    w->lock_fd = open(lock, O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (w->lock_fd < 0 || flock(w->lock_fd, LOCK_EX | LOCK_NB) != 0) {
        int e = errno;
        phev_slurm_close(w);
        return phev_fail(err, "/slurm", "cannot lock '%s': %s", lock,
                         e == EWOULDBLOCK ? "another watcher (phevlife or the server) is watching "
                                            "this spool"
                                          : strerror(e));
    }
    if (load_record(w, err)) {
        phev_slurm_close(w);
        return -1;
    }
    *out = w;
    return 0;
}

void phev_slurm_close(phev_slurm_watch *w) {
    if (!w) return;
    if (w->lock_fd >= 0) close(w->lock_fd); /* releases the lock */
    free(w->tasks);
    json_decref(w->submissions);
    json_decref(w->failures);
    json_decref(w->config);
    free(w);
}

const phev_slurm_task *phev_slurm_task_states(const phev_slurm_watch *w, int *n) {
    *n = w->job->layout.n_tasks;
    return w->tasks;
}

const char *phev_slurm_failure(const phev_slurm_watch *w) {
    return w->failure[0] ? w->failure : NULL;
}

/* ------------------------------------------------------------------------------------------ */
/* Submitting                                                                                 */

/* 'text' with every ' closed, escaped and reopened, for /bin/sh. */
static int shell_quote(const char *text, char *out, size_t size) {
    size_t n = 0;
    if (size < 3) return -1;
    out[n++] = '\'';
    for (const char *c = text; *c; c++) {
        const char *piece = *c == '\'' ? "'\\''" : NULL;
        size_t len = piece ? 4 : 1;
        if (n + len + 2 > size) return -1;
        if (piece)
            memcpy(out + n, piece, len);
        else
            out[n] = *c;
        n += len;
    }
    out[n++] = '\'';
    out[n] = '\0';
    return 0;
}

int phev_slurm_write_script(const phev_spool_job *job, const phev_slurm_config *cfg,
                            phev_error *err) {
    char bin[PHEV_SPOOL_PATH_MAX * 2], dir[PHEV_SPOOL_PATH_MAX * 2], text[PHEV_SPOOL_PATH_MAX * 5];
    if (!cfg->binary || cfg->binary[0] != '/')
        return phev_fail(err, "/slurm", "the task binary must be an absolute path");
    if (shell_quote(cfg->binary, bin, sizeof bin) || shell_quote(job->dir, dir, sizeof dir))
        return phev_fail(err, "/slurm", "path too long for the batch script");
    int n = snprintf(text, sizeof text,
                     "#!/bin/sh\n"
                     "# One array task of a phevlife spool (docs/slurm.md): its index is\n"
                     "# SLURM_ARRAY_TASK_ID; it writes results/task-NNNNNN.json.\n"
                     "exec %s task --spool %s\n",
                     bin, dir);
    return phev_spool_write_file(job->dir, "task.sh", text, (size_t)n, "/slurm", err);
}

/* The sbatch argv of one array; strings in `store` (freed by the caller). */
typedef struct {
    char *argv[MAX_ARGS];
    int argc;
    char *owned[16];
    int n_owned;
} argv_list;

static void argv_add(argv_list *a, const char *s) {
    if (a->argc < MAX_ARGS - 1) a->argv[a->argc++] = (char *)s;
    a->argv[a->argc] = NULL;
}

static void argv_addf(argv_list *a, const char *fmt, const char *value) {
    size_t n = strlen(fmt) + strlen(value) + 1;
    char *s = malloc(n);
    if (!s || a->n_owned == 16) {
        free(s);
        return;
    }
    snprintf(s, n, fmt, value);
    a->owned[a->n_owned++] = s;
    argv_add(a, s);
}

static void argv_free(argv_list *a) {
    for (int i = 0; i < a->n_owned; i++) free(a->owned[i]);
    a->n_owned = 0;
}

static void sbatch_argv(const phev_spool_job *job, const phev_slurm_config *cfg, const char *array,
                        const char *after, argv_list *a) {
    memset(a, 0, sizeof *a);
    char name[64], cpus[16];
    snprintf(name, sizeof name, "phevlife-%.8s", job->id);
    snprintf(cpus, sizeof cpus, "%d", cfg->cpus_per_task > 0 ? cfg->cpus_per_task : 1);
    argv_add(a, "sbatch");
    argv_add(a, "--parsable");
    argv_addf(a, "--job-name=%s", name);
    argv_addf(a, "--array=%s", array);
    argv_addf(a, "--chdir=%s", job->dir);
    argv_addf(a, "--output=%s/logs/%%A_%%a.out", job->dir);
    argv_addf(a, "--error=%s/logs/%%A_%%a.err", job->dir);
    argv_addf(a, "--cpus-per-task=%s", cpus);
    if (cfg->partition) argv_addf(a, "--partition=%s", cfg->partition);
    if (cfg->account) argv_addf(a, "--account=%s", cfg->account);
    if (after) {
        argv_addf(a, "--dependency=afterok:%s", after);
        argv_add(a, "--kill-on-invalid-dep=yes");
    }
    for (int i = 0; i < cfg->n_extra; i++) argv_add(a, cfg->extra[i]);
    argv_addf(a, "%s/task.sh", job->dir);
}

/* "12" from "12" or "12;cluster". */
static int parse_job_id(const char *out, char id[32]) {
    size_t n = strspn(out, "0123456789");
    if (n == 0 || n >= 32 || (out[n] && out[n] != ';' && out[n] != '\n')) return -1;
    memcpy(id, out, n);
    id[n] = '\0';
    return 0;
}

static int submit_array(phev_slurm_watch *w, const int *tasks, int n, int stage, const char *after,
                        char job_id[32], phev_error *err) {
    size_t cap = (size_t)n * 14 + 16;
    char *array = malloc(cap);
    if (!array) return phev_fail(err, "/slurm", "out of memory");
    phev_task_list_format(tasks, n, array, cap);
    argv_list a;
    sbatch_argv(w->job, &w->cfg, array, after, &a);
    phev_command_result r;
    int rc = phev_command_run(a.argv, timeout_of(&w->cfg), &r, err);
    if (!rc && (r.status != 0 || r.timed_out || r.signal))
        rc = phev_command_fail(err, "sbatch", a.argv, &r, timeout_of(&w->cfg));
    else if (!rc && parse_job_id(r.out, job_id))
        rc = phev_fail(err, "sbatch", "sbatch printed no job id but '%.80s'", r.out);
    if (!rc) {
        for (int i = 0; i < n; i++) {
            phev_slurm_task *k = &w->tasks[tasks[i]];
            if (k->attempts > 0) w->resubmissions++;
            k->attempts++;
            k->state = PHEV_TASK_PENDING;
            snprintf(k->job, sizeof k->job, "%s", job_id);
            snprintf(k->slurm, sizeof k->slurm, "PENDING");
        }
        json_t *s = json_object();
        json_object_set_new(s, "job_id", json_string(job_id));
        json_object_set_new(s, "array", json_string(array));
        json_object_set_new(s, "stage", json_integer(stage));
        json_object_set_new(s, "after", after ? json_string(after) : json_null());
        json_object_set_new(s, "at", json_real(unix_now()));
        json_array_append_new(w->submissions, s);
    }
    if (rc == 0 || r.out) phev_command_free(&r);
    argv_free(&a);
    free(array);
    return rc;
}

static int active(const phev_slurm_task *k) {
    return k->state == PHEV_TASK_PENDING || k->state == PHEV_TASK_RUNNING;
}

/* The distinct arrays of the pending or running tasks in [first, last], joined by sep ("" when
 * none); malloc'd, NULL when out of memory. */
static char *active_jobs(const phev_slurm_watch *w, int first, int last, char sep) {
    size_t cap = 64, used = 0;
    char *out = malloc(cap);
    if (!out) return NULL;
    out[0] = '\0';
    for (int t = first; t <= last; t++) {
        const phev_slurm_task *k = &w->tasks[t];
        if (!active(k)) continue;
        int seen = 0;
        for (int u = first; u < t && !seen; u++)
            seen = active(&w->tasks[u]) && !strcmp(w->tasks[u].job, k->job);
        if (seen) continue;
        if (used + strlen(k->job) + 2 > cap) {
            char *grown = realloc(out, cap *= 2);
            if (!grown) {
                free(out);
                return NULL;
            }
            out = grown;
        }
        if (used) out[used++] = sep;
        used += (size_t)snprintf(out + used, cap - used, "%s", k->job);
    }
    return out;
}

static int wants_submission(const phev_slurm_task *k) {
    return k->state == PHEV_TASK_UNSUBMITTED || k->state == PHEV_TASK_RETRY;
}

/* Every task that wants a submission, stage by stage; 1 when something was submitted. */
static int submit_wanting(phev_slurm_watch *w, char first_job[32], phev_error *err) {
    int n_tasks = w->job->layout.n_tasks, submitted = 0;
    int *list = malloc((size_t)n_tasks * sizeof *list);
    if (!list) return phev_fail(err, "/slurm", "out of memory");
    for (int stage = 0; stage < 2; stage++) {
        int first, last, n = 0;
        if (!phev_spool_stage(w->job, stage, &first, &last)) break;
        char *after = NULL; /* afterok of the stage-0 arrays still running */
        if (stage == 1) {
            int f0, l0, done0 = 1, failed0 = 0;
            phev_spool_stage(w->job, 0, &f0, &l0);
            for (int t = f0; t <= l0; t++) {
                done0 &= w->tasks[t].state == PHEV_TASK_DONE;
                failed0 |= w->tasks[t].state == PHEV_TASK_FAILED;
            }
            if (failed0) break; /* the horizon failed for good: nothing can follow */
            if (!done0 && !(after = active_jobs(w, f0, l0, ':'))) {
                free(list);
                return phev_fail(err, "/slurm", "out of memory");
            }
            if (!done0 && !after[0]) { /* stage 0 is not even submitted */
                free(after);
                break;
            }
        }
        for (int t = first; t <= last; t++)
            if (wants_submission(&w->tasks[t])) list[n++] = t;
        char id[32];
        int rc = n ? submit_array(w, list, n, stage, after, id, err) : 0;
        free(after);
        if (rc) {
            free(list);
            return -1;
        }
        if (n == 0) continue;
        if (first_job && !submitted) snprintf(first_job, 32, "%s", id);
        submitted = 1;
    }
    free(list);
    return submitted;
}

int phev_slurm_submit(phev_slurm_watch *w, char first_job[32], phev_error *err) {
    first_job[0] = '\0';
    if (phev_slurm_write_script(w->job, &w->cfg, err)) return -1;
    int rc = submit_wanting(w, first_job, err);
    /* what was submitted is recorded even when a later array failed to submit */
    int saved = save_record(w, rc < 0 ? &(phev_error){{0}, {0}} : err);
    return rc < 0 || saved ? -1 : 0;
}

int phev_slurm_describe(const phev_spool_job *job, const phev_slurm_config *cfg, char *out,
                        size_t size, phev_error *err) {
    int first, last;
    char array[64];
    phev_spool_stage(job, 0, &first, &last);
    snprintf(array, sizeof array, first == last ? "%d" : "%d-%d", first, last);
    argv_list a;
    sbatch_argv(job, cfg, array, NULL, &a);
    size_t used = 0;
    out[0] = '\0';
    for (int i = 0; i < a.argc; i++) {
        char q[PHEV_SPOOL_PATH_MAX * 2 + 64];
        const char *word = a.argv[i];
        if (strpbrk(word, " '\"$`\\*?;&|<>()[]{}!#~") && !shell_quote(word, q, sizeof q)) word = q;
        int w = snprintf(out + used, size - used, "%s%s", i ? " " : "", word);
        if (w < 0 || (size_t)w >= size - used) {
            argv_free(&a);
            return phev_fail(err, "/slurm", "command line too long");
        }
        used += (size_t)w;
    }
    argv_free(&a);
    return 0;
}

int phev_slurm_partition_cpus(const char *partition, double timeout_s, int *cpus, phev_error *err) {
    char *argv[] = {"sinfo", "-h", "-o", "%P %C", NULL};
    phev_command_result r;
    *cpus = 0;
    if (phev_command_run(argv, timeout_s, &r, err)) return -1;
    int rc = 0;
    if (r.status != 0 || r.timed_out || r.signal) {
        rc = phev_command_fail(err, "sinfo", argv, &r, timeout_s);
    } else {
        /* "debug* 0/2/0/2": the default partition is starred; a partition on several lines
         * (node groups) adds up */
        for (char *save = NULL, *line = strtok_r(r.out, "\n", &save); line;
             line = strtok_r(NULL, "\n", &save)) {
            char name[128];
            long a, i, o, t;
            if (sscanf(line, "%127s %ld/%ld/%ld/%ld", name, &a, &i, &o, &t) != 5) continue;
            size_t n = strlen(name);
            int is_default = n && name[n - 1] == '*';
            if (is_default) name[n - 1] = '\0';
            if (partition ? !strcmp(name, partition) : is_default) *cpus += (int)t;
        }
        if (*cpus <= 0)
            rc = phev_fail(err, "sinfo", "no CPUs found for partition %s",
                           partition ? partition : "(default)");
    }
    phev_command_free(&r);
    return rc;
}

int phev_slurm_tasks_at_once(const char *partition, long cpus, int cpus_per_task,
                             double timeout_s) {
    int found;
    phev_error ignored;
    if (cpus <= 0)
        cpus = phev_slurm_partition_cpus(partition, timeout_s, &found, &ignored) ? 0 : found;
    long n = cpus / (cpus_per_task > 0 ? cpus_per_task : 1);
    return cpus ? (int)(n > 0 ? n : 1) : 0;
}

/* ------------------------------------------------------------------------------------------ */
/* Watching                                                                                   */

typedef struct {
    char job[32];
    int index;
    char state[24];
    char reason[48];
} queue_entry;

typedef struct {
    queue_entry *e;
    int n, cap;
} queue_view;

static int entry_cmp(const void *a, const void *b) {
    const queue_entry *x = a, *y = b;
    int c = strcmp(x->job, y->job);
    return c ? c : (x->index > y->index) - (x->index < y->index);
}

/* Lines "12_3|RUNNING|None" of squeue -r (array elements one per line). */
static int parse_queue(const char *text, queue_view *q) {
    for (const char *line = text; *line;) {
        const char *end = strchr(line, '\n');
        size_t len = end ? (size_t)(end - line) : strlen(line);
        char buf[160];
        if (len < sizeof buf) {
            memcpy(buf, line, len);
            buf[len] = '\0';
            char *bar1 = strchr(buf, '|'), *bar2 = bar1 ? strchr(bar1 + 1, '|') : NULL;
            char *under = strchr(buf, '_');
            if (bar1 && bar2 && under && under < bar1 && (size_t)(under - buf) < 32 &&
                (size_t)(bar2 - bar1) < 24 && strlen(bar2) < 48) {
                *under = *bar1 = *bar2 = '\0';
                if (q->n == q->cap) {
                    int cap = q->cap ? 2 * q->cap : 256;
                    queue_entry *e = realloc(q->e, (size_t)cap * sizeof *e);
                    if (!e) return -1;
                    q->e = e;
                    q->cap = cap;
                }
                queue_entry *e = &q->e[q->n++];
                memcpy(e->job, buf, strlen(buf) + 1);
                e->index = atoi(under + 1);
                memcpy(e->state, bar1 + 1, strlen(bar1 + 1) + 1);
                memcpy(e->reason, bar2 + 1, strlen(bar2 + 1) + 1);
            }
        }
        line += len + (end ? 1 : 0);
    }
    return 0;
}

static int run_squeue(const phev_slurm_watch *w, const char *ids, queue_view *q, int *invalid,
                      phev_error *err) {
    char *argv[] = {"squeue", "-h", "-r", "-t", "all", "-o", "%i|%T|%r", "-j", (char *)ids, NULL};
    phev_command_result r;
    *invalid = 0;
    if (phev_command_run(argv, timeout_of(&w->cfg), &r, err)) return -1;
    int rc = 0;
    if (r.status != 0 || r.timed_out || r.signal) {
        /* a job purged after MinJobAge makes squeue refuse the whole list */
        if (r.status == 1 && strstr(r.err, "Invalid job id"))
            *invalid = 1;
        else
            rc = phev_command_fail(err, "squeue", argv, &r, timeout_of(&w->cfg));
    } else if (parse_queue(r.out, q)) {
        rc = phev_fail(err, "squeue", "out of memory");
    }
    phev_command_free(&r);
    return rc;
}

/* The queue's view of every array a task still waits on. */
static int read_queue(const phev_slurm_watch *w, queue_view *q, phev_error *err) {
    char *ids = active_jobs(w, 0, w->job->layout.n_tasks - 1, ',');
    if (!ids) return phev_fail(err, "squeue", "out of memory");
    int rc = 0, invalid = 0;
    if (ids[0]) rc = run_squeue(w, ids, q, &invalid, err);
    if (!rc && invalid) { /* one array at a time, so that the ones still known are seen */
        for (char *save = NULL, *id = strtok_r(ids, ",", &save); id && !rc;
             id = strtok_r(NULL, ",", &save))
            rc = run_squeue(w, id, q, &invalid, err);
    }
    free(ids);
    if (!rc && q->n) qsort(q->e, (size_t)q->n, sizeof *q->e, entry_cmp);
    return rc;
}

static const queue_entry *find_entry(const queue_view *q, const char *job, int index) {
    queue_entry key;
    snprintf(key.job, sizeof key.job, "%s", job);
    key.index = index;
    return q->n ? bsearch(&key, q->e, (size_t)q->n, sizeof *q->e, entry_cmp) : NULL;
}

static int is_waiting(const char *state) {
    static const char *const waiting[] = {
        "PENDING",   "CONFIGURING", "REQUEUED",  "REQUEUE_HOLD", "REQUEUE_FED", "RESV_DEL_HOLD",
        "SUSPENDED", "RESIZING",    "STAGE_OUT", "SIGNALING",    "STOPPED",     NULL};
    for (const char *const *s = waiting; *s; s++)
        if (!strcmp(state, *s)) return 1;
    return 0;
}

/* "1:0" from scontrol -o show job 12_3, or "unknown" once the job is purged. */
static void exit_code_of(const phev_slurm_watch *w, const char *job, int index, char *out,
                         size_t size) {
    char id[48];
    snprintf(id, sizeof id, "%s_%d", job, index);
    char *argv[] = {"scontrol", "-o", "show", "job", id, NULL};
    phev_command_result r;
    phev_error ignored;
    snprintf(out, size, "unknown");
    if (phev_command_run(argv, timeout_of(&w->cfg), &r, &ignored)) return;
    const char *at = r.status == 0 ? strstr(r.out, " ExitCode=") : NULL;
    if (at) {
        at += strlen(" ExitCode=");
        size_t n = strcspn(at, " \n");
        snprintf(out, size, "%.*s", (int)(n < size ? n : size - 1), at);
    }
    phev_command_free(&r);
}

/* The last lines of logs/JOB_I.err, joined with " | ". */
static void stderr_tail(const phev_slurm_watch *w, const char *job, int index, char *out,
                        size_t size) {
    char path[PHEV_SPOOL_PATH_MAX + 64];
    snprintf(path, sizeof path, "%s/logs/%s_%d.err", w->job->dir, job, index);
    out[0] = '\0';
    FILE *f = fopen(path, "rb");
    if (!f) return;
    char buf[PHEV_SLURM_TAIL_BYTES + 1];
    long start = 0;
    if (fseek(f, 0, SEEK_END) == 0) {
        long len = ftell(f);
        start = len > PHEV_SLURM_TAIL_BYTES ? len - PHEV_SLURM_TAIL_BYTES : 0;
    }
    fseek(f, start, SEEK_SET);
    size_t n = fread(buf, 1, PHEV_SLURM_TAIL_BYTES, f);
    fclose(f);
    buf[n] = '\0';
    while (n && (buf[n - 1] == '\n' || buf[n - 1] == ' ')) buf[--n] = '\0';
    size_t used = 0;
    for (char *save = NULL, *line = strtok_r(buf, "\n", &save); line && used + 4 < size;
         line = strtok_r(NULL, "\n", &save)) {
        int wrote = snprintf(out + used, size - used, "%s%s", used ? " | " : "", line);
        if (wrote < 0) break;
        used += (size_t)wrote < size - used ? (size_t)wrote : size - used - 1;
    }
}

/* An attempt of task t ended without a result. */
static void attempt_over(phev_slurm_watch *w, int t, const char *state, const char *why) {
    phev_slurm_task *k = &w->tasks[t];
    char code[32], tail[PHEV_SLURM_TAIL_BYTES + 1], note[512] = "";
    exit_code_of(w, k->job, t, code, sizeof code);
    stderr_tail(w, k->job, t, tail, sizeof tail);
    /* the task's own word first; else why its result does not read back */
    if (!phev_spool_read_failure(w->job, t, note, sizeof note) && why)
        phev_spool_format(note, sizeof note, "%s", why);
    snprintf(k->slurm, sizeof k->slurm, "%s", state);
    json_t *f = json_object();
    char id[48];
    snprintf(id, sizeof id, "%s_%d", k->job, t);
    json_object_set_new(f, "task", json_integer(t));
    json_object_set_new(f, "job", json_string(id));
    json_object_set_new(f, "attempt", json_integer(k->attempts));
    json_object_set_new(f, "state", json_string(state));
    json_object_set_new(f, "exit_code", json_string(code));
    json_object_set_new(f, "note", json_string(note));
    json_object_set_new(f, "stderr_tail", json_string(tail));
    json_object_set_new(f, "at", json_real(unix_now()));
    json_array_append_new(w->failures, f);
    if (k->attempts <= w->cfg.retries) {
        k->state = PHEV_TASK_RETRY;
        return;
    }
    k->state = PHEV_TASK_FAILED;
    if (!w->failure[0])
        phev_spool_format(
            w->failure, sizeof w->failure,
            "task %d (array task %s) ended %s, exit code %s, after %d attempt%s%s%s%s%s", t, id,
            state, code, k->attempts, k->attempts == 1 ? "" : "s", note[0] ? ": " : "", note,
            tail[0] ? "; stderr: " : "", tail);
}

/* Stage-1 tasks still waiting on a stage 0 that has to be redone: cancelled and put back, their
 * attempt not counted (they never ran). */
static int withdraw_stage1(phev_slurm_watch *w, phev_error *err) {
    int first, last;
    if (!phev_spool_stage(w->job, 1, &first, &last)) return 0;
    char *argv[4] = {"scancel", NULL, NULL, NULL};
    for (int t = first; t <= last; t++) {
        phev_slurm_task *k = &w->tasks[t];
        if (k->state != PHEV_TASK_PENDING) continue;
        if (!argv[1] || strcmp(argv[1], k->job)) {
            argv[1] = k->job;
            phev_command_result r;
            if (phev_command_run(argv, timeout_of(&w->cfg), &r, err)) return -1;
            phev_command_free(&r);
        }
        k->state = PHEV_TASK_UNSUBMITTED;
        k->attempts--;
        snprintf(k->slurm, sizeof k->slurm, "WITHDRAWN");
    }
    return 0;
}

static int stage0_unfinished(const phev_slurm_watch *w) {
    int first, last;
    if (!phev_spool_stage(w->job, 1, &first, &last)) return 0;
    for (int t = 0; t < first; t++)
        if (w->tasks[t].state != PHEV_TASK_DONE) return 1;
    return 0;
}

static void found_done(phev_slurm_watch *w, int t) {
    phev_task_result res;
    phev_error ignored;
    if (phev_spool_read_result(w->job, t, &res, &ignored) != 0) return;
    phev_task_result_free(&res);
    w->tasks[t].state = PHEV_TASK_DONE;
}

/* Task t against its result file and the queue. */
static void update_task(phev_slurm_watch *w, int t, const queue_view *q) {
    phev_slurm_task *k = &w->tasks[t];
    phev_task_result res;
    phev_error err = {{0}, {0}};
    int rc = phev_spool_read_result(w->job, t, &res, &err);
    if (rc == 0) {
        phev_task_result_free(&res);
        k->state = PHEV_TASK_DONE;
        snprintf(k->slurm, sizeof k->slurm, "COMPLETED");
        return;
    }
    /* a result file that does not read back counts only once its attempt is over (its writer
     * may still be running) */
    const queue_entry *e = find_entry(q, k->job, t);
    if (e && is_waiting(e->state)) {
        k->state = PHEV_TASK_PENDING;
        snprintf(k->slurm, sizeof k->slurm, "%s", e->state);
        return;
    }
    if (e && (!strcmp(e->state, "RUNNING") || !strcmp(e->state, "COMPLETING"))) {
        k->state = PHEV_TASK_RUNNING;
        snprintf(k->slurm, sizeof k->slurm, "%s", e->state);
        return;
    }
    /* over without a result: ended in Slurm, gone from the queue, or an unreadable file */
    if (phev_spool_task_stage(w->job, t) == 1 && stage0_unfinished(w)) {
        k->state = PHEV_TASK_UNSUBMITTED; /* cancelled with its dependency: it never ran */
        k->attempts--;
        snprintf(k->slurm, sizeof k->slurm, "%s", e ? e->state : "GONE");
        return;
    }
    char why[600] = "";
    if (rc < 0) snprintf(why, sizeof why, "%s: %s", err.field, err.message);
    attempt_over(w, t, e ? e->state : "GONE", rc < 0 ? why : NULL);
}

static void count(const phev_slurm_watch *w, phev_slurm_progress *p) {
    memset(p, 0, sizeof *p);
    p->n_tasks = w->job->layout.n_tasks;
    for (int t = 0; t < p->n_tasks; t++) {
        switch (w->tasks[t].state) {
        case PHEV_TASK_UNSUBMITTED:
            p->unsubmitted++;
            break;
        case PHEV_TASK_PENDING:
            p->pending++;
            break;
        case PHEV_TASK_RUNNING:
            p->running++;
            break;
        case PHEV_TASK_DONE:
            p->done++;
            break;
        case PHEV_TASK_RETRY:
            p->retry++;
            break;
        case PHEV_TASK_FAILED:
            p->failed++;
            break;
        }
    }
    p->resubmissions = w->resubmissions;
    p->complete = p->done == p->n_tasks;
    p->failed_for_good = p->failed > 0;
}

int phev_slurm_poll(phev_slurm_watch *w, phev_slurm_progress *p, phev_error *err) {
    queue_view q = {0};
    int n_tasks = w->job->layout.n_tasks, rc = read_queue(w, &q, err);
    int stage0_before = stage0_unfinished(w);
    for (int t = 0; !rc && t < n_tasks; t++) {
        if (active(&w->tasks[t]))
            update_task(w, t, &q);
        else if (wants_submission(&w->tasks[t]))
            found_done(w, t); /* computed by hand meanwhile: nothing to submit */
    }
    free(q.e);
    if (rc) return -1;
    int first, last, redo0 = 0;
    if (phev_spool_stage(w->job, 1, &first, &last))
        for (int t = 0; t < first; t++)
            redo0 |= w->tasks[t].state == PHEV_TASK_RETRY || w->tasks[t].state == PHEV_TASK_FAILED;
    if (stage0_before && redo0 && withdraw_stage1(w, err)) return -1;
    count(w, p);
    if (!p->failed_for_good && (p->retry || p->unsubmitted) &&
        (phev_slurm_write_script(w->job, &w->cfg, err) || submit_wanting(w, NULL, err) < 0)) {
        save_record(w, &(phev_error){{0}, {0}}); /* what was submitted, even so */
        return -1;
    }
    count(w, p);
    return save_record(w, err);
}

int phev_slurm_cancel(phev_slurm_watch *w, phev_error *err) {
    int n_tasks = w->job->layout.n_tasks, rc = 0;
    char *ids = active_jobs(w, 0, n_tasks - 1, ' ');
    if (!ids) return phev_fail(err, "scancel", "out of memory");
    char *argv[MAX_ARGS] = {"scancel"};
    int argc = 1;
    for (char *save = NULL, *id = strtok_r(ids, " ", &save); id; id = strtok_r(NULL, " ", &save)) {
        argv[argc++] = id;
        if (argc < MAX_ARGS - 1 && (save && *save)) continue;
        argv[argc] = NULL;
        phev_command_result r;
        if (phev_command_run(argv, timeout_of(&w->cfg), &r, err)) {
            rc = -1;
            break;
        }
        /* an array that ended meanwhile is no error */
        if ((r.status != 0 || r.timed_out || r.signal) && !strstr(r.err, "already completing") &&
            !strstr(r.err, "Invalid job id"))
            rc = phev_command_fail(err, "scancel", argv, &r, timeout_of(&w->cfg));
        phev_command_free(&r);
        argc = 1;
        if (rc) break;
    }
    free(ids);
    for (int t = 0; t < n_tasks && !rc; t++) {
        phev_slurm_task *k = &w->tasks[t];
        if (!active(k) && !wants_submission(k)) continue;
        k->state = PHEV_TASK_FAILED;
        snprintf(k->slurm, sizeof k->slurm, "CANCELLED");
    }
    if (!rc && !w->failure[0]) snprintf(w->failure, sizeof w->failure, "cancelled");
    int saved = save_record(w, rc ? &(phev_error){{0}, {0}} : err);
    return rc || saved ? -1 : 0;
}

char *phev_slurm_jobs(const phev_slurm_watch *w) {
    return active_jobs(w, 0, w->job->layout.n_tasks - 1, ',');
}
