// The pipeline's input adapter over the caller's arrays (mi::MeshRef), read in place.
#pragma once

#include <cstdint>

#include "mi/mesh_view.h"
#include "mi/mimesh.h"
#include "mi/progress.h"

namespace mi::api {

class MeshRefView final : public MeshView {
 public:
  /// Counts the triangles handed out as work of `progress`'s current stage when it is not null.
  explicit MeshRefView(const MeshRef& mesh, RunProgress* progress = nullptr) : mesh_(mesh), progress_(progress) {}

  /// Checks the arrays once, before the run: kInvalidArgument for null arrays, a vertex type
  /// that is not float or double, an index type that is not an integer, an index count that is
  /// not a multiple of 3, or an index outside [0, vertex_count) (naming the triangle).
  Status validate() const;

  size_t triangleCount() const override { return mesh_.index_count / 3; }
  void triangles(size_t first, size_t count, Triangle* out) const override;

 private:
  MeshRef mesh_;
  RunProgress* progress_;
};

/// Converts a MeshRef to an IndexedMesh (for consumers that own their input). Validates first.
Status toIndexedMesh(const MeshRef& mesh, IndexedMesh& out);

}  // namespace mi::api
