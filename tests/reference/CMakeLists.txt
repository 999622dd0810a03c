# apsolve_reference: the independent references shared by the doctest suites and proofs-check.
# It reads only the Model's arrays; it must never call the library's schedule, kernel,
# evaluation or solvers (that is what makes agreement with them mean something).
add_library(apsolve_reference STATIC reference.cpp random_model.cpp model_diff.cpp
            property_reference.cpp)
target_include_directories(apsolve_reference PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(apsolve_reference PUBLIC apsolve PRIVATE fmt::fmt Eigen3::Eigen apsolve_warnings)
