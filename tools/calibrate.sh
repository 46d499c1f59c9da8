#!/bin/sh
# tools/calibrate.sh [OUT] [READINGS] [Q0S] [-- reproduce options]: scores each
# reading of the flux law at each q0 with `ripples reproduce` (the quick table
# unless --full is among the options) and writes OUT/scores.csv: reading, q0,
# points (reproduced = 1, partly = 1/2), sub-tests held, reproduced, partly,
# and each claim's verdict (Y, P, N, - for no data).  A reading may carry its
# own q0 list, R@q1,q2 (reading B's q0 is per unit of delta).  Resumable: a
# point already scored is judged again from its runs, nothing is rerun.
# docs/reproduction.md has the scores this wrote.
#   sh tools/calibrate.sh runs/calibrate "A C E B@0.024,0.008" "1 0.3 0.1"
#   sh tools/calibrate.sh runs/calibrate-full "E" "0.2 0.3" -- --full --seeds 2
set -eu
OUT=${1:-runs/calibrate}
READINGS=${2:-"A B C E"}
Q0S=${3:-"1 0.3 0.1 0.03"}
shift $(( $# < 3 ? $# : 3 ))
[ "${1:-}" = "--" ] && shift
MODE=--quick
for a in "$@"; do [ "$a" = "--full" ] && MODE=""; done
set -- $(for a in "$@"; do [ "$a" = "--full" ] || printf '%s\n' "$a"; done)
BIN=${RIPPLES:-./ripples}
mkdir -p "$OUT"
scores="$OUT/scores.csv.tmp"
printf 'reading,q0,points,subtests,reproduced,partly' > "$scores"
for i in $(seq 1 13); do printf ',c%02d' "$i" >> "$scores"; done
printf '\n' >> "$scores"
for spec in $READINGS; do
    r=${spec%%@*}
    qs=$Q0S
    [ "$r" != "$spec" ] && qs=$(echo "${spec#*@}" | tr , ' ')
    for q in $qs; do
        dir="$OUT/$r-q$q"
        echo "calibrate: flux $r, q0 $q -> $dir" >&2
        rc=0
        "$BIN" reproduce $MODE --set "flux=$r" --set "q0=$q" --out "$dir" "$@" \
            > "$dir.log" 2>&1 || rc=$?
        [ "$rc" -eq 130 ] && exit 130
        [ -f "$dir/reproduction.csv" ] || { echo "calibrate: $dir: no table (exit $rc, see $dir.log)" >&2; continue; }
        awk -F, -v r="$r" -v q="$q" 'NR > 1 { pts += $3; ps += $4; ts += $5; y += ($2 == "reproduced"); p += ($2 == "partly");
                v[$1] = ($2 == "reproduced") ? "Y" : ($2 == "partly") ? "P" : ($2 == "no data") ? "-" : "N" }
            END { printf "%s,%s,%.1f,%d/%d,%d,%d", r, q, pts, ps, ts, y, p;
                  for (i = 1; i <= 13; i++) printf ",%s", (i in v) ? v[i] : "";
                  printf "\n" }' "$dir/reproduction.csv" >> "$scores"
    done
done
mv -f "$scores" "$OUT/scores.csv"
column -s, -t < "$OUT/scores.csv" 2>/dev/null || cat "$OUT/scores.csv"
