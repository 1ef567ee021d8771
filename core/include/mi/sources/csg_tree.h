// A CSG tree of primitives, implicit surfaces and meshes combined by boolean operators, and the
// slab sources that mesh it (Rocchini et al. 2001, section 3.2). Both the JSON scenes of
// `mimesh csg` and the library's mi::Solid values become this tree before they are meshed.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "mi/cancel.h"
#include "mi/mesh_slab_source.h"
#include "mi/mesh_view.h"
#include "mi/slab.h"
#include "mi/slab_source.h"
#include "mi/slab_store.h"
#include "mi/sources/affine.h"
#include "mi/sources/boolean_source.h"
#include "mi/sources/expression.h"
#include "mi/sources/primitive_source.h"

namespace mi {

/// One node, with its transform already composed with its parents'.
struct CsgNode {
  enum class Kind { kPrimitive, kImplicit, kMesh, kOperator };
  Kind kind = Kind::kPrimitive;
  std::string where;      ///< names the node in messages (a JSON pointer for scene files)
  Primitive primitive;    ///< kPrimitive, placed in the world; validated
  Expression expression;  ///< kImplicit, evaluated through to_world^-1
  Affine to_world;
  IndexedMesh mesh;  ///< kMesh, in world coordinates, oriented outward
  BoolOp op = BoolOp::kUnion;
  std::vector<CsgNode> children;  ///< kOperator: at least one
};

/// World bounds of the tree; infinite along an axis where an implicit surface is not bounded
/// by an intersection or a difference, empty for an intersection of disjoint parts.
Aabb csgBounds(const CsgNode& root);

/// Triangles of every mesh node.
size_t csgMeshTriangles(const CsgNode& root);

/// The slab sources of one tree on one grid and slab plan; owns them.
class CsgSources {
 public:
  /// Builds the sources of `root` (which, with `grid` and `plan`, must outlive this object) and
  /// discretizes its mesh nodes; `root_source` points into this object. Every source stops with
  /// kCancelled once `cancel` (may be null; must outlive this object) is requested. A failure
  /// names the node (CsgNode::where) after `context`.
  Status build(const CsgNode& root, const GridSpec& grid, const SlabPlan& plan, const CancelToken* cancel,
               const std::string& context, SlabSource*& root_source);

 private:
  std::vector<std::unique_ptr<SlabSource>> sources_;
  std::vector<std::unique_ptr<MemorySlabStore>> stores_;
  std::vector<std::unique_ptr<IndexedMeshView>> views_;
};

}  // namespace mi
