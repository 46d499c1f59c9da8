#!/bin/sh
# tools/check-layers.sh [SRC_DIR] - fails when a source or header of one layer
# includes a header of a layer above it.  The layers, lowest first, are the
# folders of src/ (README.md, "Layout"); include/ripples.h, the public API,
# belongs to lib.  A quoted include that names no header of the tree is an
# error too: a file included from elsewhere would escape the check.
# The clients of the public API (API_CLIENTS: every file of src/cli/ but the
# benchmark's, bench*, which times the engine's kernels themselves) must
# moreover reach no engine header at all, through their includes or their
# includes' includes: they drive the simulation through ripples.h alone, or
# by running `ripples run`.
# Prints one line per offence and "N passed, N failed"; exits 1 on an offence.
set -u
SRC=${1:-src}
LAYERS="base engine analysis io lib cli"
API_CLIENTS=$(cd "$SRC" && ls cli/*.c cli/*.h 2>/dev/null | grep -v '^cli/bench')
ROOT=$(cd "$SRC/.." && pwd)

# rank LAYER: its position in LAYERS (1 is the lowest), 0 if unknown
rank() {
    i=1
    for l in $LAYERS; do
        [ "$l" = "$1" ] && { echo $i; return; }
        i=$((i + 1))
    done
    echo 0
}

# layer_of HEADER: the layer whose folder holds HEADER, or nothing
layer_of() {
    [ "$1" = ripples.h ] && [ -f "$ROOT/include/ripples.h" ] && { echo lib; return; }
    for l in $LAYERS; do
        [ -f "$SRC/$l/$1" ] && { echo "$l"; return; }
    done
}

# includes FILE: the headers FILE includes with quotes
includes() {
    sed -n 's/^[[:space:]]*#[[:space:]]*include[[:space:]]*"\([^"]*\)".*/\1/p' "$1"
}

# engine_reached FILE: each engine header that FILE reaches through its
# includes and theirs, as "HEADER (via FILE_THAT_INCLUDES_IT)"; ripples.h,
# the API itself, is where a client stops
engine_reached() {
    todo=$1
    seen=" "
    while [ -n "$todo" ]; do
        set -- $todo
        f=$1
        shift
        todo=$*
        for h in $(includes "$f"); do
            case "$seen" in *" $h "*) continue ;; esac
            seen="$seen$h "
            [ "$h" = ripples.h ] && continue
            hl=$(layer_of "$h")
            [ -n "$hl" ] || continue
            [ "$hl" = engine ] && echo "$h (via $(basename "$f"))"
            todo="$todo $SRC/$hl/$h"
        done
    done
}

pass=0
fail=0
for d in "$SRC"/*/; do
    layer=$(basename "$d")
    if [ "$(rank "$layer")" -eq 0 ]; then
        echo "layers: $d is no layer (known: $LAYERS); add it to tools/check-layers.sh"
        fail=$((fail + 1))
        continue
    fi
done
for f in "$SRC"/*/*.c "$SRC"/*/*.h "$ROOT/include/ripples.h"; do
    [ -f "$f" ] || continue
    case "$f" in
        "$ROOT/include/"*) layer=lib ;;
        *) layer=$(basename "$(dirname "$f")") ;;
    esac
    r=$(rank "$layer")
    bad=0
    for h in $(includes "$f"); do
        hl=$(layer_of "$h")
        if [ -z "$hl" ]; then
            echo "layers: $f includes \"$h\", which is no header of $SRC/<layer>/"
            bad=1
        elif [ "$(rank "$hl")" -gt "$r" ]; then
            echo "layers: $f ($layer) includes $h ($hl), a layer above it"
            bad=1
        fi
    done
    if [ $bad -eq 0 ]; then pass=$((pass + 1)); else fail=$((fail + 1)); fi
done
for c in $API_CLIENTS; do
    if [ ! -f "$SRC/$c" ]; then
        echo "layers: $SRC/$c, an API client of tools/check-layers.sh, is missing"
        fail=$((fail + 1))
        continue
    fi
    reached=$(engine_reached "$SRC/$c")
    if [ -n "$reached" ]; then
        echo "$reached" | while read -r r; do
            echo "layers: $SRC/$c, a client of the public API (ripples.h), reaches engine header $r"
        done
        fail=$((fail + 1))
    else
        pass=$((pass + 1))
    fi
done
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
