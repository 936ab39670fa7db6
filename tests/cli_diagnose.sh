#!/usr/bin/env bash
# hotbox diagnose: bad input fails before any model is built, with the problem named and no
# diagnosis.json written: no CASE, no --recordings, a recording with one sensor, with a single
# day (no held-out part), with one of its two sensors all missing, sensors of cars the case's
# train does not know, an option of another command. The good path (effects named on
# recordings of an independent model) is tests/test_diag_indep.c; the proof on hotbox's own
# synthetic recordings is tests/bench/diagnose_proof.sh (results/validation/diagnose.md).
set -u
. "$(dirname "$0")/testlib.sh"
S=(--set case.mesh_level=coarse --set "heat.cache_dir=$T/cache" --quiet)
O=(--out "$T/o")
# minute samples: DAYS days of COLS sensors (an empty cell where the sensor is missing)
rec() {
  awk -v days="$1" -v hdr="$2" -v miss="$3" 'BEGIN {
    print "time_s,speed_kmh,ambient_c," hdr; n = split(hdr, c, ",");
    for (i = 0; i <= days * 1440; i++) {
      line = (60 * i) ",0,15"; for (k = 1; k <= n; k++) line = line "," (k == miss ? "" : "20.0");
      print line } }'
}
rec 3 "T01:1:1" 0 > "$T/one.csv"
rec 1 "T01:1:1,T01:1:2" 0 > "$T/day.csv"
rec 3 "T01:1:1,T01:1:2" 2 > "$T/empty.csv"
rec 3 "X01:1:1,X01:1:2" 0 > "$T/alien.csv"
rec 3 "T01:1:1,T01:1:2" 0 > "$T/three.csv"

expect_fail "no CASE" "diagnose needs a CASE file" "diagnosis.json" "$HOTBOX" diagnose "${S[@]}" "${O[@]}"
expect_fail "no --recordings" "diagnose needs --recordings REC.csv" "diagnosis.json" \
  "$HOTBOX" diagnose "$CASE" "${S[@]}" "${O[@]}"
expect_fail "a single sensor" "1 of 1 sensor has samples; diagnose needs at least two" \
  "diagnosis.json" "$HOTBOX" diagnose "$CASE" --recordings "$T/one.csv" "${S[@]}" "${O[@]}"
expect_fail "a single day" "1.00 days of samples; diagnose fits on the first 1.0 days" \
  "diagnosis.json" "$HOTBOX" diagnose "$CASE" --recordings "$T/day.csv" "${S[@]}" "${O[@]}"
expect_fail "--train-days leaves nothing out" "diagnose fits on the first 3.0 days" \
  "diagnosis.json" "$HOTBOX" diagnose "$CASE" --recordings "$T/three.csv" --train-days 3 "${S[@]}" "${O[@]}"
expect_fail "one of two sensors all missing" "1 of 2 sensors has samples" "diagnosis.json" \
  "$HOTBOX" diagnose "$CASE" --recordings "$T/empty.csv" "${S[@]}" "${O[@]}"
expect_fail "cars the train does not know" "X01" "diagnosis.json" \
  "$HOTBOX" diagnose "$CASE" --recordings "$T/alien.csv" "${S[@]}" "${O[@]}"
expect_fail "option of synth" "option --effect does not apply to diagnose" "diagnosis.json" \
  "$HOTBOX" diagnose "$CASE" --recordings "$T/one.csv" --effect x "${S[@]}" "${O[@]}"
expect_fail "--max-fits 0" "--max-fits: expected a whole number from 1 to 64" "diagnosis.json" \
  "$HOTBOX" diagnose "$CASE" --recordings "$T/three.csv" --max-fits 0 "${S[@]}" "${O[@]}"
"$HOTBOX" diagnose --help | grep -q -- "--recordings REC.csv" && ok "diagnose --help" || bad "diagnose --help"
"$HOTBOX" --help | grep -q "diagnose CASE" && ok "hotbox --help lists diagnose" || bad "hotbox --help lists diagnose"

echo "$fails failure(s)"
[ "$fails" -eq 0 ]
