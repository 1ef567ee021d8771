#include "support/test_meshes.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <unordered_map>
#include <utility>
#include <vector>

namespace mi::test {
namespace {

using LatticePoint = std::array<int, 3>;

// Builds surfaces out of unit lattice squares, welding corners by their lattice coordinates.
class LatticeSurface {
 public:
  // Adds the unit square at `plane` on `axis` whose lower corner has coordinates (u, v) on the
  // next two axes in cyclic order, facing +axis when `faces_positive`, else -axis.
  void addSquare(int axis, bool faces_positive, int plane, int u, int v) {
    const int b = (axis + 1) % 3, c = (axis + 2) % 3;
    std::array<uint32_t, 4> corner;
    const int du[4] = {0, 1, 1, 0}, dv[4] = {0, 0, 1, 1};
    for (int k = 0; k < 4; ++k) {
      LatticePoint p;
      p[axis] = plane;
      p[b] = u + du[k];
      p[c] = v + dv[k];
      corner[k] = vertex(p);
    }
    // e_b x e_c = e_axis, so the corners run counter-clockwise seen from +axis.
    if (!faces_positive) std::swap(corner[1], corner[3]);
    triangles_.push_back({corner[0], corner[1], corner[2]});
    triangles_.push_back({corner[0], corner[2], corner[3]});
  }

  // The surface with each lattice point p placed at position(p).
  template <typename Position>
  IndexedMesh mesh(Position position) const {
    IndexedMesh out;
    out.positions.resize(ids_.size());
    for (const auto& [p, id] : ids_) out.positions[id] = position(p);
    out.triangles = triangles_;
    return out;
  }

 private:
  uint32_t vertex(const LatticePoint& p) {
    return ids_.try_emplace(p, static_cast<uint32_t>(ids_.size())).first->second;
  }

  std::map<LatticePoint, uint32_t> ids_;
  std::vector<TriangleIndices> triangles_;
};

// splitmix64 (Steele, Lea and Flood 2014): fixed arithmetic, unlike the standard distributions
// whose output differs between library implementations.
class SplitMix64 {
 public:
  explicit SplitMix64(uint64_t seed) : state_(seed) {}
  uint64_t next() {
    uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }

 private:
  uint64_t state_;
};

}  // namespace

IndexedMesh icosphere(Vec3d center, double radius, int subdivisions) {
  const double t = std::numbers::phi;
  std::vector<Vec3d> unit = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                             {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  std::vector<TriangleIndices> tris = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                       {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                       {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                       {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (Vec3d& v : unit) v = v * (1.0 / length(v));

  for (int level = 0; level < subdivisions; ++level) {
    std::unordered_map<uint64_t, uint32_t> midpoints;
    auto midpoint = [&](uint32_t a, uint32_t b) {
      const uint64_t key = (uint64_t{std::min(a, b)} << 32) | std::max(a, b);
      const auto [it, inserted] = midpoints.try_emplace(key, static_cast<uint32_t>(unit.size()));
      if (inserted) {
        const Vec3d m = unit[a] + unit[b];
        unit.push_back(m * (1.0 / length(m)));
      }
      return it->second;
    };
    std::vector<TriangleIndices> finer;
    finer.reserve(4 * tris.size());
    for (const auto& [a, b, c] : tris) {
      const uint32_t ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
      finer.push_back({a, ab, ca});
      finer.push_back({b, bc, ab});
      finer.push_back({c, ca, bc});
      finer.push_back({ab, bc, ca});
    }
    tris = std::move(finer);
  }

  IndexedMesh mesh;
  mesh.positions.reserve(unit.size());
  for (const Vec3d& u : unit) mesh.positions.push_back(center + u * radius);
  mesh.triangles = std::move(tris);
  return mesh;
}

IndexedMesh uvSphere(Vec3d center, double radius, int stacks, int slices) {
  IndexedMesh mesh;
  mesh.positions.push_back(center + Vec3d{0, 0, radius});
  for (int i = 1; i < stacks; ++i) {
    const double theta = std::numbers::pi * i / stacks;
    for (int j = 0; j < slices; ++j) {
      const double phi = 2 * std::numbers::pi * j / slices;
      mesh.positions.push_back(
          center + Vec3d{std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)} * radius);
    }
  }
  mesh.positions.push_back(center - Vec3d{0, 0, radius});

  const auto south = static_cast<uint32_t>(mesh.positions.size() - 1);
  auto ring = [&](int i, int j) { return static_cast<uint32_t>(1 + (i - 1) * slices + j % slices); };
  for (int j = 0; j < slices; ++j) {
    mesh.triangles.push_back({0, ring(1, j), ring(1, j + 1)});
    for (int i = 1; i + 1 < stacks; ++i) {
      mesh.triangles.push_back({ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)});
      mesh.triangles.push_back({ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)});
    }
    mesh.triangles.push_back({south, ring(stacks - 1, j + 1), ring(stacks - 1, j)});
  }
  return mesh;
}

IndexedMesh torus(Vec3d center, double R, double r, int nu, int nv) {
  IndexedMesh mesh;
  for (int i = 0; i < nu; ++i) {
    const double u = 2 * std::numbers::pi * i / nu;
    for (int j = 0; j < nv; ++j) {
      const double v = 2 * std::numbers::pi * j / nv;
      const double rho = R + r * std::cos(v);
      mesh.positions.push_back(center + Vec3d{rho * std::cos(u), rho * std::sin(u), r * std::sin(v)});
    }
  }
  auto at = [&](int i, int j) { return static_cast<uint32_t>((i % nu) * nv + j % nv); };
  // d/du x d/dv points away from the tube's core line.
  for (int i = 0; i < nu; ++i) {
    for (int j = 0; j < nv; ++j) {
      mesh.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      mesh.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  }
  return mesh;
}

IndexedMesh box(Vec3d min, Vec3d max) { return subdividedBox(min, max, 1); }

IndexedMesh subdividedBox(Vec3d min, Vec3d max, int n) {
  LatticeSurface surface;
  for (int axis = 0; axis < 3; ++axis) {
    for (int u = 0; u < n; ++u) {
      for (int v = 0; v < n; ++v) {
        surface.addSquare(axis, false, 0, u, v);
        surface.addSquare(axis, true, n, u, v);
      }
    }
  }
  return surface.mesh([&](const LatticePoint& p) {
    Vec3d out;
    for (int a = 0; a < 3; ++a) out[a] = std::lerp(min[a], max[a], static_cast<double>(p[a]) / n);
    return out;
  });
}

IndexedMesh latticeOctahedron(std::array<int, 3> center, int radius) {
  IndexedMesh mesh;
  // Vertex 2 * axis is center + radius * e_axis, vertex 2 * axis + 1 is center - radius * e_axis.
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign : {1, -1}) {
      Vec3d p{static_cast<double>(center[0]), static_cast<double>(center[1]), static_cast<double>(center[2])};
      p[axis] += sign * radius;
      mesh.positions.push_back(p);
    }
  }
  for (uint32_t octant = 0; octant < 8; ++octant) {
    const uint32_t x = octant & 1, y = (octant >> 1) & 1, z = (octant >> 2) & 1;
    TriangleIndices f{x, 2 + y, 4 + z};
    // (e_x, e_y, e_z) is counter-clockwise from outside; each mirrored axis reverses it.
    if ((x + y + z) % 2 == 1) std::swap(f[1], f[2]);
    mesh.triangles.push_back(f);
  }
  return mesh;
}

IndexedMesh polycube(std::span<const std::array<int, 3>> cells) {
  std::vector<LatticePoint> sorted(cells.begin(), cells.end());
  std::sort(sorted.begin(), sorted.end());
  sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
  auto filled = [&](const LatticePoint& p) { return std::binary_search(sorted.begin(), sorted.end(), p); };

  LatticeSurface surface;
  for (const LatticePoint& cell : sorted) {
    for (int axis = 0; axis < 3; ++axis) {
      const int b = (axis + 1) % 3, c = (axis + 2) % 3;
      for (int side : {-1, 1}) {
        LatticePoint neighbour = cell;
        neighbour[axis] += side;
        if (filled(neighbour)) continue;
        surface.addSquare(axis, side > 0, cell[axis] + (side > 0 ? 1 : 0), cell[b], cell[c]);
      }
    }
  }
  return surface.mesh([](const LatticePoint& p) {
    return Vec3d{static_cast<double>(p[0]), static_cast<double>(p[1]), static_cast<double>(p[2])};
  });
}

IndexedMesh translate(IndexedMesh mesh, Vec3d offset) {
  for (Vec3d& p : mesh.positions) p = p + offset;
  return mesh;
}

IndexedMesh scale(IndexedMesh mesh, Vec3d factors) {
  for (Vec3d& p : mesh.positions)
    for (int a = 0; a < 3; ++a) p[a] *= factors[a];
  return mesh;
}

IndexedMesh merge(const IndexedMesh& a, const IndexedMesh& b) {
  IndexedMesh out = a;
  const auto offset = static_cast<uint32_t>(a.positions.size());
  out.positions.insert(out.positions.end(), b.positions.begin(), b.positions.end());
  for (const TriangleIndices& f : b.triangles) out.triangles.push_back({f[0] + offset, f[1] + offset, f[2] + offset});
  return out;
}

IndexedMesh flipOrientation(IndexedMesh mesh) {
  for (TriangleIndices& f : mesh.triangles) std::swap(f[1], f[2]);
  return mesh;
}

IndexedMesh shuffleFaces(IndexedMesh mesh, uint64_t seed) {
  SplitMix64 random(seed);
  std::vector<TriangleIndices>& tris = mesh.triangles;
  for (size_t i = tris.size(); i > 1; --i) std::swap(tris[i - 1], tris[random.next() % i]);
  for (TriangleIndices& f : tris) std::rotate(f.begin(), f.begin() + random.next() % 3, f.end());
  return mesh;
}

}  // namespace mi::test
