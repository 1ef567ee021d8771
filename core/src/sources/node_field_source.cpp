#include "mi/sources/node_field_source.h"

#include <algorithm>
#include <cmath>

#include "family_table_fill.h"

namespace mi {

namespace {

// Nodes [lo, hi] along each axis may be inside; the others are outside without a test.
struct NodeRange {
  int32_t lo[3], hi[3];
};

NodeRange nodeRange(const GridSpec& grid, const Aabb& bounds) {
  NodeRange r;
  for (int a = 0; a < 3; ++a) {
    // One node of margin each side: a point inside the bounds is never missed by rounding.
    const double lo = std::floor((bounds.min[a] - grid.origin[a]) / grid.cell_size) - 1;
    const double hi = std::ceil((bounds.max[a] - grid.origin[a]) / grid.cell_size) + 1;
    // Border nodes stay outside so that every line starts and ends outside.
    r.lo[a] = int32_t(std::clamp(lo, 1.0, double(grid.nodes[a] - 1)));
    r.hi[a] = int32_t(std::clamp(hi, 0.0, double(grid.nodes[a] - 2)));
  }
  return r;
}

Intercept interceptAt(uint32_t edge, double position, bool entering) {
  const double within = std::clamp(position - double(edge), 0.0, 1.0);
  const double frac = std::floor(within * double(kInterceptFracOne));
  return makeIntercept(edge, uint32_t(std::min(frac, double(kInterceptFracOne))), entering);
}

struct LineScratch {
  std::vector<EdgeFlip> flips;
  std::vector<double> positions;
  std::vector<double> locate;
};

}  // namespace

Vec3d GridLine::at(double t) const {
  switch (axis) {
    case Axis::kX:
      return grid->toWorld(t, double(a), double(b));
    case Axis::kY:
      return grid->toWorld(double(a), t, double(b));
    case Axis::kZ:
      break;
  }
  return grid->toWorld(double(a), double(b), t);
}

double NodeFieldSource::bisectFlip(const GridLine& line, const EdgeFlip& flip) const {
  double lo = flip.edge, hi = flip.edge + 1.0;
  for (int i = 0; i < 64; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (hi - lo < kLocateTolerance) break;
    (inside(line.at(mid)) == flip.entering ? hi : lo) = mid;
  }
  return 0.5 * (lo + hi);
}

Status NodeFieldSource::slab(int slab, SlabTables& out) {
  const int32_t begin = plan_.begin(slab), end = plan_.end(slab);
  const LineLayout layout(grid_, begin, end);
  const int32_t nx = grid_.nodes[0], ny = grid_.nodes[1];
  const NodeRange range = nodeRange(grid_, bounds());
  out.begin = begin;
  out.end = end;

  // Classification of the slab's nodes, planes z in [begin, end].
  const size_t plane_nodes = size_t(nx) * size_t(ny);
  const int32_t planes = end - begin + 1;
  std::vector<uint8_t> state(plane_nodes * size_t(planes), 0);
  const int32_t z_lo = std::max(begin, range.lo[2]), z_hi = std::min(end, range.hi[2]);
  const int32_t rows_y = range.hi[1] - range.lo[1] + 1;
  if (z_lo <= z_hi && rows_y > 0 && range.lo[0] <= range.hi[0]) {
    MI_RETURN_IF_ERROR(
        forEachRange(0, size_t(z_hi - z_lo + 1) * size_t(rows_y), 16, cancel_, [&](size_t lo, size_t hi) {
          for (size_t row = lo; row < hi; ++row) {
            const int32_t z = z_lo + int32_t(row / size_t(rows_y));
            const int32_t y = range.lo[1] + int32_t(row % size_t(rows_y));
            uint8_t* s = state.data() + size_t(z - begin) * plane_nodes + size_t(y) * size_t(nx);
            for (int32_t x = range.lo[0]; x <= range.hi[0]; ++x)
              s[x] = inside(grid_.toWorld(double(x), double(y), double(z))) ? 1 : 0;
          }
        }));
  }
  auto node = [&](int32_t x, int32_t y, int32_t z) {
    return state[size_t(z - begin) * plane_nodes + size_t(y) * size_t(nx) + size_t(x)];
  };

  for (int f = 0; f < kAxisCount; ++f) {
    MI_RETURN_IF_ERROR(checkCancel(cancel_));
    const Axis family = Axis(f);
    auto fill = [&](uint32_t l, std::vector<Intercept>& values, std::vector<uint8_t>& /*payload*/, LineScratch& s) {
      GridLine line{&grid_, family, 0, 0};
      int32_t first_edge = 0, last_edge = 0;  // edges [first, last) of the line in this slab
      switch (family) {
        case Axis::kX:
          line.a = int32_t(l % uint32_t(ny));
          line.b = begin + int32_t(l / uint32_t(ny));
          last_edge = nx - 1;
          break;
        case Axis::kY:
          line.a = int32_t(l % uint32_t(nx));
          line.b = begin + int32_t(l / uint32_t(nx));
          last_edge = ny - 1;
          break;
        case Axis::kZ:
          line.a = int32_t(l % uint32_t(nx));
          line.b = int32_t(l / uint32_t(nx));
          first_edge = begin;
          last_edge = end;
          break;
      }
      // The line's own axis and its two fixed axes, for the range test.
      const int w = f, u = f == 0 ? 1 : 0, v = f == 2 ? 1 : 2;
      if (line.a < range.lo[u] || line.a > range.hi[u] || line.b < range.lo[v] || line.b > range.hi[v]) return;
      first_edge = std::max(first_edge, range.lo[w] - 1);
      last_edge = std::min(last_edge, range.hi[w] + 1);
      auto stateAt = [&](int32_t t) {
        switch (family) {
          case Axis::kX:
            return node(t, line.a, line.b);
          case Axis::kY:
            return node(line.a, t, line.b);
          case Axis::kZ:
            break;
        }
        return node(line.a, line.b, t);
      };
      s.flips.clear();
      for (int32_t e = first_edge; e < last_edge; ++e) {
        const uint8_t s0 = stateAt(e), s1 = stateAt(e + 1);
        if (s0 != s1) s.flips.push_back({uint32_t(e), s1 != 0});
      }
      if (s.flips.empty()) return;
      s.positions.resize(s.flips.size());
      locate(line, s.flips, s.positions.data(), s.locate);
      for (size_t i = 0; i < s.flips.size(); ++i)
        values.push_back(interceptAt(s.flips[i].edge, s.positions[i], s.flips[i].entering));
    };
    detail::fillFamilyTable<LineScratch>(layout.lineCount(family), 0, fill, out.family[f]);
  }
  return Status::ok();
}

}  // namespace mi
