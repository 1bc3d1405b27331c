# Sourced by the `vgrip track` CLI tests, which set $vgrip, $work and fail(): refused NAME EXPECTED-MESSAGE
# ARGS... runs `vgrip track ARGS --out $work/NAME` and fails unless it exits 2 with the message (a grep
# pattern) on stderr and writes no output folder.
refused() {
  local name=$1 msg=$2
  shift 2
  "$vgrip" track "$@" --out "$work/$name" 2> "$work/$name.err"
  local rc=$?
  [ $rc -eq 2 ] || fail "$name: exit $rc, not 2"
  grep -q -e "$msg" "$work/$name.err" || fail "$name: no '$msg' in: $(cat "$work/$name.err")"
  [ ! -e "$work/$name" ] || fail "$name: wrote $work/$name"
}
