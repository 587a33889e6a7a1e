#!/usr/bin/env bash
# Rewrites the tables and plots of the committed studies under docs/results/ from their cases'
# files (summary.json, ice_load.csv), with the current build: sweep.csv, sweep.md, fit.csv,
# spread.csv and plots/. Runs no case (`icepd sweep --tables-only`); `--accept-stale` takes
# cases of another physics revision as they are. The `--set`s are those the cases ran with
# (sweep.md's "Every case").
#
#   scripts/retabulate.sh [STUDY…]     # default: every study below
#
# Two studies share a case held elsewhere, with the same physics; a copy is put in place for
# the tabulation and removed after: the both-held reading of Case II at the paper's resolution
# takes its 1.8 GPa case from s0t-held/, and Case I at the paper's resolution takes its 1.8 GPa
# case from the paper-5.1 run (which wrote VTK frames, an output-only difference).
# Superseded folders (thickness-7e10c20/, speed-paper-resolution/) keep their tables as written.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
B=target/release/icepd
R=docs/results
S2=$R/case2-paper-resolution

declare -A SWEEP SETS
SWEEP[thickness]=paper-5.2-thickness;                      SETS[thickness]="run.vtk=true"
SWEEP[thickness-coarse]=paper-5.2-thickness;               SETS[thickness-coarse]="ice.layers=2"
SWEEP[thickness-full-model]=icepd-5.2-thickness
SWEEP[speed]=paper-5.3-speed;                              SETS[speed]="ice.layers=2"
SWEEP[speed-paper-resolution-after-fix]=paper-5.3-speed;   SETS[speed-paper-resolution-after-fix]="run.vtk=true"
SWEEP[speed-full-model]=icepd-5.3-speed
SWEEP[case1-modulus]=paper-5.4-case1-modulus;              SETS[case1-modulus]="ice.layers=2"
SWEEP[case1-paper-resolution]=paper-5.4-case1-modulus
SWEEP[case2-modulus-fixed-strength]=paper-5.4-case2-modulus-fixed-strength; SETS[case2-modulus-fixed-strength]="ice.layers=2"
SWEEP[case2-both-strengths]=paper-5.4-case2-both-strengths; SETS[case2-both-strengths]="ice.layers=2"
SWEEP[case2-paper-resolution/s0t-held]=paper-5.4-case2-modulus-fixed-strength
SWEEP[case2-paper-resolution/both-held]=paper-5.4-case2-both-strengths
SWEEP[case3-compressive-strength]=paper-5.4-case3-compressive-strength; SETS[case3-compressive-strength]="ice.layers=2"
SWEEP[case3-paper-resolution]=paper-5.4-case3-compressive-strength
SWEEP[case3-one-stretch-coarse]=paper-5.4-case3-one-stretch;          SETS[case3-one-stretch-coarse]="ice.layers=2"
SWEEP[case3-one-stretch-paper-resolution]=paper-5.4-case3-one-stretch
SWEEP[scatter-track-offset]=icepd-scatter-track-offset

studies=("$@")
if [ ${#studies[@]} -eq 0 ]; then
  mapfile -t studies < <(printf '%s\n' "${!SWEEP[@]}" | sort)
fi

declare -A SHARED_FROM SHARED_TO
SHARED_FROM[case2-paper-resolution/both-held]=$S2/s0t-held/cases/youngs_modulus_pa=1.8e9
SHARED_TO[case2-paper-resolution/both-held]=$S2/both-held/cases/youngs_modulus_pa=1.8e9
SHARED_FROM[case1-paper-resolution]=$R/paper-5.1
SHARED_TO[case1-paper-resolution]=$R/case1-paper-resolution/cases/youngs_modulus_pa=1.8e9
copied=
cleanup() { if [ -n "${copied:-}" ]; then rm -rf "$copied"; fi; copied=; }
trap cleanup EXIT

for study in "${studies[@]}"; do
  sweep=${SWEEP[$study]:-}
  if [ -z "$sweep" ]; then
    echo "retabulate: unknown study '$study'; studies: ${!SWEEP[*]}" >&2
    exit 2
  fi
  dir=$R/$study
  to=${SHARED_TO[$study]:-}
  if [ -n "$to" ] && [ ! -e "$to" ]; then
    cp -r "${SHARED_FROM[$study]}" "$to"
    copied=$to
  fi
  args=()
  for s in ${SETS[$study]:-}; do args+=(--set "$s"); done
  echo "== $study ${args[*]}"
  "$B" sweep "sweeps/$sweep.toml" --out "$dir" --tables-only --accept-stale "${args[@]}"
  cleanup
done
