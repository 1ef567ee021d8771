// The exact triangle-triangle intersection test: the hole closer checks its patches with it,
// `mimesh check` (analysis/) counts self-intersections with it.
#pragma once

#include <array>

#include "mi/types.h"

namespace mi {

/// True when the closed triangles `t` and `u` have a common point. Decided exactly by the signs
/// of orientation determinants (exact_predicates.h), so triangles that only touch (at a vertex,
/// along an edge, coplanar) are found to meet and triangles apart by one ulp are not. Coplanar
/// pairs are decided in the plane. Degenerate triangles are tested as they are.
bool trianglesIntersect(const Triangle& t, const Triangle& u);

/// CGAL's rule for triangles that share corners: whether `t` and `u` have a common point besides
/// their shared corners and the edge between two of them. `shared[i]` is the corner of `u` that
/// is t's corner i, or -1 (at least one is >= 0). Three shared: the same face twice (always).
/// Two (an edge): the other corners lie in one plane with the edge, on the same side (a fold).
/// One: the edge of either triangle opposite the shared corner meets the other. Exact, as
/// trianglesIntersect.
bool adjacentTrianglesIntersect(const Triangle& t, const Triangle& u, const std::array<int, 3>& shared);

}  // namespace mi
