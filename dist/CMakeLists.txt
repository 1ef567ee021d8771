# mi_dist: one mesh resampled across the ranks of an MPI job (docs/distributed.md). Built only
# when MPI is found; the rest of the build does not depend on it.
add_library(mi_dist
  src/mpi_session.cpp
  src/mpi_wait.cpp
  src/record_exchange.cpp
  src/slab_stream.cpp
  src/mpi_slab_ranks.cpp
  src/mpi_batch_ranks.cpp
)
target_include_directories(mi_dist PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(mi_dist PUBLIC mi_ooc mi_core MPI::MPI_CXX PRIVATE mi_warnings)
