#include "csv_out.h"

#include "csv_text.h"

static void flush(FILE *f, phev_csv_text *t) {
    if (t->text.data) fwrite(t->text.data, 1, t->text.len, f);
    phev_csv_free(t);
}

/* The header (want_header) or the values of obj, its columns its own leaf members. */
static void print(FILE *f, json_t *obj, int want_header) {
    phev_csv_columns c;
    json_t *rows = json_pack("[O]", obj);
    phev_csv_text t = {.lf = 1};
    if (rows && !phev_csv_columns_of(NULL, rows, &c)) {
        if (want_header)
            phev_csv_header(&t, (const char *const *)c.name, c.n);
        else
            phev_csv_row(&t, obj, (const char *const *)c.name, c.n);
        phev_csv_columns_free(&c);
    }
    json_decref(rows);
    flush(f, &t);
}

void phev_csv_print_header(FILE *f, json_t *obj) {
    print(f, obj, 1);
}

void phev_csv_print_row(FILE *f, json_t *obj) {
    print(f, obj, 0);
}

void phev_csv_print_arrays(FILE *f, json_t *obj) {
    phev_csv_text t = {.lf = 1};
    phev_csv_arrays(&t, obj);
    flush(f, &t);
}
