#define _GNU_SOURCE /* pipe2 */
#include "command.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "buffer.h"

extern char **environ;

/* Output past the limit is dropped, not an error: a runaway command's first megabytes say
 * enough. */
static int keep(phev_buffer *b, const char *s, size_t n) {
    if (b->len + n > PHEV_COMMAND_MAX_OUTPUT) n = PHEV_COMMAND_MAX_OUTPUT - b->len;
    return phev_buffer_put(b, s, n);
}

static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* Reads both pipes until they close or the deadline passes; 1 on timeout. */
static int drain(int fd_out, int fd_err, phev_buffer *out, phev_buffer *err, double deadline) {
    struct pollfd p[2] = {{fd_out, POLLIN, 0}, {fd_err, POLLIN, 0}};
    phev_buffer *dst[2] = {out, err};
    int open_fds = 2;
    while (open_fds > 0) {
        double left = deadline - now_s();
        if (left <= 0) return 1;
        int rc = poll(p, 2, (int)(left * 1000) + 1);
        if (rc < 0 && errno == EINTR) continue;
        if (rc < 0) return 1;
        for (int i = 0; i < 2; i++) {
            if (p[i].fd < 0 || !(p[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
            char chunk[4096];
            ssize_t n = read(p[i].fd, chunk, sizeof chunk);
            if (n < 0 && errno == EINTR) continue;
            if (n <= 0) {
                p[i].fd = -1;
                open_fds--;
            } else if (keep(dst[i], chunk, (size_t)n)) {
                return 1;
            }
        }
    }
    return 0;
}

/* Waits for pid until the deadline, then kills it; 1 if it had to be killed. */
static int reap(pid_t pid, int *st, double deadline) {
    for (;;) {
        pid_t w = waitpid(pid, st, WNOHANG);
        if (w == pid || (w < 0 && errno != EINTR)) return 0;
        if (now_s() >= deadline) {
            kill(pid, SIGKILL);
            while (waitpid(pid, st, 0) < 0 && errno == EINTR) {
            }
            return 1;
        }
        struct timespec pause = {0, 2000000}; /* 2 ms */
        nanosleep(&pause, NULL);
    }
}

static int spawn(char *const argv[], int out_w, int err_w, pid_t *pid, phev_error *err) {
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_adddup2(&fa, out_w, 1);
    posix_spawn_file_actions_adddup2(&fa, err_w, 2);
    int rc = posix_spawnp(pid, argv[0], &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc)
        return phev_fail(err, argv[0], "cannot run '%s': %s%s", argv[0], strerror(rc),
                         rc == ENOENT ? " (is Slurm installed and on PATH?)" : "");
    return 0;
}

int phev_command_run(char *const argv[], double timeout_s, phev_command_result *r,
                     phev_error *err) {
    memset(r, 0, sizeof *r);
    int out_p[2], err_p[2];
    if (pipe2(out_p, O_CLOEXEC)) return phev_fail(err, argv[0], "pipe: %s", strerror(errno));
    if (pipe2(err_p, O_CLOEXEC)) {
        close(out_p[0]), close(out_p[1]);
        return phev_fail(err, argv[0], "pipe: %s", strerror(errno));
    }
    pid_t pid;
    int rc = spawn(argv, out_p[1], err_p[1], &pid, err);
    close(out_p[1]);
    close(err_p[1]);
    phev_buffer out = {0}, errb = {0};
    if (!rc) {
        double deadline = now_s() + timeout_s;
        r->timed_out = drain(out_p[0], err_p[0], &out, &errb, deadline);
        int st = 0;
        r->timed_out = r->timed_out || reap(pid, &st, deadline);
        r->status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
        r->signal = WIFSIGNALED(st) ? WTERMSIG(st) : 0;
    }
    close(out_p[0]);
    close(err_p[0]);
    if (!rc && (phev_buffer_put(&out, "", 0) || phev_buffer_put(&errb, "", 0)))
        rc = phev_fail(err, argv[0], "out of memory for the output of '%s'", argv[0]);
    r->out = out.data;
    r->err = errb.data;
    if (rc) phev_command_free(r);
    return rc;
}

void phev_command_free(phev_command_result *r) {
    free(r->out);
    free(r->err);
    r->out = r->err = NULL;
}

int phev_command_fail(phev_error *err, const char *field, char *const argv[],
                      const phev_command_result *r, double timeout_s) {
    char line[300] = "";
    if (r->err) {
        const char *s = r->err;
        while (*s == '\n' || *s == ' ') s++;
        snprintf(line, sizeof line, "%s", s);
        for (char *c = line; *c; c++)
            if (*c == '\n') *c = ' ';
        size_t n = strlen(line);
        while (n && line[n - 1] == ' ') line[--n] = '\0';
    }
    if (r->timed_out)
        return phev_fail(err, field, "%s timed out after %g s%s%s", argv[0], timeout_s,
                         *line ? ": " : "", line);
    if (r->signal)
        return phev_fail(err, field, "%s was killed by signal %d%s%s", argv[0], r->signal,
                         *line ? ": " : "", line);
    return phev_fail(err, field, "%s exited with status %d%s%s", argv[0], r->status,
                     *line ? ": " : "", *line ? line : " (no message)");
}
