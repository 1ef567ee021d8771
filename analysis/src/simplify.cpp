#include "mi/simplify.h"

#include <meshoptimizer.h>

#include <algorithm>
#include <limits>
#include <vector>

#include "mi/mesh_topology.h"

namespace mi {

namespace {

// Attempt k (0-based) aims at target * (1 + k^2 / 64): small steps first, because a rejected
// result usually comes from one unlucky collapse that a slightly different target avoids.
constexpr int kBackOffSteps = 8;
// No error bound: the face count is the only target (relative to the mesh extent, 1 = 100%).
constexpr float kUnboundedError = 1.0f;

bool noWorseThan(const TopologyReport& r, const TopologyReport& in) {
  return r.degenerate_triangles == 0 && r.boundary_edges <= in.boundary_edges &&
         r.nonmanifold_edges <= in.nonmanifold_edges && r.nonmanifold_vertices <= in.nonmanifold_vertices &&
         r.misoriented_edges <= in.misoriented_edges && r.euler == in.euler && r.components == in.components;
}

// The triangles of `indices` over the vertices of `in` still used, kept in input order.
IndexedMesh compacted(const IndexedMesh& in, const std::vector<unsigned int>& indices) {
  constexpr uint32_t kUnused = std::numeric_limits<uint32_t>::max();
  std::vector<uint32_t> remap(in.positions.size(), kUnused);
  for (unsigned int v : indices) remap[v] = 0;
  IndexedMesh out;
  for (size_t v = 0; v < remap.size(); ++v)
    if (remap[v] != kUnused) {
      remap[v] = uint32_t(out.positions.size());
      out.positions.push_back(in.positions[v]);
    }
  out.triangles.reserve(indices.size() / 3);
  for (size_t i = 0; i + 2 < indices.size(); i += 3)
    out.triangles.push_back({remap[indices[i]], remap[indices[i + 1]], remap[indices[i + 2]]});
  return out;
}

}  // namespace

Status simplifyMesh(const IndexedMesh& in, uint64_t target_triangles, IndexedMesh& out, SimplifyReport& report,
                    const CancelToken* cancel) {
  if (target_triangles == 0) return invalidArgument("the target face count must be positive");
  const uint64_t faces = in.triangles.size();
  if (faces * 3 > std::numeric_limits<uint32_t>::max() || in.positions.size() > std::numeric_limits<uint32_t>::max())
    return Status(StatusCode::kUnsupported, "the simplifier takes at most 2^32 - 1 indices");
  report = SimplifyReport();
  report.input_triangles = faces;
  report.target_triangles = faces;
  if (target_triangles >= faces) {
    out = in;
    report.output_triangles = faces;
    return Status::ok();
  }

  const TopologyReport input_topology = analyzeTopology(in);
  std::vector<float> positions;
  positions.reserve(in.positions.size() * 3);
  for (const Vec3d& p : in.positions) positions.insert(positions.end(), {float(p.x), float(p.y), float(p.z)});
  std::vector<unsigned int> indices;
  indices.reserve(faces * 3);
  for (const TriangleIndices& t : in.triangles) indices.insert(indices.end(), t.begin(), t.end());
  const unsigned int options = input_topology.boundary_edges > 0 ? meshopt_SimplifyLockBorder : 0;

  std::vector<unsigned int> result(indices.size());
  for (int attempt = 1; attempt <= kBackOffSteps; ++attempt) {
    MI_RETURN_IF_ERROR(checkCancel(cancel));
    const uint64_t step = uint64_t(attempt - 1) * uint64_t(attempt - 1);
    const uint64_t target = std::min<uint64_t>(
        faces, target_triangles + (target_triangles * step + kBackOffSteps * kBackOffSteps - 1) /
                                      (kBackOffSteps * kBackOffSteps));
    float error = 0;
    const size_t count = meshopt_simplify(result.data(), indices.data(), indices.size(), positions.data(),
                                          in.positions.size(), sizeof(float) * 3, size_t(target) * 3,
                                          kUnboundedError, options, &error);
    IndexedMesh candidate = compacted(in, std::vector<unsigned int>(result.begin(), result.begin() + count));
    report.attempts = attempt;
    if (noWorseThan(analyzeTopology(candidate), input_topology)) {
      report.target_triangles = target;
      report.output_triangles = candidate.triangles.size();
      report.relative_error = error;
      out = std::move(candidate);
      return Status::ok();
    }
  }
  report.kept_input = true;
  report.output_triangles = faces;
  out = in;
  return Status::ok();
}

}  // namespace mi
