// Where reconstructed geometry goes: the reconstructor streams into a MeshSink.
#pragma once

#include <cstdint>

#include "mi/status.h"
#include "mi/types.h"

namespace mi {

/// Receives an output mesh incrementally. Vertices are numbered 0, 1, 2, ... in the order
/// addVertex is called; a triangle only references vertices already added. Triangles are
/// oriented counter-clockwise seen from outside.
class MeshSink {
 public:
  virtual ~MeshSink() = default;
  virtual Status addVertex(const Vec3d& position) = 0;
  virtual Status addTriangle(uint32_t a, uint32_t b, uint32_t c) = 0;
};

/// A MeshSink that keeps everything in an IndexedMesh.
class MemoryMeshSink final : public MeshSink {
 public:
  Status addVertex(const Vec3d& position) override {
    mesh.positions.push_back(position);
    return Status::ok();
  }
  Status addTriangle(uint32_t a, uint32_t b, uint32_t c) override {
    mesh.triangles.push_back({a, b, c});
    return Status::ok();
  }
  IndexedMesh mesh;
};

}  // namespace mi
