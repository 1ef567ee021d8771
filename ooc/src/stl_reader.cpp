// STL reader: ascii and binary triangle soups, welded into an indexed mesh.
#include <bit>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "mi/ooc/mesh_reader.h"
#include "reader_detail.h"
#include "stl_layout.h"

namespace mi::ooc::detail {
namespace {

/// Gives equal float32 corners the same index. -0 and +0 are merged because they are the
/// same point (and every STL tool treats them so). The index is an open-addressing table of
/// vertex numbers, the keys read back from the positions: 4 bytes a slot, at most half full, so
/// it stays within the margin the read's cap keeps for growth (MappedInputScope), where a
/// node-based map took 56 bytes a vertex.
class CornerWelder {
 public:
  CornerWelder(IndexedMesh& out, size_t expected_vertices) : out_(out) {
    size_t slots = 16;
    while (slots < 2 * expected_vertices) slots *= 2;
    slots_.assign(slots, kEmpty);
  }

  /// False when the mesh would need more vertices than uint32 indices address.
  bool add(const float (&p)[3], uint32_t& index) {
    const Key key = keyOf(p[0], p[1], p[2]);
    size_t at = hash(key) & (slots_.size() - 1);
    for (; slots_[at] != kEmpty; at = (at + 1) & (slots_.size() - 1)) {
      if (keyAt(slots_[at]) == key) {
        index = slots_[at];
        return true;
      }
    }
    if (out_.positions.size() == kMaxVertices) return false;
    index = uint32_t(out_.positions.size());
    out_.positions.push_back({p[0], p[1], p[2]});
    slots_[at] = index;
    if (2 * out_.positions.size() > slots_.size()) grow();
    return true;
  }

 private:
  struct Key {
    uint32_t x, y, z;
    bool operator==(const Key&) const = default;
  };
  static constexpr uint32_t kEmpty = 0xffffffffu;  // never a vertex number (kMaxVertices is the count)

  static uint32_t bits(float v) { return std::bit_cast<uint32_t>(v == 0.0f ? 0.0f : v); }
  static Key keyOf(float x, float y, float z) { return {bits(x), bits(y), bits(z)}; }
  // The positions hold the corners' floats exactly.
  Key keyAt(uint32_t vertex) const {
    const Vec3d& q = out_.positions[vertex];
    return keyOf(float(q.x), float(q.y), float(q.z));
  }
  static size_t hash(const Key& k) {
    uint64_t h = (uint64_t{k.x} << 32 | k.y) * 0x9e3779b97f4a7c15ull;
    h ^= (h >> 29) + uint64_t{k.z} * 0xbf58476d1ce4e5b9ull;
    return static_cast<size_t>(h ^ (h >> 32));
  }
  void grow() {
    std::vector<uint32_t> old(2 * slots_.size(), kEmpty);
    old.swap(slots_);
    for (uint32_t vertex : old) {
      if (vertex == kEmpty) continue;
      size_t at = hash(keyAt(vertex)) & (slots_.size() - 1);
      while (slots_[at] != kEmpty) at = (at + 1) & (slots_.size() - 1);
      slots_[at] = vertex;
    }
  }

  IndexedMesh& out_;
  std::vector<uint32_t> slots_;
};

Status tooManyVertices(std::string_view name) {
  return parseError(std::string(name) + ": more than 2^32-1 distinct vertices (uint32 indices)");
}

}  // namespace

bool hasBinaryStlSize(std::string_view bytes) {
  return bytes.size() >= stl::kHeaderBytes && stl::hasSize(bytes.size(), stl::storedCount(bytes.data()));
}

Status parseStlBinary(std::string_view name, std::string_view bytes, IndexedMesh& out, ReadReport& report) {
  report.format = MeshFormat::kStl;
  report.variant = "binary";
  if (bytes.size() < stl::kHeaderBytes) {
    return byteError(name, bytes.size(), "file too short for a binary STL (84-byte header)");
  }
  const uint64_t count = stl::storedCount(bytes.data());
  const uint64_t needed = stl::kHeaderBytes + stl::kRecordBytes * count;
  if (needed != bytes.size()) {
    return byteError(name, stl::kCountOffset,
                     "binary STL declares " + std::to_string(count) + " triangles (" + std::to_string(needed) +
                         " bytes) but the file has " + std::to_string(bytes.size()) + " bytes");
  }
  report.declared_triangles = count;
  report.declared_vertices = count / 2 + 8;
  report.declared_mesh_bytes = count * sizeof(TriangleIndices) + report.declared_vertices * sizeof(Vec3d);
  out.triangles.reserve(count);
  // A closed mesh has about half as many vertices as faces: no doubling of the positions then.
  out.positions.reserve(count / 2 + 8);
  CornerWelder welder(out, count / 2);
  PassedPages passed(bytes);
  for (uint64_t t = 0; t < count; ++t) {
    passed.reached(bytes.data() + stl::cornerOffset(t, 0));
    TriangleIndices tri;
    for (int corner = 0; corner < 3; ++corner) {
      const uint64_t at = stl::cornerOffset(t, corner);
      float p[3];
      for (int axis = 0; axis < 3; ++axis) p[axis] = loadLittleEndian<float>(bytes.data() + at + 4 * axis);
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
        return byteError(name, at, "non-finite vertex coordinate in triangle " + std::to_string(t));
      }
      if (!welder.add(p, tri[corner])) return tooManyVertices(name);
    }
    out.triangles.push_back(tri);
  }
  return Status::ok();
}

Status parseStlAscii(std::string_view name, std::string_view bytes, IndexedMesh& out, ReadReport& report) {
  report.format = MeshFormat::kStl;
  report.variant = "ascii";
  TextCursor cursor(bytes, /*hash_comments=*/false);
  CornerWelder welder(out, 0);
  std::vector<uint32_t> polygon;
  bool in_solid = false;
  bool in_facet = false;
  bool in_loop = false;
  std::string_view tok;
  while (cursor.nextToken(tok)) {
    const uint64_t line = cursor.line();
    if (equalsNoCase(tok, "vertex")) {
      if (!in_loop) return lineError(name, line, "vertex outside 'outer loop'");
      float p[3];
      for (int axis = 0; axis < 3; ++axis) {
        double value = 0;
        if (!cursor.lineToken(tok) || !parseDouble(tok, value)) {
          return lineError(name, line, "vertex needs 3 numeric coordinates");
        }
        p[axis] = static_cast<float>(value);
        if (!std::isfinite(p[axis])) return lineError(name, line, "non-finite vertex coordinate");
      }
      polygon.emplace_back();
      if (!welder.add(p, polygon.back())) return tooManyVertices(name);
    } else if (equalsNoCase(tok, "facet")) {
      if (in_facet) return lineError(name, line, "'facet' inside a facet");
      in_facet = true;
      cursor.skipLine();  // the normal is recomputed downstream when needed
    } else if (equalsNoCase(tok, "outer")) {
      if (!cursor.lineToken(tok) || !equalsNoCase(tok, "loop")) return lineError(name, line, "expected 'outer loop'");
      if (!in_facet || in_loop) return lineError(name, line, "'outer loop' outside a facet");
      in_loop = true;
      polygon.clear();
    } else if (equalsNoCase(tok, "endloop")) {
      if (!in_loop) return lineError(name, line, "'endloop' without 'outer loop'");
      if (polygon.size() < 3) {
        return lineError(name, line, "facet with " + std::to_string(polygon.size()) + " vertices (at least 3 needed)");
      }
      in_loop = false;
      addPolygon(polygon, out, report);
    } else if (equalsNoCase(tok, "endfacet")) {
      if (!in_facet || in_loop) return lineError(name, line, "'endfacet' without a complete facet");
      in_facet = false;
    } else if (equalsNoCase(tok, "solid")) {
      if (in_facet) return lineError(name, line, "'solid' inside a facet");
      in_solid = true;
      cursor.skipLine();  // the solid's name
    } else if (equalsNoCase(tok, "endsolid")) {
      if (in_facet) return lineError(name, line, "'endsolid' inside a facet");
      in_solid = false;
      cursor.skipLine();
    } else {
      return lineError(name, line, "unexpected " + quoted(tok) + " in ascii STL");
    }
  }
  if (in_facet) return lineError(name, cursor.line(), "file ends inside a facet");
  // A missing 'endsolid' is how a file cut between two facets shows.
  if (in_solid) return lineError(name, cursor.line(), "file ends without 'endsolid' (truncated?)");
  return Status::ok();
}

}  // namespace mi::ooc::detail
