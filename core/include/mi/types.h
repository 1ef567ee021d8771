// Basic geometric value types shared by every stage of mimesh.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "mi/vertex_attributes.h"

namespace mi {

struct Vec3d {
  double x = 0, y = 0, z = 0;

  constexpr double operator[](int axis) const { return axis == 0 ? x : axis == 1 ? y : z; }
  constexpr double& operator[](int axis) { return axis == 0 ? x : axis == 1 ? y : z; }

  friend constexpr Vec3d operator+(Vec3d a, Vec3d b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
  friend constexpr Vec3d operator-(Vec3d a, Vec3d b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
  friend constexpr Vec3d operator*(Vec3d a, double s) { return {a.x * s, a.y * s, a.z * s}; }
  friend constexpr Vec3d operator*(double s, Vec3d a) { return a * s; }
  friend constexpr bool operator==(Vec3d a, Vec3d b) = default;
};

constexpr double dot(Vec3d a, Vec3d b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
constexpr Vec3d cross(Vec3d a, Vec3d b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double length(Vec3d a) { return std::sqrt(dot(a, a)); }

/// Axis-aligned bounding box; empty() until a point is added.
struct Aabb {
  Vec3d min{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
            std::numeric_limits<double>::infinity()};
  Vec3d max{-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
            -std::numeric_limits<double>::infinity()};

  bool empty() const { return !(min.x <= max.x && min.y <= max.y && min.z <= max.z); }
  void add(Vec3d p) {
    min = {p.x < min.x ? p.x : min.x, p.y < min.y ? p.y : min.y, p.z < min.z ? p.z : min.z};
    max = {p.x > max.x ? p.x : max.x, p.y > max.y ? p.y : max.y, p.z > max.z ? p.z : max.z};
  }
  void add(const Aabb& b) {
    if (b.empty()) return;
    add(b.min);
    add(b.max);
  }
  Vec3d extent() const { return max - min; }
  double diagonal() const { return empty() ? 0.0 : length(extent()); }
};

using Triangle = std::array<Vec3d, 3>;
using TriangleIndices = std::array<uint32_t, 3>;

/// A triangle mesh held in RAM: shared vertex positions and triangles indexing them, and
/// optionally per-vertex attributes (empty, or one packed value per position).
struct IndexedMesh {
  std::vector<Vec3d> positions;
  std::vector<TriangleIndices> triangles;
  VertexAttributes attributes;

  Triangle triangle(size_t t) const {
    const TriangleIndices& f = triangles[t];
    return {positions[f[0]], positions[f[1]], positions[f[2]]};
  }
  Aabb bounds() const;  ///< bounds of the vertices referenced by triangles
};

}  // namespace mi
