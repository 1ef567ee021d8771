mi_add_test(e2e_bunny_test bunny_test.cpp)
