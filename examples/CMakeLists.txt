# The examples are built against an installed mimesh, as a user's project would be:
#   cmake -S examples -B build-examples -DCMAKE_PREFIX_PATH=<prefix> && cmake --build build-examples
cmake_minimum_required(VERSION 3.25)
project(mimesh_examples LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(mimesh CONFIG REQUIRED)
message(STATUS "mimesh ${mimesh_VERSION} from ${mimesh_DIR}")

foreach(example resample_in_memory resample_file lod_pyramid csg_scene)
  add_executable(${example} ${example}.cpp)
  target_link_libraries(${example} PRIVATE mimesh::mimesh)
endforeach()
