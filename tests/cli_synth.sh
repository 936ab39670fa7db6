#!/usr/bin/env bash
# hotbox synth: bad input fails before any model is built (exit non-zero, the problem named,
# no recording written): --days missing, 0, negative or not a number; --seed negative;
# malformed --train entries (no type, an unknown type, a bad car id, wheelsets out of range,
# a car twice); --effect (unknown mechanism, out of bounds, wrong scope, unknown key, no
# target, an onset where there is none, a target off the train, a route not built); a [train] key that is unknown or malformed; a per-type
# override of the thermal model; no --out. The good path (a recording read back, its physics)
# is tests/test_fleet_synth.c.
set -u
. "$(dirname "$0")/testlib.sh"
S=(--set case.mesh_level=coarse --set "heat.cache_dir=$T/cache" --quiet)
O=(--out "$T/o/rec.csv")

expect_fail "--days missing" "synth needs --days N" "rec.csv" "$HOTBOX" synth "$CASE" "${S[@]}" "${O[@]}"
expect_fail "--days 0" "--days: expected a whole number from 1 to 3650, got '0'" "rec.csv" \
  "$HOTBOX" synth "$CASE" --days 0 "${S[@]}" "${O[@]}"
expect_fail "--days -3" "--days: expected a whole number from 1 to 3650, got '-3'" "rec.csv" \
  "$HOTBOX" synth "$CASE" --days -3 "${S[@]}" "${O[@]}"
expect_fail "--days 1.5" "--days: expected a whole number" "rec.csv" \
  "$HOTBOX" synth "$CASE" --days 1.5 "${S[@]}" "${O[@]}"
expect_fail "--days 4000" "from 1 to 3650" "rec.csv" "$HOTBOX" synth "$CASE" --days 4000 "${S[@]}" "${O[@]}"
expect_fail "--seed -1" "--seed: expected a whole number >= 0" "rec.csv" \
  "$HOTBOX" synth "$CASE" --days 1 --seed -1 "${S[@]}" "${O[@]}"
expect_fail "--train no type" "--train: entry 2 'T02'" "rec.csv" \
  "$HOTBOX" synth "$CASE" --days 1 --train M01:motor,T02 "${S[@]}" "${O[@]}"
expect_fail "--train unknown type" "--train: entry 1 'M01:locomotive'" "rec.csv" \
  "$HOTBOX" synth "$CASE" --days 1 --train M01:locomotive "${S[@]}" "${O[@]}"
expect_fail "--train bad car id" "--train: entry 1 'M/1:motor'" "rec.csv" \
  "$HOTBOX" synth "$CASE" --days 1 --train M/1:motor "${S[@]}" "${O[@]}"
expect_fail "--train 9 wheelsets" "<wheelsets 1..8>" "rec.csv" \
  "$HOTBOX" synth "$CASE" --days 1 --train M01:motor:9 "${S[@]}" "${O[@]}"
expect_fail "--train empty entry" "--train: entry 2 ''" "rec.csv" \
  "$HOTBOX" synth "$CASE" --days 1 --train M01:motor, "${S[@]}" "${O[@]}"
expect_fail "--train car twice" "--train: car M01 given twice" "rec.csv" \
  "$HOTBOX" synth "$CASE" --days 1 --train M01:motor,M01:trailer "${S[@]}" "${O[@]}"
expect_fail "--effect malformed" "unknown mechanism 'M01'" "rec.csv" \
  "$HOTBOX" synth "$CASE" --days 1 --effect "M01:1:1=friction*1.5" "${S[@]}" "${O[@]}"
expect_fail "--effect out of bounds" "rate_pct_day=80 %/day: expected 0..50" "rec.csv" \
  "$HOTBOX" synth "$CASE" --days 1 --effect "lubricant_degradation:at=T01:1:1,rate_pct_day=80" "${S[@]}" "${O[@]}"
expect_fail "--effect wrong scope" "solar_load acts on a car, side, not on a bearing" "rec.csv" \
  "$HOTBOX" synth "$CASE" --days 1 --effect "solar_load:at=T01:1:1" "${S[@]}" "${O[@]}"
expect_fail "--effect unknown key" "sensor_lag has no key 'tau' (keys: at, tau_s)" "rec.csv" \
  "$HOTBOX" synth "$CASE" --days 1 --effect "sensor_lag:at=T01,tau=60" "${S[@]}" "${O[@]}"
expect_fail "--effect no target" "at=... missing" "rec.csv" \
  "$HOTBOX" synth "$CASE" --days 1 --effect "sensor_lag:tau_s=60" "${S[@]}" "${O[@]}"
expect_fail "--effect onset on a lag" "sensor_lag has no onset" "rec.csv" \
  "$HOTBOX" synth "$CASE" --days 1 --effect "sensor_lag:at=T01,onset_day=2" "${S[@]}" "${O[@]}"
expect_fail "--effect off the train" "no sensor of the train in it" "rec.csv" \
  "$HOTBOX" synth "$CASE" --days 1 --effect "sensor_lag:at=T05" "${S[@]}" "${O[@]}"
expect_fail "--effect gear side on a trailer" "no sensor of the train in it" "rec.csv" \
  "$HOTBOX" synth "$CASE" --days 1 --effect "gear_side_load:at=T01" "${S[@]}" "${O[@]}"
expect_fail "no --out" "synth needs --out REC.csv" "rec.csv" "$HOTBOX" synth "$CASE" --days 1 "${S[@]}"
expect_fail "unknown [train] key" "train.sensors: unknown key" "rec.csv" \
  "$HOTBOX" synth "$CASE" --days 1 --set train.sensors=r3 "${S[@]}" "${O[@]}"
expect_fail "unknown sensor node" "the case has no observation node 'r99'" "rec.csv" \
  "$HOTBOX" synth "$CASE" --days 1 --set "train.sensor=r3, r99" "${S[@]}" "${O[@]}"
expect_fail "motor_sets thermal" "changes the thermal model" "rec.csv" \
  "$HOTBOX" synth "$CASE" --days 1 --set "train.motor_sets=case.mesh_level=fine" "${S[@]}" "${O[@]}"
expect_fail "no such service day" "nope.csv" "rec.csv" \
  "$HOTBOX" synth "$CASE" --days 1 --profile "$T/nope.csv" "${S[@]}" "${O[@]}"
# --help names the options
"$HOTBOX" synth --help | grep -q -- "--train LIST" && ok "synth --help" || bad "synth --help"

echo "$fails failure(s)"
[ "$fails" -eq 0 ]
