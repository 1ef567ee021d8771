// Inputs shared by the bench programs: a closed test sphere at a given face count and the
// grid of a given cell count around it, so every stage is measured on the same surface.
#pragma once

#include <cstdint>

#include "mi/grid.h"
#include "mi/types.h"

namespace mi::bench {

/// A closed icosphere of radius 1: 20 * 4^subdivisions faces (7 -> 327680, 8 -> 1310720).
const IndexedMesh& sphere(int subdivisions);

/// The grid of about `cells` cells around sphere(subdivisions), as `mimesh resample --cells`.
GridSpec gridAround(const IndexedMesh& mesh, double cells);

}  // namespace mi::bench
