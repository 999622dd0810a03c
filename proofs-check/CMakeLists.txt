# proofs-check: the paper's claims as properties checked on many models (README.md).
# It parses its options with CLI11, found with the tools (APSOLVE_BUILD_TOOLS).
if(NOT TARGET CLI11::CLI11)
  message(STATUS "proofs-check skipped: it needs CLI11 (APSOLVE_BUILD_TOOLS=ON)")
  return()
endif()

file(GLOB PROOFS_CHECK_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(proofs_check ${PROOFS_CHECK_SOURCES})
target_link_libraries(proofs_check PRIVATE apsolve apsolve_reference CLI11::CLI11 fmt::fmt Eigen3::Eigen apsolve_warnings)
# The shipped models (models/figure1.json) are found through the source tree by default.
target_compile_definitions(proofs_check PRIVATE APSOLVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(proofs_check PROPERTIES OUTPUT_NAME proofs-check
                      RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

if(APSOLVE_BUILD_TESTS)
  add_test(NAME proofs_check_small COMMAND proofs_check --models 12 --seed 1)
  set_tests_properties(proofs_check_small PROPERTIES TIMEOUT 300)
  # Written counterexamples that once failed, replayed (exit 1 while one still fails):
  # random #3369 (seed 1, 5000 models): Pmin [F goal] needs 1e12 steps through held nodes
  # whose state has phase-0 Pmin = 0; the certifiable width once counted 1.
  add_test(NAME proofs_check_replay_pmin_steps
           COMMAND proofs_check --replay ${PROJECT_SOURCE_DIR}/tests/precision/random-3369-pmin-1e12.json)
  set_tests_properties(proofs_check_replay_pmin_steps PROPERTIES TIMEOUT 60)
  # random #2731 (seed 2, 5000 models, unshrunk): Rmax [F goal] of 9.8986e11 behind 1e-12
  # exits, where actions differ by gains of 0.01; the reference's policy iteration, whose
  # margin was 1e-14 of the terms (0.02), stopped 2.3e-3 below it, outside apsolve's bounds.
  add_test(NAME proofs_check_replay_rmax_margin
           COMMAND proofs_check --replay ${PROJECT_SOURCE_DIR}/tests/precision/random-2731-rmax-1e12.json)
  set_tests_properties(proofs_check_replay_rmax_margin PROPERTIES TIMEOUT 60)
  # random #4909 (seed 1, 5000 models), shrunk: Pmax [F goal] on a loop with 1e-12 exits ends
  # precision_limit with [0.4996, 0.5004] after 1e12 expected steps; Pmax's certifiable width
  # was 0 (now its policy's steps).
  add_test(NAME proofs_check_replay_pmax_steps
           COMMAND proofs_check --replay ${PROJECT_SOURCE_DIR}/tests/precision/random-4909-pmax-precision-limit.json)
  set_tests_properties(proofs_check_replay_pmax_steps PROPERTIES TIMEOUT 60)
  # random #2731 shrunk (a reward 0): Rmax [F goal] of 1.2e12 at precision_limit, width 4e9,
  # once a violation for want of a certifiable width (X / r_min has no r_min > 0).
  add_test(NAME proofs_check_replay_rmax_steps
           COMMAND proofs_check --replay ${PROJECT_SOURCE_DIR}/tests/precision/random-2731-rmax-zero-reward.json)
  set_tests_properties(proofs_check_replay_rmax_steps PROPERTIES TIMEOUT 60)
  # random #674 and #3435 (seed 2, 5000 models), shrunk: precision_limit on Pmax [safe U goal]
  # and Rmin [F goal] behind 1e-12 exits (1e12 steps, a reward 0: once no certifiable width),
  # and on Rmax [F goal] of 1e24 with a reward 0 (steps 1e36: nothing certifiable in doubles).
  add_test(NAME proofs_check_replay_rmin_steps
           COMMAND proofs_check --replay ${PROJECT_SOURCE_DIR}/tests/precision/random-674-precision-limit.json)
  add_test(NAME proofs_check_replay_rmax_beyond_doubles
           COMMAND proofs_check --replay ${PROJECT_SOURCE_DIR}/tests/precision/random-3435-rmax-zero-reward.json)
  set_tests_properties(proofs_check_replay_rmin_steps proofs_check_replay_rmax_beyond_doubles PROPERTIES TIMEOUT 60)
  add_test(NAME proofs_check_counterexamples
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/counterexamples_test.sh $<TARGET_FILE:proofs_check>)
  set_tests_properties(proofs_check_counterexamples PROPERTIES TIMEOUT 120)
  # Every known fault (proofs-check --list-mutants) must be caught by some property.
  add_test(NAME proofs_check_mutants COMMAND proofs_check --all-mutants --models 8 --seed 1)
  set_tests_properties(proofs_check_mutants PROPERTIES TIMEOUT 600)
  # Source-level mutation testing (mutation/): a bounded subset, label `mutation`: five mutants
  # that proofs-check catches, so only the library and proofs-check are built in the scratch
  # copy of the tree (fast with ccache, which it uses when found); it runs alone.
  apsolve_debian_packages(proofs-check python3)
  find_package(Python3 COMPONENTS Interpreter)
  if(Python3_Interpreter_FOUND)
    add_test(NAME proofs_check_mutation_subset
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/mutation/mutation.py
                     --source ${PROJECT_SOURCE_DIR} --scratch ${PROJECT_BINARY_DIR}/mutation-ctest
                     --only operators-best-free-skips-first,evaluation-direct-rhs,certify-bound-post-cycle,ap-vi-policy-skip-phase-0,ap-pi-plain-improvement
                     --models 8 --seed 1 --proofs-check-only)
    set_tests_properties(proofs_check_mutation_subset PROPERTIES LABELS mutation TIMEOUT 1800
                         RUN_SERIAL TRUE)
  else()
    apsolve_module_missing(proofs-check "Python 3 (the mutation-testing script)" python3)
  endif()
endif()
