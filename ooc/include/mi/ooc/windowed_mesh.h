// The MeshView of an indexed binary PLY under a RAM budget: a resident vertex window serves
// the faces of a scan-ordered file during the discretizer's pass, the others are deferred and
// given after it, per vertex block or through the external join (external_dereference.h).
//
// A scanner writes a mesh patch by patch, so consecutive faces reference a sliding range of the
// vertex array. In the discretizer's pass (passTriangles) the faces are cut into batches of
// kWindowBatchFaces; each batch gets a window of W vertices centred on the median of a sample
// of its corners. A face whose three corners lie in its batch's window is decoded from the
// mapped vertex array, whose pages are dropped behind each worker (at most W vertices' pages
// resident per worker). The others, the outlier faces, are deferred:
//   - a face whose corners lie in one vertex block (the vertex array cut into blocks of B
//     vertices, a power of two, B <= threads x W / 2) goes to that block's bucket file as its
//     three indices (12 bytes);
//   - a face whose corners span two blocks goes to the join, which dereferences it into
//     coordinate triples with the corners' vertex attributes beside them.
// finishPass() then maps each block's vertex pages in turn, reads its bucket front to back in
// chunks (the other half of the windows' share), sorts each chunk's faces by sub-block of 256 KiB
// of vertices (a counting sort: the faces then read the vertices from the core's cache, not at
// random across the block) and hands them to the discretizer, then runs the join, whose face blocks go to the
// discretizer from RAM. Which path a face takes depends on W, never the triangle or the
// attributes it gives: all give the stored bytes exactly, so outputs do not depend on the budget
// (the discretizer's records do not depend on the order of the faces).
//
// A scan-ordered file has few outliers (faces on patch borders) and writes little. A batch with
// fewer than half of its faces in its window gets no window at all: its faces would read the
// window's pages at random, which costs more than the block pass. A file with shuffled faces
// thus goes through the block pass whole: 12 bytes per face written and read back once. When W
// covers the whole vertex array, every face is served from it and nothing is deferred.
//
// triangles() and cornerAttributes() (the samplers of the run planner, tests) give any range
// at once: corners outside the batch's window are read with pread, without mapping their pages.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <utility>
#include <vector>

#include "mi/mesh_view.h"
#include "mi/ooc/external_dereference.h"
#include "mi/ooc/mapped_mesh.h"
#include "mi/ooc/spill_slab_store.h"
#include "mi/parallel.h"
#include "mi/status.h"

namespace mi::ooc {

class WindowedMesh final : public MeshView {
 public:
  static constexpr size_t kWindowBatchFaces = 512;

  struct Options {
    /// Vertices of the window W; at least the vertex count keeps the whole array resident.
    uint64_t window_vertices = 0;
    DereferenceOptions dereference;
    int threads = 1;
  };

  /// The view over `mesh` (an indexed PLY): creates the bucket files and the join when the
  /// window does not hold the whole vertex array. Fails with the spill directory's I/O errors.
  /// `mesh` and `spill` outlive the view. A bad face (not a triangle, a missing vertex) is found
  /// by the pass and reported by mesh.status() (naming the file, byte offset and face).
  static Status open(const MappedMesh& mesh, SpillManager& spill, const Options& options,
                     std::unique_ptr<WindowedMesh>& out);

  size_t triangleCount() const override { return mesh_.triangleCount(); }
  /// Thread-safe; releases the pages it mapped (faces, vertex window).
  void triangles(size_t first, size_t count, Triangle* out) const override;
  /// The bounds of the vertex array (MappedMesh::knownBounds).
  std::optional<Aabb> knownBounds() const override { return mesh_.knownBounds(); }
  /// The mapped mesh's kept vertex attributes (MappedMesh::keepAttributes, called before open()).
  const AttributeLayout& attributeLayout() const override { return mesh_.attributeLayout(); }
  /// The corners' attributes, read as triangles() reads the positions.
  void cornerAttributes(size_t first, size_t count, uint8_t* out) const override;
  /// The faces of the range its windows serve; defers the others (see above). Thread-safe.
  size_t passTriangles(size_t first, size_t count, Triangle* out, uint8_t* attributes) const override;
  /// The deferred faces: per vertex block, then the join's. Fails with mesh.status() when the
  /// pass met a bad face, the spill files' I/O errors, kCancelled.
  Status finishPass(const FaceBlockConsumer& consume) const override;

  /// The figures of the last pass (window, outliers, blocks, bytes written, seconds).
  DereferenceStats stats() const;

  /// Most RAM the view takes at once (pages mapped and buffers) with a window of
  /// `window_vertices` per worker, `batch_faces` faces per worker's batch and the join's RAM
  /// `join_ram_bytes` (options.dereference.ram_bytes), the largest of its three phases: the
  /// pass (per worker its face pages, its window's pages and its bucket buffers, plus the join's
  /// reference buffers, at most half its RAM), the block pass (a block's vertex pages, a read
  /// chunk, the decoded faces), the join (its RAM, the decoded faces). Each mapped range is
  /// counted with a fault-around window on either side.
  static uint64_t footprintBytes(const MappedMesh& mesh, uint64_t window_vertices, int threads, uint64_t batch_faces,
                                 uint64_t join_ram_bytes);

 private:
  WindowedMesh(const MappedMesh& mesh, SpillManager& spill, const Options& options);
  /// Window start of a batch from its faces' corners (sampled median); kNoWindow for none.
  uint32_t placeWindow(const uint32_t (*v)[3], const bool* ok, size_t count) const;
  bool inWindow(const uint32_t (&v)[3], uint32_t window) const {
    return window != kNoWindow && v[0] - window < window_ && v[1] - window < window_ && v[2] - window < window_;
  }
  /// The window start of a batch whose faces all go to the deferred paths.
  static constexpr uint32_t kNoWindow = UINT32_MAX;
  /// The vertices [lo, hi] whose pages a walk has mapped (empty when lo > hi).
  struct VertexSpan {
    uint64_t lo = UINT64_MAX, hi = 0;
  };
  /// Visits faces [first, first + count) batch by batch: served(i, v) for a face whose corners
  /// lie in its batch's window (their pages mapped, the span dropped whenever it would grow past
  /// W), outside(i, v) for the others; bad faces are skipped (status() set).
  template <class Served, class Outside>
  void walk(size_t first, size_t count, Served&& served, Outside&& outside) const;
  void releaseSpan(VertexSpan& span) const;
  /// The records of the corners `v` read with pread into `buffer` (records[c] points at v[c]'s).
  void readCorners(const uint32_t (&v)[3], std::vector<char>& buffer, const char* (&records)[3]) const;
  void defer(const uint32_t (&v)[3]) const;
  void noteError(Status status) const;
  /// Faces of the block buckets and the join, to `consume`.
  Status drainBlocks(const FaceBlockConsumer& consume) const;
  Status drainJoin(const FaceBlockConsumer& consume) const;

  const MappedMesh& mesh_;
  SpillManager& spill_;
  Options options_;
  uint32_t window_ = 0;  ///< W (when not resident)
  bool resident_ = false;
  uint64_t block_vertices_ = 0;       ///< B, a power of two
  int block_shift_ = 0;               ///< log2(B)
  uint64_t bucket_buffer_bytes_ = 0;  ///< per worker and block
  // Replaced by new files once a pass has read them back (finishPass is const, as MeshView's).
  mutable std::vector<std::unique_ptr<SpillBucket>> blocks_;
  mutable std::unique_ptr<OutlierJoin> join_;
  /// Per worker: the faces waiting for each block's bucket (three indices each), and the faces
  /// of its current range that span blocks.
  struct Pending {
    std::vector<std::vector<uint32_t>> blocks;
    std::vector<std::array<uint32_t, 3>> spanning;
  };
  mutable PerThread<Pending> pending_;
  mutable std::atomic<uint64_t> outliers_{0}, joined_{0}, block_bytes_{0};
  mutable std::mutex error_mutex_;
  mutable Status error_;
  mutable DereferenceStats stats_;
  const CancelToken* cancel_ = nullptr;
};

}  // namespace mi::ooc
