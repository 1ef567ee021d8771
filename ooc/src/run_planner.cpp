#include "mi/ooc/run_planner.h"

#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>

#include "mi/ooc/mesh_reader.h"

namespace mi::ooc {

namespace {

constexpr uint64_t kMiB = uint64_t(1) << 20;
// The factor on the sampled intercept estimate, as BudgetOptions::safety.
constexpr double kDefaultSafety = 1.5;

// MemoryMeshSink holds 24 B of position and about 24 B of triangles per kept intercept, and
// its vectors grow by doubling (per estimated record, which the safety factor already scales).
constexpr double kHeldOutputBytesPerRecord = 64;
// meshoptimizer's simplifier (positions as floats, indices, remap, quadrics, adjacency,
// collapse candidates), the result buffer, the compacted candidate and analyzeTopology's
// edge map. Measured: the bunny at --cells 2e7 (291k estimated records, 581k output
// triangles) peaks 71 MiB above the same run without --target-faces, 244 B per estimated
// record; held output and simplifier together are charged 224 B times the safety factor 1.5.
constexpr double kSimplifyBytesPerRecord = 160;

uint64_t recordsBytes(const LayerLoad& load, double safety, double bytes_per_record) {
  return uint64_t(std::ceil(load.total * safety * bytes_per_record));
}

uint64_t scaled(uint64_t bytes, double factor) { return uint64_t(std::ceil(double(bytes) * factor)); }

uint64_t fixedBytes(const RunFootprint& f) {
  return f.process_bytes + f.input_bytes + f.discretize_bytes + f.output_bytes + f.message_bytes;
}

// Refuses, with kBudgetExceeded, a grid of a boolean or a scene whose working set passes `limit`
// (the run's --max-ram) before a single intercept: one slab's node classification (a byte per
// node) and the line tables of two inputs and their result, plus the discretizer's per-thread
// Z-line sums. Checked once the slabs are planned and before anything is allocated, so that a
// huge --cells or --resolution fails at once with a clear message, no output and no temporary
// file, never with bad_alloc.
Status checkGridFitsInRam(const GridSpec& grid, const SlabPlan& plan, uint64_t limit) {
  int32_t layers = 0;
  for (int s = 0; s < plan.slabCount(); ++s) layers = std::max(layers, plan.end(s) - plan.begin(s));
  const uint64_t plane = uint64_t(grid.nodes[0]) * uint64_t(grid.nodes[1]);
  const int threads = tbb::this_task_arena::max_concurrency();
  const uint64_t needed =
      plane * uint64_t(layers + 1) + 3 * estimateSlabBytes(grid, layers, 0) + estimateDiscretizeBytes(grid, threads);
  if (needed <= limit) return Status::ok();
  return {StatusCode::kBudgetExceeded, "a grid of " + std::to_string(grid.cells(0)) + " x " +
                                           std::to_string(grid.cells(1)) + " x " + std::to_string(grid.cells(2)) +
                                           " cells in " + std::to_string(plan.slabCount()) + " slab(s) needs " +
                                           formatByteSize(needed) + " before any intercept, more than " +
                                           formatByteSize(limit) + " (--max-ram): use a coarser grid or more --slabs"};
}

// Intercepts charged per grid line through an analytic leaf's bounds (planSceneRun).
constexpr double kAnalyticCrossingsPerLine = 4;
// Sampling discretizes its share of the faces, which on a grid far finer than the faces costs
// about what the run itself does (minutes, before a refusal). Beyond this many sampled hits
// (about a second of discretizing) the faces' areas give the load instead.
constexpr double kMaxSamplingHits = double(uint64_t(1) << 25);
// Bytes per intercept a MemorySlabStore holds (16 B records, vector growth).
constexpr double kStoredBytesPerRecord = 24;

void addLoad(const LayerLoad& one, LayerLoad& sum) {
  if (sum.z_edges.empty()) {
    sum = one;
    return;
  }
  for (size_t i = 0; i < sum.z_edges.size(); ++i) sum.z_edges[i] += one.z_edges[i];
  for (size_t i = 0; i < sum.xy_plane.size(); ++i) sum.xy_plane[i] += one.xy_plane[i];
  sum.total += one.total;
}

// kAnalyticCrossingsPerLine intercepts on every line through `box` (world), spread over its layers.
LayerLoad analyticLoad(const GridSpec& grid, const Aabb& box) {
  LayerLoad load;
  const int32_t nz = grid.cells(2);
  load.z_edges.assign(size_t(nz), 0);
  load.xy_plane.assign(size_t(nz) + 1, 0);
  if (box.empty()) return load;
  int32_t lo[3], hi[3];
  // An unbounded leaf (an implicit surface) is clamped to the grid.
  for (int a = 0; a < 3; ++a) {
    lo[a] = int32_t(std::clamp(std::floor((box.min[a] - grid.origin[a]) / grid.cell_size), 0.0, double(grid.cells(a))));
    hi[a] = int32_t(std::clamp(std::ceil((box.max[a] - grid.origin[a]) / grid.cell_size), 0.0, double(grid.cells(a))));
  }
  const double nx = hi[0] - lo[0] + 1, ny = hi[1] - lo[1] + 1, layers = std::max(hi[2] - lo[2], 1);
  for (int32_t z = lo[2]; z <= hi[2]; ++z) load.xy_plane[size_t(z)] = kAnalyticCrossingsPerLine * (nx + ny);
  for (int32_t z = lo[2]; z < std::max(hi[2], lo[2] + 1) && z < nz; ++z)
    load.z_edges[size_t(z)] = kAnalyticCrossingsPerLine * nx * ny / layers;
  for (double v : load.z_edges) load.total += v;
  for (double v : load.xy_plane) load.total += v;
  return load;
}

}  // namespace

uint64_t largestSlabBytes(const GridSpec& grid, const LayerLoad& load, const SlabPlan& plan, double safety,
                          uint32_t attribute_bytes, uint32_t bytes_per_line) {
  uint64_t worst = 0;
  for (int s = 0; s < plan.slabCount(); ++s)
    worst =
        std::max(worst, estimateSlabBytes(grid, plan.end(s) - plan.begin(s),
                                          uint64_t(std::ceil(slabRecords(load, plan.begin(s), plan.end(s), safety))),
                                          attribute_bytes, bytes_per_line));
  return worst;
}

Status ramLimitFromFlag(const std::string& max_ram, uint64_t& limit) {
  if (max_ram.empty()) {
    limit = defaultRamBudgetBytes();
    return Status::ok();
  }
  return parseByteSize(max_ram, limit);
}

Status readInputsWithinBudget(std::span<const std::string> paths, const AttributeSelection& attributes, uint64_t limit,
                              RunFootprint& footprint, std::span<IndexedMesh> meshes) {
  MI_ASSERT(paths.size() == meshes.size());
  for (size_t i = 0; i < paths.size(); ++i) {
    const uint64_t held = footprint.process_bytes + footprint.input_bytes;
    MI_RETURN_IF_ERROR(readMesh(paths[i], meshes[i], nullptr, limit - std::min(limit, held)));
    MI_RETURN_IF_ERROR(selectAttributes(attributes, paths[i], meshes[i].attributes));
    if (meshes[i].triangles.empty()) return invalidArgument(paths[i] + ": the input has no triangles");
    footprint.input_bytes += heldMeshBytes(meshes[i]);
  }
  return Status::ok();
}

RunFootprint footprintBeforeInputs(std::string input_what) {
  RunFootprint footprint;
  footprint.process_bytes = estimateProcessBytes(tbb::this_task_arena::max_concurrency());
  footprint.input_what = std::move(input_what);
  return footprint;
}

std::string describeFootprint(const RunFootprint& f) {
  return "process " + formatByteSize(f.process_bytes) + ", " + f.input_what + " " + formatByteSize(f.input_bytes) +
         ", discretizer " + formatByteSize(f.discretize_bytes) + ", output " + formatByteSize(f.output_bytes) +
         (f.message_bytes ? ", message buffers " + formatByteSize(f.message_bytes) : std::string());
}

double estimateHeldOutputBytes() { return kHeldOutputBytesPerRecord; }

double estimateSimplifyBytes() { return kSimplifyBytesPerRecord; }

Status budgetTooSmall(uint64_t limit, uint64_t needed, const std::string& what) {
  const uint64_t suggestion = (needed + needed / 10 + kMiB - 1) / kMiB * kMiB;
  return {StatusCode::kBudgetExceeded, "--max-ram " + formatByteSize(limit) + " is too small for this run (" + what +
                                           "); the smallest budget that would work is about " +
                                           formatByteSize(suggestion)};
}

bool samplingFits(const GridSpec& grid, uint64_t limit) {
  const uint64_t counters =
      2 * (uint64_t(grid.nodes[2]) + 1) * sizeof(uint64_t) * uint64_t(tbb::this_task_arena::max_concurrency());
  return counters <= limit / 16;
}

Status estimateLoadFor(const MeshView& mesh, const GridSpec& grid, bool sample, LayerLoad& out,
                       const CancelToken* cancel) {
  if (sample && estimateSamplingHits(mesh, grid) <= kMaxSamplingHits) return estimateLayerLoad(mesh, grid, out, cancel);
  estimateLayerLoadFromAreas(mesh, grid, out);
  return Status::ok();
}

namespace {

// The smallest slab working set (one slab's estimateSlabBytes) this request allows: a slab of
// the requested slabs, which are then `slabs`, else of one layer each.
uint64_t thinnestSlabBytes(const GridSpec& grid, const LayerLoad& load, const RunFootprint& footprint,
                           int requested_slabs, double safety, SlabPlan& slabs) {
  uint64_t thinnest = 0;
  if (requested_slabs > 0) {
    slabs = SlabPlan(grid, requested_slabs);
    thinnest = largestSlabBytes(grid, load, slabs, safety, footprint.attribute_bytes, footprint.bytes_per_line);
  } else {
    SlabPlan unused;
    (void)planSlabs(grid, load, UINT64_MAX, safety, unused, thinnest, footprint.attribute_bytes,
                    footprint.bytes_per_line);
  }
  return thinnest;
}

// The parts of a refused run, in the order of the budget message.
std::string refusedParts(const RunFootprint& footprint, int requested_slabs, uint64_t thinnest, uint64_t kept,
                         uint64_t held, uint64_t after) {
  std::string what = describeFootprint(footprint) + ", " +
                     (requested_slabs > 0 ? "a slab of the requested --slabs " + std::to_string(requested_slabs)
                                          : std::string("thinnest slab")) +
                     " " + formatByteSize(thinnest);
  if (kept) what += ", surface kept for the hole closer " + formatByteSize(kept);
  if (held) what += ", output kept in RAM " + formatByteSize(held);
  if (after > footprint.process_bytes + held)
    what += ", then simplifying it " + formatByteSize(after - footprint.process_bytes);
  return what;
}

// The slabs planned in what the fixed parts leave: the spill buffers hold everything (no disk
// at all) when that fits, else the slabs get half of what is left; never thinner than one layer.
Status planSlabsInWhatIsLeft(const GridSpec& grid, const LayerLoad& load, const RunFootprint& footprint, double safety,
                             uint64_t thinnest_one, const RamBudget& budget, SlabPlan& slabs) {
  const uint64_t stores = uint64_t(footprint.spill_stores);
  const uint64_t stores_min = stores * kMinSpillBufferBytes;
  const uint64_t left = budget.availableBytes();
  const uint64_t spill_need =
      stores ? std::max(recordsBytes(load, safety, double(sizeof(LineRecord) + footprint.attribute_bytes)), stores_min)
             : 0;
  const uint64_t keep_all = left > spill_need ? left - spill_need : 0;
  const uint64_t slab_budget = std::max(keep_all, (left - stores_min) / 2);
  uint64_t needed = 0;
  const uint64_t per_slab = std::max(uint64_t(double(slab_budget) / footprint.slab_factor), thinnest_one);
  return planSlabs(grid, load, per_slab, safety, slabs, needed, footprint.attribute_bytes, footprint.bytes_per_line);
}

}  // namespace

Status planRun(const GridSpec& grid, const LayerLoad& load, const RunFootprint& footprint, RamBudget& budget,
               int requested_slabs, double safety, RunPlan& out) {
  const uint64_t limit = budget.limitBytes();
  const uint64_t stores = uint64_t(footprint.spill_stores);
  const uint64_t held = recordsBytes(load, safety, footprint.held_bytes_per_record);
  // A reconstructor keeps the triangles of one shared plane at a time (any plan's boundary).
  const double densest_plane =
      load.xy_plane.empty() ? 0 : *std::max_element(load.xy_plane.begin(), load.xy_plane.end());
  const uint64_t kept =
      scaled(estimateKeptSurfaceBytes(uint64_t(std::ceil(densest_plane * safety))), footprint.kept_surface_factor);
  const uint64_t after = footprint.process_bytes + held + recordsBytes(load, safety, footprint.after_bytes_per_record);

  const uint64_t thinnest_one = thinnestSlabBytes(grid, load, footprint, requested_slabs, safety, out.slabs);
  const uint64_t thinnest = scaled(thinnest_one, footprint.slab_factor);
  const uint64_t during = fixedBytes(footprint) + held + kept + thinnest + stores * kMinSpillBufferBytes;
  if (std::max(during, after) > limit)
    return budgetTooSmall(limit, std::max(during, after),
                          refusedParts(footprint, requested_slabs, thinnest, kept, held, after));
  MI_RETURN_IF_ERROR(budget.reserve(MemoryTag::kProcess, footprint.process_bytes, out.process));
  MI_RETURN_IF_ERROR(budget.reserve(MemoryTag::kInputPages, footprint.input_bytes, out.input));
  MI_RETURN_IF_ERROR(budget.reserve(MemoryTag::kDiscretize, footprint.discretize_bytes, out.discretize));
  MI_RETURN_IF_ERROR(budget.reserve(MemoryTag::kOutput, footprint.output_bytes, out.output));
  MI_RETURN_IF_ERROR(budget.reserve(MemoryTag::kMessages, footprint.message_bytes, out.messages));
  MI_RETURN_IF_ERROR(budget.reserve(MemoryTag::kOutput, held, out.held_output));
  out.held_output_bytes = held;
  MI_RETURN_IF_ERROR(budget.reserve(MemoryTag::kSlab, kept, out.kept_surface));
  out.kept_surface_bytes = kept;

  if (requested_slabs <= 0)
    MI_RETURN_IF_ERROR(planSlabsInWhatIsLeft(grid, load, footprint, safety, thinnest_one, budget, out.slabs));
  out.slab_bytes =
      scaled(largestSlabBytes(grid, load, out.slabs, safety, footprint.attribute_bytes, footprint.bytes_per_line),
             footprint.slab_factor);
  MI_RETURN_IF_ERROR(budget.reserve(MemoryTag::kSlab, out.slab_bytes, out.slab));
  if (stores == 0) return Status::ok();
  const uint64_t spill = budget.availableBytes();
  MI_RETURN_IF_ERROR(budget.reserve(MemoryTag::kSpillBuffers, spill, out.spill));
  out.spill_buffer_bytes = spill / stores;
  return Status::ok();
}

Status planMeshesRun(const GridSpec& grid, std::span<const MeshView* const> inputs, const RunFootprint& base,
                     RamBudget& budget, int requested_slabs, RunPlan& out) {
  const int threads = tbb::this_task_arena::max_concurrency();
  RunFootprint footprint = base;
  footprint.spill_stores = int(inputs.size());
  footprint.discretize_bytes = 0;
  for (const MeshView* input : inputs) {
    const uint32_t stride = input->attributeLayout().stride();
    footprint.discretize_bytes += estimateDiscretizeBytes(grid, threads, stride);
    footprint.attribute_bytes += stride;
  }
  footprint.output_bytes = estimateOutputBytes(grid);
  // Each input's slab tables and the combined result (at most their sum) are held together.
  footprint.slab_factor = 2;
  const bool fits = samplingFits(grid, budget.limitBytes());
  LayerLoad load;
  for (const MeshView* input : inputs) {
    LayerLoad one;
    MI_RETURN_IF_ERROR(estimateLoadFor(*input, grid, fits, one));
    addLoad(one, load);
  }
  MI_RETURN_IF_ERROR(planRun(grid, load, footprint, budget, requested_slabs, kDefaultSafety, out));
  return checkGridFitsInRam(grid, out.slabs, budget.limitBytes());
}

Status planSceneRun(const GridSpec& grid, const SceneLeaves& leaves, const RunFootprint& base, RamBudget& budget,
                    int requested_slabs, RunPlan& out) {
  const int threads = tbb::this_task_arena::max_concurrency();
  RunFootprint footprint = base;
  footprint.spill_stores = 0;
  footprint.discretize_bytes = 0;
  for (const MeshView* mesh : leaves.meshes) {
    const uint32_t stride = mesh->attributeLayout().stride();
    footprint.discretize_bytes += estimateDiscretizeBytes(grid, threads, stride);
    footprint.attribute_bytes += stride;
  }
  footprint.output_bytes = estimateOutputBytes(grid);
  // Every node holds one slab's tables; an operator's result is at most its children's sum.
  footprint.slab_factor = std::max(2, leaves.sources);
  const bool fits = samplingFits(grid, budget.limitBytes());
  LayerLoad load;
  for (const MeshView* mesh : leaves.meshes) {
    LayerLoad one;
    MI_RETURN_IF_ERROR(estimateLoadFor(*mesh, grid, fits, one));
    footprint.input_bytes +=
        recordsBytes(one, kDefaultSafety, kStoredBytesPerRecord + mesh->attributeLayout().stride());
    addLoad(one, load);
  }
  if (!leaves.meshes.empty()) footprint.input_what += " and their intercepts";
  for (const Aabb& box : leaves.analytic) addLoad(analyticLoad(grid, box), load);
  if (load.z_edges.empty()) load = analyticLoad(grid, Aabb{});
  MI_RETURN_IF_ERROR(planRun(grid, load, footprint, budget, requested_slabs, kDefaultSafety, out));
  return checkGridFitsInRam(grid, out.slabs, budget.limitBytes());
}

}  // namespace mi::ooc
