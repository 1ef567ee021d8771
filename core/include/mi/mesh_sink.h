// Where reconstructed geometry goes: the reconstructor streams into a MeshSink.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "mi/status.h"
#include "mi/types.h"

namespace mi {

/// Receives an output mesh incrementally. Vertices are numbered 0, 1, 2, ... in the order
/// addVertex or addAttributedVertex is called; a triangle only references vertices already
/// added. Triangles are oriented counter-clockwise seen from outside.
class MeshSink {
 public:
  virtual ~MeshSink() = default;
  /// The attributes every vertex will carry; called once, before the first vertex, by runs
  /// whose source has attributes (reconstructSlabs). Sinks that keep none ignore it.
  virtual Status setAttributeLayout(const AttributeLayout& /*layout*/) { return Status::ok(); }
  virtual Status addVertex(const Vec3d& position) = 0;
  /// A vertex with its attributes, packed in the layout given to setAttributeLayout. Sinks
  /// that keep no attributes drop them, so a run with attributes can feed any sink.
  virtual Status addAttributedVertex(const Vec3d& position, const uint8_t* /*attributes*/) {
    return addVertex(position);
  }
  virtual Status addTriangle(uint32_t a, uint32_t b, uint32_t c) = 0;
  /// Vertices in bulk, as addVertex (attributes null) or addAttributedVertex for each in turn:
  /// vertex i is at positions[i], its attributes at attributes + i * stride. Sinks override
  /// it to take a block at once.
  virtual Status addVertices(std::span<const Vec3d> positions, const uint8_t* attributes, size_t stride) {
    for (size_t i = 0; i < positions.size(); ++i)
      MI_RETURN_IF_ERROR(attributes ? addAttributedVertex(positions[i], attributes + i * stride)
                                    : addVertex(positions[i]));
    return Status::ok();
  }
  /// Triangles in bulk, three vertex ids each, as addTriangle for each in turn.
  virtual Status addTriangles(std::span<const uint32_t> ids) {
    for (size_t i = 0; i + 2 < ids.size(); i += 3) MI_RETURN_IF_ERROR(addTriangle(ids[i], ids[i + 1], ids[i + 2]));
    return Status::ok();
  }
};

/// A MeshSink that keeps everything in an IndexedMesh, attributes included.
class MemoryMeshSink final : public MeshSink {
 public:
  Status setAttributeLayout(const AttributeLayout& layout) override {
    mesh.attributes.layout = layout;
    return Status::ok();
  }
  Status addVertex(const Vec3d& position) override {
    mesh.positions.push_back(position);
    return Status::ok();
  }
  Status addAttributedVertex(const Vec3d& position, const uint8_t* attributes) override {
    mesh.positions.push_back(position);
    mesh.attributes.values.insert(mesh.attributes.values.end(), attributes,
                                  attributes + mesh.attributes.layout.stride());
    return Status::ok();
  }
  Status addTriangle(uint32_t a, uint32_t b, uint32_t c) override {
    mesh.triangles.push_back({a, b, c});
    return Status::ok();
  }
  IndexedMesh mesh;
};

}  // namespace mi
