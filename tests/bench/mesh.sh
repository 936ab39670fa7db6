#!/usr/bin/env bash
# ABB mesh benchmark (issue: ABB mesh): generation and smoke-case solve per level, and the
# bonded smoke case against CalculiX. Writes results/bench/mesh.md. Not a test: minutes.
set -euo pipefail
cd "$(dirname "$0")/../.."
mkdir -p results/bench
BUILD=${BUILD:-build}
cmake --build "$BUILD" -j"$(nproc)" --target bench_abb
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-$(nproc)}
"$BUILD"/bench_abb --src "$PWD" --levels "${BENCH_LEVELS:-coarse,medium,fine}" \
  --ccx-levels "${BENCH_CCX_LEVELS:-coarse,medium}" --runs "${BENCH_RUNS:-3}" \
  --spooles-runs "${BENCH_SPOOLES_RUNS:-1}" --out results/bench/mesh.md
