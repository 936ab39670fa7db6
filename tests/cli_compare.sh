#!/usr/bin/env bash
# hotbox compare: bad input fails before any model is built (exit non-zero, the problem named,
# no compare.json written): no CASE, no --recordings, a recording that does not exist, one with
# a malformed cell (file, line and column named), one too short to search, --train-days not a positive number, an
# option of another command; and hotbox synth --truth malformed. The good path (calibration
# and mismatches on synthetic recordings) is tests/test_fleet_compare.c and
# tests/test_diag_compare.c.
set -u
. "$(dirname "$0")/testlib.sh"
S=(--set case.mesh_level=coarse --set "heat.cache_dir=$T/cache" --quiet)
O=(--out "$T/o")
printf 'time_s,speed_kmh,ambient_c,M01:1:1\n0,0,15,20\n60,0,15,x\n' > "$T/bad.csv"
printf 'time_s,speed_kmh,ambient_c,M01:1:1\n0,0,15,20\n60,0,15,20.1\n' > "$T/ok.csv"

expect_fail "no CASE" "compare needs a CASE file" "compare.json" "$HOTBOX" compare "${S[@]}" "${O[@]}"
expect_fail "no --recordings" "compare needs --recordings REC.csv" "compare.json" \
  "$HOTBOX" compare "$CASE" "${S[@]}" "${O[@]}"
expect_fail "missing recording" "nope.csv" "compare.json" \
  "$HOTBOX" compare "$CASE" --recordings "$T/nope.csv" "${S[@]}" "${O[@]}"
expect_fail "malformed cell" "bad.csv:3: column 4 (M01:1:1)" "compare.json" \
  "$HOTBOX" compare "$CASE" --recordings "$T/bad.csv" "${S[@]}" "${O[@]}"
expect_fail "too short" "ok.csv: 2 samples, expected at least 360" "compare.json" \
  "$HOTBOX" compare "$CASE" --recordings "$T/ok.csv" "${S[@]}" "${O[@]}"
expect_fail "--train-days 0" "--train-days: expected a positive number of days" "compare.json" \
  "$HOTBOX" compare "$CASE" --recordings "$T/ok.csv" --train-days 0 "${S[@]}" "${O[@]}"
expect_fail "--train-days x" "--train-days: expected a positive number of days" "compare.json" \
  "$HOTBOX" compare "$CASE" --recordings "$T/ok.csv" --train-days x "${S[@]}" "${O[@]}"
expect_fail "option of rom" "option --profile does not apply to compare" "compare.json" \
  "$HOTBOX" compare "$CASE" --recordings "$T/ok.csv" --profile "$T/ok.csv" "${S[@]}" "${O[@]}"
expect_fail "synth --truth malformed" "--truth: 'motor:1.2'" "rec.csv" \
  "$HOTBOX" synth "$CASE" --days 1 --truth motor:1.2 "${S[@]}" --out "$T/o/rec.csv"
expect_fail "synth --truth unknown type" "--truth: 'tram:1:1'" "rec.csv" \
  "$HOTBOX" synth "$CASE" --days 1 --truth tram:1:1 "${S[@]}" --out "$T/o/rec.csv"
"$HOTBOX" compare --help | grep -q -- "--recordings REC.csv" && ok "compare --help" || bad "compare --help"
"$HOTBOX" --help | grep -q "compare CASE" && ok "hotbox --help lists compare" || bad "hotbox --help lists compare"

echo "$fails failure(s)"
[ "$fails" -eq 0 ]
