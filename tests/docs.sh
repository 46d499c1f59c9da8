#!/bin/bash
# tests/docs.sh BUILD_DIR - runs every ```sh block of README.md and docs/*.md, so
# that the pages and the program cannot drift apart: each block is one test and
# must exit 0 (or the code its marker gives).  The blocks of one page run in
# order in one scratch folder (a later block may read what an earlier one
# wrote) that looks like a checkout: ./ripples and `ripples` on PATH are the
# build under test, data/ tools/ tests/ and build/ are the repository's, and
# /tmp/... and /shared/... in a command point into the scratch folder.
#
# Markers, HTML comments on the lines just above a block's fence:
#   <!-- docs-test: sed: SCRIPT -->  run the block through `sed -e SCRIPT` first
#                                    (a long run made short: fewer iterations)
#   <!-- docs-test: exit: N -->      the block must exit with N
#   <!-- docs-test: skip: REASON --> not run (it needs a cluster, or is the suite)
# Pages edited on other branches get theirs from marker_table below.
# `make TARGET` in a block is checked with `make -n` (the target exists and its
# recipe resolves) and builds nothing: the suite runs on the build it was given.
# A command outside an ```sh block (an indented or untagged code block) is an
# error: it would not be run.  In the sanitizer pass it prints "skipped": the
# blocks start the program hundreds of times, once is enough.
set -u
BUILD=${1:-build}
HERE=$(cd "$(dirname "$0")" && pwd)
REPO=$(cd "$HERE/.." && pwd)
BUILD_ABS=$(cd "$BUILD" 2>/dev/null && pwd) || { echo "no build folder $BUILD"; echo "0 passed, 1 failed"; exit 1; }
. "$HERE/lib.sh"
if [ -n "${RIPPLES_SANITIZED:-}" ]; then
    echo "skipped: the docs' commands run in the default build's pass only"
    echo "0 passed, 0 failed"
    exit 0
fi
in_scratch_dir

# marker_table FILE FIRSTLINE: the markers of a block on a page that another
# branch edits (move them into the page once it is merged)
marker_table() {
    case "$1:$2" in
    "docs/performance.md:make && ./ripples bench --quick"*)
        echo "sed: s/bench --quick /bench --quick --sizes 24 --repeats 1 --iters-scale 0.1 --warmup 0 /" ;;
    esac
}
# commands outside ```sh blocks that another branch's page still has
lint_exempt() {
    case "$1:$2" in
    "docs/frames.md:    ./ripples run --model no --iters 6e7 --config data/legacy-A.ini"*) return 0 ;;
    esac
    return 1
}

# --- split the pages into blocks: B/NNN.sh (the commands), B/NNN.meta
# (page, line, markers); a marker not followed by an sh fence is an error
mkdir -p B bin tmp shared
ln -s "$BUILD_ABS/ripples" bin/ripples
PAGES=$(cd "$REPO" && ls README.md docs/*.md)
for page in $PAGES; do
    awk -v page="$page" -v out="$T/B" -v pre="$(echo "$page" | tr /. __)" '
        function flush_markers() { if (nm > 0) { printf "%s:%d: a docs-test marker not followed by an sh block\n", page, mline > (out "/errors"); nm = 0 } }
        /^<!-- docs-test: .* -->$/ && !inb { m = $0; sub(/^<!-- docs-test: /, "", m); sub(/ -->$/, "", m); if (nm == 0) mline = NR; markers[nm++] = m; next }
        /^```sh[ ]*$/ && !inb { inb = 1; n = ++count; f = sprintf("%s/%s-%03d", out, pre, n);
                                printf "page=%s\nline=%d\n", page, NR > (f ".meta");
                                for (i = 0; i < nm; i++) printf "marker=%s\n", markers[i] > (f ".meta");
                                nm = 0; printf "" > (f ".sh"); next }
        /^```/ && inb { inb = 0; next }
        inb { print > (f ".sh"); next }
        /^```/ { flush_markers(); fence = !fence; next }
        { flush_markers() }
    ' "$REPO/$page"
done
if [ -s B/errors ]; then bad markers "$(cat B/errors)"; else ok markers_attached; fi

# --- no command outside an sh block
lint=""
for page in $PAGES; do
    while IFS= read -r hit; do
        l=${hit#*:}
        lint_exempt "$page" "$l" || lint="$lint$page:$hit
"
    done < <(awk '
        /^```/ { if (inb) { inb = 0 } else { inb = 1; tag = $0 } ; next }
        { cmd = $0 ~ /^ *(\.\/ripples|ripples |make( |$)|gcc |cc |sh tools|build\/|PLOT_DEMO_DIR)/ }
        inb && tag !~ /^```(sh|bash)/ && cmd { print NR ":" $0 }
        !inb && /^    / && cmd { print NR ":" $0 }
    ' "$REPO/$page")
done
[ -z "$lint" ] && ok commands_in_sh_blocks ||
    bad commands_in_sh_blocks "these commands are not in an \`\`\`sh block (tests/docs.sh runs only those):
$lint"

# --- run the blocks
cat >prelude.sh <<EOF
set -e
export PATH="$T/bin:\$PATH" OMP_WAIT_POLICY=\${OMP_WAIT_POLICY:-passive}
# make TARGET: the target must exist in the Makefile and resolve; nothing is built
make() {
    command make -s -n -C "$REPO" "\$@" >/dev/null || { echo "docs.sh: make \$*: fails (make -n)" >&2; return 2; }
    echo "docs.sh: make \$*: a target of the Makefile (the suite's build is used, nothing rebuilt)"
}
EOF
for meta in B/*.meta; do
    b=${meta%.meta}
    page=$(sed -n 's/^page=//p' "$meta")
    line=$(sed -n 's/^line=//p' "$meta")
    name="$page:$line"
    markers=$(sed -n 's/^marker=//p' "$meta")
    extra=$(marker_table "$page" "$(head -n 1 "$b.sh")")
    [ -n "$extra" ] && markers="$markers
$extra"
    reason=$(echo "$markers" | sed -n 's/^skip: //p')
    if [ -n "$reason" ]; then
        echo "skip $name ($reason)"
        continue
    fi
    want=$(echo "$markers" | sed -n 's/^exit: //p')
    script=$(echo "$markers" | sed -n 's/^sed: //p')
    # the page's scratch checkout
    dir="$T/pages/$(echo "$page" | tr / _)"
    if [ ! -d "$dir" ]; then
        mkdir -p "$dir/bench"
        for d in data tools tests examples include python; do ln -s "$REPO/$d" "$dir/$d"; done
        ln -s "$BUILD_ABS" "$dir/build"
        ln -s "$BUILD_ABS/ripples" "$dir/ripples"
    fi
    cmds=$(sed -e "${script:-}" "$b.sh" | sed -e "s#/tmp/#$T/tmp/#g" -e "s#/shared/#$T/shared/#g" \
        -e 's#sh tools/deps.sh#sh tools/deps.sh --check#')
    { cat prelude.sh; echo "cd '$dir'"; echo "$cmds"; } >"$b.run"
    t0=$(date +%s)
    timeout 120 bash "$b.run" >"$b.log" 2>&1
    rc=$?
    secs=$(( $(date +%s) - t0 ))
    if [ "$rc" -eq "${want:-0}" ]; then
        ok "$name (${secs} s)"
    else
        bad "$name" "exit $rc (want ${want:-0}) from:
$cmds
--- output:
$(tail -n 15 "$b.log")"
    fi
done

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
