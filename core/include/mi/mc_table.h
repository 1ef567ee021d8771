// The Marching Cubes case table used to triangulate virtual cells (Lorensen and Cline 1987),
// generated rather than transcribed so that its two guarantees are checked by construction:
//
// - Ambiguous faces are resolved by one rule that looks only at the face: the inside corners
//   of a face with two diagonal inside corners are separated. Two cells sharing a face
//   therefore cut it by the same segments, so the output has no cracks.
// - Each boundary cycle is triangulated without a diagonal joining two vertices on one cube
//   face; such a diagonal could be chosen by the neighbouring cell too and give an edge with
//   four triangles. Every other output edge lies inside one cell or on a face segment shared
//   by exactly two cells, so closed input gives an edge-manifold output.
//
// Numbering. Corner c of the cell sits at (c & 1, (c >> 1) & 1, (c >> 2) & 1). Edges 0-3 run
// along X at (dy, dz) = (0,0), (1,0), (0,1), (1,1); edges 4-7 along Y at (dx, dz) in the same
// order; edges 8-11 along Z at (dx, dy). The case index has bit c set when corner c is inside.
// Triangles are counter-clockwise seen from outside (their normal points from inside corners
// to outside corners).
#pragma once

#include <array>
#include <cstdint>

namespace mi {

inline constexpr int kMcMaxTriangles = 8;

struct McCase {
  uint8_t triangle_count = 0;
  std::array<std::array<uint8_t, 3>, kMcMaxTriangles> triangles{};  ///< cell edge ids
};

/// Corners joined by cell edge e: {lower corner, upper corner} along the edge's axis.
std::array<uint8_t, 2> mcEdgeCorners(int edge);

/// The triangulation of a cell whose inside corners are the set bits of `case_index`.
const McCase& mcCase(uint8_t case_index);

}  // namespace mi
