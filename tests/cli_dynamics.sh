#!/usr/bin/env bash
# hotbox dynamics on the command line: the shipped dynamics case over a short distance
# (outputs, row count, a momentum-balance check of the mean wheel load, a wheel flat raising
# the peak force), Ctrl-C keeping what was computed, and bad input exiting non-zero with a
# message naming file:line or --set and the key, writing no output.
set -u
. "$(dirname "$0")/testlib.sh"
VEH=$SRC/loads/vehicles/trailer.ini
CASE=$SRC/cases/dynamics.ini
num() { jq -r "$1" "$2"; }                      # jq path, file
within() { awk -v a="$1" -v b="$2" -v t="$3" 'BEGIN { d = (a - b) / b; exit !((d < 0 ? -d : d) <= t) }'; }

"$HOTBOX" --help | grep -q "dynamics CASE" && ok "--help lists dynamics" || bad "--help"
"$HOTBOX" dynamics --help | grep -q "usage: hotbox dynamics" && ok "dynamics --help" || bad "dynamics --help"

SHORT=(--set run.distance_m=20 --set run.run_in_m=5 --quiet)
if "$HOTBOX" dynamics "$CASE" "${SHORT[@]}" --out "$T/d"; then
  ok "dynamics exits 0"
  for f in loads.csv summary.json; do [ -s "$T/d/$f" ] && ok "wrote $f" || bad "missing $f"; done
  ls "$T/d" | grep -q tmp && bad "temporary file left" || ok "no temporary files left"
  hdr="t_s,x_m"
  for k in 0 1 2 3 4 5 6 7; do hdr="$hdr,b${k}_r0_radial_n,b${k}_r0_axial_n,b${k}_r1_radial_n,b${k}_r1_axial_n,b${k}_bearing_force_n,b${k}_max_roller_n,w${k}_wheel_rail_n,w${k}_lateral_n,b${k}_box_acc_m_s2"; done
  head -1 "$T/d/loads.csv" | grep -qxF "$hdr" && ok "loads.csv header" || bad "loads.csv header: $(head -1 "$T/d/loads.csv")"
  # 20 m at 300 km/h = 0.24 s at output_hz 5000 (the case): 1200 intervals, 1201 samples
  rows=$(($(wc -l < "$T/d/loads.csv") - 1))
  [ "$rows" -ge 1195 ] && [ "$rows" -le 1205 ] && ok "loads.csv has $rows rows (0.24 s x 5000 Hz + 1)" || bad "loads.csv rows $rows"
  [ "$(num .samples "$T/d/summary.json")" = "$rows" ] && ok "summary samples = rows" || bad "summary samples"
  [ "$(num .interrupted "$T/d/summary.json")" = false ] && ok "not interrupted" || bad "interrupted flag"
  # Static wheel load (one of 8 wheels), from the vehicle file: g (M_c/8 + M_t/4 +
  # M_w/2 + M_box). Over a run the mean of the vertical wheel force equals it up to a boundary
  # term M dv/T (vertical momentum balance of each body; the pitch balance fixes the share of
  # each wheel), so with the case's irregularity the mean over 0.24 s stays within 1 %.
  P0=$(awk -F'[=;]' '/^[a-z_0-9]+ *=/ { gsub(/ /, "", $1); gsub(/ /, "", $2); v[$1] = $2 } END { printf "%.6f", v["gravity_m_s2"] * (v["car_mass_kg"] / 8 + v["bogie_mass_kg"] / 4 + v["wheelset_mass_kg"] / 2 + v["axle_box_mass_kg"]) }' "$VEH")
  m0=$(num '.boxes[0].wheel_rail_n.mean' "$T/d/summary.json")
  within "$m0" "$P0" 0.01 && ok "box 0 mean wheel-rail force $m0 N within 1 % of static $P0 N" || bad "mean wheel load $m0 vs $P0"
  within "$(num .static_wheel_load_n "$T/d/summary.json")" "$P0" 1e-6 && ok "summary static load = vehicle file" || bad "static_wheel_load_n"
  pk0=$(num '.boxes[0].wheel_rail_n.peak' "$T/d/summary.json")
  [ "$(num '.spectrum_box0.box_acc_m_s2 | length' "$T/d/summary.json")" = 5 ] && ok "5 acceleration spectrum peaks" || bad "spectrum peaks"
  [ "$(num '.boxes[0].roller_load_by_azimuth_n.rows[0] | length' "$T/d/summary.json")" = 36 ] && ok "36 azimuth bins" || bad "azimuth bins"
else
  bad "dynamics failed"
  pk0=0
fi

# Smooth rail, no defect: only fastener passing excites (periodic, no drift), so the mean
# wheel load is the static one to far better than 1 %: 0.05 % asserted.
"$HOTBOX" dynamics "$CASE" "${SHORT[@]}" --set irregularity.spectrum=none --out "$T/s" || bad "smooth run"
ms=$(num '.boxes[0].wheel_rail_n.mean' "$T/s/summary.json")
within "$ms" "${P0:-1}" 5e-4 && ok "smooth rail: mean wheel load $ms N within 0.05 % of $P0 N" || bad "smooth mean $ms"

# A 30 mm rounded flat on wheel 0 raises its peak wheel-rail force above the no-flat peak.
"$HOTBOX" dynamics "$CASE" "${SHORT[@]}" --set wheel:0.flat=rounded --set wheel:0.flat_length_mm=30 --out "$T/f" || bad "flat run"
pkf=$(num '.boxes[0].wheel_rail_n.peak' "$T/f/summary.json")
awk -v a="$pkf" -v b="$pk0" 'BEGIN { exit !(a > 1.2 * b) }' && ok "flat: peak wheel-rail force $pkf N > 1.2 x no-flat $pk0 N" || bad "flat peak $pkf vs $pk0"
[ "$(num .wheel_defects "$T/f/summary.json")" = true ] && ok "summary records the defect" || bad "wheel_defects flag"

# --rollers BOX: every roller of box 3 at every time step, loads.csv still at 5000 Hz.
"$HOTBOX" dynamics "$CASE" --set run.distance_m=2 --set run.run_in_m=1 --quiet --rollers 3 --out "$T/r" || bad "rollers run"
nr=$(($(wc -l < "$T/r/rollers_3.csv") - 1)); nl=$(($(wc -l < "$T/r/loads.csv") - 1))
[ "$(head -1 "$T/r/rollers_3.csv" | tr ',' '\n' | wc -l)" = 44 ] && ok "rollers_3.csv: t, psi0 and 42 rollers" || bad "rollers header"
[ "$nr" -gt $((5 * nl)) ] && ok "rollers_3.csv at full rate: $nr rows against $nl in loads.csv" || bad "rollers rows $nr vs $nl"

# Ctrl-C: SIGINT during a long run keeps loads.csv up to then, marks the summary, exits 130.
# Long in time, short in track (the model's set-up grows with the track length): 150 m at
# 30 km/h is 18 s simulated, about 10 s of wall time; SIGINT after 4 s (past the 0.1 s
# run-in also in a sanitizer build).
"$HOTBOX" dynamics "$CASE" --set run.speed_kmh=30 --set run.distance_m=150 --set run.run_in_m=1 --quiet --out "$T/i" &
pid=$!
sleep 4
kill -INT $pid
wait $pid
rc=$?
if [ $rc -eq 130 ] && [ "$(num .interrupted "$T/i/summary.json" 2>/dev/null)" = true ]; then
  n=$(num .samples "$T/i/summary.json")
  [ "$n" -gt 1 ] && [ "$(($(wc -l < "$T/i/loads.csv") - 1))" = "$n" ] && ok "Ctrl-C: exit 130, $n samples kept, interrupted: true" || bad "Ctrl-C rows"
else
  bad "Ctrl-C (rc $rc)"
fi

# Flexible wheelsets (issue 16): the run says so and its mean wheel load is still the static
# one (within 1 %, as the rigid run above).
"$HOTBOX" dynamics "$CASE" --set run.distance_m=20 --set run.run_in_m=5 --set vehicle.wheelset=flexible --out "$T/fx" > "$T/fx.log" 2>&1 || bad "flexible run"
grep -q "flexible wheelsets, 6 bending modes per plane" "$T/fx.log" && ok "flexible run: 6 modes per plane" || bad "flexible log: $(cat "$T/fx.log")"
mfx=$(num '.boxes[0].wheel_rail_n.mean' "$T/fx/summary.json")
within "$mfx" "${P0:-1}" 0.01 && ok "flexible: mean wheel load $mfx N within 1 % of $P0 N" || bad "flexible mean $mfx"

# Bad input: each must fail (non-zero), name the place and the key, and write nothing.
mk() { sed "$1" "$CASE" > "$T/$2"; sed -i "s|^file = .*|file = $VEH|" "$T/$2"; }
mk 's/^speed_kmh = 300/speed_kmh = -300/' neg.ini
line=$(grep -n '^speed_kmh' "$T/neg.ini" | cut -d: -f1)
expect_fail "negative speed" "neg.ini:$line: [run] speed_kmh = -300 is out of range" "loads.csv summary.json" "$HOTBOX" dynamics "$T/neg.ini" --out "$T/o"
mk 's/^spectrum = china/spectrum = french/' spec.ini
line=$(grep -n '^spectrum' "$T/spec.ini" | cut -d: -f1)
expect_fail "unknown spectrum" "spec.ini:$line: [irregularity] spectrum: expected china, german_low, german_high or none, got 'french'" "loads.csv summary.json" "$HOTBOX" dynamics "$T/spec.ini" --out "$T/o"
mk 's/^fastener_k_n_m = 50e6/fastener_kz_n_m = 50e6/' key.ini
line=$(grep -n '^fastener_kz_n_m' "$T/key.ini" | cut -d: -f1)
expect_fail "unknown key" "key.ini:$line: [track] fastener_kz_n_m: unknown key" "loads.csv summary.json" "$HOTBOX" dynamics "$T/key.ini" --out "$T/o"
expect_fail "unknown key (--set)" "--set bearing.clearance_mm: unknown key" "loads.csv summary.json" "$HOTBOX" dynamics "$CASE" --set bearing.clearance_mm=1 --out "$T/o"
expect_fail "negative speed (--set)" "--set run.speed_kmh = -1 is out of range" "loads.csv summary.json" "$HOTBOX" dynamics "$CASE" --set run.speed_kmh=-1 --out "$T/o"
expect_fail "unknown section" "unknown section [wheel:8]" "loads.csv summary.json" "$HOTBOX" dynamics "$CASE" --set wheel:8.flat=new --out "$T/o"
expect_fail "unknown flat" "--set wheel:0.flat: expected none, new" "loads.csv summary.json" "$HOTBOX" dynamics "$CASE" --set wheel:0.flat=square --out "$T/o"
expect_fail "flat without size" "give exactly one of [wheel:0] flat_length_mm and flat_depth_mm" "loads.csv summary.json" "$HOTBOX" dynamics "$CASE" --set wheel:0.flat=new --out "$T/o"
expect_fail "flat too long" "wheel:0.flat_length_mm = 2000 mm is not below the wheel's diameter" "loads.csv summary.json" "$HOTBOX" dynamics "$CASE" --set wheel:0.flat=rounded --set wheel:0.flat_length_mm=2000 --out "$T/o"
expect_fail "negative mass" "--set vehicle.car_mass_kg = -1 is out of range" "loads.csv summary.json" "$HOTBOX" dynamics "$CASE" --set vehicle.car_mass_kg=-1 --out "$T/o"
sed 's/^car_mass_kg = 34500/car_mas_kg = 34500/' "$VEH" > "$T/veh.ini"
mk "s|^file = .*|file = veh.ini|" vbad.ini   # mk points file at the shipped vehicle: repoint
sed -i "s|^file = .*|file = veh.ini|" "$T/vbad.ini"
line=$(grep -n '^car_mas_kg' "$T/veh.ini" | cut -d: -f1)
expect_fail "unknown vehicle key" "veh.ini:$line: [vehicle] car_mas_kg: unknown key" "loads.csv summary.json" "$HOTBOX" dynamics "$T/vbad.ini" --out "$T/o"
expect_fail "missing vehicle file" "nothere.ini" "loads.csv summary.json" "$HOTBOX" dynamics "$CASE" --set vehicle.file=nothere.ini --out "$T/o"
expect_fail "no case" "dynamics needs a CASE" "loads.csv summary.json" "$HOTBOX" dynamics
expect_fail "unknown wheelset kind" "--set vehicle.wheelset: expected rigid or flexible, got 'elastic'" "loads.csv summary.json" "$HOTBOX" dynamics "$CASE" --set vehicle.wheelset=elastic --out "$T/o"
expect_fail "modes of a rigid wheelset" "--set vehicle.wheelset_modes: wheelset_modes needs [vehicle] wheelset = flexible" "loads.csv summary.json" "$HOTBOX" dynamics "$CASE" --set vehicle.wheelset_modes=4 --out "$T/o"
expect_fail "too many wheelset modes" "--set vehicle.wheelset_modes = 13 is out of range" "loads.csv summary.json" "$HOTBOX" dynamics "$CASE" --set vehicle.wheelset=flexible --set vehicle.wheelset_modes=13 --out "$T/o"
expect_fail "bad modal damping" "--set flexible_wheelset.damping_ratio = 2 is out of range" "loads.csv summary.json" "$HOTBOX" dynamics "$CASE" --set vehicle.wheelset=flexible --set flexible_wheelset.damping_ratio=2 --out "$T/o"
expect_fail "wheel seat over the journal" "overlap (wheel_seat_length_m, journal_length_m)" "loads.csv summary.json" "$HOTBOX" dynamics "$CASE" --set vehicle.wheelset=flexible --set flexible_wheelset.wheel_seat_length_m=0.5 --out "$T/o"

echo "$fails failed"
[ $fails -eq 0 ]
