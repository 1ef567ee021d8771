// Deterministic surface sampling for Metro-style error measurement (Cignoni, Rocchini and
// Scopigno 1998): points spread over the faces in proportion to area, plus every vertex and
// points along every edge, where the largest distances between two close surfaces are usually
// found.
#pragma once

#include <cstdint>
#include <vector>

#include "mi/types.h"

namespace mi {

struct SurfaceSamples {
  /// Area-weighted points: the density is the same everywhere on the surface, so a plain mean
  /// over these points is the area-weighted mean of a quantity over the surface.
  std::vector<Vec3d> face_points;
  /// Every vertex referenced by a triangle, then points spaced along every edge: they sharpen
  /// the maximum but would bias a mean towards fine regions, so they are kept apart.
  std::vector<Vec3d> feature_points;
  double area = 0;  ///< total area of the triangles sampled
};

/// Samples `mesh` with about `face_samples` area-weighted points: triangle t gets
/// floor(N * A(t_0..t) / A) - floor(N * A(t_0..t-1) / A) points (so exactly N in all, A the total
/// area), placed inside it by a fixed low-discrepancy pattern with the square-root warp that
/// makes them uniform over the triangle. Each distinct edge (vertex-index pair) gets points at
/// the spacing sqrt(A / N) of the face points, at least its two ends. The result depends only on
/// the mesh and N, never on threads or on the platform's rounding of library math.
/// Preconditions: every index is < mesh.positions.size(). A mesh of zero area gets no face point.
SurfaceSamples sampleSurface(const IndexedMesh& mesh, uint64_t face_samples);

}  // namespace mi
