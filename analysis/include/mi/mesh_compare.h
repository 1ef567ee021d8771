// Metro-style distances between two surfaces (Cignoni, Rocchini and Scopigno 1998): each
// surface is sampled densely (surface_sampling.h) and every sample is measured against the
// other surface with exact closest-point queries (surface_distance.h).
#pragma once

#include <cstdint>
#include <optional>

#include "mi/status.h"
#include "mi/types.h"

namespace mi {

/// Distances from the samples of one surface to the other, in world units.
struct DistanceStats {
  double mean = 0;  ///< area-weighted mean over the face samples
  double rms = 0;   ///< area-weighted root mean square over the face samples
  double max = 0;   ///< over face, vertex and edge samples: the one-sided Hausdorff estimate
  uint64_t face_samples = 0, feature_samples = 0;
};

struct CompareOptions {
  uint64_t samples = 1'000'000;  ///< area-weighted face samples per surface
  /// Cell edge of the grid an output was made on, to express errors in cell diagonals; 0 = none.
  double cell_size = 0;
};

struct MeshComparison {
  DistanceStats a_to_b, b_to_a;
  /// The larger of the two directions, field by field (max is the symmetric Hausdorff distance).
  DistanceStats symmetric;
  double area_a = 0, area_b = 0;
  double bbox_diagonal = 0;             ///< of the union of both bounding boxes
  std::optional<double> cell_diagonal;  ///< cell_size * sqrt(3) when a cell size was given
};

/// Compares `a` and `b`. Every figure is deterministic: distances are computed in parallel into
/// per-sample slots and summed in sample order, so the result does not depend on the thread
/// count. Divide by bbox_diagonal (or cell_diagonal) for relative errors.
/// Fails with kInvalidArgument when a mesh has no triangle of positive area, when
/// options.samples is 0, or when options.cell_size is negative or not finite.
/// Preconditions: every index of both meshes is < positions.size().
Status compareMeshes(const IndexedMesh& a, const IndexedMesh& b, const CompareOptions& options, MeshComparison& out);

/// RAM compareMeshes takes beyond its two meshes, of these counts together, an upper estimate
/// to check a budget with before the call (`mimesh compare --max-ram`).
uint64_t compareMeshesWorkingBytes(uint64_t vertices, uint64_t triangles, const CompareOptions& options);

}  // namespace mi
