# libFuzzer targets (clang only): configure with CXX=clang++-14 -DMI_FUZZ=ON; see docs/fuzzing.md.
foreach(target ply_fuzz obj_fuzz off_fuzz stl_fuzz spill_fuzz)
  add_executable(${target} ${target}.cpp)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/ooc/src)
  target_link_libraries(${target} PRIVATE mi_ooc mi_warnings)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
