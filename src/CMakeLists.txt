add_library(apsolve
  big_memory.cpp
  errors.cpp
  limits.cpp
  output_file.cpp
  schedule.cpp
  model.cpp
  model_sink.cpp
  policy.cpp
  model_checks.cpp
)
# Sources of the later modules are appended here as they land.
file(GLOB APSOLVE_MODULE_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/format/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/solvers/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/solvers/evaluation/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/generators/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/baselines/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/analysis/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/properties/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/report/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/front_door/*.cpp)
target_sources(apsolve PRIVATE ${APSOLVE_MODULE_SOURCES})
target_compile_features(apsolve PUBLIC cxx_std_20)
target_include_directories(apsolve PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
target_include_directories(apsolve PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# Only what the public headers use is PUBLIC: nlohmann::json (format.hpp) and OpenMP.
target_link_libraries(apsolve
  PUBLIC nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX
  PRIVATE fmt::fmt Eigen3::Eigen SuiteSparse::UMFPACK Boost::graph apsolve_warnings)
# gzip-compressed explicit models (src/format/explicit_lines.hpp and its readers).
if(APSOLVE_ZLIB_ENABLED)
  target_link_libraries(apsolve PRIVATE ZLIB::ZLIB)
  set_property(SOURCE format/explicit_reader.cpp format/drn_reader.cpp APPEND PROPERTY COMPILE_DEFINITIONS
               APSOLVE_HAVE_ZLIB=1)
endif()
