// A MeshSink that appends straight into the caller's flat arrays (mi::Mesh), so an in-memory
// result is never copied.
#pragma once

#include "mi/mesh_sink.h"
#include "mi/mimesh.h"

namespace mi::api {

class FlatMeshSink final : public MeshSink {
 public:
  /// Clears `out` and fills it.
  explicit FlatMeshSink(Mesh& out) : out_(out) { out_ = Mesh(); }
  Status addVertex(const Vec3d& p) override {
    out_.vertices.insert(out_.vertices.end(), {p.x, p.y, p.z});
    return Status::ok();
  }
  Status addTriangle(uint32_t a, uint32_t b, uint32_t c) override {
    out_.indices.insert(out_.indices.end(), {a, b, c});
    return Status::ok();
  }

 private:
  Mesh& out_;
};

}  // namespace mi::api
