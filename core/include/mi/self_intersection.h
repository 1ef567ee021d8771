// Self-intersection detection for `mimesh check`: pairs of triangles of one mesh that meet
// although they share no vertex.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "mi/types.h"

namespace mi {

/// True when the closed triangles `t` and `u` have a common point. Decided by the signs of
/// orientation determinants evaluated in extended (long double) precision about t[0]: exact for
/// coordinates of up to about 20 significant bits, such as the lattice meshes of the tests;
/// otherwise a configuration degenerate to within rounding (touching exactly) may go either way.
/// Coplanar pairs are decided in the plane. Degenerate triangles are tested as they are.
bool trianglesIntersect(const Triangle& t, const Triangle& u);

struct SelfIntersectionReport {
  uint64_t pairs = 0;  ///< intersecting pairs of triangles
  uint64_t triangles = 0;  ///< distinct triangles in at least one pair
  std::vector<std::pair<uint32_t, uint32_t>> listed;  ///< the first pairs, (i < j) in increasing order
};

/// Every pair of triangles of `mesh` that intersect (trianglesIntersect) and share no vertex,
/// where a vertex is shared when the index or the position is the same (so neighbours of an
/// unwelded mesh do not count). Candidates come from a uniform grid over the bounds with about
/// one cell per triangle; cells are tested in parallel and the pairs sorted, so the report does
/// not depend on the thread count. Lists at most `max_listed` pairs.
/// Preconditions: every index is < mesh.positions.size(); positions are finite.
SelfIntersectionReport findSelfIntersections(const IndexedMesh& mesh, size_t max_listed = 100);

}  // namespace mi
