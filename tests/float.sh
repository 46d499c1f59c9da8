#!/bin/bash
# tests/float.sh RIPPLES_FLOAT RIPPLES - the single-precision binary end to end
# (the float pass of `make check`): a run's mass is conserved within the float
# tolerance derived below, 1 and 2 threads end on one checksum, the precision
# is recorded in params.ini, summary.ini and the build string, the other binary
# refuses a float params.ini, and tau below the float floor is refused.
set -u
RF=$(realpath "${1:-./ripples-float}")
RD=$(realpath "${2:-./ripples}")
. "$(dirname "$0")/lib.sh"
in_scratch_dir

RUN="run --quiet --set model=sca --size 64x48 --iters 3e5 --frames 0"
"$RF" $RUN --threads 1 --out t1 >/dev/null 2>t1.err && ok float_run || bad float_run "$(cat t1.err)"
"$RF" $RUN --threads 2 --out t2 >/dev/null 2>t2.err || bad float_run_2threads "$(cat t2.err)"
c1=$(awk '$1 == "checksum" {print $3}' t1/summary.ini 2>/dev/null)
c2=$(awk '$1 == "checksum" {print $3}' t2/summary.ini 2>/dev/null)
[ -n "$c1" ] && [ "$c1" = "$c2" ] && ok float_threads_checksum || bad float_threads_checksum "'$c1' vs '$c2'"

# Mass: every store rounds by <= half an ulp <= 2^-24 max|h|; 11 stores per
# iteration and 2 per topple random-walk to sqrt(stores) 2^-24 max|h| / sqrt(3);
# the tolerance is 8 sqrt(stores) 2^-24 max|h| (test_model.c says why 8), far
# below one lost landing (q0 = 1).
awk -F, -v topp="$(awk '$1 == "topples" {print $3}' t1/summary.ini)" '
    NR == 2 { m0 = $7 }
    NR > 1  { m1 = $7; t = $1; a = ($3 > -$4) ? $3 : -$4; if (a > hmax) hmax = a }
    END {
        stores = 11 * t + 2 * topp; tol = 8 * sqrt(stores) * hmax / 16777216
        d = m1 - m0; if (d < 0) d = -d
        printf "     mass drift %.3g, tolerance %.3g (%d stores, max|h| %.3g)\n", d, tol, stores, hmax
        exit !(t > 0 && topp > 0 && d <= tol)
    }' t1/series.csv && ok float_mass_conserved || bad float_mass_conserved

grep -qE '^precision += float' t1/params.ini && ok params_record_float || bad params_record_float
grep -qE '^precision += float' t1/summary.ini && ok summary_records_float || bad summary_records_float
"$RF" --version 2>&1 | grep -q 'float heights' && ok build_says_float || bad build_says_float
"$RD" --version 2>&1 | grep -q 'double heights' && ok build_says_double || bad build_says_double
expect_fail double_refuses_float_params 2 'precision = float, but this binary stores heights as double' \
    "$RD" run --config t1/params.ini --out x
expect_fail float_refuses_small_tau 2 'tau = 1e-09 is below the float resolution .* tau >= 9.54e-07' \
    "$RF" run --set tau=1e-9 --out y
"$RF" run --quiet --set model=no --set tau=1e-9 --size 32x32 --iters 1e4 --frames 0 --out z \
    >/dev/null 2>z.err && ok float_no_ignores_tau || bad float_no_ignores_tau "$(cat z.err)"

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
