// Booleans as interval logic on intercept lists: the paper's Figure 5 (sphere and cube),
// mesh booleans against the same analytic booleans, a real mesh, and the Figure 6 datasets
// (Temple and Cubes) whose overlapping and touching boxes MI fuses into one clean solid.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>

#include "mi/intercept.h"
#include "mi/mesh_topology.h"
#include "mi/ooc/mesh_reader.h"
#include "mi/parallel.h"
#include "mi/sources/boolean_source.h"
#include "mi/sources/primitive_source.h"
#include "mi/surface_distance.h"
#include "source_run.h"
#include "support/mesh_checks.h"
#include "support/test_env.h"
#include "support/test_meshes.h"

namespace mi {
namespace {

using test::gridWithCellSize;
using test::MeshChild;
using test::runSource;

Intercept at(double position, bool entering) {
  const uint32_t edge = uint32_t(position);
  return makeIntercept(edge, uint32_t((position - edge) * double(kInterceptFracOne)), entering);
}

std::vector<Intercept> combine(BoolOp op, std::vector<std::vector<Intercept>> inputs) {
  std::vector<std::span<const Intercept>> lines(inputs.begin(), inputs.end());
  std::vector<int> winding(lines.size(), 0);
  std::vector<size_t> cursor;
  std::vector<Intercept> out;
  const size_t n = combineLine(op, lines, winding, cursor, out);
  for (int w : winding) EXPECT_EQ(w, 0);  // every input closes its intervals
  EXPECT_EQ(n, out.size());
  EXPECT_LE(n, combineLineBound(lines));
  return out;
}

TEST(CombineLine, IntervalLogic) {
  const std::vector<Intercept> a = {at(2.25, true), at(6.5, false)};
  const std::vector<Intercept> b = {at(4.5, true), at(9.75, false)};
  EXPECT_EQ(combine(BoolOp::kUnion, {a, b}), (std::vector<Intercept>{at(2.25, true), at(9.75, false)}));
  EXPECT_EQ(combine(BoolOp::kIntersection, {a, b}), (std::vector<Intercept>{at(4.5, true), at(6.5, false)}));
  // Subtracted children contribute their intercepts with the sign flipped.
  EXPECT_EQ(combine(BoolOp::kDifference, {a, b}), (std::vector<Intercept>{at(2.25, true), at(4.5, false)}));
  EXPECT_EQ(combine(BoolOp::kDifference, {b, a}), (std::vector<Intercept>{at(6.5, true), at(9.75, false)}));
  EXPECT_EQ(combine(BoolOp::kSymmetricDifference, {a, b}),
            (std::vector<Intercept>{at(2.25, true), at(4.5, false), at(6.5, true), at(9.75, false)}));
}

TEST(CombineLine, TouchingSolidsFuseAndNestedShellsRegularize) {
  const std::vector<Intercept> a = {at(2.25, true), at(5.5, false)};
  const std::vector<Intercept> b = {at(5.5, true), at(8.75, false)};
  EXPECT_EQ(combine(BoolOp::kUnion, {a, b}), (std::vector<Intercept>{at(2.25, true), at(8.75, false)}));
  EXPECT_TRUE(combine(BoolOp::kIntersection, {a, b}).empty());
  // One child with nested shells (winding 2): a one-child union keeps the outer boundary.
  const std::vector<Intercept> soup = {at(1.5, true), at(3.5, true), at(4.5, false), at(7.5, false)};
  EXPECT_EQ(combine(BoolOp::kUnion, {soup}), (std::vector<Intercept>{at(1.5, true), at(7.5, false)}));
  // A difference that leaves a sliver thinner than an edge cancels on that edge.
  const std::vector<Intercept> c = {at(2.25, true), at(8.75, false)};
  const std::vector<Intercept> d = {at(2.5, true), at(8.5, false)};
  EXPECT_TRUE(combine(BoolOp::kDifference, {c, d}).empty());
}

TEST(CombineLine, WindingCarriesAcrossPiecesOfALine) {
  // A Z-line cut by a slab boundary at 5: A spans [2.25, 8.75], B spans [4.5, 6.5].
  std::vector<int> winding = {0, 0};
  std::vector<size_t> cursor;
  std::vector<Intercept> low, high;
  const std::vector<Intercept> a_low = {at(2.25, true)}, b_low = {at(4.5, true)};
  const std::vector<Intercept> a_high = {at(8.75, false)}, b_high = {at(6.5, false)};
  std::vector<std::span<const Intercept>> first = {a_low, b_low}, second = {a_high, b_high};
  combineLine(BoolOp::kDifference, first, winding, cursor, low);
  EXPECT_EQ(winding, (std::vector<int>{1, 1}));
  combineLine(BoolOp::kDifference, second, winding, cursor, high);
  EXPECT_EQ(low, (std::vector<Intercept>{at(2.25, true), at(4.5, false)}));
  EXPECT_EQ(high, (std::vector<Intercept>{at(6.5, true), at(8.75, false)}));
  EXPECT_EQ(winding, (std::vector<int>{0, 0}));
}

// The paper's Figure 5: sphere A and cube B. With the cube's half side a and the sphere's
// radius r, a < r < a * sqrt(2), A ∩ B is the sphere minus six disjoint caps of height r - a
// (each cap's base circle, of radius sqrt(r^2 - a^2) < a, stays inside its face).
struct Figure5 {
  double r = 1.0, a = 0.8;
  Vec3d center{0.05, -0.03, 0.02};
  Primitive sphere() const { return Primitive::sphere(center, r); }
  Primitive cube() const { return Primitive::box(center - Vec3d{a, a, a}, center + Vec3d{a, a, a}); }
  double intersectionVolume() const {
    const double h = r - a;
    return 4.0 / 3.0 * std::numbers::pi * r * r * r - 6 * std::numbers::pi * h * h * (3 * r - h) / 3;
  }
  double sphereVolume() const { return sphere().volume(); }
  double cubeVolume() const { return 8 * a * a * a; }
  Aabb bounds() const {
    Aabb b = sphere().bounds();
    b.add(cube().bounds());
    return b;
  }
};

double onEitherSurface(const Vec3d& p, const Primitive& x, const Primitive& y) {
  return std::min(primitiveSurfaceResidual(x, p), primitiveSurfaceResidual(y, p));
}

TEST(BooleanSource, Figure5SphereAndCube) {
  const Figure5 fig;
  struct Op {
    const char* name;
    BoolOp op;
    bool swap;
    double volume;
  };
  const double vi = fig.intersectionVolume();
  const Op ops[] = {
      {"A and B", BoolOp::kIntersection, false, vi},
      {"A or B", BoolOp::kUnion, false, fig.sphereVolume() + fig.cubeVolume() - vi},
      {"B minus A", BoolOp::kDifference, true, fig.cubeVolume() - vi},
  };
  for (const Op& op : ops) {
    SCOPED_TRACE(op.name);
    for (double h : {0.08, 0.04}) {
      SCOPED_TRACE(h);
      const GridSpec grid = gridWithCellSize(fig.bounds(), h);
      const SlabPlan plan(grid, 3);
      PrimitiveSource a(fig.sphere(), grid, plan), b(fig.cube(), grid, plan);
      BooleanSource result(op.op, op.swap ? std::vector<SlabSource*>{&b, &a} : std::vector<SlabSource*>{&a, &b});
      const IndexedMesh mesh = runSource(result, grid, plan);
      EXPECT_TRUE(test::isWatertightManifoldOriented(mesh));
      EXPECT_TRUE(test::isFreeOfSelfIntersections(mesh));
      const TopologyReport topo = analyzeTopology(mesh);
      EXPECT_EQ(topo.components, 1u);
      // B - A is the cube's frame: its 8 corners and 12 edges stick out of the sphere
      // (a * sqrt(2) > r), a graph with 12 - 8 + 1 independent cycles.
      EXPECT_EQ(topo.genus, op.op == BoolOp::kDifference ? 5 : 0);
      const double error = std::abs(enclosedVolume(mesh) - op.volume) / op.volume;
      EXPECT_LT(error, (op.op == BoolOp::kDifference ? 4.0 : 0.6) * h);
      double worst = 0;
      for (const Vec3d& v : mesh.positions) worst = std::max(worst, onEitherSurface(v, fig.sphere(), fig.cube()));
      // The cube's faces lie in grid planes: their vertices keep the node clearance.
      EXPECT_LT(worst, 1e-9 + test::nodeClearanceBound(h, mesh));
    }
  }
}

// Slabs cut the Z-lines of every child; the carried windings make the result independent of
// the cut, and of the thread count.
TEST(BooleanSource, OutputDoesNotDependOnSlabsOrThreads) {
  const Figure5 fig;
  auto run = [&](int slabs) {
    const GridSpec grid = gridWithCellSize(fig.bounds(), 0.05);
    const SlabPlan plan(grid, slabs);
    MeshChild ball(test::icosphere(fig.center, fig.r, 3), grid, plan);
    PrimitiveSource cube(fig.cube(), grid, plan);
    BooleanSource result(BoolOp::kDifference, {&cube, &ball.source()});
    return runSource(result, grid, plan);
  };
  const IndexedMesh one = run(1);
  EXPECT_TRUE(test::isWatertightManifoldOriented(one));
  EXPECT_TRUE(test::isFreeOfSelfIntersections(one));
  EXPECT_TRUE(test::areIdenticalMeshes(run(5), one));
  const ThreadLimit serial(1);
  EXPECT_TRUE(test::areIdenticalMeshes(run(3), one));
}

// Tessellated inputs give the same booleans as the analytic primitives they approximate.
TEST(BooleanSource, MeshBooleansMatchAnalyticOnes) {
  struct Pair {
    const char* name;
    IndexedMesh mesh_a, mesh_b;
    Primitive prim_a, prim_b;
    double tessellation;  // largest distance between a tessellation and its primitive
  };
  std::vector<Pair> pairs;
  pairs.push_back({"two spheres", test::icosphere({0, 0, 0}, 1.0, 4), test::icosphere({0.9, 0.3, 0.1}, 0.8, 4),
                   Primitive::sphere({0, 0, 0}, 1.0), Primitive::sphere({0.9, 0.3, 0.1}, 0.8), 0.003});
  pairs.push_back({"torus and box", test::torus({0, 0, 0}, 1.0, 0.35, 96, 48),
                   test::box({0.2, -1.5, -0.2}, {1.6, 1.5, 0.6}), Primitive::torus(1.0, 0.35),
                   Primitive::box({0.2, -1.5, -0.2}, {1.6, 1.5, 0.6}), 0.002});
  const double h = 0.05;
  for (Pair& p : pairs) {
    Aabb bounds = p.prim_a.bounds();
    bounds.add(p.prim_b.bounds());
    const GridSpec grid = gridWithCellSize(bounds, h);
    const SlabPlan plan(grid, 2);
    for (BoolOp op : {BoolOp::kUnion, BoolOp::kIntersection, BoolOp::kDifference, BoolOp::kSymmetricDifference}) {
      SCOPED_TRACE(std::string(p.name) + " op " + std::to_string(int(op)));
      MeshChild mesh_a(p.mesh_a, grid, plan), mesh_b(p.mesh_b, grid, plan);
      BooleanSource from_meshes(op, {&mesh_a.source(), &mesh_b.source()});
      const IndexedMesh m = runSource(from_meshes, grid, plan);
      PrimitiveSource prim_a(p.prim_a, grid, plan), prim_b(p.prim_b, grid, plan);
      BooleanSource from_primitives(op, {&prim_a, &prim_b});
      const IndexedMesh q = runSource(from_primitives, grid, plan);
      EXPECT_TRUE(test::isWatertightManifoldOriented(m));
      EXPECT_TRUE(test::isFreeOfSelfIntersections(m));
      EXPECT_TRUE(test::isWatertightManifoldOriented(q));
      EXPECT_TRUE(test::isFreeOfSelfIntersections(q));
      const double limit = grid.cellDiagonal() + p.tessellation;
      EXPECT_LT(test::oneSidedHausdorff(m, q, 2), limit);
      EXPECT_LT(test::oneSidedHausdorff(q, m, 2), limit);
      const double vq = enclosedVolume(q);
      EXPECT_NEAR(enclosedVolume(m), vq, 0.02 * vq);
    }
  }
}

TEST(BooleanSource, RealMeshMinusSphere) {
  MI_REQUIRE_SHARED_MESH(path, "npm_bunny.ply");
  IndexedMesh bunny;
  ASSERT_TRUE(ooc::readMesh(path, bunny).isOk());
  const Aabb b = bunny.bounds();
  const Vec3d c = (b.min + b.max) * 0.5;
  const double radius = 0.3 * b.extent().y;
  const Primitive ball = Primitive::sphere(c + Vec3d{0, 0.35 * b.extent().y, 0}, radius);
  const GridSpec grid = gridWithCellSize(b, b.diagonal() / 120);
  const SlabPlan plan(grid, 3);
  MeshChild mesh(bunny, grid, plan);
  PrimitiveSource sphere(ball, grid, plan);
  BooleanSource carved(BoolOp::kDifference, {&mesh.source(), &sphere});
  const IndexedMesh out = runSource(carved, grid, plan);
  EXPECT_TRUE(test::isWatertightManifoldOriented(out));
  EXPECT_TRUE(test::isFreeOfSelfIntersections(out));
  // Every vertex lies on the sphere or on the bunny (within the discretizer's snapping).
  const SurfaceDistance to_bunny(bunny);
  double worst = 0;
  for (const Vec3d& v : out.positions)
    if (primitiveSurfaceResidual(ball, v) > 1e-9) worst = std::max(worst, to_bunny.distance(v));
  EXPECT_LT(worst, 1e-4 * grid.cell_size);
  // What the difference removed is the intersection: the two volumes add up to the bunny's.
  MeshChild whole(bunny, grid, plan), part(bunny, grid, plan);
  const double full = enclosedVolume(runSource(whole.source(), grid, plan));
  PrimitiveSource sphere_again(ball, grid, plan);
  BooleanSource common(BoolOp::kIntersection, {&part.source(), &sphere_again});
  const double removed = enclosedVolume(runSource(common, grid, plan));
  EXPECT_GT(removed, 0.02 * full);
  EXPECT_NEAR(enclosedVolume(out) + removed, full, 0.01 * full);
}

// Figure 6 datasets: 16 boxes each (192 triangles), merged into one soup with overlapping
// and touching parts. MI on their union (winding > 0) gives one clean solid.
IndexedMesh soup(const std::vector<std::pair<Vec3d, Vec3d>>& boxes) {
  IndexedMesh all;
  for (const auto& [lo, hi] : boxes) all = test::merge(all, test::box(lo, hi));
  return all;
}

// Temple: a base, a roof, and 14 columns in two rows; the columns touch the base top face and
// sink into the roof. Two slabs joined by 14 columns: genus 13.
IndexedMesh temple() {
  std::vector<std::pair<Vec3d, Vec3d>> boxes;
  boxes.push_back({{0, 0, 0}, {8, 3, 0.5}});
  boxes.push_back({{0, 0, 3.0}, {8, 3, 3.5}});
  for (int row = 0; row < 2; ++row)
    for (int i = 0; i < 7; ++i) {
      const double x = 0.4 + i * (7.2 / 6), y = row == 0 ? 0.4 : 2.2;
      boxes.push_back({{x, y, 0.5}, {x + 0.4, y + 0.4, 3.2}});
    }
  return soup(boxes);
}

// Cubes: 16 cubes around a 5 x 5 square ring; neighbours touch face to face, every other
// cube is enlarged so it overlaps its neighbours. A square ring: genus 1.
IndexedMesh cubes() {
  std::vector<std::pair<Vec3d, Vec3d>> boxes;
  int n = 0;
  for (int j = 0; j < 5; ++j)
    for (int i = 0; i < 5; ++i) {
      if (i != 0 && i != 4 && j != 0 && j != 4) continue;
      const double grow = n++ % 2 ? 0.15 : 0.0;
      boxes.push_back({{i - grow, j - grow, -grow}, {i + 1 + grow, j + 1 + grow, 1 + grow}});
    }
  return soup(boxes);
}

TEST(BooleanSource, Figure6TempleAndCubesBecomeOneCleanSolid) {
  struct Dataset {
    const char* name;
    IndexedMesh mesh;
    int64_t genus;
    double cell;
  };
  for (const Dataset& d : {Dataset{"temple", temple(), 13, 0.1}, Dataset{"cubes", cubes(), 1, 0.1}}) {
    SCOPED_TRACE(d.name);
    ASSERT_EQ(d.mesh.triangles.size(), 192u);
    const GridSpec grid = gridWithCellSize(d.mesh.bounds(), d.cell);
    const SlabPlan plan(grid, 2);
    MeshChild input(d.mesh, grid, plan);
    BooleanSource fused(BoolOp::kUnion, {&input.source()});
    const IndexedMesh out = runSource(fused, grid, plan);
    EXPECT_TRUE(test::isWatertightManifoldOriented(out));
    EXPECT_TRUE(test::isFreeOfSelfIntersections(out));
    const TopologyReport topo = analyzeTopology(out);
    EXPECT_EQ(topo.components, 1u);
    EXPECT_EQ(topo.genus, d.genus);
    EXPECT_LT(test::maxDistanceToSurface(out, d.mesh), 1e-6);
  }
}

}  // namespace
}  // namespace mi
