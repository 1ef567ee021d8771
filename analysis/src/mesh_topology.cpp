#include "mi/mesh_topology.h"

#include <algorithm>
#include <numeric>
#include <utility>
#include <vector>

#include "mi/status.h"

namespace mi {
namespace {

// Union-find over dense ids. The smaller id always becomes the root, so the partition and its
// roots do not depend on the order in which unions happen.
class DisjointSets {
 public:
  explicit DisjointSets(size_t count) : parent_(count) { std::iota(parent_.begin(), parent_.end(), uint32_t{0}); }

  uint32_t find(uint32_t x) {
    while (parent_[x] != x) {
      parent_[x] = parent_[parent_[x]];
      x = parent_[x];
    }
    return x;
  }

  void unite(uint32_t a, uint32_t b) {
    a = find(a);
    b = find(b);
    if (a < b) parent_[b] = a;
    if (b < a) parent_[a] = b;
  }

  bool isRoot(uint32_t x) const { return parent_[x] == x; }

 private:
  std::vector<uint32_t> parent_;
};

bool isDegenerate(const TriangleIndices& f) { return f[0] == f[1] || f[1] == f[2] || f[0] == f[2]; }

// Half-edge h = 3 * triangle + corner runs from corner h to the next corner of its triangle.
uint32_t nextCorner(uint32_t h) { return h - h % 3 + (h % 3 + 1) % 3; }

}  // namespace

MeshComponents findComponents(const IndexedMesh& mesh) {
  const size_t vertex_slots = mesh.positions.size();
  MI_ASSERT(vertex_slots < MeshComponents::kNone);
  DisjointSets vertex_sets(vertex_slots);
  std::vector<uint8_t> referenced(vertex_slots, 0);
  for (const TriangleIndices& f : mesh.triangles) {
    MI_ASSERT(f[0] < vertex_slots && f[1] < vertex_slots && f[2] < vertex_slots);
    if (isDegenerate(f)) continue;
    vertex_sets.unite(f[0], f[1]);
    vertex_sets.unite(f[0], f[2]);
    referenced[f[0]] = referenced[f[1]] = referenced[f[2]] = 1;
  }
  MeshComponents out;
  out.of.assign(vertex_slots, MeshComponents::kNone);
  for (uint32_t v = 0; v < vertex_slots; ++v) {
    if (!referenced[v]) continue;
    // A root is the smallest id of its set, so it was labelled before any other member.
    out.of[v] = vertex_sets.isRoot(v) ? out.count++ : out.of[vertex_sets.find(v)];
  }
  return out;
}

namespace {

// The mesh's non-degenerate half-edges, bucketed by their smaller endpoint (a counting sort)
// without hashing: bucket u is half_edges[bucket_end[u - 1] .. bucket_end[u]), each entry
// (larger endpoint << 32 | half-edge), unsorted within its bucket.
struct HalfEdgeBuckets {
  std::vector<uint32_t> bucket_end;
  std::vector<uint64_t> half_edges;
};

HalfEdgeBuckets bucketHalfEdges(const std::vector<TriangleIndices>& tris, size_t vertex_slots) {
  HalfEdgeBuckets out;
  std::vector<uint32_t>& bucket_end = out.bucket_end;
  bucket_end.assign(vertex_slots + 1, 0);
  for (const TriangleIndices& f : tris) {
    if (isDegenerate(f)) continue;
    for (int c = 0; c < 3; ++c) ++bucket_end[std::min(f[c], f[(c + 1) % 3]) + 1];
  }
  std::partial_sum(bucket_end.begin(), bucket_end.end(), bucket_end.begin());
  out.half_edges.resize(bucket_end[vertex_slots]);
  for (uint32_t t = 0; t < tris.size(); ++t) {
    const TriangleIndices& f = tris[t];
    if (isDegenerate(f)) continue;
    for (uint32_t c = 0; c < 3; ++c) {
      const uint32_t u = f[c], w = f[(c + 1) % 3];
      out.half_edges[bucket_end[std::min(u, w)]++] = (uint64_t{std::max(u, w)} << 32) | (3 * t + c);
    }
  }
  // The fill advanced every bucket_end[v] from the start of bucket v to its end.
  return out;
}

// What the edges tell: each bucket sorted by (larger endpoint, half-edge), an equal run is one
// edge, counted as boundary, non-manifold or misoriented (and off its component's Euler
// characteristic); the corners around a vertex that an edge links are joined into one fan in
// `corner_sets`; the boundary half-edges are collected in order.
void classifyEdges(const std::vector<TriangleIndices>& tris, HalfEdgeBuckets& buckets,
                   const std::vector<uint32_t>& component_of, TopologyReport& report,
                   std::vector<int64_t>& component_chi, DisjointSets& corner_sets,
                   std::vector<uint32_t>& boundary_half_edges) {
  auto vertexAt = [&](uint32_t corner) { return tris[corner / 3][corner % 3]; };
  std::vector<uint64_t>& half_edges = buckets.half_edges;
  uint32_t begin = 0;
  for (uint32_t u = 0; u + 1 < buckets.bucket_end.size(); ++u) {
    const uint32_t end = buckets.bucket_end[u];
    std::sort(half_edges.begin() + begin, half_edges.begin() + end);
    for (uint32_t i = begin; i < end;) {
      const uint32_t w = static_cast<uint32_t>(half_edges[i] >> 32);
      uint32_t j = i + 1;
      while (j < end && static_cast<uint32_t>(half_edges[j] >> 32) == w) ++j;
      ++report.edges;
      --component_chi[component_of[u]];
      const uint32_t faces = j - i;
      const auto h0 = static_cast<uint32_t>(half_edges[i]);
      if (faces == 1) {
        ++report.boundary_edges;
        boundary_half_edges.push_back(h0);
      } else if (faces > 2) {
        ++report.nonmanifold_edges;
      } else if (vertexAt(h0) == vertexAt(static_cast<uint32_t>(half_edges[i + 1]))) {
        ++report.misoriented_edges;
      }
      // Orient each half-edge's two corners as (corner at u, corner at w) before linking.
      auto cornersAt = [&](uint32_t h) {
        return vertexAt(h) == u ? std::pair{h, nextCorner(h)} : std::pair{nextCorner(h), h};
      };
      const auto [first_at_u, first_at_w] = cornersAt(h0);
      for (uint32_t k = i + 1; k < j; ++k) {
        const auto [at_u, at_w] = cornersAt(static_cast<uint32_t>(half_edges[k]));
        corner_sets.unite(first_at_u, at_u);
        corner_sets.unite(first_at_w, at_w);
      }
      i = j;
    }
    begin = end;
  }
}

// Vertices with more than one fan of corners.
uint64_t countNonmanifoldVertices(const std::vector<TriangleIndices>& tris, size_t vertex_slots,
                                  DisjointSets& corner_sets) {
  std::vector<uint32_t> fans_at(vertex_slots, 0);
  for (uint32_t corner = 0; corner < 3 * tris.size(); ++corner)
    if (!isDegenerate(tris[corner / 3]) && corner_sets.isRoot(corner)) ++fans_at[tris[corner / 3][corner % 3]];
  return static_cast<uint64_t>(std::count_if(fans_at.begin(), fans_at.end(), [](uint32_t n) { return n > 1; }));
}

// Boundary edges meeting in the same fan continue one loop; sorting (fan, edge) pairs finds
// them without a table over all corners.
uint64_t countBoundaryLoops(const std::vector<uint32_t>& boundary_half_edges, DisjointSets& corner_sets) {
  std::vector<std::pair<uint32_t, uint32_t>> fan_edge;
  fan_edge.reserve(2 * boundary_half_edges.size());
  for (uint32_t b = 0; b < boundary_half_edges.size(); ++b) {
    const uint32_t h = boundary_half_edges[b];
    fan_edge.emplace_back(corner_sets.find(h), b);
    fan_edge.emplace_back(corner_sets.find(nextCorner(h)), b);
  }
  std::sort(fan_edge.begin(), fan_edge.end());
  DisjointSets loop_sets(boundary_half_edges.size());
  for (size_t k = 1; k < fan_edge.size(); ++k)
    if (fan_edge[k].first == fan_edge[k - 1].first) loop_sets.unite(fan_edge[k - 1].second, fan_edge[k].second);
  uint64_t loops = 0;
  for (uint32_t b = 0; b < boundary_half_edges.size(); ++b)
    if (loop_sets.isRoot(b)) ++loops;
  return loops;
}

}  // namespace

TopologyReport analyzeTopology(const IndexedMesh& mesh) {
  const std::vector<TriangleIndices>& tris = mesh.triangles;
  const size_t vertex_slots = mesh.positions.size();
  MI_ASSERT(3 * tris.size() < (uint64_t{1} << 32));

  TopologyReport report;
  report.triangles = tris.size();
  for (const TriangleIndices& f : tris) report.degenerate_triangles += isDegenerate(f) ? 1 : 0;

  // Per-component V, E, F give each component's Euler characteristic, and so the genus.
  const MeshComponents components = findComponents(mesh);
  const std::vector<uint32_t>& component_of = components.of;
  std::vector<int64_t> component_chi(components.count, 0);
  for (uint32_t v = 0; v < vertex_slots; ++v) {
    if (component_of[v] == MeshComponents::kNone) continue;
    ++report.vertices;
    ++component_chi[component_of[v]];
  }
  report.components = component_chi.size();
  for (const TriangleIndices& f : tris)
    if (!isDegenerate(f)) ++component_chi[component_of[f[0]]];

  DisjointSets corner_sets(3 * tris.size());
  std::vector<uint32_t> boundary_half_edges;
  {
    HalfEdgeBuckets buckets = bucketHalfEdges(tris, vertex_slots);
    classifyEdges(tris, buckets, component_of, report, component_chi, corner_sets, boundary_half_edges);
  }
  report.nonmanifold_vertices = countNonmanifoldVertices(tris, vertex_slots, corner_sets);
  report.boundary_loops = countBoundaryLoops(boundary_half_edges, corner_sets);

  report.euler = static_cast<int64_t>(report.vertices) - static_cast<int64_t>(report.edges) +
                 static_cast<int64_t>(report.triangles - report.degenerate_triangles);
  report.closed = report.boundary_edges == 0 && report.nonmanifold_edges == 0;
  report.manifold = report.nonmanifold_edges == 0 && report.nonmanifold_vertices == 0;
  report.oriented = report.misoriented_edges == 0;
  if (report.closed && report.manifold && report.oriented) {
    report.genus = 0;
    for (int64_t chi : component_chi) report.genus += (2 - chi) / 2;
  }
  return report;
}

uint64_t analyzeTopologyWorkingBytes(uint64_t vertices, uint64_t triangles) {
  // Per vertex: the two disjoint-set forests' parents, the component labels and their counts,
  // the edge buckets and the fan counts (4 + 1 + 4 + 8 + 4 + 4 B); per triangle: three 8 B
  // half-edges and three 4 B corner parents. Boundary edges add theirs; measured on meshgen
  // blobs of 1M and 4M faces (closed) the whole stays under 40 B a triangle, and 48 B covers
  // boundaries on one edge in eight.
  return 25 * vertices + 48 * triangles;
}

double enclosedVolume(const IndexedMesh& mesh) {
  const Aabb bounds = mesh.bounds();
  if (bounds.empty()) return 0.0;
  const Vec3d centre = (bounds.min + bounds.max) * 0.5;
  double six_volume = 0.0;
  for (const TriangleIndices& f : mesh.triangles) {
    const Vec3d a = mesh.positions[f[0]] - centre;
    const Vec3d b = mesh.positions[f[1]] - centre;
    const Vec3d c = mesh.positions[f[2]] - centre;
    six_volume += dot(a, cross(b, c));
  }
  return six_volume / 6.0;
}

uint64_t countZeroAreaTriangles(const IndexedMesh& mesh, uint64_t* first) {
  uint64_t count = 0;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (isDegenerate(mesh.triangles[t])) continue;
    const Triangle tri = mesh.triangle(t);
    const Vec3d n = cross(tri[1] - tri[0], tri[2] - tri[0]);
    if (n.x != 0 || n.y != 0 || n.z != 0) continue;
    if (count++ == 0 && first) *first = t;
  }
  return count;
}

double surfaceArea(const IndexedMesh& mesh) {
  double twice_area = 0.0;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Triangle tri = mesh.triangle(t);
    twice_area += length(cross(tri[1] - tri[0], tri[2] - tri[0]));
  }
  return twice_area / 2.0;
}

}  // namespace mi
