#!/bin/sh
# tools/outputs-cost.sh - what a run's outputs cost, measured as a whole:
# the wall time of `ripples run` with its outputs at their default cadence
# against the same run with them (nearly) off, and each kind of output on
# its own.  The run's own `time` line counts only the time its driver
# thread spends on outputs; what the sampler's worker takes from the
# simulation's threads, and what the outputs cost them in caches and
# wake-ups, shows in the update time instead.  This counts it all.
#
# usage: tools/outputs-cost.sh [--rounds N] [--ripples BIN]... [--cases LIST]
#                               [RUN ARGS...]
#   RUN ARGS  what `ripples run` gets (default: --config data/paper-default.ini,
#             the README's scene); --out and --force are added
#   --rounds  runs of each case, taken in turn so that a change in the
#             machine's speed hits every case alike (default 7)
#   --ripples the binary (default ./ripples); given more than once, the
#             binaries' cases are taken in turn too, within each round, and
#             each gets its table: builds compared in the same minutes (a
#             binary's copy alone can move its speed: docs/performance.md,
#             "Method"); paths without spaces
#   --cases   the cases to run, of those below (default all five; none is
#             always run, the others are measured against it)
#
# Cases: none (2 series rows, 2 samples, no frame: what every run keeps),
# series, frames, observe (the sampler: observables.csv), all (the
# defaults).  Prints, for each, the medians of the process's wall time, of
# the `time` line's update and output figures and of the `cpu` line's CPU
# time (every thread's), the extra wall time over `none` as a share of the
# case's own wall time, and the extra CPU time over `none`: what the outputs
# cost the cores, which the wall time hides only by spreading it over them
# (docs/performance.md, "Outputs").
set -eu

rounds=7
bins=""
cases="none series frames observe all"
while [ $# -gt 0 ]; do
    case "$1" in
    --rounds) [ $# -ge 2 ] || { echo "outputs-cost.sh: --rounds needs a value" >&2; exit 2; }
              rounds=$2; shift 2 ;;
    --ripples) [ $# -ge 2 ] || { echo "outputs-cost.sh: --ripples needs a value" >&2; exit 2; }
               bins="$bins $2"; shift 2 ;;
    --cases) [ $# -ge 2 ] || { echo "outputs-cost.sh: --cases needs a value" >&2; exit 2; }
             want=$2; shift 2
             cases=none
             for c in $want; do
                 case "$c" in
                 none) ;;
                 series|frames|observe|all) cases="$cases $c" ;;
                 *) echo "outputs-cost.sh: unknown case '$c' (none, series, frames, observe, all)" >&2
                    exit 2 ;;
                 esac
             done ;;
    -h|--help) sed -n '2,32p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) break ;;
    esac
done
case "$rounds" in
''|*[!0-9]*|0) echo "outputs-cost.sh: --rounds must be a positive integer, not '$rounds'" >&2; exit 2 ;;
esac
[ -n "$bins" ] || bins=./ripples
for bin in $bins; do
    [ -x "$bin" ] || { echo "outputs-cost.sh: $bin is not an executable (make, or --ripples BIN)" >&2; exit 2; }
done
[ $# -gt 0 ] || set -- --config data/paper-default.ini

tmp=$(mktemp -d "${TMPDIR:-/tmp}/ripples-outputs-cost.XXXXXX")
trap 'rm -rf "$tmp"' EXIT INT TERM
off=9e18 # a cadence past any run's end: a row at t = 0 and at the end only

case_args() {
    case "$1" in
    none) echo "--set frames=0 --set observe_every=$off --set series_every=$off" ;;
    series) echo "--set frames=0 --set observe_every=$off" ;;
    frames) echo "--set observe_every=$off --set series_every=$off" ;;
    observe) echo "--set frames=0 --set series_every=$off" ;;
    all) echo "" ;;
    esac
}

r=1
while [ "$r" -le "$rounds" ]; do
    k=0
    for bin in $bins; do
        k=$((k + 1))
        for c in $cases; do
            t0=$(date +%s%N)
            # shellcheck disable=SC2046 # the case's options are words
            if ! "$bin" run "$@" $(case_args "$c") --out "$tmp/run" --force > "$tmp/log" 2>&1; then
                echo "outputs-cost.sh: the run of case '$c' ($bin) failed:" >&2
                cat "$tmp/log" >&2
                exit 1
            fi
            t1=$(date +%s%N)
            if ! grep -q '^time ' "$tmp/log"; then
                echo "outputs-cost.sh: the run printed no 'time' line (drop --quiet from the run's options)" >&2
                exit 2
            fi
            awk -v w="$(( (t1 - t0) / 1000 ))" '/^time / { u = $6; o = $10 } /^cpu / { p = $2 }
                END { print w / 1e6, u, o, p }' "$tmp/log" >> "$tmp/$k.$c.dat"
        done
    done
    printf 'round %d of %d\r' "$r" "$rounds" >&2
    r=$((r + 1))
done
printf '\n' >&2

median() { # column $2 of file $1
    sort -g -k"$2" "$1" | awk -v c="$2" '{ v[NR] = $c } END { print v[int((NR + 1) / 2)] }'
}
printf 'ripples run %s: medians of %d rounds\n' "$*" "$rounds"
k=0
for bin in $bins; do
    k=$((k + 1))
    [ "$bins" = " $bin" ] || [ "$bins" = "$bin" ] || printf '== %s\n' "$bin"
    base=$(median "$tmp/$k.none.dat" 1)
    cbase=$(median "$tmp/$k.none.dat" 4)
    printf '%-8s %9s %9s %9s %10s %7s %8s %12s\n' case wall_s update_s output_s extra_ms share \
        cpu_s cpu_extra_ms
    for c in $cases; do
        w=$(median "$tmp/$k.$c.dat" 1)
        u=$(median "$tmp/$k.$c.dat" 2)
        o=$(median "$tmp/$k.$c.dat" 3)
        p=$(median "$tmp/$k.$c.dat" 4)
        # a binary without the cpu line (before session 12) gets "-" there
        awk -v c="$c" -v w="$w" -v u="$u" -v o="$o" -v b="$base" -v p="$p" -v cb="$cbase" 'BEGIN {
            printf "%-8s %9.4f %9.3f %9.3f %10.1f %6.1f%%", c, w, u, o, 1e3 * (w - b),
                100 * (w - b) / w
            if (p == "" || cb == "") printf " %8s %12s\n", "-", "-"
            else printf " %8.3f %12.1f\n", p, 1e3 * (p - cb) }'
    done
done
