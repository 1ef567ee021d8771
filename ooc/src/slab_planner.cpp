#include "mi/ooc/slab_planner.h"

#include <algorithm>
#include <cmath>

#include "mi/discretize.h"
#include "mi/grid_sizing.h"
#include "mi/ooc/ram_budget.h"
#include "mi/parallel.h"

namespace mi::ooc {

namespace {

constexpr size_t kSampleRun = 4096;
constexpr size_t kExactBelow = size_t(1) << 18;
constexpr size_t kSampleEvery = 32;  // one run in 32

uint64_t maxSlabBytes(const GridSpec& grid, const LayerLoad& load, const SlabPlan& plan, double safety,
                      uint32_t attribute_bytes, uint32_t bytes_per_line) {
  uint64_t worst = 0;
  for (int s = 0; s < plan.slabCount(); ++s) {
    const double records = slabRecords(load, plan.begin(s), plan.end(s), safety);
    worst = std::max(worst, estimateSlabBytes(grid, plan.end(s) - plan.begin(s), uint64_t(std::ceil(records)),
                                              attribute_bytes, bytes_per_line));
  }
  return worst;
}

}  // namespace

Status estimateLayerLoad(const MeshView& mesh, const GridSpec& grid, LayerLoad& out, const CancelToken* cancel) {
  const int32_t nz = grid.cells(2);
  const size_t n = mesh.triangleCount();
  const size_t runs = (n + kSampleRun - 1) / kSampleRun;
  const bool exact = n <= kExactBelow;
  const size_t sampled_runs = exact ? runs : std::max<size_t>(1, runs / kSampleEvery);
  struct Counts {
    std::vector<uint64_t> z, xy;
    std::vector<Triangle> batch;
    std::vector<LineHit> hits;
    uint64_t faces = 0;
  };
  PerThread<Counts> counts([&] {
    Counts c;
    c.z.assign(size_t(nz), 0);
    c.xy.assign(size_t(nz) + 1, 0);
    return c;
  });
  MI_RETURN_IF_ERROR(forEachRange(0, sampled_runs, 1, cancel, [&](size_t lo, size_t hi) {
    Counts& c = counts.local();
    for (size_t r = lo; r < hi; ++r) {
      const size_t run = exact ? r : r * runs / sampled_runs;
      const size_t first = run * kSampleRun, count = std::min(kSampleRun, n - first);
      c.batch.resize(count);
      mesh.triangles(first, count, c.batch.data());
      c.faces += count;
      for (const Triangle& t : c.batch) {
        c.hits.clear();
        discretizeTriangle(grid, {grid.snap(t[0]), grid.snap(t[1]), grid.snap(t[2])}, c.hits);
        for (const LineHit& h : c.hits) {
          if (h.axis == Axis::kZ) ++c.z[std::min<size_t>(interceptEdge(h.intercept), size_t(nz - 1))];
          else ++c.xy[std::min<size_t>(size_t(h.b), size_t(nz))];
        }
      }
    }
  }));
  out = LayerLoad();
  out.z_edges.assign(size_t(nz), 0);
  out.xy_plane.assign(size_t(nz) + 1, 0);
  for (const Counts& c : counts) {
    for (size_t i = 0; i < c.z.size(); ++i) out.z_edges[i] += double(c.z[i]);
    for (size_t i = 0; i < c.xy.size(); ++i) out.xy_plane[i] += double(c.xy[i]);
    out.sampled_faces += c.faces;
  }
  const double scale = out.sampled_faces ? double(n) / double(out.sampled_faces) : 0;
  for (double& v : out.z_edges) out.total += (v *= scale);
  for (double& v : out.xy_plane) out.total += (v *= scale);
  return Status::ok();
}

double estimateSamplingHits(const MeshView& mesh, const GridSpec& grid) {
  const size_t n = mesh.triangleCount();
  if (n == 0) return 0;
  const double share = n <= kExactBelow ? 1.0 : 1.0 / double(kSampleEvery);
  return share * std::sqrt(3.0) * estimateSurfaceArea(mesh) / (grid.cell_size * grid.cell_size);
}

void estimateLayerLoadFromAreas(const MeshView& mesh, const GridSpec& grid, LayerLoad& out) {
  const int32_t nz = grid.cells(2);
  // Differences of a piecewise-constant density over layers (Z hits) and planes (X/Y hits).
  std::vector<double> z_step(size_t(nz) + 1, 0), xy_step(size_t(nz) + 2, 0);
  std::vector<Triangle> batch;
  const size_t n = mesh.triangleCount();
  for (size_t first = 0; first < n; first += kSampleRun) {
    batch.resize(std::min(kSampleRun, n - first));
    mesh.triangles(first, batch.size(), batch.data());
    for (const Triangle& t : batch) {
      Vec3d g[3];
      for (int c = 0; c < 3; ++c)
        for (int a = 0; a < 3; ++a) g[c][a] = (t[c][a] - grid.origin[a]) / grid.cell_size;
      const Vec3d area = cross(g[1] - g[0], g[2] - g[0]);
      const double z_hits = std::abs(area.z) / 2, xy_hits = (std::abs(area.x) + std::abs(area.y)) / 2;
      const double lo = std::clamp(std::min({g[0].z, g[1].z, g[2].z}), 0.0, double(nz));
      const double hi = std::clamp(std::max({g[0].z, g[1].z, g[2].z}), 0.0, double(nz));
      const size_t l0 = size_t(std::min(std::floor(lo), double(nz - 1))),
                   l1 = size_t(std::min(std::floor(hi), double(nz - 1)));
      const double layers = double(l1 - l0 + 1);
      z_step[l0] += z_hits / layers;
      z_step[l1 + 1] -= z_hits / layers;
      const size_t p0 = size_t(std::ceil(lo)), p1 = std::max(p0, size_t(std::floor(hi)));
      const double planes = double(p1 - p0 + 1);
      xy_step[std::min(p0, size_t(nz))] += xy_hits / planes;
      xy_step[std::min(p1, size_t(nz)) + 1] -= xy_hits / planes;
    }
  }
  out = LayerLoad();
  out.z_edges.resize(size_t(nz));
  out.xy_plane.resize(size_t(nz) + 1);
  double z = 0, xy = 0;
  for (size_t l = 0; l < out.z_edges.size(); ++l) out.total += (out.z_edges[l] = (z += z_step[l]));
  for (size_t p = 0; p < out.xy_plane.size(); ++p) out.total += (out.xy_plane[p] = (xy += xy_step[p]));
  out.sampled_faces = n;
}

double slabRecords(const LayerLoad& load, int32_t begin, int32_t end, double safety) {
  double records = 0;
  for (int32_t l = begin; l < end; ++l) records += load.z_edges[size_t(l)];
  for (int32_t z = begin; z <= end; ++z) records += load.xy_plane[size_t(z)];
  return records * safety;
}

Status planSlabs(const GridSpec& grid, const LayerLoad& load, uint64_t slab_budget_bytes, double safety, SlabPlan& out,
                 uint64_t& needed_bytes, uint32_t attribute_bytes, uint32_t bytes_per_line) {
  const int32_t layers = grid.cells(2);
  const SlabPlan finest(grid, layers);
  needed_bytes = maxSlabBytes(grid, load, finest, safety, attribute_bytes, bytes_per_line);
  if (needed_bytes > slab_budget_bytes)
    return {StatusCode::kBudgetExceeded, "one cell layer needs " + formatByteSize(needed_bytes) +
                                             " for its slab tables, " + formatByteSize(slab_budget_bytes) +
                                             " are left"};
  // The worst slab shrinks (almost) monotonically with the count: bisect, then step to the
  // first count that fits.
  int lo = 1, hi = layers;
  while (lo < hi) {
    const int mid = lo + (hi - lo) / 2;
    if (maxSlabBytes(grid, load, SlabPlan(grid, mid), safety, attribute_bytes, bytes_per_line) <= slab_budget_bytes)
      hi = mid;
    else lo = mid + 1;
  }
  int count = lo;
  while (count < layers &&
         maxSlabBytes(grid, load, SlabPlan(grid, count), safety, attribute_bytes, bytes_per_line) > slab_budget_bytes)
    ++count;
  out = SlabPlan(grid, count);
  return Status::ok();
}

}  // namespace mi::ooc
