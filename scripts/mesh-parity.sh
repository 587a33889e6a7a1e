#!/usr/bin/env bash
# The demo's bow as its analytic surface and as its exported STL mesh (`icepd export-stl`,
# `kind = "mesh"`), each run at four track offsets of a millimetre or two: the spread that
# rounding-level changes give a short fracture run, against which the mesh's difference is read.
#
#   scripts/mesh-parity.sh OUT        # 8 demo runs, 1 thread each, two at a time (~15 min here)
#
# Finished runs in OUT are kept; the table is printed at the end.
set -euo pipefail
OUT=${1:?output folder}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
cd "$ROOT"
cargo build --release --quiet
B=$ROOT/target/release/icepd
DEMO=$ROOT/scenarios/demo.toml
mkdir -p "$OUT"
cd "$OUT"
[ -f bow.stl ] || "$B" export-stl --out bow.stl
python3 - "$DEMO" <<'PY'
import sys
s = open(sys.argv[1]).read()
i = s.index('[structure.shape]')
j = s.index('\n[', i + 1)
shape = '[structure.shape]\nkind = "mesh"\nfile = "bow.stl"\nwaterline_entrance_m = 8.0\n'
open('demo-mesh.toml', 'w').write(s[:i] + shape + s[j + 1:])
PY
for off in 0.0 0.001 0.002 -0.001; do
  if [ ! -f "analytic-y$off/summary.json" ]; then
    "$B" --threads 1 run "$DEMO" --out "analytic-y$off" --set structure.track_offset_m=$off > "analytic-y$off.log" 2>&1 &
  fi
  if [ ! -f "mesh-y$off/summary.json" ]; then
    "$B" --threads 1 run demo-mesh.toml --out "mesh-y$off" --set structure.track_offset_m=$off > "mesh-y$off.log" 2>&1 &
  fi
  wait
done
python3 - <<'PY'
import json
import statistics as st
rows = {}
for kind in ['analytic', 'mesh']:
    for off in ['0.0', '0.001', '0.002', '-0.001']:
        s = json.load(open(f'{kind}-y{off}/summary.json'))
        rows.setdefault(kind, []).append(s)
        print(f"{kind:8} offset {off:>6} m: mean {s['mean_resistance_n'] / 1e3:6.2f} kN, "
              f"max {s['max_resistance_n'] / 1e3:7.2f} kN, mean vertical {s['mean_vertical_n'] / 1e3:6.2f} kN, "
              f"broken {s['broken_bonds']:6d}, fragments {s['fragments']:4d}")
for kind, ss in rows.items():
    m = [s['mean_resistance_n'] / 1e3 for s in ss]
    x = [s['max_resistance_n'] / 1e3 for s in ss]
    print(f"{kind:8}: mean {st.mean(m):.2f} ± {st.stdev(m):.2f} kN (sd of 4), max {st.mean(x):.1f} ± {st.stdev(x):.1f} kN")
PY
