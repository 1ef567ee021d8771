// Implicit surfaces: the expression language, full-precision roots, and topology of blends
// and of a clipped gyroid at several resolutions.
#include "mi/sources/implicit_source.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "mi/mesh_topology.h"
#include "mi/sources/boolean_source.h"
#include "mi/sources/expression.h"
#include "mi/sources/primitive_source.h"
#include "source_run.h"
#include "support/mesh_checks.h"

namespace mi {
namespace {

using test::gridWithCellSize;
using test::runSource;

double eval(const std::string& text, Vec3d p = {0, 0, 0}) {
  Expression e;
  const Status s = Expression::parse(text, e);
  EXPECT_TRUE(s.isOk()) << s.toString();
  return e.value(p);
}

TEST(Expression, PrecedenceFunctionsAndVariables) {
  EXPECT_DOUBLE_EQ(eval("1 + 2 * 3"), 7);
  EXPECT_DOUBLE_EQ(eval("(1 + 2) * 3"), 9);
  EXPECT_DOUBLE_EQ(eval("2 ^ 3 ^ 2"), 512);  // right-associative
  EXPECT_DOUBLE_EQ(eval("-2 ^ 2"), -4);      // unary minus below ^
  EXPECT_DOUBLE_EQ(eval("2 ^ -1"), 0.5);
  EXPECT_DOUBLE_EQ(eval("8 / 4 / 2"), 1);
  EXPECT_DOUBLE_EQ(eval("x * y - z", {2, 3, 4}), 2);
  EXPECT_DOUBLE_EQ(eval("min(x, y) + max(x, y) + abs(-z)", {2, 3, 4}), 9);
  EXPECT_DOUBLE_EQ(eval("sqrt(x^2 + y^2)", {3, 4, 0}), 5);
  EXPECT_NEAR(eval("sin(pi / 2) + cos(0) + exp(0) + log(e)"), 4, 1e-15);
  EXPECT_DOUBLE_EQ(eval("pow(2, 10) + 1.5e1"), 1039);
  EXPECT_NEAR(eval("atan2(1, 1)"), std::numbers::pi / 4, 1e-15);
}

TEST(Expression, ErrorsNameTheColumn) {
  Expression e;
  Status s = Expression::parse("x + * y", e);
  EXPECT_EQ(s.code(), StatusCode::kParseError);
  EXPECT_NE(s.message().find("column 5"), std::string::npos) << s.message();
  s = Expression::parse("sin(x", e);
  EXPECT_NE(s.message().find("')'"), std::string::npos) << s.message();
  s = Expression::parse("foo(x)", e);
  EXPECT_NE(s.message().find("unknown name 'foo'"), std::string::npos) << s.message();
  s = Expression::parse("max(x)", e);
  EXPECT_NE(s.message().find("2 arguments"), std::string::npos) << s.message();
  EXPECT_EQ(Expression::parse("", e).code(), StatusCode::kParseError);
  EXPECT_EQ(Expression::parse("x y", e).code(), StatusCode::kParseError);
  // An evaluation stack deeper than 64 values (here 65 operands waiting for their '+') names
  // the column just past the operand that made it too deep (the 65th x, column 193); the fuzzer
  // found it named none.
  std::string deep;
  for (int i = 0; i < 65; ++i) deep += "x+(";
  deep += "x" + std::string(65, ')');
  s = Expression::parse(deep, e);
  EXPECT_EQ(s.code(), StatusCode::kParseError);
  EXPECT_NE(s.message().find("expression, column 194: nests deeper than 64 values"), std::string::npos) << s.message();
}

IndexedMesh convert(const ScalarField& f, const Affine& to_world, const Aabb& box, double h, int slabs = 2) {
  const GridSpec grid = gridWithCellSize(box, h);
  const SlabPlan plan(grid, slabs);
  ImplicitSource source(f, to_world, grid, plan);
  return runSource(source, grid, plan);
}

TEST(ImplicitSource, SphereRootsAreRefinedToFullPrecision) {
  Expression f;
  ASSERT_TRUE(Expression::parse("x^2 + y^2 + z^2 - 1", f).isOk());
  const Affine place = compose(Affine::translation({0.2, 0.1, -0.3}), Affine::scaling({1.5, 1.5, 1.5}));
  const Primitive exact = Primitive::sphere({0.2, 0.1, -0.3}, 1.5);
  for (double h : {0.1, 0.05}) {
    const IndexedMesh mesh = convert(f, place, exact.bounds(), h);
    EXPECT_TRUE(test::isWatertightManifoldOriented(mesh));
    EXPECT_EQ(analyzeTopology(mesh).genus, 0);
    EXPECT_LT(std::abs(enclosedVolume(mesh) - exact.volume()) / exact.volume(), 0.4 * h);
    double worst = 0;
    for (const Vec3d& v : mesh.positions) worst = std::max(worst, primitiveSurfaceResidual(exact, v));
    // Intercepts store positions in units of 2^-31 cells; vertices keep the node clearance.
    EXPECT_LT(worst, h * std::ldexp(2.0, -kInterceptFracBits) + test::nodeClearanceBound(h, mesh));
  }
}

// Eight metaballs on a circle: neighbours blend, the centre stays outside: a ring, genus 1.
std::string metaballRing(int balls, double ring_radius, double strength) {
  std::string text = "1";
  for (int i = 0; i < balls; ++i) {
    const double a = 2 * std::numbers::pi * i / balls;
    text += " - " + std::to_string(strength * strength) + " / ((x - " + std::to_string(ring_radius * std::cos(a)) +
            ")^2 + (y - " + std::to_string(ring_radius * std::sin(a)) + ")^2 + z^2)";
  }
  return text;
}

TEST(ImplicitSource, MetaballRingHasGenusOneAtSeveralResolutions) {
  Expression ring;
  ASSERT_TRUE(Expression::parse(metaballRing(8, 1.0, 0.3), ring).isOk());
  Aabb box;
  box.add(Vec3d{-1.6, -1.6, -0.7});
  box.add(Vec3d{1.6, 1.6, 0.7});
  for (double h : {0.08, 0.05, 0.03}) {
    SCOPED_TRACE(h);
    const IndexedMesh mesh = convert(ring, {}, box, h);
    EXPECT_TRUE(test::isWatertightManifoldOriented(mesh));
    const TopologyReport topo = analyzeTopology(mesh);
    EXPECT_EQ(topo.components, 1u);
    EXPECT_EQ(topo.genus, 1);
  }
}

TEST(ImplicitSource, SeparateBlobsStaySeparate) {
  Expression blobs;
  ASSERT_TRUE(Expression::parse("1 - 0.09 / ((x - 1)^2 + y^2 + z^2) - 0.09 / ((x + 1)^2 + y^2 + z^2)", blobs).isOk());
  Aabb box;
  box.add(Vec3d{-1.6, -0.6, -0.6});
  box.add(Vec3d{1.6, 0.6, 0.6});
  const IndexedMesh mesh = convert(blobs, {}, box, 0.05);
  EXPECT_TRUE(test::isWatertightManifoldOriented(mesh));
  EXPECT_EQ(analyzeTopology(mesh).components, 2u);
}

// One period of the gyroid's solid side, clipped by a box through an intersection so that
// it is closed. Its topology is a property of the surface, so every resolution that resolves
// the tunnels (about a quarter period wide) gives the same genus.
TEST(ImplicitSource, ClippedGyroidIsCleanWithStableGenus) {
  Expression gyroid;
  ASSERT_TRUE(Expression::parse("sin(x)*cos(y) + sin(y)*cos(z) + sin(z)*cos(x)", gyroid).isOk());
  const double period = 2 * std::numbers::pi;
  const Primitive clip = Primitive::box({0.1, 0.2, 0.3}, {0.1 + period, 0.2 + period, 0.3 + period});
  int64_t genus = -1;
  for (int cells : {20, 28, 40}) {
    SCOPED_TRACE(cells);
    const GridSpec grid = gridWithCellSize(clip.bounds(), period / cells);
    const SlabPlan plan(grid, 3);
    ImplicitSource solid(gyroid, {}, grid, plan);
    PrimitiveSource box(clip, grid, plan);
    BooleanSource clipped(BoolOp::kIntersection, {&solid, &box});
    const IndexedMesh mesh = runSource(clipped, grid, plan);
    EXPECT_TRUE(test::isWatertightManifoldOriented(mesh));
    const TopologyReport topo = analyzeTopology(mesh);
    EXPECT_EQ(topo.components, 1u);
    if (genus < 0) genus = topo.genus;
    EXPECT_EQ(topo.genus, genus);
    EXPECT_GT(topo.genus, 0);
  }
}

}  // namespace
}  // namespace mi
