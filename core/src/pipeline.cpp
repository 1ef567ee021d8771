#include "mi/pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "mi/mesh_slab_source.h"
#include "mi/parallel.h"

namespace mi {

namespace {

constexpr size_t kTriangleGrain = 8192;

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

Status scanBounds(const MeshView& mesh, Aabb& bounds, const CancelToken* cancel) {
  if (mesh.triangleCount() == 0) return invalidArgument("the input has no triangles");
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
  MI_RETURN_IF_ERROR(forEachRange(0, mesh.triangleCount(), kTriangleGrain, cancel, [&](size_t lo, size_t hi) {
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
  if (bad != SIZE_MAX) return invalidArgument("triangle " + std::to_string(bad) + " has a non-finite coordinate");
  return Status::ok();
}

Status scanGrid(const MeshView& mesh, const GridOptions& options, GridSpec& grid) {
  Aabb bounds;
  MI_RETURN_IF_ERROR(scanBounds(mesh, bounds));
  return makeGrid(bounds, options, grid);
}

Status reconstructSlabs(SlabSource& source, const GridSpec& grid, const SlabPlan& plan, MeshSink& sink,
                        ReconstructStats& stats, StageSeconds& seconds, const CancelToken* cancel) {
  ReconstructOptions options;
  options.cancel = cancel;
  SlabReconstructor reconstructor(grid, sink, options);
  for (int s = 0; s < plan.slabCount(); ++s) {
    MI_RETURN_IF_ERROR(checkCancel(cancel));
    auto start = std::chrono::steady_clock::now();
    SlabTables tables;
    MI_RETURN_IF_ERROR(source.slab(s, tables));
    seconds.seal += secondsSince(start);
    start = std::chrono::steady_clock::now();
    MI_RETURN_IF_ERROR(reconstructor.addSlab(tables));
    seconds.reconstruct += secondsSince(start);
  }
  stats = reconstructor.stats();
  return Status::ok();
}

Status resample(const MeshView& mesh, const GridSpec& grid, const SlabPlan& plan, SlabStore& store,
                MeshSink& sink, ResampleStats& stats, InsideRule inside, const CancelToken* cancel) {
  stats.input_triangles = mesh.triangleCount();
  stats.grid = grid;
  stats.slabs = plan.slabCount();
  stats.inside = inside;
  MeshSlabSource source(mesh, grid, plan, store, inside, cancel);
  const auto start = std::chrono::steady_clock::now();
  MI_RETURN_IF_ERROR(source.discretize());
  stats.seconds.discretize = secondsSince(start);
  MI_RETURN_IF_ERROR(reconstructSlabs(source, grid, plan, sink, stats.reconstruct, stats.seconds, cancel));
  stats.intercepts_found = source.interceptsFound();
  stats.intercepts_kept = source.interceptsKept();
  return Status::ok();
}

Status resampleInMemory(const MeshView& mesh, const GridOptions& options, int slab_count, MeshSink& sink,
                        ResampleStats& stats) {
  const auto start = std::chrono::steady_clock::now();
  GridSpec grid;
  MI_RETURN_IF_ERROR(scanGrid(mesh, options, grid));
  const double scan_seconds = secondsSince(start);
  const SlabPlan plan(grid, slab_count);
  MemorySlabStore store(plan.slabCount());
  MI_RETURN_IF_ERROR(resample(mesh, grid, plan, store, sink, stats));
  stats.seconds.scan = scan_seconds;
  return Status::ok();
}

}  // namespace mi
