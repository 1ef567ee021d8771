#include "mi/pipeline.h"

#include <algorithm>
#include <chrono>
#include <string>

#include "mi/discretize.h"
#include "mi/intercept_table.h"
#include "mi/parallel.h"

namespace mi {

namespace {

constexpr size_t kTriangleGrain = 8192;
// Per-thread records buffered before they go to the store: large enough to amortize the
// store's lock, small enough to stay bounded per thread and slab.
constexpr size_t kFlushRecords = size_t(1) << 16;

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Per-thread discretization scratch: hits of the current triangle and records per slab.
struct DiscretizeScratch {
  std::vector<Triangle> batch;
  std::vector<LineHit> hits;
  std::vector<std::array<std::vector<LineRecord>, kAxisCount>> records;
  uint64_t found = 0;
  Status status;
};

class Router {
 public:
  Router(const GridSpec& grid, const SlabPlan& plan) : grid_(grid), plan_(plan) {}

  // Calls f(slab, line) for each slab whose lists hold this hit (two for X/Y hits on a plane
  // shared by two slabs).
  template <class F>
  void route(const LineHit& hit, F&& f) const {
    if (hit.axis == Axis::kZ) {
      const int s = plan_.slabOfLayer(int32_t(interceptEdge(hit.intercept)));
      f(s, layout(s).zLine(hit.a, hit.b));
      return;
    }
    const int32_t z = hit.b;
    const int32_t layers = grid_.cells(2);
    const int s = plan_.slabOfLayer(std::min(z, layers - 1));
    auto line = [&](int slab) {
      const LineLayout l = layout(slab);
      return hit.axis == Axis::kX ? l.xLine(hit.a, z) : l.yLine(hit.a, z);
    };
    if (z <= plan_.end(s)) f(s, line(s));
    if (s > 0 && z == plan_.begin(s)) f(s - 1, line(s - 1));
  }

 private:
  LineLayout layout(int s) const { return LineLayout(grid_, plan_.begin(s), plan_.end(s)); }

  const GridSpec& grid_;
  const SlabPlan& plan_;
};

Status discretizeAll(const MeshView& mesh, const GridSpec& grid, const SlabPlan& plan, SlabStore& store,
                     uint64_t& found) {
  const Router router(grid, plan);
  const size_t slabs = size_t(plan.slabCount());
  PerThread<DiscretizeScratch> scratch([&] {
    DiscretizeScratch s;
    s.records.resize(slabs);
    return s;
  });
  auto flush = [&](DiscretizeScratch& s, size_t limit) {
    for (size_t slab = 0; slab < slabs && s.status.isOk(); ++slab)
      for (int f = 0; f < kAxisCount && s.status.isOk(); ++f)
        if (s.records[slab][f].size() > limit) s.status = store.append(int(slab), Axis(f), s.records[slab][f]);
  };

  forEachRange(0, mesh.triangleCount(), kTriangleGrain, [&](size_t lo, size_t hi) {
    DiscretizeScratch& s = scratch.local();
    if (!s.status.isOk()) return;
    s.batch.resize(hi - lo);
    mesh.triangles(lo, hi - lo, s.batch.data());
    for (const Triangle& tri : s.batch) {
      s.hits.clear();
      discretizeTriangle(grid, {grid.snap(tri[0]), grid.snap(tri[1]), grid.snap(tri[2])}, s.hits);
      for (const LineHit& hit : s.hits) {
        ++s.found;
        router.route(hit, [&](int slab, uint32_t line) {
          s.records[size_t(slab)][size_t(hit.axis)].push_back({line, hit.intercept});
        });
      }
    }
    flush(s, kFlushRecords);
  });

  found = 0;
  for (DiscretizeScratch& s : scratch) {
    if (s.status.isOk()) flush(s, 0);
    MI_RETURN_IF_ERROR(s.status);
    found += s.found;
  }
  return Status::ok();
}

}  // namespace

Status scanGrid(const MeshView& mesh, const GridOptions& options, GridSpec& grid, double& seconds) {
  const auto start = std::chrono::steady_clock::now();
  if (mesh.triangleCount() == 0) return invalidArgument("the input has no triangles");
  Aabb bounds;
  if (auto known = mesh.knownBounds()) {
    bounds = *known;
  } else {
    struct Partial {
      Aabb box;
      std::vector<Triangle> batch;
      size_t bad = SIZE_MAX;
    };
    PerThread<Partial> partial;
    forEachRange(0, mesh.triangleCount(), kTriangleGrain, [&](size_t lo, size_t hi) {
      Partial& p = partial.local();
      p.batch.resize(hi - lo);
      mesh.triangles(lo, hi - lo, p.batch.data());
      for (size_t i = 0; i < p.batch.size(); ++i)
        for (const Vec3d& v : p.batch[i]) {
          if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z)) p.bad = std::min(p.bad, lo + i);
          else p.box.add(v);
        }
    });
    size_t bad = SIZE_MAX;
    for (const Partial& p : partial) {
      bounds.add(p.box);
      bad = std::min(bad, p.bad);
    }
    if (bad != SIZE_MAX) return invalidArgument("triangle " + std::to_string(bad) + " has a non-finite coordinate");
  }
  MI_RETURN_IF_ERROR(makeGrid(bounds, options, grid));
  seconds = secondsSince(start);
  return Status::ok();
}

Status resample(const MeshView& mesh, const GridSpec& grid, const SlabPlan& plan, SlabStore& store,
                MeshSink& sink, ResampleStats& stats) {
  stats.input_triangles = mesh.triangleCount();
  stats.grid = grid;
  stats.slabs = plan.slabCount();

  auto start = std::chrono::steady_clock::now();
  MI_RETURN_IF_ERROR(discretizeAll(mesh, grid, plan, store, stats.intercepts_found));
  stats.seconds.discretize = secondsSince(start);

  SlabReconstructor reconstructor(grid, sink);
  stats.intercepts_kept = 0;
  for (int s = 0; s < plan.slabCount(); ++s) {
    start = std::chrono::steady_clock::now();
    const LineLayout layout(grid, plan.begin(s), plan.end(s));
    SlabTables tables;
    tables.begin = plan.begin(s);
    tables.end = plan.end(s);
    for (int f = 0; f < kAxisCount; ++f) {
      std::vector<LineRecord> records;
      MI_RETURN_IF_ERROR(store.take(s, Axis(f), records));
      buildFamilyTable(layout.lineCount(Axis(f)), std::move(records), tables.family[f]);
      // The top plane's X/Y intercepts are also the next slab's bottom plane: count them there.
      const FamilyTable& t = tables.family[f];
      const bool shares_top = f != int(Axis::kZ) && s + 1 < plan.slabCount();
      const uint32_t plane_lines = f == 0 ? uint32_t(grid.nodes[1]) : uint32_t(grid.nodes[0]);
      stats.intercepts_kept += shares_top ? t.offsets[layout.lineCount(Axis(f)) - plane_lines] : t.values.size();
    }
    stats.seconds.seal += secondsSince(start);
    start = std::chrono::steady_clock::now();
    MI_RETURN_IF_ERROR(reconstructor.addSlab(tables));
    stats.seconds.reconstruct += secondsSince(start);
  }
  stats.reconstruct = reconstructor.stats();
  return Status::ok();
}

Status resampleInMemory(const MeshView& mesh, const GridOptions& options, int slab_count, MeshSink& sink,
                        ResampleStats& stats) {
  GridSpec grid;
  double scan_seconds = 0;
  MI_RETURN_IF_ERROR(scanGrid(mesh, options, grid, scan_seconds));
  const SlabPlan plan(grid, slab_count);
  MemorySlabStore store(plan.slabCount());
  MI_RETURN_IF_ERROR(resample(mesh, grid, plan, store, sink, stats));
  stats.seconds.scan = scan_seconds;
  return Status::ok();
}

}  // namespace mi
