#!/bin/bash
# tests/install.sh BUILD - `make install` into a scratch DESTDIR, then the
# installed tree used as a user would: examples/client.c built with
# `pkg-config --cflags --libs ripples` (PKG_CONFIG_PATH into the DESTDIR),
# shared and static, ending on the checksum of the installed `ripples run`
# with the same keys; the man page lists every key; the shared library
# exports the API's symbols and no other.
set -u
build=${1:-build}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
HERE="$ROOT/tests"
. "$HERE/lib.sh"
if [ -n "${RIPPLES_SANITIZED:-}" ]; then  # the sanitizer builds make no library
    echo "skipped: sanitized build"
    echo "0 passed, 0 failed"
    exit 0
fi
BUILD_ABS=$(cd "$ROOT" && realpath "$build")
in_scratch_dir
D="$T/root"
PREFIX=/opt/ripples
VERSION=$(sed -n 's/^#define RIPPLES_VERSION "\(.*\)"/\1/p' "$ROOT/src/base/version.h")
if make -s -C "$ROOT" BUILD="$build" PREFIX=$PREFIX DESTDIR="$D" install >install.log 2>&1; then
    ok make_install
else
    bad make_install "$(cat install.log)"
fi
for f in bin/ripples lib/libripples.a lib/libripples.so lib/libripples.so.0 include/ripples.h \
         lib/pkgconfig/ripples.pc share/man/man1/ripples.1; do
    [ -e "$D$PREFIX/$f" ] || bad "installed_$f"
done
[ -e "$D$PREFIX/lib/libripples.so.0" ] && ok installed_files
export PKG_CONFIG_PATH="$D$PREFIX/lib/pkgconfig"
# --define-prefix: the prefix from where the .pc file lies, i.e. inside DESTDIR
PC="pkg-config --define-prefix"
flags=$($PC --cflags --libs ripples 2>&1)
echo "$flags" | grep -q -- "-I$D$PREFIX/include" && echo "$flags" | grep -q -- '-lripples' &&
    ok pkg_config_flags || bad pkg_config_flags "$flags"
# shellcheck disable=SC2046
if cc -std=c11 -Wall -Wextra -o client "$ROOT/examples/client.c" $($PC --cflags --libs ripples) \
        2>cc.log; then ok client_builds_shared; else bad client_builds_shared "$(cat cc.log)"; fi
# shellcheck disable=SC2046
if cc -std=c11 -o client_static "$ROOT/examples/client.c" $($PC --cflags ripples) \
        "$D$PREFIX/lib/libripples.a" $($PC --static --libs ripples | sed 's/-lripples//') 2>cc2.log
then ok client_builds_static; else bad client_builds_static "$(cat cc2.log)"; fi
export OMP_WAIT_POLICY=passive
"$D$PREFIX/bin/ripples" run --model sca --size 100x60 --iters 1e6 --seed 7 --frames 0 \
    --quiet --out cli
want=$(awk '$1 == "checksum" {print $3}' cli/summary.ini)
got=$(LD_LIBRARY_PATH="$D$PREFIX/lib" ./client 2>/dev/null | awk '/^checksum/ {print $2}')
gots=$(./client_static 2>/dev/null | awk '/^checksum/ {print $2}')
[ -n "$want" ] && [ "$want" = "$got" ] && ok client_shared_same_checksum ||
    bad client_shared_same_checksum "cli $want, client $got"
[ -n "$want" ] && [ "$want" = "$gots" ] && ok client_static_same_checksum ||
    bad client_static_same_checksum "cli $want, static client $gots"
LD_LIBRARY_PATH="$D$PREFIX/lib" ldd ./client | grep -q "$D$PREFIX/lib/libripples.so.0" &&
    ok client_uses_soname || bad client_uses_soname "$(ldd ./client)"
other=$(nm -D --defined-only "$D$PREFIX/lib/libripples.so" | awk '{print $3}' | grep -v '^ripples_')
[ -z "$other" ] && ok only_api_exported || bad only_api_exported "$other"
other=$(nm -g --defined-only "$D$PREFIX/lib/libripples.a" | awk 'NF == 3 {print $3}' | grep -v '^ripples_')
[ -z "$other" ] && ok static_only_api_global || bad static_only_api_global "$other"
# the Python module of the installed tree finds the installed library
PY=$(numpy_python)
if [ -n "$PY" ]; then
    gotp=$(env -u RIPPLES_LIB PYTHONPATH="$D$PREFIX/lib/python3/dist-packages" "$PY" -c '
import os, ripples
s = ripples.Sim(model="sca", size=(100, 60), iters=1e6, seed=7)
s.advance(1e6)
print(os.path.realpath(ripples._L._name), s.checksum)' 2>&1)
    echo "$gotp" | grep -q "^$D$PREFIX/lib/libripples.so.$VERSION $want\$" &&
        ok python_from_installed_tree || bad python_from_installed_tree "$gotp (want $want)"
fi
missing=""
for k in $("$D$PREFIX/bin/ripples" run --help | awk '/^KEY/ {on = 1; next} on && NF == 0 {exit} on && /^[^ ]/ {print $1}'); do
    grep -q "^\\\\fB$k\\\\fR = " "$D$PREFIX/share/man/man1/ripples.1" || missing="$missing $k"
done
[ -z "$missing" ] && grep -q '^\.SH KEYS' "$D$PREFIX/share/man/man1/ripples.1" &&
    ok man_page_lists_keys || bad man_page_lists_keys "missing:$missing"
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
