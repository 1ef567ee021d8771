#include "mi/loop_triangulation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <queue>
#include <unordered_map>
#include <utility>

#include "mi/exact_predicates.h"
#include "mi/triangle_intersection.h"

namespace mi {

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
constexpr int kExactPasses = 64;

double triangleArea(const Vec3d& a, const Vec3d& b, const Vec3d& c) { return 0.5 * length(cross(b - a, c - a)); }

// What a triangulation minimizes: the surface triangles its triangles meet (PatchObstacles),
// then its area. Without obstacles every count is 0 and this is the minimum area alone.
struct Cost {
  uint32_t crossings = 0;
  double area = 0;
  bool operator<(const Cost& o) const { return crossings != o.crossings ? crossings < o.crossings : area < o.area; }
};
constexpr Cost kNoCost{UINT32_MAX, kInfinity};

// The cost of the triangle on corners (a, b, c) of a loop; `obstacles` may be null.
struct TriangleCost {
  std::span<const uint32_t> ids;
  std::span<const Vec3d> p;
  const PatchObstacles* obstacles = nullptr;
  // The obstacles near the loop, searched one by one when few (a patch lies in its loop's box).
  const std::vector<uint32_t>* near = nullptr;
  // Exact triangle tests the search may still make; counts are 0 (area alone) once it is spent.
  uint64_t* budget = nullptr;

  double area(uint32_t a, uint32_t b, uint32_t c) const { return triangleArea(p[a], p[b], p[c]); }
  uint32_t crossings(uint32_t a, uint32_t b, uint32_t c, uint32_t limit = UINT32_MAX) const {
    if (!obstacles || *budget == 0) return 0;
    const TriangleIndices t{ids[a], ids[b], ids[c]};
    uint64_t tests = 0;
    const uint32_t count = near ? obstacles->crossings(*near, t, {p[a], p[b], p[c]}, limit, &tests)
                                : obstacles->crossings(t, {p[a], p[b], p[c]}, limit, &tests);
    *budget -= std::min(*budget, tests);
    return count;
  }
};

// A binary PLY holds the coordinates as floats, which moves the vertices of a patch and of the
// surface around it by up to 2^-24 of their magnitude: enough to make nearly touching triangles
// cross. The closer tests its patches as computed and as written.
Vec3d asWritten(const Vec3d& c) { return {double(float(c.x)), double(float(c.y)), double(float(c.z))}; }
// Grows `box` by the point as computed and as written.
void addAsWritten(Aabb& box, const Vec3d& c) {
  box.add(c);
  box.add(asWritten(c));
}
// Whether two triangles of the output meet where they should not, by the index rule of
// findSelfIntersections (`shared[c]`: the corner of u that is corner c of t, or -1), as computed
// or as written.
bool outputTrianglesMeet(const Triangle& t, const Triangle& u, const std::array<int, 3>& shared, bool adjacent) {
  auto meet = [&](const Triangle& a, const Triangle& b) {
    return adjacent ? adjacentTrianglesIntersect(a, b, shared) : trianglesIntersect(a, b);
  };
  return meet(t, u) ||
         meet({asWritten(t[0]), asWritten(t[1]), asWritten(t[2])}, {asWritten(u[0]), asWritten(u[1]), asWritten(u[2])});
}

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

// The triangulation of least cost whose diagonals `rule` allows (the least area where no
// triangle meets an obstacle). A triangle's crossings are counted only when it could still
// improve on the best split found for its chord.
template <class Rule>
bool minimumAreaTriangulation(std::span<const uint32_t> ids, std::span<const Vec3d> p, const Rule& rule,
                              const TriangleCost& weight, std::vector<std::array<uint32_t, 3>>& out) {
  const size_t n = ids.size();
  // cost[i * n + j]: least cost of a triangulation of the sub-polygon i..j closed by chord (i, j).
  std::vector<Cost> cost(n * n, kNoCost);
  std::vector<uint32_t> split(n * n, 0);
  for (size_t i = 0; i + 1 < n; ++i) cost[i * n + i + 1] = Cost{};
  for (size_t len = 2; len < n; ++len)
    for (size_t i = 0; i + len < n; ++i) {
      const size_t j = i + len;
      if (!rule.allowed(i, j)) continue;
      Cost& best = cost[i * n + j];
      for (size_t k = i + 1; k < j; ++k) {
        const Cost& left = cost[i * n + k];
        const Cost& right = cost[k * n + j];
        if (left.area == kInfinity || right.area == kInfinity) continue;
        Cost total{left.crossings + right.crossings,
                   left.area + right.area + weight.area(uint32_t(i), uint32_t(k), uint32_t(j))};
        if (!(total < best)) continue;  // crossings would only make it worse
        if (weight.obstacles) {
          const uint32_t room = best.crossings == UINT32_MAX ? UINT32_MAX : best.crossings - total.crossings + 1;
          total.crossings += weight.crossings(uint32_t(i), uint32_t(k), uint32_t(j), room);
          if (!(total < best)) continue;
        }
        best = total;
        split[i * n + j] = uint32_t(k);
      }
    }
  if (cost[n - 1].area == kInfinity) return false;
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
                        const TriangleCost& weight, int& budget, std::vector<std::array<uint32_t, 3>>& out) {
  if (budget-- <= 0) return false;
  std::vector<std::array<uint32_t, 3>> triangles;
  if (!minimumAreaTriangulation(ids, p, rule, weight, triangles)) return false;
  const auto repeated = repeatedDiagonals(ids, triangles);
  if (!repeated) {
    out.insert(out.end(), triangles.begin(), triangles.end());
    return true;
  }
  for (const CornerPair& banned : {repeated->second, repeated->first}) {
    DiagonalRule narrower = rule;
    narrower.ban(banned.first, banned.second);
    if (exactTriangulation(ids, p, narrower, weight, budget, out)) return true;
  }
  return false;
}

// An ear of a ring of corners, as pushed when its neighbours last changed (`stamp`); the
// heap of both ear-cutting triangulations pops the least area first, ties the lowest corner.
struct Ear {
  Cost cost;
  uint32_t corner, stamp;
  bool operator>(const Ear& o) const {
    if (cost.crossings != o.cost.crossings) return cost.crossings > o.cost.crossings;
    return cost.area != o.cost.area ? cost.area > o.cost.area : corner > o.corner;
  }
};
// The cost of the ear at corner b between a and c.
Cost earCost(const TriangleCost& weight, uint32_t a, uint32_t b, uint32_t c) {
  return {weight.crossings(a, b, c), weight.area(a, b, c)};
}
using EarHeap = std::priority_queue<Ear, std::vector<Ear>, std::greater<Ear>>;

// Repeatedly cuts the ear of least area whose closing diagonal the rule allows and no earlier
// ear made (ties: the lowest corner). The corners left form a linked ring; a heap holds each
// corner's ear as computed when its neighbours last changed, so a loop of n corners takes
// O(n log n), not the O(n^2) of rescanning the ring for every cut. An entry is stale when its
// corner's neighbours changed since (its stamp moved on); an ear whose diagonal was made in the
// meantime stays invalid until a neighbour changes, which recomputes it.
bool greedyTriangulation(std::span<const uint32_t> ids, std::span<const Vec3d> p, const DiagonalRule& rule,
                         const TriangleCost& weight, std::vector<std::array<uint32_t, 3>>& out) {
  const uint32_t n = uint32_t(ids.size());
  std::vector<uint32_t> prev(n), next(n), stamp(n, 0);
  for (uint32_t k = 0; k < n; ++k) prev[k] = (k + n - 1) % n, next[k] = (k + 1) % n;
  std::unordered_set<uint64_t> made;  // edges of the diagonals cut so far
  auto allowed = [&](uint32_t a, uint32_t c) {
    return rule.allowed(a, c) && ids[a] != ids[c] && !made.count(undirectedEdgeKey(ids[a], ids[c]));
  };
  EarHeap heap;
  auto push = [&](uint32_t b) {
    if (allowed(prev[b], next[b])) heap.push({earCost(weight, prev[b], b, next[b]), b, stamp[b]});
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

// A loop projected onto a plane: corner k at (u[k], v[k]). The 2D predicates are exact for
// these (rounded) coordinates; the patch built on them is checked again in 3D before use.
struct Projection {
  std::vector<double> u, v;
  int turn = 1;  // +1: the loop runs counter-clockwise in (u, v); -1: clockwise

  int orient(uint32_t a, uint32_t b, uint32_t c) const { return turn * orient2d(u[a], v[a], u[b], v[b], u[c], v[c]); }
  bool between(uint32_t p, uint32_t s, uint32_t e) const {
    return std::min(u[s], u[e]) <= u[p] && u[p] <= std::max(u[s], u[e]) && std::min(v[s], v[e]) <= v[p] &&
           v[p] <= std::max(v[s], v[e]);
  }
  // Whether closed segments (a, b) and (c, d) have a common point.
  bool segmentsMeet(uint32_t a, uint32_t b, uint32_t c, uint32_t d) const {
    const int abc = orient(a, b, c), abd = orient(a, b, d), cda = orient(c, d, a), cdb = orient(c, d, b);
    if (abc * abd > 0 || cda * cdb > 0) return false;
    if (abc != 0 || abd != 0 || cda != 0 || cdb != 0) return true;
    return between(c, a, b) || between(d, a, b) || between(a, c, d) || between(b, c, d);
  }
};

// The loop projected along `normal` when the projection is a simple polygon: no two edges
// meet except consecutive ones at their common corner, and no corner turns straight back.
// Edges are swept in order of their lowest u, so only edges overlapping in u are compared.
std::optional<Projection> simpleProjection(std::span<const Vec3d> p, const Vec3d& normal) {
  const uint32_t n = uint32_t(p.size());
  const Vec3d helper = std::abs(normal.x) < 0.9 * length(normal) ? Vec3d{1, 0, 0} : Vec3d{0, 1, 0};
  const Vec3d eu = cross(normal, helper), ev = cross(normal, eu);
  Projection q;
  q.u.resize(n), q.v.resize(n);
  for (uint32_t k = 0; k < n; ++k) q.u[k] = dot(p[k], eu), q.v[k] = dot(p[k], ev);
  double twice_area = 0;
  for (uint32_t k = 0; k < n; ++k) twice_area += q.u[k] * q.v[(k + 1) % n] - q.u[(k + 1) % n] * q.v[k];
  if (!(twice_area != 0)) return std::nullopt;
  q.turn = twice_area > 0 ? 1 : -1;
  std::vector<uint32_t> order(n);
  for (uint32_t k = 0; k < n; ++k) order[k] = k;
  auto lowU = [&](uint32_t e) { return std::min(q.u[e], q.u[(e + 1) % n]); };
  auto highU = [&](uint32_t e) { return std::max(q.u[e], q.u[(e + 1) % n]); };
  std::sort(order.begin(), order.end(),
            [&](uint32_t a, uint32_t b) { return lowU(a) != lowU(b) ? lowU(a) < lowU(b) : a < b; });
  for (uint32_t i = 0; i < n; ++i) {
    const uint32_t e = order[i], e_end = (e + 1) % n;
    for (uint32_t j = i + 1; j < n && lowU(order[j]) <= highU(e); ++j) {
      const uint32_t f = order[j], f_end = (f + 1) % n;
      if (f_end == e || e_end == f) {
        // Consecutive edges share one corner; they must not fold back onto each other.
        const uint32_t corner = f_end == e ? e : f, before = (corner + n - 1) % n, after = (corner + 1) % n;
        if (q.orient(before, corner, after) == 0 &&
            (q.between(before, corner, after) || q.between(after, before, corner)))
          return std::nullopt;
        continue;
      }
      if (q.segmentsMeet(e, e_end, f, f_end)) return std::nullopt;
    }
  }
  return q;
}

// The diagonals of the projected polygon: chords (i, j) inside it that meet its boundary only
// at i and j (O'Rourke, "Computational Geometry in C", 1.6), and that `rule` allows.
class ProjectedRule {
 public:
  ProjectedRule(const Projection& q, const DiagonalRule& rule) : n_(uint32_t(q.u.size())), inside_(size_t(n_) * n_, 0) {
    for (uint32_t i = 0; i < n_; ++i)
      for (uint32_t j = i + 2; j < n_; ++j)
        if (!(i == 0 && j == n_ - 1) && rule.allowed(i, j) && isDiagonal(q, i, j)) inside_[i * n_ + j] = 1;
  }
  bool allowed(size_t i, size_t j) const {
    if ((i + 1) % n_ == j || (j + 1) % n_ == i) return true;
    return inside_[std::min(i, j) * n_ + std::max(i, j)] != 0;
  }

 private:
  bool inCone(const Projection& q, uint32_t i, uint32_t j) const {
    const uint32_t before = (i + n_ - 1) % n_, after = (i + 1) % n_;
    if (q.orient(before, i, after) > 0) return q.orient(i, j, before) > 0 && q.orient(j, i, after) > 0;
    return !(q.orient(i, j, after) >= 0 && q.orient(j, i, before) >= 0);
  }
  bool isDiagonal(const Projection& q, uint32_t i, uint32_t j) const {
    if (!inCone(q, i, j) || !inCone(q, j, i)) return false;
    for (uint32_t k = 0; k < n_; ++k) {
      const uint32_t l = (k + 1) % n_;
      if (k != i && k != j && q.orient(i, j, k) == 0 && q.between(k, i, j)) return false;  // through a corner
      if (k == i || k == j || l == i || l == j) continue;
      if (std::max(q.u[k], q.u[l]) < std::min(q.u[i], q.u[j]) || std::min(q.u[k], q.u[l]) > std::max(q.u[i], q.u[j]) ||
          std::max(q.v[k], q.v[l]) < std::min(q.v[i], q.v[j]) || std::min(q.v[k], q.v[l]) > std::max(q.v[i], q.v[j]))
        continue;
      if (q.segmentsMeet(i, j, k, l)) return false;
    }
    return true;
  }

  uint32_t n_;
  std::vector<uint8_t> inside_;
};

// Ear clipping of a simple projected polygon, for loops too long for the O(n^3) search: ears
// cut smallest (3D) area first, ties the lowest corner, from a heap refreshed where the ring
// changes. An ear is a convex corner whose triangle holds no other corner; only corners that
// are not strictly convex can be in it, and corners only ever become convex, so that list
// shrinks as the loop is cut. Fails where the rule's banned diagonals leave no ear.
bool projectedEars(std::span<const Vec3d> p, const Projection& q, const DiagonalRule& rule, const TriangleCost& weight,
                   std::vector<std::array<uint32_t, 3>>& out) {
  const uint32_t n = uint32_t(p.size());
  std::vector<uint32_t> prev(n), next(n), stamp(n, 0), pending;
  std::vector<uint8_t> convex(n), removed(n, 0);
  for (uint32_t k = 0; k < n; ++k) prev[k] = (k + n - 1) % n, next[k] = (k + 1) % n;
  auto refreshConvex = [&](uint32_t b) { convex[b] = q.orient(prev[b], b, next[b]) > 0; };
  for (uint32_t k = 0; k < n; ++k) {
    refreshConvex(k);
    if (!convex[k]) pending.push_back(k);
  }
  auto isEar = [&](uint32_t b) {
    const uint32_t a = prev[b], c = next[b];
    if (!convex[b] || !rule.allowed(a, c)) return false;
    for (uint32_t r : pending)
      if (r != a && r != c && q.orient(a, b, r) >= 0 && q.orient(b, c, r) >= 0 && q.orient(c, a, r) >= 0) return false;
    return true;
  };
  EarHeap heap;
  auto push = [&](uint32_t b) {
    if (isEar(b)) heap.push({earCost(weight, prev[b], b, next[b]), b, stamp[b]});
  };
  for (uint32_t k = 0; k < n; ++k) push(k);
  const size_t start = out.size();
  uint32_t left = n, any = 0;
  bool rescanned = false;
  while (left > 3) {
    if (heap.empty()) {
      // An ear also appears where a corner inside it turned convex: look once more.
      if (rescanned) {
        out.resize(start);
        return false;
      }
      rescanned = true;
      for (uint32_t k = 0; k < n; ++k)
        if (!removed[k]) ++stamp[k], push(k);
      continue;
    }
    const Ear ear = heap.top();
    heap.pop();
    const uint32_t b = ear.corner;
    if (ear.stamp != stamp[b] || removed[b]) continue;
    const uint32_t a = prev[b], c = next[b];
    out.push_back({a, b, c});
    next[a] = c, prev[c] = a;
    removed[b] = 1;
    ++stamp[a], ++stamp[c];
    refreshConvex(a);
    refreshConvex(c);
    std::erase_if(pending, [&](uint32_t r) { return removed[r] || convex[r]; });
    push(a);
    push(c);
    rescanned = false;
    any = a;
    --left;
  }
  std::array<uint32_t, 3> last = {any, next[any], next[next[any]]};
  std::rotate(last.begin(), std::min_element(last.begin(), last.end()), last.end());
  out.push_back(last);
  return true;
}

// Whether two triangles of a patch meet where they should not (a self-intersection of the
// output, by the rule of findSelfIntersections): anywhere when they share no corner id, besides
// their shared corners and edge when they do (a fold). Boxes swept along x first: most pairs are
// far apart. Counts such pairs up to `limit`.
uint32_t patchSelfPairs(std::span<const uint32_t> ids, std::span<const Vec3d> p,
                        std::span<const std::array<uint32_t, 3>> triangles, uint32_t limit) {
  uint32_t pairs = 0;
  std::vector<Aabb> boxes(triangles.size());
  std::vector<uint32_t> order(triangles.size());
  for (size_t i = 0; i < triangles.size(); ++i) {
    for (uint32_t c : triangles[i]) addAsWritten(boxes[i], p[c]);
    order[i] = uint32_t(i);
  }
  std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return boxes[a].min.x < boxes[b].min.x; });
  for (size_t oi = 0; oi < order.size(); ++oi) {
    const auto& t = triangles[order[oi]];
    const Aabb& x = boxes[order[oi]];
    for (size_t oj = oi + 1; oj < order.size() && boxes[order[oj]].min.x <= x.max.x; ++oj) {
      const auto& u = triangles[order[oj]];
      const Aabb& y = boxes[order[oj]];
      if (x.max.y < y.min.y || y.max.y < x.min.y || x.max.z < y.min.z || y.max.z < x.min.z) continue;
      std::array<int, 3> shared{-1, -1, -1};
      bool adjacent = false;
      for (int c = 0; c < 3; ++c)
        for (int d = 0; d < 3; ++d)
          if (shared[c] < 0 && ids[t[c]] == ids[u[d]]) {
            shared[c] = d;
            adjacent = true;
          }
      const Triangle tt{p[t[0]], p[t[1]], p[t[2]]}, uu{p[u[0]], p[u[1]], p[u[2]]};
      if (outputTrianglesMeet(tt, uu, shared, adjacent) && ++pairs >= limit) return pairs;
    }
  }
  return pairs;
}

bool patchCrossesItself(std::span<const uint32_t> ids, std::span<const Vec3d> p,
                        std::span<const std::array<uint32_t, 3>> triangles) {
  return patchSelfPairs(ids, p, triangles, 1) != 0;
}

// A patch that projects one to one onto a plane cannot cross itself, however far from planar
// its loop is. The loop is projected along its Newell normal, then along the 13 symmetry axes
// of the grid's cube; on each projection that is a simple polygon it is triangulated with
// diagonals of that polygon (minimum area up to kProjectedExactCorners corners, ears up to
// kProjectedCorners), and the first patch that does not cross itself in 3D is kept (the
// projection is rounded; the 3D check is exact). A loop through a vertex twice (pinched) is
// simple in no projection.
constexpr size_t kProjectedExactCorners = 200;
constexpr size_t kProjectedCorners = 8192;  // ear clipping takes O(n r), r the reflex corners

// Calls `f(patch)` for the triangulation of each simple projection of the loop, in the order
// above, until it returns true; returns whether it did.
template <class F>
bool forEachProjectedPatch(std::span<const uint32_t> ids, std::span<const Vec3d> p, const DiagonalRule& rule,
                           const TriangleCost& weight, F&& f) {
  const uint32_t n = uint32_t(ids.size());
  if (n > kProjectedCorners) return false;
  {
    std::vector<uint32_t> sorted(ids.begin(), ids.end());
    std::sort(sorted.begin(), sorted.end());
    if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) return false;
  }
  Vec3d newell{};
  for (uint32_t k = 0; k < n; ++k) newell = newell + cross(p[k], p[(k + 1) % n]);
  // Then the 13 directions of the cube's symmetry axes, those nearest the normal first.
  std::vector<Vec3d> normals{{1, 0, 0}, {0, 1, 0},  {0, 0, 1}, {1, 1, 0},  {1, -1, 0}, {1, 0, 1}, {1, 0, -1},
                             {0, 1, 1}, {0, 1, -1}, {1, 1, 1}, {1, 1, -1}, {1, -1, 1}, {-1, 1, 1}};
  auto alignment = [&](const Vec3d& d) { return std::abs(dot(d, newell)) / length(d); };
  std::stable_sort(normals.begin(), normals.end(),
                   [&](const Vec3d& a, const Vec3d& b) { return alignment(a) > alignment(b); });
  if (length(newell) > 0) normals.insert(normals.begin(), newell);
  std::vector<std::array<uint32_t, 3>> patch;
  for (const Vec3d& normal : normals) {
    const std::optional<Projection> q = simpleProjection(p, normal);
    if (!q) continue;
    patch.clear();
    const bool done = n <= kProjectedExactCorners
                          ? minimumAreaTriangulation(ids, p, ProjectedRule(*q, rule), weight, patch)
                          : projectedEars(p, *q, rule, weight, patch);
    if (done && f(patch)) return true;
  }
  return false;
}

bool projectedTriangulation(std::span<const uint32_t> ids, std::span<const Vec3d> p, const DiagonalRule& rule,
                            std::vector<std::array<uint32_t, 3>>& out) {
  return forEachProjectedPatch(ids, p, rule, TriangleCost{ids, p},
                               [&](const std::vector<std::array<uint32_t, 3>>& patch) {
                                 if (patchCrossesItself(ids, p, patch)) return false;
                                 out.insert(out.end(), patch.begin(), patch.end());
                                 return true;
                               });
}

// Pairs the patch would add to the output: its triangles that meet an obstacle (counted per
// obstacle) and its own crossing pairs, counted up to `limit`.
uint32_t patchPairs(std::span<const uint32_t> ids, std::span<const Vec3d> p, const PatchObstacles& obstacles,
                    std::span<const std::array<uint32_t, 3>> patch, uint32_t limit) {
  uint32_t pairs = 0;
  for (const auto& t : patch) {
    pairs += obstacles.crossings({ids[t[0]], ids[t[1]], ids[t[2]]}, {p[t[0]], p[t[1]], p[t[2]]}, limit - pairs);
    if (pairs >= limit) return pairs;
  }
  return pairs + patchSelfPairs(ids, p, patch, limit - pairs);
}

// Replaces the patch out[start..] when it meets an obstacle or itself by the candidate with
// fewest such pairs (ties: the one found first, the patch itself first): the minimum-area
// search (or ears, beyond kExactTriangulationCorners) counting obstacles crossed before area,
// then the same on each simple projection of the loop.
constexpr uint64_t kSearchTests = uint64_t(1) << 18;

void avoidObstacles(std::span<const uint32_t> ids, std::span<const Vec3d> p, const DiagonalRule& rule,
                    const PatchObstacles& obstacles, size_t start, std::vector<std::array<uint32_t, 3>>& out) {
  uint32_t best = patchPairs(ids, p, obstacles, std::span(out).subspan(start), UINT32_MAX);
  if (best == 0) return;
  std::vector<std::array<uint32_t, 3>> best_patch(out.begin() + std::ptrdiff_t(start), out.end()), candidate;
  auto consider = [&](const std::vector<std::array<uint32_t, 3>>& patch) {
    const uint32_t pairs = patchPairs(ids, p, obstacles, patch, best);
    if (pairs < best) best = pairs, best_patch = patch;
    return best == 0;
  };
  // Every candidate lies in the loop's box: the obstacles there are searched one by one.
  constexpr size_t kScanned = 256;
  Aabb box;
  for (const Vec3d& c : p) addAsWritten(box, c);
  std::vector<uint32_t> near;
  obstacles.within(box, near);
  // The search is guided within a fixed number of exact tests (nearly coplanar surfaces make
  // each test slow): beyond it candidates are minimum-area, still scored in full.
  uint64_t tests = kSearchTests;
  const TriangleCost weight{ids, p, &obstacles, near.size() <= kScanned ? &near : nullptr, &tests};
  int passes = kExactPasses;
  const bool found = ids.size() <= kExactTriangulationCorners
                         ? exactTriangulation(ids, p, rule, weight, passes, candidate)
                         : greedyTriangulation(ids, p, rule, weight, candidate);
  if (!(found && consider(candidate))) forEachProjectedPatch(ids, p, rule, weight, consider);
  out.resize(start);
  out.insert(out.end(), best_patch.begin(), best_patch.end());
}
}  // namespace

// A triangle goes into the grid cells its box overlaps, up to kMaxCells of them (a patch
// triangle across a wide hole is kept aside and tested by box). A query visits the cells of
// its own box and counts a candidate only in the cell holding the low corner of the two boxes'
// overlap, so each once; a box wider than the whole set is tested against every triangle.
namespace {
constexpr int64_t kMaxCells = 512;
bool boxesMeet(const Aabb& a, const Aabb& b) {
  return a.min.x <= b.max.x && b.min.x <= a.max.x && a.min.y <= b.max.y && b.min.y <= a.max.y && a.min.z <= b.max.z &&
         b.min.z <= a.max.z;
}
}  // namespace

uint64_t PatchObstacles::key(int64_t x, int64_t y, int64_t z) {
  constexpr uint64_t kMask = (uint64_t(1) << 21) - 1;
  return (uint64_t(x) & kMask) << 42 | (uint64_t(y) & kMask) << 21 | (uint64_t(z) & kMask);
}

std::array<int64_t, 3> PatchObstacles::cellOf(const Vec3d& p) const {
  return {int64_t(std::floor(p.x / cell_)), int64_t(std::floor(p.y / cell_)), int64_t(std::floor(p.z / cell_))};
}

void PatchObstacles::add(const TriangleIndices& ids, const Triangle& t) {
  Entry e{ids, t, {}};
  for (const Vec3d& c : t) addAsWritten(e.box, c);
  triangles_.push_back(e);
  if (cell_ > 0) insert(uint32_t(triangles_.size() - 1));
}

void PatchObstacles::insert(uint32_t k) {
  const Aabb& box = triangles_[k].box;
  const auto lo = cellOf(box.min), hi = cellOf(box.max);
  if ((hi[0] - lo[0] + 1) * (hi[1] - lo[1] + 1) * (hi[2] - lo[2] + 1) > kMaxCells) {
    large_.push_back(k);
    return;
  }
  for (int64_t x = lo[0]; x <= hi[0]; ++x)
    for (int64_t y = lo[1]; y <= hi[1]; ++y)
      for (int64_t z = lo[2]; z <= hi[2]; ++z) grid_[key(x, y, z)].push_back(k);
}

void PatchObstacles::index() {
  // In order of corner ids, so that queries visit candidates in an order that does not depend
  // on the order of add() (the slab count): the search's test budget then runs out alike.
  std::sort(triangles_.begin(), triangles_.end(), [](const Entry& a, const Entry& b) { return a.ids < b.ids; });
  double cell = 0;
  for (const Entry& e : triangles_) {
    const Vec3d d = e.box.extent();
    cell = std::max({cell, d.x, d.y, d.z});
  }
  cell_ = cell > 0 ? cell : 1;
  grid_.clear();
  large_.clear();
  for (uint32_t k = 0; k < triangles_.size(); ++k) insert(k);
}

void PatchObstacles::clear() {
  triangles_.clear();
  grid_.clear();
  large_.clear();
  cell_ = 0;
}

bool PatchObstacles::meets(const Entry& e, const TriangleIndices& ids, const Triangle& t, const Aabb& box,
                           uint64_t* tests) const {
  if (!boxesMeet(box, e.box)) return false;
  // By the index rule of findSelfIntersections: triangles sharing corners meet where they fold
  // onto each other across their edge or cross around their vertex (adjacentTrianglesIntersect).
  std::array<int, 3> shared{-1, -1, -1};
  bool adjacent = false;
  for (int c = 0; c < 3; ++c)
    for (int d = 0; d < 3; ++d)
      if (shared[c] < 0 && ids[c] == e.ids[d]) shared[c] = d, adjacent = true;
  if (tests) ++*tests;
  return outputTrianglesMeet(t, e.t, shared, adjacent);
}

template <class F>
void PatchObstacles::forEachNear(const Aabb& box, F&& f) const {
  const auto lo = cellOf(box.min), hi = cellOf(box.max);
  const double cells = double(hi[0] - lo[0] + 1) * double(hi[1] - lo[1] + 1) * double(hi[2] - lo[2] + 1);
  if (cells > double(triangles_.size())) {
    for (uint32_t k = 0; k < triangles_.size(); ++k)
      if (boxesMeet(box, triangles_[k].box) && f(k)) return;
    return;
  }
  for (uint32_t k : large_)
    if (boxesMeet(box, triangles_[k].box) && f(k)) return;
  for (int64_t x = lo[0]; x <= hi[0]; ++x)
    for (int64_t y = lo[1]; y <= hi[1]; ++y)
      for (int64_t z = lo[2]; z <= hi[2]; ++z) {
        const auto it = grid_.find(key(x, y, z));
        if (it == grid_.end()) continue;
        for (uint32_t k : it->second) {
          // Once per triangle: in the cell holding the low corner of the boxes' overlap.
          const Aabb& other = triangles_[k].box;
          if (!boxesMeet(box, other)) continue;
          const auto at = cellOf(
              {std::max(box.min.x, other.min.x), std::max(box.min.y, other.min.y), std::max(box.min.z, other.min.z)});
          if (at[0] == x && at[1] == y && at[2] == z && f(k)) return;
        }
      }
}

uint32_t PatchObstacles::crossings(const TriangleIndices& ids, const Triangle& t, uint32_t limit,
                                   uint64_t* tests) const {
  Aabb box;
  for (const Vec3d& c : t) addAsWritten(box, c);
  uint32_t count = 0;
  forEachNear(box, [&](uint32_t k) { return meets(triangles_[k], ids, t, box, tests) && ++count >= limit; });
  return count;
}

uint32_t PatchObstacles::crossings(std::span<const uint32_t> subset, const TriangleIndices& ids, const Triangle& t,
                                   uint32_t limit, uint64_t* tests) const {
  Aabb box;
  for (const Vec3d& c : t) addAsWritten(box, c);
  uint32_t count = 0;
  for (uint32_t k : subset)
    if (meets(triangles_[k], ids, t, box, tests) && ++count >= limit) break;
  return count;
}

void PatchObstacles::within(const Aabb& box, std::vector<uint32_t>& out) const {
  const size_t start = out.size();
  forEachNear(box, [&](uint32_t k) {
    out.push_back(k);
    return false;
  });
  std::sort(out.begin() + std::ptrdiff_t(start), out.end());
}

bool triangulateLoop(std::span<const uint32_t> ids, std::span<const Vec3d> positions,
                     const std::unordered_set<uint64_t>* existing, std::vector<std::array<uint32_t, 3>>& out,
                     const PatchObstacles* obstacles) {
  if (ids.size() < 3 || ids.size() != positions.size()) return false;
  for (size_t k = 0; k < ids.size(); ++k)
    if (ids[k] == ids[(k + 1) % ids.size()]) return false;  // a loop edge of zero length
  // Ear tips at repeated corners are the first choice. When the loop admits none (their
  // closing diagonals are edges already), the passages may take diagonals of their own: as
  // long as no two passages join the same vertex, every edge keeps two triangles and each
  // passage still fills its own gap between the fans around the vertex, so it stays manifold.
  // A patch that crosses itself is replaced by one that cannot, where the loop projects one to
  // one onto a plane (projectedTriangulation). Only then: a flat patch fills the hole's plane
  // and may meet the surface beyond the hole more often than the patch it replaces.
  const size_t start = out.size();
  for (bool tips_at_repeats : {true, false}) {
    const DiagonalRule rule(ids, existing, tips_at_repeats);
    const TriangleCost area{ids, positions};
    int budget = kExactPasses;
    const bool done = ids.size() <= kExactTriangulationCorners
                          ? exactTriangulation(ids, positions, rule, area, budget, out)
                          : greedyTriangulation(ids, positions, rule, area, out);
    if (!done) continue;
    if (patchCrossesItself(ids, positions, std::span(out).subspan(start))) {
      std::vector<std::array<uint32_t, 3>> projected;
      if (projectedTriangulation(ids, positions, rule, projected)) {
        out.resize(start);
        out.insert(out.end(), projected.begin(), projected.end());
      }
    }
    if (obstacles && obstacles->size() != 0) avoidObstacles(ids, positions, rule, *obstacles, start, out);
    return true;
  }
  return false;
}

}  // namespace mi
