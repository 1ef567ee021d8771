#include "mi/reconstruct.h"

#include <algorithm>
#include <limits>
#include <unordered_set>
#include <utility>

#include "mi/mc_table.h"
#include "mi/parallel.h"

namespace mi {

namespace {

constexpr uint32_t kNoVertex = std::numeric_limits<uint32_t>::max();

// Cell edge e runs along axis e >> 2 and sits at offset (e & 1) along the first of the two
// other axes and ((e >> 1) & 1) along the second (mc_table.h); it lies on those two faces.
constexpr int otherAxis(int axis, int k) { return axis == 0 ? 1 + k : k == 0 ? 0 : (axis == 1 ? 2 : 1); }
constexpr int edgeOffset(int e, int axis) {
  const int a = e >> 2;
  return otherAxis(a, 0) == axis ? (e & 1) : ((e >> 1) & 1);
}

// Face around edge e (0..3: +b, +c, -b, -c, with (a, b, c) right-handed) of the cell face
// perpendicular to axis `normal` that contains e.
constexpr uint8_t faceAround(int e, int normal) {
  const int a = e >> 2;
  const int along = 3 - a - normal;  // the face extends from e along this axis, into the cell
  const bool towards_minus = edgeOffset(e, along) == 1;
  return uint8_t((along == (a + 1) % 3 ? 0 : 1) + (towards_minus ? 2 : 0));
}

// Whether the cell lies after (face + 1) the face of e perpendicular to `normal`: the cell
// spans, around e, the quarter between that face and e's other face.
constexpr bool cellAfter(int e, int normal) {
  const int along = 3 - (e >> 2) - normal;
  return ((faceAround(e, along) - faceAround(e, normal)) & 3) == 1;
}

// A triangle edge joining cell edges e0 and e1 lies on a cell face when both lie on it. Its
// code: bit 6 set; the face around e0 (bits 0-1) and around e1 (bits 2-3); cellAfter for e0
// (bit 4) and e1 (bit 5). Zero for edges inside the cell, paired within the cell's triangles.
constexpr uint8_t kOnFace = 0x40;
constexpr uint8_t faceSide(int e0, int e1) {
  if (e0 == e1) return 0;
  for (int normal = 0; normal < 3; ++normal) {
    if (normal == (e0 >> 2) || normal == (e1 >> 2)) continue;
    if (edgeOffset(e0, normal) == edgeOffset(e1, normal))
      return uint8_t(kOnFace | faceAround(e0, normal) | faceAround(e1, normal) << 2 | cellAfter(e0, normal) << 4 |
                     cellAfter(e1, normal) << 5);
  }
  return 0;
}

// Intercepts of one cell edge: `count` consecutive values starting at ordinal `first` of the
// slab (families concatenated X, Y, Z).
struct EdgeSpan {
  uint32_t first = 0, count = 0;
};

struct LayerOutput {
  std::vector<uint32_t> corners;  // three slab ordinals per triangle
  std::vector<uint8_t> sides;     // per triangle corner: the FaceSide code of the edge leaving it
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

 private:
  template <class F>
  static void forEachRun(const FamilyTable& t, uint32_t line, F&& f) {
    const auto values = t.line(line);
    for (size_t i = 0; i < values.size(); ++i)
      if (i == 0 || interceptEdge(values[i]) != interceptEdge(values[i - 1])) f(interceptEdge(values[i]));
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
      for (int c = 0; c < 3; ++c) {
        out.corners.push_back(edges[mc.triangles[t][c]].first);
        out.sides.push_back(faceSide(mc.triangles[t][c], mc.triangles[t][(c + 1) % 3]));
      }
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

SlabReconstructor::SlabReconstructor(const GridSpec& grid, MeshSink& sink, ReconstructOptions options)
    : grid_(grid), sink_(sink), options_(options) {}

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

  // The intercept's attributes (interpolated on its triangle) go with its vertex.
  const uint32_t stride = xt.stride;
  auto addVertex = [&](uint32_t ordinal) {
    if (!stride) return sink_.addVertex(position(ordinal));
    const int f = ordinal >= builder.base(2) ? 2 : ordinal >= builder.base(1) ? 1 : 0;
    return sink_.addAttributedVertex(position(ordinal), slab.family[f].attributes(ordinal - builder.base(f)));
  };

  const uint32_t x_top = xt.offsets[uint32_t(layers) * uint32_t(ny)];
  const uint32_t y_top = yt.offsets[uint32_t(layers) * uint32_t(nx)];
  auto onTopPlane = [&](uint32_t ordinal) {
    return (ordinal >= x_top && ordinal < builder.base(1)) ||
           (ordinal >= builder.base(1) + y_top && ordinal < builder.base(2));
  };
  // Intercepts on an edge of a non-canonical cell may end on a hole boundary. Every emitted
  // edge joining two of them goes to the hole closer, so that no closing triangle doubles it;
  // an edge with an end on the top plane waits for the next slab's non-canonical cells.
  std::vector<uint8_t> near_hole;
  if (options_.close_holes) {
    near_hole.assign(vertex.size(), 0);
    auto mark = [&](const CellCoord& c, int id) {
      const EdgeSpan e = builder.cellEdge(c.x, c.y, c.z, id);
      std::fill_n(near_hole.begin() + e.first, e.count, uint8_t(1));
    };
    // The previous slab's top layer: its top face edges (2, 3, 6, 7) are on our bottom plane.
    for (auto it = noncanonical_.rbegin(); it != noncanonical_.rend() && it->z == slab.begin - 1; ++it)
      for (int id : {2, 3, 6, 7}) mark(*it, id);
    for (const LayerOutput& out : outputs)
      for (const CellCoord& c : out.noncanonical)
        for (int id = 0; id < 12; ++id) mark(c, id);
    std::unordered_set<uint32_t> bottom_near_hole;
    for (uint32_t o = 0; o < carry_x_.size(); ++o)
      if (near_hole[o]) bottom_near_hole.insert(vertex[o]);
    for (uint32_t o = builder.base(1); o < builder.base(1) + carry_y_.size(); ++o)
      if (near_hole[o]) bottom_near_hole.insert(vertex[o]);
    for (const DeferredEdge& d : deferred_)
      if ((d.a_near || bottom_near_hole.count(d.a)) && (d.b_near || bottom_near_hole.count(d.b)))
        holes_.addSurfaceEdge(d.a, d.b);
    deferred_.clear();
  }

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
          MI_RETURN_IF_ERROR(addVertex(out.corners[t + c]));
        }
        ids[c] = id;
      }
      MI_RETURN_IF_ERROR(sink_.addTriangle(ids[0], ids[1], ids[2]));
      ++stats_.triangles;
      if (!options_.close_holes) continue;
      for (int c = 0; c < 3; ++c) {
        const uint32_t from = out.corners[t + c], to = out.corners[t + (c + 1) % 3];
        const uint32_t a = ids[c], b = ids[(c + 1) % 3];
        const bool a_near = near_hole[from], b_near = near_hole[to];
        if (a_near && b_near) holes_.addSurfaceEdge(a, b);
        else if ((a_near || onTopPlane(from)) && (b_near || onTopPlane(to))) deferred_.push_back({a, b, a_near, b_near});
        const uint8_t side = out.sides[t + c];
        if (!(side & kOnFace)) continue;
        holes_.addFaceEdge(a, b, [&] {
          return std::pair(BoundaryEnd{position(from), uint8_t(side & 3), bool(side & 0x10)},
                           BoundaryEnd{position(to), uint8_t((side >> 2) & 3), bool(side & 0x20)});
        });
      }
    }
    out = LayerOutput();
  }

  carry_x_.assign(vertex.begin() + x_top, vertex.begin() + builder.base(1));
  carry_y_.assign(vertex.begin() + builder.base(1) + y_top, vertex.begin() + builder.base(2));

  if (options_.close_holes && slab.end == grid_.cells(2)) {
    const uint64_t before = stats_.holes.triangles;
    MI_RETURN_IF_ERROR(holes_.close(sink_, stats_.holes));
    stats_.triangles += stats_.holes.triangles - before;
  }
  return Status::ok();
}

}  // namespace mi
