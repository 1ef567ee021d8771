// End-to-end properties of the resampler on analytic inputs generated here.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "mi/mesh_topology.h"
#include "mi/parallel.h"
#include "mi/pipeline.h"
#include "support/mesh_checks.h"
#include "support/resample_run.h"
#include "support/test_meshes.h"

namespace mi {
namespace {

using test::Resampled;
using test::resampleWith;

GridOptions cells(double n) {
  GridOptions o;
  o.sizing = GridOptions::Sizing::kCells;
  o.value = n;
  return o;
}

void expectOnInputSurface(const Resampled& run, const IndexedMesh& input) {
  const double diag = input.bounds().diagonal();
  EXPECT_LE(test::maxDistanceToSurface(run.mesh, input), 1e-6 * diag);
  EXPECT_LE(test::oneSidedHausdorff(run.mesh, input, 3), run.stats.grid.cellDiagonal());
}

TEST(Resample, SphereIsClosedGenusZeroWithConvergingVolume) {
  const double r = 1.0;
  const IndexedMesh sphere = test::icosphere({0.1, -0.2, 0.05}, r, 6);
  const double input_volume = enclosedVolume(sphere);
  double previous_error = 1e9;
  for (double n : {2e3, 2e4, 2e5}) {
    SCOPED_TRACE(n);
    const Resampled run = resampleWith(sphere, cells(n));
    test::expectWatertightManifoldOriented(run.mesh);
    const TopologyReport topo = analyzeTopology(run.mesh);
    EXPECT_EQ(topo.euler, 2);
    EXPECT_EQ(topo.components, 1u);
    EXPECT_EQ(run.stats.reconstruct.noncanonical_cells, 0u);
    const double h = run.stats.grid.cell_size;
    const double error = std::abs(enclosedVolume(run.mesh) - input_volume);
    // MI cuts corners inside each surface cell: the loss is a fraction of area * h.
    EXPECT_LE(error, 4 * std::numbers::pi * r * r * h * 0.25);
    EXPECT_LT(error, previous_error);
    previous_error = error;
    expectOnInputSurface(run, sphere);
  }
}

TEST(Resample, TorusHasEulerCharacteristicZero) {
  const IndexedMesh torus = test::torus({0.3, 0.1, -0.2}, 2.0, 0.7, 96, 48);
  for (double n : {5e3, 5e4}) {
    const Resampled run = resampleWith(torus, cells(n));
    test::expectWatertightManifoldOriented(run.mesh);
    const TopologyReport topo = analyzeTopology(run.mesh);
    EXPECT_EQ(topo.euler, 0);
    EXPECT_EQ(topo.genus, 1);
    expectOnInputSurface(run, torus);
  }
}

TEST(Resample, BoxAlignedWithGridPlanesKeepsItsVolume) {
  // Cell size 0.5 anchored at the origin: every face of the box lies in a grid plane and every
  // box vertex is a grid node.
  const IndexedMesh box = test::subdividedBox({-1, -1.5, 0}, {2, 1, 1.5}, 3);
  GridOptions o;
  o.sizing = GridOptions::Sizing::kCellSize;
  o.value = 0.5;
  o.anchor = Vec3d{0, 0, 0};
  const Resampled run = resampleWith(box, o);
  test::expectWatertightManifoldOriented(run.mesh);
  EXPECT_EQ(analyzeTopology(run.mesh).euler, 2);
  // Faces are reproduced exactly; MI chamfers only the edges where two faces on the upper
  // sides meet (the symbolic grid shift puts the nodes on upper faces outside), by half a
  // cell squared per unit length.
  const double h = 0.5;
  EXPECT_LE(enclosedVolume(run.mesh), 3.0 * 2.5 * 1.5 + 1e-9);
  EXPECT_GE(enclosedVolume(run.mesh), 3.0 * 2.5 * 1.5 - 0.5 * h * h * (3.0 + 2.5 + 1.5) - 1e-9);
  expectOnInputSurface(run, box);
}

TEST(Resample, LatticeShapesThroughNodesEdgesAndVertices) {
  GridOptions o;
  o.sizing = GridOptions::Sizing::kCellSize;
  o.value = 1;
  o.anchor = Vec3d{0, 0, 0};
  const IndexedMesh octa = test::latticeOctahedron({0, 0, 0}, 5);
  const Resampled run = resampleWith(octa, o);
  test::expectWatertightManifoldOriented(run.mesh);
  EXPECT_EQ(analyzeTopology(run.mesh).euler, 2);
  expectOnInputSurface(run, octa);

  const std::vector<std::array<int, 3>> cubes = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {2, 1, 0},
                                                 {2, 2, 0}, {1, 2, 0}, {0, 2, 0}, {0, 1, 0}};  // a ring: genus 1
  const IndexedMesh ring = test::scale(test::polycube(cubes), {2, 2, 2});
  const Resampled ring_run = resampleWith(ring, o);
  test::expectWatertightManifoldOriented(ring_run.mesh);
  EXPECT_EQ(analyzeTopology(ring_run.mesh).genus, 1);
  // At most a half-cell chamfer along every edge of the polycube (cell size 1).
  // Its feature edges: outer square 2 x 4 x 6, inner square 2 x 4 x 2, 8 vertical edges of 2.
  const double edge_length = 48 + 16 + 16;
  EXPECT_LE(enclosedVolume(ring_run.mesh), enclosedVolume(ring) + 1e-9);
  EXPECT_GE(enclosedVolume(ring_run.mesh), enclosedVolume(ring) - 0.5 * edge_length);
}

TEST(Resample, GridShiftMovesTheGridNotTheResult) {
  const IndexedMesh sphere = test::uvSphere({0, 0, 0}, 1.0, 64, 128);
  for (double s : {0.0, 0.25, 0.5, 0.9}) {
    GridOptions o = cells(1e4);
    o.shift = {s, s * 0.5, 0.3};
    const Resampled run = resampleWith(sphere, o);
    test::expectWatertightManifoldOriented(run.mesh);
    EXPECT_NEAR(run.stats.grid.origin.x, sphere.bounds().min.x - run.stats.grid.cell_size * (1 + s), 1e-12);
  }
}

TEST(Resample, SlabsAndThreadsDoNotChangeTheOutput) {
  const IndexedMesh input =
      test::merge(test::torus({0, 0, 0}, 2.0, 0.6, 64, 32), test::icosphere({0.5, 0.3, 1.1}, 0.9, 4));
  const Resampled reference = resampleWith(input, cells(3e4), 1);
  for (int slabs : {2, 7, 64}) {
    for (int threads : {1, 2}) {
      ThreadLimit limit(threads);
      const Resampled run = resampleWith(input, cells(3e4), slabs);
      EXPECT_TRUE(test::areIdenticalMeshes(run.mesh, reference.mesh)) << slabs << " slabs, " << threads << " threads";
    }
  }
}

TEST(Resample, ShuffledAndUnweldedInputGivesTheSameSurface) {
  const IndexedMesh sphere = test::icosphere({0, 0, 0}, 1.0, 4);
  const Resampled a = resampleWith(sphere, cells(1e4));
  const Resampled b = resampleWith(test::shuffleFaces(sphere, 7), cells(1e4));
  EXPECT_TRUE(test::areIdenticalMeshes(a.mesh, b.mesh));
}

TEST(Resample, SmallHandlesDisappear) {
  // A torus whose tube is much thinner than a cell vanishes; a big sphere stays.
  const IndexedMesh input = test::merge(test::icosphere({0, 0, 0}, 1.0, 4), test::torus({3, 0, 0}, 0.3, 0.02, 32, 8));
  const Resampled run = resampleWith(input, cells(2e3));
  test::expectWatertightManifoldOriented(run.mesh);
  EXPECT_EQ(analyzeTopology(run.mesh).components, 1u);
}

}  // namespace
}  // namespace mi
