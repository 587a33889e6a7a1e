#!/usr/bin/env bash
# Code-to-code cross-check against LAMMPS: one icepd scenario run by icepd and by LAMMPS'
# pair peri/pmb with the physics both have, then the two load histories compared.
#
#   scripts/lammps-crosscheck.sh SCENARIO OUT [RANKS_AND_THREADS [icepd run options, e.g. --set K=V]]
#
# e.g. docs/results/diagnostics/lammps-cylinder/cyl-lammps.toml (~15 s icepd, ~7 min LAMMPS on
# one core). The scenario must keep to that physics (scripts/lammps_from_icepd.py checks it and
# says what to set). Writes OUT/icepd (the icepd run), OUT/lammps (input, data, log,
# ice_load.csv), OUT/compare.md and OUT/resistance.svg. Needs `lmp` and `mpirun` (Debian:
# apt-get install -y lammps).
set -euo pipefail
scenario=${1:?usage: scripts/lammps-crosscheck.sh SCENARIO OUT [RANKS_AND_THREADS]}
out=${2:?usage: scripts/lammps-crosscheck.sh SCENARIO OUT [RANKS_AND_THREADS]}
np=${3:-1}
shift $(( $# < 3 ? $# : 3 ))
here=$(cd "$(dirname "$0")/.." && pwd)
command -v lmp >/dev/null || { echo "lmp not found: apt-get install -y lammps" >&2; exit 2; }
[ -e "$out" ] && { echo "$out exists; give a new folder" >&2; exit 2; }
mkdir -p "$out"
cargo build --release --quiet --manifest-path "$here/Cargo.toml"
/usr/bin/time -v "$here/target/release/icepd" run "$scenario" --out "$out/icepd" --threads "$np" \
    --set run.vtk=true "$@" > "$out/icepd.log" 2>&1
python3 "$here/scripts/lammps_from_icepd.py" "$out/icepd" --out "$out/lammps" | tee "$out/lammps-setup.txt"
(cd "$out/lammps" && /usr/bin/time -v mpirun --allow-run-as-root -np "$np" lmp -in icepd.in \
    -log log.lammps > out.txt 2> time.txt)
python3 "$here/scripts/lammps_compare.py" "$out/icepd/ice_load.csv" "$out/lammps/ice_load.csv" \
    "$out/resistance.svg" | tee "$out/compare.md"
for side in icepd lammps; do
    f=$out/icepd.log; [ $side = lammps ] && f=$out/lammps/time.txt
    echo "$side wall: $(grep -m1 'Elapsed (wall clock)' "$f" | awk '{print $NF}')" | tee -a "$out/compare.md"
done
