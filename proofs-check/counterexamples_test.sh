#!/usr/bin/env bash
# --counterexamples N: the first N failing models of a property are shrunk and written (the
# k-th as ...-k.json), each replays as failing, and the JSON report lists every failing model.
# Usage: counterexamples_test.sh PROOFS_CHECK
set -euo pipefail
pc=$1
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
rc=0
"$pc" --only "Theorem 1" --models 6 --seed 1 --inject-fault --counterexamples 2 --counterexample-dir "$dir" \
  --output "$dir/report.json" > "$dir/out.txt" || rc=$?
[ "$rc" -eq 1 ] || { echo "expected exit 1 (violations), got $rc"; exit 1; }
for f in proofs-check-counterexample-theorem-1.json proofs-check-counterexample-theorem-1-2.json; do
  [ -f "$dir/$f" ] || { echo "missing $f"; ls "$dir"; exit 1; }
  rc=0; "$pc" --replay "$dir/$f" > /dev/null || rc=$?
  [ "$rc" -eq 1 ] || { echo "$f: replay exit $rc, expected 1 (still failing)"; exit 1; }
done
[ ! -e "$dir/proofs-check-counterexample-theorem-1-3.json" ] || { echo "a third file was written"; exit 1; }
python3 - "$dir/report.json" "$dir/out.txt" <<'PY'
import json, sys
p = json.load(open(sys.argv[1]))["properties"][0]
failing = p["failing_models"]
assert len(failing) == p["models"], (len(failing), p["models"])  # the fault fails every model
assert sum(f["violations"] for f in failing) == p["violations"]
assert len(p["more_counterexample_files"]) == 1
out = open(sys.argv[2]).read()
assert out.count("also failing: ") == len(failing) - 2, out
PY
echo "counterexamples: ok"
