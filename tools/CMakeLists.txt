add_subdirectory(mimesh)
