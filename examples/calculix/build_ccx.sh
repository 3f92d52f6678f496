#!/usr/bin/env bash
# Builds CalculiX's solver ccx 2.20 from Debian's source package (calculix-ccx) with the
# breakage library linked in place of CalculiX's sample ABAQUS umat (src/umat.f), and prints
# the path of the binary. The library is linked dynamically: ccx finds libbreakage.so through
# LD_LIBRARY_PATH (run.sh sets it), so one built ccx serves every later build of the library.
#
#   bash examples/calculix/build_ccx.sh [CACHE_DIR]     (default ~/.cache/breakage/ccx)
#
# A ccx already in CACHE_DIR is reused. Needs root for apt-get: it installs dpkg-dev,
# gfortran and ccx's build dependencies (libspooles-dev, libarpack2-dev, liblapack-dev), and
# `apt-get source` needs a deb-src line in apt's sources. Where there is none, one is added
# for the suites of the machine's own deb lines (/etc/apt/sources.list.d/breakage-deb-src.sources).
# Exits with status 3 and says why when the source cannot be fetched.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
cache="${1:-${XDG_CACHE_HOME:-$HOME/.cache}/breakage/ccx}"
ccx="$cache/ccx_2.20"
if [ -x "$ccx" ]; then
  echo "$ccx"
  exit 0
fi
lib="$root/target/release/libbreakage.so"
if [ ! -f "$lib" ]; then
  echo "build_ccx: $lib is missing: cargo build --release -p breakage" >&2
  exit 1
fi
say() { echo "build_ccx: $*" >&2; }
export DEBIAN_FRONTEND=noninteractive
apt_quiet() { apt-get "$@" -qq >/dev/null 2>&1; }

say "installing dpkg-dev, gfortran and ccx's build dependencies"
if ! dpkg -s dpkg-dev gfortran libspooles-dev libarpack2-dev liblapack-dev >/dev/null 2>&1; then
  apt_quiet update || true
  apt_quiet install -y dpkg-dev gfortran libspooles-dev libarpack2-dev liblapack-dev || {
    say "SKIP: cannot install the build dependencies with apt-get"
    exit 3
  }
fi

# apt-get source needs a deb-src line.
if ! apt-get source --print-uris -qq calculix-ccx >/dev/null 2>&1; then
  src=/etc/apt/sources.list.d/breakage-deb-src.sources
  say "no deb-src line for calculix-ccx: adding $src"
  if [ -f /etc/apt/sources.list.d/debian.sources ]; then
    # The machine's own deb stanzas, as deb-src.
    sed -e 's/^Types: deb$/Types: deb-src/' /etc/apt/sources.list.d/debian.sources > "$src"
  elif [ -f /etc/apt/sources.list ]; then
    grep '^deb ' /etc/apt/sources.list | sed 's/^deb /deb-src /' \
      > /etc/apt/sources.list.d/breakage-deb-src.list
  fi
  apt_quiet update || true
  if ! apt-get source --print-uris -qq calculix-ccx >/dev/null 2>&1; then
    say "SKIP: apt-get cannot fetch the source package calculix-ccx (no deb-src line works)"
    exit 3
  fi
fi

work="$cache/src"
rm -rf "$work"
mkdir -p "$work"
say "fetching the source package into $work"
(cd "$work" && apt-get source -qq calculix-ccx >"$work/source.log" 2>&1) || {
  say "SKIP: apt-get source calculix-ccx failed (see $work/source.log)"
  exit 3
}
s=$(ls -d "$work"/calculix-ccx-*/ccx_*/src | head -n 1)
# The sample ABAQUS umat gives way to the library's umat_ (same symbol, same argument list).
printf '      subroutine umat_sample_removed\n      end\n' > "$s/umat.f"
say "compiling ccx in $s (a few minutes)"
make -C "$s" -j"$(nproc)" \
  CFLAGS='-O2 -I/usr/include/spooles -DARCH="Linux" -DSPOOLES -DARPACK -DMATRIXSTORAGE -DUSE_MT=1' \
  FFLAGS='-O2 -fallow-argument-mismatch -w' \
  LIBS="-lspooles -lpthread -larpack -llapack -lblas -lm -lc -L$root/target/release -lbreakage" \
  >"$work/build.log" 2>&1 || {
  say "the build failed; the end of $work/build.log:"
  tail -n 20 "$work/build.log" >&2
  exit 1
}
cp "$s/ccx_2.20" "$ccx"
say "built $ccx"
echo "$ccx"
