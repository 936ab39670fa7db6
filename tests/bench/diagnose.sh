#!/usr/bin/env bash
# hotbox diagnose end to end (issue 12, "Benchmark"): the 14-day, 16-sensor diagnosis of a
# recording with a concealed wheel flat (hotbox synth, default train M01 + T01, 4 wheelsets
# each, seed 20), the ROM and the sensor model already built (their build timed once,
# apart): wall time and peak memory, medians of RUNS runs. Not a test. Writes
# results/bench/diagnose.md.
#   tests/bench/diagnose.sh                    (LEVEL=coarse RUNS=3; WORK=dir keeps the data)
set -euo pipefail
cd "$(dirname "$0")/../.."
BUILD=${BUILD:-build}
RUNS=${RUNS:-3}
LEVEL=${LEVEL:-coarse}
case $BUILD in /*) HB=$BUILD/hotbox ;; *) HB=$(pwd)/$BUILD/hotbox ;; esac
cmake --build "$BUILD" -j"$(nproc)" --target hotbox >/dev/null
W=${WORK:-$(mktemp -d)}
mkdir -p "$W"
S=(--set "case.mesh_level=$LEVEL" --set "heat.cache_dir=${CACHE:-$W/cache}")
median() { sort -g | awk '{a[NR]=$1} END{print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }
now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN{printf "%.2f", b-a}'; }
if [ "${REPORT_ONLY:-0}" != 1 ]; then # REPORT_ONLY=1: rewrite the report from WORK's timings
t0=$(now)
"$HB" rom cases/default.ini "${S[@]}" --profile loads/profiles/service_day.csv --out "$W/rom" --quiet
t_rom=$(since "$t0")
REC=$W/wheel_flat.csv
[ -f "$REC" ] || "$HB" synth cases/default.ini "${S[@]}" --days 14 --seed 20 --quiet --out "$REC" \
  --effect "wheel_flat:at=T01:3,heat_w_300=30,onset_day=3"
t0=$(now)
"$HB" diagnose cases/default.ini "${S[@]}" --recordings "$REC" --out "$W/dg0" --quiet || [ $? -eq 4 ]
t_first=$(since "$t0")
rm -f "$W/wall.times" "$W/rss.mb"
for i in $(seq "$RUNS"); do
  /usr/bin/time -f "%e %M" -o "$W/time$i" "$HB" diagnose cases/default.ini "${S[@]}" \
    --recordings "$REC" --out "$W/dg$i" --quiet || [ $? -eq 4 ]
  # GNU time writes "Command exited with non-zero status 4" first when diagnose finds effects
  tail -1 "$W/time$i" | cut -d' ' -f1 >> "$W/wall.times"
  tail -1 "$W/time$i" | awk '{printf "%.0f\n", $2/1024}' >> "$W/rss.mb"
done
echo "$t_rom" > "$W/t_rom"; echo "$t_first" > "$W/t_first"
fi
t_rom=$(cat "$W/t_rom"); t_first=$(cat "$W/t_first")
wall=$(median < "$W/wall.times"); rss=$(median < "$W/rss.mb")
j="$W/dg1/diagnosis.json"
out=results/bench/diagnose.md
mkdir -p results/bench
# the hand-written notes between the markers survive a rerun
notes=""
[ -f "$out" ] && notes=$(sed -n '/^<!-- notes -->$/,/^<!-- end notes -->$/p' "$out")
{
  echo "# hotbox diagnose: benchmark"
  echo
  echo "Machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores; $(date -u +%Y-%m-%d)."
  echo "Command: \`tests/bench/diagnose.sh\` (LEVEL=$LEVEL RUNS=$RUNS), commit $(git rev-parse --short HEAD)."
  echo
  echo "## End to end: 16 sensors x 14 days (20160 samples each), a concealed wheel flat"
  echo
  echo "| step | seconds |"
  echo "|---|---|"
  echo "| ROM build or load (\`hotbox rom\`; with the dynamics tables when built) | $t_rom |"
  echo "| first diagnose (builds the sensor model when absent) | $t_first |"
  echo "| **diagnose, models stored: wall, median of $RUNS** | **$wall** ($(tr '\n' ' ' < "$W/wall.times")) |"
  echo "| of which read and model (run 1) | $(jq .timings_s.read_and_model "$j") |"
  echo "| of which calibration (run 1) | $(jq .timings_s.calibration "$j") |"
  echo "| of which diagnosis (run 1) | $(jq .timings_s.diagnosis "$j") |"
  echo
  echo "Goal: under 120 s with the ROM built. Peak memory (max RSS, median): $rss MB."
  echo "Diagnosis simulations (run 1): $(jq .diagnosis_simulations "$j") in $(jq .diagnosis_simulation_s "$j") s; candidates ranked: $(( $(jq '.rejected | length' "$j") + $(jq '.effects | length' "$j") ))."
  echo "Verdict: $(jq -r .verdict "$j"); $(jq -r '[.effects[] | "\(.id) at \(.target)"] | join(", ")' "$j")."
  if [ -n "$notes" ]; then echo; echo "$notes"; fi
} > "$out.tmp"
mv "$out.tmp" "$out"
echo "wrote $out"
