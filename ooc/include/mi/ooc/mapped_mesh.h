// A MeshView over a memory-mapped binary PLY or binary STL file: faces are decoded straight
// from the mapping, front to back, and the pages of every batch are dropped from the process
// (madvise MADV_DONTNEED) once decoded, so resident input pages stay within a window per
// worker instead of growing to the file size.
//
// Indexed PLY: the vertex array is read at random and stays resident; its size is reported by
// vertexBytes() so the caller can charge it to the RAM budget. When it does not fit, the
// caller dereferences the faces into a binary STL first (external_dereference.h) and maps
// that instead; see docs/memory_model.md.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "mi/mesh_view.h"
#include "mi/status.h"

namespace mi::ooc {

class MappedMesh final : public MeshView {
 public:
  /// Maps `path`. Handles binary little-endian PLY whose faces are all triangles (a list with
  /// a 1-byte count and 4-byte indices, checked through the file size; other fixed-size
  /// properties and elements are skipped) with float or double x, y, z, and binary STL.
  /// Fails with kUnsupported for any other file (the caller then reads it with readMesh),
  /// kIoError naming the path when it cannot be opened or mapped, kParseError for a header
  /// that promises more bytes than the file has.
  static Status open(const std::string& path, std::unique_ptr<MappedMesh>& out);
  ~MappedMesh() override;
  MappedMesh(const MappedMesh&) = delete;
  MappedMesh& operator=(const MappedMesh&) = delete;

  size_t triangleCount() const override { return face_count_; }
  /// STL: the bounds of the face records' float corners in one parallel pass over the file,
  /// without decoding triangles (the same values the generic scan finds); nullopt for PLY and
  /// when a corner is not finite, so the generic scan names the triangle.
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

  /// kOk, or kParseError naming the file, byte offset and face of the first bad face seen.
  Status status() const;

  /// Bytes of the vertex array (0 for STL): resident while faces are decoded.
  uint64_t vertexBytes() const { return vertex_bytes_; }
  /// Bytes of one face record in the file.
  uint64_t faceStride() const { return face_stride_; }
  /// Most face pages one worker holds resident while it decodes a batch of `batch_faces`:
  /// the batch plus a fault-around window on either side.
  uint64_t residentWindowBytes(uint64_t batch_faces) const;
  uint64_t fileBytes() const { return size_; }
  /// "ply" or "stl".
  const char* formatName() const { return vertex_bytes_ || is_ply_ ? "ply" : "stl"; }
  /// Drops every resident page of the mapping (after a pass that read the vertex array).
  void releasePages() const;

  // Access for external dereferencing (external_dereference.h) of an indexed PLY.
  size_t vertexCount() const { return vertex_count_; }
  /// True for a PLY with float x, y, z (the precision a dereferenced STL keeps exactly).
  bool hasFloatVertices() const { return is_ply_ && !coord_double_; }
  /// Vertex indices of faces [first, first + count) into `out`, then releases their pages as
  /// triangles() does. A bad face (as in triangles()) yields three UINT32_MAX and sets status().
  /// Precondition: a PLY. Thread-safe.
  void faceCorners(size_t first, size_t count, std::array<uint32_t, 3>* out) const;
  /// Positions of vertices [first, first + count) into `out`, then releases their pages.
  /// Precondition: hasFloatVertices() and first + count <= vertexCount(). Thread-safe.
  void vertexBlock(size_t first, size_t count, std::array<float, 3>* out) const;

 private:
  MappedMesh() = default;
  Status parsePly(const std::string& path);
  Status parseStl(const std::string& path);
  void noteBadFace(size_t face, const std::string& what) const;
  /// Indices of a PLY face; false (and status() set) when it is not a valid triangle.
  bool corners(size_t face, uint32_t (&v)[3]) const;
  /// Drops the face pages of a decoded batch (see the window rule in mapped_mesh.cpp).
  /// Maps the page-cache pages of a batch before it is decoded.
  void populateFaces(size_t first, size_t count) const;
  void releaseFaces(size_t first, size_t count) const;

  std::string path_;
  const char* data_ = nullptr;
  size_t size_ = 0;
  bool is_ply_ = false;
  size_t face_count_ = 0, vertex_count_ = 0;
  size_t face_offset_ = 0, face_stride_ = 0;
  size_t vertex_offset_ = 0, vertex_stride_ = 0, vertex_bytes_ = 0;
  int coord_offset_[3] = {0, 0, 0};
  bool coord_double_ = false;
  VertexAttributes file_attributes_;         ///< every vertex property besides x, y, z (layout only)
  std::vector<uint32_t> file_offset_;        ///< of each of them in a vertex record
  AttributeLayout attributes_;               ///< the kept ones
  std::vector<uint32_t> attribute_offset_;   ///< of each kept one in a vertex record
  mutable std::mutex error_mutex_;
  mutable size_t bad_face_ = SIZE_MAX;
  mutable std::string bad_what_;
  mutable std::atomic<bool> has_error_{false};
};

}  // namespace mi::ooc
