#!/usr/bin/env bash
# End-to-end checks of the command-line tools: exit statuses, outputs, nothing written on failure.
set -u
bin="$1"; src="$2"
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail=0; passed=0
check() {  # check NAME EXPECTED_STATUS COMMAND...
  local name="$1" want="$2"; shift 2
  "$@" >"$tmp/out" 2>"$tmp/err"; local got=$?
  if [ "$got" -ne "$want" ]; then
    echo "FAIL $name: exit $got, expected $want"; cat "$tmp/out" "$tmp/err" | head -20; fail=$((fail+1))
  else passed=$((passed+1)); fi
}
contains() {  # contains NAME FILE TEXT
  if grep -q -- "$3" "$2"; then passed=$((passed+1)); else echo "FAIL $1: '$3' not in $2"; head -20 "$2"; fail=$((fail+1)); fi
}

check "solve figure1" 0 "$bin/apsolve" "$src/models/figure1.json"
contains "objective printed" "$tmp/out" "objective   14.7018378"
check "solve figure1 to a file" 0 "$bin/apsolve" "$src/models/figure1.json" -q -o "$tmp/sol one.json"
contains "solution format" "$tmp/sol one.json" '"format": "ap-solution/1"'
check "solve to stdout" 0 "$bin/apsolve" "$src/models/figure1.json" --method ap-vi -o -
contains "stdout is the JSON" "$tmp/out" '"method": "ap-vi"'
for ev in sweeps direct krylov; do
  check "evaluation $ev" 0 "$bin/apsolve" "$src/models/figure1.json" --evaluation "$ev"
  contains "objective $ev" "$tmp/out" "objective   14.7018378"
done
check "evaluate stored policy" 0 "$bin/apsolve" evaluate "$src/models/figure1.json" "$tmp/sol one.json"
contains "evaluate value" "$tmp/out" "objective   14.7018378"
check "simulate stored policy" 0 "$bin/apsolve" simulate "$src/models/figure1.json" "$tmp/sol one.json" --episodes 50 --horizon 600
contains "simulate agrees" "$tmp/out" "inside the 95% interval"
check "iteration cap" 1 "$bin/apsolve" "$src/models/figure1.json" --max-iterations 1 -o "$tmp/capped.json"
contains "capped is reported" "$tmp/capped.json" '"converged": false'

printf '{"format": "fa-mdp/1", "discount": 1.5, "states": 2, "factors": [{"values": 2}], "transitions": []}' > "$tmp/bad.json"
check "bad discount" 2 "$bin/apsolve" "$tmp/bad.json" -o "$tmp/never.json"
contains "bad discount names the pointer" "$tmp/err" "at /discount"
[ ! -e "$tmp/never.json" ] && passed=$((passed+1)) || { echo "FAIL output written on failure"; fail=$((fail+1)); }
check "unknown option" 2 "$bin/apsolve" "$src/models/figure1.json" --no-such-option
check "missing model" 2 "$bin/apsolve" "$tmp/nope.json"
check "help" 0 "$bin/apsolve" --help
check "evaluate help" 0 "$bin/apsolve" evaluate --help

check "compare baselines" 0 "$bin/apsolve" "$src/models/figure1.json" --compare -o "$tmp/compare.json"
contains "compare lists naive" "$tmp/out" "naive"
contains "compare JSON" "$tmp/compare.json" "augmented-history"
check "budget refusal" 2 "$bin/apsolve" "$src/models/figure1.json" --method augmented-history --budget 1000
check "augmented baseline" 0 "$bin/apsolve" "$src/models/figure1.json" --method augmented -o "$tmp/aug.json"
check "evaluate augmented policy" 0 "$bin/apsolve" evaluate "$src/models/figure1.json" "$tmp/aug.json"
contains "augmented policy value" "$tmp/out" "objective   14.7018378"
check "dot of the naive policy" 0 "$bin/apsolve" "$src/models/figure1.json" --method naive --dot "$tmp/naive graph.dot" -q
contains "naive graph visits s1" "$tmp/naive graph.dot" 's1\\nt=1'
if grep -q 's3' "$tmp/naive graph.dot"; then echo "FAIL naive graph reaches s3"; fail=$((fail+1)); else passed=$((passed+1)); fi
check "dot of AP-PI" 0 "$bin/apsolve" "$src/models/figure1.json" --dot "$tmp/appi.dot" -q
contains "AP-PI graph reaches s3" "$tmp/appi.dot" 's3\\nt=0'
check "apgen random" 0 "$bin/apgen" random --states 30 --sizes 2,3 --persistence 2,3 --successors 3 --seed 4 -o "$tmp/r.cbor"
check "solve generated CBOR" 0 "$bin/apsolve" "$tmp/r.cbor" --evaluation direct
check "apgen traffic" 0 "$bin/apgen" traffic --rows 1 --cols 2 --persistence 2,3 -o "$tmp/t.msgpack"
check "solve generated MessagePack" 0 "$bin/apsolve" "$tmp/t.msgpack" --method ap-vi
check "apbench quick" 0 "$bin/apbench" --quick
contains "bench prints the gather bound" "$tmp/out" "gather bound"

echo "$passed passed, $fail failed"
[ "$fail" -eq 0 ]
