# mi_ooc: files and memory: mesh readers/writers, spill files, the slab pipeline.
add_library(mi_ooc
  src/mesh_reader.cpp
  src/compressed_input.cpp
  src/mesh_writer.cpp
  src/file_io.cpp
  src/output_file.cpp
  src/obj_reader.cpp
  src/off_reader.cpp
  src/ply_header.cpp
  src/ply_reader.cpp
  src/stl_reader.cpp
  src/ram_budget.cpp
  src/run_planner.cpp
  src/spill_file.cpp
  src/spill_slab_store.cpp
  src/stale_temporaries.cpp
  src/mapped_mesh.cpp
  src/external_dereference.cpp
  src/windowed_mesh.cpp
  src/slab_planner.cpp
  src/budget_resample.cpp
  src/budgeted_read.cpp
)
target_include_directories(mi_ooc PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
set_target_properties(mi_ooc PROPERTIES OUTPUT_NAME mimesh_ooc EXPORT_NAME ooc)
target_link_libraries(mi_ooc PUBLIC mi_core PRIVATE $<BUILD_INTERFACE:mi_warnings> Boost::iostreams PkgConfig::ZSTD xxhash)
