#include "mi/pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "mi/elapsed.h"
#include "mi/face_batch.h"
#include "mi/grid_sizing.h"
#include "mi/mesh_slab_source.h"
#include "mi/parallel.h"
#include "mi/progress_view.h"

namespace mi {

Status scanBounds(const MeshView& mesh, Aabb& bounds, const CancelToken* cancel, size_t first_index) {
  if (mesh.triangleCount() == 0) return invalidArgument("the input has no triangles");
  // Known bounds skip the pass below and its per-batch checks.
  MI_RETURN_IF_ERROR(checkCancel(cancel));
  if (auto known = mesh.knownBounds()) {
    bounds = *known;
    return Status::ok();
  }
  struct Partial {
    Aabb box;
    std::vector<Triangle> batch;
    size_t bad = SIZE_MAX;
  };
  PerThread<Partial> partial;
  MI_RETURN_IF_ERROR(forEachRange(0, mesh.triangleCount(), kFaceBatch, cancel, [&](size_t lo, size_t hi) {
    Partial& p = partial.local();
    p.batch.resize(hi - lo);
    mesh.triangles(lo, hi - lo, p.batch.data());
    for (size_t i = 0; i < p.batch.size(); ++i)
      for (const Vec3d& v : p.batch[i]) {
        if (std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z)) p.box.add(v);
        else p.bad = std::min(p.bad, lo + i);
      }
  }));
  size_t bad = SIZE_MAX;
  bounds = Aabb();
  for (const Partial& p : partial) {
    bounds.add(p.box);
    bad = std::min(bad, p.bad);
  }
  if (bad != SIZE_MAX)
    return parseError("triangle " + std::to_string(first_index + bad) + " has a non-finite coordinate");
  return Status::ok();
}

Status scanGrid(const MeshView& mesh, const GridOptions& options, GridSpec& grid, const CancelToken* cancel,
                GridOptions* resolved) {
  Aabb bounds;
  MI_RETURN_IF_ERROR(scanBounds(mesh, bounds, cancel));
  GridOptions sized;
  MI_RETURN_IF_ERROR(resolveGridSizing(mesh, bounds, options, sized));
  if (resolved) *resolved = sized;
  return makeGrid(bounds, sized, grid);
}

Status reconstructSlabs(SlabSource& source, const GridSpec& grid, const SlabPlan& plan, MeshSink& sink,
                        ReconstructStats& stats, StageSeconds& seconds, const CancelToken* cancel,
                        RunProgress* progress) {
  if (!source.attributeLayout().empty()) MI_RETURN_IF_ERROR(sink.setAttributeLayout(source.attributeLayout()));
  ReconstructOptions options;
  options.cancel = cancel;
  options.progress = progress;
  beginStage(progress, RunStage::kReconstruct, SlabReconstructor::progressUnits(grid));
  SlabReconstructor reconstructor(grid, sink, options);
  // One table for all slabs: the line offsets (grid-sized for the Z lines) are allocated once;
  // the intercepts are released before the next slab is taken, as when each slab had its own.
  SlabTables tables;
  for (int s = 0; s < plan.slabCount(); ++s) {
    MI_RETURN_IF_ERROR(checkCancel(cancel));
    auto start = std::chrono::steady_clock::now();
    MI_RETURN_IF_ERROR(source.slab(s, tables));
    seconds.seal += secondsSince(start);
    start = std::chrono::steady_clock::now();
    MI_RETURN_IF_ERROR(reconstructor.addSlab(tables));
    seconds.reconstruct += secondsSince(start);
    for (FamilyTable& t : tables.family) {
      t.values = {};
      t.payload = {};
    }
  }
  stats = reconstructor.stats();
  return Status::ok();
}

Status resample(const MeshView& mesh, const GridSpec& grid, const SlabPlan& plan, SlabStore& store, MeshSink& sink,
                ResampleStats& stats, InsideRule inside, const CancelToken* cancel, RunProgress* progress) {
  stats.input_triangles = mesh.triangleCount();
  stats.grid = grid;
  stats.slabs = plan.slabCount();
  stats.inside = inside;
  const ProgressMeshView counted(mesh, progress);
  MeshSlabSource source(counted, grid, plan, store, inside, cancel);
  const auto start = std::chrono::steady_clock::now();
  beginStage(progress, RunStage::kDiscretize, mesh.triangleCount());
  MI_RETURN_IF_ERROR(source.discretize());
  stats.seconds.discretize = secondsSince(start);
  MI_RETURN_IF_ERROR(reconstructSlabs(source, grid, plan, sink, stats.reconstruct, stats.seconds, cancel, progress));
  stats.intercepts_found = source.interceptsFound();
  stats.intercepts_kept = source.interceptsKept();
  return Status::ok();
}

Status resampleInMemory(const MeshView& mesh, const GridOptions& options, int slab_count, MeshSink& sink,
                        ResampleStats& stats, RunProgress* progress) {
  if (progress) progress->plan({RunStage::kScan, RunStage::kDiscretize, RunStage::kReconstruct, RunStage::kCloseHoles});
  const auto start = std::chrono::steady_clock::now();
  GridSpec grid;
  GridOptions sized;
  beginStage(progress, RunStage::kScan, mesh.triangleCount());
  MI_RETURN_IF_ERROR(scanGrid(ProgressMeshView(mesh, progress), options, grid, nullptr, &sized));
  const double scan_seconds = secondsSince(start);
  const SlabPlan plan(grid, slab_count);
  MemorySlabStore store(plan.slabCount());
  stats.aimed_output_triangles = sized.output_triangles;
  MI_RETURN_IF_ERROR(resample(mesh, grid, plan, store, sink, stats, InsideRule::kNonZero, nullptr, progress));
  stats.seconds.scan = scan_seconds;
  return Status::ok();
}

}  // namespace mi
