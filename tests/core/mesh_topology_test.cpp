#include "mi/mesh_topology.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "support/mesh_checks.h"
#include "support/test_meshes.h"

namespace mi {
namespace {

using test::describeTopology;

// Positions for hand-built index meshes; topology never reads them.
IndexedMesh indexMesh(uint32_t vertex_count, std::vector<TriangleIndices> triangles) {
  IndexedMesh mesh;
  for (uint32_t v = 0; v < vertex_count; ++v) mesh.positions.push_back({double(v), double(v * v % 7), double(v % 3)});
  mesh.triangles = std::move(triangles);
  return mesh;
}

IndexedMesh withoutTriangles(IndexedMesh mesh, std::vector<size_t> drop) {
  std::sort(drop.rbegin(), drop.rend());
  for (size_t t : drop) mesh.triangles.erase(mesh.triangles.begin() + static_cast<ptrdiff_t>(t));
  return mesh;
}

size_t sharedVertices(const TriangleIndices& a, const TriangleIndices& b) {
  size_t shared = 0;
  for (uint32_t u : a)
    for (uint32_t w : b) shared += u == w;
  return shared;
}

// The first triangle after `t` sharing exactly `shared` vertices with triangle `t`.
size_t findNeighbour(const IndexedMesh& mesh, size_t t, size_t shared) {
  for (size_t s = t + 1; s < mesh.triangles.size(); ++s)
    if (sharedVertices(mesh.triangles[t], mesh.triangles[s]) == shared) return s;
  ADD_FAILURE() << "no triangle shares " << shared << " vertices with triangle " << t;
  return t;
}

void expectClosedOrientedGenus(const IndexedMesh& mesh, uint64_t components, int64_t euler, int64_t genus) {
  const TopologyReport r = analyzeTopology(mesh);
  SCOPED_TRACE(describeTopology(r));
  EXPECT_TRUE(r.closed);
  EXPECT_TRUE(r.manifold);
  EXPECT_TRUE(r.oriented);
  EXPECT_EQ(r.components, components);
  EXPECT_EQ(r.euler, euler);
  EXPECT_EQ(r.genus, genus);
  EXPECT_EQ(r.boundary_loops, 0u);
}

TEST(MeshTopology, EmptyMeshIsTriviallyClosed) {
  const TopologyReport r = analyzeTopology(IndexedMesh{});
  EXPECT_EQ(r, (TopologyReport{.closed = true, .manifold = true, .oriented = true, .genus = 0}));
}

TEST(MeshTopology, IcosphereCounts) {
  const TopologyReport r = analyzeTopology(test::icosphere({1, 2, 3}, 2.0, 2));
  EXPECT_EQ(r.vertices, 162u);
  EXPECT_EQ(r.edges, 480u);
  EXPECT_EQ(r.triangles, 320u);
  expectClosedOrientedGenus(test::icosphere({1, 2, 3}, 2.0, 2), 1, 2, 0);
}

TEST(MeshTopology, UvSphereWithPoles) {
  const IndexedMesh mesh = test::uvSphere({0, 0, 0}, 1.0, 8, 12);
  const TopologyReport r = analyzeTopology(mesh);
  EXPECT_EQ(r.vertices, 86u);
  EXPECT_EQ(r.triangles, 168u);
  expectClosedOrientedGenus(mesh, 1, 2, 0);
}

TEST(MeshTopology, TorusHasGenusOne) {
  const IndexedMesh mesh = test::torus({0, 0, 0}, 3.0, 1.0, 24, 12);
  const TopologyReport r = analyzeTopology(mesh);
  EXPECT_EQ(r.vertices, 288u);
  EXPECT_EQ(r.edges, 864u);
  expectClosedOrientedGenus(mesh, 1, 0, 1);
}

TEST(MeshTopology, ComponentsAddUp) {
  const IndexedMesh spheres = test::merge(test::icosphere({0, 0, 0}, 1, 1), test::icosphere({5, 0, 0}, 1, 2));
  expectClosedOrientedGenus(spheres, 2, 4, 0);
  const IndexedMesh tori = test::merge(test::torus({0, 0, 0}, 3, 1, 12, 8), test::torus({0, 0, 9}, 3, 1, 16, 6));
  expectClosedOrientedGenus(test::merge(spheres, tori), 4, 4, 2);
}

TEST(MeshTopology, GeneratorsAreWatertight) {
  for (int n : {1, 2, 5}) {
    const IndexedMesh mesh = test::subdividedBox({-1, 0, 2}, {3, 1, 2.5}, n);
    EXPECT_EQ(mesh.positions.size(), size_t(6 * n * n + 2));
    EXPECT_EQ(mesh.triangles.size(), size_t(12 * n * n));
    SCOPED_TRACE(n);
    test::expectWatertightManifoldOriented(mesh);
  }
  EXPECT_TRUE(test::isWatertightManifoldOriented(test::box({0, 0, 0}, {1, 1, 1})));
  EXPECT_TRUE(test::isWatertightManifoldOriented(test::icosphere({0, 0, 0}, 1, 3)));
  EXPECT_TRUE(test::isWatertightManifoldOriented(test::uvSphere({0, 0, 0}, 1, 2, 3)));
  EXPECT_TRUE(test::isWatertightManifoldOriented(test::torus({0, 0, 0}, 2, 0.5, 3, 3)));
  EXPECT_TRUE(test::isWatertightManifoldOriented(test::latticeOctahedron({1, -2, 3}, 2)));
  EXPECT_FALSE(test::isWatertightManifoldOriented(test::flipOrientation(test::icosphere({0, 0, 0}, 1, 1))));
}

TEST(MeshTopology, LatticeShapesSitOnIntegers) {
  const std::vector<std::array<int, 3>> ring = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {2, 1, 0},
                                                {2, 2, 0}, {1, 2, 0}, {0, 2, 0}, {0, 1, 0}};
  for (const IndexedMesh& mesh : {test::latticeOctahedron({0, 0, 0}, 3), test::polycube(ring)})
    for (const Vec3d& p : mesh.positions)
      for (int a = 0; a < 3; ++a) EXPECT_EQ(p[a], std::round(p[a]));
  expectClosedOrientedGenus(test::latticeOctahedron({0, 0, 0}, 3), 1, 2, 0);
  expectClosedOrientedGenus(test::polycube(ring), 1, 0, 1);
  const std::vector<std::array<int, 3>> ell = {{0, 0, 0}, {1, 0, 0}, {1, 0, 0}, {1, 1, 0}, {1, 1, 1}};
  expectClosedOrientedGenus(test::polycube(ell), 1, 2, 0);
  EXPECT_EQ(analyzeTopology(test::polycube(ell)).triangles, 2u * 18u);
}

TEST(MeshTopology, OpenBoxHasOneLoop) {
  IndexedMesh open = test::box({0, 0, 0}, {1, 1, 1});
  open.triangles.resize(10);
  EXPECT_EQ(analyzeTopology(open), (TopologyReport{.vertices = 8,
                                                   .triangles = 10,
                                                   .edges = 17,
                                                   .boundary_edges = 4,
                                                   .components = 1,
                                                   .boundary_loops = 1,
                                                   .euler = 1,
                                                   .manifold = true,
                                                   .oriented = true}));
}

TEST(MeshTopology, SeparateHolesAreSeparateLoops) {
  const IndexedMesh sphere = test::icosphere({0, 0, 0}, 1, 1);
  const IndexedMesh open = withoutTriangles(sphere, {0, findNeighbour(sphere, 0, 0)});
  const TopologyReport r = analyzeTopology(open);
  SCOPED_TRACE(describeTopology(r));
  EXPECT_EQ(r.boundary_edges, 6u);
  EXPECT_EQ(r.boundary_loops, 2u);
  EXPECT_EQ(r.euler, 0);
  EXPECT_TRUE(r.manifold);
}

TEST(MeshTopology, SingleTriangle) {
  const TopologyReport r = analyzeTopology(indexMesh(3, {{0, 1, 2}}));
  EXPECT_EQ(r, (TopologyReport{.vertices = 3,
                               .triangles = 1,
                               .edges = 3,
                               .boundary_edges = 3,
                               .components = 1,
                               .boundary_loops = 1,
                               .euler = 1,
                               .manifold = true,
                               .oriented = true}));
}

TEST(MeshTopology, FlippedFacesAreCountedExactly) {
  const IndexedMesh sphere = test::icosphere({0, 0, 0}, 1, 2);
  IndexedMesh one = sphere;
  std::swap(one.triangles[0][1], one.triangles[0][2]);
  TopologyReport r = analyzeTopology(one);
  EXPECT_EQ(r.misoriented_edges, 3u);
  EXPECT_FALSE(r.oriented);
  EXPECT_TRUE(r.closed);
  EXPECT_TRUE(r.manifold);
  EXPECT_EQ(r.genus, -1);

  // Flipping two neighbours together leaves their shared edge consistent.
  IndexedMesh two = one;
  const size_t neighbour = findNeighbour(sphere, 0, 2);
  std::swap(two.triangles[neighbour][1], two.triangles[neighbour][2]);
  EXPECT_EQ(analyzeTopology(two).misoriented_edges, 4u);

  r = analyzeTopology(test::flipOrientation(sphere));
  EXPECT_TRUE(r.oriented);
  EXPECT_EQ(r.genus, 0);
}

TEST(MeshTopology, ThreeFacesOnAnEdge) {
  // The three faces form one fan at either end of the shared edge, so one boundary chain.
  EXPECT_EQ(analyzeTopology(indexMesh(5, {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}})), (TopologyReport{.vertices = 5,
                                                                                              .triangles = 3,
                                                                                              .edges = 7,
                                                                                              .boundary_edges = 6,
                                                                                              .nonmanifold_edges = 1,
                                                                                              .components = 1,
                                                                                              .boundary_loops = 1,
                                                                                              .euler = 1,
                                                                                              .oriented = true}));
}

TEST(MeshTopology, CubesTouchingAlongAnEdge) {
  const std::vector<std::array<int, 3>> cells = {{0, 0, 0}, {1, 1, 0}};
  EXPECT_EQ(analyzeTopology(test::polycube(cells)), (TopologyReport{.vertices = 14,
                                                                    .triangles = 24,
                                                                    .edges = 35,
                                                                    .nonmanifold_edges = 1,
                                                                    .components = 1,
                                                                    .euler = 3,
                                                                    .oriented = true}));
}

TEST(MeshTopology, BowTieVertex) {
  EXPECT_EQ(analyzeTopology(indexMesh(5, {{0, 1, 2}, {0, 3, 4}})), (TopologyReport{.vertices = 5,
                                                                                   .triangles = 2,
                                                                                   .edges = 6,
                                                                                   .boundary_edges = 6,
                                                                                   .nonmanifold_vertices = 1,
                                                                                   .components = 1,
                                                                                   .boundary_loops = 2,
                                                                                   .euler = 1,
                                                                                   .oriented = true}));
}

TEST(MeshTopology, FanSplitInTwoAtItsCentre) {
  std::vector<TriangleIndices> fan;
  for (uint32_t i = 1; i <= 6; ++i) fan.push_back({0, i, i % 6 + 1});
  EXPECT_EQ(analyzeTopology(indexMesh(7, fan)), (TopologyReport{.vertices = 7,
                                                                .triangles = 6,
                                                                .edges = 12,
                                                                .boundary_edges = 6,
                                                                .components = 1,
                                                                .boundary_loops = 1,
                                                                .euler = 1,
                                                                .manifold = true,
                                                                .oriented = true}));
  EXPECT_EQ(analyzeTopology(withoutTriangles(indexMesh(7, fan), {0, 3})), (TopologyReport{.vertices = 7,
                                                                                          .triangles = 4,
                                                                                          .edges = 10,
                                                                                          .boundary_edges = 8,
                                                                                          .nonmanifold_vertices = 1,
                                                                                          .components = 1,
                                                                                          .boundary_loops = 2,
                                                                                          .euler = 1,
                                                                                          .oriented = true}));
}

TEST(MeshTopology, CubesTouchingAtACorner) {
  const std::vector<std::array<int, 3>> cells = {{0, 0, 0}, {1, 1, 1}};
  EXPECT_EQ(analyzeTopology(test::polycube(cells)), (TopologyReport{.vertices = 15,
                                                                    .triangles = 24,
                                                                    .edges = 36,
                                                                    .nonmanifold_vertices = 1,
                                                                    .components = 1,
                                                                    .euler = 3,
                                                                    .closed = true,
                                                                    .oriented = true}));
}

TEST(MeshTopology, DegenerateTrianglesAreSetAside) {
  IndexedMesh mesh = test::box({0, 0, 0}, {1, 1, 1});
  mesh.triangles.push_back({0, 0, 1});
  mesh.triangles.push_back({2, 2, 2});
  const TopologyReport r = analyzeTopology(mesh);
  EXPECT_EQ(r.triangles, 14u);
  EXPECT_EQ(r.degenerate_triangles, 2u);
  EXPECT_EQ(r.euler, 2);
  EXPECT_TRUE(r.closed);
  EXPECT_FALSE(test::isWatertightManifoldOriented(mesh));
}

TEST(MeshTopology, ReportIgnoresFaceOrder) {
  const IndexedMesh meshes[] = {
      test::merge(test::torus({0, 0, 0}, 3, 1, 20, 10), test::icosphere({9, 0, 0}, 1, 2)),
      indexMesh(5, {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}, {0, 3, 4}}),
      withoutTriangles(test::uvSphere({0, 0, 0}, 1, 6, 7), {0, 3, 17}),
  };
  for (const IndexedMesh& mesh : meshes) {
    const TopologyReport expected = analyzeTopology(mesh);
    for (uint64_t seed : {1, 2, 3}) {
      const IndexedMesh shuffled = test::shuffleFaces(mesh, seed);
      EXPECT_FALSE(test::areIdenticalMeshes(shuffled, mesh));
      test::expectIdenticalMeshes(shuffled, test::shuffleFaces(mesh, seed));
      EXPECT_EQ(analyzeTopology(shuffled), expected) << describeTopology(expected);
    }
  }
}

TEST(MeshVolume, BoxIsExact) {
  const IndexedMesh mesh = test::box({1, 2, 3}, {4, 6, 8});
  EXPECT_DOUBLE_EQ(enclosedVolume(mesh), 60.0);
  EXPECT_DOUBLE_EQ(surfaceArea(mesh), 94.0);
  EXPECT_NEAR(enclosedVolume(test::subdividedBox({1, 2, 3}, {4, 6, 8}, 7)), 60.0, 1e-12);
  EXPECT_DOUBLE_EQ(enclosedVolume(test::flipOrientation(mesh)), -60.0);
  EXPECT_DOUBLE_EQ(enclosedVolume(test::scale(mesh, {2, 3, 0.5})), 180.0);
  EXPECT_DOUBLE_EQ(enclosedVolume(test::latticeOctahedron({4, 5, 6}, 3)), 36.0);
  const std::vector<std::array<int, 3>> cells = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {5, 5, 5}};
  EXPECT_DOUBLE_EQ(enclosedVolume(test::polycube(cells)), 4.0);
}

TEST(MeshVolume, FarFromTheOriginKeepsPrecision) {
  const IndexedMesh far = test::translate(test::subdividedBox({0, 0, 0}, {1, 2, 3}, 3), {1e8, -3e8, 7e7});
  EXPECT_NEAR(enclosedVolume(far), 6.0, 1e-6);
}

TEST(MeshVolume, SphereAndTorusApproachAnalyticValues) {
  const double radius = 2.0;
  const IndexedMesh sphere = test::icosphere({1, -1, 0.5}, radius, 5);
  const double ball = 4.0 / 3.0 * std::numbers::pi * radius * radius * radius;
  // An inscribed polyhedron falls short of the sphere by O(h^2).
  EXPECT_LT(enclosedVolume(sphere), ball);
  EXPECT_NEAR(enclosedVolume(sphere), ball, 1e-3 * ball);
  EXPECT_NEAR(surfaceArea(sphere), 4 * std::numbers::pi * radius * radius,
              1e-3 * 4 * std::numbers::pi * radius * radius);
  const IndexedMesh uv = test::uvSphere({0, 0, 0}, radius, 90, 180);
  EXPECT_NEAR(enclosedVolume(uv), ball, 1e-3 * ball);

  const double R = 3.0, r = 0.75;
  const double solid_torus = 2 * std::numbers::pi * std::numbers::pi * R * r * r;
  EXPECT_NEAR(enclosedVolume(test::torus({0, 0, 0}, R, r, 256, 128)), solid_torus, 1e-3 * solid_torus);
}

}  // namespace
}  // namespace mi
