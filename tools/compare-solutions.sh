#!/usr/bin/env bash
# Compares the ap-solution/1 files of two apsolve builds, byte for byte with only `seconds`
# masked, on every shipped model and a set of generated ones, for every method and for
# `evaluate`: the check that a refactoring changed no answer (docs/algorithms.md, "The front
# door"). Usage: tools/compare-solutions.sh OLD_BIN_DIR NEW_BIN_DIR
# Prints one line per run and ends with the counts; exit 1 on any difference.
set -uo pipefail
old=${1:?old bin dir}
new=${2:?new bin dir}
src="$(cd "$(dirname "$0")/.." && pwd)"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

"$new/apgen" random --states 60 --sizes 2,3 --persistence 1,2 --successors 3 --discount 0.99 --seed 3 -q -o "$tmp/random-099.json"
"$new/apgen" random --states 300 --sizes 2,2 --persistence 2,3 --successors 4 --discount 0.95 --seed 11 -q -o "$tmp/random-300.json"
"$new/apgen" random --states 200 --sizes 2,3 --persistence 1,2 --successors 4 --seed 7 -q -o "$tmp/random-200.fab"
"$new/apgen" portfolio -q -o "$tmp/portfolio.json"
"$new/apgen" traffic --rows 1 --cols 2 --persistence 2,3 -q -o "$tmp/traffic.json"
models=("$src"/models/*.json "$tmp"/random-099.json "$tmp"/random-300.json "$tmp"/random-200.fab
        "$tmp"/portfolio.json "$tmp"/traffic.json)
methods=(ap-pi ap-vi exhaustive augmented augmented-history naive stationary)

mask() {  # the document with every "seconds" removed, keys sorted
  python3 -c '
import json, sys
def strip(x):
    if isinstance(x, dict): return {k: strip(v) for k, v in x.items() if k != "seconds"}
    if isinstance(x, list): return [strip(v) for v in x]
    return x
print(json.dumps(strip(json.load(open(sys.argv[1]))), sort_keys=True))' "$1"
}

same=0 differ=0 refused=0
run() {  # name, then the arguments after the binary
  local name=$1; shift
  "$old/apsolve" "$@" -q --threads 1 -o "$tmp/old.json" 2>"$tmp/old.err"; local ro=$?
  "$new/apsolve" "$@" -q --threads 1 -o "$tmp/new.json" 2>"$tmp/new.err"; local rn=$?
  if [ "$ro" -ne "$rn" ]; then
    echo "DIFFER  $name: exit $ro before, $rn after"; differ=$((differ + 1)); return
  fi
  if [ "$ro" -ge 2 ]; then
    if cmp -s "$tmp/old.err" "$tmp/new.err"; then refused=$((refused + 1)); echo "same    $name (refused alike, exit $ro)"
    else echo "DIFFER  $name: messages differ"; diff "$tmp/old.err" "$tmp/new.err" | head -4; differ=$((differ + 1)); fi
    return
  fi
  if [ "$(mask "$tmp/old.json")" = "$(mask "$tmp/new.json")" ]; then
    same=$((same + 1)); echo "same    $name"
  else
    differ=$((differ + 1)); echo "DIFFER  $name"
  fi
  rm -f "$tmp/old.json" "$tmp/new.json"
}

for m in "${models[@]}"; do
  for method in "${methods[@]}"; do
    budget=(--budget 64M); case $method in ap-*) budget=() ;; esac
    run "$(basename "$m") --method $method" "$m" --method "$method" "${budget[@]}"
  done
  run "$(basename "$m") --method ap-pi --evaluation krylov" "$m" --evaluation krylov
  run "$(basename "$m") --method ap-vi --tolerance 1e-4" "$m" --method ap-vi --tolerance 1e-4
  "$new/apsolve" "$m" -q --threads 1 -o "$tmp/stored.json" 2>/dev/null &&
    run "$(basename "$m") evaluate" evaluate "$m" "$tmp/stored.json"
done
echo "compare-solutions: $same identical, $refused refused alike, $differ different"
[ "$differ" -eq 0 ]
