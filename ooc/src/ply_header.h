// The PLY header, parsed once for both PLY readers: the in-RAM reader (ply_reader.cpp) and the
// mapped reader (mapped_mesh.cpp), so a malformed header gets the same message, naming its line,
// whichever reads the file. Reference: Greg Turk, "The PLY Polygon File Format" (1994).
// Internal to mi_ooc (not installed).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "mi/status.h"
#include "mi/vertex_attributes.h"

namespace mi::ooc::detail {

enum class PlyType : uint8_t { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

/// Bytes of one binary value of type `t`.
size_t plyTypeSize(PlyType t);
inline bool isFloatType(PlyType t) { return t == PlyType::kFloat32 || t == PlyType::kFloat64; }
inline bool isSignedType(PlyType t) {
  return t == PlyType::kInt8 || t == PlyType::kInt16 || t == PlyType::kInt32 || isFloatType(t);
}

/// What the reader does with a property: keep a coordinate, keep face indices, keep a vertex
/// attribute (vertex_attributes.h), or skip it.
enum class Role : uint8_t { kSkip, kX, kY, kZ, kIndices, kAttribute };

// PlyType and AttributeType list the same types in the same order.
inline AttributeType attributeType(PlyType t) { return static_cast<AttributeType>(t); }

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::kFloat32;  ///< the value type; for lists, the element type
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;
  Role role = Role::kSkip;
};

struct PlyElement {
  std::string name;
  uint64_t count = 0;
  uint64_t line = 0;  ///< header line declaring it, for messages about the count
  std::vector<PlyProperty> props;
};

struct PlyHeader {
  std::string format;
  std::vector<PlyElement> elements;
  size_t body_offset = 0;
  uint64_t body_line = 0;
};

/// Parses the header of the PLY file whose bytes start `bytes` (the caller checked the "ply"
/// magic). kParseError naming `name` and the header line for a malformed header, a header with
/// no end_header, or an unknown format, keyword or type.
Status parseHeader(std::string_view name, std::string_view bytes, PlyHeader& header);

/// Marks the coordinate, index and attribute properties (every other scalar vertex property is
/// an attribute, added to `attributes` in file order); fails when the mesh cannot be found.
/// The first "vertex" element's x, y, z and the "face" element's vertex_indices (or
/// vertex_index) list get their Role; kParseError naming the line when one is missing, when the
/// indices are not integers, or when there are more than 2^32 - 1 vertices.
Status assignRoles(std::string_view name, PlyHeader& header, uint64_t& vertex_count, AttributeLayout& attributes);

}  // namespace mi::ooc::detail
