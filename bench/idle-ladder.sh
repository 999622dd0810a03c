#!/usr/bin/env bash
# The figures issue 35 asks for, to run on an idle machine from the repository root after a
# Release build (cmake --build build): the 10^7-state ladder rungs (c = 1 and c = (1,2) L = 2,
# AP-PI at tolerance 1e-3, 2 threads, the library's defaults) and the default solve of the
# 200-state random model (gamma 0.95, 8 actions, 5 successors; the pymdptoolbox comparison of
# docs/algorithms.md), fastest of 20 solves on one thread. The ladder needs about 19 GiB of memory
# and 13 GB of disk under DIR; it writes each model there and removes it after loading.
# It first brings the three tools in build/ up to date with the sources (a no-op when they are):
# timing an apsolve older than the tree measured the wrong code.
# Usage: bash bench/idle-ladder.sh [DIR]   (default /work/big; results are printed, nothing committed)
set -euo pipefail
dir=${1:-/work/big}
bin=build/bin
[[ -f build/CMakeCache.txt ]] || { echo "idle-ladder.sh: no build/ here: configure a Release build first (cmake -S . -B build -DCMAKE_BUILD_TYPE=Release)" >&2; exit 2; }
[[ $(sed -n 's/^CMAKE_BUILD_TYPE:STRING=//p' build/CMakeCache.txt) == Release ]] ||
  { echo "idle-ladder.sh: build/ is not a Release build: the timings would not be the library's" >&2; exit 2; }
cmake --build build --target apbench_tool apgen_tool apsolve_tool >&2 ||
  { echo "idle-ladder.sh: building apbench, apgen and apsolve in build/ failed" >&2; exit 2; }
mkdir -p "$dir"
echo "# $(date -u '+%Y-%m-%d %H:%M UTC'), main at $(git rev-parse --short HEAD), load: $(cut -d' ' -f1-3 /proc/loadavg)"

echo "## 200-state random model (gamma 0.95, |A| = 8, 5 successors): default AP-PI solve, 1 thread"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
$bin/apgen -o "$tmp/r200.json" random --states 200 --sizes 8 --persistence 1 --successors 5 --discount 0.95 --seed 1 >/dev/null
best=
for i in $(seq 20); do
  $bin/apsolve "$tmp/r200.json" --threads 1 -q -o "$tmp/sol.json" || true
  s=$(/usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['seconds'])" "$tmp/sol.json")
  best=$(/usr/bin/python3 -c "import sys; a=sys.argv[1]; b=float(sys.argv[2]); print(b if not a else min(float(a), b))" "$best" "$s")
done
echo "fastest of 20: $(/usr/bin/python3 -c "import sys; print(f'{1e3 * float(sys.argv[1]):.3f} ms')" "$best") (the solution file's seconds)"
if /usr/bin/python3 -c "import mdptoolbox" 2>/dev/null; then
  echo "(pymdptoolbox is installed: time its methods on the same arrays by hand; see docs/algorithms.md)"
fi

echo "## 10^7-state ladder rungs (1e9 entries), 2 threads"
/usr/bin/time -v $bin/apbench --ladder 10000000 --no-families --ladder-dir "$dir" --threads 2 2> "$tmp/time.txt"
grep -E "Elapsed|Maximum resident" "$tmp/time.txt"
