/* render_cmd.c - `ripples render FILE.npy --out IMAGE.png`: re-renders a saved
 * lattice with other settings than the run's frames. */
#include "render_cmd.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cliopt.h"
#include "config.h"
#include "run.h"
#include "frames.h"
#include "npy.h"
#include "render.h"
#include "version.h"

static const cli_opt RENDER_OPTS[] = {
    {"out", 0, CLI_STR, "IMAGE.png", 0, 0, 0,
     "the image to write (required; written atomically)"},
    {"zoom", 0, CLI_INT, "N", 1, 64, 0, "integer pixels per cell, 1..64 (default 4)"},
    {"vmin", 0, CLI_DOUBLE, "V", -1e300, 1e300, 0,
     "fixed colour scale, with --vmax V (default: the\n"
     "lattice's range)"},
    {"vmax", 0, CLI_DOUBLE, "V", -1e300, 1e300, 0, "the top of the fixed colour scale"},
    {"no-shade", 0, CLI_FLAG, NULL, 0, 0, 0, "plain colour map, no hillshade"},
    {"profile-row", 0, CLI_INT, "Y", 0, 65534, 0, "draw the profile of row Y below the map"},
    {"crop", 0, CLI_STR, "X,Y,W,H", 0, 0, 0, "render only this window (periodic)"},
    {"no-annotate", 0, CLI_FLAG, NULL, 0, 0, 0,
     "the bare map: no strip with the colour bar, its height\n"
     "ticks and the caption"},
    {"annotate", 0, CLI_FLAG, NULL, 0, 0, 0, "keep the strip (the default)"},
    {"help", 'h', CLI_FLAG, NULL, 0, 0, 0, "this text"},
    {NULL, 0, 0, NULL, 0, 0, 0, NULL},
};

static void usage(FILE *f)
{
    fprintf(f,
            "usage: ripples render FILE.npy --out IMAGE.png [OPTIONS]\n"
            "\n"
            "Renders a saved lattice (float64, shape (H, W), e.g. final.npy) as a PNG:\n"
            "viridis colour map of height, hillshaded with light from upwind.\n");
    cli_print_options(f, RENDER_OPTS, 25);
    fprintf(f, "The PNG's text chunks hold vmin, vmax and scale (docs/frames.md).\n");
}

static const cli_spec RENDER_SPEC = {"ripples render", RENDER_OPTS, 1, "FILE.npy", usage};

/* Contract in render_cmd.h. */
const cli_spec *render_cli_spec(void)
{
    return &RENDER_SPEC;
}

/* The captions of a render's strip: the colour scale, with t at the end of
 * the run for the final.npy of a run folder; then the file, and, when a
 * params.ini of the same size lies beside it, the model line of the run's
 * frames. */
static void render_captions(const char *in, int W, int H, const render_opts *o, char *cap0,
                            size_t n0, char *cap1, size_t n1)
{
    char ini[RIPPLES_PATH_MAX + 16], err[256], model[512] = "";
    const char *slash = strrchr(in, '/');
    const char *base = slash ? slash + 1 : in;
    const char *scale = o->vmin < o->vmax ? "fixed" : "lattice";
    snprintf(ini, sizeof ini, "%.*s%sparams.ini", slash ? (int)(slash - in) : 0, in,
             slash ? "/" : "");
    ripples_params p;
    params_defaults(&p);
    const int have = access(ini, R_OK) == 0 && config_load_file(&p, ini, err, sizeof err) == 0 &&
                     p.W == W && p.H == H;
    if (have)
        frames_caption(&p, model, sizeof model);
    if (have && strcmp(base, "final.npy") == 0)
        snprintf(cap0, n0, "t = %llu (%.4g MCS), colour scale: %s", (unsigned long long)p.iters,
                 (double)p.iters / ((double)W * H), scale);
    else
        snprintf(cap0, n0, "%d x %d, colour scale: %s", W, H, scale);
    snprintf(cap1, n1, "%s%s%s", base, model[0] ? ", " : "", model);
}

/* Parses --crop "X,Y,W,H" into o: four whole numbers in [0, 65535], in the
 * number syntax of every option (render_rgb checks the window against the
 * lattice).  Returns 0 or -1. */
static int parse_crop(const char *s, render_opts *o)
{
    static const cli_opt part = {"crop", 0, CLI_INT, NULL, 0, 65535, 0, NULL};
    int *f[4] = {&o->crop_x, &o->crop_y, &o->crop_w, &o->crop_h};
    char buf[64], err[160];
    for (int k = 0; k < 4; k++) {
        const size_t len = strcspn(s, ",");
        if (len == 0 || len >= sizeof buf || (k < 3) != (s[len] == ','))
            return -1;
        memcpy(buf, s, len);
        buf[len] = '\0';
        cli_item it;
        if (cli_convert(&part, buf, &it, err, sizeof err) != 0)
            return -1;
        *f[k] = it.i;
        s += len + (k < 3);
    }
    return 0;
}

/* Contract in render_cmd.h. */
int render_main(int argc, char **argv)
{
    const char *in = NULL, *out = NULL;
    render_opts o;
    render_opts_default(&o);
    o.zoom = 4;
    o.annotate = 1;
    int scale = 0; /* bit 0: --vmin given, bit 1: --vmax */
    cli_args a;
    int rc = cli_parse(&RENDER_SPEC, argc, argv, &a);
    for (int i = 0; rc == CLI_GO && i < a.n; i++) {
        const cli_item *it = &a.item[i];
        if (!it->opt)
            in = it->arg;
        else if (cli_is(it, "out"))
            out = it->arg;
        else if (cli_is(it, "zoom"))
            o.zoom = it->i;
        else if (cli_is(it, "vmin"))
            o.vmin = it->d, scale |= 1;
        else if (cli_is(it, "vmax"))
            o.vmax = it->d, scale |= 2;
        else if (cli_is(it, "no-shade"))
            o.shade = 0;
        else if (cli_is(it, "annotate") || cli_is(it, "no-annotate"))
            o.annotate = cli_is(it, "annotate");
        else if (cli_is(it, "profile-row"))
            o.profile_row = it->i;
        else if (cli_is(it, "crop") && parse_crop(it->arg, &o) != 0) {
            fprintf(stderr, "ripples render: --crop '%s': expected X,Y,W,H, four integers "
                    "from 0 to 65535\n", it->arg);
            rc = EXIT_USAGE;
        }
    }
    cli_free(&a); /* in and out point into argv */
    if (rc != CLI_GO)
        return rc == CLI_HELP ? 0 : EXIT_USAGE;
    if (scale == 1 || scale == 2) {
        fprintf(stderr, "ripples render: a fixed colour scale needs both --vmin and --vmax "
                "(leave both out for the lattice's own range)\n");
        return 2;
    }
    if (scale == 3 && !(o.vmin < o.vmax)) {
        fprintf(stderr, "ripples render: --vmin %g must be below --vmax %g\n", o.vmin, o.vmax);
        return 2;
    }
    if (!in || !out) {
        fprintf(stderr, "ripples render: need FILE.npy and --out IMAGE.png\n\n");
        usage(stderr);
        return 2;
    }
    double *h = NULL;
    int H, W;
    char err[2048];
    if (npy_read(in, &h, &H, &W, err, sizeof err) != 0) {
        fprintf(stderr, "ripples render: %s\n", err);
        return 2;
    }
    char cap0[160], cap1[RIPPLES_PATH_MAX + 600];
    render_captions(in, W, H, &o, cap0, sizeof cap0, cap1, sizeof cap1);
    o.caption[0] = cap0;
    o.caption[1] = cap1;
    const char *keys[] = {"Software", "source"};
    const char *vals[] = {"ripples " RIPPLES_VERSION, in};
    int iw = 0, ih = 0;
    rc = 0;
    const int wr = render_png(out, h, W, H, &o, o.vmin < o.vmax ? "fixed" : "lattice", 2, keys,
                              vals, &iw, &ih, err, sizeof err);
    if (wr != 0) {
        fprintf(stderr, "ripples render: %s\n", err);
        rc = wr == -2 ? 2 : 1;
    } else {
        printf("wrote %s (%d x %d pixels)\n", out, iw, ih);
    }
    free(h);
    return rc;
}
