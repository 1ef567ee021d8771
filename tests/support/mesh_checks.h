// Shared gtest checkers for meshes: topology, identity, and distances between surfaces.
#pragma once

#include <gtest/gtest.h>

#include <ostream>
#include <string>
#include <vector>

#include "mi/mesh_topology.h"
#include "mi/types.h"

namespace mi {
/// Lets gtest print a TopologyReport in EXPECT_EQ failures (found by argument-dependent lookup).
void PrintTo(const TopologyReport& report, std::ostream* os);
}  // namespace mi

namespace mi::test {

/// One line with every count of `report`, for failure messages.
std::string describeTopology(const TopologyReport& report);

/// Success when `mesh` is closed, manifold, consistently oriented, free of degenerate triangles
/// and encloses a positive volume (so it faces outward); else a failure listing the counts.
/// Use as EXPECT_TRUE(isWatertightManifoldOriented(mesh)) to report the caller's line.
::testing::AssertionResult isWatertightManifoldOriented(const IndexedMesh& mesh);
/// EXPECT_TRUE(isWatertightManifoldOriented(mesh)); wrap in SCOPED_TRACE to locate the caller.
void expectWatertightManifoldOriented(const IndexedMesh& mesh);

/// Success when no two triangles of `mesh` meet without sharing a vertex, by either rule of
/// findSelfIntersections (index or position; index only), and no two vertices used by triangles
/// share a position; else a failure giving the three counts and the first pair.
::testing::AssertionResult isFreeOfSelfIntersections(const IndexedMesh& mesh);
/// Success when both meshes have bit-identical positions, identical triangles, in the same
/// order, and identical vertex attributes; else a failure naming the first difference.
::testing::AssertionResult areIdenticalMeshes(const IndexedMesh& actual, const IndexedMesh& expected);
/// EXPECT_TRUE(areIdenticalMeshes(actual, expected)).
void expectIdenticalMeshes(const IndexedMesh& actual, const IndexedMesh& expected);

/// Largest distance from a vertex of `from` referenced by a triangle to the surface of `to`:
/// 0 when `from` has no triangles, +infinity when `to` has none. Runs on TBB; the result does
/// not depend on the thread count.
double maxDistanceToSurface(const IndexedMesh& from, const IndexedMesh& to);

/// One-sided Hausdorff distance from `from` to `to`, estimated as the largest distance to `to`
/// over the referenced vertices of `from` and `samples_per_triangle` points inside each of its
/// triangles. The interior points follow the same fixed low-discrepancy pattern in every
/// triangle, so the result is deterministic. Precondition: samples_per_triangle >= 0.
double oneSidedHausdorff(const IndexedMesh& from, const IndexedMesh& to, int samples_per_triangle);

/// How far an output vertex may sit from its intercept on a grid of cell `cell_size`: the node
/// clearance (intercept.h), or near a node the next float off the node's (reconstruct.cpp), for
/// the coordinates of `mesh`.
double nodeClearanceBound(double cell_size, const IndexedMesh& mesh);

/// Signed enclosed volume of every connected component (faces joined through shared
/// vertices), for checking that each faces outward; components of zero volume are left out.
std::vector<double> componentVolumes(const IndexedMesh& mesh);

}  // namespace mi::test
