#!/usr/bin/env bash
# The breakage UMAT inside CalculiX: builds ccx from Debian's source with the library linked
# in (build_ccx.sh, cached), runs the two decks of this folder (a C3D8 oedometer and a CPE4
# plane-strain one) and compares each with the point driver on the same path
# (oedometer_point.toml) through compare.py. Where the source cannot be fetched it says so
# and exits 0 without comparing.
#
#   bash examples/calculix/run.sh        (outputs in target/calculix/)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
cd "$root"
cargo build --release -q -p breakage -p breakage-driver
rc=0
ccx="$(bash "$here/build_ccx.sh")" || rc=$?
if [ "$rc" -eq 3 ]; then
  echo "calculix: SKIPPED: CalculiX could not be built here (see the message above)"
  exit 0
elif [ "$rc" -ne 0 ]; then
  exit "$rc"
fi
out="$root/target/calculix"
rm -rf "$out"
mkdir -p "$out"
target/release/breakage point "$here/oedometer_point.toml" --no-plots --out "$out/point" >/dev/null
export LD_LIBRARY_PATH="$root/target/release${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
for case in "oedometer_c3d8 z" "plane_strain_cpe4 y"; do
  set -- $case
  cp "$here/$1.inp" "$out/"
  (cd "$out" && "$ccx" -i "$1" >"$1.log" 2>&1) || {
    echo "calculix: ccx failed on $1.inp; the end of $out/$1.log:"
    tail -n 20 "$out/$1.log"
    exit 1
  }
  echo "calculix: $1.inp"
  python3 "$here/compare.py" "$out/$1.dat" "$out/point/point.csv" "$2"
done
