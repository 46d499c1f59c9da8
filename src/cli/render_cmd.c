/* render_cmd.c - `ripples render FILE.npy --out IMAGE.png`: re-renders a saved
 * lattice with other settings than the run's frames. */
#include "render_cmd.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "config.h"
#include "frames.h"
#include "npy.h"
#include "render.h"
#include "version.h"

static void usage(FILE *f)
{
    fprintf(f,
            "usage: ripples render FILE.npy --out IMAGE.png [OPTIONS]\n"
            "\n"
            "Renders a saved lattice (float64, shape (H, W), e.g. final.npy) as a PNG:\n"
            "viridis colour map of height, hillshaded with light from upwind.\n"
            "  --out IMAGE.png        the image to write (required; written atomically)\n"
            "  --zoom N               integer pixels per cell, 1..64 (default 4)\n"
            "  --vmin V --vmax V      fixed colour scale (default: the lattice's range)\n"
            "  --no-shade             plain colour map, no hillshade\n"
            "  --profile-row Y        draw the profile of row Y below the map\n"
            "  --crop X,Y,W,H         render only this window (periodic)\n"
            "  --no-annotate          the bare map: no strip with the colour bar, its height\n"
            "                         ticks and the caption (--annotate, the default,\n"
            "                         keeps it)\n"
            "The PNG's text chunks hold vmin, vmax and scale (docs/frames.md).\n");
}

/* Parses a finite decimal option value (config_parse_number: no hex, inf
 * or nan); returns 0 or -1 after printing a message. */
static int num(const char *opt, const char *s, double *v)
{
    if (config_parse_number(s, v) != 0) {
        fprintf(stderr, "ripples render: %s '%s' is not a finite number\n", opt, s);
        return -1;
    }
    return 0;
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

/* Parses an integer option value in [lo, hi], checked before the
 * conversion to int (a double past INT_MAX does not convert); returns 0 or
 * -1 after printing a message. */
static int int_opt(const char *opt, const char *s, int lo, int hi, int *out)
{
    double v;
    if (num(opt, s, &v) != 0)
        return -1;
    if (v != floor(v) || v < lo || v > hi) {
        fprintf(stderr, "ripples render: %s %s out of range: an integer from %d to %d\n", opt, s,
                lo, hi);
        return -1;
    }
    *out = (int)v;
    return 0;
}

/* Parses --crop "X,Y,W,H" into o: four decimal integers in [0, 65535]
 * (sscanf's %d is undefined past INT_MAX; render_rgb checks the window
 * against the lattice).  Returns 0 or -1. */
static int parse_crop(const char *s, render_opts *o)
{
    int *f[4] = {&o->crop_x, &o->crop_y, &o->crop_w, &o->crop_h};
    for (int k = 0; k < 4; k++) {
        long v = 0;
        int digits = 0;
        for (; *s >= '0' && *s <= '9' && v <= 65535; s++, digits++)
            v = 10 * v + (*s - '0');
        if (!digits || v > 65535 || *s != (k < 3 ? ',' : '\0'))
            return -1;
        *f[k] = (int)v;
        s += k < 3;
    }
    return 0;
}

int render_main(int argc, char **argv)
{
    const char *in = NULL, *out = NULL;
    render_opts o;
    render_opts_default(&o);
    o.zoom = 4;
    o.annotate = 1;
    int scale = 0; /* bit 0: --vmin given, bit 1: --vmax */
    for (int i = 0; i < argc; i++) {
        const char *a = argv[i];
        const int has = i + 1 < argc;
        if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
            usage(stdout);
            return 0;
        } else if (strcmp(a, "--out") == 0 && has) {
            out = argv[++i];
        } else if (strcmp(a, "--zoom") == 0 && has) {
            if (int_opt(a, argv[++i], 1, 64, &o.zoom) != 0)
                return 2;
        } else if (strcmp(a, "--vmin") == 0 && has) {
            if (num(a, argv[++i], &o.vmin) != 0)
                return 2;
            scale |= 1;
        } else if (strcmp(a, "--vmax") == 0 && has) {
            if (num(a, argv[++i], &o.vmax) != 0)
                return 2;
            scale |= 2;
        } else if (strcmp(a, "--no-shade") == 0) {
            o.shade = 0;
        } else if (strcmp(a, "--annotate") == 0 || strcmp(a, "--no-annotate") == 0) {
            o.annotate = a[2] == 'a';
        } else if (strcmp(a, "--profile-row") == 0 && has) {
            if (int_opt(a, argv[++i], 0, 65534, &o.profile_row) != 0)
                return 2;
        } else if (strcmp(a, "--crop") == 0 && has) {
            if (parse_crop(argv[++i], &o) != 0) {
                fprintf(stderr, "ripples render: --crop '%s': expected X,Y,W,H, four integers "
                        "from 0 to 65535\n", argv[i]);
                return 2;
            }
        } else if (a[0] == '-') {
            fprintf(stderr, "ripples render: unknown option '%s' or missing value (ripples render --help)\n", a);
            return 2;
        } else if (!in) {
            in = a;
        } else {
            fprintf(stderr, "ripples render: one FILE.npy at a time ('%s' is extra)\n", a);
            return 2;
        }
    }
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
    int iw = 0, ih = 0, rc = 0;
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
