#!/usr/bin/env bash
# The proof of hotbox diagnose on concealed effects (issue 12, "The proof"): 14-day synthetic
# recordings of the default train (M01 motor, T01 trailer, 4 wheelsets: 16 sensors) on the
# coarse mesh, each with one candidate planted (seed 20), the two-effect dataset (a flat and
# the sun), the same seed without any effect (the concealment reference: an effect is
# concealed when its peak is below the sensor's day-to-day spread and the motor-trailer
# difference, validate_concealment), and five null seeds (8 sensors). Each goes through
# hotbox diagnose; the table of results/validation/diagnose.md is written from the
# diagnosis.json files. Not a ctest test: synthesising the 16 recordings takes about 90 min
# on 2 cores (they are kept in WORK and reused), the diagnoses about 25 min.
#   WORK=/tmp/proof tests/bench/diagnose_proof.sh      (SYNTH=0: diagnose only the recordings in WORK)
#   ONLY="gear_side_load null20" OUT=results/validation/diagnose_motor.md ...: those datasets
#   only, the table into OUT (default results/validation/diagnose.md)
set -euo pipefail
cd "$(dirname "$0")/../.."
BUILD=${BUILD:-build}
case $BUILD in /*) B=$BUILD ;; *) B=$(pwd)/$BUILD ;; esac
cmake --build "$B" -j"$(nproc)" --target hotbox validate_concealment >/dev/null
W=${WORK:-$(mktemp -d)}
CACHE=${CACHE:-$W/cache}
mkdir -p "$W"
S=(--set case.mesh_level=coarse --set "heat.cache_dir=$CACHE")
# name | synth options | the truth as written in the table
DATASETS=(
  "wheel_flat|--effect wheel_flat:at=T01:3,heat_w_300=30,onset_day=3"
  "gear_side_load|--effect gear_side_load:at=M01,friction_per_kn=0.001"
  "gear_side_load6|--effect gear_side_load:at=M01,friction_per_kn=0.0006"
  "lubricant_degradation2|--effect lubricant_degradation:at=T01:2:1,rate_pct_day=0.15,onset_day=2"
  "brake_heat|--effect brake_heat:at=T01:4,fraction=0.008"
  "solar_load|--effect solar_load:at=bearing2,peak_w=12"
  "sensor_lag20|--effect sensor_lag:at=M01:3:2,tau_s=20"
  "seal_friction|--effect seal_friction:at=T01:1:2,moment_nm_300=0.2"
  "airflow_shielding|--effect airflow_shielding:at=M01:bogie2,film_factor=0.985"
  "two_effects|--effect wheel_flat:at=T01:3,heat_w_300=30,onset_day=3;solar_load:at=bearing2,peak_w=12"
  "null20|"
  "null11|--train M01:motor:2,T01:trailer:2" "null12|--train M01:motor:2,T01:trailer:2"
  "null13|--train M01:motor:2,T01:trailer:2" "null14|--train M01:motor:2,T01:trailer:2"
  "null15|--train M01:motor:2,T01:trailer:2"
)
if [ -n "${ONLY:-}" ]; then
  keep=()
  for d in "${DATASETS[@]}"; do
    case " $ONLY " in *" ${d%%|*} "*) keep+=("$d") ;; esac
  done
  DATASETS=("${keep[@]}")
fi
for d in "${DATASETS[@]}"; do
  name=${d%%|*}; opt=${d#*|}
  seed=20; case $name in null1*) seed=${name#null} ;; esac
  [ -f "$W/$name.csv" ] && continue
  [ "${SYNTH:-1}" = 1 ] || continue # SYNTH=0: only the recordings already in WORK
  if [ -n "$opt" ] && [ "${opt%% *}" = --effect ]; then
    "$B/hotbox" synth cases/default.ini "${S[@]}" --days 14 --seed "$seed" --quiet \
      --out "$W/$name.csv" --effect "${opt#--effect }"
  else
    # shellcheck disable=SC2086
    "$B/hotbox" synth cases/default.ini "${S[@]}" --days 14 --seed "$seed" --quiet \
      --out "$W/$name.csv" $opt
  fi
done
for d in "${DATASETS[@]}"; do
  name=${d%%|*}
  [ -f "$W/$name.csv" ] || continue
  [ -f "$W/d_$name/diagnosis.json" ] && [ "$W/d_$name/diagnosis.json" -nt "$B/hotbox" ] && continue
  /usr/bin/time -f "%e" -o "$W/t_$name" "$B/hotbox" diagnose cases/default.ini "${S[@]}" \
    --recordings "$W/$name.csv" --out "$W/d_$name" > "$W/log_$name" 2>&1 || [ $? -eq 4 ]
done
# the airflow recording again with the best 22 candidates of the scan fitted (every one on the
# motor car): how its own candidates fare when fitted (findings)
if [ -z "${ONLY:-}" ] && [ -f "$W/airflow_shielding.csv" ] && ! { [ -f "$W/d_airflow_all/diagnosis.json" ] &&
  [ "$W/d_airflow_all/diagnosis.json" -nt "$B/hotbox" ]; }; then
  "$B/hotbox" diagnose cases/default.ini "${S[@]}" --recordings "$W/airflow_shielding.csv" \
    --max-fits 22 --out "$W/d_airflow_all" > "$W/log_airflow_all" 2>&1 || [ $? -eq 4 ]
fi
out=${OUT:-results/validation/diagnose.md}
mkdir -p results/validation
# the hand-written findings between the markers survive a rerun
findings=""
[ -f "$out" ] && findings=$(sed -n '/^<!-- findings -->$/,/^<!-- end findings -->$/p' "$out")
{
  echo "# hotbox diagnose: the proof on concealed effects"
  echo
  echo "Machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores; $(date -u +%Y-%m-%d); commit $(git rev-parse --short HEAD)."
  echo "Command: \`${ONLY:+ONLY=\"$ONLY\" OUT=$out }WORK=$W tests/bench/diagnose_proof.sh\` (recordings: \`hotbox synth cases/default.ini --set case.mesh_level=coarse --days 14 --seed 20 --effect ...\`; 7 days fitted, 7 held out)."
  echo
  if [ -n "$findings" ]; then echo "$findings"; echo; fi
  echo "Truth and acceptance: the planted effect must be accepted first, at its target, its parameter within ±30 % of the truth, and the held-out RMSE of its sensors (of hourly means, where it acts, against the model without it refitted alike) must fall by >= 30 %. Concealment against the same seed without the effect: peak |with - without| on the worst sensor against that sensor's sd of daily maxima and the motor-trailer difference."
  echo
  echo "| scenario | truth | concealed (peak / spread / type gap, K) | verdict | accepted effects (value ± se) | first effect's parameter vs truth | held-out RMSE of hourly means before → after, °C (fall); of the minute samples | run s |"
  echo "|---|---|---|---|---|---|---|---|"
  for d in "${DATASETS[@]}"; do
    name=${d%%|*}
    j="$W/d_$name/diagnosis.json"
    [ -f "$j" ] || continue
    truth=$(grep -m1 '^# truth_effects:' "$W/$name.csv" | sed 's/^# truth_effects: //' || true)
    [ -n "$truth" ] || truth="none (normal bearing scatter)"
    conc="-"
    if [ "$name" != null20 ] && [ "${name#null}" = "$name" ] && [ -f "$W/null20.csv" ]; then
      conc=$("$B/validate_concealment" "$W/null20.csv" "$W/$name.csv" |
        awk '{printf "%s %s: %.1f / %.1f / %.1f", ($2 ? "yes" : "NO"), $4, $6, $8, $10}')
    fi
    eff=$(jq -r '[.effects[] | "\(.id) at \(.target): " + ([.parameters | to_entries[] | "\(.key) \(.value.value | .*1000 | round / 1000) ± \(.value.std | .*1000 | round / 1000)"] | join(", "))] | join("; ")' "$j")
    [ -n "$eff" ] || eff="none"
    # the first effect's first parameter against the planted value of the same key
    rel=$(jq -r --arg t "$truth" '
      if (.effects | length) == 0 then "-" else
        .effects[0] as $e | ($e.parameters | to_entries[0]) as $p |
        ([$t | match($e.id + ":at=[^,;]*," + $p.key + "=([0-9.eE+-]+)") | .captures[0].string] | first) as $tv |
        if $tv == null then "\($e.id) not planted" else
          if $p.key == "film_factor" then
            # a film factor: judged on its departure from 1 (0.985 against 1 is not a 1.5 %
            # match); on part of a car type only the ratio to the other bogie or cars of the type is
            # identifiable, so the factor of the complement counts as its inverse
            ([$t | match("at=([^,;]*)") | .captures[0].string] | first) as $tt |
            (if $e.target == $tt then $p.value.value else 1 / $p.value.value end) as $v |
            "\(((1 - $v) / (1 - ($tv | tonumber)) * 100 - 100) | round) % (of 1 - factor\(if $e.target == $tt then "" else "; at the complement, its inverse" end))"
          else "\(($p.value.value / ($tv | tonumber) * 100 - 100) | round) %" end end end' "$j")
    held=$(jq -r 'if (.effects | length) == 0 then "-" else .effects[0] | "\(.rmse_before_c.held_out * 1000 | round / 1000) → \(.rmse_after_c.held_out * 1000 | round / 1000) (\((1 - .rmse_after_c.held_out / .rmse_before_c.held_out) * 100 | round) %); minute samples \(.rmse_before_c.held_out_samples * 1000 | round / 1000) → \(.rmse_after_c.held_out_samples * 1000 | round / 1000)" end' "$j")
    echo "| $name | \`$truth\` | $conc | $(jq -r .verdict "$j") | $eff | $rel | $held | $(tail -1 "$W/t_$name") |"
  done
  echo
  echo "Rejected alternatives per scenario (the first three by rank, with the test each failed):"
  echo
  for d in "${DATASETS[@]}"; do
    name=${d%%|*}
    j="$W/d_$name/diagnosis.json"
    [ -f "$j" ] || continue
    echo "- **$name**: $(jq -r '[.rejected[] | select(.failed | startswith("ranking") or startswith("signature") | not) | "\(.id) at \(.target) (\(.failed))"][0:3] | join("; ")' "$j")"
  done
  j="$W/d_airflow_all/diagnosis.json"
  if [ -z "${ONLY:-}" ] && [ -f "$j" ]; then
    echo
    echo "The airflow recording with \`--max-fits 22\` (every candidate on the motor car fitted), its airflow candidates: film factor (the type's installation factor refitted with it), ΔBIC, held-out RMSE of hourly means before → after, the test failed:"
    echo
    jq -r '[.effects[], .rejected[]] | .[] | select(.id == "airflow_shielding" and .parameters) | "- \(.target): \(.parameters.film_factor.value * 10000 | round / 10000) ± \(.parameters.film_factor.std * 10000 | round / 10000)\(if .type_installation_factor then " (type × \(.type_installation_factor.value * 10000 | round / 10000))" else "" end); ΔBIC \(.delta_bic * 10 | round / 10); \(.rmse_before_c.held_out * 1000 | round / 1000) → \(.rmse_after_c.held_out * 1000 | round / 1000) K; \(.failed // "accepted")"' "$j"
  fi
} > "$out.tmp"
mv "$out.tmp" "$out"
echo "wrote $out"
