# mi_core: the Marching Intersections algorithm. No file I/O, no Boost; TBB only via parallel.h.
add_library(mi_core
  src/status.cpp
  src/types.cpp
  src/vertex_attributes.cpp
  src/grid.cpp
  src/grid_sizing.cpp
  src/progress.cpp
  src/discretize.cpp
  src/slab.cpp
  src/intercept_table.cpp
  src/parallel.cpp
  src/mc_table.cpp
  src/reconstruct.cpp
  src/hole_closer.cpp
  src/loop_triangulation.cpp
  src/line_rule.cpp
  src/mesh_slab_source.cpp
  src/pipeline.cpp
  src/sources/affine.cpp
  src/sources/node_field_source.cpp
  src/sources/primitive_source.cpp
  src/sources/implicit_source.cpp
  src/sources/expression.cpp
  src/sources/boolean_source.cpp
  src/sources/csg_tree.cpp
  src/lod.cpp
  src/exact_predicates.cpp
  src/triangle_intersection.cpp
)
target_include_directories(mi_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
set_target_properties(mi_core PROPERTIES OUTPUT_NAME mimesh_core EXPORT_NAME core)
target_link_libraries(mi_core PUBLIC TBB::tbb PRIVATE $<BUILD_INTERFACE:mi_warnings>)
