// mimesh boolean OP A B: the boolean of two closed meshes, computed as interval logic on the
// intercept lists of a grid over both (Rocchini et al. 2001, section 3.2), slab by slab.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>

#include "bool_op_names.h"
#include "commands.h"
#include "interrupt.h"
#include "mi/mesh_slab_source.h"
#include "mi/ooc/mesh_reader.h"
#include "mi/ooc/ram_budget.h"
#include "mi/ooc/run_planner.h"
#include "mi/ooc/spill_slab_store.h"
#include "mi/parallel.h"
#include "mi/progress_view.h"
#include "mi/sources/boolean_source.h"
#include "run_result.h"
#include "solid_run.h"

namespace mi::cli {

namespace {

struct BooleanArgs {
  std::string op, a, b;  ///< op: a name of boolOpNames(), checked by CLI11
  std::string max_ram, tmp_dir;
  SolidArgs solid;
};

Status runBoolean(const BooleanArgs& args) {
  GridOptions grid_options;
  MI_RETURN_IF_ERROR(gridOptionsFromFlags(args.solid.grid, std::nullopt, grid_options));
  MI_RETURN_IF_ERROR(checkRunFiles({args.solid.output, args.solid.json}, {args.a, args.b}));
  const ThreadLimit threads(args.solid.threads);

  AttributeSelection attributes;
  MI_RETURN_IF_ERROR(AttributeSelection::parse(args.solid.attributes, attributes));
  ProgressLine line(ProgressLine::modeFor(args.solid.quiet, args.solid.progress));
  RunProgress& progress = line.progress();
  progress.plan({RunStage::kRead, RunStage::kPlan, RunStage::kDiscretize, RunStage::kReconstruct, RunStage::kCloseHoles,
                 RunStage::kWrite});
  progress.begin(RunStage::kRead, 0);
  uint64_t limit = 0;
  MI_RETURN_IF_ERROR(ooc::ramLimitFromFlag(args.max_ram, limit));
  ooc::RamBudget budget(limit);
  // Measured before the inputs are read: they are charged at the size they hold.
  ooc::RunFootprint footprint = ooc::footprintBeforeInputs("both inputs read into RAM");
  IndexedMesh meshes[2];
  const std::string paths[2] = {args.a, args.b};
  MI_RETURN_IF_ERROR(ooc::readInputsWithinBudget(paths, attributes, limit, footprint, meshes));
  Aabb bounds;
  for (const IndexedMesh& mesh : meshes) bounds.add(mesh.bounds());
  GridSpec grid;
  MI_RETURN_IF_ERROR(makeGrid(bounds, grid_options, grid));
  const IndexedMeshView views[2] = {IndexedMeshView(meshes[0]), IndexedMeshView(meshes[1])};
  const MeshView* inputs[2] = {&views[0], &views[1]};
  ooc::RunPlan planned;
  progress.begin(RunStage::kPlan, 0);
  MI_RETURN_IF_ERROR(ooc::planMeshesRun(grid, inputs, footprint, budget, args.solid.slabs, planned));
  const SlabPlan& plan = planned.slabs;

  ResampleStats stats;
  const auto start = std::chrono::steady_clock::now();
  progress.begin(RunStage::kDiscretize, meshes[0].triangles.size() + meshes[1].triangles.size());
  std::unique_ptr<ProgressMeshView> counted[2];
  // Spill file names are per slab and family, so each input has its own manager (directory).
  std::unique_ptr<ooc::SpillManager> managers[2];
  std::unique_ptr<SlabStore> stores[2];
  std::unique_ptr<MeshSlabSource> sources[2];
  for (int i = 0; i < 2; ++i) {
    MI_RETURN_IF_ERROR(ooc::SpillManager::create(args.tmp_dir, 0, managers[i]));
    stores[i] = std::make_unique<ooc::SpillSlabStore>(grid, plan, *managers[i], planned.spill_buffer_bytes,
                                                      meshes[i].attributes.layout.stride());
    counted[i] = std::make_unique<ProgressMeshView>(views[i], &progress);
    sources[i] =
        std::make_unique<MeshSlabSource>(*counted[i], grid, plan, *stores[i], InsideRule::kNonZero, &interruptToken());
    const Status s = sources[i]->discretize();
    if (!s.isOk()) return Status(s.code(), paths[i] + ": " + s.message());
    stats.input_triangles += meshes[i].triangles.size();
    stats.intercepts_found += sources[i]->interceptsFound();
  }
  stats.seconds.discretize = secondsSince(start);
  BooleanSource result(boolOpNames().at(args.op), {sources[0].get(), sources[1].get()});
  MI_RETURN_IF_ERROR(writeSolid(result, grid, plan, args.solid,
                                "mimesh boolean " + args.op + " " + args.a + " " + args.b, stats, line));
  if (!args.solid.quiet)
    std::fprintf(stderr, "  spill                %s written, %s peak on disk\n",
                 ooc::formatByteSize(managers[0]->bytesWritten() + managers[1]->bytesWritten()).c_str(),
                 ooc::formatByteSize(managers[0]->peakBytesOnDisk() + managers[1]->peakBytesOnDisk()).c_str());
  return Status::ok();
}

}  // namespace

void addBooleanCommand(CLI::App& app, Outcome& outcome) {
  auto args = std::make_shared<BooleanArgs>();
  CLI::App* cmd = app.add_subcommand("boolean", "Union, intersection, difference or xor of two closed meshes");
  cmd->add_option("operation", args->op, "union | intersection | difference (A - B) | xor")
      ->required()
      ->check(CLI::IsMember(boolOpNames()));
  cmd->add_option("a", args->a, "First mesh (PLY, OBJ, STL, OFF; .gz/.zst accepted)")->required();
  cmd->add_option("b", args->b, "Second mesh")->required();
  addSolidOptions(*cmd, args->solid);
  cmd->add_option("--max-ram", args->max_ram,
                  "RAM budget of the whole process, e.g. 256M, 4G (default: half the available memory): plans the "
                  "slabs and spills intercepts to disk (inputs stay in RAM and are charged)");
  cmd->add_option("--tmp-dir", args->tmp_dir, "Directory for spill files (default: $TMPDIR or /tmp)");
  cmd->callback([args, &outcome] {
    installInterruptHandlers();
    outcome.status = runBoolean(*args);
  });
}

}  // namespace mi::cli
