# End-to-end tests: whole runs on real meshes, and the mimesh binary itself.
add_library(mi_cli_run cli_run.cpp)
target_link_libraries(mi_cli_run PUBLIC mi_test_support PRIVATE mi_warnings)
target_compile_definitions(mi_cli_run PRIVATE MI_MIMESH_BINARY="$<TARGET_FILE:mimesh>")

mi_add_test(e2e_bunny_test bunny_test.cpp)
mi_add_test(e2e_cli_test cli_test.cpp)
target_link_libraries(e2e_cli_test PRIVATE mi_cli_run nlohmann_json::nlohmann_json)
add_dependencies(e2e_cli_test mimesh)
mi_add_test(e2e_real_meshes_test real_meshes_test.cpp)
mi_add_test(e2e_bad_files_test bad_files_test.cpp)
target_link_libraries(e2e_bad_files_test PRIVATE mi_cli_run)
add_dependencies(e2e_bad_files_test mimesh)
