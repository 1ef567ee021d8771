// A MeshView that counts the triangles it hands out as work done of the current stage: the
// scan and the discretizer read every face once, so their progress is the faces read.
#pragma once

#include "mi/mesh_view.h"
#include "mi/progress.h"

namespace mi {

class ProgressMeshView final : public MeshView {
 public:
  ProgressMeshView(const MeshView& inner, RunProgress* progress) : inner_(inner), progress_(progress) {}
  size_t triangleCount() const override { return inner_.triangleCount(); }
  void triangles(size_t first, size_t count, Triangle* out) const override {
    inner_.triangles(first, count, out);
    advanceStage(progress_, count);
  }
  std::optional<Aabb> knownBounds() const override { return inner_.knownBounds(); }
  const AttributeLayout& attributeLayout() const override { return inner_.attributeLayout(); }
  void cornerAttributes(size_t first, size_t count, uint8_t* out) const override {
    inner_.cornerAttributes(first, count, out);
  }
  /// Counts every face of the range as visited, served now or deferred.
  size_t passTriangles(size_t first, size_t count, Triangle* out, uint8_t* attributes) const override {
    const size_t served = inner_.passTriangles(first, count, out, attributes);
    advanceStage(progress_, count);
    return served;
  }
  Status finishPass(const FaceBlockConsumer& consume) const override { return inner_.finishPass(consume); }

 private:
  const MeshView& inner_;
  RunProgress* progress_;
};

}  // namespace mi
