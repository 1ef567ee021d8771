# `cmake --install`: the mimesh command, the libraries, the public headers (the facade
# mi/mimesh.h and what it includes; the stage headers stay in the source tree), a CMake
# package (find_package(mimesh CONFIG) -> mimesh::mimesh) and a pkg-config file.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(MI_CMAKE_PACKAGE_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/mimesh")

install(TARGETS mimesh RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")
if(MI_WITH_MPI)
  install(TARGETS mimesh-mpi RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")  # docs/distributed.md
endif()
install(TARGETS mi_core mi_ooc mi_api EXPORT mimeshTargets
        ARCHIVE DESTINATION "${CMAKE_INSTALL_LIBDIR}"
        LIBRARY DESTINATION "${CMAKE_INSTALL_LIBDIR}"
        INCLUDES DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}")
install(FILES ${MI_PUBLIC_HEADERS} "${MI_GENERATED_INCLUDE_DIR}/mi/version.h"
        DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/mi")

install(EXPORT mimeshTargets NAMESPACE mimesh:: DESTINATION "${MI_CMAKE_PACKAGE_DIR}")
configure_package_config_file(cmake/mimeshConfig.cmake.in "${PROJECT_BINARY_DIR}/mimeshConfig.cmake"
                              INSTALL_DESTINATION "${MI_CMAKE_PACKAGE_DIR}")
write_basic_package_version_file("${PROJECT_BINARY_DIR}/mimeshConfigVersion.cmake"
                                 COMPATIBILITY SameMinorVersion)
install(FILES "${PROJECT_BINARY_DIR}/mimeshConfig.cmake" "${PROJECT_BINARY_DIR}/mimeshConfigVersion.cmake"
        DESTINATION "${MI_CMAKE_PACKAGE_DIR}")

# Relative to the .pc file, so that `cmake --install --prefix P` needs no reconfigure.
file(RELATIVE_PATH MI_PC_PREFIX_FROM_PCDIR "${CMAKE_INSTALL_FULL_LIBDIR}/pkgconfig" "${CMAKE_INSTALL_PREFIX}")
configure_file(cmake/mimesh.pc.in "${PROJECT_BINARY_DIR}/mimesh.pc" @ONLY)
install(FILES "${PROJECT_BINARY_DIR}/mimesh.pc" DESTINATION "${CMAKE_INSTALL_LIBDIR}/pkgconfig")

# `cpack -G DEB` (in the build directory): a Debian package of the same install tree, with the
# shared libraries it needs found by dpkg-shlibdeps; the -dev packages the CMake package finds
# are suggested for building against it.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME mimesh)
set(CPACK_PACKAGE_VENDOR "the mimesh authors")
set(CPACK_PACKAGE_CONTACT "the mimesh authors")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Watertight, manifold resampling of huge triangle meshes (Marching Intersections)")
set(CPACK_RESOURCE_FILE_LICENSE "${PROJECT_SOURCE_DIR}/LICENSE")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "libtbb-dev, libboost-iostreams-dev, libzstd-dev, libxxhash-dev")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "python3 (>= 3.11), python3 (<< 3.12), python3-numpy")  # for the Python module
include(CPack)
