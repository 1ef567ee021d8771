// Procedural test meshes, so that tests generate their inputs instead of committing them.
// Every generator returns a welded mesh (each position used once) whose triangles are oriented
// counter-clockwise seen from outside; closed ones are also manifold.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "mi/types.h"

namespace mi::test {

/// Geodesic sphere: an icosahedron whose faces are split in four `subdivisions` times, with the
/// vertices pushed onto the sphere. 20 * 4^subdivisions triangles. Precondition: subdivisions >= 0.
IndexedMesh icosphere(Vec3d center, double radius, int subdivisions);

/// Latitude-longitude sphere with a vertex at each pole (z = +-radius) and triangle fans around
/// them. Preconditions: stacks >= 2, slices >= 3.
IndexedMesh uvSphere(Vec3d center, double radius, int stacks, int slices);

/// Torus around the z axis through `center`: tube radius `r` at distance `R` from the axis,
/// nu segments around the axis and nv around the tube. Preconditions: R > r > 0, nu >= 3, nv >= 3.
IndexedMesh torus(Vec3d center, double R, double r, int nu, int nv);

/// Axis-aligned box with 8 vertices and 12 triangles. Precondition: min < max on every axis.
IndexedMesh box(Vec3d min, Vec3d max);

/// Axis-aligned box whose faces are each an n x n grid of quads split in two; the grid points are
/// interpolated with std::lerp, so the corners are exactly `min` and `max`.
/// 6 * n^2 + 2 vertices, 12 * n^2 triangles. Preconditions: min < max, n >= 1.
IndexedMesh subdividedBox(Vec3d min, Vec3d max, int n);

/// The regular octahedron with vertices at center +- radius along each axis. With an integer
/// center and radius every vertex is a lattice point, so grid lines of spacing 1 pass exactly
/// through its vertices and meet its edges at lattice points. Precondition: radius > 0.
IndexedMesh latticeOctahedron(std::array<int, 3> center, int radius);

/// The surface of a union of unit cubes, cube (i, j, k) spanning [i, i+1] x [j, j+1] x [k, k+1]:
/// every vertex is a lattice point and every face lies in a lattice plane. Duplicate cells are
/// ignored. Closed and oriented always; manifold unless two cells touch only along an edge or at
/// a corner (such places stay welded and come out non-manifold).
IndexedMesh polycube(std::span<const std::array<int, 3>> cells);

/// `mesh` moved by `offset`.
IndexedMesh translate(IndexedMesh mesh, Vec3d offset);
/// `mesh` scaled about the origin by per-axis `factors`; negative factors are allowed, but an odd
/// number of them turns the mesh inside out.
IndexedMesh scale(IndexedMesh mesh, Vec3d factors);
/// Disjoint union: b's vertices are appended after a's, b's triangles after a's.
IndexedMesh merge(const IndexedMesh& a, const IndexedMesh& b);
/// Every triangle with its winding reversed (normals point inward).
IndexedMesh flipOrientation(IndexedMesh mesh);
/// The triangles in a pseudo-random order with their corners rotated cyclically (the winding is
/// kept); positions are untouched. The same seed gives the same result on every platform.
IndexedMesh shuffleFaces(IndexedMesh mesh, uint64_t seed);

}  // namespace mi::test
