#include "mi/surface_distance.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "mi/status.h"

namespace mi {
namespace {

constexpr uint32_t kLeafSize = 4;
// The median split halves every range, so the tree is at most log2(2^32 / kLeafSize) + 1 deep
// and a query's stack of deferred siblings never holds more entries than that.
constexpr int kMaxDepth = 32;

Vec3d closestPointOnSegment(Vec3d p, Vec3d a, Vec3d b) {
  const Vec3d ab = b - a;
  const double len_sq = dot(ab, ab);
  if (!(len_sq > 0)) return a;
  return a + ab * std::clamp(dot(p - a, ab) / len_sq, 0.0, 1.0);
}

double distanceSq(Vec3d a, Vec3d b) { return dot(a - b, a - b); }

Vec3d closestPointOnSegments(Vec3d p, const Triangle& tri) {
  Vec3d best = tri[0];
  double best_sq = std::numeric_limits<double>::infinity();
  for (int e = 0; e < 3; ++e) {
    const Vec3d q = closestPointOnSegment(p, tri[e], tri[(e + 1) % 3]);
    const double d_sq = distanceSq(p, q);
    if (d_sq < best_sq) {
      best_sq = d_sq;
      best = q;
    }
  }
  return best;
}

double boxDistanceSq(Vec3d p, const Aabb& box) {
  double d_sq = 0;
  for (int a = 0; a < 3; ++a) {
    const double outside = std::max({box.min[a] - p[a], 0.0, p[a] - box.max[a]});
    d_sq += outside * outside;
  }
  return d_sq;
}

Aabb boundsOf(std::span<const Triangle> triangles) {
  Aabb box;
  for (const Triangle& tri : triangles)
    for (const Vec3d& v : tri) box.add(v);
  return box;
}

}  // namespace

Vec3d closestPointOnTriangle(Vec3d p, const Triangle& tri) {
  const auto& [a, b, c] = tri;
  const Vec3d ab = b - a, ac = c - a;
  // Ericson's edge-region parameters divide by squared edge lengths, which only a zero normal
  // can make vanish.
  if (const Vec3d n = cross(ab, ac); dot(n, n) == 0) return closestPointOnSegments(p, tri);

  const Vec3d ap = p - a;
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return a;

  const Vec3d bp = p - b;
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return b;

  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));

  const Vec3d cp = p - c;
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return c;

  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));

  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));

  // va + vb + vc is |n|^2 in exact arithmetic; a sliver can round it to nothing.
  const double sum = va + vb + vc;
  if (!(sum > 0)) return closestPointOnSegments(p, tri);
  return a + ab * (vb / sum) + ac * (vc / sum);
}

struct SurfaceDistance::BuildScratch {
  struct Item {
    Vec3d centroid;
    uint32_t input;
  };
  // Exactly one source is set; reading an IndexedMesh in place spares a copy of every triangle.
  const IndexedMesh* mesh = nullptr;
  std::span<const Triangle> triangles;
  std::vector<Item> items;  // partitioned in place as the tree grows

  Triangle triangle(uint32_t t) const { return mesh ? mesh->triangle(t) : triangles[t]; }
};

SurfaceDistance::SurfaceDistance(const IndexedMesh& mesh) {
  BuildScratch scratch;
  scratch.mesh = &mesh;
  build(scratch, mesh.triangles.size());
}

SurfaceDistance::SurfaceDistance(std::span<const Triangle> triangles) {
  BuildScratch scratch;
  scratch.triangles = triangles;
  build(scratch, triangles.size());
}

void SurfaceDistance::build(BuildScratch& scratch, size_t count) {
  MI_ASSERT(count < (uint64_t{1} << 32));
  if (count == 0) return;
  scratch.items.reserve(count);
  for (uint32_t t = 0; t < count; ++t) {
    const Triangle tri = scratch.triangle(t);
    scratch.items.push_back({(tri[0] + tri[1] + tri[2]) * (1.0 / 3.0), t});
  }
  nodes_.reserve(2 * (count / kLeafSize + 1));
  triangles_.reserve(count);
  input_index_.reserve(count);
  buildNode(scratch, 0, static_cast<uint32_t>(count));
}

uint32_t SurfaceDistance::buildNode(BuildScratch& scratch, uint32_t begin, uint32_t end) {
  const auto index = static_cast<uint32_t>(nodes_.size());
  nodes_.emplace_back();
  const auto first = scratch.items.begin() + begin, last = scratch.items.begin() + end;

  if (end - begin <= kLeafSize) {
    // nth_element leaves each side in an unspecified order; fixing it fixes which of two
    // equidistant triangles a query reports.
    std::sort(first, last, [](const auto& l, const auto& r) { return l.input < r.input; });
    nodes_[index].second_or_first = static_cast<uint32_t>(triangles_.size());
    nodes_[index].count = end - begin;
    for (auto it = first; it != last; ++it) {
      triangles_.push_back(scratch.triangle(it->input));
      input_index_.push_back(it->input);
    }
    nodes_[index].box = boundsOf(std::span(triangles_).last(end - begin));
    return index;
  }

  Vec3d low = first->centroid, high = first->centroid;
  for (auto it = first; it != last; ++it) {
    for (int a = 0; a < 3; ++a) {
      low[a] = std::min(low[a], it->centroid[a]);
      high[a] = std::max(high[a], it->centroid[a]);
    }
  }
  const Vec3d extent = high - low;
  const int axis = extent.x >= extent.y && extent.x >= extent.z ? 0 : extent.y >= extent.z ? 1 : 2;
  const auto mid = first + (last - first) / 2;
  // A total order, so the set on each side of the median is the same on every platform.
  std::nth_element(first, mid, last, [axis](const auto& l, const auto& r) {
    const double cl = l.centroid[axis], cr = r.centroid[axis];
    return cl < cr || (cl == cr && l.input < r.input);
  });
  buildNode(scratch, begin, static_cast<uint32_t>(mid - scratch.items.begin()));
  const uint32_t second = buildNode(scratch, static_cast<uint32_t>(mid - scratch.items.begin()), end);
  nodes_[index].second_or_first = second;
  nodes_[index].box = nodes_[index + 1].box;
  nodes_[index].box.add(nodes_[second].box);
  return index;
}

SurfaceHit SurfaceDistance::closest(Vec3d p) const {
  SurfaceHit best{p, std::numeric_limits<double>::infinity(), UINT32_MAX};
  if (nodes_.empty()) return best;
  double best_sq = std::numeric_limits<double>::infinity();

  struct Deferred {
    uint32_t node;
    double distance_sq;
  };
  std::array<Deferred, kMaxDepth + 1> stack;
  int top = 0;
  Deferred current{0, boxDistanceSq(p, nodes_[0].box)};
  while (true) {
    if (current.distance_sq < best_sq) {
      const Node& node = nodes_[current.node];
      if (node.count > 0) {
        for (uint32_t i = node.second_or_first; i < node.second_or_first + node.count; ++i) {
          const Vec3d q = closestPointOnTriangle(p, triangles_[i]);
          const double d_sq = distanceSq(p, q);
          if (d_sq < best_sq) {
            best_sq = d_sq;
            best.point = q;
            best.triangle = input_index_[i];
          }
        }
      } else {
        Deferred near{current.node + 1, boxDistanceSq(p, nodes_[current.node + 1].box)};
        Deferred far{node.second_or_first, boxDistanceSq(p, nodes_[node.second_or_first].box)};
        if (far.distance_sq < near.distance_sq) std::swap(near, far);
        MI_ASSERT(top < static_cast<int>(stack.size()));
        stack[top++] = far;
        current = near;
        continue;
      }
    }
    if (top == 0) break;
    current = stack[--top];
  }
  best.distance = std::sqrt(best_sq);
  return best;
}

Vec3d SurfaceDistance::closestPoint(Vec3d p, double* dist) const {
  const SurfaceHit hit = closest(p);
  if (dist) *dist = hit.distance;
  return hit.point;
}

}  // namespace mi
