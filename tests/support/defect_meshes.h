// Generated versions of the defects real range scans carry, each applied to a clean mesh so
// that a test can compare the resampled defect with the resampled clean shape.
#pragma once

#include <cstdint>

#include "mi/types.h"

namespace mi::test {

/// `mesh` with the triangles whose centroid lies within `radius` of one of `count` vertices
/// removed; the vertices are spread by a fixed stride so the same call gives the same holes.
/// Preconditions: count >= 1, radius > 0.
IndexedMesh punchHoles(const IndexedMesh& mesh, int count, double radius);

/// Unmerged overlapping range maps: the triangles whose centroid z lies in [z_min, z_max] are
/// duplicated, moved by `offset` along their vertex's direction from `center` (a second scan
/// of the same band, registered a little off). Both copies keep their outward orientation.
IndexedMesh overlapBand(const IndexedMesh& mesh, Vec3d center, double z_min, double z_max, double offset);

/// `mesh` with the winding of every triangle whose centroid lies within `radius` of `point`
/// reversed (a patch scanned with the wrong normal direction).
IndexedMesh flipPatch(IndexedMesh mesh, Vec3d point, double radius);

/// `mesh` with the winding of about half its triangles reversed, chosen by a fixed-seed
/// generator (a soup whose orientation cannot be trusted, like cgal_blobby_shuffled).
IndexedMesh flipRandomFaces(IndexedMesh mesh, uint32_t seed);

}  // namespace mi::test
