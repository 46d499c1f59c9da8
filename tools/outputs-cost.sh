#!/bin/sh
# tools/outputs-cost.sh - what a run's outputs cost, measured as a whole:
# the wall time of `ripples run` with its outputs at their default cadence
# against the same run with them (nearly) off, and each kind of output on
# its own.  The run's own `time` line counts only the time its driver
# thread spends on outputs; what the sampler's worker takes from the
# simulation's threads, and what the outputs cost them in caches and
# wake-ups, shows in the update time instead.  This counts it all.
#
# usage: tools/outputs-cost.sh [--rounds N] [--ripples BIN] [RUN ARGS...]
#   RUN ARGS  what `ripples run` gets (default: --config data/paper-default.ini,
#             the README's scene); --out and --force are added
#   --rounds  runs of each case, taken in turn so that a change in the
#             machine's speed hits every case alike (default 7)
#   --ripples the binary (default ./ripples)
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
bin=./ripples
while [ $# -gt 0 ]; do
    case "$1" in
    --rounds) [ $# -ge 2 ] || { echo "outputs-cost.sh: --rounds needs a value" >&2; exit 2; }
              rounds=$2; shift 2 ;;
    --ripples) [ $# -ge 2 ] || { echo "outputs-cost.sh: --ripples needs a value" >&2; exit 2; }
               bin=$2; shift 2 ;;
    -h|--help) sed -n '2,24p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) break ;;
    esac
done
case "$rounds" in
''|*[!0-9]*|0) echo "outputs-cost.sh: --rounds must be a positive integer, not '$rounds'" >&2; exit 2 ;;
esac
[ -x "$bin" ] || { echo "outputs-cost.sh: $bin is not an executable (make, or --ripples BIN)" >&2; exit 2; }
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

cases="none series frames observe all"
r=1
while [ "$r" -le "$rounds" ]; do
    for c in $cases; do
        t0=$(date +%s%N)
        # shellcheck disable=SC2046 # the case's options are words
        if ! "$bin" run "$@" $(case_args "$c") --out "$tmp/run" --force > "$tmp/log" 2>&1; then
            echo "outputs-cost.sh: the run of case '$c' failed:" >&2
            cat "$tmp/log" >&2
            exit 1
        fi
        t1=$(date +%s%N)
        if ! grep -q '^time ' "$tmp/log"; then
            echo "outputs-cost.sh: the run printed no 'time' line (drop --quiet from the run's options)" >&2
            exit 2
        fi
        awk -v w="$(( (t1 - t0) / 1000 ))" '/^time / { u = $6; o = $10 } /^cpu / { p = $2 }
            END { print w / 1e6, u, o, p }' "$tmp/log" >> "$tmp/$c.dat"
    done
    printf 'round %d of %d\r' "$r" "$rounds" >&2
    r=$((r + 1))
done
printf '\n' >&2

median() { # column $2 of file $1
    sort -g -k"$2" "$1" | awk -v c="$2" '{ v[NR] = $c } END { print v[int((NR + 1) / 2)] }'
}
base=$(median "$tmp/none.dat" 1)
cbase=$(median "$tmp/none.dat" 4)
printf 'ripples run %s: medians of %d rounds\n' "$*" "$rounds"
printf '%-8s %9s %9s %9s %10s %7s %8s %12s\n' case wall_s update_s output_s extra_ms share cpu_s \
    cpu_extra_ms
for c in $cases; do
    w=$(median "$tmp/$c.dat" 1)
    u=$(median "$tmp/$c.dat" 2)
    o=$(median "$tmp/$c.dat" 3)
    p=$(median "$tmp/$c.dat" 4)
    awk -v c="$c" -v w="$w" -v u="$u" -v o="$o" -v b="$base" -v p="$p" -v cb="$cbase" 'BEGIN {
        printf "%-8s %9.4f %9.3f %9.3f %10.1f %6.1f%% %8.3f %12.1f\n", c, w, u, o, 1e3 * (w - b),
            100 * (w - b) / w, p, 1e3 * (p - cb) }'
done
