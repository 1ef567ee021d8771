#include "mi/ooc/windowed_mesh.h"

#include <algorithm>
#include <array>
#include <bit>
#include <chrono>
#include <cstring>
#include <utility>

#include "mi/elapsed.h"
#include "mi/face_batch.h"

namespace mi::ooc {

namespace {

// Corners sampled per batch to place its window (every 16th face's first corner).
constexpr size_t kSampleStride = 16;
// One read fault maps up to a large folio (mapped_mesh.cpp).
constexpr uint64_t kFaultAroundBytes = uint64_t(2) << 20;
// Per worker and block, deferred faces are gathered up to this many bytes before they are
// appended to the block's bucket (fewer when there are many blocks, see bucketBufferBytes).
constexpr uint64_t kMaxBucketBuffer = uint64_t(64) << 10, kMinBucketBuffer = uint64_t(4) << 10;
// A deferred face in a block's bucket: its three vertex indices.
constexpr uint64_t kBlockFaceBytes = 3 * sizeof(uint32_t);
// A face read without the mapping (WindowedMesh::triangles) reads its corners' records in one
// pread when they lie within this many bytes, else one per corner.
constexpr uint64_t kSpanReadBytes = uint64_t(8) << 10;

// B: a power of two (a face's block is a shift of its index) whose pages take at most half of
// the workers' windows together: the block pass maps a block's pages instead of the windows,
// and reads its bucket into the other half (blockChunkBytes).
uint64_t blockVertices(const MappedMesh& mesh, uint64_t window_vertices, int threads) {
  const uint64_t most = std::max<uint64_t>(1, window_vertices * uint64_t(std::max(threads, 1)) / 2);
  return std::min<uint64_t>(std::bit_floor(most), std::bit_ceil(std::max<uint64_t>(mesh.vertexCount(), 1)));
}

// Bytes of a block's bucket read at once, and as much again for its faces sorted by sub-block.
uint64_t blockChunkBytes(const MappedMesh& mesh, uint64_t window_vertices, int threads) {
  const uint64_t windows = window_vertices * uint64_t(std::max(threads, 1)) * mesh.vertexStride();
  const uint64_t pages = blockVertices(mesh, window_vertices, threads) * mesh.vertexStride();
  return std::max(kBucketReadChunkBytes, (windows - std::min(windows, pages)) / 2);
}

// A block's faces are decoded sub-block by sub-block (the sub-block of their first corner):
// the vertices of a sub-block, at most this many bytes, stay in the core's cache while its
// faces read them in any order.
constexpr uint64_t kSubBlockBytes = uint64_t(256) << 10;

int subBlockShift(const MappedMesh& mesh) {
  return std::bit_width(std::max<uint64_t>(1, kSubBlockBytes / std::max<uint64_t>(mesh.vertexStride(), 1))) - 1;
}

uint64_t blockCount(const MappedMesh& mesh, uint64_t block_vertices) {
  return (mesh.vertexCount() + block_vertices - 1) / block_vertices;
}

// The buffers of one worker take at most its window's bytes (at least the minimum each).
uint64_t bucketBufferBytes(const MappedMesh& mesh, uint64_t window_vertices, uint64_t blocks) {
  return std::clamp<uint64_t>(window_vertices * mesh.vertexStride() / std::max<uint64_t>(blocks, 1), kMinBucketBuffer,
                              kMaxBucketBuffer);
}

// Per-thread scratch of the block and join passes: a range of decoded faces.
struct DecodeScratch {
  std::vector<Triangle> triangles;
  std::vector<uint8_t> attributes;
};

}  // namespace

WindowedMesh::WindowedMesh(const MappedMesh& mesh, SpillManager& spill, const Options& options)
    : mesh_(mesh), spill_(spill), options_(options) {
  const uint64_t window_vertices = std::max<uint64_t>(options.window_vertices, 1);
  resident_ = window_vertices >= mesh.vertexCount();
  window_ = uint32_t(std::min<uint64_t>(window_vertices, mesh.vertexCount()));
  block_vertices_ = blockVertices(mesh, window_, options.threads);
  block_shift_ = std::countr_zero(block_vertices_);
  bucket_buffer_bytes_ = bucketBufferBytes(mesh, window_, blockCount(mesh, block_vertices_));
  cancel_ = options.dereference.cancel;
}

uint64_t WindowedMesh::footprintBytes(const MappedMesh& mesh, uint64_t window_vertices, int threads,
                                      uint64_t batch_faces, uint64_t join_ram_bytes) {
  const uint64_t workers = uint64_t(std::max(threads, 1));
  if (window_vertices >= mesh.vertexCount())
    return mesh.vertexBytes() + workers * mesh.residentWindowBytes(batch_faces);
  const uint64_t window_bytes = window_vertices * mesh.vertexStride();
  const uint64_t block_vertices = blockVertices(mesh, window_vertices, threads);
  const uint64_t blocks = blockCount(mesh, block_vertices);
  const uint64_t buffers = blocks * bucketBufferBytes(mesh, window_vertices, blocks);
  const uint64_t decode = workers * kFaceBatch * (sizeof(Triangle) + 3 * uint64_t(mesh.attributeLayout().stride()));
  const uint64_t pass =
      workers * (mesh.residentWindowBytes(batch_faces) + window_bytes + 2 * kFaultAroundBytes + buffers) +
      join_ram_bytes / 2;
  const uint64_t block_pass = block_vertices * mesh.vertexStride() + 2 * kFaultAroundBytes +
                              2 * blockChunkBytes(mesh, window_vertices, threads) + decode;
  const uint64_t join = join_ram_bytes + decode;
  return std::max({pass, block_pass, join});
}

Status WindowedMesh::open(const MappedMesh& mesh, SpillManager& spill, const Options& options,
                          std::unique_ptr<WindowedMesh>& out) {
  std::unique_ptr<WindowedMesh> view(new WindowedMesh(mesh, spill, options));
  view->stats_.window_vertices = view->resident_ ? mesh.vertexCount() : view->window_;
  if (!view->resident_) {
    // The kept attributes travel through the join as each corner's payload.
    DereferenceOptions& dereference = view->options_.dereference;
    dereference.payload_bytes = mesh.attributeLayout().stride();
    if (dereference.payload_bytes)
      dereference.payload = [&mesh](uint32_t v, char* out) { mesh.copyAttributes(v, reinterpret_cast<uint8_t*>(out)); };
    MI_RETURN_IF_ERROR(OutlierJoin::create(mesh, spill, dereference, options.threads, view->join_));
    const uint64_t blocks = blockCount(mesh, view->block_vertices_);
    view->blocks_.resize(blocks);
    for (auto& b : view->blocks_) MI_RETURN_IF_ERROR(SpillBucket::create(spill, b));
  }
  out = std::move(view);
  return Status::ok();
}

DereferenceStats WindowedMesh::stats() const { return stats_; }

void WindowedMesh::noteError(Status status) const {
  std::lock_guard lock(error_mutex_);
  if (error_.isOk()) error_ = std::move(status);
}

uint32_t WindowedMesh::placeWindow(const uint32_t (*v)[3], const bool* ok, size_t count) const {
  std::array<uint32_t, kWindowBatchFaces / kSampleStride> sample;
  size_t n = 0;
  for (size_t i = 0; i < count; i += kSampleStride)
    if (ok[i]) sample[n++] = v[i][0];
  if (n == 0) return kNoWindow;
  std::nth_element(sample.begin(), sample.begin() + n / 2, sample.begin() + n);
  const uint64_t centre = sample[n / 2];
  const uint64_t latest = mesh_.vertexCount() - window_;
  return uint32_t(std::min(latest, centre - std::min<uint64_t>(centre, window_ / 2)));
}

void WindowedMesh::releaseSpan(VertexSpan& span) const {
  if (span.lo <= span.hi) mesh_.releaseVertices(span.lo, span.hi);
  span = VertexSpan();
}

template <class Served, class Outside>
void WindowedMesh::walk(size_t first, size_t count, Served&& served, Outside&& outside) const {
  uint32_t v[kWindowBatchFaces][3];
  bool ok[kWindowBatchFaces];
  VertexSpan span;
  for (size_t b = 0; b < count; b += kWindowBatchFaces) {
    const size_t n = std::min(kWindowBatchFaces, count - b);
    // The batch's corners once: they place the window, then say where each face goes.
    for (size_t i = 0; i < n; ++i) ok[i] = mesh_.corners(first + b + i, v[i]);
    uint32_t window = placeWindow(v, ok, n);
    size_t out = 0;
    for (size_t i = 0; i < n; ++i) out += ok[i] && !inWindow(v[i], window);
    if (2 * out > n) window = kNoWindow;
    for (size_t i = 0; i < n; ++i) {
      if (!ok[i]) continue;
      if (!inWindow(v[i], window)) {
        outside(b + i, v[i]);
        continue;
      }
      // The span is dropped whenever it would grow past W, so a worker never holds more than
      // one window's pages.
      const uint64_t lo = std::min({span.lo, uint64_t(v[i][0]), uint64_t(v[i][1]), uint64_t(v[i][2])});
      const uint64_t hi = std::max({span.hi, uint64_t(v[i][0]), uint64_t(v[i][1]), uint64_t(v[i][2])});
      if (span.lo <= span.hi && hi - lo >= window_) {
        releaseSpan(span);
        span.lo = std::min({v[i][0], v[i][1], v[i][2]});
        span.hi = std::max({v[i][0], v[i][1], v[i][2]});
      } else {
        span.lo = lo;
        span.hi = hi;
      }
      served(b + i, v[i]);
    }
  }
  releaseSpan(span);
}

void WindowedMesh::readCorners(const uint32_t (&v)[3], std::vector<char>& buffer, const char* (&records)[3]) const {
  const uint64_t stride = mesh_.vertexStride();
  const uint32_t lo = std::min({v[0], v[1], v[2]}), hi = std::max({v[0], v[1], v[2]});
  if (uint64_t(hi - lo + 1) * stride <= kSpanReadBytes) {
    buffer.resize(size_t(hi - lo + 1) * stride);
    (void)mesh_.readVertices(lo, hi - lo + 1, buffer.data());
    for (int c = 0; c < 3; ++c) records[c] = buffer.data() + (v[c] - lo) * stride;
    return;
  }
  buffer.resize(3 * stride);
  for (int c = 0; c < 3; ++c) {
    (void)mesh_.readVertices(v[c], 1, buffer.data() + c * stride);
    records[c] = buffer.data() + c * stride;
  }
}

void WindowedMesh::triangles(size_t first, size_t count, Triangle* out) const {
  if (resident_) {
    mesh_.triangles(first, count, out);
    return;
  }
  std::fill(out, out + count, Triangle{});  // a bad face gives a degenerate triangle, as MappedMesh
  mesh_.populateFaces(first, count);
  std::vector<char> buffer;
  walk(
      first, count,
      [&](size_t i, const uint32_t(&v)[3]) {
        for (int c = 0; c < 3; ++c) out[i][c] = mesh_.position(v[c]);
      },
      [&](size_t i, const uint32_t(&v)[3]) {
        const char* records[3];
        readCorners(v, buffer, records);
        for (int c = 0; c < 3; ++c) out[i][c] = mesh_.positionOf(records[c]);
      });
  mesh_.releaseFaces(first, count);
}

void WindowedMesh::cornerAttributes(size_t first, size_t count, uint8_t* out) const {
  const uint32_t stride = mesh_.attributeLayout().stride();
  if (resident_ || stride == 0) {
    mesh_.cornerAttributes(first, count, out);
    return;
  }
  std::memset(out, 0, count * 3 * stride);
  mesh_.populateFaces(first, count);
  std::vector<char> buffer;
  walk(
      first, count,
      [&](size_t i, const uint32_t(&v)[3]) {
        for (int c = 0; c < 3; ++c) mesh_.copyAttributes(v[c], out + (3 * i + size_t(c)) * stride);
      },
      [&](size_t i, const uint32_t(&v)[3]) {
        const char* records[3];
        readCorners(v, buffer, records);
        for (int c = 0; c < 3; ++c) mesh_.copyAttributesOf(records[c], out + (3 * i + size_t(c)) * stride);
      });
  mesh_.releaseFaces(first, count);
}

void WindowedMesh::defer(const uint32_t (&v)[3]) const {
  Pending& pending = pending_.local();
  const uint32_t block = v[0] >> block_shift_;
  if ((v[1] >> block_shift_) != block || (v[2] >> block_shift_) != block) {
    pending.spanning.push_back({v[0], v[1], v[2]});
    return;
  }
  if (pending.blocks.empty()) pending.blocks.resize(blocks_.size());
  std::vector<uint32_t>& buffer = pending.blocks[block];
  buffer.insert(buffer.end(), v, v + 3);
  if (buffer.size() * sizeof(uint32_t) >= bucket_buffer_bytes_) {
    const size_t bytes = buffer.size() * sizeof(uint32_t);
    Status s = blocks_[block]->append(reinterpret_cast<const char*>(buffer.data()), bytes);
    block_bytes_ += bytes;
    buffer.clear();
    if (!s.isOk()) noteError(std::move(s));
  }
}

size_t WindowedMesh::passTriangles(size_t first, size_t count, Triangle* out, uint8_t* attributes) const {
  if (resident_) return MeshView::passTriangles(first, count, out, attributes);
  const uint32_t stride = attributes ? mesh_.attributeLayout().stride() : 0;
  mesh_.populateFaces(first, count);
  size_t served = 0, outside = 0;
  walk(
      first, count,
      [&](size_t, const uint32_t(&v)[3]) {
        for (int c = 0; c < 3; ++c) out[served][c] = mesh_.position(v[c]);
        if (stride)
          for (int c = 0; c < 3; ++c) mesh_.copyAttributes(v[c], attributes + (3 * served + size_t(c)) * stride);
        ++served;
      },
      [&](size_t, const uint32_t(&v)[3]) {
        defer(v);
        ++outside;
      });
  mesh_.releaseFaces(first, count);
  outliers_ += outside;
  // The join's ordinals are dense: this range's spanning faces take the next ones.
  Pending& pending = pending_.local();
  if (!pending.spanning.empty()) {
    const uint64_t ordinal = joined_.fetch_add(pending.spanning.size());
    for (size_t i = 0; i < pending.spanning.size(); ++i) {
      const uint32_t v[3] = {pending.spanning[i][0], pending.spanning[i][1], pending.spanning[i][2]};
      Status s = join_->addFace(ordinal + i, v);
      if (!s.isOk()) noteError(std::move(s));
    }
    pending.spanning.clear();
  }
  return served;
}

Status WindowedMesh::drainBlocks(const FaceBlockConsumer& consume) const {
  const uint32_t stride = mesh_.attributeLayout().stride();
  const uint64_t chunk_bytes = blockChunkBytes(mesh_, window_, options_.threads);
  const int sub_shift = std::min(subBlockShift(mesh_), block_shift_);
  std::vector<uint32_t> counts(size_t(1) << (block_shift_ - sub_shift)), sorted;
  PerThread<DecodeScratch> scratch;
  std::vector<char> chunk;
  for (size_t k = 0; k < blocks_.size(); ++k) {
    SpillBucket& bucket = *blocks_[k];
    if (bucket.size() == 0) continue;
    const uint64_t lo = uint64_t(k) * block_vertices_,
                   hi = std::min<uint64_t>(mesh_.vertexCount(), lo + block_vertices_) - 1;
    // The block's faces read its vertices at random: one call maps all their pages.
    mesh_.populateVertices(lo, hi);
    MI_RETURN_IF_ERROR(bucket.forEachChunk(
        cancel_, kBlockFaceBytes, chunk,
        [&](const char* data, uint64_t n) {
          // A counting sort by sub-block, so that the faces read one sub-block's vertices at a time.
          std::fill(counts.begin(), counts.end(), 0);
          const uint32_t* faces = reinterpret_cast<const uint32_t*>(data);
          for (uint64_t i = 0; i < n; ++i) ++counts[(faces[3 * i] - lo) >> sub_shift];
          uint32_t sum = 0;
          for (uint32_t& c : counts) sum += std::exchange(c, sum);  // counts become starts
          sorted.resize(3 * n);
          for (uint64_t i = 0; i < n; ++i) {
            const uint32_t at = 3 * counts[(faces[3 * i] - lo) >> sub_shift]++;
            sorted[at] = faces[3 * i];
            sorted[at + 1] = faces[3 * i + 1];
            sorted[at + 2] = faces[3 * i + 2];
          }
          forEachRange(0, n, kFaceBatch, [&](size_t a, size_t b) {
            DecodeScratch& s = scratch.local();
            s.triangles.resize(b - a);
            if (stride) s.attributes.resize((b - a) * 3 * stride);
            for (size_t i = a; i < b; ++i) {
              const uint32_t* v = sorted.data() + 3 * i;
              for (int c = 0; c < 3; ++c) s.triangles[i - a][c] = mesh_.position(v[c]);
              if (stride)
                for (int c = 0; c < 3; ++c)
                  mesh_.copyAttributes(v[c], s.attributes.data() + (3 * (i - a) + size_t(c)) * stride);
            }
            consume({s.triangles.data(), stride ? s.attributes.data() : nullptr, b - a});
          });
        },
        chunk_bytes));
    mesh_.releaseVertices(lo, hi);
    // Read back: its disk is given back, and a later pass gets a new file.
    MI_RETURN_IF_ERROR(SpillBucket::create(spill_, blocks_[k]));
  }
  return Status::ok();
}

Status WindowedMesh::drainJoin(const FaceBlockConsumer& consume) const {
  const uint64_t joined = joined_.exchange(0);
  const uint32_t stride = mesh_.attributeLayout().stride();
  const int coordinate_bytes = mesh_.coordinateBytes();
  const uint64_t record_bytes = join_->triangleBytes(), coordinates = 9 * uint64_t(coordinate_bytes);
  PerThread<DecodeScratch> scratch;
  std::unique_ptr<OutlierJoin> join = std::move(join_);
  Status status = join->finish(
      joined,
      [&](const char* records, uint64_t, uint64_t count) {
        forEachRange(0, count, kFaceBatch, [&](size_t a, size_t b) {
          DecodeScratch& s = scratch.local();
          s.triangles.resize(b - a);
          if (stride) s.attributes.resize((b - a) * 3 * stride);
          for (size_t i = a; i < b; ++i) {
            const char* r = records + i * record_bytes;
            s.triangles[i - a] = OutlierJoin::decodeTriangle(r, coordinate_bytes);
            if (stride) std::memcpy(s.attributes.data() + (i - a) * 3 * stride, r + coordinates, 3 * stride);
          }
          consume({s.triangles.data(), stride ? s.attributes.data() : nullptr, b - a});
        });
      },
      stats_);
  join.reset();
  MI_RETURN_IF_ERROR(status);
  // A later pass gets a new join.
  return OutlierJoin::create(mesh_, spill_, options_.dereference, options_.threads, join_);
}

Status WindowedMesh::finishPass(const FaceBlockConsumer& consume) const {
  if (resident_) return Status::ok();
  const auto start = std::chrono::steady_clock::now();
  // A bad face stops the run before anything deferred is read.
  MI_RETURN_IF_ERROR(mesh_.status());
  for (Pending& pending : pending_)
    for (size_t k = 0; k < pending.blocks.size(); ++k) {
      std::vector<uint32_t>& buffer = pending.blocks[k];
      if (buffer.empty()) continue;
      const size_t bytes = buffer.size() * sizeof(uint32_t);
      block_bytes_ += bytes;
      Status s = blocks_[k]->append(reinterpret_cast<const char*>(buffer.data()), bytes);
      buffer = {};
      if (!s.isOk()) noteError(std::move(s));
    }
  {
    std::lock_guard lock(error_mutex_);
    MI_RETURN_IF_ERROR(error_);
  }
  stats_ = DereferenceStats();
  stats_.window_vertices = window_;
  stats_.outlier_faces = outliers_.exchange(0);
  stats_.vertex_blocks = blocks_.size();
  stats_.bytes_written = block_bytes_.exchange(0);
  MI_RETURN_IF_ERROR(drainBlocks(consume));
  MI_RETURN_IF_ERROR(drainJoin(consume));
  stats_.seconds = secondsSince(start);
  return Status::ok();
}

}  // namespace mi::ooc
