# One doctest executable; every tests/test_*.cpp is a suite named after what it proves.
file(GLOB APSOLVE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(apsolve_tests main.cpp ${APSOLVE_TEST_SOURCES})
target_link_libraries(apsolve_tests PRIVATE apsolve doctest::doctest apsolve_warnings)
target_compile_definitions(apsolve_tests PRIVATE
  APSOLVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  APSOLVE_BINARY_DIR="${PROJECT_BINARY_DIR}")
include(doctest)
doctest_discover_tests(apsolve_tests)

if(APSOLVE_BUILD_TOOLS)
  # The bad-model corpus runs the real apsolve.
  target_compile_definitions(apsolve_tests PRIVATE APSOLVE_CLI="$<TARGET_FILE:apsolve_tool>")
  add_dependencies(apsolve_tests apsolve_tool)
  add_test(NAME cli_smoke COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_smoke.sh
           ${PROJECT_BINARY_DIR}/bin ${PROJECT_SOURCE_DIR})
  add_test(NAME ladder_smoke COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/ladder_smoke.sh
           ${PROJECT_BINARY_DIR}/bin)
  set_tests_properties(ladder_smoke PROPERTIES LABELS benchmark TIMEOUT 300)
endif()

if(APSOLVE_APAC_ENABLED)
  add_subdirectory(apac)
endif()

# Writes the binary bad models (make_bad_binaries tests/bad-models); not part of the suite.
add_executable(make_bad_binaries EXCLUDE_FROM_ALL make_bad_binaries.cpp)
target_link_libraries(make_bad_binaries PRIVATE apsolve apsolve_warnings)
