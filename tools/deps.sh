#!/bin/sh
# tools/deps.sh - installs the Debian packages ripples needs to build and test,
# skipping those already present (so it is quick and offline on a set-up machine).
set -eu
PKGS="make gcc libc6-dev libgsl-dev libpng-dev zlib1g-dev clang libomp-dev libclang-rt-14-dev parallel pkgconf python3-numpy"
missing=""
for p in $PKGS; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
if [ -z "$missing" ]; then
    echo "deps: all present ($PKGS)"
    exit 0
fi
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
echo "deps: installing$missing"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends $missing
