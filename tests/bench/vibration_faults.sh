#!/usr/bin/env bash
# Validation of the local bearing faults and the envelope analysis (issue 16, the faults
# section of results/validation/vibration.md): `hotbox dynamics --vibration` at 300 km/h,
# 1.0 s of output (84 m after a 10 m run-in; lines 0.99 Hz, 0.35 % of BPFO), a 2 mm x
# 0.1 mm defect in box 0, row 0, at the top; healthy, outer and inner race, each without
# and with seed 004's German high-interference irregularity; then the same two faults in
# seed 004's bearing (Table 1: 17 rollers, 26.5 mm rollers, pitch diameter 185 mm) on a
# 0.46 m wheel, smooth track. Prints the markdown tables of the vertical and lateral
# envelope peaks and copies the envelope plots to results/validation/vibration/.
# Not a test: about 30 s. BUILD=DIR (default build).
set -euo pipefail
cd "$(dirname "$0")/../.."
BUILD=${BUILD:-build}
H=./$BUILD/hotbox
OUT=${OUT:-$(mktemp -d)}
FIG=results/validation/vibration
mkdir -p "$FIG"
COMMON=(--set run.speed_kmh=300 --set run.distance_m=84 --set run.run_in_m=10 --vibration --quiet)
FAULT=(--set bearing.fault_length_mm=2 --set bearing.fault_depth_mm=0.1)
S4=(--set bearing.rollers_per_row=17 --set bearing.roller_diameter_mm=26.5
    --set bearing.pitch_diameter_mm=185 --set vehicle.wheel_radius_m=0.46)
for irr in none german_high; do
  "$H" dynamics cases/dynamics.ini "${COMMON[@]}" --set irregularity.spectrum=$irr --out "$OUT/healthy_$irr"
  for f in outer inner; do
    "$H" dynamics cases/dynamics.ini "${COMMON[@]}" --set irregularity.spectrum=$irr \
      --set bearing.fault=$f "${FAULT[@]}" --out "$OUT/${f}_$irr"
    cp "$OUT/${f}_$irr/envelope_spectrum.png" "$FIG/envelope_${f}_$irr.png"
  done
done
"$H" dynamics cases/dynamics.ini "${COMMON[@]}" --set irregularity.spectrum=none \
  --set bearing.fault=roller "${FAULT[@]}" --out "$OUT/roller_none"
cp "$OUT/roller_none/envelope_spectrum.png" "$FIG/envelope_roller_none.png"
for seed in 2 3; do # the irregularity's effect over three of its seeds (1 above)
  for f in outer inner; do
    "$H" dynamics cases/dynamics.ini "${COMMON[@]}" --set irregularity.spectrum=german_high \
      --set irregularity.seed=$seed --set bearing.fault=$f "${FAULT[@]}" --out "$OUT/${f}_german_high_s$seed"
  done
done
cp "$OUT/healthy_german_high/vibration_spectrum.png" "$FIG/spectrum_healthy_german_high.png"
for f in outer inner; do
  "$H" dynamics cases/dynamics.ini "${COMMON[@]}" "${S4[@]}" --set irregularity.spectrum=none \
    --set bearing.fault=$f "${FAULT[@]}" --out "$OUT/seed004_${f}_none"
done

# the resonance: the healthy vertical (and lateral) power spectrum with irregularity,
# smoothed over +-50 lines, its maximum in 0.5-5 kHz and half-power range
python3 - "$OUT/healthy_german_high/vibration_spectrum.csv" <<'PY'
import csv, sys
rows = list(csv.reader(open(sys.argv[1])))[1:]
f = [float(r[0]) for r in rows]
for name, col in (("vertical", 3), ("lateral", 2)):
    p = [float(r[col]) ** 2 for r in rows]
    c = [0.0]
    for v in p: c.append(c[-1] + v)
    sm = [(c[min(len(p), i + 51)] - c[max(0, i - 50)]) / (min(len(p), i + 51) - max(0, i - 50)) for i in range(len(p))]
    idx = [i for i in range(len(f)) if 500 <= f[i] <= 5000]
    im = max(idx, key=lambda i: sm[i])
    half = [f[i] for i in idx if sm[i] >= sm[im] / 2]
    frac = sum(p[i] for i in idx if 1000 <= f[i] <= 2500) / sum(p[i] for i in idx)
    print("%s resonance: smoothed power maximum at %.0f Hz, half power %.0f-%.0f Hz; %.0f %% of the 0.5-5 kHz power in 1-2.5 kHz"
          % (name, f[im], min(half), max(half), 100 * frac))
PY
echo

# table RUN...: per run and line, vertical and lateral: expected, found, error, amplitude, ratio
table() {
  echo "| run | line | model f Hz | REFERENCE §1 f Hz | vertical peak Hz (error %) | vertical amplitude m/s^2 (x background) | lateral amplitude m/s^2 (x background) |"
  echo "|---|---|---|---|---|---|---|"
  for run in "$@"; do
    jq -r --arg run "$run" '
      def r(x; n): (x * pow(10; n) | round) / pow(10; n);
      .frequencies.reference as $ref |
      ({"f_s": $ref.shaft_hz, "FTF": $ref.ftf_hz, "f_o": $ref.bpfo_hz, "2f_o": (2 * $ref.bpfo_hz),
        "3f_o": (3 * $ref.bpfo_hz), "f_i": $ref.bpfi_hz, "2f_i": (2 * $ref.bpfi_hz),
        "3f_i": (3 * $ref.bpfi_hz), "f_i-f_s": ($ref.bpfi_hz - $ref.shaft_hz),
        "f_i+f_s": ($ref.bpfi_hz + $ref.shaft_hz), "2BSF": (2 * $ref.bsf_hz)}) as $rf |
      (.directions[] | select(.direction == "lateral")) as $lat |
      (.directions[] | select(.direction == "vertical")) as $v |
      $v.lines[] | . as $l |
      select(.line | test(if $run | test("roller") then "^(f_s|FTF|f_o|f_i|2f_i|2BSF)$" else "^(f_s|f_o|2f_o|3f_o|f_i|2f_i|f_i-f_s|f_i\\+f_s)$" end)) |
      ($lat.lines[] | select(.line == $l.line)) as $ll |
      "| \($run) | \(.line) | \(r(.f_hz; 2)) | \(r($rf[.line]; 2)) | " +
      (if .found then "\(r(.f_peak_hz; 2)) (\(r(100 * .rel_error; 3)))" else "-" end) + " | " +
      (if .found then "\(r(.amplitude_m_s2; 3)) (\(r(.ratio_to_background; 0)))" else "-" end) + " | " +
      (if $ll.found then "\(r($ll.amplitude_m_s2; 3)) (\(r($ll.ratio_to_background; 0)))" else "-" end) + " |"
    ' "$OUT/$run/vibration.json"
  done
}
echo "### Our bearing (seed 000 Tab. 2), 300 km/h"
echo
table healthy_none healthy_german_high outer_none outer_german_high inner_none inner_german_high
echo
echo "#### Roller defect (smooth track): 2 BSF and the cage's FTF"
echo
echo "| run | line | model f Hz | REFERENCE §1 f Hz | vertical peak Hz (error %) | vertical amplitude m/s^2 (x background) | lateral amplitude m/s^2 (x background) |"
echo "|---|---|---|---|---|---|---|"
table roller_none | tail -n +3
echo
echo "### Seed 004's bearing (Table 1) on a 0.46 m wheel, smooth track"
echo
table seed004_outer_none seed004_inner_none
echo
# effect RUN LINES...: the amplitude of each line (vertical, then lateral for the first
# line) and the vertical background, per run
effect() {
  local lines=$1; shift
  for run in "$@"; do
    jq -r --arg run "$run" --arg lines "$lines" '
      def r(x; n): (x * pow(10; n) | round) / pow(10; n);
      ($lines | split(" ")) as $ls |
      (.directions[] | select(.direction == "vertical")) as $v |
      (.directions[] | select(.direction == "lateral")) as $l |
      def amp($d; $name): ([$d.lines[] | select(.line == $name) | (.amplitude_m_s2 // 0)] | first);
      "| \($run) | " + ([$ls[] | "\(r(amp($v; .); 3))"] | join(" | ")) +
      " | \(r(amp($l; $ls[0]); 3)) | \(r($v.envelope_background_m_s2; 4)) | " +
      "\(r(amp($v; $ls[0]) / $v.envelope_background_m_s2; 0)) |"' "$OUT/$run/vibration.json"
  done
}
echo "### Irregularity (German high interference, seeds 1-3) against the smooth track"
echo
echo "| run | f_o | 2f_o | 3f_o | lateral f_o | vertical background | f_o / background |"
echo "|---|---|---|---|---|---|---|"
effect "f_o 2f_o 3f_o" outer_none outer_german_high outer_german_high_s2 outer_german_high_s3
echo
echo "| run | f_i | f_i-f_s | f_i+f_s | f_s | 2f_i | lateral f_i | vertical background | f_i / background |"
echo "|---|---|---|---|---|---|---|---|---|"
effect "f_i f_i-f_s f_i+f_s f_s 2f_i" inner_none inner_german_high inner_german_high_s2 inner_german_high_s3
echo
echo "background (median of the vertical / lateral envelope spectrum, 5 Hz .. 1.2 x 2 BSF or 3 f_i), RMS of the signal:"
echo
for run in healthy_none healthy_german_high outer_none outer_german_high inner_none inner_german_high seed004_outer_none seed004_inner_none; do
  jq -r --arg run "$run" '(.directions[] | select(.direction == "vertical")) as $v | (.directions[] | select(.direction == "lateral")) as $l |
    "- \($run): vertical \($v.envelope_background_m_s2 * 1e4 | round / 1e4) m/s^2 (RMS \($v.rms_m_s2 * 100 | round / 100)), lateral \($l.envelope_background_m_s2 * 1e4 | round / 1e4) m/s^2 (RMS \($l.rms_m_s2 * 100 | round / 100)); dt \(1 / .sample_rate_hz * 1e7 | round / 1e7) s, \(.samples) samples, \(.resolution_hz * 1000 | round / 1000) Hz lines"' "$OUT/$run/vibration.json"
done
