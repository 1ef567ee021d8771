#include "mi/ooc/windowed_mesh.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cstring>
#include <mutex>

#include "mi/parallel.h"

namespace mi::ooc {

namespace {

// Batches classified per step: their face pages stay mapped between the counting and the
// emitting loop (1.7 MB of `list uchar int` records), then are dropped.
constexpr size_t kChunkBatches = 256;
// Corners sampled per batch to place its window (every 16th face's first corner).
constexpr size_t kSampleStride = 16;
// One read fault maps up to a large folio (mapped_mesh.cpp).
constexpr uint64_t kFaultAroundBytes = uint64_t(2) << 20;

}  // namespace

WindowedMesh::WindowedMesh(const MappedMesh& mesh, uint64_t window_vertices) : mesh_(mesh) {
  resident_ = window_vertices >= mesh.vertexCount();
  window_ = uint32_t(std::min<uint64_t>(window_vertices, mesh.vertexCount()));
}

uint64_t WindowedMesh::indexBytes(uint64_t faces) {
  return (faces / kWindowBatchFaces + 2) * (sizeof(uint32_t) + sizeof(uint64_t));
}

uint64_t WindowedMesh::residentBytesPerWorker(const MappedMesh& mesh, uint64_t window_vertices, uint64_t batch_faces,
                                              uint32_t payload_bytes) {
  if (window_vertices >= mesh.vertexCount()) return mesh.residentWindowBytes(batch_faces);
  const uint64_t dereferenced = batch_faces * (9 * uint64_t(mesh.coordinateBytes()) + 3 * uint64_t(payload_bytes));
  return mesh.residentWindowBytes(batch_faces) + window_vertices * mesh.vertexStride() + dereferenced +
         4 * kFaultAroundBytes;
}

Status WindowedMesh::open(const MappedMesh& mesh, SpillManager& spill, const Options& options,
                          std::unique_ptr<WindowedMesh>& out, DereferenceStats& stats) {
  const auto start = std::chrono::steady_clock::now();
  std::unique_ptr<WindowedMesh> view(new WindowedMesh(mesh, std::max<uint64_t>(options.window_vertices, 1)));
  stats = DereferenceStats();
  stats.window_vertices = view->window_;
  if (!view->resident_) {
    // The kept attributes travel through the join as each corner's payload.
    DereferenceOptions dereference = options.dereference;
    dereference.payload_bytes = mesh.attributeLayout().stride();
    if (dereference.payload_bytes)
      dereference.payload = [&mesh](uint32_t v, char* out) { mesh.copyAttributes(v, reinterpret_cast<uint8_t*>(out)); };
    std::unique_ptr<OutlierJoin> join;
    MI_RETURN_IF_ERROR(OutlierJoin::create(mesh, spill, std::move(dereference), options.threads, join));
    uint64_t outliers = 0;
    view->cancel_ = options.dereference.cancel;
    MI_RETURN_IF_ERROR(view->classify(*join, outliers));
    MI_RETURN_IF_ERROR(join->finish(outliers, view->outliers_, stats));
  }
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  out = std::move(view);
  return Status::ok();
}

uint32_t WindowedMesh::placeWindow(size_t first, size_t count) const {
  std::array<uint32_t, kWindowBatchFaces / kSampleStride> sample;
  size_t n = 0;
  for (size_t i = 0; i < count; i += kSampleStride) {
    uint32_t v[3];
    if (mesh_.corners(first + i, v)) sample[n++] = v[0];
  }
  if (n == 0) return 0;
  std::nth_element(sample.begin(), sample.begin() + n / 2, sample.begin() + n);
  const uint64_t centre = sample[n / 2];
  const uint64_t latest = mesh_.vertexCount() - window_;
  return uint32_t(std::min(latest, centre - std::min<uint64_t>(centre, window_ / 2)));
}

Status WindowedMesh::classify(OutlierJoin& join, uint64_t& outliers) {
  const size_t faces = mesh_.triangleCount();
  const size_t batches = (faces + kWindowBatchFaces - 1) / kWindowBatchFaces;
  window_first_.assign(batches, 0);
  outliers_before_.assign(batches + 1, 0);
  std::vector<uint32_t> counts(kChunkBatches);
  std::mutex error_mutex;
  Status error;
  auto batchRange = [&](size_t b) {
    const size_t first = b * kWindowBatchFaces;
    return std::pair{first, std::min(faces, first + kWindowBatchFaces)};
  };
  for (size_t chunk = 0; chunk < batches; chunk += kChunkBatches) {
    MI_RETURN_IF_ERROR(checkCancel(cancel_));
    const size_t end = std::min(batches, chunk + kChunkBatches);
    // Count: place each batch's window and count the faces outside it.
    forEachRange(chunk, end, 8, [&](size_t lo, size_t hi) {
      for (size_t b = lo; b < hi; ++b) {
        const auto [first, last] = batchRange(b);
        mesh_.populateFaces(first, last - first);
        const uint32_t window = placeWindow(first, last - first);
        uint32_t n = 0;
        for (size_t f = first; f < last; ++f) {
          uint32_t v[3];
          if (mesh_.corners(f, v) && !inWindow(v, window)) ++n;
        }
        const bool mostly_outside = 2 * n > last - first;
        window_first_[b] = mostly_outside ? kNoWindow : window;
        counts[b - chunk] = mostly_outside ? uint32_t(last - first) : n;
      }
    });
    for (size_t b = chunk; b < end; ++b) outliers_before_[b + 1] = outliers_before_[b] + counts[b - chunk];
    // Emit: the corners of each outlier face, under its ordinal, to the join.
    forEachRange(chunk, end, 8, [&](size_t lo, size_t hi) {
      for (size_t b = lo; b < hi; ++b) {
        if (outliers_before_[b + 1] == outliers_before_[b]) continue;
        const auto [first, last] = batchRange(b);
        uint64_t ordinal = outliers_before_[b];
        for (size_t f = first; f < last; ++f) {
          uint32_t v[3];
          if (!mesh_.corners(f, v) || inWindow(v, window_first_[b])) continue;
          Status s = join.addFace(ordinal++, v);
          if (!s.isOk()) {
            std::lock_guard lock(error_mutex);
            if (error.isOk()) error = std::move(s);
          }
        }
      }
    });
    const size_t first = batchRange(chunk).first;
    mesh_.releaseFaces(first, batchRange(end - 1).second - first);
    MI_RETURN_IF_ERROR(error);
    MI_RETURN_IF_ERROR(mesh_.status());
  }
  outliers = outliers_before_[batches];
  return Status::ok();
}

uint64_t WindowedMesh::outliersBefore(size_t face) const {
  const size_t b = face / kWindowBatchFaces;
  uint64_t n = 0;
  for (size_t f = b * kWindowBatchFaces; f < face; ++f) {
    uint32_t v[3];
    if (mesh_.corners(f, v) && !inWindow(v, window_first_[b])) ++n;
  }
  return n;
}

void WindowedMesh::releaseSpan(VertexSpan& span) const {
  if (span.lo <= span.hi) mesh_.releaseVertices(span.lo, span.hi);
  span = VertexSpan();
}

template <class Served, class Dereferenced>
std::pair<uint64_t, uint64_t> WindowedMesh::walk(size_t first, size_t count, VertexSpan& span, Served&& served,
                                                 Dereferenced&& dereferenced) const {
  size_t batch = first / kWindowBatchFaces;
  uint64_t ordinal = outliers_before_[batch] + outliersBefore(first);
  const uint64_t first_ordinal = ordinal;
  for (size_t i = 0; i < count; ++i) {
    const size_t f = first + i;
    if (f % kWindowBatchFaces == 0) batch = f / kWindowBatchFaces;
    uint32_t v[3];
    // A bad face stops open() (classification reads every face), so every face has corners.
    if (!mesh_.corners(f, v)) continue;
    if (!inWindow(v, window_first_[batch])) {
      dereferenced(i, ordinal++);
      continue;
    }
    // The span is dropped whenever it would grow past W, so a worker never holds more than
    // one window's pages.
    const uint64_t lo = std::min({span.lo, uint64_t(v[0]), uint64_t(v[1]), uint64_t(v[2])});
    const uint64_t hi = std::max({span.hi, uint64_t(v[0]), uint64_t(v[1]), uint64_t(v[2])});
    if (span.lo <= span.hi && hi - lo >= window_) {
      releaseSpan(span);
      span.lo = std::min({v[0], v[1], v[2]});
      span.hi = std::max({v[0], v[1], v[2]});
    } else {
      span.lo = lo;
      span.hi = hi;
    }
    served(i, v);
  }
  return {first_ordinal, ordinal};
}

void WindowedMesh::triangles(size_t first, size_t count, Triangle* out) const {
  if (resident_) {
    mesh_.triangles(first, count, out);
    return;
  }
  mesh_.populateFaces(first, count);
  VertexSpan span;
  const auto [lo, end] = walk(
      first, count, span,
      [&](size_t i, const uint32_t(&v)[3]) {
        for (int c = 0; c < 3; ++c) out[i][c] = mesh_.position(v[c]);
      },
      [&](size_t i, uint64_t ordinal) { out[i] = outliers_->triangle(ordinal); });
  releaseSpan(span);
  if (end > lo) outliers_->release(lo, end - 1);
  mesh_.releaseFaces(first, count);
}

void WindowedMesh::cornerAttributes(size_t first, size_t count, uint8_t* out) const {
  const uint32_t stride = mesh_.attributeLayout().stride();
  if (resident_ || stride == 0) {
    mesh_.cornerAttributes(first, count, out);
    return;
  }
  mesh_.populateFaces(first, count);
  VertexSpan span;
  walk(
      first, count, span,
      [&](size_t i, const uint32_t(&v)[3]) {
        for (int c = 0; c < 3; ++c) mesh_.copyAttributes(v[c], out + (3 * i + size_t(c)) * stride);
      },
      [&](size_t i, uint64_t ordinal) { std::memcpy(out + 3 * i * stride, outliers_->payload(ordinal, 0), 3 * stride); });
}

}  // namespace mi::ooc
