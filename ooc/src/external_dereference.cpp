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
constexpr uint64_t kReadChunkBytes = kBucketReadChunkBytes;
// Per worker and bucket, appends are gathered up to this many bytes (at least the minimum).
constexpr uint64_t kMaxBucketBuffer = uint64_t(256) << 10, kMinBucketBuffer = uint64_t(4) << 10;
// Records per parallel range of the resolve and regroup phases.
constexpr size_t kRecordGrain = 8192;

}  // namespace

Status SpillBucket::create(SpillManager& spill, std::unique_ptr<SpillBucket>& out) {
  std::unique_ptr<SpillBucket> bucket(new SpillBucket(spill));
  MI_RETURN_IF_ERROR(spill.createUnnamedFile("dereference spill file", bucket->file_));
  out = std::move(bucket);
  return Status::ok();
}

SpillBucket::~SpillBucket() { discard(); }

void SpillBucket::discard() {
  if (!file_.isOpen()) return;
  file_ = File();
  spill_.releaseDisk(size_.load());
}

Status SpillBucket::append(const char* data, size_t bytes) {
  MI_RETURN_IF_ERROR(spill_.chargeDisk(bytes));
  const uint64_t at = size_.fetch_add(bytes);
  return file_.pwrite(data, bytes, at);
}

Status SpillBucket::forEachChunk(const CancelToken* cancel, uint64_t record_bytes, std::vector<char>& chunk,
                                 const std::function<void(const char*, uint64_t)>& body, uint64_t chunk_bytes) const {
  const uint64_t size = size_.load();
  const uint64_t chunk_records = std::max<uint64_t>(1, chunk_bytes / record_bytes);
  for (uint64_t at = 0; at < size; at += chunk_records * record_bytes) {
    MI_RETURN_IF_ERROR(checkCancel(cancel));
    const uint64_t bytes = std::min(size - at, chunk_records * record_bytes);
    chunk.resize(bytes);
    MI_RETURN_IF_ERROR(file_.pread(chunk.data(), bytes, at));
    body(chunk.data(), bytes / record_bytes);
  }
  return Status::ok();
}

Triangle OutlierJoin::decodeTriangle(const char* p, int coordinate_bytes) {
  Triangle t;
  for (int c = 0; c < 3; ++c)
    for (int a = 0; a < 3; ++a) {
      if (coordinate_bytes == 8) {
        std::memcpy(&t[c][a], p + 8 * (3 * c + a), 8);
      } else {
        float v;
        std::memcpy(&v, p + 4 * (3 * c + a), 4);
        t[c][a] = v;
      }
    }
  return t;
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
  MI_RETURN_IF_ERROR(
      join->newBuckets(size_t((vertices + join->vertex_block_ - 1) / join->vertex_block_), join->vertex_buckets_));
  out = std::move(join);
  return Status::ok();
}

Status OutlierJoin::newBuckets(size_t count, std::vector<std::unique_ptr<Bucket>>& out) {
  out.clear();
  for (size_t i = 0; i < count; ++i) {
    out.emplace_back();
    MI_RETURN_IF_ERROR(SpillBucket::create(spill_, out.back()));
  }
  return Status::ok();
}

void OutlierJoin::noteError(Status status) {
  std::lock_guard lock(error_mutex_);
  if (error_.isOk()) error_ = std::move(status);
}

Status OutlierJoin::flush(Bucket& bucket, const char* data, size_t bytes) {
  written_ += bytes;
  return bucket.append(data, bytes);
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

Status OutlierJoin::finish(uint64_t outliers, const std::function<void(const char*, uint64_t, uint64_t)>& consume,
                           DereferenceStats& stats) {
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
  stats.face_blocks = face_buckets.size();
  MI_RETURN_IF_ERROR(regroup(outliers, face_block, face_buckets, consume));
  stats.joined_faces = outliers;
  stats.bytes_written += written_.load();
  return Status::ok();
}

Status OutlierJoin::resolve(uint64_t face_block, std::vector<std::unique_ptr<Bucket>>& face_buckets) {
  const uint64_t coordinate_bytes = 3 * uint64_t(mesh_.coordinateBytes());
  const uint64_t blocks = face_buckets.size();
  const uint64_t buffer_limit =
      std::clamp<uint64_t>(options_.ram_bytes / 2 / (uint64_t(threads_) * std::max<uint64_t>(blocks, 1)),
                           kMinBucketBuffer, kMaxBucketBuffer);
  PerThread<std::vector<std::vector<char>>> buffers([&] { return std::vector<std::vector<char>>(blocks); });
  std::vector<char> chunk;
  for (size_t k = 0; k < vertex_buckets_.size(); ++k) {
    Bucket& refs = *vertex_buckets_[k];
    if (refs.size() == 0) continue;
    const uint64_t first = uint64_t(k) * vertex_block_;
    const uint64_t count = std::min<uint64_t>(vertex_block_, mesh_.vertexCount() - first);
    // The references read the block at random: its pages are mapped in one call, read in place
    // (only the vertices referenced: few, when the faces are mostly served by the window), and
    // dropped once the bucket is read.
    mesh_.populateVertices(first, first + count - 1);
    MI_RETURN_IF_ERROR(refs.forEachChunk(options_.cancel, sizeof(uint64_t), chunk, [&](const char* data, uint64_t n) {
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
          const uint32_t v = uint32_t(first + (ref & kVertexMask));
          mesh_.copyCoordinates(v, out.data() + at + 4);
          if (options_.payload_bytes) options_.payload(v, out.data() + at + 4 + coordinate_bytes);
          if (out.size() >= buffer_limit) {
            Status s = flush(*face_buckets[fb], out.data(), out.size());
            out.clear();
            if (!s.isOk()) noteError(std::move(s));
          }
        }
      });
    }));
    mesh_.releaseVertices(first, first + count - 1);
    MI_RETURN_IF_ERROR(error_);
    // The references of this block are consumed: give their disk back.
    vertex_buckets_[k].reset();
  }
  for (auto& local : buffers)
    for (size_t b = 0; b < local.size(); ++b)
      if (!local[b].empty()) MI_RETURN_IF_ERROR(flush(*face_buckets[b], local[b].data(), local[b].size()));
  return Status::ok();
}

Status OutlierJoin::regroup(uint64_t outliers, uint64_t face_block, std::vector<std::unique_ptr<Bucket>>& face_buckets,
                            const std::function<void(const char*, uint64_t, uint64_t)>& consume) {
  const uint64_t coordinate_bytes = 3 * uint64_t(mesh_.coordinateBytes()), payload = options_.payload_bytes;
  std::vector<char> records, chunk;
  for (size_t fb = 0; fb < face_buckets.size(); ++fb) {
    const uint64_t first = uint64_t(fb) * face_block, count = std::min(face_block, outliers - first);
    records.resize(count * triangle_bytes_);
    Bucket& corners = *face_buckets[fb];
    MI_RETURN_IF_ERROR(corners.forEachChunk(options_.cancel, corner_bytes_, chunk, [&](const char* data, uint64_t n) {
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
    face_buckets[fb].reset();
    MI_RETURN_IF_ERROR(checkCancel(options_.cancel));
    consume(records.data(), first, count);
  }
  return Status::ok();
}

}  // namespace mi::ooc
