#!/usr/bin/env bash
# The bad-input catalogue: every row of catalogue.tsv (id, expected exit status, an extended
# regex the message on stderr must match, the command line) is run in a scratch directory;
# it must exit with exactly that status, print a matching message (naming file, line and key
# or field where the input has them), and leave no file at all (no result, no .tmp.<pid> or
# .part) in its --out directory $O nor in the working directory; a sanitizer report (an ASan
# build) fails the case. Variables a command line
# may use: $HOTBOX, $D (this directory), $DATA (tests/data), $CASES (cases/), $O (a fresh,
# absent output directory), $T (scratch: a FIFO $T/fifo, a directory $T/dir), $RUN (the
# short coupled-run options) and $(poison FIELD VALUE): a cache directory holding the
# dynamics cache of `run $CASES/default.ini $RUN` with FIELD set to VALUE and a valid
# checksum (patch_cache.py). Usage: run.sh [ID-REGEX] (only the matching rows).
set -u
. "$(dirname "$0")/../testlib.sh"
D=$SRC/tests/bad_inputs
DATA=$SRC/tests/data
CASES=$SRC/cases
only=${1:-.}
RUN="--set case.mesh_level=coarse --set run.distance_m=30 --set run.run_in_m=10 --quiet"
mkfifo "$T/fifo"
mkdir -p "$T/dir" "$T/mat/steel.ini" "$T/work"
# a case whose material file is a directory, one whose probes file is a FIFO
sed "s|^mesh = .*|mesh = $SRC/mesh/bar.obj|; s|^materials_dir = .*|materials_dir = $T/mat|" \
  "$D/hex.ini" | sed '/^\[patch/,$d' > "$T/matdir.ini"
sed "s|^mesh = .*|mesh = $SRC/mesh/bar.obj|; s|^probes = .*|probes = $T/fifo|; s|^materials_dir = .*|materials_dir = $SRC/materials|" \
  "$D/probes_dup.ini" > "$T/probes_fifo.ini"
sed 's/^car_mass_kg/car_mas_kg/' "$SRC/loads/vehicles/trailer.ini" > "$T/veh_typo.ini"

# the dynamics cache every poison() starts from (one short run, ~5 s)
cache0=
if grep -q 'poison' "$D/catalogue.tsv" && command -v python3 >/dev/null; then
  if "$HOTBOX" run "$CASES/default.ini" $RUN --set "heat.cache_dir=$T/cache0" --out "$T/base" 2>/dev/null; then
    cache0=$(ls "$T"/cache0/dyn_*.bin | head -1)
    mkdir -p "$T/cachedir/$(basename "$cache0")" # a directory where the cache file goes
  else
    bad "the reference run for the cache cases failed"
  fi
fi
poison() {
  local dir=$T/poison_$id
  mkdir -p "$dir"
  python3 "$D/patch_cache.py" "$cache0" "$dir/$(basename "$cache0")" "$1" "$2" && echo "$dir"
}

n=0 passed=0 skipped=0
while IFS=$'\t' read -r id want regex cmd; do
  case $id in ''|'#'*|id) continue ;; esac
  [[ $id =~ $only ]] || continue
  n=$((n + 1))
  if [[ $cmd == *poison* && -z $cache0 ]]; then
    skipped=$((skipped + 1)); echo "skip $id (no python3 or no reference cache)"; continue
  fi
  O=$T/out_$id
  rm -rf "$O" "$T/work"/*
  msg=$(cd "$T/work" && eval "$cmd" 2>&1 >/dev/null)
  rc=$?
  left=$( { [ -d "$O" ] && find "$O" -type f; find "$T/work" -type f; } 2>/dev/null | head -3)
  if grep -qE 'ERROR: [A-Za-z]+Sanitizer|SUMMARY: [A-Za-z]+Sanitizer|runtime error:' <<<"$msg"; then
    bad "$id: a sanitizer report: $msg"
  elif [ "$rc" -ne "$want" ]; then
    bad "$id: exit $rc, expected $want: $msg"
  elif ! grep -qE -- "$regex" <<<"$msg"; then
    bad "$id: message does not match /$regex/: $msg"
  elif [ -n "$left" ]; then
    bad "$id: left files behind: $left"
  else
    passed=$((passed + 1))
    ok "$id: $(head -1 <<<"$msg")"
  fi
done < "$D/catalogue.tsv"
echo "bad-input catalogue: $passed of $n cases pass ($skipped skipped)"
[ "$only" != . ] || [ "$n" -ge 80 ] || bad "only $n cases in the catalogue (at least 80)"
exit $((fails > 0))
