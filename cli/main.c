/* phevlife: lifetime-optimal power split of a fuel-cell plug-in hybrid (see README.md). */
#include <stdio.h>
#include <string.h>

#include "commands.h"
#include "serve.h"

static void usage(FILE *f) {
    fputs(
        "usage: phevlife COMMAND [options]\n"
        "  serve    [--port 8080] [--db var/phevlife.db] [--workers N] [--admin-token-file F]\n"
        "           [--max-body BYTES] (see server/README.md)\n"
        "  run      --vehicle V --cycle C|--bank B --strategy S [--prices P] [--days N]\n"
        "           [--dp decision_s=200,soc_points=N,u_points=N,kernel=auto,reuse_tol=0]\n"
        "           [--threads N]\n"
        "           [--objective linear|quadratic] [--schedule u1,u2,...]\n"
        "           [--strategy-params k=v,...] [--replace-at DELTA] [--profile]\n"
        "  compare  --vehicle V --cycle C|--bank B [--strategies ddp,sr,cdcs,unmanaged] [--json]\n"
        "  presets  [--show NAME]\n"
        "  bank     --seed-cycle C --count N --target-km KM --seed S [--speed-bin-kmh B]\n"
        "           [--accel-bin A] --out BANK.json\n"
        "  bank     --show BANK.json|NAME [--index I --csv]\n"
        "  range    --vehicle V [--cycle udds] [--soc-stop S]\n"
        "  sweep    --vehicle V --cycle C|--bank B [--strategies ddp,cdcs] [--h2 1:10:0.5]\n"
        "           [--battery 500:3000:100] [--grid 0.10,0.12] [--fc L] [--cells-parallel L]\n"
        "           [--fc-power-kw L] [--horizon day|lifetime] [--bounds LO:HI] [--out F] [--csv]\n"
        "           [--jobs N] [SLURM]\n"
        "  replace-study --vehicle V --cycle C|--bank B --strategy S\n"
        "           [--thresholds 0.5:0.95:0.05] [--horizon-days N] [--jobs N] [--out F] [--csv]\n"
        "           [SLURM]\n"
        "  reproduce [paper1|paper2|paper3|sensitivities|all] [--quick] [--json] [--threads N]\n"
        "           [--write FILE]\n"
        "     SLURM: --slurm --slurm-spool DIR [--slurm-partition P] [--slurm-account A]\n"
        "           [--slurm-max-array N] [--slurm-extra \"...\"] [--slurm-chunk K]\n"
        "           [--slurm-cpus N] [--slurm-retries N] [--wait | --slurm-dry-run]\n"
        "           (see docs/slurm.md)\n"
        "  task     --spool DIR [--index I]   one array task of a spool (I: SLURM_ARRAY_TASK_ID)\n"
        "  collect  DIR [--out F.json] [--csv] [--wait] [--slurm-retries N]\n"
        "See README.md for every option.\n",
        f);
}

int main(int argc, char **argv) {
    if (argc < 2 || !strcmp(argv[1], "--help") || !strcmp(argv[1], "-h")) {
        usage(argc < 2 ? stderr : stdout);
        return argc < 2 ? 2 : 0;
    }
    const char *cmd = argv[1];
    if (!strcmp(cmd, "serve")) return phev_cmd_serve(argc - 2, argv + 2);
    if (!strcmp(cmd, "run")) return phev_cmd_run(argc - 2, argv + 2);
    if (!strcmp(cmd, "compare")) return phev_cmd_compare(argc - 2, argv + 2);
    if (!strcmp(cmd, "presets")) return phev_cmd_presets(argc - 2, argv + 2);
    if (!strcmp(cmd, "bank")) return phev_cmd_bank(argc - 2, argv + 2);
    if (!strcmp(cmd, "range")) return phev_cmd_range(argc - 2, argv + 2);
    if (!strcmp(cmd, "sweep")) return phev_cmd_sweep(argc - 2, argv + 2);
    if (!strcmp(cmd, "replace-study")) return phev_cmd_replace_study(argc - 2, argv + 2);
    if (!strcmp(cmd, "reproduce")) return phev_cmd_reproduce(argc - 2, argv + 2);
    if (!strcmp(cmd, "task")) return phev_cmd_task(argc - 2, argv + 2);
    if (!strcmp(cmd, "collect")) return phev_cmd_collect(argc - 2, argv + 2);
    fprintf(stderr, "phevlife: unknown command '%s'\n", cmd);
    usage(stderr);
    return 2;
}
