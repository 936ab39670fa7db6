#!/usr/bin/env bash
# The 7-case flat-length study (0:10:60 mm at 300 km/h, cases/default.ini, medium mesh) run
# four ways (issue 10, "Benchmark"): 7 separate `hotbox run`s, `hotbox study` serial,
# `--jobs 2`, `mpirun -np 2`; wall time and time per case, medians of RUNS runs, the
# dynamics cache warm for all four (filled once first, its cost reported apart). Writes
# results/bench/study.md. Not a test: about 15 minutes on 2 cores with RUNS=3.
#   tests/bench/study.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
BUILD=${BUILD:-build}
RUNS=${RUNS:-3}
HB=$(pwd)/$BUILD/hotbox
cmake --build "$BUILD" -j"$(nproc)" --target hotbox >/dev/null
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
FLATS="0 10 20 30 40 50 60"
S=(--set "heat.cache_dir=$W/cache" --quiet)
median() { sort -g | awk '{a[NR]=$1} END{print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }
now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN{printf "%.2f", b-a}'; }
# fill the dynamics cache with a first study (timed: what a user's first study also pays)
t0=$(now)
"$HB" study cases/default.ini "${S[@]}" --vary flat.length_mm=0:10:60 --out "$W/fill" >/dev/null
t_fill=$(since "$t0")
mpi=0
"$HB" --version | grep -q "MPI: *built in" && command -v mpirun >/dev/null && mpi=1
for i in $(seq "$RUNS"); do
  t0=$(now)
  for f in $FLATS; do "$HB" run cases/default.ini "${S[@]}" --set flat.length_mm=$f --out "$W/sep$i/$f"; done
  since "$t0" >> "$W/separate.times"; echo >> "$W/separate.times"
  t0=$(now); "$HB" study cases/default.ini "${S[@]}" --vary flat.length_mm=0:10:60 --out "$W/serial$i"
  since "$t0" >> "$W/serial.times"; echo >> "$W/serial.times"
  t0=$(now); "$HB" study cases/default.ini "${S[@]}" --vary flat.length_mm=0:10:60 --jobs 2 --out "$W/jobs$i"
  since "$t0" >> "$W/jobs2.times"; echo >> "$W/jobs2.times"
  if [ $mpi -eq 1 ]; then
    t0=$(now)
    mpirun --oversubscribe -np 2 -x OPENBLAS_NUM_THREADS=1 "$HB" study cases/default.ini "${S[@]}" \
      --vary flat.length_mm=0:10:60 --out "$W/mpi$i"
    since "$t0" >> "$W/mpi.times"; echo >> "$W/mpi.times"
  fi
done
same() { cmp -s "$W/serial1/study.csv" "$1" && echo "identical" || echo "DIFFERS"; }
# the largest node difference between the study and the separate runs
maxdiff=$(for f in $FLATS; do
  c=$(printf 'c%03d' $((f / 10)))
  awk -F, -v c="$c" 'NR==FNR{if(FNR>1)s[$1]=$6;next} FNR==1{for(j=1;j<=NF;j++)h[j]=$j;next}
    $1==c{m=0;for(j=1;j<=NF;j++) if(h[j] in s){d=$j-s[h[j]];if(d<0)d=-d;if(d>m)m=d}; print m}' \
    "$W/sep1/$f/nodes.csv" "$W/serial1/study.csv"
done | sort -g | tail -1)
iters_sep=$(for f in $FLATS; do jq .coupling_iterations "$W/sep1/$f/summary.json"; done | awk '{s+=$1} END{print s}')
iters_study=$(awk -F, 'NR==1{for(j=1;j<=NF;j++) if($j=="coupling_iterations") k=j; next} {s+=$k} END{print s}' "$W/serial1/study.csv")
row() { # label, file
  local m; m=$(median < "$W/$2.times")
  echo "| $1 | $m | $(awk -v m="$m" 'BEGIN{printf "%.1f", m/7}') | $(tr '\n' ' ' < "$W/$2.times") |"
}
sep=$(median < "$W/separate.times"); ser=$(median < "$W/serial.times"); j2=$(median < "$W/jobs2.times")
out=results/bench/study.md
mkdir -p results/bench
{
  echo "# hotbox study: the 7-case flat-length study four ways (issue 10)"
  echo
  echo "- command: \`tests/bench/study.sh\` (RUNS=$RUNS): cases/default.ini (medium mesh, 150 108 cells, 300 km/h, 20 °C), \`--vary flat.length_mm=0:10:60\`"
  echo "- machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(free -g | awk '/Mem/{print $2}') GiB; load average at the end: $(cut -d' ' -f1-3 /proc/loadavg)"
  echo "- $("$HB" --version | sed -n 2p | sed 's/^ *//'); separate runs and the serial study use OpenBLAS's threads (2); \`--jobs 2\` gives the first case (which the others wait for) 2 threads and the later ones 1 each, and the idle worker loads the case meanwhile; \`mpirun\` runs with OPENBLAS_NUM_THREADS=1"
  echo "- the dynamics cache is warm for all four ways; it was filled by a first serial study, which took $t_fill s with the 7 dynamics runs"
  echo
  echo "| way | median wall s | s per case | runs s |"
  echo "|---|---|---|---|"
  row "7 separate \`hotbox run\`" separate
  row "\`hotbox study\` serial" serial
  row "\`hotbox study --jobs 2\`" jobs2
  [ $mpi -eq 1 ] && row "\`mpirun -np 2 hotbox study\`" mpi
  echo
  awk -v a="$ser" -v b="$sep" 'BEGIN{printf "Serial study / separate runs = %.2f (the goal: at most 0.5).\n", a/b}'
  awk -v a="$ser" -v b="$j2" 'BEGIN{printf "Speed-up of --jobs 2 over serial on 2 cores = %.2f.\n", a/b}'
  [ $mpi -eq 1 ] && awk -v a="$ser" -v b="$(median < "$W/mpi.times")" 'BEGIN{printf "Speed-up of mpirun -np 2 over serial = %.2f.\n", a/b}'
  echo
  echo "Coupling iterations: $iters_sep in the separate runs (each from 40 °C), $iters_study in the study (each case from its predecessor's field)."
  echo "The study's temperatures against the separate runs: at most $maxdiff K apart (the coupling tolerance is 0.01 K)."
  echo "Why --jobs 2 gains little on 2 cores: the first case (the root of the warm-start tree, a cold start, about 40 % of the serial time) runs alone, and a later case's cost is one numeric factorisation (BLAS-bound: 2 threads in series do about as well as 1 thread each in parallel). mpirun pays MPI's start-up and runs every rank on one thread without the preload. Larger studies parallelise better: the root's share falls as 1/cases."
echo "study.csv of \`--jobs 2\`: $(same "$W/jobs1/study.csv")$( [ $mpi -eq 1 ] && echo "; of \`mpirun -np 2\`: $(same "$W/mpi1/study.csv")") (against the serial study)."
} > "$out.tmp"
mv "$out.tmp" "$out"
cat "$out"
