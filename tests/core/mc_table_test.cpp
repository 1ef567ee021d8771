#include "mi/mc_table.h"

#include <gtest/gtest.h>

#include <map>
#include <set>

namespace mi {
namespace {

bool isCut(int mask, int edge) {
  const auto ends = mcEdgeCorners(edge);
  return ((mask >> ends[0]) & 1) != ((mask >> ends[1]) & 1);
}

TEST(McTable, EveryCutEdgeIsUsedAndNoOtherEdge) {
  for (int m = 0; m < 256; ++m) {
    std::set<int> used;
    const McCase& c = mcCase(uint8_t(m));
    for (int t = 0; t < c.triangle_count; ++t)
      for (int v = 0; v < 3; ++v) used.insert(c.triangles[t][v]);
    for (int e = 0; e < 12; ++e) EXPECT_EQ(used.count(e) == 1, isCut(m, e)) << "case " << m << " edge " << e;
  }
}

TEST(McTable, EmptyAndFullCasesHaveNoTriangles) {
  EXPECT_EQ(mcCase(0).triangle_count, 0);
  EXPECT_EQ(mcCase(255).triangle_count, 0);
}

// Within one cell the patch is an oriented 2-manifold with boundary: each directed edge at most
// once, and every interior edge used once in each direction.
TEST(McTable, CellPatchIsOrientedManifold) {
  for (int m = 0; m < 256; ++m) {
    std::map<std::pair<int, int>, int> directed;
    const McCase& c = mcCase(uint8_t(m));
    for (int t = 0; t < c.triangle_count; ++t)
      for (int v = 0; v < 3; ++v) ++directed[{c.triangles[t][v], c.triangles[t][(v + 1) % 3]}];
    for (const auto& [edge, count] : directed) {
      EXPECT_EQ(count, 1) << "case " << m;
      EXPECT_LE(directed.count({edge.second, edge.first}), 1u);
    }
  }
}

// Two cells sharing a face must cut it with the same segments in opposite directions: the
// boundary of each patch on a face depends only on that face's four corners.
TEST(McTable, FaceBoundariesMatchAcrossNeighbours) {
  // Face x = 1 of the left cell is face x = 0 of the right cell: corner c (x = 1) of the left
  // is corner c - 1 of the right, edges map Y/Z edges with dx = 1 to dx = 0.
  auto boundaryOnFace = [](int m, int dx) {
    std::map<std::pair<int, int>, int> directed;
    const McCase& c = mcCase(uint8_t(m));
    for (int t = 0; t < c.triangle_count; ++t)
      for (int v = 0; v < 3; ++v) ++directed[{c.triangles[t][v], c.triangles[t][(v + 1) % 3]}];
    auto onFace = [&](int e) {
      if (e / 4 == 0) return false;  // X edges cross the face
      return (e % 4 & 1) == dx;
    };
    std::set<std::pair<int, int>> result;
    for (const auto& [edge, count] : directed)
      if (!directed.count({edge.second, edge.first}) && onFace(edge.first) && onFace(edge.second))
        result.insert({edge.first - dx, edge.second - dx});  // normalize to dx = 0 ids
    return result;
  };
  for (int left = 0; left < 256; ++left)
    for (int right = 0; right < 256; ++right) {
      // Shared corners: left corners with x = 1 equal right corners with x = 0.
      bool same = true;
      for (int c = 0; c < 8; c += 2) same &= ((left >> (c + 1)) & 1) == ((right >> c) & 1);
      if (!same) continue;
      const auto a = boundaryOnFace(left, 1);
      const auto b = boundaryOnFace(right, 0);
      std::set<std::pair<int, int>> reversed;
      for (const auto& e : b) reversed.insert({e.second, e.first});
      ASSERT_EQ(a, reversed) << "cases " << left << " | " << right;
    }
}

}  // namespace
}  // namespace mi
