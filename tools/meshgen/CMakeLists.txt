add_executable(meshgen meshgen.cpp)
target_link_libraries(meshgen PRIVATE CLI11::CLI11 mi_warnings)
