# mi_api (libmimesh, mimesh::mimesh): the facade of include/mi/mimesh.h over mi_core and mi_ooc.
add_library(mi_api
  src/mimesh.cpp
  src/mesh_ref_view.cpp
  src/run_control.cpp
  src/solid.cpp
)
target_include_directories(mi_api PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                         $<BUILD_INTERFACE:${MI_GENERATED_INCLUDE_DIR}>
                                         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(mi_api PUBLIC mi_ooc mi_core PRIVATE $<BUILD_INTERFACE:mi_warnings>)
set_target_properties(mi_api PROPERTIES OUTPUT_NAME mimesh EXPORT_NAME mimesh)

if(MI_BUILD_PYTHON)
  # The static libraries go into the Python extension too. Without semantic interposition the
  # compiler still inlines within a file, as in the executables' default (PIE) code.
  foreach(lib mi_core mi_ooc mi_api)
    set_target_properties(${lib} PROPERTIES POSITION_INDEPENDENT_CODE ON)
    target_compile_options(${lib} PRIVATE -fno-semantic-interposition)
  endforeach()
endif()

# What a library user includes; every other header stays in the source tree.
set(MI_PUBLIC_HEADERS
  ${CMAKE_CURRENT_SOURCE_DIR}/include/mi/mimesh.h
  ${PROJECT_SOURCE_DIR}/core/include/mi/status.h
  PARENT_SCOPE)
