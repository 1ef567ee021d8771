// Resampled outputs are free of self-intersections where MI is most tempted to make them: faces
// lying in grid planes (intercepts on nodes), walls thinner than a cell (two sheets in one cell),
// and shapes through nodes, edges and vertices of the grid. Checked by both rules of `mimesh
// check --self-intersections` (index or position, and the strict index-only one).
#include <gtest/gtest.h>

#include "support/mesh_checks.h"
#include "support/resample_run.h"
#include "support/test_meshes.h"

namespace mi {
namespace {

using test::Resampled;

GridOptions unitCellsAtOrigin() {
  GridOptions o;
  o.sizing = GridOptions::Sizing::kCellSize;
  o.value = 1;
  o.anchor = Vec3d{0, 0, 0};
  return o;
}

void expectSoundOnInput(const Resampled& run, const IndexedMesh& input) {
  test::expectWatertightManifoldOriented(run.mesh);
  EXPECT_TRUE(test::isFreeOfSelfIntersections(run.mesh));
  EXPECT_LE(test::maxDistanceToSurface(run.mesh, input), 1e-6 * input.bounds().diagonal());
}

TEST(SelfIntersectionFree, BoxWithFacesInGridPlanes) {
  // Every face in a grid plane, every box vertex on a node: each face intercept lies on a node,
  // where the lines of the three families meet.
  for (int n : {1, 4}) {
    SCOPED_TRACE(n);
    const IndexedMesh box = test::subdividedBox({2, 1, 3}, {9, 6, 7}, n);
    expectSoundOnInput(test::resampleWith(box, unitCellsAtOrigin()), box);
  }
}

TEST(SelfIntersectionFree, LatticeShapesThroughNodes) {
  const IndexedMesh octa = test::latticeOctahedron({0, 0, 0}, 4);
  expectSoundOnInput(test::resampleWith(octa, unitCellsAtOrigin()), octa);
  const std::vector<std::array<int, 3>> cubes = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {2, 1, 0},
                                                 {2, 2, 0}, {1, 2, 0}, {0, 2, 0}, {0, 1, 1}};
  const IndexedMesh steps = test::scale(test::polycube(cubes), {2, 2, 2});
  expectSoundOnInput(test::resampleWith(steps, unitCellsAtOrigin()), steps);
}

// A plate `thickness` cells thick, sheared so that its two faces cross cells obliquely, at a
// sub-cell offset: many cells hold both sheets.
IndexedMesh thinWall(double thickness, double offset) {
  IndexedMesh wall = test::subdividedBox({0.5, 0.5, 0}, {9.5, 8.5, thickness}, 6);
  for (Vec3d& p : wall.positions) p.z += 2 + offset + 0.31 * p.x + 0.17 * p.y;
  return wall;
}

TEST(SelfIntersectionFree, WallsThinnerThanACell) {
  for (double thickness : {0.15, 0.5, 0.9})
    for (double offset : {0.0, 0.25, 0.5, 0.999}) {
      SCOPED_TRACE(::testing::Message() << "thickness " << thickness << " offset " << offset);
      const IndexedMesh wall = thinWall(thickness, offset);
      const Resampled run = test::resampleWith(wall, unitCellsAtOrigin());
      if (run.mesh.triangles.empty()) continue;  // no line crossed both sheets between nodes
      expectSoundOnInput(run, wall);
    }
  // An axis-aligned wall with one face in a grid plane and the other inside the cell layer.
  const IndexedMesh flat = test::subdividedBox({1, 1, 3}, {8, 7, 3.4}, 3);
  const Resampled flat_run = test::resampleWith(flat, unitCellsAtOrigin());
  if (!flat_run.mesh.triangles.empty()) expectSoundOnInput(flat_run, flat);
}

TEST(SelfIntersectionFree, CurvedShapesAtSeveralGridShifts) {
  const IndexedMesh torus = test::torus({0.3, 0.1, -0.2}, 2.0, 0.35, 96, 48);
  for (double s : {0.0, 0.5, 0.73}) {
    SCOPED_TRACE(s);
    GridOptions o;
    o.value = 2e4;
    o.shift = {s, s * 0.5, 0};
    expectSoundOnInput(test::resampleWith(torus, o), torus);
  }
}

}  // namespace
}  // namespace mi
