// The resampling pipeline, stage by stage: scan (bounds and grid), discretize (intercepts
// routed to their slab's store), seal (sort and removal per slab), reconstruct (slabs in
// order into a sink). The in-memory run and the out-of-core run are this same pipeline; they
// differ only in the SlabStore behind the mesh source.
#pragma once

#include <cstdint>

#include "mi/cancel.h"
#include "mi/grid.h"
#include "mi/line_rule.h"
#include "mi/mesh_sink.h"
#include "mi/mesh_view.h"
#include "mi/progress.h"
#include "mi/reconstruct.h"
#include "mi/slab.h"
#include "mi/slab_source.h"
#include "mi/slab_store.h"

namespace mi {

struct StageSeconds {
  double scan = 0, discretize = 0, seal = 0, reconstruct = 0;
};

struct ResampleStats {
  uint64_t input_triangles = 0;
  GridSpec grid;
  /// Output triangles the grid was sized for when it was chosen from the input (0 otherwise).
  uint64_t aimed_output_triangles = 0;
  int slabs = 0;
  InsideRule inside = InsideRule::kNonZero;  ///< the rule the run sealed its lines with
  uint64_t intercepts_found = 0;             ///< found by the discretizer
  uint64_t intercepts_kept = 0;              ///< left after removal of discordant pairs
  ReconstructStats reconstruct;
  StageSeconds seconds;
};

/// Scan stage: bounds of the input's triangles (or the view's known bounds). Fails on an
/// empty input or a non-finite coordinate, naming the triangle (numbered from `first_index`:
/// a view of part of the faces names them as the whole input does); kCancelled once `cancel`
/// is requested (checked per batch of faces, as in every stage below).
Status scanBounds(const MeshView& mesh, Aabb& bounds, const CancelToken* cancel = nullptr, size_t first_index = 0);

/// Scan stage with the grid: scanBounds, the sizing resolved from the input when it depends on
/// it (grid_sizing.h; the options used are stored in `resolved` when given), then makeGrid.
Status scanGrid(const MeshView& mesh, const GridOptions& options, GridSpec& grid, const CancelToken* cancel = nullptr,
                GridOptions* resolved = nullptr);

/// Seal and reconstruct stages for any source: slabs in order into `sink`. Adds the time
/// spent in the source to `seal_seconds` and in the reconstructor to `reconstruct_seconds`.
Status reconstructSlabs(SlabSource& source, const GridSpec& grid, const SlabPlan& plan, MeshSink& sink,
                        ReconstructStats& stats, StageSeconds& seconds, const CancelToken* cancel = nullptr,
                        RunProgress* progress = nullptr);

/// Resamples a mesh on `grid` through `store`: discretize, then seal (with the inside rule
/// `inside`, line_rule.h) and reconstruct; the stages are published to `progress` when given.
Status resample(const MeshView& mesh, const GridSpec& grid, const SlabPlan& plan, SlabStore& store, MeshSink& sink,
                ResampleStats& stats, InsideRule inside = InsideRule::kNonZero, const CancelToken* cancel = nullptr,
                RunProgress* progress = nullptr);

/// The in-memory run: scan, then the same pipeline with every slab kept in a MemorySlabStore.
Status resampleInMemory(const MeshView& mesh, const GridOptions& options, int slab_count, MeshSink& sink,
                        ResampleStats& stats, RunProgress* progress = nullptr);

}  // namespace mi
