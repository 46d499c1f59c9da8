/* render_cmd.c - `ripples render FILE.npy --out IMAGE.png`: re-renders a saved
 * lattice with other settings than the run's frames. */
#include "render_cmd.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "config.h"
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
            "  --crop X,Y,W,H         render only this window (periodic)\n");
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
    unsigned char *rgb = NULL;
    int iw, ih;
    int rc = 0;
    if (render_rgb(h, W, H, &o, &rgb, &iw, &ih, err, sizeof err) != 0) {
        fprintf(stderr, "ripples render: %s\n", err);
        rc = 2;
    } else {
        const char *keys[] = {"Software", "source"};
        const char *vals[] = {"ripples " RIPPLES_VERSION, in};
        if (png_write_rgb_file(out, rgb, iw, ih, 2, keys, vals, err, sizeof err) != 0) {
            fprintf(stderr, "ripples render: %s\n", err);
            rc = 1;
        } else {
            printf("wrote %s (%d x %d pixels)\n", out, iw, ih);
        }
    }
    free(rgb);
    free(h);
    return rc;
}
