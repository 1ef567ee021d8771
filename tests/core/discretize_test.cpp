// Exactness of the discretizer: parity along every line for closed inputs, including lines
// through vertices and edges, faces lying in grid planes and intercepts exactly on nodes.
#include "mi/discretize.h"

#include <gtest/gtest.h>

#include <map>
#include <vector>

#include "mi/intercept_table.h"
#include "support/test_meshes.h"

namespace mi {
namespace {

// A grid of unit cells whose node (0, 0, 0) is at `origin`.
GridSpec unitGrid(Vec3d origin, int nodes) {
  GridSpec g;
  g.origin = origin;
  g.cell_size = 1;
  g.nodes = {nodes, nodes, nodes};
  g.frac_bits = 24;
  return g;
}

using LineKey = std::tuple<int, int32_t, int32_t>;

std::map<LineKey, std::vector<Intercept>> linesOf(const IndexedMesh& mesh, const GridSpec& grid) {
  std::map<LineKey, std::vector<Intercept>> lines;
  std::vector<LineHit> hits;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Triangle tri = mesh.triangle(t);
    hits.clear();
    discretizeTriangle(grid, {grid.snap(tri[0]), grid.snap(tri[1]), grid.snap(tri[2])}, hits);
    for (const LineHit& h : hits) lines[{int(h.axis), h.a, h.b}].push_back(h.intercept);
  }
  for (auto& [key, values] : lines) std::sort(values.begin(), values.end());
  return lines;
}

// The lists as the pipeline keeps them: sorted, then discordant pairs removed. Intercepts at
// exactly the same position (a line grazing an edge) sort in sign order rather than in their
// perturbed order; removal cancels them, so parity is asserted after it.
std::map<LineKey, std::vector<Intercept>> cleanLinesOf(const IndexedMesh& mesh, const GridSpec& grid) {
  auto lines = linesOf(mesh, grid);
  for (auto& [key, values] : lines)
    values.resize(size_t(removeDiscordantPairs(values.data(), values.data() + values.size()) - values.data()));
  return lines;
}

// Every line alternates entering/leaving, starting with entering; returns the lines checked.
size_t expectAlternatingLines(const IndexedMesh& mesh, const GridSpec& grid) {
  const auto lines = cleanLinesOf(mesh, grid);
  for (const auto& [key, values] : lines) {
    EXPECT_EQ(values.size() % 2, 0u) << "axis " << std::get<0>(key) << " line " << std::get<1>(key) << ","
                                     << std::get<2>(key);
    for (size_t i = 0; i < values.size(); ++i)
      EXPECT_EQ(isEntering(values[i]), i % 2 == 0)
          << "axis " << std::get<0>(key) << " line " << std::get<1>(key) << "," << std::get<2>(key) << " #" << i;
  }
  return lines.size();
}

TEST(Discretize, SphereLinesAlternate) {
  const IndexedMesh sphere = test::icosphere({8.3, 8.1, 7.9}, 5.2, 3);
  EXPECT_GT(expectAlternatingLines(sphere, unitGrid({0, 0, 0}, 18)), 100u);
}

TEST(Discretize, LatticeOctahedronThroughVerticesAndEdges) {
  // Vertices, edges and the intercepts all sit exactly on grid nodes and lines.
  const IndexedMesh octa = test::latticeOctahedron({6, 6, 6}, 4);
  EXPECT_GT(expectAlternatingLines(octa, unitGrid({0, 0, 0}, 13)), 20u);
}

TEST(Discretize, BoxAlignedWithGridPlanes) {
  // Every face lies in a grid plane; lines run inside faces and along edges.
  const IndexedMesh box = test::subdividedBox({2, 2, 2}, {7, 6, 5}, 5);
  const auto lines = cleanLinesOf(box, unitGrid({0, 0, 0}, 10));
  expectAlternatingLines(box, unitGrid({0, 0, 0}, 10));
  // Through the perturbed grid the box covers lines y, z in [2, 6) x [2, 5) for X, etc.:
  // each of those lines is crossed exactly twice.
  size_t x_lines = 0;
  for (const auto& [key, values] : lines)
    if (std::get<0>(key) == 0) {
      ++x_lines;
      EXPECT_EQ(values.size(), 2u);
    }
  EXPECT_EQ(x_lines, 4u * 3u);
}

TEST(Discretize, PolycubeWithSharedCornersAndEdges) {
  const std::vector<std::array<int, 3>> cells = {{2, 2, 2}, {3, 2, 2}, {3, 3, 2}, {3, 3, 3}, {5, 5, 5}, {2, 4, 3}};
  const IndexedMesh mesh = test::polycube(cells);
  EXPECT_GT(expectAlternatingLines(mesh, unitGrid({0, 0, 0}, 9)), 10u);
}

TEST(Discretize, UnweldedSoupBehavesLikeWeldedMesh) {
  // STL-like soup: every triangle has its own vertex copies. Snapping maps copies identically.
  const IndexedMesh welded = test::latticeOctahedron({5, 5, 5}, 3);
  IndexedMesh soup;
  for (size_t t = 0; t < welded.triangles.size(); ++t) {
    for (int c = 0; c < 3; ++c) soup.positions.push_back(welded.positions[welded.triangles[t][c]]);
    soup.triangles.push_back({uint32_t(3 * t), uint32_t(3 * t + 1), uint32_t(3 * t + 2)});
  }
  const GridSpec grid = unitGrid({0, 0, 0}, 11);
  EXPECT_EQ(linesOf(welded, grid), linesOf(soup, grid));
}

TEST(Discretize, RandomGridPlacementsKeepParity) {
  const IndexedMesh torus = test::torus({0, 0, 0}, 3.0, 1.2, 40, 20);
  for (int i = 0; i < 8; ++i) {
    const double s = 0.125 * i;
    expectAlternatingLines(torus, unitGrid({-5 - s, -5 - s * 0.5, -3 - s * 0.25}, 12));
  }
}

TEST(Discretize, FlippedOrientationFlipsSigns) {
  const IndexedMesh sphere = test::icosphere({5, 5, 5}, 3, 2);
  const GridSpec grid = unitGrid({0.3, 0.2, 0.1}, 11);
  const auto a = linesOf(sphere, grid);
  const auto b = linesOf(test::flipOrientation(sphere), grid);
  ASSERT_EQ(a.size(), b.size());
  for (const auto& [key, values] : a) {
    const auto& other = b.at(key);
    ASSERT_EQ(values.size(), other.size());
    for (size_t i = 0; i < values.size(); ++i) EXPECT_EQ(values[i] ^ 1, other[i]);  // same position, opposite sign
  }
}

TEST(Removal, CancelsDiscordantPairsOnOneEdgeRepeatedly) {
  std::vector<Intercept> v = {makeIntercept(3, 10, true),  makeIntercept(3, 20, true), makeIntercept(3, 30, false),
                              makeIntercept(3, 40, false), makeIntercept(4, 5, true),  makeIntercept(5, 1, false)};
  v.resize(size_t(removeDiscordantPairs(v.data(), v.data() + v.size()) - v.data()));
  EXPECT_EQ(v, (std::vector<Intercept>{makeIntercept(4, 5, true), makeIntercept(5, 1, false)}));
}

TEST(Removal, KeepsConcordantAndCrossEdgePairs) {
  std::vector<Intercept> v = {makeIntercept(1, 10, true), makeIntercept(1, 20, true), makeIntercept(2, 0, false)};
  const auto before = v;
  v.resize(size_t(removeDiscordantPairs(v.data(), v.data() + v.size()) - v.data()));
  EXPECT_EQ(v, before);
}

}  // namespace
}  // namespace mi
