# The AP-AC suites: one doctest executable; every tests/apac/test_*.cpp proves one thing.
file(GLOB APSOLVE_APAC_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(apac_tests ${PROJECT_SOURCE_DIR}/tests/main.cpp ${APSOLVE_APAC_TEST_SOURCES})
target_link_libraries(apac_tests PRIVATE apsolve_apac mujoco::mujoco doctest::doctest fmt::fmt apsolve_warnings)
target_include_directories(apac_tests PRIVATE ${PROJECT_SOURCE_DIR}/src/apac)
target_compile_definitions(apac_tests PRIVATE APSOLVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
doctest_discover_tests(apac_tests TEST_PREFIX "apac: " PROPERTIES ENVIRONMENT OMP_NUM_THREADS=1)

if(APSOLVE_BUILD_TOOLS)
  # Every algorithm on every task for a few hundred steps, through apac-train.
  add_test(NAME apac_smoke COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/apac_smoke.sh
           $<TARGET_FILE:apac_train_tool> ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/apac-smoke)
  set_tests_properties(apac_smoke PROPERTIES TIMEOUT 900 ENVIRONMENT OMP_NUM_THREADS=1)

  # The experiment grid script: runs, resume, failure status and reports on a tiny Hopper grid.
  apsolve_debian_packages("AP-AC tests" python3 gnuplot-nox)
  find_package(Python3 COMPONENTS Interpreter)
  find_program(APSOLVE_GNUPLOT gnuplot)
  if(Python3_Interpreter_FOUND AND APSOLVE_GNUPLOT)
    add_test(NAME apac_experiments_smoke COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/apac_experiments_smoke.sh
             $<TARGET_FILE:apac_train_tool> ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/apac-experiments-smoke ${Python3_EXECUTABLE})
    set_tests_properties(apac_experiments_smoke PROPERTIES TIMEOUT 600 ENVIRONMENT OMP_NUM_THREADS=1)
    # The report's Figure-5 claims on synthetic runs whose verdicts follow from the data.
    add_test(NAME apac_claims COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/apac_claims_test.py
             ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/apac-claims)
    set_tests_properties(apac_claims PROPERTIES TIMEOUT 300)
  else()
    apsolve_module_missing("AP-AC test apac_experiments_smoke" "python3 and gnuplot" "python3 gnuplot-nox")
  endif()
endif()
