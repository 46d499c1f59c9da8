/* plot.c - small 2-D charts as RGB PNGs: "nice" ticks, log axes, lines,
 * markers, error bars, point labels, a legend and an embedded bitmap font.
 * Contract in plot.h; the choices (layout, palette, font) in docs/plots.md.
 *
 * Everything is drawn into a plain RGB buffer through a clip rectangle, so
 * no input (huge labels, far-off points, fixed ranges that exclude the data)
 * can write outside it.  Data coordinates are mapped to doubles and clipped
 * in floating point before any conversion to int.
 */
#include "plot.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fsutil.h"
#include "png_out.h"

#define PLOT_MIN_SIDE 200
#define PLOT_MAX_SIDE 16384  /* keeps w * h * 3 well inside int and size_t */
#define PLOT_TICKS_MAX 8     /* the "5 to 8 ticks" of a readable axis */
#define PLOT_HUGE 1e300      /* larger magnitudes count as non-finite: spans must not overflow */
#define PLOT_FAR 1e7         /* pixel coordinates are clamped to +-this before rounding */

/* ---- font ----------------------------------------------------------------
 * A 5 x 9 bitmap font for ASCII 32..126, drawn for this project (no
 * third-party origin; same licence as the rest of ripples).  Rows 0-6 hold
 * capitals and digits, rows 7-8 the descenders of g j p q y , _.  Each byte
 * is one row, bit 4 the leftmost column. */
#define GLYPH_W 5
#define GLYPH_H 9
#define GLYPH_CAP 7 /* rows above the baseline */

static const unsigned char FONT[95][GLYPH_H] = {
    {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00}, /*   */
    {0x04, 0x04, 0x04, 0x04, 0x04, 0x00, 0x04, 0x00, 0x00}, /* ! */
    {0x0a, 0x0a, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00}, /* " */
    {0x0a, 0x0a, 0x1f, 0x0a, 0x1f, 0x0a, 0x0a, 0x00, 0x00}, /* # */
    {0x04, 0x0f, 0x14, 0x0e, 0x05, 0x1e, 0x04, 0x00, 0x00}, /* $ */
    {0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03, 0x00, 0x00}, /* % */
    {0x0c, 0x12, 0x14, 0x08, 0x15, 0x12, 0x0d, 0x00, 0x00}, /* & */
    {0x04, 0x04, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00}, /* ' */
    {0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02, 0x00, 0x00}, /* ( */
    {0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08, 0x00, 0x00}, /* ) */
    {0x00, 0x04, 0x15, 0x0e, 0x15, 0x04, 0x00, 0x00, 0x00}, /* * */
    {0x00, 0x04, 0x04, 0x1f, 0x04, 0x04, 0x00, 0x00, 0x00}, /* + */
    {0x00, 0x00, 0x00, 0x00, 0x00, 0x0c, 0x04, 0x08, 0x00}, /* , */
    {0x00, 0x00, 0x00, 0x1f, 0x00, 0x00, 0x00, 0x00, 0x00}, /* - */
    {0x00, 0x00, 0x00, 0x00, 0x00, 0x0c, 0x0c, 0x00, 0x00}, /* . */
    {0x01, 0x01, 0x02, 0x04, 0x08, 0x10, 0x10, 0x00, 0x00}, /* / */
    {0x0e, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0e, 0x00, 0x00}, /* 0 */
    {0x04, 0x0c, 0x04, 0x04, 0x04, 0x04, 0x0e, 0x00, 0x00}, /* 1 */
    {0x0e, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1f, 0x00, 0x00}, /* 2 */
    {0x1f, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0e, 0x00, 0x00}, /* 3 */
    {0x02, 0x06, 0x0a, 0x12, 0x1f, 0x02, 0x02, 0x00, 0x00}, /* 4 */
    {0x1f, 0x10, 0x1e, 0x01, 0x01, 0x11, 0x0e, 0x00, 0x00}, /* 5 */
    {0x06, 0x08, 0x10, 0x1e, 0x11, 0x11, 0x0e, 0x00, 0x00}, /* 6 */
    {0x1f, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08, 0x00, 0x00}, /* 7 */
    {0x0e, 0x11, 0x11, 0x0e, 0x11, 0x11, 0x0e, 0x00, 0x00}, /* 8 */
    {0x0e, 0x11, 0x11, 0x0f, 0x01, 0x02, 0x0c, 0x00, 0x00}, /* 9 */
    {0x00, 0x0c, 0x0c, 0x00, 0x0c, 0x0c, 0x00, 0x00, 0x00}, /* : */
    {0x00, 0x0c, 0x0c, 0x00, 0x0c, 0x04, 0x08, 0x00, 0x00}, /* ; */
    {0x02, 0x04, 0x08, 0x10, 0x08, 0x04, 0x02, 0x00, 0x00}, /* < */
    {0x00, 0x00, 0x1f, 0x00, 0x1f, 0x00, 0x00, 0x00, 0x00}, /* = */
    {0x08, 0x04, 0x02, 0x01, 0x02, 0x04, 0x08, 0x00, 0x00}, /* > */
    {0x0e, 0x11, 0x01, 0x02, 0x04, 0x00, 0x04, 0x00, 0x00}, /* ? */
    {0x0e, 0x11, 0x17, 0x15, 0x17, 0x10, 0x0e, 0x00, 0x00}, /* @ */
    {0x0e, 0x11, 0x11, 0x1f, 0x11, 0x11, 0x11, 0x00, 0x00}, /* A */
    {0x1e, 0x11, 0x11, 0x1e, 0x11, 0x11, 0x1e, 0x00, 0x00}, /* B */
    {0x0e, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0e, 0x00, 0x00}, /* C */
    {0x1e, 0x11, 0x11, 0x11, 0x11, 0x11, 0x1e, 0x00, 0x00}, /* D */
    {0x1f, 0x10, 0x10, 0x1e, 0x10, 0x10, 0x1f, 0x00, 0x00}, /* E */
    {0x1f, 0x10, 0x10, 0x1e, 0x10, 0x10, 0x10, 0x00, 0x00}, /* F */
    {0x0e, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0f, 0x00, 0x00}, /* G */
    {0x11, 0x11, 0x11, 0x1f, 0x11, 0x11, 0x11, 0x00, 0x00}, /* H */
    {0x0e, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0e, 0x00, 0x00}, /* I */
    {0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0c, 0x00, 0x00}, /* J */
    {0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11, 0x00, 0x00}, /* K */
    {0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1f, 0x00, 0x00}, /* L */
    {0x11, 0x1b, 0x15, 0x15, 0x11, 0x11, 0x11, 0x00, 0x00}, /* M */
    {0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11, 0x00, 0x00}, /* N */
    {0x0e, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0e, 0x00, 0x00}, /* O */
    {0x1e, 0x11, 0x11, 0x1e, 0x10, 0x10, 0x10, 0x00, 0x00}, /* P */
    {0x0e, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0d, 0x00, 0x00}, /* Q */
    {0x1e, 0x11, 0x11, 0x1e, 0x14, 0x12, 0x11, 0x00, 0x00}, /* R */
    {0x0f, 0x10, 0x10, 0x0e, 0x01, 0x01, 0x1e, 0x00, 0x00}, /* S */
    {0x1f, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04, 0x00, 0x00}, /* T */
    {0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0e, 0x00, 0x00}, /* U */
    {0x11, 0x11, 0x11, 0x11, 0x11, 0x0a, 0x04, 0x00, 0x00}, /* V */
    {0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0a, 0x00, 0x00}, /* W */
    {0x11, 0x11, 0x0a, 0x04, 0x0a, 0x11, 0x11, 0x00, 0x00}, /* X */
    {0x11, 0x11, 0x0a, 0x04, 0x04, 0x04, 0x04, 0x00, 0x00}, /* Y */
    {0x1f, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1f, 0x00, 0x00}, /* Z */
    {0x0e, 0x08, 0x08, 0x08, 0x08, 0x08, 0x0e, 0x00, 0x00}, /* [ */
    {0x10, 0x10, 0x08, 0x04, 0x02, 0x01, 0x01, 0x00, 0x00}, /* backslash */
    {0x0e, 0x02, 0x02, 0x02, 0x02, 0x02, 0x0e, 0x00, 0x00}, /* ] */
    {0x04, 0x0a, 0x11, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00}, /* ^ */
    {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x1f, 0x00}, /* _ */
    {0x08, 0x04, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00}, /* ` */
    {0x00, 0x00, 0x0e, 0x01, 0x0f, 0x11, 0x0f, 0x00, 0x00}, /* a */
    {0x10, 0x10, 0x16, 0x19, 0x11, 0x11, 0x1e, 0x00, 0x00}, /* b */
    {0x00, 0x00, 0x0e, 0x10, 0x10, 0x11, 0x0e, 0x00, 0x00}, /* c */
    {0x01, 0x01, 0x0d, 0x13, 0x11, 0x11, 0x0f, 0x00, 0x00}, /* d */
    {0x00, 0x00, 0x0e, 0x11, 0x1f, 0x10, 0x0e, 0x00, 0x00}, /* e */
    {0x06, 0x09, 0x08, 0x1c, 0x08, 0x08, 0x08, 0x00, 0x00}, /* f */
    {0x00, 0x00, 0x0f, 0x11, 0x11, 0x11, 0x0f, 0x01, 0x0e}, /* g */
    {0x10, 0x10, 0x16, 0x19, 0x11, 0x11, 0x11, 0x00, 0x00}, /* h */
    {0x04, 0x00, 0x0c, 0x04, 0x04, 0x04, 0x0e, 0x00, 0x00}, /* i */
    {0x02, 0x00, 0x06, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0c}, /* j */
    {0x10, 0x10, 0x12, 0x14, 0x18, 0x14, 0x12, 0x00, 0x00}, /* k */
    {0x0c, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0e, 0x00, 0x00}, /* l */
    {0x00, 0x00, 0x1a, 0x15, 0x15, 0x15, 0x15, 0x00, 0x00}, /* m */
    {0x00, 0x00, 0x16, 0x19, 0x11, 0x11, 0x11, 0x00, 0x00}, /* n */
    {0x00, 0x00, 0x0e, 0x11, 0x11, 0x11, 0x0e, 0x00, 0x00}, /* o */
    {0x00, 0x00, 0x1e, 0x11, 0x11, 0x11, 0x1e, 0x10, 0x10}, /* p */
    {0x00, 0x00, 0x0f, 0x11, 0x11, 0x11, 0x0f, 0x01, 0x01}, /* q */
    {0x00, 0x00, 0x16, 0x19, 0x10, 0x10, 0x10, 0x00, 0x00}, /* r */
    {0x00, 0x00, 0x0f, 0x10, 0x0e, 0x01, 0x1e, 0x00, 0x00}, /* s */
    {0x08, 0x08, 0x1c, 0x08, 0x08, 0x09, 0x06, 0x00, 0x00}, /* t */
    {0x00, 0x00, 0x11, 0x11, 0x11, 0x13, 0x0d, 0x00, 0x00}, /* u */
    {0x00, 0x00, 0x11, 0x11, 0x11, 0x0a, 0x04, 0x00, 0x00}, /* v */
    {0x00, 0x00, 0x11, 0x11, 0x15, 0x15, 0x0a, 0x00, 0x00}, /* w */
    {0x00, 0x00, 0x11, 0x0a, 0x04, 0x0a, 0x11, 0x00, 0x00}, /* x */
    {0x00, 0x00, 0x11, 0x11, 0x11, 0x11, 0x0f, 0x01, 0x0e}, /* y */
    {0x00, 0x00, 0x1f, 0x02, 0x04, 0x08, 0x1f, 0x00, 0x00}, /* z */
    {0x03, 0x04, 0x04, 0x08, 0x04, 0x04, 0x03, 0x00, 0x00}, /* { */
    {0x04, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04, 0x00}, /* | */
    {0x18, 0x04, 0x04, 0x02, 0x04, 0x04, 0x18, 0x00, 0x00}, /* } */
    {0x00, 0x00, 0x08, 0x15, 0x02, 0x00, 0x00, 0x00, 0x00}, /* ~ */
};

/* ---- the plot object ---------------------------------------------------- */

typedef struct {
    char *label;
    double *x, *y, *xerr, *yerr; /* n each; xerr, yerr may be NULL */
    int n, style;
} series;

typedef struct {
    double x, y;
    char *text;
} note;

struct plot {
    int w, h;
    char *title, *xlabel, *ylabel;
    int logx, logy;
    int scale;                /* plot_scale: 1..4, or 0 for automatic */
    int fixx, fixy;           /* a range set by plot_range_x / _y */
    double fx[2], fy[2];      /* those ranges, data units */
    series *ser;
    int nser, capser;
    note *notes;
    int nnotes, capnotes;
    double *hl;               /* y of the reference lines */
    int nhl, caphl;
};

/* Okabe & Ito's colour-blind-safe palette, reordered for a white page: the
 * strong colours first, yellow (hard to see on white) last. */
static const unsigned char PALETTE[8][3] = {
    {0, 114, 178},   {213, 94, 0},   {0, 158, 115},   {204, 121, 167},
    {86, 180, 233},  {230, 159, 0},  {0, 0, 0},       {240, 228, 66},
};
static const unsigned char WHITE[3] = {255, 255, 255};
static const unsigned char INK[3] = {34, 34, 34};        /* text */
static const unsigned char FRAME[3] = {90, 90, 90};      /* axes box, ticks */
static const unsigned char GRID[3] = {228, 228, 228};
static const unsigned char GRID_MINOR[3] = {243, 243, 243};
static const unsigned char REFLINE[3] = {120, 120, 120};
static const unsigned char LEGEND_EDGE[3] = {190, 190, 190};
static const unsigned char LEADER[3] = {150, 150, 150};

/* A copy of s ("" for NULL); NULL only when out of memory. */
static char *copy_str(const char *s)
{
    if (!s)
        s = "";
    size_t n = strlen(s) + 1;
    char *c = malloc(n);
    if (c)
        memcpy(c, s, n);
    return c;
}

/* Makes room for need elements of size elem in *p (capacity *cap).
 * Returns 0, or -1 when out of memory (then *p is unchanged). */
static int grow(void **p, int *cap, int need, size_t elem)
{
    if (need <= *cap)
        return 0;
    int nc = *cap ? *cap * 2 : 8;
    if (nc < need)
        nc = need;
    void *q = realloc(*p, (size_t)nc * elem);
    if (!q)
        return -1;
    *p = q;
    *cap = nc;
    return 0;
}

/* Copies n doubles (NULL stays NULL); *ok = 0 when out of memory. */
static double *copy_doubles(const double *v, int n, int *ok)
{
    if (!v || n == 0)
        return NULL;
    double *c = malloc((size_t)n * sizeof *c);
    if (!c)
        *ok = 0;
    else
        memcpy(c, v, (size_t)n * sizeof *c);
    return c;
}

/* Contract in plot.h. */
plot *plot_new(int width, int height, const char *title, const char *xlabel, const char *ylabel)
{
    if (width < PLOT_MIN_SIDE || height < PLOT_MIN_SIDE || width > PLOT_MAX_SIDE ||
        height > PLOT_MAX_SIDE)
        return NULL;
    plot *pl = calloc(1, sizeof *pl);
    if (!pl)
        return NULL;
    pl->w = width;
    pl->h = height;
    pl->title = copy_str(title);
    pl->xlabel = copy_str(xlabel);
    pl->ylabel = copy_str(ylabel);
    if (!pl->title || !pl->xlabel || !pl->ylabel) {
        plot_free(pl);
        return NULL;
    }
    return pl;
}

/* Contract in plot.h (both log switches). */
void plot_log_x(plot *pl, int on)
{
    if (pl)
        pl->logx = on != 0;
}

void plot_log_y(plot *pl, int on)
{
    if (pl)
        pl->logy = on != 0;
}

/* A range that is not finite with lo < hi is ignored (the data decide). */
static void set_range(int *fix, double r[2], double lo, double hi)
{
    if (isfinite(lo) && isfinite(hi) && lo < hi && fabs(lo) < PLOT_HUGE && fabs(hi) < PLOT_HUGE) {
        *fix = 1;
        r[0] = lo;
        r[1] = hi;
    }
}

/* Contract in plot.h. */
void plot_scale(plot *pl, int scale)
{
    if (pl && scale >= 0 && scale <= 4)
        pl->scale = scale;
}

/* Contract in plot.h (both ranges). */
void plot_range_x(plot *pl, double lo, double hi)
{
    if (pl)
        set_range(&pl->fixx, pl->fx, lo, hi);
}

void plot_range_y(plot *pl, double lo, double hi)
{
    if (pl)
        set_range(&pl->fixy, pl->fy, lo, hi);
}

/* Contract in plot.h. */
int plot_series(plot *pl, const char *label, const double *x, const double *y,
                const double *xerr, const double *yerr, int n, int style)
{
    if (!pl || n < 0 || (n > 0 && (!x || !y)))
        return -1;
    if (grow((void **)&pl->ser, &pl->capser, pl->nser + 1, sizeof *pl->ser) != 0)
        return -1;
    series s = {0};
    int ok = 1;
    s.label = copy_str(label);
    s.x = copy_doubles(x, n, &ok);
    s.y = copy_doubles(y, n, &ok);
    s.xerr = copy_doubles(xerr, n, &ok);
    s.yerr = copy_doubles(yerr, n, &ok);
    if (!ok || !s.label) {
        free(s.label);
        free(s.x);
        free(s.y);
        free(s.xerr);
        free(s.yerr);
        return -1;
    }
    s.n = n;
    /* a style with neither bit would draw nothing: points then */
    s.style = style & (PLOT_LINES | PLOT_POINTS) ? style & (PLOT_LINES | PLOT_POINTS) : PLOT_POINTS;
    pl->ser[pl->nser++] = s;
    return 0;
}

/* Contract in plot.h. */
int plot_text(plot *pl, double x, double y, const char *text)
{
    if (!pl)
        return -1;
    if (grow((void **)&pl->notes, &pl->capnotes, pl->nnotes + 1, sizeof *pl->notes) != 0)
        return -1;
    char *t = copy_str(text);
    if (!t)
        return -1;
    pl->notes[pl->nnotes++] = (note){x, y, t};
    return 0;
}

/* Contract in plot.h. */
int plot_hline(plot *pl, double y)
{
    if (!pl || grow((void **)&pl->hl, &pl->caphl, pl->nhl + 1, sizeof *pl->hl) != 0)
        return -1;
    pl->hl[pl->nhl++] = y;
    return 0;
}

/* Contract in plot.h. */
void plot_free(plot *pl)
{
    if (!pl)
        return;
    for (int i = 0; i < pl->nser; i++) {
        free(pl->ser[i].label);
        free(pl->ser[i].x);
        free(pl->ser[i].y);
        free(pl->ser[i].xerr);
        free(pl->ser[i].yerr);
    }
    for (int i = 0; i < pl->nnotes; i++)
        free(pl->notes[i].text);
    free(pl->ser);
    free(pl->notes);
    free(pl->hl);
    free(pl->title);
    free(pl->xlabel);
    free(pl->ylabel);
    free(pl);
}

/* ---- ticks -------------------------------------------------------------- */

/* The linear ticks of the finest 1-2-5 step with at most max ticks; the step
 * goes to *step.  Ticks are k * step for integer k (no accumulated error),
 * with tiny values snapped to 0 so a label never reads "-0" or "1e-17". */
static int ticks_linear(double lo, double hi, double *ticks, int max, double *step)
{
    static const double MANT[3] = {1, 2, 5};
    const double span = hi - lo;
    if (!isfinite(span) || span < 1e-290)
        return 0; /* the step would overflow or underflow */
    int e = (int)floor(log10(span / max)) - 1;
    for (int it = 0; it < 60; it++, e++) {
        for (int m = 0; m < 3; m++) {
            double s = MANT[m] * pow(10, e);
            double k0 = ceil(lo / s - 1e-9), k1 = floor(hi / s + 1e-9);
            if (k1 - k0 + 1 > max)
                continue;
            /* an int count: k0 + 1 == k0 once |k0| > 2^53 */
            int n = k1 < k0 ? 0 : (int)(k1 - k0) + 1;
            for (int i = 0; i < n; i++) {
                double v = (k0 + i) * s;
                ticks[i] = fabs(v) < 1e-9 * s ? 0.0 : v;
            }
            *step = s;
            return n;
        }
    }
    return 0;
}

/* Powers of ten in [lo, hi] whose exponent is a multiple of stride. */
static int ticks_decades(double lo, double hi, int stride, double *ticks, int max)
{
    int d0 = (int)ceil(log10(lo) - 1e-9), d1 = (int)floor(log10(hi) + 1e-9);
    int n = 0;
    for (int d = d0; d <= d1; d++)
        if (d % stride == 0) {
            if (n == max)
                return max + 1; /* too many */
            ticks[n++] = pow(10, d);
        }
    return n;
}

/* plot_ticks with the label step (0 on log-scale ticks, whose labels need no
 * common step) and whether the ticks are every decade (then minor grid lines
 * at 2..9 x 10^k make sense). */
static int ticks_ex(double lo, double hi, int log, double *ticks, int max, double *step,
                    int *every_decade)
{
    *step = 0;
    *every_decade = 0;
    if (!ticks || max < 1 || !isfinite(lo) || !isfinite(hi) || !(lo < hi) || (log && lo <= 0))
        return 0;
    if (!log)
        return ticks_linear(lo, hi, ticks, max, step);
    int d0 = (int)ceil(log10(lo) - 1e-9), d1 = (int)floor(log10(hi) + 1e-9);
    if (d1 - d0 + 1 < 3) {
        static const double MANT[3] = {1, 2, 5};
        int n = 0;
        for (int d = d0 - 1; d <= d1 && n <= max; d++)
            for (int m = 0; m < 3 && n <= max; m++) {
                double v = MANT[m] * pow(10, d);
                if (v >= lo * (1 - 1e-9) && v <= hi * (1 + 1e-9)) {
                    if (n < max)
                        ticks[n] = v;
                    n++;
                }
            }
        if (n >= 3 && n <= max)
            return n;
        if (d1 - d0 + 1 < 2)
            return ticks_linear(lo, hi, ticks, max, step);
    }
    /* strides 1, 2, 5, 10, 20, 50, ...: at most ~620 decades exist in a
     * double, so stride 1000 leaves at most one tick and always ends this */
    static const int STRIDES[10] = {1, 2, 5, 10, 20, 50, 100, 200, 500, 1000};
    for (int i = 0; i < 10; i++) {
        int n = ticks_decades(lo, hi, STRIDES[i], ticks, max);
        if (n <= max) {
            *every_decade = STRIDES[i] == 1;
            return n;
        }
    }
    return 0;
}

/* Contract in plot.h. */
int plot_ticks(double lo, double hi, int log, double *ticks, int max)
{
    double step;
    int every;
    return ticks_ex(lo, hi, log, ticks, max, &step, &every);
}

/* Drops the trailing zeros (and a trailing '.') of a fixed-point number. */
static void strip_zeros(char *s)
{
    if (!strchr(s, '.'))
        return;
    char *e = s + strlen(s) - 1;
    while (*e == '0')
        *e-- = '\0';
    if (*e == '.')
        *e = '\0';
}

/* Contract in plot.h. */
void plot_tick_label(double v, double step, char *buf, size_t n)
{
    if (!buf || n == 0)
        return;
    char tmp[64];
    const int have_step = step > 0 && isfinite(step);
    if (have_step && fabs(v) < 1e-9 * step)
        v = 0;
    const double a = fabs(v);
    if (v == 0 || (a >= 1e-4 && a < (have_step ? 1e6 : 1e5))) {
        /* plain decimals: as many as the step needs (or 3 significant) */
        int d = have_step ? -(int)floor(log10(step) + 1e-9) : 2 - (int)floor(log10(a) + 1e-9);
        d = v == 0 && !have_step ? 0 : d < 0 ? 0 : d > 15 ? 15 : d;
        snprintf(tmp, sizeof tmp, "%.*f", d, v);
        strip_zeros(tmp);
        if (strcmp(tmp, "-0") == 0)
            strcpy(tmp, "0");
        snprintf(buf, n, "%s", tmp);
        return;
    }
    int sig = 3;
    if (have_step) {
        double big = a > step ? a : step;
        sig = (int)floor(log10(big) + 1e-9) - (int)floor(log10(step) + 1e-9) + 1;
        sig = sig < 1 ? 1 : sig > 15 ? 15 : sig;
    }
    snprintf(tmp, sizeof tmp, "%.*g", sig, v);
    /* "1e+06" -> "1e6", "2.5e-05" -> "2.5e-5" */
    char out[64];
    size_t j = 0;
    for (size_t i = 0; tmp[i] && j + 1 < sizeof out; i++) {
        out[j++] = tmp[i];
        if (tmp[i] == 'e') {
            i++;
            if (tmp[i] == '-')
                out[j++] = '-';
            else if (tmp[i] != '+')
                i--;
            while (tmp[i + 1] == '0' && tmp[i + 2] != '\0')
                i++;
        }
    }
    out[j] = '\0';
    snprintf(buf, n, "%s", out);
}

/* ---- canvas ------------------------------------------------------------- */

/* An RGB image (row-major, top row first) and the rectangle cx0..cx1 x
 * cy0..cy1 (inclusive, inside the image) that drawing is limited to. */
typedef struct {
    unsigned char *p;
    int w, h;
    int cx0, cy0, cx1, cy1;
} canvas;

/* Lets drawing reach the whole image. */
static void clip_all(canvas *c)
{
    c->cx0 = c->cy0 = 0;
    c->cx1 = c->w - 1;
    c->cy1 = c->h - 1;
}

/* Limits drawing to x0..x1 x y0..y1 (inclusive), cut to the image. */
static void clip_to(canvas *c, int x0, int y0, int x1, int y1)
{
    c->cx0 = x0 < 0 ? 0 : x0;
    c->cy0 = y0 < 0 ? 0 : y0;
    c->cx1 = x1 >= c->w ? c->w - 1 : x1;
    c->cy1 = y1 >= c->h ? c->h - 1 : y1;
}

/* Mixes ink into pixel (x, y) with coverage a in [0, 1] (1: ink exactly). */
static void blend(canvas *c, int x, int y, const unsigned char *ink, double a)
{
    if (x < c->cx0 || x > c->cx1 || y < c->cy0 || y > c->cy1 || !(a > 0))
        return;
    unsigned char *q = c->p + ((size_t)y * c->w + x) * 3;
    if (a >= 1) {
        memcpy(q, ink, 3);
        return;
    }
    for (int k = 0; k < 3; k++)
        q[k] = (unsigned char)(q[k] + (ink[k] - q[k]) * a + 0.5);
}

/* Fills the rectangle x0..x1 x y0..y1 (inclusive, any order), clipped. */
static void fill_rect(canvas *c, int x0, int y0, int x1, int y1, const unsigned char *ink)
{
    if (x0 > x1) {
        int t = x0;
        x0 = x1;
        x1 = t;
    }
    if (y0 > y1) {
        int t = y0;
        y0 = y1;
        y1 = t;
    }
    if (x0 < c->cx0)
        x0 = c->cx0;
    if (y0 < c->cy0)
        y0 = c->cy0;
    if (x1 > c->cx1)
        x1 = c->cx1;
    if (y1 > c->cy1)
        y1 = c->cy1;
    for (int y = y0; y <= y1; y++)
        for (int x = x0; x <= x1; x++)
            memcpy(c->p + ((size_t)y * c->w + x) * 3, ink, 3);
}

/* A pixel coordinate as an int: clamped far outside any image first, so an
 * outlier mapped to 1e40 neither overflows nor wraps onto the canvas. */
static int pix(double v)
{
    if (!(v > -PLOT_FAR))
        v = -PLOT_FAR;
    if (v > PLOT_FAR)
        v = PLOT_FAR;
    return (int)lround(v);
}

/* Liang-Barsky: clips the segment a-b to [x0, x1] x [y0, y1] in place;
 * returns 0 when nothing is left. */
static int clip_segment(double *ax, double *ay, double *bx, double *by, double x0, double y0,
                        double x1, double y1)
{
    double t0 = 0, t1 = 1, dx = *bx - *ax, dy = *by - *ay;
    const double p[4] = {-dx, dx, -dy, dy};
    const double q[4] = {*ax - x0, x1 - *ax, *ay - y0, y1 - *ay};
    for (int i = 0; i < 4; i++) {
        if (p[i] == 0) {
            if (q[i] < 0)
                return 0;
            continue;
        }
        double r = q[i] / p[i];
        if (p[i] < 0) {
            if (r > t1)
                return 0;
            if (r > t0)
                t0 = r;
        } else {
            if (r < t0)
                return 0;
            if (r < t1)
                t1 = r;
        }
    }
    const double sx = *ax, sy = *ay;
    *ax = sx + t0 * dx;
    *ay = sy + t0 * dy;
    *bx = sx + t1 * dx;
    *by = sy + t1 * dy;
    return 1;
}

/* Moves a far end a of segment a-b to distance PLOT_FAR from b when b is
 * near the image, along the segment.  Computed from the near end, this keeps
 * the visible part's slope; clipping from an end at 1e200 px would cancel
 * all precision.  (Two far ends are left alone: such a segment is clipped
 * as well as doubles allow.) */
static void pull_in(double *ax, double *ay, double bx, double by)
{
    if (fabs(bx) > PLOT_FAR || fabs(by) > PLOT_FAR)
        return;
    const double dx = *ax - bx, dy = *ay - by, d = hypot(dx, dy);
    if (d > PLOT_FAR) {
        *ax = bx + dx / d * PLOT_FAR;
        *ay = by + dy / d * PLOT_FAR;
    }
}

/* An anti-aliased segment of half-width hw: every pixel (centres at integer
 * coordinates) gets coverage hw + 0.5 - distance to the segment. */
static void segment(canvas *c, double ax, double ay, double bx, double by, double hw,
                    const unsigned char *ink)
{
    if (!isfinite(ax) || !isfinite(ay) || !isfinite(bx) || !isfinite(by))
        return;
    pull_in(&ax, &ay, bx, by);
    pull_in(&bx, &by, ax, ay);
    const double m = hw + 1;
    if (!clip_segment(&ax, &ay, &bx, &by, c->cx0 - m, c->cy0 - m, c->cx1 + m, c->cy1 + m))
        return;
    const int x0 = (int)floor(fmin(ax, bx) - m), x1 = (int)ceil(fmax(ax, bx) + m);
    const int y0 = (int)floor(fmin(ay, by) - m), y1 = (int)ceil(fmax(ay, by) + m);
    const double dx = bx - ax, dy = by - ay, len2 = dx * dx + dy * dy;
    for (int y = y0 > c->cy0 ? y0 : c->cy0; y <= y1 && y <= c->cy1; y++)
        for (int x = x0 > c->cx0 ? x0 : c->cx0; x <= x1 && x <= c->cx1; x++) {
            double t = len2 > 0 ? ((x - ax) * dx + (y - ay) * dy) / len2 : 0;
            t = t < 0 ? 0 : t > 1 ? 1 : t;
            double d = hypot(x - (ax + t * dx), y - (ay + t * dy));
            blend(c, x, y, ink, hw + 0.5 - d);
        }
}

enum { MARK_CIRCLE, MARK_SQUARE, MARK_DIAMOND, MARK_TRIANGLE, MARK_KINDS };

/* Signed distance (negative inside) from offset (dx, dy) to a marker of
 * radius r; image y points down, so the triangle's apex is at -y. */
static double mark_dist(int kind, double dx, double dy, double r)
{
    switch (kind) {
    case MARK_SQUARE:
        return fmax(fabs(dx), fabs(dy)) - 0.85 * r;
    case MARK_DIAMOND:
        return (fabs(dx) + fabs(dy) - 1.25 * r) / sqrt(2.0);
    case MARK_TRIANGLE: {
        const double R = 1.3 * r, c30 = 0.8660254037844386;
        double e = fmax(dy - R / 2, c30 * dx - 0.5 * dy - R / 2);
        return fmax(e, -c30 * dx - 0.5 * dy - R / 2);
    }
    default:
        return hypot(dx, dy) - r;
    }
}

/* A filled, anti-aliased marker centred on (x, y), on a white halo of width
 * halo so that overlapping markers and lines stay apart. */
static void marker(canvas *c, int kind, double x, double y, double r, double halo,
                   const unsigned char *ink)
{
    if (!isfinite(x) || !isfinite(y))
        return;
    const double m = 1.5 * r + halo + 2;
    if (x < c->cx0 - m || x > c->cx1 + m || y < c->cy0 - m || y > c->cy1 + m)
        return;
    const int x0 = (int)floor(x - m), x1 = (int)ceil(x + m);
    const int y0 = (int)floor(y - m), y1 = (int)ceil(y + m);
    for (int pass = 0; pass < 2; pass++)
        for (int py = y0; py <= y1; py++)
            for (int px = x0; px <= x1; px++) {
                double d = mark_dist(kind, px - x, py - y, pass ? r : r + halo);
                blend(c, px, py, pass ? ink : WHITE, 0.5 - d);
            }
}

/* A dashed horizontal line on row y from x0 to x1, thickness t. */
static void dashed_hline(canvas *c, int x0, int x1, int y, int t, int on, int off,
                         const unsigned char *ink)
{
    for (int x = x0; x <= x1; x += on + off)
        fill_rect(c, x, y - (t - 1) / 2, x + on - 1 > x1 ? x1 : x + on - 1, y + t / 2, ink);
}

/* ---- text --------------------------------------------------------------- */

static const unsigned char *glyph(unsigned char ch)
{
    if (ch < 32 || ch > 126)
        ch = '?'; /* control and non-ASCII bytes */
    return FONT[ch - 32];
}

/* Columns [*l, *l + *n) of the glyph that are drawn: proportional spacing,
 * except that digits keep the full cell so numbers line up, and a space is 3
 * columns wide. */
static void glyph_span(unsigned char ch, int *l, int *n)
{
    if (ch == ' ' || (ch >= '0' && ch <= '9')) {
        *l = 0;
        *n = ch == ' ' ? 3 : GLYPH_W;
        return;
    }
    const unsigned char *g = glyph(ch);
    unsigned bits = 0;
    for (int r = 0; r < GLYPH_H; r++)
        bits |= g[r];
    int lo = 0, hi = GLYPH_W - 1;
    while (lo < GLYPH_W - 1 && !(bits & (0x10u >> lo)))
        lo++;
    while (hi > lo && !(bits & (0x10u >> hi)))
        hi--;
    *l = lo;
    *n = hi - lo + 1;
}

/* Width in pixels of the first len bytes of s at scale sc (1 px gaps). */
static int text_width_n(const char *s, size_t len, int sc)
{
    int w = 0;
    for (size_t i = 0; i < len; i++) {
        int l, n;
        glyph_span((unsigned char)s[i], &l, &n);
        w += n + (i + 1 < len);
    }
    return w * sc;
}

/* Width in pixels of the whole of s at scale sc. */
static int text_width(const char *s, int sc)
{
    return text_width_n(s, strlen(s), sc);
}

/* How many bytes of s fit in maxw pixels; *dots = 1 when s had to be cut,
 * in which case room is left for a ".." after them. */
static size_t text_fit(const char *s, int maxw, int sc, int *dots)
{
    size_t len = strlen(s);
    *dots = 0;
    if (text_width_n(s, len, sc) <= maxw)
        return len;
    *dots = 1;
    const int room = maxw - text_width("..", sc) - sc;
    size_t n = 0;
    int w = 0; /* width of the first n bytes plus the gap after them, in font pixels */
    for (; n < len; n++) {
        int l, gw;
        glyph_span((unsigned char)s[n], &l, &gw);
        if ((w + gw) * sc > room)
            break;
        w += gw + 1;
    }
    return n;
}

/* Width of s as draw_text draws it within maxw pixels. */
static int fitted_width(const char *s, int maxw, int sc)
{
    int dots;
    size_t n = text_fit(s, maxw, sc, &dots);
    return text_width_n(s, n, sc) + (dots ? (n ? sc : 0) + text_width("..", sc) : 0);
}

/* Draws len bytes of s with the top-left of the first cell at (x, y), or,
 * rotated a quarter turn anticlockwise (rot = 1, reading upwards), with the
 * bottom-left at (x, y).  Returns the width drawn. */
static int draw_chars(canvas *c, int x, int y, const char *s, size_t len, int sc, int rot,
                      const unsigned char *ink)
{
    int pen = 0;
    for (size_t i = 0; i < len; i++) {
        const unsigned char ch = (unsigned char)s[i];
        const unsigned char *g = glyph(ch);
        int l, n;
        glyph_span(ch, &l, &n);
        for (int r = 0; r < GLYPH_H; r++)
            for (int k = 0; k < n; k++) {
                if (!(g[r] & (0x10u >> (l + k))))
                    continue;
                int u = (pen + k) * sc, v = r * sc; /* along and across the text */
                if (rot)
                    fill_rect(c, x + v, y - u - sc + 1, x + v + sc - 1, y - u, ink);
                else
                    fill_rect(c, x + u, y + v, x + u + sc - 1, y + v + sc - 1, ink);
            }
        pen += n + 1;
    }
    return pen > 0 ? (pen - 1) * sc : 0;
}

/* Draws s cut to maxw pixels (".." marking a cut) at (x, y) as draw_chars;
 * align -1 / 0 / 1 puts x at the left / centre / right end of the text. */
static void draw_text(canvas *c, int x, int y, const char *s, int maxw, int sc, int rot,
                      int align, const unsigned char *ink)
{
    int dots;
    size_t n = text_fit(s, maxw, sc, &dots);
    int w = fitted_width(s, maxw, sc);
    int off = align < 0 ? 0 : align == 0 ? w / 2 : w;
    if (rot)
        y += off;
    else
        x -= off;
    int adv = draw_chars(c, x, y, s, n, sc, rot, ink);
    if (dots) {
        adv += n ? sc : 0;
        draw_chars(c, rot ? x : x + adv, rot ? y - adv : y, "..", 2, sc, rot, ink);
    }
}

/* ---- layout ------------------------------------------------------------- */

/* One axis as drawn: range lo..hi in plotted units (log10 of the data on a
 * log axis) and up to PLOT_TICKS_MAX ticks in data units. */
typedef struct {
    int log;
    double lo, hi;
    double t[PLOT_TICKS_MAX];
    int nt;
    double step;      /* label step for plot_tick_label (0 on log ticks) */
    int every_decade; /* log ticks at every power of ten: minor ticks too */
    int sci;          /* log ticks reaching 1e5 or 1e-4: all read "me<k>" */
} axis;

/* The label of tick value v on axis a: plot_tick_label, except that a log
 * axis reaching 1e5 or 1e-4 writes every tick as mantissa and exponent, so
 * "1000" and "1e5" never share an axis. */
static void axis_label(const axis *a, double v, char *b, size_t n)
{
    if (!a->sci) {
        plot_tick_label(v, a->step, b, n);
        return;
    }
    int e = (int)floor(log10(v) + 1e-9);
    double m = v / pow(10, e);
    snprintf(b, n, "%.2ge%d", m, e);
}

/* Where everything goes; sc scales text, lines and markers (plot_scale, or
 * 2 on charts whose shorter side is >= 900 px so big charts get readable
 * text). */
typedef struct {
    int sc;
    int x0, y0, x1, y1; /* data area, inclusive */
    axis ax, ay;
    /* legend: rows shown, box bx, by, bw x bh; outside = right of the area */
    int lrows, bx, by, bw, bh, outside, maxlab;
} layout;

/* The data extent along one axis, in plotted units. */
typedef struct {
    double lo, hi;
    int any;
} extent;

/* 1 when v can be drawn on axis a: finite, not huge, > 0 on a log axis. */
static int valid(const axis *a, double v)
{
    return isfinite(v) && fabs(v) < PLOT_HUGE && (!a->log || v > 0);
}

/* Data units to plotted units (log10 on a log axis); v must be valid. */
static double plotted(const axis *a, double v)
{
    return a->log ? log10(v) : v;
}

/* Plotted units back to data units. */
static double data_units(const axis *a, double u)
{
    return a->log ? pow(10, u) : u;
}

/* Widens e to hold v, if v is valid on a. */
static void extent_add(extent *e, const axis *a, double v)
{
    if (!valid(a, v))
        return;
    v = plotted(a, v);
    if (!e->any || v < e->lo)
        e->lo = v;
    if (!e->any || v > e->hi)
        e->hi = v;
    e->any = 1;
}

/* Adds v and, for a usable error e > 0, v - e and v + e (an end that is not
 * valid on a log axis is left out: the bar runs off the bottom instead). */
static void extent_add_bar(extent *e, const axis *a, double v, const double *err, int i)
{
    extent_add(e, a, v);
    if (err && isfinite(err[i]) && err[i] > 0) {
        extent_add(e, a, v - err[i]);
        extent_add(e, a, v + err[i]);
    }
}

/* Everything that gets drawn at a data position: points (with their error
 * bars), text positions, and reference lines (y only). */
static void data_extent(const plot *pl, const axis *ax, const axis *ay, extent *ex, extent *ey)
{
    for (int k = 0; k < pl->nser; k++) {
        const series *s = &pl->ser[k];
        for (int i = 0; i < s->n; i++) {
            if (!valid(ax, s->x[i]) || !valid(ay, s->y[i]))
                continue;
            extent_add_bar(ex, ax, s->x[i], s->xerr, i);
            extent_add_bar(ey, ay, s->y[i], s->yerr, i);
        }
    }
    for (int i = 0; i < pl->nnotes; i++)
        if (valid(ax, pl->notes[i].x) && valid(ay, pl->notes[i].y)) {
            extent_add(ex, ax, pl->notes[i].x);
            extent_add(ey, ay, pl->notes[i].y);
        }
    for (int i = 0; i < pl->nhl; i++)
        extent_add(ey, ay, pl->hl[i]);
}

/* Sets a->lo, a->hi: the fixed range when there is a usable one, else the
 * data's, widened when (nearly) a single value and padded by 5 % a side. */
static void axis_range(axis *a, const extent *e, int fixed, const double fr[2])
{
    if (fixed && (!a->log || fr[0] > 0)) {
        a->lo = plotted(a, fr[0]);
        a->hi = plotted(a, fr[1]);
        return;
    }
    double lo = 0, hi = 1; /* no data: 0..1, or 1..10 on a log axis */
    if (e->any) {
        lo = e->lo;
        hi = e->hi;
        if (hi - lo <= 1e-12 * fmax(fabs(lo), fabs(hi))) {
            double d = a->log ? 0.5 : lo == 0 ? 1 : 0.1 * fabs(lo);
            lo -= d;
            hi += d;
        }
        double p = 0.05 * (hi - lo);
        lo -= p;
        hi += p;
    }
    a->lo = lo;
    a->hi = hi;
}

/* At most max ticks for a's range, and whether their labels go "1e<k>". */
static void axis_ticks(axis *a, int max)
{
    a->nt = ticks_ex(data_units(a, a->lo), data_units(a, a->hi), a->log, a->t, max, &a->step,
                     &a->every_decade);
    a->sci = 0;
    if (a->log && a->step == 0)
        for (int i = 0; i < a->nt; i++)
            a->sci |= a->t[i] >= 1e5 || a->t[i] < 1e-4;
}

/* The pixel column of data x = v (valid on the x axis), unrounded. */
static double map_x(const layout *L, double v)
{
    return L->x0 + (plotted(&L->ax, v) - L->ax.lo) / (L->ax.hi - L->ax.lo) * (L->x1 - L->x0);
}

/* The pixel row of data y = v (valid on the y axis), unrounded. */
static double map_y(const layout *L, double v)
{
    return L->y1 - (plotted(&L->ay, v) - L->ay.lo) / (L->ay.hi - L->ay.lo) * (L->y1 - L->y0);
}

/* Width of the widest tick label of a (and of the last one in *last). */
static int label_widths(const axis *a, int sc, int *last)
{
    int wmax = 0;
    *last = 0;
    for (int i = 0; i < a->nt; i++) {
        char b[64];
        axis_label(a, a->t[i], b, sizeof b);
        int w = text_width(b, sc);
        wmax = w > wmax ? w : wmax;
        *last = w;
    }
    return wmax;
}

/* 1 when the labels of consecutive x ticks (or, vertical, y ticks) over a
 * length of len pixels keep apart by at least two character widths. */
static int ticks_fit(const axis *a, int len, int sc, int vertical)
{
    const double per = len / (a->hi - a->lo);
    for (int i = 0; i + 1 < a->nt; i++) {
        double gap = (plotted(a, a->t[i + 1]) - plotted(a, a->t[i])) * per;
        double need;
        if (vertical) {
            need = 2.2 * GLYPH_H * sc;
        } else {
            char b0[64], b1[64];
            axis_label(a, a->t[i], b0, sizeof b0);
            axis_label(a, a->t[i + 1], b1, sizeof b1);
            need = (text_width(b0, sc) + text_width(b1, sc)) / 2.0 + 2 * (GLYPH_W + 1) * sc;
        }
        if (gap < need)
            return 0;
    }
    return 1;
}

/* The densest ticks (at most PLOT_TICKS_MAX) whose labels fit in len px. */
static void axis_fit_ticks(axis *a, int len, int sc, int vertical)
{
    for (int max = PLOT_TICKS_MAX; max >= 2; max--) {
        axis_ticks(a, max);
        if (ticks_fit(a, len, sc, vertical))
            return;
    }
}

/* How the title is set at text scale sc: on one line at sc + 1 when it
 * fits the page (less padding), else at sc; when it does not fit at sc either,
 * on two lines at sc, split at the space that makes the longer line
 * shortest (*cut: its index).  Returns the number of lines. */
static int title_layout(const plot *pl, int sc, int *tsc, int *cut)
{
    const int room = pl->w - 2 * 8 * sc;
    *cut = -1;
    *tsc = text_width(pl->title, sc + 1) <= room ? sc + 1 : sc;
    if (*tsc == sc + 1 || text_width(pl->title, sc) <= room)
        return 1;
    const int len = (int)strlen(pl->title);
    int best = -1, bestw = 0;
    for (int i = 1; i + 1 < len && i < 511; i++) {
        if (pl->title[i] != ' ')
            continue;
        const int a = text_width_n(pl->title, (size_t)i, sc), b = text_width(pl->title + i + 1, sc);
        const int w = a > b ? a : b;
        if (best < 0 || w < bestw) {
            best = i;
            bestw = w;
        }
    }
    if (best < 0)
        return 1; /* one long word: cut with ".." as before */
    *cut = best;
    return 2;
}

/* Margins from the text they hold: title on top, y tick labels and the
 * rotated y label on the left, x tick labels and the x label below, and on
 * the right half the last x tick label. */
static void layout_compute(const plot *pl, int reserve, layout *L)
{
    memset(L, 0, sizeof *L);
    const int sc = pl->scale ? pl->scale : plot_auto_scale(pl->w, pl->h);
    const int pad = 8 * sc, tick = 4 * sc, lineh = GLYPH_H * sc;
    L->sc = sc;
    L->ax.log = pl->logx;
    L->ay.log = pl->logy;
    extent ex = {0}, ey = {0};
    data_extent(pl, &L->ax, &L->ay, &ex, &ey);
    axis_range(&L->ax, &ex, pl->fixx, pl->fx);
    axis_range(&L->ay, &ey, pl->fixy, pl->fy);

    int tsc, cut;
    const int tlines = title_layout(pl, sc, &tsc, &cut);
    const int top = pl->title[0] ? pad + tlines * GLYPH_H * tsc + (tlines - 1) * 3 * sc + pad
                                 : 2 * pad;
    const int bottom = tick + 3 * sc + lineh + (pl->xlabel[0] ? pad / 2 + lineh : 0) + pad;
    L->y0 = top;
    L->y1 = pl->h - 1 - bottom;
    axis_fit_ticks(&L->ay, L->y1 - L->y0, sc, 1);
    int last;
    int left = pad + (pl->ylabel[0] ? lineh + pad : 0) + label_widths(&L->ay, sc, &last) + tick +
               3 * sc;
    if (left > pl->w / 2)
        left = pl->w / 2; /* absurd labels get clipped rather than the data area */
    int right = 2 * pad;
    for (int pass = 0; pass < 2; pass++) { /* the right margin depends on the x ticks */
        axis_fit_ticks(&L->ax, pl->w - left - right, sc, 0);
        label_widths(&L->ax, sc, &last);
        right = last / 2 + 2 * sc > 2 * pad ? last / 2 + 2 * sc : 2 * pad;
        if (right > pl->w / 4)
            right = pl->w / 4;
        if (right < reserve)
            right = reserve;
    }
    L->x0 = left;
    L->x1 = pl->w - 1 - right;
    axis_fit_ticks(&L->ax, L->x1 - L->x0, sc, 0);
}


/* ---- drawing ------------------------------------------------------------ */

/* Light grid lines at the ticks, and lighter ones at 2..9 x 10^k on a log
 * axis ticked at every decade (when a decade spans at least 40 px). */
static void draw_grid(canvas *c, const layout *L)
{
    for (int pass = 0; pass < 2; pass++)
        for (int xy = 0; xy < 2; xy++) {
            const axis *a = xy ? &L->ay : &L->ax;
            const int len = xy ? L->y1 - L->y0 : L->x1 - L->x0;
            double v[PLOT_TICKS_MAX * 8 + 16];
            int n = 0;
            if (pass == 0) { /* minor lines first, so major ones cover them */
                if (!a->every_decade || len / (a->hi - a->lo) < 40)
                    continue;
                for (double d = floor(a->lo); d <= a->hi && n + 8 <= (int)(sizeof v / sizeof *v); d++)
                    for (int m = 2; m <= 9; m++)
                        v[n++] = m * pow(10, d);
            } else {
                for (int i = 0; i < a->nt; i++)
                    v[n++] = a->t[i];
            }
            for (int i = 0; i < n; i++) {
                if (!valid(a, v[i]))
                    continue;
                const double u = plotted(a, v[i]);
                if (u < a->lo || u > a->hi)
                    continue;
                const unsigned char *ink = pass ? GRID : GRID_MINOR;
                if (xy) {
                    int y = pix(map_y(L, v[i]));
                    fill_rect(c, L->x0, y, L->x1, y, ink);
                } else {
                    int x = pix(map_x(L, v[i]));
                    fill_rect(c, x, L->y0, x, L->y1, ink);
                }
            }
        }
}

/* The error bar of one point in one direction (vertical: along y) with
 * caps; an end that is not valid on a log axis runs to the area's edge
 * without a cap. */
static void error_bar(canvas *c, const layout *L, double x, double y, double e, int vertical,
                      const unsigned char *ink)
{
    if (!isfinite(e) || e <= 0)
        return;
    const int sc = L->sc, t = sc, capw = 3 * sc;
    const axis *a = vertical ? &L->ay : &L->ax;
    const double v = vertical ? y : x;
    int end[2], capped[2];
    for (int k = 0; k < 2; k++) {
        double w = k ? v + e : v - e;
        capped[k] = valid(a, w);
        if (vertical)
            end[k] = capped[k] ? pix(map_y(L, w)) : (k ? L->y0 - 1 : L->y1 + 1);
        else
            end[k] = capped[k] ? pix(map_x(L, w)) : (k ? L->x1 + 1 : L->x0 - 1);
    }
    const int m = vertical ? pix(map_x(L, x)) : pix(map_y(L, y));
    for (int k = 0; k < 2; k++) {
        if (vertical) {
            if (capped[k])
                fill_rect(c, m - capw, end[k] - (t - 1) / 2, m + capw, end[k] + t / 2, ink);
        } else if (capped[k]) {
            fill_rect(c, end[k] - (t - 1) / 2, m - capw, end[k] + t / 2, m + capw, ink);
        }
    }
    if (vertical)
        fill_rect(c, m - (t - 1) / 2, end[0], m + t / 2, end[1], ink);
    else
        fill_rect(c, end[0], m - (t - 1) / 2, end[1], m + t / 2, ink);
}

/* 1 when point i of s is drawn (both coordinates valid). */
static int point_ok(const layout *L, const series *s, int i)
{
    return valid(&L->ax, s->x[i]) && valid(&L->ay, s->y[i]);
}

/* Series k: error bars, then the line (broken at skipped points), then the
 * markers on top. */
static void draw_series(canvas *c, const layout *L, const series *s, int k)
{
    const unsigned char *ink = PALETTE[k % 8];
    const int sc = L->sc;
    for (int i = 0; i < s->n; i++) {
        if (!point_ok(L, s, i))
            continue;
        if (s->yerr)
            error_bar(c, L, s->x[i], s->y[i], s->yerr[i], 1, ink);
        if (s->xerr)
            error_bar(c, L, s->x[i], s->y[i], s->xerr[i], 0, ink);
    }
    if (s->style & PLOT_LINES)
        for (int i = 1; i < s->n; i++)
            if (point_ok(L, s, i - 1) && point_ok(L, s, i))
                segment(c, map_x(L, s->x[i - 1]), map_y(L, s->y[i - 1]), map_x(L, s->x[i]),
                        map_y(L, s->y[i]), sc, ink);
    if (s->style & PLOT_POINTS)
        for (int i = 0; i < s->n; i++)
            if (point_ok(L, s, i))
                marker(c, k % MARK_KINDS, map_x(L, s->x[i]), map_y(L, s->y[i]), 3.5 * sc, sc,
                       ink);
}

/* An inclusive pixel rectangle. */
typedef struct {
    int x0, y0, x1, y1;
} box;

static int boxes_meet(const box *a, const box *b)
{
    return a->x0 <= b->x1 && b->x0 <= a->x1 && a->y0 <= b->y1 && b->y0 <= a->y1;
}

/* 1 when b meets none of the n boxes in list. */
static int box_free(const box *b, const box *list, int n)
{
    for (int i = 0; i < n; i++)
        if (boxes_meet(b, &list[i]))
            return 0;
    return 1;
}

/* Where a point label goes: text origin (x, y) (top left), its box (halo
 * included; x1 < x0 when the label is not drawn) and whether it sits away
 * from its point (a leader line joins them then). */
typedef struct {
    int x, y, lead;
    box b;
} note_place;

enum { NOTE_NEAR = 8, NOTE_MAXC = NOTE_NEAR + 12 * 2 * 4 * 2 };

/* The candidate positions of a label w pixels wide for the point at pixel
 * (px, py), best first, into x, y (text origin), cost and lead: up-right
 * (the usual place), down-right, up-left, down-left, level right, level
 * left, centred above, centred below (costs 0..7); then a grid of rows a
 * text line apart and columns 24 sc apart on both sides, costing 8 plus
 * the distance from the point to the box, with a leader line.  Returns the
 * count. */
static int note_candidates(int px, int py, int w, int sc, int *x, int *y, double *cost, int *lead)
{
    const int th = GLYPH_H * sc, right = px + 7 * sc, left = px - 7 * sc - w;
    const int mid = py - GLYPH_CAP * sc / 2, up = py - GLYPH_CAP * sc - 3 * sc, dn = py + 4 * sc;
    const int nx[NOTE_NEAR] = {right, right, left, left, right, left, px - w / 2, px - w / 2};
    const int ny[NOTE_NEAR] = {up, dn, up, dn, mid, mid, py - 7 * sc - th, py + 7 * sc};
    int n = 0;
    for (int k = 0; k < NOTE_NEAR; k++, n++) {
        x[n] = nx[k];
        y[n] = ny[k];
        cost[n] = k;
        lead[n] = 0;
    }
    for (int row = 1; row <= 12; row++)
        for (int sgn = -1; sgn <= 1; sgn += 2)
            for (int col = 0; col < 4; col++)
                for (int side = 0; side < 2; side++, n++) {
                    x[n] = side ? left - col * 24 * sc : right + col * 24 * sc;
                    y[n] = mid + sgn * row * (th + 2 * sc);
                    const double gx = side ? px - (x[n] + w) : x[n] - px;
                    cost[n] = NOTE_NEAR + hypot(gx, fabs(y[n] + th / 2.0 - py));
                    lead[n] = 1;
                }
    return n;
}

/* Places every label: first greedily in the order added, each at its
 * cheapest candidate (note_candidates) whose box (halo included) stays
 * inside the data area and meets no label placed so far, no marker and not
 * the legend; failing that, one that meets no label and not the legend
 * (markers allowed, cost + 1000); failing that, the usual place pushed
 * inside the area.  Then three passes of repair: each label in turn moves to
 * a cheaper free candidate, the others staying, so a label pushed far off
 * by an early neighbour comes back once that neighbour has moved.  pos
 * holds pl->nnotes entries. */
static void place_notes(const plot *pl, const layout *L, note_place *pos)
{
    const int sc = L->sc, th = GLYPH_H * sc, maxw = L->x1 - L->x0 - 4 * sc;
    const box area = {L->x0 + sc, L->y0 + sc, L->x1 - sc, L->y1 - sc};
    int nmark = 0;
    for (int k = 0; k < pl->nser; k++)
        nmark += pl->ser[k].n;
    const int nn = pl->nnotes;
    box *marks = malloc((size_t)(nmark + 1) * sizeof *marks);
    box *labels = malloc((size_t)(nn + 1) * sizeof *labels); /* placed boxes, by note */
    double *cur = malloc((size_t)(nn + 1) * sizeof *cur);     /* cost of each placement */
    int nm = 0;
    const int r = (int)ceil(4.5 * sc) + sc; /* the largest marker (1.3 r triangle) and halo */
    for (int k = 0; marks && k < pl->nser; k++)
        if (pl->ser[k].style & PLOT_POINTS)
            for (int i = 0; i < pl->ser[k].n; i++)
                if (point_ok(L, &pl->ser[k], i)) {
                    const int x = pix(map_x(L, pl->ser[k].x[i])), y = pix(map_y(L, pl->ser[k].y[i]));
                    marks[nm++] = (box){x - r, y - r, x + r, y + r};
                }
    const int have_legend = L->lrows > 0 && !L->outside;
    const box legend = {L->bx, L->by, L->bx + L->bw - 1, L->by + L->bh - 1};
    for (int i = 0; i < nn; i++) {
        pos[i].b = (box){0, 0, -1, -1};
        pos[i].lead = 0;
        if (labels)
            labels[i] = pos[i].b;
    }
    for (int pass = 0; pass < 4; pass++)
        for (int i = 0; i < nn; i++) {
            const note *n = &pl->notes[i];
            if (!valid(&L->ax, n->x) || !valid(&L->ay, n->y) || !n->text[0])
                continue;
            if (pass > 0 && (!labels || !cur || cur[i] < 1))
                continue; /* repair: only labels away from their best place */
            const int px = pix(map_x(L, n->x)), py = pix(map_y(L, n->y));
            const int w = fitted_width(n->text, maxw, sc);
            int cx[NOTE_MAXC], cy[NOTE_MAXC], lead[NOTE_MAXC];
            double cost[NOTE_MAXC];
            const int nc = note_candidates(px, py, w, sc, cx, cy, cost, lead);
            int pick = -1;
            double best = pass > 0 ? cur[i] : HUGE_VAL;
            for (int k = 0; k < nc; k++) {
                const box b = {cx[k] - sc, cy[k] - sc, cx[k] + w - 1 + sc, cy[k] + th - 1 + sc};
                if (b.x0 < area.x0 || b.y0 < area.y0 || b.x1 > area.x1 || b.y1 > area.y1)
                    continue;
                if (have_legend && boxes_meet(&b, &legend))
                    continue;
                int free_of_labels = 1;
                for (int j = 0; labels && j < nn && free_of_labels; j++)
                    free_of_labels = j == i || !boxes_meet(&b, &labels[j]);
                if (!free_of_labels)
                    continue;
                const double c = cost[k] + (marks && !box_free(&b, marks, nm) ? 1000 : 0);
                if (c < best) {
                    best = c;
                    pick = k;
                }
            }
            if (pick < 0 && pass > 0)
                continue;
            if (pick < 0) { /* nothing fits inside: the usual place, pushed in */
                pick = 0;
                cx[0] = cx[0] + w > area.x1 - sc ? area.x1 - sc - w + 1 : cx[0];
                cx[0] = cx[0] < area.x0 + sc ? area.x0 + sc : cx[0];
                cy[0] = cy[0] < area.y0 + sc ? py + 5 * sc : cy[0];
                best = 2000;
            }
            pos[i].x = cx[pick];
            pos[i].y = cy[pick];
            pos[i].lead = lead[pick];
            pos[i].b = (box){cx[pick] - sc, cy[pick] - sc, cx[pick] + w - 1 + sc, cy[pick] + th - 1 + sc};
            if (labels)
                labels[i] = pos[i].b;
            if (cur)
                cur[i] = best;
        }
    free(marks);
    free(labels);
    free(cur);
}

/* Draws the labels where place_notes put them, each on a white halo that
 * keeps it readable over grid lines and bars; a label moved away from its
 * point gets a thin grey leader to it. */
static void draw_notes(canvas *c, const plot *pl, const layout *L)
{
    if (pl->nnotes == 0)
        return;
    note_place *pos = malloc((size_t)pl->nnotes * sizeof *pos);
    if (!pos)
        return;
    place_notes(pl, L, pos);
    const int sc = L->sc, maxw = L->x1 - L->x0 - 4 * sc;
    for (int i = 0; i < pl->nnotes; i++) {
        const note_place *q = &pos[i];
        if (q->b.x1 < q->b.x0 || !q->lead)
            continue;
        const double px = map_x(L, pl->notes[i].x), py = map_y(L, pl->notes[i].y);
        const double ex = q->b.x0 > px ? q->b.x0 : q->b.x1, ey = (q->b.y0 + q->b.y1) / 2.0;
        segment(c, px, py, ex, ey, 0.5 * sc, LEADER);
    }
    for (int i = 0; i < pl->nnotes; i++) {
        const note_place *q = &pos[i];
        if (q->b.x1 < q->b.x0)
            continue;
        const char *text = pl->notes[i].text;
        for (int dy = -1; dy <= 1; dy++)
            for (int dx = -1; dx <= 1; dx++)
                if (dx || dy)
                    draw_text(c, q->x + dx * sc, q->y + dy * sc, text, maxw, sc, 0, -1, WHITE);
        draw_text(c, q->x, q->y, text, maxw, sc, 0, -1, INK);
    }
    free(pos);
}

/* The frame, tick marks and tick labels; a label that would overlap the
 * previous one is left out. */
static void draw_axes(canvas *c, const layout *L)
{
    const int sc = L->sc, tick = 4 * sc;
    fill_rect(c, L->x0, L->y0, L->x1, L->y0 + sc - 1, FRAME);
    fill_rect(c, L->x0, L->y1 - sc + 1, L->x1, L->y1, FRAME);
    fill_rect(c, L->x0, L->y0, L->x0 + sc - 1, L->y1, FRAME);
    fill_rect(c, L->x1 - sc + 1, L->y0, L->x1, L->y1, FRAME);
    char b[64];
    int prev = -1000000;
    for (int i = 0; i < L->ax.nt; i++) {
        const int x = pix(map_x(L, L->ax.t[i]));
        fill_rect(c, x, L->y1 + 1, x + sc - 1, L->y1 + tick, FRAME);
        axis_label(&L->ax, L->ax.t[i], b, sizeof b);
        const int w = text_width(b, sc);
        if (x - w / 2 < prev + 2 * sc)
            continue;
        draw_chars(c, x - w / 2, L->y1 + tick + 3 * sc, b, strlen(b), sc, 0, INK);
        prev = x - w / 2 + w;
    }
    prev = 1000000;
    for (int i = 0; i < L->ay.nt; i++) {
        const int y = pix(map_y(L, L->ay.t[i]));
        fill_rect(c, L->x0 - tick, y, L->x0 - 1, y + sc - 1, FRAME);
        axis_label(&L->ay, L->ay.t[i], b, sizeof b);
        const int top = y - GLYPH_CAP * sc / 2;
        if (top + GLYPH_H * sc > prev)
            continue;
        draw_chars(c, L->x0 - tick - 3 * sc - text_width(b, sc), top, b, strlen(b), sc, 0, INK);
        prev = top;
    }
    for (int xy = 0; xy < 2; xy++) { /* minor ticks on log axes */
        const axis *a = xy ? &L->ay : &L->ax;
        if (!a->every_decade)
            continue;
        for (double d = floor(a->lo); d <= a->hi; d++)
            for (int m = 2; m <= 9; m++) {
                const double v = m * pow(10, d), u = plotted(a, v);
                if (u < a->lo || u > a->hi)
                    continue;
                if (xy) {
                    int y = pix(map_y(L, v));
                    fill_rect(c, L->x0 - tick / 2, y, L->x0 - 1, y, FRAME);
                } else {
                    int x = pix(map_x(L, v));
                    fill_rect(c, x, L->y1 + 1, x, L->y1 + tick / 2, FRAME);
                }
            }
    }
}

/* Number of data points (and of samples along lines) inside the box
 * bx..bx+bw x by..by+bh: the legend goes to the emptiest corner. */
static int crowding(const plot *pl, const layout *L, int bx, int by, int bw, int bh)
{
    int n = 0;
    for (int k = 0; k < pl->nser; k++) {
        const series *s = &pl->ser[k];
        for (int i = 0; i < s->n; i++) {
            if (!point_ok(L, s, i))
                continue;
            const int lines = (s->style & PLOT_LINES) && i + 1 < s->n && point_ok(L, s, i + 1);
            for (int q = 0; q < (lines ? 8 : 1); q++) {
                double f = q / 8.0;
                double x = map_x(L, s->x[i]), y = map_y(L, s->y[i]);
                if (q) {
                    x += f * (map_x(L, s->x[i + 1]) - x);
                    y += f * (map_y(L, s->y[i + 1]) - y);
                }
                n += x >= bx && x <= bx + bw && y >= by && y <= by + bh;
            }
        }
    }
    for (int i = 0; i < pl->nnotes; i++)
        if (valid(&L->ax, pl->notes[i].x) && valid(&L->ay, pl->notes[i].y)) {
            const double x = map_x(L, pl->notes[i].x), y = map_y(L, pl->notes[i].y);
            n += x >= bx && x <= bx + bw && y >= by && y <= by + bh;
        }
    return n;
}

#define LEGEND_INNER(sc) (6 * (sc))     /* padding inside the box */
#define LEGEND_SAMPLE(sc) (22 * (sc))   /* line / marker sample */
#define LEGEND_GAP(sc) (6 * (sc))       /* sample to label */
#define LEGEND_ROW(sc) (13 * (sc))      /* row pitch */
#define LEGEND_MARGIN(sc) (6 * (sc))    /* box to the frame */

/* Sizes the legend for labels cut to L->maxlab pixels: one row per
 * labelled series, as many as fit the area's height.  L->lrows = 0 when
 * there is nothing to show or no room. */
static void legend_measure(const plot *pl, layout *L)
{
    const int sc = L->sc, inner = LEGEND_INNER(sc), rowh = LEGEND_ROW(sc);
    int rows = 0, lw = 0;
    L->lrows = 0;
    if (L->maxlab < 4 * GLYPH_W * sc)
        return; /* too narrow a chart for a useful legend */
    for (int k = 0; k < pl->nser; k++)
        if (pl->ser[k].label[0]) {
            const int w = fitted_width(pl->ser[k].label, L->maxlab, sc);
            lw = w > lw ? w : lw;
            rows++;
        }
    const int fit = (L->y1 - L->y0 - 2 * LEGEND_MARGIN(sc) - 2 * inner + 4 * sc) / rowh;
    L->lrows = rows < fit ? rows : fit;
    L->bw = inner + LEGEND_SAMPLE(sc) + LEGEND_GAP(sc) + lw + inner;
    L->bh = 2 * inner + L->lrows * rowh - 4 * sc;
}

/* Puts the legend in the corner of the data area that covers the fewest
 * points (ties: top right, top left, bottom right, bottom left); returns
 * how many it covers there. */
static int legend_place_inside(const plot *pl, layout *L)
{
    const int sc = L->sc, m = LEGEND_MARGIN(sc);
    const int cx[4] = {L->x1 - m - L->bw, L->x0 + m, L->x1 - m - L->bw, L->x0 + m};
    const int cy[4] = {L->y0 + m, L->y0 + m, L->y1 - m - L->bh, L->y1 - m - L->bh};
    int best = 0, bestn = -1;
    for (int i = 0; i < 4; i++) {
        int n = crowding(pl, L, cx[i] - 4 * sc, cy[i] - 4 * sc, L->bw + 8 * sc, L->bh + 8 * sc);
        if (bestn < 0 || n < bestn) {
            best = i;
            bestn = n;
        }
    }
    L->bx = cx[best];
    L->by = cy[best];
    L->outside = 0;
    return bestn;
}

/* The layout plot_render draws: margins from the text, and the legend in an
 * empty corner of the data area, or, when every corner covers data and the
 * legend is at most 30 % of the width, to the right of a narrower area. */
static void full_layout(const plot *pl, layout *L)
{
    layout_compute(pl, 0, L);
    L->maxlab = (L->x1 - L->x0) / 2 - LEGEND_SAMPLE(L->sc) - LEGEND_GAP(L->sc) -
                2 * LEGEND_INNER(L->sc);
    legend_measure(pl, L);
    if (!L->lrows || legend_place_inside(pl, L) == 0 || L->bw > pl->w * 3 / 10)
        return;
    const int maxlab = L->maxlab, m = LEGEND_MARGIN(L->sc);
    layout_compute(pl, L->bw + 2 * m, L);
    L->maxlab = maxlab;
    legend_measure(pl, L);
    L->bx = L->x1 + m;
    L->by = L->y0;
    L->outside = 1;
}

/* The legend box of full_layout: a line and/or marker sample per labelled
 * series, then its label (cut with ".." to L->maxlab pixels). */
static void draw_legend(canvas *c, const plot *pl, const layout *L)
{
    const int sc = L->sc, inner = LEGEND_INNER(sc), sample = LEGEND_SAMPLE(sc);
    if (L->lrows <= 0)
        return;
    if (L->outside)
        clip_all(c);
    else
        clip_to(c, L->x0 + sc, L->y0 + sc, L->x1 - sc, L->y1 - sc);
    const int bx = L->bx, by = L->by;
    fill_rect(c, bx, by, bx + L->bw - 1, by + L->bh - 1, LEGEND_EDGE);
    fill_rect(c, bx + 1, by + 1, bx + L->bw - 2, by + L->bh - 2, WHITE);
    int r = 0;
    for (int k = 0; k < pl->nser && r < L->lrows; k++) {
        const series *s = &pl->ser[k];
        if (!s->label[0])
            continue;
        const int ty = by + inner + r * LEGEND_ROW(sc), yc = ty + GLYPH_CAP * sc / 2;
        const int sx = bx + inner;
        if (s->style & PLOT_LINES)
            segment(c, sx, yc, sx + sample, yc, sc, PALETTE[k % 8]);
        if (s->style & PLOT_POINTS)
            marker(c, k % MARK_KINDS, sx + sample / 2.0, yc, 3.5 * sc, sc, PALETTE[k % 8]);
        draw_text(c, sx + sample + LEGEND_GAP(sc), ty, s->label, L->maxlab, sc, 0, -1, INK);
        r++;
    }
    clip_all(c);
}

/* Draws s centred on column cx but kept within columns lo..hi (cut to fit
 * them), top at row y. */
static void draw_centred(canvas *c, int cx, int lo, int hi, int y, const char *s, int sc)
{
    const int maxw = hi - lo + 1, w = fitted_width(s, maxw, sc);
    int x = cx - w / 2;
    if (x + w - 1 > hi)
        x = hi - w + 1;
    if (x < lo)
        x = lo;
    draw_text(c, x, y, s, maxw, sc, 0, -1, INK);
}

/* Title (over the data area) and x label (below the tick labels), kept
 * inside the page; the y label rotated to read upwards at the left edge. */
static void draw_labels(canvas *c, const plot *pl, const layout *L)
{
    const int sc = L->sc, pad = 8 * sc, tick = 4 * sc, mid = (L->x0 + L->x1) / 2;
    if (pl->title[0]) {
        int tsc, cut;
        if (title_layout(pl, sc, &tsc, &cut) == 1) {
            draw_centred(c, mid, pad, pl->w - 1 - pad, pad, pl->title, tsc);
        } else {
            char first[512];
            snprintf(first, sizeof first, "%.*s", cut, pl->title);
            draw_centred(c, mid, pad, pl->w - 1 - pad, pad, first, tsc);
            draw_centred(c, mid, pad, pl->w - 1 - pad, pad + (GLYPH_H + 3) * tsc,
                         pl->title + cut + 1, tsc);
        }
    }
    if (pl->xlabel[0])
        draw_centred(c, mid, pad, pl->w - 1 - pad, L->y1 + tick + 3 * sc + GLYPH_H * sc + pad / 2,
                     pl->xlabel, sc);
    if (pl->ylabel[0]) { /* a smaller scale before a cut: the label says what y is */
        int ysc = sc;
        while (ysc > 1 && text_width(pl->ylabel, ysc) > L->y1 - L->y0)
            ysc--;
        draw_text(c, pad + (sc - ysc) * GLYPH_H / 2, (L->y0 + L->y1) / 2, pl->ylabel,
                  L->y1 - L->y0, ysc, 1, 0, INK);
    }
}

/* Contract in plot.h. */
unsigned char *plot_render(const plot *pl)
{
    if (!pl)
        return NULL;
    layout L;
    full_layout(pl, &L);
    canvas c = {malloc((size_t)pl->w * (size_t)pl->h * 3), pl->w, pl->h, 0, 0, 0, 0};
    if (!c.p)
        return NULL;
    memset(c.p, 255, (size_t)pl->w * (size_t)pl->h * 3);
    clip_to(&c, L.x0, L.y0, L.x1, L.y1);
    draw_grid(&c, &L);
    for (int i = 0; i < pl->nhl; i++)
        if (valid(&L.ay, pl->hl[i]))
            dashed_hline(&c, L.x0, L.x1, pix(map_y(&L, pl->hl[i])), L.sc, 6 * L.sc, 4 * L.sc,
                         REFLINE);
    for (int k = 0; k < pl->nser; k++)
        draw_series(&c, &L, &pl->ser[k], k);
    draw_notes(&c, pl, &L);
    clip_all(&c);
    draw_axes(&c, &L);
    draw_labels(&c, pl, &L);
    draw_legend(&c, pl, &L);
    return c.p;
}

/* Contract in plot.h. */
int plot_area(const plot *pl, int *x0, int *y0, int *x1, int *y1, double xr[2], double yr[2])
{
    if (!pl)
        return -1;
    layout L;
    full_layout(pl, &L);
    if (x0)
        *x0 = L.x0;
    if (y0)
        *y0 = L.y0;
    if (x1)
        *x1 = L.x1;
    if (y1)
        *y1 = L.y1;
    if (xr) {
        xr[0] = data_units(&L.ax, L.ax.lo);
        xr[1] = data_units(&L.ax, L.ax.hi);
    }
    if (yr) {
        yr[0] = data_units(&L.ay, L.ay.lo);
        yr[1] = data_units(&L.ay, L.ay.hi);
    }
    return 0;
}

/* Contract in plot.h. */
int plot_write_png(const plot *pl, const char *path, char *err, size_t errlen)
{
    if (!pl || !path || !path[0]) {
        fs_set_err(err, errlen, "plot: %s", pl ? "no output path" : "no plot to write");
        return -1;
    }
    unsigned char *rgb = plot_render(pl);
    if (!rgb) {
        fs_set_err(err, errlen, "cannot write %s: out of memory", path);
        return -1;
    }
    const char *const keys[1] = {"Title"};
    const char *const values[1] = {pl->title};
    int rc = png_write_rgb_file(path, rgb, pl->w, pl->h, pl->title[0] ? 1 : 0, keys, values, err,
                                errlen);
    free(rgb);
    return rc;
}

/* Contract in plot.h. */
int plot_note_boxes(const plot *pl, int *boxes, int max)
{
    if (!pl || max < 0)
        return -1;
    layout L;
    full_layout(pl, &L);
    note_place *pos = pl->nnotes ? malloc((size_t)pl->nnotes * sizeof *pos) : NULL;
    if (pl->nnotes && !pos)
        return -1;
    place_notes(pl, &L, pos);
    int n = pl->nnotes < max ? pl->nnotes : max;
    for (int i = 0; i < n; i++) {
        boxes[4 * i] = pos[i].b.x0;
        boxes[4 * i + 1] = pos[i].b.y0;
        boxes[4 * i + 2] = pos[i].b.x1;
        boxes[4 * i + 3] = pos[i].b.y1;
    }
    free(pos);
    return n;
}

/* Contract in plot.h. */
int plot_auto_scale(int width, int height)
{
    const int m = width < height ? width : height;
    return m < 500 ? 1 : m < 1200 ? 2 : m < 1800 ? 3 : 4;
}

/* Contract in plot.h. */
int plot_font_width(const char *s, int sc)
{
    return s && sc >= 1 ? text_width(s, sc) : 0;
}

/* Contract in plot.h. */
int plot_font_draw(unsigned char *rgb, int w, int h, int x, int y, const char *s, int maxw, int sc,
                   const unsigned char ink[3], const unsigned char *halo)
{
    if (!rgb || w < 1 || h < 1 || !s || !s[0] || sc < 1 || maxw < 1)
        return 0;
    canvas c = {rgb, w, h, 0, 0, w - 1, h - 1};
    if (halo)
        for (int dy = -1; dy <= 1; dy++)
            for (int dx = -1; dx <= 1; dx++)
                if (dx || dy)
                    draw_text(&c, x + dx * sc, y + dy * sc, s, maxw, sc, 0, -1, halo);
    draw_text(&c, x, y, s, maxw, sc, 0, -1, ink);
    return fitted_width(s, maxw, sc);
}
