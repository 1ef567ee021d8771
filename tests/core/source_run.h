// Helpers of the source tests: a grid of a given cell size over a box, and a source run
// through the slab reconstructor into memory.
#pragma once

#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "mi/grid.h"
#include "mi/mesh_sink.h"
#include "mi/mesh_slab_source.h"
#include "mi/pipeline.h"
#include "mi/slab_source.h"

namespace mi::test {

inline GridSpec gridWithCellSize(const Aabb& bounds, double cell_size) {
  GridOptions options;
  options.sizing = GridOptions::Sizing::kCellSize;
  options.value = cell_size;
  GridSpec grid;
  EXPECT_TRUE(makeGrid(bounds, options, grid).isOk());
  return grid;
}

/// Reconstructs every slab of `source`; expects success and no non-canonical cell.
inline IndexedMesh runSource(SlabSource& source, const GridSpec& grid, const SlabPlan& plan) {
  MemoryMeshSink sink;
  ReconstructStats stats;
  StageSeconds seconds;
  EXPECT_TRUE(reconstructSlabs(source, grid, plan, sink, stats, seconds).isOk());
  EXPECT_EQ(stats.noncanonical_cells, 0u);
  return std::move(sink.mesh);
}

/// A mesh discretized on a grid with its own in-memory store, ready to be a child of a
/// boolean. Keeps everything it refers to alive.
class MeshChild {
 public:
  MeshChild(IndexedMesh mesh, const GridSpec& grid, const SlabPlan& plan)
      : mesh_(std::move(mesh)), view_(mesh_), store_(plan.slabCount()), source_(view_, grid, plan, store_) {
    EXPECT_TRUE(source_.discretize().isOk());
  }
  SlabSource& source() { return source_; }

 private:
  IndexedMesh mesh_;
  IndexedMeshView view_;
  MemorySlabStore store_;
  MeshSlabSource source_;
};

}  // namespace mi::test
