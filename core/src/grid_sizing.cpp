#include "mi/grid_sizing.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace mi {

namespace {

constexpr uint64_t kDefaultFraction = 4;
constexpr uint64_t kDefaultFloor = 2000;
constexpr uint64_t kDefaultCeiling = 1000000;
// 64 runs of 1024 triangles: enough for an area within a few percent on scans, and a few
// pages of a mapped file per run.
constexpr size_t kSampleRuns = 64;
constexpr size_t kRunTriangles = 1024;

double triangleArea(const Triangle& t) { return 0.5 * length(cross(t[1] - t[0], t[2] - t[0])); }

}  // namespace

uint64_t defaultOutputTriangles(uint64_t input_triangles) {
  const uint64_t floor = std::min(input_triangles, kDefaultFloor);
  return std::clamp(input_triangles / kDefaultFraction, floor, kDefaultCeiling);
}

double estimateSurfaceArea(const MeshView& mesh) {
  const size_t n = mesh.triangleCount();
  if (n == 0) return 0;
  std::vector<Triangle> run;
  double sum = 0;
  size_t sampled = 0;
  const size_t runs = std::max<size_t>(1, std::min(kSampleRuns, n / kRunTriangles));
  for (size_t r = 0; r < runs; ++r) {
    const size_t first = n * r / runs;
    const size_t count = std::min(kRunTriangles, n - first);
    if (runs == 1) run.resize(n);
    else run.resize(count);
    mesh.triangles(first, run.size(), run.data());
    for (const Triangle& t : run) {
      const double a = triangleArea(t);
      if (!std::isfinite(a)) continue;
      sum += a;
      ++sampled;
    }
  }
  return sampled ? sum / double(sampled) * double(n) : 0;
}

double cellSizeForOutput(double area, uint64_t triangles) {
  return std::sqrt(kOutputTrianglesPerCellArea * area / double(std::max<uint64_t>(triangles, 1)));
}

Status resolveGridSizing(const MeshView& mesh, const Aabb& bounds, const GridOptions& options, GridOptions& out) {
  out = options;
  if (options.sizing != GridOptions::Sizing::kFromInput && options.sizing != GridOptions::Sizing::kOutputTriangles)
    return Status::ok();
  const uint64_t triangles = options.sizing == GridOptions::Sizing::kFromInput
                                 ? defaultOutputTriangles(mesh.triangleCount())
                                 : uint64_t(std::llround(options.value));
  const double area = estimateSurfaceArea(mesh);
  if (!(area > 0) || !std::isfinite(area))
    return invalidArgument("the input's triangles have no area, so no grid can be chosen from them");
  out.sizing = GridOptions::Sizing::kCellSize;
  const Vec3d extent = bounds.extent();
  const double coarsest = std::max({extent.x, extent.y, extent.z}) / kMinResolutionFromInput;
  out.value = std::min(cellSizeForOutput(area, triangles), coarsest);
  out.output_triangles = triangles;
  return Status::ok();
}

}  // namespace mi
