#!/usr/bin/env bash
# hotbox dynamics --vibration (issue 16): an outer-race fault in box 0 over 0.3 s at
# 300 km/h writes the signal at every time step, its spectrum, its envelope spectrum,
# vibration.json and the three PNG plots; the envelope peak at BPFO is found within 1 %
# and stands above the healthy run's line there by 10x; loads.csv keeps [run] output_hz;
# --vibration on another command, and bad fault and band keys, fail naming the key and
# write nothing.
set -u
. "$(dirname "$0")/testlib.sh"
CASE=$SRC/cases/dynamics.ini
num() { jq -r "$1" "$2"; }
RUN=(--set run.distance_m=25 --set run.run_in_m=5 --set irregularity.spectrum=none --quiet --vibration)
FAULT=(--set bearing.fault=outer --set bearing.fault_length_mm=2 --set bearing.fault_depth_mm=0.1)

"$HOTBOX" dynamics --help | grep -q -- "--vibration" && ok "dynamics --help lists --vibration" || bad "--help"
if "$HOTBOX" dynamics "$CASE" "${RUN[@]}" "${FAULT[@]}" --out "$T/v"; then
  ok "outer fault --vibration exits 0"
  for f in vibration.csv vibration_spectrum.csv envelope_spectrum.csv vibration.json \
           vibration_accel.png vibration_spectrum.png envelope_spectrum.png loads.csv summary.json; do
    [ -s "$T/v/$f" ] && ok "wrote $f" || bad "missing $f"
  done
  for f in "$T"/v/*.png; do
    head -c 8 "$f" | od -An -tx1 | grep -q "89 50 4e 47 0d 0a 1a 0a" && ok "$(basename "$f") is a PNG" || bad "$f not a PNG"
  done
  ls "$T/v" | grep -q tmp && bad "temporary file left" || ok "no temporary files left"
  head -1 "$T/v/vibration.csv" | grep -qx "t_s,longitudinal_m_s2,lateral_m_s2,vertical_m_s2" && ok "vibration.csv header" || bad "vibration.csv header"
  # every time step: samples = rows, rate = 1 / dt of the summary
  n=$(($(wc -l < "$T/v/vibration.csv") - 1))
  [ "$(num .samples "$T/v/vibration.json")" = "$n" ] && ok "vibration.json samples = $n rows" || bad "samples"
  awk -v a="$(num .sample_rate_hz "$T/v/vibration.json")" -v dt="$(num .model.dt_s "$T/v/summary.json")" \
    'BEGIN { d = a * dt - 1; exit !((d < 0 ? -d : d) < 1e-9) }' && ok "sample rate = 1 / dt" || bad "sample rate"
  [ "$(num .model.dt_limit "$T/v/summary.json")" = "bearing fault" ] && ok "dt refined for the fault" || bad "dt_limit"
  # loads.csv at [run] output_hz (5000 Hz over 0.3 s: about 1500 rows), not every step
  nl=$(($(wc -l < "$T/v/loads.csv") - 1))
  [ "$nl" -ge 1490 ] && [ "$nl" -le 1510 ] && ok "loads.csv at 5000 Hz ($nl rows)" || bad "loads.csv rows $nl"
  vert='.directions[] | select(.direction == "vertical") | .lines[] | select(.line == "f_o")'
  err=$(num "$vert | .rel_error" "$T/v/vibration.json")
  af=$(num "$vert | .amplitude_m_s2" "$T/v/vibration.json")
  awk -v e="$err" 'BEGIN { exit !(e < 0.01 && e > -0.01) }' && ok "BPFO peak within 1 % (rel $err), $af m/s^2" || bad "BPFO rel_error $err"
else
  bad "outer fault --vibration failed"
  af=0
fi
if "$HOTBOX" dynamics "$CASE" "${RUN[@]}" --out "$T/h"; then
  ah=$(num '.directions[] | select(.direction == "vertical") | .lines[] | select(.line == "f_o") | .amplitude_m_s2' "$T/h/vibration.json")
  awk -v a="$af" -v b="$ah" 'BEGIN { exit !(a > 10 * b) }' && ok "fault line $af > 10 x healthy $ah m/s^2" || bad "fault $af vs healthy $ah"
  [ "$(num .fault.type "$T/h/vibration.json")" = none ] && ok "healthy: fault none" || bad "fault type"
else
  bad "healthy --vibration failed"
fi

OUTS="loads.csv summary.json vibration.csv vibration.json envelope_spectrum.png"
expect_fail "--vibration on run" "option --vibration does not apply to run" "$OUTS" "$HOTBOX" run "$SRC/cases/default.ini" --vibration --out "$T/o"
expect_fail "unknown fault" "--set bearing.fault: expected none, outer, inner or roller, got 'spall'" "$OUTS" "$HOTBOX" dynamics "$CASE" --set bearing.fault=spall --out "$T/o"
expect_fail "fault without size" "fault = inner needs [bearing] fault_length_mm and fault_depth_mm" "$OUTS" "$HOTBOX" dynamics "$CASE" --set bearing.fault=inner --out "$T/o"
expect_fail "size without fault" "a fault size is given but [bearing] fault = none" "$OUTS" "$HOTBOX" dynamics "$CASE" --set bearing.fault_depth_mm=0.1 --out "$T/o"
expect_fail "fault longer than the roller" "fault.length_m = 0.03 must be in (0, 0.023)" "$OUTS" "$HOTBOX" dynamics "$CASE" "${FAULT[@]}" --set bearing.fault_length_mm=30 --out "$T/o"
expect_fail "fault box" "--set bearing.fault_box = 8 is out of range [0, 7]" "$OUTS" "$HOTBOX" dynamics "$CASE" "${FAULT[@]}" --set bearing.fault_box=8 --out "$T/o"
expect_fail "band reversed" "vibration_band_lo_hz = 3000 must be below vibration_band_hi_hz = 2500" "$OUTS" "$HOTBOX" dynamics "$CASE" --set run.vibration_band_lo_hz=3000 --vibration --out "$T/o"
expect_fail "band above Nyquist" "vibration_band_hi_hz = 50000 Hz is above the Nyquist frequency" "$OUTS" "$HOTBOX" dynamics "$CASE" --set run.distance_m=2 --set run.run_in_m=1 --set run.vibration_band_hi_hz=50000 --vibration --quiet --out "$T/o"

echo "$fails failed"
[ $fails -eq 0 ]
