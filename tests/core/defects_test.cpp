// The dirty-scan defects of docs/defects.md, each generated on a clean shape: the output is
// closed, manifold, oriented, and within one cell diagonal of the clean shape's output.
#include <gtest/gtest.h>

#include "mi/line_rule.h"
#include "mi/mesh_slab_source.h"
#include "mi/mesh_topology.h"
#include "mi/pipeline.h"
#include "support/defect_meshes.h"
#include "support/mesh_checks.h"
#include "support/test_meshes.h"

namespace mi {
namespace {

struct RuleRun {
  IndexedMesh mesh;
  ReconstructStats stats;
  GridSpec grid;
};

// The pipeline of resampleInMemory with a chosen inside rule, on a grid over `frame` (the
// clean shape, so the defect and the clean shape are sampled by the same lines) with room
// around it for what the defect adds.
RuleRun resampleRule(const IndexedMesh& input, const IndexedMesh& frame, InsideRule rule, int slabs = 2) {
  RuleRun run;
  GridOptions options;
  options.value = 3e4;
  options.padding = 4;
  Aabb box = frame.bounds();
  box.add(input.bounds());
  EXPECT_TRUE(makeGrid(frame.bounds(), options, run.grid).isOk());
  const Aabb covered{run.grid.origin, run.grid.toWorld(run.grid.cells(0), run.grid.cells(1), run.grid.cells(2))};
  EXPECT_TRUE(covered.min.x <= box.min.x && covered.min.y <= box.min.y && covered.min.z <= box.min.z &&
              covered.max.x >= box.max.x && covered.max.y >= box.max.y && covered.max.z >= box.max.z)
      << "the defect leaves the grid";
  const SlabPlan plan(run.grid, slabs);
  MemorySlabStore store(plan.slabCount());
  const IndexedMeshView view(input);
  MeshSlabSource source(view, run.grid, plan, store, rule);
  EXPECT_TRUE(source.discretize().isOk());
  MemoryMeshSink sink;
  StageSeconds seconds;
  EXPECT_TRUE(reconstructSlabs(source, run.grid, plan, sink, run.stats, seconds).isOk());
  run.mesh = std::move(sink.mesh);
  return run;
}

void expectCloseToClean(const RuleRun& run, const RuleRun& clean) {
  EXPECT_TRUE(test::isWatertightManifoldOriented(run.mesh));
  const double diag = clean.grid.cellDiagonal();
  EXPECT_LE(test::oneSidedHausdorff(run.mesh, clean.mesh, 3), diag);
  EXPECT_LE(test::oneSidedHausdorff(clean.mesh, run.mesh, 3), diag);
}

const IndexedMesh& sphere() {
  static const IndexedMesh s = test::icosphere({0.03, 0.01, -0.02}, 1, 5);
  return s;
}

TEST(InsideRule, CleanInputIsUnchangedByEitherRule) {
  const RuleRun nonzero = resampleRule(sphere(), sphere(), InsideRule::kNonZero);
  const RuleRun evenodd = resampleRule(sphere(), sphere(), InsideRule::kEvenOdd);
  EXPECT_TRUE(test::areIdenticalMeshes(evenodd.mesh, nonzero.mesh));
  EXPECT_EQ(nonzero.stats.holes.loops, 0u);
}

TEST(InsideRule, InwardOrientedInputGivesTheOutwardResult) {
  const RuleRun clean = resampleRule(sphere(), sphere(), InsideRule::kNonZero);
  for (InsideRule rule : {InsideRule::kNonZero, InsideRule::kEvenOdd}) {
    SCOPED_TRACE(insideRuleName(rule));
    const RuleRun run = resampleRule(test::flipOrientation(sphere()), sphere(), rule);
    EXPECT_TRUE(test::areIdenticalMeshes(run.mesh, clean.mesh));
  }
}

TEST(Defects, OverlappingUnmergedSheetsGiveOneSurfaceUnderNonZero) {
  const RuleRun clean = resampleRule(sphere(), sphere(), InsideRule::kNonZero);
  const double h = clean.grid.cell_size;
  // A second scan of the band, 2.5 cells outside: lines there see enter, enter, leave, leave.
  const IndexedMesh overlap = test::overlapBand(sphere(), {0.03, 0.01, -0.02}, -0.3, 0.4, 2.5 * h);
  const RuleRun run = resampleRule(overlap, sphere(), InsideRule::kNonZero);
  EXPECT_TRUE(test::isWatertightManifoldOriented(run.mesh));
  EXPECT_EQ(analyzeTopology(run.mesh).genus, 0);
  // The union reaches the outer sheet: within a cell diagonal of it, not of the clean sphere.
  EXPECT_LE(test::oneSidedHausdorff(clean.mesh, run.mesh, 3), 2.5 * h + clean.grid.cellDiagonal());
}

TEST(Defects, FlippedPatchIsRepairedByEitherRule) {
  const RuleRun clean = resampleRule(sphere(), sphere(), InsideRule::kNonZero);
  const IndexedMesh flipped = test::flipPatch(sphere(), {0.03, 0.01, 0.98}, 0.35);
  expectCloseToClean(resampleRule(flipped, sphere(), InsideRule::kEvenOdd), clean);
  expectCloseToClean(resampleRule(flipped, sphere(), InsideRule::kNonZero), clean);
}

// Six flipped patches, one per axis direction: every line through the sphere meets at most
// two, and the default rule must give what even-odd gives, the clean output, with no cell
// left to the hole closer.
TEST(Defects, SixFlippedPatchesGiveTheCleanOutputUnderTheDefaultRule) {
  const RuleRun clean = resampleRule(sphere(), sphere(), InsideRule::kNonZero);
  IndexedMesh flipped = sphere();
  const Vec3d c{0.03, 0.01, -0.02};
  for (const Vec3d d :
       {Vec3d{1, 0, 0}, Vec3d{-1, 0, 0}, Vec3d{0, 1, 0}, Vec3d{0, -1, 0}, Vec3d{0, 0, 1}, Vec3d{0, 0, -1}})
    flipped = test::flipPatch(std::move(flipped), {c.x + d.x, c.y + d.y, c.z + d.z}, 0.4);
  const RuleRun evenodd = resampleRule(flipped, sphere(), InsideRule::kEvenOdd);
  const RuleRun run = resampleRule(flipped, sphere(), InsideRule::kNonZero);
  EXPECT_EQ(run.stats.noncanonical_cells, 0u);
  EXPECT_EQ(run.stats.holes.loops, 0u);
  EXPECT_TRUE(test::areIdenticalMeshes(run.mesh, evenodd.mesh));
  expectCloseToClean(run, clean);
}

TEST(Defects, SelfIntersectingUnionOfTwoSpheresIsOneGenusZeroSurface) {
  const IndexedMesh a = test::icosphere({-0.4, 0, 0}, 0.8, 4), b = test::icosphere({0.4, 0.05, 0}, 0.8, 4);
  const IndexedMesh both = test::merge(a, b);
  const RuleRun run = resampleRule(both, both, InsideRule::kNonZero);
  EXPECT_TRUE(test::isWatertightManifoldOriented(run.mesh));
  const TopologyReport topo = analyzeTopology(run.mesh);
  EXPECT_EQ(topo.components, 1u);
  EXPECT_EQ(topo.genus, 0);
  EXPECT_LT(enclosedVolume(run.mesh), enclosedVolume(a) + enclosedVolume(b));  // overlap counted once
}

TEST(Defects, HolesAreClosedNearTheCleanResult) {
  const RuleRun clean = resampleRule(sphere(), sphere(), InsideRule::kNonZero);
  const IndexedMesh holed = test::punchHoles(sphere(), 5, 2 * clean.grid.cell_size);
  const RuleRun run = resampleRule(holed, sphere(), InsideRule::kNonZero);
  EXPECT_GT(run.stats.holes.loops, 0u);
  expectCloseToClean(run, clean);
}

TEST(Defects, ComponentsAndHandlesSmallerThanACellDisappear) {
  const RuleRun clean = resampleRule(sphere(), sphere(), InsideRule::kNonZero);
  const double h = clean.grid.cell_size;
  // A speck and a tiny torus (a handle of its own) inside single cells, away from the sphere.
  IndexedMesh dirty = test::merge(sphere(), test::icosphere({1.15, 0.0, 0.0}, 0.2 * h, 2));
  dirty = test::merge(dirty, test::torus({-1.15, 0.0, 0.0}, 0.25 * h, 0.1 * h, 12, 6));
  ASSERT_EQ(analyzeTopology(dirty).components, 3u);
  const RuleRun run = resampleRule(dirty, sphere(), InsideRule::kNonZero);
  EXPECT_TRUE(test::isWatertightManifoldOriented(run.mesh));
  EXPECT_EQ(analyzeTopology(run.mesh).components, 1u);
  EXPECT_EQ(analyzeTopology(run.mesh).genus, 0);
}

}  // namespace
}  // namespace mi
