#!/usr/bin/env bash
# The coupled transient with dense output (issue 14, lever 5): `hotbox transient` over a
# profile, IDA stopping only at the profile's points and snapshots and interpolating the
# history rows (IDAGetDky), against a peer build that stops at every row (BASE_BUILD, with
# its sources BASE_SRC), measured in the same session: medians of RUNS runs of wall time,
# IDA steps, factorisations, and the largest difference of the two histories at any node.
# Writes results/bench/coupled-dense.md (OUT= another file). Not a test: about 10 minutes on
# 2 cores with the defaults (coarse mesh, the 50-minute profile of test_run_rom).
#   BASE_SRC=/tmp/wbase BASE_BUILD=/tmp/bbase tests/bench/transient_dense.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=$(pwd)
BUILD=${BUILD:-build}
case $BUILD in /*) ;; *) BUILD=$SRC/$BUILD ;; esac
RUNS=${RUNS:-3}
LEVEL=${LEVEL:-coarse}
OUT=${OUT:-results/bench/coupled-dense.md}
: "${BASE_BUILD:?set BASE_BUILD (a build that stops at every row) and BASE_SRC}"
: "${BASE_SRC:?set BASE_SRC}"
cmake --build "$BUILD" -j"$(nproc)" --target hotbox >/dev/null
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
PROFILE=${PROFILE:-$W/p50.csv}
[ -f "$PROFILE" ] || printf 'time_s,speed_kmh,ambient_c\n0,0,15\n300,0,15\n900,300,15\n2100,300,15\n2400,0,15\n3000,0,15\n' > "$PROFILE"
SETS=(--set "case.mesh_level=$LEVEL" --set run.distance_m=30 --set run.run_in_m=10)
median() { sort -g | awk '{a[NR]=$1} END{print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }
timed() { # label, source dir, hotbox
  local label=$1 src=$2 hb=$3 t0 t1
  for i in $(seq "$RUNS"); do
    t0=$(date +%s.%N)
    (cd "$src" && "$hb" transient cases/default.ini "${SETS[@]}" --set "heat.cache_dir=$W/cache" \
       --profile "$PROFILE" --out "$W/$label$i" --quiet)
    t1=$(date +%s.%N)
    echo "$(awk -v a="$t0" -v b="$t1" 'BEGIN{printf "%.2f", b-a}') $(jq -r '"\(.ida.steps) \(.ida.factorizations)"' "$W/$label$i/summary.json")"
  done > "$W/$label.times"
}
# warm the dynamics cache once, then alternate nothing: each build's runs back to back
(cd "$SRC" && "$BUILD/hotbox" transient cases/default.ini "${SETS[@]}" --set "heat.cache_dir=$W/cache" \
   --profile "$PROFILE" --out "$W/warm" --quiet)
timed base "$BASE_SRC" "$BASE_BUILD/hotbox"
timed dense "$SRC" "$BUILD/hotbox"
maxdiff=$(python3 - "$W/base1/history.csv" "$W/dense1/history.csv" <<'EOF'
import csv, sys
def rows(p):
    r = list(csv.reader(l for l in open(p) if not l.startswith('#')))
    return r[0], {row[0]: row for row in r[1:]}
ha, a = rows(sys.argv[1]); hb, b = rows(sys.argv[2])
cols = [c for c in ha if c not in ('time_s', 'speed_kmh', 'ambient_c', 'power_w') and c in hb]
m, where = 0.0, ''
for t, ra in a.items():
    if t not in b: continue
    for c in cols:
        d = abs(float(ra[ha.index(c)]) - float(b[t][hb.index(c)]))
        if d > m: m, where = d, f'{c} at {float(t):.0f} s'
print(f'{m:.4f} K ({where})')
EOF
)
row() { # label, what
  local f=$W/$1.times
  echo "| $2 | $(cut -d' ' -f1 "$f" | median) | $(cut -d' ' -f1 "$f" | tr '\n' ' ') | $(cut -d' ' -f2 "$f" | median) | $(cut -d' ' -f3 "$f" | median) |"
}
{
  echo "# The coupled transient with dense output (issue 14, lever 5)"
  echo
  echo "- machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs); $(date -u '+%Y-%m-%d %H:%M UTC')"
  echo "- command: \`hotbox transient cases/default.ini ${SETS[*]} --profile $(basename "$PROFILE") --quiet\` (tests/bench/transient_dense.sh), RUNS=$RUNS each, the dynamics cache warm"
  echo "- peer (stops at every history row): $BASE_BUILD/hotbox, sources $BASE_SRC ($(git -C "$BASE_SRC" rev-parse --short HEAD 2>/dev/null || echo '?')); this build: $(git rev-parse --short HEAD)"
  echo "- load average at the end: $(cut -d' ' -f1-3 /proc/loadavg)"
  echo
  echo "| build | wall s (median) | runs | IDA steps | factorisations |"
  echo "|---|---|---|---|---|"
  row base "stops at every row (peer)"
  row dense "dense output"
  echo
  echo "Largest difference of the two histories at any node and row: $maxdiff."
} > "$OUT"
cat "$OUT"
