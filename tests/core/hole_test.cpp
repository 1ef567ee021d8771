// Hole closing (paper section 2.3): the output of a surface with holes is closed, manifold and
// oriented, close to the output of the same surface without holes, and deterministic.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <ctime>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "mi/loop_triangulation.h"
#include "mi/mesh_topology.h"
#include "mi/parallel.h"
#include "mi/pipeline.h"
#include "mi/self_intersection.h"
#include "support/defect_meshes.h"
#include "support/mesh_checks.h"
#include "support/resample_run.h"
#include "support/test_meshes.h"

namespace mi {
namespace {

using test::resampleCells;
using test::Resampled;

TEST(LoopTriangulation, SquareGivesTwoTrianglesAlongTheLoop) {
  const std::vector<uint32_t> ids{10, 11, 12, 13};
  const std::vector<Vec3d> p{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  std::vector<std::array<uint32_t, 3>> tris;
  ASSERT_TRUE(triangulateLoop(ids, p, nullptr, tris));
  ASSERT_EQ(tris.size(), 2u);
  for (const auto& t : tris) {
    const Vec3d n = cross(p[t[1]] - p[t[0]], p[t[2]] - p[t[0]]);
    EXPECT_GT(n.z, 0) << "triangles must follow the loop's direction";
  }
}

TEST(LoopTriangulation, LoopTouchingItselfNeverJoinsTheRepeatedVertex) {
  // A figure eight through vertex 0: two squares sharing one corner.
  const std::vector<uint32_t> ids{0, 1, 2, 3, 0, 4, 5, 6};
  const std::vector<Vec3d> p{{0, 0, 0}, {1, 0, 0},  {1, 1, 0},   {0, 1, 0},
                             {0, 0, 0}, {-1, 0, 0}, {-1, -1, 0}, {0, -1, 0}};
  std::vector<std::array<uint32_t, 3>> tris;
  ASSERT_TRUE(triangulateLoop(ids, p, nullptr, tris));
  EXPECT_EQ(tris.size(), 6u);
  for (const auto& t : tris) EXPECT_TRUE(ids[t[0]] != ids[t[1]] && ids[t[1]] != ids[t[2]] && ids[t[0]] != ids[t[2]]);
}

// The patch closes the loop without doubling anything: each loop edge gets one closing
// triangle, each diagonal two, and no diagonal is an edge of `existing`.
void expectEveryEdgeOnceOrTwice(const std::vector<uint32_t>& ids, const std::vector<std::array<uint32_t, 3>>& tris,
                                const std::unordered_set<uint64_t>& existing) {
  std::unordered_map<uint64_t, int> uses;
  for (const auto& t : tris)
    for (int c = 0; c < 3; ++c) ++uses[undirectedEdgeKey(ids[t[c]], ids[t[(c + 1) % 3]])];
  std::unordered_set<uint64_t> loop;
  for (size_t k = 0; k < ids.size(); ++k) loop.insert(undirectedEdgeKey(ids[k], ids[(k + 1) % ids.size()]));
  for (const auto& [edge, count] : uses) {
    EXPECT_EQ(count, loop.count(edge) ? 1 : 2) << "edge " << (edge >> 32) << "-" << uint32_t(edge);
    EXPECT_FALSE(existing.count(edge)) << "edge " << (edge >> 32) << "-" << uint32_t(edge);
  }
}

// A figure eight through vertex 0 whose ear tips at 0 would close with edges the surface
// already has (6-1 and 3-4): both passages need diagonals, never to the same vertex.
TEST(LoopTriangulation, RepeatedVertexWithoutEarTipsGetsDistinctDiagonals) {
  const std::vector<uint32_t> ids{0, 1, 2, 3, 0, 4, 5, 6};
  const std::vector<Vec3d> p{{0, 0, 0}, {1, 0, 0},  {1, 1, 0},   {0, 1, 0},
                             {0, 0, 0}, {-1, 0, 0}, {-1, -1, 0}, {0, -1, 0}};
  const std::unordered_set<uint64_t> existing{undirectedEdgeKey(6, 1), undirectedEdgeKey(3, 4)};
  std::vector<std::array<uint32_t, 3>> tris;
  ASSERT_TRUE(triangulateLoop(ids, p, &existing, tris));
  EXPECT_EQ(tris.size(), ids.size() - 2);
  expectEveryEdgeOnceOrTwice(ids, tris, existing);
}

// The same on a loop long enough for the greedy fallback: two circles touching at vertex 0.
TEST(LoopTriangulation, LongLoopThroughAVertexTwiceKeepsEdgesSingle) {
  const size_t half = kExactTriangulationCorners;
  std::vector<uint32_t> ids;
  std::vector<Vec3d> p;
  for (int side : {1, -1})
    for (size_t k = 0; k < half; ++k) {
      const double a = 6.283185307179586 * double(k) / double(half);
      ids.push_back(k == 0 ? 0 : uint32_t(ids.size() + 1));
      p.push_back({side * (1 - std::cos(a)), std::sin(a), 0.1 * std::sin(3 * a)});
    }
  const size_t n = ids.size();
  const std::unordered_set<uint64_t> existing{undirectedEdgeKey(ids[n - 1], ids[1]),
                                              undirectedEdgeKey(ids[half - 1], ids[half + 1])};
  std::vector<std::array<uint32_t, 3>> tris;
  ASSERT_TRUE(triangulateLoop(ids, p, &existing, tris));
  EXPECT_EQ(tris.size(), n - 2);
  expectEveryEdgeOnceOrTwice(ids, tris, existing);
}

TEST(LoopTriangulation, LongLoopUsesTheGreedyFallback) {
  const size_t n = kExactTriangulationCorners * 3;
  std::vector<uint32_t> ids(n);
  std::vector<Vec3d> p(n);
  for (size_t k = 0; k < n; ++k) {
    const double a = 6.283185307179586 * double(k) / double(n);
    ids[k] = uint32_t(k);
    p[k] = {std::cos(a), std::sin(a), 0.1 * std::sin(5 * a)};
  }
  std::vector<std::array<uint32_t, 3>> tris;
  ASSERT_TRUE(triangulateLoop(ids, p, nullptr, tris));
  EXPECT_EQ(tris.size(), n - 2);
}

TEST(LoopTriangulation, GreedyFallbackIsNearLinearAndClosesTheLoopExactly) {
  // 100,000 corners: the old rescanning greedy took O(n^2), about half a minute of CPU;
  // O(n log n) takes a fraction of a second. Every loop edge must end in one triangle, every
  // diagonal in two.
  const size_t n = 100000;
  std::vector<uint32_t> ids(n);
  std::vector<Vec3d> p(n);
  for (size_t k = 0; k < n; ++k) {
    const double a = 6.283185307179586 * double(k) / double(n);
    ids[k] = uint32_t(k);
    p[k] = {std::cos(a) * (1 + 0.05 * std::sin(37 * a)), std::sin(a), 0.1 * std::sin(5 * a)};
  }
  std::vector<std::array<uint32_t, 3>> tris;
  // CPU time of this (single) thread: wall time on a shared machine measures its load.
  const std::clock_t start = std::clock();
  ASSERT_TRUE(triangulateLoop(ids, p, nullptr, tris));
  EXPECT_LT(double(std::clock() - start) / CLOCKS_PER_SEC, 3.0);
  ASSERT_EQ(tris.size(), n - 2);
  std::unordered_map<uint64_t, int> directed;
  for (const auto& t : tris)
    for (int c = 0; c < 3; ++c) ++directed[uint64_t(t[c]) << 32 | t[(c + 1) % 3]];
  for (const auto& [key, count] : directed) {
    const uint32_t a = uint32_t(key >> 32), b = uint32_t(key);
    EXPECT_EQ(count, 1) << "edge " << a << "-" << b << " doubled";
    const bool loop_edge = b == (a + 1) % n;
    if (!loop_edge) {
      EXPECT_EQ(directed.count(uint64_t(b) << 32 | a), 1u) << "diagonal " << a << "-" << b << " open";
    }
  }
  for (size_t k = 0; k < n; ++k) EXPECT_EQ(directed.count(uint64_t(k) << 32 | (k + 1) % n), 1u) << "loop edge " << k;
}

// Loops that wander far out of their plane (a star in the xy plane, heaved along z by up to
// twice its radius) but are simple seen along z: their minimum-area or greedy patches can
// fold over themselves, the patches returned never do, at every length (exact search, greedy
// fallback) and whatever the ring's wobble; each is still a disk along the loop.
TEST(LoopTriangulation, LoopsSimpleAlongAnAxisGetPatchesThatDoNotCrossThemselves) {
  uint32_t seed = 12345;
  auto random = [&] { return double(seed = seed * 1664525u + 1013904223u) / 4294967296.0; };
  for (size_t n : {8, 12, 20, 40, 64, 96, 150, 300, 1000}) {
    for (int trial = 0; trial < 12; ++trial) {
      const int lobes = 2 + int(random() * 5), waves = 1 + int(random() * 7);
      const double dent = 0.2 + 0.6 * random(), heave = 0.3 + 1.7 * random(), phase = 6.28 * random();
      std::vector<uint32_t> ids(n);
      std::vector<Vec3d> p(n);
      for (size_t k = 0; k < n; ++k) {
        const double a = 6.283185307179586 * double(k) / double(n);
        const double r = 1 - dent * 0.5 * (1 + std::cos(lobes * a));
        ids[k] = uint32_t(3 * k + 7);
        p[k] = {r * std::cos(a), r * std::sin(a), heave * std::sin(waves * a + phase)};
      }
      std::vector<std::array<uint32_t, 3>> tris;
      ASSERT_TRUE(triangulateLoop(ids, p, nullptr, tris)) << n << " corners, trial " << trial;
      ASSERT_EQ(tris.size(), n - 2);
      expectEveryEdgeOnceOrTwice(ids, tris, {});
      for (const auto& t : tris)
        EXPECT_TRUE(t[0] < t[1] ? (t[1] < t[2] || t[2] < t[0]) : (t[1] < t[2] && t[2] < t[0]))
            << "triangle against the loop's direction";
      IndexedMesh patch;
      patch.positions = p;
      for (const auto& t : tris) patch.triangles.push_back({t[0], t[1], t[2]});
      EXPECT_EQ(findSelfIntersections(patch, VertexSharing::kIndex).pairs, 0u) << n << " corners, trial " << trial;
    }
  }
}

// A saddle loop has two patches of equal area: one through the ridge of its high corners,
// one through the valley of its low ones. A surface triangle just under the ridge (ids of its
// own) is met by the first, which the minimum-area search picks on its own; given as an
// obstacle, the patch goes through the valley instead, still along the loop.
TEST(LoopTriangulation, PatchAvoidsTheSurfaceItWouldCross) {
  const std::vector<uint32_t> ids{0, 1, 2, 3};
  const std::vector<Vec3d> p{{0, 0, 0}, {1, 0, 1}, {1, 1, 0}, {0, 1, 1}};
  const TriangleIndices surface_ids{10, 11, 12};
  const Triangle surface{Vec3d{0.45, 0.45, 0.95}, Vec3d{0.55, 0.45, 0.95}, Vec3d{0.5, 0.56, 0.95}};
  auto meetsSurface = [&](const std::vector<std::array<uint32_t, 3>>& tris) {
    for (const auto& t : tris)
      if (trianglesIntersect({p[t[0]], p[t[1]], p[t[2]]}, surface)) return true;
    return false;
  };
  std::vector<std::array<uint32_t, 3>> plain;
  ASSERT_TRUE(triangulateLoop(ids, p, nullptr, plain));
  ASSERT_TRUE(meetsSurface(plain)) << "the case must start from a patch that meets the surface";

  PatchObstacles obstacles;
  obstacles.add(surface_ids, surface);
  obstacles.index();
  std::vector<std::array<uint32_t, 3>> tris;
  ASSERT_TRUE(triangulateLoop(ids, p, nullptr, tris, &obstacles));
  ASSERT_EQ(tris.size(), 2u);
  EXPECT_FALSE(meetsSurface(tris));
  expectEveryEdgeOnceOrTwice(ids, tris, {});
  for (const auto& t : tris)
    EXPECT_EQ(obstacles.crossings({ids[t[0]], ids[t[1]], ids[t[2]]}, {p[t[0]], p[t[1]], p[t[2]]}), 0u);
  // A triangle sharing an id with the obstacle counts only where it meets it besides the shared
  // corners (as in the strict check): this one does not reach it.
  EXPECT_EQ(obstacles.crossings({10, 1, 3}, {p[0], p[1], p[3]}), 0u);
  EXPECT_EQ(obstacles.crossings({0, 1, 3}, {p[0], p[1], p[3]}), 1u);
}

// The patch of a four-corner loop without obstacles.
std::vector<std::array<uint32_t, 3>> twoTrianglePatch(const std::vector<uint32_t>& ids, const std::vector<Vec3d>& p) {
  std::vector<std::array<uint32_t, 3>> tris;
  EXPECT_TRUE(triangulateLoop(ids, p, nullptr, tris));
  return tris;
}

// The patch of the loop with one surface triangle to avoid (added to `obstacles` and indexed):
// n - 2 triangles, every edge once or twice.
std::vector<std::array<uint32_t, 3>> patchAvoiding(const std::vector<uint32_t>& ids, const std::vector<Vec3d>& p,
                                                   const TriangleIndices& surface_ids, const Triangle& surface,
                                                   PatchObstacles& obstacles) {
  obstacles.add(surface_ids, surface);
  obstacles.index();
  std::vector<std::array<uint32_t, 3>> tris;
  EXPECT_TRUE(triangulateLoop(ids, p, nullptr, tris, &obstacles));
  EXPECT_EQ(tris.size(), ids.size() - 2);
  expectEveryEdgeOnceOrTwice(ids, tris, {});
  return tris;
}

// A surface triangle with a corner on the loop that pierces the patch around that corner is a
// self-intersection by the strict rule (two faces around a vertex crossing), although the two
// triangles share a vertex: the closer counts it and takes the other diagonal.
TEST(LoopTriangulation, PatchAvoidsASurfaceTriangleCrossingItAroundTheirCommonCorner) {
  const std::vector<uint32_t> ids{0, 1, 2, 3};
  const std::vector<Vec3d> p{{0, 0, 0}, {1, 0, 1}, {1, 1, 0}, {0, 1, 1}};
  const auto plain = twoTrianglePatch(ids, p);
  ASSERT_EQ(plain.size(), 2u);
  // The surface triangle runs from corner 0 to a short segment through the middle of a patch
  // triangle at corner 0, across it.
  const auto& at0 = plain[0][0] == 0 || plain[0][1] == 0 || plain[0][2] == 0 ? plain[0] : plain[1];
  const Vec3d centre = (p[at0[0]] + p[at0[1]] + p[at0[2]]) * (1.0 / 3);
  const Vec3d normal = cross(p[at0[1]] - p[at0[0]], p[at0[2]] - p[at0[0]]) * 0.05;
  const TriangleIndices surface_ids{0, 20, 21};
  const Triangle surface{p[0], centre + normal, centre - normal};
  auto strictPairs = [&](const std::vector<std::array<uint32_t, 3>>& patch) {
    IndexedMesh mesh;
    mesh.positions = p;
    mesh.positions.push_back(surface[1]);
    mesh.positions.push_back(surface[2]);
    mesh.triangles.push_back({0, 4, 5});
    for (const auto& t : patch) mesh.triangles.push_back({ids[t[0]], ids[t[1]], ids[t[2]]});
    return findSelfIntersections(mesh, VertexSharing::kIndex, 0).pairs;
  };
  ASSERT_GE(strictPairs(plain), 1u) << "the case must start from a patch that the surface triangle crosses";

  PatchObstacles obstacles;
  const auto tris = patchAvoiding(ids, p, surface_ids, surface, obstacles);
  EXPECT_EQ(strictPairs(tris), 0u);
  EXPECT_EQ(obstacles.crossings({ids[at0[0]], ids[at0[1]], ids[at0[2]]}, {p[at0[0]], p[at0[1]], p[at0[2]]}), 1u);
}

// A file holds the coordinates as floats: a surface triangle 1e-9 above the patch meets nothing
// in doubles, but its corner rounds onto the patch's diagonal. The closer tests both, and takes
// the other diagonal.
TEST(LoopTriangulation, PatchAvoidsTheSurfaceItWouldTouchOnceWrittenAsFloats) {
  const std::vector<uint32_t> ids{0, 1, 2, 3};
  const std::vector<Vec3d> p{{0, 0, 1}, {1, 0, 2}, {1, 1, 1}, {0, 1, 2}};
  const auto plain = twoTrianglePatch(ids, p);
  ASSERT_EQ(plain.size(), 2u);
  // The diagonal: the one corner pair both triangles hold besides a loop edge.
  std::array<uint32_t, 2> diagonal{};
  for (uint32_t a = 0; a < 4; ++a)
    for (uint32_t b = a + 2; b < 4; ++b)
      if (a + 4 - b != 1) {
        int both = 0;
        for (const auto& t : plain) both += std::count(t.begin(), t.end(), a) && std::count(t.begin(), t.end(), b);
        if (both == 2) diagonal = {a, b};
      }
  const Vec3d m = (p[diagonal[0]] + p[diagonal[1]]) * 0.5;  // z = 1 (valley) or 2 (ridge): 1e-9 rounds away
  const TriangleIndices surface_ids{10, 11, 12};
  const Triangle surface{m + Vec3d{0, 0, 1e-9}, m + Vec3d{0, 0, 0.5}, m + Vec3d{0.1, 0, 0.5}};
  auto rounded = [](Triangle t) {
    for (Vec3d& c : t) c = {double(float(c.x)), double(float(c.y)), double(float(c.z))};
    return t;
  };
  auto meets = [&](const std::vector<std::array<uint32_t, 3>>& tris, bool as_floats) {
    for (const auto& t : tris) {
      const Triangle u{p[t[0]], p[t[1]], p[t[2]]};
      if (as_floats ? trianglesIntersect(rounded(u), rounded(surface)) : trianglesIntersect(u, surface)) return true;
    }
    return false;
  };
  ASSERT_FALSE(meets(plain, false));
  ASSERT_TRUE(meets(plain, true)) << "the case must start from a patch that the rounded surface touches";

  PatchObstacles obstacles;
  const auto tris = patchAvoiding(ids, p, surface_ids, surface, obstacles);
  EXPECT_FALSE(meets(tris, false));
  EXPECT_FALSE(meets(tris, true));
}

TEST(LoopTriangulation, RejectsLoopsWithoutAValidTriangulation) {
  const std::vector<uint32_t> ids{1, 2, 1};
  const std::vector<Vec3d> p{{0, 0, 0}, {1, 0, 0}, {0, 0, 0}};
  std::vector<std::array<uint32_t, 3>> tris;
  EXPECT_FALSE(triangulateLoop(ids, p, nullptr, tris));
  EXPECT_TRUE(tris.empty());
}

TEST(HoleClosing, CleanInputHasNoHoles) {
  const Resampled run = resampleCells(test::icosphere({0, 0, 0}, 1, 5), 2e4);
  EXPECT_EQ(run.stats.reconstruct.holes.loops, 0u);
  EXPECT_EQ(run.stats.reconstruct.holes.triangles, 0u);
}

class HoleSizes : public ::testing::TestWithParam<double> {};

TEST_P(HoleSizes, SphereWithHolesComesOutClosedNearTheCleanResult) {
  const double cells = 3e4;
  const IndexedMesh clean = test::icosphere({0.05, -0.1, 0.02}, 1, 5);
  const Resampled reference = resampleCells(clean, cells);
  const double h = reference.stats.grid.cell_size;
  const IndexedMesh holed = test::punchHoles(clean, 6, GetParam() * h);
  ASSERT_LT(holed.triangles.size(), clean.triangles.size());
  const Resampled run = resampleCells(holed, cells);
  EXPECT_GT(run.stats.reconstruct.holes.loops, 0u);
  EXPECT_EQ(run.stats.reconstruct.holes.open_edges, 0u);
  EXPECT_TRUE(test::isWatertightManifoldOriented(run.mesh));
  const TopologyReport topo = analyzeTopology(run.mesh);
  EXPECT_EQ(topo.euler, 2) << test::describeTopology(topo);
  EXPECT_EQ(topo.components, 1u);
  const double diag = reference.stats.grid.cellDiagonal();
  EXPECT_LE(test::oneSidedHausdorff(run.mesh, reference.mesh, 3), diag);
  EXPECT_LE(test::oneSidedHausdorff(reference.mesh, run.mesh, 3), diag);
}

INSTANTIATE_TEST_SUITE_P(RadiusInCells, HoleSizes, ::testing::Values(0.7, 1.5, 3.0));

// Closes the holes of `holed` at 3e4 cells and 3 slabs: closed, manifold, oriented, no strict
// pair, and the same bytes for 1 and 7 slabs.
void expectPairFreeForAnySlabCount(const IndexedMesh& holed) {
  const Resampled three = resampleCells(holed, 3e4, 3);
  EXPECT_GT(three.stats.reconstruct.holes.loops, 0u);
  EXPECT_EQ(three.stats.reconstruct.holes.open_edges, 0u);
  EXPECT_TRUE(test::isWatertightManifoldOriented(three.mesh));
  EXPECT_EQ(findSelfIntersections(three.mesh, VertexSharing::kIndex).pairs, 0u);
  for (int slabs : {1, 7}) {
    SCOPED_TRACE(slabs);
    EXPECT_TRUE(test::areIdenticalMeshes(resampleCells(holed, 3e4, slabs).mesh, three.mesh));
  }
}

// A slab 0.4 thick with holes punched in its faces and around its rims: the patches of holes
// near the edges used to fold through the surface next to them (30 strict pairs, 25 of them
// patch-surface, at 3e4 cells and 3 slabs before the closer kept that surface); they now meet
// nothing, for any slab count, with the same bytes.
TEST(HoleClosing, PatchesDoNotCutThroughTheSurfaceAroundTheirHoles) {
  expectPairFreeForAnySlabCount(test::punchHoles(test::subdividedBox({-1, -1, -0.2}, {1, 1, 0.2}, 40), 8, 0.15));
}

// Wider holes in the same slab, and in a torus: their patches met the surface triangles that
// share a corner with them (crossing them around the corner, or folded onto them across a loop
// edge), which the closer did not count as meeting (slab: 2,261 strict pairs at 3e4 cells and 3
// slabs; torus: 16); they now meet nothing, for any slab count, with the same bytes.
TEST(HoleClosing, PatchesDoNotCrossTheSurfaceTrianglesTheyShareACornerWith) {
  {
    SCOPED_TRACE("slab");
    expectPairFreeForAnySlabCount(test::punchHoles(test::subdividedBox({-1, -1, -0.2}, {1, 1, 0.2}, 40), 8, 0.5));
  }
  SCOPED_TRACE("torus");
  expectPairFreeForAnySlabCount(test::punchHoles(test::torus({0, 0, 0}, 1.0, 0.4, 64, 32), 9, 0.3));
}

TEST(HoleClosing, HolesAcrossSlabsGiveTheSameBytesForAnySlabAndThreadCount) {
  const IndexedMesh clean = test::torus({0, 0, 0}, 1.0, 0.4, 64, 32);
  const IndexedMesh holed = test::punchHoles(clean, 9, 0.12);
  const Resampled one = [&] {
    const ThreadLimit limit(1);
    return resampleCells(holed, 4e4, 1);
  }();
  EXPECT_GT(one.stats.reconstruct.holes.loops, 0u);
  EXPECT_TRUE(test::isWatertightManifoldOriented(one.mesh));
  EXPECT_EQ(analyzeTopology(one.mesh).genus, 1);
  for (int slabs : {2, 5, 13}) {
    SCOPED_TRACE(slabs);
    const Resampled many = resampleCells(holed, 4e4, slabs);
    EXPECT_TRUE(test::areIdenticalMeshes(many.mesh, one.mesh));
  }
}

}  // namespace
}  // namespace mi
