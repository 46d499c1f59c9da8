#!/bin/bash
# tests/cli.sh RIPPLES - end-to-end tests of the command line: good runs and
# their outputs, reruns from params.ini, and bad input (each must give a clear
# message and a non-zero exit, and leave earlier results alone).
set -u
R=$(realpath "${1:-./ripples}")
HERE=$(cd "$(dirname "$0")" && pwd)
LEGACY="$HERE/../data/legacy-A.ini"   # flux A, q0 = 1: SCA cascades at every iteration
. "$HERE/lib.sh"
in_scratch_dir

# checksum NAME.log: the lattice checksum of the run folder NAME (its summary.ini;
# the runs below are --quiet, so their logs are empty)
checksum() { awk '$1 == "checksum" {print $3}' "${1%.log}/summary.ini" 2>/dev/null; }

SMALL="--size 40x24 --iters 2e5 --seed 7 --frames 3 --quiet"

# --- help and version
out=$("$R" run --help)
if [ $? -eq 0 ] && for k in model W H iters delta eps D theta_r q0 tau h0 noise seed scheme threads; do
        echo "$out" | grep -qE "^$k " || exit 1; done; then ok help_lists_keys; else bad help_lists_keys; fi
"$R" --version | grep -q '^ripples [0-9]' && ok version || bad version
"$R" help >/dev/null && ok help_command || bad help_command

# --- a good run and its outputs
if "$R" run $SMALL --model sca --out r1 >r1.log 2>&1; then ok run_sca_exit0; else bad run_sca_exit0 "$(cat r1.log)"; fi
for f in r1/params.ini r1/series.csv r1/final.npy r1/frames/frame_000000.png r1/frames/frame_000002.png; do
    [ -s "$f" ] || { bad "output_$f"; continue; }
done
[ -s r1/frames/frame_000002.png ] && [ ! -e r1/frames/frame_000003.png ] && ok frames_count || bad frames_count
grep -q '^wavelength = ' r1/summary.ini && grep -q '^fit_converged = ' r1/summary.ini &&
    grep -q '^t = 200000$' r1/summary.ini && ok summary_ini || bad summary_ini "$(cat r1/summary.ini 2>&1 | head)"
[ ! -e r1.part ] && ! ls r1 | grep -q '\.part$' && ok no_part_files || bad no_part_files
head -n 1 r1/series.csv | grep -q '^t,mcs,hmax,hmin,relief,mean,mass,rough,topples' && ok series_header || bad series_header
last_t=$(tail -n 1 r1/series.csv | cut -d, -f1)
[ "$last_t" = 200000 ] && ok series_ends_at_iters || bad series_ends_at_iters "last t = $last_t"
head -c 6 r1/final.npy | od -c | grep -q 'N   U   M   P   Y' && ok npy_magic || bad npy_magic
[ "$(stat -c %s r1/final.npy)" -eq $((128 + 40 * 24 * 8)) ] && ok npy_size || bad npy_size "$(stat -c %s r1/final.npy)"
# --quiet prints nothing at all on success; without it, the banner and the results block
r1sum=$(checksum r1.log)  # r1 is replaced by --force below
[ ! -s r1.log ] && ok quiet_prints_nothing || bad quiet_prints_nothing "$(cat r1.log)"
"$R" run ${SMALL% --quiet} --model sca --out loud >loud.log 2>&1
grep -q '^checksum' loud.log && grep -q '^rate' loud.log && grep -q '^time .*update' loud.log &&
    [ "$(grep '^checksum' loud.log | awk '{print $2}')" = "$(checksum r1.log)" ] &&
    ok results_banner || bad results_banner "$(cat loud.log)"
# the output line splits the time line's output figure: its six parts add up
# to it, to the rounding of seven figures printed to the millisecond (at
# most 3.5 ms, and a little for the sum in awk)
awk '/^time /{o=$10} /^output  /{gsub(",", ""); s=$3+$5+$7+$12+$14+$16; n++}
     END{d=s-o; exit !(n == 1 && d < 0.00355 && d > -0.00355)}' loud.log &&
    ok results_output_parts || bad results_output_parts "$(grep -E '^(time|output) ' loud.log)"
# the cpu line: the process's user and system time add up to its total, and
# a run that updated the lattice used some (the process's own clock, not 0)
awk '/^cpu /{gsub("[,()]", ""); t=$2; u=$8; s=$10; n++}
     END{d=t-u-s; exit !(n == 1 && t > 0 && d < 0.0015 && d > -0.0015)}' loud.log &&
    ok results_cpu_line || bad results_cpu_line "$(grep '^cpu ' loud.log)"

# --- params.ini reruns bit for bit
"$R" run --config r1/params.ini --out r2 --quiet >r2.log 2>&1
[ -n "$(checksum r1.log)" ] && [ "$(checksum r1.log)" = "$(checksum r2.log)" ] && ok rerun_params_ini || bad rerun_params_ini "$(checksum r1.log) vs $(checksum r2.log)"
cmp -s r1/final.npy r2/final.npy && ok rerun_same_npy || bad rerun_same_npy

# --- the coloured scheme: same lattice on 1 and 2 threads; serial differs
"$R" run $SMALL --scheme coloured --threads 1 --out c1 >c1.log 2>&1
"$R" run $SMALL --scheme coloured --threads 2 --out c2 >c2.log 2>&1
"$R" run $SMALL --scheme serial --out s1 >s1.log 2>&1
[ -n "$(checksum c1.log)" ] && [ "$(checksum c1.log)" = "$(checksum c2.log)" ] && ok threads_1_2_same || bad threads_1_2_same
[ "$(checksum c1.log)" != "$(checksum s1.log)" ] && ok schemes_differ || bad schemes_differ
# the outputs drawn on the run's threads (the stored frames, 3 on 2 threads) are the same
# files as on 1 thread, and so is every other output but the timings
same_outputs=1
for f in frames/frame_000000.png frames/frame_000001.png frames/frame_000002.png series.csv \
         observables.csv final.npy; do
    cmp -s "c1/$f" "c2/$f" || { same_outputs=0; echo "  c1/$f and c2/$f differ"; }
done
untimed() { grep -vE '^(update_seconds|rate) = ' "$1"; }
[ "$(untimed c1/summary.ini)" = "$(untimed c2/summary.ini)" ] || { same_outputs=0; echo "  summary.ini differs"; }
[ "$same_outputs" = 1 ] && [ -s c2/frames/frame_000002.png ] && ok threads_1_2_same_files || bad threads_1_2_same_files
OMP_NUM_THREADS=2 "$R" run $SMALL --out c3 >c3.log 2>&1
grep -q '^threads *= 2' c3/params.ini && ok omp_num_threads || bad omp_num_threads "$(grep threads c3/params.ini)"

# --- --set beats --config whatever the order; short forms
printf 'delta = 20\nseed = 3 # inline comment\n; comment\n[section]\n' >a.ini
"$R" run --set delta=5 --config a.ini $SMALL --out o1 >/dev/null 2>&1
grep -q '^delta *= 5$' o1/params.ini && grep -q '^seed *= 7$' o1/params.ini && ok set_overrides_config || bad set_overrides_config "$(cat o1/params.ini)"

# --- --init from a saved lattice
"$R" run --init r1/final.npy --iters 1000 --frames 0 --quiet --out i1 >i1.log 2>&1 &&
    grep -q '^W *= 40' i1/params.ini && grep -q '^H *= 24' i1/params.ini && ok init_from_npy || bad init_from_npy "$(cat i1.log)"
expect_fail init_shape_mismatch 2 'shape' "$R" run --init r1/final.npy --size 50x50 --out i2

# --- an existing run folder is never overwritten without --force
before=$(md5sum r1/final.npy)
expect_fail existing_folder 2 'exists.*--force' "$R" run $SMALL --out r1
[ "$(md5sum r1/final.npy)" = "$before" ] && ok existing_folder_untouched || bad existing_folder_untouched
"$R" run $SMALL --seed 8 --out r1 --force >/dev/null 2>&1 && [ "$(md5sum r1/final.npy)" != "$before" ] &&
    ! ls | grep -q 'r1.old' && ok force_replaces || bad force_replaces

# --- bad input: clear message, non-zero exit, nothing written
expect_fail unknown_key 2 "unknown key 'bogus'" "$R" run --set bogus=1 --out x
expect_fail unknown_key_nearest 2 "unknown key 'deltaa': did you mean 'delta'\\?" "$R" run --set deltaa=3 --out x
# --opt=value is the same as --opt value, for every command's options
"$R" run --size=24x20 --iters=2e4 --frames=0 --set=delta=9 --quiet --out=eq1 >/dev/null 2>&1
"$R" run --size 24x20 --iters 2e4 --frames 0 --set delta=9 --quiet --out eq2 >/dev/null 2>&1
[ -n "$(checksum eq1.log)" ] && [ "$(checksum eq1.log)" = "$(checksum eq2.log)" ] &&
    grep -qE '^delta += 9$' eq1/params.ini && ok opt_equals_value || bad opt_equals_value "$(cat eq1/params.ini 2>&1 | head -3)"
"$R" help render | head -n 1 | grep -q '^usage: ripples render' && ok help_cmd || bad help_cmd "$("$R" help render 2>&1 | head -n 2)"
expect_fail out_of_range 2 'D = 3 is out of range; valid range \[0, 2\)' "$R" run --set D=3 --out x
expect_fail theta_range 2 'theta_r.*out of range' "$R" run --set theta_r=90 --out x
expect_fail malformed_number 2 "iters = '1e7x' is not" "$R" run --iters 1e7x --out x
expect_fail fractional_integer 2 "not a non-negative integer" "$R" run --set W=10.5 --out x
expect_fail malformed_pair 2 'expected KEY=VALUE' "$R" run --set delta --out x
expect_fail unreadable_config 2 'cannot read config nope.ini' "$R" run --config nope.ini --out x
printf 'delta = 10\nthis is not a pair\n' >bad.ini
expect_fail malformed_config 2 'bad.ini:2: expected' "$R" run --config bad.ini --out x
printf 'delta = -1\n' >bad2.ini
expect_fail config_out_of_range 2 'bad2.ini:1: delta = -1 is out of range' "$R" run --config bad2.ini --out x
echo "not numpy" >bad.npy
expect_fail bad_npy 2 'bad.npy' "$R" run --init bad.npy --out x
expect_fail missing_npy 2 'missing.npy' "$R" run --init missing.npy --out x
expect_fail unknown_option 2 "unknown option '--bogus'" "$R" run --bogus
expect_fail missing_value 2 '--iters needs a value' "$R" run --iters
expect_fail unknown_command 2 "unknown command 'fly'" "$R" fly
expect_fail bad_size 2 'expected WxH' "$R" run --size 150 --out x
expect_fail odd_bands 2 'bands = 7' "$R" run --set bands=7 --out x
expect_fail bad_model 2 "model = 'foo' is not one of no\|sca" "$R" run --model foo --out x
[ ! -e x ] && [ ! -e x.part ] && ok bad_input_writes_nothing || bad bad_input_writes_nothing

# --- an interrupted run leaves DIR.part, never DIR; rerun needs --force
"$R" run --size 150x150 --iters 1e12 --frames 3 --quiet --out long >long.log 2>&1 &
pid=$!
sleep 1
kill -INT $pid
wait $pid
rc=$?
[ $rc -eq 130 ] && [ ! -e long ] && [ -e long.part/last.npy ] && [ -e long.part/series.csv.part ] &&
    ok interrupt_keeps_partial || bad interrupt_keeps_partial "exit $rc: $(cat long.log)"
# the frame taken before the interrupt (t = 0; run-wide scale) is drawn, its scratch file gone
[ -s long.part/frames/frame_000000.png ] && [ ! -e long.part/.frames.raw ] &&
    ok interrupt_draws_stored_frames || bad interrupt_draws_stored_frames "$(ls -a long.part long.part/frames)"
expect_fail interrupted_part_exists 2 'long.part exists' "$R" run --iters 1000 --out long

# --- ripples analyze on a saved lattice
out=$("$R" analyze r1/final.npy)
rc=$?
miss=""
for k in wavelength density crests sigma relief hmax rough; do echo "$out" | grep -qE "^$k = " || miss="$miss $k"; done
[ $rc -eq 0 ] && [ -z "$miss" ] && ok analyze_prints || bad analyze_prints "exit $rc, missing:$miss"
out=$("$R" analyze r1)
echo "$out" | grep -qE '^fit_converged = [01]$' && echo "$out" | grep -qE '^linear_slope = ' &&
    echo "$out" | grep -qE '^wavelength = ' && ok analyze_rundir_fits || bad analyze_rundir_fits "$out"
expect_fail analyze_bad_file 2 'bad.npy' "$R" analyze bad.npy
expect_fail analyze_bad_window 2 "fit-from 'x'" "$R" analyze r1 --fit-from x
expect_fail analyze_bad_option 2 "unknown option '--bogus'" "$R" analyze r1/final.npy --bogus

# --- ripples render re-renders a saved lattice
mkdir -p rr
"$R" render r1/final.npy --out rr/img.png --zoom 3 --profile-row 5 >rr.log 2>&1 &&
    [ -s rr/img.png ] && ! ls rr | grep -q part && grep -q '(160 x' rr.log && ok render_writes || bad render_writes "$(cat rr.log)"
# (120 columns of map and the 40 of the profile's height axis; --no-annotate: the bare map)
"$R" render r1/final.npy --out rr/bare.png --zoom 3 --no-annotate >rr.log 2>&1 &&
    grep -q '(120 x 72 pixels)' rr.log && ok render_no_annotate || bad render_no_annotate "$(cat rr.log)"
expect_fail render_bad_zoom 2 'zoom 0 is out of range' "$R" render r1/final.npy --out rr/x.png --zoom 0
expect_fail render_bad_row 2 'profile' "$R" render r1/final.npy --out rr/x.png --profile-row 99
expect_fail render_no_out 2 'need FILE.npy and --out' "$R" render r1/final.npy
# same seed, same checksum with and without frames (c1 wrote 3 shaded frames)
"$R" run $SMALL --scheme coloured --threads 1 --frames 0 --out nf >nf.log 2>&1
"$R" run $SMALL --scheme coloured --threads 1 --set shade=0 --out ns >ns.log 2>&1
[ "$(checksum c1.log)" = "$(checksum nf.log)" ] && [ "$(checksum c1.log)" = "$(checksum ns.log)" ] &&
    [ ! -e nf/frames ] && ok frames_do_not_change_run || bad frames_do_not_change_run

# --- frame cadences and a fixed colour scale
"$R" run --size 40x24 --iters 1e5 --set frame_every=30000 --quiet --out fe >/dev/null 2>&1 &&
    [ "$(ls fe/frames | wc -l)" -eq 5 ] && ok frame_every_count || bad frame_every_count "$(ls fe/frames 2>&1)"
"$R" run --size 40x24 --iters 1e6 --frames 6 --set frame_log=1 --set vmin=-3 --set vmax=3 --quiet --out flog >/dev/null 2>&1 &&
    [ "$(ls flog/frames | wc -l)" -eq 6 ] && grep -q '^vmin *= -3' flog/params.ini && ok frame_log_count || bad frame_log_count
expect_fail frame_every_limit 2 'the limit is 100000' "$R" run --set frame_every=1 --out x

# --- merge capture and the colour scale of a sequence
expect_fail capture_rows_too_big 2 'capture_rows = 50 is more than .*H = 24' \
    "$R" run $SMALL --set capture=1 --set capture_rows=50 --out cap_bad
expect_fail frame_scale_bad 2 "frame_scale = 'auto' is not one of run\|frame" \
    "$R" run $SMALL --set frame_scale=auto --out scale_bad
[ ! -e cap_bad ] && [ ! -e scale_bad ] && ok capture_bad_no_folder || bad capture_bad_no_folder
if "$R" run $SMALL --model sca --set capture=2 --set capture_every=960 --out cap >cap.log 2>&1 &&
    head -n 1 cap/merges.csv | grep -q '^merge,t,trigger,band,row0,row1,count_before,count_after,frames,folder$'; then
    ok capture_run; else bad capture_run "$(cat cap.log)"; fi
[ "$(checksum cap.log)" = "$r1sum" ] && ok capture_does_not_change_run ||
    bad capture_does_not_change_run "$(checksum cap.log) vs $r1sum"
n=$(tail -n +2 cap/merges.csv | wc -l)
[ "$n" -le 2 ] && [ "$(ls -d cap/merges/merge_* 2>/dev/null | wc -l)" -eq "$n" ] && ok capture_folders ||
    bad capture_folders "$n rows, $(ls cap/merges)"
[ ! -e cap/.frames.raw ] && [ ! -e cap.part ] && ok frames_scratch_removed || bad frames_scratch_removed
[ "$(awk -F, 'NR > 1 { s += $4 } END { print s }' r1/avalanches.csv)" -gt 0 ] &&
    grep -q '^mean_avalanche_size = ' r1/summary.ini && ok avalanche_outputs || bad avalanche_outputs

# --- costly observables at their own cadence: observables.csv, drift, tracking
[ "$(head -n 1 r1/observables.csv)" = "t,mcs,prominence,wavelength,density,crests,sigma,crest_lines,crest_length,orientation,kinks,antikinks,defect_density,drift_from,drift,speed" ] &&
    [ "$(tail -n +2 r1/observables.csv | wc -l)" -eq 51 ] && ok observables_rows ||
    bad observables_rows "$(head -n 3 r1/observables.csv)"
# every row after t = 0 has a drift from a snapshot about 1 MCS (960 iterations) before it (the
# coloured scheme stops at phase boundaries, so the lag is off by up to a phase)
awk -F, 'NR > 2 && ($15 == "" || $1 - $14 < 480 || $1 - $14 > 960 + 2000) { bad = 1 } END { exit bad }' r1/observables.csv &&
    ok observables_drift_lag || bad observables_drift_lag "$(sed -n 2,4p r1/observables.csv)"
grep -qE '^ripple_speed = -?[0-9]' r1/summary.ini && grep -q '^kinks = ' r1/summary.ini &&
    ok summary_speed || bad summary_speed
"$R" run $SMALL --model sca --set observe_every=4000 --set track_every=960 --out trk >trk.log 2>&1
[ "$(checksum trk.log)" = "$r1sum" ] && ok sampling_does_not_change_run ||
    bad sampling_does_not_change_run "$(checksum trk.log) vs $r1sum"
# a lattice whose samples take long, on two threads: where they leave a
# core free (three cores or more) the jobs go to the sampler's worker and
# the run hands it a core while it is behind (ripples_set_active_threads),
# on the same state and the same rows as on one thread all along; on two
# cores the team measures every sample.  How often the run hands a core
# over depends on the machine's timing (the team takes the jobs that are
# long against the time between samples); test_model
# parallel_active_threads covers the handover itself deterministically.
"$R" run --model no --size 640x640 --iters 2e7 --frames 0 --quiet --threads 2 --out core2 >core2.log 2>&1
"$R" run --model no --size 640x640 --iters 2e7 --frames 0 --quiet --threads 1 --out core1 >core1.log 2>&1
[ -n "$(checksum core2.log)" ] && [ "$(checksum core2.log)" = "$(checksum core1.log)" ] &&
    cmp -s core2/observables.csv core1/observables.csv && cmp -s core2/series.csv core1/series.csv &&
    ok worker_core_same_run || bad worker_core_same_run "$(checksum core2.log) vs $(checksum core1.log)"
rm -rf core1 core2
[ "$(tail -n +2 trk/observables.csv | wc -l)" -eq 51 ] && grep -qE '^defect_snapshots = 2(0[89]|1[0-9])$' trk/summary.ini &&
    grep -q '^defect_mean_life = ' trk/summary.ini && ok tracking_summary || bad tracking_summary "$(grep defect_ trk/summary.ini)"
ntr=$(sed -n 's/^defect_tracks = //p' trk/summary.ini)
awk -F, 'NF != 12 { bad = 1 } END { exit bad }' trk/defects.csv && ok defects_csv_columns ||
    bad defects_csv_columns "$(awk -F, '{ print NF }' trk/defects.csv | sort | uniq -c)"
[ "$(head -n 1 trk/defects.csv)" = "track,kind,t_birth,t_death,life,x0,y0,branch0,x,y,born_seen,alive" ] &&
    [ "$(tail -n +2 trk/defects.csv | wc -l)" = "$ntr" ] && [ ! -e r1/defects.csv ] && ok defects_csv ||
    bad defects_csv "$ntr tracks: $(head -3 trk/defects.csv)"
"$R" analyze trk --defects > trk.an
[ "$(grep -c '^defect_[0-9]* = \(kink\|antikink\) [0-9]* [0-9]* [0-9]*$' trk.an)" = \
  "$(( $(sed -n 's/^kinks = //p' trk.an) + $(sed -n 's/^antikinks = //p' trk.an) ))" ] && ok analyze_defects_list ||
    bad analyze_defects_list "$(grep -E '^(kinks|antikinks|defect_)' trk.an | head)"

# --- a lattice under 10 cells across: the automatic zoom stays within render's 1..64
"$R" run --size 8x8 --scheme serial --iters 2e4 --frames 2 --out tiny --quiet >tiny.log 2>&1 &&
    [ -s tiny/frames/frame_000001.png ] && grep -q '^zoom *= 64$' tiny/params.ini && ok tiny_lattice_frames ||
    bad tiny_lattice_frames "$(cat tiny.log)"

# --- the video recipe: a clear message without frames or ffmpeg, a video with it
VIDEO=$HERE/../tools/video.sh
expect_fail video_no_frames 2 'no frames in nf/frames' sh "$VIDEO" nf
expect_fail video_no_ffmpeg 3 'apt-get install ffmpeg' env PATH=/nonexistent /bin/sh "$VIDEO" r1
if command -v ffmpeg >/dev/null 2>&1; then
    sh "$VIDEO" r1 r1.mp4 >/dev/null 2>&1 && [ -s r1.mp4 ] && ok video_written || bad video_written
    # the red row marker survives H.264 in yuv420p: rows 22-23 of the map (row 5 at
    # zoom 4), right of the 40-pixel axis gutter, decoded back, are red (a 1-pixel
    # marker turns green-grey there: docs/frames.md)
    mkdir -p mv && "$R" render r1/final.npy --out mv/frame_000.png --zoom 4 --profile-row 5 \
        --no-annotate >/dev/null 2>&1 && sh "$VIDEO" mv mv/m.mp4 >/dev/null 2>&1 &&
        ffmpeg -loglevel error -y -i mv/m.mp4 -vf crop=160:2:40:22 -f rawvideo -pix_fmt rgb24 \
            mv/row.rgb && reds=$(od -An -v -tu1 -w3 mv/row.rgb |
            awk '$1 > $2 + 100 && $1 > $3 + 100 {n++} END {print n + 0}') &&
        [ "$reds" -ge 300 ] && ok video_marker_red || bad video_marker_red "red pixels: ${reds:-none} of 320"
else
    echo "skip video_written, video_marker_red (ffmpeg not installed)"
fi

# --- the benchmark harness: a tiny run verifies 1 vs 2 threads and naive vs
# serial, writes its CSV (5 rows a model: naive, serial, coloured 1 and 2,
# busy), every rate with its ratio to the naive reference, and no targets;
# tanh = exact, the reference's own, so that naive and serial can be compared
"$R" bench --sizes 24 --repeats 1 --iters-scale 0.005 --warmup 0 --set tanh=exact --csv b/bench.csv >bench.log 2>&1
rc=$?
[ $rc -eq 0 ] && grep -q "^=== frames" bench.log && [ "$(grep -c '(valid)' bench.log)" -eq 4 ] && ! grep -q INVALID bench.log &&
    [ "$(grep -c '(valid) .*naive vs serial' bench.log)" -eq 2 ] &&
    [ "$(grep -vc '^#' b/bench.csv)" -eq 11 ] && ok bench_verifies || bad bench_verifies "exit $rc: $(tail -5 bench.log)"
awk -F, '/^model,/ { for (i = 1; i <= NF; i++) col[$i] = i; next }
    /^#/ { next }
    { n++; if ($col["scheme"] == "naive") { nv++; if ($col["speedup_vs_naive"] != 1) bad = 1 }
      else if ($col["speedup_vs_naive"] == "") bad = 1
      if ($col["load"] == "busy") busy++ }
    END { exit !(n == 10 && nv == 2 && busy == 2 && !bad) }' b/bench.csv &&
    grep -qE '^no +24x24 +coloured +2 busy ' bench.log && ! grep -qE 'NOT met|, met$|targets' bench.log &&
    ok bench_naive_busy_rows || bad bench_naive_busy_rows "$(grep -A12 '=== results' bench.log)"
"$R" bench --sizes 24 --repeats 1 --iters-scale 0.005 --warmup 0 --no-busy --csv b/nb.csv >nb.log 2>&1 &&
    [ "$(grep -vc '^#' b/nb.csv)" -eq 9 ] && ! grep -q ',busy,' b/nb.csv && ok bench_no_busy ||
    bad bench_no_busy "$(tail -3 nb.log)"
# the engine's own wait policy when the user set none, and the user's always wins
B="bench --models no --sizes 16 --repeats 1 --iters-scale 0.001 --warmup 0 --no-busy --csv b/w.csv"
env -u OMP_WAIT_POLICY -u GOMP_SPINCOUNT "$R" $B 2>&1 | grep -q "^wait .*GOMP_SPINCOUNT=300 (the engine's default)" &&
    OMP_WAIT_POLICY=passive "$R" $B 2>&1 | grep -q '^wait .*OMP_WAIT_POLICY=passive (set by the user)' &&
    env -u OMP_WAIT_POLICY GOMP_SPINCOUNT=7 "$R" $B 2>&1 | grep -q '^wait .*GOMP_SPINCOUNT=7 (set by the user)' &&
    ok wait_policy_default || bad wait_policy_default
expect_fail bench_bad_option 2 'bogus' "$R" bench --bogus
# --set changes a key of every case and is recorded; the keys each case sets are refused
"$R" bench --models no --sizes 24 --repeats 1 --iters-scale 0.005 --warmup 0 --set tanh=fast \
    --csv b/bench_fast.csv >bench_fast.log 2>&1 &&
    grep -q '^# options: .*set:tanh=fast' b/bench_fast.csv && grep -q 'tanh=fast' bench_fast.log &&
    grep -q '(measured with --set tanh=fast, not the defaults)' bench_fast.log &&
    grep -q '(valid)' bench_fast.log && ok bench_set || bad bench_set "$(tail -3 bench_fast.log)"
expect_fail bench_set_reserved 2 "sets 'threads' for each case" "$R" bench --set threads=4
expect_fail bench_set_reserved_spaces 2 "sets 'W' for each case" "$R" bench --set " W =10"
expect_fail bench_set_reserved_vtab 2 "sets 'W' for each case" "$R" bench --set $'\vW\f=10'
expect_fail bench_set_init 2 "sets 'init' for each case" "$R" bench --set init=x.npy
expect_fail bench_set_long_phase 2 'two coloured phases are' "$R" bench --sizes 16 --set phase_len=9e11
expect_fail phase_len_range 2 'phase_len = 2e12 is out of range' "$R" run --set phase_len=2e12 --out pl
expect_fail bench_set_bad_value 2 "tanh = 'slow'" "$R" bench --set tanh=slow
expect_fail bench_set_bad_geometry 2 'size 150x150 with the --set keys' "$R" bench --sizes 150 --set bands=3

# --- a blow-up (a cascade past max_topples) stops with exit 3 and the last lattice
expect_fail blowup_exit3 3 'exceeded max_topples = 1000' "$R" run --config "$LEGACY" --set theta_r=5 --set max_topples=1000 --size 40x40 --iters 1e4 --out bl
[ -s bl.part/last.npy ] && [ ! -e bl ] && ok blowup_keeps_last || bad blowup_keeps_last
expect_fail coloured_h3 2 'H >= 4' "$R" run --size 3x3 --out x3

# --- every bad value of one command is reported at once, with a hint that fits the key
expect_fail size_0x0_reports_w 2 'W = 0 is out of range' "$R" run --size 0x0 --out x
expect_fail size_0x0_reports_h 2 'H = 0 is out of range' "$R" run --size 0x0 --out x
err=$("$R" run --size 0x0 --seed -1 --set D=9 --config bad2.ini --out x 2>&1)
rc=$?
[ $rc -eq 2 ] && [ "$(echo "$err" | grep -c '^ripples run: ')" -eq 5 ] && ok all_errors_at_once ||
    bad all_errors_at_once "exit $rc: $err"
expect_fail seed_hint_fits 2 "seed = '-1' is not a non-negative integer \(a seed is a whole number" \
    "$R" run --seed -1 --out x
"$R" run --seed -1 --out x 2>&1 | grep -q '1e7' && bad seed_hint_no_1e7 || ok seed_hint_no_1e7
expect_fail iters_hint_keeps_1e7 2 "iters = 'x' .*1e7 are fine" "$R" run --iters x --out x
expect_fail validate_reports_all 2 'capture_rows = 5 is more .*|H >= 4' "$R" run --size 3x3 --set capture=1 --set capture_rows=5 --out x
[ "$("$R" run --size 3x3 --set capture=1 --set capture_rows=5 --out x 2>&1 | grep -c '^ripples run: ')" -eq 2 ] &&
    ok validate_reports_both || bad validate_reports_both

# --- sync beyond its stable D: a warning at start (even with --quiet), the run goes on
"$R" run --quiet --set scheme=sync --set D=0.8 --size 16x16 --iters 1000 --frames 0 --out syncw >syncw.out 2>syncw.err
rc=$?
[ $rc -eq 0 ] && [ ! -s syncw.out ] && grep -q 'warning: scheme = sync with D = 0.8 is outside its stable range D <= 0.75' syncw.err &&
    ok sync_d_warning || bad sync_d_warning "exit $rc: $(cat syncw.err)"
"$R" run --quiet --set scheme=sync --set D=0.75 --size 16x16 --iters 1000 --frames 0 --out syncq 2>&1 | grep -q warning &&
    bad sync_d_no_warning_at_limit || ok sync_d_no_warning_at_limit

# --- the command-line layer (src/cli/cliopt.c), the same for every command:
# --opt=value and --opt value alike, an unknown option names the nearest
# known one, a bad number (hex, nan, trailing junk, out of range) exits 2
# naming the option, and `ripples help CMD` is `ripples CMD --help`
for sub in run bench "bench --accuracy" sweep reproduce analyze render; do
    # shellcheck disable=SC2086
    if [ "$("$R" help $sub 2>&1)" = "$("$R" $sub --help 2>&1)" ] && "$R" help $sub >/dev/null; then
        ok "help_cmd_same_${sub// /_}"; else bad "help_cmd_same_${sub// /_}"; fi
done
expect_fail help_unknown_cmd 2 "unknown command 'fly'" "$R" help fly
"$R" bench --models=no --sizes=16 --repeats=1 --iters-scale=0.001 --warmup=0 --no-busy --csv=b/eq1.csv >beq1.log 2>&1 &&
    "$R" bench --models no --sizes 16 --repeats 1 --iters-scale 0.001 --warmup 0 --no-busy --csv b/eq2.csv >beq2.log 2>&1 &&
    [ "$(grep -c '(valid)' beq1.log)" -eq 1 ] &&
    [ "$(awk -F, '!/^#/ {print $1, $2, $3}' b/eq1.csv)" = "$(awk -F, '!/^#/ {print $1, $2, $3}' b/eq2.csv)" ] &&
    ok bench_opt_equals_value || bad bench_opt_equals_value "$(tail -3 beq1.log)"
"$R" bench --accuracy --quick --size=8 --seeds=2 --iters-scale=0.01 --models=no --csv=acc1.csv --png=acc1.png >acc1.log 2>&1 &&
    "$R" bench --accuracy --quick --size 8 --seeds 2 --iters-scale 0.01 --models no --csv acc2.csv --png acc2.png >acc2.log 2>&1 &&
    [ -s acc1.png ] && [ "$(grep -vc '^#' acc1.csv)" -eq "$(grep -vc '^#' acc2.csv)" ] &&
    ok accuracy_opt_equals_value || bad accuracy_opt_equals_value "$(tail -3 acc1.log)"
"$R" sweep --out=sq1 --set=iters=1000 --grid=delta=5,6 --seeds=2 --emit-jobs=j1.txt >/dev/null 2>&1 &&
    "$R" sweep --out sq2 --set iters=1000 --grid delta=5,6 --seeds 2 --emit-jobs j2.txt >/dev/null 2>&1 &&
    [ "$(wc -l <j1.txt)" -eq 4 ] && cmp -s sq1/sweep.ini sq2/sweep.ini &&
    ok sweep_opt_equals_value || bad sweep_opt_equals_value "$(cat j1.txt 2>&1 | head -3)"
"$R" analyze r1 --fit-from=1e4 --prominence=0.05 >an1.txt 2>&1 &&
    "$R" analyze r1 --fit-from 1e4 --prominence 0.05 >an2.txt 2>&1 &&
    grep -q '^fit_window = 10000 ' an1.txt && cmp -s an1.txt an2.txt &&
    ok analyze_opt_equals_value || bad analyze_opt_equals_value "$(head -3 an1.txt)"
"$R" render r1/final.npy --out=rr/e1.png --zoom=2 --crop=0,0,8,6 >/dev/null 2>&1 &&
    "$R" render r1/final.npy --out rr/e2.png --zoom 2 --crop 0,0,8,6 >/dev/null 2>&1 &&
    [ -s rr/e1.png ] && cmp -s rr/e1.png rr/e2.png && ok render_opt_equals_value || bad render_opt_equals_value
[ "$("$R" reproduce --only=99 2>&1)" = "$("$R" reproduce --only 99 2>&1)" ] &&
    expect_fail reproduce_only_equals 2 "'99' is not a claim id" "$R" reproduce --only=99 ||
    bad reproduce_only_equals
# the nearest option, for a typo and for a beginning (options are written whole)
expect_fail run_nearest_option 2 "unknown option '--iter': did you mean '--iters'\\?" "$R" run --iter 5
expect_fail run_abbrev_refused 2 "unknown option '--forc': did you mean '--force'\\?" "$R" run --forc
expect_fail bench_nearest_option 2 "unknown option '--repeat': did you mean '--repeats'\\?" "$R" bench --repeat=2
expect_fail accuracy_nearest_option 2 "unknown option '--seed': did you mean '--seeds'\\?" "$R" bench --accuracy --seed 3
expect_fail sweep_nearest_option 2 "unknown option '--grdi': did you mean '--grid'\\?" "$R" sweep --out x --grdi delta=1
expect_fail reproduce_nearest_option 2 "unknown option '--seed': did you mean '--seeds'\\?" "$R" reproduce --seed 2
expect_fail analyze_nearest_option 2 "unknown option '--defect': did you mean '--defects'\\?" "$R" analyze r1 --defect
expect_fail render_nearest_option 2 "unknown option '--zom': did you mean '--zoom'\\?" "$R" render r1/final.npy --zom 2
expect_fail one_dash_long_name 2 "unknown option '-size': did you mean '--size'\\?" "$R" run -size 5
expect_fail flag_takes_no_value 2 "--force takes no value" "$R" run --force=1
expect_fail missing_value_equals 2 "--out needs a value" "$R" sweep --out
expect_fail extra_argument 2 "unexpected argument 'foo'" "$R" run foo
# bad numbers: hex, nan, inf, trailing junk, fractions, out of range; all at once
expect_fail bench_hex 2 "--repeats '0x10' is not a whole number; valid range \[1, 1000\]" "$R" bench --repeats=0x10
expect_fail bench_nan 2 "--iters-scale 'nan' is not a finite number; valid range \(0, 1000000\]" "$R" bench --iters-scale nan
expect_fail bench_junk 2 "--warmup '1x' is not a finite number" "$R" bench --warmup=1x
expect_fail bench_range 2 "--repeats 5000 is out of range" "$R" bench --repeats 5000
expect_fail bench_seed_negative 2 "--seed '-1' is not a whole number; valid range \[0, 2\^64\)" "$R" bench --seed -1
err=$("$R" bench --repeats=0x10 --warmup nan --iters-scale 1x --seed 5e30 2>&1)
rc=$?
[ $rc -eq 2 ] && [ "$(echo "$err" | grep -c '^ripples bench: --')" -eq 4 ] && ok bench_all_errors_at_once ||
    bad bench_all_errors_at_once "exit $rc: $err"
expect_fail accuracy_range 2 "--seeds 1 is out of range; valid range \[2, 1000\]" "$R" bench --accuracy --seeds=1
expect_fail accuracy_hex 2 "--iters-scale '0x1' is not a finite number" "$R" bench --accuracy --iters-scale 0x1
expect_fail accuracy_size_hex 2 "--size '0x20': expected N or WxH" "$R" bench --accuracy --size 0x20
expect_fail sweep_jobs_hex 2 "--jobs '0x4' is not a whole number" "$R" sweep --out x -j 0x4
expect_fail sweep_jobs_junk 2 "--threads-per-run '2k' is not a whole number" "$R" sweep --out x --threads-per-run=2k
expect_fail reproduce_jobs_range 2 "--jobs 0 is out of range; valid range \[1, 4096\]" "$R" reproduce --jobs=0
expect_fail reproduce_seeds_frac 2 "--seeds '1.5' is not a whole number" "$R" reproduce --seeds 1.5
expect_fail analyze_prominence_nan 2 "--prominence 'nan' is not a finite number" "$R" analyze r1 --prominence=nan
expect_fail analyze_fit_hex 2 "--fit-to '0x10' is not a finite number" "$R" analyze r1 --fit-to 0x10
expect_fail analyze_prominence_range 2 "--prominence -1 is out of range; valid range >= 0" "$R" analyze r1 --prominence -1
expect_fail render_zoom_hex 2 "--zoom '0x2' is not a whole number" "$R" render r1/final.npy --out rr/x.png --zoom=0x2
expect_fail render_vmax_junk 2 "--vmax '1e' is not a finite number" "$R" render r1/final.npy --out rr/x.png --vmin 0 --vmax 1e
expect_fail render_crop_hex 2 "--crop '0x1,0,4,4': expected X,Y,W,H" "$R" render r1/final.npy --out rr/x.png --crop 0x1,0,4,4
expect_fail run_seed_hex 2 "seed = '0x10' is not a non-negative integer" "$R" run --seed=0x10 --out x
[ ! -e x ] && [ ! -e rr/x.png ] && ok cli_refusals_write_nothing || bad cli_refusals_write_nothing

# --- every --help fits 80 columns
for sub in "" run bench "bench --accuracy" sweep reproduce analyze render; do
    # shellcheck disable=SC2086
    long=$("$R" $sub --help 2>&1 | awk 'length > 80')
    [ -z "$long" ] && ok "help_80_columns_${sub:-main}" || bad "help_80_columns_${sub:-main}" "$long"
done

# --- a full disk: a tiny tmpfs (only where this machine lets us mount one)
mkdir full
if mount -t tmpfs -o size=64k tmpfs full 2>/dev/null; then
    expect_fail disk_full 1 'No space left on device' "$R" run --size 300x300 --iters 1000 --frames 0 --out full/r
    [ ! -e full/r ] && ok disk_full_no_final || bad disk_full_no_final
    # the disk fills during the run (series.csv or observables.csv, whichever
    # write comes first), then last.npy cannot be saved either: the run's own
    # failure comes first, the other after it
    rm -rf full/*
    "$R" run --iters 2e6 --frames 0 --out full/r2 >/dev/null 2>err.txt
    rc=$?
    first=$(grep -m1 '^ripples: ' err.txt)
    { [ $rc -eq 1 ] &&
      echo "$first" | grep -Eq 'r2\.part/(series|observables)\.csv\.part: No space left on device' &&
      grep -q '^ripples: the lattice could not be saved either: .*last.npy' err.txt; } &&
        ok disk_full_first_error || bad disk_full_first_error "rc $rc: $(cat err.txt)"
    umount full
else
    echo "skip disk_full (cannot mount a tmpfs here)"
fi

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
