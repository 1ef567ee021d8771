// The default grid chosen from the input (grid_sizing.h).
#include "mi/grid_sizing.h"

#include <gtest/gtest.h>

#include <cmath>

#include "mi/pipeline.h"
#include "support/test_meshes.h"

namespace mi {
namespace {

double exactArea(const IndexedMesh& mesh) {
  double sum = 0;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Triangle tri = mesh.triangle(t);
    sum += 0.5 * length(cross(tri[1] - tri[0], tri[2] - tri[0]));
  }
  return sum;
}

TEST(GridSizing, DefaultRuleIsAQuarterWithinFloorAndCeiling) {
  EXPECT_EQ(defaultOutputTriangles(12), 12u);             // fewer than the floor: the input's count
  EXPECT_EQ(defaultOutputTriangles(4000), 2000u);         // a quarter would be under the floor
  EXPECT_EQ(defaultOutputTriangles(400000), 100000u);     // a quarter
  EXPECT_EQ(defaultOutputTriangles(90000000), 1000000u);  // the ceiling
}

TEST(GridSizing, SampledAreaMatchesTheSurface) {
  // Small meshes are sampled whole; large ones in 64 runs, within a percent on a sphere.
  for (int level : {3, 7}) {
    const IndexedMesh sphere = test::icosphere({0, 0, 0}, 2.0, level);
    const double estimate = estimateSurfaceArea(IndexedMeshView(sphere));
    EXPECT_NEAR(estimate, exactArea(sphere), 0.01 * exactArea(sphere)) << "level " << level;
  }
}

TEST(GridSizing, FromInputGivesAboutTheAimedTriangles) {
  const IndexedMesh sphere = test::icosphere({0, 0, 0}, 1.0, 6);  // 81,920 triangles
  GridOptions options;
  options.sizing = GridOptions::Sizing::kFromInput;
  GridSpec grid;
  GridOptions used;
  ASSERT_TRUE(scanGrid(IndexedMeshView(sphere), options, grid, nullptr, &used).isOk());
  EXPECT_EQ(used.sizing, GridOptions::Sizing::kCellSize);
  EXPECT_EQ(used.output_triangles, 20480u);
  MemoryMeshSink sink;
  ResampleStats stats;
  ASSERT_TRUE(resampleInMemory(IndexedMeshView(sphere), options, 1, sink, stats).isOk());
  EXPECT_EQ(stats.aimed_output_triangles, 20480u);
  EXPECT_NEAR(double(sink.mesh.triangles.size()), 20480.0, 0.2 * 20480);
}

TEST(GridSizing, TinyInputsKeepAMinimumResolution) {
  const IndexedMesh sphere = test::icosphere({0, 0, 0}, 1.0, 0);  // 20 triangles
  GridOptions options;
  options.sizing = GridOptions::Sizing::kFromInput;
  GridSpec grid;
  ASSERT_TRUE(scanGrid(IndexedMeshView(sphere), options, grid).isOk());
  // 16 cells over the longest side, plus the padding on either side.
  EXPECT_GE(grid.cells(0), kMinResolutionFromInput);
}

TEST(GridSizing, UnresolvedSizingIsRefusedByMakeGrid) {
  Aabb box;
  box.add(Vec3d{0, 0, 0});
  box.add(Vec3d{1, 1, 1});
  GridOptions options;
  options.sizing = GridOptions::Sizing::kFromInput;
  GridSpec grid;
  EXPECT_EQ(makeGrid(box, options, grid).code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace mi
