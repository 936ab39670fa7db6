#!/usr/bin/env bash
# OBJ import benchmark (issue 14, lever 4): import time per million cells of blocks and of
# the ABB mesh at its three levels. Writes results/bench/mesh-import.md. Not a test: a few
# minutes, about 3 GB of memory at the largest block.
set -euo pipefail
cd "$(dirname "$0")/../.."
mkdir -p results/bench
BUILD=${BUILD:-build}
cmake --build "$BUILD" -j"$(nproc)" --target bench_import
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-$(nproc)}
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
"$BUILD"/bench_import --runs "${BENCH_RUNS:-3}" --work "$W" --out results/bench/mesh-import.md
