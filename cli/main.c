/* phevlife: lifetime-optimal power split of a fuel-cell plug-in hybrid (see README.md). */
#include <stdio.h>
#include <string.h>

#include "commands.h"
#include "serve.h"

typedef struct {
    const phev_cmd_doc *doc; /* NULL: the command prints its own help (serve) */
    const char *name;
    int (*fn)(int argc, char **argv);
} command;

static const command commands[] = {
    {&phev_doc_run, "run", phev_cmd_run},
    {&phev_doc_compare, "compare", phev_cmd_compare},
    {&phev_doc_reproduce, "reproduce", phev_cmd_reproduce},
    {&phev_doc_presets, "presets", phev_cmd_presets},
    {&phev_doc_bank, "bank", phev_cmd_bank},
    {&phev_doc_range, "range", phev_cmd_range},
    {&phev_doc_sweep, "sweep", phev_cmd_sweep},
    {&phev_doc_replace_study, "replace-study", phev_cmd_replace_study},
    {&phev_doc_task, "task", phev_cmd_task},
    {&phev_doc_collect, "collect", phev_cmd_collect},
    {NULL, "serve", phev_cmd_serve},
};
#define N_COMMANDS ((int)(sizeof commands / sizeof commands[0]))

static void usage(FILE *f) {
    fputs("usage: phevlife COMMAND [options]\n", f);
    for (int i = 0; i < N_COMMANDS; i++) {
        const phev_cmd_doc *d = commands[i].doc;
        const char *synopsis = d ? d->synopsis : "[--port 8080] [--db var/phevlife.db] [options]";
        /* the first line of a synopsis (bank has two forms) */
        int len = (int)strcspn(synopsis, "\n");
        fprintf(f, "  %-13s %.*s\n", commands[i].name, len, synopsis);
    }
    fputs("`phevlife COMMAND --help` lists a command's options; README.md has the rest.\n", f);
}

int main(int argc, char **argv) {
    if (argc < 2 || !strcmp(argv[1], "--help") || !strcmp(argv[1], "-h")) {
        usage(argc < 2 ? stderr : stdout);
        return argc < 2 ? 2 : 0;
    }
    for (int i = 0; i < N_COMMANDS; i++) {
        const command *c = &commands[i];
        if (strcmp(argv[1], c->name)) continue;
        if (c->doc && phev_args_wants_help(c->doc, argc - 2, argv + 2)) {
            phev_args_print_help(c->doc, stdout);
            return 0;
        }
        return c->fn(argc - 2, argv + 2);
    }
    fprintf(stderr, "phevlife: %s: unknown command\n", argv[1]);
    usage(stderr);
    return 2;
}
