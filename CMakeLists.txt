cmake_minimum_required(VERSION 3.25)
project(apsolve VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(APSOLVE_BUILD_TESTS "Build the doctest suites" ON)
option(APSOLVE_BUILD_TOOLS "Build apsolve, apgen and the benchmarks" ON)
option(APSOLVE_BUILD_PROOFS_CHECK "Build the proofs-check program" ON)
# ON by default with the toolchain the project is built and tested with (Debian 12's GCC 12), so
# that the README's build command and the checks (tools/check.sh, which asks for ON) configure
# build/ alike and the checks rebuild nothing the first command built.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_GREATER_EQUAL 12
   AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  set(APSOLVE_WARNINGS_DEFAULT ON)
else()
  set(APSOLVE_WARNINGS_DEFAULT OFF)
endif()
option(APSOLVE_WARNINGS_AS_ERRORS "Treat compiler warnings as errors (default ON with GCC 12)" ${APSOLVE_WARNINGS_DEFAULT})
option(APSOLVE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(APSOLVE_FUZZ "Build the libFuzzer harnesses in fuzz/ (clang only; implies ASan+UBSan)" OFF)
option(APSOLVE_WITH_APAC "Build the AP-AC module (libtorch + MuJoCo) when both are found" ON)
option(APSOLVE_WITH_PYTHON "Build the Python package apsolve (pybind11, docs/python.md)" ON)
option(APSOLVE_WITH_PETSC "Build apsolve-mpi (distributed AP-PI on PETSc and MPI) when PETSc is found" ON)
option(APSOLVE_REQUIRE_ALL "Every module requested above must be built: a missing dependency is a configure error naming its Debian package (CI)" OFF)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(apsolve_modules)

# Debian's python3-numpy, -scipy, -pytest and pybind11 are installed for /usr/bin/python3, not for
# an interpreter that happens to come first on PATH (pyenv, venvs).
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()

apsolve_debian_packages(core build-essential cmake libeigen3-dev nlohmann-json3-dev libfmt-dev
                        libboost-graph-dev libsuitesparse-dev)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(fmt REQUIRED)
find_package(Boost 1.74 REQUIRED COMPONENTS graph)
find_package(UMFPACK REQUIRED)
find_package(OpenMP REQUIRED)
find_package(Threads REQUIRED)
if(APSOLVE_BUILD_TOOLS)
  apsolve_debian_packages(tools libcli11-dev gnuplot-nox graphviz)
  find_package(CLI11 2.0 REQUIRED)
endif()
if(APSOLVE_BUILD_TESTS)
  apsolve_debian_packages(tests doctest-dev)
  find_package(doctest REQUIRED)
endif()
if(APSOLVE_FUZZ)
  apsolve_debian_packages(fuzz clang-14 libclang-rt-14-dev libomp-14-dev)
endif()

if(APSOLVE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "APSOLVE_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  # Coverage instrumentation everywhere; only the harnesses link libFuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
elseif(APSOLVE_SANITIZE)
  # Everything in the tree, third-party headers included, so that ODR and container checks agree.
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

add_library(apsolve_warnings INTERFACE)
# -Wno-restrict: GCC 12 false positive on std::string concatenation (GCC PR 105329).
target_compile_options(apsolve_warnings INTERFACE -Wall -Wextra -Wpedantic
  $<$<AND:$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-restrict>
  $<$<BOOL:${APSOLVE_WARNINGS_AS_ERRORS}>:-Werror>)

if(APSOLVE_BUILD_TESTS)
  enable_testing()
endif()

add_subdirectory(src)
# The deep-RL module (Section 4): built when libtorch and MuJoCo are found.
set(APSOLVE_APAC_ENABLED OFF)
if(APSOLVE_WITH_APAC)
  include(apsolve_apac_deps)
  if(Torch_FOUND AND mujoco_FOUND)
    set(APSOLVE_APAC_ENABLED ON)
    add_subdirectory(src/apac)
  endif()
endif()
# The distributed engine (docs/mpi.md): built when PETSc and Open MPI are found.
if(APSOLVE_WITH_PETSC)
  include(apsolve_petsc)
  if(APSOLVE_PETSC_ENABLED)
    add_subdirectory(src/mpi)
  endif()
endif()
if(APSOLVE_BUILD_TOOLS)
  add_subdirectory(tools)
endif()
if(APSOLVE_BUILD_TESTS OR APSOLVE_BUILD_PROOFS_CHECK)
  add_subdirectory(tests/reference)  # shared by tests/ and proofs-check/
endif()
# The Python package (python/): pybind11 extension plus the pure-Python apsolve package.
set(APSOLVE_PYTHON_ENABLED OFF)
if(APSOLVE_WITH_PYTHON)
  add_subdirectory(python)
endif()
if(APSOLVE_BUILD_PROOFS_CHECK AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/proofs-check/CMakeLists.txt")
  add_subdirectory(proofs-check)
endif()
if(APSOLVE_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(APSOLVE_FUZZ)
  add_subdirectory(fuzz)
endif()

message(STATUS "")
message(STATUS "apsolve ${PROJECT_VERSION} configuration summary")
message(STATUS "  build type        : ${CMAKE_BUILD_TYPE}")
message(STATUS "  compiler          : ${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}")
message(STATUS "  Eigen3            : ${Eigen3_VERSION}")
message(STATUS "  nlohmann_json     : ${nlohmann_json_VERSION}")
message(STATUS "  fmt               : ${fmt_VERSION}")
message(STATUS "  Boost.Graph       : ${Boost_VERSION}")
message(STATUS "  UMFPACK           : ${UMFPACK_LIBRARY}")
message(STATUS "  OpenMP            : ${OpenMP_CXX_VERSION}")
message(STATUS "  CLI11             : ${CLI11_VERSION} (tools: ${APSOLVE_BUILD_TOOLS})")
message(STATUS "  doctest           : ${doctest_VERSION} (tests: ${APSOLVE_BUILD_TESTS})")
message(STATUS "  proofs-check      : ${APSOLVE_BUILD_PROOFS_CHECK}")
message(STATUS "  sanitizers        : ${APSOLVE_SANITIZE}")
message(STATUS "  fuzz harnesses    : ${APSOLVE_FUZZ}")
message(STATUS "  AP-AC module      : ${APSOLVE_APAC_ENABLED} (requested: ${APSOLVE_WITH_APAC}; libtorch ${Torch_VERSION}, MuJoCo ${mujoco_VERSION}, SUMO ${APSOLVE_SUMO_BINARY})")
message(STATUS "  Python package    : ${APSOLVE_PYTHON_ENABLED} (requested: ${APSOLVE_WITH_PYTHON}${APSOLVE_PYTHON_SUMMARY})")
message(STATUS "  PETSc/MPI engine  : ${APSOLVE_PETSC_ENABLED} (requested: ${APSOLVE_WITH_PETSC}; PETSc ${PETSC_VERSION}, ${MPIEXEC_EXECUTABLE})")
message(STATUS "  every module      : ${APSOLVE_REQUIRE_ALL} (APSOLVE_REQUIRE_ALL)")
message(STATUS "  warnings = errors : ${APSOLVE_WARNINGS_AS_ERRORS} (APSOLVE_WARNINGS_AS_ERRORS)")
message(STATUS "")
apsolve_write_package_list()
