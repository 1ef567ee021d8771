# mi_analysis: what is measured on meshes, not part of MI: topology (closed, manifold, oriented),
# distance between surfaces, sampling, comparison, self-intersections, and the in-core simplifier
# after MI (meshoptimizer). Used by the tools, the tests and the benchmarks; mi_core needs none of it.
add_library(mi_analysis
  src/mesh_topology.cpp
  src/surface_distance.cpp
  src/surface_sampling.cpp
  src/mesh_compare.cpp
  src/self_intersection.cpp
  src/simplify.cpp
)
target_include_directories(mi_analysis PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
find_package(meshoptimizer REQUIRED)
target_link_libraries(mi_analysis PUBLIC mi_core PRIVATE meshoptimizer::meshoptimizer $<BUILD_INTERFACE:mi_warnings>)
