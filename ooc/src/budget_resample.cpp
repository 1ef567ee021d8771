#include "mi/ooc/budget_resample.h"

#include <tbb/task_arena.h>

#include <chrono>
#include <cstdlib>
#include <memory>
#include <utility>

#include "mi/grid_sizing.h"
#include "mi/ooc/external_dereference.h"
#include "mi/ooc/mapped_mesh.h"
#include "mi/ooc/mesh_reader.h"
#include "mi/ooc/ram_budget.h"
#include "mi/ooc/slab_planner.h"
#include "mi/ooc/windowed_mesh.h"
#include "mi/progress_view.h"

namespace mi::ooc {

namespace {

constexpr uint64_t kMiB = uint64_t(1) << 20;
// Below this the spill store would write frames too small to compress well.
constexpr uint64_t kMinSpillBufferBytes = 4 * kMiB;
// Faces a worker decodes per batch (mesh_slab_source.cpp and pipeline.cpp use 8192).
constexpr uint64_t kBatchFaces = 8192;
// An indexed input keeps its vertex array resident only while it takes at most this share of
// the budget left beside the process (1/4); beyond it the workers share that much as vertex
// windows and the faces outside them are dereferenced first (windowed_mesh.h).
constexpr uint64_t kMaxVertexArrayShare = 4;

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

Status tooSmall(uint64_t budget, uint64_t needed, const std::string& what) {
  // A tenth more than the sum: the process itself grows a little between runs.
  const uint64_t suggestion = (needed + needed / 10 + kMiB - 1) / kMiB * kMiB;
  return {StatusCode::kBudgetExceeded, "--max-ram " + formatByteSize(budget) + " is too small for this run (" + what +
                                           "); the smallest budget that would work is about " +
                                           formatByteSize(suggestion)};
}

// How a mapped indexed PLY is served: the whole vertex array resident when it takes at most
// 1/kMaxVertexArrayShare of `available` (the budget beside the process), else a window of that
// share per worker and the outlier faces dereferenced with half of what is left.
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
  const uint64_t index_bytes = plan.resident ? 0 : WindowedMesh::indexBytes(mesh.triangleCount());
  const uint64_t per_worker = WindowedMesh::residentBytesPerWorker(mesh, plan.options.window_vertices, kBatchFaces,
                                                                    mesh.attributeLayout().stride());
  plan.input_bytes = (plan.resident ? mesh.vertexBytes() : index_bytes) + uint64_t(threads) * per_worker;
  // The join runs before the discretizer: it may use what the run's later stages will take.
  const uint64_t left =
      available - std::min(available, index_bytes + uint64_t(threads) * mesh.residentWindowBytes(kBatchFaces));
  plan.options.dereference.ram_bytes = std::max(left / 2, OutlierJoin::minimumRamBytes(threads));
  return plan;
}

}  // namespace

Status resampleFileWithinBudget(const std::string& input, const GridOptions& grid_options, const BudgetOptions& options,
                                MeshSink& sink, BudgetStats& stats) {
  stats = BudgetStats();
  const uint64_t limit = options.max_ram_bytes ? options.max_ram_bytes : defaultRamBudgetBytes();
  stats.budget_bytes = limit;
  RamBudget budget(limit);
  const int threads = tbb::this_task_arena::max_concurrency();
  RunProgress* progress = options.progress;
  // Measured before the input is mapped: its pages are charged separately.
  const uint64_t process_bytes = estimateProcessBytes(threads);

  std::string tmp_dir = options.tmp_dir;
  if (tmp_dir.empty()) {
    const char* env = std::getenv("TMPDIR");
    tmp_dir = env && *env ? env : "/tmp";
  }
  std::unique_ptr<SpillManager> manager;
  MI_RETURN_IF_ERROR(SpillManager::create(tmp_dir, options.spill_disk_cap_bytes, manager));

  // Input: mapped when the format allows, else read into RAM and charged at its real size.
  std::unique_ptr<MappedMesh> mapped;
  std::unique_ptr<WindowedMesh> windowed;
  IndexedMesh in_ram;
  std::unique_ptr<IndexedMeshView> in_ram_view;
  const MeshView* view = nullptr;
  uint64_t input_bytes = 0;
  std::string input_what;
  Status status = MappedMesh::open(input, mapped);
  if (status.isOk()) MI_RETURN_IF_ERROR(mapped->keepAttributes(options.attributes));
  if (status.isOk() && mapped->isPly()) {
    WindowPlan window = planWindow(*mapped, limit - std::min(limit, process_bytes), threads);
    window.options.dereference.cancel = options.cancel;
    stats.mapped = true;
    input_bytes = window.input_bytes;
    input_what = "mapped input: " + (window.resident ? "vertex array " + formatByteSize(mapped->vertexBytes())
                                                     : "vertex window of " + std::to_string(window.options.window_vertices) +
                                                           " vertices per thread");
    // Checked before the join, which may take a while: the rest is checked after planning.
    if (process_bytes + input_bytes + kMinSpillBufferBytes > limit)
      return tooSmall(limit, process_bytes + input_bytes + kMinSpillBufferBytes,
                      "process " + formatByteSize(process_bytes) + ", " + input_what);
    if (!window.resident) {
      if (progress) progress->plan({RunStage::kDereference});
      beginStage(progress, RunStage::kDereference, 0);
      stats.dereferenced_vertex_bytes = mapped->vertexBytes();
    }
    MI_RETURN_IF_ERROR(WindowedMesh::open(*mapped, *manager, window.options, windowed, stats.dereference));
    view = windowed.get();
  } else if (status.isOk()) {
    stats.mapped = true;
    input_bytes = uint64_t(threads) * mapped->residentWindowBytes(kBatchFaces);
    input_what = "mapped input";
    view = mapped.get();
  } else if (status.code() == StatusCode::kUnsupported) {
    if (progress) progress->plan({RunStage::kRead});
    beginStage(progress, RunStage::kRead, 0);
    const auto start = std::chrono::steady_clock::now();
    ReadReport read_report;
    MI_RETURN_IF_ERROR(readMesh(input, in_ram, &read_report));
    MI_RETURN_IF_ERROR(selectAttributes(options.attributes, input, in_ram.attributes));
    stats.read_seconds = secondsSince(start);
    stats.reader_warnings = std::move(read_report.warnings);
    input_bytes = in_ram.positions.capacity() * sizeof(Vec3d) + in_ram.triangles.capacity() * sizeof(TriangleIndices) +
                  in_ram.attributes.values.capacity();
    input_what = "input read into RAM (not binary PLY/STL)";
    in_ram_view = std::make_unique<IndexedMeshView>(in_ram);
    view = in_ram_view.get();
  } else {
    return status;
  }

  // Scan: bounds and grid.
  if (progress) progress->plan({RunStage::kScan, RunStage::kPlan, RunStage::kDiscretize, RunStage::kReconstruct,
                                RunStage::kCloseHoles});
  const ProgressMeshView counted(*view, progress);
  beginStage(progress, RunStage::kScan, view->triangleCount());
  auto start = std::chrono::steady_clock::now();
  Aabb bounds;
  status = scanBounds(counted, bounds, options.cancel);
  if (mapped) MI_RETURN_IF_ERROR(mapped->status());
  if (!status.isOk()) return Status(status.code(), input + ": " + status.message());
  GridOptions sized;
  status = resolveGridSizing(*view, bounds, grid_options, sized);
  if (mapped) MI_RETURN_IF_ERROR(mapped->status());
  if (!status.isOk()) return Status(status.code(), input + ": " + status.message());
  stats.resample.aimed_output_triangles = sized.output_triangles;
  GridSpec grid;
  MI_RETURN_IF_ERROR(makeGrid(bounds, sized, grid));
  const double scan_seconds = secondsSince(start);

  // Plan. The fixed parts and the smallest slab give the smallest budget that works, checked
  // before anything is discretized; then slabs and spill buffers share what is left.
  beginStage(progress, RunStage::kPlan, 0);
  LayerLoad load;
  MI_RETURN_IF_ERROR(estimateLayerLoad(*view, grid, load, options.cancel));
  stats.estimated_records = load.total;
  const uint32_t attribute_bytes = view->attributeLayout().stride();
  stats.attributes = view->attributeLayout();
  const uint64_t discretize_bytes = estimateDiscretizeBytes(grid, threads, attribute_bytes);
  const uint64_t output_bytes = estimateOutputBytes(grid);
  uint64_t one_layer_bytes = 0;
  SlabPlan plan;
  (void)planSlabs(grid, load, UINT64_MAX, options.safety, plan, one_layer_bytes, attribute_bytes);
  const uint64_t fixed = process_bytes + input_bytes + discretize_bytes + output_bytes;
  const uint64_t smallest = fixed + one_layer_bytes + kMinSpillBufferBytes;
  if (smallest > limit)
    return tooSmall(limit, smallest,
                    "process " + formatByteSize(process_bytes) + ", " + input_what + ", discretizer " +
                        formatByteSize(discretize_bytes) + ", output " + formatByteSize(output_bytes) +
                        ", thinnest slab " + formatByteSize(one_layer_bytes));
  Reservation process, input_pages, discretize_buffers, output_buffers;
  MI_RETURN_IF_ERROR(budget.reserve(MemoryTag::kProcess, process_bytes, process));
  MI_RETURN_IF_ERROR(budget.reserve(MemoryTag::kInputPages, input_bytes, input_pages));
  MI_RETURN_IF_ERROR(budget.reserve(MemoryTag::kDiscretize, discretize_bytes, discretize_buffers));
  MI_RETURN_IF_ERROR(budget.reserve(MemoryTag::kOutput, output_bytes, output_buffers));

  const uint64_t left = budget.availableBytes();
  const uint64_t all_records_bytes = uint64_t(load.total * options.safety) * (sizeof(LineRecord) + attribute_bytes);
  uint64_t slab_bytes = 0;
  if (options.slabs > 0) {
    plan = SlabPlan(grid, options.slabs);
  } else {
    // Aim for the spill buffers to hold everything (no disk at all) when that fits.
    const uint64_t spill_need = std::max(all_records_bytes, kMinSpillBufferBytes);
    const uint64_t keep_all = left > spill_need ? left - spill_need : 0;
    const uint64_t slab_budget = std::max(keep_all, (left - kMinSpillBufferBytes) / 2);
    uint64_t needed = 0;
    MI_RETURN_IF_ERROR(
        planSlabs(grid, load, std::max(slab_budget, one_layer_bytes), options.safety, plan, needed, attribute_bytes));
  }
  for (int s = 0; s < plan.slabCount(); ++s)
    slab_bytes = std::max(slab_bytes, estimateSlabBytes(grid, plan.end(s) - plan.begin(s),
                                                        uint64_t(slabRecords(load, plan.begin(s), plan.end(s), options.safety)),
                                                        attribute_bytes));
  Reservation slab_tables, spill_buffers;
  if (slab_bytes + kMinSpillBufferBytes > left)
    return tooSmall(limit, fixed + slab_bytes + kMinSpillBufferBytes,
                    "a slab of the requested --slabs " + std::to_string(options.slabs) + " needs " + formatByteSize(slab_bytes));
  MI_RETURN_IF_ERROR(budget.reserve(MemoryTag::kSlab, slab_bytes, slab_tables));
  const uint64_t spill_buffer = budget.availableBytes();
  MI_RETURN_IF_ERROR(budget.reserve(MemoryTag::kSpillBuffers, spill_buffer, spill_buffers));
  stats.spill_buffer_bytes = spill_buffer;
  stats.reserved_peak_bytes = budget.peakReservedBytes();

  {
    SpillSlabStore store(grid, plan, *manager, spill_buffer, attribute_bytes);
    status = resample(*view, grid, plan, store, sink, stats.resample, options.inside, options.cancel, progress);
    stats.resample.seconds.scan = scan_seconds;
    stats.spill = store.stats();
  }
  stats.spill_files = manager->filesCreated();
  stats.spill_peak_disk_bytes = manager->peakBytesOnDisk();
  if (mapped) MI_RETURN_IF_ERROR(mapped->status());
  if (!status.isOk()) return Status(status.code(), input + ": " + status.message());
  return Status::ok();
}

}  // namespace mi::ooc
