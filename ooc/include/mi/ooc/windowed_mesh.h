// The MeshView of an indexed binary PLY under a RAM budget: a resident vertex window serves
// the faces of a scan-ordered file, the external join (external_dereference.h) the others.
//
// A scanner writes a mesh patch by patch, so consecutive faces reference a sliding range of the
// vertex array. The faces are cut into batches of kWindowBatchFaces; each batch gets a window of
// W vertices centred on the median of a sample of its corners, placed by a classification pass
// over the face indices before the run (one sequential read of the face records). A face whose
// three corners lie in its batch's window is decoded from the mapped vertex array, whose pages
// are dropped behind each worker (at most W vertices' pages resident per worker); the others,
// the outlier faces, are dereferenced by the join into coordinate triples, which the view reads
// at their place in face order, with the corners' vertex attributes the join carried beside the
// coordinates. Which path a face takes depends on W, never the triangle or the attributes it
// gives: both give the stored bytes exactly, so outputs do not depend on the budget.
//
// A scan-ordered file has few outliers (faces on patch borders). A batch with fewer than half
// of its faces in its window gets no window at all: its faces would read the window's pages at
// random, which costs more than the join's sequential passes. A file with shuffled faces thus
// goes through the join whole. When W covers the whole vertex
// array, every face is served from it and nothing is classified or written.
#pragma once

#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "mi/mesh_view.h"
#include "mi/ooc/external_dereference.h"
#include "mi/ooc/mapped_mesh.h"
#include "mi/ooc/spill_slab_store.h"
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

  /// Classifies the faces of `mesh` (an indexed PLY) and dereferences the outliers. Fails with
  /// the kParseError of mesh.status() naming the file, byte offset and face of the first bad
  /// face, or the join's I/O errors. `mesh` and `spill` outlive the view.
  static Status open(const MappedMesh& mesh, SpillManager& spill, const Options& options,
                     std::unique_ptr<WindowedMesh>& out, DereferenceStats& stats);

  size_t triangleCount() const override { return mesh_.triangleCount(); }
  /// Thread-safe; releases the pages it mapped (faces, vertex window, dereferenced faces).
  void triangles(size_t first, size_t count, Triangle* out) const override;
  /// The bounds of the vertex array (MappedMesh::knownBounds).
  std::optional<Aabb> knownBounds() const override { return mesh_.knownBounds(); }
  /// The mapped mesh's kept vertex attributes (MappedMesh::keepAttributes, called before open()).
  const AttributeLayout& attributeLayout() const override { return mesh_.attributeLayout(); }
  /// The corners' attributes, from the window or from the payload the join carried beside the
  /// coordinates: the same bytes either way. Leaves the last pages it mapped for triangles(),
  /// called next for the same faces, to release.
  void cornerAttributes(size_t first, size_t count, uint8_t* out) const override;

  /// RAM of the per-batch index (window starts, outlier counts) of a file of `faces` faces.
  static uint64_t indexBytes(uint64_t faces);
  /// Most pages one worker keeps mapped while it decodes `batch_faces` faces with a window of
  /// `window_vertices`: face records, the window's vertices, dereferenced records, each with a
  /// fault-around window on either side.
  static uint64_t residentBytesPerWorker(const MappedMesh& mesh, uint64_t window_vertices, uint64_t batch_faces,
                                         uint32_t payload_bytes);

 private:
  WindowedMesh(const MappedMesh& mesh, uint64_t window_vertices);
  Status classify(OutlierJoin& join, uint64_t& outliers);
  /// Window start of batch `b` from its faces' corners (sampled median).
  uint32_t placeWindow(size_t first, size_t count) const;
  bool inWindow(const uint32_t (&v)[3], uint32_t window) const {
    return window != kNoWindow && v[0] - window < window_ && v[1] - window < window_ && v[2] - window < window_;
  }
  /// The window start of a batch whose faces all go to the join.
  static constexpr uint32_t kNoWindow = UINT32_MAX;
  /// Outlier faces among [batch start, face) of the batch holding `face`.
  uint64_t outliersBefore(size_t face) const;
  /// The vertices [lo, hi] whose pages a walk has mapped (empty when lo > hi).
  struct VertexSpan {
    uint64_t lo = UINT64_MAX, hi = 0;
  };
  /// Visits faces [first, first + count) in order: served(i, v) for a face its batch's window
  /// serves, dereferenced(i, ordinal) for an outlier; returns [first, end) of the ordinals seen.
  template <class Served, class Dereferenced>
  std::pair<uint64_t, uint64_t> walk(size_t first, size_t count, VertexSpan& span, Served&& served,
                                     Dereferenced&& dereferenced) const;
  void releaseSpan(VertexSpan& span) const;

  const MappedMesh& mesh_;
  uint32_t window_ = 0;  ///< W (when not resident)
  bool resident_ = false;
  std::vector<uint32_t> window_first_;      ///< per batch
  std::vector<uint64_t> outliers_before_;   ///< per batch: outliers in the batches before it
  std::unique_ptr<DereferencedFaces> outliers_;
  const CancelToken* cancel_ = nullptr;
};

}  // namespace mi::ooc
