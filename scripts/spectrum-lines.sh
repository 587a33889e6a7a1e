#!/usr/bin/env bash
# The lattice line in the ice load's spectrum: for every case of the committed speed studies
# (the paper's resolution, dx = 0.125 m, and the coarse pass, dx = 0.25 m) and of the thickness
# study at 3 kn (4 layers, so dx = h/4 = 0.125, 0.1875 and 0.25 m), the vertical load's
# PSD (`icepd spectrum --segment-s 4`, 0.25 Hz resolution) at the frequency v/dx at which the bow
# advances one lattice spacing and at twice it (the largest bin within ±0.5 Hz, over the median
# of 3 Hz – 3 v/dx), and the largest line of that band.
#
#   scripts/spectrum-lines.sh     # prints a Markdown table
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
B=$PWD/target/release/icepd
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# line HISTORY SPEED_KN DX_M LABEL: one table row for the vertical load of HISTORY.
line() {
  local csv=$tmp/psd.csv
  rm -f "$csv"
  "$B" spectrum "$1" --column fz_n --segment-s 4 --csv "$csv" > /dev/null 2>&1
  python3 - "$csv" "$2" "$3" "$4" <<'PY'
import sys
path, kn, dx, label = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
v = kn * 1852 / 3600
rows = [tuple(map(float, l.split(","))) for l in open(path).read().splitlines()[1:]]
band = [r for r in rows if 3.0 <= r[0] <= 3 * v / dx]
f, p = max(band, key=lambda r: r[1])
median = sorted(r[1] for r in band)[len(band) // 2]
def near(f0):
    return max(r[1] for r in rows if abs(r[0] - f0) <= 0.5) / median
print(f"| {label} | {dx:g} | {kn:g} | {v / dx:.2f} | {near(v / dx):.1f} | {near(2 * v / dx):.1f} | {f:.2f} | {p / median:.1f} |")
PY
}

echo "| study | dx (m) | speed (kn) | v/dx (Hz) | PSD at v/dx / median | at 2 v/dx / median | largest line, 3 Hz – 3 v/dx (Hz) | its PSD / median |"
echo "|---|---|---|---|---|---|---|---|"
for study in speed-paper-resolution-after-fix:0.125 speed:0.25; do
  name=${study%%:*}
  for kn in 3 4 5 6 7 8; do
    line "docs/results/$name/cases/speed_kn=$kn/ice_load.csv" "$kn" "${study##*:}" "$name"
  done
done
for h in 0.5 0.75 1; do
  line "docs/results/thickness/cases/thickness_m=$h/ice_load.csv" 3 \
    "$(python3 -c "print($h / 4)")" "thickness, $h m"
done
