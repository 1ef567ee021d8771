# The subcommands, shared by mimesh and mimesh-mpi; main.cpp and resample_command.cpp differ
# between the two (MI_WITH_MPI) and are compiled for each.
add_library(mimesh_cli OBJECT cli_options.cpp progress_line.cpp run_report.cpp compare_command.cpp
  check_command.cpp pyramid_run.cpp boolean_command.cpp csg_command.cpp csg_scene.cpp bool_op_names.cpp solid_run.cpp interrupt.cpp
  batch_command.cpp batch_item.cpp batch_list.cpp batch_summary.cpp run_result.cpp)
target_link_libraries(mimesh_cli PUBLIC mi_ooc mi_analysis mi_core CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt
  PRIVATE mi_warnings)
target_include_directories(mimesh_cli PUBLIC ${MI_GENERATED_INCLUDE_DIR})  # mi/version.h

add_executable(mimesh main.cpp resample_command.cpp)
target_link_libraries(mimesh PRIVATE mimesh_cli mi_warnings)
# mimesh-mpi: the same commands, `resample` across the ranks of an MPI job (docs/distributed.md).
# A binary of its own, so that mimesh never loads the MPI libraries (1.7 MiB more resident).
if(MI_WITH_MPI)
  add_executable(mimesh-mpi main.cpp resample_command.cpp)
  target_link_libraries(mimesh-mpi PRIVATE mimesh_cli mi_dist mi_warnings)
  target_compile_definitions(mimesh-mpi PRIVATE MI_WITH_MPI=1)
  # Open MPI's link flags carry their own -rpath, which CMake cannot rewrite when installing.
  set_target_properties(mimesh-mpi PROPERTIES BUILD_WITH_INSTALL_RPATH ON)
endif()
