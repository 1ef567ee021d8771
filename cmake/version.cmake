# The version is stated once, in project(VERSION): mi/version.h carries it into the binary, the
# library, the Python module and every JSON report. CITATION.cff is a committed file, so it is
# checked here instead.
set(MI_GENERATED_INCLUDE_DIR "${PROJECT_BINARY_DIR}/generated/include")
configure_file(cmake/version.h.in "${MI_GENERATED_INCLUDE_DIR}/mi/version.h" @ONLY)
file(STRINGS CITATION.cff mi_citation_version REGEX "^version: ")
if(NOT mi_citation_version STREQUAL "version: ${PROJECT_VERSION}")
  message(FATAL_ERROR "CITATION.cff says '${mi_citation_version}', project(VERSION) says ${PROJECT_VERSION}")
endif()
