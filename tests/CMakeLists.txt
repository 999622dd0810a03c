# One doctest executable; every tests/test_*.cpp is a suite named after what it proves.
file(GLOB APSOLVE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(apsolve_tests main.cpp ${APSOLVE_TEST_SOURCES})
target_link_libraries(apsolve_tests PRIVATE apsolve apsolve_reference doctest::doctest fmt::fmt Eigen3::Eigen apsolve_warnings)
# The solver loops (src/solvers/loops.hpp) are header templates: test_improvement_pass drives them.
target_include_directories(apsolve_tests PRIVATE ${PROJECT_SOURCE_DIR}/src)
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
  # Output safety and hostile inputs; needs root (mknod) like CI and the development machines.
  add_test(NAME cli_output_safety COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_output_safety.sh
           ${PROJECT_BINARY_DIR}/bin ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli_output_safety PROPERTIES TIMEOUT 300)
  # Files that change while read, simulations under signals, memory limits on endless input,
  # the baselines' caps and progress, invalid UTF-8, option messages (issue 36).
  add_test(NAME robustness COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/robustness.sh
           ${PROJECT_BINARY_DIR}/bin ${PROJECT_SOURCE_DIR})
  set_tests_properties(robustness PROPERTIES TIMEOUT 300)
endif()

if(APSOLVE_APAC_ENABLED)
  add_subdirectory(apac)
endif()

# tools/setup.sh installs every Debian package this configuration looked for or found.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME setup_packages COMMAND ${Python3_EXECUTABLE}
           ${PROJECT_SOURCE_DIR}/tools/check-setup-packages.py ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
  set_tests_properties(setup_packages PROPERTIES SKIP_RETURN_CODE 77)
else()
  apsolve_module_missing("test setup_packages" "python3" "python3")
endif()

# The HTML report's pages in headless Chromium through Selenium (tools/setup.sh installs both);
# fails, never skips, where they are missing.
if(APSOLVE_BUILD_TOOLS AND Python3_Interpreter_FOUND)
  add_test(NAME report_browser COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/report_browser.py
           --bin ${PROJECT_BINARY_DIR}/bin --source ${PROJECT_SOURCE_DIR} --scratch ${PROJECT_BINARY_DIR}/report-browser)
  set_tests_properties(report_browser PROPERTIES TIMEOUT 300)
endif()

# The transcripts of README.md and docs/*.md, re-run and compared (tools/check-transcripts.py).
# They show every tool, so they run where every tool is built (not in the sanitizer build).
file(GLOB APSOLVE_DOCS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/docs/*.md)
if(APSOLVE_BUILD_TOOLS AND APSOLVE_BUILD_PROOFS_CHECK AND APSOLVE_APAC_ENABLED AND Python3_Interpreter_FOUND)
  add_test(NAME doc_transcripts COMMAND ${Python3_EXECUTABLE}
           ${PROJECT_SOURCE_DIR}/tools/check-transcripts.py --bin ${PROJECT_BINARY_DIR}/bin
           --source ${PROJECT_SOURCE_DIR} --scratch ${PROJECT_BINARY_DIR}/transcripts
           ${PROJECT_SOURCE_DIR}/README.md ${APSOLVE_DOCS})
  # mpirun refuses root without these (CI runs as root).
  set_tests_properties(doc_transcripts PROPERTIES TIMEOUT 1200 ENVIRONMENT
    "OMP_NUM_THREADS=1;OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1")
else()
  message(STATUS "doc_transcripts: needs every tool, proofs-check and AP-AC; not registered")
endif()

# pip install from a clean clone into fresh venvs, and the wheel (tests/python_pip_install.sh);
# it builds the library and the module again, hence the label.
if(APSOLVE_PYTHON_ENABLED)
  apsolve_debian_packages(pip-install git python3-venv python3-pip python3-build python3-wheel
                          python3-setuptools)
  add_test(NAME python_pip_install COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/python_pip_install.sh
           ${PROJECT_SOURCE_DIR} ${Python3_EXECUTABLE})
  set_tests_properties(python_pip_install PROPERTIES LABELS builds TIMEOUT 1800
                       SKIP_RETURN_CODE 77)
endif()

if(APSOLVE_PETSC_ENABLED)
  add_subdirectory(mpi)
endif()

# Writes the binary bad models (make_bad_binaries tests/bad-models); not part of the suite.
add_executable(make_bad_binaries EXCLUDE_FROM_ALL make_bad_binaries.cpp)
target_link_libraries(make_bad_binaries PRIVATE apsolve apsolve_warnings)
