#include "mi/surface_distance.h"

#include <gtest/gtest.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "support/mesh_checks.h"
#include "support/test_meshes.h"

namespace mi {
namespace {

void expectVecNear(Vec3d actual, Vec3d expected, double tolerance) {
  EXPECT_NEAR(actual.x, expected.x, tolerance);
  EXPECT_NEAR(actual.y, expected.y, tolerance);
  EXPECT_NEAR(actual.z, expected.z, tolerance);
}

std::vector<Vec3d> randomPoints(Aabb region, size_t count, uint32_t seed) {
  std::mt19937 random(seed);
  std::vector<Vec3d> points(count);
  for (Vec3d& p : points)
    for (int a = 0; a < 3; ++a) p[a] = std::uniform_real_distribution<double>(region.min[a], region.max[a])(random);
  return points;
}

struct RegionCase {
  const char* region;
  Vec3d query;
  Vec3d closest;
};

TEST(ClosestPointOnTriangle, EveryVoronoiRegion) {
  const Triangle tri = {Vec3d{0, 0, 0}, Vec3d{2, 0, 0}, Vec3d{0, 2, 0}};
  const RegionCase cases[] = {
      {"vertex a", {-1, -1, 1}, {0, 0, 0}},
      {"vertex b", {3, -1, 0}, {2, 0, 0}},
      {"vertex c", {-0.5, 3, 2}, {0, 2, 0}},
      {"edge ab", {1, -1, 1}, {1, 0, 0}},
      {"edge ac", {-2, 1, 0}, {0, 1, 0}},
      {"edge bc", {2, 2, 1}, {1, 1, 0}},
      {"face below", {0.5, 0.5, -3}, {0.5, 0.5, 0}},
      {"face above", {0.25, 1.5, 2}, {0.25, 1.5, 0}},
      {"on the face", {0.5, 0.75, 0}, {0.5, 0.75, 0}},
  };
  const SurfaceDistance surface(std::span<const Triangle>(&tri, 1));
  for (const RegionCase& c : cases) {
    SCOPED_TRACE(c.region);
    expectVecNear(closestPointOnTriangle(c.query, tri), c.closest, 1e-15);
    double dist = -1;
    expectVecNear(surface.closestPoint(c.query, &dist), c.closest, 1e-15);
    EXPECT_NEAR(dist, length(c.query - c.closest), 1e-15);
    EXPECT_EQ(surface.closest(c.query).triangle, 0u);
  }
}

TEST(ClosestPointOnTriangle, DegenerateTrianglesActAsSegments) {
  expectVecNear(closestPointOnTriangle({1.5, 1, 0}, {Vec3d{0, 0, 0}, Vec3d{1, 0, 0}, Vec3d{2, 0, 0}}), {1.5, 0, 0}, 0);
  expectVecNear(closestPointOnTriangle({3, 1, 0}, {Vec3d{0, 0, 0}, Vec3d{2, 0, 0}, Vec3d{1, 0, 0}}), {2, 0, 0}, 0);
  expectVecNear(closestPointOnTriangle({1, 0, 2}, {Vec3d{0, 0, 0}, Vec3d{0, 0, 0}, Vec3d{0, 0, 4}}), {0, 0, 2}, 0);
  expectVecNear(closestPointOnTriangle({1, 1, 2}, {Vec3d{1, 1, 1}, Vec3d{1, 1, 1}, Vec3d{1, 1, 1}}), {1, 1, 1}, 0);
}

TEST(SurfaceDistance, EmptySurfaceIsInfinitelyFar) {
  const SurfaceDistance surface(IndexedMesh{});
  const SurfaceHit hit = surface.closest({1, 2, 3});
  EXPECT_EQ(hit.distance, std::numeric_limits<double>::infinity());
  EXPECT_EQ(hit.point, (Vec3d{1, 2, 3}));
  EXPECT_EQ(hit.triangle, UINT32_MAX);
  EXPECT_TRUE(surface.bounds().empty());
}

TEST(SurfaceDistance, MatchesBruteForce) {
  const IndexedMesh mesh =
      test::shuffleFaces(test::merge(test::torus({0, 0, 0}, 3, 1, 40, 20), test::icosphere({0, 0, 2.5}, 0.5, 2)), 11);
  const SurfaceDistance surface(mesh);
  EXPECT_EQ(surface.triangleCount(), mesh.triangles.size());
  Aabb region = mesh.bounds();
  region.add(region.min - Vec3d{2, 2, 2});
  region.add(region.max + Vec3d{2, 2, 2});
  for (const Vec3d& p : randomPoints(region, 500, 5)) {
    double brute = std::numeric_limits<double>::infinity();
    for (size_t t = 0; t < mesh.triangles.size(); ++t)
      brute = std::min(brute, length(closestPointOnTriangle(p, mesh.triangle(t)) - p));
    const SurfaceHit hit = surface.closest(p);
    ASSERT_NEAR(hit.distance, brute, 1e-12);
    ASSERT_LT(hit.triangle, mesh.triangles.size());
    EXPECT_NEAR(length(closestPointOnTriangle(hit.point, mesh.triangle(hit.triangle)) - hit.point), 0, 1e-12);
  }
}

TEST(SurfaceDistance, SphereAgainstAnalyticDistance) {
  const Vec3d center{0.5, -2, 1};
  const IndexedMesh sphere = test::icosphere(center, 1.0, 5);
  const SurfaceDistance surface(sphere);
  // The polyhedron lies between the sphere and its faces, at most ~2e-4 inside at sub 5.
  const double tolerance = 1e-3;
  for (const Vec3d& dir : randomPoints({{-1, -1, -1}, {1, 1, 1}}, 200, 9)) {
    if (length(dir) < 1e-3) continue;
    const Vec3d unit = dir * (1.0 / length(dir));
    for (double r : {0.0, 0.25, 0.9, 1.0, 1.1, 2.0, 10.0}) {
      const double d = surface.distance(center + unit * r);
      EXPECT_NEAR(d, std::abs(r - 1.0), tolerance) << "r=" << r;
      if (r > 1) {
        EXPECT_GE(d, r - 1.0 - 1e-12);
      }
    }
  }
}

TEST(SurfaceDistance, ParallelQueriesMatchSerial) {
  const IndexedMesh mesh = test::icosphere({0, 0, 0}, 1, 4);
  const SurfaceDistance surface(mesh);
  const std::vector<Vec3d> points = randomPoints({{-2, -2, -2}, {2, 2, 2}}, 20000, 3);
  std::vector<SurfaceHit> serial(points.size()), parallel(points.size());
  for (size_t i = 0; i < points.size(); ++i) serial[i] = surface.closest(points[i]);
  tbb::parallel_for(size_t{0}, points.size(), [&](size_t i) { parallel[i] = surface.closest(points[i]); });
  for (size_t i = 0; i < points.size(); ++i) {
    ASSERT_EQ(parallel[i].distance, serial[i].distance);
    ASSERT_EQ(parallel[i].triangle, serial[i].triangle);
    ASSERT_EQ(parallel[i].point, serial[i].point);
  }
}

TEST(MeshChecks, DistanceBetweenSurfaces) {
  const IndexedMesh sphere = test::icosphere({0, 0, 0}, 1, 3);
  EXPECT_EQ(test::maxDistanceToSurface(sphere, sphere), 0.0);
  EXPECT_EQ(test::maxDistanceToSurface(IndexedMesh{}, sphere), 0.0);
  EXPECT_EQ(test::maxDistanceToSurface(sphere, IndexedMesh{}), std::numeric_limits<double>::infinity());

  // Concentric icospheres share vertex directions, and each vertex is the nearest point of the
  // other polyhedron to the matching vertex.
  const IndexedMesh larger = test::icosphere({0, 0, 0}, 1.1, 3);
  EXPECT_NEAR(test::maxDistanceToSurface(larger, sphere), 0.1, 1e-12);
  // The other way, the larger faces pass nearer than 0.1 to the smaller vertices, and the
  // interior samples of the smaller faces sit deeper than its vertices.
  const double inward_vertices = test::maxDistanceToSurface(sphere, larger);
  EXPECT_LT(inward_vertices, 0.1);
  EXPECT_GT(inward_vertices, 0.09);
  EXPECT_GT(test::oneSidedHausdorff(sphere, larger, 6), inward_vertices);

  const IndexedMesh cube = test::box({0, 0, 0}, {1, 1, 1});
  const IndexedMesh shifted = test::translate(test::subdividedBox({0, 0, 0}, {1, 1, 1}, 3), {0.1, 0, 0});
  EXPECT_NEAR(test::maxDistanceToSurface(shifted, cube), 0.1, 1e-12);
  EXPECT_NEAR(test::oneSidedHausdorff(shifted, cube, 16), 0.1, 1e-12);
  EXPECT_EQ(test::oneSidedHausdorff(shifted, cube, 0), test::maxDistanceToSurface(shifted, cube));
}

}  // namespace
}  // namespace mi
