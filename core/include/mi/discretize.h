// Discretization (Rocchini et al. 2001, section 2.1): the intersections of one triangle with the
// three families of axis-parallel grid lines, computed exactly in fixed-point grid space.
//
// Exactness. Every decision is taken on integers: vertices are snapped once into grid space
// (GridSpec::snap), the line-in-triangle test uses exact 2D orientations in 128-bit integers,
// and the cell edge an intercept falls on is found by exact rational comparison. Exact zeros
// (a line through a vertex or an edge, a face containing a line, an intercept exactly on a
// grid node) are resolved by simulation of simplicity: the grid is translated by the symbolic
// vector (e1, e2, e3), e1 >> e2 >> e3 > 0. In that perturbed position no line meets an edge or
// a vertex and no node lies on the surface, so for a closed, consistently oriented input every
// line crosses the surface an even number of times with alternating signs, and the three
// families agree on whether each node is inside. Output positions are taken on the snapped
// triangle, within 2^-(frac_bits+1) cells of the input surface.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "mi/grid.h"
#include "mi/intercept.h"

namespace mi {

/// One intersection of a triangle with a grid line. The line runs along `axis`; (a, b) are its
/// node coordinates on the two other axes in increasing axis order: X-line (y, z), Y-line
/// (x, z), Z-line (x, y).
struct LineHit {
  Axis axis;
  int32_t a, b;
  Intercept intercept;
};

/// Barycentric weights of a hit's point on its (snapped) triangle, one per corner in the
/// triangle's order: non-negative, summing to 1 up to rounding. For interpolating attributes.
using HitWeights = std::array<double, 3>;

/// Appends to `out` every intersection of the triangle (given in grid space) with the grid
/// lines. `out` is caller-owned and only grows, so a per-thread vector reused across triangles
/// keeps the hot loop free of allocations. Triangles with zero projected area along an axis
/// produce no intercept on that axis' lines (their neighbours account for the crossing).
/// When `weights` is not null, each hit's barycentric weights are appended to it as well
/// (runs without attributes pass null and pay nothing).
/// Precondition: the triangle lies inside the grid.
void discretizeTriangle(const GridSpec& grid, const std::array<GridPoint, 3>& tri, std::vector<LineHit>& out,
                        std::vector<HitWeights>* weights = nullptr);

/// The same for a triangle in world coordinates. Most triangles of a fine input meet no grid
/// line; a conservative floating-point test on the projected bounding boxes skips them before
/// snapping, so it decides nothing the exact path would decide differently.
void discretizeTriangle(const GridSpec& grid, const Triangle& world, std::vector<LineHit>& out,
                        std::vector<HitWeights>* weights = nullptr);

}  // namespace mi
