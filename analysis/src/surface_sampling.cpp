#include "mi/surface_sampling.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace mi {

namespace {

// The R2 sequence (Roberts 2018): additive recurrence by the powers of the plastic number's
// inverse, the 2D sequence with the lowest known discrepancy of this kind.
constexpr double kR2a = 0.7548776662466927;
constexpr double kR2b = 0.5698402909980532;

double fractionalPart(double x) { return x - std::floor(x); }

double triangleArea(const Triangle& t) { return 0.5 * length(cross(t[1] - t[0], t[2] - t[0])); }

void addFacePoints(const Triangle& t, uint64_t first, uint64_t count, std::vector<Vec3d>& out) {
  for (uint64_t k = first; k < first + count; ++k) {
    // The running index continues across triangles, so neighbours do not repeat one pattern.
    const double u = fractionalPart(0.5 + double(k) * kR2a);
    const double v = fractionalPart(0.5 + double(k) * kR2b);
    const double s = std::sqrt(u);
    out.push_back(t[0] * (1 - s) + t[1] * (s * (1 - v)) + t[2] * (s * v));
  }
}

}  // namespace

SurfaceSamples sampleSurface(const IndexedMesh& mesh, uint64_t face_samples) {
  SurfaceSamples samples;
  std::vector<double> areas(mesh.triangles.size());
  for (size_t t = 0; t < areas.size(); ++t) {
    areas[t] = triangleArea(mesh.triangle(t));
    samples.area += areas[t];
  }

  if (samples.area > 0 && face_samples > 0) {
    samples.face_points.reserve(face_samples);
    const double per_area = double(face_samples) / samples.area;
    double cumulative = 0;
    uint64_t assigned = 0;
    for (size_t t = 0; t < areas.size(); ++t) {
      cumulative += areas[t];
      const uint64_t upto =
          t + 1 == areas.size() ? face_samples : std::min(face_samples, uint64_t(std::floor(cumulative * per_area)));
      if (upto > assigned) addFacePoints(mesh.triangle(t), assigned, upto - assigned, samples.face_points);
      assigned = std::max(assigned, upto);
    }
  }

  std::vector<uint8_t> used(mesh.positions.size(), 0);
  std::vector<std::pair<uint32_t, uint32_t>> edges;
  edges.reserve(mesh.triangles.size() * 3);
  for (const TriangleIndices& f : mesh.triangles)
    for (int i = 0; i < 3; ++i) {
      used[f[i]] = 1;
      const uint32_t a = f[i], b = f[(i + 1) % 3];
      if (a != b) edges.emplace_back(std::min(a, b), std::max(a, b));
    }
  for (size_t v = 0; v < used.size(); ++v)
    if (used[v]) samples.feature_points.push_back(mesh.positions[v]);

  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  const double spacing = samples.area > 0 && face_samples > 0 ? std::sqrt(samples.area / double(face_samples)) : 0;
  if (spacing > 0)
    for (const auto& [a, b] : edges) {
      const Vec3d p = mesh.positions[a], q = mesh.positions[b];
      const double segments = std::ceil(length(q - p) / spacing);
      // Ends are vertices, already sampled; a degenerate or huge ratio adds nothing odd.
      const uint64_t n = segments >= 1 && segments < 1e7 ? uint64_t(segments) : 1;
      for (uint64_t i = 1; i < n; ++i) samples.feature_points.push_back(p + (q - p) * (double(i) / double(n)));
    }
  return samples;
}

}  // namespace mi
