// The regular reference grid of Marching Intersections and the fixed-point grid space that
// every triangle is mapped into before discretization (Rocchini et al. 2001, section 2.1:
// "all the grid lines lying on integer values").
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "mi/status.h"
#include "mi/types.h"

namespace mi {

/// A point in fixed-point grid space: node (i, j, k) is at (i << frac_bits, j << frac_bits, ...).
/// Every input vertex is snapped exactly once, so vertices shared by several triangles (and
/// unwelded copies of the same position) map to bit-identical points.
struct GridPoint {
  std::array<int64_t, 3> c;
};

/// Node (i, j, k) of the grid sits at origin + cell_size * (i, j, k); nodes[a] nodes along axis a.
struct GridSpec {
  Vec3d origin;
  double cell_size = 0;
  std::array<int32_t, 3> nodes{0, 0, 0};
  int frac_bits = 0;  ///< sub-cell bits of the fixed-point grid space

  int32_t cells(int axis) const { return nodes[axis] - 1; }
  uint64_t cellCount() const { return uint64_t(cells(0)) * uint64_t(cells(1)) * uint64_t(cells(2)); }
  double cellDiagonal() const;

  /// Maps a world position into fixed-point grid space (round to nearest).
  GridPoint snap(const Vec3d& world) const;
  /// World position of a point given in (real-valued) grid coordinates.
  Vec3d toWorld(double gx, double gy, double gz) const {
    return {origin.x + cell_size * gx, origin.y + cell_size * gy, origin.z + cell_size * gz};
  }
};

/// How the user chose the grid. Exactly one way to size it; placement by shift or anchor.
/// kFromInput and kOutputTriangles depend on the input's surface: resolveGridSizing
/// (grid_sizing.h) turns them into a cell size before makeGrid.
struct GridOptions {
  enum class Sizing { kCells, kCellSize, kResolution, kOutputTriangles, kFromInput };
  Sizing sizing = Sizing::kCells;
  /// Cell count, cell size (world units), cells along the longest axis or output triangles;
  /// unused by kFromInput.
  double value = 100000;
  /// The output triangles a kFromInput or kOutputTriangles sizing aimed at (set by
  /// resolveGridSizing, for the report); 0 otherwise.
  uint64_t output_triangles = 0;
  /// Grid placement in cells, each component in [0, 1): moves the grid origin by -shift cells.
  Vec3d shift{0, 0, 0};
  /// When set, grid nodes pass through this world point (overrides shift); used to align the
  /// grids of several inputs or runs.
  std::optional<Vec3d> anchor;
  /// Empty cells between the bounding box and the grid border, so no line ends inside the surface.
  int padding = 1;
};

/// Largest number of nodes accepted along one axis (keeps grid-space arithmetic exact in 128 bits).
inline constexpr int32_t kMaxNodesPerAxis = 1 << 20;

/// Builds the grid over `bounds`. Fails with kInvalidArgument for an empty box, a non-positive
/// or non-finite size, or a grid larger than kMaxNodesPerAxis along an axis.
Status makeGrid(const Aabb& bounds, const GridOptions& options, GridSpec& out);

}  // namespace mi
