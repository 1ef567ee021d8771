// PLY reader: ascii, binary_little_endian and binary_big_endian bodies, any scalar types.
// Reference: Greg Turk, "The PLY Polygon File Format" (1994).
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "little_endian.h"
#include "mi/ooc/mesh_reader.h"
#include "ply_header.h"
#include "reader_detail.h"

namespace mi::ooc::detail {
namespace {

// A T stored at `p` in the file's byte order (`swap`: not the host's).
template <class T>
T loadRaw(const unsigned char* p, bool swap) {
  typename UnsignedOfSize<sizeof(T)>::type bits;
  std::memcpy(&bits, p, sizeof bits);
  if (swap) bits = byteSwapped(bits);
  return std::bit_cast<T>(bits);
}

/// One scalar of type `t` converted to `Out`. Integers are only requested for integer types
/// (the header checks reject float list counts and indices), so no float-to-int conversion.
template <class Out>
Out loadAs(const unsigned char* p, PlyType t, bool swap) {
  switch (t) {
    case PlyType::kInt8:
      return static_cast<Out>(loadRaw<int8_t>(p, swap));
    case PlyType::kUint8:
      return static_cast<Out>(loadRaw<uint8_t>(p, swap));
    case PlyType::kInt16:
      return static_cast<Out>(loadRaw<int16_t>(p, swap));
    case PlyType::kUint16:
      return static_cast<Out>(loadRaw<uint16_t>(p, swap));
    case PlyType::kInt32:
      return static_cast<Out>(loadRaw<int32_t>(p, swap));
    case PlyType::kUint32:
      return static_cast<Out>(loadRaw<uint32_t>(p, swap));
    case PlyType::kFloat32:
      MI_ASSERT(std::is_floating_point_v<Out>);
      if constexpr (std::is_floating_point_v<Out>) return static_cast<Out>(loadRaw<float>(p, swap));
      break;
    case PlyType::kFloat64:
      MI_ASSERT(std::is_floating_point_v<Out>);
      if constexpr (std::is_floating_point_v<Out>) return static_cast<Out>(loadRaw<double>(p, swap));
      break;
  }
  return 0;
}

/// Binary body values. Reads return false at the end of the data; fail() then explains.
class BinarySource {
 public:
  static constexpr bool kAscii = false;

  BinarySource(std::string_view name, std::string_view bytes, size_t offset, bool swap)
      : name_(name),
        data_(reinterpret_cast<const unsigned char*>(bytes.data())),
        size_(bytes.size()),
        pos_(offset),
        last_(offset),
        swap_(swap),
        passed_(bytes) {}

  bool readCoordinate(PlyType t, double& value) {
    if (!take(plyTypeSize(t))) return false;
    value = loadAs<double>(data_ + last_, t, swap_);
    return true;
  }
  bool readInteger(PlyType t, int64_t& value) {
    if (!take(plyTypeSize(t))) return false;
    value = loadAs<int64_t>(data_ + last_, t, swap_);
    return true;
  }
  /// One attribute value, stored in native byte order.
  bool readAttribute(const AttributeProperty& prop, uint8_t* vertex) {
    const size_t size = plyTypeSize(PlyType(prop.type));
    if (!take(size)) return false;
    std::memcpy(vertex + prop.offset, data_ + last_, size);
    if (swap_) std::reverse(vertex + prop.offset, vertex + prop.offset + size);
    return true;
  }
  bool skip(PlyType t, uint64_t n) {
    const size_t size = plyTypeSize(t);
    if (n > (size_ - pos_) / size) return take(size_ - pos_ + 1);
    return take(static_cast<size_t>(n) * size);
  }
  size_t remaining() const { return size_ - pos_; }
  size_t position() const { return pos_; }
  /// An error at the last value read, or at the end when a read ran out of data.
  Status fail(std::string_view what) const { return byteError(name_, last_, what); }
  Status failTruncated(std::string_view element) const {
    return byteError(name_, size_, "file ends inside element '" + std::string(element) + "'");
  }
  Status failAt(size_t offset, std::string_view what) const { return byteError(name_, offset, what); }

 private:
  bool take(size_t n) {
    if (n > size_ - pos_) return false;
    last_ = pos_;
    pos_ += n;
    passed_.reached(reinterpret_cast<const char*>(data_ + pos_));
    return true;
  }

  std::string_view name_;
  const unsigned char* data_;
  size_t size_;
  size_t pos_;
  size_t last_;
  bool swap_;
  PassedPages passed_;
};

/// Ascii body values: one whitespace-separated token each, lines counted for messages.
class AsciiSource {
 public:
  static constexpr bool kAscii = true;

  AsciiSource(std::string_view name, std::string_view bytes, size_t offset, uint64_t first_line)
      : name_(name), cursor_(bytes.substr(offset), /*hash_comments=*/false), first_line_(first_line) {}

  bool readCoordinate(PlyType type, double& value) {
    if (!next()) return false;
    if (parseDouble(token_, value)) return fitsFloat(type == PlyType::kFloat32, value);
    bad_ = true;
    return false;
  }
  bool readInteger(PlyType, int64_t& value) {
    if (!next()) return false;
    if (parseInt64(token_, value)) return true;
    bad_ = true;
    return false;
  }
  /// One attribute value: integers parsed exactly (and clamped to their type), floats rounded.
  bool readAttribute(const AttributeProperty& prop, uint8_t* vertex) {
    if (!next()) return false;
    int64_t integer = 0;
    double value = 0;
    if (!isFloatAttribute(prop.type) && parseInt64(token_, integer)) value = double(integer);
    else if (!parseDouble(token_, value)) {
      bad_ = true;
      return false;
    }
    if (!fitsFloat(prop.type == AttributeType::kFloat32, value)) return false;
    storeAttributeValue(prop, value, vertex);
    return true;
  }
  bool skip(PlyType, uint64_t n) {
    for (uint64_t i = 0; i < n; ++i) {
      if (!next()) return false;
    }
    return true;
  }
  size_t remaining() const { return cursor_.remaining(); }
  size_t position() const { return cursor_.offset(); }
  Status fail(std::string_view what) const { return lineError(name_, line(), what); }
  Status failTruncated(std::string_view element) const {
    if (overflow_) {
      return fail("number " + quoted(token_) + " in element '" + std::string(element) +
                  "' overflows its float property (at most 3.4e38)");
    }
    if (bad_) {
      return fail("malformed number " + quoted(token_) + " in element '" + std::string(element) + "'");
    }
    return fail("file ends inside element '" + std::string(element) + "'");
  }
  Status failAt(size_t, std::string_view what) const { return fail(what); }

 private:
  bool next() { return cursor_.nextToken(token_); }
  uint64_t line() const { return first_line_ + cursor_.line() - 1; }
  // A finite number beyond the float range would be stored as an infinity (1e39 in a float
  // property): refused like a malformed number, naming its line.
  bool fitsFloat(bool is_float, double value) {
    if (!is_float || !std::isfinite(value) || std::fabs(value) <= double(std::numeric_limits<float>::max()))
      return true;
    overflow_ = true;
    return false;
  }

  std::string_view name_;
  TextCursor cursor_;
  uint64_t first_line_;
  std::string_view token_;
  bool bad_ = false;
  bool overflow_ = false;
};

/// The fewest body bytes one item of `element` occupies (0 for an element without
/// properties); with `valid_faces`, assuming its index list holds a triangle at least.
/// Without that assumption it bounds any file, so lying counts are rejected before anything
/// is allocated while short faces still get their own message.
uint64_t minItemBytes(const PlyElement& element, bool ascii, bool valid_faces) {
  uint64_t bytes = 0;
  for (const PlyProperty& prop : element.props) {
    const uint64_t values = valid_faces && prop.role == Role::kIndices ? 3 : 0;
    if (ascii) {
      bytes += 2 * (1 + (prop.is_list ? values : 0));
    } else if (prop.is_list) {
      bytes += plyTypeSize(prop.count_type) + values * plyTypeSize(prop.type);
    } else {
      bytes += plyTypeSize(prop.type);
    }
  }
  return bytes;
}

template <class Source>
Status parseElement(const PlyElement& element, uint64_t vertex_count, Source& src, std::vector<uint32_t>& polygon,
                    IndexedMesh& out, ReadReport& report) {
  const bool is_vertex =
      std::any_of(element.props.begin(), element.props.end(), [](const PlyProperty& p) { return p.role == Role::kX; });
  const bool is_face = std::any_of(element.props.begin(), element.props.end(),
                                   [](const PlyProperty& p) { return p.role == Role::kIndices; });
  if (is_vertex) out.positions.reserve(element.count);
  const uint32_t stride = is_vertex ? out.attributes.layout.stride() : 0;
  if (stride) out.attributes.values.reserve(element.count * stride);
  if (is_face) {
    const uint64_t plausible = src.remaining() / minItemBytes(element, Source::kAscii, /*valid_faces=*/true);
    out.triangles.reserve(out.triangles.size() + std::min(element.count, plausible));
  }
  for (uint64_t item = 0; item < element.count; ++item) {
    const size_t item_start = src.position();
    Vec3d p;
    if (stride) out.attributes.values.resize(out.attributes.values.size() + stride);
    uint8_t* values = stride ? out.attributes.values.data() + out.attributes.values.size() - stride : nullptr;
    size_t attribute = 0;  // the next attribute property of the vertex element
    for (const PlyProperty& prop : element.props) {
      if (!prop.is_list) {
        if (prop.role == Role::kAttribute) {
          if (!src.readAttribute(out.attributes.layout.properties()[attribute++], values))
            return src.failTruncated(element.name);
        } else if (prop.role == Role::kSkip) {
          if (!src.skip(prop.type, 1)) return src.failTruncated(element.name);
        } else {
          double value;
          if (!src.readCoordinate(prop.type, value)) return src.failTruncated(element.name);
          p[static_cast<int>(prop.role) - static_cast<int>(Role::kX)] = value;
        }
        continue;
      }
      int64_t n = 0;
      if (!src.readInteger(prop.count_type, n)) return src.failTruncated(element.name);
      if (n < 0) return src.fail("negative list length " + std::to_string(n));
      if (prop.role != Role::kIndices) {
        if (!src.skip(prop.type, static_cast<uint64_t>(n))) return src.failTruncated(element.name);
        continue;
      }
      if (n < 3) return src.fail("face with " + std::to_string(n) + " vertices (at least 3 needed)");
      if (static_cast<uint64_t>(n) > src.remaining()) return src.failTruncated(element.name);
      polygon.clear();
      for (int64_t k = 0; k < n; ++k) {
        int64_t index = 0;
        if (!src.readInteger(prop.type, index)) return src.failTruncated(element.name);
        if (index < 0 || static_cast<uint64_t>(index) >= vertex_count) {
          return src.fail("face index " + std::to_string(index) + " out of range (" + std::to_string(vertex_count) +
                          " vertices)");
        }
        polygon.push_back(static_cast<uint32_t>(index));
      }
      addPolygon(polygon, out, report);
    }
    if (is_vertex) {
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
        return src.failAt(item_start, "non-finite coordinate in vertex " + std::to_string(item));
      }
      out.positions.push_back(p);
    }
  }
  return Status::ok();
}

template <class Source>
Status parseBody(std::string_view name, const PlyHeader& header, uint64_t vertex_count, bool ascii, Source& src,
                 IndexedMesh& out, ReadReport& report) {
  std::vector<uint32_t> polygon;
  for (const PlyElement& element : header.elements) {
    if (element.count == 0) continue;
    if (element.props.empty()) continue;  // occupies no bytes, whatever its count
    const uint64_t min_bytes = minItemBytes(element, ascii, /*valid_faces=*/false);
    const uint64_t available = src.remaining() + (ascii ? 1 : 0);  // the last ascii token needs no separator
    if (element.count > available / min_bytes) {
      return src.failAt(src.position(), "element '" + element.name + "' declares " + std::to_string(element.count) +
                                            " items (header line " + std::to_string(element.line) + ") but only " +
                                            std::to_string(src.remaining()) + " bytes remain");
    }
    MI_RETURN_IF_ERROR(parseElement(element, vertex_count, src, polygon, out, report));
  }
  if (!ascii && src.remaining() > 0) {
    report.warnings.push_back(std::string(name) + ": " + std::to_string(src.remaining()) +
                              " bytes after the last PLY element ignored");
  }
  return Status::ok();
}

}  // namespace

Status parsePly(std::string_view name, std::string_view bytes, IndexedMesh& out, ReadReport& report) {
  report.format = MeshFormat::kPly;
  PlyHeader header;
  MI_RETURN_IF_ERROR(parseHeader(name, bytes, header));
  report.variant = header.format;
  uint64_t vertex_count = 0;
  MI_RETURN_IF_ERROR(assignRoles(name, header, vertex_count, out.attributes.layout));
  for (const PlyElement& element : header.elements)
    if (std::any_of(element.props.begin(), element.props.end(),
                    [](const PlyProperty& p) { return p.role == Role::kIndices; }))
      report.declared_triangles += element.count;
  report.declared_vertices = vertex_count;
  report.declared_mesh_bytes = report.declared_triangles * sizeof(TriangleIndices) +
                               vertex_count * (sizeof(Vec3d) + out.attributes.layout.stride());
  if (header.format == "ascii") {
    AsciiSource src(name, bytes, header.body_offset, header.body_line);
    return parseBody(name, header, vertex_count, true, src, out, report);
  }
  const bool file_big_endian = header.format == "binary_big_endian";
  const bool swap = file_big_endian != (std::endian::native == std::endian::big);
  BinarySource src(name, bytes, header.body_offset, swap);
  return parseBody(name, header, vertex_count, false, src, out, report);
}

}  // namespace mi::ooc::detail
