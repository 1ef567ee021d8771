// Exact unsigned distance from a point to a triangle surface: the building block of the distance
// checks in the tests and of Metro-style comparison (Cignoni et al. 1998) in `mimesh compare`.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "mi/types.h"

namespace mi {

/// Closest point of a triangle to p, by the Voronoi-region method of Ericson, "Real-Time
/// Collision Detection" (2005), section 5.1.5. A triangle with collinear or coincident corners is
/// treated as the segments between its corners.
Vec3d closestPointOnTriangle(Vec3d p, const Triangle& tri);

/// The answer to a closest-point query.
struct SurfaceHit {
  Vec3d point;        ///< closest point on the surface
  double distance;    ///< |point - query|; +infinity on an empty surface
  uint32_t triangle;  ///< index of the triangle holding `point` in the input order
};

/// A static triangle set built once and queried for closest points. The triangles sit in a
/// bounding-volume hierarchy split at the median along the longest axis; a query descends the
/// nearer child first and prunes boxes farther than the best distance so far, so it returns the
/// exact minimum over all triangles. Queries are const and touch no shared mutable state: any
/// number of threads may query one instance at once. Ties between triangles at the same distance
/// go to the first one reached, which depends only on the input, never on the thread.
class SurfaceDistance {
 public:
  /// Copies the triangles of `mesh`. Precondition: every index is < mesh.positions.size().
  explicit SurfaceDistance(const IndexedMesh& mesh);
  /// Copies `triangles`; SurfaceHit::triangle indexes this span.
  explicit SurfaceDistance(std::span<const Triangle> triangles);

  /// Closest surface point to `p`. On an empty surface returns {p, +infinity, UINT32_MAX}.
  SurfaceHit closest(Vec3d p) const;
  /// Distance from `p` to the surface; +infinity when it is empty.
  double distance(Vec3d p) const { return closest(p).distance; }
  /// Closest surface point to `p` (p itself on an empty surface); writes the distance to `*dist`
  /// unless it is null.
  Vec3d closestPoint(Vec3d p, double* dist = nullptr) const;

  size_t triangleCount() const { return triangles_.size(); }
  Aabb bounds() const { return nodes_.empty() ? Aabb{} : nodes_.front().box; }

 private:
  // Depth-first layout: an inner node's first child follows it; `second_or_first` is the index
  // of its second child. A leaf (count > 0) holds triangles_[second_or_first, + count).
  struct Node {
    Aabb box;
    uint32_t second_or_first = 0;
    uint32_t count = 0;
  };

  struct BuildScratch;
  uint32_t buildNode(BuildScratch& scratch, uint32_t begin, uint32_t end);
  void build(BuildScratch& scratch, size_t count);

  std::vector<Node> nodes_;
  std::vector<Triangle> triangles_;    // in leaf order
  std::vector<uint32_t> input_index_;  // leaf order -> input order
};

}  // namespace mi
