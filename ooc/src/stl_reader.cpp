// STL reader: ascii and binary triangle soups, welded into an indexed mesh.
#include <bit>
#include <cmath>
#include <cstring>
#include <string>
#include <unordered_map>
#include <vector>

#include "mi/ooc/mesh_reader.h"
#include "reader_detail.h"
#include "stl_layout.h"

namespace mi::ooc::detail {
namespace {

/// Gives equal float32 corners the same index. -0 and +0 are merged because they are the
/// same point (and every STL tool treats them so).
class CornerWelder {
 public:
  CornerWelder(IndexedMesh& out, size_t expected_vertices) : out_(out) { index_.reserve(expected_vertices); }

  /// False when the mesh would need more vertices than uint32 indices address.
  bool add(const float (&p)[3], uint32_t& index) {
    const Key key{bits(p[0]), bits(p[1]), bits(p[2])};
    const auto [it, inserted] = index_.try_emplace(key, static_cast<uint32_t>(out_.positions.size()));
    if (inserted) {
      if (out_.positions.size() == kMaxVertices) return false;
      out_.positions.push_back({p[0], p[1], p[2]});
    }
    index = it->second;
    return true;
  }

 private:
  struct Key {
    uint32_t x, y, z;
    bool operator==(const Key&) const = default;
  };
  struct KeyHash {
    size_t operator()(const Key& k) const {
      uint64_t h = (uint64_t{k.x} << 32 | k.y) * 0x9e3779b97f4a7c15ull;
      h ^= (h >> 29) + uint64_t{k.z} * 0xbf58476d1ce4e5b9ull;
      return static_cast<size_t>(h ^ (h >> 32));
    }
  };
  static uint32_t bits(float v) { return std::bit_cast<uint32_t>(v == 0.0f ? 0.0f : v); }

  IndexedMesh& out_;
  std::unordered_map<Key, uint32_t, KeyHash> index_;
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
    return byteError(name, stl::kCountOffset, "binary STL declares " + std::to_string(count) + " triangles (" +
                                   std::to_string(needed) + " bytes) but the file has " +
                                   std::to_string(bytes.size()) + " bytes");
  }
  out.triangles.reserve(count);
  CornerWelder welder(out, count / 2);
  for (uint64_t t = 0; t < count; ++t) {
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
