/* The watcher (slurm/slurm.h) on the real one-node cluster of tests/slurm/run.sh, as the server
 * will drive it: submit a spool, poll its task states, read each finished task's result once,
 * survive a watcher restart, cancel with nothing left in the queue, one watcher per spool.
 * Usage: test_watch SPOOL_A SPOOL_B, two spools written with `--slurm-dry-run` (never submitted),
 * each of several lifetime cells, one per task. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <cmocka.h>

#include "command.h"
#include "slurm.h"
#include "spool.h"

static const char *spool_a, *spool_b;

static phev_slurm_config config(void) {
    phev_slurm_config c;
    memset(&c, 0, sizeof c);
    c.retries = 1;
    c.cpus_per_task = 1;
    c.binary = getenv("PHEVLIFE_BIN");
    return c;
}

static void pause_s(double s) {
    struct timespec t = {(time_t)s, (long)((s - (double)(time_t)s) * 1e9)};
    nanosleep(&t, NULL);
}

/* The lines `squeue -h -j JOBS -o %i` prints for the spool's arrays. */
static int queued_lines(const char *jobs) {
    char *argv[] = {"squeue", "-h", "-o", "%i", "-j", (char *)jobs, NULL};
    phev_command_result r;
    phev_error err;
    assert_int_equal(phev_command_run(argv, 20, &r, &err), 0);
    int lines = 0;
    for (const char *c = r.out; *c; c++) lines += *c == '\n';
    phev_command_free(&r);
    return lines;
}

/* Submit, restart the watcher, poll to the end: every task done once, each result read. */
static void test_submit_restart_complete(void **state) {
    (void)state;
    phev_spool_job job;
    phev_error err = {{0}, {0}};
    assert_int_equal(phev_spool_open(spool_a, &job, &err), 0);
    phev_slurm_config cfg = config();
    phev_slurm_watch *w, *other;
    assert_int_equal(phev_slurm_open(&job, &cfg, &w, &err), 0);
    /* one watcher per spool */
    assert_int_equal(phev_slurm_open(&job, &cfg, &other, &err), -1);
    assert_non_null(strstr(err.message, "another watcher"));
    char first[32];
    assert_int_equal(phev_slurm_submit(w, first, &err), 0);
    assert_true(first[0] >= '1' && first[0] <= '9');
    int n;
    const phev_slurm_task *t = phev_slurm_task_states(w, &n);
    assert_int_equal(n, job.layout.n_tasks);
    for (int i = 0; i < n; i++) {
        assert_int_equal(t[i].state, PHEV_TASK_PENDING);
        assert_int_equal(t[i].attempts, 1);
        assert_string_equal(t[i].job, first);
    }
    phev_slurm_close(w); /* a server stop: the record carries on */
    assert_int_equal(phev_slurm_open(&job, &cfg, &w, &err), 0);
    t = phev_slurm_task_states(w, &n);
    assert_string_equal(t[0].job, first);
    phev_slurm_progress p;
    int imported[64] = {0}, seen_running = 0;
    for (int polls = 0; polls < 600; polls++) {
        assert_int_equal(phev_slurm_poll(w, &p, &err), 0);
        seen_running |= p.running > 0;
        for (int i = 0; i < n; i++) /* what a server imports: each done task exactly once */
            if (t[i].state == PHEV_TASK_DONE && !imported[i]) {
                phev_task_result r;
                assert_int_equal(phev_spool_read_result(&job, i, &r, &err), 0);
                assert_int_equal(r.work.first, i);
                assert_true(r.cells[0].days > 0);
                phev_task_result_free(&r);
                imported[i]++;
            }
        if (p.complete) break;
        assert_false(p.failed_for_good);
        pause_s(0.2);
    }
    assert_true(p.complete);
    assert_true(seen_running);
    assert_int_equal(p.done, n);
    assert_int_equal(p.resubmissions, 0);
    for (int i = 0; i < n; i++) assert_int_equal(imported[i], 1);
    assert_null(phev_slurm_failure(w));
    phev_slurm_close(w);
    phev_spool_job_free(&job);
}

/* Cancel while tasks run: nothing of the spool's left in the queue, every task not done failed
 * (cancelled, not retried), and the record says so to the next watcher. */
static void test_cancel_leaves_nothing(void **state) {
    (void)state;
    phev_spool_job job;
    phev_error err = {{0}, {0}};
    assert_int_equal(phev_spool_open(spool_b, &job, &err), 0);
    phev_slurm_config cfg = config();
    phev_slurm_watch *w;
    assert_int_equal(phev_slurm_open(&job, &cfg, &w, &err), 0);
    char first[32];
    assert_int_equal(phev_slurm_submit(w, first, &err), 0);
    phev_slurm_progress p;
    for (int polls = 0; polls < 300; polls++) {
        assert_int_equal(phev_slurm_poll(w, &p, &err), 0);
        if (p.running) break;
        pause_s(0.1);
    }
    assert_true(p.running > 0);
    char *jobs = phev_slurm_jobs(w);
    assert_non_null(jobs);
    assert_true(queued_lines(jobs) > 0);
    assert_int_equal(phev_slurm_cancel(w, &err), 0);
    int empty = 0;
    for (int i = 0; i < 100 && !empty; i++) { /* a cancelled task may be COMPLETING briefly */
        empty = queued_lines(jobs) == 0;
        if (!empty) pause_s(0.1);
    }
    assert_true(empty);
    int n;
    const phev_slurm_task *t = phev_slurm_task_states(w, &n);
    int done = 0;
    for (int i = 0; i < n; i++) {
        assert_true(t[i].state == PHEV_TASK_DONE || t[i].state == PHEV_TASK_FAILED);
        done += t[i].state == PHEV_TASK_DONE;
    }
    assert_true(done < n);
    assert_string_equal(phev_slurm_failure(w), "cancelled");
    phev_slurm_close(w);
    assert_int_equal(phev_slurm_open(&job, &cfg, &w, &err), 0);
    assert_int_equal(phev_slurm_poll(w, &p, &err), 0);
    assert_int_equal(p.failed + p.done, n);
    assert_int_equal(p.resubmissions, 0); /* a cancelled job is not resubmitted */
    phev_slurm_close(w);
    free(jobs);
    phev_spool_job_free(&job);
}

int main(int argc, char **argv) {
    if (argc != 3 || !getenv("PHEVLIFE_BIN")) {
        fprintf(stderr, "usage: PHEVLIFE_BIN=/abs/phevlife %s SPOOL_A SPOOL_B\n", argv[0]);
        return 2;
    }
    spool_a = argv[1];
    spool_b = argv[2];
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_submit_restart_complete),
        cmocka_unit_test(test_cancel_leaves_nothing),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
