// Self-intersection detection for `mimesh check`: pairs of triangles of one mesh that meet
// although they share no vertex.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "mi/triangle_intersection.h"
#include "mi/types.h"

namespace mi {

/// Which corners two triangles share, so that they may touch there: those with one vertex
/// index, or also one position (so the neighbours of an unwelded mesh do not count), the
/// default of `mimesh check`. With
/// kIndex (CGAL's rule, `check --self-intersections=strict`) two distinct vertices at one
/// position make the triangles around them touch, an intersection for the tools that read
/// meshes by index.
enum class VertexSharing { kIndexOrPosition, kIndex };

struct SelfIntersectionReport {
  uint64_t pairs = 0;                                 ///< intersecting pairs of triangles
  uint64_t triangles = 0;                             ///< distinct triangles in at least one pair
  std::vector<std::pair<uint32_t, uint32_t>> listed;  ///< the first pairs, (i < j) in increasing order
  /// With VertexSharing::kIndex: vertices used by triangles that share their position with
  /// another used vertex (0 otherwise).
  uint64_t coincident_vertices = 0;
};

/// Every pair of triangles of `mesh` that intersect, as CGAL's self_intersections finds them:
/// triangles sharing no corner (by the rule `sharing`) when they have any common point
/// (trianglesIntersect), triangles sharing corners when they have one besides those corners and
/// the edge between two of them: a face given twice, two faces folded onto each other across
/// their edge, two faces around a vertex crossing (adjacentTrianglesIntersect). Candidates come from a hierarchy of
/// sparse grids (cells of twice the median triangle size, and 4, 16, ... times that for larger triangles), so the work
/// stays about linear in the triangle count whatever the spread of sizes; cells are tested in parallel and the pairs
/// sorted, so the report does not depend on the thread count. Lists at most `max_listed` pairs. Preconditions: every
/// index is < mesh.positions.size(); positions are finite.
SelfIntersectionReport findSelfIntersections(const IndexedMesh& mesh,
                                             VertexSharing sharing = VertexSharing::kIndexOrPosition,
                                             size_t max_listed = 100);

/// RAM findSelfIntersections takes beyond a mesh of these counts itself, an upper estimate to
/// check a budget with before the call (`mimesh check --max-ram`); the pairs found add 8 B each.
uint64_t findSelfIntersectionsWorkingBytes(uint64_t vertices, uint64_t triangles);

}  // namespace mi
