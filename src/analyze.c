/* analyze.c - `ripples analyze`: reads a .npy lattice and prints its ripple
 * measurements (analysis.h) and whole-lattice observables (observe.h). */
#include "analyze.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "analysis.h"
#include "lattice.h"
#include "npy.h"
#include "observe.h"

static void usage(FILE *f)
{
    fprintf(f,
            "usage: ripples analyze FILE.npy [--prominence P]\n"
            "\n"
            "Prints one 'name = value' line per measurement of the lattice in FILE.npy\n"
            "(float64, shape (H, W), e.g. a run's final.npy); definitions in\n"
            "docs/observables.md.\n"
            "  --prominence P   least crest prominence, height units (default: half the\n"
            "                   rms roughness, which ignores cell-scale noise)\n");
}

int analyze_main(int argc, char **argv)
{
    const char *path = NULL;
    double prom = -1.0;
    for (int i = 0; i < argc; i++) {
        if (strcmp(argv[i], "-h") == 0 || strcmp(argv[i], "--help") == 0) {
            usage(stdout);
            return 0;
        } else if (strcmp(argv[i], "--prominence") == 0 && i + 1 < argc) {
            char *end;
            prom = strtod(argv[++i], &end);
            if (*end != '\0' || !(prom >= 0)) {
                fprintf(stderr, "ripples analyze: --prominence '%s' is not a number >= 0\n", argv[i]);
                return 2;
            }
        } else if (argv[i][0] == '-') {
            fprintf(stderr, "ripples analyze: unknown option '%s' (ripples analyze --help)\n", argv[i]);
            return 2;
        } else if (!path) {
            path = argv[i];
        } else {
            fprintf(stderr, "ripples analyze: one FILE.npy at a time ('%s' is extra)\n", argv[i]);
            return 2;
        }
    }
    if (!path) {
        usage(stderr);
        return 2;
    }
    double *h = NULL;
    int H, W;
    char err[2048];
    if (npy_read(path, &h, &H, &W, err, sizeof err) != 0) {
        fprintf(stderr, "ripples analyze: %s\n", err);
        return 2;
    }
    lattice L;
    if (lattice_init(&L, W, H) != 0) {
        fprintf(stderr, "ripples analyze: out of memory for a %d x %d lattice\n", W, H);
        free(h);
        return 2;
    }
    lattice_import(&L, h);
    observables o;
    observe(&L, &o);
    if (prom < 0)
        prom = 0.5 * o.rough;
    double k = 0, smean = 0, ssd = 0;
    int nrip = 0;
    const double lambda = analysis_wavelength(h, W, H, &k);
    const double density = analysis_crest_density(h, W, H, prom);
    const int sig = analysis_sigma(h, W, H, prom, &smean, &ssd, &nrip);

    printf("file = %s\nW = %d\nH = %d\n", path, W, H);
    printf("wavelength = %.6g\nwavenumber = %.6g\n", lambda, k);
    printf("density = %.6g\ncrests = %.6g\n", density, density * W);
    printf("prominence = %.6g\n", prom);
    if (sig == 0)
        printf("sigma = %.6g\nsigma_sd = %.6g\nripples = %d\n", smean, ssd, nrip);
    else
        printf("sigma = nan\nsigma_sd = nan\nripples = 0\n");
    printf("relief = %.6g\nhmax = %.6g\nhmin = %.6g\nrough = %.6g\nmass = %.17g\n", o.relief,
           o.hmax, o.hmin, o.rough, o.mass);
    printf("max_bond_slope = %.6g\n", max_bond_slope(&L));
    lattice_free(&L);
    free(h);
    return 0;
}
