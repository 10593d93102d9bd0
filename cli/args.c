#include "args.h"

#include <string.h>

const phev_opt phev_help_opts[] = {
    {"--help", NULL, "this help (also -h)"},
    {NULL, NULL, NULL},
};

void phev_args_init(phev_args *a, const phev_cmd_doc *doc, int argc, char **argv) {
    a->doc = doc;
    a->argc = argc;
    a->argv = argv;
    a->i = 0;
}

static const phev_opt *find(const phev_cmd_doc *doc, const char *name) {
    for (const phev_opt_group *g = doc->groups; g->title; g++)
        for (const phev_opt *o = g->opts; o->name; o++)
            if (!strcmp(o->name, name)) return o;
    return NULL;
}

static int is_help(const char *word) {
    return !strcmp(word, "--help") || !strcmp(word, "-h");
}

int phev_args_next(phev_args *a, const phev_opt **opt, const char **val, phev_error *err) {
    *opt = NULL;
    *val = NULL;
    if (a->i >= a->argc) return 0;
    const char *word = a->argv[a->i++];
    if (word[0] != '-' || !word[1]) {
        if (!a->doc->positional)
            return phev_fail(err, word, "unexpected argument (phevlife %s --help)", a->doc->name);
        *val = word;
        return 1;
    }
    const phev_opt *o = find(a->doc, is_help(word) ? "--help" : word);
    if (!o)
        return phev_fail(err, word, "unknown option (phevlife %s --help lists them)", a->doc->name);
    if (o == phev_help_opts) /* main() answers it before any command parses */
        return phev_fail(err, word, "phevlife %s --help prints the help", a->doc->name);
    *opt = o;
    if (!o->value) return 1;
    if (a->i >= a->argc) return phev_fail(err, word, "needs a value (%s %s)", o->name, o->value);
    *val = a->argv[a->i++];
    return 1;
}

int phev_args_wants_help(const phev_cmd_doc *doc, int argc, char **argv) {
    for (int i = 0; i < argc; i++) {
        if (is_help(argv[i])) return 1;
        const phev_opt *o = argv[i][0] == '-' ? find(doc, argv[i]) : NULL;
        if (o && o->value) i++; /* its value, whatever it reads */
    }
    return 0;
}

void phev_args_print_help(const phev_cmd_doc *doc, FILE *f) {
    fprintf(f, "usage: phevlife %s %s\n\n%s", doc->name, doc->synopsis, doc->about);
    for (const phev_opt_group *g = doc->groups; g->title; g++) {
        fprintf(f, "\n%s:\n", g->title);
        for (const phev_opt *o = g->opts; o->name; o++) {
            char head[64];
            snprintf(head, sizeof head, "%s%s%s", o->name, o->value ? " " : "",
                     o->value ? o->value : "");
            if (strlen(head) <= 24)
                fprintf(f, "  %-24s %s\n", head, o->help);
            else
                fprintf(f, "  %s\n  %-24s %s\n", head, "", o->help);
        }
    }
}
