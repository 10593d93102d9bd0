/* External commands (sbatch, squeue, scontrol, scancel) run without a shell: posix_spawnp with
 * an argv, stdin from /dev/null, stdout and stderr captured, a time limit after which the command
 * is killed. Safe to call from any thread: the pipes are close-on-exec, so a command started by
 * another thread never holds them. */
#ifndef PHEV_COMMAND_H
#define PHEV_COMMAND_H

#include "error.h"

#define PHEV_COMMAND_MAX_OUTPUT (4 << 20) /* bytes kept of stdout and of stderr */

typedef struct {
    int status;    /* exit status; -1 when killed by a signal */
    int signal;    /* the signal, or 0 */
    int timed_out; /* killed at the time limit */
    char *out;     /* stdout, NUL-terminated (never NULL after a run) */
    char *err;     /* stderr, NUL-terminated */
} phev_command_result;

/* 0 when the command ran, whatever its exit status (in r, to free with phev_command_free); -1
 * when it could not be started (err names argv[0] and why, e.g. not on PATH). */
int phev_command_run(char *const argv[], double timeout_s, phev_command_result *r, phev_error *err);
void phev_command_free(phev_command_result *r);
/* Fails with field `field` and "sbatch exited with status 1: <stderr, one line>" (or "was
 * killed by signal 9", "timed out after 60 s"). */
int phev_command_fail(phev_error *err, const char *field, char *const argv[],
                      const phev_command_result *r, double timeout_s);

#endif
