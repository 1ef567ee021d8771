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

bool coplanarIntersect(const Triangle& t, const Triangle& u) {
  // Project along an axis on which t's plane has a nonzero normal component (checked exactly),
  // the largest one first: the projection then keeps every incidence in the plane.
  const Vec3d n = cross(t[1] - t[0], t[2] - t[0]);
  int order[3] = {0, 1, 2};
  std::sort(order, order + 3, [&](int a, int b) { return std::fabs(n[a]) > std::fabs(n[b]); });
  int drop = order[0];
  for (int axis : order) {
    const int i = (axis + 1) % 3, j = (axis + 2) % 3;
    if (mi::orient2d(t[0][i], t[0][j], t[1][i], t[1][j], t[2][i], t[2][j]) != 0) {
      drop = axis;
      break;
    }
  }
  const int ui = (drop + 1) % 3, vi = (drop + 2) % 3;
  std::array<P2, 3> a, b;
  for (int i = 0; i < 3; ++i) {
    a[i] = {t[i][ui], t[i][vi]};
    b[i] = {u[i][ui], u[i][vi]};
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

}  // namespace mi
