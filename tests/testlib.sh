# Shared by the command-line tests (tests/cli_*.sh): the program under test ($HOTBOX, set by
# ctest), the source tree ($SRC), the default case ($CASE, a test may change it), a scratch
# directory $T removed at exit, pass/fail counters and the check that bad input fails, names
# the problem and writes none of the given output files. Sourced after `set -u`.
HOTBOX=${HOTBOX:?set by ctest}
SRC=${HOTBOX_SRC:-$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)}
CASE=$SRC/cases/default.ini
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0
ok() { echo "ok   $*"; }
bad() { echo "FAIL $*"; fails=$((fails + 1)); }

# expect_fail NAME FRAGMENT "OUTPUT FILES" COMMAND...: non-zero exit, FRAGMENT in stderr,
# and none of the (space-separated) output files exists.
expect_fail() {
  local name=$1 frag=$2 outs=$3; shift 3
  rm -rf "$T/o"
  local msg f wrote=0
  msg=$("$@" 2>&1 >/dev/null)
  local rc=$?
  for f in $outs; do [ -e "$T/o/$f" ] && wrote=1; done
  if [ $rc -ne 0 ] && grep -qF -- "$frag" <<<"$msg" && [ $wrote -eq 0 ]; then
    ok "$name: $msg"
  else
    bad "$name (rc $rc): $msg"
  fi
}
