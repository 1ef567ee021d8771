find_package(GTest REQUIRED)
include(GoogleTest)

# Tests that read the third-party meshes find them through MIMESH_MESHES (default below) and
# skip themselves when the folder is absent.
set(MI_DEFAULT_MESH_DIR "${PROJECT_SOURCE_DIR}/../shared/data/meshes")

add_library(mi_test_support
  support/test_env.cpp
  support/resample_run.cpp
  support/test_meshes.cpp
  support/mesh_checks.cpp
  support/defect_meshes.cpp
)
target_include_directories(mi_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(mi_test_support PUBLIC
  MI_DEFAULT_MESH_DIR="${MI_DEFAULT_MESH_DIR}"
  MI_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
target_link_libraries(mi_test_support PUBLIC mi_ooc mi_analysis mi_core GTest::gtest PRIVATE mi_warnings)

# mi_add_test(name source...): one gtest executable per module, discovered by ctest.
function(mi_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE mi_test_support GTest::gtest_main mi_warnings)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(e2e)
add_subdirectory(tools)
add_subdirectory(ooc)
add_subdirectory(api)
