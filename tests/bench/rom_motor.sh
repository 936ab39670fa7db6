#!/usr/bin/env bash
# The motor car's ROM against its full transient (results/validation/rom.md §2d, "The motor car
# in the fleet"): coarse default on motor.ini, test_run_rom's 50-minute profile P50 (5 min
# standing, run-up to 300 km/h in 10 min, 20 min cruising, braking in 5 min, 10 min standing,
# 15 C), for bearing 1 (box 0, the gear side) and bearing 2 (box 1). The largest |ROM - full|
# per node is in WORK/R<box>/summary.json (against_full). About 20 min on 2 cores.
#   BUILD=build WORK=/tmp/rommotor tests/bench/rom_motor.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
B=${BUILD:-build}
W=${WORK:-$(mktemp -d)}
mkdir -p "$W"
printf 'time_s,speed_kmh,ambient_c\n0,0,15\n300,0,15\n900,300,15\n2100,300,15\n2400,0,15\n3000,0,15\n' > "$W/p50.csv"
S=(--set case.mesh_level=coarse --set run.distance_m=30 --set run.run_in_m=10
   --set "heat.cache_dir=$W/cache" --set vehicle.file=../loads/vehicles/motor.ini)
for box in 0 1; do
  "$B/hotbox" transient cases/default.ini "${S[@]}" --set heat.box=$box --profile "$W/p50.csv" \
    --out "$W/T$box" --quiet
  "$B/hotbox" rom cases/default.ini "${S[@]}" --set heat.box=$box --profile "$W/p50.csv" \
    --compare "$W/T$box/history.csv" --out "$W/R$box" --quiet
  jq -c --arg b "$box" '.against_full | {box: $b, any_node_k: .max_abs_error_k, node: .worst_node,
    at_s: .worst_at_s, r3_k: .max_abs_error_by_node_k.r3, r13_k: .max_abs_error_by_node_k.r13}' \
    "$W/R$box/summary.json"
done
