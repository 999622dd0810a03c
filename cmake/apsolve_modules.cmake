# Optional modules and the Debian packages they need, in one place.
#
# apsolve_debian_packages(MODULE pkg...) records the packages a module looks for; the list is
# written to <build>/apsolve-debian-packages.txt at the end of configure, and the ctest
# `setup_packages` checks it (and every path the configuration found) against tools/setup.sh.
#
# apsolve_module_missing(MODULE WHAT PACKAGE) reports a missing dependency: a configure error
# naming the package under APSOLVE_REQUIRE_ALL (CI), otherwise a message and the module is
# skipped (a plain local build).
function(apsolve_debian_packages module)
  set_property(GLOBAL APPEND PROPERTY APSOLVE_DEBIAN_PACKAGES ${ARGN})
  set_property(GLOBAL APPEND PROPERTY APSOLVE_MODULE_PACKAGES "${module}: ${ARGN}")
endfunction()

function(apsolve_module_missing module what package)
  if(APSOLVE_REQUIRE_ALL)
    message(FATAL_ERROR "${module}: ${what} not found; install the Debian package ${package} "
                        "(bash tools/setup.sh installs every package), or configure without "
                        "-DAPSOLVE_REQUIRE_ALL=ON to build without this module")
  endif()
  message(STATUS "${module}: ${what} not found (apt-get install ${package}); module skipped")
endfunction()

function(apsolve_write_package_list)
  get_property(packages GLOBAL PROPERTY APSOLVE_DEBIAN_PACKAGES)
  list(REMOVE_DUPLICATES packages)
  list(SORT packages)
  list(JOIN packages "\n" text)
  file(WRITE "${PROJECT_BINARY_DIR}/apsolve-debian-packages.txt" "${text}\n")
endfunction()
