#include "support/defect_meshes.h"

#include <algorithm>
#include <random>
#include <unordered_map>

namespace mi::test {

namespace {

Vec3d centroid(const IndexedMesh& mesh, const TriangleIndices& t) {
  return (mesh.positions[t[0]] + mesh.positions[t[1]] + mesh.positions[t[2]]) * (1.0 / 3.0);
}

}  // namespace

IndexedMesh punchHoles(const IndexedMesh& mesh, int count, double radius) {
  std::vector<Vec3d> centers;
  const size_t stride = std::max<size_t>(1, mesh.positions.size() / size_t(count));
  for (int k = 0; k < count; ++k)
    centers.push_back(mesh.positions[(size_t(k) * stride + stride / 2) % mesh.positions.size()]);
  IndexedMesh out;
  out.positions = mesh.positions;
  for (const TriangleIndices& t : mesh.triangles) {
    const Vec3d c = centroid(mesh, t);
    const bool inside_hole =
        std::any_of(centers.begin(), centers.end(), [&](const Vec3d& h) { return length(c - h) < radius; });
    if (!inside_hole) out.triangles.push_back(t);
  }
  return out;
}

IndexedMesh overlapBand(const IndexedMesh& mesh, Vec3d center, double z_min, double z_max, double offset) {
  IndexedMesh out = mesh;
  std::unordered_map<uint32_t, uint32_t> copy;  // original vertex -> its moved copy
  for (const TriangleIndices& t : mesh.triangles) {
    const double z = centroid(mesh, t).z;
    if (z < z_min || z > z_max) continue;
    TriangleIndices moved{};
    for (int c = 0; c < 3; ++c) {
      auto [it, inserted] = copy.try_emplace(t[c], uint32_t(out.positions.size()));
      if (inserted) {
        const Vec3d p = mesh.positions[t[c]];
        const Vec3d d = p - center;
        out.positions.push_back(p + d * (offset / length(d)));
      }
      moved[c] = it->second;
    }
    out.triangles.push_back(moved);
  }
  return out;
}

IndexedMesh flipPatch(IndexedMesh mesh, Vec3d point, double radius) {
  for (TriangleIndices& t : mesh.triangles)
    if (length(centroid(mesh, t) - point) < radius) std::swap(t[1], t[2]);
  return mesh;
}

IndexedMesh flipRandomFaces(IndexedMesh mesh, uint32_t seed) {
  std::mt19937 random(seed);
  for (TriangleIndices& t : mesh.triangles)
    if (random() & 1) std::swap(t[1], t[2]);
  return mesh;
}

}  // namespace mi::test
