#!/usr/bin/env bash
# The paper's five parameter studies (Sections 5.2-5.4) at a coarse resolution: 2 particles
# through the ice thickness instead of 4 (`--set ice.layers=2`: dx = 0.25 m for 0.5 m ice,
# 24,000 particles), so that all of them run in about an hour on 2 cores. Results go to
# OUT/<study>/ (default docs/results), each with sweep.csv, sweep.md, fit.csv, plots/ and the
# cases' summary.json and ice_load.csv. Rerunning finishes only the missing cases.
#
#   scripts/sweeps-coarse.sh [OUT] [JOBS]
#
# Cases of the modulus and strength studies run in two passes (a spread of values first, the
# rest after), so every study has points early if the run is stopped.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-docs/results}
JOBS=${2:-2}
cargo build --release --quiet
B=target/release/icepd
run() {
  local file=$1 study=$2; shift 2
  local args=()
  for c in "$@"; do args+=(--case "$c"); done
  "$B" sweep "sweeps/$file" --set ice.layers=2 --out "$OUT/$study" --jobs "$JOBS" "${args[@]}"
}
run paper-5.3-speed.toml speed
run paper-5.2-thickness.toml thickness-coarse
run paper-5.4-case3-compressive-strength.toml case3-compressive-strength \
  compressive_strength_pa=4e6 compressive_strength_pa=5e6 compressive_strength_pa=6e6
run paper-5.4-case2-modulus-fixed-strength.toml case2-modulus-fixed-strength \
  youngs_modulus_pa=1.8e9 youngs_modulus_pa=2.4e9 youngs_modulus_pa=3e9
run paper-5.4-case1-modulus.toml case1-modulus \
  youngs_modulus_pa=1.8e9 youngs_modulus_pa=2.4e9 youngs_modulus_pa=3e9
run paper-5.4-case3-compressive-strength.toml case3-compressive-strength
run paper-5.4-case2-modulus-fixed-strength.toml case2-modulus-fixed-strength
run paper-5.4-case1-modulus.toml case1-modulus
run paper-5.4-case2-both-strengths.toml case2-both-strengths
run paper-5.4-case3-one-stretch.toml case3-one-stretch-coarse
