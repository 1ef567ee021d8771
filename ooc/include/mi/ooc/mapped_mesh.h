// A memory-mapped binary PLY or binary STL file: faces are decoded straight from the mapping,
// front to back, and the pages of every batch are dropped from the process (madvise
// MADV_DONTNEED) once decoded, so resident input pages stay within a window per worker instead
// of growing to the file size.
//
// As a MeshView it serves an STL, or an indexed PLY whose whole vertex array may stay resident.
// An indexed PLY under a budget is served by WindowedMesh (windowed_mesh.h), which uses the
// face and vertex accessors below; see docs/memory_model.md.
#pragma once

#include <atomic>
#include <cstdint>
#include <cstring>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "mi/mesh_view.h"
#include "mi/ooc/file_io.h"
#include "mi/status.h"

namespace mi::ooc {

class MappedMesh final : public MeshView {
 public:
  /// Maps `path`. Handles binary little-endian PLY whose faces are all triangles (an integer
  /// list, e.g. `list uchar int`, `list uchar uint`, `list int int`, checked through the file
  /// size; other fixed-size properties and elements are skipped) with float or double x, y, z,
  /// and binary STL. The PLY header is parsed by the in-RAM reader's parser, so a malformed
  /// header fails here with the same kParseError naming its line. Fails with kUnsupported for
  /// any other file (the caller then reads it with readMesh), kIoError naming the path when it
  /// cannot be opened or mapped.
  static Status open(const std::string& path, std::unique_ptr<MappedMesh>& out);
  /// The same for the file open on `fd` (still the caller's to close; the mapping outlives
  /// it), named `name` in messages: a decompressed input on the spill disk.
  static Status open(int fd, const std::string& name, std::unique_ptr<MappedMesh>& out);
  ~MappedMesh() override;
  MappedMesh(const MappedMesh&) = delete;
  MappedMesh& operator=(const MappedMesh&) = delete;

  size_t triangleCount() const override { return face_count_; }
  /// STL: the bounds of the face records' float corners; PLY: the bounds of the vertex array,
  /// referenced or not (the rule every reader follows, docs/memory_model.md). One parallel pass
  /// without decoding triangles. nullopt when a coordinate is not finite: for STL the generic
  /// scan then names the triangle; for PLY status() names the vertex.
  std::optional<Aabb> knownBounds() const override;
  /// Decodes faces [first, first + count) and releases their pages. Thread-safe. A face that
  /// is not a triangle or references a missing vertex yields a degenerate triangle and sets
  /// status() (the first such face by index wins, so the message is deterministic).
  void triangles(size_t first, size_t count, Triangle* out) const override;

  /// PLY: the scalar vertex properties besides x, y, z that keepAttributes() kept (none until
  /// it is called); STL: none.
  const AttributeLayout& attributeLayout() const override { return attributes_; }
  /// Copies each corner's kept properties from the vertex array, without releasing the face
  /// pages (call it before triangles() for the same faces). A bad face gives zeros.
  void cornerAttributes(size_t first, size_t count, uint8_t* out) const override;
  /// Carries the vertex properties `selection` names (vertex_attributes.h); kInvalidArgument
  /// when it names one the file does not have.
  Status keepAttributes(const AttributeSelection& selection);

  /// kOk, or kParseError naming the file, byte offset and face (or vertex) of the first bad
  /// one seen.
  Status status() const;

  bool isPly() const { return is_ply_; }
  /// Bytes of the vertex array (0 for STL).
  uint64_t vertexBytes() const { return vertex_count_ * vertex_stride_; }
  /// Most face pages one worker holds resident while it decodes a batch of `batch_faces`:
  /// the batch plus a fault-around window on either side.
  uint64_t residentWindowBytes(uint64_t batch_faces) const;

  // Indexed PLY access (preconditions: isPly()). All thread-safe.
  size_t vertexCount() const { return vertex_count_; }
  uint64_t vertexStride() const { return vertex_stride_; }
  /// Bytes of one stored coordinate: 4 (float) or 8 (double).
  int coordinateBytes() const { return coord_double_ ? 8 : 4; }
  /// The corners of face `face`; false (and status() set) when it is not a triangle of
  /// existing vertices.
  bool corners(size_t face, uint32_t (&v)[3]) const {
    // Inline for the common layout (`list uchar int|uint`, indices in range); the general
    // decoder checks and reports everything else.
    if (plain_faces_) {
      const char* f = region_.data() + face_offset_ + face * face_stride_ + list_offset_;
      uint32_t u[3];
      std::memcpy(u, f + 1, sizeof u);
      if (uint8_t(f[0]) == 3 && u[0] < vertex_count_ && u[1] < vertex_count_ && u[2] < vertex_count_) {
        v[0] = u[0];
        v[1] = u[1];
        v[2] = u[2];
        return true;
      }
    }
    return decodeCorners(face, v);
  }
  /// The position of vertex `v` (< vertexCount()), exactly as stored.
  Vec3d position(uint32_t v) const { return positionOf(vertexRecord(v)); }
  /// Copies the stored x, y, z of vertex `v` (3 * coordinateBytes() bytes) to `out`.
  void copyCoordinates(uint32_t v, char* out) const;
  /// Copies the kept properties of vertex `v`, packed (attributeLayout().stride() bytes), to `out`.
  void copyAttributes(uint32_t v, uint8_t* out) const { copyAttributesOf(vertexRecord(v), out); }
  /// The stored record of vertex `v` in the mapping (vertexStride() bytes).
  const char* vertexRecord(uint32_t v) const { return region_.data() + vertex_offset_ + size_t(v) * vertex_stride_; }
  /// The position and the kept properties stored in a vertex record (from vertexRecord() or
  /// readVertex()).
  Vec3d positionOf(const char* record) const {
    if (coord_double_) return positionOfDoubles(record);
    float c[3];
    for (int a = 0; a < 3; ++a) std::memcpy(&c[a], record + coord_offset_[a], sizeof(float));
    return {c[0], c[1], c[2]};
  }
  void copyAttributesOf(const char* record, uint8_t* out) const {
    // One run of 3 or 4 bytes (red, green, blue[, alpha]) inline; a call per corner cost more
    // than the copy.
    if (single_run_bytes_ == 3) {
      std::memcpy(out, record + single_run_offset_, 3);
    } else if (single_run_bytes_ == 4) {
      std::memcpy(out, record + single_run_offset_, 4);
    } else {
      copyAttributeRuns(record, out);
    }
  }
  /// Reads the records of vertices [first, first + count) (count x vertexStride() bytes) with
  /// pread, without mapping their pages: for vertices read at random, whose pages would each
  /// stay mapped until dropped. False (zeros, and status() set naming the file) when the read
  /// fails.
  bool readVertices(uint32_t first, uint32_t count, char* records) const;
  /// Maps the page-cache pages of vertices [first, last] before they are read at random.
  void populateVertices(size_t first, size_t last) const;
  /// Maps the page-cache pages of faces [first, first + count) before they are decoded.
  void populateFaces(size_t first, size_t count) const;
  /// Drops the face pages of faces [first, first + count) (see the window rule in the .cpp).
  void releaseFaces(size_t first, size_t count) const;
  /// Drops the pages of vertices [first, last] (with their fault-around windows).
  void releaseVertices(size_t first, size_t last) const;

 private:
  MappedMesh() = default;
  Status parsePly(const std::string& path);
  Status parseStl(const std::string& path);
  void noteBad(uint64_t byte, const std::string& what) const;
  bool decodeCorners(size_t face, uint32_t (&v)[3]) const;
  Vec3d positionOfDoubles(const char* record) const;
  void copyAttributeRuns(const char* record, uint8_t* out) const;
  void decodeStl(size_t first, size_t count, Triangle* out) const;
  /// Drops the pages of bytes [lo, hi) of the file with their fault-around windows.
  void release(size_t lo, size_t hi) const;
  void populate(size_t lo, size_t hi) const;

  std::string path_;
  File file_;  ///< kept open for readVertices()
  MappedRegion region_;
  bool is_ply_ = false;
  size_t face_count_ = 0, vertex_count_ = 0;
  size_t face_offset_ = 0, face_stride_ = 0;
  // Face record: the list's count and indices at list_offset_ inside the record.
  size_t list_offset_ = 0;
  int count_bytes_ = 1, index_bytes_ = 4;
  bool count_signed_ = false, index_signed_ = true;
  size_t vertex_offset_ = 0, vertex_stride_ = 0;
  int coord_offset_[3] = {0, 0, 0};
  bool coord_double_ = false;
  VertexAttributes file_attributes_;   ///< every vertex property besides x, y, z (layout only)
  std::vector<uint32_t> file_offset_;  ///< of each of them in a vertex record
  AttributeLayout attributes_;         ///< the kept ones
  /// The kept properties as runs of bytes contiguous both in a vertex record and packed (red,
  /// green, blue side by side are one run), so a vertex's attributes take one or two copies.
  struct AttributeRun {
    uint32_t record_offset, packed_offset, bytes;
  };
  std::vector<AttributeRun> attribute_runs_;
  /// The bytes (3 or 4, else 0) and record offset of the only run, packed at 0.
  uint32_t single_run_bytes_ = 0, single_run_offset_ = 0;
  /// Face records `list uchar int|uint` whose indices fit in 31 bits or are unsigned: corners()
  /// decodes them inline.
  bool plain_faces_ = false;
  mutable std::mutex error_mutex_;
  // The first bad face or vertex by byte offset, so the message does not depend on threads.
  mutable uint64_t bad_byte_ = UINT64_MAX;
  mutable std::string bad_what_;
  mutable std::atomic<bool> has_error_{false};
};

}  // namespace mi::ooc
