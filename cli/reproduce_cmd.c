/* `phevlife reproduce [paper1|paper2|paper3|sensitivities|all] [--quick] [--json]
 * [--threads N] [--write FILE]...`: the thesis's case studies beside its figures, as Markdown
 * tables (or JSON), optionally written into the marked blocks of files (docs/validation.md,
 * README.md). */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "day_json.h"
#include "options.h"
#include "progress.h"
#include "reproduce.h"

#define MAX_TABLES 4
#define MAX_WRITES 4
#define BLOCK_MAX (256 * 1024)

static const phev_opt reproduce_opts[] = {
    {"--quick", NULL, "coarse grids, short horizons, lives projected: checks the machinery"},
    {"--json", NULL, "the tables as one JSON object"},
    {"--threads", "N", "optimiser threads (1 to 64; default 2; the figures do not depend on it)"},
    {"--write", "FILE", "fill the file's <!-- reproduce:NAME --> blocks (up to 4 files)"},
    {NULL, NULL, NULL},
};
static const phev_opt_group reproduce_groups[] = {
    {"options", reproduce_opts},
    {"progress", phev_cli_quiet_opt},
    {"help", phev_help_opts},
    {NULL, NULL},
};
const phev_cmd_doc phev_doc_reproduce = {
    "reproduce", "[paper1|paper2|paper3|sensitivities|all] [options]",
    "The thesis's case studies with its settings, one table per paper (thesis figure, ours,\n"
    "ratio, a reason per difference) and the sensitivities (docs/validation.md).\n",
    "CASE", reproduce_groups};

typedef struct {
    const char *which;
    int quick, json, threads, quiet;
    int n_writes;
    const char *writes[MAX_WRITES];
} repro_args;

/* A growing text buffer. */
typedef struct {
    char *s;
    size_t n, cap;
} text;

static void put(text *t, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void put(text *t, const char *fmt, ...) {
    va_list ap;
    for (;;) {
        va_start(ap, fmt);
        int need = vsnprintf(t->s ? t->s + t->n : NULL, t->s ? t->cap - t->n : 0, fmt, ap);
        va_end(ap);
        if (need < 0) return;
        if (t->s && t->n + (size_t)need < t->cap) {
            t->n += (size_t)need;
            return;
        }
        size_t cap = (t->cap ? 2 * t->cap : 4096) + (size_t)need;
        char *s = realloc(t->s, cap);
        if (!s) return;
        t->s = s;
        t->cap = cap;
    }
}

static void number(text *t, double v, int decimals, const char *unit) {
    if (isnan(v))
        put(t, "-");
    else
        put(t, "%.*f%s%s", decimals, v, *unit && strcmp(unit, "%") && strcmp(unit, ":1") ? " " : "",
            unit);
}

static void ratio(text *t, double ours, double thesis) {
    if (isnan(ours) || isnan(thesis) || thesis == 0.0)
        put(t, "-");
    else
        put(t, "%.2f", ours / thesis);
}

static void table_markdown(text *t, const phev_repro_table *tb, int quick) {
    put(t, "%s\n\n", tb->setup);
    put(t, "| figure | thesis | ours | ours / thesis | why they differ |\n");
    put(t, "| --- | --- | --- | --- | --- |\n");
    for (int i = 0; i < tb->n_rows; i++) {
        const phev_repro_row *r = &tb->rows[i];
        put(t, "| %s | ", r->figure);
        number(t, r->thesis, r->decimals, r->unit);
        put(t, " | ");
        number(t, r->ours, r->decimals, r->unit);
        put(t, " | ");
        ratio(t, r->ours, r->thesis);
        put(t, " | %s |\n", quick ? "quick run: a check of the machinery" : r->reason);
    }
    put(t, "\nComputed in %.1f s wall (`phevlife reproduce %s%s`).\n", tb->wall_s, tb->name,
        quick ? " --quick" : "");
}

static void headline_markdown(text *t, const phev_repro_table *tables, int n) {
    put(t, "| case | strategy | thesis life (d) | ours (d) | ours / thesis |\n");
    put(t, "| --- | --- | --- | --- | --- |\n");
    for (int k = 0; k < n; k++)
        for (int i = 0; i < tables[k].n_rows; i++) {
            const phev_repro_row *r = &tables[k].rows[i];
            if (!r->headline) continue;
            char who[128];
            snprintf(who, sizeof who, "%s", r->figure);
            char *colon = strchr(who, ':');
            if (colon) *colon = '\0';
            put(t, "| %s | %s | %.0f | %.0f | ", tables[k].name, who, r->thesis, r->ours);
            ratio(t, r->ours, r->thesis);
            put(t, " |\n");
        }
}

static json_t *table_json(const phev_repro_table *tb) {
    json_t *rows = json_array();
    for (int i = 0; i < tb->n_rows; i++) {
        const phev_repro_row *r = &tb->rows[i];
        double q = !isnan(r->thesis) && r->thesis != 0.0 ? r->ours / r->thesis : NAN;
        json_array_append_new(
            rows,
            json_pack("{s:s, s:s, s:o, s:o, s:o, s:b, s:s}", "figure", r->figure, "unit", r->unit,
                      "thesis", phev_json_number(r->thesis), "ours", phev_json_number(r->ours),
                      "ratio", phev_json_number(q), "headline", r->headline, "reason", r->reason));
    }
    return json_pack("{s:s, s:s, s:s, s:f, s:o}", "name", tb->name, "title", tb->title, "setup",
                     tb->setup, "wall_s", tb->wall_s, "rows", rows);
}

/* Replaces the text between "<!-- reproduce:NAME -->" and "<!-- /reproduce:NAME -->". */
static int replace_block(char **doc, const char *name, const char *body, const char *path,
                         phev_error *err) {
    char open_tag[64], close_tag[64];
    snprintf(open_tag, sizeof open_tag, "<!-- reproduce:%s -->", name);
    snprintf(close_tag, sizeof close_tag, "<!-- /reproduce:%s -->", name);
    char *a = strstr(*doc, open_tag), *b = a ? strstr(a, close_tag) : NULL;
    if (!a || !b) return 0; /* this file does not quote that block */
    (void)path;
    (void)err;
    size_t head = (size_t)(a - *doc) + strlen(open_tag), tail_len = strlen(b);
    size_t len = head + 1 + strlen(body) + tail_len + 1;
    char *out = malloc(len);
    if (!out) return phev_fail(err, "--write", "out of memory");
    snprintf(out, len, "%.*s\n%s%s", (int)head, *doc, body, b);
    free(*doc);
    *doc = out;
    return 1;
}

typedef struct {
    const char *name;
    char *body;
} block;

static int write_blocks(const char *path, const block *blocks, int n, phev_error *err) {
    char *doc = phev_read_file(path, 16L << 20, "--write", err);
    if (!doc) return -1;
    int found = 0;
    for (int i = 0; i < n; i++) {
        int rc = replace_block(&doc, blocks[i].name, blocks[i].body, path, err);
        if (rc < 0) {
            free(doc);
            return -1;
        }
        found += rc;
    }
    int rc = 0;
    if (!found) {
        rc = phev_fail(err, "--write",
                       "'%s' has no <!-- reproduce:NAME --> block for these "
                       "tables",
                       path);
    } else {
        FILE *f = fopen(path, "w");
        if (!f || fputs(doc, f) < 0 || fclose(f))
            rc = phev_fail(err, "--write", "cannot write '%s': %s", path, strerror(errno));
    }
    free(doc);
    return rc;
}

static int parse_args(int argc, char **argv, repro_args *a, phev_error *err) {
    memset(a, 0, sizeof *a);
    a->which = "all";
    a->threads = 2;
    phev_args args;
    phev_args_init(&args, &phev_doc_reproduce, argc, argv);
    const phev_opt *opt;
    const char *val;
    int rc, words = 0;
    while ((rc = phev_args_next(&args, &opt, &val, err)) == 1) {
        const char *o = opt ? opt->name : "";
        if (!opt) {
            if (words++)
                return phev_fail(err, val,
                                 "one case only (paper1, paper2, paper3, "
                                 "sensitivities, all)");
            a->which = val;
        } else if (!strcmp(o, "--quick")) {
            a->quick = 1;
        } else if (!strcmp(o, "--json")) {
            a->json = 1;
        } else if (!strcmp(o, "--quiet")) {
            a->quiet = 1;
        } else if (!strcmp(o, "--threads")) {
            char *end;
            long v = strtol(val, &end, 10);
            if (*end || end == val || v < 1 || v > 64)
                return phev_fail(err, "--threads", "must be 1 to 64");
            a->threads = (int)v;
        } else {
            if (a->n_writes == MAX_WRITES)
                return phev_fail(err, "--write", "at most %d files", MAX_WRITES);
            a->writes[a->n_writes++] = val;
        }
    }
    if (rc < 0) return -1;
    if (strcmp(a->which, "all")) {
        int known = 0;
        for (const char *const *n = phev_repro_names; *n; n++) known |= !strcmp(*n, a->which);
        if (!known)
            return phev_fail(err, "/paper",
                             "unknown case '%s' (paper1, paper2, paper3, "
                             "sensitivities, all)",
                             a->which);
    }
    return 0;
}

static void emit(const repro_args *a, const phev_repro_table *tables, int n, double wall,
                 block *blocks, int *n_blocks) {
    *n_blocks = 0;
    text all = {NULL, 0, 0};
    for (int k = 0; k < n; k++) {
        text t = {NULL, 0, 0};
        table_markdown(&t, &tables[k], a->quick);
        if (!a->json) printf("## %s\n\n%s\n", tables[k].title, t.s);
        blocks[(*n_blocks)++] = (block){tables[k].name, t.s};
    }
    if (n == MAX_TABLES) {
        headline_markdown(&all, tables, 3);
        blocks[(*n_blocks)++] = (block){"headline", all.s};
        text tm = {NULL, 0, 0};
        put(&tm,
            "`phevlife reproduce%s` took %.0f s wall on this project's 2-core machine "
            "(%d optimiser threads):",
            a->quick ? " --quick" : "", wall, a->threads);
        for (int k = 0; k < n; k++)
            put(&tm, " %s %.0f s%s", tables[k].name, tables[k].wall_s, k + 1 < n ? "," : ".\n");
        blocks[(*n_blocks)++] = (block){"timing", tm.s};
        if (!a->json) printf("## Headline\n\n%s\n%s", all.s, tm.s);
    }
    if (a->json) {
        json_t *arr = json_array();
        for (int k = 0; k < n; k++) json_array_append_new(arr, table_json(&tables[k]));
        json_t *j = json_pack("{s:b, s:f, s:o}", "quick", a->quick, "wall_s", wall, "tables", arr);
        char *s = json_dumps(j, PHEV_JSON_FLAGS);
        puts(s);
        free(s);
        json_decref(j);
    }
}

int phev_cmd_reproduce(int argc, char **argv) {
    repro_args a;
    phev_error err = {{0}, {0}};
    if (parse_args(argc, argv, &a, &err)) return phev_cli_bad_input(err.field, err.message);
    phev_progress progress;
    phev_progress_begin(&progress, a.quiet, "reproduce", "days", 0);
    phev_repro_options o = {a.quick, a.threads, &progress.tick};
    static phev_repro_table tables[MAX_TABLES];
    int n = 0, cases = 0;
    double wall = 0.0;
    for (const char *const *name = phev_repro_names; *name; name++)
        cases += !strcmp(a.which, "all") || !strcmp(a.which, *name);
    for (const char *const *name = phev_repro_names; *name; name++) {
        if (strcmp(a.which, "all") && strcmp(a.which, *name)) continue;
        char what[48];
        snprintf(what, sizeof what, "reproduce %s (%d of %d)", *name, n + 1, cases);
        phev_progress_label(&progress, what);
        phev_progress_fraction(&progress, (double)n / cases);
        if (phev_reproduce(*name, &o, &tables[n], &err)) {
            phev_progress_end(&progress);
            fprintf(stderr, "phevlife: %s: %s\n", err.field, err.message);
            return 1;
        }
        wall += tables[n++].wall_s;
    }
    phev_progress_end(&progress);
    block blocks[MAX_TABLES + 2];
    int n_blocks;
    emit(&a, tables, n, wall, blocks, &n_blocks);
    int rc = 0;
    for (int i = 0; i < a.n_writes && !rc; i++)
        if (write_blocks(a.writes[i], blocks, n_blocks, &err))
            rc = phev_cli_bad_input(err.field, err.message);
    for (int i = 0; i < n_blocks; i++) free(blocks[i].body);
    return rc;
}
