add_subdirectory(mimesh)
add_subdirectory(meshgen)
