#!/bin/sh
# tools/deps.sh [--cluster] [--check] - installs the Debian packages ripples needs
# to build and test, skipping those already present (so it is quick and offline
# on a set-up machine).  --cluster adds munge and slurm-wlm, which tests/slurm.sh
# needs to run docs/sweeps.md's Slurm recipe on a one-node cluster (it prints
# "skipped" without them).  --check installs nothing: it names what is missing
# and exits 1 if anything is.
set -eu
PKGS="make gcc libc6-dev libgsl-dev libpng-dev zlib1g-dev clang libomp-dev libclang-rt-14-dev parallel pkgconf python3-numpy"
check=0
for a in "$@"; do
    case $a in
    --cluster) PKGS="$PKGS munge slurm-wlm" ;;
    --check) check=1 ;;
    *) echo "usage: sh tools/deps.sh [--cluster] [--check]" >&2; exit 2 ;;
    esac
done
missing=""
for p in $PKGS; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
if [ -z "$missing" ]; then
    echo "deps: all present ($PKGS)"
    exit 0
fi
if [ $check -eq 1 ]; then
    echo "deps: missing$missing (sh tools/deps.sh installs them)"
    exit 1
fi
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
echo "deps: installing$missing"
$SUDO apt-get update -qq
# the daemons of the cluster packages are started by tests/slurm.sh in a
# scratch folder, never as system services
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends $missing
