// LOD pyramids: every level of the one-pass pyramid equals a separate run on that level's grid.
#include "mi/lod.h"

#include <gtest/gtest.h>

#include <vector>

#include "mi/mesh_topology.h"
#include "mi/pipeline.h"
#include "support/mesh_checks.h"
#include "support/test_meshes.h"

namespace mi {
namespace {

TEST(Lod, CoarsenInterceptHalvesExactly) {
  // Fine edge 5, fraction 1/4: position 5.25 fine cells = 2.625 coarse cells.
  const Intercept fine = makeIntercept(5, kInterceptFracOne / 4, true);
  const Intercept c1 = coarsenIntercept(fine, 1);
  EXPECT_EQ(interceptEdge(c1), 2u);
  EXPECT_EQ(interceptFrac(c1), kInterceptFracOne / 2 + kInterceptFracOne / 8);
  EXPECT_TRUE(isEntering(c1));
  EXPECT_EQ(coarsenIntercept(fine, 0), fine);
  EXPECT_EQ(coarsenIntercept(coarsenIntercept(fine, 1), 1), coarsenIntercept(fine, 2));
  // On node 4 from below stays on coarse node 2 from below, not on the next edge.
  const Intercept top = makeIntercept(3, kInterceptFracOne, false);
  EXPECT_EQ(coarsenIntercept(top, 1), makeIntercept(1, kInterceptFracOne, false));
  EXPECT_EQ(coarsenIntercept(top, 2), makeIntercept(0, kInterceptFracOne, false));
}

TEST(Lod, OutputPathInsertsSuffixBeforeExtension) {
  EXPECT_EQ(lodOutputPath("out.ply", 0), "out.ply");
  EXPECT_EQ(lodOutputPath("out.ply", 2), "out_lod2.ply");
  EXPECT_EQ(lodOutputPath("dir.v1/out", 1), "dir.v1/out_lod1");
  EXPECT_EQ(lodOutputPath("dir/.hidden", 1), "dir/.hidden_lod1");
}

TEST(Lod, CoarseGridSnapsToTheSameIntegers) {
  const IndexedMesh mesh = test::torus({0.3, 0.1, -0.2}, 2.0, 0.7, 24, 12);
  GridOptions options;
  options.value = 3e4;
  options.shift = {0.3, 0.6, 0.1};
  GridSpec fine;
  ASSERT_TRUE(makeGrid(mesh.bounds(), options, fine).isOk());
  for (int level = 1; level < 4; ++level) {
    const GridSpec coarse = coarsenGrid(fine, level);
    EXPECT_EQ(coarse.origin, fine.origin);
    EXPECT_EQ(coarse.frac_bits, fine.frac_bits + level);
    for (int a = 0; a < 3; ++a) EXPECT_GE(int64_t(coarse.cells(a)) << level, fine.cells(a));
    for (const Vec3d& p : mesh.positions) {
      const GridPoint f = fine.snap(p), c = coarse.snap(p);
      EXPECT_EQ(f.c, c.c);
    }
  }
}

IndexedMesh torusAndSphere() {
  return test::merge(test::torus({0.3, 0.1, -0.2}, 2.0, 0.7, 64, 32), test::icosphere({0.2, 0.1, 2.4}, 0.9, 4));
}

IndexedMesh separateRun(const IndexedMesh& mesh, const GridSpec& grid, int slabs) {
  const IndexedMeshView view(mesh);
  const SlabPlan plan(grid, slabs);
  MemorySlabStore store(plan.slabCount());
  MemoryMeshSink sink;
  ResampleStats stats;
  const Status status = resample(view, grid, plan, store, sink, stats);
  EXPECT_TRUE(status.isOk()) << status.toString();
  return std::move(sink.mesh);
}

TEST(Lod, EveryLevelEqualsASeparateRunOnItsGrid) {
  const IndexedMesh mesh = torusAndSphere();
  const IndexedMeshView view(mesh);
  constexpr int kLevels = 3;
  const std::vector<Vec3d> shifts = {{0, 0, 0}, {0.5, 0.25, 0.75}, {0.13, 0.71, 0.37}};
  for (const Vec3d& shift : shifts) {
    for (int slabs : {1, 5}) {
      SCOPED_TRACE(::testing::Message() << "shift " << shift.x << "," << shift.y << "," << shift.z << ", " << slabs
                                        << " slabs");
      GridOptions options;
      options.value = 6e4;
      options.shift = shift;
      MemoryMeshSink sinks[kLevels];
      MeshSink* sink_ptrs[kLevels] = {&sinks[0], &sinks[1], &sinks[2]};
      PyramidStats stats;
      const Status status = resamplePyramidInMemory(view, options, slabs, sink_ptrs, stats);
      ASSERT_TRUE(status.isOk()) << status.toString();
      ASSERT_EQ(stats.levels.size(), size_t(kLevels));
      const GridSpec fine = stats.levels[0].grid;
      for (int level = 0; level < kLevels; ++level) {
        SCOPED_TRACE(level);
        const IndexedMesh& lod = sinks[level].mesh;
        EXPECT_TRUE(test::areIdenticalMeshes(lod, separateRun(mesh, coarsenGrid(fine, level), slabs)));
        EXPECT_TRUE(test::isWatertightManifoldOriented(lod));
        EXPECT_TRUE(test::isFreeOfSelfIntersections(lod));
        EXPECT_EQ(analyzeTopology(lod).components, 2u);
        EXPECT_EQ(stats.levels[level].reconstruct.triangles, lod.triangles.size());
      }
      // Level 0 is also the plain run with the same options.
      MemoryMeshSink plain;
      ResampleStats plain_stats;
      ASSERT_TRUE(resampleInMemory(view, options, slabs, plain, plain_stats).isOk());
      EXPECT_TRUE(test::areIdenticalMeshes(sinks[0].mesh, plain.mesh));
      EXPECT_EQ(stats.levels[0].intercepts_kept, plain_stats.intercepts_kept);
      // Each level has about a quarter of the faces of the one above.
      for (int level = 1; level < kLevels; ++level) {
        const double ratio =
            double(sinks[level].mesh.triangles.size()) / double(sinks[level - 1].mesh.triangles.size());
        EXPECT_GT(ratio, 0.15);
        EXPECT_LT(ratio, 0.35);
      }
    }
  }
}

TEST(Lod, DefectiveInputLevelsEqualSeparateRunsToo) {
  // Overlapping closed parts (winding 2 inside the overlap, handled by the inside rule) and a
  // sphere with holes (unbalanced lines, left to hole closing): every level must still follow
  // the separate run's sealing.
  IndexedMesh holed = test::icosphere({0.1, 0.2, -2.3}, 0.9, 4);
  for (size_t t = 0; t < holed.triangles.size(); t += 97) holed.triangles[t] = holed.triangles.back();
  holed.triangles.resize(holed.triangles.size() - 3);
  const IndexedMesh mesh = test::merge(test::merge(torusAndSphere(), test::icosphere({2.0, 0.1, -0.1}, 0.9, 4)), holed);
  const IndexedMeshView view(mesh);
  constexpr int kLevels = 3;
  for (int slabs : {1, 4}) {
    SCOPED_TRACE(slabs);
    GridOptions options;
    options.value = 8e4;
    options.shift = {0.21, 0.42, 0.63};
    MemoryMeshSink sinks[kLevels];
    MeshSink* sink_ptrs[kLevels] = {&sinks[0], &sinks[1], &sinks[2]};
    PyramidStats stats;
    ASSERT_TRUE(resamplePyramidInMemory(view, options, slabs, sink_ptrs, stats).isOk());
    for (int level = 0; level < kLevels; ++level) {
      SCOPED_TRACE(level);
      EXPECT_TRUE(test::areIdenticalMeshes(sinks[level].mesh,
                                           separateRun(mesh, coarsenGrid(stats.levels[0].grid, level), slabs)));
    }
  }
}

TEST(Lod, RejectsTooManyLevels) {
  const IndexedMesh mesh = test::icosphere({0, 0, 0}, 1, 2);
  const IndexedMeshView view(mesh);
  std::vector<MemoryMeshSink> sinks(kMaxLodLevels + 1);
  std::vector<MeshSink*> ptrs;
  for (auto& s : sinks) ptrs.push_back(&s);
  PyramidStats stats;
  const Status status = resamplePyramidInMemory(view, GridOptions{}, 1, ptrs, stats);
  EXPECT_EQ(status.code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace mi
