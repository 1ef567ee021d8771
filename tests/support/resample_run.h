// An in-memory resampling run for tests: the mesh in, the output mesh and the run's figures out.
#pragma once

#include "mi/pipeline.h"

namespace mi::test {

struct Resampled {
  IndexedMesh mesh;
  ResampleStats stats;
};

/// resampleInMemory into a MemoryMeshSink; a failed run is a test failure (and an empty mesh).
Resampled resampleWith(const IndexedMesh& input, const GridOptions& options, int slabs = 1);

/// The same with about `cells` cells (the paper's --cells).
Resampled resampleCells(const IndexedMesh& input, double cells, int slabs = 1);

}  // namespace mi::test
