// The grid a run uses when the user gives no size: chosen from the input so that the output
// is a stated fraction of the input's triangles (resampling is run to shrink scans before an
// in-core simplifier; a fixed cell count would multiply small inputs).
#pragma once

#include <cstdint>

#include "mi/grid.h"
#include "mi/mesh_view.h"

namespace mi {

/// The default rule: a quarter of the input's triangles, at least 2,000 (or the input's count
/// when it has fewer) and at most 1,000,000.
uint64_t defaultOutputTriangles(uint64_t input_triangles);

/// Area of the surface estimated from an evenly spread, fixed sample of its triangles (runs of
/// consecutive triangles, so a mapped file is read in a few places only); deterministic.
/// Triangles with a non-finite coordinate are left out (the scan stage reports them).
double estimateSurfaceArea(const MeshView& mesh);

/// Cell size for about `triangles` output triangles on a surface of area `area`: MI makes
/// about kOutputTrianglesPerCellArea triangles per cell-face of surface (2.8: measured over
/// the closed shared meshes, docs/default_grid.md).
double cellSizeForOutput(double area, uint64_t triangles);
inline constexpr double kOutputTrianglesPerCellArea = 2.8;
/// A grid chosen from the input has at least this many cells along the longest side of
/// `bounds`, so that tiny inputs still give a surface.
inline constexpr int kMinResolutionFromInput = 16;

/// `options` with a kFromInput sizing replaced by the cell size its rule gives for `mesh`
/// within `bounds` (kOutputTriangles: the cell size for `value` triangles); other sizings
/// unchanged. Fails with kInvalidArgument when the sampled surface has no area.
Status resolveGridSizing(const MeshView& mesh, const Aabb& bounds, const GridOptions& options, GridOptions& out);

}  // namespace mi
