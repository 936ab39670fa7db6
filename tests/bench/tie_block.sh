#!/usr/bin/env bash
# AMG's tie block (issue 14, src/fem/fem_tie.c): the bonded ABB (every pair of
# cases/abb_smoke.ini made bonded, as bench_abb does) solved with [solver] amg_tie_block =
# off | exact | auto, against CalculiX's ITERATIVE CHOLESKY on the same deck in the same run;
# and what auto costs where the block does not help (the gap-pair smoke case, the default
# coupled run). Writes results/bench/mesh-tie.md. Not a test: about 5 minutes on 2 cores.
# BUILD: build directory (default build); RUNS: repetitions (median; default 3);
# LEVELS: ABB levels of the bonded case (default coarse,medium).
set -euo pipefail
cd "$(dirname "$0")/../.."
S=$PWD
B=$(realpath "${BUILD:-build}")
RUNS=${RUNS:-3}
LEVELS=${LEVELS:-coarse,medium}
OUT=${OUT:-results/bench/mesh-tie.md}
mkdir -p "$(dirname "$OUT")"
cmake --build "$B" -j"$(nproc)" --target hotbox >/dev/null
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-$(nproc)}
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
median() { sort -g | awk '{a[NR] = $1} END {print a[int((NR + 1) / 2)]}'; }
wall() { /usr/bin/time -f %e -o "$W/t" "$@" >/dev/null 2>&1; cat "$W/t"; }

sed -e 's/^medium.*/kind = bonded/' -e '/^g_min_m/d' -e "s#^mesh =.*#mesh = $S/mesh/abb.ini#" \
  -e "s#^materials_dir.*#materials_dir = $S/materials#" -e 's/^name =.*/name = abb_bonded/' \
  cases/abb_smoke.ini >"$W/abb_bonded.ini"

# one configuration, RUNS times: "median_wall newton pcg tie_nodes" (counts of the last run)
solve_runs() {
  local out=$1
  shift
  : >"$W/walls"
  for _ in $(seq "$RUNS"); do wall "$B/hotbox" "$@" --out "$W/$out" --quiet >>"$W/walls"; done
  local js=$W/$out/summary.json
  echo "$(median <"$W/walls") $(jq .solver.iterations "$js") $(jq .solver.pcg_iterations "$js") $(jq .solver.amg_tie_nodes "$js")"
}

{
  echo "# AMG's tie block on bonded interfaces, against CalculiX"
  echo
  echo "Command: \`tests/bench/tie_block.sh\` (RUNS=$RUNS; medians of $RUNS runs, each its own process, wall time of the command)."
  echo "Commit $(git rev-parse --short HEAD); $(date -u +%Y-%m-%d)."
  echo
  echo "- machine: $(lscpu | awk -F: '/Model name/ {gsub(/^ +/, "", $2); print $2}'), $(nproc) cores online, load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
  echo "- hypre $(dpkg-query -W -f '${Version}' libhypre-dev 2>/dev/null), OMP_NUM_THREADS=$OMP_NUM_THREADS; ccx: CalculiX $(dpkg-query -W -f '${Version}' calculix-ccx 2>/dev/null), ITERATIVE CHOLESKY"
  echo
  echo "## 1. The bonded ABB (every pair bonded, h = 1e8 W/m²K), by amg_tie_block"
  echo
  echo "\`hotbox solve abb_bonded.ini --set case.mesh_level=L --set solver.amg_tie_block=M\`; ccx: \`hotbox export-ccx abb_bonded.ini --solver iterative-cholesky\`, then \`ccx -i abb_bonded\`"
  echo
  echo "| level | amg_tie_block | wall s | Newton steps | PCG iterations | tie block nodes | ccx s | ratio hotbox / ccx |"
  echo "|---|---|---|---|---|---|---|---|"
} >"$W/report.md"

for level in ${LEVELS//,/ }; do
  "$B/hotbox" export-ccx "$W/abb_bonded.ini" --set case.mesh_level=$level --solver iterative-cholesky \
    --out "$W/ccx_$level" >/dev/null
  : >"$W/cw"
  for _ in $(seq "$RUNS"); do
    (cd "$W/ccx_$level" && wall ccx -i abb_bonded) >>"$W/cw"
  done
  tc=$(median <"$W/cw")
  for mode in off exact auto; do
    read -r t nw pcg nodes < <(solve_runs "b_${level}_$mode" solve "$W/abb_bonded.ini" \
      --set case.mesh_level=$level --set solver.amg_tie_block=$mode)
    r=$(awk -v a="$t" -v b="$tc" 'BEGIN {printf "%.2f", a / b}')
    echo "| $level | $mode | $t | $nw | $pcg | $nodes | $tc | **$r** |" >>"$W/report.md"
  done
done

{
  echo
  echo "## 2. Where the block does not help: the gap-pair cases, by amg_tie_block"
  echo
  echo "| case | amg_tie_block | wall s | Newton steps | PCG iterations (last solve) | tie block nodes |"
  echo "|---|---|---|---|---|---|"
} >>"$W/report.md"
for mode in off exact auto; do
  read -r t nw pcg nodes < <(solve_runs "s_$mode" solve cases/abb_smoke.ini \
    --set case.mesh_level=medium --set solver.amg_tie_block=$mode)
  echo "| \`solve cases/abb_smoke.ini\`, medium | $mode | $t | $nw | $pcg | $nodes |" >>"$W/report.md"
done
"$B/hotbox" run cases/default.ini --out "$W/warm" --quiet >/dev/null 2>&1 # fills the caches
for mode in off exact auto; do
  read -r t nw pcg nodes < <(solve_runs "d_$mode" run cases/default.ini --set solver.amg_tie_block=$mode)
  echo "| \`run cases/default.ini\` (7 coupled solves) | $mode | $t | $nw | $pcg | $nodes |" >>"$W/report.md"
done
echo >>"$W/report.md"
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)" >>"$W/report.md"
mv "$W/report.md" "$OUT.tmp" && mv "$OUT.tmp" "$OUT"
echo "wrote $OUT"
