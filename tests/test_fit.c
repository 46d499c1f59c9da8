/* test_fit.c - fit_saturation, fit_linear and series_read_column on synthetic
 * data and small temporary CSV files. */
#include "fit.h"
#include "harness.h"

#include <stdlib.h>
#include <unistd.h>

#include <gsl/gsl_errno.h>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

enum { NPTS = 200 };
static const double A_TRUE = 230.8, B_TRUE = 377.3, C_TRUE = 1.33e7;
static const double T_LO = 1e6, T_HI = 1e8;

/* t uniform on [T_LO, T_HI] (NPTS points), y = a - b exp(-t/c) + N(0, sd). */
static void make_series(double *t, double *y, double sd, unsigned long seed)
{
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, seed);
    for (int i = 0; i < NPTS; i++) {
        t[i] = T_LO + (T_HI - T_LO) * i / (NPTS - 1);
        y[i] = A_TRUE - B_TRUE * exp(-t[i] / C_TRUE);
        if (sd > 0)
            y[i] += gsl_ran_gaussian(rng, sd);
    }
    gsl_rng_free(rng);
}

static void test_saturation_noisy(test_ctx *ctx)
{
    double t[NPTS], y[NPTS];
    make_series(t, y, 1.0, 1);
    fit_result r;
    CHECK(ctx, fit_saturation(t, y, NPTS, T_LO, T_HI, &r) == 0);
    CHECK(ctx, r.converged == 1);
    CHECK(ctx, r.n == NPTS);
    CHECK_NEAR(ctx, r.a, A_TRUE, 3 * r.sa);
    CHECK_NEAR(ctx, r.b, B_TRUE, 3 * r.sb);
    CHECK_NEAR(ctx, r.c, C_TRUE, 3 * r.sc);
    CHECK(ctx, r.sa > 0 && r.sa < 0.05 * fabs(r.a));
    CHECK(ctx, r.sb > 0 && r.sb < 0.05 * fabs(r.b));
    CHECK(ctx, r.sc > 0 && r.sc < 0.05 * fabs(r.c));
    CHECK(ctx, r.chi2_dof > 0.7 && r.chi2_dof < 1.3); /* noise variance is 1 */
    CHECK(ctx, r.rms > 0.8 && r.rms < 1.2);
    if (getenv("FIT_VERBOSE"))
        printf("     noisy: a = %.6g +- %.3g, b = %.6g +- %.3g, c = %.6g +- %.3g, rms %.4g, "
               "chi2/dof %.4g\n",
               r.a, r.sa, r.b, r.sb, r.c, r.sc, r.rms, r.chi2_dof);
}

/* Over 20 seeds the truth is within 3 se every time and within 1 se about
 * 68% of the time (loosely: at least 8 of 20 per parameter). */
static void test_saturation_error_calibration(test_ctx *ctx)
{
    double t[NPTS], y[NPTS];
    int in1[3] = {0, 0, 0}, bad = 0;
    for (unsigned long seed = 1; seed <= 20; seed++) {
        make_series(t, y, 1.0, seed);
        fit_result r;
        if (fit_saturation(t, y, NPTS, T_LO, T_HI, &r) != 0) {
            bad++;
            continue;
        }
        in1[0] += fabs(r.a - A_TRUE) <= r.sa;
        in1[1] += fabs(r.b - B_TRUE) <= r.sb;
        in1[2] += fabs(r.c - C_TRUE) <= r.sc;
        bad += fabs(r.a - A_TRUE) > 3 * r.sa || fabs(r.b - B_TRUE) > 3 * r.sb ||
               fabs(r.c - C_TRUE) > 3 * r.sc;
    }
    CHECK(ctx, bad == 0);
    for (int k = 0; k < 3; k++)
        CHECK(ctx, in1[k] >= 8);
}

static void test_saturation_exact(test_ctx *ctx)
{
    double t[NPTS], y[NPTS];
    make_series(t, y, 0.0, 1);
    fit_result r;
    CHECK(ctx, fit_saturation(t, y, NPTS, T_LO, T_HI, &r) == 0);
    CHECK(ctx, r.converged == 1);
    CHECK_NEAR(ctx, r.a / A_TRUE, 1.0, 1e-6);
    CHECK_NEAR(ctx, r.b / B_TRUE, 1.0, 1e-6);
    CHECK_NEAR(ctx, r.c / C_TRUE, 1.0, 1e-6);
    CHECK(ctx, r.rms < 1e-6);
}

/* Wild early points outside the window and a NaN inside it change nothing. */
static void test_saturation_window(test_ctx *ctx)
{
    enum { EXTRA = 30 };
    double t[NPTS + EXTRA + 1], y[NPTS + EXTRA + 1];
    make_series(t, y, 0.0, 1);
    for (int i = 0; i < EXTRA; i++) {
        t[NPTS + i] = i < EXTRA / 2 ? 1e4 * (i + 1) : T_HI * (1.5 + i); /* before, after */
        y[NPTS + i] = (i % 2 ? 1e6 : -1e6) * (i + 1);
    }
    t[NPTS + EXTRA] = 5e7;
    y[NPTS + EXTRA] = NAN; /* in the window, skipped */
    fit_result r;
    CHECK(ctx, fit_saturation(t, y, NPTS + EXTRA + 1, T_LO, T_HI, &r) == 0);
    CHECK(ctx, r.n == NPTS);
    CHECK_NEAR(ctx, r.a / A_TRUE, 1.0, 1e-6);
    CHECK_NEAR(ctx, r.b / B_TRUE, 1.0, 1e-6);
    CHECK_NEAR(ctx, r.c / C_TRUE, 1.0, 1e-6);

    /* A sub-window (the saturated half only) still fits exact data. */
    CHECK(ctx, fit_saturation(t, y, NPTS + EXTRA + 1, 2e7, 6e7, &r) == 0);
    CHECK_NEAR(ctx, r.c / C_TRUE, 1.0, 1e-6);
}

static void test_saturation_too_few(test_ctx *ctx)
{
    double t[NPTS], y[NPTS];
    make_series(t, y, 0.0, 1);
    fit_result r;
    /* points at 1e6, 1.4975e6, ... : [1e6, 2.2e6] holds 3 of them */
    CHECK(ctx, fit_saturation(t, y, NPTS, 0, 2.2e6, &r) == -1);
    CHECK(ctx, r.converged == 0);
    CHECK(ctx, r.n == 3);
    CHECK(ctx, fit_saturation(t, y, NPTS, 0, 2.6e6, &r) == 0); /* 4 points: enough */
    CHECK(ctx, r.n == 4);
    CHECK(ctx, fit_saturation(t, y, 0, 0, 1e9, &r) == -1 && r.converged == 0 && r.n == 0);
    CHECK(ctx, fit_saturation(NULL, NULL, 0, 0, 1e9, &r) == -1);
    CHECK(ctx, fit_saturation(t, y, NPTS, 3e8, 1e9, &r) == -1 && r.n == 0);
    CHECK(ctx, fit_saturation(t, y, NPTS, T_LO, T_HI, NULL) == -1);
    /* all t equal */
    double tc[5] = {1, 1, 1, 1, 1}, yc[5] = {1, 2, 3, 4, 5};
    CHECK(ctx, fit_saturation(tc, yc, 5, 0, 2, &r) == -1 && r.converged == 0);
}

/* Growth that does not level off is unresolved and reported so before the
 * solver runs; a saturation slower than the window but inside the profile
 * grid (c = 50 T_HI) is not, and still fits, as the noisy series does. */
static void test_saturation_unresolved(test_ctx *ctx)
{
    double t[NPTS], y[NPTS], g[NPTS];
    make_series(t, y, 1.0, 5);
    fit_result r;
    CHECK(ctx, fit_saturation(t, y, NPTS, T_LO, T_HI, &r) == 0 && !r.unresolved);
    for (int i = 0; i < NPTS; i++) { /* a line, then accelerating growth with noise */
        g[i] = 2.0 + 3e-7 * t[i];
        y[i] = 1e-14 * t[i] * t[i] + (y[i] - (A_TRUE - B_TRUE * exp(-t[i] / C_TRUE)));
    }
    CHECK(ctx, fit_saturation(t, g, NPTS, T_LO, T_HI, &r) == -1);
    CHECK(ctx, r.converged == 0 && r.unresolved == 1 && r.n == NPTS);
    CHECK(ctx, fit_saturation(t, y, NPTS, T_LO, T_HI, &r) == -1 && r.unresolved == 1);
    const double c_slow = 50 * T_HI;
    for (int i = 0; i < NPTS; i++)
        y[i] = A_TRUE - B_TRUE * exp(-t[i] / c_slow);
    CHECK(ctx, fit_saturation(t, y, NPTS, T_LO, T_HI, &r) == 0);
    CHECK(ctx, r.converged == 1 && r.unresolved == 0);
    CHECK_NEAR(ctx, r.c / c_slow, 1.0, 1e-3);
    /* constant data: a flat profile, left to the solver as before */
    for (int i = 0; i < NPTS; i++)
        y[i] = 7.0;
    fit_saturation(t, y, NPTS, T_LO, T_HI, &r);
    CHECK(ctx, r.unresolved == 0);
}

static int handler_calls;
static void my_handler(const char *reason, const char *file, int line, int gsl_errno)
{
    (void)reason, (void)file, (void)line, (void)gsl_errno;
    handler_calls++;
}

/* The caller's GSL error handler is restored and never called. */
static void test_error_handler_restored(test_ctx *ctx)
{
    gsl_error_handler_t *prev = gsl_set_error_handler(my_handler);
    double t[NPTS], y[NPTS];
    make_series(t, y, 1.0, 3);
    fit_result r;
    fit_saturation(t, y, NPTS, T_LO, T_HI, &r);
    double flat[NPTS];
    for (int i = 0; i < NPTS; i++)
        flat[i] = 7.0; /* b = 0: the c direction is singular */
    fit_saturation(t, flat, NPTS, T_LO, T_HI, &r);
    double s, c;
    fit_linear(t, y, NPTS, T_LO, T_HI, &s, &c, NULL, NULL, NULL);
    CHECK(ctx, gsl_set_error_handler(prev) == my_handler);
    CHECK(ctx, handler_calls == 0);
}

static void test_linear(test_ctx *ctx)
{
    const double S = 2.5e-6, I = 40.0;
    double t[NPTS], y[NPTS];
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 1);
    for (int i = 0; i < NPTS; i++) {
        t[i] = T_LO + (T_HI - T_LO) * i / (NPTS - 1);
        y[i] = I + S * t[i] + gsl_ran_gaussian(rng, 1.0);
    }
    gsl_rng_free(rng);
    double s, c, ss, sc, rms;
    CHECK(ctx, fit_linear(t, y, NPTS, T_LO, T_HI, &s, &c, &ss, &sc, &rms) == 0);
    CHECK_NEAR(ctx, s, S, 3 * ss);
    CHECK_NEAR(ctx, c, I, 3 * sc);
    CHECK(ctx, ss > 0 && ss < 0.05 * S);
    CHECK(ctx, sc > 0 && sc < 0.05 * I);
    CHECK(ctx, rms > 0.8 && rms < 1.2);

    /* Exact line, wild points outside the window. */
    double te[NPTS + 2], ye[NPTS + 2];
    for (int i = 0; i < NPTS; i++) {
        te[i] = t[i];
        ye[i] = I + S * t[i];
    }
    te[NPTS] = 0;
    ye[NPTS] = 1e9;
    te[NPTS + 1] = 2e8;
    ye[NPTS + 1] = -1e9;
    CHECK(ctx, fit_linear(te, ye, NPTS + 2, T_LO, T_HI, &s, &c, &ss, &sc, &rms) == 0);
    CHECK_NEAR(ctx, s / S, 1.0, 1e-12);
    CHECK_NEAR(ctx, c / I, 1.0, 1e-12);
    CHECK(ctx, rms < 1e-9);

    /* Too few points, degenerate t, NULL outputs. */
    CHECK(ctx, fit_linear(t, y, NPTS, 0, 1.6e6, &s, &c, NULL, NULL, NULL) == -1); /* 2 pts */
    CHECK(ctx, fit_linear(t, y, NPTS, 0, 2.2e6, &s, &c, NULL, NULL, NULL) == 0);  /* 3 pts */
    double tc[4] = {5, 5, 5, 5};
    CHECK(ctx, fit_linear(tc, y, 4, 0, 10, &s, &c, NULL, NULL, NULL) == -1);
    CHECK(ctx, fit_linear(t, y, NPTS, T_LO, T_HI, NULL, &c, NULL, NULL, NULL) == -1);
}

/* Writes text to a fresh temporary file; path gets its name. */
static int write_temp(char *path, size_t len, const char *text)
{
    snprintf(path, len, "/tmp/test_fit_XXXXXX");
    int fd = mkstemp(path);
    if (fd < 0)
        return -1;
    FILE *f = fdopen(fd, "w");
    if (!f) {
        close(fd);
        return -1;
    }
    fputs(text, f);
    return fclose(f);
}

static void test_csv_read(test_ctx *ctx)
{
    char path[64], err[256];
    CHECK(ctx, write_temp(path, sizeof path,
                          "t,mcs,hmax,hmin\n"
                          "0,0,1.5,-1\n"
                          "10201, 1 , 2.25 ,-2\r\n"
                          "\n"
                          "2.0402e4,2,3.5e0,-3\n") == 0);
    double *t, *y;
    size_t n;
    CHECK(ctx, series_read_column(path, "hmax", &t, &y, &n, err, sizeof err) == 0);
    CHECK(ctx, n == 3);
    if (n == 3) {
        CHECK(ctx, t[0] == 0 && t[1] == 10201 && t[2] == 20402);
        CHECK(ctx, y[0] == 1.5 && y[1] == 2.25 && y[2] == 3.5);
    }
    free(t);
    free(y);
    CHECK(ctx, series_read_column(path, "hmin", &t, &y, &n, err, sizeof err) == 0);
    CHECK(ctx, n == 3 && y[2] == -3);
    free(t);
    free(y);

    /* missing column */
    CHECK(ctx, series_read_column(path, "relief", &t, &y, &n, err, sizeof err) == -1);
    CHECK(ctx, t == NULL && y == NULL && n == 0);
    CHECK(ctx, strstr(err, "relief") != NULL && strstr(err, path) != NULL);
    /* NULL err with errlen 0 is fine */
    CHECK(ctx, series_read_column(path, "relief", &t, &y, &n, NULL, 0) == -1);
    remove(path);

    /* malformed number on line 3 */
    CHECK(ctx, write_temp(path, sizeof path, "t,hmax\n1,2\n2,3x\n3,4\n") == 0);
    CHECK(ctx, series_read_column(path, "hmax", &t, &y, &n, err, sizeof err) == -1);
    CHECK(ctx, t == NULL && y == NULL && n == 0);
    CHECK(ctx, strstr(err, ":3:") != NULL && strstr(err, "3x") != NULL);
    remove(path);

    /* empty field in t on line 2 */
    CHECK(ctx, write_temp(path, sizeof path, "t,hmax\n,2\n") == 0);
    CHECK(ctx, series_read_column(path, "hmax", &t, &y, &n, err, sizeof err) == -1);
    CHECK(ctx, strstr(err, ":2:") != NULL);
    remove(path);

    /* too few fields on line 4 */
    CHECK(ctx, write_temp(path, sizeof path, "t,a,hmax\n1,2,3\n2,3,4\n3,4\n") == 0);
    CHECK(ctx, series_read_column(path, "hmax", &t, &y, &n, err, sizeof err) == -1);
    CHECK(ctx, strstr(err, ":4:") != NULL);
    remove(path);

    /* no t column; empty file; header only (0 rows is fine) */
    CHECK(ctx, write_temp(path, sizeof path, "time,hmax\n1,2\n") == 0);
    CHECK(ctx, series_read_column(path, "hmax", &t, &y, &n, err, sizeof err) == -1);
    CHECK(ctx, strstr(err, "\"t\"") != NULL);
    remove(path);
    CHECK(ctx, write_temp(path, sizeof path, "") == 0);
    CHECK(ctx, series_read_column(path, "hmax", &t, &y, &n, err, sizeof err) == -1);
    CHECK(ctx, strstr(err, "empty") != NULL);
    remove(path);
    CHECK(ctx, write_temp(path, sizeof path, "t,hmax\n") == 0);
    CHECK(ctx, series_read_column(path, "hmax", &t, &y, &n, err, sizeof err) == 0 && n == 0);
    free(t);
    free(y);
    remove(path);

    /* missing file; truncated message stays NUL-terminated */
    CHECK(ctx, series_read_column("/nonexistent/dir/series.csv", "hmax", &t, &y, &n, err,
                                  sizeof err) == -1);
    CHECK(ctx, strstr(err, "cannot open") != NULL && strstr(err, "/nonexistent/dir") != NULL);
    char small[8];
    CHECK(ctx, series_read_column("/nonexistent/dir/series.csv", "hmax", &t, &y, &n, small,
                                  sizeof small) == -1);
    CHECK(ctx, strlen(small) == sizeof small - 1);
}

/* Round trip: a synthetic series written as CSV, read back and fitted. */
static void test_csv_fit_roundtrip(test_ctx *ctx)
{
    double t0[NPTS], y0[NPTS];
    make_series(t0, y0, 1.0, 2);
    char path[64], err[256];
    snprintf(path, sizeof path, "/tmp/test_fit_XXXXXX");
    int fd = mkstemp(path);
    CHECK(ctx, fd >= 0);
    if (fd < 0)
        return;
    FILE *f = fdopen(fd, "w");
    fprintf(f, "t,mcs,hmax\n");
    for (int i = 0; i < NPTS; i++)
        fprintf(f, "%.17g,%.17g,%.17g\n", t0[i], t0[i] / 10201, y0[i]);
    fclose(f);
    double *t, *y;
    size_t n;
    CHECK(ctx, series_read_column(path, "hmax", &t, &y, &n, err, sizeof err) == 0);
    remove(path);
    CHECK(ctx, n == NPTS);
    fit_result r;
    CHECK(ctx, fit_saturation(t, y, n, T_LO, T_HI, &r) == 0);
    CHECK_NEAR(ctx, r.c, C_TRUE, 3 * r.sc);
    free(t);
    free(y);
}

static const test_case cases[] = {
    {"saturation_noisy", test_saturation_noisy},
    {"saturation_error_calibration", test_saturation_error_calibration},
    {"saturation_exact", test_saturation_exact},
    {"saturation_window", test_saturation_window},
    {"saturation_too_few", test_saturation_too_few},
    {"saturation_unresolved", test_saturation_unresolved},
    {"error_handler_restored", test_error_handler_restored},
    {"linear", test_linear},
    {"csv_read", test_csv_read},
    {"csv_fit_roundtrip", test_csv_fit_roundtrip},
};

int main(int argc, char **argv)
{
    return test_run_all(cases, (int)(sizeof cases / sizeof *cases), argc > 1 ? argv[1] : NULL);
}
