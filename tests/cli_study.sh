#!/usr/bin/env bash
# hotbox study on the coarse ABB mesh of cases/default.ini with a short dynamics window: a
# 3-case speed study equals three separate `hotbox run`s to the coupling tolerance (0.01 K);
# a 5-case ambient study run serially, with --jobs 2, interrupted by SIGINT, by SIGTERM
# (--jobs 2) and by SIGKILL
# and rerun, and (when MPI is built in) under mpirun -np 2 gives the same study.csv (every
# temperature printed to 1e-9 K) and never recomputes a finished case; bad --vary specs
# fail before any case runs, naming the problem.
set -u
. "$(dirname "$0")/testlib.sh"
B=(--set case.mesh_level=coarse --set run.distance_m=30 --set run.run_in_m=10
   --set "heat.cache_dir=$T/cache" --quiet)
absle() { awk -v a="$1" -v t="$2" 'BEGIN{exit !((a < 0 ? -a : a) <= t)}'; }
# max |study.csv node - nodes.csv temp_c| of case $1 over the named nodes
node_diff() {
  awk -F, -v c="$1" 'NR==FNR{if(FNR>1)s[$1]=$6;next} FNR==1{for(j=1;j<=NF;j++)h[j]=$j;next}
    $1==c{m=0;for(j=1;j<=NF;j++) if(h[j] in s){d=$j-s[h[j]];if(d<0)d=-d;if(d>m)m=d}; print m}' "$2" "$3"
}
mtimes() { for d in "$1"/cases/c*[0-9]/; do stat -c '%n %Y.%y' "$d/row.csv"; done | sort; }

# 1. three speeds (a dynamics key: each case its own loads) against separate runs
if "$HOTBOX" study "$CASE" "${B[@]}" --vary speed_kmh=200,250,300 --out "$T/speed"; then
  ok "speed study exits 0"
  [ "$(($(wc -l < "$T/speed/study.csv") - 1))" -eq 3 ] && ok "study.csv has 3 rows" || bad "study.csv rows"
  head -1 "$T/speed/study.csv" | grep -q '^case,run.speed_kmh,status,.*,r6,.*rollers_i_mean_c,.*friction_inside_w,.*damping_outside_w,.*coupling_iterations' &&
    ok "study.csv columns: varied key, nodes, parts, friction and damping per row, iterations" || bad "study.csv header"
  for i in 0 1 2; do
    v=$((200 + 50 * i))
    "$HOTBOX" run "$CASE" "${B[@]}" --set speed_kmh=$v --out "$T/run$v" || bad "run $v"
    d=$(node_diff "c00$i" "$T/run$v/nodes.csv" "$T/speed/study.csv")
    absle "$d" 0.01 && ok "case c00$i ($v km/h) = hotbox run to $d K (<= 0.01)" || bad "case c00$i differs from run by $d K"
  done
  ls "$T/speed/plots/"run.speed_kmh_*.png >/dev/null 2>&1 && ok "plots against speed" || bad "no plots"
  [ "$(jq -r '.cases | map(.status) | unique | join(",")' "$T/speed/study.json")" = done ] &&
    [ -n "$(jq -r .hotbox_version "$T/speed/study.json")" ] && ok "study.json: version, every case done" || bad "study.json"
else
  bad "speed study failed"
fi

# 2. five ambients: serial, --jobs 2, SIGINT, SIGKILL, MPI
A=("$CASE" "${B[@]}" --vary ambient_c=0:10:40)
"$HOTBOX" study "${A[@]}" --out "$T/serial" && ok "serial ambient study" || bad "serial study"
[ "$(jq -r '[.cases[] | select(.predecessor != null)] | length' "$T/serial/study.json")" -eq 4 ] &&
  ok "four cases warm-started from a finished neighbour" || bad "predecessors"
"$HOTBOX" study "${A[@]}" --jobs 2 --out "$T/jobs2" && cmp -s "$T/serial/study.csv" "$T/jobs2/study.csv" &&
  ok "--jobs 2: study.csv identical to serial" || bad "--jobs 2 differs"

# signal a study once its first case (c002, the middle value: every other waits for it) is kept
signal_after_first() { # signal, dir, then study arguments
  local sig=$1 dir=$2; shift 2
  "$HOTBOX" study "$@" --out "$dir" &
  local pid=$!
  for _ in $(seq 1500); do [ -s "$dir/cases/c002/row.csv" ] && break; sleep 0.2; done
  kill -s "$sig" $pid
  wait $pid
}
signal_after_first INT "$T/int" "${A[@]}"
rc=$?
n=$(ls -d "$T/int/cases/"c*[0-9] 2>/dev/null | wc -l)
[ $rc -eq 130 ] && [ "$n" -ge 1 ] && [ "$n" -lt 5 ] && ok "SIGINT: exit 130 with $n of 5 cases kept" || bad "SIGINT: rc $rc, $n cases"
before=$(mtimes "$T/int")
"$HOTBOX" study "${A[@]}" --out "$T/int" && ok "rerun after SIGINT" || bad "rerun after SIGINT"
[ "$(mtimes "$T/int" | grep -F -f <(echo "$before"))" = "$before" ] && ok "finished cases not recomputed" || bad "finished cases rewritten"
cmp -s "$T/serial/study.csv" "$T/int/study.csv" && ok "after SIGINT + rerun: study.csv identical" || bad "SIGINT rerun differs"

# SIGTERM (what a batch system sends) on a parallel study: the workers stop as on Ctrl-C
signal_after_first TERM "$T/term" "${A[@]}" --jobs 2
rc=$?
n=$(ls -d "$T/term/cases/"c*[0-9] 2>/dev/null | wc -l)
[ $rc -eq 130 ] && [ "$n" -ge 1 ] && [ "$n" -lt 5 ] && ok "SIGTERM (--jobs 2): exit 130 with $n of 5 cases kept" || bad "SIGTERM: rc $rc, $n cases"
"$HOTBOX" study "${A[@]}" --jobs 2 --out "$T/term" && cmp -s "$T/serial/study.csv" "$T/term/study.csv" &&
  ok "after SIGTERM + rerun: study.csv identical" || bad "SIGTERM rerun differs"
[ -z "$(ls -d "$T/term/cases/"*.part 2>/dev/null)" ] && [ ! -e "$T/term/.lock" ] && ok "SIGTERM: no partial case, no lock left" || bad "SIGTERM left a partial case or the lock"

signal_after_first KILL "$T/kill" "${A[@]}" --jobs 2 2>/dev/null
n=$(ls -d "$T/kill/cases/"c*[0-9] 2>/dev/null | wc -l)
[ "$n" -ge 1 ] && [ "$n" -lt 5 ] && ok "SIGKILL with $n of 5 cases finished" || bad "SIGKILL: $n cases finished"
before=$(mtimes "$T/kill")
"$HOTBOX" study "${A[@]}" --jobs 2 --out "$T/kill" && ok "rerun after SIGKILL" || bad "rerun after SIGKILL"
[ "$(mtimes "$T/kill" | grep -F -f <(echo "$before"))" = "$before" ] && ok "finished cases not recomputed" || bad "finished cases rewritten"
cmp -s "$T/serial/study.csv" "$T/kill/study.csv" && ok "after SIGKILL + rerun: study.csv identical" || bad "SIGKILL rerun differs"
[ -z "$(ls -d "$T/kill/cases/"*.part 2>/dev/null)" ] && ok "no partial case left" || bad "partial case left"

if "$HOTBOX" --version | grep -q "MPI: *built in"; then
  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
  # against a serial study on one BLAS thread too: CHOLMOD's supernodal BLAS rounds differently
  # with another thread count (1e-12 K, enough to flip a printed 1e-9 K digit)
  OPENBLAS_NUM_THREADS=1 "$HOTBOX" study "${A[@]}" --out "$T/serial1" || bad "serial study, 1 BLAS thread"
  mpirun --oversubscribe -np 2 -x OPENBLAS_NUM_THREADS=1 "$HOTBOX" study "${A[@]}" --out "$T/mpi" &&
    cmp -s "$T/serial1/study.csv" "$T/mpi/study.csv" && ok "mpirun -np 2: study.csv identical to serial" || bad "mpirun differs"
else
  echo "skip mpirun: MPI not built in"
fi

# 3. a transient study: each node's maximum and end value from the case's history.csv
printf 'time_s,speed_kmh,ambient_c\n0,0,20\n300,300,20\n600,300,20\n' > "$T/prof.csv"
if "$HOTBOX" study "$CASE" "${B[@]}" --set transient.speeds_kmh=0,300 --set transient.history_every_s=100 \
     --vary flat.length_mm=30 --profile "$T/prof.csv" --out "$T/tr"; then
  h=$T/tr/cases/c000/history.csv
  col=$(head -1 "$h" | tr , '\n' | grep -nx r6 | cut -d: -f1)
  want_max=$(awk -F, -v c="$col" 'NR>1 && (m == "" || $c > m) {m = $c} END{print m}' "$h")
  want_end=$(tail -1 "$h" | cut -d, -f"$col")
  got=$(awk -F, 'NR==1{for(i=1;i<=NF;i++){if($i=="r6_max")a=i; if($i=="r6_end")b=i}; next} {print $a, $b}' "$T/tr/study.csv")
  absle "$(awk -v g="${got% *}" -v w="$want_max" 'BEGIN{print g-w}')" 1e-9 &&
    absle "$(awk -v g="${got#* }" -v w="$want_end" 'BEGIN{print g-w}')" 1e-9 &&
    ok "transient study: r6 max / end $got = history.csv's" || bad "transient r6 $got vs $want_max $want_end"
else
  bad "transient study failed"
fi
expect_fail "ambient with --profile" "the profile gives the speed and the ambient" "cases study.csv" \
  "$HOTBOX" study "$CASE" "${B[@]}" --vary ambient_c=0,10 --profile "$T/prof.csv" --out "$T/o"

# 4. a case that fails is recorded and the study goes on (max_iter 1: the coupling cannot settle)
"$HOTBOX" study "$CASE" "${B[@]}" --vary heat.max_iter=1,30 --out "$T/fail"
rc=$?
st=$(awk -F, 'NR>1{print $3}' "$T/fail/study.csv" | tr '\n' ' ')
[ $rc -eq 3 ] && [ "$st" = "failed done " ] && grep -q "did not settle" "$T/fail/study.csv" &&
  [ "$(jq -r '.cases[0].status' "$T/fail/study.json")" = failed ] &&
  ok "a failing case: exit 3, recorded with its error, the other case done" || bad "failing case: rc $rc, status '$st'"

# 5. bad specs fail before any case runs
for spec in "heat.no_such_key=1,2|heat.no_such_key" "speed_kmh=|no values" "speed_kmh=300:50:100|reversed" \
    "speed_kmh=100:0:300|step must be > 0" "speed_kmh=100:a:300|'a' is not a number" \
    "speed_kmh=fast,300|speed_kmh" "speed_kmh=1,,2|empty value" "speed_kmh 300|expected KEY=SPEC"; do
  expect_fail "--vary ${spec%%|*}" "${spec#*|}" "cases study.csv" "$HOTBOX" study "$CASE" "${B[@]}" --vary "${spec%%|*}" --out "$T/o"
done
expect_fail "grid of 10201 cases" "add --force" "cases study.csv" "$HOTBOX" study "$CASE" "${B[@]}" \
  --vary speed_kmh=0:1:100 --vary ambient_c=0:0.5:50 --out "$T/o"
expect_fail "same key twice" "varied twice" "cases" "$HOTBOX" study "$CASE" "${B[@]}" \
  --vary speed_kmh=1,2 --vary run.speed_kmh=3 --out "$T/o"
"$HOTBOX" study "$CASE" "${B[@]}" --vary ambient_c=0,10 --out "$T/serial" >/dev/null 2>&1
[ $? -ne 0 ] && ok "a directory holding another study is refused" || bad "other study accepted"
echo "$fails failed"
[ $fails -eq 0 ]
