#!/usr/bin/env bash
# hotbox on the command line: a generated block case solved end to end (outputs, values),
# and every kind of bad input exits non-zero with a message naming the problem, writing
# no output.
set -u
. "$(dirname "$0")/testlib.sh"

"$HOTBOX" --version | grep -q "BLAS:.*OpenBLAS" && ok "--version names OpenBLAS" || bad "--version BLAS"
# every command the dispatcher knows (its strcmp(cmd, "...") table in src/hotbox.c) is listed
# by the top-level --help and has its own usage
cmds=$(grep -o 'strcmp(cmd, "[a-z-]*")' "$SRC/src/hotbox.c" | sed 's/.*"\(.*\)".*/\1/' | sort -u)
[ "$(echo "$cmds" | wc -w)" -ge 11 ] && ok "the dispatcher has $(echo $cmds | wc -w) commands" || bad "command table not found in hotbox.c"
help=$("$HOTBOX" --help)
for c in $cmds; do
  echo "$help" | grep -qE "^  $c( |$)" && ok "--help lists $c" || bad "--help does not list $c"
  "$HOTBOX" $c --help | grep -q "usage: hotbox $c" && ok "$c --help" || bad "$c --help"
done

"$HOTBOX" mesh --block 10,4,4 --size 0.1,0.04,0.04 --out "$T/bar.obj" --quiet || bad "mesh --block"
cat > "$T/steel.ini" <<'INI'
[material]
k_w_mk = 40
rho_kg_m3 = 7800
cp_j_kgk = 460
emissivity = 0.5
INI
# 1-D bar: flux q into xmin, film h at xmax (T_sink 20 C): T(L) = 20 + q/h, T(0) = T(L) + qL/k
cat > "$T/bar.ini" <<'INI'
[case]
name = bar
mesh = bar.obj
materials_dir = .
[part:block]
material = steel
[patch:xmin]
flux_w_m2 = 1000
[patch:xmax]
h_w_m2k = 50
t_sink_c = 20
[probe:hot_end]
x_m = 0
y_m = 0.02
z_m = 0.02
[probe:cold_end]
x_m = 0.1
y_m = 0.02
z_m = 0.02
part = block
INI
if "$HOTBOX" solve "$T/bar.ini" --out "$T/out" --quiet; then
  ok "solve exits 0"
  for f in nodes.csv field.vtu summary.json; do [ -s "$T/out/$f" ] && ok "wrote $f" || bad "missing $f"; done
  head -1 "$T/out/nodes.csv" | grep -qx "name,part,x_m,y_m,z_m,temp_c" && ok "nodes.csv header" || bad "nodes.csv header"
  # expected: cold 40.0 C, hot 42.5 C
  awk -F, 'NR>1 && $1=="cold_end" {d=$6-40.0; exit (d<0?-d:d) > 1e-3}' "$T/out/nodes.csv" && ok "cold end 40.000 C" || bad "cold end temperature"
  awk -F, 'NR>1 && $1=="hot_end" {d=$6-42.5; exit (d<0?-d:d) > 1e-3}' "$T/out/nodes.csv" && ok "hot end 42.500 C" || bad "hot end temperature"
  grep -q '"imbalance_rel"' "$T/out/summary.json" && ok "summary has energy balance" || bad "summary"
  grep -q 'NumberOfCells="160"' "$T/out/field.vtu" && ok "vtu cell count" || bad "vtu"
  ls "$T/out" | grep -q tmp && bad "temporary file left" || ok "no temporary files left"
else
  bad "solve failed"
fi
"$HOTBOX" solve "$T/bar.ini" --set patch:xmax.h_w_m2k=100 --out "$T/out2" --quiet
awk -F, 'NR>1 && $1=="cold_end" {d=$6-30.0; exit (d<0?-d:d) > 1e-3}' "$T/out2/nodes.csv" && ok "--set changes the film" || bad "--set override"

# power_w spreads a total power over the patch: 1.6 W over 0.04 x 0.04 m = 1000 W/m2, as above
sed 's/^flux_w_m2 = 1000/power_w = 1.6/' "$T/bar.ini" > "$T/power.ini"
"$HOTBOX" solve "$T/power.ini" --out "$T/out3" --quiet
awk -F, 'NR>1 && $1=="hot_end" {d=$6-42.5; exit (d<0?-d:d) > 1e-3}' "$T/out3/nodes.csv" && ok "power_w = flux x area" || bad "power_w"

# Bad input: each must fail (non-zero), say what is wrong, and write nothing.
mk() { sed "$1" "$T/bar.ini" > "$T/$2"; }
mk 's/^k_w_mk.*//' x.ini
mk 's/h_w_m2k = 50/h_w_m2k = fifty/' badnum.ini
expect_fail "unknown solver method" "--set solver.method: expected direct, amg or auto, got 'multigrid'" "nodes.csv" "$HOTBOX" solve "$T/bar.ini" --set solver.method=multigrid --out "$T/o"
expect_fail "bad number" "badnum.ini:10: [patch:xmax] h_w_m2k: expected a number, got 'fifty'" "nodes.csv" "$HOTBOX" solve "$T/badnum.ini" --out "$T/o"
sed 's/^flux_w_m2 = 1000/flux_w_m2 = 1000\npower_w = 2/' "$T/bar.ini" > "$T/both.ini"
expect_fail "flux and power" "give flux_w_m2 or power_w, not both" "nodes.csv" "$HOTBOX" solve "$T/both.ini" --out "$T/o"
mk 's/h_w_m2k = 50/h_w_m2k = -5/' neg.ini
expect_fail "out of range" "h_w_m2k = -5 is out of range" "nodes.csv" "$HOTBOX" solve "$T/neg.ini" --out "$T/o"
mk 's/t_sink_c = 20/t_sinc_c = 20/' typo.ini
expect_fail "misspelt key" "[patch:xmax] t_sink_c is required" "nodes.csv" "$HOTBOX" solve "$T/typo.ini" --out "$T/o"
mk 's/^\[patch:xmin\]/[patch:xmin]\nflux_w_m3 = 2/' unknown.ini
expect_fail "unknown key" "[patch:xmin] flux_w_m3: unknown key" "nodes.csv" "$HOTBOX" solve "$T/unknown.ini" --out "$T/o"
mk 's/^\[patch:xmax\]/[patch:top]/' nosurf.ini
expect_fail "unknown surface" "has no surface 'top'" "nodes.csv" "$HOTBOX" solve "$T/nosurf.ini" --out "$T/o"
mk 's/^\[part:block\]/[part:other]/' nomat.ini
expect_fail "part without material" "has no part 'other'" "nodes.csv" "$HOTBOX" solve "$T/nomat.ini" --out "$T/o"
mk 's/^material = steel/material = unobtainium/' nofile.ini
expect_fail "missing material file" "material 'unobtainium'" "nodes.csv" "$HOTBOX" solve "$T/nofile.ini" --out "$T/o"
mk 's/^mesh = bar.obj/mesh = nothere.obj/' nomesh.ini
expect_fail "missing mesh" "nothere.obj" "nodes.csv" "$HOTBOX" solve "$T/nomesh.ini" --out "$T/o"
mk 's/^x_m = 0.1$/x_m = 0.5/' outside.ini
expect_fail "probe outside the mesh" "probe 'cold_end'" "nodes.csv" "$HOTBOX" solve "$T/outside.ini" --out "$T/o"
expect_fail "missing case" "nope.ini: cannot open" "nodes.csv" "$HOTBOX" solve "$T/nope.ini" --out "$T/o"
expect_fail "bad --set" "expected section.key=value" "nodes.csv" "$HOTBOX" solve "$T/bar.ini" --set foo --out "$T/o"
expect_fail "unknown option" "unknown option '--frobnicate'" "nodes.csv" "$HOTBOX" solve "$T/bar.ini" --frobnicate
expect_fail "unknown command" "unknown command 'fly'" "nodes.csv" "$HOTBOX" fly
printf '[case\nmesh=bar.obj\n' > "$T/syntax.ini"
expect_fail "INI syntax" "syntax.ini:1:" "nodes.csv" "$HOTBOX" solve "$T/syntax.ini" --out "$T/o"

echo "$fails failed"
[ $fails -eq 0 ]
