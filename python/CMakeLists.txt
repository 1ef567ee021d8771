# The Python module `mimesh` (pybind11): mimesh.resample(vertices, faces, ...) and friends over
# the facade of mi/mimesh.h. Installed into MI_PYTHON_INSTALL_DIR under the prefix.
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
pybind11_add_module(mimesh_python mimesh_module.cpp)
set_target_properties(mimesh_python PROPERTIES OUTPUT_NAME mimesh)
target_link_libraries(mimesh_python PRIVATE mi_api mi_warnings)

set(MI_PYTHON_INSTALL_DIR "lib/python3/dist-packages" CACHE STRING
    "Where `cmake --install` puts the Python module, relative to the prefix")
install(TARGETS mimesh_python LIBRARY DESTINATION "${MI_PYTHON_INSTALL_DIR}")

if(MI_BUILD_TESTS)
  add_test(NAME python_module
           COMMAND Python3::Interpreter -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python_module PROPERTIES
    ENVIRONMENT "PYTHONPATH=$<TARGET_FILE_DIR:mimesh_python>;MIMESH_CLI=$<TARGET_FILE:mimesh>;MIMESH_SAMPLE=${PROJECT_SOURCE_DIR}/docs/examples/bunny.ply"
    TIMEOUT 300)
endif()
