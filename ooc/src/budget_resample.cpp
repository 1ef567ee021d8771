#include "mi/ooc/budget_resample.h"

#include <tbb/task_arena.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <utility>

#include "mi/elapsed.h"
#include "mi/face_batch.h"
#include "mi/grid_sizing.h"
#include "mi/ooc/budgeted_read.h"
#include "mi/ooc/external_dereference.h"
#include "mi/ooc/mapped_mesh.h"
#include "mi/ooc/mesh_reader.h"
#include "mi/ooc/ram_budget.h"
#include "mi/ooc/run_planner.h"
#include "mi/ooc/slab_planner.h"
#include "mi/ooc/windowed_mesh.h"
#include "mi/progress_view.h"

namespace mi::ooc {

namespace {

constexpr uint64_t kMiB = uint64_t(1) << 20;
// An indexed input keeps its vertex array resident only while it takes at most this share of
// the budget left beside the process (1/4); beyond it the workers share that much as vertex
// windows and the faces outside them are dereferenced first (windowed_mesh.h).
constexpr uint64_t kMaxVertexArrayShare = 4;
// The least the stages after the read take beside the input (discretizer, output, a slab), for
// the budget named when a text input's mesh alone is already too large.
constexpr uint64_t kLaterStagesFloorBytes = 16 * kMiB;

// How a mapped indexed PLY is served: the whole vertex array resident when it takes at most
// 1/kMaxVertexArrayShare of `available` (the budget beside the process), else a window of that
// share per worker; the faces outside the windows are deferred to the block pass (which maps
// as many vertex pages as the windows together) and the join, which gets half of that share.
struct WindowPlan {
  WindowedMesh::Options options;
  bool resident = false;
  uint64_t input_bytes = 0;  ///< what the view keeps mapped or allocated during the run
};

WindowPlan planWindow(const MappedMesh& mesh, uint64_t available, int threads) {
  WindowPlan plan;
  plan.options.threads = threads;
  const uint64_t share = available / kMaxVertexArrayShare;
  plan.resident = mesh.vertexBytes() <= share;
  plan.options.window_vertices =
      plan.resident ? mesh.vertexCount()
                    : std::max<uint64_t>(1, share / uint64_t(threads) / std::max<uint64_t>(mesh.vertexStride(), 1));
  plan.options.dereference.ram_bytes = std::max(share / 2, OutlierJoin::minimumRamBytes(threads));
  plan.input_bytes = WindowedMesh::footprintBytes(mesh, plan.options.window_vertices, threads, kFaceBatch,
                                                  plan.options.dereference.ram_bytes);
  return plan;
}

// Slab working sets a pyramid holds at once, in units of the fine slab's: the records taken
// from the store, the level-0 copy being remapped and sealed, and the coarse slabs pending
// (each coarse level holds up to two, of a quarter of the records per level up).
constexpr double kPyramidSlabFactor = 3;

// The input as the run holds it: mapped (an indexed PLY through vertex windows when its vertex
// array would crowd out the slabs) or read into RAM.
struct HeldInput {
  std::unique_ptr<MappedMesh> mapped;
  std::unique_ptr<WindowedMesh> windowed;  ///< over `mapped`, when it is a PLY
  IndexedMesh in_ram;
  std::unique_ptr<IndexedMeshView> in_ram_view;
  const MeshView* view = nullptr;
  uint64_t bytes = 0;
  std::string what;
};

// A compressed input is first decompressed to an unnamed file on the spill disk, so that it is
// then held like an uncompressed one (binary PLY and STL mapped, text parsed a window at a
// time) instead of whole in RAM. `out` stays closed for an uncompressed input.
Status inflateInput(const std::string& input, const BudgetOptions& options, SpillManager& manager, BudgetStats& stats,
                    File& out) {
  std::string compression;
  MI_RETURN_IF_ERROR(inputCompression(input, compression));
  if (compression.empty()) return Status::ok();
  const auto start = std::chrono::steady_clock::now();
  MI_RETURN_IF_ERROR(manager.createUnnamedFile("the decompressed " + input, out));
  const InflatedFileSink sink{[&](uint64_t bytes) { return manager.chargeDisk(bytes); }, options.cancel};
  uint64_t bytes = 0;
  MI_RETURN_IF_ERROR(inflateToFile(input, out, sink, bytes));
  stats.read_seconds = secondsSince(start);
  return Status::ok();
}

// An input opened by the mapped reader (binary PLY or STL, or such a file decompressed to the
// spill disk). An indexed PLY is served through vertex windows sized from the budget
// (planWindow); its floor (the process, the windows, the smallest spill buffer) is checked
// before the join of the faces outside them, which may take a while: the rest is checked after
// planning.
Status serveMappedInput(const BudgetOptions& options, uint64_t limit, uint64_t process_bytes, int threads,
                        SpillManager& manager, BudgetStats& stats, HeldInput& held) {
  MI_RETURN_IF_ERROR(held.mapped->keepAttributes(options.attributes));
  stats.mapped = true;
  if (!held.mapped->isPly()) {
    held.bytes = uint64_t(threads) * held.mapped->residentWindowBytes(kFaceBatch);
    held.what = "mapped input";
    held.view = held.mapped.get();
    return Status::ok();
  }
  WindowPlan window = planWindow(*held.mapped, limit - std::min(limit, process_bytes), threads);
  window.options.dereference.cancel = options.cancel;
  held.bytes = window.input_bytes;
  held.what =
      "mapped input: " +
      (window.resident ? "vertex array " + formatByteSize(held.mapped->vertexBytes())
                       : "vertex window of " + std::to_string(window.options.window_vertices) + " vertices per thread");
  const uint64_t held_floor = process_bytes + held.bytes + kMinSpillBufferBytes;
  if (held_floor > limit)
    return budgetTooSmall(limit, held_floor, "process " + formatByteSize(process_bytes) + ", " + held.what);
  if (!window.resident) stats.dereferenced_vertex_bytes = held.mapped->vertexBytes();
  MI_RETURN_IF_ERROR(WindowedMesh::open(*held.mapped, manager, window.options, held.windowed));
  held.view = held.windowed.get();
  return Status::ok();
}

// A text input (or one the mapped reader does not take) read into RAM. The text is parsed a
// window at a time (the window and its fault-around stay mapped); the mesh may take what the
// budget leaves beside the process, that window and the smallest spill buffer, and the parse
// stops as soon as it takes more, naming a budget extrapolated from the share of the text read.
Status readTextInput(const std::string& input, const BudgetOptions& options, uint64_t limit, uint64_t process_bytes,
                     File inflated, const std::string& name, BudgetStats& stats, HeldInput& held) {
  RunProgress* progress = options.progress;
  if (progress) progress->plan({RunStage::kRead});
  beginStage(progress, RunStage::kRead, 0);
  const auto start = std::chrono::steady_clock::now();
  ReadReport read_report;
  const uint64_t window = kReadWindowBytes;
  const uint64_t floor = process_bytes + window + kMinSpillBufferBytes;
  uint64_t text_bytes = 0;
  if (inflated.isOpen()) {
    (void)inflated.size(text_bytes);
  } else {
    text_bytes = fileBytes(input);
  }
  const Status read =
      readMeshWithinCap(input, std::move(inflated), name, limit - std::min(limit, floor), held.in_ram, &read_report);
  if (read.code() == StatusCode::kBudgetExceeded && read_report.mesh_over_cap_offset > 0) {
    const uint64_t mesh =
        extrapolatedMeshBytes(read_report.mesh_over_cap_bytes, read_report.mesh_over_cap_offset, text_bytes);
    return budgetTooSmall(limit, floor + mesh + kLaterStagesFloorBytes,
                          "process " + formatByteSize(process_bytes) + ", " + read.message());
  }
  MI_RETURN_IF_ERROR(read);
  MI_RETURN_IF_ERROR(selectAttributes(options.attributes, input, held.in_ram.attributes));
  stats.read_seconds += secondsSince(start);
  stats.reader_warnings = std::move(read_report.warnings);
  held.bytes = heldMeshBytes(held.in_ram);
  held.what = "input read into RAM (not binary PLY/STL)";
  held.in_ram_view = std::make_unique<IndexedMeshView>(held.in_ram);
  held.view = held.in_ram_view.get();
  return Status::ok();
}

// The input as the run holds it: decompressed to the spill disk first when compressed, then
// mapped when the mapped reader takes it, else read into RAM.
Status openInput(const std::string& input, const BudgetOptions& options, uint64_t limit, uint64_t process_bytes,
                 int threads, SpillManager& manager, BudgetStats& stats, HeldInput& held) {
  File inflated;  // closed on every way out
  MI_RETURN_IF_ERROR(inflateInput(input, options, manager, stats, inflated));
  const std::string name = inflated.isOpen() ? input + " (decompressed)" : input;
  const Status mapped =
      inflated.isOpen() ? MappedMesh::open(inflated.fd(), name, held.mapped) : MappedMesh::open(input, held.mapped);
  if (mapped.isOk()) return serveMappedInput(options, limit, process_bytes, threads, manager, stats, held);
  if (mapped.code() != StatusCode::kUnsupported) return mapped;
  return readTextInput(input, options, limit, process_bytes, std::move(inflated), name, stats, held);
}

// An input whose vertices all lie on one plane (or line, or point) encloses no volume: its
// resampling is empty whatever the grid. Said of the input, before a grid is made from it.
Status refuseFlatBounds(const std::string& input, const Aabb& bounds) {
  const Vec3d extent = bounds.extent();
  for (int a = 0; a < 3; ++a) {
    if (extent[a] > 0) continue;
    char text[200];
    std::snprintf(text, sizeof text,
                  ": every vertex lies on the plane %c = %.9g (a flat bounding box): the input encloses no volume, "
                  "so its resampling would be empty",
                  "xyz"[a], bounds.min[a]);
    return {StatusCode::kUnsupported, input + text};
  }
  return Status::ok();
}

// What the modes differ in: the slabs alive at once, the outputs written, an output kept.
struct RunShape {
  double slab_factor = 1;
  /// Per slab line: a resample's tables hold their offsets alone (estimateSlabBytes).
  uint32_t bytes_per_line = kSealedSlabBytesPerLine;
  int outputs = 1;
  bool output_kept_for_simplify = false;
  bool publishes_close_holes = true;  ///< the pyramid closes its levels' holes unannounced
};

// Everything between the input file and the discretization: the input opened and charged,
// the scan, the grid checked before anything grid-sized is allocated, the load estimate and
// the plan (run_planner.h).
struct PreparedRun {
  std::unique_ptr<RamBudget> budget;
  std::unique_ptr<SpillManager> manager;
  HeldInput input;
  GridSpec grid;
  LayerLoad load;
  RunPlan plan;
  double scan_seconds = 0;
  /// The faces this process discretizes: all of them, or its rank's range (slab_ranks.h).
  std::unique_ptr<FaceRangeView> faces;
  size_t first_face = 0;
};

// The footprint's parts known before the input is opened: the process, measured before the
// input is mapped (its pages are charged separately), and what the mode's shape holds.
RunFootprint footprintOfShape(const RunShape& shape, int threads) {
  RunFootprint footprint;
  footprint.process_bytes = estimateProcessBytes(threads);
  footprint.slab_factor = shape.slab_factor;
  footprint.bytes_per_line = shape.bytes_per_line;
  return footprint;
}

// Scan: this process's faces (its rank's range under ranks, the grid sized from the whole
// view's bounds), their bounds refused when flat, then the grid they size, coarsened to the
// pyramid level asked for.
Status scanGrid(const std::string& input, const GridOptions& grid_options, const BudgetOptions& options,
                BudgetStats& stats, PreparedRun& run) {
  RunProgress* progress = options.progress;
  SlabRanks* ranks = options.ranks;
  const size_t all_faces = run.input.view->triangleCount();
  const auto [first_face, face_count] = ranks ? ranks->faceRange(all_faces) : std::pair<size_t, size_t>(0, all_faces);
  run.first_face = first_face;
  run.faces = std::make_unique<FaceRangeView>(*run.input.view, first_face, face_count);
  const ProgressMeshView counted(*run.faces, progress);
  beginStage(progress, RunStage::kScan, face_count);
  const auto start = std::chrono::steady_clock::now();
  Aabb bounds;
  // A rank without faces (fewer faces than ranks) brings empty bounds.
  Status status = ranks && face_count == 0 ? Status::ok() : scanBounds(counted, bounds, options.cancel, first_face);
  if (run.input.mapped) MI_RETURN_IF_ERROR(run.input.mapped->status());
  if (!status.isOk()) return Status(status.code(), input + ": " + status.message());
  if (ranks) MI_RETURN_IF_ERROR(ranks->reduceBounds(bounds));
  MI_RETURN_IF_ERROR(refuseFlatBounds(input, bounds));
  GridOptions sized;
  status = resolveGridSizing(*run.input.view, bounds, grid_options, sized);
  if (run.input.mapped) MI_RETURN_IF_ERROR(run.input.mapped->status());
  if (!status.isOk()) return Status(status.code(), input + ": " + status.message());
  stats.resample.aimed_output_triangles = sized.output_triangles;
  MI_RETURN_IF_ERROR(makeGrid(bounds, sized, run.grid));
  if (options.lod_level >= 0) run.grid = coarsenGrid(run.grid, options.lod_level);
  run.scan_seconds = secondsSince(start);
  return Status::ok();
}

// The footprint's parts that depend on the grid or the input's attributes: an output kept for
// the simplifier, the discretizer, the message buffers of ranks, and every output the mode
// writes (level l of a pyramid on a grid 2^l coarser).
void chargeGridStages(const PreparedRun& run, const RunShape& shape, const BudgetOptions& options, int threads,
                      BudgetStats& stats, RunFootprint& footprint) {
  footprint.attribute_bytes = run.input.view->attributeLayout().stride();
  if (shape.output_kept_for_simplify) {
    // The held output's vertices carry their attributes, in a growing vector (up to twice
    // their bytes), and the simplifier's candidate copies those it keeps.
    footprint.held_bytes_per_record = estimateHeldOutputBytes() + 2.0 * footprint.attribute_bytes;
    footprint.after_bytes_per_record = estimateSimplifyBytes() + footprint.attribute_bytes;
  }
  stats.attributes = run.input.view->attributeLayout();
  footprint.discretize_bytes = estimateDiscretizeBytes(run.grid, threads, footprint.attribute_bytes);
  if (options.ranks) footprint.message_bytes = options.ranks->messageBytes(footprint.attribute_bytes);
  footprint.output_bytes = 0;
  footprint.kept_surface_factor = 0;
  for (int l = 0; l < shape.outputs; ++l) {
    footprint.output_bytes += estimateOutputBytes(coarsenGrid(run.grid, l));
    footprint.kept_surface_factor += std::ldexp(1.0, -l);
  }
}

// Plan: the load on the grid (sampled when that fits, summed over the ranks), then the slab
// plan in the budget (run_planner.h).
Status planSlabs(const RunFootprint& footprint, const BudgetOptions& options, BudgetStats& stats, PreparedRun& run) {
  beginStage(options.progress, RunStage::kPlan, 0);
  MI_RETURN_IF_ERROR(estimateLoadFor(*run.faces, run.grid, samplingFits(run.grid, run.budget->limitBytes()), run.load,
                                     options.cancel));
  if (options.ranks) MI_RETURN_IF_ERROR(options.ranks->reduceLoad(run.load));
  stats.estimated_records = run.load.total;
  return planRun(run.grid, run.load, footprint, *run.budget, options.slabs, options.safety, run.plan);
}

// Under ranks each rank seals the slabs it owns: a slab for every rank when that takes no more
// RAM than the plan's largest slab, then the plan every rank agrees on.
Status agreeRankSlabs(const RunFootprint& footprint, const BudgetOptions& options, SlabRanks& ranks, PreparedRun& run) {
  const SlabPlan per_rank(run.grid, ranks.rankCount());
  auto largest = [&](const SlabPlan& p) {
    return largestSlabBytes(run.grid, run.load, p, options.safety, footprint.attribute_bytes, footprint.bytes_per_line);
  };
  if (options.slabs == 0 && run.plan.slabs.slabCount() < per_rank.slabCount() &&
      largest(per_rank) <= largest(run.plan.slabs))
    run.plan.slabs = per_rank;
  return ranks.agreePlan(run.grid, run.plan.slabs);
}

// Everything between the input file and the discretization, in the pipeline's words: the
// budget, the spill directory, the input opened and charged, scan, plan.
Status prepareRun(const std::string& input, const GridOptions& grid_options, const BudgetOptions& options,
                  const RunShape& shape, BudgetStats& stats, PreparedRun& run) {
  stats = BudgetStats();
  const uint64_t limit = options.max_ram_bytes ? options.max_ram_bytes : defaultRamBudgetBytes();
  stats.budget_bytes = limit;
  run.budget = std::make_unique<RamBudget>(limit);
  const int threads = tbb::this_task_arena::max_concurrency();
  RunFootprint footprint = footprintOfShape(shape, threads);
  MI_RETURN_IF_ERROR(SpillManager::create(options.tmp_dir, options.spill_disk_cap_bytes, run.manager));
  MI_RETURN_IF_ERROR(
      openInput(input, options, limit, footprint.process_bytes, threads, *run.manager, stats, run.input));
  footprint.input_bytes = run.input.bytes;
  footprint.input_what = run.input.what;
  if (RunProgress* progress = options.progress) {
    progress->plan({RunStage::kScan, RunStage::kPlan, RunStage::kDiscretize, RunStage::kReconstruct});
    if (shape.publishes_close_holes) progress->plan({RunStage::kCloseHoles});
  }
  MI_RETURN_IF_ERROR(scanGrid(input, grid_options, options, stats, run));
  chargeGridStages(run, shape, options, threads, stats, footprint);
  MI_RETURN_IF_ERROR(planSlabs(footprint, options, stats, run));
  if (options.ranks) MI_RETURN_IF_ERROR(agreeRankSlabs(footprint, options, *options.ranks, run));
  stats.spill_buffer_bytes = run.plan.spill_buffer_bytes;
  stats.reserved_peak_bytes = run.budget->peakReservedBytes();
  return Status::ok();
}

// The figures of the run's disk side and the input's state after the pipeline ran.
Status finishRun(const std::string& input, PreparedRun& run, const Status& status, BudgetStats& stats) {
  if (run.input.windowed) stats.dereference = run.input.windowed->stats();
  stats.spill_files = run.manager->filesCreated();
  stats.spill_peak_disk_bytes = run.manager->peakBytesOnDisk();
  if (run.input.mapped) MI_RETURN_IF_ERROR(run.input.mapped->status());
  if (!status.isOk()) return Status(status.code(), input + ": " + status.message());
  return Status::ok();
}

// Runs `pipeline(faces, store)` on the prepared run's faces and spill store (the pipeline
// publishes its own stages), then collects the figures of the disk side.
template <class Pipeline>
Status runThroughStore(const std::string& input, PreparedRun& run, BudgetStats& stats, Pipeline&& pipeline) {
  Status status;
  {
    SpillSlabStore store(run.grid, run.plan.slabs, *run.manager, run.plan.spill_buffer_bytes,
                         run.input.view->attributeLayout().stride());
    status = pipeline(*run.faces, store);
    stats.spill = store.stats();
  }
  return finishRun(input, run, status, stats);
}

}  // namespace

Status resampleFileWithinBudget(const std::string& input, const GridOptions& grid_options, const BudgetOptions& options,
                                MeshSink& sink, BudgetStats& stats) {
  PreparedRun run;
  RunShape shape;
  shape.output_kept_for_simplify = options.output_kept_for_simplify;
  MI_RETURN_IF_ERROR(prepareRun(input, grid_options, options, shape, stats, run));
  MI_RETURN_IF_ERROR(runThroughStore(input, run, stats, [&](const MeshView& faces, SpillSlabStore& store) {
    if (options.ranks)
      return options.ranks->resample(faces, run.grid, run.plan.slabs, store, sink, stats.resample, options.inside,
                                     options.cancel, options.progress);
    return resample(faces, run.grid, run.plan.slabs, store, sink, stats.resample, options.inside, options.cancel,
                    options.progress);
  }));
  stats.resample.seconds.scan = run.scan_seconds;
  return Status::ok();
}

Status resamplePyramidFileWithinBudget(const std::string& input, const GridOptions& grid_options,
                                       const BudgetOptions& options, std::span<MeshSink* const> sinks,
                                       BudgetStats& stats, PyramidStats& pyramid) {
  if (options.inside != InsideRule::kNonZero || options.lod_level >= 0 || options.output_kept_for_simplify)
    return invalidArgument("a pyramid is sealed with the default inside rule, on its own grid, into files");
  if (options.ranks) return invalidArgument("a pyramid does not run across ranks");
  PreparedRun run;
  RunShape shape;
  shape.slab_factor = kPyramidSlabFactor;
  shape.bytes_per_line = kSlabBytesPerLine;  // each level keeps per-line windings beside its tables
  shape.outputs = int(sinks.size());
  shape.publishes_close_holes = false;
  MI_RETURN_IF_ERROR(prepareRun(input, grid_options, options, shape, stats, run));
  MI_RETURN_IF_ERROR(runThroughStore(input, run, stats, [&](const MeshView& view, SlabStore& store) {
    return resamplePyramid(view, run.grid, run.plan.slabs, store, sinks, pyramid, options.cancel, options.progress);
  }));
  pyramid.scan_seconds = run.scan_seconds;
  if (!pyramid.levels.empty()) {
    ResampleStats& level0 = stats.resample;
    const LodLevelStats& l0 = pyramid.levels[0];
    level0.input_triangles = pyramid.input_triangles;
    level0.grid = l0.grid;
    level0.slabs = l0.slabs;
    level0.intercepts_found = pyramid.intercepts_found;
    level0.intercepts_kept = l0.intercepts_kept;
    level0.reconstruct = l0.reconstruct;
    level0.seconds.scan = run.scan_seconds;
    level0.seconds.discretize = pyramid.discretize_seconds;
    level0.seconds.reconstruct = l0.seconds;
  }
  return Status::ok();
}

}  // namespace mi::ooc
