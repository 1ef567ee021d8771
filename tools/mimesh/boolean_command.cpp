// mimesh boolean OP A B: the boolean of two closed meshes, computed as interval logic on the
// intercept lists of a grid over both (Rocchini et al. 2001, section 3.2), slab by slab.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <thread>
#include <memory>
#include <string>

#include "commands.h"
#include "mi/mesh_slab_source.h"
#include "mi/ooc/mesh_reader.h"
#include "mi/ooc/ram_budget.h"
#include "mi/ooc/slab_planner.h"
#include "mi/ooc/spill_slab_store.h"
#include "mi/parallel.h"
#include "mi/sources/boolean_source.h"
#include "interrupt.h"
#include "mi/progress_view.h"
#include "solid_run.h"

namespace mi::cli {

namespace {

struct BooleanArgs {
  std::string op, a, b;
  std::string max_ram, tmp_dir;
  SolidArgs solid;
};

// Factor on the estimated records of a slab: the children's tables and the result (at most
// their sum) are held together, and the estimate itself gets the resampler's margin of 1.5.
constexpr double kBooleanSafety = 3.0;
constexpr uint64_t kMinSpillBufferBytes = uint64_t(4) << 20;

// Under --max-ram: the slab plan for both inputs' loads and each input's spill buffer. The
// inputs stay in RAM (they are charged); the intercepts go through spill stores.
Status planWithinBudget(const BooleanArgs& args, const IndexedMesh (&meshes)[2], const GridSpec& grid, SlabPlan& plan,
                        uint64_t& spill_buffer_bytes) {
  uint64_t limit = 0;
  MI_RETURN_IF_ERROR(ooc::parseByteSize(args.max_ram, limit));
  const int threads = args.solid.threads > 0 ? args.solid.threads : int(std::thread::hardware_concurrency());
  uint64_t fixed = ooc::estimateProcessBytes(threads) + ooc::estimateOutputBytes(grid);
  ooc::LayerLoad load;
  uint32_t attribute_bytes = 0;  // the result's: each slab holds a child's records converted to it
  for (const IndexedMesh& m : meshes) attribute_bytes += m.attributes.layout.stride();
  for (const IndexedMesh& m : meshes) {
    fixed += m.positions.size() * sizeof(Vec3d) + m.triangles.size() * sizeof(TriangleIndices) +
             m.attributes.values.size() + ooc::estimateDiscretizeBytes(grid, threads, m.attributes.layout.stride());
    ooc::LayerLoad one;
    MI_RETURN_IF_ERROR(ooc::estimateLayerLoad(IndexedMeshView(m), grid, one, &interruptToken()));
    if (load.z_edges.empty()) {
      load = one;
      continue;
    }
    for (size_t i = 0; i < load.z_edges.size(); ++i) load.z_edges[i] += one.z_edges[i];
    for (size_t i = 0; i < load.xy_plane.size(); ++i) load.xy_plane[i] += one.xy_plane[i];
    load.total += one.total;
  }
  if (fixed + 2 * kMinSpillBufferBytes >= limit)
    return {StatusCode::kBudgetExceeded, "--max-ram " + ooc::formatByteSize(limit) +
                                             " does not hold both inputs and the fixed buffers (" +
                                             ooc::formatByteSize(fixed) + ")"};
  const uint64_t left = limit - fixed - 2 * kMinSpillBufferBytes;
  if (args.solid.slabs > 1) {
    plan = SlabPlan(grid, args.solid.slabs);
  } else {
    uint64_t needed = 0;
    const Status planned = ooc::planSlabs(grid, load, left / 2, kBooleanSafety, plan, needed, attribute_bytes);
    if (!planned.isOk())
      return {StatusCode::kBudgetExceeded,
              "--max-ram " + ooc::formatByteSize(limit) + " is too small: the thinnest slab of both inputs needs " +
                  ooc::formatByteSize(needed) + "; the smallest budget that would work is about " +
                  ooc::formatByteSize(limit - left + 2 * needed)};
  }
  spill_buffer_bytes = kMinSpillBufferBytes + left / 4;
  return Status::ok();
}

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
  MI_RETURN_IF_ERROR(gridOptionsFromFlags(args.solid.grid, std::nullopt, grid_options));
  const ThreadLimit threads(args.solid.threads);

  AttributeSelection attributes;
  MI_RETURN_IF_ERROR(AttributeSelection::parse(args.solid.attributes, attributes));
  ProgressLine line(ProgressLine::modeFor(args.solid.quiet, args.solid.progress));
  RunProgress& progress = line.progress();
  progress.plan({RunStage::kRead, RunStage::kDiscretize, RunStage::kReconstruct, RunStage::kCloseHoles, RunStage::kWrite});
  progress.begin(RunStage::kRead, 0);
  IndexedMesh meshes[2];
  Aabb bounds;
  const std::string* paths[2] = {&args.a, &args.b};
  for (int i = 0; i < 2; ++i) {
    MI_RETURN_IF_ERROR(ooc::readMesh(*paths[i], meshes[i]));
    MI_RETURN_IF_ERROR(selectAttributes(attributes, *paths[i], meshes[i].attributes));
    if (meshes[i].triangles.empty()) return invalidArgument(*paths[i] + ": the input has no triangles");
    bounds.add(meshes[i].bounds());
  }
  GridSpec grid;
  MI_RETURN_IF_ERROR(makeGrid(bounds, grid_options, grid));
  SlabPlan plan(grid, args.solid.slabs);
  uint64_t spill_buffer_bytes = 0;
  if (!args.max_ram.empty()) MI_RETURN_IF_ERROR(planWithinBudget(args, meshes, grid, plan, spill_buffer_bytes));
  MI_RETURN_IF_ERROR(checkGridFitsInRam(grid, plan));

  ResampleStats stats;
  const auto start = std::chrono::steady_clock::now();
  progress.begin(RunStage::kDiscretize, meshes[0].triangles.size() + meshes[1].triangles.size());
  std::unique_ptr<IndexedMeshView> in_ram[2];
  std::unique_ptr<ProgressMeshView> views[2];
  // Spill file names are per slab and family, so each input has its own manager (directory).
  std::unique_ptr<ooc::SpillManager> managers[2];
  std::unique_ptr<SlabStore> stores[2];
  std::unique_ptr<MeshSlabSource> sources[2];
  for (int i = 0; i < 2; ++i) {
    in_ram[i] = std::make_unique<IndexedMeshView>(meshes[i]);
    views[i] = std::make_unique<ProgressMeshView>(*in_ram[i], &progress);
    if (args.max_ram.empty()) {
      stores[i] = std::make_unique<MemorySlabStore>(plan.slabCount());
    } else {
      std::string tmp = args.tmp_dir;
      if (tmp.empty()) tmp = std::getenv("TMPDIR") && *std::getenv("TMPDIR") ? std::getenv("TMPDIR") : "/tmp";
      MI_RETURN_IF_ERROR(ooc::SpillManager::create(tmp, 0, managers[i]));
      stores[i] = std::make_unique<ooc::SpillSlabStore>(grid, plan, *managers[i], spill_buffer_bytes,
                                                        meshes[i].attributes.layout.stride());
    }
    sources[i] = std::make_unique<MeshSlabSource>(*views[i], grid, plan, *stores[i], InsideRule::kNonZero,
                                                  &interruptToken());
    const Status s = sources[i]->discretize();
    if (!s.isOk()) return Status(s.code(), *paths[i] + ": " + s.message());
    stats.input_triangles += meshes[i].triangles.size();
    stats.intercepts_found += sources[i]->interceptsFound();
  }
  stats.seconds.discretize = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  BooleanSource result(op, {sources[0].get(), sources[1].get()});
  MI_RETURN_IF_ERROR(writeSolid(result, grid, plan, args.solid,
                                "mimesh boolean " + args.op + " " + args.a + " " + args.b, stats, line));
  if (!args.solid.quiet && managers[0])
    std::fprintf(stderr, "  spill                %s written, %s peak on disk\n",
                 ooc::formatByteSize(managers[0]->bytesWritten() + managers[1]->bytesWritten()).c_str(),
                 ooc::formatByteSize(managers[0]->peakBytesOnDisk() + managers[1]->peakBytesOnDisk()).c_str());
  return Status::ok();
}

}  // namespace

void addBooleanCommand(CLI::App& app) {
  auto args = std::make_shared<BooleanArgs>();
  CLI::App* cmd = app.add_subcommand("boolean", "Union, intersection, difference or xor of two closed meshes");
  cmd->add_option("operation", args->op, "union | intersection | difference (A - B) | xor")->required();
  cmd->add_option("a", args->a, "First mesh (PLY, OBJ, STL, OFF; .gz/.zst accepted)")->required();
  cmd->add_option("b", args->b, "Second mesh")->required();
  addSolidOptions(*cmd, args->solid);
  cmd->add_option("--max-ram", args->max_ram,
                  "RAM budget, e.g. 256M, 4G: plans the slabs and spills intercepts to disk (inputs stay in RAM)");
  cmd->add_option("--tmp-dir", args->tmp_dir, "Directory for spill files (default: $TMPDIR or /tmp)");
  cmd->callback([args] {
    installInterruptHandlers();
    const Status status = runBoolean(*args);
    if (!status.isOk()) reportFailure(status);
  });
}

}  // namespace mi::cli
