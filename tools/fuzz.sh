#!/usr/bin/env bash
# Builds the libFuzzer harnesses (clang, ASan+UBSan) and runs each for SECONDS, starting from
# the seeds (models/, tests/bad-models/, their CBOR/MessagePack forms, Figure 1's solution)
# plus the corpus earlier runs grew. Then replays fuzz/regressions/ (inputs that once crashed).
# Exits non-zero when a harness crashes; the crashing input is left in $FUZZ_BUILD/crashes/.
#   usage: tools/fuzz.sh SECONDS [HARNESS...]     (default: all nine)
#   FUZZ_BUILD (default build-fuzz), FUZZ_JOBS (build parallelism, default 2)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:?usage: tools/fuzz.sh SECONDS [HARNESS...]}
shift
harnesses=("$@")
[ ${#harnesses[@]} -gt 0 ] || harnesses=(fuzz_model_json fuzz_model_cbor fuzz_model_msgpack fuzz_model_binary fuzz_solution_json \
  fuzz_solution_cbor fuzz_solution_msgpack fuzz_explicit_tra fuzz_explicit_drn)
build=${FUZZ_BUILD:-build-fuzz}

if [ ! -f "$build/CMakeCache.txt" ]; then
  CXX=clang++-14 cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DAPSOLVE_FUZZ=ON -DAPSOLVE_WITH_APAC=OFF \
    -DAPSOLVE_BUILD_TESTS=OFF -DAPSOLVE_BUILD_TOOLS=OFF -DAPSOLVE_BUILD_PROOFS_CHECK=OFF >/dev/null
fi
cmake --build "$build" -j"${FUZZ_JOBS:-2}" --target make_seeds "${harnesses[@]}" >/dev/null

seeds="$build/seeds"
rm -rf "$seeds"
shopt -s nullglob
"$build/fuzz/make_seeds" "$seeds" models/*.json tests/bad-models/*.{json,cbor,msgpack,fab}
# The explicit readers' seeds: each fixture's .tra with its companions joined by "%%" lines
# (fuzz/fuzz_explicit.cpp), each bad explicit file alone; the DRN files as they are.
mkdir -p "$seeds/explicit_tra" "$seeds/explicit_drn"
for tra in tests/explicit/*.tra tests/explicit/storm/*.tra models/prism/*.tra tests/bad-models/explicit-*.tra; do
  stem=${tra%.tra}
  out="$seeds/explicit_tra/$(echo "$stem" | tr / _)"
  cat "$tra" >"$out"
  for ext in lab srew trew sta; do
    [ -f "$stem.$ext" ] || break
    printf '\n%%%%\n' >>"$out"
    cat "$stem.$ext" >>"$out"
  done
done
for drn in tests/explicit/*.drn tests/bad-models/explicit-drn-*.drn; do cp "$drn" "$seeds/explicit_drn/"; done
shopt -u nullglob
mkdir -p "$build/crashes" "$build/logs"

status=0
for h in "${harnesses[@]}"; do
  corpus="$build/corpus/$h"
  mkdir -p "$corpus"
  dirs=("$corpus" "$seeds/${h#fuzz_}")
  [ -d "fuzz/regressions/$h" ] && dirs+=("fuzz/regressions/$h")
  log="$build/logs/$h.log"
  # -rss_limit_mb: the harness's own memory limit is 64 MiB, so 2 GiB means a leak or a guard
  # that failed; -timeout: no single input may take 10 s.
  if "$build/fuzz/$h" -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=10 \
      -print_final_stats=1 -artifact_prefix="$build/crashes/$h-" "${dirs[@]}" >"$log" 2>&1; then
    result=ok
  else
    result=CRASH
    status=1
    tail -40 "$log"
  fi
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | cut -d' ' -f2)
  size=$(find "$corpus" -type f | wc -l)
  echo "fuzz: $h $result: ${runs:-?} executions in ${seconds} s (${rate:-?}/s), coverage ${cov:-?} edges, corpus $size files"
done
exit $status
