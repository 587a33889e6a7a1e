#!/usr/bin/env bash
# Reproduces the specimen convergence study (paper Tables 1-3) for both loads, with and without
# the surface correction, single critical stretch as the paper calibrated. Results under
# docs/results/convergence/. Takes about an hour on a 2-core machine.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release
for load in tension compression; do
  for sc in on off; do
    ./target/release/icepd convergence --load "$load" --single-stretch --surface-correction "$sc" \
      --out "runs/convergence/$load-sc-$sc" --overwrite
    mkdir -p "docs/results/convergence/$load-sc-$sc"
    cp "runs/convergence/$load-sc-$sc/convergence.csv" "runs/convergence/$load-sc-$sc/convergence.md" \
      "docs/results/convergence/$load-sc-$sc/"
  done
done
