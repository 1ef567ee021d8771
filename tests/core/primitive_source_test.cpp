// Analytic primitives through the slab pipeline: clean topology, exact volume within a
// tolerance that shrinks with the cell, vertices on the analytic surface, determinism.
#include "mi/sources/primitive_source.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <set>

#include "mi/intercept.h"
#include "mi/mesh_topology.h"
#include "mi/parallel.h"
#include "source_run.h"
#include "support/mesh_checks.h"

namespace mi {
namespace {

using test::gridWithCellSize;
using test::runSource;

struct Case {
  const char* name;
  Primitive primitive;
  int64_t genus;
};

Affine tilted() {
  return compose(Affine::translation({0.3, -0.2, 0.1}),
                 compose(Affine::rotation({1, 2, 3}, 37), Affine::scaling({1.0, 1.0, 1.0})));
}

std::vector<Case> cases() {
  return {
      {"sphere", Primitive::sphere({0.1, 0.2, 0.3}, 1.0), 0},
      {"box", Primitive::box({-1, -0.5, -0.7}, {1, 0.6, 0.7}), 0},
      {"rotated box",
       [] {
         Primitive p = Primitive::box({-0.8, -0.5, -0.3}, {0.8, 0.5, 0.3});
         p.to_world = compose(tilted(), p.to_world);
         return p;
       }(),
       0},
      {"cylinder", Primitive::cylinder(0.6, 1.8, tilted()), 0},
      {"cone", Primitive::cone(0.8, 1.5, tilted()), 0},
      {"torus", Primitive::torus(1.0, 0.35, tilted()), 1},
      {"ellipsoid", Primitive::ellipsoid({1.2, 0.7, 0.5}, tilted()), 0},
      {"sheared ellipsoid",
       [] {
         Affine shear;
         shear.linear[0][1] = 0.4;
         return Primitive::ellipsoid({1.0, 0.6, 0.5}, compose(tilted(), shear));
       }(),
       0},
  };
}

IndexedMesh convert(const Primitive& p, double cell_size, int slabs, GridSpec* grid_out = nullptr) {
  const GridSpec grid = gridWithCellSize(p.bounds(), cell_size);
  const SlabPlan plan(grid, slabs);
  PrimitiveSource source(p, grid, plan);
  if (grid_out) *grid_out = grid;
  return runSource(source, grid, plan);
}

TEST(PrimitiveSource, EveryKindIsCleanExactAndOnItsSurface) {
  for (const Case& c : cases()) {
    SCOPED_TRACE(c.name);
    ASSERT_TRUE(c.primitive.validate().isOk());
    double previous_error = 0;
    for (double h : {0.1, 0.05}) {
      SCOPED_TRACE(h);
      const IndexedMesh mesh = convert(c.primitive, h, 3);
      EXPECT_TRUE(test::isWatertightManifoldOriented(mesh));
      const TopologyReport topo = analyzeTopology(mesh);
      EXPECT_EQ(topo.components, 1u);
      EXPECT_EQ(topo.genus, c.genus);
      const double exact = c.primitive.volume();
      const double error = std::abs(enclosedVolume(mesh) - exact) / exact;
      // MI cuts corners by at most a cell: the relative volume error is O(h / size).
      EXPECT_LT(error, 0.6 * h);
      if (previous_error > 0) {
        EXPECT_LT(error, previous_error);
      }
      previous_error = error;
      double worst = 0;
      for (const Vec3d& v : mesh.positions) worst = std::max(worst, primitiveSurfaceResidual(c.primitive, v));
      EXPECT_LT(worst, 1e-7 * h + test::nodeClearanceBound(h, mesh));
    }
  }
}

TEST(PrimitiveSource, OutputDoesNotDependOnThreads) {
  const Primitive torus = Primitive::torus(1.0, 0.35, tilted());
  IndexedMesh serial, parallel;
  {
    const ThreadLimit one(1);
    serial = convert(torus, 0.04, 2);
  }
  parallel = convert(torus, 0.04, 2);
  EXPECT_TRUE(test::areIdenticalMeshes(parallel, serial));
}

// On a grid of 0.25 cells with a node at the origin, in two slabs.
IndexedMesh convertOnNodesOfQuarterCells(const Primitive& p, GridSpec& grid) {
  GridOptions options;
  options.sizing = GridOptions::Sizing::kCellSize;
  options.value = 0.25;
  options.anchor = Vec3d{0, 0, 0};
  EXPECT_TRUE(makeGrid(p.bounds(), options, grid).isOk());
  const SlabPlan plan(grid, 2);
  PrimitiveSource source(p, grid, plan);
  return runSource(source, grid, plan);
}

TEST(PrimitiveSource, FacesOnGridPlanesStayClean) {
  // Box faces exactly on node planes: nodes on the surface are outside, consistently for
  // every line family.
  const Primitive box = Primitive::box({-1, -1, -1}, {1, 1, 1});
  GridSpec grid;
  const IndexedMesh mesh = convertOnNodesOfQuarterCells(box, grid);
  EXPECT_TRUE(test::isWatertightManifoldOriented(mesh));
  EXPECT_EQ(analyzeTopology(mesh).genus, 0);
  // Vertices sit on the faces, but for the node clearance (the intercepts lie on nodes); MC
  // cuts each of the 12 box edges by a right triangle of legs h, so the volume is 8 minus 12
  // prisms of length 2 - 2h (plus the corner pieces).
  const double h = grid.cell_size, chamfers = 12 * (2 - 2 * h) * h * h / 2;
  const double clearance = test::nodeClearanceBound(h, mesh);
  for (const Vec3d& v : mesh.positions) EXPECT_LE(primitiveSurfaceResidual(box, v), clearance);
  EXPECT_LT(enclosedVolume(mesh), 8.0 - chamfers + 1e-9);
  EXPECT_GT(enclosedVolume(mesh), 8.0 - chamfers - 8 * h * h * h);
}

TEST(PrimitiveSource, VerticesOnNodesStayApartWrittenAsFloats) {
  // A sphere of 5 cells' radius through the nodes (3, 4, 0) * h and the like, crossed there by
  // the lines of two families: their vertices are kNodeClearance off the node in doubles, which
  // rounds onto the node in floats unless the reconstructor keeps them a float apart.
  const Primitive sphere = Primitive::sphere({0, 0, 0}, 1.25);
  GridSpec grid;
  const IndexedMesh mesh = convertOnNodesOfQuarterCells(sphere, grid);
  ASSERT_TRUE(test::isWatertightManifoldOriented(mesh));
  for (const Vec3d& v : mesh.positions)
    EXPECT_LE(primitiveSurfaceResidual(sphere, v), test::nodeClearanceBound(grid.cell_size, mesh));

  IndexedMesh written = mesh;
  std::set<std::array<float, 3>> distinct;
  for (Vec3d& v : written.positions) {
    v = Vec3d{float(v.x), float(v.y), float(v.z)};
    distinct.insert({float(v.x), float(v.y), float(v.z)});
  }
  EXPECT_EQ(distinct.size(), written.positions.size());
  EXPECT_EQ(countZeroAreaTriangles(written), 0u);
}

TEST(PrimitiveSource, RejectsBadParameters) {
  EXPECT_EQ(Primitive::sphere({0, 0, 0}, -1).validate().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(Primitive::torus(0.5, 0.6).validate().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(Primitive::cone(1, std::nan("")).validate().code(), StatusCode::kInvalidArgument);
  Primitive flat = Primitive::sphere({0, 0, 0}, 1);
  flat.to_world = Affine::scaling({1, 0, 1});
  EXPECT_EQ(flat.validate().code(), StatusCode::kInvalidArgument);
}

TEST(Affine, InverseAndComposeRoundTrip) {
  const Affine a =
      compose(Affine::translation({1, 2, 3}), compose(Affine::rotation({0, 1, 1}, 71), Affine::scaling({2, 3, 0.5})));
  const Affine inv = a.inverse();
  const Vec3d p{0.3, -1.7, 2.2};
  const Vec3d back = inv.applyPoint(a.applyPoint(p));
  EXPECT_NEAR(length(back - p), 0.0, 1e-12);
  EXPECT_NEAR(a.determinant(), 3.0, 1e-12);
}

}  // namespace
}  // namespace mi
