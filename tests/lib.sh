# Sourced by the shell tests (cli_smoke.sh, cli_output_safety.sh, robustness.sh, mpi/mpi_cli.sh):
# a scratch directory $tmp removed on exit, the pass/fail counters, the checks that count and
# the waits on a process's observable state (never on the clock).
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail=0; passed=0
ok() { passed=$((passed+1)); }
bad() { echo "FAIL $*"; fail=$((fail+1)); }
check() {  # check NAME EXPECTED_STATUS COMMAND...: stdout in $tmp/out, stderr in $tmp/err
  local name="$1" want="$2"; shift 2
  "$@" >"$tmp/out" 2>"$tmp/err"; local got=$?
  if [ "$got" -ne "$want" ]; then bad "$name: exit $got, expected $want"; head -20 "$tmp/out" "$tmp/err"; else ok; fi
}
contains() {  # contains NAME FILE TEXT
  if grep -q -- "$3" "$2"; then ok; else bad "$1: '$3' not in $2"; head -20 "$2"; fi
}
finish() {  # finish [LABEL]: the summary line; fails when a check failed or none ran
  echo "${1:+$1: }$passed passed, $fail failed"
  [ "$fail" -eq 0 ] && [ "$passed" -gt 0 ]
}
# wait_caught PID SIG: until PID catches SIG (its handler is installed) or has ended.
wait_caught() {
  local bit=$((1 << ($2 - 1))) mask
  while kill -0 "$1" 2>/dev/null; do
    mask=$(awk '/^SigCgt:/ {print $2}' "/proc/$1/status" 2>/dev/null) || return
    [ -n "$mask" ] && [ $((16#$mask & bit)) -ne 0 ] && return
    sleep 0.02
  done
}
# wait_text PID FILE TEXT: until FILE contains TEXT or PID has ended.
wait_text() {
  while kill -0 "$1" 2>/dev/null && ! grep -q -- "$3" "$2"; do sleep 0.05; done
}
