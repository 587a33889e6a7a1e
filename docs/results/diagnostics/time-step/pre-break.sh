#!/bin/sh
# Before the ice first breaks a run is deterministic, so its load must converge with the time
# step. Runs ../cyl-0.5.toml for 0.3 s at 0.8 / 0.4 / 0.2 / 0.1 of the stable step with
# run.load_every = 20 / 40 / 80 / 160, so that every ice_load.csv row averages the load over
# the same 0.91 ms, and prints the rows side by side from first contact to 0.19 s.
#
#   docs/results/diagnostics/time-step/pre-break.sh OUT_DIR [ICEPD]
set -e
out=${1:?usage: pre-break.sh OUT_DIR [ICEPD]}
icepd=${2:-target/release/icepd}
here=$(dirname "$0")
mkdir -p "$out"
for p in "0.8 20" "0.4 40" "0.2 80" "0.1 160"; do
  set -- $p
  "$icepd" run "$here/../cyl-0.5.toml" --out "$out/safety-$1" --set run.safety=$1 \
    --set run.load_every=$2 --set run.vtk=false --set run.images=false \
    --set run.duration_s=0.3 --threads 1 > "$out/safety-$1.log" 2>&1 &
done
wait
python3 - "$out" <<'PY'
import csv, sys
out = sys.argv[1]
safeties = ["0.8", "0.4", "0.2", "0.1"]
rows = {s: list(csv.DictReader(open(f"{out}/safety-{s}/ice_load.csv"))) for s in safeties}
print("| t (s) | " + " | ".join(f"resistance at {s} (kN) (broken bonds)" for s in safeties) + " |")
print("|---" * (len(safeties) + 1) + "|")
for i, r in enumerate(rows["0.8"]):
    t = float(r["t_s"])
    if 0.169 < t < 0.19:
        assert all(abs(float(rows[s][i]["t_s"]) - t) < 1e-9 for s in safeties), "rows not matched"
        cells = [f"{-float(rows[s][i]['fx_n']) / 1e3:.2f} ({rows[s][i]['broken_bonds']})" for s in safeties]
        print(f"| {t:.5f} | " + " | ".join(cells) + " |")
PY
