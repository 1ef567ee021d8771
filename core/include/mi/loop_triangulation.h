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
//
// The surface around the hole can be given too (PatchObstacles): a patch that meets one of its
// triangles is then replaced by the candidate that meets fewest (the minimum-area search and
// the projected triangulations, with the triangles crossed counted before the area), so that
// a patch cuts through the neighbouring surface only where every candidate does.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <unordered_map>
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

/// Triangles a closing patch should not meet: the output surface near the holes (and the
/// patches made so far). Triangles are added, then indexed once (a hash grid whose cell is the
/// largest extent of the triangles added so far), then more may be added. Results depend on
/// the set of triangles added before index() and on the order of the later add() calls only.
class PatchObstacles {
 public:
  void add(const TriangleIndices& ids, const Triangle& t);
  /// Builds the grid over the triangles added so far; later add() calls go straight into it.
  void index();
  /// Triangles added that `t` (corner ids `ids`) meets by the index rule of
  /// findSelfIntersections (a self-intersection of the output): anywhere when they share no id,
  /// besides their shared corners and edge when they do (adjacentTrianglesIntersect), counted up
  /// to `limit`. Needs index(). Adds to `*tests` (may be null) the exact tests it made.
  uint32_t crossings(const TriangleIndices& ids, const Triangle& t, uint32_t limit = UINT32_MAX,
                     uint64_t* tests = nullptr) const;
  /// The same among the triangles `subset` (from within()) only.
  uint32_t crossings(std::span<const uint32_t> subset, const TriangleIndices& ids, const Triangle& t,
                     uint32_t limit = UINT32_MAX, uint64_t* tests = nullptr) const;
  /// Appends the triangles whose box meets `box` (each once, in increasing order). Needs index().
  void within(const Aabb& box, std::vector<uint32_t>& out) const;
  size_t size() const { return triangles_.size(); }
  void clear();

 private:
  struct Entry {
    TriangleIndices ids;
    Triangle t;
    Aabb box;
  };
  void insert(uint32_t k);
  bool meets(const Entry& e, const TriangleIndices& ids, const Triangle& t, const Aabb& box, uint64_t* tests) const;
  template <class F>
  void forEachNear(const Aabb& box, F&& f) const;  // f(k) for each triangle whose box may meet; true stops
  std::array<int64_t, 3> cellOf(const Vec3d& p) const;
  static uint64_t key(int64_t x, int64_t y, int64_t z);

  std::vector<Entry> triangles_;
  double cell_ = 0;  // 0 until index()
  std::unordered_map<uint64_t, std::vector<uint32_t>> grid_;
  std::vector<uint32_t> large_;  // triangles spanning more than a few cells, tested by box
};

/// Triangulates the loop whose corner k has vertex id ids[k] and position positions[k]
/// (same length, at least 3). A corner id may repeat (a loop that touches itself at a
/// vertex): each such corner becomes an ear tip between its own two neighbours when the loop
/// allows it; otherwise the passages get diagonals, but never two to the same vertex.
/// Diagonals never repeat a loop edge, an edge of `existing` (the surrounding surface; may be
/// null) nor one another, so the patch adds no degenerate or doubled edge. Appends triangles
/// as triples of corner indices (into the loop), n - 2 of them, and returns true; returns
/// false, leaving `out` unchanged, when two consecutive corners share an id or the
/// constraints leave no triangulation (the exact search gives up after 64 passes).
/// With `obstacles` (may be null, or indexed), a patch that meets one of them is replaced by
/// the candidate that meets fewest (ties: the first); loops that meet none keep their patch.
bool triangulateLoop(std::span<const uint32_t> ids, std::span<const Vec3d> positions,
                     const std::unordered_set<uint64_t>* existing, std::vector<std::array<uint32_t, 3>>& out,
                     const PatchObstacles* obstacles = nullptr);

}  // namespace mi
