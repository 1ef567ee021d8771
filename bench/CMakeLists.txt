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

# Self-intersecting pairs by origin (docs/defects.md), a driver rather than a timing.
add_executable(hole_patch_pairs hole_patch_pairs.cpp)
target_link_libraries(hole_patch_pairs PRIVATE mi_ooc mi_analysis mi_core mi_warnings)

# The OpenVDB baseline of bench/vs_openvdb.sh, built only when OpenVDB is installed
# (scripts/install-deps.sh --bench). Found by hand: Debian's FindOpenVDB.cmake brings its own
# FindTBB, which clashes with the TBB config package found above, and Debian 12's ImathConfig
# references a Python module that is not installed.
find_path(MI_OPENVDB_INCLUDE_DIR openvdb/openvdb.h)
find_library(MI_OPENVDB_LIBRARY openvdb)
find_library(MI_IMATH_LIBRARY NAMES Imath-3_1 Imath)
if(MI_OPENVDB_INCLUDE_DIR AND MI_OPENVDB_LIBRARY AND MI_IMATH_LIBRARY)
  add_executable(openvdb_remesh openvdb_remesh.cpp)
  target_include_directories(openvdb_remesh SYSTEM PRIVATE ${MI_OPENVDB_INCLUDE_DIR})
  target_link_libraries(openvdb_remesh PRIVATE mi_ooc mi_core ${MI_OPENVDB_LIBRARY} ${MI_IMATH_LIBRARY} TBB::tbb CLI11::CLI11
                                               nlohmann_json::nlohmann_json mi_warnings)
else()
  message(STATUS "OpenVDB not found: bench/openvdb_remesh is not built")
endif()
