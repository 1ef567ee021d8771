# mi_api (libmimesh, mimesh::mimesh): the facade of include/mi/mimesh.h over mi_core and mi_ooc.
add_library(mi_api
  src/mimesh.cpp
  src/mesh_ref_view.cpp
  src/run_control.cpp
  src/solid.cpp
)
target_include_directories(mi_api PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(mi_api PUBLIC mi_ooc mi_core PRIVATE $<BUILD_INTERFACE:mi_warnings>)
set_target_properties(mi_api PROPERTIES OUTPUT_NAME mimesh EXPORT_NAME mimesh)

# What a library user includes; every other header stays in the source tree.
set(MI_PUBLIC_HEADERS
  ${CMAKE_CURRENT_SOURCE_DIR}/include/mi/mimesh.h
  ${PROJECT_SOURCE_DIR}/core/include/mi/status.h
  ${PROJECT_SOURCE_DIR}/core/include/mi/inside_rule.h
  PARENT_SCOPE)
