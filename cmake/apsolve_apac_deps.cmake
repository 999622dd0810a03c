# libtorch (Debian's libtorch-dev, CPU) and MuJoCo (libmujoco-dev 2.2.2) for the AP-AC module.
find_package(Torch QUIET)
find_package(mujoco QUIET)
if(TARGET mujoco::mujoco)
  # Debian's exported target names /usr/include/libqhull_r, which exists only with
  # libqhull-dev; MuJoCo's public headers never include qhull, so drop the path.
  get_target_property(_mj_inc mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
  if(_mj_inc)
    list(FILTER _mj_inc EXCLUDE REGEX "qhull")
    set_target_properties(mujoco::mujoco PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_mj_inc}")
  endif()
endif()
# libtorch-dev's CMake config runs on OpenBLAS; the OpenMP build keeps training single-threaded
# under OMP_NUM_THREADS=1 like the rest of the toolkit.
apsolve_debian_packages(AP-AC libtorch-dev libopenblas0-openmp libmujoco-dev)
# mujocoConfig.cmake calls find_dependency(OpenGL), which libmujoco-dev does not pull in.
apsolve_debian_packages(AP-AC libgl-dev libegl-dev libglu1-mesa-dev libopengl-dev libglx-dev)
if(NOT Torch_FOUND)
  apsolve_module_missing(AP-AC libtorch libtorch-dev)
endif()
if(NOT mujoco_FOUND)
  apsolve_module_missing(AP-AC MuJoCo libmujoco-dev)
endif()
