#include "mi/self_intersection.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "mi/parallel.h"

namespace mi {

namespace {

using Real = long double;

struct P3 {
  Real x, y, z;
};

P3 relative(const Vec3d& p, const Vec3d& o) { return {Real(p.x) - o.x, Real(p.y) - o.y, Real(p.z) - o.z}; }

int signOf(Real v) { return (v > 0) - (v < 0); }

// Sign of the volume of (a, b, c, d): positive when d is on the side of plane (a, b, c) that
// its counter-clockwise normal points to.
int orient3d(const P3& a, const P3& b, const P3& c, const P3& d) {
  const Real bx = b.x - a.x, by = b.y - a.y, bz = b.z - a.z;
  const Real cx = c.x - a.x, cy = c.y - a.y, cz = c.z - a.z;
  const Real dx = d.x - a.x, dy = d.y - a.y, dz = d.z - a.z;
  return signOf(bx * (cy * dz - cz * dy) - by * (cx * dz - cz * dx) + bz * (cx * dy - cy * dx));
}

struct P2 {
  Real u, v;
};

int orient2d(const P2& a, const P2& b, const P2& c) {
  return signOf((b.u - a.u) * (c.v - a.v) - (b.v - a.v) * (c.u - a.u));
}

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

bool coplanarIntersect(const std::array<P3, 3>& t, const std::array<P3, 3>& u) {
  // Project along the axis where the plane's normal is largest, which keeps the triangles' shape.
  const P3 e1{t[1].x - t[0].x, t[1].y - t[0].y, t[1].z - t[0].z};
  const P3 e2{t[2].x - t[0].x, t[2].y - t[0].y, t[2].z - t[0].z};
  const Real nx = std::fabs(e1.y * e2.z - e1.z * e2.y), ny = std::fabs(e1.z * e2.x - e1.x * e2.z),
             nz = std::fabs(e1.x * e2.y - e1.y * e2.x);
  auto project = [&](const P3& p) -> P2 {
    if (nx >= ny && nx >= nz) return {p.y, p.z};
    if (ny >= nz) return {p.z, p.x};
    return {p.x, p.y};
  };
  std::array<P2, 3> a, b;
  for (int i = 0; i < 3; ++i) {
    a[i] = project(t[i]);
    b[i] = project(u[i]);
  }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (segmentsMeet(a[i], a[(i + 1) % 3], b[j], b[(j + 1) % 3])) return true;
  return insideTriangle(a, b[0]) || insideTriangle(b, a[0]);
}

// Whether segment (a, b) meets triangle t, for a segment not lying in t's plane.
bool segmentPiercesTriangle(const P3& a, const P3& b, const std::array<P3, 3>& t) {
  const int sa = orient3d(t[0], t[1], t[2], a), sb = orient3d(t[0], t[1], t[2], b);
  if (sa == sb) return false;  // same side, or both in the plane (left to the other tests)
  const int s0 = orient3d(a, b, t[0], t[1]), s1 = orient3d(a, b, t[1], t[2]), s2 = orient3d(a, b, t[2], t[0]);
  return !((s0 < 0 || s1 < 0 || s2 < 0) && (s0 > 0 || s1 > 0 || s2 > 0));
}

}  // namespace

bool trianglesIntersect(const Triangle& t, const Triangle& u) {
  const Vec3d o = t[0];
  const std::array<P3, 3> a{relative(t[0], o), relative(t[1], o), relative(t[2], o)};
  const std::array<P3, 3> b{relative(u[0], o), relative(u[1], o), relative(u[2], o)};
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

SelfIntersectionReport findSelfIntersections(const IndexedMesh& mesh, size_t max_listed) {
  SelfIntersectionReport report;
  const size_t n = mesh.triangles.size();
  if (n < 2) return report;
  std::vector<Aabb> boxes(n);
  Aabb all;
  for (size_t t = 0; t < n; ++t) {
    for (const Vec3d& p : mesh.triangle(t)) boxes[t].add(p);
    all.add(boxes[t]);
  }

  // About one cell per triangle; a flat box counts each extent as at least 1/1000 of the longest.
  const Vec3d extent = all.extent();
  const double longest = std::max({extent.x, extent.y, extent.z, 1e-300});
  double volume = 1;
  for (int a = 0; a < 3; ++a) volume *= std::max(extent[a], longest * 1e-3);
  const double h = std::cbrt(volume / double(n));
  constexpr int32_t kMaxCellsPerAxis = 512;
  std::array<int32_t, 3> dims;
  for (int a = 0; a < 3; ++a) dims[a] = std::clamp(int32_t(std::ceil(extent[a] / h)), 1, kMaxCellsPerAxis);
  auto cellOf = [&](const Vec3d& p, int a) {
    const double c = extent[a] > 0 ? (p[a] - all.min[a]) / extent[a] * dims[a] : 0;
    return std::clamp(int32_t(c), 0, dims[a] - 1);
  };
  auto cellIndex = [&](int32_t x, int32_t y, int32_t z) { return (size_t(z) * dims[1] + y) * dims[0] + x; };

  const size_t cells = size_t(dims[0]) * dims[1] * dims[2];
  std::vector<uint32_t> offsets(cells + 1, 0);
  auto forCells = [&](size_t t, auto&& f) {
    const Aabb& b = boxes[t];
    for (int32_t z = cellOf(b.min, 2); z <= cellOf(b.max, 2); ++z)
      for (int32_t y = cellOf(b.min, 1); y <= cellOf(b.max, 1); ++y)
        for (int32_t x = cellOf(b.min, 0); x <= cellOf(b.max, 0); ++x) f(cellIndex(x, y, z));
  };
  for (size_t t = 0; t < n; ++t) forCells(t, [&](size_t c) { ++offsets[c + 1]; });
  for (size_t c = 0; c < cells; ++c) offsets[c + 1] += offsets[c];
  std::vector<uint32_t> members(offsets[cells]);
  {
    std::vector<uint32_t> cursor(offsets.begin(), offsets.end() - 1);
    for (size_t t = 0; t < n; ++t) forCells(t, [&](size_t c) { members[cursor[c]++] = uint32_t(t); });
  }

  auto shareVertex = [&](uint32_t i, uint32_t j) {
    for (uint32_t a : mesh.triangles[i])
      for (uint32_t b : mesh.triangles[j])
        if (a == b || mesh.positions[a] == mesh.positions[b]) return true;
    return false;
  };
  auto overlap = [](const Aabb& a, const Aabb& b) {
    for (int k = 0; k < 3; ++k)
      if (a.max[k] < b.min[k] || b.max[k] < a.min[k]) return false;
    return true;
  };

  PerThread<std::vector<std::pair<uint32_t, uint32_t>>> found;
  forEachRange(0, cells, 64, [&](size_t lo, size_t hi) {
    auto& out = found.local();
    for (size_t c = lo; c < hi; ++c)
      for (uint32_t p = offsets[c]; p < offsets[c + 1]; ++p)
        for (uint32_t q = p + 1; q < offsets[c + 1]; ++q) {
          const uint32_t i = std::min(members[p], members[q]), j = std::max(members[p], members[q]);
          if (!overlap(boxes[i], boxes[j])) continue;
          // Test each pair once: in the cell holding the lowest corner of the boxes' overlap.
          Vec3d corner;
          for (int k = 0; k < 3; ++k) corner[k] = std::max(boxes[i].min[k], boxes[j].min[k]);
          if (cellIndex(cellOf(corner, 0), cellOf(corner, 1), cellOf(corner, 2)) != c) continue;
          if (shareVertex(i, j)) continue;
          if (trianglesIntersect(mesh.triangle(i), mesh.triangle(j))) out.emplace_back(i, j);
        }
  });
  std::vector<std::pair<uint32_t, uint32_t>> pairs;
  for (const auto& part : found) pairs.insert(pairs.end(), part.begin(), part.end());
  std::sort(pairs.begin(), pairs.end());
  report.pairs = pairs.size();
  std::vector<uint32_t> involved;
  for (const auto& [i, j] : pairs) {
    involved.push_back(i);
    involved.push_back(j);
  }
  std::sort(involved.begin(), involved.end());
  report.triangles = uint64_t(std::unique(involved.begin(), involved.end()) - involved.begin());
  pairs.resize(std::min(pairs.size(), max_listed));
  report.listed = std::move(pairs);
  return report;
}

}  // namespace mi
