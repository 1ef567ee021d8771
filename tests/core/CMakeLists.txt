mi_add_test(core_analysis_test mesh_topology_test.cpp surface_distance_test.cpp)
mi_add_test(core_mc_test mc_table_test.cpp)
mi_add_test(core_resample_test discretize_test.cpp resample_test.cpp self_intersection_free_test.cpp cancel_test.cpp
  grid_sizing_test.cpp)
mi_add_test(core_quality_test lod_test.cpp compare_test.cpp check_test.cpp simplify_test.cpp)
mi_add_test(core_sources_test primitive_source_test.cpp implicit_source_test.cpp boolean_test.cpp)
mi_add_test(core_hole_test hole_test.cpp)
mi_add_test(core_defects_test defects_test.cpp)
