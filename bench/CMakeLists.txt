# Google Benchmark programs (Release builds; MI_BUILD_BENCH=ON). They take their inputs from
# the test support library, so they need MI_BUILD_TESTS=ON too. See docs/benchmarks.md.
find_package(benchmark REQUIRED)

add_library(mi_bench_meshes STATIC bench_meshes.cpp)
target_include_directories(mi_bench_meshes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mi_bench_meshes PUBLIC mi_core mi_test_support PRIVATE mi_warnings)

foreach(name discretize_bench spill_bench reconstruct_bench)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE mi_bench_meshes mi_ooc benchmark::benchmark mi_warnings)
endforeach()
