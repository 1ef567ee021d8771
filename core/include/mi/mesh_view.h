// The input adapter of the pipeline: a random-access sequence of triangles. An in-RAM mesh,
// a memory-mapped file and a test fixture all satisfy it (cf. OpenVDB's MeshDataAdapter).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <optional>

#include "mi/types.h"

namespace mi {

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

}  // namespace mi
