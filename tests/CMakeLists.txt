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
  # Output safety and hostile inputs; needs root (mknod) like CI and the development machines.
  add_test(NAME cli_output_safety COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_output_safety.sh
           ${PROJECT_BINARY_DIR}/bin ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli_output_safety PROPERTIES TIMEOUT 300)
endif()

if(APSOLVE_APAC_ENABLED)
  add_subdirectory(apac)
endif()
