#include "mi/triangle_intersection.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "mi/exact_predicates.h"

namespace mi {

namespace {

struct P2 {
  double u, v;
};

int orient2d(const P2& a, const P2& b, const P2& c) { return mi::orient2d(a.u, a.v, b.u, b.v, c.u, c.v); }

bool onSegment(const P2& a, const P2& b, const P2& p) {
  return std::min(a.u, b.u) <= p.u && p.u <= std::max(a.u, b.u) && std::min(a.v, b.v) <= p.v &&
         p.v <= std::max(a.v, b.v);
}

bool segmentsMeet(const P2& a, const P2& b, const P2& c, const P2& d) {
  const int o1 = orient2d(a, b, c), o2 = orient2d(a, b, d), o3 = orient2d(c, d, a), o4 = orient2d(c, d, b);
  if (o1 != o2 && o3 != o4 && o1 * o2 <= 0 && o3 * o4 <= 0 && (o1 | o2 | o3 | o4) != 0) return true;
  return (o1 == 0 && onSegment(a, b, c)) || (o2 == 0 && onSegment(a, b, d)) || (o3 == 0 && onSegment(c, d, a)) ||
         (o4 == 0 && onSegment(c, d, b));
}

bool insideTriangle(const std::array<P2, 3>& t, const P2& p) {
  const int a = orient2d(t[0], t[1], p), b = orient2d(t[1], t[2], p), c = orient2d(t[2], t[0], p);
  return !((a < 0 || b < 0 || c < 0) && (a > 0 || b > 0 || c > 0));
}

// An axis along which t's plane projects without collapsing t (checked exactly), the one of
// t's largest normal component first: the projection keeps every incidence in the plane.
int projectionAxis(const Triangle& t) {
  const Vec3d n = cross(t[1] - t[0], t[2] - t[0]);
  int order[3] = {0, 1, 2};
  std::sort(order, order + 3, [&](int a, int b) { return std::fabs(n[a]) > std::fabs(n[b]); });
  for (int axis : order) {
    const int i = (axis + 1) % 3, j = (axis + 2) % 3;
    if (mi::orient2d(t[0][i], t[0][j], t[1][i], t[1][j], t[2][i], t[2][j]) != 0) return axis;
  }
  return order[0];
}

P2 projected(const Vec3d& p, int drop) { return {p[(drop + 1) % 3], p[(drop + 2) % 3]}; }

bool coplanarIntersect(const Triangle& t, const Triangle& u) {
  const int drop = projectionAxis(t);
  std::array<P2, 3> a, b;
  for (int i = 0; i < 3; ++i) {
    a[i] = projected(t[i], drop);
    b[i] = projected(u[i], drop);
  }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (segmentsMeet(a[i], a[(i + 1) % 3], b[j], b[(j + 1) % 3])) return true;
  return insideTriangle(a, b[0]) || insideTriangle(b, a[0]);
}

// Whether segment (a, b) meets triangle t, for a segment not lying in t's plane.
bool segmentPiercesTriangle(const Vec3d& a, const Vec3d& b, const Triangle& t) {
  const int sa = orient3d(t[0], t[1], t[2], a), sb = orient3d(t[0], t[1], t[2], b);
  if (sa == sb) return false;  // same side, or both in the plane (left to the other tests)
  const int s0 = orient3d(a, b, t[0], t[1]), s1 = orient3d(a, b, t[1], t[2]), s2 = orient3d(a, b, t[2], t[0]);
  return !((s0 < 0 || s1 < 0 || s2 < 0) && (s0 > 0 || s1 > 0 || s2 > 0));
}

// Whether the closed segment (p, q) meets the closed triangle t, in its plane or not.
bool segmentMeetsTriangle(const Vec3d& p, const Vec3d& q, const Triangle& t) {
  if (orient3d(t[0], t[1], t[2], p) != 0 || orient3d(t[0], t[1], t[2], q) != 0) return segmentPiercesTriangle(p, q, t);
  const int drop = projectionAxis(t);
  const std::array<P2, 3> a{projected(t[0], drop), projected(t[1], drop), projected(t[2], drop)};
  const P2 p2 = projected(p, drop), q2 = projected(q, drop);
  for (int i = 0; i < 3; ++i)
    if (segmentsMeet(a[i], a[(i + 1) % 3], p2, q2)) return true;
  return insideTriangle(a, p2);
}

}  // namespace

bool trianglesIntersect(const Triangle& a, const Triangle& b) {
  int side[3];
  for (int i = 0; i < 3; ++i) side[i] = orient3d(a[0], a[1], a[2], b[i]);
  if (side[0] == side[1] && side[1] == side[2]) {
    if (side[0] != 0) return false;
    return coplanarIntersect(a, b);
  }
  for (int i = 0; i < 3; ++i) side[i] = orient3d(b[0], b[1], b[2], a[i]);
  if (side[0] == side[1] && side[1] == side[2] && side[0] != 0) return false;
  // Two non-coplanar triangles meet in a segment whose ends lie on edges of one or the other.
  for (int i = 0; i < 3; ++i) {
    if (segmentPiercesTriangle(a[i], a[(i + 1) % 3], b)) return true;
    if (segmentPiercesTriangle(b[i], b[(i + 1) % 3], a)) return true;
  }
  // An edge lying in the other's plane needs no test of its own: where the pair meets, an edge
  // of the other triangle crosses it, or a neighbouring edge leaves the plane from a point inside.
  return false;
}

bool adjacentTrianglesIntersect(const Triangle& t, const Triangle& u, const std::array<int, 3>& shared) {
  int count = 0, first = -1, second = -1;
  for (int i = 0; i < 3; ++i) {
    if (shared[i] < 0) continue;
    (count++ == 0 ? first : second) = i;
  }
  if (count >= 3) return true;  // one face twice
  if (count == 2) {
    if (shared[first] == shared[second]) return false;  // t is degenerate: two corners at one point
    // The edge (a, b) is shared; c and d are the other corners. Apart from the edge, triangles in
    // two planes meet only on the planes' common line, which is the edge's: a fold needs c and d
    // in one plane with the edge and on one side of it.
    const Vec3d &a = t[first], &b = t[second], &c = t[3 - first - second];
    const Vec3d& d = u[3 - shared[first] - shared[second]];
    if (orient3d(a, b, c, d) != 0) return false;
    const int drop = projectionAxis(t);
    const P2 a2 = projected(a, drop), b2 = projected(b, drop);
    return orient2d(a2, b2, projected(c, drop)) * orient2d(a2, b2, projected(d, drop)) > 0;
  }
  // One shared corner v: the common part of the two triangles, if it is more than v, runs from v
  // to a point on the edge of one of them opposite v, which then meets the other triangle.
  const int v = first, w = shared[first];
  return segmentMeetsTriangle(t[(v + 1) % 3], t[(v + 2) % 3], u) ||
         segmentMeetsTriangle(u[(w + 1) % 3], u[(w + 2) % 3], t);
}

}  // namespace mi
