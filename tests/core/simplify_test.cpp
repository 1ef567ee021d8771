// The simplifier after MI keeps the topology of MI's output and reaches the target face count.
#include "mi/simplify.h"

#include <gtest/gtest.h>

#include <cmath>

#include "mi/mesh_compare.h"
#include "mi/mesh_topology.h"
#include "mi/pipeline.h"
#include "support/mesh_checks.h"
#include "support/test_meshes.h"

namespace mi {
namespace {

IndexedMesh resampled(const IndexedMesh& input, double cells, GridSpec* grid = nullptr) {
  const IndexedMeshView view(input);
  GridOptions options;
  options.value = cells;
  MemoryMeshSink sink;
  ResampleStats stats;
  EXPECT_TRUE(resampleInMemory(view, options, 1, sink, stats).isOk());
  if (grid) *grid = stats.grid;
  return std::move(sink.mesh);
}

TEST(Simplify, MiOutputStaysClosedManifoldNearTheTarget) {
  const IndexedMesh input = test::merge(test::torus({0, 0, 0}, 2.0, 0.7, 96, 48), test::icosphere({0, 0, 2.5}, 0.8, 5));
  GridSpec grid;
  const IndexedMesh mi = resampled(input, 2e5, &grid);
  const TopologyReport before = analyzeTopology(mi);
  ASSERT_TRUE(before.closed && before.manifold && before.oriented);
  for (uint64_t target : {uint64_t(mi.triangles.size() / 4), uint64_t(2000)}) {
    SCOPED_TRACE(target);
    IndexedMesh out;
    SimplifyReport report;
    ASSERT_TRUE(simplifyMesh(mi, target, out, report).isOk());
    EXPECT_FALSE(report.kept_input);
    EXPECT_TRUE(test::isWatertightManifoldOriented(out));
    const TopologyReport after = analyzeTopology(out);
    EXPECT_EQ(after.euler, before.euler);
    EXPECT_EQ(after.components, before.components);
    EXPECT_EQ(report.output_triangles, out.triangles.size());
    EXPECT_LE(double(out.triangles.size()), 1.1 * double(target));
    EXPECT_GE(double(out.triangles.size()), 0.9 * double(target));
    // Kept vertices stay on MI's output, and the surface stays close to the input.
    EXPECT_LE(test::maxDistanceToSurface(out, mi), 1e-12);
    CompareOptions options;
    options.samples = 20000;
    MeshComparison c;
    ASSERT_TRUE(compareMeshes(out, input, options, c).isOk());
    EXPECT_LT(c.symmetric.max, 0.05 * c.bbox_diagonal);
  }
}

TEST(Simplify, IsDeterministicAndLeavesSmallEnoughMeshesAlone) {
  const IndexedMesh mi = resampled(test::icosphere({0, 0, 0}, 1, 4), 3e4);
  IndexedMesh a, b, same;
  SimplifyReport ra, rb, rs;
  ASSERT_TRUE(simplifyMesh(mi, 500, a, ra).isOk());
  ASSERT_TRUE(simplifyMesh(mi, 500, b, rb).isOk());
  EXPECT_TRUE(test::areIdenticalMeshes(a, b));
  ASSERT_TRUE(simplifyMesh(mi, mi.triangles.size() + 10, same, rs).isOk());
  EXPECT_TRUE(test::areIdenticalMeshes(same, mi));
  EXPECT_EQ(rs.attempts, 0);
  EXPECT_EQ(simplifyMesh(mi, 0, same, rs).code(), StatusCode::kInvalidArgument);
}

TEST(Simplify, OpenMeshKeepsItsBorder) {
  // A box without its top face: the hole's outline must survive.
  IndexedMesh open = test::subdividedBox({0, 0, 0}, {1, 1, 1}, 8);
  std::erase_if(open.triangles, [&](const TriangleIndices& t) {
    return open.positions[t[0]].z == 1 && open.positions[t[1]].z == 1 && open.positions[t[2]].z == 1;
  });
  const TopologyReport before = analyzeTopology(open);
  ASSERT_GT(before.boundary_edges, 0u);
  IndexedMesh out;
  SimplifyReport report;
  ASSERT_TRUE(simplifyMesh(open, 100, out, report).isOk());
  const TopologyReport after = analyzeTopology(out);
  EXPECT_EQ(after.boundary_loops, 1u);
  EXPECT_LE(after.boundary_edges, before.boundary_edges);
  EXPECT_TRUE(after.manifold);
  EXPECT_LT(out.triangles.size(), open.triangles.size());
}

}  // namespace
}  // namespace mi
