#include "mi/mesh_compare.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "mi/parallel.h"
#include "mi/surface_distance.h"
#include "mi/surface_sampling.h"

namespace mi {

namespace {

constexpr size_t kQueryGrain = 2048;

std::vector<double> distancesTo(const SurfaceDistance& surface, const std::vector<Vec3d>& points) {
  std::vector<double> d(points.size());
  forEachRange(0, points.size(), kQueryGrain, [&](size_t lo, size_t hi) {
    for (size_t i = lo; i < hi; ++i) d[i] = surface.distance(points[i]);
  });
  return d;
}

DistanceStats oneSided(const SurfaceSamples& from, const SurfaceDistance& to) {
  DistanceStats s;
  const std::vector<double> face = distancesTo(to, from.face_points);
  const std::vector<double> feature = distancesTo(to, from.feature_points);
  double sum = 0, sum_sq = 0;
  for (double d : face) {
    sum += d;
    sum_sq += d * d;
    s.max = std::max(s.max, d);
  }
  for (double d : feature) s.max = std::max(s.max, d);
  s.face_samples = face.size();
  s.feature_samples = feature.size();
  if (!face.empty()) {
    s.mean = sum / double(face.size());
    s.rms = std::sqrt(sum_sq / double(face.size()));
  }
  return s;
}

}  // namespace

uint64_t compareMeshesWorkingBytes(uint64_t vertices, uint64_t triangles, const CompareOptions& options) {
  // Each surface's samples (24 B a face point, its distance, the vertex and edge points, which
  // grow by doubling) and each surface's distance tree (its triangles copied as doubles, 72 B,
  // with boxes and the build's items). Measured peaks beyond the meshes (meshgen blobs of 1M
  // against 4M faces, 1e5 to 4e6 samples): 139 B a triangle of both meshes, 112-116 B per
  // requested sample.
  return 150 * triangles + 48 * vertices + 128 * options.samples;
}

Status compareMeshes(const IndexedMesh& a, const IndexedMesh& b, const CompareOptions& options, MeshComparison& out) {
  if (options.samples == 0) return invalidArgument("the sample count must be positive");
  if (!(options.cell_size >= 0) || !std::isfinite(options.cell_size))
    return invalidArgument("the cell size must be a non-negative number");
  const SurfaceSamples sa = sampleSurface(a, options.samples);
  const SurfaceSamples sb = sampleSurface(b, options.samples);
  if (!(sa.area > 0)) return invalidArgument("the first mesh has no triangle of positive area");
  if (!(sb.area > 0)) return invalidArgument("the second mesh has no triangle of positive area");

  MeshComparison c;
  c.a_to_b = oneSided(sa, SurfaceDistance(b));
  c.b_to_a = oneSided(sb, SurfaceDistance(a));
  c.symmetric.mean = std::max(c.a_to_b.mean, c.b_to_a.mean);
  c.symmetric.rms = std::max(c.a_to_b.rms, c.b_to_a.rms);
  c.symmetric.max = std::max(c.a_to_b.max, c.b_to_a.max);
  c.symmetric.face_samples = c.a_to_b.face_samples + c.b_to_a.face_samples;
  c.symmetric.feature_samples = c.a_to_b.feature_samples + c.b_to_a.feature_samples;
  c.area_a = sa.area;
  c.area_b = sb.area;
  Aabb box = a.bounds();
  box.add(b.bounds());
  c.bbox_diagonal = box.diagonal();
  if (options.cell_size > 0) c.cell_diagonal = options.cell_size * std::sqrt(3.0);
  out = c;
  return Status::ok();
}

}  // namespace mi
