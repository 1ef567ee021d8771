// External dereferencing of the faces of an indexed mesh whose corners lie in two or more
// vertex blocks (windowed_mesh.h serves the others from its vertex window or per block): a bucketed hash join with
// sequential I/O only, after Lindstrom 2000 ("Out-of-core simplification of large polygonal models", which turns
// indexed faces into coordinate triples before streaming them) and the partitioned joins of external-memory databases.
//
//   1. partition: each corner reference (outlier ordinal, corner, vertex) goes to the bucket
//      file of its vertex block (addFace, called during the discretizer's pass);
//   2. resolve: per vertex block, the block's pages of the mapped vertex array are mapped, its
//      bucket is read front to back, and each corner becomes a resolved corner appended to the
//      bucket file of its face block (a run of outlier ordinals);
//   3. regroup: per face block, its resolved corners are scattered into the block's triangle
//      records in RAM, which go straight to the consumer (the discretizer), never to disk.
// Every file is written by appends and read front to back once, whatever the order of the
// faces or of the vertices; the files are unnamed (SpillManager::createUnnamedFile), so nothing
// is left behind on any exit.
//
// Records, little-endian, packed (P = payload bytes per vertex, C = coordinate bytes, 4 or 8):
//   corner reference  uint64: (3 * ordinal + corner) << 28 | vertex offset in its block
//   resolved corner   uint32 corner slot in its face block, C x 3 coordinates, P payload bytes
//   triangle          C x 3 coordinates of corners 0, 1, 2, then their P payload bytes each
// The coordinates are the input's stored bytes, so a dereferenced face decodes to exactly the
// triangle the resident vertex array gives.
//
// Vertex attributes: a per-vertex payload of P opaque bytes (DereferenceOptions::payload_bytes
// and ::payload) travels with the coordinates of each corner; P = 0 when the input has no
// attributes or they are not wanted. Nothing here interprets it.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <vector>

#include "mi/cancel.h"
#include "mi/ooc/mapped_mesh.h"
#include "mi/ooc/spill_slab_store.h"
#include "mi/parallel.h"
#include "mi/status.h"

namespace mi::ooc {

struct DereferenceStats {
  uint64_t window_vertices = 0;  ///< vertices of the resident window (the vertex count: no window)
  uint64_t outlier_faces = 0;    ///< faces the window does not serve: per vertex block, or joined
  uint64_t joined_faces = 0;     ///< outlier faces whose corners span vertex blocks, through the join
  uint64_t vertex_blocks = 0;
  uint64_t face_blocks = 0;    ///< of the join
  uint64_t bytes_written = 0;  ///< to disk: block faces, the join's references and resolved corners
  double seconds = 0;          ///< the deferred faces' blocks and the join, discretizer included
};

struct DereferenceOptions {
  uint64_t ram_bytes = 0;  ///< RAM the join may hold at once (vertex or face block and buffers)
  uint32_t payload_bytes = 0;
  /// Writes the payload_bytes of vertex `v` to `out`; required when payload_bytes > 0.
  std::function<void(uint32_t v, char* out)> payload;
  /// Checked per chunk of work (may be null): the classification and the join then return
  /// kCancelled.
  const CancelToken* cancel = nullptr;
};

/// Bytes a bucket file is read back in at once by default (SpillBucket::forEachChunk).
inline constexpr uint64_t kBucketReadChunkBytes = uint64_t(4) << 20;

/// An unnamed spill file that workers append to concurrently (the space claimed with an atomic
/// add, then written with pwrite), read back front to back once, then discarded.
class SpillBucket {
 public:
  /// The file in `spill`'s directory (SpillManager::createUnnamedFile); `spill` outlives it.
  static Status create(SpillManager& spill, std::unique_ptr<SpillBucket>& out);
  ~SpillBucket();
  SpillBucket(const SpillBucket&) = delete;
  SpillBucket& operator=(const SpillBucket&) = delete;

  /// Appends `bytes` at the end, charged to the spill's disk cap. Thread-safe; the appends of
  /// different threads land in any order.
  Status append(const char* data, size_t bytes);
  uint64_t size() const { return size_.load(); }
  /// Reads the whole file in chunks of whole records of `record_bytes` (at most `chunk_bytes`
  /// each, at least one record) and calls body(records, count) on each; kCancelled between
  /// chunks once `cancel` is requested.
  Status forEachChunk(const CancelToken* cancel, uint64_t record_bytes, std::vector<char>& chunk,
                      const std::function<void(const char*, uint64_t)>& body,
                      uint64_t chunk_bytes = kBucketReadChunkBytes) const;
  /// Closes the file and gives its bytes back to the disk cap.
  void discard();

 private:
  explicit SpillBucket(SpillManager& spill) : spill_(spill) {}
  SpillManager& spill_;
  File file_;
  std::atomic<uint64_t> size_{0};
};

class OutlierJoin {
 public:
  /// `mesh` is an indexed PLY; `spill` holds the files and charges them to its disk cap.
  /// Call create(), which makes the bucket files.
  static Status create(const MappedMesh& mesh, SpillManager& spill, DereferenceOptions options, int threads,
                       std::unique_ptr<OutlierJoin>& out);
  ~OutlierJoin();
  OutlierJoin(const OutlierJoin&) = delete;
  OutlierJoin& operator=(const OutlierJoin&) = delete;

  /// RAM the join holds at most for `threads` workers besides what options.ram_bytes bounds:
  /// per worker one buffer per bucket, for the fewest buckets the smallest blocks allow.
  static uint64_t minimumRamBytes(int threads);

  /// Phase 1: the corners `v` of outlier face `ordinal` (ordinals dense from 0). Thread-safe.
  Status addFace(uint64_t ordinal, const uint32_t (&v)[3]);
  /// Bytes of a triangle record handed to finish()'s consumer.
  uint64_t triangleBytes() const { return triangle_bytes_; }
  /// Phases 2 and 3 for `outliers` faces (every ordinal below it added): each face block, once
  /// its records are complete in RAM, goes to consume(records, first, count) (triangle records
  /// of ordinals [first, first + count), called from this thread). The join's files are closed
  /// when it returns. Adds its figures to `stats`.
  Status finish(uint64_t outliers, const std::function<void(const char*, uint64_t, uint64_t)>& consume,
                DereferenceStats& stats);
  /// The triangle of a triangle record (its payload follows the 9 coordinates).
  static Triangle decodeTriangle(const char* record, int coordinate_bytes);

 private:
  using Bucket = SpillBucket;
  Status flush(Bucket& bucket, const char* data, size_t bytes);
  void noteError(Status status);
  Status resolve(uint64_t face_block_faces, std::vector<std::unique_ptr<Bucket>>& face_buckets);
  Status regroup(uint64_t outliers, uint64_t face_block_faces, std::vector<std::unique_ptr<Bucket>>& face_buckets,
                 const std::function<void(const char*, uint64_t, uint64_t)>& consume);
  Status newBuckets(size_t count, std::vector<std::unique_ptr<Bucket>>& out);
  OutlierJoin(const MappedMesh& mesh, SpillManager& spill, DereferenceOptions options, int threads);

  const MappedMesh& mesh_;
  SpillManager& spill_;
  DereferenceOptions options_;
  int threads_;
  uint64_t vertex_block_ = 0;  ///< vertices per block
  uint64_t corner_bytes_ = 0, triangle_bytes_ = 0;
  uint64_t bucket_buffer_bytes_ = 0;
  std::vector<std::unique_ptr<Bucket>> vertex_buckets_;
  PerThread<std::vector<std::vector<uint64_t>>> references_;  ///< per worker, per vertex block
  std::atomic<uint64_t> written_{0};
  Status error_;
  std::mutex error_mutex_;
};

}  // namespace mi::ooc
