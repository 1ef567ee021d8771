#include "mi/ooc/mapped_mesh.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <string_view>
#include <vector>

#include "little_endian.h"
#include "mi/face_batch.h"
#include "mi/ooc/mesh_reader.h"
#include "mi/parallel.h"
#include "ply_header.h"
#include "reader_detail.h"
#include "stl_layout.h"

namespace mi::ooc {

namespace {

// The most one read fault on a file mapping maps at once: a whole large folio of the page
// cache (ext4 and xfs use them since Linux 6.x), at most a PMD of 2 MiB; the older fault-around
// window is 64 KiB. Measured here: with 64 KiB windows a 10M-face STL left 35 MiB mapped.
constexpr size_t kFaultAroundBytes = size_t(2) << 20;
// The PLY header is looked for in the first MiB only: a file whose header does not end there
// is left to the in-RAM reader, whose parser is the same, so it gets the same message without
// the mapped reader touching every page of a huge file.
constexpr size_t kMaxHeaderBytes = size_t(1) << 20;

float loadFloat(const char* p) { return detail::loadLittleEndian<float>(p); }

// A little-endian integer of 1, 2 or 4 bytes, sign-extended when `is_signed`.
int64_t loadInteger(const char* p, int bytes, bool is_signed) {
  const uint32_t u = bytes == 4   ? detail::loadLittleEndian<uint32_t>(p)
                     : bytes == 2 ? detail::loadLittleEndian<uint16_t>(p)
                                  : uint8_t(*p);
  if (!is_signed) return int64_t(u);
  const int shift = 64 - 8 * bytes;
  return int64_t(uint64_t(u) << shift) >> shift;
}

// Byte offset, within a binary STL triangle's nine corner floats at `corners`, of the first
// that is not finite.
size_t firstNonFinite(const char* corners) {
  size_t k = 0;
  while (k < 8 && std::isfinite(loadFloat(corners + 4 * k))) ++k;
  return 4 * k;
}

// Per-thread partial bounds of a bounds pass.
struct PartialBounds {
  float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  double dlo[3] = {INFINITY, INFINITY, INFINITY}, dhi[3] = {-INFINITY, -INFINITY, -INFINITY};
  size_t bad = SIZE_MAX;  // first item with a non-finite coordinate
};

}  // namespace

Status MappedMesh::open(const std::string& path, std::unique_ptr<MappedMesh>& out) {
  File file;
  MI_RETURN_IF_ERROR(openRegularInput(path, file));
  return open(file.fd(), path, out);
}

Status MappedMesh::open(int fd, const std::string& name, std::unique_ptr<MappedMesh>& out) {
  std::unique_ptr<MappedMesh> m(new MappedMesh());
  m->path_ = name;
  // A descriptor of its own for readVertices (the caller closes `fd`).
  const int own = ::fcntl(fd, F_DUPFD_CLOEXEC, 0);
  if (own < 0) return fileError(name, "duplicating its descriptor", errno);
  m->file_ = File(own, name);
  uint64_t size = 0;
  MI_RETURN_IF_ERROR(m->file_.size(size));
  if (size < detail::stl::kHeaderBytes) return {StatusCode::kUnsupported, name + ": too small to map"};
  MI_RETURN_IF_ERROR(MappedRegion::map(m->file_, size_t(size), /*shared=*/true, m->region_));
  const char* data = m->region_.data();
  const bool is_ply = std::memcmp(data, "ply", 3) == 0 && (data[3] == '\n' || data[3] == '\r');
  MI_RETURN_IF_ERROR(is_ply ? m->parsePly(name) : m->parseStl(name));
  m->region_.advise(m->face_offset_, m->face_offset_ + m->face_count_ * m->face_stride_, Access::kSequential);
  out = std::move(m);
  return Status::ok();
}

MappedMesh::~MappedMesh() = default;

Status MappedMesh::parsePly(const std::string& path) {
  is_ply_ = true;
  const std::string_view head(region_.data(), std::min(region_.size(), kMaxHeaderBytes));
  auto unsupported = [&](const std::string& why) { return Status(StatusCode::kUnsupported, path + ": " + why); };
  if (head.find("end_header") == std::string_view::npos)
    return unsupported("PLY header longer than the mapped reader reads");
  detail::PlyHeader header;
  MI_RETURN_IF_ERROR(detail::parseHeader(path, head, header));
  uint64_t vertex_count = 0;
  MI_RETURN_IF_ERROR(detail::assignRoles(path, header, vertex_count, file_attributes_.layout));
  if (header.format != "binary_little_endian") return unsupported("not binary little-endian PLY");

  uint64_t offset = header.body_offset;
  bool have_vertex = false, have_face = false;
  for (const detail::PlyElement& e : header.elements) {
    uint64_t stride = 0;
    int coord_bytes[3] = {0, 0, 0};
    bool has_indices = false;
    for (const detail::PlyProperty& prop : e.props) {
      const uint64_t bytes = detail::plyTypeSize(prop.type);
      if (prop.role == detail::Role::kIndices) {
        if (has_indices) return unsupported("element " + e.name + " has two index lists");
        has_indices = true;
        list_offset_ = stride;
        count_bytes_ = int(detail::plyTypeSize(prop.count_type));
        count_signed_ = detail::isSignedType(prop.count_type);
        index_bytes_ = int(bytes);
        index_signed_ = detail::isSignedType(prop.type);
        if (count_bytes_ > 4 || index_bytes_ > 4) return unsupported("64-bit face list types");
        stride += uint64_t(count_bytes_) + 3 * bytes;  // triangles only; checked through the file size below
        continue;
      }
      if (prop.is_list) return unsupported("element " + e.name + " has a list property");
      if (prop.role == detail::Role::kAttribute) {
        file_offset_.push_back(uint32_t(stride));
      } else if (prop.role != detail::Role::kSkip) {
        const int axis = int(prop.role) - int(detail::Role::kX);
        coord_offset_[axis] = int(stride);
        coord_bytes[axis] = prop.type == detail::PlyType::kFloat32 ? 4 : prop.type == detail::PlyType::kFloat64 ? 8 : 0;
      }
      stride += bytes;
    }
    if (coord_bytes[0] != 0 || coord_bytes[1] != 0 || coord_bytes[2] != 0 || e.name == "vertex") {
      if (have_vertex || e.name != "vertex") return unsupported("a second vertex element");
      for (int a = 0; a < 3; ++a)
        if (coord_bytes[a] != coord_bytes[0] || coord_bytes[a] == 0)
          return unsupported("vertex x, y, z must be all float or all double");
      vertex_offset_ = offset;
      vertex_stride_ = stride;
      vertex_count_ = e.count;
      coord_double_ = coord_bytes[0] == 8;
      have_vertex = true;
    } else if (has_indices) {
      if (have_face) return unsupported("a second face element");
      face_offset_ = offset;
      face_stride_ = stride;
      face_count_ = e.count;
      have_face = true;
    }
    if (stride != 0 && e.count > (uint64_t(1) << 48) / stride) return unsupported("element " + e.name + " too large");
    offset += e.count * stride;
  }
  if (!have_vertex || !have_face || face_count_ == 0) return unsupported("no vertex or face element");
  plain_faces_ = count_bytes_ == 1 && index_bytes_ == 4 && (!index_signed_ || vertex_count_ <= uint64_t(INT32_MAX));
  // Not all faces are triangles (or the file is truncated): the in-RAM reader says which.
  if (offset != region_.size())
    return unsupported("faces are not all triangles or the file size does not match the header");
  return Status::ok();
}

Status MappedMesh::parseStl(const std::string& path) {
  const uint32_t count = detail::stl::storedCount(region_.data());
  if (!detail::stl::hasSize(region_.size(), count)) return {StatusCode::kUnsupported, path + ": not a binary STL"};
  if (count == 0) return parseError(path + ": no triangles");
  face_count_ = count;
  face_offset_ = detail::stl::kHeaderBytes;
  face_stride_ = detail::stl::kRecordBytes;
  return Status::ok();
}

void MappedMesh::noteBad(uint64_t byte, const std::string& what) const {
  std::lock_guard lock(error_mutex_);
  if (byte < bad_byte_) {
    bad_byte_ = byte;
    bad_what_ = what;
  }
  has_error_ = true;
}

Status MappedMesh::status() const {
  if (!has_error_) return Status::ok();
  std::lock_guard lock(error_mutex_);
  return detail::byteError(path_, bad_byte_, bad_what_);
}

bool MappedMesh::decodeCorners(size_t face, uint32_t (&v)[3]) const {
  const uint64_t at = face_offset_ + face * face_stride_;
  const char* f = region_.data() + at + list_offset_;
  const int64_t n = count_bytes_ == 1 ? int64_t(uint8_t(f[0])) : loadInteger(f, count_bytes_, count_signed_);
  if (n != 3) {
    noteBad(at, "face " + std::to_string(face) + " has " + std::to_string(n) +
                    " corners, the mapped reader needs triangles");
    return false;
  }
  f += count_bytes_;
  for (int c = 0; c < 3; ++c) {
    int64_t index;
    if (index_bytes_ == 4) {
      uint32_t u;
      std::memcpy(&u, f + 4 * c, 4);
      index = index_signed_ ? int64_t(int32_t(u)) : int64_t(u);
    } else {
      index = loadInteger(f + index_bytes_ * c, index_bytes_, index_signed_);
    }
    if (index < 0 || uint64_t(index) >= vertex_count_) {
      noteBad(at, "face " + std::to_string(face) + ": vertex index " + std::to_string(index) + " out of range (" +
                      std::to_string(vertex_count_) + " vertices)");
      return false;
    }
    v[c] = uint32_t(index);
  }
  return true;
}

Vec3d MappedMesh::positionOfDoubles(const char* p) const {
  Vec3d out;
  for (int a = 0; a < 3; ++a) std::memcpy(&out[a], p + coord_offset_[a], 8);
  return out;
}

void MappedMesh::copyCoordinates(uint32_t v, char* out) const {
  const char* p = region_.data() + vertex_offset_ + size_t(v) * vertex_stride_;
  const size_t bytes = size_t(coordinateBytes());
  for (int a = 0; a < 3; ++a) std::memcpy(out + bytes * size_t(a), p + coord_offset_[a], bytes);
}

void MappedMesh::decodeStl(size_t first, size_t count, Triangle* out) const {
  for (size_t i = 0; i < count; ++i)
    for (int c = 0; c < 3; ++c) {
      const char* p = region_.data() + detail::stl::cornerOffset(first + i, c);
      out[i][c] = {loadFloat(p), loadFloat(p + 4), loadFloat(p + 8)};
    }
}

void MappedMesh::triangles(size_t first, size_t count, Triangle* out) const {
  populateFaces(first, count);
  if (!is_ply_) {
    decodeStl(first, count, out);
  } else {
    for (size_t i = 0; i < count; ++i) {
      uint32_t v[3];
      if (!corners(first + i, v)) {
        out[i] = {};
        continue;
      }
      for (int c = 0; c < 3; ++c) out[i][c] = position(v[c]);
    }
  }
  releaseFaces(first, count);
}

Status MappedMesh::keepAttributes(const AttributeSelection& selection) {
  VertexAttributes kept = file_attributes_;
  MI_RETURN_IF_ERROR(selectAttributes(selection, path_, kept));
  attributes_ = kept.layout;
  attribute_runs_.clear();
  for (const AttributeProperty& p : attributes_.properties()) {
    const uint32_t at = file_offset_[size_t(file_attributes_.layout.find(p.name))], bytes = attributeTypeSize(p.type);
    AttributeRun* last = attribute_runs_.empty() ? nullptr : &attribute_runs_.back();
    if (last && last->record_offset + last->bytes == at && last->packed_offset + last->bytes == p.offset)
      last->bytes += bytes;
    else attribute_runs_.push_back({at, p.offset, bytes});
  }
  const bool single = attribute_runs_.size() == 1 && attribute_runs_[0].packed_offset == 0;
  single_run_bytes_ =
      single && (attribute_runs_[0].bytes == 3 || attribute_runs_[0].bytes == 4) ? attribute_runs_[0].bytes : 0;
  single_run_offset_ = single ? attribute_runs_[0].record_offset : 0;
  return Status::ok();
}

void MappedMesh::copyAttributeRuns(const char* p, uint8_t* out) const {
  // Binary little-endian PLY: the bytes are the native values on the little-endian hosts
  // mimesh builds for (the file's endianness is checked when it is opened).
  for (const AttributeRun& run : attribute_runs_) {
    uint8_t* to = out + run.packed_offset;
    const char* from = p + run.record_offset;
    // Fixed sizes are inlined; a library call per corner cost more than the copy (RGB: 3 bytes).
    switch (run.bytes) {
      case 1:
        std::memcpy(to, from, 1);
        break;
      case 2:
        std::memcpy(to, from, 2);
        break;
      case 3:
        std::memcpy(to, from, 3);
        break;
      case 4:
        std::memcpy(to, from, 4);
        break;
      case 8:
        std::memcpy(to, from, 8);
        break;
      case 12:
        std::memcpy(to, from, 12);
        break;
      default:
        std::memcpy(to, from, run.bytes);
    }
  }
}

void MappedMesh::cornerAttributes(size_t first, size_t count, uint8_t* out) const {
  const uint32_t stride = attributes_.stride();
  for (size_t i = 0; i < count; ++i) {
    uint32_t v[3];
    const bool ok = corners(first + i, v);
    for (int c = 0; c < 3; ++c, out += stride) {
      if (ok) {
        copyAttributes(v[c], out);
      } else {
        std::memset(out, 0, stride);
      }
    }
  }
}

std::optional<Aabb> MappedMesh::knownBounds() const {
  PerThread<PartialBounds> partial;
  if (!is_ply_) {
    forEachRange(0, face_count_, kFaceBatch, [&](size_t lo, size_t hi) {
      populateFaces(lo, hi - lo);
      PartialBounds& p = partial.local();
      for (size_t i = lo; i < hi; ++i) {
        const char* f = region_.data() + detail::stl::cornerOffset(i, 0);
        for (int k = 0; k < 9; ++k) {
          const float v = loadFloat(f + 4 * k);
          if (!std::isfinite(v)) p.bad = std::min(p.bad, i);
          p.lo[k % 3] = std::min(p.lo[k % 3], v);
          p.hi[k % 3] = std::max(p.hi[k % 3], v);
        }
      }
      releaseFaces(lo, hi - lo);
    });
  } else {
    forEachRange(0, vertex_count_, kFaceBatch, [&](size_t lo, size_t hi) {
      PartialBounds& p = partial.local();
      populateVertices(lo, hi - 1);
      if (!coord_double_) {
        // Float coordinates compared as floats (the bounds are the same, exactly).
        for (size_t i = lo; i < hi; ++i) {
          const char* r = vertexRecord(uint32_t(i));
          for (int a = 0; a < 3; ++a) {
            const float v = loadFloat(r + coord_offset_[a]);
            if (!std::isfinite(v)) p.bad = std::min(p.bad, i);
            p.lo[a] = std::min(p.lo[a], v);
            p.hi[a] = std::max(p.hi[a], v);
          }
        }
      } else {
        for (size_t i = lo; i < hi; ++i) {
          const Vec3d v = position(uint32_t(i));
          for (int a = 0; a < 3; ++a) {
            if (!std::isfinite(v[a])) p.bad = std::min(p.bad, i);
            p.dlo[a] = std::min(p.dlo[a], v[a]);
            p.dhi[a] = std::max(p.dhi[a], v[a]);
          }
        }
      }
      releaseVertices(lo, hi - 1);
    });
  }
  Aabb box;
  size_t bad = SIZE_MAX;
  for (const PartialBounds& p : partial) {
    bad = std::min(bad, p.bad);
    box.add(Vec3d{std::min<double>(p.lo[0], p.dlo[0]), std::min<double>(p.lo[1], p.dlo[1]),
                  std::min<double>(p.lo[2], p.dlo[2])});
    box.add(Vec3d{std::max<double>(p.hi[0], p.dhi[0]), std::max<double>(p.hi[1], p.dhi[1]),
                  std::max<double>(p.hi[2], p.dhi[2])});
  }
  if (bad == SIZE_MAX) return box;
  if (is_ply_) noteBad(vertex_offset_ + bad * vertex_stride_, "non-finite coordinate in vertex " + std::to_string(bad));
  else
    noteBad(firstNonFinite(region_.data() + detail::stl::cornerOffset(bad, 0)) + detail::stl::cornerOffset(bad, 0),
            "non-finite coordinate in triangle " + std::to_string(bad));
  return std::nullopt;
}

void MappedMesh::populateFaces(size_t first, size_t count) const {
  // One call maps the batch's page-cache pages instead of a fault per fault-around window
  // (about 6% of a run's CPU on a 20M-face STL). Kernels before 5.14 refuse it; then the
  // reads fault as usual.
  populate(face_offset_ + first * face_stride_, face_offset_ + (first + count) * face_stride_);
}

bool MappedMesh::readVertices(uint32_t first, uint32_t count, char* records) const {
  const uint64_t at = vertex_offset_ + uint64_t(first) * vertex_stride_, bytes = uint64_t(count) * vertex_stride_;
  const Status read = file_.pread(records, bytes, at, "the vertices it held when it was opened");
  if (read.isOk()) return true;
  std::string why = read.message();  // "<path>: ...": the path is named once, by status()
  if (why.rfind(path_ + ": ", 0) == 0) why.erase(0, path_.size() + 2);
  noteBad(at, "cannot read vertex " + std::to_string(first) + ": " + why);
  std::memset(records, 0, bytes);
  return false;
}

void MappedMesh::populate(size_t lo, size_t hi) const { region_.advise(lo, hi, Access::kPopulate); }

void MappedMesh::populateVertices(size_t first, size_t last) const {
  populate(vertex_offset_ + first * vertex_stride_, vertex_offset_ + (last + 1) * vertex_stride_);
}

void MappedMesh::release(size_t lo, size_t hi) const {
  // A read fault maps the whole fault-around window holding the page, so the faults of this
  // range may have mapped pages of its neighbours (which those may already have dropped):
  // dropping the enclosing windows leaves none of them behind. A worker still reading a
  // neighbour faults a page back in, which costs a page-cache lookup, never a wrong read (nor
  // a disk read: the pages stay in the page cache). The same holds for a resident vertex array
  // sharing a window with the faces: its pages there are faulted back in.
  lo &= ~(kFaultAroundBytes - 1);
  region_.advise(lo, (hi + kFaultAroundBytes - 1) & ~(kFaultAroundBytes - 1), Access::kDrop);
}

void MappedMesh::releaseFaces(size_t first, size_t count) const {
  release(face_offset_ + first * face_stride_, face_offset_ + (first + count) * face_stride_);
}

void MappedMesh::releaseVertices(size_t first, size_t last) const {
  release(vertex_offset_ + first * vertex_stride_, vertex_offset_ + (last + 1) * vertex_stride_);
}

uint64_t MappedMesh::residentWindowBytes(uint64_t batch_faces) const {
  return batch_faces * face_stride_ + 2 * kFaultAroundBytes;
}

}  // namespace mi::ooc
