// MeshFileWriter: streams vertices and triangles to part files, assembles the output at finish().
#include "mi/ooc/mesh_writer.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <vector>

#include "little_endian.h"
#include "mi/ooc/stale_temporaries.h"

namespace mi::ooc {
namespace {

constexpr size_t kBufferBytes = size_t{1} << 20;

/// Reads a part file back sequentially in blocks of records.
class PartReader {
 public:
  PartReader(const PartReader&) = delete;
  PartReader& operator=(const PartReader&) = delete;
  explicit PartReader(std::string path) : path_(std::move(path)) {}

  Status open() { return File::open(path_, O_RDONLY, file_); }

  /// Calls `visit(records, n)` for consecutive blocks of the `count` records of type T in the file.
  template <class T, class Visit>
  Status forEachBlock(uint64_t count, Visit&& visit) {
    std::vector<T> block(std::max<size_t>(1, kBufferBytes / sizeof(T)));
    while (count > 0) {
      const size_t n = static_cast<size_t>(std::min<uint64_t>(count, block.size()));
      MI_RETURN_IF_ERROR(readExactly(block.data(), n * sizeof(T)));
      MI_RETURN_IF_ERROR(visit(block.data(), n));
      count -= n;
    }
    return Status::ok();
  }

  /// Calls `visit(position, attributes)` for each of the `count` vertex records: a Vec3d
  /// followed by `stride` attribute bytes.
  template <class Visit>
  Status forEachVertex(uint64_t count, uint32_t stride, Visit&& visit) {
    if (stride == 0) return forEach<Vec3d>(count, [&](const Vec3d& p) { return visit(p, nullptr); });
    const size_t record = sizeof(Vec3d) + stride;
    std::vector<uint8_t> block(std::max<size_t>(1, kBufferBytes / record) * record);
    while (count > 0) {
      const size_t n = static_cast<size_t>(std::min<uint64_t>(count, block.size() / record));
      MI_RETURN_IF_ERROR(readExactly(block.data(), n * record));
      for (size_t i = 0; i < n; ++i) {
        Vec3d p;
        std::memcpy(&p, block.data() + i * record, sizeof p);
        MI_RETURN_IF_ERROR(visit(p, block.data() + i * record + sizeof p));
      }
      count -= n;
    }
    return Status::ok();
  }

  /// Calls `visit(record)` for each of the `count` records of type T in the file.
  template <class T, class Visit>
  Status forEach(uint64_t count, Visit&& visit) {
    return forEachBlock<T>(count, [&](const T* records, size_t n) {
      for (size_t i = 0; i < n; ++i) MI_RETURN_IF_ERROR(visit(records[i]));
      return Status::ok();
    });
  }

 private:
  Status readExactly(void* dst, size_t bytes) {
    return file_.read(dst, bytes, "what was written to this temporary part file");
  }

  std::string path_;
  File file_;
};

using detail::storeLittleEndian;

// Room for `bytes` more at the end of `out`, returned for the caller to fill.
char* extend(std::string& out, size_t bytes) {
  const size_t at = out.size();
  out.resize(at + bytes);
  return out.data() + at;
}
void appendLe32(std::string& out, uint32_t v) { storeLittleEndian(extend(out, sizeof v), v); }
void appendFloat(std::string& out, float v) { storeLittleEndian(extend(out, sizeof v), v); }

/// Shortest text that reads back as exactly `v`.
void appendNumber(std::string& out, double v) {
  char text[32];
  const auto result = std::to_chars(text, text + sizeof text, v);
  out.append(text, result.ptr);
}
void appendNumber(std::string& out, uint64_t v) {
  char text[24];
  const auto result = std::to_chars(text, text + sizeof text, v);
  out.append(text, result.ptr);
}

/// One vertex's attributes in a binary little-endian PLY.
void appendAttributesLe(std::string& out, const AttributeLayout& layout, const uint8_t* values) {
  for (const AttributeProperty& prop : layout.properties()) {
    const uint32_t size = attributeTypeSize(prop.type);
    uint8_t bytes[8];
    std::memcpy(bytes, values + prop.offset, size);
    if constexpr (std::endian::native == std::endian::big) std::reverse(bytes, bytes + size);
    out.append(reinterpret_cast<const char*>(bytes), size);
  }
}

/// One vertex's attributes as text: integers exactly, floats as the shortest text that reads
/// back as the stored value.
void appendAttributesText(std::string& out, const AttributeLayout& layout, const uint8_t* values) {
  for (const AttributeProperty& prop : layout.properties()) {
    out += ' ';
    const double v = attributeValue(prop, values);
    if (prop.type == AttributeType::kFloat32) {
      char text[32];
      out.append(text, std::to_chars(text, text + sizeof text, float(v)).ptr);
    } else if (isFloatAttribute(prop.type)) {
      appendNumber(out, v);
    } else {
      char text[24];
      out.append(text, std::to_chars(text, text + sizeof text, int64_t(v)).ptr);
    }
  }
}

/// The colour of an OBJ vertex ("v x y z r g b", components in [0, 1]) when the layout has
/// red, green and blue: integer colours are scaled by their type's maximum.
struct ObjColour {
  int channel[3] = {-1, -1, -1};
  explicit ObjColour(const AttributeLayout& layout) {
    static constexpr const char* kNames[3] = {"red", "green", "blue"};
    for (int c = 0; c < 3; ++c) channel[c] = layout.find(kNames[c]);
    if (channel[0] < 0 || channel[1] < 0 || channel[2] < 0) channel[0] = -1;
  }
  bool present() const { return channel[0] >= 0; }
  void append(std::string& out, const AttributeLayout& layout, const uint8_t* values) const {
    for (int c = 0; c < 3; ++c) {
      const AttributeProperty& prop = layout.properties()[size_t(channel[c])];
      const double scale = prop.type == AttributeType::kUint8    ? 255.0
                           : prop.type == AttributeType::kUint16 ? 65535.0
                                                                 : 1.0;
      out += ' ';
      appendNumber(out, attributeValue(prop, values) / scale);
    }
  }
};

struct StoredTriangle {
  uint32_t v[3];
};

}  // namespace

/// A temporary part file written through a buffer; removed on destruction.
class MeshFileWriter::PartFile {
 public:
  PartFile(const PartFile&) = delete;
  PartFile& operator=(const PartFile&) = delete;
  ~PartFile() {
    file_ = File();
    removePath(path_);
  }

  static Status create(const std::string& path, std::unique_ptr<PartFile>& out) {
    File file;
    MI_RETURN_IF_ERROR(File::open(path, O_WRONLY | O_CREAT | O_TRUNC, file, 0644, path, "create"));
    out.reset(new PartFile(path, std::move(file)));
    return Status::ok();
  }

  const std::string& path() const { return path_; }

  Status append(const void* data, size_t bytes) {
    // A block (MeshFileWriter::addVertices, addTriangles) fills the buffer up to its reserved
    // size and flushes, so the buffer never grows past it.
    const char* p = static_cast<const char*>(data);
    while (buffer_.size() + bytes >= kBufferBytes) {
      const size_t take = kBufferBytes - buffer_.size();
      buffer_.append(p, take);
      p += take;
      bytes -= take;
      MI_RETURN_IF_ERROR(flush());
    }
    buffer_.append(p, bytes);
    return Status::ok();
  }
  Status close() {
    MI_RETURN_IF_ERROR(flush());
    return file_.close();
  }

 private:
  PartFile(std::string path, File file) : path_(std::move(path)), file_(std::move(file)) {
    buffer_.reserve(kBufferBytes + 256);
  }

  Status flush() {
    MI_RETURN_IF_ERROR(file_.write(buffer_.data(), buffer_.size()));
    buffer_.clear();
    return Status::ok();
  }

  std::string path_;
  File file_;
  std::string buffer_;
};

Status outputFormatFromPath(const std::string& path, OutputFormat& out) {
  std::string lower = path;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  auto endsWith = [&](std::string_view suffix) {
    return lower.size() >= suffix.size() && lower.compare(lower.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  if (endsWith(".ply")) {
    out = OutputFormat::kPlyBinary;
  } else if (endsWith(".obj")) {
    out = OutputFormat::kObj;
  } else if (endsWith(".stl")) {
    out = OutputFormat::kStl;
  } else {
    return invalidArgument(path + ": unknown output format (expected .ply, .obj or .stl)");
  }
  return Status::ok();
}

MeshFileWriter::MeshFileWriter(std::string path, OutputFormat format, const CancelToken* cancel)
    : path_(std::move(path)), format_(format), cancel_(cancel) {}

MeshFileWriter::~MeshFileWriter() = default;

Status MeshFileWriter::open(const std::string& path, OutputFormat format, std::unique_ptr<MeshFileWriter>& out,
                            const CancelToken* cancel) {
  std::unique_ptr<MeshFileWriter> writer(new MeshFileWriter(path, format, cancel));
  MI_RETURN_IF_ERROR(OutputFile::open(path, writer->out_, cancel));
  // The parts lie beside the output's temporary, or in the temporary folder when the output
  // is written in place (no folder of its own can be written to, as /dev or a pipe).
  std::string parts = writer->out_->contentPath();
  if (writer->out_->inPlace()) {
    static std::atomic<uint64_t> serial{0};
    const char* env = std::getenv("TMPDIR");
    parts = outputTemporaryPath(std::string(env && *env ? env : "/tmp") + "/mimesh-output-" + std::to_string(serial++),
                                ::getpid());
    removeStaleOutputTemporaries(parts);  // the output's own folder was cleaned by OutputFile::open
  }
  MI_RETURN_IF_ERROR(PartFile::create(parts + kVertexPartSuffix, writer->vertices_));
  MI_RETURN_IF_ERROR(PartFile::create(parts + kTrianglePartSuffix, writer->triangles_));
  out = std::move(writer);
  return Status::ok();
}

Status MeshFileWriter::fail(Status status) {
  error_ = status;
  removeTemporaries();
  out_.reset();
  return status;
}

void MeshFileWriter::removeTemporaries() {
  vertices_.reset();
  triangles_.reset();
}

Status MeshFileWriter::setAttributeLayout(const AttributeLayout& layout) {
  if (!error_.isOk()) return error_;
  if (vertex_count_ > 0 || prepared_) return invalidArgument(path_ + ": setAttributeLayout after the first vertex");
  attributes_ = layout;
  return Status::ok();
}

Status MeshFileWriter::addVertex(const Vec3d& p) {
  if (attributes_.empty()) return addAttributedVertex(p, nullptr);
  const std::vector<uint8_t> zero(attributes_.stride(), 0);
  return addAttributedVertex(p, zero.data());
}

Status MeshFileWriter::addAttributedVertex(const Vec3d& p, const uint8_t* attributes) {
  if (!error_.isOk()) return error_;
  if (prepared_) return invalidArgument(path_ + ": addVertex after finish()");
  if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
    return fail(invalidArgument(path_ + ": vertex " + std::to_string(vertex_count_) + " is not finite"));
  }
  Status status = vertices_->append(&p, sizeof p);
  if (status.isOk() && !attributes_.empty()) status = vertices_->append(attributes, attributes_.stride());
  if (!status.isOk()) return fail(std::move(status));
  ++vertex_count_;
  bounds_.add(p);
  const Vec3d rounded{static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z)};
  max_float_rounding_ = std::max(max_float_rounding_, length(rounded - p));
  return Status::ok();
}

Status MeshFileWriter::addTriangle(uint32_t a, uint32_t b, uint32_t c) {
  if (!error_.isOk()) return error_;
  if (prepared_) return invalidArgument(path_ + ": addTriangle after finish()");
  if (a >= vertex_count_ || b >= vertex_count_ || c >= vertex_count_) {
    return fail(invalidArgument(path_ + ": triangle " + std::to_string(triangle_count_) +
                                " references a vertex not yet added (" + std::to_string(vertex_count_) + " vertices)"));
  }
  const StoredTriangle t{{a, b, c}};
  Status status = triangles_->append(&t, sizeof t);
  if (!status.isOk()) return fail(std::move(status));
  ++triangle_count_;
  return Status::ok();
}

Status MeshFileWriter::addVertices(std::span<const Vec3d> positions, const uint8_t* attributes, size_t stride) {
  if (!error_.isOk()) return error_;
  if (finished_ || (attributes == nullptr) != attributes_.empty() || (attributes && stride != attributes_.stride()))
    return MeshSink::addVertices(positions, attributes, stride);  // the per-vertex calls give the errors and zeros
  for (size_t i = 0; i < positions.size(); ++i) {
    const Vec3d& p = positions[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      return fail(invalidArgument(path_ + ": vertex " + std::to_string(vertex_count_ + i) + " is not finite"));
    bounds_.add(p);
    const Vec3d rounded{static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z)};
    max_float_rounding_ = std::max(max_float_rounding_, length(rounded - p));
  }
  Status status;
  if (!attributes) {
    status = vertices_->append(positions.data(), positions.size_bytes());
  } else {
    // Interleaved a block of records at a time, then appended.
    const size_t record = sizeof(Vec3d) + stride;
    std::vector<char> block;
    for (size_t first = 0; first < positions.size() && status.isOk(); first += 4096) {
      const size_t n = std::min<size_t>(4096, positions.size() - first);
      block.resize(n * record);
      for (size_t i = 0; i < n; ++i) {
        std::memcpy(block.data() + i * record, &positions[first + i], sizeof(Vec3d));
        std::memcpy(block.data() + i * record + sizeof(Vec3d), attributes + (first + i) * stride, stride);
      }
      status = vertices_->append(block.data(), block.size());
    }
  }
  if (!status.isOk()) return fail(std::move(status));
  vertex_count_ += positions.size();
  return Status::ok();
}

Status MeshFileWriter::addTriangles(std::span<const uint32_t> ids) {
  if (!error_.isOk()) return error_;
  if (finished_) return MeshSink::addTriangles(ids);
  const size_t count = ids.size() / 3;
  size_t valid = 0;  // the triangles before the first that references a vertex not yet added
  while (valid < count && ids[3 * valid] < vertex_count_ && ids[3 * valid + 1] < vertex_count_ &&
         ids[3 * valid + 2] < vertex_count_)
    ++valid;
  static_assert(sizeof(StoredTriangle) == 3 * sizeof(uint32_t));
  Status status = triangles_->append(ids.data(), valid * sizeof(StoredTriangle));
  if (!status.isOk()) return fail(std::move(status));
  triangle_count_ += valid;
  if (valid < count) return addTriangle(ids[3 * valid], ids[3 * valid + 1], ids[3 * valid + 2]);  // fails
  return Status::ok();
}

Status MeshFileWriter::finish() {
  MI_RETURN_IF_ERROR(prepare());
  return commit();
}

Status MeshFileWriter::prepare() {
  if (!error_.isOk()) return error_;
  if (prepared_) return invalidArgument(path_ + ": finish() called twice");
  Status status = assemble();
  if (!status.isOk()) return fail(std::move(status));
  prepared_ = true;
  removeTemporaries();
  return Status::ok();
}

Status MeshFileWriter::commit() {
  if (!error_.isOk()) return error_;
  if (!prepared_ || finished_) return invalidArgument(path_ + ": commit() without prepare()");
  Status status = out_->commit();
  if (!status.isOk()) return fail(std::move(status));
  finished_ = true;
  return Status::ok();
}

void MeshFileWriter::removeCommitted() {
  if (finished_) out_->removeCommitted();
}

bool MeshFileWriter::inPlace() const { return out_ && out_->inPlace(); }

const std::string& MeshFileWriter::contentPath() const {
  static const std::string kNone;
  return out_ && !out_->inPlace() ? out_->contentPath() : kNone;
}

uint64_t MeshFileWriter::fileBytes() const { return out_ ? out_->bytesWritten() : 0; }

namespace {

struct Parts {
  PartReader& vertices;
  PartReader& triangles;
  uint64_t vertex_count;
  uint64_t triangle_count;
  const AttributeLayout& attributes;
};

std::string plyHeader(const char* encoding, const char* coordinate_type, const Parts& parts) {
  const char* index_type = parts.vertex_count > uint64_t{std::numeric_limits<int32_t>::max()} ? "uint" : "int";
  std::string h = std::string("ply\nformat ") + encoding + " 1.0\ncomment generated by mimesh\n";
  h += "element vertex " + std::to_string(parts.vertex_count) + "\n";
  for (const char* axis : {"x", "y", "z"}) h += std::string("property ") + coordinate_type + " " + axis + "\n";
  for (const AttributeProperty& prop : parts.attributes.properties())
    h += std::string("property ") + attributeTypeName(prop.type) + " " + prop.name + "\n";
  h += "element face " + std::to_string(parts.triangle_count) + "\n";
  h += std::string("property list uchar ") + index_type + " vertex_indices\nend_header\n";
  return h;
}

// Binary PLY is written a block of records at a time: the bulk of a large output.
Status writePlyBinary(const Parts& parts, bool use_double, std::string& buf, auto&& flush) {
  buf += plyHeader("binary_little_endian", use_double ? "double" : "float", parts);
  const uint32_t stride = parts.attributes.stride();
  if (stride != 0) {
    // Vertices with attributes differ in layout record by record: written one at a time.
    MI_RETURN_IF_ERROR(parts.vertices.forEachVertex(parts.vertex_count, stride, [&](const Vec3d& p, const uint8_t* a) {
      for (int axis = 0; axis < 3; ++axis) {
        if (use_double) {
          storeLittleEndian(extend(buf, 8), p[axis]);
        } else {
          appendFloat(buf, static_cast<float>(p[axis]));
        }
      }
      appendAttributesLe(buf, parts.attributes, a);
      return flush();
    }));
  } else {
    MI_RETURN_IF_ERROR(parts.vertices.forEachBlock<Vec3d>(parts.vertex_count, [&](const Vec3d* p, size_t n) {
      char* out = extend(buf, n * 3 * (use_double ? 8 : 4));
      for (size_t i = 0; i < n; ++i)
        for (int axis = 0; axis < 3; ++axis) {
          if (use_double) {
            storeLittleEndian(out, p[i][axis]);
            out += 8;
          } else {
            storeLittleEndian(out, static_cast<float>(p[i][axis]));
            out += 4;
          }
        }
      return flush();
    }));
  }
  return parts.triangles.forEachBlock<StoredTriangle>(parts.triangle_count, [&](const StoredTriangle* t, size_t n) {
    char* out = extend(buf, n * 13);
    for (size_t i = 0; i < n; ++i, out += 13) {
      out[0] = '\3';
      for (int k = 0; k < 3; ++k) storeLittleEndian(out + 1 + 4 * k, t[i].v[k]);
    }
    return flush();
  });
}

Status writeText(const Parts& parts, bool obj, std::string& buf, auto&& flush) {
  buf += obj ? std::string("# generated by mimesh\n") : plyHeader("ascii", "double", parts);
  const uint32_t stride = parts.attributes.stride();
  const ObjColour colour(parts.attributes);
  MI_RETURN_IF_ERROR(parts.vertices.forEachVertex(parts.vertex_count, stride, [&](const Vec3d& p, const uint8_t* a) {
    if (obj) buf += "v ";
    for (int axis = 0; axis < 3; ++axis) {
      appendNumber(buf, p[axis]);
      if (axis < 2) buf += ' ';
    }
    if (stride && !obj) appendAttributesText(buf, parts.attributes, a);
    if (obj && colour.present()) colour.append(buf, parts.attributes, a);
    buf += '\n';
    return flush();
  }));
  const uint64_t base = obj ? 1 : 0;  // OBJ counts vertices from 1
  return parts.triangles.forEach<StoredTriangle>(parts.triangle_count, [&](const StoredTriangle& t) {
    buf += obj ? "f" : "3";
    for (uint32_t v : t.v) {
      buf += ' ';
      appendNumber(buf, v + base);
    }
    buf += '\n';
    return flush();
  });
}

Status writeStl(const std::string& path, const Parts& parts, std::string& buf, auto&& flush) {
  if (parts.triangle_count > std::numeric_limits<uint32_t>::max()) {
    return invalidArgument(path + ": " + std::to_string(parts.triangle_count) +
                           " triangles exceed the binary STL limit of 2^32-1");
  }
  std::vector<float> corners;
  corners.reserve(3 * parts.vertex_count);
  MI_RETURN_IF_ERROR(
      parts.vertices.forEachVertex(parts.vertex_count, parts.attributes.stride(), [&](const Vec3d& p, const uint8_t*) {
        for (int axis = 0; axis < 3; ++axis) corners.push_back(static_cast<float>(p[axis]));
        return Status::ok();
      }));
  // Must not start with "solid": readers would take the file for ascii STL.
  std::string header = "binary STL generated by mimesh";
  header.resize(80, ' ');
  buf += header;
  appendLe32(buf, static_cast<uint32_t>(parts.triangle_count));
  return parts.triangles.forEach<StoredTriangle>(parts.triangle_count, [&](const StoredTriangle& t) {
    Vec3d p[3];
    for (int k = 0; k < 3; ++k) p[k] = {corners[3 * t.v[k]], corners[3 * t.v[k] + 1], corners[3 * t.v[k] + 2]};
    Vec3d normal = cross(p[1] - p[0], p[2] - p[0]);
    const double len = length(normal);
    normal = len > 0 ? normal * (1.0 / len) : Vec3d{};
    for (int axis = 0; axis < 3; ++axis) appendFloat(buf, static_cast<float>(normal[axis]));
    for (const Vec3d& corner : p) {
      for (int axis = 0; axis < 3; ++axis) appendFloat(buf, static_cast<float>(corner[axis]));
    }
    buf.append(2, '\0');  // attribute byte count
    return flush();
  });
}

}  // namespace

Status MeshFileWriter::assemble() {
  MI_RETURN_IF_ERROR(vertices_->close());
  MI_RETURN_IF_ERROR(triangles_->close());
  PartReader vertex_reader(vertices_->path());
  PartReader triangle_reader(triangles_->path());
  MI_RETURN_IF_ERROR(vertex_reader.open());
  MI_RETURN_IF_ERROR(triangle_reader.open());
  const Parts parts{vertex_reader, triangle_reader, vertex_count_, triangle_count_, attributes_};

  OutputFile* out = out_.get();
  std::string& buf = out->buffer();
  auto flush = [&] {
    MI_RETURN_IF_ERROR(checkCancel(cancel_));
    return out->maybeFlush();
  };
  switch (format_) {
    case OutputFormat::kPlyBinary: {
      const bool use_double = max_float_rounding_ > 1e-7 * bounds_.diagonal();
      MI_RETURN_IF_ERROR(writePlyBinary(parts, use_double, buf, flush));
      break;
    }
    case OutputFormat::kPlyAscii:
      MI_RETURN_IF_ERROR(writeText(parts, /*obj=*/false, buf, flush));
      break;
    case OutputFormat::kObj:
      MI_RETURN_IF_ERROR(writeText(parts, /*obj=*/true, buf, flush));
      break;
    case OutputFormat::kStl:
      MI_RETURN_IF_ERROR(writeStl(path_, parts, buf, flush));
      break;
  }
  return out->close();
}

Status writeMesh(const std::string& path, const IndexedMesh& mesh, OutputFormat format) {
  std::unique_ptr<MeshFileWriter> writer;
  MI_RETURN_IF_ERROR(MeshFileWriter::open(path, format, writer));
  const bool attributed = !mesh.attributes.empty();
  if (attributed) MI_RETURN_IF_ERROR(writer->setAttributeLayout(mesh.attributes.layout));
  for (size_t v = 0; v < mesh.positions.size(); ++v)
    MI_RETURN_IF_ERROR(attributed ? writer->addAttributedVertex(mesh.positions[v], mesh.attributes.vertex(v))
                                  : writer->addVertex(mesh.positions[v]));
  for (const TriangleIndices& t : mesh.triangles) MI_RETURN_IF_ERROR(writer->addTriangle(t[0], t[1], t[2]));
  return writer->finish();
}

}  // namespace mi::ooc
