/* main.c - the `ripples` command: dispatch to the subcommands (run_cmd.c,
 * bench.c, sweep.c, reproduce.c, analyze_cmd.c, render_cmd.c). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench.h"
#include "analyze_cmd.h"
#include "manpage.h"
#include "omp_policy.h"
#include "render_cmd.h"
#include "reproduce.h"
#include "run.h"
#include "run_cmd.h"
#include "sweep.h"
#include "version.h"

static void usage_main(FILE *f)
{
    fprintf(f,
            "usage: ripples COMMAND [OPTIONS]\n"
            "\n"
            "Wind-blown sand ripples: the Nishimori-Ouchi (NO) and Saltation-Creep-Avalanche\n"
            "(SCA) models of Caps & Vandewalle, Phys. Rev. E 64, 041302 (2001).\n"
            "\n"
            "commands:\n"
            "  run        run one simulation into a run folder (ripples run --help)\n"
            "  bench      benchmark sim_advance: rates, speedups, verification\n"
            "             (ripples bench --help)\n"
            "  sweep      run a parameter sweep into one folder, resumable\n"
            "             (ripples sweep --help)\n"
            "  reproduce  run and judge every claim of the paper (ripples reproduce --help)\n"
            "  analyze    measure a saved lattice: wavelength, crests, sigma\n"
            "             (ripples analyze --help)\n"
            "  render     re-render a saved lattice as a PNG (ripples render --help)\n"
            "  version    print the version and build\n"
            "  man        print the manual page ripples.1 (roff; make install installs it)\n"
            "  help [CMD] this text, or the help of CMD (ripples help run)\n"
            "\n"
            "Every option of every command takes --opt value or --opt=value.\n");
}

/* Runs the command argv[1] with the arguments after it; `ripples help CMD
 * [ARGS]` is `ripples CMD [ARGS] --help` (help bench --accuracy). */
static int dispatch(int argc, char **argv)
{
    if (argc < 2) {
        usage_main(stderr);
        return EXIT_USAGE;
    }
    const char *cmd = argv[1];
    if (strcmp(cmd, "help") == 0 && argc >= 3 && strcmp(argv[2], "help") != 0) {
        char *sub[8] = {argv[0]}; /* "help bench --accuracy": "bench --accuracy --help" */
        int n = 1;
        for (int i = 2; i < argc && n < 6; i++)
            sub[n++] = argv[i];
        sub[n++] = "--help";
        sub[n] = NULL;
        return dispatch(n, sub);
    }
    if (strcmp(cmd, "run") == 0)
        return run_main(argc - 2, argv + 2);
    if (strcmp(cmd, "bench") == 0)
        return bench_main(argc - 2, argv + 2);
    if (strcmp(cmd, "render") == 0)
        return render_main(argc - 2, argv + 2);
    if (strcmp(cmd, "sweep") == 0)
        return sweep_main(argc - 2, argv + 2, argv[0]);
    if (strcmp(cmd, "reproduce") == 0)
        return reproduce_main(argc - 2, argv + 2, argv[0]);
    if (strcmp(cmd, "analyze") == 0 || strcmp(cmd, "analyse") == 0)
        return analyze_main(argc - 2, argv + 2);
    if (strcmp(cmd, "version") == 0 || strcmp(cmd, "--version") == 0 || strcmp(cmd, "-V") == 0) {
        printf("ripples %s\n%s\n", RIPPLES_VERSION, ripples_build());
        return EXIT_OK;
    }
    if (strcmp(cmd, "man") == 0) { /* make install's ripples.1 */
        manpage_write(stdout);
        return EXIT_OK;
    }
    if (strcmp(cmd, "help") == 0 || strcmp(cmd, "--help") == 0 || strcmp(cmd, "-h") == 0) {
        usage_main(stdout);
        return EXIT_OK;
    }
    fprintf(stderr, "ripples: unknown command '%s'\n\n", cmd);
    usage_main(stderr);
    return EXIT_USAGE;
}

int main(int argc, char **argv)
{
    omp_policy_default(argv); /* before any parallel region: may re-execute */
    return dispatch(argc, argv);
}
