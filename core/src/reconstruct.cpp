#include "mi/reconstruct.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <limits>
#include <unordered_set>
#include <utility>

#include "mi/mc_table.h"
#include "mi/parallel.h"

namespace mi {

namespace {

constexpr uint32_t kNoVertex = std::numeric_limits<uint32_t>::max();
// Lines longer than this are searched rather than scanned for a cell edge's intercepts.
constexpr ptrdiff_t kScanBelow = 16;
// Layers built and numbered together (in parallel) before they are emitted in order.
constexpr int32_t kChunkLayers = 8;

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

// The cell face both cell edges e0 and e1 lie on: bits 0-1 its normal axis, bit 2 its offset
// along the normal (0: the face at the cell's lower coordinate); kNoFace when there is none.
constexpr uint8_t kNoFace = 0xff;
constexpr uint8_t sharedFace(int e0, int e1) {
  if (e0 == e1) return kNoFace;
  for (int normal = 0; normal < 3; ++normal) {
    if (normal == (e0 >> 2) || normal == (e1 >> 2)) continue;
    if (edgeOffset(e0, normal) == edgeOffset(e1, normal)) return uint8_t(normal | edgeOffset(e0, normal) << 2);
  }
  return kNoFace;
}

// The four cell edges on face `face` (sharedFace code), as a mask of edge ids.
constexpr uint16_t faceEdgeMask(uint8_t face) {
  const int normal = face & 3, offset = face >> 2;
  uint16_t mask = 0;
  for (int e = 0; e < 12; ++e)
    if ((e >> 2) != normal && edgeOffset(e, normal) == offset) mask = uint16_t(mask | 1u << e);
  return mask;
}

// faceSide and sharedFace of every pair of cell edges, and faceEdgeMask of every face code:
// looked up per triangle corner.
template <class F>
constexpr std::array<std::array<uint8_t, 12>, 12> edgePairTable(F f) {
  std::array<std::array<uint8_t, 12>, 12> table{};
  for (int e0 = 0; e0 < 12; ++e0)
    for (int e1 = 0; e1 < 12; ++e1) table[size_t(e0)][size_t(e1)] = f(e0, e1);
  return table;
}
constexpr auto kFaceSide = edgePairTable(faceSide);
constexpr auto kSharedFace = edgePairTable(sharedFace);
constexpr auto kFaceEdgeMask = [] {
  std::array<uint16_t, 8> masks{};
  for (uint8_t face = 0; face < 8; ++face) masks[face] = (face & 3) == 3 ? 0 : faceEdgeMask(face);
  return masks;
}();

// Where a face edge's twin (the same edge, walked the other way by the cell across the face)
// comes from, so that only edges which may stay unpaired go to the hole closer. Bits 0-1: the
// face is lateral (normal X or Y: the twin is in the same layer), the bottom or the top face
// of the layer; bit 2: always sent (an ambiguous face, whose two cells may join its four
// intercepts differently, or a face on a slab or grid boundary).
constexpr uint8_t kLateralFace = 1, kBottomFace = 2, kTopFace = 3, kAlwaysSend = 4;

// The plane of the layer an intercept of a cell edge lies on (the Z edges own theirs).
constexpr uint8_t kOwnEdge = 0, kBottomPlane = 1, kTopPlane = 2;
constexpr uint8_t edgePlane(int e) { return (e >> 2) == 2 ? kOwnEdge : ((e >> 1) & 1) ? kTopPlane : kBottomPlane; }

// One triangle corner as the layer builder emits it: the intercept (slab ordinal) and its line,
// so that its position needs no search; the faceSide code of the triangle edge leaving it and
// the twin code above of that edge; the plane of the intercept.
struct Corner {
  uint32_t ordinal;
  uint32_t line;
  uint8_t side;
  uint8_t twin;
  uint8_t plane;
};

// Intercepts of one cell edge: `count` consecutive values starting at ordinal `first` of the
// slab (families concatenated X, Y, Z).
struct EdgeSpan {
  uint32_t first = 0, count = 0;
};

// Which edges of a layer carry an intercept, a bit per node column (x, y) at y * nx + x in
// each of five planes: the X edges (x; y) of the layer's bottom and top node planes, its Y
// edges (y; x) on both, and its Z edges (x, y). A cell reads its twelve edges from them in a
// few loads, so that only the edges that are occupied are looked up in their lines.
constexpr int kXPlane = 0, kYPlane = 2, kZPlane = 4, kOccupancyPlanes = 5;

struct Occupancy {
  uint64_t* planes;
  size_t words;  // per plane
  uint32_t nx;

  bool bit(int plane, uint32_t at) const { return planes[size_t(plane) * words + (at >> 6)] >> (at & 63) & 1; }

  // The occupied edges of the cell whose lowest node column is `at`, as a mask of edge ids.
  uint16_t cellEdges(uint32_t at) const {
    const uint32_t up = at + nx;  // the column at y + 1
    return uint16_t(bit(kXPlane, at) | bit(kXPlane, up) << 1 | bit(kXPlane + 1, at) << 2 | bit(kXPlane + 1, up) << 3 |
                    bit(kYPlane, at) << 4 | bit(kYPlane, at + 1) << 5 | bit(kYPlane + 1, at) << 6 |
                    bit(kYPlane + 1, at + 1) << 7 | bit(kZPlane, at) << 8 | bit(kZPlane, at + 1) << 9 |
                    bit(kZPlane, up) << 10 | bit(kZPlane, up + 1) << 11);
  }
};

// mcEdgeCorners of every cell edge, and for every set of occupied edges (a 12-bit mask of edge
// ids) the components of the corners joined by the empty edges: 3 bits per corner (corner c at
// bit 3c), the lowest corner of its component. Looked up per cell by classify().
const std::array<std::array<uint8_t, 2>, 12> kEdgeCorners = [] {
  std::array<std::array<uint8_t, 2>, 12> ends{};
  for (int e = 0; e < 12; ++e) ends[size_t(e)] = mcEdgeCorners(e);
  return ends;
}();
const std::array<uint32_t, 4096> kCornerComponents = [] {
  std::array<uint32_t, 4096> table{};
  for (uint32_t occupied = 0; occupied < 4096; ++occupied) {
    int root[8];
    for (int c = 0; c < 8; ++c) root[c] = c;
    auto find = [&](int c) {
      while (root[c] != c) c = root[c];
      return c;
    };
    for (int e = 0; e < 12; ++e) {
      if (occupied >> e & 1) continue;
      const int a = find(kEdgeCorners[size_t(e)][0]), b = find(kEdgeCorners[size_t(e)][1]);
      root[std::max(a, b)] = std::min(a, b);
    }
    for (int c = 0; c < 8; ++c) table[occupied] |= uint32_t(find(c)) << (3 * c);
  }
  return table;
}();

// The world coordinate `coord` of a vertex on a line, near the node at `node` on that line, kept a
// different float from the node's: output files hold floats (mesh_writer.cpp), in which a vertex
// kNodeClearance off a node rounds onto it and meets the vertices of the other lines through the
// node. The vertex moves to the next float into its edge, as long as that stays within `limit` of
// the node (where floats are too coarse for the grid the writer writes doubles anyway).
double clearOfNodeInFloat(double coord, double node, double limit) {
  const float at_node = float(node);
  if (float(coord) != at_node) return coord;
  const double next = double(std::nextafter(at_node, coord > node ? INFINITY : -INFINITY));
  return std::abs(next - node) <= limit ? next : coord;
}

// What a hole-closer call a triangle corner's edge (the edge leaving the corner) makes, as
// the low bits of LayerOutput::hole_calls (the corner's index above them).
constexpr uint32_t kSurfaceEdgeCall = 1, kDeferredEdgeCall = 2, kFaceEdgeCall = 4, kHoleCallBits = 3;

struct LayerOutput {
  std::vector<Corner> corners;  // three per triangle
  std::vector<CellCoord> noncanonical;
  uint64_t active = 0;
  std::vector<uint32_t> fresh;  // corners whose intercept this layer numbers, in first-use order
  // Made in parallel before the layer is emitted: the fresh vertices' positions (and
  // attributes), the triangles' vertex ids and the corners whose edges go to the hole closer.
  std::vector<Vec3d> positions;
  std::vector<uint8_t> attributes;
  std::vector<uint32_t> ids;
  std::vector<uint32_t> hole_calls;
  // Triangles next to a hole (obstacles for its patch, hole_closer.h), by first corner; those
  // on the slab's top plane go straight to SlabReconstructor::deferred_triangles_.
  std::vector<uint32_t> near_triangles;
  std::vector<Triangle> near_positions;
};

class LayerBuilder {
 public:
  LayerBuilder(const GridSpec& grid, const SlabTables& slab)
      : grid_(grid),
        slab_(slab),
        layout_(grid, slab.begin, slab.end),
        float_clearance_limit_(
            std::ldexp(grid.cell_size * std::hypot(grid.cells(0), grid.cells(1), grid.cells(2)), -20)) {
    base_[0] = 0;
    base_[1] = uint32_t(slab.x().values.size());
    base_[2] = base_[1] + uint32_t(slab.y().values.size());
  }

  // Cells of layer z proposed by the occupied edges of this layer, in a fixed order.
  // `planes` is scratch of kOccupancyPlanes bits per (x, y) node column, all clear, left clear.
  void build(int32_t z, const std::vector<uint32_t>& z_ordinals, std::vector<uint64_t>& planes,
             LayerOutput& out) const {
    const int32_t nx = grid_.nodes[0], ny = grid_.nodes[1];
    const size_t words = (size_t(nx) * size_t(ny) + 63) / 64;
    planes.resize(kOccupancyPlanes * words);
    Occupancy occupancy{planes.data(), words, uint32_t(nx)};
    markPlanes(z, z_ordinals, occupancy, true);
    for (int dz = 0; dz < 2; ++dz) {
      for (int32_t y = 0; y < ny; ++y)
        forEachRun(slab_.x(), layout_.xLine(y, z + dz), [&](uint32_t edge) {
          for (int dy = 0; dy < 2; ++dy) propose(int32_t(edge), y - dy, z, dy + 2 * dz, occupancy, out);
        });
      for (int32_t x = 0; x < nx; ++x)
        forEachRun(slab_.y(), layout_.yLine(x, z + dz), [&](uint32_t edge) {
          for (int dx = 0; dx < 2; ++dx) propose(x - dx, int32_t(edge), z, 4 + dx + 2 * dz, occupancy, out);
        });
    }
    for (size_t n = 0; n < z_ordinals.size(); ++n) {
      const uint32_t line = z_ordinals[n];
      const int32_t x = int32_t(line % uint32_t(nx)), y = int32_t(line / uint32_t(nx));
      for (int d = 0; d < 4; ++d) propose(x - (d & 1), y - (d >> 1), z, 8 + d, occupancy, out);
    }
    markPlanes(z, z_ordinals, occupancy, false);
  }

  uint32_t base(int family) const { return base_[family]; }

  EdgeSpan span(int family, uint32_t line, uint32_t edge) const {
    const FamilyTable& t = slab_.family[family];
    const Intercept* b = t.values.data() + t.offsets[line];
    const Intercept* e = t.values.data() + t.offsets[line + 1];
    // Lines hold a few intercepts each: a scan beats a search, which stays for long lines.
    const Intercept* first = b;
    if (e - b > kScanBelow) first = std::lower_bound(b, e, edgeBegin(edge));
    else
      while (first != e && *first < edgeBegin(edge)) ++first;
    const Intercept* last = first;
    while (last != e && interceptEdge(*last) == edge) ++last;
    return {base_[family] + uint32_t(first - t.values.data()), uint32_t(last - first)};
  }

  uint32_t cellEdgeLine(int32_t x, int32_t y, int32_t z, int id) const {
    const int d0 = id & 1, d1 = (id >> 1) & 1;
    switch (id >> 2) {
      case 0:
        return layout_.xLine(y + d0, z + d1);
      case 1:
        return layout_.yLine(x + d0, z + d1);
      default:
        return layout_.zLine(x + d0, y + d1);
    }
  }

  EdgeSpan cellEdge(int32_t x, int32_t y, int32_t z, int id) const {
    const uint32_t along = (id >> 2) == 0 ? uint32_t(x) : (id >> 2) == 1 ? uint32_t(y) : uint32_t(z);
    return span(id >> 2, cellEdgeLine(x, y, z, id), along);
  }

  /// World position of the intercept at `ordinal`, on line `line` of its family.
  Vec3d position(uint32_t ordinal, uint32_t line) const {
    const int f = ordinal >= base_[2] ? 2 : ordinal >= base_[1] ? 1 : 0;
    const Intercept value = slab_.family[f].values[ordinal - base_[f]];
    const double w = interceptPosition(value);
    const uint32_t nx = uint32_t(grid_.nodes[0]), ny = uint32_t(grid_.nodes[1]);
    Vec3d p;
    switch (f) {
      case 0:
        p = grid_.toWorld(w, double(line % ny), double(slab_.begin + int32_t(line / ny)));
        break;
      case 1:
        p = grid_.toWorld(double(line % nx), w, double(slab_.begin + int32_t(line / nx)));
        break;
      default:
        p = grid_.toWorld(double(line % nx), double(line / nx), w);
        break;
    }
    const double nearest_node = double(interceptEdge(value)) + (interceptFrac(value) >= kInterceptFracOne / 2 ? 1 : 0);
    p[f] = clearOfNodeInFloat(p[f], grid_.origin[f] + grid_.cell_size * nearest_node, float_clearance_limit_);
    return p;
  }

  /// The vertex attributes the intercept at `ordinal` carries (interpolated on its triangle).
  const uint8_t* attributes(uint32_t ordinal) const {
    int f = 2;
    while (ordinal < base_[f]) --f;
    return slab_.family[f].attributes(ordinal - base_[f]);
  }

 private:
  template <class F>
  static void forEachRun(const FamilyTable& t, uint32_t line, F&& f) {
    const auto values = t.line(line);
    for (size_t i = 0; i < values.size(); ++i)
      if (i == 0 || interceptEdge(values[i]) != interceptEdge(values[i - 1])) f(interceptEdge(values[i]));
  }

  // Sets (or clears) the occupancy bits of layer z: its Z edges and the X and Y edges of its
  // bottom and top planes.
  void markPlanes(int32_t z, const std::vector<uint32_t>& z_ordinals, Occupancy& occupancy, bool set) const {
    const int32_t nx = grid_.nodes[0], ny = grid_.nodes[1];
    auto apply = [&](int plane, uint32_t bit) {
      uint64_t& word = occupancy.planes[size_t(plane) * occupancy.words + (bit >> 6)];
      word = set ? word | uint64_t(1) << (bit & 63) : 0;
    };
    for (int dz = 0; dz < 2; ++dz) {
      for (int32_t y = 0; y < ny; ++y)
        forEachRun(slab_.x(), layout_.xLine(y, z + dz),
                   [&](uint32_t edge) { apply(kXPlane + dz, uint32_t(y) * uint32_t(nx) + edge); });
      for (int32_t x = 0; x < nx; ++x)
        forEachRun(slab_.y(), layout_.yLine(x, z + dz),
                   [&](uint32_t edge) { apply(kYPlane + dz, edge * uint32_t(nx) + uint32_t(x)); });
    }
    for (uint32_t line : z_ordinals) apply(kZPlane, line);
  }

  void propose(int32_t x, int32_t y, int32_t z, int edge_id, const Occupancy& occupancy, LayerOutput& out) const {
    if (x < 0 || y < 0 || x >= grid_.cells(0) || y >= grid_.cells(1)) return;
    // The cell is taken from its occupied edge of lowest id: the bits tell which edges are
    // occupied without looking at their lines.
    const uint16_t occupied = occupancy.cellEdges(uint32_t(y) * occupancy.nx + uint32_t(x));
    if (occupied & ((1u << edge_id) - 1)) return;
    EdgeSpan edges[12];
    uint32_t lines[12];
    for (int id = 0; id < 12; ++id) {
      if (!(occupied >> id & 1)) continue;
      lines[id] = cellEdgeLine(x, y, z, id);
      const uint32_t along = (id >> 2) == 0 ? uint32_t(x) : (id >> 2) == 1 ? uint32_t(y) : uint32_t(z);
      edges[id] = span(id >> 2, lines[id], along);
      MI_ASSERT(edges[id].count > 0);
    }
    ++out.active;
    uint8_t inside_mask = 0;
    if (!classify(edges, occupied, inside_mask)) {
      out.noncanonical.push_back({x, y, z});
      return;
    }
    const McCase& mc = mcCase(inside_mask);
    for (int t = 0; t < mc.triangle_count; ++t)
      for (int c = 0; c < 3; ++c) {
        const int e0 = mc.triangles[t][c], e1 = mc.triangles[t][(c + 1) % 3];
        out.corners.push_back({edges[e0].first, lines[e0], kFaceSide[size_t(e0)][size_t(e1)],
                               twinCode(x, y, z, occupied, e0, e1), edgePlane(e0)});
      }
  }

  // The twin code of the triangle edge e0 -> e1 of cell (x, y, z), zero inside the cell.
  uint8_t twinCode(int32_t x, int32_t y, int32_t z, uint16_t occupied, int e0, int e1) const {
    const uint8_t face = kSharedFace[size_t(e0)][size_t(e1)];
    if (face == kNoFace) return 0;
    const int normal = face & 3, offset = face >> 2;
    const int32_t at = normal == 0 ? x : normal == 1 ? y : z;
    const int32_t first = normal == 2 ? slab_.begin : 0;
    const int32_t last = normal == 2 ? slab_.end - 1 : grid_.cells(normal) - 1;
    const bool boundary = offset == 0 ? at == first : at == last;
    const uint16_t mask = kFaceEdgeMask[face];
    const bool ambiguous = (occupied & mask) == mask;  // all four edges cut
    const uint8_t kind = normal < 2 ? kLateralFace : offset == 0 ? kBottomFace : kTopFace;
    return uint8_t(kind | (boundary || ambiguous ? kAlwaysSend : 0));
  }

  // MC classification of the corners from the edge intercepts (paper, section 2.2): a single
  // intercept fixes both corners of its edge, an empty edge makes them equal. The cell is
  // canonical when one assignment satisfies all twelve edges: the corners joined by empty
  // edges (a component of kCornerComponents) take one state, which the intercepts of the
  // occupied edges must agree on; a component no intercept fixes stays outside.
  bool classify(const EdgeSpan (&edges)[12], uint16_t occupied, uint8_t& inside_mask) const {
    const uint32_t components = kCornerComponents[occupied];
    auto component = [&](int corner) { return int(components >> (3 * corner) & 7); };
    int8_t state[8];
    std::fill(std::begin(state), std::end(state), int8_t(-1));
    auto assign = [&](int corner, int8_t value) {
      int8_t& s = state[component(corner)];
      if (s == -1) s = value;
      return s == value;
    };
    for (uint32_t bits = occupied; bits != 0; bits &= bits - 1) {
      const int id = std::countr_zero(bits);
      if (edges[id].count > 1) return false;
      const int f = id >> 2;
      const bool entering = isEntering(slab_.family[f].values[edges[id].first - base_[f]]);
      if (!assign(kEdgeCorners[id][0], entering ? 0 : 1) || !assign(kEdgeCorners[id][1], entering ? 1 : 0))
        return false;
    }
    inside_mask = 0;
    for (int c = 0; c < 8; ++c) inside_mask |= uint8_t(state[component(c)] == 1) << c;
    return true;
  }

  const GridSpec& grid_;
  const SlabTables& slab_;
  LineLayout layout_;
  double float_clearance_limit_;  // 2^-20 of the grid's diagonal
  uint32_t base_[3];
};

}  // namespace

struct SlabReconstructor::Scratch {
  PerThread<std::vector<uint64_t>> occupancy;  // LayerBuilder::build's planes
};

SlabReconstructor::SlabReconstructor(const GridSpec& grid, MeshSink& sink, ReconstructOptions options)
    : grid_(grid), sink_(sink), options_(options), scratch_(std::make_unique<Scratch>()) {}

SlabReconstructor::~SlabReconstructor() = default;

Status SlabReconstructor::addSlab(const SlabTables& slab) {
  const LayerBuilder builder(grid_, slab);
  const int32_t layers = std::max(slab.end - slab.begin, 0);
  const int32_t nx = grid_.nodes[0], ny = grid_.nodes[1];

  // Z-line runs bucketed by layer, so a layer visits only its occupied Z edges. The occupied
  // Z lines are found in parallel, in blocks concatenated in order.
  std::vector<std::vector<uint32_t>> z_lines(static_cast<size_t>(layers));
  const FamilyTable& zt = slab.z();
  {
    constexpr uint32_t kBlockLines = uint32_t(1) << 16;
    const uint32_t z_line_count = zt.lineCount();
    std::vector<std::vector<uint32_t>> occupied((z_line_count + kBlockLines - 1) / kBlockLines);
    forEachRange(0, occupied.size(), 1, [&](size_t lo, size_t hi) {
      for (size_t block = lo; block < hi; ++block) {
        const uint32_t end = uint32_t(std::min<uint64_t>(z_line_count, (block + 1) * kBlockLines));
        zt.forEachOccupiedLine(uint32_t(block) * kBlockLines, end,
                               [&](uint32_t line) { occupied[block].push_back(line); });
      }
    });
    for (const std::vector<uint32_t>& block : occupied)
      for (const uint32_t line : block) {
        const auto values = zt.line(line);
        for (size_t i = 0; i < values.size(); ++i) {
          const uint32_t edge = interceptEdge(values[i]);
          if (i > 0 && edge == interceptEdge(values[i - 1])) continue;
          z_lines[edge - uint32_t(slab.begin)].push_back(line);
        }
      }
  }

  const FamilyTable& xt = slab.x();
  const FamilyTable& yt = slab.y();
  const size_t intercepts = xt.values.size() + yt.values.size() + zt.values.size();
  std::vector<uint32_t> vertex(intercepts, kNoVertex);
  // The bottom plane's intercepts were numbered by the previous slab (its top plane).
  MI_ASSERT(carry_x_.size() <= xt.offsets[uint32_t(ny)] && carry_y_.size() <= yt.offsets[uint32_t(nx)]);
  std::copy(carry_x_.begin(), carry_x_.end(), vertex.begin());
  std::copy(carry_y_.begin(), carry_y_.end(), vertex.begin() + builder.base(1));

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
  auto mark = [&](const CellCoord& c, int id) {
    const EdgeSpan e = builder.cellEdge(c.x, c.y, c.z, id);
    std::fill_n(near_hole.begin() + e.first, e.count, uint8_t(1));
  };
  if (options_.close_holes) {
    near_hole.assign(intercepts, 0);
    // The previous slab's top layer: its top face edges (2, 3, 6, 7) are on our bottom plane.
    for (auto it = noncanonical_.rbegin(); it != noncanonical_.rend() && it->z == slab.begin - 1; ++it)
      for (int id : {2, 3, 6, 7}) mark(*it, id);
  }

  // Layers are built, numbered and emitted a chunk at a time, so that only a few layers'
  // triangles are held whatever the slab's thickness. A layer is emitted once the next one is
  // built: the non-canonical cells of both layers around a plane decide which of its edges
  // may border a hole.
  std::vector<LayerOutput> outputs(static_cast<size_t>(layers));
  std::vector<uint8_t> has_noncanonical(static_cast<size_t>(layers), 0);
  int32_t built = 0;
  auto buildUpTo = [&](int32_t end) -> Status {
    MI_RETURN_IF_ERROR(forEachRange(size_t(built), size_t(end), 1, options_.cancel, [&](size_t lo, size_t hi) {
      for (size_t l = lo; l < hi; ++l)
        builder.build(slab.begin + int32_t(l), z_lines[l], scratch_->occupancy.local(), outputs[l]);
      advanceStage(options_.progress, hi - lo);
    }));
    for (int32_t l = built; l < end; ++l) {
      LayerOutput& out = outputs[size_t(l)];
      z_lines[size_t(l)] = {};
      stats_.active_cells += out.active;
      stats_.noncanonical_cells += out.noncanonical.size();
      has_noncanonical[size_t(l)] = !out.noncanonical.empty();
      noncanonical_.insert(noncanonical_.end(), out.noncanonical.begin(), out.noncanonical.end());
      if (options_.close_holes)
        for (const CellCoord& c : out.noncanonical)
          for (int id = 0; id < 12; ++id) mark(c, id);
    }
    built = end;
    return Status::ok();
  };

  // Vertex numbers in order of first use, layer after layer, found in parallel: a layer owns
  // the intercepts of its Z edges and of its top plane (claimed before numbering), and those
  // of its bottom plane that the layer below did not use.
  constexpr uint32_t kClaimed = kNoVertex - 1;
  std::vector<uint32_t> local(intercepts, kNoVertex);  // rank of first use within the owning layer
  auto number = [&](int32_t first, int32_t last) {
    forEachRange(size_t(first), size_t(last), 1, [&](size_t lo, size_t hi) {
      for (size_t l = lo; l < hi; ++l)
        for (const Corner& c : outputs[l].corners)
          if (c.plane != kBottomPlane) vertex[c.ordinal] = kClaimed;
    });
    forEachRange(size_t(first), size_t(last), 1, [&](size_t lo, size_t hi) {
      for (size_t l = lo; l < hi; ++l) {
        LayerOutput& out = outputs[l];
        for (uint32_t i = 0; i < out.corners.size(); ++i) {
          const Corner& c = out.corners[i];
          if (c.plane == kBottomPlane && vertex[c.ordinal] != kNoVertex) continue;
          if (local[c.ordinal] != kNoVertex) continue;
          local[c.ordinal] = uint32_t(out.fresh.size());
          out.fresh.push_back(i);
        }
      }
    });
    // Each layer's first id, then the layers number their fresh intercepts in parallel.
    std::vector<uint64_t> start(size_t(last - first));
    uint64_t next = stats_.vertices;
    for (int32_t l = first; l < last; ++l) {
      start[size_t(l - first)] = next;
      next += outputs[size_t(l)].fresh.size();
    }
    MI_ASSERT(next < kClaimed);
    forEachRange(size_t(first), size_t(last), 1, [&](size_t lo, size_t hi) {
      for (size_t l = lo; l < hi; ++l) {
        const LayerOutput& out = outputs[l];
        const uint64_t base = start[l - size_t(first)];
        for (uint32_t i : out.fresh) vertex[out.corners[i].ordinal] = uint32_t(base + local[out.corners[i].ordinal]);
      }
    });
  };

  // Whether the face edge leaving corner c of layer l may stay unpaired: its twin comes from
  // a non-canonical cell, or may be joined differently (twin codes above).
  auto mayBorderHole = [&](const Corner& c, int32_t l) {
    if (c.twin & kAlwaysSend) return true;
    const bool here = has_noncanonical[size_t(l)];
    switch (c.twin & 3) {
      case kLateralFace:
        return here;
      case kBottomFace:
        return here || has_noncanonical[size_t(l - 1)];
      case kTopFace:
        return here || has_noncanonical[size_t(l + 1)];
      default:
        return false;
    }
  };

  const bool attributed = slab.x().stride != 0;
  const size_t stride = slab.x().stride;
  const bool last_slab = slab.end == grid_.cells(2);
  // Everything of a layer's emission that does not touch the sink or the hole closer.
  auto prepare = [&](int32_t l) {
    LayerOutput& out = outputs[size_t(l)];
    out.positions.resize(out.fresh.size());
    if (attributed) out.attributes.resize(out.fresh.size() * stride);
    for (size_t n = 0; n < out.fresh.size(); ++n) {
      const Corner& c = out.corners[out.fresh[n]];
      out.positions[n] = builder.position(c.ordinal, c.line);
      if (attributed) std::copy_n(builder.attributes(c.ordinal), stride, out.attributes.begin() + n * stride);
    }
    out.ids.resize(out.corners.size());
    for (size_t k = 0; k < out.corners.size(); ++k) out.ids[k] = vertex[out.corners[k].ordinal];
    if (!options_.close_holes) {
      out.corners = {};
      out.fresh = {};
      return;
    }
    auto triangle = [&](const Corner* corner) -> Triangle {
      return {builder.position(corner[0].ordinal, corner[0].line), builder.position(corner[1].ordinal, corner[1].line),
              builder.position(corner[2].ordinal, corner[2].line)};
    };
    std::vector<uint32_t> top;  // triangles on the top plane, none near a hole yet
    for (uint32_t k = 0; k + 2 < out.corners.size(); k += 3) {
      const Corner* corner = &out.corners[k];
      if (near_hole[corner[0].ordinal] || near_hole[corner[1].ordinal] || near_hole[corner[2].ordinal]) {
        out.near_triangles.push_back(k);
        out.near_positions.push_back(triangle(corner));
      } else if (!last_slab &&
                 (onTopPlane(corner[0].ordinal) || onTopPlane(corner[1].ordinal) || onTopPlane(corner[2].ordinal))) {
        top.push_back(k);
      }
    }
    if (!top.empty()) {
      // Only the top layer's cells have corners on the top plane, so one task writes here. The
      // vector is sized exactly (its capacity stays the largest slab's): the planner charges
      // it per slab (estimateKeptSurfaceBytes, ram_budget.h).
      MI_ASSERT(l == layers - 1);
      deferred_triangles_.reserve(deferred_triangles_.size() + top.size());
      for (const uint32_t k : top)
        deferred_triangles_.push_back({{out.ids[k], out.ids[k + 1], out.ids[k + 2]}, triangle(&out.corners[k])});
    }
    for (uint32_t k = 0; k < out.corners.size(); ++k) {
      const Corner& from = out.corners[k];
      const Corner& to = out.corners[k % 3 == 2 ? k - 2 : k + 1];
      const bool a_near = near_hole[from.ordinal], b_near = near_hole[to.ordinal];
      uint32_t calls = 0;
      if (a_near && b_near) calls |= kSurfaceEdgeCall;
      else if ((a_near || onTopPlane(from.ordinal)) && (b_near || onTopPlane(to.ordinal))) calls |= kDeferredEdgeCall;
      if ((from.side & kOnFace) && mayBorderHole(from, l)) calls |= kFaceEdgeCall;
      if (calls) out.hole_calls.push_back(k << kHoleCallBits | calls);
    }
    // The corners are needed after this only for the hole closer's calls: released before the
    // chunk is emitted, they keep the chunk's memory at what it was before the emission blocks.
    if (out.hole_calls.empty()) out.corners = {};
    out.fresh = {};
  };
  auto emit = [&](int32_t l) -> Status {
    LayerOutput& out = outputs[size_t(l)];
    MI_RETURN_IF_ERROR(sink_.addVertices(out.positions, attributed ? out.attributes.data() : nullptr, stride));
    stats_.vertices += out.positions.size();
    MI_RETURN_IF_ERROR(sink_.addTriangles(out.ids));
    stats_.triangles += out.ids.size() / 3;
    auto ids = [&](uint32_t k) { return TriangleIndices{out.ids[k], out.ids[k + 1], out.ids[k + 2]}; };
    for (size_t t = 0; t < out.near_triangles.size(); ++t)
      holes_.addNearbyTriangle(ids(out.near_triangles[t]), out.near_positions[t]);
    for (const uint32_t call : out.hole_calls) {
      const uint32_t k = call >> kHoleCallBits;
      const uint32_t next = k % 3 == 2 ? k - 2 : k + 1;
      const Corner& from = out.corners[k];
      const Corner& to = out.corners[next];
      const uint32_t a = out.ids[k], b = out.ids[next];
      if (call & kSurfaceEdgeCall) holes_.addSurfaceEdge(a, b);
      if (call & kDeferredEdgeCall)
        deferred_.push_back({a, b, bool(near_hole[from.ordinal]), bool(near_hole[to.ordinal])});
      if (!(call & kFaceEdgeCall)) continue;
      const uint8_t side = from.side;
      holes_.addFaceEdge(a, b, [&] {
        return std::pair(
            BoundaryEnd{builder.position(from.ordinal, from.line), uint8_t(side & 3), bool(side & 0x10)},
            BoundaryEnd{builder.position(to.ordinal, to.line), uint8_t((side >> 2) & 3), bool(side & 0x20)});
      });
    }
    out = LayerOutput();
    return Status::ok();
  };

  for (int32_t first = 0; first < layers;) {
    const int32_t last = std::min(layers, first + kChunkLayers);
    MI_RETURN_IF_ERROR(buildUpTo(std::min(layers, last + 1)));
    if (first == 0 && options_.close_holes) {
      // Edges of the previous slab's top plane, kept until the non-canonical cells of this
      // slab's first layer were known.
      std::unordered_set<uint32_t> bottom_near_hole;
      for (uint32_t o = 0; o < carry_x_.size(); ++o)
        if (near_hole[o]) bottom_near_hole.insert(vertex[o]);
      for (uint32_t o = builder.base(1); o < builder.base(1) + carry_y_.size(); ++o)
        if (near_hole[o]) bottom_near_hole.insert(vertex[o]);
      for (const DeferredEdge& d : deferred_)
        if ((d.a_near || bottom_near_hole.count(d.a)) && (d.b_near || bottom_near_hole.count(d.b)))
          holes_.addSurfaceEdge(d.a, d.b);
      deferred_.clear();
      for (const DeferredTriangle& d : deferred_triangles_)
        if (bottom_near_hole.count(d.ids[0]) || bottom_near_hole.count(d.ids[1]) || bottom_near_hole.count(d.ids[2]))
          holes_.addNearbyTriangle(d.ids, d.t);
      deferred_triangles_.clear();
    }
    number(first, last);
    forEachRange(size_t(first), size_t(last), 1, [&](size_t lo, size_t hi) {
      for (size_t l = lo; l < hi; ++l) prepare(int32_t(l));
    });
    for (int32_t l = first; l < last; ++l) MI_RETURN_IF_ERROR(emit(l));
    advanceStage(options_.progress, uint64_t(last - first));
    first = last;
  }

  carry_x_.assign(vertex.begin() + x_top, vertex.begin() + builder.base(1));
  carry_y_.assign(vertex.begin() + builder.base(1) + y_top, vertex.begin() + builder.base(2));

  if (options_.close_holes && slab.end == grid_.cells(2)) {
    const uint64_t before = stats_.holes.triangles;
    MI_RETURN_IF_ERROR(holes_.close(sink_, stats_.holes, options_.cancel, options_.progress));
    stats_.triangles += stats_.holes.triangles - before;
  }
  return Status::ok();
}

}  // namespace mi
