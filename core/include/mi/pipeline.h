// The resampling pipeline, stage by stage: scan (bounds and grid), discretize (intercepts
// routed to their slab's store), seal (sort and removal per slab), reconstruct (slabs in
// order into a sink). Whether slabs live in RAM or in spill files is decided by the SlabStore.
#pragma once

#include <cstdint>

#include "mi/grid.h"
#include "mi/mesh_sink.h"
#include "mi/mesh_view.h"
#include "mi/reconstruct.h"
#include "mi/slab.h"
#include "mi/slab_store.h"

namespace mi {

struct StageSeconds {
  double scan = 0, discretize = 0, seal = 0, reconstruct = 0;
};

struct ResampleStats {
  uint64_t input_triangles = 0;
  GridSpec grid;
  int slabs = 0;
  uint64_t intercepts_found = 0;  ///< found by the discretizer
  uint64_t intercepts_kept = 0;   ///< left after removal of discordant pairs
  ReconstructStats reconstruct;
  StageSeconds seconds;
};

/// Scan stage: bounds of the input's triangles and the grid over them. Fails on an empty
/// input or non-finite coordinates (naming the triangle).
Status scanGrid(const MeshView& mesh, const GridOptions& options, GridSpec& grid, double& seconds);

/// Discretizes every triangle into `store` (slab by slab), then seals and reconstructs the
/// slabs in order into `sink`. `stats` gets the figures of every stage.
Status resample(const MeshView& mesh, const GridSpec& grid, const SlabPlan& plan, SlabStore& store,
                MeshSink& sink, ResampleStats& stats);

/// The in-memory run: scan, then the same pipeline with every slab kept in a MemorySlabStore.
Status resampleInMemory(const MeshView& mesh, const GridOptions& options, int slab_count, MeshSink& sink,
                        ResampleStats& stats);

}  // namespace mi
