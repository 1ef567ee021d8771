#include "support/resample_run.h"

#include <gtest/gtest.h>

namespace mi::test {

Resampled resampleWith(const IndexedMesh& input, const GridOptions& options, int slabs) {
  MemoryMeshSink sink;
  Resampled run;
  const IndexedMeshView view(input);
  const Status status = resampleInMemory(view, options, slabs, sink, run.stats);
  EXPECT_TRUE(status.isOk()) << status.toString();
  run.mesh = std::move(sink.mesh);
  return run;
}

Resampled resampleCells(const IndexedMesh& input, double cells, int slabs) {
  GridOptions options;
  options.value = cells;
  return resampleWith(input, options, slabs);
}

}  // namespace mi::test
