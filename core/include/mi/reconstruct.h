// Surface reconstruction (Rocchini et al. 2001, section 2.2): virtual cells are classified from
// the intercepts on their edges and triangulated with the MC table, slab after slab.
//
// Visiting order. A cell is active when one of its twelve edges carries an intercept. Each
// occupied edge proposes its four cells, and a cell is taken only from its occupied edge of
// lowest id (numbering of mc_table.h). This is the paper's XY/XZ/YZ rule ("cells presenting
// other intersections already considered are discarded") with a total order on edges, so
// every active cell is triangulated exactly once without a visited set.
//
// Vertices. Output vertices are the intercepts themselves: one per intercept, numbered in
// order of first use, so the output is a pure function of the intercept lists.
//
// Holes. Non-canonical cells emit nothing; the open edges their neighbours leave are closed
// after the last slab (hole_closer.h), so the output of a closed input stays closed.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "mi/cancel.h"
#include "mi/grid.h"
#include "mi/hole_closer.h"
#include "mi/intercept_table.h"
#include "mi/mesh_sink.h"
#include "mi/progress.h"

namespace mi {

struct CellCoord {
  int32_t x, y, z;
};

struct ReconstructStats {
  uint64_t active_cells = 0;
  uint64_t noncanonical_cells = 0;  ///< active cells whose intercepts fit no MC configuration
  uint64_t vertices = 0;
  uint64_t triangles = 0;  ///< all triangles emitted, closing ones included
  HoleStats holes;
};

struct ReconstructOptions {
  /// Close the holes left by non-canonical cells when the last slab is added.
  bool close_holes = true;
  /// When requested, addSlab() stops with kCancelled (checked per layer of cells and per
  /// hole loop). May be null; must outlive the reconstructor.
  const CancelToken* cancel = nullptr;
  /// Advanced as cell layers are triangulated (progressUnits in all) and, in its own stage,
  /// as hole boundary edges are walked; may be null.
  RunProgress* progress = nullptr;
};

/// Walks slabs in order and streams their triangles into a sink. Holds, between slabs, only
/// the vertex numbers of the intercepts on the plane shared with the next slab.
class SlabReconstructor {
 public:
  SlabReconstructor(const GridSpec& grid, MeshSink& sink, ReconstructOptions options = {});
  ~SlabReconstructor();
  SlabReconstructor(const SlabReconstructor&) = delete;
  SlabReconstructor& operator=(const SlabReconstructor&) = delete;

  /// Work units of a whole run on `grid` for the reconstruct stage of a RunProgress: each cell
  /// layer counts once when it is triangulated and once when it is emitted.
  static uint64_t progressUnits(const GridSpec& grid) { return 2 * uint64_t(grid.cells(2)); }

  /// Triangulates the cells of one slab. Slabs must be given in order, each once; the first
  /// failing sink call is returned and ends the run. The slab that ends at the grid's last
  /// layer also emits the closing triangles of every hole.
  Status addSlab(const SlabTables& slab);

  const ReconstructStats& stats() const { return stats_; }

 private:
  const GridSpec grid_;
  MeshSink& sink_;
  const ReconstructOptions options_;
  ReconstructStats stats_;
  HoleCloser holes_;
  /// Edges with an end on the shared plane, kept until the next slab tells whether both ends
  /// are near a hole (vertex ids, and whether each end already is).
  struct DeferredEdge {
    uint32_t a, b;
    bool a_near, b_near;
  };
  std::vector<DeferredEdge> deferred_;
  /// Triangles with a corner on the shared plane and none near a hole yet, kept until the
  /// next slab tells whether one of those corners is (then they are obstacles for patches).
  struct DeferredTriangle {
    TriangleIndices ids;
    Triangle t;
  };
  std::vector<DeferredTriangle> deferred_triangles_;
  std::vector<CellCoord> noncanonical_;
  std::vector<uint32_t> carry_x_, carry_y_;  ///< vertex ids of the shared plane's X/Y intercepts
  struct Scratch;                            ///< per-thread working memory of the layer builder, kept across slabs
  std::unique_ptr<Scratch> scratch_;
};

}  // namespace mi
