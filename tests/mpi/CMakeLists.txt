# The distributed engine's tests: the doctest suites under mpirun with 1, 2 and 3 ranks, and the
# apsolve-mpi command line against apsolve.
add_executable(apsolve_mpi_tests main.cpp test_partition.cpp test_slice_reader.cpp test_agreement.cpp test_failure.cpp
                                 test_properties.cpp)
target_link_libraries(apsolve_mpi_tests PRIVATE apsolve_mpi apsolve_reference doctest::doctest fmt::fmt apsolve_warnings)
target_compile_definitions(apsolve_mpi_tests PRIVATE APSOLVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Open MPI refuses to run as root without these (CI containers run as root).
set(APSOLVE_MPI_ENV OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1)
# Under the sanitizers, leak checking is off for these tests only: Open MPI's plugins keep
# allocations until exit and are unloaded before LeakSanitizer runs, so their reports name no
# module and cannot be suppressed. Address and undefined-behaviour checks stay on.
if(APSOLVE_SANITIZE)
  list(APPEND APSOLVE_MPI_ENV "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1:strict_string_checks=1")
endif()
foreach(n 1 2 3)
  add_test(NAME mpi_agreement_${n}
           COMMAND ${MPIEXEC_EXECUTABLE} -n ${n} --oversubscribe $<TARGET_FILE:apsolve_mpi_tests>)
  set_tests_properties(mpi_agreement_${n} PROPERTIES ENVIRONMENT "${APSOLVE_MPI_ENV}" LABELS mpi TIMEOUT 120)
endforeach()
if(APSOLVE_BUILD_TOOLS)
  foreach(part agreement errors)
    add_test(NAME mpi_cli_${part} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi_cli.sh ${PROJECT_BINARY_DIR}/bin
                                          ${PROJECT_SOURCE_DIR} ${MPIEXEC_EXECUTABLE} ${part})
    set_tests_properties(mpi_cli_${part} PROPERTIES ENVIRONMENT "${APSOLVE_MPI_ENV}" LABELS mpi TIMEOUT 180)
  endforeach()
  # apsolve-mpi --property against apsolve --property (bounded, Pmin and Pmax; R[F], LRA and S refused).
  add_test(NAME mpi_cli_properties COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi_properties.sh ${PROJECT_BINARY_DIR}/bin
                                           ${PROJECT_SOURCE_DIR} ${MPIEXEC_EXECUTABLE})
  set_tests_properties(mpi_cli_properties PROPERTIES ENVIRONMENT "${APSOLVE_MPI_ENV}" LABELS mpi TIMEOUT 600)
endif()
