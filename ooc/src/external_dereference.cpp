#include "mi/ooc/external_dereference.h"

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace mi::ooc {

namespace {

// A corner reference packs its slot (3 * ordinal + corner) above the vertex's offset in its
// block: blocks of at most 2^28 vertices (3 GiB of float coordinates, more than any budget
// holds), and up to 2^36 slots (22.9 billion outlier faces).
constexpr int kVertexBits = 28;
constexpr uint64_t kVertexMask = (uint64_t(1) << kVertexBits) - 1;
// Bucket files are read back in chunks of this size, front to back.
constexpr uint64_t kReadChunkBytes = uint64_t(4) << 20;
// Per worker and bucket, appends are gathered up to this many bytes (at least the minimum).
constexpr uint64_t kMaxBucketBuffer = uint64_t(256) << 10, kMinBucketBuffer = uint64_t(4) << 10;
// Records per parallel range of the resolve and regroup phases.
constexpr size_t kRecordGrain = 8192;
// The drop-behind window of the mapped dereferenced faces (a large folio, as mapped_mesh.cpp).
constexpr size_t kFaultAroundBytes = size_t(2) << 20;

Status fileError(const SpillManager& spill, const char* what, int err) {
  const std::string message = "dereference spill file in " + spill.directory() + ": " + what + ": " + std::strerror(err);
  if (err == ENOSPC || err == EDQUOT) return {StatusCode::kNoSpace, message};
  return ioError(message);
}

Status writeAll(const SpillManager& spill, int fd, const char* data, size_t bytes, uint64_t offset) {
  while (bytes > 0) {
    const ssize_t n = ::pwrite(fd, data, bytes, off_t(offset));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return fileError(spill, "cannot write", n < 0 ? errno : ENOSPC);
    data += n;
    bytes -= size_t(n);
    offset += uint64_t(n);
  }
  return Status::ok();
}

Status readAll(const SpillManager& spill, int fd, char* data, size_t bytes, uint64_t offset) {
  while (bytes > 0) {
    const ssize_t n = ::pread(fd, data, bytes, off_t(offset));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return fileError(spill, "cannot read back", errno);
    if (n == 0) return {StatusCode::kCorruption, "dereference spill file in " + spill.directory() + ": shorter than written"};
    data += n;
    bytes -= size_t(n);
    offset += uint64_t(n);
  }
  return Status::ok();
}

// Reads the whole bucket file `fd` of `size` bytes in chunks of whole records and calls
// body(records, count) on each; kCancelled between chunks once `cancel` is requested.
template <class Body>
Status forEachChunk(const SpillManager& spill, const CancelToken* cancel, int fd, uint64_t size, uint64_t record_bytes,
                    std::vector<char>& chunk, Body&& body) {
  const uint64_t chunk_records = std::max<uint64_t>(1, kReadChunkBytes / record_bytes);
  for (uint64_t at = 0; at < size; at += chunk_records * record_bytes) {
    MI_RETURN_IF_ERROR(checkCancel(cancel));
    const uint64_t bytes = std::min(size - at, chunk_records * record_bytes);
    chunk.resize(bytes);
    MI_RETURN_IF_ERROR(readAll(spill, fd, chunk.data(), bytes, at));
    body(chunk.data(), bytes / record_bytes);
  }
  return Status::ok();
}

}  // namespace

struct OutlierJoin::Bucket {
  int fd = -1;
  std::atomic<uint64_t> size{0};  ///< bytes appended: space is claimed with fetch_add, then written
  ~Bucket() {
    if (fd >= 0) ::close(fd);
  }
};

DereferencedFaces::~DereferencedFaces() {
  if (data_) ::munmap(const_cast<char*>(data_), size_);
  if (fd_ >= 0) ::close(fd_);
}

Triangle DereferencedFaces::triangle(uint64_t ordinal) const {
  const char* p = data_ + ordinal * record_bytes_;
  Triangle t;
  for (int c = 0; c < 3; ++c)
    for (int a = 0; a < 3; ++a) {
      if (coordinate_bytes_ == 8) {
        std::memcpy(&t[c][a], p + 8 * (3 * c + a), 8);
      } else {
        float v;
        std::memcpy(&v, p + 4 * (3 * c + a), 4);
        t[c][a] = v;
      }
    }
  return t;
}

const char* DereferencedFaces::payload(uint64_t ordinal, int corner) const {
  return data_ + ordinal * record_bytes_ + 9 * uint64_t(coordinate_bytes_) + uint64_t(corner) * payload_bytes_;
}

void DereferencedFaces::release(uint64_t first, uint64_t last) const {
  const size_t lo = size_t(first * record_bytes_) & ~(kFaultAroundBytes - 1);
  const size_t hi = std::min(size_, (size_t((last + 1) * record_bytes_) + kFaultAroundBytes - 1) & ~(kFaultAroundBytes - 1));
  if (hi > lo) ::madvise(const_cast<char*>(data_) + lo, hi - lo, MADV_DONTNEED);
}

OutlierJoin::OutlierJoin(const MappedMesh& mesh, SpillManager& spill, DereferenceOptions options, int threads)
    : mesh_(mesh), spill_(spill), options_(std::move(options)), threads_(std::max(threads, 1)) {
  const uint64_t coordinates = 3 * uint64_t(mesh.coordinateBytes());
  const uint64_t vertex_bytes = coordinates + options_.payload_bytes;
  corner_bytes_ = 4 + vertex_bytes;
  triangle_bytes_ = 3 * vertex_bytes;
  const uint64_t vertices = std::max<uint64_t>(mesh.vertexCount(), 1);
  vertex_block_ = std::clamp<uint64_t>(options_.ram_bytes / 2 / vertex_bytes, 1, std::min(vertices, kVertexMask + 1));
  const uint64_t blocks = (vertices + vertex_block_ - 1) / vertex_block_;
  bucket_buffer_bytes_ =
      std::clamp<uint64_t>(options_.ram_bytes / 2 / (uint64_t(threads_) * blocks), kMinBucketBuffer, kMaxBucketBuffer);
}

OutlierJoin::~OutlierJoin() = default;

uint64_t OutlierJoin::minimumRamBytes(int threads) {
  return 2 * kReadChunkBytes + uint64_t(std::max(threads, 1)) * 64 * kMinBucketBuffer;
}

Status OutlierJoin::create(const MappedMesh& mesh, SpillManager& spill, DereferenceOptions options, int threads,
                           std::unique_ptr<OutlierJoin>& out) {
  std::unique_ptr<OutlierJoin> join(new OutlierJoin(mesh, spill, std::move(options), threads));
  const uint64_t vertices = std::max<uint64_t>(mesh.vertexCount(), 1);
  MI_RETURN_IF_ERROR(join->newBuckets(size_t((vertices + join->vertex_block_ - 1) / join->vertex_block_),
                                      join->vertex_buckets_));
  out = std::move(join);
  return Status::ok();
}

Status OutlierJoin::newBuckets(size_t count, std::vector<std::unique_ptr<Bucket>>& out) {
  out.clear();
  for (size_t i = 0; i < count; ++i) {
    out.push_back(std::make_unique<Bucket>());
    MI_RETURN_IF_ERROR(spill_.createUnnamedFile(out.back()->fd));
  }
  return Status::ok();
}

void OutlierJoin::noteError(Status status) {
  std::lock_guard lock(error_mutex_);
  if (error_.isOk()) error_ = std::move(status);
}

Status OutlierJoin::flush(Bucket& bucket, const char* data, size_t bytes) {
  MI_RETURN_IF_ERROR(spill_.chargeDisk(bytes));
  const uint64_t at = bucket.size.fetch_add(bytes);
  written_ += bytes;
  return writeAll(spill_, bucket.fd, data, bytes, at);
}

Status OutlierJoin::addFace(uint64_t ordinal, const uint32_t (&v)[3]) {
  auto& local = references_.local();
  if (local.empty()) local.resize(vertex_buckets_.size());
  const size_t limit = bucket_buffer_bytes_ / sizeof(uint64_t);
  for (int c = 0; c < 3; ++c) {
    const uint64_t block = v[c] / vertex_block_;
    std::vector<uint64_t>& buffer = local[block];
    buffer.push_back((3 * ordinal + uint64_t(c)) << kVertexBits | (v[c] - block * vertex_block_));
    if (buffer.size() >= limit) {
      const Status s = flush(*vertex_buckets_[block], reinterpret_cast<const char*>(buffer.data()),
                             buffer.size() * sizeof(uint64_t));
      buffer.clear();
      MI_RETURN_IF_ERROR(s);
    }
  }
  return Status::ok();
}

Status OutlierJoin::finish(uint64_t outliers, std::unique_ptr<DereferencedFaces>& out, DereferenceStats& stats) {
  if (outliers >= (uint64_t(1) << (64 - kVertexBits)) / 3)
    return {StatusCode::kUnsupported, "more than 2^36 / 3 faces to dereference"};
  for (auto& local : references_)
    for (size_t b = 0; b < local.size(); ++b) {
      if (!local[b].empty())
        MI_RETURN_IF_ERROR(flush(*vertex_buckets_[b], reinterpret_cast<const char*>(local[b].data()),
                                 local[b].size() * sizeof(uint64_t)));
      local[b] = {};
    }
  // Face blocks as large as the RAM allows beside one read chunk.
  const uint64_t ram = std::max(options_.ram_bytes, minimumRamBytes(threads_));
  const uint64_t face_block = std::max<uint64_t>(1, (ram - kReadChunkBytes) / triangle_bytes_);
  std::vector<std::unique_ptr<Bucket>> face_buckets;
  MI_RETURN_IF_ERROR(newBuckets(size_t((outliers + face_block - 1) / face_block), face_buckets));
  MI_RETURN_IF_ERROR(resolve(face_block, face_buckets));
  std::unique_ptr<DereferencedFaces> faces(new DereferencedFaces());
  MI_RETURN_IF_ERROR(regroup(outliers, face_block, face_buckets, *faces));
  stats.vertex_blocks = vertex_buckets_.size();
  stats.face_blocks = face_buckets.size();
  stats.outlier_faces = outliers;
  stats.bytes_written = written_.load();
  out = std::move(faces);
  return Status::ok();
}

Status OutlierJoin::resolve(uint64_t face_block, std::vector<std::unique_ptr<Bucket>>& face_buckets) {
  const uint64_t vertex_bytes = corner_bytes_ - 4, coordinate_bytes = 3 * uint64_t(mesh_.coordinateBytes());
  const uint64_t blocks = face_buckets.size();
  const uint64_t buffer_limit = std::clamp<uint64_t>(options_.ram_bytes / 2 / (uint64_t(threads_) * std::max<uint64_t>(blocks, 1)),
                                                     kMinBucketBuffer, kMaxBucketBuffer);
  PerThread<std::vector<std::vector<char>>> buffers([&] { return std::vector<std::vector<char>>(blocks); });
  std::vector<char> block, chunk;
  for (size_t k = 0; k < vertex_buckets_.size(); ++k) {
    Bucket& refs = *vertex_buckets_[k];
    if (refs.size.load() == 0) continue;
    const uint64_t first = uint64_t(k) * vertex_block_;
    const uint64_t count = std::min<uint64_t>(vertex_block_, mesh_.vertexCount() - first);
    block.resize(count * vertex_bytes);
    forEachRange(0, count, kRecordGrain, [&](size_t lo, size_t hi) {
      for (size_t i = lo; i < hi; ++i) {
        char* p = block.data() + i * vertex_bytes;
        mesh_.copyCoordinates(uint32_t(first + i), p);
        if (options_.payload_bytes) options_.payload(uint32_t(first + i), p + coordinate_bytes);
      }
      mesh_.releaseVertices(first + lo, first + hi - 1);
    });
    MI_RETURN_IF_ERROR(forEachChunk(spill_, options_.cancel, refs.fd, refs.size.load(), sizeof(uint64_t), chunk, [&](const char* data,
                                                                                                      uint64_t n) {
      forEachRange(0, n, kRecordGrain, [&](size_t lo, size_t hi) {
        auto& local = buffers.local();
        for (size_t i = lo; i < hi; ++i) {
          uint64_t ref;
          std::memcpy(&ref, data + i * sizeof ref, sizeof ref);
          const uint64_t slot = ref >> kVertexBits, ordinal = slot / 3;
          const uint64_t fb = ordinal / face_block;
          const uint32_t within = uint32_t(slot - 3 * fb * face_block);
          std::vector<char>& out = local[fb];
          const size_t at = out.size();
          out.resize(at + corner_bytes_);
          std::memcpy(out.data() + at, &within, 4);
          std::memcpy(out.data() + at + 4, block.data() + (ref & kVertexMask) * vertex_bytes, vertex_bytes);
          if (out.size() >= buffer_limit) {
            Status s = flush(*face_buckets[fb], out.data(), out.size());
            out.clear();
            if (!s.isOk()) noteError(std::move(s));
          }
        }
      });
    }));
    MI_RETURN_IF_ERROR(error_);
    // The references of this block are consumed: give their disk back.
    spill_.releaseDisk(refs.size.load());
    vertex_buckets_[k].reset();
  }
  block = {};
  for (auto& local : buffers)
    for (size_t b = 0; b < local.size(); ++b)
      if (!local[b].empty()) MI_RETURN_IF_ERROR(flush(*face_buckets[b], local[b].data(), local[b].size()));
  return Status::ok();
}

Status OutlierJoin::regroup(uint64_t outliers, uint64_t face_block, std::vector<std::unique_ptr<Bucket>>& face_buckets,
                            DereferencedFaces& faces) {
  faces.coordinate_bytes_ = mesh_.coordinateBytes();
  faces.payload_bytes_ = options_.payload_bytes;
  faces.record_bytes_ = triangle_bytes_;
  MI_RETURN_IF_ERROR(spill_.createUnnamedFile(faces.fd_));
  const uint64_t coordinate_bytes = 3 * uint64_t(mesh_.coordinateBytes()), payload = options_.payload_bytes;
  std::vector<char> records, chunk;
  for (size_t fb = 0; fb < face_buckets.size(); ++fb) {
    const uint64_t first = uint64_t(fb) * face_block, count = std::min(face_block, outliers - first);
    records.resize(count * triangle_bytes_);
    Bucket& corners = *face_buckets[fb];
    MI_RETURN_IF_ERROR(forEachChunk(spill_, options_.cancel, corners.fd, corners.size.load(), corner_bytes_, chunk, [&](const char* data,
                                                                                                      uint64_t n) {
      forEachRange(0, n, kRecordGrain, [&](size_t lo, size_t hi) {
        for (size_t i = lo; i < hi; ++i) {
          const char* r = data + i * corner_bytes_;
          uint32_t slot;
          std::memcpy(&slot, r, 4);
          char* t = records.data() + uint64_t(slot / 3) * triangle_bytes_;
          std::memcpy(t + (slot % 3) * coordinate_bytes, r + 4, coordinate_bytes);
          if (payload) std::memcpy(t + 3 * coordinate_bytes + (slot % 3) * payload, r + 4 + coordinate_bytes, payload);
        }
      });
    }));
    spill_.releaseDisk(corners.size.load());
    face_buckets[fb].reset();
    MI_RETURN_IF_ERROR(spill_.chargeDisk(records.size()));
    written_ += records.size();
    MI_RETURN_IF_ERROR(writeAll(spill_, faces.fd_, records.data(), records.size(), first * triangle_bytes_));
  }
  faces.size_ = size_t(outliers * triangle_bytes_);
  if (faces.size_ == 0) return Status::ok();
  void* p = ::mmap(nullptr, faces.size_, PROT_READ, MAP_SHARED, faces.fd_, 0);
  if (p == MAP_FAILED) return fileError(spill_, "cannot map", errno);
  faces.data_ = static_cast<const char*>(p);
  ::madvise(p, faces.size_, MADV_SEQUENTIAL);
  return Status::ok();
}

}  // namespace mi::ooc
