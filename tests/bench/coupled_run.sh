#!/usr/bin/env bash
# The default case's steady coupled run, timed as a user runs it (issue 9, "Benchmark"):
# `hotbox run cases/default.ini` (medium mesh, dynamics cache warm) and `hotbox run --band`,
# medians of RUNS runs, against a peer build measured in the same session (BASE_BUILD: a
# build of an earlier commit, e.g. the one before the heat-path changes; its own
# cases/default.ini is used, BASE_SRC). Writes results/bench/coupled-run.md. Not a test:
# about 10 minutes on 2 cores.
# BASE_LABEL and NEW_LABEL name the two rows (defaults: issue 9's); OUT= another output file.
#   BASE_SRC=/tmp/old_src BASE_BUILD=/tmp/old_src/build tests/bench/coupled_run.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=$(pwd)
BUILD=${BUILD:-build}
case $BUILD in /*) ;; *) BUILD=$SRC/$BUILD ;; esac
RUNS=${RUNS:-3}
cmake --build "$BUILD" -j"$(nproc)" --target hotbox >/dev/null
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
median() { sort -g | awk '{a[NR]=$1} END{print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }
# time one run: wall seconds, then the summary's friction and coupling iterations
timed() { # label, source dir, hotbox, extra args...
  local label=$1 src=$2 hb=$3; shift 3
  local t0 t1
  (cd "$src" && "$hb" run cases/default.ini --set "heat.cache_dir=$W/cache_$label" --out "$W/warm_$label" --quiet "$@")
  for i in $(seq "$RUNS"); do
    t0=$(date +%s.%N)
    (cd "$src" && "$hb" run cases/default.ini --set "heat.cache_dir=$W/cache_$label" --out "$W/$label$i" --quiet "$@")
    t1=$(date +%s.%N)
    echo "$(awk -v a="$t0" -v b="$t1" 'BEGIN{printf "%.2f", b-a}') $(jq -r '"\(.friction_power_w) \(.coupling_iterations) \(.run_timings_s.fe_solves)"' "$W/$label$i/summary.json")"
  done > "$W/$label.times"
}
report() { # label, what
  local f=$W/$1.times
  echo "| $2 | $(cut -d' ' -f1 "$f" | median) | $(cut -d' ' -f1 "$f" | tr '\n' ' ') | $(cut -d' ' -f4 "$f" | median) | $(cut -d' ' -f3 "$f" | median) | $(cut -d' ' -f2 "$f" | median | xargs printf %.0f) |"
}
timed new "$SRC" "$BUILD/hotbox"
timed band "$SRC" "$BUILD/hotbox" --band
if [ -n "${BASE_BUILD:-}" ]; then
  timed base "${BASE_SRC:?set BASE_SRC with BASE_BUILD}" "$BASE_BUILD/hotbox"
fi
out=${OUT:-results/bench/coupled-run.md}
{
  echo "# The default case's steady coupled run (issue 9): wall time as a user runs it"
  echo
  echo "- command: \`tests/bench/coupled_run.sh\` (\`hotbox run cases/default.ini\`, medium mesh: 150 108 cells; the dynamics cache warm; medians of $RUNS runs)"
  echo "- machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(free -g | awk '/Mem/{print $2}') GiB; load average at the end: $(cut -d' ' -f1-3 /proc/loadavg)"
  echo "- $("$BUILD/hotbox" --version | sed -n 2p | sed 's/^ *//')"
  [ -n "${BASE_BUILD:-}" ] && echo "- peer: \`$BASE_BUILD/hotbox\` built from $(git -C "$BASE_SRC" log -1 --format='%h (%s)' | cut -c1-90), run in the same session on its own cases/default.ini"
  echo
  echo "| run | median wall s | runs s | FE solves s | coupling iterations | friction W |"
  echo "|---|---|---|---|---|---|"
  [ -n "${BASE_BUILD:-}" ] && report base "${BASE_LABEL:-before (×52 film factor, contact viscosity, grease-gap contacts)}"
  report new "${NEW_LABEL:-now (standard films, SKF at the outer ring, Hertz contacts, damping)}"
  report band "now, \`--band\` (nominal + low + high)"
  echo
  if [ -n "${BASE_BUILD:-}" ]; then
    awk -v a="$(cut -d' ' -f1 "$W/new.times" | median)" -v b="$(cut -d' ' -f1 "$W/base.times" | median)" \
      'BEGIN{printf "Ratio now / before = %.2f (the goal: at most 1.10).\n", a/b}'
  fi
  awk -v a="$(cut -d' ' -f1 "$W/band.times" | median)" -v b="$(cut -d' ' -f1 "$W/new.times" | median)" \
    'BEGIN{printf "Ratio --band / one run = %.2f (the goal: at most 3).\n", a/b}'
  echo "Issue 14's goal for one run: at most 8 s wall (now $(cut -d' ' -f1 "$W/new.times" | median) s)."
} > "$out.tmp"
mv "$out.tmp" "$out"
cat "$out"
