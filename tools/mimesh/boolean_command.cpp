// mimesh boolean OP A B: the boolean of two closed meshes, computed as interval logic on the
// intercept lists of a grid over both (Rocchini et al. 2001, section 3.2), slab by slab.
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>

#include "commands.h"
#include "mi/mesh_slab_source.h"
#include "mi/ooc/mesh_reader.h"
#include "mi/parallel.h"
#include "mi/sources/boolean_source.h"
#include "solid_run.h"

namespace mi::cli {

namespace {

struct BooleanArgs {
  std::string op, a, b;
  SolidArgs solid;
};

Status opFromName(const std::string& name, BoolOp& op) {
  if (name == "union") op = BoolOp::kUnion;
  else if (name == "intersection") op = BoolOp::kIntersection;
  else if (name == "difference") op = BoolOp::kDifference;
  else if (name == "xor") op = BoolOp::kSymmetricDifference;
  else return invalidArgument("unknown operation '" + name + "' (union, intersection, difference, xor)");
  return Status::ok();
}

Status runBoolean(const BooleanArgs& args) {
  BoolOp op = BoolOp::kUnion;
  MI_RETURN_IF_ERROR(opFromName(args.op, op));
  GridOptions grid_options;
  MI_RETURN_IF_ERROR(solidGridOptions(args.solid, std::nullopt, grid_options));
  const ThreadLimit threads(args.solid.threads);

  IndexedMesh meshes[2];
  Aabb bounds;
  const std::string* paths[2] = {&args.a, &args.b};
  for (int i = 0; i < 2; ++i) {
    MI_RETURN_IF_ERROR(ooc::readMesh(*paths[i], meshes[i]));
    if (meshes[i].triangles.empty()) return invalidArgument(*paths[i] + ": the input has no triangles");
    bounds.add(meshes[i].bounds());
  }
  GridSpec grid;
  MI_RETURN_IF_ERROR(makeGrid(bounds, grid_options, grid));
  const SlabPlan plan(grid, args.solid.slabs);

  ResampleStats stats;
  const auto start = std::chrono::steady_clock::now();
  std::unique_ptr<IndexedMeshView> views[2];
  std::unique_ptr<MemorySlabStore> stores[2];
  std::unique_ptr<MeshSlabSource> sources[2];
  for (int i = 0; i < 2; ++i) {
    views[i] = std::make_unique<IndexedMeshView>(meshes[i]);
    stores[i] = std::make_unique<MemorySlabStore>(plan.slabCount());
    sources[i] = std::make_unique<MeshSlabSource>(*views[i], grid, plan, *stores[i]);
    const Status s = sources[i]->discretize();
    if (!s.isOk()) return Status(s.code(), *paths[i] + ": " + s.message());
    stats.input_triangles += meshes[i].triangles.size();
    stats.intercepts_found += sources[i]->interceptsFound();
  }
  stats.seconds.discretize = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  BooleanSource result(op, {sources[0].get(), sources[1].get()});
  return writeSolid(result, grid, plan, args.solid, "mimesh boolean " + args.op + " " + args.a + " " + args.b,
                    stats);
}

}  // namespace

void addBooleanCommand(CLI::App& app) {
  auto args = std::make_shared<BooleanArgs>();
  CLI::App* cmd = app.add_subcommand("boolean", "Union, intersection, difference or xor of two closed meshes");
  cmd->add_option("operation", args->op, "union | intersection | difference (A - B) | xor")->required();
  cmd->add_option("a", args->a, "First mesh (PLY, OBJ, STL, OFF; .gz/.zst accepted)")->required();
  cmd->add_option("b", args->b, "Second mesh")->required();
  addSolidOptions(*cmd, args->solid);
  cmd->callback([args] {
    const Status status = runBoolean(*args);
    if (!status.isOk()) reportFailure(status);
  });
}

}  // namespace mi::cli
