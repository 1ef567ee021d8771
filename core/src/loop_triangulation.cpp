#include "mi/loop_triangulation.h"

#include <algorithm>
#include <limits>
#include <optional>
#include <queue>
#include <unordered_map>
#include <utility>

namespace mi {

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
constexpr int kExactPasses = 64;

double triangleArea(const Vec3d& a, const Vec3d& b, const Vec3d& c) { return 0.5 * length(cross(b - a, c - a)); }

// Which corner pairs may be joined by a new edge: distinct ids, not already a loop edge or an
// edge of the surface around (joining them again would give that edge three triangles), and
// not banned. With `tips_at_repeats`, no corner whose id repeats either: each passage of the
// loop through a repeated vertex is then an ear tip between its own loop neighbours, the
// simplest way to keep the wedge each passage fills between the fans the chaining paired.
class DiagonalRule {
 public:
  DiagonalRule(std::span<const uint32_t> ids, const std::unordered_set<uint64_t>* existing, bool tips_at_repeats)
      : ids_(ids), existing_(existing) {
    std::unordered_set<uint32_t> seen;
    for (size_t k = 0; k < ids.size(); ++k) {
      loop_edges_.insert(undirectedEdgeKey(ids[k], ids[(k + 1) % ids.size()]));
      if (!seen.insert(ids[k]).second && tips_at_repeats) repeated_.insert(ids[k]);
    }
  }
  bool allowed(size_t i, size_t j) const {
    const size_t n = ids_.size();
    if ((i + 1) % n == j || (j + 1) % n == i) return true;  // a loop edge itself
    const uint64_t k = undirectedEdgeKey(ids_[i], ids_[j]);
    return ids_[i] != ids_[j] && !repeated_.count(ids_[i]) && !repeated_.count(ids_[j]) && !loop_edges_.count(k) &&
           !(existing_ && existing_->count(k)) && !banned_.count(undirectedEdgeKey(uint32_t(i), uint32_t(j)));
  }
  /// Forbids the diagonal between corners i and j (corner indices, not ids).
  void ban(size_t i, size_t j) { banned_.insert(undirectedEdgeKey(uint32_t(i), uint32_t(j))); }

 private:
  std::span<const uint32_t> ids_;
  const std::unordered_set<uint64_t>* existing_;
  std::unordered_set<uint64_t> loop_edges_;
  std::unordered_set<uint32_t> repeated_;
  std::unordered_set<uint64_t> banned_;
};

// A loop through a vertex several times can join two of its passages to the same corner id:
// those two diagonals are one edge, which would get four triangles. Returns the corner pairs
// of the first two diagonals that make the same edge, if any.
using CornerPair = std::pair<uint32_t, uint32_t>;
std::optional<std::pair<CornerPair, CornerPair>> repeatedDiagonals(std::span<const uint32_t> ids,
                                                                   std::span<const std::array<uint32_t, 3>> triangles) {
  const size_t n = ids.size();
  std::unordered_map<uint64_t, CornerPair> made;  // edge key -> corners of its diagonal
  for (const auto& t : triangles)
    for (int c = 0; c < 3; ++c) {
      const uint32_t i = std::min(t[c], t[(c + 1) % 3]), j = std::max(t[c], t[(c + 1) % 3]);
      if (j == i + 1 || (i == 0 && j == n - 1)) continue;
      const auto [it, inserted] = made.try_emplace(undirectedEdgeKey(ids[i], ids[j]), CornerPair(i, j));
      if (!inserted && it->second != CornerPair(i, j)) return std::pair(it->second, CornerPair(i, j));
    }
  return std::nullopt;
}

bool minimumAreaTriangulation(std::span<const uint32_t> ids, std::span<const Vec3d> p, const DiagonalRule& rule,
                        std::vector<std::array<uint32_t, 3>>& out) {
  const size_t n = ids.size();
  // cost[i * n + j]: least area of a triangulation of the sub-polygon i..j closed by chord (i, j).
  std::vector<double> cost(n * n, kInfinity);
  std::vector<uint32_t> split(n * n, 0);
  for (size_t i = 0; i + 1 < n; ++i) cost[i * n + i + 1] = 0;
  for (size_t len = 2; len < n; ++len)
    for (size_t i = 0; i + len < n; ++i) {
      const size_t j = i + len;
      if (!rule.allowed(i, j)) continue;
      for (size_t k = i + 1; k < j; ++k) {
        const double c = cost[i * n + k] + cost[k * n + j];
        if (c == kInfinity) continue;
        const double total = c + triangleArea(p[i], p[k], p[j]);
        if (total < cost[i * n + j]) {
          cost[i * n + j] = total;
          split[i * n + j] = uint32_t(k);
        }
      }
    }
  if (cost[n - 1] == kInfinity) return false;
  std::vector<std::pair<uint32_t, uint32_t>> stack{{0, uint32_t(n - 1)}};
  while (!stack.empty()) {
    const auto [i, j] = stack.back();
    stack.pop_back();
    if (j - i < 2) continue;
    const uint32_t k = split[i * n + j];
    out.push_back({i, k, j});
    stack.push_back({i, k});
    stack.push_back({k, j});
  }
  return true;
}

// Minimum area under the rule with no diagonal made twice: where two diagonals make one edge,
// a depth-first search bans either (the later first), within `budget` O(n^3) passes in all.
bool exactTriangulation(std::span<const uint32_t> ids, std::span<const Vec3d> p, const DiagonalRule& rule,
                        int& budget, std::vector<std::array<uint32_t, 3>>& out) {
  if (budget-- <= 0) return false;
  std::vector<std::array<uint32_t, 3>> triangles;
  if (!minimumAreaTriangulation(ids, p, rule, triangles)) return false;
  const auto repeated = repeatedDiagonals(ids, triangles);
  if (!repeated) {
    out.insert(out.end(), triangles.begin(), triangles.end());
    return true;
  }
  for (const CornerPair& banned : {repeated->second, repeated->first}) {
    DiagonalRule narrower = rule;
    narrower.ban(banned.first, banned.second);
    if (exactTriangulation(ids, p, narrower, budget, out)) return true;
  }
  return false;
}

// Repeatedly cuts the ear of least area whose closing diagonal the rule allows and no earlier
// ear made (ties: the lowest corner). The corners left form a linked ring; a heap holds each
// corner's ear as computed when its neighbours last changed, so a loop of n corners takes
// O(n log n), not the O(n^2) of rescanning the ring for every cut. An entry is stale when its
// corner's neighbours changed since (its stamp moved on); an ear whose diagonal was made in the
// meantime stays invalid until a neighbour changes, which recomputes it.
bool greedyTriangulation(std::span<const uint32_t> ids, std::span<const Vec3d> p, const DiagonalRule& rule,
                         std::vector<std::array<uint32_t, 3>>& out) {
  const uint32_t n = uint32_t(ids.size());
  std::vector<uint32_t> prev(n), next(n), stamp(n, 0);
  for (uint32_t k = 0; k < n; ++k) prev[k] = (k + n - 1) % n, next[k] = (k + 1) % n;
  std::unordered_set<uint64_t> made;  // edges of the diagonals cut so far
  auto allowed = [&](uint32_t a, uint32_t c) {
    return rule.allowed(a, c) && ids[a] != ids[c] && !made.count(undirectedEdgeKey(ids[a], ids[c]));
  };
  struct Ear {
    double area;
    uint32_t corner, stamp;
    bool operator>(const Ear& o) const { return area != o.area ? area > o.area : corner > o.corner; }
  };
  std::priority_queue<Ear, std::vector<Ear>, std::greater<Ear>> heap;
  auto push = [&](uint32_t b) {
    if (allowed(prev[b], next[b])) heap.push({triangleArea(p[prev[b]], p[b], p[next[b]]), b, stamp[b]});
  };
  for (uint32_t k = 0; k < n; ++k) push(k);
  const size_t start = out.size();
  uint32_t left = n, any = 0;
  while (left > 3) {
    if (heap.empty()) {
      out.resize(start);
      return false;
    }
    const Ear ear = heap.top();
    heap.pop();
    const uint32_t b = ear.corner, a = prev[b], c = next[b];
    if (ear.stamp != stamp[b] || !allowed(a, c)) continue;
    out.push_back({a, b, c});
    made.insert(undirectedEdgeKey(ids[a], ids[c]));
    next[a] = c, prev[c] = a;
    stamp[b] = UINT32_MAX;  // removed: no entry of it is current any more
    ++stamp[a], ++stamp[c];
    push(a);
    push(c);
    any = a;
    --left;
  }
  // The last three corners, in loop order (the ring keeps it; the lowest first, as cut).
  std::array<uint32_t, 3> last = {any, next[any], next[next[any]]};
  std::sort(last.begin(), last.end());
  if (ids[last[0]] == ids[last[1]] || ids[last[1]] == ids[last[2]] || ids[last[0]] == ids[last[2]]) {
    out.resize(start);
    return false;
  }
  out.push_back(last);
  return true;
}

}  // namespace

bool triangulateLoop(std::span<const uint32_t> ids, std::span<const Vec3d> positions,
                     const std::unordered_set<uint64_t>* existing, std::vector<std::array<uint32_t, 3>>& out) {
  if (ids.size() < 3 || ids.size() != positions.size()) return false;
  for (size_t k = 0; k < ids.size(); ++k)
    if (ids[k] == ids[(k + 1) % ids.size()]) return false;  // a loop edge of zero length
  // Ear tips at repeated corners are the first choice. When the loop admits none (their
  // closing diagonals are edges already), the passages may take diagonals of their own: as
  // long as no two passages join the same vertex, every edge keeps two triangles and each
  // passage still fills its own gap between the fans around the vertex, so it stays manifold.
  for (bool tips_at_repeats : {true, false}) {
    const DiagonalRule rule(ids, existing, tips_at_repeats);
    int budget = kExactPasses;
    const bool done = ids.size() <= kExactTriangulationCorners ? exactTriangulation(ids, positions, rule, budget, out)
                                                               : greedyTriangulation(ids, positions, rule, out);
    if (done) return true;
  }
  return false;
}

}  // namespace mi
