# Shared command-line plumbing (options, exit statuses, signals, progress) for every tool.
add_library(apsolve_cli STATIC cli/common.cpp cli/measure.cpp cli/compare.cpp cli/report.cpp)
target_include_directories(apsolve_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(apsolve_cli PUBLIC apsolve CLI11::CLI11 fmt::fmt PRIVATE apsolve_warnings)

# Executables: each tool is one source file (plus optional tools/<name>/ helpers); targets are
# <name>_tool because the library owns the name "apsolve".
foreach(tool apsolve apgen apbench apcomplexity)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${tool}.cpp)
    file(GLOB ${tool}_EXTRA CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${tool}/*.cpp)
    add_executable(${tool}_tool ${tool}.cpp ${${tool}_EXTRA})
    target_link_libraries(${tool}_tool PRIVATE apsolve_cli apsolve_warnings)
    set_target_properties(${tool}_tool PROPERTIES OUTPUT_NAME ${tool}
                          RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  endif()
endforeach()

# apcomplexity --quick in CI: every axis and method at tiny sizes; checks the outputs exist and
# that the required growth exponents were fitted (docs/benchmarks.md, "Complexity").
if(APSOLVE_BUILD_TESTS)
  add_test(NAME apcomplexity_quick
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/apcomplexity/check_quick.sh
                   $<TARGET_FILE:apcomplexity_tool> ${PROJECT_BINARY_DIR}/apcomplexity-quick)
  set_tests_properties(apcomplexity_quick PROPERTIES LABELS benchmark TIMEOUT 300)
endif()

# apac-train (the AP-AC module): built when libtorch and MuJoCo were found.
if(APSOLVE_APAC_ENABLED)
  add_executable(apac_train_tool apac-train.cpp)
  target_link_libraries(apac_train_tool PRIVATE apsolve_apac apsolve_cli apsolve_warnings)
  set_target_properties(apac_train_tool PROPERTIES OUTPUT_NAME apac-train
                        RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endif()

# apsolve-mpi (docs/mpi.md): built when PETSc and Open MPI were found.
if(APSOLVE_PETSC_ENABLED)
  add_executable(apsolve_mpi_tool apsolve-mpi.cpp)
  target_link_libraries(apsolve_mpi_tool PRIVATE apsolve_mpi apsolve_cli apsolve_warnings)
  set_target_properties(apsolve_mpi_tool PROPERTIES OUTPUT_NAME apsolve-mpi
                        RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endif()
