#!/bin/bash
# Seed 004 §4 (wheel flats at the axle box) against hotbox (issue 16, the flats part): the
# axle-box acceleration RMS and |peak| in three directions of the box under the flatted
# wheel, for newly formed, transitional and rounded flats (seed 004 eq. (10)), against
#   - the shape at 100 km/h and 0.1 mm depth (seed 004 Fig. 13: RMS new : transitional :
#     rounded = 5.47 : 2.53 : 1 vertical, 2.04 : 1.58 : 1 longitudinal),
#   - speed (Fig. 14), and
#   - the rounded flat's length 40-100 mm (Fig. 15), both as eq. (10) ties depth to length
#     and at the 0.1 mm depth seed 004 states.
# Each case is one `hotbox dynamics cases/dynamics.ini` run: smooth rail (the flat alone), the
# flat on wheel 0 (box 0) centred half a turn from the start, output every time step (~36 kHz),
# PASSES whole flat periods 2 pi R after a RUN_IN_M run-in; the statistics are summary.json's
# boxes[0].box_acc_xyz_m_s2 (run_dynamics.c). Writes results/validation/flats.md. Not a test:
# about 7 min on one core. Usage: tests/bench/validate_flats.sh [BUILD]
# (REUSE=results/validation/flats.tsv: rewrite the tables from the runs' data without running)
set -euo pipefail
SRC=$(cd "$(dirname "$0")/../.." && pwd)
BUILD=${1:-$SRC/build}
HB=$BUILD/hotbox
CASE=$SRC/cases/dynamics.ini
OUT=${OUT:-$SRC/results/validation/flats.md}
PASSES=${PASSES:-5}
RUN_IN_M=${RUN_IN_M:-5}
WEAR=${WEAR:-0.5} # the transitional flat: halfway from new to rounded (dyn_wheel.c)
cmake --build "$BUILD" -j2 --target hotbox >/dev/null
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
R=$(awk -F'[=;]' '$1 ~ /^wheel_radius_m *$/ { gsub(/ /, "", $2); print $2 }' "$SRC/loads/vehicles/trailer.ini")
CIRC=$(awk -v r="$R" 'BEGIN { printf "%.9f", 2 * 3.14159265358979 * r }')
DATA=$W/data.tsv
T0=$(date +%s)

# ---- runs: one line of DATA per case ---------------------------------------------------
# tag type speed_kmh length_mm depth_mm -> tag type speed length depth rmsL rmsT rmsV pkL pkT
# pkV wheel-rail min and peak (N), samples, sample rate
run() {
  local tag=$1 type=$2 v=$3 len=$4 dep=$5 a=()
  a=(--set "flat.type=$type")
  [ "$len" != 0 ] && a+=(--set "flat.length_mm=$len")
  [ "$dep" != 0 ] && a+=(--set "flat.depth_mm=$dep")
  [ "$type" = transitional ] && a+=(--set "flat.wear=${6:-$WEAR}")
  "$HB" dynamics "$CASE" --quiet --set irregularity.spectrum=none --set flat.angle_deg=180 \
    --set run.speed_kmh="$v" --set run.distance_m="$(awk -v c="$CIRC" -v n="$PASSES" 'BEGIN { print n * c }')" \
    --set run.run_in_m="$RUN_IN_M" --set run.output_hz=0 "${a[@]}" --out "$W/run" >/dev/null
  jq -r --arg tag "$tag" --arg type "$type" --arg v "$v" --arg len "$len" --arg dep "$dep" \
    '.boxes[0] as $b | $b.box_acc_xyz_m_s2 as $x |
     [$tag, $type, $v, $len, $dep, $x.longitudinal.rms, $x.lateral.rms, $x.vertical.rms,
      $x.longitudinal.abs_peak, $x.lateral.abs_peak, $x.vertical.abs_peak,
      $b.wheel_rail_n.min, $b.wheel_rail_n.peak, .samples, .sample_rate_hz] | @tsv' \
    "$W/run/summary.json" >> "$DATA"
}
SPEEDS="10 20 $(seq 30 10 300 | tr '\n' ' ')"
LSPEEDS="30 60 100 150 200 250 300"
LENGTHS=$(seq 40 10 100)
if [ -n "${REUSE:-}" ]; then # REUSE=FILE.tsv: the tables again from a former run's data
  cp "$REUSE" "$DATA"
else
: > "$DATA"
# 1. the shape at 100 km/h, 0.1 mm
run shape none 100 0 0
for t in new new_pivot transitional rounded; do run shape $t 100 0 0.1; done
for w in 0 0.25 0.75 1; do run "wear$w" transitional 100 0 0.1 $w; done
# 2. speed
for v in $SPEEDS; do
  run speed none "$v" 0 0
  for t in new new_pivot transitional rounded; do run speed $t "$v" 0 0.1; done
done
# 3. rounded flat length: eq. (10) (depth follows) and 0.1 mm kept
for v in $LSPEEDS; do
  for L in $LENGTHS; do
    run len_eq10 rounded "$v" "$L" 0
    run len_d01 rounded "$v" "$L" 0.1
  done
done
fi
NRUN=$(wc -l < "$DATA")
RUNS="$NRUN runs in $(($(date +%s) - T0)) s"
[ -n "${REUSE:-}" ] && RUNS="$NRUN runs, the tables rewritten from $(basename "$REUSE")"

# ---- helpers over DATA -------------------------------------------------------------------
# col: the value of column c (6 rmsL 7 rmsT 8 rmsV 9 pkL 10 pkT 11 pkV 12 Pmin 13 Ppeak) of
# the line tag type speed length depth
col() { awk -F'\t' -v t="$1" -v y="$2" -v v="$3" -v l="$4" -v d="$5" -v c="$6" \
  '$1 == t && $2 == y && $3 == v && $4 == l && $5 == d { print $c; exit }' "$DATA"; }
g3() { awk -v x="$1" 'BEGIN { printf "%.3g", x }'; }
div() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.2f", a / b }'; }
# excess over the round wheel: sqrt(rms^2 - rms0^2), the flat's own part
exc() { awk -v a="$1" -v b="$2" 'BEGIN { d = a * a - b * b; printf "%.4g", (d > 0 ? sqrt(d) : 0) }'; }
# depth of a rounded flat of length L (mm) by seed 004 eq. (10): L0 = 2 L / pi, the small
# root of d^2 - 8 R d + L0^2 = 0 (dyn_wheel.c)
d_eq10() { awk -v l="$1" -v r="$R" 'BEGIN { l0 = 2 * l / 3.14159265358979 / 1e3; printf "%.3f", 1e3 * l0 * l0 / (4 * r + sqrt(16 * r * r - l0 * l0)) }'; }
dirname_of() { case $1 in 6 | 9) echo longitudinal ;; 7 | 10) echo lateral ;; *) echo vertical ;; esac; }

L0=$(awk -v r="$R" 'BEGIN { printf "%.2f", 1e3 * sqrt(8 * r * 1e-4 - 1e-8) }')
L1=$(awk -v l="$L0" 'BEGIN { printf "%.2f", 3.14159265358979 * l / 2 }')
FS=$(awk -F'\t' 'NR == 1 { printf "%.0f", $15 }' "$DATA")

# ---- flats.md ------------------------------------------------------------------------------
{
echo "# Wheel flats at the axle box: seed 004 §4 against hotbox"
echo
echo "- machine: $(nproc) cores, $(uname -m); $(date -u +%Y-%m-%d); $RUNS"
echo "- command: \`tests/bench/validate_flats.sh [BUILD]\` (each case one \`hotbox dynamics cases/dynamics.ini\` run)"
echo "- set-up: the case's trailer car at the given speed on CRTS II slab track, **smooth rail**"
echo "  (\`irregularity.spectrum = none\`: the flat alone), one flat on wheel 0 (\`[flat] wheel = 0\`,"
echo "  centred half a turn from the start), output every time step ($FS Hz), statistics over"
echo "  $PASSES whole flat periods 2 pi R = $(g3 "$CIRC") m after a $RUN_IN_M m run-in. Measure: the"
echo "  acceleration of axle box 0 (the flatted wheel's), \`summary.json\`"
echo "  \`boxes[0].box_acc_xyz_m_s2\`: RMS and largest |a| (\`abs_peak\`) in the longitudinal (X),"
echo "  lateral (Y) and vertical (Z) directions of seed 004 Fig. 13(a)."
echo "- flats (seed 004 eq. (10), R = $R m): newly formed = the chord of depth d (length L0 ="
echo "  sqrt(8Rd - d^2) = $L0 mm at d = 0.1 mm); rounded = d/2 (1 + cos 2 pi x/L1) over L1 = pi L0/2"
echo "  = $L1 mm; transitional = the blend (1 - w) new + w rounded at the same depth, w = $WEAR (seed 004"
echo "  describes it in words only; dyn_wheel.c)."
cat <<'EOT'
- contact: hotbox applies a flat as a **radius irregularity at the contact point** (`new`: the
  wheel's centre follows R − Z(R θ), the chord's Z below the centre). A rigid chord on a flat
  rail really **pivots about its edges**: the centre follows R cos(α − |φ|) (α the chord's
  half-angle), the whole dip angle 2α in one kink at the flat's middle (the landing on the far
  edge, Jenkins' velocity change 2αV), where `new` spreads it over two kinks of α at the edges,
  L0/V apart, with the chord's parabola between; the pivoting dip is also shallower on average
  (area d L0/3 against 2 d L0/3). hotbox has the pivoting chord as `flat = new_pivot`
  (dyn_wheel.c; the shift of the contact point to the edge, at most L0/2 = 9 mm along the rail,
  is not modelled) and both are shown: neither is the whole impact of a real sharp-edged flat
  (no local plasticity, no contact-patch filtering), and which one seed 004 used it does not
  say. The rounded flat (C1, convex) needs no such choice.
EOT
echo
echo "## 1. The shape at 100 km/h, depth 0.1 mm (seed 004 Fig. 13)"
echo
echo "| flat | RMS X m/s² | RMS Y m/s² | RMS Z m/s² | peak X | peak Y | peak Z | wheel–rail min / peak kN |"
echo "|---|---|---|---|---|---|---|---|"
for t in none new new_pivot transitional rounded; do
  d=0.1; [ $t = none ] && d=0
  echo "| $t | $(g3 "$(col shape $t 100 0 $d 6)") | $(g3 "$(col shape $t 100 0 $d 7)") | $(g3 "$(col shape $t 100 0 $d 8)") | $(g3 "$(col shape $t 100 0 $d 9)") | $(g3 "$(col shape $t 100 0 $d 10)") | $(g3 "$(col shape $t 100 0 $d 11)") | $(g3 "$(awk -v p="$(col shape $t 100 0 $d 12)" 'BEGIN{print p/1e3}')") / $(g3 "$(awk -v p="$(col shape $t 100 0 $d 13)" 'BEGIN{print p/1e3}')") |"
done
echo
echo "Ratios to the rounded flat (raw RMS; in brackets the flat's own part, sqrt(RMS² − RMS²(round wheel)),"
echo "which removes the fastener-passing vibration of the round wheel):"
echo
echo "| direction | new / rounded: seed 004 | hotbox new | hotbox new_pivot | transitional / rounded: seed 004 | hotbox | agrees? |"
echo "|---|---|---|---|---|---|---|"
for c in 6 7 8; do
  pv=$(col shape new_pivot 100 0 0.1 $c); n=$(col shape new 100 0 0.1 $c); tr=$(col shape transitional 100 0 0.1 $c); r=$(col shape rounded 100 0 0.1 $c); z=$(col shape none 100 0 0 $c)
  rn=$(div "$n" "$r"); rt=$(div "$tr" "$r"); rp=$(div "$pv" "$r"); ep=$(div "$(exc "$pv" "$z")" "$(exc "$r" "$z")")
  en=$(div "$(exc "$n" "$z")" "$(exc "$r" "$z")"); et=$(div "$(exc "$tr" "$z")" "$(exc "$r" "$z")")
  case $c in 6) sn=2.04 st=1.58 ;; 7) sn="–" st="–" ;; 8) sn=5.47 st=2.53 ;; esac
  verdict=$(awk -v a="$rn" -v b="$rt" -v sn="$sn" 'BEGIN { if (sn == "–") print "seed gives no number"; else if (a > b && b > 1) print "order agrees (new > transitional > rounded); ratios smaller"; else print "differs" }')
  echo "| $(dirname_of $c) | $sn | $rn ($en) | $rp ($ep) | $st | $rt ($et) | $verdict |"
done
echo
echo "The transitional flat against its wear w (0 = new, 1 = rounded), vertical RMS / rounded:"
echo
printf "| w |"; for w in 0 0.25 0.5 0.75 1; do printf " %s |" $w; done; echo
printf "|---|"; for w in 0 0.25 0.5 0.75 1; do printf -- "---|"; done; echo
printf "| Z RMS / rounded |"
r=$(col shape rounded 100 0 0.1 8)
for w in 0 0.25 0.5 0.75 1; do
  if [ $w = 0.5 ]; then x=$(col shape transitional 100 0 0.1 8); else x=$(col "wear$w" transitional 100 0 0.1 8); fi
  printf " %s |" "$(div "$x" "$r")"
done; echo
echo
cat <<EOT
**Order agrees, size differs.** hotbox orders the shapes as seed 004 does (new > transitional >
rounded in X and Z at 100 km/h) but by factors of $(div "$(col shape new 100 0 0.1 8)" "$(col shape rounded 100 0 0.1 8)") and $(div "$(col shape transitional 100 0 0.1 8)" "$(col shape rounded 100 0 0.1 8)") (Z) and $(div "$(col shape new 100 0 0.1 6)" "$(col shape rounded 100 0 0.1 6)") and $(div "$(col shape transitional 100 0 0.1 6)" "$(col shape rounded 100 0 0.1 6)") (X) instead of 5.47 and 2.53 and
2.04 and 1.58. The edge kinematics do not close the gap: at 100 km/h the pivoting chord gives
*less* than \`new\` ($(div "$(col shape new_pivot 100 0 0.1 8)" "$(col shape rounded 100 0 0.1 8)") of the rounded flat's Z RMS against $(div "$(col shape new 100 0 0.1 8)" "$(col shape rounded 100 0 0.1 8)"); its wheel already leaves the rail
there). Its single kink gives more only at low speed (20–80 km/h, table 2: $(div "$(col speed new_pivot 30 0 0.1 8)" "$(col speed rounded 30 0 0.1 8)") times the
rounded flat's Z RMS at 30 km/h against $(div "$(col speed new 30 0 0.1 8)" "$(col speed rounded 30 0 0.1 8)") for \`new\`); at 100 km/h the dip passes in L0/V =
$(awk -v l="$L0" 'BEGIN{printf "%.2f", l/1e3/(100/3.6)*1e3}') ms, less than the period of the rail on the Hertz contact (about 1.4 ms,
tests/test_dyn_flat.c), where the dip's area (the pivoting one's is half the chord's) counts
more than its kinks. And at equal depth the rounded flat of eq. (10) is not a mild defect: the same
0.1 mm over 1.57 times the length, centre curvature 1/R, so its Z RMS is $(div "$(col shape rounded 100 0 0.1 8)" "$(col shape new 100 0 0.1 8)") of the new flat's.
A factor 5.47 needs a rounded flat's response far weaker than any of these contact descriptions
give; seed 004 §4.1 gives no detail of how its flat enters the wheel–rail contact, nor its track
and axle-box stiffness, so we cannot tell where its factor comes from. **Not reproduced; we keep
our numbers.** In the lateral direction (Y, which seed 004 ranks second after Z) our box hardly
moves, two orders below Z, and X ranks second (§2 gives the reason). The transitional flat interpolates between new
and rounded by construction (the w table); seed 004 gives no definition to check w against.
EOT
echo
echo "## 2. RMS against speed (seed 004 Fig. 14), depth 0.1 mm"
echo
for c in 6 7 8; do
  echo "$(dirname_of $c) (m/s²; contact lost: * = the wheel–rail force of wheel 0 reached 0):"
  echo
  echo "| km/h | round wheel | new | new_pivot | transitional | rounded |"
  echo "|---|---|---|---|---|---|"
  for v in $SPEEDS; do
    row="| $v | $(g3 "$(col speed none "$v" 0 0 $c)")"
    for t in new new_pivot transitional rounded; do
      lost=$(awk -v p="$(col speed $t "$v" 0 0.1 12)" 'BEGIN { print (p <= 0) ? "*" : "" }')
      row="$row | $(g3 "$(col speed $t "$v" 0 0.1 $c)")$lost"
    done
    echo "$row |"
  done
  echo
done
# trend figures: the speed of the largest lateral RMS per type; the first speed where the
# transitional (rounded) flat's vertical (longitudinal) RMS exceeds the new flat's
peakspeed() { awk -F'\t' -v t="$1" -v c="$2" '$1 == "speed" && $2 == t && $(c) > m { m = $(c); v = $3 } END { print v }' "$DATA"; }
cross() { awk -F'\t' -v a="$1" -v b="$2" -v c="$3" '$1 == "speed" && $2 == a { x[$3] = $(c) } $1 == "speed" && $2 == b { y[$3] = $(c) }
  END { for (v = 10; v <= 300; v += 10) if (x[v] > y[v]) { print v; exit } print "none" }' "$DATA"; }
mono() { awk -F'\t' -v t="$1" -v c="$2" '$1 == "speed" && $2 == t { if (n && $(c) < last) down++; last = $(c); n++ } END { print down + 0 }' "$DATA"; }
echo "| seed 004 Fig. 14 | hotbox | agrees? |"
echo "|---|---|---|"
echo "| Z: rises with speed for all three | decreases between successive speeds $(mono new 8), $(mono transitional 8), $(mono rounded 8) times of $(($(echo $SPEEDS | wc -w) - 1)) (new, transitional, rounded); largest Z RMS at $(peakspeed new 8), $(peakspeed transitional 8), $(peakspeed rounded 8) km/h | rises, then levels off: partly |"
echo "| Z: transitional exceeds new from ~240 km/h | from $(cross transitional new 8) km/h | the crossing agrees, at a lower speed |"
echo "| X: rounded rises fastest and ends above new and transitional | rounded above new from $(cross rounded new 6) km/h | agrees |"
echo "| Y: peaks at 60 / 90 / 120 km/h (new / transitional / rounded), the longer flat later | largest Y RMS at $(peakspeed new 7) / $(peakspeed transitional 7) / $(peakspeed rounded 7) km/h | differs |"
echo
cat <<EOT
- **Z (partly agrees).** The vertical RMS rises with speed for every shape up to about 130–200
  km/h, as in seed 004 Fig. 14(c), but then levels off and falls slowly (largest at $(peakspeed new 8),
  $(peakspeed transitional 8) and $(peakspeed rounded 8) km/h for new, transitional and rounded) where seed 004's keeps rising. The turn
  comes with the loss of contact (the * marks): once the wheel leaves the rail over the flat,
  the impact is that of its landing, which grows far more slowly with speed than the forced
  dip. Seed 004's
  crossing — the transitional flat above the new one from about 240 km/h — exists here too, at
  $(cross transitional new 8) km/h (the rounded flat above the new one from $(cross rounded new 8) km/h): a longer flat at equal depth lets
  the wheel fall farther before it lands. \`new_pivot\` loses contact already at 100 km/h and levels
  off at about 15 m/s².
- **X (agrees).** The longitudinal RMS rises with speed for all shapes, the three close together
  above about 130 km/h, and the rounded flat's rises fastest and ends above the other two (from $(cross rounded new 6) km/h), as seed
  004 says. Above about 150 km/h most of it is the round wheel's own longitudinal vibration
  (fastener passing on smooth rail, the first column), not the flat's.
- **Y (differs).** The lateral RMS rises and then falls with speed as seed 004's does, but peaks
  at $(peakspeed new 7), $(peakspeed transitional 7) and $(peakspeed rounded 7) km/h for all three shapes instead of 60 / 90 / 120 km/h, and is two orders
  below Z: on smooth rail the flat on one wheel reaches the box's lateral motion only through
  the coupling of the wheelset's vertical and roll motion to its lateral motion, so seed 004's
  "the longer flat peaks later" does not show.
EOT
echo
echo "## 3. Peak against the rounded flat's length 40–100 mm (seed 004 Fig. 15)"
echo
echo "seed 004 sets \"the depth of the rounded wheel flat is 0.1 mm, and the length varies from 40 mm"
echo "to 100 mm\". That is **not consistent with its own eq. (10)** read as hotbox reads it"
echo "(L1 = pi L0/2 with L0 = sqrt(8Rd − d²)): at R = $R m a rounded flat of 0.1 mm depth is L1 ="
echo "$L1 mm long, and lengths of 40–100 mm give depths of $(d_eq10 40)–$(d_eq10 100) mm. Eq. (10)'s own words call L1"
echo "the *minimum* length of a convex rounded flat, and §4.4 says the depth stays while the length"
echo "grows; so both readings are run: (a) eq. (10), length given and the depth following, and (b)"
echo "depth 0.1 mm kept over the given length (the same cosine, flatter than L1's, convex; hotbox"
echo "\`flat.type = rounded\` with both \`length_mm\` and \`depth_mm\`)."
echo
echo "| length mm | 40 | 50 | 60 | 70 | 80 | 90 | 100 |"
echo "|---|---|---|---|---|---|---|---|"
printf "| (a) eq. (10) depth mm |"; for L in $LENGTHS; do printf " %s |" "$(d_eq10 "$L")"; done; echo
printf "| (b) depth mm |"; for L in $LENGTHS; do printf " 0.1 |"; done; echo
printf "| (b) centre curvature of the dip × R (≤ 1: convex) |"; for L in $LENGTHS; do printf " %s |" "$(awk -v l="$L" -v r="$R" 'BEGIN { printf "%.2f", 2 * 9.8696044 * 1e-4 / (l / 1e3) ^ 2 * r }')"; done; echo
echo
for variant in len_eq10 len_d01; do
  if [ $variant = len_eq10 ]; then dep=0; label="(a) eq. (10): depth follows the length"; else dep=0.1; label="(b) depth 0.1 mm"; fi
  for c in 9 10 11; do
    echo "$label — $(dirname_of $c) peak |a| (m/s²):"
    echo
    printf "| length mm |"; for v in $LSPEEDS; do printf " %s km/h |" "$v"; done; echo
    printf "|---|"; for v in $LSPEEDS; do printf -- "---|"; done; echo
    for L in $LENGTHS; do
      printf "| %s |" "$L"
      for v in $LSPEEDS; do printf " %s |" "$(g3 "$(col $variant rounded "$v" "$L" $dep $c)")"; done
      echo
    done
    echo
  done
done
# trend counts: at each speed, the steps 40->50->...->100 where the peak falls
falls() { awk -F'\t' -v t="$1" -v c="$2" -v d="$3" '$1 == t && $5 == d { k = $3; if (k in last) { n++; if ($(c) < last[k]) f++ } last[k] = $(c) } END { printf "%d of %d", f, n }' "$DATA"; }
rises() { awk -F'\t' -v t="$1" -v c="$2" -v d="$3" '$1 == t && $5 == d { a[$4, $3] = $(c); L[$4] } END { n = 0; f = 0; split("30 60 100 150 200 250 300", s, " "); for (l in L) for (i = 2; i <= 7; i++) { n++; if (a[l, s[i]] > a[l, s[i-1]]) f++ } printf "%d of %d", f, n }' "$DATA"; }
echo "| seed 004 Fig. 15 | (a) eq. (10) | (b) 0.1 mm | agrees? |"
echo "|---|---|---|---|"
for c in 9 10 11; do
  case $c in 9) vd="(b) agrees, (a) mixed" ;; 10) vd="differs" ;; *) vd="(b) agrees, (a) opposite" ;; esac
  echo "| $(dirname_of $c): longer flat, smaller peak at the same speed | falls in $(falls len_eq10 $c 0) length steps | falls in $(falls len_d01 $c 0.1) | $vd |"
done
echo "| X, Z: the peak rises with speed at a fixed length | X rises in $(rises len_eq10 9 0), Z in $(rises len_eq10 11 0) speed steps | X $(rises len_d01 9 0.1), Z $(rises len_d01 11 0.1) | (b) agrees; (a) mostly |"
ymax() { awk -F'\t' -v t="$1" -v d="$2" '$1 == t && $5 == d && $10 > m[$4] { m[$4] = $10; v[$4] = $3 } END { for (l = 40; l <= 100; l += 10) printf "%s%s", (l > 40 ? ", " : ""), v[l] }' "$DATA"; }
echo "| Y: rises, then falls with speed | largest Y peak at $(ymax len_eq10 0) km/h (40 … 100 mm) | at $(ymax len_d01 0.1) km/h | differs |"
echo
cat <<EOT
- **(b) depth 0.1 mm kept: agrees in Z and X.** At the same speed the longer flat gives the
  smaller vertical and longitudinal peak (Z falls in $(falls len_d01 11 0.1), X in $(falls len_d01 9 0.1) length steps), and at a fixed
  length the Z and X peaks rise with speed (Z in $(rises len_d01 11 0.1), X in $(rises len_d01 9 0.1) speed steps): seed 004 Fig. 15's
  trends. The exceptions: at 30 km/h all peaks are small and hardly depend on the length (the
  passage time L/V, 5–12 ms, lies between the periods of the wheel on the track, ~20 ms, and of
  the rail on the contact, ~1.4 ms), and at 300 km/h the 40 and 50 mm flats lose contact, which
  caps their peaks at about the 60 mm one's.
- **(a) eq. (10), depth following the length: the opposite.** The depth grows as L² ($(d_eq10 40)–$(d_eq10 100) mm),
  the dip's centre curvature stays 1/R, and the vertical and lateral peaks grow with the length
  at every speed (Z falls in $(falls len_eq10 11 0), Y in $(falls len_eq10 10 0) length steps; X is mixed, $(falls len_eq10 9 0)). So seed 004's Fig. 15 trend belongs to its words in §4.4 (depth kept,
  length grown), which makes L1 of eq. (10) the *minimum* length of a rounded flat, not its
  length; read that way the seed is consistent, and that is reading (b).
- **Y (differs).** The lateral peak depends little on the length in (b) and falls with speed from
  30–60 km/h (seed 004: rises, then falls), for the reason given in §2.
EOT
} > "$W/flats.md"
mkdir -p "$(dirname "$OUT")"
cp "$W/flats.md" "$OUT"
[ -z "${REUSE:-}" ] && cp "$DATA" "${OUT%.md}.tsv"
echo "wrote $OUT (${OUT%.md}.tsv: the runs), $RUNS"
