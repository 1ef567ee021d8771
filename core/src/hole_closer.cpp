#include "mi/hole_closer.h"

#include <algorithm>
#include <array>

namespace mi {

namespace {

struct BoundaryEdge {
  uint32_t from, to;
  BoundaryEnd from_end, to_end;
};

// Quarter turns around the grid edge from face `arrive` to face `leave`, turning away from
// the cell on the arriving edge's side: through the gap, never through that edge's own fan.
int turnSteps(const BoundaryEnd& arrive, uint8_t leave) {
  return arrive.cell_after ? (arrive.face - leave) & 3 : (leave - arrive.face) & 3;
}

}  // namespace

Status HoleCloser::closeLoop(std::span<const uint32_t> ids, std::span<const Vec3d> positions, MeshSink& sink,
                             HoleStats& stats) {
  if (ids.size() < 3) {
    stats.open_edges += ids.size();
    return Status::ok();
  }
  triangles_.clear();
  if (!triangulateLoop(ids, positions, &surface_edges_, triangles_, &nearby_)) {
    stats.open_edges += ids.size();
    return Status::ok();
  }
  ++stats.loops;
  for (const auto& t : triangles_) {
    MI_RETURN_IF_ERROR(sink.addTriangle(ids[t[0]], ids[t[1]], ids[t[2]]));
    for (int c = 0; c < 3; ++c) addSurfaceEdge(ids[t[c]], ids[t[(c + 1) % 3]]);
    nearby_.add({ids[t[0]], ids[t[1]], ids[t[2]]}, {positions[t[0]], positions[t[1]], positions[t[2]]});
  }
  stats.triangles += triangles_.size();
  return Status::ok();
}

Status HoleCloser::close(MeshSink& sink, HoleStats& stats, const CancelToken* cancel, RunProgress* progress) {
  stats.doubled_edges += doubled_;
  doubled_ = 0;
  std::vector<BoundaryEdge> edges;
  edges.reserve(pending_.size());
  for (const auto& [k, p] : pending_) edges.push_back({uint32_t(k >> 32), uint32_t(k), p.from, p.to});
  pending_.clear();
  if (edges.empty()) {
    surface_edges_.clear();
    nearby_.clear();
    return Status::ok();
  }
  nearby_.index();
  beginStage(progress, RunStage::kCloseHoles, edges.size());

  // The closing loop walks boundary edges backwards: from a vertex v it continues along an
  // edge whose `to` is v. Sorted by `to`, the candidates at v are one contiguous range.
  std::sort(edges.begin(), edges.end(),
            [](const BoundaryEdge& a, const BoundaryEdge& b) { return a.to != b.to ? a.to < b.to : a.from < b.from; });
  std::vector<bool> used(edges.size(), false);
  auto candidates = [&](uint32_t v) {
    auto lo =
        std::lower_bound(edges.begin(), edges.end(), v, [](const BoundaryEdge& e, uint32_t x) { return e.to < x; });
    auto hi = std::upper_bound(lo, edges.end(), v, [](uint32_t x, const BoundaryEdge& e) { return x < e.to; });
    return std::pair<size_t, size_t>(size_t(lo - edges.begin()), size_t(hi - edges.begin()));
  };

  // Seeds in order of (from, to), so loop order does not depend on hashing.
  std::vector<uint32_t> seeds(edges.size());
  for (size_t i = 0; i < seeds.size(); ++i) seeds[i] = uint32_t(i);
  std::sort(seeds.begin(), seeds.end(), [&](uint32_t a, uint32_t b) {
    return edges[a].from != edges[b].from ? edges[a].from < edges[b].from : edges[a].to < edges[b].to;
  });

  std::vector<uint32_t> loop_edges, corner_ids;
  std::vector<Vec3d> corner_positions;
  for (uint32_t seed : seeds) {
    if (used[seed]) continue;
    MI_RETURN_IF_ERROR(checkCancel(cancel));
    loop_edges.assign(1, seed);
    used[seed] = true;
    bool closed = false;
    for (uint32_t current = seed;;) {
      // Arrived at `from` of the current edge, on the face where its fan starts.
      const BoundaryEnd& arrive = edges[current].from_end;
      const auto [lo, hi] = candidates(edges[current].from);
      size_t next = edges.size();
      int best = 5;
      for (size_t c = lo; c < hi; ++c) {
        if (used[c] && c != seed) continue;
        const int steps = turnSteps(arrive, edges[c].to_end.face);
        if (steps < best) best = steps, next = c;  // ties: lowest `from`, by the sort
      }
      if (next == edges.size()) break;
      if (next == seed) {
        closed = true;
        break;
      }
      used[next] = true;
      loop_edges.push_back(uint32_t(next));
      current = uint32_t(next);
    }
    if (!closed || loop_edges.size() < 3) {
      stats.open_edges += loop_edges.size();
      advanceStage(progress, loop_edges.size());
      continue;
    }
    // Corners in loop order: each edge is walked from its `to` to its `from`.
    corner_ids.clear();
    corner_positions.clear();
    for (uint32_t e : loop_edges) {
      corner_ids.push_back(edges[e].to);
      corner_positions.push_back(edges[e].to_end.position);
    }
    MI_RETURN_IF_ERROR(closeLoop(corner_ids, corner_positions, sink, stats));
    advanceStage(progress, loop_edges.size());
  }
  surface_edges_.clear();
  nearby_.clear();
  return Status::ok();
}

}  // namespace mi
