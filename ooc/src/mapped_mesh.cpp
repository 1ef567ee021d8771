#include "mi/ooc/mapped_mesh.h"

#include "mi/ooc/mesh_reader.h"
#include "mi/parallel.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <sstream>
#include <string_view>
#include <vector>

namespace mi::ooc {

namespace {

// The most one read fault on a file mapping maps at once: a whole large folio of the page
// cache (ext4 and xfs use them since Linux 6.x), at most a PMD of 2 MiB; the older fault-around
// window is 64 KiB. Measured here: with 64 KiB windows a 10M-face STL left 35 MiB mapped.
constexpr size_t kFaultAroundBytes = size_t(2) << 20;
// Faces per range of the bounds pass: the same resident window as a discretizer batch.
constexpr size_t kBoundsGrain = 8192;

size_t pageSize() {
  static const size_t page = size_t(sysconf(_SC_PAGESIZE));
  return page;
}

int plyTypeBytes(std::string_view t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "int32" || t == "uint32" || t == "float" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

float loadFloat(const char* p) {
  float v;
  std::memcpy(&v, p, 4);
  return v;
}

}  // namespace

Status MappedMesh::open(const std::string& path, std::unique_ptr<MappedMesh>& out) {
  std::unique_ptr<MappedMesh> m(new MappedMesh());
  m->path_ = path;
  int fd = -1;
  MI_RETURN_IF_ERROR(openRegularInput(path, fd));
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    ::close(fd);
    return ioError(path + ": cannot stat: " + std::strerror(errno));
  }
  m->size_ = size_t(st.st_size);
  if (m->size_ < 84) {
    ::close(fd);
    return {StatusCode::kUnsupported, path + ": too small to map"};
  }
  void* p = ::mmap(nullptr, m->size_, PROT_READ, MAP_SHARED, fd, 0);
  const int err = errno;
  ::close(fd);
  if (p == MAP_FAILED) return ioError(path + ": cannot map: " + std::strerror(err));
  m->data_ = static_cast<const char*>(p);
  const bool is_ply = std::memcmp(m->data_, "ply", 3) == 0 && (m->data_[3] == '\n' || m->data_[3] == '\r');
  MI_RETURN_IF_ERROR(is_ply ? m->parsePly(path) : m->parseStl(path));
  ::madvise(const_cast<char*>(m->data_) + (m->face_offset_ & ~(pageSize() - 1)),
            m->face_count_ * m->face_stride_, MADV_SEQUENTIAL);
  out = std::move(m);
  return Status::ok();
}

MappedMesh::~MappedMesh() {
  if (data_) ::munmap(const_cast<char*>(data_), size_);
}

Status MappedMesh::parsePly(const std::string& path) {
  is_ply_ = true;
  const std::string_view all(data_, std::min<size_t>(size_, 1 << 16));
  const size_t header_end = all.find("end_header");
  if (header_end == std::string_view::npos) return {StatusCode::kUnsupported, path + ": no PLY header end"};
  size_t body = all.find('\n', header_end);
  if (body == std::string_view::npos) return {StatusCode::kUnsupported, path + ": no PLY header end"};
  ++body;
  std::istringstream header{std::string(all.substr(0, header_end))};
  std::string line;
  struct Element {
    std::string name;
    uint64_t count = 0;
    uint64_t stride = 0;
    bool has_list = false;
    bool list_ok = false;  // the face list: first property, 1-byte count, 4-byte indices
    int coord[3] = {-1, -1, -1};
    int coord_bytes[3] = {0, 0, 0};
  };
  std::vector<Element> elements;
  bool little = false;
  auto unsupported = [&](const std::string& why) { return Status(StatusCode::kUnsupported, path + ": " + why); };
  while (std::getline(header, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream words(line);
    std::string w;
    words >> w;
    if (w == "format") {
      std::string f;
      words >> f;
      little = f == "binary_little_endian";
    } else if (w == "element") {
      Element e;
      words >> e.name >> e.count;
      elements.push_back(e);
    } else if (w == "property") {
      if (elements.empty()) return unsupported("property before element");
      Element& e = elements.back();
      std::string type, name;
      words >> type;
      if (type == "list") {
        std::string count_type, index_type;
        words >> count_type >> index_type >> name;
        e.list_ok = !e.has_list && e.stride == 0 && plyTypeBytes(count_type) == 1 && plyTypeBytes(index_type) == 4 &&
                    index_type != "float" && index_type != "float32";
        e.has_list = true;
        e.stride += 1 + 3 * 4;  // triangles only; checked through the file size below
        continue;
      }
      words >> name;
      const int bytes = plyTypeBytes(type);
      if (bytes == 0) return unsupported("unknown property type " + type);
      for (int a = 0; a < 3; ++a)
        if (name == std::string(1, char('x' + a))) {
          e.coord[a] = int(e.stride);
          e.coord_bytes[a] = (type == "float" || type == "float32") ? 4 : (type == "double" || type == "float64") ? 8 : 0;
        }
      e.stride += uint64_t(bytes);
    }
  }
  if (!little) return unsupported("not binary little-endian PLY");
  uint64_t offset = body;
  bool have_vertex = false, have_face = false;
  for (const Element& e : elements) {
    if (e.name == "vertex") {
      if (e.has_list) return unsupported("vertex element with a list property");
      for (int a = 0; a < 3; ++a)
        if (e.coord[a] < 0 || e.coord_bytes[a] != e.coord_bytes[0] || e.coord_bytes[a] == 0)
          return unsupported("vertex x, y, z must be all float or all double");
      vertex_offset_ = offset;
      vertex_stride_ = e.stride;
      vertex_count_ = e.count;
      for (int a = 0; a < 3; ++a) coord_offset_[a] = e.coord[a];
      coord_double_ = e.coord_bytes[0] == 8;
      have_vertex = true;
    } else if (e.name == "face") {
      if (!e.list_ok) return unsupported("face list is not 'uchar int' (or not first)");
      face_offset_ = offset;
      face_stride_ = e.stride;
      face_count_ = e.count;
      have_face = true;
    } else if (e.has_list) {
      return unsupported("element " + e.name + " has a list property");
    }
    if (e.stride != 0 && e.count > (uint64_t(1) << 48) / e.stride) return parseError(path + ": element " + e.name + " too large");
    offset += e.count * e.stride;
  }
  if (!have_vertex || !have_face || face_count_ == 0) return unsupported("no vertex or face element");
  if (offset != size_) {
    // Not all faces are triangles (or the file is truncated): the general reader says which.
    return unsupported("faces are not all triangles or the file size does not match the header");
  }
  vertex_bytes_ = vertex_count_ * vertex_stride_;
  return Status::ok();
}

Status MappedMesh::parseStl(const std::string& path) {
  uint32_t count = 0;
  std::memcpy(&count, data_ + 80, 4);
  if (uint64_t(count) * 50 + 84 != size_) return {StatusCode::kUnsupported, path + ": not a binary STL"};
  if (count == 0) return parseError(path + ": no triangles");
  face_count_ = count;
  face_offset_ = 84;
  face_stride_ = 50;
  return Status::ok();
}

void MappedMesh::noteBadFace(size_t face, const std::string& what) const {
  std::lock_guard lock(error_mutex_);
  if (face < bad_face_) {
    bad_face_ = face;
    bad_what_ = what;
  }
  has_error_ = true;
}

Status MappedMesh::status() const {
  if (!has_error_) return Status::ok();
  std::lock_guard lock(error_mutex_);
  return parseError(path_ + ": byte " + std::to_string(face_offset_ + bad_face_ * face_stride_) + ": face " +
                    std::to_string(bad_face_) + ": " + bad_what_);
}

bool MappedMesh::corners(size_t face, uint32_t (&v)[3]) const {
  const char* f = data_ + face_offset_ + face * face_stride_;
  if (uint8_t(f[0]) != 3) {
    noteBadFace(face, "has " + std::to_string(uint8_t(f[0])) + " corners, the mapped reader needs triangles");
    return false;
  }
  std::memcpy(v, f + 1, 12);
  for (int c = 0; c < 3; ++c)
    if (v[c] >= vertex_count_) {
      noteBadFace(face, "vertex index " + std::to_string(v[c]) + " out of range (" + std::to_string(vertex_count_) +
                            " vertices)");
      return false;
    }
  return true;
}

void MappedMesh::triangles(size_t first, size_t count, Triangle* out) const {
  const char* faces = data_ + face_offset_;
  populateFaces(first, count);
  if (!is_ply_) {
    for (size_t i = 0; i < count; ++i) {
      const char* f = faces + (first + i) * 50 + 12;
      for (int c = 0; c < 3; ++c)
        out[i][c] = {loadFloat(f + 12 * c), loadFloat(f + 12 * c + 4), loadFloat(f + 12 * c + 8)};
    }
  } else {
    const char* vertices = data_ + vertex_offset_;
    for (size_t i = 0; i < count; ++i) {
      uint32_t v[3];
      if (!corners(first + i, v)) {
        out[i] = {};
        continue;
      }
      for (int c = 0; c < 3; ++c) {
        const char* p = vertices + size_t(v[c]) * vertex_stride_;
        if (coord_double_) {
          for (int a = 0; a < 3; ++a) std::memcpy(&out[i][c][a], p + coord_offset_[a], 8);
        } else {
          out[i][c] = {loadFloat(p + coord_offset_[0]), loadFloat(p + coord_offset_[1]), loadFloat(p + coord_offset_[2])};
        }
      }
    }
  }
  releaseFaces(first, count);
}

std::optional<Aabb> MappedMesh::knownBounds() const {
  if (is_ply_) return std::nullopt;
  struct Partial {
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    bool finite = true;
  };
  PerThread<Partial> partial;
  const char* faces = data_ + face_offset_;
  forEachRange(0, face_count_, kBoundsGrain, [&](size_t lo, size_t hi) {
    populateFaces(lo, hi - lo);
    Partial& p = partial.local();
    for (size_t i = lo; i < hi; ++i) {
      const char* f = faces + i * 50 + 12;
      for (int k = 0; k < 9; ++k) {
        const float v = loadFloat(f + 4 * k);
        p.finite &= std::isfinite(v);
        p.lo[k % 3] = std::min(p.lo[k % 3], v);
        p.hi[k % 3] = std::max(p.hi[k % 3], v);
      }
    }
    releaseFaces(lo, hi - lo);
  });
  Aabb box;
  for (const Partial& p : partial) {
    if (!p.finite) return std::nullopt;
    box.add(Vec3d{p.lo[0], p.lo[1], p.lo[2]});
    box.add(Vec3d{p.hi[0], p.hi[1], p.hi[2]});
  }
  return box;
}

void MappedMesh::faceCorners(size_t first, size_t count, std::array<uint32_t, 3>* out) const {
  for (size_t i = 0; i < count; ++i) {
    uint32_t v[3];
    if (corners(first + i, v)) out[i] = {v[0], v[1], v[2]};
    else out[i] = {UINT32_MAX, UINT32_MAX, UINT32_MAX};
  }
  releaseFaces(first, count);
}

void MappedMesh::vertexBlock(size_t first, size_t count, std::array<float, 3>* out) const {
  MI_ASSERT(is_ply_ && !coord_double_ && first + count <= vertex_count_);
  const char* vertices = data_ + vertex_offset_;
  const size_t page = pageSize();
  // Copied in runs whose pages are dropped as soon as they are copied: the block in the
  // caller's buffer and its mapped pages are never resident together.
  constexpr size_t kRunVertices = size_t(1) << 16;
  for (size_t run = 0; run < count; run += kRunVertices) {
    const size_t n = std::min(kRunVertices, count - run);
    for (size_t i = run; i < run + n; ++i) {
      const char* p = vertices + (first + i) * vertex_stride_;
      out[i] = {loadFloat(p + coord_offset_[0]), loadFloat(p + coord_offset_[1]), loadFloat(p + coord_offset_[2])};
    }
    const size_t lo = (vertex_offset_ + (first + run) * vertex_stride_) & ~(kFaultAroundBytes - 1);
    const size_t hi =
        std::min(size_, (vertex_offset_ + (first + run + n) * vertex_stride_ + page - 1) & ~(page - 1));
    ::madvise(const_cast<char*>(data_) + lo, hi - lo, MADV_DONTNEED);
  }
}

void MappedMesh::populateFaces(size_t first, size_t count) const {
  // One call maps the batch's page-cache pages instead of a fault per fault-around window
  // (about 6% of a run's CPU on a 20M-face STL). Kernels before 5.14 refuse it; then the
  // reads fault as usual.
  const size_t lo = (face_offset_ + first * face_stride_) & ~(pageSize() - 1);
  const size_t hi = std::min(size_, face_offset_ + (first + count) * face_stride_);
  if (hi > lo) ::madvise(const_cast<char*>(data_) + lo, hi - lo, MADV_POPULATE_READ);
}

void MappedMesh::releaseFaces(size_t first, size_t count) const {
  // Drop the pages of this batch. A read fault maps the whole fault-around window holding the
  // page, so the faults of this batch may have mapped pages of its neighbours (which those may
  // already have dropped): dropping the enclosing windows leaves none of them behind. A worker
  // still reading a neighbour faults a page back in, which costs a page-cache lookup, never a
  // wrong read.
  const size_t lo = (face_offset_ + first * face_stride_) & ~(kFaultAroundBytes - 1);
  const size_t hi =
      std::min(size_, (face_offset_ + (first + count) * face_stride_ + kFaultAroundBytes - 1) & ~(kFaultAroundBytes - 1));
  const size_t page = pageSize();
  const size_t vertex_end = vertex_offset_ + vertex_bytes_;
  // Keep the vertex array's pages when it shares a page with the faces.
  size_t from = lo, to = hi;
  if (vertex_bytes_ && vertex_offset_ < face_offset_ && from < vertex_end) from = (vertex_end + page - 1) & ~(page - 1);
  if (vertex_bytes_ && vertex_offset_ > face_offset_ && to > vertex_offset_) to = vertex_offset_ & ~(page - 1);
  if (to > from) ::madvise(const_cast<char*>(data_) + from, to - from, MADV_DONTNEED);
}

uint64_t MappedMesh::residentWindowBytes(uint64_t batch_faces) const {
  return batch_faces * face_stride_ + 2 * kFaultAroundBytes;
}

void MappedMesh::releasePages() const { ::madvise(const_cast<char*>(data_), size_, MADV_DONTNEED); }

}  // namespace mi::ooc
