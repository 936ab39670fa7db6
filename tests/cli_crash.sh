#!/usr/bin/env bash
# hotbox against kills, a second process and changed inputs (issue 15), on the ABB mesh with
# coarser cells than [coarse] (29k nodes: see below) and a 720 s ramp, rows every 120 s, a
# snapshot and checkpoint every 240 s:
# 0. run SIGKILLed at a random point, run again: nodes.csv identical to an uninterrupted run,
#    no temporary file; two runs at once on one empty dynamics cache (one computes the
#    entry, the other waits and reads it); solve, run, study, dynamics, export-ccx and rom
#    refuse a directory another process
#    holds locked; run refuses an unusable --out before solving.
# 1. transient SIGKILLed twice at random points (a random fraction of the uninterrupted run's
#    wall time), then --resume (or a fresh start when no checkpoint was written yet) until
#    finished: the history has the uninterrupted run's rows (same times, none lost or
#    doubled) and temperatures within 0.002 K (a resume from a snapshot's checkpoint repeats
#    the same steps); no history.csv.part or temporary file is left.
# 2. SIGTERM as Ctrl-C: exit 130, history.csv and the checkpoint (the start's or the last
#    snapshot's, not after the stop) kept; --resume, SIGKILLed at a random point, and --resume
#    again finish it within 0.002 K of the uninterrupted run (every resume starts from a
#    checkpoint at which the uninterrupted run restarted IDA too); a second transient into
#    the same directory meanwhile refuses, naming the directory, exit 1.
# 3. --resume refused with another --set or another profile (naming which), with an edited
#    checkpoint (t_s = 1e12, -100, NaN; a temperature of 1e4 K), a truncated checkpoint
#    (expected / got bytes) and a history shorter than the checkpoint; history untouched.
set -u
. "$(dirname "$0")/testlib.sh"
tstart=$(date +%s.%N)
# the coarse level's n_theta (84: a multiple of 21 rollers and 4) with larger cells
sed -e '/^\[coarse\]/,/^\[medium\]/{s/^h_bearing_mm = .*/h_bearing_mm = 12/;s/^h_outer_mm = .*/h_outer_mm = 40/' \
    -e 's/^roller_core = .*/roller_core = 3/;s/^roller_rings = .*/roller_rings = 1/;s/^roller_axial = .*/roller_axial = 3/}' \
    "$SRC/mesh/abb.ini" > "$T/abb.ini"
S=(--set case.mesh_level=coarse --set "case.mesh=$T/abb.ini" --set run.distance_m=30
   --set run.run_in_m=10 --set "heat.cache_dir=$T/cache" --quiet)
printf 'time_s,speed_kmh,ambient_c\n0,0,20\n300,300,20\n720,300,22\n' > "$T/ramp.csv"
printf 'time_s,speed_kmh,ambient_c\n0,0,25\n300,300,25\n720,300,22\n' > "$T/other.csv"
TR=(--profile "$T/ramp.csv" "${S[@]}" --set transient.history_every_s=120
    --set transient.snapshot_every_s=240 --set transient.speeds_kmh=0,300)
le() { awk -v a="$1" -v t="$2" 'BEGIN{exit !(a <= t)}'; }
rnd() { awk -v s="$RANDOM" -v lo="$1" -v hi="$2" 'BEGIN{srand(s); printf "%.2f", lo + (hi - lo) * rand()}'; }
# max |difference| of the temperature columns of two histories (rows paired by line)
maxdiff() {
  paste -d, "$1" "$2" | awk -F, 'NR>1{n=NF/2; for(i=4;i<n;i++){d=$i-$(i+n); if(d<0)d=-d; if(d>m)m=d}} END{print m+0}'
}
# the same rows (time column) as the reference history
same_rows() { cmp -s <(cut -d, -f1 "$1") <(cut -d, -f1 "$2"); }
leftovers() { find "$1" -name '*.part' -o -name '*.tmp.*' | tr '\n' ' '; }
transient() { "$HOTBOX" transient "$CASE" "${TR[@]}" "$@"; }
# the same in the background, $! its pid (the program's own, not a subshell's)
transient_bg() { "$HOTBOX" transient "$CASE" "${TR[@]}" "$@" & }
# continue DIR: --resume when a checkpoint exists, else a fresh start
cont() { if [ -e "$1/checkpoint.bin" ]; then echo --resume; fi; }

# 0. run (its dynamics run is the transient's at 300 km/h: cached before the timing below):
# SIGKILL at a random point, then again
"$HOTBOX" run "$CASE" "${S[@]}" --out "$T/run" || bad "run"
w=$(rnd 0.3 2)
"$HOTBOX" run "$CASE" "${S[@]}" --out "$T/runk" &
pid=$!
sleep "$w"
kill -KILL $pid 2>/dev/null
wait $pid
rc=$?
if "$HOTBOX" run "$CASE" "${S[@]}" --out "$T/runk" && cmp -s "$T/run/nodes.csv" "$T/runk/nodes.csv"; then
  ok "run SIGKILLed after $w s (exit $rc), run again: nodes.csv identical"
else
  bad "run after SIGKILL"
fi
l=$(leftovers "$T/runk")
[ -z "$l" ] && ok "run: no temporary file left" || bad "run left: $l"
# two runs on one empty dynamics cache at once: one computes the entry under its lock, the
# other waits and reads it (a hit); the same field, one entry, no temporary file
S2=("${S[@]}" --set "heat.cache_dir=$T/cache2")
"$HOTBOX" run "$CASE" "${S2[@]}" --out "$T/c1" & p1=$!
"$HOTBOX" run "$CASE" "${S2[@]}" --out "$T/c2" & p2=$!
wait $p1; r1=$?
wait $p2; r2=$?
st=$(jq -r .dynamics_cache "$T/c1/summary.json" "$T/c2/summary.json" 2>/dev/null | sort | tr '\n' ' ')
ne=$(ls "$T/cache2"/dyn_*.bin 2>/dev/null | wc -l)
if [ $r1 -eq 0 ] && [ $r2 -eq 0 ] && [ "$st" = "hit miss " ] && [ "$ne" -eq 1 ] &&
  cmp -s "$T/c1/nodes.csv" "$T/c2/nodes.csv" && cmp -s "$T/run/nodes.csv" "$T/c1/nodes.csv" &&
  [ -z "$(leftovers "$T/cache2")" ]; then
  ok "two runs on one empty cache: one miss, one hit, $ne entry, the same nodes.csv"
else
  bad "two runs on one cache: exits $r1 $r2, cache status '$st', $ne entries, left: $(leftovers "$T/cache2")"
fi
expect_fail "run --out \"\"" "option --out needs a value (got '')" "" "$HOTBOX" run "$CASE" "${S[@]}" --out ""
expect_fail "run --out unwritable" "/dev/null/x: cannot create directory" "" "$HOTBOX" run "$CASE" "${S[@]}" --out /dev/null/x
if command -v flock >/dev/null; then
  mkdir -p "$T/held"
  exec 9>"$T/held/.lock"
  flock 9
  for cmd in "solve $CASE" "run $CASE" "dynamics $CASE" "study $CASE --vary ambient_c=10,20" \
             "export-ccx $CASE" "rom $CASE --profile $T/ramp.csv"; do
    msg=$("$HOTBOX" $cmd "${S[@]}" --out "$T/held" 2>&1)
    rc=$?
    [ $rc -eq 1 ] && grep -qF "another hotbox is writing this output directory" <<<"$msg" &&
      ok "${cmd%% *} refuses a locked directory" || bad "${cmd%% *} on a locked directory (rc $rc): $msg"
  done
  exec 9>&-
fi

t0=$(date +%s.%N)
transient --out "$T/full" || bad "uninterrupted transient"
DUR=$(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN{print b - a}')
rows=$(($(wc -l < "$T/full/history.csv") - 1))
ok "uninterrupted transient: $rows rows in $DUR s"

# finish NAME TOL WHAT: resume $T/NAME until it finishes (3 tries), then its history must have
# the uninterrupted run's rows within TOL K and no .part or temporary file may be left.
finish() {
  local dir="$T/$1" tol=$2 what=$3 d l
  for i in 1 2 3; do
    transient --out "$dir" $(cont "$dir") 2>>"$dir.log" && break
  done
  if [ -s "$dir/history.csv" ] && same_rows "$T/full/history.csv" "$dir/history.csv"; then
    d=$(maxdiff "$T/full/history.csv" "$dir/history.csv")
    le "$d" "$tol" && ok "$what: the same $rows rows, max |dT| $d K <= $tol" ||
      bad "$what: resume differs by $d K"
  else
    bad "$what: rows lost or doubled: $(cat "$dir.log")"
  fi
  l=$(leftovers "$dir")
  [ -z "$l" ] && ok "no .part or temporary file left" || bad "left: $l"
}

# 1. two SIGKILLs at random points, then resume until finished
for k in 1 2; do # the second, a resume, has less to do
  w=$(rnd "$(awk -v d="$DUR" -v k=$k 'BEGIN{print 0.15 * d}')" "$(awk -v d="$DUR" -v k=$k 'BEGIN{print (k == 1 ? 0.85 : 0.4) * d}')")
  transient_bg --out "$T/kill" $(cont "$T/kill") 2>>"$T/kill.log"
  pid=$!
  sleep "$w"
  kill -KILL $pid 2>/dev/null
  wait $pid
  rc=$?
  n=$(($(cat "$T/kill/history.csv.part" "$T/kill/history.csv" 2>/dev/null | grep -vc '^time_s' || true)))
  ok "SIGKILL $k after $w s: exit $rc, history up to $n rows on disk"
done
finish kill 0.002 "after 2 SIGKILLs + resume"

# 2. SIGTERM at a random point; meanwhile a second process on the same directory. The window
# is a fraction of the uninterrupted run's time; a run that ends before the signal (the machine
# got faster) is not a finding: it is repeated with a window a quarter as long (3 attempts).
frac=0.8
for attempt in 1 2 3; do
  rm -rf "$T/term"
  transient_bg --out "$T/term"
  pid=$!
  t1=$(date +%s.%N)
  for i in $(seq 100); do [ -e "$T/term/history.csv.part" ] && break; sleep 0.1; done
  if [ $attempt -eq 1 ]; then
    msg=$(transient --out "$T/term" 2>&1)
    rc=$?
    [ $rc -eq 1 ] && grep -qF "$T/term: another hotbox is writing this output directory" <<<"$msg" &&
      ok "second transient on one directory refused (exit $rc): $msg" || bad "second process: rc $rc: $msg"
  fi
  w=$(rnd 0 "$(awk -v d="$DUR" -v f="$frac" -v a="$t1" -v b="$(date +%s.%N)" 'BEGIN{x = f * d - (b - a); print (x > 0 ? x : 0)}')")
  sleep "$w"
  kill -TERM $pid 2>/dev/null
  wait $pid
  rc=$?
  [ $rc -ne 0 ] && break
  echo "     the run ended before SIGTERM at $w s (attempt $attempt): again with a shorter window"
  frac=$(awk -v f="$frac" 'BEGIN{print f / 4}')
done
[ $rc -eq 130 ] && [ -s "$T/term/history.csv" ] && [ -s "$T/term/checkpoint.bin" ] &&
  [ "$(jq -r .interrupted "$T/term/summary.json")" = true ] &&
  ok "SIGTERM: exit 130 at t = $(jq .t_end_s "$T/term/summary.json") s, history.csv and checkpoint kept" ||
  bad "SIGTERM: rc $rc"
# the finding's sequence: interrupt, resume, SIGKILL, resume
w=$(rnd "$(awk -v d="$DUR" 'BEGIN{print 0.1 * d}')" "$(awk -v d="$DUR" 'BEGIN{print 0.4 * d}')")
transient_bg --out "$T/term" --resume
pid=$!
sleep "$w"
kill -KILL $pid 2>/dev/null
wait $pid
ok "resume SIGKILLed after $w s (exit $?)"
finish term 0.002 "SIGTERM + resume + SIGKILL + resume"

# 3. resumes refused; the history is left as it was
refuse() { # name, fragment, directory, extra arguments
  local name=$1 frag=$2 dir=$3; shift 3
  local before msg rc
  before=$(cat "$dir"/history.csv* | md5sum)
  msg=$(transient --out "$dir" --resume "$@" 2>&1)
  rc=$?
  if [ $rc -eq 1 ] && grep -qF -- "$frag" <<<"$msg" && [ "$(cat "$dir"/history.csv* | md5sum)" = "$before" ]; then
    ok "$name: $msg"
  else
    bad "$name (rc $rc): $msg"
  fi
}
cp -r "$T/full" "$T/ck"
refuse "another --set" "written for another case configuration" "$T/ck" --set transient.rtol=1e-5
msg=$("$HOTBOX" transient "$CASE" "${TR[@]}" --profile "$T/other.csv" --out "$T/ck" --resume 2>&1)
rc=$?
[ $rc -eq 1 ] && grep -qF "written for another profile (hash" <<<"$msg" && ok "another profile: $msg" ||
  bad "another profile (rc $rc): $msg"
poke() { # dir, byte offset, perl pack format, value: overwrite 8 bytes of the checkpoint
  rm -rf "$1"; cp -r "$T/full" "$1"
  perl -e "print pack('$3', $4)" | dd of="$1/checkpoint.bin" bs=1 seek="$2" conv=notrunc status=none
}
# offsets: magic 8, unknowns 8, three hashes 24, then t_s (byte 40); T from byte 80
for v in 1e12 -100 NaN; do
  poke "$T/ed" 40 d "$([ $v = NaN ] && echo '9**9**9/-9**9**9' || echo $v)"
  refuse "checkpoint t_s = $v" "checkpoint time t_s =" "$T/ed"
done
poke "$T/ed" 80 d 1e4
refuse "checkpoint temperature 1e4 K" "is outside 0 .. 5000 K" "$T/ed"
rm -rf "$T/ed"; cp -r "$T/full" "$T/ed"
head -c 1000 "$T/full/checkpoint.bin" > "$T/ed/checkpoint.bin"
refuse "truncated checkpoint" "checkpoint is truncated (expected $(stat -c %s "$T/full/checkpoint.bin") bytes, got 1000)" "$T/ed"
rm -rf "$T/ed"; cp -r "$T/full" "$T/ed"
head -4 "$T/full/history.csv" > "$T/ed/history.csv"
refuse "history shorter than the checkpoint" "3 rows, the checkpoint at t = 720 s needs $rows" "$T/ed"

echo "$fails failed ($(awk -v a="$tstart" -v b="$(date +%s.%N)" 'BEGIN{printf "%.0f", b - a}') s)"
[ $fails -eq 0 ]
