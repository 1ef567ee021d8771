#include "mi/mesh_slab_source.h"

#include <algorithm>
#include <cstring>
#include <utility>

#include "mi/discretize.h"
#include "mi/face_batch.h"
#include "mi/parallel.h"

namespace mi {

namespace {

// Per-thread records buffered before they go to the store: large enough to amortize the
// store's lock, and one buffer for all slabs, so that a thread holds the same 1.5 MiB whatever
// the slab count (the out-of-core run plans up to thousands of slabs; a buffer per slab used to
// grow with the count). The buffer, its copy grouped by route and one group stay under the
// 2^17 records of 16 B (and their attribute bytes) per thread that ram_budget.cpp charges.
constexpr size_t kThreadRecords = size_t(1) << 15;

// A record with the slab and family it goes to (route = slab * 3 + family).
struct RoutedRecord {
  uint32_t route;
  uint32_t line;
  Intercept intercept;
};

// Per-thread discretization scratch: the current batch (and its corners' attributes), its hits
// (and their barycentric weights), and the routed records with their attributes (`payload`,
// the run's stride bytes per record; empty without attributes).
struct DiscretizeScratch {
  std::vector<Triangle> batch;
  std::vector<uint8_t> corners;
  std::vector<LineHit> hits;
  std::vector<HitWeights> weights;
  std::vector<uint8_t> value;  // the interpolated attributes of one hit
  std::vector<RoutedRecord> records;
  std::vector<uint8_t> payload;
  std::vector<uint32_t> route_counts;
  std::vector<uint32_t> order;     // record indices grouped by route
  RecordBatch group;               // one route's records, handed to the store
  std::vector<int32_t> z_winding;  // signs summed per Z line
  uint64_t found = 0;
  Status status;
};

// Hands a thread's records to the store, one append per route, after a counting sort by route.
Status flushRecords(SlabStore& store, uint32_t stride, DiscretizeScratch& s) {
  std::fill(s.route_counts.begin(), s.route_counts.end(), 0);
  for (const RoutedRecord& r : s.records) ++s.route_counts[r.route];
  uint32_t sum = 0;
  for (uint32_t& c : s.route_counts) sum += std::exchange(c, sum);  // counts become starts
  s.order.resize(s.records.size());
  for (uint32_t i = 0; i < s.records.size(); ++i) s.order[s.route_counts[s.records[i].route]++] = i;
  uint32_t begin = 0;
  for (size_t route = 0; route < s.route_counts.size(); ++route) {
    const uint32_t end = s.route_counts[route];
    if (end == begin) continue;
    s.group.records.resize(end - begin);
    s.group.payload.resize(size_t(end - begin) * stride);
    for (uint32_t k = begin; k < end; ++k) {
      const uint32_t i = s.order[k];
      s.group.records[k - begin] = {s.records[i].line, s.records[i].intercept};
      if (stride)
        std::memcpy(s.group.payload.data() + size_t(k - begin) * stride, s.payload.data() + size_t(i) * stride, stride);
    }
    MI_RETURN_IF_ERROR(store.append(int(route / kAxisCount), Axis(route % kAxisCount), s.group));
    begin = end;
  }
  s.records.clear();
  s.payload.clear();
  return Status::ok();
}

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

// Discretizes `count` triangles (and their corners' attributes, `layout`) into the thread's
// scratch: each hit counted, a Z hit's winding summed per line, the records routed to their
// slabs and flushed to `store` every kThreadRecords.
void discretizeFaces(const GridSpec& grid, const Router& router, const AttributeLayout& layout, SlabStore& store,
                     const CancelToken* cancel, DiscretizeScratch& s, const Triangle* triangles, const uint8_t* corners,
                     size_t count) {
  const uint32_t stride = layout.stride();
  if (stride) s.value.resize(stride);
  for (size_t t = 0; t < count; ++t) {
    // A batch is a fixed count of faces but its cost grows with the faces' size in cells
    // (a coarse mesh on a fine grid crosses thousands of lines per face): check per face.
    if (cancel && cancel->requested()) return;
    s.hits.clear();
    s.weights.clear();
    discretizeTriangle(grid, triangles[t], s.hits, stride ? &s.weights : nullptr);
    for (size_t h = 0; h < s.hits.size(); ++h) {
      const LineHit& hit = s.hits[h];
      ++s.found;
      if (hit.axis == Axis::kZ)
        s.z_winding[size_t(hit.b) * size_t(grid.nodes[0]) + size_t(hit.a)] += isEntering(hit.intercept) ? 1 : -1;
      if (stride) {
        const uint8_t* corner = corners + t * 3 * stride;
        interpolateAttributes(layout, {corner, corner + stride, corner + 2 * stride}, s.weights[h], s.value.data());
      }
      router.route(hit, [&](int slab, uint32_t line) {
        s.records.push_back({uint32_t(slab) * kAxisCount + uint32_t(hit.axis), line, hit.intercept});
        if (stride) s.payload.insert(s.payload.end(), s.value.begin(), s.value.end());
      });
    }
    if (s.records.size() >= kThreadRecords) {
      s.status = flushRecords(store, stride, s);
      if (!s.status.isOk()) return;
    }
  }
}

}  // namespace

Status MeshSlabSource::discretize() {
  const Router router(grid_, plan_);
  const size_t slabs = size_t(plan_.slabCount());
  PerThread<DiscretizeScratch> scratch([&] {
    DiscretizeScratch s;
    s.records.reserve(kThreadRecords);
    s.route_counts.assign(slabs * kAxisCount, 0);
    s.z_winding.assign(size_t(grid_.nodes[0]) * size_t(grid_.nodes[1]), 0);
    return s;
  });

  const AttributeLayout& layout = mesh_.attributeLayout();
  const uint32_t stride = layout.stride();
  auto discretizeBatch = [&](DiscretizeScratch& s, const Triangle* triangles, const uint8_t* corners, size_t count) {
    discretizeFaces(grid_, router, layout, store_, cancel_, s, triangles, corners, count);
  };
  // One pass over the faces the view gives at once, then over the ones it deferred (an
  // out-of-core view's faces outside its vertex window): the records do not depend on the order.
  Status run = forEachRange(0, mesh_.triangleCount(), kFaceBatch, cancel_, [&](size_t lo, size_t hi) {
    DiscretizeScratch& s = scratch.local();
    if (!s.status.isOk()) return;
    if (stride) s.corners.resize((hi - lo) * 3 * stride);
    s.batch.resize(hi - lo);
    const size_t served = mesh_.passTriangles(lo, hi - lo, s.batch.data(), stride ? s.corners.data() : nullptr);
    discretizeBatch(s, s.batch.data(), s.corners.data(), served);
  });
  if (run.isOk()) {
    run = mesh_.finishPass([&](const FaceBlock& block) {
      DiscretizeScratch& s = scratch.local();
      if (s.status.isOk()) discretizeBatch(s, block.triangles, block.attributes, block.count);
    });
  }
  if (run.isOk()) run = checkCancel(cancel_);
  MI_RETURN_IF_ERROR(run);

  found_ = 0;
  z_total_.assign(size_t(grid_.nodes[0]) * size_t(grid_.nodes[1]), 0);
  z_winding_.assign(z_total_.size(), 0);
  for (DiscretizeScratch& s : scratch) {
    if (s.status.isOk() && !s.records.empty()) s.status = flushRecords(store_, stride, s);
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
    MI_RETURN_IF_ERROR(checkCancel(cancel_));
    RecordBatch records;
    MI_RETURN_IF_ERROR(store_.take(slab, Axis(f), records));
    const uint32_t lines = layout.lineCount(Axis(f));
    buildFamilyTable(lines, std::move(records), mesh_.attributeLayout().stride(), out.family[f]);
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
