#include "mi/reconstruct.h"

#include <algorithm>
#include <limits>

#include "mi/mc_table.h"
#include "mi/parallel.h"

namespace mi {

namespace {

constexpr uint32_t kNoVertex = std::numeric_limits<uint32_t>::max();

// Intercepts of one cell edge: `count` consecutive values starting at ordinal `first` of the
// slab (families concatenated X, Y, Z).
struct EdgeSpan {
  uint32_t first = 0, count = 0;
};

struct LayerOutput {
  std::vector<uint32_t> corners;  // three slab ordinals per triangle
  std::vector<CellCoord> noncanonical;
  uint64_t active = 0;
};

class LayerBuilder {
 public:
  LayerBuilder(const GridSpec& grid, const SlabTables& slab)
      : grid_(grid), slab_(slab), layout_(grid, slab.begin, slab.end) {
    base_[0] = 0;
    base_[1] = uint32_t(slab.x().values.size());
    base_[2] = base_[1] + uint32_t(slab.y().values.size());
  }

  // Cells of layer z proposed by the occupied edges of this layer, in a fixed order.
  void build(int32_t z, const std::vector<uint32_t>& z_ordinals, LayerOutput& out) const {
    const int32_t nx = grid_.nodes[0], ny = grid_.nodes[1];
    for (int dz = 0; dz < 2; ++dz) {
      for (int32_t y = 0; y < ny; ++y)
        forEachRun(slab_.x(), layout_.xLine(y, z + dz), [&](uint32_t edge) {
          for (int dy = 0; dy < 2; ++dy) propose(int32_t(edge), y - dy, z, dy + 2 * dz, out);
        });
      for (int32_t x = 0; x < nx; ++x)
        forEachRun(slab_.y(), layout_.yLine(x, z + dz), [&](uint32_t edge) {
          for (int dx = 0; dx < 2; ++dx) propose(x - dx, int32_t(edge), z, 4 + dx + 2 * dz, out);
        });
    }
    for (size_t n = 0; n < z_ordinals.size(); ++n) {
      const uint32_t line = z_ordinals[n];
      const int32_t x = int32_t(line % uint32_t(nx)), y = int32_t(line / uint32_t(nx));
      for (int d = 0; d < 4; ++d) propose(x - (d & 1), y - (d >> 1), z, 8 + d, out);
    }
  }

  uint32_t base(int family) const { return base_[family]; }

 private:
  template <class F>
  static void forEachRun(const FamilyTable& t, uint32_t line, F&& f) {
    const auto values = t.line(line);
    for (size_t i = 0; i < values.size(); ++i)
      if (i == 0 || interceptEdge(values[i]) != interceptEdge(values[i - 1])) f(interceptEdge(values[i]));
  }

  EdgeSpan span(int family, uint32_t line, uint32_t edge) const {
    const FamilyTable& t = slab_.family[family];
    const Intercept* b = t.values.data() + t.offsets[line];
    const Intercept* e = t.values.data() + t.offsets[line + 1];
    const Intercept* first = std::lower_bound(b, e, edgeBegin(edge));
    const Intercept* last = std::lower_bound(first, e, edgeBegin(edge + 1));
    return {base_[family] + uint32_t(first - t.values.data()), uint32_t(last - first)};
  }

  EdgeSpan cellEdge(int32_t x, int32_t y, int32_t z, int id) const {
    const int d0 = id & 1, d1 = (id >> 1) & 1;
    switch (id >> 2) {
      case 0: return span(0, layout_.xLine(y + d0, z + d1), uint32_t(x));
      case 1: return span(1, layout_.yLine(x + d0, z + d1), uint32_t(y));
      default: return span(2, layout_.zLine(x + d0, y + d1), uint32_t(z));
    }
  }

  Intercept valueAt(uint32_t ordinal) const {
    int f = 2;
    while (ordinal < base_[f]) --f;
    return slab_.family[f].values[ordinal - base_[f]];
  }

  void propose(int32_t x, int32_t y, int32_t z, int edge_id, LayerOutput& out) const {
    if (x < 0 || y < 0 || x >= grid_.cells(0) || y >= grid_.cells(1)) return;
    EdgeSpan edges[12];
    for (int id = 0; id < 12; ++id) {
      edges[id] = cellEdge(x, y, z, id);
      if (id < edge_id && edges[id].count) return;  // taken from a lower occupied edge
    }
    ++out.active;
    uint8_t inside_mask = 0;
    if (!classify(edges, inside_mask)) {
      out.noncanonical.push_back({x, y, z});
      return;
    }
    const McCase& mc = mcCase(inside_mask);
    for (int t = 0; t < mc.triangle_count; ++t)
      for (int c = 0; c < 3; ++c) out.corners.push_back(edges[mc.triangles[t][c]].first);
  }

  // MC classification of the corners from the edge intercepts (paper, section 2.2): a single
  // intercept fixes both corners of its edge, an empty edge makes them equal. The cell is
  // canonical when one assignment satisfies all twelve edges.
  bool classify(const EdgeSpan (&edges)[12], uint8_t& inside_mask) const {
    int8_t state[8];
    std::fill(std::begin(state), std::end(state), int8_t(-1));
    auto assign = [&](int corner, int8_t value) {
      if (state[corner] == -1) state[corner] = value;
      return state[corner] == value;
    };
    for (int id = 0; id < 12; ++id) {
      if (edges[id].count > 1) return false;
      if (edges[id].count == 0) continue;
      const auto ends = mcEdgeCorners(id);
      const bool entering = isEntering(valueAt(edges[id].first));
      if (!assign(ends[0], entering ? 0 : 1) || !assign(ends[1], entering ? 1 : 0)) return false;
    }
    for (bool changed = true; changed;) {
      changed = false;
      for (int id = 0; id < 12; ++id) {
        if (edges[id].count) continue;
        const auto ends = mcEdgeCorners(id);
        const int8_t a = state[ends[0]], b = state[ends[1]];
        if (a != -1 && b != -1 && a != b) return false;
        if ((a == -1) != (b == -1)) {
          state[a == -1 ? ends[0] : ends[1]] = a == -1 ? b : a;
          changed = true;
        }
      }
    }
    inside_mask = 0;
    for (int c = 0; c < 8; ++c) inside_mask |= uint8_t(state[c] == 1) << c;
    return true;
  }

  const GridSpec& grid_;
  const SlabTables& slab_;
  LineLayout layout_;
  uint32_t base_[3];
};

}  // namespace

SlabReconstructor::SlabReconstructor(const GridSpec& grid, MeshSink& sink) : grid_(grid), sink_(sink) {}

Status SlabReconstructor::addSlab(const SlabTables& slab) {
  const LayerBuilder builder(grid_, slab);
  const int32_t layers = slab.end - slab.begin;
  const int32_t nx = grid_.nodes[0], ny = grid_.nodes[1];

  // Z-line runs bucketed by layer, so a layer visits only its occupied Z edges.
  std::vector<std::vector<uint32_t>> z_lines(size_t(std::max(layers, 0)));
  const FamilyTable& zt = slab.z();
  for (uint32_t line = 0; line < zt.lineCount(); ++line) {
    const auto values = zt.line(line);
    for (size_t i = 0; i < values.size(); ++i) {
      const uint32_t edge = interceptEdge(values[i]);
      if (i > 0 && edge == interceptEdge(values[i - 1])) continue;
      z_lines[edge - uint32_t(slab.begin)].push_back(line);
    }
  }

  std::vector<LayerOutput> outputs(z_lines.size());
  forEachRange(0, outputs.size(), 1, [&](size_t lo, size_t hi) {
    for (size_t l = lo; l < hi; ++l) builder.build(slab.begin + int32_t(l), z_lines[l], outputs[l]);
  });

  // Sequential emission in layer order: vertex numbers are given at first use.
  const FamilyTable& xt = slab.x();
  const FamilyTable& yt = slab.y();
  std::vector<uint32_t> vertex(xt.values.size() + yt.values.size() + zt.values.size(), kNoVertex);
  // The bottom plane's intercepts were numbered by the previous slab (its top plane).
  MI_ASSERT(carry_x_.size() <= xt.offsets[uint32_t(ny)] && carry_y_.size() <= yt.offsets[uint32_t(nx)]);
  std::copy(carry_x_.begin(), carry_x_.end(), vertex.begin());
  std::copy(carry_y_.begin(), carry_y_.end(), vertex.begin() + builder.base(1));

  auto position = [&](uint32_t ordinal) {
    int f = ordinal >= builder.base(2) ? 2 : ordinal >= builder.base(1) ? 1 : 0;
    const FamilyTable& t = slab.family[f];
    const uint32_t local = ordinal - builder.base(f);
    const uint32_t line = uint32_t(std::upper_bound(t.offsets.begin(), t.offsets.end(), local) - t.offsets.begin()) - 1;
    const double w = interceptPosition(t.values[local]);
    switch (f) {
      case 0: return grid_.toWorld(w, double(line % uint32_t(ny)), double(slab.begin + int32_t(line / uint32_t(ny))));
      case 1: return grid_.toWorld(double(line % uint32_t(nx)), w, double(slab.begin + int32_t(line / uint32_t(nx))));
      default: return grid_.toWorld(double(line % uint32_t(nx)), double(line / uint32_t(nx)), w);
    }
  };

  for (LayerOutput& out : outputs) {
    stats_.active_cells += out.active;
    stats_.noncanonical_cells += out.noncanonical.size();
    noncanonical_.insert(noncanonical_.end(), out.noncanonical.begin(), out.noncanonical.end());
    for (size_t t = 0; t + 2 < out.corners.size(); t += 3) {
      uint32_t ids[3];
      for (int c = 0; c < 3; ++c) {
        uint32_t& id = vertex[out.corners[t + c]];
        if (id == kNoVertex) {
          id = uint32_t(stats_.vertices++);
          MI_RETURN_IF_ERROR(sink_.addVertex(position(out.corners[t + c])));
        }
        ids[c] = id;
      }
      MI_RETURN_IF_ERROR(sink_.addTriangle(ids[0], ids[1], ids[2]));
      ++stats_.triangles;
    }
    out = LayerOutput();
  }

  const uint32_t x_top = xt.offsets[uint32_t(layers) * uint32_t(ny)];
  const uint32_t y_top = yt.offsets[uint32_t(layers) * uint32_t(nx)];
  carry_x_.assign(vertex.begin() + x_top, vertex.begin() + builder.base(1));
  carry_y_.assign(vertex.begin() + builder.base(1) + y_top, vertex.begin() + builder.base(2));
  return Status::ok();
}

}  // namespace mi
