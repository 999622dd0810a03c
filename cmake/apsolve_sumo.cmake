# The SUMO traffic-light task (sumo-2x2) of apsolve_apac: Debian's sumo 1.15 ships libtracicpp
# (the C++ TraCI client, target SUMO::libtracicpp) with a CMake config in /usr/share/sumo/cmake;
# the task also runs the `sumo`, `netgenerate` (paper scenario) and `netconvert` (sumo-rl
# scenario) binaries. Included from src/apac/CMakeLists.txt
# after apsolve_apac is defined; without SUMO the task is left out.
apsolve_debian_packages("AP-AC SUMO task" sumo sumo-tools)
find_package(SUMO CONFIG QUIET HINTS /usr/share/sumo/cmake)
find_program(APSOLVE_SUMO_BINARY sumo)
find_program(APSOLVE_NETGENERATE_BINARY netgenerate)
find_program(APSOLVE_NETCONVERT_BINARY netconvert)
if(TARGET SUMO::libtracicpp AND APSOLVE_SUMO_BINARY AND APSOLVE_NETGENERATE_BINARY
   AND APSOLVE_NETCONVERT_BINARY)
  file(GLOB APSOLVE_SUMO_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/apac/sumo/*.cpp)
  target_sources(apsolve_apac PRIVATE ${APSOLVE_SUMO_SOURCES})
  target_link_libraries(apsolve_apac PRIVATE SUMO::libtracicpp)
  # PUBLIC: tasks.cpp and the tests see whether the task exists.
  target_compile_definitions(apsolve_apac PUBLIC APSOLVE_WITH_SUMO_TASK
    PRIVATE APSOLVE_SUMO_BINARY="${APSOLVE_SUMO_BINARY}"
            APSOLVE_NETGENERATE_BINARY="${APSOLVE_NETGENERATE_BINARY}"
            APSOLVE_NETCONVERT_BINARY="${APSOLVE_NETCONVERT_BINARY}")
  message(STATUS "AP-AC: SUMO task sumo-2x2 enabled (${APSOLVE_SUMO_BINARY})")
else()
  apsolve_module_missing("AP-AC SUMO task sumo-2x2" "SUMO (libtracicpp, sumo, netgenerate, netconvert)" "sumo")
endif()
