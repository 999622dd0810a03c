# libFuzzer harnesses (APSOLVE_FUZZ, clang only): fa-mdp/1 in JSON, CBOR and MessagePack, the
# binary container, ap-solution/1 in JSON, CBOR and MessagePack, and the explicit models of PRISM and Storm (.tra and companions, DRN). tools/fuzz.sh builds them, writes the seeds and runs each for a bounded time.
foreach(encoding json cbor msgpack)
  add_executable(fuzz_model_${encoding} fuzz_model.cpp)
  target_compile_definitions(fuzz_model_${encoding} PRIVATE APSOLVE_FUZZ_ENCODING=apsolve::Encoding::${encoding})
  list(APPEND APSOLVE_FUZZERS fuzz_model_${encoding})
endforeach()
add_executable(fuzz_model_binary fuzz_model_binary.cpp)
list(APPEND APSOLVE_FUZZERS fuzz_model_binary)
foreach(encoding json cbor msgpack)
  add_executable(fuzz_solution_${encoding} fuzz_solution.cpp)
  target_compile_definitions(fuzz_solution_${encoding} PRIVATE APSOLVE_FUZZ_ENCODING=apsolve::Encoding::${encoding})
  list(APPEND APSOLVE_FUZZERS fuzz_solution_${encoding})
endforeach()
# The explicit readers: PRISM's and Storm's files (split at "%%" lines), and DRN.
add_executable(fuzz_explicit_tra fuzz_explicit.cpp)
add_executable(fuzz_explicit_drn fuzz_explicit.cpp)
target_compile_definitions(fuzz_explicit_drn PRIVATE APSOLVE_FUZZ_DRN=1)
list(APPEND APSOLVE_FUZZERS fuzz_explicit_tra fuzz_explicit_drn)

foreach(fuzzer ${APSOLVE_FUZZERS})
  target_link_libraries(${fuzzer} PRIVATE apsolve apsolve_warnings)
  target_link_options(${fuzzer} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${fuzzer} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
endforeach()

add_executable(make_seeds make_seeds.cpp)
target_link_libraries(make_seeds PRIVATE apsolve apsolve_warnings)
set_target_properties(make_seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
