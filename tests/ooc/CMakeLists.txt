mi_add_test(ooc_spill_test spill_test.cpp)
