#!/usr/bin/env bash
# hotbox compare end to end (issue 11, "Benchmark"): a 16-sensor, 30-day recording at 1-minute
# sampling (hotbox synth, default train M01 + T01, 4 wheelsets each) through
# `hotbox compare` (read, ROM load, calibration, analysis, outputs) with the ROM already
# built (its build timed once, apart): wall time and peak memory, medians of RUNS runs. Then
# the ROM against the full coupled transient on one service day (loads/profiles/service_day.csv,
# the same mesh): the speed-up, of the ROM (every node) and of the sensor model (the sensor).
# Not a test. Writes results/bench/compare.md.
#   tests/bench/compare.sh                     (LEVEL=coarse DAYS=30 RUNS=3 FULL=1)
set -euo pipefail
cd "$(dirname "$0")/../.."
BUILD=${BUILD:-build}
RUNS=${RUNS:-3}
LEVEL=${LEVEL:-coarse}
DAYS=${DAYS:-30}
FULL=${FULL:-1}
case $BUILD in /*) HB=$BUILD/hotbox ;; *) HB=$(pwd)/$BUILD/hotbox ;; esac
cmake --build "$BUILD" -j"$(nproc)" --target hotbox >/dev/null
W=${WORK:-$(mktemp -d)}
mkdir -p "$W"
S=(--set "case.mesh_level=$LEVEL" --set "heat.cache_dir=$W/cache")
median() { sort -g | awk '{a[NR]=$1} END{print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }
now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN{printf "%.2f", b-a}'; }
# the ROM's build (and the dynamics tables), timed once
t0=$(now)
"$HB" rom cases/default.ini "${S[@]}" --profile loads/profiles/service_day.csv --out "$W/rom" --quiet
t_build=$(since "$t0")
rom_sim=$(jq .simulate_s "$W/rom/summary.json")
rom_dim=$(jq .dim "$W/rom/summary.json")
# the recording
t0=$(now)
[ -f "$W/rec.csv" ] || "$HB" synth cases/default.ini "${S[@]}" --days "$DAYS" --seed 1 --out "$W/rec.csv" --quiet
t_synth=$(since "$t0")
# a first compare builds the sensor model (stored next to the ROM): part of the build, timed apart
t0=$(now)
"$HB" compare cases/default.ini "${S[@]}" --recordings "$W/rec.csv" --out "$W/cmp0" --quiet || [ $? -eq 4 ]
t_first=$(since "$t0")
for i in $(seq "$RUNS"); do
  /usr/bin/time -f "%e %M" -o "$W/time$i" "$HB" compare cases/default.ini "${S[@]}" \
    --recordings "$W/rec.csv" --out "$W/cmp$i" --quiet || [ $? -eq 4 ]
  cut -d' ' -f1 "$W/time$i" >> "$W/wall.times"
  awk '{printf "%.0f\n", $2/1024}' "$W/time$i" >> "$W/rss.mb"
done
wall=$(median < "$W/wall.times"); rss=$(median < "$W/rss.mb")
j="$W/cmp1/compare.json"
# the full transient over the same day
full="not run (FULL=0)"
if [ "$FULL" = 1 ]; then
  t0=$(now)
  "$HB" transient cases/default.ini "${S[@]}" --profile loads/profiles/service_day.csv --out "$W/full" --quiet
  full=$(since "$t0")
  "$HB" rom cases/default.ini "${S[@]}" --profile loads/profiles/service_day.csv --compare "$W/full/history.csv" --out "$W/romcmp" --quiet
fi
out=results/bench/compare.md
mkdir -p results/bench
{
  echo "# hotbox compare: benchmark"
  echo
  echo "Machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores; $(date -u +%Y-%m-%d)."
  echo "Command: \`tests/bench/compare.sh\` (LEVEL=$LEVEL DAYS=$DAYS RUNS=$RUNS), commit $(git rev-parse --short HEAD)."
  echo
  echo "## End to end: $(jq ".sensors | length" "$j") sensors x $(jq .days "$j" | xargs printf '%.1f') days ($(jq .samples "$j") samples each)"
  echo
  echo "| step | seconds |"
  echo "|---|---|"
  echo "| ROM build (once; with the dynamics tables) | $t_build |"
  echo "| first compare, building the sensor model (once) | $t_first |"
  echo "| synth of the recording (once) | $t_synth |"
  echo "| **compare, ROM loaded: wall, median of $RUNS** | **$wall** ($(tr '\n' ' ' < "$W/wall.times")) |"
  for k in read train_and_rom calibration analysis; do
    echo "| of which $k (run 1) | $(jq ".timings_s.$k" "$j" | xargs printf '%.2f') |"
  done
  echo
  echo "Peak memory (max RSS, median): $rss MB. ROM: $rom_dim vectors; the sensors on $(jq .rom.dim "$j") directions of the sensor model ($(jq .rom.sensor_model "$j"); within $(jq .rom.sensor_model_gap_start_k "$j" | xargs printf '%.3f') K of the ROM's sensor on day 1 at the start, $(jq .rom.sensor_model_gap_fitted_k "$j" | xargs printf '%.3f') K at the fit; tolerance $(jq .rom.sensor_model_tol_k "$j") K)."
  echo "$(jq .rom.simulations "$j") simulations, $(jq .rom.simulated_days "$j" | xargs printf '%.0f') simulated days in $(jq .rom.simulation_s "$j" | xargs printf '%.1f') s (summed over the two threads): $(jq '.rom.simulation_s / .rom.simulated_days' "$j" | xargs printf '%.3f') s per simulated day. Simulations per car type in the calibration:"
  echo "motor $(jq .calibration.motor.simulations "$j"), trailer $(jq .calibration.trailer.simulations "$j");"
  echo "mismatches found: $(jq '.mismatches | length' "$j") (null data)."
  echo
  echo "## ROM against the full transient, one service day ($LEVEL mesh)"
  echo
  echo "| model | seconds |"
  echo "|---|---|"
  echo "| full coupled transient (\`hotbox transient\`) | $full |"
  echo "| ROM (\`hotbox rom\`, loaded; every node) | $rom_sim |"
  echo "| sensor model (the sensor only; per simulated day in the compare above) | $(jq '.rom.simulation_s / .rom.simulated_days' "$j" | xargs printf '%.3f') |"
  if [ "$FULL" = 1 ]; then
    echo
    sday=$(jq '.rom.simulation_s / .rom.simulated_days' "$j")
    echo "Speed-up: the ROM $(awk -v a="$full" -v b="$rom_sim" 'BEGIN{printf "%.0f", a/b}')x (every node; largest |ROM - full| over the day at any node: $(jq .against_full.max_abs_error_k "$W/romcmp/summary.json" 2>/dev/null || echo n/a) K); the sensor model $(awk -v a="$full" -v b="$sday" 'BEGIN{printf "%.0f", a/b}')x (the sensor only)."
    echo "At the sensor nodes: |ROM - full| up to $(jq .against_full.max_abs_error_by_node_k.r3 "$W/romcmp/summary.json" | xargs printf '%.3f') K (r3), $(jq .against_full.max_abs_error_by_node_k.r13 "$W/romcmp/summary.json" | xargs printf '%.3f') K (r13); worst node $(jq -r .against_full.worst_node "$W/romcmp/summary.json") at t = $(jq .against_full.worst_at_s "$W/romcmp/summary.json") s."
  fi
} > "$out"
echo "wrote $out"
