/* observe.c - whole-lattice observables (see observe.h). */
#include "observe.h"

#include <math.h>
#include <stdlib.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#if defined(__SSE2__) && !defined(RIPPLES_FLOAT)
#include <emmintrin.h>
#define OBS_SSE2 1
#endif
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && !defined(RIPPLES_FLOAT)
#include <immintrin.h>
#define OBS_AVX 1
#endif

/* The row scans keep OBS_LANES partial sums (and minima, maxima) side by
 * side: element x goes to lane x % OBS_LANES, the lanes are combined in
 * lane order, the last W % OBS_LANES elements are added after.  The order of
 * the additions is then fixed by this source, not by the compiler, so the
 * result is the same in every build and on every CPU (scalar, SSE2 pairs,
 * AVX quads, any -O), where a single running sum is a chain of dependent
 * adds that no compiler may reorder without -ffast-math. */
#define OBS_LANES 8

#ifdef OBS_AVX
/* The lane loops of row_stats and row_sq_dev with the lanes as two quads of
 * doubles (AVX, chosen at run time: obs_avx): the same operations on the
 * same lanes as the pairs and the scalar loop.  They fill s (and mx, mn)
 * and return the first element they left. */
__attribute__((target("avx"))) static int lanes_stats_avx(const double *r, int n, double *s,
                                                          double *mx, double *mn)
{
    __m256d s0 = _mm256_setzero_pd(), s1 = s0;
    __m256d x0 = _mm256_set1_pd(-HUGE_VAL), x1 = x0;
    __m256d n0 = _mm256_set1_pd(HUGE_VAL), n1 = n0;
    int x = 0;
    for (; x + OBS_LANES <= n; x += OBS_LANES) {
        const __m256d v0 = _mm256_loadu_pd(r + x), v1 = _mm256_loadu_pd(r + x + 4);
        s0 = _mm256_add_pd(s0, v0), s1 = _mm256_add_pd(s1, v1);
        x0 = _mm256_max_pd(v0, x0), x1 = _mm256_max_pd(v1, x1);
        n0 = _mm256_min_pd(v0, n0), n1 = _mm256_min_pd(v1, n1);
    }
    _mm256_storeu_pd(s, s0), _mm256_storeu_pd(s + 4, s1);
    _mm256_storeu_pd(mx, x0), _mm256_storeu_pd(mx + 4, x1);
    _mm256_storeu_pd(mn, n0), _mm256_storeu_pd(mn + 4, n1);
    return x;
}

__attribute__((target("avx"))) static int lanes_sq_avx(const double *r, int n, double mean,
                                                       double *s)
{
    const __m256d m = _mm256_set1_pd(mean);
    __m256d s0 = _mm256_setzero_pd(), s1 = s0;
    int x = 0;
    for (; x + OBS_LANES <= n; x += OBS_LANES) {
        const __m256d d0 = _mm256_sub_pd(_mm256_loadu_pd(r + x), m);
        const __m256d d1 = _mm256_sub_pd(_mm256_loadu_pd(r + x + 4), m);
        s0 = _mm256_add_pd(s0, _mm256_mul_pd(d0, d0));
        s1 = _mm256_add_pd(s1, _mm256_mul_pd(d1, d1));
    }
    _mm256_storeu_pd(s, s0), _mm256_storeu_pd(s + 4, s1);
    return x;
}
#endif

/* 1 if this CPU (and its OS) runs AVX, for the lane loops above; else 0. */
static int obs_avx(void)
{
#ifdef OBS_AVX
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx") != 0;
#else
    return 0;
#endif
}

/* The lane loop of row_stats: fills the lanes' sums, maxima and minima and
 * returns the first element it left.  With SSE2 (double heights) the lanes
 * are four pairs of doubles: the same adds on the same lanes, and
 * maxpd(v, m) / minpd(v, m) give m unless v > m (v < m), as the scalar
 * tests do, NaN and signed zeros alike. */
static int lanes_stats(const height_t *r, int n, double *s, double *mx, double *mn)
{
    int x = 0;
#ifdef OBS_SSE2
    __m128d s0 = _mm_setzero_pd(), s1 = s0, s2 = s0, s3 = s0;
    __m128d x0 = _mm_set1_pd(-HUGE_VAL), x1 = x0, x2 = x0, x3 = x0;
    __m128d n0 = _mm_set1_pd(HUGE_VAL), n1 = n0, n2 = n0, n3 = n0;
    for (; x + OBS_LANES <= n; x += OBS_LANES) {
        const __m128d v0 = _mm_loadu_pd(r + x), v1 = _mm_loadu_pd(r + x + 2);
        const __m128d v2 = _mm_loadu_pd(r + x + 4), v3 = _mm_loadu_pd(r + x + 6);
        s0 = _mm_add_pd(s0, v0), s1 = _mm_add_pd(s1, v1);
        s2 = _mm_add_pd(s2, v2), s3 = _mm_add_pd(s3, v3);
        x0 = _mm_max_pd(v0, x0), x1 = _mm_max_pd(v1, x1);
        x2 = _mm_max_pd(v2, x2), x3 = _mm_max_pd(v3, x3);
        n0 = _mm_min_pd(v0, n0), n1 = _mm_min_pd(v1, n1);
        n2 = _mm_min_pd(v2, n2), n3 = _mm_min_pd(v3, n3);
    }
    _mm_storeu_pd(s, s0), _mm_storeu_pd(s + 2, s1), _mm_storeu_pd(s + 4, s2);
    _mm_storeu_pd(s + 6, s3);
    _mm_storeu_pd(mx, x0), _mm_storeu_pd(mx + 2, x1), _mm_storeu_pd(mx + 4, x2);
    _mm_storeu_pd(mx + 6, x3);
    _mm_storeu_pd(mn, n0), _mm_storeu_pd(mn + 2, n1), _mm_storeu_pd(mn + 4, n2);
    _mm_storeu_pd(mn + 6, n3);
#else
    for (int k = 0; k < OBS_LANES; k++) {
        s[k] = 0.0;
        mx[k] = -HUGE_VAL;
        mn[k] = HUGE_VAL;
    }
    for (; x + OBS_LANES <= n; x += OBS_LANES)
        for (int k = 0; k < OBS_LANES; k++) {
            const double v = r[x + k];
            s[k] += v;
            mx[k] = v > mx[k] ? v : mx[k];
            mn[k] = v < mn[k] ? v : mn[k];
        }
#endif
    return x;
}

/* The lane loop of row_sq_dev, as lanes_stats. */
static int lanes_sq(const height_t *r, int n, double mean, double *s)
{
    int x = 0;
#ifdef OBS_SSE2
    const __m128d m = _mm_set1_pd(mean);
    __m128d s0 = _mm_setzero_pd(), s1 = s0, s2 = s0, s3 = s0;
    for (; x + OBS_LANES <= n; x += OBS_LANES) {
        const __m128d d0 = _mm_sub_pd(_mm_loadu_pd(r + x), m);
        const __m128d d1 = _mm_sub_pd(_mm_loadu_pd(r + x + 2), m);
        const __m128d d2 = _mm_sub_pd(_mm_loadu_pd(r + x + 4), m);
        const __m128d d3 = _mm_sub_pd(_mm_loadu_pd(r + x + 6), m);
        s0 = _mm_add_pd(s0, _mm_mul_pd(d0, d0)), s1 = _mm_add_pd(s1, _mm_mul_pd(d1, d1));
        s2 = _mm_add_pd(s2, _mm_mul_pd(d2, d2)), s3 = _mm_add_pd(s3, _mm_mul_pd(d3, d3));
    }
    _mm_storeu_pd(s, s0), _mm_storeu_pd(s + 2, s1), _mm_storeu_pd(s + 4, s2);
    _mm_storeu_pd(s + 6, s3);
#else
    for (int k = 0; k < OBS_LANES; k++)
        s[k] = 0.0;
    for (; x + OBS_LANES <= n; x += OBS_LANES)
        for (int k = 0; k < OBS_LANES; k++) {
            const double d = r[x + k] - mean;
            s[k] += d * d;
        }
#endif
    return x;
}

/* Sum, maximum and minimum of r[0..n-1], in the fixed order above; avx:
 * the lane loop on AVX quads (obs_avx). */
static void row_stats(const height_t *r, int n, int avx, double *sum, double *rmax,
                      double *rmin)
{
    double s[OBS_LANES], mx[OBS_LANES], mn[OBS_LANES];
#ifdef OBS_AVX
    int x = avx ? lanes_stats_avx(r, n, s, mx, mn) : lanes_stats(r, n, s, mx, mn);
#else
    (void)avx;
    int x = lanes_stats(r, n, s, mx, mn);
#endif
    double t = 0.0, hi = -HUGE_VAL, lo = HUGE_VAL;
    for (int k = 0; k < OBS_LANES; k++) {
        t += s[k];
        hi = mx[k] > hi ? mx[k] : hi;
        lo = mn[k] < lo ? mn[k] : lo;
    }
    for (; x < n; x++) {
        const double v = r[x];
        t += v;
        hi = v > hi ? v : hi;
        lo = v < lo ? v : lo;
    }
    *sum = t;
    *rmax = hi;
    *rmin = lo;
}

/* Sum of (r[x] - mean)^2 over x < n, in the same fixed order. */
static double row_sq_dev(const height_t *r, int n, int avx, double mean)
{
    double s[OBS_LANES];
#ifdef OBS_AVX
    int x = avx ? lanes_sq_avx(r, n, mean, s) : lanes_sq(r, n, mean, s);
#else
    (void)avx;
    int x = lanes_sq(r, n, mean, s);
#endif
    double t = 0.0;
    for (int k = 0; k < OBS_LANES; k++)
        t += s[k];
    for (; x < n; x++) {
        const double d = r[x] - mean;
        t += d * d;
    }
    return t;
}

/* The row-order accumulation of observe's first pass: the Kahan sum of
 * the row sums (mass drift is a test), the extremes, finiteness. */
typedef struct {
    double sum, comp, hmax, hmin;
    int finite;
} row_acc;

static row_acc acc_start(void)
{
    row_acc a = {0.0, 0.0, -HUGE_VAL, HUGE_VAL, 1};
    return a;
}

static void acc_row(row_acc *a, double rs, double rmax, double rmin)
{
    if (!isfinite(rs))
        a->finite = 0;
    const double yk = rs - a->comp;
    const double tk = a->sum + yk;
    a->comp = (tk - a->sum) - yk;
    a->sum = tk;
    a->hmax = rmax > a->hmax ? rmax : a->hmax;
    a->hmin = rmin < a->hmin ? rmin : a->hmin;
}

static void acc_finish(const row_acc *a, double n, double ss, observables *o)
{
    o->hmax = a->hmax;
    o->hmin = a->hmin;
    o->relief = a->hmax - a->hmin;
    o->mass = a->sum;
    o->mean = a->sum / n;
    o->rough = sqrt(ss / n);
    o->finite = a->finite && isfinite(a->hmax) && isfinite(a->hmin);
}

void observe(const lattice *L, observables *o)
{
    const int avx = obs_avx();
    row_acc a = acc_start();
    for (int y = 0; y < L->H; y++) {
        double rs, rmax, rmin;
        row_stats(lat_at(L, 0, y), L->W, avx, &rs, &rmax, &rmin);
        acc_row(&a, rs, rmax, rmin);
    }
    const double n = (double)L->W * (double)L->H;
    const double mean = a.sum / n;
    double ss = 0.0;
    for (int y = 0; y < L->H; y++)
        ss += row_sq_dev(lat_at(L, 0, y), L->W, avx, mean);
    acc_finish(&a, n, ss, o);
}

void observe_team(const lattice *L, int threads, observables *o)
{
#ifdef _OPENMP
    const int H = L->H;
    double *const rs = threads > 1 ? malloc(4 * (size_t)H * sizeof *rs) : NULL;
    if (!rs) {
        observe(L, o);
        return;
    }
    double *const rmax = rs + H, *const rmin = rmax + H, *const ss = rmin + H;
    const int avx = obs_avx();
    const double n = (double)L->W * (double)H;
    row_acc a = acc_start();
#pragma omp parallel num_threads(threads)
    {
        const int tid = omp_get_thread_num();
        int y0, y1;
        lat_team_rows(tid, omp_get_num_threads(), H, &y0, &y1);
        for (int y = y0; y < y1; y++)
            row_stats(lat_at(L, 0, y), L->W, avx, &rs[y], &rmax[y], &rmin[y]);
#pragma omp barrier
        /* each thread combines the rows itself, in row order, to the same
         * bits: one barrier fewer than a single thread publishing the mean */
        row_acc mine = acc_start();
        for (int y = 0; y < H; y++)
            acc_row(&mine, rs[y], rmax[y], rmin[y]);
        const double mean = mine.sum / n;
        if (tid == 0)
            a = mine;
        for (int y = y0; y < y1; y++)
            ss[y] = row_sq_dev(lat_at(L, 0, y), L->W, avx, mean);
    }
    double sq = 0.0;
    for (int y = 0; y < H; y++)
        sq += ss[y];
    free(rs);
    acc_finish(&a, n, sq, o);
#else
    (void)threads;
    observe(L, o);
#endif
}

double max_bond_slope(const lattice *L)
{
    double m = 0.0;
    for (int y = 0; y < L->H; y++) {
        const height_t *r = lat_at(L, 0, y);
        const height_t *u = lat_at(L, 0, L->yp[y]);
        for (int x = 0; x < L->W; x++) {
            /* differences in double: exact for float heights, which a float
             * subtraction would not always be */
            double dx = fabs((double)r[L->xp[x]] - r[x]);
            double dy = fabs((double)u[x] - r[x]);
            m = dx > m ? dx : m;
            m = dy > m ? dy : m;
        }
    }
    return m;
}
