# Mesh readers and writers; the tests also build gzip and zstd inputs themselves.
mi_add_test(io_test
  io_test_util.cpp
  reader_test.cpp
  reader_error_test.cpp
  writer_test.cpp
  originals_test.cpp
)
target_link_libraries(io_test PRIVATE Boost::iostreams PkgConfig::ZSTD)
# GCC 12 reports a false -Wrestrict inside Boost's gzip_compressor header code (GCC PR 105651).
set_source_files_properties(io_test_util.cpp PROPERTIES COMPILE_OPTIONS -Wno-restrict)
