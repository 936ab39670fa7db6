#!/usr/bin/env bash
# Motor car against trailer car in the 3-D dynamics (issue 13, results/validation/motor_car.md,
# the dynamics part): RMS bearing force and the largest roller load of bearing 1 (the gear
# side, boxes 2j) and bearing 2 (boxes 2j+1), averaged over the four wheelsets, at 200 and
# 300 km/h, smooth track (the seed's "traction transmission only") and the Chinese
# ballastless irregularity (seed 1), beside seed 000's figures; the drive's effects one at a
# time (its masses, + traction, + the mesh stiffness's variation); dt halved as a check.
# Not a test: about 1 min. BUILD=DIR (default build).
set -euo pipefail
cd "$(dirname "$0")/../.."
BUILD=${BUILD:-build}
HB="./$BUILD/hotbox"
out=results/validation/motor_car.md
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
MOTOR="--set vehicle.file=../loads/vehicles/motor.ini"

# run NAME SPEED ARGS...: hotbox dynamics on cases/dynamics.ini, summary in $tmp/NAME
run() {
  local name=$1 speed=$2
  shift 2
  "$HB" dynamics cases/dynamics.ini --quiet --set speed_kmh="$speed" "$@" --out "$tmp/$name" \
    >/dev/null
}

# row LABEL NAME: bearing 1 / 2 RMS force and peak largest roller load (kN), their ratios
row() {
  jq -r --arg l "$1" '
    def avg(a): (a | add) / (a | length);
    [range(0; 4) as $j | .boxes[2 * $j].bearing_force_n.rms] as $r1 |
    [range(0; 4) as $j | .boxes[2 * $j + 1].bearing_force_n.rms] as $r2 |
    [range(0; 4) as $j | .boxes[2 * $j].max_roller_n.peak] as $q1 |
    [range(0; 4) as $j | .boxes[2 * $j + 1].max_roller_n.peak] as $q2 |
    (avg($r1) / 1e3) as $a | (avg($r2) / 1e3) as $b |
    (avg($q1) / 1e3) as $c | (avg($q2) / 1e3) as $d |
    "| \($l) | \($a * 100 | round / 100) | \($b * 100 | round / 100) | \((($a / $b - 1) * 1e4 | round) / 100) % | \($c * 100 | round / 100) | \($d * 100 | round / 100) | \((($c / $d - 1) * 1e4 | round) / 100) % | \(.model.dt_s * 1e7 | round / 1e7) |"
  ' "$tmp/$2/summary.json"
}

for v in 200 300; do
  # every step (36 kHz): the 5 kHz default output would alias the mesh line
  run "t_$v" "$v" --set irregularity.spectrum=none --set run.output_hz=0
  run "m_$v" "$v" $MOTOR --set irregularity.spectrum=none --set run.output_hz=0
  run "ti_$v" "$v"
  run "mi_$v" "$v" $MOTOR
done
run masses 300 $MOTOR --set irregularity.spectrum=none --set drive.traction=0 --set drive.mesh_variation=0
run traction 300 $MOTOR --set irregularity.spectrum=none --set drive.mesh_variation=0
run half 300 $MOTOR --set irregularity.spectrum=none --set run.dt_s=1.388e-5

# q FILTER NAME: one number of a summary, 4 significant digits
q() { jq -r "$1" "$tmp/$2/summary.json" | xargs printf '%.4g'; }
mesh_hz=$(q '.drive.mesh_hz' m_300)
res_n=$(q '.drive.train_resistance_n' m_300)
pow=$(q '[.drive.wheelsets[].motor_power_w.mean] | add / 1e3' m_300)
mrms=$(q '[.drive.wheelsets[].mesh_force_n.rms] | add / 4' m_300)
mmean=$(q '[.drive.wheelsets[].mesh_force_n.mean] | add / 4' m_300)
mpk=$(q '[.drive.wheelsets[].mesh_force_n.peak] | add / 4' m_300)
rt=$(q '.model.simulated_per_wall' mi_300)
rtt=$(q '.model.simulated_per_wall' ti_300)
peak=$(jq -r '.spectrum_box0.box_acc_m_s2[] | "\(.f_hz | round) Hz (\(.amplitude * 100 | round / 100) m/s²)"' \
  "$tmp/m_300/summary.json" | paste -sd ';' | sed 's/;/; /g')
peak_t=$(jq -r '.spectrum_box0.box_acc_m_s2[] | "\(.f_hz | round) Hz (\(.amplitude * 100 | round / 100) m/s²)"' \
  "$tmp/t_300/summary.json" | paste -sd ';' | sed 's/;/; /g')

# ---- steady temperatures (hotbox run cases/default.ini, MESH level, default coarse) ----
MESH=${MESH:-coarse}
# steady NAME SPEED ARGS...: a coupled steady run, summary and nodes in $tmp/NAME
steady() {
  local name=$1 speed=$2
  shift 2
  "$HB" run cases/default.ini --quiet --set case.mesh_level="$MESH" --set speed_kmh="$speed" \
    --set heat.cache_dir="$tmp/cache" "$@" --out "$tmp/$name" >/dev/null
}
# sensor NAME: the recording's sensor (mean of r3 and r13, the top of the box), deg C
sensor() { awk -F, '$1 == "r3" || $1 == "r13" { s += $6; n++ } END { printf "%.2f", s / n }' "$tmp/$1/nodes.csv"; }
hot() { jq -r '.parts_temp_c.outer_ring.max | . * 100 | round / 100' "$tmp/$1/summary.json"; }
pw() { jq -r '.friction_power_w | round' "$tmp/$1/summary.json"; }
gin() { jq -r '(.gearbox.into_this_box_w // 0) * 10 | round / 10' "$tmp/$1/summary.json"; }
for v in 200 300; do
  steady "T_$v" "$v"
  for b in 0 1; do
    steady "M${b}_$v" "$v" $MOTOR --set heat.box=$b
    steady "L${b}_$v" "$v" $MOTOR --set heat.box=$b --set heat.gearbox=0
  done
done
gbt=$(jq -r '.gearbox.temp_c * 10 | round / 10' "$tmp/M0_300/summary.json")
gbl=$(jq -r '.gearbox.loss_w | round' "$tmp/M0_300/summary.json")
gba=$(jq -r '.gearbox.into_axle_w | round' "$tmp/M0_300/summary.json")
# srow LABEL NAME: sensor, outer ring max, friction power, gearbox heat into this box
srow() { echo "| $1 | $(sensor "$2") | $(hot "$2") | $(pw "$2") | $(gin "$2") |"; }
# split V: bearing 1 - bearing 2 at the sensor, its loads' and its gearbox's shares
split() {
  awk -v v="$1" -v m0="$(sensor "M0_$1")" -v m1="$(sensor "M1_$1")" -v l0="$(sensor "L0_$1")" \
    -v l1="$(sensor "L1_$1")" -v t="$(sensor "T_$1")" \
    'BEGIN { printf "| %s km/h | %+.2f | %+.2f | %+.2f | %+.2f |\n", v, m0 - m1, l0 - l1, \
             (m0 - m1) - (l0 - l1), m1 - t }'
}

# ratio NAME FIELD: bearing 1 / bearing 2 - 1 in %, mean over the wheelsets
ratio() {
  jq -r --arg f "$2" '([range(0; 4) as $j | .boxes[2 * $j][$f].'"$3"'] | add) /
    ([range(0; 4) as $j | .boxes[2 * $j + 1][$f].'"$3"'] | add) - 1 | . * 1e4 | round / 100' \
    "$tmp/$1/summary.json"
}
rr300=$(ratio m_300 bearing_force_n rms)
rq300=$(ratio mi_300 max_roller_n peak)
rq200=$(ratio mi_200 max_roller_n peak)
rm=$(ratio masses bearing_force_n rms)
dt300=$(awk -v a="$(sensor M0_300)" -v b="$(sensor M1_300)" 'BEGIN { printf "%.2f", a - b }')
dt200=$(awk -v a="$(sensor M0_200)" -v b="$(sensor M1_200)" 'BEGIN { printf "%.2f", a - b }')
dg300=$(awk -v a="$(sensor M0_300)" -v b="$(sensor L0_300)" 'BEGIN { printf "%.2f", a - b }')
dmt=$(awk -v a="$(sensor M1_300)" -v b="$(sensor T_300)" 'BEGIN { printf "%.1f", a - b }')

{
  echo "# The motor car: traction transmission, bearing 1 against bearing 2 (issue 13)"
  echo
  echo "Generated by \`tests/bench/motor_car.sh\` ($(date -u +%F), $(git rev-parse --short HEAD))."
  echo "\`hotbox dynamics cases/dynamics.ini\` (100 m after a 20 m run-in, 5 kHz output) with"
  echo "\`--set vehicle.file=../loads/vehicles/motor.ini\` for the motor car. Bearing 1 is the"
  echo "gear side (boxes 2j, the left wheels), bearing 2 the other (boxes 2j + 1); each figure is"
  echo "the mean over the car's four wheelsets. Roller: the peak over the run of the largest"
  echo "roller load of the box (the roller–outer raceway contact force)."
  echo
  echo "## 1. Bearing loads, ours beside seed 000"
  echo
  echo "| run | bearing 1 RMS kN | bearing 2 RMS kN | 1 / 2 | roller 1 kN | roller 2 kN | 1 / 2 | dt s |"
  echo "|---|---|---|---|---|---|---|---|"
  row "trailer, 300 km/h, smooth" t_300
  row "motor, 300 km/h, smooth (traction transmission only)" m_300
  echo "| *seed 000 §5.2, traction only, 300 km/h* | *65.5* | *61.7* | *+6.16 %* | | | | |"
  row "trailer, 300 km/h, irregularity" ti_300
  row "motor, 300 km/h, irregularity" mi_300
  echo "| *seed 000 §5.2, traction + irregularity, 300 km/h* | *66.5* | *62.9* | *+5.72 %* | | | *+10.5 %* | |"
  row "trailer, 200 km/h, smooth" t_200
  row "motor, 200 km/h, smooth" m_200
  row "trailer, 200 km/h, irregularity" ti_200
  row "motor, 200 km/h, irregularity" mi_200
  echo "| *seed 000 Fig. 18, 200 km/h* | | | | | | *+13.5 %* | |"
  echo
  echo "## 2. Where the difference comes from (300 km/h, smooth)"
  echo
  echo "| run | bearing 1 RMS kN | bearing 2 RMS kN | 1 / 2 | roller 1 kN | roller 2 kN | 1 / 2 | dt s |"
  echo "|---|---|---|---|---|---|---|---|"
  row "trailer" t_300
  row "the drive's masses only (traction 0, constant mesh stiffness)" masses
  row "+ traction" traction
  row "+ the mesh stiffness's variation (the motor car)" m_300
  row "the motor car at dt / 2" half
  echo
  echo "## 3. The drive train at 300 km/h"
  echo
  echo "- Mesh frequency z_g V / (2π r0) = $mesh_hz Hz (85 teeth on set A's 0.43 m wheel; seed 000's"
  echo "  0.46 m wheel gives 2451 Hz with the same gear, its measured 2448–2451 Hz)."
  echo "- Box 0's vertical acceleration, largest spectral peaks (every time step): motor $peak;"
  echo "  trailer $peak_t."
  echo "- Train resistance $res_n N (Davis, 447 t); the car's four rotors deliver $pow kW in all."
  echo "- Mesh force mean $mmean N, RMS $mrms N, peak $mpk N per wheelset."
  echo "- Real time: $rt simulated s per wall s with irregularity (trailer: $rtt), one core."
  echo
  echo "## 4. Steady temperatures, 20 °C ($MESH mesh, \`hotbox run cases/default.ini\`)"
  echo
  echo "Each box is its own run on its own loads (\`--set heat.box=0\`: bearing 1, \`=1\`: bearing 2"
  echo "of the leading wheelset). The gearbox (src/heat/heat_gearbox.c, loads/films.ini [gearbox]):"
  echo "at 300 km/h it loses $gbl W (2 % of the wheelset's traction power, η = 0.98) and runs at"
  echo "$gbt °C; $gba W enter the axle at the gear seat, most of which the axle body loses to the air"
  echo "before the wheel hub. Sensor: the mean of r3 and r13 (the top of the box)."
  echo
  echo "| run | sensor °C | outer ring max °C | friction W | gearbox heat into the box W |"
  echo "|---|---|---|---|---|"
  for v in 200 300; do
    srow "trailer, box 0, $v km/h" "T_$v"
    srow "motor, bearing 1 (gear side), $v km/h" "M0_$v"
    srow "motor, bearing 2, $v km/h" "M1_$v"
    srow "motor, bearing 1, gearbox heat off, $v km/h" "L0_$v"
    srow "motor, bearing 2, gearbox heat off, $v km/h" "L1_$v"
  done
  echo
  echo "| speed | bearing 1 − 2 at the sensor, K | the loads' share | the gearbox's share | motor bearing 2 − trailer, K |"
  echo "|---|---|---|---|---|"
  split 200
  split 300
  echo "| *seed 000 §6.2, §7.2 (measured)* | *bearing 1 hotter, the gap larger at 300 km/h* | | | *motor maxima 82 °C, trailer 69.8 °C over 35 days* |"
  echo
  echo "## 5. Reading: ours beside the seed's"
  echo
  echo "- **Direction: as the seed.** On the motor car bearing 1 carries more than bearing 2"
  echo "  (RMS +$rr300 % at 300 km/h) and runs hotter ($dt200 K at 200 km/h, $dt300 K at 300 km/h:"
  echo "  the gap grows with speed, as seed 000 §7.2 observed); on the trailer both are alike."
  echo "- **Size: smaller than the seed's, and we do not tune it.** Seed 000 reports +6.2 % (RMS)"
  echo "  and +10.5 / +13.5 % (roller–outer raceway force at 300 / 200 km/h); ours +$rr300 % and"
  echo "  +$rq300 / +$rq200 %. Almost all of ours is static (+$rm % with the drive's masses"
  echo "  alone): the motor hangs 0.1 m towards the gear side and the gearbox's hanger share sits"
  echo "  there. Traction and the mesh's varying stiffness add less than 0.1 %: the mesh force"
  echo "  (a 2622 Hz line in the box acceleration) goes mostly into the wheels and the rails through"
  echo "  the stiff axle, not through the soft primary springs that set the journals' loads. The"
  echo "  seed attributes its difference to \"structural stiffness\" in a drive-train model whose"
  echo "  parameters it does not publish; ours are marked \"ours\" in loads/vehicles/motor.ini and"
  echo "  the difference scales with the motor's lateral offset and the drive's masses, which a"
  echo "  manufacturer's table would settle."
  echo "- **Why a rigid axle (the issue's \"equivalent stiffness split\"):** the journals' loads are"
  echo "  set by the primary springs (1.17 MN/m) that hold the boxes; a bending axle would move the"
  echo "  quasi-static split by the ratio of that spring to the axle's own stiffness at the journal,"
  echo "  3 EI / a^3 ~ 2.4 GN/m for the hollow 0.19 / 0.06 m axle and the 0.25 m overhang beyond"
  echo "  the wheel (EI = 1.3e7 N m^2): 5e-4. The rigid wheelset is that limit. What it leaves out"
  echo "  is the axle's own bending modes (of order 100 Hz), a dynamic path for the mesh force."
  echo "- **The gearbox's heat is a small share:** $dg300 K of bearing 1's excess at 300 km/h. The"
  echo "  axle body, turning in the underfloor air, loses most of what the gear hub passes it"
  echo "  before it reaches the wheel hub; the press fit and the gear's own conduction limit the"
  echo "  flow to a few hundred watts."
  echo "- **Motor against trailer:** the motor car's bearing 2 runs $dmt K above the trailer's at"
  echo "  300 km/h (motors, gearboxes and gear wheels add about 5 t, 3.8 t of it through the bearings). Seed 000's recorded maxima"
  echo "  differ by 12 K (82 against 69.8 °C), but those are recordings over 35 days of service"
  echo "  (cars, loads, wheels and lubrication differ), not steady states of one speed, and"
  echo "  this report's steady temperatures are not compared with recordings (a service run"
  echo "  does not stay at one speed long enough to settle; \`hotbox transient\` and"
  echo "  \`hotbox compare\` are the tools for that)."
} >"$out.tmp"
mv "$out.tmp" "$out"
echo "wrote $out"
