mi_add_test(ooc_spill_test spill_test.cpp)
mi_add_test(ooc_rss_test rss_test.cpp)
target_compile_definitions(ooc_rss_test PRIVATE MI_MIMESH_PATH="$<TARGET_FILE:mimesh>")
add_dependencies(ooc_rss_test mimesh)
