#!/usr/bin/env bash
# AMG-PCG against the direct path (issue 14, lever 2): BoomerAMG's strength threshold on the
# ABB, the block size series and the cost model's fitted constants, the ABB smoke case per
# level (growth exponents), the default coupled run by method. Writes
# results/bench/fem-amg.md. Not a test: about 15 minutes on 2 cores.
# BUILD: build directory (default build); RUNS: repetitions (median; default 3).
set -euo pipefail
cd "$(dirname "$0")/../.."
B=$(realpath "${BUILD:-build}")
RUNS=${RUNS:-3}
OUT=${OUT:-results/bench/fem-amg.md}
mkdir -p "$(dirname "$OUT")"
cmake --build "$B" -j"$(nproc)" --target hotbox bench_fem_steady bench_abb >/dev/null
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-$(nproc)}
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
median() { sort -g | awk '{a[NR] = $1} END {print a[int((NR + 1) / 2)]}'; }
wall() { /usr/bin/time -f %e -o "$W/t" "$@" >/dev/null 2>&1; cat "$W/t"; }

{
  echo "# AMG-PCG (hypre BoomerAMG) against the direct path (CHOLMOD)"
  echo
  echo "Command: \`tests/bench/fem_amg.sh\` (RUNS=$RUNS; medians of $RUNS runs, each in its own process)."
  echo "Commit $(git rev-parse --short HEAD); $(date -u +%Y-%m-%d)."
  echo
  echo "- machine: $(lscpu | awk -F: '/Model name/ {gsub(/^ +/, "", $2); print $2}'), $(nproc) cores online"
  echo "- hypre $(dpkg-query -W -f '${Version}' libhypre-dev 2>/dev/null), OMP_NUM_THREADS=$OMP_NUM_THREADS"
  echo
  echo "## 1. BoomerAMG's strength threshold on the coarse ABB smoke case"
  echo
  echo "\`hotbox solve cases/abb_smoke.ini --set case.mesh_level=coarse --set solver.method=amg --set solver.amg_threshold=X\`"
  echo
  echo "| threshold | Newton steps | PCG iterations | wall s |"
  echo "|---|---|---|---|"
} >"$W/report.md"

for th in 0.25 0.5 0.6 0.7 0.8; do
  t=$(wall "$B/hotbox" solve cases/abb_smoke.ini --set case.mesh_level=coarse --set solver.method=amg \
    --set solver.amg_threshold=$th --out "$W/s" --quiet)
  echo "| $th | $(jq .solver.iterations "$W/s/summary.json") | $(jq .solver.pcg_iterations "$W/s/summary.json") | $t |" >>"$W/report.md"
done

{
  echo
  echo "## 2. The block (flux in, film + radiation out), both paths, and the cost model"
  echo
  echo "\`build/bench_fem_steady --n N --runs $RUNS --ccx 0 --methods direct,amg --csv series.csv\` per size, then \`--fit series.csv\`."
  echo
  echo "| block | nodes | stored entries | direct s | amg s |"
  echo "|---|---|---|---|---|"
} >>"$W/report.md"
for n in 25,10,10 50,20,20 75,30,30 100,40,40; do
  : >"$W/one.csv"
  "$B/bench_fem_steady" --n $n --runs "$RUNS" --ccx 0 --methods direct,amg --csv "$W/one.csv" \
    --work "$W/blk" --out "$W/b.md" >/dev/null 2>&1
  cat "$W/one.csv" >>"$W/series.csv"
  awk -F, -v b="${n//,/x}" 'NR == 1 {n = $1; z = $2; d = $4} NR == 2 {print "| " b " | " n " | " z " | " d " | " $4 " |"}' \
    "$W/one.csv" >>"$W/report.md"
done
{
  echo
  echo "Least-squares fit (GSL) of these medians, the constants of \`fem_method_cost\` (src/fem/fem_steady.c):"
  echo
  "$B/bench_fem_steady" --fit "$W/series.csv"
  echo
  echo "## 3. The ABB smoke case per level (gap and bonded pairs), by method"
  echo
} >>"$W/report.md"
for m in direct amg; do
  "$B/bench_abb" --src "$PWD" --levels coarse,medium,fine --ccx-levels none --runs "$RUNS" \
    --method $m --work "$W/abb" --out "$W/abb_$m.md" >/dev/null 2>&1
  {
    echo "### method = $m"
    echo
    awk '/^\| level/ {on = 1} on && /^$/ {exit} on' "$W/abb_$m.md"
    grep '^growth exponent' "$W/abb_$m.md" || true
    echo
  } >>"$W/report.md"
done

{
  echo "## 4. The default coupled run (medium), by method"
  echo
  echo "\`hotbox run cases/default.ini --set solver.method=M\` (the dynamics and the ordering from the cache, as a repeated run finds them)"
  echo
  echo "| method | wall s (median) | FE s (last run) | coupling iterations | friction W |"
  echo "|---|---|---|---|---|"
} >>"$W/report.md"
"$B/hotbox" run cases/default.ini --out "$W/warm" --quiet >/dev/null 2>&1 # fills the caches
for m in direct amg auto; do
  ts=()
  for i in $(seq "$RUNS"); do ts+=("$(wall "$B/hotbox" run cases/default.ini --set solver.method=$m --out "$W/r_$m" --quiet)"); done
  s="$W/r_$m/summary.json"
  echo "| $m | $(printf '%s\n' "${ts[@]}" | median) | $(jq '.run_timings_s.fe_solves' "$s") | $(jq .coupling_iterations "$s") | $(jq .friction_power_w "$s") |" >>"$W/report.md"
done
{
  echo
  echo "### Further coupled solves: the constants X of fem_method_cost"
  echo
  echo "The same run stopped earlier (\`--set heat.tol_k=10\`, k1 coupling iterations) and to the end (k2); X = (FE s of k2 - FE s of k1) / ((k2 - k1) nnz): the cost per stored entry of each further solve (PCG with the factor or the hierarchy; the model's updates, the same on both paths, are in it)."
  echo
  echo "| method | k1 | FE s at k1 (median) | k2 | FE s at k2 (median) | nnz | X s |"
  echo "|---|---|---|---|---|---|---|"
} >>"$W/report.md"
for m in direct amg; do
  f2=(); f7=()
  for i in $(seq "$RUNS"); do
    "$B/hotbox" run cases/default.ini --set solver.method=$m --set heat.tol_k=10 --out "$W/x2" --quiet >/dev/null 2>&1
    f2+=("$(jq .run_timings_s.fe_solves "$W/x2/summary.json")")
    "$B/hotbox" run cases/default.ini --set solver.method=$m --out "$W/x7" --quiet >/dev/null 2>&1
    f7+=("$(jq .run_timings_s.fe_solves "$W/x7/summary.json")")
  done
  a=$(printf '%s\n' "${f2[@]}" | median); b=$(printf '%s\n' "${f7[@]}" | median)
  z=$(jq .solver.nnz_matrix "$W/x7/summary.json")
  k1=$(jq .coupling_iterations "$W/x2/summary.json"); k2=$(jq .coupling_iterations "$W/x7/summary.json")
  echo "| $m | $k1 | $a | $k2 | $b | $z | $(awk -v a="$a" -v b="$b" -v z="$z" -v k="$((k2 - k1))" 'BEGIN {printf "%.3g", (b - a) / (k * z)}') |" >>"$W/report.md"
done
mv "$W/report.md" "$OUT"
echo "wrote $OUT"
