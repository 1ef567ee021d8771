// Triangulation of one closed 3D polygon (a hole boundary), for hole closing (Rocchini et al.
// 2001, section 2.3: "a simple 3D extension of a 2D triangulation algorithm").
//
// The loop is given by its corners in order; the triangles follow the loop's direction, so a
// loop that runs against the surrounding surface's boundary closes it with a consistent
// orientation. No projection is needed: small loops get the minimum-area triangulation
// (dynamic programming over the polygon, Barequet and Sharir 1995), which stays valid on the
// non-planar loops MI produces; large loops fall back to greedy removal of the smallest ear.
// Neither rules out a patch that folds onto itself; such a patch is replaced, where the loop
// is a simple polygon seen along its normal or one of the grid's 13 symmetry axes, by a
// triangulation of that polygon (the paper's "3D extension of a 2D triangulation"), which
// projects one to one and so cannot cross itself.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <unordered_set>
#include <vector>

#include "mi/types.h"

namespace mi {

/// Loops up to this many corners get the exact minimum-area triangulation (O(n^3) time,
/// O(n^2) memory); longer ones get the greedy ear removal (O(n log n) time).
inline constexpr size_t kExactTriangulationCorners = 96;

/// Key of the undirected edge {a, b}, as found in the `existing` sets below.
constexpr uint64_t undirectedEdgeKey(uint32_t a, uint32_t b) {
  return a < b ? (uint64_t(a) << 32 | b) : (uint64_t(b) << 32 | a);
}

/// Triangulates the loop whose corner k has vertex id ids[k] and position positions[k]
/// (same length, at least 3). A corner id may repeat (a loop that touches itself at a
/// vertex): each such corner becomes an ear tip between its own two neighbours when the loop
/// allows it; otherwise the passages get diagonals, but never two to the same vertex.
/// Diagonals never repeat a loop edge, an edge of `existing` (the surrounding surface; may be
/// null) nor one another, so the patch adds no degenerate or doubled edge. Appends triangles
/// as triples of corner indices (into the loop), n - 2 of them, and returns true; returns
/// false, leaving `out` unchanged, when two consecutive corners share an id or the
/// constraints leave no triangulation (the exact search gives up after 64 passes).
bool triangulateLoop(std::span<const uint32_t> ids, std::span<const Vec3d> positions,
                     const std::unordered_set<uint64_t>* existing, std::vector<std::array<uint32_t, 3>>& out);

}  // namespace mi
