#include "spool.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include "bank_json.h"
#include "day_json.h"
#include "exact_json.h"
#include "json_read.h"

void phev_spool_format(char *out, size_t size, const char *f, ...) {
    va_list ap;
    va_start(ap, f);
    vsnprintf(out, size, f, ap);
    va_end(ap);
}

/* Puts `prefix` before the field of err (the file, or the member a codec's pointer is under). */
static int prefix_field(phev_error *err, const char *prefix) {
    char field[sizeof err->field];
    phev_spool_format(field, sizeof field, "%s%s", prefix, err->field);
    memcpy(err->field, field, sizeof field);
    return -1;
}

static const char *const work_names[] = {"bounds", "cells", "horizon", "thresholds"};
static const char *const job_keys[] = {"format", "id", "kind", "snapshot", "spec", "layout", NULL};
static const char *const layout_keys[] = {"items", "chunk", "lead_tasks", "tasks", "jobs", NULL};

/* ------------------------------------------------------------------------------------------ */
/* Layout                                                                                     */

int phev_spool_plan(long items, int lead_tasks, int day_cells, long chunk, int max_array, int cpus,
                    int jobs, phev_spool_layout *out, phev_error *err) {
    memset(out, 0, sizeof *out);
    if (max_array < 1 || max_array > PHEV_SPOOL_MAX_TASKS)
        return phev_fail(err, "--slurm-max-array", "must be 1 to %d", PHEV_SPOOL_MAX_TASKS);
    long room = (long)max_array - lead_tasks; /* tasks left for the items */
    if (room < 1)
        return phev_fail(err, "--slurm-max-array",
                         "%d tasks leave no room for the items after the %d bounds or horizon "
                         "tasks",
                         max_array, lead_tasks);
    long least = (items + room - 1) / room; /* fewest items per task that fit */
    if (chunk > 0) {
        if (chunk < least)
            return phev_fail(err, "--slurm-chunk",
                             "%ld items per task make %ld tasks, more than --slurm-max-array %d "
                             "allows; use %ld or more",
                             chunk, (items + chunk - 1) / chunk + lead_tasks, max_array, least);
    } else {
        long at_once = cpus > 0 && cpus < room ? cpus : room;
        long floor_chunk = day_cells ? PHEV_SPOOL_DAY_CHUNK_MIN : 1;
        chunk = (items + at_once - 1) / at_once;
        if (chunk < floor_chunk) chunk = floor_chunk;
    }
    if (chunk > items) chunk = items > 0 ? items : 1;
    long tasks = (items + chunk - 1) / chunk;
    out->items = items;
    out->chunk = (items + tasks - 1) / tasks; /* strided: the most any task holds */
    out->lead_tasks = lead_tasks;
    out->n_tasks = lead_tasks + (int)tasks;
    out->jobs = jobs < 1 ? 1 : jobs;
    return 0;
}

/* ------------------------------------------------------------------------------------------ */
/* Files                                                                                      */

static void host_name(char *buf, size_t size) {
    if (gethostname(buf, size) != 0) snprintf(buf, size, "unknown");
    buf[size - 1] = '\0';
}

int phev_spool_write_file(const char *dir, const char *name, const char *data, size_t n,
                          const char *field, phev_error *err) {
    char tmp[PHEV_SPOOL_PATH_MAX + 128], final[PHEV_SPOOL_PATH_MAX + 64], host[64];
    host_name(host, sizeof host);
    /* the host too: two attempts of a task on two nodes may write at once (same bytes) */
    phev_spool_format(tmp, sizeof tmp, "%s/.%s.tmp.%s.%ld", dir, name, host, (long)getpid());
    phev_spool_format(final, sizeof final, "%s/%s", dir, name);
    int fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) return phev_fail(err, field, "cannot create '%s': %s", tmp, strerror(errno));
    size_t done = 0;
    while (done < n) {
        ssize_t w = write(fd, data + done, n - done);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) {
            int e = errno;
            close(fd);
            unlink(tmp);
            return phev_fail(err, field, "cannot write '%s': %s", tmp, strerror(e));
        }
        done += (size_t)w;
    }
    if (fsync(fd) != 0 || close(fd) != 0) {
        int e = errno;
        unlink(tmp);
        return phev_fail(err, field, "cannot sync '%s': %s", tmp, strerror(e));
    }
    if (rename(tmp, final) != 0) {
        int e = errno;
        unlink(tmp);
        return phev_fail(err, field, "cannot rename '%s' to '%s': %s", tmp, final, strerror(e));
    }
    int dfd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd >= 0) { /* the rename itself durable */
        fsync(dfd);
        close(dfd);
    }
    return 0;
}

int phev_spool_write_json(const char *dir, const char *name, const json_t *j, const char *field,
                          phev_error *err) {
    char *text = json_dumps(j, PHEV_JSON_FLAGS);
    if (!text) return phev_fail(err, field, "out of memory");
    size_t n = strlen(text);
    char *line = realloc(text, n + 2);
    if (!line) {
        free(text);
        return phev_fail(err, field, "out of memory");
    }
    line[n] = '\n';
    line[n + 1] = '\0';
    int rc = phev_spool_write_file(dir, name, line, n + 1, field, err);
    free(line);
    return rc;
}

void phev_spool_task_path(const phev_spool_job *job, const char *sub, int task, const char *ext,
                          char out[PHEV_SPOOL_PATH_MAX]) {
    phev_spool_format(out, PHEV_SPOOL_PATH_MAX, "%s/%s/task-%06d.%s", job->dir, sub, task, ext);
}

static void task_file(int task, const char *ext, char *out, size_t size) {
    snprintf(out, size, "task-%06d.%s", task, ext);
}

static void sub_dir(const phev_spool_job *job, const char *sub, char out[PHEV_SPOOL_PATH_MAX]) {
    phev_spool_format(out, PHEV_SPOOL_PATH_MAX, "%s/%s", job->dir, sub);
}

/* NULL with errno ENOENT when the file is absent; NULL with err set when unreadable. */
static json_t *load_json(const char *path, const char *field, phev_error *err) {
    json_error_t jerr;
    json_t *j = json_load_file(path, JSON_REJECT_DUPLICATES, &jerr);
    if (!j) {
        int absent = access(path, F_OK) != 0 && errno == ENOENT;
        phev_fail(err, field, "cannot read '%s': %s", path, absent ? "no such file" : jerr.text);
        errno = absent ? ENOENT : EINVAL;
    }
    return j;
}

/* ------------------------------------------------------------------------------------------ */
/* The job                                                                                    */

int phev_spool_new_id(char id[PHEV_SPOOL_ID_LEN + 1], phev_error *err) {
    unsigned char raw[PHEV_SPOOL_ID_LEN / 2];
    if (getrandom(raw, sizeof raw, 0) != (ssize_t)sizeof raw)
        return phev_fail(err, "--slurm-spool", "no random bytes for the job id: %s",
                         strerror(errno));
    for (size_t i = 0; i < sizeof raw; i++) snprintf(id + 2 * i, 3, "%02x", raw[i]);
    return 0;
}

static json_t *layout_json(const phev_spool_layout *l) {
    json_t *layout = json_object();
    json_object_set_new(layout, "items", json_integer(l->items));
    json_object_set_new(layout, "chunk", json_integer(l->chunk));
    json_object_set_new(layout, "lead_tasks", json_integer(l->lead_tasks));
    json_object_set_new(layout, "tasks", json_integer(l->n_tasks));
    json_object_set_new(layout, "jobs", json_integer(l->jobs));
    return layout;
}

json_t *phev_spool_job_json(phev_spool_kind kind, const char *id, const json_t *snapshot,
                            const json_t *spec, const phev_spool_layout *l) {
    json_t *o = json_object();
    json_object_set_new(o, "format", json_string(PHEV_SPOOL_FORMAT));
    json_object_set_new(o, "id", json_string(id));
    json_object_set_new(o, "kind",
                        json_string(kind == PHEV_SPOOL_SWEEP ? "sweep" : "replace_study"));
    json_object_set(o, "snapshot", (json_t *)snapshot);
    json_object_set(o, "spec", (json_t *)spec);
    json_object_set_new(o, "layout", layout_json(l));
    return o;
}

static const phev_axis *grid_axis(const phev_sweep_spec *s) {
    for (int a = 0; a < s->n_axes; a++)
        if (s->axes[a].kind == PHEV_AXIS_GRID) return &s->axes[a];
    return NULL;
}

void phev_spool_job_counts(const phev_spool_job *job, long *items, int *lead_tasks) {
    if (job->kind == PHEV_SPOOL_SWEEP) {
        const phev_axis *g = grid_axis(&job->spec);
        *items = phev_sweep_count(&job->spec);
        *lead_tasks = job->sweep.bounds ? (g ? g->n : 1) : 0;
    } else {
        *items = job->replace.n;
        *lead_tasks = job->replace.horizon_days == 0;
    }
}

static int read_layout(const json_t *j, phev_spool_job *job, phev_error *err) {
    if (phev_jread_object(j, "/layout", err) ||
        phev_jread_known_keys(j, "/layout", layout_keys, err))
        return -1;
    long long v[5];
    const long long hi[5] = {PHEV_SWEEP_MAX_DAY_CELLS, PHEV_SWEEP_MAX_DAY_CELLS, 1000,
                             PHEV_SPOOL_MAX_TASKS, 64};
    for (int i = 0; i < 5; i++) {
        char p[PHEV_POINTER_MAX];
        phev_pointer_join(p, "/layout", layout_keys[i]);
        const json_t *m = json_object_get(j, layout_keys[i]);
        if (!m) return phev_fail(err, p, "is missing");
        if (phev_jread_int(m, p, i == 2 ? 0 : 1, hi[i], &v[i], err)) return -1;
    }
    phev_spool_layout *l = &job->layout;
    l->items = (long)v[0];
    l->chunk = (long)v[1];
    l->lead_tasks = (int)v[2];
    l->n_tasks = (int)v[3];
    l->jobs = (int)v[4];
    long items;
    int lead;
    phev_spool_job_counts(job, &items, &lead);
    if (l->items != items || l->lead_tasks != lead ||
        l->n_tasks != lead + (int)((items + l->chunk - 1) / l->chunk))
        return phev_fail(err, "/layout",
                         "does not fit the job (%ld items and %d lead tasks: %ld per task would "
                         "make %ld tasks)",
                         items, lead, l->chunk, lead + (items + l->chunk - 1) / l->chunk);
    return 0;
}

static int read_inputs(const json_t *snap, phev_spool_job *job, phev_error *err) {
    if (phev_run_inputs_from_json(snap, &job->in, err)) return -1;
    job->has_inputs = 1;
    if (phev_run_inputs_check(&job->in, err)) return -1;
    if (job->in.bank_json) {
        if (phev_bank_from_json(job->in.bank_json, &job->bank, err)) return -1;
        job->has_bank = 1;
    }
    job->base = phev_run_inputs_spec(&job->in, job->has_bank ? &job->bank : NULL);
    return 0;
}

static int under(phev_error *err, const char *base) {
    return prefix_field(err, base);
}

static int read_job(const json_t *doc, phev_spool_job *job, phev_error *err) {
    if (phev_jread_object(doc, "", err) || phev_jread_known_keys(doc, "", job_keys, err)) return -1;
    char text[32];
    const json_t *format = json_object_get(doc, "format");
    if (!json_is_string(format) || strcmp(json_string_value(format), PHEV_SPOOL_FORMAT))
        return phev_fail(err, "/format", "must be \"%s\" (a spool of another phevlife version?)",
                         PHEV_SPOOL_FORMAT);
    if (phev_jread_string(json_object_get(doc, "id"), "/id", PHEV_SPOOL_ID_LEN, PHEV_SPOOL_ID_LEN,
                          job->id, err) ||
        strspn(job->id, "0123456789abcdef") != PHEV_SPOOL_ID_LEN)
        return phev_fail(err, "/id", "must be %d lower-case hex digits", PHEV_SPOOL_ID_LEN);
    if (phev_jread_string(json_object_get(doc, "kind"), "/kind", 1, sizeof text - 1, text, err))
        return -1;
    if (!strcmp(text, "sweep"))
        job->kind = PHEV_SPOOL_SWEEP;
    else if (!strcmp(text, "replace_study"))
        job->kind = PHEV_SPOOL_REPLACE;
    else
        return phev_fail(err, "/kind", "must be \"sweep\" or \"replace_study\"");
    if (read_inputs(json_object_get(doc, "snapshot"), job, err)) return under(err, "/snapshot");
    const json_t *spec = json_object_get(doc, "spec");
    if (!json_is_object(spec)) return phev_fail(err, "/spec", "must be an object");
    if (job->kind == PHEV_SPOOL_SWEEP) {
        if (phev_sweep_params_from_json(spec, &job->sweep, err)) return under(err, "/spec");
        job->spec.base = job->base;
        phev_sweep_params_apply(&job->sweep, &job->spec);
        if (phev_sweep_check(&job->spec, err)) return under(err, "/spec");
    } else if (phev_replace_params_from_json(spec, &job->replace, err)) {
        return under(err, "/spec");
    }
    return 0;
}

int phev_spool_job_planned(phev_spool_kind kind, const char *id, const json_t *snapshot,
                           const json_t *spec, int max_array, int cpus, phev_spool_job *job,
                           phev_error *err) {
    memset(job, 0, sizeof *job);
    phev_spool_layout none = {0, 1, 0, 1, 1};
    job->doc = phev_spool_job_json(kind, id, snapshot, spec, &none);
    if (read_job(job->doc, job, err)) return -1;
    long items;
    int lead;
    phev_spool_job_counts(job, &items, &lead);
    int day = kind == PHEV_SPOOL_SWEEP && job->spec.horizon == PHEV_HORIZON_DAY;
    if (phev_spool_plan(items, lead, day, 0, max_array, cpus, 1, &job->layout, err)) return -1;
    json_object_set_new(job->doc, "layout", layout_json(&job->layout));
    return 0;
}

int phev_spool_job_from_json(const json_t *doc, const char *dir, phev_spool_job *job,
                             phev_error *err) {
    memset(job, 0, sizeof *job);
    job->doc = json_incref((json_t *)doc);
    if (dir) snprintf(job->dir, sizeof job->dir, "%s", dir);
    if (read_job(doc, job, err)) return -1;
    return read_layout(json_object_get(doc, "layout"), job, err);
}

void phev_spool_job_free(phev_spool_job *job) {
    phev_sweep_params_free(&job->sweep);
    phev_replace_params_free(&job->replace);
    if (job->has_bank) phev_bank_free(&job->bank);
    if (job->has_inputs) phev_run_inputs_free(&job->in);
    json_decref(job->doc);
    memset(job, 0, sizeof *job);
}

static int bad_path(const char *p) {
    for (; *p; p++)
        if (*p == '%' || (unsigned char)*p < 0x20 || *p == 0x7f) return 1;
    return 0;
}

static int dir_is_empty(const char *dir) {
    DIR *d = opendir(dir);
    if (!d) return 0;
    struct dirent *e;
    int empty = 1;
    while (empty && (e = readdir(d)))
        if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) empty = 0;
    closedir(d);
    return empty;
}

/* job.json exactly once: written aside, then linked in (link fails if it exists). */
static int write_job_once(const char *dir, const json_t *doc, phev_error *err) {
    char tmp_name[64], tmp[PHEV_SPOOL_PATH_MAX + 64], final[PHEV_SPOOL_PATH_MAX + 16];
    snprintf(tmp_name, sizeof tmp_name, "job.json.new.%ld", (long)getpid());
    if (phev_spool_write_json(dir, tmp_name, doc, "--slurm-spool", err)) return -1;
    phev_spool_format(tmp, sizeof tmp, "%s/%s", dir, tmp_name);
    phev_spool_format(final, sizeof final, "%s/job.json", dir);
    int rc = link(tmp, final) == 0 ? 0 : errno;
    unlink(tmp);
    if (rc)
        return phev_fail(err, "--slurm-spool", "cannot write '%s': %s", final,
                         rc == EEXIST ? "the spool already holds a job" : strerror(rc));
    int dfd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd >= 0) {
        fsync(dfd);
        close(dfd);
    }
    return 0;
}

int phev_spool_create(const char *dir, const json_t *doc, char abs[PHEV_SPOOL_PATH_MAX],
                      phev_error *err) {
    const char *field = "--slurm-spool";
    if (!*dir || strlen(dir) >= PHEV_SPOOL_PATH_MAX - 64 || bad_path(dir))
        return phev_fail(err, field,
                         "'%s' must be a path of at most %d bytes without '%%' or control "
                         "characters",
                         dir, PHEV_SPOOL_PATH_MAX - 64);
    if (mkdir(dir, 0755) != 0) {
        struct stat st;
        if (errno != EEXIST || stat(dir, &st) != 0 || !S_ISDIR(st.st_mode))
            return phev_fail(err, field, "cannot create '%s': %s", dir,
                             errno == EEXIST ? "not a directory" : strerror(errno));
        if (!dir_is_empty(dir))
            return phev_fail(err, field, "'%s' is not empty: a spool holds one job", dir);
    }
    char *real = realpath(dir, NULL);
    if (!real) return phev_fail(err, field, "cannot resolve '%s': %s", dir, strerror(errno));
    int too_long = strlen(real) >= PHEV_SPOOL_PATH_MAX - 64 || bad_path(real);
    phev_spool_format(abs, PHEV_SPOOL_PATH_MAX, "%s", real);
    free(real);
    if (too_long)
        return phev_fail(err, field, "'%s' is too long or has '%%' or control characters", abs);
    static const char *const subs[] = {"results", "failed", "timing", "logs"};
    for (size_t i = 0; i < sizeof subs / sizeof subs[0]; i++) {
        char p[PHEV_SPOOL_PATH_MAX + 16];
        phev_spool_format(p, sizeof p, "%s/%s", abs, subs[i]);
        if (mkdir(p, 0755) != 0 && errno != EEXIST)
            return phev_fail(err, field, "cannot create '%s': %s", p, strerror(errno));
    }
    return write_job_once(abs, doc, err);
}

/* Empties the directory open as fd (closed here), depth first, without following links: 0 or
 * the first errno. A spool is two levels deep; more than 8 is not one of ours. */
static int empty_dir(int fd, int depth) {
    DIR *d = fdopendir(fd);
    if (!d) {
        int e = errno;
        close(fd);
        return e;
    }
    int failed = 0;
    for (struct dirent *e; (e = readdir(d));) {
        if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
        struct stat sb;
        int rc = 0;
        if (fstatat(dirfd(d), e->d_name, &sb, AT_SYMLINK_NOFOLLOW)) {
            rc = errno;
        } else if (!S_ISDIR(sb.st_mode)) {
            rc = unlinkat(dirfd(d), e->d_name, 0) ? errno : 0;
        } else if (depth >= 8) {
            rc = ELOOP;
        } else {
            int sub = openat(dirfd(d), e->d_name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
            rc = sub < 0 ? errno : empty_dir(sub, depth + 1);
            if (!rc && unlinkat(dirfd(d), e->d_name, AT_REMOVEDIR)) rc = errno;
        }
        if (rc == ENOENT) rc = 0; /* gone meanwhile: as wanted */
        if (!failed) failed = rc;
    }
    closedir(d);
    return failed;
}

int phev_spool_remove(const char *dir, phev_error *err) {
    const char *field = "/spool";
    if (strlen(dir) >= PHEV_SPOOL_PATH_MAX - 64)
        return phev_fail(err, field, "the spool path is too long");
    char job[PHEV_SPOOL_PATH_MAX + 16];
    phev_spool_format(job, sizeof job, "%s/job.json", dir);
    struct stat sb;
    if (lstat(dir, &sb) && errno == ENOENT) return 0;
    if (lstat(job, &sb) || !S_ISREG(sb.st_mode))
        return phev_fail(err, field, "'%s' is not a spool (it has no job.json): not removed", dir);
    int fd = open(dir, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
    int rc = fd < 0 ? errno : empty_dir(fd, 0);
    if (!rc && rmdir(dir)) rc = errno;
    if (rc) return phev_fail(err, field, "cannot remove the spool '%s': %s", dir, strerror(rc));
    return 0;
}

int phev_spool_open(const char *dir, phev_spool_job *job, phev_error *err) {
    memset(job, 0, sizeof *job);
    char path[PHEV_SPOOL_PATH_MAX + 16];
    if (strlen(dir) >= PHEV_SPOOL_PATH_MAX - 64)
        return phev_fail(err, "/spool", "the spool path is too long");
    phev_spool_format(path, sizeof path, "%s/job.json", dir);
    json_t *doc = load_json(path, "/spool", err);
    if (!doc) return -1;
    char *real = realpath(dir, NULL);
    int rc = phev_spool_job_from_json(doc, real ? real : dir, job, err);
    free(real);
    json_decref(doc);
    if (rc) prefix_field(err, "job.json"); /* the pointer names a member of job.json */
    return rc;
}

/* ------------------------------------------------------------------------------------------ */
/* Tasks                                                                                      */

int phev_spool_task_work(const phev_spool_job *job, int task, phev_task_work *w, phev_error *err) {
    const phev_spool_layout *l = &job->layout;
    memset(w, 0, sizeof *w);
    if (task < 0 || task >= l->n_tasks)
        return phev_fail(err, "--index", "task %d outside 0..%d of this spool", task,
                         l->n_tasks - 1);
    int sweep = job->kind == PHEV_SPOOL_SWEEP;
    w->stride = 1;
    if (task < l->lead_tasks) {
        w->kind = sweep ? PHEV_WORK_BOUNDS : PHEV_WORK_HORIZON;
        w->first = task;
        w->count = 1;
        return 0;
    }
    w->kind = sweep ? PHEV_WORK_CELLS : PHEV_WORK_THRESHOLDS;
    w->first = task - l->lead_tasks;
    w->stride = l->n_tasks - l->lead_tasks;
    w->count = (l->items - w->first + w->stride - 1) / w->stride;
    w->stage = !sweep && l->lead_tasks > 0;
    return 0;
}

int phev_spool_task_stage(const phev_spool_job *job, int task) {
    return job->kind == PHEV_SPOOL_REPLACE && job->layout.lead_tasks > 0 &&
           task >= job->layout.lead_tasks;
}

int phev_spool_stage(const phev_spool_job *job, int stage, int *first, int *last) {
    const phev_spool_layout *l = &job->layout;
    int staged = job->kind == PHEV_SPOOL_REPLACE && l->lead_tasks > 0;
    if (stage == 0) {
        *first = 0;
        *last = staged ? l->lead_tasks - 1 : l->n_tasks - 1;
        return 1;
    }
    if (stage == 1 && staged) {
        *first = l->lead_tasks;
        *last = l->n_tasks - 1;
        return 1;
    }
    return 0;
}

int phev_task_result_init(const phev_spool_job *job, int task, phev_task_result *r,
                          phev_error *err) {
    memset(r, 0, sizeof *r);
    r->task = task;
    if (phev_spool_task_work(job, task, &r->work, err)) return -1;
    size_t n = (size_t)r->work.count;
    if (r->work.kind == PHEV_WORK_CELLS && !(r->cells = calloc(n, sizeof *r->cells)))
        return phev_fail(err, "/cells", "out of memory for %zu cells", n);
    if (r->work.kind == PHEV_WORK_THRESHOLDS && !(r->rows = calloc(n, sizeof *r->rows)))
        return phev_fail(err, "/rows", "out of memory for %zu rows", n);
    return 0;
}

void phev_task_result_free(phev_task_result *r) {
    free(r->cells);
    free(r->rows);
    memset(r, 0, sizeof *r);
}

static json_t *result_json(const phev_spool_job *job, const phev_task_result *r) {
    json_t *o = json_object();
    json_object_set_new(o, "format", json_string(PHEV_SPOOL_RESULT_FORMAT));
    json_object_set_new(o, "job", json_string(job->id));
    json_object_set_new(o, "task", json_integer(r->task));
    json_object_set_new(o, "work", json_string(work_names[r->work.kind]));
    json_object_set_new(o, "first", json_integer(r->work.first));
    json_object_set_new(o, "stride", json_integer(r->work.stride));
    json_object_set_new(o, "count", json_integer(r->work.count));
    json_t *items = json_array();
    for (long i = 0; r->work.kind == PHEV_WORK_CELLS && i < r->work.count; i++)
        json_array_append_new(items, phev_cell_to_exact_json(&job->spec, &r->cells[i]));
    for (long i = 0; r->work.kind == PHEV_WORK_THRESHOLDS && i < r->work.count; i++)
        json_array_append_new(items, phev_row_to_exact_json(&r->rows[i]));
    if (r->work.kind == PHEV_WORK_CELLS)
        json_object_set_new(o, "cells", items);
    else if (r->work.kind == PHEV_WORK_THRESHOLDS)
        json_object_set_new(o, "rows", items);
    else
        json_decref(items);
    if (r->work.kind == PHEV_WORK_BOUNDS)
        json_object_set_new(o, "bounds", phev_bounds_to_exact_json(&r->bounds));
    if (r->work.kind == PHEV_WORK_HORIZON)
        json_object_set_new(o, "horizon_days", json_integer(r->horizon_days));
    return o;
}

int phev_spool_write_result(const phev_spool_job *job, const phev_task_result *r, phev_error *err) {
    char dir[PHEV_SPOOL_PATH_MAX], name[64];
    sub_dir(job, "results", dir);
    task_file(r->task, "json", name, sizeof name);
    json_t *o = result_json(job, r);
    int rc = phev_spool_write_json(dir, name, o, "/results", err);
    json_decref(o);
    if (!rc) phev_spool_clear_failure(job, r->task); /* an earlier attempt's failure is over */
    return rc;
}

/* The members every result has, checked against the job and the task. */
static int check_result_head(const json_t *j, const phev_spool_job *job, const phev_task_result *r,
                             phev_error *err) {
    const char *keys[] = {"format",
                          "job",
                          "task",
                          "work",
                          "first",
                          "stride",
                          "count",
                          r->work.kind == PHEV_WORK_CELLS        ? "cells"
                          : r->work.kind == PHEV_WORK_THRESHOLDS ? "rows"
                          : r->work.kind == PHEV_WORK_BOUNDS     ? "bounds"
                                                                 : "horizon_days",
                          NULL};
    if (phev_jread_object(j, "", err) || phev_jread_known_keys(j, "", keys, err)) return -1;
    const char *format = json_string_value(json_object_get(j, "format"));
    const char *id = json_string_value(json_object_get(j, "job"));
    const char *work = json_string_value(json_object_get(j, "work"));
    if (!format || strcmp(format, PHEV_SPOOL_RESULT_FORMAT))
        return phev_fail(err, "/format", "must be \"%s\"", PHEV_SPOOL_RESULT_FORMAT);
    if (!id || strcmp(id, job->id))
        return phev_fail(err, "/job", "belongs to job '%s', not to this spool's '%s'",
                         id ? id : "?", job->id);
    if (!work || strcmp(work, work_names[r->work.kind]))
        return phev_fail(err, "/work", "must be \"%s\"", work_names[r->work.kind]);
    const char *names[] = {"task", "first", "stride", "count"};
    const long want[] = {r->task, r->work.first, r->work.stride, r->work.count};
    for (int i = 0; i < 4; i++) {
        const json_t *v = json_object_get(j, names[i]);
        if (!json_is_integer(v) || json_integer_value(v) != want[i])
            return phev_fail(err, "/task",
                             "task, first, stride and count must be %d, %ld, %ld and %ld as the "
                             "job's layout says",
                             r->task, r->work.first, r->work.stride, r->work.count);
    }
    return 0;
}

static int read_items(const json_t *j, const phev_spool_job *job, phev_task_result *r,
                      phev_error *err) {
    int cells = r->work.kind == PHEV_WORK_CELLS;
    const char *key = cells ? "cells" : "rows";
    char ptr[PHEV_POINTER_MAX];
    phev_pointer_join(ptr, "", key);
    const json_t *items = json_object_get(j, key);
    if (!json_is_array(items) || json_array_size(items) != (size_t)r->work.count)
        return phev_fail(err, ptr, "must be an array of %ld", r->work.count);
    for (long i = 0; i < r->work.count; i++) {
        char p[PHEV_POINTER_MAX];
        phev_pointer_index(p, ptr, (size_t)i);
        const json_t *it = json_array_get(items, (size_t)i);
        if (!cells) {
            if (phev_row_from_exact_json(it, p, &r->rows[i], err)) return -1;
            continue;
        }
        if (phev_cell_from_exact_json(it, &job->spec, p, &r->cells[i], err)) return -1;
        long want = r->work.first + i * r->work.stride;
        if (r->cells[i].index != want)
            return phev_fail(err, p, "holds cell %ld where cell %ld belongs", r->cells[i].index,
                             want);
    }
    return 0;
}

static int read_result(const json_t *j, const phev_spool_job *job, phev_task_result *r,
                       phev_error *err) {
    if (check_result_head(j, job, r, err)) return -1;
    switch (r->work.kind) {
    case PHEV_WORK_CELLS:
    case PHEV_WORK_THRESHOLDS:
        return read_items(j, job, r, err);
    case PHEV_WORK_BOUNDS:
        return phev_bounds_from_exact_json(json_object_get(j, "bounds"), "/bounds", &r->bounds,
                                           err);
    case PHEV_WORK_HORIZON: {
        long long h;
        const json_t *v = json_object_get(j, "horizon_days");
        if (!v) return phev_fail(err, "/horizon_days", "is missing");
        if (phev_jread_int(v, "/horizon_days", 1, PHEV_MAX_DAYS, &h, err)) return -1;
        r->horizon_days = (int)h;
        return 0;
    }
    }
    return 0;
}

int phev_spool_read_result(const phev_spool_job *job, int task, phev_task_result *r,
                           phev_error *err) {
    if (phev_task_result_init(job, task, r, err)) return -1;
    char path[PHEV_SPOOL_PATH_MAX];
    phev_spool_task_path(job, "results", task, "json", path);
    json_t *j = load_json(path, "/results", err);
    if (!j) {
        int absent = errno == ENOENT;
        phev_task_result_free(r);
        return absent ? 1 : -1;
    }
    int rc = read_result(j, job, r, err);
    json_decref(j);
    if (rc) {
        char file[48];
        phev_spool_format(file, sizeof file, "results/task-%06d.json", task);
        prefix_field(err, file);
        phev_task_result_free(r);
        return -1;
    }
    return 0;
}

int phev_spool_horizon(const phev_spool_job *job, int *horizon_days, phev_error *err) {
    *horizon_days = job->replace.horizon_days;
    if (*horizon_days > 0) return 0;
    phev_task_result r;
    int rc = phev_spool_read_result(job, 0, &r, err);
    if (rc == 0) *horizon_days = r.horizon_days;
    if (rc == 1) phev_fail(err, "/horizon_days", "the horizon task (task 0) has no result yet");
    phev_task_result_free(&r);
    return rc;
}

/* ------------------------------------------------------------------------------------------ */
/* Failure notes and timings                                                                  */

int phev_spool_write_failure(const phev_spool_job *job, int task, const char *message,
                             phev_error *err) {
    char dir[PHEV_SPOOL_PATH_MAX], name[64], line[1024];
    sub_dir(job, "failed", dir);
    task_file(task, "txt", name, sizeof name);
    int n = snprintf(line, sizeof line, "%s\n", message);
    if (n < 0 || n >= (int)sizeof line) n = (int)sizeof line - 1, line[n - 1] = '\n';
    return phev_spool_write_file(dir, name, line, (size_t)n, "/failed", err);
}

void phev_spool_clear_failure(const phev_spool_job *job, int task) {
    char path[PHEV_SPOOL_PATH_MAX];
    phev_spool_task_path(job, "failed", task, "txt", path);
    unlink(path);
}

int phev_spool_read_failure(const phev_spool_job *job, int task, char *buf, size_t size) {
    char path[PHEV_SPOOL_PATH_MAX];
    phev_spool_task_path(job, "failed", task, "txt", path);
    FILE *f = fopen(path, "r");
    if (!f) return 0;
    if (!fgets(buf, (int)size, f)) buf[0] = '\0';
    fclose(f);
    buf[strcspn(buf, "\n")] = '\0';
    return 1;
}

int phev_spool_write_timing(const phev_spool_job *job, int task, const phev_task_timing *t,
                            phev_error *err) {
    char dir[PHEV_SPOOL_PATH_MAX], name[64];
    sub_dir(job, "timing", dir);
    task_file(task, "json", name, sizeof name);
    json_t *o = json_object();
    json_object_set_new(o, "task", json_integer(task));
    json_object_set_new(o, "host", json_string(t->host));
    json_object_set_new(o, "started", json_real(t->started));
    json_object_set_new(o, "setup_s", json_real(t->setup_s));
    json_object_set_new(o, "compute_s", json_real(t->compute_s));
    json_object_set_new(o, "write_s", json_real(t->write_s));
    int rc = phev_spool_write_json(dir, name, o, "/timing", err);
    json_decref(o);
    return rc;
}

int phev_spool_read_timing(const phev_spool_job *job, int task, phev_task_timing *t,
                           phev_error *err) {
    memset(t, 0, sizeof *t);
    char path[PHEV_SPOOL_PATH_MAX];
    phev_spool_task_path(job, "timing", task, "json", path);
    json_t *j = load_json(path, "/timing", err);
    if (!j) return errno == ENOENT ? 1 : -1;
    t->started = json_number_value(json_object_get(j, "started"));
    t->setup_s = json_number_value(json_object_get(j, "setup_s"));
    t->compute_s = json_number_value(json_object_get(j, "compute_s"));
    t->write_s = json_number_value(json_object_get(j, "write_s"));
    snprintf(t->host, sizeof t->host, "%s",
             json_string_value(json_object_get(j, "host"))
                 ? json_string_value(json_object_get(j, "host"))
                 : "");
    json_decref(j);
    return 0;
}

/* ------------------------------------------------------------------------------------------ */
/* Merging                                                                                    */

static void take_result(phev_spool_merged *m, const phev_task_result *r) {
    const phev_task_work *w = &r->work;
    switch (w->kind) {
    case PHEV_WORK_CELLS:
        for (long j = 0; j < w->count; j++) m->cells[w->first + j * w->stride] = r->cells[j];
        break;
    case PHEV_WORK_THRESHOLDS:
        for (long j = 0; j < w->count; j++) m->rows[w->first + j * w->stride] = r->rows[j];
        break;
    case PHEV_WORK_BOUNDS:
        m->bounds[w->first] = r->bounds;
        break;
    case PHEV_WORK_HORIZON:
        m->horizon_days = r->horizon_days;
        break;
    }
}

int phev_spool_merge(const phev_spool_job *job, phev_spool_merged *m, phev_error *err) {
    memset(m, 0, sizeof *m);
    const phev_spool_layout *l = &job->layout;
    int sweep = job->kind == PHEV_SPOOL_SWEEP;
    m->horizon_days = sweep ? 0 : job->replace.horizon_days;
    m->n_bounds = sweep ? l->lead_tasks : 0;
    m->missing = calloc((size_t)l->n_tasks, sizeof *m->missing);
    if (sweep) {
        m->cells = calloc((size_t)l->items, sizeof *m->cells);
        m->bounds = calloc((size_t)(m->n_bounds ? m->n_bounds : 1), sizeof *m->bounds);
    } else {
        m->rows = calloc((size_t)l->items, sizeof *m->rows);
    }
    if (!m->missing || (sweep && (!m->cells || !m->bounds)) || (!sweep && !m->rows)) {
        phev_spool_merged_free(m);
        return phev_fail(err, "/spool", "out of memory for %ld items", l->items);
    }
    for (int t = 0; t < l->n_tasks; t++) {
        phev_task_result r;
        int rc = phev_spool_read_result(job, t, &r, err);
        if (rc < 0) {
            phev_spool_merged_free(m);
            return -1;
        }
        if (rc == 1) {
            m->missing[m->n_missing++] = t;
            continue;
        }
        take_result(m, &r);
        phev_task_result_free(&r);
    }
    return 0;
}

void phev_spool_merged_free(phev_spool_merged *m) {
    free(m->cells);
    free(m->bounds);
    free(m->rows);
    free(m->missing);
    memset(m, 0, sizeof *m);
}

void phev_task_list_format(const int *tasks, int n, char *out, size_t size) {
    size_t used = 0;
    out[0] = '\0';
    for (int i = 0; i < n && used + 1 < size;) {
        int j = i;
        while (j + 1 < n && tasks[j + 1] == tasks[j] + 1) j++;
        int w = j > i
                    ? snprintf(out + used, size - used, "%s%d-%d", i ? "," : "", tasks[i], tasks[j])
                    : snprintf(out + used, size - used, "%s%d", i ? "," : "", tasks[i]);
        if (w < 0 || (size_t)w >= size - used) {
            out[used] = '\0';
            break;
        }
        used += (size_t)w;
        i = j + 1;
    }
}
