/* crests.c - crest lines, kinks and antikinks of one snapshot (see crests.h;
 * definitions in docs/observables.md).  The tracking of defects over time is
 * tracker.c, the drift of the pattern drift.c. */
#include "crests.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "analysis.h"
#include "periodic.h"

#ifdef __SSE2__
#include <emmintrin.h>
#endif

/* The buffers of one measurement, each in its slot of a crests_scratch. */
enum {
    CS_SMOOTH, CS_ROWS, CS_XS, CS_SROW, CS_ROW0, CS_NX, CS_NY, CS_ALIVE, CS_UP, CS_DN,
    CS_EA, CS_EB, CS_EDY, CS_EALIVE, CS_DNEAR, CS_ADJ0, CS_ADJ, CS_SEGLEN, CS_STAMP,
    CS_QUEUE, CS_DIST, CS_SAVED, CS_SEEN, CS_PAR, CS_CLEN, CS_HINTS, CS_SLOTS
};

/* Contract in crests.h: every buffer a measurement uses, kept with its
 * capacity for the next one. */
struct crests_scratch {
    void *buf[CS_SLOTS];
    size_t cap[CS_SLOTS];
};

/* Slot k of s with room for at least n bytes, its contents kept (grown by
 * realloc, with a quarter more room so that a graph that grows a little
 * from one measurement to the next is not reallocated each time); NULL
 * when out of memory (the old buffer stays in s). */
static void *cs_grow(crests_scratch *s, int k, size_t n)
{
    if (n == 0)
        n = 1;
    if (s->cap[k] < n) {
        const size_t want = n + n / 4;
        void *p = realloc(s->buf[k], want);
        if (!p)
            return NULL;
        s->buf[k] = p;
        s->cap[k] = want;
    }
    return s->buf[k];
}

/* Slot k of s with room for n bytes, all zero. */
static void *cs_zero(crests_scratch *s, int k, size_t n)
{
    void *p = cs_grow(s, k, n);
    if (p)
        memset(p, 0, n);
    return p;
}

/* ---- the crest graph ------------------------------------------------------
 * Nodes are the crest cells of every row, edges link a node of row y (ea) to
 * one of row y + dy (eb, dy = 1, or 2 for a bridged gap), periodic in y.
 * Manifest (nn nodes, ne edges of cap_e):
 *   nx, ny [nn]       cell of each node; rows are contiguous and sorted by x:
 *   row0 [H + 1]      nodes of row y are row0[y] .. row0[y + 1] - 1
 *   alive [nn]        0 once pruned
 *   up, dn [nn]       alive edges arriving from the row above (eb == node)
 *                     and leaving to the row below (ea == node)
 *   ea, eb, edy, ealive [cap_e]
 *   adj0 [nn + 1], adj [2 ne]   incident edges of each node (CSR; built once
 *                     linking is done, pruning only clears ealive)
 *   seglen [cap_e]    length of the branch each edge belongs to */
typedef struct {
    int W, H, nn, ne, cap_e;
    int *nx, *ny, *row0, *alive, *up, *dn;
    int *ea, *eb, *edy, *ealive, *adj0, *adj, *seglen;
    crests_scratch *s; /* where the arrays live */
} graph;

/* Adds the edge a -> b over dy rows; returns 0 or -1 (no memory). */
static int add_edge(graph *g, int a, int b, int dy)
{
    if (g->ne == g->cap_e) {
        int cap = g->cap_e ? 2 * g->cap_e : 64;
        static const int slot[4] = {CS_EA, CS_EB, CS_EDY, CS_EALIVE};
        int *p[4];
        for (int i = 0; i < 4; i++)
            if (!(p[i] = cs_grow(g->s, slot[i], (size_t)cap * sizeof *p[i])))
                return -1;
        g->ea = p[0], g->eb = p[1], g->edy = p[2], g->ealive = p[3];
        g->cap_e = cap;
    }
    g->ea[g->ne] = a, g->eb[g->ne] = b, g->edy[g->ne] = dy, g->ealive[g->ne] = 1;
    g->ne++;
    g->dn[a]++;
    g->up[b]++;
    return 0;
}

/* 1: every scan walks its whole row, the reference that
 * tests/test_crests_window.c holds row_window's scans to. */
#ifndef CRESTS_WHOLE_ROWS
#define CRESTS_WHOLE_ROWS 0
#endif

/* 1: prune walks every branch to its end, the reference that
 * tests/test_crests_window.c holds branch_end's bounded walks to. */
#ifndef CRESTS_FULL_WALKS
#define CRESTS_FULL_WALKS 0
#endif

/* The first node of row nodes [lo, hi) with nx >= v (hi if none); the
 * row's nodes are sorted by x. */
static int first_at_or_after(const graph *g, int lo, int hi, int v)
{
    while (lo < hi) {
        const int mid = lo + (hi - lo) / 2;
        if (g->nx[mid] < v)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo;
}

/* first_at_or_after over [from, hi) when every node of the row before
 * `from` has nx < v: a gallop from `from` (strides 1, 2, 4, ...), then the
 * binary search of the last stride.  The same answer, in a few steps where
 * it lies near `from` (the end of a narrow window, or the next of a row
 * scanned in increasing x). */
static int first_from(const graph *g, int from, int hi, int v)
{
    for (int step = 1; from < hi && g->nx[from] < v; step *= 2) {
        const int next = from + step; /* every node up to from has nx < v */
        if (next >= hi || g->nx[next] >= v)
            return first_at_or_after(g, from + 1, next < hi ? next : hi, v);
        from = next;
    }
    return from;
}

/* The nodes of row y within r columns of column x (0 <= x < W, periodic),
 * as at most two index ranges [a[k], b[k]) that together hold every such
 * node and list them in increasing index order, so that a scan over them
 * meets the candidates in the order a scan of the whole row would (and so
 * keeps its "first on ties").  A scan whose test needs |dx| <= r may skip
 * the rest of the row: rows hold up to W / 2 crests, and whole-row scans
 * made the linking quadratic in the row length.  hint: NULL, or a cursor
 * of row y for windows asked in increasing x (start it at row0[y]): each
 * window that does not wrap is searched from it and moves it on to the
 * window's first node.  Returns the count. */
static int row_window(const graph *g, int y, int x, int r, int a[2], int b[2], int *hint)
{
    const int lo = g->row0[y], hi = g->row0[y + 1], W = g->W;
    if (r < 0)
        return 0;
    if (CRESTS_WHOLE_ROWS || 2 * (long)r + 1 >= W) {
        a[0] = lo, b[0] = hi;
        return 1;
    }
    const int x0 = x - r, x1 = x + r; /* the window [x0, x1] before wrapping */
    if (x0 < 0 || x1 >= W) {          /* [0, x1 mod W] then [x0 mod W, W) */
        a[0] = lo, b[0] = first_at_or_after(g, lo, hi, (x1 >= W ? x1 - W : x1) + 1);
        a[1] = first_at_or_after(g, b[0], hi, x0 < 0 ? x0 + W : x0), b[1] = hi;
        return 2;
    }
    a[0] = hint ? first_from(g, *hint > lo ? *hint : lo, hi, x0) : first_at_or_after(g, lo, hi, x0);
    b[0] = first_from(g, a[0], hi, x1 + 1);
    if (hint)
        *hint = a[0];
    return 1;
}

/* The node of row y nearest in x to column x with |dx| in [lo, hi] (periodic),
 * skipping nodes for which need_free says the side is taken: need_free = 1
 * accepts only nodes with up == 0, 2 only dn == 0, 0 any.  The first on
 * ties; -1 when none.  hint: row_window's. */
static int nearest(const graph *g, int y, int x, int lo, int hi, int need_free, int *hint)
{
    int best = -1, bd = 0, a[2], b[2];
    const int ns = row_window(g, y, x, hi, a, b, hint);
    for (int s = 0; s < ns; s++)
        for (int i = a[s]; i < b[s]; i++) {
            if ((need_free == 1 && g->up[i]) || (need_free == 2 && g->dn[i]))
                continue;
            int d = abs(mimg(g->nx[i] - x, g->W));
            if (d >= lo && d <= hi && (best < 0 || d < bd))
                best = i, bd = d;
        }
    return best;
}

/* Per-row crests (analysis_crests_row) into the nodes of g.  0 or -1. */
static int find_crests(graph *g, const double *h, double prom)
{
    const int W = g->W, H = g->H;
    int *xs = cs_grow(g->s, CS_XS, (size_t)W * sizeof *xs);
    double *scratch = cs_grow(g->s, CS_SROW, (size_t)W * sizeof *scratch);
    g->row0 = cs_grow(g->s, CS_ROW0, (size_t)(H + 1) * sizeof *g->row0);
    int cap = 0, rc = 0;
    if (!xs || !scratch || !g->row0) {
        rc = -1;
        goto done;
    }
    for (int y = 0; y < H; y++) {
        g->row0[y] = g->nn;
        int n = analysis_crests_row_into(h + (size_t)y * (size_t)W, W, prom, xs, scratch);
        if (n < 0) {
            rc = -1;
            goto done;
        }
        n = n > W ? W : n;
        if (g->nn + n > cap) {
            int nc = 2 * (g->nn + n) + 16;
            int *a = cs_grow(g->s, CS_NX, (size_t)nc * sizeof *a);
            if (a)
                g->nx = a;
            int *b = cs_grow(g->s, CS_NY, (size_t)nc * sizeof *b);
            if (b)
                g->ny = b;
            if (!a || !b) {
                rc = -1;
                goto done;
            }
            cap = nc;
        }
        for (int i = 0; i < n; i++)
            g->nx[g->nn + i] = xs[i], g->ny[g->nn + i] = y;
        g->nn += n;
    }
    g->row0[H] = g->nn;
    const size_t nn = (size_t)g->nn + 1;
    g->alive = cs_grow(g->s, CS_ALIVE, nn * sizeof *g->alive);
    g->up = cs_zero(g->s, CS_UP, nn * sizeof *g->up);
    g->dn = cs_zero(g->s, CS_DN, nn * sizeof *g->dn);
    if (!g->alive || !g->up || !g->dn)
        rc = -1;
    else
        for (int i = 0; i < g->nn; i++)
            g->alive[i] = 1;
done:
    return rc;
}

/* Smoothed height (the [1 2 1] / 4 kernel of analysis_crests_row) at (x, y). */
static double smooth_at(const double *h, int W, int x, int y)
{
    const double *r = h + (size_t)y * (size_t)W;
    return 0.25 * (r[wrap(x - 1, W)] + 2.0 * r[wrap(x, W)] + r[wrap(x + 1, W)]);
}

/* The join test: does the free end a of row y reach the crest b of row y1
 * (the row after or before) over a saddle less than twice the prominence
 * deep?  The smoothed row y1 must stay >= (smoothed height of a) - 2 prom on
 * every cell from a's column to b's (minimum image).  A branch ends, by the
 * crest rule, where its saddle with the trunk gets shallower than prom, so
 * the test needs that slack over prom; a true crest end dies down into the
 * trough (relief >> prom) and fails it. */
static int joins(const graph *g, const double *h, double prom, int a, int b, int y1)
{
    const int W = g->W, d = mimg(g->nx[b] - g->nx[a], W), step = d > 0 ? 1 : -1;
    const double lo = smooth_at(h, W, g->nx[a], g->ny[a]) - 2.0 * prom;
    for (int i = 0; i != d + step; i += step)
        if (smooth_at(h, W, g->nx[a] + i, y1) < lo)
            return 0;
    return 1;
}

/* The crest of row y1 nearest to the free end a with gate < |dx| <= join_gate
 * that passes the join test; -1 if none. */
static int join_target(const graph *g, const double *h, const crests_opts *o, double prom,
                       int a, int y1, int *hint)
{
    int best = -1, bd = 0, lo[2], hi[2];
    const int ns = row_window(g, y1, g->nx[a], o->join_gate, lo, hi, hint);
    for (int s = 0; s < ns; s++)
        for (int i = lo[s]; i < hi[s]; i++) {
            int d = abs(mimg(g->nx[i] - g->nx[a], g->W));
            if (d > o->gate && d <= o->join_gate && (best < 0 || d < bd) &&
                joins(g, h, prom, a, i, y1))
                best = i, bd = d;
        }
    return best;
}

/* Links the crests (docs/observables.md, "Crest lines"): nearest-neighbour
 * links both ways within gate, then one-row bridges between facing free
 * ends, then joins of remaining free ends (join_target); finally the CSR
 * adjacency.  0 or -1 (no memory). */
static int link_crests(graph *g, const double *h, const crests_opts *o, double prom)
{
    const int H = g->H;
    int *dnear = cs_grow(g->s, CS_DNEAR, ((size_t)g->nn + 1) * sizeof *dnear);
    if (!dnear)
        return -1;
    for (int y = 0; y < H; y++) {
        const int y1 = wrap(y + 1, H);
        int hint = g->row0[y1]; /* each row's nodes come in increasing x */
        for (int a = g->row0[y]; a < g->row0[y + 1]; a++) {
            dnear[a] = nearest(g, y1, g->nx[a], 0, o->gate, 0, &hint);
            if (dnear[a] >= 0 && add_edge(g, a, dnear[a], 1) != 0)
                goto fail;
        }
        hint = g->row0[y];
        for (int b = g->row0[y1]; b < g->row0[y1 + 1]; b++) {
            int a = nearest(g, y, g->nx[b], 0, o->gate, 0, &hint);
            if (a >= 0 && dnear[a] != b && add_edge(g, a, b, 1) != 0)
                goto fail;
        }
    }
    /* a crest missing from a row or two (noise, or a saddle just under the
     * prominence), or jumping sideways, would cut its line in two with two
     * false antikinks: a free end is bridged to the nearest free start up to
     * `bridge` rows further on, within join_gate (cost |dx| + rows) */
    const int bridging = o->bridge > 0 && o->bridge <= (H - 4) / 2; /* H >= 2 bridge + 4 */
    int *hints = bridging ? cs_grow(g->s, CS_HINTS, ((size_t)o->bridge + 2) * sizeof *hints)
                          : NULL; /* row_window's cursor in each row dy = 1 .. bridge + 1 on */
    if (bridging && !hints)
        return -1;
    for (int a = 0, row = -1; bridging && a < g->nn; a++) {
        if (g->dn[a])
            continue;
        if (g->ny[a] != row) { /* a's row's free ends come in increasing x */
            row = g->ny[a];
            for (int dy = 1; dy <= o->bridge + 1; dy++)
                hints[dy] = g->row0[wrap(row + dy, H)];
        }
        int best = -1, bdy = 0, bc = 0;
        for (int dy = 1; dy <= o->bridge + 1; dy++) {
            const int y2 = wrap(g->ny[a] + dy, H);
            int lo[2], hi[2];
            const int ns = row_window(g, y2, g->nx[a], o->join_gate, lo, hi, &hints[dy]);
            for (int s = 0; s < ns; s++)
                for (int i = lo[s]; i < hi[s]; i++) {
                    const int d = abs(mimg(g->nx[i] - g->nx[a], g->W));
                    if (!g->up[i] && d <= o->join_gate && (best < 0 || d + dy < bc))
                        best = i, bdy = dy, bc = d + dy;
                }
        }
        if (best >= 0 && add_edge(g, a, best, bdy) != 0)
            goto fail;
    }
    /* a branch meeting its trunk at a shallow angle loses its prominence a
     * few cells before it touches: that end is a kink, not an antikink */
    for (int a = 0, row = -1, hdn = 0, hup = 0; o->join_gate > o->gate && a < g->nn; a++) {
        if (g->ny[a] != row) { /* a's row's nodes come in increasing x */
            row = g->ny[a];
            hdn = g->row0[wrap(row + 1, H)];
            hup = g->row0[wrap(row - 1, H)];
        }
        if (!g->dn[a]) {
            int b = join_target(g, h, o, prom, a, wrap(g->ny[a] + 1, H), &hdn);
            if (b >= 0 && add_edge(g, a, b, 1) != 0)
                goto fail;
        }
        if (!g->up[a]) {
            int b = join_target(g, h, o, prom, a, wrap(g->ny[a] - 1, H), &hup);
            if (b >= 0 && add_edge(g, b, a, 1) != 0)
                goto fail;
        }
    }
    g->adj0 = cs_zero(g->s, CS_ADJ0, ((size_t)g->nn + 2) * sizeof *g->adj0);
    g->adj = cs_grow(g->s, CS_ADJ, 2 * ((size_t)g->ne + 1) * sizeof *g->adj);
    g->seglen = cs_grow(g->s, CS_SEGLEN, ((size_t)g->ne + 1) * sizeof *g->seglen);
    if (!g->adj0 || !g->adj || !g->seglen)
        return -1;
    for (int e = 0; e < g->ne; e++)
        g->adj0[g->ea[e] + 2]++, g->adj0[g->eb[e] + 2]++;
    for (int i = 0; i < g->nn; i++)
        g->adj0[i + 2] += g->adj0[i + 1];
    for (int e = 0; e < g->ne; e++) /* adj0[i + 1] is the fill cursor of node i */
        g->adj[g->adj0[g->ea[e] + 1]++] = e, g->adj[g->adj0[g->eb[e] + 1]++] = e;
    return 0;
fail:
    return -1;
}

/* A node with one link up and one down: the inside of a branch. */
static int regular(const graph *g, int n)
{
    return g->up[n] == 1 && g->dn[n] == 1;
}

/* A node where lines meet: two or more links on one side. */
static int junction(const graph *g, int n)
{
    return g->up[n] >= 2 || g->dn[n] >= 2;
}

/* The alive edge of n other than `from` (-1: the first alive edge). */
static int other_edge(const graph *g, int n, int from)
{
    for (int k = g->adj0[n]; k < g->adj0[n + 1]; k++) {
        int e = g->adj[k];
        if (e != from && g->ealive[e])
            return e;
    }
    return -1;
}

static void kill_edge(graph *g, int e)
{
    g->ealive[e] = 0;
    g->dn[g->ea[e]]--;
    g->up[g->eb[e]]--;
}

/* Walks from node n along its edge e through plain nodes; returns the first
 * node that is not plain (n itself for a loop) and the rows walked in *len,
 * or -1 as soon as the branch is known to be longer than `longer` rows (it
 * goes on past a plain node after that many).  prune asks only whether a
 * branch is shorter than a few rows, and a branch's rows only grow along the
 * walk, so the early answer is the one a walk to the end would give, without
 * walking every long line once per sweep. */
static int branch_end(const graph *g, int n, int e, int longer, int *len)
{
    int cur = n;
    *len = 0;
    for (;;) {
        *len += g->edy[e];
        cur = g->ea[e] == cur ? g->eb[e] : g->ea[e];
        if (cur == n || !regular(g, cur))
            return cur;
        if (!CRESTS_FULL_WALKS && *len >= longer)
            return -1;
        e = other_edge(g, cur, e);
    }
}

/* Kills the edges and the plain nodes of the branch from n along e to end
 * (n and end themselves stay alive). */
static void remove_branch(graph *g, int n, int e, int end)
{
    int m = n;
    for (;;) {
        const int next = g->ea[e] == m ? g->eb[e] : g->ea[e];
        const int en = next != end ? other_edge(g, next, e) : -1;
        kill_edge(g, e);
        if (m != n)
            g->alive[m] = 0;
        if (next == end)
            return;
        m = next, e = en;
    }
}

/* Are nodes a and b connected by alive edges within `depth` steps?  stamp,
 * queue, dist: scratch of nn ints; stamp entries equal to `mark` are taken
 * as visited. */
static int near_connected(const graph *g, int a, int b, int depth, int *stamp, int mark,
                          int *queue, int *dist)
{
    int head = 0, tail = 0;
    queue[tail++] = a, stamp[a] = mark, dist[a] = 0;
    while (head < tail) {
        const int u = queue[head++];
        if (u == b)
            return 1;
        if (dist[u] >= depth)
            continue;
        for (int k = g->adj0[u]; k < g->adj0[u + 1]; k++) {
            const int e = g->adj[k];
            const int v = g->ea[e] == u ? g->eb[e] : g->ea[e];
            if (g->ealive[e] && stamp[v] != mark)
                stamp[v] = mark, dist[v] = dist[u] + 1, queue[tail++] = v;
        }
    }
    return 0;
}

/* Prunes, until none is left: branches with a free end and isolated lines
 * shorter than min_branch rows (noise crests), and branches between two
 * junctions shorter than min_branch whose junctions stay connected within a
 * few rows without them (bubbles: a crest that flips between two close
 * maxima, or a double-peaked crest).  A pruned spur can leave its junction a
 * plain node, or a new free end, hence the repetition.  0, or -1 (no memory). */
static int prune(graph *g, int min_branch)
{
    int *stamp = cs_zero(g->s, CS_STAMP, ((size_t)g->nn + 1) * sizeof *stamp);
    int *queue = cs_grow(g->s, CS_QUEUE, ((size_t)g->nn + 1) * sizeof *queue);
    int *dist = cs_grow(g->s, CS_DIST, ((size_t)g->nn + 1) * sizeof *dist);
    int *saved = cs_grow(g->s, CS_SAVED, ((size_t)min_branch + 1) * sizeof *saved);
    if (!stamp || !queue || !dist || !saved)
        return -1;
    /* last: the node of the previous sweep's last change.  The nodes after
     * it were tested on the graph that sweep left; a sweep that reaches it
     * without a change of its own would test them on that same graph, with
     * the same outcome, so it stops there */
    int changed = 1, mark = 0, last = g->nn;
    while (changed) {
        changed = 0;
        int last_now = -1;
        for (int n = 0; n < g->nn && (changed || n <= last); n++) {
            if (!g->alive[n] || regular(g, n))
                continue;
            if (g->up[n] + g->dn[n] == 0) {
                if (min_branch > 1)
                    g->alive[n] = 0, changed = 1, last_now = n;
                continue;
            }
            if (g->up[n] + g->dn[n] == 1) { /* a free end */
                const int e = other_edge(g, n, -1);
                int len;
                const int end = branch_end(g, n, e, min_branch - 1, &len);
                if (end < 0)
                    continue; /* len >= min_branch */
                const int both_free = g->up[end] + g->dn[end] == 1;
                if (len + both_free >= min_branch)
                    continue;
                remove_branch(g, n, e, end);
                g->alive[n] = 0;
                if (both_free)
                    g->alive[end] = 0;
                changed = 1, last_now = n;
                continue;
            }
            int cut = 0;
            for (int k = g->adj0[n]; k < g->adj0[n + 1] && !cut; k++) {
                const int e = g->adj[k];
                if (!g->ealive[e])
                    continue;
                int len;
                const int end = branch_end(g, n, e, min_branch, &len);
                if (end < 0 || !junction(g, end) || len - 1 >= min_branch)
                    continue;
                /* try without it: the edges off, then back on if needed (it
                 * has len <= min_branch edges) */
                int ne = 0, m = n, f = e;
                for (;;) {
                    saved[ne++] = f;
                    g->ealive[f] = 0;
                    m = g->ea[f] == m ? g->eb[f] : g->ea[f];
                    if (m == end)
                        break;
                    f = other_edge(g, m, f);
                }
                const int bubble = end == n || near_connected(g, n, end, len + 2 * min_branch + 2,
                                                              stamp, ++mark, queue, dist);
                for (int i = 0; i < ne; i++)
                    g->ealive[saved[i]] = 1;
                if (bubble) {
                    remove_branch(g, n, e, end);
                    changed = cut = 1, last_now = n;
                }
            }
        }
        last = last_now;
    }
    return 0;
}

/* Least-squares accumulator of x against y along a branch. */
typedef struct {
    double n, sy, sx, syy, sxy;
} lsq;

static void lsq_add(lsq *s, double x, double y)
{
    s->n += 1, s->sy += y, s->sx += x, s->syy += y * y, s->sxy += x * y;
}

/* Walks the branch that starts at node n along edge e (through plain nodes)
 * and marks its edges visited; records its length (rows: crest cells plus
 * bridged rows, junction ends excluded) in seglen of every edge, and folds
 * the slope dx/dy of its cells (unwrapped) into the orientation sums.
 * Returns the length. */
static int walk_branch(graph *g, int n, int e, char *seen, double *wsum, double *asum,
                       double *aasum)
{
    lsq s = {0};
    int cur = n, sumdy = 0, first = e, xu = g->nx[n], yu = 0;
    lsq_add(&s, xu, yu);
    for (;;) {
        seen[e] = 1;
        sumdy += g->edy[e];
        const int down = g->ea[e] == cur;
        const int next = down ? g->eb[e] : g->ea[e];
        xu += mimg(g->nx[next] - g->nx[cur], g->W);
        yu += down ? g->edy[e] : -g->edy[e];
        cur = next;
        if (cur == n || !regular(g, cur))
            break;
        lsq_add(&s, xu, yu);
        e = other_edge(g, cur, e);
    }
    if (cur != n)
        lsq_add(&s, xu, yu);
    int len = sumdy + 1 - junction(g, n) - junction(g, cur);
    if (cur == n)
        len = regular(g, n) ? sumdy : sumdy - 1; /* a closed loop, or one off a junction */
    /* mark the lengths: walk again (cheap, the branch is short) */
    cur = n, e = first;
    for (;;) {
        g->seglen[e] = len;
        cur = g->ea[e] == cur ? g->eb[e] : g->ea[e];
        if (cur == n || !regular(g, cur))
            break;
        e = other_edge(g, cur, e);
    }
    const double var = s.syy - s.sy * s.sy / s.n;
    if (s.n >= 3 && var > 0) {
        const double slope = (s.sxy - s.sx * s.sy / s.n) / var;
        const double ang = atan(slope) * (180.0 / 3.14159265358979323846);
        *wsum += s.n, *asum += s.n * ang, *aasum += s.n * ang * ang;
    }
    return len;
}

/* Union-find root with path halving. */
static int root(int *p, int i)
{
    while (p[i] != i)
        i = p[i] = p[p[i]];
    return i;
}

static int defect_cmp(const void *pa, const void *pb)
{
    const crest_defect *a = pa, *b = pb;
    if (a->kind != b->kind)
        return a->kind < b->kind ? -1 : 1;
    if (a->y != b->y)
        return a->y < b->y ? -1 : 1;
    return (a->x > b->x) - (a->x < b->x);
}

/* Branch, line and defect statistics of the pruned graph into r.  0 / -1. */
static int summarise(graph *g, crests_result *r)
{
    char *seen = cs_zero(g->s, CS_SEEN, (size_t)g->ne + 1);
    int *par = cs_grow(g->s, CS_PAR, ((size_t)g->nn + 1) * sizeof *par);
    int *clen = cs_zero(g->s, CS_CLEN, ((size_t)g->nn + 1) * sizeof *clen);
    int rc = -1;
    if (!seen || !par || !clen)
        goto done;
    double wsum = 0, asum = 0, aasum = 0, blen = 0;
    for (int n = 0; n < g->nn; n++) {
        if (!g->alive[n] || regular(g, n))
            continue;
        if (g->up[n] + g->dn[n] == 0) { /* a lone crest cell (min_branch 1) */
            r->nbranches++, blen += 1;
            continue;
        }
        for (int k = g->adj0[n]; k < g->adj0[n + 1]; k++) {
            int e = g->adj[k];
            if (g->ealive[e] && !seen[e])
                r->nbranches++, blen += walk_branch(g, n, e, seen, &wsum, &asum, &aasum);
        }
    }
    for (int e = 0; e < g->ne; e++) /* what is left: closed defect-free loops */
        if (g->ealive[e] && !seen[e])
            r->nbranches++, blen += walk_branch(g, g->ea[e], e, seen, &wsum, &asum, &aasum);
    r->mean_branch = r->nbranches ? blen / r->nbranches : 0.0;
    if (wsum > 0) {
        r->orientation = asum / wsum;
        const double v = aasum / wsum - r->orientation * r->orientation;
        r->orientation_sd = v > 0 ? sqrt(v) : 0.0;
    }
    /* lines: connected components; length = crest cells + bridged rows */
    for (int n = 0; n < g->nn; n++)
        par[n] = n;
    for (int e = 0; e < g->ne; e++)
        if (g->ealive[e]) {
            int a = root(par, g->ea[e]), b = root(par, g->eb[e]);
            if (a != b)
                par[a] = b;
        }
    for (int e = 0; e < g->ne; e++)
        if (g->ealive[e])
            clen[root(par, g->ea[e])] += g->edy[e] - 1;
    for (int n = 0; n < g->nn; n++)
        if (g->alive[n]) {
            int c = root(par, n);
            clen[c]++;
            r->ncrests++;
        }
    double llen = 0;
    for (int n = 0; n < g->nn; n++)
        if (g->alive[n] && par[n] == n) {
            /* one line per H rows of length: a defect-free loop advances a
             * multiple of H rows, one closed crest per winding (crests tilted
             * on a torus join up into one helix, defects or not) */
            int k = clen[n] / g->H;
            k = k < 1 ? 1 : k;
            r->nlines += k, llen += clen[n];
        }
    r->mean_length = r->nlines ? llen / r->nlines : 0.0;
    /* defects */
    int nd = 0;
    for (int n = 0; n < g->nn; n++)
        if (g->alive[n]) {
            nd += (g->up[n] == 0) + (g->dn[n] == 0);
            nd += (g->up[n] > 1 ? g->up[n] - 1 : 0) + (g->dn[n] > 1 ? g->dn[n] - 1 : 0);
        }
    r->defects = malloc(((size_t)nd + 1) * sizeof *r->defects);
    if (!r->defects)
        goto done;
    for (int n = 0; n < g->nn; n++) {
        if (!g->alive[n])
            continue;
        /* shortest branch on each side of n */
        int minup = 1, mindn = 1, fu = 1, fd = 1;
        for (int k = g->adj0[n]; k < g->adj0[n + 1]; k++) {
            int e = g->adj[k];
            if (!g->ealive[e])
                continue;
            int *m = g->eb[e] == n ? &minup : &mindn, *f = g->eb[e] == n ? &fu : &fd;
            if (*f || g->seglen[e] < *m)
                *m = g->seglen[e], *f = 0;
        }
        const int sides[2][2] = {{g->up[n], mindn}, {g->dn[n], minup}};
        for (int s = 0; s < 2; s++) {
            /* no link on this side: a free end; the branch is on the other */
            if (sides[s][0] == 0)
                r->defects[r->ndefects++] =
                    (crest_defect){DEFECT_ANTIKINK, g->nx[n], g->ny[n], sides[s][1]};
            for (int j = 1; j < sides[s][0]; j++)
                r->defects[r->ndefects++] =
                    (crest_defect){DEFECT_KINK, g->nx[n], g->ny[n], s ? mindn : minup};
        }
    }
    qsort(r->defects, (size_t)r->ndefects, sizeof *r->defects, defect_cmp);
    for (int i = 0; i < r->ndefects; i++)
        r->defects[i].kind == DEFECT_KINK ? r->nkinks++ : r->nantikinks++;
    r->defect_density = r->ndefects / ((double)g->W * (double)g->H);
    rc = 0;
done:
    return rc;
}

crests_opts crests_opts_default(void)
{
    return (crests_opts){-1.0, 2, 6, 2, 5, 2};
}

/* Half the rms roughness: the default prominence of `ripples analyze`. */
static double half_rough(const double *h, size_t n)
{
    double m = 0, ss = 0;
    for (size_t i = 0; i < n; i++)
        m += h[i];
    m /= (double)n;
    for (size_t i = 0; i < n; i++)
        ss += (h[i] - m) * (h[i] - m);
    return 0.5 * sqrt(ss / (double)n);
}

/* o[x] = (u[x] + 2 c[x] + d[x]) / 4 for x < W, the sums in that order (in
 * SSE2 pairs where there is SSE2: the same operations on each element). */
static void smooth_row3(const double *u, const double *c, const double *d, int W, double *o)
{
    int x = 0;
#ifdef __SSE2__
    const __m128d two = _mm_set1_pd(2.0), quarter = _mm_set1_pd(0.25);
    for (; x + 2 <= W; x += 2) {
        const __m128d s = _mm_add_pd(_mm_add_pd(_mm_loadu_pd(u + x),
                                                _mm_mul_pd(two, _mm_loadu_pd(c + x))),
                                     _mm_loadu_pd(d + x));
        _mm_storeu_pd(o + x, _mm_mul_pd(quarter, s));
    }
#endif
    for (; x < W; x++)
        o[x] = 0.25 * (u[x] + 2.0 * c[x] + d[x]);
}

/* A copy of h smoothed `passes` times along y with the periodic [1 2 1] / 4
 * kernel, in s's smoothing slot; NULL when out of memory.  The passes after
 * the first work in place, keeping aside the two rows of the pass's input
 * that it has overwritten and still needs (the row above, and row 0 for
 * the last row): one lattice-sized array instead of two, the same sums. */
static double *smooth_y(const double *h, int W, int H, int passes, crests_scratch *s)
{
    const size_t n = (size_t)W * (size_t)H, rb = (size_t)W * sizeof(double);
    double *a = cs_grow(s, CS_SMOOTH, n * sizeof *a), *rows = cs_grow(s, CS_ROWS, 3 * rb);
    if (!a || !rows)
        return NULL;
    if (passes == 0)
        memcpy(a, h, n * sizeof *a);
    for (int y = 0; passes > 0 && y < H; y++) { /* the first pass reads h itself */
        const double *u = h + (size_t)wrap(y - 1, H) * W, *c = h + (size_t)y * W;
        const double *d = h + (size_t)wrap(y + 1, H) * W;
        smooth_row3(u, c, d, W, a + (size_t)y * W);
    }
    for (int p = 1; p < passes; p++) {
        double *first = rows, *prev = rows + W, *cur = rows + 2 * (size_t)W;
        memcpy(first, a, rb);
        memcpy(prev, a + (size_t)(H - 1) * W, rb);
        for (int y = 0; y < H; y++) {
            double *row = a + (size_t)y * W;
            memcpy(cur, row, rb);
            smooth_row3(prev, cur, y + 1 < H ? row + W : first, W, row);
            double *t = prev;
            prev = cur, cur = t;
        }
    }
    return a;
}

double crests_scratch_bytes(int W, int H)
{
    return 16.0 * (double)W * (double)H;
}

crests_scratch *crests_scratch_new(void)
{
    return calloc(1, sizeof(crests_scratch));
}

/* Frees the buffers of s (not s itself). */
static void scratch_release(crests_scratch *s)
{
    for (int k = 0; k < CS_SLOTS; k++)
        free(s->buf[k]);
}

void crests_scratch_free(crests_scratch *s)
{
    if (!s)
        return;
    scratch_release(s);
    free(s);
}

/* crests_measure_scratch in s, not NULL. */
static int measure_in(const double *h, int W, int H, const crests_opts *opt, crests_scratch *s,
                      crests_result *r)
{
    if (!r)
        return -1;
    memset(r, 0, sizeof *r);
    const crests_opts o = opt ? *opt : crests_opts_default();
    if (!h || W < 3 || H < 3 || o.gate < 0 || o.join_gate < 0 || o.min_branch < 1 ||
        o.ysmooth < 0)
        return -1;
    r->W = W, r->H = H;
    r->prominence = o.prominence >= 0 ? o.prominence : half_rough(h, (size_t)W * (size_t)H);
    graph g = {0};
    g.W = W, g.H = H, g.s = s;
    int rc = -1;
    if (o.ysmooth > 0) {
        h = smooth_y(h, W, H, o.ysmooth, s);
        if (!h) {
            crests_result_free(r);
            return -1;
        }
    }
    if (find_crests(&g, h, r->prominence) == 0 && link_crests(&g, h, &o, r->prominence) == 0) {
        rc = prune(&g, o.min_branch) == 0 ? summarise(&g, r) : -1;
    }
    if (rc != 0) {
        crests_result_free(r);
        return -1;
    }
    return 0;
}

int crests_measure_opts(const double *h, int W, int H, const crests_opts *opt, crests_result *r)
{
    return crests_measure_scratch(h, W, H, opt, NULL, r);
}

int crests_measure_scratch(const double *h, int W, int H, const crests_opts *opt,
                           crests_scratch *s, crests_result *r)
{
    if (s)
        return measure_in(h, W, H, opt, s, r);
    crests_scratch own = {0};
    const int rc = measure_in(h, W, H, opt, &own, r);
    scratch_release(&own);
    return rc;
}

int crests_measure(const double *h, int W, int H, double prominence, crests_result *r)
{
    return crests_measure_in(h, W, H, prominence, NULL, r);
}

int crests_measure_in(const double *h, int W, int H, double prominence, crests_scratch *s,
                      crests_result *r)
{
    crests_opts o = crests_opts_default();
    o.prominence = prominence;
    return crests_measure_scratch(h, W, H, &o, s, r);
}

void crests_result_free(crests_result *r)
{
    if (!r)
        return;
    free(r->defects);
    memset(r, 0, sizeof *r);
}
