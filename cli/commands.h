/* The `phevlife` subcommands. Each returns the process exit status: 0 success, 1 a failure of
 * the computation, 2 bad input (with one line on stderr naming the field). */
#ifndef PHEV_CLI_COMMANDS_H
#define PHEV_CLI_COMMANDS_H

#include "args.h"

/* Each command's synopsis and option table (its parsing and its --help). */
extern const phev_cmd_doc phev_doc_run, phev_doc_compare, phev_doc_presets, phev_doc_bank,
    phev_doc_range, phev_doc_sweep, phev_doc_replace_study, phev_doc_reproduce, phev_doc_task,
    phev_doc_collect;

int phev_cmd_run(int argc, char **argv);
int phev_cmd_compare(int argc, char **argv);
int phev_cmd_presets(int argc, char **argv);
int phev_cmd_bank(int argc, char **argv);
int phev_cmd_range(int argc, char **argv);
int phev_cmd_sweep(int argc, char **argv);
int phev_cmd_replace_study(int argc, char **argv);
int phev_cmd_reproduce(int argc, char **argv);
int phev_cmd_task(int argc, char **argv);
int phev_cmd_collect(int argc, char **argv);

/* Prints "phevlife: FIELD: MESSAGE" and returns 2. */
int phev_cli_bad_input(const char *field, const char *message);

#endif
