#include "mi/sources/csg_tree.h"

#include <algorithm>
#include <limits>

#include "mi/sources/implicit_source.h"

namespace mi {

namespace {

Aabb infiniteBox() {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  Aabb b;
  b.min = {-kInf, -kInf, -kInf};
  b.max = {kInf, kInf, kInf};
  return b;
}

}  // namespace

Aabb csgBounds(const CsgNode& n) {
  switch (n.kind) {
    case CsgNode::Kind::kPrimitive:
      return n.primitive.bounds();
    case CsgNode::Kind::kImplicit:
      return infiniteBox();
    case CsgNode::Kind::kMesh:
      return n.mesh.bounds();
    case CsgNode::Kind::kOperator:
      break;
  }
  Aabb out = csgBounds(n.children[0]);
  for (size_t i = 1; i < n.children.size() && n.op != BoolOp::kDifference; ++i) {
    const Aabb c = csgBounds(n.children[i]);
    if (n.op == BoolOp::kIntersection) {
      for (int a = 0; a < 3; ++a) {
        out.min[a] = std::max(out.min[a], c.min[a]);
        out.max[a] = std::min(out.max[a], c.max[a]);
      }
    } else {
      out.add(c);
    }
  }
  return out;
}

size_t csgMeshTriangles(const CsgNode& n) {
  size_t total = n.kind == CsgNode::Kind::kMesh ? n.mesh.triangles.size() : 0;
  for (const CsgNode& c : n.children) total += csgMeshTriangles(c);
  return total;
}

Status CsgSources::build(const CsgNode& node, const GridSpec& grid, const SlabPlan& plan, const CancelToken* cancel,
                         const std::string& context, SlabSource*& out) {
  switch (node.kind) {
    case CsgNode::Kind::kPrimitive:
      sources_.push_back(std::make_unique<PrimitiveSource>(node.primitive, grid, plan, cancel));
      break;
    case CsgNode::Kind::kImplicit: {
      ImplicitOptions options;
      options.cancel = cancel;
      sources_.push_back(std::make_unique<ImplicitSource>(node.expression, node.to_world, grid, plan, options));
      break;
    }
    case CsgNode::Kind::kMesh: {
      views_.push_back(std::make_unique<IndexedMeshView>(node.mesh));
      stores_.push_back(std::make_unique<MemorySlabStore>(plan.slabCount()));
      auto mesh =
          std::make_unique<MeshSlabSource>(*views_.back(), grid, plan, *stores_.back(), InsideRule::kNonZero, cancel);
      const Status status = mesh->discretize();
      if (!status.isOk()) return Status(status.code(), context + ": " + node.where + ": " + status.message());
      sources_.push_back(std::move(mesh));
      break;
    }
    case CsgNode::Kind::kOperator: {
      std::vector<SlabSource*> children(node.children.size());
      for (size_t i = 0; i < children.size(); ++i)
        MI_RETURN_IF_ERROR(build(node.children[i], grid, plan, cancel, context, children[i]));
      sources_.push_back(std::make_unique<BooleanSource>(node.op, std::move(children)));
      break;
    }
  }
  out = sources_.back().get();
  return Status::ok();
}

}  // namespace mi
