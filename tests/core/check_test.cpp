// Self-intersection detection: exact on lattice configurations, none on clean closed meshes.
#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "mi/self_intersection.h"
#include "mi/triangle_intersection.h"
#include "support/test_meshes.h"

namespace mi {
namespace {

TEST(TrianglesIntersect, DecidesPiercingTouchingAndSeparatedPairs) {
  const Triangle floor = {Vec3d{0, 0, 0}, Vec3d{4, 0, 0}, Vec3d{0, 4, 0}};
  // Through the interior.
  EXPECT_TRUE(trianglesIntersect(floor, {Vec3d{1, 1, -1}, Vec3d{1, 1, 1}, Vec3d{2, 1, 1}}));
  // Above, parallel.
  EXPECT_FALSE(trianglesIntersect(floor, {Vec3d{0, 0, 1}, Vec3d{4, 0, 1}, Vec3d{0, 4, 1}}));
  // Crossing the plane outside the triangle (beyond the hypotenuse x + y = 4).
  EXPECT_FALSE(trianglesIntersect(floor, {Vec3d{3, 3, -1}, Vec3d{3, 3, 1}, Vec3d{4, 3, 1}}));
  // Standing on the floor with one edge lying in its plane, inside it.
  EXPECT_TRUE(trianglesIntersect(floor, {Vec3d{1, 1, 0}, Vec3d{2, 1, 0}, Vec3d{1, 1, 3}}));
  // A vertex touching the interior from above.
  EXPECT_TRUE(trianglesIntersect(floor, {Vec3d{1, 1, 0}, Vec3d{1, 2, 2}, Vec3d{2, 1, 2}}));
  // Coplanar: overlapping, touching at an edge point, and apart.
  EXPECT_TRUE(trianglesIntersect(floor, {Vec3d{1, 1, 0}, Vec3d{5, 1, 0}, Vec3d{1, 5, 0}}));
  EXPECT_TRUE(trianglesIntersect(floor, {Vec3d{2, 2, 0}, Vec3d{5, 5, 0}, Vec3d{2, 5, 0}}));
  EXPECT_FALSE(trianglesIntersect(floor, {Vec3d{3, 3, 0}, Vec3d{6, 3, 0}, Vec3d{3, 6, 0}}));
  // Coplanar, one inside the other.
  EXPECT_TRUE(trianglesIntersect(floor, {Vec3d{1, 1, 0}, Vec3d{1.5, 1, 0}, Vec3d{1, 1.5, 0}}));
}

// Touching exactly and missing by one ulp, on a tilted plane whose coefficients are not
// representable: the floating-point evaluation alone cannot tell these apart.
TEST(TrianglesIntersect, IsExactForTouchingAndNearlyTouchingPairs) {
  const double d = 0.1;
  const Triangle slope = {Vec3d{d, 0, 0}, Vec3d{0, d, 0}, Vec3d{0, 0, d}};  // x + y + z = d
  auto standingOn = [](Vec3d p) { return Triangle{p, p + Vec3d{0.01, 0.02, 0.03}, p + Vec3d{0.03, 0.01, 0.02}}; };
  const Vec3d on{d / 4, d / 4, d / 2};  // exactly on the plane, inside the triangle
  EXPECT_TRUE(trianglesIntersect(slope, standingOn(on)));
  EXPECT_FALSE(trianglesIntersect(slope, standingOn({d / 4, d / 4, std::nextafter(d / 2, 1.0)})));
  // On the edge from (d, 0, 0) to (0, d, 0), and one ulp beyond it, in the plane z = 0.
  const Vec3d edge_point{d / 2, d / 2, 0};
  EXPECT_TRUE(
      trianglesIntersect(slope, {edge_point, edge_point + Vec3d{0.05, 0, -0.01}, edge_point + Vec3d{0, 0.05, -0.02}}));
  const Vec3d beyond{d / 2, std::nextafter(d / 2, 1.0), 0};
  EXPECT_FALSE(trianglesIntersect(slope, {beyond, beyond + Vec3d{0.05, 0, -0.01}, beyond + Vec3d{0, 0.05, -0.02}}));
  // Far from the origin (large coordinates, small triangles): a shared edge line, touching.
  const Vec3d o{1e6 + 0.1, -3e5 + 0.7, 2e5 + 0.3};
  const Triangle a = {o, o + Vec3d{0.5, 0, 0}, o + Vec3d{0, 0.5, 0.25}};
  EXPECT_TRUE(trianglesIntersect(a, {o + Vec3d{0.25, 0, 0}, o + Vec3d{0.25, -0.5, 0}, o + Vec3d{0.25, 0, -0.5}}));
  // The same, one ulp of y below a's edge.
  const Vec3d below{o.x + 0.25, std::nextafter(o.y, -1e9), o.z};
  EXPECT_FALSE(trianglesIntersect(a, {below, below + Vec3d{0, -0.5, 0}, below + Vec3d{0, -0.5, -0.5}}));
}

// CGAL's rule for neighbours: a face twice, a fold across the shared edge and a crossing
// around a shared vertex intersect; flat, bent and apart neighbours do not.
TEST(AdjacentTrianglesIntersect, DecidesFoldsCrossingsAndPlainNeighbours) {
  const Vec3d a{0, 0, 0}, b{4, 0, 0}, c{0, 4, 0};
  const Triangle t{a, b, c};
  EXPECT_TRUE(adjacentTrianglesIntersect(t, {c, a, b}, {1, 2, 0}));  // the same face
  // Across edge a-b: c's side in the plane is a fold, the other side is a flat neighbour, out of
  // the plane a bent one.
  EXPECT_TRUE(adjacentTrianglesIntersect(t, {b, a, Vec3d{1, 1, 0}}, {1, 0, -1}));
  EXPECT_FALSE(adjacentTrianglesIntersect(t, {b, a, Vec3d{1, -3, 0}}, {1, 0, -1}));
  EXPECT_FALSE(adjacentTrianglesIntersect(t, {b, a, Vec3d{1, 1, 1}}, {1, 0, -1}));
  // Around vertex a: a fan neighbour, one that crosses t through its interior, one whose
  // opposite edge lies across t in its plane, one apart.
  EXPECT_FALSE(adjacentTrianglesIntersect(t, {a, c, Vec3d{-3, 1, 0}}, {0, -1, 1}));
  EXPECT_TRUE(adjacentTrianglesIntersect(t, {a, Vec3d{1, 1, -1}, Vec3d{1, 1, 1}}, {0, -1, -1}));
  EXPECT_TRUE(adjacentTrianglesIntersect(t, {a, Vec3d{5, 1, 0}, Vec3d{1, 5, 0}}, {0, -1, -1}));
  EXPECT_FALSE(adjacentTrianglesIntersect(t, {a, Vec3d{-1, -1, 1}, Vec3d{-2, 0, 1}}, {0, -1, -1}));
}

// A closed mesh with one face given twice (a doubled, zero-volume "pillow" beside it) is found
// by the strict check, which used to skip every pair sharing a vertex.
TEST(SelfIntersections, FaceGivenTwiceIsFound) {
  IndexedMesh mesh = test::icosphere({0, 0, 0}, 1, 2);
  EXPECT_EQ(findSelfIntersections(mesh, VertexSharing::kIndex).pairs, 0u);
  const uint32_t base = uint32_t(mesh.positions.size());
  mesh.positions.insert(mesh.positions.end(), {Vec3d{3, 0, 0}, Vec3d{4, 0, 0}, Vec3d{3, 1, 0}});
  mesh.triangles.push_back({base, base + 1, base + 2});
  mesh.triangles.push_back({base, base + 2, base + 1});
  EXPECT_EQ(findSelfIntersections(mesh, VertexSharing::kIndex).pairs, 1u);
  EXPECT_EQ(findSelfIntersections(mesh, VertexSharing::kIndexOrPosition).pairs, 1u);
}

TEST(SelfIntersections, StrictRuleCountsDistinctVerticesAtOnePosition) {
  // Two triangles meeting at a point through two vertices with one position: apart under the
  // position rule (they share that vertex), touching under the index rule (CGAL's).
  IndexedMesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 0}, {-1, 0, 0.5}, {0, -1, 0.5}};
  mesh.triangles = {{0, 1, 2}, {3, 4, 5}};
  EXPECT_EQ(findSelfIntersections(mesh).pairs, 0u);
  const SelfIntersectionReport strict = findSelfIntersections(mesh, VertexSharing::kIndex);
  EXPECT_EQ(strict.pairs, 1u);
  EXPECT_EQ(strict.coincident_vertices, 2u);
  // Welded, it touches only through the shared index.
  mesh.triangles[1] = {0, 4, 5};
  const SelfIntersectionReport welded = findSelfIntersections(mesh, VertexSharing::kIndex);
  EXPECT_EQ(welded.pairs, 0u);
  EXPECT_EQ(welded.coincident_vertices, 0u);  // vertex 3 is not used
}

TEST(SelfIntersections, FindsPairsAmongTrianglesOfVerySpreadSizes) {
  // Many small triangles and one large one crossing them: the large triangle sits on a coarse
  // level of the grid hierarchy and must still meet every small one it crosses.
  IndexedMesh mesh;
  for (int k = 0; k < 200; ++k) {
    const double x = 0.05 * k;
    const uint32_t base = uint32_t(mesh.positions.size());
    mesh.positions.insert(mesh.positions.end(), {Vec3d{x, -0.01, -0.01}, Vec3d{x, 0.01, -0.01}, Vec3d{x, 0, 0.01}});
    mesh.triangles.push_back({base, base + 1, base + 2});
  }
  const uint32_t n = uint32_t(mesh.positions.size());
  mesh.positions.insert(mesh.positions.end(), {Vec3d{-1, 0, 0}, Vec3d{20, -0.001, 0}, Vec3d{20, 0.001, 0}});
  mesh.triangles.push_back({n, n + 1, n + 2});
  const SelfIntersectionReport r = findSelfIntersections(mesh);
  EXPECT_EQ(r.pairs, 200u);
  EXPECT_EQ(r.triangles, 201u);
}

TEST(SelfIntersections, CleanClosedMeshesHaveNone) {
  for (const IndexedMesh& mesh : {test::icosphere({0, 0, 0}, 1, 4), test::torus({0, 0, 0}, 2, 0.3, 64, 16),
                                  test::subdividedBox({0, 0, 0}, {1, 2, 3}, 5)}) {
    const SelfIntersectionReport r = findSelfIntersections(mesh);
    EXPECT_EQ(r.pairs, 0u);
    EXPECT_TRUE(r.listed.empty());
  }
  // Two cubes meeting along an edge share the welded edge: touching there is not an intersection.
  const std::array<std::array<int, 3>, 2> cells = {{{0, 0, 0}, {1, 1, 0}}};
  EXPECT_EQ(findSelfIntersections(test::polycube(cells)).pairs, 0u);
}

TEST(SelfIntersections, OverlappingBoxesIntersectOnlyAcrossBoxes) {
  const IndexedMesh a = test::box({0, 0, 0}, {2, 2, 2});
  const IndexedMesh b = test::box({1, 1, 1}, {3, 3, 3});
  const IndexedMesh both = test::merge(a, b);
  const SelfIntersectionReport r = findSelfIntersections(both);
  EXPECT_GT(r.pairs, 0u);
  ASSERT_EQ(r.listed.size(), r.pairs);
  const uint32_t first_of_b = uint32_t(a.triangles.size());
  for (const auto& [i, j] : r.listed) {
    EXPECT_LT(i, j);
    EXPECT_LT(i, first_of_b);
    EXPECT_GE(j, first_of_b);
  }
  // Each box has three faces cut by the other (the faces through the shared corner region): the
  // triangles involved come from those six faces only.
  EXPECT_LE(r.triangles, 12u);
  // Apart, nothing.
  EXPECT_EQ(findSelfIntersections(test::merge(a, test::translate(b, {2.5, 0, 0}))).pairs, 0u);
}

TEST(SelfIntersections, CountsEachPairOnceAndListsAtMostTheLimit) {
  // A fan of thin triangles all pierced by one long needle triangle.
  IndexedMesh mesh;
  for (int k = 0; k < 20; ++k) {
    const double z = 0.1 * k;
    const uint32_t base = uint32_t(mesh.positions.size());
    mesh.positions.insert(mesh.positions.end(), {Vec3d{-1, -1, z}, Vec3d{1, -1, z}, Vec3d{0, 1, z}});
    mesh.triangles.push_back({base, base + 1, base + 2});
  }
  const uint32_t n = uint32_t(mesh.positions.size());
  mesh.positions.insert(mesh.positions.end(), {Vec3d{0, 0, -1}, Vec3d{0.01, 0, 3}, Vec3d{-0.01, 0, 3}});
  mesh.triangles.push_back({n, n + 1, n + 2});
  const SelfIntersectionReport r = findSelfIntersections(mesh, VertexSharing::kIndexOrPosition, 5);
  EXPECT_EQ(r.pairs, 20u);
  EXPECT_EQ(r.triangles, 21u);
  EXPECT_EQ(r.listed.size(), 5u);
  EXPECT_EQ(r.listed.front(), std::make_pair(0u, 20u));
}

}  // namespace
}  // namespace mi
