add_executable(mimesh main.cpp cli_options.cpp progress_line.cpp resample_command.cpp run_report.cpp compare_command.cpp
  check_command.cpp pyramid_run.cpp boolean_command.cpp csg_command.cpp csg_scene.cpp solid_run.cpp interrupt.cpp
  batch_command.cpp batch_item.cpp batch_list.cpp batch_summary.cpp)
target_link_libraries(mimesh PRIVATE mi_ooc mi_core CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt mi_warnings)
target_include_directories(mimesh PRIVATE ${MI_GENERATED_INCLUDE_DIR})  # mi/version.h
