#!/usr/bin/env bash
# Steady FE benchmark (issue: foundation): hotbox vs CalculiX on a 100x40x40 block.
# Writes results/bench/fem-steady.md. Not a test: takes a few minutes.
set -euo pipefail
cd "$(dirname "$0")/../.."
mkdir -p results/bench
BUILD=${BUILD:-build}
cmake --build "$BUILD" -j"$(nproc)" --target bench_fem_steady
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-$(nproc)}
"$BUILD"/bench_fem_steady --n "${BENCH_N:-100,40,40}" --runs "${BENCH_RUNS:-3}" --spooles-runs "${BENCH_SPOOLES_RUNS:-1}" \
  --out results/bench/fem-steady.md
