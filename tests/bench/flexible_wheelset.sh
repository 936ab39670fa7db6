#!/usr/bin/env bash
# Flexible vs rigid wheelset (issue 16) beside seed 002's Figs 12-16: `hotbox dynamics` on
# cases/dynamics.ini (300 km/h, China ballastless irregularity, 20 m + 100 m) with a normal
# wheel and with a 20th-order polygon of 0.03 mm on every wheel (seed 002 Fig. 6: its mean
# measured amplitude), rigid and flexible (6 modes per plane), three irregularity seeds; then
# a speed sweep of the polygon case and the modal damping and mode count. Prints markdown
# tables (results/validation/vibration.md §2 quotes them). Not a test: ~3 min.
# usage: tests/bench/flexible_wheelset.sh [BUILD_DIR]   (default: build)
set -euo pipefail
cd "$(dirname "$0")/../.."
H=${1:-build}/hotbox
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
POLY=()
for k in 0 1 2 3 4 5 6 7; do
  POLY+=(--set "wheel:$k.polygon_order=20" --set "wheel:$k.polygon_amplitude_mm=0.03")
done
FLEX=(--set vehicle.wheelset=flexible)

# run NAME ARGS...: one run into $T/NAME
run() {
  local name=$1
  shift
  "$H" dynamics cases/dynamics.ini --quiet --set run.output_hz=10000 "$@" --out "$T/$name" >/dev/null
}

# sd FILE: box 0's SDs: wheel-rail force, box vertical acc., row-mean radial, row-mean axial;
# then the same averaged over the 8 boxes
sd() {
  jq -r '[.boxes[0].wheel_rail_n.std, .boxes[0].box_acc_m_s2.std,
          ((.boxes[0].rows[0].radial_n.std + .boxes[0].rows[1].radial_n.std) / 2),
          ((.boxes[0].rows[0].axial_n.std + .boxes[0].rows[1].axial_n.std) / 2),
          ([.boxes[].wheel_rail_n.std] | add / length), ([.boxes[].box_acc_m_s2.std] | add / length),
          ([.boxes[] | (.rows[0].radial_n.std + .rows[1].radial_n.std) / 2] | add / length),
          ([.boxes[] | (.rows[0].axial_n.std + .rows[1].axial_n.std) / 2] | add / length)] | @tsv' "$1"
}

ratio_row() { # label rigid.json flexible.json
  paste <(sd "$2" | tr '\t' '\n') <(sd "$3" | tr '\t' '\n') |
    awk -v l="$1" '{ r[NR] = $2 / $1; a[NR] = $1; b[NR] = $2 }
      END { printf "| %s | %.0f / %.0f (%.3f) | %.2f / %.2f (%.3f) | %.0f / %.0f (%.3f) | %.0f / %.0f (%.3f) | %.3f | %.3f | %.3f | %.3f |\n",
            l, a[1], b[1], r[1], a[2], b[2], r[2], a[3], b[3], r[3], a[4], b[4], r[4], r[5], r[6], r[7], r[8] }'
}

echo "### Rigid vs flexible at 300 km/h (SD, rigid / flexible (ratio))"
echo
echo "| wheel, irregularity seed | wheel-rail force N, box 0 | box vertical acc. m/s², box 0 | bearing radial N, box 0 | bearing axial N, box 0 | ratio P, 8 boxes | ratio acc., 8 boxes | ratio radial, 8 boxes | ratio axial, 8 boxes |"
echo "|---|---|---|---|---|---|---|---|---|"
for wheel in normal polygon; do
  for seed in 1 2 3; do
    extra=(--set "irregularity.seed=$seed")
    [ "$wheel" = polygon ] && extra+=("${POLY[@]}")
    run r "${extra[@]}"
    run f "${extra[@]}" "${FLEX[@]}"
    ratio_row "$wheel, seed $seed" "$T/r/summary.json" "$T/f/summary.json"
  done
done
echo
echo "Seed 002's 576.5 Hz: its wheel radius, 0.46 m (920 mm; 20 V / (2 pi R) = 576.5 Hz at 300 km/h), seed 1:"
echo
echo "| wheel, r0 = 0.46 m | wheel-rail force N, box 0 | box vertical acc. m/s², box 0 | bearing radial N, box 0 | bearing axial N, box 0 | ratio P, 8 boxes | ratio acc., 8 boxes | ratio radial, 8 boxes | ratio axial, 8 boxes |"
echo "|---|---|---|---|---|---|---|---|---|"
R46=(--set vehicle.wheel_radius_m=0.46)
run r46n "${R46[@]}"
run f46n "${R46[@]}" "${FLEX[@]}"
ratio_row "normal" "$T/r46n/summary.json" "$T/f46n/summary.json"
run r46p "${R46[@]}" "${POLY[@]}"
run f46p "${R46[@]}" "${POLY[@]}" "${FLEX[@]}"
ratio_row "polygon" "$T/r46p/summary.json" "$T/f46p/summary.json"
echo
jq -r '"Top peaks of box 0 acceleration, r0 = 0.46 m, polygon, flexible: " + ([.spectrum_box0.box_acc_m_s2[] | "\(.f_hz | floor) Hz"] | join(", "))' "$T/f46p/summary.json"
jq -r '"Top peaks of box 0 acceleration, r0 = 0.46 m, polygon, rigid: " + ([.spectrum_box0.box_acc_m_s2[] | "\(.f_hz | floor) Hz"] | join(", "))' "$T/r46p/summary.json"
jq -r '"Top peaks of box 0 acceleration, polygon, flexible, seed 3: " + ([.spectrum_box0.box_acc_m_s2[] | "\(.f_hz | floor) Hz"] | join(", "))' "$T/f/summary.json"
jq -r '"Top peaks of box 0 acceleration, polygon, rigid, seed 3: " + ([.spectrum_box0.box_acc_m_s2[] | "\(.f_hz | floor) Hz"] | join(", "))' "$T/r/summary.json"
jq -r '"dt " + (.model.dt_s | tostring) + " s (" + .model.dt_limit + "), simulated / wall " + (.model.simulated_per_wall | tostring) + " (flexible)"' "$T/f/summary.json"

echo
echo "### Polygon 20 x 0.03 mm, speed sweep, seed 1 (flexible / rigid SD ratio, box 0; polygon frequency 20 V / (2 pi r0))"
echo
echo "| speed km/h | polygon Hz | P ratio | acc. ratio | radial ratio | axial ratio | acc. SD rigid / flexible m/s² |"
echo "|---|---|---|---|---|---|---|"
for v in 150 200 225 240 250 275 300 325 350; do
  run r --set "run.speed_kmh=$v" "${POLY[@]}"
  run f --set "run.speed_kmh=$v" "${POLY[@]}" "${FLEX[@]}"
  paste <(sd "$T/r/summary.json" | tr '\t' '\n') <(sd "$T/f/summary.json" | tr '\t' '\n') |
    awk -v v="$v" 'NR <= 4 { r[NR] = $2 / $1; a[NR] = $1; b[NR] = $2 }
      END { printf "| %d | %.1f | %.3f | %.3f | %.3f | %.3f | %.2f / %.2f |\n", v, 20 * v / 3.6 / (2 * 3.14159265 * 0.43), r[1], r[2], r[3], r[4], a[2], b[2] }'
done

echo
echo "### Polygon 20 x 0.03 mm at 300 km/h, seed 1: modal damping ratio and mode count (flexible / rigid SD ratio, box 0)"
echo
echo "| modes per plane | damping ratio | P ratio | acc. ratio | radial ratio | axial ratio |"
echo "|---|---|---|---|---|---|"
run r "${POLY[@]}"
for m in "6 0.005" "6 0.01" "6 0.02" "12 0.01" "3 0.01"; do
  set -- $m
  run f "${POLY[@]}" "${FLEX[@]}" --set "vehicle.wheelset_modes=$1" --set "flexible_wheelset.damping_ratio=$2"
  paste <(sd "$T/r/summary.json" | tr '\t' '\n') <(sd "$T/f/summary.json" | tr '\t' '\n') |
    awk -v m="$1" -v z="$2" 'NR <= 4 { r[NR] = $2 / $1 }
      END { printf "| %d | %s | %.3f | %.3f | %.3f | %.3f |\n", m, z, r[1], r[2], r[3], r[4] }'
done
