# The distributed engine: row slices, ordering, and the PETSc-based operators and solvers.
add_library(apsolve_mpi STATIC partition.cpp distributed.cpp distributed_solvers.cpp distributed_properties.cpp components.cpp
            policy_iteration.cpp)
target_include_directories(apsolve_mpi PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
# The solver loops (src/solvers/loops.hpp) are shared with the serial solvers.
target_include_directories(apsolve_mpi PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(apsolve_mpi PUBLIC apsolve PkgConfig::PETSC MPI::MPI_CXX
                      PRIVATE Boost::graph fmt::fmt Eigen3::Eigen apsolve_warnings)
