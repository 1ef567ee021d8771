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

 private:
  const MeshView& inner_;
  RunProgress* progress_;
};

}  // namespace mi
