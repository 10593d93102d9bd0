/* Each command's options in one table that drives both the parsing of its argv and its --help:
 * an option that takes a value names it (a metavariable), a flag names none, so every command
 * reads `--csv`, `--json`, `--quiet` ... the same way and no second list can drift from it. */
#ifndef PHEV_CLI_ARGS_H
#define PHEV_CLI_ARGS_H

#include <stdio.h>

#include "error.h"

typedef struct {
    const char *name;  /* "--days" */
    const char *value; /* "N": the option takes a value; NULL: a flag */
    const char *help;  /* one line */
} phev_opt;

/* A titled list of options, ended by {NULL}. Commands share groups (the run options, the Slurm
 * options). */
typedef struct {
    const char *title;
    const phev_opt *opts;
} phev_opt_group;

typedef struct {
    const char *name;             /* "run" */
    const char *synopsis;         /* after "phevlife NAME " */
    const char *about;            /* a paragraph, lines ended by '\n' */
    const char *positional;       /* "DIR", "CASE": a word that is no option; NULL: none */
    const phev_opt_group *groups; /* ended by {NULL} */
} phev_cmd_doc;

/* Walks argv by the command's table. */
typedef struct {
    const phev_cmd_doc *doc;
    int argc;
    char **argv;
    int i;
} phev_args;

void phev_args_init(phev_args *a, const phev_cmd_doc *doc, int argc, char **argv);
/* The next option into *opt and its value (NULL for a flag) into *val, or a positional word
 * (*opt NULL, *val the word). 1 while there is one, 0 at the end, -1 with err naming the
 * option when it is unknown or its value is missing. */
int phev_args_next(phev_args *a, const phev_opt **opt, const char **val, phev_error *err);

/* Whether argv asks for --help (or -h) where an option may stand (not as an option's value). */
int phev_args_wants_help(const phev_cmd_doc *doc, int argc, char **argv);
/* The synopsis, the paragraph and every option of the command. */
void phev_args_print_help(const phev_cmd_doc *doc, FILE *f);

/* The option group every command has: --help. */
extern const phev_opt phev_help_opts[];

#endif
