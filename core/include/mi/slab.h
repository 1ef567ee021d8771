// Slabs: the grid cut along Z into runs of cell layers. Every stage after discretization works
// one slab at a time, so a run holds only the slabs it is working on; the in-memory run is the
// case where all of them stay in RAM.
#pragma once

#include <cstdint>
#include <vector>

#include "mi/grid.h"
#include "mi/intercept.h"

namespace mi {

/// Slab s holds the cell layers [begin(s), end(s)). Its intercept lists are the Z-line
/// intercepts on edges in [begin, end) and the X- and Y-line intercepts on the node planes
/// z in [begin, end] (both boundary planes, so a slab is reconstructed from its own data; the
/// top plane is shared with the next slab).
class SlabPlan {
 public:
  SlabPlan() = default;
  /// Cuts the grid's cell layers into `slab_count` slabs of near-equal thickness (at least one layer each).
  SlabPlan(const GridSpec& grid, int slab_count);

  int slabCount() const { return int(first_layer_.size()) - 1; }
  int32_t begin(int slab) const { return first_layer_[slab]; }
  int32_t end(int slab) const { return first_layer_[slab + 1]; }
  int slabOfLayer(int32_t layer) const;

 private:
  std::vector<int32_t> first_layer_;
};

/// Numbering of the lines a slab owns, per family: X-lines (y, z) -> (z - begin) * ny + y,
/// Y-lines (x, z) -> (z - begin) * nx + x, Z-lines (x, y) -> y * nx + x.
struct LineLayout {
  int32_t nx, ny, begin, end;

  LineLayout(const GridSpec& grid, int32_t begin_layer, int32_t end_layer)
      : nx(grid.nodes[0]), ny(grid.nodes[1]), begin(begin_layer), end(end_layer) {}

  uint32_t lineCount(Axis family) const {
    const uint32_t planes = uint32_t(end - begin + 1);
    switch (family) {
      case Axis::kX:
        return planes * uint32_t(ny);
      case Axis::kY:
        return planes * uint32_t(nx);
      case Axis::kZ:
        return uint32_t(nx) * uint32_t(ny);
    }
    return 0;
  }
  uint32_t xLine(int32_t y, int32_t z) const { return uint32_t(z - begin) * uint32_t(ny) + uint32_t(y); }
  uint32_t yLine(int32_t x, int32_t z) const { return uint32_t(z - begin) * uint32_t(nx) + uint32_t(x); }
  uint32_t zLine(int32_t x, int32_t y) const { return uint32_t(y) * uint32_t(nx) + uint32_t(x); }
};

}  // namespace mi
