// mi::Solid: an immutable tree of shared nodes, turned into a world-space CsgNode tree
// (sources/csg_tree.h) when it is meshed.
#include <cmath>
#include <utility>

#include "flat_mesh_sink.h"
#include "mesh_ref_view.h"
#include "mi/mimesh.h"
#include "mi/ooc/budget_resample.h"
#include "mi/pipeline.h"
#include "mi/sources/csg_tree.h"
#include "run_control.h"

namespace mi {

struct Solid::Node {
  CsgNode::Kind kind = CsgNode::Kind::kPrimitive;
  Primitive primitive;  ///< in the node's frame
  std::shared_ptr<const Expression> expression;
  std::shared_ptr<const IndexedMesh> mesh;
  BoolOp op = BoolOp::kUnion;
  std::vector<std::shared_ptr<const Node>> children;
  Affine transform;  ///< node frame -> parent frame
  Status error;      ///< a failure found when the node was made (reported by meshSolid)
};

namespace {

Vec3d vec(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }

std::shared_ptr<Solid::Node> leaf(const Primitive& p) {
  auto n = std::make_shared<Solid::Node>();
  n->primitive = p;
  return n;
}

// Composes the transforms from the root down and checks every node, into the CsgNode tree.
Status resolve(const Solid::Node& node, const Affine& parent, const std::string& where, CsgNode& out) {
  if (!node.error.isOk()) return Status(node.error.code(), where + ": " + node.error.message());
  out.where = where;
  out.kind = node.kind;
  out.to_world = compose(parent, node.transform);
  if (out.to_world.determinant() == 0) return invalidArgument(where + ": the transform is singular");
  switch (node.kind) {
    case CsgNode::Kind::kPrimitive: {
      out.primitive = node.primitive;
      out.primitive.to_world = compose(out.to_world, node.primitive.to_world);
      const Status valid = out.primitive.validate();
      if (!valid.isOk()) return invalidArgument(where + ": " + valid.message());
      return Status::ok();
    }
    case CsgNode::Kind::kImplicit:
      out.expression = *node.expression;
      return Status::ok();
    case CsgNode::Kind::kMesh:
      out.mesh = *node.mesh;
      for (Vec3d& v : out.mesh.positions) v = out.to_world.applyPoint(v);
      // A mirroring transform turns the surface inside out: restore outward orientation.
      if (out.to_world.determinant() < 0)
        for (TriangleIndices& t : out.mesh.triangles) std::swap(t[1], t[2]);
      return Status::ok();
    case CsgNode::Kind::kOperator:
      break;
  }
  out.op = node.op;
  out.children.resize(node.children.size());
  for (size_t i = 0; i < node.children.size(); ++i)
    MI_RETURN_IF_ERROR(resolve(*node.children[i], out.to_world, where + "/" + std::to_string(i), out.children[i]));
  return Status::ok();
}

}  // namespace

Solid Solid::sphere(const std::array<double, 3>& center, double radius) {
  return Solid(leaf(Primitive::sphere(vec(center), radius)));
}
Solid Solid::box(const std::array<double, 3>& min, const std::array<double, 3>& max) {
  auto n = leaf(Primitive::box(vec(min), vec(max)));
  if (!(min[0] < max[0] && min[1] < max[1] && min[2] < max[2])) n->error = invalidArgument("box min must be below max");
  return Solid(std::move(n));
}
Solid Solid::cylinder(double radius, double height) { return Solid(leaf(Primitive::cylinder(radius, height))); }
Solid Solid::cone(double radius, double height) { return Solid(leaf(Primitive::cone(radius, height))); }
Solid Solid::torus(double major, double minor) { return Solid(leaf(Primitive::torus(major, minor))); }
Solid Solid::ellipsoid(const std::array<double, 3>& radii) { return Solid(leaf(Primitive::ellipsoid(vec(radii)))); }

Solid Solid::implicit(const std::string& expression) {
  auto n = std::make_shared<Node>();
  n->kind = CsgNode::Kind::kImplicit;
  auto parsed = std::make_shared<Expression>();
  n->error = Expression::parse(expression, *parsed);
  n->expression = std::move(parsed);
  return Solid(std::move(n));
}

Solid Solid::mesh(const MeshRef& mesh) {
  auto n = std::make_shared<Node>();
  n->kind = CsgNode::Kind::kMesh;
  auto copy = std::make_shared<IndexedMesh>();
  n->error = api::toIndexedMesh(mesh, *copy);
  if (n->error.isOk() && copy->triangles.empty()) n->error = invalidArgument("the mesh has no triangles");
  n->mesh = std::move(copy);
  return Solid(std::move(n));
}

namespace {

std::shared_ptr<Solid::Node> transformedNode(const Solid::Node& node, const Affine& m) {
  auto n = std::make_shared<Solid::Node>(node);
  n->transform = compose(m, node.transform);
  return n;
}

}  // namespace

Solid Solid::translated(const std::array<double, 3>& offset) const {
  return Solid(transformedNode(*node_, Affine::translation(vec(offset))));
}
Solid Solid::rotated(const std::array<double, 3>& axis, double degrees) const {
  auto n = transformedNode(*node_, Affine::rotation(vec(axis), degrees));
  if (length(vec(axis)) == 0 && n->error.isOk()) n->error = invalidArgument("the rotation axis must be non-zero");
  return Solid(std::move(n));
}
Solid Solid::scaled(const std::array<double, 3>& factors) const {
  return Solid(transformedNode(*node_, Affine::scaling(vec(factors))));
}

Solid Solid::combined(int op, const Solid& a, const Solid& b) {
  auto n = std::make_shared<Node>();
  n->kind = CsgNode::Kind::kOperator;
  n->op = BoolOp(op);
  n->children = {a.node_, b.node_};
  return Solid(std::move(n));
}

Solid operator|(const Solid& a, const Solid& b) { return Solid::combined(int(BoolOp::kUnion), a, b); }
Solid operator&(const Solid& a, const Solid& b) { return Solid::combined(int(BoolOp::kIntersection), a, b); }
Solid operator-(const Solid& a, const Solid& b) { return Solid::combined(int(BoolOp::kDifference), a, b); }
Solid operator^(const Solid& a, const Solid& b) { return Solid::combined(int(BoolOp::kSymmetricDifference), a, b); }

Status meshSolid(const Solid& solid, const ResampleOptions& options, Mesh& out, ResampleReport* report) {
  GridOptions grid_options;
  MI_RETURN_IF_ERROR(api::gridOptionsOf(options, grid_options));
  CsgNode root;
  MI_RETURN_IF_ERROR(resolve(solid.node(), Affine(), "solid", root));
  const Aabb bounds = csgBounds(root);
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(bounds.min[a]) || !std::isfinite(bounds.max[a]))
      return invalidArgument("the solid is unbounded: intersect implicit surfaces with a bounded solid");
  if (bounds.empty()) return invalidArgument("the solid is empty (an intersection of disjoint parts)");
  GridSpec grid;
  MI_RETURN_IF_ERROR(makeGrid(bounds, grid_options, grid));
  const SlabPlan plan(grid, 1);
  RunProgress progress;
  ResampleStats stats;
  api::FlatMeshSink sink(out);
  MI_RETURN_IF_ERROR(api::runControlled(options, progress, [&](const CancelToken* cancel) {
    progress.begin(RunStage::kDiscretize, 0);
    CsgSources sources;
    SlabSource* source = nullptr;
    MI_RETURN_IF_ERROR(sources.build(root, grid, plan, cancel, "solid", source));
    MI_RETURN_IF_ERROR(api::checkCancelFlag(options));
    progress.begin(RunStage::kReconstruct, 0);
    MI_RETURN_IF_ERROR(reconstructSlabs(*source, grid, plan, sink, stats.reconstruct, stats.seconds, cancel));
    return api::checkCancelFlag(options);
  }));
  if (report) {
    *report = ResampleReport();
    report->input_triangles = csgMeshTriangles(root);
    report->cells = {grid.cells(0), grid.cells(1), grid.cells(2)};
    report->cell_size = grid.cell_size;
    report->slabs = plan.slabCount();
    report->noncanonical_cells = stats.reconstruct.noncanonical_cells;
    report->output_vertices = stats.reconstruct.vertices;
    report->output_triangles = stats.reconstruct.triangles;
  }
  return Status::ok();
}

}  // namespace mi
