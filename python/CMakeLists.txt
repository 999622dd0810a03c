# The Python package (docs/python.md): the extension apsolve._apsolve, built on the library,
# and the pure-Python package apsolve (with apsolve.mdptoolbox), assembled in
# <build>/python so that PYTHONPATH=<build>/python finds it; `cmake --install` copies it to
# APSOLVE_PYTHON_INSTALL_DIR.
apsolve_debian_packages(Python pybind11-dev python3-dev python3-numpy python3-scipy python3-pytest
                        python3-matplotlib)

find_package(Python3 COMPONENTS Interpreter Development.Module)
if(NOT Python3_Interpreter_FOUND)
  apsolve_module_missing(Python "the Python 3 interpreter" python3-dev)
  return()
endif()
if(NOT Python3_Development.Module_FOUND)
  apsolve_module_missing(Python "the Python 3 headers" python3-dev)
  return()
endif()
find_package(pybind11 CONFIG)
if(NOT pybind11_FOUND)
  apsolve_module_missing(Python "pybind11" pybind11-dev)
  return()
endif()
# Packages the interpreter must import: numpy for the package itself, the rest for scipy.sparse
# input, the tests and the example.
set(have_numpy OFF)
foreach(module numpy scipy pytest matplotlib)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import ${module}" RESULT_VARIABLE rc
                  OUTPUT_QUIET ERROR_QUIET)
  if(rc EQUAL 0)
    set(have_${module} ON)
  else()
    set(have_${module} OFF)
    apsolve_module_missing(Python "the Python module ${module} (for ${Python3_EXECUTABLE})"
                           python3-${module})
  endif()
endforeach()
if(NOT have_numpy)
  return()
endif()

pybind11_add_module(apsolve_python MODULE NO_EXTRAS
  src/module.cpp src/arrays.cpp src/solve.cpp)
target_link_libraries(apsolve_python PRIVATE apsolve fmt::fmt apsolve_warnings)
set_target_properties(apsolve_python PROPERTIES OUTPUT_NAME _apsolve
                      LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/apsolve)
# The static library goes into a shared object.
set_target_properties(apsolve PROPERTIES POSITION_INDEPENDENT_CODE ON)

file(GLOB_RECURSE APSOLVE_PY_SOURCES CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}/apsolve
     ${CMAKE_CURRENT_SOURCE_DIR}/apsolve/*.py)
set(copied)
foreach(file ${APSOLVE_PY_SOURCES})
  set(out ${PROJECT_BINARY_DIR}/python/apsolve/${file})
  add_custom_command(OUTPUT ${out}
                     COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/apsolve/${file} ${out}
                     DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/apsolve/${file})
  list(APPEND copied ${out})
endforeach()
add_custom_target(apsolve_python_files ALL DEPENDS ${copied})
add_dependencies(apsolve_python apsolve_python_files)

set(APSOLVE_PYTHON_INSTALL_DIR
    "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages" CACHE STRING
    "Where cmake --install puts the package apsolve, relative to the prefix")
install(TARGETS apsolve_python LIBRARY DESTINATION ${APSOLVE_PYTHON_INSTALL_DIR}/apsolve
        COMPONENT python)
install(DIRECTORY apsolve/ DESTINATION ${APSOLVE_PYTHON_INSTALL_DIR}/apsolve COMPONENT python
        FILES_MATCHING PATTERN "*.py" PATTERN "*.pyi" PATTERN "py.typed"
        PATTERN "__pycache__" EXCLUDE)

set(APSOLVE_PYTHON_ENABLED ON PARENT_SCOPE)
set(APSOLVE_PYTHON_SUMMARY "; Python ${Python3_VERSION} ${Python3_EXECUTABLE}, pybind11 ${pybind11_VERSION}"
    PARENT_SCOPE)

# Under the sanitizers the extension is instrumented but the interpreter is not: the tests
# preload the runtimes, and leaks are not checked (the interpreter keeps much until exit).
set(python_test_env PYTHONDONTWRITEBYTECODE=1)
if(APSOLVE_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set(runtimes)
  foreach(runtime libasan.so libubsan.so)
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=${runtime}
                    OUTPUT_VARIABLE path OUTPUT_STRIP_TRAILING_WHITESPACE)
    list(APPEND runtimes ${path})
  endforeach()
  list(JOIN runtimes ":" preload)
  list(APPEND python_test_env "LD_PRELOAD=${preload}"
       "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1:strict_string_checks=1")
endif()

if(APSOLVE_BUILD_TESTS AND have_pytest AND APSOLVE_BUILD_TOOLS)
  add_test(NAME python_package
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${PROJECT_SOURCE_DIR}/tests/python)
  set_tests_properties(python_package PROPERTIES TIMEOUT 600 ENVIRONMENT
    "PYTHONPATH=${PROJECT_BINARY_DIR}/python;APSOLVE_BUILD_DIR=${PROJECT_BINARY_DIR};APSOLVE_SOURCE_DIR=${PROJECT_SOURCE_DIR};${python_test_env}")
endif()

# `cmake --install` of the package alone into a scratch prefix; the installed copy must import
# and solve Figure 1 to its closed-form optimum gamma^6 / (1 - gamma).
if(APSOLVE_BUILD_TESTS)
  set(prefix ${PROJECT_BINARY_DIR}/python-install-test)
  add_test(NAME python_install COMMAND bash -c
    "rm -rf '${prefix}' && '${CMAKE_COMMAND}' --install '${PROJECT_BINARY_DIR}' --prefix '${prefix}' --component python >/dev/null && cd / && PYTHONPATH='${prefix}/${APSOLVE_PYTHON_INSTALL_DIR}' '${Python3_EXECUTABLE}' -c \"import apsolve; assert apsolve.__file__.startswith('${prefix}/'), apsolve.__file__; r = apsolve.solve(apsolve.load('${PROJECT_SOURCE_DIR}/models/figure1.json')); assert abs(r.objective - 0.95**6 / 0.05) <= r.error_bound, r.objective; print('installed apsolve', apsolve.__version__, 'objective', r.objective)\"")
  set_tests_properties(python_install PROPERTIES TIMEOUT 120 ENVIRONMENT "${python_test_env}")
endif()
