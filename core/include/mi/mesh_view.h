// The input adapter of the pipeline: a random-access sequence of triangles. An in-RAM mesh,
// a memory-mapped file and a test fixture all satisfy it (cf. OpenVDB's MeshDataAdapter).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <functional>
#include <optional>

#include "mi/status.h"
#include "mi/types.h"

namespace mi {

/// Faces a view hands to a pass over every face (MeshView::finishPass): `count` triangles and,
/// when the view has attributes, their corners' values (3 * attributeLayout().stride() bytes per
/// face, as cornerAttributes() writes them; null otherwise).
struct FaceBlock {
  const Triangle* triangles = nullptr;
  const uint8_t* attributes = nullptr;
  size_t count = 0;
};
using FaceBlockConsumer = std::function<void(const FaceBlock&)>;

class MeshView {
 public:
  virtual ~MeshView() = default;
  virtual size_t triangleCount() const = 0;
  /// Writes triangles [first, first + count) to out[0 .. count). Safe to call concurrently.
  virtual void triangles(size_t first, size_t count, Triangle* out) const = 0;
  /// Bounds of the triangles when the view has a faster way to them than decoding every
  /// triangle (equal to what decoding would give); nullopt otherwise.
  virtual std::optional<Aabb> knownBounds() const { return std::nullopt; }

  /// The per-vertex attributes the corners carry (vertex_attributes.h); empty when none.
  virtual const AttributeLayout& attributeLayout() const {
    static const AttributeLayout kNone;
    return kNone;
  }
  /// Writes the attributes of the corners of triangles [first, first + count) to out, three
  /// packed values per triangle (3 * attributeLayout().stride() bytes), in triangles()' corner
  /// order. Only called when the layout is not empty. Safe to call concurrently.
  virtual void cornerAttributes(size_t /*first*/, size_t /*count*/, uint8_t* /*out*/) const {}

  /// For a pass that visits every face once and whose result does not depend on the order in
  /// which it sees them (the discretizer): writes the faces of [first, first + count) that the
  /// view gives now to out (and their corners' attributes to `attributes` when not null), packed
  /// in face order, and returns how many; the view keeps the others for finishPass(). A view
  /// whose faces all cost the same gives them all (the default: cornerAttributes(), then
  /// triangles()); an out-of-core view defers the faces whose corners are not at hand
  /// (windowed_mesh.h). Safe to call concurrently; the ranges of one pass are disjoint.
  virtual size_t passTriangles(size_t first, size_t count, Triangle* out, uint8_t* attributes) const {
    if (attributes) cornerAttributes(first, count, attributes);
    triangles(first, count, out);
    return count;
  }
  /// Ends a pass whose every face went through passTriangles(): hands the deferred faces to
  /// `consume` in blocks, from worker threads (concurrently), then forgets them. Fails with the
  /// view's I/O errors or kCancelled; nothing to do by default.
  virtual Status finishPass(const FaceBlockConsumer& /*consume*/) const { return Status::ok(); }
};

/// A MeshView over an IndexedMesh held by the caller.
class IndexedMeshView final : public MeshView {
 public:
  explicit IndexedMeshView(const IndexedMesh& mesh) : mesh_(mesh) {}
  size_t triangleCount() const override { return mesh_.triangles.size(); }
  void triangles(size_t first, size_t count, Triangle* out) const override {
    for (size_t i = 0; i < count; ++i) out[i] = mesh_.triangle(first + i);
  }
  const AttributeLayout& attributeLayout() const override { return mesh_.attributes.layout; }
  void cornerAttributes(size_t first, size_t count, uint8_t* out) const override {
    const size_t stride = mesh_.attributes.layout.stride();
    for (size_t i = 0; i < count; ++i)
      for (uint32_t v : mesh_.triangles[first + i]) {
        std::memcpy(out, mesh_.attributes.vertex(v), stride);
        out += stride;
      }
  }
  /// The bounds of every vertex, referenced by a triangle or not: the rule the mapped PLY
  /// reader follows (bounds from its vertex array), so that a file gives the same grid read
  /// into RAM or mapped. nullopt when a position is not finite (the scan then names the
  /// triangle).
  std::optional<Aabb> knownBounds() const override {
    Aabb box;
    for (const Vec3d& p : mesh_.positions) {
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) return std::nullopt;
      box.add(p);
    }
    return box;
  }

 private:
  const IndexedMesh& mesh_;
};

/// Triangles [first, first + count) of another view, numbered from 0: the faces one rank of a
/// run split over processes discretizes (ooc/slab_ranks.h). Known bounds stay the whole view's,
/// so that every rank fits the grid to the same bounds.
class FaceRangeView final : public MeshView {
 public:
  FaceRangeView(const MeshView& whole, size_t first, size_t count) : whole_(whole), first_(first), count_(count) {}
  size_t triangleCount() const override { return count_; }
  void triangles(size_t first, size_t count, Triangle* out) const override {
    whole_.triangles(first_ + first, count, out);
  }
  std::optional<Aabb> knownBounds() const override { return whole_.knownBounds(); }
  const AttributeLayout& attributeLayout() const override { return whole_.attributeLayout(); }
  void cornerAttributes(size_t first, size_t count, uint8_t* out) const override {
    whole_.cornerAttributes(first_ + first, count, out);
  }
  size_t passTriangles(size_t first, size_t count, Triangle* out, uint8_t* attributes) const override {
    return whole_.passTriangles(first_ + first, count, out, attributes);
  }
  Status finishPass(const FaceBlockConsumer& consume) const override { return whole_.finishPass(consume); }

 private:
  const MeshView& whole_;
  size_t first_, count_;
};

}  // namespace mi
