// Combinatorial and integral checks of a triangle mesh: what `mimesh check` reports and what the
// tests assert about every output (closed, manifold, oriented, Euler characteristic, volume).
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include "mi/types.h"

namespace mi {

/// The topology of an IndexedMesh. A triangle that repeats a vertex index is counted in
/// `triangles` and `degenerate_triangles` and otherwise left out: every other field describes
/// the mesh made of the remaining triangles. Two faces share an edge when they share both of
/// its vertex indices; positions are never compared, so unwelded duplicates stay apart.
struct TopologyReport {
  uint64_t vertices = 0;              ///< vertices referenced by a non-degenerate triangle
  uint64_t triangles = 0;             ///< all input triangles, degenerate ones included
  uint64_t degenerate_triangles = 0;  ///< triangles with a repeated vertex index
  uint64_t edges = 0;                 ///< distinct unordered vertex pairs
  uint64_t boundary_edges = 0;        ///< edges with exactly one face
  uint64_t nonmanifold_edges = 0;     ///< edges with more than two faces
  /// Vertices whose incident faces split into more than one fan, where two faces are in the same
  /// fan when a chain of faces around the vertex links them through edges at the vertex
  /// (bow-tie vertices). The faces of a non-manifold edge all join one fan.
  uint64_t nonmanifold_vertices = 0;
  /// Edges with exactly two faces that both traverse the edge in the same direction.
  uint64_t misoriented_edges = 0;
  uint64_t components = 0;  ///< face sets connected through shared vertices
  /// Closed chains of boundary edges. At a vertex two boundary edges are on the same chain only
  /// when their faces are in the same fan, so the two loops of a bow-tie stay two.
  uint64_t boundary_loops = 0;
  int64_t euler = 0;      ///< vertices - edges + non-degenerate triangles
  bool closed = false;    ///< no boundary edge and no non-manifold edge
  bool manifold = false;  ///< no non-manifold edge or vertex (boundary allowed)
  bool oriented = false;  ///< no misoriented edge
  /// For a closed, manifold, oriented mesh the sum over components of (2 - euler_c) / 2;
  /// -1 otherwise.
  int64_t genus = -1;

  friend bool operator==(const TopologyReport&, const TopologyReport&) = default;
};

/// Counts the topology of `mesh` in O(V + F) time and about 50 bytes per triangle of scratch;
/// positions are not read, only their count. Deterministic: the report depends on the triangles
/// as oriented index triples, not on their order.
/// Preconditions: every index is < mesh.positions.size(); 3 * mesh.triangles.size() < 2^32.
TopologyReport analyzeTopology(const IndexedMesh& mesh);

/// RAM analyzeTopology takes beyond a mesh of these counts itself, an upper estimate to check a
/// budget with before the call (`mimesh check --max-ram`).
uint64_t analyzeTopologyWorkingBytes(uint64_t vertices, uint64_t triangles);

/// The components of a mesh: face sets connected through shared vertices, degenerate triangles
/// left out as in TopologyReport. `of[v]` numbers vertex v's component, in the order of each
/// component's smallest vertex index, or is kNone for a vertex no such triangle references.
struct MeshComponents {
  static constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();
  std::vector<uint32_t> of;
  uint32_t count = 0;
};

/// O(V + F). Preconditions: every index is < mesh.positions.size() < 2^32 - 1.
MeshComponents findComponents(const IndexedMesh& mesh);

/// Signed volume enclosed by `mesh` by the divergence theorem: positive when a closed mesh is
/// oriented counter-clockwise seen from outside, negative when it is inside out. Computed about
/// the centre of the mesh's bounds so that a mesh far from the origin loses no precision.
/// Meaningful only for a closed, oriented mesh; 0 for an empty one.
/// Precondition: every index is < mesh.positions.size().
double enclosedVolume(const IndexedMesh& mesh);

/// Triangles of three distinct vertex indices whose corners are collinear or coincident (a
/// cross product of exactly zero): faces of no area, which analyzeTopology counts as sound.
/// The first such triangle's index goes to `first` when given (unchanged when there is none).
/// Precondition: every index is < mesh.positions.size().
uint64_t countZeroAreaTriangles(const IndexedMesh& mesh, uint64_t* first = nullptr);

/// Total area of the triangles of `mesh`. Precondition: every index is < mesh.positions.size().
double surfaceArea(const IndexedMesh& mesh);

}  // namespace mi
