// mimesh csg SCENE.json: a CSG scene of primitives, implicit surfaces and meshes (format in
// docs/csg.md) converted into one closed, manifold mesh, slab by slab.
#include <algorithm>
#include <chrono>
#include <memory>
#include <string>

#include "commands.h"
#include "csg_scene.h"
#include "interrupt.h"
#include "mi/ooc/ram_budget.h"
#include "mi/ooc/run_planner.h"
#include "mi/parallel.h"
#include "run_result.h"
#include "solid_run.h"

namespace mi::cli {

namespace {

struct CsgArgs {
  std::string scene;
  std::string max_ram;
  SolidArgs solid;
};

Status runCsg(const CsgArgs& args) {
  const ThreadLimit threads(args.solid.threads);
  AttributeSelection attributes;
  MI_RETURN_IF_ERROR(AttributeSelection::parse(args.solid.attributes, attributes));
  uint64_t limit = 0;
  MI_RETURN_IF_ERROR(ooc::ramLimitFromFlag(args.max_ram, limit));
  ooc::RamBudget budget(limit);
  // Measured before the inputs are read: they are charged at the size they hold.
  ooc::RunFootprint footprint = ooc::footprintBeforeInputs("the scene's meshes");
  CsgScene scene;
  MI_RETURN_IF_ERROR(CsgScene::load(args.scene, attributes, limit - std::min(limit, footprint.process_bytes), scene));
  std::vector<std::string> inputs = scene.meshFiles();
  inputs.push_back(args.scene);
  MI_RETURN_IF_ERROR(checkRunFiles({args.solid.output, args.solid.json}, inputs));
  GridOptions grid_options;
  MI_RETURN_IF_ERROR(gridOptionsFromFlags(args.solid.grid, scene.gridOptions(), grid_options));
  Aabb bounds;
  MI_RETURN_IF_ERROR(scene.bounds(bounds));
  GridSpec grid;
  MI_RETURN_IF_ERROR(makeGrid(bounds, grid_options, grid));
  footprint.input_bytes = scene.meshBytes();
  std::vector<std::unique_ptr<IndexedMeshView>> views;
  ooc::SceneLeaves leaves;
  scene.planningLeaves(views, leaves);
  ooc::RunPlan planned;
  MI_RETURN_IF_ERROR(ooc::planSceneRun(grid, leaves, footprint, budget, args.solid.slabs, planned));
  const SlabPlan& plan = planned.slabs;

  ProgressLine line(ProgressLine::modeFor(args.solid.quiet, args.solid.progress));
  line.progress().plan({RunStage::kDiscretize, RunStage::kReconstruct, RunStage::kCloseHoles, RunStage::kWrite});
  ResampleStats stats;
  stats.input_triangles = scene.meshTriangles();
  const auto start = std::chrono::steady_clock::now();
  SlabSource* root = nullptr;
  line.progress().begin(RunStage::kDiscretize, 0);
  MI_RETURN_IF_ERROR(scene.build(grid, plan, &interruptToken(), root));
  stats.seconds.discretize = secondsSince(start);
  return writeSolid(*root, grid, plan, args.solid, "mimesh csg " + args.scene, stats, line);
}

}  // namespace

void addCsgCommand(CLI::App& app, Outcome& outcome) {
  auto args = std::make_shared<CsgArgs>();
  CLI::App* cmd =
      app.add_subcommand("csg", "Convert a CSG scene (JSON: primitives, implicit surfaces, meshes) into a mesh");
  cmd->add_option("scene", args->scene, "Scene file (see docs/csg.md)")->required();
  addSolidOptions(*cmd, args->solid);
  cmd->add_option("--max-ram", args->max_ram,
                  "RAM budget of the whole process, e.g. 256M, 4G (default: half the available memory): plans the "
                  "slabs (the scene's meshes and their intercepts stay in RAM and are charged)");
  cmd->callback([args, &outcome] {
    installInterruptHandlers();
    outcome.status = runCsg(*args);
  });
}

}  // namespace mi::cli
