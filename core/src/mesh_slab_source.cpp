#include "mi/mesh_slab_source.h"

#include <algorithm>

#include "mi/discretize.h"
#include "mi/parallel.h"

namespace mi {

namespace {

constexpr size_t kTriangleGrain = 8192;
// Per-thread records buffered before they go to the store: large enough to amortize the
// store's lock, small enough to stay bounded per thread whatever the slab count (the
// out-of-core run plans hundreds of slabs and budgets about 2^16 records per thread,
// estimateDiscretizeBytes). The bound is on the buffers' capacity, not their sizes: with 815
// slabs, 2,445 vectors each kept below a per-vector flush limit held 40 MB per thread.
constexpr size_t kThreadRecords = size_t(1) << 16;

// Per-thread discretization scratch: the current batch, its hits, and records per slab.
struct DiscretizeScratch {
  std::vector<Triangle> batch;
  std::vector<LineHit> hits;
  std::vector<std::array<std::vector<LineRecord>, kAxisCount>> records;
  std::vector<int32_t> z_winding;  // signs summed per Z line
  size_t held = 0;                 // capacity of `records`, summed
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
    const int s = plan_.slabOfLayer(std::min(z, grid_.cells(2) - 1));
    auto line = [&](int slab) {
      const LineLayout l = layout(slab);
      return hit.axis == Axis::kX ? l.xLine(hit.a, z) : l.yLine(hit.a, z);
    };
    f(s, line(s));
    if (s > 0 && z == plan_.begin(s)) f(s - 1, line(s - 1));
  }

 private:
  LineLayout layout(int s) const { return LineLayout(grid_, plan_.begin(s), plan_.end(s)); }

  const GridSpec& grid_;
  const SlabPlan& plan_;
};

}  // namespace

Status MeshSlabSource::discretize() {
  const Router router(grid_, plan_);
  const size_t slabs = size_t(plan_.slabCount());
  PerThread<DiscretizeScratch> scratch([&] {
    DiscretizeScratch s;
    s.records.resize(slabs);
    s.z_winding.assign(size_t(grid_.nodes[0]) * size_t(grid_.nodes[1]), 0);
    return s;
  });
  // Hands every buffered record to the store and gives the buffers' memory back.
  auto flush = [&](DiscretizeScratch& s) {
    for (size_t slab = 0; slab < slabs; ++slab)
      for (int f = 0; f < kAxisCount; ++f) {
        std::vector<LineRecord>& records = s.records[slab][size_t(f)];
        if (!records.empty() && s.status.isOk()) s.status = store_.append(int(slab), Axis(f), records);
        std::vector<LineRecord>().swap(records);
      }
    s.held = 0;
  };

  forEachRange(0, mesh_.triangleCount(), kTriangleGrain, [&](size_t lo, size_t hi) {
    DiscretizeScratch& s = scratch.local();
    if (!s.status.isOk()) return;
    s.batch.resize(hi - lo);
    mesh_.triangles(lo, hi - lo, s.batch.data());
    for (const Triangle& tri : s.batch) {
      s.hits.clear();
      discretizeTriangle(grid_, tri, s.hits);
      for (const LineHit& hit : s.hits) {
        ++s.found;
        if (hit.axis == Axis::kZ)
          s.z_winding[size_t(hit.b) * size_t(grid_.nodes[0]) + size_t(hit.a)] += isEntering(hit.intercept) ? 1 : -1;
        router.route(hit, [&](int slab, uint32_t line) {
          std::vector<LineRecord>& records = s.records[size_t(slab)][size_t(hit.axis)];
          const size_t capacity = records.capacity();
          records.push_back({line, hit.intercept});
          s.held += records.capacity() - capacity;
        });
      }
      if (s.held > kThreadRecords) flush(s);
    }
  });

  found_ = 0;
  z_total_.assign(size_t(grid_.nodes[0]) * size_t(grid_.nodes[1]), 0);
  z_winding_.assign(z_total_.size(), 0);
  for (DiscretizeScratch& s : scratch) {
    flush(s);
    MI_RETURN_IF_ERROR(s.status);
    found_ += s.found;
    for (size_t l = 0; l < z_total_.size(); ++l) z_total_[l] += s.z_winding[l];
  }
  return Status::ok();
}

Status MeshSlabSource::slab(int slab, SlabTables& out) {
  const LineLayout layout(grid_, plan_.begin(slab), plan_.end(slab));
  out.begin = plan_.begin(slab);
  out.end = plan_.end(slab);
  for (int f = 0; f < kAxisCount; ++f) {
    std::vector<LineRecord> records;
    MI_RETURN_IF_ERROR(store_.take(slab, Axis(f), records));
    const uint32_t lines = layout.lineCount(Axis(f));
    buildFamilyTable(lines, std::move(records), out.family[f]);
    if (f == int(Axis::kZ)) applyInsideRule(rule_, z_winding_, z_total_, out.family[f]);
    else applyInsideRule(rule_, {}, {}, out.family[f]);
    // The top plane's X/Y intercepts are also the next slab's bottom plane: count them there.
    const FamilyTable& t = out.family[f];
    const bool shares_top = f != int(Axis::kZ) && slab + 1 < plan_.slabCount();
    const uint32_t plane_lines = uint32_t(f == 0 ? grid_.nodes[1] : grid_.nodes[0]);
    kept_ += shares_top ? t.offsets[lines - plane_lines] : t.values.size();
  }
  return Status::ok();
}

}  // namespace mi
