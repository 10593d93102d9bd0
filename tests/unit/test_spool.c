/* The Slurm spool without Slurm: the chunk rule, strided tasks that cover every item once, the
 * lossless codecs (infinities, NaNs with their sign, -0), a spool written, computed, reread
 * and merged, files of another job refused, a spool removed whole, sbatch options checked,
 * commands run without a shell. */
#include "fixture.h"

#include <math.h>
#include <stdio.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "command.h"
#include "commands.h"
#include "exact_json.h"
#include "options.h"
#include "slurm.h"
#include "spool.h"
#include "study.h"

static void plan_rule(void **state) {
    (void)state;
    phev_spool_layout l;
    phev_error err;
    /* the README's 800-cell day sweep with its 2 bounds: 25 cells a task when the CPUs are
     * unknown, one task per CPU otherwise */
    assert_int_equal(phev_spool_plan(800, 2, 1, 0, 1000, 0, 1, &l, &err), 0);
    assert_int_equal(l.chunk, 25);
    assert_int_equal(l.n_tasks, 34);
    assert_int_equal(phev_spool_plan(800, 2, 1, 0, 1000, 2, 1, &l, &err), 0);
    assert_int_equal(l.chunk, 400);
    assert_int_equal(l.n_tasks, 4);
    /* lifetime cells: one wave of the partition's CPUs, within --slurm-max-array */
    assert_int_equal(phev_spool_plan(16, 0, 0, 0, 1000, 2, 1, &l, &err), 0);
    assert_int_equal(l.chunk, 8);
    assert_int_equal(l.n_tasks, 2);
    assert_int_equal(phev_spool_plan(16, 0, 0, 0, 1000, 0, 1, &l, &err), 0);
    assert_int_equal(l.chunk, 1);
    assert_int_equal(l.n_tasks, 16);
    assert_int_equal(phev_spool_plan(2000, 0, 0, 0, 1000, 3200, 1, &l, &err), 0);
    assert_int_equal(l.chunk, 2);
    assert_int_equal(l.n_tasks, 1000);
    assert_int_equal(phev_spool_plan(2000, 0, 0, 0, 1000, 320, 1, &l, &err), 0);
    assert_int_equal(l.chunk, 7);
    assert_int_equal(l.n_tasks, 286);
    /* given chunks, and what cannot fit */
    assert_int_equal(phev_spool_plan(16, 0, 1, 100, 1000, 0, 1, &l, &err), 0);
    assert_int_equal(l.chunk, 16);
    assert_int_equal(l.n_tasks, 1);
    assert_int_equal(phev_spool_plan(16, 0, 0, 1, 10, 0, 1, &l, &err), -1);
    assert_string_equal(err.field, "--slurm-chunk");
    assert_int_equal(phev_spool_plan(16, 2, 0, 0, 2, 0, 1, &l, &err), -1);
    assert_string_equal(err.field, "--slurm-max-array");
}

static void strided_tasks_cover_every_item_once(void **state) {
    (void)state;
    phev_spool_job job;
    memset(&job, 0, sizeof job);
    job.kind = PHEV_SPOOL_SWEEP;
    phev_error err;
    assert_int_equal(phev_spool_plan(2000, 3, 0, 0, 1000, 320, 1, &job.layout, &err), 0);
    int *seen = calloc(2000, sizeof *seen);
    long most = 0, least = 1 << 30;
    for (int t = 0; t < job.layout.n_tasks; t++) {
        phev_task_work w;
        assert_int_equal(phev_spool_task_work(&job, t, &w, &err), 0);
        if (t < 3) {
            assert_int_equal(w.kind, PHEV_WORK_BOUNDS);
            assert_int_equal(w.first, t);
            continue;
        }
        assert_int_equal(w.kind, PHEV_WORK_CELLS);
        for (long j = 0; j < w.count; j++) seen[w.first + j * w.stride]++;
        most = w.count > most ? w.count : most;
        least = w.count < least ? w.count : least;
    }
    for (int i = 0; i < 2000; i++) assert_int_equal(seen[i], 1);
    assert_int_equal(most, job.layout.chunk);
    assert_true(most - least <= 1);
    phev_task_work w;
    assert_int_equal(phev_spool_task_work(&job, job.layout.n_tasks, &w, &err), -1);
    assert_string_equal(err.field, "--index");
    free(seen);
}

static json_t *reparse(json_t *j) {
    char *text = json_dumps(j, JSON_REAL_PRECISION(17) | JSON_COMPACT);
    json_decref(j);
    json_t *back = json_loads(text, 0, NULL);
    free(text);
    assert_non_null(back);
    return back;
}

static void same_bits(double a, double b) {
    assert_memory_equal(&a, &b, sizeof a);
}

static void exact_codecs_lose_nothing(void **state) {
    (void)state;
    double values[2] = {0.1, -0.0};
    phev_sweep_spec s;
    memset(&s, 0, sizeof s);
    s.n_axes = 2;
    s.axes[0] = (phev_axis){PHEV_AXIS_H2, 1, &values[0]};
    s.axes[1] = (phev_axis){PHEV_AXIS_GRID, 1, &values[1]};
    s.n_strategies = 2;
    phev_sweep_cell c, back;
    memset(&c, 0, sizeof c);
    c.index = 1;
    c.strategy = 1;
    c.value[0] = 0.1;
    c.value[1] = -0.0;
    c.days = 3;
    c.eol_reason = "fuelcell";
    c.cost_total = 1.0 / 3.0;
    c.cost_h2 = 1e-300;
    c.life_days = INFINITY;
    c.delta_b = -INFINITY;
    c.soc_min = NAN;
    c.soc_end_drive = -NAN;
    c.fc_starts = 1L << 40;
    c.infeasible_s = 7;
    phev_error err;
    json_t *j = reparse(phev_cell_to_exact_json(&s, &c));
    assert_int_equal(phev_cell_from_exact_json(j, &s, "/cells/0", &back, &err), 0);
    assert_string_equal(back.eol_reason, "fuelcell");
    back.eol_reason = c.eol_reason;
    assert_memory_equal(&back, &c, sizeof c); /* every bit, NaN signs and -0 included */
    char a[64], b[64];
    snprintf(a, sizeof a, "%.17g %.17g", c.soc_end_drive, c.life_days);
    snprintf(b, sizeof b, "%.17g %.17g", back.soc_end_drive, back.life_days);
    assert_string_equal(a, b); /* "-nan inf": the CSV prints the same */
    /* refused: a strategy the sweep has not, a missing member, an unknown one, a bad real */
    json_object_set_new(j, "strategy", json_integer(2));
    assert_int_equal(phev_cell_from_exact_json(j, &s, "/cells/0", &back, &err), -1);
    assert_string_equal(err.field, "/cells/0/strategy");
    json_object_set_new(j, "strategy", json_integer(0));
    json_object_del(j, "cost_grid");
    assert_int_equal(phev_cell_from_exact_json(j, &s, "/cells/0", &back, &err), -1);
    assert_string_equal(err.field, "/cells/0/cost_grid");
    json_object_set_new(j, "cost_grid", json_string("infinity"));
    assert_int_equal(phev_cell_from_exact_json(j, &s, "/cells/0", &back, &err), -1);
    assert_string_equal(err.field, "/cells/0/cost_grid");
    json_object_set_new(j, "cost_grid", json_real(1));
    json_object_set_new(j, "colour", json_real(1));
    assert_int_equal(phev_cell_from_exact_json(j, &s, "/cells/0", &back, &err), -1);
    assert_string_equal(err.field, "/cells/0/colour");
    json_decref(j);

    phev_replace_row r = {0.95, 1200, 2, 1, 2, 3, 4, 5, 15, 10}, rb;
    j = reparse(phev_row_to_exact_json(&r));
    assert_int_equal(phev_row_from_exact_json(j, "/rows/0", &rb, &err), 0);
    assert_memory_equal(&r, &rb, sizeof r);
    json_decref(j);
    phev_ratio_bounds bd = {0.12, 176.25, NAN, 31}, bb;
    j = reparse(phev_bounds_to_exact_json(&bd));
    assert_int_equal(phev_bounds_from_exact_json(j, "/bounds", &bb, &err), 0);
    assert_memory_equal(&bd, &bb, sizeof bd);
    same_bits(bb.ratio_no_discharge, NAN);
    json_decref(j);
}

static void task_lists_read_as_ranges(void **state) {
    (void)state;
    int t[] = {0, 1, 2, 5, 7, 8, 12};
    char out[64];
    phev_task_list_format(t, 7, out, sizeof out);
    assert_string_equal(out, "0-2,5,7-8,12");
    phev_task_list_format(t, 7, out, 8); /* cut at a whole range */
    assert_string_equal(out, "0-2,5");
    phev_task_list_format(t, 0, out, sizeof out);
    assert_string_equal(out, "");
}

/* A small day sweep's job document, as `sweep --slurm` builds it. */
static json_t *sweep_doc(phev_cli_options *o, long chunk, double *h2) {
    char *argv[] = {"--vehicle", "lsv-leadacid", "--cycle", "nycc", "--strategies", "cdcs,sr"};
    phev_error err;
    assert_int_equal(phev_cli_parse(&phev_doc_compare, 6, argv, 1, o, &err), 0);
    phev_sweep_params p;
    memset(&p, 0, sizeof p);
    p.n_axes = 1;
    p.kind[0] = PHEV_AXIS_H2;
    p.n[0] = 3;
    p.values[0] = h2;
    p.n_strategies = 2;
    p.strategies[0] = PHEV_STRATEGY_CDCS;
    p.strategies[1] = PHEV_STRATEGY_SR;
    p.horizon = PHEV_HORIZON_DAY;
    phev_spool_layout l;
    assert_int_equal(phev_spool_plan(6, 0, 1, chunk, 1000, 0, 1, &l, &err), 0);
    json_t *snap = phev_cli_snapshot(o, PHEV_STRATEGY_CDCS, &err),
           *spec = phev_sweep_params_to_json(&p);
    assert_non_null(snap);
    json_t *doc = phev_spool_job_json(PHEV_SPOOL_SWEEP, "0123456789abcdef", snap, spec, &l);
    json_decref(snap);
    json_decref(spec);
    return doc;
}

static char *read_all(const char *path) {
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    static char buf[1 << 16];
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = '\0';
    return strdup(buf);
}

static void a_spool_written_computed_and_merged(void **state) {
    (void)state;
    char tmpl[] = "/tmp/phev-spool-test.XXXXXX", dir[128], abs[PHEV_SPOOL_PATH_MAX];
    assert_non_null(mkdtemp(tmpl));
    snprintf(dir, sizeof dir, "%s/spool", tmpl);
    double h2[3] = {2, 5, 9};
    phev_cli_options o;
    json_t *doc = sweep_doc(&o, 4, h2); /* 6 cells: tasks of 3 (strided: 0,2,4 and 1,3,5) */
    phev_error err;
    assert_int_equal(phev_spool_create(dir, doc, abs, &err), 0);
    assert_int_equal(phev_spool_create(dir, doc, abs, &err), -1); /* written once */
    assert_string_equal(err.field, "--slurm-spool");
    phev_spool_job job;
    assert_int_equal(phev_spool_open(dir, &job, &err), 0);
    assert_string_equal(job.dir, abs);
    assert_int_equal(job.layout.n_tasks, 2);
    phev_spool_merged m;
    assert_int_equal(phev_spool_merge(&job, &m, &err), 0);
    assert_int_equal(m.n_missing, 2);
    phev_spool_merged_free(&m);
    for (int t = 0; t < 2; t++) {
        phev_task_result r;
        assert_int_equal(phev_task_result_init(&job, t, &r, &err), 0);
        assert_int_equal(r.work.stride, 2);
        assert_int_equal(phev_study_cells(&job.spec, r.work.first, r.work.stride, r.work.count, 1,
                                          NULL, r.cells, &err),
                         0);
        assert_int_equal(phev_spool_write_result(&job, &r, &err), 0);
        phev_task_result_free(&r);
    }
    /* merged, every cell is the one computed here from the options */
    assert_int_equal(phev_spool_merge(&job, &m, &err), 0);
    assert_int_equal(m.n_missing, 0);
    phev_sweep_spec local = job.spec;
    local.base = phev_cli_spec(&o, PHEV_STRATEGY_CDCS);
    for (long i = 0; i < 6; i++) {
        phev_sweep_cell c;
        assert_int_equal(phev_sweep_run_cell(&local, i, &c, &err), 0);
        assert_int_equal(m.cells[i].index, i);
        m.cells[i].eol_reason = c.eol_reason;
        assert_memory_equal(&m.cells[i], &c, sizeof c);
    }
    phev_spool_merged_free(&m);
    /* a rerun writes the same bytes */
    char path[PHEV_SPOOL_PATH_MAX];
    phev_spool_task_path(&job, "results", 1, "json", path);
    char *first = read_all(path);
    phev_task_result r;
    assert_int_equal(phev_spool_read_result(&job, 1, &r, &err), 0);
    assert_int_equal(phev_spool_write_result(&job, &r, &err), 0);
    phev_task_result_free(&r);
    char *second = read_all(path);
    assert_string_equal(first, second);
    /* a result of another job is refused, naming the file */
    char *other = strdup(first);
    memcpy(strstr(other, "0123456789abcdef"), "fedcba9876543210", 16);
    FILE *f = fopen(path, "wb");
    fputs(other, f);
    fclose(f);
    assert_int_equal(phev_spool_read_result(&job, 1, &r, &err), -1);
    assert_string_equal(err.field, "results/task-000001.json/job");
    assert_int_equal(phev_spool_merge(&job, &m, &err), -1);
    free(first), free(second), free(other);
    phev_spool_job_free(&job);
    /* a layout that does not fit its items is refused */
    json_object_set_new(json_object_get(doc, "layout"), "tasks", json_integer(3));
    assert_int_equal(phev_spool_job_from_json(doc, NULL, &job, &err), -1);
    assert_string_equal(err.field, "/layout");
    phev_spool_job_free(&job);
    json_decref(doc);
    phev_cli_options_free(&o);
    char cmd[256];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmpl);
    assert_int_equal(system(cmd), 0);
}

static void put_file(const char *path, const char *text) {
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

/* A deleted study's spool: everything in it goes, links are removed, not followed, and a
 * directory that is not a spool is left whole. */
static void a_spool_removed_whole_and_nothing_else(void **state) {
    (void)state;
    char tmpl[] = "/tmp/phev-spool-rm.XXXXXX", dir[128], abs[PHEV_SPOOL_PATH_MAX], p[256];
    assert_non_null(mkdtemp(tmpl));
    snprintf(dir, sizeof dir, "%s/spool", tmpl);
    double h2[3] = {2, 5, 9};
    phev_cli_options o;
    json_t *doc = sweep_doc(&o, 4, h2);
    phev_error err;
    assert_int_equal(phev_spool_create(dir, doc, abs, &err), 0);
    /* what a finished job leaves: results, logs, a deeper folder, and a link to a file outside */
    snprintf(p, sizeof p, "%s/results/task-000000.json", dir), put_file(p, "{}");
    snprintf(p, sizeof p, "%s/logs/task-0.out", dir), put_file(p, "log");
    snprintf(p, sizeof p, "%s/logs/deeper", dir), assert_int_equal(mkdir(p, 0755), 0);
    snprintf(p, sizeof p, "%s/logs/deeper/x", dir), put_file(p, "x");
    char outside[160], link_path[160];
    snprintf(outside, sizeof outside, "%s/outside.txt", tmpl), put_file(outside, "keep me");
    snprintf(link_path, sizeof link_path, "%s/logs/link", dir);
    assert_int_equal(symlink(outside, link_path), 0);
    char dir_link[160];
    snprintf(dir_link, sizeof dir_link, "%s/results/up", dir);
    assert_int_equal(symlink(tmpl, dir_link), 0);
    /* not a spool: refused, untouched */
    char plain[160];
    snprintf(plain, sizeof plain, "%s/plain", tmpl);
    assert_int_equal(mkdir(plain, 0755), 0);
    snprintf(p, sizeof p, "%s/data", plain), put_file(p, "data");
    assert_int_equal(phev_spool_remove(plain, &err), -1);
    assert_string_equal(err.field, "/spool");
    assert_non_null(strstr(err.message, "not a spool"));
    assert_int_equal(access(p, F_OK), 0);
    /* the spool: gone whole; the files its links named are still there */
    assert_int_equal(phev_spool_remove(dir, &err), 0);
    struct stat sb;
    assert_int_equal(lstat(dir, &sb), -1);
    assert_int_equal(access(outside, F_OK), 0);
    assert_int_equal(access(plain, F_OK), 0);
    /* a spool already gone is not an error */
    assert_int_equal(phev_spool_remove(dir, &err), 0);
    json_decref(doc);
    phev_cli_options_free(&o);
    char cmd[256];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmpl);
    assert_int_equal(system(cmd), 0);
}

static void sbatch_extra_words(void **state) {
    (void)state;
    phev_slurm_config cfg;
    memset(&cfg, 0, sizeof cfg);
    phev_error err;
    char ok[] = "--qos=long  --time=1:00:00 --open-mode=append";
    assert_int_equal(phev_slurm_parse_extra(ok, &cfg, &err), 0);
    assert_int_equal(cfg.n_extra, 3);
    assert_string_equal(cfg.extra[1], "--time=1:00:00");
    const char *bad[] = {"--array=0-3", "-o out", "--output=x",
                         "--wrap",      "-Jname", "--dependency=afterok:1"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        char buf[64];
        snprintf(buf, sizeof buf, "%s", bad[i]);
        assert_int_equal(phev_slurm_parse_extra(buf, &cfg, &err), -1);
        assert_string_equal(err.field, "--slurm-extra");
    }
}

static double now_s(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + t.tv_nsec * 1e-9;
}

static void commands_run_without_a_shell(void **state) {
    (void)state;
    phev_command_result r;
    phev_error err;
    char *echo[] = {"echo", "a;b", "$HOME", NULL}; /* no shell: taken as they are */
    assert_int_equal(phev_command_run(echo, 5, &r, &err), 0);
    assert_int_equal(r.status, 0);
    assert_string_equal(r.out, "a;b $HOME\n");
    phev_command_free(&r);
    char *failing[] = {"ls", "/no/such/dir", NULL};
    assert_int_equal(phev_command_run(failing, 5, &r, &err), 0);
    assert_int_equal(r.status, 2);
    phev_command_fail(&err, "ls", failing, &r, 5);
    assert_non_null(strstr(err.message, "ls exited with status 2: ls: cannot access"));
    phev_command_free(&r);
    char *missing[] = {"phevlife-no-such-command", NULL};
    assert_int_equal(phev_command_run(missing, 5, &r, &err), -1);
    assert_non_null(strstr(err.message, "cannot run 'phevlife-no-such-command'"));
    char *slow[] = {"sleep", "5", NULL};
    double t0 = now_s();
    assert_int_equal(phev_command_run(slow, 0.2, &r, &err), 0);
    assert_true(r.timed_out);
    assert_true(now_s() - t0 < 3);
    phev_command_fail(&err, "sleep", slow, &r, 0.2);
    assert_non_null(strstr(err.message, "timed out after 0.2 s"));
    phev_command_free(&r);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(plan_rule),
        cmocka_unit_test(strided_tasks_cover_every_item_once),
        cmocka_unit_test(exact_codecs_lose_nothing),
        cmocka_unit_test(task_lists_read_as_ranges),
        cmocka_unit_test(a_spool_written_computed_and_merged),
        cmocka_unit_test(a_spool_removed_whole_and_nothing_else),
        cmocka_unit_test(sbatch_extra_words),
        cmocka_unit_test(commands_run_without_a_shell),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
