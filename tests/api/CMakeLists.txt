# The library's facade (mi/mimesh.h), as a user calls it.
mi_add_test(api_facade_test facade_test.cpp)
target_link_libraries(api_facade_test PRIVATE mi_api)
