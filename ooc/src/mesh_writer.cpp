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
#include "mi/parallel.h"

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

  /// Reads `bytes` at `offset`. Unlike the sequential reads, safe from several threads at once.
  Status readAt(uint64_t offset, void* dst, size_t bytes) const {
    return file_.pread(dst, bytes, offset, "what was written to this temporary part file");
  }

  /// Calls `visit(records, n)` for consecutive blocks of the `count` records of `record`
  /// bytes each in the file.
  template <class Visit>
  Status forEachRawBlock(uint64_t count, size_t record, Visit&& visit) {
    std::vector<char> block(std::max<size_t>(1, kBufferBytes / record) * record);
    while (count > 0) {
      const size_t n = static_cast<size_t>(std::min<uint64_t>(count, block.size() / record));
      MI_RETURN_IF_ERROR(readExactly(block.data(), n * record));
      MI_RETURN_IF_ERROR(visit(block.data(), n));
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
  Status readExactly(void* dst, size_t bytes) { return file_.read(dst, bytes, "what was written to this temporary part file"); }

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
      const double scale = prop.type == AttributeType::kUint8 ? 255.0 : prop.type == AttributeType::kUint16 ? 65535.0 : 1.0;
      out += ' ';
      appendNumber(out, attributeValue(prop, values) / scale);
    }
  }
};

struct StoredTriangle {
  uint32_t v[3];
};

// Calls write(offset, bytes, size) for the part-file records of `positions` (and their
// `stride` attribute bytes each, when `attributes` is not null), a block at a time from the
// first record's byte `offset` on: the positions as they are, or interleaved with attributes.
template <class Write>
Status forEachVertexBlock(std::span<const Vec3d> positions, const uint8_t* attributes, size_t stride, Write&& write) {
  if (!attributes) return write(0, positions.data(), positions.size_bytes());
  const size_t record = sizeof(Vec3d) + stride;
  std::vector<char> block;
  for (size_t first = 0; first < positions.size(); first += 4096) {
    const size_t n = std::min<size_t>(4096, positions.size() - first);
    block.resize(n * record);
    for (size_t i = 0; i < n; ++i) {
      std::memcpy(block.data() + i * record, &positions[first + i], sizeof(Vec3d));
      std::memcpy(block.data() + i * record + sizeof(Vec3d), attributes + (first + i) * stride, stride);
    }
    MI_RETURN_IF_ERROR(write(first * record, block.data(), block.size()));
  }
  return Status::ok();
}

}  // namespace

/// A temporary part file written through a buffer; removed on destruction.
class MeshFileWriter::PartFile {
 public:
  PartFile(const PartFile&) = delete;
  PartFile& operator=(const PartFile&) = delete;
  ~PartFile() {
    file_ = File();
    ::unlink(path_.c_str());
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
  /// Writes `bytes` at `offset`, past what was appended; thread-safe (pwrite).
  Status writeAt(uint64_t offset, const void* data, size_t bytes) const { return file_.pwrite(data, bytes, offset); }
  /// The next `bytes` were written by writeAt: appends continue after them.
  Status skip(uint64_t bytes) {
    MI_RETURN_IF_ERROR(flush());
    end_ += bytes;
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
    // Positional, so that the blocks placed past the end (writeAt) need no seek.
    MI_RETURN_IF_ERROR(file_.pwrite(buffer_.data(), buffer_.size(), end_));
    end_ += buffer_.size();
    buffer_.clear();
    return Status::ok();
  }

  std::string path_;
  File file_;
  std::string buffer_;
  uint64_t end_ = 0;  // bytes in the file (appended and flushed, or skipped)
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
                                " references a vertex not yet added (" + std::to_string(vertex_count_) +
                                " vertices)"));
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
  // Interleaved with their attributes a block of records at a time, then appended.
  Status status = forEachVertexBlock(positions, attributes, stride, [&](uint64_t, const void* data, size_t bytes) {
    return vertices_->append(data, bytes);
  });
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

Status MeshFileWriter::placeVertices(uint64_t first, std::span<const Vec3d> positions, const uint8_t* attributes,
                                     size_t stride) {
  if (positions.empty()) return Status::ok();
  if ((attributes == nullptr) != attributes_.empty() || (attributes && stride != attributes_.stride()))
    return invalidArgument(path_ + ": placed vertices without the attribute layout");
  Aabb bounds;
  double rounding = 0;
  for (size_t i = 0; i < positions.size(); ++i) {
    const Vec3d& p = positions[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      return invalidArgument(path_ + ": vertex " + std::to_string(first + i) + " is not finite");
    bounds.add(p);
    const Vec3d rounded{static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z)};
    rounding = std::max(rounding, length(rounded - p));
  }
  const uint64_t at = first * (sizeof(Vec3d) + stride);
  MI_RETURN_IF_ERROR(forEachVertexBlock(positions, attributes, stride, [&](uint64_t offset, const void* data, size_t bytes) {
    return vertices_->writeAt(at + offset, data, bytes);
  }));
  std::lock_guard lock(placed_mutex_);  // a box and a maximum: the same whatever the order
  bounds_.add(bounds);
  max_float_rounding_ = std::max(max_float_rounding_, rounding);
  return Status::ok();
}

Status MeshFileWriter::placeTriangles(uint64_t first, std::span<const uint32_t> ids) {
  return triangles_->writeAt(first * sizeof(StoredTriangle), ids.data(), ids.size_bytes());
}

Status MeshFileWriter::addPlaced(uint64_t vertices, uint64_t triangles, Status placed) {
  if (!error_.isOk()) return error_;
  if (prepared_) return invalidArgument(path_ + ": addPlaced after finish()");
  if (!placed.isOk()) return fail(std::move(placed));
  Status status = vertices_->skip(vertices * (sizeof(Vec3d) + attributes_.stride()));
  if (status.isOk()) status = triangles_->skip(triangles * sizeof(StoredTriangle));
  if (!status.isOk()) return fail(std::move(status));
  vertex_count_ += vertices;
  triangle_count_ += triangles;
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

// The records of a binary PLY: its vertices (coordinates as floats or doubles, then the
// attributes) and faces, converted from the part files' records a block at a time.
struct PlyBinaryRecords {
  const AttributeLayout& layout;
  bool use_double;
  size_t coordinate_bytes = use_double ? 8 : 4;
  size_t vertex_in = sizeof(Vec3d) + layout.stride();
  size_t vertex_out = 3 * coordinate_bytes + [this] {
    size_t bytes = 0;
    for (const AttributeProperty& prop : layout.properties()) bytes += attributeTypeSize(prop.type);
    return bytes;
  }();
  static constexpr size_t kFaceIn = sizeof(StoredTriangle), kFaceOut = 13;

  void vertices(const char* in, char* to, size_t n) const {
    for (size_t i = 0; i < n; ++i, in += vertex_in) {
      Vec3d p;
      std::memcpy(&p, in, sizeof p);
      for (int axis = 0; axis < 3; ++axis, to += coordinate_bytes) {
        if (use_double) storeLittleEndian(to, p[axis]);
        else storeLittleEndian(to, static_cast<float>(p[axis]));
      }
      const uint8_t* values = reinterpret_cast<const uint8_t*>(in + sizeof p);
      for (const AttributeProperty& prop : layout.properties()) {
        const uint32_t size = attributeTypeSize(prop.type);
        std::memcpy(to, values + prop.offset, size);
        if constexpr (std::endian::native == std::endian::big) std::reverse(to, to + size);
        to += size;
      }
    }
  }
  static void faces(const char* in, char* to, size_t n) {
    for (size_t i = 0; i < n; ++i, to += kFaceOut, in += kFaceIn) {
      StoredTriangle t;
      std::memcpy(&t, in, sizeof t);
      to[0] = '\3';
      for (int k = 0; k < 3; ++k) storeLittleEndian(to + 1 + 4 * k, t.v[k]);
    }
  }
};

// Binary PLY through the output's buffer (a stream: standard output, a FIFO, a device).
Status writePlyBinary(const Parts& parts, bool use_double, std::string& buf, auto&& flush) {
  buf += plyHeader("binary_little_endian", use_double ? "double" : "float", parts);
  const PlyBinaryRecords records{parts.attributes, use_double};
  MI_RETURN_IF_ERROR(parts.vertices.forEachRawBlock(parts.vertex_count, records.vertex_in, [&](const char* in, size_t n) {
    records.vertices(in, extend(buf, n * records.vertex_out), n);
    return flush();
  }));
  return parts.triangles.forEachRawBlock(parts.triangle_count, records.kFaceIn, [&](const char* in, size_t n) {
    records.faces(in, extend(buf, n * records.kFaceOut), n);
    return flush();
  });
}

// Converts the `count` records of `in_record` bytes of `part` into records of `out_record`
// bytes at `at` in `out`, a block at a time, blocks in parallel: convert(in, out, n) turns n
// records. The error reported is the first failing block's.
template <class Convert>
Status convertBlocks(const PartReader& part, uint64_t count, size_t in_record, size_t out_record, uint64_t at,
                     const OutputFile& out, const CancelToken* cancel, Convert&& convert) {
  // Two buffers per thread, each of half the stream writer's block.
  const uint64_t block = std::max<uint64_t>(1, kBufferBytes / 2 / std::max(in_record, out_record));
  struct Scratch {
    std::vector<char> in, out;
    uint64_t failed_block = UINT64_MAX;
    Status status;
  };
  PerThread<Scratch> scratch;
  const uint64_t blocks = (count + block - 1) / block;
  MI_RETURN_IF_ERROR(forEachRange(0, blocks, 1, cancel, [&](size_t lo, size_t hi) {
    Scratch& s = scratch.local();
    for (uint64_t b = lo; b < hi && s.failed_block == UINT64_MAX; ++b) {
      const uint64_t first = b * block;
      const size_t n = size_t(std::min(block, count - first));
      s.in.resize(n * in_record);
      s.out.resize(n * out_record);
      Status status = part.readAt(first * in_record, s.in.data(), s.in.size());
      if (status.isOk()) {
        convert(s.in.data(), s.out.data(), n);
        status = out.writeAt(at + first * out_record, s.out.data(), s.out.size());
      }
      if (!status.isOk()) {
        s.failed_block = b;
        s.status = std::move(status);
      }
    }
  }));
  const Scratch* failed = nullptr;
  for (const Scratch& s : scratch)
    if (s.failed_block != UINT64_MAX && (!failed || s.failed_block < failed->failed_block)) failed = &s;
  return failed ? failed->status : Status::ok();
}

// Binary PLY into a seekable output: the header fixes where every record goes, so the records
// are converted and written a block at a time by all threads, each block at its place (the
// bulk of a large output: the same bytes as writePlyBinary, in parallel).
Status writePlyBinaryAt(const Parts& parts, bool use_double, OutputFile& out, const CancelToken* cancel) {
  MI_RETURN_IF_ERROR(out.append(plyHeader("binary_little_endian", use_double ? "double" : "float", parts)));
  const PlyBinaryRecords records{parts.attributes, use_double};
  uint64_t vertex_at = 0, face_at = 0;
  MI_RETURN_IF_ERROR(out.reserve(parts.vertex_count * records.vertex_out, vertex_at));
  MI_RETURN_IF_ERROR(out.reserve(parts.triangle_count * records.kFaceOut, face_at));
  MI_RETURN_IF_ERROR(convertBlocks(parts.vertices, parts.vertex_count, records.vertex_in, records.vertex_out, vertex_at,
                                   out, cancel, [&](const char* in, char* to, size_t n) { records.vertices(in, to, n); }));
  return convertBlocks(parts.triangles, parts.triangle_count, records.kFaceIn, records.kFaceOut, face_at, out, cancel,
                       PlyBinaryRecords::faces);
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
  MI_RETURN_IF_ERROR(parts.vertices.forEachVertex(parts.vertex_count, parts.attributes.stride(),
                                                  [&](const Vec3d& p, const uint8_t*) {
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
      if (out->seekable()) MI_RETURN_IF_ERROR(writePlyBinaryAt(parts, use_double, *out, cancel_));
      else MI_RETURN_IF_ERROR(writePlyBinary(parts, use_double, buf, flush));
      break;
    }
    case OutputFormat::kPlyAscii: MI_RETURN_IF_ERROR(writeText(parts, /*obj=*/false, buf, flush)); break;
    case OutputFormat::kObj: MI_RETURN_IF_ERROR(writeText(parts, /*obj=*/true, buf, flush)); break;
    case OutputFormat::kStl: MI_RETURN_IF_ERROR(writeStl(path_, parts, buf, flush)); break;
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
