# AP-AC (Section 4, Algorithm 2): environments, the persistent wrapper, networks, the trainer.
# Its own library so that the tabular toolkit never depends on libtorch.
file(GLOB APSOLVE_APAC_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/mujoco/*.cpp)
add_library(apsolve_apac ${APSOLVE_APAC_SOURCES})
target_compile_features(apsolve_apac PUBLIC cxx_std_20)
target_link_libraries(apsolve_apac PUBLIC apsolve ${TORCH_LIBRARIES} PRIVATE mujoco::mujoco fmt::fmt apsolve_warnings)
target_include_directories(apsolve_apac PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# The MJCF files of models/mujoco; APSOLVE_MUJOCO_MODELS overrides at run time.
target_compile_definitions(apsolve_apac PRIVATE
  APSOLVE_MUJOCO_MODELS_DIR="${PROJECT_SOURCE_DIR}/models/mujoco")
# The SUMO traffic-light task (sumo-2x2): adds src/apac/sumo/*.cpp and libtracicpp when Debian's
# sumo is installed (cmake/apsolve_sumo.cmake).
include(apsolve_sumo)
