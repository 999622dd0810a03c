#!/usr/bin/env bash
# Everything CI runs (.ci/run), in order, stopping at the first failure:
#   1. the Release build (warnings are errors) with every module required
#      (APSOLVE_REQUIRE_ALL: a missing dependency fails configure, naming its Debian package)
#      and the whole ctest suite, the AP-AC suites, the setup-package check and the
#      documentation transcripts included;
#   2. the sanitizer build (ASan + UBSan, preset "sanitize") and its ctest, the small
#      proofs-check included; tests labelled `benchmark` are left out (timings mean nothing
#      under the sanitizers) and so is the `mutation` subset (it rebuilds the library for each
#      fault, which stage 1 already did); the modules around third-party runtimes that are not built with
#      the sanitizers (AP-AC on libtorch, the Python module, the MPI engine) are checked in
#      stage 1 only;
#   3. the libFuzzer harnesses, FUZZ_SECONDS (default 60) each, from the seed corpus.
# Build folders: APSOLVE_BUILD_DIR (build), APSOLVE_SANITIZE_DIR (build-sanitize), FUZZ_BUILD
# (build-fuzz). Each stage prints its wall time.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${APSOLVE_BUILD_DIR:-build}
sanitize=${APSOLVE_SANITIZE_DIR:-build-sanitize}
export FUZZ_BUILD=${FUZZ_BUILD:-build-fuzz}
start=$SECONDS last=$SECONDS
stage() { echo "check: $1 took $((SECONDS - last)) s ($((SECONDS - start)) s in all)"; last=$SECONDS; }

cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DAPSOLVE_WARNINGS_AS_ERRORS=ON \
  -DAPSOLVE_REQUIRE_ALL=ON
cmake --build "$build" -j2
stage "release build"
ctest --test-dir "$build" --output-on-failure -j2
stage "release tests"

cmake -S . -B "$sanitize" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DAPSOLVE_SANITIZE=ON \
  -DAPSOLVE_WARNINGS_AS_ERRORS=ON -DAPSOLVE_REQUIRE_ALL=ON -DAPSOLVE_WITH_APAC=OFF \
  -DAPSOLVE_WITH_PYTHON=OFF -DAPSOLVE_WITH_PETSC=OFF
cmake --build "$sanitize" -j2
stage "sanitizer build"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1 \
UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir "$sanitize" --output-on-failure -j2 -LE "benchmark|mutation"
stage "sanitizer tests"

bash tools/fuzz.sh "${FUZZ_SECONDS:-60}"
stage "bounded fuzz runs"
