// Level-of-detail pyramids from one discretization. Level L of the pyramid over a fine grid is
// the grid with the same origin and cells 2^L times larger: its node n is the fine node 2^L n,
// so its lines are a subset of the fine lines, and an intercept found on a shared line is the
// same surface point written in coarser units. Both the line subset and the change of units
// are exact (intercept fractions are exact floors, and every level snaps the input into the
// same fixed-point grid space), so every level is derived from the fine intercepts and comes
// out byte-identical to a separate run on that level's grid.
//
// Removal of discordant pairs does not commute with coarsening (the stack of
// removeDiscordantPairs keeps different survivors when fine pairs go first), so each level is
// built from the fine records before removal and runs its own sealing: removal, then the
// default inside rule (line_rule.h, kNonZero) with each coarse Z line's whole-line winding
// taken from the fine line it coincides with.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "mi/cancel.h"
#include "mi/grid.h"
#include "mi/intercept.h"
#include "mi/mesh_sink.h"
#include "mi/mesh_view.h"
#include "mi/reconstruct.h"
#include "mi/slab.h"
#include "mi/slab_store.h"

namespace mi {

/// Most levels in one pyramid (level 0 included); the coarsest cell is 2^(kMaxLodLevels-1) cells.
inline constexpr int kMaxLodLevels = 8;

/// The grid of level `level` over `fine`: the same origin, cell_size * 2^level, the fewest nodes
/// per axis that cover every fine node, and frac_bits + level, so that GridSpec::snap maps every
/// world point to the same integers as on `fine`. A separate run on this grid
/// (resample(mesh, coarsenGrid(fine, L), ...)) is the reference each pyramid level must equal.
/// Preconditions: `fine` comes from makeGrid (or is itself a coarsened grid);
/// 0 <= level < kMaxLodLevels.
GridSpec coarsenGrid(const GridSpec& fine, int level);

/// A fine intercept seen on level `level`: coarse edge = edge >> level, coarse fraction =
/// ((edge mod 2^level) * 2^31 + frac) >> level, same sign. Exact, because both fractions are
/// floors of the same exact position. Only meaningful on a line the two grids share.
constexpr Intercept coarsenIntercept(Intercept fine, int level) {
  const uint32_t edge = interceptEdge(fine);
  const uint64_t low = uint64_t(edge & ((1u << level) - 1));
  const uint64_t frac = ((low << kInterceptFracBits) + interceptFrac(fine)) >> level;
  return makeIntercept(edge >> level, uint32_t(frac), isEntering(fine));
}

/// Where level `level` of a pyramid written to `path` goes: `path` itself for level 0, else
/// "_lod<level>" inserted before the extension (out.ply -> out_lod1.ply; a name without an
/// extension gets the suffix at the end; a directory's dots are not an extension).
std::string lodOutputPath(const std::string& path, int level);

/// Figures of one pyramid level.
struct LodLevelStats {
  GridSpec grid;
  int slabs = 0;
  uint64_t intercepts_kept = 0;  ///< left after this level's removal, shared planes counted once
  ReconstructStats reconstruct;
  double seconds = 0;  ///< remapping, sealing and reconstruction of this level
};

struct PyramidStats {
  uint64_t input_triangles = 0;
  uint64_t intercepts_found = 0;  ///< on the fine grid, by the one discretization pass
  double scan_seconds = 0, discretize_seconds = 0;
  std::vector<LodLevelStats> levels;
};

/// Resamples `mesh` at sinks.size() levels of the pyramid over `fine` with one discretization
/// pass: level L goes to *sinks[L] on coarsenGrid(fine, L), cut into
/// SlabPlan(coarsenGrid(fine, L), plan.slabCount()) slabs. Works slab by slab: after fine slab
/// s is taken from `store` (its records before removal), each level keeps only the coarse slabs
/// not yet complete, so RAM holds one fine slab, a copy of it for remapping, and up to two
/// pending coarse slabs per level. Every level equals a separate resample() on its grid.
/// Preconditions: `plan` was made for `fine`; `store` is empty and has plan.slabCount() slabs;
/// no sink is null. Fails with kInvalidArgument when sinks.size() is 0 or above kMaxLodLevels;
/// else returns the first failure of the store or of a sink, or kCancelled once `cancel` (may
/// be null) is requested (checked per batch of faces, per fine slab family and per layer).
/// Publishes its discretize and reconstruct stages to `progress` when given.
Status resamplePyramid(const MeshView& mesh, const GridSpec& fine, const SlabPlan& plan, SlabStore& store,
                       std::span<MeshSink* const> sinks, PyramidStats& stats, const CancelToken* cancel = nullptr,
                       RunProgress* progress = nullptr);

/// The in-memory pyramid: scan, makeGrid(options) for level 0, then resamplePyramid with a
/// MemorySlabStore. Fails as scanBounds, makeGrid and resamplePyramid do.
Status resamplePyramidInMemory(const MeshView& mesh, const GridOptions& options, int slab_count,
                               std::span<MeshSink* const> sinks, PyramidStats& stats,
                               const CancelToken* cancel = nullptr);

}  // namespace mi
