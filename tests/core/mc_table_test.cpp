#include "mi/mc_table.h"

#include <gtest/gtest.h>

#include <map>
#include <random>
#include <set>

#include "mi/self_intersection.h"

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

// Wherever the intercepts lie inside their edges, no two triangles of a cell without a common
// corner meet: the ones of one cycle pairwise share a corner, and separate cycles stay apart.
// Fractions near the ends (next to a node, where sheets of a thin wall nearly touch) included.
TEST(McTable, TrianglesOfACellNeverCrossWhereverTheInterceptsLie) {
  std::mt19937 random(15);
  const double near_ends[] = {1e-9, 1e-6, 0.5, 1 - 1e-6, 1 - 1e-9};
  std::uniform_real_distribution<double> uniform(1e-9, 1 - 1e-9);
  std::uniform_int_distribution<int> pick(0, 5);
  auto corner = [](int c) { return Vec3d{double(c & 1), double((c >> 1) & 1), double((c >> 2) & 1)}; };
  for (int m = 0; m < 256; ++m) {
    const McCase& c = mcCase(uint8_t(m));
    for (int trial = 0; trial < 400; ++trial) {
      Vec3d at[12];
      for (int e = 0; e < 12; ++e) {
        const auto ends = mcEdgeCorners(e);
        const int k = pick(random);
        const double f = k < 5 ? near_ends[k] : uniform(random);
        at[e] = corner(ends[0]) + (corner(ends[1]) - corner(ends[0])) * f;
      }
      for (int a = 0; a < c.triangle_count; ++a)
        for (int b = a + 1; b < c.triangle_count; ++b) {
          bool shared = false;
          for (int p : c.triangles[a])
            for (int q : c.triangles[b]) shared = shared || p == q;
          if (shared) continue;
          const auto& ta = c.triangles[a];
          const auto& tb = c.triangles[b];
          ASSERT_FALSE(trianglesIntersect({at[ta[0]], at[ta[1]], at[ta[2]]}, {at[tb[0]], at[tb[1]], at[tb[2]]}))
              << "case " << m << " triangles " << a << ", " << b;
        }
    }
  }
}

}  // namespace
}  // namespace mi
