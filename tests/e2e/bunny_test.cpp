// The Stanford bunny at the paper's three grid sizes (Rocchini et al. 2001, Table 1).
#include <gtest/gtest.h>

#include "mi/mesh_topology.h"
#include "mi/ooc/mesh_reader.h"
#include "mi/pipeline.h"
#include "support/mesh_checks.h"
#include "support/resample_run.h"
#include "support/test_env.h"

namespace mi {
namespace {

using test::resampleCells;
using test::Resampled;

// The zippered scan has holes in its base: lines through them cross the surface an odd number
// of times, and the cells they cut are non-canonical; hole closing patches them, so the
// output is closed. The patches span the holes, away from the input: distance is measured
// from the input to the output.
TEST(Bunny, ZipperedScanAtThePapersGrids) {
  MI_REQUIRE_SHARED_MESH(path, "stanford_bunny_zipper.ply");
  IndexedMesh input;
  ASSERT_TRUE(ooc::readMesh(path, input).isOk());
  const double diag = input.bounds().diagonal();
  for (double cells : {1e4, 1e5, 5e5}) {
    SCOPED_TRACE(cells);
    const Resampled r = resampleCells(input, cells, 4);
    const TopologyReport topo = analyzeTopology(r.mesh);
    EXPECT_EQ(topo.nonmanifold_edges, 0u) << test::describeTopology(topo);
    EXPECT_EQ(topo.misoriented_edges, 0u);
    EXPECT_EQ(topo.boundary_edges, 0u);
    EXPECT_GT(enclosedVolume(r.mesh), 0);
    EXPECT_LE(test::maxDistanceToSurface(r.mesh, input), 1e-6 * diag);  // closing adds no vertex
    EXPECT_LE(test::oneSidedHausdorff(input, r.mesh, 0), r.stats.grid.cellDiagonal());
    // Output size follows the grid: the paper reports 3,201 / 16,187 / 48,746 triangles.
    const double paper = cells == 1e4 ? 3201 : cells == 1e5 ? 16187 : 48746;
    EXPECT_GT(double(r.stats.reconstruct.triangles), 0.5 * paper);
    EXPECT_LT(double(r.stats.reconstruct.triangles), 2.0 * paper);
  }
}

TEST(Bunny, ClosedBunnyGivesClosedGenusZeroOutput) {
  MI_REQUIRE_SHARED_MESH(path, "npm_bunny.ply");
  IndexedMesh input;
  ASSERT_TRUE(ooc::readMesh(path, input).isOk());
  for (double cells : {1e4, 1e5}) {
    const Resampled r = resampleCells(input, cells, 4);
    EXPECT_TRUE(test::isWatertightManifoldOriented(r.mesh));
    EXPECT_EQ(analyzeTopology(r.mesh).genus, 0);
    EXPECT_EQ(r.stats.reconstruct.noncanonical_cells, 0u);
  }
}

}  // namespace
}  // namespace mi
