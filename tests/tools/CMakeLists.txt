# CLI-level tests: they run the mimesh binary of this build.
mi_add_test(tools_check_test check_cli_test.cpp)
target_compile_definitions(tools_check_test PRIVATE MIMESH_BINARY="$<TARGET_FILE:mimesh>")
target_link_libraries(tools_check_test PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(tools_check_test mimesh)
