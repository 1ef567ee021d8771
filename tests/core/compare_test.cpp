// Metro-style comparison on pairs whose distances are known analytically.
#include <gtest/gtest.h>

#include <cmath>

#include "mi/mesh_compare.h"
#include "mi/parallel.h"
#include "mi/surface_sampling.h"
#include "support/test_meshes.h"

namespace mi {
namespace {

TEST(SurfaceSampling, FacePointsAreAreaWeightedAndOnTheSurface) {
  // A 1 x 1 x 4 box: the four long sides hold 16 of its 18 units of area.
  const IndexedMesh box = test::subdividedBox({0, 0, 0}, {1, 1, 4}, 3);
  const SurfaceSamples s = sampleSurface(box, 18000);
  ASSERT_EQ(s.face_points.size(), 18000u);
  EXPECT_NEAR(s.area, 18.0, 1e-9);
  size_t on_caps = 0;
  for (const Vec3d& p : s.face_points) {
    const bool on_side = p.x <= 1e-12 || p.x >= 1 - 1e-12 || p.y <= 1e-12 || p.y >= 1 - 1e-12;
    const bool on_cap = p.z <= 1e-12 || p.z >= 4 - 1e-12;
    EXPECT_TRUE(on_side || on_cap);
    on_caps += on_cap && !on_side;
  }
  EXPECT_NEAR(double(on_caps), 2000.0, 60.0);
  // Every vertex, then at least one interior point on each edge longer than the spacing.
  EXPECT_GT(s.feature_points.size(), box.positions.size());
  for (size_t v = 0; v < box.positions.size(); ++v) EXPECT_EQ(s.feature_points[v], box.positions[v]);
}

TEST(MeshCompare, ConcentricSpheresAreRadiiApart) {
  const double r = 1.0, R = 1.25;
  const IndexedMesh inner = test::icosphere({0.2, -0.1, 0.3}, r, 4);
  const IndexedMesh outer = test::icosphere({0.2, -0.1, 0.3}, R, 4);
  CompareOptions options;
  options.samples = 40000;
  options.cell_size = 0.05;
  MeshComparison c;
  ASSERT_TRUE(compareMeshes(inner, outer, options, c).isOk());
  const double d = R - r;
  for (const DistanceStats* s : {&c.a_to_b, &c.b_to_a, &c.symmetric}) {
    EXPECT_NEAR(s->mean, d, 0.01 * d);
    EXPECT_NEAR(s->rms, d, 0.01 * d);
    EXPECT_NEAR(s->max, d, 0.01 * d);
    EXPECT_LE(s->mean, s->rms);
    EXPECT_LE(s->rms, s->max);
  }
  EXPECT_EQ(c.a_to_b.face_samples, 40000u);
  EXPECT_NEAR(c.area_b / c.area_a, (R * R) / (r * r), 1e-3);
  EXPECT_NEAR(c.bbox_diagonal, 2 * R * std::sqrt(3.0), 0.01);
  ASSERT_TRUE(c.cell_diagonal.has_value());
  EXPECT_DOUBLE_EQ(*c.cell_diagonal, 0.05 * std::sqrt(3.0));
}

TEST(MeshCompare, OneSidedDistancesOfANestedBoxDiffer) {
  // A cube inside one twice its size: every point of the small cube is exactly 1 from the big
  // one, while the big cube's edges and corners lie farther from the small one.
  const IndexedMesh small = test::subdividedBox({-1, -1, -1}, {1, 1, 1}, 4);
  const IndexedMesh big = test::subdividedBox({-2, -2, -2}, {2, 2, 2}, 4);
  CompareOptions options;
  options.samples = 50000;
  MeshComparison c;
  ASSERT_TRUE(compareMeshes(small, big, options, c).isOk());
  EXPECT_NEAR(c.a_to_b.max, 1.0, 1e-9);  // every point of the small cube is within 1 of a face
  EXPECT_NEAR(c.a_to_b.mean, 1.0, 1e-9);
  EXPECT_NEAR(c.b_to_a.max, std::sqrt(3.0), 1e-9);  // big corner to small corner, a feature sample
  EXPECT_GT(c.b_to_a.mean, 1.0);
  EXPECT_EQ(c.symmetric.max, c.b_to_a.max);
}

TEST(MeshCompare, IdenticalMeshesAreAtZeroAndResultIgnoresThreads) {
  const IndexedMesh torus = test::torus({0, 0, 0}, 2.0, 0.5, 48, 24);
  const IndexedMesh shuffled = test::shuffleFaces(torus, 7);
  CompareOptions options;
  options.samples = 30000;
  MeshComparison one, all;
  {
    const ThreadLimit limit(1);
    ASSERT_TRUE(compareMeshes(torus, shuffled, options, one).isOk());
  }
  ASSERT_TRUE(compareMeshes(torus, shuffled, options, all).isOk());
  EXPECT_LE(one.symmetric.max, 1e-12);
  EXPECT_EQ(one.a_to_b.mean, all.a_to_b.mean);
  EXPECT_EQ(one.b_to_a.rms, all.b_to_a.rms);
  EXPECT_EQ(one.symmetric.max, all.symmetric.max);
}

TEST(MeshCompare, RejectsEmptyMeshesAndBadOptions) {
  const IndexedMesh sphere = test::icosphere({0, 0, 0}, 1, 1);
  MeshComparison c;
  CompareOptions few;
  few.samples = 100;
  EXPECT_EQ(compareMeshes(IndexedMesh{}, sphere, few, c).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(compareMeshes(sphere, IndexedMesh{}, few, c).code(), StatusCode::kInvalidArgument);
  CompareOptions zero;
  zero.samples = 0;
  EXPECT_EQ(compareMeshes(sphere, sphere, zero, c).code(), StatusCode::kInvalidArgument);
  CompareOptions negative;
  negative.cell_size = -1;
  EXPECT_EQ(compareMeshes(sphere, sphere, negative, c).code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace mi
