#include "mi/simplify.h"

#include <meshoptimizer.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <vector>

#include "mi/mesh_topology.h"

namespace mi {

namespace {

// Rounds with more vertices locked around the defects of the previous one; then rounds that
// aim higher, as before the locks (attempt k aims at target * (1 + k^2 / 64)).
constexpr int kLockRounds = 6;
constexpr int kBackOffSteps = 8;
// No error bound: the face count is the only target (relative to the mesh extent, 1 = 100%).
constexpr float kUnboundedError = 1.0f;
constexpr uint32_t kUnused = std::numeric_limits<uint32_t>::max();

bool noWorseThan(const TopologyReport& r, const TopologyReport& in) {
  return r.degenerate_triangles == 0 && r.boundary_edges <= in.boundary_edges &&
         r.nonmanifold_edges <= in.nonmanifold_edges && r.nonmanifold_vertices <= in.nonmanifold_vertices &&
         r.misoriented_edges <= in.misoriented_edges && r.euler == in.euler && r.components == in.components;
}

// The triangles of `indices` over the vertices of `in` still used, kept in input order, with
// their attributes; `input_of` receives the input index of every output vertex.
IndexedMesh compacted(const IndexedMesh& in, const std::vector<unsigned int>& indices,
                      std::vector<uint32_t>& input_of) {
  std::vector<uint32_t> remap(in.positions.size(), kUnused);
  for (unsigned int v : indices) remap[v] = 0;
  IndexedMesh out;
  out.attributes.layout = in.attributes.layout;
  const size_t stride = in.attributes.layout.stride();
  input_of.clear();
  for (size_t v = 0; v < remap.size(); ++v)
    if (remap[v] != kUnused) {
      remap[v] = uint32_t(out.positions.size());
      out.positions.push_back(in.positions[v]);
      if (stride)
        out.attributes.values.insert(out.attributes.values.end(), in.attributes.vertex(v),
                                     in.attributes.vertex(v) + stride);
      input_of.push_back(uint32_t(v));
    }
  out.triangles.reserve(indices.size() / 3);
  for (size_t i = 0; i + 2 < indices.size(); i += 3)
    out.triangles.push_back({remap[indices[i]], remap[indices[i + 1]], remap[indices[i + 2]]});
  return out;
}

// The vertices of `mesh` at its defects, as analyzeTopology counts them: the ends of edges
// without exactly two faces or whose two faces run the same way, the centres of bow-ties, and
// every vertex of a triangle that repeats one.
std::vector<uint32_t> defectVertices(const IndexedMesh& mesh) {
  struct EdgeUse {
    uint32_t faces = 0;
    int direction = 0;  // +1 per face running low -> high, -1 per face running high -> low
  };
  std::map<std::pair<uint32_t, uint32_t>, EdgeUse> edges;
  std::vector<uint8_t> bad(mesh.positions.size(), 0);
  std::vector<std::vector<std::pair<uint32_t, uint32_t>>> link(mesh.positions.size());
  for (const TriangleIndices& t : mesh.triangles) {
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
      bad[t[0]] = bad[t[1]] = bad[t[2]] = 1;
      continue;
    }
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = t[k], b = t[(k + 1) % 3], c = t[(k + 2) % 3];
      EdgeUse& e = edges[{std::min(a, b), std::max(a, b)}];
      ++e.faces;
      e.direction += a < b ? 1 : -1;
      link[a].push_back({b, c});  // the edge of the link of a, opposite to it
    }
  }
  for (const auto& [edge, use] : edges)
    if (use.faces != 2 || use.direction != 0) bad[edge.first] = bad[edge.second] = 1;
  // A vertex of a closed fan has a link that is one cycle; more than one is a bow-tie.
  for (size_t v = 0; v < link.size(); ++v) {
    const auto& l = link[v];
    if (l.empty() || bad[v]) continue;
    std::map<uint32_t, uint32_t> next;
    for (const auto& [from, to] : l) next[from] = to;
    if (next.size() != l.size()) continue;  // an edge defect, marked above
    uint32_t at = l.front().first;
    size_t steps = 0;
    do {
      const auto it = next.find(at);
      if (it == next.end()) break;  // an open fan: a boundary vertex
      at = it->second;
      ++steps;
    } while (at != l.front().first && steps <= l.size());
    if (at == l.front().first && steps < l.size()) bad[v] = 1;
  }
  std::vector<uint32_t> out;
  for (size_t v = 0; v < bad.size(); ++v)
    if (bad[v]) out.push_back(uint32_t(v));
  return out;
}

// Locks every vertex of each component of `in` (faces linked through shared vertices) of which
// no vertex survives in the candidate (`input_of`: the survivors). Returns how many vanished.
size_t lockVanishedComponents(const IndexedMesh& in, const std::vector<uint32_t>& input_of,
                              std::vector<uint8_t>& locked) {
  const MeshComponents components = findComponents(in);
  std::vector<uint8_t> survives(components.count, 0);
  for (uint32_t v : input_of)
    if (components.of[v] != MeshComponents::kNone) survives[components.of[v]] = 1;
  for (size_t v = 0; v < in.positions.size(); ++v)
    if (components.of[v] != MeshComponents::kNone && !survives[components.of[v]]) locked[v] = 1;
  return size_t(std::count(survives.begin(), survives.end(), uint8_t{0}));
}

}  // namespace

Status simplifyMesh(const IndexedMesh& in, uint64_t target_triangles, IndexedMesh& out, SimplifyReport& report,
                    const CancelToken* cancel) {
  if (target_triangles == 0) return invalidArgument("the target face count must be positive");
  SimplifyGoal goal;
  goal.triangles = target_triangles;
  return simplifyMesh(in, goal, out, report, cancel);
}

Status simplifyMesh(const IndexedMesh& in, const SimplifyGoal& goal, IndexedMesh& out, SimplifyReport& report,
                    const CancelToken* cancel) {
  if (goal.triangles == 0 && !(goal.max_error > 0))
    return invalidArgument("give a target face count or a largest error");
  if (!(goal.max_error >= 0) || !std::isfinite(goal.max_error))
    return invalidArgument("the largest simplification error must be a finite number >= 0");
  const uint64_t faces = in.triangles.size();
  if (faces * 3 > std::numeric_limits<uint32_t>::max() ||
      in.positions.size() > std::numeric_limits<uint32_t>::max() / 2)
    return Status(StatusCode::kUnsupported, "the simplifier takes at most 2^32 - 1 indices");
  report = SimplifyReport();
  report.input_triangles = faces;
  report.target_triangles = faces;
  if (goal.triangles >= faces && goal.max_error == 0) {
    out = in;
    report.output_triangles = faces;
    report.met_target = true;
    return Status::ok();
  }

  const TopologyReport input_topology = analyzeTopology(in);
  const size_t vertex_count = in.positions.size();
  std::vector<float> positions;
  positions.reserve(vertex_count * 3);
  for (const Vec3d& p : in.positions) positions.insert(positions.end(), {float(p.x), float(p.y), float(p.z)});
  // meshoptimizer's errors are relative to the largest extent of the mesh; ours to its diagonal.
  const float scale = meshopt_simplifyScale(positions.data(), vertex_count, sizeof(float) * 3);
  const double diagonal = in.bounds().diagonal();
  const float error_bound =
      goal.max_error > 0 && scale > 0 ? float(goal.max_error * diagonal / scale) : kUnboundedError;
  const uint64_t target_floor = goal.triangles > 0 ? goal.triangles : 1;

  // Locks are made by giving each corner at a locked vertex a vertex of its own: its edges
  // become borders, which meshopt_SimplifyLockBorder keeps (and with them the vertex's ring);
  // the copies are joined again after the run, at the same position.
  std::vector<uint8_t> locked(vertex_count, 0);
  std::vector<unsigned int> indices, result;
  std::vector<float> split_positions;
  std::vector<uint32_t> input_of;
  for (int attempt = 1; attempt <= kLockRounds + kBackOffSteps; ++attempt) {
    MI_RETURN_IF_ERROR(checkCancel(cancel));
    const int back_off = std::max(0, attempt - kLockRounds - 1);
    const uint64_t step = uint64_t(back_off) * uint64_t(back_off);
    const uint64_t target =
        std::min<uint64_t>(faces, target_floor + (target_floor * step + kBackOffSteps * kBackOffSteps - 1) /
                                                     (kBackOffSteps * kBackOffSteps));
    indices.clear();
    split_positions = positions;
    std::vector<uint32_t> original;  // input vertex of each copy
    for (const TriangleIndices& t : in.triangles)
      for (uint32_t v : t) {
        if (!locked[v]) {
          indices.push_back(v);
          continue;
        }
        indices.push_back(unsigned(vertex_count + original.size()));
        original.push_back(v);
        split_positions.insert(split_positions.end(), {positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]});
      }
    const bool lock_border = input_topology.boundary_edges > 0 || !original.empty();
    result.resize(indices.size());
    float error = 0;
    const size_t count = meshopt_simplify(result.data(), indices.data(), indices.size(), split_positions.data(),
                                          vertex_count + original.size(), sizeof(float) * 3, size_t(target) * 3,
                                          error_bound, lock_border ? meshopt_SimplifyLockBorder : 0, &error);
    result.resize(count);
    for (unsigned int& v : result)
      if (v >= vertex_count) v = original[v - vertex_count];
    IndexedMesh candidate = compacted(in, result, input_of);
    report.attempts = attempt;
    if (noWorseThan(analyzeTopology(candidate), input_topology)) {
      report.target_triangles = target;
      report.output_triangles = candidate.triangles.size();
      report.relative_error = double(error) * scale / (diagonal > 0 ? diagonal : 1);
      report.locked_vertices = uint64_t(std::count(locked.begin(), locked.end(), 1));
      report.met_target = goal.triangles == 0 || double(report.output_triangles) <= 1.05 * double(goal.triangles);
      out = std::move(candidate);
      return Status::ok();
    }
    if (attempt > kLockRounds) continue;
    // Lock the defects' vertices (and so their rings) for the next round, and every vertex of
    // a component that vanished; a change of genus alone has no place to lock: aim higher.
    const std::vector<uint32_t> defects = defectVertices(candidate);
    for (uint32_t v : defects) locked[input_of[v]] = 1;
    const size_t vanished = lockVanishedComponents(in, input_of, locked);
    if (defects.empty() && vanished == 0) attempt = kLockRounds;
  }
  report.kept_input = true;
  report.output_triangles = faces;
  out = in;
  return Status::ok();
}

}  // namespace mi
