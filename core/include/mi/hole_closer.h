// Locating and closing holes (Rocchini et al. 2001, section 2.3).
//
// Cells whose intercepts fit no MC configuration emit nothing, so the triangles of their
// canonical neighbours leave open edges on the faces they share with them: those edges are
// the hole boundaries. Rather than searching the neighbours of every non-canonical cell, the
// closer sees every triangle edge that lies on a cell face as it is emitted and pairs it with
// its opposite half-edge from the cell across the face; only unpaired edges stay, with the
// position of their ends. The pending set is about one slab plane of the surface, plus the
// hole boundaries, so it crosses slab boundaries without holding any slab.
//
// Chaining. A boundary vertex lies on one grid edge E, and the triangles around it come from
// the (up to four) cells around E, so its fans are runs of those cells. Each boundary edge
// records, at both ends, on which of the four faces around E it lies and on which side of it
// its cell is. The loop that closes a gap between two fans arrives at the vertex on the face
// where one fan starts and leaves on the nearest face, turning away from that fan's cell,
// where the previous fan ends: a vertex where
// several fans meet (a "pinched" vertex) is passed once per gap, and the closed surface is
// manifold there, provided each passage keeps its own wedge: the triangulation makes every
// repeated corner an ear tip between its own two neighbours where it can, and otherwise never
// joins two passages to the same vertex. Loops are triangulated by triangulateLoop
// (loop_triangulation.h) and run against the boundary, so closing triangles are oriented
// like their neighbours.
//
// Surface near the holes. The triangles emitted with a corner on an edge of a non-canonical
// cell (the cells around the holes) are kept, with their positions, as obstacles for the
// patches (PatchObstacles), and so are the patches already made: a patch that would meet one
// of them is replaced by the candidate triangulation that meets fewest. They are what the
// out-of-core run keeps of the surface besides the pending edges: a few triangles per
// non-canonical cell.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "mi/cancel.h"
#include "mi/loop_triangulation.h"
#include "mi/mesh_sink.h"
#include "mi/progress.h"
#include "mi/status.h"
#include "mi/types.h"

namespace mi {

/// One end of a boundary edge: its position, the face around its grid edge E it lies on
/// (0..3 for +b, +c, -b, -c where E runs along axis a and (a, b, c) is right-handed), and on
/// which side of that face the cell that emitted the edge lies (`cell_after`: towards face + 1).
struct BoundaryEnd {
  Vec3d position;
  uint8_t face = 0;
  bool cell_after = false;
};

struct HoleStats {
  uint64_t loops = 0;          ///< boundary loops closed
  uint64_t triangles = 0;      ///< closing triangles emitted
  uint64_t open_edges = 0;     ///< boundary edges left open (chain or triangulation failed)
  uint64_t doubled_edges = 0;  ///< half-edges seen twice in one direction (inconsistent input cells)
};

class HoleCloser {
 public:
  /// Sees the directed edge from -> to of an emitted triangle, lying on a cell face. Either
  /// pairs it with the pending edge to -> from, or keeps it pending; `ends()` (returning a
  /// std::pair<BoundaryEnd, BoundaryEnd> for from and to) is called only in the second case.
  template <class Ends>
  void addFaceEdge(uint32_t from, uint32_t to, Ends&& ends) {
    const auto twin = pending_.find(key(to, from));
    if (twin != pending_.end()) {
      pending_.erase(twin);
      return;
    }
    auto [it, inserted] = pending_.try_emplace(key(from, to));
    if (!inserted) {
      ++doubled_;
      return;
    }
    auto e = ends();
    it->second = {e.first, e.second};
  }

  /// Records an emitted edge between two vertices that may end on a hole boundary (any
  /// direction, on a face or not): closing triangles never add it a second time.
  void addSurfaceEdge(uint32_t a, uint32_t b) { surface_edges_.insert(undirectedEdgeKey(a, b)); }

  /// Records an emitted triangle next to a hole (corner ids and positions), which the closing
  /// patches should not meet. Any order: the patches depend on the set, not on the order.
  void addNearbyTriangle(const TriangleIndices& ids, const Triangle& t) { nearby_.add(ids, t); }

  size_t pendingEdgeCount() const { return pending_.size(); }

  /// Chains the pending edges into loops, triangulates them and emits the triangles into
  /// `sink` (vertex ids as given to addFaceEdge, all already in the sink). Deterministic: loops
  /// are taken in order of their smallest edge key. Clears the pending set; returns the first
  /// failing sink call, or kCancelled once `cancel` (may be null) is requested (checked per loop).
  /// Publishes a kCloseHoles stage to `progress` (boundary edges walked) when there is any hole.
  Status close(MeshSink& sink, HoleStats& stats, const CancelToken* cancel = nullptr, RunProgress* progress = nullptr);

 private:
  struct Pending {
    BoundaryEnd from, to;
  };
  static uint64_t key(uint32_t from, uint32_t to) { return uint64_t(from) << 32 | to; }
  Status closeLoop(std::span<const uint32_t> ids, std::span<const Vec3d> positions, MeshSink& sink, HoleStats& stats);

  std::unordered_map<uint64_t, Pending> pending_;
  std::unordered_set<uint64_t> surface_edges_;
  PatchObstacles nearby_;                           // the surface near the holes, then the patches made
  std::vector<std::array<uint32_t, 3>> triangles_;  // scratch of closeLoop
  uint64_t doubled_ = 0;
};

}  // namespace mi
