// The exact triangle-triangle intersection test: the hole closer checks its patches with it,
// `mimesh check` (analysis/) counts self-intersections with it.
#pragma once

#include "mi/types.h"

namespace mi {

/// True when the closed triangles `t` and `u` have a common point. Decided exactly by the signs
/// of orientation determinants (exact_predicates.h), so triangles that only touch (at a vertex,
/// along an edge, coplanar) are found to meet and triangles apart by one ulp are not. Coplanar
/// pairs are decided in the plane. Degenerate triangles are tested as they are.
bool trianglesIntersect(const Triangle& t, const Triangle& u);

}  // namespace mi
