#include "mi/mc_table.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <vector>

#include "mi/types.h"

namespace mi {

namespace {

constexpr int kCorners = 8, kEdges = 12;

Vec3d cornerPosition(int c) { return {double(c & 1), double((c >> 1) & 1), double((c >> 2) & 1)}; }

std::array<uint8_t, 2> edgeCorners(int e) {
  const int axis = e / 4, k = e % 4;
  const int lo_bit = (k & 1), hi_bit = (k >> 1) & 1;  // offsets on the two other axes, in order
  int lo = 0;
  if (axis == 0) lo = (lo_bit << 1) | (hi_bit << 2);
  if (axis == 1) lo = lo_bit | (hi_bit << 2);
  if (axis == 2) lo = lo_bit | (hi_bit << 1);
  return {uint8_t(lo), uint8_t(lo | (1 << axis))};
}

int edgeBetween(int c0, int c1) {
  for (int e = 0; e < kEdges; ++e) {
    const auto ends = edgeCorners(e);
    if ((ends[0] == c0 && ends[1] == c1) || (ends[0] == c1 && ends[1] == c0)) return e;
  }
  std::abort();  // not adjacent: a bug in the table generator, never reached from input
}

Vec3d edgeMidpoint(int e) {
  const auto ends = edgeCorners(e);
  return (cornerPosition(ends[0]) + cornerPosition(ends[1])) * 0.5;
}

// Face f = 2 * axis + side: corners with that coordinate equal to side, counter-clockwise seen
// from outside is not needed; the cyclic order only has to walk around the face.
std::array<int, 4> faceCorners(int f) {
  const int axis = f / 2, side = f % 2;
  const int b = (axis + 1) % 3, c = (axis + 2) % 3;
  const int base = side << axis;
  return {base, base | (1 << b), base | (1 << b) | (1 << c), base | (1 << c)};
}

Vec3d faceNormal(int f) {
  Vec3d n;
  n[f / 2] = f % 2 ? 1.0 : -1.0;
  return n;
}

bool edgesShareFace(int e0, int e1) {
  for (int f = 0; f < 6; ++f) {
    const auto fc = faceCorners(f);
    int hits = 0;
    for (int i = 0; i < 4; ++i) {
      const int e = edgeBetween(fc[i], fc[(i + 1) % 4]);
      hits += (e == e0) + (e == e1);
    }
    if (hits == 2) return true;
  }
  return false;
}

double minAngle(Vec3d a, Vec3d b, Vec3d c) {
  auto angle = [](Vec3d p, Vec3d q, Vec3d r) {
    const Vec3d u = q - p, v = r - p;
    return std::acos(std::clamp(dot(u, v) / (length(u) * length(v)), -1.0, 1.0));
  };
  return std::min({angle(a, b, c), angle(b, c, a), angle(c, a, b)});
}

using CycleTriangle = std::array<int, 3>;  // positions in the cycle

// Every triangulation of the polygon cycle[i..j] closed by the chord (i, j), with no diagonal
// joining two vertices on one cube face. At most 42 for the heptagons of the table.
std::vector<std::vector<CycleTriangle>> triangulations(const std::vector<int>& cycle, int i, int j) {
  if (j == i + 1) return {{}};
  const int n = int(cycle.size());
  auto chordOk = [&](int a, int b) {
    if (b == a + 1 || (a == 0 && b == n - 1)) return true;  // a side of the polygon
    return !edgesShareFace(cycle[a], cycle[b]);
  };
  std::vector<std::vector<CycleTriangle>> all;
  for (int k = i + 1; k < j; ++k) {
    if (!chordOk(i, k) || !chordOk(k, j)) continue;
    const auto left = triangulations(cycle, i, k), right = triangulations(cycle, k, j);
    for (const auto& l : left)
      for (const auto& r : right) {
        std::vector<CycleTriangle> t = l;
        t.insert(t.end(), r.begin(), r.end());
        t.push_back({i, k, j});
        all.push_back(std::move(t));
      }
  }
  return all;
}

// Pairs of triangles with no common corner: the only ones that could cross wherever the
// intercepts lie on their edges (triangles of a cell are inside its cube, so those of other
// cycles and cells meet them only at shared intercepts).
int disjointPairs(const std::vector<CycleTriangle>& t) {
  int pairs = 0;
  for (size_t a = 0; a < t.size(); ++a)
    for (size_t b = a + 1; b < t.size(); ++b) {
      bool shared = false;
      for (int p : t[a])
        for (int q : t[b]) shared = shared || p == q;
      pairs += !shared;
    }
  return pairs;
}

// Triangulates a directed cycle of cut edges: among the triangulations with no diagonal whose
// two ends lie on one cube face, one whose triangles pairwise share a corner (a fan, or a
// central triangle with ears), so that no two can cross for any intercept positions; among
// those, the one maximizing the smallest angle on edge-midpoint geometry.
void triangulateCycle(const std::vector<int>& cycle, McCase& out) {
  const int n = int(cycle.size());
  const std::vector<CycleTriangle>* best = nullptr;
  int best_pairs = std::numeric_limits<int>::max();
  double best_angle = -1;
  const auto candidates = triangulations(cycle, 0, n - 1);
  for (const auto& t : candidates) {
    double angle = std::numeric_limits<double>::infinity();
    for (const CycleTriangle& c : t)
      angle =
          std::min(angle, minAngle(edgeMidpoint(cycle[c[0]]), edgeMidpoint(cycle[c[1]]), edgeMidpoint(cycle[c[2]])));
    const int pairs = disjointPairs(t);
    if (pairs < best_pairs || (pairs == best_pairs && angle > best_angle)) {
      best = &t;
      best_pairs = pairs;
      best_angle = angle;
    }
  }
  if (!best) std::abort();  // checked for all 256 cases by the tests
  for (const CycleTriangle& c : *best)
    out.triangles[out.triangle_count++] = {uint8_t(cycle[c[0]]), uint8_t(cycle[c[1]]), uint8_t(cycle[c[2]])};
}

McCase buildCase(int inside_mask) {
  auto inside = [&](int c) { return (inside_mask >> c) & 1; };
  // Directed face segments: cross(direction, outward face normal) points to the inside corner.
  int next[kEdges];
  std::fill(std::begin(next), std::end(next), -1);
  for (int f = 0; f < 6; ++f) {
    const auto fc = faceCorners(f);
    std::vector<std::pair<int, int>> segments;  // pairs of face-edge positions, with the inside corner
    std::vector<int> inside_corner;
    int cut = 0;
    for (int i = 0; i < 4; ++i) cut += inside(fc[i]) != inside(fc[(i + 1) % 4]);
    if (cut == 2) {
      int ends[2], found = 0, in_corner = -1;
      for (int i = 0; i < 4; ++i) {
        if (inside(fc[i]) != inside(fc[(i + 1) % 4])) ends[found++] = i;
        if (inside(fc[i])) in_corner = fc[i];
      }
      segments.push_back({ends[0], ends[1]});
      inside_corner.push_back(in_corner);
    } else if (cut == 4) {
      // Ambiguous face: cut off each inside corner on its own.
      for (int i = 0; i < 4; ++i)
        if (inside(fc[i])) {
          segments.push_back({(i + 3) % 4, i});
          inside_corner.push_back(fc[i]);
        }
    }
    for (size_t s = 0; s < segments.size(); ++s) {
      int e0 = edgeBetween(fc[segments[s].first], fc[(segments[s].first + 1) % 4]);
      int e1 = edgeBetween(fc[segments[s].second], fc[(segments[s].second + 1) % 4]);
      const Vec3d p = edgeMidpoint(e0), q = edgeMidpoint(e1);
      if (dot(cross(q - p, faceNormal(f)), cornerPosition(inside_corner[s]) - p) < 0) std::swap(e0, e1);
      if (next[e0] != -1) std::abort();
      next[e0] = e1;
    }
  }
  McCase result;
  bool visited[kEdges] = {};
  for (int start = 0; start < kEdges; ++start) {
    if (next[start] == -1 || visited[start]) continue;
    std::vector<int> cycle;
    for (int e = start; !visited[e]; e = next[e]) {
      visited[e] = true;
      cycle.push_back(e);
    }
    triangulateCycle(cycle, result);
  }
  return result;
}

struct Table {
  std::array<McCase, 256> cases;
  Table() {
    for (int m = 0; m < 256; ++m) cases[m] = buildCase(m);
  }
};

}  // namespace

std::array<uint8_t, 2> mcEdgeCorners(int edge) { return edgeCorners(edge); }

const McCase& mcCase(uint8_t case_index) {
  static const Table table;
  return table.cases[case_index];
}

}  // namespace mi
