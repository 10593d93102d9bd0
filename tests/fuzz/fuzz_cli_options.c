/* libFuzzer harness (issue 15): the CLI's option values, as the parsers of `phevlife run` and
 * `compare` (cli/options.h), `sweep` and `replace-study` (their axis ranges, --bounds, --jobs,
 * --horizon-days), `bank` and `serve` read them. The input is the argument list, one argument per
 * line; the first byte chooses the command. Arguments that would read a file (a '/' or a .json/.csv
 * name) or generate a preset bank (--bank) are skipped: those readers have harnesses of their
 * own. The sweep, bank and serve parsers are static functions, so their files are compiled into
 * this harness (and left out of the library it links). */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "../../cli/bank_cmd.c"
#include "../../cli/sweep_cmd.c"
#include "../../server/serve.c"

#define MAX_ARGS 64

static int reads_files(const char *a) {
    size_t n = strlen(a);
    return strchr(a, '/') || !strcmp(a, "--bank") || !strcmp(a, "--show") ||
           (n >= 5 && (!strcmp(a + n - 5, ".json") || !strcmp(a + n - 4, ".csv")));
}

static void run_options(int argc, char **argv, int compare) {
    phev_cli_options o;
    phev_error err;
    phev_cli_parse(compare ? &phev_doc_compare : &phev_doc_run, argc, argv, compare, &o, &err);
    phev_cli_options_free(&o);
}

static void sweep_options(int argc, char **argv) {
    sweep_args a;
    phev_cli_options o;
    phev_error err;
    parse_sweep_args(argc, argv, &a, &o, &err);
    phev_cli_options_free(&o);
    free_args(&a);
}

static void study_options(int argc, char **argv) {
    replace_args r = {.jobs = 1};
    phev_slurm_args_init(&r.slurm);
    phev_cli_options o;
    phev_cli_init(&o, 0);
    phev_error err;
    parse_replace_args(argc, argv, &r, &o, &err);
    phev_cli_options_free(&o);
    free(r.thr);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    if (size < 1) return 0;
    int command = data[0] % 6;
    char *text = malloc(size);
    memcpy(text, data + 1, size - 1);
    text[size - 1] = '\0';
    char *argv[MAX_ARGS + 1];
    int argc = 0, skip = 0;
    for (char *save = NULL, *a = strtok_r(text, "\n", &save); a && argc < MAX_ARGS;
         a = strtok_r(NULL, "\n", &save)) {
        skip |= reads_files(a);
        argv[argc++] = a;
    }
    argv[argc] = NULL;
    if (!skip) {
        bank_args b;
        phev_error err;
        switch (command) {
        case 0:
        case 1:
            run_options(argc, argv, command);
            break;
        case 2:
            sweep_options(argc, argv);
            break;
        case 3:
            study_options(argc, argv);
            break;
        case 4:
            parse_args(argc, argv, &b, &err);
            break;
        default: {
            static phev_config c;
            parse_options(argc, argv, &c);
        }
        }
    }
    free(text);
    return 0;
}
