#!/usr/bin/env bash
# apbench --ladder at a tiny size: both random rungs (c = 1 and L = 2) run, converge, report
# their sizes, and leave no model file behind.
set -euo pipefail
bin=$1
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
out=$("$bin/apbench" --ladder 300 --no-families --ladder-dir "$dir" --threads 1)
echo "$out"
[ "$(grep -c 'converged$' <<<"$out")" -eq 2 ]
grep -q '^random c=1  .* 300 .* 1500 .* 30000 |' <<<"$out"
grep -q '^random c=(1,2) L=2 .* 300 .* 1500 .* 30000 |' <<<"$out"
[ -z "$(ls -A "$dir")" ]
