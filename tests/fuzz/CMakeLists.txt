# libFuzzer targets (clang only): configure with CXX=clang++-14 -DMI_FUZZ=ON; see docs/fuzzing.md.
foreach(target ply_fuzz obj_fuzz off_fuzz stl_fuzz spill_fuzz mapped_fuzz expression_fuzz)
  add_executable(${target} ${target}.cpp)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/ooc/src)
  target_link_libraries(${target} PRIVATE mi_ooc mi_warnings)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
# The scene parser lives with the CLI: the target compiles it in.
add_executable(csg_scene_fuzz csg_scene_fuzz.cpp ${PROJECT_SOURCE_DIR}/tools/mimesh/csg_scene.cpp
                              ${PROJECT_SOURCE_DIR}/tools/mimesh/bool_op_names.cpp)
target_include_directories(csg_scene_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/tools/mimesh)
target_link_libraries(csg_scene_fuzz PRIVATE mi_ooc mi_core nlohmann_json::nlohmann_json mi_warnings)
target_link_options(csg_scene_fuzz PRIVATE -fsanitize=fuzzer)
