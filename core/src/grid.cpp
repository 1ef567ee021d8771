#include "mi/grid.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <string>

namespace mi {

namespace {

// Grid-space coordinates stay below 2^kGridSpaceBits, so the barycentric numerators of the
// discretizer (about 3 * kGridSpaceBits + 3 bits) fit a signed 128-bit integer.
constexpr int kGridSpaceBits = 40;
constexpr int kMaxFracBits = 30;
constexpr int kMinFracBits = 12;

double sizeFromOptions(const Vec3d& extent, const GridOptions& options) {
  const double longest = std::max({extent.x, extent.y, extent.z});
  switch (options.sizing) {
    case GridOptions::Sizing::kCellSize:
      return options.value;
    case GridOptions::Sizing::kResolution:
      return longest / options.value;
    case GridOptions::Sizing::kCells: {
      // The paper's convention: about N cells over the bounding box. A flat or thin box would
      // give a vanishing cell, so each extent counts as at least 1/1000 of the longest one.
      const double floor_extent = longest * 1e-3;
      const double volume =
          std::max(extent.x, floor_extent) * std::max(extent.y, floor_extent) * std::max(extent.z, floor_extent);
      return std::cbrt(volume / options.value);
    }
    case GridOptions::Sizing::kOutputTriangles:
    case GridOptions::Sizing::kFromInput:
      return 0;  // resolved from the surface before (grid_sizing.h)
  }
  return 0;
}

}  // namespace

double GridSpec::cellDiagonal() const { return cell_size * std::sqrt(3.0); }

namespace {

// std::llround without the library call (two per corner showed in profiles of the
// discretizer): exact for |x| < 2^62, where truncation and the difference are exact.
int64_t roundHalfAway(double x) {
  if (!(std::fabs(x) < 0x1p62)) return std::llround(x);
  int64_t i = int64_t(x);
  const double rest = x - double(i);
  if (rest >= 0.5) ++i;
  else if (rest <= -0.5) --i;
  return i;
}

}  // namespace

GridPoint GridSpec::snap(const Vec3d& world) const {
  // 2^frac_bits exactly, without std::ldexp's call in the common range.
  const double unit = frac_bits >= 0 && frac_bits < 63 ? double(uint64_t(1) << frac_bits) : std::ldexp(1.0, frac_bits);
  const double scale = unit / cell_size;
  GridPoint p;
  for (int a = 0; a < 3; ++a) p.c[a] = roundHalfAway((world[a] - origin[a]) * scale);
  return p;
}

Status makeGrid(const Aabb& bounds, const GridOptions& options, GridSpec& out) {
  if (bounds.empty()) return invalidArgument("cannot build a grid over an empty bounding box");
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(bounds.min[a]) || !std::isfinite(bounds.max[a]))
      return invalidArgument("bounding box is not finite");
  if (!(options.value > 0) || !std::isfinite(options.value))
    return invalidArgument("grid size must be a positive number");
  if (options.sizing == GridOptions::Sizing::kFromInput || options.sizing == GridOptions::Sizing::kOutputTriangles)
    return invalidArgument("a grid sized from the input needs resolveGridSizing before makeGrid");
  if (options.padding < 1) return invalidArgument("grid padding must be at least one cell");
  for (int a = 0; a < 3; ++a)
    if (!(options.shift[a] >= 0 && options.shift[a] < 1))
      return invalidArgument("grid shift components must lie in [0, 1)");
  if (options.anchor)
    for (int a = 0; a < 3; ++a)
      if (!std::isfinite((*options.anchor)[a])) return invalidArgument("grid anchor components must be finite");

  const Vec3d extent = bounds.extent();
  const double h = sizeFromOptions(extent, options);
  if (!(h > 0) || !std::isfinite(h))
    return invalidArgument("the requested grid gives no positive cell size for this bounding box");

  GridSpec grid;
  grid.cell_size = h;
  for (int a = 0; a < 3; ++a) {
    // Origin at least `padding` cells below the box, moved by the shift or onto the anchor.
    double origin = bounds.min[a] - h * (options.padding + options.shift[a]);
    if (options.anchor) {
      const double anchor = (*options.anchor)[a];
      origin = anchor - h * std::ceil((anchor - (bounds.min[a] - h * options.padding)) / h);
    }
    const double cells = std::ceil((bounds.max[a] - origin) / h) + options.padding;
    if (!(cells + 1 <= double(kMaxNodesPerAxis))) {
      // %g: a cell size of 1e-300 asks for about 1e300 cells, not a number of 300 digits.
      char text[160];
      std::snprintf(text, sizeof text, "grid too large: %.3g cells along axis %c (at most %d), cell size %.3g", cells,
                    "xyz"[a], int(kMaxNodesPerAxis - 1), h);
      return invalidArgument(text);
    }
    grid.origin[a] = origin;
    grid.nodes[a] = int32_t(cells) + 1;
  }
  const int32_t most = std::max({grid.nodes[0], grid.nodes[1], grid.nodes[2]});
  const int node_bits = std::bit_width(uint32_t(most));
  grid.frac_bits = std::min(kMaxFracBits, kGridSpaceBits - node_bits);
  if (grid.frac_bits < kMinFracBits) return invalidArgument("grid too large for exact grid space");
  out = grid;
  return Status::ok();
}

}  // namespace mi
