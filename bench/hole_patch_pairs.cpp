// Self-intersecting pairs of resampled meshes, split by where they come from (docs/defects.md,
// "Patches that fold onto themselves"): for each mesh, resampleInMemory at the given cell
// count (3 slabs), then findSelfIntersections by CGAL's index rule. A pair is patch-surface or
// patch-patch by whether its triangles are among the last holes.triangles of the output (the
// closing ones), and "inside one patch" when both lie in one patch (closing triangles joined
// by edges). For the patch-surface pairs, also how far the surface triangle is from the holes
// ("ring" r: r edges of the surface from the nearest corner of a closing triangle; ring 0
// touches a loop) and how long the loop of the patch is (corners). Usage: hole_patch_pairs
// CELLS MESH...; one line per mesh, with the CPU seconds of resampleInMemory (all threads), and how many
// patch-surface and patch-patch pairs share a corner (the two triangles have a vertex id in common);
// float_pairs counts the output with its coordinates rounded to floats, as a written file holds them.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "mi/mesh_topology.h"
#include "mi/ooc/mesh_reader.h"
#include "mi/pipeline.h"
#include "mi/self_intersection.h"

namespace {

// Patch number of each closing triangle (triangles first.. of `mesh`), joined across edges.
std::vector<int> patchOf(const mi::IndexedMesh& mesh, size_t first) {
  const size_t h = mesh.triangles.size() - first;
  std::map<std::pair<uint32_t, uint32_t>, std::vector<size_t>> by_edge;
  for (size_t k = 0; k < h; ++k)
    for (int c = 0; c < 3; ++c) {
      const uint32_t a = mesh.triangles[first + k][c], b = mesh.triangles[first + k][(c + 1) % 3];
      by_edge[{std::min(a, b), std::max(a, b)}].push_back(k);
    }
  std::vector<int> patch(h, -1);
  int patches = 0;
  for (size_t seed = 0; seed < h; ++seed) {
    if (patch[seed] >= 0) continue;
    std::vector<size_t> stack{seed};
    patch[seed] = patches;
    while (!stack.empty()) {
      const size_t t = stack.back();
      stack.pop_back();
      for (int c = 0; c < 3; ++c) {
        const uint32_t a = mesh.triangles[first + t][c], b = mesh.triangles[first + t][(c + 1) % 3];
        for (size_t u : by_edge[{std::min(a, b), std::max(a, b)}])
          if (patch[u] < 0) patch[u] = patches, stack.push_back(u);
      }
    }
    ++patches;
  }
  return patch;
}

// Edge hops of the surface (triangles before `first`) from every vertex to the nearest vertex
// of a closing triangle, up to `depth` (larger values mean farther).
std::vector<int> ringOf(const mi::IndexedMesh& mesh, size_t first, int depth) {
  std::vector<int> ring(mesh.positions.size(), depth);
  std::vector<std::vector<uint32_t>> next(mesh.positions.size());
  for (size_t t = 0; t < first; ++t)
    for (int c = 0; c < 3; ++c) next[mesh.triangles[t][c]].push_back(mesh.triangles[t][(c + 1) % 3]);
  std::vector<uint32_t> frontier;
  for (size_t t = first; t < mesh.triangles.size(); ++t)
    for (uint32_t v : mesh.triangles[t])
      if (ring[v] != 0) ring[v] = 0, frontier.push_back(v);
  for (int r = 1; r < depth && !frontier.empty(); ++r) {
    std::vector<uint32_t> after;
    for (uint32_t v : frontier)
      for (uint32_t w : next[v])
        if (ring[w] > r) ring[w] = r, after.push_back(w);
    frontier.swap(after);
  }
  return ring;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s CELLS MESH...\n", argv[0]);
    return 2;
  }
  const double cells = std::atof(argv[1]);
  for (int a = 2; a < argc; ++a) {
    mi::IndexedMesh input;
    if (const mi::Status s = mi::ooc::readMesh(argv[a], input); !s.isOk()) {
      std::fprintf(stderr, "%s: %s\n", argv[a], s.toString().c_str());
      return 1;
    }
    mi::GridOptions options;
    options.value = cells;
    mi::MemoryMeshSink sink;
    mi::ResampleStats stats;
    const mi::IndexedMeshView view(input);
    const std::clock_t started = std::clock();
    if (const mi::Status s = mi::resampleInMemory(view, options, 3, sink, stats); !s.isOk()) {
      std::fprintf(stderr, "%s: %s\n", argv[a], s.toString().c_str());
      return 1;
    }
    const double resample_cpu = double(std::clock() - started) / CLOCKS_PER_SEC;
    const size_t first = sink.mesh.triangles.size() - stats.reconstruct.holes.triangles;
    const std::vector<int> patch = patchOf(sink.mesh, first);
    const auto report = mi::findSelfIntersections(sink.mesh, mi::VertexSharing::kIndex, size_t(-1));
    // As written to a file (coordinates as floats): the pairs `mimesh check` finds in the output file.
    mi::IndexedMesh rounded = sink.mesh;
    for (mi::Vec3d& v : rounded.positions) v = {double(float(v.x)), double(float(v.y)), double(float(v.z))};
    const uint64_t float_pairs = mi::findSelfIntersections(rounded, mi::VertexSharing::kIndex, 0).pairs;
    constexpr int kRings = 4;
    const std::vector<int> ring = ringOf(sink.mesh, first, kRings);
    std::vector<size_t> patch_size;
    for (int p : patch) {
      if (size_t(p) >= patch_size.size()) patch_size.resize(size_t(p) + 1, 0);
      ++patch_size[size_t(p)];
    }
    uint64_t patch_surface = 0, patch_patch = 0, inside_one = 0, surface_sharing = 0, patch_sharing = 0;
    auto share = [&](uint32_t i, uint32_t j) {
      for (uint32_t a : sink.mesh.triangles[i])
        for (uint32_t b : sink.mesh.triangles[j])
          if (a == b) return true;
      return false;
    };
    uint64_t by_ring[kRings + 1] = {}, by_loop[3] = {};
    for (const auto& [i, j] : report.listed) {
      if (i >= first && j >= first) {
        ++patch_patch;
        inside_one += patch[i - first] == patch[j - first];
        patch_sharing += share(i, j);
      } else if (i >= first || j >= first) {
        ++patch_surface;
        surface_sharing += share(i, j);
        const uint32_t surface = i >= first ? j : i, closing = i >= first ? i : j;
        int r = kRings;
        for (uint32_t v : sink.mesh.triangles[surface]) r = std::min(r, ring[v]);
        ++by_ring[r];
        const size_t corners = patch_size[size_t(patch[closing - first])] + 2;
        ++by_loop[corners <= 96 ? 0 : corners <= 200 ? 1 : 2];
      }
    }
    const mi::TopologyReport topology = mi::analyzeTopology(sink.mesh);
    std::printf(
        "%s triangles %zu loops %llu strict_pairs %llu float_pairs %llu patch_surface %llu patch_patch %llu "
        "inside_one_patch %llu "
        "patch_surface_sharing %llu patch_patch_sharing %llu closed %d manifold %d rings %llu/%llu/%llu/%llu/%llu "
        "loops<=96/<=200/more %llu/%llu/%llu resample_cpu_s "
        "%.3f\n",
        argv[a], sink.mesh.triangles.size(), (unsigned long long)stats.reconstruct.holes.loops,
        (unsigned long long)report.pairs, (unsigned long long)float_pairs, (unsigned long long)patch_surface,
        (unsigned long long)patch_patch, (unsigned long long)inside_one, (unsigned long long)surface_sharing,
        (unsigned long long)patch_sharing, topology.closed, topology.manifold, (unsigned long long)by_ring[0],
        (unsigned long long)by_ring[1], (unsigned long long)by_ring[2], (unsigned long long)by_ring[3],
        (unsigned long long)by_ring[4], (unsigned long long)by_loop[0], (unsigned long long)by_loop[1],
        (unsigned long long)by_loop[2], resample_cpu);
  }
}
